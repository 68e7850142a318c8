"""Semi-active laws on the averaged harvesting chain (theory §10.8): the kernel's law against the switched model,
against control_laws.DampingLaw on the kernel's own measured signals, and a pinned law against a constant one."""

import math

import numpy as np
import pytest

import regensus as rs
from cli_helpers import run_error, run_json
from regensus.errors import SettingsError
from regensus.harvesting import simulate_harvester
from regensus.harvesting.references import CallableDamping, ConstantDamping, law_control, law_of, parse_control
from regensus.mechanics.control_laws import DampingLaw, parse_law
from regensus.parameters.presets import electrical_parameters
from regensus.roads import ISO8608Road, Sine

EL = electrical_parameters("li2019_rig")
CAR = rs.QuarterCar.from_preset("li2019_rig")
ROAD = ISO8608Road("C", 20.0, seed=1)  # the CLI's iso:C:20:1


# skyhook with c_min = 1000 N·s/m: the rig has no passive or tire damping, and a skyhook law with c_min = 0 that the
# chain tracks (issue 22) leaves the wheel hop undamped, so its stroke grows until the rotor passes 1000 rad/s (the
# ideal semi-active rig of tests/semiactive_oracle.py, perfect tracking, reaches 2000 rad/s on this road)
@pytest.mark.parametrize("spec", ["skyhook:2500", "add:3000"])
def test_averaged_law_agrees_with_switched(spec):
    law = parse_law(spec)
    if law.law == "skyhook":
        law = DampingLaw("skyhook", law.gains, c_min=1000.0, c_max=law.c_max)
    ctl = law_control(law)
    # substeps 12: this road drives the rotor to about 400 rad/s, where the switched run asks for at least 10
    sw = simulate_harvester(CAR, EL, ROAD, ctl, 20.0, substeps=12)
    av = simulate_harvester(CAR, EL, ROAD, ctl, 20.0, fidelity="averaged")
    # oracle: the switched model; the tolerances of test_averaged.py's switched/averaged comparison
    # (measured with the current loop of issue 22 and its 6-pulse feedforward: skyhook (c_min 1000) P_in +0.09 %,
    # P_out −0.33 %; add P_in −1.6 %, P_out −1.2 %)
    assert av.power_in_w == pytest.approx(sw.power_in_w, rel=0.03)
    assert av.power_out_w == pytest.approx(sw.power_out_w, rel=0.06)
    # energy balance of the averaged run within 3 % as in test_averaged.py (measured 2.4e-3, 9.6e-4)
    assert av.ledger["relative_residual"] < 0.03
    # the law did something: it is not the constant-reference run of its mean damping (c_eq well below c_max)
    assert av.equivalent_damping < 0.5 * parse_law(spec).c_max


def test_kernel_law_is_the_python_law_on_the_last_step():
    # one record row per step: row k holds v_s, v_u at step k's start, a_s at its midpoint and torque_ref of
    # step k, T_ref = ω c / G². Oracle: DampingLaw.damping on row k−1's signals at every update step (each
    # update_period_s / h = 5 steps), the value then held; tolerance 1e-9 relative (c recovered by division)
    h, law = 2e-5, DampingLaw("hybrid", (2500.0, 800.0), c_min=100.0, c_max=4000.0)
    r = simulate_harvester(
        CAR,
        EL,
        Sine(0.008, 3.0),
        law_control(law, 1e-4),
        0.5,
        fidelity="averaged",
        averaged_options={"step_s": h, "record_every_s": h},
    )
    s = r.signals
    G = 2 * math.pi / CAR.params.lead
    moving = np.abs(s["omega"]) > 1.0
    c_kernel = s["torque_ref"] * G * G / np.where(moving, s["omega"], 1.0)
    k = np.arange(5, s["t_s"].size, 5)
    want = law.damping(s["v_s"][k - 1], s["v_u"][k - 1], s["a_s"][k - 1])
    for lag in range(5):  # held for the update's 5 steps
        kk = k[k + lag < s["t_s"].size] + lag
        m = moving[kk]
        np.testing.assert_allclose(c_kernel[kk][m], want[: kk.size][m], rtol=1e-9)
    assert np.unique(np.round(want)).size > 10  # the law varied (a constant would pass trivially)


def test_pinned_law_equals_the_constant_reference():
    # oracle: a skyhook law with c_min = c_max = 1000 always asks 1000, the constant reference's value; on this
    # sine the duty never reaches zero with inductor current left, so the runs agree to rounding (1e-12)
    pinned = law_control(DampingLaw("skyhook", (2500.0,), c_min=1000.0, c_max=1000.0))
    opts = {"step_s": 2e-5}
    a = simulate_harvester(CAR, EL, Sine(0.008, 3.0), pinned, 3.0, fidelity="averaged", averaged_options=opts)
    b = simulate_harvester(
        CAR, EL, Sine(0.008, 3.0), ConstantDamping(1000.0), 3.0, fidelity="averaged", averaged_options=opts
    )
    assert a.power_in_w == pytest.approx(b.power_in_w, rel=1e-12)
    assert a.power_out_w == pytest.approx(b.power_out_w, rel=1e-12)


def test_law_of_and_refusals():
    assert law_of(parse_control("skyhook:2500")).gains == (2500.0,)
    assert law_of(ConstantDamping(1000.0)) is None
    with pytest.raises(SettingsError, match="use fidelity='switched' for an arbitrary callable"):
        simulate_harvester(CAR, EL, Sine(0.008, 3.0), CallableDamping(lambda t, s: 800.0), 0.1, fidelity="averaged")


def test_cli_averaged_law_reports_the_switched_keys():
    # c_min 1000: see test_averaged_law_agrees_with_switched (with c_min 0 the tracked skyhook leaves the rig's
    # wheel hop undamped)
    args = [
        "simulate",
        "--preset",
        "li2019_rig",
        "--road",
        "iso:C:20:1",
        "--control",
        "skyhook:2500",
        "--c-min",
        "1000",
    ]
    av = run_json(*args, "--fidelity", "averaged", "--duration", "20")
    sw = run_json(*args, "--duration", "20", "--substeps", "12")
    assert set(av) == set(sw)  # the same JSON keys at both fidelities
    assert av["fidelity"] == "averaged"
    # oracle: the switched run, test_averaged.py's tolerance
    assert av["power_in_w"] == pytest.approx(sw["power_in_w"], rel=0.03)
    line = run_error(*args[:-2], "--fidelity", "averaged", "--duration", "20", "--c-min", "5000", "--c-max", "100")
    assert "must not exceed" in line
