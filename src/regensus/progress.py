"""Progress bars for long work: a count, the elapsed time and an ETA on stderr (rich).

Every long API call takes ``progress: bool = False``; the CLI passes ``True``
unless ``--json`` is given. A bar is drawn only when stderr is a terminal, so
pipes, logs and the JSON output stay clean. While a bar is drawn, a line the
CLI prints on stderr (a ``warning: …``) goes through the bar's console with
:func:`print_above_bar`, above the bar, instead of into its line.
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


#: the consoles of the bars being drawn now, innermost last (:func:`live_progress` adds and removes them)
_LIVE: list = []


def print_above_bar(text: str) -> bool:
    """Print the line ``text`` above the innermost bar being drawn (rich moves the bar down a line), as written
    (no markup, no wrapping but the terminal's); False, printing nothing, when no bar is drawn."""
    if not _LIVE:
        return False
    _LIVE[-1].print(text, markup=False, highlight=False, emoji=False, soft_wrap=True)
    return True


def bar_console():
    """The console a bar draws on: stderr's when it is a terminal, else None (no bar is drawn)."""
    if not sys.stderr.isatty():
        return None
    from rich.console import Console

    return Console(stderr=True)


def live_progress(*columns, console=None, **kwargs):
    """A rich ``Progress`` on ``console`` (default :func:`bar_console`, disabled when that is None) that,
    while it is drawn, is where :func:`print_above_bar` prints."""
    return _bar_class()(*columns, console=console if console is not None else bar_console(), **kwargs)


def _bar_class():
    global _BAR_CLASS
    if _BAR_CLASS is None:
        from rich.progress import Progress

        class _Bar(Progress):
            def start(self) -> None:
                super().start()
                if not self.disable and self.console is not None:
                    _LIVE.append(self.console)

            def stop(self) -> None:
                if self.console in _LIVE:
                    _LIVE.remove(self.console)
                super().stop()

        _BAR_CLASS = _Bar
    return _BAR_CLASS


_BAR_CLASS: type | None = None


def bar_columns(label: str | None = None, unit: str = "", fields: tuple[str, ...] = ()) -> tuple:
    """The columns of every regensus progress bar: the task's description (or a fixed ``label``), the bar,
    ``n/N`` and its ``unit``, the task ``fields`` named (e.g. a rate), the elapsed time and the ETA.

    The description takes the width the others leave and wraps onto more lines in a narrow terminal; no column
    is cut with '…' (rich's default)."""
    from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn, TimeRemainingColumn
    from rich.table import Column

    def whole() -> Column:
        return Column(overflow="fold", no_wrap=True)

    return (
        TextColumn(label if label is not None else "{task.description}", table_column=Column(overflow="fold", ratio=1)),
        BarColumn(bar_width=20),
        MofNCompleteColumn(table_column=whole()),
        *((TextColumn(unit, table_column=whole()),) if unit else ()),
        *(TextColumn(f"{{task.fields[{f}]}}", table_column=whole()) for f in fields),
        TextColumn("elapsed", table_column=whole()),
        TimeElapsedColumn(table_column=whole()),
        TextColumn("ETA", table_column=whole()),
        TimeRemainingColumn(table_column=whole()),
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
    console = bar_console() if enabled else None
    if console is None:
        yield _silent
        return
    with live_progress(*bar_columns(), console=console, transient=True) as bar:
        task = bar.add_task(description, total=total)

        def advance(n: int = 1, description: str | None = None) -> None:
            if description:
                bar.update(task, advance=n, description=description)
            else:
                bar.update(task, advance=n)

        yield advance
