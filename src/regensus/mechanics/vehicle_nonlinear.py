"""A body on corners with a real damper and a control law at every corner: the nonlinear engine of the quarter,
half and full car (theory §9.7).

:func:`simulate_vehicle_nonlinear` runs a :class:`~regensus.mechanics.quarter_car.QuarterCar` (the one-corner
vehicle) or a :class:`~regensus.mechanics.vehicle.Vehicle` (half or full car) whose corners carry any of the quarter
car's elements (bilinear and blow-off or map dampers, friction, travel stops with their damping, the EM damper at a
constant ``c_e`` or set by a law per corner) through one compiled integrator
(:func:`regensus.mechanics.corners_kernel.integrate_corners`), and closes the energy ledger per corner and in total.

Per corner ``i`` (motion ratio ``r``, ``scale`` corners lumped): the elements act at the damper, so at wheel
stroke ``s`` and rate ``ṡ`` the suspension's force along the stroke is ``scale r (r k_s s + F_d(r s, r ṡ))``;
the tire's ``scale (k_t d + c_t ḋ)``. A law reads the damper-side velocities ``r ż_b`` of the body point above the
corner and ``r ż_u`` of the wheel; a skyhook gain ``g`` at the damper is ``r² g`` at the wheel.

A lossy ball screw (``eta_screw_fwd/back < 1``) at a corner is a direction mode of the integrator (theory §10.1),
its loss the ledger row ``dissipated_screw_j``. Not yet on a vehicle (refused in one line): the motion rectifier
(``transmission = 'rectifier'``) and the tire law ``c_t(f)``; the quarter car runs them with
:func:`regensus.mechanics.nonlinear.simulate_nonlinear`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from regensus.checks import (
    G_ACC,
    check_road_amplitude,
    check_stroke,
    check_tire_contact,
    designs_named,
    require_finite,
    require_memory,
    require_residual,
)
from regensus.errors import ParameterError, ResultCheckError, SettingsError
from regensus.mechanics.control_laws import DampingLaw
from regensus.mechanics.corners import CornerLayout, corner_layout
from regensus.mechanics.nonlinear import (
    DEFAULT_RTOL,
    DEFAULT_RTOL_LAW,
    DP5_STABILITY,
    ELEMENTS,
    MAX_STEPS_PER_SAMPLE,
    NONLINEAR_LEDGER_BOUND,
    RTOL_RANGE,
    UNSTABLE_STROKE_M,
    check_law,
    check_map_range,
    coefficients,
    fastest_rate,
    screw_is_lossy,
    stiffest_term,
    stiffness_fix,
)
from regensus.mechanics.quarter_car import QuarterCar, natural_frequencies
from regensus.mechanics.vehicle import Vehicle
from regensus.roads import Road
from regensus.roads.checks import check_number, check_sample_rate, float_array

#: Bytes a run holds per sample and corner beyond the states: roads, the per-corner signals (stroke, rate, tire
#: deflection and load, body point acceleration, four element forces, EM damping) and the ledger slots [B]
BYTES_PER_SAMPLE_CORNER = 8 * (1 + 10 + 7)
#: ledger rows per corner, in the order of the kernel's slots (corners_kernel.L_*)
LEDGER_ROWS = (
    "dissipated_damper_j",
    "dissipated_motor_j",
    "dissipated_friction_j",
    "dissipated_tire_j",
    "road_work_j",
    "dissipated_stop_j",
    "body_work_j",
    "dissipated_screw_j",
)


# ----------------------------------------------------------------------------- ledger
@dataclass(frozen=True)
class CornersEnergyLedger:
    """The energy balance of a run on corners [J], per corner and in total (theory §9.7).

    Per corner ``i`` (arrays in corner order): road work = Δ(its stored energy: wheel kinetic, tire, spring, stop
    springs, inerter) + dissipated (passive, EM, friction, tire, stops' damping, a lossy screw's loss) + the work
    its suspension does on the body (``body_work_j``). In total: road work = Δ(stored, the body's kinetic and the anti-roll bars' energy
    included) + dissipated; the body's work rows sum to the body's and the bars' Δ energy.
    """

    corners: tuple[str, ...]
    road_work_j: np.ndarray
    dissipated_damper_j: np.ndarray
    dissipated_motor_j: np.ndarray
    dissipated_friction_j: np.ndarray
    dissipated_tire_j: np.ndarray
    dissipated_stop_j: np.ndarray
    body_work_j: np.ndarray
    corner_stored_change_j: np.ndarray  #: Δ of each corner's stored energy [J]
    stored_change_j: float  #: Δ of the whole vehicle's stored energy [J]
    corner_scale_j: np.ndarray  #: each corner's energy scale (largest term, peak spring energy) [J]
    peak_spring_energy_j: float = 0.0
    #: a lossy ball screw's loss ∫ (e − 1) F_g ṡ dt per corner [J] (theory §10.1); None (and not in
    #: :meth:`to_dict`) when no corner has one
    dissipated_screw_j: np.ndarray | None = None

    def dissipated(self) -> np.ndarray:
        """Per corner: passive + EM + friction + tire + stops' damping (+ the screws' loss) [J]."""
        out = (
            self.dissipated_damper_j
            + self.dissipated_motor_j
            + self.dissipated_friction_j
            + self.dissipated_tire_j
            + self.dissipated_stop_j
        )
        return out if self.dissipated_screw_j is None else out + self.dissipated_screw_j

    @property
    def corner_residual_j(self) -> np.ndarray:
        """Per corner: road work − Δ stored − dissipated − body work [J]."""
        return self.road_work_j - self.corner_stored_change_j - self.dissipated() - self.body_work_j

    @property
    def corner_relative_residual(self) -> np.ndarray:
        """Per corner: |residual| over the corner's energy scale [-]."""
        return np.abs(self.corner_residual_j) / np.maximum(self.corner_scale_j, 1e-300)

    @property
    def residual_j(self) -> float:
        """Total road work − Δ stored − dissipated [J]."""
        return float(np.sum(self.road_work_j) - self.stored_change_j - np.sum(self.dissipated()))

    @property
    def relative_residual(self) -> float:
        """|residual| over the run's energy scale (as the quarter car's, :class:`NonlinearEnergyLedger`) [-]."""
        scale = max(
            abs(float(np.sum(self.road_work_j))),
            abs(self.stored_change_j),
            float(np.sum(self.dissipated())),
            self.peak_spring_energy_j,
            1e-300,
        )
        return abs(self.residual_j) / scale

    def _rows(self, i=None) -> dict:
        pick = (lambda a: float(np.sum(a))) if i is None else (lambda a: float(a[i]))
        out = {
            "road_work_j": pick(self.road_work_j),
            "dissipated_damper_j": pick(self.dissipated_damper_j),
            "dissipated_motor_j": pick(self.dissipated_motor_j),
            "dissipated_friction_j": pick(self.dissipated_friction_j),
            "dissipated_tire_j": pick(self.dissipated_tire_j),
            "dissipated_stop_j": pick(self.dissipated_stop_j),
        }
        if self.dissipated_screw_j is not None:
            out["dissipated_screw_j"] = pick(self.dissipated_screw_j)
        return out

    def to_dict(self) -> dict:
        """Totals (the quarter car's ledger keys) and ``corners`` with each corner's rows [J]."""
        d = self._rows()
        d.update(
            {
                "stored_change_j": float(self.stored_change_j),
                "residual_j": self.residual_j,
                "relative_residual": self.relative_residual,
            }
        )
        d["corners"] = {
            c: {
                **self._rows(i),
                "stored_change_j": float(self.corner_stored_change_j[i]),
                "body_work_j": float(self.body_work_j[i]),
                "residual_j": float(self.corner_residual_j[i]),
                "relative_residual": float(self.corner_relative_residual[i]),
            }
            for i, c in enumerate(self.corners)
        }
        return d


# ----------------------------------------------------------------------------- result
@dataclass(frozen=True)
class CornersSimulationResult:
    """Signals of a run on corners, time (sample) axis first (theory §9.7).

    ``time_s`` (N,); ``road_m``, ``stroke``, ``stroke_velocity``, ``tire_deflection``, ``tire_load``,
    ``body_point_acceleration``, ``em_damping`` (N, n_c) in corner order: the wheel stroke ``s = z_u − z_b`` [m]
    and its rate [m/s], the tire deflection ``x_g − z_u`` [m] and load [N], the acceleration of the body point above
    the corner [m/s²], the EM damping ``c`` at the damper [N·s/m] (the law's, or the constant ``c_e``);
    ``forces[element]`` (N, n_c) the elements' forces at the wheel [N] (``passive``, ``motor``, ``friction``,
    ``stop``: ``scale r F_d``); ``states`` (N, 2n) ``[q, q̇]``; ``accelerations`` (N, n) ``q̈``.
    """

    time_s: np.ndarray
    road_m: np.ndarray
    corners: tuple[str, ...]
    body_dofs: tuple[str, ...]
    model: str
    states: np.ndarray = field(repr=False)
    accelerations: np.ndarray = field(repr=False)
    stroke: np.ndarray = field(repr=False)
    stroke_velocity: np.ndarray = field(repr=False)
    tire_deflection: np.ndarray = field(repr=False)
    tire_load: np.ndarray = field(repr=False)
    body_point_acceleration: np.ndarray = field(repr=False)
    em_damping: np.ndarray = field(repr=False)
    forces: dict[str, np.ndarray] = field(repr=False)
    ledger: CornersEnergyLedger = field(repr=False)
    laws: tuple[DampingLaw | None, ...] = ()
    label: str = ""
    road: str = ""
    rtol: float = DEFAULT_RTOL
    steps: int = 0
    rejected_steps: int = 0
    stop_contacts: int = 0

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0])

    def index(self, corner: str) -> int:
        """The column of ``corner``; :class:`SettingsError` naming the corners for another name."""
        if corner not in self.corners:
            raise SettingsError(f"unknown corner {corner!r}: the corners are {', '.join(self.corners)}")
        return self.corners.index(corner)

    def power(self, element: str) -> np.ndarray:
        """Instantaneous power ``F ṡ`` of an element at the wheel [W], (N, n_c)."""
        if element not in ELEMENTS:
            raise SettingsError(f"element must be one of {', '.join(ELEMENTS)}, got {element!r}")
        return self.forces[element] * self.stroke_velocity

    def energy_spent_j(self) -> np.ndarray:
        """Per corner: energy drawn from a store to drive the motor [J], ``∫ max(−P_motor, 0) dt`` by the trapezoidal
        rule over the samples with a bidirectional converter (a law with ``c_min < 0``); exactly 0 for passive
        hardware (the quarter car's :attr:`NonlinearSimulationResult.energy_spent_j`)."""
        out = np.zeros(len(self.corners))
        for i, law in enumerate(self.laws):
            if law is not None and law.c_min < 0.0:
                out[i] = float(np.trapezoid(np.maximum(-self.power("motor")[:, i], 0.0), self.time_s))
        return out

    #: the signal names of :meth:`__getitem__` (the linear vehicle's, :class:`VehicleSimulationResult`) -> attribute
    CORNER_SIGNALS = {
        "suspension_stroke": "stroke",
        "stroke_velocity": "stroke_velocity",
        "tire_deflection": "tire_deflection",
        "tire_load": "tire_load",
        "body_acceleration": "body_point_acceleration",
        "em_damping": "em_damping",
        "road": "road_m",
    }
    BODY_SIGNALS = ("heave_acceleration", "pitch_acceleration", "roll_acceleration")

    @property
    def state_names(self) -> tuple[str, ...]:
        """``[q, q̇]``'s names: the body's coordinates, the wheels' ``z_u_<corner>``, then their rates ``v_…``."""
        dofs = (*self.body_dofs, *(f"z_u_{c}" for c in self.corners))
        return (*dofs, *(f"v_{d}" for d in dofs))

    @property
    def output_units(self) -> dict[str, str]:
        """Output name -> unit, the names :meth:`__getitem__` reads besides the states (the body's accelerations,
        then per corner ``<signal>_<corner>`` and each element's force ``force_<element>_<corner>``)."""
        units = {"heave_acceleration": "m/s²", "pitch_acceleration": "rad/s²", "roll_acceleration": "rad/s²"}
        out = dict(list(units.items())[: len(self.body_dofs)])
        corner_units = {
            "suspension_stroke": "m",
            "stroke_velocity": "m/s",
            "tire_deflection": "m",
            "tire_load": "N",
            "body_acceleration": "m/s²",
            "em_damping": "N·s/m",
        }
        for c in self.corners:
            out.update({f"{k}_{c}": u for k, u in corner_units.items()})
            out.update({f"force_{e}_{c}": "N" for e in self.forces})
        return out

    def __getitem__(self, name: str) -> np.ndarray:
        """One signal (N,) by the linear vehicle's names: ``heave_acceleration`` (``pitch_…``, ``roll_…``), a state
        (``z``, ``v_z_u_fl``, …), ``<signal>_<corner>`` (``suspension_stroke_fl``, ``tire_load_rr``,
        ``body_acceleration_f``, ``em_damping_fl``, ``road_fl``) or ``force_<element>_<corner>``."""
        if name in self.BODY_SIGNALS[: len(self.body_dofs)]:
            return self.accelerations[:, self.BODY_SIGNALS.index(name)]
        states = self.state_names
        if name in states:
            return self.states[:, states.index(name)]
        base, _, corner = name.rpartition("_")
        if corner in self.corners:
            i = self.corners.index(corner)
            if base in self.CORNER_SIGNALS:
                return getattr(self, self.CORNER_SIGNALS[base])[:, i]
            if base.startswith("force_") and base[6:] in self.forces:
                return self.forces[base[6:]][:, i]
            if base.startswith("power_") and base[6:] in self.forces:  # an element's power F ṡ at the wheel [W]
                return self.power(base[6:])[:, i]
        raise KeyError(f"no signal {name!r}; signals: {', '.join((*states, *self.output_units))}")

    @property
    def body_acceleration(self) -> np.ndarray:
        """(N, n_body) the body's accelerations ``z̈ [, θ̈ [, φ̈]]`` [m/s², rad/s²]."""
        return self.accelerations[:, : len(self.body_dofs)]

    def summary(self) -> dict:
        """Totals and ``corners.<name>`` with the quarter car's keys: mean powers [W] (``power_motor_mean_w``,
        ``power_damper_mean_w``, ``power_friction_mean_w``, ``power_tire_mean_w``, ``road_power_mean_w``, from the
        ledger), ``energy_dissipated_friction_j``, ``energy_relative_residual``, RMS values, and the ledger
        ``energy`` (:meth:`CornersEnergyLedger.to_dict`)."""
        L, T = self.ledger, self.duration_s

        def rms(a) -> np.ndarray:
            return np.sqrt(np.mean(np.asarray(a) ** 2, axis=0))

        def powers(i=None) -> dict:
            pick = (lambda a: float(np.sum(a))) if i is None else (lambda a: float(a[i]))
            return {
                "power_motor_mean_w": pick(L.dissipated_motor_j) / T,
                "power_damper_mean_w": pick(L.dissipated_damper_j) / T,
                "power_friction_mean_w": pick(L.dissipated_friction_j) / T,
                "power_tire_mean_w": pick(L.dissipated_tire_j) / T,
                "road_power_mean_w": pick(L.road_work_j) / T,
                "energy_dissipated_friction_j": pick(L.dissipated_friction_j),
            }

        spent = self.energy_spent_j()
        net = L.dissipated_motor_j

        def semiactive(i=None) -> dict:
            pick = (lambda a: float(np.sum(a))) if i is None else (lambda a: float(a[i]))
            p_min = self.power("motor") if i is None else self.power("motor")[:, i]
            return {
                "power_motor_min_w": float(np.min(np.sum(p_min, axis=1) if i is None else p_min)),
                "energy_harvested_j": pick(net) + pick(spent),
                "energy_spent_j": pick(spent),
                "net_energy_j": pick(net),
                "self_powered": pick(net) >= 0.0,
            }

        acc = rms(self.body_acceleration)
        d: dict[str, Any] = {
            "duration_s": T,
            "samples": int(self.time_s.size),
            "body_acceleration_rms": float(acc[0]),
        }
        for k, name in ((1, "pitch_acceleration_rms"), (2, "roll_acceleration_rms")):
            if acc.size > k:
                d[name] = float(acc[k])
        d.update(powers())
        d.update(semiactive())
        d.update(
            {
                "energy_residual_j": L.residual_j,
                "energy_relative_residual": L.relative_residual,
                "integrator_steps": self.steps,
                "rejected_steps": self.rejected_steps,
                "stop_contacts": self.stop_contacts,
                "energy": L.to_dict(),
            }
        )
        rs = {k: rms(getattr(self, k)) for k in ("body_point_acceleration", "stroke", "stroke_velocity")}
        rs["tire_deflection"], rs["tire_load"] = rms(self.tire_deflection), rms(self.tire_load)
        d["corners"] = {
            c: {
                "law": None if self.laws[i] is None else self.laws[i].describe(),  # type: ignore[union-attr]
                **powers(i),
                **semiactive(i),
                "energy_relative_residual": float(L.corner_relative_residual[i]),
                "em_damping_mean_ns_per_m": float(np.mean(self.em_damping[:, i])),
                "body_acceleration_rms": float(rs["body_point_acceleration"][i]),
                "suspension_stroke_rms": float(rs["stroke"][i]),
                "suspension_stroke_peak": float(np.max(np.abs(self.stroke[:, i]))),
                "stroke_velocity_rms": float(rs["stroke_velocity"][i]),
                "tire_deflection_rms": float(rs["tire_deflection"][i]),
                "tire_load_rms": float(rs["tire_load"][i]),
            }
            for i, c in enumerate(self.corners)
        }
        return d

    def to_dataframe(self):
        """One row per sample: ``time_s``, the body's accelerations, and per corner ``<signal>_<corner>``
        (road, stroke, stroke velocity, tire deflection and load, body point acceleration, element forces, EM
        damping), unit-suffixed."""
        import pandas as pd

        from regensus.quantities import column_name

        cols: dict[str, np.ndarray] = {"time_s": self.time_s}
        units = {"z": "m/s²", "theta": "rad/s²", "phi": "rad/s²"}
        for k, dof in enumerate(self.body_dofs):
            cols[column_name(f"{dof}_acceleration", units[dof])] = self.accelerations[:, k]
        per = {
            "road": (self.road_m, "m"),
            "suspension_stroke": (self.stroke, "m"),
            "stroke_velocity": (self.stroke_velocity, "m/s"),
            "tire_deflection": (self.tire_deflection, "m"),
            "tire_load": (self.tire_load, "N"),
            "body_acceleration": (self.body_point_acceleration, "m/s²"),
            "em_damping": (self.em_damping, "N·s/m"),
            **{f"force_{e}": (self.forces[e], "N") for e in ELEMENTS},
        }
        for i, c in enumerate(self.corners):
            for name, (a, unit) in per.items():
                cols[column_name(f"{name}_{c}", unit)] = a[:, i]
        return pd.DataFrame(cols)


# ----------------------------------------------------------------------------- set-up
def _laws(layout: CornerLayout, law) -> tuple[DampingLaw | None, ...]:
    """One law (or None) per corner from ``law``: None, one :class:`DampingLaw` for every corner, or a dict corner ->
    law (corners not named keep their constant ``c_e``)."""
    if law is None:
        return (None,) * layout.n_corners
    if isinstance(law, dict):
        unknown = [k for k in law if k not in layout.corners]
        if unknown:
            raise SettingsError(
                f"law names unknown corner(s) {', '.join(map(repr, unknown))}: the corners of "
                f"{layout.label or 'the system'} are {', '.join(layout.corners)}"
            )
        return tuple(None if law.get(c) is None else check_law(law[c]) for c in layout.corners)
    return (check_law(law),) * layout.n_corners


def _refuse_unmodelled(layout: CornerLayout) -> None:
    """One line for the elements the corners' engine does not run yet (the quarter car's own engine does)."""
    for c, p in zip(layout.corners, layout.params, strict=True):
        quarter = layout.model == "quarter"
        sfx = "" if quarter else f"_{c[0]}"
        where = "" if quarter else f"corner {c}: "
        if p.transmission == "rectifier":
            raise ParameterError(
                f"{where}transmission{sfx} = 'rectifier' is not modelled on a body on corners yet: use the direct "
                "transmission, or simulate the quarter car with regensus.mechanics.nonlinear.simulate_nonlinear"
            )


def _refuse_screw_law(layout: CornerLayout, laws) -> None:
    """One line for a semi-active law at a corner with a lossy screw (its direction indicator reads the constant c_e)."""
    for c, p, law in zip(layout.corners, layout.params, laws, strict=True):
        if law is not None and screw_is_lossy(p):
            quarter = layout.model == "quarter"
            sfx = "" if quarter else f"_{c[0]}"
            where = "" if quarter else f"corner {c}: "
            raise SettingsError(
                f"{where}a semi-active law with eta_screw_fwd{sfx}/eta_screw_back{sfx} < 1 is not modelled: use the "
                "constant c_e, or set the screw efficiencies to 1 with the law"
            )


def _roads(system, layout: CornerLayout, road: Road, duration_s, sample_rate_hz, tracks, tire_damping_frequency):
    """``(t, g (N, n_c), c_t per corner, description)``: the checks every run shares, then the roads sampled."""
    from regensus.mechanics.time_domain import road_samples

    if isinstance(system, QuarterCar):
        if tracks is not None:
            raise SettingsError("tracks sets the coherence of a vehicle's two tracks: a quarter car has one; drop it")
        t, g, tdf = road_samples(system, road, duration_s, sample_rate_hz, tire_damping_frequency)
        ct = np.array([float(system.tire_damping(tdf))])
        return t, np.ascontiguousarray(g[:, None]), ct, road.describe()
    from regensus.mechanics.vehicle_time import (
        corner_roads,
        require_vehicle_samples,
        vehicle_road_description,
    )
    from regensus.roads.iso8608 import ISO8608Road
    from regensus.roads.two_track import as_two_track, check_tracks

    if tire_damping_frequency is not None:
        raise SettingsError(
            "tire_damping_frequency freezes a c_t(f) law of a quarter car; a vehicle takes a constant c_t per axle: "
            "drop it"
        )
    if not isinstance(road, Road):
        raise SettingsError(
            f"road must be a Road (regensus.roads: TwoTrackISORoad, ISO8608Road, Sine, …), got {type(road).__name__}"
        )
    if tracks is not None:
        tracks = check_tracks(tracks)
        if not isinstance(road, ISO8608Road):
            raise SettingsError(
                f"tracks sets the coherence of an ISO 8608 road's two tracks; the {road.describe()} has its own: "
                "drop tracks"
            )
        road = as_two_track(road, tracks)  # type: ignore[assignment]
    for ax in ("f", "r"):
        if getattr(system.params, f"c_t_{ax}") == "law":
            raise ParameterError(
                f"c_t_{ax} = 'law': the vehicle models need a constant tire damping; set c_t_{ax} to a number"
            )
    N = require_vehicle_samples(system, duration_s, sample_rate_hz)
    road.check_bounds()
    if road.amplitude_m is not None:
        check_road_amplitude(road.amplitude_m, f"vehicle simulation on the {road.describe()}")
    f_sine = road.dominant_frequency
    check_sample_rate(
        sample_rate_hz,
        road.max_frequency,
        f"vehicle simulation on the {road.describe()}",
        key_frequency_hz=f_sine or wheel_hop_hz(layout),
        sine=bool(f_sine),
    )
    t = np.arange(N) / float(sample_rate_hz)
    ct = np.array([float(getattr(system.params, f"c_t_{c[0]}")) for c in system.corners])
    return t, corner_roads(system, road, t), ct, vehicle_road_description(road, system.model)


def wheel_hop_hz(layout: CornerLayout) -> float:
    """The highest wheel-hop frequency of the corners [Hz], ``√((r² k_s + k_t) / (m_u + r² b)) / 2π`` at the wheel
    (the body held still; :func:`regensus.mechanics.time_domain.wheel_hop_frequency_hz` of the linear car, which
    reads the linear rates only)."""
    with np.errstate(all="ignore"):
        return max(
            math.sqrt((r * r * p.k_s + p.k_t) / (p.m_u + r * r * p.inertance)) / (2.0 * math.pi)
            for p, r in zip(layout.params, layout.ratio, strict=True)
        )


def _stiffness(layout: CornerLayout) -> np.ndarray:
    """``K = Gᵀ (diag(scale r² k_s) + K_arb) G + Uᵀ diag(scale k_t) U`` at the wheel [N/m, N·m/rad]."""
    ks = np.array([s * r * r * p.k_s for p, r, s in zip(layout.params, layout.ratio, layout.scale, strict=True)])
    kt = np.array([s * p.k_t for p, s in zip(layout.params, layout.scale, strict=True)])
    G = layout.stroke_map
    U = G + layout.body_point_map
    K = G.T @ (np.diag(ks) + layout.anti_roll) @ G + U.T @ np.diag(kt) @ U
    return 0.5 * (K + K.T)


def _initial_state(layout: CornerLayout, g0: np.ndarray) -> np.ndarray:
    """At rest in the springs' static equilibrium on the first road heights (the stops and friction idle there):
    every coordinate at the road's height when the corners' roads are level, else ``K q = Uᵀ k_t g``."""
    n, nb = layout.n_dofs, layout.n_body
    x = np.zeros(2 * n)
    if np.all(g0 == g0[0]):
        x[0] = g0[0]
        x[nb:n] = g0[0]
        return x
    kt = np.array([s * p.k_t for p, s in zip(layout.params, layout.scale, strict=True)])
    U = layout.stroke_map + layout.body_point_map
    x[:n] = np.linalg.solve(_stiffness(layout), U.T @ (kt * g0))
    return x


def _levers(layout: CornerLayout) -> np.ndarray:
    """Per body coordinate the length [m] that turns its tolerance into a height (1 for heave; the largest lever
    of the corners for pitch and roll)."""
    P = layout.body_point_map[:, : layout.n_body]
    out = np.ones(layout.n_body)
    for j in range(1, layout.n_body):
        out[j] = max(float(np.max(np.abs(P[:, j]))), 1e-3)
    return out


def _tolerances(layout: CornerLayout, g: np.ndarray, hs: float, x_init: np.ndarray, ct, rtol: float) -> np.ndarray:
    """``atol`` per slot: ``rtol`` times the run's length ``L``, velocity ``V`` and energy ``E`` scales, the
    quarter car's (:func:`regensus.mechanics.nonlinear.simulate_nonlinear_samples`) on one corner."""
    from regensus.mechanics.corners_kernel import N_LEDGER

    n, nb, nc = layout.n_dofs, layout.n_body, layout.n_corners
    lev = _levers(layout)
    slope = np.diff(g, axis=0) / hs
    pos = np.abs(x_init[:n]).copy()
    vel = np.abs(x_init[n:]).copy()
    pos[:nb] *= lev
    vel[:nb] *= lev
    L = max(float(np.max(np.abs(g))), float(np.max(pos)), 1e-6)
    if nc == 1:  # the quarter car's velocity scale, its wheel-hop mode (so that its steps are the quarter car's)
        p, r = layout.params[0], float(layout.ratio[0])
        f_hop = float(natural_frequencies(p.m_s, p.m_u, p.k_s * r * r, p.k_t, p.inertance * r * r)[1])
    else:  # the corners' wheel hop with the body held still
        f_hop = wheel_hop_hz(layout)
    V = max(float(np.max(np.abs(slope))), float(np.max(vel)), 2 * math.pi * f_hop * L)
    ks = sum(s * (r * r * p.k_s + p.k_t) for p, r, s in zip(layout.params, layout.ratio, layout.scale, strict=True))
    mass = sum(s * (p.m_s + p.m_u) for p, s in zip(layout.params, layout.scale, strict=True))
    E = 0.5 * ks * L * L + 0.5 * mass * V * V
    atol = np.empty(2 * n + N_LEDGER * nc)
    atol[:n] = L
    atol[n : 2 * n] = V
    atol[:nb] /= lev
    atol[n : n + nb] /= lev
    atol[2 * n :] = E
    return rtol * atol


def _stiffness_check(layout, ct, laws, N, hs, what) -> int:
    """``max_steps``; :class:`SettingsError` before the run when a corner is too stiff for the explicit integrator."""
    max_steps = MAX_STEPS_PER_SAMPLE * (N - 1)
    for c, p, r, ctc, law in zip(layout.corners, layout.params, layout.ratio, ct, laws, strict=True):
        cm = None if law is None else law.c_max
        rho = fastest_rate(p, float(ctc), cm) * max(1.0, r * r)
        if (N - 1) * hs * rho / DP5_STABILITY > max_steps:
            where = "" if layout.model == "quarter" else f", corner {c}"
            raise SettingsError(
                f"{what}{where}: its fastest rate (~{rho:.3g} 1/s, {stiffest_term(p, float(ctc), cm)}) needs more "
                f"than {MAX_STEPS_PER_SAMPLE} steps per sample of the explicit integrator: "
                f"{stiffness_fix(p, float(ctc), cm)}"
            )
    return max_steps


def pack(layout: CornerLayout, tire_damping, laws) -> np.ndarray:
    """(n_c, n_coef) the quarter car's coefficient vectors of the corners at the damper
    (:func:`regensus.mechanics.nonlinear.coefficients`), each with its tire damping and law; rows padded with zeros
    to the longest (a force–velocity map's data)."""
    rows = [coefficients(p, float(ct), law) for p, ct, law in zip(layout.params, tire_damping, laws, strict=True)]
    out = np.zeros((len(rows), max(r.size for r in rows)))
    for i, r in enumerate(rows):
        out[i, : r.size] = r
    return out


# ----------------------------------------------------------------------------- simulation
def simulate_vehicle_nonlinear(
    system,
    road: Road,
    duration_s: float,
    sample_rate_hz: float = 1000.0,
    *,
    law=None,
    tracks: str | None = None,
    rtol: float | None = None,
    x0=None,
    tire_damping_frequency=None,
) -> CornersSimulationResult:
    """Simulate a body on corners with its real dampers and laws: a quarter car (one corner) or a half or full car.

    Parameters
    ----------
    system : QuarterCar or Vehicle
        The quarter car, or the half or full car; every corner's elements (theory §10.1: bilinear, blow-off or map
        damper, friction ``F_c``/``c_fric``, stops ``stroke_max``/``k_stop``/``c_stop``, the EM damper, inerter) are
        used, at the damper, through the corner's motion ratio.
    road : Road
        The road (a vehicle: given in space, the rear axle delayed by the wheelbase and the two tracks as
        :func:`regensus.mechanics.vehicle_time.corner_roads` makes them; given in time, every wheel in phase).
    duration_s : float
        Duration [s], > 0.
    sample_rate_hz : float, default 1000.0
        Sample rate [Hz], > 0, above twice the road's highest frequency.
    law : DampingLaw or dict of str to DampingLaw, optional
        A semi-active law setting the EM damping: one for every corner, or per corner name (corners not named keep
        their constant ``c_e``). It reads the damper-side velocities of the body point above its corner and of the
        wheel (theory §9.7). Default: the constant ``c_e`` everywhere.
    tracks : {"isotropic", "identical", "independent"}, optional
        The coherence of an ISO 8608 road's two tracks (a vehicle only; default: the road's own, identical tracks
        for an :class:`~regensus.roads.ISO8608Road`).
    rtol : float, optional
        Relative tolerance of the integrator [-], in [1e-13, 1e-3]. Default 1e-9, with a law 1e-10
        (:data:`~regensus.mechanics.nonlinear.DEFAULT_RTOL`, ``DEFAULT_RTOL_LAW``).
    x0 : array_like, optional
        Initial ``[q, q̇]`` (2n,) [m, rad, m/s, rad/s] (the quarter car: ``[x_s, x_u, v_s, v_u]``). Default: at rest in
        the springs' static equilibrium on the first road heights.
    tire_damping_frequency : float, optional
        The quarter car's ``c_t(f)`` frozen at this frequency [Hz] (as :func:`simulate_nonlinear`); refused on a
        vehicle (constant ``c_t`` per axle).

    Returns
    -------
    CornersSimulationResult
        ``N = round(duration_s · sample_rate_hz) + 1`` samples from ``t = 0``; per-corner signals, the ledger per
        corner and in total, ``summary()``.

    Raises
    ------
    ParameterError
        For a system that is neither, a rectifier or a ``c_t(f)`` law on a vehicle.
    SettingsError
        For a bad road, duration, rate, tracks, law, rtol or x0, too many samples, or a corner too stiff for the
        explicit integrator.
    ResultCheckError
        When the run is not finite, or a corner's or the total ledger's relative residual exceeds
        :data:`~regensus.mechanics.nonlinear.NONLINEAR_LEDGER_BOUND`.

    Warns
    -----
    PlausibilityWarning
        A tire leaving the road, a stroke beyond a typical travel, a velocity beyond a damper map, naming the
        corner.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §9.7 (corners), §10.1–§10.2 (elements, integrator), §10.8–§10.9
       (laws).
    """
    from regensus.mechanics import corners_kernel as ck
    from regensus.mechanics import nonlinear_kernel as nk

    if not isinstance(system, QuarterCar | Vehicle):
        raise ParameterError(
            f"system must be a QuarterCar or a Vehicle, got {type(system).__name__}; build one with "
            "QuarterCar.from_preset(name) or Vehicle.from_preset(name)"
        )
    layout = corner_layout(system)
    laws = _laws(layout, law)
    _refuse_unmodelled(layout)
    _refuse_screw_law(layout, laws)
    any_law = any(x is not None for x in laws)
    rtol = check_number(
        "rtol",
        (DEFAULT_RTOL_LAW if any_law else DEFAULT_RTOL) if rtol is None else rtol,
        lo=RTOL_RANGE[0],
        hi=RTOL_RANGE[1],
        unit="",
    )
    t, g, ct, description = _roads(system, layout, road, duration_s, sample_rate_hz, tracks, tire_damping_frequency)
    N, nc = g.shape
    n = layout.n_dofs
    require_memory(
        float(N) * (8 * (2 * n + ck.N_LEDGER * nc + 2 * n) + BYTES_PER_SAMPLE_CORNER * nc),
        "the nonlinear vehicle simulation",
        "shorten the run or lower the sample rate",
    )
    hs = float(t[1] - t[0])
    what = f"nonlinear simulation of {layout.label or 'the ' + layout.model + ' car'}"
    if x0 is None:
        x_init = _initial_state(layout, g[0])
    else:
        x_init = float_array("x0", x0)
        if x_init.shape != (2 * n,) or not np.all(np.isfinite(x_init)):
            names = [*layout.body_dofs, *(f"z_u_{c}" for c in layout.corners)]
            raise SettingsError(
                f"x0 must be {2 * n} finite numbers [q, q̇] in the order {', '.join(names)} and their rates"
            )
    max_steps = _stiffness_check(layout, ct, laws, N, hs, what)
    coefs = pack(layout, ct, laws)
    atol = _tolerances(layout, g, hs, x_init, ct, rtol)
    ny = 2 * n + ck.N_LEDGER * nc
    n_int = ck.integrated_slots(n, nc, bool(nk.extended(coefs[0])), any(screw_is_lossy(p) for p in layout.params))
    y0 = np.zeros(ny)
    y0[: 2 * n] = x_init
    model = ck.kernel_model(layout, coefs)
    with np.errstate(all="ignore"):
        status, Yk, acc, stats = ck.run(model, g, hs, y0, rtol, atol, n_int, max_steps)
    if status == nk.TOO_MANY_STEPS:
        neg = [x for x in laws if x is not None and x.c_min < 0.0]
        fix = (
            f"the law switches into negative damping (c_min = {neg[0].c_min:g} N·s/m) and chatters: raise --c-min towards 0"
            if neg
            else "raise friction_smoothing_m_s, lower k_stop or loosen rtol"
        )
        raise SettingsError(
            f"{what}: the integrator needed more than {MAX_STEPS_PER_SAMPLE} steps per sample (the model is too stiff "
            f"for it): {fix}"
        )
    if status == nk.NOT_FINITE:
        raise ResultCheckError(f"{what}: the state is not finite; bring the parameters back towards physical values")
    res = _result(system, layout, laws, t, g, ct, Yk, acc, stats, rtol, description, what, model)
    if isinstance(system, Vehicle):  # an ISO road's tire-damping power is set by its band's top (theory §2)
        from regensus.mechanics.time_domain import check_synthesised_band
        from regensus.roads.two_track import as_two_track

        two = as_two_track(road)
        if two is not None:
            tire_w = float(np.sum(res.ledger.dissipated_tire_j)) / res.duration_s
            check_synthesised_band(two, tire_w, f"nonlinear vehicle simulation on the {road.describe()}")
    return res


def _result(system, layout, laws, t, g, ct, Yk, acc, stats, rtol, description, what, model) -> CornersSimulationResult:
    """Signals, ledger and checks of a finished run."""
    from regensus.mechanics import corners_kernel as ck

    N, nc = g.shape
    n, nb = layout.n_dofs, layout.n_body
    G = layout.stroke_map
    qd, qdd = Yk[:, n : 2 * n], acc[:, :n]
    c_e = acc[:, n : n + nc]
    sig = np.empty((ck.N_SIGNALS, N, nc))
    pk = np.empty((ck.N_PEAKS, nc))
    if not ck.corner_signals(model, Yk, acc, g, float(t[1] - t[0]), sig, pk):
        raise ResultCheckError(
            f"{what}: the states or outputs are not finite (NaN or inf): the parameters or settings are beyond what "
            "the model can represent in floating point; bring them back towards physical values"
        )
    s, v, d, tire = sig[ck.SIG_S], sig[ck.SIG_V], sig[ck.SIG_D], sig[ck.SIG_TIRE]
    forces = {e: sig[ck.SIG_PASSIVE + k] for k, e in enumerate(ELEMENTS)}
    e_stop = sig[ck.SIG_STOP_ENERGY]  # (N, n_c) the stop springs' energy [J]
    r, sc = layout.ratio, layout.scale
    # ---- the ledger
    end = Yk[-1] - Yk[0]
    rows = end[2 * n :].reshape(nc, ck.N_LEDGER)
    kt = np.array([p.k_t for p in layout.params]) * sc
    ks = np.array([p.k_s for p in layout.params]) * r * r * sc
    b_w = layout.wheel_inertance()
    mu = np.array([p.m_u for p in layout.params]) * sc
    v_u = qd[:, nb:]

    def corner_energy(k: int) -> np.ndarray:
        return 0.5 * (mu * v_u[k] ** 2 + kt * d[k] ** 2 + ks * s[k] ** 2 + b_w * v[k] ** 2) + e_stop[k]

    M0b = (layout.mass - G.T @ np.diag(b_w) @ G)[:nb, :nb]

    def body_energy(k: int) -> float:
        vb = qd[k, :nb]
        return float(0.5 * vb @ M0b @ vb + 0.5 * s[k] @ layout.anti_roll @ s[k])

    dE = corner_energy(N - 1) - corner_energy(0)
    d_stored = float(np.sum(dE)) + body_energy(N - 1) - body_energy(0)
    s_peak = pk[ck.PK_S]
    peak_spring = 0.5 * np.maximum.reduce([kt * pk[ck.PK_D2], ks * s_peak**2, 2.0 * pk[ck.PK_STOP_ENERGY]])
    col = {name: rows[:, k].copy() for k, name in enumerate(LEDGER_ROWS)}
    if nc == 1:  # one corner: the body work is the body's Δ kinetic energy (not integrated)
        col["body_work_j"] = np.array([body_energy(N - 1) - body_energy(0)])
    diss = sum(col[k] for k in LEDGER_ROWS[:4]) + col["dissipated_stop_j"] + col["dissipated_screw_j"]
    corner_scale = np.max(
        np.vstack([np.abs(col["road_work_j"]), np.abs(dE), diss, np.abs(col["body_work_j"]), peak_spring]), axis=0
    )
    ledger = CornersEnergyLedger(
        layout.corners,
        col["road_work_j"],
        col["dissipated_damper_j"],
        col["dissipated_motor_j"],
        col["dissipated_friction_j"],
        col["dissipated_tire_j"],
        col["dissipated_stop_j"],
        col["body_work_j"],
        dE,
        d_stored,
        corner_scale,
        float(np.max(peak_spring)),
        col["dissipated_screw_j"] if any(screw_is_lossy(p) for p in layout.params) else None,
    )
    neg = [x for x in laws if x is not None and x.c_min < 0.0]
    if neg and not float(np.max(s_peak)) <= UNSTABLE_STROKE_M:
        raise SettingsError(
            f"{what}: with the bidirectional converter the law's negative damping (c_min = {neg[0].c_min:g} N·s/m) "
            f"made the car unstable (a stroke grew beyond {UNSTABLE_STROKE_M:g} m): raise --c-min towards 0, add "
            "passive damping (c_s), or use a law with a groundhook part"
        )
    require_finite({f"energy ledger {k}": v for k, v in col.items()}, what)
    fix = f"tighten rtol (now {rtol:g}) or bring the parameters back towards physical values"
    require_residual(ledger.relative_residual, NONLINEAR_LEDGER_BOUND, what, fix)
    for i, c in enumerate(layout.corners):
        if layout.n_corners > 1:
            require_residual(
                float(ledger.corner_relative_residual[i]), NONLINEAR_LEDGER_BOUND, f"{what}, corner {c}", fix
            )
    # ---- plausibility, naming the corner
    if layout.label and layout.label in designs_named():
        what = "nonlinear simulation"
    tire_peak = pk[ck.PK_TIRE]
    for i, (c, p) in enumerate(zip(layout.corners, layout.params, strict=True)):
        where = what if layout.n_corners == 1 else f"{what}, corner {c}"
        static = sc[i] * (p.m_s + p.m_u) * G_ACC
        check_tire_contact(float(tire_peak[i]), static, where)
        check_stroke(float(s_peak[i]), where)
        if p.passive_map is not None:
            check_map_range(p, float(pk[ck.PK_V_MIN, i]), float(pk[ck.PK_V_MAX, i]), where)
    return CornersSimulationResult(
        t,
        g,
        layout.corners,
        layout.body_dofs,
        layout.model,
        Yk[:, : 2 * n],
        qdd,
        s,
        v,
        d,
        tire,
        sig[ck.SIG_BODY],
        c_e,
        forces,
        ledger,
        laws,
        layout.label,
        description,
        rtol,
        int(stats[0]),
        int(stats[1]),
        int(stats[2]),
    )


__all__ = [
    "CornersEnergyLedger",
    "CornersSimulationResult",
    "pack",
    "simulate_vehicle_nonlinear",
]
