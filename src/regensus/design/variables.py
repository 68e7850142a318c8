"""Vectorised design mappings shared by the design studies (theory §5).

A *design mapping* is the mapping of arrays that :func:`regensus.harmonic_response`
broadcasts (``m_s, m_u, k_s, k_t, c_s, c_e, b`` and ``c_t`` or the law
``c_t_alpha``/``c_t_beta``, plus ``load_fraction``). These helpers build one
from a :class:`SuspensionParameters` with some canonical parameters replaced by
arrays, deriving ``c_e = k_e k_f / (R_int + R_load)`` (theory §1.2) and
``b = (J_M + J_S)(2π/lead)²`` (theory §1.1) elementwise exactly as
:mod:`regensus.parameters.suspension` does for scalars, and evaluate random-road statistics
for many designs at once.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from regensus.analysis.harmonic import DESIGN_VARIABLES
from regensus.analysis.random_road import spectral_statistics
from regensus.errors import ParameterError, SettingsError
from regensus.parameters.suspension import (
    LINEAR_DEFAULTS,
    SHAPE_DEFAULTS,
    SuspensionParameters,
    parameter_names,
)
from regensus.roads import ISO_BAND

#: canonical parameters that can take an array of values in a vectorised study
NUMERIC_PARAMETERS = (
    "m_s",
    "m_u",
    "k_s",
    "k_t",
    "c_s",
    "c_e",
    "c_t",
    "c_t_alpha",
    "c_t_beta",
    "b",
    "lead",
    "J_M",
    "J_S",
    "k_e",
    "k_f",
    "R_int",
    "R_load",
)


def _is_number_field(name: str) -> bool:
    """Whether the canonical parameter ``name`` holds a number (``float`` or ``float | None``), not an option."""
    import typing

    ann = SuspensionParameters.model_fields[name].annotation
    return ann is float or float in typing.get_args(ann)


#: the nonlinear damper's numeric fields (theory §10.1, :data:`~regensus.parameters.suspension.LINEAR_DEFAULTS`
#: and :data:`~regensus.parameters.suspension.SHAPE_DEFAULTS`): design variables of a time-domain sweep only,
#: where each design runs :func:`regensus.mechanics.nonlinear.simulate_nonlinear` (the vectorised design
#: mappings below are linear)
NONLINEAR_PARAMETERS = tuple(k for k in {**LINEAR_DEFAULTS, **SHAPE_DEFAULTS} if _is_number_field(k))
#: the nonlinear damper's options (words or paths: ``transmission``, ``damper_map``): set, never varied
OPTION_PARAMETERS = tuple(k for k in {**LINEAR_DEFAULTS, **SHAPE_DEFAULTS} if not _is_number_field(k))
_MOTOR = ("k_e", "k_f", "R_int", "R_load")
_SCREW = ("lead", "J_M", "J_S")


def as_parameters(params, what: str = "the design") -> SuspensionParameters:
    """The :class:`SuspensionParameters` of ``params`` (themselves, or a QuarterCar's); :class:`ParameterError` otherwise."""
    from regensus.mechanics.quarter_car import QuarterCar

    if isinstance(params, SuspensionParameters):
        return params
    if isinstance(params, QuarterCar):
        return params.params
    raise ParameterError(
        f"{what} must be SuspensionParameters or a QuarterCar (e.g. QuarterCar.from_preset('wang_hybrid')), "
        f"got {type(params).__name__}"
    )


def check_count(name: str, value, low: int, high: int, why: str = "") -> int:
    """An integer count in [``low``, ``high``]; :class:`SettingsError` stating the range (and ``why`` the cap) otherwise.

    Floats with an integer value (``1e3``) are accepted; booleans and other types are not.
    """
    ok = not isinstance(value, bool) and isinstance(value, (int, np.integer, float, np.floating))
    if ok and isinstance(value, (float, np.floating)):
        ok = math.isfinite(value) and float(value).is_integer()
    if not ok or not low <= int(value) <= high:
        cap = f" ({why})" if why else ""
        raise SettingsError(f"{name} must be an integer from {low} to {high}{cap}, got {value!r}")
    return int(value)


def check_number(name: str, value, unit: str = "") -> float:
    """A finite real number; :class:`SettingsError` otherwise (booleans and strings are refused)."""
    ok = not isinstance(value, bool) and isinstance(value, (int, float, np.integer, np.floating))
    if not ok or not math.isfinite(float(value)):
        u = f" [{unit}]" if unit else ""
        raise SettingsError(f"{name} must be a finite number{u}, got {value!r}")
    return float(value)


def check_ranges(base: SuspensionParameters, ranges, what: str = "range") -> dict[str, tuple[float, float]]:
    """Validate ``{name: (low, high)}`` of canonical parameters varied together.

    Each bound is finite with ``low < high`` and is applied alone to ``base`` (so the
    parameter's own range is checked); when several parameters of the ball screw
    (``lead``, ``J_M``, ``J_S``) or of the linear motor (``k_e``, ``k_f``, ``R_int``,
    ``R_load``) vary together, the corner with the largest derived inertance or EM
    damping is checked too (the derived values are monotonic in each parameter).

    Returns
    -------
    dict
        ``{name: (low, high)}`` as floats, in the given order.

    Raises
    ------
    SettingsError
        For a ``ranges`` that is not a mapping or a bound that is not two numbers with low < high.
    ParameterError
        For an unknown name, or a bound (or corner) outside the parameters' ranges.
    """
    if not isinstance(ranges, Mapping):
        raise SettingsError(f"{what}s must be a mapping {{name: (low, high)}}, got {type(ranges).__name__}")
    out: dict[str, tuple[float, float]] = {}
    for name, rng in ranges.items():
        if not isinstance(name, str):
            raise ParameterError(f"parameter names must be strings, got {name!r}")
        check_parameter_name(name)
        try:
            lo, hi = rng
        except (TypeError, ValueError):
            raise SettingsError(f"{what} of {name} must be two numbers (low, high), got {rng!r}") from None
        lo = check_number(f"low end of the {what} of {name}", lo)
        hi = check_number(f"high end of the {what} of {name}", hi)
        if not lo < hi:
            raise SettingsError(f"{what} of {name} must satisfy low < high, got ({lo:g}, {hi:g})")
        base.with_overrides({name: lo})  # ParameterError naming the parameter and its allowed range
        base.with_overrides({name: hi})
        out[name] = (lo, hi)
    # worst corners of the derived values: b largest at short lead and heavy rotors, c_e at strong
    # motor constants and low resistances
    for group, high_end in (
        (_SCREW, {"lead": False, "J_M": True, "J_S": True}),
        (_MOTOR, {"k_e": True, "k_f": True, "R_int": False, "R_load": False}),
    ):
        names = [n for n in group if n in out]
        if len(names) >= 2:
            base.with_overrides({n: out[n][1] if high_end[n] else out[n][0] for n in names})
    return out


def check_seed(seed) -> int:
    """A random seed as an int in [0, 2**32 − 1]; :class:`SettingsError` otherwise (numpy and SALib refuse others)."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= int(seed) <= 2**32 - 1:
        raise SettingsError(f"seed must be an integer from 0 to {2**32 - 1}, got {seed!r}")
    return int(seed)


def check_parameter_name(name: str, nonlinear: bool = False) -> str:
    """Reject an unknown or non-numeric parameter name with a one-line hint (ParameterError).

    Parameters
    ----------
    name : str
        A canonical parameter name.
    nonlinear : bool, default False
        Accept the nonlinear damper's numeric fields (:data:`NONLINEAR_PARAMETERS`), as a time-domain sweep
        does; otherwise they are refused, saying where they can be varied.

    Returns
    -------
    str
        ``name``.

    Raises
    ------
    ParameterError
        For an unknown name (with the closest valid one), an option (``transmission``, ``damper_map``), or a
        nonlinear damper element without ``nonlinear``.
    """
    allowed = NUMERIC_PARAMETERS + (NONLINEAR_PARAMETERS if nonlinear else ())
    if name not in parameter_names():
        import difflib

        hint = difflib.get_close_matches(name, parameter_names(), n=1)
        did = f" (did you mean {hint[0]}?)" if hint else ""
        raise ParameterError(f"unknown parameter '{name}'{did}; valid names: {', '.join(allowed)}")
    if name in OPTION_PARAMETERS:
        raise ParameterError(
            f"parameter '{name}' is an option, not a number, so it cannot be varied: set it (set = {{ {name} = … }} "
            "or --set), and vary numeric parameters"
        )
    if name in NONLINEAR_PARAMETERS and not nonlinear:
        raise ParameterError(
            f"parameter '{name}' is a nonlinear damper element, and this study is linear: vary it in a sweep with "
            'analysis = "time_domain", or set it for simulate or loop'
        )
    if name not in allowed:  # pragma: no cover - every other canonical name is numeric
        raise ParameterError(f"parameter '{name}' cannot be varied; use one of {', '.join(allowed)}")
    return name


def check_values(base: SuspensionParameters, name: str, values, nonlinear: bool = False) -> np.ndarray:
    """Validate ``values`` of parameter ``name`` against :mod:`regensus.parameters.suspension`' rules.

    Every constraint of a canonical parameter is an interval (the nonlinear damper's
    too: its other rules, such as the blow-off's pair, do not depend on the value), so
    checking the smallest and the largest value (each applied alone to ``base``)
    validates every value in between. Returns the values as a float array.
    ``nonlinear`` accepts the nonlinear damper's fields (see :func:`check_parameter_name`).
    """
    check_parameter_name(name, nonlinear)
    a = np.asarray(values, dtype=float)
    if a.size == 0:
        raise SettingsError(f"no values given for {name}")
    if not np.all(np.isfinite(a)):
        raise ParameterError(f"{name} has non-finite values; give finite numbers in SI units")
    for v in (float(a.min()), float(a.max())):
        base.with_overrides({name: v})  # raises ParameterError naming the parameter and its range
    return a


def base_mapping(params: SuspensionParameters) -> dict[str, np.ndarray]:
    """Design mapping of one parameter set (scalars), with the law c_t(f) kept as alpha/beta."""
    v = params.values()
    d = {k: np.asarray(float(v[k])) for k in DESIGN_VARIABLES if k != "c_t"}
    if params.c_t == "law":
        d["c_t_alpha"] = np.asarray(params.c_t_alpha)
        d["c_t_beta"] = np.asarray(params.c_t_beta)
    else:
        d["c_t"] = np.asarray(float(params.c_t))
    d["load_fraction"] = np.asarray(params.load_fraction)
    return d


def design_mapping(
    base: SuspensionParameters, columns: Mapping[str, np.ndarray] | None = None, validate: bool = True
) -> dict[str, np.ndarray]:
    """Design mapping of ``base`` with the canonical parameters in ``columns`` replaced by arrays.

    Arrays broadcast against each other (give ``(n, 1)`` to sweep designs
    against frequencies). Derived values follow :mod:`regensus.parameters.suspension`:
    ``c_e = k_e k_f/(R_int + R_load)`` unless ``c_e`` is set [N·s/m] (theory §1.2),
    ``b = (J_M + J_S)(2π/lead)²`` unless ``b`` is set [kg] (theory §1.1),
    ``load_fraction = R_load/(R_int + R_load)`` [-]. Sweeping ``c_t`` replaces
    the law by that constant; ``c_t_alpha``/``c_t_beta`` act only with the law.
    """
    columns = dict(columns or {})
    cols = {}
    for name, val in columns.items():
        cols[name] = check_values(base, name, val) if validate else np.asarray(val, dtype=float)
    d = base_mapping(base)
    v = base.model_dump()
    for k in ("m_s", "m_u", "k_s", "k_t", "c_s"):
        if k in cols:
            d[k] = cols[k]

    def get(k: str) -> np.ndarray:
        """The column of ``k`` if swept, else the base value as a 0-d array (the callers check it is set)."""
        return cols[k] if k in cols else np.asarray(float(v[k]))

    # EM damping (theory §1.2)
    if "c_e" in cols:
        d["c_e"] = cols["c_e"]
    elif base.c_e is None and base.k_e is not None and any(k in cols for k in _MOTOR):
        d["c_e"] = get("k_e") * get("k_f") / (get("R_int") + get("R_load"))
    if base.R_int is not None and any(k in cols for k in ("R_int", "R_load")):
        d["load_fraction"] = get("R_load") / (get("R_int") + get("R_load"))
    # inertance (theory §1.1)
    if "b" in cols:
        d["b"] = cols["b"]
    elif base.b is None and base.lead is not None and any(k in cols for k in _SCREW):
        d["b"] = (get("J_M") + get("J_S")) * (2.0 * math.pi / get("lead")) ** 2
    # tire damping (theory §1.2)
    if "c_t" in cols:
        d.pop("c_t_alpha", None)
        d.pop("c_t_beta", None)
        d["c_t"] = cols["c_t"]
    elif base.c_t == "law":
        for k in ("c_t_alpha", "c_t_beta"):
            if k in cols:
                d[k] = cols[k]
    return d


def take(mapping: Mapping[str, np.ndarray], index) -> dict[str, np.ndarray]:
    """Rows ``index`` of every non-scalar array of a mapping (scalars are kept)."""
    return {k: (a[index] if np.ndim(a) > 0 else a) for k, a in mapping.items()}


def n_rows(mapping: Mapping[str, np.ndarray]) -> int:
    """Number of designs of a mapping of ``(n,)`` or ``(n, 1)`` arrays (1 if all scalars)."""
    return max([np.shape(a)[0] for a in mapping.values() if np.ndim(a) > 0] or [1])


#: random-road metrics of :func:`random_road_metrics` and their units
RANDOM_ROAD_METRICS = {
    "body_acceleration_rms": "m/s²",
    "body_acceleration_wk_rms": "m/s²",
    "tire_deflection_rms": "m",
    "suspension_stroke_rms": "m",
    "tire_load_rms": "N",
    "power_damper_w": "W",
    "power_motor_w": "W",
    "power_tire_w": "W",
    "power_load_w": "W",
    "power_absorbed_w": "W",
    "efficiency": "1",
}


def random_road_metrics(
    mapping: Mapping[str, np.ndarray],
    road_class: str,
    speed_m_s: float,
    band=ISO_BAND,
    n_points: int = 4001,
    block: int = 128,
) -> dict[str, np.ndarray]:
    """Random-road statistics of many designs at once (theory §2, §4), shape ``(n_designs,)`` each.

    :func:`regensus.analysis.random_road.spectral_statistics` in blocks of
    ``block`` designs to bound memory. ``efficiency`` is the random-road
    analogue of η: P_motor / (P_damper + P_motor + P_tire) [-].
    """
    n = n_rows(mapping)
    out = {k: np.empty(n) for k in RANDOM_ROAD_METRICS}
    for s in range(0, n, block):
        sub = {k: (a[s : s + block] if np.ndim(a) > 0 else a) for k, a in mapping.items()}
        d = spectral_statistics(sub, road_class, speed_m_s, band, n_points)
        for k, v in d.items():
            if k != "band_hz":
                out[k][s : s + block] = v
    out["power_absorbed_w"] = out["power_damper_w"] + out["power_motor_w"]
    tot = out["power_absorbed_w"] + out["power_tire_w"]
    out["efficiency"] = np.divide(out["power_motor_w"], tot, out=np.zeros(n), where=tot > 0)
    return out
