"""The CLI contract of the half and full car: presets, modes, random (theory §9), each against the API's own
result (a thin layer: the same numbers) and the reductions the API is tested on."""

from __future__ import annotations

import pytest

from cli_helpers import run_error, run_json
from regensus.analysis.vehicle import vehicle_modes, vehicle_random_road_statistics
from regensus.mechanics.vehicle import Vehicle


def test_modes_full_and_half():
    d = run_json("modes", "--preset", "generic_sedan")
    assert d["natural_frequencies_hz"] == sorted(d["natural_frequencies_hz"])
    assert len(d["mode_names"]) == len(d["natural_frequencies_hz"]) == 7
    api = vehicle_modes(Vehicle.from_preset("generic_sedan"))
    assert d["natural_frequencies_hz"] == pytest.approx(api.natural_frequencies_hz.tolist(), rel=1e-15)  # same call
    h = run_json("modes", "--preset", "generic_sedan", "--model", "half")
    assert h["mode_names"] == ["heave", "pitch", "wheel_hop_front", "wheel_hop_rear"]
    q = run_json("modes", "--preset", "li2019_car")
    assert q["mode_names"] == ["body", "wheel_hop"]


def test_modes_set_per_axle_names():
    # oracle: the wheel-hop frequency rises with the front tire stiffness (√k scaling of a wheel on its tire)
    base = run_json("modes", "--preset", "generic_sedan")
    stiff = run_json("modes", "--preset", "generic_sedan", "--set", "k_t_f=400000")
    # (the front wheel's mode rises past the rear's: look it up by name, not by position)
    f_base = dict(zip(base["mode_names"], base["natural_frequencies_hz"]))["wheel_hop_front"]
    f_stiff = dict(zip(stiff["mode_names"], stiff["natural_frequencies_hz"]))["wheel_hop_front"]
    assert f_stiff == pytest.approx(f_base * ((400000 + 25000) / (200000 + 25000)) ** 0.5, rel=0.05)


def test_random_vehicle_keys_and_totals():
    d = run_json(
        "random", "--preset", "generic_sedan_emd", "--road-class", "C", "--speed", "20", "--tracks", "isotropic"
    )
    for k in (
        "body_acceleration_rms",
        "power_absorbed_w",
        "power_motor_w",
        "pitch_acceleration_rms",
        "roll_acceleration_rms",
        "body_acceleration_wk_rms",
        "tire_load_rms",
        "suspension_stroke_rms",
    ):
        assert k in d, k
    assert set(d["corners"]) == {"fl", "fr", "rl", "rr"}
    # the totals are the sums over the corners (definition of the key)
    assert d["power_absorbed_w"] == pytest.approx(sum(c["power_absorbed_w"] for c in d["corners"].values()), rel=1e-14)
    api = vehicle_random_road_statistics(Vehicle.from_preset("generic_sedan_emd"), "C", 20.0, "isotropic")
    assert d["power_motor_w"] == pytest.approx(api.power_motor_w, rel=1e-15)
    half = run_json(
        "random",
        "--preset",
        "generic_sedan_emd",
        "--model",
        "half",
        "--road-class",
        "C",
        "--speed",
        "20",
        "--tracks",
        "identical",
    )
    same = run_json(
        "random", "--preset", "generic_sedan_emd", "--road-class", "C", "--speed", "20", "--tracks", "identical"
    )
    # oracle: identical tracks = the half car (theory §9.1, tested in tests/test_full_car.py); 1e-9 relative
    assert same["power_motor_w"] == pytest.approx(half["power_motor_w"], rel=1e-9)
    q = run_json("random", "--preset", "li2019_car", "--road-class", "C", "--speed", "20")
    assert 0 < q["body_acceleration_wk_rms"] < q["body_acceleration_rms"]


def test_vehicle_refusals_one_line():
    assert "unknown parameter 'k_s'" in run_error("modes", "--preset", "generic_sedan", "--set", "k_s=1")
    assert "--model must be full or half" in run_error("modes", "--preset", "generic_sedan", "--model", "quarter")
    assert "tracks must be one of" in run_error(
        "random", "--preset", "generic_sedan", "--road-class", "C", "--speed", "20", "--tracks", "diagonal"
    )
    assert "--seat must be X,Y" in run_error(
        "random", "--preset", "generic_sedan", "--road-class", "C", "--speed", "20", "--seat", "1"
    )
    assert "is a vehicle" in run_error("harmonic", "--preset", "generic_sedan", "-f", "1", "-a", "0.01")
    d = run_json("presets", "generic_sedan_emd")
    assert d["parameters"]["b_f"]["value"] == pytest.approx(7.4793, rel=1e-4)  # derived, (J_M + J_S)(2π/lead)²
    assert d["parameters"]["b_f"]["source"] == "derived"
