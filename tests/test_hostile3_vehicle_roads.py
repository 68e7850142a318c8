"""Third hostile pass on the vehicle's roads (issue 20, part A): every road kind reaches the rear axle
``L / u`` after the front (theory §9.2), the half car runs on the mean of each axle's two tracks, options a run
does not read are refused in one line, and ``study vehicle --model half`` writes its report.

Each case is CLI arguments run in-process (tests/cli_helpers.py) with its expected outcome: exit 0 and a
value checked against an independent oracle, or exit 2 with one stderr line naming the problem.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from cli_helpers import run_error, run_json, runner
from regensus.analysis.vehicle import vehicle_frequency_response, vehicle_random_road_statistics
from regensus.cli import app
from regensus.mechanics.vehicle import Vehicle
from regensus.mechanics.vehicle_time import corner_roads, simulate_vehicle
from regensus.roads import Bump, ISO8608Road, Profile
from regensus.roads.parse import parse_vehicle_road
from regensus.roads.two_track import OneTrackRoad, TwoTrackISORoad, TwoTrackProfile, as_two_track

SEDAN = "generic_sedan_emd"
HUMP_START_M, HUMP_LENGTH_M, HUMP_HEIGHT_M = 10.0, 3.7, 0.075
SPEED = 8.0  # m/s: the 40 m profile lasts 5 s
D = np.arange(801) * 0.05


def hump(d, height=HUMP_HEIGHT_M):
    on = (d >= HUMP_START_M) & (d <= HUMP_START_M + HUMP_LENGTH_M)
    return np.where(on, 0.5 * height * (1 - np.cos(2 * np.pi * (d - HUMP_START_M) / HUMP_LENGTH_M)), 0.0)


@pytest.fixture(scope="module")
def f(tmp_path_factory):
    """The profiles and garbage files of the cases, by name."""
    root = tmp_path_factory.mktemp("roads")
    z = np.zeros_like(D)
    cols = {
        "h2": [D, hump(D)],
        "h3": [D, hump(D), hump(D)],
        "left": [D, hump(D), z],
        "right": [D, z, hump(D)],
        "both_half": [D, hump(D, HUMP_HEIGHT_M / 2), hump(D, HUMP_HEIGHT_M / 2)],
    }
    out = {}
    for name, c in cols.items():
        p = root / f"{name}.csv"
        np.savetxt(p, np.column_stack(c), delimiter=",")
        out[name] = str(p)
    text = (root / "h3.csv").read_text()
    texts = {
        "bom": ("\ufeff" + text).encode("utf-8"),
        "bom_header": ("\ufeffdistance,left,right\n" + text).encode("utf-8"),
        "empty": b"",
        "header_only": b"d,l,r\n",
        "binary": bytes(range(256)) * 10,
        "four": b"0,0,0,0\n1,0,0,0\n",
        "one": b"0\n1\n",
        "nan": b"0,0,0\n1,nan,0\n2,0,0\n",
        "inf": b"0,0,0\n1,inf,0\n2,0,0\n",
        "decreasing": b"0,0,0\n2,0,0\n1,0,0\n",
        "duplicate": b"0,0,0\n1,0,0\n1,0,0\n",
        "one_row": b"0,0,0\n",
        "ragged": b"0,0,0\n1,0\n",
        "short": b"0,0,0\n1,0.05,0\n2,0,0\n",
        "semicolon": b"0;0;0\n1;0;0\n",
        "negative_start": b"-5,0,0\n0,0.01,0\n40,0,0\n",
    }
    for name, data in texts.items():
        p = root / f"{name}.csv"
        p.write_bytes(data)
        out[name] = str(p)
    out["missing"] = str(root / "missing.csv")
    out["dir"] = str(root)
    return out


def sim(*args, preset=SEDAN, duration="5"):
    return run_json("simulate", "-p", preset, "-t", duration, *args)


def rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def flat(d: dict, prefix="") -> dict[str, float]:
    """The numeric leaves of a simulate JSON (the summary and its corners)."""
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(flat(v, f"{prefix}{k}."))
        elif isinstance(v, int | float) and not isinstance(v, bool):
            out[prefix + k] = float(v)
    return out


def same_numbers(a: dict, b: dict, rtol: float, keys=None) -> None:
    fa, fb = flat(a), flat(b)
    keys = keys or [k for k in fa if "residual" not in k]  # the ledger's residual is rounding itself
    for k in keys:
        assert fa[k] == pytest.approx(fb[k], rel=rtol, abs=1e-12 * max(1.0, abs(fb[k]))), k


# ============================================================================ refusals: one line, exit 2
REFUSALS = [
    # measured profiles (two or three columns) on a vehicle
    (["--road", "csv:{empty}:8"], "no data rows"),
    (["--road", "csv:{header_only}:8"], "no data rows"),
    (["--road", "csv:{binary}:8"], "text CSV"),
    (["--road", "csv:{four}:8"], "2 or 3 columns"),
    (["--road", "csv:{one}:8"], "2 or 3 columns"),
    (["--road", "csv:{nan}:8"], "NaN or infinite"),
    (["--road", "csv:{inf}:8"], "NaN or infinite"),
    (["--road", "csv:{decreasing}:8"], "strictly increasing"),
    (["--road", "csv:{duplicate}:8"], "strictly increasing"),
    (["--road", "csv:{one_row}:8"], "at least 2 data rows"),
    (["--road", "csv:{ragged}:8"], "on every row"),
    (["--road", "csv:{semicolon}:8"], "cannot parse"),
    (["--road", "csv:{missing}:8"], "does not exist"),
    (["--road", "csv:{dir}:8"], "not a regular file"),
    (["--road", "csv:{h3}:0"], "must be > 0 m/s"),
    (["--road", "csv:{h3}:-8"], "must be > 0 m/s"),
    (["--road", "csv:{h3}:nan"], "finite"),
    (["--road", "csv:{h3}:inf"], "finite"),
    (["--road", "csv:{h3}:abc"], "not a number"),
    (["--road", "csv:{h3}:1e9"], "150 m/s"),
    (["--road", "csv:{h3}"], "expected csv:PATH:SPEED_M_S"),
    (["--road", "csv::8"], "expected csv:PATH:SPEED_M_S"),
    (["--road", "csv:{h3}:8", "-t", "100"], "defined for 0 <= t <= 5 s"),
    (["--road", "csv:{h2}:8", "-t", "100"], "defined for 0 <= t <= 5 s"),
    (["--road", "csv:{short}:8"], "defined for 0 <= t <= 0.25 s"),
    # --tracks is read by iso: roads only
    (["--road", "csv:{h3}:8", "--tracks", "independent"], "the file's columns"),
    (["--road", "csv:{h2}:8", "--tracks", "identical"], "the file's columns"),
    (["--road", "bump:0.05:0.5:10", "--tracks", "identical"], "one profile across the lane"),
    (["--road", "pothole:0.05:0.5:10", "--tracks", "independent"], "one profile across the lane"),
    (["--road", "sine:1:0.01", "--tracks", "independent"], "every wheel in phase"),
    (["--road", "chirp:0.01:1:5:4", "--tracks", "identical"], "every wheel in phase"),
    (["--road", "stepped", "--tracks", "independent"], "every wheel in phase"),
    (["--road", "crg:{h3}:8", "--tracks", "independent"], "the file's surface"),
    (["--road", "iso:C:20", "--tracks", "bogus"], "tracks must be one of"),
    (["--road", "bump:0.05:0.5:10", "--model", "half", "--tracks", "diag"], "tracks must be one of"),
    # OpenCRG
    (["--road", "crg:{missing}:8"], "does not exist"),
    (["--road", "crg:{h3}:8"], "not an OpenCRG file"),
    (["--road", "crg:{h3}:abc"], "not a number"),
    (["--road", "crg::8"], "expected crg:PATH:SPEED_M_S"),
    # bumps and potholes
    (["--road", "bump:nan:0.5:10"], "finite"),
    (["--road", "bump:0.05:0:10"], "length must be > 0"),
    (["--road", "bump:0.05:0.5:0"], "speed must be > 0"),
    (["--road", "bump:0.05:0.5:-5"], "speed must be > 0"),
    (["--road", "bump:0.05:0.5:inf"], "finite"),
    (["--road", "bump:0.05:0.5:1e6"], "150 m/s"),
    (["--road", "bump:0.05:0.5:10:nan"], "start_time must be finite"),
    (["--road", "bump:0.05:0.5"], "expected 3 or 4"),
    (["--road", "bump:a:b:c"], "not a number"),
    (["--road", "pothole:-0.05:0.5:10"], "DEPTH must be > 0"),
    (["--road", "pothole:0:0.5:10"], "DEPTH must be > 0"),
    (["--road", "pothole:0.05:0.5:10:1:2"], "expected 3 or 4"),
    # a bump shorter than the samples (was: 0 W, the bump fell between two samples)
    (["--road", "bump:0.05:1e-9:10"], "must be <= 1000 Hz"),
    (["--road", "bump:0.05:0.5:10", "--model", "half", "--sample-rate", "10"], "above the Nyquist frequency"),
    (["--road", "pothole:0.05:0.1:20", "--sample-rate", "500"], "above the Nyquist frequency"),
    # other settings
    (["--road", "sine:1000:0.01"], "above the Nyquist frequency"),
    (["--road", "sine:0:0.01"], "frequency must be > 0"),
    (["--road", "iso:C:0"], "speed must be > 0"),
    (["--road", "iso:Z:20"], "unknown ISO 8608 road class"),
    (["--road", ""], "non-empty string"),
    (["--road", "bump:0.05:0.5:10", "--model", "quarter"], "--model must be full or half"),
    (["--road", "bump:0.05:0.5:10", "--sample-rate", "0"], "sample rate must be > 0"),
    (["--road", "bump:0.05:0.5:10", "--sample-rate", "nan"], "finite"),
    (["--road", "bump:0.05:0.5:10", "-t", "-1"], "duration must be > 0"),
    (["--road", "bump:0.05:0.5:10", "-t", "inf"], "finite"),
    (["--road", "bump:0.05:0.5:10", "--tire-damping-frequency", "5"], "constant c_t"),
    (["--road", "bump:0.05:0.5:10", "--drive", "constant-speed:100"], "quarter-car preset"),
]


@pytest.mark.parametrize("args, message", REFUSALS, ids=[" ".join(a) for a, _ in REFUSALS])
def test_simulate_vehicle_refusals(f, args, message):
    line = run_error("simulate", "-p", SEDAN, "-t", "4", *[a.format(**f) for a in args])
    assert message in line, line


def test_half_car_seat_off_the_centre_line_refused():
    # the half car has no roll: a seat y changed nothing (it was silently dropped)
    for seat in ("0.5,0.3", "0,-0.2"):
        line = run_error("random", "-p", SEDAN, "-c", "C", "-u", "20", "--model", "half", "--seat", seat)
        assert "no roll" in line and "y = 0" in line, line


def test_half_car_seat_on_the_centre_line_is_the_api():
    # oracle: the API's own spectral statistics at the same seat (the CLI is a thin layer; 1e-12 relative)
    d = run_json("random", "-p", SEDAN, "-c", "C", "-u", "20", "--model", "half", "--seat", "0.5,0")
    st = vehicle_random_road_statistics(Vehicle.from_preset(SEDAN, "half"), "C", 20.0, seat_position_m=(0.5, 0.0))
    assert d["body_acceleration_wk_rms"] == pytest.approx(st.body_acceleration_wk_rms, rel=1e-12)


ROUTE_REFUSALS = [
    ('profile = "{h3}"\nspeed_m_s = 8.0\ntracks = "independent"\n', "drop tracks/seed"),
    ('profile = "{h2}"\nspeed_m_s = 8.0\nseed = 3\n', "drop tracks/seed"),
    ('road_class = "C"\nspeed_m_s = 20.0\nlength_m = 100.0\nseed = 3\n', "drop seed"),
    ('profile = "{nan}"\nspeed_m_s = 8.0\n', "must be finite"),
    ('profile = "{four}"\nspeed_m_s = 8.0\n', "2 or 3 columns"),
]


@pytest.mark.parametrize("segment, message", ROUTE_REFUSALS)
@pytest.mark.parametrize("model", ["full", "half"])
def test_route_refusals(f, tmp_path, segment, message, model):
    p = tmp_path / "r.toml"
    p.write_text("[[segment]]\n" + segment.format(**f))
    line = run_error("route", str(p), "-p", SEDAN, "--model", model)
    assert message in line, line


# ============================================================================ right answers with oracles
@pytest.mark.parametrize("model", ["full", "half"])
def test_two_column_csv_is_the_three_column_csv_with_identical_tracks(f, model):
    # reproducer: the 2-column hump fed the rear wheels at the front's time (heave 1.010 instead of 0.478 m/s²).
    # oracle: the same road as three columns (distance, left, right = left); the same arrays, so 1e-12
    two = sim("--road", f"csv:{f['h2']}:8", "--model", model)
    three = sim("--road", f"csv:{f['h3']}:8", "--model", model)
    same_numbers(two, three, 1e-12)
    assert two["wheelbase_delay_s"] == pytest.approx(2.7 / SPEED, rel=1e-15)


def test_two_column_hump_reaches_the_rear_axle_a_wheelbase_later(f, tmp_path):
    # oracle: the rear road column is the front one shifted by L/u = 2.7/8 = 0.3375 s (337.5 samples at 1 kHz:
    # the hump's onset moves from 1.25 s to 1.5875 s, within one sample)
    out = tmp_path / "ts"
    run_json("simulate", "-p", SEDAN, "-t", "5", "--road", f"csv:{f['h2']}:8", "-o", str(out), "--format", "csv")
    df = pd.read_csv(out / "simulation.csv")
    t = df["time_s"].to_numpy()
    on_f = t[np.argmax(df["road_fl_m"].to_numpy() > 0)]
    on_r = t[np.argmax(df["road_rl_m"].to_numpy() > 0)]
    assert on_f == pytest.approx(HUMP_START_M / SPEED, abs=1.5e-3)
    assert on_r - on_f == pytest.approx(2.7 / SPEED, abs=1.5e-3)


def test_half_car_hump_on_the_right_is_the_hump_on_the_left(f):
    # reproducer: 101.52 W on the left, 0 W on the right. oracle: symmetry of the mean of the tracks (1e-12)
    left = sim("--road", f"csv:{f['left']}:8", "--model", "half")
    right = sim("--road", f"csv:{f['right']}:8", "--model", "half")
    same_numbers(left, right, 1e-12)
    assert left["power_motor_mean_w"] > 10.0


def test_half_car_left_hump_is_a_both_track_hump_of_half_height(f):
    # oracle: linearity; the mean of (h, 0) is the mean of (h/2, h/2) exactly (1e-12)
    left = sim("--road", f"csv:{f['left']}:8", "--model", "half")
    both = sim("--road", f"csv:{f['both_half']}:8", "--model", "half")
    same_numbers(left, both, 1e-12)


def test_half_car_heave_and_pitch_are_the_full_car_s_on_one_track_hump(f):
    # oracle: the symmetric full car's heave and pitch on two tracks are the half car's on their mean (theory §9.2,
    # an exact projection; two different state spaces stepped exactly: 1e-9 relative)
    half = sim("--road", f"csv:{f['left']}:8", "--model", "half")
    full = sim("--road", f"csv:{f['left']}:8")
    for k in ("body_acceleration_rms", "pitch_acceleration_rms"):
        assert half[k] == pytest.approx(full[k], rel=1e-9), k
    assert full["roll_acceleration_rms"] > 0.1  # the full car sees roll, which the half car has not


@pytest.mark.parametrize("tracks", ["isotropic", "identical", "independent"])
def test_half_car_spectral_heave_and_pitch_are_the_full_car_s(tracks):
    # oracle: as above, in the frequency domain (the half car's coherence (1 + γ)/2); same grid: 1e-12
    v = Vehicle.from_preset(SEDAN)
    full = vehicle_random_road_statistics(v, "C", 20.0, tracks)
    half = vehicle_random_road_statistics(v.half(), "C", 20.0, tracks)
    for k in ("heave_acceleration", "pitch_acceleration"):
        assert half.rms[k] == pytest.approx(full.rms[k], rel=1e-12), k


def test_half_car_tracks_matter_on_an_iso_road():
    # --tracks was ignored by the half car; now it is the mean of two tracks of that coherence. oracle: the API
    # run on the same two-track road (the CLI is a thin layer; 1e-12)
    d = sim("--road", "iso:C:20:2", "--model", "half", "--tracks", "independent", duration="4")
    r = simulate_vehicle(Vehicle.from_preset(SEDAN, "half"), TwoTrackISORoad("C", 20.0, "independent", seed=2), 4, 1000)
    assert d["power_motor_mean_w"] == pytest.approx(r.summary()["power_motor_mean_w"], rel=1e-12)
    same = sim("--road", "iso:C:20:2", "--model", "half", "--tracks", "identical", duration="4")
    assert abs(d["power_motor_mean_w"] / same["power_motor_mean_w"] - 1) > 0.1  # the mean of independent tracks


@pytest.mark.parametrize("road", ["sine:1:0.01", "chirp:0.01:1:5:4", "stepped:1"])
def test_road_given_in_time_is_a_four_post_rig_and_says_so(road):
    d = sim("--road", road, duration="4")
    assert d["wheelbase_delay_s"] is None and "every wheel in phase" in d["road"], d["road"]
    # oracle: in phase under every wheel on identical corners left and right: no roll, and the front corners'
    # powers are equal (1e-9). The roll left is rounding noise of the modal recursion, whose size depends on the
    # BLAS kernel (1.8e-8 of the heave with OPENBLAS_CORETYPE=Prescott): 1e-6, far below any real roll
    assert d["roll_acceleration_rms"] < 1e-6 * d["body_acceleration_rms"]
    c = d["corners"]
    assert c["fl"]["power_motor_mean_w"] == pytest.approx(c["fr"]["power_motor_mean_w"], rel=1e-9)


@pytest.mark.parametrize(
    "road",
    [
        Bump(0.05, 0.5, 10.0),
        Bump(-0.04, 0.6, 8.0, 0.1),
        Profile(D, hump(D), SPEED),
        TwoTrackProfile(D, hump(D), 0.5 * hump(D), SPEED),
        ISO8608Road("C", 20.0, seed=1),
    ],
    ids=["bump", "pothole", "profile-2col", "profile-3col", "iso"],
)
@pytest.mark.parametrize("model", ["full", "half"])
def test_every_road_kind_reaches_the_rear_a_wheelbase_later(road, model):
    # oracle: the rear columns are the front ones sampled L/u earlier (1e-12: the same interpolation or closed form
    # at times that differ by the rounding of t − τ)
    v = Vehicle.from_preset(SEDAN, model)
    fs = 1000.0
    t = np.arange(4001) / fs
    g = corner_roads(v, road, t)
    two = as_two_track(road)
    tau = v.params.wheelbase / two.speed
    n = len(v.corners) // 2
    if isinstance(two, TwoTrackISORoad):  # the ISO synthesis is periodic: the shift on the grid (270 samples)
        k = round(tau * fs)
        assert rel(g[k:, n:], g[:-k, :n]) < 1e-12
    else:  # the front corners sampled at t − τ
        keep = t >= tau  # before the road reaches the rear: a level lead-in
        ref = corner_roads(v, road, t[keep] - tau)
        assert rel(g[keep, n:], ref[:, :n]) < 1e-12
        assert np.all(g[~keep, n:] == g[0, n:])


def test_dynamic_index_one_rear_corner_is_the_front_one_a_wheelbase_later():
    # oracle: with l_f = l_r, equal axles and I_y = m_s l_f l_r the full car is four identical decoupled quarter
    # cars (theory §9.1); on a bump across the lane the rear corner's stroke is the front one's 270 samples later
    # (L/u = 0.27 s at 1 kHz); both are the same exact recursion on the same samples: 1e-9 of the peak
    v = Vehicle.from_preset(SEDAN)
    p = v.params
    half_base = 0.5 * p.wheelbase
    v = v.with_overrides(
        l_f=half_base,
        l_r=half_base,
        I_y=p.m_s * half_base**2,
        m_u_r=p.m_u_f,
        k_s_r=p.k_s_f,
        c_e_r=p.c_e_f,
        k_arb_r=p.k_arb_f,
    )
    r = simulate_vehicle(v, Bump(0.05, 0.5, 10.0, 0.05), 3.0, 1000.0)
    k = 270
    for what in ("suspension_stroke", "tire_load"):
        front, rear = r[f"{what}_fl"], r[f"{what}_rl"]
        assert rel(rear[k:], front[:-k]) < 1e-9, what
        assert np.max(np.abs(rear[:k])) < 1e-12 * np.max(np.abs(front))  # nothing reaches the rear before τ


def test_pothole_is_the_negative_bump():
    # oracle: linearity (a pothole is a bump of height −depth); mean powers are quadratic (1e-12)
    b = sim("--road", "bump:0.05:0.5:10", duration="3")
    p = sim("--road", "pothole:0.05:0.5:10", duration="3")
    same_numbers(b, p, 1e-10, keys=["power_motor_mean_w", "body_acceleration_rms", "pitch_acceleration_rms"])


def test_bump_already_behind_both_axles_does_nothing():
    d = sim("--road", "bump:0.05:0.5:10:-1", duration="2")
    assert d["power_motor_mean_w"] == 0.0 and d["body_acceleration_rms"] == 0.0


def test_slow_pothole_reaches_the_front_axle_only():
    # L/u = 2.7/0.5 = 5.4 s > the 4 s run: the rear corners see a level road
    d = sim("--road", "pothole:0.05:0.5:0.5", duration="4", preset=SEDAN)
    assert d["wheelbase_delay_s"] == pytest.approx(5.4, rel=1e-12)
    assert d["corners"]["fl"]["road_power_mean_w"] != 0.0
    assert d["corners"]["rl"]["road_power_mean_w"] == 0.0  # a level road does no work (exactly) ...
    assert d["corners"]["rl"]["power_motor_mean_w"] > 0.0  # ... though the body moves the rear dampers
    r = corner_roads(Vehicle.from_preset(SEDAN), Bump(-0.05, 0.5, 0.5), np.arange(4001) / 1000.0)
    assert np.all(r[:, 2:] == 0.0) and np.min(r[:, :2]) == pytest.approx(-0.05, rel=1e-6)


@pytest.mark.parametrize("name", ["bom", "bom_header"])
def test_byte_order_mark_is_not_data(f, name):
    # reproducer: a BOM before a numeric first row made it a "header" and dropped it silently (800 points)
    d = sim("--road", f"csv:{f[name]}:8")
    assert "(801 points" in d["road"], d["road"]
    same_numbers(d, sim("--road", f"csv:{f['h3']}:8"), 1e-12, keys=["power_motor_mean_w", "body_acceleration_rms"])


def test_profile_starting_behind_zero_runs_from_its_first_point(f):
    d = sim("--road", f"csv:{f['negative_start']}:8", duration="4")
    assert "-5-40 m" in d["road"] and d["power_motor_mean_w"] > 0


def test_tall_bump_warns_that_the_tire_leaves_the_road():
    res = runner.invoke(app, ["simulate", "-p", SEDAN, "-t", "2", "--road", "bump:0.3:0.5:10", "--json"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert any("tire leaves the road" in w for w in d["warnings"]), d["warnings"]


def test_parse_vehicle_road_forms(f):
    assert isinstance(parse_vehicle_road("bump:0.05:0.5:10"), OneTrackRoad)
    assert isinstance(parse_vehicle_road(f"csv:{f['h2']}:8"), TwoTrackProfile)
    iso = parse_vehicle_road("iso:C:20:4", "independent")
    assert isinstance(iso, TwoTrackISORoad) and iso.tracks == "independent" and iso.seed == 4
    assert parse_vehicle_road("sine:1:0.01").describe().startswith("sine")


# ----------------------------------------------------------------------------- route
def write_route(tmp_path, profile, name="r.toml"):
    p = tmp_path / name
    p.write_text(f'sample_rate_hz = 1000.0\n[[segment]]\nprofile = "{profile}"\nspeed_m_s = 8.0\n')
    return str(p)


@pytest.mark.parametrize("model", ["full", "half"])
def test_route_profile_is_the_simulate_run(f, tmp_path, model):
    # oracle: simulate on the same profile over the same 5 s at the same rate: the route's harvested energy per
    # corner is simulate's mean motor power times the duration (the same exact run; 1e-9)
    d = run_json("route", write_route(tmp_path, f["h2"]), "-p", SEDAN, "--model", model)
    s = sim("--road", f"csv:{f['h2']}:8", "--model", model)
    seg = d["segments"][0]
    for c, cd in s["corners"].items():
        assert seg["corners"][c]["energy_wh"] * 3600.0 == pytest.approx(cd["power_motor_mean_w"] * 5.0, rel=1e-9), c


def test_route_half_car_left_and_right_humps_are_the_same(f, tmp_path):
    # reproducer: `route … --model half` gave the left hump's energy and 0 for the right one; oracle: symmetry
    left = run_json("route", write_route(tmp_path, f["left"], "l.toml"), "-p", SEDAN, "--model", "half")
    right = run_json("route", write_route(tmp_path, f["right"], "r.toml"), "-p", SEDAN, "--model", "half")
    assert left["energy_wh"] == pytest.approx(right["energy_wh"], rel=1e-12)
    assert left["energy_wh"] > 0


# ----------------------------------------------------------------------------- sweeps
SWEEP_TD = """
preset = "generic_sedan_emd"
analysis = "time_domain"
[design]
method = "grid"
[design.parameters]
c_e_f = {{ values = [1200.0, 2400.0] }}
[time_domain]
road = "{road}"
duration_s = {duration}
sample_rate_hz = 500.0
model = "{model}"
{extra}
"""


def sweep(tmp_path, road, model="full", duration=3.0, extra=""):
    p = tmp_path / "s.toml"
    p.write_text(SWEEP_TD.format(road=road, model=model, duration=duration, extra=extra))
    return p


@pytest.mark.parametrize(
    "road, model",
    [("csv:{right}:8", "half"), ("csv:{h3}:8", "full"), ("bump:0.05:0.5:10", "full"), ("pothole:0.05:0.5:10", "half")],
)
def test_vehicle_time_domain_sweep_is_simulate_on_every_road(f, tmp_path, road, model):
    # reproducer: the sweep refused 3-column profiles and ran 2-column ones and bumps without the delay. oracle:
    # simulate_vehicle on the same road (the sweep is a thin layer: exact)
    from regensus.design.sweep import load_sweep

    road = road.format(**f)
    run_json("sweep", str(sweep(tmp_path, road, model)), "--output", str(tmp_path / "o"), "--serial")
    df = load_sweep(tmp_path / "o").sort_values("design")
    v = Vehicle.from_preset(SEDAN, model, c_e_f=2400.0)
    s = simulate_vehicle(v, parse_vehicle_road(road), 3.0, 500.0).summary()
    assert df.iloc[1]["power_motor_mean_w"] == pytest.approx(s["power_motor_mean_w"], rel=1e-12)
    assert df.iloc[1]["pitch_acceleration_rms"] == pytest.approx(s["pitch_acceleration_rms"], rel=1e-12)


@pytest.mark.parametrize(
    "road, extra, message",
    [
        ("bump:0.05:0.5:10", 'tracks = "independent"', "one profile across the lane"),
        ("csv:{h3}:8", 'tracks = "identical"', "the file's columns"),
        ("csv:{four}:8", "", "2 or 3 columns"),
        ("crg:{missing}:8", "", "does not exist"),
        ("bump:0.05:1e-9:10", "", "1000 Hz"),
    ],
)
def test_vehicle_time_domain_sweep_refusals(f, tmp_path, road, extra, message):
    line = run_error(
        "sweep", str(sweep(tmp_path, road.format(**f), extra=extra)), "--output", str(tmp_path / "o"), "--serial"
    )
    assert message in line, line


def test_half_car_random_sweep_seat_y_refused(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(
        'preset = "generic_sedan_emd"\nanalysis = "random_road"\n[design]\nmethod = "grid"\n[design.parameters]\n'
        'c_e_f = { values = [1000.0] }\n[random_road]\nroad_class = "C"\nspeed_m_s = 20.0\nmodel = "half"\n'
        "seat_position_m = [0.3, 0.2]\n"
    )
    line = run_error("sweep", str(p), "--output", str(tmp_path / "o"), "--serial")
    assert "no roll" in line, line


# ----------------------------------------------------------------------------- study vehicle
@pytest.mark.parametrize("route", [False, True])
def test_study_vehicle_half_car_writes_its_report(tmp_path, route):
    # reproducer: `study vehicle --model half` raised in _frf_figure (shapes (400,) and (1,)). oracle: the report's
    # numbers are the API's: the spectral harvest at C, 72 km/h (1e-12) and the heave FRF of the half car, whose
    # heave with both axles' roads in phase is the full car's with all four wheels in phase (1e-9)
    out = tmp_path / "study"
    args = [
        "study",
        "vehicle",
        "--classes",
        "C",
        "--speeds",
        "72kmh",
        "--duration",
        "5",
        "--model",
        "half",
        "-o",
        str(out),
    ]
    if route:
        args += ["--route", "examples/route_mixed.toml"]
    d = run_json(*args)
    assert (out / "report.html").is_file()
    car = d["summary"][0]
    st = vehicle_random_road_statistics(Vehicle.from_preset(SEDAN, "half"), "C", 20.0)
    assert car["power_motor_w_C_at_20_m_s"] == pytest.approx(st.power_motor_w, rel=1e-12)
    frf = pd.read_csv(out / "figures" / "frequency_response.csv")
    heave = frf[(frf["output"] == "heave_acceleration") & (frf["design"] == frf["design"].iloc[0])]
    fr = vehicle_frequency_response(Vehicle.from_preset(SEDAN), heave["frequency_hz"].to_numpy())
    full = np.abs(sum(fr["heave_acceleration", c] for c in ("fl", "fr", "rl", "rr")))
    assert rel(heave["magnitude"].to_numpy(), full) < 1e-9
    assert set(frf["output"]) == {"heave_acceleration", "pitch_acceleration", "suspension_stroke_f", "tire_load_f"}
    if route:
        assert d["summary"][0] and (out / "summary.json").is_file()
        assert json.loads((out / "summary.json").read_text())["route"]


def test_study_vehicle_refuses_a_bad_model(tmp_path):
    line = run_error("study", "vehicle", "--model", "quarter", "-o", str(tmp_path / "s"))
    assert "--model must be full or half" in line


@pytest.mark.parametrize("model", ["full", "half"])
def test_crg_road_is_the_same_tracks_as_a_three_column_csv(tmp_path, model):
    # oracle: the OpenCRG file's tracks at ±w_f/2 written as a 3-column CSV (read_crg's own profile, so only the
    # CSV's 17 significant digits differ: 1e-9 relative) — the same delay and, for the half car, the same mean
    pytest.importorskip("pycrg")
    from regensus.roads.crg import read_crg
    from test_roads_crg import V, write_crg

    u = 0.1 * np.arange(200)  # 20 m of road, a different wave under each long section
    z = np.array([[0.005 * np.sin(2 * np.pi * x / 2.0 + 0.7 * j) for j in range(V.size)] for x in u])
    path = write_crg(tmp_path / "wavy.crg", z)
    path.write_text(path.read_text().replace("REFERENCE_LINE_INCREMENT = 0.5", "REFERENCE_LINE_INCREMENT = 0.1"))
    prof = read_crg(path, 10.0, Vehicle.from_preset(SEDAN).params.w_f)
    csv = tmp_path / "tracks.csv"
    np.savetxt(csv, np.column_stack([prof.distance, prof.left, prof.right]), delimiter=",", fmt="%.17g")
    a = sim("--road", f"crg:{path}:10", "--model", model, duration="1.5")
    b = sim("--road", f"csv:{csv}:10", "--model", model, duration="1.5")
    assert a["wheelbase_delay_s"] == pytest.approx(0.27, rel=1e-12)
    same_numbers(a, b, 1e-9, keys=["power_motor_mean_w", "body_acceleration_rms", "pitch_acceleration_rms"])


@pytest.mark.parametrize(
    "seat, message", [(("a", 0.0), "must be (x, y)"), ((0.1, 0.2), "no roll"), ((1.0, 2.0, 3.0), "must be (x, y)")]
)
def test_study_api_seat_refusals(seat, message):
    from regensus.errors import SettingsError
    from regensus.studies.vehicle_study import run_vehicle_study

    with pytest.raises(SettingsError, match=message.replace("(", r"\(").replace(")", r"\)")):
        run_vehicle_study(seat_position_m=seat, model="half", duration_s=1.0)


STUDY_REFUSALS = [
    (["--tracks", "bogus"], "tracks must be one of"),
    (["--classes", "Z"], "ISO 8608 classes"),
    (["--speeds", "-1"], "--speeds must be > 0 m/s"),
    (["--speeds", "nan"], "--speeds must be finite"),
    (["--duration", "0"], "duration must be a number of seconds > 0"),
    (["--route", "missing.toml"], "does not exist"),
    (["--preset", "li2019_car"], "not a vehicle"),
    (["--set", "c_e_f=-1"], "c_e_f = -1.0 is invalid"),
]


@pytest.mark.parametrize("args, message", STUDY_REFUSALS)
def test_study_vehicle_half_car_refusals(tmp_path, args, message):
    base = ["study", "vehicle", "--classes", "C", "--speeds", "72kmh", "--duration", "2", "--model", "half"]
    line = run_error(*base, "-o", str(tmp_path / "s"), *args)
    assert message in line, line


@pytest.mark.parametrize("seat, message", [("nan,0", "seat x must be finite"), ("0,inf", "seat y must be finite")])
def test_half_car_seat_not_finite_refused(seat, message):
    line = run_error("random", "-p", SEDAN, "-c", "C", "-u", "20", "--model", "half", "--seat", seat)
    assert message in line, line


def test_half_car_time_series_road_is_the_mean_of_the_tracks(f, tmp_path):
    # oracle: the written road columns are the mean of the file's two tracks at the front axle and L/u later at the
    # rear (np.interp of the file's columns; 1e-12)
    out = tmp_path / "ts"
    run_json(
        "simulate",
        "-p",
        SEDAN,
        "-t",
        "5",
        "--model",
        "half",
        "--road",
        f"csv:{f['left']}:8",
        "-o",
        str(out),
        "--format",
        "csv",
    )
    df = pd.read_csv(out / "simulation.csv")
    x = SPEED * df["time_s"].to_numpy()
    assert rel(df["road_f_m"], 0.5 * np.interp(x, D, hump(D))) < 1e-12
    assert rel(df["road_r_m"], 0.5 * np.interp(x - 2.7, D, hump(D))) < 1e-12


@pytest.mark.parametrize("model", ["full", "half"])
def test_crg_sweep_samples_each_design_s_track_width(tmp_path, model):
    # an OpenCRG surface is sampled at each design's front track width (a swept w_f moves the wheels on it).
    # oracle: simulate_vehicle of that design on the file read at its w_f (exact: the same run)
    pytest.importorskip("pycrg")
    from regensus.design.sweep import load_sweep
    from test_roads_crg import V, write_crg

    u = 0.1 * np.arange(200)
    z = np.array([[0.005 * np.sin(2 * np.pi * x / 2.0 + 0.7 * j) for j in range(V.size)] for x in u])
    path = write_crg(tmp_path / "w.crg", z)
    path.write_text(path.read_text().replace("REFERENCE_LINE_INCREMENT = 0.5", "REFERENCE_LINE_INCREMENT = 0.1"))
    spec = SWEEP_TD.format(road=f"crg:{path}:10", model=model, duration=1.5, extra="").replace(
        "c_e_f = { values = [1200.0, 2400.0] }", "w_f = { values = [1.4, 1.6] }"
    )
    (tmp_path / "s.toml").write_text(spec)
    run_json("sweep", str(tmp_path / "s.toml"), "--output", str(tmp_path / "o"), "--serial")
    df = load_sweep(tmp_path / "o").sort_values("design")
    got = df["power_motor_mean_w"].to_numpy()
    for i, w in enumerate((1.4, 1.6)):
        v = Vehicle.from_preset(SEDAN, model, w_f=w)
        s = simulate_vehicle(v, parse_vehicle_road(f"crg:{path}:10", None, w), 1.5, 500.0).summary()
        assert got[i] == pytest.approx(s["power_motor_mean_w"], rel=1e-12)
    assert abs(got[0] / got[1] - 1) > 1e-3  # the tracks moved with w_f
