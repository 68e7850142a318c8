"""CLI command ``regensus gallery``: every figure and table of SPEC.md, regenerated from the presets.

Registered on :data:`regensus.cli.app` on import; a thin layer over
:func:`regensus.gallery.run_gallery`.
"""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

import typer

from .cli import JsonOpt, _emit, _guard, app  # noqa: F401


@app.command("gallery")
@_guard
def gallery(output: Path = typer.Option(Path("out/gallery"), "--output", "-o",
                                        help="folder for report.html, figures/, tables (CSV) and summary.json"),
            fidelity: str = typer.Option("switched", "--fidelity", help="harvesting chain on the rig: switched | averaged"),
            quick: bool = typer.Option(False, "--quick", help="shorten every simulation (every figure is still produced)"),
            as_json: bool = JsonOpt):
    """Regenerate every figure and table of SPEC.md (both studies) from the presets into one self-contained report."""
    from .gallery import run_gallery

    args = ["regensus", "gallery", "--output", str(output), "--fidelity", fidelity] + (["--quick"] if quick else [])
    show = sys.stderr.isatty() and not as_json
    from rich.progress import Progress

    with Progress(disable=not show, transient=True) as bar:
        task = bar.add_task("gallery", total=None)
        res = run_gallery(output, fidelity=fidelity, quick=quick, command=shlex.join(args),
                          progress=lambda msg: bar.update(task, description=msg))
    if as_json:
        _emit(True, {k: res[k] for k in ("report", "output", "summary_json", "elapsed_s", "fidelity", "quick",
                                         "figures", "tables", "headline")})
        return
    typer.echo(f"gallery written to {res['report']}: {len(res['figures'])} figures, {len(res['tables'])} tables "
               f"({res['elapsed_s']:.1f} s)")
