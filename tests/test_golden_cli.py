"""Golden outputs of the CLI: the JSON of one fixed command per command group.

These are regression checks, not physics oracles: they pin the *interface* (every key, string, integer,
boolean, list length and the sweep's Parquet schema, compared exactly) and the *numbers* (every float,
compared at a stated relative tolerance, :data:`RTOL` and :data:`TOLERANCES`) that the physics tests
elsewhere validate, so that a refactoring that should not change the results is seen to leave them unchanged.

They do **not** pin the bits. LAPACK (OpenBLAS) and numba pick their kernels per CPU
(``OPENBLAS_CORETYPE``, ``NUMBA_CPU_NAME``), so the last digits of an eigenvalue or of a compiled
integrator's sum move between machines; a golden file recorded on one CPU must pass on every other
(``.ci/run`` runs this file once more under other code paths to catch a comparison that is too tight).

Re-record after an intended change of results (and say why in the commit)::

    REGENSUS_RECORD_GOLDEN=1 .venv/bin/python -m pytest tests/test_golden_cli.py

Keys that depend on the machine, the clock or the invocation (timings, rates, versions, dates, command
lines) are removed before comparing, and so are the Parquet chunk files' bytes
(the sweep's dataset is compared by its values instead).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import pytest
from typer.testing import CliRunner

from regensus.cli import app

GOLDEN = Path(__file__).parent / "golden"
RECORD = os.environ.get("REGENSUS_RECORD_GOLDEN") == "1"

SWEEP_TOML = """
title = "golden sweep"
preset = "wang_hybrid"
analysis = "harmonic"
[design]
method = "grid"
[design.parameters]
c_s = { min = 200.0, max = 3000.0, n = 5 }
c_e = { min = 100.0, max = 1500.0, n = 4 }
[harmonic]
frequencies_hz = { min = 0.5, max = 15.0, n = 12, spacing = "log" }
amplitude_m = 0.01
outputs = ["efficiency", "body_acceleration_rms", "tire_load_rms", "power_motor_w"]
store = "summary"
"""

COMMANDS: dict[str, list[str]] = {
    "presets": ["presets"],
    "presets_show": ["presets", "li2019_rig"],
    "modes": ["modes"],
    "modes_set": ["modes", "--preset", "wang_hybrid", "--set", "c_e=1000"],
    "harmonic": ["harmonic", "-f", "1", "-a", "0.01", "--preset", "wang_hybrid", "--set", "c_e=800"],
    "random": ["random", "--road-class", "C", "--speed", "16.67"],
    "loop": ["loop", "--frequency", "3", "--amplitude", "0.004", "--set", "c_e=1000"],
    "response": ["response", "--output", "response"],
    "simulate_linear": ["simulate", "--road", "iso:C:16.667:1", "--duration", "5", "--output", "sim"],
    "simulate_switched": [
        "simulate",
        "--preset",
        "li2019_rig",
        "--road",
        "sine:3:0.008",
        "--control",
        "constant:1000",
        "--fidelity",
        "switched",
        "--duration",
        "1",
    ],
    "simulate_averaged": [
        "simulate",
        "--preset",
        "li2019_rig",
        "--road",
        "sine:3:0.008",
        "--control",
        "constant:1000",
        "--fidelity",
        "averaged",
        "--duration",
        "2",
    ],
    "simulate_drive": [
        "simulate",
        "--preset",
        "li2019_rig",
        "--drive",
        "constant-speed:64",
        "--control",
        "fixed-duty:0.4",
        "--duration",
        "0.2",
    ],
    "run": ["run", "--output", "study"],
    "rig_efficiency": ["study", "rig-efficiency", "--duration", "1.5", "--output", "rig"],
    "sensitivity": ["sensitivity", "--points", "40", "--sobol-samples", "64", "--output", "sens"],
    "optimize": ["optimize", "--case", "wang_1hz", "--generations", "10", "--pop-size", "20", "--output", "opt"],
    "bench_sweep": ["bench-sweep", "--step-duration", "2", "--output", "bench"],
    "sweep": ["sweep", "sweep.toml", "--serial", "--output", "sw"],
}

#: "command": the sweep's recorded command lines are pytest's own argv here (CliRunner leaves sys.argv alone)
VOLATILE = ("time", "elapsed", "startup", "per_s", "_rate", "version", "created", "date", "duration_wall", "command")

#: keys kept although they contain a volatile word ("timeseries": a path, not a timing)
KEEP = ("timeseries",)


def _clean(obj):
    """Drop machine- or clock-dependent keys, recursively."""
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items() if k in KEEP or not any(t in k.lower() for t in VOLATILE)}
    if isinstance(obj, list):
        return [_clean(v) for v in obj]
    return obj


#: Relative tolerance of every golden float unless :data:`COMMAND_RTOL` or :data:`TOLERANCES` says otherwise.
#: Measured spread between CPU code paths on 2026-12-25 (AMD EPYC with AVX-512; OPENBLAS_CORETYPE unset,
#: Haswell and Prescott; NUMBA_CPU_NAME=generic on a fresh cache), outside the chain commands: 2.6e-15
#: (damping ratios from LAPACK's eigenvalues), 4.2e-12 (a Sobol index that is a difference of sums).
#: 1e-9 leaves two orders of margin and is far below any change a physics change makes.
RTOL = 1e-9

#: Floats below this absolute size compare as equal to within it: a sum that cancels to ~0 (a mean
#: stroke, a phase of 0, a force at rest) carries only rounding, whose size depends on the kernel.
ATOL = 1e-12

#: Per-quantity tolerances (substring of the key -> (rtol, atol)), each with its reason. The first match wins.
TOLERANCES: dict[str, tuple[float | None, float]] = {
    # energy-balance residuals of the exact models are rounding noise (|r| ~ 1e-16..1e-12 of the energy scale,
    # theory §3.4): absolute 1e-9 (the property, that they stay below their bound, is asserted by the physics
    # tests); the averaged chain's is a model residual (8e-4), compared at that command's relative tolerance.
    "residual": (None, 1e-9),
    # the PSO optimum (theory §8.2): a last-digit change in a goal evaluation can reorder two particles of
    # nearly equal goal, so the optimum moves within the swarm's convergence tolerance, not by rounding.
    "optim": (1e-6, 1e-9),
}


#: Per-command relative tolerance where the default does not hold, with the reason and the measurement.
#: The harvesting chain's models branch on computed values (diode conduction, CCM/DCM, the switch state;
#: theory §3.1-§3.2): a last-digit change on another CPU can move one branch decision by one step, which
#: moves the run's energies by ~1e-7. Measured worst: 9.6e-7 (energy.stored_change, a difference of two
#: energies, of simulate_averaged under NUMBA_CPU_NAME=generic), 2.5e-8 on the mean powers; 1e-5 leaves a
#: factor of 10 and still flags the smallest intended change made so far (2e-4).
COMMAND_RTOL: dict[str, float] = {
    "simulate_averaged": 1e-5,
    "simulate_switched": 1e-5,
    "simulate_drive": 1e-5,
    "rig_efficiency": 1e-5,
}


def _tolerance(path: str) -> tuple[float, float]:
    command_rtol = COMMAND_RTOL.get(path.split(".")[0], RTOL)
    for key, (rtol, atol) in TOLERANCES.items():
        if key in path.lower():
            return (command_rtol if rtol is None else rtol), atol
    return command_rtol, ATOL


def assert_matches(got, want, path: str = "") -> None:
    """Compare a JSON tree: structure, keys, strings, integers and booleans exactly; floats within tolerance."""
    if isinstance(want, dict):
        assert isinstance(got, dict), f"{path}: expected an object, got {type(got).__name__}"
        assert sorted(got) == sorted(want), (
            f"{path}: keys differ: +{sorted(set(got) - set(want))} -{sorted(set(want) - set(got))}"
        )
        for k in want:
            assert_matches(got[k], want[k], f"{path}.{k}")
    elif isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), f"{path}: expected a list of {len(want)}"
        for i, (g, w) in enumerate(zip(got, want)):
            assert_matches(g, w, f"{path}[{i}]")
    elif isinstance(want, float) and not isinstance(got, bool) and isinstance(got, int | float):
        rtol, atol = _tolerance(path)
        if math.isnan(want):
            assert math.isnan(got), f"{path}: {got!r} where the golden value is NaN"
            return
        assert math.isclose(got, want, rel_tol=rtol, abs_tol=atol), (
            f"{path}: {got!r} against the golden {want!r} (relative {abs(got - want) / max(abs(want), 1e-300):.2e}, "
            f"tolerance rtol={rtol:g}, atol={atol:g})"
        )
    else:
        # strings, integers, booleans, null: exact (the interface)
        assert type(got) is type(want) and got == want, f"{path}: {got!r} against the golden {want!r}"


def _dataset(folder: Path) -> dict:
    """The sweep's dataset as data: its Parquet schema (exact) and its values per column (rows sorted by design)."""
    import pandas as pd
    import pyarrow.parquet as pq

    files = sorted((folder / "data").glob("*.parquet"))
    schema = [f"{f.name}: {f.type}" for f in pq.read_schema(files[0])]
    df = pd.concat([pd.read_parquet(p) for p in files]).sort_values("design").reset_index(drop=True)
    return {"schema": schema, "rows": len(df), "values": {c: df[c].tolist() for c in df.columns}}


@pytest.mark.parametrize("name", list(COMMANDS))
def test_golden_json(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "sweep.toml").write_text(SWEEP_TOML)
    res = CliRunner().invoke(app, [*COMMANDS[name], "--json"])
    assert res.exit_code == 0, res.output
    got = _clean(json.loads(res.stdout.replace(str(tmp_path), "<tmp>")))
    if name == "sweep":
        got = {"result": got, "dataset": _dataset(tmp_path / "sw")}
    path = GOLDEN / f"{name}.json"
    if RECORD:
        path.write_text(json.dumps(got, indent=1, sort_keys=True) + "\n")
        pytest.skip("recorded")
    # the interface exactly, the numbers within their tolerance (see the module docstring)
    assert_matches(got, json.loads(path.read_text()), name)


def test_comparison_catches_what_it_protects():
    """The comparison fails on each kind of change it is there to catch (and passes on rounding)."""
    want = {"a": 1.2345678901234567, "n": 3, "s": "x", "l": [0.0, 2.0], "energy_relative_residual": 1e-15}
    assert_matches({**want, "a": want["a"] * (1 + 1e-13)}, want)  # rounding in the last digits: equal
    assert_matches({**want, "energy_relative_residual": -3e-14}, want)  # residual noise: equal
    assert_matches({**want, "energy_relative_residual": 1e-15 * (1 + 1e-3)}, want)
    changed = [
        {**want, "a": want["a"] * (1 + 1e-7)},  # a number that moved
        {**want, "n": 4},  # an integer
        {**want, "n": 3.0},  # an integer became a float
        {**want, "s": "y"},  # a string
        {**want, "l": [0.0, 2.0, 3.0]},  # a list's length
        {k: v for k, v in want.items() if k != "s"},  # a key dropped
        {**want, "extra": 1},  # a key added
        {**want, "energy_relative_residual": 1e-6},  # a ledger that stopped closing
    ]
    for got in changed:
        with pytest.raises(AssertionError):
            assert_matches(got, want)
