"""The damping controller of issue 22 (theory §3.3, §10.6): the current loop with the DC-link conductance schedule,
its gain rule and small-signal margins, the bridge's tracking floor, and the tracking targets at both fidelities."""

import math

import numpy as np
import pytest

from regensus.harvesting.chain import simulate_harvester
from regensus.harvesting.control_loop import (
    bridge_torque_capacity,
    loop_design,
    loop_transfer,
    lowest_dc_link,
    tracking_floor,
)
from regensus.harvesting.references import ConstantDamping
from regensus.mechanics.quarter_car import QuarterCar
from regensus.parameters.presets import electrical_parameters
from regensus.roads import Sine
from regensus.roads.parse import parse_road

EL = electrical_parameters("li2019_rig")
CAR = QuarterCar.from_preset("li2019_rig")


def rig(f_hz: float, fidelity: str, **elec):
    el = electrical_parameters("li2019_rig", elec) if elec else EL
    return simulate_harvester(CAR, el, Sine(0.008, f_hz), ConstantDamping(1000.0), 3.0, fidelity=fidelity)


@pytest.fixture(scope="module")
def rig_runs():
    return {(f, fid): rig(f, fid) for f in (1.0, 1.5, 2.0, 3.0, 4.0) for fid in ("switched", "averaged")}


@pytest.mark.parametrize("f_hz", [1.0, 1.5, 2.0, 3.0, 4.0])
def test_rig_tracking_target_both_fidelities(rig_runs, f_hz):
    # issue 22 target: relative RMS tracking error <= 0.15 on the rig's 8 mm sines at 1000 N·s/m, at both
    # fidelities (measured switched 0.126/0.05/0.056/0.078/0.101 at 1/1.5/2/3/4 Hz with the 6-pulse feedforward,
    # 0.122/0.059/0.071/0.107/0.138 without; main had 0.28/0.30/0.55/0.55/0.58),
    # or within 0.05 of the bridge's floor where that is higher (it is not: at most 0.10 at 1 Hz)
    for fid in ("switched", "averaged"):
        r = rig_runs[(f_hz, fid)]
        floor = tracking_floor(r, EL)
        assert r.torque_tracking_error_relative <= max(0.15, floor + 0.05), (fid, f_hz)
        # no controller tracks below the floor; the averaged chain sits on it at 1 Hz (measured 0.10393 against
        # 0.10404: its bridge is the floor's model, the 1e-3 the row-middle pairing of ω)
        assert r.torque_tracking_error_relative >= floor * (1 - 2e-2)


@pytest.mark.parametrize("f_hz", [1.0, 1.5, 2.0, 3.0, 4.0])
def test_rig_fidelities_agree_in_power(rig_runs, f_hz):
    # issue 22: the two fidelities within 2 % of each other in P_in (measured <= 1.1 %, at 4 Hz)
    p_sw = rig_runs[(f_hz, "switched")].power_in_w
    p_av = rig_runs[(f_hz, "averaged")].power_in_w
    assert p_av == pytest.approx(p_sw, rel=0.02)


def test_iso_c_constant_damping_target():
    # ISO C at 20 m/s, constant:1000, 10 s: <= 0.25 at both fidelities (measured switched 0.093 (0.157 without the
    # 6-pulse feedforward), averaged 0.045; main 0.57, 0.54) and P_in within 2 % (measured 15.78 / 15.78 W)
    road = parse_road("iso:C:20:1")
    runs = {
        fid: simulate_harvester(CAR, EL, road, ConstantDamping(1000.0), 10.0, fidelity=fid)
        for fid in ("switched", "averaged")
    }
    for fid, r in runs.items():
        assert r.torque_tracking_error_relative <= 0.25, fid
    assert runs["averaged"].power_in_w == pytest.approx(runs["switched"].power_in_w, rel=0.02)


def test_iso_c_skyhook_near_its_floor():
    # ISO C at 20 m/s, skyhook:2500 with c_min = 1000 N·s/m, 20 s, both fidelities. The law asks near the bridge's
    # capacity at low speed, so the floor is above 0.2 and the target is max(0.25, floor + 0.05). Measured:
    # switched 0.237 (0.259 before the 6-pulse feedforward of theory §3.3) against its floor 0.216, averaged 0.2536
    # against 0.2045 (the floor with the current's rise through L_s after the dead zone; the static floor 0.206 /
    # 0.198): switched within the 0.25 outright, averaged 0.049 above its floor; main's duty PI had 0.49 / 0.45. The
    # fidelities within 2 % in P_in (measured 17.20 / 17.22 W). With c_min = 0 the tracked skyhook leaves the rig's
    # undamped wheel hop free (the ideal semi-active rig reaches 2000 rad/s on this road): theory §10.6.
    from regensus.harvesting.references import law_control
    from regensus.mechanics.control_laws import DampingLaw

    ctl = law_control(DampingLaw("skyhook", (2500.0,), c_min=1000.0, c_max=1e4))
    road = parse_road("iso:C:20:1")
    runs = {
        "switched": simulate_harvester(CAR, EL, road, ctl, 20.0),
        "averaged": simulate_harvester(CAR, EL, road, ctl, 20.0, fidelity="averaged"),
    }
    for fid, r in runs.items():
        static, floor = tracking_floor(r, EL, rise=False), tracking_floor(r, EL)
        assert 0.15 < static <= floor, fid  # a reference the bridge cannot carry all the time
        e = r.torque_tracking_error_relative
        assert floor * (1 - 2e-2) <= e <= max(0.25, floor + 0.05), fid
    assert runs["switched"].torque_tracking_error_relative <= 0.25
    assert runs["averaged"].power_in_w == pytest.approx(runs["switched"].power_in_w, rel=0.02)


def test_floor_of_a_sine_speed_in_closed_form():
    # oracle (closed form): for ω = W sin t and T_ref = k ω with k far below what the bridge and converter can give
    # (k_r²/(2r_s + 2R_d + 2L_f f_pwm/duty_max²) ≈ 0.03 N·m·s), the bridge gives nothing while k_r|ω| < 2 V_f
    # (|sin t| < a, a = 2V_f/(k_r W)) and, past a sliver of relative width ≈ 3e-3, more than k|ω| elsewhere. The
    # floor is then the square root of the dead zone's share of the mean square, (2φ − sin 2φ)/π with φ = asin a;
    # tolerance 1e-2 relative (the sliver and the quadrature on 200000 points)
    class R:
        fidelity = "switched"

    t = np.linspace(0.0, 2 * np.pi, 200000, endpoint=False)
    W, k, v_o = 20.0, 1e-4, 12.0
    kr = 3 * math.sqrt(3) / math.pi * EL.K_e
    a = 2 * EL.V_f / (kr * W)
    omega = W * np.sin(t)
    r = R()
    r.window_rows = slice(None)
    r.signals = {"omega": omega, "v_out": np.full(t.size, v_o), "t_s": t}
    r.torque_tracking_error = lambda: (k * omega, np.zeros_like(omega))
    phi = math.asin(a)
    expected = math.sqrt((2 * phi - math.sin(2 * phi)) / math.pi)
    v_link = lowest_dc_link(EL, omega, v_o)
    # the converter's lowest link: (v_o + V_f)(1 − duty_max)/duty_max at most (1.406 V here), 0 in the dead zone
    assert np.max(v_link) == pytest.approx(12.65 * 0.1 / 0.9, rel=1e-9)
    assert np.all(v_link[np.abs(omega) * kr < 2 * EL.V_f] == 0.0)
    on = np.abs(omega) * kr > 2 * EL.V_f * 1.01  # past the sliver the capacity exceeds the reference
    assert np.all(bridge_torque_capacity(EL, omega[on], v_link[on]) >= k * np.abs(omega[on]))
    assert np.all(bridge_torque_capacity(EL, omega[np.abs(omega) * kr <= 2 * EL.V_f], 0.0) == 0.0)  # dead zone
    static = tracking_floor(r, EL, rise=False)
    assert static == pytest.approx(expected, rel=1e-2)
    # the current's rise through L_s after the dead zone adds almost nothing to so small a reference (2.6e-4 N·m at
    # the zone's edge); the full floor is never below the static one (its paths obey the capacity too)
    assert static <= tracking_floor(r, EL) <= static * 1.02


class _Record:
    """A result holding only what the floor reads: one fidelity's rows, the window all of them."""

    fidelity = "switched"
    window_rows = slice(None)

    def __init__(self, t, omega, ref, v_o=12.0):
        self.signals = {"omega": omega, "v_out": np.full(t.size, v_o), "t_s": t}
        self._ref = ref

    def torque_tracking_error(self):
        return self._ref, np.zeros_like(self._ref)


def test_floor_counts_the_current_rise_after_the_dead_zone():
    # oracle (closed form): the rotor below the dead zone (1 rad/s: k_r|ω| = 0.50 V < 2 V_f) for 5 ms with no
    # reference, then at W = 40 rad/s asking T1 = 0.5 N·m, well below the capacity (1.9 N·m at the lowest DC link).
    # Inside the dead zone the bridge carries nothing, so the current starts at 0 and at best rises as
    # 2 L_s dI/dt = E − b I with the DC link at 0 V (E = k_r W − 2 V_f, b = 2 r_s + 2 R_d + k_c W):
    # I(t) = (E/b)(1 − exp(−b t/(2 L_s))) until T(I) = (k_r − k_c I) I reaches T1, after which it tracks. The floor
    # gives each 0.1 ms row the torque of the current at the row's end (a lower bound: a rising current's row mean is
    # less), so its value is sqrt(Σ_k (T1 − T(I((k+1)T)))⁺² T / t_total) / RMS(T_ref) from the closed-form I(t);
    # tolerance 2 % (the programme's 4000 current levels, rounded up). It stays below the continuous-time value
    # (the same integral over the closed-form rise on 1e6 points) and the static floor is 0 (T1 below the capacity)
    T = 1e-4
    t = np.arange(0.0, 0.015, T)
    omega = np.where(t < 0.005 - 1e-12, 1.0, 40.0)
    ref = np.where(t < 0.005 - 1e-12, 0.0, 0.5)
    r = _Record(t, omega, ref)
    kr = 3 * math.sqrt(3) / math.pi * EL.K_e
    kc = 3 * EL.p * EL.L_s / math.pi
    E = kr * 40.0 - 2 * EL.V_f
    b = 2 * EL.r_s + 2 * EL.R_d + kc * 40.0
    i1 = (kr - math.sqrt(kr * kr - 4 * kc * 0.5)) / (2 * kc)  # the current of T1

    def rise(x):
        return E / b * (1 - np.exp(-b * x / (2 * EL.L_s)))

    rms_ref = math.sqrt(np.mean(ref**2))
    i_end = np.minimum(rise((np.arange(100) + 1) * T), i1)
    discrete = math.sqrt(np.sum((0.5 - (kr - kc * i_end) * i_end) ** 2) * T / (t.size * T)) / rms_ref
    t_rise = -2 * EL.L_s / b * math.log(1 - i1 * b / E)
    tau = np.linspace(0.0, t_rise, 1_000_001)
    i = rise(tau)
    continuous = math.sqrt(np.trapezoid((0.5 - (kr - kc * i) * i) ** 2, tau) / (t.size * T)) / rms_ref
    assert 0.3e-3 < t_rise < 1e-3  # a rise over several rows
    assert tracking_floor(r, EL, rise=False) == 0.0
    floor = tracking_floor(r, EL)
    assert floor == pytest.approx(discrete, rel=2e-2)
    assert floor < continuous


def test_floor_counts_a_reference_the_bridge_cannot_brake():
    # passivity: the bridge only brakes, its torque has the sign of ω; a reference of the other sign (T_ref ω < 0)
    # is missed by at least its magnitude. Oracle: half the rows ask −0.2 N·m at +40 rad/s, half +0.2 N·m; the
    # trackable half costs nothing, so the floor is sqrt(1/2) (exact to 1e-9 statically; 1e-3 with the rise, the
    # programme's grid of the current)
    t = np.arange(0.0, 0.02, 1e-4)
    ref = np.where(t < 0.01, -0.2, 0.2)
    r = _Record(t, np.full(t.size, 40.0), ref)
    assert tracking_floor(r, EL, rise=False) == pytest.approx(math.sqrt(0.5), rel=1e-9)
    assert tracking_floor(r, EL) == pytest.approx(math.sqrt(0.5), rel=1e-3)


def test_six_pulse_terms_against_their_closed_forms():
    # oracle: the line-to-line spread σ(θ) = max_k sin(θ − φ_k) − min_k sin(θ − φ_k) lies in [3/2, √3] and averages
    # 3√3/π over the electrical turn (quadrature on 60000 points, 1e-6); the capacitor current i_ff is
    # −C_in K_e|ω| p ω dσ/dθ, checked against a central difference of σ (1e-5 relative, away from the sector kinks)
    from regensus.harvesting.chain import param_vector
    from regensus.harvesting.switched import _phase_sines, six_pulse_feedforward

    P = param_vector(CAR, EL, 0.016, 0.0, ConstantDamping(1000.0), 8, 0.0)
    th = np.linspace(0.0, 2 * np.pi, 60000, endpoint=False)
    s = np.zeros(3)
    sig, iff = [], []
    om, t_ref = 50.0, 0.3
    for x in th:
        _phase_sines(x, s)
        k_t, v_rip, i_ff = six_pulse_feedforward(P, s, math.cos(x), om, t_ref)
        sig.append(k_t / EL.K_e)
        iff.append(i_ff)
    sig, iff = np.array(sig), np.array(iff)
    assert sig.min() == pytest.approx(1.5, rel=1e-6) and sig.max() == pytest.approx(math.sqrt(3), rel=1e-6)
    assert np.mean(sig) == pytest.approx(3 * math.sqrt(3) / math.pi, rel=1e-6)
    h = 1e-6

    def spread(x):
        v = np.sin(x - np.array([0.0, 2 * np.pi / 3, -2 * np.pi / 3]))
        return v.max() - v.min()

    for x, i in zip(th[::997], iff[::997]):
        if min(abs((x - np.pi / 6) % (np.pi / 3)), abs(((x - np.pi / 6) % (np.pi / 3)) - np.pi / 3)) < 1e-3:
            continue  # at a kink σ' jumps
        ds = (spread(x + h) - spread(x - h)) / (2 * h)
        assert i == pytest.approx(-EL.C_in * EL.K_e * om * ds * EL.p * om, rel=1e-5, abs=1e-12)


def test_gain_rule_margins_at_low_and_high_dc_link():
    # the rule's loop (theory §3.3) at the rig's low (1 Hz, ~1.5 V) and high (4 Hz, ~45 V) DC link: python-control's
    # margins; the design asks for a gain margin >= 2 (6 dB) and a phase margin >= 45° at both, and a bandwidth
    # (crossover) below the L_s–C_in resonance ω₀; the scheduling makes the margins nearly independent of v_dc
    # (measured GM 2.51 / 2.55, PM 55.7° / 61.4°: within 15 % of each other)
    import control

    d = loop_design(EL)
    got = []
    for omega in (15.0, 80.0):
        gm, pm, wcg, wcp = control.margin(loop_transfer(EL, 0.016, omega, 1000.0))
        assert gm >= 2.0
        assert pm >= 45.0
        assert wcp <= d.omega_0
        got.append((gm, pm))
    assert got[0][0] == pytest.approx(got[1][0], rel=0.15)
    assert got[0][1] == pytest.approx(got[1][1], rel=0.15)


def _crossing(t, y, level):
    """First time [s] where ``y`` reaches ``level``, linearly interpolated between samples."""
    k = int(np.argmax(y >= level))
    return t[k - 1] + (level - y[k - 1]) * (t[k] - t[k - 1]) / (y[k] - y[k - 1]) if k > 0 else t[0]


def test_linearisation_against_a_switched_step():
    # oracle: the averaged small-signal model (theory §3.3, control_loop.closed_loop_response) against a switched
    # step of the reference on the dynamometer at 60 rad/s (0.2 → 0.3 N·m at 0.1 s). The bridge's torque ripples
    # with the rotor angle; the angle's path is the same in a run without the step, so the ratio of the two runs'
    # torques, (T_step/T_base − 1)/(0.3/0.2 − 1), is the normalised current step without the ripple; the linear
    # step response is averaged over the same PWM periods. Measured: 10–90 % rise 0.25 ms switched, 0.33 ms linear;
    # peak 1.61 at 0.8 ms against 1.90 at 1.0 ms (the feedforward rings the L_s–C_in resonance, 438 Hz, in both);
    # settled 0.93 against 1. Tolerances: rise and peak time 35 %, peak 25 %, settled 10 % (the linear model's
    # 1.5-period Padé delay and the bridge's commutation that the average leaves out)
    import control

    from regensus.harvesting.control_loop import closed_loop_response
    from regensus.harvesting.drives import ConstantSpeed
    from regensus.harvesting.references import PiecewiseDamping

    w, lead = 60.0, 0.016
    G = 2 * math.pi / lead
    c0, c1 = 0.2 / w * G * G, 0.3 / w * G * G
    base = simulate_harvester(None, EL, ConstantSpeed(w), ConstantDamping(c0), 0.2, lead=lead)
    step = simulate_harvester(None, EL, ConstantSpeed(w), PiecewiseDamping((0.0, 0.1), (c0, c1)), 0.2, lead=lead)
    t = step.signals["t_s"]
    k0 = int(np.argmax(t >= 0.1 - 1e-12))
    rows = slice(k0, k0 + 60)
    y_sw = (step.signals["torque_act"][rows] / base.signals["torque_act"][rows] - 1) / (c1 / c0 - 1)
    tr = t[rows] - t[k0]
    T = tr[1] - tr[0]
    tf = np.linspace(0.0, tr[-1] + T, 6001)
    _, y = control.step_response(control.minreal(closed_loop_response(EL, lead, w, c0), verbose=False), tf)
    y = np.asarray(y).ravel()
    y_lin = np.array([np.mean(y[(tf >= a) & (tf < a + T)]) for a in tr])
    # the rows hold period means: place them at the periods' middles
    tm = tr + 0.5 * T
    rise_sw = _crossing(tm, y_sw, 0.9) - _crossing(tm, y_sw, 0.1)
    rise_lin = _crossing(tm, y_lin, 0.9) - _crossing(tm, y_lin, 0.1)
    assert rise_sw == pytest.approx(rise_lin, rel=0.35)
    first = slice(0, 20)  # the first overshoot, within 2 ms
    assert tm[np.argmax(y_sw[first])] == pytest.approx(tm[np.argmax(y_lin[first])], rel=0.35)
    assert np.max(y_sw[first]) == pytest.approx(np.max(y_lin[first]), rel=0.25)
    assert np.mean(y_sw[30:]) == pytest.approx(np.mean(y_lin[30:]), rel=0.1)
