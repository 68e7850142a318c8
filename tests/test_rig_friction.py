"""The mechanism's friction on study A's rig (issue 13, theory §10): the Coulomb loop work over a sine stroke,
the friction in the rig's dynamics, the least-squares F_c fitted to the measured EMD loops, and refusals."""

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


def test_rig_study_runs_friction_in_the_dynamics_and_fits_it():
    base = run_rig_efficiency(duration_s=1.5)
    fric = run_rig_efficiency(overrides={"F_c": 2.0}, duration_s=1.5)
    for (_, b), (_, f) in zip(base.loops.iterrows(), fric.loops.iterrows()):
        run = fric.runs[f"loop_{b.amplitude_m * 1e3:g}mm"]
        # the friction is in the chain's dynamics now: the total is the chain's part plus the friction's (1e-9)
        assert f.simulated_emd == pytest.approx(f.simulated_emd_chain + f.friction_c_eq, rel=1e-9)
        assert f.simulated_emd == pytest.approx(run.equivalent_damping, rel=1e-12)
        # oracle: 4 F_c / (π ω X) (1 − (π²/24)(v_ε/ωX)²) on the fundamental X of the run's stroke (closed form;
        # 4 % for a stroke that is not a pure sine: the bridge's pulsed torque adds harmonics, and it drifts;
        # measured −2.5…−3.2 %)
        m = run.window_rows
        t, s = run.signals["t_s"][m], run.signals["stroke"][m]
        c = np.linalg.lstsq(np.column_stack([np.sin(OMEGA * t), np.cos(OMEGA * t), np.ones_like(t), t]), s)[0]
        x = math.hypot(c[0], c[1])
        smooth = 1 - math.pi**2 / 24 * (0.01 / (OMEGA * x)) ** 2
        assert f.friction_c_eq == pytest.approx(4 * 2.0 / (math.pi * OMEGA * x) * smooth, rel=0.04)
        # the chain's own part barely moves with the friction (the stroke changes slightly): 1 % (measured 0.07 %)
        assert f.simulated_emd_chain == pytest.approx(b.simulated_emd_chain, rel=0.01)
    # the fit: its re-runs are exact runs at the fitted F_c (their c_eq is the table's fitted_emd, bit for bit)
    fit = base.friction_fit
    assert base.fitted_friction_n > 0
    for a, fitted in zip(fit["amplitude_m"], fit["fitted_emd"]):
        run = base.runs[f"fit_{a * 1e3:g}mm"]
        assert run.equivalent_damping == fitted
        assert run.friction_equivalent_damping > 0
    # least squares: oracle the stationarity of Σ r² in F_c, its gradient Σ a_i r_i ≈ 0 with a_i the loops' slopes;
    # tolerance 0.2 N·s/m per loop for the next correction (the fit stops below 0.05 with the secant slopes; with
    # the unit slopes a_i measured 0.022)
    a = base.loops["coulomb_c_eq_per_newton"].to_numpy()
    step = float(np.sum(a * fit["residual"]) / np.sum(a * a))
    assert np.max(np.abs(a * step)) < 0.2
    assert np.sum(fit["residual"] ** 2) < np.sum(fit["residual_without_friction"] ** 2)
    # the fit does not depend on the friction the study ran with (it starts from the frictionless loops): 0.01 N
    # (measured equal)
    assert fric.fitted_friction_n == pytest.approx(base.fitted_friction_n, abs=0.01)


def test_rig_study_refuses_other_nonlinear_elements():
    with pytest.raises(ParameterError, match="stroke_max"):
        run_rig_efficiency(overrides={"stroke_max": 0.02}, duration_s=1.5)


def test_chain_on_a_quarter_car_takes_friction_but_not_stops():
    # the chain's quarter car has the mechanism's friction (tests/test_chain_friction.py); a stop is still refused
    line = run_error(
        "simulate", "--preset", "li2019_rig", "--road", "sine:2:0.008", "--control", "constant:1000",
        "--set", "F_c=5", "--set", "stroke_max=0.02",
    )  # fmt: skip
    assert "stroke_max" in line and "F_c" not in line
