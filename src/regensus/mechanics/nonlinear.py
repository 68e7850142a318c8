"""The quarter car with a nonlinear damper: friction, asymmetric passive damping with blow-off, travel stops
(theory §10.1–§10.2).

The damper's force on the body, with stroke ``s = x_u − x_s`` (positive in compression) and ``ṡ``, is

    F = F_passive(ṡ) + c_e ṡ + F_c tanh(ṡ/v_ε) + c_fric ṡ + k_stop (|s| − s_max)₊ sign(s) + b s̈

* passive: ``c_s_comp ṡ`` for ``ṡ > 0`` (compression), ``c_s_reb ṡ`` for ``ṡ < 0`` (rebound), both ``c_s`` by
  default; beyond the blow-off knee ``|ṡ| > v_blowoff`` the slope is ``c_blowoff``:
  ``sign(ṡ) (c v_blowoff + c_blowoff (|ṡ| − v_blowoff))``;
* EM: ``c_e ṡ`` (the harvestable part);
* friction of the mechanism: Coulomb ``F_c`` smoothed by ``tanh(ṡ/v_ε)``, ``v_ε = friction_smoothing_m_s``
  (default 0.01 m/s: 76 % of ``F_c`` at ``ṡ = v_ε``, 99.9 % at ``4 v_ε``), plus viscous ``c_fric ṡ``;
* or, with ``damper_map`` (a CSV force–velocity table, :mod:`regensus.parameters.damper_map`), the passive force
  piecewise linear in ``ṡ``, extended beyond the table with its end slopes (a warning when a run leaves it);
* stops: springs ``k_stop`` beyond ``|s| = stroke_max`` (their energy is stored, not lost), with the dashpot
  ``c_stop ṡ`` while in contact (its dissipation is the ledger row ``dissipated_stop_j``);
* inerter ``b``: linear, in the mass matrix;
* a lossy ball screw (``eta_screw_fwd``, ``eta_screw_back`` < 1): the generator side ``F_g = b s̈ + c_e ṡ`` reaches
  the stroke as ``F_g/η_fwd`` while ``P_g = F_g ṡ > 0`` (the stroke drives it) and ``F_g·η_back`` while
  ``P_g < 0`` (its flywheel drives the stroke); the sign of ``P_g`` does not depend on the direction (no
  algebraic loop), the direction is a mode of the integration with located switches
  (:func:`regensus.mechanics.corners_kernel.integrate_corners`), and the loss is the ledger row
  ``dissipated_screw_j``.

Energy ledger: road work = Δ(kinetic + springs + tire + inerter flywheel + stop springs) + passive + EM +
friction + tire damping; each dissipated row is a quadrature state of the integration (error-controlled),
and the run checks the balance against :data:`NONLINEAR_LEDGER_BOUND`.

At their defaults (see :func:`is_linear`) the model is the linear quarter car, which
:func:`regensus.mechanics.time_domain.simulate` steps exactly; :func:`simulate_nonlinear` integrates any model
with a compiled Dormand–Prince 5(4) (:mod:`regensus.mechanics.nonlinear_kernel`).

The semi-active car (theory §10.9): ``simulate_nonlinear(..., law=DampingLaw(...))`` sets the EM damping
``c_e(t)`` by a law of :mod:`regensus.mechanics.control_laws`, evaluated at every stage of the integration
(the compiled twin :func:`regensus.mechanics.nonlinear_kernel.law_damping`). The ``add`` law reads the body
acceleration with the EM force at ``c_min`` (no algebraic loop). Passive hardware (``c_e >= 0``, the default):
the motor only brakes, its power ``c_e ṡ² >= 0`` is all harvested, nothing is drawn from a store, so
``energy_spent_j = 0`` and every law is self-powered. A bidirectional converter (``DampingLaw(...,
bidirectional=True)``, ``c_min`` down to ``−c_max``) can also drive the motor: the power is then negative at
times, ``energy_spent_j`` is what the store supplied, and the law is self-powered when the net is >= 0.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from regensus.checks import (
    G_ACC,
    check_stroke,
    check_tire_contact,
    designs_named,
    plausibility,
    require_finite,
    require_memory,
    require_residual,
)
from regensus.errors import ParameterError, ResultCheckError, SettingsError
from regensus.mechanics.control_laws import DampingLaw, motion_arrays
from regensus.mechanics.quarter_car import QuarterCar, natural_frequencies
from regensus.mechanics.time_domain import EnergyLedger, SimulationResult, road_samples
from regensus.parameters.suspension import (
    SuspensionParameters,
)
from regensus.roads import Road
from regensus.roads.checks import check_number, float_array

#: Relative residual of the nonlinear run's energy ledger [-] above which it fails its own check. The
#: integration error of the ledger's quadrature states is controlled with the states': measured ≤ 2e-9 at
#: the default rtol 1e-9 (li2019_car with friction and stops, ISO C at 20 m/s, 600 s).
NONLINEAR_LEDGER_BOUND = 1e-6
#: Default relative tolerance of the integrator [-]
DEFAULT_RTOL = 1e-9
#: Default relative tolerance with a semi-active law [-]: the laws' kinks and switches (skyhook at ṡ = 0 and
#: v_s = 0, ADD's on/off) cost the error control accuracy: skyhook on li2019_car, ISO C at 20 m/s, 1 s, against
#: DOP853 (rtol 1e-10): 1.0e-6 of the peak at 1e-9, 4.3e-7 at 1e-10 (10 % more steps), 9e-9 at 1e-11
DEFAULT_RTOL_LAW = 1e-10
#: Accepted range of rtol [-]
RTOL_RANGE = (1e-13, 1e-3)
#: Bytes a nonlinear run holds per sample: time, road, slope (24), the one-corner vehicle's states and ledger (88)
#: with the quarter car's (80) while they are mapped, accelerations and EM damping (24), outputs (40) and the
#: road's synthesis temporaries (48)
BYTES_PER_SAMPLE_NONLINEAR = 304
#: Stability bound of Dormand–Prince 5(4) along the negative real axis, |h λ| [-]
DP5_STABILITY = 3.3
#: Steps per sample the integrator may take before it gives up (and the run is refused)
MAX_STEPS_PER_SAMPLE = 100

ELEMENTS = ("passive", "motor", "friction", "stop")
#: the ledger rows of the motion rectifier (theory §10.4), in :meth:`NonlinearEnergyLedger.to_dict` only with it
RECTIFIER_ROWS = (
    "dissipated_motor_engaged_j",
    "dissipated_motor_coasting_j",
    "generator_energy_change_j",
    "engagement_loss_j",
)


def is_linear(params: SuspensionParameters) -> bool:
    """Whether the damper is linear: every nonlinear element off (:data:`regensus.parameters.suspension.LINEAR_DEFAULTS`), or an
    asymmetric pair that equals ``c_s``. Then ``simulate``'s exact linear path applies."""
    return bool(params.damper_is_linear)


def nonlinear_elements(params: SuspensionParameters) -> list[str]:
    """Names of the nonlinear parameters that are set (differ from :data:`LINEAR_DEFAULTS`)."""
    return list(params.nonlinear_elements)


def require_linear(params: SuspensionParameters, what: str) -> None:
    """:class:`ParameterError` when ``params`` has nonlinear damper elements, for a linear analysis ``what``."""
    params.require_linear_damper(what)


def coefficients(params: SuspensionParameters, tire_damping: float = 0.0, law: DampingLaw | None = None) -> np.ndarray:
    """The kernel's coefficient vector (slots ``nonlinear_kernel.C_*``) of ``params``, a tire damping [N·s/m]
    and an optional semi-active law setting the EM damping (slots ``LAW*``)."""
    from regensus.mechanics import nonlinear_kernel as nk

    p = params
    table = p.passive_map
    n_map = 0 if table is None else len(table.velocity)
    coef = np.zeros(nk.N_COEF + (4 * n_map - 3 if n_map else 0))
    coef[nk.C_COMP] = p.c_s if p.c_s_comp is None else p.c_s_comp
    coef[nk.C_REB] = p.c_s if p.c_s_reb is None else p.c_s_reb
    coef[nk.V_BLOWOFF] = math.inf if p.v_blowoff is None else p.v_blowoff
    coef[nk.C_BLOWOFF] = 0.0 if p.c_blowoff is None else p.c_blowoff
    coef[nk.C_E] = p.em_damping
    coef[nk.F_C] = p.F_c
    coef[nk.V_EPS] = p.friction_smoothing_m_s
    coef[nk.C_FRIC] = p.c_fric
    coef[nk.S_MAX] = math.inf if p.stroke_max is None else p.stroke_max
    coef[nk.K_STOP] = p.k_stop
    coef[nk.M_S], coef[nk.M_U], coef[nk.B] = p.m_s, p.m_u, p.inertance
    coef[nk.K_S], coef[nk.K_T], coef[nk.C_T] = p.k_s, p.k_t, tire_damping
    coef[nk.B_GEN] = p.generator_inertance if p.transmission == "rectifier" else 0.0
    coef[nk.C_STOP] = p.c_stop
    coef[nk.ETA_FWD], coef[nk.ETA_BACK] = p.eta_screw_fwd, p.eta_screw_back
    if table is not None:  # the map's points, then its segments' anchors and slopes (nonlinear_kernel.MAP_N)
        va, fa, k = table.segments()
        coef[nk.MAP_N] = n_map
        coef[nk.N_COEF :] = np.concatenate([table.velocity, va, fa, k])
    coef[nk.LAW] = nk.LAW_NONE
    if law is not None:
        coef[nk.LAW] = nk.LAW_CODES[law.law]
        coef[nk.LAW_G1] = law.gains[0]
        coef[nk.LAW_G2] = law.gains[-1]
        coef[nk.LAW_C_MIN], coef[nk.LAW_C_MAX] = law.c_min, law.c_max
    return coef


def law_damping(law: DampingLaw, v_s, v_u, a_s=0.0) -> np.ndarray:
    """The damping [N·s/m] of ``law`` by the compiled kernel's twin of :meth:`DampingLaw.damping` (the one the
    integrator evaluates; equal to the numpy law bit for bit).

    Parameters
    ----------
    law : DampingLaw
        The semi-active law.
    v_s, v_u : array_like
        Body and wheel velocity [m/s].
    a_s : array_like, default 0
        Body acceleration [m/s²] (the ``add`` law).

    Returns
    -------
    numpy.ndarray
        ``c`` in ``[law.c_min, law.c_max]`` [N·s/m], the broadcast shape of the inputs.
    """
    from regensus.mechanics import nonlinear_kernel as nk

    law = check_law(law)
    v_s, v_u, a_s = motion_arrays(v_s, v_u, a_s)
    out = np.empty(v_s.size)
    vs, vu, acc = (np.ascontiguousarray(x).ravel() for x in (v_s, v_u, a_s))
    nk.law_dampings(nk.LAW_CODES[law.law], law.gains[0], law.gains[-1], law.c_min, law.c_max, vs, vu, acc, out)
    return out.reshape(v_s.shape)


def check_law(law) -> DampingLaw:
    """``law`` if it is a :class:`DampingLaw`, else :class:`SettingsError` in one line."""
    if not isinstance(law, DampingLaw):
        raise SettingsError(
            f"law must be a DampingLaw (regensus.mechanics.control_laws: DampingLaw('skyhook', (2500.0,)) or "
            f"parse_law('skyhook:2500')), got {type(law).__name__}"
        )
    return law


def damper_force(params: SuspensionParameters, stroke, stroke_velocity) -> dict[str, np.ndarray]:
    """Forces of the damper's elements on the body (without the inerter).

    Parameters
    ----------
    params : SuspensionParameters
        The damper's coefficients.
    stroke : array_like
        Stroke ``s = x_u − x_s`` [m], positive in compression.
    stroke_velocity : array_like
        ``ṡ`` [m/s], broadcastable with ``stroke``.

    Returns
    -------
    dict of str to numpy.ndarray
        ``passive``, ``motor``, ``friction``, ``stop`` [N], the broadcast shape.

    Raises
    ------
    SettingsError
        For values that are not finite numbers.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §10.1.
    """
    from regensus.mechanics import nonlinear_kernel as nk

    if not isinstance(params, SuspensionParameters):
        raise ParameterError(
            f"params must be SuspensionParameters, got {type(params).__name__}; e.g. QuarterCar.from_preset(name).params"
        )
    s_in, v_in = float_array("stroke", stroke), float_array("stroke_velocity", stroke_velocity)
    try:
        s, v = np.broadcast_arrays(s_in, v_in)
    except ValueError:
        raise SettingsError(
            f"stroke {s_in.shape} and stroke velocity {v_in.shape} must have broadcastable shapes"
        ) from None
    if not (np.all(np.isfinite(s)) and np.all(np.isfinite(v))):
        raise SettingsError("stroke and stroke velocity must be finite")
    out = np.empty((s.size, 4))
    nk.damper_forces(np.ascontiguousarray(s).ravel(), np.ascontiguousarray(v).ravel(), coefficients(params), out)
    return {name: out[:, i].reshape(s.shape) for i, name in enumerate(ELEMENTS)}


@dataclass(frozen=True)
class NonlinearEnergyLedger(EnergyLedger):
    """:class:`EnergyLedger` with the mechanism friction as its own row (theory §10.2).

    ``stored_change_j`` includes the stop springs' energy; ``dissipated_damper_j`` is the passive damper's
    (bilinear, blow-off) dissipation; ``dissipated_friction_j`` = ∫ (F_c tanh(ṡ/v_ε) + c_fric ṡ) ṡ dt.
    """

    dissipated_friction_j: float = 0.0  #: ∫ F_friction ṡ dt [J]
    stop_energy_peak_j: float = 0.0  #: largest energy held in a stop spring at a sample [J]
    #: the motion rectifier's rows (theory §10.4; in :meth:`to_dict` only with it): the EM dissipation while
    #: the clutch is engaged and while the generator coasts (their sum is ``dissipated_motor_j``), the change of
    #: the generator flywheel's kinetic energy ½ b_g w² (part of ``stored_change_j``) and the clutch's
    #: engagement loss (plastic impacts; 0 to rounding when the speeds match at engagement, as they do with the
    #: events located)
    rectifier: bool = False
    dissipated_motor_engaged_j: float = 0.0
    dissipated_motor_coasting_j: float = 0.0
    generator_energy_change_j: float = 0.0
    engagement_loss_j: float = 0.0
    #: the stops' damping (theory §10.1; in :meth:`to_dict` only with ``c_stop`` and stops): ∫ c_stop ṡ² dt over
    #: the stop contacts [J]
    stop_damping: bool = False
    dissipated_stop_j: float = 0.0
    #: the lossy ball screw (theory §10.1; in :meth:`to_dict` only with ``eta_screw_fwd`` or ``eta_screw_back``
    #: < 1): ∫ (e − 1) F_g ṡ dt, the loss between the stroke and the generator side [J]
    screw_loss: bool = False
    dissipated_screw_j: float = 0.0

    @property
    def relative_residual(self) -> float:
        scale = max(
            abs(self.road_work_j),
            abs(self.stored_change_j),
            self.dissipated_damper_j
            + self.dissipated_motor_j
            + self.dissipated_tire_j
            + self.dissipated_friction_j
            + self.engagement_loss_j
            + self.dissipated_stop_j
            + self.dissipated_screw_j,
            self.peak_spring_energy_j,
            1e-300,
        )
        return abs(self.residual_j) / scale

    def to_dict(self) -> dict:
        d = super().to_dict()
        d["relative_residual"] = self.relative_residual
        del d["rectifier"]
        del d["stop_damping"]
        del d["screw_loss"]
        if not self.screw_loss:
            del d["dissipated_screw_j"]
        if not self.stop_damping:
            del d["dissipated_stop_j"]
        if not self.rectifier:
            for k in RECTIFIER_ROWS:
                del d[k]
        return d


@dataclass(frozen=True)
class NonlinearSimulationResult(SimulationResult):
    """:class:`SimulationResult` of the nonlinear quarter car. ``damper_force`` excludes the stops: the
    signal ``stop_force`` [N] is theirs; ``power_damper_w``, ``power_motor_w``, ``power_friction_w`` [W] are
    each element's ``F ṡ``. ``c_s`` is the symmetric ``c_s`` parameter (see ``params`` for the others)."""

    params: SuspensionParameters | None = None
    steps: int = 0  #: accepted integrator steps
    rejected_steps: int = 0
    stop_contacts: int = 0  #: contact changes located (events)
    rtol: float = DEFAULT_RTOL
    law: DampingLaw | None = None  #: the semi-active law that set the EM damping (None: the constant ``c_e``)
    em_damping_signal: np.ndarray | None = None  #: the law's EM damping at the samples [N·s/m] (with a law)
    #: with the motion rectifier (theory §10.4): the generator's stroke-equivalent speed w [m/s] and whether the
    #: clutch is engaged (1.0/0.0) at the samples, and the clutch switches (engagements and disengagements)
    generator_speed_signal: np.ndarray | None = None
    clutch_engaged_signal: np.ndarray | None = None
    clutch_switches: int = 0
    #: with a lossy ball screw (theory §10.1): the force factor e at the samples (1/η_fwd while the stroke drives
    #: the generator side, η_back while it is driven back), and the direction switches
    screw_factor_signal: np.ndarray | None = None
    screw_switches: int = 0

    def element_forces(self) -> dict[str, np.ndarray]:
        """``passive``, ``motor``, ``friction``, ``stop`` forces on the body [N] at the samples."""
        assert self.params is not None
        rate = self.states[:, 3] - self.states[:, 1]
        forces = damper_force(self.params, self.states[:, 2] - self.states[:, 0], rate)
        if self.em_damping_signal is not None:
            forces["motor"] = self.em_damping_signal * rate
        if self.clutch_engaged_signal is not None:  # the rectifier: EM force on the stroke only while engaged
            forces["motor"] = forces["motor"] * self.clutch_engaged_signal
        return forces

    @property
    def engaged_fraction(self) -> float | None:
        """Share of the samples at which the rectifier's clutch is engaged [-] (None without the rectifier)."""
        return None if self.clutch_engaged_signal is None else float(np.mean(self.clutch_engaged_signal))

    @property
    def power_motor_min_w(self) -> float:
        """The smallest instantaneous EM power ``c_e ṡ²`` (rectifier: ``c_e w²``) at the samples [W]: ≥ 0 for
        passive hardware."""
        return float(np.min(self["power_motor_w"]))

    @property
    def energy_harvested_j(self) -> float:
        """Energy the EM damper absorbs while it brakes [J] (all of it harvested: ideal EMD): the ledger's exact
        ``∫ c_e ṡ² dt`` plus :attr:`energy_spent_j`, so that harvested − spent is the ledger's net exactly."""
        return float(self.energy.dissipated_motor_j) + self.energy_spent_j

    @property
    def energy_spent_j(self) -> float:
        """Energy drawn from the store to drive the motor [J]: ``∫ max(−c ṡ², 0) dt`` by the trapezoidal rule over
        the samples with a bidirectional converter (a law with ``c_min < 0``, theory §10.8); exactly 0 for passive
        hardware, whose force always has the sign of the stroke velocity."""
        if self.law is None or self.law.c_min >= 0.0:
            return 0.0
        pushed = np.maximum(-self["power_motor_w"], 0.0)
        return float(np.trapezoid(pushed, self.time_s))

    @property
    def net_energy_j(self) -> float:
        """Harvested minus spent [J]: the ledger's ``∫ c_e ṡ² dt``, exact."""
        return float(self.energy.dissipated_motor_j)

    @property
    def self_powered(self) -> bool:
        """Whether the run harvests at least what it spends (``net_energy_j >= 0``)."""
        return self.net_energy_j >= 0.0

    def semiactive_summary(self) -> dict:
        """The semi-active car's energy and its law: ``law`` (its description, or the constant ``c_e``),
        ``power_motor_mean_w``, ``power_motor_min_w`` [W], ``energy_harvested_j``, ``energy_spent_j``,
        ``net_energy_j`` [J], ``self_powered``, ``energy_relative_residual`` [-]."""
        return {
            "law": self.law.describe() if self.law is not None else f"constant c_e = {self.c_e:g} N·s/m",
            "power_motor_mean_w": self.mean_power_motor_w,
            "power_motor_min_w": self.power_motor_min_w,
            "energy_harvested_j": self.energy_harvested_j,
            "energy_spent_j": self.energy_spent_j,
            "net_energy_j": self.net_energy_j,
            "self_powered": self.self_powered,
            "energy_relative_residual": self.energy.relative_residual,
        }

    def __getitem__(self, name: str) -> np.ndarray:
        key = {"power_damper_w": "passive", "power_motor_w": "motor", "power_friction_w": "friction"}
        if name == "power_motor_w" and self.generator_speed_signal is not None:  # the generator's, coasting too
            return self.c_e * self.generator_speed_signal**2
        if name in key:
            return self.element_forces()[key[name]] * (self.states[:, 3] - self.states[:, 1])
        if name == "stop_force":
            return self.element_forces()["stop"]
        return super().__getitem__(name)

    @property
    def mean_power_friction_w(self) -> float:
        """Mean power lost to the mechanism friction, from the ledger [W]."""
        assert isinstance(self.energy, NonlinearEnergyLedger)
        return self.energy.dissipated_friction_j / (self.time_s[-1] - self.time_s[0])


def stroke_inertance(params: SuspensionParameters) -> float:
    """The inertance that always acts on the stroke [kg]: all of ``b`` for the direct transmission (through a
    lossy screw at least ``η_back b``, theory §10.1); with the motion rectifier (theory §10.4) the screw's side
    only, ``b − generator_inertance``."""
    if params.transmission == "rectifier":
        return max(params.inertance - params.generator_inertance, 0.0)
    return params.inertance * params.eta_screw_back


def screw_is_lossy(params: SuspensionParameters) -> bool:
    """Whether the quarter car's ball screw loses power (``eta_screw_fwd`` or ``eta_screw_back`` < 1, theory
    §10.1): then the run integrates the screw's direction as a mode (``corners_kernel.integrate_corners``)."""
    return params.eta_screw_fwd != 1.0 or params.eta_screw_back != 1.0


def check_map_range(params: SuspensionParameters, v_min: float, v_max: float, what: str) -> None:
    """A :class:`~regensus.errors.PlausibilityWarning` when the stroke velocity [m/s] left the damper map's table
    (the force there is extrapolated with the end segment's slope, theory §10.1)."""
    table = params.passive_map
    if table is None:
        return
    lo, hi = table.velocity_range
    if v_min < lo or v_max > hi:
        plausibility(
            f"{what}: the stroke velocity spans [{v_min:.3g}, {v_max:.3g}] m/s, beyond the damper map's table "
            f"[{lo:g}, {hi:g}] m/s: the force there is extrapolated with the end segments' slopes; extend the map"
        )


#: stroke [m] beyond which a run with a bidirectional converter is taken as unstable (ten times a typical travel:
#: no suspension moves that far; a passive law cannot grow, an active one can pump energy into the car)
UNSTABLE_STROKE_M = 1.0


def _check_rtol(rtol) -> float:
    return check_number("rtol", rtol, lo=RTOL_RANGE[0], hi=RTOL_RANGE[1], unit="")


def fastest_rate(params: SuspensionParameters, tire_damping: float = 0.0, em_damping_max: float | None = None) -> float:
    """An upper estimate of the model's fastest rate |λ| [1/s]: the largest of the damping rates (friction
    linearised at ṡ = 0: ``F_c/v_ε``; the EM damping ``em_damping_max`` [N·s/m], default ``c_e``) and the natural
    frequencies with the stops engaged."""
    p = params
    mu = p.m_s * p.m_u / (p.m_s + p.m_u) + stroke_inertance(p)  # mass of the relative motion (coasting: least)
    c_em = (p.em_damping if em_damping_max is None else em_damping_max) / p.eta_screw_fwd
    c_max = passive_rate_damping(p) + c_em + p.c_fric + p.F_c / p.friction_smoothing_m_s + stop_damping(p)
    k_rel = p.k_s + (p.k_stop if p.stroke_max is not None else 0.0) + p.k_t
    m_min = min(mu, p.m_u)
    return float(max(c_max / mu + tire_damping / p.m_u, math.sqrt(k_rel / m_min)))


def rate_terms(
    params: SuspensionParameters, tire_damping: float = 0.0, em_damping_max: float | None = None
) -> dict[str, float]:
    """The terms of :func:`fastest_rate` [1/s] by their cause: ``passive``, ``em``, ``c_fric``, ``friction``
    (``F_c/v_ε``), ``tire`` (damping), ``stop`` (the natural frequency with the stops engaged; without
    stops the springs') and ``c_stop`` (the stops' damping)."""
    p = params
    mu = p.m_s * p.m_u / (p.m_s + p.m_u) + stroke_inertance(p)
    c_em = (p.em_damping if em_damping_max is None else em_damping_max) / p.eta_screw_fwd
    k_rel = p.k_s + (p.k_stop if p.stroke_max is not None else 0.0) + p.k_t
    return {
        "passive": passive_rate_damping(p) / mu,
        "em": c_em / mu,
        "c_fric": p.c_fric / mu,
        "friction": p.F_c / p.friction_smoothing_m_s / mu,
        "tire": tire_damping / p.m_u,
        "stop": math.sqrt(k_rel / min(mu, p.m_u)),
        "c_stop": stop_damping(p) / mu,
    }


#: what each term of :func:`rate_terms` comes from, and how to lower it
RATE_CAUSES = {
    "passive": ("the passive damping c_s/c_s_comp/c_s_reb/c_blowoff", "lower the passive damping"),
    "em": ("the EM damping c_e (a law's c_max)", "lower c_e (or --c-max)"),
    "c_fric": ("the viscous friction c_fric", "lower c_fric"),
    "friction": ("F_c/friction_smoothing_m_s", "raise friction_smoothing_m_s or lower F_c"),
    "tire": ("the tire damping c_t", "lower c_t"),
    "stop": ("k_stop with the springs", "lower k_stop"),
    "c_stop": ("the stops' damping c_stop", "lower c_stop"),
}


def passive_rate_damping(params: SuspensionParameters) -> float:
    """The passive damper's steepest slope [N·s/m]: the largest of ``c_s_comp``, ``c_s_reb``, ``c_blowoff``, or of
    the map's segments' |slopes| (theory §10.1)."""
    if params.passive_map is not None:
        return float(max(abs(k) for k in params.passive_map.segments()[2]))
    coef = (params.c_s if c is None else c for c in (params.c_s_comp, params.c_s_reb))
    return float(max(*coef, 0.0 if params.c_blowoff is None else params.c_blowoff))


def stop_damping(params: SuspensionParameters) -> float:
    """The stops' damping in force [N·s/m]: ``c_stop`` with stops, else 0."""
    return params.c_stop if params.stroke_max is not None else 0.0


def stiffest_term(params: SuspensionParameters, tire_damping: float = 0.0, em_damping_max: float | None = None) -> str:
    """``"mostly from <cause>"``: the largest term of :func:`rate_terms`."""
    terms = rate_terms(params, tire_damping, em_damping_max)
    return "mostly from " + RATE_CAUSES[max(terms, key=terms.__getitem__)][0]


def stiffness_fix(params: SuspensionParameters, tire_damping: float = 0.0, em_damping_max: float | None = None) -> str:
    """How to lower the largest term of :func:`rate_terms`."""
    terms = rate_terms(params, tire_damping, em_damping_max)
    return RATE_CAUSES[max(terms, key=terms.__getitem__)][1]


def simulate_nonlinear_samples(
    model: QuarterCar,
    time_s,
    road_m,
    x0=None,
    rtol: float | None = None,
    tire_damping_frequency=None,
    road_description: str = "",
    law: DampingLaw | None = None,
) -> NonlinearSimulationResult:
    """Simulate the nonlinear quarter car driven by sampled road displacement.

    Parameters
    ----------
    model : QuarterCar
        The quarter car; its nonlinear damper elements (theory §10.1) are used, linear ones too.
    time_s : array_like
        Sample times [s], 1-D, uniformly spaced and increasing, at least 3.
    road_m : array_like
        Road displacement ``x_g`` [m] at ``time_s``, piecewise linear between samples.
    x0 : array_like, optional
        Initial state ``[x_s, v_s, x_u, v_u]`` [m, m/s, m, m/s]. Default: at rest on the road.
    rtol : float, optional
        Relative tolerance of the integrator [-], in [1e-13, 1e-3]; absolute tolerances are ``rtol`` times
        the run's length, velocity and energy scales. Default :data:`DEFAULT_RTOL`, with a ``law``
        :data:`DEFAULT_RTOL_LAW`.
    tire_damping_frequency : float, optional
        Frequency [Hz] at which a tire-damping law is frozen; required with the law.
    road_description : str, default ""
        Description of the road, carried by the result.
    law : DampingLaw, optional
        A semi-active law setting the EM damping ``c_e(t)`` in ``[law.c_min, law.c_max]`` from the state (theory
        §10.9); it replaces the model's constant ``c_e``. Default: the constant ``c_e``.

    Returns
    -------
    NonlinearSimulationResult

    Raises
    ------
    ParameterError
        For a ``model`` that is not a :class:`QuarterCar`.
    SettingsError
        For bad samples, ``x0``, ``rtol`` or ``law``, more memory than available, or a model so stiff (friction
        smoothing, stop stiffness) that the explicit integrator would need more than
        :data:`MAX_STEPS_PER_SAMPLE` steps per sample.
    ResultCheckError
        When the result is not finite or the ledger's relative residual exceeds :data:`NONLINEAR_LEDGER_BOUND`.

    Warns
    -----
    PlausibilityWarning
        Tire leaving the road, stroke beyond a typical travel.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §10.1 (forces), §10.2 (integrator, ledger).
    """
    from regensus.mechanics import nonlinear_kernel as nk

    if not isinstance(model, QuarterCar):
        raise ParameterError(
            f"model must be a QuarterCar, got {type(model).__name__}; build one with QuarterCar.from_preset(name)"
        )
    rectifier = model.params.transmission == "rectifier"
    screw = screw_is_lossy(model.params)
    if law is not None:
        law = check_law(law)
        if rectifier:
            raise SettingsError(
                "a semi-active law with transmission = 'rectifier' is not modelled: use the constant c_e, or "
                "transmission = 'direct' with the law"
            )
        if screw:
            raise SettingsError(
                "a semi-active law with eta_screw_fwd/eta_screw_back < 1 is not modelled: use the constant c_e, "
                "or set the screw efficiencies to 1 with the law"
            )
    rtol = _check_rtol((DEFAULT_RTOL if law is None else DEFAULT_RTOL_LAW) if rtol is None else rtol)
    t = float_array("time_s", time_s)
    g = np.ascontiguousarray(float_array("road_m", road_m), dtype=float)
    if t.ndim != 1 or t.shape != g.shape or t.size < 3:
        raise SettingsError("time and road must be 1-D arrays of the same length (>= 3)")
    require_memory(
        t.size * float(BYTES_PER_SAMPLE_NONLINEAR),
        "the nonlinear simulation",
        "shorten the run or lower the sample rate",
    )
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(g))):
        raise SettingsError("time and road samples must be finite (no NaN or inf)")
    dts = np.diff(t)
    hs = float((t[-1] - t[0]) / (t.size - 1))
    if not hs > 0 or float(np.max(np.abs(dts - hs))) > 1e-6 * hs:
        raise SettingsError("time samples must be uniformly spaced and increasing")
    p = model.params
    if p.c_t == "law" and tire_damping_frequency is None:
        raise SettingsError("c_t follows the law c_t(f): give tire_damping_frequency (Hz), or set c_t to a constant")
    tdf = (
        None
        if tire_damping_frequency is None
        else check_number("tire_damping_frequency", tire_damping_frequency, lo=0.0, strict=True, unit="Hz")
    )
    ct = float(model.tire_damping(tdf))
    x_init = np.array([g[0], 0.0, g[0], 0.0]) if x0 is None else float_array("x0", x0)
    if x_init.shape != (4,) or not np.all(np.isfinite(x_init)):
        raise SettingsError("x0 must be 4 finite numbers [x_s, v_s, x_u, v_u]")
    what = f"nonlinear simulation of {model.label or 'the quarter car'}"
    N = t.size
    rho = fastest_rate(p, ct, None if law is None else law.c_max)
    max_steps = MAX_STEPS_PER_SAMPLE * (N - 1)
    if (t[-1] - t[0]) * rho / DP5_STABILITY > max_steps:
        raise SettingsError(
            f"{what}: its fastest rate (~{rho:.3g} 1/s, {stiffest_term(p, ct, None if law is None else law.c_max)}) "
            f"needs more than {MAX_STEPS_PER_SAMPLE} steps per sample of the explicit integrator: "
            f"{stiffness_fix(p, ct, None if law is None else law.c_max)}"
        )
    coef = coefficients(p, ct, law)
    # tolerance scales: length L, velocity V, energy E of the run
    slope = np.diff(g) / hs
    L = max(float(np.max(np.abs(g))), float(np.max(np.abs(x_init[[0, 2]]))), 1e-6)
    f_hop = float(natural_frequencies(p.m_s, p.m_u, p.k_s, p.k_t, p.inertance)[1])
    V = max(float(np.max(np.abs(slope))), float(np.max(np.abs(x_init[[1, 3]]))), 2 * math.pi * f_hop * L)
    E = 0.5 * (p.k_s + p.k_t) * L * L + 0.5 * (p.m_s + p.m_u) * V * V
    atol = rtol * np.array([L, V, L, V, E, E, E, E, E, E] + ([E] if screw else []))
    n_y = nk.N_Y_RECT if rectifier else (nk.N_Y_SCREW if screw else nk.N_Y)
    y0 = np.zeros(n_y)
    y0[:4] = x_init
    Yk = np.empty((N, n_y))
    acc = np.empty((N, 3))
    engaged = np.empty(N)
    with np.errstate(all="ignore"):
        if rectifier:  # the generator starts engaged, turning at |ṡ(0)| (theory §10.4)
            y0[nk.Y_W] = abs(x_init[3] - x_init[1])
            stats = np.zeros(5, dtype=np.int64)
            status = nk.integrate_rectifier(coef, g, hs, y0, rtol, atol, max_steps, Yk, acc, engaged, stats)
        else:  # the one-corner vehicle through the corners' integrator (theory §9.7, §10.2), any screw
            status, Yk, acc, stats = _one_corner(model, coef, g, hs, y0, rtol, atol, max_steps, screw)
    if status == nk.TOO_MANY_STEPS:
        if law is not None and law.c_min < 0.0:  # the law switches into negative damping: it chatters, no element
            fix = f"the law switches into negative damping (c_min = {law.c_min:g} N·s/m) and chatters: raise --c-min towards 0"
        else:
            fix = "raise friction_smoothing_m_s, lower k_stop or loosen rtol"
        raise SettingsError(
            f"{what}: the integrator needed more than {MAX_STEPS_PER_SAMPLE} steps per sample (the model is too "
            f"stiff for it): {fix}"
        )
    if status == nk.NOT_FINITE:
        raise ResultCheckError(f"{what}: the state is not finite; bring the parameters back towards physical values")
    X = Yk[:, :4]
    require_finite({"states": Yk, "accelerations": acc}, what)
    v_g = np.append(slope, slope[-1])
    stroke = X[:, 2] - X[:, 0]
    rate = X[:, 3] - X[:, 1]
    forces = damper_force(p, stroke, rate)
    c_e_signal = None
    if law is not None:
        c_e_signal = np.ascontiguousarray(acc[:, 2])
        forces["motor"] = c_e_signal * rate
    b_stroke = np.full(N, p.inertance)
    w_signal = engaged_signal = None
    b_g = p.generator_inertance if rectifier else 0.0
    if rectifier:
        w_signal = np.ascontiguousarray(acc[:, 2])
        engaged_signal = np.ascontiguousarray(engaged)
        forces["motor"] = forces["motor"] * engaged_signal
        b_stroke = p.inertance - b_g * (1.0 - engaged_signal)
    screw_signal = None
    motor_on_stroke = forces["motor"]
    if screw:  # the stroke sees e (b s̈ + c_e ṡ): the generator side through the screw
        screw_signal = np.ascontiguousarray(acc[:, 2])
        b_stroke = p.inertance * screw_signal
        motor_on_stroke = forces["motor"] * screw_signal
    Y = np.empty((N, 5))
    Y[:, 0] = acc[:, 0]
    Y[:, 1] = g - X[:, 2]
    Y[:, 2] = stroke
    Y[:, 3] = p.k_t * Y[:, 1] + ct * (v_g - X[:, 3])
    Y[:, 4] = b_stroke * (acc[:, 1] - acc[:, 0]) + forces["passive"] + motor_on_stroke + forces["friction"]
    require_finite({"outputs": Y}, what)

    def flywheel(k: int) -> float:  # the rectifier's generator, ½ b_g w², in place of its share of ½ b ṡ²
        return float(0.5 * b_g * (Yk[k, nk.Y_W] ** 2 - rate[k] ** 2)) if rectifier else 0.0

    def stored(k: int) -> float:
        e_stop = 0.0
        if p.stroke_max is not None:
            e_stop = 0.5 * p.k_stop * max(abs(stroke[k]) - p.stroke_max, 0.0) ** 2
        return float(model.energy_stored(X[k], g[k])) + e_stop + flywheel(k)

    end = Yk[-1] - Yk[0]
    passive, motor, friction, tire, road = (float(end[i]) for i in range(4, 9))
    stop_loss = float(end[nk.Y_STOP])
    screw_loss = float(end[nk.Y_SCREW]) if screw else 0.0
    coast = engage_loss = 0.0
    motor_engaged = motor
    if rectifier:
        coast, engage_loss = float(end[nk.Y_COAST]), float(end[nk.Y_ENGAGE])
        motor = motor_engaged + coast
    d_stored = stored(N - 1) - stored(0)
    over = np.maximum(np.abs(stroke) - p.stroke_max, 0.0) if p.stroke_max is not None else np.zeros(1)
    ledger = NonlinearEnergyLedger(
        road,
        d_stored,
        passive,
        motor,
        tire,
        road - d_stored - passive - motor - tire - friction - engage_loss - stop_loss - screw_loss,
        float(0.5 * max(p.k_t * np.max(Y[:, 1] ** 2), p.k_s * np.max(stroke**2), p.k_stop * np.max(over**2))),
        friction,
        float(0.5 * p.k_stop * np.max(over**2)),
        rectifier,
        motor_engaged if rectifier else 0.0,
        coast,
        0.5 * b_g * float(Yk[-1, nk.Y_W] ** 2 - Yk[0, nk.Y_W] ** 2) if rectifier else 0.0,
        engage_loss,
        p.c_stop != 0.0 and p.stroke_max is not None,
        stop_loss,
        screw,
        screw_loss,
    )
    if law is not None and law.c_min < 0.0 and not float(np.max(np.abs(stroke))) <= UNSTABLE_STROKE_M:
        raise SettingsError(
            f"{what}: with the bidirectional converter the law's negative damping (c_min = {law.c_min:g} N·s/m) "
            f"made the car unstable (the stroke grew beyond {UNSTABLE_STROKE_M:g} m): raise --c-min towards 0, add "
            "passive damping (c_s), or use a law with a groundhook part"
        )
    require_finite({f"energy ledger {k}": v for k, v in asdict(ledger).items()}, what)
    require_residual(
        ledger.relative_residual,
        NONLINEAR_LEDGER_BOUND,
        what,
        f"tighten rtol (now {rtol:g}) or bring the parameters back towards physical values",
    )
    if model.label and model.label in designs_named():  # the warning names the design already: not twice
        what = "nonlinear simulation"
    check_tire_contact(float(np.max(np.abs(Y[:, 3]))), (p.m_s + p.m_u) * G_ACC, what)
    check_stroke(float(np.max(np.abs(stroke))), what)
    check_map_range(p, float(np.min(rate)), float(np.max(rate)), what)
    return NonlinearSimulationResult(
        t,
        g,
        np.ascontiguousarray(X),
        Y,
        ledger,
        p.em_damping if c_e_signal is None else float(np.mean(c_e_signal)),
        p.c_s,
        ct,
        model.label,
        road_description,
        params=p,
        steps=int(stats[0]),
        rejected_steps=int(stats[1]),
        stop_contacts=int(stats[2]),
        rtol=rtol,
        law=law,
        em_damping_signal=c_e_signal,
        generator_speed_signal=w_signal,
        clutch_engaged_signal=engaged_signal,
        clutch_switches=int(stats[4]) if rectifier else 0,
        screw_factor_signal=screw_signal,
        screw_switches=int(stats[4]) if screw else 0,
    )


def _one_corner(model: QuarterCar, coef: np.ndarray, g: np.ndarray, hs: float, y0, rtol, atol, max_steps, screw=False):
    """The direct transmission's run on :func:`regensus.mechanics.corners_kernel.integrate_corners` (the quarter
    car is the one-corner vehicle): its state ``[x_s, x_u, v_s, v_u, ledger…]`` and tolerances in the corners'
    order, back in the quarter car's (``Y_*`` slots, the body-work slot dropped; with a lossy ``screw`` its loss in
    ``Y_SCREW``). Returns ``(status, Y, acc, stats)``, ``acc`` (N, 3) body and wheel accelerations and the EM
    damping, or with the screw its force factor ``e``; ``stats`` [accepted, rejected, stop events, evaluations,
    screw switches]."""
    from regensus.mechanics import corners_kernel as ck
    from regensus.mechanics import nonlinear_kernel as nk
    from regensus.mechanics.corners import corner_layout

    order = [nk.Y_XS, nk.Y_XU, nk.Y_VS, nk.Y_VU]  # the corners' [q, q̇] from the quarter car's slots
    ny = 4 + ck.N_LEDGER
    yc = np.zeros(ny)
    yc[:4] = y0[order]
    tol = np.empty(ny)
    tol[:4] = atol[order]
    tol[4:] = atol[nk.Y_PASSIVE]  # the energy scale
    n_int = ck.integrated_slots(2, 1, bool(nk.extended(coef)), screw)
    model_c = ck.kernel_model(corner_layout(model), coef[None, :])
    status, Yc, acc, stats = ck.run(model_c, g[:, None], hs, yc, rtol, tol, n_int, max_steps)
    Yk = np.empty((g.size, nk.N_Y_SCREW if screw else nk.N_Y))
    Yk[:, order] = Yc[:, :4]
    Yk[:, nk.Y_PASSIVE : nk.N_Y] = Yc[
        :, 4 : 4 + nk.N_Y - 4
    ]  # the ledger's slots in the same order (L_PASSIVE … L_STOP)
    if screw:
        Yk[:, nk.Y_SCREW] = Yc[:, 4 + ck.L_SCREW]
    return status, Yk, acc[:, [0, 1, 3 if screw else 2]], stats


def simulate_nonlinear(
    model: QuarterCar,
    road: Road,
    duration_s: float,
    sample_rate_hz: float = 1000.0,
    rtol: float | None = None,
    x0=None,
    tire_damping_frequency=None,
    law: DampingLaw | None = None,
) -> NonlinearSimulationResult:
    """Simulate the quarter car with its nonlinear damper on a road, its EM damping constant or set by a law.

    Parameters
    ----------
    model : QuarterCar
        The quarter car.
    road : Road
        Road input, sampled at the simulation's times and piecewise linear between them.
    duration_s : float
        Duration [s], > 0.
    sample_rate_hz : float, default 1000.0
        Output sample rate [Hz], > 0, above twice the road's highest frequency.
    rtol : float, optional
        Relative tolerance of the integrator [-]; default :data:`DEFAULT_RTOL`, with a ``law``
        :data:`DEFAULT_RTOL_LAW`.
    x0 : array_like, optional
        Initial state ``[x_s, v_s, x_u, v_u]`` [m, m/s, m, m/s]. Default: at rest on the road.
    tire_damping_frequency : float, optional
        Frequency [Hz] at which a tire-damping law is frozen. Default: the road's own frequency (a sine),
        else the undamped wheel-hop frequency.
    law : DampingLaw, optional
        A semi-active law setting the EM damping (theory §10.9); default None: the model's constant ``c_e``,
        exactly as without it.

    Returns
    -------
    NonlinearSimulationResult
        ``N = round(duration_s · sample_rate_hz) + 1`` samples from ``t = 0``.

    Raises
    ------
    ParameterError, SettingsError, ResultCheckError
        As :func:`simulate_nonlinear_samples`; and for a road that is not a :class:`~regensus.roads.Road`,
        a bad duration or sample rate, or road content above the Nyquist frequency.

    Warns
    -----
    PlausibilityWarning
        As :func:`simulate_nonlinear_samples`, and for a road amplitude beyond the plausible.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §10.2, §10.8 (laws), §10.9 (the semi-active car).
    """
    if law is not None:
        law = check_law(law)
    if not isinstance(model, QuarterCar):
        raise ParameterError(
            f"model must be a QuarterCar, got {type(model).__name__}; build one with QuarterCar.from_preset(name)"
        )
    t, g, tire_damping_frequency = road_samples(model, road, duration_s, sample_rate_hz, tire_damping_frequency)
    return simulate_nonlinear_samples(model, t, g, x0, rtol, tire_damping_frequency, road.describe(), law=law)
