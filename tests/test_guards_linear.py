"""Guards of the linear quarter car and its analyses: exact ledgers for stiff designs, self-checks,
bounds of the CLI options, memory refusals, plausibility warnings and clean type errors.

Every answer is either right within its stated tolerance (each test names its oracle) or a refusal:
a RegensusError subclass in the API, one ``error:`` line with exit code 2 (or 3 for a result that
failed its own check) on the command line.
"""

from __future__ import annotations

import math
import tracemalloc

import numpy as np
import pytest
from typer.testing import CliRunner

from cli_helpers import run_error, run_json
from conftest import complex_solve
from regensus.analysis.frequency import frequency_response
from regensus.analysis.harmonic import harmonic_response, harmonic_summary
from regensus.analysis.loop import damper_loop, equivalent_damping, loop_work
from regensus.analysis.modal import modal_analysis, natural_frequencies_vs_inertance
from regensus.analysis.random_road import random_road_statistics, spectral_statistics
from regensus.checks import G_ACC
from regensus.cli import app
from regensus.errors import ParameterError, PlausibilityWarning, ResultCheckError, SettingsError
from regensus.mechanics import time_domain
from regensus.mechanics.quarter_car import QuarterCar, natural_frequencies
from regensus.mechanics.time_domain import LEDGER_RESIDUAL_BOUND, simulate, simulate_samples
from regensus.roads import ISO8608Road, Sine, parse_road

#: stiff designs lift the tire off the road (a warning, checked below where it is the point)
pytestmark = pytest.mark.filterwarnings("ignore::regensus.errors.PlausibilityWarning")

STIFF = {"c_e": 1e6, "m_u": 0.1}  # the reproducer: a 1e6 N·s/m damper on a 100 g wheel (ρ(Ā) h ≈ 1e4 at 1 kHz)


# ---------------------------------------------------------------- the ledger of stiff designs
def test_stiff_ledger_agrees_with_fine_sampling():
    """Reproducer: at 1 kHz the ledger said 1.2e30 W (relative residual 1.03); at 20 kHz 7.9 W."""
    car = QuarterCar.from_preset("li2019_car", **STIFF)
    coarse = simulate(car, Sine(0.01, 3.0), 5.0, 1000.0)
    fine = simulate(car, Sine(0.01, 3.0), 5.0, 20000.0)
    # Oracle: the same run at 20 kHz, where ‖Ā h‖ is 20 times smaller. The piecewise-linear road of
    # step h carries the sine at A·sinc²(f h) (the triangle kernel's transform), so mean powers scale
    # as sinc⁴(f h): 1 − 5.9e-5 at 1 kHz. After that correction they agree to 1e-6 (measured 1.5e-7).
    corr = np.sinc(3.0 / 1000.0) ** 4 / np.sinc(3.0 / 20000.0) ** 4
    assert coarse.mean_power_motor_w == pytest.approx(fine.mean_power_motor_w * corr, rel=1e-6)
    assert coarse.energy.road_work_j == pytest.approx(fine.energy.road_work_j * corr, rel=1e-5)  # same, 2e-6
    for r in (coarse, fine):
        # conservation of energy, to the stated bound (measured 4e-14 and 8e-13)
        assert r.energy.relative_residual < LEDGER_RESIDUAL_BOUND
        assert r.energy.relative_residual < 1e-10


def test_stiff_ledger_steady_sine_vs_closed_form():
    # Oracle: the closed-form harmonic power p_out = c_e ω² |x1|²/2 (theory §4; analysis/harmonic.py is
    # itself checked against hand-solved complex systems), times sinc⁴(f h) for the sampled road. The run
    # starts on the harmonic steady state (x0 from the hand complex solve of conftest), so only the tiny
    # transient of the FOH amplitude mismatch remains: rel 1e-7 over 60 s (measured 1.9e-9).
    f, A, fs = 3.0, 0.01, 1000.0
    car = QuarterCar.from_preset("li2019_car", **STIFF)
    p = car.params
    Z = complex_solve(p.m_s, p.m_u, p.k_s, p.k_t, p.c_s + p.em_damping, p.inertance, 0.0, f)
    w = 2 * np.pi * f
    x0 = [A * Z[0].imag, A * w * Z[0].real, A * Z[1].imag, A * w * Z[1].real]
    r = simulate(car, Sine(A, f), 60.0, fs, x0=x0)
    p_out = float(harmonic_response(p, f, A).power_motor_w)
    assert r.mean_power_motor_w == pytest.approx(p_out * np.sinc(f / fs) ** 4, rel=1e-7)
    assert r.energy.relative_residual < 1e-10  # conservation of energy (measured 2e-13)


def test_stiff_tire_on_random_road():
    # Reproducer: k_t = 1e7 N/m on the default ISO road. Oracle: conservation of energy (the ledger's own
    # balance) below 1e-10 (measured 6e-15), and the motor power against a run at 4 kHz of the same
    # (class, speed, seed): not the same samples, so only to their statistical agreement, 5 % (measured 1 %).
    car = QuarterCar.from_preset("li2019_car", k_t=1e7)
    r = simulate(car, ISO8608Road("C", 16.667, seed=1), 10.0, 1000.0)
    assert r.energy.relative_residual < 1e-10
    r4 = simulate(car, ISO8608Road("C", 16.667, seed=1), 10.0, 4000.0)
    assert r.mean_power_motor_w == pytest.approx(r4.mean_power_motor_w, rel=0.05)


@pytest.mark.parametrize("c_e", [1e2, 1e4, 1e7])
@pytest.mark.parametrize("m_u", [0.1, 100.0])
@pytest.mark.parametrize("k_t", [1e5, 1e8])
def test_ledger_closes_over_stiff_designs(c_e, m_u, k_t):
    # Oracle: conservation of energy, road work = Δ stored + dissipated. Before the fix 56 of 192 such
    # runs exceeded 1e-6 (up to 7e5, or NaN); now ≤ 5e-13 over c_e 1e2–1e7, m_u 0.1–100, k_t 1e5–1e8.
    car = QuarterCar.from_preset("li2019_car", c_e=c_e, m_u=m_u, k_t=k_t)
    r = simulate(car, Sine(0.01, 3.0), 2.0, 1000.0)
    assert r.energy.relative_residual < 1e-10
    assert np.isfinite(r.mean_power_motor_w) and r.mean_power_motor_w >= 0  # passivity of c_e


def test_cli_stiff_reproducer():
    d = run_json("simulate", "--road", "sine:3:0.01", "--duration", "5", "--set", "c_e=1e6", "--set", "m_u=0.1")
    # the 20 kHz value (7.8983 W) times sinc⁴(3 Hz / 1 kHz) / sinc⁴(3 Hz / 20 kHz), as above: rel 1e-6
    assert d["power_motor_mean_w"] == pytest.approx(7.8982744 * 0.99994093, rel=1e-6)
    assert d["energy"]["relative_residual"] < LEDGER_RESIDUAL_BOUND


# ---------------------------------------------------------------- every result checks itself
def test_ledger_bound_is_enforced(monkeypatch):
    # A bound below every run's rounding: the check must refuse (ResultCheckError; CLI exit 3).
    monkeypatch.setattr(time_domain, "LEDGER_RESIDUAL_BOUND", 1e-300)
    car = QuarterCar.from_preset("li2019_car")
    with pytest.raises(ResultCheckError, match="energy balance does not close"):
        simulate(car, Sine(0.01, 3.0), 1.0)
    res = CliRunner().invoke(app, ["simulate", "--road", "sine:3:0.01", "--duration", "1"])
    assert res.exit_code == 3 and res.stderr.startswith("error: result failed its own check: ")


@pytest.fixture(scope="module")
def broken():
    """Parameters beyond floating point, built without validation (the parameter bounds refuse them)."""
    p = QuarterCar.from_preset("li2019_car").params
    return {
        "overflow": QuarterCar(p.model_copy(update={"m_u": 1e-300, "k_t": 1e300}), "overflow"),
        "damping": QuarterCar(p.model_copy(update={"c_s": 1e305}), "damping"),
    }


@pytest.mark.parametrize("case", ["overflow", "damping"])
def test_non_finite_results_are_refused(broken, case):
    car = broken[case]
    for run in (
        lambda: simulate(car, Sine(0.01, 3.0), 1.0),
        lambda: modal_analysis(car),
        lambda: harmonic_response(car.params, 3.0, 0.01),
        lambda: random_road_statistics(car.params, "C", 10.0),
    ):
        with pytest.raises(ResultCheckError, match="not finite|floating point"):
            run()
    if case == "damping":
        with pytest.raises(ResultCheckError, match="not finite"):
            frequency_response(car)


@pytest.mark.parametrize(
    "run",
    [
        lambda p: harmonic_response(p, 1e300, 0.01),  # was ZeroDivisionError
        lambda p: harmonic_response(p, 1.0, 1e300),  # was η = 0.0
        lambda p: harmonic_summary({"m_s": 300.0, "m_u": 30.0, "k_s": 2e4, "k_t": 2e5}, [1e300], 0.01, ["efficiency"]),
        lambda p: random_road_statistics(p, "C", 1e300),  # was ZeroDivisionError
        lambda p: harmonic_response(p, 1e40, 0.01),  # |det D|² overflows: Cramer's rule would give exact zeros
        lambda p: damper_loop(1e308, 0.0, 3.0, 0.01),
    ],
)
def test_api_beyond_floating_point_refused(run):
    with pytest.raises(ResultCheckError):
        run(QuarterCar.from_preset("li2019_car").params)


def test_efficiency_and_damping_ratios_in_range():
    # Oracle: passivity. η = p_out / Σp ∈ [0, 1] and ζ = −Re λ/|λ| ∈ [0, 1] for c, c_t >= 0; the results
    # check themselves (require_fraction), so a returned result satisfies it.
    p = QuarterCar.from_preset("wang_hybrid").params
    h = harmonic_response(p, np.geomspace(0.1, 1000.0, 200), 0.01)
    assert np.all((h.efficiency >= 0) & (h.efficiency <= 1))
    z = modal_analysis(QuarterCar(p)).damping_ratios
    assert np.all((z >= 0) & (z <= 1))


# ---------------------------------------------------------------- bounds of the CLI options: one line, exit 2
@pytest.mark.parametrize(
    "args, needle",
    [
        (["harmonic", "-f", "1e300", "-a", "0.01"], "1000 Hz"),
        (["harmonic", "-f", "1", "-a", "1e300"], "10 m"),
        (["random", "-c", "C", "-u", "1e300"], "150 m/s"),
        (["loop", "-f", "3", "-a", "1e300"], "10 m"),
        (["loop", "-f", "1e300", "-a", "0.01"], "1000 Hz"),
        (["simulate", "--road", "sine:3:1e300"], "10 m"),
        (["simulate", "--road", "sine:1e300:0.01"], "1000 Hz"),
        (["simulate", "--road", "iso:C:1e300"], "150 m/s"),
        (["simulate", "--road", "bump:1e300:1:10"], "10 m"),
        (["simulate", "--set", "c_t=law", "--tire-damping-frequency", "nan"], "finite"),
        (["simulate", "--tire-damping-frequency", "1e300"], "1000 Hz"),
        (["response", "--f-max", "1e300"], "10000 Hz"),
        (["modes", "--set", "m_s=1e300"], "m_s"),
    ],
)
def test_cli_bounds_refuse_in_one_line(args, needle):
    assert needle in run_error(*args)


def test_memory_refusals_before_allocating(monkeypatch):
    # The estimate is sizes × bytes (136 B per simulated sample, 3 kB per response frequency);
    # the budget is pinned to 4 GiB so that the refusal does not depend on this machine.
    monkeypatch.setattr("regensus.checks.memory_budget_bytes", lambda: 4 * 1024**3)
    tracemalloc.start()
    try:
        line = run_error("simulate", "--road", "sine:3:0.01", "--duration", "150000")
        # 150 000 001 samples × 136 B = 19.0 GiB
        assert "150000001 samples" in line and "19 GiB" in line and "4 GiB" in line
        assert "GiB" in run_error("response", "--points", "100000000")
        assert "GiB" in run_error("simulate", "--road", "iso:C:16.667", "--duration", "40000")  # 5.1 GiB
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 50 * 1024**2  # refused before any array of the run was allocated (measured < 5 MiB)
    with pytest.raises(SettingsError, match="more than 200000000"):
        time_domain.require_simulation_memory(1e6, 1e3)


# ---------------------------------------------------------------- plausibility warnings
def _warnings(*args):
    return run_json(*args)["warnings"]


def test_harmonic_millimetres_typed_as_metres_warns():
    d = run_json("harmonic", "-f", "1", "-a", "8")
    text = " | ".join(d["warnings"])
    assert len(d["warnings"]) == 3
    assert "road amplitude of 8 m" in text and "tire leaves the road" in text and "beyond a typical travel" in text
    # the numbers are still computed (linear model: ∝ A²): 2.2 MW
    assert d["power_motor_w"] == pytest.approx(2.19e6, rel=0.01)
    assert _warnings("harmonic", "-f", "1", "-a", "0.008") == []


def test_random_road_warnings_state_the_lift_off_probability():
    d = run_json("random", "-c", "C", "-u", "100")
    # the bare 100 read as m/s (with its km/h reading), the speed beyond a road vehicle's, the lift-off
    parse, speed, tire = d["warnings"]
    assert "for km/h write 100kmh" in parse and "360 km/h" in speed
    # Oracle: a Gaussian dynamic load leaves the road when F_dyn < −(m_s + m_u) g, probability ½ erfc(F/σ√2)
    static = (317.5 + 32.5) * G_ACC  # li2019_car, theory §6
    p = 0.5 * math.erfc(static / (d["tire_load_rms"] * math.sqrt(2.0)))
    assert f"{100 * p:.3g} % of the time" in tire
    assert any("3σ of the stroke" in w for w in _warnings("random", "-c", "H", "-u", "30"))
    assert _warnings("random", "-c", "C", "-u", "16.667") == []


def test_simulate_and_loop_warnings():
    text = " | ".join(_warnings("simulate", "--road", "sine:2:0.35", "--duration", "3"))
    assert "road amplitude of 0.35 m" in text and "tire leaves the road" in text and "typical travel" in text
    assert _warnings("simulate", "--road", "sine:2:0.008", "--duration", "3") == []
    assert "0.2 m, beyond a typical travel" in _warnings("loop", "-f", "3", "-a", "0.2")[0]
    assert _warnings("loop", "-f", "3", "-a", "0.01") == []


def test_api_warns_through_warnings_module():
    car = QuarterCar.from_preset("li2019_car")
    with pytest.warns(PlausibilityWarning, match="tire leaves the road"):
        simulate(car, Sine(0.3, 2.0), 2.0)
    with pytest.warns(PlausibilityWarning, match="beyond a road vehicle's"):
        random_road_statistics(car.params, "C", 100.0)


# ---------------------------------------------------------------- wrong types: RegensusError, not TypeError
_CAR = QuarterCar.from_preset("li2019_car")
_ROAD = parse_road("sine:3:0.01")
_T = np.arange(11) / 1000.0


@pytest.mark.parametrize(
    "call, error",
    [
        (lambda: simulate("car", _ROAD, 1.0), ParameterError),
        (lambda: simulate(_CAR, "sine:3:0.01", 1.0), SettingsError),
        (lambda: simulate(_CAR, _ROAD, duration_s="5"), SettingsError),
        (lambda: simulate(_CAR, _ROAD, 1.0, sample_rate_hz=None), SettingsError),
        (lambda: simulate(_CAR, _ROAD, 1.0, tire_damping_frequency="3"), SettingsError),
        (lambda: simulate(_CAR, _ROAD, 1.0, x0="abcd"), SettingsError),
        (lambda: simulate_samples(_CAR, "t", _T), SettingsError),
        (lambda: simulate_samples(_CAR, _T, [object()] * 11), SettingsError),
        (lambda: simulate_samples(None, _T, _T), ParameterError),
        (lambda: harmonic_response(_CAR.params, "x", 0.01), SettingsError),
        (lambda: harmonic_response(_CAR.params, 1.0, [None]), SettingsError),
        (lambda: harmonic_response("params", 1.0, 0.01), ParameterError),
        (lambda: harmonic_response({"m_s": "a", "m_u": 30, "k_s": 2e4, "k_t": 2e5}, 1.0), ParameterError),
        (lambda: harmonic_response({"m_s": [1, 2], "m_u": 30, "k_s": 2e4, "k_t": 2e5}, [1, 2, 3]), SettingsError),
        (lambda: random_road_statistics("params", "C", 10.0), ParameterError),
        (lambda: random_road_statistics(_CAR.params, 3, 10.0), SettingsError),
        (lambda: random_road_statistics(_CAR.params, "C", "10"), SettingsError),
        (lambda: random_road_statistics(_CAR.params, "C", 10.0, n_points=10**30), SettingsError),
        (lambda: random_road_statistics(_CAR.params, "C", 10.0, n_points=1001.0), SettingsError),
        (lambda: spectral_statistics(42, "C", 10.0), ParameterError),
        (lambda: modal_analysis("car"), ParameterError),
        (lambda: modal_analysis(_CAR, tire_damping_frequency="x"), SettingsError),
        (lambda: natural_frequencies_vs_inertance(_CAR, "x"), SettingsError),
        (lambda: natural_frequencies("a", 30, 2e4, 2e5), ParameterError),
        (lambda: frequency_response("car"), ParameterError),
        (lambda: frequency_response(_CAR, "x"), SettingsError),
        (lambda: frequency_response(_CAR, [1.0], outputs=[3]), SettingsError),
        (lambda: damper_loop("c", 0.0, 3.0, 0.01), SettingsError),
        (lambda: damper_loop(1500.0, 0.0, 3.0, 0.01, samples_per_period=10**30), SettingsError),
        (lambda: damper_loop(1500.0, 0.0, 3.0, 0.01, samples_per_period=64.0), SettingsError),
        (lambda: loop_work("x", [1.0] * 8, 0.1), SettingsError),
        (lambda: loop_work([1.0] * 8, [1.0] * 8, "0.1"), SettingsError),
        (lambda: equivalent_damping([1.0] * 8, [1.0] * 8, 0.1, "3"), SettingsError),
        (lambda: QuarterCar("params"), ParameterError),
        (lambda: Sine("0.01", 3.0), SettingsError),
    ],
)
def test_wrong_types_raise_regensus_errors(call, error):
    with pytest.raises(error) as e:
        call()
    assert "\n" not in str(e.value) and str(e.value)  # one line
