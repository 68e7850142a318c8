"""Shared, package-independent oracles for the core-physics tests.

Everything here is written from the equations of theory §1.1/§1.2/§4 by hand and
uses only numpy: it never calls regensus code, so it can serve as an
independent oracle for the package's matrices, responses and simulations.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

# Plain-number copies of theory §6 (typed in from the theory manual, not read from the presets).
LI2019_CAR = dict(
    m_s=317.5, m_u=32.5, k_s=22000.0, k_t=192000.0, c=1500.0, b=(4.73e-5 + 1.20e-6) * (2 * np.pi / 0.016) ** 2, c_t=0.0
)
WANG = dict(
    m_s=250.0, m_u=45.0, k_s=16000.0, k_t=160000.0, c_s=1000.0, c_e=62.6 * 77.9 / 10.16, alpha=2283.0, beta=-0.9667
)


def hand_matrices(m_s, m_u, k_s, k_t, c, b, c_t):
    """M, C, K of theory §1.1 rearranged by hand: (m_s+b) ẍ_s − b ẍ_u = …, −b ẍ_s + (m_u+b) ẍ_u = …"""
    M = np.array([[m_s + b, -b], [-b, m_u + b]], dtype=float)
    C = np.array([[c, -c], [-c, c + c_t]], dtype=float)
    K = np.array([[k_s, -k_s], [-k_s, k_s + k_t]], dtype=float)
    return M, C, K


def hand_state_space(m_s, m_u, k_s, k_t, c, b, c_t):
    """(A, B) for state [x_s, v_s, x_u, v_u], input [x_g, v_g], built with np.linalg.inv(M)."""
    M, C, K = hand_matrices(m_s, m_u, k_s, k_t, c, b, c_t)
    Mi = np.linalg.inv(M)
    # second-order form in q = [x_s, x_u]: q̈ = −Mi K q − Mi C q̇ + Mi [0, k_t] x_g + Mi [0, c_t] v_g
    A2 = np.zeros((4, 4))  # ordering [x_s, x_u, v_s, v_u]
    A2[:2, 2:] = np.eye(2)
    A2[2:, :2] = -Mi @ K
    A2[2:, 2:] = -Mi @ C
    B2 = np.zeros((4, 2))
    B2[2:, 0] = Mi @ np.array([0.0, k_t])
    B2[2:, 1] = Mi @ np.array([0.0, c_t])
    perm = [0, 2, 1, 3]  # to [x_s, v_s, x_u, v_u]
    return A2[np.ix_(perm, perm)], B2[perm]


def complex_solve(m_s, m_u, k_s, k_t, c, b, c_t, f_hz):
    """Z = [x_s, x_u] per unit road amplitude by np.linalg.solve of (K − ω²M + jωC) Z = [0, k_t + jω c_t]."""
    M, C, K = hand_matrices(m_s, m_u, k_s, k_t, c, b, c_t)
    w = 2 * np.pi * f_hz
    return np.linalg.solve(K - w**2 * M + 1j * w * C, np.array([0.0, k_t + 1j * w * c_t]))


def ivp_piecewise_linear(m_s, m_u, k_s, k_t, c, b, c_t, t, g, x0, method="DOP853", rtol=1e-12, atol=1e-15):
    """Integrate theory §1.1 with scipy.integrate.solve_ivp on the piecewise-linear road through (t, g).

    One solve_ivp call per sample interval (the road velocity, the segment slope, jumps at the
    samples, so the RHS is smooth only inside an interval). Accelerations come from
    np.linalg.solve of the hand-built mass matrix at every call. Besides the 4 states the
    integrator carries three energy integrals [J] (theory §3.4):
    road work ∫ F_tire ẋ_g dt, ∫ c (ẋ_u − ẋ_s)² dt and ∫ c_t (ẋ_g − ẋ_u)² dt.
    Returns (X (N, 4), E (N, 3)).
    """
    from scipy.integrate import solve_ivp

    M, _, _ = hand_matrices(m_s, m_u, k_s, k_t, c, b, c_t)

    def rhs(tt, y, t0, g0, s):
        x_s, v_s, x_u, v_u = y[:4]
        xg, vg = g0 + s * (tt - t0), s
        f_susp = k_s * (x_u - x_s) + c * (v_u - v_s)  # on the body (inerter force is in M)
        f_tire = k_t * (xg - x_u) + c_t * (vg - v_u)
        a = np.linalg.solve(M, np.array([f_susp, -f_susp + f_tire]))
        return [v_s, a[0], v_u, a[1], f_tire * vg, c * (v_u - v_s) ** 2, c_t * (vg - v_u) ** 2]

    N = t.size
    Y = np.empty((N, 7))
    Y[0] = np.r_[x0, 0.0, 0.0, 0.0]
    for k in range(N - 1):
        s = (g[k + 1] - g[k]) / (t[k + 1] - t[k])
        sol = solve_ivp(rhs, (t[k], t[k + 1]), Y[k], method=method, rtol=rtol, atol=atol, args=(t[k], g[k], s))
        Y[k + 1] = sol.y[:, -1]
    return Y[:, :4], Y[:, 4:]


@pytest.fixture(scope="session")
def li_car():
    from regensus.mechanics.quarter_car import QuarterCar

    return QuarterCar.from_preset("li2019_car")


@pytest.fixture(scope="session")
def wang_car():
    from regensus.mechanics.quarter_car import QuarterCar

    return QuarterCar.from_preset("wang_hybrid")


# --- the suite writes only to temporary folders (issue 19) -------------------------------------------------

from pathlib import Path as _Path  # noqa: E402

ROOT = _Path(__file__).resolve().parents[1]

#: What a run of the suite may change inside the checkout: caches of the tools themselves (Python's bytecode
#: and numba's on-disk kernels beside the sources, pytest's and hypothesis's caches) and the virtualenv.
_TOOL_CACHES = {".git", ".venv", ".pytest_cache", ".hypothesis", "__pycache__", ".mypy_cache", ".ruff_cache"}


def checkout_files(root: _Path = ROOT) -> dict[str, tuple[int, int]]:
    """Every file and folder of the checkout outside the tool caches, with (size, mtime_ns) of the files."""
    import os

    found: dict[str, tuple[int, int]] = {}
    for top, dirs, files in os.walk(root):
        dirs[:] = [d for d in dirs if d not in _TOOL_CACHES and not d.endswith(".egg-info")]
        rel = os.path.relpath(top, root)
        found[rel + "/"] = (0, 0)
        for f in files:
            st = os.stat(os.path.join(top, f))
            found[os.path.join(rel, f)] = (st.st_size, st.st_mtime_ns)
    return found


def pytest_sessionstart(session):
    session.config._checkout_before = checkout_files()


def pytest_sessionfinish(session, exitstatus):
    """Fail the run when a test created, changed or removed anything in the checkout (outside the caches)."""
    before = getattr(session.config, "_checkout_before", None)
    if before is None or os.environ.get("REGENSUS_RECORD_GOLDEN") == "1":  # recording rewrites tests/golden
        return
    after = checkout_files()
    changed = sorted(k for k in before.keys() | after.keys() if before.get(k) != after.get(k))
    if changed:
        print(
            f"\nerror: the test suite changed the checkout (a test must write only to a temporary folder): "
            f"{', '.join(changed[:10])}{' …' if len(changed) > 10 else ''}"
        )
        session.exitstatus = 1


# --- skips that say why (issue 19) ------------------------------------------------------------------------
# A test that needs a system package skips with the reason "needs NAME: HOW TO INSTALL"; the run ends with
# one line per missing package, so a user sees what did not run and how to run it.


@pytest.hookimpl(wrapper=True, tryfirst=True)  # the outermost wrapper: after pytest's short summary
def pytest_terminal_summary(terminalreporter, exitstatus, config):
    yield
    import re
    from collections import Counter

    needs: Counter[tuple[str, str]] = Counter()
    other = 0
    for rep in terminalreporter.stats.get("skipped", []):
        reason = rep.longrepr[2] if isinstance(rep.longrepr, tuple) else str(rep.longrepr)
        m = re.search(r"needs ([\w.-]+): (.+)", reason)
        if m:
            needs[(m.group(1), m.group(2))] += 1
        elif "recorded" not in reason:
            other += 1
    for (name, how), n in sorted(needs.items()):
        terminalreporter.write_line(f"skipped {n} test{'s' if n > 1 else ''}: {name} is not installed; {how}")
    if other:
        terminalreporter.write_line(f"skipped {other} other test{'s' if other > 1 else ''} (reasons above, -ra)")
