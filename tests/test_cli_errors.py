"""The console entry point's error contract, run as a user runs it (a subprocess of ``python -m regensus.cli``).

Usage errors: exactly one ``error: …`` line on stderr with a ``--help`` hint, exit code 2, no traceback.
Output paths that cannot be written: one line, exit code 2. Plausibility warnings: ``warning:`` lines on
stderr and a ``warnings`` list in the JSON, exit code 0.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "regensus.cli", *args], capture_output=True, text=True, timeout=300, check=False
    )


@pytest.mark.parametrize(
    ("args", "expect"),
    [
        (("modes", "--bogus"), "No such option: --bogus"),
        (("harmonic", "-f", "1"), "Missing option '--amplitude'"),
        (("harmonic", "-f", "x", "-a", "1"), "Invalid value for '--frequency'"),
        (("nocommand",), "No such command 'nocommand'"),
        (("study", "nothing"), "No such command 'nothing'"),
    ],
)
def test_usage_errors_are_one_line(args, expect):
    res = _run(*args)
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    assert expect in lines[0] and "--help" in lines[0]
    assert "Traceback" not in res.stderr and res.stdout == ""


def test_bare_command_prints_help_and_exits_0():
    res = _run()
    assert res.returncode == 0 and res.stdout.startswith("Usage: ") and "Commands" in res.stdout


def test_unwritable_output_is_one_line(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    for target in (blocker, blocker / "sub", "/proc/regensus-x"):
        res = _run("response", "--output", str(target), "--json")
        lines = res.stderr.strip().splitlines()
        assert res.returncode == 2 and len(lines) == 1 and lines[0].startswith("error: "), (target, res.stderr)
        assert "Traceback" not in res.stderr


def test_warning_is_reported_and_listed_in_json():
    # 8 m typed for 8 mm: the answer is computed, flagged, and the exit code stays 0
    res = _run("harmonic", "-f", "1", "-a", "8", "--json")
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)
    assert data["warnings"] and all(w in res.stderr for w in data["warnings"])
    assert all(line.startswith("warning: ") for line in res.stderr.strip().splitlines())
