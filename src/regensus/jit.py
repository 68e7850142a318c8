"""Telling the user when a compiled kernel is being compiled (numba's event API).

regensus's time-domain kernels are compiled by numba on first use and cached on
disk (``cache=True``), so only the first run after installing (or after a
kernel's source changed) compiles. :func:`announce_compiles` installs a numba
``numba:compile`` listener that prints ``compiling <kernel> (first run only) …``
on a stream when a regensus kernel starts compiling, and how long it took when
it ends. Loading a kernel from the disk cache fires no compile event, so nothing
is printed then. The CLI installs it for interactive sessions (stderr is a
terminal), so that piped and ``--json`` output stays unchanged.

Kernels compiled on demand (:func:`njit`): importing numba and loading a cached kernel costs a
process about 0.5-1 s (numba's first dispatch also imports ``scipy.linalg``), far more than a
small problem's arithmetic. A module whose kernels are declared with :func:`njit` instead of
``numba.njit`` does not import numba; each call site asks :func:`interpret` whether to run the
kernel's own Python source (the same code, evaluated by the interpreter, about 8 µs a point)
or the compiled kernel. Interpreted runs are taken while numba is not loaded and the process
has evaluated fewer than :data:`INTERPRETED_POINTS` points so: at most about the cost of loading
numba, after which every call is compiled. The two agree to rounding (the compiled kernels use
``fastmath``); one-shot commands such as ``regensus harmonic`` and ``regensus random`` on one
design answer without loading numba.
"""

from __future__ import annotations

import sys
import time
import types
from typing import IO, Any

_INSTALLED: list[Any] = []

#: points (designs × frequencies) a process evaluates with the interpreted kernels before it loads numba:
#: 50 000 points at ~8 µs each take ~0.4 s, about what importing numba and loading the cached kernels costs
INTERPRETED_POINTS = 50_000
_POLICY: dict[str, Any] = {"interpreted": 0, "compiled_only": False}
_COMPILED: dict[str, dict[str, Any]] = {}
_INTERPRETED: dict[str, dict[str, Any]] = {}


class Kernel:
    """A kernel declared with :func:`njit`: the Python function, compiled with numba on first call.

    Calling it runs the compiled kernel (numba is imported then, and every kernel of the module is
    compiled or loaded from the disk cache; the module's names are rebound to numba's dispatchers, so
    that kernels calling kernels compile). :meth:`interpreted` gives the same source run by Python.
    Other attributes (``signatures``, ``stats``, …) are the compiled dispatcher's.
    """

    def __init__(self, fn: Any, options: dict[str, Any]) -> None:
        self.py_func = fn
        self.options = options
        self.__name__ = fn.__name__
        self.__qualname__ = fn.__qualname__
        self.__module__ = fn.__module__
        self.__doc__ = fn.__doc__

    def compiled(self) -> Any:
        """numba's dispatcher of this kernel (imports numba on first use)."""
        return _compiled_namespace(self.py_func.__module__)[self.py_func.__name__]

    def interpreted(self) -> Any:
        """This kernel's Python source as a plain function, calling its module's other kernels interpreted too."""
        return interpreted(self)

    def __call__(self, *args: Any) -> Any:
        return self.compiled()(*args)

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(name)
        return getattr(self.compiled(), name)


def njit(**options: Any):
    """``numba.njit(**options)``, compiled on the first compiled call instead of importing numba (see :class:`Kernel`)."""

    def declare(fn: Any) -> Kernel:
        return Kernel(fn, options)

    return declare


def _compiled_namespace(modname: str) -> dict[str, Any]:
    ns = _COMPILED.get(modname)
    if ns is None:
        import numba

        announce_compiles()  # "compiling … (first run only)" on an interactive stderr
        module = sys.modules[modname]
        ns = {
            name: numba.njit(**k.options)(k.py_func)
            for name, k in vars(module).items()
            if isinstance(k, Kernel) and k.py_func.__module__ == modname
        }
        for name, dispatcher in ns.items():  # numba resolves a kernel's callees in its module's globals
            setattr(module, name, dispatcher)
        _COMPILED[modname] = ns
    return ns


def compiled(kernel: Any) -> Any:
    """numba's dispatcher of a :class:`Kernel` (anything else is returned as it is): for a module that calls
    another module's kernel from its own ``numba.njit`` code."""
    return kernel.compiled() if isinstance(kernel, Kernel) else kernel


def interpreted(kernel: Any) -> Any:
    """The Python source of a :class:`Kernel` (or of its dispatcher, once compiled), as a plain function whose
    calls to the module's other kernels are interpreted too (a copy of the module's namespace)."""
    fn = kernel.py_func
    modname = fn.__module__
    ns = _INTERPRETED.get(modname)
    if ns is None:
        ns = dict(vars(sys.modules[modname]))
        for name, obj in list(ns.items()):
            src = getattr(obj, "py_func", None)
            if (isinstance(obj, Kernel) or type(obj).__name__ == "CPUDispatcher") and src is not None:
                if getattr(src, "__module__", None) == modname:
                    plain = types.FunctionType(src.__code__, ns, src.__name__, src.__defaults__, src.__closure__)
                    plain.__qualname__, plain.__doc__ = src.__qualname__, src.__doc__
                    ns[name] = plain
        _INTERPRETED[modname] = ns
    return ns[fn.__name__]


def interpret(n_points: int) -> bool:
    """Whether a kernel call over ``n_points`` runs interpreted (and counts them): numba not loaded, within
    :data:`INTERPRETED_POINTS` for the process, and :func:`prefer_compiled` not called."""
    if _POLICY["compiled_only"] or "numba" in sys.modules:
        return False
    if _POLICY["interpreted"] + n_points > INTERPRETED_POINTS:
        return False
    _POLICY["interpreted"] += n_points
    return True


def prefer_compiled() -> None:
    """Run every later kernel call of this process compiled (``python -m regensus.warmup`` compiles them all)."""
    _POLICY["compiled_only"] = True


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
