"""Issue 23, part 3: sweeps on Dask clusters as users run them (hostile pass, replayable).

Real ``dask scheduler`` + ``dask worker`` processes (subprocess, 127.0.0.1 only, ports the OS picks, every wait
bounded, all killed in a ``finally``) against the serial run: the dataset equal and the plausibility warnings
list equal. On one machine the cluster computes the same compiled kernels on the same inputs, so the property
is bit for bit (``check_exact=True``); across machines (other CPUs, other library builds) only the stated
float tolerance of the physics tests would hold. Then the refusals: ``--scheduler-file``, ``--wait-workers``,
the TLS options and ``run_sweep``'s new arguments, each one readable line and exit code 2.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from tests.cli_helpers import run_error, runner

import regensus
from regensus.checks import collected_plausibility, plausibility
from regensus.cli import app
from regensus.design.sweep import SweepSpec, load_sweep, run_sweep
from regensus.design.sweep.chunks import chunk_columns
from regensus.errors import PlausibilityWarning, SettingsError

DASK = shutil.which("dask", path=str(Path(sys.executable).parent)) or shutil.which("dask")
pytestmark = pytest.mark.skipif(DASK is None, reason="the dask command line (distributed) is not installed")

#: a time-domain sweep whose designs raise plausibility warnings (tire leaves the road, stroke beyond ±0.1 m):
#: 12 designs in 4 chunks, 0.3 s runs
WARN_SWEEP = """
title = "warnings travel back"
preset = "li2019_car"
analysis = "time_domain"
chunk_size = 3
[design]
method = "grid"
[design.parameters]
c_s = { min = 200.0, max = 3000.0, n = 4 }
k_s = { min = 10000.0, max = 40000.0, n = 3 }
[time_domain]
road = "sine:0.06:9"
duration_s = 0.3
sample_rate_hz = 400.0
"""

#: the longest any one cluster step may take [s] (a worker joins in 2-5 s on the shared 2-core VM)
BOUND_S = 40.0


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory) -> Path:
    p = tmp_path_factory.mktemp("dask_sweep") / "warn.toml"
    p.write_text(WARN_SWEEP)
    return p


def _env() -> dict:
    src = str(Path(regensus.__file__).parents[1])  # this checkout's source, for the worker processes too
    return {**os.environ, "PYTHONPATH": src + os.pathsep + os.environ.get("PYTHONPATH", "")}


def _start(args: list[str], log: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [DASK, *args], stdout=log.open("w"), stderr=subprocess.STDOUT, env=_env(), start_new_session=True
    )


def _stop(procs: list[subprocess.Popen]) -> None:
    for p in procs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGTERM)  # its own session: the worker's nanny and its child too
    for p in procs:
        try:
            p.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(5)


def _scheduler(folder: Path, procs: list) -> Path:
    """Start a scheduler on 127.0.0.1 (port chosen by the OS); return its scheduler file once written."""
    file = folder / "scheduler.json"
    procs.append(
        _start(
            ["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file", str(file)],
            folder / "scheduler.log",
        )
    )
    deadline = time.monotonic() + BOUND_S
    while not (file.exists() and file.stat().st_size > 0):
        assert time.monotonic() < deadline, (folder / "scheduler.log").read_text()
        assert procs[-1].poll() is None, (folder / "scheduler.log").read_text()
        time.sleep(0.1)
    time.sleep(0.2)  # the file is written whole before the scheduler listens
    return file


def _worker(file: Path, folder: Path, procs: list, name: str) -> None:
    args = ["worker", "--scheduler-file", str(file), "--nthreads", "1", "--no-dashboard", "--host", "127.0.0.1"]
    procs.append(_start([*args, "--name", name], folder / f"{name}.log"))


def _wait_workers(file: Path, n: int) -> None:
    from distributed import Client

    with Client(scheduler_file=str(file), timeout="20s") as c:
        c.wait_for_workers(n, timeout=BOUND_S)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A hand-started cluster: ``dask scheduler`` and two ``dask worker --nthreads 1``; yields the scheduler file."""
    folder = tmp_path_factory.mktemp("cluster")
    procs: list[subprocess.Popen] = []
    try:
        file = _scheduler(folder, procs)
        for i in (1, 2):
            _worker(file, folder, procs, f"w{i}")
        _wait_workers(file, 2)
        yield file
    finally:
        _stop(procs)


@pytest.fixture(scope="module")
def serial_run(sweep_file, tmp_path_factory):
    """The serial run of WARN_SWEEP through the CLI: (its JSON, its dataset, its wall time [s])."""
    out = tmp_path_factory.mktemp("serial") / "out"
    t = time.perf_counter()
    res = runner.invoke(app, ["sweep", str(sweep_file), "-o", str(out), "--serial", "--no-report", "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout), load_sweep(out), time.perf_counter() - t


@pytest.fixture(scope="module")
def pems(tmp_path_factory) -> dict[str, Path]:
    """Two self-signed certificates for 127.0.0.1 made with openssl (each its own CA): a.pem/a.key, b.pem/b.key."""
    openssl = shutil.which("openssl")
    if openssl is None:
        pytest.skip("openssl not installed")
    folder = tmp_path_factory.mktemp("pems")
    for n in ("a", "b"):
        subprocess.run(
            [openssl, "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", str(folder / f"{n}.key"), "-out",
             str(folder / f"{n}.pem"), "-days", "1", "-subj", "/CN=127.0.0.1", "-addext", "subjectAltName=IP:127.0.0.1"],
            check=True, capture_output=True, timeout=30,
        )  # fmt: skip
    return {f"{n}.{ext}": folder / f"{n}.{ext}" for n in ("a", "b") for ext in ("pem", "key")}


def _tls(pems: dict[str, Path], ca: str, cert: str, key: str) -> list[str]:
    return ["--tls-ca-file", str(pems[ca]), "--tls-cert", str(pems[cert]), "--tls-key", str(pems[key])]


def _address(file: Path) -> str:
    return json.loads(file.read_text())["address"]


# ---------------------------------------------------------------- the hand-started cluster against serial


@pytest.mark.parametrize("how", ["--scheduler", "--scheduler-file"])
def test_cluster_equals_serial_with_its_warnings(how, cluster, serial_run, sweep_file, tmp_path):
    data, df, _ = serial_run
    # the oracle of the warnings: the sweep's own designs raise them (12 designs: tire lift-off, stroke > 0.1 m)
    assert len(data["warnings"]) >= 4, data["warnings"]
    where = _address(cluster) if how == "--scheduler" else str(cluster)
    args = ["sweep", str(sweep_file), "-o", str(tmp_path / "c"), how, where, "--report", "--json"]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    got = json.loads(res.stdout)
    assert got["engine"] == "scheduler" and got["scheduler"] == _address(cluster)
    assert got["chunks_computed"] == 4
    # before the fix: 0 warnings here (they stayed in the workers' logs)
    assert got["warnings"] == data["warnings"]  # the same list, in the same (chunk) order
    assert got["chunk_warnings"] == data["chunk_warnings"] == data["warnings"]
    # one machine, same kernels, same inputs: bit for bit (not a tolerance)
    pd.testing.assert_frame_equal(load_sweep(tmp_path / "c"), df, check_exact=True)
    html = (tmp_path / "c" / "report.html").read_text()
    assert "Plausibility warnings of the designs this run computed" in html
    assert "the tire leaves the road" in html


def test_workers_wanted_beyond_cluster_refused_after_wait(cluster, sweep_file, tmp_path):
    t = time.perf_counter()
    line = run_error(
        "sweep", str(sweep_file), "-o", str(tmp_path / "o"), "--scheduler-file", str(cluster), "--workers", "3",
        "--wait-workers", "0.5",
    )  # fmt: skip
    assert "reports 2 workers after waiting 0.5 s" in line and "--wait-workers" in line
    assert time.perf_counter() - t < BOUND_S


def test_wait_workers_zero_on_a_cluster_with_workers(cluster, sweep_file, tmp_path):
    res = runner.invoke(
        app,
        ["sweep", str(sweep_file), "-o", str(tmp_path / "o"), "--scheduler", _address(cluster), "--wait-workers",
         "0", "--no-report", "--json"],
    )  # fmt: skip
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["chunks_computed"] == 4


# ---------------------------------------------------------------- the warnings transport


def test_collected_plausibility_is_per_thread_and_nested():
    """Two threads collecting at once each get exactly their own warnings (warnings.catch_warnings, process-wide,
    would mix or lose them); an inner block takes its own; outside any block the warning is emitted."""
    barrier = threading.Barrier(2)
    got: dict[str, list[str]] = {}

    def task(name: str) -> None:
        with collected_plausibility() as mine:
            for k in range(50):
                plausibility(f"{name} {k % 10}")  # ten distinct, each raised five times
                if k == 0:
                    barrier.wait(5)
        got[name] = mine

    th = [threading.Thread(target=task, args=(n,)) for n in ("a", "b")]
    for t in th:
        t.start()
    for t in th:
        t.join(10)
    assert got == {n: [f"{n} {k}" for k in range(10)] for n in ("a", "b")}
    with collected_plausibility() as outer:
        plausibility("outer")
        with collected_plausibility() as inner:
            plausibility("inner")
    assert (outer, inner) == (["outer"], ["inner"])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        plausibility("free")
    assert [str(w.message) for w in caught] == ["free"] and caught[0].category is PlausibilityWarning


def test_serial_chunk_warnings_equal_the_chunks_own(sweep_file, tmp_path):
    """Oracle: the warnings each chunk raises when computed directly (warnings.warn, outside the sweep), in chunk
    order, each once, equal what run_sweep reports and re-raises."""
    spec = SweepSpec.from_toml(sweep_file)
    expected: list[str] = []
    for i in range(spec.n_chunks):
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", PlausibilityWarning)
            chunk_columns(spec, i)
        for w in caught:
            if issubclass(w.category, PlausibilityWarning) and str(w.message) not in expected:
                expected.append(str(w.message))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PlausibilityWarning)
        run = run_sweep(spec, tmp_path / "s", serial=True, progress=False)
    assert list(run.chunk_warnings) == expected and len(expected) >= 4
    assert [str(w.message) for w in caught if w.category is PlausibilityWarning] == expected  # once each


def test_threaded_client_gives_the_serial_warnings(sweep_file, serial_run, tmp_path):
    """client= with a threaded in-process LocalCluster (2 threads in one worker, tasks at once): the same list."""
    from distributed import Client, LocalCluster

    spec = SweepSpec.from_toml(sweep_file)
    with (
        LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=":0") as cl,
        Client(cl) as c,
        warnings.catch_warnings(),
    ):
        warnings.simplefilter("ignore", PlausibilityWarning)
        run = run_sweep(spec, tmp_path / "t", client=c, progress=False, wait_workers=np.float64(5))
    assert list(run.chunk_warnings) == serial_run[0]["warnings"]
    pd.testing.assert_frame_equal(load_sweep(tmp_path / "t"), serial_run[1], check_exact=True)


# ---------------------------------------------------------------- refusals: one line, exit code 2, before any work


def _bad_file(tmp: Path, kind: str) -> Path:
    p = tmp / "sched.json"
    contents = {
        "empty": "",
        "garbage": "\x00\x01not json",
        "list": "[1, 2]",
        "no-address": '{"type": "Scheduler"}',
        "number-address": '{"address": 8786}',
        "empty-address": '{"address": ""}',
        "bad-address": '\ufeff{"address": "nonsense"}',  # with a BOM: read, then the address refused
        "bad-scheme": '{"address": "smtp://127.0.0.1:25"}',
    }
    if kind == "missing":
        return tmp / "nope.json"
    if kind == "directory":
        return tmp
    if kind == "fifo":
        os.mkfifo(p)  # reading it would block for ever
        return p
    if kind == "huge":
        p.write_text('{"address": "tcp://127.0.0.1:8786", "pad": "' + "x" * 2_000_000 + '"}')
        return p
    if kind == "latin1":
        p.write_bytes(b'{"address": "\xff"}')
        return p
    p.write_text(contents[kind], encoding="utf-8")
    return p


@pytest.mark.parametrize(
    "kind, msg",
    [
        ("missing", "does not exist"),
        ("directory", "cannot be read"),
        ("empty", "is not a Dask scheduler file"),
        ("garbage", "is not a Dask scheduler file"),
        ("list", "is not a Dask scheduler file"),
        ("no-address", "is not a Dask scheduler file"),
        ("number-address", "is not a Dask scheduler file"),
        ("empty-address", "is not a Dask scheduler file"),
        ("latin1", "cannot be read"),
        ("fifo", "not a regular file"),
        ("huge", "a scheduler file has < 1 kB"),
        ("bad-address", "is not a Dask scheduler address"),
        ("bad-scheme", "is not a Dask scheduler address"),
    ],
)
def test_bad_scheduler_file(kind, msg, sweep_file, tmp_path):
    line = run_error("sweep", str(sweep_file), "-o", str(tmp_path / "o"), "--scheduler-file",
                     str(_bad_file(tmp_path, kind)))  # fmt: skip
    assert msg in line, line
    assert not (tmp_path / "o" / "data").exists() or not any((tmp_path / "o" / "data").iterdir())


@pytest.mark.parametrize(
    "extra, msg",
    [
        (["--scheduler-file", "s.json", "--scheduler", "tcp://127.0.0.1:8786"], "not two"),
        (["--scheduler-file", "s.json", "--serial"], "not both"),
        (["--scheduler-file", "s.json", "--engine", "serial"], "not both"),
        (["--wait-workers", "5"], "--wait-workers is read only with"),
        (["--wait-workers", "5", "--serial"], "--wait-workers is read only with"),
        (["--wait-workers", "5", "--engine", "dask"], "--wait-workers is read only with"),
        (["--scheduler", "tcp://127.0.0.1:8786", "--wait-workers", "nan"], "--wait-workers must be seconds"),
        (["--scheduler", "tcp://127.0.0.1:8786", "--wait-workers", "inf"], "--wait-workers must be seconds"),
        (["--scheduler", "tcp://127.0.0.1:8786", "--wait-workers", "-1"], "--wait-workers must be seconds"),
        (["--scheduler", "tcp://127.0.0.1:8786", "--wait-workers", "1e9"], "--wait-workers must be seconds"),
        (["--scheduler", "tls://127.0.0.1:8786"], "no TLS files are set"),
        (["--scheduler", "tls://127.0.0.1:8786", "--tls-ca-file", "ca.pem"], "missing --tls-cert, --tls-key"),
        (["--scheduler", "tls://127.0.0.1:8786", "--tls-cert", "c.pem", "--tls-key", "k.pem"], "missing --tls-ca-file"),
        (
            [
                "--scheduler",
                "tls://127.0.0.1:8786",
                "--tls-ca-file",
                "nope.pem",
                "--tls-cert",
                "GOOD",
                "--tls-key",
                "GOOD",
            ],
            "is not a file",
        ),  # fmt: skip
        (
            ["--scheduler", "tls://127.0.0.1:8786", "--tls-ca-file", "GOOD", "--tls-cert", "GOOD", "--tls-key", "GOOD"],
            "cannot be used",
        ),  # fmt: skip
        (
            ["--scheduler", "tcp://127.0.0.1:8786", "--tls-ca-file", "GOOD", "--tls-cert", "GOOD", "--tls-key", "GOOD"],
            "give its tls:// address",
        ),  # fmt: skip
        (["--tls-ca-file", "GOOD", "--tls-cert", "GOOD", "--tls-key", "GOOD"], "read only with --scheduler"),
        (["--scheduler", ""], "--scheduler is empty"),
        (["--scheduler", "tcp://127.0.0.1:99999"], "a host and a port 1-65535"),  # at once, not after 10 s
        (["--scheduler", "tcp://127.0.0.1:0"], "a host and a port 1-65535"),
        (["--scheduler", "tcp://:8786"], "a host and a port 1-65535"),
        (["--scheduler", "ucx://127.0.0.1:8786"], "transport cannot be used here"),  # was a NotImplementedError
        (["--scheduler", "   "], "--scheduler is empty"),
        (["--scheduler-file", "tls.json"], "no TLS files are set"),  # the file names a tls:// scheduler
        (["--serial", "--tls-ca-file", "GOOD", "--tls-cert", "GOOD", "--tls-key", "GOOD"], "read only with"),
    ],
)
def test_cli_refusals(extra, msg, sweep_file, tmp_path):
    good = tmp_path / "garbage.pem"  # a file, but no PEM in it
    good.write_text("not a certificate\n")
    (tmp_path / "tls.json").write_text('{"address": "tls://127.0.0.1:8786"}')
    args = [str(good) if a == "GOOD" else a for a in extra]
    args = [str(tmp_path / a) if a.endswith((".json", ".pem")) and not a.startswith("/") else a for a in args]
    t = time.perf_counter()
    line = run_error("sweep", str(sweep_file), "-o", str(tmp_path / "o"), *args)
    assert msg in line, line
    assert time.perf_counter() - t < 15  # refused before any connection attempt's timeout


def test_wait_workers_not_a_number_is_one_line(sweep_file, tmp_path):
    """Through the real entry point (the in-process runner shows click's usage block): one line, exit code 2."""
    res = subprocess.run(
        [sys.executable, "-m", "regensus", "sweep", str(sweep_file), "-o", str(tmp_path / "o"), "--scheduler",
         "tcp://127.0.0.1:8786", "--wait-workers", "abc"],
        capture_output=True, text=True, timeout=120, env=_env(),
    )  # fmt: skip
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1 and "Invalid value for '--wait-workers'" in lines[0], res.stderr


def test_tls_from_dask_config_is_read(sweep_file, tmp_path):
    """No --tls-*: dask's config distributed.comm.tls.* is what a tls:// address uses (here a bad PEM: refused)."""
    import dask

    bad = tmp_path / "bad.pem"
    bad.write_text("nope")
    conf = {"distributed.comm.tls.ca-file": str(bad), "distributed.comm.tls.client.cert": str(bad),
            "distributed.comm.tls.client.key": str(bad)}  # fmt: skip
    with dask.config.set(conf):
        line = run_error("sweep", str(sweep_file), "-o", str(tmp_path / "o"), "--scheduler", "tls://127.0.0.1:8786")
    assert "cannot be used" in line and "distributed.comm.tls.ca-file" in line


@pytest.mark.parametrize(
    "kwargs, msg",
    [
        ({"wait_workers": True, "scheduler": "tcp://127.0.0.1:8786"}, "a number of seconds"),
        ({"wait_workers": "5", "scheduler": "tcp://127.0.0.1:8786"}, "a number of seconds"),
        ({"wait_workers": float("nan"), "scheduler": "tcp://127.0.0.1:8786"}, "must be seconds"),
        ({"wait_workers": 5.0}, "read only with"),
        ({"wait_workers": np.int64(-1), "scheduler": "tcp://127.0.0.1:8786"}, "must be seconds"),  # a number, < 0
        ({"wait_workers": np.float64("inf"), "scheduler": "tcp://127.0.0.1:8786"}, "must be seconds"),
        ({"wait_workers": 1 + 0j, "scheduler": "tcp://127.0.0.1:8786"}, "a number of seconds"),
        ({"scheduler": ""}, "is empty"),
        ({"scheduler_file": 5}, "must be a path"),
        ({"scheduler_file": "s.json", "scheduler": "tcp://127.0.0.1:8786"}, "not two"),
        ({"security": "tls", "scheduler": "tls://127.0.0.1:8786"}, "distributed.Security"),
        ({"security": "SEC"}, "read only with --scheduler"),
    ],
)
def test_api_refusals(kwargs, msg, sweep_file, tmp_path):
    from distributed import Security

    spec = SweepSpec.from_toml(sweep_file)
    kwargs = {k: (Security() if v == "SEC" else v) for k, v in kwargs.items()}
    with pytest.raises(SettingsError, match=msg):
        run_sweep(spec, tmp_path / "o", progress=False, **kwargs)
    assert not (tmp_path / "o").exists()  # refused before the folder is made


def test_client_without_workers_refused_after_wait_workers(sweep_file, tmp_path):
    """client= on a cluster that has no workers yet (an adaptive one before it scales): refused after
    wait_workers, before the output folder is written to."""
    from distributed import Client, LocalCluster

    spec = SweepSpec.from_toml(sweep_file)
    with LocalCluster(n_workers=0, processes=False, dashboard_address=":0") as cl, Client(cl) as c:
        t = time.perf_counter()
        with pytest.raises(SettingsError, match=r"has no workers \(waited 0.3 s\)"):
            run_sweep(spec, tmp_path / "o", client=c, progress=False, wait_workers=0.3)
        assert 0.3 <= time.perf_counter() - t < BOUND_S
    assert not list((tmp_path / "o" / "data").glob("chunk-*"))


def test_api_refuses_security_and_scheduler_file_with_a_client(sweep_file, tmp_path):
    from distributed import Client, LocalCluster, Security

    spec = SweepSpec.from_toml(sweep_file)
    with LocalCluster(n_workers=1, processes=False, dashboard_address=":0") as cl, Client(cl) as c:
        with pytest.raises(SettingsError, match="a client carries its own"):
            run_sweep(spec, tmp_path / "o", client=c, security=Security(), progress=False)
        with pytest.raises(SettingsError, match="not two"):
            run_sweep(spec, tmp_path / "o", client=c, scheduler_file="x.json", progress=False)


def test_tls_key_not_the_certificates_is_refused(pems, sweep_file, tmp_path):
    line = run_error("sweep", str(sweep_file), "-o", str(tmp_path / "o"), "--scheduler", "tls://127.0.0.1:8786",
                     *_tls(pems, "a.pem", "a.pem", "b.key"))  # fmt: skip
    assert "cannot be used" in line and "KEY_VALUES_MISMATCH" in line


def test_tls_cluster_end_to_end(pems, sweep_file, serial_run, tmp_path):
    """A real tls:// scheduler (certificate a, its own CA) that starts without workers, as a dask-jobqueue one does.
    Without the TLS triple its address is refused in one line, and so is a client of another CA (b); with it and
    no worker, refused after --wait-workers 1; with a worker starting late (while the sweep waits for it) the run
    gives the serial run's dataset and warnings."""
    tls = _tls(pems, "a.pem", "a.pem", "a.key")
    file = tmp_path / "scheduler.json"
    procs: list[subprocess.Popen] = []
    try:
        procs.append(_start(["scheduler", "--protocol", "tls", "--host", "127.0.0.1", "--port", "0",
                             "--no-dashboard", "--scheduler-file", str(file), *tls], tmp_path / "s.log"))  # fmt: skip
        deadline = time.monotonic() + BOUND_S
        while not (file.exists() and file.stat().st_size > 0):
            assert time.monotonic() < deadline and procs[0].poll() is None, (tmp_path / "s.log").read_text()
            time.sleep(0.1)
        time.sleep(0.2)
        address = _address(file)
        assert address.startswith("tls://")
        out = str(tmp_path / "o")
        line = run_error("sweep", str(sweep_file), "-o", out, "--scheduler", address)
        assert "tls:// address, but no TLS files are set" in line and "--tls-ca-file" in line
        line = run_error("sweep", str(sweep_file), "-o", out, "--scheduler-file", str(file),
                         *_tls(pems, "b.pem", "b.pem", "b.key"))  # fmt: skip
        assert "cannot reach the Dask scheduler" in line and "TLS certificate does not match" in line
        assert "--tls-ca-file is the CA" in line
        t = time.perf_counter()
        line = run_error("sweep", str(sweep_file), "-o", out, "--scheduler-file", str(file), *tls,
                         "--wait-workers", "1")  # fmt: skip
        waited = time.perf_counter() - t
        assert "has no workers (waited 1 s)" in line and "--wait-workers" in line
        assert 1.0 <= waited < BOUND_S  # it did wait, and no longer than bounded
        procs.append(_start(["worker", address, "--nthreads", "1", "--no-dashboard", "--host", "127.0.0.1", *tls],
                            tmp_path / "w.log"))  # fmt: skip
        res = runner.invoke(app, ["sweep", str(sweep_file), "-o", out, "--scheduler-file", str(file), *tls,
                                  "--wait-workers", str(BOUND_S), "--no-report", "--json"])  # fmt: skip
        assert res.exit_code == 0, res.output
        assert json.loads(res.stdout)["warnings"] == serial_run[0]["warnings"]
        pd.testing.assert_frame_equal(load_sweep(tmp_path / "o"), serial_run[1], check_exact=True)
    finally:
        _stop(procs)
