"""The ``regensus`` command: a thin layer over the Python API.

Every command takes ``--json`` (the machine-readable result alone on stdout);
those that run a model take ``--preset`` and ``--set NAME=VALUE`` (repeatable;
README.md lists which, checked by tests/test_docs.py). Bad input exits with
code 2 and one line on stderr. The commands live in one module per
group (:mod:`~regensus.cli.analyses`, :mod:`~regensus.cli.simulate`,
:mod:`~regensus.cli.studies`, :mod:`~regensus.cli.design`) and are
registered here, explicitly.
"""

from __future__ import annotations

import inspect
import sys
from collections.abc import Callable
from typing import Any

import typer

from regensus.cli import analyses, design, fmu, roads, route, simulate, studies
from regensus.cli.common import guard
from regensus.errors import RegensusError

# rich_markup_mode=None: help texts are shown as written, so units in brackets ("[m]", "[m/s]") and road
# forms such as "chirp:A:F0:F1:T" are not taken for Rich markup or emoji codes
app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
    help="regensus: design, simulate and evaluate energy-harvesting vehicle suspensions.",
)
study_app = typer.Typer(
    no_args_is_help=True, rich_markup_mode=None, help="Reproduce the published studies' tables and figures."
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


COMMANDS: tuple[tuple[str, Callable[..., Any]], ...] = (  # (command name, function), in `regensus --help` order
    ("presets", analyses.presets),
    ("modes", analyses.modes),
    ("harmonic", analyses.harmonic),
    ("random", analyses.random_road),
    ("loop", analyses.loop),
    ("response", analyses.response),
    ("simulate", simulate.simulate),
    ("iri", roads.iri_command),
    ("route", route.route_command),
    ("run", studies.run),
    ("sensitivity", design.sensitivity),
    ("optimize", design.optimize),
    ("bench-sweep", design.bench_sweep_cmd),
    ("sweep", design.sweep),
    ("gallery", studies.gallery),
)
STUDY_COMMANDS: tuple[tuple[str, Callable[..., Any]], ...] = (
    ("rig-efficiency", studies.rig_efficiency),
    ("vehicle", studies.vehicle_study),
    ("laws", studies.law_study),
)


def short_help(fn: Callable[..., Any]) -> str:
    """A command's line in its group's listing: the first paragraph of its docstring, whole (click otherwise
    cuts it at about 45-60 characters with '...', mid-sentence)."""
    doc = inspect.getdoc(fn) or ""
    return " ".join(doc.split("\n\n")[0].split())


for _name, _fn in COMMANDS:
    app.command(_name, short_help=short_help(_fn))(guard(_fn))
for _name, _fn in STUDY_COMMANDS:
    study_app.command(_name, short_help=short_help(_fn))(guard(_fn))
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
