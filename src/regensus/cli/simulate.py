"""``regensus simulate``: parse the options, build the system from ``--preset``/``--set``, call
:func:`regensus.simulation.simulate` (which infers the engine: the linear quarter car, the tire network, the
nonlinear or ideal semi-active car, the harvesting chain, the half or full car) and print its summary."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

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
    store: Optional[str] = typer.Option(
        None,
        "--store",
        help="the chain at every corner (a vehicle chain preset with --control and --fidelity averaged): one battery per corner "
        "(corner, the default) or one the corners share (shared)",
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
    """Time-domain simulation on a road (exact discretisation) with its energy balance.

    The engine is inferred by :func:`regensus.simulation.simulate` from the preset and the options; this command
    only parses them, builds the system from ``--preset``/``--set`` and prints the response's summary."""
    from regensus.simulation import CLI_FLAGS
    from regensus.simulation import simulate as run_simulation

    check_format(fmt)
    if output is None and option_given(ctx, "fmt"):  # every run: the vehicle's, the chain's, the linear car's
        from regensus.errors import SettingsError

        raise SettingsError("--format sets the file format of --output's time series: add --output DIR or drop it")
    refuse_vehicle_options(preset, model=(model_name, "full"), tracks=(tracks, "isotropic"))
    defaults = {"sample_rate": 1000.0, "tire_damping": "frozen", "c_min": 0.0, "c_max": None, "converter": "passive"}

    def given(name, value):  # an option is given when typed (at its default too) or away from its default
        return value if option_given(ctx, name) or value != defaults.get(name) else None

    chain = control is not None or drive is not None
    system, electrical, machine, names = system_of(preset, set_, model_name, chain, control)
    if output is not None:  # before the run: a folder that cannot be written is refused at once
        from regensus.files import check_output_folder

        output = check_output_folder(output, "--output")  # created when written
    r = run_simulation(
        system,
        None if drive is not None and not option_given(ctx, "road") else road,
        duration,
        given("sample_rate", sample_rate),
        tire_damping_frequency=tire_damping_frequency,
        control=control,
        fidelity=fidelity,
        tire_damping=given("tire_damping", tire_damping),
        tracks=tracks if is_vehicle(preset) else None,
        electrical=electrical,
        drive=drive,
        c_min=given("c_min", c_min),
        c_max=given("c_max", c_max),
        converter=given("converter", converter),
        substeps=substeps,
        store=store,
        machine=machine,
        parameters_set=names,
        output_table=output is not None,
        progress=not as_json,
        flags=CLI_FLAGS,
    )
    data = r.summary()
    law = r.info.get("law")
    if law is not None and law.label:  # max-harvest: its machine and the machine's electrical output (§10.10)
        from regensus.studies.law_study import machine_summary

        data.update(machine_summary(r.result, machine))
    if output is not None:
        from regensus.plotting import save_figure

        data.update(write_timeseries(r.to_dataframe(), output / r.stem, fmt))
        fig = r.figure()
        if fig is not None:
            data.update(save_figure(fig, output / r.stem))
    emit(as_json, data, r.title)


def system_of(preset: str, sets, model_name: str, chain: bool, control):
    """``(system, electrical, machine, names set)`` of ``--preset``/``--set``: the half or full car, or the
    quarter car with its ``[electrical]`` chain when the run drives it (``--control``/``--drive``), and for
    ``--control max-harvest`` without a chain the EMD's machine (theory §10.10)."""
    from regensus.parameters.overrides import parse_assignment

    if is_vehicle(preset):
        from regensus.parameters.electrical import electrical_names
        from regensus.parameters.vehicle import vehicle_parameter_names

        names = [parse_assignment(s, vehicle_parameter_names() + electrical_names())[0] for s in sets or []]
        return vehicle(preset, sets, model_name, chain=control is not None), None, None, names
    names = [parse_assignment(s)[0] for s in sets or []]
    if chain and has_chain(preset):
        from regensus.mechanics.quarter_car import QuarterCar
        from regensus.parameters.presets import electrical_parameters

        mech, elec = overrides(sets)
        return QuarterCar.from_preset(preset, **mech), electrical_parameters(preset, elec), None, names
    if chain and not semiactive_form(str(control)):  # piecewise, fixed-duty or a drive: the chain, which is refused
        from regensus.mechanics.quarter_car import QuarterCar

        mech, _ = overrides(sets)
        return QuarterCar.from_preset(preset, **mech), None, None, names
    car = model(preset, sets)
    machine = None
    if control is not None and control.strip().partition(":")[0].strip().lower() == "max-harvest":
        from regensus.mechanics.control_laws import preset_machine

        machine = preset_machine(preset, car.params)
    return car, None, machine, names


def semiactive_form(control: str) -> bool:
    """Whether ``--control`` names a damping law (or ``constant:C``), which the semi-active car can run."""
    from regensus.simulation.engines import is_law

    return is_law(control)


def has_chain(preset: str) -> bool:
    """Whether ``preset`` has an electrical chain (an ``[electrical]`` table)."""
    from regensus.parameters.presets import load_preset

    return load_preset(preset).electrical is not None


def __getattr__(name: str):  # the names that moved to the entry point (regensus.simulation)
    from regensus.simulation import entry, response

    for module in (entry, response):
        if hasattr(module, name):
            return getattr(module, name)
    raise AttributeError(name)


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
