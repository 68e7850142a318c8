"""Compiled time-domain kernels (numba, cached on disk).

``lti_foh`` advances an exactly discretised linear model driven by a
piecewise-linear road. The augmented state of one sample interval is
``z = [x (n), g, s]`` (state, road displacement at the interval's start,
road slope over it), which evolves as ``ż = Ā z`` inside the interval, so
``x_{k+1} = Φ z_k`` with ``Φ = expm(Ā h)[:n]`` is exact. The kernel also
accumulates ``S = Σ_k z_k z_kᵀ``: every energy integral over an interval is
a quadratic form ``z_kᵀ W z_k`` (Van Loan), so totals are ``Σ W ∘ S`` —
exact, at 21 multiply-adds per step.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, boundscheck=False)
def lti_foh(Phi, Yc, x0, g, h, X, Y, S):
    """Run the discretised quarter car (4 states) over the road samples ``g``.

    Phi (4, 6), Yc (ny, 6), x0 (4,), g (N,), h [s]; writes X (N, 4),
    Y (N, ny) and S (6, 6, upper triangle). The loop bounds are constants so
    that LLVM unrolls the small products.
    """
    N = g.shape[0]
    ny = Yc.shape[0]
    z = np.zeros(6)
    xn = np.zeros(4)
    acc = np.zeros((6, 6))
    for i in range(4):
        z[i] = x0[i]
    inv_h = 1.0 / h
    for k in range(N):
        if k < N - 1:
            s = (g[k + 1] - g[k]) * inv_h
        elif N > 1:
            s = (g[k] - g[k - 1]) * inv_h
        else:
            s = 0.0
        z[4] = g[k]
        z[5] = s
        for i in range(4):
            X[k, i] = z[i]
        for r in range(ny):
            a = 0.0
            for j in range(6):
                a += Yc[r, j] * z[j]
            Y[k, r] = a
        if k < N - 1:
            for i in range(6):
                zi = z[i]
                for j in range(i, 6):
                    acc[i, j] += zi * z[j]
            for i in range(4):
                a = 0.0
                for j in range(6):
                    a += Phi[i, j] * z[j]
                xn[i] = a
            for i in range(4):
                z[i] = xn[i]
    for i in range(6):
        for j in range(i, 6):
            S[i, j] = acc[i, j]


@numba.njit(cache=True)
def grid_check(t, g):
    """One pass over a time grid and its samples: (all finite, max |t_k − (t_0 + k h)|, h)."""
    N = t.shape[0]
    h = (t[N - 1] - t[0]) / (N - 1)
    dev = 0.0
    for k in range(N):
        if not (np.isfinite(t[k]) and np.isfinite(g[k])):
            return False, np.inf, h
        d = abs(t[k] - (t[0] + h * k))
        if d > dev:
            dev = d
    return True, dev, h
