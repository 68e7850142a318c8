"""Exact time stepping of the half and full car, with the energy ledger per corner (theory §9.3).

The road under each corner is piecewise linear between its samples (first-order hold), as for the
quarter car (theory §8.1–§8.2): the augmented state ``z = [x, g, ṡ_g]`` (state, the corners' road heights
at the interval's start, their slopes over it) obeys ``ż = Ā z``, so one step ``x_{k+1} = Φ z_k`` with
``Φ = expm(Ā h)[:2n]`` is exact at any step. Every energy total is an exact quadratic form of the
intervals, ``Σ Q ∘ G`` with ``G = ∫_0^h e^{Āτ} S e^{Āᵀτ} dτ`` and ``S = Σ_k w_k w_kᵀ`` over the
augmented states in relative coordinates (strokes, tire deflections and their rates), so that

    road work = Δ(stored) + Σ_corners ∫ (c_s + c_e) ṡ² dt + ∫ c_t ḋ² dt

closes to rounding; each run checks it against :data:`LEDGER_RESIDUAL_BOUND`.

Two paths compute the same run. The fast one (``method="modal"``) steps in a real modal basis of ``Φ``
(2×2 blocks: four multiply-adds per pair and step), forms the input terms, the peaks and the second moments
``Σ ζ ζᵀ`` of ``ζ = [ξ, u]`` by BLAS products over blocks of samples, and takes ``Σ ξ ξᵀ`` from the exact
Stein identity of the recursion instead of summing it. The exact-basis one (``method="exact-basis"``) steps
the state densely and sums the augmented state in relative coordinates (no cancellation when a wheel follows
its body or its road closely, as the quarter car's kernel does); it runs when ``Φ`` is too close to defective
for a modal basis, or when the fast path's ledger fails its check. States and outputs are formed on first
access (:class:`VehicleSimulationResult`), or in the run's one pass with ``arrays=True`` (one BLAS product
each per block); RMS values and the summary come from the second moments.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
import scipy.linalg

from regensus.checks import (
    G_ACC,
    check_road_amplitude,
    check_stroke,
    check_tire_contact,
    require_finite,
    require_memory,
)
from regensus.errors import ParameterError, SettingsError
from regensus.mechanics.time_domain import (
    LEDGER_RESIDUAL_BOUND,
    MAX_SAMPLES,
    ROUNDING_DISPLACEMENT,
    doubling_plan,
    interval_covariance,
    require_ledger_bound,
    single_thread_blas,
    transition_matrix,
    wheel_hop_frequency_hz,
)
from regensus.mechanics.vehicle import Vehicle
from regensus.mechanics.vehicle_kernel import (
    column_absmax,
    columns_absmax,
    grid_road_check,
    modal_pairs_block,
    road_rows,
    vehicle_foh_block,
)
from regensus.quantities import column_name
from regensus.roads import Road
from regensus.roads.checks import check_number, check_sample_rate, float_array
from regensus.roads.two_track import TwoTrackISORoad, as_two_track

#: Samples per block: the kernel fills a block of ledger-basis rows, then one BLAS product adds them to
#: ``S`` and one gives the block's outputs (22 columns × 2048 rows = 360 KiB, in the L2 cache).
BLOCK_SAMPLES = 2048
#: Bytes of the two-track synthesis per sample, beyond the road it returns: the FFT's real output and
#: complex spectrum of one column at a time [B].
SYNTHESIS_BYTES_PER_SAMPLE = 24


# ----------------------------------------------------------------------------- exact interval integrals
# ----------------------------------------------------------------------------- layout
def ledger_basis(vehicle: Vehicle) -> np.ndarray:
    """``T`` with ``w = T z``: the augmented state ``z = [q_body, z_u, q̇_body, ż_u, g, ṡ_g]`` in relative
    coordinates ``w = [q_body, s, q̇_body, ṡ, d, ḋ]`` (strokes ``s = G q``, tire deflections ``d = g − z_u``
    and their rates), the basis of the kernel's rows (:func:`~regensus.mechanics.vehicle_kernel.vehicle_foh_block`)."""
    n, m = len(vehicle.dofs), len(vehicle.corners)
    nb = n - m
    G = vehicle.stroke_map()
    T = np.eye(2 * n + 2 * m)
    for half in (0, n):  # positions, then rates
        T[half + nb : half + n, half : half + n] = G
    T[2 * n :, :] = 0.0
    T[2 * n : 2 * n + m, 2 * n : 2 * n + m] = np.eye(m)  # d = g − z_u
    T[2 * n : 2 * n + m, nb:n] = -np.eye(m)
    T[2 * n + m :, 2 * n + m :] = np.eye(m)  # ḋ = ṡ_g − ż_u
    T[2 * n + m :, n + nb : 2 * n] = -np.eye(m)
    return T


def _augmented(A: np.ndarray, B: np.ndarray, m: int) -> np.ndarray:
    n2 = A.shape[0]
    Ab = np.zeros((n2 + 2 * m, n2 + 2 * m))
    Ab[:n2, :n2], Ab[:n2, n2:] = A, B
    Ab[n2 : n2 + m, n2 + m :] = np.eye(m)  # ġ = ṡ_g, and ṡ_g is constant inside an interval
    return Ab


def bytes_per_sample(vehicle: Vehicle, road_given: bool = True) -> int:
    """Bytes a run holds per sample: states and outputs, plus time, road and synthesis when it makes the road."""
    n2, m, ny = 2 * len(vehicle.dofs), len(vehicle.corners), len(vehicle.outputs)
    extra = 0 if road_given else 8 * (1 + m) + SYNTHESIS_BYTES_PER_SAMPLE
    return 8 * (n2 + ny) + extra


def static_corner_loads(vehicle: Vehicle) -> np.ndarray:
    """Static tire load per corner ``(m_s share + m_u) g`` [N] (twice a corner's for the half car)."""
    p = vehicle.params
    scale = 1.0 if vehicle.model == "full" else 2.0
    # the masses only (not the corner's rates, which a c_t(f) law on the random road does not have)
    share = np.array([scale * (p.static_corner_mass(c[0]) + getattr(p, f"m_u_{c[0]}")) for c in vehicle.corners])
    return share * G_ACC


# ----------------------------------------------------------------------------- results
@dataclass(frozen=True)
class VehicleEnergyLedger:
    """Energy balance of a half- or full-car run [J], per corner and in total (theory §9.3).

    The per-corner arrays are in corner order (:attr:`corners`). ``stored_change_j`` (kinetic, spring, tire
    and anti-roll energy, inerters included) belongs to the whole vehicle; the residual is
    ``road work − stored change − dissipated``, summed over the corners.
    """

    corners: tuple[str, ...]
    road_work_j: np.ndarray  #: ∫ F_tire ẋ_g dt per corner
    dissipated_damper_j: np.ndarray  #: ∫ c_s ṡ² dt per corner
    dissipated_motor_j: np.ndarray  #: ∫ c_e ṡ² dt per corner (harvestable)
    dissipated_tire_j: np.ndarray  #: ∫ c_t ḋ² dt per corner
    stored_change_j: float
    peak_spring_energy_j: float = 0.0  #: part of the energy scale of :attr:`relative_residual`

    @property
    def total_road_work_j(self) -> float:
        return float(np.sum(self.road_work_j))

    @property
    def total_dissipated_j(self) -> float:
        return float(np.sum(self.dissipated_damper_j + self.dissipated_motor_j + self.dissipated_tire_j))

    @property
    def residual_j(self) -> float:
        """road work − stored change − dissipated [J], summed over the corners."""
        return self.total_road_work_j - self.stored_change_j - self.total_dissipated_j

    @property
    def relative_residual(self) -> float:
        """|residual| over the run's energy scale (largest of |road work|, |stored change|, dissipated, peak
        spring energy; as the quarter car's) [-]."""
        scale = max(
            abs(self.total_road_work_j),
            abs(self.stored_change_j),
            self.total_dissipated_j,
            self.peak_spring_energy_j,
            1e-300,
        )
        return abs(self.residual_j) / scale

    def to_dict(self) -> dict:
        """Totals (the quarter car's ledger keys) and ``corners`` with each corner's terms [J]."""
        return {
            "road_work_j": self.total_road_work_j,
            "stored_change_j": float(self.stored_change_j),
            "dissipated_damper_j": float(np.sum(self.dissipated_damper_j)),
            "dissipated_motor_j": float(np.sum(self.dissipated_motor_j)),
            "dissipated_tire_j": float(np.sum(self.dissipated_tire_j)),
            "residual_j": self.residual_j,
            "relative_residual": self.relative_residual,
            "corners": {
                c: {
                    "road_work_j": float(self.road_work_j[i]),
                    "dissipated_damper_j": float(self.dissipated_damper_j[i]),
                    "dissipated_motor_j": float(self.dissipated_motor_j[i]),
                    "dissipated_tire_j": float(self.dissipated_tire_j[i]),
                }
                for i, c in enumerate(self.corners)
            },
        }

    def to_dataframe(self):
        """One row per corner (``corner``, ``road_work_j``, ``dissipated_*_j``) [J]."""
        import pandas as pd

        return pd.DataFrame(
            {
                "corner": list(self.corners),
                "road_work_j": self.road_work_j,
                "dissipated_damper_j": self.dissipated_damper_j,
                "dissipated_motor_j": self.dissipated_motor_j,
                "dissipated_tire_j": self.dissipated_tire_j,
            }
        )


class _Signals:
    """The samples of a run: formed during the fast path's pass when the caller asked for them (``arrays``),
    else on first use: the states themselves (exact-basis path), or the modal recursion run again over the
    road (fast path: the same operations, so the same numbers) and mapped back, ``x = V ξ``; the outputs
    ``y = C x + D u``, block by block (single-threaded BLAS)."""

    def __init__(self, C, D, road, h, states=None, modal=None, outputs=None):
        self._C, self._D, self._g, self._h = C, D, road, h
        self._states, self._outputs, self._modal = states, outputs, modal

    def _form(self) -> None:
        N, m = self._g.shape
        n2, ny = self._C.shape[1], self._C.shape[0]
        B = min(BLOCK_SAMPLES, N)
        Z = np.empty((B, n2 + 2 * m))
        Y = np.empty((N, ny))
        with single_thread_blas():
            if self._states is None:  # fast path: run the modal recursion again, map ζ = [ξ, u] to x and y
                modal, GammaT, xi0 = self._modal
                V = modal[0]
                X = np.empty((N, n2))
                R = np.empty((B, n2))
                VT = np.ascontiguousarray(V.T)
                YzT, nu = _output_map(self._C, self._D, V)
                xi = xi0.copy()
                for k0 in range(0, N, BLOCK_SAMPLES):
                    k1 = min(N, k0 + BLOCK_SAMPLES)
                    _modal_steps(modal, GammaT, xi, self._g, self._h, k0, k1, Z, R, np.zeros(m))
                    np.matmul(Z[: k1 - k0, :n2], VT, out=X[k0:k1])
                    np.matmul(Z[: k1 - k0, :nu], YzT, out=Y[k0:k1])
                self._states = X
            else:
                X = self._states
                CT, DT = np.ascontiguousarray(self._C.T), np.ascontiguousarray(self._D.T)
                for k0 in range(0, N, BLOCK_SAMPLES):
                    k1 = min(N, k0 + BLOCK_SAMPLES)
                    road_rows(self._g, 1.0 / self._h, k0, k1, Z, n2, np.zeros(m))
                    np.matmul(X[k0:k1], CT, out=Y[k0:k1])
                    Y[k0:k1] += Z[: k1 - k0, n2:] @ DT
        self._outputs = Y

    def states(self) -> np.ndarray:
        if self._states is None:
            self._form()
        assert self._states is not None
        return self._states

    def outputs(self) -> np.ndarray:
        if self._outputs is None:
            self._form()
        assert self._outputs is not None
        return self._outputs


@dataclass(frozen=True)
class VehicleSimulationResult:
    """Signals of a half- or full-car run, time (sample) axis first.

    ``time_s`` ``(N,)``, ``road_m`` ``(N, n_c)`` (one column per corner), ``states`` ``(N, 2n)`` in
    :attr:`Vehicle.states` order, ``outputs`` ``(N, n_y)`` in :attr:`Vehicle.outputs` order (``y = C x + D u``
    at the samples; both are formed on first access, one matrix product each); ``result[name]`` is one state
    or output, ``(N,)``, or ``power_motor_<corner>`` [W]. :meth:`rms` and :meth:`summary` need neither: they
    are exact quadratic forms of the run's second moments.
    """

    time_s: np.ndarray  #: [s]
    road_m: np.ndarray  #: road displacement under each corner [m]
    ledger: VehicleEnergyLedger
    corners: tuple[str, ...]
    state_names: tuple[str, ...]
    output_units: dict[str, str]
    c_e: np.ndarray  #: EM damping per corner at the wheel [N·s/m]
    signals: _Signals = field(repr=False, compare=False)
    #: Σ_k w_k w_kᵀ over all samples in the ledger basis, and the maps from ``w`` to the states and outputs
    second_moment: np.ndarray = field(repr=False, compare=False)
    readout: np.ndarray = field(repr=False, compare=False)
    label: str = ""
    road: str = ""  #: description of the road input
    model: str = "full"
    method: str = "modal"  #: "modal" (block-diagonal recursion) or "exact-basis" (the fallback, see Notes)

    @cached_property
    def _index(self) -> dict[str, int]:
        return {name: i for i, name in enumerate((*self.state_names, *self.output_units))}

    @cached_property
    def states(self) -> np.ndarray:
        return self.signals.states()

    @cached_property
    def outputs(self) -> np.ndarray:
        return self.signals.outputs()

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0])

    def __getitem__(self, name: str) -> np.ndarray:
        i = self._index.get(name)
        if i is not None:
            n2 = len(self.state_names)
            return self.states[:, i] if i < n2 else self.outputs[:, i - n2]
        if name.startswith("power_motor_") and name[12:] in self.corners:
            c = name[12:]
            return self.c_e[self.corners.index(c)] * self[f"stroke_velocity_{c}"] ** 2
        raise KeyError(f"unknown signal '{name}'; signals: {', '.join(self._index)}, power_motor_<corner>")

    def rms(self, name: str) -> float:
        """RMS of a state or output over the samples, ``√(mean(y²))`` in its unit, from the run's second
        moments (no pass over the samples)."""
        i = self._index.get(name)
        if i is None:
            raise KeyError(f"unknown signal '{name}'; signals: {', '.join(self._index)}")
        row = self.readout[i]
        return float(math.sqrt(max(float(row @ self.second_moment @ row), 0.0) / self.time_s.size))

    def mean_power_w(self, term: str = "motor") -> np.ndarray:
        """Mean power per corner [W] of ``term``: ``"motor"`` (c_e), ``"damper"`` (c_s), ``"tire"`` (c_t) or
        ``"road"`` (road work), exact from the ledger."""
        arr = {
            "motor": self.ledger.dissipated_motor_j,
            "damper": self.ledger.dissipated_damper_j,
            "tire": self.ledger.dissipated_tire_j,
            "road": self.ledger.road_work_j,
        }
        if term not in arr:
            raise SettingsError(f"term must be one of {', '.join(arr)}, got {term!r}")
        return arr[term] / self.duration_s

    def summary(self) -> dict:
        """The run's numbers for the CLI: totals (body at the centre of gravity, powers summed over the corners
        [W]), ``corners`` (each corner's powers [W], RMS stroke [m], tire deflection [m], tire load [N]), the ledger ``energy``
        (:meth:`VehicleEnergyLedger.to_dict` [J], nested as the quarter car's) and ``energy_relative_residual`` [-]."""
        p = {t: self.mean_power_w(t) for t in ("motor", "damper", "tire", "road")}
        d: dict[str, Any] = {
            "duration_s": self.duration_s,
            "samples": int(self.time_s.size),
            "body_acceleration_rms": self.rms("heave_acceleration"),
            "pitch_acceleration_rms": self.rms("pitch_acceleration"),
        }
        if "roll_acceleration" in self.output_units:
            d["roll_acceleration_rms"] = self.rms("roll_acceleration")
        d.update(
            {
                "power_motor_mean_w": float(np.sum(p["motor"])),
                "power_damper_mean_w": float(np.sum(p["damper"])),
                "power_tire_mean_w": float(np.sum(p["tire"])),
                "road_power_mean_w": float(np.sum(p["road"])),
                "energy_residual_j": self.ledger.residual_j,
                "energy_relative_residual": self.ledger.relative_residual,
                "energy": self.ledger.to_dict(),  # the ledger [J], nested as the quarter car's
            }
        )
        d["corners"] = {
            c: {
                "power_motor_mean_w": float(p["motor"][i]),
                "power_damper_mean_w": float(p["damper"][i]),
                "power_tire_mean_w": float(p["tire"][i]),
                "road_power_mean_w": float(p["road"][i]),
                "body_acceleration_rms": self.rms(f"body_acceleration_{c}"),
                "suspension_stroke_rms": self.rms(f"suspension_stroke_{c}"),
                "stroke_velocity_rms": self.rms(f"stroke_velocity_{c}"),
                "tire_deflection_rms": self.rms(f"tire_deflection_{c}"),
                "tire_load_rms": self.rms(f"tire_load_{c}"),
            }
            for i, c in enumerate(self.corners)
        }
        return d

    def to_dataframe(self):
        """One row per sample: ``time_s``, ``road_<corner>_m``, the states, the outputs and
        ``power_motor_<corner>_w``, unit-suffixed (:func:`regensus.quantities.column_name`)."""
        import pandas as pd

        cols: dict[str, np.ndarray] = {"time_s": self.time_s}
        cols.update({column_name(f"road_{c}", "m"): self.road_m[:, i] for i, c in enumerate(self.corners)})
        cols.update({column_name(s, _state_unit(s)): self.states[:, i] for i, s in enumerate(self.state_names)})
        cols.update({column_name(o, u): self.outputs[:, i] for i, (o, u) in enumerate(self.output_units.items())})
        cols.update({column_name(f"power_motor_{c}", "W"): self[f"power_motor_{c}"] for c in self.corners})
        return pd.DataFrame(cols)


def _state_unit(state: str) -> str:
    rate = state.startswith("v_")
    angle = state.removeprefix("v_") in ("theta", "phi")
    return ("rad" if angle else "m") + ("/s" if rate else "")


# ----------------------------------------------------------------------------- simulation
def _check_vehicle(vehicle) -> None:
    if not isinstance(vehicle, Vehicle):
        raise ParameterError(
            f"vehicle must be a Vehicle, got {type(vehicle).__name__}; build one with Vehicle.from_preset(name)"
        )


def static_equilibrium(vehicle: Vehicle, road_heights) -> np.ndarray:
    """The state at rest in static equilibrium on the corners' road heights [m]: ``K q = Uᵀ diag(k_t) g``."""
    g = np.asarray(road_heights, float)
    K, U, kt = vehicle.stiffness_matrix(), vehicle.wheel_map(), vehicle.corner_rates()["k_t"]
    q = np.linalg.solve(K, U.T @ (kt * g))
    return np.concatenate([q, np.zeros_like(q)])


def simulate_vehicle_samples(
    vehicle: Vehicle, time_s, road_m, x0=None, road_description: str = "", *, arrays: bool = False
) -> VehicleSimulationResult:
    """Simulate a half or full car driven by sampled road displacements under each corner.

    Parameters
    ----------
    vehicle : Vehicle
        The half or full car.
    time_s : array_like
        Sample times [s], 1-D, uniformly spaced and increasing, at least 2.
    road_m : array_like
        Road displacement [m] under each corner, shape ``(N, n_c)`` in :attr:`Vehicle.corners` order,
        piecewise linear between samples.
    x0 : array_like, optional
        Initial state ``[q, q̇]`` [m, rad, m/s, rad/s] in :attr:`Vehicle.states` order. Default: at rest in
        static equilibrium on the first road heights (:func:`static_equilibrium`).
    road_description : str, default ""
        Carried by the result.
    arrays : bool, default False
        Form the states and outputs as arrays during the run, in its one pass over the road (for a caller
        that reads them). Otherwise they are formed on first access (the fast path runs its recursion again);
        the summary, the RMS values and the ledger need neither. The numbers are the same either way.

    Returns
    -------
    VehicleSimulationResult
        States, outputs ``y = C x + D u`` at the samples and the :class:`VehicleEnergyLedger` [J].

    Raises
    ------
    ParameterError
        For a ``vehicle`` that is not a :class:`~regensus.mechanics.vehicle.Vehicle`.
    SettingsError
        For arrays of the wrong shapes, non-finite samples, a grid that is not uniform and increasing, a bad
        ``x0``, or more samples than the memory available holds (checked before allocating).
    ResultCheckError
        When a state, an output or a ledger term is not finite, or the ledger's relative residual exceeds
        :data:`regensus.mechanics.time_domain.LEDGER_RESIDUAL_BOUND`.

    Warns
    -----
    PlausibilityWarning
        When a corner's peak dynamic tire load exceeds its static load (:func:`static_corner_loads`), or a
        peak stroke exceeds a typical travel.

    Notes
    -----
    Exact first-order-hold stepping, fast modal path or exact-basis path (module docstring; the result's
    ``method``). The road velocity input at a sample is the slope of the interval starting there (the last
    sample repeats the slope before it). The energy ledger's per-corner terms are exact quadratic forms:
    road work ``∫ F_t ẋ_g dt``, ``∫ c_s ṡ² dt``, ``∫ c_e ṡ² dt``, ``∫ c_t ḋ² dt``.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §9.3 (time stepping and ledger), §8.1–§8.2 (the method).
    """
    _check_vehicle(vehicle)
    if not isinstance(arrays, (bool, np.bool_)):
        raise SettingsError(f"arrays must be True or False, got {arrays!r}")
    corners = vehicle.corners
    m = len(corners)
    t = float_array("time_s", time_s)
    g = float_array("road_m", road_m)
    if t.ndim != 1 or t.size < 2:
        raise SettingsError("time_s must be a 1-D array of at least 2 sample times [s]")
    if g.ndim == 1 and m == 1:
        g = g[:, None]
    if g.shape != (t.size, m):
        raise SettingsError(
            f"road_m must have shape (N, {m}) = ({t.size}, {m}), one column per corner ({', '.join(corners)}), "
            f"got {g.shape}"
        )
    require_memory(
        float(t.size) * bytes_per_sample(vehicle), "the vehicle simulation", "shorten the run or lower the sample rate"
    )
    g = np.ascontiguousarray(g)
    t = np.ascontiguousarray(t)
    finite, deviation, h, g_max = grid_road_check(t, g)
    if not finite:
        raise SettingsError("time and road samples must be finite (no NaN or inf)")
    if not h > 0 or deviation > 1e-6 * h:
        raise SettingsError("time samples must be uniformly spaced and increasing")
    n2 = 2 * len(vehicle.dofs)
    x_init = static_equilibrium(vehicle, g[0]) if x0 is None else float_array("x0", x0)
    if x_init.shape != (n2,) or not np.all(np.isfinite(x_init)):
        raise SettingsError(f"x0 must be {n2} finite numbers in the order {', '.join(vehicle.states)}")
    what = f"simulation of {vehicle.label or 'the vehicle'}"

    A, B, C, D = vehicle.state_space()
    r = vehicle.corner_rates()
    nw = n2 + 2 * m
    with single_thread_blas():  # small matrices and block products: no BLAS threads
        T = ledger_basis(vehicle)
        T_inv = np.linalg.inv(T)
        Aw = T @ _augmented(A, B, m) @ T_inv
        require_finite({"state matrix": Aw}, what)
        with np.errstate(all="ignore"):
            plan = doubling_plan(Aw, h)
            Phi = (T_inv @ transition_matrix(plan) @ T)[:n2]
        require_finite({"transition matrix": Phi}, what)
        readout = np.vstack([np.eye(n2, nw), np.hstack([C, D])]) @ T_inv  # states and outputs from w
        modal = _modal_form(Phi[:, :n2])
        runs = ([_run_modal] if modal is not None else []) + [_run_exact]
        for run in runs:  # the fast path first; the exact-basis path if it fails the ledger's check
            with np.errstate(all="ignore"):  # overflow is caught by the checks below
                signals, S, w_last, peaks, x_end = run(vehicle, Phi, T, x_init, g, h, C, D, modal, arrays)
                Gc = interval_covariance(plan, S)
            ledger = _ledger(vehicle, Gc, peaks, x_init, x_end, g, g_max, what)
            if ledger.relative_residual <= LEDGER_RESIDUAL_BOUND:
                break
    require_ledger_bound(ledger.relative_residual, A, h, what)
    result = VehicleSimulationResult(
        t,
        g,
        ledger,
        corners,
        vehicle.states,
        {k: u for k, (u, _) in vehicle.outputs.items()},
        r["c_e"],
        signals,
        S + np.outer(w_last, w_last),
        readout,
        vehicle.label,
        road_description,
        vehicle.model,
        "modal" if run is _run_modal else "exact-basis",
    )
    static = static_corner_loads(vehicle)
    for i, c in enumerate(corners):
        check_tire_contact(float(peaks[4, i]), float(static[i]), f"{what}, corner {c}")
        check_stroke(float(peaks[0, i]), f"{what}, corner {c}")
    return result


#: Largest condition number of the modal basis ``V`` for which the fast path is used [-]: its rounding
#: errors are ~cond(V) ε of the state; beyond it (a nearly defective Φ), the exact-basis path runs.
MODAL_CONDITION_LIMIT = 1e6


def _modal_form(Phi_x: np.ndarray):
    """``(V, a, b, c, d)`` with ``Φ_x = V Λ V⁻¹`` and ``Λ`` real block diagonal, the 2×2 blocks
    ``[[a_q, b_q], [c_q, d_q]]`` on the pairs ``(2q, 2q + 1)`` (a complex pair's block, or two real eigenvalues
    with ``b = c = 0``; their count is even as ``Φ_x`` is real of even size), or None when ``Φ_x`` is too close
    to defective (:data:`MODAL_CONDITION_LIMIT`)."""
    try:
        w, v = scipy.linalg.eig(Phi_x)
    except (np.linalg.LinAlgError, ValueError):
        return None
    if not np.all(np.isfinite(w)):
        return None
    cplx = [i for i in range(w.size) if w[i].imag > 0]  # dgeev: each pair is (λ, conj λ), λ first
    real = [i for i in range(w.size) if w[i].imag == 0]
    if len(real) % 2 or any(i + 1 >= w.size or w[i + 1] != np.conj(w[i]) for i in cplx):
        return None
    V = np.empty_like(Phi_x)
    for q, i in enumerate(cplx):
        V[:, 2 * q], V[:, 2 * q + 1] = v[:, i].real, v[:, i].imag
    j0 = 2 * len(cplx)
    V[:, j0:] = v[:, real].real
    V = V / np.linalg.norm(V, axis=0)
    with np.errstate(all="ignore"):
        cond = float(np.linalg.cond(V))
    if not (math.isfinite(cond) and cond < MODAL_CONDITION_LIMIT):
        return None
    L = np.linalg.solve(V, Phi_x @ V)
    a, b, c, d = (np.ascontiguousarray(L[i::2, j::2].diagonal()) for i, j in ((0, 0), (0, 1), (1, 0), (1, 1)))
    b[len(cplx) :] = c[len(cplx) :] = 0.0  # pairs of real eigenvalues: diagonal
    return V, a, b, c, d


def _modal_steps(modal, GammaT, xi, g, h, k0, k1, Z, R, slope_peak):
    """Samples ``k0 … k1 − 1`` of the fast path: ``Z[:k1 − k0] = [ξ_k, u_k]``, ``xi`` advanced to ``k1``."""
    n2 = GammaT.shape[1]
    nr = k1 - k0
    road_rows(g, 1.0 / h, k0, k1, Z, n2, slope_peak)
    np.matmul(Z[:nr, n2:], GammaT, out=R[:nr])
    _, a, b, c, d = modal
    modal_pairs_block(a, b, c, d, xi, R, nr, Z)


def _output_map(C, D, V):
    """``([C V, D]ᵀ, n)``: the outputs from ``ζ = [ξ, u]``, ``y = ζ[:n] @ map``, the trailing inputs no output reads
    left out (the road slopes when every tire has c_t = 0: 4 of 22 columns of the product on the full car)."""
    W = np.hstack([C @ V, D])
    used = np.flatnonzero(np.any(W != 0.0, axis=0))
    n = int(used[-1]) + 1 if used.size else 1
    return np.ascontiguousarray(W[:, :n].T), n


def _run_modal(vehicle, Phi, T, x_init, g, h, C, D, modal, arrays=False):
    """Fast path: the recursion in the modal basis (:func:`modal_pairs_block`), the input terms ``Γ u``, the
    second moments ``Σ ζ ζᵀ`` of ``ζ = [ξ, u]`` and the peaks of the strokes and tire loads by one BLAS
    product each per block of rows; with ``arrays``, the states ``x = V ξ`` and outputs ``y = [C V, D] ζ``
    too, one product each per block straight into the arrays (no second pass over the road)."""
    V = modal[0]
    N, m = g.shape
    n2 = V.shape[0]
    Vinv = np.linalg.inv(V)
    GammaT = np.ascontiguousarray((Vinv @ Phi[:, n2:]).T)  # (2m, n2)
    Mz = T @ scipy.linalg.block_diag(V, np.eye(2 * m))  # w = Mz ζ
    r = vehicle.corner_rates()
    nb = len(vehicle.body_dofs)
    # the peaks' rows in ζ: strokes s and tire loads F_t = k_t d + c_t ḋ
    i_s, i_d = nb + np.arange(m), n2 + np.arange(m)
    rows = np.vstack([Mz[i_s], r["k_t"][:, None] * Mz[i_d] + r["c_t"][:, None] * Mz[i_d + m]])
    Pz = np.ascontiguousarray(rows.T)
    B = min(BLOCK_SAMPLES, N)
    Z = np.empty((B, n2 + 2 * m))
    R = np.empty((B, n2))
    Pb = np.empty((B, 2 * m))
    Lam = _pairs_matrix(modal)
    stein = _stein_gain(Lam) <= STEIN_GAIN_LIMIT
    # Σ ζ ζᵀ: with ``stein``, only its columns of u (Σ ξ uᵀ, Σ u uᵀ) per block; Σ ξ ξᵀ then follows exactly from
    # the recursion (see _stein_second_moment), which saves 60 % of the products
    S = np.zeros((n2 + 2 * m, 2 * m if stein else n2 + 2 * m))
    pk = np.zeros(2 * m)
    slope_peak = np.zeros(m)
    xi0 = Vinv @ x_init
    xi = xi0.copy()
    if arrays:
        X, Y = np.empty((N, n2)), np.empty((N, C.shape[0]))
        VT, (YzT, nu) = np.ascontiguousarray(V.T), _output_map(C, D, V)
        names = list(vehicle.outputs)
        peak_cols = np.array(
            [names.index(f"{q}_{c}") for q in ("suspension_stroke", "tire_load") for c in vehicle.corners], np.int64
        )
    for k0 in range(0, N, BLOCK_SAMPLES):
        k1 = min(N, k0 + BLOCK_SAMPLES)
        nr = k1 - k0
        _modal_steps(modal, GammaT, xi, g, h, k0, k1, Z, R, slope_peak)
        if arrays:  # the peaks from the outputs' strokes and tire loads, instead of a product of their own
            np.matmul(Z[:nr, :n2], VT, out=X[k0:k1])
            np.matmul(Z[:nr, :nu], YzT, out=Y[k0:k1])
            columns_absmax(Y, peak_cols, k0, k1, pk)
        else:
            np.matmul(Z[:nr], Pz, out=Pb[:nr])
            column_absmax(Pb, nr, pk)
        rows_k = Z[:nr] if k1 < N else Z[: nr - 1]  # the last sample starts no interval
        S += rows_k.T @ (rows_k[:, n2:] if stein else rows_k)
    z_last = Z[(N - 1) % BLOCK_SAMPLES].copy()
    if stein:
        S = _stein_second_moment(Lam, GammaT.T, S, xi0, z_last[:n2])
    S = Mz @ S @ Mz.T
    S = 0.5 * (S + S.T)
    peaks = np.full((5, m), np.nan)
    peaks[0], peaks[4], peaks[3] = pk[:m], pk[m:], slope_peak
    x_end = V @ z_last[:n2]
    signals = _Signals(C, D, g, h, modal=(modal, GammaT, xi0), **({"states": X, "outputs": Y} if arrays else {}))
    return signals, S, Mz @ z_last, peaks, x_end


#: Largest gain ``1 / min |1 − λ_i λ_j|`` of the Stein equation for which the fast path derives ``Σ ξ ξᵀ``
#: from the recursion instead of summing it [-]: its rounding grows by this factor (1e4: ~1e-12 of the
#: ledger; a lightly damped mode at a high sample rate sums directly).
STEIN_GAIN_LIMIT = 1e4


def _pairs_matrix(modal) -> np.ndarray:
    """``Λ`` (n, n) of the modal recursion, from its pairs' blocks."""
    _, a, b, c, d = modal
    n = 2 * a.size
    L = np.zeros((n, n))
    i = np.arange(a.size) * 2
    L[i, i], L[i, i + 1], L[i + 1, i], L[i + 1, i + 1] = a, b, c, d
    return L


def _stein_gain(Lam: np.ndarray) -> float:
    lam = np.linalg.eigvals(Lam)
    with np.errstate(divide="ignore"):
        return float(1.0 / np.min(np.abs(1.0 - np.outer(lam, lam))))


def _stein_second_moment(Lam, Gamma, Su, xi_first, xi_last) -> np.ndarray:
    """``Σ ζ ζᵀ`` over the intervals from its columns of u, ``Su = [Σ ξ uᵀ; Σ u uᵀ]``.

    Summing ``ξ_{k+1} ξ_{k+1}ᵀ`` of ``ξ_{k+1} = Λ ξ_k + Γ u_k`` over ``k = 0 … N − 2`` gives the Stein equation
    ``S_ξξ − Λ S_ξξ Λᵀ = ξ_0 ξ_0ᵀ − ξ_{N−1} ξ_{N−1}ᵀ + Λ S_ξu Γᵀ + Γ S_uξ Λᵀ + Γ S_uu Γᵀ``, an identity of
    the sums (a discrete Lyapunov equation, solved by its Kronecker form, ``n²`` unknowns, once per run, as
    ``scipy.linalg.solve_discrete_lyapunov(method="direct")`` does, but passing a non-finite run through to
    the result checks instead of raising).
    """
    n = Lam.shape[0]
    Sxu, Suu = Su[:n], Su[n:]
    P = Lam @ Sxu @ Gamma.T
    Q = np.outer(xi_first, xi_first) - np.outer(xi_last, xi_last) + P + P.T + Gamma @ Suu @ Gamma.T
    Sxx = np.linalg.solve(np.eye(n * n) - np.kron(Lam, Lam), Q.reshape(-1)).reshape(n, n)
    return np.block([[0.5 * (Sxx + Sxx.T), Sxu], [Sxu.T, Suu]])


def _run_exact(vehicle, Phi, T, x_init, g, h, C, D, modal, arrays=False):
    """Exact-basis path: the dense recursion in the state's coordinates, with the rows of the augmented state
    in the ledger basis (relative motions across each damper and tire) summed as they are made, so that the
    ledger has no cancellation when a wheel follows its body or road closely (a stiff damper or tire)."""
    N, m = g.shape
    n2 = Phi.shape[0]
    nb = len(vehicle.body_dofs)
    nw = n2 + 2 * m
    PhiT = np.ascontiguousarray(Phi.T)
    Gb = np.ascontiguousarray(vehicle.stroke_map()[:, :nb])
    r = vehicle.corner_rates()
    kt, ct = np.ascontiguousarray(r["k_t"]), np.ascontiguousarray(r["c_t"])
    X = np.empty((N, n2))
    S = np.zeros((nw, nw))
    Wb = np.empty((min(BLOCK_SAMPLES, N), nw))
    peaks = np.zeros((5, m))
    x = x_init.copy()
    for k0 in range(0, N, BLOCK_SAMPLES):
        k1 = min(N, k0 + BLOCK_SAMPLES)
        vehicle_foh_block(PhiT, Gb, kt, ct, x, g, 1.0 / h, k0, k1, X, Wb, peaks)
        rows = Wb[: k1 - k0]
        intervals = rows if k1 < N else rows[:-1]
        S += intervals.T @ intervals
    w_last = Wb[(N - 1) % BLOCK_SAMPLES].copy()
    return _Signals(C, D, g, h, states=X), S, w_last, peaks, X[-1].copy()


def _ledger(
    vehicle: Vehicle, Gc: np.ndarray, peaks: np.ndarray, x0, x_end, g, g_max: float, what: str
) -> VehicleEnergyLedger:
    """The per-corner ledger from the interval integral ``Gc`` (ledger basis) of a run."""
    r = vehicle.corner_rates()
    corners = vehicle.corners
    m = len(corners)
    n2 = 2 * len(vehicle.dofs)
    n = n2 // 2
    nb = n - m
    nw = n2 + 2 * m
    Gb = vehicle.stroke_map()[:, :nb]
    i_sd, i_d, i_dd = n + nb + np.arange(m), n2 + np.arange(m), n2 + m + np.arange(m)
    road_work = np.zeros(m)
    with np.errstate(all="ignore"):
        for i in range(m):
            if peaks[3, i] == 0.0:  # a flat road under this corner does no work, exactly
                continue
            f_t = np.zeros(nw)  # F_t = k_t d + c_t ḋ
            f_t[i_d[i]], f_t[i_dd[i]] = r["k_t"][i], r["c_t"][i]
            rate = np.zeros(nw)  # ẋ_g = ḋ + ż_u = ḋ + ṡ − Gb q̇_body
            rate[i_dd[i]] = rate[i_sd[i]] = 1.0
            rate[n : n + nb] = -Gb[i]
            road_work[i] = f_t @ Gc @ rate
        sd2 = Gc[i_sd, i_sd]
        dd2 = Gc[i_dd, i_dd]
        stored = float(vehicle.energy_stored(x_end, g[-1]) - vehicle.energy_stored(x0, g[0]))
        # energy scale: the largest spring energy over the samples, at least that of a rounding displacement
        peak_spring = 0.5 * max(
            float(np.max(peaks[4] ** 2 / r["k_t"])),  # the tire spring's energy at the peak tire load
            float(np.max(r["k_s"] * peaks[0] ** 2)),
            float(np.max(r["k_s"] + r["k_t"])) * (ROUNDING_DISPLACEMENT * g_max) ** 2,
        )
    require_finite({"energy ledger": np.concatenate([road_work, sd2, dd2, [stored, peak_spring]])}, what)
    return VehicleEnergyLedger(
        corners, road_work, r["c_s"] * sd2, r["c_e"] * sd2, r["c_t"] * dd2, stored, float(peak_spring)
    )


def require_vehicle_samples(vehicle: Vehicle, duration_s: float, sample_rate_hz: float) -> int:
    """``N = round(duration_s · sample_rate_hz) + 1``, refused before allocating if it is too large.

    Raises
    ------
    SettingsError
        For a duration or rate that is not a finite number > 0, fewer than 3 or more than
        :data:`~regensus.mechanics.time_domain.MAX_SAMPLES` samples, or more memory than
        :func:`regensus.checks.memory_budget_bytes` (:func:`bytes_per_sample` per sample).
    """
    d = check_number("duration", duration_s, lo=0.0, strict=True, unit="s")
    fs = check_number("sample rate", sample_rate_hz, lo=0.0, strict=True, unit="Hz")
    n_float = d * fs
    if not n_float < MAX_SAMPLES:
        raise SettingsError(
            f"{n_float:.4g} samples is more than {MAX_SAMPLES}: shorten the run or lower the sample rate"
        )
    N = int(round(n_float)) + 1
    if N < 3:
        raise SettingsError("the run must have at least 3 samples: raise the sample rate or the duration")
    require_memory(
        float(N) * bytes_per_sample(vehicle, road_given=False),
        f"a vehicle run of {N} samples ({d:g} s at {fs:g} Hz)",
        "shorten the run or lower the sample rate",
    )
    return N


def corners_from_tracks(vehicle: Vehicle, tracks: np.ndarray) -> np.ndarray:
    """The road under each corner, ``(N, n_c)``, from the two tracks at both axles ``(N, 4)`` in
    :data:`~regensus.roads.two_track.CORNER_COLUMNS` order (front left, front right, rear left, rear right).

    The full car takes them as they are. The half car is the pitch plane: each of its corners is an axle (both
    wheels' springs, dampers and tires, theory §9.1), whose force ``k (z − x_L) + k (z − x_R) = 2k (z − x̄)``
    is that of the mean ``x̄ = (x_L + x_R) / 2`` of the axle's two tracks; so its road is that mean (theory
    §9.2), and the half car's heave and pitch are those of a left-right symmetric full car on the same road.
    """
    g = np.asarray(tracks, float)
    if vehicle.model == "full":
        return np.ascontiguousarray(g)
    return np.ascontiguousarray(np.column_stack([0.5 * (g[:, 0] + g[:, 1]), 0.5 * (g[:, 2] + g[:, 3])]))


def wheelbase_delay(vehicle: Vehicle, road: Road) -> float | None:
    """The rear axle's delay ``τ = (l_f + l_r) / u`` [s] on a road given in space (speed ``u``), None on a road
    given in time (every wheel in phase; :func:`~regensus.roads.two_track.as_two_track`)."""
    two = as_two_track(road)
    return None if two is None else float(vehicle.params.wheelbase) / two.speed


def corner_roads(vehicle: Vehicle, road: Road, t: np.ndarray) -> np.ndarray:
    """Road displacement under each corner [m], ``(N, n_c)``, on the uniform grid ``t`` [s].

    Every road given in space is one description of the left and right tracks under the front axle
    (:func:`~regensus.roads.two_track.as_two_track`: a two-track ISO road, its track width the road's, else the
    mean of the vehicle's ``w_f`` and ``w_r``; an ISO 8608 road on identical tracks; a measured profile of one
    or two tracks; a bump or pothole across the lane), and the rear axle meets it ``(l_f + l_r) / u`` later;
    the half car takes the mean of each axle's two tracks (:func:`corners_from_tracks`). A road given in time
    (sine, chirp, stepped sine) has no speed: it drives every corner in phase (``x_g(t)`` under each wheel, a
    four-post rig).
    """
    two = as_two_track(road)
    if two is None:
        x = np.asarray(road.sample(t), float)
        return np.ascontiguousarray(np.repeat(x[:, None], len(vehicle.corners), axis=1))
    p = vehicle.params
    width = 0.5 * (p.w_f + p.w_r)
    if isinstance(two, TwoTrackISORoad) and two.track_width_m is not None:
        width = two.track_width_m
    return corners_from_tracks(vehicle, two.sample_corners(t, p.wheelbase / two.speed, width))


def simulate_vehicle(
    vehicle: Vehicle,
    road: Road,
    duration_s: float,
    sample_rate_hz: float = 1000.0,
    x0=None,
    *,
    arrays: bool = False,
) -> VehicleSimulationResult:
    """Simulate a half or full car on a road.

    Parameters
    ----------
    vehicle : Vehicle
        The half or full car.
    road : Road
        A road given in space (two-track ISO road, ISO 8608 road on identical tracks, measured profile, bump or
        pothole: the rear axle delayed by the wheelbase) or in time (every corner in phase); see
        :func:`corner_roads`.
    duration_s : float
        Duration [s], > 0.
    sample_rate_hz : float, default 1000.0
        Sample rate [Hz], > 0 and above twice the road's highest frequency.
    x0 : array_like, optional
        Initial state in :attr:`Vehicle.states` order. Default: at rest in static equilibrium on the road.
    arrays : bool, default False
        Form the states and outputs during the run (as :func:`simulate_vehicle_samples`).

    Returns
    -------
    VehicleSimulationResult
        ``N = round(duration_s · sample_rate_hz) + 1`` samples from ``t = 0``.

    Raises
    ------
    ParameterError
        For a ``vehicle`` that is not a Vehicle.
    SettingsError
        For a ``road`` that is not a Road, a duration or rate that is not a number > 0, a run of fewer than 3
        samples or more than the memory available holds (before anything is allocated), a road beyond the
        linear analyses' bounds or with content above the Nyquist frequency.
    ResultCheckError
        As :func:`simulate_vehicle_samples`.

    Warns
    -----
    PlausibilityWarning
        As :func:`simulate_vehicle_samples`.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §9.2 (two-track roads), §9.3 (time stepping).
    """
    _check_vehicle(vehicle)
    if not isinstance(road, Road):
        raise SettingsError(
            f"road must be a Road (regensus.roads: TwoTrackISORoad, ISO8608Road, Sine, …), got {type(road).__name__}"
        )
    N = require_vehicle_samples(vehicle, duration_s, sample_rate_hz)
    road.check_bounds()
    if road.amplitude_m is not None:  # the quarter car's warning (beyond any real road), on every track
        check_road_amplitude(road.amplitude_m, f"vehicle simulation on the {road.describe()}")
    f_sine = road.dominant_frequency  # the one sample-rate check of every time-domain run (theory §8.1)
    key = f_sine or wheel_hop_frequency_hz(vehicle)
    check_sample_rate(
        sample_rate_hz,
        road.max_frequency,
        f"vehicle simulation on the {road.describe()}",
        key_frequency_hz=key,
        sine=bool(f_sine),
    )
    t = np.arange(N) / float(sample_rate_hz)
    res = simulate_vehicle_samples(
        vehicle, t, corner_roads(vehicle, road, t), x0, vehicle_road_description(road, vehicle.model), arrays=arrays
    )
    two = as_two_track(road)
    if two is not None:  # an ISO road's tire-damping power is set by its band's top (theory §2)
        from regensus.mechanics.time_domain import check_synthesised_band

        what = f"vehicle simulation on the {road.describe()}"
        check_synthesised_band(two, float(np.sum(res.mean_power_w("tire"))), what)
    return res


#: what the description of a road given in time says on a vehicle
IN_PHASE = "under every wheel in phase (a four-post rig: a road given in time has no speed, no wheelbase delay)"


def vehicle_road_description(road: Road, model: str = "full") -> str:
    """The road's one line as a vehicle runs it: a road given in space as it is (the two-track form; for the half
    car ``model`` with the mean of each axle's tracks, :func:`corners_from_tracks`), one given in time with
    :data:`IN_PHASE`."""
    two = as_two_track(road)
    if two is None:
        return f"{road.describe()} {IN_PHASE}"
    return two.describe() + (", the half car on the mean of each axle's two tracks" if model == "half" else "")


__all__ = [
    "BLOCK_SAMPLES",
    "VehicleEnergyLedger",
    "VehicleSimulationResult",
    "corner_roads",
    "corners_from_tracks",
    "ledger_basis",
    "require_vehicle_samples",
    "simulate_vehicle",
    "simulate_vehicle_samples",
    "static_corner_loads",
    "static_equilibrium",
    "vehicle_road_description",
    "wheelbase_delay",
]
