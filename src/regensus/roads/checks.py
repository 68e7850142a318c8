"""Checks shared by the roads: numbers, time grids and windows (one-line :class:`~regensus.errors.SettingsError`)."""

from __future__ import annotations

import math
import numbers
import re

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


#: Fraction of the power at the key frequency the first-order hold of the samples may lose before a run warns [-]
FOH_POWER_LOSS_WARN = 0.01
#: How a run's sample rate is set, named by the refusal when no more specific option is given
SAMPLE_RATE_OPTION = "--sample-rate (sample_rate_hz in Python and in sweep files)"


def check_sample_rate(
    sample_rate_hz: float,
    max_frequency_hz: float | None,
    what: str,
    option: str = SAMPLE_RATE_OPTION,
    *,
    key_frequency_hz: float | None = None,
    sine: bool = False,
) -> float:
    """The one sample-rate check of every time-domain run (``simulate``, routes, time-domain sweeps; theory §8.1).

    Refuses (:class:`SettingsError`, one line naming the rate needed and ``option``) a rate whose Nyquist
    frequency lies below the road's highest frequency ``max_frequency_hz`` [Hz] (None: unknown, not checked).
    Warns (:class:`~regensus.errors.PlausibilityWarning`) when the first-order hold of the samples keeps less
    than ``1 − FOH_POWER_LOSS_WARN`` of the power at ``key_frequency_hz`` [Hz]: the hold's triangle kernel has the
    transfer function sinc²(f/fs), so a mean power at f scales by sinc⁴(f/fs). ``key_frequency_hz`` is a sine's
    frequency (``sine=True``) or, for a broadband road, where the harvest is made (the wheel hop, capped at the
    road's top). Returns the sample rate as a float.
    """
    fs = check_number("sample rate", sample_rate_hz, lo=0.0, strict=True, unit="Hz")
    if max_frequency_hz is not None and max_frequency_hz > fs / 2 * (1.0 + GRID_RTOL):  # rounding of the grid
        raise SettingsError(
            f"{what}: the road has content up to {max_frequency_hz:.4g} Hz, above the Nyquist frequency "
            f"{fs / 2:.4g} Hz: use a sample rate of at least {ceil_digits(2 * max_frequency_hz)} Hz: set {option}"
        )
    f = key_frequency_hz
    if f is not None and max_frequency_hz is not None and not sine:
        f = min(f, max_frequency_hz)
    if f is not None and math.isfinite(f) and f > 0:
        kept = float(np.sinc(f / fs)) ** 4
        if kept < 1.0 - FOH_POWER_LOSS_WARN:
            from regensus.checks import plausibility

            power = "the sine's power" if sine else f"the power near {f:.3g} Hz (the wheel hop)"
            plausibility(
                f"{what}: {fs / f:.3g} samples per period; the piecewise-linear road keeps about {kept:.1%} of "
                f"{power} (sinc⁴(f/fs)): raise the sample rate to at least {math.ceil(f / FOH_KEEP_X):.0f} Hz: "
                f"set {option}"
            )
    return fs


def ceil_digits(x: float, digits: int = 4) -> str:
    """``x`` > 0 rounded up to ``digits`` significant digits, as text (a rate named as needed is never too low)."""
    e = math.floor(math.log10(x)) - digits + 1
    return f"{math.ceil(x / 10.0**e * (1 - 1e-12)) * 10.0**e:.10g}"


def _foh_keep_x() -> float:
    """``x = f/fs`` at which sinc⁴(x) = 1 − :data:`FOH_POWER_LOSS_WARN` (bisection; sinc⁴ falls on [0, 0.5])."""
    lo, hi = 0.0, 0.5
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if float(np.sinc(mid)) ** 4 > 1.0 - FOH_POWER_LOSS_WARN else (lo, mid)
    return lo


#: ``f/fs`` at which the first-order hold keeps 1 − :data:`FOH_POWER_LOSS_WARN` of the power (≈ 1/25.7)
FOH_KEEP_X = _foh_keep_x()


# --------------------------------------------------------------------------- ISO 8608 PSD


#: a bare speed above this [m/s] (252 km/h) looks like km/h typed without its suffix: a warning says how it is read
KMH_LOOKALIKE_M_S = 70.0
#: a plain decimal number (ASCII digits, optional sign, fraction and exponent)
_PLAIN_NUMBER = re.compile(r"[+-]?(?:\d+\.?\d*|\.\d+)(?:e[+-]?\d+)?", re.ASCII)
#: unit suffixes a speed string may carry → factor to m/s (a bare number is in m/s)
_SPEED_UNITS: tuple[tuple[str, float], ...] = (("km/h", 1.0 / 3.6), ("kmh", 1.0 / 3.6), ("m/s", 1.0), ("m_s", 1.0))


def parse_speed(text, what: str = "--speed") -> float:
    """A vehicle speed [m/s] from a CLI string: a bare number is in m/s (``16.667``), a number with the suffix
    ``kmh`` (or ``km/h``) in km/h (``60kmh`` = 16.6667 m/s), ``m/s`` may be written out. The one parser of every
    speed option and road string (theory §2).

    Raises
    ------
    SettingsError
        For a string that is not such a speed, or a speed that is not finite, > 0 and <= :data:`MAX_SPEED_M_S`.
    """
    raw = str(text).strip()
    s = raw.lower()
    factor, bare = 1.0, True
    for suffix, f in _SPEED_UNITS:
        if s.endswith(suffix):
            s, factor, bare = s[: -len(suffix)].rstrip(), f, False  # "60 kmh": one space before the unit
            break
    value = float(s) if _PLAIN_NUMBER.fullmatch(s) or s.lstrip("+-") in ("inf", "infinity", "nan") else None
    if value is None:
        raise SettingsError(
            f"{what} {raw[:40]!r} is not a number: give a speed in m/s (e.g. 16.667) or in km/h with the suffix "
            "kmh (e.g. 60kmh)"
        )
    u = value * factor  # float() alone would also take "1_0" and "６０"
    if not math.isfinite(u):
        raise SettingsError(f"{what} must be finite, got {raw[:40]!r}; give a speed such as 16.667 (m/s) or 60kmh")
    if not u > 0:
        raise SettingsError(f"{what} must be > 0 m/s, got {raw[:40]!r}; e.g. 16.667 (m/s) or 60kmh")
    if u > MAX_SPEED_M_S:
        raise SettingsError(
            f"{what} must be <= {MAX_SPEED_M_S:g} m/s, got {raw[:40]!r}: {beyond(MAX_SPEED_M_S, 'm/s')}"
        )
    if bare and u > KMH_LOOKALIKE_M_S:
        import warnings

        from regensus.errors import PlausibilityWarning

        warnings.warn(
            f"{what} {raw} is read as {u:g} m/s ({u * 3.6:.4g} km/h): a bare speed is in m/s; for km/h write {raw}kmh",
            PlausibilityWarning,
            stacklevel=2,
        )
    return u


def parse_speeds(text, what: str = "--speeds") -> list[float]:
    """Comma-separated speeds [m/s] (:func:`parse_speed`; ``16.667,20`` or ``36kmh,72kmh``)."""
    items = [x.strip() for x in str(text).split(",")]
    if not any(items):
        raise SettingsError(f"{what} is empty: give comma-separated speeds in m/s (e.g. 10,20) or km/h (36kmh,72kmh)")
    if not all(items):
        raise SettingsError(f"{what} has an empty entry in {str(text)[:60]!r}: give speeds separated by single commas")
    return [parse_speed(x, what) for x in items]
