"""Benchmark: a harvester sweep (``analysis = "harvester"``, theory §10) serial vs a 2-worker local Dask cluster.

    .venv/bin/python bench/bench_harvester_sweep.py [--quick]

200 designs (a 200-point Sobol' sample of c_ref, K_e, L_f and lead on li2019_rig), each an averaged
60 s chain run on an ISO class C road at 20 m/s, through ``run_sweep``: serial in this process against
``local_cluster(2)`` (what ``regensus sweep --engine dask`` starts), both writing the Parquet chunks into a
fresh folder. The cluster's start-up is timed separately and excluded; this process and the workers are
warmed with a small sweep first (numba cache load). Serial and cluster runs alternate (a slow spell of the
shared VM hits both); best and median of each are reported. Target: the cluster's throughput >= 1.7x the
serial one (best against best). ``--quick``: 80 designs x 30 s, two pairs (40 x 10 s took 0.3 s serial, too
short to say more than the Dask overhead).
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import Row, bench_main

TARGET_RATIO = 1.7


def sweep_spec(n: int, duration_s: float):
    from regensus.design import SweepSpec

    return SweepSpec.parse(
        {
            "title": "bench harvester",
            "preset": "li2019_rig",
            "analysis": "harvester",
            "design": {
                "method": "sobol",
                "n_samples": n,
                "seed": 3,
                "parameters": {
                    "c_ref": {"min": 600.0, "max": 1500.0},
                    "K_e": {"min": 0.25, "max": 0.35},
                    "L_f": {"min": 150e-6, "max": 330e-6},
                    "lead": {"min": 0.012, "max": 0.02},
                },
            },
            "harvester": {"road": "iso:C:20:1", "duration_s": duration_s, "control": "constant:1000"},
        }
    )


def run(quick: bool = False):
    import shutil
    import statistics

    from distributed import Client

    from regensus.design import load_sweep, run_sweep
    from regensus.design.sweep import local_cluster

    n, duration = (80, 30.0) if quick else (200, 60.0)
    pairs = 2 if quick else 4
    spec = sweep_spec(n, duration)
    warm = sweep_spec(4, 10.0)  # long enough for every design's averaging window
    t_ser, t_par, same, failed = [], [], None, 0
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        run_sweep(warm, tmp / "warm", serial=True, progress=False)  # JIT / cache load here
        t0 = time.perf_counter()
        cl = local_cluster(2)
        client = Client(cl)
        t_start = time.perf_counter() - t0
        try:
            run_sweep(warm, tmp / "warm2", client=client, progress=False)  # warms every worker
            for k in range(pairs):
                for mode, times in (("serial", t_ser), ("cluster", t_par)):
                    serial = mode == "serial"
                    t0 = time.perf_counter()
                    r = run_sweep(spec, tmp / mode, serial=serial, client=None if serial else client, progress=False)
                    times.append(time.perf_counter() - t0)
                    assert r.chunks_computed == spec.n_chunks
                    failed = max(failed, r.designs_failed)
                if k == 0:
                    same = load_sweep(tmp / "serial").equals(load_sweep(tmp / "cluster"))
                for mode in ("serial", "cluster"):
                    shutil.rmtree(tmp / mode)
        finally:
            client.close()
            cl.close()
    best_ser, best_par = min(t_ser), min(t_par)
    med_ser, med_par = statistics.median(t_ser), statistics.median(t_par)
    ratio = best_ser / best_par
    fmt = lambda ts: ", ".join(f"{t:.2f}" for t in ts)  # noqa: E731
    rows = [
        Row(
            f"harvester sweep {n} designs x {duration:g} s averaged, 2-worker LocalCluster vs serial",
            best_par,
            best_ser,
            f"serial {n / best_ser:.1f} designs/s (best; median {n / med_ser:.1f}), cluster {n / best_par:.1f} "
            f"designs/s (best; median {n / med_par:.1f}); ratio best/best {ratio:.2f}x, median/median "
            f"{med_ser / med_par:.2f}x; {spec.n_chunks} chunks of {spec.effective_chunk_size}; identical "
            f"datasets: {same}; designs failing their check: {failed}",
            target=f">= {TARGET_RATIO}x",
            met=ratio >= TARGET_RATIO,
        )
    ]
    notes = [
        f"harvester sweep: cluster start-up {t_start:.2f} s (excluded); serial runs {fmt(t_ser)} s, cluster runs "
        f"{fmt(t_par)} s"
        + (" (--quick: 80 designs x 30 s, 2 pairs; the target is stated for 200 x 60 s)" if quick else "")
    ]
    return rows, notes


def main(argv=None) -> int:
    return bench_main("harvester sweep benchmark", run, argv)


if __name__ == "__main__":
    sys.exit(main())
