"""The mechanical motion rectifier (two one-way clutches between the ball screw and the generator, theory §10.4):
the always-engaged limit against the inerter model, the hybrid run against solve_ivp DOP853 with events, the
energy ledger with the flywheel and the clutch rows, the loop under a sine stroke, and the refusals."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from regensus.analysis.loop import DamperLoop, parameters_loop, rectifier_phases
from regensus.errors import ParameterError, SettingsError
from regensus.mechanics.control_laws import parse_law
from regensus.mechanics.nonlinear import damper_force, simulate_nonlinear, simulate_nonlinear_samples
from regensus.mechanics.quarter_car import QuarterCar
from regensus.roads import ISO8608Road, Sine

ROAD = ISO8608Road("C", 20.0, seed=1)


def _samples(duration, fs=1000.0):
    t = np.arange(int(duration * fs) + 1) / fs
    return t, ROAD.sample(t)


def test_always_engaged_limit_is_the_inerter_model():
    # oracle: the inerter model (the direct transmission, run by the corners' integrator as the one-corner
    # vehicle, theory §9.7). With no generator inertia (J_M = 0: only the screw's J_S on the stroke) the clutch
    # force c_e|ṡ| is never negative, the generator never disengages, and the rectifier's kernel takes the same
    # steps (counts equal); the two differ only in the rounding of the accelerations (closed form against M⁻¹
    # products): states and outputs to 1e-12 of each column's peak (measured 6.5e-14, 7.1e-14), motor energy to
    # 1e-12 relative (measured 2e-15)
    kw = dict(J_M=0.0, F_c=20.0, stroke_max=0.015)
    t, g = _samples(5.0)
    direct = simulate_nonlinear_samples(QuarterCar.from_preset("li2019_car", **kw), t, g)
    rect = simulate_nonlinear_samples(QuarterCar.from_preset("li2019_car", transmission="rectifier", **kw), t, g)
    assert rect.clutch_switches == 0 and rect.engaged_fraction == 1.0
    assert direct.stop_contacts == rect.stop_contacts > 0  # the stop events are exercised on both paths
    assert direct.steps == rect.steps and direct.rejected_steps == rect.rejected_steps

    def peak_error(a, b):
        return float(np.max(np.max(np.abs(a - b), axis=0) / np.max(np.abs(b), axis=0)))

    assert peak_error(rect.states, direct.states) < 1e-12
    assert peak_error(rect.outputs, direct.outputs) < 1e-12
    assert rect.energy.dissipated_motor_j == pytest.approx(direct.energy.dissipated_motor_j, rel=1e-12)
    assert rect.energy.dissipated_motor_coasting_j == 0.0 and rect.energy.engagement_loss_j == 0.0


def test_engaged_throughout_with_a_flywheel_equals_the_inerter_model():
    # oracle: the inerter model (direct transmission, the whole b in the mass matrix). A stroke that only ever
    # speeds up in one sense (the road rises at an accelerating rate: ṡ > 0 and growing) never lets the clutch
    # force fall to 0, so the rectifier with its 7.3 kg generator flywheel is the inerter model; both runs are
    # error-controlled at rtol 1e-10: agreement 1e-8 of the peak
    t = np.arange(501) / 1000.0
    g = 0.5 * 2.0 * t**2  # 2 m/s² road acceleration over 0.5 s (0.25 m)
    kw = dict(c_s=3000.0)
    direct = simulate_nonlinear_samples(QuarterCar.from_preset("li2019_car", **kw), t, g, rtol=1e-10)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # stroke beyond a typical travel: the ramp is a test signal
        rect = simulate_nonlinear_samples(
            QuarterCar.from_preset("li2019_car", transmission="rectifier", **kw), t, g, rtol=1e-10
        )
    rate = rect.states[1:, 3] - rect.states[1:, 1]
    assert np.all(rate > 0) and rect.clutch_switches == 0 and rect.engaged_fraction == 1.0
    err = np.max(np.abs(rect.states - direct.states), axis=0) / np.max(np.abs(direct.states), axis=0)
    assert np.max(err) < 1e-8  # the same model by two kernels, rtol 1e-10
    assert rect.energy.dissipated_motor_j == pytest.approx(direct.energy.dissipated_motor_j, rel=1e-8)


def _reference(params, t, g):
    """solve_ivp DOP853 (rtol 1e-11) of the hybrid system, interval by interval on the piecewise-linear road,
    the clutch switches located by solve_ivp's own event root-finding; the generator's speed is a state
    (``ẇ = σ s̈`` engaged, ``ẇ = −c_e w/b_g`` coasting: integrated, not in closed form)."""
    p = params
    ms, mu, b_all, b_g, c_e = p.m_s, p.m_u, p.inertance, p.generator_inertance, p.em_damping

    def accel(z, tau, g0, sl, engaged):
        b = b_all if engaged else b_all - b_g
        det = ms * mu + b * (ms + mu)
        s, v = z[2] - z[0], z[3] - z[1]
        F = damper_force(p, s, v)
        d = F["passive"] + F["friction"] + (F["motor"] if engaged else 0.0)
        spring = p.k_s * s + F["stop"]
        r_s, r_u = spring + d, p.k_t * (g0 + sl * tau - z[2]) - spring - d
        return ((mu + b) * r_s + b * r_u) / det, (b * r_s + (ms + b) * r_u) / det

    y = np.array([g[0], 0.0, g[0], 0.0, 0.0])
    engaged = True
    out = [y.copy()]
    for k in range(t.size - 1):
        h, g0, sl = t[k + 1] - t[k], g[k], (g[k + 1] - g[k]) / (t[k + 1] - t[k])
        tau = 0.0
        while tau < h:

            def f(s_, z, engaged=engaged, g0=g0, sl=sl):
                a_s, a_u = accel(z, s_, g0, sl, engaged)
                v = z[3] - z[1]
                dw = np.sign(v) * (a_u - a_s) if engaged else -c_e * z[4] / b_g
                return [z[1], a_s, z[3], a_u, dw]

            def torque(s_, z, g0=g0, sl=sl):
                a_s, a_u = accel(z, s_, g0, sl, True)
                v = z[3] - z[1]
                return b_g * np.sign(v) * (a_u - a_s) + c_e * abs(v)

            def gap(s_, z):
                return abs(z[3] - z[1]) - z[4]

            ev = torque if engaged else gap
            ev.terminal, ev.direction = True, (-1 if engaged else 1)
            sol = solve_ivp(f, (tau, h), y, method="DOP853", rtol=1e-11, atol=1e-14, events=ev)
            y = sol.y[:, -1].copy()
            if sol.status == 1 and sol.t[-1] > tau + 1e-14:  # a clutch switch inside the interval
                engaged = not engaged
                y[4] = abs(y[3] - y[1]) if engaged else y[4]
                tau = sol.t[-1]
            else:
                tau = h
        out.append(y.copy())
    return np.array(out)


def test_hybrid_run_against_solve_ivp_with_events():
    # oracle: solve_ivp DOP853 (rtol 1e-11) with its event location (another solver, another event method,
    # the generator's coast integrated as an ODE); li2019_car with the rectifier and friction on ISO C at 20 m/s,
    # 0.6 s (~40 clutch switches): within 1e-6 of the peak, the accuracy bound
    model = QuarterCar.from_preset("li2019_car", transmission="rectifier", F_c=20.0)
    t, g = _samples(0.6)
    r = simulate_nonlinear_samples(model, t, g, rtol=1e-11)
    ref = _reference(model.params, t, g)
    assert r.clutch_switches >= 10
    err = np.max(np.abs(r.states - ref[:, :4]), axis=0) / np.max(np.abs(ref[:, :4]), axis=0)
    assert np.max(err) < 1e-6  # the bound against solve_ivp
    w_err = np.max(np.abs(r.generator_speed_signal - ref[:, 4])) / np.max(ref[:, 4])
    assert w_err < 1e-6  # the generator's speed too, the same bound


def test_ledger_closes_with_the_flywheel_and_clutch_rows():
    # oracle: energy conservation. road work = Δ(car + stroke-side inerter + ½ b_g w² + stops) + passive + EM
    # (engaged + coasting) + friction + engagement loss; the rows are quadrature states or closed forms,
    # residual ≤ 1e-8 of the energy scale (bound 1e-6). The engagement loss is 0 to rounding (≤ 1e-9 of the EM
    # dissipation) because the re-engagement events are located where |ṡ| = w
    model = QuarterCar.from_preset("li2019_car", transmission="rectifier", F_c=20.0, stroke_max=0.03)
    r = simulate_nonlinear(model, ROAD, 20.0)
    e = r.energy
    assert e.relative_residual < 1e-8
    assert r.clutch_switches > 100 and 0.5 < r.engaged_fraction < 1.0
    assert e.dissipated_motor_j == e.dissipated_motor_engaged_j + e.dissipated_motor_coasting_j  # by definition
    assert e.dissipated_motor_coasting_j > 0.0
    assert 0.0 <= e.engagement_loss_j < 1e-9 * e.dissipated_motor_j
    # the coasting EM dissipation is the flywheel's kinetic energy lost while coasting: never more than the
    # largest flywheel energy times the number of coasting episodes (a conservation bound)
    w = r.generator_speed_signal
    b_g = model.params.generator_inertance
    assert e.dissipated_motor_coasting_j <= 0.5 * b_g * np.max(w) ** 2 * (r.clutch_switches / 2 + 1)
    d = e.to_dict()
    for key in ("dissipated_motor_engaged_j", "dissipated_motor_coasting_j", "generator_energy_change_j"):
        assert key in d
    assert "engagement_loss_j" in d and "rectifier" not in d
    # the harvested energy counts the coasting generator: the mean of c_e w² at the samples against the ledger
    # (trapezoid of a sampled signal with kinks: 1e-3)
    p_mean = np.trapezoid(r["power_motor_w"], r.time_s) / r.time_s[-1]
    assert p_mean == pytest.approx(r.mean_power_motor_w, rel=1e-3)
    assert np.all(w >= 0.0)


def test_direct_ledger_keeps_its_keys():
    # the JSON interface: a direct run's ledger has no rectifier rows (keys are only added with the rectifier)
    r = simulate_nonlinear(QuarterCar.from_preset("li2019_car", F_c=20.0), Sine(0.01, 3.0), 0.2)
    d = r.energy.to_dict()
    assert not {"rectifier", "dissipated_motor_coasting_j", "engagement_loss_j"} & set(d)
    assert r.clutch_engaged_signal is None and r.engaged_fraction is None


@pytest.mark.parametrize("f_hz", [1.0, 3.0, 10.0])
def test_loop_work_equals_the_generator_dissipation(f_hz):
    # oracle: energy. Per period the stroke's work on the generator (stroke side: ½ b_g Δṡ² + c_e ∫ṡ² over the
    # engaged parts) equals the EM dissipation c_e ∫ w² dt, engaged and coasting, computed on the energy side by
    # numerical quadrature (scipy quad) of the coasting exponential: relative 1e-10
    p = QuarterCar.from_preset("li2019_car", transmission="rectifier").params
    X, w = 0.004, 2 * np.pi * f_hz
    u_d, u_r = rectifier_phases(p, f_hz)
    c_e, b_g = p.em_damping, p.generator_inertance
    kappa = c_e / (b_g * w)
    eng = quad(lambda u: (X * w * np.cos(u)) ** 2, u_r - np.pi, u_d, epsabs=0, epsrel=1e-13)[0]
    coast = quad(lambda u: (X * w * np.cos(u_d) * np.exp(-kappa * (u - u_d))) ** 2, u_d, u_r, epsabs=0, epsrel=1e-13)[0]
    dissipated = 2 * c_e * (eng + coast) / w  # two half periods, dt = du/ω
    lp = parameters_loop(p, f_hz, X)
    assert isinstance(lp, DamperLoop)
    assert lp.work_motor_j == pytest.approx(dissipated, rel=1e-10)
    assert lp.engaged_fraction == pytest.approx((u_d - u_r + np.pi) / np.pi, rel=1e-15)
    # the re-engagement is where |ṡ| meets the coasting w: the phase solves its equation to rounding
    assert -np.cos(u_r) == pytest.approx(np.cos(u_d) * np.exp(-kappa * (u_r - u_d)), rel=1e-12)
    # the rectified loop dissipates more than the direct one (the flywheel energy taken at disengagement is
    # dissipated while coasting instead of returned): c_eq > c_e
    assert lp.equivalent_damping > c_e


def test_loop_sampled_force_converges_to_the_closed_form():
    # oracle: the closed-form generator work; the sampled loop's force (0 while coasting, b_g s̈ + c_e ṡ
    # engaged) integrated by the periodic trapezoid converges to it at first order (the force jumps at each
    # re-engagement): 2^16 samples per period within 2e-4
    p = QuarterCar.from_preset("li2019_car", transmission="rectifier").params
    lp = parameters_loop(p, 10.0, 0.004, samples_per_period=2**16)
    v = 0.004 * 2 * np.pi * 10.0 * np.cos(2 * np.pi * 10.0 * lp.time_s)
    sampled = float(np.sum(lp.force_n * v) * (lp.time_s[1] - lp.time_s[0]))
    assert sampled == pytest.approx(lp.work_j, rel=2e-4)


def test_loop_limits():
    # oracle: the closed forms of the limits. No generator inertia: always engaged, c_eq = c_e (1e-12). No EM
    # damping (a flywheel behind the clutches): it disengages at the velocity peaks and re-engages at the next,
    # engaged for no time: the generator takes no work per period (to rounding of the flywheel's ½ b_g X²ω²);
    # the re-engagement phase u_r = π is resolved to ~√eps (cos is flat there): engaged fraction within 1e-8 of 0
    p0 = QuarterCar.from_preset("li2019_car", transmission="rectifier", J_M=0.0).params
    assert parameters_loop(p0, 3.0, 0.004).equivalent_damping == pytest.approx(1500.0, rel=1e-12)
    pf = QuarterCar.from_preset("li2019_car", transmission="rectifier", c_e=0.0).params
    lp = parameters_loop(pf, 3.0, 0.004)
    scale = 0.5 * pf.generator_inertance * (0.004 * 2 * np.pi * 3.0) ** 2
    assert abs(lp.work_motor_j) < 1e-12 * scale and lp.engaged_fraction == pytest.approx(0.0, abs=1e-8)


def test_cli_loop_and_simulate_with_the_rectifier():
    # oracle: the API's numbers (the CLI carries them unchanged)
    from cli_helpers import run_json

    p = QuarterCar.from_preset("li2019_car", transmission="rectifier").params
    d = run_json("loop", "--frequency", "3", "--amplitude", "0.004", "--set", "transmission=rectifier")
    assert d["equivalent_damping"] == parameters_loop(p, 3.0, 0.004).equivalent_damping
    s = run_json(
        "simulate",
        "--preset",
        "li2019_car",
        "--road",
        "iso:C:20:1",
        "--duration",
        "2",
        "--set",
        "transmission=rectifier",
    )
    assert s["energy"]["engagement_loss_j"] >= 0.0 and "dissipated_motor_coasting_j" in s["energy"]


def test_refusals_in_one_line():
    with pytest.raises(ParameterError) as ei:  # no generator: neither EM damping nor generator inertia
        QuarterCar.from_preset("li2019_car_passive", transmission="rectifier")
    assert "needs a generator" in str(ei.value) and "\n" not in str(ei.value)
    with pytest.raises(ParameterError):
        QuarterCar.from_preset("li2019_car", transmission="clutch")
    model = QuarterCar.from_preset("li2019_car", transmission="rectifier")
    with pytest.raises(SettingsError) as ei:
        simulate_nonlinear(model, Sine(0.01, 3.0), 0.2, law=parse_law("skyhook:2500"))
    assert "rectifier" in str(ei.value) and "\n" not in str(ei.value)
    assert not model.params.damper_is_linear and "transmission" in model.params.nonlinear_elements
    # a generator without inertia (b set to 0) is meaningful: always engaged, the direct model's loop
    p = QuarterCar.from_preset("li2019_car", transmission="rectifier", b=0.0).params
    assert parameters_loop(p, 3.0, 0.004).engaged_fraction == 1.0
