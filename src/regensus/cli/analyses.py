"""Commands over the linear analyses: ``presets``, ``modes``, ``harmonic``, ``random``, ``loop``, ``response``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import typer

from regensus.cli.common import (
    SPEED_HELP,
    JsonOpt,
    ModelOpt,
    PresetOpt,
    SetOpt,
    emit,
    fmt,
    is_vehicle,
    model,
    parse_speed,
    refuse_vehicle_options,
    terminal,
    vehicle,
)


def presets(name: Optional[str] = typer.Argument(None, help="show this preset's values"), as_json: bool = JsonOpt):
    """List the presets, or show one with every value, unit and source."""
    from regensus.parameters.presets import load_preset, preset_names
    from regensus.parameters.suspension import parameter_info

    if name is None:
        items = {n: load_preset(n).title for n in preset_names()}
        if as_json:
            typer.echo(json.dumps(items))
        else:
            for n, t in items.items():
                typer.echo(f"{n:22s} {t}")
        return
    p = load_preset(name)
    if p.model == "vehicle":
        from regensus.parameters.vehicle import vehicle_parameter_info

        info = vehicle_parameter_info()
    else:
        info = parameter_info()
    vals = p.parameters.values()
    derived = ("b", "c_e", "b_f", "c_e_f", "b_r", "c_e_r")
    if p.electrical is not None:
        from regensus.parameters.electrical import electrical_info

        info = {**info, **electrical_info()}
        vals = {**vals, **p.electrical.model_dump()}
    rows = {
        k: {
            "value": vals[k],
            "unit": info[k]["unit"],
            "description": info[k]["description"],
            "source": p.sources.get(k, "derived" if k in derived else "default"),
            "assumed": k in p.assumed,
        }
        for k in info
        if vals[k] is not None
    }
    if as_json:
        typer.echo(
            json.dumps({"name": p.name, "title": p.title, "source": p.source, "notes": p.notes, "parameters": rows})
        )
        return
    from rich.table import Table

    table = Table(title=f"{p.name}: {p.title}", caption=f"source: {p.source}")
    for col in ("symbol", "value", "unit", "description", "source"):
        # fold: a long symbol or word wraps onto the next line instead of being cut with '…' ("friction_smoot…")
        table.add_column(col, justify="right" if col == "value" else "left", overflow="fold")
    for k, r in rows.items():
        table.add_row(
            k, fmt(r["value"]), r["unit"], r["description"], r["source"] + (" (assumed)" if r["assumed"] else "")
        )
    terminal().print(table)


def modes(
    preset: str = PresetOpt,
    set_: Optional[list[str]] = SetOpt,
    model_name: str = ModelOpt,
    as_json: bool = JsonOpt,
):
    """Natural frequencies (undamped) and damped modes, named (theory §1.3; half and full car §9.1)."""
    refuse_vehicle_options(preset, model=(model_name, "full"))
    if is_vehicle(preset):
        from regensus.analysis.vehicle import vehicle_modes

        v = vehicle(preset, set_, model_name)
        emit(as_json, {"preset": preset, "model": v.model, **vehicle_modes(v).to_dict()}, f"modes of {preset}")
        return
    from regensus.analysis.modal import MODES, modal_analysis

    m = model(preset, set_)
    emit(
        as_json,
        {
            "preset": preset,
            **modal_analysis(m).to_dict(),
            "mode_names": list(MODES),
            "inertance_kg": m.params.inertance,
        },
        f"modes of {preset}",
    )


def harmonic(
    frequency: float = typer.Option(..., "--frequency", "-f", help="excitation frequency [Hz]"),
    amplitude: float = typer.Option(..., "--amplitude", "-a", help="road displacement amplitude [m]"),
    preset: str = PresetOpt,
    set_: Optional[list[str]] = SetOpt,
    as_json: bool = JsonOpt,
):
    """Steady-state response and energy split for a sine road (theory §4)."""
    from regensus.analysis.harmonic import check_plausibility, harmonic_response
    from regensus.roads.checks import MAX_AMPLITUDE_M, MAX_FREQUENCY_HZ, check_number

    check_number("--frequency", frequency, unit="Hz", hi=MAX_FREQUENCY_HZ)  # the lower bounds: harmonic_response
    check_number("--amplitude", amplitude, unit="m", hi=MAX_AMPLITUDE_M)
    params = model(preset, set_).params
    h = harmonic_response(params, frequency, amplitude)
    check_plausibility(h, params, f"sine {amplitude:g} m at {frequency:g} Hz")
    emit(
        as_json,
        {
            "frequency_hz": frequency,
            "amplitude_m": amplitude,
            "efficiency": float(h.efficiency),
            "power_motor_w": float(h.power_motor_w),
            "power_load_w": float(h.power_load_w),
            "power_damper_w": float(h.power_damper_w),
            "power_tire_w": float(h.power_tire_w),
            "body_acceleration_rms": float(h.body_acceleration_rms),
            "tire_load_rms": float(h.tire_load_rms),
            "stroke_amplitude_m": float(h.stroke_amplitude_m),
            "tire_deflection_amplitude_m": float(h.tire_deflection_amplitude_m),
        },
        f"{preset}: sine {amplitude:g} m at {frequency:g} Hz",
    )


def random_road(
    road_class: str = typer.Option(..., "--road-class", "-c", help="ISO 8608 class A–H"),
    speed_text: str = typer.Option(..., "--speed", "-u", help="vehicle speed " + SPEED_HELP),
    preset: str = PresetOpt,
    set_: Optional[list[str]] = SetOpt,
    model_name: str = ModelOpt,
    tracks: str = typer.Option(
        "isotropic",
        "--tracks",
        help="vehicle presets: left/right track coherence, isotropic | identical | independent (theory §9.2)",
    ),
    seat: str = typer.Option(
        "0,0",
        "--seat",
        help="vehicle presets: seat position X,Y [m] (ahead of and left of the centre of gravity) for the "
        "ISO 2631-1 Wk comfort",
    ),
    as_json: bool = JsonOpt,
):
    """RMS responses and mean powers on an ISO 8608 random road (spectral integration of the PSD); for a
    vehicle preset per corner and in total, on two tracks with the wheelbase delay (theory §9.2)."""
    speed = parse_speed(speed_text, "--speed")
    refuse_vehicle_options(preset, model=(model_name, "full"), tracks=(tracks, "isotropic"), seat=(seat, "0,0"))
    if is_vehicle(preset):
        from regensus.analysis.vehicle import vehicle_random_road_statistics
        from regensus.errors import SettingsError
        from regensus.quantities import WORST_CORNER_KEYS

        try:
            xy = tuple(float(v) for v in seat.split(","))
        except ValueError:
            xy = ()
        if len(xy) != 2:
            raise SettingsError(f"--seat must be X,Y in metres (e.g. 0.2,0.35), got '{seat}'")
        v = vehicle(preset, set_, model_name)
        st = vehicle_random_road_statistics(v, road_class, speed, tracks, seat_position_m=xy)
        random_plausibility(v, st, f"ISO 8608 class {st.road_class} at {speed:g} m/s")
        emit(
            as_json,
            {"preset": preset, "model": v.model, **st.to_dict()},
            f"{preset} ({v.model} car): ISO 8608 class {st.road_class} at {speed:g} m/s, {st.tracks} tracks",
            renames=WORST_CORNER_KEYS,  # the top-level stroke, deflection and tire load are the worst corner's
        )
        return
    from regensus.analysis.random_road import random_road_statistics

    s = random_road_statistics(model(preset, set_).params, road_class, speed)
    emit(as_json, s.to_dict(), f"{preset}: ISO 8608 class {s.road_class} at {speed:g} m/s")


def random_plausibility(v, st, what: str) -> None:
    """Plausibility warnings of a vehicle's random-road statistics, as the quarter car's: the corner whose 3σ
    dynamic tire load (the probable peak of a Gaussian response) is the largest share of its static load, and
    the corner with the largest 3σ suspension stroke (theory §8.10)."""
    from regensus.checks import check_gaussian_response
    from regensus.mechanics.vehicle_time import static_corner_loads

    static = dict(zip(v.corners, (float(x) for x in static_corner_loads(v))))
    corners = st.corners
    check_gaussian_response(
        what,
        {c: corners[c]["tire_load_rms"] for c in corners},
        static,
        {c: corners[c]["suspension_stroke_rms"] for c in corners},
    )


def loop(
    frequency: float = typer.Option(..., "--frequency", "-f", help="stroke frequency [Hz]"),
    amplitude: float = typer.Option(..., "--amplitude", "-a", help="stroke amplitude [m]"),
    preset: str = PresetOpt,
    set_: Optional[list[str]] = SetOpt,
    as_json: bool = JsonOpt,
):
    """The damper alone under a prescribed sine stroke: loop work and equivalent damping, with friction, an
    asymmetric or blow-off damper and stops when they are set (theory §3.5, §10.3)."""
    from regensus.analysis.loop import DamperLoop, parameters_loop
    from regensus.roads.checks import MAX_AMPLITUDE_M, MAX_FREQUENCY_HZ, check_number

    check_number("--frequency", frequency, lo=0.0, strict=True, unit="Hz", hi=MAX_FREQUENCY_HZ)
    check_number("--amplitude", amplitude, lo=0.0, strict=True, unit="m", hi=MAX_AMPLITUDE_M)
    m = model(preset, set_)
    lp = parameters_loop(m.params, frequency, amplitude)
    data = {
        "frequency_hz": frequency,
        "amplitude_m": amplitude,
        "loop_work_j": lp.work_j,
        "equivalent_damping": lp.equivalent_damping,
        "damping_set_ns_per_m": m.damping,
        "inertance_kg": m.params.inertance,
    }
    if isinstance(lp, DamperLoop):  # the elements' shares of the loop work [J]
        data.update(
            work_passive_j=lp.work_passive_j,
            work_motor_j=lp.work_motor_j,
            work_friction_j=lp.work_friction_j,
            work_stop_j=lp.work_stop_j,
        )
        if lp.engaged_fraction is not None:  # the motion rectifier: share of the period the clutches hold
            data["engaged_fraction"] = lp.engaged_fraction
        if lp.work_screw_j:  # a lossy ball screw (eta_screw_fwd/back < 1): its loss per period [J]
            data["work_screw_j"] = lp.work_screw_j
    emit(as_json, data, f"{preset}: damper loop")


def response(
    preset: str = PresetOpt,
    set_: Optional[list[str]] = SetOpt,
    f_min: float = typer.Option(0.1, help="lowest frequency [Hz]"),
    f_max: float = typer.Option(100.0, help="highest frequency [Hz]"),
    points: int = typer.Option(400, help="number of log-spaced frequencies"),
    output: Path = typer.Option(Path("out/response"), "--output", "-o", help="folder for CSV and figures"),
    as_json: bool = JsonOpt,
):
    """Frequency responses of BA, DTD, SWS, tire load and damper force (theory §1.4): CSV + figure."""
    import numpy as np

    from regensus.analysis.frequency import BYTES_PER_FREQUENCY, MAX_RESPONSE_FREQUENCY_HZ, frequency_response
    from regensus.checks import require_memory
    from regensus.errors import SettingsError
    from regensus.files import check_output_folder, output_folder
    from regensus.plotting import new_figure, save_figure
    from regensus.roads.checks import check_number

    check_number("--f-min", f_min, lo=0.0, strict=True, unit="Hz")
    check_number("--f-max", f_max, lo=0.0, strict=True, unit="Hz", hi=MAX_RESPONSE_FREQUENCY_HZ)
    if not (0 < f_min < f_max) or points < 2:
        raise SettingsError("need 0 < --f-min < --f-max and --points >= 2")
    # the response, its table and CSV text, and five plotted lines
    require_memory(
        float(points) * (BYTES_PER_FREQUENCY + 1024), f"a response at {points} frequencies", "use fewer --points"
    )
    m = model(preset, set_)
    check_output_folder(output, "--output")  # refused now; created only when written
    fr = frequency_response(m, np.geomspace(f_min, f_max, points))
    output = output_folder(output, "--output")
    fr.to_dataframe().to_csv(output / "frequency_response.csv", index=False)
    fig, ax = new_figure(2, 3, figsize=(11, 6))
    fr.plot(axes=ax.ravel()[:5])
    ax.ravel()[5].set_visible(False)
    paths = save_figure(fig, output / "frequency_response")
    i = int(np.argmax(np.abs(fr["body_acceleration"])))
    emit(
        as_json,
        {
            "csv": str(output / "frequency_response.csv"),
            **paths,
            "body_acceleration_peak_hz": float(fr.frequency_hz[i]),
            "body_acceleration_peak_gain": float(np.abs(fr["body_acceleration"][i])),
        },
        f"{preset}: frequency response",
    )
