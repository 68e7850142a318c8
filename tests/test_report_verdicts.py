"""Reports that recommend (issue 24): a verdict naming the design, no-difference shading within the error,
warnings with their design, electrical power, wheel-lifting laws kept off the front, tables inside the page."""

from __future__ import annotations

import math
import re
import warnings

import numpy as np
import pandas as pd
import pytest

from regensus.errors import PlausibilityWarning
from regensus.mechanics.control_laws import BRIDGE_RIPPLE_MEAN, DEFAULT_C_MAX
from regensus.parameters.presets import load_preset
from regensus.reporting.page import axis_label, page_table
from regensus.reporting.rig_report import rig_verdict
from regensus.reporting.study_report import write_report
from regensus.studies.law_study import compare_laws
from regensus.studies.scenario import Scenario, run_study
from regensus.studies.verdicts import (
    EXACT_VALUE_TOLERANCE,
    NO_DIFFERENCE,
    Criterion,
    recommend,
    rms_relative_error,
    statistical_bandwidth_hz,
    winner,
)

TAG = "C_at_16.667_m_s"


def _quiet(fn, *a, **k):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlausibilityWarning)
        return fn(*a, **k)


@pytest.fixture(scope="module")
def default_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("verdicts")
    result = _quiet(run_study, Scenario())
    page = write_report(result, out, command="pytest").read_text(encoding="utf-8")
    return result, page, out


@pytest.fixture(scope="module")
def four_designs(tmp_path_factory):
    """Four designs, two of them 0.07 % apart in c_e (far below any tolerance)."""
    sc = Scenario(
        suspensions=[
            {"label": "EMD", "preset": "li2019_car"},
            {"label": "EMD 1501", "preset": "li2019_car", "set": {"c_e": 1501.0}},
            {"label": "EMD 800", "preset": "li2019_car", "set": {"c_e": 800.0}},
            {"label": "passive", "preset": "li2019_car_passive"},
        ],
        simulation={"duration_s": 4.0},
        random_road={"classes": ["C"], "speeds_m_s": [16.667]},
    )
    out = tmp_path_factory.mktemp("four")
    result = _quiet(run_study, sc)
    return result, write_report(result, out, command="pytest").read_text(encoding="utf-8")


def _verdict(page: str) -> str:
    m = re.search(r'<p id="verdict-text">(.*?)</p>', page, re.S)
    assert m, "no verdict paragraph"
    return " ".join(re.sub(r"<[^>]+>", "", m[1]).split())


def test_verdict_names_a_design(default_report):
    result, page, _ = default_report
    v = _verdict(page)
    labels = [s.label for s in result.scenario.suspensions]
    m = re.search(r"Choose (\S+?):", v)
    assert m and m[1] in labels, v[:200]
    # the choice and its reason in the user's terms: harvest, comfort, road holding
    assert "harvest" in v and "comfort" in v and "road holding" in v


def test_electrical_power_is_the_machine_share_of_c_e_power(default_report):
    result, page, _ = default_report
    emd = result.summary()[0]
    # oracle: c_sc of li2019_rig's PMSM behind the bridge through the lead, written out (theory §10.10)
    el = load_preset("li2019_rig").electrical
    lead = result.suspensions[0].model.params.lead
    c_sc = 3 * BRIDGE_RIPPLE_MEAN * el.K_e**2 / (2 * el.r_s + 2 * el.R_d) * (2 * math.pi / lead) ** 2
    expected = emd[f"power_motor_w_{TAG}"] * (1 - 1500.0 / c_sc)
    assert emd[f"power_electrical_w_{TAG}"] == pytest.approx(expected, rel=1e-12)  # same formula: rounding only
    assert 0.85 < emd[f"power_electrical_w_{TAG}"] / emd[f"power_motor_w_{TAG}"] < 0.95  # ~10 % winding loss
    assert "of electrical power to the store" in _verdict(page)
    assert result.summary()[1][f"power_electrical_w_{TAG}"] == 0.0  # the passive car: no c_e, nothing


def test_warnings_section_lists_each_warning_with_its_design(default_report):
    result, page, out = default_report
    assert result.warnings, "the default study warns on class D"
    table = re.search(r'<table id="warnings-table">(.*?)</table>', page, re.S)
    assert table
    rows = re.findall(r"<tr><td class=\"text\">(.*?)</td><td class=\"text warning\">(.*?)</td></tr>", table[1])
    got = {(d, w.replace("&#39;", "'")) for d, w in rows}
    want = {(w["design"], w["warning"]) for w in result.warnings}
    assert got == want
    assert {d for d, _ in rows} == {"EMD", "passive"}  # both designs warn on class D, each named
    import json

    assert json.loads((out / "summary.json").read_text(encoding="utf-8"))["warnings"] == result.warnings


def test_no_difference_cells_are_not_coloured(four_designs):
    result, page = four_designs
    cells = re.findall(
        r'<td class="delta ([a-z ]*)" data-key="([^"]+)" data-suspension="([^"]+)"(?: data-delta="([^"]+)")?[^>]*>'
        r"([^<]*)</td>",
        page,
    )
    assert cells
    rows = {r["suspension"]: r for r in result.summary()}
    for cls, key, who, d, text in cells:
        if d and abs(float(d)) <= EXACT_VALUE_TOLERANCE and not key.startswith("sim_"):
            # a spectral difference within 1 %: never green or red
            assert cls.strip() in ("same", ""), (key, who, d, cls)
        if cls.strip() in ("ok", "bad"):
            assert abs(float(d)) > EXACT_VALUE_TOLERANCE and text.strip().endswith("%")
        if cls.strip() == "same":
            assert text == "no difference"
    # EMD and EMD 1501 (0.07 % apart in c_e): the winner column never names one of the two alone
    for key in (f"ba_rms_m_s2_{TAG}", f"tire_load_rms_n_{TAG}"):
        a, b = rows["EMD"][key], rows["EMD 1501"][key]
        assert abs(a / b - 1) < 1e-3  # the premise: far below the tolerance
        row = re.search(rf'title="{re.escape(key)}".*?</tr>', page, re.S)[0]
        won = re.search(r'<td class="text winner[^"]*"[^>]*>([^<]*)</td>', row)[1]
        assert won not in ("EMD", "EMD 1501"), (key, won)  # tied within 1 %: both, or another design


def test_no_difference_below_the_tolerance_in_the_winner_rule():
    labels = ["EMD", "EMD 800", "passive", "other"]
    assert winner(labels, [1.0, 0.998, 1.0005, 0.9995], -1, EXACT_VALUE_TOLERANCE) == NO_DIFFERENCE  # 0.2 %
    assert winner(labels, [1.0, 0.95, 1.0, 1.0], -1, EXACT_VALUE_TOLERANCE) == "EMD 800"  # 5 %: a winner
    assert winner(labels, [1.0, 0.95, 0.951, 1.0], -1, EXACT_VALUE_TOLERANCE) == "EMD 800 and passive"
    assert winner(labels[:2], [0.0, 0.0], 1, EXACT_VALUE_TOLERANCE) == NO_DIFFERENCE


def test_the_sim_delta_cell_within_two_standard_errors_is_no_difference(default_report):
    result, page, _ = default_report
    emd, base = result.summary()
    d = emd["sim_ba_rms_m_s2"] / base["sim_ba_rms_m_s2"] - 1  # −1.2 %, below 2 standard errors of a 20 s run
    cell = re.search(r'<td class="delta ([a-z]*)" data-key="sim_ba_rms_m_s2"[^>]*>([^<]*)</td>', page)
    assert cell and cell[1] == "same" and cell[2] == "no difference", (d, cell and cell.groups())


def test_statistical_error_against_monte_carlo():
    # oracle: the scatter of RMS estimates over independent white-noise records (B = fs/2) against
    # 1/(2√(B T)) (Bendat & Piersol §8.2); 400 records: the scatter's own error is ~1/√(2·400) = 3.5 %, so 15 %
    rng = np.random.default_rng(7)
    fs, T = 1000.0, 1.0
    x = rng.standard_normal((400, int(fs * T)))
    B = statistical_bandwidth_hz(x[0], fs, segment_s=0.25)
    assert B == pytest.approx(fs / 2, rel=0.15)  # Welch estimate of a flat PSD: ±15 % at 0.25 s segments
    predicted = rms_relative_error(fs / 2, T)
    scatter = float(np.std(np.sqrt(np.mean(x**2, axis=1))))
    assert scatter == pytest.approx(predicted, rel=0.15)


def test_recommend_excludes_a_design_whose_wheel_lifts():
    c = [
        Criterion("power", "W", (100.0, 50.0), +1, goal="harvest"),
        Criterion("load", "N", (900.0, 700.0), -1, goal="road holding"),
    ]
    r = recommend(["A", "B"], c, ["its tire leaves the road", None])
    assert r.choice == 1 and r.sentence.startswith("Choose B")
    assert "not chosen: its tire leaves the road" in r.sentence


@pytest.fixture(scope="module")
def lifting_laws():
    return _quiet(compare_laws, "li2019_car", "iso:C:20:1", ["skyhook:2500", "constant:1500"], 6.0)


def test_laws_study_marks_and_excludes_wheel_lifting_designs(lifting_laws):
    r = lifting_laws
    rows = {x["label"]: x for x in r.rows}
    static = (317.5 + 32.5) * 9.81
    # oracle: the 3σ criterion written out from the row's tire load RMS and the static load (m_s + m_u) g, or the
    # run's own lift-off warning (its peak dynamic tire load above the static load)
    for x in r.rows:
        assert x["wheel_lifts"] == (3 * x["tire_load_rms"] > static or "the tire leaves the road" in x["warnings"])
    assert rows["skyhook:2500"]["wheel_lifts"]  # li2019_car: no oil damper, the wheel hop undamped at c = 0
    lift = r.labels.index("skyhook:2500")
    assert lift not in r.pareto() and lift in r.lifting()
    assert r.labels[r.recommendation().choice] == "constant:1500"
    assert r.summary()["wheel_lifting"] == [lift]


def test_laws_default_car_damps_the_wheel_hop(lifting_laws):
    r = _quiet(compare_laws, laws=["skyhook:2500"], duration_s=6.0)
    assert r.preset == "li2019_car_semiactive" and r.c_max == DEFAULT_C_MAX
    (row,) = r.rows
    undamped = next(x for x in lifting_laws.rows if x["label"] == "skyhook:2500")  # li2019_car: no oil damper
    # the oil damper's wheel-hop damping (ratio 0.076) cuts skyhook's dynamic tire load RMS to about a third
    # (measured 1137 N against 3943 N over 20 s); bound: below half
    assert row["tire_load_rms"] < 0.5 * undamped["tire_load_rms"]
    assert 3 * row["tire_load_rms"] < (317.5 + 32.5) * 9.81  # inside the 3σ lift-off rule
    # the mark follows the run's own warning: a law whose run saw the tire leave the road is never chosen
    assert row["wheel_lifts"] == ("the tire leaves the road" in row["warnings"])
    assert r.power_column == "power_electrical_mean_w"


def test_laws_report_has_a_verdict_and_electrical_axis(lifting_laws, tmp_path):
    from regensus.reporting.law_report import write_law_report

    page = open(write_law_report(lifting_laws, tmp_path)["report"], encoding="utf-8").read()
    assert re.search(r'<b id="verdict">Verdict: Choose constant:1500', page)
    assert "electrical mean power to the store [W]" in page  # the Pareto plot's x axis (SVG text)
    assert "tire_<wbr>leaves_<wbr>road" in page  # the column of the marks (headers break at underscores)


def test_tables_sit_inside_scrolling_wrappers(default_report, lifting_laws, tmp_path):
    from regensus.reporting.law_report import write_law_report

    _, page, _ = default_report
    law = open(write_law_report(lifting_laws, tmp_path)["report"], encoding="utf-8").read()
    for html in (page, law):
        css = re.search(r"<style>(.*?)</style>", html, re.S)[1]
        assert re.search(r"\.scroll, \.table-wrap \{ overflow-x: auto; max-width: 100%; \}", css)
        # every table opens right inside a scrolling wrapper
        n_tables = html.count("<table")
        wrapped = len(re.findall(r"<div class=['\"](?:scroll|table-wrap)['\"]>\s*<table", html))
        assert n_tables == wrapped > 0


def test_parameters_that_differ_shown_the_rest_collapsed(default_report):
    _, page, _ = default_report
    shown = re.search(r'<table id="parameter-table">(.*?)</table>', page, re.S)[1]
    names = set(re.findall(r"<code>([A-Za-z_]+)</code>", shown))
    assert {"c_s", "c_e", "b"} <= names and "k_s" not in names and "m_s" not in names  # the same in both designs
    assert re.search(r'<details id="all-parameters">.*?<table id="parameter-table-all">', page, re.S)


def test_page_table_mm_and_near_zero():
    df = pd.DataFrame(
        {"stroke_rms_m": [0.0123, 0.0], "c_s_ns_per_m": [5000.0, 9.732e-15], "rel_residual": [1e-16, 2e-16]}
    )
    t = page_table(df)
    assert list(t.columns) == ["stroke_rms_mm", "c_s_ns_per_m", "rel_residual"]
    assert t.stroke_rms_mm[0] == pytest.approx(12.3, rel=1e-12)
    assert t.c_s_ns_per_m[1] == 0.0 and t.rel_residual[0] == 1e-16  # dimensionless residuals kept
    head = pd.DataFrame({"value": [9.732e-15, 3.7e-16], "unit": ["N·s/m", "1"]})
    assert list(page_table(head)["value"]) == [0.0, 3.7e-16]


def test_axis_labels_carry_units():
    assert axis_label("c_s") == "c_s [N·s/m]"
    assert axis_label("body_acceleration_rms") == "body_acceleration_rms [m/s²]"
    assert axis_label("k_s_f") == "k_s_f [N/m]"


def test_rig_verdict_names_the_frequency():
    p = pd.DataFrame(
        {
            "frequency_hz": [1.5, 2.0, 3.0],
            "power_out_w": [1.0, 3.0, 10.0],
            "measured_power_out_w": [1.0, 2.0, 4.0],
            "efficiency_dcdc": [0.7, 0.85, 0.8],
            "measured_efficiency_dcdc": [0.72, 0.81, 0.77],
            "power_in_w": [1.5, 4.0, 13.0],
            "measured_power_in_w": [1.5, 3.0, 5.0],
        }
    )
    v = rig_verdict(p)
    assert "run the harvester at 3 Hz" in v and "best at 2 Hz" in v
    assert "within 4.0 percentage points" in v and "2.6×" in v  # the largest gap, 0.04: below the 5 pp limit
    p["efficiency_dcdc"] = [0.9, 0.85, 0.8]  # a 18 pp gap at 1.5 Hz: not calibrated
    assert "not calibrated" in rig_verdict(p) and "18.0 percentage points" in rig_verdict(p)


def test_gallery_verdict_from_headline():
    from regensus.reporting.gallery import gallery_verdict

    h = [
        {"key": "li2019_car_ba_amplitude_2hz", "value": 0.97},
        {"key": "li2019_car_passive_ba_amplitude_2hz", "value": 1.02},
        {"key": "wang_1hz_optimum_c_s_grid", "value": 0.0},
        {"key": "wang_1hz_optimum_c_s_pso", "value": 9.732e-15},
        {"key": "wang_1hz_optimum_efficiency", "value": 0.946},
    ]
    v = " ".join(gallery_verdict(h))
    assert "choose the EMD car" in v and "4.9 % lower" in v
    assert "PSO finds 0)" in v and "e-15" not in v


def test_one_c_max_default():
    from typer.testing import CliRunner

    from regensus.cli import app

    for cmd in (["simulate", "--help"], ["study", "laws", "--help"]):
        out = CliRunner().invoke(app, cmd, env={"COLUMNS": "200"}).output
        assert f"default {DEFAULT_C_MAX:g}" in " ".join(out.split())


def test_sweep_verdict_picks_the_best_harvester_among_comfortable_designs():
    from regensus.studies.verdicts import sweep_verdict

    df = pd.DataFrame(
        {
            "c_s": [100.0, 200.0, 300.0, 400.0],
            "power_motor_w_mean": [50.0, 40.0, 30.0, 60.0],
            "body_acceleration_rms_mean": [1.05, 1.0, 1.2, 1.5],
        }
    )
    v = sweep_verdict(df, ["c_s"], ["power_motor_w_mean", "body_acceleration_rms_mean"])
    # oracle by hand: within 10 % of the lowest acceleration (1.0): c_s 100 and 200; of those 100 harvests most
    assert v.startswith("Choose c_s = 100: the most power_motor_w_mean (50)")
    assert "best body_acceleration_rms_mean: 1 at c_s = 200" in v and "best power_motor_w_mean: 60 at c_s = 400" in v


def test_rig_study_keeps_its_warnings_for_the_report(monkeypatch, tmp_path):
    import regensus.studies.rig_efficiency as rig

    def fake(*_a, **_k):  # a run that warns twice with the same text and once more
        warnings.warn("P_out below P_in at 4 Hz", PlausibilityWarning, stacklevel=1)
        warnings.warn("P_out below P_in at 4 Hz", PlausibilityWarning, stacklevel=1)
        warnings.warn("stroke beyond travel", PlausibilityWarning, stacklevel=1)
        return rig.RigEfficiencyResult(pd.DataFrame(), pd.DataFrame(), {}, "averaged")

    monkeypatch.setattr(rig, "_run_rig_efficiency", fake)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = rig.run_rig_efficiency()
    assert res.warnings == ("P_out below P_in at 4 Hz", "stroke beyond travel")  # each once, in order
    assert [str(w.message) for w in caught] == list(res.warnings)  # raised again for the CLI's stderr
