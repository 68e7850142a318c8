"""Progress bars for long work: a count, the elapsed time and an ETA on stderr (rich).

Every long API call takes ``progress: bool = False``; the CLI passes ``True``
unless ``--json`` is given. A bar is drawn only when stderr is a terminal, so
pipes, logs and the JSON output stay clean.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Protocol


class Advance(Protocol):
    def __call__(self, n: int = 1, description: str | None = None) -> None: ...


def _silent(n: int = 1, description: str | None = None) -> None:
    """The stand-in of :func:`progress_bar` when no bar is drawn."""


def bar_columns(label: str | None = None, unit: str = "", fields: tuple[str, ...] = ()) -> tuple:
    """The columns of every regensus progress bar: the task's description (or a fixed ``label``), the bar,
    ``n/N`` and its ``unit``, the task ``fields`` named (e.g. a rate), the elapsed time and the ETA."""
    from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn, TimeRemainingColumn

    return (
        TextColumn(label if label is not None else "{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        *((TextColumn(unit),) if unit else ()),
        *(TextColumn(f"{{task.fields[{f}]}}") for f in fields),
        TextColumn("elapsed"),
        TimeElapsedColumn(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
    )


@contextmanager
def progress_bar(total: int, description: str, enabled: bool = True) -> Iterator[Advance]:
    """A progress bar over ``total`` steps; yields ``advance(n=1, description=None)``.

    Parameters
    ----------
    total : int
        Number of steps (runs, generations, figures).
    description : str
        What is being done, e.g. ``"rig efficiency: 1.5 Hz"``; ``advance`` may replace it.
    enabled : bool, default True
        Draw the bar (only when stderr is a terminal).
    """
    if not (enabled and sys.stderr.isatty()):
        yield _silent
        return
    from rich.console import Console
    from rich.progress import Progress

    columns = bar_columns()
    with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task(description, total=total)

        def advance(n: int = 1, description: str | None = None) -> None:
            if description:
                bar.update(task, advance=n, description=description)
            else:
                bar.update(task, advance=n)

        yield advance
