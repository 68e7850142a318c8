"""Hostile pass of the lossy ball screw on the one integrator (issue 21; theory §9.7, §10.1): the quarter car's
screw on the corners' integrator and the screw per corner on the half and full car.

Each case: CLI arguments (in-process, tests/cli_helpers.py) and the outcome — exit 0 with a checked value (the
ledger closes, a symmetric car's left and right corners agree, the screw's loss bounds), or exit 2 with a message
substring and exactly one stderr line, or an expected warning.
"""

from __future__ import annotations

import json
import warnings

import pytest

from cli_helpers import run_main
from regensus.errors import PlausibilityWarning
from regensus.mechanics.nonlinear import NONLINEAR_LEDGER_BOUND, simulate_nonlinear
from regensus.mechanics.quarter_car import QuarterCar
from regensus.mechanics.vehicle_nonlinear import simulate_vehicle_nonlinear
from regensus.roads.deterministic import Bump

V = ["simulate", "--preset", "generic_sedan", "--road", "bump:0.05:2:10", "--duration", "1.0"]
Q = ["simulate", "--preset", "li2019_car", "--road", "bump:0.05:2:10", "--duration", "1.0"]
VISO = ["simulate", "--preset", "generic_sedan", "--road", "iso:C:20:1", "--tracks", "isotropic", "--duration", "2"]


def S(*kv):
    return [x for k in kv for x in ("--set", k)]


# (id, args, expected exit, message substring (exit 2) or None)
REFUSALS = [
    ("v fwd above 1", V + S("eta_screw_fwd_f=1.5"), "eta_screw_fwd_f = 1.5 is invalid: must be in [0.001, 1]"),
    ("v fwd just above 1", V + S("eta_screw_fwd_f=1.0000001"), "eta_screw_fwd_f = 1.0000001 is invalid"),
    ("v fwd 0", V + S("eta_screw_fwd_f=0"), "eta_screw_fwd_f = 0.0 is invalid"),
    ("v fwd nan", V + S("eta_screw_fwd_f=nan"), "eta_screw_fwd_f = nan is invalid: input should be a finite"),
    ("v fwd inf", V + S("eta_screw_fwd_f=inf"), "eta_screw_fwd_f = inf is invalid"),
    ("v back negative", V + S("eta_screw_back_r=-0.1"), "eta_screw_back_r = -0.1 is invalid"),
    ("v fwd text", V + S("eta_screw_fwd_f=abc"), "eta_screw_fwd_f=abc: the value must be a number"),
    ("v fwd empty", V + S("eta_screw_fwd_f="), "eta_screw_fwd_f=: the value must be a number"),
    ("v bad suffix", V + S("eta_screw_fwd_x=0.9"), "unknown parameter 'eta_screw_fwd_x'"),
    ("v no suffix", V + S("eta_screw_fwd=0.9"), "unknown parameter 'eta_screw_fwd'"),
    (
        "v screw with skyhook",
        V + S("eta_screw_fwd_r=0.9", "b_r=10") + ["--control", "skyhook:2500"],
        "corner rl: a semi-active law with eta_screw_fwd_r/eta_screw_back_r < 1 is not modelled",
    ),
    (
        "v screw with rectifier",
        V + S("eta_screw_fwd_f=0.9", "b_f=10", "transmission_f=rectifier"),
        "rectifier",
    ),
    (
        "q screw with skyhook",
        Q + S("eta_screw_fwd=0.9") + ["--control", "skyhook:2500"],
        "a semi-active law with eta_screw_fwd/eta_screw_back < 1 is not modelled",
    ),
    (
        "q screw with rectifier",
        Q + S("eta_screw_fwd=0.9", "transmission=rectifier"),
        "eta_screw_fwd < 1 with transmission = 'rectifier' is not modelled",
    ),
    ("q tiny efficiency", Q + S("eta_screw_fwd=1e-6"), "eta_screw_fwd = 1e-06 is invalid"),
    ("q self-locking", Q + S("eta_screw_back=0"), "eta_screw_back = 0.0 is invalid"),
]


def _run(args):
    code, out, err = run_main([*args, "--json"])
    lines = [ln for ln in err.strip().splitlines() if ln]
    return code, out, lines


@pytest.mark.parametrize(("args", "text"), [c[1:] for c in REFUSALS], ids=[c[0] for c in REFUSALS])
def test_refusals_in_one_line(args, text):
    code, _out, lines = _run(args)
    assert code == 2, lines
    assert len(lines) == 1 and "Traceback" not in lines[0], lines
    assert text in lines[0], lines[0]


@pytest.mark.xfail(
    strict=True,
    reason="parameters layer (not this helper's files): a vehicle's corner warning says 'eta_screw_fwd < 1' without "
    "the _f suffix, and the linear commands print it before their refusal (two stderr lines)",
)
def test_linear_vehicle_refusal_of_a_screw_is_one_line():
    code, _out, lines = _run(["modes", "--preset", "generic_sedan", *S("eta_screw_fwd_f=0.9")])
    assert code == 2 and len(lines) == 1, lines


def _energy(out):
    d = json.loads(out)
    return d["energy"]


# (id, args, check(energy dict, warnings))
def _closes(e):
    assert e["relative_residual"] < NONLINEAR_LEDGER_BOUND  # the ledger's own bound
    for c in e.get("corners", {}).values():
        assert c["relative_residual"] < NONLINEAR_LEDGER_BOUND


def _symmetric(e, axle="f"):
    # a left-right symmetric car on identical tracks: left and right corners equal to rounding (1e-9 relative)
    left, right = e["corners"][f"{axle}l"], e["corners"][f"{axle}r"]
    assert left["dissipated_screw_j"] == pytest.approx(right["dissipated_screw_j"], rel=1e-9)


def _check_v_ok(e, warn):
    _closes(e)
    _symmetric(e)
    assert e["corners"]["fl"]["dissipated_screw_j"] > 0.0
    assert e["corners"]["rl"]["dissipated_screw_j"] == 0.0  # lossless rear: its row is 0 exactly
    assert not warn


def _check_q_ok(e, warn):
    _closes(e)
    # η_back = 1: the loss is (1/η_fwd − 1) E₊ with E₊ ≥ E₊ − E₋ = the EM dissipation (theory §10.1)
    assert e["dissipated_screw_j"] >= (1 / 0.9 - 1) * e["dissipated_motor_j"] * (1 - 1e-9)


def _check_v_iso(e, warn):
    _closes(e)
    assert all(e["corners"][c]["dissipated_screw_j"] > 0.0 for c in ("fl", "fr", "rl", "rr"))


def _check_lossless(e, warn):
    # η = 1 given: the damper is linear, the exact linear path runs (its ledger, no per-corner residual keys)
    assert e["relative_residual"] < 1e-9
    assert "relative_residual" not in e["corners"]["fl"]
    assert "dissipated_screw_j" not in e and "dissipated_screw_j" not in e["corners"]["fl"]  # JSON keys unchanged


def _check_all(e, warn):
    _closes(e)
    _symmetric(e)
    _symmetric(e, "r")
    assert e["dissipated_friction_j"] > 0.0


def _check_no_generator(e, warn):
    _closes(e)
    assert e["dissipated_screw_j"] == 0.0  # nothing behind the screw: no loss
    assert any("has no effect without a generator" in w for w in warn)


def _check_huge_b(e, warn):
    _closes(e)
    _symmetric(e)
    assert any("tire leaves the road" in w for w in warn)


RUNS = [
    ("v front screw", V + S("eta_screw_fwd_f=0.9", "eta_screw_back_f=0.8", "b_f=10"), _check_v_ok),
    ("q screw", Q + S("eta_screw_fwd=0.9"), _check_q_ok),
    ("v iso screws", VISO + S("eta_screw_fwd_f=0.9", "eta_screw_fwd_r=0.9", "b_f=10", "b_r=10"), _check_v_iso),
    ("v lossless given", V + S("eta_screw_fwd_f=1", "eta_screw_back_f=1"), _check_lossless),
    (
        "v screws friction stops",
        V
        + S(
            "eta_screw_fwd_f=0.9",
            "eta_screw_fwd_r=0.85",
            "F_c_f=20",
            "F_c_r=20",
            "stroke_max_f=0.02",
            "k_stop_f=2e5",
            "b_f=10",
            "b_r=5",
        ),
        _check_all,
    ),
    ("v screw without generator", V + S("eta_screw_fwd_f=0.9", "b_f=0", "c_e_f=0"), _check_no_generator),
    ("v huge flywheel", V + S("eta_screw_fwd_f=0.5", "eta_screw_back_f=0.5", "b_f=5000"), _check_huge_b),
]


@pytest.mark.parametrize(("args", "check"), [c[1:] for c in RUNS], ids=[c[0] for c in RUNS])
def test_runs_with_checked_values(args, check):
    code, out, lines = _run(args)
    assert code == 0, lines
    assert not any("Traceback" in ln for ln in lines)
    check(_energy(out), [ln for ln in lines if ln.startswith("warning:")])


def test_one_corner_vehicle_with_a_screw_is_the_quarter_car():
    # oracle: the two front ends (simulate_nonlinear, simulate_vehicle_nonlinear on a QuarterCar) run the same
    # one-corner integration with the screw's mode: ledger rows to 1e-12 relative (the same steps; the vehicle's
    # front end maps states and rows only)
    car = QuarterCar.from_preset("li2019_car", eta_screw_fwd=0.85, eta_screw_back=0.75, F_c=20.0)
    bump = Bump(0.05, 2.0, 10.0, 0.1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlausibilityWarning)
        q = simulate_nonlinear(car, bump, 1.0, 1000.0)
        v = simulate_vehicle_nonlinear(car, bump, 1.0, 1000.0)
    assert q.screw_switches > 0
    for row in ("road_work_j", "dissipated_motor_j", "dissipated_friction_j", "dissipated_screw_j"):
        assert float(getattr(v.ledger, row)[0]) == pytest.approx(getattr(q.energy, row), rel=1e-12), row
