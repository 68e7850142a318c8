"""Torque tracking quality of the harvesting chain (issue 13, theory §10): ``torque_tracking_error_rms_nm`` and
``torque_tracking_error_relative`` in the chain's result, and the li2019_rig preset's DC link chosen for tracking."""

import math

import numpy as np
import pytest

from cli_helpers import run_json
from regensus.harvesting.chain import simulate_harvester
from regensus.harvesting.references import ConstantDamping
from regensus.harvesting.result import HarvestResult
from regensus.mechanics.quarter_car import QuarterCar
from regensus.parameters.presets import electrical_parameters
from regensus.roads import Sine


def synthetic(fidelity: str, t: np.ndarray, ref: np.ndarray, act: np.ndarray) -> HarvestResult:
    """A result holding only the signals the tracking error reads, its window the whole record."""
    sig = {"t_s": t, "torque_ref": ref, "torque_act": act}
    return HarvestResult(fidelity, sig, {}, (float(t[0]), float(t[-1]) + (t[1] - t[0])), 0.9)


def test_tracking_error_of_a_known_ripple():
    # oracle: T_brake = T_ref + 0.1 sin(50·2πt) over whole periods has RMS error 0.1/√2 and RMS T_ref 1/√2,
    # so the relative error is 0.1 (closed form; sampled on whole periods the discrete means are exact to 1e-12)
    t = np.arange(10000) / 10000.0
    ref = np.sin(2 * np.pi * 2 * t)
    r = synthetic("switched", t, ref, -(ref + 0.1 * np.sin(2 * np.pi * 50 * t)))
    assert r.torque_tracking_error_rms == pytest.approx(0.1 / math.sqrt(2), rel=1e-12)
    assert r.torque_tracking_error_relative == pytest.approx(0.1, rel=1e-12)


def test_averaged_rows_pair_the_reference_at_the_row_middle():
    # oracle: a ramp reference recorded at row starts and a torque that tracks it exactly, recorded as row means
    # (the mean of a ramp over a row is its value at the row's middle), has zero error (1e-12 of the reference);
    # read as the switched layout (the start value held) the same record has the error of half a row's rise
    t = np.arange(200) * 1e-3
    ref = 3.0 * t
    act = -3.0 * (t + 0.5e-3)
    avg = synthetic("averaged", t, ref, act)
    err = avg.torque_tracking_error()[1]
    assert np.max(np.abs(err[:-1])) < 1e-12 * np.max(ref)
    assert synthetic("switched", t, ref, act).torque_tracking_error_rms == pytest.approx(1.5e-3, rel=1e-9)


def test_zero_reference_has_no_relative_error():
    # a fixed duty asks for no torque: the relative error is undefined and reported as None, not NaN
    t = np.arange(100) * 1e-4
    r = synthetic("switched", t, np.zeros(100), np.full(100, -0.2))
    assert r.torque_tracking_error_rms == pytest.approx(0.2, rel=1e-12)  # oracle: a constant 0.2 N·m error
    assert r.torque_tracking_error_relative is None


def rig_run(**elec) -> HarvestResult:
    car = QuarterCar.from_preset("li2019_rig")
    el = electrical_parameters("li2019_rig", elec)
    return simulate_harvester(car, el, Sine(0.008, 2.0), ConstantDamping(1000.0), 3.0)


def test_issue_measurement_and_the_dc_link_trend():
    # issue 22: the preset's DC link (22 µF, chosen by the rule of theory §3.3) with the current loop tracks at 2 Hz,
    # 8 mm, 1000 N·s/m: relative error <= 0.15 (measured 0.056; main's PI on 470 µF had 0.553); the old 470 µF with
    # the same controller holds v_dc flat so the bridge conducts in pulses: more than 2.5× worse (measured 0.158 with
    # the 6-pulse feedforward, which moves the large link too; 0.50 without it)
    preset = rig_run()
    assert preset.torque_tracking_error_relative <= 0.15
    large = rig_run(C_in=470e-6)
    assert large.torque_tracking_error_relative > 2.5 * preset.torque_tracking_error_relative


def test_cli_reports_both_keys():
    out = run_json(
        "simulate",
        "--preset",
        "li2019_rig",
        "--road",
        "sine:2:0.008",
        "--control",
        "constant:1000",
        "--duration",
        "1.5",
    )
    # the relative error is the absolute over RMS T_ref (0.17 N·m at 2 Hz: T_ref = c ω / G², 10 % bound)
    assert 0.0 < out["torque_tracking_error_relative"] < 1.0
    ratio = out["torque_tracking_error_rms_nm"] / out["torque_tracking_error_relative"]
    assert ratio == pytest.approx(0.17, rel=0.1)
    drive = run_json(
        "simulate",
        "--preset",
        "li2019_rig",
        "--drive",
        "constant-speed:64",
        "--control",
        "fixed-duty:0.4",
        "--duration",
        "0.2",
    )
    assert drive["torque_tracking_error_relative"] is None  # no reference to track
