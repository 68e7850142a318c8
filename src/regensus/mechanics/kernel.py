"""Compiled time-domain kernels (numba, cached on disk).

``lti_foh`` advances an exactly discretised linear model driven by a
piecewise-linear road. The augmented state of one sample interval is
``z = [x (n), g, s]`` (state, road displacement at the interval's start,
road slope over it), which evolves as ``ż = Ā z`` inside the interval, so
``x_{k+1} = Φ z_k`` with ``Φ = expm(Ā h)[:n]`` is exact. The kernel also
accumulates ``S = Σ_k w_k w_kᵀ`` with ``w = T z`` in the ledger basis
(:class:`LedgerBasis`: relative displacements and velocities across the
damper and the tire): every energy integral over an interval is a quadratic
form ``w_kᵀ W w_k`` (Van Loan), so totals are ``Σ W ∘ S`` — exact, at 21
multiply-adds per step. Accumulating the relative motions, rather than the
absolute ones, keeps the ledger free of cancellation when the wheel follows
the body or the road closely (a stiff damper or tire): ``∫ (ẋ_u − ẋ_s)² dt``
is then a sum of squares, not a small difference of large sums. The slots of
``z`` are :class:`Aug` (:func:`regensus.mechanics.time_domain.simulate_samples`
builds ``Φ`` and the output matrix in that basis).
"""

from __future__ import annotations

import enum

import numba
import numpy as np

from regensus.jit import announce_compiles
from regensus.mechanics.quarter_car import STATES

announce_compiles()  # "compiling … (first run only)" on an interactive stderr


class Aug(enum.IntEnum):
    """Slots of the augmented state ``z`` of one sample interval: the quarter car's states (the
    columns of ``X`` and of ``x0``, in :data:`~regensus.mechanics.quarter_car.STATES` order), then the road."""

    x_s = 0  #: body displacement [m]
    v_s = 1  #: body velocity [m/s]
    x_u = 2  #: wheel displacement [m]
    v_u = 3  #: wheel velocity [m/s]
    x_g = 4  #: road displacement at the interval's start [m]
    slope = 5  #: road slope over the interval [m/s]


N_X = len(STATES)  #: quarter-car states, the first slots of :class:`Aug`
N_AUG = len(Aug)
if tuple(m.name for m in Aug)[:N_X] != STATES:
    raise RuntimeError("Aug must begin with the quarter car's STATES, in order")


class LedgerBasis(enum.IntEnum):
    """Slots of ``w = T z``, the basis in which :func:`lti_foh` accumulates ``S`` (see :func:`ledger_basis`)."""

    x_s = 0  #: body displacement [m]
    v_s = 1  #: body velocity [m/s]
    stroke = 2  #: x_u − x_s [m]
    stroke_rate = 3  #: v_u − v_s [m/s]
    tire_deflection = 4  #: x_g − x_u [m]
    tire_deflection_rate = 5  #: road slope − v_u [m/s]


class Peak(enum.IntEnum):
    """Slots of the ``peaks`` that :func:`lti_foh` records: largest magnitudes over the intervals' starts."""

    stroke = 0  #: |x_u − x_s| [m]
    tire_deflection = 1  #: |x_g − x_u| [m]
    tire_deflection_rate = 2  #: |ẋ_g − v_u| [m/s]
    slope = 3  #: |ẋ_g| [m/s]


def ledger_basis() -> np.ndarray:
    """``T`` (6, 6) with ``w = T z``: rows :class:`LedgerBasis`, columns :class:`Aug` (unit triangular, ±1 entries)."""
    T = np.zeros((N_AUG, N_AUG))
    L, Z = LedgerBasis, Aug
    T[L.x_s, Z.x_s] = T[L.v_s, Z.v_s] = 1.0
    T[L.stroke, Z.x_u], T[L.stroke, Z.x_s] = 1.0, -1.0
    T[L.stroke_rate, Z.v_u], T[L.stroke_rate, Z.v_s] = 1.0, -1.0
    T[L.tire_deflection, Z.x_g], T[L.tire_deflection, Z.x_u] = 1.0, -1.0
    T[L.tire_deflection_rate, Z.slope], T[L.tire_deflection_rate, Z.v_u] = 1.0, -1.0
    return T


@numba.njit(cache=True, inline="always")
def _row_dot(M, r, xs, vs, xu, vu, xg, sl):
    """Row ``r`` of ``M`` (columns: :class:`Aug` slots) times the augmented state, summed in slot order."""
    return (
        M[r, Aug.x_s] * xs
        + M[r, Aug.v_s] * vs
        + M[r, Aug.x_u] * xu
        + M[r, Aug.v_u] * vu
        + M[r, Aug.x_g] * xg
        + M[r, Aug.slope] * sl
    )


@numba.njit(cache=True, inline="always")
def _write_sample(X, Y, Yc, k, z0, z1, z2, z3, z4, z5):
    """Sample ``k``: the state into row ``k`` of ``X`` (:class:`Aug` slots x_s … v_u), the outputs into ``Y``."""
    X[k, Aug.x_s] = z0
    X[k, Aug.v_s] = z1
    X[k, Aug.x_u] = z2
    X[k, Aug.v_u] = z3
    for r in range(Yc.shape[0]):
        Y[k, r] = _row_dot(Yc, r, z0, z1, z2, z3, z4, z5)


@numba.njit(cache=True, boundscheck=False)
def lti_foh(Phi, Yc, x0, g, h, X, Y, S, peaks=None):
    """Run the discretised quarter car (4 states) over the road samples ``g``.

    Phi (4, 6), Yc (ny, 6), x0 (4,), g (N,), h [s]; writes X (N, 4),
    Y (N, ny) and S (6, 6, upper triangle); columns of Phi and Yc in :class:`Aug`
    order, S in :class:`LedgerBasis` order (``S = Σ_k w_k w_kᵀ`` over the N − 1
    intervals, ``w = T z``, :func:`ledger_basis`). The augmented state is held in
    scalars (z0 … z5: the :class:`Aug` slots x_s … slope; w0 … w5 the
    :class:`LedgerBasis` slots) so that it stays in registers; the products are
    written out (s_ij accumulates S[i, j]). With ``peaks`` (len(:class:`Peak`),), it also records
    the largest |stroke|, |tire deflection|, |tire deflection rate| and |road slope| over the N − 1
    intervals (for the plausibility checks, the ledger's energy scale and its flat-road case,
    without a second pass over the arrays).
    """
    N = g.shape[0]
    z0, z1, z2, z3 = x0[Aug.x_s], x0[Aug.v_s], x0[Aug.x_u], x0[Aug.v_u]
    p = Phi
    s00 = s01 = s02 = s03 = s04 = s05 = 0.0
    s11 = s12 = s13 = s14 = s15 = 0.0
    s22 = s23 = s24 = s25 = 0.0
    s33 = s34 = s35 = 0.0
    s44 = s45 = s55 = 0.0
    pk_stroke = pk_tire = pk_rate = pk_slope = 0.0
    inv_h = 1.0 / h
    for k in range(N - 1):
        z5 = (g[k + 1] - g[k]) * inv_h
        z4 = g[k]
        _write_sample(X, Y, Yc, k, z0, z1, z2, z3, z4, z5)
        w2 = z2 - z0  # LedgerBasis: stroke
        w3 = z3 - z1  # stroke rate
        w4 = z4 - z2  # tire deflection
        w5 = z5 - z3  # tire deflection rate
        pk_stroke = max(pk_stroke, abs(w2))  # peaks: branch-free, off the state's critical path
        pk_tire = max(pk_tire, abs(w4))
        pk_rate = max(pk_rate, abs(w5))
        pk_slope = max(pk_slope, abs(z5))
        s00 += z0 * z0
        s01 += z0 * z1
        s02 += z0 * w2
        s03 += z0 * w3
        s04 += z0 * w4
        s05 += z0 * w5
        s11 += z1 * z1
        s12 += z1 * w2
        s13 += z1 * w3
        s14 += z1 * w4
        s15 += z1 * w5
        s22 += w2 * w2
        s23 += w2 * w3
        s24 += w2 * w4
        s25 += w2 * w5
        s33 += w3 * w3
        s34 += w3 * w4
        s35 += w3 * w5
        s44 += w4 * w4
        s45 += w4 * w5
        s55 += w5 * w5
        n0 = _row_dot(p, Aug.x_s, z0, z1, z2, z3, z4, z5)
        n1 = _row_dot(p, Aug.v_s, z0, z1, z2, z3, z4, z5)
        n2 = _row_dot(p, Aug.x_u, z0, z1, z2, z3, z4, z5)
        n3 = _row_dot(p, Aug.v_u, z0, z1, z2, z3, z4, z5)
        z0, z1, z2, z3 = n0, n1, n2, n3
    if N > 0:  # the last sample: the slope of the interval before it (0 for a single sample)
        k = N - 1
        z5 = (g[k] - g[k - 1]) * inv_h if N > 1 else 0.0
        z4 = g[k]
        _write_sample(X, Y, Yc, k, z0, z1, z2, z3, z4, z5)
    if peaks is not None:
        peaks[Peak.stroke] = pk_stroke
        peaks[Peak.tire_deflection] = pk_tire
        peaks[Peak.tire_deflection_rate] = pk_rate
        peaks[Peak.slope] = pk_slope
    vals = (s00, s01, s02, s03, s04, s05, s11, s12, s13, s14, s15, s22, s23, s24, s25, s33, s34, s35, s44, s45, s55)
    m = 0
    for i in range(N_AUG):
        for j in range(i, N_AUG):
            S[i, j] = vals[m]
            m += 1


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
