"""Time-domain simulation of the linear quarter car (theory §1, §3.4).

The road is taken as piecewise linear between its samples (first-order
hold), which makes the discretisation exact: no integration error beyond
rounding, at any step. Energy totals are exact quadratic forms too, so the
balance

    road work = Δ(kinetic + potential) + dissipated by c_s, c_e, c_t

closes to rounding, stiff designs included (balanced Taylor series and
doubling in relative coordinates, theory §8.2): measured ≤ 5e-13 of the energy
scale over c_e 1e2–1e7 N·s/m, m_u 0.1–100 kg, k_t 1e5–1e8 N/m, ≤ 5e-10 over
1200 random designs far beyond those. Every run checks itself against
:data:`LEDGER_RESIDUAL_BOUND` (theory §8.10).
"""

from __future__ import annotations

import contextlib
import math
import threading
from dataclasses import asdict, dataclass

import numpy as np
import scipy.linalg

from regensus.checks import (
    G_ACC,
    check_band_limited_tire_power,
    check_road_amplitude,
    check_stroke,
    check_tire_contact,
    require_finite,
    require_memory,
    require_residual,
)
from regensus.errors import ParameterError, SettingsError
from regensus.mechanics.kernel import LedgerBasis, Peak, grid_check, ledger_basis, lti_foh
from regensus.mechanics.quarter_car import OUTPUTS, STATES, QuarterCar, natural_frequencies
from regensus.quantities import QUARTER_CAR_STATE_UNITS, column_name
from regensus.roads import Road
from regensus.roads.checks import FOH_POWER_LOSS_WARN as FOH_POWER_LOSS_WARN
from regensus.roads.checks import check_number, check_sample_rate, float_array

#: Relative residual of the energy ledger [-] above which a run fails its own check (ResultCheckError).
#: Measured: ≤ 5e-13 over c_e 1e2–1e7 N·s/m × m_u 0.1–100 kg × k_t 1e5–1e8 N/m at 1 kHz (≤ 4e-12 for
#: 600 s runs), ≤ 5e-10 over 1200 random designs (m_s 10–1e4 kg, m_u 0.1–300 kg, k 1e2–1e8 N/m,
#: c 1–1e7 N·s/m, inerter, c_t, 200 Hz–20 kHz, six roads): the bound leaves a factor ~2000 (theory §8.10).
LEDGER_RESIDUAL_BOUND = 1e-6
#: ‖Ā_b τ‖₁ (Ā balanced) at which the Taylor series of the step and of the ledger integrals are
#: evaluated before doubling to h (see :func:`doubling_plan`) [-]
LEDGER_STEP_NORM = 0.5
#: Terms of the Taylor series at ‖Ā_b τ‖₁ <= 0.5: the first left out is below 0.5^18 / 18! < 1e-21 [-]
_TAYLOR_TERMS = 17
#: Bytes a run holds per sample: time and road (8 + 8), states (32), outputs (40), and the road's
#: synthesis and sampling temporaries (48: the ISO 8608 inverse FFT's spectrum, phases and bins).
BYTES_PER_SAMPLE = 136
#: Bytes per sample of the table and CSV written with ``--output`` (12 columns, their formatting).
TABLE_BYTES_PER_SAMPLE = 400
#: Most samples of one run, whatever the machine: 2e8 samples hold 2e8 × :data:`BYTES_PER_SAMPLE`
#: ≈ 25 GiB. Below it, :func:`require_simulation_memory` refuses a run larger than the memory available.
#: Relative displacement [-] at which positions are rounding: the ledger's energy scale is at least the spring
#: energy of this fraction of the road's largest height (theory §8.2).
ROUNDING_DISPLACEMENT = 1e-9
MAX_SAMPLES = 200_000_000

_BLAS_PIN: dict = {"lock": threading.Lock(), "controller": None, "depth": 0, "limiter": None}


@contextlib.contextmanager
def single_thread_blas():
    """A context in which BLAS/LAPACK (OpenBLAS, MKL) run on one thread, for small-matrix code.

    A 6×6 matrix product or ``scipy.linalg`` call gains nothing from threads, and on a machine whose
    other cores are busy a threaded BLAS can stall it: a 6×6 ``scipy.linalg.expm`` measured 8 ms
    instead of 12 µs on the 2-vCPU development VM with the other core busy. The limit is
    process-wide (threadpoolctl), so nested or concurrent uses (threads) share one: it is set when
    the first enters and restored when the last leaves. The ``threadpoolctl.ThreadpoolController``
    is made once per process (~0.25 ms, what a bare ``threadpool_limits`` costs every time);
    entering and leaving then costs ~15 µs.
    """
    pin = _BLAS_PIN
    with pin["lock"]:
        if pin["depth"] == 0:
            if pin["controller"] is None:
                from threadpoolctl import ThreadpoolController

                pin["controller"] = ThreadpoolController()
            pin["limiter"] = pin["controller"].limit(limits=1, user_api="blas")
        pin["depth"] += 1
    try:
        yield
    finally:
        with pin["lock"]:
            pin["depth"] -= 1
            if pin["depth"] == 0:
                pin["limiter"].restore_original_limits()
                pin["limiter"] = None


@dataclass(frozen=True)
class EnergyLedger:
    """Energy balance of one run [J] (theory §3.4).

    :meth:`to_dataframe` is one row, so that a ``pd.concat`` of several ledgers
    gives a tidy table. Its columns end in the SI unit (no suffix when
    dimensionless; see :mod:`regensus.analysis`): ``road_work_j``,
    ``stored_change_j``, ``dissipated_damper_j``, ``dissipated_motor_j``,
    ``dissipated_tire_j``, ``residual_j``, ``relative_residual``. These are also
    the keys of :meth:`to_dict`.
    """

    road_work_j: float  #: ∫ F_tire ẋ_g dt, work done by the road on the tire
    stored_change_j: float  #: Δ(kinetic + potential), inerter flywheel included
    dissipated_damper_j: float  #: ∫ c_s (ẋ_u − ẋ_s)² dt
    dissipated_motor_j: float  #: ∫ c_e (ẋ_u − ẋ_s)² dt (harvestable)
    dissipated_tire_j: float  #: ∫ c_t (ẋ_g − ẋ_u)² dt
    residual_j: float  #: road work − stored change − dissipated
    #: largest potential energy held in one spring at a sample, ½ k_t max x_t² or ½ k_s max x_1² [J];
    #: part of the energy scale of :attr:`relative_residual` (not a column of the table)
    peak_spring_energy_j: float = 0.0

    @property
    def relative_residual(self) -> float:
        """|residual| divided by the run's energy scale [-]: the largest of |road work|, |stored change|,
        the energy dissipated (a free decay has no road work) and :attr:`peak_spring_energy_j` (a run
        whose springs exchange far more energy with the road than it keeps or dissipates resolves its
        net terms only to rounding of that exchange)."""
        scale = max(
            abs(self.road_work_j),
            abs(self.stored_change_j),
            self.dissipated_damper_j + self.dissipated_motor_j + self.dissipated_tire_j,
            self.peak_spring_energy_j,
            1e-300,
        )
        return abs(self.residual_j) / scale

    def to_dict(self) -> dict:
        from dataclasses import asdict

        d = asdict(self)
        del d["peak_spring_energy_j"]
        d["relative_residual"] = self.relative_residual
        return d

    def to_dataframe(self):
        """One row: the ledger's terms [J] and ``relative_residual`` [-]."""
        import pandas as pd

        return pd.DataFrame([self.to_dict()])


@dataclass(frozen=True)
class SimulationResult:
    """Signals of a time-domain run.

    Arrays have the time (sample) axis first: ``time_s`` and ``road_m`` are
    ``(N,)``, ``states`` is ``(N, 4)`` in :data:`STATES` order and ``outputs`` is
    ``(N, 5)`` in :data:`OUTPUTS` order. ``result[name]`` is one signal, ``(N,)``.

    :meth:`to_dataframe` names its columns by the unit-suffix rule
    (:func:`regensus.quantities.column_name`): ``time_s``, ``road_m``,
    ``x_s_m``, ``v_s_m_s``, ``x_u_m``, ``v_u_m_s``, ``body_acceleration_m_s2``,
    ``tire_deflection_m``, ``suspension_stroke_m``, ``tire_load_n``,
    ``damper_force_n``, ``power_motor_w``.
    """

    time_s: np.ndarray  #: [s]
    road_m: np.ndarray  #: road displacement x_g [m]
    states: np.ndarray  #: x_s [m], v_s [m/s], x_u [m], v_u [m/s]
    outputs: np.ndarray  #: BA [m/s²], DTD [m], SWS [m], tire load [N], damper force [N]
    energy: EnergyLedger
    c_e: float  #: EM damping used [N·s/m]
    c_s: float  #: passive damping used [N·s/m]
    c_t: float  #: tire damping used [N·s/m]
    label: str = ""
    road: str = ""  #: description of the road input

    @property
    def road_velocity_m_s(self) -> np.ndarray:
        """Road velocity [m/s]: the slope of the segment starting at each sample (the last repeats)."""
        v = np.empty_like(self.road_m)
        v[:-1] = np.diff(self.road_m) / np.diff(self.time_s)
        v[-1] = v[-2]
        return v

    def __getitem__(self, name: str) -> np.ndarray:
        if name in OUTPUTS:
            return self.outputs[:, list(OUTPUTS).index(name)]
        if name in STATES:
            return self.states[:, STATES.index(name)]
        if name in ("power_motor_w", "power_damper_w"):
            c = self.c_e if name == "power_motor_w" else self.c_s
            return c * (self.states[:, 3] - self.states[:, 1]) ** 2
        raise KeyError(
            f"unknown signal '{name}'; signals: {', '.join((*STATES, *OUTPUTS, 'power_motor_w', 'power_damper_w'))}"
        )

    def rms(self, name: str) -> float:
        """RMS of signal ``name`` over the run, in the signal's unit: ``√(mean(y²))`` over the samples."""
        return float(np.sqrt(np.mean(self[name] ** 2)))

    @property
    def mean_power_motor_w(self) -> float:
        """Mean power absorbed by c_e over the run, exact from the ledger [W]."""
        return self.energy.dissipated_motor_j / (self.time_s[-1] - self.time_s[0])

    def to_dataframe(self):
        """One row per sample: ``time_s``, ``road_m``, the states, the outputs and ``power_motor_w``, unit-suffixed."""
        import pandas as pd

        cols = {"time_s": self.time_s, "road_m": self.road_m}
        cols.update({column_name(s, QUARTER_CAR_STATE_UNITS[s]): self.states[:, i] for i, s in enumerate(STATES)})
        cols.update({column_name(o, OUTPUTS[o][0]): self.outputs[:, i] for i, o in enumerate(OUTPUTS)})
        cols["power_motor_w"] = self["power_motor_w"]
        return pd.DataFrame(cols)

    def plot(self, outputs=("body_acceleration", "tire_deflection", "suspension_stroke"), axes=None):
        from regensus.plotting import plot_time_series

        return plot_time_series([self], outputs=outputs, axes=axes)


def _augmented(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    n = A.shape[0]
    Ab = np.zeros((n + 2, n + 2))
    Ab[:n, :n], Ab[:n, n:] = A, B
    Ab[n, n + 1] = 1.0  # ġ = s, ṡ = 0 inside an interval
    return Ab


@dataclass(frozen=True)
class DoublingPlan:
    """``exp(Āτ)`` of a balanced ``Ā`` at ``τ = h / 2^k`` and its ``k`` doublings up to ``h`` (see
    :func:`doubling_plan`): the transition matrix of a step and the ledger integrals share them."""

    d: np.ndarray  #: balancing ``Ā_b = D⁻¹ Ā D``, ``D = diag(d)`` (powers of 2)
    tau: float  #: the smallest interval τ [s]
    X: np.ndarray  #: ``Ā_b τ``
    psi: tuple[np.ndarray, ...]  #: ``Ψ_i = exp(Ā_b 2^i τ) − I``, i = 0 … k


def doubling_plan(Ab: np.ndarray, h: float) -> DoublingPlan:
    """Balance ``Ā`` and evaluate ``Ψ = exp(Ā_b τ) − I`` at ``τ = h / 2^k``, ``‖Ā_b τ‖₁ <=``
    :data:`LEDGER_STEP_NORM`, by its Taylor series, then ``Ψ(2τ) = 2Ψ + Ψ²`` up to ``h``.

    Balancing (``scipy.linalg.matrix_balance``, a diagonal of powers of 2: exact) brings ``‖Ā_b‖``
    near the spectral radius, instead of the stiffness-over-mass entries of the raw matrix, so few
    doublings are needed. Keeping ``Φ = I + Ψ`` as ``Ψ`` keeps the slow dynamics of a stiff design,
    whose part of ``Φ(τ)`` differs from ``I`` by far less than ``I``, from being rounded away: a
    squaring ``Φ²`` would turn that rounding into an error ``2^k ε`` of ``Φ(h)`` (with the
    default ``scipy.linalg.expm`` of the raw matrix, a 1-g wheel on a 1e10 N/m tire lost 7e-4
    of its energy per run).
    """
    Ab_b, (d, _) = scipy.linalg.matrix_balance(Ab, permute=False, separate=True)
    norm = float(np.linalg.norm(Ab_b, 1)) * h
    k = max(0, math.ceil(math.log2(norm / LEDGER_STEP_NORM))) if norm > LEDGER_STEP_NORM else 0
    tau = h / 2.0**k
    X = Ab_b * tau
    psi = X.copy()
    term = X.copy()
    for j in range(2, _TAYLOR_TERMS + 2):  # terms fall by >= 2j at ‖X‖ <= 0.5
        term = term @ X / j
        psi = psi + term
    psis = [psi]
    for _ in range(k):
        psis.append(2.0 * psis[-1] + psis[-1] @ psis[-1])
    return DoublingPlan(d, tau, X, tuple(psis))


def transition_matrix(plan: DoublingPlan) -> np.ndarray:
    """``exp(Ā h) = I + D Ψ_k D⁻¹``."""
    return np.eye(plan.d.size) + plan.psi[-1] * np.outer(plan.d, 1.0 / plan.d)


def interval_covariance(plan: DoublingPlan, S: np.ndarray) -> np.ndarray:
    """``G = ∫_0^h exp(Āτ) S exp(Āᵀτ) dτ`` by a Taylor series at ``τ`` and ``k`` doublings.

    With ``S = Σ_k w_k w_kᵀ``, every energy total ``Σ_k ∫ w(t)ᵀ Q w(t) dt``
    over the run equals ``Σ Q ∘ G``: one integral for all ledger terms.

    At ``τ``: ``G(τ) = Σ_j τ^{j+1} L^j(S) / (j + 1)!`` with ``L(Y) = Ā_b Y + Y Ā_bᵀ``
    (``‖L τ‖ <= 1``: the terms fall by ``>= j + 1``); then, with ``Φ = I + Ψ``,
    ``G(2τ) = G + Φ G Φᵀ = 2G + ΨG + (ΨG)ᵀ + ΨGΨᵀ``. No ``exp(−Āτ)`` is formed, unlike
    Van Loan's block exponential ``expm([[−Ā, S], [0, Āᵀ]] h)``, whose ``exp(−Ā h)``
    grows like ``exp(ρ(Ā) h)`` for a stiff design (heavy damping or a stiff tire on a light
    wheel, ρ h ~ 1e4 at 1 kHz) and left the ledger as a difference of huge numbers
    (a mean motor power of 1e30 W). ``S`` is scaled to unit size first (``G`` is linear in
    it). Cost: ~2 k + 40 products of 6×6 matrices per run (k ≈ log2(ρ h) + 1 ≤ ~35), not per
    sample.
    """
    dd = np.outer(plan.d, plan.d)
    S_b = S / dd  # D⁻¹ S D⁻¹
    scale = float(np.max(np.abs(S_b)))
    if scale == 0.0:
        return np.zeros_like(S)
    X = plan.X
    G = S_b * (plan.tau / scale)
    term = G.copy()
    for j in range(2, _TAYLOR_TERMS + 2):
        term = (X @ term + term @ X.T) / j
        G = G + term
    for psi in plan.psi[:-1]:
        PG = psi @ G
        G = 2.0 * G + PG + PG.T + PG @ psi.T
    return 0.5 * (G + G.T) * (scale * dd)


def simulate_samples(
    model: QuarterCar, time_s, road_m, x0=None, tire_damping_frequency=None, road_description: str = ""
) -> SimulationResult:
    """Simulate the quarter car driven by sampled road displacement.

    Parameters
    ----------
    model : QuarterCar
        The quarter car.
    time_s : array_like
        Sample times [s], 1-D, uniformly spaced and increasing, at least 2.
    road_m : array_like
        Road displacement ``x_g`` [m] at ``time_s``, the same shape. It is taken
        as piecewise linear between samples.
    x0 : array_like, optional
        Initial state ``[x_s, v_s, x_u, v_u]`` [m, m/s, m, m/s] at ``time_s[0]``.
        Default: at rest in static equilibrium on the road, ``[x_g0, 0, x_g0, 0]``.
    tire_damping_frequency : float, optional
        Frequency [Hz] at which the tire-damping law ``c_t(f)`` is frozen. Required
        with the law, ignored for a constant ``c_t``.
    road_description : str, default ""
        Description of the road, carried by the result.

    Returns
    -------
    SimulationResult
        States ``(N, 4)`` and outputs ``(N, 5)`` at the sample times, and the
        run's :class:`EnergyLedger` [J].

    Raises
    ------
    ParameterError
        For a ``model`` that is not a :class:`QuarterCar`.
    SettingsError
        For arrays of different shapes or fewer than 2 samples, samples that are
        not numbers or not finite, a grid that is not uniform and increasing, a
        bad ``x0``, a ``tire_damping_frequency`` that is not a number > 0 Hz, the law without
        ``tire_damping_frequency``, or more samples than the memory available holds.
    ResultCheckError
        When a state, an output or a ledger term is not finite, or the ledger's
        relative residual exceeds :data:`LEDGER_RESIDUAL_BOUND`.

    Warns
    -----
    PlausibilityWarning
        When the peak dynamic tire load exceeds the static load ``(m_s + m_u) g``
        (the tire would leave the road) or the peak stroke exceeds a typical travel
        (:data:`regensus.checks.TYPICAL_TRAVEL_M`).

    Notes
    -----
    With the road piecewise linear (first-order hold), the augmented state
    ``z = [x, g, s]`` (state, road height at the step's start, road slope) obeys
    ``ż = Ā z`` with ``Ā = [[A, B], [0, E]]`` and ``E = [[0, 1], [0, 0]]``. One step
    is ``x_{k+1} = Φ z_k`` with ``Φ = expm(Ā h)[:4]``, exact at any step ``h``.
    The ledger totals ``Σ_k ∫ zᵀ Q z dt`` are exact too, from one Van Loan block
    exponential at ``h / 2^k`` and ``k`` doublings (stable for stiff designs), with
    ``Φ`` and the sums formed in the relative coordinates of the damper and the tire
    (no cancellation when the wheel follows the body or the road), so that

    ``road work = Δ(kinetic + potential) + ∫ (c_s + c_e)(ẋ_u − ẋ_s)² dt + ∫ c_t (ẋ_g − ẋ_u)² dt``

    closes to rounding; the run checks it against :data:`LEDGER_RESIDUAL_BOUND`.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §1.1 (model), §3.4 (energy balance).
    """
    _check_model(model)
    require_linear_damper(model)
    tdf = _tire_damping_frequency(tire_damping_frequency)
    t = float_array("time_s", time_s)
    g = np.ascontiguousarray(float_array("road_m", road_m))
    if t.ndim != 1 or t.shape != g.shape or t.size < 2:
        raise SettingsError("time and road must be 1-D arrays of the same length (>= 2)")
    require_memory(
        t.size * (BYTES_PER_SAMPLE - 16.0), "the simulation", "shorten the run or lower the sample rate"
    )  # time and road are given
    finite, deviation, h = grid_check(t, g)
    if not finite:
        raise SettingsError("time and road samples must be finite (no NaN or inf)")
    if h <= 0 or deviation > 1e-6 * h:
        raise SettingsError("time samples must be uniformly spaced and increasing")
    x_init = np.array([g[0], 0.0, g[0], 0.0]) if x0 is None else float_array("x0", x0)
    if x_init.shape != (4,) or not np.all(np.isfinite(x_init)):
        raise SettingsError("x0 must be 4 finite numbers [x_s, v_s, x_u, v_u]")
    ct = float(model.tire_damping(tdf))
    A, B, C, D = model.state_space(tdf if model.params.c_t == "law" else None)
    n = A.shape[0]
    # Ā in the ledger basis w = T z (LedgerBasis: motions across the damper and the tire); Φ is computed
    # there (balanced, by doubling) and mapped back: an exponential of the absolute-coordinate Ā errs, for
    # a stiff damper or tire, in the small relative motion that the ledger measures
    with single_thread_blas():  # 6×6 products, matrix_balance and inv: no BLAS threads (see its docstring)
        T = ledger_basis()
        T_inv = np.linalg.inv(T)
        Aw = T @ _augmented(A, B) @ T_inv
        Yc = np.ascontiguousarray(np.hstack([C, D]))
        what = f"simulation of {model.label or 'the quarter car'}"
        require_finite({"state matrix": Aw, "output matrix": Yc}, what)
        with np.errstate(all="ignore"):  # overflow is caught by the checks below
            plan = doubling_plan(Aw, h)
            Phi = np.ascontiguousarray((T_inv @ transition_matrix(plan) @ T)[:n])
        require_finite({"transition matrix": Phi}, what)
        N = g.size
        X = np.empty((N, n))
        Y = np.empty((N, C.shape[0]))
        S = np.zeros((n + 2, n + 2))
        peaks = np.zeros(len(Peak))
        lti_foh(Phi, Yc, x_init, g, h, X, Y, S, peaks)
        S = np.triu(S) + np.triu(S, 1).T

        p = model.params
        # ledger totals in the basis of the kernel's S: G_w = ∫ exp(Ā_w τ) S exp(Ā_wᵀ τ) dτ
        with np.errstate(all="ignore"):
            G = interval_covariance(plan, S)
    L = LedgerBasis
    tire_force = np.zeros(n + 2)  # F_t = k_t (x_g − x_u) + c_t (ẋ_g − ẋ_u)
    tire_force[L.tire_deflection], tire_force[L.tire_deflection_rate] = p.k_t, ct
    road_rate = np.zeros(n + 2)  # ẋ_g = (ẋ_g − ẋ_u) + (ẋ_u − ẋ_s) + ẋ_s
    road_rate[[L.v_s, L.stroke_rate, L.tire_deflection_rate]] = 1.0

    out = list(OUTPUTS)
    with np.errstate(all="ignore"):  # overflow is caught by the checks below
        # ∫ F_t ẋ_g dt; a road whose every slope is 0 does no work, exactly (not to rounding)
        road_work = float(tire_force @ G @ road_rate) if peaks[Peak.slope] > 0.0 else 0.0
        rel = float(G[L.stroke_rate, L.stroke_rate])
        tire = ct * float(G[L.tire_deflection_rate, L.tire_deflection_rate])
        stored = float(model.energy_stored(X[-1], g[-1]) - model.energy_stored(X[0], g[0]))
        c_e = p.em_damping
        # the kernel's peaks cover the intervals' starts; the last sample is added here
        peak_stroke = max(peaks[Peak.stroke], abs(Y[-1, out.index("suspension_stroke")]))  # numpy floats: inf,
        peak_tire = max(peaks[Peak.tire_deflection], abs(Y[-1, out.index("tire_deflection")]))  # not OverflowError
        ledger = EnergyLedger(
            road_work,
            stored,
            p.c_s * rel,
            c_e * rel,
            tire,
            road_work - stored - (p.c_s + c_e) * rel - tire,
            # energy scale: the largest spring energy, and at least that of a displacement of 1e-9 of the
            # road's largest height (a flat road at an offset moves nothing: every term is then rounding)
            float(
                0.5
                * max(
                    p.k_t * peak_tire**2,
                    p.k_s * peak_stroke**2,
                    (p.k_s + p.k_t) * (ROUNDING_DISPLACEMENT * float(np.max(np.abs(g)))) ** 2,
                )
            ),
        )
    _check_signals(S, X, Y, Yc @ T_inv, peaks, what)
    require_finite({f"energy ledger {k}": v for k, v in asdict(ledger).items()}, what)
    require_ledger_bound(ledger.relative_residual, A, h, what)
    static_load = (p.m_s + p.m_u) * G_ACC
    if p.k_t * peak_tire + ct * peaks[Peak.tire_deflection_rate] > static_load:  # bounds |F_t|: look closer
        check_tire_contact(float(np.max(np.abs(Y[:, out.index("tire_load")]))), static_load, what)
    check_stroke(float(peak_stroke), what)
    return SimulationResult(t, g, X, Y, ledger, c_e, p.c_s, ct, model.label, road_description)


def require_ledger_bound(relative_residual: float, A: np.ndarray, h: float, what: str) -> None:
    """:class:`~regensus.errors.ResultCheckError` when a run's ledger residual exceeds
    :data:`LEDGER_RESIDUAL_BOUND`, naming the model's fastest mode (of the state matrix ``A``) and the step ``h`` [s]."""
    if relative_residual <= LEDGER_RESIDUAL_BOUND:
        return
    f_fast = float(np.max(np.abs(np.linalg.eigvals(A)))) / (2 * np.pi)
    require_residual(
        relative_residual,
        LEDGER_RESIDUAL_BOUND,
        what,
        f"its fastest mode ({f_fast:.3g} Hz) is beyond what a step of {h:.3g} s resolves in floating point; "
        "raise the sample rate or bring the parameters back towards physical values",
    )


def require_linear_damper(model: QuarterCar) -> None:
    """:class:`ParameterError` for a model with friction, an asymmetric or blow-off damper or stops: the exact
    stepping is linear; those run in :func:`regensus.mechanics.nonlinear.simulate_nonlinear` (theory §10.2)."""
    if not model.params.damper_is_linear:
        raise ParameterError(
            "simulate steps the linear model exactly, but the damper has friction, an asymmetric or blow-off "
            "damper or stops: use regensus.mechanics.nonlinear.simulate_nonlinear (the CLI's simulate does)"
        )


def _check_model(model) -> None:
    if not isinstance(model, QuarterCar):
        raise ParameterError(
            f"model must be a QuarterCar, got {type(model).__name__}; build one with QuarterCar.from_preset(name)"
        )


def _tire_damping_frequency(value, hi: float | None = None) -> float | None:
    """A given tire-damping frequency [Hz] as a float in (0, hi], or None."""
    if value is None:
        return None
    return check_number("tire_damping_frequency", value, lo=0.0, strict=True, unit="Hz", hi=hi)


def _check_signals(S: np.ndarray, X: np.ndarray, Y: np.ndarray, Yw: np.ndarray, peaks: np.ndarray, what: str) -> None:
    """Raise ResultCheckError if a state or an output is not finite, without a pass over the arrays.

    ``S = Σ w wᵀ`` (ledger basis) bounds every |w_i| by √S_ii, hence every output |y| = |Yw w| by
    ``‖Yw‖_∞ max √S_ii`` and every state by ``‖T⁻¹‖_∞ max √S_ii`` (≤ 3 max √S_ii); the last sample,
    which is not in S, is checked directly. Only when this bound is not finite are the arrays scanned,
    to name what is not.
    """
    with np.errstate(all="ignore"):
        w_max = math.sqrt(float(np.max(np.diag(S)))) if np.all(np.isfinite(S)) else math.inf
        bound = max(float(np.max(np.sum(np.abs(Yw), axis=1))), 3.0) * w_max
    if math.isfinite(bound) and bound < 1e300 and np.all(np.isfinite(X[-1])) and np.all(np.isfinite(peaks)):
        return
    require_finite({"states": X, "outputs": Y}, what)


def simulate(
    model: QuarterCar,
    road: Road,
    duration_s: float,
    sample_rate_hz: float = 1000.0,
    x0=None,
    tire_damping_frequency=None,
) -> SimulationResult:
    """Simulate the quarter car on a road.

    Parameters
    ----------
    model : QuarterCar
        The quarter car.
    road : Road
        Road input, sampled at the simulation's times (see :mod:`regensus.roads`).
    duration_s : float
        Duration [s], > 0.
    sample_rate_hz : float, default 1000.0
        Sample rate [Hz], > 0 and above twice the road's highest frequency.
    x0 : array_like, optional
        Initial state ``[x_s, v_s, x_u, v_u]`` [m, m/s, m, m/s]. Default: at rest
        in static equilibrium on the road.
    tire_damping_frequency : float, optional
        Frequency [Hz] at which the tire-damping law ``c_t(f)`` is frozen. Default:
        the road's own excitation frequency when it has one (a sine), otherwise
        the model's undamped wheel-hop frequency, where tire damping matters most
        (the "simple option" of theory §1.2). The value used is
        :attr:`SimulationResult.c_t`.

    Returns
    -------
    SimulationResult
        ``N = round(duration_s · sample_rate_hz) + 1`` samples from ``t = 0``.

    Raises
    ------
    ParameterError
        For a ``model`` that is not a :class:`QuarterCar`.
    SettingsError
        For a ``road`` that is not a :class:`~regensus.roads.Road`, a
        ``tire_damping_frequency`` that is not a number > 0, a duration or sample
        rate that is not a number > 0, a run of fewer
        than 3 or more than :data:`MAX_SAMPLES` samples or more than the memory
        available holds (:func:`require_simulation_memory`, checked before anything
        is allocated), or a road with content above the Nyquist frequency.
    ResultCheckError
        As :func:`simulate_samples`.

    Warns
    -----
    PlausibilityWarning
        As :func:`simulate_samples`, and when the road's amplitude exceeds
        :data:`regensus.checks.MAX_PLAUSIBLE_ROAD_AMPLITUDE_M`.

    Notes
    -----
    Exact first-order-hold stepping of ``ẋ = A x + B [x_g, ẋ_g]ᵀ``; see
    :func:`simulate_samples`.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §1.1 (model), §1.2 (tire damping), §3.4 (energy balance).
    """
    _check_model(model)
    require_linear_damper(model)
    t, g, tire_damping_frequency = road_samples(model, road, duration_s, sample_rate_hz, tire_damping_frequency)
    res = simulate_samples(model, t, g, x0, tire_damping_frequency, road.describe())
    check_synthesised_band(road, res.energy.dissipated_tire_j / float(t[-1] - t[0]))
    return res


def check_synthesised_band(road: Road, power_tire_w: float, what: str | None = None) -> None:
    """The band-limited tire-damping warning of a run on a synthesised ISO 8608 road (one or two tracks): its
    content stops at ``n_max u`` (below the Nyquist frequency: the sample rate is checked first), which sets the
    tire dampers' mean power ``power_tire_w`` [W] (theory §2, "Band-limited tire damping"). Other roads pass."""
    band = getattr(road, "band", None)
    u = getattr(road, "speed", None)
    if band is None or not isinstance(getattr(road, "road_class", None), str) or not isinstance(u, float | int):
        return
    f_top = float(band[1]) * float(u)
    check_band_limited_tire_power(
        power_tire_w, None, float(band[1]), f_top, what or f"simulation on the {road.describe()}"
    )


def road_samples(model: QuarterCar, road: Road, duration_s: float, sample_rate_hz: float, tire_damping_frequency=None):
    """``(t, x_g, tire_damping_frequency)`` of a run of ``model`` on ``road``: the checks every quarter-car run
    shares, then the road sampled at ``t = arange(N) / sample_rate_hz`` [s].

    Refuses (:class:`SettingsError`) a ``road`` that is not a :class:`~regensus.roads.Road`, a bad duration or
    sample rate or too many samples (:func:`require_simulation_memory`, before anything is allocated), and road
    content above the Nyquist frequency; freezes a ``c_t(f)`` law at the road's frequency or the wheel hop (theory
    §1.2); warns for a road amplitude beyond the plausible and when the first-order hold loses more than
    :data:`FOH_POWER_LOSS_WARN` of the power at the sine's frequency or, for other roads, near the wheel hop
    (sinc⁴(f/fs); :func:`~regensus.roads.checks.check_sample_rate`, shared with routes and vehicle runs).
    """
    if not isinstance(road, Road):
        raise SettingsError(
            f"road must be a Road (regensus.roads: Sine, ISO8608Road, …, or parse_road('sine:3:0.01')), "
            f"got {type(road).__name__}"
        )
    tire_damping_frequency = _tire_damping_frequency(tire_damping_frequency)
    N = require_simulation_memory(duration_s, sample_rate_hz)
    f_sine = road.dominant_frequency
    f_hop = wheel_hop_frequency_hz(model)
    what = f"simulation on the {road.describe()}"
    check_sample_rate(sample_rate_hz, road.max_frequency, what, key_frequency_hz=f_sine or f_hop, sine=bool(f_sine))
    if model.params.c_t == "law" and tire_damping_frequency is None:
        tire_damping_frequency = f_sine if f_sine is not None else f_hop
    if road.amplitude_m is not None:
        check_road_amplitude(road.amplitude_m, what)
    t = np.arange(N) / sample_rate_hz
    return t, road.sample(t), tire_damping_frequency


def wheel_hop_frequency_hz(model) -> float:
    """The wheel-hop frequency [Hz] of a quarter car (its second undamped mode), or the highest of a half or full
    car's corners, ``√((k_s + k_t) / (m_u + b)) / 2π`` at the wheel (the body held still): where a broadband
    road's harvest is made, the key frequency of :func:`~regensus.roads.checks.check_sample_rate`."""
    with np.errstate(all="ignore"):  # parameters beyond floating point: the run's own checks refuse them
        if hasattr(model, "corner_rates"):  # a Vehicle (half or full car)
            r = model.corner_rates()
            return float(np.max(np.sqrt((r["k_s"] + r["k_t"]) / (r["m_u"] + r["b"])))) / (2.0 * math.pi)
        p = model.params
        return float(natural_frequencies(p.m_s, p.m_u, p.k_s, p.k_t, p.inertance)[1])


def require_simulation_memory(duration_s: float, sample_rate_hz: float, table: bool = False) -> int:
    """The number of samples of a run, refused before anything is allocated if it is too large.

    Parameters
    ----------
    duration_s : float
        Duration [s], > 0.
    sample_rate_hz : float
        Sample rate [Hz], > 0.
    table : bool, default False
        Whether the samples will also be written as a table (``--output``):
        :data:`TABLE_BYTES_PER_SAMPLE` more per sample.

    Returns
    -------
    int
        ``N = round(duration_s · sample_rate_hz) + 1``.

    Raises
    ------
    SettingsError
        For a duration or sample rate that is not a finite number > 0, fewer than 3
        or more than :data:`MAX_SAMPLES` samples, or more memory
        (``N`` × :data:`BYTES_PER_SAMPLE`) than :func:`regensus.checks.memory_budget_bytes`.
    """
    d = check_number("duration", duration_s, lo=0.0, strict=True, unit="s")
    fs = check_number("sample rate", sample_rate_hz, lo=0.0, strict=True, unit="Hz")
    n_float = d * fs
    if not n_float < MAX_SAMPLES:
        raise SettingsError(
            f"{n_float:.4g} samples is more than {MAX_SAMPLES}: shorten the run or lower the sample rate"
        )
    N = int(round(n_float)) + 1
    if N > MAX_SAMPLES:
        raise SettingsError(f"{N} samples is more than {MAX_SAMPLES}: shorten the run or lower the sample rate")
    if N < 3:
        raise SettingsError("the run must have at least 3 samples: raise the sample rate or the duration")
    per_sample = BYTES_PER_SAMPLE + (TABLE_BYTES_PER_SAMPLE if table else 0)
    require_memory(
        float(N) * per_sample,
        f"a run of {N} samples ({d:g} s at {fs:g} Hz)",
        "shorten the run or lower the sample rate",
    )
    return N
