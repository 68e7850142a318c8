"""Many-design random-road statistics of the half and full car, and vehicle presets in `regensus sweep`."""

from __future__ import annotations

import numpy as np
import pytest
from tests.cli_helpers import run_error, run_json

from regensus.analysis.vehicle import vehicle_random_road_statistics
from regensus.analysis.vehicle_spectral import (
    DEFAULT_N_POINTS,
    corner_metric,
    vehicle_metrics,
    vehicle_spectral_statistics,
)
from regensus.design.sweep import SweepSpec, load_sweep, run_sweep
from regensus.errors import ParameterError, SettingsError
from regensus.mechanics.vehicle import Vehicle

BASE = Vehicle.from_preset("generic_sedan_emd")
RNG = np.random.default_rng(7)
N = 3
DESIGNS = {
    "c_e_f": RNG.uniform(900.0, 3500.0, N),
    "c_e_r": RNG.uniform(900.0, 3500.0, N),
    "k_s_r": RNG.uniform(18e3, 30e3, N),
    "lead_f": RNG.uniform(0.01, 0.03, N),  # a derived inertance b_f
    "w_r": RNG.uniform(1.45, 1.65, N),  # unequal track widths: the four-column road factor
    "k_arb_f": RNG.uniform(0.0, 4e4, N),
}
TOTALS = ("body_acceleration_rms", "pitch_acceleration_rms", "body_acceleration_wk_rms", "power_motor_w")
TOTALS += ("power_absorbed_w", "power_damper_w", "power_tire_w", "power_load_w", "tire_load_rms")
TOTALS += ("suspension_stroke_rms", "tire_deflection_rms")


def oracle(i: int, model: str, tracks: str, n_points: int, seat=(0.4, 0.3), base=BASE, designs=DESIGNS):
    v = Vehicle(base.params.with_overrides({k: float(a[i]) for k, a in designs.items()}), model)
    return vehicle_random_road_statistics(v, "C", 20.0, tracks, n_points=n_points, seat_position_m=seat)


@pytest.mark.parametrize("model", ["full", "half"])
@pytest.mark.parametrize("tracks", ["isotropic", "identical", "independent"])
def test_kernel_matches_state_space_path(model, tracks):
    seat = (0.4, 0.3) if model == "full" else (0.4, 0.0)  # the half car has no roll: y = 0 (a y is refused)
    got = vehicle_spectral_statistics(DESIGNS, BASE, "C", 20.0, tracks, model, n_points=401, seat_position_m=seat)
    for i in range(N):
        ref = oracle(i, model, tracks, 401, seat=seat)
        d = ref.to_dict()
        # oracle: vehicle_random_road_statistics' own 14x14 (8x8) state-space solves and einsum cross-spectra,
        # same grid: only rounding differs, tolerance 1e-10 relative
        for k in TOTALS:
            assert got[k][i] == pytest.approx(d[k], rel=1e-10), k
        if model == "full":  # identical tracks: no roll input; the oracle's rounding leaves ~1e-9 rad/s²
            assert got["roll_acceleration_rms"][i] == pytest.approx(d["roll_acceleration_rms"], rel=1e-10, abs=1e-8)
        for c, cd in ref.corners.items():
            for k in ("power_damper", "power_motor", "power_tire", "power_load", "power_absorbed"):
                assert got[corner_metric(k, c)][i] == pytest.approx(cd[f"{k}_w"], rel=1e-10, abs=1e-12), (k, c)
            for k in ("suspension_stroke_rms", "tire_deflection_rms", "tire_load_rms"):
                assert got[corner_metric(k, c)][i] == pytest.approx(cd[k], rel=1e-10), (k, c)
    assert set(got) == set(vehicle_metrics(model))


def test_default_grid_accuracy():
    designs = {"c_e_f": np.array([900.0, 2500.0]), "c_e_r": np.array([1000.0, 3000.0])}
    got = vehicle_spectral_statistics(designs, BASE, "C", 20.0, "isotropic")
    for i in range(2):
        ref = oracle(i, "full", "isotropic", 4001, seat=(0.0, 0.0), designs=designs).to_dict()
        for k in TOTALS:  # oracle: the state-space path at 4001 points; stated tolerance of the default grid 1e-4
            assert got[k][i] == pytest.approx(ref[k], rel=1e-4), k


def test_low_damping_is_integrated_on_a_refined_grid():
    light = {"c_e_f": np.array([150.0, 1800.0]), "c_e_r": np.array([150.0, 1800.0])}
    got = vehicle_spectral_statistics(light, BASE, "C", 20.0)  # 201 points do not resolve design 0's modes
    ref = oracle(0, "full", "isotropic", 8001, seat=(0.0, 0.0), designs={k: v[:1] for k, v in light.items()})
    ref = ref.to_dict()
    # oracle: state-space path at 8001 points; design 0 is computed again on its own refined grid (≤ 1e-4)
    assert got["power_motor_w"][0] == pytest.approx(ref["power_motor_w"], rel=1e-4)
    assert got["body_acceleration_rms"][0] == pytest.approx(ref["body_acceleration_rms"], rel=1e-4)
    with pytest.raises(ParameterError, match="mode .* is undamped"):  # an infinite variance is refused, exit 2
        vehicle_spectral_statistics({"c_e_f": [0.0], "c_e_r": [0.0]}, BASE, "C", 20.0)


def test_refusals():
    with pytest.raises(ParameterError, match="unknown vehicle parameter 'c_e'"):
        vehicle_spectral_statistics({"c_e": [1000.0]}, BASE, "C", 20.0)
    with pytest.raises(ParameterError, match="c_e_f"):
        vehicle_spectral_statistics({"c_e_f": [-1.0]}, BASE, "C", 20.0)
    with pytest.raises(SettingsError, match="one length"):
        vehicle_spectral_statistics({"c_e_f": [1e3, 2e3], "c_e_r": [1e3]}, BASE, "C", 20.0)
    with pytest.raises(SettingsError, match="tracks"):
        vehicle_spectral_statistics({"c_e_f": [1e3]}, BASE, "C", 20.0, tracks="both")


SWEEP = """
preset = "generic_sedan_emd"
analysis = "random_road"
chunk_size = 4
[design]
method = "grid"
[design.parameters]
c_e_f = {{ min = 1000.0, max = 3000.0, n = 3 }}
k_s_r = {{ values = [20000.0, 24000.0] }}
[random_road]
road_class = "C"
speed_m_s = 20.0
tracks = "{tracks}"
model = "{model}"
outputs = ["power_motor_w", "body_acceleration_wk_rms", "{corner_out}"]
"""


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_sweep_end_to_end_and_resume(tmp_path):
    f = write(tmp_path, SWEEP.format(tracks="independent", model="full", corner_out="power_motor_rl_w"))
    out = tmp_path / "out"
    d = run_json("sweep", str(f), "--output", str(out), "--serial", "--json")
    assert d["n_designs"] == 6 and d["n_chunks"] == 2 and d["chunks_computed"] == 2
    df = load_sweep(out).sort_values("design")
    i = 4  # design 4: c_e_f level 2 (3000), k_s_r level 0 (20000): row-major grid
    ref = oracle(0, "full", "independent", 201, seat=(0.0, 0.0), designs={"c_e_f": [3000.0], "k_s_r": [20000.0]})
    row = df.iloc[i]
    assert (row["c_e_f"], row["k_s_r"]) == (3000.0, 20000.0)
    # oracle: the state-space path at the sweep's default grid (same points): 1e-10
    assert row["power_motor_w"] == pytest.approx(ref.power_motor_w, rel=1e-10)
    assert row["power_motor_rl_w"] == pytest.approx(ref.corners["rl"]["power_motor_w"], rel=1e-10)
    assert row["body_acceleration_wk_rms"] == pytest.approx(ref.body_acceleration_wk_rms, rel=1e-10)
    for p in sorted((out / "data").glob("*.parquet"))[1:]:
        p.unlink()
    spec = SweepSpec.from_toml(f)
    run = run_sweep(spec, out, serial=True, progress=False)
    assert (run.chunks_computed, run.chunks_skipped) == (1, 1)
    again = load_sweep(out).sort_values("design")
    assert np.array_equal(again["power_motor_w"].to_numpy(), df["power_motor_w"].to_numpy())  # bit for bit


def test_half_car_sweep(tmp_path):
    f = write(tmp_path, SWEEP.format(tracks="isotropic", model="half", corner_out="tire_load_rms_r"))
    run = run_sweep(SweepSpec.from_toml(f), tmp_path / "h", serial=True, progress=False)
    assert run.n_designs == 6
    df = load_sweep(tmp_path / "h").sort_values("design")
    ref = oracle(0, "half", "isotropic", 201, seat=(0.0, 0.0), designs={"c_e_f": [1000.0], "k_s_r": [20000.0]})
    # oracle: the state-space path of the half car at the same grid: 1e-10
    assert df.iloc[0]["tire_load_rms_r"] == pytest.approx(ref.corners["r"]["tire_load_rms"], rel=1e-10)


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (('analysis = "random_road"', 'analysis = "harmonic"'), "not yet for vehicle presets: use random_road or"),
        (("c_e_f = {", "c_e = {"), "quarter-car name"),
        (("c_e_f = {", "c_e_x = {"), "unknown vehicle parameter"),
        (("min = 1000.0", "min = -5.0"), "c_e_f"),
        (('"power_motor_w", ', '"power_motor_w", "roll_acceleration_rms", '), None),
    ],
)
def test_sweep_refusals(tmp_path, edit, match):
    text = SWEEP.format(tracks="isotropic", model="half", corner_out="power_motor_f_w").replace(*edit)
    f = write(tmp_path, text)
    line = run_error("sweep", str(f), "--output", str(tmp_path / "o"), "--serial")
    assert line.startswith("error: ")
    if match is None:  # the half car has no roll
        assert "roll_acceleration_rms" in line
    else:
        assert match in line


def test_quarter_car_preset_refuses_vehicle_keys(tmp_path):
    text = SWEEP.format(tracks="isotropic", model="full", corner_out="power_motor_fl_w")
    f = write(tmp_path, text.replace('preset = "generic_sedan_emd"', 'preset = "wang_hybrid"'))
    line = run_error("sweep", str(f), "--output", str(tmp_path / "o"), "--serial")
    assert "for vehicle presets" in line or "vehicle parameter" in line
    plain = 'preset = "wang_hybrid"\nanalysis = "random_road"\n[design.parameters]\nc_e_f = { values = [1.0] }\n'
    line = run_error("sweep", str(write(tmp_path, plain, "q.toml")), "--output", str(tmp_path / "q"), "--serial")
    assert "is a vehicle parameter, but preset 'wang_hybrid' is a quarter car" in line


def test_quarter_car_hash_unchanged():
    # the vehicle keys are left out of a quarter-car sweep's hashed settings (datasets on disk stay resumable)
    spec = SweepSpec.parse(
        {"preset": "wang_hybrid", "analysis": "random_road", "design": {"parameters": {"c_e": {"values": [1.0]}}}}
    )
    assert spec.relevant()["random_road"] == {
        "road_class": "C",
        "speed_m_s": 16.667,
        "n_points": 1001,
        "outputs": ["body_acceleration_rms", "tire_load_rms", "power_motor_w", "efficiency"],
    }
    assert DEFAULT_N_POINTS == 201


def test_example_file_parses():
    spec = SweepSpec.from_toml("examples/sweep_vehicle.toml")
    spec.validate_all()
    assert spec.is_vehicle and spec.n_designs == 41 * 41


def test_vehicle_time_domain_sweep_is_the_simulate_vehicle_run(tmp_path):
    # oracle: a sweep column is the API run of that design (simulate_vehicle's own summary, exact: the sweep is a
    # thin layer); the ledger closes in every design (theory §9.3, bound 1e-6)
    from regensus.mechanics.vehicle_time import simulate_vehicle
    from regensus.roads.two_track import TwoTrackISORoad

    text = (
        'preset = "generic_sedan_emd"\nanalysis = "time_domain"\n[design]\nmethod = "grid"\n[design.parameters]\n'
        "c_e_f = { values = [1200.0, 2400.0] }\n[time_domain]\n"
        'road = "iso:C:20:3"\nduration_s = 4.0\nsample_rate_hz = 400.0\ntracks = "independent"\nmodel = "half"\n'
    )
    run_sweep(SweepSpec.from_toml(write(tmp_path, text, "td.toml")), tmp_path / "td", serial=True, progress=False)
    df = load_sweep(tmp_path / "td").sort_values("design")
    v = Vehicle.from_preset("generic_sedan_emd", model="half", c_e_f=2400.0)
    s = simulate_vehicle(v, TwoTrackISORoad("C", 20.0, "independent", seed=3), 4.0, 400.0).summary()
    row = df.iloc[1]
    assert row["power_motor_mean_w"] == s["power_motor_mean_w"]
    assert row["tire_load_rms_r"] == s["corners"]["r"]["tire_load_rms"]
    assert (df["energy_relative_residual"] < 1e-6).all()
    assert "roll_acceleration_rms" not in df.columns  # the half car


def test_time_domain_vehicle_keys_refused_on_a_quarter_car_and_hash_unchanged(tmp_path):
    spec = SweepSpec.parse(
        {"preset": "wang_hybrid", "analysis": "time_domain", "design": {"parameters": {"c_e": {"values": [1.0]}}}}
    )
    # the quarter car's hashed time-domain settings are those of the earlier releases (resumable datasets)
    assert spec.relevant()["time_domain"] == {
        "road": "iso:C:16.667:1",
        "duration_s": 5.0,
        "sample_rate_hz": 500.0,
        "tire_damping_frequency_hz": None,
    }
    text = (
        'preset = "wang_hybrid"\nanalysis = "time_domain"\n[design.parameters]\nc_e = { values = [1.0] }\n'
        '[time_domain]\ntracks = "identical"\n'
    )
    line = run_error("sweep", str(write(tmp_path, text, "q.toml")), "--output", str(tmp_path / "q"), "--serial")
    assert "time_domain.tracks is for vehicle presets" in line
