"""A measured road profile (distance, height) read from arrays or a CSV file (theory §2)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from regensus.errors import InputFileError, SettingsError
from regensus.files import read_numeric_csv
from regensus.roads.base import Road
from regensus.roads.checks import MAX_AMPLITUDE_M, MAX_SPEED_M_S, check_number, check_times, check_window


def profile_arrays(distance, height) -> tuple[np.ndarray, np.ndarray]:
    """Validated read-only (distance [m], height [m]) arrays; raises SettingsError."""
    try:
        d = np.array(distance, dtype=float)
        h = np.array(height, dtype=float)
    except (TypeError, ValueError):
        raise SettingsError("profile distance and height must be numeric arrays in metres") from None
    if d.ndim != 1 or h.ndim != 1 or d.size != h.size or d.size < 2:
        raise SettingsError(
            f"profile distance and height must be 1-D of the same length >= 2, got shapes {d.shape} and {h.shape}"
        )
    if not (np.all(np.isfinite(d)) and np.all(np.isfinite(h))):
        k = int(np.argmax(~(np.isfinite(d) & np.isfinite(h))))
        raise SettingsError(f"profile has a NaN or infinite value at row {k}; remove or fill that point")
    step = np.diff(d)
    if np.any(step <= 0):
        k = int(np.argmax(step <= 0)) + 1
        raise SettingsError(
            f"profile distance must be strictly increasing, but row {k} ({d[k]:g} m) follows "
            f"{d[k - 1]:g} m; sort the points and remove duplicates"
        )
    d.setflags(write=False)
    h.setflags(write=False)
    return d, h


#: largest profile file read into memory [bytes]
MAX_PROFILE_BYTES = 256 * 2**20


@dataclass(frozen=True, eq=False)
class Profile(Road):
    """Measured road profile crossed at constant speed (theory §2).

    ``x_g(t) = interp(u t; distance, height)`` (linear), distance [m] strictly
    increasing, height [m], speed u [m/s] > 0. Defined for
    ``distance[0] <= u t <= distance[-1]``. ``source`` names the data in reports.
    """

    distance: np.ndarray
    height: np.ndarray
    speed: float
    source: str = field(default="")

    def __post_init__(self):
        d, h = profile_arrays(self.distance, self.height)
        object.__setattr__(self, "distance", d)
        object.__setattr__(self, "height", h)
        object.__setattr__(self, "speed", check_number("Profile speed", self.speed, lo=0.0, strict=True, unit="m/s"))

    @classmethod
    def from_csv(cls, path, speed: float) -> Profile:
        """Read two columns distance [m], height [m] by the rules of :func:`regensus.files.read_numeric_csv`
        (UTF-8 with or without a byte-order mark; comma, semicolon or whitespace separated; ``#`` starts a
        comment; a first line without numbers is a header)."""
        speed = check_number("Profile speed", speed, lo=0.0, strict=True, unit="m/s")
        names = "distance [m], height [m]; distance, left, right for a vehicle"
        table = read_numeric_csv(path, "road profile", (2, 3), names, MAX_PROFILE_BYTES)
        p = Path(path)
        if table.data.shape[1] == 3:
            raise InputFileError(
                f"road profile {str(p)!r} has 3 columns (distance, left, right): this one-track road (a quarter car, "
                "the IRI) takes 2, distance [m], height [m]; give one track, or a vehicle preset for two tracks"
            )
        try:
            d, h = profile_arrays(table.data[:, 0], table.data[:, 1])
        except SettingsError as exc:
            raise InputFileError(f"road profile {str(p)!r}: {exc} (data rows counted from 0)") from None
        return cls(d, h, speed, source=str(p))

    @property
    def max_frequency(self) -> float:
        """Highest frequency the samples can carry at speed u [Hz]: ``u / (2 min Δd)`` (their Nyquist limit)."""
        return self.speed / (2.0 * float(np.min(np.diff(self.distance))))

    @property
    def amplitude_m(self) -> float:
        """Half the profile's peak-to-peak height [m] (an elevation offset does not count)."""
        return 0.5 * float(np.ptp(self.height))

    def check_bounds(self) -> None:
        """The speed and the height variation (:attr:`amplitude_m`, an elevation offset does not count);
        :attr:`max_frequency` is the samples' Nyquist limit, not the road's content, so it is not bounded."""
        check_number(f"the speed of the {self.describe()}", self.speed, unit="m/s", hi=MAX_SPEED_M_S)
        check_number(
            f"half the peak-to-peak height of the {self.describe()}", self.amplitude_m, unit="m", hi=MAX_AMPLITUDE_M
        )

    @property
    def duration(self) -> float:
        """Time [s] at which the profile's end is reached, ``distance[-1] / u``."""
        return float(self.distance[-1]) / self.speed

    def sample(self, t) -> np.ndarray:
        """``x_g = interp(u t; distance, height)`` [m] at ``t`` [s]."""
        t = check_window(
            check_times(t),
            float(self.distance[0]) / self.speed,
            self.duration,
            f"this profile ({self.distance[0]:g}-{self.distance[-1]:g} m at {self.speed:g} m/s)",
        )
        return np.interp(self.speed * t, self.distance, self.height)

    def describe(self) -> str:
        src = f" {self.source}" if self.source else ""
        return (
            f"measured profile{src} ({self.distance.size} points, {self.distance[0]:g}-{self.distance[-1]:g} m) "
            f"at {self.speed:.4g} m/s"
        )


def one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split()).rstrip(".")
