"""The ``--set NAME=VALUE`` namespace: suspension and electrical names in one flat set of symbols.

Unknown names are rejected with a suggestion; :func:`split_overrides` sends
each name to its parameter set.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from regensus.errors import ParameterError
from regensus.parameters.electrical import electrical_names
from regensus.parameters.suspension import parameter_names
from regensus.parameters.validation import check_names

#: the names whose value is a file's path (theory §10.1: the damper's force–velocity map; §10.5: the battery's OCV
#: table, a CSV file with the columns soc, ocv_v)
PATH_NAMES = ("damper_map", "damper_map_f", "damper_map_r", "ocv_table")
#: the names whose value is a list, given on the command line through a file (name: how)
LIST_NAMES = {
    "ocv_soc": "--set ocv_table=FILE.csv (a CSV file with the columns soc, ocv_v)",
    "ocv_v": "--set ocv_table=FILE.csv (a CSV file with the columns soc, ocv_v)",
}


def all_parameter_names() -> list[str]:
    """Suspension and electrical-chain parameter names: the whole ``--set`` namespace."""
    return parameter_names() + electrical_names()


def split_overrides(overrides: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """Split canonical-name overrides into (suspension, electrical); unknown names are rejected."""
    check_names(overrides, all_parameter_names())
    mech = {k: v for k, v in overrides.items() if k in parameter_names()}
    elec = {k: v for k, v in overrides.items() if k in electrical_names()}
    return mech, elec


def parse_assignment(text: str, names: list[str] | None = None) -> tuple[str, Any]:
    """Parse a CLI ``NAME=VALUE`` string; VALUE is a number, 'law', 'none', a word for the store or the
    transmission, or a file's path for :data:`PATH_NAMES` (``damper_map=path.csv``).

    ``names`` is the namespace NAME must be in (default: :func:`all_parameter_names`, the quarter car's and
    the chain's; a vehicle preset passes :func:`~regensus.parameters.vehicle.vehicle_parameter_names`)."""
    if not isinstance(text, str):
        raise ParameterError(f"--set expects a NAME=VALUE string, got {type(text).__name__} {text!r}")
    if "=" not in text:
        raise ParameterError(f"--set expects NAME=VALUE, got '{text}'")
    name, raw = (s.strip() for s in text.split("=", 1))
    check_names({name: None}, all_parameter_names() if names is None else names)
    low = raw.lower()
    if low in ("none", "auto", "derived"):
        return name, None
    if low == "law" or name in ("store", "transmission", "transmission_f", "transmission_r"):
        return name, low
    if name in PATH_NAMES:  # a file's path, as given (case kept)
        return name, raw
    if name in LIST_NAMES:
        raise ParameterError(f"--set {name}: {name} is a list of values; give the OCV table as {LIST_NAMES[name]}")
    try:
        return name, float(raw)
    except ValueError:
        raise ParameterError(f"--set {name}={raw}: the value must be a number (SI units)") from None
