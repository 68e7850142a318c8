"""Study report: figures (PNG + SVG), tables (CSV), ``summary.json`` and one self-contained ``report.html``.

The HTML inlines every figure as SVG, so it needs no network and no side
files; it prints cleanly (figures never split across pages).
"""

from __future__ import annotations

import json
import platform
import re
import sys
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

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
    plot_road_psd,
    plot_time_series,
)
from regensus.reporting.page import environment, save_inline_figure
from regensus.roads import ISO_CLASSES, iso8608_psd_temporal
from regensus.studies.scenario import StudyResult
from regensus.version import __version__


class _Figures:
    """The report's figures, saved and inlined in order."""

    def __init__(self, out: Path):
        self.out = out
        self.items: list[dict[str, str]] = []

    def add(self, fig, stem: str, title: str, source: str, data: pd.DataFrame | None = None):
        paths = save_inline_figure(fig, self.out / "figures", stem, data)
        self.items.append({"stem": stem, "title": title, "source": source, "svg": paths["svg_inline"]})


def write_report(result: StudyResult, output_dir: str | Path, command: str | None = None) -> Path:
    """Write the study's files into ``output_dir``; returns the path of ``report.html``.

    Raises :class:`~regensus.errors.OutputError` in one line if ``output_dir`` or its ``figures``
    sub-folder cannot be a folder.
    """
    if not isinstance(result, StudyResult):
        raise SettingsError(f"write_report needs the StudyResult of run_study, got {type(result).__name__}")
    out = output_folder(output_dir, "report folder")
    output_folder(out / "figures", "figures folder")
    figs = _Figures(out)
    sus = result.suspensions

    # natural frequencies vs inertance (theory §1.3)
    fig, ax = new_figure()
    plot_inertance_sweep(sus[0].inertance_sweep, ax=ax[0, 0])
    figs.add(
        fig,
        "modes_vs_inertance",
        f"Natural frequencies against inertance ({sus[0].model.label})",
        "theory §1.3",
        sus[0].inertance_sweep.to_dataframe(),
    )

    # Bode plots (theory §1.4)
    outs = ["body_acceleration", "tire_deflection", "suspension_stroke"]
    fig, ax = new_figure(1, 3, figsize=(11, 3.4))
    responses = [r.frequency_response for r in sus] + result.variants
    plot_frequency_responses(responses, outputs=outs, axes=ax[0])
    long = pd.concat([r.to_dataframe().assign(suspension=r.label) for r in responses])
    figs.add(fig, "frequency_response", "Frequency responses from road displacement: BA, DTD, SWS", "theory §1.4", long)

    # harmonic sweep (theory §4)
    sc = result.scenario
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

    # ISO 8608 PSDs (theory §2)
    fig, ax = new_figure(1, 2, figsize=(10, 3.4))
    f = np.geomspace(0.1, 100, 300)
    psd = {}
    for k, u in enumerate((10.0, 30.0)):
        curves = {f"class {c}": iso8608_psd_temporal(f, c, u) for c in ISO_CLASSES}
        plot_road_psd(f, curves, ax=ax[0, k])
        ax[0, k].set_title(f"{u:g} m/s ({u * 3.6:g} km/h)")
        psd.update({f"{lab} {u:g} m/s": v for lab, v in curves.items()})
    figs.add(
        fig,
        "road_psd",
        "ISO 8608 road displacement PSDs, classes A–H at 36 and 108 km/h",
        "theory §2",
        pd.DataFrame({"frequency_hz": f, **psd}),
    )

    # time-domain run (theory §1.1 outputs) on the scenario's road
    fig, ax = new_figure(3, 1, figsize=(9, 6), sharex=True)
    t_end = min(sus[0].simulation.time_s[-1], 5.0)
    plot_time_series([r.simulation for r in sus], axes=ax[:, 0], t_range=(0.0, t_end))
    sim_tab = pd.concat(
        [r.simulation.to_dataframe().loc[lambda d: d.time_s <= t_end].assign(suspension=r.model.label) for r in sus]
    )
    figs.add(
        fig, "simulation", f"Time response on {sus[0].simulation.road} (first {t_end:g} s)", "theory §1.1", sim_tab
    )

    # force loops (theory §3.5)
    fig, ax = new_figure()
    plot_force_loops([lp for r in sus for lp in r.loops], ax=ax[0, 0])
    lt = pd.concat(
        [lp.to_dataframe().assign(suspension=lp.label, amplitude_m=lp.amplitude_m) for r in sus for lp in r.loops]
    )
    figs.add(fig, "force_loops", f"Damper force–displacement loops at {sc.loop.frequency_hz:g} Hz", "theory §3.5", lt)

    # tables
    summary = result.summary()
    pd.DataFrame(summary).to_csv(out / "summary.csv", index=False)
    rr = pd.DataFrame([dict(suspension=r.model.label, **s.to_dict()) for r in sus for s in r.random_road])
    rr.to_csv(out / "random_road.csv", index=False)
    ledgers = [dict(suspension=r.model.label, **r.simulation.energy.to_dict()) for r in sus]
    pd.DataFrame(ledgers).to_csv(out / "energy_ledger.csv", index=False)
    info = parameter_info()
    params = []
    for spec, r in zip(sc.suspensions, sus):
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
    pd.DataFrame(params).to_csv(out / "parameters.csv", index=False)

    meta: dict[str, Any] = {
        "regensus_version": __version__,
        "python": platform.python_version(),
        "created_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "command": command or " ".join(sys.argv),
        "elapsed_s": result.elapsed_s,
    }
    payload = json_ready(
        {
            "title": sc.title,
            "meta": meta,
            "scenario": sc.model_dump(),
            "summary": summary,
            "random_road": rr.to_dict(orient="records"),
            "energy_ledger": ledgers,
        }
    )
    (out / "summary.json").write_text(json.dumps(payload, indent=2), encoding="utf-8")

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
            random_road=rr.to_dict(orient="records"),
            presets={s.preset: load_preset(s.preset) for s in sc.suspensions},
        )
    )
    path = out / "report.html"
    path.write_text(html, encoding="utf-8")
    return path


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
    ("power_motor_w", "mean power into the motor (c_e)", "W"),
    ("sim_ba_rms_m_s2", "simulated RMS body acceleration", "m/s²"),
    ("sim_mean_power_motor_w", "simulated mean motor power", "W"),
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
