"""Command-line interface: a thin layer over the Python API.

Every command takes ``--preset``, ``--set NAME=VALUE`` (repeatable) and
``--json`` (the machine-readable result alone on stdout). Bad input exits
with code 2 and one line on stderr.
"""

from __future__ import annotations

import functools
import json
import sys
from pathlib import Path
from typing import Any, Optional

import typer

from .errors import RegensusError

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="regensus: design, simulate and evaluate energy-harvesting vehicle suspensions.")

PresetOpt = typer.Option("li2019_car", "--preset", "-p", help="parameter preset (see `regensus presets`)")
SetOpt = typer.Option(None, "--set", "-s", help="override a parameter, NAME=VALUE in SI units (repeatable)")
JsonOpt = typer.Option(False, "--json", help="print the result as JSON on stdout, nothing else")


def _fail(message: str) -> None:
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(2)


def _guard(fn):
    """Turn every user error into one line on stderr and exit code 2."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except RegensusError as e:
            _fail(str(e))
        except KeyboardInterrupt:
            typer.echo("interrupted", err=True)
            raise typer.Exit(130)

    return wrapper


def _overrides(sets: Optional[list[str]]):
    """(suspension, electrical) overrides from ``--set`` strings; unknown names rejected."""
    from .params import parse_assignment, split_overrides

    return split_overrides(dict(parse_assignment(s) for s in (sets or [])))


def _model(preset: str, sets: Optional[list[str]]):
    from .errors import ParameterError
    from .vehicle import QuarterCar

    mech, elec = _overrides(sets)
    if elec:
        raise ParameterError(f"{', '.join(elec)}: electrical-chain parameter(s) apply only to "
                             "`regensus simulate --control/--drive` and `regensus study rig-efficiency`")
    return QuarterCar.from_preset(preset, **mech)


def _emit(as_json: bool, data: dict[str, Any], title: str = "") -> None:
    from .report import _finite

    if as_json:
        typer.echo(json.dumps(_finite(data)))
        return
    from rich.console import Console
    from rich.table import Table

    table = Table(title=title or None, show_header=True)
    table.add_column("quantity")
    table.add_column("value", justify="right")
    for k, v in data.items():
        table.add_row(k, _fmt(v))
    Console().print(table)


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, (list, tuple)):
        return ", ".join(_fmt(x) for x in v)
    return str(v)


@app.command()
@_guard
def presets(name: Optional[str] = typer.Argument(None, help="show this preset's values"), as_json: bool = JsonOpt):
    """List the presets, or show one with every value, unit and source."""
    from .params import parameter_info
    from .presets import load_preset, preset_names

    if name is None:
        items = {n: load_preset(n).title for n in preset_names()}
        if as_json:
            typer.echo(json.dumps(items))
        else:
            for n, t in items.items():
                typer.echo(f"{n:22s} {t}")
        return
    p = load_preset(name)
    info, vals = parameter_info(), p.parameters.values()
    if p.electrical is not None:
        from .electrical.parameters import electrical_info

        info = {**info, **electrical_info()}
        vals = {**vals, **p.electrical.model_dump()}
    rows = {k: {"value": vals[k], "unit": info[k]["unit"], "description": info[k]["description"],
                "source": p.sources.get(k, "derived" if k in ("b", "c_e") else "default"),
                "assumed": k in p.assumed} for k in info if vals[k] is not None}
    if as_json:
        typer.echo(json.dumps({"name": p.name, "title": p.title, "source": p.source, "notes": p.notes, "parameters": rows}))
        return
    from rich.console import Console
    from rich.table import Table

    t = Table(title=f"{p.name}: {p.title}", caption=f"source: {p.source}")
    for col in ("symbol", "value", "unit", "description", "source"):
        t.add_column(col, justify="right" if col == "value" else "left")
    for k, r in rows.items():
        t.add_row(k, _fmt(r["value"]), r["unit"], r["description"], r["source"] + (" (assumed)" if r["assumed"] else ""))
    Console().print(t)


@app.command()
@_guard
def modes(preset: str = PresetOpt, set_: Optional[list[str]] = SetOpt, as_json: bool = JsonOpt):
    """Natural frequencies (undamped) and damped modes (SPEC §1.3)."""
    from .analysis.modal import modal_analysis

    m = _model(preset, set_)
    _emit(as_json, {"preset": preset, **modal_analysis(m).to_dict(), "inertance_kg": m.params.inertance},
          f"modes of {preset}")


@app.command()
@_guard
def harmonic(frequency: float = typer.Option(..., "--frequency", "-f", help="excitation frequency [Hz]"),
             amplitude: float = typer.Option(..., "--amplitude", "-a", help="road displacement amplitude [m]"),
             preset: str = PresetOpt, set_: Optional[list[str]] = SetOpt, as_json: bool = JsonOpt):
    """Steady-state response and energy split for a sine road (SPEC §4)."""
    from .analysis.harmonic import harmonic_response

    h = harmonic_response(_model(preset, set_).params, frequency, amplitude)
    _emit(as_json, {
        "frequency_hz": frequency, "amplitude_m": amplitude,
        "efficiency": float(h.efficiency), "power_motor_w": float(h.power_motor_w),
        "power_load_w": float(h.power_load_w), "power_damper_w": float(h.power_damper_w),
        "power_tire_w": float(h.power_tire_w), "body_acceleration_rms": float(h.body_acceleration_rms),
        "tire_load_rms": float(h.tire_load_rms), "stroke_amplitude_m": float(h.stroke_amplitude_m),
        "tire_deflection_amplitude_m": float(h.tire_deflection_amplitude_m),
    }, f"{preset}: sine {amplitude:g} m at {frequency:g} Hz")


@app.command("random")
@_guard
def random_road(road_class: str = typer.Option(..., "--road-class", "-c", help="ISO 8608 class A–H"),
                speed: float = typer.Option(..., "--speed", "-u", help="vehicle speed [m/s]"),
                preset: str = PresetOpt, set_: Optional[list[str]] = SetOpt, as_json: bool = JsonOpt):
    """RMS responses and mean powers on an ISO 8608 random road (spectral integration of the PSD)."""
    from .analysis.random_road import random_road_statistics

    s = random_road_statistics(_model(preset, set_).params, road_class, speed)
    _emit(as_json, s.to_dict(), f"{preset}: ISO 8608 class {s.road_class} at {speed:g} m/s")


@app.command()
@_guard
def loop(frequency: float = typer.Option(..., "--frequency", "-f", help="stroke frequency [Hz]"),
         amplitude: float = typer.Option(..., "--amplitude", "-a", help="stroke amplitude [m]"),
         preset: str = PresetOpt, set_: Optional[list[str]] = SetOpt, as_json: bool = JsonOpt):
    """The damper alone under a prescribed sine stroke: loop work and equivalent damping (SPEC §3.5)."""
    from .analysis.loop import damper_loop

    m = _model(preset, set_)
    lp = damper_loop(m.damping, m.params.inertance, frequency, amplitude)
    _emit(as_json, {"frequency_hz": frequency, "amplitude_m": amplitude, "loop_work_j": lp.work_j,
                    "equivalent_damping": lp.equivalent_damping, "damping_set_ns_per_m": m.damping,
                    "inertance_kg": m.params.inertance}, f"{preset}: damper loop")


@app.command()
@_guard
def response(preset: str = PresetOpt, set_: Optional[list[str]] = SetOpt,
             f_min: float = typer.Option(0.1, help="lowest frequency [Hz]"),
             f_max: float = typer.Option(100.0, help="highest frequency [Hz]"),
             points: int = typer.Option(400, help="number of log-spaced frequencies"),
             output: Path = typer.Option(Path("out/response"), "--output", "-o", help="folder for CSV and figures"),
             as_json: bool = JsonOpt):
    """Frequency responses of BA, DTD, SWS, tire load and damper force (SPEC §1.4): CSV + figure."""
    import numpy as np

    from .analysis.frequency import frequency_response
    from .errors import SettingsError
    from .plotting import new_figure, save_figure

    if not (0 < f_min < f_max) or points < 2:
        raise SettingsError("need 0 < --f-min < --f-max and --points >= 2")
    m = _model(preset, set_)
    fr = frequency_response(m, np.geomspace(f_min, f_max, points))
    output.mkdir(parents=True, exist_ok=True)
    fr.to_dataframe().to_csv(output / "frequency_response.csv", index=False)
    fig, ax = new_figure(2, 3, figsize=(11, 6))
    fr.plot(axes=ax.ravel()[:5])
    ax.ravel()[5].set_visible(False)
    paths = save_figure(fig, output / "frequency_response")
    i = int(np.argmax(np.abs(fr["body_acceleration"])))
    _emit(as_json, {"csv": str(output / "frequency_response.csv"), **paths,
                    "body_acceleration_peak_hz": float(fr.frequency_hz[i]),
                    "body_acceleration_peak_gain": float(np.abs(fr["body_acceleration"][i]))}, f"{preset}: frequency response")


@app.command()
@_guard
def simulate(road: str = typer.Option("iso:C:16.667:1", "--road", "-r",
                                      help="sine:F:A | iso:CLASS:SPEED[:SEED] | chirp:A:F0:F1:T | bump:H:L:SPEED | pothole:D:L:SPEED | csv:PATH:SPEED | stepped"),
             duration: float = typer.Option(10.0, "--duration", "-t", help="simulated time [s]"),
             sample_rate: float = typer.Option(1000.0, "--sample-rate",
                                               help="samples per second [Hz] (linear model; the chain steps at its PWM)"),
             tire_damping_frequency: Optional[float] = typer.Option(
                 None, "--tire-damping-frequency",
                 help="freeze a c_t(f) law at this frequency [Hz] (default: the sine's frequency, else the wheel-hop mode)"),
             control: Optional[str] = typer.Option(
                 None, "--control", help="simulate the harvesting chain under this control: constant:C_EQ | "
                 "piecewise:0:C0,T1:C1 | fixed-duty:D"),
             drive: Optional[str] = typer.Option(
                 None, "--drive", help="dynamometer drive instead of the road: constant-speed:RAD_S (chain alone)"),
             fidelity: str = typer.Option("switched", "--fidelity", help="harvesting chain: switched | averaged"),
             preset: str = PresetOpt, set_: Optional[list[str]] = SetOpt,
             output: Optional[Path] = typer.Option(None, "--output", "-o", help="folder for CSV and figures"),
             as_json: bool = JsonOpt):
    """Time-domain simulation on a road (exact discretisation) with its energy balance."""
    from .roads import parse_road
    from .simulate import simulate as run

    if control is not None or drive is not None:
        return _simulate_chain(preset, set_, road, drive, control or "constant:1000", fidelity, duration,
                               output, as_json)
    r = run(_model(preset, set_), parse_road(road), duration, sample_rate,
            tire_damping_frequency=tire_damping_frequency)
    data = {"road": r.road, "duration_s": duration, "samples": int(r.time_s.size),
            "body_acceleration_rms": r.rms("body_acceleration"), "tire_deflection_rms": r.rms("tire_deflection"),
            "suspension_stroke_rms": r.rms("suspension_stroke"), "tire_load_rms": r.rms("tire_load"),
            "power_motor_mean_w": r.mean_power_motor_w, "c_t_used_ns_per_m": r.c_t,
            "energy": r.energy.to_dict(), "energy_residual_j": r.energy.residual_j}
    if output is not None:
        from .plotting import new_figure, save_figure

        output.mkdir(parents=True, exist_ok=True)
        r.to_dataframe().to_csv(output / "simulation.csv", index=False)
        fig, ax = new_figure(3, 1, figsize=(9, 6), sharex=True)
        r.plot(axes=ax[:, 0])
        data.update({"csv": str(output / "simulation.csv"), **save_figure(fig, output / "simulation")})
    _emit(as_json, data, f"{preset}: {r.road}")


def _simulate_chain(preset, sets, road, drive, control, fidelity, duration, output, as_json):
    """``simulate --control/--drive``: the study-A harvesting chain (SPEC §3)."""
    from .control import parse_control
    from .harvesting import parse_drive, simulate_harvester
    from .presets import electrical_parameters
    from .roads import parse_road
    from .vehicle import QuarterCar

    mech, elec = _overrides(sets)
    car = QuarterCar.from_preset(preset, **mech)
    el = electrical_parameters(preset, elec)
    ctl = parse_control(control)
    if drive is not None:
        r = simulate_harvester(None, el, parse_drive(drive), ctl, duration, lead=car.params.lead, fidelity=fidelity)
    else:
        r = simulate_harvester(car, el, parse_road(road), ctl, duration, fidelity=fidelity)
    data = {"preset": preset, "description": r.description, **r.summary()}
    if output is not None:
        from .plotting import new_figure, save_figure

        output.mkdir(parents=True, exist_ok=True)
        r.to_dataframe().to_csv(output / "harvest.csv", index=False)
        fig, ax = new_figure(4, 1, figsize=(9, 8), sharex=True)
        from .plotting import plot_harvest

        plot_harvest(r, axes=ax[:, 0])
        data.update({"csv": str(output / "harvest.csv"), **save_figure(fig, output / "harvest")})
    _emit(as_json, data, f"{preset}: harvesting chain ({fidelity})")


@app.command()
@_guard
def run(scenario: Optional[Path] = typer.Argument(None, help="scenario TOML file (default: the built-in study)"),
        output: Path = typer.Option(Path("out/default-study"), "--output", "-o", help="folder for the report"),
        as_json: bool = JsonOpt):
    """Run a study (default: li2019_car EMD vs li2019_car_passive) and write its report."""
    from .report import write_report
    from .study import Scenario, run_study

    sc = Scenario.from_toml(scenario) if scenario is not None else Scenario()
    steps = 3 * len(sc.suspensions) + 2
    show = sys.stderr.isatty() and not as_json
    from rich.progress import Progress

    with Progress(disable=not show, transient=True) as bar:
        task = bar.add_task("study", total=steps)

        def tick(msg):
            bar.update(task, advance=1, description=msg)

        result = run_study(sc, progress=tick)
        bar.update(task, description="writing report")
        path = write_report(result, output, command="regensus " + " ".join(sys.argv[1:]))
        bar.update(task, advance=1)
    summary = {"report": str(path), "output": str(output), "elapsed_s": result.elapsed_s,
               "summary": result.summary()}
    if as_json:
        from .report import _finite

        typer.echo(json.dumps(_finite(summary)))
    else:
        typer.echo(f"report written to {path} ({result.elapsed_s:.1f} s of analyses)")


study_app = typer.Typer(no_args_is_help=True, help="Reproduce the published studies' tables and figures.")
app.add_typer(study_app, name="study")


@study_app.command("rig-efficiency")
@_guard
def rig_efficiency(preset: str = typer.Option("li2019_rig", "--preset", "-p", help="preset with an electrical chain"),
                   set_: Optional[list[str]] = SetOpt,
                   fidelity: str = typer.Option("switched", "--fidelity", help="switched | averaged"),
                   duration: float = typer.Option(3.0, "--duration", "-t", help="simulated time per point [s]"),
                   output: Path = typer.Option(Path("out/rig-efficiency"), "--output", "-o", help="report folder"),
                   as_json: bool = JsonOpt):
    """Study A's rig table (1.5–4 Hz, 8 mm) and 3 Hz loops (3/4/5 mm): simulated beside measured (SPEC §6)."""
    from .params import parse_assignment
    from .rig_efficiency import run_rig_efficiency, write_rig_report

    res = run_rig_efficiency(preset, dict(parse_assignment(s) for s in (set_ or [])), fidelity, duration)
    paths = write_rig_report(res, output, command="regensus " + " ".join(sys.argv[1:]))
    if as_json:
        from .report import _finite

        typer.echo(json.dumps(_finite({"report": paths["report"], "power": res.power.to_dict(orient="records"),
                                       "loops": res.loops.to_dict(orient="records")})))
        return
    from rich.console import Console
    from rich.table import Table

    t = Table(title="rig efficiency: simulated (measured)")
    for c in ("f [Hz]", "P_in [W]", "P_out [W]", "η_DC/DC"):
        t.add_column(c, justify="right")
    for r in res.power.itertuples():
        t.add_row(f"{r.frequency_hz:g}", f"{r.power_in_w:.2f} ({r.measured_power_in_w:.2f})",
                  f"{r.power_out_w:.2f} ({r.measured_power_out_w:.2f})",
                  f"{r.efficiency_dcdc:.2f} ({r.measured_efficiency_dcdc:.2f})")
    Console().print(t)
    t = Table(title="equivalent damping at 3 Hz [N·s/m]: simulated EMD (measured EMD, measured oil)")
    for c in ("amplitude [mm]", "EMD"):
        t.add_column(c, justify="right")
    for r in res.loops.itertuples():
        t.add_row(f"{r.amplitude_m * 1e3:g}", f"{r.simulated_emd:.0f} ({r.measured_emd:.0f}, {r.measured_oil_damper:.0f})")
    Console().print(t)
    typer.echo(f"report written to {paths['report']}")


# Commands defined in other modules register themselves on ``app`` when imported.
from . import cli_design  # noqa: E402,F401  (design studies: sensitivity, optimize, bench-sweep, sweep)
from . import cli_gallery  # noqa: E402,F401  (the studies' gallery)


def main() -> None:
    """Console entry point."""
    try:
        app()
    except RegensusError as e:  # pragma: no cover - commands guard themselves
        typer.echo(f"error: {e}", err=True)
        sys.exit(2)


if __name__ == "__main__":  # ``python -m regensus.cli``: run the package module, where every command is registered
    from regensus.cli import main as _main

    _main()
