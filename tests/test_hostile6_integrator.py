"""Hostile pass of the one integrator (issue 21; theory §9.7, §10.2): the quarter car's nonlinear runs, now on the
corners' integrator as the one-corner vehicle, and the half and full car's, in ``regensus simulate``.

Each case: CLI arguments run in-process (typer's CliRunner) and the outcome — a clean refusal (exit 2, one stderr
line holding a substring, no traceback) or a run (exit 0) whose value is checked against an oracle: the energy
ledger's closure (road work = Δ stored + Σ dissipated, per corner and in total), the motor's power against its
energy, an equivalent model (ADD with c_max = 0 is c_e = 0; the rectifier without generator inertia is the direct
transmission), or the API's own run of the same model.
"""

from __future__ import annotations

import json
import math

import pytest

from cli_helpers import runner
from regensus.cli import app
from regensus.mechanics.control_laws import DampingLaw
from regensus.mechanics.nonlinear import simulate_nonlinear
from regensus.mechanics.quarter_car import QuarterCar
from regensus.roads.deterministic import Bump

B = ["-r", "bump:0.05:2:10", "-t", "0.6"]
Q = ["simulate", *B]
V = ["simulate", "-p", "generic_sedan", *B]
LEDGER_BOUND = 1e-6  # NONLINEAR_LEDGER_BOUND, the engines' own check
#: the ledger's dissipation rows (the rectifier's engaged and coasting rows are parts of the motor's)
DISSIPATED = (
    "dissipated_damper_j",
    "dissipated_motor_j",
    "dissipated_tire_j",
    "dissipated_friction_j",
    "dissipated_stop_j",
    "dissipated_screw_j",
    "engagement_loss_j",
)

REFUSED = {
    # the quarter car's elements (the one-corner vehicle)
    "F_c negative": ([*Q, "--set", "F_c=-1"], "F_c = -1.0 is invalid"),
    "F_c nan": ([*Q, "--set", "F_c=nan"], "input should be a finite number"),
    "F_c inf": ([*Q, "--set", "F_c=inf"], "input should be a finite number"),
    "F_c text": ([*Q, "--set", "F_c=abc"], "the value must be a number"),
    "stroke_max zero": ([*Q, "--set", "F_c=20", "--set", "stroke_max=0"], "stroke_max = 0.0 is invalid"),
    "stroke_max negative": ([*Q, "--set", "stroke_max=-0.01"], "stroke_max = -0.01 is invalid"),
    "k_stop negative": ([*Q, "--set", "stroke_max=0.02", "--set", "k_stop=-1"], "k_stop = -1.0 is invalid"),
    "k_stop huge": ([*Q, "--set", "stroke_max=0.02", "--set", "k_stop=1e15"], "must be in [1000, 1e+09]"),
    "c_stop negative": ([*Q, "--set", "stroke_max=0.02", "--set", "c_stop=-5"], "c_stop = -5.0 is invalid"),
    "c_s_comp negative": ([*Q, "--set", "c_s_comp=-100", "--set", "c_s_reb=100"], "c_s_comp = -100.0 is invalid"),
    "smoothing too sharp": (
        [*Q, "--set", "F_c=20", "--set", "friction_smoothing_m_s=1e-12"],
        "friction_smoothing_m_s = 1e-12 is invalid",
    ),
    "too stiff for the explicit integrator": (
        [*Q, "--set", "F_c=1e5", "--set", "friction_smoothing_m_s=1e-5"],
        "steps per sample of the explicit integrator",
    ),
    # laws on the quarter car
    "skyhook nan": ([*Q, "--set", "F_c=20", "--control", "skyhook:nan"], "skyhook gain 'nan'"),
    "skyhook negative": ([*Q, "--set", "F_c=20", "--control", "skyhook:-5"], "skyhook gain '-5'"),
    "c_min above c_max": (
        [*Q, "--set", "F_c=20", "--control", "skyhook:2500", "--c-min", "5000", "--c-max", "100"],
        "must not exceed c_max",
    ),
    "law with the rectifier": (
        [*Q, "--set", "F_c=20", "--set", "transmission=rectifier", "--control", "skyhook:2500"],
        "transmission = 'rectifier' is not modelled",
    ),
    "law with a lossy screw": (
        [*Q, "--set", "F_c=20", "--set", "eta_screw_fwd=0.9", "--control", "skyhook:2500"],
        "eta_screw_fwd/eta_screw_back < 1 is not modelled",
    ),
    # the run's settings
    "duration zero": (["simulate", "-r", "bump:0.05:2:10", "-t", "0", "--set", "F_c=20"], "duration must be > 0"),
    "duration negative": (["simulate", "-r", "bump:0.05:2:10", "-t", "-1", "--set", "F_c=20"], "duration must be > 0"),
    "duration nan": (["simulate", "-r", "bump:0.05:2:10", "-t", "nan", "--set", "F_c=20"], "duration must be finite"),
    "two samples": (
        ["simulate", "-r", "bump:0.05:2:10", "-t", "0.001", "--set", "F_c=20"],
        "at least 3 samples",
    ),
    "sample rate zero": ([*Q, "--set", "F_c=20", "--sample-rate", "0"], "sample rate must be > 0"),
    # options the run does not read, names of the other model
    "a corner's name on the quarter car": ([*Q, "--set", "F_c_f=20"], "unknown parameter 'F_c_f'"),
    "--tracks on the quarter car": ([*Q, "--set", "F_c=20", "--tracks", "identical"], "--tracks applies to vehicle"),
    "--tire-damping network, constant c_t": (
        [*Q, "--set", "F_c=20", "--tire-damping", "network"],
        "this preset's c_t is a constant",
    ),
    # the vehicle's corners
    "vehicle F_c_f negative": ([*V, "--set", "F_c_f=-3"], "F_c_f = -3.0 is invalid"),
    "vehicle stroke_max_r nan": ([*V, "--set", "stroke_max_r=nan"], "stroke_max_r = nan is invalid"),
    "vehicle smoothing too sharp": (
        [*V, "--set", "F_c_f=20", "--set", "friction_smoothing_m_s_f=1e-12"],
        "friction_smoothing_m_s_f = 1e-12 is invalid",
    ),
    "vehicle --tire-damping-frequency": (
        [*V, "--set", "F_c_f=20", "--tire-damping-frequency", "5"],
        "a vehicle preset's tires have a constant c_t",
    ),
    "vehicle without the axle suffix": ([*V, "--set", "F_c=20"], "unknown parameter 'F_c'"),
}


@pytest.mark.parametrize(("args", "needle"), list(REFUSED.values()), ids=list(REFUSED))
def test_refused(args, needle):
    res = runner.invoke(app, args)
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.stderr.strip().splitlines() if ln]
    assert len(lines) == 1 and "Traceback" not in res.output, res.stderr
    assert needle in lines[0], lines[0]


def _run(args) -> dict:
    res = runner.invoke(app, [*args, "--json"])
    assert res.exit_code == 0, res.output
    assert "Traceback" not in res.output
    return json.loads(res.stdout)


def _closes(e: dict) -> None:
    """The ledger's closure, recomputed from its rows (tolerance: the engine's bound, relative to the road work
    and the stored change)."""
    diss = sum(e.get(k, 0.0) for k in DISSIPATED)
    rhs = e["stored_change_j"] + diss + e.get("body_work_j", 0.0)
    scale = max(abs(e["road_work_j"]), abs(e["stored_change_j"]), 1e-9)
    assert abs(e["road_work_j"] - rhs) <= LEDGER_BOUND * scale + abs(e["residual_j"]) * 1.001
    assert e["relative_residual"] < LEDGER_BOUND


RUNS = {
    "friction and stops": [*Q, "--set", "F_c=20", "--set", "stroke_max=0.02"],
    "bilinear damper": [*Q, "--set", "c_s_comp=800", "--set", "c_s_reb=2000"],
    "stops with their damping": [*Q, "--set", "stroke_max=0.015", "--set", "c_stop=3000"],
    "tight stops": [*Q, "--set", "stroke_max=0.001", "--set", "k_stop=1e6"],
    "blow-off": [*Q, "--set", "c_s=1500", "--set", "v_blowoff=0.1", "--set", "c_blowoff=300"],
    "skyhook": [*Q, "--set", "F_c=20", "--control", "skyhook:2500"],
    "groundhook": [*Q, "--set", "F_c=20", "--control", "groundhook:1500"],
    "hybrid": [*Q, "--set", "F_c=20", "--control", "hybrid:2000:1000"],
    "add with stops": [*Q, "--set", "stroke_max=0.02", "--set", "c_stop=3000", "--control", "add:4000"],
    "three samples": ["simulate", "-r", "bump:0.05:2:10", "-t", "0.002", "--set", "F_c=20"],
    "rectifier": [*Q, "--set", "F_c=20", "--set", "transmission=rectifier"],
    "lossy screw": [*Q, "--set", "F_c=20", "--set", "eta_screw_fwd=0.9", "--set", "eta_screw_back=0.8"],
}


@pytest.mark.filterwarnings("ignore")
@pytest.mark.parametrize("args", list(RUNS.values()), ids=list(RUNS))
def test_quarter_car_runs_close_their_ledger(args):
    d = _run(args)
    _closes(d["energy"])
    # the motor's mean power is its energy over the run (the same integral; 1e-12 relative)
    assert d["power_motor_w"] * d["duration_s"] == pytest.approx(d["energy"]["dissipated_motor_j"], rel=1e-12)


VEHICLES = {
    "full car, friction": [*V, "--set", "F_c_f=20", "--set", "F_c_r=20"],
    "full car, inerter (M not diagonal)": [*V, "--set", "F_c_f=20", "--set", "b_f=5"],
    "full car, no anti-roll bars": [*V, "--set", "F_c_r=20", "--set", "k_arb_f=0", "--set", "k_arb_r=0"],
    "full car, stops": [*V, "--set", "stroke_max_f=0.01", "--set", "stroke_max_r=0.01"],
    "half car, friction": [*V, "--model", "half", "--set", "F_c_f=20", "--set", "F_c_r=20"],
    "full car, skyhook": ["simulate", "-p", "generic_sedan_emd", *B, "--control", "skyhook:2500"],
}


@pytest.mark.filterwarnings("ignore")
@pytest.mark.parametrize("args", list(VEHICLES.values()), ids=list(VEHICLES))
def test_vehicle_runs_close_every_corner(args):
    d = _run(args)
    e = d["energy"]
    _closes({k: v for k, v in e.items() if k != "corners"})
    for c in e["corners"].values():
        _closes(c)
    # the corners' rows sum to the total (1e-9 relative: a sum of a few floats)
    for row in ("road_work_j", "dissipated_damper_j", "dissipated_friction_j", "dissipated_motor_j"):
        assert sum(c[row] for c in e["corners"].values()) == pytest.approx(e[row], rel=1e-9, abs=1e-9)


@pytest.mark.filterwarnings("ignore")
def test_add_with_zero_c_max_is_no_em_damping():
    # oracle: ADD switches between c_min = 0 and c_max = 0, so it is the car with c_e = 0 (friction energy to
    # 1e-6 relative, the ledger's bound: the same forces, integrated at the law's rtol 1e-10 against the constant's
    # 1e-9)
    a = _run([*Q, "--set", "F_c=20", "--control", "add:0"])
    b = _run([*Q, "--set", "F_c=20", "--set", "c_e=0"])
    assert a["energy"]["dissipated_motor_j"] == 0.0
    assert a["energy"]["dissipated_friction_j"] == pytest.approx(b["energy"]["dissipated_friction_j"], rel=1e-6)


@pytest.mark.filterwarnings("ignore")
def test_rectifier_without_generator_inertia_is_the_direct_transmission():
    # oracle: with J_M = 0 the clutch never disengages (theory §10.4): the rectifier's kernel against the one
    # integrator, motor energy to 1e-12 relative (measured 2e-15 on an ISO road, tests/test_rectifier.py)
    a = _run([*Q, "--set", "F_c=20", "--set", "J_M=0", "--set", "transmission=rectifier"])
    b = _run([*Q, "--set", "F_c=20", "--set", "J_M=0"])
    assert a["energy"]["dissipated_motor_j"] == pytest.approx(b["energy"]["dissipated_motor_j"], rel=1e-12)


@pytest.mark.filterwarnings("ignore")
def test_cli_is_the_api():
    # oracle: the API's run of the same model and road (the CLI builds the same QuarterCar and Bump): motor and
    # friction energy to 1e-12 relative (the same code path)
    d = _run([*Q, "--set", "F_c=20", "--control", "skyhook:2500"])
    car = QuarterCar.from_preset("li2019_car", F_c=20.0)
    law = DampingLaw("skyhook", (2500.0,), c_min=0.0, c_max=10000.0)
    r = simulate_nonlinear(car, Bump(0.05, 2.0, 10.0), 0.6, 1000.0, law=law)
    assert d["energy"]["dissipated_motor_j"] == pytest.approx(r.energy.dissipated_motor_j, rel=1e-12)
    assert d["energy"]["dissipated_friction_j"] == pytest.approx(r.energy.dissipated_friction_j, rel=1e-12)
    assert math.isfinite(d["body_acceleration_rms"])
