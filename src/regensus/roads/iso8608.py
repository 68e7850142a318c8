"""ISO 8608 random road (theory §2): one-sided displacement PSD, band variance, seeded synthesis.

``G_d(n) = G_d(n0) (n / n0)^-2`` [m^3], ``n0 = 0.1`` cycles/m; at speed ``u``
[m/s] the temporal frequency is ``f = n u`` and ``G_d(f) = G_d(n = f/u) / u``
[m^2/Hz]. Time histories are made by harmonic superposition with random
phases, evaluated with one inverse FFT at a fast length (see :meth:`ISO8608Road.sample`).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass

import numpy as np

from regensus.errors import SettingsError
from regensus.roads.base import Road
from regensus.roads.checks import EDGE_RTOL, GRID_RTOL, MAX_SPEED_M_S, check_number, check_times

#: ISO 8608 road classes: G_d(n0) [m^3] for classes A..H (theory §2).
ISO_CLASSES: dict[str, float] = {
    "A": 16e-6,
    "B": 64e-6,
    "C": 256e-6,
    "D": 1024e-6,
    "E": 4096e-6,
    "F": 16384e-6,
    "G": 65536e-6,
    "H": 262144e-6,
}
#: Reference spatial frequency n0 [cycles/m] (theory §2).
N0 = 0.1
#: Default spatial band of ISO 8608 (n1, n2) [cycles/m].
ISO_BAND = (0.011, 2.83)


def synthesis_length(n: int) -> int:
    """Period M [samples] on which the ISO 8608 synthesis of an N-sample record is defined.

    ``scipy.fft.next_fast_len(n, real=True)``: the smallest 2·3·5-smooth length >= ``n``
    (``M = n`` when ``n`` is already one; otherwise longer by at most ~2 %, median 0.4 %,
    over N = 6.5e4-2e8, and by a few % for short records, e.g. 3001 -> 3072), where
    pocketfft's inverse FFT runs at full speed.
    """
    import scipy.fft  # here, not at import: the spectral statistics (`regensus random`) need only the PSD

    return int(scipy.fft.next_fast_len(int(n), real=True))


def band_bins(f_lo: float, f_hi: float, df: float, k_max: int) -> tuple[int, int]:
    """First and last bin k in ``1 … k_max`` with ``f_lo <= k · df <= f_hi`` (``k · df`` rounded as
    ``scipy.fft.rfftfreq`` rounds it); ``k_hi < k_lo`` when there is none."""
    lo = max(1, math.ceil(f_lo / df))
    while lo > 1 and (lo - 1) * df >= f_lo:
        lo -= 1
    while lo <= k_max and lo * df < f_lo:
        lo += 1
    hi = min(k_max, math.floor(f_hi / df))
    while hi < k_max and (hi + 1) * df <= f_hi:
        hi += 1
    while hi >= lo and hi * df > f_hi:
        hi -= 1
    return lo, hi


def grid_deviation(t: np.ndarray, dt: float, block: int = 1 << 15) -> float:
    """``max |t_j − (t_0 + j dt)|`` [s], in cache-sized blocks (no temporaries of N samples)."""
    j = np.arange(min(t.size, block), dtype=float)
    worst = 0.0
    for start in range(0, t.size, block):
        d = j[: min(block, t.size - start)] + start
        d *= dt
        d += t[0]
        np.subtract(t[start : start + d.size], d, out=d)
        worst = max(worst, float(np.max(np.abs(d, out=d))))
    return worst


def check_road_class(road_class) -> str:
    """Validated ISO 8608 class letter, upper case."""
    if isinstance(road_class, str) and road_class.strip().upper() in ISO_CLASSES:
        return road_class.strip().upper()
    raise SettingsError(
        f"unknown ISO 8608 road class {road_class!r}; use one of {', '.join(ISO_CLASSES)} (lower case is accepted)"
    )


def check_band(band) -> tuple[float, float]:
    """Validated spatial band (n1, n2) [cycles/m] with 0 < n1 < n2, finite."""
    try:
        n1, n2 = band
    except (TypeError, ValueError):
        raise SettingsError(f"band must be a pair (n1, n2) in cycles/m, got {band!r}; for example {ISO_BAND}") from None
    n1 = check_number("band lower limit n1", n1, lo=0.0, strict=True, unit="cycles/m")
    n2 = check_number("band upper limit n2", n2, lo=0.0, strict=True, unit="cycles/m")
    if not n1 < n2:
        raise SettingsError(f"band must satisfy 0 < n1 < n2 cycles/m, got ({n1:g}, {n2:g}); swap or widen the limits")
    return n1, n2


def iso8608_psd_spatial(n, road_class: str) -> np.ndarray:
    """One-sided ISO 8608 displacement PSD [m^3] at spatial frequency ``n`` [cycles/m].

    ``G_d(n) = G_d(n0) (n / n0)^-2``, ``n0 = 0.1`` cycles/m (theory §2). The pure
    law, not band-limited; ``n`` must be > 0.
    """
    g0 = ISO_CLASSES[check_road_class(road_class)]
    n = np.asarray(n, dtype=float)
    if not np.all(np.isfinite(n)) or np.any(n <= 0):
        raise SettingsError(
            "spatial frequency n must be finite and > 0 cycles/m (the ISO 8608 PSD "
            "diverges at n = 0); drop the zero-frequency bin, e.g. f[1:]"
        )
    return g0 * (n / N0) ** -2


def iso8608_psd_temporal(f, road_class: str, speed: float) -> np.ndarray:
    """One-sided ISO 8608 displacement PSD [m^2/Hz] at temporal frequency ``f`` [Hz].

    ``G_d(f) = G_d(n = f / u) / u`` at speed ``u`` [m/s] (theory §2).
    """
    u = check_number("speed", speed, lo=0.0, strict=True, unit="m/s")
    f = np.asarray(f, dtype=float)
    if not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise SettingsError(
            "temporal frequency f must be finite and > 0 Hz (the ISO 8608 PSD "
            "diverges at f = 0); drop the zero-frequency bin, e.g. f[1:]"
        )
    return iso8608_psd_spatial(f / u, road_class) / u


def iso8608_velocity_psd(road_class: str, speed: float) -> float:
    """One-sided PSD [m²/s² per Hz] of the road's vertical velocity ẋ_g at speed ``u`` [m/s].

    ``(2πf)² G_d(f) = (2π n0)² G_d(n0) u``, the same at every frequency: with the ISO 8608 waviness w = 2 the
    road velocity is white, so a damper driven by it (the tire's c_t) dissipates a power that grows with the
    top of the band (theory §2, "Band-limited tire damping").
    """
    u = check_number("speed", speed, lo=0.0, strict=True, unit="m/s")
    return float((2.0 * np.pi * N0) ** 2 * ISO_CLASSES[check_road_class(road_class)] * u)


def tire_power_per_band_top(c_t_top: float, road_class: str, speed: float) -> float:
    """How fast a tire damper's mean power on an ISO 8608 road grows with the top of the band, dP_t/dn_max
    [W per cycle/m].

    ``c_t(f_max) (2π n0 u)² G_d(n0)``: above the wheel hop the wheel no longer follows the road, so the tire
    damper sees the road's own velocity, whose PSD :func:`iso8608_velocity_psd` is flat; its power
    ``c_t ∫ G_v df`` gains ``c_t(f_max) G_v u`` per cycle/m of ``n_max`` (theory §2, "Band-limited tire
    damping"). ``c_t_top`` is the tire damping [N·s/m] at ``f_max = n_max u``.
    """
    return float(c_t_top) * iso8608_velocity_psd(road_class, speed) * float(speed)


def iso8608_variance(road_class: str, band=ISO_BAND) -> float:
    """Profile variance [m^2] of ISO 8608 class ``road_class`` over ``band`` [cycles/m].

    ``σ² = ∫_{n1}^{n2} G_d(n) dn = G_d(n0) n0² (1/n1 − 1/n2)`` (theory §2).
    """
    g0 = ISO_CLASSES[check_road_class(road_class)]
    n1, n2 = check_band(band)
    return g0 * N0**2 * (1.0 / n1 - 1.0 / n2)


class ISOBandRoad(Road):
    """What every ISO 8608 road shares (:class:`ISO8608Road`, the two-track road): the checks of its class,
    speed, seed and band, its top frequency and its bounds. The subclass is a frozen dataclass with the fields
    ``road_class``, ``speed`` [m/s], ``seed`` and ``band`` [cycles/m]."""

    road_class: str
    speed: float
    seed: int
    band: tuple[float, float]

    def check_iso_fields(self, kind: str) -> None:
        """Validate and normalise the class, speed, seed and band in place (:class:`SettingsError` in one line)."""
        object.__setattr__(self, "road_class", check_road_class(self.road_class))
        object.__setattr__(self, "speed", check_number(f"{kind} speed", self.speed, lo=0.0, strict=True, unit="m/s"))
        if isinstance(self.seed, bool) or not isinstance(self.seed, numbers.Integral) or self.seed < 0:
            raise SettingsError(f"{kind} seed must be an integer >= 0, got {self.seed!r}")
        object.__setattr__(self, "seed", int(self.seed))
        object.__setattr__(self, "band", check_band(self.band))

    @property
    def max_frequency(self) -> float:
        """Top of the temporal band ``n2 u`` [Hz]."""
        return self.band[1] * self.speed

    def check_bounds(self) -> None:
        check_number(f"the speed of the {self.describe()}", self.speed, unit="m/s", hi=MAX_SPEED_M_S)
        super().check_bounds()


@dataclass(frozen=True)
class ISO8608Road(ISOBandRoad):
    """Seeded ISO 8608 random road at constant speed (theory §2).

    road_class "A".."H" (lower case accepted), speed u [m/s] > 0, seed >= 0,
    band (n1, n2) [cycles/m] the spatial band synthesised.
    """

    road_class: str
    speed: float
    seed: int = 0
    band: tuple[float, float] = ISO_BAND

    def __post_init__(self):
        self.check_iso_fields("ISO8608Road")

    @property
    def variance(self) -> float:
        """Target variance over the band [m^2] (:func:`iso8608_variance`)."""
        return iso8608_variance(self.road_class, self.band)

    def sample(self, t) -> np.ndarray:
        """Road displacement x_g [m] on the uniform grid ``t`` [s] (N samples, spacing dt).

        The synthesis is defined on a period of ``M = synthesis_length(N)`` samples
        (``scipy.fft.next_fast_len(N, real=True)``: the smallest 2·3·5-smooth length
        >= N, ~2 % longer at most for N >= 65 536; ``M = N`` when N is already one,
        e.g. 600 000):
        harmonic superposition ``x_j = Σ_k A_k cos(2π f_k j dt + φ_k)`` with
        ``f_k = k / (M dt)``, ``A_k = sqrt(2 G_d(f_k) Δf)``, ``Δf = 1/(M dt)``, for
        ``n1 u <= f_k <= n2 u`` (``A_k = 0`` elsewhere, and at the DC and Nyquist
        bins), ``φ_k`` uniform on [0, 2π) from ``np.random.default_rng(seed)`` (one
        draw per bin, k = 0 … M/2); computed as one ``irfft`` of length M, of which
        the first N samples are returned. The M-sample record is periodic over
        ``M dt`` and its one-sided periodogram equals ``G_d(f_k)`` at every in-band
        bin (exactly the record returned when ``M = N``); the N samples returned have
        the ISO 8608 PSD in the Welch sense. x depends only on (class, speed, seed,
        band, N, dt), not on ``t[0]``. The period sets the lowest frequency
        represented, ``1/(M dt)``.

        The fast length keeps the inverse FFT at its best speed: N = 600 001 (a
        600 s run at 1 kHz, ``simulate``'s ``N = round(duration · rate) + 1``)
        = 19·23·1373 took 69-143 ms in pocketfft, M = 607 500 takes 7 ms. For an N
        that is not 2·3·5-smooth, this definition gives a different record for the
        same seed than the earlier one (period N); for a 2·3·5-smooth N it is the same.
        """
        t = check_times(t)
        if t.ndim != 1 or t.size < 2:
            raise SettingsError(
                "ISO 8608 synthesis needs a 1-D uniform time grid of at least 2 samples; "
                "use synthesize(duration, sample_rate)"
            )
        n = t.size
        dt = (t[-1] - t[0]) / (n - 1)
        tol = GRID_RTOL * dt + 16 * np.finfo(float).eps * max(abs(t[0]), abs(t[-1]))
        if not dt > 0 or grid_deviation(t, dt) > tol:
            raise SettingsError(
                "ISO 8608 synthesis needs a uniform, increasing time grid (FFT); "
                "use t = t0 + np.arange(N) * dt or synthesize(duration, sample_rate)"
            )
        u = self.speed
        f_lo, f_hi = self.band[0] * u, self.band[1] * u
        nyquist = 0.5 / dt
        if f_hi > nyquist * (1 + EDGE_RTOL):
            raise SettingsError(
                f"ISO 8608 band top n2 u = {self.band[1]:g} cycles/m x {u:g} m/s = {f_hi:.4g} Hz "
                f"is above the Nyquist frequency {nyquist:.4g} Hz (dt = {dt:.4g} s); "
                f"use a sample rate of at least {2 * f_hi:.4g} Hz or lower the band's n2"
            )
        m = synthesis_length(n)
        df = 1.0 / (m * dt)  # f_k = k df, as scipy.fft.rfftfreq(m, dt)
        k_lo, k_hi = band_bins(f_lo * (1 - EDGE_RTOL), f_hi * (1 + EDGE_RTOL), df, (m - 1) // 2)
        if k_hi < k_lo:
            raise SettingsError(
                f"the record ({n * dt:.4g} s) has no frequency bin in the ISO band "
                f"{f_lo:.4g}-{f_hi:.4g} Hz (bin spacing {df:.4g} Hz); use a longer record"
            )
        # φ_k: the k-th value of the seeded stream, k = 0 … k_hi (the bins above are empty)
        phase = np.random.default_rng(self.seed).uniform(0.0, 2.0 * np.pi, k_hi + 1)[k_lo:]
        amp = np.sqrt(2.0 * iso8608_psd_temporal(np.arange(k_lo, k_hi + 1) * df, self.road_class, u) * df)
        # irfft: x_j = (1/M) Σ' X_k e^{2πi kj/M}; X_k = (M/2) A_k e^{iφ_k} gives Σ A_k cos(2π f_k t_j + φ_k)
        spectrum = np.zeros(m // 2 + 1, dtype=complex)
        spectrum[k_lo : k_hi + 1] = 0.5 * m * amp * np.exp(1j * phase)
        import scipy.fft

        return scipy.fft.irfft(spectrum, n=m, overwrite_x=True)[:n]

    def synthesize(self, duration: float, sample_rate: float) -> tuple[np.ndarray, np.ndarray]:
        """``(t, x_g)``: ``t = arange(N) / sample_rate`` [s], ``N = round(duration · sample_rate)``."""
        d = check_number("duration", duration, lo=0.0, strict=True, unit="s")
        fs = check_number("sample_rate", sample_rate, lo=0.0, strict=True, unit="Hz")
        n = int(round(d * fs))
        if n < 2:
            raise SettingsError(f"duration {d:g} s at {fs:g} Hz gives {n} samples; use at least 2 samples")
        t = np.arange(n) / fs
        return t, self.sample(t)

    def describe(self) -> str:
        band = "" if self.band == ISO_BAND else f", band {self.band[0]:g}-{self.band[1]:g} cycles/m"
        return f"ISO 8608 class {self.road_class} at {self.speed:.4g} m/s (seed {self.seed}){band}"
