"""Fourth hostile pass, over the damping controller's options (issue 22): the current loop's gains and sample rate,
the DC link, the limits, the references and laws, on every command that takes them (`simulate` on a road and on the
dynamometer at both fidelities, `study laws`, `study rig-efficiency`, `route`, and the commands that take no
controller at all).

Each case runs in-process through the console entry point (tests/cli_helpers.run_main: usage errors are one line
too). Expected: exit 2 with exactly one stderr line holding a substring and no traceback; exit 3 (a result failing
its own check) with one line; or exit 0 with a value checked against an independent oracle, or with a named warning.
"""

from __future__ import annotations

import json
import math

import pytest

from cli_helpers import run_main

RIG = ["simulate", "--preset", "li2019_rig"]
ROAD = [*RIG, "--road", "sine:3:0.008", "--duration", "0.5"]  # refused before any run: the duration is never spent
CHAIN = [*ROAD, "--control", "constant:1000"]
AVG = [*CHAIN, "--fidelity", "averaged"]
DYNO = [*RIG, "--drive", "constant-speed:64", "--duration", "0.2"]
CAR = ["simulate", "--preset", "li2019_car", "--road", "iso:C:20:1", "--duration", "0.5"]
LAWS = ["study", "laws", "--preset", "li2019_rig", "--duration", "0.5"]
RIGEFF = ["study", "rig-efficiency", "--duration", "0.5"]

#: the rig's ball screw: G = 2π/lead [rad/m], lead 0.016 m
G = 2 * math.pi / 0.016

# (case id, args, substring of the one stderr line): exit 2, one line, no traceback
REFUSED = [
    # --- the current loop's gains (theory §3.3): finite, in range, numbers
    ("K_p-nan", [*CHAIN, "--set", "K_p=nan"], "K_p = nan is invalid"),
    ("K_p-negative", [*CHAIN, "--set", "K_p=-1"], "must be in [0, 10000]"),
    ("K_p-inf", [*CHAIN, "--set", "K_p=inf"], "finite number"),
    ("K_p-text", [*CHAIN, "--set", "K_p=fast"], "must be a number"),
    ("K_p-huge", [*CHAIN, "--set", "K_p=1e9"], "must be in [0, 10000]"),
    ("K_p-empty", [*CHAIN, "--set", "K_p="], "must be a number"),
    ("K_p-bom-name", [*CHAIN, "--set", "\ufeffK_p=0.5"], "did you mean K_p?"),
    ("K_i-negative", [*CHAIN, "--set", "K_i=-5"], "K_i = -5.0 is invalid"),
    ("K_i-nan-averaged", [*AVG, "--set", "K_i=nan"], "finite number"),
    ("K_i-huge-averaged", [*AVG, "--set", "K_i=1e12"], "must be in [0, 1e+08]"),
    # --- the DC link, the PWM and the sample rate the rule reads
    ("C_in-zero", [*CHAIN, "--set", "C_in=0"], "C_in = 0.0 is invalid"),
    ("C_in-negative", [*CHAIN, "--set", "C_in=-1e-6"], "C_in = -1e-06 is invalid"),
    ("C_in-nan", [*CHAIN, "--set", "C_in=nan"], "finite number"),
    ("C_in-tiny", [*CHAIN, "--set", "C_in=1e-12"], "too fast for the switched model"),
    ("f_pwm-zero", [*CHAIN, "--set", "f_pwm=0"], "f_pwm = 0.0 is invalid"),
    ("f_ctrl-above-f_pwm", [*CHAIN, "--set", "f_ctrl=20000"], "at most f_pwm"),
    ("f_ctrl-zero", [*CHAIN, "--set", "f_ctrl=0"], "f_ctrl = 0.0 is invalid"),
    ("duty_max-1", [*CHAIN, "--set", "duty_max=1"], "duty_max = 1.0 is invalid"),
    ("duty_min-above-duty_max", [*CHAIN, "--set", "duty_min=0.95"], "must be below duty_max"),
    # --- gains where no controller runs
    (
        "K_p-fixed-duty",
        [*DYNO, "--control", "fixed-duty:0.4", "--set", "K_p=1"],
        "a fixed duty bypasses the controller",
    ),
    ("K_i-fixed-duty", [*DYNO, "--control", "fixed-duty:0.4", "--set", "K_i=100"], "fixed duty"),
    ("K_p-linear-car", [*RIG, "--road", "sine:3:0.008", "--duration", "0.5", "--set", "K_p=0.5"], "electrical-chain"),
    ("K_p-semi-active-car", [*CAR, "--control", "skyhook:1000", "--set", "K_p=0.5"], "electrical-chain"),
    ("K_p-route-vehicle", ["route", "{route}", "--set", "K_p=0.5"], "electrical-chain parameter(s)"),
    ("K_p-route-rig", ["route", "{route}", "--preset", "li2019_rig", "--set", "K_p=0.5"], "electrical-chain"),
    ("control-route", ["route", "{route}", "--control", "constant:1000"], "No such option: --control"),
    ("control-modes", ["modes", "--preset", "li2019_rig", "--control", "constant:1000"], "No such option: --control"),
    ("control-random", ["random", "--preset", "li2019_rig", "--control", "skyhook:2500"], "No such option: --control"),
    ("control-rig-efficiency", [*RIGEFF, "--control", "constant:1000"], "No such option: --control"),
    ("substeps-rig-efficiency", [*RIGEFF, "--substeps", "4"], "No such option: --substeps"),
    ("substeps-laws", [*LAWS, "--laws", "skyhook:2500", "--substeps", "4"], "No such option: --substeps"),
    ("fidelity-laws", [*LAWS, "--laws", "skyhook:2500", "--fidelity", "averaged"], "No such option: --fidelity"),
    ("set-laws", [*LAWS, "--laws", "skyhook:2500", "--set", "K_p=0.5"], "No such option: --set"),
    # --- references and laws: gains, bounds, forms
    ("skyhook-c-min-text", [*ROAD, "--control", "skyhook:2500", "--c-min", "abc"], "Invalid value for '--c-min'"),
    ("skyhook-c-min-inf", [*ROAD, "--control", "skyhook:2500", "--c-min", "inf"], "c_min must be in"),
    ("groundhook-negative", [*ROAD, "--control", "groundhook:-1"], "groundhook gain '-1'"),
    ("hybrid-three-gains", [*ROAD, "--control", "hybrid:1:2:3"], "takes 2 gain(s)"),
    ("add-nan", [*ROAD, "--control", "add:nan"], "add gain 'nan'"),
    ("skyhook-no-gain", [*ROAD, "--control", "skyhook"], "takes 1 gain(s)"),
    ("skyhook-empty-gain", [*ROAD, "--control", "skyhook:"], "skyhook gain ''"),
    ("constant-bom", [*ROAD, "--control", "\ufeffconstant:1000"], "cannot read control"),
    ("constant-thousands-comma", [*ROAD, "--control", "constant:1,000"], "cannot read control 'constant:1,000'"),
    ("constant-hex", [*ROAD, "--control", "constant:0x10"], "cannot read control"),
    ("piecewise-empty", [*ROAD, "--control", "piecewise:"], "starting at 0"),
    ("piecewise-nan-time", [*ROAD, "--control", "piecewise:0:1000,nan:500"], "must be finite"),
    ("piecewise-huge-time", [*ROAD, "--control", "piecewise:0:1000,1e20:500"], "at most 1e+09 s"),
    ("fixed-duty-nan", [*DYNO, "--control", "fixed-duty:nan"], "duty must be in [0, 1)"),
    ("constant-c-min-on-dyno", [*DYNO, "--control", "constant:1000", "--c-min", "1000"], "drop --c-min"),
    ("law-on-dyno", [*DYNO, "--control", "groundhook:1000"], "dynamometer"),
    ("substeps-0", [*CHAIN, "--substeps", "0"], "between 2 and 1000"),
    ("substeps-negative", [*CHAIN, "--substeps", "-3"], "between 2 and 1000"),
    ("substeps-text", [*CHAIN, "--substeps", "many"], "Invalid value for '--substeps'"),
    ("substeps-float", [*CHAIN, "--substeps", "2.5"], "Invalid value for '--substeps'"),
    ("fidelity-upper-case", [*CHAIN, "--fidelity", "AVERAGED"], "got 'AVERAGED'"),
    # --- study laws
    ("laws-empty", [*LAWS, "--laws", ""], "empty entry"),
    ("laws-lone-comma", [*LAWS, "--laws", ","], "empty entry"),
    ("laws-repeated", [*LAWS, "--laws", "skyhook:2500,skyhook:2500"], "the laws repeat"),
    ("laws-bad-gain", [*LAWS, "--laws", "skyhook:abc"], "skyhook gain 'abc'"),
    ("laws-c-min-negative", [*LAWS, "--laws", "skyhook:2500", "--c-min", "-10"], "passive hardware only brakes"),
    ("laws-c-min-above-c-max", [*LAWS, "--laws", "skyhook:2500", "--c-min", "12000"], "must not exceed c_max"),
    ("laws-c-max-nan", [*LAWS, "--laws", "skyhook:2500", "--c-max", "nan"], "c_max must be in"),
    ("laws-c-min-missing-value", [*LAWS, "--laws", "skyhook:2500", "--c-min", "--c-max"], "Invalid value"),
    ("laws-duration-0", [*LAWS, "--laws", "skyhook:2500", "--duration", "0"], "duration must be > 0"),
    ("laws-duration-negative", [*LAWS, "--laws", "skyhook:2500", "--duration", "-1"], "duration must be > 0"),
    ("laws-converter-bogus", [*LAWS, "--laws", "skyhook:2500", "--converter", "active"], "passive or bidirectional"),
    ("laws-bidirectional-c-min-0", [*LAWS, "--laws", "skyhook:2500", "--converter", "bidirectional"], "--c-min < 0"),
    ("laws-constant-outside-bounds", [*LAWS, "--laws", "constant:12000"], "lies outside --c-min"),
    ("laws-fixed-duty", [*LAWS, "--laws", "fixed-duty:0.3"], "cannot read the damping law"),
    ("laws-piecewise", [*LAWS, "--laws", "piecewise:0:1000"], "cannot read the damping law"),
    # --- study rig-efficiency
    ("rigeff-K_p-nan", [*RIGEFF, "--set", "K_p=nan"], "K_p = nan is invalid"),
    ("rigeff-fidelity-bogus", [*RIGEFF, "--fidelity", "exact"], "got 'exact'"),
    ("rigeff-duration-0", [*RIGEFF[:2], "--duration", "0"], "duration must be finite and > 0"),
    ("rigeff-preset-without-chain", [*RIGEFF, "--preset", "li2019_car_passive"], "has no electrical chain"),
    ("rigeff-C_in-0", [*RIGEFF, "--set", "C_in=0"], "C_in = 0.0 is invalid"),
    ("rigeff-unknown-symbol", [*RIGEFF, "--set", "bogus=1"], "unknown parameter 'bogus'"),
]

# (case id, args, substring of the one stderr line): exit 3, a run whose result fails its own check
FAILED_CHECK = [
    (
        "K_i-far-beyond-the-rule",
        [*DYNO, "--control", "constant:500", "--set", "K_i=1e6"],
        "energy balance does not close",
    ),
    ("chain-not-settled", [*CHAIN, "--set", "K_p=0.5"], "not in steady state"),
    ("averaged-not-settled", [*AVG, "--set", "K_p=0.5"], "not in steady state"),
]


def _route(tmp_path) -> str:
    p = tmp_path / "route.toml"
    p.write_text('[[segment]]\nroad_class = "C"\nspeed_m_s = 20\nlength_m = 1000\n', encoding="utf-8")
    return str(p)


def _one_line(err: str) -> str:
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


@pytest.mark.parametrize("args, needle", [pytest.param(a, n, id=i) for i, a, n in REFUSED])
def test_refused_with_one_line(tmp_path, args, needle):
    route = _route(tmp_path)
    code, out, err = run_main([a.replace("{route}", route) for a in args])
    assert code == 2, (out, err)
    assert needle in _one_line(err)


@pytest.mark.parametrize("args, needle", [pytest.param(a, n, id=i) for i, a, n in FAILED_CHECK])
def test_failing_its_own_check(args, needle):
    code, out, err = run_main(args)
    assert code == 3, (out, err)
    assert needle in _one_line(err)


def _json(args) -> tuple[dict, str]:
    code, out, err = run_main([*args, "--json"])
    assert code == 0, err
    return json.loads(out), err


# the dynamometer at 64 rad/s under constant:C: the mean braking torque is the reference's, T = C ω / G², so the
# generator's power is P_in = C ω² / G² (closed form); the RMS tracking error is the 6-pulse ripple, which the mean
# does not see. Tolerance 2 % (the ripple's and the PWM's share of the mean; measured within 0.3 %, and 5 % at the
# old 470 µF link, whose pulsed bridge current the controller cannot smooth: kept out of these cases)
DYNO_OK = [
    ("default-gains", ["--control", "constant:500"], 500.0),
    ("default-gains-averaged", ["--control", "constant:500", "--fidelity", "averaged"], 500.0),
    ("K_p-0", ["--control", "constant:500", "--set", "K_p=0"], 500.0),
    ("K_p-0.3-K_i-100", ["--control", "constant:500", "--set", "K_p=0.3", "--set", "K_i=100"], 500.0),
    ("K_i-0-averaged", ["--control", "constant:500", "--set", "K_i=0", "--fidelity", "averaged"], 500.0),
    ("f_ctrl-5000", ["--control", "constant:500", "--set", "f_ctrl=5000"], 500.0),
    ("large-reference", ["--control", "constant:5000"], 5000.0),
    ("large-reference-averaged", ["--control", "constant:5000", "--fidelity", "averaged"], 5000.0),
]


@pytest.mark.parametrize("extra, c", [pytest.param(a, c, id=i) for i, a, c in DYNO_OK])
def test_dynamometer_power_follows_the_reference(extra, c):
    s, _ = _json([*DYNO, *extra])
    assert s["power_in_w"] == pytest.approx(c * 64.0**2 / G**2, rel=0.02)
    assert s["torque_tracking_error_relative"] < 0.3


@pytest.mark.parametrize("fidelity", ["switched", "averaged"])
def test_dynamometer_max_harvest_at_the_bridge_limit(fidelity):
    # max-harvest sets the machine's matched damping (theory §10.10; 7794 N·s/m on li2019_rig), whose torque
    # 7794·64/G² = 3.23 N·m lies near the bridge's capacity at 64 rad/s with the DC link at its lowest (3.6 N·m,
    # control_loop.bridge_torque_capacity): the chain harvests at most the reference's c ω²/G² = 207 W and, the
    # capacity binding on the 6-pulse troughs, no less than 90 % of it (measured 198 W switched)
    from regensus.harvesting.control_loop import bridge_torque_capacity, lowest_dc_link
    from regensus.harvesting.references import chain_machine, parse_control
    from regensus.parameters.presets import electrical_parameters

    el = electrical_parameters("li2019_rig")
    c = parse_control("max-harvest", chain_machine(el, 0.016)).c_eq
    s, _ = _json([*DYNO, "--control", "max-harvest", "--fidelity", fidelity])
    p_ref = c * 64.0**2 / G**2
    assert 0.9 * p_ref < s["power_in_w"] <= p_ref * (1 + 2e-3)
    cap = float(bridge_torque_capacity(el, 64.0, lowest_dc_link(el, 64.0, 12.65)))  # the battery at ~12.65 V
    assert c * 64.0 / G**2 < cap < 1.2 * c * 64.0 / G**2


@pytest.mark.parametrize("fidelity", ["switched", "averaged"])
def test_dynamometer_torque_limit(fidelity):
    # T_max = 0.2 N·m below the reference's 1000·64/G² = 0.415 N·m: the controller tracks the clipped reference,
    # so P_in = T_max ω = 12.8 W (closed form, 2 %: the ripple) and the torque limit acts all the time
    s, _ = _json([*DYNO, "--control", "constant:1000", "--set", "T_max=0.2", "--fidelity", fidelity])
    assert s["power_in_w"] == pytest.approx(0.2 * 64.0, rel=0.02)
    assert s["torque_limited_fraction"] == pytest.approx(1.0, abs=1e-9)


def test_dynamometer_current_limit_cuts_the_power():
    # I_max = 1 A caps the inductor's peak: the store takes far less than the unlimited 13.3 W and the limit acts
    s, _ = _json([*DYNO, "--control", "constant:500", "--set", "I_max=1"])
    assert s["power_in_w"] < 0.2 * 13.3
    assert s["current_limited_fraction"] > 0.5


def test_gain_far_above_the_rule_warns():
    # K_p = 100 (the rule's is 0.7, theory §3.3) breaks the loop's margins: the run answers, and says the torque does
    # not follow its reference (RMS error above the reference's: the tracking warning's threshold of 1)
    s, err = _json([*DYNO, "--control", "constant:500", "--set", "K_p=100"])
    assert s["torque_tracking_error_relative"] > 1.0
    assert "does not follow its reference" in err
    assert any("does not follow its reference" in w for w in s["warnings"])


def test_skyhook_with_c_min_on_the_rig_road():
    # skyhook:2500 with c_min 1000 on ISO C, 1 s averaged: the energy ledger closes (conservation, 1e-2) and the
    # tracking error lies above the bridge's floor's order (0.2 on the full 20 s run) and below 1 (no warning)
    args = [*RIG, "--road", "iso:C:20:1", "--duration", "1", "--control", "skyhook:2500", "--c-min", "1000"]
    s, err = _json([*args, "--fidelity", "averaged"])
    assert abs(s["energy_relative_residual"]) < 1e-2
    assert 0.1 < s["torque_tracking_error_relative"] < 1.0
    assert "does not follow" not in err


def test_laws_study_on_the_rig():
    # study laws on the rig with c_min 1000 (the ideal semi-active rig, theory §10.10): two rows, each harvesting,
    # each ledger closed (conservation: 1e-6 relative), the bounds echoed
    s, _ = _json([*LAWS, "--laws", "skyhook:2500,constant:1000", "--c-min", "1000"])
    assert [r["label"] for r in s["laws"]] == ["skyhook:2500", "constant:1000"]
    assert s["c_min"] == 1000.0
    for r in s["laws"]:
        assert r["power_harvested_mean_w"] > 0
        assert abs(r["energy_relative_residual"]) < 1e-6


def test_rig_efficiency_floor_below_the_achieved_error(tmp_path):
    # study rig-efficiency, averaged, K_p = 0.5: every frequency's tracking error lies above its floor (the floor is
    # a lower bound: 2 % for the averaged rows' pairing of ω at the row middle)
    s, _ = _json(["study", "rig-efficiency", "--fidelity", "averaged", "--set", "K_p=0.5", "--output", str(tmp_path)])
    rows = s["tracking"]
    assert len(rows) >= 4
    for r in rows:
        assert r["tracking_error_relative"] >= r["tracking_floor_relative"] * (1 - 2e-2)
        assert r["tracking_error_relative"] <= 0.15  # the target holds with a smaller K_p too
