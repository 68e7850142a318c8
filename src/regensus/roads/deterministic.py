"""Closed-form road excitations (theory §2): sine, stepped-sine sweep, chirp, bump / pothole."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from regensus.errors import SettingsError
from regensus.roads.base import Road
from regensus.roads.checks import MAX_SPEED_M_S, check_number, check_times, check_window


@dataclass(frozen=True)
class Sine(Road):
    """Sinusoid ``x_g = A sin(2π f t + φ)`` [m] (theory §2).

    amplitude A [m] >= 0, frequency f [Hz] > 0, phase φ [rad].
    """

    amplitude: float
    frequency: float
    phase: float = 0.0

    def __post_init__(self):
        object.__setattr__(
            self,
            "amplitude",
            check_number(
                "Sine amplitude",
                self.amplitude,
                lo=0.0,
                unit="m",
                hint="pass A >= 0 m (use phase=pi to invert the sine)",
            ),
        )
        object.__setattr__(
            self, "frequency", check_number("Sine frequency", self.frequency, lo=0.0, strict=True, unit="Hz")
        )
        object.__setattr__(self, "phase", check_number("Sine phase", self.phase, unit="rad"))

    @property
    def dominant_frequency(self) -> float:
        return self.frequency

    @property
    def max_frequency(self) -> float:
        return self.frequency

    @property
    def amplitude_m(self) -> float:
        return self.amplitude

    def sample(self, t) -> np.ndarray:
        """``x_g = A sin(2π f t + φ)`` [m] at ``t`` [s]."""
        t = check_times(t)
        return self.amplitude * np.sin(2.0 * np.pi * self.frequency * t + self.phase)

    def describe(self) -> str:
        ph = f", phase {self.phase:.4g} rad" if self.phase else ""
        return f"sine {self.frequency:.4g} Hz, amplitude {self.amplitude * 1e3:.4g} mm{ph}"


@dataclass(frozen=True)
class SteppedSine(Road):
    """Stepped-sine sweep: sinusoids played one after another (theory §2, study B bench).

    ``segments`` is a tuple of (frequency [Hz], amplitude [m], duration [s]).
    In segment k, starting at ``T_k = Σ_{j<k} duration_j``,
    ``x_g = A_k sin(2π f_k (t − T_k))``. Every duration must be a whole number
    of half-periods (``2 f_k duration_k`` an integer), so each segment ends at
    x_g = 0 and x_g is continuous. Defined for 0 <= t <= duration.
    """

    segments: tuple[tuple[float, float, float], ...]

    def __post_init__(self):
        try:
            seg = np.asarray(self.segments, dtype=float)
        except (TypeError, ValueError):
            seg = None
        if seg is None or seg.ndim != 2 or seg.shape[0] < 1 or seg.shape[1] != 3:
            raise SettingsError(
                "SteppedSine segments must be a non-empty sequence of "
                "(frequency Hz, amplitude m, duration s) triples; "
                "e.g. ((1.0, 0.015, 5.0), (2.0, 0.015, 5.0))"
            )
        if not np.all(np.isfinite(seg)):
            raise SettingsError("SteppedSine segments contain NaN or infinite values; pass finite numbers")
        f, a, d = seg.T
        for name, bad, rule in (
            ("frequency", f <= 0, "> 0 Hz"),
            ("amplitude", a < 0, ">= 0 m"),
            ("duration", d <= 0, "> 0 s"),
        ):
            if bad.any():
                k = int(np.argmax(bad))
                raise SettingsError(
                    f"SteppedSine segment {k} {name} must be {rule}, got {seg[k].tolist()}; fix that segment"
                )
        halves = 2.0 * f * d
        off = np.abs(halves - np.rint(halves)) > 1e-9 * np.maximum(1.0, halves)
        if off.any():
            k = int(np.argmax(off))
            ok = np.maximum(1.0, np.rint(halves[k])) / (2.0 * f[k])
            raise SettingsError(
                f"SteppedSine segment {k} duration {d[k]:g} s at {f[k]:g} Hz is not a whole "
                f"number of half-periods, so x_g would jump at its end; use {ok:g} s"
            )
        object.__setattr__(self, "segments", tuple(map(tuple, seg.tolist())))

    @classmethod
    def study_b_bench(cls, step_duration: float = 5.0) -> SteppedSine:
        """Study B bench sweep (theory §2): 0.5, 1, 2, …, 7 Hz at 15 mm; 8, 9, …, 15 Hz at 5 mm.

        Each step lasts ``step_duration`` [s], rounded to the nearest whole
        number of half-periods of its frequency (at least one); exact for an
        integer ``step_duration``.
        """
        sd = check_number("step_duration", step_duration, lo=0.0, strict=True, unit="s")
        f = np.array([0.5, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15], dtype=float)
        a = np.where(f <= 7.0, 15e-3, 5e-3)
        d = np.maximum(1.0, np.floor(2.0 * f * sd + 0.5)) / (2.0 * f)
        return cls(tuple(map(tuple, np.column_stack([f, a, d]).tolist())))

    @property
    def _columns(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        f, a, d = np.asarray(self.segments, dtype=float).T
        starts = np.concatenate([[0.0], np.cumsum(d)[:-1]])
        return f, a, d, starts

    @property
    def duration(self) -> float:
        """Total sweep duration [s] = Σ durations."""
        return float(np.sum(np.asarray(self.segments)[:, 2]))

    @property
    def max_frequency(self) -> float:
        return float(np.max(np.asarray(self.segments)[:, 0]))

    @property
    def amplitude_m(self) -> float:
        return float(np.max(np.asarray(self.segments)[:, 1]))

    def segment_at(self, t) -> np.ndarray:
        """Index of the segment each time ``t`` [s] falls in (a boundary belongs to the later one)."""
        t = check_window(check_times(t), 0.0, self.duration, "this stepped-sine sweep")
        _, _, _, starts = self._columns
        return np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(self.segments) - 1)

    def sample(self, t) -> np.ndarray:
        """``x_g = A_k sin(2π f_k (t − T_k))`` [m] in segment k at ``t`` [s]."""
        t = check_window(check_times(t), 0.0, self.duration, "this stepped-sine sweep")
        f, a, _, starts = self._columns
        k = self.segment_at(t)
        return a[k] * np.sin(2.0 * np.pi * f[k] * (t - starts[k]))

    def describe(self) -> str:
        f = np.asarray(self.segments)[:, 0]
        return f"stepped sine, {f.size} steps {f.min():.4g}-{f.max():.4g} Hz, {self.duration:.4g} s in total"


@dataclass(frozen=True)
class Chirp(Road):
    """Swept sine ``x_g = A sin φ(t)`` [m] for 0 <= t <= duration (theory §2), via scipy.signal.chirp.

    linear: ``φ = 2π (f0 t + (f1 − f0) t² / (2T))``;
    logarithmic: ``φ = 2π f0 T (r^(t/T) − 1) / ln r``, ``r = f1 / f0``.
    """

    amplitude: float
    f_start: float
    f_end: float
    duration: float
    method: str = "linear"

    def __post_init__(self):
        object.__setattr__(self, "amplitude", check_number("Chirp amplitude", self.amplitude, lo=0.0, unit="m"))
        object.__setattr__(self, "f_start", check_number("Chirp f_start", self.f_start, lo=0.0, strict=True, unit="Hz"))
        object.__setattr__(self, "f_end", check_number("Chirp f_end", self.f_end, lo=0.0, strict=True, unit="Hz"))
        object.__setattr__(
            self, "duration", check_number("Chirp duration", self.duration, lo=0.0, strict=True, unit="s")
        )
        m = self.method.strip().lower() if isinstance(self.method, str) else None
        if m not in ("linear", "logarithmic"):
            raise SettingsError(f"Chirp method must be 'linear' or 'logarithmic', got {self.method!r}")
        object.__setattr__(self, "method", m)

    @property
    def max_frequency(self) -> float:
        return max(self.f_start, self.f_end)

    @property
    def amplitude_m(self) -> float:
        return self.amplitude

    def sample(self, t) -> np.ndarray:
        """``x_g = A sin φ(t)`` [m] at ``t`` [s] in [0, duration]."""
        t = check_window(check_times(t), 0.0, self.duration, "this chirp")
        import scipy.signal  # here, not at import: scipy.signal costs ~0.5 s of start-up for every command

        return self.amplitude * scipy.signal.chirp(
            t, f0=self.f_start, t1=self.duration, f1=self.f_end, method=self.method, phi=-90.0
        )

    def describe(self) -> str:
        return (
            f"{self.method} chirp {self.f_start:.4g}-{self.f_end:.4g} Hz over {self.duration:.4g} s, "
            f"amplitude {self.amplitude * 1e3:.4g} mm"
        )


@dataclass(frozen=True)
class Bump(Road):
    """Raised-cosine bump (or pothole, height < 0) crossed at constant speed (theory §2).

    ``x_g = h/2 (1 − cos(2π u (t − t0) / L))`` for ``0 <= u (t − t0) <= L``,
    0 elsewhere. height h [m], length L [m] > 0, speed u [m/s] > 0, start_time t0 [s].
    """

    height: float
    length: float
    speed: float
    start_time: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "height", check_number("Bump height", self.height, unit="m"))
        object.__setattr__(self, "length", check_number("Bump length", self.length, lo=0.0, strict=True, unit="m"))
        object.__setattr__(self, "speed", check_number("Bump speed", self.speed, lo=0.0, strict=True, unit="m/s"))
        object.__setattr__(self, "start_time", check_number("Bump start_time", self.start_time, unit="s"))

    @property
    def amplitude_m(self) -> float:
        return abs(self.height)

    @property
    def max_frequency(self) -> float:
        """``2 u / L`` [Hz]: the end of the main lobe of the raised cosine's spectrum (its first zero, for a
        crossing of ``T = L / u``), so that a run's Nyquist check asks for at least 4 samples per crossing; a
        shorter bump would fall between the samples and be missed."""
        return 2.0 * self.speed / self.length

    def check_bounds(self) -> None:
        check_number(f"the speed of the {self.describe()}", self.speed, unit="m/s", hi=MAX_SPEED_M_S)
        super().check_bounds()

    def sample(self, t) -> np.ndarray:
        """``x_g = h/2 (1 − cos(2π s / L))`` [m], ``s = u (t − t0)`` in [0, L], else 0."""
        s = self.speed * (check_times(t) - self.start_time)
        inside = (s >= 0.0) & (s <= self.length)
        return np.where(inside, 0.5 * self.height * (1.0 - np.cos(2.0 * np.pi * s / self.length)), 0.0)

    def describe(self) -> str:
        kind = "pothole" if self.height < 0 else "bump"
        return (
            f"{kind} {abs(self.height) * 1e3:.4g} mm x {self.length:.4g} m at {self.speed:.4g} m/s "
            f"from t = {self.start_time:.4g} s"
        )


# --------------------------------------------------------------------------- ISO 8608 road
