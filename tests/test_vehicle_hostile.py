"""A hostile new user on the whole-car features: one test per defect fixed (with its reproducer), and the
two-track CSV profiles (``regensus simulate --preset <vehicle> --road csv:PATH:SPEED`` with 3 columns)."""

import math

import numpy as np
import pytest

from cli_helpers import run_error, run_json
from regensus.errors import InputFileError
from regensus.mechanics.vehicle import Vehicle
from regensus.mechanics.vehicle_time import simulate_vehicle_samples
from regensus.roads.two_track import TwoTrackProfile

HUMP_START_M, HUMP_LENGTH_M, HUMP_HEIGHT_M = 10.0, 3.7, 0.075


def hump(d: np.ndarray) -> np.ndarray:
    """A cosine speed hump [m] on a level road."""
    on = (d >= HUMP_START_M) & (d <= HUMP_START_M + HUMP_LENGTH_M)
    return np.where(on, 0.5 * HUMP_HEIGHT_M * (1 - np.cos(2 * np.pi * (d - HUMP_START_M) / HUMP_LENGTH_M)), 0.0)


def write_profile(path, left, right=None) -> str:
    d = np.arange(801) * 0.05
    cols = [d, left(d)] if right is None else [d, left(d), right(d)]
    np.savetxt(path, np.column_stack(cols), delimiter=",", header="distance_m,left_m,right_m", comments="")
    return str(path)


def zero(d):
    return np.zeros_like(d)


# ----------------------------------------------------------------------------- vehicle options on quarter cars
# reproducers: `regensus simulate -p li2019_car --model bogus` and `--tracks diag` ran and exited 0, the
# option silently ignored; `regensus random ... -p li2019_car --seat 0.5,0.3` likewise
@pytest.mark.parametrize(
    "args, flag",
    [
        (["simulate", "-p", "li2019_car", "-t", "0.1", "--model", "half"], "--model"),
        (["simulate", "-p", "li2019_car", "-t", "0.1", "--tracks", "diag"], "--tracks"),
        (["modes", "-p", "li2019_car", "--model", "half"], "--model"),
        (["random", "-c", "C", "-u", "20", "-p", "li2019_car", "--model", "bogus"], "--model"),
        (["random", "-c", "C", "-u", "20", "-p", "li2019_car", "--tracks", "identical"], "--tracks"),
        (["random", "-c", "C", "-u", "20", "-p", "li2019_car", "--seat", "0.5,0.3"], "--seat"),
    ],
)
def test_vehicle_options_refused_on_quarter_car(args, flag):
    line = run_error(*args)
    assert flag in line and "vehicle presets" in line and "li2019_car" in line, line


def test_vehicle_options_left_out_pass_on_quarter_car():
    # an option left out is not "given": a quarter-car run works and has no 'model' key; typed, even at its
    # default, it is refused (tests/test_hostile3_review.py: a run refuses an option it does not read)
    out = run_json("modes", "-p", "li2019_car")
    assert "model" not in out


# ----------------------------------------------------------------------------- plausibility of vehicle random
# reproducer: `regensus random -c C -u 20 -p generic_sedan_emd --set c_e_f=0 ... c_t_r=0` (no damping at all)
# reported a 3σ tire load of ~9e4 N on a 3.4 kN static corner load without a warning (the quarter car warns)
def test_vehicle_random_warns_when_tire_leaves_road():
    # nearly undamped (c_e = 5 N·s/m per corner, ζ ≈ 7e-4: resolved by the refined grid); fully undamped is refused
    light = [f"--set={n}_{a}={5 if n == 'c_e' else 0}" for n in ("c_e", "c_s", "c_t") for a in "fr"]
    out = run_json("random", "-c", "C", "-u", "20", "-p", "generic_sedan_emd", *light)
    worst = max(out["corners"].values(), key=lambda c: c["tire_load_rms"])
    # oracle: the check's own criterion, 3σ of the dynamic tire load against the static load (m_s l/(2L) + m_u) g
    assert 3 * worst["tire_load_rms"] > 10 * 3395.0
    assert any("tire leaves the road" in w for w in out["warnings"]), out["warnings"]
    assert any("suspension stroke" in w for w in out["warnings"]), out["warnings"]
    # the preset itself on the same road keeps its tires on the road: no warning (the check can pass)
    assert run_json("random", "-c", "C", "-u", "20", "-p", "generic_sedan_emd")["warnings"] == []


# ----------------------------------------------------------------------------- seat off the body
# reproducer: `regensus random -c C -u 20 -p generic_sedan_emd --seat 50,0` said "amplitudes and heights are in
# metres (8 mm = 0.008); no road input reaches 5.4 m" (the road-amplitude hint, wrong for a seat)
@pytest.mark.parametrize("seat, axis", [("50,0", "x"), ("0,-50", "y")])
def test_seat_off_body_message(seat, axis):
    line = run_error("random", "-c", "C", "-u", "20", "-p", "generic_sedan_emd", "--seat", seat)
    assert f"seat {axis}" in line and "off the body" in line and "road input" not in line, line


# ----------------------------------------------------------------------------- two-track CSV profiles
# reproducer: `regensus simulate --preset generic_sedan_emd --road csv:examples/speed_hump_profile.csv:5` was
# refused ("must have exactly 2 columns")
def test_simulate_three_column_csv_runs():
    out = run_json("simulate", "-p", "generic_sedan_emd", "-r", "csv:examples/speed_hump_profile.csv:5", "-t", "7")
    assert out["road"].startswith("two-track profile")
    assert abs(out["energy_relative_residual"]) < 1e-9  # oracle: energy conservation (ledger closes), 1e-9


def test_two_track_profile_corners_delay_and_columns(tmp_path):
    road = TwoTrackProfile.from_csv(write_profile(tmp_path / "p.csv", hump, zero), 5.0)
    t = np.arange(0, 7.0, 0.01)
    c = road.sample_corners(t, 2.7 / 5.0)  # fl, fr, rl, rr
    d = 5.0 * t
    # oracle: the closed-form hump under each wheel, rear 2.7 m behind (np.interp of 0.05 m samples: 1e-3 of H)
    assert np.max(np.abs(c[:, 0] - hump(d))) < 1e-3 * HUMP_HEIGHT_M
    assert np.max(np.abs(c[:, 2] - hump(d - 2.7))) < 1e-3 * HUMP_HEIGHT_M
    assert np.all(c[:, [1, 3]] == 0.0)  # oracle: the right column is zero, exactly
    two = TwoTrackProfile.from_csv(write_profile(tmp_path / "two.csv", hump), 5.0)  # 2 columns: identical tracks
    assert np.array_equal(two.left, two.right)  # oracle: one height column is both tracks, exactly


def test_two_track_profile_identical_and_left_only(tmp_path):
    v = Vehicle.from_preset("generic_sedan_emd", "full")
    fs, T = 400.0, 6.0
    t = np.arange(int(T * fs) + 1) / fs

    def run(left, right):
        road = TwoTrackProfile.from_csv(write_profile(tmp_path / "x.csv", left, right), 5.0)
        return simulate_vehicle_samples(v, t, road.sample_corners(t, v.params.wheelbase / 5.0), None, "test")

    both, left, right = run(hump, hump), run(hump, zero), run(zero, hump)
    pitch = both.rms("pitch_acceleration")
    # oracle: left/right mirror symmetry of the car: identical tracks excite no roll; the modal stepping's
    # eigenvectors leave ~4e-8 of the pitch (measured), so 1e-6 of the pitch; a left-only hump gives ~1
    assert both.rms("roll_acceleration") < 1e-6 * pitch
    # a left-only hump rolls the body: the roll acceleration is of the order of the pitch acceleration
    assert left.rms("roll_acceleration") > 0.1 * left.rms("pitch_acceleration")
    # oracle: superposition (linear model): left-only + right-only = both, heave to 1e-9 relative
    heave = left["heave_acceleration"] + right["heave_acceleration"]
    assert np.max(np.abs(heave - both["heave_acceleration"])) < 1e-9 * np.max(np.abs(both["heave_acceleration"]))
    # oracle: mirror symmetry: the right-only roll is minus the left-only roll (1e-9 relative)
    roll_l, roll_r = left["roll_acceleration"], right["roll_acceleration"]
    assert np.max(np.abs(roll_l + roll_r)) < 1e-9 * np.max(np.abs(roll_l))


def test_two_track_profile_bad_files(tmp_path):
    bad = tmp_path / "ragged.csv"
    bad.write_text("0,0,0\n1,0\n2,0,0\n")
    with pytest.raises(InputFileError, match="2 or 3 columns"):
        TwoTrackProfile.from_csv(bad, 5.0)
    nan = tmp_path / "nan.csv"
    nan.write_text("0,0,0\n1,nan,0\n2,0,0\n")
    with pytest.raises(InputFileError, match="row 1"):
        TwoTrackProfile.from_csv(nan, 5.0)
    line = run_error(
        "simulate", "-p", "generic_sedan_emd", "-r", f"csv:{write_profile(tmp_path / 'p.csv', hump, zero)}:5"
    )
    assert "defined for 0 <= t <= 8 s" in line  # the default 10 s run is past the 40 m at 5 m/s
    assert math.isclose(TwoTrackProfile.from_csv(tmp_path / "p.csv", 5.0).duration, 8.0)  # oracle: 40 m / 5 m/s


def test_route_refuses_model_on_a_quarter_car_and_profile_runs_through_simulate_vehicle():
    # the route command refuses --model on a quarter-car preset, as modes/random/simulate do
    line = run_error("route", "examples/route_mixed.toml", "-p", "li2019_car", "--model", "half")
    assert "--model applies to vehicle presets" in line
    # a TwoTrackProfile goes straight through the API's simulate_vehicle (the CLI's path): the ledger closes
    # (theory §9.3) and identical tracks leave roll at rounding
    from regensus.mechanics.vehicle_time import simulate_vehicle

    road = TwoTrackProfile.from_csv("examples/speed_hump_profile.csv", 5.0)
    s = simulate_vehicle(Vehicle.from_preset("generic_sedan_emd"), road, 7.0).summary()
    assert s["energy_relative_residual"] < 1e-9
    assert s["roll_acceleration_rms"] < 1e-6 * s["pitch_acceleration_rms"]
