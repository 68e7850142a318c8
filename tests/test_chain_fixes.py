"""Fixes of the harvesting chain found by a hostile user pass (D2, D3, D4, D5, D10) and the averaged energy leak.

Each test fails on the chain before the fix: no warning where I_charge_max is exceeded (D2); a steady-state
refusal asking for a longer run, and a no-power warning blaming the speed, when soc_max stopped the converter
(D3); a relative tracking error above 1 without a warning, and 1.0 while the converter is disabled (D4); a harvester
sweep refusing max-harvest with Python code (D5); a rectifier car on the chain without a clear refusal (D10); the
averaged converter dropping ½ L_f ī² at zero duty (the ledger).
"""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

from regensus.design.sweep import SweepSpec
from regensus.design.sweep.harvester import drive_and_control, harvester_columns, validate_harvester
from regensus.errors import ParameterError, PlausibilityWarning, ResultCheckError, SettingsError
from regensus.harvesting import ConstantDamping, parse_control, simulate_harvester
from regensus.harvesting.references import chain_machine
from regensus.mechanics.quarter_car import QuarterCar
from regensus.parameters.presets import electrical_parameters
from regensus.roads import parse_road

CAR = QuarterCar.from_preset("li2019_rig")
SINE = parse_road("sine:2:0.008")


def rig(fidelity, duration, **el):
    """The hostile user's runs: li2019_rig on the 2 Hz, 8 mm sine at constant 1000 N·s/m, on the 470 µF DC link the
    preset had before issue 22 (its flat v_dc makes the bridge conduct in pulses: the overshoots these messages are
    about; the preset's 22 µF link with the current loop tracks, theory §10.6)."""
    electrical = electrical_parameters("li2019_rig", {"C_in": 470e-6, **el})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PlausibilityWarning)
        r = simulate_harvester(CAR, electrical, SINE, ConstantDamping(1000.0), duration, fidelity=fidelity)
    return r, [str(w.message) for w in caught if issubclass(w.category, PlausibilityWarning)]


def test_charge_limit_exceeded_is_stated_with_its_margin():
    # D2: the cap on the torque reference is a lossless power bound; where the torque overshoots it the mean
    # battery current exceeds I_charge_max (measured 0.119 A), and the run must say by how much and why
    r, notes = rig("averaged", 16.0, I_charge_max=0.1)
    i_bat = r.summary()["battery_current_mean_a"]
    assert i_bat > 0.1  # the reproducer: the limit is exceeded
    note = [n for n in notes if "above I_charge_max = 0.1 A" in n]
    assert len(note) == 1, notes
    # oracle: the stated mean and margin are the summary's own (printed to 4 and 2 significant digits)
    assert f"averages {i_bat:.4g} A" in note[0]
    assert f"{100 * (i_bat / 0.1 - 1):.2g} % above" in note[0]
    assert "lossless power" in note[0] and "overshoots" in note[0]


def test_charge_limit_that_holds_says_nothing():
    # a limit the mean battery current stays under (measured peak 0.65 A row mean) gives no such warning
    r, notes = rig("averaged", 3.0, I_charge_max=1.5)
    assert not any("I_charge_max" in n for n in notes)


def test_soc_max_names_the_full_battery_switched():
    # D3: the window after soc_max is not steady because the converter stopped, not because the run is short
    r, notes = rig("switched", 8.0, soc_max=0.50003)
    with pytest.raises(ResultCheckError) as e:
        r.summary()
    msg = str(e.value)
    # (2.718 s with the 6-pulse feedforward of theory §3.3, 2.73 s before it)
    assert re.search(r"the battery reached soc_max = 0\.50003 at t = 2\.71\d* s: the converter stopped", msg), msg
    assert "raise soc_max or Q_bat, or shorten the run" in msg
    assert "run at least" not in msg


def test_soc_max_names_the_full_battery_averaged():
    # D3 at averaged fidelity: the window is steady (nothing flows) and the no-power warning names soc_max
    r, notes = rig("averaged", 8.0, soc_max=0.50003)
    s = r.summary()
    assert s["power_in_w"] == 0.0  # exact: the converter is disabled through the window
    none = [n for n in notes if "delivers no power" in n]
    assert len(none) == 1 and "soc_max = 0.50003 at t = 2.70" in none[0], notes
    assert "check the speed or stroke" not in none[0]
    # D4: the converter disabled, the controller's reference is zero: no relative error (was 1.0)
    assert s["torque_tracking_error_relative"] is None


def test_tracking_error_is_against_the_clipped_reference():
    # D4: with T_max = 0.05 N·m the recorded reference is the clipped one (both kernels record T_ref after
    # limit_reference), the error is taken against it, and a relative error above 1 is warned about
    free, _ = rig("switched", 16.0)
    r, notes = rig("switched", 16.0, T_max=0.05)
    ref, err = r.torque_tracking_error()
    assert np.max(np.abs(ref)) <= 0.05  # exact: the clip
    # oracle: the error is T_brake − T_ref on the recorded columns (tolerance 0: the same arithmetic)
    m = r.window_rows
    assert np.array_equal(err, -r.signals["torque_act"][m] - r.signals["torque_ref"][m])
    # with the clip the absolute error is of the order of the free run's (measured 0.082 against 0.027 N·m; 0.065
    # against 0.093 before the 6-pulse feedforward of theory §3.3, which smooths the free run on this 470 µF link but
    # not the clipped one, whose DC current of 0.1 A is below the large link's ripple current C_in dv/dt, and the
    # converter cannot draw negative); the relative one is larger because the clipped reference is smaller
    # (measured 1.6; 1.33 before the feedforward, 1.38 with the duty PI before issue 22)
    e_free = free.summary()["torque_tracking_error_rms_nm"]
    assert 0.3 * e_free < r.summary()["torque_tracking_error_rms_nm"] < 4.0 * e_free
    e_rel = r.summary()["torque_tracking_error_relative"]
    assert e_rel > 1.0
    note = [n for n in notes if "does not follow its reference" in n]
    assert len(note) == 1 and f"{e_rel:.3g} of the reference's RMS" in note[0] and "T_max clip" in note[0]


def spec(parameters, control="max-harvest"):
    return SweepSpec.parse(
        {
            "preset": "li2019_rig",
            "analysis": "harvester",
            "design": {"method": "grid", "parameters": parameters},
            "harvester": {"road": "sine:2:0.008", "duration_s": 3.0, "control": control},
        }
    )


def test_max_harvest_runs_in_a_harvester_sweep():
    # D5: the preset's machine gives the reference; each design's own machine (its lead) gives its run's
    s = spec({"lead": {"values": [0.016, 0.02]}})
    validate_harvester(s)
    _, control = drive_and_control(s)
    el = electrical_parameters("li2019_rig", {})
    # oracle: the API's max-harvest on the preset's chain (c_sc/2 = 7794 N·s/m at lead 0.016), exact
    assert control == parse_control("max-harvest", chain_machine(el, 0.016))
    assert control.c_eq == pytest.approx(7794.18, abs=0.01)  # c_sc/2, theory §10.10 (hostile check: 15588/2)
    cols = harvester_columns(s, {"lead": np.array([0.02])}, np.array([0]))
    car = QuarterCar.from_preset("li2019_rig", lead=0.02)
    direct = simulate_harvester(
        car, el, SINE, parse_control("max-harvest", chain_machine(el, 0.02)), 3.0, fidelity="averaged"
    ).summary()
    assert cols["power_in_w"][0] == direct["power_in_w"]  # oracle: the API run on the design's machine, exact


def test_max_harvest_refusals_are_in_user_terms():
    with pytest.raises(SettingsError) as e:
        validate_harvester(spec({"c_ref": {"values": [500.0, 1000.0]}}))
    assert "max-harvest" in str(e.value) and "constant:" in str(e.value)
    with pytest.raises(SettingsError) as e:
        parse_control("max-harvest")
    msg = str(e.value)
    assert "K_e, r_s, R_d" in msg
    assert not re.search(r"\w\(|=\w", msg), msg  # no Python call or keyword argument


def test_rectifier_car_on_the_chain_is_refused_in_chain_terms():
    # D10: the chain's mechanics are linear; the message names the element and the commands that run it
    car = QuarterCar.from_preset("li2019_rig", transmission="rectifier")
    el = electrical_parameters("li2019_rig", {})
    with pytest.raises(ParameterError) as e:
        simulate_harvester(car, el, SINE, ConstantDamping(1000.0), 0.1)
    msg = str(e.value)
    assert msg.startswith("the harvesting chain (--control/--drive) has no transmission = rectifier: drop --control")
    assert "or unset transmission" in msg and "use simulate" not in msg


def test_averaged_ledger_closes_with_the_diode_drain():
    # the averaged converter at zero duty drains ī through the freewheeling diode instead of dropping ½ L_f ī²
    # outside the ledger: constant 3000 on ISO C at 20 m/s (60 s) gave a residual of 7.2e-3, now 6.5e-4
    el = electrical_parameters("li2019_rig", {})
    r = simulate_harvester(CAR, el, parse_road("iso:C:20:1"), ConstantDamping(3000.0), 60.0, fidelity="averaged")
    assert r.ledger["relative_residual"] < 2e-3  # oracle: energy conservation (measured 6.5e-4)
