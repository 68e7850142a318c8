"""A bidirectional converter on the ideal semi-active car (theory §10.8): the law's damping may be negative, so the
motor is driven from the store at times; energy harvested, spent and net, and whether the law powers itself."""

import warnings

import numpy as np
import pytest

from regensus.errors import SettingsError
from regensus.mechanics.control_laws import DampingLaw, parse_law
from regensus.mechanics.nonlinear import simulate_nonlinear_samples
from regensus.mechanics.quarter_car import QuarterCar
from regensus.roads.iso8608 import ISO8608Road
from semiactive_oracle import semiactive_reference

CAR = QuarterCar.from_preset("li2019_car")  # c_s = 0, c_t = 0: the EMD is the only damper
ROAD = ISO8608Road("C", 20.0, seed=1)


def _run(law, n=1001):
    t = np.arange(n) / 1000.0
    g = ROAD.sample(t)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # wheel lift-off on class C: the model's result, not this test's subject
        return simulate_nonlinear_samples(CAR, t, g, law=law), t, g


LAW = parse_law("hybrid:2500:1000", -3000.0, 3000.0, bidirectional=True)


def test_bidirectional_hybrid_against_solve_ivp():
    """Oracle: an independent solver (DOP853, rtol 1e-10) and the numpy law; states within 1e-6 of each state's peak
    over 1 s of class C; the energy the store supplies against the solver's integrated fifth state within 2 %
    (the trapezoid of the 1 kHz power samples of a law that switches sign)."""
    r, t, g = _run(LAW)
    ref = semiactive_reference(LAW, CAR, t, g)
    err = np.max(np.abs(r.states - ref[:, :4]), axis=0) / np.max(np.abs(ref[:, :4]), axis=0)
    assert np.all(err <= 1e-6), err
    spent_ref = ref[-1, 4]
    assert spent_ref > 0.0  # the law pushes at times: the oracle says so too
    assert abs(r.energy_spent_j - spent_ref) <= 0.02 * spent_ref


def test_energy_accounts_and_sign():
    """Harvested − spent equals the ledger's exact EM row (identity, to rounding); the smallest power is negative
    (the motor is driven); self-powered follows the net's sign; the ledger closes within its bound."""
    r, _, _ = _run(LAW, 3001)
    assert r.power_motor_min_w < 0.0 and r.energy_spent_j > 0.0
    assert r.energy_harvested_j - r.energy_spent_j == pytest.approx(r.energy.dissipated_motor_j, rel=1e-12)
    # oracle: an independent quadrature, the trapezoid of the braking part max(c ṡ², 0) of the 1 kHz power samples
    # against the harvested energy (the ledger's exact net plus the spent part); 1 % (a law that switches sign)
    braking = np.trapezoid(np.maximum(r["power_motor_w"], 0.0), r.time_s)
    assert r.energy_harvested_j == pytest.approx(braking, rel=1e-2)
    assert r.net_energy_j == r.energy.dissipated_motor_j
    assert r.self_powered == (r.net_energy_j >= 0.0)
    assert r.energy.relative_residual <= 1e-6


def test_passive_hardware_spends_nothing_and_is_unchanged():
    """c_min >= 0: nothing is spent, exactly; a bidirectional law whose bounds stay >= 0 is the passive law's run bit
    for bit (the same c at every stage)."""
    passive = parse_law("hybrid:2500:1000", 0.0, 3000.0)
    r0, _, _ = _run(passive)
    r1, _, _ = _run(parse_law("hybrid:2500:1000", 0.0, 3000.0, bidirectional=True))
    assert r0.energy_spent_j == 0.0 and r0.energy_harvested_j == r0.energy.dissipated_motor_j
    np.testing.assert_array_equal(r0.states, r1.states)


def test_refusals():
    with pytest.raises(SettingsError, match="asks the motor to push"):
        DampingLaw("skyhook", (2500.0,), -100.0, 3000.0)
    with pytest.raises(SettingsError, match="below −c_max"):
        DampingLaw("skyhook", (2500.0,), -4000.0, 3000.0, bidirectional=True)
    with pytest.raises(SettingsError, match="True or False"):
        DampingLaw("skyhook", (2500.0,), 0.0, 3000.0, bidirectional="yes")


def test_cli_converter():
    from cli_helpers import run_error, run_json

    args = ("simulate", "--preset", "li2019_car", "--control", "hybrid:2500:1000", "-t", "2")
    out = run_json(*args, "--converter", "bidirectional", "--c-min", "-3000", "--c-max", "3000", "--json")
    assert out["energy_spent_j"] > 0.0 and out["power_motor_min_w"] < 0.0
    assert out["net_energy_j"] == pytest.approx(out["energy_harvested_j"] - out["energy_spent_j"], rel=1e-12)
    assert "bidirectional" in out["law"]
    assert "asks the motor to push" in run_error(*args, "--c-min", "-3000")
    assert "passive or bidirectional" in run_error(*args, "--converter", "active")
    assert "drop --converter" in run_error(
        "simulate", "--preset", "li2019_rig", "--control", "constant:1000", "--converter", "bidirectional"
    )
    assert "drop --converter" in run_error("simulate", "--preset", "li2019_car", "--converter", "bidirectional")


def test_an_unstable_active_law_is_refused():
    """Oracle: physics — with no passive damper (li2019_car: c_s = 0) a bidirectional skyhook leaves the wheel with
    negative damping where the law pushes, and the run grows without bound; it is refused in one line, naming the
    law in the study, instead of printing astronomical powers."""
    from cli_helpers import run_error

    law = parse_law("skyhook:2500", -3000.0, 3000.0, bidirectional=True)
    t = np.arange(60001) / 1000.0
    with pytest.raises(SettingsError, match="unstable"), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        simulate_nonlinear_samples(CAR, t, ROAD.sample(t), law=law)
    msg = run_error(
        "study",
        "laws",
        "--preset",
        "li2019_car",  # no passive damper (the study's default car has one)
        "--converter",
        "bidirectional",
        "--c-min",
        "-3000",
        "--c-max",
        "3000",
        "--laws",
        "skyhook:2500",
        "-t",
        "60",
    )
    assert msg.startswith("error: law skyhook:2500:") and "unstable" in msg
