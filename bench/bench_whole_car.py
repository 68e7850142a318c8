"""Benchmark: the whole car with a real damper and its chain at every corner (theory §9.7, §3.6).

Three problems, each against what a user would otherwise run:

1. generic_sedan with friction (F_c = 20 N) at every corner on ISO 8608 class C at 20 m/s, two isotropic tracks,
   10 s at 1 kHz, through the corners' integrator — against scipy's ``solve_ivp`` DOP853 (rtol 1e-10) on an
   independent numpy right-hand side of the same car (the oracle of tests/test_corners_nonlinear.py), interval by
   interval on the same piecewise-linear roads, timed over the first 0.5 s and scaled to 10 s. Target: >= 300x
   real time.
2. The quarter car (li2019_car with friction and stops, J_M = 0, 10 s class C) through ``simulate_nonlinear_samples``, which
   since issue 21 runs on the corners' integrator as the one-corner vehicle, against the rectifier's kernel in its
   always-engaged limit (``J_M = 0``): the twin of the deleted quarter-car integrator ``integrate_foh`` (the same
   controller, the same steps, the same operations plus the clutch's checks). Target: no more than 10 % slower.
   (Measured against main's integrate_foh before it was deleted: kernel 5.0 ms against 5.7 ms.)
3. generic_sedan_chain with the averaged chain at every corner (constant:1000), 10 s class C at 20 m/s, against
   four quarter-car averaged-chain runs (``simulate_harvester``, one per corner, each on its own road: what a user
   without the coupled model would run). Target: >= 200x real time.

Run: ``.venv/bin/python bench/bench_whole_car.py [--quick]`` (also part of ``run_all.py``).
"""

from __future__ import annotations

import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from common import Row, measure, print_rows, quick_flag, rel_diff

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

DURATION_S, FS = 10.0, 1000.0


def _friction_car(quick: bool) -> tuple[Row, list[str]]:
    from scipy.integrate import solve_ivp

    from regensus.mechanics.vehicle import Vehicle
    from regensus.mechanics.vehicle_nonlinear import simulate_vehicle_nonlinear
    from regensus.roads.two_track import TwoTrackISORoad
    from test_corners_nonlinear import _oracle_rhs  # the tests' independent right-hand side (one written oracle)

    v = Vehicle.from_preset("generic_sedan", F_c_f=20.0, F_c_r=20.0)
    road = TwoTrackISORoad("C", 20.0, seed=1)
    tm = measure(lambda: simulate_vehicle_nonlinear(v, road, DURATION_S, FS, tracks=None), repeats=3 if quick else 7)
    res = tm.result
    ref_s = 0.1 if quick else 0.5
    g, hs = res.road_m, 1.0 / FS
    rhs = _oracle_rhs(v, g, hs)
    n = int(ref_s * FS)
    y = res.states[0].copy()
    out = [y]
    t0 = time.perf_counter()
    for k in range(n):
        y = solve_ivp(rhs, (k * hs, (k + 1) * hs), y, method="DOP853", rtol=1e-10, atol=1e-13).y[:, -1]
        out.append(y)
    t_ref = (time.perf_counter() - t0) * DURATION_S / ref_s
    err = rel_diff(res.states[: n + 1], np.array(out))
    rt = DURATION_S / tm.best_s
    med = DURATION_S / statistics.median(tm.times_s)
    row = Row(
        "full car, friction at every corner, 10 s",
        tm.best_s,
        t_ref,
        f"{rt:.0f}x real time (median {med:.0f}x); DOP853 state error / peak {err:.1g} over {ref_s:g} s",
        ">= 300x real time",
        rt >= 300.0,
    )
    return row, [f"full car with friction: {res.steps} steps (+{res.rejected_steps} rejected)"]


def _one_corner(quick: bool) -> Row:
    from regensus.mechanics.nonlinear import simulate_nonlinear_samples
    from regensus.mechanics.quarter_car import QuarterCar
    from regensus.mechanics.vehicle_nonlinear import simulate_vehicle_nonlinear
    from regensus.roads import ISO8608Road

    kw = dict(F_c=20.0, stroke_max=0.03, k_stop=1e6, J_M=0.0)  # J_M = 0: the twin's clutch never disengages
    car = QuarterCar.from_preset("li2019_car", **kw)
    twin = QuarterCar.from_preset("li2019_car", transmission="rectifier", **kw)
    road = ISO8608Road("C", 20.0, seed=1)
    t = np.arange(int(DURATION_S * FS) + 1) / FS
    g = road.sample(t)
    reps = 5 if quick else 15
    mine = measure(lambda: simulate_nonlinear_samples(car, t, g), repeats=reps)
    base = measure(lambda: simulate_nonlinear_samples(twin, t, g), repeats=reps)
    vehicle = measure(lambda: simulate_vehicle_nonlinear(car, road, DURATION_S, FS), repeats=reps)
    ratio = mine.best_s / base.best_s
    err = rel_diff(vehicle.result.stroke[:, 0], mine.result["suspension_stroke"])
    return Row(
        "quarter car, friction and stops, 10 s (the one integrator)",
        mine.best_s,
        base.best_s,
        f"{ratio:.2f}x the former integrator's twin (rectifier kernel, J_M = 0; {mine.result.steps} steps against "
        f"{base.result.steps}); as the one-corner vehicle {vehicle.best_s * 1e3:.1f} ms, stroke agreement {err:.1g}",
        "<= 1.10x the former quarter-car integrator",
        ratio <= 1.10,
    )


def _chain_car(quick: bool) -> Row:
    from regensus.harvesting.chain import simulate_harvester
    from regensus.harvesting.corners_chain import simulate_vehicle_chain
    from regensus.harvesting.references import ConstantDamping
    from regensus.mechanics.quarter_car import QuarterCar
    from regensus.mechanics.vehicle import Vehicle
    from regensus.roads import ISO8608Road
    from regensus.roads.two_track import TwoTrackISORoad

    v = Vehicle.from_preset("generic_sedan_chain")
    road = TwoTrackISORoad("C", 20.0, seed=1)
    reps = 2 if quick else 5
    mine = measure(lambda: simulate_vehicle_chain(v, road, DURATION_S, control="constant:1000"), repeats=reps)
    corners = [QuarterCar(v.params.corner(a)) for a in ("f", "f", "r", "r")]

    def four_quarter_cars():
        return [
            simulate_harvester(
                c,
                v.electrical,
                ISO8608Road("C", 20.0, seed=1 + i),
                ConstantDamping(1000.0),
                DURATION_S,
                fidelity="averaged",
            )
            for i, c in enumerate(corners)
        ]

    base = measure(four_quarter_cars, repeats=reps)
    rt = DURATION_S / mine.best_s
    return Row(
        "full car, averaged chain at every corner, 10 s",
        mine.best_s,
        base.best_s,
        f"{rt:.0f}x real time; baseline: four uncoupled quarter-car chains; stored {mine.result.power_stored_w:.1f} W",
        ">= 200x real time",
        rt >= 200.0,
    )


def run(quick: bool = False) -> tuple[list[Row], list[str]]:
    warnings.simplefilter("ignore")
    row, notes = _friction_car(quick)
    return [row, _one_corner(quick), _chain_car(quick)], notes


def main(argv=None) -> int:
    rows, notes = run(quick_flag(argv))
    print_rows(rows)
    for n in notes:
        print("  " + n)
    for r in rows:
        print(f"  {r.problem}: target {r.target}: {'MET' if r.met else 'NOT MET'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
