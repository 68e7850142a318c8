"""Checks shared by the roads: numbers, time grids and windows (one-line :class:`~regensus.errors.SettingsError`)."""

from __future__ import annotations

import math
import numbers

import numpy as np

from regensus.errors import SettingsError

# Relative tolerances for "same time" comparisons on float grids.
GRID_RTOL = 1e-9
EDGE_RTOL = 1e-12

# Upper bounds of the inputs of the linear analyses (theory §8.10). Beyond them an input can only be a
# unit slip or a typo, and the results would leave floating point; plausibility warnings start far below.
#: Highest excitation frequency [Hz] of a road or damper-test input: a road vehicle's top speed
#: (:data:`MAX_SPEED_M_S`) over the shortest wavelength a tire transmits (its contact patch, ~0.1 m)
#: is well under 1.5 kHz; above, the point-contact quarter car does not apply.
MAX_FREQUENCY_HZ = 1000.0
#: Largest road displacement or stroke amplitude [m]: 30 times the largest plausible road feature
#: (0.3 m, where the plausibility warning starts); 8 mm typed as 8 still runs (and warns).
MAX_AMPLITUDE_M = 10.0
#: Highest vehicle speed [m/s] (540 km/h): above any rubber-tired vehicle (the production-car record is
#: ~ 135 m/s); the plausibility warning starts at 83.4 m/s (300 km/h).
MAX_SPEED_M_S = 150.0


def float_array(name: str, value) -> np.ndarray:
    """``value`` as a float array, or a one-line :class:`SettingsError` (no copy when it already is one)."""
    if isinstance(value, (str, bytes)) or value is None:
        raise SettingsError(f"{name} must be an array of numbers, got {value!r}")
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise SettingsError(f"{name} must be an array of numbers, got {type(value).__name__}") from None


def check_number(
    name: str,
    value,
    *,
    lo: float | None = None,
    strict: bool = False,
    unit: str = "",
    hint: str = "",
    hi: float | None = None,
) -> float:
    """``value`` as a finite float, optionally ``>= lo`` (``> lo`` if strict) and ``<= hi``."""
    u = f" {unit}" if unit else ""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise SettingsError(f"{name} must be a real number{u}, got {value!r}; pass a finite float")
    v = float(value)
    if not math.isfinite(v):
        raise SettingsError(f"{name} must be finite, got {v!r}; pass a finite value{' in ' + unit if unit else ''}")
    if lo is not None and (v < lo or (strict and v == lo)):
        op = ">" if strict else ">="
        fix = hint or f"pass a value {op} {lo:g}{u}"
        raise SettingsError(f"{name} must be {op} {lo:g}{u}, got {v!r}; {fix}")
    if hi is not None and v > hi:
        raise SettingsError(f"{name} must be <= {hi:g}{u}, got {v:g}{u}: {beyond(hi, unit)}")
    return v


def beyond(hi: float, unit: str) -> str:
    """How to fix a value above the bound ``hi`` [unit] (theory §8.10)."""
    if unit == "m":
        return f"amplitudes and heights are in metres (8 mm = 0.008); no road input reaches {hi:g} m"
    if unit == "m/s":
        return f"speeds are in m/s (60 km/h = 16.67); no road vehicle reaches {hi:g} m/s"
    if unit == "Hz":
        return f"frequencies are in Hz; road inputs above {hi:g} Hz are filtered out by the tire"
    return f"pass a value <= {hi:g}"


def check_array(
    name: str, value, *, lo: float | None = None, strict: bool = False, hi: float | None = None, unit: str = ""
):
    """``value`` as a finite float array (any shape), optionally ``>= lo`` (``> lo`` if strict) and ``<= hi``.

    Raises :class:`~regensus.errors.SettingsError` in one line for what cannot be read as numbers
    (strings, ``None``, objects), NaN or inf, and values out of range.
    """
    u = f" {unit}" if unit else ""
    if isinstance(value, (str, bytes)) or value is None:
        raise SettingsError(f"{name} must be a number or an array of numbers{u}, got {value!r}")
    if isinstance(value, (bool, np.bool_)) or np.asarray(value).dtype == bool:
        raise SettingsError(f"{name} must be numbers{u}, got booleans ({value!r:.40}): give values in SI units")
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise SettingsError(f"{name} must be a number or an array of numbers{u}, got {type(value).__name__}") from None
    if not np.all(np.isfinite(a)):
        raise SettingsError(f"{name} must be finite (no NaN or inf){u}")
    if lo is not None and (np.any(a < lo) or (strict and np.any(a == lo))):
        raise SettingsError(f"{name} must be {'>' if strict else '>='} {lo:g}{u}, got {float(np.min(a)):g}")
    if hi is not None and np.any(a > hi):
        raise SettingsError(f"{name} must be <= {hi:g}{u}, got {float(np.max(a)):g}{u}: {beyond(hi, unit)}")
    return a


def check_times(t) -> np.ndarray:
    """Times [s] as a finite float array of dimension 0 or 1."""
    try:
        t = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise SettingsError("t must be an array of times in seconds; pass a 1-D numeric array") from None
    if t.ndim > 1:
        raise SettingsError(f"t must be 1-D, got shape {t.shape}; pass t.ravel() and reshape the result")
    if not np.all(np.isfinite(t)):
        raise SettingsError("t contains NaN or infinite values; pass finite times in seconds")
    return t


def check_window(t: np.ndarray, start: float, end: float, what: str) -> np.ndarray:
    """Raise if any t lies outside [start, end] (with a float tolerance); return t clipped."""
    tol = EDGE_RTOL * max(abs(start), abs(end), end - start)
    if t.size and (t.min() < start - tol or t.max() > end + tol):
        raise SettingsError(
            f"{what} is defined for {start:g} <= t <= {end:g} s, but t spans "
            f"{t.min():g} to {t.max():g} s; sample within that range"
        )
    return np.clip(t, start, end)


# --------------------------------------------------------------------------- ISO 8608 PSD
