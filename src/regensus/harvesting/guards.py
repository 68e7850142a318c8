"""Numerical guards of the harvesting chain: step rule, resource limits, state bound, steady-state window.

Both kernels are explicit midpoint (RK2) integrators with a fixed step. They are
stable and accurate only if the step resolves the circuit's fastest modes, so
every run first derives those modes from the parameters (:func:`fastest_modes`):
the eigenvalues of the linearised circuit in each topology (rectifier with two
or three phases conducting or open; MOSFET on, freewheeling diode conducting,
inductor idle; resistive load), coupled to the quarter car through the ball
screw, plus closed-form time constants that name the parameters behind them.

* switched fidelity (:func:`switched_substeps`): the midpoint steps per switch
  state are raised until ``h |λ| ≤ KAPPA_REAL`` and ``h |Im λ| ≤ KAPPA_OSC``
  for every mode (``h = T_pwm / n_sub``), and the bridge's commutation rate
  ``6 p ω`` obeys the oscillatory bound; above :data:`MAX_SUBSTEPS` the run is
  refused, naming the time constant and the fix;
* averaged fidelity (:func:`averaged_step`): the step (0.2 ms by default) is
  shortened until every mode has ``|z| ≤ KAPPA_REAL`` and an amplification
  ``|1 + z + z²/2|`` that grows it by at most :data:`MAX_GROWTH` over the run
  (``z = h λ``); below :data:`AVERAGED_MIN_STEP_S` the run is refused.

After the run, :func:`check_states` refuses non-finite states and capacitor
voltages beyond what the sources can supply (an energy bound), and
:func:`steady_state` decides whether the averaging window is in steady state.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np

from regensus.checks import require_finite, require_fraction, require_memory
from regensus.errors import ResultCheckError, SettingsError
from regensus.jit import announce_compiles
from regensus.parameters.electrical import ElectricalParameters

announce_compiles()  # "compiling … (first run only)" on an interactive stderr

#: largest ``h |λ|`` allowed for any mode (the midpoint rule is stable on the negative real axis up to 2)
KAPPA_REAL = 1.0
#: most amplitude growth the averaged kernel's midpoint rule may give any mode over a run (a lightly damped
#: mode: ``|1 + z + z²/2| > 1`` by ``(h ω)⁴/8`` per step)
MAX_GROWTH = 0.01
#: largest ``h |Im λ|`` (and ``h p ω``) allowed in the switched kernel: switching excites the LC
#: resonances every PWM period, so they are resolved, not only kept stable
KAPPA_OSC = 0.1
#: most midpoint steps per switch state of the switched kernel
MAX_SUBSTEPS = 1000
#: the largest ``h ω₀`` on the L_s–C_in resonance ``ω₀ = 1/√(2 L_s C_in)`` when the DC side is stepped by the implicit
#: midpoint rule (theory §3.6): its frequency error ``(h ω₀)²/12`` stays below 3 % (li2019_rig at 0.2 ms: 0.55;
#: longer steps let the ledger miss 7.9e-3 at 0.3 ms, 2.5e-2 at 0.5 ms and 0.15 at 2 ms)
IMPLICIT_RESOLVE = 0.6
#: the averaged kernel's default and shortest steps [s]
AVERAGED_DEFAULT_STEP_S = 2e-4
AVERAGED_MIN_STEP_S = 1e-6
AVERAGED_MAX_STEP_S = 2e-3
#: most PWM periods of a switched run, and most steps of an averaged run
MAX_PWM_PERIODS = 50_000_000
MAX_AVERAGED_STEPS = 1_000_000_000
#: most midpoint steps a switched run may take in all (≈ 5 min at ≈ 0.3 µs per step)
MAX_SWITCHED_STEPS = 1_000_000_000
#: energy-ledger bounds on ``relative_residual`` (measured on the presets: switched ≤ 3e-4, averaged ≤ 2.2e-2)
SWITCHED_LEDGER_BOUND = 2e-3
AVERAGED_LEDGER_BOUND = 5e-2
#: steady-state tolerance of the window means (relative), see :func:`steady_state`
STEADY_TOLERANCE = 0.02
#: powers below this are treated as zero in the steady-state comparison [W]
POWER_FLOOR_W = 1e-6
#: highest reference damping accepted [N·s/m] (passenger-car dampers: 1e3–1e4; the PI saturates long before)
MAX_REFERENCE_DAMPING = 1e7
#: a DC-link voltage above this multiple of the peak line-to-line back-EMF draws a plausibility warning (the
#: rectifier and the phase inductance alone lift C_in at most to twice the EMF: ``½C(v² − v0²) ≤ E C (v − v0)``)
DC_LINK_EMF_RATIO = 2.0
#: bytes per record row held by a run and its result (record, added signals, DataFrame/CSV copy)
BYTES_PER_ROW = 8 * 80
#: bytes per kernel step for the drive and reference inputs (time, road, reference)
BYTES_PER_INPUT = 8 * 4


@dataclass(frozen=True)
class Mode:
    """One closed-form time scale of the chain: ``rate`` [1/s], oscillatory or not, and what sets it."""

    rate: float  #: |λ| [1/s] (relaxation) or ω [rad/s] (oscillation)
    oscillatory: bool
    what: str  #: e.g. "L_s = 1e-09 H gives an L/R time constant L_s/(r_s + R_d) of 8.2e-10 s"
    fix: str  #: e.g. "raise L_s"
    #: outside the DC side (the stroke's damping, the supercapacitor's charge): explicit when the DC side is implicit
    explicit: bool = False
    #: the largest ``h · rate`` the implicit DC side allows for this mode (its accuracy; 0: none)
    resolve: float = 0.0


@dataclass(frozen=True)
class Modes:
    """The fastest modes of the chain: eigenvalues of the linearised topologies and named closed forms."""

    eigenvalues: np.ndarray  #: every topology's eigenvalues [1/s], concatenated
    named: tuple[Mode, ...]

    def worst(self, kappa_real: float, kappa_osc: float) -> Mode:
        """The named mode that demands the shortest step."""
        return max(self.named, key=lambda m: m.rate / (kappa_osc if m.oscillatory else kappa_real))

    def explicit_part(self) -> Modes:
        """The modes left explicit when the DC side is stepped by the implicit midpoint rule (theory §3.6): the
        stroke's damping by the generator and the mechanism's friction, the supercapacitor's charge (the named
        modes outside the DC side, as real eigenvalues ``−rate``); the DC side's modes are A-stable there."""
        named = tuple(m for m in self.named if m.explicit) + tuple(
            Mode(
                m.rate / m.resolve,
                False,
                f"{m.what} (resolved by the implicit DC side at h·ω <= {m.resolve:g})",
                m.fix,
                True,
            )
            for m in self.named
            if m.resolve > 0
        )
        return Modes(np.array([complex(-m.rate) for m in named]), named)


def kind_of(value: Any) -> str:
    """``value``'s type for a message: 'a str', 'an int', 'None'."""
    if value is None:
        return "None"
    name = type(value).__name__
    return f"{'an' if name[0].lower() in 'aeiou' else 'a'} {name}"


def as_real(value: Any, name: str, unit: str) -> float:
    """``value`` as a float, or :class:`SettingsError` if it is not a real number (booleans refused)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise SettingsError(f"{name} must be a number in {unit}, got {kind_of(value)}")
    return float(value)


def _fmt(x: float) -> str:
    return f"{x:.3g}"


def _per(t: float) -> float:
    """``1/t``, infinite for a time that underflowed to 0."""
    return 1.0 / t if t > 0 else math.inf


def _car_matrices(car, ct: float):
    p = car.params
    b = p.inertance
    det = p.m_s * p.m_u + b * (p.m_s + p.m_u)
    Minv = np.array([[p.m_u + b, b], [b, p.m_s + b]]) / det
    K = np.array([[p.k_s, -p.k_s], [-p.k_s, p.k_s + p.k_t]])
    C = np.array([[p.c_s, -p.c_s], [-p.c_s, p.c_s + ct]])
    m_rel = b + p.m_s * p.m_u / (p.m_s + p.m_u)  # the stroke's effective mass (inerter + reduced mass)
    return Minv, K, C, m_rel


def _topology_matrices(
    el: ElectricalParameters, car, ct, G, resistive_load, fidelity, duties, r_c: float
) -> list[np.ndarray]:
    """Linearised state matrices of each topology (two-phase loop for the rectifier)."""
    mats = []
    mech = car is not None
    if mech:
        Minv, K, C, _ = _car_matrices(car, ct)
    if fidelity == "switched":
        k = math.sqrt(3.0) * el.K_e  # peak line-to-line EMF per rad/s, and torque per loop ampere
        rects = [(2 * el.L_s, 2 * (el.r_s + el.R_d)), (1.5 * el.L_s, 1.5 * (el.r_s + el.R_d)), (None, None)]
        convs = ["res"] if resistive_load else ["on", "off", "idle"]
        cases = [(r, c, None) for r in rects for c in convs]
    else:
        k = 3.0 * math.sqrt(3.0) / math.pi * el.K_e
        r_dc = 2 * (el.r_s + el.R_d) + r_c
        cases = [((2 * el.L_s, r_dc), c, d) for d in duties for c in ("ccm", "dcm")]
    for (L_eq, R_eq), conv, d in cases:
        names = (["x_s", "v_s", "x_u", "v_u"] if mech else []) + (["j"] if L_eq else []) + ["v_dc"]
        if conv in ("on", "off", "ccm"):
            names.append("i_L")
        if conv in ("on", "off", "idle"):
            names.append("v_o")
            if el.store == "supercap":
                names.append("q")
        ix = {name: i for i, name in enumerate(names)}
        A = np.zeros((len(names), len(names)))
        if mech:
            A[ix["x_s"], ix["v_s"]] = A[ix["x_u"], ix["v_u"]] = 1.0
            pos, vel = (ix["x_s"], ix["x_u"]), (ix["v_s"], ix["v_u"])
            MK, MC = Minv @ K, Minv @ C
            for r in range(2):
                for c in range(2):
                    A[vel[r], pos[c]] -= MK[r, c]
                    A[vel[r], vel[c]] -= MC[r, c]
            if L_eq:
                f = G * k / el.eta_screw  # screw force: +f j on the body, −f j on the wheel
                A[vel[0], ix["j"]] += (Minv[0, 0] - Minv[0, 1]) * f
                A[vel[1], ix["j"]] += (Minv[1, 0] - Minv[1, 1]) * f
        vd = ix["v_dc"]
        if L_eq:
            assert R_eq is not None
            jj = ix["j"]
            A[jj, jj] = -R_eq / L_eq
            A[jj, vd] = -1.0 / L_eq
            if mech:
                A[jj, ix["v_u"]] += G * k / L_eq
                A[jj, ix["v_s"]] -= G * k / L_eq
            A[vd, jj] = 1.0 / el.C_in
        if conv == "res":
            A[vd, vd] = -1.0 / (resistive_load * el.C_in)
        elif conv == "on":
            i = ix["i_L"]
            A[i, vd] = 1.0 / el.L_f
            A[i, i] = -(el.R_on + el.R_Lf) / el.L_f
            A[vd, i] = -1.0 / el.C_in
        elif conv == "off":
            i = ix["i_L"]
            A[i, ix["v_o"]] = -1.0 / el.L_f
            A[i, i] = -(el.R_d + el.R_Lf) / el.L_f
            A[ix["v_o"], i] = 1.0 / el.C_out
        elif conv == "ccm":
            # averaged CCM; the store is stepped exactly, so v_o is the battery behind R_bat as seen
            # through (1 − d) (quasi-static: R_bat C_out is integrated exactly)
            assert d is not None
            i = ix["i_L"]
            A[i, vd] = d / el.L_f
            A[i, i] = -(d * el.R_on + el.R_Lf + (1 - d) * el.R_d + (1 - d) ** 2 * el.R_bat) / el.L_f
            A[vd, i] = -d / el.C_in
        elif conv == "dcm":
            assert d is not None
            A[vd, vd] = -(d * d / (2 * el.L_f * el.f_pwm)) / el.C_in  # mean switch current d² T v_dc / (2 L_f)
        if "v_o" in ix:
            o = ix["v_o"]
            A[o, o] = -1.0 / (el.R_bat * el.C_out)
            if "q" in ix:
                q = ix["q"]
                A[o, q] = 1.0 / (el.C_sc * el.R_bat * el.C_out)
                A[q, o] = 1.0 / el.R_bat
                A[q, q] = -1.0 / (el.R_bat * el.C_sc)
        mats.append(A)
    return mats


def fastest_modes(
    el: ElectricalParameters,
    car,
    lead: float,
    omega_max: float | None,
    resistive_load: float | None,
    fidelity: str,
    duty: float | None,
) -> Modes:
    """The chain's fast modes for the step rule.

    Parameters
    ----------
    el : ElectricalParameters
        The chain.
    car : QuarterCar or None
        The quarter car (None on the dynamometer).
    lead : float
        Ball-screw lead [m/rev].
    omega_max : float or None
        Highest rotor speed [rad/s] if known (the dynamometer's), for the back-EMF's frequency and
        the averaged rectifier's commutation resistance.
    resistive_load : float or None
        DC-link load resistor [Ω] (switched baseline) or None.
    fidelity : {"switched", "averaged"}
    duty : float or None
        A fixed duty, or None for the controller's range ``duty_min … duty_max``.

    Returns
    -------
    Modes
        Eigenvalues [1/s] of every linearised topology and the closed-form time scales.
    """
    G = 2 * math.pi / lead
    ct = float(car.params.c_t) if car is not None and car.params.c_t != "law" else 0.0
    r_c = 3 * el.p * (omega_max or 0.0) * el.L_s / math.pi  # averaged rectifier: commutation resistance
    L_s, L_f, C_in, C_out = el.L_s, el.L_f, el.C_in, el.C_out
    named: list[Mode] = []
    add = named.append
    if fidelity == "switched":
        tau = L_s / (el.r_s + el.R_d)
        add(
            Mode(
                _per(tau),
                False,
                f"L_s = {_fmt(L_s)} H gives an L/R time constant L_s/(r_s + R_d) of {_fmt(tau)} s",
                "raise L_s",
            )
        )
        w = _per(math.sqrt(1.5 * L_s * C_in))
        add(
            Mode(
                w,
                True,
                f"L_s = {_fmt(L_s)} H and C_in = {_fmt(C_in)} F resonate at 1/√(1.5 L_s C_in) = {_fmt(w)} rad/s",
                "raise C_in or L_s",
            )
        )
    else:
        tau = 2 * L_s / (2 * el.r_s + 2 * el.R_d + r_c)
        add(
            Mode(
                _per(tau),
                False,
                f"L_s = {_fmt(L_s)} H gives the rectifier's DC side a time constant "
                f"2 L_s/(2 r_s + 2 R_d + R_c) of {_fmt(tau)} s",
                "raise L_s",
            )
        )
        w = _per(math.sqrt(2 * L_s * C_in))
        add(
            Mode(
                w,
                True,
                f"L_s = {_fmt(L_s)} H and C_in = {_fmt(C_in)} F resonate at 1/√(2 L_s C_in) = {_fmt(w)} rad/s",
                "raise C_in or L_s",
                resolve=IMPLICIT_RESOLVE,
            )
        )
    if resistive_load:
        tau = resistive_load * C_in
        add(
            Mode(
                _per(tau),
                False,
                f"C_in = {_fmt(C_in)} F on the {_fmt(resistive_load)} Ω load gives a time constant of {_fmt(tau)} s",
                "raise C_in or the load resistance",
            )
        )
    else:
        tau = L_f / (el.R_on + el.R_Lf + el.R_d + el.R_bat)
        add(
            Mode(
                _per(tau),
                False,
                f"L_f = {_fmt(L_f)} H gives an L/R time constant L_f/(R_on + R_Lf + R_d + R_bat) of {_fmt(tau)} s",
                "raise L_f",
            )
        )
        w = _per(math.sqrt(L_f * C_in))
        add(
            Mode(
                w,
                True,
                f"L_f = {_fmt(L_f)} H and C_in = {_fmt(C_in)} F resonate at 1/√(L_f C_in) = {_fmt(w)} rad/s",
                "raise C_in or L_f",
            )
        )
        if fidelity == "switched" or el.R_bat > 0.5 * math.sqrt(L_f / C_out):
            w = _per(math.sqrt(L_f * C_out))
            add(
                Mode(
                    w,
                    True,
                    f"L_f = {_fmt(L_f)} H and C_out = {_fmt(C_out)} F resonate at 1/√(L_f C_out) = {_fmt(w)} rad/s",
                    "raise C_out or L_f",
                )
            )
        if fidelity == "switched":  # the averaged kernel steps the store exactly
            if el.store == "supercap":
                tau = el.R_bat / (1 / C_out + 1 / el.C_sc)
                what = f"C_out = {_fmt(C_out)} F and C_sc = {_fmt(el.C_sc)} F (in series) behind R_bat = "
                what += f"{_fmt(el.R_bat)} Ω give a time constant of {_fmt(tau)} s"
                add(Mode(_per(tau), False, what, "raise C_out, C_sc or R_bat"))
            else:
                tau = el.R_bat * C_out
                add(
                    Mode(
                        _per(tau),
                        False,
                        f"R_bat = {_fmt(el.R_bat)} Ω and C_out = {_fmt(C_out)} F give a time constant of {_fmt(tau)} s",
                        "raise C_out or R_bat",
                    )
                )
        elif el.store == "supercap":  # the averaged kernel holds the supercapacitor's voltage over a step
            tau = el.R_bat * el.C_sc
            add(
                Mode(
                    _per(tau),
                    False,
                    f"C_sc = {_fmt(el.C_sc)} F behind R_bat = {_fmt(el.R_bat)} Ω gives a time constant of {_fmt(tau)} s",
                    "raise C_sc or R_bat",
                    True,
                )
            )
    if omega_max and fidelity == "switched":
        w = 6 * el.p * omega_max  # the bridge commutates six times per electrical period
        add(
            Mode(
                w,
                True,
                f"the rotor at {_fmt(omega_max)} rad/s makes the bridge commutate at 6 p ω = {_fmt(w)} rad/s",
                "lower the rotor speed",
            )
        )
    if car is not None:
        _, _, _, m_rel = _car_matrices(car, ct)
        k = math.sqrt(3.0) * el.K_e * G
        rate = k * k / (el.eta_screw * 2 * (el.r_s + el.R_d) * m_rel)
        add(
            Mode(
                rate,
                False,
                f"the generator damps the stroke at (√3 K_e 2π/lead)²/(η 2 (r_s + R_d) m_rel) = {_fmt(rate)} 1/s",
                "raise r_s or lower K_e",
                True,
            )
        )
        p = car.params
        if p.F_c > 0.0 or p.c_fric > 0.0:  # the mechanism's friction, linearised at ṡ = 0 (theory §10)
            rate = (p.F_c / p.friction_smoothing_m_s + p.c_fric) / m_rel
            add(
                Mode(
                    rate,
                    False,
                    f"the mechanism's friction damps the stroke at (F_c/v_ε + c_fric)/m_rel = {_fmt(rate)} 1/s",
                    "raise friction_smoothing_m_s or lower F_c, c_fric",
                    True,
                )
            )
    rates = np.array([m.rate for m in named])
    if not np.all(np.isfinite(rates)) or rates.max() > 1e15:
        return Modes(np.array([complex(np.inf)]), tuple(named))
    if fidelity == "averaged" and duty is not None and not resistive_load:
        # a fixed duty has no controller to damp the L_f–C_in exchange: the averaged model's DCM/CCM switching
        # excites its undamped 1/√(L_f C_in) resonance, so that rate is resolved (li2019_rig with C_in = 47 µF
        # at 100 rad/s, duty 0.4: at 0.2 ms the DC link swings to −7.4 V and the ledger misses 6 %; at 0.1 ms
        # P_out is that of a 20 µs step to 1e-12)
        w = _per(math.sqrt(L_f * C_in))
        add(
            Mode(
                w,
                False,
                f"L_f = {_fmt(L_f)} H and C_in = {_fmt(C_in)} F resonate at 1/√(L_f C_in) = {_fmt(w)} rad/s under a "
                "fixed duty",
                "raise C_in or L_f",
            )
        )
    duties = [duty] if duty is not None else list(np.linspace(el.duty_min, el.duty_max, 5))
    mats = _topology_matrices(el, car, ct, G, resistive_load, fidelity, duties, r_c)
    if not all(np.all(np.isfinite(A)) for A in mats):  # a reciprocal overflowed: beyond any step
        return Modes(np.array([complex(np.inf)]), tuple(named))
    eig = np.concatenate([np.linalg.eigvals(A) for A in mats if A.size])
    if fidelity == "averaged" and not resistive_load and el.store == "supercap":
        eig = np.append(eig, -_per(el.R_bat * el.C_sc))  # the supercapacitor's charge, stepped explicitly
    if fidelity == "averaged" and duty is not None and not resistive_load:
        eig = np.append(eig, -_per(math.sqrt(L_f * C_in)))  # the fixed duty's L_f–C_in rate (above)
    return Modes(eig, tuple(named))


def _required_rate(modes: Modes, kappa_real: float, kappa_osc: float) -> float:
    """Largest of |λ|/κ_real and |Im λ|/κ_osc over the eigenvalues and the named modes [1/s]."""
    lam = modes.eigenvalues
    need = float(np.max(np.abs(lam))) / kappa_real if lam.size else 0.0
    if lam.size:
        need = max(need, float(np.max(np.abs(lam.imag))) / kappa_osc)
    for m in modes.named:
        need = max(need, m.rate / (kappa_osc if m.oscillatory else kappa_real))
    return need


def switched_substeps(requested: int, el: ElectricalParameters, modes: Modes) -> int:
    """Midpoint steps per switch state: at least ``requested``, more if the fastest mode needs them.

    Raises
    ------
    SettingsError
        If more than :data:`MAX_SUBSTEPS` would be needed; the message names the time constant and the fix.
    """
    T = 1.0 / el.f_pwm
    need = _required_rate(modes, KAPPA_REAL, KAPPA_OSC) * T
    if not math.isfinite(need) or need > MAX_SUBSTEPS:
        m = modes.worst(KAPPA_REAL, KAPPA_OSC)
        h_min = T / MAX_SUBSTEPS
        raise SettingsError(
            f"{m.what}, too fast for the switched model's shortest step of {_fmt(h_min)} s "
            f"({MAX_SUBSTEPS} midpoint steps per switch state of the {_fmt(T)} s PWM period): {m.fix}"
        )
    return max(int(requested), int(math.ceil(need - 1e-9)))


def _stable(z: np.ndarray, n_steps: float) -> bool:
    """The midpoint rule's step condition for every ``z = h λ``: ``|z| <= KAPPA_REAL`` and an amplification
    ``|1 + z + z²/2|`` that grows no mode by more than :data:`MAX_GROWTH` over ``n_steps`` steps."""
    if not z.size:
        return True
    with np.errstate(over="ignore", invalid="ignore"):
        amp = np.abs(1 + z + 0.5 * z * z)
    return bool(np.all(np.abs(z) <= KAPPA_REAL) and n_steps * max(float(np.max(amp)) - 1.0, 0.0) <= MAX_GROWTH)


def averaged_step(step_s: float | None, modes: Modes, duration: float) -> float:
    """The averaged kernel's step [s]: ``step_s`` if given (refused if the modes need a shorter one),
    else :data:`AVERAGED_DEFAULT_STEP_S` shortened until every mode is stable and resolved.

    Raises
    ------
    SettingsError
        For a given ``step_s`` that is too long, or when even :data:`AVERAGED_MIN_STEP_S` is.
    """
    lam = modes.eigenvalues
    if not np.all(np.isfinite(lam)):
        lam = np.array([complex(1e300)])
    m = modes.worst(KAPPA_REAL, KAPPA_REAL)

    def ok(h: float) -> bool:
        return _stable(h * lam, duration / h)

    if step_s is not None:
        if not ok(step_s):
            h = averaged_step(None, modes, duration)
            raise SettingsError(
                f"{m.what}, too fast for the averaged step of {_fmt(step_s)} s: use step_s <= {_fmt(h)} s or {m.fix}"
            )
        return float(step_s)
    h = AVERAGED_DEFAULT_STEP_S
    if ok(h):
        return h
    while not ok(h):
        h *= 0.8
        if h < AVERAGED_MIN_STEP_S:
            raise SettingsError(
                f"{m.what}, too fast for the averaged model's shortest step of {_fmt(AVERAGED_MIN_STEP_S)} s: "
                f"{m.fix} or use fidelity='switched'"
            )
    # round down to 2 significant digits (a reproducible number, still stable)
    e = math.floor(math.log10(h)) - 1
    return math.floor(h / 10**e + 1e-9) * 10**e


def check_step_after(
    what: str, fidelity: str, step: float, el: ElectricalParameters, modes: Modes, omega_max: float, duration: float
):
    """After a road run: the step still resolves the modes at the highest rotor speed the road reached.

    ``step`` is the substeps per switch state (switched) or the step [s] (averaged).

    Raises
    ------
    ResultCheckError
        If the rotor's speed made a mode too fast for the step the run used.
    """
    if fidelity == "switched":
        need = _required_rate(modes, KAPPA_REAL, KAPPA_OSC) / el.f_pwm
        ok = need <= step * (1 + 1e-9)
        fix = f"use substeps >= {math.ceil(need)} (CLI --substeps, API simulate_harvester(substeps=...)) or a smaller road amplitude"
    else:
        ok = _stable(step * modes.eigenvalues, duration / step)
        fix = "use a shorter step_s or fidelity='switched'"
    if not ok:
        raise ResultCheckError(
            f"{what}: the stroke drove the rotor to {_fmt(omega_max)} rad/s, where the circuit's fastest mode is "
            f"too fast for the step the run used ({fix})"
        )


def check_resources(n_steps: int, n_rows: int, what: str, fix: str, extra_bytes: float = 0.0) -> None:
    """Refuse a run whose inputs (``n_steps`` kernel steps) and record (``n_rows`` rows) would not fit in memory."""
    require_memory(n_steps * BYTES_PER_INPUT + n_rows * BYTES_PER_ROW + extra_bytes, what, fix)


# ---------------------------------------------------------------------------------------- after the run
@numba.njit(cache=True)
def record_scan(rec, lo, hi, i_v_dc, i_v_out, i_omega, i_v_rel, i_a_rel, i_force):
    """One pass over a record (rows × columns).

    Returns max |v_dc|, max |v_out|, max |ω| and Σ ω² over every row (NaN propagates into the maxima),
    the column sums over the window rows ``lo … hi − 1``, and over them Σ a_rel v_rel, Σ Q v_rel, Σ v_rel²
    (for the achieved damping ``(b Σ a_rel v − Σ Q v) / Σ v²``).
    """
    a = 0.0
    b = 0.0
    c = 0.0
    sq = 0.0
    sums = np.zeros(rec.shape[1])
    s_av = 0.0
    s_fv = 0.0
    s_vv = 0.0
    for k in range(rec.shape[0]):
        x = abs(rec[k, i_v_dc])
        if not x <= a:
            a = x
        x = abs(rec[k, i_v_out])
        if not x <= b:
            b = x
        w = rec[k, i_omega]
        x = abs(w)
        if not x <= c:
            c = x
        sq += w * w
        if lo <= k < hi:
            for j in range(rec.shape[1]):
                sums[j] += rec[k, j]
            v = rec[k, i_v_rel]
            s_av += rec[k, i_a_rel] * v
            s_fv += rec[k, i_force] * v
            s_vv += v * v
    return a, b, c, sq, sums, s_av, s_fv, s_vv


def rating_excess(el: ElectricalParameters, omega_peak: float, torque_rms: float, power_mean: float) -> str:
    """The machine's ratings a run exceeded, in one phrase ("" when none is set or none exceeded; theory §3.6).

    ``omega_peak`` the peak rotor speed [rad/s] against ``omega_max_rated``, ``torque_rms`` the RMS generator
    torque over the averaging window [N·m] (of the record's row means, so at most the true RMS) against
    ``T_rated``, ``power_mean`` the window's mean generator power [W] against ``P_rated``.
    """
    over = []
    for value, rating, name, unit, kind in (
        (omega_peak, el.omega_max_rated, "omega_max_rated", "rad/s", "peak rotor speed"),
        (torque_rms, el.T_rated, "T_rated", "N·m", "RMS torque"),
        (power_mean, el.P_rated, "P_rated", "W", "mean generator power"),
    ):
        if rating is not None and value > rating:
            over.append(f"{kind} {value:.4g} {unit} above {name} = {rating:.4g} {unit} ({value / rating:.3g}x)")
    return "; ".join(over)


def source_energy_bound(
    el: ElectricalParameters, omega_sq_integral: float, duration: float, e0: float, resistive: bool
) -> float:
    """Most energy [J] the circuit's inductors and capacitors can hold at any time of the run.

    The generator's three EMFs behind ``r_s`` deliver at most ``Σ e_k²/(4 r_s) = 3 K_e² ω²/(8 r_s)``
    into any passive network (pointwise: ``(e − r j) j ≤ e²/4r``); the battery behind ``R_bat``
    at most ``V_oc²/(4 R_bat)`` (the table's highest OCV), a supercapacitor at most its initial ``½ C_sc V_oc²``.
    ``omega_sq_integral`` is ``∫ ω² dt`` [rad²/s] (the recorded speeds), ``e0`` the initial energy [J].
    """
    e = e0 + 3 * el.K_e**2 * omega_sq_integral / (8 * el.r_s)
    if not resistive:
        if el.store == "battery":
            v_max = max(el.ocv_v) if el.ocv_v is not None else el.V_oc  # an OCV table: its highest OCV
            e += v_max**2 / (4 * el.R_bat) * duration
        else:
            e += 0.5 * el.C_sc * el.V_oc**2
    return e


def check_states(
    what: str,
    arrays: dict[str, np.ndarray],
    v_dc_max: float,
    v_out_max: float,
    bound_j: float,
    el: ElectricalParameters,
    modes: Modes,
) -> None:
    """Refuse a run whose states are not finite or whose capacitor voltages exceed the energy bound.

    Raises
    ------
    ResultCheckError
        Naming the state and the fastest mode as the likely cause.
    """
    m = modes.worst(KAPPA_REAL, KAPPA_OSC)
    cause = f"likely cause: {m.what} ({m.fix})"
    bad = [k for k, v in arrays.items() if not np.all(np.isfinite(v))]
    if bad:
        raise ResultCheckError(f"{what}: {', '.join(bad)} not finite: the integration diverged; {cause}")
    for name, v, C in (("DC-link voltage", v_dc_max, el.C_in), ("output voltage", v_out_max, el.C_out)):
        lim = math.sqrt(2 * bound_j / C)
        if v > 1.01 * lim:
            raise ResultCheckError(
                f"{what}: the {name} reached {_fmt(v)} V, beyond the {_fmt(lim)} V the generator and the store "
                f"can supply (energy bound): the integration diverged; {cause}"
            )


def check_summary(summary: dict[str, Any], what: str) -> None:
    """Refuse a summary with a non-finite number or an efficiency outside [0, 1].

    Raises
    ------
    ResultCheckError
        Naming the value.
    """
    require_finite({k: v for k, v in summary.items() if isinstance(v, float)}, what)
    for name in ("efficiency_dcdc", "efficiency_system"):
        if name in summary:
            require_fraction(name, summary[name], what)


@dataclass(frozen=True)
class SteadyState:
    """Whether the averaging window of a run is in steady state (see :func:`steady_state`)."""

    ok: bool
    reason: str = ""  #: why not (empty when ok)
    min_duration_s: float = 0.0  #: a duration that should pass, when not ok [s]
    drift: float = 0.0  #: largest relative change of the period-mean powers compared [-]
    storage: float = 0.0  #: electrical stored-energy change over the window / energy generated in it [-]
    fix: str = ""  #: the fix to state instead of a longer run (e.g. a limit that stopped the converter)


def slowest_time_constant(car, c_damping: float) -> float:
    """Slowest time constant [s] of the quarter car's modes with a suspension damping ``c_damping`` [N·s/m]
    (the chain's c_s plus the damping the generator achieved); inf if a mode is undamped."""
    p = car.params
    ct = float(p.c_t) if p.c_t != "law" else 0.0
    Minv, K, C, _ = _car_matrices(car, ct)
    c = max(c_damping, 0.0)
    C = C + np.array([[c, -c], [-c, c]])
    A = np.zeros((4, 4))
    A[0, 1] = A[2, 3] = 1.0
    MK, MC = Minv @ K, Minv @ C
    for r, row in ((0, 1), (1, 3)):
        A[row, 0], A[row, 2] = -MK[r, 0], -MK[r, 1]
        A[row, 1], A[row, 3] = -MC[r, 0], -MC[r, 1]
    decay = float(np.min(-np.linalg.eigvals(A).real))
    return 1.0 / decay if decay > 1e-12 else math.inf


def _round_up(x: float) -> float:
    if not math.isfinite(x) or x <= 0:
        return x
    e = math.floor(math.log10(x)) - 1
    return math.ceil(x / 10**e - 1e-9) * 10**e


def steady_state(
    t: np.ndarray,
    p_in: np.ndarray,
    p_out: np.ndarray,
    d_e: float,
    window: tuple[float, float],
    period: float | None,
    periodic: bool,
    duration: float,
    tau_slow: float,
    t_last_change: float = 0.0,
    tol: float = STEADY_TOLERANCE,
    event: bool = False,
) -> SteadyState:
    """Decide whether the window ``[w0, w1)`` of a run is in steady state.

    Parameters
    ----------
    t, p_in, p_out : numpy.ndarray
        Record times [s] and the per-row mean generator and store-terminal powers [W].
    d_e : float
        Change of the electrical stored energy [J] over the window (``L_s``, ``C_in``, ``L_f``, ``C_out``).
    window : tuple of float
        The averaging window [s].
    period : float or None
        Excitation period [s] (road or electrical), None if the drive has none.
    periodic : bool
        True if the drive is periodic (a sine road or the dynamometer).
    duration : float
        Run length [s].
    tau_slow : float
        Slowest time constant of the start-up transient [s] (inf if undamped, nan if unknown).
    t_last_change : float
        Time of the reference's last change [s] (piecewise references), the transient's start.
    tol : float
        Tolerance of the window means (relative).
    event : bool
        True if the drive is a single event (a bump or pothole) ending at ``t_last_change``: the window is then
        the whole run, and rule 4 replaces rules 2 and 3.

    Returns
    -------
    SteadyState

    Notes
    -----
    Rules (each must hold):

    1. electrical storage: the change of the energy held by ``L_s``, ``C_in``, ``L_f`` and ``C_out``
       over the window is at most ``tol`` of the energy generated in it (else it is counted as
       output, or output as storage, and ``η_DC/DC`` is off by that fraction);
    2. periodic drive, ``n >= 2`` whole periods in the window: the mean ``P_in`` and ``P_out`` over the
       last ``k = ⌊n/2⌋`` periods and over the ``k`` before differ by at most ``tol``, after scaling the
       difference by ``max(1, 1/(e^{L/τ} − 1))`` (``L = k`` periods): what an exponential transient of
       time constant ``τ`` still holds after the last block. With one period in the window, its period
       against the one before it; on a road, when that fails (the earlier period holds more of the
       start-up) or the run is shorter than two periods, rule 3 may still pass the window;
    3. otherwise (a road without a period, a supercapacitor store that keeps charging): the window
       starts at least ``τ ln(1/tol)`` after the transient's start (``τ`` the slowest time constant;
       the start-up amplitude is then below ``tol``);
    4. a single event (``event``): the run ends at least ``τ ln(1/tol)`` after the event's end, so that the
       event's free decay, and the energy it still carries, is below ``tol`` of its start when the run stops;
       the window means are then the event's energies over the run's length.
    """
    w0, w1 = window
    span = w1 - w0
    eps = 1e-12
    lead_time = tau_slow * math.log(1 / tol) if math.isfinite(tau_slow) else math.inf

    def suggestion() -> float:
        extra = 2 * period if period else 0.0
        base = 2 * (t_last_change + lead_time) + extra if math.isfinite(lead_time) else math.nan
        return _round_up(max(base, 2 * duration) if math.isfinite(base) else 2 * duration)

    def mean(a, lo, hi):
        i, j = np.searchsorted(t, [lo - eps, hi - eps], side="left")
        return float(np.mean(a[i:j])) if j > i else math.nan

    # 1. electrical storage over the window
    gen = abs(mean(p_in, w0, w1)) * span
    if not math.isfinite(gen):
        return SteadyState(False, "the averaging window holds no record row", suggestion())
    scale = max(gen, POWER_FLOOR_W * span)
    storage = abs(d_e) / scale
    if storage > tol:
        return SteadyState(
            False,
            f"the energy stored in the circuit changes by {_fmt(d_e)} J over the window, "
            f"{storage:.1%} of the {_fmt(gen)} J generated in it (above {tol:.0%})",
            suggestion(),
            storage=storage,
        )
    if event:
        need = t_last_change + lead_time
        if duration + eps >= need:
            return SteadyState(True, storage=storage)
        if not math.isfinite(need) and t_last_change >= duration - eps:
            # the run ends before the event does: the damping it achieved is not the event's (nothing, if the
            # event starts after the run), so no time constant is known yet; twice the event's end holds its decay
            # whenever that time constant is below a quarter of the event's end (li2019_rig, bump from 2 s in a
            # 1 s run: 4.1 s, which passes)
            return SteadyState(
                False,
                f"the run ends at {duration:.4g} s, before the road event is over at {t_last_change:.4g} s",
                _round_up(2.0 * t_last_change),
                storage=storage,
            )
        what = "undamped" if not math.isfinite(tau_slow) else f"slowest time constant {_fmt(tau_slow)} s"
        return SteadyState(
            False,
            f"the response to the road event ({what}) has not decayed to {tol:.0%} by the run's end at "
            f"{duration:.4g} s ({t_last_change:.4g} s is the event's end)",
            _round_up(1.05 * need) if math.isfinite(need) else math.nan,
            storage=storage,
            fix=""
            if math.isfinite(need)
            else "the response to the event never decays (no damping): add damping (c_s) or a control",
        )
    if periodic and period:
        n = max(int(round(span / period)), 1)
        if n >= 2:
            k = n // 2
            a, b = (w1 - 2 * k * period, w1 - k * period), (w1 - k * period, w1)
        else:  # one period in the window: compare it with the one before (if the run holds it)
            a, b = (w0 - period, w0), (w0, w1)
        verdict = None
        if a[0] >= -1e-9 * period:
            drift, worst = 0.0, "P_in"
            for name, p in (("P_in", p_in), ("P_out", p_out)):
                pa, pb = mean(p, *a), mean(p, *b)
                d = abs(pb - pa) / max(abs(pb), abs(pa), POWER_FLOOR_W)
                if d > drift:
                    drift, worst = d, name
            # an exponential transient leaves 1/(e^{L/τ} − 1) of the change between two blocks of length L
            block = b[1] - b[0]
            if math.isnan(tau_slow):
                factor = 1.0
            elif math.isfinite(tau_slow):  # e^{L/τ} − 1 overflows past L/τ ≈ 709: the transient is then gone
                ratio = block / tau_slow
                factor = 1.0 if ratio > 700.0 else max(1.0, 1.0 / math.expm1(ratio))
            else:
                factor = math.inf
            if drift * factor <= tol:
                return SteadyState(True, drift=drift * factor, storage=storage)
            extra = f" (×{factor:.3g} for the slowest time constant {_fmt(tau_slow)} s)" if factor > 1 else ""
            verdict = SteadyState(
                False,
                f"the period-mean {worst} changes by {drift:.2%} between {a[0]:.4g}–{a[1]:.4g} s and "
                f"{b[0]:.4g}–{b[1]:.4g} s{extra}, above {tol:.0%}",
                suggestion(),
                drift=drift * factor,
                storage=storage,
            )
        if n >= 2 or math.isnan(tau_slow):  # a measured change is not overruled by the time constant
            if verdict is None:
                verdict = SteadyState(
                    False,
                    f"the run holds fewer than two excitation periods of {_fmt(period)} s",
                    _round_up(max(suggestion(), 2.5 * period)),
                    storage=storage,
                )
            return verdict
    if math.isnan(tau_slow):
        return SteadyState(True, storage=storage)
    if w0 - t_last_change < lead_time - eps:
        what = "undamped" if not math.isfinite(tau_slow) else f"slowest time constant {_fmt(tau_slow)} s"
        return SteadyState(
            False,
            f"the start-up transient ({what}) has not decayed to {tol:.0%} by the window's start at {w0:.4g} s"
            + (f" ({t_last_change:.4g} s after the reference's last change)" if t_last_change > 0 else ""),
            suggestion(),
            storage=storage,
        )
    return SteadyState(True, storage=storage)


def window_refusal(what: str, steady: SteadyState) -> ResultCheckError:
    """The error a window mean raises when the window is not in steady state."""
    if steady.fix:
        fix = steady.fix
    elif math.isfinite(steady.min_duration_s) and steady.min_duration_s > 0:
        fix = f"the window is too short: run at least {steady.min_duration_s:.3g} s"
    else:
        fix = "the start-up transient never decays (no damping): add damping (c_s) or a control"
    return ResultCheckError(f"{what}: the averaging window is not in steady state: {steady.reason}; {fix}")


def piecewise_last_change(times: Sequence[float], duration: float) -> float:
    """The last switching time of a piecewise reference inside the run [s] (0 if none)."""
    inside = [float(x) for x in times if 0 < x < duration]
    return max(inside) if inside else 0.0
