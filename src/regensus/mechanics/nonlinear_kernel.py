"""Compiled kernels of the nonlinear quarter car (numba, cached on disk; theory §10.1–§10.2).

:func:`element_forces` is the one definition of the damper's nonlinear force law; :func:`damper_forces`
evaluates it over arrays. The direct transmission (the quarter car as the one-corner vehicle, any law) is
and the lossy ball screw (a direction mode per corner) are integrated by
:func:`regensus.mechanics.corners_kernel.integrate_corners`; this module keeps the rectifier's transmission
with its extra state, :func:`integrate_rectifier`, with the same controller: an
embedded Dormand–Prince 5(4) Runge–Kutta with a PI step controller, steps that end on every road sample (the
road is piecewise linear between samples), and the stop contact ``|s| = stroke_max`` located by a
cubic Hermite interpolant of the stroke and bisection, the step then retaken to end there (no step
straddles the kink of the stop force). The energy ledger's integrals are quadrature states of the same
integration, under the same error control.

Slots of the coefficient vector are the ``C_*`` constants; slots of the state are the ``Y_*`` constants.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from regensus.jit import announce_compiles

announce_compiles()  # "compiling … (first run only)" on an interactive stderr

# coefficient slots (float64 vector)
C_COMP, C_REB, V_BLOWOFF, C_BLOWOFF, C_E, F_C, V_EPS, C_FRIC, S_MAX, K_STOP = range(10)
M_S, M_U, B, K_S, K_T, C_T = range(10, 16)
# a semi-active law setting the EM damping (theory §10.8-§10.9): its code (LAW_NONE: the constant C_E), its
# gains (the second only for hybrid) and the bounds of c [N·s/m]
LAW, LAW_G1, LAW_G2, LAW_C_MIN, LAW_C_MAX = range(16, 21)
# the mechanical motion rectifier (theory §10.4): the generator-side inertance b_g [kg] (part of B, on the far
# side of the one-way clutches; B − B_GEN stays on the stroke)
B_GEN = 21
# the stops' damping c_stop [N·s/m] (a dashpot in stop contact only) and the passive damper's force–velocity
# map (theory §10.1): MAP_N its number of points (0: no map, the bilinear law); the map's data follow the
# fixed slots, from N_COEF: the n point velocities, then per segment (n − 1 each) its anchor velocity, anchor
# force and slope (regensus.parameters.damper_map.DamperMap.segments)
C_STOP, MAP_N = 22, 23
# the ball screw's efficiencies by the direction of the power (theory §10.1): while the stroke drives the
# generator side (its inertance B and the EM damping C_E) the stroke supplies F_g/η_fwd, while the generator
# side drives the stroke it receives F_g·η_back (below 1: a direction mode of corners_kernel.integrate_corners)
ETA_FWD, ETA_BACK = 24, 25
N_COEF = 26
# law codes (slot LAW); the names are those of regensus.mechanics.control_laws.LAWS
LAW_NONE, LAW_CONSTANT, LAW_SKYHOOK, LAW_GROUNDHOOK, LAW_HYBRID, LAW_ADD = -1, 0, 1, 2, 3, 4
LAW_CODES = {
    "constant": LAW_CONSTANT,
    "skyhook": LAW_SKYHOOK,
    "groundhook": LAW_GROUNDHOOK,
    "hybrid": LAW_HYBRID,
    "add": LAW_ADD,
}
#: stroke velocity [m/s] below which the ratio of a force law is not formed (control_laws.REST_STROKE_VELOCITY)
REST_STROKE_VELOCITY = 1e-9
# state slots: the quarter car, then the ledger's running integrals [J]
Y_XS, Y_VS, Y_XU, Y_VU, Y_PASSIVE, Y_MOTOR, Y_FRICTION, Y_TIRE, Y_ROAD, Y_STOP = range(10)
N_Y = 10
# the slots integrated without a map or stop damping (Y_STOP, the stops' dissipation, is then not integrated), and
# the error norm's RMS divisor always: without them the steps are those of the kernel before Y_STOP, bit for bit
ERR_DIM = 9
# the rectifier's extra slots: the generator's stroke-equivalent speed w [m/s], the EM dissipation while the
# generator coasts [J] (Y_MOTOR then holds the engaged part) and the clutch's engagement loss [J]
Y_W, Y_COAST, Y_ENGAGE = range(10, 13)
N_Y_RECT = 13
# the lossy screw's extra slot of the quarter car's state (nonlinear._one_corner): the screw's dissipation [J]
Y_SCREW = 10
N_Y_SCREW = 11
# status of the integrators (integrate_rectifier, corners_kernel.integrate_corners)
OK, TOO_MANY_STEPS, NOT_FINITE = 0, 1, 2

# Dormand–Prince 5(4) (Dormand & Prince 1980): nodes, stages, 5th-order weights, error weights (5th − 4th)
_A21 = 1 / 5
_A31, _A32 = 3 / 40, 9 / 40
_A41, _A42, _A43 = 44 / 45, -56 / 15, 32 / 9
_A51, _A52, _A53, _A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
_A61, _A62, _A63, _A64, _A65 = 9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656
_B1, _B3, _B4, _B5, _B6 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
_E1, _E3, _E4, _E5, _E6, _E7 = -71 / 57600, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40
#: the tableau above as one tuple, in that order (A21 … A65, B1, B3 … B6, E1, E3 … E7), for the other integrators
#: that share the controller (regensus.mechanics.corners_kernel)
DP5_TABLEAU = (
    (_A21, _A31, _A32, _A41, _A42, _A43, _A51, _A52, _A53, _A54, _A61, _A62, _A63, _A64, _A65)
    + (_B1, _B3, _B4, _B5, _B6)
    + (_E1, _E3, _E4, _E5, _E6, _E7)
)


@numba.njit(cache=True)
def element_forces(s, v, coef):
    """Forces of the damper's elements on the body [N] at stroke ``s`` [m] and stroke velocity ``v`` [m/s].

    Returns ``(passive, motor, friction, stop)``: the passive damper (bilinear, compression for
    ``v > 0``, with an optional blow-off knee; or its force–velocity map), the EM damping ``c_e v``, the
    mechanism friction ``F_c tanh(v/v_ε) + c_fric v`` and the stops ``k_stop (|s| − s_max)₊ sign(s)``, with
    ``c_stop v`` while in contact.
    """
    p, m, f, st, _sd = element_forces_x(s, v, coef[C_E], coef)
    return p, m, f, st


@numba.njit(cache=True)
def map_force(v, coef):
    """The passive damper's map force [N] at stroke velocity ``v`` [m/s]: the segment whose left point is the
    last at or below ``v`` (bisection; the end segments extended beyond the table), ``F_a + k (v − v_a)``."""
    n = int(coef[MAP_N])
    lo = 0
    hi = n - 2
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if v >= coef[N_COEF + mid]:
            lo = mid
        else:
            hi = mid - 1
    seg = N_COEF + n + lo
    m = n - 1
    return coef[seg + m] + coef[seg + 2 * m] * (v - coef[seg])


@numba.njit(cache=True)
def law_damping(code, g1, g2, c_min, c_max, v_s, v_u, a_s):
    """The damping ``c`` [N·s/m] a semi-active law asks for, in ``[c_min, c_max]`` (theory §10.8).

    The compiled twin of :meth:`regensus.mechanics.control_laws.DampingLaw.damping`, operation for operation
    (the results agree bit for bit, tested): ``code`` one of the ``LAW_*`` codes, ``g1``, ``g2`` its gains
    (skyhook, groundhook: ``g1``; hybrid: ``c_sky = g1``, ``c_gnd = g2``), body and wheel velocity
    ``v_s``, ``v_u`` [m/s], body acceleration ``a_s`` [m/s²].
    """
    sdot = v_u - v_s
    if code == LAW_CONSTANT:
        c = g1
    elif code == LAW_ADD:
        c = c_max if a_s * sdot < 0.0 else c_min
    else:
        c_sky = g1 if (code == LAW_SKYHOOK or code == LAW_HYBRID) else 0.0
        if code == LAW_GROUNDHOOK:
            c_gnd = g1
        elif code == LAW_HYBRID:
            c_gnd = g2
        else:
            c_gnd = 0.0
        wanted = -c_sky * v_s + c_gnd * v_u  # the force on the body the law wants [N]
        c = wanted / sdot if abs(sdot) > REST_STROKE_VELOCITY else c_min
    return min(max(c, c_min), c_max)


@numba.njit(cache=True)
def law_dampings(code, g1, g2, c_min, c_max, v_s, v_u, a_s, out):
    """:func:`law_damping` over arrays of equal length: ``out[i]`` [N·s/m]."""
    for i in range(v_s.size):
        out[i] = law_damping(code, g1, g2, c_min, c_max, v_s[i], v_u[i], a_s[i])


@numba.njit(cache=True)
def element_forces_c(s, v, c_e, coef):
    """:func:`element_forces` with the EM damping ``c_e`` [N·s/m] given (a semi-active law's), without the map
    and the stops' damping (the hot path of the models without them)."""
    a = abs(v)
    c1 = coef[C_COMP] if v > 0.0 else coef[C_REB]
    knee = coef[V_BLOWOFF]
    if a <= knee:
        passive = c1 * v
    else:
        passive = math.copysign(c1 * knee + coef[C_BLOWOFF] * (a - knee), v)
    motor = c_e * v
    friction = coef[F_C] * math.tanh(v / coef[V_EPS]) + coef[C_FRIC] * v
    over = abs(s) - coef[S_MAX]
    stop = math.copysign(coef[K_STOP] * over, s) if over > 0.0 else 0.0
    return passive, motor, friction, stop


@numba.njit(cache=True)
def extended(coef):
    """Whether the model has a force–velocity map or stop damping: then the integrators use
    :func:`element_forces_x` and integrate the stops' dissipation (slot ``Y_STOP``)."""
    return coef[MAP_N] > 0.0 or coef[C_STOP] != 0.0


@numba.njit(cache=True)
def element_forces_x(s, v, c_e, coef):
    """:func:`element_forces_c` with the passive damper's map (when ``MAP_N > 0``) and the stops' damping; a fifth
    value, the stops' damping force ``c_stop v`` in contact (part of ``stop``)."""
    if coef[MAP_N] > 0.0:
        passive = map_force(v, coef)
    else:
        a = abs(v)
        c1 = coef[C_COMP] if v > 0.0 else coef[C_REB]
        knee = coef[V_BLOWOFF]
        if a <= knee:
            passive = c1 * v
        else:
            passive = math.copysign(c1 * knee + coef[C_BLOWOFF] * (a - knee), v)
    motor = c_e * v
    friction = coef[F_C] * math.tanh(v / coef[V_EPS]) + coef[C_FRIC] * v
    over = abs(s) - coef[S_MAX]
    stop = 0.0
    stop_damping = 0.0
    if over > 0.0:
        stop = math.copysign(coef[K_STOP] * over, s)
        if coef[C_STOP] != 0.0:
            stop_damping = coef[C_STOP] * v
            stop += stop_damping
    return passive, motor, friction, stop, stop_damping


@numba.njit(cache=True)
def damper_forces(s, v, coef, out):
    """:func:`element_forces` over arrays: ``out[:, 0..3]`` = passive, motor, friction, stop [N]."""
    for i in range(s.size):
        p, m, f, st = element_forces(s[i], v[i], coef)
        out[i, 0] = p
        out[i, 1] = m
        out[i, 2] = f
        out[i, 3] = st


@numba.njit(cache=True, inline="always")  # inlined into the corners' integrator
def hermite_crossing(s0, s1, d0, d1, target):
    """:func:`_crossing` (the stop-contact location shared by the integrators)."""
    return _crossing(s0, s1, d0, d1, target)


@numba.njit(cache=True)
def _crossing(s0, s1, d0, d1, target):
    """θ in (0, 1] where the cubic Hermite of the stroke (ends s0, s1, slopes d0, d1 per unit θ) meets target."""
    lo, hi = 0.0, 1.0
    f_lo = s0 - target
    for _ in range(60):
        th = 0.5 * (lo + hi)
        h00 = (1 + 2 * th) * (1 - th) ** 2
        h10 = th * (1 - th) ** 2
        h01 = th * th * (3 - 2 * th)
        h11 = th * th * (th - 1)
        f = h00 * s0 + h10 * d0 + h01 * s1 + h11 * d1 - target
        if (f > 0.0) == (f_lo > 0.0):
            lo, f_lo = th, f
        else:
            hi = th
    return hi


@numba.njit(cache=True)
def _rhs_rect(tau, y, g0, slope, coef, dy, engaged, ext):
    """``ẏ`` of the quarter car with the motion rectifier (theory §10.4) in clutch mode ``engaged``; returns
    (a_s, a_u, T) with ``T`` the clutch's transmitted force [N] (stroke terms, >= 0 while it drives the
    generator; 0 while coasting).

    Engaged: the direct transmission's equations without a law (the whole inertance ``B``, the EM force
    ``c_e ṡ``). Coasting: the stroke keeps ``B − B_GEN`` and no EM force; the generator's speed is advanced in
    closed form by the integrator (``ẏ`` of ``Y_W``, ``Y_COAST``, ``Y_ENGAGE`` is 0 here).
    """
    s = y[Y_XU] - y[Y_XS]
    v = y[Y_VU] - y[Y_VS]
    ms, mu = coef[M_S], coef[M_U]
    b = coef[B] if engaged else coef[B] - coef[B_GEN]
    det = ms * mu + b * (ms + mu)
    tire_rate = slope - y[Y_VU]
    tire = coef[K_T] * (g0 + slope * tau - y[Y_XU]) + coef[C_T] * tire_rate
    c_e = coef[C_E] if engaged else 0.0
    if ext:
        p, m, f, st, sd = element_forces_x(s, v, c_e, coef)
    else:
        p, m, f, st = element_forces_c(s, v, c_e, coef)
        sd = 0.0
    damper = p + m + f
    spring = coef[K_S] * s + st
    r_s = spring + damper
    r_u = tire - spring - damper
    a_s = ((mu + b) * r_s + b * r_u) / det
    a_u = (b * r_s + (ms + b) * r_u) / det
    dy[Y_XS] = y[Y_VS]
    dy[Y_VS] = a_s
    dy[Y_XU] = y[Y_VU]
    dy[Y_VU] = a_u
    dy[Y_PASSIVE] = p * v
    dy[Y_MOTOR] = m * v
    dy[Y_FRICTION] = f * v
    dy[Y_TIRE] = coef[C_T] * tire_rate * tire_rate
    dy[Y_ROAD] = tire * slope
    dy[Y_STOP] = sd * v
    dy[Y_W] = 0.0
    dy[Y_COAST] = 0.0
    dy[Y_ENGAGE] = 0.0
    torque = 0.0
    if engaged:
        sdd = a_u - a_s
        sig = 1.0 if (v > 0.0 or (v == 0.0 and sdd >= 0.0)) else -1.0
        torque = coef[B_GEN] * sig * sdd + coef[C_E] * abs(v)
    return a_s, a_u, torque


@numba.njit(cache=True)
def hermite(th, y0, y1, d0, d1):
    """The cubic Hermite (ends y0, y1, slopes d0, d1 per unit θ) and its θ-derivative at θ."""
    h00 = (1 + 2 * th) * (1 - th) ** 2
    h10 = th * (1 - th) ** 2
    h01 = th * th * (3 - 2 * th)
    h11 = th * th * (th - 1)
    val = h00 * y0 + h10 * d0 + h01 * y1 + h11 * d1
    der = (6 * th * th - 6 * th) * (y0 - y1) + (3 * th * th - 4 * th + 1) * d0 + (3 * th * th - 2 * th) * d1
    return val, der


@numba.njit(cache=True)
def _clutch_crossing(engaged, v0, v1, d0, d1, hh, w0, rate, b_g, c_e):
    """θ in (0, 1] where the clutch switches within a step (bisection on the cubic Hermite of ``ṡ``).

    Engaged: where the transmitted force ``b_g σ s̈ + c_e |ṡ|`` falls through 0 (``s̈`` the Hermite's
    derivative). Coasting: where ``|ṡ|`` rises to the generator's speed ``w0 exp(−rate θ hh)``.
    """
    lo, hi = 0.0, 1.0
    for _ in range(60):
        th = 0.5 * (lo + hi)
        v, dv = hermite(th, v0, v1, d0, d1)
        if engaged:
            sdd = dv / hh
            sig = 1.0 if (v > 0.0 or (v == 0.0 and sdd >= 0.0)) else -1.0
            crossed = b_g * sig * sdd + c_e * abs(v) < 0.0
        else:
            crossed = abs(v) >= w0 * math.exp(-rate * th * hh)
        if crossed:
            hi = th
        else:
            lo = th
    return hi


@numba.njit(cache=True)
def _engage(y, coef):
    """Engage the clutch at state ``y`` (in place): a plastic impact of the stroke and the generator (theory
    §10.4), momentum-conserving, after which ``w = |ṡ|``; returns its energy loss [J]
    ``½ (|ṡ| − w)² / (1/b_g + (m_s + m_u)/det)`` (0 when the speeds match)."""
    ms, mu, b_g = coef[M_S], coef[M_U], coef[B_GEN]
    b = coef[B] - b_g
    det = ms * mu + b * (ms + mu)
    v = y[Y_VU] - y[Y_VS]
    sig = 1.0 if v >= 0.0 else -1.0
    gap = abs(v) - y[Y_W]
    q = (ms + mu) / det
    lam = gap / (1.0 / b_g + q)
    y[Y_VS] += lam * sig * mu / det
    y[Y_VU] -= lam * sig * ms / det
    y[Y_W] = abs(y[Y_VU] - y[Y_VS])
    return 0.5 * gap * lam


@numba.njit(cache=True)
def integrate_rectifier(coef, g, hs, y0, rtol, atol, max_steps, Y, acc, engaged_out, stats):
    """The quarter car with the mechanical motion rectifier (theory §10.4), with the step controller of
    :func:`regensus.mechanics.corners_kernel.integrate_corners`.

    The clutch mode is a discrete state: engaged (the generator turns with the stroke, ``w = |ṡ|``) or coasting
    (``w`` decays in closed form, ``w e^{−c_e t / b_g}``, its EM dissipation ``½ b_g Δ(w²)``). Disengagement
    (the transmitted force falls through 0) and re-engagement (``|ṡ|`` rises to ``w``) are events, located like
    the stop contacts (cubic Hermite of ``ṡ``, bisection, the step retaken to end just past); the re-engagement
    is a plastic impact (:func:`_engage`) whose loss is the ``Y_ENGAGE`` row. ``y0`` (13,) with ``y0[Y_W]`` the
    generator's initial speed (the run starts engaged when ``|ṡ| >= w``); ``Y`` (N, 13); ``acc`` (N, 3) body and
    wheel accelerations and ``w`` [m/s]; ``engaged_out`` (N,) 1.0/0.0; ``stats`` = [accepted, rejected, stop
    events, rhs evaluations, clutch switches]. With ``B_GEN = 0`` the generator never disengages and the run is
    the direct transmission's step for step (to rounding). The error norm is over the 10 integrated slots (RMS
    over :data:`ERR_DIM`).
    """
    n = g.size
    y = y0.copy()
    k1 = np.empty(N_Y_RECT)
    k2 = np.empty(N_Y_RECT)
    k3 = np.empty(N_Y_RECT)
    k4 = np.empty(N_Y_RECT)
    k5 = np.empty(N_Y_RECT)
    k6 = np.empty(N_Y_RECT)
    k7 = np.empty(N_Y_RECT)
    yt = np.empty(N_Y_RECT)
    yn = np.empty(N_Y_RECT)
    s_max = coef[S_MAX]
    stops = math.isfinite(s_max)
    ext = extended(coef)
    ny = N_Y if ext else ERR_DIM  # the slots integrated: Y_STOP only with the map or stop damping
    b_g = coef[B_GEN]
    c_e = coef[C_E]
    rate = c_e / b_g if b_g > 0.0 else 0.0
    engaged = b_g == 0.0 or abs(y[Y_VU] - y[Y_VS]) >= y[Y_W]
    if engaged:
        y[Y_ENGAGE] += _engage(y, coef) if b_g > 0.0 else 0.0
        y[Y_W] = abs(y[Y_VU] - y[Y_VS])
    h_prop = hs
    h_resume = hs
    err_old = 1e-4
    accepted = 0
    rejected = 0
    events = 0
    switches = 0
    evals = 0
    torque0 = 0.0
    for k in range(n - 1):
        g0 = g[k]
        slope = (g[k + 1] - g0) / hs
        a_s, a_u, torque0 = _rhs_rect(0.0, y, g0, slope, coef, k1, engaged, ext)
        evals += 1
        for i in range(N_Y_RECT):
            Y[k, i] = y[i]
        acc[k, 0] = a_s
        acc[k, 1] = a_u
        acc[k, 2] = y[Y_W]
        engaged_out[k] = 1.0 if engaged else 0.0
        tau = 0.0
        event_step = False
        clutch_step = False
        while tau < hs:
            rest = hs - tau
            hh = h_prop if h_prop < rest else rest
            truncated = hh < h_prop
            if hh >= rest * (1.0 - 1e-12):
                hh = rest
            for i in range(ny):
                yt[i] = y[i] + hh * _A21 * k1[i]
            _rhs_rect(tau + hh / 5, yt, g0, slope, coef, k2, engaged, ext)
            for i in range(ny):
                yt[i] = y[i] + hh * (_A31 * k1[i] + _A32 * k2[i])
            _rhs_rect(tau + 0.3 * hh, yt, g0, slope, coef, k3, engaged, ext)
            for i in range(ny):
                yt[i] = y[i] + hh * (_A41 * k1[i] + _A42 * k2[i] + _A43 * k3[i])
            _rhs_rect(tau + 0.8 * hh, yt, g0, slope, coef, k4, engaged, ext)
            for i in range(ny):
                yt[i] = y[i] + hh * (_A51 * k1[i] + _A52 * k2[i] + _A53 * k3[i] + _A54 * k4[i])
            _rhs_rect(tau + hh * (8 / 9), yt, g0, slope, coef, k5, engaged, ext)
            for i in range(ny):
                yt[i] = y[i] + hh * (_A61 * k1[i] + _A62 * k2[i] + _A63 * k3[i] + _A64 * k4[i] + _A65 * k5[i])
            _rhs_rect(tau + hh, yt, g0, slope, coef, k6, engaged, ext)
            for i in range(ny):
                yn[i] = y[i] + hh * (_B1 * k1[i] + _B3 * k3[i] + _B4 * k4[i] + _B5 * k5[i] + _B6 * k6[i])
            for i in range(N_Y, N_Y_RECT):
                yn[i] = y[i]
            _a, _b, torque1 = _rhs_rect(tau + hh, yn, g0, slope, coef, k7, engaged, ext)
            evals += 6
            acc_sq = 0.0
            for i in range(ny):
                e = hh * (_E1 * k1[i] + _E3 * k3[i] + _E4 * k4[i] + _E5 * k5[i] + _E6 * k6[i] + _E7 * k7[i])
                sc = atol[i] + rtol * max(abs(y[i]), abs(yn[i]))
                acc_sq += (e / sc) ** 2
            err = math.sqrt(acc_sq / ERR_DIM)
            if not math.isfinite(err):
                if hh < 1e-14 * hs:
                    stats[0], stats[1], stats[2], stats[3], stats[4] = accepted, rejected, events, evals, switches
                    return NOT_FINITE
                h_prop = 0.1 * hh
                rejected += 1
                continue
            if err <= 1.0:
                v0 = y[Y_VU] - y[Y_VS]
                v1 = yn[Y_VU] - yn[Y_VS]
                w1 = y[Y_W] if engaged else y[Y_W] * math.exp(-rate * hh)
                if engaged:
                    switch = b_g > 0.0 and torque1 < 0.0
                else:
                    switch = abs(v1) >= w1
                if not event_step:
                    th_ev = 2.0
                    clutch = False
                    if stops:
                        s0 = y[Y_XU] - y[Y_XS]
                        s1 = yn[Y_XU] - yn[Y_XS]
                        in0 = abs(s0) > s_max
                        in1 = abs(s1) > s_max
                        if in0 != in1:
                            target = math.copysign(s_max, s0 if in0 else s1)
                            d0 = hh * v0
                            d1 = hh * v1
                            th_ev = _crossing(s0, s1, d0, d1, target)
                    if switch and (torque0 >= 0.0 if engaged else abs(v0) < y[Y_W]):
                        d0 = hh * (k1[Y_VU] - k1[Y_VS])
                        d1 = hh * (k7[Y_VU] - k7[Y_VS])
                        th_c = _clutch_crossing(engaged, v0, v1, d0, d1, hh, y[Y_W], rate, b_g, c_e)
                        if th_c < th_ev:
                            th_ev = th_c
                            clutch = True
                    if th_ev * hh > 1e-9 * hs and th_ev < 1.0 - 1e-9:
                        # retake the step to end just past the event (a kink or a switch stays at its end)
                        h_resume = h_prop
                        h_prop = th_ev * hh * (1.0 + 1e-9)
                        event_step = True
                        clutch_step = clutch
                        if not clutch:
                            events += 1
                        continue
                accepted += 1
                tau += hh
                for i in range(ny):
                    y[i] = yn[i]
                    k1[i] = k7[i]
                torque0 = torque1
                if engaged:
                    y[Y_W] = abs(v1)
                else:
                    y[Y_COAST] += 0.5 * b_g * (y[Y_W] * y[Y_W] - w1 * w1)
                    y[Y_W] = w1
                if clutch_step or switch:
                    switches += 1
                    if engaged:
                        engaged = False
                    else:
                        engaged = True
                        y[Y_ENGAGE] += _engage(y, coef)
                    _a, _b, torque0 = _rhs_rect(tau, y, g0, slope, coef, k1, engaged, ext)
                    evals += 1
                fac = 10.0 if err == 0.0 else 0.9 * err**-0.17 * err_old**0.04
                fac = min(10.0, max(0.2, fac))
                err_old = max(err, 1e-4)
                if event_step:
                    h_prop = h_resume
                elif not (truncated and fac >= 1.0):
                    h_prop = min(hh * fac, hs)
                event_step = False
                clutch_step = False
            else:
                rejected += 1
                fac = max(0.2, 0.9 * err**-0.2)
                h_prop = hh * fac
                event_step = False
                clutch_step = False
            if accepted + rejected > max_steps:
                stats[0], stats[1], stats[2], stats[3], stats[4] = accepted, rejected, events, evals, switches
                return TOO_MANY_STEPS
    slope = (g[n - 1] - g[n - 2]) / hs
    a_s, a_u, torque0 = _rhs_rect(hs, y, g[n - 2], slope, coef, k1, engaged, ext)
    for i in range(N_Y_RECT):
        Y[n - 1, i] = y[i]
    acc[n - 1, 0] = a_s
    acc[n - 1, 1] = a_u
    acc[n - 1, 2] = y[Y_W]
    engaged_out[n - 1] = 1.0 if engaged else 0.0
    stats[0], stats[1], stats[2], stats[3], stats[4] = accepted, rejected, events, evals, switches
    return OK
