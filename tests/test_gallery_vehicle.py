"""The gallery's whole-vehicle section (regensus.reporting.gallery.vehicle), run alone on a quick grid.

Checks that its four figures (PNG + SVG + CSV) and two tables are written with titles naming a
theory section, and that the plotted numbers are the API's: the modes and the class C harvest
against direct calls of vehicle_modes / vehicle_random_road_statistics on the default grid,
the class C totals against a previous run's numbers, and the ISO 8608 class scaling (power ∝ G_d(n0),
×4 per class; RMS ∝ √G_d(n0), ×2 per class) as an oracle independent of the code.
The whole gallery (with this section) is run by tests/test_gallery.py.
"""

import re

import numpy as np
import pandas as pd
import pytest

from regensus.analysis.vehicle import vehicle_frequency_response, vehicle_modes, vehicle_random_road_statistics
from regensus.mechanics.vehicle import Vehicle
from regensus.reporting.gallery import vehicle as gv
from regensus.reporting.page import Page

THEORY_TITLE = re.compile(r"\(theory §\d+(\.\d+)?(, §\d+(\.\d+)?)*\)$")


@pytest.fixture(scope="module")
def section(tmp_path_factory):
    out = tmp_path_factory.mktemp("gallery_vehicle")
    (out / "figures").mkdir()
    page = Page(out, "test")
    ticks: list[str] = []
    gv.vehicle_section(page, gv.run_settings(True), ticks.append)
    return out, page, ticks


def fig_csv(out, stem):
    return pd.read_csv(out / "figures" / f"{stem}.csv")


def test_every_figure_and_table_is_written(section):
    out, page, ticks = section
    assert [f["stem"] for f in page.figures] == list(gv.VEHICLE_FIGURES)
    assert [t["stem"] for t in page.tables] == ["vehicle_modes", "vehicle_harvest"]
    for stem in gv.VEHICLE_FIGURES:
        png, svg, csv = (out / "figures" / f"{stem}.{ext}" for ext in ("png", "svg", "csv"))
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", stem
        assert "<svg" in svg.read_text(encoding="utf-8"), stem
        assert len(pd.read_csv(csv)) > 0, stem
    for item in page.figures + page.tables:
        assert THEORY_TITLE.search(item["title"]), item["title"]
    html = (out / "report_section.html").read_text(encoding="utf-8")
    assert html.count("<svg") == len(gv.VEHICLE_FIGURES) and 'id="vehicle"' in html
    assert len(ticks) == 2


def test_modes_are_the_api_modes(section):
    out, page, _ = section
    d = fig_csv(out, "vehicle_modes")
    m = vehicle_modes(Vehicle.from_preset("generic_sedan_emd"))
    assert list(d["mode"]) == list(m.mode_names)
    assert list(d["mode"][:3]) == ["heave", "pitch", "roll"]  # the body modes are the lowest three
    # oracle: a direct API call; tolerance: the CSV's round trip (17 significant digits)
    np.testing.assert_allclose(d["natural_frequency_hz"], m.natural_frequencies_hz, rtol=1e-12)
    np.testing.assert_allclose(d["damping_ratio"], m.damping_ratios, rtol=1e-12)
    head = {h["key"]: h["value"] for h in page.headline}
    assert head["vehicle_heave_frequency_hz"] == pytest.approx(m.natural_frequencies_hz[0], rel=1e-12)


def test_body_response_is_the_api_response(section):
    out, _, _ = section
    d = fig_csv(out, "vehicle_body_response")
    heave = d[d["output"] == "heave_acceleration"]
    f = heave["frequency_hz"].to_numpy()
    k = len(f) // 2
    fr = vehicle_frequency_response(Vehicle.from_preset("generic_sedan_emd"), [f[k]])
    h = sum(fr["heave_acceleration", c] for c in ("fl", "fr", "rl", "rr"))
    # oracle: a direct API call at one plotted frequency; tolerance: the CSV's round trip
    assert heave["magnitude"].iloc[k] == pytest.approx(abs(h[0]), rel=1e-12)
    # quasi-static limit: the body follows the road, |z̈ / x_g| → ω² (0.3 Hz is a quarter of the 1.21 Hz
    # heave mode: the dynamic factor 1 / |1 − (f/f_n)²| and the damping move it by less than 10 %)
    assert heave["magnitude"].iloc[0] / (2 * np.pi * f[0]) ** 2 == pytest.approx(1.0, rel=0.1)


def test_corner_power_agrees_with_the_api_and_the_previous_run(section):
    out, page, _ = section
    d = fig_csv(out, "vehicle_corner_power")
    assert sorted(d["road_class"].unique()) == ["A", "B", "C", "D"]
    np.testing.assert_allclose(sorted(d["speed_km_h"].unique()), [36.0, 72.0, 108.0])
    car = Vehicle.from_preset("generic_sedan_emd")
    head = {h["key"]: h["value"] for h in page.headline}
    for u, previous in ((10.0, 193.7), (20.0, 394.1), (30.0, 598.0)):
        rows = d[(d["road_class"] == "C") & (d["speed_m_s"] == u)]
        total = rows["power_motor_w"].sum()
        # oracle: a direct API call on its default grid (4001 points, the figure's quick grid has 801);
        # tolerance 1e-6: Simpson's rule in ln f converges to 5e-11 between the two grids
        st = vehicle_random_road_statistics(car, "C", u)
        assert total == pytest.approx(st.power_motor_w, rel=1e-6)
        for c in car.corners:
            assert rows[rows["corner"] == c]["power_motor_w"].iloc[0] == pytest.approx(
                st.corners[c]["power_motor_w"], rel=1e-6
            )
        assert total == pytest.approx(previous, abs=0.05)  # the previous run's totals, to their 0.1 W
        assert head[f"vehicle_power_motor_w_C_{u * 3.6:.0f}kmh"] == pytest.approx(total, rel=1e-12)
    tab = pd.read_csv(out / "vehicle_harvest.csv")
    c72 = tab[(tab["road_class"] == "C") & (tab["speed_km_h"] == 72.0)]["total_power_motor_w"].iloc[0]
    assert c72 == pytest.approx(head["vehicle_power_motor_w_C_72kmh"], rel=1e-12)


def test_iso_class_scaling_of_power_and_comfort(section):
    out, _, _ = section
    # oracle: ISO 8608 G_d(n0) is ×4 per class (theory §2) and every response is linear in the road,
    # so a power (∝ variance) is ×4 and an RMS ×2 per class, to rounding (1e-12)
    d = fig_csv(out, "vehicle_corner_power")
    p = d.pivot_table(index=["speed_m_s", "corner"], columns="road_class", values="power_motor_w")
    for lo, hi in ("AB", "BC", "CD"):
        np.testing.assert_allclose(p[hi] / p[lo], 4.0, rtol=1e-12)
    w = fig_csv(out, "vehicle_comfort")
    assert set(w["design"]) == {"generic_sedan_emd", "generic_sedan"}
    q = w.pivot_table(index=["design", "speed_m_s"], columns="road_class", values="wk_rms_m_s2")
    for lo, hi in ("AB", "BC", "CD"):
        np.testing.assert_allclose(q[hi] / q[lo], 2.0, rtol=1e-12)


def test_comfort_is_the_api_comfort(section):
    out, _, _ = section
    w = fig_csv(out, "vehicle_comfort")
    r = w[(w["design"] == "generic_sedan_emd") & (w["road_class"] == "C")].iloc[-1]
    st = vehicle_random_road_statistics(Vehicle.from_preset("generic_sedan_emd"), "C", float(r["speed_m_s"]))
    # oracle: a direct API call on its default grid; tolerance 1e-6 (the quick grid's Simpson error)
    assert r["wk_rms_m_s2"] == pytest.approx(st.body_acceleration_wk_rms, rel=1e-6)
    # the Wk weighting lowers the RMS: |W_k| ≤ 1.06 everywhere and ≈ 0.5 at the 1.2 Hz heave mode
    assert np.all(w["wk_rms_m_s2"] < w["heave_acceleration_rms_m_s2"])
