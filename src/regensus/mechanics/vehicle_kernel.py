"""Compiled kernels of the half and full car's exact time stepping (numba, cached on disk; theory §9.3).

:func:`modal_pairs_block` (the fast path) advances the state in a real modal basis, ``ξ_{k+1} = Λ ξ_k + Γ u_k``
with ``Λ`` of 2×2 blocks, the input terms ``Γ u_k`` given (one BLAS product per block of samples, the inputs
from :func:`road_rows`). :func:`vehicle_foh_block` (the exact-basis path) advances ``x_{k+1} = Φ_x x_k + Φ_g g_k + Φ_s ṡ_g,k`` (state ``x = [q, q̇]``, road
heights ``g_k`` and slopes ``ṡ_g,k = (g_{k+1} − g_k) / h`` under each corner) over a block of samples, for
any number of body coordinates and corners. It writes the states and, per sample, the augmented state in
the ledger basis (:func:`regensus.mechanics.vehicle_time.ledger_basis`): body coordinates, strokes, body rates, stroke rates, tire
deflections and tire deflection rates. The caller accumulates ``S = Σ w wᵀ`` and the outputs from those
rows with one matrix product per block (BLAS), which is far cheaper than per-sample scalar updates.
"""

from __future__ import annotations

import numba
import numpy as np

from regensus.jit import announce_compiles

announce_compiles()  # "compiling … (first run only)" on an interactive stderr


@numba.njit(cache=True, boundscheck=False)
def vehicle_foh_block(PhiT, Gb, kt, ct, x, g, inv_h, k0, k1, X, W, peaks):  # pragma: no cover - compiled
    """Advance the discretised vehicle from sample ``k0`` to ``k1`` (exclusive) of the road ``g``.

    PhiT (2n + 2m, 2n): the transposed transition matrix ``Φᵀ``, rows in the order ``[x, g, ṡ_g]``;
    Gb (m, nb): the body columns of the stroke map (``s = z_u + Gb q_body``); kt, ct (m,): the tires'
    stiffness [N/m] and damping [N·s/m]; x (2n,): the state at
    sample ``k0`` (updated in place to the state at ``k1``); g (N, m): road heights [m]; inv_h = 1/h [1/s];
    X (N, 2n): states written at rows ``k0 … k1 − 1``; W (≥ k1 − k0, 2n + 2m): the ledger-basis rows
    ``[q_body, s, q̇_body, ṡ, d, ḋ]`` of those samples (``d = g − z_u``, ``ḋ = ṡ_g − ż_u``); the last
    sample's road slope is that of the interval before it. peaks (5, m): running max of |s|, |d|, |ḋ|,
    |ṡ_g| and the tire load |k_t d + c_t ḋ| per corner (updated in place).
    """
    n2 = PhiT.shape[1]
    n = n2 // 2
    m = g.shape[1]
    nb = n - m
    N = g.shape[0]
    xn = np.empty(n2)
    sl = np.empty(m)
    for k in range(k0, k1):
        r = k - k0
        kk = k if k < N - 1 else k - 1
        for i in range(m):
            sl[i] = (g[kk + 1, i] - g[kk, i]) * inv_h
        for i in range(n2):
            X[k, i] = x[i]
        for b in range(nb):
            W[r, b] = x[b]
            W[r, n + b] = x[n + b]
        for i in range(m):
            s = x[nb + i]
            sd = x[n + nb + i]
            for b in range(nb):
                s += Gb[i, b] * x[b]
                sd += Gb[i, b] * x[n + b]
            d = g[k, i] - x[nb + i]
            dd = sl[i] - x[n + nb + i]
            W[r, nb + i] = s
            W[r, n + nb + i] = sd
            W[r, n2 + i] = d
            W[r, n2 + m + i] = dd
            peaks[0, i] = max(peaks[0, i], abs(s))
            peaks[1, i] = max(peaks[1, i], abs(d))
            peaks[2, i] = max(peaks[2, i], abs(dd))
            peaks[3, i] = max(peaks[3, i], abs(sl[i]))
            peaks[4, i] = max(peaks[4, i], abs(kt[i] * d + ct[i] * dd))
        if k < N - 1:
            for i in range(n2):
                xn[i] = 0.0
            for j in range(n2):  # column-wise: the inner loop runs over contiguous rows of Φᵀ (vectorised)
                xj = x[j]
                for i in range(n2):
                    xn[i] += PhiT[j, i] * xj
            for j in range(m):
                gj = g[k, j]
                sj = sl[j]
                for i in range(n2):
                    xn[i] += PhiT[n2 + j, i] * gj + PhiT[n2 + m + j, i] * sj
            for i in range(n2):
                x[i] = xn[i]


@numba.njit(cache=True, boundscheck=False)
def road_rows(g, inv_h, k0, k1, Z, off, peak):  # pragma: no cover - compiled
    """The inputs ``u_k = [g_k, ṡ_g,k]`` of samples ``k0 … k1 − 1`` into ``Z[k − k0, off:off + 2m]``: road heights
    g (N, m) [m] and slopes ``(g_{k+1} − g_k) / h`` [m/s] (the last sample repeats the slope before it);
    ``peak`` (m,): running max of |slope| per corner."""
    N, m = g.shape
    for k in range(k0, k1):
        r = k - k0
        kk = k if k < N - 1 else k - 1
        for i in range(m):
            Z[r, off + i] = g[k, i]
            sl = (g[kk + 1, i] - g[kk, i]) * inv_h
            Z[r, off + m + i] = sl
            if abs(sl) > peak[i]:
                peak[i] = abs(sl)


@numba.njit(cache=True, boundscheck=False)
def modal_pairs_block(a, b, c, d, xi, R, nr, Z):  # pragma: no cover - compiled
    """``ξ_{k+1} = Λ ξ_k + R_k`` over ``nr`` samples, ``Λ`` block diagonal with 2×2 blocks
    ``[[a_q, b_q], [c_q, d_q]]`` on the pairs ``(2q, 2q + 1)``.

    ``xi`` (n,): the state at the block's first sample, updated in place to the state after its last;
    R (≥ nr, n): the input terms ``Γ u_k``; writes ``ξ_k`` into ``Z[r, :n]`` (row ``r`` = sample ``k0 + r``).
    Four multiply-adds per pair and step. The pairs go four at a time, each pair's two values held in registers
    over the block: the recursion's latency (one 2×2 block's per step) is shared by four pairs, and no step
    waits for a value it stored the step before.
    """
    n = xi.shape[0]
    p = n // 2
    q = 0
    while q < p:
        g = min(4, p - q)
        if g == 4:
            i0, i1, i2, i3 = 2 * q, 2 * q + 2, 2 * q + 4, 2 * q + 6
            u0, v0, u1, v1 = xi[i0], xi[i0 + 1], xi[i1], xi[i1 + 1]
            u2, v2, u3, v3 = xi[i2], xi[i2 + 1], xi[i3], xi[i3 + 1]
            a0, b0, c0, d0 = a[q], b[q], c[q], d[q]
            a1, b1, c1, d1 = a[q + 1], b[q + 1], c[q + 1], d[q + 1]
            a2, b2, c2, d2 = a[q + 2], b[q + 2], c[q + 2], d[q + 2]
            a3, b3, c3, d3 = a[q + 3], b[q + 3], c[q + 3], d[q + 3]
            for r in range(nr):
                Z[r, i0] = u0
                Z[r, i0 + 1] = v0
                Z[r, i1] = u1
                Z[r, i1 + 1] = v1
                Z[r, i2] = u2
                Z[r, i2 + 1] = v2
                Z[r, i3] = u3
                Z[r, i3 + 1] = v3
                t0 = a0 * u0 + b0 * v0 + R[r, i0]
                v0 = c0 * u0 + d0 * v0 + R[r, i0 + 1]
                u0 = t0
                t1 = a1 * u1 + b1 * v1 + R[r, i1]
                v1 = c1 * u1 + d1 * v1 + R[r, i1 + 1]
                u1 = t1
                t2 = a2 * u2 + b2 * v2 + R[r, i2]
                v2 = c2 * u2 + d2 * v2 + R[r, i2 + 1]
                u2 = t2
                t3 = a3 * u3 + b3 * v3 + R[r, i3]
                v3 = c3 * u3 + d3 * v3 + R[r, i3 + 1]
                u3 = t3
            xi[i0], xi[i0 + 1], xi[i1], xi[i1 + 1] = u0, v0, u1, v1
            xi[i2], xi[i2 + 1], xi[i3], xi[i3 + 1] = u2, v2, u3, v3
        elif g >= 2:
            g = 2
            i0, i1 = 2 * q, 2 * q + 2
            u0, v0, u1, v1 = xi[i0], xi[i0 + 1], xi[i1], xi[i1 + 1]
            a0, b0, c0, d0 = a[q], b[q], c[q], d[q]
            a1, b1, c1, d1 = a[q + 1], b[q + 1], c[q + 1], d[q + 1]
            for r in range(nr):
                Z[r, i0] = u0
                Z[r, i0 + 1] = v0
                Z[r, i1] = u1
                Z[r, i1 + 1] = v1
                t0 = a0 * u0 + b0 * v0 + R[r, i0]
                v0 = c0 * u0 + d0 * v0 + R[r, i0 + 1]
                u0 = t0
                t1 = a1 * u1 + b1 * v1 + R[r, i1]
                v1 = c1 * u1 + d1 * v1 + R[r, i1 + 1]
                u1 = t1
            xi[i0], xi[i0 + 1], xi[i1], xi[i1 + 1] = u0, v0, u1, v1
        else:
            i0 = 2 * q
            u0, v0 = xi[i0], xi[i0 + 1]
            a0, b0, c0, d0 = a[q], b[q], c[q], d[q]
            for r in range(nr):
                Z[r, i0] = u0
                Z[r, i0 + 1] = v0
                t0 = a0 * u0 + b0 * v0 + R[r, i0]
                v0 = c0 * u0 + d0 * v0 + R[r, i0 + 1]
                u0 = t0
            xi[i0], xi[i0 + 1] = u0, v0
        q += g


@numba.njit(cache=True, boundscheck=False)
def column_absmax(P, nr, out):  # pragma: no cover - compiled
    """``out[j] = max(out[j], max |P[:nr, j]|)``, one pass, no temporaries."""
    for r in range(nr):
        for j in range(P.shape[1]):
            a = abs(P[r, j])
            if a > out[j]:
                out[j] = a


@numba.njit(cache=True, boundscheck=False)
def columns_absmax(P, cols, k0, k1, out):  # pragma: no cover - compiled
    """``out[q] = max(out[q], max |P[k0:k1, cols[q]]|)``: the running peaks of some columns of rows ``k0 … k1 − 1``,
    one pass, no temporaries."""
    for r in range(k0, k1):
        for q in range(cols.size):
            a = abs(P[r, cols[q]])
            if a > out[q]:
                out[q] = a


@numba.njit(cache=True)
def grid_road_check(t, g):  # pragma: no cover - compiled
    """One pass over a time grid t (N,) and its corner roads g (N, m): (all finite, max |t_k − (t_0 + k h)|,
    h, max |g|)."""
    N, m = g.shape
    h = (t[N - 1] - t[0]) / (N - 1)
    dev = 0.0
    gmax = 0.0
    for k in range(N):
        if not np.isfinite(t[k]):
            return False, np.inf, h, np.inf
        for i in range(m):
            a = abs(g[k, i])
            if not a < np.inf:  # NaN or inf
                return False, np.inf, h, np.inf
            if a > gmax:
                gmax = a
        d = abs(t[k] - (t[0] + h * k))
        if d > dev:
            dev = d
    return True, dev, h, gmax


__all__ = ["column_absmax", "columns_absmax", "grid_road_check", "modal_pairs_block", "road_rows", "vehicle_foh_block"]
