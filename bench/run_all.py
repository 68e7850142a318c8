"""Run every regensus benchmark and print a summary table.

    .venv/bin/python bench/run_all.py [--quick]

``--quick`` is passed through to each benchmark (shorter baselines, scaled
and said so; fewer repeats). Exit status is 0 even when a target is missed:
the table says which targets are met.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import bench_chain_corners
import bench_design
import bench_harmonic
import bench_harvest
import bench_harvester_sweep
import bench_quarter_car
import bench_road
import bench_spectral
import bench_user_paths
import bench_vehicle
import bench_whole_car
from common import environment_line, print_rows, quick_flag

BENCHMARKS = (
    ("quarter car", bench_quarter_car),
    ("road synthesis", bench_road),
    ("harmonic", bench_harmonic),
    ("harvesting chain", bench_harvest),
    ("design studies", bench_design),
    ("harvester sweep", bench_harvester_sweep),
    ("user paths", bench_user_paths),
    ("full car", bench_vehicle),
    ("random-road spectral engine", bench_spectral),
    ("whole car (real dampers, chain at every corner)", bench_whole_car),
    ("chain at every corner: DC side implicit vs explicit", bench_chain_corners),
)


def main(argv=None) -> int:
    quick = quick_flag(argv)
    print(f"# regensus benchmarks{' (--quick)' if quick else ''}")
    print("# " + environment_line())
    t_all = time.perf_counter()
    all_rows = []
    for title, mod in BENCHMARKS:
        print(f"\n## {title}")
        t0 = time.perf_counter()
        rows, notes = mod.run(quick)
        print_rows(rows)
        for n in notes:
            print("  " + n)
        print(f"  ({title}: wall time {time.perf_counter() - t0:.1f} s)")
        all_rows += rows

    print(f"\n## summary{' (--quick: baselines shortened/scaled as stated above)' if quick else ''}")
    w = max(len(r.problem) for r in all_rows)
    head = f"{'problem'.ljust(w)} | {'regensus s':>10} | {'baseline s':>10} | {'ratio':>9} | target"
    print(head)
    print("-" * (len(head) + 30))
    for r in all_rows:
        tgt = "" if not r.target else f"{r.target}: {'MET' if r.met else 'NOT MET'}"
        print(f"{r.problem.ljust(w)} | {r.regensus_s:10.4g} | {r.baseline_s:10.4g} | {r.ratio:8.4g}x | {tgt}")
    print(f"\n(total wall time {time.perf_counter() - t_all:.1f} s; " + environment_line().split("; ", 1)[1] + ")")
    return 0


if __name__ == "__main__":
    sys.exit(main())
