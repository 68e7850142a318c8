"""What every command shares: options, the error guard, the model from --preset/--set, output.

Public inside :mod:`regensus.cli`; the command modules import from here, and
:mod:`regensus.cli.app` registers their functions on the Typer app.
"""

from __future__ import annotations

import contextlib
import functools
import json
import sys
import warnings
from typing import Any, Optional

import typer

from regensus.errors import ParameterError, PlausibilityWarning, RegensusError, ResultCheckError, SettingsError

PresetOpt = typer.Option("li2019_car", "--preset", "-p", help="parameter preset (see `regensus presets`)")
DesignPresetOpt = typer.Option("wang_hybrid", "--preset", "-p", help="parameter preset (see `regensus presets`)")
SetOpt = typer.Option(None, "--set", "-s", help="override a parameter, NAME=VALUE in SI units (repeatable)")
JsonOpt = typer.Option(False, "--json", help="print the result as JSON on stdout, nothing else")
#: help of every speed option: one parser, :func:`parse_speed`
SPEED_HELP = "[m/s]; km/h with the suffix kmh (60kmh)"
OutOpt = typer.Option(None, "--output", "-o", help="folder for tables, figures, summary.json and report.html")


def fail(message: str) -> None:
    """Print ``error: message`` on stderr and exit with code 2."""
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(2)


#: Plausibility warnings raised while the current command runs (see :func:`guard`, :func:`emit`).
_RAISED: list[str] = []


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Plausibility warnings: one ``warning: …`` line on stderr, recorded for the JSON ``warnings`` list."""
    if issubclass(category, PlausibilityWarning):
        text = str(message)
        if text not in _RAISED:
            _RAISED.append(text)
            _echo_err(f"warning: {text}")
        return
    _echo_err(f"warning: {message}")


def _echo_err(line: str) -> None:
    """A line on stderr: above the progress bar while one is drawn (never inside its line), else as it is."""
    from regensus.progress import print_above_bar

    if not print_above_bar(line):
        typer.echo(line, err=True)


def raised_warnings() -> list[str]:
    """The plausibility warnings raised so far by the running command, in order, each once."""
    return list(_RAISED)


def guard(fn):
    """Run a command: user errors become one line on stderr and exit code 2, a result that fails
    its own check exit code 3, plausibility warnings ``warning:`` lines (exit code unchanged)."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        from regensus.checks import warnings_about
        from regensus.files import os_error_message

        _RAISED.clear()
        # a command's warnings name the design they are about: its --preset (a study names each of its cars)
        design = kwargs.get("preset")
        named = warnings_about(design) if isinstance(design, str) and design else contextlib.nullcontext()
        with warnings.catch_warnings(), named:
            warnings.simplefilter("always", PlausibilityWarning)
            warnings.simplefilter("ignore", RuntimeWarning)  # overflow etc.: the result checks catch what matters
            warnings.showwarning = _show_warning
            try:
                return fn(*args, **kwargs)
            except ResultCheckError as e:
                typer.echo(f"error: result failed its own check: {e}", err=True)
                raise typer.Exit(3) from None
            except RegensusError as e:
                fail(str(e))
            except MemoryError:
                fail("out of memory: the run is larger than this machine can hold; shorten it or lower its sizes")
            except RecursionError:
                fail("input nested too deeply to read: simplify the file")
            except OSError as e:
                fail(os_error_message(e))
            except KeyboardInterrupt:
                typer.echo("interrupted", err=True)
                raise typer.Exit(130) from None

    return wrapper


def overrides(sets: Optional[list[str]]):
    """(suspension, electrical) overrides from ``--set`` strings; unknown names rejected."""
    from regensus.parameters.overrides import parse_assignment, split_overrides

    return split_overrides(dict(parse_assignment(s) for s in (sets or [])))


def assignments(sets: Optional[list[str]]) -> dict[str, Any]:
    """``--set NAME=VALUE`` strings as one mapping (names checked against the whole namespace)."""
    from regensus.parameters.overrides import parse_assignment

    return dict(parse_assignment(s) for s in (sets or []))


#: the commands that take a vehicle preset (half and full car)
VEHICLE_COMMANDS = ("presets", "modes", "random", "simulate", "route", "sweep", "study vehicle", "fmu export")

ModelOpt = typer.Option(
    "full",
    "--model",
    help="vehicle presets (generic_sedan, generic_sedan_emd): full (7 DOF) or half (4 DOF, pitch plane)",
)


def is_vehicle(preset: str) -> bool:
    """Whether ``preset`` is a vehicle (half and full car) preset; PresetError for an unknown name."""
    from regensus.parameters.presets import load_preset

    return load_preset(preset).model == "vehicle"


def option_given(ctx, name: str) -> bool:
    """Whether the command's parameter ``name`` was given (on the command line or from the environment), not
    left at its default (``ctx`` the command's :class:`typer.Context`, None outside a command line): an option
    that equals its default can still be one a run does not read."""
    if ctx is None:
        return False
    source = ctx.get_parameter_source(name)
    return source is not None and source.name in ("COMMANDLINE", "ENVIRONMENT", "PROMPT")


def flag_typed(flag: str) -> bool:
    """Whether the option ``flag`` (e.g. ``--model``) of the running command was given (:func:`option_given`);
    False outside a command line (an API call has no flags)."""
    try:  # typer >= 0.2x runs its own copy of click; earlier versions run click itself
        from typer._click.globals import get_current_context
    except ImportError:
        from click import get_current_context  # type: ignore[no-redef]

    ctx = get_current_context(silent=True)
    if ctx is None:
        return False
    return any(option_given(ctx, p.name) for p in ctx.command.params if flag in p.opts and p.name)


def refuse_vehicle_options(preset: str, **given: tuple[Any, Any]) -> None:
    """:class:`SettingsError` when a vehicle-only option was given on a quarter-car ``preset``.

    ``given`` maps each option's flag name (``model="--model"`` style keys, underscores for dashes) to
    ``(value, default)``; an option is given when its value differs from its default or when it was typed (at
    its default value too: a run refuses an option it does not read, theory §8.10). An option left out passes."""
    changed = [
        f"--{k.replace('_', '-')}"
        for k, (value, default) in given.items()
        if value != default or flag_typed(f"--{k.replace('_', '-')}")
    ]
    if changed and not is_vehicle(preset):
        from regensus.parameters.presets import preset_names

        cars = ", ".join(n for n in preset_names() if is_vehicle(n))
        raise SettingsError(
            f"{', '.join(changed)} appl{'ies' if len(changed) == 1 else 'y'} to vehicle presets (half and full car: "
            f"{cars}); preset '{preset}' is a quarter car: remove "
            f"{'it' if len(changed) == 1 else 'them'} or choose a vehicle preset"
        )


#: the runs that read a vehicle's harvesting chain (its ``[electrical]`` names in ``--set``)
VEHICLE_CHAIN_RUNS = (
    "`regensus simulate --control … --fidelity averaged`, `regensus route` and `regensus study vehicle`"
)


def vehicle(preset: str, sets: Optional[list[str]], model_name: str, chain: bool = False):
    """The half or full car of a vehicle ``--preset`` with the ``--set`` overrides: vehicle names, and (``chain``:
    the run reads the harvesting chain) the chain's electrical names without suffix, applied to every corner's
    chain (:attr:`Vehicle.electrical`). An electrical name is refused on a preset without a chain, or when the
    run does not read it."""
    from dataclasses import replace

    from regensus.errors import SettingsError
    from regensus.mechanics.vehicle import MODELS, Vehicle
    from regensus.parameters.electrical import electrical_names
    from regensus.parameters.overrides import parse_assignment
    from regensus.parameters.vehicle import vehicle_parameter_names

    if model_name not in MODELS:
        raise SettingsError(f"--model must be full or half, got '{model_name}'")
    el_names = electrical_names()
    pairs = [parse_assignment(s, vehicle_parameter_names() + el_names) for s in (sets or [])]
    elec = {k: v for k, v in pairs if k in el_names}
    car = Vehicle.from_preset(preset, model_name, **{k: v for k, v in pairs if k not in el_names})
    if not elec:
        return car
    if car.electrical is None or not chain:
        from regensus.parameters.presets import preset_names

        chains = ", ".join(n for n in preset_names() if is_vehicle(n) and has_vehicle_chain(n)) or "none"
        why = f"preset '{preset}' has none" if car.electrical is None else "this run does not read it"
        raise ParameterError(
            f"{', '.join(elec)}: electrical-chain parameter(s) apply only to {VEHICLE_CHAIN_RUNS} on a vehicle "
            f"preset with a harvesting chain ({chains}); {why}: drop them"
        )
    from regensus.parameters.presets import electrical_parameters

    return replace(car, electrical=electrical_parameters(preset, elec))


def has_vehicle_chain(preset: str) -> bool:
    """Whether a vehicle ``preset`` carries a harvesting chain at its corners (an ``[electrical]`` table)."""
    from regensus.parameters.presets import load_preset

    return load_preset(preset).electrical is not None


def model(preset: str, sets: Optional[list[str]]):
    """The quarter car of ``--preset`` with the ``--set`` overrides (suspension names only)."""
    from regensus.mechanics.quarter_car import QuarterCar

    if is_vehicle(preset):
        raise ParameterError(
            f"preset '{preset}' is a vehicle (half and full car) and this command takes a quarter car: vehicle "
            f"presets work with `regensus {' / '.join(VEHICLE_COMMANDS)}` (--model full|half)"
        )
    mech, elec = overrides(sets)
    if elec:
        raise ParameterError(
            f"{', '.join(elec)}: electrical-chain parameter(s) apply only to "
            "`regensus simulate --control/--drive` and `regensus study rig-efficiency`"
        )
    return QuarterCar.from_preset(preset, **mech)


def emit(as_json: bool, data: dict[str, Any], title: str = "", renames: Optional[dict[str, str]] = None) -> None:
    """Print ``data`` as JSON alone on stdout, or as rich tables: quantity, value, unit; each nested result
    (a mapping, or a list of mappings) in a table of its own, never a raw dict.

    Renamed keys (:data:`regensus.quantities.RENAMED_KEYS`, and ``renames`` at the top level): the JSON carries
    the new key beside the old one, and ``deprecated_keys`` maps old to new; the tables show the new names."""
    from regensus.files import json_ready
    from regensus.quantities import with_deprecations, with_new_keys

    if as_json:
        typer.echo(json.dumps(json_ready({**with_deprecations(data, renames), "warnings": raised_warnings()})))
        return
    console = terminal()
    for table in human_tables(with_new_keys(data, renames, keep_old=False)[0], title):
        console.print(table)


def human_tables(data: dict[str, Any], title: str = "") -> list:
    """Rich ``Table``s of a result mapping. The first holds the scalar entries, one row per key with its value and
    unit (a parameter's unit, else from the key: :func:`regensus.quantities.unit_of_key`); a nested mapping
    follows as a table of its own (its nested keys dotted), a list of mappings as a table with a row per item."""
    from rich.table import Table
    from rich.text import Text

    def rows_table(name: str, items: list[tuple[str, Any]]):
        t = Table(title=Text(name) if name else None, show_header=True, title_justify="left")
        t.add_column("quantity", overflow="fold")  # fold: a long key or path wraps, never cut with '…'
        t.add_column("value", justify="right", overflow="fold")
        t.add_column("unit", overflow="fold")
        for k, v in items:  # Text: a path or value with brackets ("[abc]") is shown as it is, not read as markup
            number = _numeric(v) or (isinstance(v, (list, tuple)) and bool(v) and all(_numeric(x) for x in v))
            t.add_row(Text(k), Text(fmt(v)), Text(key_unit(k.rsplit(".", 1)[-1]) if number else ""))
        return t

    def flat(prefix: str, d: dict) -> list[tuple[str, Any]]:
        out: list[tuple[str, Any]] = []
        for k, v in d.items():
            key = f"{prefix}{k}"
            if isinstance(v, dict):
                out += flat(key + ".", v) if v else [(key, "none")]
            else:
                out.append((key, v))
        return out

    scalars = [(str(k), v) for k, v in data.items() if not _nested(v)]
    tables = [rows_table(title, scalars)] if scalars else []
    for k, v in data.items():
        name = f"{title}: {k}" if title else str(k)
        if isinstance(v, dict):
            tables.append(rows_table(name, flat("", v) or [("(none)", "")]))
        elif _nested(v):
            cols = list(dict.fromkeys(c for x in v if isinstance(x, dict) for c in x))
            t = Table(title=Text(name), show_header=True, title_justify="left")
            for c in cols:
                unit = key_unit(str(c))
                t.add_column(Text(f"{c} [{unit}]" if unit and unit != "1" else str(c)), justify="right")
            for x in v:
                x = x if isinstance(x, dict) else {cols[0]: x}
                t.add_row(*(Text(fmt(x.get(c, ""))) for c in cols))
            if _fits(t):
                tables.append(t)
            else:  # too wide for the terminal: rich would cut every number ("13.…"); a table per item instead
                for i, x in enumerate(v, 1):
                    x = x if isinstance(x, dict) else {cols[0]: x}
                    first = next(iter(x.values()), "")
                    label = f"{i}" + (f" ({first})" if isinstance(first, str) and first else "")
                    tables.append(rows_table(f"{name} {label}", flat("", x) or [("(none)", "")]))
    return tables


def _numeric(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


#: narrowest width [columns] the tables are laid out for: a terminal that reports less (COLUMNS=0, 5) would get
#: nothing or a character per line; it wraps the lines instead
MIN_WIDTH = 40


def terminal():
    """The rich console of stdout, at least :data:`MIN_WIDTH` columns wide."""
    from rich.console import Console

    console = Console()
    return console if console.width >= MIN_WIDTH else Console(width=MIN_WIDTH)


def print_table(table, console=None) -> None:
    """Print a rich ``Table`` whole: as it is when it fits the terminal at its widest cells, else one two-column
    table per row (header, value), since rich would otherwise cut the cells with '…'."""
    from rich.table import Table
    from rich.text import Text

    def text(x) -> Text:  # as written: a unit in brackets ("[m/s²]", "[mm]") is not rich markup
        return x if isinstance(x, Text) else Text(str(x))

    console = console or terminal()
    for c in table.columns:
        c.header = text(c.header)
    table.title = text(table.title) if table.title else table.title
    if _fits(table):
        console.print(table)
        return

    if table.title:
        console.print(text(table.title))
    headers = [text(c.header) for c in table.columns]
    cells = [[text(x) for x in c.cells] for c in table.columns]
    for i in range(table.row_count):
        t = Table(title=cells[0][i], show_header=False, title_justify="left")
        t.add_column(overflow="fold")
        t.add_column(justify="right", overflow="fold")
        for h, col in zip(headers[1:], cells[1:]):
            t.add_row(h, col[i])
        console.print(t)
    if table.caption:
        console.print(text(table.caption))


def _fits(table) -> bool:
    """Whether a rich table fits the terminal's width at its widest cells (else rich cuts them with '…')."""
    from rich.measure import Measurement

    console = terminal()
    wide = console.options.update(max_width=1_000_000)  # measured unclipped: rich clips to the terminal otherwise
    return Measurement.get(console, wide, table).maximum <= console.width


def _nested(v) -> bool:
    return isinstance(v, dict) or (isinstance(v, (list, tuple)) and any(isinstance(x, dict) for x in v))


def key_unit(key: str) -> str:
    """The unit of a result key: a parameter's own unit (``c_s`` → N·s/m), else from its name."""
    from regensus.quantities import unit_of_key

    unit = _parameter_units().get(key)
    return unit if unit is not None else unit_of_key(key)


@functools.lru_cache(maxsize=1)
def _parameter_units() -> dict[str, str]:
    from regensus.parameters.electrical import electrical_info
    from regensus.parameters.suspension import parameter_info

    return {k: v["unit"] for k, v in {**parameter_info(), **electrical_info()}.items()}


def fmt(v) -> str:
    """A value for a human table."""
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, dict):
        return "; ".join(f"{k} = {fmt(x)}" for k, x in v.items()) or "none"
    if isinstance(v, (list, tuple)):
        return ", ".join(fmt(x) for x in v)
    if v is None:
        return "—"
    return str(v)


def command_line() -> str:
    """The command as typed (recorded in reports)."""
    return "regensus " + " ".join(sys.argv[1:])


def parse_speed(text: str, what: str = "--speed") -> float:
    """A speed option [m/s]: a bare number in m/s, ``60kmh`` in km/h (:func:`regensus.roads.checks.parse_speed`)."""
    from regensus.roads.checks import parse_speed as parse

    return parse(text, what)


def floats(text: str, what: str) -> list[float]:
    """Comma-separated numbers of an option."""
    try:
        vals = [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise SettingsError(f"{what} must be comma-separated numbers, got '{text}'") from None
    if not vals:
        raise SettingsError(f"{what} is empty: give comma-separated numbers, e.g. 1,10")
    return vals


def ranges(items: Optional[list[str]], what: str = "--range") -> dict[str, tuple[float, float]]:
    """``NAME=LOW:HIGH`` options as {name: (low, high)}."""
    from regensus.design.variables import check_parameter_name

    out = {}
    for item in items or []:
        if "=" not in item or ":" not in item:
            raise SettingsError(f"{what} expects NAME=LOW:HIGH (SI units), got '{item}'")
        name, rng = (s.strip() for s in item.split("=", 1))
        check_parameter_name(name)
        try:
            lo, hi = (float(x) for x in rng.split(":"))
        except ValueError:
            raise SettingsError(f"{what} {name}: LOW:HIGH must be two numbers, got '{rng}'") from None
        if not lo < hi:
            raise SettingsError(f"{what} {name}: need LOW < HIGH, got {lo} >= {hi}")
        out[name] = (lo, hi)
    return out
