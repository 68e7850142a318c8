"""Telling the user when a compiled kernel is being compiled (numba's event API).

regensus's time-domain kernels are compiled by numba on first use and cached on
disk (``cache=True``), so only the first run after installing (or after a
kernel's source changed) compiles. :func:`announce_compiles` installs a numba
``numba:compile`` listener that prints ``compiling <kernel> (first run only) …``
on a stream when a regensus kernel starts compiling, and how long it took when
it ends. Loading a kernel from the disk cache fires no compile event, so nothing
is printed then. The CLI installs it for interactive sessions (stderr is a
terminal), so that piped and ``--json`` output stays unchanged.
"""

from __future__ import annotations

import sys
import time
from typing import IO, Any

_INSTALLED: list[Any] = []


def _kernel_name(event: Any) -> str | None:
    """``module.function`` of the dispatcher an event is about, if it is one of regensus's."""
    data = event.data if isinstance(event.data, dict) else {}
    dispatcher = data.get("dispatcher")
    fn = getattr(dispatcher, "py_func", None)
    module = getattr(fn, "__module__", "") or ""
    if fn is None or not module.startswith("regensus."):
        return None
    return f"{module}.{fn.__qualname__}"


def make_listener(stream: IO[str]):
    """A numba event listener printing one line per outermost regensus compile on ``stream``."""
    from numba.core import event

    class CompileNotice(event.Listener):
        def __init__(self) -> None:
            self.depth = 0
            self.started = 0.0
            self.name = ""

        def on_start(self, ev) -> None:
            name = _kernel_name(ev)
            if name is None:
                return
            if self.depth == 0:
                self.started, self.name = time.perf_counter(), name
                print(f"compiling {name} (first run only; cached on disk afterwards) …", file=stream, flush=True)
            self.depth += 1

        def on_end(self, ev) -> None:
            if _kernel_name(ev) is None:
                return
            self.depth -= 1
            if self.depth == 0:
                print(f"compiled {self.name} in {time.perf_counter() - self.started:.1f} s", file=stream, flush=True)

    return CompileNotice()


def announce_compiles(stream: IO[str] | None = None, *, only_interactive: bool = True) -> bool:
    """Print a line on ``stream`` (default stderr) whenever a regensus kernel is compiled.

    Parameters
    ----------
    stream : file-like, optional
        Where to print; default ``sys.stderr``.
    only_interactive : bool, default True
        Install only when ``stream`` is a terminal (the CLI's choice: pipes and ``--json`` stay clean).

    Returns
    -------
    bool
        Whether a listener is installed (once per process).
    """
    stream = sys.stderr if stream is None else stream
    if _INSTALLED:
        return True
    if only_interactive and not (hasattr(stream, "isatty") and stream.isatty()):
        return False
    from numba.core import event

    listener = make_listener(stream)
    event.register("numba:compile", listener)
    _INSTALLED.append(listener)
    return True
