"""Benchmark: the one random-road spectral engine (1, 2 or 4 corners), before and after a change, in one run.

Problems (each a call users make; numba warm, caches as a second call finds them):

* full car, one design: ``rs.vehicle_random_road_statistics(generic_sedan_emd, "C", 20 m/s)`` (target <= 1 ms);
  also a new design each call (``c_e_f`` changed: nothing the vehicle's own arrays could reuse);
* half car, one design, the same road;
* quarter car, one design: ``rs.random_road_statistics(li2019_car, "C", 20 m/s)`` (no quarter-car path slower by
  more than 10 %);
* quarter car, 1000 designs with the tire-damping law ``c_t(f)``: ``spectral_statistics`` at 4001 points;
* full-car sweep, 4096 designs at 201 points: ``vehicle_spectral_statistics`` (the sweeps' kernel);
* a 100 km route of 20 ISO segments on ``generic_sedan_emd`` (``run_route``): per segment.

Each side runs in its own interpreter, alternating (before, after, before, after: the shared machine's drift hits
both); each problem is timed as the best and the median of R calls after one warm-up.

    python bench/bench_spectral.py --before OLD/src     # OLD/src: a checkout before the change (git archive)
    python bench/bench_spectral.py                      # this checkout only
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPEATS = {"full": 200, "full_new": 100, "half": 200, "quarter": 100, "quarter_1000": 5, "sweep_4096": 5, "route": 5}
TARGETS = {"full": "<= 1 ms", "quarter": "<= 1.1x before", "quarter_1000": "<= 1.1x before"}


def _time(fn, n):
    fn()
    out = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return min(out), statistics.median(out)


def emit() -> dict:
    """Time every problem with the regensus on sys.path; a dict name -> (best, median) [s]."""
    import warnings

    import numba  # noqa: F401  (the compiled kernels: both sides run compiled)
    import numpy as np

    import regensus as rs
    from regensus.analysis.random_road import spectral_statistics
    from regensus.analysis.vehicle_spectral import vehicle_spectral_statistics
    from regensus.mechanics.quarter_car import QuarterCar
    from regensus.mechanics.vehicle import Vehicle
    from regensus.studies.route import IsoSegment, Route, run_route

    warnings.simplefilter("ignore")
    v = Vehicle.from_preset("generic_sedan_emd")
    half = Vehicle(v.params, "half")
    q = QuarterCar.from_preset("li2019_car").params
    k = [0]

    def new_design():
        k[0] += 1
        p = v.params.with_overrides({"c_e_f": 1500.0 + k[0]})
        rs.vehicle_random_road_statistics(Vehicle(p, "full"), "C", 20.0)

    rng = np.random.default_rng(1)
    d = {
        "m_s": rng.uniform(200, 400, 1000),
        "m_u": 40.0,
        "k_s": rng.uniform(1e4, 3e4, 1000),
        "k_t": 2e5,
        "c_s": rng.uniform(300, 2000, 1000),
        "c_e": 300.0,
        "c_t_alpha": 100.0,
        "c_t_beta": -0.9667,
    }
    sweep = {"c_e_f": np.linspace(1500.0, 4000.0, 4096), "c_e_r": np.linspace(1200.0, 3000.0, 4096)}
    route = Route(tuple(IsoSegment(c, u / 3.6, 5000.0) for c in "ABCD" for u in (36.0, 54.0, 72.0, 90.0, 108.0)), "")
    problems = {
        "full": lambda: rs.vehicle_random_road_statistics(v, "C", 20.0),
        "full_new": new_design,
        "half": lambda: rs.vehicle_random_road_statistics(half, "C", 20.0),
        "quarter": lambda: rs.random_road_statistics(q, "C", 20.0),
        "quarter_1000": lambda: spectral_statistics(d, "C", 20.0),
        "sweep_4096": lambda: vehicle_spectral_statistics(sweep, v, "C", 20.0),
        "route": lambda: run_route(route, v),
    }
    return {name: _time(fn, REPEATS[name]) for name, fn in problems.items()}


def _side(src: Path | None) -> dict:
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = str(src.resolve())
    res = subprocess.run([sys.executable, __file__, "--emit"], env=env, capture_output=True, text=True, check=False)
    if res.returncode != 0:
        raise SystemExit(res.stderr[-2000:])
    return json.loads(res.stdout.strip().splitlines()[-1])


LABELS = {
    "full": "full car, one design (C, 20 m/s)",
    "full_new": "full car, a new design each call",
    "half": "half car, one design",
    "quarter": "quarter car, one design",
    "quarter_1000": "quarter car, 1000 designs, c_t(f), 4001 points",
    "sweep_4096": "full-car sweep, 4096 designs, 201 points",
    "route": "100 km route, 20 ISO segments (per segment)",
}


def _dense_numpy(v, cls: str, u: float, n: int = 4001):
    """The same statistics without the engine: a dense complex solve of the 14-state system per frequency
    (``np.linalg.solve``), the corners' cross-spectral matrix entry by entry, Simpson's rule in ln f."""
    import numpy as np

    from regensus.analysis.spectral_grid import log_grid
    from regensus.roads import ISO_BAND, iso8608_psd_temporal
    from regensus.roads.two_track import track_coherence

    A, B, C, D = v.state_space()
    m = len(v.corners)
    f, wts = log_grid((ISO_BAND[0] * u, ISO_BAND[1] * u), n)
    w = 2j * np.pi * f
    X = np.linalg.solve(w[:, None, None] * np.eye(A.shape[0]) - A, B[:, :m] + w[:, None, None] * B[:, m:])
    H = C @ X + D[:, :m] + w[:, None, None] * D[:, m:]
    p = v.params
    G = iso8608_psd_temporal(f, cls, u)
    tau = np.array([0.0 if c[0] == "f" else p.wheelbase / u for c in v.corners])
    S = np.empty((f.size, m, m), complex)
    for i, a in enumerate(v.corners):
        for j, b in enumerate(v.corners):
            g = 1.0 if a[1] == b[1] else track_coherence(f / u, 0.5 * (p.w_f + p.w_r), "isotropic")
            S[:, i, j] = G * g * np.exp(-w * (tau[i] - tau[j]))
    return wts @ np.einsum("fyj,fjk,fyk->fy", H, S, H.conj()).real


def run(quick: bool):
    """For run_all.py: the full car's one-design call against the dense numpy integration of the same integrals
    (what a user writes without the engine)."""
    import warnings

    import numba  # noqa: F401
    import numpy as np

    import regensus as rs
    from common import Row, measure
    from regensus.mechanics.vehicle import Vehicle

    warnings.simplefilter("ignore")
    v = Vehicle.from_preset("generic_sedan_emd")
    eng = measure(lambda: rs.vehicle_random_road_statistics(v, "C", 20.0), repeats=50 if quick else 200)
    base = measure(lambda: _dense_numpy(v, "C", 20.0), repeats=3 if quick else 10)
    st, var = eng.result, base.result
    names = list(v.outputs)
    diff = max(abs(st.rms[k] ** 2 - var[i]) / max(var[i], 1e-300) for i, k in enumerate(names) if var[i] > 1e-20)
    med = float(np.median(eng.times_s)) * 1e3
    row = Row(
        "full car random-road call (C, 20 m/s) vs dense numpy",
        eng.best_s,
        base.best_s,
        f"{eng.best_s * 1e3:.3f} ms best, {med:.3f} median; max rel diff {diff:.1e}",
        target="<= 1 ms",
        met=eng.best_s <= 1e-3,
    )
    notes = ["before/after of every spectral path: python bench/bench_spectral.py --before OLD/src"]
    return [row], notes


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--before", type=Path, help="src/ of a checkout before the change")
    ap.add_argument("--emit", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--rounds", type=int, default=2, help="alternating rounds of both sides (best over rounds)")
    a = ap.parse_args(argv)
    if a.emit:
        print(json.dumps(emit()))
        return 0
    after_src = Path(__file__).resolve().parents[1] / "src"
    runs = {"before": [], "after": []}
    for _ in range(a.rounds):
        if a.before:
            runs["before"].append(_side(a.before))
        runs["after"].append(_side(after_src))

    def best(side, name):
        rows = runs[side]
        scale = 1.0 / 20 if name == "route" else 1.0
        return min(r[name][0] for r in rows) * scale, statistics.median(r[name][1] for r in rows) * scale

    print("# random-road spectral engine" + (f", before = {a.before}" if a.before else ""))
    head = f"{'problem':48} | {'after best':>10} | {'median':>9} | {'before best':>11} | {'median':>9} | ratio"
    print(head)
    print("-" * len(head))
    for name, label in LABELS.items():
        ab, am = best("after", name)
        line = f"{label:48} | {ab * 1e3:8.3f}ms | {am * 1e3:7.3f}ms"
        if a.before:
            bb, bm = best("before", name)
            line += f" | {bb * 1e3:9.3f}ms | {bm * 1e3:7.3f}ms | {bb / ab:6.2f}x"
        if name in TARGETS:
            line += f"  (target {TARGETS[name]})"
        print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
