"""Reading user files with one-line errors, and JSON-ready values."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

import numpy as np

from regensus.errors import InputFileError

#: largest TOML file (scenario, sweep) read into memory [bytes]; such files are a few kB
MAX_TOML_BYTES = 16 * 2**20


def read_toml(path: str | Path, kind: str) -> dict:
    """Parse the TOML file ``path`` (a ``kind`` file, e.g. "scenario").

    Raises :class:`InputFileError` in one line, never echoing the file's content, for a path that
    does not exist or is not a regular file, a file over :data:`MAX_TOML_BYTES`, one that is not
    UTF-8 or not valid TOML, and one nested too deeply to parse.
    """
    if not isinstance(path, (str, Path)):
        raise InputFileError(f"a {kind} file must be given as a path, got {type(path).__name__}")
    p = Path(path)
    try:
        if not p.exists():
            raise InputFileError(f"{kind} file '{p}' does not exist")
        if not p.is_file():
            raise InputFileError(f"{kind} file '{p}' is not a regular file: give the path of a TOML file")
        size = p.stat().st_size
        if size > MAX_TOML_BYTES:
            raise InputFileError(
                f"{kind} file '{p}' is {size / 2**20:.0f} MiB, more than the {MAX_TOML_BYTES / 2**20:.0f} MiB "
                f"a {kind} file may have: is it the right file?"
            )
        with p.open("rb") as f:
            raw = f.read(MAX_TOML_BYTES + 1)
        if len(raw) > MAX_TOML_BYTES:  # grew while being read
            raise InputFileError(f"{kind} file '{p}' is larger than {MAX_TOML_BYTES / 2**20:.0f} MiB")
        text = raw.decode("utf-8")
    except InputFileError:
        raise
    except OSError as e:
        raise InputFileError(f"cannot read {kind} file '{p}': {e.strerror or type(e).__name__}") from None
    except UnicodeDecodeError as e:
        raise InputFileError(f"{kind} file '{p}' is not UTF-8 text (byte {e.start}): save it as UTF-8") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise InputFileError(f"{kind} file '{p}' is not valid TOML: {e}") from None
    except RecursionError:
        raise InputFileError(
            f"{kind} file '{p}' is nested too deeply to read (tables or arrays inside each other): flatten it"
        ) from None


def json_ready(obj: Any) -> Any:
    """JSON-safe copy: numpy scalars become Python numbers, NaN/inf become None, tuples lists."""
    if isinstance(obj, dict):
        return {k: json_ready(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_ready(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, np.integer):
        return int(obj)
    return obj


def check_output_folder(path: str | Path, what: str = "output folder") -> Path:
    """Check, without creating anything, that ``path`` can become a writable folder; raise :class:`OutputError`.

    Refuses what :func:`output_folder` refuses (a file in the way, a pseudo filesystem, no write
    permission on the nearest existing parent). A command calls it before its work, so that a bad
    ``--output`` is refused at once, and creates the folder only when it writes (a refused run leaves
    nothing behind).
    """
    import os

    from regensus.errors import OutputError

    if not isinstance(path, (str, os.PathLike)):
        raise OutputError(f"{what} must be given as a path, got {type(path).__name__}")
    p = Path(path)
    resolved = p.resolve()
    if resolved.parts[1:2] and resolved.parts[1] in ("proc", "sys", "dev"):
        raise OutputError(
            f"{what} '{p}' is on a system pseudo-filesystem (/{resolved.parts[1]}): choose a normal folder"
        )
    if p.exists() and not p.is_dir():
        raise OutputError(f"{what} '{p}' exists and is not a folder: choose another path or remove the file")
    parent = resolved
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise OutputError(f"{what} '{p}': a part of the path is a file, not a folder: choose another path")
    if not os.access(parent, os.W_OK | os.X_OK):
        where = "is not writable" if parent == resolved else f"cannot be created in '{parent}' (not writable)"
        raise OutputError(f"{what} '{p}' {where}: choose a folder you can write")
    return p


def check_report_folder(path: str | Path, what: str = "report folder") -> Path:
    """:func:`check_output_folder` for a report: the folder and its ``figures`` sub-folder."""
    p = check_output_folder(path, what)
    check_output_folder(p / "figures", "figures folder")
    return p


def output_folder(path: str | Path, what: str = "output folder") -> Path:
    """Create the folder ``path`` (and its parents) for writing, or raise :class:`OutputError` in one line.

    Refuses a path that exists as a file, a parent that is a file, a read-only or
    pseudo filesystem (``/proc``, ``/sys``, ``/dev``), and a folder that cannot be
    written to (the checks of :func:`check_output_folder`).
    """
    import os

    from regensus.errors import OutputError

    p = check_output_folder(path, what)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise OutputError(f"{what} '{p}': a part of the path is a file, not a folder: choose another path") from None
    except NotADirectoryError:
        raise OutputError(f"{what} '{p}': a part of the path is a file, not a folder: choose another path") from None
    except PermissionError:
        raise OutputError(f"cannot create {what} '{p}': permission denied; choose a folder you can write") from None
    except OSError as e:
        raise OutputError(f"cannot create {what} '{p}': {e.strerror or e}; choose another folder") from None
    if not os.access(p, os.W_OK | os.X_OK):
        raise OutputError(f"{what} '{p}' is not writable: choose a folder you can write")
    return p


def os_error_message(e: OSError, path: str | Path | None = None) -> str:
    """One line for an :class:`OSError` met while writing (disk full, read-only, permission), with a fix."""
    import errno

    where = f" '{path or e.filename}'" if (path or e.filename) else ""
    fixes = {
        errno.ENOSPC: "the disk is full: free space or write elsewhere",
        errno.EROFS: "the filesystem is read-only: write elsewhere",
        errno.EACCES: "permission denied: choose a folder you can write",
        errno.EPERM: "permission denied: choose a folder you can write",
        errno.EISDIR: "it is a folder: give a file name",
        errno.ENOTDIR: "a part of the path is a file, not a folder",
        errno.EEXIST: "it already exists",
    }
    return f"cannot write{where}: {fixes.get(e.errno or 0, e.strerror or str(e))}"
