"""Tests of the ngspice dynamometer oracle itself (tests/oracles/ngspice_dyno.py).

The oracle is what the package's switched-circuit model is checked against, so it is
checked here on its own terms: the ngspice solution conserves energy, is settled and
step-converged, its conduction-mode label agrees with the textbook CCM/DCM boundary, its
DC link sits below the rectified line-line peak, its sources and diodes are the ones the
docstring says.

Simulated time (ngspice wall time on this 2-vCPU machine in brackets):
* the default CCM case (duty 0.40), the oracle's default run: 18 T_e = 0.442 s, 4 T_e of
  settling + 2 windows of 7 T_e [≈ 5 s];
* a DCM case (duty 0.25, otherwise the same), 8 T_e = 0.196 s: 4 T_e + 2 windows of 2 T_e [≈ 4 s];
* the step-halving pair, 5 T_e = 0.123 s each (2 windows of 1 T_e), max step 1 µs and 0.5 µs [≈ 1.3 + 2 s].
The four runs go two at a time in threads (ngspice is single-threaded): ≈ 10 s of wall time
on an idle 2-vCPU machine, ≈ 15 s of CPU. Skipped when ngspice is not installed (CI
installs it: .ci/run).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from oracles.ngspice_dyno import (
    DYNO,
    diode_voltage,
    electrical_period,
    energy_balance,
    netlist,
    ngspice_available,
    pwl_diode_fit,
    run_dyno,
)

HAVE_NGSPICE = ngspice_available()
needs_ngspice = pytest.mark.skipif(
    not HAVE_NGSPICE, reason="needs ngspice: apt-get install ngspice (.ci/run installs it)"
)

#: stated tolerance of the energy balance: |generator − Σ losses − P(V_oc) − dE/dt| / generator
ENERGY_TOL = 1e-3  # measured: 4e-6 (CCM), 3e-5 (DCM)
DCM_DUTY = 0.25


def _runs():
    """The four ngspice runs, two at a time (ngspice is single-threaded; the machine has 2 vCPUs)."""
    from concurrent.futures import ThreadPoolExecutor

    Te = electrical_period(DYNO)
    jobs = dict(
        ccm=lambda: run_dyno(DYNO, keep_waveforms=True),  # the oracle's default run, 18 T_e
        dcm=lambda: run_dyno(dict(DYNO, duty=DCM_DUTY), t_stop=8 * Te, average_periods=2, keep_waveforms=True),
        h1=lambda: run_dyno(DYNO, t_stop=5 * Te, average_periods=1, t_step=1e-6),
        h05=lambda: run_dyno(DYNO, t_stop=5 * Te, average_periods=1, t_step=0.5e-6),
    )
    with ThreadPoolExecutor(max_workers=2) as ex:
        futs = {k: ex.submit(f) for k, f in jobs.items()}
        return {k: f.result() for k, f in futs.items()}


@pytest.fixture(scope="module")
def runs():
    if not HAVE_NGSPICE:
        pytest.skip("needs ngspice: apt-get install ngspice (.ci/run installs it)")
    return _runs()


@pytest.fixture(scope="module")
def ccm(runs):
    return runs["ccm"]


@pytest.fixture(scope="module")
def dcm(runs):
    return runs["dcm"]


@pytest.fixture(params=["ccm", "dcm"])
def case(request):
    return request.getfixturevalue(request.param)


# ---------------------------------------------------------------- no ngspice needed


def test_netlist_one_diode_model_for_seven_diodes():
    net = netlist(DYNO)
    diodes = [ln.split() for ln in net.splitlines() if ln[:1] == "D"]
    assert len(diodes) == 7 and {d[3] for d in diodes} == {"DPWR"}
    assert sum(ln.startswith(".model") and " D(" in ln for ln in net.splitlines()) == 1
    assert "CJO=0 TT=0" in net
    # freewheeling diode anode at y, cathode at x; battery + at ground through R_bat
    assert ["D7", "y", "x", "DPWR"] in diodes
    assert "RBAT 0 nb 0.1" in net and "VBAT nb y DC 12.0" in net
    # gate: on-time at the 50 % points = pw + t_edge = duty / f_pwm
    pulse = next(ln for ln in net.splitlines() if ln.startswith("VG"))
    vals = [float(x) for x in pulse[pulse.index("(") + 1 : pulse.index(")")].split()]
    assert vals[5] + vals[3] == pytest.approx(DYNO["duty"] / DYNO["f_pwm"], rel=1e-12)


def test_pwl_diode_fit_is_the_least_squares_line():
    V_f, R_d, err = pwl_diode_fit(DYNO["diode"], (0.05, 10.0))
    i = np.linspace(0.05, 10.0, 20001)
    v = diode_voltage(i)
    # independent least squares by the normal equations
    A = np.c_[np.ones_like(i), i]
    ref = np.linalg.solve(A.T @ A, A.T @ v)
    assert V_f == pytest.approx(ref[0], abs=2e-4) and R_d == pytest.approx(ref[1], rel=2e-3)
    assert err == pytest.approx(np.max(np.abs(V_f + R_d * i - v)), abs=1e-4)
    # the error of a line through a concave log curve is largest at the low-current end
    assert abs(V_f + R_d * 0.05 - diode_voltage(0.05)) == pytest.approx(err, rel=1e-3)
    assert 0.2 < V_f < 0.5 and DYNO["diode"]["RS"] < R_d < 0.05
    # a narrower range fits better
    assert pwl_diode_fit(DYNO["diode"], (2.0, 10.0))[2] < err


# ---------------------------------------------------------------- ngspice runs


@needs_ngspice
def test_emf_sources_are_the_stated_three_phase_set(ccm):
    w, P = ccm.waveforms, ccm.params
    t = w["time"]
    E, th = P["K_e"] * P["omega_m"], P["p"] * P["omega_m"] * t
    for l, ph in zip("abc", (0.0, -2 * math.pi / 3, 2 * math.pi / 3)):
        np.testing.assert_allclose(w[f"v({l}e)"] - w["v(n)"], E * np.sin(th + ph), atol=1e-6 * E)


@needs_ngspice
def test_ngspice_diodes_follow_the_fitted_curve(ccm):
    """The curve pwl_diode_fit fits is the one ngspice solves (same V_T, RS, no GMIN effect).

    Exception: at the first two time points after D7 turns on (the switch has just opened,
    the snubber capacitor is discharging, a few ns after the edge) the device current that
    ngspice stores lags its terminal voltage by up to ~7 mV; those points are checked with
    the looser bound only.
    """
    w = ccm.waveforms
    for name, an, ca in (("d1", "a", "dcp"), ("d4", "0", "a"), ("d7", "y", "x")):
        i = w[f"i(@{name}[id])"]
        vd = (0 if an == "0" else w[f"v({an})"]) - (0 if ca == "0" else w[f"v({ca})"])
        on = i > 0.05
        settled = on & np.r_[False, False, on[1:-1] & on[:-2]]  # on for 3 consecutive points
        assert settled.sum() > 1000 and settled.sum() > 0.95 * on.sum()
        np.testing.assert_allclose(vd[settled], diode_voltage(i[settled]), atol=2e-4)
        np.testing.assert_allclose(vd[on], diode_voltage(i[on]), atol=1e-2)


@needs_ngspice
def test_energy_balance_closes(case):
    eb = energy_balance(case)
    assert abs(eb["relative_residual"]) < ENERGY_TOL, eb
    # steady state: the stored energy does not drift over the averaging window
    assert abs(eb["storage_rate"]) < 1e-3 * eb["generator"], eb  # measured 6e-6 (CCM), 9e-5 (DCM)
    for k in ("copper_rs", "diodes", "switch", "inductor_R", "battery_R", "battery_emf", "snubbers"):
        assert eb[k] > 0, (k, eb)
    # the snubbers (a numerical necessity) take a negligible share
    assert eb["snubbers"] < 2e-3 * eb["generator"]
    assert case.generator_power_w == pytest.approx(eb["generator"], rel=1e-12)
    # battery power at the terminals = power into V_oc + its internal loss
    assert case.battery_power_w == pytest.approx(eb["battery_emf"] + eb["battery_R"], rel=1e-9)


@needs_ngspice
def test_settled(case):
    # CCM: the default windows of 7 T_e (≈ a whole number of PWM periods), measured 1.4e-6;
    # DCM: windows of 2 T_e (= 490.87 PWM periods), measured 1.3e-4, the PWM/electrical beat
    assert case.settle_check < (1e-5 if case.average_periods == 7 else 5e-4), case.settle_changes
    assert case.battery_current_a > 0 and case.battery_voltage_v > DYNO["V_oc"]


@needs_ngspice
def test_conduction_mode_matches_textbook_boundary(ccm, dcm):
    # textbook CCM/DCM boundary: the inductor current reaches zero iff mean < ripple/2
    for r, mode in ((ccm, "ccm"), (dcm, "dcm")):
        assert r.conduction_mode == mode
        assert (r.inductor_current_mean_a > r.inductor_current_ripple_a / 2) == (mode == "ccm")
    assert ccm.inductor_current_min_a > 0.5 * ccm.inductor_current_mean_a
    assert dcm.inductor_current_min_a < 0.02 * dcm.inductor_current_ripple_a


@needs_ngspice
def test_ripple_matches_the_on_state_slope(ccm, dcm):
    """Ripple = on-state slope × αT: (V_dc − (R_on + R_Lf) i_L)/L_f in CCM, V_dc/L_f from zero in DCM."""
    P = DYNO
    T = 1 / P["f_pwm"]
    v_on = ccm.dc_link_voltage_v - (P["R_on"] + P["R_Lf"]) * ccm.inductor_current_mean_a
    assert ccm.inductor_current_ripple_a == pytest.approx(v_on * P["duty"] * T / P["L_f"], rel=0.03)
    assert dcm.inductor_current_ripple_a == pytest.approx(dcm.dc_link_voltage_v * DCM_DUTY * T / P["L_f"], rel=0.02)


@needs_ngspice
def test_dc_link_below_rectified_line_line_peak(case):
    E = DYNO["K_e"] * DYNO["omega_m"]
    assert 0 < case.dc_link_voltage_v < math.sqrt(3) * E
    # ... and under load below the open-circuit mean of the rectified line-line voltage
    assert case.dc_link_voltage_v < 3 * math.sqrt(3) * E / math.pi


@needs_ngspice
def test_step_halving_changes_the_means_by_less_than_0p3_percent(runs):
    r1, r2 = runs["h1"], runs["h05"]  # 5 T_e, the same 1-T_e window, max step 1 µs and 0.5 µs
    for k in (
        "generator_power_w",
        "battery_current_a",
        "battery_power_w",
        "dc_link_voltage_v",
        "inductor_current_mean_a",
        "inductor_current_ripple_a",
    ):
        a, b = getattr(r1, k), getattr(r2, k)
        assert abs(a / b - 1) < 3e-3, (k, a, b)  # measured ≤ 1.2e-4 (ripple), ≤ 1e-5 (the means)
