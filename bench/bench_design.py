"""Benchmark: design studies at scale (theory §5).

1. A 1 000 000-design harmonic sweep (grid m_s × c_s × c_e, 100 levels each,
   50 log-spaced frequencies 0.5–15 Hz, wang_hybrid with c_t(f)) through
   ``run_sweep``: serial in this process vs ``local_cluster(2)``, the 2-worker
   ``LocalCluster`` (processes, one thread each) that ``regensus sweep`` starts,
   both writing the Parquet chunks. Cluster
   start-up is timed separately and excluded; the workers are warmed with a
   small sweep first (numba cache load). Serial and cluster runs alternate,
   eight of each, and the best of each is compared (see common.py: this VM's
   per-core speed drifts by up to 2x between seconds). Targets: ≥ 20 M
   design-frequency evaluations/s per core serial, cluster ≥ 1.6× serial.
2. One sensitivity map: exact ∂y/∂p of 5 metrics for 5 parameters on 1000
   designs (c_s) × 200 frequencies, against the 10 harmonic solves of a
   central difference (the baseline a user would write).
3. One PSO run (wang_1hz, theory §5 settings: 100 particles, 60 generations)
   against a 20 001-point brute-force grid of the same goal.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import Row, bench_main, measure

TARGET_PER_CORE = 20e6
TARGET_RATIO = 1.6
REPEATS = 8  #: interleaved serial/cluster pairs of the sweep benchmark


def sweep_spec(levels=100, n_freq=50):
    from regensus.design import SweepSpec

    rng = lambda lo, hi: {"min": lo, "max": hi, "n": levels}  # noqa: E731
    return SweepSpec.parse(
        {
            "title": "bench",
            "preset": "wang_hybrid",
            "analysis": "harmonic",
            "design": {
                "method": "grid",
                "parameters": {"m_s": rng(200.0, 350.0), "c_s": rng(200.0, 3000.0), "c_e": rng(100.0, 1500.0)},
            },
            "harmonic": {"frequencies_hz": {"min": 0.5, "max": 15.0, "n": n_freq}},
        }
    )


def bench_sweep(quick: bool):
    import shutil
    import statistics

    from distributed import Client

    from regensus.design import load_sweep, run_sweep
    from regensus.design.sweep import local_cluster

    spec = sweep_spec(100)  # 10 chunks of 100 000 designs (quick: fewer pairs, same sweep)
    n = spec.n_designs
    evals = n * 50
    pairs = 2 if quick else REPEATS
    t_ser, t_par, same = [], [], None
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        run_sweep(sweep_spec(10), tmp / "warm", serial=True, progress=False)  # JIT / cache load
        t0 = time.perf_counter()
        cl = local_cluster(2)  # what `regensus sweep` starts (lean Dask housekeeping settings)
        client = Client(cl)
        t_start = time.perf_counter() - t0
        try:
            run_sweep(sweep_spec(10), tmp / "warm2", client=client, progress=False)  # warms every worker
            for k in range(pairs):  # serial and cluster interleaved, so a slow spell of the VM hits both
                for mode, times in (("serial", t_ser), ("cluster", t_par)):
                    t0 = time.perf_counter()
                    serial = mode == "serial"
                    run = run_sweep(spec, tmp / mode, serial=serial, client=None if serial else client, progress=False)
                    times.append(time.perf_counter() - t0)
                    assert run.chunks_computed == spec.n_chunks
                if k == 0:
                    same = load_sweep(tmp / "serial").equals(load_sweep(tmp / "cluster"))
                    size = sum(p.stat().st_size for p in (tmp / "serial" / "data").glob("*.parquet"))
                for mode in ("serial", "cluster"):
                    shutil.rmtree(tmp / mode)
        finally:
            client.close()
            cl.close()
    best_ser, best_par = min(t_ser), min(t_par)
    per_core = evals / best_ser
    ratio = best_ser / best_par
    med = statistics.median(a / b for a, b in zip(t_ser, t_par))
    fmt = lambda ts: ", ".join(f"{t:.2f}" for t in ts)  # noqa: E731
    rows = [
        Row(
            f"harmonic sweep {n} designs x 50 freqs, serial (evals/s per core)",
            best_ser,
            evals / TARGET_PER_CORE,
            f"{n / best_ser:,.0f} designs/s, {per_core / 1e6:.1f} M evals/s/core; baseline column = time at the "
            f"20 M/s/core target",
            target=f">= {TARGET_PER_CORE / 1e6:g} M evals/s/core",
            met=per_core >= TARGET_PER_CORE,
        ),
        Row(
            f"harmonic sweep {n} designs x 50 freqs, 2-worker LocalCluster vs serial",
            best_par,
            best_ser,
            f"{n / best_par:,.0f} designs/s on the cluster; ratio cluster/serial throughput {ratio:.2f}x (best of "
            f"{pairs} each; median of the {pairs} paired ratios {med:.2f}x); {spec.n_chunks} chunks of "
            f"{spec.effective_chunk_size}; identical datasets: {same}",
            target=f">= {TARGET_RATIO}x",
            met=ratio >= TARGET_RATIO,
        ),
    ]
    notes = [
        f"sweep: cluster start-up {t_start:.2f} s (excluded); every run writes all {spec.n_chunks} chunk files "
        f"(Parquet {size / 1e6:.0f} MB per run) into a fresh folder; serial runs {fmt(t_ser)} s, "
        f"cluster runs {fmt(t_par)} s"
    ]
    return rows, notes


def bench_sensitivity(quick: bool):
    import regensus as rs
    from regensus.design import harmonic_derivatives
    from regensus.design.variables import design_mapping

    p = rs.QuarterCar.from_preset("wang_hybrid").params
    f = np.geomspace(0.5, 15, 200)
    m = design_mapping(p, {"c_s": np.linspace(200, 3000, 1000)[:, None]})
    names = ("m_s", "m_u", "c_s", "k_s", "k_t")
    ex = measure(lambda: harmonic_derivatives(m, f, 0.01, names), repeats=3)

    def central():
        out = []
        for n in names:
            v = np.asarray(m[n], float)
            up, dn = dict(m), dict(m)
            up[n], dn[n] = v * (1 + 1e-6), v * (1 - 1e-6)
            a = rs.harmonic_response(up, f, 0.01).efficiency
            b = rs.harmonic_response(dn, f, 0.01).efficiency
            out.append((a - b) / (2e-6 * v))
        return np.array(out)

    cd = measure(central, repeats=3)
    err = float(np.max(np.abs(ex.result[:, 0] - cd.result)) / np.max(np.abs(cd.result)))
    return [
        Row(
            "sensitivity map 5 params x 1000 designs x 200 freqs, exact vs central difference",
            ex.best_s,
            cd.best_s,
            f"exact derivatives of 5 metrics (central difference: eta only); max rel diff of d eta/dp {err:.1e}",
        )
    ], []


def bench_pso(quick: bool):
    from regensus.design import grid_search, optimize_pso

    pso = measure(lambda: optimize_pso("wang_1hz"), repeats=1 if quick else 3)
    grid = measure(lambda: grid_search("wang_1hz", 20001), repeats=3)
    r, g = pso.result, grid.result
    return [
        Row(
            "PSO wang_1hz (100 particles x 60 gens) vs 20001-point grid",
            pso.best_s,
            grid.best_s,
            f"PSO c_s = {r.x[0]:.4g}, J = {r.goal:.6g}; grid c_s = {g.x[0]:.4g}, J = {g.goal:.6g}; "
            f"{r.n_evaluations} evaluations",
        )
    ], []


def run(quick: bool = False):
    rows, notes = [], []
    for fn in (bench_sweep, bench_sensitivity, bench_pso):
        r, n = fn(quick)
        rows += r
        notes += n
    return rows, notes


def main(argv=None) -> int:
    return bench_main("design studies benchmark", run, argv)


if __name__ == "__main__":
    sys.exit(main())
