"""Start-up: commands that need only the core import only the core.

Each command runs in a fresh interpreter (as a user runs it); the test lists the heavy libraries left in
``sys.modules`` afterwards. Start-up time itself is measured in ``bench/`` (tests check correctness only).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

#: libraries a core command must not import (each costs 0.1–1 s of start-up)
HEAVY = (
    "dask",
    "distributed",
    "pymoo",
    "SALib",
    "matplotlib",
    "pyarrow",
    "pandas",
    "control",
    "jinja2",
    "scipy.signal",
    "scipy.stats",
)

PROBE = """
import json, runpy, sys
sys.argv = ["regensus", *json.loads(sys.argv[1])]
try:
    runpy.run_module("regensus.cli", run_name="__main__")
except SystemExit as e:
    code = e.code
else:
    code = 0
print(json.dumps({"code": code, "modules": sorted(sys.modules)}), file=sys.stderr)
"""


def _loaded(args: list[str]) -> tuple[int, set[str]]:
    res = subprocess.run(
        [sys.executable, "-c", PROBE, json.dumps(args)], capture_output=True, text=True, timeout=120, check=False
    )
    report = json.loads(res.stderr.strip().splitlines()[-1])
    return report["code"], set(report["modules"])


@pytest.mark.parametrize(
    ("args", "also_absent"),
    [
        (["--help"], ("numpy", "scipy", "numba", "pydantic", "rich")),
        (["--version"], ("numpy", "scipy", "numba", "pydantic")),
        (["presets"], ("scipy", "numba")),
        (["presets", "li2019_car", "--json"], ("scipy", "numba")),
        (["modes", "--json"], ("numba",)),
        (["loop", "-f", "3", "-a", "0.004", "--json"], ("numba",)),
        (["harmonic", "-f", "1", "-a", "0.01", "--json"], ()),
    ],
)
def test_core_commands_import_only_the_core(args, also_absent):
    code, modules = _loaded(args)
    assert code in (0, None), code
    loaded = sorted(m for m in (*HEAVY, *also_absent) if m in modules)
    assert not loaded, f"`regensus {' '.join(args)}` imported {loaded}"


def test_import_regensus_is_light():
    res = subprocess.run(
        [sys.executable, "-c", "import json, sys, regensus; print(json.dumps(sorted(sys.modules)))"],
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    modules = set(json.loads(res.stdout))
    assert not {"numpy", "scipy", "numba", "pandas", "matplotlib"} & modules


# ----------------------------------------------------------------------------- issue 24: answers in under 0.5 s
#: the one-shot commands on their simplest preset call (bench/startup.py times the same calls)
ONE_SHOT = {
    "modes": ["modes", "--json"],
    "random": ["random", "--road-class", "C", "--speed", "16.67", "--json"],
    "harmonic": ["harmonic", "-f", "1", "-a", "0.01", "--json"],
    "loop": ["loop", "-f", "3", "-a", "0.004", "--json"],
}
#: what none of them needs: all of scipy (scipy.linalg alone costs ~0.35 s, and numba's first dispatch imports
#: it), numba (~0.3 s to import), the heavy libraries above, and the other commands' modules
NOT_FOR_ONE_SHOT = (
    *HEAVY,
    "scipy",
    "numba",
    "llvmlite",
    "rich",
    "regensus.cli.design",
    "regensus.cli.simulate",
    "regensus.cli.studies",
    "regensus.cli.roads",
    "regensus.cli.route",
    "regensus.mechanics.time_domain",
    "regensus.mechanics.vehicle",
    "regensus.studies",
    "regensus.reporting",
    "regensus.design",
)

PROBE_JSON = PROBE.replace(
    'runpy.run_module("regensus.cli", run_name="__main__")',
    "import contextlib, io\n    out = io.StringIO()\n    with contextlib.redirect_stdout(out):\n"
    '        runpy.run_module("regensus.cli", run_name="__main__")',
).replace(
    'print(json.dumps({"code": code, "modules": sorted(sys.modules)}), file=sys.stderr)',
    'print(json.dumps({"code": code, "modules": sorted(sys.modules), "out": out.getvalue()}), file=sys.stderr)',
)


def _run_fresh(args: list[str]) -> tuple[int, set[str], dict]:
    res = subprocess.run(
        [sys.executable, "-c", PROBE_JSON, json.dumps(args)], capture_output=True, text=True, timeout=120, check=False
    )
    report = json.loads(res.stderr.strip().splitlines()[-1])
    return report["code"], set(report["modules"]), json.loads(report["out"])


@pytest.mark.parametrize("name", list(ONE_SHOT))
def test_one_shot_commands_load_numpy_but_neither_scipy_nor_numba(name):
    code, modules, out = _run_fresh(ONE_SHOT[name])
    assert code in (0, None), code
    assert out["warnings"] == []  # it ran and answered (a JSON result)
    loaded = sorted(m for m in NOT_FOR_ONE_SHOT if m in modules)
    assert not loaded, f"`regensus {' '.join(ONE_SHOT[name])}` imported {loaded}"
    assert "numpy" in modules and "regensus.cli.analyses" in modules  # the probe can see what was loaded


def test_interpreted_random_road_agrees_with_the_compiled_kernel():
    # oracle: the compiled kernel in this process (numba imported first, so regensus.jit.interpret is False);
    # the fresh CLI run evaluated the same source interpreted (numba absent, checked above). Tolerance 1e-12
    # relative: the compiled kernel is built with fastmath (reassociation), so each point may differ by a few
    # ulp and the 4001-point Simpson sums by ~1e-15.
    import numba  # noqa: F401

    from regensus.analysis.random_road import random_road_statistics
    from regensus.mechanics.quarter_car import QuarterCar

    code, modules, out = _run_fresh(ONE_SHOT["random"])
    assert code in (0, None) and "numba" not in modules
    ref = random_road_statistics(QuarterCar.from_preset("li2019_car").params, "C", 16.67).to_dict()
    for key in ("body_acceleration_rms", "tire_load_rms", "suspension_stroke_rms", "power_motor_w"):
        assert out[key] == pytest.approx(ref[key], rel=1e-12, abs=0), key


def test_interpreted_harmonic_kernel_agrees_with_the_compiled_one_and_with_a_linear_solve():
    import numpy as np

    from regensus.analysis import harmonic as H
    from regensus.jit import interpreted

    rng = np.random.default_rng(3)
    n, nf = 40, 25
    d = {
        "m_s": rng.uniform(200, 400, (n, 1)),
        "m_u": rng.uniform(30, 60, (n, 1)),
        "k_s": rng.uniform(1e4, 4e4, (n, 1)),
        "k_t": rng.uniform(1.5e5, 3e5, (n, 1)),
        "c_s": rng.uniform(0, 2000, (n, 1)),
        "c_e": rng.uniform(0, 2000, (n, 1)),
        "b": rng.uniform(0, 20, (n, 1)),
        "c_t": rng.uniform(0, 300, (n, 1)),
    }
    f = np.geomspace(0.3, 30.0, nf)
    z3 = np.full((1, nf), 0.01)
    shape = (n, nf)
    views = [np.broadcast_to(d[k], shape) for k in H.DESIGN_VARIABLES] + [np.broadcast_to(f, shape), z3]
    views = [np.broadcast_to(v, shape) for v in views]
    out_i, out_c = np.empty((H._N_OUT, *shape)), np.empty((H._N_OUT, *shape))
    tot_i, lo_i, hi_i = interpreted(H._harmonic_kernel)(*views, out_i)
    tot_c, lo_c, hi_c = H._harmonic_kernel(*views, out_c)  # the compiled kernel (numba)
    # tolerance 1e-12 relative (fastmath rounding in the compiled kernel); the two are the same source
    np.testing.assert_allclose(out_i, out_c, rtol=1e-12, atol=0)
    assert tot_i == pytest.approx(tot_c, rel=1e-12) and lo_i == pytest.approx(lo_c, rel=1e-12)
    # independent oracle for the interpreted path: numpy's complex solve of (K - w^2 M + j w C) Z = F (theory §4)
    for i, j in ((0, 0), (7, 12), (39, 24)):
        p = {k: float(d[k][i, 0]) for k in d}
        w = 2 * np.pi * f[j]
        c = p["c_s"] + p["c_e"]
        M = np.array([[p["m_s"] + p["b"], -p["b"]], [-p["b"], p["m_u"] + p["b"]]])
        K = np.array([[p["k_s"], -p["k_s"]], [-p["k_s"], p["k_s"] + p["k_t"]]])
        C = np.array([[c, -c], [-c, c + p["c_t"]]])
        Z = np.linalg.solve(K - w**2 * M + 1j * w * C, [0.0, (p["k_t"] + 1j * w * p["c_t"]) * 0.01])
        # tolerance 1e-11 relative: two 2x2 complex solves (Cramer's rule against LU), well conditioned here
        assert out_i[H.HarmonicOutput.stroke_amplitude_m, i, j] == pytest.approx(abs(Z[0] - Z[1]), rel=1e-11)
        assert out_i[H.HarmonicOutput.power_motor_w, i, j] == pytest.approx(
            0.5 * p["c_e"] * w**2 * abs(Z[0] - Z[1]) ** 2, rel=1e-11, abs=1e-300
        )


POLICY_PROBE = """
import json, sys
from regensus import jit
first = jit.interpret(10)
big = jit.interpret(jit.INTERPRETED_POINTS)
second = jit.interpret(10)
import numba
after_numba = jit.interpret(10)
print(json.dumps([first, big, second, after_numba, "numba" in sys.modules]))
"""


def test_interpret_policy_budget_then_compiled():
    # a fresh process: small calls interpreted, a call past the budget compiled; once numba is loaded, compiled
    res = subprocess.run([sys.executable, "-c", POLICY_PROBE], capture_output=True, text=True, timeout=60, check=True)
    assert json.loads(res.stdout) == [True, False, True, False, True]


def test_prefer_compiled_turns_interpretation_off():
    code = "from regensus import jit; jit.prefer_compiled(); print(jit.interpret(1))"
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert res.stdout.strip() == "False"


def test_lazy_api_names_resolve_and_are_listed():
    # `import regensus as rs; rs.X` works for the names a one-shot command's path uses, and dir() lists them all
    res = subprocess.run(
        [
            sys.executable,
            "-c",
            "import json, sys, regensus as rs; names = dir(rs); "
            "ok = all(callable(getattr(rs, n)) for n in ('modal_analysis', 'harmonic_response', "
            "'random_road_statistics', 'damper_loop', 'QuarterCar', 'load_preset')); "
            "print(json.dumps([names == sorted(rs.__all__), ok, 'numba' in sys.modules, 'scipy' in sys.modules]))",
        ],
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    assert json.loads(res.stdout) == [True, True, False, False]


def test_an_interpreter_error_falls_back_to_the_compiled_kernel(monkeypatch):
    # where Python raises (a division by an exact 0.0 of Python floats) numba's error_model="numpy" gives inf/NaN:
    # harmonic_response then runs the compiled kernel; oracle: the compiled dispatcher called directly (1e-12
    # relative would also cover an interpreted reference: fastmath rounding)
    import numpy as np

    from regensus.analysis import harmonic as H
    from regensus.jit import compiled
    from regensus.mechanics.quarter_car import QuarterCar

    params = QuarterCar.from_preset("li2019_car").params
    raised = []

    def raising(kernel):
        def run(*args):
            raised.append(kernel)
            raise ZeroDivisionError("float division by zero")

        return run

    monkeypatch.setattr(H, "interpret", lambda n: True)
    monkeypatch.setattr(H, "interpreted", raising)
    got = H.harmonic_response(params, [1.0, 2.0], 0.01)
    assert raised  # the interpreted run was tried first
    d = H.design_arrays(params, [1.0, 2.0])
    views = [np.broadcast_to(np.asarray(d[k], float), (1, 2)) for k in H.DESIGN_VARIABLES]
    views += [np.array([[1.0, 2.0]]), np.full((1, 2), 0.01)]
    out = np.empty((H._N_OUT, 1, 2))
    compiled(H._harmonic_kernel)(*views, out)
    np.testing.assert_allclose(got.power_motor_w, out[H.HarmonicOutput.power_motor_w, 0], rtol=1e-12, atol=0)


def test_compiling_rebinds_the_module_names_to_numba_dispatchers():
    # warmup.kernels() and numba's own callee resolution read the module's globals: after the first compiled call
    # they hold numba's dispatchers, and the Kernel's attributes are the dispatcher's
    from numba.core.registry import CPUDispatcher

    from regensus.analysis import harmonic as H
    from regensus.jit import compiled

    dispatcher = compiled(H._harmonic_kernel)
    assert isinstance(dispatcher, CPUDispatcher) and isinstance(vars(H)["_point"], CPUDispatcher)
    assert vars(H)["_harmonic_kernel"] is dispatcher and compiled(dispatcher) is dispatcher
