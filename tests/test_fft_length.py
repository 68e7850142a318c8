"""ISO 8608 synthesis at a fast FFT length: the record is the first N samples of a synthesis defined on
M = next_fast_len(N) samples (theory §2).

Oracles: the ISO 8608 PSD in closed form (``iso8608_psd_temporal``), the periodogram identity of the
construction on its M-sample period, Parseval, scipy's ``next_fast_len`` and brute-force factorisation.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.fft
import scipy.signal

from regensus.roads import ISO_BAND, ISO8608Road, iso8608_psd_temporal
from regensus.roads.iso8608 import synthesis_length

U = 16.667  # m/s
#: awkward record lengths (large prime factors, slow for pocketfft) and the rates they are sampled at
AWKWARD = [
    (600_001, 1000.0),  # 19·23·1373: a 600 s simulate() run at 1 kHz
    (120_001, 200.0),  # 7²·31·79
    (119_993, 200.0),  # prime
]


def _smooth(n: int) -> bool:
    for p in (2, 3, 5):
        while n % p == 0:
            n //= p
    return n == 1


@pytest.mark.parametrize("n", [2, 3, 3001, 7680, 65_537, 119_993, 600_000, 600_001, 1_000_003])
def test_synthesis_length_is_the_next_5_smooth_length(n):
    m = synthesis_length(n)
    assert m == scipy.fft.next_fast_len(n, real=True)  # oracle: scipy's definition
    assert m >= n and _smooth(m)  # oracle: factorisation by trial division
    assert not any(_smooth(k) for k in range(n, m))  # the smallest such length
    if n >= 65_536:  # at most ~2 % longer (measured max 1.94 % over 2000 random N in 6.5e4-2e8)
        assert m <= 1.02 * n
    if _smooth(n):
        assert m == n  # a fast N is its own period: the record is unchanged


@pytest.mark.parametrize("n, fs", AWKWARD)
def test_welch_psd_matches_iso8608_at_awkward_lengths(n, fs):
    x = ISO8608Road("C", U, seed=0).sample(np.arange(n) / fs)
    f, p = scipy.signal.welch(x, fs=fs, nperseg=int(8 * fs))  # 8 s Hann segments, 50 % overlap
    m = (f >= 1.0) & (f <= 40.0)  # inside the 0.18-47.2 Hz band, away from edges and the Hann bias at low f
    ratio = p[m] / iso8608_psd_temporal(f[m], "C", U)
    # oracle: theory §2 target PSD; the tolerances of tests/test_roads.py::test_synthesised_welch_psd
    assert abs(np.median(ratio) - 1) < 0.05  # median within 5 % (measured 0.1-0.2 %)
    assert np.all(np.abs(ratio - 1) < 0.25)  # every bin within 25 % (measured within 8.5 %)


@pytest.mark.parametrize("n, fs", [*AWKWARD, (3001, 100.0)])
def test_record_is_the_prefix_of_its_exact_period(n, fs):
    road = ISO8608Road("B", 10.0, seed=5)
    m = synthesis_length(n)
    full = road.sample(np.arange(m) / fs)  # M is fast: the M-sample record is its own period
    x = road.sample(np.arange(n) / fs)
    # the N-sample record is the first N samples of the M-periodic synthesis (dt re-estimated from each grid)
    np.testing.assert_allclose(x, full[:n], rtol=0, atol=1e-12 * full.std())
    # oracle: on the period, the construction A_k = sqrt(2 G Δf) makes every in-band periodogram bin G_d(f_k)
    f, p = scipy.signal.periodogram(full, fs=fs, window="boxcar", detrend=False, scaling="density")
    inb = (f >= ISO_BAND[0] * 10.0) & (f <= ISO_BAND[1] * 10.0)
    np.testing.assert_allclose(p[inb], iso8608_psd_temporal(f[inb], "B", 10.0), rtol=1e-8)  # rounding only
    # Parseval on the period: variance = Σ G_d(f_k) Δf, Δf = fs / M (rounding only)
    assert full.var() == pytest.approx(np.sum(iso8608_psd_temporal(f[inb], "B", 10.0)) * fs / m, rel=1e-9)
    # the N samples hold nearly all of it: variance within 3 % of the period's (measured ≤ 1.1 %)
    assert x.var() == pytest.approx(full.var(), rel=0.03)


def test_identical_seeds_identical_records():
    t = np.arange(600_001) / 1000.0
    a = ISO8608Road("C", U, seed=1).sample(t)
    assert np.array_equal(a, ISO8608Road("C", U, seed=1).sample(t))  # exact: same inputs -> identical
    _, b = ISO8608Road("C", U, seed=1).synthesize(600.001, 1000.0)  # same N and grid by synthesize
    assert np.array_equal(a, b)
    c = ISO8608Road("C", U, seed=2).sample(t)
    assert np.corrcoef(a, c)[0, 1] ** 2 < 0.05  # another seed: essentially uncorrelated


def test_fast_length_records_are_unchanged():
    # a 2·3·5-smooth N is its own period (M = N): the one-sided periodogram of the record itself is exact
    fs, n = 1000.0, 600_000
    assert synthesis_length(n) == n
    x = ISO8608Road("C", U, seed=1).sample(np.arange(n) / fs)
    f, p = scipy.signal.periodogram(x, fs=fs, window="boxcar", detrend=False, scaling="density")
    inb = (f >= ISO_BAND[0] * U) & (f <= ISO_BAND[1] * U)
    np.testing.assert_allclose(p[inb], iso8608_psd_temporal(f[inb], "C", U), rtol=1e-8)  # construction, rounding
