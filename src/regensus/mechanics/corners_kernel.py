"""The compiled engine of a body on corners with real dampers and laws at every corner (numba, cached; theory §9.7).

The one event-aware integrator of the mechanics: every nonlinear run with the direct transmission, the quarter car
(:func:`~regensus.mechanics.nonlinear.simulate_nonlinear_samples`, the one-corner vehicle) and the half and full car
(:func:`~regensus.mechanics.vehicle_nonlinear.simulate_vehicle_nonlinear`). A Dormand–Prince 5(4) with a PI step
controller (the rectifier's and the lossy screw's kernels in :mod:`~regensus.mechanics.nonlinear_kernel` share it),
over the state ``y = [q (n), q̇ (n), per corner the ledger's running integrals]``
(:data:`N_LEDGER` slots per corner, ``L_*``): the road under every corner piecewise linear between its samples
(``g`` (N, n_c)), steps that end on every sample, and the stop contacts of every corner located by the cubic
Hermite of the damper stroke and bisection (the earliest crossing among the corners; the step is retaken to end
just past it). The element forces are :func:`~regensus.mechanics.nonlinear_kernel.element_forces_x` (the one
force law) at the damper, ``r s`` and ``r ṡ`` (``r`` the corner's motion ratio), taken to the wheel as
``scale · r · F_d``; a law is :func:`~regensus.mechanics.nonlinear_kernel.law_damping` on the damper-side
velocities ``r ż_b``, ``r ż_u`` of the body point above the corner and of the wheel; the accelerations are
:func:`~regensus.mechanics.corners.generalised_accelerations`.

On one corner the RMS divisor is ``2 n + 5 n_c`` = :data:`~regensus.mechanics.nonlinear_kernel.ERR_DIM` and the
body-work slot is left out of the error norm (it is the body's kinetic energy there), so that the rectifier's and
the screw's kernels take the same steps in their lossless limits.

Speed (theory §9.7): the six stages are one loop over the tableau, so the right-hand side is inlined once; one
corner (``n = 2``) runs on scalars (no scratch round trips); the mass matrix's diagonal (no inerter) and the
anti-roll bars' absence are detected once per run; the second stage's ledger rates (weight 0) are not formed.
No fast-math: the results are the same on every CPU.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from regensus.jit import announce_compiles
from regensus.mechanics.corners import accelerations_into
from regensus.mechanics.nonlinear_kernel import (
    C_E,
    C_T,
    DP5_TABLEAU,
    ETA_BACK,
    ETA_FWD,
    K_S,
    K_STOP,
    K_T,
    LAW,
    LAW_ADD,
    LAW_C_MAX,
    LAW_C_MIN,
    LAW_G1,
    LAW_G2,
    LAW_NONE,
    NOT_FINITE,
    OK,
    S_MAX,
    TOO_MANY_STEPS,
    B,
    element_forces_x,
    hermite,
    hermite_crossing,
    law_damping,
)

announce_compiles()

# Dormand–Prince 5(4), the quarter car's tableau (nonlinear_kernel.DP5_TABLEAU)
(_A21, _A31, _A32, _A41, _A42, _A43, _A51, _A52, _A53, _A54, _A61, _A62, _A63, _A64, _A65) = DP5_TABLEAU[:15]
_B1, _B3, _B4, _B5, _B6 = DP5_TABLEAU[15:20]
_E1, _E3, _E4, _E5, _E6, _E7 = DP5_TABLEAU[20:]
_crossing = hermite_crossing
#: the stages' weights by row (stage 2 … 6) and the nodes (stage 7: the 5th-order end point, FSAL)
_STAGE_A = np.zeros((6, 6))
_STAGE_A[1, :1] = (_A21,)
_STAGE_A[2, :2] = (_A31, _A32)
_STAGE_A[3, :3] = (_A41, _A42, _A43)
_STAGE_A[4, :4] = (_A51, _A52, _A53, _A54)
_STAGE_A[5, :5] = (_A61, _A62, _A63, _A64, _A65)
_STAGE_C = np.array([0.0, 0.2, 0.3, 0.8, 8 / 9, 1.0, 1.0])

# per-corner ledger slots (after q, q̇): passive, EM, friction, tire damping, road work, stops' damping [J], and
# the work the corner's suspension does on the body (the body point's power of its force, inerter included, and
# the wheel's of its anti-roll share) [J]: road = Δ(corner's stored) + dissipated + body work, per corner
# and the lossy ball screw's dissipation (e − 1) F_g ṡ [J] (theory §10.1; 0 without it)
L_PASSIVE, L_MOTOR, L_FRICTION, L_TIRE, L_ROAD, L_STOP, L_BODY, L_SCREW = range(8)
N_LEDGER = 8
#: ledger slots per corner counted in the error norm's RMS divisor (the quarter car's five)
ERR_LEDGER = 5


# rows of the per-corner scratch of corner_rhs (S_ROWS, n_c)
# (S_E: the lossy screw's force factor e of the corner's direction mode, 1/η_fwd or η_back, set by the integrator;
# 1 without a lossy screw)
S_S, S_V, S_FS, S_FT, S_C, S_P, S_M, S_F, S_SD, S_VB, S_E = range(11)
S_ROWS = 11


# the shared routines compiled into the integrator (inlined: a call passing arrays costs more than the arithmetic of
# a small car; the same source, not a copy)
_accelerations = numba.njit(inline="always")(accelerations_into.py_func)
_element_forces = numba.njit(inline="always")(element_forces_x.py_func)
_law_damping = numba.njit(inline="always")(law_damping.py_func)


@numba.njit(cache=True, _nrt=False, inline="always")  # type: ignore[call-overload]
def corner_rhs(tau, y, g0, slope, model, flags, dy, scr, qdd, work, ledger):
    """``ẏ`` at ``tau`` [s] into the interval whose roads are ``g0 + slope·tau`` (n_c,) [m].

    ``model`` = ``(coefs, ratio, scale, inertance, mass_inv, G, P, arb, n_body)``: ``coefs`` (n_c, n_coef) each
    corner's quarter-car coefficients at the damper; ``ratio``, ``scale``, ``inertance`` (n_c,) the motion ratio,
    the corners lumped, the inerter at the wheel ``scale r² b``; ``mass_inv`` (n, n); ``G``, ``P`` (n_c, n) the
    stroke and body-point maps; ``arb`` (n_c, n_c) the anti-roll stiffness; ``n_body``. Writes ``qdd`` (n,) and
    ``scr`` (:data:`S_ROWS`, n_c): wheel strokes and rates, suspension and tire forces at the wheel, the EM
    damping at the damper [N·s/m] (row ``S_C``), the element forces at the damper, the body point's velocity;
    ``work`` (n,) scratch; ``flags`` = ``(diagonal, with_arb, body_work)``: ``M`` diagonal (no inerter), anti-roll
    bars present, the body-work slot integrated; ``ledger``: whether the ledger's rates are wanted (the second
    stage's are not: its weights are 0). A law's EM damping is its law's; an ``add`` law reads the acceleration of
    the body point above its corner with every ``add`` corner's EM force at ``c_min`` (no algebraic loop).
    """
    coefs, ratio, scale, inertance, mass_inv, G, P, arb, n_body = model
    n = qdd.size
    nc = scr.shape[1]
    diagonal, with_arb, body_work, screw = flags
    if nc == 1 and n == 2:  # the quarter car: the same operations on scalars (no scratch round trips)
        coef = coefs[0]
        r = ratio[0]
        sc = scale[0]
        e = scr[S_E, 0] if screw else 1.0
        s = G[0, 0] * y[0] + y[1]
        v = G[0, 0] * y[2] + y[3]
        vb = P[0, 0] * y[2]
        c, is_add = _em_damping(coef, r * vb, r * y[3])
        fs, p, m, f, sd = _suspension(coef, r, sc, s, v, c, e)
        tire_rate = slope[0] - y[3]
        ft = sc * (coef[K_T] * (g0[0] + slope[0] * tau - y[1]) + coef[C_T] * tire_rate)
        w0 = -(G[0, 0] * fs)
        w1 = ft - G[0, 1] * fs
        a0 = mass_inv[0, 0] * w0 + mass_inv[0, 1] * w1
        if is_add:
            c = _law_damping(
                LAW_ADD,
                coef[LAW_G1],
                coef[LAW_G2],
                coef[LAW_C_MIN],
                coef[LAW_C_MAX],
                r * vb,
                r * y[3],
                r * (P[0, 0] * a0),
            )
            fs, p, m, f, sd = _suspension(coef, r, sc, s, v, c, e)
            w0 = -(G[0, 0] * fs)
            w1 = ft - G[0, 1] * fs
            a0 = mass_inv[0, 0] * w0 + mass_inv[0, 1] * w1
        a1 = mass_inv[1, 0] * w0 + mass_inv[1, 1] * w1
        scr[S_C, 0] = c
        dy[0] = y[2]
        dy[1] = y[3]
        dy[2] = a0
        dy[3] = a1
        if ledger:
            vd = r * v
            dy[4 + L_PASSIVE] = sc * (p * vd)
            dy[4 + L_MOTOR] = sc * (m * vd)
            dy[4 + L_FRICTION] = sc * (f * vd)
            dy[4 + L_TIRE] = sc * (coef[C_T] * tire_rate * tire_rate)
            dy[4 + L_ROAD] = ft * slope[0]
            dy[4 + L_STOP] = sc * (sd * vd)
            if body_work:
                arb_f = arb[0, 0] * s if with_arb else 0.0
                dy[4 + L_BODY] = vb * (fs + inertance[0] * (G[0, 0] * a0 + a1)) + y[3] * arb_f
            # the screw's loss (e − 1) F_g ṡ at the damper, F_g = b r s̈ + c_e r ṡ the generator side's force
            dy[4 + L_SCREW] = sc * ((e - 1.0) * (coef[B] * (r * (G[0, 0] * a0 + a1)) + m) * vd) if screw else 0.0
        qdd[0] = a0
        qdd[1] = a1
    else:
        _corners_rhs(tau, y, g0, slope, model, flags, dy, scr, qdd, work, ledger)


@numba.njit(cache=True, _nrt=False, inline="always")  # type: ignore[call-overload]
def _em_damping(coef, v_b, v_u):
    """A corner's EM damping [N·s/m] at the damper-side velocities ``v_b``, ``v_u`` of the body point and the wheel,
    and whether it is an ``add`` law's (then ``c_min`` here; its law reads the body's acceleration)."""
    code = int(coef[LAW])
    if code == LAW_NONE:
        return coef[C_E], False
    if code == LAW_ADD:
        return coef[LAW_C_MIN], True
    return _law_damping(code, coef[LAW_G1], coef[LAW_G2], coef[LAW_C_MIN], coef[LAW_C_MAX], v_b, v_u, 0.0), False


@numba.njit(cache=True, _nrt=False, inline="always")  # type: ignore[call-overload]
def _suspension(coef, r, sc, s, v, c, e):
    """A corner's suspension force along its wheel stroke ``s`` (rate ``v``) at the wheel, ``scale r (k_s r s +
    F_d)`` [N], and its elements at the damper: passive, motor (the generator's ``c ṡ``), friction [N] and the stops'
    damping force. ``e``: the lossy screw's force factor on the motor's force (1 without it; its inertance's share
    is in the mass matrix)."""
    p, m, f, st, sd = _element_forces(r * s, r * v, c, coef)
    spring = coef[K_S] * (r * s) + st
    return sc * r * (spring + (p + e * m + f)), p, m, f, sd


@numba.njit(cache=True, _nrt=False, inline="always")  # type: ignore[call-overload]
def _corners_rhs(tau, y, g0, slope, model, flags, dy, scr, qdd, work, ledger):
    """:func:`corner_rhs` on any number of corners (through the scratch rows and
    :func:`~regensus.mechanics.corners.accelerations_into`)."""
    coefs, ratio, scale, inertance, mass_inv, G, P, arb, n_body = model
    n = qdd.size
    nc = scr.shape[1]
    diagonal, with_arb, body_work, screw = flags
    any_add = False
    for i in range(nc):
        acc_s = 0.0
        acc_v = 0.0
        vb = 0.0
        for j in range(n_body):  # G and P: the body's columns and the corner's own wheel (s = z_u − z_b)
            acc_s += G[i, j] * y[j]
            acc_v += G[i, j] * y[n + j]
            vb += P[i, j] * y[n + j]
        acc_s += y[n_body + i]
        acc_v += y[n + n_body + i]
        scr[S_S, i] = acc_s
        scr[S_V, i] = acc_v
        scr[S_VB, i] = vb
        r = ratio[i]
        c, is_add = _em_damping(coefs[i], r * vb, r * y[n + n_body + i])
        any_add = any_add or is_add
        scr[S_C, i] = c
        fs, p, m, f, sd = _suspension(coefs[i], r, scale[i], acc_s, acc_v, c, scr[S_E, i] if screw else 1.0)
        scr[S_P, i] = p
        scr[S_M, i] = m
        scr[S_F, i] = f
        scr[S_SD, i] = sd
        scr[S_FS, i] = fs
        tire_rate = slope[i] - y[n + n_body + i]
        scr[S_FT, i] = scale[i] * (coefs[i, K_T] * (g0[i] + slope[i] * tau - y[n_body + i]) + coefs[i, C_T] * tire_rate)
    if any_add:
        _accelerations(mass_inv, diagonal, G, arb, with_arb, n_body, scr[S_S], scr[S_FS], scr[S_FT], work, qdd)
        for i in range(nc):
            if int(coefs[i, LAW]) != LAW_ADD:
                continue
            r = ratio[i]
            ab = 0.0
            for j in range(n_body):
                ab += P[i, j] * qdd[j]
            c = _law_damping(
                LAW_ADD,
                coefs[i, LAW_G1],
                coefs[i, LAW_G2],
                coefs[i, LAW_C_MIN],
                coefs[i, LAW_C_MAX],
                r * scr[S_VB, i],
                r * y[n + n_body + i],
                r * ab,
            )
            scr[S_C, i] = c
            fs, p, m, f, sd = _suspension(
                coefs[i], r, scale[i], scr[S_S, i], scr[S_V, i], c, scr[S_E, i] if screw else 1.0
            )
            scr[S_M, i] = m
            scr[S_FS, i] = fs
    _accelerations(mass_inv, diagonal, G, arb, with_arb, n_body, scr[S_S], scr[S_FS], scr[S_FT], work, qdd)
    for j in range(n):
        dy[j] = y[n + j]
        dy[n + j] = qdd[j]
    if ledger:
        _ledger_rates(
            y, slope, coefs, ratio, scale, inertance, G, arb, n_body, dy, scr, qdd, with_arb, body_work, screw
        )


@numba.njit(cache=True, _nrt=False, inline="always")  # type: ignore[call-overload]
def _ledger_rates(y, slope, coefs, ratio, scale, inertance, G, arb, n_body, dy, scr, qdd, with_arb, body_work, screw):
    """The ledger's rates of :func:`corner_rhs` into ``dy[2n:]`` (its scratch ``scr`` and ``qdd`` formed)."""
    n = qdd.size
    nc = scr.shape[1]
    base = 2 * n
    for i in range(nc):
        sc = scale[i]
        vd = ratio[i] * scr[S_V, i]
        tire_rate = slope[i] - y[n + n_body + i]
        k = base + N_LEDGER * i
        dy[k + L_PASSIVE] = sc * (scr[S_P, i] * vd)
        dy[k + L_MOTOR] = sc * (scr[S_M, i] * vd)
        dy[k + L_FRICTION] = sc * (scr[S_F, i] * vd)
        dy[k + L_TIRE] = sc * (coefs[i, C_T] * tire_rate * tire_rate)
        dy[k + L_ROAD] = scr[S_FT, i] * slope[i]
        dy[k + L_STOP] = sc * (scr[S_SD, i] * vd)
        sdd = 0.0
        if body_work or screw:
            for j in range(n_body):
                sdd += G[i, j] * qdd[j]
            sdd += qdd[n_body + i]
        # the screw's loss (e − 1) F_g ṡ at the damper (F_g = b r s̈ + m, the generator side's force)
        dy[k + L_SCREW] = (
            sc * ((scr[S_E, i] - 1.0) * (coefs[i, B] * (ratio[i] * sdd) + scr[S_M, i]) * vd) if screw else 0.0
        )
        if body_work:
            arb_f = 0.0
            if with_arb:
                for j in range(nc):
                    arb_f += arb[i, j] * scr[S_S, j]
            dy[k + L_BODY] = scr[S_VB, i] * (scr[S_FS, i] + inertance[i] * sdd) + y[n + n_body + i] * arb_f


@numba.njit(cache=True, _nrt=False, inline="always")  # type: ignore[call-overload]
def _strokes(y, G, ratio, n, s_out, v_out):
    """Damper strokes ``r G q`` and rates ``r G q̇`` (n_c,) of the state ``y``."""
    for i in range(s_out.size):
        acc_s = 0.0
        acc_v = 0.0
        for j in range(n):
            acc_s += G[i, j] * y[j]
            acc_v += G[i, j] * y[n + j]
        s_out[i] = ratio[i] * acc_s
        v_out[i] = ratio[i] * acc_v


#: rows of the scratch buffers of :func:`integrate_corners`: ``buf_y`` (BUF_Y, n_y), ``buf_c`` (BUF_C, n_c),
#: ``buf_n`` (3 + n, n: work, q̈, a column, the mode's mass inverse), and the right-hand side's ``scr`` (S_ROWS, n_c)
BUF_Y, BUF_C = 10, 10


@numba.njit(cache=True, _nrt=False, inline="always")  # type: ignore[call-overload]
def _lossy(coef):
    """Whether a corner's ball screw is lossy (an efficiency below 1: a direction mode of the integration)."""
    return coef[ETA_FWD] != 1.0 or coef[ETA_BACK] != 1.0


@numba.njit(cache=True, _nrt=False, inline="always")  # type: ignore[call-overload]
def _screw_mass(mass_inv, inertance, G, scr, minv, inert, u):
    """The mass inverse and the wheel inertances of the corners' screw modes (theory §10.1): each corner's inerter
    ``scale r² b`` reaches the stroke as ``e scale r² b`` (``e = scr[S_E]``), ``M_e = M + Σ (e − 1) b_w GᵢᵀGᵢ``,
    its inverse by one Sherman–Morrison update per lossy corner from ``mass_inv`` (no drift over the switches)."""
    n = minv.shape[0]
    for a in range(n):
        for b in range(n):
            minv[a, b] = mass_inv[a, b]
    for i in range(inert.size):
        e = scr[S_E, i]
        inert[i] = e * inertance[i]
        delta = (e - 1.0) * inertance[i]
        if delta == 0.0:
            continue
        den = 1.0
        for a in range(n):
            acc = 0.0
            for b in range(n):
                acc += minv[a, b] * G[i, b]
            u[a] = acc
        for a in range(n):
            den += delta * G[i, a] * u[a]
        for a in range(n):
            for b in range(n):
                minv[a, b] -= delta * u[a] * u[b] / den


@numba.njit(cache=True, _nrt=False, inline="always")  # type: ignore[call-overload]
def _screw_rates(G, ratio, n, i, y, k):
    """Corner ``i``'s damper rate ``r ṡ`` of the state ``y`` and its acceleration ``r s̈`` of the rates ``k``."""
    v = 0.0
    a = 0.0
    for j in range(n):
        v += G[i, j] * y[n + j]
        a += G[i, j] * k[n + j]
    return ratio[i] * v, ratio[i] * a


@numba.njit(cache=True, _nrt=False, inline="always")  # type: ignore[call-overload]
def _screw_power_sign(coef, v, a):
    """The generator side's power ``q = (b s̈ + c_e ṡ) ṡ`` at the damper [W/scale] (its sign is the direction mode,
    the same in either mode)."""
    return (coef[B] * a + coef[C_E] * v) * v


@numba.njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def _screw_crossing(fwd, v0, v1, d0, d1, hh, b, c_e):
    """θ in (0, 1] where the generator side's power ``q = (b s̈ + c_e ṡ) ṡ`` first takes the sign of the other
    mode within a step (bisection on the cubic Hermite of ``ṡ``, its derivative for ``s̈``)."""
    lo, hi = 0.0, 1.0
    for _ in range(60):
        th = 0.5 * (lo + hi)
        v, dv = hermite(th, v0, v1, d0, d1)
        q = (b * dv / hh + c_e * v) * v
        if (q < 0.0) if fwd else (q > 0.0):
            hi = th
        else:
            lo = th
    return hi


def buffers(n: int, n_c: int, n_y: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The scratch of :func:`integrate_corners`, allocated by the caller (the kernel runs without numba's
    reference counting: its atomic increments on every array passed through the right-hand side cost more than
    a small car's arithmetic)."""
    return np.empty((BUF_Y, n_y)), np.empty((BUF_C, n_c)), np.empty((3 + n, n)), np.empty((S_ROWS, n_c))


@numba.njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def integrate_corners(model, g, hs, y0, rtol, atol, n_int, max_steps, Y, acc, stats, buf_y, buf_c, buf_n, scr):
    """Integrate the body on its corners over the samples of piecewise-linear roads (theory §9.7).

    ``model`` = ``(coefs, ratio, scale, inertance, mass_inv, G, P, arb, n_body)`` (:func:`corner_rhs`,
    :func:`kernel_model`); ``g`` (N, n_c)
    roads [m] at the samples, spaced ``hs`` [s]; ``y0`` (2n + 7 n_c,) initial state; error control
    ``|err_i| <= atol_i + rtol |y_i|`` (RMS norm, divisor ``2n + 5 n_c``) over the first ``n_int`` slots, the ones
    integrated (the others keep ``y0``'s values).
    Writes ``Y`` (N, 2n + 8 n_c) states and ledger integrals at the samples, ``acc`` (N, n + 2 n_c) the
    generalised accelerations, each corner's EM damping at the damper [N·s/m] and its screw's force factor ``e``
    there (with the slopes of the segment that starts at the sample; the last repeats), ``stats`` = [accepted,
    rejected, stop events, rhs evaluations, screw direction switches]; ``buf_y``, ``buf_c``, ``buf_n``, ``scr`` its
    scratch (:func:`buffers`). Returns :data:`~regensus.mechanics.nonlinear_kernel.OK`, ``TOO_MANY_STEPS`` or
    ``NOT_FINITE``.

    A lossy ball screw (theory §10.1) at a corner is a direction mode of the integration: forward while the stroke
    drives the generator side (``q = (b s̈ + c_e ṡ) ṡ > 0``, ``e = 1/η_fwd``), back while its flywheel drives the
    stroke (``e = η_back``), held over a step; the stroke sees ``e`` times the generator side's force (its inerter
    in the mass matrix, :func:`_screw_mass`). Its switches are events located like the stop contacts (the cubic
    Hermite of ``ṡ``, bisection, the step retaken to end just past); the mode after a switch is the sign of ``q``
    there; a switch found at a step's start changes the mode and the step is retaken.
    """
    coefs, ratio, scale, inertance, mass_inv, G, P, arb, n_body = model
    N = g.shape[0]
    nc = g.shape[1]
    n = mass_inv.shape[0]
    ny = y0.size
    k1, k3, k4, k5, k6, k7 = buf_y[0], buf_y[2], buf_y[3], buf_y[4], buf_y[5], buf_y[6]
    yt, yn, y = buf_y[7], buf_y[8], buf_y[9]
    for i in range(ny):
        y[i] = y0[i]
    g0, slope, s0, v0, s1, v1, s_max = buf_c[0], buf_c[1], buf_c[2], buf_c[3], buf_c[4], buf_c[5], buf_c[6]
    work, qdd, u_col = buf_n[0], buf_n[1], buf_n[2]
    minv = buf_n[3:]
    inert, mode, flip = buf_c[7], buf_c[8], buf_c[9]
    screw = False
    for i in range(nc):
        scr[S_E, i] = 1.0
        flip[i] = 0.0
        mode[i] = 0.0  # 0: no lossy screw, +1 forward, −1 back
        if _lossy(coefs[i]):
            screw = True
            mode[i] = 1.0
            scr[S_E, i] = 1.0 / coefs[i, ETA_FWD]
    # the model with the screw modes' mass inverse and wheel inertances (the given ones without a lossy screw)
    _screw_mass(mass_inv, inertance, G, scr, minv, inert, u_col)
    model_e = (coefs, ratio, scale, inert, minv, G, P, arb, n_body)
    any_stops = False
    for i in range(nc):
        s_max[i] = coefs[i, S_MAX]
        if math.isfinite(s_max[i]):
            any_stops = True
    err_dim = 2 * n + 5 * nc
    diagonal = True
    for i in range(n):
        for j in range(n):
            if i != j and mass_inv[i, j] != 0.0:
                diagonal = False
    with_arb = False
    for i in range(nc):
        for j in range(nc):
            if arb[i, j] != 0.0:
                with_arb = True
    flags = (diagonal, with_arb, n_int > 2 * n + N_LEDGER * (nc - 1) + L_BODY, screw)
    # the stages need the coordinates and rates only (the right-hand side reads no ledger slot): the ledger's
    # integrals are formed at the step's end and in its error estimate alone
    n2 = 2 * n
    h_prop = hs
    h_resume = hs
    err_old = 1e-4
    accepted = 0
    rejected = 0
    events = 0
    evals = 0
    switches = 0
    if screw:  # the initial modes: the sign of q at the start (forward at q = 0)
        for i in range(nc):
            g0[i] = g[0, i]
            slope[i] = (g[1, i] - g0[i]) / hs
        corner_rhs(0.0, y, g0, slope, model_e, flags, k1, scr, qdd, work, False)
        evals += 1
        changed = False
        for i in range(nc):
            if mode[i] != 0.0:
                vd, ad = _screw_rates(G, ratio, n, i, y, k1)
                if _screw_power_sign(coefs[i], vd, ad) < 0.0:
                    mode[i] = -1.0
                    scr[S_E, i] = coefs[i, ETA_BACK]
                    changed = True
        if changed:
            _screw_mass(mass_inv, inertance, G, scr, minv, inert, u_col)
    for k in range(N - 1):
        for i in range(nc):
            g0[i] = g[k, i]
            slope[i] = (g[k + 1, i] - g0[i]) / hs
        corner_rhs(0.0, y, g0, slope, model_e, flags, k1, scr, qdd, work, True)
        evals += 1
        for i in range(ny):
            Y[k, i] = y[i]
        for j in range(n):
            acc[k, j] = qdd[j]
        for i in range(nc):
            acc[k, n + i] = scr[S_C, i]
            acc[k, n + nc + i] = scr[S_E, i]
        tau = 0.0
        event_step = False
        flipped = False
        while tau < hs:
            rest = hs - tau
            hh = h_prop if h_prop < rest else rest
            truncated = hh < h_prop
            if hh >= rest * (1.0 - 1e-12):
                hh = rest
            for st in range(1, 7):  # stages 2 … 6 (the coordinates and rates only), then the 5th-order end
                if st < 6:
                    target = yt
                    for i in range(n2):
                        acc_k = 0.0
                        for j in range(st):
                            acc_k += _STAGE_A[st, j] * buf_y[j, i]
                        yt[i] = y[i] + hh * acc_k
                else:  # stage 2's weight is 0 (its ledger rates are not formed)
                    target = yn
                    for i in range(n_int):
                        yn[i] = y[i] + hh * (_B1 * k1[i] + _B3 * k3[i] + _B4 * k4[i] + _B5 * k5[i] + _B6 * k6[i])
                corner_rhs(
                    tau + _STAGE_C[st] * hh, target, g0, slope, model_e, flags, buf_y[st], scr, qdd, work, st > 1
                )
            evals += 6
            acc_sq = 0.0
            for i in range(n_int):
                e = hh * (_E1 * k1[i] + _E3 * k3[i] + _E4 * k4[i] + _E5 * k5[i] + _E6 * k6[i] + _E7 * k7[i])
                sc = atol[i] + rtol * max(abs(y[i]), abs(yn[i]))
                acc_sq += (e / sc) ** 2
            err = math.sqrt(acc_sq / err_dim)
            if not math.isfinite(err):
                if hh < 1e-14 * hs:
                    stats[0], stats[1], stats[2], stats[3], stats[4] = accepted, rejected, events, evals, switches
                    return NOT_FINITE
                h_prop = 0.1 * hh
                rejected += 1
                continue
            if err <= 1.0:
                n_switch = 0
                if screw:  # which corners' power q took the other mode's sign by the step's end
                    for i in range(nc):
                        flip[i] = 0.0
                        if mode[i] != 0.0:
                            vd, ad = _screw_rates(G, ratio, n, i, yn, k7)
                            q1 = _screw_power_sign(coefs[i], vd, ad)
                            if (q1 < 0.0) if mode[i] > 0.0 else (q1 > 0.0):
                                flip[i] = 1.0
                                n_switch += 1
                if (any_stops or n_switch > 0) and not event_step:
                    th_min = 2.0
                    mode_event = False
                    if any_stops:
                        _strokes(y, G, ratio, n, s0, v0)
                        _strokes(yn, G, ratio, n, s1, v1)
                        for i in range(nc):
                            if not math.isfinite(s_max[i]):
                                continue
                            in0 = abs(s0[i]) > s_max[i]
                            in1 = abs(s1[i]) > s_max[i]
                            if in0 != in1:
                                target = math.copysign(s_max[i], s0[i] if in0 else s1[i])
                                th = _crossing(s0[i], s1[i], hh * v0[i], hh * v1[i], target)
                                if th * hh > 1e-9 * hs and th < 1.0 - 1e-9 and th < th_min:
                                    th_min = th
                    at_start = False
                    for i in range(nc if n_switch > 0 else 0):
                        if flip[i] == 0.0:
                            continue
                        va, aa = _screw_rates(G, ratio, n, i, y, k1)
                        vb_, ab_ = _screw_rates(G, ratio, n, i, yn, k7)
                        th = _screw_crossing(mode[i] > 0.0, va, vb_, hh * aa, hh * ab_, hh, coefs[i, B], coefs[i, C_E])
                        if th * hh <= 1e-9 * hs:
                            if not flipped:  # the switch is at the step's start: change the mode there, retake
                                mode[i] = -mode[i]
                                scr[S_E, i] = 1.0 / coefs[i, ETA_FWD] if mode[i] > 0.0 else coefs[i, ETA_BACK]
                                switches += 1
                                at_start = True
                        elif th < 1.0 - 1e-9 and th < th_min:
                            th_min = th
                            mode_event = True
                    if at_start:
                        flipped = True
                        _screw_mass(mass_inv, inertance, G, scr, minv, inert, u_col)
                        corner_rhs(tau, y, g0, slope, model_e, flags, k1, scr, qdd, work, True)
                        evals += 1
                        continue
                    if th_min < 1.0:
                        # retake the step to end just past the earliest event (a kink or a switch stays at its end)
                        h_resume = h_prop
                        h_prop = th_min * hh * (1.0 + 1e-9)
                        event_step = True
                        if not mode_event:
                            events += 1
                        continue
                accepted += 1
                tau += hh
                for i in range(n_int):
                    y[i] = yn[i]
                    k1[i] = k7[i]
                flipped = False
                if n_switch > 0:  # the modes of the new state: the sign of q there
                    for i in range(nc):
                        if flip[i] != 0.0:
                            mode[i] = -mode[i]
                            scr[S_E, i] = 1.0 / coefs[i, ETA_FWD] if mode[i] > 0.0 else coefs[i, ETA_BACK]
                            switches += 1
                    _screw_mass(mass_inv, inertance, G, scr, minv, inert, u_col)
                    corner_rhs(tau, y, g0, slope, model_e, flags, k1, scr, qdd, work, True)
                    evals += 1
                fac = 10.0 if err == 0.0 else 0.9 * err**-0.17 * err_old**0.04
                fac = min(10.0, max(0.2, fac))
                err_old = max(err, 1e-4)
                if event_step:
                    h_prop = h_resume
                elif not (truncated and fac >= 1.0):
                    h_prop = min(hh * fac, hs)
                event_step = False
            else:
                rejected += 1
                fac = max(0.2, 0.9 * err**-0.2)
                h_prop = hh * fac
                event_step = False
            if accepted + rejected > max_steps:
                stats[0], stats[1], stats[2], stats[3], stats[4] = accepted, rejected, events, evals, switches
                return TOO_MANY_STEPS
    for i in range(nc):
        g0[i] = g[N - 2, i]
        slope[i] = (g[N - 1, i] - g0[i]) / hs
    corner_rhs(hs, y, g0, slope, model_e, flags, k1, scr, qdd, work, True)
    for i in range(ny):
        Y[N - 1, i] = y[i]
    for j in range(n):
        acc[N - 1, j] = qdd[j]
    for i in range(nc):
        acc[N - 1, n + i] = scr[S_C, i]
        acc[N - 1, n + nc + i] = scr[S_E, i]
    stats[0], stats[1], stats[2], stats[3], stats[4] = accepted, rejected, events, evals, switches
    return OK


# rows of corner_signals' output (N_SIGNALS, N, n_c)
SIG_S, SIG_V, SIG_D, SIG_TIRE, SIG_BODY, SIG_PASSIVE, SIG_MOTOR, SIG_FRICTION, SIG_STOP, SIG_STOP_ENERGY = range(10)
N_SIGNALS = 10


# rows of corner_signals' peaks (N_PEAKS, n_c)
PK_S, PK_TIRE, PK_D2, PK_STOP_ENERGY, PK_V_MIN, PK_V_MAX = range(6)
N_PEAKS = 6


@numba.njit(cache=True, _nrt=False)  # type: ignore[call-overload]
def corner_signals(model, Y, acc, g, hs, out, peaks):
    """Per-corner signals at the samples into ``out`` (:data:`N_SIGNALS`, N, n_c): wheel stroke ``s`` [m] and rate
    [m/s], tire deflection ``x_g − z_u`` [m] and load [N] (with the slope of the segment that starts at the sample;
    the last repeats), the body point's acceleration [m/s²], the element forces at the wheel ``scale r F_d``
    (passive, motor at the run's EM damping ``acc[:, n + i]``, friction, stop) [N] and the stop springs' energy
    ``½ scale k_stop (|r s| − s_max)₊²`` [J] (theory §9.7); ``peaks`` (:data:`N_PEAKS`, n_c) per corner: max |s|,
    max |tire load|, max d², max stop energy, min and max of the damper's rate ``r ṡ``. Returns whether every
    state, acceleration and signal is finite."""
    coefs, ratio, scale, inertance, mass_inv, G, P, arb, n_body = model
    N = g.shape[0]
    nc = g.shape[1]
    n = mass_inv.shape[0]
    finite = True
    for i in range(nc):
        peaks[PK_S, i] = 0.0
        peaks[PK_TIRE, i] = 0.0
        peaks[PK_D2, i] = 0.0
        peaks[PK_STOP_ENERGY, i] = 0.0
        peaks[PK_V_MIN, i] = math.inf
        peaks[PK_V_MAX, i] = -math.inf
    for j in range(2 * n, Y.shape[1]):  # the ledger's integrals accumulate: a NaN or inf stays to the end
        if not math.isfinite(Y[N - 1, j]):
            finite = False
    for k in range(N):
        for j in range(2 * n):
            if not math.isfinite(Y[k, j]):
                finite = False
        for j in range(acc.shape[1]):
            if not math.isfinite(acc[k, j]):
                finite = False
        kk = k if k < N - 1 else N - 2
        for i in range(nc):
            acc_s = 0.0
            acc_v = 0.0
            ab = 0.0
            for j in range(n_body):
                acc_s += G[i, j] * Y[k, j]
                acc_v += G[i, j] * Y[k, n + j]
                ab += P[i, j] * acc[k, j]
            acc_s += Y[k, n_body + i]
            acc_v += Y[k, n + n_body + i]
            r = ratio[i]
            sc = scale[i]
            slope = (g[kk + 1, i] - g[kk, i]) / hs
            d = g[k, i] - Y[k, n_body + i]
            out[SIG_S, k, i] = acc_s
            out[SIG_V, k, i] = acc_v
            out[SIG_D, k, i] = d
            out[SIG_TIRE, k, i] = sc * (coefs[i, K_T] * d + coefs[i, C_T] * (slope - Y[k, n + n_body + i]))
            out[SIG_BODY, k, i] = ab
            p, m, f, st, _sd = _element_forces(r * acc_s, r * acc_v, acc[k, n + i], coefs[i])
            out[SIG_PASSIVE, k, i] = sc * r * p
            out[SIG_MOTOR, k, i] = sc * r * m
            out[SIG_FRICTION, k, i] = sc * r * f
            out[SIG_STOP, k, i] = sc * r * st
            over = abs(r * acc_s) - coefs[i, S_MAX]
            e_stop = 0.5 * sc * coefs[i, K_STOP] * over * over if over > 0.0 else 0.0
            out[SIG_STOP_ENERGY, k, i] = e_stop
            tire = out[SIG_TIRE, k, i]
            total = acc_s + acc_v + d + tire + ab + p + m + f + st + e_stop
            if not math.isfinite(total):  # NaN and inf propagate into the sum
                finite = False
            peaks[PK_S, i] = max(peaks[PK_S, i], abs(acc_s))
            peaks[PK_TIRE, i] = max(peaks[PK_TIRE, i], abs(tire))
            peaks[PK_D2, i] = max(peaks[PK_D2, i], d * d)
            peaks[PK_STOP_ENERGY, i] = max(peaks[PK_STOP_ENERGY, i], e_stop)
            peaks[PK_V_MIN, i] = min(peaks[PK_V_MIN, i], r * acc_v)
            peaks[PK_V_MAX, i] = max(peaks[PK_V_MAX, i], r * acc_v)
    return finite


def kernel_model(layout, coefs: np.ndarray) -> tuple:
    """The ``model`` tuple of :func:`integrate_corners` and :func:`corner_signals` of a
    :class:`~regensus.mechanics.corners.CornerLayout` and its corners' packed coefficients ``coefs`` (n_c, n_coef)."""
    return (
        np.ascontiguousarray(coefs, dtype=float),
        np.ascontiguousarray(layout.ratio, dtype=float),
        np.ascontiguousarray(layout.scale, dtype=float),
        np.ascontiguousarray(layout.wheel_inertance(), dtype=float),
        np.ascontiguousarray(layout.mass_inv, dtype=float),
        np.ascontiguousarray(layout.stroke_map, dtype=float),
        np.ascontiguousarray(layout.body_point_map, dtype=float),
        np.ascontiguousarray(layout.anti_roll, dtype=float),
        layout.n_body,
    )


def integrated_slots(n: int, n_c: int, extended: bool, screw: bool = False) -> int:
    """The slots :func:`integrate_corners` integrates: all on 2 and 4 corners; on one corner the quarter car's (its
    states, four ledger rows and the road work, the stops' damping only with a map or stop damping, ``extended``):
    there the body work is the body's kinetic energy, formed after the run, and the steps are the quarter car's;
    with a lossy screw on one corner all (its loss is the last slot)."""
    if n_c == 1 and not screw:
        return 2 * n + L_STOP + (1 if extended else 0)
    return 2 * n + N_LEDGER * n_c


def run(model: tuple, g: np.ndarray, hs: float, y0: np.ndarray, rtol: float, atol: np.ndarray, n_int: int, max_steps):
    """:func:`integrate_corners` with its outputs and scratch allocated: ``(status, Y, acc, stats)``, ``acc``
    (N, n + 2 n_c) and ``stats`` (5,) as there."""
    N, nc = g.shape
    n = model[4].shape[0]
    ny = y0.size
    Y = np.empty((N, ny))
    acc = np.empty((N, n + 2 * nc))
    stats = np.zeros(5, dtype=np.int64)
    status = integrate_corners(
        model,
        np.ascontiguousarray(g, dtype=float),
        hs,
        np.ascontiguousarray(y0, dtype=float),
        rtol,
        np.ascontiguousarray(atol, dtype=float),
        n_int,
        max_steps,
        Y,
        acc,
        stats,
        *buffers(n, nc, ny),
    )
    return status, Y, acc, stats
