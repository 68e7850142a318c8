"""Benchmark 6: what users call, end to end (the README's API calls and the CLI), beside the kernels.

* ``rs.simulate(car, ISO8608Road("C", 16.667, seed=1), duration_s=600)`` (road synthesis included) against
  ``scipy.signal.lsim(interp=True)`` on the same road, synthesis included; on an idle machine and with a
  busy loop (``python -c "while True: pass"``) on another core;
* ``rs.harmonic_response`` (the README's 30 frequencies) against a per-frequency ``np.linalg.solve`` loop;
* ``rs.random_road_statistics`` against a dense-grid ``scipy.signal.freqresp`` integration of |H|² G_d;
* CLI start-up: ``regensus --help`` and ``regensus modes --json`` (subprocesses) against
  ``python -c "import numpy"``;
* the example sweep ``regensus sweep examples/sweep_harmonic.toml``: the default engine against
  ``--serial`` and ``--engine dask`` (the local cluster, the default before the engine rule).

Best and median of the repeats are printed; the ratio column is baseline / regensus (best).
"""

from __future__ import annotations

import contextlib
import math
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from common import Row, bench_main, measure, rel_diff

ROOT = Path(__file__).resolve().parent.parent
REGENSUS = str(Path(sys.executable).with_name("regensus"))
SPEED, DURATION, FS = 16.667, 600.0, 1000.0
TARGET_RATIO = 100.0


def med(tm) -> float:
    return float(np.median(tm.times_s))


@contextlib.contextmanager
def busy_core():
    """A busy-loop process on another core for the duration of the block (killed after)."""
    proc = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        time.sleep(0.3)
        yield proc
    finally:
        proc.kill()
        proc.wait()


def quarter_car_user_path(repeats: int):
    """(regensus Timing, lsim Timing, agreement) for the README's simulate call on a 600 s class-C road."""
    import scipy.signal

    import regensus as rs
    from regensus.roads import ISO8608Road

    car = rs.QuarterCar.from_preset("li2019_car")
    A, B, C, D = car.state_space()
    sys_ = scipy.signal.StateSpace(A, B[:, :1], C, D[:, :1])  # x_g column (c_t = 0 for li2019_car)

    def user():
        return rs.simulate(car, ISO8608Road("C", SPEED, seed=1), duration_s=DURATION)

    def by_lsim():
        t = np.arange(int(round(DURATION * FS)) + 1) / FS
        x_g = ISO8608Road("C", SPEED, seed=1).sample(t)
        return scipy.signal.lsim(sys_, x_g, t, X0=[x_g[0], 0.0, x_g[0], 0.0], interp=True)

    reg = measure(user, repeats=repeats)
    ls = measure(by_lsim, repeats=max(2, repeats // 3), warmup=False)
    return reg, ls, rel_diff(reg.result.states[:, 0], ls.result[2][:, 0])


def cli_time(args: list[str], repeats: int):
    def call():
        subprocess.run(args, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, cwd=ROOT)

    return measure(call, repeats=repeats, warmup=True)


def sweep_time(extra: list[str], repeats: int):
    """Wall time of the example sweep into a fresh folder, and the engine it reports."""
    import json

    times, engine = [], ""
    for _ in range(repeats):
        d = Path(tempfile.mkdtemp(prefix="regensus-bench-sweep-"))
        try:
            t0 = time.perf_counter()
            res = subprocess.run(
                [REGENSUS, "sweep", "examples/sweep_harmonic.toml", "--output", str(d / "s"), "--json", *extra],
                check=True,
                capture_output=True,
                text=True,
                cwd=ROOT,
            )
            times.append(time.perf_counter() - t0)
            engine = json.loads(res.stdout).get("engine", "")
        finally:
            shutil.rmtree(d, ignore_errors=True)
    return min(times), float(np.median(times)), engine


def harmonic_rows(repeats: int):
    import regensus as rs
    from bench_harmonic import eta_loop

    p = rs.QuarterCar.from_preset("wang_hybrid").params
    f = np.linspace(0.5, 15, 30)
    reg = measure(lambda: rs.harmonic_response(p, frequency_hz=f, amplitude_m=0.01), repeats=repeats)
    d = {"m_s": np.array([[p.m_s]]), "m_u": p.m_u, "k_s": p.k_s, "k_t": p.k_t, "c_s": np.array([[p.c_s]])}
    d.update({"c_e": np.array([[p.em_damping]]), "b": p.inertance})
    loop = measure(lambda: eta_loop(d, [0], f, 0.01), repeats=repeats)
    agree = rel_diff(np.ravel(reg.result.efficiency), loop.result[0])
    return reg, loop, agree


def random_road_rows(repeats: int):
    import scipy.signal

    import regensus as rs
    from regensus.roads import ISO_BAND, iso8608_psd_temporal

    car = rs.QuarterCar.from_preset("li2019_car")
    u = 60 / 3.6
    reg = measure(lambda: rs.random_road_statistics(car.params, "C", u), repeats=repeats)
    A, B, C, D = car.state_space()
    sys_ = scipy.signal.StateSpace(A, B[:, :1], C[:1], D[:1, :1])  # x_g -> body acceleration

    def by_hand():
        f = np.geomspace(ISO_BAND[0] * u, ISO_BAND[1] * u, 20001)
        _, h = scipy.signal.freqresp(sys_, 2 * np.pi * f)
        return math.sqrt(np.trapezoid(np.abs(h) ** 2 * iso8608_psd_temporal(f, "C", u), f))

    hand = measure(by_hand, repeats=repeats)
    return reg, hand, abs(reg.result.body_acceleration_rms / hand.result - 1)


def run(quick: bool = False) -> tuple[list[Row], list[str]]:
    r = 3 if quick else 7
    rows: list[Row] = []
    notes: list[str] = []

    # --------------------------------------------------------- quarter car, idle and with a busy core
    for label, ctx in (("idle", contextlib.nullcontext()), ("other core busy", busy_core())):
        with ctx:
            reg, ls, agree = quarter_car_user_path(r)
        ratio = ls.best_s / reg.best_s
        rows.append(
            Row(
                f"user path rs.simulate 600 s vs lsim, {label}",
                reg.best_s,
                ls.best_s,
                f"medians {med(reg):.4g} s / {med(ls):.4g} s (ratio {med(ls) / med(reg):.3g}x); road synthesis "
                f"included on both sides; max rel diff x_s {agree:.1e}",
                target=f">= {TARGET_RATIO:g}x",
                met=ratio >= TARGET_RATIO,
            )
        )

    # --------------------------------------------------------- README API calls
    reg, loop, agree = harmonic_rows(r)
    rows.append(
        Row(
            "rs.harmonic_response (README, 30 freqs) vs solve loop",
            reg.best_s,
            loop.best_s,
            f"medians {med(reg):.3g} s / {med(loop):.3g} s; max rel diff eta {agree:.1e}",
        )
    )
    reg, hand, agree = random_road_rows(r)
    rows.append(
        Row(
            "rs.random_road_statistics vs freqresp + trapezoid",
            reg.best_s,
            hand.best_s,
            f"medians {med(reg):.3g} s / {med(hand):.3g} s; body acceleration RMS rel diff {agree:.1e} "
            "(20 001-point log grid)",
        )
    )

    # --------------------------------------------------------- CLI start-up
    base = cli_time([sys.executable, "-c", "import numpy"], r)
    for args in (["--help"], ["modes", "--json"]):
        tm = cli_time([REGENSUS, *args], r)
        rows.append(
            Row(
                f"CLI start-up: regensus {' '.join(args)}",
                tm.best_s,
                base.best_s,
                f"median {med(tm):.3g} s; baseline python -c 'import numpy' (best {base.best_s:.3g} s, "
                f"median {med(base):.3g} s); ratio < 1 means slower than importing numpy",
                target="< 0.5 s",
                met=tm.best_s < 0.5,
            )
        )

    # --------------------------------------------------------- example sweep
    n_sw = 1 if quick else 2
    d_best, d_med, d_engine = sweep_time([], n_sw)
    s_best, s_med, _ = sweep_time(["--serial"], n_sw)
    rows.append(
        Row(
            "example sweep: default vs --serial",
            d_best,
            s_best,
            f"default engine '{d_engine}', median {d_med:.3g} s; --serial median {s_med:.3g} s; report included",
        )
    )
    if not quick:
        k_best, k_med, _ = sweep_time(["--engine", "dask"], 1)
        rows.append(
            Row(
                "example sweep: default vs --engine dask (local cluster)",
                d_best,
                k_best,
                f"--engine dask (the default before the engine rule) one run {k_best:.3g} s",
            )
        )
    notes.append(
        "user path: best of the repeats, median beside it; the busy-core row runs a `python -c 'while True: "
        "pass'` process during both sides"
    )
    return rows, notes


def main(argv=None) -> int:
    return bench_main("user-path benchmark", run, argv)


if __name__ == "__main__":
    sys.exit(main())
