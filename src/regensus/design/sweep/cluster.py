"""The local Dask cluster a sweep may start, warming and pinning its workers, and the engine rule.

:func:`choose_engine` is the rule by which ``regensus sweep`` (``engine="auto"``, the default)
computes in this process or on a local Dask cluster; see its docstring.
"""

from __future__ import annotations

import math
import os

import numpy as np

#: Wall time [s] a local cluster adds before its first chunk and after its last: importing ``distributed``,
#: spawning the worker processes, loading the kernels on them (:func:`warm_workers`) and shutting them down.
#: Measured on the 2-vCPU development VM with 2 workers: 11.3 s (issue 11), 12.3 s under load 3.4 (2.1 s
#: import, 3.0 s spawn, 6.9 s warm, 2.4 s close), 7.1 s with 1 worker; an idle machine starts faster, so the
#: estimate sits below these.
CLUSTER_STARTUP_S = 8.0
#: Fraction of ``workers``× the serial throughput a local cluster reaches [-] (bench/bench_design.py: the
#: 2-worker cluster's target is 1.6× the serial run).
CLUSTER_EFFICIENCY = 0.8
#: Wall time [s] the local cluster must be estimated to save before the automatic choice starts one
#: (start-up and per-chunk times drift by a factor ~2 on a shared VM).
ENGINE_MARGIN_S = 2.0


def choose_engine(
    n_chunks: int,
    per_chunk_s: float,
    startup_s: float = CLUSTER_STARTUP_S,
    workers: int = 2,
    margin_s: float = ENGINE_MARGIN_S,
    efficiency: float = CLUSTER_EFFICIENCY,
) -> tuple[str, str]:
    """Compute ``n_chunks`` chunks in this process (``"serial"``) or on a local cluster (``"local-cluster"``).

    The rule: estimate the serial time ``T_s = n_chunks · per_chunk_s`` and the cluster's
    ``T_c = startup_s + ceil(n_chunks / workers) · per_chunk_s / efficiency``; start the cluster only
    if it is estimated to save more than ``margin_s``, ``T_s − T_c > margin_s``. So one chunk, one worker
    or a sweep shorter than the start-up always run in this process.

    Parameters
    ----------
    n_chunks : int
        Chunks left to compute, >= 0.
    per_chunk_s : float
        Estimated time of one chunk in one process [s] (``regensus sweep`` times its first chunk here).
    startup_s : float, default :data:`CLUSTER_STARTUP_S`
        Start-up and shut-down cost of the local cluster [s].
    workers : int, default 2
        Worker processes of the local cluster.
    margin_s : float, default :data:`ENGINE_MARGIN_S`
        Saving [s] required to start the cluster.
    efficiency : float, default :data:`CLUSTER_EFFICIENCY`
        Fraction of the ideal parallel speed-up the cluster reaches [-].

    Returns
    -------
    tuple of str
        ``(engine, reason)``: engine ``"serial"`` or ``"local-cluster"``, and a one-line reason with the
        estimates.
    """
    if n_chunks <= 0:
        return "serial", "nothing to compute"
    if n_chunks == 1:
        return "serial", "one chunk to compute: a cluster cannot split it"
    if workers <= 1:
        return "serial", "one worker: a cluster would compute as this process does, after its start-up"
    serial_s = n_chunks * per_chunk_s
    cluster_s = startup_s + math.ceil(n_chunks / workers) * per_chunk_s / efficiency
    est = (
        f"{n_chunks} chunks x {per_chunk_s:.3g} s = {serial_s:.3g} s in this process, "
        f"{cluster_s:.3g} s on {workers} workers incl. {startup_s:.3g} s start-up"
    )
    if serial_s - cluster_s > margin_s:
        return "local-cluster", f"estimated {est}: the cluster saves more than {margin_s:g} s"
    return "serial", f"estimated {est}: the cluster would not save {margin_s:g} s"


def pin_blas_threads() -> None:
    """Limit BLAS/LAPACK to one thread in this process for good (``threadpoolctl.threadpool_limits(1)``).
    For worker processes: a single-threaded worker per
    core gains nothing from BLAS threads, and a threaded BLAS stalls small matrix calls when the
    other cores are busy (a 6×6 ``expm`` took 5-8 ms instead of 12 µs)."""
    import scipy.linalg  # noqa: F401  (scipy's own BLAS: loaded first, so the limit reaches it; the commands
    from threadpoolctl import threadpool_limits  # load scipy lazily, and a library loaded later would keep its threads)

    threadpool_limits(limits=1, user_api="blas")


def warm_process(analysis: str | None = None) -> bool:
    """Import regensus and the Parquet writer, load the compiled kernels (numba cache) and initialise the
    writer in this process (about 0.3 s for pyarrow's import and 0.25 s for its first write, once); for
    ``analysis="harvester"`` also the averaged chain's kernels (:func:`warm_chain`)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from regensus.analysis.harmonic import harmonic_response, harmonic_summary
    from regensus.jit import prefer_compiled

    prefer_compiled()  # a worker runs large chunks: load the compiled kernels now, not interpret the tiny run
    design = {"m_s": np.ones(2), "m_u": 1.0, "k_s": 1.0, "k_t": 1.0, "c_s": 1.0}
    harmonic_response({**design, "m_s": np.ones((2, 1))}, np.ones(2))
    harmonic_summary(design, np.ones(2), 0.01, ["efficiency"])
    pq.write_table(pa.table({"x": np.ones(2)}), pa.BufferOutputStream(), compression="none", use_dictionary=False)
    if analysis == "harvester":
        warm_chain()
    return True


def warm_chain() -> None:
    """Load the averaged harvesting chain's kernels (numba cache) with a 0.05 s run of li2019_rig."""
    from regensus.harvesting.chain import simulate_averaged
    from regensus.harvesting.references import ConstantDamping
    from regensus.mechanics.quarter_car import QuarterCar
    from regensus.parameters.presets import electrical_parameters
    from regensus.roads import Sine

    car = QuarterCar.from_preset("li2019_rig")
    simulate_averaged(car, electrical_parameters("li2019_rig"), Sine(0.008, 3.0), ConstantDamping(1000.0), 0.05)


#: Dask settings of the local cluster :func:`run_sweep` starts (measured on the 2-vCPU development VM):
#:
#: - the workers' periodic housekeeping (statistical profiler every 10 ms, event-loop tick every 20 ms,
#:   system and memory monitors) took 21-26 % of one core in all for 2 idle workers with Dask's defaults,
#:   4-5 % with the intervals below, while the sweep needs both cores for its compiled kernel;
#: - Dask's default ``MALLOC_TRIM_THRESHOLD_=65536`` makes glibc hand freed memory back at once, so every
#:   chunk's fresh arrays are page-faulted in again: unsetting it cut worker CPU per 2.5 M-point chunk from
#:   86-97 to 68-83 ms (three alternating runs). A sweep worker's memory is a few chunk-sized buffers.
LEAN_LOCAL_CLUSTER = {
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "1s",
    # one BLAS thread per single-threaded worker (Dask's defaults too; stated here so they cannot drift)
    "distributed.nanny.pre-spawn-environ.OPENBLAS_NUM_THREADS": 1,
    "distributed.nanny.pre-spawn-environ.OMP_NUM_THREADS": 1,
    "distributed.nanny.pre-spawn-environ.MKL_NUM_THREADS": 1,
}


def local_cluster(n_workers: int = 2):
    """A ``distributed.LocalCluster`` of ``n_workers`` single-threaded worker processes with
    :data:`LEAN_LOCAL_CLUSTER` settings (no dashboard): the cluster ``regensus sweep`` uses by default."""
    import logging

    import dask
    from distributed import LocalCluster

    # A Nanny copies its variables into os.environ before spawning (distributed/nanny.py; it does so again at
    # every worker restart), so a Dask cluster started earlier in this process leaves MALLOC_TRIM_THRESHOLD_
    # there for our workers to inherit. Drop Dask's value while the workers spawn; restore this process's
    # environment (OMP_NUM_THREADS etc. included) afterwards.
    saved = dict(os.environ)
    if os.environ.get("MALLOC_TRIM_THRESHOLD_") == str(
        dask.config.get("distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_", None)
    ):
        del os.environ["MALLOC_TRIM_THRESHOLD_"]
    try:
        with dask.config.set(LEAN_LOCAL_CLUSTER):
            return LocalCluster(
                n_workers=n_workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.CRITICAL,
            )  # task errors still reach the client
    finally:
        os.environ.clear()
        os.environ.update(saved)


def warm_worker(client_pid: int, analysis: str | None = None) -> bool:
    """:func:`warm_process` on a worker, after :func:`pin_blas_threads` if the worker is a process of its own
    (not a thread of the client's process, ``client_pid``, whose BLAS threads are the user's)."""
    if os.getpid() != client_pid:
        pin_blas_threads()
    return warm_process(analysis)


def warm_workers(client, analysis: str | None = None) -> None:
    """Run :func:`warm_worker` on every worker at once, so no chunk pays the first-call cost (seconds) alone
    and every worker process computes with one BLAS thread; ``analysis``: the sweep's (``"harvester"`` also
    loads the chain's kernels)."""
    client.run(warm_worker, os.getpid(), analysis)
