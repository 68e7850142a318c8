"""Sweep integrity: chunk records (rows, size, SHA-256) verified on resume and load, the manifest checked
against its own spec, the folder lock, size caps up front, and one-line errors.

Oracles: an uninterrupted serial run of the same spec (a repaired dataset must equal it bit for bit);
scipy.stats.qmc for the chunked Sobol' sample; tracemalloc's measured peak for the memory estimates;
and for the refusals, the message naming what is wrong and the fix.
"""

import errno
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cli_helpers import run_error, run_json
from regensus.design.sweep import (
    SweepSpec,
    chunk_designs,
    chunk_memory_bytes,
    load_sweep,
    run_sweep,
)
from regensus.design.sweep import store as sweep_store
from regensus.errors import InputFileError, OutputError, RegensusError, SettingsError

SPEC = {
    "preset": "wang_hybrid",
    "analysis": "harmonic",
    "chunk_size": 4,
    "design": {
        "method": "grid",
        "parameters": {"c_s": {"min": 200, "max": 3000, "n": 7}, "m_s": {"values": [220.0, 300.0, 340.0]}},
    },
    "harmonic": {"frequencies_hz": [0.8, 1.2, 9.0], "amplitude_m": 0.01},
}  # 21 designs in 6 chunks (the last of 1)

SPEC_TOML = """
preset = "wang_hybrid"
analysis = "harmonic"
chunk_size = 4
[design]
method = "grid"
[design.parameters]
c_s = { min = 200.0, max = 3000.0, n = 7 }
m_s = { values = [220.0, 300.0, 340.0] }
[harmonic]
frequencies_hz = [0.8, 1.2, 9.0]
amplitude_m = 0.01
"""


def _spec(**kw) -> SweepSpec:
    return SweepSpec.parse({**SPEC, **kw})


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """Oracle: an uninterrupted serial run of SPEC."""
    out = tmp_path_factory.mktemp("ref") / "sweep"
    run_sweep(_spec(), out, serial=True, progress=False)
    return load_sweep(out)


def _fresh(tmp_path, name="s"):
    out = tmp_path / name
    run = run_sweep(_spec(), out, serial=True, progress=False)
    assert (run.n_chunks, run.chunks_computed, run.chunks_recomputed) == (6, 6, 0)
    return out


def _manifest(out: Path) -> dict:
    return json.loads((out / "manifest.json").read_text())


def _write_manifest(out: Path, m) -> None:
    (out / "manifest.json").write_text(json.dumps(m))


def _same(a: pd.DataFrame, b: pd.DataFrame) -> None:
    pd.testing.assert_frame_equal(a, b, check_exact=True)  # bit for bit


# ------------------------------------------------------------------------------------ 1. chunk records
def test_truncated_chunk_is_refused_on_load_and_recomputed_on_resume(tmp_path, reference, capsys):
    out = _fresh(tmp_path)
    m = _manifest(out)
    assert m["format"] == "regensus-sweep/2" and m["complete"] and sorted(m["chunks"], key=int) == list("012345")
    rec = m["chunks"]["5"]
    p = out / "data" / "chunk-000005.parquet"
    assert rec["rows"] == 1 and rec["size"] == p.stat().st_size  # the last chunk holds design 20 alone
    assert rec["sha256"] == sweep_store.file_digest(p)[1]
    with open(p, "r+b") as f:  # truncate, as a full disk or a killed copy would
        f.truncate(100)
    with pytest.raises(InputFileError, match=r"chunk 5 \('chunk-000005.parquet'\) .*hash mismatch.*rerun the sweep"):
        load_sweep(out)
    capsys.readouterr()
    run = run_sweep(_spec(), out, serial=True, progress=False)
    assert "note: chunk 5: hash mismatch, recomputing" in capsys.readouterr().err
    assert (run.chunks_computed, run.chunks_skipped, run.chunks_recomputed) == (1, 5, 1)
    assert run.notes == ("chunk 5: hash mismatch, recomputing",)
    _same(load_sweep(out), reference)


def test_rewritten_or_copied_chunks_are_detected(tmp_path, reference):
    import pyarrow as pa
    import pyarrow.parquet as pq

    out = _fresh(tmp_path)
    data = out / "data"
    t = pq.read_table(data / "chunk-000003.parquet")  # other values, same schema and size
    other = t.set_column(3, "efficiency_mean", pa.array(t.column(3).to_numpy() * (1 + 2**-40)))
    pq.write_table(other, data / "chunk-000003.parquet", compression="none", use_dictionary=False)
    assert (data / "chunk-000003.parquet").stat().st_size == _manifest(out)["chunks"]["3"]["size"]
    with pytest.raises(InputFileError, match=r"chunk 3 .*hash mismatch"):
        load_sweep(out)
    shutil.copy(data / "chunk-000001.parquet", data / "chunk-000002.parquet")  # duplicate design ids 4..7
    run = run_sweep(_spec(), out, serial=True, progress=False)
    assert run.notes == ("chunk 2: hash mismatch, recomputing", "chunk 3: hash mismatch, recomputing")
    _same(load_sweep(out), reference)

    # a copy whose record was forged to match: the design ids (4..7 where 8..11 belong) still refuse it
    shutil.copy(data / "chunk-000001.parquet", data / "chunk-000002.parquet")
    m = _manifest(out)
    m["chunks"]["2"] = m["chunks"]["1"]
    _write_manifest(out, m)
    with pytest.raises(InputFileError, match=r"chunk 2 .*designs 8\.\.11 once each.*rerun the sweep"):
        load_sweep(out)


def test_unrecorded_or_missing_chunk_files_are_recomputed(tmp_path, reference):
    out = _fresh(tmp_path)
    m = _manifest(out)
    del m["chunks"]["4"]  # a file the manifest never recorded (e.g. left by another program)
    m["complete"] = False
    _write_manifest(out, m)
    (out / "data" / "chunk-000001.parquet").unlink()  # a recorded chunk whose file is gone
    with pytest.raises(InputFileError, match=r"incomplete \(5 of 6 chunks finished\).*allow_partial=True"):
        load_sweep(out)
    part = load_sweep(out, allow_partial=True)  # the chunks verifiably there: 0, 2, 3 and 5
    _same(part, reference.iloc[[*range(4), *range(8, 16), 20]].reset_index(drop=True))
    run = run_sweep(_spec(), out, serial=True, progress=False)
    assert run.notes == ("chunk 1: file missing, recomputing", "chunk 4: not recorded in the manifest, recomputing")
    assert run.chunks_computed == 2 and _manifest(out)["complete"]
    _same(load_sweep(out), reference)


def test_interrupted_run_keeps_finished_chunks_and_partial_load(tmp_path, reference, monkeypatch):
    from regensus.design.sweep import runner

    real = runner.chunk_columns

    def fail_at_3(spec, index):
        if index == 3:
            raise KeyboardInterrupt
        return real(spec, index)

    monkeypatch.setattr(runner, "chunk_columns", fail_at_3)
    out = tmp_path / "s"
    with pytest.raises(KeyboardInterrupt):
        run_sweep(_spec(), out, serial=True, progress=False)
    monkeypatch.undo()
    m = _manifest(out)
    assert sorted(m["chunks"], key=int) == ["0", "1", "2"] and not m["complete"]  # recorded before the interrupt
    assert not (out / "sweep.lock").exists() and not list((out / "data").glob(".*"))  # lock and temps gone
    with pytest.raises(InputFileError, match=r"incomplete \(3 of 6 chunks"):
        load_sweep(out)
    _same(load_sweep(out, allow_partial=True), reference.iloc[:12])  # designs 0..11 of chunks 0-2
    run = run_sweep(_spec(), out, serial=True, progress=False)
    assert (run.chunks_computed, run.chunks_skipped, run.notes) == (3, 3, ())
    _same(load_sweep(out), reference)


def test_edited_manifest_is_refused(tmp_path):
    out = _fresh(tmp_path)
    good = _manifest(out)
    edits = {
        "n_chunks": (lambda m: m.update(n_chunks=2), "n_chunks is 2 but its spec gives 6"),
        "n_designs": (lambda m: m.update(n_designs=8), "n_designs is 8 but its spec gives 21"),
        "spec": (lambda m: m["spec"]["design"].update(method="lhs"), "does not match its spec_hash"),
        "rows": (lambda m: m["chunks"]["0"].update(rows=3), "chunk 0 records 3 rows, not its 4"),
        "key": (lambda m: m["chunks"].update({"6": m["chunks"]["0"]}), "'6' is not a chunk index below 6"),
        "hash": (lambda m: m["chunks"]["0"].update(sha256="xyz"), r"chunks\.0\.sha256"),
    }
    for name, (edit, msg) in edits.items():
        m = json.loads(json.dumps(good))
        edit(m)
        _write_manifest(out, m)
        with pytest.raises(InputFileError, match=msg):
            load_sweep(out)
        with pytest.raises(InputFileError, match=msg):
            run_sweep(_spec(), out, serial=True, progress=False)
    m = json.loads(json.dumps(good))
    m["format"] = "regensus-sweep/1"  # a folder of an older regensus
    _write_manifest(out, m)
    with pytest.raises(InputFileError, match="format 'regensus-sweep/1', written by another regensus version"):
        load_sweep(out)


@pytest.mark.parametrize(
    "text, msg",
    [
        ("[]", "a JSON list, not an object"),
        ("{}", "format: Field required"),
        ('"x"', "a JSON str, not an object"),
        ("{not json", "not valid JSON"),
        ("[" * 100_000, "not valid JSON"),
        (json.dumps({"format": "regensus-sweep/2", "n_chunks": "6"}), "damaged"),
    ],
)
def test_damaged_manifest_is_one_line(tmp_path, text, msg):
    out = _fresh(tmp_path)
    (out / "manifest.json").write_text(text)
    with pytest.raises(InputFileError, match=msg):
        load_sweep(out)
    (tmp_path / "s.toml").write_text(SPEC_TOML)
    line = run_error("sweep", str(tmp_path / "s.toml"), "--output", str(out), "--serial")
    assert msg.split(":")[0] in line and "delete the folder" in line


# ------------------------------------------------------------------------------------------------ 2. lock
def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def _lock(out: Path, pid: int, host: str | None = None, **extra) -> None:
    out.mkdir(parents=True, exist_ok=True)
    holder = {"pid": pid, "host": host or socket.gethostname(), "run_id": "other0000000", "started": "earlier"}
    (out / "sweep.lock").write_text(json.dumps({**holder, **extra}))


def test_lock_refuses_a_second_writer_and_takes_over_a_stale_one(tmp_path, reference, capsys):
    out = _fresh(tmp_path)
    theirs = out / "data" / ".chunk-000002.parquet.other0000000.tmp"  # the running owner's temporary file
    theirs.write_bytes(b"being written")
    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        _lock(out, sleeper.pid)
        with pytest.raises(SettingsError, match=rf"in use by another sweep \(pid {sleeper.pid} on host "):
            run_sweep(_spec(), out, serial=True, progress=False)
        assert theirs.exists()  # the refused run deleted nothing
        (tmp_path / "s.toml").write_text(SPEC_TOML)
        line = run_error("sweep", str(tmp_path / "s.toml"), "--output", str(out), "--serial")
        assert f"pid {sleeper.pid}" in line and "wait for it to finish or choose another --output" in line
        _lock(out, sleeper.pid, host="elsewhere.example")  # another host: cannot tell, so refuse
        with pytest.raises(
            SettingsError, match=r"on host elsewhere\.example.*no longer running, delete '.*sweep\.lock'"
        ):
            run_sweep(_spec(), out, serial=True, progress=False)
        (out / "sweep.lock").write_text("")  # created but never written (a run killed at that instant)
        with pytest.raises(SettingsError, match=r"damaged lock file '.*sweep\.lock': if no sweep is writing"):
            run_sweep(_spec(), out, serial=True, progress=False)
        # the pid is alive but belongs to a process started later than the lock's owner: a reused pid, stale
        _lock(out, sleeper.pid, process_start=1)
        assert run_sweep(_spec(), out, serial=True, progress=False).notes[0].startswith("took over the stale lock")
        assert not theirs.exists()
        theirs.write_bytes(b"being written")
    finally:
        sleeper.kill()
        sleeper.wait()
    dead = _dead_pid()
    _lock(out, dead)
    capsys.readouterr()
    run = run_sweep(_spec(), out, serial=True, progress=False)
    assert f"note: took over the stale lock of a sweep no longer running (pid {dead} on host" in capsys.readouterr().err
    assert not theirs.exists() and not (out / "sweep.lock").exists()  # the dead owner's temp file cleaned up
    assert run.chunks_skipped == 6
    _same(load_sweep(out), reference)


SLOW_TOML = """
preset = "wang_hybrid"
analysis = "harmonic"
chunk_size = 400
[design]
method = "grid"
[design.parameters]
c_s = { min = 200.0, max = 3000.0, n = 60 }
m_s = { min = 200.0, max = 350.0, n = 100 }
[harmonic]
frequencies_hz = { min = 0.5, max = 20.0, n = 5000 }
"""


def test_two_runs_into_one_folder(tmp_path):
    """A second run while the first is writing is refused in one line; the first finishes and counts only
    its own chunks."""
    sweep = tmp_path / "slow.toml"
    sweep.write_text(SLOW_TOML)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "regensus.cli", "sweep", str(sweep), "--output", str(out), "--serial", "--json"]
    first = subprocess.Popen([*cmd, "--no-report"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while not (out / "sweep.lock").exists() and time.monotonic() < deadline and first.poll() is None:
            time.sleep(0.01)
        assert (out / "sweep.lock").exists(), "the first run never took the lock"
        line = run_error("sweep", str(sweep), "--output", str(out), "--serial")
        assert f"in use by another sweep (pid {first.pid} on host {socket.gethostname()}" in line
    finally:
        stdout, stderr = first.communicate(timeout=120)
    assert first.returncode == 0, stderr
    d = json.loads(stdout)
    assert d["chunks_computed"] == d["n_chunks"] == 15 and d["chunks_skipped"] == 0
    assert not (out / "sweep.lock").exists() and len(load_sweep(out)) == 6000


# ------------------------------------------------------------------------------------------- 3. size caps
def test_design_counts_are_exact_and_capped():
    def grid(*levels):
        return {"method": "grid", "parameters": {k: {"min": 1.0, "max": 2.0, "n": n} for k, n in zip("abcde", levels)}}

    assert SweepSpec.parse({"design": grid(1000, 1000, 1000)}).n_designs == 10**9  # at the cap, exact
    for levels, shown in [((10**6, 10**6), "1e+12"), ((10**7,) * 3, "1e+21"), ((8192,) * 5, "3.69e+19")]:
        with pytest.raises(
            InputFileError, match=rf"design: the design has {re.escape(shown)} designs, more than the 1e\+09"
        ):
            SweepSpec.parse({"design": grid(*levels)})
    with pytest.raises(InputFileError, match="n_samples"):
        SweepSpec.parse(
            {"design": {"method": "sobol", "n_samples": 10**8 + 1, "parameters": {"c_s": {"min": 1, "max": 2}}}}
        )
    big = {"c_s": {"min": 200, "max": 3000, "n": 10**7}, "m_s": {"min": 200, "max": 350, "n": 100}}
    rr = SweepSpec.parse({"analysis": "random_road", "design": {"method": "grid", "parameters": big}})
    with pytest.raises(SettingsError, match=r"1953125 chunks, more than the 100000 .*chunk_size to at least 10000"):
        rr.validate_all()


def test_memory_and_disk_are_checked_before_anything_runs(tmp_path, monkeypatch):
    import regensus.checks

    lhs = SweepSpec.parse(
        {
            "design": {
                "method": "lhs",
                "n_samples": 10**8,
                "parameters": {k: {"min": 1e3, "max": 2e3} for k in ("c_s", "c_e", "k_s", "m_s", "m_u")},
            }
        }
    )
    monkeypatch.setattr(regensus.checks, "memory_budget_bytes", lambda: 8 * 1024**3)
    # 24 B x 1e8 x 5 of Latin hypercube + a chunk of 1e5 designs x 528 B: 1.205e10 B = 11.2 GiB
    with pytest.raises(SettingsError, match=r"1 process .*Latin-hypercube.*needs about 11\.2 GiB.*method = 'sobol'"):
        run_sweep(lhs, tmp_path / "lhs", serial=True, progress=False)
    # 400 B x 3.6e10 time steps of one simulation: 1.34e4 GiB
    td = _spec(analysis="time_domain", time_domain={"road": "sine:1:0.01", "duration_s": 3600, "sample_rate_hz": 1e7})
    with pytest.raises(SettingsError, match=r"the sweep \(1 process .*needs about 1\.34e\+04 GiB"):
        run_sweep(td, tmp_path / "td", serial=True, progress=False)
    assert not (tmp_path / "lhs").exists() and not (tmp_path / "td").exists()  # refused before any file

    from regensus.design.sweep import runner

    monkeypatch.setattr(runner, "free_bytes", lambda path: 1000)
    with pytest.raises(OutputError, match=r"needs about .* GB more on disk in '.*', which has 1e-06 GB free"):
        run_sweep(_spec(), tmp_path / "disk", serial=True, progress=False)
    assert not list((tmp_path / "disk" / "data").iterdir())


def test_worker_count_is_capped_to_the_cpus(tmp_path):
    cpus = len(os.sched_getaffinity(0))
    with pytest.raises(SettingsError, match=rf"1000 local workers requested, .* {cpus} CPUs: use --workers {cpus}"):
        run_sweep(_spec(), tmp_path / "w", n_workers=1000, progress=False)
    (tmp_path / "s.toml").write_text(SPEC_TOML)
    line = run_error("sweep", str(tmp_path / "s.toml"), "--output", str(tmp_path / "w"), "--workers", "1000")
    assert "1000 local workers requested" in line and not (tmp_path / "w").exists()


def test_memory_estimates_cover_the_measured_peaks(tmp_path):
    """chunk_memory_bytes must over-estimate what computing and writing a chunk allocates: numpy and Python
    (tracemalloc) and Arrow's memory pool (pyarrow.proxy_memory_pool)."""
    import tracemalloc

    import pyarrow as pa

    from regensus.design.sweep import chunk_columns
    from regensus.design.sweep.store import write_chunk

    lhs = {
        "method": "lhs",
        "n_samples": 3000,
        "parameters": {"c_s": {"min": 200, "max": 3000}, "m_s": {"min": 200, "max": 350}},
    }
    cases = [
        {"chunk_size": 3000, "harmonic": {"frequencies_hz": {"n": 50}}},
        {"chunk_size": 500, "harmonic": {"frequencies_hz": {"n": 50}, "store": "full"}},
        {"chunk_size": 300, "analysis": "random_road", "random_road": {"n_points": 2001}},
        {"chunk_size": 2, "analysis": "time_domain", "time_domain": {"road": "sine:1:0.01", "duration_s": 4.0}},
    ]
    (tmp_path / "data").mkdir()
    for kw in cases:
        spec = SweepSpec.parse({**kw, "design": lhs})
        write_chunk(tmp_path, 0, chunk_columns(spec, 0), "warm")  # compiled and cached: a warm process
        default, pool = pa.default_memory_pool(), pa.proxy_memory_pool(pa.default_memory_pool())
        pa.set_memory_pool(pool)
        tracemalloc.start()
        try:
            write_chunk(tmp_path, 0, chunk_columns(spec, 0), "probe")
            peak = tracemalloc.get_traced_memory()[1] + pool.max_memory()
        finally:
            tracemalloc.stop()
            pa.set_memory_pool(default)
        assert 0 < peak < chunk_memory_bytes(spec), (kw, peak, chunk_memory_bytes(spec))  # oracle: measured peak


def test_sobol_chunks_equal_the_whole_sequence():
    from scipy.stats import qmc

    spec = SweepSpec.parse(
        {
            "chunk_size": 37,
            "design": {
                "method": "sobol",
                "n_samples": 256,
                "seed": 9,
                "parameters": {"c_s": {"min": 200, "max": 3000}, "k_s": {"min": 1e4, "max": 4e4, "scale": "log"}},
            },
        }
    )
    u = qmc.Sobol(d=2, scramble=True, seed=9).random(256)  # oracle: scipy's whole sequence, same seed
    for i in (0, 3, 6):  # the last chunk is 256 - 6 x 37 = 34 designs
        idx, cols = chunk_designs(spec, i)
        sl = slice(37 * i, min(37 * (i + 1), 256))
        assert np.array_equal(idx, np.arange(256)[sl])
        assert cols["c_s"].tobytes() == (200 + u[sl, 0] * 2800).tobytes()  # bit for bit
        assert cols["k_s"].tobytes() == np.exp(np.log(1e4) + u[sl, 1] * (np.log(4e4) - np.log(1e4))).tobytes()


# --------------------------------------------------------------------------------- 4. one-line errors
def test_paths_and_schedulers_are_one_line(tmp_path):
    sweep = tmp_path / "s.toml"
    sweep.write_text(SPEC_TOML)
    (tmp_path / "a_file").write_text("x")
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "data").write_text("x")
    cases = {
        str(tmp_path / "a_file"): "exists and is not a folder",
        str(tmp_path / "d"): "sweep data folder",
        "/proc/x": "pseudo-filesystem (/proc)",
        "/sys/x": "pseudo-filesystem (/sys)",
        "/dev/null": "pseudo-filesystem (/dev)",
    }
    for out, msg in cases.items():
        assert msg in run_error("sweep", str(sweep), "--output", out, "--serial")
    out = str(tmp_path / "x")
    for address, msg in [("not a url", "missing port number"), ("http://h:1", "unknown address scheme 'http'")]:
        line = run_error("sweep", str(sweep), "--output", out, "--scheduler", address)
        assert line.startswith(f"error: --scheduler '{address}' is not a Dask scheduler address") and msg in line
    assert "not both" in run_error("sweep", str(sweep), "--output", out, "--scheduler", "tcp://h:1", "--serial")
    assert "is a folder" in run_error("sweep", str(tmp_path), "--output", out)


def test_write_failures_are_one_line_and_resumable(tmp_path, monkeypatch, reference):
    import pyarrow.parquet as pq

    sweep = tmp_path / "s.toml"
    sweep.write_text(SPEC_TOML)
    out = tmp_path / "out"
    real_write = pq.write_table
    calls = []

    def disk_full_at_3(table, where, **kw):
        calls.append(where)
        if len(calls) == 3:
            raise OSError(errno.ENOSPC, "No space left on device", str(where))
        return real_write(table, where, **kw)

    monkeypatch.setattr(pq, "write_table", disk_full_at_3)
    line = run_error("sweep", str(sweep), "--output", str(out), "--serial", "--no-report")
    assert line == (
        f"error: cannot write '{out / 'data'}': the disk is full: free space or write elsewhere; "
        "then rerun the sweep to resume it"
    )
    monkeypatch.undo()
    assert len(_manifest(out)["chunks"]) == 2 and not (out / "sweep.lock").exists()
    assert not list((out / "data").glob(".*"))  # the failed temp file removed

    real_replace = os.replace

    def read_only_manifest(src, dst):
        if str(dst).endswith("manifest.json"):
            raise OSError(errno.EROFS, "Read-only file system", str(dst))
        return real_replace(src, dst)

    monkeypatch.setattr(sweep_store.os, "replace", read_only_manifest)
    line = run_error("sweep", str(sweep), "--output", str(out), "--serial", "--no-report")
    monkeypatch.undo()
    assert "manifest.json': the filesystem is read-only: write elsewhere; then rerun the sweep" in line
    d = run_json("sweep", str(sweep), "--output", str(out), "--serial", "--no-report")
    assert d["chunks_computed"] == 4 and d["chunks_skipped"] == 2 and d["notes"] == []
    _same(load_sweep(out), reference)


# ------------------------------------------------------------------------------------------ 5. API types
def test_wrong_argument_types_raise_regensus_errors(tmp_path):
    spec = _spec()
    out = tmp_path / "o"
    calls = [
        lambda: run_sweep("sweep.toml", out),
        lambda: run_sweep(spec, 3),
        lambda: run_sweep(spec, out, n_workers="2"),
        lambda: run_sweep(spec, out, n_workers=True),
        lambda: run_sweep(spec, out, n_workers=0),
        lambda: run_sweep(spec, out, serial="yes"),
        lambda: run_sweep(spec, out, scheduler=8786),
        lambda: run_sweep(spec, out, client=object()),
        lambda: load_sweep(5),
        lambda: load_sweep(out, allow_partial="yes"),
        lambda: SweepSpec.parse([]),
        lambda: SweepSpec.parse({1: 2}),
        lambda: SweepSpec.parse({"design": "grid"}),
        lambda: SweepSpec.parse({"design": {"method": "lhs", "n_samples": "10", "seed": -1, "parameters": {}}}),
        lambda: SweepSpec.from_toml(5),
        lambda: SweepSpec.from_toml(tmp_path, preset="wang_hybrid"),
        lambda: SweepSpec.from_toml(tmp_path / "s.toml", preset=3),
        lambda: SweepSpec.from_toml(tmp_path / "s.toml", overrides=["c_s=1"]),
    ]
    for call in calls:
        with pytest.raises(RegensusError) as e:
            call()
        assert "\n" not in str(e.value)
    assert not out.exists()
    with pytest.raises(InputFileError, match="is a file, not a sweep folder"):
        load_sweep(Path(__file__))


# --------------------------------------------------------------------------------- Dask (one cluster)
def test_scheduler_without_workers_or_too_few_is_refused(tmp_path, reference, monkeypatch):
    from distributed import Client, LocalCluster

    from regensus.design.sweep import runner

    monkeypatch.setattr(runner, "WORKER_WAIT_S", 0.5)
    with LocalCluster(n_workers=0, threads_per_worker=1, processes=False, dashboard_address=None) as cl:
        with pytest.raises(SettingsError, match=r"has no workers \(waited 0\.5 s\): start some with `dask worker"):
            run_sweep(_spec(), tmp_path / "a", scheduler=cl.scheduler_address, progress=False)
        assert not (tmp_path / "a" / "sweep.lock").exists()
        cl.scale(1)
        with Client(cl) as c:
            c.wait_for_workers(1, timeout=30)
            with pytest.raises(SettingsError, match="--workers 3: the Dask scheduler at .* reports 1 workers"):
                run_sweep(_spec(), tmp_path / "a", client=c, n_workers=3, progress=False)
            run = run_sweep(_spec(), tmp_path / "a", client=c, n_workers=1, progress=False)
    assert run.chunks_computed == 6 and _manifest(tmp_path / "a")["complete"]
    _same(load_sweep(tmp_path / "a"), reference)
