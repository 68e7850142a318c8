"""The one random-road spectral engine (theory §2, §9.2): a body on 1, 2 or 4 corners, against independent oracles.

* one corner: the Lyapunov solution of the quarter car on white road velocity (the oracle of test_random_road);
* two and four corners: a brute-force integration written here with numpy, ``∫ diag(H S_u Hᴴ) df`` with ``H`` from
  the vehicle's own state space (``Vehicle.state_space``, dense ``np.linalg.solve`` per frequency) and the corners'
  cross-spectral matrix built entry by entry from the ISO 8608 PSD and the track coherence, trapezoid on 60 001
  log-spaced frequencies;
* coherence limits: identical tracks give the half car (the full car's left and right in phase), independent tracks
  give the half car exactly half its identical-track variances;
* the full car's fast time path (modal recursion, states and outputs formed) against ``scipy.signal.lsim``.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import scipy.signal

from regensus.analysis.comfort import weighting_magnitude
from regensus.analysis.random_road import random_road_statistics
from regensus.analysis.spectral_engine import LAYOUTS, moments, road_columns
from regensus.analysis.vehicle import vehicle_random_road_statistics
from regensus.analysis.vehicle_spectral import vehicle_spectral_statistics
from regensus.analysis.vehicle_spectral_kernel import PER_CORNER, STROKE_RATE
from regensus.mechanics.vehicle import Vehicle
from regensus.parameters.presets import parameters
from regensus.roads import ISO_BAND, iso8608_psd_temporal
from regensus.roads.two_track import TwoTrackISORoad, track_coherence
from test_random_road import _band_tail, _lyapunov_stats


@pytest.fixture(scope="module")
def sedan():
    return Vehicle.from_preset("generic_sedan_emd")


# ---------------------------------------------------------------- one corner: the quarter car
@pytest.mark.parametrize("over", [{}, {"c_s": 1500.0, "c_e": 200.0, "c_t": 150.0}])
def test_quarter_car_is_the_one_corner_engine_against_lyapunov(over):
    cls, u = "B", 20.0
    p = parameters("li2019_car_passive", over)  # b = 0, constant c_t
    c, ct = p.c_s + p.em_damping, float(p.c_t)
    band = (1e-6, 1e5)  # 2e-5 … 2e6 Hz: far outside both modes
    st = random_road_statistics(p, cls, u, band=band, n_points=40001)
    lyap = _lyapunov_stats(317.5, 32.5, 22000.0, 192000.0, c, ct, cls, u)
    tail = _band_tail(dict(m_s=317.5, m_u=32.5, k_s=22000.0, k_t=192000.0, c=c, b=0.0, c_t=ct), cls, u, band[1] * u)
    got = {
        "body_acceleration": st.body_acceleration_rms**2,
        "tire_deflection": st.tire_deflection_rms**2,
        "suspension_stroke": st.suspension_stroke_rms**2,
        "rel_velocity": (st.power_damper_w + st.power_motor_w) / c,
    }
    for k, var in lyap.items():
        # tolerance as test_random_road: 1 % of the missed upper tail (its next order) + 1e-9 of the variance
        # (Simpson on 3600 points per decade, the Lyapunov solve)
        assert got[k] == pytest.approx(var - tail[k], rel=0, abs=0.01 * tail[k] + 1e-9 * var), k


def test_quarter_car_layout_road_is_the_iso_psd():
    # one corner: one column √G_d, sign 1 (S_u = G_d exactly; rounding 1e-15)
    f = np.geomspace(0.1, 50.0, 11)
    G = iso8608_psd_temporal(f, "C", 20.0)
    R, sgn = road_columns(f, G, 20.0, "isotropic", "quarter", 1.5, 1.5)
    assert R.shape == (1, 11, 1, 1) and np.all(sgn == 1.0)
    np.testing.assert_allclose(R[0, :, 0, 0] ** 2, G, rtol=1e-14)
    assert LAYOUTS == ("quarter", "half", "full")


# ---------------------------------------------------------------- two and four corners: brute force
def _cross_spectra(v: Vehicle, f, cls, u, tracks):
    """S_u (n_f, n_c, n_c) entry by entry (theory §9.2): G_d γ_ij e^{−jω(τ_i − τ_j)}; γ = 1 on one track, the
    coherence at the mean track width across, (1 + γ)/2 for the half car's axle means; τ the wheelbase delay."""
    p = v.params
    G = iso8608_psd_temporal(f, cls, u)
    n = f / u
    corners = v.corners
    tau = {c: (0.0 if c[0] == "f" else p.wheelbase / u) for c in corners}
    S = np.empty((f.size, len(corners), len(corners)), complex)
    for i, a in enumerate(corners):
        for j, b in enumerate(corners):
            w = 0.5 * ((p.w_f if a[0] == "f" else p.w_r) + (p.w_f if b[0] == "f" else p.w_r))
            if v.model == "half":
                g = 0.5 * (1.0 + track_coherence(n, w, tracks))
            elif a[1] == b[1]:
                g = np.ones_like(n)
            else:
                g = track_coherence(n, w, tracks)
            S[:, i, j] = G * g * np.exp(-2j * np.pi * f * (tau[a] - tau[b]))
    return S


def _brute_force(v: Vehicle, cls, u, tracks, seat=(0.0, 0.0), n=60001):
    """Variances of every output and of the Wk-weighted seat by the trapezoid rule in f on a dense log grid."""
    A, B, C, D = v.state_space()
    m = len(v.corners)
    f = np.geomspace(ISO_BAND[0] * u, ISO_BAND[1] * u, n)
    w = 2j * np.pi * f
    Bw = B[:, :m][None] + w[:, None, None] * B[:, m:][None]  # displacement and velocity of each corner's road
    Dw = D[:, :m][None] + w[:, None, None] * D[:, m:][None]
    X = np.linalg.solve(w[:, None, None] * np.eye(A.shape[0])[None] - A[None], Bw)
    H = C[None] @ X + Dw  # (n_f, n_y, n_c)
    S = _cross_spectra(v, f, cls, u, tracks)
    psd = np.einsum("fyj,fjk,fyk->fy", H, S, H.conj()).real
    names = list(v.outputs)
    row = H[:, names.index("heave_acceleration")] + seat[0] * H[:, names.index("pitch_acceleration")]
    if v.model == "full":
        row = row + seat[1] * H[:, names.index("roll_acceleration")]
    seat_psd = np.einsum("fj,fjk,fk->f", row, S, row.conj()).real * weighting_magnitude(f, "Wk") ** 2
    var = dict(zip(names, np.trapezoid(psd, f, axis=0), strict=True))
    return var, float(np.trapezoid(seat_psd, f))


@pytest.mark.parametrize(
    "model,tracks,cls,u,seat",
    [
        ("full", "isotropic", "C", 20.0, (0.4, 0.3)),
        ("full", "independent", "B", 30.0, (-0.5, -0.2)),
        ("full", "identical", "D", 10.0, (0.0, 0.0)),
        ("half", "isotropic", "C", 20.0, (0.6, 0.0)),
        ("half", "independent", "A", 15.0, (0.0, 0.0)),
    ],
)
def test_two_and_four_corners_against_brute_force(sedan, model, tracks, cls, u, seat):
    v = Vehicle(sedan.params, model)
    st = vehicle_random_road_statistics(v, cls, u, tracks, seat_position_m=seat)
    var, seat_var = _brute_force(v, cls, u, tracks, seat)
    for name, ref in var.items():
        if name == "roll_acceleration" and tracks == "identical":
            # no roll excitation: exactly zero in the engine; the brute force's is its rounding, relative to the
            # heave's (1e-12: float64 sums over 60 001 points; measured 1e-19 absolute, CPU-dependent)
            assert st.rms[name] == 0.0 and ref < 1e-12 * var["heave_acceleration"]
            continue
        # tolerance 2e-8: the trapezoid on 60 001 log points (spacing 9e-5 in ln f against modal damping ratios
        # >= 0.1, its error O(h²)) against the engine's Simpson on 4001 points; measured 1.6e-9 (class C, 20 m/s)
        assert st.rms[name] ** 2 == pytest.approx(ref, rel=2e-8), name
    assert st.body_acceleration_wk_rms**2 == pytest.approx(seat_var, rel=2e-8)
    # the mean power into c_e of each corner: c_e ⟨ṡ²⟩ from the brute-force stroke-rate variance (same tolerance)
    r = v.corner_rates()
    for i, c in enumerate(v.corners):
        assert st.corners[c]["power_motor_w"] == pytest.approx(r["c_e"][i] * var[f"stroke_velocity_{c}"], rel=2e-8)


def test_sweep_engine_is_the_single_design_engine(sedan):
    # the sweeps' grid at 4001 points is the single call's grid: the same integrals to rounding (1e-12)
    st = vehicle_random_road_statistics(sedan, "C", 20.0, "isotropic", seat_position_m=(0.3, 0.2))
    d = vehicle_spectral_statistics({}, sedan, "C", 20.0, n_points=4001, seat_position_m=(0.3, 0.2))
    top = st.to_dict()
    for k in ("body_acceleration_rms", "power_motor_w", "tire_load_rms", "body_acceleration_wk_rms"):
        assert d[k][0] == pytest.approx(top[k], rel=1e-12), k


# ---------------------------------------------------------------- coherence limits
def test_identical_tracks_are_the_half_car(sedan):
    # identical tracks: left and right in phase, no roll; heave, pitch and each axle's sum equal the half car's
    # (whose corners are the axles, twice a corner's rates). Same equations: rounding, 1e-10.
    full = vehicle_random_road_statistics(sedan, "C", 20.0, "identical")
    half = vehicle_random_road_statistics(Vehicle(sedan.params, "half"), "C", 20.0, "identical")
    assert full.rms["heave_acceleration"] == pytest.approx(half.rms["heave_acceleration"], rel=1e-10)
    assert full.rms["pitch_acceleration"] == pytest.approx(half.rms["pitch_acceleration"], rel=1e-10)
    assert full.rms["roll_acceleration"] == 0.0
    for axle in "fr":
        left, right, both = full.corners[axle + "l"], full.corners[axle + "r"], half.corners[axle]
        assert left["power_motor_w"] + right["power_motor_w"] == pytest.approx(both["power_motor_w"], rel=1e-10)
        assert left["suspension_stroke_rms"] == pytest.approx(both["suspension_stroke_rms"], rel=1e-10)
        assert left == pytest.approx(right, rel=1e-12)  # left-right symmetric statistics


def test_independent_tracks_halve_the_half_car(sedan):
    # the half car's axle means: (1 + γ)/2 of each cross-spectrum; γ = 0 is half of γ = 1 at every frequency,
    # so every variance and power is exactly half (rounding, 1e-12)
    half = Vehicle(sedan.params, "half")
    ind = vehicle_random_road_statistics(half, "C", 20.0, "independent")
    ide = vehicle_random_road_statistics(half, "C", 20.0, "identical")
    for k, v in ide.rms.items():
        assert ind.rms[k] ** 2 == pytest.approx(0.5 * v**2, rel=1e-12), k
    assert ind.power_motor_w == pytest.approx(0.5 * ide.power_motor_w, rel=1e-12)


def test_full_car_split_moments_are_the_engine_moments(sedan):
    # the full car's moments are half the sum of the symmetric and antisymmetric systems' per axle: the stroke-rate
    # slot of fl and fr are equal and the total motor power is c_e times their sum (rounding, 1e-12)
    from regensus.analysis.spectral_engine import system_arrays

    _, _, _, r, system = system_arrays(sedan.params, {}, 1, "full", engine=True)
    f = np.geomspace(0.22, 56.6, 2001)
    wts = np.gradient(f)
    G = iso8608_psd_temporal(f, "C", 20.0)
    out = moments(system, f, wts, G, np.ones_like(f), 20.0, "isotropic")
    rate = [out[0, 4 + PER_CORNER * i + STROKE_RATE] for i in range(4)]
    assert rate[0] == pytest.approx(rate[1], rel=1e-12) and rate[2] == pytest.approx(rate[3], rel=1e-12)
    assert all(x > 0 for x in rate) and math.isfinite(sum(rate))


# ---------------------------------------------------------------- the tire law c_t(f) on a vehicle
@pytest.mark.parametrize(
    "law",
    [
        {"c_t_f": "law", "c_t_r": "law"},
        {"c_t_f": "law", "c_t_r": "law", "c_t_alpha_r": 800.0, "c_t_beta_r": -0.5},
        {"c_t_f": "law", "c_t_r": 150.0},
    ],
    ids=["both-axles", "rear-its-own-law", "front-only"],
)
@pytest.mark.parametrize("model", ["full", "half"])
def test_tire_law_on_a_vehicle_splits_into_quarter_cars(law, model):
    # dynamic index 1 (I_y = m_s l_f l_r), no anti-roll bars, identical tracks: every corner is the quarter car of
    # its own parameters (the half car's axle: twice its powers and tire load), whose random-road statistics take
    # the same law c_t(f) (random_road_statistics, the quarter car's tested path). Same integrand on the same
    # grid: rounding, 1e-12 (measured 6e-16).
    from regensus.analysis.random_road import random_road_statistics

    v = Vehicle.from_preset("generic_sedan_emd", model=model, **law)
    p = v.params
    v = v.with_overrides(I_y=p.m_s * p.l_f * p.l_r, k_arb_f=0.0, k_arb_r=0.0)
    car = vehicle_random_road_statistics(v, "C", 20.0, "identical")
    scale = 1.0 if model == "full" else 2.0
    for c in v.corners:
        q = random_road_statistics(v.params.corner(c[0]), "C", 20.0)
        got = car.corners[c]
        for k in ("power_motor_w", "power_tire_w", "tire_load_rms"):
            assert got[k] == pytest.approx(scale * getattr(q, k), rel=1e-12), (c, k)
        for k in ("suspension_stroke_rms", "tire_deflection_rms"):
            assert got[k] == pytest.approx(getattr(q, k), rel=1e-12), (c, k)
    # the law is read: the front tires dissipate what the law gives, not the preset's constant c_t = 0
    assert car.corners[v.corners[0]]["power_tire_w"] > 1.0


def test_tire_law_on_the_full_car_on_coherent_tracks_is_finite_and_between_its_constants(sedan):
    # on isotropic tracks (no quarter-car oracle), c_t(f) falls with frequency between its values at the band's
    # ends: the tire power lies between those of the constant c_t at the band's top and at its bottom (monotone in c_t
    # for these designs: c_t's power rises with c_t here, checked on both constants)
    law = sedan.with_overrides(c_t_f="law", c_t_r="law")
    q = law.params.corner("f")
    lo_c, hi_c = (float(q.tire_damping_at(f)) for f in (56.6, 0.22))
    st = vehicle_random_road_statistics(law, "C", 20.0, "isotropic")
    lo = vehicle_random_road_statistics(sedan.with_overrides(c_t_f=lo_c, c_t_r=lo_c), "C", 20.0, "isotropic")
    hi = vehicle_random_road_statistics(sedan.with_overrides(c_t_f=hi_c, c_t_r=hi_c), "C", 20.0, "isotropic")
    p, p_lo, p_hi = (sum(s.corners[c]["power_tire_w"] for c in sedan.corners) for s in (st, lo, hi))
    assert p_lo < p < p_hi


# ---------------------------------------------------------------- the fast time path against lsim
def test_full_car_fast_time_path_against_lsim(sedan):
    from regensus.mechanics.vehicle_time import corner_roads, simulate_vehicle_samples, static_equilibrium

    fs, T = 1000.0, 4.0
    t = np.arange(int(T * fs) + 1) / fs
    g = corner_roads(sedan, TwoTrackISORoad("C", 20.0, "isotropic", seed=3), t)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = simulate_vehicle_samples(sedan, t, g)
    assert r.method == "modal"
    A, B, C, D = sedan.state_space()
    slope = np.vstack([np.diff(g, axis=0) * fs, (g[-1] - g[-2]) * fs])
    _, y, x = scipy.signal.lsim((A, B, C, D), np.hstack([g, slope]), t, X0=static_equilibrium(sedan, g[0]), interp=True)
    # both are the exact first-order-hold discretisation: rounding only; bound 1e-9 of each signal's peak
    # (measured 3e-13 states, 2e-12 outputs on 600 s in bench/bench_vehicle.py)
    for j in range(x.shape[1]):
        assert np.max(np.abs(r.states[:, j] - x[:, j])) <= 1e-9 * np.max(np.abs(x[:, j]))
    for j in range(y.shape[1]):
        assert np.max(np.abs(r.outputs[:, j] - y[:, j])) <= 1e-9 * max(np.max(np.abs(y[:, j])), 1e-300)
