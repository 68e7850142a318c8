"""``regensus simulate``: the linear quarter car on a road, the harvesting chain (``--control``/``--drive``), or the
ideal semi-active car (``--control`` with a law on a preset without an electrical chain, theory §10.9)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Optional

import typer

if TYPE_CHECKING:
    from regensus.mechanics.time_domain import SimulationResult

from regensus.cli.common import (
    JsonOpt,
    ModelOpt,
    PresetOpt,
    SetOpt,
    emit,
    is_vehicle,
    model,
    option_given,
    overrides,
    refuse_vehicle_options,
    vehicle,
)


def simulate(
    ctx: typer.Context,
    road: str = typer.Option(
        "iso:C:16.667:1",
        "--road",
        "-r",
        help="sine:F:A | iso:CLASS:SPEED[:SEED] | chirp:A:F0:F1:T | bump:H:L:SPEED | pothole:D:L:SPEED | csv:PATH:SPEED | stepped; "
        "vehicle presets also crg:PATH:SPEED (an OpenCRG file, the optional extra regensus[crg])",
    ),
    duration: float = typer.Option(10.0, "--duration", "-t", help="simulated time [s]"),
    sample_rate: float = typer.Option(
        1000.0, "--sample-rate", help="samples per second [Hz] (linear model; the chain steps at its PWM)"
    ),
    tire_damping_frequency: Optional[float] = typer.Option(
        None,
        "--tire-damping-frequency",
        help="freeze a c_t(f) law at this frequency [Hz] (default: the sine's frequency, else the wheel-hop mode)",
    ),
    tire_damping: str = typer.Option(
        "frozen",
        "--tire-damping",
        help="a c_t(f) law in the time domain: frozen (at --tire-damping-frequency) | network[:F_LO:F_HI] (a passive "
        "dashpot + Maxwell network fitted to the law over F_LO–F_HI [Hz], default 0.5–30; linear damper only)",
    ),
    control: Optional[str] = typer.Option(
        None,
        "--control",
        help="control [N·s/m]: constant:C | piecewise:0:C0,T1:C1 | fixed-duty:D | skyhook:C_SKY | groundhook:C_GND | "
        "hybrid:C_SKY:C_GND | add:C_MAX | max-harvest (the machine's matched damping c_sc/2). A preset with an electrical chain runs the harvesting chain; one without "
        "(li2019_car) runs the ideal semi-active car with the EMD's damping set by the law (constant:C or a law)",
    ),
    c_min: float = typer.Option(
        0.0, "--c-min", help="least damping a --control law may give [N·s/m] (passive hardware: >= 0)"
    ),
    c_max: Optional[float] = typer.Option(
        None, "--c-max", help="largest damping a --control law may give [N·s/m] (default 10000, as study laws)"
    ),
    converter: str = typer.Option(
        "passive",
        "--converter",
        help="the ideal semi-active car's converter: passive (only brakes, c >= 0) | bidirectional (may drive the "
        "motor from the store: --c-min down to -c_max)",
    ),
    drive: Optional[str] = typer.Option(
        None, "--drive", help="dynamometer drive instead of the road: constant-speed:RAD_S (chain alone)"
    ),
    fidelity: Optional[str] = typer.Option(
        None, "--fidelity", help="harvesting chain: switched | averaged  [default: switched]"
    ),
    substeps: Optional[int] = typer.Option(
        None,
        "--substeps",
        help="harvesting chain, switched: least midpoint steps per switch state (raised automatically for the "
        "circuit's fastest mode; raise it when a run is refused for its step)  [default: 8]",
    ),
    preset: str = PresetOpt,
    set_: Optional[list[str]] = SetOpt,
    model_name: str = ModelOpt,
    tracks: str = typer.Option(
        "isotropic",
        "--tracks",
        help="vehicle presets on an iso: road: left/right track coherence, isotropic | identical | independent",
    ),
    output: Optional[Path] = typer.Option(
        None, "--output", "-o", help="folder for the time series (simulation.parquet or harvest.parquet) and figures"
    ),
    fmt: str = typer.Option(
        "parquet",
        "--format",
        help="file format of the time series written with --output: parquet (default: smaller, exact float64) or csv",
    ),
    as_json: bool = JsonOpt,
):
    """Time-domain simulation on a road (exact discretisation) with its energy balance."""
    from regensus.mechanics.control_laws import DEFAULT_C_MAX
    from regensus.mechanics.time_domain import require_simulation_memory
    from regensus.mechanics.time_domain import simulate as simulate_linear
    from regensus.roads import parse_road
    from regensus.roads.checks import MAX_FREQUENCY_HZ, check_number

    c_max = DEFAULT_C_MAX if c_max is None else c_max  # the one default of the laws' c_max (study laws too)
    check_format(fmt)
    if output is None and option_given(ctx, "fmt"):  # every run: the vehicle's, the chain's, the linear car's
        from regensus.errors import SettingsError

        raise SettingsError("--format sets the file format of --output's time series: add --output DIR or drop it")
    refuse_vehicle_options(preset, model=(model_name, "full"), tracks=(tracks, "isotropic"))
    if is_vehicle(preset):
        if control is not None or drive is not None:
            from regensus.errors import SettingsError

            raise SettingsError(
                "the harvesting chain (--control/--drive) runs on a quarter-car preset (li2019_rig, li2019_car): "
                "a vehicle preset simulates its mechanics with the energy ledger per corner"
            )
        refuse_chain_options(fidelity, substeps, c_min, c_max, law=False)
        if tire_damping != "frozen" or tire_damping_frequency is not None:
            from regensus.errors import SettingsError

            raise SettingsError(
                "--tire-damping and --tire-damping-frequency set a quarter car's c_t(f) law: a vehicle preset's tires "
                "have a constant c_t; drop them"
            )
        if converter != "passive":
            from regensus.errors import SettingsError

            raise SettingsError("--converter sets the ideal semi-active quarter car's converter: drop it on a vehicle")
        return simulate_vehicle_cli(preset, set_, model_name, road, tracks, duration, sample_rate, output, as_json, fmt)
    law = None
    semiactive = control is not None and drive is None and semiactive_form(control) and not has_chain(preset)
    if converter != "passive" and not semiactive:
        from regensus.errors import SettingsError

        raise SettingsError(
            "--converter sets the ideal semi-active car's converter (a --control law on a preset without an "
            "electrical chain, e.g. li2019_car): drop --converter"
        )
    if semiactive:
        assert control is not None
        law = semiactive_law(control, c_min, c_max, semiactive_machine(control, preset, set_), converter)
    elif control is not None or drive is not None:
        refuse_unread_chain_options(
            ctx, drive, control, tire_damping, tire_damping_frequency, fidelity, substeps, output, (c_min, c_max)
        )
        return simulate_chain(
            preset,
            set_,
            road,
            drive,
            control if control is not None else "constant:1000",
            fidelity if fidelity is not None else "switched",
            duration,
            output,
            as_json,
            fmt,
            8 if substeps is None else substeps,
            (c_min, c_max),
        )
    refuse_chain_options(fidelity, substeps, c_min, c_max, law=law is not None)
    car, road_in = model(preset, set_), parse_road(road)
    if law is not None:
        refuse_unread_semiactive_options(ctx, law, set_, car, tire_damping_frequency, output)
    road_in.check_bounds()
    if tire_damping_frequency is not None:
        check_number(
            "--tire-damping-frequency", tire_damping_frequency, lo=0.0, strict=True, unit="Hz", hi=MAX_FREQUENCY_HZ
        )
    if tire_damping_frequency is not None and car.params.c_t != "law":  # the linear car read it silently
        from regensus.errors import SettingsError

        raise SettingsError(
            "--tire-damping-frequency freezes a c_t(f) law, and this preset's c_t is a constant: drop it (or add "
            "--set c_t=law with c_t_alpha, c_t_beta)"
        )
    require_simulation_memory(duration, sample_rate, table=output is not None)  # before anything is allocated
    if output is not None:
        from regensus.files import check_output_folder

        output = check_output_folder(output, "--output")  # created when written
    band = tire_network_band(tire_damping, tire_damping_frequency, car, law)
    r: SimulationResult
    if band is not None:
        from regensus.mechanics.tire_time import simulate_tire_network

        r = simulate_tire_network(car, road_in, duration, sample_rate, band_hz=band)
    elif car.params.damper_is_linear and law is None:
        r = simulate_linear(car, road_in, duration, sample_rate, tire_damping_frequency=tire_damping_frequency)
    else:  # friction, an asymmetric or blow-off damper, stops, a law: the compiled integrator (theory §10.2, §10.9)
        from regensus.mechanics.nonlinear import simulate_nonlinear

        r = simulate_nonlinear(
            car, road_in, duration, sample_rate, tire_damping_frequency=tire_damping_frequency, law=law
        )
    data = {
        "road": r.road,
        "duration_s": duration,
        "samples": int(r.time_s.size),
        "body_acceleration_rms": r.rms("body_acceleration"),
        "tire_deflection_rms": r.rms("tire_deflection"),
        "suspension_stroke_rms": r.rms("suspension_stroke"),
        "tire_load_rms": r.rms("tire_load"),
        "power_motor_mean_w": r.mean_power_motor_w,
        "c_t_used_ns_per_m": r.c_t,
        "energy": r.energy.to_dict(),
        "energy_residual_j": r.energy.residual_j,
        "body_acceleration_wk_rms": comfort_wk(r.time_s, r["body_acceleration"]),
    }
    title = f"{preset}: {r.road}"
    if band is not None:
        from regensus.mechanics.tire_time import TireNetworkSimulationResult

        assert isinstance(r, TireNetworkSimulationResult) and r.fit is not None
        fit = r.fit
        data["c_t_used_ns_per_m"] = None  # no single c_t: the network (tire_network) realises the law over its band
        data["tire_network"] = {
            "band_hz": list(band),
            "n_branches": fit.n_branches,
            "max_relative_error": fit.max_relative_error,
            "c0_ns_m": fit.c0,
            "k_t_parallel_n_m": r.k_t_parallel,
        }
    if law is not None:
        from regensus.mechanics.nonlinear import NonlinearSimulationResult

        assert isinstance(r, NonlinearSimulationResult)
        data = {"preset": preset, "model": "semi-active quarter car (ideal EMD)", **data}
        data.update({k: json_number(v) for k, v in r.semiactive_summary().items()})
        data.update({"integrator_steps": r.steps, "rejected_steps": r.rejected_steps})
        if law.label:  # max-harvest: its machine and the machine's electrical output (theory §10.10)
            from regensus.studies.law_study import machine_summary

            data.update(machine_summary(r, semiactive_machine(str(control), preset, set_)))
        title = f"{preset}, {law.describe()}: {r.road}"
    if output is not None:
        from regensus.plotting import new_figure, save_figure

        data.update(write_timeseries(r.to_dataframe(), output / "simulation", fmt))
        fig, ax = new_figure(3, 1, figsize=(9, 6), sharex=True)
        r.plot(axes=ax[:, 0])
        data.update(save_figure(fig, output / "simulation"))
    emit(as_json, data, title)


#: the --control forms the semi-active car runs (a preset without an electrical chain)
SEMIACTIVE_FORMS = ("constant", "skyhook", "groundhook", "hybrid", "add", "max-harvest")


def semiactive_form(control: str) -> bool:
    """Whether ``--control`` names a damping law (or ``constant:C``), which the semi-active car can run."""
    return control.strip().partition(":")[0].strip().lower() in SEMIACTIVE_FORMS


def has_chain(preset: str) -> bool:
    """Whether ``preset`` has an electrical chain (an ``[electrical]`` table)."""
    from regensus.parameters.presets import load_preset

    return load_preset(preset).electrical is not None


def refuse_chain_options(fidelity, substeps, c_min: float, c_max: float, law: bool) -> None:
    """:class:`SettingsError` for an option of the harvesting chain given to a run without the chain (no silent
    ignoring): ``--fidelity``/``--substeps`` given at all, and ``--c-min``/``--c-max`` without a law."""
    from regensus.errors import SettingsError
    from regensus.mechanics.control_laws import DEFAULT_C_MAX

    if fidelity is not None or substeps is not None:
        opt = "--fidelity" if fidelity is not None else "--substeps"
        what = "the ideal semi-active car (a law on a preset without an electrical chain)" if law else "this run"
        raise SettingsError(
            f"{opt} sets the harvesting chain, which {what} does not use (no --control/--drive on a preset with an "
            f"electrical chain): drop {opt}"
        )
    if not law and (c_min != 0.0 or c_max != DEFAULT_C_MAX):
        opt = "--c-min" if c_min != 0.0 else "--c-max"
        raise SettingsError(f"{opt} bounds a --control law, and none is given: add --control LAW or drop {opt}")


def refuse_unread_chain_options(
    ctx, drive, control, tire_damping, tire_damping_frequency, fidelity, substeps, output, bounds
) -> None:
    """:class:`SettingsError` in one line for an option the harvesting chain's run (``--control``/``--drive`` on a
    preset with an electrical chain) does not read, given or away from its default: ``--road`` beside ``--drive``,
    ``--sample-rate`` (the chain steps at its PWM and records its own rows), ``--tire-damping``/
    ``--tire-damping-frequency`` (a constant c_t), ``--substeps`` at averaged fidelity, ``--format`` without
    ``--output``, and ``--c-min``/``--c-max`` beside ``constant``, ``piecewise`` or ``fixed-duty`` (they set the
    reference themselves)."""
    from regensus.errors import SettingsError
    from regensus.mechanics.control_laws import DEFAULT_C_MAX

    kind = (control or "constant").strip().partition(":")[0].strip().lower()
    for opt, name, default in (("--c-min", "c_min", 0.0), ("--c-max", "c_max", DEFAULT_C_MAX)):
        value = bounds[0] if name == "c_min" else bounds[1]
        if kind in ("constant", "piecewise", "fixed-duty") and (option_given(ctx, name) or value != default):
            raise SettingsError(
                f"{opt} bounds a semi-active law's damping (or max-harvest's), and {kind} sets the reference itself: "
                f"drop {opt}"
            )

    if drive is not None and option_given(ctx, "road"):
        raise SettingsError(
            "--road drives the quarter car, and --drive runs the chain alone on the dynamometer: give one of them"
        )
    if option_given(ctx, "sample_rate"):
        raise SettingsError(
            "--sample-rate sets the linear car's samples, and the harvesting chain steps at its PWM (f_pwm) and "
            "records its own rows: drop --sample-rate"
        )
    if option_given(ctx, "tire_damping") or tire_damping != "frozen" or tire_damping_frequency is not None:
        opt = "--tire-damping-frequency" if tire_damping_frequency is not None else "--tire-damping"
        raise SettingsError(
            f"{opt} sets a c_t(f) law in the time domain, and the harvesting chain takes a constant c_t: drop {opt} "
            "(set c_t, N·s/m)"
        )
    if substeps is not None and fidelity == "averaged":
        raise SettingsError(
            "--substeps sets the switched model's steps per switch state, and --fidelity averaged has none: drop "
            "--substeps (or use --fidelity switched)"
        )
    if option_given(ctx, "converter"):
        raise SettingsError(
            "--converter sets the ideal semi-active car's converter (a law on a preset without an electrical chain), "
            "and the harvesting chain has its own buck-boost: drop --converter"
        )


def refuse_unread_semiactive_options(ctx, law, sets, car, tire_damping_frequency, output) -> None:
    """:class:`SettingsError` in one line for an option the ideal semi-active car's run does not read: ``--set c_e``
    (the law sets the EMD's damping), the linear motor's ``k_e``/``k_f``/``R_int`` but under ``max-harvest`` (whose
    machine they are) and its ``R_load`` always (the law's damping replaces ``k_e k_f/(R_int + R_load)``).
    (``--tire-damping-frequency`` with a constant c_t and ``--format`` without ``--output`` are refused for every
    run by :func:`simulate`.)"""
    from regensus.errors import SettingsError

    names = [a.split("=")[0].strip() for a in sets or []]
    if "c_e" in names:
        raise SettingsError("--control sets the EM damping c_e by its law: drop --set c_e=… (or drop --control)")
    motor = [n for n in names if n == "R_load" or (n in ("k_e", "k_f", "R_int") and law.label != "max-harvest")]
    if motor:
        n = motor[0]
        what = (
            "the matched damping of max-harvest reads k_e, k_f and R_int only"
            if law.label
            else ("only max-harvest reads the linear motor (its matched damping k_e k_f / 2 R_int)")
        )
        raise SettingsError(
            f"--set {n} sets the linear motor's c_e = k_e k_f/(R_int + R_load), and --control sets the damping by its "
            f"law ({what}): drop --set {n}"
        )


def semiactive_machine(control: str, preset: str, sets):
    """The EMD's :class:`~regensus.mechanics.control_laws.Machine` for ``--control max-harvest`` (None for other
    forms, and for a preset whose EMD has no winding resistance: the law then refuses)."""
    from regensus.mechanics.control_laws import HARVEST_LAW, preset_machine

    if control.strip().partition(":")[0].strip().lower() != HARVEST_LAW:
        return None
    return preset_machine(preset, model(preset, sets).params)


def semiactive_law(control: str, c_min: float, c_max: float, machine=None, converter: str = "passive"):
    """The :class:`~regensus.mechanics.control_laws.DampingLaw` of ``--control`` within ``--c-min``/``--c-max``
    [N·s/m] (``max-harvest``: ``machine``'s matched damping; ``--converter bidirectional``: ``c_min`` may be
    negative, the motor driven from the store); the law refuses a ``constant:C`` outside those bounds and an
    ``add:G`` with another ``--c-max``."""
    from regensus.errors import SettingsError
    from regensus.mechanics.control_laws import DEFAULT_C_MAX, parse_law

    if converter not in CONVERTERS:
        raise SettingsError(f"--converter must be {' or '.join(CONVERTERS)}, got '{str(converter)[:40]}'")
    if converter == "bidirectional" and c_min >= 0.0:
        raise SettingsError(BIDIRECTIONAL_UNREAD)
    law = parse_law(control, c_min, c_max, machine, bidirectional=converter == "bidirectional")
    if law.bidirectional and law.law == "constant" and law.gains[0] >= 0.0:
        raise SettingsError(
            f"--converter bidirectional drives the motor only where the damping is below 0, and {law.label or 'constant'}"
            f" holds c = {law.gains[0]:g} N·s/m: drop --converter (or give a law whose damping goes below 0)"
        )
    if law.law == "add" and c_max not in (DEFAULT_C_MAX, law.c_max):
        raise SettingsError(
            f"add:{law.c_max:g} sets the law's c_max itself, but --c-max {c_max:g} was given: drop --c-max or make "
            "it equal to the add gain"
        )
    return law


#: the ideal semi-active car's converters (``--converter``): one that only brakes, or one that can drive the motor
CONVERTERS = ("passive", "bidirectional")
#: the refusal of ``--converter bidirectional`` with ``--c-min >= 0``: the law's damping is then never negative,
#: so the converter never drives the motor and the run is the passive one
BIDIRECTIONAL_UNREAD = (
    "--converter bidirectional drives the motor only where a law's damping is below 0, and --c-min >= 0 never lets "
    "it: give --c-min < 0 (down to -c_max), or drop --converter"
)


def json_number(v):
    """``v`` as a plain Python float when it is a numpy number (bools and strings as they are)."""
    import numpy as np

    return float(v) if isinstance(v, np.floating) else v


def comfort_wk(time_s, acceleration) -> float | None:
    """ISO 2631-1 Wk-weighted RMS [m/s²] of a body acceleration record (theory §9.4); None below the
    weighting's least sample rate (200 Hz), where the digital filter would fold its band."""
    from regensus.analysis.comfort import MIN_SAMPLE_RATE_HZ, weighted_rms

    if (time_s.size - 1) / (time_s[-1] - time_s[0]) < MIN_SAMPLE_RATE_HZ:
        return None
    return float(weighted_rms(time_s, acceleration, "Wk"))


def simulate_vehicle_cli(preset, sets, model_name, road, tracks, duration, sample_rate, output, as_json, fmt):
    """``simulate --preset <vehicle>``: the half or full car on a road, ledger per corner (theory §9.3)."""
    from regensus.files import check_output_folder
    from regensus.mechanics.vehicle_time import (
        require_vehicle_samples,
        simulate_vehicle,
        vehicle_road_description,
        wheelbase_delay,
    )
    from regensus.roads.parse import parse_vehicle_road
    from regensus.roads.two_track import check_tracks

    v = vehicle(preset, sets, model_name)
    tracks = check_tracks(tracks)
    # one description of both tracks, the rear axle delayed by the wheelbase (theory §9.2); --tracks is read
    # by iso: roads only (its default passes everywhere)
    road_in = parse_vehicle_road(road, None if tracks == "isotropic" else tracks, float(v.params.w_f))
    road_in.check_bounds()
    require_vehicle_samples(v, duration, sample_rate)  # before anything is allocated
    if output is not None:
        output = check_output_folder(output, "--output")  # created when written
    r = simulate_vehicle(v, road_in, duration, sample_rate)
    data = {
        "preset": preset,
        "model": v.model,
        "road": vehicle_road_description(road_in, v.model),
        "wheelbase_delay_s": wheelbase_delay(v, road_in),
        **r.summary(),
        "body_acceleration_wk_rms": comfort_wk(r.time_s, r["heave_acceleration"]),
    }
    if output is not None:
        data.update(write_timeseries(r.to_dataframe(), output / "simulation", fmt))
    emit(as_json, data, f"{preset} ({v.model} car): {vehicle_road_description(road_in, v.model)}")


def tire_network_band(spec: str, frequency, car, law) -> tuple[float, float] | None:
    """The band [Hz] of ``--tire-damping network[:F_LO:F_HI]`` (None for ``frozen``); one-line refusals for other
    forms and for the network with a frozen frequency, a constant c_t, a nonlinear damper or a law."""
    from regensus.errors import SettingsError

    kind, *parts = spec.strip().lower().split(":")
    if kind == "frozen" and not parts:
        return None
    if kind != "network" or len(parts) not in (0, 2):
        raise SettingsError(f"--tire-damping must be frozen or network[:F_LO:F_HI] (Hz), got '{spec[:40]}'")
    if frequency is not None:
        raise SettingsError("--tire-damping-frequency freezes the law: drop it with --tire-damping network")
    if car.params.c_t != "law":
        raise SettingsError(
            "--tire-damping network realises a c_t(f) law, and this preset's c_t is a constant: add --set c_t=law "
            "(with c_t_alpha, c_t_beta) or drop --tire-damping"
        )
    if law is not None or not car.params.damper_is_linear:
        raise SettingsError(
            "--tire-damping network runs the linear car only: drop --control and the nonlinear elements"
        )
    if not parts:
        from regensus.mechanics.tire_law import DEFAULT_BAND_HZ

        return DEFAULT_BAND_HZ
    try:
        lo, hi = float(parts[0]), float(parts[1])
    except ValueError:
        raise SettingsError(f"--tire-damping network:F_LO:F_HI needs two numbers in Hz, got '{spec[:40]}'") from None
    return lo, hi


#: file formats of ``simulate --output``'s time series (``--format``)
FORMATS = ("parquet", "csv")


def check_format(fmt: str) -> None:
    """:class:`SettingsError` for a ``--format`` that is not one of :data:`FORMATS`."""
    if fmt not in FORMATS:
        from regensus.errors import SettingsError

        raise SettingsError(f"--format must be parquet or csv, got '{fmt[:40]}'")


def write_timeseries(df, stem: Path, fmt: str) -> dict:
    """Write the time series ``df`` as ``stem.parquet`` (or ``stem.csv`` for ``fmt == "csv"``), removing the
    other format's file of the same stem (a previous run's series, which would contradict this one); returns the
    JSON keys: ``timeseries`` (the path written), ``format``, and ``csv`` (the CSV path, or None for Parquet)."""
    from regensus.files import output_folder

    path = output_folder(stem.parent, "--output") / stem.with_suffix(f".{fmt}").name  # created now, when written
    if fmt == "csv":
        df.to_csv(path, index=False)
    else:  # noisy float64 signals: byte-stream split + zstd, no dictionary (3.4x smaller than CSV, 50x faster)
        df.to_parquet(path, index=False, compression="zstd", use_dictionary=False, use_byte_stream_split=True)
    # a run with --format csv after one without left simulation.parquet of the earlier run beside the new CSV
    path.with_suffix(".parquet" if fmt == "csv" else ".csv").unlink(missing_ok=True)
    return {"csv": str(path) if fmt == "csv" else None, "timeseries": str(path), "format": fmt}


def refuse_unread_chain_settings(control, drive, mech, elec, el, fidelity, ctl) -> None:
    """:class:`SettingsError` in one line for a setting the chain's run does not read: a ``--set`` name
    (:func:`~regensus.harvesting.chain.unread_parameter`) and a law on the dynamometer (its signals are the car's
    motion, which ``--drive`` has not)."""
    from regensus.errors import SettingsError
    from regensus.harvesting.chain import unread_parameter

    why = unread_parameter(mech, elec, el, fidelity, ctl, drive is not None)
    if why is not None:
        raise SettingsError(why)
    kind = control.strip().partition(":")[0].strip().lower()
    if drive is not None and semiactive_form(control) and kind not in ("constant", "max-harvest"):
        raise SettingsError(
            f"--control {kind} reads the car's motion, and --drive runs the chain alone on the dynamometer: give "
            "constant:C or fixed-duty:D there (or run the law on a --road)"
        )


def simulate_chain(
    preset,
    sets,
    road,
    drive,
    control,
    fidelity,
    duration,
    output,
    as_json,
    fmt="parquet",
    substeps=8,
    bounds=(0.0, 1e4),
):
    """``simulate --control/--drive``: the study-A harvesting chain (theory §3); a law's damping within
    ``bounds`` = (``--c-min``, ``--c-max``) [N·s/m]."""
    from regensus.files import check_output_folder
    from regensus.harvesting.chain import require_linear_car, simulate_harvester
    from regensus.harvesting.drives import parse_drive
    from regensus.harvesting.references import parse_control
    from regensus.mechanics.quarter_car import QuarterCar
    from regensus.parameters.presets import electrical_parameters
    from regensus.roads import parse_road

    mech, elec = overrides(sets)
    car = QuarterCar.from_preset(preset, **mech)
    harvest = control.strip().partition(":")[0].strip().lower() == "max-harvest"
    if not harvest:
        ctl = parse_control(control)  # a form that cannot be read is named before a missing chain
    if not has_chain(preset):  # only piecewise, fixed-duty and --drive come here without a chain
        from regensus.errors import SettingsError

        what = "--drive" if drive is not None else f"--control {control.strip().partition(':')[0].strip()[:20]}"
        raise SettingsError(
            f"{what} runs the harvesting chain, and preset '{preset}' has none ([electrical] table): use li2019_rig, "
            "or on this preset a law (constant:C, skyhook:C_SKY, …, max-harvest) for the ideal semi-active car"
        )
    el = electrical_parameters(preset, elec)
    refuse_unread_chain_settings(control, drive, mech, elec, el, fidelity, None if harvest else ctl)
    require_linear_car(car.params)  # its mechanics are linear: no silent ignoring
    if harvest:  # the matched damping of the chain's PMSM behind its bridge (theory §10.10)
        from regensus.harvesting.references import chain_machine

        machine = chain_machine(el, car.params.lead)
        ctl = parse_control(control, machine, bounds)
    elif semiactive_form(control) and control.strip().partition(":")[0].strip().lower() != "constant":
        from regensus.errors import SettingsError
        from regensus.harvesting.references import law_control

        if "c_e" in mech:
            raise SettingsError(
                "--control sets the EM damping by its law through the chain: drop --set c_e=… (or drop --control)"
            )
        ctl = law_control(semiactive_law(control, *bounds))
    if output is not None:  # before the run: a folder that cannot be written is refused at once
        output = check_output_folder(output, "--output")  # created when written
    opts = {"fidelity": fidelity, "progress": not as_json}
    if fidelity == "switched":
        opts["substeps"] = substeps
    if drive is not None:
        r = simulate_harvester(None, el, parse_drive(drive), ctl, duration, lead=car.params.lead, **opts)
    else:
        road_in = parse_road(road)
        road_in.check_bounds()
        r = simulate_harvester(car, el, road_in, ctl, duration, **opts)
    data = {"preset": preset, "description": r.description, **r.summary()}
    if harvest:
        data.update(
            {"machine": machine.source, "c_short_circuit_ns_m": machine.c_sc, "c_matched_ns_m": machine.c_match}
        )
    if output is not None:
        from regensus.plotting import new_figure, plot_harvest, save_figure

        data.update(write_timeseries(r.to_dataframe(), output / "harvest", fmt))
        fig, ax = new_figure(4, 1, figsize=(9, 8), sharex=True)

        plot_harvest(r, axes=ax[:, 0])
        data.update(save_figure(fig, output / "harvest"))
    emit(as_json, data, f"{preset}: harvesting chain ({fidelity})")
