"""Start-up: how long the one-shot commands take as whole processes (issue: answers in under 0.5 s).

Each command runs as a user runs it, ``python -m regensus ARGS`` in a fresh interpreter, until it exits
(its first output comes before that: the whole process is an upper bound). The yardstick
``python -c "import numpy"`` runs in turn with every command (A B A B …), so the ratio of each pair holds
when this shared machine's speed drifts; quote the medians and the median ratio.

Before timing, the package's bytecode is compiled (``compileall``), as an installed package has it;
one warm-up run of each command loads numba's on-disk cache if it uses one (``--cold`` instead gives each
run a fresh, empty ``NUMBA_CACHE_DIR``: the first run after installing).

    python bench/startup.py                       # the package on sys.path, 10 runs each
    python bench/startup.py --src OTHER/src       # another checkout's source
    python bench/startup.py --before OLD/src      # a checkout before a change, in the same run (A B numpy ...)
    python bench/startup.py -n 5 --cold
"""

from __future__ import annotations

import argparse
import compileall
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

#: the one-shot commands of the target, each on its simplest preset call (the default preset li2019_car)
COMMANDS = (
    ("modes --json", ["modes", "--json"]),
    ("random --road-class C --speed 16.67 --json", ["random", "--road-class", "C", "--speed", "16.67", "--json"]),
    ("harmonic -f 1 -a 0.01 --json", ["harmonic", "-f", "1", "-a", "0.01", "--json"]),
    ("loop -f 3 -a 0.004 --json", ["loop", "-f", "3", "-a", "0.004", "--json"]),
    ("--help", ["--help"]),
)
YARDSTICK = [sys.executable, "-c", "import numpy"]
TARGET_S = 0.5


def _run(cmd: list[str], env: dict[str, str]) -> float:
    t0 = time.perf_counter()
    res = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, check=False)
    dt = time.perf_counter() - t0
    if res.returncode != 0:
        raise SystemExit(f"`{' '.join(cmd)}` exited {res.returncode}: {res.stderr.decode()[-500:]}")
    return dt


def _env_for(src: Path | None) -> tuple[dict[str, str], Path]:
    env = dict(os.environ)
    if src is not None:
        src = src.resolve()
        env["PYTHONPATH"] = str(src) + os.pathsep + env.get("PYTHONPATH", "")
    else:
        import regensus

        src = Path(regensus.__file__).resolve().parent.parent
    compileall.compile_dir(str(src / "regensus"), quiet=1)  # an installed package's .pyc files
    return env, src


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("-n", type=int, default=10, help="counted runs of each command (default 10)")
    ap.add_argument("--src", type=Path, default=None, help="a source folder holding regensus/ (default: as imported)")
    ap.add_argument("--before", type=Path, default=None, help="another source folder, timed in the same run (before)")
    ap.add_argument("--cold", action="store_true", help="a fresh numba cache for every run (first run after install)")
    args = ap.parse_args(argv)

    env, src = _env_for(args.src)
    sides = [("after" if args.before else "", env)]
    if args.before is not None:
        before_env, before_src = _env_for(args.before)
        sides.insert(0, ("before", before_env))
        print(f"before: {before_src}")
    print(
        f'source {src}; {args.n} runs each, in turn with `python -c "import numpy"`'
        + (", cold numba cache (a fresh NUMBA_CACHE_DIR each run)" if args.cold else ", warm numba cache")
    )
    print()
    print("| command | | median s | best s | import numpy median s | ratio (median of pairs) | <= 0.5 s |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    with tempfile.TemporaryDirectory() as tmp:
        for label, cmd_args in COMMANDS:
            cmd = [sys.executable, "-m", "regensus", *cmd_args]
            times: dict[str, list[float]] = {side: [] for side, _ in sides}
            yard: list[float] = []
            for side, side_env in sides:
                if not args.cold:
                    _run(cmd, side_env)  # warm-up: fills numba's cache if the command compiles anything
            _run(YARDSTICK, env)
            for i in range(args.n):
                for side, side_env in sides:
                    run_env = dict(side_env)
                    if args.cold:
                        run_env["NUMBA_CACHE_DIR"] = str(Path(tmp) / f"{side}-{label.split()[0]}-{i}")
                    times[side].append(_run(cmd, run_env))
                yard.append(_run(YARDSTICK, env))
            for side, _ in sides:
                a = times[side]
                ratio = statistics.median(x / y for x, y in zip(a, yard, strict=True))
                med = statistics.median(a)
                print(
                    f"| `regensus {label}` | {side} | {med:.3f} | {min(a):.3f} | {statistics.median(yard):.3f} | "
                    f"{ratio:.2f} | {'yes' if med <= TARGET_S else 'no'} |",
                    flush=True,
                )
    return 0


if __name__ == "__main__":
    sys.exit(main())
