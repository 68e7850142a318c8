"""Start-up: commands that need only the core import only the core.

Each command runs in a fresh interpreter (as a user runs it); the test lists the heavy libraries left in
``sys.modules`` afterwards. Start-up time itself is measured in ``bench/`` (tests check correctness only).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

#: libraries a core command must not import (each costs 0.1–1 s of start-up)
HEAVY = (
    "dask",
    "distributed",
    "pymoo",
    "SALib",
    "matplotlib",
    "pyarrow",
    "pandas",
    "control",
    "jinja2",
    "scipy.signal",
    "scipy.stats",
)

PROBE = """
import json, runpy, sys
sys.argv = ["regensus", *json.loads(sys.argv[1])]
try:
    runpy.run_module("regensus.cli", run_name="__main__")
except SystemExit as e:
    code = e.code
else:
    code = 0
print(json.dumps({"code": code, "modules": sorted(sys.modules)}), file=sys.stderr)
"""


def _loaded(args: list[str]) -> tuple[int, set[str]]:
    res = subprocess.run(
        [sys.executable, "-c", PROBE, json.dumps(args)], capture_output=True, text=True, timeout=120, check=False
    )
    report = json.loads(res.stderr.strip().splitlines()[-1])
    return report["code"], set(report["modules"])


@pytest.mark.parametrize(
    ("args", "also_absent"),
    [
        (["--help"], ("numpy", "scipy", "numba", "pydantic", "rich")),
        (["--version"], ("numpy", "scipy", "numba", "pydantic")),
        (["presets"], ("scipy", "numba")),
        (["presets", "li2019_car", "--json"], ("scipy", "numba")),
        (["modes", "--json"], ("numba",)),
        (["loop", "-f", "3", "-a", "0.004", "--json"], ("numba",)),
        (["harmonic", "-f", "1", "-a", "0.01", "--json"], ()),
    ],
)
def test_core_commands_import_only_the_core(args, also_absent):
    code, modules = _loaded(args)
    assert code in (0, None), code
    loaded = sorted(m for m in (*HEAVY, *also_absent) if m in modules)
    assert not loaded, f"`regensus {' '.join(args)}` imported {loaded}"


def test_import_regensus_is_light():
    res = subprocess.run(
        [sys.executable, "-c", "import json, sys, regensus; print(json.dumps(sorted(sys.modules)))"],
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    modules = set(json.loads(res.stdout))
    assert not {"numpy", "scipy", "numba", "pandas", "matplotlib"} & modules
