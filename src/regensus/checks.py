"""Self-checks every result runs before it is returned, and plausibility warnings.

A result that fails its own check raises :class:`~regensus.errors.ResultCheckError`
(never a printed number); a plausible-but-suspicious result emits a
:class:`~regensus.errors.PlausibilityWarning` through :mod:`warnings`, which the
CLI shows on stderr and lists under ``warnings`` in its JSON.
"""

from __future__ import annotations

import contextlib
import math
import threading
import warnings
from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np

from regensus.errors import PlausibilityWarning, ResultCheckError

#: Gravitational acceleration [m/s²] used for static loads.
G_ACC = 9.81
#: Suspension travel [m] (amplitude, one side) beyond which a passenger-car damper would hit its stops.
TYPICAL_TRAVEL_M = 0.1
#: Road displacement amplitude [m] above which no road profile (bumps included) is plausible.
MAX_PLAUSIBLE_ROAD_AMPLITUDE_M = 0.3
#: Vehicle speed [m/s] above which a road-vehicle result is implausible (≈ 300 km/h).
MAX_PLAUSIBLE_SPEED_M_S = 83.4


def _all_finite(a: np.ndarray) -> bool:
    """Every element finite: min and max of each real part are (NaN propagates, ±inf shows), two reductions
    without a temporary array; complex arrays check both parts, object arrays are refused."""
    if a.dtype.kind in "biu":
        return True
    if a.dtype.kind not in "fc":  # objects, strings, dates: not numbers
        return False
    if a.size == 0:
        return True
    parts = (a.real, a.imag) if a.dtype.kind == "c" else (a,)
    return all(bool(np.isfinite(p.min()) and np.isfinite(p.max())) for p in parts)


def require_finite(values: Mapping[str, Any], what: str) -> None:
    """Raise :class:`ResultCheckError` naming every entry of ``values`` (scalars or arrays) that is not finite."""
    bad = []
    for name, v in values.items():
        if not _all_finite(np.asarray(v)):
            bad.append(name)
    if bad:
        raise ResultCheckError(
            f"{what}: {', '.join(bad)} not finite (NaN or inf): the parameters or settings are beyond what the "
            "model can represent in floating point; bring them back towards physical values"
        )


def require_fraction(name: str, value: float, what: str, tol: float = 1e-9) -> None:
    """Raise :class:`ResultCheckError` if the efficiency or fraction ``value`` is outside [0, 1] (± ``tol``)."""
    if not (math.isfinite(value) and -tol <= value <= 1.0 + tol):
        raise ResultCheckError(f"{what}: {name} = {value:.6g} is outside [0, 1]")


def require_residual(relative_residual: float, bound: float, what: str, fix: str = "") -> None:
    """Raise :class:`ResultCheckError` if the energy ledger's relative residual exceeds ``bound``."""
    if not (math.isfinite(relative_residual) and relative_residual <= bound):
        hint = f": {fix}" if fix else ""
        raise ResultCheckError(
            f"{what}: the energy balance does not close (relative residual {relative_residual:.3g} > {bound:.0e}){hint}"
        )


#: per thread: the (list, set of its messages) of each :func:`collected_plausibility` block, innermost last
_COLLECTORS = threading.local()


@contextlib.contextmanager
def collected_plausibility() -> Iterator[list[str]]:
    """Collect the plausibility warnings this thread raises inside the block, instead of emitting them.

    Yields a list that receives each message once, in the order first raised (an inner block collects its
    own). Unlike :class:`warnings.catch_warnings`, which swaps process-wide state, this is per thread and
    ignores the warning filters, so every task of a multi-threaded Dask worker gets exactly its own warnings,
    however often the process raised the same one before (how a sweep chunk carries its warnings back).
    """
    stack = _COLLECTORS.__dict__.setdefault("stack", [])
    got: list[str] = []
    stack.append((got, set()))
    try:
        yield got
    finally:
        stack.pop()


#: per thread: the designs named by the :func:`warnings_about` blocks open, innermost last
_SUBJECTS = threading.local()


@contextlib.contextmanager
def warnings_about(design: str) -> Iterator[None]:
    """Name the design every plausibility warning raised in the block is about: ``design: message``.

    Set once where the design is known (a command's ``--preset``, a study's label for each of its cars, a law's
    label), so that two designs warning alike ("class D … the tire leaves the road") are told apart, on stderr
    and in the JSON ``warnings`` list alike. An inner block names its own design instead of the outer one (a
    study's baseline inside a command run on ``--preset``); a message that already starts with the design is
    left as it is; an empty ``design`` names none. Per thread, as :func:`collected_plausibility`.
    """
    stack = _SUBJECTS.__dict__.setdefault("stack", [])
    stack.append(str(design))
    try:
        yield
    finally:
        stack.pop()


def designs_named() -> tuple[str, ...]:
    """The designs of the :func:`warnings_about` blocks open in this thread, outermost first (a warning's text
    need not name one of them again)."""
    return tuple(getattr(_SUBJECTS, "stack", ()))


def about_design(message: str) -> str:
    """``message`` prefixed with the design of the innermost :func:`warnings_about` block (if any, and if the
    message does not start with it already)."""
    stack = getattr(_SUBJECTS, "stack", None)
    design = stack[-1] if stack else ""
    if not design or message == design or message.startswith((f"{design}:", f"{design},", f"{design} ")):
        return message
    return f"{design}: {message}"


def strip_design(message: str) -> str:
    """``message`` without the design :func:`about_design` put in front (for a caller that catches a warning and
    raises it again with more context, which :func:`plausibility` names after the design once more)."""
    stack = getattr(_SUBJECTS, "stack", None)
    design = stack[-1] if stack else ""
    return message[len(design) + 2 :] if design and message.startswith(f"{design}: ") else message


def plausibility(message: str) -> None:
    """Emit a :class:`PlausibilityWarning` (shown by the CLI as ``warning: message``), or add it to the list of
    the innermost :func:`collected_plausibility` block of this thread; either way named after the design of the
    innermost :func:`warnings_about` block."""
    message = about_design(message)
    stack = getattr(_COLLECTORS, "stack", None)
    if stack:
        got, seen = stack[-1]
        if message not in seen:
            seen.add(message)
            got.append(message)
        return
    warnings.warn(message, PlausibilityWarning, stacklevel=3)


def check_tire_contact(peak_dynamic_tire_load_n: float, static_load_n: float, what: str) -> None:
    """Warn when the dynamic tire load exceeds the static load: the tire would leave the road,
    which the linear (bonded-tire) model does not represent."""
    if static_load_n > 0 and peak_dynamic_tire_load_n > static_load_n:
        plausibility(
            f"{what}: the dynamic tire load ({peak_dynamic_tire_load_n:.4g} N) exceeds the static load "
            f"({static_load_n:.4g} N): the tire leaves the road, where the linear model no longer holds"
        )


def check_gaussian_response(
    what: str,
    tire_load_rms_n: Mapping[str, float],
    static_load_n: Mapping[str, float],
    stroke_rms_m: Mapping[str, float],
) -> None:
    """The plausibility warnings of a random-road (Gaussian) response, one per car and road (theory §8.10).

    The corner whose 3σ dynamic tire load (the probable peak of a Gaussian load) is the largest share of its
    static load warns when it exceeds it, with the Gaussian probability ½ erfc(F_static / σ√2) that the tire
    leaves the road; the corner with the largest 3σ stroke warns beyond :data:`TYPICAL_TRAVEL_M`. Corners are
    named unless there is one. Shared by ``random``, routes' ISO segments and the vehicle study.
    """
    one = len(tire_load_rms_n) == 1

    def where(c: str, part: str = "") -> str:
        at = what if one else f"{what}, corner {c}"
        return f"{at} ({part})" if part else at

    c = max(tire_load_rms_n, key=lambda k: tire_load_rms_n[k] / static_load_n[k])
    sigma, static = float(tire_load_rms_n[c]), float(static_load_n[c])
    if static > 0 and 3.0 * sigma > static:
        p = 0.5 * math.erfc(static / (sigma * math.sqrt(2.0)))
        plausibility(
            f"{where(c)}: 3σ of the dynamic tire load ({3.0 * sigma:.4g} N) exceeds the static load "
            f"({static:.4g} N): the tire leaves the road {100 * p:.3g} % of the time (Gaussian load), where the "
            "linear model no longer holds"
        )
    c = max(stroke_rms_m, key=lambda k: stroke_rms_m[k])
    check_stroke(3.0 * float(stroke_rms_m[c]), where(c, "3σ of the stroke"))


def check_stroke(stroke_amplitude_m: float, what: str, travel_m: float = TYPICAL_TRAVEL_M) -> None:
    """Warn when the suspension stroke amplitude exceeds a typical travel (the damper would hit its stops)."""
    if stroke_amplitude_m > travel_m:
        plausibility(
            f"{what}: the suspension stroke reaches {stroke_amplitude_m:.4g} m, beyond a typical travel of "
            f"±{travel_m:g} m (the damper would hit its stops)"
        )


#: d ln P_t / d ln n_max [-] from which a tire-damping power counts as set by the band's top: a 10 % higher
#: n_max then changes it by 0.1 % or more (theory §2, "Band-limited tire damping")
BAND_TOP_ELASTICITY = 0.01


def check_band_limited_tire_power(
    power_tire_w: float, rate_w_per_cycle_m: float | None, n_max: float, f_max_hz: float, what: str
) -> None:
    """Warn that a tire-damping power on an ISO 8608 road is set by the band's top ``n_max`` [cycles/m]
    (``f_max_hz`` = n_max u), not by the car alone (theory §2, "Band-limited tire damping").

    ``rate_w_per_cycle_m`` is dP_t/dn_max, the spectral integrand at the band's top (summed over a vehicle's
    corners): it warns when ``d ln P_t / d ln n_max = rate · n_max / P_t`` reaches :data:`BAND_TOP_ELASTICITY`,
    giving both. None (a time-domain run, which has no spectral integrand): it warns whenever there is tire
    damping power. Silent without tire damping."""
    if not power_tire_w > 0.0:
        return
    if rate_w_per_cycle_m is None:
        how = "it grows with n_max (`regensus random` gives the rate)"
    else:
        elasticity = rate_w_per_cycle_m * n_max / power_tire_w
        if not elasticity >= BAND_TOP_ELASTICITY:
            return
        how = (
            f"c_t dissipates {rate_w_per_cycle_m:.3g} W more per cycle/m of n_max there (a 10 % higher n_max: "
            f"{100 * (1.1**elasticity - 1):.2g} % more)"
        )
    plausibility(
        f"{what}: the tire-damping power ({power_tire_w:.4g} W) is set by the top of the road's band, "
        f"n_max = {n_max:.4g} cycles/m (f_max = n_max u = {f_max_hz:.4g} Hz): the ISO 8608 road velocity is white, "
        f"so {how} (theory §2, band-limited tire damping); quote it with its n_max and compare designs on one band"
    )


def check_road_amplitude(amplitude_m: float, what: str) -> None:
    """Warn when a road displacement amplitude is beyond any road (e.g. millimetres typed as metres)."""
    if amplitude_m > MAX_PLAUSIBLE_ROAD_AMPLITUDE_M:
        plausibility(
            f"{what}: a road amplitude of {amplitude_m:.4g} m is beyond any road "
            f"(> {MAX_PLAUSIBLE_ROAD_AMPLITUDE_M:g} m); amplitudes are in metres (8 mm = 0.008)"
        )


def check_speed(speed_m_s: float, what: str) -> None:
    """Warn when a vehicle speed is beyond a road vehicle's."""
    if speed_m_s > MAX_PLAUSIBLE_SPEED_M_S:
        plausibility(
            f"{what}: a speed of {speed_m_s:.4g} m/s ({speed_m_s * 3.6:.4g} km/h) is beyond a road vehicle's; "
            "speeds are in m/s"
        )


def check_efficiency_bounds(name: str, value: float, what: str, margin: float = 1e-3) -> None:
    """Warn when an efficiency lies within ``margin`` of 0 or 1 (often a sign of a degenerate setting)."""
    if math.isfinite(value) and (value < margin or value > 1.0 - margin):
        plausibility(f"{what}: {name} = {value:.6g} is at a bound of [0, 1]; check the settings")


def memory_budget_bytes() -> int:
    """Bytes a single run may allocate: half of the memory available now (``MemAvailable`` of
    ``/proc/meminfo``; elsewhere half of physical memory)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024 // 2
    except OSError:
        pass
    import os

    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // 2
    except (ValueError, OSError, AttributeError):
        return 4 * 1024**3


def require_memory(n_bytes: float, what: str, fix: str) -> None:
    """Refuse, before allocating, a run whose estimated memory ``n_bytes`` exceeds :func:`memory_budget_bytes`.

    Raises :class:`~regensus.errors.SettingsError` stating the estimate, the limit and ``fix``.
    """
    from regensus.errors import SettingsError

    budget = memory_budget_bytes()
    if not math.isfinite(n_bytes) or n_bytes > budget:
        est = f"{n_bytes / 1024**3:.3g} GiB" if math.isfinite(n_bytes) else "more memory than any machine has"
        raise SettingsError(
            f"{what} needs about {est}, more than the {budget / 1024**3:.3g} GiB this machine can give it "
            f"(half the available memory): {fix}"
        )
