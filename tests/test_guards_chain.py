"""Numerical guards of the harvesting chain (docs/power-chain.md §11): every run is right within its
stated tolerance or refused.

Oracles: closed-form eigenvalues of a series-RL / parallel-RC circuit (the step rule's matrices),
convergence under refinement (a run with twice the steps), the midpoint rule's 1/n² residual
scaling, long runs as the steady state, an exponential transient's closed-form block means, and the
energy bound of sources behind resistances (max power transfer).
"""

import math
import re
import warnings

import numpy as np
import pytest
from typer.testing import CliRunner

import regensus as rs
from cli_helpers import run_error, run_json
from regensus import checks
from regensus.cli import app
from regensus.errors import ParameterError, PlausibilityWarning, RegensusError, ResultCheckError, SettingsError
from regensus.harvesting import ConstantSpeed, guards, parse_control, parse_drive, simulate_harvester
from regensus.harvesting.references import CallableDamping, ConstantDamping, FixedDuty, PiecewiseDamping
from regensus.parameters.electrical import ElectricalParameters, make_electrical
from regensus.parameters.presets import electrical_parameters
from regensus.roads import Sine

# the guards' numbers below were derived on the 470 µF DC link the preset had before issue 22 (its fastest modes, step
# counts and energy bounds); the preset's 22 µF link is checked in test_preset_keeps_its_steps
RIG = electrical_parameters("li2019_rig", {"C_in": 470e-6})
CAR = rs.QuarterCar.from_preset("li2019_rig")
SIM = ["simulate", "--preset", "li2019_rig"]
SINE = [*SIM, "--road", "sine:3:0.008", "--control", "constant:1000", "--duration", "1"]
DYNO_AV = [*SIM, "--drive", "constant-speed:64", "--control", "fixed-duty:0.4", "--fidelity", "averaged"]


def el_with(**over) -> ElectricalParameters:
    return make_electrical({**RIG.model_dump(), **over})


def dyno(el, duty=0.4, duration=0.1, omega=64.0, **kw):
    return simulate_harvester(None, el, ConstantSpeed(omega), FixedDuty(duty), duration, lead=0.016, **kw)


def exit_3(*args) -> str:
    res = CliRunner().invoke(app, list(args))
    assert res.exit_code == 3, res.output
    lines = [ln for ln in res.stderr.strip().splitlines() if ln]
    assert len(lines) == 1 and lines[0].startswith("error: result failed its own check: "), res.stderr
    return lines[0]


# ------------------------------------------------------------------ reproducer 1: the step rule
@pytest.mark.parametrize(
    "args, needles",
    [
        ([*SINE, "--set", "L_s=1e-9"], ("L_s = 1e-09 H", "time constant", "raise L_s")),
        ([*SINE, "--set", "C_in=1e-9"], ("C_in = 1e-09 F", "resonate", "raise C_in")),
        ([*SINE, "--set", "C_out=1e-12"], ("C_out = 1e-12 F", "time constant", "raise C_out")),
        ([*SINE, "--set", "R_bat=1e-12"], ("R_bat", "must be in [1e-06")),
        ([*DYNO_AV, "--duration", "0.3", "--set", "L_s=1e-6"], ("L_s = 1e-06 H", "averaged", "raise L_s")),
        ([*DYNO_AV, "--duration", "0.3", "--set", "C_in=1e-12"], ("C_in = 1e-12 F", "averaged")),
    ],
)
def test_stiff_parameters_are_refused_with_cause_and_fix(args, needles):
    # before the fix these printed 6.8e56 W, 1.6e149 W, a 675 V DC link or null powers with exit 0
    line = run_error(*args)
    for n in needles:
        assert n in line, line


def test_preset_keeps_its_steps():
    # the 470 µF chain runs exactly as before: 8 steps per switch state, 0.2 ms averaged steps
    for car, omega in ((CAR, None), (None, 64.0)):
        m = guards.fastest_modes(RIG, car, 0.016, omega, None, "switched", None)
        assert guards.switched_substeps(8, RIG, m) == 8
        m = guards.fastest_modes(RIG, car, 0.016, omega, None, "averaged", None)
        assert guards.averaged_step(None, m, 600.0) == guards.AVERAGED_DEFAULT_STEP_S
    # the preset's 22 µF link (issue 22) costs steps: its L_f–C_in and L_s–C_in resonances ask for 15 steps per switch
    # state and a 33 µs averaged step (h |λ| <= the guards' bound), so the switched runs take about 2x and the
    # averaged ones 6x the time of the 470 µF chain
    preset = electrical_parameters("li2019_rig")
    assert preset.C_in == 22e-6
    for car, omega in ((CAR, None), (None, 64.0)):
        m = guards.fastest_modes(preset, car, 0.016, omega, None, "switched", None)
        assert guards.switched_substeps(8, preset, m) == 15
        m = guards.fastest_modes(preset, car, 0.016, omega, None, "averaged", None)
        assert guards.averaged_step(None, m, 600.0) == pytest.approx(3.3e-5, rel=1e-9)


def test_mode_matrix_against_closed_form_rlc():
    # resistive baseline on the dynamometer, two phases conducting: series 2 L_s, 2 (r_s + R_d) into
    # C_in ∥ R_L. Oracle: the roots of L C s² + (R C + L/R_L) s + (1 + R/R_L) = 0 (closed form)
    el = el_with(L_s=1e-3, C_in=1e-5)
    R_L = 10.0
    m = guards.fastest_modes(el, None, 0.016, 64.0, R_L, "switched", 0.0)
    L, R, C = 2 * el.L_s, 2 * (el.r_s + el.R_d), el.C_in
    roots = np.roots([L * C, R * C + L / R_L, 1 + R / R_L])
    for lam in roots:
        assert np.min(np.abs(m.eigenvalues - lam)) < 1e-9 * abs(lam)  # rounding of eigvals
    # and the named L/R rate is (r_s + R_d)/L_s exactly
    assert m.named[0].rate == pytest.approx((el.r_s + el.R_d) / el.L_s, rel=1e-12)


@pytest.mark.filterwarnings("ignore:.*far above the generator:regensus.errors.PlausibilityWarning")
def test_stiff_but_resolvable_chain_gets_more_substeps_and_converges():
    # C_in = 1 µF: the 1/√(L_f C_in) resonance needs 70 steps per switch state (h |Im λ| <= 0.1)
    el = el_with(C_in=1e-6)
    m = guards.fastest_modes(el, None, 0.016, 64.0, None, "switched", 0.4)
    n = guards.switched_substeps(8, el, m)
    assert n == math.ceil(np.max(np.abs(m.eigenvalues.imag)) / el.f_pwm / guards.KAPPA_OSC)
    a, b = dyno(el), dyno(el, substeps=2 * n)
    assert a.ledger["relative_residual"] < guards.SWITCHED_LEDGER_BOUND
    # oracle: refinement; the midpoint rule's error falls 4x per doubling: the chosen step is within 0.5 %
    assert a.power_in_w == pytest.approx(b.power_in_w, rel=5e-3)
    assert a.power_out_w == pytest.approx(b.power_out_w, rel=5e-3)


def test_averaged_step_shortened_when_needed_and_converged():
    # L_s = 10 µH: the DC side's 2 L_s/(2 r_s + 2 R_d) = 8 µs needs a step below 8 µs
    el = el_with(L_s=1e-5)
    m = guards.fastest_modes(el, None, 0.016, 64.0, None, "averaged", 0.4)
    h = guards.averaged_step(None, m, 0.3)
    assert h < 8.2e-6
    a = dyno(el, duration=0.3, fidelity="averaged")
    b = dyno(el, duration=0.3, fidelity="averaged", averaged_options={"step_s": h / 2})
    # oracle: refinement (half the step), within 0.2 %
    assert a.power_in_w == pytest.approx(b.power_in_w, rel=2e-3)
    with pytest.raises(SettingsError, match="use step_s <= "):
        dyno(el, duration=0.3, fidelity="averaged", averaged_options={"step_s": 2e-4})


# ------------------------------------------------------------------ reproducer 2: the result checks itself
def test_ledger_above_bound_is_refused_and_the_suggested_substeps_close_it():
    # L_f = 5 µH in deep DCM at duty 0.2: the end-of-conduction events leave a residual of 2.2e-3 at the
    # 21 steps the rule gives; the message suggests substeps from the 1/n² scaling of the midpoint rule
    el = el_with(L_f=5e-6)
    with pytest.raises(ResultCheckError, match=r"use substeps >= (\d+)") as info:
        dyno(el, duty=0.2)
    n = int(re.search(r"use substeps >= (\d+)", str(info.value)).group(1))
    r = dyno(el, duty=0.2, substeps=n)
    assert r.ledger["relative_residual"] < guards.SWITCHED_LEDGER_BOUND


def test_ledger_bounds_hold_on_the_presets():
    # measured 1e-4 … 3.4e-4 (switched) and up to 2e-2 (averaged): the bounds 2e-3 / 5e-2 sit above both
    sw = simulate_harvester(CAR, RIG, Sine(0.008, 1.5), ConstantDamping(1000.0), 3.0)
    av = simulate_harvester(CAR, RIG, Sine(0.008, 1.5), ConstantDamping(1000.0), 3.0, fidelity="averaged")
    assert sw.ledger["relative_residual"] < guards.SWITCHED_LEDGER_BOUND / 5
    assert av.ledger["relative_residual"] < guards.AVERAGED_LEDGER_BOUND


def test_summary_check_refuses_non_finite_and_efficiency_outside_unit_interval():
    good = {"power_in_w": 1.0, "efficiency_dcdc": 0.8, "efficiency_system": 0.72}
    guards.check_summary(good, "run")
    with pytest.raises(ResultCheckError, match="power_in_w"):
        guards.check_summary({**good, "power_in_w": float("nan")}, "run")
    with pytest.raises(ResultCheckError, match=r"efficiency_dcdc = 1.06 is outside \[0, 1\]"):
        guards.check_summary({**good, "efficiency_dcdc": 1.06}, "run")


def test_state_check_refuses_diverged_and_unbounded_states():
    m = guards.fastest_modes(RIG, None, 0.016, 64.0, None, "switched", 0.4)
    ok = {"the states": np.zeros(3)}
    guards.check_states("run", ok, 20.0, 12.0, 1.0, RIG, m)  # √(2 J / 470 µF) = 65 V: within
    with pytest.raises(ResultCheckError, match="not finite.*likely cause"):
        guards.check_states("run", {"the states": np.array([0.0, np.nan])}, 20.0, 12.0, 1.0, RIG, m)
    with pytest.raises(ResultCheckError, match="DC-link voltage reached 675 V, beyond the 65.2 V"):
        guards.check_states("run", ok, 675.0, 12.0, 1.0, RIG, m)


def test_energy_bound_holds_for_real_runs():
    # oracle: sources behind resistances deliver at most e²/(4 r) (max power transfer), so the capacitor
    # energies never exceed the bound; checked on the rig's dynamometer at two duties and a road
    for r, omega in ((dyno(RIG, duty=0.4, duration=0.2), 64.0), (dyno(RIG, duty=0.8, duration=0.2), 64.0)):
        e_c = 0.5 * RIG.C_in * np.max(r.signals["v_dc"] ** 2) + 0.5 * RIG.C_out * np.max(r.signals["v_out"] ** 2)
        bound = guards.source_energy_bound(RIG, omega**2 * 0.2, 0.2, 0.5 * RIG.C_out * RIG.V_oc**2, False)
        assert e_c < bound


# ------------------------------------------------------------------ reproducer 3: the steady-state window
def test_short_low_damping_run_is_refused_not_reported_above_one():
    # before the fix: efficiency_dcdc 1.06, exit 0 (energy stored in C_in during start-up counted as output)
    line = exit_3(*SIM, "--road", "sine:3:0.008", "--control", "constant:100", "--duration", "1", "--json")
    assert "not in steady state" in line and "run at least" in line


def test_suggested_duration_passes_and_matches_a_long_run():
    short = simulate_harvester(CAR, RIG, Sine(0.008, 1.5), ConstantDamping(1000.0), 1.0)
    assert not short.steady.ok
    with pytest.raises(ResultCheckError, match="run at least"):
        short.power_in_w
    assert short.signals["p_gen"].size == 10_000  # the signals stay readable
    r = simulate_harvester(CAR, RIG, Sine(0.008, 1.5), ConstantDamping(1000.0), short.steady.min_duration_s)
    ref = simulate_harvester(CAR, RIG, Sine(0.008, 1.5), ConstantDamping(1000.0), 8.0)
    # oracle: the 8 s run's steady state; the stated window tolerance is 2 % (measured 0.005 %)
    assert r.power_in_w == pytest.approx(ref.power_in_w, rel=guards.STEADY_TOLERANCE)
    assert r.efficiency_dcdc == pytest.approx(ref.efficiency_dcdc, rel=guards.STEADY_TOLERANCE)


@pytest.mark.parametrize("duration", [0.6, 1.0, 2.0, 4.0])
def test_steady_state_rule_is_conservative_for_an_exponential_transient(duration):
    # P(t) = 1 + 0.5 e^{−t/τ} on a 0.1 s period: the window mean's true deviation (closed form) must not
    # exceed the tolerance when the rule accepts; the rule's estimate bounds it
    tau, period, tol = 0.3, 0.1, guards.STEADY_TOLERANCE
    t = np.arange(0, duration, 1e-4)
    p = 1 + 0.5 * np.exp(-t / tau)
    w = (duration - period * math.floor(0.5 * duration / period), duration)
    v = guards.steady_state(t, p, p, 0.0, w, period, True, duration, tau)
    true = 0.5 * tau * (math.exp(-w[0] / tau) - math.exp(-w[1] / tau)) / (w[1] - w[0])  # ∫ over the window
    if v.ok:
        assert true <= tol and v.drift >= true * 0.9  # the estimate is at least the true deviation (10 %: sampling)
    else:
        assert v.drift > tol and v.min_duration_s > duration


def test_non_periodic_drive_uses_the_slowest_time_constant():
    t = np.arange(0, 2.0, 1e-3)
    p = np.ones_like(t)
    v = guards.steady_state(t, p, p, 0.0, (1.0, 2.0), None, False, 2.0, tau_slow=0.5)
    assert not v.ok and "slowest time constant 0.5 s" in v.reason  # 1.0 s < 0.5 ln(50) = 1.96 s
    assert guards.steady_state(t, p, p, 0.0, (1.0, 2.0), None, False, 2.0, tau_slow=0.2).ok  # 0.78 s < 1 s


def test_storage_rule_catches_energy_parked_in_the_circuit():
    t = np.arange(0, 2.0, 1e-3)
    p = np.ones_like(t)  # 1 W for 1 s in the window: 1 J generated
    v = guards.steady_state(t, p, p, -0.05, (1.0, 2.0), 0.1, True, 2.0, math.nan)
    assert not v.ok and "5.0% of the 1 J" in v.reason


# ------------------------------------------------------------------ reproducer 4: bounds and resources
def test_drive_and_control_specs_refuse_nan_inf_and_absurd_values():
    assert "<= 10000 rad/s" in run_error(*SIM, "--drive", "constant-speed:1e300", "--control", "fixed-duty:0.4")
    assert "finite" in run_error(*SIM, "--drive", "constant-speed:nan", "--control", "fixed-duty:0.4")
    line = run_error(*SIM, "--road", "sine:3:0.008", "--control", "piecewise:0:100,nan:200", "--duration", "0.5")
    assert "piecewise damping times must be finite" in line
    for spec in ("constant:inf", "constant:1e300", "piecewise:0:100,1:inf", "fixed-duty:nan"):
        with pytest.raises(SettingsError):
            parse_control(spec)
    with pytest.raises(SettingsError, match="rad/s"):
        parse_drive("constant-speed:inf")


def test_piecewise_segment_after_the_end_warns():
    with pytest.warns(PlausibilityWarning, match="never apply"):
        simulate_harvester(CAR, RIG, Sine(0.008, 3.0), PiecewiseDamping((0.0, 5.0), (1000.0, 2000.0)), 1.0)


def test_every_electrical_parameter_has_an_upper_bound_and_presets_fit():
    for name, f in ElectricalParameters.model_fields.items():
        if name in ("store", "ocv_soc", "ocv_v", "ocv_table"):  # an option and the OCV table (check_ocv_table)
            continue
        kinds = {type(m).__name__ for m in f.metadata}
        assert kinds & {"Le", "Lt"}, name
    assert electrical_parameters("li2019_rig", {"C_in": 470e-6}) == RIG  # the preset validates
    for name, value in (("L_s", 2.0), ("C_in", 11.0), ("r_s", 1e3), ("V_oc", 1e4), ("K_i", 1e9)):
        with pytest.raises(ParameterError, match=name):
            el_with(**{name: value})
    with pytest.raises(ParameterError, match="f_ctrl"):
        el_with(f_ctrl=2 * RIG.f_pwm)


def test_duration_is_capped_and_memory_estimated_before_allocating(monkeypatch):
    monkeypatch.setattr(checks, "memory_budget_bytes", lambda: 2 * 1024**3)
    c470 = ["--set", "C_in=470e-6"]  # the numbers below: the 470 µF chain (8 substeps, 0.2 ms averaged steps)
    line = run_error(*SIM, *c470, "--road", "sine:3:0.008", "--control", "constant:1000", "--duration", "4999")
    assert "needs about 31.3 GiB, more than the 2 GiB" in line  # 5e7 periods x 672 B
    line = run_error(*SINE[:-1], "1e9", "--fidelity", "averaged", *c470)
    assert "5e+12 averaged steps" in line and "at most 200000 s" in line
    assert "PWM periods" in run_error(*SINE[:-1], "6000", *c470)


# ------------------------------------------------------------------ reproducer 5: plausibility warnings
def test_dc_link_far_above_the_back_emf_warns():
    # C_in = 1 µF: L_s pumps the small DC link to ≈ 220 V at each period's start from a 33 V line-to-line EMF
    # (a real effect of the circuit; the rectifier alone lifts C_in at most to twice the EMF)
    with pytest.warns(PlausibilityWarning, match="far above the generator's peak line-to-line back-EMF"):
        r = dyno(el_with(C_in=1e-6))
    assert r.mean("v_dc") > 2 * math.sqrt(3) * RIG.K_e * 64.0


def test_no_power_and_efficiency_at_a_bound_warn():
    d = run_json(*SIM, "--drive", "constant-speed:64", "--control", "fixed-duty:0.0", "--duration", "0.2")
    assert d["power_out_w"] == 0.0 and any("no power" in w or "at a bound" in w for w in d["warnings"])
    with warnings.catch_warnings():
        warnings.simplefilter("error", PlausibilityWarning)  # the preset's dynamometer point draws none
        dyno(RIG, duration=0.2)


# ------------------------------------------------------------------ reproducer 6: wrong types
ROAD, CTL = Sine(0.008, 3.0), ConstantDamping(1000.0)


@pytest.mark.parametrize(
    "call",
    [
        lambda: simulate_harvester(CAR, "el", ROAD, CTL, 1.0),
        lambda: simulate_harvester(CAR, RIG, ROAD, CTL, "1.0"),
        lambda: simulate_harvester(CAR, RIG, ROAD, CTL, None),
        lambda: simulate_harvester(CAR, RIG, ROAD, CTL, True),
        lambda: simulate_harvester(CAR, RIG, ROAD, "constant:1000", 1.0),
        lambda: simulate_harvester(CAR, RIG, "sine:3:0.008", CTL, 1.0),
        lambda: simulate_harvester("li2019_rig", RIG, ROAD, CTL, 1.0),
        lambda: simulate_harvester(CAR, RIG, ROAD, CTL, 1.0, lead="0.016"),
        lambda: simulate_harvester(CAR, RIG, ROAD, CTL, 1.0, substeps=8.5),
        lambda: simulate_harvester(CAR, RIG, ROAD, CTL, 1.0, fidelity=None),
        lambda: simulate_harvester(CAR, RIG, ROAD, CTL, 1.0, fidelity="averaged", averaged_options=[1e-4]),
        lambda: simulate_harvester(CAR, RIG, ROAD, CTL, 1.0, fidelity="averaged", averaged_options={"h": 1}),
        lambda: simulate_harvester(CAR, RIG, ROAD, CTL, 1.0, fidelity="averaged", averaged_options={"step_s": "1"}),
        lambda: simulate_harvester(None, RIG, ConstantSpeed(64.0), FixedDuty(0.0), 0.1, 0.016, resistive_load="10"),
        lambda: simulate_harvester(CAR, RIG, ROAD, CallableDamping(lambda t, s: "x"), 0.01),
        lambda: ConstantDamping("1000"),
        lambda: FixedDuty(None),
        lambda: ConstantSpeed("64"),
        lambda: PiecewiseDamping("01", "12"),
        lambda: PiecewiseDamping((0.0, "1"), (1.0, 2.0)),
        lambda: PiecewiseDamping(0.0, 1.0),
        lambda: CallableDamping("skyhook"),
        lambda: CallableDamping(lambda t, s: 1.0, update_period_s="1ms"),
        lambda: parse_control(1000),
        lambda: parse_drive(64.0),
    ],
)
def test_wrong_types_raise_regensus_errors(call):
    with pytest.raises(RegensusError):
        call()


def test_window_means_from_the_one_pass_scan_match_their_definitions():
    r = simulate_harvester(CAR, RIG, Sine(0.008, 3.0), ConstantDamping(1000.0), 1.0)
    m = r.window_mask()
    s = r.signals
    # oracle: the definitions (mean over the window's rows; Σ F v / Σ v²), to rounding (1e-12 relative)
    assert r.power_in_w == pytest.approx(float(np.mean(s["p_gen"][m])), rel=1e-12)
    assert r.mean("v_dc_mean") == pytest.approx(float(np.mean(s["v_dc_mean"][m])), rel=1e-12)
    F, v = r.damper_force_n[m], s["v_rel"][m]
    assert r.equivalent_damping == pytest.approx(float(np.sum(F * v) / np.sum(v * v)), rel=1e-12)
