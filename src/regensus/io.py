"""Reading user files with one-line errors."""

from __future__ import annotations

import tomllib
from pathlib import Path

from .errors import InputFileError


def read_toml(path: str | Path, kind: str) -> dict:
    """Parse the TOML file ``path`` (a ``kind`` file, e.g. "scenario"); :class:`InputFileError` if it can't be read."""
    p = Path(path)
    try:
        return tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputFileError(f"{kind} file '{p}' does not exist") from None
    except (OSError, UnicodeDecodeError) as e:
        raise InputFileError(f"cannot read {kind} file '{p}': {e}") from None
    except tomllib.TOMLDecodeError as e:
        raise InputFileError(f"{kind} file '{p}' is not valid TOML: {e}") from None
