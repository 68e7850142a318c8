"""Shared helpers of the CLI tests: run a command through typer's runner."""

import contextlib
import io
import json
import sys
from unittest import mock

from typer.testing import CliRunner

from regensus.cli import app

runner = CliRunner()


def run_json(*args):
    """Run ``regensus ARGS --json``; assert exit 0 and return the parsed stdout."""
    res = runner.invoke(app, [*args, "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def run_error(*args):
    """Run ``regensus ARGS``; assert exit code 2 and exactly one readable line on stderr; return it."""
    res = runner.invoke(app, list(args))
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.stderr.strip().splitlines() if ln]
    assert len(lines) == 1 and "Traceback" not in res.output, res.stderr
    return lines[0]


def run_main(args: list[str]) -> tuple[int, str, str]:
    """``regensus ARGS`` in-process through the console entry point (whose usage errors are one line)."""
    from regensus.cli.app import main

    out, err = io.StringIO(), io.StringIO()
    code: object = 0
    with mock.patch.object(sys, "argv", ["regensus", *args]), contextlib.redirect_stdout(out):
        with contextlib.redirect_stderr(err):
            try:
                main()
            except SystemExit as e:
                code = e.code
    return (code if isinstance(code, int) else 1), out.getvalue(), err.getvalue()
