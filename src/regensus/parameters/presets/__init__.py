"""Named parameter presets (theory §6), one TOML file each in ``regensus/parameters/presets``.

Each file has ``name``, ``title``, ``source``, ``notes`` and a ``[parameters]``
table of ``NAME = { value = …, source = "…", assumed = true|false }``.
"""

from __future__ import annotations

import difflib
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

from regensus.errors import ParameterError, PresetError
from regensus.parameters.electrical import ElectricalParameters, make_electrical
from regensus.parameters.suspension import SuspensionParameters, make_parameters


@dataclass(frozen=True)
class Preset:
    """A named, cited parameter set."""

    name: str
    title: str
    source: str
    notes: str
    parameters: SuspensionParameters
    sources: dict[str, str] = field(default_factory=dict)  #: per-parameter source
    assumed: frozenset[str] = frozenset()  #: names of values that are assumptions
    electrical: ElectricalParameters | None = (
        None  #: :class:`ElectricalParameters` of the harvesting chain, if the preset has one
    )


def preset_names() -> list[str]:
    """Names of the shipped presets, sorted."""
    files = resources.files("regensus.parameters.presets").iterdir()
    return sorted(p.name[:-5] for p in files if p.name.endswith(".toml"))


def load_preset(name: str) -> Preset:
    """Load the preset ``name``; raises :class:`PresetError` for an unknown name or one that is not a string."""
    names = preset_names()
    if not isinstance(name, str):
        raise PresetError(
            f"a preset name must be a string, got {type(name).__name__} {name!r}; available presets: {', '.join(names)}"
        )
    if name not in names:
        hint = difflib.get_close_matches(name, names, n=1)
        did = f" (did you mean {hint[0]}?)" if hint else ""
        raise PresetError(f"unknown preset '{name}'{did}; available presets: {', '.join(names)}")
    text = resources.files("regensus.parameters.presets").joinpath(f"{name}.toml").read_text(encoding="utf-8")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise PresetError(f"preset file '{name}.toml' is not valid TOML: {e}") from None
    return _parse(name, data)


def _parse(name: str, data: Mapping[str, Any]) -> Preset:
    table = data.get("parameters")
    if not isinstance(table, dict):
        raise PresetError(f"preset '{name}' has no [parameters] table")
    sources, assumed = {}, set()

    def read(tab):
        values = {}
        for key, entry in tab.items():
            if isinstance(entry, dict):
                values[key] = entry.get("value")
                sources[key] = entry.get("source", "")
                if entry.get("assumed", False):
                    assumed.add(key)
            else:
                values[key] = entry
        return values

    values = read(table)
    if "electrical" in data and not isinstance(data["electrical"], dict):
        raise PresetError(f"preset '{name}': [electrical] must be a table")
    electrical = make_electrical(read(data["electrical"])) if "electrical" in data else None
    return Preset(
        name=data.get("name", name),
        title=data.get("title", name),
        source=data.get("source", ""),
        notes=data.get("notes", ""),
        parameters=make_parameters(values),
        sources=sources,
        assumed=frozenset(assumed),
        electrical=electrical,
    )


def parameters(preset: str, overrides: Mapping[str, Any] | None = None) -> SuspensionParameters:
    """Suspension parameters of ``preset`` with ``overrides`` (canonical names) applied.

    Raises :class:`PresetError` for an unknown preset and :class:`~regensus.errors.ParameterError` for
    overrides that are not a mapping of known names to valid values.
    """
    p = load_preset(preset).parameters
    return p.with_overrides(overrides) if overrides is not None else p


def electrical_parameters(preset: str, overrides: Mapping[str, Any] | None = None) -> ElectricalParameters:
    """Electrical-chain parameters of ``preset`` with ``overrides``; :class:`PresetError` if it has none."""
    pr = load_preset(preset)
    if pr.electrical is None:
        raise PresetError(
            f"preset '{preset}' has no electrical chain ([electrical] table); use li2019_rig or "
            "give the chain's parameters"
        )
    if overrides is None:
        return pr.electrical
    if not isinstance(overrides, Mapping):
        raise ParameterError(
            f"electrical overrides must be a mapping of names to values, got {type(overrides).__name__}"
        )
    if not overrides:
        return pr.electrical
    return make_electrical({**pr.electrical.model_dump(), **overrides})
