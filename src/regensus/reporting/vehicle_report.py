"""Vehicle report: a car with regenerative dampers against a baseline car, as one self-contained ``report.html``.

Figures as PNG + SVG + CSV (inlined as SVG), ``summary.csv`` in long form, ``summary.json``
and one CSV per table, with the conventions of the quarter-car study report
(:mod:`regensus.reporting.study_report`): contents, Δ % against the baseline with the
better value marked, a verdict generated from the numbers, clickable file links, mm for strokes.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from regensus.errors import SettingsError
from regensus.files import json_ready, output_folder
from regensus.plotting import new_figure
from regensus.reporting.page import FigureList, environment, run_meta
from regensus.reporting.study_report import fmt_percent, fmt_value, relative_change
from regensus.studies.vehicle_study import VehicleStudyResult, condition_tag, wh_per_100km
from regensus.studies.verdicts import EXACT_VALUE_TOLERANCE, Criterion, is_difference, recommend

#: figures of the report (``progress`` is called once per figure)
VEHICLE_REPORT_FIGURES = 5
#: published per-vehicle harvest of other cars, for context (not recomputed here)
LITERATURE: tuple[dict[str, str], ...] = (
    {
        "source": "Zuo & Zhang 2013",
        "vehicle": "mid-size passenger car",
        "condition": "96.5 km/h on good to average roads",
        "power": "100–400 W",
    },
    {
        "source": "Audi eROT (published by Audi)",
        "vehicle": "Audi test car, rotary electromechanical dampers",
        "condition": "German roads",
        "power": "100–150 W",
    },
    {
        "source": "Audi eROT (published by Audi)",
        "vehicle": "Audi test car, rotary electromechanical dampers",
        "condition": "from a new motorway to a rough country road",
        "power": "3–613 W",
    },
    {
        "source": "interconnected half-car harvesting system (published study)",
        "vehicle": "half car with an interconnected regenerative suspension",
        "condition": "ISO class C at 36 / 72 / 108 km/h",
        "power": "187 / 417 / 656 W",
    },
)
#: the report's tables, beside report.html
TABLE_FILES = ("summary.json", "summary.csv", "comparison.csv", "corners.csv", "modes.csv", "energy_ledger.csv")
#: the harvest table's quantities: (summary-key prefix, label, unit shown, scale to the unit shown)
COMPARED = (
    ("wk_rms_m_s2", "comfort: Wk RMS at the seat", "m/s²", 1.0),
    ("tire_load_ratio_max", "road holding: RMS dynamic / static tire load, worst corner", "-", 1.0),
    ("stroke_rms_m", "RMS stroke, worst corner", "mm", 1e3),
    ("power_suspension_w", "damper power: harvested (EMD) or dissipated (passive)", "W", 1.0),
)
_LINES = ("-", "--", ":", "-.")


def _kmh(u: float) -> str:
    return f"{u * 3.6:.4g}"


def comparison_rows(result: VehicleStudyResult, summary: list[dict]) -> list[dict]:
    """The harvest table: one row per class and speed; per quantity of :data:`COMPARED` the car's and the
    baseline's value (unit shown), the relative change against the baseline and whether it is better."""
    car, base = summary[0], summary[-1]
    rows = []
    for cls, u in result.conditions:
        t = condition_tag(cls, u)
        cells = []
        for prefix, label, unit, scale in COMPARED:
            key = f"{prefix}_{t}"
            d = relative_change(car[key], base[key])
            better = None
            if not is_difference(d, EXACT_VALUE_TOLERANCE):  # within the stated tolerance: no difference
                better = None
            elif d is not None and prefix != "power_suspension_w":
                better = d < 0  # lower is better for comfort, tire load and stroke
            elif d is not None:
                better = d > 0 and car[f"power_motor_w_{t}"] > 0  # more power, and harvested
            cells.append(
                {
                    "key": key,
                    "label": label,
                    "unit": unit,
                    "car": car[key] * scale,
                    "base": base[key] * scale,
                    "delta": d,
                    "better": better,
                    "same": d is not None and not is_difference(d, EXACT_VALUE_TOLERANCE),
                }
            )
        rows.append({"road_class": cls, "speed_m_s": u, "speed_km_h": u * 3.6, "cells": cells})
    return rows


#: the battery table's quantities per design: (summary-key prefix, label, unit)
AT_BATTERY = (
    ("power_motor_w", "mechanical power into the motors", "W"),
    ("power_in_w", "generators' electrical power P_in", "W"),
    ("power_stored_w", "power stored at the battery", "W"),
    ("efficiency_system", "system efficiency η_sys", "-"),
    ("stored_wh_per_100km", "stored per distance", "Wh/100 km"),
)


def has_chain(result: VehicleStudyResult) -> bool:
    """Whether a car of the study carries a harvesting chain (its summary has the power at its batteries)."""
    return any(d.chain is not None for d in result.designs)


def battery_rows(result: VehicleStudyResult, summary: list[dict]) -> list[dict]:
    """The battery table: one row per class and speed; per design, each quantity of :data:`AT_BATTERY` (None, shown
    '—', for a car without a chain: it stores nothing; the mechanical power into its motors is shown always)."""
    rows = []
    for cls, u in result.conditions:
        t = condition_tag(cls, u)
        values = {r["design"]: {prefix: r.get(f"{prefix}_{t}") for prefix, _, _ in AT_BATTERY} for r in summary}
        rows.append({"road_class": cls, "speed_m_s": u, "speed_km_h": u * 3.6, "values": values})
    return rows


def verdict_sentences(result: VehicleStudyResult, summary: list[dict]) -> list[str]:
    """The verdict, generated from the summary's numbers (see :func:`write_vehicle_report`)."""
    car, base = summary[0], summary[-1]
    cls, u = result.check_class, result.check_speed_m_s
    if (cls, u) not in result.conditions:
        cls, u = result.conditions[len(result.conditions) // 2]
    t = condition_tag(cls, u)
    p, wh = car[f"power_motor_w_{t}"], car[f"harvest_wh_per_100km_{t}"]
    diss = base[f"power_suspension_w_{t}"]
    out = []
    comfort = relative_change(car[f"wk_rms_m_s2_{t}"], base[f"wk_rms_m_s2_{t}"])
    tire = relative_change(car[f"tire_load_ratio_max_{t}"], base[f"tire_load_ratio_max_{t}"])

    def cost(d: float | None, what: str) -> str:
        if d is None:
            return f"no change in {what}"
        return f"{fmt_percent(d)} % {'higher' if d > 0 else 'lower'} {what}"

    pairs = (car, base)
    crit = [
        Criterion("damper power harvested", "W", tuple(r[f"power_motor_w_{t}"] for r in pairs), +1, goal="harvest"),
        Criterion("Wk RMS at the seat", "m/s²", tuple(r[f"wk_rms_m_s2_{t}"] for r in pairs), -1, goal="comfort"),
        Criterion(
            "worst-corner RMS dynamic / static tire load",
            "-",
            tuple(r[f"tire_load_ratio_max_{t}"] for r in pairs),
            -1,
            goal="road holding",
        ),
    ]
    lifts = [
        "3σ of its worst corner's dynamic tire load exceeds the static load (the tire leaves the road)"
        if 3.0 * r[f"tire_load_ratio_max_{t}"] > 1.0
        else None
        for r in pairs
    ]
    rec = recommend([result.design.label, result.baseline.label], crit, lifts)
    out.append(f"On class {cls} at {_kmh(u)} km/h: {rec.sentence}")

    s = (
        f"On class {cls} at {_kmh(u)} km/h ({result.tracks} tracks) {result.design.label} harvests "
        f"{fmt_value(p)} W ({fmt_value(wh)} Wh/100 km) with "
        f"{cost(comfort, 'Wk RMS')} ({fmt_value(car[f'wk_rms_m_s2_{t}'])} against "
        f"{fmt_value(base[f'wk_rms_m_s2_{t}'])} m/s²) and "
        f"{cost(tire, 'dynamic tire load')} ({fmt_value(car[f'tire_load_ratio_max_{t}'])} against "
        f"{fmt_value(base[f'tire_load_ratio_max_{t}'])} of the static load, worst corner) than {result.baseline.label}"
    )
    s += (
        f", whose passive dampers harvest nothing and dissipate {fmt_value(diss)} W."
        if result.baseline.passive
        else f", which harvests {fmt_value(base[f'power_motor_w_{t}'])} W."
    )
    out.append(s)
    powers = [car[f"power_motor_w_{condition_tag(c, v)}"] for c, v in result.conditions]
    if len(powers) > 1:
        lo, hi = int(np.argmin(powers)), int(np.argmax(powers))
        (c0, u0), (c1, u1) = result.conditions[lo], result.conditions[hi]
        out.append(
            f"Over the grid it harvests from {fmt_value(powers[lo])} W (class {c0} at {_kmh(u0)} km/h) to "
            f"{fmt_value(powers[hi])} W (class {c1} at {_kmh(u1)} km/h)."
        )
    sim_d = car["sim_power_relative_difference"]
    out.append(
        f"The {result.duration_s:g} s time-domain run on class {result.check_class} at {_kmh(result.check_speed_m_s)} km/h "
        f"gives {fmt_value(car['sim_power_suspension_w'])} W against {fmt_value(car['sim_spectral_power_suspension_w'])} W "
        f"spectral ({fmt_percent(sim_d)} % {'lower' if sim_d < 0 else 'higher'}: one finite random road), with an "
        f"energy-balance residual of {car['sim_energy_relative_residual']:.1e}."
    )
    for d, r in zip(result.designs, summary):  # at the batteries, where a car has a chain
        if f"power_stored_w_{t}" in r:
            out.append(
                f"Through its harvesting chain at every corner {d.label} stores {fmt_value(r[f'power_stored_w_{t}'])} W "
                f"at its batteries on class {cls} at {_kmh(u)} km/h ({fmt_value(r[f'stored_wh_per_100km_{t}'])} Wh/100 "
                f"km) of the {fmt_value(r[f'power_motor_w_{t}'])} W of mechanical power into its motors (generators "
                f"{fmt_value(r[f'power_in_w_{t}'])} W, system efficiency {fmt_percent(r[f'efficiency_system_{t}'])} %)."
            )
    if "route_energy_wh" in car:
        out.append(
            f"Over the route “{result.route_title}” ({fmt_value(car['route_distance_km'])} km) it harvests "
            f"{fmt_value(car['route_energy_wh'])} Wh ({fmt_value(car['route_wh_per_100km'])} Wh/100 km, "
            f"{fmt_value(car['route_mean_power_w'])} W on average)."
        )
    return out


def warning_design(message: str, result: VehicleStudyResult) -> str:
    """The design a vehicle-study warning belongs to: the label its message starts with (the study names the car
    first), else "both"."""
    for d in sorted(result.designs, key=lambda d: -len(d.label)):
        if message.startswith(d.label):
            return d.label
    return "both"


def corner_rows(result: VehicleStudyResult) -> list[dict]:
    """The per-corner table: one row per car, class and speed; each corner's damper power [W] (harvested by
    c_e, or dissipated by c_s for a car without EM damping), the total, and the worst corner's tire-load ratio."""
    rows = []
    for d in result.designs:
        for s in d.random_road:
            key = "power_damper_w" if d.passive else "power_motor_w"
            p = {c: s.corners[c][key] for c in s.corners}
            rows.append(
                {
                    "design": d.label,
                    "what": "dissipated" if d.passive else "harvested",
                    "road_class": s.road_class,
                    "speed_km_h": s.speed_m_s * 3.6,
                    "power": p,
                    "total": sum(p.values()),
                    "wh_100km": wh_per_100km(sum(p.values()), s.speed_m_s),
                    "ratio": max(d.tire_load_ratio(s).values()),
                }
            )
    return rows


def _modes_figure(result: VehicleStudyResult, figs: FigureList) -> None:
    fig, ax = new_figure(1, 2, figsize=(10, 3.6))
    frames = []
    width = 0.8 / len(result.designs)
    names = list(result.design.modes.mode_names)
    for j, d in enumerate(result.designs):
        m = d.modes.to_dataframe()[["mode", "natural_frequency_hz", "damped_frequency_hz", "damping_ratio"]]
        frames.append(m.assign(design=d.label))
        x = np.array([names.index(n) if n in names else np.nan for n in m["mode"]])
        ax[0, 0].bar(x + (j - 0.5) * width, m["natural_frequency_hz"], width, label=d.label)
        ax[0, 1].bar(x + (j - 0.5) * width, m["damping_ratio"], width, label=d.label)
    for a, lab in ((ax[0, 0], "undamped natural frequency [Hz]"), (ax[0, 1], "damping ratio [-]")):
        a.set_xticks(range(len(names)), [n.replace("_", " ") for n in names], rotation=30, ha="right")
        a.set_ylabel(lab)
        a.legend(loc="upper left")
    figs.add(
        fig,
        "modes",
        "Named modes of both cars: natural frequencies and damping ratios",
        "theory §9.1",
        pd.concat(frames, ignore_index=True),
        "Each mode is named by where its kinetic energy is (body heave, pitch, roll; wheel hop and axle tramp).",
    )


#: frequency-response panels: (output, road inputs in phase, label, unit)
FRF_PANELS = (
    ("heave_acceleration", ("fl", "fr", "rl", "rr"), "heave acceleration, all wheels in phase", "1/s²"),
    ("pitch_acceleration", ("fl", "fr"), "pitch acceleration, front wheels in phase", "rad/(s²·m)"),
    ("roll_acceleration", ("fl", "rl"), "roll acceleration, left wheels in phase", "rad/(s²·m)"),
    ("suspension_stroke_fl", ("fl",), "stroke fl, fl road alone", "mm/mm"),
    ("tire_load_fl", ("fl",), "tire load fl, fl road alone", "N/m"),
)
#: the half car's panels: its corners are the axles (the mean of their two tracks, theory §9.2), and it has no roll
HALF_FRF_PANELS = (
    ("heave_acceleration", ("f", "r"), "heave acceleration, both axles in phase", "1/s²"),
    ("pitch_acceleration", ("f",), "pitch acceleration, front axle's road", "rad/(s²·m)"),
    ("suspension_stroke_f", ("f",), "stroke f, f road alone", "mm/mm"),
    ("tire_load_f", ("f",), "tire load f (both tires), f road alone", "N/m"),
)


def frf_panels(model: str) -> tuple[tuple[str, tuple[str, ...], str, str], ...]:
    """The frequency-response panels of the report for the ``model`` (``"full"`` or ``"half"``): output, the
    corners whose road moves together (1 m each), title, unit."""
    return HALF_FRF_PANELS if model == "half" else FRF_PANELS


def _frf_figure(result: VehicleStudyResult, figs: FigureList) -> None:
    fig, ax = new_figure(2, 3, figsize=(11, 6.2))
    flat = ax.ravel()
    frames = []
    half = result.design.vehicle.model == "half"
    panels = frf_panels("half" if half else "full")
    for k, (out, inputs, label, unit) in enumerate(panels):
        for j, d in enumerate(result.designs):
            fr = d.frequency_response
            h = sum(fr[out, c] for c in inputs)
            mag = np.abs(h)
            flat[k].loglog(fr.frequency_hz, mag, _LINES[j % 4], label=d.label)
            frames.append(
                pd.DataFrame(
                    {
                        "frequency_hz": fr.frequency_hz,
                        "output": out,
                        "inputs": "+".join(inputs),
                        "design": d.label,
                        "magnitude": mag,
                        "phase_deg": np.degrees(np.angle(h)),
                    }
                )
            )
        flat[k].set_title(label)
        flat[k].set_xlabel("frequency [Hz]")
        flat[k].set_ylabel(f"|response| [{unit}]")
        flat[k].legend(loc="lower left")
    for a in flat[len(panels) :]:
        a.set_visible(False)
    figs.add(
        fig,
        "frequency_response",
        "Frequency responses per metre of road: heave and pitch acceleration; stroke and tire load (f), half car"
        if half
        else "Frequency responses per metre of road: heave, pitch, roll acceleration; stroke and tire load (fl)",
        "theory §9.1",
        pd.concat(frames, ignore_index=True),
        "Half car (pitch plane): each corner is an axle on the mean of its two tracks; body responses to the road "
        "under the named axles moving together (the other flat), corner responses to the front axle's road alone. "
        "Magnitudes per metre of road displacement."
        if half
        else "Body responses to the road under the named wheels moving together (the others flat); corner responses "
        "to the front-left road alone. Magnitudes per metre of road displacement.",
    )


def _harvest_figures(result: VehicleStudyResult, summary: list[dict], figs: FigureList) -> None:
    rows = []
    for r in summary:
        for c, u in result.conditions:
            t = condition_tag(c, u)
            rows.append(
                {
                    "design": r["design"],
                    "road_class": c,
                    "speed_m_s": u,
                    "speed_km_h": u * 3.6,
                    "power_motor_w": r[f"power_motor_w_{t}"],
                    "power_damper_w": r[f"power_damper_w_{t}"],
                    "harvest_wh_100km": r[f"harvest_wh_per_100km_{t}"],
                    "wk_rms_m_s2": r[f"wk_rms_m_s2_{t}"],
                    "tire_load_ratio_max": r[f"tire_load_ratio_max_{t}"],
                    "stroke_rms_mm": r[f"stroke_rms_m_{t}"] * 1e3,
                }
            )
    df = pd.DataFrame(rows)
    fig, ax = new_figure(1, 2, figsize=(10, 4.6))
    colours = {c: f"C{i}" for i, c in enumerate(result.classes)}
    for j, d in enumerate(result.designs):
        sub = df[df.design == d.label]
        key = "power_damper_w" if d.passive else "power_motor_w"
        for c in result.classes:
            s = sub[sub.road_class == c]
            what = "dissipated" if d.passive else "harvested"
            ax[0, 0].plot(
                s.speed_km_h, s[key], _LINES[j % 4], marker="o", color=colours[c], label=f"{d.label} {what}, {c}"
            )
            if not d.passive:
                ax[0, 1].plot(s.speed_km_h, s.harvest_wh_100km, marker="o", color=colours[c], label=f"class {c}")
    ax[0, 0].set_yscale("log")
    ax[0, 0].set_xlabel("speed [km/h]")
    ax[0, 0].set_ylabel("mean power, whole car [W]")
    fig.legend(*ax[0, 0].get_legend_handles_labels(), loc="outside lower center", ncols=4, fontsize=7)
    ax[0, 1].set_yscale("log")
    ax[0, 1].set_xlabel("speed [km/h]")
    ax[0, 1].set_ylabel(f"{result.design.label} harvest [Wh/100 km]")
    ax[0, 1].legend()
    figs.add(
        fig,
        "harvest",
        "Whole-car power against speed per ISO 8608 class; harvest per distance",
        "theory §9.2",
        df,
        f"Solid: {result.design.label} (harvested by c_e); dashed: {result.baseline.label} "
        "(its passive dampers harvest nothing: the power they dissipate). Exact spectral statistics with the "
        f"left/right cross-spectra ({result.tracks} tracks).",
    )
    fig, ax = new_figure(1, 3, figsize=(11, 4.4))
    for j, d in enumerate(result.designs):
        sub = df[df.design == d.label]
        for c in result.classes:
            s = sub[sub.road_class == c]
            for k, col in enumerate(("wk_rms_m_s2", "tire_load_ratio_max", "stroke_rms_mm")):
                ax[0, k].plot(
                    s.speed_km_h, s[col], _LINES[j % 4], marker="o", color=colours[c], label=f"{d.label}, {c}"
                )
    for k, lab in enumerate(("Wk RMS at the seat [m/s²]", "RMS dynamic / static tire load [-]", "RMS stroke [mm]")):
        ax[0, k].set_yscale("log")
        ax[0, k].set_xlabel("speed [km/h]")
        ax[0, k].set_ylabel(lab)
    fig.legend(*ax[0, 0].get_legend_handles_labels(), loc="outside lower center", ncols=4, fontsize=7)
    figs.add(
        fig,
        "comfort",
        "Comfort, road holding and stroke against speed per class",
        "theory §9.2, §9.4",
        df,
        f"Solid: {result.design.label}; dashed: {result.baseline.label}. Road holding and stroke: the worst corner.",
    )


def _check_figure(result: VehicleStudyResult, figs: FigureList) -> None:
    fig, ax = new_figure(figsize=(10, 3.4))
    rows = []
    for d in result.designs:
        sim = d.simulation.summary()["corners"]
        for c in d.vehicle.corners:
            st = d.check_statistics.corners[c]
            rows.append(
                {
                    "design": d.label,
                    "corner": c,
                    "power_time_domain_w": sim[c]["power_motor_mean_w"] + sim[c]["power_damper_mean_w"],
                    "power_spectral_w": st["power_motor_w"] + st["power_damper_w"],
                }
            )
    df = pd.DataFrame(rows)
    labels = [f"{r.design} {r.corner}" for r in df.itertuples()]
    x = np.arange(len(df))
    ax[0, 0].bar(x - 0.2, df.power_time_domain_w, 0.4, label=f"time domain ({result.duration_s:g} s)")
    ax[0, 0].bar(x + 0.2, df.power_spectral_w, 0.4, label="spectral (exact)")
    ax[0, 0].set_xticks(x, labels, fontsize=7, rotation=25, ha="right")
    ax[0, 0].set_ylabel("mean damper power per corner [W]")
    fig.legend(*ax[0, 0].get_legend_handles_labels(), loc="outside right upper")
    figs.add(
        fig,
        "time_domain_check",
        "Time-domain check: mean damper power per corner, time domain against spectral",
        "theory §9.3",
        df,
        f"Road: {result.check_road()}. Harvested for the EMD car, dissipated for the passive one.",
    )


def write_vehicle_report(
    result: VehicleStudyResult,
    output_dir: str | Path,
    command: str | None = None,
    progress: Callable[[str], None] | None = None,
) -> Path:
    """Write the vehicle study's files into ``output_dir``; returns the path of ``report.html``.

    Parameters
    ----------
    result : VehicleStudyResult
        From :func:`~regensus.studies.vehicle_study.run_vehicle_study`.
    output_dir : str or Path
        The report folder (created; ``figures/`` inside).
    command : str, optional
        The command line shown in the report (default: ``sys.argv``).
    progress : callable, optional
        Called with a message after each of the :data:`VEHICLE_REPORT_FIGURES` figures.

    Returns
    -------
    Path
        ``output_dir/report.html``.

    Raises
    ------
    SettingsError
        For a ``result`` that is not a VehicleStudyResult or a ``progress`` that is not callable.
    OutputError
        When ``output_dir`` or ``figures/`` cannot be a folder.
    """
    if not isinstance(result, VehicleStudyResult):
        raise SettingsError(
            f"write_vehicle_report needs the VehicleStudyResult of run_vehicle_study, got {type(result).__name__}"
        )
    if progress is not None and not callable(progress):
        raise SettingsError(f"progress must be a function of one message, got {type(progress).__name__}")
    out = output_folder(output_dir, "report folder")
    output_folder(out / "figures", "figures folder")
    figs = FigureList(out, progress or (lambda _msg: None), VEHICLE_REPORT_FIGURES, "vehicle report")
    summary = result.summary()
    _modes_figure(result, figs)
    _frf_figure(result, figs)
    _harvest_figures(result, summary, figs)
    _check_figure(result, figs)

    comparison = comparison_rows(result, summary)
    car_l, base_l = result.design.label, result.baseline.label
    files, battery, route_rows = _write_tables(result, summary, comparison, out)
    files += [p for f in figs.items for p in f["files"]]

    meta: dict[str, Any] = run_meta(command or " ".join(sys.argv), result.elapsed_s)
    verdict = verdict_sentences(result, summary)
    _write_summary_json(out, result, summary, meta, verdict)
    html = (
        environment()
        .get_template("vehicle_report.html")
        .render(
            title=f"Vehicle report: {car_l} against {base_l}",
            meta=meta,
            result=result,
            summary=summary,
            car=result.design,
            base=result.baseline,
            comparison=comparison,
            compared=COMPARED,
            corner_names=list(result.design.vehicle.corners),
            corners=corner_rows(result),
            battery=battery,
            at_battery=AT_BATTERY,
            ledgers=[
                {
                    "design": d.label,
                    "rows": d.simulation.ledger.to_dataframe().to_dict(orient="records"),
                    "total": d.simulation.ledger.to_dict(),
                    "sim": summary[k],
                }
                for k, d in enumerate(result.designs)
            ],
            modes=[(d.label, d.modes.to_dataframe().to_dict(orient="records")) for d in result.designs],
            verdict=verdict,
            literature=LITERATURE,
            figures=figs.items,
            route=result.design.route.to_dict() if result.design.route is not None else None,
            route_rows=route_rows,
            base_route=result.baseline.route.to_dict() if result.baseline.route is not None else None,
            warnings=[{"design": warning_design(w, result), "warning": w} for w in result.warnings],
            files=files,
        )
    )
    path = out / "report.html"
    path.write_text(html, encoding="utf-8")
    return path


def _write_summary_json(
    out: Path, result: VehicleStudyResult, summary: list[dict], meta: dict[str, Any], verdict: list[str]
) -> None:
    """Write ``summary.json``: the run's metadata, the summary, verdict, warnings, literature, ledgers and routes
    (the renamed keys' new names beside the old, :func:`~regensus.quantities.with_deprecations`)."""
    payload = json_ready(
        {
            "title": f"{result.design.label} against {result.baseline.label}",
            "meta": meta,
            "summary": summary,
            "verdict": verdict,
            "warnings": list(result.warnings),
            "literature": list(LITERATURE),
            "energy_ledger": [{"design": d.label, **d.simulation.ledger.to_dict()} for d in result.designs],
            "route": {d.label: d.route.to_dict() for d in result.designs if d.route is not None},
        }
    )
    from regensus.quantities import with_deprecations

    (out / "summary.json").write_text(json.dumps(with_deprecations(payload), indent=2), encoding="utf-8")


def _write_tables(
    result: VehicleStudyResult, summary: list[dict], comparison: list[dict], out: Path
) -> tuple[list[str], list[dict], list[dict]]:
    """Write the report's CSV tables into ``out``.

    Returns the table files written (``battery.csv`` with a chain, ``route.csv`` with a route), the
    battery rows and the route's segment rows, which the page shows.
    """
    result.to_dataframe().to_csv(out / "summary.csv", index=False)
    _comparison_table(comparison).to_csv(out / "comparison.csv", index=False)
    _corner_table(result).to_csv(out / "corners.csv", index=False)
    pd.concat([d.modes.to_dataframe().assign(design=d.label) for d in result.designs]).to_csv(
        out / "modes.csv", index=False
    )
    ledgers = []
    for d in result.designs:
        lg = d.simulation.ledger.to_dataframe()
        lg.insert(0, "design", d.label)
        ledgers.append(lg)
    ledger_df = pd.concat(ledgers, ignore_index=True)
    ledger_df.to_csv(out / "energy_ledger.csv", index=False)
    files = list(TABLE_FILES)
    battery = battery_rows(result, summary) if has_chain(result) else []
    if battery:
        pd.DataFrame(
            [
                {"design": name, "road_class": b["road_class"], "speed_m_s": b["speed_m_s"], **vals}
                for b in battery
                for name, vals in b["values"].items()
            ]
        ).to_csv(out / "battery.csv", index=False)
        files.append("battery.csv")
    route_rows: list[dict] = []
    if result.design.route is not None:
        rdf = pd.concat([d.route.to_dataframe().assign(design=d.label) for d in result.designs if d.route is not None])
        rdf.columns = [c.replace("_per_", "_") for c in rdf.columns]
        rdf.to_csv(out / "route.csv", index=False)
        files.append("route.csv")
        route_rows = result.design.route.to_dict()["segments"]
    return files, battery, route_rows


def _comparison_table(comparison: list[dict]) -> pd.DataFrame:
    """``comparison.csv``: one row per road condition and compared quantity, design beside baseline."""
    return pd.DataFrame(
        [
            {
                "road_class": r["road_class"],
                "speed_m_s": r["speed_m_s"],
                "quantity": c["key"].rsplit(f"_{condition_tag(r['road_class'], r['speed_m_s'])}", 1)[0],
                "unit": c["unit"],
                "value_design": c["car"],
                "value_baseline": c["base"],
                "relative_change": c["delta"],
            }
            for r in comparison
            for c in r["cells"]
        ]
    )


def _corner_table(result: VehicleStudyResult) -> pd.DataFrame:
    """``corners.csv``: each design's power, stroke and tire load per corner and road condition."""
    corners = []
    for d in result.designs:
        for s in d.random_road:
            ratio = d.tire_load_ratio(s)
            for c, row in s.corners.items():
                corners.append(
                    {
                        "design": d.label,
                        "road_class": s.road_class,
                        "speed_m_s": s.speed_m_s,
                        "corner": c,
                        "power_motor_w": row["power_motor_w"],
                        "power_damper_w": row["power_damper_w"],
                        "harvest_wh_100km": wh_per_100km(row["power_motor_w"], s.speed_m_s),
                        "suspension_stroke_rms_m": row["suspension_stroke_rms"],
                        "tire_load_rms_n": row["tire_load_rms"],
                        "tire_load_ratio": ratio[c],
                    }
                )
    return pd.DataFrame(corners)


__all__ = [
    "AT_BATTERY",
    "LITERATURE",
    "VEHICLE_REPORT_FIGURES",
    "battery_rows",
    "comparison_rows",
    "verdict_sentences",
    "write_vehicle_report",
]
