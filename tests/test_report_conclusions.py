"""The default report concludes: contents, Δ % against the baseline, a generated verdict, links, mm strokes.

The study runs once per module; every check reads the page and ``summary.json`` it wrote.
"""

import json
import re
from html.parser import HTMLParser
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from matplotlib.colors import to_hex

from regensus.plotting import new_figure, plot_harvest
from regensus.reporting.page import format_number
from regensus.reporting.rig_report import rig_gap_text
from regensus.reporting.study_report import fmt_percent, fmt_value, write_report
from regensus.studies.scenario import Scenario, run_study

TAG = "C_at_16.667_m_s"


class _Tags(HTMLParser):
    """Every start tag with its attributes, and the text of the verdict paragraph."""

    def __init__(self):
        super().__init__()
        self.tags: list[tuple[str, dict]] = []
        self.verdict = ""
        self._in_verdict = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.append((tag, a))
        if a.get("id") == "verdict-text":
            self._in_verdict = True

    def handle_endtag(self, tag):
        if tag == "p":
            self._in_verdict = False

    def handle_data(self, data):
        if self._in_verdict:
            self.verdict += data


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("conclusions")
    result = run_study(Scenario())
    path = write_report(result, out, command="pytest tests/test_report_conclusions.py")
    page = path.read_text(encoding="utf-8")
    tags = _Tags()
    tags.feed(page)
    doc = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    renamed = set(doc.get("deprecated_keys", {}).values())  # the new names carried beside the old for one release
    summary = [{k: v for k, v in row.items() if k not in renamed} for row in doc["summary"]]
    return SimpleNamespace(out=out, page=page, tags=tags, summary=summary, result=result)


def test_contents_anchors_exist(report):
    ids = {a["id"] for _, a in report.tags.tags if "id" in a}
    nav = re.search(r'<nav id="contents".*?</nav>', report.page, re.S)
    assert nav, "no table of contents"
    toc = re.findall(r'href="#([^"]+)"', nav[0])
    for needed in ("verdict", "summary", "figures", "random-road", "energy", "files", "fig-simulation"):
        assert needed in toc, needed
    internal = [a["href"][1:] for t, a in report.tags.tags if t == "a" and a.get("href", "").startswith("#")]
    missing = [h for h in internal if h not in ids]
    assert not missing, missing  # every in-page link lands on an element


def test_delta_column_is_relative_change_from_summary(report):
    rows = {r["suspension"]: r for r in report.summary}
    base = rows["passive"]  # the baseline: no EM damping, no inertance
    cells = [a for t, a in report.tags.tags if t == "td" and "data-key" in a]
    assert {a["data-suspension"] for a in cells} == {"EMD"}
    with_delta = [a for a in cells if "data-delta" in a]
    # every quantity whose baseline is non-zero has its Δ; the zero ones (c_e, b, motor power) show "—"
    expected = [k for k, v in base.items() if isinstance(v, float) and v != 0.0]
    assert sorted(a["data-key"] for a in with_delta) == sorted(expected)
    for a in with_delta:
        k = a["data-key"]
        oracle = (rows["EMD"][k] - base[k]) / base[k]  # oracle: the definition, from summary.json
        assert float(a["data-delta"]) == pytest.approx(oracle, abs=1e-9), k
    # the better value is marked: EMD's lower body acceleration green, its higher tire load red
    ba = re.search(rf'<td class="delta (\w*)" data-key="ba_rms_m_s2_{TAG}"', report.page)[1]
    tl = re.search(rf'<td class="delta (\w*)" data-key="tire_load_rms_n_{TAG}"', report.page)[1]
    assert rows["EMD"][f"ba_rms_m_s2_{TAG}"] < base[f"ba_rms_m_s2_{TAG}"] and ba == "ok"
    assert rows["EMD"][f"tire_load_rms_n_{TAG}"] > base[f"tire_load_rms_n_{TAG}"] and tl == "bad"
    shown = re.search(rf'data-key="ba_rms_m_s2_{TAG}"[^>]*>([^<]+)<', report.page)[1]
    d = (rows["EMD"][f"ba_rms_m_s2_{TAG}"] - base[f"ba_rms_m_s2_{TAG}"]) / base[f"ba_rms_m_s2_{TAG}"]
    assert shown == f"{100 * d:+.2f} %"


def test_verdict_states_the_summary_numbers(report):
    emd, base = report.summary
    v = " ".join(report.tags.verdict.split())
    assert "EMD" in v and "passive baseline" in v and "60 km/h" in v
    p = emd[f"power_motor_w_{TAG}"]
    # the mechanical power into c_e, and the electrical power: its share 1 − c_e/c_sc (winding loss deducted)
    assert f"{fmt_value(p)} W go into its EM damping c_e" in v
    assert f"delivers {fmt_value(emd[f'power_electrical_w_{TAG}'])} W of electrical power" in v
    assert f"{fmt_value(100 * p / emd[f'power_absorbed_w_{TAG}'])} % of the" in v
    for key, what, unit in (
        (f"ba_rms_m_s2_{TAG}", "RMS body acceleration", "m/s²"),
        (f"tire_load_rms_n_{TAG}", "RMS dynamic tire load", "N"),
    ):
        d = (emd[key] - base[key]) / base[key]
        word = "lower" if d < 0 else "higher"
        assert f"{fmt_percent(d)} % {word} {what} ({fmt_value(emd[key])} against {fmt_value(base[key])} {unit})" in v
    for f in ("2", "3"):
        assert f"delivers {fmt_value(emd[f'power_electrical_w_sine_{f}hz'])} W of electrical power" in v
    assert fmt_value(emd[f"sws_rms_m_{TAG}"] * 1e3) + " against" in v  # stroke in mm


def test_every_href_exists_and_every_file_is_linked(report):
    hrefs = [a["href"] for t, a in report.tags.tags if t == "a" and "href" in a]
    files = [h for h in hrefs if not h.startswith("#")]
    assert files and all(not re.match(r"[a-z]+:", h) for h in files)  # relative: self-contained folder
    missing = [h for h in files if not (report.out / h).is_file()]
    assert not missing, missing
    written = {str(p.relative_to(report.out)) for p in report.out.rglob("*") if p.is_file()} - {"report.html"}
    assert written <= set(files), written - set(files)
    # no file name left as bare code outside a link
    unlinked = re.sub(r"<a href=[^>]*>.*?</a>", "", report.page, flags=re.S)
    bare = re.findall(r"<code>([\w/.-]+\.(?:csv|png|svg|json))</code>", unlinked)
    assert not bare, bare


def test_strokes_in_mm(report):
    emd = report.summary[0]
    row = re.search(
        rf'<td class="text" title="sws_rms_m_{TAG}">[^<]*</td><td class="text">([^<]*)</td>\s*'
        r'<td class="num[^"]*"[^>]*>([^<]+)</td>',
        report.page,
    )
    assert row[1] == "mm" and row[2] == format_number(emd[f"sws_rms_m_{TAG}"] * 1e3)
    sim_svg = (report.out / "figures" / "simulation.svg").read_text(encoding="utf-8")
    loops_svg = (report.out / "figures" / "force_loops.svg").read_text(encoding="utf-8")
    assert "stroke SWS [mm]" in sim_svg and "road input x_g [mm]" in sim_svg
    assert "stroke [mm]" in loops_svg
    assert "SWS [m]" not in sim_svg and "DTD [m]" not in report.page


def test_time_window_and_psd(report):
    sim = pd.read_csv(report.out / "figures" / "simulation.csv")
    # the scenario's run is 20 s: the window is the 5 s around its middle, stated in the caption
    assert sim.time_s.min() == pytest.approx(7.5, abs=1e-9) and sim.time_s.max() == pytest.approx(12.5, abs=1e-9)
    assert "Window 7.5–12.5 s of the 20 s run" in report.page
    assert set(sim.suspension) == {"EMD", "passive"}
    emd = sim[sim.suspension == "EMD"]
    # oracle: damper power = (c_s + c_e) (ẋ_u − ẋ_s)², c_e = 1500 N·s/m for li2019_car (c_s = 0)
    assert np.allclose(emd.power_damper_w, 1500.0 * (emd.v_u_m_s - emd.v_s_m_s) ** 2, rtol=1e-12)
    psd = pd.read_csv(report.out / "figures" / "output_psd.csv")
    e = psd[psd.suspension == "EMD"]
    df = float(np.diff(e.frequency_hz)[0])
    # oracle: Parseval, ∫ G df = variance; the Welch bins without 0 Hz miss little (mean removed): 5 %
    var = report.summary[0]["sim_ba_rms_m_s2"] ** 2
    assert float(e.body_acceleration_psd_m2_s4_hz.sum() * df) == pytest.approx(var, rel=0.05)


def test_modes_axis_shows_both_modes(report):
    svg = (report.out / "figures" / "modes_vs_inertance.svg").read_text(encoding="utf-8")
    fn = report.summary[0]["body_mode_hz"]
    assert f"{fn:.3g} Hz at b = " in svg  # the body mode is labelled inside the axes
    ticks = [float(t) for t in re.findall(r">\s*([0-9.]+)\s*</text>", svg)]
    assert 1.0 in ticks and 10.0 in ticks  # 1–2–5 ticks below and above the modes


def test_rig_gap_is_explained():
    # oracle: docs/power-chain.md §9 table (switched, 3 s per point)
    p = pd.DataFrame(
        {
            "frequency_hz": [1.5, 2.0, 3.0, 4.0],
            "power_in_w": [1.61, 4.29, 12.89, 25.61],
            "measured_power_in_w": [1.61, 2.17, 3.66, 4.02],
            "stroke_amplitude_m": [6.07e-3, 7.42e-3, 8.52e-3, 8.99e-3],
        }
    )
    text = rig_gap_text(p)
    assert "6.4× the measured" in text  # 25.61 / 4.02 = 6.37
    assert "3.6 mm at 4 Hz" in text  # √(2 · 4.02 / 1000) / (2π · 4) = 3.57 mm, the §9 column
    assert "6.1 → 9 mm" in text


def test_twin_axes_are_colour_keyed():
    t = np.linspace(0.0, 1.0, 50)
    sig = {
        k: np.sin(t) for k in ("omega", "torque_ref", "torque_meas", "p_gen", "p_out", "v_out", "i_bat", "duty", "v_dc")
    }
    fig, ax = new_figure(4, 1)
    plot_harvest(SimpleNamespace(signals={"t_s": t, **sig}), axes=ax[:, 0])
    for a in (ax[0, 0], ax[2, 0]):
        for axis in [a, *(o for o in a.figure.axes if o is not a and o.bbox.bounds == a.bbox.bounds)]:
            line = axis.get_lines()[0]
            assert to_hex(axis.yaxis.label.get_color()) == to_hex(line.get_color()), axis.get_ylabel()


# ------------------------------------------------------------------------------ tidy tables (issue 11)
def test_summary_csv_is_long_and_holds_the_summary_numbers(report):
    from regensus.studies.tables import LONG_COLUMNS, long_summary

    df = pd.read_csv(report.out / "summary.csv", keep_default_na=False)
    assert tuple(df.columns) == LONG_COLUMNS == ("design", "quantity", "condition", "value", "unit")
    # oracle: summary.json, the same numbers under machine keys: one row per design and key, in order, bit for bit
    want = [
        (r["suspension"], float(v)) for r in report.summary for k, v in r.items() if k not in ("suspension", "preset")
    ]
    assert list(zip(df["design"], df["value"])) == want
    assert not df.duplicated(["design", "quantity", "condition"]).any()  # a row is named by its three labels
    cell = df.set_index(["design", "quantity", "condition"])
    emd, passive = report.summary
    for design, quantity, condition, key, unit in (
        ("EMD", "body_acceleration_rms", "ISO C 60 km/h", f"ba_rms_m_s2_{TAG}", "m/s²"),
        ("EMD", "suspension_stroke_rms", "ISO C 60 km/h", f"sws_rms_m_{TAG}", "m"),
        ("EMD", "power_motor", "harmonic 2 Hz 8 mm", "power_motor_w_sine_2hz", "W"),
        ("EMD", "loop_equivalent_damping", "loop 3 Hz 4 mm", "loop_c_eq_ns_per_m_4mm", "N·s/m"),
        ("EMD", "body_acceleration_rms", "simulated iso:C:16.667:1 20 s", "sim_ba_rms_m_s2", "m/s²"),
        ("EMD", "body_natural_frequency", "modal analysis", "body_mode_hz", "Hz"),
        ("EMD", "body_damping_ratio", "modal analysis", "body_damping_ratio", "1"),
        ("passive", "c_s", "parameter", "c_s_ns_per_m", "N·s/m"),
    ):
        row = cell.loc[(design, quantity, condition)]
        assert row["value"] == (emd if design == "EMD" else passive)[key] and row["unit"] == unit, key
    assert (df["unit"] != "").all()  # every quantity carries its unit ("1": dimensionless)
    # the API gives the same table
    pd.testing.assert_frame_equal(long_summary(report.result), df, check_exact=True)


def _csv_files(out):
    return sorted([*out.glob("*.csv"), *(out / "figures").glob("*.csv")])


def test_report_csv_headers_follow_the_unit_rule(report):
    files = _csv_files(report.out)
    assert {p.name for p in files} >= {"summary.csv", "random_road.csv", "energy_ledger.csv", "road_psd.csv"}
    for p in files:
        cols = list(pd.read_csv(p, nrows=1).columns)
        for c in cols:
            # the rule of regensus.quantities.column_name: N·s/m is `_ns_m`, never `_ns_per_m`; no spaces or units
            # written as symbols; no band as a string
            assert "_per_" not in c and " " not in c and "/" not in c and "²" not in c and c != "band_hz", (p.name, c)


def test_bands_are_two_numeric_columns(report):
    from regensus.roads import ISO_BAND

    rr = pd.read_csv(report.out / "random_road.csv")
    assert rr["band_low_hz"].dtype == rr["band_high_hz"].dtype == np.float64
    stats = [s for r in report.result.suspensions for s in r.random_road]
    np.testing.assert_array_equal(rr["band_low_hz"], [s.band_hz[0] for s in stats])
    np.testing.assert_array_equal(rr["band_high_hz"], [s.band_hz[1] for s in stats])
    # oracle: the temporal band is the spatial ISO band times the speed, f = n u (rounding only, 1e-12)
    np.testing.assert_allclose(rr["band_low_hz"], ISO_BAND[0] * rr["speed_m_s"], rtol=1e-12)
    np.testing.assert_allclose(rr["band_high_hz"], ISO_BAND[1] * rr["speed_m_s"], rtol=1e-12)
    # random_road.csv is the results' own to_dataframe(), with the suspension first, bit for bit
    want = pd.concat(
        [s.to_dataframe().assign(suspension=r.model.label) for r in report.result.suspensions for s in r.random_road],
        ignore_index=True,
    )
    pd.testing.assert_frame_equal(rr, want[["suspension", *want.columns[:-1]]], check_exact=True)
    # summary.json keeps its keys (band_hz a list) and adds the two numbers
    js = json.loads((report.out / "summary.json").read_text(encoding="utf-8"))["random_road"]
    assert js[0]["band_hz"] == [js[0]["band_low_hz"], js[0]["band_high_hz"]] == list(stats[0].band_hz)
    assert "body_acceleration_rms" in js[0]  # JSON keys are not renamed


def test_road_psd_table_is_long(report):
    from regensus.roads import iso8608_psd_temporal

    d = pd.read_csv(report.out / "figures" / "road_psd.csv")
    assert list(d.columns) == ["frequency_hz", "road_class", "speed_m_s", "psd_m2_hz"]
    assert sorted(set(d["road_class"])) == list("ABCDEFGH") and sorted(set(d["speed_m_s"])) == [10.0, 30.0]
    c = d[(d.road_class == "C") & (d.speed_m_s == 30.0)]
    # oracle: the ISO 8608 PSD function itself (the figure's data), exact
    np.testing.assert_array_equal(c["psd_m2_hz"], iso8608_psd_temporal(c["frequency_hz"].to_numpy(), "C", 30.0))
