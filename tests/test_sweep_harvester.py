"""Harvester sweeps (``analysis = "harvester"``, theory §10): one averaged chain run per design.

Oracle: the public chain API itself, :func:`regensus.harvesting.simulate_averaged` called directly on the
same inputs (the preset's car and chain with the design's values, the same road and reference): every row
must equal its run bit for bit (tolerance 0: the sweep adds no arithmetic). Resumption is checked against
the first run's dataset, the refusals by their one-line messages.
"""

import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from cli_helpers import run_error, run_json
from regensus.design.sweep import SweepSpec, load_sweep, run_sweep
from regensus.design.sweep.harvester import CHAIN_OUTPUTS, SUMMARY_KEY
from regensus.errors import ParameterError, PlausibilityWarning, ResultCheckError, SettingsError
from regensus.harvesting import ConstantDamping, parse_drive, simulate_averaged
from regensus.mechanics.quarter_car import QuarterCar
from regensus.parameters.presets import electrical_parameters
from regensus.roads import parse_road

ROOT = Path(__file__).resolve().parents[1]
ROAD = "sine:2:0.008"
#: 3 s: the sine's averaging window (second half) is past the start-up transient (the chain asks >= 2.2 s)
DURATION = 3.0


def spec(parameters=None, harvester=None, **kw):
    d = {
        "preset": "li2019_rig",
        "set": {"C_in": 47e-6},
        "analysis": "harvester",
        "chunk_size": 3,
        "design": {
            "method": "grid",
            "parameters": parameters
            or {"c_ref": {"values": [800.0, 1200.0]}, "K_e": {"values": [0.3]}, "lead": {"values": [0.012, 0.016]}},
        },
        "harvester": {"road": ROAD, "duration_s": DURATION, **(harvester or {})},
    }
    d.update(kw)
    return SweepSpec.parse(d)


def direct(c_ref, K_e, lead, duration=DURATION):
    """The oracle: the chain API on the design's inputs."""
    car = QuarterCar.from_preset("li2019_rig", lead=lead)
    el = electrical_parameters("li2019_rig", {"C_in": 47e-6, "K_e": K_e})
    return simulate_averaged(car, el, parse_road(ROAD), ConstantDamping(c_ref), duration)


def window_rms(r, name):
    x = r.signals[name][r.window_rows]
    return float(np.sqrt(np.mean(x * x)))


def test_rows_equal_direct_chain_runs_and_resume(tmp_path):
    s = spec()
    run = run_sweep(s, tmp_path / "a", serial=True, progress=False)
    assert (run.n_designs, run.n_chunks, run.designs_failed) == (4, 2, 0)
    df = load_sweep(tmp_path / "a")
    assert list(df.columns) == s.columns
    for _, row in df.iterrows():
        r = direct(row["c_ref"], row["K_e"], row["lead"])
        summ = r.summary()
        for o in CHAIN_OUTPUTS:  # oracle: the API's own summary, tolerance 0 (same inputs, same arithmetic)
            assert row[o] == float(summ[SUMMARY_KEY.get(o, o)]), o
        # oracle: the window RMS of the run's record, tolerance 0
        assert row["body_acceleration_rms"] == window_rms(r, "a_s")
        assert row["suspension_stroke_rms"] == window_rms(r, "stroke")
        assert row["check_error"] == "" and row["check_warning"] == ""
    # the designs differ (a sweep that ignored its variables would give equal rows)
    assert df["power_in_w"].nunique() == 4
    # resume: the same spec skips every chunk; a deleted chunk is the only one recomputed, to the same bytes
    again = run_sweep(s, tmp_path / "a", serial=True, progress=False)
    assert (again.chunks_computed, again.chunks_skipped) == (0, 2)
    (tmp_path / "a" / "data" / "chunk-000001.parquet").unlink()
    third = run_sweep(s, tmp_path / "a", serial=True, progress=False)
    assert (third.chunks_computed, third.chunks_skipped) == (1, 1)
    assert load_sweep(tmp_path / "a").equals(df)  # oracle: the first run's dataset, exactly


def test_failed_check_is_a_flagged_row(tmp_path):
    # 0.5 s is too short for the window to reach steady state: the API refuses its window means
    with pytest.raises(ResultCheckError) as ref:
        direct(1000.0, 0.3, 0.016, duration=0.5).summary()
    s = spec({"c_ref": {"values": [1000.0]}, "K_e": {"values": [0.3]}}, {"duration_s": 0.5})
    with pytest.warns(PlausibilityWarning, match="1 of the 1 designs this run computed failed"):
        run = run_sweep(s, tmp_path / "f", serial=True, progress=False)
    assert run.designs_failed == 1
    row = load_sweep(tmp_path / "f").iloc[0]
    assert row["check_error"] == str(ref.value)  # the API's own message
    assert all(math.isnan(row[o]) for o in CHAIN_OUTPUTS)  # flagged by check_error, never a bare NaN


def test_dynamometer_drive_equals_the_api(tmp_path):
    s = spec(
        {"K_e": {"values": [0.25, 0.3]}},
        {"road": None, "drive": "constant-speed:100", "duration_s": 0.2, "control": "fixed-duty:0.4"},
    )
    run_sweep(s, tmp_path / "d", serial=True, progress=False)
    df = load_sweep(tmp_path / "d")
    assert "body_acceleration_rms" not in df.columns  # no car on a dynamometer
    from regensus.harvesting import FixedDuty

    for _, row in df.iterrows():
        el = electrical_parameters("li2019_rig", {"C_in": 47e-6, "K_e": row["K_e"]})
        r = simulate_averaged(None, el, parse_drive("constant-speed:100"), FixedDuty(0.4), 0.2, lead=0.016)
        assert row["power_out_w"] == r.summary()["power_out_w"]  # oracle: the API, tolerance 0
        assert row["check_error"] == ""


@pytest.mark.parametrize(
    ("parameters", "harvester", "kind", "match"),
    [
        ({"K_ee": {"values": [0.3]}}, {}, SettingsError, r"unknown design parameter 'K_ee' \(did you mean K_e\?\)"),
        ({"c_e": {"values": [900.0]}}, {}, SettingsError, "does not enter the harvesting chain"),
        ({"K_e": {"values": [0.3, 500.0]}}, {}, ParameterError, "K_e"),
        ({"c_ref": {"values": [1e9]}}, {}, SettingsError, "reference damping"),
        ({"duty": {"values": [0.3]}}, {}, SettingsError, "fixed-duty"),
        ({"K_e": {"values": [0.3]}}, {"fidelity": "switched"}, SettingsError, "switched' is refused: .* too slow"),
        (
            {"c_gnd": {"values": [900.0]}},
            {"control": "skyhook:2500"},
            SettingsError,
            "'c_gnd' is a gain of the groundhook, hybrid law, but .* skyhook law, which takes c_sky",
        ),
        (
            {"c_sky": {"values": [900.0]}},
            {},
            SettingsError,
            "'c_sky' is a gain of the skyhook, hybrid law, but .* not a semi-active law",
        ),
        ({"c_max": {"values": [-1.0]}}, {"control": "add:3000"}, SettingsError, "add c_max must be in"),
        ({"c_sky": {"values": [900.0]}, "c_gnd": {"values": [500.0]}}, {"control": "hybrid:1:1"}, None, None),
        ({"m_s": {"values": [70.0]}}, {"drive": "constant-speed:100"}, SettingsError, "either road .* or drive"),
        ({"p": {"values": [4.0]}}, {}, None, None),  # an integer parameter in a grid is fine
    ],
)
def test_refusals(tmp_path, parameters, harvester, kind, match):
    s = spec(parameters, {**harvester, "duration_s": 0.5})
    if kind is None:
        s.validate_all()
        return
    with pytest.raises(kind, match=match):
        s.validate_all()


def test_integer_parameter_refused_in_a_sample_and_preset_without_chain():
    s = SweepSpec.parse(
        {
            "preset": "li2019_rig",
            "analysis": "harvester",
            "design": {"method": "lhs", "n_samples": 4, "parameters": {"p": {"min": 2, "max": 6}}},
        }
    )
    with pytest.raises(SettingsError, match="'p' is an integer"):
        s.validate_all()
    s = SweepSpec.parse(
        {"preset": "li2019_car", "analysis": "harvester", "design": {"parameters": {"c_ref": {"values": [1.0]}}}}
    )
    with pytest.raises(SettingsError, match="needs a preset with an electrical chain"):
        s.validate_all()


def test_cli_json_keys_and_one_line_refusal(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("error", PlausibilityWarning)  # the example's designs all pass their checks
        d = run_json("sweep", str(ROOT / "examples" / "sweep_harvester.toml"), "-o", str(tmp_path / "x"), "--no-report")
    keys = {
        "n_designs",
        "n_chunks",
        "chunks_computed",
        "designs_failed",
        "parameters",
        "outputs",
        "dataset",
        "warnings",
    }
    assert keys <= set(d)
    assert d["designs_failed"] == 0 and d["n_designs"] == 12 and d["warnings"] == []
    assert d["parameters"] == ["c_ref", "lead", "L_f"]
    assert {"power_in_w", "power_out_w", "efficiency_dcdc", "energy_relative_residual", "check_error"} <= set(
        d["outputs"]
    )
    bad = tmp_path / "bad.toml"
    bad.write_text(
        'preset = "li2019_rig"\nanalysis = "harvester"\n[design.parameters]\nK_ee = { values = [0.3] }\n',
        encoding="utf-8",
    )
    line = run_error("sweep", str(bad), "-o", str(tmp_path / "y"), "--serial")
    assert line.startswith("error: unknown design parameter 'K_ee' (did you mean K_e?)")


def test_law_gains_sweep_equals_the_api(tmp_path):
    # control = "skyhook:2500" with c_sky as the design variable: each row is the averaged chain API's run of
    # the skyhook law with that gain (oracle: the API, tolerance 0 — the sweep adds no arithmetic)
    from regensus.harvesting.references import law_control
    from regensus.mechanics.control_laws import DampingLaw

    s = spec({"c_sky": {"values": [1500.0, 3000.0]}}, {"control": "skyhook:2500", "duration_s": 12.0})
    run_sweep(s, tmp_path / "l", serial=True, progress=False)
    df = load_sweep(tmp_path / "l")
    car = QuarterCar.from_preset("li2019_rig")
    el = electrical_parameters("li2019_rig", {"C_in": 47e-6})
    for _, row in df.iterrows():
        ctl = law_control(DampingLaw("skyhook", (row["c_sky"],)))
        r = simulate_averaged(car, el, parse_road(ROAD), ctl, 12.0)
        assert row["check_error"] == ""
        assert row["power_in_w"] == r.summary()["power_in_w"]  # oracle: the API, tolerance 0
    assert df["power_in_w"].nunique() == 2  # the gain reached the law


def test_add_gain_sweep_sets_its_c_max(tmp_path):
    # add:G's gain is its c_max: sweeping c_max of control = "add:3000" runs add:2000 and add:4000 (a hostile pass
    # found it refused: "add:2000 sets the law's c_max itself, but c_max = 3000 was given"); oracle: the API
    from regensus.harvesting.references import law_control
    from regensus.mechanics.control_laws import parse_law

    s = spec({"c_max": {"values": [2000.0, 4000.0]}}, {"control": "add:3000", "duration_s": 12.0})
    run_sweep(s, tmp_path / "a", serial=True, progress=False)
    df = load_sweep(tmp_path / "a")
    car = QuarterCar.from_preset("li2019_rig")
    el = electrical_parameters("li2019_rig", {"C_in": 47e-6})
    from regensus.errors import ResultCheckError

    assert sorted(df["c_max"]) == [2000.0, 4000.0]  # both designs ran (none refused)
    for _, row in df.iterrows():
        r = simulate_averaged(car, el, parse_road(ROAD), law_control(parse_law(f"add:{row['c_max']:g}")), 12.0)
        try:
            assert row["power_in_w"] == r.summary()["power_in_w"]
        except ResultCheckError as e:  # a switching law may not settle in 12 s: the row carries the API's message
            assert row["check_error"] == str(e)
