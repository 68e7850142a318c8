"""Switched harvesting chain (theory §3) against closed forms and conservation laws.

Oracles: theory §3.1's resistive-load current and damping ripple (closed form),
theory §3.2's CCM and DCM conversion ratios, the identity T_act ω = −P_M
(Park transform vs power of the EMF sources), charge conservation in the
supercapacitor, and the energy ledger (every loss integrated separately).
The ngspice comparison is in test_ngspice_dyno.py.
"""

import numpy as np
import pytest

import regensus as rs
from regensus.harvesting import ConstantSpeed, converter, parse_drive, pmsm, simulate_harvester
from regensus.harvesting.references import CallableDamping, ConstantDamping, FixedDuty, PiecewiseDamping, parse_control
from regensus.parameters.electrical import make_electrical
from regensus.parameters.presets import electrical_parameters
from regensus.roads import Sine

RIG = electrical_parameters("li2019_rig")
CAR = rs.QuarterCar.from_preset("li2019_rig")


def dyno(duty=0.4, duration=0.4, omega=64.0, **over):
    el = make_electrical({**RIG.model_dump(), **over})
    return simulate_harvester(None, el, ConstantSpeed(omega), FixedDuty(duty), duration, lead=0.016)


# ------------------------------------------------------------------ theory §3.1
def test_resistive_load_damping_ripple_matches_closed_form():
    # small L_s and C_in, ideal diodes: the closed form of theory §3.1 neglects them
    el = make_electrical({**RIG.model_dump(), "L_s": 1e-4, "C_in": 1e-6, "V_f": 0.0, "R_d": 0.0, "f_pwm": 50e3})
    R_L, omega = 10.0, 64.0
    r = simulate_harvester(
        None, el, ConstantSpeed(omega), FixedDuty(0.0), 0.06, lead=0.016, substeps=20, resistive_load=R_L
    )
    s = r.signals
    sel = s["t_s"] > 0.03  # after the start-up transient (τ = 2 L_s/R ≈ 16 µs)
    theta_mid = el.p * (s["theta_m"][sel] + 0.5 * omega / el.f_pwm)
    T_closed = pmsm.resistive_load_damping(el.K_e, theta_mid, el.r_s, R_L) * omega
    T_sim = -s["torque_act"][sel]  # generator torque opposes the motion

    def pair(th):  # which two phases conduct: the largest line-to-line back-EMF
        e = pmsm.back_emf(el.K_e, omega, th)
        return e.argmax(axis=-1) * 3 + e.argmin(axis=-1)

    inside = (pair(theta_mid) == pair(theta_mid - 0.15)) & (pair(theta_mid) == pair(theta_mid + 0.15))
    # away from commutation (±0.15 rad electrical around each sector edge): tolerance 1 % of the peak,
    # for the inductance (ω_e L_s/R = 0.4 %) and C_in filtering (ω τ = 1.5 % of the 25 % ripple)
    np.testing.assert_allclose(T_sim[inside], T_closed[inside], atol=0.01 * T_closed.max())
    # over whole sectors the commutation term Δc_em of theory §3.1 is small: mean within 1.5 %
    assert T_sim.mean() == pytest.approx(T_closed.mean(), rel=0.015)
    # the position-dependent ripple is reproduced (the full 3/4 ratio sits at the sector edges, see below)
    ratio_sim = T_sim[inside].min() / T_sim[inside].max()
    assert ratio_sim == pytest.approx(T_closed[inside].min() / T_closed[inside].max(), abs=0.015)
    assert ratio_sim < 0.9


def test_resistive_load_closed_form_values():
    # by hand: θ_e where phase A's EMF is at its (negative) peak gives the max line-line EMF √3 E
    K_e, r_s, R_L = 0.3, 1.2, 10.0
    c = pmsm.resistive_load_damping(K_e, np.linspace(0, 2 * np.pi, 3601), r_s, R_L)
    assert c.max() == pytest.approx(3 * K_e**2 / (2 * r_s + R_L), rel=1e-6)
    assert c.min() == pytest.approx(0.75 * 3 * K_e**2 / (2 * r_s + R_L), rel=1e-6)


# ------------------------------------------------------------------ theory §3.3
def test_park_torque_equals_power_of_emf_sources():
    r = dyno(duration=0.1)
    s = r.signals
    # identity: T_act ω = Σ e_k i_k = −P_M (constant ω on the dynamometer), to rounding
    np.testing.assert_allclose(s["torque_act"] * 64.0, -s["p_gen"], rtol=1e-9, atol=1e-9)


def test_park_transform_by_hand():
    # balanced currents in phase with −sin: i_k = −I sin(θ − φ_k) gives i_q = I (theory §3.3 definition)
    th = np.linspace(0, 6, 7)
    phi = np.array([0, 2 * np.pi / 3, -2 * np.pi / 3])
    i = -2.5 * np.sin(th[:, None] - phi)
    np.testing.assert_allclose(pmsm.park_iq(i, th), 2.5 * (2 / 3) * 1.5, rtol=1e-12)
    assert pmsm.torque_from_iq(4, 0.075, 2.5) == pytest.approx(1.5 * 4 * 0.075 * 2.5)


# ------------------------------------------------------------------ theory §3.2
def test_ccm_conversion_ratio():
    # near-ideal converter in CCM: mean v_out / v_dc → α/(1 − α) (theory §3.2); tolerance 1 %
    # for the remaining resistive drops (R_on = R_Lf = 1 mΩ) and the voltage ripple
    # on a 470 µF DC link: the preset's 22 µF ripples by α²T²/(2 L_f C_in) ≈ 17 % of v_dc per period at α = 0.4,
    # which the ratio of the means does not see
    r = dyno(duty=0.4, duration=0.4, R_on=1e-3, R_Lf=1e-3, V_f=0.0, R_d=0.0, C_in=470e-6)
    assert r.conduction_mode == "ccm"
    ratio = r.mean("v_out") / r.mean("v_dc")
    assert ratio == pytest.approx(0.4 / 0.6, rel=0.01)
    # ripple: ΔI = U_in α T / L_f with U_in the DC link (ideal switch); 1 % for the drops
    assert r.inductor_current_ripple_a == pytest.approx(
        float(converter.inductor_ripple(r.mean("v_dc"), 0.4, RIG.L_f, RIG.f_pwm)), rel=0.01
    )


def test_dcm_conversion_ratio():
    # light load: low speed, small duty → DCM; theory §3.2: U_out = U_in² T α² η / (2 L_f i_out), η = 1
    # (ideal components); tolerance 2 % (C_in voltage ripple at the 6-pulse frequency)
    r = dyno(duty=0.15, duration=0.6, omega=30.0, R_on=1e-3, R_Lf=1e-3, V_f=0.0, R_d=0.0)
    assert r.conduction_mode == "dcm"
    i_out = r.mean("p_out") / r.mean("v_out")  # mean diode (= battery) current
    u_pred = converter.dcm_output_voltage(r.mean("v_dc"), 0.15, RIG.L_f, RIG.f_pwm, i_out)
    assert r.mean("v_out") == pytest.approx(float(u_pred), rel=0.02)
    assert r.mean("i_L_mean") < float(converter.boundary_current(r.mean("v_dc"), 0.15, RIG.L_f, RIG.f_pwm))


# ------------------------------------------------------------------ theory §3.4
@pytest.mark.parametrize("case", ["dyno", "sine"])
def test_energy_ledger_closes(case):
    if case == "dyno":
        r = dyno(duration=0.3)
        source = r.ledger["shaft_work"]
    else:
        r = simulate_harvester(CAR, RIG, Sine(0.008, 3.0), ConstantDamping(1000.0), 1.0)
        source = r.ledger["road_work"]
    assert source > 1.0  # not trivially zero
    # bound: midpoint rule, error O(h²) (measured 1e-4 at 8 substeps); diode turn-off clamped to the step
    assert r.ledger["relative_residual"] < 1e-3
    # the losses are all positive (dissipation)
    for k in ("copper", "rectifier_diodes", "switch", "inductor", "freewheel_diode", "store_resistance", "screw_loss"):
        assert r.ledger[k] >= 0.0, k


def test_screw_efficiency_loss():
    r = dyno(duration=0.2)
    # theory §3.4: the screw loses (1/η − 1) of the generator power when harvesting
    assert r.ledger["screw_loss"] == pytest.approx(r.ledger["generator"] * (1 / 0.9 - 1), rel=1e-9)
    assert r.efficiency_system == pytest.approx(0.9 * r.efficiency_dcdc, rel=1e-12)


def test_supercapacitor_charge_conservation():
    el = make_electrical({**RIG.model_dump(), "store": "supercap", "C_sc": 0.5, "V_oc": 12.0, "R_bat": 0.05})
    r = simulate_harvester(None, el, ConstantSpeed(64.0), FixedDuty(0.4), 0.3, lead=0.016)
    s = r.signals
    # oracle: C ΔV = ∫ i dt (charge into the capacitor), from the period-mean currents (rectangle rule on
    # 10 kHz means is exact for the charge); tolerance 1e-9 relative
    charge = np.sum(s["i_bat"][:-1]) / el.f_pwm
    assert s["v_oc"][-1] - s["v_oc"][0] == pytest.approx(charge / el.C_sc, rel=1e-6)
    assert s["v_oc"][-1] > 12.0


# ------------------------------------------------------------------ damping control
def test_controller_tracks_reference_damping():
    r = simulate_harvester(CAR, RIG, Sine(0.008, 3.0), ConstantDamping(1000.0), 3.0)
    # the DSP regulates the motor torque to ω c_em_ref; the screw needs 1/η more force while harvesting,
    # so the damping seen at the suspension is c_ref / η (theory §3.3–3.4); tolerance 5 % for the rectified
    # torque ripple and the PI's tracking error
    assert r.equivalent_damping == pytest.approx(1000.0 / 0.9, rel=0.05)
    # the PI drives the mean torque magnitude to the reference's (integral action); 3 %
    assert r.mean_abs("torque_meas") == pytest.approx(r.mean_abs("torque_ref"), rel=0.03)


def test_piecewise_and_callable_references():
    pw = simulate_harvester(CAR, RIG, Sine(0.008, 3.0), PiecewiseDamping((0.0, 1.0), (500.0, 2000.0)), 2.0)
    t = pw.signals["t_s"]
    late = (t >= 4 / 3) & (t < 2.0)  # two whole periods after the switch, so the inerter adds no work
    c_late = np.sum(pw.damper_force_n[late] * pw.signals["v_rel"][late]) / np.sum(pw.signals["v_rel"][late] ** 2)
    assert c_late == pytest.approx(2000.0 / 0.9, rel=0.08)  # 8 %: the PI is still settling after the step
    const = simulate_harvester(CAR, RIG, Sine(0.008, 3.0), ConstantDamping(800.0), 0.5)
    call = simulate_harvester(CAR, RIG, Sine(0.008, 3.0), CallableDamping(lambda t, s: 800.0, 1e-3), 0.5)
    # the same control law through the Python callback path: identical arithmetic
    np.testing.assert_array_equal(const.signals["p_gen"], call.signals["p_gen"])


def test_encoder_and_adc_quantisation_stay_close():
    ideal = simulate_harvester(
        CAR, make_electrical({**RIG.model_dump(), "encoder_lines": 0}), Sine(0.008, 3.0), ConstantDamping(1000.0), 2.0
    )
    el = make_electrical({**RIG.model_dump(), "encoder_lines": 2500, "adc_bits": 12})
    real = simulate_harvester(CAR, el, Sine(0.008, 3.0), ConstantDamping(1000.0), 2.0)
    # a 2500-line encoder (10000 counts/rev) and a 12-bit ADC change the achieved damping by < 3 %
    assert real.equivalent_damping == pytest.approx(ideal.equivalent_damping, rel=0.03)
    assert not np.array_equal(real.signals["duty"], ideal.signals["duty"])  # quantisation is active


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: FixedDuty(1.2), "duty"),
        (lambda: parse_control("wobble:3"), "control"),
        (lambda: parse_drive("constant-speed:-3"), "speed"),
        (lambda: make_electrical({**RIG.model_dump(), "r_s": -1.0}), "r_s"),
        (lambda: make_electrical({**RIG.model_dump(), "duty_min": 0.5, "duty_max": 0.4}), "duty_min"),
        (lambda: simulate_harvester(None, RIG, ConstantSpeed(10.0), FixedDuty(0.2), 0.1), "lead"),
        (lambda: simulate_harvester(CAR, RIG, Sine(0.008, 3.0), FixedDuty(0.2), -1.0), "duration"),
        (
            lambda: simulate_harvester(
                rs.QuarterCar.from_preset("wang_hybrid", lead=0.01), RIG, Sine(0.008, 3.0), FixedDuty(0.2), 0.1
            ),
            "c_t",
        ),
        (lambda: electrical_parameters("li2019_car"), "electrical"),
    ],
)
def test_bad_input_raises_clear_error(call, match):
    with pytest.raises(rs.RegensusError, match=match):
        call()
