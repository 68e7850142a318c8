"""The one page writer of regensus: every ``report.html`` is ``templates/page.html`` around its content.

:class:`Section` writes one study's output folder (CSV tables, figures as PNG + SVG + CSV,
``summary.json``, a self-contained ``report.html`` and ``report_section.html``, the same
section without the page around it); :class:`Page` composes several sections into one page
(the gallery); the scenario report (:mod:`regensus.reporting.study_report`) extends
``page.html`` with its own template. Figures are inlined as SVG, so a page needs no network.
"""

from __future__ import annotations

import html
import json
import math
import re
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

import pandas as pd
from jinja2 import Environment, PackageLoader, select_autoescape
from markupsafe import Markup

from regensus.files import json_ready, output_folder
from regensus.version import __version__


def environment() -> Environment:
    """The Jinja2 environment of every page: ``templates/`` of this package, autoescaping, the ``num`` filter."""
    global _ENV
    if _ENV is None:
        _ENV = Environment(loader=PackageLoader("regensus", "reporting/templates"), autoescape=select_autoescape())
        _ENV.filters["num"] = format_number
    return _ENV


_ENV: Environment | None = None


def run_meta(command: str, elapsed_s, **extra) -> dict:
    """A report's run metadata (its page's meta line and summary.json's ``meta``): the versions, the time, the
    command, the study's own settings ``extra`` and the analyses' time [s]."""
    import platform

    return {
        "regensus_version": __version__,
        "python": platform.python_version(),
        "created_utc": datetime.now(UTC).isoformat(timespec="seconds"),
        "command": command,
        **extra,
        "elapsed_s": elapsed_s,
    }


def render_page(title: str, body: str) -> str:
    """A whole self-contained HTML page (``templates/page.html``) around ``body``, trusted HTML of sections."""
    return environment().get_template("page.html").render(title=title, body=Markup(body))


def save_inline_figure(fig, folder: Path, stem: str, data: pd.DataFrame | None = None) -> dict:
    """Save ``fig`` as ``folder/stem.png`` and ``.svg`` (and its plotted series as ``.csv``); returns the paths
    and ``svg_inline``, the SVG markup to inline in a page (metadata stripped, so the page is reproducible)."""
    from regensus.plotting import save_figure

    paths = save_figure(fig, folder / stem)
    if data is not None:
        data.to_csv(folder / f"{stem}.csv", index=False)
        paths["csv"] = str(folder / f"{stem}.csv")
    svg = Path(paths["svg"]).read_text(encoding="utf-8")
    paths["svg_inline"] = re.sub(r"<metadata>.*?</metadata>", "", svg[svg.index("<svg") :], flags=re.S)
    return paths


class FigureList:
    """A report's figures in order: each saved (PNG, SVG, and its data as CSV when given) and inlined;
    ``tick(message)`` after each, counting up to ``total`` (the report's progress bar)."""

    def __init__(self, out: Path, tick, total: int, label: str = "report"):
        self.out, self.tick, self.total, self.label = out, tick, total, label
        self.items: list[dict] = []

    def add(self, fig, stem: str, title: str, source: str, data: pd.DataFrame | None = None, caption: str = "") -> None:
        """Save ``fig`` as ``figures/<stem>.png|svg`` (and ``.csv`` of ``data``) and record it."""
        paths = save_inline_figure(fig, self.out / "figures", stem, data)
        self.items.append(
            {
                "stem": stem,
                "title": title,
                "source": source,
                "caption": caption,
                "svg": paths["svg_inline"],
                "files": [f"figures/{stem}.{ext}" for ext in ("png", "svg", "csv") if ext != "csv" or data is not None],
            }
        )
        self.tick(f"{self.label}: {stem} ({len(self.items)}/{self.total})")


@dataclass
class Section:
    """One study section: paragraphs, tables and figures, written by :meth:`write`."""

    title: str
    anchor: str
    paragraphs: list[str] = field(default_factory=list)
    tables: list[tuple[str, str, pd.DataFrame]] = field(default_factory=list)  #: (stem, caption, table)
    figures: list[dict] = field(default_factory=list)

    def table(self, stem: str, caption: str, df: pd.DataFrame) -> None:
        self.tables.append((stem, caption, df))

    def figure(self, fig, stem: str, caption: str, data: pd.DataFrame | None = None) -> None:
        self.figures.append({"fig": fig, "stem": stem, "caption": caption, "data": data})

    def write(self, out: str | Path, summary: dict, command: str = "", max_rows: int = 40) -> dict:
        """Write every file into ``out``; returns the paths written.

        Raises :class:`~regensus.errors.OutputError` in one line if ``out`` or ``out/figures``
        cannot be a folder (a file, a pseudo-filesystem, no permission).
        """
        out = output_folder(out)
        output_folder(out / "figures", "figures folder")
        paths = {"output": str(out)}
        parts = [
            f'<section id="{self.anchor}"><h2>{html.escape(self.title)}</h2>',
            f'<p class="meta">regensus {__version__} · {datetime.now(UTC).isoformat(timespec="seconds")}'
            f"{' · command: <code>' + html.escape(command) + '</code>' if command else ''}</p>",
        ]
        parts += [f"<p>{p}</p>" for p in self.paragraphs]
        for stem, caption, df in self.tables:
            p = out / f"{stem}.csv"
            df.to_csv(p, index=False)
            paths[f"{stem}_csv"] = str(p)
            shown = page_table(df.head(max_rows))
            head = "".join(
                f"<th{' class=text' if shown[c].dtype == object else ''}>{html.escape(str(c)).replace('_', '_<wbr>')}</th>"
                for c in shown.columns
            )
            body = "".join(
                "<tr>"
                + "".join(
                    f"<td class='text'>{html.escape(v)}</td>"
                    if isinstance(v, str)
                    else f"<td>{html.escape(format_number(v) if not isinstance(v, str) else v)}</td>"
                    for v in row
                )
                + "</tr>"
                for row in shown.itertuples(index=False)
            )
            more = f" (first {max_rows} of {len(df)} rows)" if len(df) > max_rows else ""
            parts.append(
                f"<p><b>{html.escape(caption)}</b>{more}. Data: {file_link(f'{stem}.csv')}</p>"
                f"<div class='table-wrap'><table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table></div>"
            )
        for f in self.figures:
            fp = save_inline_figure(f["fig"], out / "figures", f["stem"], f["data"])
            paths[f"{f['stem']}_png"] = fp["png"]
            svg = fp["svg_inline"]
            exts = ("png", "svg", "csv") if f["data"] is not None else ("png", "svg")
            links = ", ".join(file_link(f"figures/{f['stem']}.{e}") for e in exts)
            parts.append(
                f'<figure id="fig-{f["stem"]}">{svg}<figcaption>{html.escape(f["caption"])} '
                f"Files: {links}.</figcaption></figure>"
            )
        parts.append("</section>")
        section = "\n".join(parts)
        from regensus.quantities import with_deprecations

        (out / "report_section.html").write_text(section, encoding="utf-8")
        (out / "report.html").write_text(render_page(self.title, section), encoding="utf-8")
        (out / "summary.json").write_text(
            json.dumps(json_ready(with_deprecations(summary)), indent=2), encoding="utf-8"
        )
        paths.update({"report": str(out / "report.html"), "summary_json": str(out / "summary.json")})
        return paths


#: a dimensional value below this share of its column's largest magnitude is rounding noise, shown as 0
NEAR_ZERO = 1e-9


def page_table(df: pd.DataFrame) -> pd.DataFrame:
    """A table as a page shows it (its CSV keeps the SI values): lengths (columns ending ``_m``) in mm (the column
    renamed ``…_mm``), and a dimensional value below :data:`NEAR_ZERO` of its column's largest magnitude shown as
    0 (a PSO optimum of 9.7e-15 N·s/m is zero damping; dimensionless columns, e.g. relative residuals, are kept)."""
    import numpy as np

    from regensus.quantities import unit_of_key

    out = df.copy()
    per_row = "unit" in df.columns  # a table of mixed quantities (the gallery's headline): each row's own unit
    for c in df.columns:
        col = df[c]
        if not pd.api.types.is_numeric_dtype(col) or pd.api.types.is_bool_dtype(col):
            continue
        name = str(c)
        vals = col.to_numpy(dtype=float)
        dimensionless = any(w in name for w in ("ratio", "residual", "efficiency", "relative", "fraction", "_1"))
        big = float(np.nanmax(np.abs(vals))) if np.isfinite(vals).any() else 0.0
        if per_row:  # a dimensional value below NEAR_ZERO in its SI unit (N·s/m, W, m) is rounding noise
            units = df["unit"].astype(str).to_numpy()
            dim = ~np.isin(units, ["1", "-", "", "nan"])
            vals = np.where(dim & (np.abs(vals) < NEAR_ZERO), 0.0, vals)
        elif not dimensionless and big > 0:
            vals = np.where(np.abs(vals) < NEAR_ZERO * big, 0.0, vals)
        if name.endswith("_m") and unit_of_key(name) == "m" and not dimensionless:  # a length, not ``…_per_m``
            out = out.rename(columns={c: name[:-2] + "_mm"})
            out[name[:-2] + "_mm"] = vals * 1e3
        else:
            out[c] = vals if not pd.api.types.is_integer_dtype(col) else col
    return out


def axis_label(name: str) -> str:
    """A plot axis label with its unit: ``c_s [N·s/m]`` for a parameter, ``body_acceleration_rms [m/s²]`` for a
    result key (:func:`regensus.quantities.unit_of_key`); ``[-]`` when dimensionless, the bare name when unknown."""
    from regensus.parameters.suspension import parameter_info
    from regensus.parameters.vehicle import vehicle_parameter_info
    from regensus.quantities import unit_of_key

    info = parameter_info().get(name) or vehicle_parameter_info().get(name)
    unit = str(info["unit"]) if info is not None else unit_of_key(name)
    for stat in ("_mean", "_max", "_min"):  # a sweep's statistic of a result: the result's unit
        if not unit and name.endswith(stat):
            unit = unit_of_key(name[: -len(stat)])
    if unit in ("1", "-"):
        return f"{name} [-]"
    return f"{name} [{unit}]" if unit else name


def file_link(path: str) -> str:
    """A clickable reference to a file beside the page: ``<a href="path"><code>path</code></a>`` (escaped)."""
    p = html.escape(path)
    return f'<a href="{p}"><code>{p}</code></a>'


def format_number(v) -> str:
    """A number for a table cell: 4 significant digits, scientific outside [1e-3, 1e5); "" for None."""
    if isinstance(v, str) or v is None:
        return "" if v is None else v
    if isinstance(v, dict):
        return ", ".join(f"{k} = {format_number(x)}" for k, x in v.items())
    if isinstance(v, list | tuple):
        return ", ".join(format_number(x) for x in v)
    if isinstance(v, bool):
        return "yes" if v else ""
    v = float(v)
    if v == 0:
        return "0"
    a = abs(v)
    if 1e-3 <= a < 1e5:
        return f"{v:.4g}"
    return f"{v:.3e}"


@dataclass
class Page:
    """Several :class:`Section`\\ s composed into one page (the gallery); records every figure, table and headline number."""

    out: Path
    command: str
    figures: list[dict] = field(default_factory=list)
    tables: list[dict] = field(default_factory=list)
    sections: list[tuple[str, str, str]] = field(default_factory=list)  #: (anchor, title, html)
    headline: list[dict] = field(default_factory=list)

    def figure(self, sec, fig, stem: str, title: str, spec: str, caption: str, data: pd.DataFrame) -> None:
        full = f"{title} ({spec})"
        fig.suptitle(full, fontsize=10)
        sec.figure(fig, stem, f"{full}. {caption}", data)
        self.figures.append(
            {
                "stem": stem,
                "title": full,
                "spec": spec,
                "caption": caption,
                "png": f"figures/{stem}.png",
                "svg": f"figures/{stem}.svg",
                "csv": f"figures/{stem}.csv",
            }
        )

    def table(self, sec, stem: str, title: str, spec: str, df: pd.DataFrame) -> None:
        full = f"{title} ({spec})"
        sec.table(stem, full, df)
        self.tables.append({"stem": stem, "title": full, "spec": spec, "csv": f"{stem}.csv", "rows": int(len(df))})

    def add(self, key: str, value, unit: str, spec: str, quantity: str) -> None:
        v = float(value)
        if not math.isfinite(v):
            raise RuntimeError(f"headline number {key} is not finite ({v}): a gallery bug")  # pragma: no cover
        self.headline.append({"key": key, "quantity": quantity, "value": v, "unit": unit, "spec": spec})

    def write(self, sec, command: str = "") -> None:
        """Write one section's files (figures are rendered here and then released)."""
        sec.write(self.out, {}, command)
        self.sections.append((sec.anchor, sec.title, (self.out / "report_section.html").read_text(encoding="utf-8")))
        sec.figures.clear()
