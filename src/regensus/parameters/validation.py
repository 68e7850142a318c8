"""Shared validation of the parameter sets: field declaration, name checks, one-line errors."""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from typing import Annotated, Any

import numpy as np
from pydantic import BeforeValidator, Field, ValidationError

from regensus.errors import ParameterError


def refuse_bool(value: Any) -> Any:
    """``value`` unchanged unless it is a boolean (Python's or numpy's), which pydantic would take for 1.0 or 0.0."""
    if isinstance(value, (bool, np.bool_)):
        raise ValueError(f"{value!r} is a boolean, not a number: give a value in SI units")
    return value


#: A float field that refuses booleans (TOML ``true``, ``numpy.True_``) instead of reading them as 1.0 or 0.0.
Real = Annotated[float, BeforeValidator(refuse_bool)]


def field(default: Any, unit: str, description: str, **constraints: Any) -> Any:
    """A pydantic field carrying its unit (``json_schema_extra["unit"]``) and description."""
    return Field(default, description=description, json_schema_extra={"unit": unit}, **constraints)


def field_info(model: Any) -> dict[str, dict[str, str]]:
    """Unit, description and allowed range (e.g. ``[0.001, 100000]``, "" if unbounded) of every field of a
    parameter model class."""
    return {
        n: {"unit": f.json_schema_extra["unit"], "description": f.description, "range": allowed_range(model, n)}
        for n, f in model.model_fields.items()
    }


def check_names(overrides: Mapping[str, Any], valid: list[str]) -> dict[str, Any]:
    """``overrides`` as a dict if every name is in ``valid``; else :class:`ParameterError` with a suggestion.

    Also refuses ``overrides`` that is not a mapping, names that are not strings and boolean values.
    """
    if not isinstance(overrides, Mapping):
        raise ParameterError(
            f"parameter overrides must be a mapping of names to values (e.g. {{'m_s': 300.0}}), "
            f"got {type(overrides).__name__}"
        )
    for name in overrides:
        if not isinstance(name, str):
            raise ParameterError(f"parameter names must be strings, got {name!r}; valid names: {', '.join(valid)}")
        if name not in valid:
            hint = difflib.get_close_matches(name, valid, n=1)
            did = f" (did you mean {hint[0]}?)" if hint else ""
            raise ParameterError(f"unknown parameter '{name}'{did}; valid names: {', '.join(valid)}")
    for name, value in overrides.items():
        if isinstance(value, (bool, np.bool_)):  # pydantic would take True for 1.0
            raise ParameterError(f"{name} = {value!r} is not a number: give a value in SI units")
    return dict(overrides)


#: pydantic error types of a broken numeric bound (reported as the allowed range)
_BOUND_ERRORS = ("greater_than", "greater_than_equal", "less_than", "less_than_equal")


def allowed_range(model: Any, name: str) -> str:
    """The interval a field of ``model`` allows, e.g. ``[0.001, 1e+05]``; "" if it has no numeric bound."""
    f = model.model_fields.get(name)
    if f is None:
        return ""
    lo = hi = None
    lo_open = hi_open = False
    for m in f.metadata:
        for attr, is_low, is_open in (
            ("gt", True, True),
            ("ge", True, False),
            ("lt", False, True),
            ("le", False, False),
        ):
            v = getattr(m, attr, None)
            if v is None:
                continue
            if is_low:
                lo, lo_open = v, is_open
            else:
                hi, hi_open = v, is_open
    if lo is None and hi is None:
        return ""
    left = "(" if lo_open or lo is None else "["
    right = ")" if hi_open or hi is None else "]"
    lo_t = "-inf" if lo is None else f"{lo:g}"
    hi_t = "inf" if hi is None else f"{hi:g}"
    return f"{left}{lo_t}, {hi_t}{right}"


def format_validation_error(err: ValidationError, info: Mapping[str, Mapping[str, str]], model: Any = None) -> str:
    """One line naming each invalid parameter, its value, the rule broken, the allowed range, its meaning and unit."""
    parts = []
    for e in err.errors():
        name = ".".join(str(x) for x in e["loc"] if not isinstance(x, int)) or "parameters"
        name = name.split(".")[0]
        msg = e["msg"].replace("Value error, ", "")
        if name in info and e["type"] != "missing":
            unit = info[name]["unit"]
            where = f", in {unit}" if unit not in ("1", "-") else ""
            rng = allowed_range(model, name) if model is not None else ""
            if rng:
                rng += f" {unit}" if unit not in ("1", "-") else ""
                rule = f"must be in {rng}" if e["type"] in _BOUND_ERRORS else f"{msg.lower()}; allowed range {rng}"
            else:
                rule = msg.lower()
            parts.append(f"{name} = {e.get('input')!r} is invalid: {rule} ({info[name]['description']}{where})")
        elif e["type"] == "missing" and name in info:
            parts.append(f"{name} is required ({info[name]['description']}, in {info[name]['unit']})")
        elif e["type"] == "missing":
            parts.append(f"{name} is required ({info.get(name, {}).get('description', '')})")
        else:
            parts.append(msg)
    return "; ".join(dict.fromkeys(parts))
