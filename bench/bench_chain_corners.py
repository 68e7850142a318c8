"""Benchmark: the averaged chain at every corner, DC side implicit against explicit (theory §3.6).

generic_sedan_chain, full car, constant:1000 at every corner, 10 s of ISO 8608 class C at 20 m/s on two isotropic
tracks: ``simulate_vehicle_chain`` with the DC side stepped by the implicit midpoint rule (``circuit="implicit"``,
0.2 ms) against the same call with the quarter car's explicit midpoint rule (``circuit="explicit"``, the default:
the step the circuit's fastest mode allows, 33 µs for li2019_rig's C_in = 22 µF). Both runs' stored energy
is compared with an explicit run at 5 µs over the first 2 s (the converged reference). Target: >= 200x real time.
The implicit rule is refused to users (``corners_chain.IMPLICIT_CIRCUIT_VALIDATED``: on class D it departs from
the converged run with a closing ledger, theory §3.6); this bench enables it to keep its speed measured.

Run: ``.venv/bin/python bench/bench_chain_corners.py [--quick]`` (also part of ``run_all.py``).
"""

from __future__ import annotations

import statistics
import sys
import warnings

from common import Row, measure, print_rows, quick_flag

DURATION_S = 10.0


def _rows(quick: bool) -> tuple[list[Row], list[str]]:
    from regensus.harvesting import corners_chain
    from regensus.harvesting.corners_chain import simulate_vehicle_chain
    from regensus.mechanics.vehicle import Vehicle
    from regensus.roads.two_track import TwoTrackISORoad

    corners_chain.IMPLICIT_CIRCUIT_VALIDATED = True  # unvalidated (see above): measured, not offered
    v = Vehicle.from_preset("generic_sedan_chain")
    road = TwoTrackISORoad("C", 20.0, seed=1)

    def run(circuit, duration=DURATION_S, step_s=None):
        return simulate_vehicle_chain(v, road, duration, control="constant:1000", circuit=circuit, step_s=step_s)

    reps = 3 if quick else 7
    new = measure(lambda: run("implicit"), repeats=reps)
    old = measure(lambda: run("explicit"), repeats=reps)
    ref_s = 2.0
    ref = run("explicit", ref_s, 5e-6)
    errs = {}
    for name in ("implicit", "explicit"):
        r = run(name, ref_s)
        errs[name] = r.energy_stored_j / ref.energy_stored_j - 1.0
    rt = DURATION_S / new.best_s
    med = DURATION_S / statistics.median(new.times_s)
    rt_old = DURATION_S / old.best_s
    row = Row(
        "full car, averaged chain at every corner, 10 s: DC side implicit (0.2 ms) vs explicit",
        new.best_s,
        old.best_s,
        f"{rt:.0f}x real time (median {med:.0f}x; explicit {rt_old:.0f}x at {old.result.step_s * 1e6:.0f} µs); "
        f"stored energy vs a 5 µs explicit run over {ref_s:g} s: {errs['implicit']:+.2%} (explicit "
        f"{errs['explicit']:+.2%}); ledger residual {new.result.ledger['relative_residual']:.1e}",
        ">= 200x real time",
        rt >= 200.0,
    )
    return [row], []


def run(quick: bool = False) -> tuple[list[Row], list[str]]:
    warnings.simplefilter("ignore")
    return _rows(quick)


def main(argv=None) -> int:
    rows, notes = run(quick_flag(argv))
    print_rows(rows)
    for r in rows:
        print(f"  {r.problem}: target {r.target}: {'MET' if r.met else 'NOT MET'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
