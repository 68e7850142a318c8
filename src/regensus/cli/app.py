"""The ``regensus`` command: a thin layer over the Python API.

Every command takes ``--json`` (the machine-readable result alone on stdout);
those that run a model take ``--preset`` and ``--set NAME=VALUE`` (repeatable;
README.md lists which, checked by tests/test_docs.py). Bad input exits with
code 2 and one line on stderr. The commands live in one module per
group (:mod:`~regensus.cli.analyses`, :mod:`~regensus.cli.simulate`,
:mod:`~regensus.cli.studies`, :mod:`~regensus.cli.design`) and are
registered here, explicitly, by name: a command's module is imported when the
command is looked up (:class:`LazyCommands`), so that ``regensus modes`` loads
the analyses alone.
"""

from __future__ import annotations

import importlib
import inspect
import sys
from collections.abc import Callable, Iterator, MutableMapping
from typing import Any

import typer
from typer.core import TyperGroup

from regensus.cli import fmu
from regensus.cli.common import guard
from regensus.errors import RegensusError

COMMANDS: tuple[tuple[str, str, str], ...] = (  # (command name, module, function), in `regensus --help` order
    ("presets", "analyses", "presets"),
    ("modes", "analyses", "modes"),
    ("harmonic", "analyses", "harmonic"),
    ("random", "analyses", "random_road"),
    ("loop", "analyses", "loop"),
    ("response", "analyses", "response"),
    ("simulate", "simulate", "simulate"),
    ("iri", "roads", "iri_command"),
    ("route", "route", "route_command"),
    ("run", "studies", "run"),
    ("sensitivity", "design", "sensitivity"),
    ("optimize", "design", "optimize"),
    ("bench-sweep", "design", "bench_sweep_cmd"),
    ("sweep", "design", "sweep"),
    ("gallery", "studies", "gallery"),
)
STUDY_COMMANDS: tuple[tuple[str, str, str], ...] = (
    ("rig-efficiency", "studies", "rig_efficiency"),
    ("vehicle", "studies", "vehicle_study"),
    ("laws", "studies", "law_study"),
)


def short_help(fn: Callable[..., Any]) -> str:
    """A command's line in its group's listing: the first paragraph of its docstring, whole (click otherwise
    cuts it at about 45-60 characters with '...', mid-sentence)."""
    doc = inspect.getdoc(fn) or ""
    return " ".join(doc.split("\n\n")[0].split())


def command_function(module: str, name: str) -> Callable[..., Any]:
    """The function of a command: ``regensus.cli.<module>.<name>`` (imports the module)."""
    return getattr(importlib.import_module(f"regensus.cli.{module}"), name)


def build_command(name: str, module: str, attr: str) -> Any:
    """The click command of one registered command, built as the group would build it."""
    fn = command_function(module, attr)
    one = typer.Typer(add_completion=False, pretty_exceptions_enable=False, rich_markup_mode=None)
    one.command(name, short_help=short_help(fn))(guard(fn))
    return typer.main.get_command(one)


class LazyCommands(MutableMapping):
    """A group's commands by name, in listing order: a registered command is built (its module imported) on
    first look-up, so that running one command imports only its own module; the names are known up front
    (listings, "did you mean")."""

    def __init__(self, eager: MutableMapping[str, Any], lazy: tuple[tuple[str, str, str], ...]) -> None:
        self._specs = {name: (module, attr) for name, module, attr in lazy}
        self._built: dict[str, Any] = {}
        self._eager = eager
        self._order = [*self._specs, *(n for n in eager if n not in self._specs)]

    def __getitem__(self, name: str) -> Any:
        if name in self._eager:
            return self._eager[name]
        if name not in self._built:
            module, attr = self._specs[name]  # KeyError for an unknown name, as a dict
            self._built[name] = build_command(name, module, attr)
        return self._built[name]

    def __setitem__(self, name: str, cmd: Any) -> None:
        self._eager[name] = cmd
        if name not in self._order:
            self._order.append(name)

    def __delitem__(self, name: str) -> None:
        self._eager.pop(name, None)
        self._built.pop(name, None)
        self._specs.pop(name, None)
        self._order.remove(name)

    def __iter__(self) -> Iterator[str]:
        return iter(list(self._order))

    def __len__(self) -> int:
        return len(self._order)

    def __contains__(self, name: object) -> bool:
        return name in self._order


class _RootGroup(TyperGroup):
    LAZY: tuple[tuple[str, str, str], ...] = COMMANDS

    def __init__(self, **attrs: Any) -> None:
        super().__init__(**attrs)
        self.commands = LazyCommands(self.commands, self.LAZY)

    def list_commands(self, ctx: Any) -> list[str]:
        return list(self.commands)


class _StudyGroup(_RootGroup):
    LAZY = STUDY_COMMANDS


# rich_markup_mode=None: help texts are shown as written, so units in brackets ("[m]", "[m/s]") and road
# forms such as "chirp:A:F0:F1:T" are not taken for Rich markup or emoji codes
app = typer.Typer(
    cls=_RootGroup,
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    help="regensus: design, simulate and evaluate energy-harvesting vehicle suspensions.",
)
study_app = typer.Typer(
    cls=_StudyGroup,
    no_args_is_help=True,
    rich_markup_mode=None,
    help="Reproduce the published studies' tables and figures.",
)


def _show_version(value: bool) -> None:
    if value:
        from regensus.version import __version__

        typer.echo(f"regensus {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_show_version, is_eager=True, help="print the version and exit"
    ),
) -> None:
    """regensus: design, simulate and evaluate energy-harvesting vehicle suspensions."""


app.add_typer(study_app, name="study", short_help=inspect.cleandoc(study_app.info.help or ""))
app.add_typer(fmu.app, name="fmu", short_help=fmu.HELP)


def main() -> None:
    """Console entry point: usage errors are one line with a ``--help`` hint, exit code 2."""
    try:
        code = app(standalone_mode=False)
    except typer.Abort:
        typer.echo("interrupted", err=True)
        sys.exit(130)
    except typer.TyperException as e:  # click's usage errors, as typer raises them
        ctx = getattr(e, "ctx", None)
        if type(e).__name__ == "NoArgsIsHelpError" and ctx is not None:  # bare `regensus` / `regensus study`
            typer.echo(ctx.get_help())
            sys.exit(0)
        message = " ".join(e.format_message().split())
        where = ctx.command_path if ctx is not None else "regensus"
        typer.echo(f"error: {message} (see `{where} --help`)", err=True)
        sys.exit(getattr(e, "exit_code", 2))
    except RegensusError as e:  # pragma: no cover - commands guard themselves
        typer.echo(f"error: {e}", err=True)
        sys.exit(2)
    sys.exit(code if isinstance(code, int) else 0)
