"""The law study's output folder: the rows and the Pareto set as CSV, the comfort–harvest figure and ``report.html``."""

from __future__ import annotations

import html

import pandas as pd

from regensus.errors import SettingsError
from regensus.plotting import new_figure
from regensus.reporting.page import Section
from regensus.studies.law_study import LawStudyResult


def write_law_report(result: LawStudyResult, output_dir, command: str = "") -> dict:
    """Tables (``laws.csv``, ``pareto.csv``), the figure ``figures/law_pareto.png`` and ``report.html`` of the law
    study (theory §10.10); returns the paths written.

    Raises
    ------
    SettingsError
        For a ``result`` that is not a :class:`LawStudyResult`.
    OutputError
        For a folder that cannot be written.
    """
    if not isinstance(result, LawStudyResult):
        raise SettingsError(f"write_law_report needs the LawStudyResult of compare_laws, got {type(result).__name__}")
    df = result.to_dataframe()
    front = result.pareto()
    sec = Section(f"Semi-active laws on one road: {result.preset} (theory §10.10)", "law-study")
    machine = (
        "no machine resistance is known, so there is no electrical output column"
        if result.machine is None
        else f"the machine ({result.machine.source}) has short-circuit damping {result.machine.c_sc:.0f} N·s/m, "
        f"so max-harvest asks for c_sc/2 = {result.machine.c_match:.0f} N·s/m, clipped to the bounds; the electrical "
        "output is the mean of c ṡ² (1 − c/c_sc)"
    )
    sec.paragraphs.append(
        html.escape(
            f"{result.road}, {result.duration_s:g} s per law, damping in [{result.c_min:g}, {result.c_max:g}] N·s/m "
            "(add:G uses G as its c_max). Harvested power is the mean EM power c ṡ² of the ideal semi-active EMD; "
            f"{machine}. A law is on the Pareto front when no other law harvests at least as much with no worse "
            "Wk-weighted body acceleration and no worse tire load RMS, and is better in one of them."
        )
    )
    rec = result.recommendation()
    tol = result.tolerances()
    sec.paragraphs.insert(
        0,
        f'<b id="verdict">Verdict: {html.escape(rec.sentence)}</b> '
        + html.escape(
            f"Differences below two standard errors of one {result.duration_s:g} s run count as no difference "
            f"(electrical power ±{100 * tol[result.power_column]:.2g} %, Wk RMS ±{100 * tol['body_acceleration_wk_rms']:.2g} %, "
            f"tire load RMS ±{100 * tol['tire_load_rms']:.2g} %: 1/√(B_e T) of the mean square, half that of an RMS, "
            "B_e the signal's statistical bandwidth)."
        ),
    )
    lifting = [result.labels[i] for i in result.lifting()]
    sec.paragraphs.append(
        html.escape(
            f"Non-dominated ({'electrical ' if result.machine is not None else ''}power, Wk RMS, tire load RMS): "
            + ", ".join(result.labels[i] for i in front)
            + ". "
            + (
                f"Kept off the front because the tire leaves the road (3σ of the dynamic tire load, or its peak in "
                f"the run, above the static load): {', '.join(lifting)}."
                if lifting
                else "No law lifts the wheel (3σ of the dynamic tire load and its peak in the run stay below the "
                "static load)."
            )
        )
    )
    shown = law_table(df)
    shown.insert(1, "front", [i in set(front) for i in range(len(shown))])
    sec.table("laws", "Laws and gains: harvest, comfort, road holding", shown)
    sec.table("pareto", "The non-dominated laws", shown.iloc[front].reset_index(drop=True))
    notes = [(r.label, w) for r in df.itertuples() for w in str(r.warnings).split("; ") if w]
    if notes:
        sec.table(
            "law_warnings", "Warnings of the runs (one row each)", pd.DataFrame(notes, columns=["law", "warning"])
        )
    fig, ax = new_figure(figsize=(9, 5.5))
    result.plot(ax[0, 0])
    power = "electrical mean power to the store" if result.machine is not None else "harvested mean power"
    sec.figure(
        fig,
        "law_pareto",
        f"Wk-weighted body acceleration against {power}, one marker per law family, each labelled with its gains "
        "[N·s/m]; the line joins the (power, Wk) front, circles mark the 3-objective non-dominated set, red crosses "
        "the laws whose tire leaves the road.",
        df[
            [
                "label",
                "law",
                "power_harvested_mean_w",
                "power_electrical_mean_w",
                "body_acceleration_wk_rms",
                "tire_load_rms",
                "wheel_lifts",
            ]
        ],
    )
    return sec.write(output_dir, result.summary(), command)


#: the study's columns as the report shows them: the quantities' names with their unit suffix (the CSV's columns,
#: quantities.column_name and RENAMED_KEYS; until issue 24 p_harvested_w, p_electrical_w, a_rms_m_s2, a_wk_rms_m_s2,
#: stroke_rms_m)
REPORT_COLUMNS = {
    "label": "law",
    "power_harvested_mean_w": "power_motor_w",
    "power_electrical_mean_w": "power_electrical_w",
    "body_acceleration_rms": "body_acceleration_rms_m_s2",
    "body_acceleration_wk_rms": "body_acceleration_wk_rms_m_s2",
    "tire_load_rms": "tire_load_rms_n",
    "suspension_stroke_rms": "suspension_stroke_rms_m",
    "self_powered": "self_powered",
    "wheel_lifts": "tire_leaves_road",
}


def law_table(df: pd.DataFrame) -> pd.DataFrame:
    """The study's rows for the report, narrow enough for a page: the label, short unit-suffixed names (``p`` mean
    power, ``a`` body acceleration, ``a_wk`` its ISO 2631-1 Wk-weighted value), the number of warnings (their text is
    a table of its own); the gains and family columns, which the label repeats, are left out (``summary.json`` and
    the API's ``to_dataframe`` have every column)."""
    out = df[list(REPORT_COLUMNS)].rename(columns=REPORT_COLUMNS)
    out["warning_count"] = [len([w for w in str(x).split("; ") if w]) for x in df["warnings"]]  # a count, named so
    return out
