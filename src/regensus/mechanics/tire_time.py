"""Time stepping of the quarter car with the realisable tire damping network (theory §10.7).

The frequency-dependent tire damping ``c_t(f)`` has no time-domain form; :func:`simulate` freezes it at one
frequency. :func:`simulate_tire_network` instead replaces it by the passive network of
:func:`regensus.mechanics.tire_law.fit_tire_damping` (a dashpot ``c_0`` and Maxwell branches ``k_i, c_i``,
one state ``e_i`` each), so one run is right over the whole fitted band. The augmented car is linear:
each step is exact under the road's first-order hold, ``z_{k+1} = Φ z_k`` with ``Φ = exp(Ā h)`` for
``z = [x, e, x_g, ẋ_g]``; the recursion runs in the modal basis of ``Φ_x`` (one first-order recursion
per eigenvalue, ``scipy.signal.lfilter``) and the ledger integrals ``∫ w wᵀ dt`` come from the samples'
second moments (:func:`regensus.mechanics.time_domain.interval_covariance`), in the relative
coordinates of the damper and the tire.

Ledger: ``road work = Δ(kinetic + springs + tire network) + ∫ (c_s + c_e) ṡ² dt + ∫ (c_0 ḋ² + Σ k_i ė_{c,i}²)
dt``, the network's dissipation summed over its dashpots (theory §10.7); the run checks it against
:data:`~regensus.mechanics.time_domain.LEDGER_RESIDUAL_BOUND`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.signal

from regensus.checks import G_ACC, check_stroke, check_tire_contact, require_finite
from regensus.errors import ParameterError, SettingsError
from regensus.mechanics.quarter_car import OUTPUTS, QuarterCar
from regensus.mechanics.time_domain import (
    EnergyLedger,
    SimulationResult,
    doubling_plan,
    interval_covariance,
    require_ledger_bound,
    require_linear_damper,
    road_samples,
    single_thread_blas,
    transition_matrix,
)
from regensus.mechanics.tire_law import (
    DEFAULT_BAND_HZ,
    AugmentedQuarterCar,
    TireDampingFit,
    augment,
    fit_for_model,
)
from regensus.roads.base import Road

#: Condition number of the eigenvector basis of ``Φ_x`` above which the modal recursion is refused [-]
MODAL_CONDITION_LIMIT = 1e8
#: Samples per block of the second-moment sums (bounds the temporaries) [-]
BLOCK_SAMPLES = 65536


@dataclass(frozen=True)
class TireNetworkSimulationResult(SimulationResult):
    """:class:`~regensus.mechanics.time_domain.SimulationResult` of a run with the tire damping network.

    ``states`` are the quarter car's four ``[x_s, v_s, x_u, v_u]``; ``branch_states`` ``(N, n_b)`` [m] are the
    deflections ``e_i`` of the Maxwell branches' springs; ``outputs`` include the network's force in the
    tire load. ``c_t`` is the network's parallel dashpot ``c_0`` [N·s/m]; ``energy.dissipated_tire_j`` is the
    whole network's dissipation.
    """

    branch_states: np.ndarray | None = None
    fit: TireDampingFit | None = None
    k_t_parallel: float = math.nan  #: the compensated parallel tire spring [N/m]


def simulate_tire_network(
    model: QuarterCar,
    road: Road,
    duration_s: float,
    sample_rate_hz: float = 1000.0,
    band_hz=DEFAULT_BAND_HZ,
    n_branches: int | None = None,
    x0=None,
) -> TireNetworkSimulationResult:
    """Simulate the quarter car with its tire damping law realised by a passive network over ``band_hz``.

    Parameters
    ----------
    model : QuarterCar
        The quarter car, with ``c_t = "law"`` (``c_t_alpha``, ``c_t_beta``) and a linear damper.
    road : Road
        Road input, sampled at the run's times.
    duration_s : float
        Duration [s], > 0.
    sample_rate_hz : float, default 1000.0
        Sample rate [Hz], > 0 and above twice the road's highest frequency.
    band_hz : (float, float), default (0.5, 30.0)
        Band [Hz] over which the network fits the law (:func:`~regensus.mechanics.tire_law.fit_tire_damping`).
    n_branches : int, optional
        Maxwell branches; default: the fewest that meet the fit's target error.
    x0 : array_like, optional
        Initial ``[x_s, v_s, x_u, v_u]`` [m, m/s, m, m/s] (the branches start relaxed). Default: at rest in static
        equilibrium on the road.

    Returns
    -------
    TireNetworkSimulationResult
        ``N = round(duration_s · sample_rate_hz) + 1`` samples from ``t = 0``, with the fit and its error.

    Raises
    ------
    ParameterError
        For a ``model`` that is not a :class:`QuarterCar`.
    SettingsError
        For a model whose ``c_t`` is a constant (it needs no network), a nonlinear damper, the road and run
        settings refused by :func:`~regensus.mechanics.time_domain.simulate`, a bad band, or an augmented car
        whose modes are too close to defective for the modal recursion.
    ResultCheckError
        When a signal or a ledger term is not finite, or the ledger's relative residual exceeds its bound.

    Warns
    -----
    PlausibilityWarning
        When the tire leaves the road or the stroke exceeds a typical travel.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §10.7 (the network), §3.4 (energy balance).
    """
    if not isinstance(model, QuarterCar):
        raise ParameterError(f"simulate_tire_network needs a QuarterCar, got {type(model).__name__}")
    require_linear_damper(model)
    fit = fit_for_model(model, band_hz, n_branches)
    aug = augment(model, fit)
    t, g, _ = road_samples(model, road, duration_s, sample_rate_hz, 1.0)
    return _run(model, aug, t, g, x0, road.describe())


def _run(model: QuarterCar, aug: AugmentedQuarterCar, t, g, x0, road_description: str):
    fit = aug.fit
    assert fit is not None
    n_b = fit.n_branches
    n = 4 + n_b
    h = float(t[1] - t[0])
    N = t.size
    what = f"tire-network simulation of {model.label or 'the quarter car'}"
    x_init = np.zeros(n)
    if x0 is None:
        x_init[[0, 2]] = g[0]
    else:
        x4 = np.asarray(x0, dtype=float)
        if x4.shape != (4,) or not np.all(np.isfinite(x4)):
            raise SettingsError("x0 must be 4 finite numbers [x_s, v_s, x_u, v_u]")
        x_init[:4] = x4
    Ab = np.zeros((n + 2, n + 2))
    Ab[:n, :n], Ab[:n, n:] = aug.A, aug.B
    Ab[n, n + 1] = 1.0  # ẋ_g is the road's slope, constant inside a step
    T = _basis(n_b)
    T_inv = np.linalg.inv(T)
    with single_thread_blas(), np.errstate(all="ignore"):
        plan = doubling_plan(T @ Ab @ T_inv, h)
        Phi = T_inv @ transition_matrix(plan) @ T
        require_finite({"transition matrix": Phi}, what)
        Phi_x, Phi_u = Phi[:n, :n], Phi[:n, n:]
        lam, V = scipy.linalg.eig(Phi_x)
        cond = float(np.linalg.cond(V)) if np.all(np.isfinite(V)) else math.inf
        if not cond < MODAL_CONDITION_LIMIT:
            raise SettingsError(
                f"{what}: the augmented car's modes are too close to defective for the modal recursion "
                f"(condition {cond:.1e}); change n_branches or the band"
            )
        slope = np.empty(N)
        slope[:-1] = np.diff(g) / h
        slope[-1] = slope[-2]
        U = np.stack([g, slope], axis=1)  # (N, 2)
        R = np.linalg.solve(V, Phi_u @ U.T)  # (n, N): the input terms in the modal basis
        xi0 = np.linalg.solve(V, x_init.astype(complex))
        Xi = np.empty((n, N), dtype=complex)
        for i in range(n):  # ξ_{k+1} = λ ξ_k + r_k, ξ_0 given: lfilter([0, 1], [1, −λ]) with zi = ξ_0
            Xi[i], _ = scipy.signal.lfilter([0.0, 1.0], [1.0, -lam[i]], R[i], zi=[xi0[i]])
        X = np.ascontiguousarray((V @ Xi).real.T)  # (N, n)
        del Xi, R
        S = np.zeros((n + 2, n + 2))
        for k0 in range(0, N - 1, BLOCK_SAMPLES):  # the intervals' starts: samples 0 … N − 2
            k1 = min(N - 1, k0 + BLOCK_SAMPLES)
            W = np.hstack([X[k0:k1], U[k0:k1]]) @ T.T
            S += W.T @ W
        G = interval_covariance(plan, S)
    Y = np.hstack([X, U]) @ np.hstack([aug.C, aug.D]).T
    require_finite({"states": X, "outputs": Y, "ledger integrals": G}, what)

    p = model.params
    k, tau = fit.stiffnesses, fit.tau
    # w = [x_s, v_s, s, ṡ, d, ḋ, e (n_b)]
    tire_force = np.zeros(n + 2)
    tire_force[4], tire_force[5], tire_force[6 : 6 + n_b] = aug.k_t_parallel, fit.c0, k
    v_g = np.zeros(n + 2)
    v_g[[1, 3, 5]] = 1.0  # ẋ_g = v_s + ṡ + ḋ
    road_work = float(tire_force @ G @ v_g)
    rel = float(G[3, 3])
    tire = fit.c0 * float(G[5, 5]) + float(np.sum(k / tau * np.diag(G)[6 : 6 + n_b]))
    # a branch dissipates k_i/τ_i e_i²: its dashpot c_i = k_i τ_i carries ė_c = k_i e_i / c_i

    def stored(x, xg):
        d = xg - x[2]
        sw = x[2] - x[0]
        kinetic = 0.5 * (p.m_s * x[1] ** 2 + p.m_u * x[3] ** 2 + p.inertance * (x[3] - x[1]) ** 2)
        return kinetic + 0.5 * (p.k_s * sw**2 + aug.k_t_parallel * d**2 + float(np.sum(k * x[4:] ** 2)))

    stored_change = stored(X[-1], g[-1]) - stored(X[0], g[0])
    c_e = p.em_damping
    out = list(OUTPUTS)
    peak_tire = float(np.max(np.abs(Y[:, out.index("tire_deflection")])))
    peak_stroke = float(np.max(np.abs(Y[:, out.index("suspension_stroke")])))
    ledger = EnergyLedger(
        road_work,
        stored_change,
        p.c_s * rel,
        c_e * rel,
        tire,
        road_work - stored_change - (p.c_s + c_e) * rel - tire,
        float(0.5 * max(aug.k_t_parallel * peak_tire**2, p.k_s * peak_stroke**2, 1e-300)),
    )
    require_finite({f"energy ledger {name}": v for name, v in ledger.to_dict().items()}, what)
    require_ledger_bound(ledger.relative_residual, Ab[:n, :n], h, what)
    check_tire_contact(float(np.max(np.abs(Y[:, out.index("tire_load")]))), (p.m_s + p.m_u) * G_ACC, what)
    check_stroke(peak_stroke, what)
    return TireNetworkSimulationResult(
        t,
        g,
        np.ascontiguousarray(X[:, :4]),
        Y,
        ledger,
        c_e,
        p.c_s,
        fit.c0,
        model.label,
        road_description,
        branch_states=np.ascontiguousarray(X[:, 4:]),
        fit=fit,
        k_t_parallel=aug.k_t_parallel,
    )


def _basis(n_b: int) -> np.ndarray:
    """``w = T z`` for ``z = [x_s, v_s, x_u, v_u, e (n_b), x_g, ẋ_g]``:
    ``w = [x_s, v_s, s = x_u − x_s, ṡ, d = x_g − x_u, ḋ = ẋ_g − v_u, e]`` (invertible: x_u = x_s + s,
    v_u = v_s + ṡ, x_g = x_u + d, ẋ_g = v_u + ḋ)."""
    n = 4 + n_b
    T = np.zeros((n + 2, n + 2))
    T[0, 0] = T[1, 1] = 1.0
    T[2, 2], T[2, 0] = 1.0, -1.0
    T[3, 3], T[3, 1] = 1.0, -1.0
    T[4, n], T[4, 2] = 1.0, -1.0
    T[5, n + 1], T[5, 3] = 1.0, -1.0
    for i in range(n_b):
        T[6 + i, 4 + i] = 1.0
    return T


__all__ = ["TireNetworkSimulationResult", "simulate_tire_network"]
