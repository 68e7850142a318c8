"""The ideal semi-active car (theory §10.9): the EMD's damping set by a law (§10.8) inside the compiled integrator,
its passivity, its ledger, the compiled laws against the numpy laws, and ``simulate --control`` on li2019_car."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from cli_helpers import run_error, run_json
from regensus.errors import SettingsError
from regensus.mechanics.control_laws import LAWS, DampingLaw, parse_law
from regensus.mechanics.nonlinear import NONLINEAR_LEDGER_BOUND, law_damping, simulate_nonlinear
from regensus.mechanics.quarter_car import QuarterCar
from regensus.mechanics.time_domain import simulate
from regensus.roads import ISO8608Road, Sine
from semiactive_oracle import semiactive_reference

CAR = QuarterCar.from_preset("li2019_car")
ROAD_C = ISO8608Road("C", 20.0, seed=1)
TABLE_LAWS = ("constant:1500", "skyhook:2500", "groundhook:2500", "hybrid:2500:1000", "add:4000")


def _quiet(fn, *args, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the undamped wheel of a c_min = 0 law may leave the road: warned, not tested
        return fn(*args, **kw)


def test_compiled_laws_equal_the_numpy_laws():
    # oracle: DampingLaw.damping (numpy) — the compiled twin does the same operations; on one machine they agree
    # bit for bit, but numba may contract a*b+c into an FMA where the CPU has one (measured 1.6e-13 relative with
    # OpenBLAS's and LLVM's AVX-512 paths), so the tolerance is 1e-12 of the law's c_max. Inputs include exact
    # rest (ṡ = 0), strokes at the rest threshold and sign changes of every product
    rng = np.random.default_rng(7)
    n = 20000
    v_s, v_u, a_s = rng.normal(0, 0.5, n), rng.normal(0, 0.5, n), rng.normal(0, 5.0, n)
    v_u[:500] = v_s[:500]  # ṡ = 0 exactly
    v_u[500:1000] = v_s[500:1000] + rng.uniform(-2e-9, 2e-9, 500)  # about the rest threshold
    a_s[1000:1500] = 0.0
    for law in LAWS:
        for lo, hi in ((0.0, 5000.0), (300.0, 2000.0)):
            gains = tuple(2500.0 - 1000.0 * i for i in range(len(LAWS[law])))
            if law == "constant":  # a constant law lies within its bounds (refused otherwise)
                gains = (min(gains[0], hi),)
            lw = DampingLaw(law, gains, lo, gains[0] if law == "add" else hi)  # add:G's c_max is G
            np.testing.assert_allclose(
                law_damping(lw, v_s, v_u, a_s), lw.damping(v_s, v_u, a_s), rtol=0, atol=1e-12 * hi
            )


def test_constant_law_is_the_linear_car():
    # oracle: the exact FOH stepping of the linear car with c_e = 2000 N·s/m (time_domain.simulate); the law
    # replaces the preset's c_e = 1500; tolerance 1e-7 of each state's peak, as for the nonlinear integrator
    road = Sine(0.01, 3.0)
    lin = simulate(QuarterCar.from_preset("li2019_car", c_e=2000.0), road, 2.0)
    r = simulate_nonlinear(CAR, road, 2.0, law=parse_law("constant:2000"))
    peak = np.max(np.abs(lin.states), axis=0)
    err = np.max(np.abs(r.states - lin.states), axis=0)
    assert np.all(err <= 1e-7 * peak), err / peak
    # the EM row against the exact quadratic form of the linear ledger: 1e-7 relative
    assert abs(r.energy_harvested_j - lin.energy.dissipated_motor_j) <= 1e-7 * lin.energy.dissipated_motor_j
    np.testing.assert_array_equal(r.em_damping_signal, 2000.0)


def test_skyhook_against_solve_ivp():
    # oracle: an independent solver (DOP853, rtol 1e-10) with the numpy law; tolerance 1e-6 of each state's
    # peak over 1 s of ISO class C at 20 m/s (measured in the report)
    law = parse_law("skyhook:2500", 0.0, 5000.0)
    t = np.arange(1001) / 1000.0
    g = ROAD_C.sample(t)
    from regensus.mechanics.nonlinear import simulate_nonlinear_samples

    r = _quiet(simulate_nonlinear_samples, CAR, t, g, law=law)
    ref = semiactive_reference(law, CAR, t, g)[:, :4]
    err = np.max(np.abs(r.states - ref), axis=0) / np.max(np.abs(ref), axis=0)
    assert np.all(err <= 1e-6), err


def test_add_against_solve_ivp():
    # oracle: DOP853 (rtol 1e-10) with the numpy add law reading a_s at c_min (theory §10.9), an on/off law whose
    # switching instants only the error control locates; tolerance 1e-6 of each state's peak over 0.5 s
    # (measured 1.5e-7)
    law = parse_law("add:4000", 0.0, 4000.0)
    t = np.arange(501) / 1000.0
    g = ROAD_C.sample(np.arange(1001) / 1000.0)[:501]
    from regensus.mechanics.nonlinear import simulate_nonlinear_samples

    r = _quiet(simulate_nonlinear_samples, CAR, t, g, law=law)
    ref = semiactive_reference(law, CAR, t, g)[:, :4]
    err = np.max(np.abs(r.states - ref), axis=0) / np.max(np.abs(ref), axis=0)
    assert np.all(err <= 1e-6), err


@pytest.mark.parametrize("spec", TABLE_LAWS)
def test_every_law_is_passive_and_its_ledger_closes(spec):
    # oracles: passivity — c_e in [c_min, c_max] with c_min >= 0, so c_e ṡ² >= 0 at every sample; the energy
    # balance road work = Δ stored + EM + tire (li2019_car: no passive damper, friction or stops) within
    # NONLINEAR_LEDGER_BOUND; the harvested energy against the trapezoid of the sampled power c_e ṡ² (an
    # independent quadrature of the recorded signal): 1 % (1 kHz samples of a switching law)
    law = parse_law(spec, 0.0, 5000.0)
    r = _quiet(simulate_nonlinear, CAR, ROAD_C, 5.0, law=law)
    c = r.em_damping_signal
    assert c is not None and np.all((law.c_min <= c) & (c <= law.c_max))
    assert r.power_motor_min_w >= 0.0
    assert r.energy_spent_j == 0.0 and r.self_powered
    assert r.energy.relative_residual <= NONLINEAR_LEDGER_BOUND
    e = r.energy
    assert e.dissipated_damper_j == 0.0 and e.dissipated_friction_j == 0.0
    assert abs(e.road_work_j - e.stored_change_j - e.dissipated_motor_j - e.dissipated_tire_j) <= 1e-6 * e.road_work_j
    p = r["power_motor_w"]
    trap = float(np.sum(0.5 * (p[1:] + p[:-1]) * np.diff(r.time_s)))
    assert abs(trap - r.energy_harvested_j) <= 1e-2 * r.energy_harvested_j


def test_add_reads_the_acceleration_at_c_min():
    # oracle: the definition used by the kernel — at a sample, ADD gives c_max exactly where the body acceleration
    # with the EM force at c_min, a_s − m_u (c_e − c_min) ṡ / det, opposes the stroke
    law = parse_law("add:4000", 200.0)
    r = _quiet(simulate_nonlinear, CAR, ROAD_C, 2.0, law=law)
    sdot = r["v_u"] - r["v_s"]
    p = CAR.params  # the EM force F enters the body acceleration as m_u F / (m_s m_u + b (m_s + m_u))
    gain = p.m_u / (p.m_s * p.m_u + p.inertance * (p.m_s + p.m_u))
    a_min = r["body_acceleration"] - gain * (r.em_damping_signal - law.c_min) * sdot
    np.testing.assert_array_equal(r.em_damping_signal, law.damping(r["v_s"], r["v_u"], a_min))
    assert 0 < np.mean(r.em_damping_signal == 4000.0) < 1  # it does switch


def test_api_refusals():
    with pytest.raises(SettingsError, match="law must be a DampingLaw"):
        simulate_nonlinear(CAR, ROAD_C, 1.0, law="skyhook:2500")


def test_cli_semiactive_keys():
    d = run_json(
        "simulate", "--preset", "li2019_car", "--road", "iso:C:20:1", "--control", "skyhook:2500", "--duration", "2"
    )
    linear = run_json("simulate", "--preset", "li2019_car", "--road", "iso:C:20:1", "--duration", "2")
    assert set(linear) - {"warnings"} <= set(d)  # every key of the linear simulate kept
    for key in (
        "power_motor_mean_w",
        "power_motor_min_w",
        "energy_harvested_j",
        "energy_spent_j",
        "net_energy_j",
        "self_powered",
        "body_acceleration_rms",
        "body_acceleration_wk_rms",
        "tire_load_rms",
        "energy_relative_residual",
        "law",
    ):
        assert key in d, key
    assert d["power_motor_min_w"] >= 0.0 and d["self_powered"] is True and d["energy_spent_j"] == 0.0
    assert d["law"].startswith("skyhook (c_sky = 2500") and "[0, 10000]" in d["law"]
    # oracle: the harvested energy over the run is the mean power times the duration (same ledger row): 1e-12
    assert d["energy_harvested_j"] == pytest.approx(d["power_motor_mean_w"] * 2.0, rel=1e-12)
    # constant:1500 is the preset's own c_e = 1500: the linear simulate's numbers (exact FOH): 1e-6 relative
    c = run_json("simulate", "--preset", "li2019_car", "--road", "iso:C:20:1", "--control", "constant:1500", "-t", "2")
    assert c["power_motor_mean_w"] == pytest.approx(linear["power_motor_mean_w"], rel=1e-6)
    assert c["body_acceleration_rms"] == pytest.approx(linear["body_acceleration_rms"], rel=1e-6)


@pytest.mark.parametrize(
    "args, msg",
    [
        (["--control", "skyhock:2500"], "cannot read control"),
        (["--control", "skyhook:2500", "--c-min", "6000", "--c-max", "5000"], "must not exceed"),
        (["--control", "skyhook:2500", "--c-min", "-1"], "asks the motor to push"),
        (["--control", "constant:20000"], "outside --c-min"),
        (["--control", "skyhook:2500", "--set", "c_e=100"], "drop --set c_e"),
        (["--preset", "li2019_rig", "--control", "skyhook:2500", "--c-min", "9", "--c-max", "1"], "must not exceed"),
    ],
)
def test_cli_refusals(args, msg):
    base = ["simulate", "--road", "iso:C:20:1", "--duration", "0.5"]
    if "--preset" not in args:
        base += ["--preset", "li2019_car"]
    assert msg in run_error(*base, *args)
