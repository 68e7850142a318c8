"""Time-domain simulation of the whole study-A harvesting system (theory §3).

Road → quarter car → ball screw → PMSM → rectifier → buck-boost → store, under
the damping controller; or the electrical chain alone on a dynamometer
(rotor at constant speed). Results follow theory §3.4: ``P_in_ave`` (generator
power ``P_M = −T_act ω``), ``P_out_ave`` (mean ``u_bat i_bat``),
``η_DC/DC = P_out_ave / P_in_ave``, ``η_sys = η_screw η_DC/DC``, the achieved
equivalent damping and a full energy ledger whose residual is reported.

Every run is guarded (:mod:`~regensus.harvesting.guards`): the step is chosen
from the circuit's fastest modes (or the run refused), the memory is estimated
before allocating, and the result checks itself: finite and bounded states, the
energy ledger within its bound, a steady-state averaging window, efficiencies
in [0, 1].
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any, Literal

import numpy as np

from regensus.checks import check_efficiency_bounds, plausibility, require_residual
from regensus.errors import ParameterError, SettingsError
from regensus.harvesting import averaged as av
from regensus.harvesting import guards
from regensus.harvesting import switched as sw
from regensus.harvesting.control_loop import controller_gains
from regensus.harvesting.drives import ConstantSpeed, drive_samples
from regensus.harvesting.layout import (
    N_AV_CTRL,
    N_AV_STATE,
    N_LEDGER,
    N_LIM,
    N_PHASE,
    N_REC,
    N_STATE,
    REC,
    AvState,
    LimRec,
    Param,
    Rec,
    SwCtrl,
    SwState,
    param_length,
    sw_ctrl_length,
)
from regensus.harvesting.references import (
    CallableDamping,
    ConstantDamping,
    Control,
    FixedDuty,
    PiecewiseDamping,
    law_of,
)
from regensus.harvesting.result import HarvestResult, build_result
from regensus.mechanics.quarter_car import QuarterCar
from regensus.parameters.electrical import ElectricalParameters
from regensus.progress import progress_bar
from regensus.roads import Road

_CONTROLS = (ConstantDamping, PiecewiseDamping, CallableDamping, FixedDuty)

# progress of long runs (``progress=True``): a run whose estimated compute time exceeds
# PROGRESS_MIN_S is run in blocks of about PROGRESS_BLOCK_S of compute, one bar step each. The
# estimate is the step count times the kernels' measured cost per step (li2019_rig, 2-core VM,
# numba 0.68: the switched kernel 330 ns per midpoint step, both road and dynamometer; the averaged
# kernel 90 ns per step). Blocking carries every state across the block boundary, so a blocked run is
# bit-identical to an unblocked one; a block of >= 0.2 s costs nothing measurable (~10 µs per call).
SWITCHED_NS_PER_STEP = 330.0
#: relative margin above I_charge_max of the window-mean battery current before a run warns (a rounding margin)
CHARGE_LIMIT_TOLERANCE = 1e-3
AVERAGED_NS_PER_STEP = 90.0
PROGRESS_MIN_S = 2.0
PROGRESS_BLOCK_S = 0.25
PROGRESS_MAX_BLOCKS = 200
#: default averaged step [s] under a semi-active law: its reference jumps (add: between c_min and c_max) every
#: update, and the averaged converter's transients then need a step of a fifth of a PWM period to give the
#: switched model's mean powers (li2019_rig, ISO C at 20 m/s, add:3000: P_out −21 % at the 0.2 ms default,
#: −3.5 % at 20 µs; skyhook:2500 P_in +4.7 % and +1.2 %)
LAW_STEP_S = 2e-5


def progress_blocks(n_units: int, unit_cost_s: float, progress: bool, multiple: int = 1) -> list[int]:
    """Block edges ``[0, …, n_units]`` for a run of ``n_units`` kernel units (PWM periods or steps).

    One block unless ``progress`` is asked for and the estimated compute time ``n_units * unit_cost_s``
    [s] exceeds :data:`PROGRESS_MIN_S`; then blocks of about :data:`PROGRESS_BLOCK_S` (at most
    :data:`PROGRESS_MAX_BLOCKS`), every inner edge a multiple of ``multiple`` (a record row's steps).
    """
    est = n_units * unit_cost_s
    if not progress or est <= PROGRESS_MIN_S:
        return [0, n_units]
    n_blocks = min(max(int(math.ceil(est / PROGRESS_BLOCK_S)), 1), PROGRESS_MAX_BLOCKS)
    rows = -(-n_units // multiple)
    n_blocks = min(n_blocks, rows)
    inner = [((i * rows) // n_blocks) * multiple for i in range(1, n_blocks)]
    edges = [0, *(e for e in inner if 0 < e < n_units), n_units]
    return sorted(set(edges))


def param_vector(
    car: QuarterCar | None,
    el: ElectricalParameters,
    lead: float,
    dyno_omega: float | None,
    control: Control,
    n_sub: int,
    r_load: float | None,
) -> np.ndarray:
    """The kernels' parameter vector ``P`` (SI units, slots :class:`~regensus.harvesting.layout.Param`)."""
    n_ocv = len(el.ocv_soc) if el.ocv_soc is not None else 0
    P = np.zeros(param_length(n_ocv))
    if car is not None:
        p = car.params
        P[Param.m_s], P[Param.m_u], P[Param.k_s], P[Param.k_t] = p.m_s, p.m_u, p.k_s, p.k_t
        P[Param.c_s] = p.c_s
        P[Param.c_t] = float(car.tire_damping(None if p.c_t != "law" else 10.0))
        P[Param.b] = p.inertance
        # the damper mechanism's friction (theory §10; 0: none, and the kernels skip it)
        P[Param.F_c], P[Param.c_fric] = p.F_c, p.c_fric
        P[Param.inv_v_eps] = 1.0 / p.friction_smoothing_m_s
    P[Param.G] = 2 * math.pi / lead
    P[Param.r_s], P[Param.L_s], P[Param.K_e], P[Param.p] = el.r_s, el.L_s, el.K_e, el.p
    P[Param.C_in], P[Param.V_f], P[Param.R_d] = el.C_in, el.V_f, el.R_d
    P[Param.L_f], P[Param.R_Lf], P[Param.R_on], P[Param.C_out] = el.L_f, el.R_Lf, el.R_on, el.C_out
    P[Param.T_pwm] = 1.0 / el.f_pwm
    P[Param.V_oc], P[Param.R_bat] = el.V_oc, el.R_bat
    P[Param.inv_C_sc] = 1.0 / el.C_sc if el.store == "supercap" else 0.0
    P[Param.eta_screw] = el.eta_screw
    P[Param.K_p], P[Param.K_i], P[Param.omega_v] = controller_gains(el)  # the rule's where unset (theory §3.3)
    P[Param.duty_min], P[Param.duty_max] = el.duty_min, el.duty_max
    P[Param.encoder_lines] = el.encoder_lines
    P[Param.speed_window] = el.speed_window
    P[Param.adc_step] = 2 * el.adc_range / 2**el.adc_bits if el.adc_bits > 0 else 0.0
    P[Param.adc_range] = el.adc_range
    P[Param.dyno] = 1.0 if dyno_omega is not None else 0.0
    P[Param.omega_dyno] = dyno_omega or 0.0
    P[Param.n_sub] = n_sub
    P[Param.fixed_duty] = 1.0 if isinstance(control, FixedDuty) else 0.0
    P[Param.duty] = control.duty if isinstance(control, FixedDuty) else 0.0
    P[Param.R_load] = r_load or 0.0
    n_ctrl = 1 if el.f_ctrl is None else max(int(round(el.f_pwm / el.f_ctrl)), 1)
    P[Param.n_ctrl] = n_ctrl
    # limits (0: off) and the battery's OCV(SOC) table (theory §10)
    P[Param.T_max] = el.T_max or 0.0
    P[Param.I_max] = el.I_max or 0.0
    P[Param.V_dc_max] = el.V_dc_max or 0.0
    P[Param.I_charge_max] = el.I_charge_max or 0.0
    P[Param.soc_max] = el.soc_max or 0.0
    P[Param.soc_0] = el.SOC_0
    P[Param.inv_Q_bat] = 1.0 / (3600.0 * el.Q_bat)
    P[Param.n_ocv] = n_ocv
    if n_ocv:
        assert el.ocv_soc is not None and el.ocv_v is not None
        base = int(Param.ocv_table)
        P[base : base + n_ocv] = el.ocv_soc
        P[base + n_ocv : base + 2 * n_ocv] = el.ocv_v
    return sw.fill_reciprocals(P)


# ------------------------------------------------------------------------------------------- inputs
def _check_inputs(car, electrical, drive, control, duration_s, lead, resistive_load=None) -> tuple[float, float | None]:
    """Types and ranges shared by both fidelities; returns (duration [s], lead [m/rev] or None)."""
    if car is not None and not isinstance(car, QuarterCar):
        raise SettingsError(f"car must be a QuarterCar or None (dynamometer), got {guards.kind_of(car)}")
    if not isinstance(electrical, ElectricalParameters):
        raise ParameterError(
            "electrical must be ElectricalParameters (make_electrical(...) or electrical_parameters(preset)), "
            f"got {guards.kind_of(electrical)}"
        )
    if not isinstance(drive, Road | ConstantSpeed):
        raise SettingsError(f"drive must be a Road or a ConstantSpeed, got {guards.kind_of(drive)}")
    if not isinstance(control, _CONTROLS):
        raise SettingsError(
            "control must be ConstantDamping, PiecewiseDamping, CallableDamping or FixedDuty "
            f"(regensus.harvesting.references), got {guards.kind_of(control)}"
        )
    duration = guards.as_real(duration_s, "duration", "s")
    if not (math.isfinite(duration) and duration > 0):
        raise SettingsError(f"duration must be finite and > 0 s, got {duration_s}")
    if lead is not None:
        lead = guards.as_real(lead, "lead", "m/rev")
    dyno = isinstance(drive, ConstantSpeed)
    if not dyno and car is None:
        raise SettingsError("a road drive needs a quarter car; use a ConstantSpeed drive for the chain alone")
    if lead is None:
        lead = car.params.lead if car is not None else None
    if lead is None or not (math.isfinite(lead) and lead > 0):
        raise SettingsError("the ball-screw lead is needed (set lead, m/rev, finite and > 0) to couple the PMSM")
    if car is not None and not dyno:
        require_linear_car(car.params)
    if car is not None and car.params.c_t == "law" and not dyno:
        raise SettingsError("the harvesting chain takes a constant c_t: set c_t to a number")
    from regensus.roads.two_track import OneTrackRoad

    if not dyno and not isinstance(drive, OneTrackRoad):  # a vehicle's: the rear wheels' ends too (corners_chain)
        refuse_event_before_run([event_end(drive)])
    if not dyno and resistive_load is None:
        zero = zero_reference_refusal(electrical, control, duration, drive)
        if zero is not None:
            raise SettingsError(zero)
    if isinstance(control, PiecewiseDamping):
        late = [t for t in control.times if t >= duration]
        if late:
            plausibility(
                f"piecewise damping: the segment(s) from {', '.join(f'{t:g}' for t in late)} s start after the "
                f"run's end ({duration:g} s) and never apply"
            )
    return duration, lead


def zero_reference_refusal(el: ElectricalParameters, control: Control, duration: float, drive=None) -> str | None:
    """The one-line refusal of a zero reference on a random road (``constant:0``, ``fixed-duty:0``, a piecewise one
    ending at 0 in the run, or a law whose damping is 0 everywhere) with ``duty_min = 0`` and no ``V_dc_max``, else
    None. ``drive`` None stands for an ISO 8608 road (a sweep's check before its designs).

    The converter then stays off: nothing reaches the store, and the generator's only work charges the DC link
    ``C_in`` to the stroke's highest peak so far. That peak keeps rising on a random road, so all the energy
    generated in any window is stored in the circuit and no window is in steady state however long the run
    (li2019_rig, ISO C, averaged: 97 % of the window's energy at 20 s, and the window rule asks for twice the
    run each time). The run's answer is known without it: 0 W harvested. On a sine road the peak is fixed and
    the run settles (li2019_rig, 3 Hz, 8 mm, averaged: refused at 4 s, 0 W at 20 s), so it is not refused.
    """
    from regensus.roads.iso8608 import ISO8608Road

    if drive is not None and not isinstance(drive, ISO8608Road):
        return None
    if el.duty_min > 0.0 or el.V_dc_max is not None:
        return None  # the converter still runs (at duty_min, or above V_dc_max)
    if isinstance(control, ConstantDamping):
        zero, form = control.c_eq == 0.0, "constant:0"
    elif isinstance(control, FixedDuty):
        zero, form = control.duty == 0.0, "fixed-duty:0"
    elif isinstance(control, PiecewiseDamping):
        last = [c for t, c in zip(control.times, control.c_eq) if t < duration][-1]
        zero, form = last == 0.0, "a piecewise reference ending at 0"
    elif law_of(control) is not None:  # a law whose damping is 0 everywhere: zero gains and c_min = 0, or c_max = 0
        law = law_of(control)
        zero = law.c_max == 0.0 or (law.c_min == 0.0 and all(g == 0.0 for g in law.gains))
        form = f"{law.law}:{':'.join(f'{g:g}' for g in law.gains)} (its damping is 0 everywhere)"
    else:
        return None
    if not zero:
        return None
    return (
        f"{form} on a random road keeps the converter off (duty_min = 0): nothing reaches the store and the generator "
        "only charges the DC link to ever higher stroke peaks, so no averaging window settles however long the run (it "
        "harvests 0 W): give a reference > 0 (constant:C, fixed-duty:D), or run the car without the chain (drop "
        "--control, --set c_e=0)"
    )


#: the nonlinear damper's fields the chain's quarter car takes: the mechanism's friction (theory §10)
CHAIN_FRICTION_FIELDS = ("F_c", "c_fric")


def require_linear_car(params) -> None:
    """:class:`~regensus.errors.ParameterError` in one line when the car's damper is nonlinear other than by the
    mechanism's friction (an asymmetric or blow-off damper, stops, a rectifier, a damper map, a lossy screw): the
    chain's quarter car is linear but for the friction ``F_c tanh(ṡ/v_ε) + c_fric ṡ`` (theory §10).

    Parameters
    ----------
    params : regensus.parameters.suspension.SuspensionParameters
        The car's parameters.
    """
    if params.damper_is_linear:
        return
    if params.model_copy(update={"F_c": 0.0, "c_fric": 0.0}).damper_is_linear:
        return  # friction only: the chain's quarter car has it
    elements = [k for k in params.nonlinear_elements if k not in CHAIN_FRICTION_FIELDS]
    names = ", ".join(f"{k} = {getattr(params, k)}" for k in elements) or "nonlinear damper"
    unset = " and ".join(elements) or "the nonlinear damper's parameters"
    raise ParameterError(
        f"the harvesting chain (--control/--drive) has no {names}: drop --control to run the nonlinear car "
        f"(regensus simulate without --control, or loop), or unset {unset}"
    )


#: the quarter car's parameters the chain does not read on a road, and what to set instead: the ideal EMD's damping
#: and linear motor (the chain's PMSM gives the damping under the --control reference, theory §3.1, §3.3) and the
#: c_t(f) law's (the chain takes a constant c_t)
CHAIN_UNREAD_CAR = {
    "c_e": "the ideal EMD's damping, and the chain's PMSM gives the damping under its control reference: give the "
    "reference constant:C (N·s/m) instead",
    "k_e": "the ideal EMD's linear motor, which the chain replaces by its PMSM: set the PMSM's K_e (V·s/rad) instead",
    "k_f": "the ideal EMD's linear motor, which the chain replaces by its PMSM: set the PMSM's K_e (V·s/rad) instead",
    "R_int": "the ideal EMD's linear motor, which the chain replaces by its PMSM: set the PMSM's r_s (Ω) instead",
    "R_load": "the ideal EMD's load resistor, and the chain's converter and store are its load: give the damping as "
    "the reference constant:C (N·s/m) instead",
    "c_t_alpha": "a c_t(f) law's, and the chain takes a constant c_t: set c_t (N·s/m) instead",
    "c_t_beta": "a c_t(f) law's, and the chain takes a constant c_t: set c_t (N·s/m) instead",
}
#: the electrical parameters the averaged model does not read (no encoder or ADC quantisation, the controller runs
#: once per step, theory §3.2)
AVERAGED_UNREAD = ("encoder_lines", "speed_window", "adc_bits", "adc_range", "f_ctrl")
#: the electrical parameters a fixed-duty run does not read: the torque controller's and the limits on its reference
FIXED_DUTY_UNREAD = ("K_p", "K_i", "duty_min", "T_max", "I_charge_max")


def unread_parameter(
    mech: Any,
    elec: Any,
    electrical: ElectricalParameters,
    fidelity: str,
    control: Control,
    dyno: bool,
    prefix: str = "--set ",
) -> str | None:
    """One line naming the first of the given parameter names (``mech``: the quarter car's, ``elec``: the chain's,
    as set by the user) that the harvesting chain's run does not read, and what to set instead; None when it reads
    them all. No silent ignoring: the caller refuses the run with it.

    On the dynamometer (``dyno``) only the ball-screw ``lead`` of the car is read; on a road the ideal EMD's
    ``c_e``/``k_e``/``k_f``/``R_int``/``R_load`` and the c_t(f) law's ``c_t_alpha``/``c_t_beta`` are not
    (:data:`CHAIN_UNREAD_CAR`). Of the chain's: ``C_sc`` with a battery, ``V_oc`` with an OCV table (it is
    OCV(SOC_0)), :data:`AVERAGED_UNREAD` at averaged fidelity, ``speed_window`` without an encoder and
    ``adc_range`` without an ADC (switched), :data:`FIXED_DUTY_UNREAD` and ``duty_max`` (unless ``V_dc_max`` is set)
    under a fixed duty. ``prefix`` is how the message names a parameter (``--set NAME`` on the command line).
    """
    mech, elec = list(mech), list(elec)
    for name in mech:
        if dyno and name != "lead":
            return (
                f"{prefix}{name} sets the quarter car, and the drive runs the chain alone on the dynamometer (the "
                f"rotor at a set speed, only the car's lead is read): drop {prefix}{name}, or run the car on a road"
            )
        if not dyno and name in CHAIN_UNREAD_CAR:
            return f"{prefix}{name} is not read by the harvesting chain: it is {CHAIN_UNREAD_CAR[name]}"
    el = electrical
    for name in elec:
        why = None
        if name == "C_sc" and el.store != "supercap":
            why = "the supercapacitor's capacitance, and the store is a battery: set store=supercap, or drop it"
        elif name == "V_oc" and el.has_ocv_table:
            why = "set from the OCV table (its value at SOC_0): set SOC_0 to move along the table, or drop V_oc"
        elif fidelity == "averaged" and name in AVERAGED_UNREAD:
            why = (
                "a switched-fidelity setting (the averaged model has no encoder or ADC quantisation and runs its "
                "controller once per step): use the switched fidelity (--fidelity switched), or drop it"
            )
        elif fidelity == "switched" and name == "speed_window" and el.encoder_lines == 0:
            why = "the encoder's speed window, and encoder_lines = 0 (the ideal angle): set encoder_lines, or drop it"
        elif fidelity == "switched" and name == "adc_range" and el.adc_bits == 0:
            why = "the ADC's full scale, and adc_bits = 0 (ideal current sensing): set adc_bits, or drop it"
        elif isinstance(control, FixedDuty) and (
            name in FIXED_DUTY_UNREAD or (name == "duty_max" and el.V_dc_max is None)
        ):
            why = (
                "the torque controller's (or a limit on its reference), and a fixed duty bypasses the controller: "
                "give a damping reference (constant:C), or drop it"
            )
        if why is not None:
            return f"{prefix}{name} is not read by this run of the harvesting chain: it is {why}"
    return None


def _control_duty(control: Control) -> float | None:
    return control.duty if isinstance(control, FixedDuty) else None


# --------------------------------------------------------------------------------------------- switched
def simulate_harvester(
    car: QuarterCar | None,
    electrical: ElectricalParameters,
    drive: Road | ConstantSpeed,
    control: Control,
    duration_s: float,
    lead: float | None = None,
    fidelity: Literal["switched", "averaged"] = "switched",
    substeps: int = 8,
    resistive_load: float | None = None,
    averaged_options: Mapping[str, Any] | None = None,
    progress: bool = False,
) -> HarvestResult:
    """Simulate the harvesting chain for ``duration_s`` [s].

    Parameters
    ----------
    car : QuarterCar or None
        The quarter car under a road drive; None on the dynamometer.
    electrical : ElectricalParameters
        The chain.
    drive : Road or ConstantSpeed
        A road under the quarter car, or a dynamometer drive.
    control : ConstantDamping, PiecewiseDamping, CallableDamping or FixedDuty
        Damping reference or fixed duty. At averaged fidelity a CallableDamping must be a semi-active law's
        (:func:`~regensus.harvesting.references.law_control`), which the kernel evaluates itself.
    duration_s : float
        Run length [s].
    lead : float, optional
        Ball-screw lead [m/rev]; defaults to the car's ``lead``.
    fidelity : {"switched", "averaged"}
        PWM-resolved or averaged model.
    substeps : int, default 8
        Least midpoint steps per switch state (switched); raised automatically when the
        circuit's fastest mode needs more (``docs/power-chain.md`` §11.1).
    resistive_load : float, optional
        Resistor [Ω] replacing the converter and store on the DC link (the theory §3.1 baseline).
    averaged_options : mapping, optional
        ``step_s``, ``record_every_s`` for :func:`simulate_averaged`.
    progress : bool, default False
        Show a progress bar (count and ETA, on a terminal's stderr) when the run is estimated to take
        more than :data:`PROGRESS_MIN_S` [s] of compute; the result is the same either way.

    Returns
    -------
    HarvestResult

    Raises
    ------
    SettingsError, ParameterError
        For inputs of the wrong type or out of range, a step the circuit cannot be integrated with,
        or a run too large for the memory.
    ResultCheckError
        When the result fails its own check (diverged or unbounded states, an energy ledger above its
        bound); a window mean of a run whose window is not in steady state raises it when read.
    """
    if not isinstance(fidelity, str) or fidelity not in ("switched", "averaged"):
        raise SettingsError(f"fidelity must be 'switched' or 'averaged', got {fidelity!r}")
    if fidelity == "averaged":
        if resistive_load is not None:
            raise SettingsError("the resistive-load baseline is a switched-fidelity model: use fidelity='switched'")
        if averaged_options is not None and not isinstance(averaged_options, Mapping):
            raise SettingsError(f"averaged_options must be a mapping, got {guards.kind_of(averaged_options)}")
        opts = dict(averaged_options or {})
        unknown = sorted(set(opts) - {"step_s", "record_every_s"})
        if unknown:
            raise SettingsError(
                f"unknown averaged option(s) {', '.join(map(str, unknown))}: use step_s, record_every_s"
            )
        return simulate_averaged(car, electrical, drive, control, duration_s, lead, **opts, progress=progress)
    duration_s, lead = _check_inputs(car, electrical, drive, control, duration_s, lead, resistive_load)
    assert lead is not None
    if isinstance(substeps, bool) or not isinstance(substeps, int | np.integer):
        raise SettingsError(f"substeps must be an integer, got {guards.kind_of(substeps)}")
    if not (2 <= substeps <= guards.MAX_SUBSTEPS):
        raise SettingsError(f"substeps must be between 2 and {guards.MAX_SUBSTEPS} per switch state")
    if resistive_load is not None:
        resistive_load = guards.as_real(resistive_load, "resistive load", "Ω")
        if not (math.isfinite(resistive_load) and 0 < resistive_load <= 1e6):
            raise SettingsError(f"resistive load must be > 0 and <= 1e6 Ω, got {resistive_load}")
    sw.check_kernel_cache()
    dyno = isinstance(drive, ConstantSpeed)
    el = electrical
    T = 1.0 / el.f_pwm
    n_periods = int(round(duration_s / T))
    if n_periods < 2:
        raise SettingsError(f"the run must span at least two PWM periods ({2 * T:g} s)")
    if n_periods > guards.MAX_PWM_PERIODS:
        raise SettingsError(
            f"{duration_s:g} s is {n_periods:.3g} PWM periods, more than {guards.MAX_PWM_PERIODS:.0e}: shorten the "
            f"run (at most {guards.MAX_PWM_PERIODS * T:g} s) or use fidelity='averaged'"
        )
    omega_dyno = drive.omega if isinstance(drive, ConstantSpeed) else None
    mech = None if dyno else car
    modes = guards.fastest_modes(el, mech, lead, omega_dyno, resistive_load, "switched", _control_duty(control))
    n_sub = guards.switched_substeps(substeps, el, modes)
    if n_periods * 2 * n_sub > guards.MAX_SWITCHED_STEPS:
        raise SettingsError(
            f"the run needs {n_periods * 2 * n_sub:.3g} midpoint steps ({n_sub} per switch state for the circuit's "
            f"fastest mode), more than {guards.MAX_SWITCHED_STEPS:.0e}: shorten the run to at most "
            f"{guards.MAX_SWITCHED_STEPS / (2 * n_sub * el.f_pwm):.3g} s or use fidelity='averaged'"
        )
    guards.check_resources(
        n_periods, n_periods, f"a switched run of {duration_s:g} s", "shorten the run or use fidelity='averaged'"
    )
    t_b = np.arange(n_periods + 1) * T
    g, period = drive_samples(drive, t_b, el, max_fraction=0.5)
    P = param_vector(mech, el, lead, omega_dyno, control, n_sub, resistive_load)
    y = np.zeros(N_STATE)
    if not dyno:
        y[SwState.x_s] = y[SwState.x_u] = g[0]
    y[SwState.v_out] = el.V_oc if resistive_load is None else 0.0
    cond = np.zeros(N_PHASE, dtype=np.int64)  # diode states per phase
    ctrl = np.zeros(sw_ctrl_length(el.speed_window))
    ctrl[SwCtrl.duty] = control.duty if isinstance(control, FixedDuty) else el.duty_min
    E = np.zeros(N_LEDGER)
    rec = np.zeros((n_periods, N_REC))
    lrec = limit_record(el, n_periods)
    y0 = y.copy()
    edges = progress_blocks(n_periods, 2 * n_sub * SWITCHED_NS_PER_STEP * 1e-9, progress)
    label = f"switched chain: {duration_s:g} s ({n_periods} PWM periods)"
    with progress_bar(len(edges) - 1, label, progress and len(edges) > 2) as advance:
        _run_switched(P, y, cond, ctrl, g, rec, lrec, E, control, t_b, T, edges, advance)
    del t_b
    r = build_result(
        "switched",
        P,
        y0,
        y,
        E,
        rec,
        el,
        mech,
        duration_s,
        T,
        period,
        f"{drive.describe()}; {control.describe()}",
    )
    return _self_check(
        r,
        rec,
        lrec,
        "switched",
        el,
        mech,
        lead,
        control,
        resistive_load,
        modes,
        y,
        E,
        n_sub,
        T,
        period,
        duration_s,
        random_road=_random_road(drive),
        event_end=event_end(drive),
    )


def _run_switched(P, y, cond, ctrl, g, rec, lrec, E, control, t_b, T, edges, advance) -> None:
    """Run the switched kernel over the periods ``edges[0]…edges[-1]``, one bar step per block between
    edges (a callable reference is evaluated every ``update_period_s``, in blocks of its own)."""
    n_periods = rec.shape[0]
    if isinstance(control, CallableDamping):
        n_block = max(int(round(control.update_period_s / T)), 1)
        t, k, edge = 0.0, 0, 1
        while k < n_periods:
            last = rec[k - 1] if k > 0 else np.zeros(N_REC)
            out = control.fn(t, dict(zip(REC, last.tolist())))
            try:
                c_now = float(out)
            except (TypeError, ValueError):
                raise SettingsError(
                    f"the damping callable returned {guards.kind_of(out)} at t = {t:g} s: it must return a number"
                ) from None
            if not (math.isfinite(c_now) and 0 <= c_now <= guards.MAX_REFERENCE_DAMPING):
                raise SettingsError(
                    f"the damping callable returned {c_now} at t = {t:g} s: it must be finite, >= 0 and "
                    f"<= {guards.MAX_REFERENCE_DAMPING:g} N·s/m"
                )
            m = min(n_block, n_periods - k)
            lr = lrec[k : k + m] if lrec.shape[0] > 1 else lrec
            t = sw.run_periods(P, y, cond, ctrl, t, m, g[k : k + m + 1], np.full(m, c_now), E, rec[k : k + m], lr)
            k += m
            while edge < len(edges) and k >= edges[edge]:
                advance()
                edge += 1
        return
    c_ref = np.ascontiguousarray(control.values(t_b[:-1]), dtype=float)
    t = 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        lr = lrec[a:b] if lrec.shape[0] > 1 else lrec
        t = sw.run_periods(P, y, cond, ctrl, t, b - a, g[a : b + 1], c_ref[a:b], E, rec[a:b], lr)
        advance()


# --------------------------------------------------------------------------------------------- averaged
def simulate_averaged(
    car: QuarterCar | None,
    electrical: ElectricalParameters,
    drive: Road | ConstantSpeed,
    control: Control,
    duration_s: float,
    lead: float | None = None,
    step_s: float | None = None,
    record_every_s: float = 1e-3,
    progress: bool = False,
) -> HarvestResult:
    """Averaged-fidelity run; the same inputs and :class:`~regensus.harvesting.result.HarvestResult` as the switched one.

    Parameters
    ----------
    car, electrical, drive, control, duration_s, lead
        As :func:`simulate_harvester`.
    step_s : float, optional
        Integration (and controller) step [s], 1 µs … 2 ms. Default: 0.2 ms (two PWM periods at
        10 kHz; under a semi-active law :data:`LAW_STEP_S`), shortened when the circuit's fastest mode needs it; a given step the circuit cannot be
        integrated with is refused.
    record_every_s : float, default 1e-3
        Spacing of the recorded signals [s] (means over each interval).
    progress : bool, default False
        As :func:`simulate_harvester` (a bar when the run is estimated at more than
        :data:`PROGRESS_MIN_S` [s] of compute).

    Returns
    -------
    HarvestResult

    Raises
    ------
    SettingsError, ParameterError, ResultCheckError
        As :func:`simulate_harvester`.
    """
    duration_s, lead = _check_inputs(car, electrical, drive, control, duration_s, lead)
    assert lead is not None
    law = law_of(control)
    if isinstance(control, CallableDamping) and law is None:
        raise SettingsError(
            "the averaged fidelity takes constant or piecewise references and the semi-active laws (law_control, "
            "--control skyhook:… etc.): use fidelity='switched' for an arbitrary callable"
        )
    step_s, record_every_s = averaged_steps(step_s, law is not None, record_every_s, duration_s)
    av.check_kernel_cache()
    el = electrical
    dyno = isinstance(drive, ConstantSpeed)
    mech = None if dyno else car
    omega_dyno = drive.omega if isinstance(drive, ConstantSpeed) else None
    modes = guards.fastest_modes(el, mech, lead, omega_dyno, None, "averaged", _control_duty(control))
    h = guards.averaged_step(step_s, modes, duration_s)
    n = int(round(duration_s / h))
    if n < 2:
        raise SettingsError(f"the run must span at least two steps of {h:g} s")
    if n > guards.MAX_AVERAGED_STEPS:
        raise SettingsError(
            f"{duration_s:g} s is {n:.3g} averaged steps of {h:g} s, more than {guards.MAX_AVERAGED_STEPS:.0e}: "
            f"shorten the run (at most {guards.MAX_AVERAGED_STEPS * h:g} s)"
        )
    rec_every = max(int(round(record_every_s / h)), 1)
    n_rows = -(-n // rec_every)
    guards.check_resources(
        n, n_rows, f"an averaged run of {duration_s:g} s", "shorten the run or record less often (record_every_s)"
    )
    t_b = np.arange(n + 1) * h
    g, period = drive_samples(drive, t_b, el, max_fraction=0.05)
    P = param_vector(mech, el, lead, omega_dyno, control, 2, None)
    y = np.zeros(N_AV_STATE)
    if not dyno:
        y[AvState.x_s] = y[AvState.x_u] = g[0]
    y[AvState.v_out] = el.V_oc
    ctrl = np.zeros(N_AV_CTRL)
    E = np.zeros(N_LEDGER)
    rec = np.zeros((n_rows, N_REC))
    lrec = limit_record(el, n_rows)
    if law is None:
        assert not isinstance(control, CallableDamping)  # refused above
        c_ref = np.ascontiguousarray(control.values(t_b[:-1]), dtype=float)
        law_vec = None
    else:  # the kernel evaluates the law every update period (rounded to whole steps, at least one)
        assert isinstance(control, CallableDamping)
        c_ref = np.zeros(n)
        law_vec = av.law_vector(law, int(round(control.update_period_s / h)))
    del t_b
    y0 = y.copy()
    # blocks end on record-row boundaries, so every row is filled by one call (bit-identical to one block)
    edges = progress_blocks(n, AVERAGED_NS_PER_STEP * 1e-9, progress, rec_every)
    t = 0.0
    with progress_bar(len(edges) - 1, f"averaged chain: {duration_s:g} s ({n} steps)", len(edges) > 2) as advance:
        for a, b in zip(edges[:-1], edges[1:]):
            rows_ab = rec[a // rec_every : -(-b // rec_every)]
            lr = lrec[a // rec_every : -(-b // rec_every)] if lrec.shape[0] > 1 else lrec
            t = av.run_averaged(P, y, ctrl, t, b - a, g[a : b + 1], c_ref[a:b], E, rows_ab, lr, h, rec_every, law_vec)
            advance()
    # map the averaged state onto the switched layout for the stored-energy bookkeeping
    ys, ys0 = np.zeros(N_STATE), np.zeros(N_STATE)
    for dst, src in ((ys, y), (ys0, y0)):
        for name in ("x_s", "v_s", "x_u", "v_u", "v_dc", "i_L", "v_out"):
            dst[SwState[name]] = src[AvState[name]]
    # the rectifier's DC-side inductance 2 L_s holds ½ (2 L_s) I² (not in the switched layout)
    extra = el.L_s * (y[AvState.I_dc] ** 2 - y0[AvState.I_dc] ** 2)
    r = build_result(
        "averaged",
        P,
        ys0,
        ys,
        E,
        rec,
        el,
        mech,
        duration_s,
        h * rec_every,
        period,
        f"{drive.describe()}; {control.describe()} (averaged)",
        extra_stored=extra,
    )
    return _self_check(
        r,
        rec,
        lrec,
        "averaged",
        el,
        mech,
        lead,
        control,
        None,
        modes,
        y,
        E,
        h,
        h * rec_every,
        period,
        duration_s,
        random_road=_random_road(drive),
        event_end=event_end(drive),
    )


# ------------------------------------------------------------------------------------------- self-check
def _electrical_energy(el: ElectricalParameters, s: dict[str, np.ndarray], row: int, fidelity: str) -> float:
    """Energy [J] in L_s, C_in, L_f, C_out at a record row's start (the averaged record holds no I_dc)."""
    e = 0.5 * el.C_in * s["v_dc"][row] ** 2 + 0.5 * el.C_out * s["v_out"][row] ** 2 + 0.5 * el.L_f * s["i_L"][row] ** 2
    if fidelity == "switched":
        e += 0.5 * el.L_s * (s["j_a"][row] ** 2 + s["j_b"][row] ** 2 + s["j_c"][row] ** 2)
    return float(e)


def _electrical_energy_end(el: ElectricalParameters, y: np.ndarray, fidelity: str) -> float:
    """Energy [J] in L_s, C_in, L_f, C_out at the end of the run, from the final state (as a record row)."""
    if fidelity == "switched":
        ja, jb = y[SwState.j_a], y[SwState.j_b]
        e = 0.5 * el.L_s * (ja * ja + jb * jb + (ja + jb) ** 2)
        e += 0.5 * el.C_in * y[SwState.v_dc] ** 2 + 0.5 * el.C_out * y[SwState.v_out] ** 2
        return float(e + 0.5 * el.L_f * y[SwState.i_L] ** 2)
    e = 0.5 * el.C_in * y[AvState.v_dc] ** 2 + 0.5 * el.C_out * y[AvState.v_out] ** 2
    return float(e + 0.5 * el.L_f * y[AvState.i_L] ** 2)


def _self_check(
    r: HarvestResult,
    rec: np.ndarray,
    lrec: np.ndarray,
    fidelity: str,
    el: ElectricalParameters,
    car: QuarterCar | None,
    lead: float,
    control: Control,
    resistive_load: float | None,
    modes: guards.Modes,
    y: np.ndarray,
    E: np.ndarray,
    step: float,
    row_dt: float,
    period: float | None,
    duration: float,
    random_road: bool = False,
    where: str = "",
    event_end: float | None = None,
    implicit_circuit: bool = False,
) -> HarvestResult:
    """Check a run's result (states, ledger, window, efficiencies) and attach its steady-state verdict.

    ``step``: midpoint steps per switch state (switched) or the step [s] (averaged); ``row_dt``: the
    record's row spacing [s]; ``where``: the run's place in its messages (a vehicle's corner, " at corner fl");
    ``event_end``: the end [s] of a single road event (a bump or pothole, :func:`event_end`): the window is
    then the whole run, and the event's free decay must be over by the run's end (rule 4 of
    :func:`~regensus.harvesting.guards.steady_state`);
    ``implicit_circuit``: the DC side was stepped by the implicit midpoint rule (the vehicle's corners, theory
    §3.6), so the step, bound by the modes outside the DC side (independent of the rotor's speed), was checked
    before the run.
    """
    what = f"harvesting chain{where} ({fidelity}, {duration:.4g} s)"
    if lrec.shape[0] == rec.shape[0] and has_limits(el):
        r.signals.update({c.name: lrec[:, c] for c in LimRec})
    _store_signals(r, el)
    _limit_notes(r, el, what)
    s = r.signals
    event = event_end is not None and car is not None
    if event:  # a single event: its energies over the whole run (rule 4 of guards.steady_state)
        r = dataclasses.replace(r, window_s=(0.0, duration))
    # one pass over the record: the peaks the state check needs and the window's sums
    rows = r.window_rows
    cols = (Rec.v_dc, Rec.v_out, Rec.omega, Rec.v_rel, Rec.a_rel, Rec.force_em)
    v_dc_max, v_out_max, omega_max, omega_sq, sums, s_av, s_fv, s_vv = guards.record_scan(
        rec, rows.start, rows.stop, *(int(c) for c in cols)
    )
    count = max(rows.stop - rows.start, 1)
    window_means = dict(zip(REC, (float(x) / count for x in sums)))
    b = car.params.inertance if car is not None else 0.0
    c_ach = (b * s_av - s_fv) / s_vv if s_vv > 0 else 0.0  # the damping the generator achieved in the window
    if car is not None and (car.params.F_c > 0.0 or car.params.c_fric > 0.0):
        # with the mechanism's friction in the EMD's force (theory §10; HarvestResult.equivalent_damping)
        v = rec[rows, Rec.v_rel]
        c_ach += float(np.sum(rec[rows, Rec.force_fric] * v)) / s_vv if s_vv > 0 else 0.0
    window_means["·c_eq"] = c_ach
    y_dc = abs(float(y[SwState.v_dc if fidelity == "switched" else AvState.v_dc]))
    v_dc_max = v_dc_max if not y_dc > v_dc_max else y_dc
    omega_sq *= row_dt
    e0 = 0.5 * el.C_out * (el.V_oc if resistive_load is None else 0.0) ** 2
    bound = guards.source_energy_bound(el, 2.0 * omega_sq, duration, e0, resistive_load is not None)
    guards.check_states(
        what,
        {"the states": y, "the energy ledger": E, "the rotor speed": np.array([omega_max])},
        v_dc_max if math.isfinite(v_dc_max) else math.inf,
        v_out_max if math.isfinite(v_out_max) else math.inf,
        bound,
        el,
        modes,
    )
    # the step against the speeds the road actually reached (unknown before the run)
    # (with the DC side implicit the step is bound by the modes outside it, which do not depend on the speed:
    # checked before the run)
    if car is not None and omega_max > 0 and not implicit_circuit:
        post = guards.fastest_modes(el, car, lead, omega_max, resistive_load, fidelity, _control_duty(control))
        guards.check_step_after(what, fidelity, step, el, post, omega_max, duration)
    # the energy ledger
    rel = r.ledger["relative_residual"]
    if fidelity == "switched":
        ratio = rel / guards.SWITCHED_LEDGER_BOUND if math.isfinite(rel) else 4.0
        need = int(math.ceil(step * math.sqrt(max(ratio, 0.0)) * 1.5))  # the residual falls as 1/substeps²
        fix = (
            f"the {step} midpoint steps per switch state do not resolve the circuit: use substeps >= "
            f"{min(max(need, 2 * step), guards.MAX_SUBSTEPS)} (CLI --substeps, API simulate_harvester(substeps=...)), or "
            f"{modes.worst(guards.KAPPA_REAL, guards.KAPPA_OSC).fix}"
        )
        require_residual(rel, guards.SWITCHED_LEDGER_BOUND, what, fix)
    else:
        fix = "the averaged model does not hold here: use fidelity='switched' or a shorter step_s"
        require_residual(rel, guards.AVERAGED_LEDGER_BOUND, what, fix)
    # the averaging window
    n_rows = s["t_s"].size
    d_e = 0.0
    if rows.stop > rows.start:
        e_end = (
            _electrical_energy(el, s, rows.stop, fidelity)
            if rows.stop < n_rows
            else _electrical_energy_end(el, y, fidelity)
        )
        d_e = e_end - _electrical_energy(el, s, rows.start, fidelity)
    periodic = period is not None and el.store == "battery"  # a supercapacitor keeps charging
    tau = math.nan
    t_change = 0.0
    if event and event_end is not None:  # its decay starts at its end, at the damping achieved over the event
        t_change = max(float(event_end), 0.0)
    if car is not None:
        c_tau = max(c_ach, 0.0)
        if event and event_end is not None and event_end >= duration:
            # the run ends before the event does (or before it starts: nothing achieved yet): the reference's
            # damping stands in for the one the event will achieve, so the advice covers the event's decay
            c_tau = max(c_tau, float(getattr(control, "c_eq", 0.0)))
        tau = guards.slowest_time_constant(car, car.params.c_s + c_tau)
    if isinstance(control, PiecewiseDamping):
        t_change = max(t_change, guards.piecewise_last_change(control.times, duration))
    steady = guards.steady_state(
        s["t_s"], s["p_gen"], s["p_out"], d_e, r.window_s, period, periodic, duration, tau, t_change, event=event
    )
    soc_note = soc_max_note(r, el)
    tol = guards.STEADY_TOLERANCE
    # on a random road a window that fails rule 1 with nothing generated, or nothing reaching the store, does not
    # settle with a longer run: the DC link charges to ever higher peaks (on a sine, a bump or the dynamometer the
    # peak is fixed and a longer run may pass, li2019_rig 3 Hz at c = 0: 20 s pass)
    if not steady.ok and soc_note:  # the full battery, not the run's length, ended the steady state
        steady = dataclasses.replace(
            steady,
            fix=f"{soc_note}: the converter stopped, so the window has no steady state: raise soc_max or Q_bat, "
            "or shorten the run",
        )
    elif not steady.ok and random_road and steady.storage > tol and _window_peak_w(s, "p_gen", r.window_s) == 0.0:
        steady = dataclasses.replace(  # nothing generated: no run length makes the circuit's drift small beside it
            steady,
            fix="the generator delivers no power in the window (P_in below "
            f"{guards.POWER_FLOOR_W:g} W), so the circuit's stored-energy drift cannot be measured against it and a "
            "longer run does not settle: the chain harvests about 0 W here; check the reference and the limits "
            "(I_max, T_max, I_charge_max, soc_max, duty_max)",
        )
    elif not steady.ok and random_road and steady.storage > tol and _window_peak_w(s, "p_out", r.window_s) == 0.0:
        steady = dataclasses.replace(  # a longer run cannot help: the converter passes nothing (see zero_reference_refusal)
            steady,
            fix="the store receives no power in the window (P_out = 0 W): the converter stays off, so the generator "
            "only charges the DC link to ever higher peaks of the road and a longer run does not settle; give a "
            "reference or duty that runs the converter (or raise duty_min / set V_dc_max)",
        )
    r = r.checked(steady, what, window_means)
    _rating_note(r, el, what, omega_max)
    if not steady.ok:
        return r
    # the headline values now (the rest of the summary is checked when summary() is called)
    head = {
        "power_in_w": r.power_in_w,
        "power_out_w": r.power_out_w,
        "efficiency_dcdc": r.efficiency_dcdc,
        "efficiency_system": r.efficiency_system,
        "dc_link_voltage_v": r.mean("v_dc_mean"),
    }
    guards.check_summary(head, what)
    _plausibility(head, el, what, resistive_load, omega_max, v_dc_max, soc_note)
    _tracking_notes(r, el, what, fidelity)
    return r


def refuse_event_before_run(ends: Sequence[float | None]) -> None:
    """Refuse a single road event (bump, pothole) that is over under every wheel before the run starts (its ends
    [s], :func:`event_end`, per corner): the road is level over the whole run, so the window holds no event."""
    known = [float(e) for e in ends if e is not None]
    if known and max(known) <= 0.0:
        raise SettingsError(
            f"the road event ends at {max(known):.4g} s, before the run starts at 0 s: the road is level over the "
            "whole run and the chain harvests nothing; give the bump or pothole a START >= 0 (bump:H:L:U:START)"
        )


def averaged_steps(step_s, law: bool, record_every_s, duration_s: float) -> tuple[float | None, float]:
    """The averaged chain's checked step [s] (None: chosen from the circuit; :data:`LAW_STEP_S` under a law) and
    record interval [s], for the quarter car's and the vehicle's runs alike."""
    if step_s is None and law:
        step_s = LAW_STEP_S
    if step_s is not None:
        step_s = guards.as_real(step_s, "averaged step", "s")
        if not (guards.AVERAGED_MIN_STEP_S <= step_s <= guards.AVERAGED_MAX_STEP_S):
            raise SettingsError(f"averaged step must be between 1 µs and 2 ms, got {step_s}")
    record_every_s = guards.as_real(record_every_s, "record interval", "s")
    if not (math.isfinite(record_every_s) and 0 < record_every_s <= max(duration_s, 1e-3)):
        raise SettingsError(f"record interval must be > 0 s and at most the run's length, got {record_every_s}")
    return step_s, record_every_s


def event_end(drive) -> float | None:
    """The end [s] of a road that is a single event (a bump or pothole: its start plus its crossing time),
    None for any other drive (a vehicle's :class:`~regensus.roads.two_track.OneTrackRoad`: its front axle's)."""
    from regensus.roads.deterministic import Bump
    from regensus.roads.two_track import OneTrackRoad

    if isinstance(drive, OneTrackRoad):
        drive = drive.road
    if isinstance(drive, Bump):
        return drive.start_time + drive.length / drive.speed
    return None


def _random_road(drive) -> bool:
    """True for an ISO 8608 random road, whose peaks keep rising with the run's length."""
    from regensus.roads.iso8608 import ISO8608Road

    return isinstance(drive, ISO8608Road)


def _window_peak_w(s: dict[str, np.ndarray], name: str, window: tuple[float, float]) -> float:
    """Largest |power| [W] of the record rows' ``name`` (``p_out``: at the store's terminals, ``p_gen``: the
    generator's) in ``window``, as 0.0 below :data:`~regensus.harvesting.guards.POWER_FLOOR_W` (none flowed)."""
    t = s["t_s"]
    m = (t >= window[0] - 1e-12) & (t < window[1] - 1e-12)
    peak = float(np.max(np.abs(s[name][m]))) if np.any(m) else math.nan
    return 0.0 if peak <= guards.POWER_FLOOR_W else peak


def soc_max_note(r: HarvestResult, el: ElectricalParameters) -> str:
    """``"the battery reached soc_max = … at t = … s"`` when the store's charge limit stopped the converter
    during the run, else ``""``."""
    flags = r.signals.get("soc_limited")
    if el.soc_max is None or flags is None:
        return ""
    hit = np.flatnonzero(flags > 0)
    if not hit.size:
        return ""
    return f"the battery reached soc_max = {el.soc_max:g} at t = {r.signals['t_s'][hit[0]]:.4g} s"


def _tracking_notes(r: HarvestResult, el: ElectricalParameters, what: str, fidelity: str) -> None:
    """Warnings when the battery current exceeds I_charge_max over the window, or the torque does not follow its
    reference (a relative tracking error above 1: worse than no torque at all)."""
    e_rel = r.torque_tracking_error_relative
    track = f"relative tracking error {e_rel:.3g}" if e_rel is not None else "no torque reference"
    if el.I_charge_max is not None:
        i_bat = r.mean("i_bat")
        if i_bat > el.I_charge_max * (1.0 + CHARGE_LIMIT_TOLERANCE):
            how = (
                "the averaged model runs the same controller on the averaged torque"
                if fidelity == "averaged"
                else "the switched model's torque also pulses with the bridge's conduction"
            )
            plausibility(
                f"{what}: the battery current averages {i_bat:.4g} A over the window, "
                f"{100.0 * (i_bat / el.I_charge_max - 1.0):.2g} % above I_charge_max = {el.I_charge_max:g} A: the "
                "limit caps the torque reference at the lossless power I_charge_max u_bat/|ω| (theory §10.5), and "
                f"the generator's torque overshoots that reference ({track}; {how}); lower I_charge_max by that "
                "margin, or choose C_in and the gains K_p, K_i by the rule of theory §3.3 for tracking"
            )
    if e_rel is not None and e_rel > 1.0:
        clip = (
            " (against the reference after the T_max clip and the I_charge_max cap, which the controller is given)"
            if has_limits(el)
            else ""
        )
        plausibility(
            f"{what}: the generator's torque does not follow its reference: the RMS tracking error is "
            f"{e_rel:.3g} of the reference's RMS{clip}, more than with no torque at all: check C_in, K_p and K_i "
            "against the rule of theory §3.3 (the L_s–C_in resonance above the bridge's 6-pulse frequency, "
            "K_i <= (r_s + R_d)/(2 L_s); unset K_p, K_i take the rule's values)"
        )


def has_limits(el: ElectricalParameters) -> bool:
    """True if any limit of the chain is set (``T_max``, ``I_max``, ``V_dc_max``, ``I_charge_max``, ``soc_max``)."""
    return any(getattr(el, n) is not None for n in ("T_max", "I_max", "V_dc_max", "I_charge_max", "soc_max"))


def limit_record(el: ElectricalParameters, n_rows: int) -> np.ndarray:
    """The kernels' limit record (:class:`~regensus.harvesting.layout.LimRec`): ``n_rows`` rows when a limit is set,
    else one row the kernels never write (the default run's record and speed stay as without limits)."""
    return np.zeros((n_rows if has_limits(el) else 1, N_LIM))


def _store_signals(r: HarvestResult, el: ElectricalParameters) -> None:
    """With an OCV table, the signals ``v_oc`` and ``p_stored`` from the table (the kernels use it too)."""
    if el.has_ocv_table:
        s = r.signals
        s["v_oc"] = el.open_circuit_voltage(s["q_store"])
        s["p_stored"] = s["v_oc"] * s["i_bat"]


#: the limit flags (:class:`~regensus.harvesting.layout.LimRec`, signals of a run with a limit set) and the
#: result keys of their fractions
LIMIT_FLAGS = {
    "torque_limited": "torque_limited_fraction",
    "current_limited": "current_limited_fraction",
    "voltage_limited": "voltage_limited_fraction",
    "soc_limited": "soc_limited_fraction",
    "charge_limited": "charge_limited_fraction",
}


def limit_fractions(r: HarvestResult, window: bool = True) -> dict[str, float]:
    """Fraction of time [-] each limit of the chain was active (``T_max``, ``I_max``, ``V_dc_max``,
    ``soc_max``, ``I_charge_max``): over the averaging window (steady state required), or the whole run.

    Returns
    -------
    dict
        ``torque_limited_fraction``, ``current_limited_fraction``, ``voltage_limited_fraction``,
        ``soc_limited_fraction``, ``charge_limited_fraction``.
    """
    if window:
        return {key: r.mean(flag) if flag in r.signals else 0.0 for flag, key in LIMIT_FLAGS.items()}
    return {key: float(np.mean(r.signals[flag])) if flag in r.signals else 0.0 for flag, key in LIMIT_FLAGS.items()}


def _limit_notes(r: HarvestResult, el: ElectricalParameters, what: str) -> None:
    """Warnings when the store's charge limit stopped charging, the SOC left the OCV table, or the over-voltage
    protection could not hold the DC link."""
    s = r.signals
    if el.soc_max is not None:
        hit = np.flatnonzero(s["soc_limited"] > 0)
        if hit.size:
            plausibility(
                f"{what}: the battery reached soc_max = {el.soc_max:g} at t = {s['t_s'][hit[0]]:.4g} s: charging "
                f"stopped (the converter disabled, the damping at its passive value) for "
                f"{100 * float(np.mean(s['soc_limited'])):.3g} % of the run; lower SOC_0 or raise Q_bat to harvest"
            )
    if el.ocv_soc is not None:
        lo, hi = float(np.min(s["soc"])), float(np.max(s["soc"]))
        if lo < el.ocv_soc[0] - 1e-12 or hi > el.ocv_soc[-1] + 1e-12:
            plausibility(
                f"{what}: the state of charge reaches {lo if lo < el.ocv_soc[0] else hi:.6g}, outside the OCV "
                f"table's [{el.ocv_soc[0]:g}, {el.ocv_soc[-1]:g}]: the OCV is held at the table's end value there; "
                "extend the table"
            )
    if el.V_dc_max is not None:
        peak = float(np.max(s["v_dc"])) if s["v_dc"].size else 0.0
        if peak > 1.05 * el.V_dc_max:
            plausibility(
                f"{what}: the DC link reaches {peak:.4g} V, more than 5 % above V_dc_max = {el.V_dc_max:g} V: the "
                "over-voltage protection (duty_max) cannot draw enough current; raise duty_max or V_dc_max"
            )


def _rating_note(r: HarvestResult, el: ElectricalParameters, what: str, omega_max: float) -> None:
    """One warning when the run drives the machine beyond its rating (``omega_max_rated``, ``T_rated``,
    ``P_rated``; :func:`~regensus.harvesting.guards.rating_excess`): every exceeded quantity in one line."""
    if el.omega_max_rated is None and el.T_rated is None and el.P_rated is None:
        return
    rows = r.window_rows
    s = r.signals
    n = max(rows.stop - rows.start, 1)
    torque = s["torque_act"][rows]
    t_rms = math.sqrt(float(np.dot(torque, torque)) / n)
    p_mean = float(np.sum(s["p_gen"][rows])) / n
    over = guards.rating_excess(el, omega_max, t_rms, p_mean)
    if over:
        plausibility(
            f"{what}: the machine runs beyond its rating: {over}; the chain's model holds, the machine would not "
            "(size a larger machine, or lower the damping or the road's severity)"
        )


def _plausibility(summary, el, what, resistive_load, omega_max, v_dc_max, soc_note: str = "") -> None:
    """Warnings for results that are computed correctly but lie where the settings look wrong."""
    p_in = summary["power_in_w"]
    if resistive_load is None:
        if p_in <= guards.POWER_FLOOR_W and soc_note:
            plausibility(
                f"{what}: the generator delivers no power (P_in = {p_in:.3g} W) in the window: {soc_note} and the "
                "converter stopped; raise soc_max or Q_bat, or shorten the run"
            )
        elif p_in <= guards.POWER_FLOOR_W:
            plausibility(
                f"{what}: the generator delivers no power (P_in = {p_in:.3g} W): its back-EMF never lifts the DC "
                "link and the diode drops; check the speed or stroke, K_e, V_oc and the duty"
            )
        else:
            check_efficiency_bounds("efficiency_dcdc", summary["efficiency_dcdc"], what)
    e_peak = math.sqrt(3.0) * el.K_e * omega_max
    if e_peak > 0 and v_dc_max > guards.DC_LINK_EMF_RATIO * e_peak:
        plausibility(
            f"{what}: the DC-link voltage reaches {v_dc_max:.4g} V ({summary['dc_link_voltage_v']:.4g} V mean), "
            f"far above the generator's peak line-to-line back-EMF ({e_peak:.4g} V at {omega_max:.4g} rad/s): "
            "the phase inductance pumps C_in with the converter's pulsed current; check C_in, L_s and the duty"
        )
