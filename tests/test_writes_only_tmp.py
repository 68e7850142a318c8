"""A refused command creates nothing; an accepted one writes only where it is told (issue 19).

Oracle: the checkout's file listing (names, sizes, modification times; tool caches excluded) before and
after, which must be identical: a refused command (exit 2) run from the repository root with its default
``--output`` (``out/...``) must not leave an output folder or a partial file behind, and commands that
succeed write only into the temporary folder given as ``--output``. ``conftest.pytest_sessionfinish``
applies the same check to the whole suite.
"""

from __future__ import annotations

import pytest
from typer.testing import CliRunner

from conftest import ROOT, checkout_files
from regensus.cli import app

REFUSED = [
    ["study", "rig-efficiency", "--preset", "wang_hybrid"],  # no electrical chain: refused after the --output check
    ["study", "rig-efficiency", "--duration", "-1"],
    ["study", "vehicle", "--preset", "li2019_car"],  # a quarter car where a vehicle is needed
    ["study", "laws", "--laws", "nonsense:1", "--output", "out/laws"],
    ["run", "no-such-scenario.toml"],
    ["response", "--f-min", "10", "--f-max", "1", "--output", "out/response"],
    ["simulate", "--road", "iso:Q:20", "--output", "out/sim"],
    ["simulate", "--preset", "li2019_rig", "--control", "constant:-5", "--output", "out/sim-chain"],
    ["sensitivity", "--points", "1", "--output", "out/sens"],
    ["optimize", "--case", "nope", "--output", "out/opt"],
    ["bench-sweep", "--settings", "abc", "--output", "out/bench"],
    ["sweep", "no-such-sweep.toml", "--output", "out/sweep"],
    ["gallery", "--only", "nothing", "--output", "out/gallery"],
]


@pytest.mark.parametrize("args", REFUSED, ids=lambda a: " ".join(a[:2]))
def test_refused_command_creates_nothing(args, monkeypatch):
    monkeypatch.chdir(ROOT)
    before = checkout_files()
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 2, res.output  # refused: one line, exit 2 (the error contract)
    assert checkout_files() == before, "a refused command changed the checkout"


ACCEPTED = [
    ["response", "--points", "20", "--output", "{tmp}/response"],
    ["simulate", "--road", "sine:2:0.01", "--duration", "0.5", "--output", "{tmp}/sim"],
    ["bench-sweep", "--settings", "400", "--step-duration", "1", "--output", "{tmp}/bench"],
]


@pytest.mark.parametrize("args", ACCEPTED, ids=lambda a: " ".join(a[:2]))
def test_accepted_command_writes_only_its_output(args, tmp_path, monkeypatch):
    monkeypatch.chdir(ROOT)
    before = checkout_files()
    res = CliRunner().invoke(app, [a.format(tmp=tmp_path) for a in args] + ["--json"])
    assert res.exit_code == 0, res.output
    assert checkout_files() == before, "an accepted command wrote into the checkout"
    assert any(tmp_path.iterdir()), "the command wrote nothing into its --output"
