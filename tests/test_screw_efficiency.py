"""The ball screw's efficiency by the direction of the power (theory §10.1): the stroke supplies F_g/η_fwd while it
drives the generator side (F_g = b s̈ + c_e ṡ, P_g = F_g ṡ > 0) and receives F_g·η_back while the flywheel drives
it back. Oracles: the lossless default against the present run, the loop's loss under a sine stroke in closed
form against quadrature, the energy ledger, and solve_ivp DOP853 with events."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from regensus.analysis.loop import DamperLoop, loop_work, parameters_loop, screw_loop_work
from regensus.errors import ParameterError, PlausibilityWarning, SettingsError
from regensus.mechanics.control_laws import parse_law
from regensus.mechanics.nonlinear import damper_force, simulate_nonlinear, simulate_nonlinear_samples
from regensus.mechanics.quarter_car import QuarterCar
from regensus.roads import ISO8608Road, Sine

ROAD = ISO8608Road("C", 20.0, seed=1)
LOSSY = dict(eta_screw_fwd=0.9, eta_screw_back=0.8)


def _samples(duration, fs=1000.0):
    t = np.arange(int(duration * fs) + 1) / fs
    return t, ROAD.sample(t)


@pytest.mark.parametrize("transmission", ["direct", "rectifier"])
def test_lossless_screw_is_the_present_run_bit_for_bit(transmission):
    # oracle: the present model. η = 1 (given explicitly) is the default: the same kernel (the corners'
    # integrate_corners or integrate_rectifier, no screw mode), equal states, outputs and ledger bit for bit (tolerance 0), and the
    # ledger's JSON keys unchanged
    kw = dict(F_c=20.0, stroke_max=0.015, transmission=transmission)
    t, g = _samples(2.0)
    base = simulate_nonlinear_samples(QuarterCar.from_preset("li2019_car", **kw), t, g)
    one = simulate_nonlinear_samples(
        QuarterCar.from_preset("li2019_car", eta_screw_fwd=1.0, eta_screw_back=1.0, **kw), t, g
    )
    np.testing.assert_array_equal(one.states, base.states)
    np.testing.assert_array_equal(one.outputs, base.outputs)
    assert one.energy == base.energy and one.steps == base.steps
    assert one.screw_factor_signal is None and one.screw_switches == 0
    assert "dissipated_screw_j" not in one.energy.to_dict() and "screw_loss" not in one.energy.to_dict()
    p = QuarterCar.from_preset("li2019_car", eta_screw_fwd=1.0, eta_screw_back=1.0).params
    assert p.damper_is_linear and p.nonlinear_elements == []  # the exact linear path still applies


def test_nearly_lossless_screw_kernel_approaches_the_direct_kernel():
    # oracle: the direct kernel (corners_kernel.integrate_corners). η_fwd = η_back = 1 − 1e-9 runs the screw's kernel (its own
    # direction mode and events) on a model 1e-9 from the lossless one: the states agree within 1e-7 of the peak
    # (both at rtol 1e-10; measured 2.1e-8 on the wheel velocity: 1e-7). The screw's loss is 1e-9 (E₊ + E₋) with
    # E₊ − E₋ the EM dissipation: at least 1e-9 of it (measured 1.014e-9)
    kw = dict(F_c=20.0, stroke_max=0.015)
    t, g = _samples(2.0)
    base = simulate_nonlinear_samples(QuarterCar.from_preset("li2019_car", **kw), t, g, rtol=1e-10)
    eta = 1.0 - 1e-9
    near = simulate_nonlinear_samples(
        QuarterCar.from_preset("li2019_car", eta_screw_fwd=eta, eta_screw_back=eta, **kw), t, g, rtol=1e-10
    )
    assert near.screw_switches > 10 and near.stop_contacts > 0
    err = np.max(np.abs(near.states - base.states), axis=0) / np.max(np.abs(base.states), axis=0)
    assert np.max(err) < 1e-7
    ratio = near.energy.dissipated_screw_j / near.energy.dissipated_motor_j
    assert 1e-9 * (1 - 1e-6) <= ratio < 3e-9


def _phase_loss(p, f_hz, X):
    """The screw's loss per period by scipy quad of (e − 1) P_g over the phases of one period, split where
    P_g = (b s̈ + c_e ṡ) ṡ changes sign (ṡ = 0 at u = ±π/2, F_g = 0 where tan u = c_e/(bω)), each phase's e
    taken from the sign of P_g at its midpoint."""
    b, c, w = p.inertance, p.em_damping, 2 * np.pi * f_hz

    def power(u):  # P_g [W] at phase u = ωt
        return (b * (-X * w * w * np.sin(u)) + c * X * w * np.cos(u)) * X * w * np.cos(u)

    u0 = math.atan2(c, b * w)  # F_g = 0
    cuts = sorted({0.0, np.pi / 2, 3 * np.pi / 2, u0 % (2 * np.pi), (u0 + np.pi) % (2 * np.pi), 2 * np.pi})
    total = 0.0
    for lo, hi in zip(cuts[:-1], cuts[1:], strict=True):
        e = 1 / p.eta_screw_fwd if power(0.5 * (lo + hi)) > 0 else p.eta_screw_back
        total += (e - 1) * quad(power, lo, hi, epsabs=0, epsrel=1e-13)[0] / w  # dt = du/ω
    return total


@pytest.mark.parametrize("f_hz", [1.0, 3.0, 10.0])
def test_loop_loss_closed_form_against_quadrature(f_hz):
    # oracle: scipy quad of the loss (e − 1) P_g phase by phase (independent of the closed form
    # (1/η_fwd − 1) X²ω(bω + (π − φ)c_e) + (1 − η_back) X²ω(bω − φ c_e)): relative 1e-10
    p = QuarterCar.from_preset("li2019_car", **LOSSY).params
    X = 0.004
    exact = screw_loop_work(p, f_hz, X)
    assert exact == pytest.approx(_phase_loss(p, f_hz, X), rel=1e-10)
    lp = parameters_loop(p, f_hz, X)
    assert isinstance(lp, DamperLoop)
    assert lp.work_screw_j == exact
    w = 2 * np.pi * f_hz
    # the loop's total work: the EM dissipation π c_e ω X² (closed form) plus the screw's loss, 1e-12
    assert lp.work_j == pytest.approx(np.pi * p.em_damping * w * X**2 + exact, rel=1e-12)
    assert lp.work_motor_j == pytest.approx(np.pi * p.em_damping * w * X**2, rel=1e-9)  # sampled cos², 1e-9
    # the sampled force record (e F_g: it jumps at ṡ = 0) integrated by loop_work's spectral derivative
    # converges to the closed form (the integrand e F_g ṡ is continuous, with kinks): 2^14 samples per period
    # within 1e-8
    sampled = loop_work(lp.stroke_m, lp.force_n, lp.time_s[1] - lp.time_s[0])
    assert sampled == pytest.approx(lp.work_j, rel=1e-8)  # measured ≤ 5e-10


def test_loop_limits():
    # oracle: closed forms. No inertance (b = 0): P_g = c_e ṡ² >= 0, always forward: c_eq = c_e/η_fwd (1e-12),
    # η_back plays no part. No EM damping (a flywheel alone): per period it takes and returns 2·½ b X²ω², so the
    # loss is b X²ω² (1/η_fwd − η_back) (1e-12) and c_eq = that/(π ω X²)
    X, f = 0.004, 3.0
    w = 2 * np.pi * f
    p0 = QuarterCar.from_preset("li2019_car", b=0.0, **LOSSY).params
    assert parameters_loop(p0, f, X).equivalent_damping == pytest.approx(p0.em_damping / 0.9, rel=1e-12)
    pf = QuarterCar.from_preset("li2019_car", c_e=0.0, **LOSSY).params
    lp = parameters_loop(pf, f, X)
    loss = pf.inertance * X**2 * w**2 * (1 / 0.9 - 0.8)
    assert lp.work_screw_j == pytest.approx(loss, rel=1e-12)
    assert lp.equivalent_damping == pytest.approx(loss / (np.pi * w * X**2), rel=1e-10)


def test_ledger_closes_with_the_screw_row():
    # oracle: energy conservation, road work = Δ(car + ½ b ṡ² + stops) + passive + EM + friction + tire + screw;
    # each dissipation is a quadrature state: residual ≤ 1e-8 of the energy scale (bound 1e-6; measured ~3e-9)
    model = QuarterCar.from_preset("li2019_car", F_c=20.0, stroke_max=0.03, **LOSSY)
    r = simulate_nonlinear(model, ROAD, 20.0)
    e = r.energy
    assert e.relative_residual < 1e-8
    assert r.screw_switches > 100
    d = e.to_dict()
    assert "dissipated_screw_j" in d and "screw_loss" not in d
    # bounds of the loss: forward it is (1/η_fwd − 1) of the power taken, back (1 − η_back) of the power given;
    # the generator side takes at least its EM dissipation, so the loss is at least (1/η_fwd − 1)·EM
    assert e.dissipated_screw_j >= (1 / 0.9 - 1) * e.dissipated_motor_j
    # the row against the trapezoid of the sampled loss power (e − 1) F_g ṡ (kinks at the switches; measured
    # 8e-5): 5e-4
    p = model.params
    rate = r.states[:, 3] - r.states[:, 1]
    f_g = p.inertance * np.gradient(rate, r.time_s) + p.em_damping * rate  # s̈ by central differences
    sampled = np.trapezoid((r.screw_factor_signal - 1.0) * f_g * rate, r.time_s)
    assert sampled == pytest.approx(e.dissipated_screw_j, rel=5e-4)
    # the direction the kernel held at the samples is the sign of P_g there (away from the switches)
    p_g = f_g * rate
    clear = np.abs(p_g) > 1e-3 * np.max(np.abs(p_g))
    assert np.all((r.screw_factor_signal[clear] > 1.0) == (p_g[clear] > 0.0))


def _reference(params, t, g):
    """solve_ivp DOP853 (rtol 1e-11) of the hybrid system, interval by interval on the piecewise-linear road,
    the direction switches (P_g = F_g ṡ through 0) located by solve_ivp's own event root-finding."""
    p = params
    ms, mu, b0, c_e = p.m_s, p.m_u, p.inertance, p.em_damping

    def accel(z, tau, g0, sl, fwd):
        e = 1 / p.eta_screw_fwd if fwd else p.eta_screw_back
        b = e * b0
        det = ms * mu + b * (ms + mu)
        s, v = z[2] - z[0], z[3] - z[1]
        F = damper_force(p, s, v)
        d = F["passive"] + F["friction"] + e * F["motor"]
        spring = p.k_s * s + F["stop"]
        r_s, r_u = spring + d, p.k_t * (g0 + sl * tau - z[2]) - spring - d
        return ((mu + b) * r_s + b * r_u) / det, (b * r_s + (ms + b) * r_u) / det

    y = np.array([g[0], 0.0, g[0], 0.0])
    fwd = True
    out = [y.copy()]
    for k in range(t.size - 1):
        h, g0, sl = t[k + 1] - t[k], g[k], (g[k + 1] - g[k]) / (t[k + 1] - t[k])
        tau = 0.0
        while tau < h:

            def f(s_, z, fwd=fwd, g0=g0, sl=sl):
                a_s, a_u = accel(z, s_, g0, sl, fwd)
                return [z[1], a_s, z[3], a_u]

            def power(s_, z, fwd=fwd, g0=g0, sl=sl):
                a_s, a_u = accel(z, s_, g0, sl, fwd)
                v = z[3] - z[1]
                return (b0 * (a_u - a_s) + c_e * v) * v

            power.terminal, power.direction = True, (-1 if fwd else 1)
            sol = solve_ivp(f, (tau, h), y, method="DOP853", rtol=1e-11, atol=1e-14, events=power)
            y = sol.y[:, -1].copy()
            if sol.status == 1 and sol.t[-1] > tau + 1e-14:  # a direction switch inside the interval
                fwd = not fwd
                tau = sol.t[-1]
            else:
                tau = h
        out.append(y.copy())
    return np.array(out)


def test_run_against_solve_ivp_with_events():
    # oracle: solve_ivp DOP853 (rtol 1e-11) with its event location (another solver, another root finder) of the
    # same hybrid system; li2019_car with the lossy screw and friction on ISO C at 20 m/s, 0.6 s (26 direction
    # switches): within 1e-6 of the peak, the accuracy bound
    model = QuarterCar.from_preset("li2019_car", F_c=20.0, **LOSSY)
    t, g = _samples(0.6)
    r = simulate_nonlinear_samples(model, t, g, rtol=1e-11)
    ref = _reference(model.params, t, g)
    assert r.screw_switches >= 10
    err = np.max(np.abs(r.states - ref), axis=0) / np.max(np.abs(ref), axis=0)
    assert np.max(err) < 1e-6  # the bound against solve_ivp (measured 1.3e-9)


def test_cli_loop_and_simulate_with_the_screw():
    # oracle: the API's numbers (the CLI carries them unchanged)
    from cli_helpers import run_json

    d = run_json(
        "loop", "--preset", "li2019_car", "--frequency", "3", "--amplitude", "0.004", "--set", "eta_screw_fwd=0.9"
    )
    p = QuarterCar.from_preset("li2019_car", eta_screw_fwd=0.9).params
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
        "eta_screw_fwd=0.9",
        "--set",
        "eta_screw_back=0.8",
    )
    assert s["energy"]["dissipated_screw_j"] > 0.0


def test_refusals_in_one_line():
    for bad in (0.0, 1.5, -0.1):
        with pytest.raises(ParameterError) as ei:
            QuarterCar.from_preset("li2019_car", eta_screw_fwd=bad)
        assert "eta_screw_fwd" in str(ei.value) and "\n" not in str(ei.value)
    with pytest.raises(ParameterError) as ei:  # with the motion rectifier: not modelled
        QuarterCar.from_preset("li2019_car", transmission="rectifier", eta_screw_back=0.8)
    assert "rectifier" in str(ei.value) and "\n" not in str(ei.value)
    model = QuarterCar.from_preset("li2019_car", **LOSSY)
    with pytest.raises(SettingsError) as ei:  # a semi-active law: not modelled
        simulate_nonlinear(model, Sine(0.01, 3.0), 0.2, law=parse_law("skyhook:2500"))
    assert "eta_screw" in str(ei.value) and "\n" not in str(ei.value)
    # a nonlinear element: the linear analyses refuse it, by name
    assert not model.params.damper_is_linear
    assert model.params.nonlinear_elements == ["eta_screw_fwd", "eta_screw_back"]
    with pytest.raises(ParameterError) as ei:
        model.params.require_linear_damper("the harmonic response")
    assert "eta_screw_fwd" in str(ei.value)
    # no generator behind the screw: no effect, said in one warning
    with pytest.warns(PlausibilityWarning, match="no effect"):
        QuarterCar.from_preset("li2019_car_passive", eta_screw_fwd=0.9)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        QuarterCar.from_preset("li2019_car", eta_screw_fwd=0.9)  # a generator: no warning
