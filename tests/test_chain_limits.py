"""Generator and converter limits of the harvesting chain (theory §10): torque limit T_max, cycle-by-cycle
peak current limit I_max, DC-link over-voltage clamp V_dc_max, charge-current limit I_charge_max.

Oracles: the RMS and the active fraction of a clipped sine (closed form) on a drive whose stroke is a
sine; the peak current against I_max; the energy ledger; the switched model against the averaged one
(the tolerance of tests/test_averaged.py); limits that never bind leave the run bit for bit unchanged.
"""

import math
import warnings

import numpy as np
import pytest

import regensus as rs
from regensus.errors import ParameterError
from regensus.harvesting import ConstantSpeed, simulate_harvester
from regensus.harvesting.chain import LIMIT_FLAGS, limit_fractions
from regensus.harvesting.guards import AVERAGED_LEDGER_BOUND, SWITCHED_LEDGER_BOUND
from regensus.harvesting.layout import REC
from regensus.harvesting.references import ConstantDamping, FixedDuty
from regensus.parameters.electrical import make_electrical
from regensus.parameters.presets import electrical_parameters
from regensus.roads import Sine

# the rig's preset chain: its 22 µF DC link and the current loop with the rule's gains (theory §3.3), which track the
# torque reference, so that the limits, not the tracking error, are what the tests see
EL = electrical_parameters("li2019_rig")
CAR = rs.QuarterCar.from_preset("li2019_rig")
# the rig with a 2000 kg body on a 1e7 N/m tire: the wheel follows the road and the body barely moves
# (2.6 % at 3 Hz), so the stroke velocity is a sine even when the damping force is clipped
STIFF = rs.QuarterCar.from_preset("li2019_rig", m_s=2000.0, k_t=1e7)
C_REF = 1000.0
G = 2 * math.pi / CAR.params.lead


def el_with(**over):
    return make_electrical({**EL.model_dump(), **over})


def clipped_sine(amplitude, level):
    """RMS and active fraction of ``clip(A sin θ, ±L)`` over a period (closed form)."""
    if level >= amplitude:
        return amplitude / math.sqrt(2), 0.0
    p = math.asin(level / amplitude)
    ms = amplitude**2 * (p - 0.5 * math.sin(2 * p)) / math.pi + level**2 * (1 - 2 * p / math.pi)
    return math.sqrt(ms), 1 - 2 * p / math.pi


def speed_amplitude(r, f):
    """Fundamental amplitude of the recorded rotor speed at f [Hz] over the window (least squares)."""
    m = r.window_rows
    t, w = r.signals["t_s"][m], r.signals["omega"][m]
    X = np.column_stack([np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t)])
    return float(np.hypot(*np.linalg.lstsq(X, w, rcond=None)[0]))


@pytest.mark.parametrize("fidelity", ["switched", "averaged"])
def test_torque_limit_clipped_sine(fidelity):
    t_max = 0.25  # about 0.65 of the unclipped reference's amplitude
    r = simulate_harvester(
        STIFF, el_with(T_max=t_max), Sine(0.008, 3.0), ConstantDamping(C_REF), 3.0, fidelity=fidelity
    )
    A = C_REF / G**2 * speed_amplitude(r, 3.0)
    rms, frac = clipped_sine(A, t_max)
    m = r.window_rows
    t_ref = r.signals["torque_ref"][m]
    assert np.max(np.abs(t_ref)) <= t_max * (1 + 1e-12)  # the clip itself
    # oracle: closed-form RMS of the clipped sine (measured 2e-5 switched, 2e-5 averaged); tolerance 2e-3 for
    # the stroke's residual harmonics (the body moves 2.6 %) and the encoder-differenced speed
    assert np.sqrt(np.mean(t_ref**2)) == pytest.approx(rms, rel=2e-3)
    # the fraction of time limited against 1 − 2 asin(L/A)/π (measured 0.541 and 0.549 against 0.550);
    # tolerance 0.02: one PWM period or averaged step of timing at each of the 4 crossings per period
    assert limit_fractions(r)["torque_limited_fraction"] == pytest.approx(frac, abs=0.02)
    # the actual torque tracks the clipped reference: its RMS within the tracking error (measured 3.5 %
    # switched, 1.2 % averaged) of the same closed form; tolerance 6 %
    assert np.sqrt(np.mean(r.signals["torque_act"][m] ** 2)) == pytest.approx(rms, rel=0.06)
    bound = SWITCHED_LEDGER_BOUND if fidelity == "switched" else AVERAGED_LEDGER_BOUND
    assert r.ledger["relative_residual"] < bound / 2  # the ledger closes (measured 1.4e-4 and 3.0e-4)


@pytest.mark.parametrize("fidelity", ["switched", "averaged"])
def test_limits_that_never_bind_change_nothing(fidelity):
    # the limit code runs (every limit set) but no limit is reached: the run is bit for bit the default one
    far = el_with(T_max=1e4, I_max=1e5, V_dc_max=1e4, I_charge_max=1e5, soc_max=1.0)
    a = simulate_harvester(CAR, EL, Sine(0.008, 3.0), ConstantDamping(C_REF), 0.5, fidelity=fidelity)
    b = simulate_harvester(CAR, far, Sine(0.008, 3.0), ConstantDamping(C_REF), 0.5, fidelity=fidelity)
    for name in REC:
        assert np.array_equal(a.signals[name], b.signals[name]), name  # exact
    assert a.ledger == b.ledger
    assert not any(np.any(b.signals[flag]) for flag in LIMIT_FLAGS)


def test_peak_current_limit_switched():
    i_max = 4.5  # the unlimited run peaks at 5.6 A
    r = simulate_harvester(CAR, el_with(I_max=i_max), Sine(0.008, 3.0), ConstantDamping(C_REF), 3.0)
    s = r.signals
    # cycle by cycle: the switch turns off where i_L reaches I_max (the step is cut there by an Euler predictor
    # of the midpoint step: overshoot measured 1e-6 A); tolerance 1e-3 relative
    assert np.max(s["i_L_max"]) <= i_max * (1 + 1e-3)
    assert np.max(s["i_L_max"]) > 0.99 * i_max  # the limit is reached
    assert 0.05 < np.mean(s["current_limited"]) < 0.9
    assert r.ledger["relative_residual"] < SWITCHED_LEDGER_BOUND / 2  # measured 1.3e-4


def test_peak_current_limit_dynamometer_duty():
    # a fixed duty on the dynamometer whose peak current exceeds I_max: the peak is I_max
    base = simulate_harvester(None, EL, ConstantSpeed(64.0), FixedDuty(0.4), 0.1, lead=0.016)
    peak = float(np.max(base.signals["i_L_max"][base.window_rows]))
    r = simulate_harvester(None, el_with(I_max=0.8 * peak), ConstantSpeed(64.0), FixedDuty(0.4), 0.1, lead=0.016)
    m = r.window_rows
    assert np.max(r.signals["i_L_max"][m]) == pytest.approx(0.8 * peak, rel=1e-3)  # the limit (see above)
    assert np.mean(r.signals["current_limited"][m]) > 0.3  # limited in the periods of high DC-link voltage (0.6)
    assert r.power_in_w < base.power_in_w  # less current drawn


@pytest.mark.parametrize(
    "over", [dict(T_max=0.25), dict(I_max=4.5), dict(T_max=0.25, I_max=4.5)], ids=["T_max", "I_max", "both"]
)
def test_limited_fidelities_agree(over):
    el = el_with(**over)
    # 6 s: the current-limited chain settles more slowly (its DC link rises to the back-EMF)
    sw = simulate_harvester(CAR, el, Sine(0.008, 3.0), ConstantDamping(C_REF), 6.0)
    av = simulate_harvester(CAR, el, Sine(0.008, 3.0), ConstantDamping(C_REF), 6.0, fidelity="averaged")
    # the tolerance of tests/test_averaged.py::test_averaged_agrees_with_switched (measured P_in: T_max +0.12 %,
    # I_max −0.45 %, both +0.12 %; P_out within 0.6 %)
    assert av.power_in_w == pytest.approx(sw.power_in_w, rel=0.03)
    assert av.power_out_w == pytest.approx(sw.power_out_w, rel=0.06)
    # the averaged peak (ī + ΔI/2 or the DCM peak) stays at the limit: the duty cap is exact for the averaged ripple
    if "I_max" in over:
        assert np.max(av.signals["i_L_max"]) <= over["I_max"] * (1 + 1e-2)


@pytest.mark.parametrize("fidelity", ["switched", "averaged"])
def test_overvoltage_clamp(fidelity):
    v_max = 20.0  # the unlimited DC link peaks near 30 V
    # on 47 µF: the clamp acts on the DC link sampled at the period start, and on the preset's 22 µF the PWM ripple
    # ΔV/v_dc ≈ α² T²/(2 L_f C_in) reaches 0.5 at the clamp's duty (measured: the switched link peaks at 30.2 V,
    # period mean 25.3 V, and its window is not steady at 3 s; averaged 21.9 V)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = simulate_harvester(
            CAR, el_with(V_dc_max=v_max, C_in=47e-6), Sine(0.008, 3.0), ConstantDamping(C_REF), 3.0, fidelity=fidelity
        )
    base = simulate_harvester(
        CAR, el_with(C_in=47e-6), Sine(0.008, 3.0), ConstantDamping(C_REF), 3.0, fidelity=fidelity
    )
    m = r.window_rows
    assert np.max(base.signals["v_dc"][m]) > 1.3 * v_max
    # the proportional clamp holds the DC link within its band (10 % above V_dc_max: measured 20.9 V averaged);
    # the switched DC link's PWM-scale ripple on 47 µF, sampled once per period, overshoots it (measured 23.6 V)
    cap = 1.1 if fidelity == "averaged" else 1.25
    assert np.max(r.signals["v_dc"][m]) < cap * v_max
    assert limit_fractions(r)["voltage_limited_fraction"] > 0.1
    bound = SWITCHED_LEDGER_BOUND if fidelity == "switched" else AVERAGED_LEDGER_BOUND
    assert r.ledger["relative_residual"] < bound / 2  # the ledger closes (measured 1.1e-4, 8.5e-4)


def test_charge_current_limit_averaged():
    i_ch = 1.5  # the unlimited run's battery current peaks at 1.7 A (row means)
    r = simulate_harvester(
        CAR, el_with(I_charge_max=i_ch), Sine(0.008, 3.0), ConstantDamping(C_REF), 3.0, fidelity="averaged"
    )
    # the cap |T_ref| <= I_charge_max u_bat/|ω| is the lossless power bound, so the battery current stays below
    # I_charge_max by the chain's losses (measured peak 1.48 A); tolerance 2 % for the controller's lag
    assert np.max(r.signals["i_bat"][r.window_rows]) <= i_ch * 1.02
    assert limit_fractions(r, window=False)["charge_limited_fraction"] > 0.05  # (its P_in is not steady in 3 s)


@pytest.mark.parametrize(
    "over, part",
    [
        (dict(T_max=0.0), "T_max"),
        (dict(I_max=-1.0), "I_max"),
        (dict(V_dc_max=float("nan")), "V_dc_max"),
        (dict(soc_max=1.5), "soc_max"),
        (dict(soc_max=0.4), "above SOC_0"),
    ],
)
def test_limit_values_refused(over, part):
    with pytest.raises(ParameterError, match=part):
        el_with(**over)
