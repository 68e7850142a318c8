"""Harvester sweeps (``analysis = "harvester"``): one averaged run of the harvesting chain per design (theory §10).

Each design is a :func:`regensus.harvesting.chain.simulate_averaged` run of the preset's chain
(:class:`~regensus.parameters.electrical.ElectricalParameters` with the design's electrical values), on the
preset's quarter car (with the design's car values) under the ``[harvester]`` road, or alone on a
dynamometer drive, under the ``[harvester]`` control, whose constant reference ``c_ref`` [N·s/m], fixed
duty ``duty`` [-] or semi-active law's gains (``control = "skyhook:2500"``: ``c_sky``; groundhook ``c_gnd``,
hybrid ``c_sky`` and ``c_gnd``, add ``c_max`` [N·s/m], the names of
:data:`regensus.mechanics.control_laws.LAWS`) may be design variables. The outputs are the run's window means (its averaging window: the
last whole excitation periods of the second half of the run, theory §3.4), the same numbers as
``HarvestResult.summary()``, plus the body's window RMS values on a road.

A design whose result fails its own check (:class:`~regensus.errors.ResultCheckError`: the energy ledger
above its bound, a window not in steady state, an efficiency outside [0, 1], a non-finite value) is a row
of NaN outputs with the check's message in ``check_error``; the others have ``check_error = ""``. The
plausibility warnings of a design are its ``check_warning`` (``"; "``-joined, ``""`` for none). Settings that
cannot run at all (an unknown name, a value out of range, a step the circuit cannot be integrated with)
are refused, naming the design.
"""

from __future__ import annotations

import difflib
import math
from typing import Any

import numpy as np

from regensus.checks import collected_plausibility
from regensus.errors import ParameterError, ResultCheckError, SettingsError

#: the suspension parameters the harvesting chain reads (the car's masses, stiffnesses, passive damping, the
#: tire's constant damping, the inertance and the ball screw); the others (``c_e``, ``k_e``, the nonlinear
#: damper, ...) do not enter it
CHAIN_CAR_PARAMETERS = ("m_s", "m_u", "k_s", "k_t", "c_s", "c_t", "b", "lead", "J_M", "J_S")
#: design variables of the control: the constant reference of ``constant:C`` and the duty of ``fixed-duty:D``
CONTROL_GAINS = {"c_ref": "constant", "duty": "fixed-duty"}
#: design variables of a semi-active law's gains [N·s/m] (control_laws.LAWS; the constant law's ``c`` is c_ref)
LAW_GAINS = ("c_sky", "c_gnd", "c_max")
#: the window means of every harvester sweep (the names of ``HarvestResult.summary()``, units as suffixes)
CHAIN_OUTPUTS = (
    "power_in_w",
    "power_out_w",
    "power_stored_w",
    "efficiency_dcdc",
    "efficiency_system",
    "equivalent_damping_ns_per_m",
    "energy_relative_residual",
    "torque_tracking_error_rms_nm",
    "dc_link_voltage_v",
    "battery_current_mean_a",
    "state_of_charge_end",
)
#: the window RMS values of a run on a road [m/s², m]
CAR_OUTPUTS = ("body_acceleration_rms", "suspension_stroke_rms")
#: the per-design check columns (strings)
CHECK_COLUMNS = ("check_error", "check_warning")
#: summary key of each chain output whose column name differs
SUMMARY_KEY = {"equivalent_damping_ns_per_m": "equivalent_damping"}


def harvester_outputs(on_road: bool) -> list[str]:
    """The output columns of a harvester sweep: the chain's, the car's (on a road), the check columns."""
    return [*CHAIN_OUTPUTS, *(CAR_OUTPUTS if on_road else ()), *CHECK_COLUMNS]


def hashed_electrical(el) -> dict:
    """The electrical values a harvester sweep's hash covers: those without a default and those away from
    it (so a dataset still resumes after a new parameter with a default is added to the chain)."""
    d = el.model_dump(mode="json")
    fields = type(el).model_fields
    return {k: v for k, v in d.items() if fields[k].is_required() or v != fields[k].default}


def integer_fields() -> set[str]:
    """The electrical parameters that hold integers (pole pairs, encoder lines, ...)."""
    from regensus.parameters.electrical import ElectricalParameters

    return {k for k, f in ElectricalParameters.model_fields.items() if f.annotation is int}


def refuse_fidelity(fidelity: str) -> None:
    """:class:`SettingsError` unless ``fidelity`` is ``"averaged"``."""
    if fidelity == "averaged":
        return
    if fidelity == "switched":
        raise SettingsError(
            "harvester.fidelity = 'switched' is refused: a switched run resolves every PWM period (about 20x the "
            "averaged run's time, some 10 s per 60 s design of li2019_rig), too slow for a sweep; sweep with "
            "'averaged' and check chosen designs with `regensus simulate --fidelity switched`"
        )
    raise SettingsError(f"harvester.fidelity must be 'averaged', got {fidelity!r:.40}")


def drive_and_control(spec: Any):
    """The parsed (drive, control) of a harvester sweep: a Road or ConstantSpeed, and a Control."""
    from regensus.harvesting.drives import parse_drive
    from regensus.harvesting.references import CallableDamping, law_of, parse_control
    from regensus.roads import parse_road

    hs = spec.harvester.resolved()
    if hs["road"] is not None and hs["drive"] is not None:
        raise SettingsError(
            "harvester: give either road (the car on a road) or drive (the chain alone on a dynamometer), not both"
        )
    if hs["drive"] is not None:
        drive: Any = parse_drive(hs["drive"])
    else:
        road = parse_road(hs["road"])
        road.check_bounds()
        drive = road
    if is_max_harvest(hs["control"]):  # the preset's machine; each design's own is taken when it runs
        control = max_harvest_control(hs["control"], spec.electrical, spec.base.lead)
    else:
        control = parse_control(hs["control"])
    if isinstance(control, CallableDamping) and law_of(control) is None:  # pragma: no cover - not a CLI form
        raise SettingsError(
            f"harvester.control '{hs['control'][:60]}' is not one of the control forms a sweep can run: use "
            "constant:C, fixed-duty:D, a semi-active law (skyhook:C_SKY, …) or max-harvest"
        )
    return drive, control


def is_max_harvest(text: str) -> bool:
    """True if the control text is the ``max-harvest`` law (the machine's matched damping c_sc/2)."""
    from regensus.mechanics.control_laws import HARVEST_LAW

    return isinstance(text, str) and text.strip().partition(":")[0].strip().lower() == HARVEST_LAW


def max_harvest_control(text: str, electrical, lead):
    """The constant reference of ``max-harvest`` for the chain ``electrical`` behind a ball screw of ``lead``
    [m/rev]: its machine's matched damping ``c_sc/2`` (theory §10.10), clipped to [0, 1e4] N·s/m."""
    from regensus.harvesting.references import chain_machine, parse_control

    return parse_control(text, chain_machine(electrical, lead))


def law_with_gains(control, values: dict):
    """``control`` (a semi-active law's reference) with the gains of ``values`` (:data:`LAW_GAINS` names) in
    place of its own; :class:`SettingsError` in one line for a gain the law does not take, or out of range."""
    from regensus.harvesting.references import law_control, law_of
    from regensus.mechanics.control_laws import LAWS, DampingLaw

    law = law_of(control)
    given = [k for k in values if k in LAW_GAINS]
    takes = LAWS[law.law] if law is not None else ()
    for name in given:
        if name not in takes:
            which = ", ".join(n for n, g in LAWS.items() if name in g)
            has = f"the {law.law} law, which takes {', '.join(takes)}" if law is not None else "not a semi-active law"
            raise SettingsError(
                f"design parameter '{name}' is a gain of the {which} law, but harvester.control is {has}: set "
                f"harvester.control to '{which.split(', ')[0]}:…' or sweep {' or '.join(takes) or 'c_ref'}"
            )
    if law is None or not given:
        return control
    gains = tuple(float(values[n]) if n in values else g for n, g in zip(takes, law.gains))
    c_max = gains[0] if law.law == "add" else law.c_max  # add:G's gain is its c_max
    return law_control(DampingLaw(law.law, gains, law.c_min, c_max), control.update_period_s)


def validate_harvester(spec: Any) -> None:
    """Check a harvester sweep before it runs: the preset has a chain, the settings, every design name and
    range (with the parameter validation of :mod:`regensus.parameters`).

    Raises
    ------
    SettingsError, ParameterError, PresetError
        In one line, naming the setting or parameter and the fix.
    """
    from regensus.harvesting.references import ConstantDamping, FixedDuty
    from regensus.parameters.electrical import electrical_names, make_electrical
    from regensus.parameters.presets import load_preset
    from regensus.parameters.suspension import parameter_names

    pr = load_preset(spec.preset)
    if pr.electrical is None:
        raise SettingsError(
            f"analysis 'harvester' needs a preset with an electrical chain ([electrical] table), such as "
            f"li2019_rig; preset '{spec.preset}' has none"
        )
    refuse_fidelity(spec.harvester.fidelity)
    drive, control = drive_and_control(spec)
    from regensus.harvesting.drives import ConstantSpeed

    dyno = isinstance(drive, ConstantSpeed)
    base, el = spec.base, spec.electrical
    base.require_linear_damper("a harvester sweep")  # the chain's mechanics are linear: no silent ignoring
    if not dyno and base.c_t == "law" and "c_t" not in spec.design.parameters:
        raise SettingsError("the harvesting chain takes a constant c_t: set c_t to a number (set = { c_t = … })")
    car_names, el_names = parameter_names(), electrical_names()
    allowed = [*CHAIN_CAR_PARAMETERS, *el_names, *CONTROL_GAINS, *LAW_GAINS]
    ints = integer_fields()
    for name, r in spec.design.parameters.items():
        vals = np.asarray(r.values if r.values is not None else [r.min, r.max], float)
        if not np.all(np.isfinite(vals)):
            raise ParameterError(f"{name} has non-finite values; give finite numbers in SI units")
        lo, hi = float(vals.min()), float(vals.max())
        if name in CONTROL_GAINS and is_max_harvest(spec.harvester.control):
            raise SettingsError(
                f"design parameter '{name}' is set by harvester.control = 'max-harvest' itself (each design's "
                "matched damping c_sc/2): set harvester.control to 'constant:…' to sweep c_ref, or drop it"
            )
        if name in CONTROL_GAINS:
            form = CONTROL_GAINS[name]
            kind = ConstantDamping if form == "constant" else FixedDuty
            if not isinstance(control, kind):
                raise SettingsError(
                    f"design parameter '{name}' is the {form} control's value: set harvester.control to "
                    f"'{form}:…' (it is {spec.harvester.control[:40]!r})"
                )
            for v in (lo, hi):
                kind(v)  # SettingsError naming the range
        elif name in LAW_GAINS:
            for v in (lo, hi):
                law_with_gains(control, {name: v})  # SettingsError: a gain the law does not take, or its range
        elif name in el_names:
            if name in ints:
                if spec.design.method != "grid" or not np.all(spec.levels(name) == np.round(spec.levels(name))):
                    raise SettingsError(
                        f"design parameter '{name}' is an integer: sweep it in a grid with integer values = [...]"
                    )
            elif name == "store":  # pragma: no cover - a str field cannot have numeric ranges
                raise SettingsError("design parameter 'store' is a word: set it with set = { store = … }")
            for v in (lo, hi):
                make_electrical({**el.model_dump(), name: v})  # ParameterError naming the parameter and range
        elif name in CHAIN_CAR_PARAMETERS:
            if dyno and name != "lead":
                raise SettingsError(
                    f"design parameter '{name}' is a car parameter, but harvester.drive runs the chain alone on a "
                    "dynamometer: give harvester.road instead, or sweep lead and the chain's parameters"
                )
            from regensus.design.variables import check_values

            check_values(base, name, vals)
        elif name in car_names:
            raise SettingsError(
                f"design parameter '{name}' does not enter the harvesting chain (it reads "
                f"{', '.join(CHAIN_CAR_PARAMETERS)} of the car); its EM damping is the reference: sweep c_ref"
            )
        else:
            hint = difflib.get_close_matches(name, allowed, n=1)
            did = f" (did you mean {hint[0]}?)" if hint else ""
            raise SettingsError(
                f"unknown design parameter '{name}'{did}: a harvester sweep takes the car's "
                f"{', '.join(CHAIN_CAR_PARAMETERS)}, the chain's parameters (`regensus presets`, docs/nomenclature.md) "
                f"and c_ref, duty or a law's gains ({', '.join(LAW_GAINS)})"
            )
    refuse_unread_set(spec, el, control, drive)


def refuse_unread_set(spec: Any, el, control, drive) -> None:
    """:class:`SettingsError` for a ``set`` name or chain design parameter the sweep's runs do not read (the rule of
    :func:`regensus.harvesting.chain.unread_parameter`: the ideal EMD's ``c_e``, ``k_e`` … on a road, the car on a
    dynamometer, ``C_sc`` with a battery, the switched model's quantisation settings at averaged fidelity …)."""
    from regensus.harvesting.chain import unread_parameter
    from regensus.harvesting.drives import ConstantSpeed
    from regensus.parameters.electrical import electrical_names
    from regensus.parameters.overrides import split_overrides

    dyno = isinstance(drive, ConstantSpeed)
    mech, elec = split_overrides(dict(spec.set or {}))
    designed = [n for n in spec.design.parameters if n in electrical_names()]
    why = unread_parameter(mech, [*elec, *designed], el, spec.harvester.fidelity, control, dyno, "set/design name ")
    if why is not None:
        raise SettingsError(why)
    if not dyno and not any(n in spec.design.parameters for n in ("duty_min", "V_dc_max")):
        from regensus.harvesting.chain import zero_reference_refusal
        from regensus.harvesting.references import ConstantDamping, FixedDuty

        for name, zero in (("c_ref", ConstantDamping(0.0)), ("duty", FixedDuty(0.0))):
            r = spec.design.parameters.get(name)
            if r is not None and float(np.min(r.values if r.values is not None else [r.min, r.max])) == 0.0:
                why = zero_reference_refusal(el, zero, 1.0, drive)
                if why is not None:  # refused before any design runs, not at that design
                    raise SettingsError(f"design parameter {name} = 0: {why}; start {name} above 0")


def window_rms(r, name: str) -> float:
    """RMS of the recorded signal ``name`` (record means) over the run's averaging window."""
    x = r.signals[name][r.window_rows]
    return float(np.sqrt(np.mean(x * x))) if x.size else math.nan


def harvester_columns(spec: Any, cols: dict[str, np.ndarray], idx: np.ndarray) -> dict[str, np.ndarray]:
    """The output columns of one chunk of a harvester sweep: one averaged chain run per design.

    Parameters
    ----------
    spec : SweepSpec
        A harvester sweep (``analysis = "harvester"``).
    cols : dict of str to ndarray
        The chunk's design values (SI units), one array per design variable.
    idx : ndarray of int
        The chunk's global design indices (for the messages).

    Returns
    -------
    dict of str to ndarray
        :func:`harvester_outputs` columns: floats (NaN where the design failed its own check) and the
        ``check_error`` / ``check_warning`` strings.

    Raises
    ------
    SettingsError, ParameterError
        A design that cannot be run at all (its message names the design).
    """
    from regensus.harvesting.chain import simulate_averaged
    from regensus.harvesting.drives import ConstantSpeed
    from regensus.harvesting.references import ConstantDamping, FixedDuty
    from regensus.mechanics.quarter_car import QuarterCar
    from regensus.parameters.electrical import electrical_names, make_electrical

    hs = spec.harvester.resolved()
    drive, control = drive_and_control(spec)
    dyno = isinstance(drive, ConstantSpeed)
    base, el0 = spec.base, spec.electrical
    el_dump = el0.model_dump()
    el_names, ints = set(electrical_names()), integer_fields()
    on_road = not dyno
    n = idx.size
    names = harvester_outputs(on_road)
    floats = [o for o in names if o not in CHECK_COLUMNS]
    out = {o: np.full(n, np.nan) for o in floats}
    texts: dict[str, list[str]] = {o: [""] * n for o in CHECK_COLUMNS}
    opts = {"step_s": hs["step_s"], "record_every_s": hs["record_every_s"]}
    harvest = is_max_harvest(hs["control"])
    for i in range(n):
        values = {k: float(v[i]) for k, v in cols.items()}
        mech = {k: v for k, v in values.items() if k in CHAIN_CAR_PARAMETERS}
        elec = {k: (int(v) if k in ints else v) for k, v in values.items() if k in el_names}
        ctl = control
        if "c_ref" in values:
            ctl = ConstantDamping(values["c_ref"])
        elif "duty" in values:
            ctl = FixedDuty(values["duty"])
        elif any(k in LAW_GAINS for k in values):
            ctl = law_with_gains(control, values)
        try:
            car = QuarterCar(base.with_overrides(mech) if mech else base, spec.preset)
            el = make_electrical({**el_dump, **elec}) if elec else el0
            if harvest and (mech or elec):  # this design's machine (K_e, r_s, R_d, lead) sets its matched damping
                ctl = max_harvest_control(hs["control"], el, car.params.lead)
            with collected_plausibility() as kept:  # this design's own warnings, per thread
                try:
                    if dyno:
                        r = simulate_averaged(None, el, drive, ctl, hs["duration_s"], lead=car.params.lead, **opts)
                    else:
                        r = simulate_averaged(car, el, drive, ctl, hs["duration_s"], **opts)
                    s = r.summary()
                    row = {o: float(s[SUMMARY_KEY.get(o, o)]) for o in CHAIN_OUTPUTS}
                    if on_road:
                        row["body_acceleration_rms"] = window_rms(r, "a_s")
                        row["suspension_stroke_rms"] = window_rms(r, "stroke")
                    for o, v in row.items():
                        out[o][i] = v
                except ResultCheckError as e:
                    texts["check_error"][i] = str(e)
            texts["check_warning"][i] = "; ".join(kept)
        except (SettingsError, ParameterError) as e:
            shown = ", ".join(f"{k}={v:.6g}" for k, v in values.items())
            raise type(e)(f"harvester sweep design {int(idx[i])} ({shown}): {e}") from None
    return {**out, **{o: np.array(texts[o], dtype=object) for o in CHECK_COLUMNS}}


def failed_designs(columns: dict[str, np.ndarray]) -> int:
    """Designs of a chunk's columns whose result failed its own check (non-empty ``check_error``)."""
    err = columns.get("check_error")
    return 0 if err is None else int(sum(1 for e in err if e))
