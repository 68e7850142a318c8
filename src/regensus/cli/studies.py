"""Study commands: ``run`` (a scenario and its report), ``study rig-efficiency``, ``study vehicle``, ``study laws``,
``gallery``."""

from __future__ import annotations

import shlex
from pathlib import Path
from typing import Literal, Optional, cast

import typer

from regensus.cli.common import (
    JsonOpt,
    ModelOpt,
    SetOpt,
    assignments,
    command_line,
    emit,
    print_table,
    vehicle,
)


def run(
    scenario: Optional[Path] = typer.Argument(None, help="scenario TOML file (default: the built-in study)"),
    output: Path = typer.Option(Path("out/default-study"), "--output", "-o", help="folder for the report"),
    as_json: bool = JsonOpt,
):
    """Run a study (default: li2019_car EMD vs li2019_car_passive) and write its report."""
    from regensus.files import check_report_folder
    from regensus.progress import progress_bar
    from regensus.reporting.study_report import REPORT_FIGURES, write_report
    from regensus.studies.scenario import Scenario, run_study, study_steps

    sc = Scenario.from_toml(scenario) if scenario is not None else Scenario()
    check_report_folder(output)  # refuse a bad --output now; created only when written
    # one bar: the study's stages (run_study's messages open a stage and close the one before), then the
    # report's figures
    with progress_bar(study_steps(sc) + REPORT_FIGURES, "study", enabled=not as_json) as advance:
        started = False

        def tick(msg: str) -> None:
            nonlocal started
            advance(1 if started else 0, msg)  # the last message, "analyses done", closes the last stage
            started = True

        result = run_study(sc, progress=tick)
        advance(0, "writing the report")
        path = write_report(result, output, command=command_line(), progress=lambda msg: advance(1, msg))
    summary = {"report": str(path), "output": str(output), "elapsed_s": result.elapsed_s, "summary": result.summary()}
    if as_json:
        emit(True, summary)
    else:
        typer.echo(f"report written to {path} ({result.elapsed_s:.1f} s of analyses)")


def rig_efficiency(
    preset: str = typer.Option("li2019_rig", "--preset", "-p", help="preset with an electrical chain"),
    set_: Optional[list[str]] = SetOpt,
    fidelity: str = typer.Option("switched", "--fidelity", help="switched | averaged"),
    duration: float = typer.Option(3.0, "--duration", "-t", help="simulated time per point [s]"),
    output: Path = typer.Option(Path("out/rig-efficiency"), "--output", "-o", help="report folder"),
    as_json: bool = JsonOpt,
):
    """Study A's rig table (1.5–4 Hz, 8 mm) and 3 Hz loops (3/4/5 mm): simulated beside measured (theory §6)."""
    from regensus.files import check_report_folder
    from regensus.reporting.rig_report import write_rig_report
    from regensus.studies.rig_efficiency import run_rig_efficiency

    check_report_folder(output)  # refuse a bad --output now; created only when written
    if fidelity not in ("switched", "averaged"):
        from regensus.errors import SettingsError

        raise SettingsError(f"--fidelity must be switched or averaged, got {fidelity!r}")
    res = run_rig_efficiency(
        preset, assignments(set_), cast(Literal["switched", "averaged"], fidelity), duration, progress=not as_json
    )
    paths = write_rig_report(res, output, command=command_line())
    if as_json:
        emit(
            True,
            {
                "report": paths["report"],
                "power": res.power.to_dict(orient="records"),
                "loops": res.loops.to_dict(orient="records"),
                "tracking": res.tracking.to_dict(orient="records"),
                "friction_fit": res.friction_fit.to_dict(orient="records"),
                "fitted_friction_n": res.fitted_friction_n,
            },
        )
        return
    from rich.table import Table

    t = Table(title="rig efficiency: simulated (measured)")
    for c in ("f [Hz]", "P_in [W]", "P_out [W]", "η_DC/DC"):
        t.add_column(c, justify="right")
    for r in res.power.itertuples():
        t.add_row(
            f"{r.frequency_hz:g}",
            f"{r.power_in_w:.2f} ({r.measured_power_in_w:.2f})",
            f"{r.power_out_w:.2f} ({r.measured_power_out_w:.2f})",
            f"{r.efficiency_dcdc:.2f} ({r.measured_efficiency_dcdc:.2f})",
        )
    print_table(t)
    t = Table(title="equivalent damping at 3 Hz [N·s/m]")
    for c in ("amplitude [mm]", "EMD simulated", "EMD measured", "oil damper measured"):
        t.add_column(c, justify="right")
    for r in res.loops.itertuples():
        t.add_row(
            f"{r.amplitude_m * 1e3:g}",
            f"{r.simulated_emd:.0f}",
            f"{r.measured_emd:.0f}",
            f"{r.measured_oil_damper:.0f}",
        )
    print_table(t)
    if any(a.split("=")[0].strip() in ("F_c", "c_fric") for a in set_ or []):
        typer.echo(
            "note: the mechanism friction (F_c, c_fric) is added to the 3 Hz loops only; the power table is the "
            "electrical chain's, which friction does not change on the rig (theory §10.6)"
        )
    typer.echo(f"report written to {paths['report']}")


def gallery(
    output: Path = typer.Option(
        Path("out/gallery"), "--output", "-o", help="folder for report.html, figures/, tables (CSV) and summary.json"
    ),
    fidelity: str = typer.Option("switched", "--fidelity", help="harvesting chain on the rig: switched | averaged"),
    quick: bool = typer.Option(False, "--quick", help="shorten every simulation (every figure is still produced)"),
    as_json: bool = JsonOpt,
):
    """Regenerate every figure and table of both studies from the presets into one self-contained report."""
    from regensus.reporting.gallery import run_gallery

    args = ["regensus", "gallery", "--output", str(output), "--fidelity", fidelity] + (["--quick"] if quick else [])
    res = run_gallery(  # a bar of figures written (n of N, ETA) unless --json
        output,
        fidelity=cast(Literal["switched", "averaged"], fidelity),
        quick=quick,
        command=shlex.join(args),
        progress=not as_json,
    )
    if as_json:
        emit(
            True,
            {
                k: res[k]
                for k in (
                    "report",
                    "output",
                    "summary_json",
                    "elapsed_s",
                    "fidelity",
                    "quick",
                    "figures",
                    "tables",
                    "headline",
                )
            },
        )
        return
    typer.echo(
        f"gallery written to {res['report']}: {len(res['figures'])} figures, {len(res['tables'])} tables "
        f"({res['elapsed_s']:.1f} s)"
    )


def vehicle_study(
    preset: str = typer.Option(
        "generic_sedan_emd", "--preset", "-p", help="vehicle preset studied (see `regensus presets`)"
    ),
    baseline: str = typer.Option("generic_sedan", "--baseline", "-b", help="vehicle preset it is compared with"),
    route_file: Optional[Path] = typer.Option(
        None, "--route", help="route TOML (see `regensus route --help`): its energy per segment and in total"
    ),
    set_: Optional[list[str]] = SetOpt,
    model_name: str = ModelOpt,
    classes: str = typer.Option("ABCD", "--classes", help="ISO 8608 road classes, e.g. ABCD"),
    speeds: str = typer.Option(
        "10,20,30",
        "--speeds",
        help="speeds, comma-separated, [m/s] (a bare number is m/s); km/h with the suffix kmh (36kmh,72kmh)",
    ),
    tracks: str = typer.Option(
        "isotropic",
        "--tracks",
        help="left/right tracks of the spectral tables and the time-domain check: isotropic | identical | "
        "independent (a --route keeps its file's tracks, isotropic when it names none)",
    ),
    duration: float = typer.Option(
        60.0, "--duration", "-t", help="time-domain check on class C at 20 m/s (72 km/h) [s]"
    ),
    output: Path = typer.Option(Path("out/vehicle-study"), "--output", "-o", help="folder for the report"),
    as_json: bool = JsonOpt,
):
    """A car with regenerative dampers against a baseline car: modes, responses, per-corner harvest, comfort, road
    holding, a time-domain check and the route energy, in one report (theory §9). --set applies to --preset."""
    from regensus.files import check_report_folder
    from regensus.progress import progress_bar
    from regensus.reporting.vehicle_report import VEHICLE_REPORT_FIGURES, write_vehicle_report
    from regensus.studies.route import read_route
    from regensus.studies.vehicle_study import run_vehicle_study

    check_report_folder(output)  # refuse a bad --output now; created only when written
    if preset == baseline and not set_:
        from regensus.errors import SettingsError

        raise SettingsError(
            f"--preset and --baseline are both '{preset}': compare the car with another vehicle preset "
            "(see `regensus presets`) or change it with --set NAME=VALUE"
        )
    car = vehicle(preset, set_, model_name, chain=True)
    if preset == baseline:  # the same preset changed by --set: its label says how
        car = car.with_overrides(label=f"{preset} with {', '.join(a.strip() for a in set_ or [])}"[:120])
    base = vehicle(baseline, None, model_name)
    route = read_route(route_file) if route_file is not None else None
    from regensus.roads.checks import parse_speeds

    speeds_m_s = parse_speeds(speeds, "--speeds")
    # two bars of counted steps: the analyses (run_vehicle_study's), then the report's figures
    result = run_vehicle_study(
        car,
        base,
        tuple(classes.replace(",", "").strip()),
        speeds_m_s,
        tracks,
        route,
        duration,
        progress=not as_json,
        presets=(preset, baseline),
    )
    with progress_bar(VEHICLE_REPORT_FIGURES, "vehicle report", enabled=not as_json) as advance:
        path = write_vehicle_report(result, output, command=command_line(), progress=lambda msg: advance(1, msg))
    data = {"report": str(path), "output": str(output), "elapsed_s": result.elapsed_s, "summary": result.summary()}
    if as_json:
        emit(True, data)
    else:
        typer.echo(f"report written to {path} ({result.elapsed_s:.1f} s of analyses)")


def law_study(
    preset: str = typer.Option(
        "li2019_car_semiactive",
        "--preset",
        "-p",
        help="quarter-car preset whose EMD the laws set (default: study A's car with a small parallel oil damper, "
        "so the wheel hop stays damped at c = 0)",
    ),
    road: str = typer.Option("iso:C:20:1", "--road", "-r", help="road, e.g. iso:CLASS:SPEED[:SEED]"),
    laws: Optional[str] = typer.Option(
        None,
        "--laws",
        help="comma-separated laws, e.g. skyhook:2500,add:4000,max-harvest; default the study's grid of 15",
    ),
    duration: float = typer.Option(60.0, "--duration", "-t", help="simulated time per law [s]"),
    c_min: float = typer.Option(0.0, "--c-min", help="least damping a law may give [N·s/m]"),
    c_max: Optional[float] = typer.Option(
        None, "--c-max", help="largest damping a law may give [N·s/m] (add:G: G; default 10000, as simulate)"
    ),
    converter: str = typer.Option(
        "passive",
        "--converter",
        help="passive (only brakes, c >= 0) | bidirectional (may drive the motor from the store: --c-min down to "
        "-c_max)",
    ),
    output: Optional[Path] = typer.Option(None, "--output", "-o", help="folder for the tables, figure and report"),
    as_json: bool = JsonOpt,
):
    """Semi-active laws and gains on one road: harvested power, comfort (Wk), tire load, self-powered, and the
    Pareto front on (power up, Wk RMS down, tire load RMS down) (theory §10.10)."""
    from regensus.files import check_report_folder
    from regensus.studies.law_study import check_duration, compare_laws

    check_duration(duration)
    if output is not None:  # refuse a bad --output before the runs
        check_report_folder(output)  # created only when written
    specs = None if laws is None else [s.strip() for s in laws.split(",")]
    if specs is not None and not all(specs):
        from regensus.errors import SettingsError

        raise SettingsError(f"--laws has an empty entry in '{str(laws)[:80]}': give laws separated by single commas")
    if converter not in ("passive", "bidirectional"):
        from regensus.errors import SettingsError

        raise SettingsError(f"--converter must be passive or bidirectional, got '{converter[:40]}'")
    if specs is not None and c_max is not None and all(x.lower().startswith("add:") for x in specs):
        from regensus.errors import SettingsError

        raise SettingsError(
            "--c-max bounds the laws' damping, and every law given is add:G, which takes G as its c_max: drop "
            "--c-max (or add a law it bounds)"
        )
    if converter == "bidirectional" and c_min >= 0.0:
        from regensus.cli.simulate import BIDIRECTIONAL_UNREAD
        from regensus.errors import SettingsError

        raise SettingsError(BIDIRECTIONAL_UNREAD)
    from regensus.mechanics.control_laws import DEFAULT_C_MAX

    c_max = DEFAULT_C_MAX if c_max is None else c_max  # the one default of the laws' c_max (simulate's too)
    result = compare_laws(preset, road, specs, duration, c_min, c_max, bidirectional=converter == "bidirectional")
    data = result.summary()
    if output is not None:
        from regensus.reporting.law_report import write_law_report

        data["report"] = write_law_report(result, output, command=command_line())["report"]
    if as_json:
        from regensus.quantities import LAW_STUDY_KEYS

        emit(True, data, renames=LAW_STUDY_KEYS)  # the bounds' unit in their name
        return
    from rich.table import Table

    front = set(data["pareto"])
    t = Table(title=f"{preset}: {result.road}, {result.duration_s:g} s (* non-dominated)")
    t.add_column("law", justify="left", no_wrap=True)  # the labels tell the rows apart: never cut them
    for c in ("P harv. [W]", "P el. [W]", "a RMS [m/s²]", "Wk RMS [m/s²]", "F_t RMS [N]"):
        t.add_column(c, justify="right")
    for i, r in enumerate(data["laws"]):
        pe = r["power_electrical_mean_w"]
        t.add_row(
            ("* " if i in front else "") + r["label"] + ("" if r["law"] != "max-harvest" else f" (c = {r['gains']})"),
            f"{r['power_harvested_mean_w']:.1f}",
            "-" if pe is None else f"{pe:.1f}",
            f"{r['body_acceleration_rms']:.3f}",
            f"{r['body_acceleration_wk_rms']:.3f}",
            f"{r['tire_load_rms']:.0f}",
        )
    print_table(t)
    if output is not None:
        typer.echo(f"report written to {data['report']}")
