"""Random-road statistics (theory §2, §4) vs a Lyapunov solution and a long time-domain run."""

from __future__ import annotations

import functools

import numpy as np
import pytest
import scipy.linalg

from conftest import LI2019_CAR, complex_solve, hand_matrices
from regensus.analysis.random_road import random_road_statistics
from regensus.errors import SettingsError
from regensus.mechanics.quarter_car import QuarterCar
from regensus.mechanics.time_domain import simulate
from regensus.parameters.presets import parameters
from regensus.roads import ISO_BAND, ISO8608Road
from regensus.roads.iso8608 import synthesis_length

G0 = {"A": 16e-6, "B": 64e-6, "C": 256e-6}  # theory §2, m³
N0 = 0.1  # cycles/m


def _lyapunov_stats(m_s, m_u, k_s, k_t, c, c_t, cls, u):
    """Stationary covariances of the b = 0 quarter car driven by white road velocity.

    Derivation (by hand): with r = z − x_g·[1, 1] (relative displacements) and absolute
    velocities v, K·[1,1] = [0, k_t] and C·[1,1] = [0, c_t] give
        ṙ = v − v_g [1, 1],   M v̇ = −K r − C v + [0, c_t] v_g,
    so the only input is the road velocity v_g. From G_d(n) = G0 (n/n0)^−2 and f = n u,
    G_d(f) = G0 n0² u / f², so the one-sided road-velocity PSD (2πf)² G_d(f) = (2π n0)² G0 u
    is flat: v_g is white with two-sided intensity W = (2π n0)² G0 u / 2 (E[v(t)v(t+τ)] = W δ(τ)).
    Then F P + P Fᵀ + G W Gᵀ = 0 (scipy.linalg.solve_continuous_lyapunov).
    """
    M, C, K = hand_matrices(m_s, m_u, k_s, k_t, c, 0.0, c_t)
    Mi = np.linalg.inv(M)
    F = np.zeros((4, 4))  # y = [r_s, r_u, v_s, v_u]
    F[:2, 2:] = np.eye(2)
    F[2:, :2] = -Mi @ K
    F[2:, 2:] = -Mi @ C
    G = np.r_[-1.0, -1.0, Mi @ np.array([0.0, c_t])]
    W = (2 * np.pi * N0) ** 2 * G0[cls] * u / 2
    P = scipy.linalg.solve_continuous_lyapunov(F, -W * np.outer(G, G))
    ba = F[2]  # v̇_s = F[2]·y + G[2] v_g with G[2] = 0 for b = 0 (no white feedthrough)
    assert G[2] == 0.0
    out = {
        "body_acceleration": ba @ P @ ba,
        "tire_deflection": P[1, 1],  # x_g − x_u = −r_u
        "suspension_stroke": P[0, 0] + P[1, 1] - 2 * P[0, 1],  # x_u − x_s = r_u − r_s
        "rel_velocity": P[2, 2] + P[3, 3] - 2 * P[2, 3],  # ⟨(v_u − v_s)²⟩
    }
    return out


def _band_tail(h, cls, u, f2):
    """Upper-tail estimate ∫_{f2}^∞ |H|² G_d df ≈ |H(f2)|² G_d(f2) f2 (integrand ∝ f^−2 beyond the modes).

    |H| from the numpy complex solve (conftest), for each output."""
    zs, zu = complex_solve(**h, f_hz=f2)
    w = 2 * np.pi * f2
    G = G0[cls] * N0**2 * u / f2**2
    H2 = {
        "body_acceleration": abs(w**2 * zs) ** 2,
        "tire_deflection": abs(1 - zu) ** 2,
        "suspension_stroke": abs(zu - zs) ** 2,
        "rel_velocity": abs(w * (zu - zs)) ** 2,
    }
    return {k: v * G * f2 for k, v in H2.items()}


@pytest.mark.parametrize("over", [{}, {"c_s": 1000.0, "c_e": 500.0, "c_t": 300.0}])
def test_vs_lyapunov_over_a_very_wide_band(over):
    cls, u = "B", 20.0
    p = parameters("li2019_car_passive", over)  # b = 0, constant c_t
    c, ct = p.c_s + p.em_damping, float(p.c_t)
    band = (1e-6, 1e5)  # cycles/m -> 2e-5 … 2e6 Hz, far outside both modes (1.2 and 12 Hz)
    st = random_road_statistics(p, cls, u, band=band, n_points=40001)
    h = dict(m_s=317.5, m_u=32.5, k_s=22000.0, k_t=192000.0, c=c, b=0.0, c_t=ct)
    lyap = _lyapunov_stats(317.5, 32.5, 22000.0, 192000.0, c, ct, cls, u)
    tail = _band_tail(h, cls, u, band[1] * u)
    got = {
        "body_acceleration": st.body_acceleration_rms**2,
        "tire_deflection": st.tire_deflection_rms**2,
        "suspension_stroke": st.suspension_stroke_rms**2,
        "rel_velocity": (st.power_damper_w + st.power_motor_w) / c,
    }
    err = {}
    for k, var in lyap.items():
        # The band (2e-5 … 2e6 Hz) misses the upper tail ∫_{f2}^∞, estimated in _band_tail to leading
        # order (integrand ∝ f^−2 beyond the modes; the lower tail ∫_0^{f1} ∝ f1³ is < 1e-20
        # relative). Expected: got = var − tail. Tolerance: 1 % of the tail (its next-order term,
        # O((f_mode/f2)²) and O(c/(m ω)) ≈ 1e-5 of it) plus 1e-9 of var for Simpson on 3600 points
        # per decade and the Lyapunov solve.
        assert tail[k] / var < 1e-5  # the band really is wide: the test is sharp
        err[k] = got[k] / var - 1
        assert got[k] == pytest.approx(var - tail[k], rel=0, abs=0.01 * tail[k] + 1e-9 * var), (k, err[k])
    # powers: ⟨P⟩ = c_i ⟨(v_u − v_s)²⟩ per element (theory §4, §3.4), same tolerance as rel_velocity
    v_ref = lyap["rel_velocity"] - tail["rel_velocity"]
    tol = 0.01 * tail["rel_velocity"] + 1e-9 * lyap["rel_velocity"]
    assert st.power_motor_w == pytest.approx(p.em_damping * v_ref, rel=0, abs=p.em_damping * tol)
    assert st.power_damper_w == pytest.approx(p.c_s * v_ref, rel=0, abs=p.c_s * tol)
    if ct == 0.0:  # dynamic tire load = k_t·DTD exactly when c_t = 0 (variance k_t² σ²_DTD)
        v_ref = lyap["tire_deflection"] - tail["tire_deflection"]
        tol = 0.01 * tail["tire_deflection"] + 1e-9 * lyap["tire_deflection"]
        assert st.tire_load_rms**2 == pytest.approx(192000.0**2 * v_ref, rel=0, abs=192000.0**2 * tol)


def test_variance_scales_with_class_and_road_variance():
    p = parameters("li2019_car")
    a, c = random_road_statistics(p, "A", 15.0), random_road_statistics(p, "C", 15.0)
    # theory §2: G_d(n0) of class C is 16× class A, so every RMS is 4× and every power 16×; rtol 1e-12
    assert c.body_acceleration_rms == pytest.approx(4 * a.body_acceleration_rms, rel=1e-12)
    assert c.power_motor_w == pytest.approx(16 * a.power_motor_w, rel=1e-12)
    # band in Hz is the ISO band × speed
    assert c.band_hz == pytest.approx((ISO_BAND[0] * 15.0, ISO_BAND[1] * 15.0), rel=1e-12)


@pytest.fixture(scope="module")
def long_run():
    model = QuarterCar.from_preset("li2019_car")
    road = ISO8608Road("C", 20.0, seed=3)
    res = simulate(model, road, 600.0, 500.0)
    st = random_road_statistics(model.params, "C", 20.0)
    return model, res, st


@functools.cache
def _line_weights(fs, T, u):
    """FFT lines f_k = k/T inside the ISO band and |H_y(f_k)|² f_k^−2 (∝ the variance per line) for each
    output, |H| from the numpy complex solve (conftest)."""
    fk = np.arange(1, int(fs * T) // 2) / T
    fk = fk[(fk >= ISO_BAND[0] * u) & (fk <= ISO_BAND[1] * u)]
    Z = np.array([complex_solve(**LI2019_CAR, f_hz=f) for f in fk])
    w = 2 * np.pi * fk
    H = {
        "body_acceleration": w**2 * Z[:, 0],
        "tire_deflection": 1 - Z[:, 1],
        "suspension_stroke": Z[:, 1] - Z[:, 0],
        "rel_velocity": w * (Z[:, 1] - Z[:, 0]),
    }
    return fk, {k: np.abs(v) ** 2 * fk**-2 for k, v in H.items()}


def test_long_time_domain_run_rms_matches_spectral_statistics(long_run):
    model, res, st = long_run
    # Oracle: a 600 s, 500 Hz seeded simulation on the synthesised ISO 8608 class C road at 20 m/s.
    # Statistical tolerance: an output's variance is a sum over the 1/600 Hz FFT lines of
    # w_k ∝ |H(f_k)|² G_d(f_k). If each line's power were random (exponentially distributed, i.e.
    # Rayleigh amplitudes) the relative standard deviation of the variance would be
    # s = √(Σ w_k²)/Σ w_k, computed here from the numpy complex solve (≈ 1.3 % BA, 1.0 % DTD,
    # 2.8 % SWS); the RMS then scatters by s/2, and the tolerance is 3σ = 1.5 s, floored at 1 %.
    # (This synthesis uses deterministic amplitudes, so the real scatter is smaller; what remains
    # is the band-edge discretisation, the FOH road and the ≈ 1 s start-up transient: ~0.1 %.)
    fk, wk = _line_weights(500.0, 600.0, 20.0)
    tire_ratio = st.tire_load_rms / st.tire_deflection_rms  # = k_t for c_t = 0
    assert tire_ratio == pytest.approx(192000.0, rel=1e-12)
    for name, ref, wname in (
        ("body_acceleration", st.body_acceleration_rms, "body_acceleration"),
        ("tire_deflection", st.tire_deflection_rms, "tire_deflection"),
        ("suspension_stroke", st.suspension_stroke_rms, "suspension_stroke"),
        ("tire_load", st.tire_load_rms, "tire_deflection"),
    ):
        s = np.sqrt(np.sum(wk[wname] ** 2)) / np.sum(wk[wname])
        tol = max(1.5 * s, 0.01)
        assert tol < 0.05  # "a few %"
        assert res.rms(name) == pytest.approx(ref, rel=tol), (name, res.rms(name) / ref - 1, tol)


def test_long_run_road_variance(long_run):
    model, res, st = long_run
    # the synthesised road (input of the comparison above) is the first N samples of a record periodic over
    # M dt, M = synthesis_length(N) (the FFT's fast length): by discrete Parseval the period's variance is
    # Σ_k G_d(f_k) Δf over the in-band lines (closed-form PSD of theory §2, G_d(f) = G0 n0² u / f²); rtol 1e-9
    N, dt = res.road_m.size, 1 / 500.0
    M = synthesis_length(N)
    period = ISO8608Road("C", 20.0, seed=3).sample(np.arange(M) * dt)
    np.testing.assert_array_equal(period[:N], res.road_m)  # exact: the run's road is the period's start
    f = np.arange(1, M // 2 + 1) / (M * dt)
    f = f[(f >= ISO_BAND[0] * 20.0) & (f <= ISO_BAND[1] * 20.0)]
    assert np.var(period) == pytest.approx(np.sum(256e-6 * N0**2 * 20.0 / f**2) / (M * dt), rel=1e-9)
    # the N-sample record's variance differs from the period's by the missing M − N samples only; rtol 3 %
    assert np.var(res.road_m) == pytest.approx(np.var(period), rel=0.03)
    # and vs the continuous-band variance ∫ G_d(n) dn = G0 n0² (1/n1 − 1/n2): the line sum starts
    # half a line above n1·u, a relative bias ≈ (Δf/2)/(n1 u) = 0.38 %; rtol 1 %
    var_road = 256e-6 * N0**2 * (1 / ISO_BAND[0] - 1 / ISO_BAND[1])
    assert np.var(res.road_m) == pytest.approx(var_road, rel=0.01)


def test_long_run_motor_power_matches_ledger_mean(long_run):
    model, res, st = long_run
    # mean power into c_e: the exact time-domain ledger ∫ c_e (ẋ_u − ẋ_s)² dt / T vs the spectral
    # c_e ∫ ω²|H_SWS|² G_d df. The power is a variance (of the relative velocity): tolerance 3σ = 3 s
    # with s = √(Σ w_k²)/Σ w_k for the relative-velocity weights (≈ 1.1 %), floored at 1 %.
    fk, wk = _line_weights(500.0, 600.0, 20.0)
    s = np.sqrt(np.sum(wk["rel_velocity"] ** 2)) / np.sum(wk["rel_velocity"])
    tol = max(3 * s, 0.01)
    assert res.mean_power_motor_w > 0
    assert res.mean_power_motor_w == pytest.approx(st.power_motor_w, rel=tol)
    # and the ledger itself closes (theory §3.4)
    assert res.energy.relative_residual < 1e-9


@pytest.mark.parametrize(
    "kw",
    [
        dict(speed_m_s=0.0),
        dict(speed_m_s=np.nan),
        dict(band=(1.0, 0.5)),
        dict(band=(0.0, 1.0)),
        dict(n_points=11),
        dict(road_class="Z"),
    ],
)
def test_bad_settings(kw):
    args = {**dict(road_class="C", speed_m_s=10.0), **kw}
    with pytest.raises(SettingsError):
        random_road_statistics(parameters("li2019_car"), **args)
