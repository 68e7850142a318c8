"""The compile notice (regensus.jit): one line when a regensus kernel compiles, nothing on a cache load."""

from __future__ import annotations

import io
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
    # stderr on a pseudo-terminal and a fresh numba cache: the harmonic kernel compiles, and says so
    import os

    code = 'import runpy, sys; sys.argv = ["regensus", "harmonic", "-f", "1", "-a", "0.01", "--json"]; ' + (
        'runpy.run_module("regensus.cli", run_name="__main__")'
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
    assert "compiling regensus.analysis.harmonic." in err and "(first run only" in err, err
    assert out.startswith(b"{")  # stdout (the JSON) is untouched


def test_cli_output_is_unchanged_when_piped(tmp_path):
    # a fresh numba cache dir: the harmonic kernel compiles, but stderr is a pipe, so nothing is printed
    code = textwrap.dedent(
        """
        import os, runpy, sys
        sys.argv = ["regensus", "harmonic", "-f", "1", "-a", "0.01", "--json"]
        runpy.run_module("regensus.cli", run_name="__main__")
        """
    )
    env = {"NUMBA_CACHE_DIR": str(tmp_path), "PATH": "/usr/bin:/bin"}
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300)
    assert res.returncode == 0, res.stderr
    assert "compiling" not in res.stderr
