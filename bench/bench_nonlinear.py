"""Benchmark: the nonlinear quarter car (friction, travel stops) against solve_ivp DOP853 (theory §10.2).

The direct transmission runs on the one integrator of the mechanics, the corners' ``integrate_corners`` (the quarter
car as the one-corner vehicle, theory §9.7), the lossy screw as its direction mode there; the rectifier on its own
kernel.

li2019_car + F_c = 20 N, stroke_max = 0.03 m, k_stop = 1e6 N/m on ISO 8608 class C at 20 m/s, 600 s at
1 kHz output. Reports the wall time (best and median of 5, after a warm-up), the ratio to real time, and the
largest state error against scipy's DOP853 (rtol 1e-10, atol 1e-13, interval by interval on the same
piecewise-linear road) over the first 2 s, whose time is scaled to 600 s (the reference is a Python RHS).
Then the same car with the mechanical motion rectifier (``transmission = "rectifier"``, theory §10.4): its wall
time, clutch switches and ledger residual (its solve_ivp reference is tests/test_rectifier.py's). Then the same
car with a lossy ball screw (``eta_screw_fwd = 0.9``, ``eta_screw_back = 0.8``, theory §10.1): its wall time,
direction switches and ledger residual (its solve_ivp reference is tests/test_screw_efficiency.py's).
"""

from __future__ import annotations

import statistics
import time
import warnings

import numpy as np
from scipy.integrate import solve_ivp

from regensus.mechanics.nonlinear import damper_force, simulate_nonlinear, simulate_nonlinear_samples
from regensus.mechanics.quarter_car import QuarterCar
from regensus.roads import ISO8608Road

DURATION_S, FS, REF_S = 600.0, 1000.0, 2.0


def _reference(model, t, g):
    p = model.params
    b, ms, mu = p.inertance, p.m_s, p.m_u
    det = ms * mu + b * (ms + mu)
    y = np.array([g[0], 0.0, g[0], 0.0])
    out = [y.copy()]
    for k in range(t.size - 1):
        h, g0, sl = t[k + 1] - t[k], g[k], (g[k + 1] - g[k]) / (t[k + 1] - t[k])

        def f(tau, z, g0=g0, sl=sl):
            s, v = z[2] - z[0], z[3] - z[1]
            F = damper_force(p, s, v)
            d = F["passive"] + F["motor"] + F["friction"]
            spring = p.k_s * s + F["stop"]
            r_s, r_u = spring + d, p.k_t * (g0 + sl * tau - z[2]) - spring - d
            return [z[1], ((mu + b) * r_s + b * r_u) / det, z[3], (b * r_s + (ms + b) * r_u) / det]

        y = solve_ivp(f, (0.0, h), y, method="DOP853", rtol=1e-10, atol=1e-13).y[:, -1]
        out.append(y.copy())
    return np.array(out)


def main() -> None:
    warnings.simplefilter("ignore")
    model = QuarterCar.from_preset("li2019_car", F_c=20.0, stroke_max=0.03, k_stop=1e6)
    road = ISO8608Road("C", 20.0, seed=1)
    simulate_nonlinear(model, road, 1.0)  # compile / load the kernel
    t = np.arange(int(DURATION_S * FS) + 1) / FS
    g = road.sample(t)
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        r = simulate_nonlinear_samples(model, t, g)
        times.append(time.perf_counter() - t0)
    best, med = min(times), statistics.median(times)
    n_ref = int(REF_S * FS) + 1
    t0 = time.perf_counter()
    ref = _reference(model, t[:n_ref], g[:n_ref])
    t_ref = (time.perf_counter() - t0) * DURATION_S / REF_S
    err = np.max(np.abs(r.states[:n_ref] - ref), axis=0) / np.max(np.abs(ref), axis=0)
    print(
        f"nonlinear quarter car, {DURATION_S:g} s at {FS:g} Hz: best {best:.3f} s, median {med:.3f} s, "
        f"{DURATION_S / best:.0f}x real time (median {DURATION_S / med:.0f}x); steps {r.steps} "
        f"(+{r.rejected_steps} rejected), stop contacts {r.stop_contacts}, ledger residual "
        f"{r.energy.relative_residual:.2g}"
    )
    print(
        f"solve_ivp DOP853 (rtol 1e-10) on the first {REF_S:g} s, scaled to {DURATION_S:g} s: {t_ref:.0f} s "
        f"({t_ref / best:.0f}x slower); max state error / peak: {np.max(err):.2g} ({', '.join(f'{e:.1g}' for e in err)})"
    )

    rect = QuarterCar.from_preset("li2019_car", F_c=20.0, stroke_max=0.03, k_stop=1e6, transmission="rectifier")
    simulate_nonlinear(rect, road, 1.0)
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        rr = simulate_nonlinear_samples(rect, t, g)
        times.append(time.perf_counter() - t0)
    best, med = min(times), statistics.median(times)
    print(
        f"with the motion rectifier: best {best:.3f} s, median {med:.3f} s, {DURATION_S / best:.0f}x real time "
        f"(median {DURATION_S / med:.0f}x); steps {rr.steps} (+{rr.rejected_steps} rejected), clutch switches "
        f"{rr.clutch_switches}, engaged {rr.engaged_fraction:.1%}, ledger residual {rr.energy.relative_residual:.2g}"
    )

    screw = QuarterCar.from_preset(
        "li2019_car", F_c=20.0, stroke_max=0.03, k_stop=1e6, eta_screw_fwd=0.9, eta_screw_back=0.8
    )
    simulate_nonlinear(screw, road, 1.0)
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        rs = simulate_nonlinear_samples(screw, t, g)
        times.append(time.perf_counter() - t0)
    best, med = min(times), statistics.median(times)
    print(
        f"with the lossy screw: best {best:.3f} s, median {med:.3f} s, {DURATION_S / best:.0f}x real time "
        f"(median {DURATION_S / med:.0f}x); steps {rs.steps} (+{rs.rejected_steps} rejected), direction switches "
        f"{rs.screw_switches}, screw loss {rs.energy.dissipated_screw_j:.4g} J of "
        f"{rs.energy.dissipated_motor_j:.4g} J harvested, ledger residual {rs.energy.relative_residual:.2g}"
    )


if __name__ == "__main__":
    main()
