"""``regensus simulate``: the linear quarter car on a road, or the harvesting chain (``--control``/``--drive``)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from regensus.cli.common import JsonOpt, PresetOpt, SetOpt, emit, model, overrides


def simulate(
    road: str = typer.Option(
        "iso:C:16.667:1",
        "--road",
        "-r",
        help="sine:F:A | iso:CLASS:SPEED[:SEED] | chirp:A:F0:F1:T | bump:H:L:SPEED | pothole:D:L:SPEED | csv:PATH:SPEED | stepped",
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
    control: Optional[str] = typer.Option(
        None,
        "--control",
        help="simulate the harvesting chain under this control: constant:C_EQ | piecewise:0:C0,T1:C1 | fixed-duty:D",
    ),
    drive: Optional[str] = typer.Option(
        None, "--drive", help="dynamometer drive instead of the road: constant-speed:RAD_S (chain alone)"
    ),
    fidelity: str = typer.Option("switched", "--fidelity", help="harvesting chain: switched | averaged"),
    preset: str = PresetOpt,
    set_: Optional[list[str]] = SetOpt,
    output: Optional[Path] = typer.Option(None, "--output", "-o", help="folder for CSV and figures"),
    as_json: bool = JsonOpt,
):
    """Time-domain simulation on a road (exact discretisation) with its energy balance."""
    from regensus.mechanics.time_domain import require_simulation_memory
    from regensus.mechanics.time_domain import simulate as simulate_linear
    from regensus.roads import parse_road
    from regensus.roads.checks import MAX_FREQUENCY_HZ, check_number

    if control is not None or drive is not None:
        return simulate_chain(
            preset, set_, road, drive, control or "constant:1000", fidelity, duration, output, as_json
        )
    car, road_in = model(preset, set_), parse_road(road)
    road_in.check_bounds()
    if tire_damping_frequency is not None:
        check_number(
            "--tire-damping-frequency", tire_damping_frequency, lo=0.0, strict=True, unit="Hz", hi=MAX_FREQUENCY_HZ
        )
    require_simulation_memory(duration, sample_rate, table=output is not None)  # before anything is allocated
    if output is not None:
        from regensus.files import output_folder

        output = output_folder(output, "--output")
    r = simulate_linear(car, road_in, duration, sample_rate, tire_damping_frequency=tire_damping_frequency)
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
    }
    if output is not None:
        from regensus.plotting import new_figure, save_figure

        r.to_dataframe().to_csv(output / "simulation.csv", index=False)
        fig, ax = new_figure(3, 1, figsize=(9, 6), sharex=True)
        r.plot(axes=ax[:, 0])
        data.update({"csv": str(output / "simulation.csv"), **save_figure(fig, output / "simulation")})
    emit(as_json, data, f"{preset}: {r.road}")


def simulate_chain(preset, sets, road, drive, control, fidelity, duration, output, as_json):
    """``simulate --control/--drive``: the study-A harvesting chain (theory §3)."""
    from regensus.harvesting.chain import simulate_harvester
    from regensus.harvesting.drives import parse_drive
    from regensus.harvesting.references import parse_control
    from regensus.mechanics.quarter_car import QuarterCar
    from regensus.parameters.presets import electrical_parameters
    from regensus.roads import parse_road

    mech, elec = overrides(sets)
    car = QuarterCar.from_preset(preset, **mech)
    el = electrical_parameters(preset, elec)
    ctl = parse_control(control)
    if drive is not None:
        r = simulate_harvester(None, el, parse_drive(drive), ctl, duration, lead=car.params.lead, fidelity=fidelity)
    else:
        road_in = parse_road(road)
        road_in.check_bounds()
        r = simulate_harvester(car, el, road_in, ctl, duration, fidelity=fidelity)
    data = {"preset": preset, "description": r.description, **r.summary()}
    if output is not None:
        from regensus.plotting import new_figure, plot_harvest, save_figure

        output.mkdir(parents=True, exist_ok=True)
        r.to_dataframe().to_csv(output / "harvest.csv", index=False)
        fig, ax = new_figure(4, 1, figsize=(9, 8), sharex=True)

        plot_harvest(r, axes=ax[:, 0])
        data.update({"csv": str(output / "harvest.csv"), **save_figure(fig, output / "harvest")})
    emit(as_json, data, f"{preset}: harvesting chain ({fidelity})")
