"""State-space averaged model of the study-A chain, for long road runs (theory §3.2).

Averaged over a PWM period and over the rectifier's 60° sectors:

* rectifier (6-pulse average with commutation overlap): the DC side sees
  ``V_r = (3√3/π) K_e |ω|`` behind ``2 r_s + 2 R_d``, the lossless overlap
  drop ``R_c = (3/π) p |ω| L_s``, ``2 V_f`` and ``2 L_s``; ``I_dc ≥ 0``.
  Generator power ``P_M = (V_r − R_c I) I``, torque ``T_act = −sgn(ω)(k_r − k_c I) I``
  with ``k_r = 3√3 K_e/π``, ``k_c = 3 p L_s/π`` (no singularity at ω = 0).
* buck-boost: full-order averaged model in CCM (``L_f dī/dt = d v_dc − (1 − d) v_o − drops``,
  switch and diode currents ``d ī``, ``(1 − d) ī``); in DCM the reduced-order model
  (Erickson & Maksimović, *Fundamentals of Power Electronics*, ch. 11): peak
  ``i_pk = v_dc d T / L_f``, ``d2 = d v_dc / (v_o + V_f)``, switch current
  ``d i_pk / 2``, diode current from the power balance with the triangular-current
  conduction losses, and ``ī = (d + d2) i_pk / 2`` algebraic. DCM holds while
  ``d + d2 < 1`` and ``ī`` is below that value.
* store: ``C_out dv_o/dt = i_D − (v_o − V_oc)/R_bat``, integrated exactly over
  a step (its time constant ``R_bat C_out`` is shorter than a PWM period).

One midpoint step of 0.2 ms by default (two PWM periods); the controller runs
once per step on the averaged torque (no ADC or encoder quantisation here).

A semi-active law (:mod:`regensus.mechanics.control_laws`) may set the reference
instead of ``c_ref``: every ``n_update`` steps it is evaluated (its compiled twin
:func:`regensus.mechanics.nonlinear_kernel.law_damping`) on the last completed
step's measured motion — ``v_s``, ``v_u`` at that step's start and ``a_s`` at its
midpoint, with the averaged ``T_act`` in the screw force — the rule of the switched
model's last record row (theory §10.8), and held until the next update.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from regensus.harvesting import switched as sw

# slot layouts: regensus.harvesting.layout (the averaged state: mechanics as the switched model, then
# I_dc, v_dc, ī_L, v_o, q, θ; the record has the switched kernel's columns)
from regensus.harvesting.layout import (
    FINGERPRINT,
    N_AV_STATE,
    N_LIM,
    N_POWER,
    N_ROW_SUM,
    AvCtrl,
    AvState,
    Ledger,
    LimRec,
    Param,
    Power,
    Rec,
    RowSum,
    drop_stale_kernels,
)
from regensus.jit import announce_compiles
from regensus.mechanics.nonlinear_kernel import LAW_CODES, law_damping

announce_compiles()  # "compiling … (first run only)" on an interactive stderr

_K_R = 3.0 * math.sqrt(3.0) / math.pi  # 6-pulse average: V_r = k_r |ω|, k_r = (3√3/π) K_e
_K_C = 3.0 / math.pi  # commutation overlap: R_c = (3/π) p |ω| L_s
#: least duty of the averaged peak-current limit (see :func:`peak_limit_duty`)
MIN_LIMIT_DUTY = 1e-9

# slots of the law vector of :func:`run_averaged` (:func:`law_vector`): the law's code, gains, bounds [N·s/m]
# and update interval [steps]; then its state, carried from call to call: the damping it holds [N·s/m], the
# last completed step's v_s, v_u [m/s] (start) and a_s [m/s²] (midpoint), and the steps run so far
LAW_CODE, LAW_G1, LAW_G2, LAW_C_MIN, LAW_C_MAX, LAW_N_UPDATE = range(6)
LAW_C_NOW, LAW_V_S, LAW_V_U, LAW_A_S, LAW_STEP = range(6, 11)
N_LAW = 11


def law_vector(law, n_update: int = 1) -> np.ndarray:
    """The law vector of :func:`run_averaged`: ``law`` (a :class:`~regensus.mechanics.control_laws.DampingLaw`)
    evaluated every ``n_update`` steps (>= 1) from rest (its state zero, as the switched model's first sample)."""
    v = np.zeros(N_LAW)
    v[LAW_CODE] = LAW_CODES[law.law]
    v[LAW_G1], v[LAW_G2] = law.gains[0], law.gains[-1]
    v[LAW_C_MIN], v[LAW_C_MAX] = law.c_min, law.c_max
    v[LAW_N_UPDATE] = max(int(n_update), 1)
    return v


@numba.njit(cache=True, fastmath=True)
def _avg_rates(P, y, t, g0, slope, t0, duty, dy, pw, ccm):
    """Averaged derivatives (``dy[AvState.v_out]`` unused: v_o is advanced exactly) and powers ``pw`` of the
    quarter car with its chain: :func:`chain_rates` at the stroke's rotor speed, then the screw and the quarter
    car (:func:`~regensus.harvesting.switched.mechanics`)."""
    if P[Param.dyno] > 0.5:
        omega = P[Param.omega_dyno]
    else:
        omega = P[Param.G] * (y[AvState.v_u] - y[AvState.v_s])
    torque, p_gen = chain_rates(P, y, omega, duty, dy, pw, ccm)
    sw.mechanics(P, y, t, g0, slope, t0, torque, p_gen, omega, dy, pw, AvState.theta_m)


@numba.njit(cache=True, fastmath=True, inline="always")
def generator_torque(P, I, omega):
    """The 6-pulse average's torque ``T_act = −sgn(ω)(k_r − k_c I) I`` and generator power ``P_M = (k_r − k_c I)
    |ω| I`` at DC-side current ``I`` >= 0 [A] and rotor speed ``omega`` [rad/s]."""
    k = _K_R * P[Param.K_e] - _K_C * P[Param.p] * P[Param.L_s] * I
    sgn = 1.0 if omega >= 0.0 else -1.0
    return -sgn * k * I, k * abs(omega) * I


#: the converter's branches in :func:`chain_rates` (:func:`converter_mode`)
MODE_IDLE, MODE_DCM, MODE_CCM = 0, 1, 2


@numba.njit(cache=True, fastmath=True, inline="always")
def dcm_point(P, vdc, vo, d):
    """The reduced-order DCM model's operating point at DC-link ``vdc``, store ``vo`` and duty ``d``: the peak
    ``i_pk = v_dc d T / L_f``, ``1/(v_o + V_f)``, ``d2 = d v_dc / (v_o + V_f)`` and the DCM bound ``(d + d2) i_pk / 2``
    of the inductor's mean current."""
    VF = P[Param.V_f]
    ipk = max(vdc, 0.0) * d * P[Param.T_pwm] * P[Param.inv_L_f]
    inv_vo = 1.0 / (vo + VF) if vo + VF > 0.0 else 0.0
    d2 = d * max(vdc, 0.0) * inv_vo if vo + VF > 0.0 else 1.0
    return ipk, inv_vo, d2, 0.5 * (d + d2) * ipk


@numba.njit(cache=True, inline="always")
def converter_mode(d, vdc, iL, ccm, d2, i_dcm):
    """The converter's branch: :data:`MODE_IDLE` without input (zero duty or DC-link voltage), unless a CCM step
    left a current in the inductor (``ccm``), which drains through the freewheeling diode into the store (the CCM
    branch at d = 0; at v_dc = 0 the switch has nothing to draw, and C_in cannot be charged negative past the
    bridge's diodes); :data:`MODE_DCM` while ``d + d2 < 1`` and ``ī`` is below the DCM bound; else
    :data:`MODE_CCM`."""
    drain = (d <= 0.0 or vdc <= 0.0) and ccm and iL > 0.0
    if (d <= 0.0 or vdc <= 0.0) and not drain:
        return MODE_IDLE
    if not drain and d + d2 < 1.0 and iL <= i_dcm * (1.0 + 1e-9):
        return MODE_DCM
    return MODE_CCM


@numba.njit(cache=True, fastmath=True, inline="always")
def _dc_solve(P, I0, v0, L0, vo, aw, d, on, mode, dI_fixed, k):
    """The implicit midpoint's half increment ``δ = x_m − x_0`` of the DC side in one branch: ``(1 − kA) δ =
    k (A x_0 + b)``, ``k = h/2`` (:func:`implicit_half_step`); ``on`` the bridge conducts, ``mode`` the converter's
    branch; ``dI_fixed`` (when ``on`` is 2) the current's half increment given (the bridge stops within the step)."""
    kr = _K_R * P[Param.K_e]
    kc = _K_C * P[Param.p] * P[Param.L_s]
    VF = P[Param.V_f]
    RD = P[Param.R_d]
    r_dc = kc * aw + 2.0 * P[Param.r_s] + 2.0 * RD
    a11 = 0.0
    a12 = 0.0
    b1 = 0.0
    if on == 1:
        a11 = -0.5 * r_dc * P[Param.inv_L_s]
        a12 = -0.5 * P[Param.inv_L_s]
        b1 = 0.5 * (kr * aw - 2.0 * VF) * P[Param.inv_L_s]
    a21 = P[Param.inv_C_in]
    a22 = 0.0
    a23 = 0.0
    a32 = 0.0
    a33 = 0.0
    b3 = 0.0
    if mode == MODE_DCM:  # the switch's mean current d² T v_dc / (2 L_f) (v_dc > 0 in DCM)
        a22 = -0.5 * d * d * P[Param.T_pwm] * P[Param.inv_L_f] * P[Param.inv_C_in]
    elif mode == MODE_CCM:
        a23 = -d * P[Param.inv_C_in]
        a32 = d * P[Param.inv_L_f]
        a33 = -(d * P[Param.R_on] + (1.0 - d) * RD + P[Param.R_Lf]) * P[Param.inv_L_f]
        b3 = -(1.0 - d) * (vo + VF) * P[Param.inv_L_f]
    r2 = k * (a21 * I0 + a22 * v0 + a23 * L0)
    r3 = k * (a32 * v0 + a33 * L0 + b3)
    m22 = 1.0 - k * a22
    m23 = -k * a23
    m32 = -k * a32
    m33 = 1.0 - k * a33
    if on == 2:  # row 1 is δ_I = dI_fixed
        m11 = 1.0
        m12 = 0.0
        r1 = dI_fixed
    else:
        m11 = 1.0 - k * a11
        m12 = -k * a12
        r1 = k * (a11 * I0 + a12 * v0 + b1)
    # the tridiagonal system by elimination: row 1 from row 2, then row 2 from row 3
    f = -k * a21 / m11
    m22 -= f * m12
    r2 -= f * r1
    g = m32 / m22
    m33 -= g * m23
    r3 -= g * r2
    d3 = r3 / m33
    d2 = (r2 - m23 * d3) / m22
    d1 = (r1 - m12 * d2) / m11
    return d1, d2, d3


@numba.njit(cache=True, fastmath=True, inline="always")
def implicit_half_step(P, y, ym, omega, duty, ccm, h):
    """The DC side's midpoint ``x_m = (x_0 + x_1)/2`` of the implicit midpoint rule into ``ym``'s ``I_dc``,
    ``v_dc``, ``ī_L`` (theory §3.6), at the rotor speed ``omega`` [rad/s] of the mechanics' midpoint.

    Over a step the controller holds the duty and the store's voltage is held (then stepped exactly), so in a
    branch (bridge conducting or not; the converter idle, in DCM or CCM: :func:`converter_mode`) :func:`chain_rates`'
    DC side is linear, ``ẋ = A x + b`` with ``A`` tridiagonal in (``I_dc``, ``v_dc``, ``ī_L``):
    ``(1 − h A/2)(x_m − x_0) = (h/2)(A x_0 + b)``, solved exactly (:func:`_dc_solve`). The branch is the one
    :func:`chain_rates` takes at ``x_m`` (from the step's start's, re-solved until they agree, at most three
    times; at the DCM/CCM boundary they may not agree: there the step's energy is not exact, theory §3.6), so that :func:`chain_rates` at ``x_m`` gives ``x_1 − x_0 = h ẋ(x_m)``: the rule is A-stable (the C_in
    modes, up to ``d/√(L_f C_in)``, no longer bound the step) and conserves the linear system's quadratic energy,
    so the DC side's stored energy changes by ``h`` times the midpoint powers the ledger books. When the bridge's
    current would cross zero within the step it decays to zero over it (``I_m = I_0/2``).
    """
    aw = abs(omega)
    kr = _K_R * P[Param.K_e]
    kc = _K_C * P[Param.p] * P[Param.L_s]
    VF = P[Param.V_f]
    r_dc = kc * aw + 2.0 * P[Param.r_s] + 2.0 * P[Param.R_d]
    I0 = y[AvState.I_dc]
    v0 = y[AvState.v_dc]
    L0 = y[AvState.i_L]
    vo = y[AvState.v_out]
    d = duty
    k = 0.5 * h
    on = 1 if I0 > 0.0 or kr * aw - r_dc * I0 - 2.0 * VF - v0 > 0.0 else 0
    _, _, d2, i_dcm = dcm_point(P, v0, vo, d)
    mode = converter_mode(d, v0, L0, ccm, d2, i_dcm)
    Im = I0
    vm = v0
    Lm = L0
    for it in range(3):
        d1, dv, dl = _dc_solve(P, I0, v0, L0, vo, aw, d, on, mode, 0.0, k)
        if on == 1 and I0 + 2.0 * d1 < 0.0:  # the bridge's current reaches zero within the step
            on = 2
            d1, dv, dl = _dc_solve(P, I0, v0, L0, vo, aw, d, on, mode, -0.5 * I0, k)
        Im = max(I0 + d1, 0.0)
        vm = v0 + dv
        Lm = max(L0 + dl, 0.0)
        # the branches chain_rates takes at the midpoint
        on_m = 1 if Im > 0.0 or kr * aw - r_dc * Im - 2.0 * VF - vm > 0.0 else 0
        _, _, d2, i_dcm = dcm_point(P, vm, vo, d)
        mode_m = converter_mode(d, vm, Lm, ccm, d2, i_dcm)
        if it == 2 or (mode_m == mode and (on_m == 1) == (on >= 1)):
            break
        on = on_m
        mode = mode_m
    ym[AvState.I_dc] = Im
    ym[AvState.v_dc] = vm
    ym[AvState.i_L] = Lm


@numba.njit(cache=True, fastmath=True, inline="always")
def chain_rates(P, y, omega, duty, dy, pw, ccm):
    """The chain's averaged rates at rotor speed ``omega`` [rad/s]: the electrical slots of ``dy`` (``I_dc``,
    ``v_dc``, ``i_L``; ``v_out``, ``q_store`` 0: advanced exactly) and the electrical :class:`Power` channels;
    returns ``(T_act, P_M)``, which the screw turns into the force on the stroke
    (:func:`~regensus.harvesting.switched.screw_force`). Shared by the quarter car (:func:`_avg_rates`) and the
    vehicle's corners (:mod:`~regensus.harvesting.corners_chain`).

    The converter idles at zero duty or DC-link voltage, except that an inductor current left from a CCM
    step (``ccm``: the last step was in CCM, so ``ī`` is a current the inductor holds) decays through the
    freewheeling diode into the store (the CCM branch), as in the switched model. (Setting it to 0 lost
    ½ L_f ī² outside the ledger each time: under a law, whose reference drops to ``c_min`` every few
    milliseconds, a residual of 7.4 % instead of 0.24 % on li2019_rig, skyhook:2500, ISO C at 20 m/s.) After
    a DCM step ``ī`` is the period mean of a current that returns to zero every period, so nothing is left
    to drain and the idle branch applies.
    """
    aw = abs(omega)
    npp = P[Param.p]
    kr = _K_R * P[Param.K_e]
    kc = _K_C * npp * P[Param.L_s]
    I = y[AvState.I_dc]
    VF = P[Param.V_f]
    RD = P[Param.R_d]
    rs = P[Param.r_s]
    vdc = y[AvState.v_dc]
    drive = kr * aw - kc * aw * I - (2.0 * rs + 2.0 * RD) * I - 2.0 * VF - vdc
    if I <= 0.0 and drive <= 0.0:
        dI = 0.0
        I = 0.0
    else:
        dI = 0.5 * drive * P[Param.inv_L_s]
    torque, p_gen = generator_torque(P, I, omega)
    p_cu = 2.0 * rs * I * I
    p_dio = 2.0 * VF * I + 2.0 * RD * I * I
    # converter: full-order averaged model in CCM; in DCM the inductor current is algebraic
    # (reduced-order model): i_pk = v_dc d T / L_f, d2 from volt-second balance, i_D from the power balance
    iL = y[AvState.i_L]
    vo = y[AvState.v_out]
    d = duty
    ron = P[Param.R_on]
    rlf = P[Param.R_Lf]
    dcm = 0.0
    ipk, inv_vo, d2, i_dcm = dcm_point(P, vdc, vo, d)
    mode = converter_mode(d, vdc, iL, ccm, d2, i_dcm)
    if mode == MODE_IDLE:
        i_sw = 0.0
        i_d = 0.0
        dIL = 0.0
        i_dcm = 0.0
        dcm = 1.0
        p_sw = 0.0
        p_ind = rlf * iL * iL
        p_fw = 0.0
    elif mode == MODE_DCM:
        dcm = 1.0
        i_sw = 0.5 * d * ipk
        p_sw = ron * ipk * ipk * d / 3.0
        p_ind = rlf * ipk * ipk * (d + d2) / 3.0
        p_rd = RD * ipk * ipk * d2 / 3.0
        i_d = (vdc * i_sw - p_sw - p_ind - p_rd) * inv_vo
        if i_d < 0.0:
            i_d = 0.0
        p_fw = VF * i_d + p_rd
        dIL = 0.0  # the state is set to the algebraic DCM current after the step
    else:
        i_sw = d * iL
        i_d = (1.0 - d) * iL
        dIL = (d * (vdc - ron * iL) - (1.0 - d) * (vo + VF + RD * iL) - rlf * iL) * P[Param.inv_L_f]
        p_sw = ron * iL * iL * d
        p_ind = rlf * iL * iL
        p_fw = (VF * iL + RD * iL * iL) * (1.0 - d)
    dy[AvState.I_dc] = dI
    dy[AvState.v_dc] = (I - i_sw) * P[Param.inv_C_in]
    dy[AvState.i_L] = dIL
    dy[AvState.v_out] = 0.0
    dy[AvState.q_store] = 0.0
    pw[Power.generator] = p_gen
    pw[Power.copper] = p_cu
    pw[Power.rectifier_diodes] = p_dio
    pw[Power.switch] = p_sw
    pw[Power.inductor] = p_ind
    pw[Power.freewheel_diode] = p_fw
    pw[Power.torque_act] = torque
    pw[Power.i_diode] = i_d
    pw[Power.dcm] = dcm
    pw[Power.i_pk] = ipk
    pw[Power.i_dcm] = i_dcm if dcm > 0.0 else -1.0
    return torque, p_gen


@numba.njit(cache=True, inline="always")
def _store_step(P, vo, i_d, q, e, f):
    """Exact step of ``C_out dv/dt = i_D − (v − V_oc(q))/R_bat`` with i_D held over the step.

    ``e = exp(−h/τ)``, ``f = (τ/h)(1 − e)``, ``τ = R_bat C_out``; ``V_oc(q)`` (the OCV table, or
    ``V_oc + q/C_sc``) is held at the step's start; returns (v_o, mean i_bat, V_oc).
    """
    R = P[Param.R_bat]
    voc = sw.open_circuit_voltage(P, q)
    target = voc + R * i_d
    v_new = target + (vo - target) * e
    v_mean = target + (vo - target) * f
    return v_new, (v_mean - voc) / R, voc


@numba.njit(cache=True)
def peak_limit_duty(P, iL, vdc):
    """Largest duty [-] whose peak inductor current stays at ``I_max``: the averaged form of the cycle-by-cycle
    limit. The peak is ``max(ΔI, ī + ΔI/2)`` (DCM, CCM), ``ΔI = v_dc d T_pwm / L_f``, so
    ``d <= min(L_f I_max / (v_dc T), 2 L_f (I_max − ī) / (v_dc T))``."""
    if vdc <= 0.0:
        return 1.0
    k = P[Param.L_f] / (vdc * P[Param.T_pwm])
    imax = P[Param.I_max]
    d = min(k * imax, 2.0 * k * (imax - iL))
    # at least MIN_LIMIT_DUTY (kept so that the limited runs stay as they were; ī above I_max decays through
    # the freewheeling diode, the CCM branch, at any duty as it does in the switched model)
    return d if d > MIN_LIMIT_DUTY else MIN_LIMIT_DUTY


@numba.njit(cache=True, inline="always")
def law_reference(law, code, n_update, v_s, v_u):
    """The damping [N·s/m] a law vector (:func:`law_vector`) holds this step: its law evaluated every ``n_update``
    steps on the last completed step's motion (held between), then this step's start ``v_s``, ``v_u`` [m/s]
    kept for the next evaluation (its ``a_s`` is set after the step)."""
    k = int(law[LAW_STEP])
    if k % n_update == 0:
        law[LAW_C_NOW] = law_damping(
            code,
            law[LAW_G1],
            law[LAW_G2],
            law[LAW_C_MIN],
            law[LAW_C_MAX],
            law[LAW_V_S],
            law[LAW_V_U],
            law[LAW_A_S],
        )
    law[LAW_STEP] = k + 1
    law[LAW_V_S] = v_s
    law[LAW_V_U] = v_u
    return law[LAW_C_NOW]


@numba.njit(cache=True, inline="always")
def controller_step(P, y, ctrl, omega, c_now, t_meas, h, limits, lim):
    """The damping controller once per step on the averaged torque ``t_meas`` of the previous step: the torque
    reference ``ω c / G²`` (after the limits when ``limits``, their flags in ``lim``) and the duty, the
    cycle-by-cycle current limit as :func:`peak_limit_duty`. Returns ``(duty, T_ref)``."""
    G = P[Param.G]
    t_ref = omega * c_now / (G * G)
    if limits:
        t_ref, lim[LimRec.torque_limited], lim[LimRec.charge_limited] = sw.limit_reference(
            P, t_ref, omega, y[AvState.v_out]
        )
    duty, ctrl[AvCtrl.integrator], ctrl[AvCtrl.v_filt], vflag, sflag = sw.damping_controller(
        P,
        t_ref,
        t_meas,
        y[AvState.v_dc],
        y[AvState.v_out],
        y[AvState.i_L],
        y[AvState.q_store],
        ctrl[AvCtrl.integrator],
        ctrl[AvCtrl.v_filt],
        h,
        ctrl[AvCtrl.current_limited],
        _K_R * P[Param.K_e],  # the 6-pulse average: no ripple terms (sw.six_pulse_feedforward)
        0.0,
        0.0,
    )
    if limits:
        lim[LimRec.voltage_limited] = vflag
        lim[LimRec.soc_limited] = sflag
        lim[LimRec.current_limited] = 0.0
        ctrl[AvCtrl.current_limited] = 0.0
        if P[Param.I_max] > 0.0 and duty > 0.0:
            d_cap = peak_limit_duty(P, y[AvState.i_L], y[AvState.v_dc])
            if d_cap < duty:
                duty = d_cap
                lim[LimRec.current_limited] = 1.0
                ctrl[AvCtrl.current_limited] = 1.0
    return duty, t_ref


@numba.njit(cache=True, inline="always")
def half_step(y, dy, ym, h):
    """``ym = y + h/2 dy``, the rectifier's and the inductor's currents kept >= 0 (the midpoint state)."""
    for i in range(N_AV_STATE):
        ym[i] = y[i] + 0.5 * h * dy[i]
    if ym[AvState.I_dc] < 0.0:
        ym[AvState.I_dc] = 0.0
    if ym[AvState.i_L] < 0.0:
        ym[AvState.i_L] = 0.0


@numba.njit(cache=True, inline="always")
def dc_full_step(y, dy2, h, pw):
    """``y += h dy2`` (midpoint rates), the currents kept >= 0 and the DCM inductor current algebraic: the full
    step but for the store (:func:`full_step`, or a store the vehicle's corners share)."""
    for i in range(N_AV_STATE):
        y[i] += h * dy2[i]
    if y[AvState.I_dc] < 0.0:
        y[AvState.I_dc] = 0.0
    if pw[Power.i_dcm] >= 0.0:
        y[AvState.i_L] = pw[Power.i_dcm]  # DCM: algebraic inductor current
    if y[AvState.i_L] < 0.0:
        y[AvState.i_L] = 0.0


@numba.njit(cache=True, inline="always")
def full_step(P, y, dy2, pw, h, e_store, f_store):
    """``y += h dy2`` (midpoint rates), the currents kept >= 0, the DCM inductor current algebraic, and the store
    stepped exactly (:func:`_store_step`); writes the store's power channels and returns the mean ``i_bat`` [A]."""
    dc_full_step(y, dy2, h, pw)
    vo_new, i_bat, voc = _store_step(P, y[AvState.v_out], pw[Power.i_diode], y[AvState.q_store], e_store, f_store)
    y[AvState.v_out] = vo_new
    y[AvState.q_store] += i_bat * h
    pw[Power.store_resistance] = P[Param.R_bat] * i_bat * i_bat
    pw[Power.store] = voc * i_bat
    pw[Power.p_out] = (voc + P[Param.R_bat] * i_bat) * i_bat
    return i_bat


@numba.njit(cache=True, inline="always")
def shared_store_step(P, vo, i_total, q, e, f):
    """The store the vehicle's corners share, stepped exactly: :func:`_store_step` with the EMDs' diode currents
    summed (``e``, ``f`` from ``τ = R_bat Σ C_out``); returns (v_o, mean i_bat, V_oc)."""
    return _store_step(P, vo, i_total, q, e, f)


@numba.njit(cache=True, inline="always")
def accumulate(E, acc, pw, ym, i_bat, h):
    """The step's ledger terms into ``E`` (no load resistor here: the last term) and its record sums into ``acc``
    (:class:`~regensus.harvesting.layout.RowSum`; the stroke and its rate from the midpoint state ``ym``)."""
    for k in range(Ledger.load_resistor):
        E[k] += pw[k] * h
    acc[RowSum.p_gen] += pw[Power.generator]
    acc[RowSum.p_out] += pw[Power.p_out]
    acc[RowSum.i_L_mean] += ym[AvState.i_L]
    acc[RowSum.force_em] += pw[Power.force_em]
    acc[RowSum.v_rel] += ym[AvState.v_u] - ym[AvState.v_s]
    acc[RowSum.torque_act] += pw[Power.torque_act]
    acc[RowSum.a_s] += pw[Power.a_s]
    acc[RowSum.i_bat] += i_bat
    acc[RowSum.dcm] += pw[Power.dcm]
    acc[RowSum.stroke] += ym[AvState.x_u] - ym[AvState.x_s]
    acc[RowSum.a_rel] += pw[Power.a_rel]
    acc[RowSum.i_pk] += pw[Power.i_pk]
    acc[RowSum.v_dc_mean] += ym[AvState.v_dc]
    acc[RowSum.force_fric] += pw[Power.force_fric]


@numba.njit(cache=True, inline="always")
def close_row(r, acc, inv):
    """A record row's means from its sums ``acc`` over its steps (``inv``: 1 / their number)."""
    r[Rec.p_gen] = acc[RowSum.p_gen] * inv
    r[Rec.p_out] = acc[RowSum.p_out] * inv
    r[Rec.i_L_mean] = acc[RowSum.i_L_mean] * inv
    dcm = acc[RowSum.dcm] * inv > 0.5
    # ripple from the averaged operating point: CCM ī ± ΔI/2 (ΔI = v_dc d T_pwm / L_f), DCM i_pk and 0
    ripple = acc[RowSum.i_pk] * inv
    r[Rec.i_L_max] = ripple if dcm else r[Rec.i_L_mean] + 0.5 * ripple
    r[Rec.i_L_min] = 0.0 if dcm else r[Rec.i_L_mean] - 0.5 * ripple
    r[Rec.dcm] = 1.0 if dcm else 0.0
    r[Rec.force_em] = acc[RowSum.force_em] * inv
    r[Rec.v_rel] = acc[RowSum.v_rel] * inv
    r[Rec.i_bat] = acc[RowSum.i_bat] * inv
    r[Rec.torque_act] = acc[RowSum.torque_act] * inv
    r[Rec.a_s] = acc[RowSum.a_s] * inv
    r[Rec.stroke] = acc[RowSum.stroke] * inv
    r[Rec.a_rel] = acc[RowSum.a_rel] * inv
    r[Rec.v_dc_mean] = acc[RowSum.v_dc_mean] * inv
    r[Rec.force_fric] = acc[RowSum.force_fric] * inv


@numba.njit(cache=True, fastmath=True)
def run_averaged(P, y, ctrl, t, n_steps, g, c_ref, E, rec, lrec, h, rec_every, law):
    """Advance ``n_steps`` midpoint steps of ``h`` [s] (the controller runs once per step).

    g (n_steps + 1,): road at the step boundaries [m]; c_ref (n_steps,): reference
    c_eq [N·s/m], unless ``law`` is a law vector (:func:`law_vector`, its state updated), whose law then sets
    it (``law`` None: the reference; numba compiles each case apart, the references' code as before);
    ctrl: the controller state (:class:`~regensus.harvesting.layout.AvCtrl`);
    one row of ``rec`` (the switched kernel's columns, :class:`~regensus.harvesting.layout.Rec`)
    per ``rec_every`` steps: states at the row's start, means over its steps; with a limit set
    (:func:`~regensus.harvesting.switched.has_limits`) one row of ``lrec``
    (:class:`~regensus.harvesting.layout.LimRec`, the fraction of the row's steps each limit acted) too.
    The step's pieces :func:`law_reference`, :func:`half_step`, :func:`accumulate` and :func:`close_row` are the
    vehicle's corners' too; the controller and the full step are written out here as :func:`controller_step` and
    :func:`full_step` give them to the corners (the same operations: the one-corner vehicle reproduces this kernel
    to 1e-12, tests/test_corners_chain.py), because numba's inliner made this loop 40 % slower with them
    (li2019_rig, ISO C at 20 m/s, 10 s: 38 ms against 27 ms of kernel time).
    """
    G = P[Param.G]
    dy = np.zeros(N_AV_STATE)
    dy2 = np.zeros(N_AV_STATE)
    ym = np.zeros(N_AV_STATE)
    pw = np.zeros(N_POWER)
    pw[Power.dcm] = ctrl[AvCtrl.dcm]  # the mode of the step before this call: a run in blocks steps as one call
    acc = np.zeros(N_ROW_SUM)
    row = -1
    tau = P[Param.R_bat] * P[Param.C_out]
    e_store = math.exp(-h / tau)
    f_store = tau / h * (1.0 - e_store)
    limits = sw.has_limits(P)
    lim = np.zeros(N_LIM)  # this step's limit flags
    lim_acc = np.zeros(N_LIM)  # their sums over the row
    if law is not None:
        code = int(law[LAW_CODE])
        n_update = int(law[LAW_N_UPDATE])
    for kp in range(n_steps):
        if P[Param.dyno] > 0.5:
            omega = P[Param.omega_dyno]
            theta = y[AvState.theta_m]
        else:
            omega = G * (y[AvState.v_u] - y[AvState.v_s])
            theta = G * (y[AvState.x_u] - y[AvState.x_s])
        # controller on the averaged torque of the previous step
        t_meas = ctrl[AvCtrl.t_meas]
        if law is not None:  # the law on the last completed step's motion, every n_update steps (held between)
            c_now = law_reference(law, code, n_update, y[AvState.v_s], y[AvState.v_u])
        else:
            c_now = c_ref[kp]
        t_ref = omega * c_now / (G * G)
        if limits:
            t_ref, lim[LimRec.torque_limited], lim[LimRec.charge_limited] = sw.limit_reference(
                P, t_ref, omega, y[AvState.v_out]
            )
        duty, ctrl[AvCtrl.integrator], ctrl[AvCtrl.v_filt], vflag, sflag = sw.damping_controller(
            P,
            t_ref,
            t_meas,
            y[AvState.v_dc],
            y[AvState.v_out],
            y[AvState.i_L],
            y[AvState.q_store],
            ctrl[AvCtrl.integrator],
            ctrl[AvCtrl.v_filt],
            h,
            ctrl[AvCtrl.current_limited],
            _K_R * P[Param.K_e],  # the 6-pulse average: no ripple terms (sw.six_pulse_feedforward)
            0.0,
            0.0,
        )
        if limits:
            lim[LimRec.voltage_limited] = vflag
            lim[LimRec.soc_limited] = sflag
            lim[LimRec.current_limited] = 0.0
            ctrl[AvCtrl.current_limited] = 0.0
            if P[Param.I_max] > 0.0 and duty > 0.0:
                d_cap = peak_limit_duty(P, y[AvState.i_L], y[AvState.v_dc])
                if d_cap < duty:
                    duty = d_cap
                    lim[LimRec.current_limited] = 1.0
                    ctrl[AvCtrl.current_limited] = 1.0
        if kp % rec_every == 0:
            row += 1
            sw.record_start(
                rec[row],
                t,
                y,
                omega,
                theta,
                y[AvState.v_dc],
                y[AvState.i_L],
                y[AvState.v_out],
                y[AvState.q_store],
                duty,
                t_ref,
                t_meas,
                g[kp],
            )
            acc[:] = 0.0
        slope = (g[kp + 1] - g[kp]) / h
        ccm = pw[Power.dcm] < 0.5  # the last step's mode (pw holds its midpoint channels)
        _avg_rates(P, y, t, g[kp], slope, t, duty, dy, pw, ccm)
        half_step(y, dy, ym, h)
        _avg_rates(P, ym, t + 0.5 * h, g[kp], slope, t, duty, dy2, pw, ccm)
        for i in range(N_AV_STATE):
            y[i] += h * dy2[i]
        if y[AvState.I_dc] < 0.0:
            y[AvState.I_dc] = 0.0
        if pw[Power.i_dcm] >= 0.0:
            y[AvState.i_L] = pw[Power.i_dcm]  # DCM: algebraic inductor current
        if y[AvState.i_L] < 0.0:
            y[AvState.i_L] = 0.0
        vo_new, i_bat, voc = _store_step(P, y[AvState.v_out], pw[Power.i_diode], y[AvState.q_store], e_store, f_store)
        y[AvState.v_out] = vo_new
        y[AvState.q_store] += i_bat * h
        pw[Power.store_resistance] = P[Param.R_bat] * i_bat * i_bat
        pw[Power.store] = voc * i_bat
        pw[Power.p_out] = (voc + P[Param.R_bat] * i_bat) * i_bat
        ctrl[AvCtrl.t_meas] = pw[Power.torque_act]
        ctrl[AvCtrl.dcm] = pw[Power.dcm]
        if law is not None:
            law[LAW_A_S] = pw[Power.a_s]
        accumulate(E, acc, pw, ym, i_bat, h)
        if limits:
            for k in range(N_LIM):
                lim_acc[k] += lim[k]
        t += h
        if kp % rec_every == rec_every - 1 or kp == n_steps - 1:
            inv = 1.0 / (kp % rec_every + 1)
            close_row(rec[row], acc, inv)
            if limits:
                for k in range(N_LIM):
                    lrec[row, k] = lim_acc[k] * inv
                    lim_acc[k] = 0.0
    return t


@numba.njit(cache=True)
def _compiled_layout():
    """The layout fingerprint this module's cached kernels were compiled with."""
    return FINGERPRINT


def check_kernel_cache() -> bool:
    """Drop this module's cached kernels if they may predate the current slot layouts (once per
    process; :func:`~regensus.harvesting.layout.drop_stale_kernels`). Returns True if it did."""
    return drop_stale_kernels(globals(), _compiled_layout)
