"""Fifth hostile pass (issue 21, helper C): the harvesting chain at every corner of a vehicle, through the API
(simulate_vehicle_chain, CornerRoads, Vehicle.electrical, the preset) and the route command.

Each API case is a call and its expected outcome: a one-line refusal of the named type holding a substring, or a
run whose result is checked against an oracle (the ledgers' conservation of energy, the per-corner sums, the
references' closed form T_ref = ω C / G²). Each CLI case is arguments run in-process with typer's runner: exit 0
with checked keys and values, or exit 2 with exactly one stderr line holding a substring and no traceback.
"""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest
from typer.testing import CliRunner

from regensus.cli import app
from regensus.errors import ParameterError, PresetError, SettingsError
from regensus.harvesting.corners_chain import CornerRoads, simulate_vehicle_chain
from regensus.harvesting.drives import ConstantSpeed
from regensus.harvesting.guards import AVERAGED_LEDGER_BOUND
from regensus.harvesting.references import ConstantDamping, FixedDuty, PiecewiseDamping
from regensus.mechanics.quarter_car import QuarterCar
from regensus.mechanics.vehicle import Vehicle
from regensus.parameters.electrical import make_electrical
from regensus.parameters.presets import electrical_parameters
from regensus.roads import ISO8608Road
from regensus.roads.deterministic import Bump, Sine

EL = electrical_parameters("li2019_rig")
SINE = Sine(0.01, 2.0)
runner = CliRunner()


def _car(model="full", **overrides):
    return Vehicle.from_preset("generic_sedan_chain", model, **overrides)


def _run(vehicle=None, road=SINE, duration=0.3, **kw):
    kw.setdefault("control", "constant:1000")
    return simulate_vehicle_chain(_car() if vehicle is None else vehicle, road, duration, **kw)


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


# ============================================================================ refusals (API)
REFUSALS = [
    # (id, call, exception type, substring)
    ("vehicle-str", lambda: simulate_vehicle_chain("generic_sedan_chain", SINE, 1.0, control="constant:1"),
     ParameterError, "must be a Vehicle or a QuarterCar"),
    ("vehicle-none", lambda: simulate_vehicle_chain(None, SINE, 1.0, control="constant:1"), ParameterError,
     "got None"),
    ("no-chain", lambda: _run(Vehicle.from_preset("generic_sedan_emd")), ParameterError, "no harvesting chain"),
    ("qc-no-electrical", lambda: _run(QuarterCar.from_preset("li2019_rig")), ParameterError, "no harvesting chain"),
    ("road-str", lambda: _run(road="iso:C:20"), SettingsError, "road must be a Road (regensus.roads), got a str"),
    ("road-none", lambda: _run(road=None), SettingsError, "road must be a Road (regensus.roads), got None"),
    ("road-dyno", lambda: _run(road=ConstantSpeed(50.0)), SettingsError, "a vehicle runs on a road"),
    ("duration-nan", lambda: _run(duration=math.nan), SettingsError, "duration must be finite"),
    ("duration-inf", lambda: _run(duration=math.inf), SettingsError, "duration must be finite"),
    ("duration-neg", lambda: _run(duration=-1.0), SettingsError, "duration must be finite and > 0"),
    ("duration-zero", lambda: _run(duration=0.0), SettingsError, "> 0"),
    ("duration-str", lambda: _run(duration="10"), SettingsError, "duration must be a number"),
    ("duration-bool", lambda: _run(duration=True), SettingsError, "duration must be a number"),
    ("duration-tiny", lambda: _run(duration=1e-6), SettingsError, "at least two steps"),
    ("duration-huge", lambda: _run(duration=1e9), SettingsError, "shorten the run"),
    ("control-none", lambda: _run(control=None), SettingsError, "constant reference or a semi-active law"),
    ("control-number", lambda: _run(control=1000), SettingsError, "constant reference or a semi-active law"),
    ("control-negative", lambda: _run(control="constant:-5"), SettingsError, "corner fl: reference damping must be"),
    ("control-nan", lambda: _run(control="constant:nan"), SettingsError, "reference damping must be finite"),
    ("control-garbage", lambda: _run(control="bogus:1"), SettingsError, "cannot read control"),
    ("control-fixed-duty", lambda: _run(control="fixed-duty:0.3"), SettingsError, "fixed duty"),
    ("control-fixed-duty-obj", lambda: _run(control=FixedDuty(0.3)), SettingsError, "quarter car"),
    ("control-piecewise", lambda: _run(control=PiecewiseDamping((0.0, 0.1), (100.0, 200.0))), SettingsError,
     "piecewise"),
    ("control-missing-corner", lambda: _run(control={"fl": "constant:1", "fr": "constant:1", "rl": "constant:1"}),
     SettingsError, "no control for rr"),
    ("control-extra-corner", lambda: _run(control={c: "constant:1" for c in ("fl", "fr", "rl", "rr", "xx")}),
     SettingsError, "unknown corner(s) xx"),
    ("control-not-corners", lambda: _run(control={"front": "constant:1"}), SettingsError,
     "a mapping of the corners (fl, fr, rl, rr)"),
    ("control-zero-iso", lambda: _run(road=ISO8608Road("C", 20.0, seed=1), control="constant:0"), SettingsError,
     "corner fl: constant:0 on a random road"),
    ("control-zero-iso-tracks", lambda: _run(road=ISO8608Road("C", 20.0, seed=1), control="constant:0",
                                             tracks="isotropic"), SettingsError, "constant:0 on a random road"),
    ("electrical-str", lambda: _run(electrical="li2019_rig"), ParameterError,
     "electrical must be ElectricalParameters"),
    ("electrical-dict", lambda: _run(electrical={"r_s": 1.2, "L_s": 3e-3}), SettingsError,
     "electrical is one for every corner or a mapping of the corners"),
    ("electrical-missing", lambda: _run(electrical={"fl": EL}), SettingsError, "no electrical for fr"),
    ("tracks-sine", lambda: _run(tracks="isotropic"), SettingsError, "read for an ISO 8608 road only"),
    ("tracks-bogus", lambda: _run(road=ISO8608Road("C", 20.0, seed=1), tracks="bogus"), SettingsError,
     "tracks must be one of"),
    ("tracks-int", lambda: _run(road=ISO8608Road("C", 20.0, seed=1), tracks=5), SettingsError, "tracks must be one of"),
    ("tracks-quarter", lambda: simulate_vehicle_chain(QuarterCar.from_preset("li2019_rig"),
                                                       ISO8608Road("C", 20.0, seed=1), 1.0, control="constant:1000",
                                                       electrical=EL, tracks="isotropic"),
     SettingsError, "not read by a quarter car"),
    ("step-long", lambda: _run(step_s=1.0), SettingsError, "between 1 µs and 2 ms"),
    ("step-str", lambda: _run(step_s="0.1"), SettingsError, "averaged step must be a number"),
    ("step-nan", lambda: _run(step_s=math.nan), SettingsError, "between 1 µs and 2 ms"),
    ("step-too-long-for-modes", lambda: _run(step_s=1e-3), SettingsError, "too fast for the averaged step"),
    ("record-zero", lambda: _run(record_every_s=0.0), SettingsError, "record interval"),
    ("record-long", lambda: _run(record_every_s=5.0), SettingsError, "record interval"),
    ("record-str", lambda: _run(record_every_s="x"), SettingsError, "record interval must be a number"),
    ("progress-str", lambda: _run(progress="yes"), SettingsError, "progress must be True or False"),
    ("stops-rear", lambda: _run(_car(stroke_max_r=0.05)), ParameterError, "corner rl: "),
    ("ct-law-front", lambda: _run(_car(c_t_f="law")), SettingsError,
     "corner fl: the harvesting chain takes a constant c_t"),
    ("road-too-fast", lambda: _run(road=Sine(0.001, 2000.0)), SettingsError, "the road has content up to"),
    ("cornerroads-columns", lambda: _run(road=CornerRoads(np.arange(10) * 0.1, np.zeros((10, 2)))), SettingsError,
     "2 column(s), the vehicle 4 corners"),
    ("cornerroads-nan", lambda: CornerRoads(np.arange(3.0), np.array([0.0, np.nan, 0.0])), SettingsError, "finite"),
    ("cornerroads-time", lambda: CornerRoads(np.array([0.0, 1.0, 1.0]), np.zeros(3)), SettingsError,
     "strictly increasing"),
    ("vehicle-electrical-type", lambda: Vehicle(_car().params, electrical="li2019_rig"), ParameterError,
     "Vehicle electrical must be ElectricalParameters"),
    ("preset-quarter-as-vehicle", lambda: Vehicle.from_preset("li2019_rig"), PresetError, "is a quarter car"),
]  # fmt: skip


#: refusals about the whole run, not a corner: their messages name no corner
NOT_A_CORNER = {"road-str", "road-none", "road-dyno", "duration-nan", "duration-inf", "duration-neg", "duration-zero",
                "duration-str", "duration-bool", "tracks-sine", "step-long", "record-zero", "progress-str"}  # fmt: skip


@pytest.mark.parametrize("case", REFUSALS, ids=[c[0] for c in REFUSALS])
def test_refused_in_one_line(case):
    name, call, exc, needle = case
    with pytest.raises(exc) as info:
        call()
    msg = str(info.value)
    assert needle in msg and "\n" not in msg, msg
    if name in NOT_A_CORNER:
        assert "corner" not in msg, msg


# ============================================================================ runs (API), with oracles
def _ledgers_close(r):
    """Every corner's ledger and the vehicle's close within a tenth of the chain's bound (energy conservation)."""
    assert r.ledger["relative_residual"] < 0.1 * AVERAGED_LEDGER_BOUND
    for res in r.corners.values():
        assert res.ledger["relative_residual"] < 0.1 * AVERAGED_LEDGER_BOUND
    # the vehicle's store row is the corners' (each EMD counted), to rounding (1e-12)
    total = sum(r.emds[c] * x.ledger["store"] for c, x in r.corners.items())
    assert r.ledger["store"] == pytest.approx(total, rel=1e-12)


def _torque_reference(r, corner, C, lead):
    """T_ref = ω C / G² at each row's first step (theory §3.3), 1e-12 of the largest."""
    s = r.corners[corner].signals
    want = s["omega"] * C / (2 * np.pi / lead) ** 2
    assert np.max(np.abs(s["torque_ref"] - want)) <= 1e-12 * max(np.max(np.abs(want)), 1e-300)


def _ok_friction():
    r = _run(_car(F_c_f=20.0), duration=0.5)
    _ledgers_close(r)
    assert r.corners["fl"].ledger["friction"] > 0 and r.corners["rl"].ledger["friction"] == 0.0


def _ok_half():
    r = _run(_car("half"), duration=0.5)
    _ledgers_close(r)
    assert r.emds == {"f": 2, "r": 2}


def _ok_bump():
    r = _run(road=Bump(0.05, 0.5, 10.0), duration=0.6)  # the rear axle meets it (l_f + l_r)/u later
    _ledgers_close(r)
    e_f, e_r = r.corners["fl"].ledger["road_work"], r.corners["rl"].ledger["road_work"]
    assert e_f > 0 and e_r > 0


def _ok_iso_tracks():
    r = _run(road=ISO8608Road("B", 15.0, seed=2), tracks="independent", duration=0.5)
    _ledgers_close(r)
    # independent tracks: the left and right front roads differ
    assert not np.allclose(r.corners["fl"].signals["x_g"], r.corners["fr"].signals["x_g"])


def _ok_iso_identical():
    r = _run(road=ISO8608Road("B", 15.0, seed=2), duration=0.5)  # default: identical tracks
    np.testing.assert_array_equal(r.corners["fl"].signals["x_g"], r.corners["fr"].signals["x_g"])


def _ok_mapping_objects():
    ctl = {"fl": ConstantDamping(900.0), "fr": "constant:1100", "rl": "constant:700", "rr": ConstantDamping(500.0)}
    r = _run(control=ctl, duration=0.4)
    for c, C in (("fl", 900.0), ("fr", 1100.0), ("rl", 700.0), ("rr", 500.0)):
        _torque_reference(r, c, C, 0.016)


def _ok_skyhook():
    r = _run(control="skyhook:2500", duration=0.3)
    _ledgers_close(r)
    assert r.step_s == pytest.approx(2e-5)  # the law's default step (chain.LAW_STEP_S)


def _ok_max_harvest():
    r = _run(control="max-harvest", duration=0.3)
    _ledgers_close(r)


def _ok_limits():
    el = make_electrical({**EL.model_dump(), "I_max": 3.0})
    r = _run(electrical=el, duration=0.4)
    _ledgers_close(r)
    assert "current_limited" in r.corners["fl"].signals


def _ok_quarter():
    r = simulate_vehicle_chain(QuarterCar.from_preset("li2019_rig"), SINE, 0.5, control="constant:1000",
                               electrical=EL)  # fmt: skip
    _ledgers_close(r)
    assert tuple(r.corners) == ("qc",) and r.model == "quarter"


def _ok_summary_json():
    r = _run(road=ISO8608Road("C", 20.0, seed=1), tracks="isotropic", duration=8.0)
    s = json.loads(json.dumps(r.summary()))
    assert set(s["corners"]) == {"fl", "fr", "rl", "rr"}
    assert s["power_stored_w"] == pytest.approx(sum(c["power_stored_w"] for c in s["corners"].values()), rel=1e-12)
    assert s["power_in_w"] == pytest.approx(sum(c["power_in_w"] for c in s["corners"].values()), rel=1e-12)


def _ok_cornerroads():
    t = np.arange(0.0, 0.5, 1e-3)
    x = 0.005 * np.sin(2 * np.pi * 2.0 * t)
    a = _run(road=CornerRoads(t, np.column_stack([x] * 4)), duration=0.49)
    b = _run(road=Sine(0.005, 2.0), duration=0.49)
    # the same road under every wheel, linear between 1 ms samples: the stored energy within 1e-3 (the linear
    # interpolation's error on a 2 Hz sine at 1 kHz is (πf/fs)²/8 ≈ 5e-6 of the amplitude)
    assert a.energy_stored_j == pytest.approx(b.energy_stored_j, rel=1e-3)


def _ok_electrical_per_corner():
    el2 = make_electrical({**EL.model_dump(), "V_oc": 24.0})
    r = _run(electrical={"fl": EL, "fr": EL, "rl": el2, "rr": el2}, duration=0.3)
    assert r.corners["rl"].signals["v_out"][0] == pytest.approx(24.0)
    assert r.corners["fl"].signals["v_out"][0] == pytest.approx(12.0)


def _ok_vehicle_carries_chain():
    v = _car()
    el = v.electrical  # li2019_rig's chain with the machine's rating added (theory §3.6)
    assert el.model_copy(update={"P_rated": None, "T_rated": None, "omega_max_rated": None}) == EL
    assert v.half().electrical == el and v.with_overrides(m_s=1500.0).electrical == el
    assert Vehicle.from_preset("generic_sedan_emd").electrical is None


def _ok_short_window_names_corner():
    from regensus.errors import ResultCheckError

    r = _run(road=ISO8608Road("C", 20.0, seed=1), duration=2.0)  # the sedan's 0.9 s time constant needs 7.1 s
    _ledgers_close(r)  # the ledgers stay readable
    with pytest.raises(ResultCheckError, match="corner fl .*not in steady state"):
        r.summary()


def _ok_soc_max_warns_per_corner():
    from regensus.errors import PlausibilityWarning

    el = make_electrical({**EL.model_dump(), "soc_max": 0.5, "SOC_0": 0.49, "Q_bat": 0.001})
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always", PlausibilityWarning)
        _run(electrical=el, duration=0.3)
    text = [str(x.message) for x in w if "soc_max" in str(x.message)]
    assert {c for c in ("fl", "fr", "rl", "rr") if any(f"corner {c} " in t for t in text)} == {"fl", "fr", "rl", "rr"}


def _ok_hybrid_within_bounds():
    r = _run(control="hybrid:2000:500", duration=0.3)
    _ledgers_close(r)
    G2 = (2 * np.pi / 0.016) ** 2
    for res in r.corners.values():  # the law's damping T_ref G²/ω within [c_min, c_max] = [0, 1e4] N·s/m
        s = res.signals
        m = np.abs(s["omega"]) > 1.0
        c = s["torque_ref"][m] * G2 / s["omega"][m]
        assert np.all(c >= -1e-9) and np.all(c <= 1e4 * (1 + 1e-12))


RUNS = [
    ("hybrid-within-bounds", _ok_hybrid_within_bounds),
    ("short-window-names-corner", _ok_short_window_names_corner),
    ("soc-max-warns-per-corner", _ok_soc_max_warns_per_corner),
    ("friction-front", _ok_friction),
    ("half-car", _ok_half),
    ("bump", _ok_bump),
    ("iso-independent", _ok_iso_tracks),
    ("iso-identical-default", _ok_iso_identical),
    ("control-mapping-objects", _ok_mapping_objects),
    ("skyhook", _ok_skyhook),
    ("max-harvest", _ok_max_harvest),
    ("limit-i-max", _ok_limits),
    ("quarter-car", _ok_quarter),
    ("summary-json", _ok_summary_json),
    ("corner-roads", _ok_cornerroads),
    ("electrical-per-corner", _ok_electrical_per_corner),
    ("vehicle-carries-chain", _ok_vehicle_carries_chain),
]


@pytest.mark.parametrize("case", RUNS, ids=[c[0] for c in RUNS])
def test_runs(case):
    case[1]()


# ============================================================================ route (CLI)
def _invoke(*args):
    res = runner.invoke(app, [*map(str, args)])
    lines = [ln for ln in res.stderr.strip().splitlines() if ln]
    assert "Traceback" not in res.output, res.output
    return res, lines


@pytest.fixture
def route_files(tmp_path):
    (tmp_path / "iso.toml").write_text(
        'title = "t"\n[[segment]]\nroad_class = "C"\nspeed_m_s = 20\nlength_m = 400\n'
        '[[segment]]\nroad_class = "B"\nspeed_km_h = 36\nlength_km = 0.2\n',
        encoding="utf-8",
    )
    (tmp_path / "trace.csv").write_text("0 0\n1 5\n4 5\n5 0\n", encoding="utf-8")
    (tmp_path / "trace.toml").write_text('[[segment]]\nspeed_trace = "trace.csv"\nroad_class = "C"\n', encoding="utf-8")
    d = np.arange(0.0, 30.0, 0.05)
    np.savetxt(tmp_path / "prof.csv", np.column_stack([d, 0.01 * np.sin(2 * np.pi * d / 5.0)]))
    (tmp_path / "prof.toml").write_text('[[segment]]\nprofile = "prof.csv"\nspeed_m_s = 10\n', encoding="utf-8")
    (tmp_path / "cons.toml").write_text(
        'consumption_wh_per_km = 150\n[[segment]]\nroad_class = "A"\nspeed_m_s = 30\nlength_m = 300\n', encoding="utf-8"
    )
    return tmp_path


def _stored_keys_consistent(d):
    """The route's stored energy is its segments' and its corners' sum; Wh/100 km is 100 E / km (1e-12)."""
    assert d["energy_stored_wh"] == pytest.approx(sum(s["energy_stored_wh"] for s in d["segments"]), rel=1e-12)
    assert d["energy_stored_wh"] == pytest.approx(sum(c["energy_stored_wh"] for c in d["corners"].values()), rel=1e-12)
    assert d["stored_wh_per_100km"] == pytest.approx(100 * d["energy_stored_wh"] / d["distance_km"], rel=1e-12)
    # the batteries get less than the motors absorb (the chain's losses; the ideal EMD's ∫ c_e ṡ² at the same c_e)
    assert 0 < d["energy_stored_wh"] < d["energy_wh"]


def test_route_iso_chain(route_files):
    res, _ = _invoke("route", route_files / "iso.toml", "--preset", "generic_sedan_chain", "--json")
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    _stored_keys_consistent(d)
    # the existing keys stay, and equal generic_sedan_emd's (the same linear car): 1e-12
    res2, _ = _invoke("route", route_files / "iso.toml", "--preset", "generic_sedan_emd", "--json")
    d2 = json.loads(res2.stdout)
    assert "energy_stored_wh" not in d2 and "stored_wh_per_100km" not in d2
    assert d["energy_wh"] == pytest.approx(d2["energy_wh"], rel=1e-12)


@pytest.mark.parametrize("name", ["trace.toml", "prof.toml"])
def test_route_time_domain_chain(route_files, name):
    res, _ = _invoke("route", route_files / name, "--preset", "generic_sedan_chain", "--json")
    assert res.exit_code == 0, res.output
    _stored_keys_consistent(json.loads(res.stdout))


def test_route_half_chain_and_consumption(route_files):
    res, _ = _invoke("route", route_files / "cons.toml", "--preset", "generic_sedan_chain", "--model", "half", "--json")
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert set(d["corners"]) == {"f", "r"} and "consumption_share" in d
    _stored_keys_consistent(d)


ROUTE_REFUSALS = [
    # the spectral statistics refuse the undamped wheel hop before the chain runs
    ("zero-c_e", ["--set", "c_e_f=0"], "give every corner suspension damping"),
    # a chain's electrical name on a vehicle without a chain (on generic_sedan_chain it reaches every corner's chain)
    ("electrical-set", ["--preset", "generic_sedan_emd", "--set", "K_e=0.3"], "electrical-chain parameter(s)"),
    ("bad-model", ["--model", "quarter"], "--model must be full or half"),
    ("unknown-preset", ["--preset", "generic_sedan_chian"], "did you mean generic_sedan_chain"),
]


@pytest.mark.parametrize("case", ROUTE_REFUSALS, ids=[c[0] for c in ROUTE_REFUSALS])
def test_route_refusals(route_files, case):
    _, extra, needle = case
    args = ["route", route_files / "iso.toml", "--json"]
    if "--preset" not in extra:
        args += ["--preset", "generic_sedan_chain"]
    res, lines = _invoke(*args, *extra)
    assert res.exit_code == 2 and len(lines) == 1 and needle in lines[0], (res.exit_code, lines)


def test_route_identical_tracks_equal_sides(tmp_path):
    """Identical tracks: the left and right corners of an axle meet the same road, so their batteries get the
    same energy (to 1e-9: the body's roll stays at rounding level)."""
    p = tmp_path / "r.toml"
    p.write_text(
        'tracks = "identical"\n[[segment]]\nroad_class = "C"\nspeed_m_s = 20\nlength_m = 200\n', encoding="utf-8"
    )
    res, _ = _invoke("route", p, "--preset", "generic_sedan_chain", "--json")
    assert res.exit_code == 0, res.output
    c = json.loads(res.stdout)["corners"]
    assert c["fl"]["energy_stored_wh"] == pytest.approx(c["fr"]["energy_stored_wh"], rel=1e-9)
    assert c["rl"]["energy_stored_wh"] == pytest.approx(c["rr"]["energy_stored_wh"], rel=1e-9)


def test_route_two_track_profile_half(tmp_path):
    d = np.arange(0.0, 20.0, 0.05)
    np.savetxt(
        tmp_path / "p.csv", np.column_stack([d, 0.01 * np.sin(2 * np.pi * d / 5), 0.01 * np.cos(2 * np.pi * d / 4)])
    )
    (tmp_path / "r.toml").write_text('[[segment]]\nprofile = "p.csv"\nspeed_m_s = 8\n', encoding="utf-8")
    for model in ("full", "half"):
        res, _ = _invoke("route", tmp_path / "r.toml", "--preset", "generic_sedan_chain", "--model", model, "--json")
        assert res.exit_code == 0, res.output
        _stored_keys_consistent(json.loads(res.stdout))


def test_route_text_output_has_stored_energy(route_files):
    res, _ = _invoke("route", route_files / "cons.toml", "--preset", "generic_sedan_chain")
    assert res.exit_code == 0 and "energy_stored_wh" in res.stdout and "stored_wh_per_100km" in res.stdout, res.output


def test_route_friction_refused_in_one_line(route_files):
    res, lines = _invoke("route", route_files / "iso.toml", "--preset", "generic_sedan_chain", "--set", "F_c_f=20",
                         "--json")  # fmt: skip
    assert res.exit_code == 2 and len(lines) == 1 and "F_c_f" in lines[0], lines


def test_route_rough_segment_runs_longer(tmp_path):
    """Class E at 30 m/s: the window asks for a longer run than CHAIN_ISO_RUN_S (10 s), and the route gives it."""
    p = tmp_path / "r.toml"
    p.write_text('[[segment]]\nroad_class = "E"\nspeed_m_s = 30\nlength_m = 500\n', encoding="utf-8")
    res, _ = _invoke("route", p, "--preset", "generic_sedan_chain", "--json")
    assert res.exit_code == 0, res.output
    _stored_keys_consistent(json.loads(res.stdout))
