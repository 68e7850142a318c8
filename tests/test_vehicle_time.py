"""Exact time stepping of the half and full car and the two-track road synthesis, each against an independent
oracle: scipy.signal.lsim (its own FOH discretisation), the quarter car's separately tested simulate_samples
(the half car at dynamic index 1 splits into two quarter cars), the full car on identical tracks (= the half
car), the spectral statistics with cross-spectra (long seeded runs), the ISO 8608 PSD and the coherence model."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.signal

import regensus.mechanics.vehicle_time as vt
from regensus.analysis.vehicle import vehicle_random_road_statistics
from regensus.errors import ParameterError, PlausibilityWarning, ResultCheckError, SettingsError
from regensus.mechanics.quarter_car import QuarterCar
from regensus.mechanics.time_domain import simulate_samples
from regensus.mechanics.vehicle import Vehicle
from regensus.mechanics.vehicle_time import simulate_vehicle, simulate_vehicle_samples, static_equilibrium
from regensus.parameters.suspension import make_parameters
from regensus.roads import ISO8608Road, Sine, iso8608_psd_temporal
from regensus.roads.two_track import TwoTrackISORoad, track_coherence

FS = 1000.0


def quiet(fn, *args, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlausibilityWarning)
        return fn(*args, **kw)


def corner_road(n: int, m: int, seed: int = 0) -> np.ndarray:
    """Independent class-C-like roads under m corners (random phases; any road works for these oracles)."""
    t = np.arange(n) / FS
    return np.column_stack([ISO8608Road("C", 20.0, seed=seed + i).sample(t) for i in range(m)])


def index_one(**extra) -> Vehicle:
    """generic_sedan_emd with dynamic index 1 (I_y = m_s l_f l_r): the half car splits into two quarter cars."""
    v = Vehicle.from_preset("generic_sedan_emd", **extra)
    p = v.params
    return v.with_overrides(I_y=p.m_s * p.l_f * p.l_r)


def axle_quarter_car(v: Vehicle, axle: str) -> QuarterCar:
    """The half car's axle as a quarter car: body mass m_s l_other / L, each rate twice a corner's."""
    p = v.params
    share = (p.l_r if axle == "f" else p.l_f) / p.wheelbase
    r = p.wheel_rates(axle)
    values = {k: 2 * r[k] for k in ("m_u", "k_s", "k_t", "c_s", "c_e", "b", "c_t")}
    return QuarterCar(make_parameters({"m_s": p.m_s * share, **values}))


def rel(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


@pytest.fixture(params=["modal", "modal-summed", "exact-basis"])
def path(request, monkeypatch):
    """Every stepping path: the modal fast path (Σ ξ ξᵀ from the Stein identity, or summed when its gain is too
    high) and the exact-basis one (its fallback)."""
    if request.param == "exact-basis":
        monkeypatch.setattr(vt, "_modal_form", lambda _phi: None)
    if request.param == "modal-summed":
        monkeypatch.setattr(vt, "STEIN_GAIN_LIMIT", 0.0)
    return request.param.removesuffix("-summed")


@pytest.mark.parametrize("arrays", [False, True], ids=["formed-on-access", "arrays-in-the-run"])
def test_full_car_matches_lsim(path, arrays):
    v = Vehicle.from_preset("generic_sedan_emd")  # c_t = 0: lsim's linear interpolation of ẋ_g is then unused
    assert np.all(v.corner_rates()["c_t"] == 0.0)
    t = np.arange(3001) / FS  # two blocks of the kernel (BLOCK_SAMPLES = 2048)
    g = TwoTrackISORoad("C", 20.0, "isotropic", seed=3).sample_corners(t, v.params.wheelbase / 20.0, 1.55)
    r = quiet(simulate_vehicle_samples, v, t, g, arrays=arrays)
    assert r.method == path
    A, B, C, D = v.state_space()
    slope = np.vstack([np.diff(g, axis=0) * FS, (g[-1] - g[-2]) * FS])
    _, y, x = scipy.signal.lsim((A, B, C, D), np.hstack([g, slope]), t, X0=static_equilibrium(v, g[0]), interp=True)
    # oracle: scipy's own FOH discretisation (expm of its augmented matrix); tolerance 1e-9 of each signal's peak
    assert rel(r.states, x) < 1e-9
    for j in range(y.shape[1]):
        assert rel(r.outputs[:, j], y[:, j]) < 1e-9, list(v.outputs)[j]
    # RMS from the run's second moments = RMS of the samples (an exact identity; tolerance 1e-10 relative)
    for name in ("heave_acceleration", "roll_acceleration", "tire_load_rl", "suspension_stroke_fr", "z_u_rr"):
        assert r.rms(name) == pytest.approx(np.sqrt(np.mean(r[name] ** 2)), rel=1e-10)


@pytest.mark.parametrize("model", ["half", "full"])
def test_arrays_in_the_run_are_those_formed_on_access(model):
    """``arrays=True`` forms the states and outputs in the run's one pass; formed on first access, the recursion
    runs again: the same operations, so the same numbers (tolerance 1e-15 of each signal's peak: rounding of
    the same products), the same ledger and summary."""
    v = Vehicle.from_preset("generic_sedan_emd", model=model)
    n = 2 * vt.BLOCK_SAMPLES + 17  # three blocks, the last one short
    t = np.arange(n) / FS
    g = corner_road(n, len(v.corners), seed=5)
    lazy = quiet(simulate_vehicle_samples, v, t, g)
    one = quiet(simulate_vehicle_samples, v, t, g, arrays=True)
    assert lazy.method == one.method == "modal"
    assert one.signals._states is not None and lazy.signals._states is None  # formed in the run, or not yet
    assert rel(one.states, lazy.states) <= 1e-15
    assert rel(one.outputs, lazy.outputs) <= 1e-15
    assert one.ledger.relative_residual == pytest.approx(lazy.ledger.relative_residual, abs=1e-15)
    assert one.summary()["power_motor_mean_w"] == pytest.approx(lazy.summary()["power_motor_mean_w"], rel=1e-14)


@pytest.mark.parametrize("pairs", range(1, 9))
def test_modal_recursion_kernel_is_the_block_recursion(pairs):
    """The compiled recursion (pairs four, two or one at a time, each pair's values in registers) against the
    dense recursion ``ξ_{k+1} = Λ ξ_k + R_k`` written out here (tolerance 1e-13 of the peak: the same
    products, Λ's zeros skipped), for every count of pairs a grouping 4 + 2 + 1 meets."""
    from regensus.mechanics.vehicle_kernel import modal_pairs_block

    rng = np.random.default_rng(pairs)
    n, nr = 2 * pairs, 300
    a, d = rng.uniform(0.9, 0.99, pairs), rng.uniform(0.9, 0.99, pairs)
    b, c = rng.uniform(-0.1, 0.1, pairs), rng.uniform(-0.1, 0.1, pairs)
    L = np.zeros((n, n))
    i = 2 * np.arange(pairs)
    L[i, i], L[i, i + 1], L[i + 1, i], L[i + 1, i + 1] = a, b, c, d
    R = rng.normal(size=(nr, n))
    xi0 = rng.normal(size=n)
    Z = np.zeros((nr, n + 3))  # extra columns: the kernel writes only ξ's
    xi = xi0.copy()
    modal_pairs_block(a, b, c, d, xi, R, nr, Z)
    ref = np.empty((nr + 1, n))
    ref[0] = xi0
    for k in range(nr):
        ref[k + 1] = L @ ref[k] + R[k]
    assert rel(Z[:, :n], ref[:nr]) < 1e-13
    assert rel(xi, ref[nr]) < 1e-13
    assert np.all(Z[:, n:] == 0.0)


def test_ledger_closes_and_mean_power_matches_spectral_statistics():
    v = Vehicle.from_preset("generic_sedan_emd")
    r = quiet(simulate_vehicle, v, TwoTrackISORoad("C", 20.0, "isotropic", seed=5), 200.0)
    led = r.ledger
    # conservation of energy: road work = Δstored + dissipated, exact quadratic forms; measured ~1e-14,
    # bound 1e-11 (the run's own check is 1e-6)
    assert led.relative_residual < 1e-11
    assert led.total_road_work_j > 0 and np.all(led.dissipated_motor_j > 0)
    st = vehicle_random_road_statistics(v, "C", 20.0, "isotropic")
    p_spec = np.array([st.corners[c]["power_motor_w"] for c in v.corners])
    # oracle: spectral integration with the cross-spectra (no sampling noise). Statistical tolerance: over 8
    # seeds of 200 s the per-corner error had std 0.4 % and mean <= 0.16 % (first-order hold, band edges): 2 %
    np.testing.assert_allclose(r.mean_power_w("motor"), p_spec, rtol=0.02)
    assert r.summary()["power_motor_mean_w"] == pytest.approx(st.power_motor_w, rel=0.02)
    # roll and stroke RMS against the same oracle, same statistics (std ~1 %): 4 %
    assert r.rms("roll_acceleration") == pytest.approx(st.rms["roll_acceleration"], rel=0.04)
    assert r.rms("suspension_stroke_fl") == pytest.approx(st.corners["fl"]["suspension_stroke_rms"], rel=0.04)


def test_half_car_at_index_one_is_two_quarter_cars(path):
    v = index_one(c_t_f=150.0, c_t_r=120.0, c_s_f=300.0).half()  # tire and passive damping: every ledger term
    n = 4001
    t = np.arange(n) / FS
    g = corner_road(n, 2, seed=11)
    r = quiet(simulate_vehicle_samples, v, t, g)
    for i, (c, axle) in enumerate((("f", "f"), ("r", "r"))):
        qc = quiet(simulate_samples, axle_quarter_car(v, axle), t, g[:, i])
        # oracle: the quarter car's own exact stepping (kernel.py); tolerance 1e-10 of each signal's peak
        assert rel(r[f"suspension_stroke_{c}"], qc["suspension_stroke"]) < 1e-10
        assert rel(r[f"tire_load_{c}"], qc["tire_load"]) < 1e-10
        assert rel(r[f"body_acceleration_{c}"], qc["body_acceleration"]) < 1e-10
        assert rel(r[f"damper_force_{c}"], qc["damper_force"]) < 1e-10
        e = qc.energy
        # the ledgers of the split: each term exact to rounding, tolerance 1e-10 relative
        assert r.ledger.dissipated_motor_j[i] == pytest.approx(e.dissipated_motor_j, rel=1e-10)
        assert r.ledger.dissipated_damper_j[i] == pytest.approx(e.dissipated_damper_j, rel=1e-10)
        assert r.ledger.dissipated_tire_j[i] == pytest.approx(e.dissipated_tire_j, rel=1e-10)
        assert r.ledger.road_work_j[i] == pytest.approx(e.road_work_j, rel=1e-10)
    assert r.ledger.relative_residual < 1e-11  # measured ~1e-14


def test_full_car_on_identical_tracks_is_the_half_car(path):
    v = Vehicle.from_preset("generic_sedan_emd", c_t_f=100.0, c_t_r=100.0)
    n = 3001
    t = np.arange(n) / FS
    g2 = corner_road(n, 2, seed=21)
    full = quiet(simulate_vehicle_samples, v, t, g2[:, [0, 0, 1, 1]])
    half = quiet(simulate_vehicle_samples, v.half(), t, g2)
    # oracle: the half car (its own matrices); identical tracks excite no roll. Rounding only: 1e-9 of the peak
    for name in ("heave_acceleration", "pitch_acceleration", "z", "theta"):
        assert rel(full[name], half[name]) < 1e-9, name
    assert np.max(np.abs(full["roll_acceleration"])) < 1e-9 * np.max(np.abs(full["pitch_acceleration"]))
    for i, (fc, hc) in enumerate((("fl", "f"), ("fr", "f"), ("rl", "r"), ("rr", "r"))):
        assert rel(full[f"suspension_stroke_{fc}"], half[f"suspension_stroke_{hc}"]) < 1e-9
        # a corner of the full car takes half the axle's energy (rounding: 1e-9 relative)
        assert full.ledger.dissipated_motor_j[i] == pytest.approx(half.ledger.dissipated_motor_j[i // 2] / 2, rel=1e-9)


def test_results_tables_and_summary():
    v = Vehicle.from_preset("generic_sedan_emd")
    r = quiet(simulate_vehicle, v, TwoTrackISORoad("B", 15.0, seed=1), 2.0)
    s = r.summary()
    for k in ("power_motor_mean_w", "body_acceleration_rms", "pitch_acceleration_rms", "roll_acceleration_rms"):
        assert k in s
    assert set(s["corners"]) == {"fl", "fr", "rl", "rr"}
    assert s["power_motor_mean_w"] == pytest.approx(sum(c["power_motor_mean_w"] for c in s["corners"].values()))
    assert s["energy_relative_residual"] < 1e-11
    df = r.to_dataframe()
    for col in ("time_s", "road_fl_m", "suspension_stroke_fl_m", "tire_load_rr_n", "theta_rad", "v_phi_rad_s"):
        assert col in df.columns
    assert len(df) == 2001
    # the table's c_e power per sample integrates (trapezoid) to the ledger's exact energy within 1e-3
    p = df["power_motor_fl_w"].to_numpy()
    assert np.trapezoid(p, dx=1 / FS) == pytest.approx(r.ledger.dissipated_motor_j[0], rel=1e-3)
    led = r.ledger.to_dict()
    assert led["dissipated_motor_j"] == pytest.approx(sum(c["dissipated_motor_j"] for c in led["corners"].values()))


def test_plausibility_warns_per_corner():
    v = Vehicle.from_preset("generic_sedan_emd")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        simulate_vehicle(v, TwoTrackISORoad("F", 25.0, seed=2), 5.0)
        simulate_vehicle(v, Sine(0.2, 1.2), 5.0)  # every corner in phase, near the heave resonance
    msgs = [str(w.message) for w in caught if issubclass(w.category, PlausibilityWarning)]
    for c in ("fl", "fr", "rl", "rr"):
        assert any(f"corner {c}: the dynamic tire load" in m for m in msgs)
        assert any(f"corner {c}: the suspension stroke" in m for m in msgs)
    with warnings.catch_warnings():
        warnings.simplefilter("error", PlausibilityWarning)
        simulate_vehicle(v, TwoTrackISORoad("A", 10.0, seed=2), 5.0)  # a good road: no warning


def test_hostile_inputs_refused_in_one_line():
    v = Vehicle.from_preset("generic_sedan_emd")
    t = np.arange(10) / FS
    g = np.zeros((10, 4))
    cases = [
        (ParameterError, lambda: simulate_vehicle("generic_sedan", Sine(0.01, 1.0), 1.0)),
        (SettingsError, lambda: simulate_vehicle(v, "iso:C:20", 1.0)),
        (SettingsError, lambda: simulate_vehicle(v, Sine(0.01, 1.0), float("nan"))),
        (SettingsError, lambda: simulate_vehicle(v, Sine(0.01, 1.0), 1e12)),  # too many samples
        (SettingsError, lambda: simulate_vehicle(v, Sine(0.01, 1.0), 1.5e4, 1e4)),  # more memory than allowed
        (SettingsError, lambda: simulate_vehicle(v, TwoTrackISORoad("C", 20.0), 1.0, 50.0)),  # Nyquist
        (SettingsError, lambda: simulate_vehicle_samples(v, t, np.where(t[:, None] > 0.004, np.nan, g))),
        (SettingsError, lambda: simulate_vehicle_samples(v, t, g[:, :2])),
        (SettingsError, lambda: simulate_vehicle_samples(v, t**2, g)),
        (SettingsError, lambda: simulate_vehicle_samples(v, t, g, x0=np.zeros(3))),
        (SettingsError, lambda: simulate_vehicle_samples(v, t, "road")),
        (SettingsError, lambda: TwoTrackISORoad("C", 20.0, tracks="sideways")),
        (SettingsError, lambda: TwoTrackISORoad("C", -1.0)),
        (SettingsError, lambda: TwoTrackISORoad("C", 20.0, seed=-1)),
        (SettingsError, lambda: TwoTrackISORoad("C", 20.0).sample_tracks(t)),  # no track width
        (SettingsError, lambda: TwoTrackISORoad("C", 20.0).sample_corners(t, -1.0, 1.5)),
    ]
    for err, fn in cases:
        with pytest.raises(err) as info:
            fn()
        msg = str(info.value)
        assert msg and "\n" not in msg
    with pytest.raises(SettingsError, match="GiB"):
        simulate_vehicle(v, Sine(0.01, 1.0), 1.5e4, 1e4)
    # a state that overflows is a result that fails its own check, not a silent inf
    with pytest.raises(ResultCheckError, match="energy ledger not finite"):
        simulate_vehicle_samples(v, t, g, x0=np.full(14, 1e200))


def test_two_track_synthesis_psd_coherence_and_delay():
    u, fs, w = 20.0, 200.0, 1.55
    t = np.arange(2**18) / fs  # 1311 s
    x = TwoTrackISORoad("C", u, "isotropic", seed=7).sample_tracks(t, w)
    f, P = scipy.signal.welch(x, fs=fs, nperseg=4096, axis=0)
    _, Pxy = scipy.signal.csd(x[:, 0], x[:, 1], fs=fs, nperseg=4096)
    band = (f > 1.0) & (f < 40.0)  # inside the ISO band 0.22–56.6 Hz, away from the Welch window's edge leakage
    target = iso8608_psd_temporal(f[band], "C", u)
    # oracle: the ISO 8608 PSD; Welch with ~128 segments has ~9 % std per bin: the band average within 3 %,
    # every bin within 40 %
    for j in range(2):
        ratio = P[band, j] / target
        assert abs(np.mean(ratio) - 1) < 0.03
        assert np.all(np.abs(ratio - 1) < 0.4)
    # coherence: Re G_LR / G_d against ζ K1(ζ) (averaged over bins in 5 Hz bands; ±0.05 absolute)
    gamma = track_coherence(f[band] / u, w, "isotropic")
    est = Pxy[band].real / np.sqrt(P[band, 0] * P[band, 1])
    for lo in range(1, 40, 5):
        sel = (f[band] >= lo) & (f[band] < lo + 5)
        assert abs(np.mean(est[sel]) - np.mean(gamma[sel])) < 0.05
    # identical tracks are one profile; independent ones are uncorrelated (|mean coherence| < 0.05)
    same = TwoTrackISORoad("C", u, "identical", seed=7).sample_tracks(t, w)
    np.testing.assert_array_equal(same[:, 0], same[:, 1])
    np.testing.assert_array_equal(same[:, 0], x[:, 0])  # the left track is the same draw whatever the coherence
    ind = TwoTrackISORoad("C", u, "independent", seed=7).sample_tracks(t, w)
    _, Pi = scipy.signal.csd(ind[:, 0], ind[:, 1], fs=fs, nperseg=4096)
    assert abs(np.mean(Pi[band].real / np.sqrt(P[band, 0] * P[band, 1]))) < 0.05
    # the wheelbase delay: rear(t) = front(t − τ) exactly when τ is whole samples (rounding: 1e-12 of the peak)
    d = 54
    c = TwoTrackISORoad("C", u, "isotropic", 1.55, seed=1).sample_corners(t[:20000], d / fs)
    assert rel(c[d:, 2:], c[:-d, :2]) < 1e-12
    # …and a fraction of a sample: at 2 kHz (band top 56.6 Hz) the rear lies between two front samples; the
    # midpoint of the front's two samples differs from the exact shift by ~(π f h)²/8 of the short waves
    # (measured 1.7e-4 of the peak; tolerance 1e-3), the neighbouring samples by 50× more
    t2 = np.arange(20000) / 2000.0
    c2 = TwoTrackISORoad("C", u, "isotropic", 1.55, seed=1).sample_corners(t2, (d + 0.5) / 2000.0)
    mid = 0.5 * (c2[1:-d, :2] + c2[: -d - 1, :2])
    assert rel(c2[d + 1 :, 2:], mid) < 1e-3
    assert rel(c2[d + 1 :, 2:], c2[1:-d, :2]) > 5e-3  # not the whole-sample delay


def test_half_car_runs_on_the_mean_of_the_tracks_with_the_delay():
    v = Vehicle.from_preset("generic_sedan_emd")
    road = TwoTrackISORoad("C", 20.0, "isotropic", seed=4)
    t = np.arange(4001) / FS
    g_half = vt.corner_roads(v.half(), road, t)
    g_full = vt.corner_roads(v, road, t)
    # the half car's corners are the axles on the mean of their two tracks (theory §9.2; the same synthesis,
    # one addition and halving: 1e-15 relative)
    np.testing.assert_allclose(g_half, 0.5 * (g_full[:, [0, 2]] + g_full[:, [1, 3]]), rtol=1e-15, atol=0)
    d = round(v.params.wheelbase / 20.0 * FS)  # 2.7 m at 20 m/s = 135 ms = 135 samples
    assert rel(g_full[d:, 2], g_full[:-d, 0]) < 1e-12
