"""The mechanism's friction on study A's rig (issue 13, theory §10): the Coulomb loop work over a sine stroke,
the friction added to the rig loops, the least-squares F_c fitted to the measured EMD loops, and refusals."""

import math

import numpy as np
import pandas as pd
import pytest

from cli_helpers import run_error
from regensus.errors import ParameterError
from regensus.harvesting.result import HarvestResult
from regensus.mechanics.nonlinear import simulate_nonlinear
from regensus.mechanics.quarter_car import QuarterCar
from regensus.roads import Sine
from regensus.studies.rig_efficiency import coulomb_unit_damping, fit_coulomb_friction, run_rig_efficiency

F_HZ = 3.0
OMEGA = 2 * math.pi * F_HZ


def sine_stroke(x: float, v_eps: float = 0.01) -> tuple[HarvestResult, QuarterCar]:
    """A result whose window holds 5 whole periods of the stroke X sin ωt (1e5 samples a period)."""
    t = np.arange(500000) / (1e5 * F_HZ)
    sig = {"t_s": t, "stroke": x * np.sin(OMEGA * t), "v_rel": x * OMEGA * np.cos(OMEGA * t)}
    r = HarvestResult("switched", sig, {}, (0.0, 5.0 / F_HZ), 0.9)
    return r, QuarterCar.from_preset("li2019_rig", friction_smoothing_m_s=v_eps)


@pytest.mark.parametrize("x", [0.003, 0.005])
def test_coulomb_loop_work_closed_form(x):
    # oracle: the loop work of F_c tanh(ṡ/v_ε) over a sine stroke is 4 F_c X (1 − (π²/24)(v_ε/ωX)²) per cycle
    # (closed form; the next term is O((v_ε/ωX)⁴) ≈ 3e-4 here), so c_eq per newton is that over π ω X²;
    # tolerance 1e-3 relative, while the smoothing's correction itself is 4e-3…1.2e-2 (the test sees it)
    r, car = sine_stroke(x)
    v_ratio = car.params.friction_smoothing_m_s / (OMEGA * x)
    exact = 4 * x * (1 - math.pi**2 / 24 * v_ratio**2) / (math.pi * OMEGA * x * x)
    got = coulomb_unit_damping(r, car.params)
    assert got == pytest.approx(exact, rel=1e-3)
    assert abs(got / (4 / (math.pi * OMEGA * x)) - 1) > 3e-3  # the uncorrected 4 F_c X misses by more


def test_fit_recovers_a_known_friction():
    # oracle: measured = chain + F a exactly gives back F (least squares, exact to 1e-12) and zero residuals
    a = np.array([20.0, 15.0, 12.0])
    chain = np.array([1130.0, 1121.0, 1116.0])
    loops = pd.DataFrame(
        {
            "amplitude_m": [0.003, 0.004, 0.005],
            "measured_emd": chain + 2.5 * a,
            "simulated_emd_chain": chain,
            "coulomb_c_eq_per_newton": a,
        }
    )
    fit, f_c = fit_coulomb_friction(loops)
    assert f_c == pytest.approx(2.5, rel=1e-12)
    assert np.max(np.abs(fit["residual"])) < 1e-9
    loops["measured_emd"] = chain - a  # a negative friction is no friction: F_c is at least 0
    assert fit_coulomb_friction(loops)[1] == 0.0


def test_superposition_against_the_nonlinear_quarter_car():
    # oracle: the nonlinear quarter car (compiled Dormand–Prince, friction in the dynamics) with the EMD as a linear
    # c_e: adding the friction's force on the frictionless stroke (the rig study's rule) gives the friction's part of
    # c_eq within 2 % of the part the friction really adds (measured 0.9 % at 3 mm, F_c = 4 N)
    def loop(fc):
        r = simulate_nonlinear(QuarterCar.from_preset("li2019_rig", c_e=1120.0, F_c=fc), Sine(0.003, F_HZ), 3.0, 2e4)
        m = (r.time_s >= 1.0) & (r.time_s < 3.0 - 1e-9)
        v = (r.states[:, 3] - r.states[:, 1])[m]
        f = r.element_forces()
        return r, m, v, (f["motor"] + f["friction"])[m]

    r0, m0, v0, f0 = loop(1e-12)
    _, _, v1, f1 = loop(4.0)
    real = np.sum(f1 * v1) / np.sum(v1 * v1) - 1120.0
    stroke = HarvestResult("switched", {"t_s": r0.time_s[m0], "stroke": v0 * 0, "v_rel": v0}, {}, (1.0, 3.0), 0.9)
    added = 4.0 * coulomb_unit_damping(stroke, QuarterCar.from_preset("li2019_rig").params)
    assert added == pytest.approx(real, rel=0.02)


def test_rig_study_adds_friction_and_fits_it():
    base = run_rig_efficiency(duration_s=1.5)
    fric = run_rig_efficiency(overrides={"F_c": 2.0}, duration_s=1.5)
    for (_, b), (_, f) in zip(base.loops.iterrows(), fric.loops.iterrows()):
        # the chain sees the same road (the friction is added to its force): chain c_eq unchanged (1e-12)
        assert f.simulated_emd_chain == pytest.approx(b.simulated_emd_chain, rel=1e-12)
        # oracle: 4 F_c / (π ω X) on the run's stroke amplitude (closed form; 5 % for the smoothing and a stroke
        # that is not a pure sine: the bridge's pulsed torque adds harmonics, measured 1.5–3.6 %)
        run = base.runs[f"loop_{b.amplitude_m * 1e3:g}mm"]
        x = 0.5 * np.ptp(run.signals["stroke"][run.window_rows])
        assert f.friction_c_eq == pytest.approx(4 * 2.0 / (math.pi * OMEGA * x), rel=0.05)
    # the fit is the least-squares F_c over the three amplitudes: it lowers the residual's sum of squares
    fit = base.friction_fit
    assert base.fitted_friction_n > 0
    assert np.sum(fit["residual"] ** 2) < np.sum(fit["residual_without_friction"] ** 2)


def test_rig_study_refuses_other_nonlinear_elements():
    with pytest.raises(ParameterError, match="stroke_max"):
        run_rig_efficiency(overrides={"stroke_max": 0.02}, duration_s=1.5)


def test_chain_on_a_quarter_car_still_refuses_friction():
    # the chain's quarter car is road-driven: friction would change its stroke, and the chain has none
    line = run_error(
        "simulate", "--preset", "li2019_rig", "--road", "sine:2:0.008", "--control", "constant:1000", "--set", "F_c=5"
    )
    assert "F_c" in line
