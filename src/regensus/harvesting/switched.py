"""Switched (PWM-resolved) model of the study-A chain, compiled with numba (theory §1.1, §3).

Quarter car (or a rotor driven at constant speed) → ball screw → surface PMSM
→ six-diode bridge + C_in → inverting buck-boost (MOSFET, freewheeling diode,
L_f, C_out) → battery or supercapacitor, with the discrete damping controller
of theory §3.3 sampled once per control period.

Circuit equations (generator convention: ``j_k`` flows out of phase k into
the bridge; ``i_k = −j_k`` is the motoring current the DSP measures)::

    u_k − u_n = e_k − r_s j_k − L_s dj_k/dt,   e_k = −K_e ω sin(θ_e − φ_k),  φ = 0, 2π/3, −2π/3
    u_k = v_dc + V_f + R_d j_k  (upper diode, j_k > 0),   u_k = −V_f + R_d j_k  (lower, j_k < 0)
    C_in dv_dc/dt = Σ_{j_k>0} j_k − i_sw
    on:  L_f di_L/dt = v_dc − (R_on + R_Lf) i_L,  i_sw = i_L
    off: L_f di_L/dt = −(v_o + V_f + R_d i_L) − R_Lf i_L  while i_L > 0 (DCM: i_L = 0)
    C_out dv_o/dt = i_D − i_bat,  i_bat = (v_o − V_oc(q)) / R_bat,  dq/dt = i_bat

Torque ``T_act = K_e Σ sin(θ_e − φ_k) j_k = (3/2) p ψ_f i_q`` and the power
the generator delivers ``P_M = Σ e_k j_k = −T_act ω``. The screw turns it into
the force ``Q = (2π/l) T_act / η`` on the wheel (``−Q`` on the body) while
harvesting (``× η`` when motoring). The open phase of the bridge carries no
current until its terminal voltage forward-biases a diode. Each PWM period
is split at the switching instant; each part is integrated with ``n_sub``
explicit midpoint (RK2) steps; diode turn-off and the end of inductor
conduction (DCM) are clamped at the step where the current changes sign.
The energy ledger integrates every loss with the same midpoint rule.
"""

from __future__ import annotations

import math

import numba
import numpy as np

# every slot layout (parameters, states, record columns, ledger, scratch vectors, controller) is
# declared once, by name, in regensus.harvesting.layout; the sizes and names are re-exported here
from regensus.harvesting.layout import (
    FINGERPRINT,
    LEDGER,
    N_LEDGER,
    N_MECH,
    N_PARAMS,
    N_PERIOD_SUM,
    N_PHASE,
    N_POWER,
    N_REC,
    N_STATE,
    REC,
    LimRec,
    Mech,
    Param,
    PeriodSum,
    Phase,
    Power,
    Rec,
    SwCtrl,
    SwState,
    drop_stale_kernels,
)
from regensus.jit import announce_compiles

announce_compiles()  # "compiling … (first run only)" on an interactive stderr

# public names; the layout's sizes and names are re-exported from here (REC, LEDGER, N_… as before)
__all__ = [
    "REC",
    "N_REC",
    "LEDGER",
    "N_LEDGER",
    "N_PARAMS",
    "N_STATE",
    "fill_reciprocals",
    "ocv_lookup",
    "open_circuit_voltage",
    "limit_reference",
    "protect_duty",
    "has_limits",
    "mechanics",
    "record_start",
    "run_periods",
    "check_kernel_cache",
]


def fill_reciprocals(P: np.ndarray) -> np.ndarray:
    """Store 1/L_s, 1/C_in, 1/L_f, 1/R_bat, 1/C_out, 1/det M, 1/η in the parameter vector."""
    P[Param.inv_L_s], P[Param.inv_C_in], P[Param.inv_L_f] = 1.0 / P[Param.L_s], 1.0 / P[Param.C_in], 1.0 / P[Param.L_f]
    P[Param.inv_R_bat], P[Param.inv_C_out] = 1.0 / P[Param.R_bat], 1.0 / P[Param.C_out]
    P[Param.inv_eta_screw] = 1.0 / P[Param.eta_screw]
    det = P[Param.m_s] * P[Param.m_u] + P[Param.b] * (P[Param.m_s] + P[Param.m_u])
    P[Param.inv_det_M] = 1.0 / det if det > 0 else 0.0
    return P


_S3 = math.sqrt(3.0) / 2.0

#: width of the DC-link over-voltage clamp's proportional band, as a fraction of V_dc_max
OVERVOLTAGE_BAND = 0.1


@numba.njit(cache=True, inline="always")
def _phase_sines(theta_e, s):
    sa = math.sin(theta_e)
    ca = math.cos(theta_e)
    s[Phase.a] = sa
    s[Phase.b] = -0.5 * sa - _S3 * ca  # sin(θ − 2π/3)
    s[Phase.c] = -0.5 * sa + _S3 * ca  # sin(θ + 2π/3)


@numba.njit(cache=True, inline="always")
def _phase_currents(y, j):
    """The three phase currents from the two states (Σ j_k = 0)."""
    j[Phase.a] = y[SwState.j_a]
    j[Phase.b] = y[SwState.j_b]
    j[Phase.c] = -y[SwState.j_a] - y[SwState.j_b]


@numba.njit(cache=True, inline="always")
def ocv_lookup(P, q):
    """Battery OCV [V] after the charge ``q`` [C]: the table of :attr:`~regensus.harvesting.layout.Param.ocv_table`,
    piecewise linear in ``SOC = SOC_0 + q / (3600 Q_bat)``, held at its end values outside the table."""
    n = int(P[Param.n_ocv])
    base = Param.ocv_table
    soc = P[Param.soc_0] + q * P[Param.inv_Q_bat]
    if soc <= P[base]:
        return P[base + n]
    if soc >= P[base + n - 1]:
        return P[base + 2 * n - 1]
    lo = 0
    hi = n - 1
    while hi - lo > 1:  # P[base + lo] <= soc < P[base + hi]
        mid = (lo + hi) // 2
        if P[base + mid] <= soc:
            lo = mid
        else:
            hi = mid
    s0 = P[base + lo]
    v0 = P[base + n + lo]
    return v0 + (P[base + n + hi] - v0) * (soc - s0) / (P[base + hi] - s0)


@numba.njit(cache=True, inline="always")
def open_circuit_voltage(P, q):
    """Store open-circuit voltage [V] after the charge ``q`` [C]: ``V_oc + q/C_sc`` (a battery: ``V_oc``), or the
    battery's OCV(SOC) table (theory §10)."""
    if P[Param.n_ocv] > 0.0:
        return ocv_lookup(P, q)
    return P[Param.V_oc] + q * P[Param.inv_C_sc]


@numba.njit(cache=True)
def limit_reference(P, t_ref, om_m, v_out):
    """The torque reference after the torque limit ``T_max`` and the charge-current limit ``I_charge_max``
    (``|T_ref| <= I_charge_max u_bat / |ω|``, the lossless power the store may take); returns
    (T_ref, torque-limited flag, charge-limited flag)."""
    tl = 0.0
    cl = 0.0
    tmax = P[Param.T_max]
    if tmax > 0.0 and abs(t_ref) > tmax:
        t_ref = tmax if t_ref > 0.0 else -tmax
        tl = 1.0
    ich = P[Param.I_charge_max]
    if ich > 0.0 and abs(t_ref) * abs(om_m) > ich * max(v_out, 0.0):
        cap = ich * max(v_out, 0.0) / abs(om_m)
        t_ref = cap if t_ref > 0.0 else -cap
        cl = 1.0
    return t_ref, tl, cl


@numba.njit(cache=True)
def protect_duty(P, duty, vdc, q):
    """The duty after the store's charge limit (converter disabled, duty 0, while ``SOC >= soc_max``) and the
    DC-link over-voltage clamp (while ``v_dc > V_dc_max`` the duty is at least
    ``duty_max (v_dc − V_dc_max) / (OVERVOLTAGE_BAND V_dc_max)``, at most ``duty_max``); returns (duty,
    over-voltage flag, SOC-limit flag)."""
    vl = 0.0
    sl = 0.0
    smax = P[Param.soc_max]
    if smax > 0.0 and P[Param.soc_0] + q * P[Param.inv_Q_bat] >= smax:
        return 0.0, vl, 1.0
    vmax = P[Param.V_dc_max]
    if vmax > 0.0 and vdc > vmax:
        # proportional over-voltage clamp: the duty rises from the PI's value to duty_max across a band of
        # OVERVOLTAGE_BAND V_dc_max above the threshold
        d_ov = P[Param.duty_max] * min((vdc - vmax) / (OVERVOLTAGE_BAND * vmax), 1.0)
        if d_ov > duty:
            duty = d_ov
        vl = 1.0
    return duty, vl, sl


#: rectifier's mean torque per DC ampere over K_e: the 6-pulse average k_r = (3√3/π) K_e (theory §3.3, §8.7)
K_RECT = 3.0 * math.sqrt(3.0) / math.pi


@numba.njit(cache=True)
def converter_duty(P, g_cmd, vdc, vo, i_L):
    """The duty [-] at which the buck-boost's mean input current is ``g_cmd v_dc``: it loads the DC link as the
    conductance ``g_cmd`` [S] (theory §3.3). In DCM its input is the conductance ``d² T / (2 L_f)``, so
    ``d = √(2 L_f g_cmd / T)``, while ``d`` is below the CCM boundary ``d_b = (v_o + V_f)/(v_dc + v_o + V_f)``;
    beyond it (CCM, ``i_sw = d ī``) the boundary duty plus half the one-period dead-beat correction of the
    inductor's mean current ``i_L`` [A] towards ``g_cmd v_dc / d_b``. Unclipped (the caller clips)."""
    if g_cmd <= 0.0:
        return 0.0
    T = P[Param.T_pwm]
    d = math.sqrt(2.0 * P[Param.L_f] * g_cmd / T)
    if vdc <= 0.0:
        return d
    vout = max(vo, 0.0) + P[Param.V_f]
    d_b = vout / (vdc + vout)
    if d <= d_b:
        return d
    return d_b + 0.5 * P[Param.L_f] * (g_cmd * vdc / d_b - i_L) / ((vdc + vout) * T)


#: least DC-link voltage [V] the controller divides by (an empty link: the conductance saturates instead)
V_FILT_MIN = 0.05


@numba.njit(cache=True)
def damping_controller(P, t_ref, t_meas, vdc, vo, i_L, q, integ, v_filt, dt, hold, k_t, v_rip, i_ff):
    """The damping controller of both fidelities (theory §3.3): one implementation, called by the switched
    kernel once per control sample and by the averaged kernel once per step.

    Outer torque loop: the braking torque reference ``|T_ref|`` [N·m] becomes the generator's DC-current
    reference ``I_ref = |T_ref| / k_t``, ``k_t`` [N·m/A] the torque per DC ampere: the rectifier's mean
    ``k_r = (3√3/π) K_e`` in the averaged chain, ``K_e σ(θ_e)`` at the sampled angle in the switched one
    (:func:`six_pulse_feedforward`). Inner current loop: the generator current ``I_g = |T_meas| / k_t`` from the
    measured torque; the converter's input current command ``i_cmd = I_ref + K_p e + ∫ K_i e dt``,
    ``e = I_ref − I_g`` [A] (feedforward of the reference plus a PI in amperes per ampere), scheduled by the
    DC-link voltage: the converter is asked for the conductance ``g = (i_cmd + i_ff) / (v_f + v_rip)``
    (:func:`converter_duty`), ``v_f`` the DC-link voltage low-passed at ``omega_v``, so the loop's gain does not
    grow with ``v_dc`` and above ``omega_v`` the converter loads the DC link as a resistor (damping the L_s–C_in
    resonance); ``v_rip`` [V] and ``i_ff`` [A] (0 averaged) let the link follow the bridge EMF's 6-pulse ripple,
    none without a positive command (a zero reference draws nothing).
    Then clipped to ``[duty_min, duty_max]``, then the store's and DC link's protections (:func:`protect_duty`).

    Anti-windup: the integrator holds while the duty is clipped in the error's direction, while the SOC limit
    disables the converter, while the over-voltage clamp raises the duty, and (``hold`` > 0: the I_max current
    limit cut the last period or step) while the error is positive. ``dt`` [s]: the sample interval. Returns
    (duty, integrator [A], filtered v_dc [V], over-voltage flag, SOC-limit flag).
    """
    a = P[Param.omega_v] * dt
    v_filt += (vdc - v_filt) * (a if a < 1.0 else 1.0)
    if P[Param.fixed_duty] > 0.5:
        duty = P[Param.duty]
        vl = 0.0
        sl = 0.0
        if has_limits(P):
            duty, vl, sl = protect_duty(P, duty, vdc, q)
        return duty, integ, v_filt, vl, sl
    i_ref = abs(t_ref) / k_t
    err = i_ref - abs(t_meas) / k_t
    i_cmd = i_ref + P[Param.K_p] * err + integ
    # the ripple current redistributes a command over the 6-pulse sector: none without one (a zero reference draws
    # nothing; clamping |i_ff| <= i_cmd too was tried: it lowered the 470 µF link's clipped-reference error, 0.082 to
    # 0.059 N·m, but took add:3000's switched energy residual past its 2e-3 bound, 1.6e-3 to 2.1e-3)
    if i_cmd <= 0.0:
        i_ff = 0.0
    g_cmd = (i_cmd + i_ff) / max(v_filt + v_rip, V_FILT_MIN)
    d_raw = converter_duty(P, g_cmd, vdc, vo, i_L)
    dmin = P[Param.duty_min]
    dmax = P[Param.duty_max]
    high = d_raw >= dmax
    low = d_raw <= dmin
    duty = min(max(d_raw, dmin), dmax)
    vl = 0.0
    sl = 0.0
    if has_limits(P):
        d0 = duty
        duty, vl, sl = protect_duty(P, duty, vdc, q)
        if sl > 0.0:
            high = True
            low = True
        if duty > d0:
            low = True
        if hold > 0.0:
            high = True
    if not ((high and err > 0.0) or (low and err < 0.0)):
        integ += P[Param.K_i] * err * dt
        # the correction never asks the converter to push current back (it only draws): i_cmd >= 0
        if i_ref + integ < 0.0:
            integ = -i_ref
    return duty, integ, v_filt, vl, sl


@numba.njit(cache=True)
def six_pulse_feedforward(P, s, cos_theta, om, t_ref):
    """The controller's 6-pulse terms at the sampled electrical angle θ_e (theory §3.3): ``s`` the phase sines
    sin(θ_e − φ_k) (:func:`_phase_sines`), ``cos_theta`` = cos θ_e, ``om`` the encoder speed [rad/s], ``t_ref``
    the torque reference [N·m].

    While two phases conduct, the bridge's DC current ``I`` gives the torque ``K_e σ(θ_e) I``, with
    ``σ = max_k s_k − min_k s_k`` (√3 ≥ σ ≥ 3/2; its mean over the 6-pulse sector is 3√3/π, the averaged chain's
    ``k_r/K_e``), and it is driven by the line-to-line EMF ``K_e|ω| σ``. Returns ``(k_t, v_rip, i_ff)``:

    * ``k_t = K_e σ`` [N·m/A], the torque per DC ampere at this angle, through which the reference and the measured
      torque become DC currents (``I_ref = |T_ref|/k_t``);
    * ``v_rip`` [V], the DC link's 6-pulse ripple that keeps the bridge's drive ``K_e|ω|σ − 2V_f − R I − v_dc``
      steady while ``I`` follows ``I_ref``: ``K_e|ω|(σ − 3√3/π) − R (I_ref − |T_ref|/k_r)``, ``R = 2r_s + 2R_d``,
      added to the conductance schedule's filtered voltage;
    * ``i_ff`` [A], the current ``−C_in d v_rip/dt ≈ −C_in K_e|ω| σ' p ω`` that C_in takes to follow that ripple
      (``σ' = dσ/dθ_e``), taken off the converter's current command.

    The averaged chain has no 6-pulse ripple: it passes ``k_t = k_r`` and no ripple terms."""
    cb = -0.5 * cos_theta + _S3 * s[Phase.a]  # cos(θ − 2π/3)
    cc = -0.5 * cos_theta - _S3 * s[Phase.a]  # cos(θ + 2π/3)
    hi = s[Phase.a]
    c_hi = cos_theta
    lo = s[Phase.a]
    c_lo = cos_theta
    if s[Phase.b] > hi:
        hi = s[Phase.b]
        c_hi = cb
    if s[Phase.c] > hi:
        hi = s[Phase.c]
        c_hi = cc
    if s[Phase.b] < lo:
        lo = s[Phase.b]
        c_lo = cb
    if s[Phase.c] < lo:
        lo = s[Phase.c]
        c_lo = cc
    sigma = hi - lo
    Ke = P[Param.K_e]
    k_t = Ke * sigma
    aw = abs(om)
    i_dc = abs(t_ref) / k_t
    v_rip = Ke * aw * (sigma - K_RECT) - 2.0 * (P[Param.r_s] + P[Param.R_d]) * (i_dc - abs(t_ref) / (K_RECT * Ke))
    i_ff = -P[Param.C_in] * Ke * aw * (c_hi - c_lo) * P[Param.p] * om
    return k_t, v_rip, i_ff


@numba.njit(cache=True, inline="always")
def has_limits(P):
    """True if any limit of the chain is set (the kernels skip their limit code otherwise)."""
    return (
        P[Param.T_max] > 0.0
        or P[Param.I_max] > 0.0
        or P[Param.V_dc_max] > 0.0
        or P[Param.I_charge_max] > 0.0
        or P[Param.soc_max] > 0.0
    )


@numba.njit(cache=True, inline="always")
def screw_force(P, torque, p_gen):
    """The chain's force on the stroke (theory §1.1, §3.4): the ball screw turns the motor torque ``T_act`` into
    ``Q = (2π/l) T_act / η`` on the wheel (``−Q`` on the body) while harvesting (``× η`` when motoring).

    Returns ``(Q, p_screw)``: the force [N] at the damper and the screw's loss [W]. Shared by the quarter car
    (:func:`mechanics`) and the vehicle's corners (:mod:`~regensus.harvesting.corners_chain`).
    """
    G = P[Param.G]
    eta = P[Param.eta_screw]
    if p_gen >= 0.0:
        Qf = G * torque * P[Param.inv_eta_screw]
        p_screw = p_gen * (P[Param.inv_eta_screw] - 1.0)
    else:
        Qf = G * torque * eta
        p_screw = -p_gen * (1.0 - eta)
    return Qf, p_screw


@numba.njit(cache=True, inline="always")
def mechanism_friction(P, v_rel):
    """The damper mechanism's friction ``F_f = F_c tanh(v_rel/v_ε) + c_fric v_rel`` [N] at the damper (the law of
    :func:`regensus.mechanics.nonlinear.damper_force`, theory §10), on the body (``−F_f`` on the wheel)."""
    return P[Param.F_c] * math.tanh(v_rel * P[Param.inv_v_eps]) + P[Param.c_fric] * v_rel


@numba.njit(cache=True, inline="always")
def has_friction(P):
    """Whether the damper mechanism has friction (a run without it skips :func:`mechanism_friction`)."""
    return P[Param.F_c] > 0.0 or P[Param.c_fric] > 0.0


@numba.njit(cache=True, inline="always")
def mechanics(P, y, t, g0, slope, t0, torque, p_gen, omega, dy, pw, i_theta):
    """Ball screw and quarter car, shared by the switched and averaged kernels (theory §1.1, §3.4).

    The screw's force on the stroke is :func:`screw_force`, the mechanism's friction :func:`mechanism_friction`
    (the vehicle's corners call the same two). Both kernels' states
    begin with the :class:`~regensus.harvesting.layout.Mech` slots; writes their rates,
    ``dy[i_theta] = ω`` and the :class:`~regensus.harvesting.layout.Power` channels road_work,
    screw_loss, damper_cs, tire_ct, friction, force_em, force_fric, a_s and a_rel.

    The damper mechanism's friction acts on the body (``−F_f`` on the wheel) beside
    the passive damper; its loss ``F_f v_rel`` is the ledger's ``friction`` row (theory §10).
    """
    Qf, p_screw = screw_force(P, torque, p_gen)
    dy[i_theta] = omega
    f_fric = 0.0
    p_fric = 0.0
    if P[Param.dyno] > 0.5:
        for i in range(N_MECH):
            dy[i] = 0.0
        p_road = 0.0
        p_cs = 0.0
        p_ct = 0.0
        a_s = 0.0
        a_rel = 0.0
    else:
        v_rel = y[Mech.v_u] - y[Mech.v_s]
        xg = g0 + slope * (t - t0)
        rel = y[Mech.x_u] - y[Mech.x_s]
        cs = P[Param.c_s]
        ct = P[Param.c_t]
        f_s = P[Param.k_s] * rel + cs * v_rel - Qf
        f_tire = P[Param.k_t] * (xg - y[Mech.x_u]) + ct * (slope - y[Mech.v_u])
        f_u = -P[Param.k_s] * rel - cs * v_rel + Qf + f_tire
        if has_friction(P):
            # apart, so that a run without it computes exactly as before
            f_fric = mechanism_friction(P, v_rel)
            f_s += f_fric
            f_u -= f_fric
            p_fric = f_fric * v_rel
        ms = P[Param.m_s]
        mu = P[Param.m_u]
        b = P[Param.b]
        idet = P[Param.inv_det_M]
        a_s = ((mu + b) * f_s + b * f_u) * idet
        a_u = (b * f_s + (ms + b) * f_u) * idet
        a_rel = a_u - a_s
        dy[Mech.x_s] = y[Mech.v_s]
        dy[Mech.v_s] = a_s
        dy[Mech.x_u] = y[Mech.v_u]
        dy[Mech.v_u] = a_u
        p_road = f_tire * slope
        p_cs = cs * v_rel * v_rel
        p_ct = ct * (slope - y[Mech.v_u]) * (slope - y[Mech.v_u])
    pw[Power.road_work] = p_road
    pw[Power.screw_loss] = p_screw
    pw[Power.damper_cs] = p_cs
    pw[Power.tire_ct] = p_ct
    pw[Power.force_em] = Qf
    pw[Power.friction] = p_fric
    pw[Power.force_fric] = f_fric
    pw[Power.a_s] = a_s
    pw[Power.a_rel] = a_rel


@numba.njit(cache=True, inline="always")
def _neutral(P, cond, s, j, u, omega, vdc):
    """Terminal voltages ``u`` of the conducting phases (diode law) and the neutral potential.

    ``u_n = mean over conducting k of (e_k − r_s j_k − u_k)``, from Σ dj_k/dt = 0;
    returns (number of conducting phases, u_n), u_n = 0 with fewer than two.
    """
    VF = P[Param.V_f]
    RD = P[Param.R_d]
    nc = 0
    acc = 0.0
    for k in range(N_PHASE):
        if cond[k] != 0:
            if cond[k] > 0:
                u[k] = vdc + VF + RD * j[k]
            else:
                u[k] = -VF + RD * j[k]
            acc += -P[Param.K_e] * omega * s[k] - P[Param.r_s] * j[k] - u[k]
            nc += 1
    return nc, (acc / nc if nc >= 2 else 0.0)


@numba.njit(cache=True)
def _rates(P, y, t, g0, slope, t0, sw_on, cond, dy, pw, s, j, u):
    """Derivatives ``dy`` and instantaneous channels ``pw`` (every one of them) for fixed diode/switch states."""
    dyno = P[Param.dyno] > 0.5
    G = P[Param.G]
    if dyno:
        omega = P[Param.omega_dyno]
        theta = y[SwState.theta_m]
        v_rel = 0.0
    else:
        v_rel = y[SwState.v_u] - y[SwState.v_s]
        omega = G * v_rel
        theta = G * (y[SwState.x_u] - y[SwState.x_s])
    _phase_sines(P[Param.p] * theta, s)
    Ke = P[Param.K_e]
    _phase_currents(y, j)
    vdc = y[SwState.v_dc]
    VF = P[Param.V_f]
    RD = P[Param.R_d]
    rs = P[Param.r_s]
    resistive = P[Param.R_load] > 0.0
    nc, un = _neutral(P, cond, s, j, u, omega, vdc)
    p_gen = 0.0
    p_cu = 0.0
    p_dio = 0.0
    i_rect = 0.0
    for k in range(N_PHASE):
        e = -Ke * omega * s[k]
        p_gen += e * j[k]
        p_cu += rs * j[k] * j[k]
        if nc >= 2 and cond[k] != 0:
            dj = (e - rs * j[k] - u[k] - un) * P[Param.inv_L_s]
            p_dio += VF * abs(j[k]) + RD * j[k] * j[k]
            if cond[k] > 0:
                i_rect += j[k]
        else:
            dj = 0.0
        if k == Phase.a:
            dy[SwState.j_a] = dj
        elif k == Phase.b:
            dy[SwState.j_b] = dj
    # T_act = (3/2) p ψ_f i_q
    torque = Ke * (s[Phase.a] * j[Phase.a] + s[Phase.b] * j[Phase.b] + s[Phase.c] * j[Phase.c])
    iL = y[SwState.i_L]
    vo = y[SwState.v_out]
    p_sw = 0.0
    p_fw = 0.0
    p_ind = P[Param.R_Lf] * iL * iL
    p_rl = 0.0
    if resistive:
        # theory §3.1 baseline: the bridge feeds a resistor; the DC link is C_in ∥ R_load
        i_out = vdc / P[Param.R_load]
        p_rl = vdc * i_out
        dy[SwState.v_dc] = (i_rect - i_out) * P[Param.inv_C_in]
        dy[SwState.i_L] = 0.0
        dy[SwState.v_out] = 0.0
        dy[SwState.q_store] = 0.0
        p_ind = 0.0
        i_bat = 0.0
        voc = 0.0
    else:
        if sw_on:
            dy[SwState.i_L] = (vdc - (P[Param.R_on] + P[Param.R_Lf]) * iL) * P[Param.inv_L_f]
            i_sw = iL
            i_d = 0.0
            p_sw = P[Param.R_on] * iL * iL
        elif iL > 0.0:
            dy[SwState.i_L] = (-vo - VF - (RD + P[Param.R_Lf]) * iL) * P[Param.inv_L_f]
            i_sw = 0.0
            i_d = iL
            p_fw = VF * iL + RD * iL * iL
        else:
            dy[SwState.i_L] = 0.0
            i_sw = 0.0
            i_d = 0.0
        dy[SwState.v_dc] = (i_rect - i_sw) * P[Param.inv_C_in]
        voc = open_circuit_voltage(P, y[SwState.q_store])
        i_bat = (vo - voc) * P[Param.inv_R_bat]
        dy[SwState.v_out] = (i_d - i_bat) * P[Param.inv_C_out]
        dy[SwState.q_store] = i_bat
    mechanics(P, y, t, g0, slope, t0, torque, p_gen, omega, dy, pw, SwState.theta_m)
    pw[Power.generator] = p_gen
    pw[Power.copper] = p_cu
    pw[Power.rectifier_diodes] = p_dio
    pw[Power.switch] = p_sw
    pw[Power.inductor] = p_ind
    pw[Power.freewheel_diode] = p_fw
    pw[Power.store_resistance] = P[Param.R_bat] * i_bat * i_bat
    pw[Power.store] = voc * i_bat
    pw[Power.load_resistor] = p_rl
    # extra channels for the record: torque, battery current, u_bat i_bat
    pw[Power.torque_act] = torque
    pw[Power.i_bat] = i_bat
    pw[Power.p_out] = vo * i_bat


@numba.njit(cache=True)
def _update_conduction(P, y, cond, s, j, u):
    """Start conduction of open phases whose terminal voltage forward-biases a diode."""
    dyno = P[Param.dyno] > 0.5
    G = P[Param.G]
    if dyno:
        omega = P[Param.omega_dyno]
        theta = y[SwState.theta_m]
    else:
        omega = G * (y[SwState.v_u] - y[SwState.v_s])
        theta = G * (y[SwState.x_u] - y[SwState.x_s])
    _phase_sines(P[Param.p] * theta, s)
    Ke = P[Param.K_e]
    vdc = y[SwState.v_dc]
    VF = P[Param.V_f]
    _phase_currents(y, j)
    nc = 0
    for k in range(N_PHASE):
        if cond[k] != 0:
            nc += 1
    if nc == 0:
        kmax: int = Phase.a
        kmin: int = Phase.a
        for k in range(N_PHASE):
            if -s[k] > -s[kmax]:
                kmax = k
            if -s[k] < -s[kmin]:
                kmin = k
        e_max = -Ke * omega * s[kmax]
        e_min = -Ke * omega * s[kmin]
        if e_max - e_min > vdc + 2.0 * VF:
            cond[kmax] = 1
            cond[kmin] = -1
        elif e_min - e_max > vdc + 2.0 * VF:
            cond[kmin] = 1
            cond[kmax] = -1
        return
    if nc == N_PHASE:
        return
    nc, un = _neutral(P, cond, s, j, u, omega, vdc)
    for k in range(N_PHASE):
        if cond[k] == 0:
            um = -Ke * omega * s[k] - un
            if um > vdc + VF:
                cond[k] = 1
            elif um < -VF:
                cond[k] = -1


@numba.njit(cache=True)
def _clamp_currents(y, cond):
    """Turn off diodes whose phase current changed sign (current clamped to zero, Σ j = 0 kept).

    ``cond[k]``: +1 upper diode of phase k conducts, −1 lower, 0 open."""
    ja = y[SwState.j_a]
    jb = y[SwState.j_b]
    jc = -ja - jb
    if cond[Phase.a] != 0 and ja * cond[Phase.a] <= 0.0:
        cond[Phase.a] = 0
        y[SwState.j_a] = 0.0
        y[SwState.j_b] = jb if cond[Phase.b] != 0 else 0.0
        if cond[Phase.b] == 0 or cond[Phase.c] == 0:
            y[SwState.j_b] = 0.0
            cond[Phase.b] = 0
            cond[Phase.c] = 0
        return
    if cond[Phase.b] != 0 and jb * cond[Phase.b] <= 0.0:
        cond[Phase.b] = 0
        y[SwState.j_b] = 0.0
        if cond[Phase.a] == 0 or cond[Phase.c] == 0:
            y[SwState.j_a] = 0.0
            cond[Phase.a] = 0
            cond[Phase.c] = 0
        return
    if cond[Phase.c] != 0 and jc * cond[Phase.c] <= 0.0:
        cond[Phase.c] = 0
        if cond[Phase.a] != 0 and cond[Phase.b] != 0:
            half = 0.5 * (ja - jb)
            y[SwState.j_a] = half
            y[SwState.j_b] = -half
        else:
            y[SwState.j_a] = 0.0
            y[SwState.j_b] = 0.0
            cond[Phase.a] = 0
            cond[Phase.b] = 0


@numba.njit(cache=True, inline="always")
def _period_sums(per, pw, ym, w):
    """Add a (sub)step of length ``w`` to the period sums (:class:`~regensus.harvesting.layout.PeriodSum`)."""
    per[PeriodSum.p_gen] += pw[Power.generator] * w
    per[PeriodSum.p_out] += pw[Power.p_out] * w
    per[PeriodSum.i_L_mean] += ym[SwState.i_L] * w
    per[PeriodSum.force_em] += pw[Power.force_em] * w
    per[PeriodSum.v_rel] += (ym[SwState.v_u] - ym[SwState.v_s]) * w
    per[PeriodSum.torque_act] += pw[Power.torque_act] * w
    per[PeriodSum.a_s] += pw[Power.a_s] * w
    per[PeriodSum.i_bat] += pw[Power.i_bat] * w
    per[PeriodSum.stroke] += (ym[SwState.x_u] - ym[SwState.x_s]) * w
    per[PeriodSum.a_rel] += pw[Power.a_rel] * w
    per[PeriodSum.v_dc_mean] += ym[SwState.v_dc] * w
    per[PeriodSum.force_fric] += pw[Power.force_fric] * w


@numba.njit(cache=True)
def _segment(P, y, t, dt, n, g0, slope, t0, switch, cond, E, per, work, i_cap):
    """``n`` midpoint steps of length ``dt`` with the switch fixed; accumulates ledger and period sums.

    ``i_cap`` [A] (switch on; 0: none): the cycle-by-cycle current limit. The step in which the inductor
    current would pass it (Euler predictor) ends there and so does the segment: the switch turns off.
    Returns (time reached, flag): the flag is 1.0 if the on-state was cut by ``i_cap``, or (switch off)
    if the inductor current reached zero (DCM).

    ``switch``: 1.0 switch on, 0.0 off — a float, not a bool, so that numba compiles one
    specialisation of this function and of :func:`_rates` (the literals ``True``/``False`` would
    give two each, doubling the first-run compile time at no measured runtime gain).
    ``work``: scratch arrays (dy, dy2, ym, y0: states; pw: :class:`~regensus.harvesting.layout.Power`;
    s, jj, uu: per phase)."""
    dy, dy2, ym, y0, pw, s, jj, uu = work
    sw_on = switch > 0.5
    dcm = 0.0
    for _ in range(n):
        _update_conduction(P, y, cond, s, jj, uu)
        for i in range(N_STATE):
            y0[i] = y[i]
        _rates(P, y, t, g0, slope, t0, sw_on, cond, dy, pw, s, jj, uu)
        h = dt
        ending = False
        cut = False
        # on state with a current limit: end the step (and the on-time) where i_L reaches i_cap
        if sw_on and i_cap > 0.0 and y[SwState.i_L] + dt * dy[SwState.i_L] > i_cap:
            h = max(i_cap - y[SwState.i_L], 0.0) / dy[SwState.i_L] if dy[SwState.i_L] > 0.0 else 0.0
            cut = True
        # off state: if the inductor current would reach zero within the step (Euler predictor),
        # step only up to that instant (end of conduction, DCM) and complete the step idle
        if not sw_on and y[SwState.i_L] > 0.0 and y[SwState.i_L] + dt * dy[SwState.i_L] < 0.0:
            h = y[SwState.i_L] / (-dy[SwState.i_L])
            ending = True
        for i in range(N_STATE):
            ym[i] = y[i] + 0.5 * h * dy[i]
        _rates(P, ym, t + 0.5 * h, g0, slope, t0, sw_on, cond, dy2, pw, s, jj, uu)
        for i in range(N_STATE):
            y[i] += h * dy2[i]
        if not sw_on and y0[SwState.i_L] > 0.0 and y[SwState.i_L] <= 0.0:
            ending = True
        if ending:
            y[SwState.i_L] = 0.0  # the step ended at the end of conduction
            dcm = 1.0
        for k in range(N_LEDGER):  # the first N_LEDGER power channels are the ledger terms' rates
            E[k] += pw[k] * h
        _period_sums(per, pw, ym, h)
        if h < dt and not cut:  # rest of the step with the inductor idle
            for i in range(N_STATE):
                y0[i] = y[i]
            hr = dt - h
            _rates(P, y, t + h, g0, slope, t0, sw_on, cond, dy, pw, s, jj, uu)
            for i in range(N_STATE):
                ym[i] = y[i] + 0.5 * hr * dy[i]
            _rates(P, ym, t + h + 0.5 * hr, g0, slope, t0, sw_on, cond, dy2, pw, s, jj, uu)
            for i in range(N_STATE):
                y[i] += hr * dy2[i]
            for k in range(N_LEDGER):
                E[k] += pw[k] * hr
            _period_sums(per, pw, ym, hr)
        _clamp_currents(y, cond)
        if y[SwState.i_L] > per[PeriodSum.i_L_max]:
            per[PeriodSum.i_L_max] = y[SwState.i_L]
        if y[SwState.i_L] < per[PeriodSum.i_L_min]:
            per[PeriodSum.i_L_min] = y[SwState.i_L]
        if cut:  # the switch turns off at the current limit
            return t + h, 1.0
        t += dt
    return t, dcm


@numba.njit(cache=True, inline="always")
def record_start(r, t, y, omega, theta, vdc, iL, vo, q, duty, t_ref, t_meas, xg):
    """Write the start-of-step columns of a record row (shared by both kernels: ``y`` begins with
    the :class:`~regensus.harvesting.layout.Mech` slots)."""
    r[Rec.t_s] = t
    r[Rec.x_s] = y[Mech.x_s]
    r[Rec.v_s] = y[Mech.v_s]
    r[Rec.x_u] = y[Mech.x_u]
    r[Rec.v_u] = y[Mech.v_u]
    r[Rec.omega] = omega
    r[Rec.theta_m] = theta
    r[Rec.v_dc] = vdc
    r[Rec.i_L] = iL
    r[Rec.v_out] = vo
    r[Rec.q_store] = q
    r[Rec.duty] = duty
    r[Rec.torque_ref] = t_ref
    r[Rec.torque_meas] = t_meas
    r[Rec.x_g] = xg


@numba.njit(cache=True)
def _quantise(x, q):
    if q > 0.0:
        return math.floor(x / q + 0.5) * q
    return x


@numba.njit(cache=True)
def run_periods(P, y, cond, ctrl, t, n_periods, g, c_ref, E, rec, lrec):
    """Advance ``n_periods`` PWM periods from time ``t``.

    g (n_periods + 1,): road at the period boundaries [m]; c_ref (n_periods,):
    reference c_eq [N·s/m] per period; ctrl: the controller state
    (:class:`~regensus.harvesting.layout.SwCtrl`, length ``sw_ctrl_length(speed_window)``);
    writes one row of ``rec`` per period, and (only when a limit is set, :func:`has_limits`) one row of
    ``lrec`` (:class:`~regensus.harvesting.layout.LimRec`; otherwise any (1, N_LIM) array); returns the new time.
    """
    T = P[Param.T_pwm]
    nsub = int(P[Param.n_sub])
    G = P[Param.G]
    Ke = P[Param.K_e]
    npp = P[Param.p]
    win = int(P[Param.speed_window])
    enc_q = 2.0 * math.pi / (4.0 * P[Param.encoder_lines]) if P[Param.encoder_lines] > 0 else 0.0
    adc_q = P[Param.adc_step]
    adc_r = P[Param.adc_range]
    n_ctrl = int(P[Param.n_ctrl])
    limits = has_limits(P)
    i_cap = P[Param.I_max]  # 0: no current limit
    work = (
        np.zeros(N_STATE),
        np.zeros(N_STATE),
        np.zeros(N_STATE),
        np.zeros(N_STATE),
        np.zeros(N_POWER),
        np.zeros(N_PHASE),
        np.zeros(N_PHASE),
        np.zeros(N_PHASE),
    )
    per = np.zeros(N_PERIOD_SUM)
    s = np.zeros(N_PHASE)
    for kp in range(n_periods):
        # ---------------- controller (theory §3.3), sampled at the period start
        if P[Param.dyno] > 0.5:
            theta = y[SwState.theta_m]
            omega = P[Param.omega_dyno]
        else:
            theta = G * (y[SwState.x_u] - y[SwState.x_s])
            omega = G * (y[SwState.v_u] - y[SwState.v_s])
        ring = int(ctrl[SwCtrl.ring_index])
        counter = int(ctrl[SwCtrl.counter])
        if counter % n_ctrl == 0:
            th_m = _quantise(theta, enc_q)
            if enc_q > 0.0:
                idx = SwCtrl.theta_ring + ring % win
                old = ctrl[idx]
                filled = ctrl[SwCtrl.filled]
                ctrl[idx] = th_m
                ctrl[SwCtrl.ring_index] = ring + 1
                if filled >= win:
                    om_m = (th_m - old) / (win * n_ctrl * T)
                else:
                    om_m = omega
                    ctrl[SwCtrl.filled] = filled + 1
            else:
                om_m = omega
            _phase_sines(npp * th_m, s)
            ja = y[SwState.j_a]
            jb = y[SwState.j_b]
            jc = -ja - jb
            # DSP measures motoring currents i_k = −j_k through the ADC
            ia = -_quantise(min(max(ja, -adc_r), adc_r), adc_q) if adc_q > 0 else -ja
            ib = -_quantise(min(max(jb, -adc_r), adc_r), adc_q) if adc_q > 0 else -jb
            ic = -_quantise(min(max(jc, -adc_r), adc_r), adc_q) if adc_q > 0 else -jc
            iq = (2.0 / 3.0) * (-ia * s[Phase.a] - ib * s[Phase.b] - ic * s[Phase.c])
            t_meas = 1.5 * npp * (Ke / npp) * iq
            t_ref = om_m * c_ref[kp] / (G * G)
            if limits:
                t_ref, ctrl[SwCtrl.torque_limited], ctrl[SwCtrl.charge_limited] = limit_reference(
                    P, t_ref, om_m, y[SwState.v_out]
                )
            # the inductor's mean current over the last period, for the controller's CCM branch: the period-start
            # current plus half the ripple (CCM: the current never returned to zero), else the DCM mean
            iL0 = y[SwState.i_L]
            d_prev = ctrl[SwCtrl.duty]
            vdc0 = y[SwState.v_dc]
            ipk = max(vdc0, 0.0) * d_prev * T * P[Param.inv_L_f]
            if iL0 > 0.0:
                iL_mean = iL0 + 0.5 * ipk
            else:
                vout = max(y[SwState.v_out], 0.0) + P[Param.V_f]
                d2 = min(d_prev * max(vdc0, 0.0) / vout, 1.0 - d_prev) if vout > 0.0 else 1.0 - d_prev
                iL_mean = 0.5 * (d_prev + d2) * ipk
            k_t, v_rip, i_ff = six_pulse_feedforward(P, s, math.cos(npp * th_m), om_m, t_ref)
            duty, ctrl[SwCtrl.integrator], ctrl[SwCtrl.v_filt], vflag, sflag = damping_controller(
                P,
                t_ref,
                t_meas,
                vdc0,
                y[SwState.v_out],
                iL_mean,
                y[SwState.q_store],
                ctrl[SwCtrl.integrator],
                ctrl[SwCtrl.v_filt],
                T * n_ctrl,
                ctrl[SwCtrl.current_limited],
                k_t,
                v_rip,
                i_ff,
            )
            if limits:
                ctrl[SwCtrl.voltage_limited] = vflag
                ctrl[SwCtrl.soc_limited] = sflag
            ctrl[SwCtrl.duty] = duty
            ctrl[SwCtrl.t_ref] = t_ref
            ctrl[SwCtrl.t_meas] = t_meas
        ctrl[SwCtrl.counter] = counter + 1
        duty = ctrl[SwCtrl.duty]
        # ---------------- record the period start
        r = rec[kp]
        record_start(
            r,
            t,
            y,
            omega,
            theta,
            y[SwState.v_dc],
            y[SwState.i_L],
            y[SwState.v_out],
            y[SwState.q_store],
            duty,
            ctrl[SwCtrl.t_ref],
            ctrl[SwCtrl.t_meas],
            g[kp],
        )
        r[Rec.j_a] = y[SwState.j_a]
        r[Rec.j_b] = y[SwState.j_b]
        r[Rec.j_c] = -y[SwState.j_a] - y[SwState.j_b]
        for i in range(N_PERIOD_SUM):
            per[i] = 0.0
        per[PeriodSum.i_L_max] = y[SwState.i_L]
        per[PeriodSum.i_L_min] = y[SwState.i_L]
        slope = (g[kp + 1] - g[kp]) / T
        t0 = t
        t_on = duty * T
        if limits:
            lr = lrec[kp]
            lr[LimRec.torque_limited] = ctrl[SwCtrl.torque_limited]
            lr[LimRec.charge_limited] = ctrl[SwCtrl.charge_limited]
            lr[LimRec.voltage_limited] = ctrl[SwCtrl.voltage_limited]
            lr[LimRec.soc_limited] = ctrl[SwCtrl.soc_limited]
            lr[LimRec.current_limited] = 0.0
        dcm = 0.0
        ctrl[SwCtrl.current_limited] = 0.0
        if t_on > 0.0:
            t, d1 = _segment(P, y, t, t_on / nsub, nsub, g[kp], slope, t0, 1.0, cond, E, per, work, i_cap)
            if d1 > 0.0:  # the switch turned off when i_L reached I_max (cycle-by-cycle current limit)
                t_on = t - t0
                lrec[kp, LimRec.current_limited] = 1.0
                ctrl[SwCtrl.current_limited] = 1.0
        if T - t_on > 0.0:
            t, d2 = _segment(P, y, t, (T - t_on) / nsub, nsub, g[kp], slope, t0, 0.0, cond, E, per, work, 0.0)
            dcm = d2
        t = t0 + T
        r[Rec.p_gen] = per[PeriodSum.p_gen] / T
        r[Rec.p_out] = per[PeriodSum.p_out] / T
        r[Rec.i_L_mean] = per[PeriodSum.i_L_mean] / T
        r[Rec.i_L_max] = per[PeriodSum.i_L_max]
        r[Rec.i_L_min] = per[PeriodSum.i_L_min]
        r[Rec.dcm] = dcm
        r[Rec.force_em] = per[PeriodSum.force_em] / T
        r[Rec.v_rel] = per[PeriodSum.v_rel] / T
        r[Rec.i_bat] = per[PeriodSum.i_bat] / T
        r[Rec.torque_act] = per[PeriodSum.torque_act] / T
        r[Rec.a_s] = per[PeriodSum.a_s] / T
        r[Rec.stroke] = per[PeriodSum.stroke] / T
        r[Rec.a_rel] = per[PeriodSum.a_rel] / T
        r[Rec.v_dc_mean] = per[PeriodSum.v_dc_mean] / T
        r[Rec.force_fric] = per[PeriodSum.force_fric] / T
    return t


@numba.njit(cache=True)
def _compiled_layout():
    """The layout fingerprint this module's cached kernels were compiled with."""
    return FINGERPRINT


def check_kernel_cache() -> bool:
    """Drop this module's cached kernels if they may predate the current slot layouts (once per
    process; :func:`~regensus.harvesting.layout.drop_stale_kernels`). Returns True if it did."""
    return drop_stale_kernels(globals(), _compiled_layout)
