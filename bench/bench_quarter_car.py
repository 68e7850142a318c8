"""Benchmark 1: time-domain quarter car on a random road.

Problem: preset ``li2019_car`` on an ISO 8608 class-C road at 60 km/h
(16.667 m/s), 600 s sampled at 1 kHz (600 000 samples), states and the five
outputs at every sample. regensus ``simulate_samples`` (exact first-order-hold
discretisation, compiled kernel, plus the exact energy ledger) against

* ``scipy.signal.lsim(sys, U, t, interp=True)`` (the same FOH discretisation),
* ``control.forced_response`` on ``model.to_control()`` (x_g input),
* ``scipy.integrate.solve_ivp`` (RK45, rtol 1e-8, atol 1e-8, road piecewise
  linear via ``np.interp``) — on the full 600 s, or with ``--quick`` on the
  first 60 s with the time scaled by the duration ratio.

The outputs are compared (max |Δx_s| / max |x_s| against lsim) so that every
method is timed on the same problem.
"""

from __future__ import annotations

import sys

import numpy as np

from common import Row, bench_main, measure, numba_cache_state, rel_diff

SPEED = 16.667  # m/s = 60 km/h
DURATION = 600.0  # s
FS = 1000.0  # Hz
QUICK_IVP_DURATION = 60.0  # s
IVP_RTOL, IVP_ATOL = 1e-8, 1e-8
TARGET_RATIO, TARGET_NS = 100.0, 40.0


def problem():
    from regensus.mechanics.quarter_car import QuarterCar
    from regensus.roads import ISO8608Road

    model = QuarterCar.from_preset("li2019_car")
    if float(model.tire_damping()) != 0.0:
        raise RuntimeError("this benchmark assumes c_t = 0 (only the x_g input column is used)")
    t, x_g = ISO8608Road("C", SPEED, seed=1).synthesize(DURATION, FS)
    return model, t, x_g


def kernel_only(model, t, g, repeats):
    """Time the compiled kernel alone (what simulate_samples calls), to split kernel from overhead."""
    import scipy.linalg

    from regensus.mechanics.kernel import lti_foh
    from regensus.mechanics.time_domain import _augmented

    h = (t[-1] - t[0]) / (t.size - 1)
    A, B, C, D = model.state_space()
    n = A.shape[0]
    Phi = np.ascontiguousarray(scipy.linalg.expm(_augmented(A, B) * h)[:n])
    Yc = np.ascontiguousarray(np.hstack([C, D]))
    x0 = np.array([g[0], 0.0, g[0], 0.0])
    X, Y, S = np.empty((g.size, n)), np.empty((g.size, C.shape[0])), np.zeros((n + 2, n + 2))

    def call():
        S[:] = 0.0
        lti_foh(Phi, Yc, x0, g, h, X, Y, S)

    return measure(call, repeats=repeats)


def expm_cost(model, t, repeats=20):
    """Per-call cost of a 6x6 scipy.linalg.expm, the step matrix a user would otherwise compute for this model."""
    import scipy.linalg

    from regensus.mechanics.time_domain import _augmented

    A, B, _, _ = model.state_space()
    M = _augmented(A, B) * (t[1] - t[0])
    tm = measure(lambda: scipy.linalg.expm(M), repeats=repeats)
    return tm.best_s, float(np.median(tm.times_s))


def run(quick: bool = False) -> tuple[list[Row], list[str]]:
    import control
    import scipy.integrate
    import scipy.signal

    from regensus.mechanics import kernel
    from regensus.mechanics.time_domain import simulate_samples

    model, t, x_g = problem()
    N = t.size
    x0 = np.array([x_g[0], 0.0, x_g[0], 0.0])  # = regensus default (static equilibrium on the road)
    notes = [
        f"problem: li2019_car, ISO 8608 class C at {SPEED} m/s, {DURATION:g} s at {FS:g} Hz = {N} samples; "
        "4 states + 5 outputs per sample"
    ]

    # ------------------------------------------------------------ regensus
    reg = measure(lambda: simulate_samples(model, t, x_g), repeats=5 if quick else 10)
    res = reg.result
    ns = reg.best_s / N * 1e9
    compile_info = (
        f"first call {reg.first_s:.3g} s ({numba_cache_state(kernel.lti_foh)}; "
        f"overhead vs best {reg.first_call_overhead_s:.3g} s, excluded)"
    )
    ker = kernel_only(model, t, x_g, repeats=5 if quick else 10)
    e_best, e_med = expm_cost(model, t)
    notes.append(
        f"regensus simulate_samples: best {reg.best_s:.4g} s = {ns:.1f} ns/sample (incl. outputs and energy "
        f"ledger); median {np.median(reg.times_s):.4g} s; {compile_info}"
    )
    notes.append(
        f"  of which compiled kernel lti_foh alone: {ker.best_s:.4g} s = {ker.best_s / N * 1e9:.1f} ns/sample; "
        f"rest (checks, 2x scipy.linalg.expm, np.diff, ledger) {reg.best_s - ker.best_s:.3g} s; "
        f"one 6x6 expm: best {e_best * 1e6:.1f} us, median {e_med * 1e6:.1f} us"
    )
    notes.append(f"  energy ledger relative residual {res.energy.relative_residual:.2e}")
    if e_best > 1e-3:
        notes.append(
            f"WARNING: a 6x6 scipy.linalg.expm took {e_best * 1e3:.1f} ms (normally ~15 us): OpenBLAS "
            "threads are stalling because the other CPU is busy; simulate_samples (2 expm per call) is "
            "inflated by that much per expm - rerun on an idle machine"
        )

    # ------------------------------------------------------------ scipy.signal.lsim
    A, B, C, D = model.state_space()
    sys_ = scipy.signal.StateSpace(A, B[:, :1], C, D[:, :1])  # x_g column only (c_t = 0)
    ls = measure(
        lambda: scipy.signal.lsim(sys_, x_g, t, X0=x0, interp=True), repeats=1 if quick else 2, warmup=not quick
    )
    _, y_ls, x_ls = ls.result
    d_xs = rel_diff(res.states[:, 0], x_ls[:, 0])
    d_y = max(rel_diff(res.outputs[:, i], y_ls[:, i]) for i in range(y_ls.shape[1]))
    rows = [
        Row(
            "quarter car vs scipy lsim(interp=True)",
            reg.best_s,
            ls.best_s,
            f"{ns:.1f} ns/sample; max rel diff x_s {d_xs:.1e}, all 5 outputs {d_y:.1e}; "
            f"target >= {TARGET_RATIO:g}x and < {TARGET_NS:g} ns/sample",
            target=f">= {TARGET_RATIO:g}x, < {TARGET_NS:g} ns/sample",
            met=(ls.best_s / reg.best_s >= TARGET_RATIO and ns < TARGET_NS),
        )
    ]

    # ------------------------------------------------------------ python-control
    sys_c = model.to_control()[:, 0]  # input x_g
    fr = measure(lambda: control.forced_response(sys_c, T=t, U=x_g, X0=x0), repeats=1 if quick else 2, warmup=not quick)
    d_fr = rel_diff(fr.result.states[0], x_ls[:, 0])
    rows.append(
        Row(
            "quarter car vs control.forced_response",
            reg.best_s,
            fr.best_s,
            f"max rel diff x_s (forced_response vs lsim) {d_fr:.1e}",
        )
    )

    # ------------------------------------------------------------ solve_ivp RK45
    n_ivp = int(round(QUICK_IVP_DURATION * FS)) + 1 if quick else N
    tt, gg = t[:n_ivp], x_g[:n_ivp]
    b = B[:, 0]

    def rhs(tau, x):
        return A @ x + b * np.interp(tau, tt, gg)

    ivp = measure(
        lambda: scipy.integrate.solve_ivp(
            rhs, (tt[0], tt[-1]), x0, method="RK45", rtol=IVP_RTOL, atol=IVP_ATOL, t_eval=tt
        ),
        repeats=1,
        warmup=False,
    )
    sol = ivp.result
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    scale = (t[-1] - t[0]) / (tt[-1] - tt[0])
    d_ivp = rel_diff(sol.y[0], x_ls[:n_ivp, 0])
    how = (
        f"run on {tt[-1] - tt[0]:g} s and scaled x{scale:.4g} to {DURATION:g} s (--quick)"
        if quick
        else f"run on the full {tt[-1] - tt[0]:g} s"
    )
    rows.append(
        Row(
            "quarter car vs solve_ivp RK45",
            reg.best_s,
            ivp.best_s * scale,
            f"{how}, one run; rtol {IVP_RTOL:g} atol {IVP_ATOL:g}, {sol.nfev} rhs evals; "
            f"max rel diff x_s vs lsim {d_ivp:.1e}",
        )
    )
    if max(d_xs, d_fr) > 1e-9 or d_ivp > 1e-4:
        notes.append(
            f"WARNING: outputs disagree (regensus {d_xs:.1e}, forced_response {d_fr:.1e}, "
            f"solve_ivp {d_ivp:.1e}): not the same problem"
        )
    return rows, notes


def main(argv=None) -> int:
    return bench_main("quarter car benchmark", run, argv)


if __name__ == "__main__":
    sys.exit(main())
