"""Hostile pass of the corners engine's API (regensus.mechanics.vehicle_nonlinear.simulate_vehicle_nonlinear).

Each case: the call's arguments and the outcome — a clean refusal (the error type, a message substring, one line),
a warning substring, or a run with a checked value.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from regensus.errors import ParameterError, PlausibilityWarning, SettingsError
from regensus.mechanics.control_laws import DampingLaw, parse_law
from regensus.mechanics.quarter_car import QuarterCar
from regensus.mechanics.vehicle import Vehicle
from regensus.mechanics.vehicle_nonlinear import simulate_vehicle_nonlinear
from regensus.roads.deterministic import Bump, Sine
from regensus.roads.iso8608 import ISO8608Road

BUMP = Bump(0.02, 2.0, 10.0, 0.1)
SKY = DampingLaw("skyhook", (2000.0,))


def _car(**over):
    return Vehicle.from_preset("generic_sedan", **over)


def _qc(**over):
    return QuarterCar.from_preset("li2019_car", **over)


def _call(system=None, road=BUMP, duration=0.5, rate=1000.0, **kw):
    return simulate_vehicle_nonlinear(_car() if system is None else system, road, duration, rate, **kw)


# (id, thunk, error type, message substring)
REFUSALS = [
    ("system str", lambda: _call("generic_sedan"), ParameterError, "QuarterCar or a Vehicle"),
    ("system None", lambda: simulate_vehicle_nonlinear(None, BUMP, 0.5), ParameterError, "QuarterCar or a Vehicle"),
    ("system number", lambda: _call(3.0), ParameterError, "got float"),
    ("system params", lambda: _call(_qc().params), ParameterError, "got SuspensionParameters"),
    ("road str vehicle", lambda: _call(road="iso:C:20"), SettingsError, "road must be a Road"),
    ("road None vehicle", lambda: _call(road=None), SettingsError, "road must be a Road"),
    ("road array vehicle", lambda: _call(road=np.zeros(10)), SettingsError, "road must be a Road"),
    ("road str quarter", lambda: _call(_qc(), road="sine:3:0.01"), SettingsError, "road must be a Road"),
    ("duration 0", lambda: _call(duration=0.0), SettingsError, "duration"),
    ("duration negative", lambda: _call(duration=-1.0), SettingsError, "duration"),
    ("duration nan", lambda: _call(duration=math.nan), SettingsError, "duration"),
    ("duration inf", lambda: _call(duration=math.inf), SettingsError, "duration"),
    ("duration str", lambda: _call(duration="1"), SettingsError, "duration"),
    ("duration bool", lambda: _call(duration=True), SettingsError, "duration"),
    ("duration quarter 0", lambda: _call(_qc(), duration=0.0), SettingsError, "duration"),
    ("rate 0", lambda: _call(rate=0.0), SettingsError, "sample rate"),
    ("rate negative", lambda: _call(rate=-100.0), SettingsError, "sample rate"),
    ("rate nan", lambda: _call(rate=math.nan), SettingsError, "sample rate"),
    ("rate below Nyquist", lambda: _call(rate=10.0, duration=2.0), SettingsError, "Hz"),
    ("too many samples", lambda: _call(duration=1e9), SettingsError, "samples"),
    ("law str", lambda: _call(law="skyhook:2500"), SettingsError, "law must be a DampingLaw"),
    ("law number", lambda: _call(law=2500.0), SettingsError, "law must be a DampingLaw"),
    ("law dict unknown corner", lambda: _call(law={"xx": SKY}), SettingsError, "unknown corner(s) 'xx'"),
    ("law dict half names", lambda: _call(law={"f": SKY}), SettingsError, "fl, fr, rl, rr"),
    ("law dict full names on half", lambda: _call(_car().half(), law={"fl": SKY}), SettingsError, "are f, r"),
    ("law dict bad value", lambda: _call(law={"fl": "skyhook"}), SettingsError, "law must be a DampingLaw"),
    ("law dict quarter", lambda: _call(_qc(), law={"fl": SKY}), SettingsError, "are qc"),
    ("tracks on quarter", lambda: _call(_qc(), tracks="isotropic"), SettingsError, "a quarter car has one"),
    ("tracks garbage", lambda: _call(road=ISO8608Road("C", 20.0), tracks="sideways"), SettingsError, "tracks"),
    ("tracks on a bump", lambda: _call(tracks="independent"), SettingsError, "drop tracks"),
    ("tracks on a sine", lambda: _call(road=Sine(0.01, 2.0), tracks="identical"), SettingsError, "drop tracks"),
    ("rtol 0", lambda: _call(rtol=0.0), SettingsError, "rtol"),
    ("rtol 1", lambda: _call(rtol=1.0), SettingsError, "rtol"),
    ("rtol nan", lambda: _call(rtol=math.nan), SettingsError, "rtol"),
    ("rtol str", lambda: _call(rtol="tight"), SettingsError, "rtol"),
    ("rtol tiny", lambda: _call(rtol=1e-20), SettingsError, "rtol"),
    ("x0 short", lambda: _call(x0=[0.0] * 3), SettingsError, "x0 must be 14 finite numbers"),
    ("x0 nan", lambda: _call(x0=[math.nan] * 14), SettingsError, "x0 must be 14"),
    ("x0 quarter long", lambda: _call(_qc(), x0=[0.0] * 14), SettingsError, "x0 must be 4"),
    ("x0 str", lambda: _call(x0="zero"), SettingsError, "x0"),
    ("tdf on vehicle", lambda: _call(tire_damping_frequency=5.0), SettingsError, "drop it"),
    (
        "rectifier on vehicle",
        lambda: _call(_car(transmission_f="rectifier", lead_f=0.01, J_M_f=1e-4)),
        ParameterError,
        "transmission_f = 'rectifier' is not modelled",
    ),
    (
        "rectifier on quarter",
        lambda: _call(_qc(transmission="rectifier")),
        ParameterError,
        "transmission = 'rectifier' is not modelled",
    ),
    (
        # a lossy screw runs on a vehicle since issue 21 (tests/test_corners_nonlinear.py); with a law it is refused
        "lossy screw with a law on vehicle",
        lambda: _call(_car(eta_screw_fwd_r=0.9, lead_r=0.01, J_M_r=1e-4), law=parse_law("skyhook:2500")),
        SettingsError,
        "corner rl: a semi-active law with eta_screw_fwd_r/eta_screw_back_r < 1 is not modelled",
    ),
    ("tire law on vehicle", lambda: _call(_car(c_t_r="law")), ParameterError, "c_t_r = 'law'"),
    (
        "too stiff friction",
        lambda: _call(_car(F_c_f=2000.0, friction_smoothing_m_s_f=1e-5)),
        SettingsError,
        "steps per sample",
    ),
    (
        "bidirectional law grows unstable",
        lambda: _call(
            _qc(),
            road=ISO8608Road("C", 20.0, seed=1),
            duration=60.0,
            law=parse_law("skyhook:2500", -3000.0, 3000.0, bidirectional=True),
        ),
        SettingsError,
        "made the car unstable",
    ),
    (
        "too stiff names the corner",
        lambda: _call(_car(F_c_r=2000.0, friction_smoothing_m_s_r=1e-5)),
        SettingsError,
        "corner rl",
    ),
]


@pytest.mark.parametrize(("thunk", "error", "text"), [c[1:] for c in REFUSALS], ids=[c[0] for c in REFUSALS])
def test_refusals(thunk, error, text):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlausibilityWarning)
        with pytest.raises(error) as e:
            thunk()
    msg = str(e.value)
    assert text in msg
    assert "\n" not in msg  # one line


def test_rectifier_needs_its_generator_first():
    """The parameters' own check comes first (a rectifier without a generator), naming the axle."""
    with pytest.raises(ParameterError, match="front corner"):
        _car(transmission_f="rectifier")


WARNINGS = [
    (
        "tire lifts, names the corner",
        dict(system=_car(), road=Bump(0.15, 1.0, 20.0, 0.1)),
        "corner fl: the dynamic tire load",
    ),
    (
        "stroke beyond travel",
        dict(system=_car(), road=Bump(0.25, 3.0, 5.0, 0.1), duration=1.5),
        "suspension stroke reaches",
    ),
    (
        "band-limited tire damping, as the linear car",
        dict(system=_car(c_t_f=200.0, c_t_r=200.0), road=ISO8608Road("C", 20.0, seed=1), duration=1.0),
        "is set by the top of the road's band",
    ),
    ("quarter tire lifts", dict(system=_qc(F_c=20.0), road=Bump(0.15, 1.0, 20.0, 0.1)), "the dynamic tire load"),
]


@pytest.mark.parametrize(("kw", "text"), [c[1:] for c in WARNINGS], ids=[c[0] for c in WARNINGS])
def test_warnings(kw, text):
    with pytest.warns(PlausibilityWarning) as rec:
        _call(**kw)
    assert any(text in str(w.message) for w in rec), [str(w.message) for w in rec]


def test_result_accessors_refuse_unknown_names():
    r = _call(_car(F_c_f=10.0))
    with pytest.raises(SettingsError, match="the corners are fl, fr, rl, rr"):
        r.index("front")
    with pytest.raises(SettingsError, match="element must be one of"):
        r.power("spring")


# runs that must work, each with a checked value
def test_law_dict_none_and_empty_are_the_constant():
    """{} and {corner: None} are the constant c_e: the same run as no law (same steps, same energies, 1e-12)."""
    v = _car(F_c_f=10.0, c_e_f=500.0)
    a = _call(v)
    for law in ({}, {"fl": None}):
        b = _call(v, law=law)
        assert b.steps == a.steps
        np.testing.assert_allclose(b.ledger.dissipated_motor_j, a.ledger.dissipated_motor_j, rtol=1e-12)


def test_law_on_one_corner_only():
    """A law on fl only: fl's EM damping follows it, the other corners keep c_e = 0 (their EM energy exactly 0)."""
    r = _call(_car(F_c_f=10.0), law={"fl": SKY})
    assert float(r.ledger.dissipated_motor_j[0]) > 0.0
    assert np.all(r.ledger.dissipated_motor_j[1:] == 0.0)
    assert float(np.max(r.em_damping[:, 0])) <= SKY.c_max and float(np.min(r.em_damping[:, 0])) >= SKY.c_min


def test_quarter_car_tire_law_with_frequency():
    """The quarter car's c_t(f) law frozen at a frequency runs, its ledger closing (1e-6)."""
    r = _call(_qc(c_t="law", F_c=10.0), tire_damping_frequency=10.0)
    assert r.ledger.relative_residual < 1e-6 and float(r.ledger.dissipated_tire_j[0]) > 0.0


def test_summary_and_dataframe_keys():
    r = _call(_car(F_c_f=10.0, F_c_r=10.0), law=SKY)
    s = r.summary()
    assert set(s["corners"]) == {"fl", "fr", "rl", "rr"}
    total = sum(s["corners"][c]["power_friction_mean_w"] for c in s["corners"])
    assert s["power_friction_mean_w"] == pytest.approx(total, rel=1e-12)
    assert s["corners"]["fl"]["law"].startswith("skyhook")
    df = r.to_dataframe()
    assert "force_friction_fl_n" in df.columns and len(df) == r.time_s.size


def test_sine_road_drives_every_corner_in_phase():
    """A road given in time has no speed: every corner the same input (a four-post rig)."""
    r = _call(_car(F_c_f=10.0), road=Sine(0.01, 2.0), duration=0.5)
    assert np.all(r.road_m == r.road_m[:, :1])


def test_independent_tracks_roll():
    r = _call(_car(F_c_f=10.0), road=ISO8608Road("C", 20.0, seed=4), tracks="independent", duration=0.5)
    assert float(np.max(np.abs(r.states[:, 2]))) > 1e-6  # roll excited
    assert r.ledger.relative_residual < 1e-6


def test_semiactive_keys_of_a_bidirectional_law():
    """A bidirectional skyhook (c_min < 0) on a damped car: per corner the energy it spent (trapezoid of the
    motor's negative power) is > 0, harvested − spent is the ledger's net EM energy (1e-12), and the total is the
    corners' sum; passive hardware spends exactly 0."""
    v = _car(c_s_f=1500.0, c_s_r=1500.0)
    r = _call(v, duration=1.0, law=DampingLaw("skyhook", (2000.0,), c_min=-500.0, bidirectional=True))
    s = r.summary()
    fl = s["corners"]["fl"]
    assert fl["energy_spent_j"] > 0.0 and fl["power_motor_min_w"] < 0.0
    assert fl["energy_harvested_j"] - fl["energy_spent_j"] == pytest.approx(fl["net_energy_j"], rel=1e-12)
    assert fl["net_energy_j"] == pytest.approx(float(r.ledger.dissipated_motor_j[0]), rel=1e-12)
    assert s["energy_spent_j"] == pytest.approx(sum(s["corners"][c]["energy_spent_j"] for c in r.corners), rel=1e-12)
    passive = _call(v, duration=1.0, law=SKY).summary()
    assert passive["energy_spent_j"] == 0.0 and passive["self_powered"] is True
