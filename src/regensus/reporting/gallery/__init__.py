"""Gallery: every figure and table of both studies and the whole vehicle, from the presets (``regensus gallery``).

:func:`run_gallery` evaluates the analyses of both studies through the public
API (modes, frequency and harmonic responses, ISO 8608 PSDs, the PMSM on a
resistor, the harvesting chain on the rig, force loops, sensitivity, damping
optimisation, a stepped-sine run and the supercap bench emulation) and of the
full car (named modes, body responses, harvest per corner, comfort) and writes,
into one folder:

* ``report.html``: one self-contained page (figures inlined as SVG, no
  network), composed of several :class:`regensus.reporting.page.Section`\\ s;
  ``report_section.html`` is the same without the page around it;
* ``figures/<stem>.png``, ``.svg`` and ``.csv`` (every plotted series) per figure;
* ``<stem>.csv`` per table, ``summary.json`` (headline numbers, the list of
  figures and tables with their titles and theory-manual sections, version, command).

Each figure's title names what it shows and the theory-manual section (docs/theory.md) it comes from.
Choices the studies leave open are stated in the captions (and in
:data:`FOUR_SEGMENTS` and :func:`~regensus.reporting.gallery.settings.run_settings`). ``quick=True`` shortens every
simulation and thins every grid (for the tests) but produces every figure and
table.
"""

from __future__ import annotations

import html
import json
import platform
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import pandas as pd

from regensus.errors import PlausibilityWarning, SettingsError
from regensus.files import json_ready, output_folder
from regensus.progress import Advance, progress_bar
from regensus.reporting.gallery import study_a, study_b, vehicle
from regensus.reporting.gallery.settings import (
    BENCH_SETTINGS,
    BODE_EXTRA_INERTANCE_KG,
    BODE_INERTANCE_FRACTIONS,
    FOUR_SEGMENTS,
    RESISTIVE_LOADS_OHM,
    run_settings,
)
from regensus.reporting.page import Page, Section, render_page, run_meta
from regensus.version import __version__

#: every figure of the gallery, in the order written (the progress bar's N)
FIGURES = (
    study_a.MECHANICS_FIGURES
    + study_a.SINE_FIGURES
    + study_a.ELECTRICAL_FIGURES
    + study_b.SENSITIVITY_FIGURES
    + study_b.DESIGN_FIGURES
    + vehicle.VEHICLE_FIGURES
)


def _no_advance(n: int = 1, description: str | None = None) -> None:
    """No progress display."""


@dataclass
class _CountingPage(Page):
    """A :class:`Page` that reports its figures as written: ``advance(k)`` after each section (k figures)."""

    advance: Advance = _no_advance

    def write(self, sec, command: str = "") -> None:
        n = len(sec.figures)
        super().write(sec, command)  # the section's figures are rendered here
        self.advance(n)


def _call_text(output_dir, fidelity: str, quick: bool) -> str:
    return f"regensus.reporting.gallery.run_gallery({str(output_dir)!r}, fidelity={fidelity!r}, quick={quick})"


def run_gallery(
    output_dir: str | Path,
    fidelity: Literal["switched", "averaged"] = "switched",
    quick: bool = False,
    command: str | None = None,
    progress: bool | Callable[[str], None] | None = False,
) -> dict:
    """Regenerate every figure and table of both studies and the whole vehicle from the presets into ``output_dir``.

    ``fidelity`` (``"switched"`` or ``"averaged"``) is that of the harvesting-chain
    runs on the rig; ``quick`` shortens every simulation (every figure is still
    produced). ``command`` is shown in the page (default: this call). Returns the
    paths written, the figures and tables (stem, title, theory section) and the
    headline numbers. ``progress=True`` shows a bar of the figures written (n of
    ``len(FIGURES)``, ETA) on an interactive stderr; a function of one message is
    called before each stage instead. Raises :class:`~regensus.errors.SettingsError` for a bad
    fidelity and :class:`~regensus.errors.OutputError` for an output path that cannot be a folder.
    """
    if fidelity not in ("switched", "averaged"):
        raise SettingsError(f"fidelity must be 'switched' or 'averaged', got '{fidelity}'")
    if progress is not None and not isinstance(progress, bool) and not callable(progress):
        raise SettingsError(f"progress must be True/False or a function of one message, got {type(progress).__name__}")
    out = output_folder(output_dir, "gallery folder")
    output_folder(out / "figures", "figures folder")
    command = command or _call_text(output_dir, fidelity, quick)
    if callable(progress):
        return _run(out, fidelity, bool(quick), command, progress, _no_advance)
    with progress_bar(len(FIGURES), "gallery: figures written", bool(progress)) as advance:
        return _run(out, fidelity, bool(quick), command, lambda msg: advance(0, f"figures written · {msg}"), advance)


def gallery_verdict(headline: list[dict]) -> list[str]:
    """What the gallery concludes, one sentence per study, from its headline numbers (``page.headline``): study A's
    design to choose (the EMD car against the oil damper on the sine road, and what the rig's chain delivers),
    study B's damping to choose at each excitation frequency, and the whole vehicle's harvest."""
    h = {r["key"]: float(r["value"]) for r in headline}
    out = []
    a, b = h.get("li2019_car_ba_amplitude_2hz"), h.get("li2019_car_passive_ba_amplitude_2hz")
    if a is not None and b is not None and b > 0:
        rig = [k for k in h if k.startswith("rig_power_out_w_")]
        best = max(rig, key=lambda k: h[k]) if rig else None
        fz = best.removeprefix("rig_power_out_w_") if best else ""
        out.append(
            f"Study A: choose the EMD car (li2019_car) over the oil damper (li2019_car_passive): on the 8 mm sine road "
            f"at 2 Hz its body-acceleration amplitude is {abs(a / b - 1) * 100:.1f} % {'lower' if a < b else 'higher'} "
            f"({a:.3g} against {b:.3g} m/s²)"
            + (
                f", and on the rig its chain delivers up to {h[best]:.3g} W to the battery ({fz.replace('hz', ' Hz')}, "
                f"η_DC/DC {h.get('rig_efficiency_dcdc_' + fz, float('nan')):.2f})."
                if best
                else "."
            )
        )
    for name, f in (("wang_1hz", "1 Hz"), ("wang_10hz", "10 Hz")):
        c = h.get(f"{name}_optimum_c_s_grid")
        e = h.get(f"{name}_optimum_efficiency")
        pso = h.get(f"{name}_optimum_c_s_pso")
        if c is not None and e is not None:
            pso_s = "" if pso is None else f"; PSO finds {0.0 if abs(pso) < 1e-9 else pso:.4g}"
            out.append(
                f"Study B (wang_hybrid) at {f}: choose the passive damping c_s = {c:.4g} N·s/m (the grid optimum"
                f"{pso_s}), harvesting efficiency index {e:.3g}."
            )
    p = h.get("vehicle_power_motor_w_C_72kmh")
    if p is not None:
        out.append(
            f"Whole vehicle: generic_sedan_emd harvests {p:.3g} W into its EM dampers on class C at 72 km/h "
            "(mechanical power; no machine model for this preset)."
        )
    return out or ["No headline numbers to conclude from."]


def _run(out: Path, fidelity, quick: bool, command: str, tick: Callable[[str], None], advance: Advance) -> dict:
    S = {**run_settings(quick), **vehicle.run_settings(quick)}
    t0 = time.perf_counter()
    page = _CountingPage(out, command, advance=advance)
    raised: list[dict[str, str]] = []  # every plausibility warning with the section (the design) it belongs to
    for name, run_section in (
        ("study A mechanics (li2019_car, li2019_car_passive)", lambda: study_a.mechanics_section(page, S, tick)),
        ("study A sine road (li2019_car, li2019_car_passive)", lambda: study_a.sine_section(page, S, tick)),
        ("study A electrical chain (li2019_rig)", lambda: study_a.electrical_section(page, S, fidelity, tick)),
        ("study B sensitivity (wang_hybrid)", lambda: study_b.sensitivity_section(page, S, tick)),
        ("study B design (wang_hybrid)", lambda: study_b.design_section(page, S, tick)),
        ("whole vehicle (generic_sedan_emd, generic_sedan)", lambda: vehicle.vehicle_section(page, S, tick)),
    ):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", PlausibilityWarning)
            run_section()
        for w in caught:
            if issubclass(w.category, PlausibilityWarning):
                raised.append({"design": name, "warning": str(w.message)})
                warnings.warn(str(w.message), PlausibilityWarning, stacklevel=2)
            else:
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    elapsed = time.perf_counter() - t0

    tick("writing the page")
    head = Section(
        "regensus gallery: every figure and table of both studies and the whole vehicle, regenerated from the presets",
        "overview",
    )
    head.paragraphs.append(
        f"Generated by <code>{html.escape(command)}</code> with regensus {html.escape(__version__)} "
        f"(Python {platform.python_version()}), harvesting-chain fidelity <b>{fidelity}</b>"
        f"{', <b>quick</b> run (shortened simulations)' if quick else ''}; analyses and figures took {elapsed:.1f} s. "
        "Every number comes from the presets <code>li2019_car</code>, <code>li2019_car_passive</code>, "
        "<code>li2019_rig</code>, <code>wang_hybrid</code>, <code>generic_sedan_emd</code> and <code>generic_sedan</code> through the Python API. Each figure's PNG, SVG and the "
        "CSV of its plotted series are in <code>figures/</code> (linked under each figure); tables are CSV files beside "
        'this page (linked above each table); the headline numbers are in <a href="summary.json"><code>summary.json</code></a>.'
    )
    head.paragraphs.insert(0, f'<b id="verdict">Verdict: {html.escape(" ".join(gallery_verdict(page.headline)))}</b>')
    toc = "".join(f'<li><a href="#{a}">{html.escape(t)}</a></li>' for a, t, _ in page.sections)
    figs = "".join(f'<li><a href="#fig-{f["stem"]}">{html.escape(f["title"])}</a></li>' for f in page.figures)
    head.paragraphs.append(f"Sections:</p><ul>{toc}</ul><p>Figures:</p><ol>{figs}</ol><p>")
    page.table(
        head,
        "headline",
        "Headline numbers",
        "theory §1.3, §3, §5, §6, §9",
        pd.DataFrame(page.headline)[["quantity", "value", "unit", "spec", "key"]],
    )
    if raised:
        head.table(
            "gallery_warnings",
            f"Warnings ({len(raised)}), each with the study and design it belongs to",
            pd.DataFrame(raised),
        )
    else:
        head.paragraphs.append("Warnings: none (every analysis stayed within its model's range).")
    head.write(out, {}, "", max_rows=max(len(page.headline), len(raised)))
    body = "\n".join([(out / "report_section.html").read_text(encoding="utf-8")] + [h for _, _, h in page.sections])
    (out / "report_section.html").write_text(body, encoding="utf-8")
    (out / "report.html").write_text(render_page(head.title, body), encoding="utf-8")
    meta = run_meta(command, elapsed, fidelity=fidelity, quick=bool(quick))
    summary = json_ready(
        {
            "title": head.title,
            "meta": meta,
            "settings": S,
            "headline": {h["key"]: h["value"] for h in page.headline},
            "figures": page.figures,
            "tables": page.tables,
            "warnings": raised,
        }
    )
    (out / "summary.json").write_text(json.dumps(summary, indent=2), encoding="utf-8")
    return {
        "output": str(out),
        "report": str(out / "report.html"),
        "summary_json": str(out / "summary.json"),
        "elapsed_s": elapsed,
        "fidelity": fidelity,
        "quick": bool(quick),
        "figures": page.figures,
        "tables": page.tables,
        "headline": summary["headline"],
    }


__all__ = [
    "run_gallery",
    "FIGURES",
    "FOUR_SEGMENTS",
    "BODE_INERTANCE_FRACTIONS",
    "BODE_EXTRA_INERTANCE_KG",
    "RESISTIVE_LOADS_OHM",
    "BENCH_SETTINGS",
]
