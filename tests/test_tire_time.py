"""Time stepping with the tire damping network (regensus.mechanics.tire_time, theory §10.7)."""

import numpy as np
import pytest
import scipy.signal

from regensus.errors import SettingsError
from regensus.mechanics.quarter_car import OUTPUTS, QuarterCar
from regensus.mechanics.tire_law import augment, fit_for_model
from regensus.mechanics.tire_time import simulate_tire_network
from regensus.roads.deterministic import Sine
from regensus.roads.iso8608 import ISO8608Road


@pytest.fixture(scope="module")
def car():
    return QuarterCar.from_preset("wang_hybrid")  # c_t = "law" (study B)


def test_states_equal_lsim_of_the_augmented_car(car):
    """Oracle: scipy.signal.lsim (its own FOH discretisation) of the same augmented car on the same road
    samples. lsim interpolates every input linearly, so the road's rate input is moved into the state,
    ``x̃ = x − B_v x_g``: ``dx̃/dt = A x̃ + (A B_v + B_g) x_g``, driven by ``x_g`` alone, is then exactly the
    first-order hold of both. Tolerance 1e-9 of the peak (both exact; they differ in rounding only)."""
    r = simulate_tire_network(car, ISO8608Road("C", 20.0, seed=3), 4.0)
    aug = augment(car, r.fit)
    n = aug.A.shape[0]
    Bg, Bv = aug.B[:, :1], aug.B[:, 1]
    x0 = np.zeros(n)
    x0[[0, 2]] = r.road_m[0]
    _, _, xt = scipy.signal.lsim(
        (aug.A, aug.A @ Bv[:, None] + Bg, np.eye(n), np.zeros((n, 1))),
        r.road_m,
        r.time_s,
        X0=x0 - Bv * r.road_m[0],
        interp=True,
    )
    x = xt + np.outer(r.road_m, Bv)
    X = np.hstack([r.states, r.branch_states])
    for j in range(n):
        assert np.max(np.abs(X[:, j] - x[:, j])) <= 1e-9 * np.max(np.abs(x[:, j]))  # lsim, 1e-9 of the peak
    slope = np.append(np.diff(r.road_m), r.road_m[-1] - r.road_m[-2]) / (r.time_s[1] - r.time_s[0])
    y = x @ aug.C.T + np.outer(r.road_m, aug.D[:, 0]) + np.outer(slope, aug.D[:, 1])
    for j in range(len(OUTPUTS)):
        assert np.max(np.abs(r.outputs[:, j] - y[:, j])) <= 1e-9 * np.max(np.abs(y[:, j]))


def test_sine_steady_state_equals_the_networks_frequency_response(car):
    """Oracle: the augmented car's frequency response (complex gains solved in the frequency domain,
    AugmentedQuarterCar.frequency_response) at a sine in the band; after 30 s the transients have decayed
    (slowest mode ~1 s), so the last 2 s' tire-load amplitude matches |H(f)| A within 1e-4 (the hold's
    sinc² error at 400 samples per period is 1e-5)."""
    f, A = 5.0, 0.005
    r = simulate_tire_network(car, Sine(A, f), 32.0, sample_rate_hz=2000.0)
    aug = augment(car, r.fit)
    H = aug.frequency_response(f)[0]
    tail = r.time_s >= 30.0
    t = r.time_s[tail]
    for j in (list(OUTPUTS).index("tire_load"), list(OUTPUTS).index("suspension_stroke")):
        y = r.outputs[tail, j]
        basis = np.stack([np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t), np.ones_like(t)], axis=1)
        coef, *_ = np.linalg.lstsq(basis, y, rcond=None)
        assert abs(np.hypot(coef[0], coef[1]) - abs(H[j]) * A) <= 1e-4 * abs(H[j]) * A


def test_energy_ledger_closes(car):
    """Oracle: conservation of energy (road work = stored change + damper, motor and network dissipation);
    bound 1e-10 relative (measured ~4e-14 on 60 s of class C)."""
    r = simulate_tire_network(car, ISO8608Road("C", 20.0, seed=1), 20.0)
    assert r.energy.relative_residual <= 1e-10
    assert r.energy.dissipated_tire_j > 0.0 and r.fit.max_relative_error <= 0.02
    assert r.branch_states.shape == (r.time_s.size, r.fit.n_branches)


def test_refuses_a_constant_tire_damping():
    car = QuarterCar.from_preset("li2019_car")
    with pytest.raises(SettingsError, match="c_t is a constant"):
        simulate_tire_network(car, Sine(0.01, 2.0), 1.0)


def test_fit_is_the_one_of_the_model(car):
    """The run's network is fit_for_model's over the same band: same branches, same error."""
    r = simulate_tire_network(car, Sine(0.005, 3.0), 0.5, band_hz=(0.5, 30.0))
    assert r.fit == fit_for_model(car, (0.5, 30.0))


def test_cli_tire_damping_network():
    """``simulate --tire-damping network``: the API's run (same numbers) and the fit in the JSON; the other forms and
    the combinations that make no sense are refused in one line."""
    from cli_helpers import run_error, run_json

    out = run_json(
        "simulate",
        "--preset",
        "wang_hybrid",
        "--road",
        "sine:3:0.005",
        "-t",
        "2",
        "--tire-damping",
        "network",
        "--json",
    )
    car = QuarterCar.from_preset("wang_hybrid")
    r = simulate_tire_network(car, Sine(0.005, 3.0), 2.0)
    assert out["power_motor_mean_w"] == r.mean_power_motor_w  # the same run
    assert out["tire_network"]["n_branches"] == r.fit.n_branches and out["tire_network"]["band_hz"] == [0.5, 30.0]
    out = run_json(
        "simulate",
        "--preset",
        "wang_hybrid",
        "--road",
        "sine:3:0.005",
        "-t",
        "1",
        "--tire-damping",
        "network:1:20",
        "--json",
    )
    assert out["tire_network"]["band_hz"] == [1.0, 20.0]
    for args, match in (
        (("--tire-damping", "spline"), "frozen or network"),
        (("--tire-damping", "network:1"), "frozen or network"),
        (("--tire-damping", "network:a:b"), "two numbers"),
        (("--tire-damping", "network", "--tire-damping-frequency", "3"), "drop it"),
        (("--tire-damping", "network", "--set", "F_c=10"), "linear car only"),
    ):
        assert match in run_error("simulate", "--preset", "wang_hybrid", "-t", "1", *args)
    assert "constant" in run_error("simulate", "--preset", "li2019_car", "-t", "1", "--tire-damping", "network")
