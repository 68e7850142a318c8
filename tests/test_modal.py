"""Modal analysis with the inerter (theory §1.3) vs scipy.linalg.eigh and python-control damp."""

from __future__ import annotations

import control
import numpy as np
import pytest
import scipy.linalg

from conftest import LI2019_CAR, WANG, hand_matrices, hand_state_space
from regensus.analysis.modal import modal_analysis, natural_frequencies, natural_frequencies_vs_inertance
from regensus.errors import SettingsError
from regensus.mechanics.quarter_car import QuarterCar

B_RANGE = np.linspace(0.0, 40.0, 81)


def _eigh_hz(m_s, m_u, k_s, k_t, b):
    M, _, K = hand_matrices(m_s, m_u, k_s, k_t, 0.0, b, 0.0)
    return np.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True)) / (2 * np.pi)


@pytest.mark.parametrize(
    "car",
    [
        (317.5, 32.5, 22000.0, 192000.0),  # li2019_car (theory §6)
        (77.0, 7.5, 5357.0, 36636.0),  # li2019_rig
        (250.0, 45.0, 16000.0, 160000.0),  # wang_hybrid
        (1000.0, 1.0, 1e5, 1e8),  # stiff tire, light wheel: wide mode separation
    ],
)
def test_natural_frequencies_vs_generalized_eigh(car):
    fn = natural_frequencies(*car, b=B_RANGE)
    assert fn.shape == (B_RANGE.size, 2)
    ref = np.array([_eigh_hz(*car, b) for b in B_RANGE])
    # oracle: scipy.linalg.eigh(K, M) with hand-built M, K (theory §1.3); rtol 1e-12
    # (closed-form quadratic with the cancellation-free small root vs LAPACK)
    np.testing.assert_allclose(fn, ref, rtol=1e-12)


def test_both_modes_decrease_with_b_wheel_hop_most(li_car):
    sweep = natural_frequencies_vs_inertance(li_car, B_RANGE)
    ref = np.array([_eigh_hz(317.5, 32.5, 22000.0, 192000.0, b) for b in B_RANGE])  # eigh oracle
    np.testing.assert_allclose(sweep.natural_frequencies_hz, ref, rtol=1e-12)
    # theory §1.3: the inerter lowers both modes (strictly, on the oracle and on the package) …
    assert np.all(np.diff(ref, axis=0) < 0)
    assert np.all(np.diff(sweep.natural_frequencies_hz, axis=0) < 0)
    # … the wheel-hop mode most in relative terms, at every b > 0
    rel = sweep.natural_frequencies_hz / sweep.natural_frequencies_hz[0]
    assert np.all(1 - rel[1:, 1] > 1 - rel[1:, 0])


def test_default_sweep_and_bad_inertance(li_car):
    s = natural_frequencies_vs_inertance(li_car)
    assert s.inertance_kg[0] == 0.0 and s.inertance_kg[-1] == pytest.approx(20.0)
    for bad in ([-1.0, 2.0], [np.nan], [[1.0]]):
        with pytest.raises(SettingsError):
            natural_frequencies_vs_inertance(li_car, bad)


def test_mode_shapes_satisfy_eigenproblem(li_car):
    r = modal_analysis(li_car)
    M, _, K = hand_matrices(**LI2019_CAR)
    for i in range(2):
        phi = r.mode_shapes[i]  # one mode per row, columns [x_s, x_u]
        lam = (2 * np.pi * r.natural_frequencies_hz[i]) ** 2
        # oracle: (K − λM) φ = 0, residual relative to ‖K φ‖; tolerance 1e-10
        assert np.linalg.norm((K - lam * M) @ phi) < 1e-10 * np.linalg.norm(K @ phi)
        assert np.max(np.abs(phi)) == pytest.approx(1.0, rel=1e-15)
    # body mode dominated by x_s, wheel-hop by x_u (physics of a 10:1 mass ratio)
    assert abs(r.mode_shapes[0, 0]) == 1.0 and abs(r.mode_shapes[1, 1]) == 1.0
    # M-orthogonality (eigh property): φ1ᵀ M φ2 = 0 to rounding
    p1, p2 = r.mode_shapes
    assert abs(p1 @ M @ p2) < 1e-12 * np.sqrt((p1 @ M @ p1) * (p2 @ M @ p2))


@pytest.mark.parametrize("over", [{}, {"c_t": 500.0}, {"b": 0.0, "c_e": 3000.0}])
def test_damped_modes_vs_python_control_damp(over):
    model = QuarterCar.from_preset("li2019_car", **over)
    r = modal_analysis(model)
    wn, zeta, poles = control.damp(model.to_control(), doprint=False)  # python-control oracle
    order = np.argsort(wn)[::2]  # one pole of each conjugate pair, ascending |λ|
    # damped frequency |Im λ|/2π = wn √(1−ζ²)/2π, ratio ζ = −Re λ/|λ|; rtol 1e-10
    np.testing.assert_allclose(
        r.damped_frequencies_hz, wn[order] * np.sqrt(1 - zeta[order] ** 2) / (2 * np.pi), rtol=1e-10
    )
    np.testing.assert_allclose(r.damping_ratios, zeta[order], rtol=1e-10)


def test_damped_modes_with_tire_law_use_each_modes_frequency(wang_car):
    r = modal_analysis(wang_car)
    for i, fn in enumerate(r.natural_frequencies_hz):
        ct = WANG["alpha"] * fn ** WANG["beta"]  # theory §1.2 law at the mode's own frequency
        A, _ = hand_state_space(WANG["m_s"], WANG["m_u"], WANG["k_s"], WANG["k_t"], WANG["c_s"] + WANG["c_e"], 0.0, ct)
        ev = np.linalg.eigvals(A)  # numpy oracle on the hand-built matrix
        ev = ev[np.argsort(np.abs(ev))][2 * i]
        # rtol 1e-10 (same eigenproblem, different matrix assembly)
        assert r.damped_frequencies_hz[i] == pytest.approx(abs(ev.imag) / (2 * np.pi), rel=1e-10)
        assert r.damping_ratios[i] == pytest.approx(-ev.real / abs(ev), rel=1e-10)


def test_closed_form_mode_shapes_match_scipy_eigh():
    # oracle: scipy.linalg.eigh(K, M) (LAPACK's generalised symmetric solver), each column scaled so that its
    # largest entry is +1; 200 random designs over 4 decades of masses, stiffnesses and inertance.
    # Tolerance 1e-9 absolute on entries of size <= 1: the null vector of the rank-1 K − λM is conditioned by the
    # gap between the modes; for these designs both solvers agree to ~1e-15 (measured 3e-17 on the presets).
    import scipy.linalg

    from regensus.analysis.modal import mode_shapes_2dof

    rng = np.random.default_rng(7)
    for _ in range(200):
        m_s, m_u = 10 ** rng.uniform(1.5, 3.0), 10 ** rng.uniform(0.5, 2.0)
        k_s, k_t, b = (
            10 ** rng.uniform(3.5, 5.5),
            10 ** rng.uniform(4.5, 6.5),
            rng.choice([0.0, 10 ** rng.uniform(-1, 2)]),
        )
        model = QuarterCar.from_preset("li2019_car", m_s=m_s, m_u=m_u, k_s=k_s, k_t=k_t, b=b)
        K, M = model.stiffness_matrix(), model.mass_matrix()
        lam, vec = scipy.linalg.eigh(K, M)
        ref = (vec / vec[np.argmax(np.abs(vec), axis=0), [0, 1]]).T
        got = mode_shapes_2dof(K, M, lam)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-9)
        r = modal_analysis(model)
        np.testing.assert_allclose(r.mode_shapes, ref, rtol=0, atol=1e-9)
