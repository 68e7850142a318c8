"""Benchmark: full-car exact time stepping on two correlated tracks.

Problem: preset ``generic_sedan_emd`` (7 DOF, 14 states, 8 inputs, 27 outputs) on a two-track ISO 8608
class-C road at 20 m/s with isotropic coherence and the wheelbase delay, 600 s at 1 kHz (600 001 samples).
regensus ``simulate_vehicle_samples`` (modal exact first-order-hold stepping, the exact energy ledger per
corner, peaks for the plausibility checks, the summary) against ``scipy.signal.lsim(interp=True)`` on the
same ``A, B, C, D``, road and initial state (its FOH discretisation; with ``--quick`` lsim runs the first
60 s and its time is scaled by 10). Both sides get the same road samples; the road synthesis is timed
separately. The states and outputs are compared (max |Δ| / max |·| over all signals).

Reported: ns per sample, best and median of the repeats, for (1) the run (states and outputs kept in
modal form, ledger, summary), (2) the run and the states and outputs formed as arrays (what lsim returns):
``arrays=True``, one pass, and formed on first access after the run (the recursion run again), (3) the road
synthesis; the ratio lsim / (2, one pass).
"""

from __future__ import annotations

import inspect
import sys
import warnings

import numpy as np

from common import Row, bench_main, measure, numba_cache_state, rel_diff

SPEED = 20.0  # m/s
DURATION = 600.0  # s
FS = 1000.0  # Hz
QUICK_LSIM_DURATION = 60.0  # s
TARGET_RATIO, TARGET_NS = 100.0, 100.0


def problem():
    from regensus.mechanics.vehicle import Vehicle
    from regensus.roads.two_track import TwoTrackISORoad

    v = Vehicle.from_preset("generic_sedan_emd")
    if np.any(v.corner_rates()["c_t"] != 0.0):
        raise RuntimeError("this benchmark assumes c_t = 0 (lsim interpolates the road velocity input linearly)")
    road = TwoTrackISORoad("C", SPEED, "isotropic", seed=1)
    t = np.arange(int(round(DURATION * FS)) + 1) / FS
    return v, road, t


def run(quick: bool):
    import scipy.signal

    from regensus.mechanics import vehicle_kernel as vk
    from regensus.mechanics.vehicle_time import corner_roads, simulate_vehicle_samples, static_equilibrium

    warnings.simplefilter("ignore")  # class C at 20 m/s lifts the rear tires now and then: not timed here
    v, road, t = problem()
    N = t.size
    repeats = 5 if quick else 9
    synth = measure(lambda: corner_roads(v, road, t), repeats=repeats)
    g = synth.result
    sim = measure(lambda: simulate_vehicle_samples(v, t, g).summary(), repeats=repeats)

    one_pass = "arrays" in inspect.signature(simulate_vehicle_samples).parameters  # False on older copies

    def full(arrays=one_pass):
        r = simulate_vehicle_samples(v, t, g, **({"arrays": True} if arrays else {}))
        r.summary()
        return r, r.states, r.outputs

    tf = measure(full, repeats=repeats)
    lazy = measure(lambda: full(False), repeats=repeats) if one_pass else tf
    r, X, Y = tf.result
    kernels = [
        getattr(vk, k) for k in ("modal_block", "csr_rows", "modal_pairs_block", "grid_road_check") if hasattr(vk, k)
    ]
    cache = numba_cache_state(*kernels)

    A, B, C, D = v.state_space()
    slope = np.vstack([np.diff(g, axis=0) * FS, (g[-1] - g[-2]) * FS])
    U = np.hstack([g, slope])
    x0 = static_equilibrium(v, g[0])
    n_l = int(round(QUICK_LSIM_DURATION * FS)) + 1 if quick else N
    ls = measure(lambda: scipy.signal.lsim((A, B, C, D), U[:n_l], t[:n_l], X0=x0, interp=True), 1, warmup=False)
    lsim_s = ls.best_s * (N - 1) / (n_l - 1)
    _, y_l, x_l = ls.result
    d_x = rel_diff(X[:n_l], x_l)
    d_y = max(rel_diff(Y[:n_l, j], y_l[:, j]) for j in range(Y.shape[1]))

    def ns(timing):
        return timing.best_s / N * 1e9, float(np.median(timing.times_s)) / N * 1e9

    b_run, m_run = ns(sim)
    b_full, m_full = ns(tf)
    b_lazy, m_lazy = ns(lazy)
    b_syn, m_syn = ns(synth)
    ratio = lsim_s / tf.best_s
    met = ratio >= TARGET_RATIO and b_full <= TARGET_NS
    rows = [
        Row(
            "full car 600 s two-track vs scipy lsim(interp=True)",
            tf.best_s,
            lsim_s,
            f"{b_full:.0f} ns/sample best, {m_full:.0f} median (states+outputs formed); "
            f"max rel diff states {d_x:.1e}, outputs {d_y:.1e}",
            target=f">= {TARGET_RATIO:.0f}x and <= {TARGET_NS:.0f} ns/sample",
            met=met,
        )
    ]
    notes = [
        f"run (ledger, peaks, summary; states/outputs kept modal): {b_run:.0f} ns/sample best, {m_run:.0f} median"
        f" -> ratio vs lsim {lsim_s / sim.best_s:.0f}x",
        f"run + states and outputs as arrays (arrays=True, one pass): {b_full:.0f} ns/sample best, {m_full:.0f} median"
        f" -> ratio {ratio:.0f}x",
        f"run, then states and outputs formed on first access (the recursion again): {b_lazy:.0f} ns/sample best, "
        f"{m_lazy:.0f} median -> ratio {lsim_s / lazy.best_s:.0f}x",
        f"two-track road synthesis (4 corners, delay): {b_syn:.0f} ns/sample best, {m_syn:.0f} median (not in the ratio)",
        f"lsim: {lsim_s / N * 1e9:.0f} ns/sample"
        + (f" (first {QUICK_LSIM_DURATION:g} s, scaled x{(N - 1) / (n_l - 1):.0f})" if quick else ""),
        f"energy ledger relative residual {r.ledger.relative_residual:.1e} ({r.method} path); first call "
        f"{tf.first_s:.2f} s ({cache})",
    ]
    return rows, notes


def main(argv=None) -> int:
    return bench_main("full-car time-stepping benchmark", run, argv)


if __name__ == "__main__":
    sys.exit(main())
