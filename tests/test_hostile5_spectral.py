"""Hostile cases of the one random-road spectral engine (issue 21): `regensus random` and `regensus study vehicle`
on quarter-car and vehicle presets, and the API (random_road_statistics, spectral_statistics,
vehicle_random_road_statistics, vehicle_spectral_statistics).

Each case is replayable: CLI arguments run in-process (typer's runner) with the expected outcome: exit 0 with a
value checked against an oracle (the API, a symmetry, a closed-form scaling), exit 2 with one readable stderr line
naming the problem, or a plausibility warning.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from cli_helpers import run_error, runner
from regensus.analysis.random_road import random_road_statistics, spectral_statistics
from regensus.analysis.vehicle import vehicle_random_road_statistics
from regensus.analysis.vehicle_spectral import vehicle_spectral_statistics
from regensus.cli import app
from regensus.errors import ParameterError, SettingsError
from regensus.mechanics.quarter_car import QuarterCar
from regensus.mechanics.vehicle import Vehicle
from regensus.parameters.presets import parameters

V = "generic_sedan_emd"
R = ["random", "-c", "C", "-u", "20"]


def _json(args):
    res = runner.invoke(app, [*args, "--json"])
    assert res.exit_code == 0, res.output
    assert "Traceback" not in res.output
    return json.loads(res.stdout), res.stderr


# ---------------------------------------------------------------- refused: exit 2, one line naming the problem
REFUSED = [
    (["random", "-c", "Z", "-u", "20"], "unknown ISO 8608 road class 'Z'"),
    (["random", "-c", "", "-u", "20"], "unknown ISO 8608 road class ''"),
    (["random", "-c", "C", "-u", "0"], "--speed must be > 0"),
    (["random", "-c", "C", "-u", "-5"], "--speed must be > 0"),
    (["random", "-c", "C", "-u", "nan"], "--speed must be finite"),
    (["random", "-c", "C", "-u", "inf"], "--speed must be finite"),
    (["random", "-c", "C", "-u", "1e300"], "--speed must be <= 150 m/s"),
    (["random", "-c", "C", "-u", "abc"], "is not a number"),
    ([*R, "--tracks", "identical"], "--tracks applies to vehicle presets"),
    ([*R, "--seat", "0.2,0"], "--seat applies to vehicle presets"),
    ([*R, "--model", "half"], "--model applies to vehicle presets"),
    ([*R, "-p", V, "--tracks", "bogus"], "tracks must be one of isotropic, identical, independent"),
    ([*R, "-p", V, "--seat", "0.3"], "--seat must be X,Y"),
    ([*R, "-p", V, "--seat", "a,b"], "--seat must be X,Y"),
    ([*R, "-p", V, "--seat", "0,0,0"], "--seat must be X,Y"),
    ([*R, "-p", V, "--seat", "100,0"], "is off the body"),
    ([*R, "-p", V, "--seat", "0,-9"], "is off the body"),
    ([*R, "-p", V, "--seat", "nan,0"], "seat x must be finite"),
    ([*R, "-p", V, "--model", "half", "--seat", "0,0.3"], "has no roll"),
    ([*R, "-p", V, "--model", "quarter"], "--model must be full or half"),
    ([*R, "-p", V, "--model", "HALF"], "--model must be full or half"),
    ([*R, "-p", V, "--set", "c_e_f=0", "--set", "c_s_f=0"], "wheel_hop_front mode"),
    ([*R, "-p", V, "--set", "c_e_r=0", "--set", "c_s_r=0"], "undamped"),
    ([*R, "-p", V, "--set", "c_e_f=-1"], "c_e_f = -1.0 is invalid"),
    ([*R, "-p", V, "--set", "c_e_f=1e9"], "c_e_f = 1000000000.0 is invalid"),
    ([*R, "-p", V, "--set", "F_c_f=20"], "take linear dampers"),
    ([*R, "-p", V, "--set", "stroke_max_r=0.05"], "take linear dampers"),
    (["modes", "-p", V, "--set", "c_t_f=law"], "need a constant tire damping"),  # random takes the law (issue 21)
    ([*R, "-p", V, "--set", "k_s_f=1e12"], "k_s_f = 1000000000000.0 is invalid"),
    ([*R, "-p", V, "--set", "m_s=1e-3"], "is invalid"),
    ([*R, "-p", V, "--set", "w_f=1e-3"], "w_f = 0.001 is invalid"),
    ([*R, "-p", V, "--set", "F_c=20"], "unknown parameter 'F_c'"),
    ([*R, "-p", V, "--set", "c_e_f=abc"], "c_e_f"),
    ([*R, "-p", "nonexistent"], "unknown preset 'nonexistent'"),
    ([*R, "--set", "c_s=0", "--set", "c_e=0"], "the body mode"),
    ([*R, "--set", "stroke_max=0.05"], "nonlinear damper"),
    ([*R, "--set", "F_c=20"], "nonlinear damper"),
    ([*R, "--set", "m_s=-1"], "m_s = -1.0 is invalid"),
    ([*R, "--set", "c_t=nan"], "c_t"),
    (["study", "vehicle", "--tracks", "bogus"], "tracks must be one of"),
    (["study", "vehicle", "--classes", "XYZ"], "classes must be ISO 8608 classes"),
    (["study", "vehicle", "--classes", ""], "classes must be ISO 8608 classes"),
    (["study", "vehicle", "--speeds", "0"], "--speeds must be > 0"),
    (["study", "vehicle", "--speeds", "-10"], "--speeds must be > 0"),
    (["study", "vehicle", "--speeds", "nan"], "--speeds must be finite"),
    (["study", "vehicle", "--speeds", "abc"], "is not a number"),
    (["study", "vehicle", "--model", "quarter"], "--model must be full or half"),
    (["study", "vehicle", "--preset", "li2019_car"], "is a quarter car, not a vehicle"),
    (["study", "vehicle", "--baseline", "li2019_car"], "is a quarter car, not a vehicle"),
    (["study", "vehicle", "--duration", "0"], "duration must be a number of seconds > 0"),
    (["study", "vehicle", "--set", "F_c_f=20"], "take linear dampers"),
    (["study", "vehicle", "--set", "c_t_r=law"], "constant tire damping"),
]


@pytest.mark.parametrize("args,needle", REFUSED, ids=[" ".join(a) for a, _ in REFUSED])
def test_refused(args, needle):
    line = run_error(*args)
    assert line.startswith("error: ") and needle in line, line


# ---------------------------------------------------------------- answered: exit 0, checked against an oracle
@pytest.fixture(scope="module")
def sedan():
    return Vehicle.from_preset(V)


def test_quarter_car_cli_is_the_api():
    d, _ = _json(R)
    s = random_road_statistics(QuarterCar.from_preset("li2019_car").params, "C", 20.0)
    for k in ("body_acceleration_rms", "power_motor_w", "tire_load_rms", "body_acceleration_wk_rms"):
        assert d[k] == pytest.approx(getattr(s, k), rel=1e-12), k  # the same call: rounding


@pytest.mark.parametrize(
    "a,b",
    [
        (["random", "-c", "c", "-u", "20"], R),  # lower-case class
        (["random", "-c", "C", "-u", "72kmh"], R),  # 72 km/h = 20 m/s exactly
        ([*R, "-p", V, "--seat", " 0.2 , 0.1 "], [*R, "-p", V, "--seat", "0.2,0.1"]),  # spaces in --seat
        ([*R, "-p", V, "--tracks", "ISOTROPIC"], [*R, "-p", V]),  # case of --tracks
        (["random", "-c", "c", "-u", "20", "-p", V], [*R, "-p", V]),
    ],
)
def test_spellings_give_the_same_answer(a, b):
    da, db = _json(a)[0], _json(b)[0]
    assert da["power_motor_w"] == pytest.approx(db["power_motor_w"], rel=1e-12)
    assert da["body_acceleration_wk_rms"] == pytest.approx(db["body_acceleration_wk_rms"], rel=1e-12)


def test_vehicle_cli_is_the_api_per_corner(sedan):
    d, _ = _json([*R, "-p", V, "--seat", "0.3,0.2"])
    st = vehicle_random_road_statistics(sedan, "C", 20.0, "isotropic", seat_position_m=(0.3, 0.2))
    assert set(d["corners"]) == {"fl", "fr", "rl", "rr"}
    for c, row in d["corners"].items():
        for k, v in row.items():
            assert v == pytest.approx(st.corners[c][k], rel=1e-12), (c, k)
    # totals: powers summed over the corners (exact sum of the rows, 1e-12)
    assert d["power_motor_w"] == pytest.approx(sum(r["power_motor_w"] for r in d["corners"].values()), rel=1e-12)


def test_identical_tracks_no_roll_left_equals_right():
    d, _ = _json([*R, "-p", V, "--tracks", "identical"])
    assert d["roll_acceleration_rms"] == 0.0  # no anti-phase excitation at all
    c = d["corners"]
    assert c["fl"] == pytest.approx(c["fr"], rel=1e-12) and c["rl"] == pytest.approx(c["rr"], rel=1e-12)


def test_independent_tracks_excite_more_roll_than_isotropic():
    # coherence γ = 0 leaves all the difference-track power; isotropic γ(n) > 0 removes some of it at low n
    iso = _json([*R, "-p", V])[0]["roll_acceleration_rms"]
    ind = _json([*R, "-p", V, "--tracks", "independent"])[0]["roll_acceleration_rms"]
    assert ind > iso > 0.0


def test_half_car_has_no_roll_and_its_axles_are_corners():
    d, _ = _json([*R, "-p", V, "--model", "half"])
    assert "roll_acceleration_rms" not in d and set(d["corners"]) == {"f", "r"}


def test_passive_preset_harvests_nothing():
    d, _ = _json([*R, "-p", "generic_sedan"])
    assert d["power_motor_w"] == 0.0 and d["power_damper_w"] > 0.0


def test_no_anti_roll_bars_same_heave_and_pitch():
    # the anti-roll bars act on the left-right difference only: heave and pitch unchanged (rounding, 1e-10)
    a = _json([*R, "-p", V])[0]
    b = _json([*R, "-p", V, "--set", "k_arb_f=0", "--set", "k_arb_r=0"])[0]
    assert b["body_acceleration_rms"] == pytest.approx(a["body_acceleration_rms"], rel=1e-10)
    assert b["pitch_acceleration_rms"] == pytest.approx(a["pitch_acceleration_rms"], rel=1e-10)
    assert b["roll_acceleration_rms"] != pytest.approx(a["roll_acceleration_rms"], rel=1e-6)


def test_motion_ratio_is_read(sedan):
    d, _ = _json([*R, "-p", V, "--set", "motion_ratio_f=0.5"])
    st = vehicle_random_road_statistics(
        Vehicle(sedan.params.with_overrides({"motion_ratio_f": 0.5}), "full"), "C", 20.0
    )
    assert d["power_motor_w"] == pytest.approx(st.power_motor_w, rel=1e-12)
    assert d["power_motor_w"] != pytest.approx(_json([*R, "-p", V])[0]["power_motor_w"], rel=1e-3)


def test_class_scaling_quarter_and_vehicle():
    # G0 quadruples per class (theory §2): every variance ×4, every power ×4, RMS ×2 (linear model: 1e-12)
    for extra in ([], ["-p", V]):
        c = _json(["random", "-c", "C", "-u", "20", *extra])[0]
        d = _json(["random", "-c", "D", "-u", "20", *extra])[0]
        assert d["power_motor_w"] == pytest.approx(4 * c["power_motor_w"], rel=1e-12)
        assert d["body_acceleration_rms"] == pytest.approx(2 * c["body_acceleration_rms"], rel=1e-12)


@pytest.mark.parametrize("extra", [[], ["-p", V], ["-p", "wang_hybrid"], ["-p", "li2019_rig"]])
def test_very_slow_speed_answers_finite(extra):
    d, _ = _json(["random", "-c", "A", "-u", "0.001", *extra])
    assert math.isfinite(d["body_acceleration_rms"]) and d["body_acceleration_rms"] >= 0.0


# ---------------------------------------------------------------- warnings
WARNED = [
    (["random", "-c", "H", "-u", "40", "-p", V], "exceeds the static load"),
    ([*R, "--set", "c_t=100"], "tire-damping power"),
    ([*R, "-p", "wang_hybrid"], "tire-damping power"),
    ([*R, "-p", V, "--set", "c_t_f=200", "--set", "c_t_r=200"], "tire-damping power"),
    (["random", "-c", "H", "-u", "40"], "exceeds the static load"),
]


@pytest.mark.parametrize("args,needle", WARNED, ids=[" ".join(a) for a, _ in WARNED])
def test_warned(args, needle):
    d, err = _json(args)
    assert any(needle in w for w in d["warnings"]), d["warnings"]
    assert "warning: " in err and needle in err


def test_tire_damping_power_grows_with_the_band_top():
    # band-limited tire damping (theory §2): with c_t > 0 the tire power keeps growing with n_max
    p = parameters("li2019_car", {"c_t": 100.0})
    with pytest.warns(Warning):
        a = random_road_statistics(p, "C", 20.0).power_tire_w
    with pytest.warns(Warning):
        b = random_road_statistics(p, "C", 20.0, band=(0.011, 5.66)).power_tire_w
    assert b > a > 0.0


# ---------------------------------------------------------------- the API
@pytest.mark.parametrize(
    "kw,exc,needle",
    [
        ({"n_points": 100}, SettingsError, "n_points"),
        ({"n_points": True}, SettingsError, "n_points"),
        ({"n_points": 4001.0}, SettingsError, "n_points"),
        ({"band": (1.0, 0.5)}, SettingsError, "band"),
        ({"band": (0.0, 1.0)}, SettingsError, "band"),
        ({"band": "0.01,2.83"}, SettingsError, "band"),
        ({"band": (0.01, 1.0, 2.83)}, SettingsError, "band"),
        ({"band": 2.83}, SettingsError, "band"),
        ({"road_class": 3}, SettingsError, "road_class"),
        ({"road_class": "Q"}, SettingsError, "road_class"),
        ({"tracks": "x"}, SettingsError, "tracks"),
        ({"speed_m_s": float("nan")}, SettingsError, "speed"),
        ({"speed_m_s": -1.0}, SettingsError, "speed"),
        ({"seat_position_m": (1.0, 2.0, 3.0)}, SettingsError, "seat_position_m"),
        ({"seat_position_m": (float("inf"), 0.0)}, SettingsError, "seat x"),
    ],
)
def test_vehicle_api_refusals(sedan, kw, exc, needle):
    args = {"road_class": "C", "speed_m_s": 20.0, **kw}
    with pytest.raises(exc, match=needle):
        vehicle_random_road_statistics(sedan, **args)


def test_vehicle_api_refuses_a_quarter_car():
    with pytest.raises(ParameterError, match="vehicle must be a Vehicle"):
        vehicle_random_road_statistics(QuarterCar.from_preset("li2019_car"), "C", 20.0)


def test_vehicle_api_lower_case_class(sedan):
    a = vehicle_random_road_statistics(sedan, "c", 20.0)
    assert a.road_class == "C" and a.power_motor_w == pytest.approx(
        vehicle_random_road_statistics(sedan, "C", 20.0).power_motor_w, rel=1e-15
    )


@pytest.mark.parametrize(
    "kw,exc,needle",
    [
        ({"n_points": 10**7}, SettingsError, "n_points"),
        ({"n_points": 50}, SettingsError, "n_points"),
        ({"band": (2.83, 0.011)}, SettingsError, "band"),
        ({"band": (0.01, 1.0, 2.83)}, SettingsError, "band"),
        ({"road_class": 7}, SettingsError, "road class"),
        ({"speed_m_s": 0.0}, SettingsError, "speed"),
    ],
)
def test_quarter_api_refusals(kw, exc, needle):
    args = {"road_class": "C", "speed_m_s": 20.0, **kw}
    with pytest.raises(exc, match=needle):
        random_road_statistics(QuarterCar.from_preset("li2019_car").params, **args)


def test_quarter_api_refuses_a_vehicle(sedan):
    with pytest.raises(ParameterError, match="SuspensionParameters"):
        random_road_statistics(sedan, "C", 20.0)


def test_quarter_designs_are_each_single_design():
    # the vectorised path (one grid for all, a refined grid where a design needs it) equals one call per design
    # (same nodes for resolved designs; the lightly damped one is refined either way): 1e-10
    d = {
        "m_s": np.array([300.0, 300.0, 400.0]),
        "m_u": 40.0,
        "k_s": 2e4,
        "k_t": 2e5,
        "c_s": np.array([1000.0, 3.0, 500.0]),
        "c_e": 0.0,
        "c_t": np.array([0.0, 50.0, 0.0]),
    }
    many = spectral_statistics(d, "C", 20.0)
    base = parameters("li2019_car_passive", {})
    for i in range(3):
        p = base.with_overrides({"m_s": d["m_s"][i], "m_u": 40.0, "k_s": 2e4, "k_t": 2e5, "c_s": d["c_s"][i]})
        p = p.with_overrides({"c_t": float(d["c_t"][i])})
        one = spectral_statistics(p, "C", 20.0)
        for k in ("body_acceleration_rms", "power_damper_w", "tire_load_rms"):
            assert many[k][i] == pytest.approx(one[k], rel=1e-6), (i, k)


def test_quarter_designs_non_finite_refused():
    with pytest.raises(ParameterError, match="non-finite"):
        spectral_statistics({"m_s": np.array([300.0, np.nan]), "m_u": 40.0, "k_s": 2e4, "k_t": 2e5}, "C", 20.0)


def test_quarter_designs_undamped_named():
    with pytest.raises(ParameterError, match="design 1"):
        spectral_statistics(
            {"m_s": 300.0, "m_u": 40.0, "k_s": 2e4, "k_t": 2e5, "c_s": np.array([1000.0, 0.0])}, "C", 20.0
        )


def test_vehicle_designs_ragged_refused(sedan):
    with pytest.raises(SettingsError, match="one length"):
        vehicle_spectral_statistics({"c_e_f": np.ones(3) * 1000, "c_e_r": np.ones(2) * 1000}, sedan, "C", 20.0)


def test_vehicle_designs_unknown_name(sedan):
    with pytest.raises(ParameterError, match="unknown vehicle parameter"):
        vehicle_spectral_statistics({"c_e": np.ones(2)}, sedan, "C", 20.0)


def test_vehicle_designs_undamped_named(sedan):
    with pytest.raises(ParameterError, match="design 1"):
        vehicle_spectral_statistics({"c_e_f": np.array([1000.0, 0.0]), "c_s_f": np.array([0.0, 0.0])}, sedan, "C", 20.0)


def test_vehicle_designs_swept_wheelbase_and_tracks(sedan):
    # per-design geometry (own delays and coherence per design) equals one call per design (201 points: rounding)
    d = {"l_f": np.array([1.1, 1.4]), "w_f": np.array([1.45, 1.7])}
    many = vehicle_spectral_statistics(d, sedan, "C", 20.0)
    for i in range(2):
        v = Vehicle(sedan.params.with_overrides({"l_f": d["l_f"][i], "w_f": d["w_f"][i]}), "full")
        one = vehicle_spectral_statistics({}, v, "C", 20.0)
        assert many["roll_acceleration_rms"][i] == pytest.approx(one["roll_acceleration_rms"][0], rel=1e-12)
        assert many["power_motor_w"][i] == pytest.approx(one["power_motor_w"][0], rel=1e-12)


def test_zero_designs(sedan):
    out = vehicle_spectral_statistics({"c_e_f": np.array([])}, sedan, "C", 20.0)
    assert out["power_motor_w"].shape == (0,)


@pytest.mark.parametrize(
    "kw,needle",
    [
        ({"band": (0.01, 1.0, 2.83)}, "band"),
        ({"band": "ab"}, "band"),
        ({"n_points": 100_002}, "n_points"),
        ({"model": "quarter"}, "model"),
        ({"tracks": "none"}, "tracks"),
        ({"road_class": None}, "road_class"),
        ({"seat_position_m": (0.0, 0.3), "model": "half"}, "has no roll"),
    ],
)
def test_vehicle_designs_settings_refused(sedan, kw, needle):
    args = {"road_class": "C", "speed_m_s": 20.0, **kw}
    with pytest.raises(SettingsError, match=needle):
        vehicle_spectral_statistics({"c_e_f": np.ones(2) * 1000}, sedan, **args)
