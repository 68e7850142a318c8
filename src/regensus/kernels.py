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


@numba.njit(cache=True, fastmath=False, boundscheck=False)
def lti_foh(Phi, Yc, x0, g, h, X, Y, S):
    """Run the discretised model over the road samples ``g``.

    Phi (n, n+2), Yc (ny, n+2), x0 (n,), g (N,), h [s]; writes X (N, n),
    Y (N, ny) and S (n+2, n+2, upper triangle filled).
    """
    n = x0.shape[0]
    m = n + 2
    ny = Yc.shape[0]
    N = g.shape[0]
    z = np.empty(m)
    for i in range(n):
        z[i] = x0[i]
    inv_h = 1.0 / h
    for k in range(N):
        if k < N - 1:
            s = (g[k + 1] - g[k]) * inv_h
        elif N > 1:
            s = (g[k] - g[k - 1]) * inv_h
        else:
            s = 0.0
        z[n] = g[k]
        z[n + 1] = s
        for i in range(n):
            X[k, i] = z[i]
        for r in range(ny):
            acc = 0.0
            for j in range(m):
                acc += Yc[r, j] * z[j]
            Y[k, r] = acc
        if k < N - 1:
            for i in range(m):
                zi = z[i]
                for j in range(i, m):
                    S[i, j] += zi * z[j]
            xn = np.empty(n)
            for i in range(n):
                acc = 0.0
                for j in range(m):
                    acc += Phi[i, j] * z[j]
                xn[i] = acc
            for i in range(n):
                z[i] = xn[i]
