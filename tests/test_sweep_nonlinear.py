"""Time-domain sweeps over the nonlinear damper's elements (theory §10.2): F_c, c_s_comp/c_s_reb and the other
numeric fields as design variables, each design run by simulate_nonlinear; refused by the linear analyses.

Oracles: the public API called directly on each design (simulate_nonlinear for a nonlinear damper, simulate
for a linear one), bit for bit; the trapezoidal integral of the sampled friction power against the ledger's;
the exact linear stepping for the nonlinear integrator at a symmetric pair; the spec hashes written by
regensus 0bc3d2b for linear sweeps (resume).
"""

import json
from pathlib import Path

import numpy as np
import pytest

from cli_helpers import run_error, run_json
from regensus.design.sweep import SweepSpec, chunk_path, load_sweep, run_sweep
from regensus.design.sweep.spec import NONLINEAR_TIME_DOMAIN_OUTPUTS, TIME_DOMAIN_OUTPUTS
from regensus.design.variables import NONLINEAR_PARAMETERS, check_parameter_name
from regensus.errors import ParameterError, SettingsError
from regensus.mechanics.nonlinear import simulate_nonlinear
from regensus.mechanics.quarter_car import QuarterCar
from regensus.mechanics.time_domain import simulate
from regensus.parameters.presets import parameters
from regensus.roads import parse_road

ROAD = "iso:C:20:1"
TD = {"road": ROAD, "duration_s": 1.0, "sample_rate_hz": 500.0}


def _spec(preset: str, design: dict, analysis: str = "time_domain", **kw) -> SweepSpec:
    d = {"preset": preset, "analysis": analysis, "design": {"parameters": design}, "time_domain": TD, **kw}
    return SweepSpec.parse(d)


def _row_of(r) -> dict:
    """The sweep's columns of one run, computed here from the result's public API."""
    nl = hasattr(r, "mean_power_friction_w")
    return {
        "body_acceleration_rms": r.rms("body_acceleration"),
        "tire_deflection_rms": r.rms("tire_deflection"),
        "suspension_stroke_rms": r.rms("suspension_stroke"),
        "tire_load_rms": r.rms("tire_load"),
        "power_motor_mean_w": r.mean_power_motor_w,
        "energy_relative_residual": r.energy.relative_residual,
        "power_friction_mean_w": r.mean_power_friction_w if nl else 0.0,
        "stop_contacts": float(r.stop_contacts) if nl else 0.0,
    }


def _toml(path: Path, analysis: str, design: str, extra: str = "") -> Path:
    path.write_text(
        f'preset = "li2019_car"\nanalysis = "{analysis}"\n{extra}[design.parameters]\n{design}\n'
        f'[time_domain]\nroad = "{ROAD}"\nduration_s = 2.0\n'
    )
    return path


def test_nonlinear_design_variables_are_the_numeric_fields():
    # oracle: the parameters' own table of the nonlinear damper (LINEAR_DEFAULTS, SHAPE_DEFAULTS) minus its
    # two options, which are words or paths
    from regensus.parameters.suspension import LINEAR_DEFAULTS, SHAPE_DEFAULTS

    want = set(LINEAR_DEFAULTS) | set(SHAPE_DEFAULTS)
    assert set(NONLINEAR_PARAMETERS) == want - {"transmission", "damper_map"}
    assert check_parameter_name("F_c", nonlinear=True) == "F_c"
    with pytest.raises(ParameterError, match="nonlinear damper element, and this study is linear"):
        check_parameter_name("F_c")
    with pytest.raises(ParameterError, match="is an option, not a number"):
        check_parameter_name("transmission", nonlinear=True)


def test_friction_sweep_rows_equal_simulate_nonlinear(tmp_path):
    spec = _spec("li2019_car", {"F_c": {"values": [5.0, 20.0, 60.0]}})
    assert spec.columns == ["design", "F_c", *TIME_DOMAIN_OUTPUTS, *NONLINEAR_TIME_DOMAIN_OUTPUTS]
    run_sweep(spec, tmp_path / "s", serial=True)
    df = load_sweep(tmp_path / "s")
    road = parse_road(ROAD)
    base = parameters("li2019_car")
    for _, row in df.iterrows():
        r = simulate_nonlinear(QuarterCar(base.with_overrides({"F_c": row.F_c})), road, 1.0, 500.0)
        for k, v in _row_of(r).items():
            assert row[k] == v, k  # oracle: the API called directly on the design, bit for bit
        # oracle: the trapezoidal rule over the 500 Hz samples of F_friction·ṡ against the ledger's integral
        # over the integrator's steps (measured 5e-7 to 5e-5 apart)
        trap = np.trapezoid(r["power_friction_w"], r.time_s) / 1.0
        assert row.power_friction_mean_w == pytest.approx(trap, rel=1e-3)
        assert row.energy_relative_residual < 1e-6  # the ledger closes (theory §10.2 bound)
    assert df.power_friction_mean_w.is_monotonic_increasing  # more Coulomb friction, more friction loss
    assert (df.stop_contacts == 0).all()  # no stroke_max: no stops


def test_asymmetric_damper_pair_sweep(tmp_path):
    # li2019_car_passive: c_s = 1500 N·s/m; the pair (1500, 1500) is the linear damper
    spec = _spec(
        "li2019_car_passive", {"c_s_comp": {"values": [1500.0, 2500.0]}, "c_s_reb": {"values": [1500.0, 800.0]}}
    )
    run_sweep(spec, tmp_path / "s", serial=True)
    df = load_sweep(tmp_path / "s")
    assert len(df) == 4
    road = parse_road(ROAD)
    base = parameters("li2019_car_passive")
    for _, row in df.iterrows():
        car = QuarterCar(base.with_overrides({"c_s_comp": row.c_s_comp, "c_s_reb": row.c_s_reb}))
        run = simulate if car.params.damper_is_linear else simulate_nonlinear
        assert car.params.damper_is_linear == (row.c_s_comp == row.c_s_reb == 1500.0)
        r = run(car, road, 1.0, 500.0)
        for k, v in _row_of(r).items():
            assert row[k] == v, k  # oracle: the API on the design (simulate for the linear pair), bit for bit
    lin = df[(df.c_s_comp == 1500.0) & (df.c_s_reb == 1500.0)].iloc[0]
    # oracle: the nonlinear integrator at a pair a hair off symmetric against the exact linear stepping
    # (measured 8e-10 apart; its error control is rtol 1e-8-ish)
    near = QuarterCar(base.with_overrides({"c_s_comp": 1500.0, "c_s_reb": 1500.0 + 1e-9}))
    r = simulate_nonlinear(near, road, 1.0, 500.0)
    assert r.rms("body_acceleration") == pytest.approx(lin.body_acceleration_rms, rel=1e-7)
    assert r.rms("tire_load") == pytest.approx(lin.tire_load_rms, rel=1e-7)
    assert lin.power_friction_mean_w == 0.0 and lin.stop_contacts == 0.0  # a linear design: none of either


def test_cli_reproducer_and_linear_refusals(tmp_path):
    x = _toml(tmp_path / "x.toml", "time_domain", "F_c = { values = [0.0, 20.0] }")
    out = run_json("sweep", str(x), "--output", str(tmp_path / "o"), "--serial")
    assert out["n_designs"] == 2 and out["outputs"][-2:] == list(NONLINEAR_TIME_DOMAIN_OUTPUTS)
    df = load_sweep(tmp_path / "o")
    assert df.power_friction_mean_w.iloc[0] == 0.0 < df.power_friction_mean_w.iloc[1]  # F_c = 0: no friction
    for analysis in ("harmonic", "random_road"):
        y = _toml(tmp_path / f"{analysis}.toml", analysis, "F_c = { values = [0.0, 20.0] }")
        line = run_error("sweep", str(y), "--output", str(tmp_path / analysis), "--serial")
        assert line == (
            f"error: design parameter 'F_c' is a nonlinear damper element: a {analysis} sweep is linear; sweep it "
            'with analysis = "time_domain"'
        )
        z = _toml(tmp_path / f"{analysis}_set.toml", analysis, "c_s = { values = [0.0, 500.0] }")
        line = run_error("sweep", str(z), "--set", "F_c=20", "--output", str(tmp_path / f"{analysis}2"), "--serial")
        assert f"a {analysis} sweep is linear, but set gives F_c" in line
    with pytest.raises(SettingsError, match="k_stop' is a nonlinear damper element"):  # a shaping field too
        _spec("li2019_car", {"k_stop": {"values": [1e5, 1e6]}}, "harmonic").validate_all()
    w = _toml(tmp_path / "w.toml", "time_domain", "transmission = { values = [0.0, 1.0] }")
    assert "'transmission' is an option, not a number" in run_error("sweep", str(w), "--output", str(tmp_path / "w"))


def test_scenario_study_refuses_a_nonlinear_damper(tmp_path):
    sc = tmp_path / "sc.toml"
    sc.write_text('[[suspensions]]\nlabel = "EMD friction"\npreset = "li2019_car"\nset = { F_c = 20.0 }\n')
    line = run_error("run", str(sc), "--output", str(tmp_path / "run"))
    assert line.startswith("error: suspension 'EMD friction': the study's analyses (modes, frequency response,")
    assert "F_c set a nonlinear damper" in line


def test_nonlinear_sweep_resumes(tmp_path):
    spec = _spec("li2019_car", {"F_c": {"values": [5.0, 20.0, 60.0]}}, chunk_size=1)
    first = run_sweep(spec, tmp_path / "s", serial=True)
    assert (first.n_chunks, first.chunks_computed) == (3, 3)
    before = load_sweep(tmp_path / "s")
    again = run_sweep(_spec("li2019_car", {"F_c": {"values": [5.0, 20.0, 60.0]}}, chunk_size=1), tmp_path / "s")
    assert (again.chunks_computed, again.chunks_skipped) == (0, 3)  # every chunk on disk and verified
    chunk_path(tmp_path / "s", 1).unlink()
    third = run_sweep(spec, tmp_path / "s", serial=True)
    assert (third.chunks_computed, third.chunks_skipped) == (1, 2)
    assert load_sweep(tmp_path / "s").equals(before)  # oracle: the first run, bit for bit
    m = json.loads((tmp_path / "s" / "manifest.json").read_text())
    assert m["outputs"] == [*TIME_DOMAIN_OUTPUTS, *NONLINEAR_TIME_DOMAIN_OUTPUTS] and m["complete"]


def test_linear_sweep_hashes_unchanged():
    # oracle: the spec hashes regensus 0bc3d2b wrote for these linear sweeps (so their datasets resume): the
    # nonlinear damper's fields at their defaults and the nonlinear columns stay out of the hash
    design = {"c_s": {"values": [500.0, 1500.0]}}
    td = SweepSpec.parse(
        {
            "preset": "li2019_car",
            "analysis": "time_domain",
            "design": {"parameters": design},
            "time_domain": {"road": ROAD, "duration_s": 2.0},
        }
    )
    harm = SweepSpec.parse({"preset": "li2019_car", "design": {"parameters": design}})
    assert td.spec_hash == "39c0cb78fb6419e37aa5651157cd3c047167f02ffe4f75fdd6f36b15fb26c9be"
    assert harm.spec_hash == "d0be23349c6471e76c182fd53b53c09ca7feef82f64a17b8eee1d4d5c712fba2"
    rel = td.relevant()
    assert "nonlinear_outputs" not in rel and not set(NONLINEAR_PARAMETERS) & set(rel["resolved_parameters"])
    assert td.outputs() == list(TIME_DOMAIN_OUTPUTS)
    nl = _spec("li2019_car", {"F_c": {"values": [0.0, 20.0]}})
    assert nl.relevant()["nonlinear_outputs"] == list(NONLINEAR_TIME_DOMAIN_OUTPUTS)


@pytest.mark.filterwarnings("ignore::regensus.errors.PlausibilityWarning")  # c_stop alone; the tire lifts at 4 mm
def test_travel_stop_sweep_counts_contacts(tmp_path):
    spec = _spec("li2019_car_passive", {"stroke_max": {"values": [0.004, 0.1]}}, set={"c_stop": 500.0})
    run_sweep(spec, tmp_path / "s", serial=True)
    df = load_sweep(tmp_path / "s")
    road = parse_road(ROAD)
    base = parameters("li2019_car_passive", {"c_stop": 500.0})
    for _, row in df.iterrows():
        r = simulate_nonlinear(QuarterCar(base.with_overrides({"stroke_max": row.stroke_max})), road, 1.0, 500.0)
        for k, v in _row_of(r).items():
            assert row[k] == v, k  # oracle: the API called directly on the design, bit for bit
    # 4 mm is about half the stroke's rms on this road, so the stops are hit; 0.1 m is far beyond its peak
    # (stroke rms ~7.4 mm), so never: the contact count is a location of events, checked here by its extremes
    assert df.stop_contacts.iloc[0] > 0 and df.stop_contacts.iloc[1] == 0
