"""Study report: figures (PNG + SVG), tables (CSV), ``summary.json`` and one self-contained ``report.html``.

The HTML inlines every figure as SVG, so it needs no network and no side
files; it prints cleanly (figures never split across pages).
"""

from __future__ import annotations

import json
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from regensus.checks import G_ACC
from regensus.errors import SettingsError
from regensus.files import json_ready, output_folder
from regensus.parameters.presets import load_preset
from regensus.parameters.suspension import parameter_info
from regensus.plotting import (
    new_figure,
    plot_force_loops,
    plot_frequency_responses,
    plot_harmonic_sweep,
    plot_inertance_sweep,
    plot_output_psds,
    plot_road_psd,
    plot_time_series,
)
from regensus.quantities import RENAMED_KEYS
from regensus.reporting.page import FigureList, environment, run_meta
from regensus.roads import ISO_CLASSES, iso8608_psd_temporal
from regensus.studies.scenario import StudyResult
from regensus.studies.tables import long_summary

#: figures in the study report (``write_report`` calls its ``progress`` once per figure)
REPORT_FIGURES = 7


def write_report(
    result: StudyResult,
    output_dir: str | Path,
    command: str | None = None,
    progress: Callable[[str], None] | None = None,
) -> Path:
    """Write the study's files into ``output_dir``; returns the path of ``report.html``.

    ``progress`` (a function of one message), if given, is called after each of the
    :data:`REPORT_FIGURES` figures is written. Raises :class:`~regensus.errors.OutputError` in one
    line if ``output_dir`` or its ``figures`` sub-folder cannot be a folder.
    """
    if not isinstance(result, StudyResult):
        raise SettingsError(f"write_report needs the StudyResult of run_study, got {type(result).__name__}")
    if progress is not None and not callable(progress):
        raise SettingsError(f"progress must be a function of one message, got {type(progress).__name__}")
    out = output_folder(output_dir, "report folder")
    output_folder(out / "figures", "figures folder")
    figs = FigureList(out, progress or (lambda _msg: None), REPORT_FIGURES)
    sus = result.suspensions
    sc = result.scenario

    _inertance_figure(figs, result)
    _frequency_response_figure(figs, result)
    _harmonic_figure(figs, result)
    _road_psd_figure(figs)
    keys, t_run = _simulation_figure(figs, result)
    _output_psd_figure(figs, result, keys, t_run)
    _force_loop_figure(figs, result)

    # tables
    summary = result.summary()
    long_summary(result, summary).to_csv(out / "summary.csv", index=False)
    rr = pd.DataFrame([dict(suspension=r.model.label, **random_road_record(s)) for r in sus for s in r.random_road])
    random_road_table(result).to_csv(out / "random_road.csv", index=False)
    ledgers = [dict(suspension=r.model.label, **r.simulation.energy.to_dict()) for r in sus]
    pd.DataFrame(ledgers).to_csv(out / "energy_ledger.csv", index=False)
    params = _parameter_rows(result)
    pd.DataFrame(params).to_csv(out / "parameters.csv", index=False)

    base = baseline_index(summary)
    tolerances = sim_tolerances(result)
    comparison = comparison_rows(summary, base, tolerances)
    _comparison_table(comparison, summary, base).to_csv(out / "comparison.csv", index=False)
    static = [(r.model.params.m_s + r.model.params.m_u) * G_ACC for r in sus]
    verdict = verdict_sentences(summary, base, sc, static)
    _mark_differing(params, len(sus))
    random_rows = _random_road_rows(result, rr, summary[base]["suspension"])

    meta: dict[str, Any] = run_meta(command or " ".join(sys.argv), result.elapsed_s)
    payload = json_ready(
        {
            "title": sc.title,
            "meta": meta,
            "scenario": sc.model_dump(),
            "summary": summary,
            "random_road": rr.to_dict(orient="records"),
            "energy_ledger": ledgers,
            "verdict": verdict,
            "warnings": result.warnings,
        }
    )
    from regensus.quantities import with_deprecations

    (out / "summary.json").write_text(json.dumps(with_deprecations(payload), indent=2), encoding="utf-8")

    html = (
        environment()
        .get_template("report.html")
        .render(
            label=summary_label,
            title=sc.title,
            meta=meta,
            scenario=sc,
            summary=summary,
            figures=figs.items,
            params=params,
            ledgers=ledgers,
            random_road=random_rows,
            base=base,
            others=[r["suspension"] for k, r in enumerate(summary) if k != base],
            comparison=comparison,
            verdict=verdict,
            warnings=result.warnings,
            tolerances={RENAMED_KEYS.get(k, k): v for k, v in tolerances.items()},  # the keys' current names
            spectral_tolerance=row_tolerance("", None),
            files=[*TABLE_FILES, *(p for f in figs.items for p in f["files"])],
            presets={s.preset: load_preset(s.preset) for s in sc.suspensions},
        )
    )
    path = out / "report.html"
    path.write_text(html, encoding="utf-8")
    return path


def _inertance_figure(figs: FigureList, result: StudyResult) -> None:
    """Natural frequencies against inertance (theory §1.3) for the first suspension."""
    sus = result.suspensions
    fig, ax = new_figure()
    b0 = float(sus[0].model.params.inertance)
    plot_inertance_sweep(sus[0].inertance_sweep, ax=ax[0, 0], mark_kg=b0)
    fn0 = sus[0].modes.natural_frequencies_hz
    figs.add(
        fig,
        "modes_vs_inertance",
        f"Natural frequencies against inertance ({sus[0].model.label})",
        "theory §1.3",
        sus[0].inertance_sweep.to_dataframe(),
        f"Undamped body and wheel-hop modes; the dotted line marks {sus[0].model.label}'s b = {b0:.3g} kg "
        f"(body {fn0[0]:.3g} Hz, wheel hop {fn0[1]:.3g} Hz).",
    )


def _frequency_response_figure(figs: FigureList, result: StudyResult) -> None:
    """Bode plots of BA, DTD and SWS (theory §1.4) for every suspension and variant."""
    outs = ["body_acceleration", "tire_deflection", "suspension_stroke"]
    fig, ax = new_figure(1, 3, figsize=(11, 3.4))
    responses = [r.frequency_response for r in result.suspensions] + result.variants
    plot_frequency_responses(responses, outputs=outs, axes=ax[0])
    long = pd.concat([r.to_dataframe().assign(suspension=r.label) for r in responses])
    figs.add(fig, "frequency_response", "Frequency responses from road displacement: BA, DTD, SWS", "theory §1.4", long)


def _harmonic_figure(figs: FigureList, result: StudyResult) -> None:
    """The harmonic sweep (theory §4): RMS body acceleration and mean absorbed power."""
    sus, sc = result.suspensions, result.scenario
    fig, ax = new_figure(1, 2, figsize=(10, 3.4))
    labels = [r.model.label for r in sus]
    plot_harmonic_sweep(
        [r.harmonic for r in sus], labels, "body_acceleration_rms", "RMS body acceleration [m/s²]", ax=ax[0, 0]
    )
    plot_harmonic_sweep(
        [r.harmonic for r in sus], labels, "power_absorbed_w", "mean absorbed power [W]", ax=ax[0, 1], logy=True
    )
    hl = pd.concat([r.harmonic.to_dataframe().assign(suspension=r.model.label) for r in sus])
    figs.add(
        fig,
        "harmonic_sweep",
        f"Sine road of {sc.harmonic.amplitude_m * 1e3:g} mm: comfort and absorbed power",
        "theory §4",
        hl,
    )


def _road_psd_figure(figs: FigureList) -> None:
    """ISO 8608 road displacement PSDs (theory §2), classes A–H at 36 and 108 km/h."""
    fig, ax = new_figure(1, 2, figsize=(10, 3.4))
    f = np.geomspace(0.1, 100, 300)
    psd = []
    for k, u in enumerate((10.0, 30.0)):
        curves = {c: iso8608_psd_temporal(f, c, u) for c in ISO_CLASSES}
        plot_road_psd(f, {f"class {c}": v for c, v in curves.items()}, ax=ax[0, k])
        ax[0, k].set_title(f"{u:g} m/s ({u * 3.6:g} km/h)")
        psd += [
            pd.DataFrame({"frequency_hz": f, "road_class": c, "speed_m_s": u, "psd_m2_hz": v})
            for c, v in curves.items()
        ]
    figs.add(
        fig,
        "road_psd",
        "ISO 8608 road displacement PSDs, classes A–H at 36 and 108 km/h",
        "theory §2",
        pd.concat(psd, ignore_index=True),
    )


def _simulation_figure(figs: FigureList, result: StudyResult) -> tuple[str, float]:
    """The time-domain run (theory §1.1 outputs) on the scenario's road, a window in the middle of the run.

    Returns the line-style key of the suspensions (``"A solid, B dashed"``) and the run's length [s],
    which the output-PSD caption repeats.
    """
    sus = result.suspensions
    sims = [r.simulation for r in sus]
    t_lo, t_hi = time_window(sims[0].time_s, TIME_WINDOW_S)
    shown = ("road", "body_acceleration", "suspension_stroke", "damper_force", "power_damper")
    fig, ax = new_figure(len(shown), 1, figsize=(9, 8.5), sharex=True)
    plot_time_series(sims, outputs=shown, axes=ax[:, 0], t_range=(t_lo, t_hi), figure_legend=True)
    sim_tab = pd.concat([_window_table(r.simulation, t_lo, t_hi).assign(suspension=r.model.label) for r in sus])
    keys = ", ".join(f"{r.model.label} {line_key(j)}" for j, r in enumerate(sus))
    t_run = float(sims[0].time_s[-1] - sims[0].time_s[0])
    figs.add(
        fig,
        "simulation",
        f"Time response on {sims[0].road}: road input, body acceleration, stroke, damper force, damper power",
        "theory §1.1",
        sim_tab,
        f"Window {t_lo:g}–{t_hi:g} s of the {t_run:g} s run (its middle). {keys}. Damper power is "
        "(c_s + c_e)(ẋ_u − ẋ_s)²: harvested by c_e for an EMD, heat in the oil for a passive damper.",
    )
    return keys, t_run


def _output_psd_figure(figs: FigureList, result: StudyResult, keys: str, t_run: float) -> None:
    """Output PSDs (Welch, whole run) against the road model's PSD and |H(f)|² G_d(f) (theory §2, §1.4)."""
    sus = result.suspensions
    sims = [r.simulation for r in sus]
    road_model = _road_model_psd(result.scenario.simulation.road)
    theory = {}
    if road_model is not None:
        for r in sus:
            fr = r.frequency_response
            G = road_model(fr.frequency_hz)
            for name in ("body_acceleration", "suspension_stroke", "tire_load"):
                if name in fr.outputs:
                    theory[(r.model.label, name)] = (fr.frequency_hz, np.abs(fr[name]) ** 2 * G)
    fig, ax = new_figure(2, 2, figsize=(10, 6.4))
    f_road = np.geomspace(0.2, 50.0, 200)
    plot_output_psds(
        sims,
        outputs=("body_acceleration", "suspension_stroke", "tire_load"),
        axes=ax.ravel(),
        road_psd=None if road_model is None else (f_road, road_model(f_road)),
        theory=theory,
        segment_s=PSD_SEGMENT_S,
    )
    psd_tab = pd.concat([_psd_table(r.simulation).assign(suspension=r.model.label) for r in sus])
    figs.add(
        fig,
        "output_psd",
        "Power spectral densities of the road input and of BA, SWS and tire load",
        "theory §2, §1.4",
        psd_tab,
        f"Welch estimates over the whole {t_run:g} s run (Hann, {PSD_SEGMENT_S:g} s segments, 50 % overlap); "
        + (
            "dashed: the road model's ISO 8608 PSD; thin lines: |H(f)|² G_d(f) from the frequency response. "
            if road_model is not None
            else ""
        )
        + f"{keys}.",
    )


def _force_loop_figure(figs: FigureList, result: StudyResult) -> None:
    """Damper force–displacement loops (theory §3.5) at the scenario's loop frequency."""
    sus = result.suspensions
    fig, ax = new_figure()
    plot_force_loops([lp for r in sus for lp in r.loops], ax=ax[0, 0])
    lt = pd.concat(
        [lp.to_dataframe().assign(suspension=lp.label, amplitude_m=lp.amplitude_m) for r in sus for lp in r.loops]
    )
    figs.add(
        fig,
        "force_loops",
        f"Damper force–displacement loops at {result.scenario.loop.frequency_hz:g} Hz",
        "theory §3.5",
        lt,
        "Colour: stroke amplitude; line style: suspension. c_eq = ΔW / (π ω A²), the loop's equivalent damping.",
    )


def _parameter_rows(result: StudyResult) -> list[dict[str, Any]]:
    """``parameters.csv``'s rows: every set parameter of every suspension with its unit, description and
    source (``override`` for a scenario's ``set``, else the preset's source, ``derived`` or ``default``)."""
    info = parameter_info()
    params = []
    for spec, r in zip(result.scenario.suspensions, result.suspensions):
        preset = load_preset(spec.preset)
        vals = r.model.params.values()
        for name, field_meta in info.items():
            v = vals[name]
            if v is None:
                continue
            src = (
                "override"
                if name in spec.set
                else preset.sources.get(name, "derived" if name in ("b", "c_e") else "default")
            )
            params.append(
                {
                    "suspension": r.model.label,
                    "name": name,
                    "value": v,
                    "unit": field_meta["unit"],
                    "description": field_meta["description"],
                    "source": src,
                    "assumed": name in preset.assumed,
                }
            )
    return params


def _comparison_table(comparison: list[dict[str, Any]], summary: list[dict[str, Any]], base: int) -> pd.DataFrame:
    """``comparison.csv``: one row per compared quantity, each suspension's value and its delta to the baseline."""
    return pd.DataFrame(
        [
            {
                "key": c["key"],
                "quantity": c["label"],
                "unit": c["si_unit"],
                **{f"value_{lab}": v for lab, v in zip(c["suspensions"], c["values"])},
                **{f"delta_vs_{summary[base]['suspension']}_{lab}": d for lab, d in zip(c["suspensions"], c["deltas"])},
                "better": c["winner"],
                "tolerance": c["tolerance"] if c["direction"] else None,
            }
            for c in comparison
        ]
    )


def _mark_differing(params: list[dict[str, Any]], n_suspensions: int) -> None:
    """Mark (``differs``) the parameters that tell the designs apart or that the scenario overrides; the page
    shows those first (all in a ``<details>``). With one suspension, every non-default one is marked."""
    by_name: dict[str, set] = {}
    for p_ in params:
        by_name.setdefault(p_["name"], set()).add(repr(p_["value"]))
    for p_ in params:
        p_["differs"] = (
            len(by_name[p_["name"]]) > 1
            or p_["source"] == "override"
            or n_suspensions == 1
            and (p_["source"] != "default")
        )


def _random_road_rows(result: StudyResult, rr: pd.DataFrame, base_label: str) -> list[dict[str, Any]]:
    """The page's random-road rows: each record with its delta to the baseline suspension's record on the
    same class and speed, and its electrical power (the suspension's electrical share of the motor power;
    ``None`` without a share)."""
    shares = {r.model.label: r.electrical_share() for r in result.suspensions}
    random_rows: list[dict[str, Any]] = []
    for r in rr.to_dict(orient="records"):
        b = next(
            x
            for x in rr.to_dict(orient="records")
            if x["suspension"] == base_label and x["road_class"] == r["road_class"] and x["speed_m_s"] == r["speed_m_s"]
        )
        r.update(delta_of(r, b))
        share = shares[r["suspension"]]
        r["power_electrical_w"] = None if share is None else share * float(r["power_motor_w"])
        random_rows.append(r)
    return random_rows


def random_road_record(s) -> dict[str, Any]:
    """A random-road result as in ``summary.json``: its JSON keys (``band_hz`` a list), plus the band's
    edges ``band_low_hz``, ``band_high_hz`` [Hz] as numbers."""
    return {**s.to_dict(), "band_low_hz": float(s.band_hz[0]), "band_high_hz": float(s.band_hz[1])}


def random_road_table(result: StudyResult) -> pd.DataFrame:
    """``random_road.csv``: one row per suspension, ISO 8608 class and speed; ``suspension`` then the columns of
    :meth:`~regensus.analysis.random_road.RandomRoadStatistics.to_dataframe` (unit-suffixed, the band as
    ``band_low_hz`` and ``band_high_hz`` [Hz])."""
    frames = []
    for r in result.suspensions:
        for s in r.random_road:
            d = s.to_dataframe()
            d.insert(0, "suspension", r.model.label)
            frames.append(d)
    return pd.concat(frames, ignore_index=True)


_QUANTITIES = (  # summary-key prefix → (label, unit)
    ("c_s_ns_per_m", "passive damping c_s", "N·s/m"),
    ("c_e_ns_per_m", "EM damping c_e", "N·s/m"),
    ("b_kg", "inertance b", "kg"),
    ("body_mode_hz", "body mode (undamped)", "Hz"),
    ("wheel_hop_mode_hz", "wheel-hop mode (undamped)", "Hz"),
    ("body_damping_ratio", "body-mode damping ratio", "-"),
    ("ba_rms_m_s2", "RMS body acceleration", "m/s²"),
    ("dtd_rms_m", "RMS dynamic tire deformation", "m"),
    ("sws_rms_m", "RMS suspension stroke", "m"),
    ("tire_load_rms_n", "RMS dynamic tire load", "N"),
    ("power_absorbed_w", "mean power absorbed by c_s + c_e", "W"),
    ("power_motor_w", "mean mechanical power into the EM damping c_e", "W"),
    ("power_electrical_w", "mean electrical power to the store (c_e's power less the winding loss)", "W"),
    ("sim_ba_rms_m_s2", "simulated RMS body acceleration", "m/s²"),
    ("sim_mean_power_motor_w", "simulated mean mechanical power into c_e", "W"),
    ("sim_mean_power_electrical_w", "simulated mean electrical power to the store", "W"),
    ("sim_energy_relative_residual", "simulated energy-balance residual (relative)", "-"),
    ("loop_c_eq_ns_per_m", "loop equivalent damping", "N·s/m"),
)


def summary_label(key: str) -> tuple[str, str]:
    """Human label and unit of a summary key, e.g. ``ba_rms_m_s2_C_at_16.667_m_s`` →
    ("RMS body acceleration, ISO 8608 class C at 16.667 m/s", "m/s²")."""

    for prefix, label, unit in sorted(_QUANTITIES, key=lambda q: -len(q[0])):
        if key == prefix or key.startswith(prefix + "_"):
            rest = key[len(prefix) + 1 :]
            m = re.fullmatch(r"([A-H])_at_([\d.]+)_m_s", rest)
            if m:
                return f"{label}, ISO 8608 class {m[1]} at {m[2]} m/s", unit
            m = re.fullmatch(r"sine_([\d.]+)hz", rest)
            if m:
                return f"{label}, sine road at {m[1]} Hz", unit
            m = re.fullmatch(r"([\d.]+)mm", rest)
            if m:
                return f"{label}, stroke {m[1]} mm", unit
            return (f"{label} ({rest})" if rest else label), unit
    return key, ""


#: length of the time-series figure's window [s], centred on the run's middle
TIME_WINDOW_S = 5.0
#: Welch segment length of the PSD figure [s]
PSD_SEGMENT_S = 4.0
#: the report's tables, beside report.html
TABLE_FILES = (
    "summary.json",
    "summary.csv",
    "comparison.csv",
    "random_road.csv",
    "energy_ledger.csv",
    "parameters.csv",
)
_LINE_NAMES = (("blue", "solid"), ("orange", "dashed"), ("green", "dotted"), ("red", "dash-dot"))
_COLOURS = ("blue", "orange", "green", "red", "purple", "brown", "pink", "grey", "olive", "cyan")


def line_key(j: int) -> str:
    """How the ``j``-th result is drawn in the time-series and PSD figures, in words ("blue solid")."""
    return f"{_COLOURS[j % 10]} {_LINE_NAMES[j % 4][1]}"


def time_window(time_s, width_s: float) -> tuple[float, float]:
    """The ``width_s`` [s] window centred on the middle of ``time_s`` (the whole run if shorter) [s]."""
    t0, t1 = float(time_s[0]), float(time_s[-1])
    if t1 - t0 <= width_s:
        return t0, t1
    mid = 0.5 * (t0 + t1)
    return mid - 0.5 * width_s, mid + 0.5 * width_s


def _window_table(sim, t_lo: float, t_hi: float) -> pd.DataFrame:
    d = sim.to_dataframe()
    d["power_damper_w"] = (sim.c_s + sim.c_e) * (sim.states[:, 3] - sim.states[:, 1]) ** 2
    return d.loc[(d.time_s >= t_lo) & (d.time_s <= t_hi)].reset_index(drop=True)


def _psd_table(sim) -> pd.DataFrame:
    from regensus.plotting import welch_psd

    cols: dict[str, Any] = {}
    for name, col in (
        ("road", "road_psd_m2_hz"),
        ("body_acceleration", "body_acceleration_psd_m2_s4_hz"),
        ("suspension_stroke", "suspension_stroke_psd_m2_hz"),
        ("tire_load", "tire_load_psd_n2_hz"),
    ):
        f, G = welch_psd(sim, name, PSD_SEGMENT_S)
        cols.setdefault("frequency_hz", f)
        cols[col] = G
    return pd.DataFrame(cols)


def _road_model_psd(spec: str):
    """G_d(f) [m²/Hz] of an ``iso:CLASS:SPEED[:SEED]`` road, or None for another road."""
    m = re.fullmatch(r"\s*iso:\s*([A-Ha-h])\s*:\s*([0-9.eE+-]+)\s*(:.*)?", spec)
    if not m:
        return None
    cls, u = m[1].upper(), float(m[2])
    return lambda f: iso8608_psd_temporal(np.asarray(f, dtype=float), cls, u)


#: summary-key prefix → which value is better: -1 lower, +1 higher (keys not listed: no preference)
_BETTER = (
    ("ba_rms_m_s2", -1),
    ("sim_ba_rms_m_s2", -1),
    ("tire_load_rms_n", -1),
    ("power_motor_w", 1),
    ("sim_mean_power_motor_w", 1),
    ("power_electrical_w", 1),
    ("sim_mean_power_electrical_w", 1),
)
#: summary-key prefixes shown in mm in the page (stored in m)
_MM = ("dtd_rms_m", "sws_rms_m")


def _prefix_of(key: str, prefixes) -> str | None:
    for p in sorted(prefixes, key=len, reverse=True):
        if key == p or key.startswith(p + "_"):
            return p
    return None


def baseline_index(summary: list[dict]) -> int:
    """Index of the baseline suspension: the first with neither EM damping nor inertance (the passive one),
    else the last."""
    for k, row in enumerate(summary):
        if row.get("c_e_ns_per_m") == 0 and row.get("b_kg") == 0:
            return k
    return len(summary) - 1


def relative_change(x: float, x_base: float) -> float | None:
    """(x − x_base) / x_base [-], or None when the baseline is 0 (no relative change is defined)."""
    if x_base == 0 or not (np.isfinite(x) and np.isfinite(x_base)):
        return None
    return (x - x_base) / x_base


def sim_tolerances(result: StudyResult) -> dict[str, float]:
    """The relative tolerance [-] of each ``sim_*`` summary key: :data:`~regensus.studies.verdicts.ERROR_MULTIPLE`
    standard errors of the estimate from one random run (record length × the signal's statistical bandwidth,
    :mod:`regensus.studies.verdicts`), the largest of the designs'; a difference below it is no difference."""
    from regensus.studies.verdicts import (
        ERROR_MULTIPLE,
        mean_square_relative_error,
        rms_relative_error,
        statistical_bandwidth_hz,
    )

    ba, pw = [], []
    for r in result.suspensions:
        sim = r.simulation
        fs = float(result.scenario.simulation.sample_rate_hz)
        t = float(sim.time_s[-1] - sim.time_s[0])
        ba.append(rms_relative_error(statistical_bandwidth_hz(sim["body_acceleration"], fs), t))
        v = sim.states[:, 3] - sim.states[:, 1]
        pw.append(mean_square_relative_error(statistical_bandwidth_hz(v, fs), t))
    e_ba, e_p = ERROR_MULTIPLE * max(ba), ERROR_MULTIPLE * max(pw)
    return {"sim_ba_rms_m_s2": e_ba, "sim_mean_power_motor_w": e_p, "sim_mean_power_electrical_w": e_p}


def row_tolerance(key: str, tolerances: dict[str, float] | None) -> float:
    """The relative tolerance of a summary key: its entry in ``tolerances`` (a random run's), else the spectral
    :data:`~regensus.studies.verdicts.EXACT_VALUE_TOLERANCE`."""
    from regensus.studies.verdicts import EXACT_VALUE_TOLERANCE

    return (tolerances or {}).get(key, EXACT_VALUE_TOLERANCE)


def comparison_rows(summary: list[dict], base: int, tolerances: dict[str, float] | None = None) -> list[dict]:
    """One row per summary quantity: label, unit shown, values shown (mm for strokes), relative change
    of each suspension against ``summary[base]``, which direction is better, the winner (a design, designs tied
    within the row's tolerance, or "no difference") and each Δ's verdict: better, worse, or None (no difference:
    within the tolerance, :func:`row_tolerance`)."""
    from regensus.studies.verdicts import is_difference, winner, winners

    rows = []
    labels = [r["suspension"] for r in summary]
    keys = [k for k in summary[0] if k not in ("suspension", "preset")]
    keys += [k for r in summary[1:] for k in r if k not in keys and k not in ("suspension", "preset")]
    for key in keys:
        vals = [float(r[key]) if r.get(key) is not None else float("nan") for r in summary]
        label, unit = summary_label(key)
        mm = _prefix_of(key, _MM) is not None
        pref = _prefix_of(key, [p for p, _ in _BETTER])
        direction = dict(_BETTER)[pref] if pref else 0
        tol = row_tolerance(key, tolerances)
        finite = all(np.isfinite(vals))
        won = winner(labels, vals, direction, tol) if finite else ""
        top = winners(vals, direction, tol) if finite else []
        best = top[0] if len(top) == 1 else None
        deltas = [relative_change(v, vals[base]) for v in vals]
        rows.append(
            {
                "key": key,
                "label": label,
                "unit": "mm" if mm else unit,
                "si_unit": unit,
                "values": vals,
                "shown": [v * 1e3 if mm else v for v in vals],
                "deltas": deltas,
                "direction": direction,
                "tolerance": tol,
                "best": best,
                "winner": won,
                "suspensions": labels,
                "better": [
                    None
                    if d is None or direction == 0 or k == base or not is_difference(d, tol)
                    else (d * direction > 0)
                    for k, d in enumerate(deltas)
                ],
            }
        )
        rows[-1]["delta_cells"] = [
            {
                "suspension": labels[k],
                "delta": deltas[k],
                "better": rows[-1]["better"][k],
                "same": direction != 0 and deltas[k] is not None and not is_difference(deltas[k], tol),
            }
            for k in range(len(vals))
            if k != base
        ]
    return rows


def delta_of(row: dict, base: dict) -> dict:
    """Relative changes of a random-road row against the baseline's row of the same class and speed."""
    return {
        f"delta_{k}": relative_change(float(row[k]), float(base[k]))
        for k in ("body_acceleration_rms", "tire_load_rms", "power_motor_w")
    }


def fmt_value(v: float) -> str:
    """A number in a verdict sentence: 3 significant digits, no exponent below 1e5 (704, 80.7, 1.28)."""
    a = abs(v)
    if a >= 100 and a < 1e5:
        return f"{v:.0f}"
    return f"{v:.3g}"


def fmt_percent(d: float) -> str:
    """|d| as a percentage with one decimal (0.0127 → "1.3")."""
    return f"{abs(d) * 100:.1f}"


def _compare(d: float | None, what: str, values: str = "") -> str:
    """ "1.3 % lower RMS body acceleration (1.28 against 1.29 m/s²)" from a relative change ``d``."""
    if d is None:
        return f"{what} {values}".strip()
    if abs(d) < 5e-4:
        return f"the same {what} ({values + ', ' if values else ''}within 0.05 %)"
    return f"{fmt_percent(d)} % {'lower' if d < 0 else 'higher'} {what}" + (f" ({values})" if values else "")


def against(r: dict, b: dict, key: str, unit: str, scale: float = 1.0) -> str:
    """ "1.28 against 1.29 m/s²": a summary value of ``r`` beside the baseline ``b``'s, ``scale`` × SI in ``unit``."""
    return f"{fmt_value(r[key] * scale)} against {fmt_value(b[key] * scale)} {unit}"


def power_key(summary: list[dict], tag: str) -> str:
    """The summary key of the power the verdict compares: the electrical power to the store where every design has
    one (a machine model is known), else the mechanical power into c_e."""
    k = f"power_electrical_w_{tag}"
    return k if all(r.get(k) is not None for r in summary) else f"power_motor_w_{tag}"


def recommendation(summary: list[dict], scenario, static_load_n: list[float] | None = None):
    """The :class:`~regensus.studies.verdicts.Recommendation` of the headline road: chosen on comfort (RMS body
    acceleration), road holding (RMS dynamic tire load) and the electrical power to the store (the mechanical
    power into c_e where no machine is known); a design whose 3σ dynamic tire load exceeds its static load
    (``static_load_n``, the tire leaves the road) is not chosen."""
    from regensus.studies.verdicts import Criterion, recommend

    rr = scenario.random_road
    tag = f"{rr.headline_class.upper()}_at_{rr.headline_speed_m_s:g}_m_s"
    pk = power_key(summary, tag)
    crit = [
        Criterion("RMS body acceleration", "m/s²", tuple(r[f"ba_rms_m_s2_{tag}"] for r in summary), -1, goal="comfort"),
        Criterion(
            "RMS dynamic tire load",
            "N",
            tuple(r[f"tire_load_rms_n_{tag}"] for r in summary),
            -1,
            goal="road holding",
        ),
        Criterion(
            "electrical power to the store" if pk.startswith("power_electrical") else "power into c_e",
            "W",
            tuple(r[pk] for r in summary),
            +1,
            goal="harvest",
        ),
    ]
    excluded: list[str | None] = [None] * len(summary)
    if static_load_n is not None:
        for k, (r, f0) in enumerate(zip(summary, static_load_n)):
            if 3.0 * r[f"tire_load_rms_n_{tag}"] > f0:
                excluded[k] = (
                    f"its tire leaves the road: 3σ of its dynamic tire load, {fmt_value(3 * r[f'tire_load_rms_n_{tag}'])} N, "
                    f"exceeds the static {fmt_value(f0)} N"
                )
    order = [crit[2], crit[0], crit[1]]  # ties: the harvest decides (the point of the study), then comfort
    return recommend([r["suspension"] for r in summary], order, excluded)


def verdict_sentences(summary: list[dict], base: int, scenario, static_load_n: list[float] | None = None) -> list[str]:
    """The verdict paragraph: the design to choose and why (:func:`recommendation`), then one sentence per
    non-baseline suspension, a ranking, and the time-domain check, built from the summary."""
    rr = scenario.random_road
    u = rr.headline_speed_m_s
    tag = f"{rr.headline_class.upper()}_at_{u:g}_m_s"
    b = summary[base]
    where = f"On ISO 8608 class {rr.headline_class.upper()} at {u:g} m/s ({fmt_value(u * 3.6)} km/h)"
    out = [f"{where}: {recommendation(summary, scenario, static_load_n).sentence}"]
    for k, r in enumerate(summary):
        if k == base:
            continue
        p_m, p_abs = r[f"power_motor_w_{tag}"], r[f"power_absorbed_w_{tag}"]
        p_e = r.get(f"power_electrical_w_{tag}")
        share = (
            f" ({fmt_value(100 * p_m / p_abs)} % of the {fmt_value(p_abs)} W its damper absorbs)" if p_abs > 0 else ""
        )
        if p_e is not None and p_m > 0:
            power = (
                f"delivers {fmt_value(p_e)} W of electrical power to the store: {fmt_value(p_m)} W go into its EM "
                f"damping c_e{share}, less {fmt_percent(1 - p_e / p_m)} % lost in the machine's winding"
            )
        else:
            power = (
                f"puts {fmt_value(p_m)} W into its EM damping c_e{share} (no machine model: electrical power unknown)"
            )
        d_ba = relative_change(r[f"ba_rms_m_s2_{tag}"], b[f"ba_rms_m_s2_{tag}"])
        d_tl = relative_change(r[f"tire_load_rms_n_{tag}"], b[f"tire_load_rms_n_{tag}"])
        d_sws = relative_change(r[f"sws_rms_m_{tag}"], b[f"sws_rms_m_{tag}"])
        out.append(
            f"The {r['suspension']} design {power}, "
            f"with {_compare(d_ba, 'RMS body acceleration', against(r, b, f'ba_rms_m_s2_{tag}', 'm/s²'))}, "
            f"{_compare(d_tl, 'RMS dynamic tire load', against(r, b, f'tire_load_rms_n_{tag}', 'N'))} and "
            f"{_compare(d_sws, 'RMS stroke', against(r, b, f'sws_rms_m_{tag}', 'mm', 1e3))} "
            f"than the {b['suspension']} baseline."
        )
        for fr in scenario.harmonic.report_hz:
            key = f"ba_rms_m_s2_sine_{fr:g}hz"
            d = relative_change(r[key], b[key])
            pe = r.get(f"power_electrical_w_sine_{fr:g}hz")
            what = (
                f"{fmt_value(pe)} W of electrical power"
                if pe is not None
                else f"{fmt_value(r[f'power_motor_w_sine_{fr:g}hz'])} W into c_e"
            )
            out.append(
                f"On the {scenario.harmonic.amplitude_m * 1e3:g} mm sine road at {fr:g} Hz it delivers "
                f"{what} with {_compare(d, 'RMS body acceleration')}."
            )
    if len(summary) > 2:
        from regensus.studies.verdicts import EXACT_VALUE_TOLERANCE, winner

        names = [r["suspension"] for r in summary]
        pk = power_key(summary, tag)
        lo_ba = winner(names, [r[f"ba_rms_m_s2_{tag}"] for r in summary], -1, EXACT_VALUE_TOLERANCE)
        lo_tl = winner(names, [r[f"tire_load_rms_n_{tag}"] for r in summary], -1, EXACT_VALUE_TOLERANCE)
        hi_p = winner(names, [r[pk] for r in summary], 1, EXACT_VALUE_TOLERANCE)

        def has(w: str, what: str) -> str:
            return (
                f"no design has a lower {what} than the others by more than 1 %"
                if w == "no difference"
                else f"{w} the lowest {what}"
            )

        out.append(
            f"Of the {len(summary)} suspensions, {has(lo_ba, 'RMS body acceleration')}, {has(lo_tl, 'RMS tire load')} "
            + (
                "and none harvests more than the others by more than 1 %."
                if hi_p == "no difference"
                else f"and {hi_p} harvest{'s' if ' and ' not in hi_p else ''} the most."
            )
        )
    m = re.fullmatch(r"\s*iso:\s*([A-Ha-h])\s*:\s*([0-9.eE+-]+)\s*(:.*)?", scenario.simulation.road)
    if m and m[1].upper() == rr.headline_class.upper() and abs(float(m[2]) - u) < 1e-9:
        worst = max(abs(r["sim_ba_rms_m_s2"] / r[f"ba_rms_m_s2_{tag}"] - 1) for r in summary)
        out.append(
            f"The time-domain run on {scenario.simulation.road} ({scenario.simulation.duration_s:g} s) gives RMS "
            f"body accelerations within {fmt_percent(worst)} % of the spectral values (one random realisation)."
        )
    return out
