"""Reading user files with one-line errors, and JSON-ready values."""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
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
    text = read_text(p, f"{kind} file", MAX_TOML_BYTES, "a TOML file", missing_hint="")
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


# ----------------------------------------------------------------------------- numeric CSV files
#: the UTF-8 byte-order mark a text file may start with
_UTF8_BOM = b"\xef\xbb\xbf"


def read_text(
    path: str | Path,
    kind: str,
    max_bytes: int,
    what: str = "a text CSV file",
    missing_hint: str = " (a route's paths are relative to the route file)",
) -> str:
    """The text of the file ``path`` (a ``kind`` file, e.g. "road profile"), for the numeric readers.

    UTF-8 with or without a byte-order mark (the mark is dropped); raises
    :class:`InputFileError` in one line naming the file and the fix, never echoing its content, for a path that
    is not a string or path, does not exist or is not a regular file, a file over ``max_bytes``, a binary file
    (NUL bytes) and text in another encoding (Latin-1, Windows-1252: save it as UTF-8).
    """
    import os

    if not isinstance(path, (str, os.PathLike)):
        raise InputFileError(f"a {kind} must be given as the path of {what}, got {type(path).__name__}")
    p = Path(path)
    if not str(path).strip():
        raise InputFileError(f"the {kind} path is empty: give the path of {what}")
    try:
        if not p.exists():
            raise InputFileError(f"cannot read {kind} '{p}': it does not exist; check the path{missing_hint}")
        if not p.is_file():
            raise InputFileError(f"{kind} '{p}' is not a regular file: give the path of {what}")
        size = p.stat().st_size
        if size > max_bytes:
            raise InputFileError(
                f"{kind} '{p}' is {size / 2**20:.3g} MiB, more than the {max_bytes / 2**20:.3g} MiB read into "
                "memory: thin or split it"
            )
        with p.open("rb") as f:
            raw = f.read(max_bytes + 1)
    except InputFileError:
        raise
    except OSError as e:
        raise InputFileError(f"cannot read {kind} '{p}': {e.strerror or type(e).__name__}; check the path") from None
    if len(raw) > max_bytes:
        raise InputFileError(f"{kind} '{p}' is larger than {max_bytes / 2**20:.3g} MiB: thin or split it")
    if raw.startswith((b"\xff\xfe", b"\xfe\xff")):
        raise InputFileError(f"{kind} '{p}' is UTF-16, not UTF-8 text (a 'Unicode text' export): save it as UTF-8")
    if raw.startswith(_UTF8_BOM):  # a spreadsheet's 'CSV UTF-8' starts with a byte-order mark: not data
        raw = raw[len(_UTF8_BOM) :]
    if b"\x00" in raw:
        raise InputFileError(f"{kind} '{p}' is not a text file (it holds NUL bytes): give {what}")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise InputFileError(
            f"{kind} '{p}' is not UTF-8 text (byte {e.start} is not UTF-8; Latin-1 or Windows-1252?): save it as "
            "UTF-8 (a spreadsheet's 'CSV UTF-8')"
        ) from None
    return text


def _cells(line: str) -> list[str]:
    """The cells of a data line: comma or whitespace (spaces, tabs) separated (a comma line keeps its empty cells,
    so that a missing value is not read as the next one)."""
    if "," in line:
        return [_unquote(c) for c in line.split(",")]
    return [_unquote(c) for c in line.split()]


def _unquote(cell: str) -> str:
    """A cell without its spaces and one pair of surrounding double quotes (a spreadsheet may quote numbers)."""
    c = cell.strip()
    return c[1:-1].strip() if len(c) >= 2 and c[0] == c[-1] == '"' else c


def _number(cell: str) -> float | None:
    try:
        return float(cell)
    except ValueError:
        return None


@dataclass(frozen=True)
class NumericTable:
    """The numbers of a CSV file: ``data`` (N, k) and the file's ``lines`` (1-based) they came from."""

    data: np.ndarray
    lines: tuple[int, ...]
    header: tuple[str, ...] | None = None

    def line(self, row: int) -> int:
        """The file line (1-based) of data row ``row`` (0-based)."""
        return self.lines[row]


def read_numeric_csv(
    path: str | Path,
    kind: str,
    columns: tuple[int, ...],
    names: str,
    max_bytes: int,
    *,
    min_rows: int = 2,
    header: tuple[str, ...] | None = None,
) -> NumericTable:
    """The one reader of the package's numeric CSV files (road profiles, speed traces, OCV tables, damper maps).

    Parameters
    ----------
    path : str or Path
        The file: UTF-8, with or without a byte-order mark (:func:`read_text`).
    kind : str
        What the file is, for messages ("road profile").
    columns : tuple of int
        The accepted column counts (every data row has the same).
    names : str
        The columns' names and units, for messages.
    max_bytes : int
        The largest file read into memory.
    min_rows : int, default 2
        The fewest data rows.
    header : tuple of str, optional
        A header that must be present, as these column names (case-insensitive). Without it, the first
        non-comment line is a header when none of its cells is a number; a line with some numeric cells is
        data, so a header never takes a data row with it.

    Cells are separated by commas, tabs or spaces (a semicolon, a decimal-comma locale's separator, is refused),
    and may be double-quoted; ``#`` starts a comment;
    blank lines and a spreadsheet's ``sep=`` first line are skipped.
    Raises :class:`InputFileError` in one line, naming the file and the line, never echoing the content: for
    what :func:`read_text` refuses, a cell that is not a number, an empty cell, a NaN or infinite value, a
    semicolon, a row of another column count, a missing or wrong required header, and too few rows.
    """
    text = read_text(path, kind, max_bytes)
    p = Path(path)
    want = " or ".join(map(str, columns))
    rows: list[list[float]] = []
    lines: list[int] = []
    head: tuple[str, ...] | None = None
    width = None
    for n, raw_line in enumerate(text.splitlines(), start=1):
        line = raw_line.split("#", 1)[0].strip()
        if not line or (not rows and head is None and line.lower().startswith("sep=")):  # a spreadsheet's hint
            continue
        if ";" in line:  # a decimal-comma locale's separator: "1,5;2" cannot be read unambiguously
            raise InputFileError(
                f"cannot parse {kind} '{p}' at line {n}: cells separated by ';' (a decimal-comma locale?): separate "
                f"them by commas, tabs or spaces and use '.' for decimals ({names})"
            )
        cells = _cells(line)
        values = [_number(c) for c in cells]
        if not rows and head is None and (header is not None or all(v is None for v in values)):
            head = tuple(cells)
            if header is not None and tuple(h.lower() for h in head) != tuple(h.lower() for h in header):
                raise InputFileError(f"{kind} '{p}', line {n}: the header must be '{','.join(header)}' ({names})")
            continue
        if any(c == "" for c in cells):
            raise InputFileError(
                f"cannot parse {kind} '{p}' at line {n}: an empty cell; every row must have {want} numbers ({names})"
            )
        if any(v is None for v in values):
            col = next(j for j, v in enumerate(values) if v is None) + 1
            hint = " (a header line has no numbers)" if not rows and head is None else ""
            if rows or head is not None:
                hint = " (only the first line may be a header)"
            raise InputFileError(
                f"cannot parse {kind} '{p}' at line {n} (data row {len(rows)}, column {col}): the cells must be "
                f"numbers{hint}; expected numeric columns {names}"
            )
        if not all(math.isfinite(v) for v in values):  # type: ignore[arg-type]
            raise InputFileError(
                f"{kind} '{p}', line {n} (data row {len(rows)}): a NaN or infinite value; values must be finite: remove "
                "or fill that row"
            )
        if width is None:
            width = len(values)
        if len(values) != width or width not in columns:
            raise InputFileError(
                f"{kind} '{p}' must have exactly {want} columns ({names}) on every row; line {n} has {len(values)}"
            )
        rows.append(values)  # type: ignore[arg-type]
        lines.append(n)
    _check_rows_found(len(rows), min_rows, header is not None and head is None, kind, p, header, names)
    data = np.array(rows, dtype=float)
    data.setflags(write=False)
    return NumericTable(data, tuple(lines), head)


def _check_rows_found(n_rows: int, min_rows: int, no_header: bool, kind: str, p: Path, header, names: str) -> None:
    """After the last line of :func:`read_numeric_csv`: the header it needs (``no_header``: none found), then at
    least one and at least ``min_rows`` data rows; each refusal one line naming the file."""
    if no_header:
        raise InputFileError(f"{kind} '{p}' is empty: give the header '{','.join(header)}' and rows ({names})")
    if not n_rows:
        raise InputFileError(
            f"{kind} '{p}' has no rows of numbers (no data rows after the header and comments); expected numeric columns {names}"
        )
    if n_rows < min_rows:
        raise InputFileError(
            f"{kind} '{p}' has {n_rows} data row{'s' if n_rows != 1 else ''}, fewer than {min_rows}: "
            f"give at least {min_rows} data rows ({names})"
        )


def numeric_csv_columns(path: str | Path, max_bytes: int) -> int | None:
    """The column count of the first data row of a numeric CSV file (by the rules of :func:`read_numeric_csv`),
    or None when the file cannot be read or has no numeric row (the reader then says why)."""
    try:
        text = read_text(path, "file", max_bytes)
    except InputFileError:
        return None
    for raw_line in text.splitlines():
        line = raw_line.split("#", 1)[0].strip()
        if line and not line.lower().startswith("sep="):
            cells = _cells(line)
            if all(_number(c) is not None for c in cells):
                return len(cells)
            if any(_number(c) is not None for c in cells):
                return None
    return None
