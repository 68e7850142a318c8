"""ISO 8608 random road (theory §2): one-sided displacement PSD, band variance, seeded synthesis.

``G_d(n) = G_d(n0) (n / n0)^-2`` [m^3], ``n0 = 0.1`` cycles/m; at speed ``u``
[m/s] the temporal frequency is ``f = n u`` and ``G_d(f) = G_d(n = f/u) / u``
[m^2/Hz]. Time histories are made by harmonic superposition with random
phases, evaluated with one inverse FFT (see :meth:`ISO8608Road.sample`).
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass

import numpy as np
import scipy.fft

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


def iso8608_variance(road_class: str, band=ISO_BAND) -> float:
    """Profile variance [m^2] of ISO 8608 class ``road_class`` over ``band`` [cycles/m].

    ``σ² = ∫_{n1}^{n2} G_d(n) dn = G_d(n0) n0² (1/n1 − 1/n2)`` (theory §2).
    """
    g0 = ISO_CLASSES[check_road_class(road_class)]
    n1, n2 = check_band(band)
    return g0 * N0**2 * (1.0 / n1 - 1.0 / n2)


@dataclass(frozen=True)
class ISO8608Road(Road):
    """Seeded ISO 8608 random road at constant speed (theory §2).

    road_class "A".."H" (lower case accepted), speed u [m/s] > 0, seed >= 0,
    band (n1, n2) [cycles/m] the spatial band synthesised.
    """

    road_class: str
    speed: float
    seed: int = 0
    band: tuple[float, float] = ISO_BAND

    def __post_init__(self):
        object.__setattr__(self, "road_class", check_road_class(self.road_class))
        object.__setattr__(
            self, "speed", check_number("ISO8608Road speed", self.speed, lo=0.0, strict=True, unit="m/s")
        )
        if isinstance(self.seed, bool) or not isinstance(self.seed, numbers.Integral) or self.seed < 0:
            raise SettingsError(f"ISO8608Road seed must be an integer >= 0, got {self.seed!r}")
        object.__setattr__(self, "seed", int(self.seed))
        object.__setattr__(self, "band", check_band(self.band))

    @property
    def max_frequency(self) -> float:
        """Top of the temporal band ``n2 u`` [Hz]."""
        return self.band[1] * self.speed

    def check_bounds(self) -> None:
        check_number(f"the speed of the {self.describe()}", self.speed, unit="m/s", hi=MAX_SPEED_M_S)
        super().check_bounds()

    @property
    def variance(self) -> float:
        """Target variance over the band [m^2] (:func:`iso8608_variance`)."""
        return iso8608_variance(self.road_class, self.band)

    def sample(self, t) -> np.ndarray:
        """Road displacement x_g [m] on the uniform grid ``t`` [s] (N samples, spacing dt).

        Harmonic superposition ``x_j = Σ_k A_k cos(2π f_k j dt + φ_k)`` with
        ``f_k = k / (N dt)``, ``A_k = sqrt(2 G_d(f_k) Δf)``, ``Δf = 1/(N dt)``,
        for ``n1 u <= f_k <= n2 u`` (``A_k = 0`` elsewhere, and at the DC and
        Nyquist bins), ``φ_k`` uniform on [0, 2π) from
        ``np.random.default_rng(seed)``; computed as one ``irfft``. x is
        periodic over ``N dt``, its one-sided periodogram equals ``G_d(f_k)``
        at every in-band bin, and it depends only on (class, speed, seed, band,
        N, dt), not on ``t[0]``. The record length sets the lowest frequency
        represented, ``1/(N dt)``.
        """
        t = check_times(t)
        if t.ndim != 1 or t.size < 2:
            raise SettingsError(
                "ISO 8608 synthesis needs a 1-D uniform time grid of at least 2 samples; "
                "use synthesize(duration, sample_rate)"
            )
        n = t.size
        dt = (t[-1] - t[0]) / (n - 1)
        ideal = t[0] + dt * np.arange(n)
        if not dt > 0 or np.max(np.abs(t - ideal)) > GRID_RTOL * dt + 16 * np.finfo(float).eps * np.max(np.abs(t)):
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
        freq = scipy.fft.rfftfreq(n, dt)
        df = 1.0 / (n * dt)
        k = np.arange(freq.size)
        inband = (freq >= f_lo * (1 - EDGE_RTOL)) & (freq <= f_hi * (1 + EDGE_RTOL)) & (k > 0) & (2 * k != n)
        if not inband.any():
            raise SettingsError(
                f"the record ({n * dt:.4g} s) has no frequency bin in the ISO band "
                f"{f_lo:.4g}-{f_hi:.4g} Hz (bin spacing {df:.4g} Hz); use a longer record"
            )
        g = np.zeros_like(freq)
        g[inband] = iso8608_psd_temporal(freq[inband], self.road_class, u)
        amp = np.sqrt(2.0 * g * df)
        phase = np.random.default_rng(self.seed).uniform(0.0, 2.0 * np.pi, freq.size)
        # irfft: x_j = (1/N) Σ' X_k e^{2πi kj/N}; X_k = (N/2) A_k e^{iφ_k} gives Σ A_k cos(2π f_k t_j + φ_k)
        return scipy.fft.irfft(0.5 * n * amp * np.exp(1j * phase), n=n)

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
