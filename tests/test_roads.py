"""Tests of regensus.roads (theory §2: road inputs).

Each assertion states its oracle and tolerance in a comment beside it.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.integrate
import scipy.signal
from hypothesis import given, settings
from hypothesis import strategies as st

from regensus.errors import InputFileError, SettingsError
from regensus.roads import (
    ISO_BAND,
    ISO_CLASSES,
    N0,
    Bump,
    Chirp,
    ISO8608Road,
    Profile,
    Road,
    Sine,
    SteppedSine,
    iso8608_psd_spatial,
    iso8608_psd_temporal,
    iso8608_variance,
    parse_road,
)

U = 16.67  # 60 km/h [m/s]


# ----------------------------------------------------------------- ISO 8608 PSD formulas
def test_iso_constants_match_spec():
    # oracle: theory §2 table G_d(n0) = 16, 64, ..., 262144 e-6 m^3 for A..H; n0 = 0.1; band 0.011-2.83
    assert ISO_CLASSES == {c: v * 1e-6 for c, v in zip("ABCDEFGH", [16, 64, 256, 1024, 4096, 16384, 65536, 262144])}
    assert N0 == 0.1 and ISO_BAND == (0.011, 2.83)  # exact, theory §2


def test_psd_spatial_hand_values():
    g = iso8608_psd_spatial(np.array([N0, 2 * N0, N0 / 2]), "C")
    assert g[0] == pytest.approx(256e-6, rel=1e-15)  # hand: G_d(n0) of class C, theory §2
    assert g[1] == pytest.approx(256e-6 / 4, rel=1e-15)  # hand: (2)^-2 = 1/4
    assert g[2] == pytest.approx(256e-6 * 4, rel=1e-15)  # hand: (1/2)^-2 = 4
    ratio = iso8608_psd_spatial(0.5, "B") / iso8608_psd_spatial(0.5, "A")
    assert ratio == pytest.approx(4.0, rel=1e-15)  # hand: consecutive classes differ by 4 (theory §2 table)
    assert iso8608_psd_spatial(0.3, "c") == iso8608_psd_spatial(0.3, "C")  # exact: lower case accepted


def test_psd_temporal_hand_values():
    # at f = n0 u the temporal PSD is G_d(n0)/u (theory §2: G_d(f) = G_d(n)/u)
    assert iso8608_psd_temporal(N0 * U, "C", U) == pytest.approx(256e-6 / U, rel=1e-14)  # hand, rel 1e-14
    f = np.geomspace(0.1, 50, 7)
    expect = 256e-6 * (f / U / N0) ** -2 / U  # hand formula G_d(n0)(f/(u n0))^-2 / u
    np.testing.assert_allclose(iso8608_psd_temporal(f, "C", U), expect, rtol=1e-14)  # rounding only


def test_variance_closed_form_vs_quad():
    for c in ISO_CLASSES:
        num, _ = scipy.integrate.quad(iso8608_psd_spatial, *ISO_BAND, args=(c,), epsrel=1e-13, limit=200)
        assert iso8608_variance(c) == pytest.approx(num, rel=1e-8)  # oracle: numerical ∫ G_d dn, rtol 1e-8
    hand = 256e-6 * 0.01 * (1 / 0.011 - 1 / 2.83)  # hand: G0 n0^2 (1/n1 - 1/n2), theory §2
    assert iso8608_variance("C") == pytest.approx(hand, rel=1e-15)  # rounding only
    assert iso8608_variance("C", (0.05, 0.2)) == pytest.approx(256e-6 * 0.01 * (20 - 5), rel=1e-15)  # hand


# ----------------------------------------------------------------- ISO 8608 synthesis
@pytest.fixture(scope="module")
def long_record():
    # 600 s at 200 Hz (Nyquist 100 Hz > n2 u = 47.2 Hz), class C at 60 km/h
    road = ISO8608Road("C", U, seed=0)
    t, x = road.synthesize(600.0, 200.0)
    return road, t, x


def test_synthesised_variance(long_record):
    road, t, x = long_record
    target = iso8608_variance("C")
    # oracle: theory §2 ∫ G_d dn; the record's variance is the bin sum Σ G(f_k) Δf (Parseval), which differs from the
    # integral by the discretisation with Δf = 1/600 Hz at the low band edge 0.18 Hz; tolerance 1 % (measured 0.43 %)
    assert abs(x.var() / target - 1) < 0.01
    f = np.fft.rfftfreq(t.size, t[1] - t[0])
    k = (f >= ISO_BAND[0] * U) & (f <= ISO_BAND[1] * U)
    riemann = np.sum(iso8608_psd_temporal(f[k], "C", U)) / 600.0
    assert x.var() == pytest.approx(riemann, rel=1e-10)  # oracle: Parseval on the construction, rounding only
    assert abs(x.mean()) < 1e-12 * x.std()  # oracle: no DC bin, so the mean is 0 up to rounding


def test_synthesised_welch_psd(long_record):
    road, t, x = long_record
    fs = 1 / (t[1] - t[0])
    f, p = scipy.signal.welch(x, fs=fs, nperseg=int(8 * fs))  # 8 s Hann segments, 50 % overlap, 149 averages
    m = (f >= 1.0) & (f <= 40.0)  # inside the 0.18-47.2 Hz band, away from edges and the Hann bias at low f
    ratio = p[m] / iso8608_psd_temporal(f[m], "C", U)
    assert abs(np.median(ratio) - 1) < 0.05  # oracle: theory §2 target PSD; statistical tol 5 % (measured 0.3 %)
    assert np.all(np.abs(ratio - 1) < 0.25)  # every Welch bin within 25 % (measured within 8 %)
    edges = np.geomspace(1.0, 40.0, 9)  # 8 log-spaced bands
    idx = np.clip(np.digitize(f[m], edges) - 1, 0, 7)
    band_mean = np.bincount(idx, weights=ratio, minlength=8) / np.bincount(idx, minlength=8)
    assert np.all(np.abs(band_mean - 1) < 0.20)  # every band average within 20 % (measured within 2.5 %)


def test_periodogram_equals_target_at_each_bin():
    road = ISO8608Road("D", 20.0, seed=7)
    t, x = road.synthesize(60.0, 128.0)  # N = 7680, Nyquist 64 Hz > n2 u = 56.6 Hz
    f, p = scipy.signal.periodogram(x, fs=128.0, window="boxcar", detrend=False, scaling="density")
    inb = (f >= ISO_BAND[0] * 20.0) & (f <= ISO_BAND[1] * 20.0)
    assert inb.sum() > 3000  # sanity: most bins are in band
    # oracle: the construction A_k = sqrt(2 G Δf) makes each one-sided periodogram bin equal G_d(f_k); rounding only
    np.testing.assert_allclose(p[inb], iso8608_psd_temporal(f[inb], "D", 20.0), rtol=1e-8)
    assert np.max(p[~inb]) < 1e-20 * np.max(p[inb])  # out-of-band bins are empty up to FFT rounding


def test_odd_length_record_periodogram():
    t = np.arange(3375) / 100.0  # odd N has no Nyquist bin; 3375 = 15³ is 2·3·5-smooth, so the record is its own period
    x = ISO8608Road("B", 10.0, seed=1).sample(t)
    f, p = scipy.signal.periodogram(x, fs=100.0, window="boxcar", detrend=False)
    inb = (f >= 0.011 * 10) & (f <= 2.83 * 10)
    np.testing.assert_allclose(p[inb], iso8608_psd_temporal(f[inb], "B", 10.0), rtol=1e-8)  # construction, rounding


def test_synthesis_reproducible_and_seeded():
    t = np.arange(4000) / 100.0
    a = ISO8608Road("C", U, seed=3).sample(t)
    assert np.array_equal(a, ISO8608Road("c", U, seed=3).sample(t))  # exact: same inputs -> identical
    shifted = ISO8608Road("C", U, seed=3).sample(t + 123.0)  # independent of t[0]; dt re-estimated from the
    np.testing.assert_allclose(shifted, a, rtol=0, atol=1e-9 * a.std())  # shifted grid differs by rounding only
    b = ISO8608Road("C", U, seed=4).sample(t)
    assert not np.allclose(a, b)  # different seed -> different phases
    assert np.corrcoef(a, b)[0, 1] ** 2 < 0.2  # and essentially uncorrelated records
    ts, xs = ISO8608Road("C", U, seed=3).synthesize(40.0, 100.0)
    np.testing.assert_array_equal(ts, t)  # exact: t = arange(N)/fs
    np.testing.assert_array_equal(xs, a)  # exact: synthesize == sample on the same grid


def test_iso_road_fields_and_properties():
    r = ISO8608Road("c", U)
    assert r.road_class == "C" and r.seed == 0 and r.band == ISO_BAND  # stored upper case, defaults
    assert r.max_frequency == pytest.approx(2.83 * U, rel=1e-15)  # n2 u
    assert r.dominant_frequency is None
    assert r.describe() == "ISO 8608 class C at 16.67 m/s (seed 0)"  # exact report line
    assert isinstance(r, Road)
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.speed = 3.0


def test_nyquist_limit():
    r = ISO8608Road("C", U)
    with pytest.raises(SettingsError, match=r"sample rate of at least 94\.\d+ Hz"):
        r.synthesize(10.0, 90.0)  # n2 u = 47.18 Hz > 45 Hz Nyquist
    fs = 2 * 2.83 * U  # exactly at the limit is allowed (Nyquist bin itself is left empty)
    t = np.arange(1000) / fs
    assert np.all(np.isfinite(r.sample(t)))


@pytest.mark.parametrize(
    "t",
    [
        np.r_[0.0, 0.01, 0.03, 0.04],  # uneven
        np.arange(100) / 100.0 + np.r_[0, 1e-6, np.zeros(98)],  # jitter 1e-4 dt
        np.arange(100)[::-1] / 100.0,  # decreasing
        np.array([1.0]),  # too short
        np.zeros((2, 5)),  # not 1-D
    ],
)
def test_iso_needs_uniform_grid(t):
    with pytest.raises(SettingsError):
        ISO8608Road("C", U).sample(t)


def test_iso_uniform_grid_tolerance_for_float_grids():
    # a uniform grid far from t = 0: the spacing's rounding (eps·1e5 s / 1 ms ~ 1e-8 relative) must be accepted
    t = 1e5 + np.arange(2000) * 1e-3
    assert np.ptp(np.diff(t)) / 1e-3 > 1e-9  # premise: the rounding exceeds the 1e-9 relative tolerance alone
    assert ISO8608Road("A", 30.0).sample(t).shape == t.shape


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(road_class="Z", speed=U),
        dict(road_class="CC", speed=U),
        dict(road_class=3, speed=U),
        dict(road_class="C", speed=-1.0),
        dict(road_class="C", speed=0.0),
        dict(road_class="C", speed=math.nan),
        dict(road_class="C", speed=U, seed=-1),
        dict(road_class="C", speed=U, seed=1.5),
        dict(road_class="C", speed=U, band=(0.0, 2.83)),
        dict(road_class="C", speed=U, band=(3.0, 2.83)),
        dict(road_class="C", speed=U, band=(0.011, math.inf)),
        dict(road_class="C", speed=U, band=(1.0,)),
    ],
)
def test_iso_road_validation(kwargs):
    with pytest.raises(SettingsError) as e:
        ISO8608Road(**kwargs)
    assert "\n" not in str(e.value) and isinstance(e.value, ValueError)  # one-line message, a ValueError


def test_psd_and_synthesis_errors():
    with pytest.raises(SettingsError, match="road class"):
        iso8608_psd_spatial(0.1, "X")
    with pytest.raises(SettingsError, match="> 0"):
        iso8608_psd_spatial([0.0, 0.1], "C")  # diverges at n = 0
    with pytest.raises(SettingsError):
        iso8608_psd_temporal(1.0, "C", 0.0)
    with pytest.raises(SettingsError):
        iso8608_variance("C", (0.2, 0.1))
    with pytest.raises(SettingsError, match="longer record"):
        ISO8608Road("C", 1.0, band=(0.011, 0.02)).synthesize(10.0, 10.0)  # bins 0.1 Hz apart, band 0.011-0.02 Hz


# ----------------------------------------------------------------- closed-form roads
def test_sine_closed_form():
    s = Sine(amplitude=0.01, frequency=2.0, phase=0.3)
    t = np.array([0.0, 0.125, 0.37])
    expect = 0.01 * np.sin(2 * np.pi * 2.0 * t + 0.3)  # hand: A sin(2π f t + φ)
    np.testing.assert_allclose(s.sample(t), expect, rtol=0, atol=1e-17)  # rounding only
    assert Sine(0.02, 4.0).sample(np.array([1 / 16]))[0] == pytest.approx(0.02, rel=1e-15)  # hand: quarter period peak
    assert s.dominant_frequency == 2.0 and s.max_frequency == 2.0  # the excitation frequency


@pytest.mark.parametrize(
    "args",
    [(-0.01, 1.0), (0.01, 0.0), (0.01, -1.0), (math.nan, 1.0), (0.01, math.inf), ("a", 1.0), (0.01, 1.0, math.nan)],
)
def test_sine_validation(args):
    with pytest.raises(SettingsError):
        Sine(*args)


def test_chirp_closed_form():
    A, f0, f1, T = 0.005, 1.0, 11.0, 4.0
    t = np.array([0.0, 0.3, 1.7, 4.0])
    lin = Chirp(A, f0, f1, T)
    ph = 2 * np.pi * (f0 * t + (f1 - f0) * t**2 / (2 * T))  # hand: linear sweep phase
    np.testing.assert_allclose(lin.sample(t), A * np.sin(ph), rtol=0, atol=1e-14 * A * 100)  # rounding in phase
    log = Chirp(A, f0, f1, T, method="Logarithmic")
    r = f1 / f0
    ph = 2 * np.pi * f0 * T * (r ** (t / T) - 1) / np.log(r)  # hand: logarithmic sweep phase
    np.testing.assert_allclose(log.sample(t), A * np.sin(ph), rtol=0, atol=1e-12 * A)  # rounding in phase
    assert log.method == "logarithmic" and lin.max_frequency == 11.0 and lin.dominant_frequency is None
    assert Chirp(A, 10.0, 2.0, T).max_frequency == 10.0  # downward sweep: highest is f_start
    with pytest.raises(SettingsError, match="0 <= t <= 4"):
        lin.sample(np.array([0.0, 4.5]))  # beyond the chirp's duration
    with pytest.raises(SettingsError):
        Chirp(A, f0, f1, T, method="quadratic")
    with pytest.raises(SettingsError):
        Chirp(A, f0, f1, 0.0)


def test_bump_closed_form():
    b = Bump(height=0.08, length=0.5, speed=10.0, start_time=1.0)  # crossing lasts L/u = 0.05 s
    t = np.array([0.0, 1.0, 1.0125, 1.025, 1.05, 2.0])
    expect = np.array([0.0, 0.0, 0.04, 0.08, 0.0, 0.0])  # hand: h/2(1-cos(2π s/L)) at s = 0, L/4, L/2, L
    np.testing.assert_allclose(b.sample(t), expect, rtol=0, atol=1e-15)  # rounding only
    p = Bump(-0.05, 0.4, 5.0)
    assert p.sample(np.array([0.04]))[0] == pytest.approx(-0.05, rel=1e-14)  # pothole: -depth at mid-length
    assert "pothole" in p.describe() and p.dominant_frequency is None
    for bad in [(0.05, 0.0, 5.0), (0.05, 0.4, 0.0), (math.nan, 0.4, 5.0), (0.05, 0.4, 5.0, math.inf)]:
        with pytest.raises(SettingsError):
            Bump(*bad)


def test_stepped_sine_study_b_bench():
    s = SteppedSine.study_b_bench()
    seg = np.array(s.segments)
    assert seg.shape == (16, 3)  # theory §2: 0.5, 1..7 Hz (8 steps) and 8..15 Hz (8 steps)
    np.testing.assert_array_equal(seg[:, 0], [0.5, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15])  # theory §2
    np.testing.assert_array_equal(seg[:, 1], [15e-3] * 8 + [5e-3] * 8)  # theory §2: 15 mm up to 7 Hz, 5 mm from 8 Hz
    np.testing.assert_array_equal(seg[:, 2], 5.0)  # default step 5 s (a whole number of half periods)
    assert s.duration == 80.0 and s.max_frequency == 15.0 and s.dominant_frequency is None  # 16 x 5 s
    bounds = np.arange(17) * 5.0
    np.testing.assert_array_equal(s.sample(bounds[:-1]), 0.0)  # exact: each segment starts at phase 0
    assert abs(s.sample(bounds[-1:])[0]) < 1e-15  # end: sin(2π·15·5) = 0 up to rounding
    eps = 1e-7
    left = s.sample(bounds[1:] - eps)
    right = s.sample(bounds[:-1] + eps)
    # continuity oracle: |x| <= A 2π f eps near a zero crossing (<= 0.015 * 2π*15 * 1e-7 ~ 1.5e-7 m)
    assert np.max(np.abs(left)) < 2e-7 and np.max(np.abs(right)) < 2e-7
    np.testing.assert_array_equal(s.segment_at(np.array([0.0, 4.999, 5.0, 79.0, 80.0])), [0, 0, 1, 15, 15])  # by hand
    x = s.sample(np.array([0.5, 5.0 + 1 / 60]))  # 0.5 Hz: sin(π/2); 1 Hz at t-5 = 1/60: sin(π/30)
    np.testing.assert_allclose(x, [0.015, 0.015 * np.sin(np.pi / 30)], rtol=1e-12)  # hand, rounding


def test_stepped_sine_rounding_and_validation():
    s = SteppedSine.study_b_bench(2.5)  # 0.5 Hz needs whole half periods (1 s): 2.5 -> 3 s; others stay 2.5 s
    np.testing.assert_array_equal(np.array(s.segments)[:2, 2], [3.0, 2.5])  # by hand
    with pytest.raises(SettingsError, match="half-periods"):
        SteppedSine(((1.0, 0.01, 1.2),))  # 2.4 half periods: x would jump at the end
    for bad in [(), ((1.0, 0.01),), ((1.0, -0.01, 1.0),), ((0.0, 0.01, 1.0),), ((1.0, 0.01, math.nan),)]:
        with pytest.raises(SettingsError):
            SteppedSine(bad)
    with pytest.raises(SettingsError, match="0 <= t <= 80"):
        SteppedSine.study_b_bench().sample(np.array([81.0]))
    with pytest.raises(SettingsError):
        SteppedSine.study_b_bench(0.0)


# ----------------------------------------------------------------- measured profile
def test_profile_interpolation_exact_on_linear_profile():
    d = np.linspace(0.0, 100.0, 11)
    p = Profile(d, 0.002 * d - 0.01, speed=10.0)
    t = np.array([0.0, 0.123, 5.5, 10.0])
    np.testing.assert_allclose(p.sample(t), 0.002 * 10.0 * t - 0.01, rtol=0, atol=1e-17)  # exact line, rounding only
    assert p.duration == 10.0  # distance[-1] / u
    with pytest.raises(SettingsError, match="profile"):
        p.sample(np.array([9.0, 10.5]))  # beyond the profile's end
    with pytest.raises(SettingsError):
        p.sample(np.array([-0.1]))  # before its start
    with pytest.raises(ValueError):
        p.height[0] = 1.0  # stored read-only


@pytest.mark.parametrize(
    "d, h",
    [
        ([0.0, 1.0, 1.0], [0, 0, 0]),
        ([0.0, 2.0, 1.0], [0, 0, 0]),
        ([0.0, 1.0], [0.0, math.nan]),
        ([0.0, 1.0], [0.0]),
        ([0.0], [0.0]),
        (np.zeros((2, 2)), np.zeros((2, 2))),
    ],
)
def test_profile_validation(d, h):
    with pytest.raises(SettingsError):
        Profile(np.asarray(d, float), np.asarray(h, float), speed=1.0)


def test_profile_csv_round_trip(tmp_path):
    rng = np.random.default_rng(1)
    d = np.cumsum(rng.uniform(0.01, 0.2, 50))
    h = rng.normal(0, 0.01, 50)
    with_header = tmp_path / "with_header.csv"
    np.savetxt(
        with_header, np.column_stack([d, h]), delimiter=",", fmt="%.17g", header="distance_m,height_m", comments=""
    )
    plain = tmp_path / "plain.txt"
    np.savetxt(plain, np.column_stack([d, h]), fmt="%.17g")  # whitespace separated, no header
    for path in (with_header, plain):
        p = Profile.from_csv(path, speed=5.0)
        np.testing.assert_array_equal(p.distance, d)  # exact: %.17g round-trips doubles
        np.testing.assert_array_equal(p.height, h)
        assert p.speed == 5.0 and str(path) in p.describe()
    commented = tmp_path / "commented.csv"
    commented.write_text("# measured on test track\ns, z\n0, 0.0\n\n1, 0.01  # kerb\n2, 0\n")
    np.testing.assert_array_equal(Profile.from_csv(commented, 1.0).height, [0.0, 0.01, 0.0])  # by hand


@pytest.mark.parametrize(
    "content",
    [
        "distance,height\n",  # header only
        "hello world\nfoo bar\n",  # garbage text
        "0,0\n1,0.01\n0.5,0\n",  # non-monotonic distance
        "0,0\n1,nan\n2,0\n",  # NaN
        "0,0,1\n1,0,1\n",  # three columns
        "0,0\n1\n",  # ragged
        "0,0\n",  # one point
        "",  # empty
    ],
)
def test_profile_csv_bad_files(tmp_path, content):
    f = tmp_path / "bad.csv"
    f.write_text(content)
    with pytest.raises(InputFileError) as e:
        Profile.from_csv(f, speed=1.0)
    assert "\n" not in str(e.value) and "bad.csv" in str(e.value)  # one line naming the file


def test_profile_csv_unreadable(tmp_path):
    with pytest.raises(InputFileError, match="cannot read"):
        Profile.from_csv(tmp_path / "missing.csv", speed=1.0)
    binary = tmp_path / "binary.csv"
    binary.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(InputFileError):
        Profile.from_csv(binary, speed=1.0)
    with pytest.raises(InputFileError):
        Profile.from_csv(tmp_path, speed=1.0)  # a directory
    with pytest.raises(SettingsError):
        Profile.from_csv(tmp_path / "missing.csv", speed=0.0)  # bad speed is a setting error


# ----------------------------------------------------------------- parse_road
def test_parse_road_every_form(tmp_path):
    assert parse_road("sine:2:0.01") == Sine(0.01, 2.0)
    assert parse_road("SINE: 2 : 0.01 : 1.5") == Sine(0.01, 2.0, 1.5)
    assert parse_road("iso:c:16.67") == ISO8608Road("C", 16.67, 0)
    assert parse_road("iso:H:5:42") == ISO8608Road("H", 5.0, 42)
    assert parse_road("chirp:0.005:0.5:20:30") == Chirp(0.005, 0.5, 20.0, 30.0)
    assert parse_road("chirp:0.005:0.5:20:30:logarithmic") == Chirp(0.005, 0.5, 20.0, 30.0, "logarithmic")
    assert parse_road("bump:0.05:0.3:10") == Bump(0.05, 0.3, 10.0)
    assert parse_road("bump:0.05:0.3:10:2") == Bump(0.05, 0.3, 10.0, 2.0)
    assert parse_road("pothole:0.04:0.6:8") == Bump(-0.04, 0.6, 8.0)
    assert parse_road("pothole:0.04:0.6:8:1.5") == Bump(-0.04, 0.6, 8.0, 1.5)
    assert parse_road("stepped") == SteppedSine.study_b_bench()
    assert parse_road("stepped:3") == SteppedSine.study_b_bench(3.0)
    folder = tmp_path / "a:b"  # the path may contain ':'
    folder.mkdir()
    f = folder / "p.csv"
    f.write_text("0 0\n10 0.01\n")
    p = parse_road(f"csv:{f}:12.5")
    assert isinstance(p, Profile) and p.speed == 12.5 and p.height[1] == 0.01


@pytest.mark.parametrize(
    "spec",
    [
        "",
        "wave:1:2",
        "sine",
        "sine:1",
        "sine:1:2:3:4",
        "sine:x:0.01",
        "sine:1:-0.01",
        "sine:nan:0.01",
        "iso:C",
        "iso:Q:10",
        "iso:C:-5",
        "iso:C:10:1.5",
        "chirp:0.01:1:2",
        "chirp:0.01:1:2:3:cubic",
        "bump:0.1:0.3",
        "pothole:-0.1:0.3:10",
        "pothole:0:0.3:10",
        "stepped:1:2",
        "stepped:abc",
        "csv:",
        "csv:x.csv",
    ],
)
def test_parse_road_errors(spec):
    with pytest.raises(SettingsError) as e:
        parse_road(spec)
    assert "\n" not in str(e.value)  # one line


def test_parse_road_error_lists_forms_and_csv_missing_file(tmp_path):
    with pytest.raises(SettingsError, match="accepted forms: sine:FREQ_HZ:AMP_M"):
        parse_road("wave:1:2")
    with pytest.raises(InputFileError):
        parse_road(f"csv:{tmp_path / 'nope.csv'}:10")


@settings(max_examples=200, deadline=None)
@given(
    freq=st.floats(min_value=0, exclude_min=True, allow_nan=False, allow_infinity=False),
    amp=st.floats(min_value=0, exclude_min=True, allow_nan=False, allow_infinity=False),
)
def test_parse_sine_round_trip(freq, amp):
    road = parse_road(f"sine:{freq!r}:{amp!r}")  # repr of a float parses back to the same double
    assert road == Sine(amp, freq) and road.frequency == freq and road.amplitude == amp  # exact round trip


# ---------------------------------------------------------------- profile files: no echo, no unbounded reads
def test_profile_parse_error_says_where_not_what(tmp_path):
    p = tmp_path / "p.csv"
    p.write_text("distance,height\n0,0\n1,hunter2:XyzzySecret\n")
    with pytest.raises(InputFileError) as e:
        Profile.from_csv(p, 10.0)
    msg = str(e.value)
    assert "row 1, column 2" in msg and "Xyzzy" not in msg and "hunter2" not in msg


@pytest.mark.parametrize("target", ["/dev/zero", "folder"])
def test_profile_refuses_what_is_not_a_regular_file(tmp_path, target):
    path = tmp_path if target == "folder" else target
    with pytest.raises(InputFileError, match="not a regular file"):
        Profile.from_csv(path, 10.0)


def test_profile_refuses_a_file_too_large_to_read(tmp_path, monkeypatch):
    import regensus.roads.profile as profile_module

    p = tmp_path / "big.csv"
    p.write_text("0,0\n1,0.001\n" * 100)
    monkeypatch.setattr(profile_module, "MAX_PROFILE_BYTES", 64)
    with pytest.raises(InputFileError, match="MiB"):
        Profile.from_csv(p, 10.0)
