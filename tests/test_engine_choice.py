"""Where a sweep computes: the automatic engine rule, the options that override it, BLAS pinning of workers.

Oracles: the rule's closed form (serial n·c against start-up + ceil(n/w)·c/efficiency, with a margin), an
uninterrupted ``--serial`` run of the same spec (the automatic run must equal it bit for bit), and
``threadpoolctl.threadpool_info`` for the BLAS threads of a process.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import pandas as pd
import pytest

from cli_helpers import run_error, run_json
from regensus.design.sweep import SweepSpec, load_sweep, run_sweep
from regensus.design.sweep.cluster import (
    CLUSTER_EFFICIENCY,
    CLUSTER_STARTUP_S,
    ENGINE_MARGIN_S,
    LEAN_LOCAL_CLUSTER,
    choose_engine,
    warm_worker,
)
from regensus.errors import SettingsError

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
"""  # 21 designs in 6 chunks


def test_nothing_one_chunk_or_one_worker_is_serial():
    assert choose_engine(0, 1.0)[0] == "serial"
    assert choose_engine(1, 1e6)[0] == "serial"  # one chunk cannot be split, however long
    assert choose_engine(1000, 10.0, workers=1)[0] == "serial"  # one worker: serial time plus start-up
    engine, reason = choose_engine(1, 5.0)
    assert "one chunk" in reason


def test_rule_closed_form_at_the_threshold():
    # oracle: with w = 2, efficiency e, start-up s and margin m, an even n gives the cluster iff
    # n c - (s + (n/2) c / e) > m, i.e. n c > (s + m) / (1 - 1/(2e)); checked 1 % either side
    s, m, e, n = 8.0, 2.0, 0.8, 100
    threshold = (s + m) / (1 - 1 / (2 * e)) / n  # per-chunk time at which the saving equals the margin [s]
    assert choose_engine(n, 1.01 * threshold, s, 2, m, e)[0] == "local-cluster"
    assert choose_engine(n, 0.99 * threshold, s, 2, m, e)[0] == "serial"
    # odd n: rounds of ceil(n/w) chunks (exact arithmetic of the rule)
    c = 1.0
    saving = 7 * c - (s + math.ceil(7 / 2) * c / e)
    assert saving < m and choose_engine(7, c, s, 2, m, e)[0] == "serial"


def test_rule_with_the_measured_constants():
    # the example sweep's shape on the development VM: 20 chunks of 0.07 s cannot pay an 8 s start-up
    engine, reason = choose_engine(20, 0.07)
    assert engine == "serial" and "would not save" in reason
    assert "20 chunks x 0.07 s = 1.4 s" in reason  # the estimates are stated
    # 400 chunks of 0.5 s (200 s serial) on 2 workers: 8 + 200 × 0.5 / 0.8 = 133 s, a cluster pays
    engine, reason = choose_engine(400, 0.5)
    expect = CLUSTER_STARTUP_S + 200 * 0.5 / CLUSTER_EFFICIENCY
    assert engine == "local-cluster" and f"{expect:.3g} s on 2 workers" in reason
    assert 200.0 - expect > ENGINE_MARGIN_S


def test_cli_default_picks_serial_for_a_small_sweep_and_equals_serial(tmp_path):
    (tmp_path / "s.toml").write_text(SPEC_TOML)
    auto = run_json("sweep", str(tmp_path / "s.toml"), "--output", str(tmp_path / "auto"), "--no-report")
    assert auto["engine"] == "serial" and auto["scheduler"] == "serial"
    assert auto["engine_reason"].startswith("auto: first chunk") and "would not save" in auto["engine_reason"]
    assert auto["chunks_computed"] == 6
    ser = run_json("sweep", str(tmp_path / "s.toml"), "--output", str(tmp_path / "ser"), "--no-report", "--serial")
    assert ser["engine"] == "serial" and ser["engine_reason"] == "serial requested (--serial)"
    # oracle: the --serial run of the same spec, bit for bit
    pd.testing.assert_frame_equal(load_sweep(tmp_path / "auto"), load_sweep(tmp_path / "ser"), check_exact=True)
    again = run_json("sweep", str(tmp_path / "s.toml"), "--output", str(tmp_path / "auto"), "--no-report")
    assert again["engine"] == "serial" and again["engine_reason"].startswith("nothing to compute")


def test_engine_options_are_checked(tmp_path):
    (tmp_path / "s.toml").write_text(SPEC_TOML)
    out = str(tmp_path / "o")
    assert "engine must be one of auto, serial, dask" in run_error(
        "sweep", str(tmp_path / "s.toml"), "-o", out, "--engine", "fast"
    )
    line = run_error("sweep", str(tmp_path / "s.toml"), "-o", out, "--engine", "serial", "--scheduler", "tcp://h:1")
    assert "not both" in line
    assert "not both" in run_error("sweep", str(tmp_path / "s.toml"), "-o", out, "--engine", "dask", "--serial")
    spec = SweepSpec.from_toml(tmp_path / "s.toml")
    with pytest.raises(SettingsError, match="engine must be one of"):
        run_sweep(spec, tmp_path / "x", engine=1)  # type: ignore[arg-type]
    run = run_sweep(spec, tmp_path / "e", engine="serial", progress=False)
    assert run.engine == "serial" and run.chunks_computed == 6


BLAS_THREADS = "from threadpoolctl import threadpool_info; print(max(i['num_threads'] for i in threadpool_info()))"


def test_workers_run_with_one_blas_thread():
    # oracle: threadpoolctl's own report of the BLAS libraries loaded in a fresh process with 2 threads allowed
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    code = f"import numpy, scipy.linalg; {BLAS_THREADS}"
    pin = "from regensus.design.sweep.cluster import pin_blas_threads; pin_blas_threads(); "
    if int(subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True).stdout) > 1:
        out = subprocess.run([sys.executable, "-c", f"{pin}{code}"], env=env, capture_output=True, text=True)
        assert int(out.stdout) == 1, out.stderr
    for key in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        assert LEAN_LOCAL_CLUSTER[f"distributed.nanny.pre-spawn-environ.{key}"] == 1  # spawned workers inherit it
    # a worker thread of the client's own process leaves the user's BLAS threads alone
    from threadpoolctl import threadpool_info

    before = [i["num_threads"] for i in threadpool_info()]
    assert warm_worker(os.getpid()) is True
    assert [i["num_threads"] for i in threadpool_info()] == before


def test_run_json_keys_are_added_not_renamed(tmp_path):
    (tmp_path / "s.toml").write_text(SPEC_TOML)
    got = run_json("sweep", str(tmp_path / "s.toml"), "--output", str(tmp_path / "k"), "--no-report", "--serial")
    for key in ("scheduler", "startup_s", "elapsed_s", "designs_per_s", "engine", "engine_reason"):
        assert key in got, key
    json.dumps(got)  # plain JSON
