"""``regensus.simulate``: one entry point for every time-domain run.

:func:`simulate` infers the engine from the system and the options (:func:`~regensus.simulation.engines.
infer_engine`), checks the inputs once, here, with the package's one-line errors (an option the engine does not
read is refused, naming it), runs the engine and returns one :class:`~regensus.simulation.response.TimeResponse`.
The engines themselves are unchanged: the exact linear quarter car and half/full car, the tire network, the
compiled nonlinear integrator (elements or a law) and the harvesting chain at either fidelity.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

from regensus.checks import collected_plausibility, plausibility
from regensus.errors import SettingsError
from regensus.simulation.engines import ENGINES, OPTIONS, RUNNERS, Engine, control_kind, infer_engine, is_law
from regensus.simulation.response import TimeResponse

#: how the CLI names the options in its messages (``regensus simulate``'s flags); the API's names are the
#: keywords themselves (``sample_rate_hz=``)
CLI_FLAGS: dict[str, str] = {
    "sample_rate_hz": "--sample-rate",
    "tire_damping_frequency": "--tire-damping-frequency",
    "tire_damping": "--tire-damping",
    "control": "--control",
    "c_min": "--c-min",
    "c_max": "--c-max",
    "converter": "--converter",
    "fidelity": "--fidelity",
    "substeps": "--substeps",
    "drive": "--drive",
    "road": "--road",
    "tracks": "--tracks",
    "store": "--store",
    "set": "--set ",
}

#: the ideal semi-active car's converters (``converter``): one that only brakes, or one that can drive the motor
CONVERTERS = ("passive", "bidirectional")
#: the refusal of ``converter="bidirectional"`` with ``c_min >= 0``: the law's damping is then never negative,
#: so the converter never drives the motor and the run is the passive one
BIDIRECTIONAL_UNREAD = (
    "--converter bidirectional drives the motor only where a law's damping is below 0, and --c-min >= 0 never lets "
    "it: give --c-min < 0 (down to -c_max), or drop --converter"
)
#: the chain at every corner's stores (``store``: one battery per corner, or one they share; theory §3.6)
CHAIN_STORES = ("corner", "shared")
#: the drive's reference when none is given (``regensus simulate --drive`` alone)
DEFAULT_DRIVE_CONTROL = "constant:1000"


class Names:
    """How messages name an option: the CLI's flag (``flags``) or the API keyword (``sample_rate_hz=``)."""

    def __init__(self, flags: Mapping[str, str] | None):
        self.flags = dict(flags or {})
        self.cli = bool(flags)

    def __call__(self, key: str) -> str:
        if key in self.flags:
            return self.flags[key]
        return "" if key == "set" else f"{key}="


def simulate(
    system,
    road=None,
    duration_s: float | None = None,
    sample_rate_hz: float | None = None,
    x0=None,
    tire_damping_frequency: float | None = None,
    *,
    control=None,
    fidelity: str | None = None,
    tire_damping: str | None = None,
    tracks: str | None = None,
    electrical=None,
    drive=None,
    c_min: float | None = None,
    c_max: float | None = None,
    converter: str | None = None,
    substeps: int | None = None,
    machine=None,
    rtol: float | None = None,
    store: str | None = None,
    parameters_set: Iterable[str] = (),
    output_table: bool = False,
    progress: bool = False,
    flags: Mapping[str, str] | None = None,
) -> TimeResponse:
    """Simulate a quarter car, a half or full car, or the harvesting chain on a road (or the dynamometer).

    The engine is inferred (:func:`~regensus.simulation.engines.infer_engine`): the half or full car
    (``vehicle-linear``), the harvesting chain when ``drive`` is given or ``control`` is given with the
    system's ``electrical`` chain (``chain-switched``/``chain-averaged`` by ``fidelity``), the ideal semi-active
    car for a damping law without a chain (``semi-active``), the tire-damping network (``tire_damping=
    "network"``), the compiled integrator for a nonlinear damper (``nonlinear``), else the exact linear quarter
    car (``linear``). :attr:`TimeResponse.engine` says which ran. ``simulate(car, road, duration_s,
    sample_rate_hz, x0, tire_damping_frequency)`` is the linear quarter car's call of old, and gives its numbers.

    Parameters
    ----------
    system : QuarterCar or Vehicle
        The quarter car (its ``label`` names it in messages) or the half or full car.
    road : Road or str, optional
        The road (:mod:`regensus.roads`), or its string form (``iso:C:20:1``; a vehicle's is read with its
        ``tracks`` and track width). None only with ``drive``.
    duration_s : float
        Duration [s], > 0.
    sample_rate_hz : float, optional
        Samples per second [Hz] of the quarter car and vehicle engines (default 1000); the chain steps at its PWM.
    x0 : array_like, optional
        Initial state of the quarter car or vehicle engines (default: at rest in static equilibrium).
    tire_damping_frequency : float, optional
        Frequency [Hz] at which a ``c_t(f)`` law is frozen (quarter car; the law's systems only).
    control : str or DampingLaw or chain reference, optional
        ``constant:C``, a law (``skyhook:C_SKY``, ``groundhook:C_GND``, ``hybrid:C_SKY:C_GND``, ``add:C_MAX``,
        ``max-harvest``), ``piecewise:…`` or ``fixed-duty:D`` (the chain's), or the objects they parse to.
    fidelity : {"switched", "averaged"}, optional
        The chain's model (default switched).
    tire_damping : str, optional
        ``frozen`` (default) or ``network[:F_LO:F_HI]`` (the passive network over that band [Hz]).
    tracks : str, optional
        A vehicle's left/right coherence on an ``iso:`` road string: isotropic (default), identical, independent.
    electrical : ElectricalParameters, optional
        The system's harvesting chain (read with ``control`` or ``drive``).
    drive : ConstantSpeed or str, optional
        A dynamometer drive (``constant-speed:RAD_S``) instead of the road: the chain alone.
    c_min, c_max : float, optional
        Bounds of a law's damping [N·s/m] (default 0 and 10000).
    converter : {"passive", "bidirectional"}, optional
        The ideal semi-active car's converter (default passive).
    substeps : int, optional
        The switched chain's least midpoint steps per switch state (default 8).
    machine : Machine, optional
        The ideal semi-active car's machine under ``max-harvest`` (its matched damping).
    rtol : float, optional
        The compiled integrator's relative tolerance.
    store : {"corner", "shared"}, optional
        The chain at every corner: one battery per corner (default) or one the vehicle's corners share (theory
        §3.6; ``simulate_vehicle_chain(store=...)``).
    parameters_set : iterable of str
        The parameter names the caller changed from a preset (``--set``): each is refused by an engine that
        does not read it (the ideal EMD's ``c_e`` under a law or the chain, …).
    output_table : bool, default False
        Whether the caller will form :meth:`TimeResponse.to_dataframe` (its memory is checked before the run).
    progress : bool, default False
        The chain's progress bar on a terminal.
    flags : mapping, optional
        How messages name the options (the CLI passes its flags, :data:`CLI_FLAGS`).

    Returns
    -------
    TimeResponse

    Raises
    ------
    SettingsError, ParameterError
        In one line, for bad input, or an option the inferred engine does not read (named).
    ResultCheckError
        When the run fails its own check.
    """
    args = locals()
    names = Names(flags)
    given = {k: args[k] for k in OPTIONS if args[k] is not None}  # an option is given when it is not None
    if duration_s is None:
        raise SettingsError("duration_s is needed: the run's length [s], > 0")
    check_system(system, drive)
    engine = infer_engine(
        system, control=control, fidelity=fidelity, tire_damping=tire_damping, electrical=electrical, drive=drive
    )
    run = Run(engine, system, road, duration_s, given, names, tuple(parameters_set or ()), output_table, progress)
    raised: list[str] = []
    try:
        with collected_plausibility() as got:
            try:
                result, info = RUNNERS[engine.name](run)
            finally:
                raised[:] = got
    finally:  # emitted as well, a failed run's too (the CLI's warning lines, the caller's filters)
        for message in raised:
            plausibility(message)
    label = getattr(system, "label", "") or ""
    corners = tuple(system.corners) if engine.vehicle and hasattr(system, "corners") else ("qc",)
    return TimeResponse(engine.name, result, label, tuple(raised), corners, info)


def check_system(system, drive) -> None:
    """:class:`~regensus.errors.ParameterError` for a ``system`` that is neither a quarter car nor a vehicle."""
    from regensus.errors import ParameterError
    from regensus.mechanics.quarter_car import QuarterCar
    from regensus.mechanics.vehicle import Vehicle

    if isinstance(system, QuarterCar | Vehicle) or (system is None and drive is not None):
        return
    raise ParameterError(
        f"model must be a QuarterCar or a Vehicle, got {type(system).__name__}; build one with "
        "QuarterCar.from_preset(name) or Vehicle.from_preset(name)"
    )


class Run:
    """One call's inputs as the runners read them: the engine, system, road, duration, the options given (not
    None) and how messages name them."""

    def __init__(self, engine: Engine, system, road, duration_s, given, names, parameters_set, table, progress):
        self.engine, self.system, self.road, self.duration_s = engine, system, road, duration_s
        self.given, self.o, self.parameters_set = given, names, parameters_set
        self.table, self.progress = table, progress

    def get(self, key: str, default=None):
        return self.given.get(key, default)

    @property
    def c_bounds(self) -> tuple[float, float]:
        from regensus.mechanics.control_laws import DEFAULT_C_MAX

        return float(self.get("c_min", 0.0)), float(self.get("c_max", DEFAULT_C_MAX))

    def refuse_unread(self) -> None:
        """The last check before a run: an option the engine does not read, named in one line."""
        for key in self.given:
            if key not in self.engine.reads:
                raise SettingsError(
                    f"{self.o(key)} is not read by {self.engine.description} (engine {self.engine.name}): "
                    f"drop {self.o(key)}"
                )


# --------------------------------------------------------------------------------------------- refusals
def refuse_chain_options(run: Run, law: bool) -> None:
    """An option of the harvesting chain given to a run without the chain: ``fidelity``/``substeps`` at all, and
    ``c_min``/``c_max`` without a law."""
    o = run.o
    for key in ("fidelity", "substeps"):
        if key in run.given:
            what = "the ideal semi-active car (a law on a preset without an electrical chain)" if law else "this run"
            raise SettingsError(
                f"{o(key)} sets the harvesting chain, which {what} does not use (no {o('control')}/{o('drive')} on a "
                f"preset with an electrical chain): drop {o(key)}"
            )
    if not law:
        for key in ("c_min", "c_max"):
            if key in run.given:
                raise SettingsError(
                    f"{o(key)} bounds a {o('control')} law, and none is given: add {o('control')} LAW or drop {o(key)}"
                )


def refuse_converter(run: Run) -> None:
    """``converter`` on a quarter-car run that is not the ideal semi-active car's."""
    if run.get("converter", "passive") != "passive":
        o = run.o
        raise SettingsError(
            f"{o('converter')} sets the ideal semi-active car's converter (a {o('control')} law on a preset without "
            f"an electrical chain, e.g. li2019_car): drop {o('converter')}"
        )


def tire_network_band(run: Run, car, law) -> tuple[float, float] | None:
    """The band [Hz] of ``tire_damping="network[:F_LO:F_HI]"`` (None for ``frozen``); one-line refusals for other
    forms and for the network with a frozen frequency, a constant c_t, a nonlinear damper or a law."""
    o = run.o
    spec = run.get("tire_damping", "frozen")
    if not isinstance(spec, str):
        raise SettingsError(f"{o('tire_damping')} must be frozen or network[:F_LO:F_HI] (Hz), got {spec!r}"[:200])
    kind, *parts = spec.strip().lower().split(":")
    if kind == "frozen" and not parts:
        return None
    if kind != "network" or len(parts) not in (0, 2):
        raise SettingsError(f"{o('tire_damping')} must be frozen or network[:F_LO:F_HI] (Hz), got '{spec[:40]}'")
    if "tire_damping_frequency" in run.given:
        raise SettingsError(f"{o('tire_damping_frequency')} freezes the law: drop it with {o('tire_damping')} network")
    if car.params.c_t != "law":
        raise SettingsError(
            f"{o('tire_damping')} network realises a c_t(f) law, and this preset's c_t is a constant: add "
            f"{o('set')}c_t=law (with c_t_alpha, c_t_beta) or drop {o('tire_damping')}"
        )
    if law is not None or not car.params.damper_is_linear:
        raise SettingsError(
            f"{o('tire_damping')} network runs the linear car only: drop {o('control')} and the nonlinear elements"
        )
    if not parts:
        from regensus.mechanics.tire_law import DEFAULT_BAND_HZ

        return DEFAULT_BAND_HZ
    try:
        lo, hi = float(parts[0]), float(parts[1])
    except ValueError:
        raise SettingsError(
            f"{o('tire_damping')} network:F_LO:F_HI needs two numbers in Hz, got '{spec[:40]}'"
        ) from None
    return lo, hi


def run_law(run: Run):
    """The damping law of ``run``'s ``control`` (:func:`semiactive_law`); a
    :class:`~regensus.mechanics.control_laws.DampingLaw` given as it is carries its own bounds, converter and
    machine, so ``c_min``/``c_max``/``converter``/``machine`` beside it are refused."""
    from regensus.mechanics.control_laws import DampingLaw

    control = run.get("control")
    if isinstance(control, DampingLaw):
        for key in ("c_min", "c_max", "converter", "machine"):
            if key in run.given:
                raise SettingsError(
                    f"{run.o(key)} sets a law given as a string, and the DampingLaw given carries its own (c_min, "
                    f"c_max, bidirectional): drop {run.o(key)}"
                )
        return control
    lo, hi = run.c_bounds
    return semiactive_law(control, lo, hi, run.get("machine"), run.get("converter", "passive"), run.o)


def semiactive_law(control, c_min: float, c_max: float, machine=None, converter: str = "passive", o=None):
    """The :class:`~regensus.mechanics.control_laws.DampingLaw` of ``control`` within ``c_min``/``c_max``
    [N·s/m] (``max-harvest``: ``machine``'s matched damping; ``converter="bidirectional"``: ``c_min`` may be
    negative, the motor driven from the store); the law refuses a ``constant:C`` outside those bounds and an
    ``add:G`` with another ``c_max``."""
    from regensus.mechanics.control_laws import DEFAULT_C_MAX, DampingLaw, parse_law

    o = o or Names(CLI_FLAGS)
    if converter not in CONVERTERS:
        raise SettingsError(f"{o('converter')} must be {' or '.join(CONVERTERS)}, got '{str(converter)[:40]}'")
    if converter == "bidirectional" and c_min >= 0.0:
        raise SettingsError(
            BIDIRECTIONAL_UNREAD
            if o.cli
            else BIDIRECTIONAL_UNREAD.replace("--", "").replace("converter bidirectional", "converter='bidirectional'")
        )
    if isinstance(control, DampingLaw):
        return control
    law = parse_law(control, c_min, c_max, machine, bidirectional=converter == "bidirectional")
    if law.bidirectional and law.law == "constant" and law.gains[0] >= 0.0:
        raise SettingsError(
            f"{o('converter')} bidirectional drives the motor only where the damping is below 0, and "
            f"{law.label or 'constant'} holds c = {law.gains[0]:g} N·s/m: drop {o('converter')} (or give a law whose "
            "damping goes below 0)"
        )
    if law.law == "add" and c_max not in (DEFAULT_C_MAX, law.c_max):
        raise SettingsError(
            f"add:{law.c_max:g} sets the law's c_max itself, but {o('c_max')} {c_max:g} was given: drop "
            f"{o('c_max')} or make it equal to the add gain"
        )
    return law


def refuse_unread_semiactive_parameters(run: Run, law) -> None:
    """A parameter the caller set that the ideal semi-active car does not read: ``c_e`` (the law sets the EMD's
    damping), the linear motor's ``k_e``/``k_f``/``R_int`` but under ``max-harvest`` (whose machine they are)
    and its ``R_load`` always (the law's damping replaces ``k_e k_f/(R_int + R_load)``)."""
    o, names = run.o, list(run.parameters_set)
    if "c_e" in names:
        raise SettingsError(
            f"{o('control')} sets the EM damping c_e by its law: drop {o('set')}c_e=… (or drop {o('control')})"
        )
    motor = [n for n in names if n == "R_load" or (n in ("k_e", "k_f", "R_int") and law.label != "max-harvest")]
    if motor:
        n = motor[0]
        what = (
            "the matched damping of max-harvest reads k_e, k_f and R_int only"
            if law.label
            else ("only max-harvest reads the linear motor (its matched damping k_e k_f / 2 R_int)")
        )
        raise SettingsError(
            f"{o('set')}{n} sets the linear motor's c_e = k_e k_f/(R_int + R_load), and {o('control')} sets the "
            f"damping by its law ({what}): drop {o('set')}{n}"
        )


#: the corner parameters that set a vehicle corner's constant EM damping (c_e, or k_e k_f/(R_int + R_load))
CORNER_DAMPING_STEMS = ("c_e", "k_e", "k_f", "R_int", "R_load")


def refuse_unread_corner_damping(run: Run, by: str) -> None:
    """A per-corner parameter of the constant EM damping (``c_e_f``, ``k_e_r``, …) the caller set on a vehicle
    whose corners take their damping from ``by`` (a law, the chain's control): named in one line, never dropped."""
    o = run.o
    for name in run.parameters_set:
        stem, _, axle = name.rpartition("_")
        if axle in ("f", "r") and stem in CORNER_DAMPING_STEMS:
            raise SettingsError(
                f"{o('set')}{name} sets the corner's constant EM damping c_e (or k_e k_f/(R_int + R_load)), and "
                f"{by} sets every corner's damping: drop {o('set')}{name} (or drop {o('control')})"
            )


# ------------------------------------------------------------------------------------ quarter-car engines
def quarter_car(run: Run):
    """``linear``, ``tire-network``, ``nonlinear`` and ``semi-active``: the quarter car on a road."""
    from regensus.mechanics.time_domain import require_simulation_memory
    from regensus.roads.checks import MAX_FREQUENCY_HZ, check_number

    o, car = run.o, run.system
    law = None
    if run.engine.name == "semi-active":
        law = run_law(run)
    else:
        refuse_converter(run)
    refuse_chain_options(run, law=law is not None)
    road = quarter_car_road(run)
    if law is not None:
        refuse_unread_semiactive_parameters(run, law)
    road.check_bounds()
    tdf = run.get("tire_damping_frequency")
    if tdf is not None:
        check_number(o("tire_damping_frequency").rstrip("="), tdf, lo=0.0, strict=True, unit="Hz", hi=MAX_FREQUENCY_HZ)
        if car.params.c_t != "law":  # the linear car read it silently
            raise SettingsError(
                f"{o('tire_damping_frequency')} freezes a c_t(f) law, and this preset's c_t is a constant: drop it "
                f"(or add {o('set')}c_t=law with c_t_alpha, c_t_beta)"
            )
    fs = run.get("sample_rate_hz", 1000.0)
    if run.table:  # the engine checks its own samples; the table's are checked here, before anything is allocated
        require_simulation_memory(run.duration_s, fs, table=True)
    band = tire_network_band(run, car, law)
    run.refuse_unread()
    x0, info = run.get("x0"), {"duration_s": run.duration_s}
    if band is not None:
        from regensus.mechanics.tire_time import simulate_tire_network

        info["band_hz"] = band
        return simulate_tire_network(car, road, run.duration_s, fs, band_hz=band, x0=x0), info
    if run.engine.name == "linear":
        from regensus.mechanics.time_domain import simulate as simulate_linear

        return simulate_linear(car, road, run.duration_s, fs, x0=x0, tire_damping_frequency=tdf), info
    from regensus.mechanics.nonlinear import simulate_nonlinear  # friction, stops, a law: theory §10.2, §10.9

    r = simulate_nonlinear(
        car, road, run.duration_s, fs, rtol=run.get("rtol"), x0=x0, tire_damping_frequency=tdf, law=law
    )
    info["law"] = law
    return r, info


def quarter_car_road(run: Run):
    """The quarter car's road: a :class:`~regensus.roads.Road`, or its string parsed."""
    from regensus.roads import Road, parse_road

    road = run.road
    if isinstance(road, str):
        return parse_road(road)
    if not isinstance(road, Road):
        raise SettingsError(
            f"road must be a Road (regensus.roads: Sine, ISO8608Road, …, or parse_road('sine:3:0.01')), "
            f"got {type(road).__name__}"
        )
    return road


# --------------------------------------------------------------------------------------------- the chain
def chain(run: Run):
    """``chain-switched`` and ``chain-averaged``: the study-A harvesting chain (theory §3) on a road or the
    dynamometer; a law's damping within ``c_min``/``c_max`` [N·s/m]."""
    from regensus.harvesting.chain import require_linear_car, simulate_harvester
    from regensus.harvesting.references import parse_control

    o, car, given = run.o, run.system, run.given
    drive = given.get("drive")
    control = given.get("control", DEFAULT_DRIVE_CONTROL)
    kind = control_kind(control)
    fidelity = given.get("fidelity", "switched")
    if fidelity not in ("switched", "averaged"):  # named as the caller wrote it (--fidelity, or fidelity=)
        raise SettingsError(f"{o('fidelity')} must be switched or averaged, got {fidelity!r}")
    refuse_converter(run)
    for key in ("c_min", "c_max"):
        if kind in ("constant", "piecewise", "fixed-duty", "reference") and key in given:
            raise SettingsError(
                f"{o(key)} bounds a semi-active law's damping (or max-harvest's), and {kind} sets the reference "
                f"itself: drop {o(key)}"
            )
    if drive is not None and run.road is not None:
        raise SettingsError(
            f"{o('road')} drives the quarter car, and {o('drive')} runs the chain alone on the dynamometer: give one "
            "of them"
        )
    if "sample_rate_hz" in given:
        raise SettingsError(
            f"{o('sample_rate_hz')} sets the linear car's samples, and the harvesting chain steps at its PWM (f_pwm) "
            f"and records its own rows: drop {o('sample_rate_hz')}"
        )
    if "tire_damping" in given or "tire_damping_frequency" in given:
        key = "tire_damping_frequency" if "tire_damping_frequency" in given else "tire_damping"
        raise SettingsError(
            f"{o(key)} sets a c_t(f) law in the time domain, and the harvesting chain takes a constant c_t: drop "
            f"{o(key)} (set c_t, N·s/m)"
        )
    if "substeps" in given and fidelity == "averaged":
        raise SettingsError(
            f"{o('substeps')} sets the switched model's steps per switch state, and {o('fidelity')} averaged has "
            f"none: drop {o('substeps')} (or use {o('fidelity')} switched)"
        )
    if "converter" in given:
        raise SettingsError(
            f"{o('converter')} sets the ideal semi-active car's converter (a law on a preset without an electrical "
            "chain), and the harvesting chain has its own buck-boost: drop " + o("converter")
        )
    harvest = kind == "max-harvest"
    ctl = None
    if isinstance(control, str) and not harvest:
        ctl = parse_control(control)  # a form that cannot be read is named before a missing chain
    el = given.get("electrical")
    if el is None:  # only piecewise, fixed-duty and a drive come here without a chain
        what = o("drive") if drive is not None else f"{o('control')} {str(kind)[:20]}"
        raise SettingsError(
            f"{what} runs the harvesting chain, and preset '{getattr(car, 'label', '')}' has none ([electrical] "
            "table): use li2019_rig, or on this preset a law (constant:C, skyhook:C_SKY, …, max-harvest) for the "
            "ideal semi-active car"
        )
    refuse_unread_chain_settings(run, control, kind, el, fidelity, ctl)
    if car is not None and drive is None:
        require_linear_car(car.params)  # its mechanics are linear: no silent ignoring
    machine = None
    lead = car.params.lead if car is not None else None
    if harvest:  # the matched damping of the chain's PMSM behind its bridge (theory §10.10)
        from regensus.harvesting.references import chain_machine

        machine = chain_machine(el, lead)
        ctl = parse_control(control, machine, run.c_bounds)
    elif is_law(control) and kind != "constant":
        from regensus.harvesting.references import law_control

        if "c_e" in run.parameters_set:
            raise SettingsError(
                f"{o('control')} sets the EM damping by its law through the chain: drop {o('set')}c_e=… (or drop "
                f"{o('control')})"
            )
        ctl = law_control(run_law(run))
    elif ctl is None:
        ctl = control  # a reference object of the API
    run.refuse_unread()
    opts: dict[str, Any] = {"fidelity": fidelity, "progress": run.progress}
    if fidelity == "switched":
        opts["substeps"] = given.get("substeps", 8)
    if drive is not None:
        from regensus.harvesting.drives import parse_drive

        drive = parse_drive(drive) if isinstance(drive, str) else drive
        r = simulate_harvester(None, el, drive, ctl, run.duration_s, lead=lead, **opts)
    else:
        road = quarter_car_road(run)
        road.check_bounds()
        r = simulate_harvester(car, el, road, ctl, run.duration_s, **opts)
    return r, {"machine": machine}


def refuse_unread_chain_settings(run: Run, control, kind, el, fidelity, ctl) -> None:
    """A parameter the chain's run does not read (:func:`~regensus.harvesting.chain.unread_parameter`), and a
    law on the dynamometer (its signals are the car's motion, which the drive has not)."""
    from regensus.harvesting.chain import unread_parameter
    from regensus.parameters.electrical import electrical_names

    elec_names = set(electrical_names())
    mech = [n for n in run.parameters_set if n not in elec_names]
    elec = [n for n in run.parameters_set if n in elec_names]
    drive = run.get("drive")
    why = unread_parameter(mech, elec, el, fidelity, ctl, drive is not None, prefix=run.o("set"))
    if why is not None:
        raise SettingsError(why)
    if drive is not None and is_law(control) and kind not in ("constant", "max-harvest"):
        o = run.o
        raise SettingsError(
            f"{o('control')} {kind} reads the car's motion, and {o('drive')} runs the chain alone on the "
            f"dynamometer: give constant:C or fixed-duty:D there (or run the law on a {o('road')})"
        )


# ------------------------------------------------------------------------------------------- the vehicle
def vehicle_refusals(run: Run, chain_options: bool = True) -> None:
    """The quarter car's options a half or full car does not read (its tires have a constant c_t, it has no
    semi-active converter, and, with ``chain_options``, no chain without a control)."""
    o = run.o
    if chain_options:
        refuse_chain_options(run, law=False)
    if "tire_damping" in run.given or "tire_damping_frequency" in run.given:  # given: at its default too
        raise SettingsError(
            f"{o('tire_damping')} and {o('tire_damping_frequency')} set a quarter car's c_t(f) law: a vehicle "
            "preset's tires have a constant c_t; drop them"
        )
    if "converter" in run.given:
        raise SettingsError(
            f"{o('converter')} sets the ideal semi-active quarter car's converter: drop it on a vehicle"
        )


def vehicle_road(run: Run):
    """The vehicle's road: a string read with ``tracks`` at the front track width (theory §9.2), or a Road."""
    from regensus.roads import Road
    from regensus.roads.parse import parse_vehicle_road
    from regensus.roads.two_track import check_tracks

    tracks = check_tracks(run.get("tracks", "isotropic"))
    road = run.road
    if isinstance(road, str):
        # --tracks is read by iso: roads only (its default passes everywhere)
        road = parse_vehicle_road(road, None if tracks == "isotropic" else tracks, float(run.system.params.w_f))
    elif not isinstance(road, Road):
        raise SettingsError(
            f"road must be a Road (regensus.roads: TwoTrackISORoad, ISO8608Road, Sine, …), got {type(road).__name__}"
        )
    elif "tracks" in run.given:
        raise SettingsError(
            f"{run.o('tracks')} sets the coherence of a road given as a string (iso:CLASS:SPEED): the road given "
            f"is {type(road).__name__}, whose tracks are its own: drop {run.o('tracks')}"
        )
    road.check_bounds()
    return road


def vehicle_linear(run: Run):
    """``vehicle-linear``: the half or full car on a road, ledger per corner (theory §9.3)."""
    from regensus.mechanics.vehicle_time import require_vehicle_samples, simulate_vehicle

    v = run.system
    vehicle_refusals(run)
    road = vehicle_road(run)
    fs = run.get("sample_rate_hz", 1000.0)
    require_vehicle_samples(v, run.duration_s, fs)  # before anything is allocated
    run.refuse_unread()
    # a caller forming the table gets the states and outputs in the run's one pass
    res = simulate_vehicle(v, road, run.duration_s, fs, x0=run.get("x0"), arrays=bool(run.table))
    return res, vehicle_info(v, road)


def vehicle_info(vehicle, road) -> dict[str, Any]:
    """What a vehicle response's summary adds: the road as the vehicle runs it and the wheelbase delay [s]."""
    from regensus.mechanics.vehicle_time import vehicle_road_description, wheelbase_delay

    return {"road": vehicle_road_description(road, vehicle.model), "wheelbase_delay_s": wheelbase_delay(vehicle, road)}


def vehicle_chain_refusal(run: Run) -> SettingsError:
    """The refusal of a dynamometer drive on a half or full car (the drive turns one machine, not a car's)."""
    o = run.o
    return SettingsError(
        f"the dynamometer drive ({o('drive')}) turns the chain alone on a quarter-car preset (li2019_rig): a vehicle "
        f"runs its chains on a road; drop {o('drive')} and give {o('control')} on a vehicle with a chain "
        "(generic_sedan_chain)"
    )


def vehicle_nonlinear(run: Run):
    """``vehicle-nonlinear``: real-damper elements and a law at every corner (theory §9.7)."""
    from regensus.mechanics.vehicle_nonlinear import simulate_vehicle_nonlinear

    v, law = run.system, None
    if "control" in run.given:
        from regensus.mechanics.control_laws import HARVEST_LAW

        if control_kind(run.get("control")) == HARVEST_LAW and "machine" not in run.given:
            raise SettingsError(  # the quarter car's advice (--set k_e=… R_int=…) names no vehicle parameter
                f"{HARVEST_LAW} needs a machine's matched damping, and the ideal EMD at a half or full car's corners "
                f"has no machine: run {HARVEST_LAW} with the chain at every corner (generic_sedan_chain), or give a "
                "law with its gains (constant:C, skyhook:C_SKY, …)"
            )
        law = run_law(run)
        refuse_chain_options(run, law=True)
        refuse_unread_corner_damping(run, f"{run.o('control')}'s law")
    vehicle_refusals(run, chain_options=law is None)
    road = vehicle_road(run)
    fs = run.get("sample_rate_hz", 1000.0)
    run.refuse_unread()
    r = simulate_vehicle_nonlinear(v, road, run.duration_s, fs, law=law)
    return r, {**vehicle_info(v, road), "law": law}


def vehicle_chain(run: Run):
    """``vehicle-chain``: the averaged chain at every corner (theory §3.6)."""
    from regensus.harvesting.corners_chain import simulate_vehicle_chain

    if "drive" in run.given:
        raise vehicle_chain_refusal(run)
    o = run.o
    if run.get("fidelity", "averaged") != "averaged":
        raise SettingsError(f"the chain at every corner is the averaged one: drop {o('fidelity')} (or give averaged)")
    vehicle_refusals(run, chain_options=False)
    for key, forms in (("store", CHAIN_STORES),):  # named as the caller wrote it
        value = run.get(key)
        if value is not None and not (isinstance(value, str) and value in forms):
            raise SettingsError(f"{o(key)} must be {' or '.join(forms)}, got {value!r}")
    control = run.get("control")
    if isinstance(control, str) and getattr(run.system, "electrical", None) is None and "electrical" not in run.given:
        from regensus.harvesting.references import parse_control

        parse_control(control, None)  # an unreadable control (skyhok:2500) is named before the missing chain
    if "control" in run.given:
        refuse_unread_corner_damping(run, f"the chain's {run.o('control')}")
    from regensus.harvesting.chain import CHAIN_UNREAD_CAR

    for name in run.parameters_set:  # the c_t(f) law's coefficients, as the quarter car's chain refuses them
        stem, _, axle = name.rpartition("_")
        if axle in ("f", "r") and stem in ("c_t_alpha", "c_t_beta"):
            raise SettingsError(
                f"{o('set')}{name} is not read by the chain at every corner: it is {CHAIN_UNREAD_CAR[stem]}"
            )
    road = vehicle_road(run)
    run.refuse_unread()
    v = run.system
    r = simulate_vehicle_chain(
        v,
        road,
        run.duration_s,
        control=run.get("control"),
        electrical=run.get("electrical"),
        store=run.get("store", "corner"),
    )
    return r, vehicle_info(v, road)


RUNNERS.update(
    {
        "linear": quarter_car,
        "tire-network": quarter_car,
        "nonlinear": quarter_car,
        "semi-active": quarter_car,
        "chain-switched": chain,
        "chain-averaged": chain,
        "vehicle-linear": vehicle_linear,
        "vehicle-nonlinear": vehicle_nonlinear,
        "vehicle-chain": vehicle_chain,
    }
)
assert set(RUNNERS) == set(ENGINES)
