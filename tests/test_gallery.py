"""Gallery (``regensus gallery``): every figure and table of both studies written, titled, self-contained, and right.

One quick run (module fixture) is checked for completeness (PNG + SVG + CSV per
figure, CSV per table), titles naming a theory-manual section, a report.html with every
figure inlined and no external resource, a finite summary.json, and against
independent oracles on the data written: the tire-damping law and the ISO 8608
PSD typed in from the theory manual, the quasi-static limits of the Bode curves, the 3/4
ripple of the PMSM on a resistor, the measured rig numbers of theory §6, and the
harmonic steady state of the time-domain runs.
"""

import html
import json
import math
import re
from contextlib import contextmanager

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

import regensus.reporting.gallery as gallery_pkg
from regensus.cli import app
from regensus.reporting.gallery import run_gallery
from regensus.version import __version__

FIGURES = (
    "modes_vs_inertance",
    "bode_inertance",
    "iso8608_psd",
    "sine_time_response",
    "sine_amplitude_frequency",
    "pmsm_resistive_damping",
    "rig_harvest_signals_2hz",
    "rig_efficiency",
    "force_loops",
    "tire_damping_law",
    "sensitivity_efficiency",
    "damping_tradeoff",
    "four_segment_sine",
    "bench_sweep",
    "vehicle_modes",
    "vehicle_body_response",
    "vehicle_corner_power",
    "vehicle_comfort",
)
TABLES = (
    "natural_frequencies",
    "sine_steady_state",
    "rig_power",
    "loop_damping",
    "sensitivity_coefficients",
    "optimum",
    "segment_sine",
    "bench_steps",
    "vehicle_modes",
    "vehicle_harvest",
    "headline",
)
THEORY_TITLE = re.compile(r"\(theory §\d+(\.\d+)?(, §\d+(\.\d+)?)*\)$")
# theory §2, typed in: G_d(n0) [m³] for classes A … H, n0 = 0.1 cycles/m
GD_N0 = dict(zip("ABCDEFGH", (16e-6, 64e-6, 256e-6, 1024e-6, 4096e-6, 16384e-6, 65536e-6, 262144e-6)))


PROGRESS: list[dict] = []  #: the bars the gallery fixture opened (total, steps advanced)


@contextmanager
def recording_bar(total, description, enabled=True):
    """Stands in for regensus.progress.progress_bar: records N and the steps advanced."""
    bar = {"total": total, "done": 0, "enabled": enabled}
    PROGRESS.append(bar)

    def advance(n=1, description=None):
        bar["done"] += n
        assert bar["done"] <= total, bar  # never past N

    yield advance


@pytest.fixture(scope="module")
def gallery(tmp_path_factory):
    out = tmp_path_factory.mktemp("gallery")
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(gallery_pkg, "progress_bar", recording_bar)
        res = run_gallery(out, quick=True, progress=True)
    return out, res


def test_progress_counts_every_figure_written(gallery):
    _, res = gallery
    (bar,) = PROGRESS
    # N is declared up front from the sections' figure lists; it must equal the figures written
    assert gallery_pkg.FIGURES == FIGURES
    assert bar["total"] == bar["done"] == len(res["figures"]) == len(FIGURES) and bar["enabled"] is True


def test_damping_columns_follow_the_naming_rule(gallery):
    # regensus.quantities.column_name: N·s/m is the suffix "_ns_m", never "_ns_per_m"
    from regensus.quantities import column_name

    out, _ = gallery
    assert column_name("c_s", "N·s/m") == "c_s_ns_m"
    cols = set()
    for path in [*out.glob("*.csv"), *(out / "figures").glob("*.csv")]:
        cols |= set(pd.read_csv(path, nrows=0).columns)
    assert not [c for c in cols if "_ns_per_m" in c]
    assert {"c_s_ns_m", "c_t_ns_m"} <= cols


def fig_csv(out, stem):
    return pd.read_csv(out / "figures" / f"{stem}.csv")


def test_every_figure_and_table_is_written(gallery):
    out, res = gallery
    assert [f["stem"] for f in res["figures"]] == list(FIGURES)
    assert sorted(t["stem"] for t in res["tables"]) == sorted(TABLES)
    for stem in FIGURES:
        png, svg, csv = (out / "figures" / f"{stem}.{ext}" for ext in ("png", "svg", "csv"))
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", stem
        assert "<svg" in svg.read_text(encoding="utf-8"), stem
        assert len(pd.read_csv(csv)) > 0, stem
    for stem in TABLES:
        assert len(pd.read_csv(out / f"{stem}.csv")) > 0, stem
    assert (out / "report.html").is_file() and (out / "summary.json").is_file()


def test_every_title_names_a_theory_section(gallery):
    out, res = gallery
    page = (out / "report.html").read_text(encoding="utf-8")
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["figures"] == res["figures"] and summary["tables"] == res["tables"]
    for item in summary["figures"] + summary["tables"]:
        assert THEORY_TITLE.search(item["title"]), item["title"]
        assert html.escape(item["title"]) in page, item["title"]


def test_report_is_self_contained(gallery):
    out, _ = gallery
    page = (out / "report.html").read_text(encoding="utf-8")
    assert page.count("<svg") == len(FIGURES)
    assert not re.search(r"""(?:src|href)\s*=\s*["']?\s*(?:https?:)?//""", page, re.I)
    assert not re.search(r"<script|<link|<img|<iframe|@import|url\(\s*['\"]?(?:https?:)?//", page, re.I)
    assert "run_gallery(" in page and f"regensus {__version__}" in page  # the exact command and the version


def test_summary_json_has_only_finite_numbers(gallery):
    out, _ = gallery

    def bad_constant(name):
        raise AssertionError(f"non-finite number {name} in summary.json")

    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"), parse_constant=bad_constant)

    def walk(x, path="$"):
        if isinstance(x, dict):
            for k, v in x.items():
                walk(v, f"{path}.{k}")
        elif isinstance(x, list):
            for i, v in enumerate(x):
                walk(v, f"{path}[{i}]")
        else:
            assert x is not None, path
            if isinstance(x, float):
                assert math.isfinite(x), path

    walk(summary)
    assert len(summary["headline"]) >= 30
    assert summary["meta"]["quick"] is True and summary["meta"]["fidelity"] == "switched"


def test_tire_damping_csv_is_the_spec_law(gallery):
    out, _ = gallery
    d = fig_csv(out, "tire_damping_law")
    f = d["frequency_hz"].to_numpy()
    np.testing.assert_allclose(d["c_t_ns_m"], 2283.0 * f**-0.9667, rtol=1e-12)
    assert f.min() <= 1.0 and f.max() >= 15.0


def test_iso_psd_csv_against_the_spec_table(gallery):
    out, _ = gallery
    d = fig_csv(out, "iso8608_psd")
    f = d["frequency_hz"].to_numpy()
    for u in (10.0, 30.0):
        at_n0 = np.flatnonzero(np.isclose(f, 0.1 * u, rtol=1e-12))
        assert at_n0.size == 1
        for c, g0 in GD_N0.items():
            col = d[f"G_d_class_{c}_{u:g}m_s"].to_numpy()
            assert col[at_n0[0]] == pytest.approx(g0 / u, rel=1e-12)  # G_d(f = n0 u) = G_d(n0) / u
            np.testing.assert_allclose(col, g0 / u * (f / (0.1 * u)) ** -2, rtol=1e-12)


def test_bode_csv_quasi_static_limits(gallery):
    out, _ = gallery
    d = fig_csv(out, "bode_inertance")
    m_tot, k_t = 317.5 + 32.5, 192000.0  # theory §6 li2019_car
    f0 = d["frequency_hz"].min()
    assert f0 == pytest.approx(0.1)
    w2 = (2 * np.pi * f0) ** 2
    low = d[d["frequency_hz"] == f0]
    assert len(low) == 5
    for r in low.itertuples():
        # x_s/x_g → 1: |BA/x_g| / ω² → 1 (the body mode is at 1.24 Hz: (0.1/1.24)² < 1 %)
        assert r.body_acceleration_mag_m_s2_m / w2 == pytest.approx(1.0, abs=0.01), r.suspension
        # DTD → 0 like the quasi-static tire deflection ω² (m_s + m_u) / k_t ≈ 7e-4
        assert r.tire_deflection_mag_m_m < 2e-3
        assert r.tire_deflection_mag_m_m == pytest.approx(w2 * m_tot / k_t, rel=0.03), r.suspension
    # with b = 0 the EMD car (c_e = 1500) is the passive car (c_s = 1500): identical curves
    b0 = d[d["inertance_kg"] == 0.0].groupby("suspension")
    assert len(b0) == 2
    (_, a), (_, b) = list(b0)
    np.testing.assert_allclose(
        a["tire_deflection_mag_m_m"].to_numpy(), b["tire_deflection_mag_m_m"].to_numpy(), rtol=1e-12
    )
    assert sorted(d["inertance_kg"].round(2).unique()) == [0.0, 3.74, 7.48, 15.0]


def test_resistive_load_ripple_three_quarters(gallery):
    out, _ = gallery
    d = fig_csv(out, "pmsm_resistive_damping")
    K_e, r_s = 0.30, 1.2  # li2019_rig's (assumed) PMSM
    for R_L, g in d.groupby("R_L_ohm"):
        closed = g[g["source"] == "closed_form"]
        c = closed["c_em_nms_rad"].to_numpy()
        assert c.min() / c.max() == pytest.approx(0.75, abs=1e-9)
        assert c.max() == pytest.approx(3 * K_e**2 / (2 * r_s + R_L), rel=1e-9)
        sim = g[g["source"] == "switched_simulation"]
        ref = np.interp(sim["theta_e_rad"], closed["theta_e_rad"], c)
        err = np.abs(sim["c_em_nms_rad"].to_numpy() - ref)
        assert np.median(err) < 0.01 * c.max(), R_L  # away from commutation the switched chain follows the closed form
        assert sim["c_em_nms_rad"].min() / sim["c_em_nms_rad"].max() < 0.9  # and ripples


def test_rig_tables_carry_the_spec_measurements(gallery):
    out, res = gallery
    p = pd.read_csv(out / "rig_power.csv")
    np.testing.assert_allclose(p["frequency_hz"], [1.5, 2, 3, 4])
    np.testing.assert_allclose(p["measured_power_in_w"], [1.61, 2.17, 3.66, 4.02])
    np.testing.assert_allclose(p["measured_power_out_w"], [1.16, 1.25, 2.62, 3.36])
    assert np.all((p["efficiency_dcdc"] > 0) & (p["efficiency_dcdc"] < 1))
    assert np.all(p["energy_relative_residual"] < 1e-3)
    assert res["headline"]["rig_power_in_w_2hz"] == pytest.approx(p["power_in_w"][1], rel=1e-12)
    lp = pd.read_csv(out / "loop_damping.csv")
    np.testing.assert_allclose(lp["measured_oil_damper"], [1167, 1113, 930])
    np.testing.assert_allclose(lp["measured_emd"], [1146, 1150, 1127])
    np.testing.assert_allclose(lp["simulated_oil_damper_li2019_car_passive"], 1500.0, rtol=1e-9)  # linear: c_eq = c_s
    assert np.all(np.abs(lp["simulated_emd"] / 1000.0 - 1) < 0.2)  # the controller tracks its 1000 N·s/m reference


def test_time_domain_runs_reach_the_harmonic_steady_state(gallery):
    out, _ = gallery
    st = pd.read_csv(out / "sine_steady_state.csv")
    assert len(st) == 12 and np.all(np.abs(st["relative_difference"]) < 0.02)
    seg = pd.read_csv(out / "segment_sine.csv")
    np.testing.assert_allclose(seg["frequency_hz"], [1, 3, 7, 10])
    np.testing.assert_allclose(seg["c_t_ns_m"], 2283.0 * seg["frequency_hz"] ** -0.9667, rtol=1e-12)
    late = seg[seg["frequency_hz"] >= 7]  # the higher segments settle well within a quick run's 2 s
    np.testing.assert_allclose(late["body_acceleration_rms"], late["harmonic_body_acceleration_rms"], rtol=0.01)
    np.testing.assert_allclose(late["tire_load_rms"], late["harmonic_tire_load_rms"], rtol=0.01)
    assert np.all(seg["energy_relative_residual"] < 1e-9)
    t = fig_csv(out, "four_segment_sine")["time_s"].to_numpy()
    assert np.all(np.diff(t) > 0)  # the segments are joined without a repeated sample


def test_optimum_pso_agrees_with_the_grid(gallery):
    out, _ = gallery
    opt = pd.read_csv(out / "optimum.csv")
    for case, g in opt.groupby("case"):
        pso, grid = g[g["method"] == "pso"].iloc[0], g[g["method"] == "grid"].iloc[0]
        assert abs(pso["c_s"] - grid["c_s"]) < 0.01 * 5000.0, case
        assert bool(pso["feasible"]) and bool(grid["feasible"])
    tr = fig_csv(out, "damping_tradeoff")
    for case, g in tr.groupby("case"):
        best = g.loc[g["goal"][g["feasible"]].idxmin(), "c_s_ns_m"]
        assert abs(best - opt[(opt["case"] == case) & (opt["method"] == "grid")]["c_s"].iloc[0]) < 0.02 * 5000.0


def test_bench_csv_has_every_setting_and_step(gallery):
    out, _ = gallery
    steps = pd.read_csv(out / "bench_steps.csv")
    assert sorted(steps["c_s_ns_m"].unique()) == [200.0, 400.0, 1000.0]
    f = [0.5, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15]  # theory §2 bench sweep
    for _, g in steps.groupby("c_s_ns_m"):
        np.testing.assert_allclose(g["frequency_hz"], f)
        np.testing.assert_allclose(g["amplitude_m"], np.where(np.array(f) <= 7, 0.015, 0.005))
    v = fig_csv(out, "bench_sweep")
    sig = v[v["series"] == "signal"]
    assert set(sig["c_s_ns_m"]) == {200.0, 400.0, 1000.0} and np.all(sig["terminal_voltage_v"] >= 0)


runner = CliRunner()


def test_cli_gallery_averaged_json(tmp_path):
    res = runner.invoke(app, ["gallery", "--output", str(tmp_path), "--fidelity", "averaged", "--quick", "--json"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)  # stdout is the JSON alone (no bar text)
    assert d["fidelity"] == "averaged" and [f["stem"] for f in d["figures"]] == list(FIGURES)
    page = (tmp_path / "report.html").read_text(encoding="utf-8")
    assert "regensus gallery --output" in page and "--fidelity averaged --quick" in page
    assert page.count("<svg") == len(FIGURES)


@pytest.mark.parametrize(
    "args, words",
    [
        (["--fidelity", "spice"], "fidelity must be 'switched' or 'averaged'"),
        (["--quick"], "is not a folder"),
    ],
)
def test_cli_gallery_bad_input_is_one_line(tmp_path, args, words):
    target = tmp_path / "a_file.txt"
    target.write_text("x")
    res = runner.invoke(app, ["gallery", "--output", str(target if "--quick" in args else tmp_path), *args])
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.stderr.strip().splitlines() if ln]
    assert len(lines) == 1 and lines[0].startswith("error: ") and words in lines[0], res.stderr
    assert "Traceback" not in res.output
