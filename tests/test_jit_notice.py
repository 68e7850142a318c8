"""The compile notice (regensus.jit): one line when a regensus kernel compiles, nothing on a cache load."""

from __future__ import annotations

import io
import re
import subprocess
import sys
import textwrap

from numba.core import event

from regensus.jit import make_listener


def test_listener_prints_once_per_outermost_regensus_compile(tmp_path):
    # a fresh, uncached kernel in a regensus.* module name: its compile fires numba:compile exactly once
    import numba

    src = "def twice(x):\n    return 2.0 * x\n"
    ns: dict = {"__name__": "regensus.test_kernel"}
    exec(compile(src, str(tmp_path / "k.py"), "exec"), ns)
    kernel = numba.njit(cache=False)(ns["twice"])
    stream = io.StringIO()
    listener = make_listener(stream)
    event.register("numba:compile", listener)
    try:
        assert kernel(3.0) == 6.0
        assert kernel(4.0) == 8.0  # compiled already: no second notice
    finally:
        event.unregister("numba:compile", listener)
    lines = stream.getvalue().splitlines()
    assert len(lines) == 2, lines
    assert lines[0] == "compiling regensus.test_kernel.twice (first run only; cached on disk afterwards) …"
    assert lines[1].startswith("compiled regensus.test_kernel.twice in ")


def test_other_packages_compiles_are_not_announced():
    import numba

    stream = io.StringIO()
    listener = make_listener(stream)
    event.register("numba:compile", listener)
    try:
        assert numba.njit(lambda x: x + 1)(1) == 2  # a user's own kernel (module: this test)
    finally:
        event.unregister("numba:compile", listener)
    assert stream.getvalue() == ""


def test_cli_announces_a_compile_on_a_terminal(tmp_path):
    # stderr on a pseudo-terminal and a fresh numba cache: the nonlinear damper's kernel compiles, and says so
    # (a friction damper: `regensus harmonic` on one design runs its kernel interpreted, see regensus.jit)
    import os

    code = 'import runpy, sys; sys.argv = ["regensus", "loop", "-f", "3", "-a", "0.004", "--set", "F_c=50", ' + (
        '"--json"]; runpy.run_module("regensus.cli", run_name="__main__")'
    )
    primary, secondary = os.openpty()
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=secondary, env=env)
    os.close(secondary)
    out, _ = proc.communicate(timeout=300)
    chunks = []
    while True:
        try:
            data = os.read(primary, 65536)
        except OSError:
            break
        if not data:
            break
        chunks.append(data)
    os.close(primary)
    err = b"".join(chunks).decode()
    assert proc.returncode == 0, err
    assert "compiling regensus.mechanics." in err and "(first run only" in err, err
    assert out.startswith(b"{")  # stdout (the JSON) is untouched


def test_cli_output_is_unchanged_when_piped(tmp_path):
    # a fresh numba cache dir: the friction damper's kernel compiles, but stderr is a pipe, so nothing is printed
    code = textwrap.dedent(
        """
        import os, runpy, sys
        sys.argv = ["regensus", "loop", "-f", "3", "-a", "0.004", "--set", "F_c=50", "--json"]
        runpy.run_module("regensus.cli", run_name="__main__")
        """
    )
    env = {"NUMBA_CACHE_DIR": str(tmp_path), "PATH": "/usr/bin:/bin"}
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert res.returncode == 0, res.stderr
    assert "compiling" not in res.stderr


def test_warm_compiles_or_loads_every_kernel():
    # after warm(), every kernel of the package has a compiled signature (compiled now or loaded from the cache)
    from regensus import warmup

    stream = io.StringIO()
    times = warmup.warm(stream)
    ready = [line for line in stream.getvalue().splitlines() if line.startswith("kernels ready: ")]
    assert len(ready) == len(warmup.GROUPS) == len(times)
    kernels = warmup.kernels()
    assert len(kernels) >= 10  # run_periods, _segment, _rates, …, lti_foh, _harmonic_kernel, _bench_kernel, …
    cold = [f"{k.py_func.__module__}.{k.py_func.__qualname__}" for k in kernels if not k.signatures]
    assert not cold, f"not compiled by warm(): {cold}"


def test_warm_knows_every_module_with_a_kernel():
    # the source is the oracle: every module with an @numba.njit (or regensus.jit's lazy @njit) is in
    # warmup.KERNEL_MODULES (and only those)
    from pathlib import Path

    from regensus import warmup

    src = Path(__file__).resolve().parents[1] / "src"
    found = {
        ".".join(p.relative_to(src).with_suffix("").parts)
        for p in (src / "regensus").rglob("*.py")
        if re.search(r"^@(numba\.)?njit\(", p.read_text(encoding="utf-8"), re.MULTILINE)
    }
    assert found == set(warmup.KERNEL_MODULES)


def test_chain_kernels_have_one_specialisation():
    # the switched kernel's specialisation count: one (a float switch flag, not the literals True/False)
    from regensus import warmup
    from regensus.harvesting import switched as sw

    warmup.warm(io.StringIO())
    assert len(sw.run_periods.signatures) == 1
    for k in (sw._segment, sw._rates):  # compiled in this process (not loaded with run_periods from the cache)
        assert len(k.signatures) <= 1, (k.py_func.__name__, k.signatures)
