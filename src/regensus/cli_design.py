"""CLI commands of the design studies (SPEC §5): registered on :data:`regensus.cli.app` on import.

Write each command as ``@app.command()`` + ``@_guard`` like those in ``cli.py``.
"""

from __future__ import annotations

from .cli import _emit, _guard, _model, app  # noqa: F401
