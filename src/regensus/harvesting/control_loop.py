"""The damping controller's design: its gain rule, its small-signal model and the dead zone's error floor
(theory §3.3, §10.6).

The controller itself runs in the compiled kernels (:func:`regensus.harvesting.switched.damping_controller`,
called by both fidelities); this module gives its default gains and DC-link filter from ``L_s``, ``C_in`` and
``f_pwm``, the averaged converter's linearisation around an operating point (for loop-gain Bode plots), and the
part of the RMS tracking error the diode bridge's dead zone forces.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from regensus.parameters.electrical import ElectricalParameters

#: the rectifier's mean torque per DC ampere over K_e, k_r = (3√3/π) K_e (the kernels' K_RECT)
K_RECT = 3.0 * math.sqrt(3.0) / math.pi
#: integral gain as a share of the L_s–C_in resonance's damping rate ζ₀ω₀ (gain margin 1/share at ω₀, theory §3.3)
INTEGRAL_SHARE = 1.0
#: proportional gain of the rule [A/A]: the largest (0.1 steps) whose linear loop keeps GM >= 2, PM >= 45° on li2019_rig
PROPORTIONAL_GAIN = 0.7
#: loop crossover at most f_pwm / this (the sample-and-hold's delay ≈ 1.5 T_pwm costs ≤ 360°·1.5/this of phase)
PWM_BANDWIDTH_RATIO = 20.0
#: DC-link filter corner ω_v as a share of the resonance ω₀ (the converter acts as a resistor above it)
FILTER_SHARE = 1.0 / 3.0


@dataclass(frozen=True)
class LoopDesign:
    """The rule's values for one chain (theory §3.3)."""

    omega_0: float  #: L_s–C_in resonance 1/√(2 L_s C_in) [rad/s]
    zeta_0: float  #: its damping by the bridge's resistance, (r_s + R_d) √(C_in / (2 L_s)) [-]
    K_p: float  #: proportional gain [A/A]
    K_i: float  #: integral gain [1/s]
    omega_v: float  #: DC-link filter corner [rad/s]

    def describe(self) -> str:
        return (
            f"ω₀ = 1/√(2 L_s C_in) = {self.omega_0:.4g} rad/s ({self.omega_0 / (2 * math.pi):.4g} Hz), ζ₀ = "
            f"{self.zeta_0:.3g}; K_i = min(ζ₀ω₀, 2π f_pwm/{PWM_BANDWIDTH_RATIO:g}) = {self.K_i:.4g} 1/s, "
            f"K_p = {self.K_p:g}, ω_v = ω₀/3 = {self.omega_v:.4g} rad/s"
        )


def loop_design(el: ElectricalParameters) -> LoopDesign:
    """The controller's gains and filter from ``L_s``, ``C_in`` and ``f_pwm`` (theory §3.3, the rule).

    With the converter's conductance scheduled by the DC-link voltage, the plant from the converter's current
    command to the generator's current is the L_s–C_in filter ``1/(2 L_s C_in s² + 2 (r_s + R_d) C_in s + 1)``
    (resistive load aside), whose resonance ``ω₀`` peaks at ``1/(2ζ₀)``. An integral loop ``K_i/s`` crosses over
    at ``K_i`` and meets the resonance's −180° with the gain ``K_i/(2ζ₀ω₀)``: ``K_i = ζ₀ω₀ = (r_s + R_d)/(2 L_s)``
    leaves a gain margin of 2 (6 dB), independent of C_in; the crossover is kept below ``f_pwm/20`` for the
    sample delay. ``ω_v = ω₀/3``: the converter acts as a resistor across the resonance.
    """
    omega_0 = 1.0 / math.sqrt(2.0 * el.L_s * el.C_in)
    zeta_0 = (el.r_s + el.R_d) * math.sqrt(el.C_in / (2.0 * el.L_s))
    k_i = min(INTEGRAL_SHARE * zeta_0 * omega_0, 2.0 * math.pi * el.f_pwm / PWM_BANDWIDTH_RATIO)
    return LoopDesign(omega_0, zeta_0, PROPORTIONAL_GAIN, k_i, FILTER_SHARE * omega_0)


def controller_gains(el: ElectricalParameters) -> tuple[float, float, float]:
    """``(K_p, K_i, ω_v)`` the kernels run with: the electrical parameters' K_p and K_i where set, else the rule's
    (:func:`loop_design`)."""
    d = loop_design(el)
    return (d.K_p if el.K_p is None else el.K_p, d.K_i if el.K_i is None else el.K_i, d.omega_v)


def lowest_dc_link(el: ElectricalParameters, omega, v_store) -> np.ndarray:
    """The lowest DC-link voltage [V] the converter can hold at the rotor speed ``omega`` [rad/s], at its highest
    duty. Below ``v_min = (v_o + V_f)(1 − duty_max)/duty_max`` (``v_store`` [V] the store's terminal voltage v_o;
    1.41 V on li2019_rig's 12 V battery at duty_max 0.9) it runs in DCM, an input conductance of at most
    ``g_max = duty_max² T/(2 L_f)``, so the bridge's EMF ``E = k_r|ω| − 2 V_f`` behind ``R = 2 r_s + 2 R_d + k_c|ω|``
    settles at ``v* = E/(1 + R g_max)``; at ``v_min`` CCM may draw any current. Returns ``min(v*, v_min)``."""
    v_min = (np.maximum(np.asarray(v_store, float), 0.0) + el.V_f) * (1.0 - el.duty_max) / el.duty_max
    w = np.abs(np.asarray(omega, float))
    e = np.maximum(K_RECT * el.K_e * w - 2.0 * el.V_f, 0.0)
    r = 2.0 * el.r_s + 2.0 * el.R_d + 3.0 * el.p * el.L_s / math.pi * w
    g_max = el.duty_max**2 / (2.0 * el.L_f * el.f_pwm)
    return np.minimum(e / (1.0 + r * g_max), v_min)


def bridge_torque_capacity(el: ElectricalParameters, omega, v_link=0.0) -> np.ndarray:
    """The largest braking torque [N·m] the diode bridge can give at the rotor speed ``omega`` [rad/s] with the DC
    link held at ``v_link`` [V]: its DC current ``I = (k_r|ω| − 2 V_f − v_link)⁺ / (2 r_s + 2 R_d + k_c|ω|)`` times
    the torque per ampere ``k_r − k_c I`` (the 6-pulse average, ``k_r = (3√3/π) K_e``, ``k_c = 3 p L_s/π``;
    theory §8.7), at most the torque's maximum ``k_r²/(4 k_c)`` at ``I = k_r/(2 k_c)``. Zero in the dead zone ``k_r|ω| < 2 V_f + v_link``, where the bridge conducts nothing."""
    w = np.abs(np.asarray(omega, float))
    kr = K_RECT * el.K_e
    kc = 3.0 * el.p * el.L_s / math.pi
    i_sc = np.maximum(kr * w - 2.0 * el.V_f - np.asarray(v_link, float), 0.0) / (2.0 * el.r_s + 2.0 * el.R_d + kc * w)
    if kc > 0:  # past I = k_r/(2 k_c) the commutation overlap lowers the torque: a smaller current gives more
        i_sc = np.minimum(i_sc, kr / (2.0 * kc))
    return (kr - kc * i_sc) * i_sc


#: current levels of the floor's dynamic programme (:func:`tracking_floor`), from 0 to the current of the reference's
#: peak: a path between two levels costs at most half a level (1/8000 of the peak) more, and the grid's upward rounding
#: adds at most one level per row to the current's rise (on li2019_rig, ISO C, skyhook:2500: < 1 mA per 0.1 ms row,
#: against a rise of ~1000 A/s; the floor moves by < 1e-3 between 2000 and 8000 levels)
FLOOR_LEVELS = 4000


@numba.njit(cache=True)
def _rise_limited_floor(t_ref, sign, a_rise, b_rise, cap, dt, kr, kc, l2, i_top, n_levels):
    """Least ∫(|T_ref| − s T)² dt over every bridge-current path I(t) on ``n_levels`` levels in [0, i_top] that
    rises at most as ``2 L_s dI/dt = a − b I`` (``a_rise``, ``b_rise`` per row, the current clamped at 0 by the
    diodes), falls at will and gives at most the torque ``cap`` in each row; ``sign`` (±1) is +1 where the
    reference brakes in the sense of the rotor's speed. Backward dynamic programme: the value of the level reached
    at each row's end, a running minimum over the levels below the highest reachable one (the reachable level
    rounded up: the grid errs on the generous side), from any current at the window's start."""
    n = t_ref.size
    d_i = i_top / (n_levels - 1)
    value = np.zeros(n_levels)
    best_below = np.zeros(n_levels)
    for k in range(n - 1, -1, -1):
        m = np.inf
        for j in range(n_levels):
            i = j * d_i
            torque = (kr - kc * i) * i
            if torque > cap[k] * (1.0 + 1e-12) and j > 0:
                f = np.inf
            else:
                e = t_ref[k] - sign[k] * torque
                f = e * e * dt[k] + value[j]
            if f < m:
                m = f
            best_below[j] = m
        b = b_rise[k]
        decay = math.exp(-b * dt[k] / l2)
        i_inf = a_rise[k] / b
        for j in range(n_levels):
            up = i_inf + (j * d_i - i_inf) * decay
            if up < 0.0:
                up = 0.0
            jj = int(math.ceil(up / d_i - 1e-9))
            value[j] = best_below[jj if jj < n_levels else n_levels - 1]
    return np.min(value)  # any current at the window's start


def tracking_floor(result, el: ElectricalParameters, rise: bool = True) -> float | None:
    """The part of the relative RMS tracking error [-] the bridge and the converter force, from the run's speed
    (the EMF's waveform ``K_e ω``), its store voltage and its reference, independent of the controller (theory
    §10.6). Three physical limits:

    * the **capacity** ``T_cap`` (:func:`bridge_torque_capacity` with the DC link at the converter's
      :func:`lowest_dc_link`): no torque at all in the dead zone near zero stroke velocity, where the bridge's EMF
      is below ``2 V_f``, and at most ``T_cap`` elsewhere;
    * **passivity**: the bridge only brakes, its torque has the sign of ``ω``; a reference of the other sign
      (the encoder speed's lag at a reversal) is missed by at least its magnitude;
    * (``rise``) the bridge current's **rise through the inductance**: ``2 L_s dI/dt <= k_r|ω| − 2V_f −
      (2r_s + 2R_d + k_c|ω|) I`` with the DC link at 0 V (the most it can be discharged), falling at will.

    Returns ``sqrt(min ∫ e² dt / ∫ dt) / RMS(T_ref)`` over the averaging window, the minimum over every bridge
    current path obeying the three (a dynamic programme, :func:`_rise_limited_floor`); ``rise=False``: the static
    floor ``RMS((|T_ref| − T_cap)⁺)/RMS(T_ref)`` (passivity counted too). None when the reference is zero."""
    ref, _ = result.torque_tracking_error()
    m = result.window_rows
    w = result.signals["omega"]
    v_o = result.signals.get("v_out")
    if v_o is None:
        v_o = np.full(w.shape, el.V_oc)
    if result.fidelity == "averaged" and w.size > 1:  # paired as the reference: at the row's middle
        w = 0.5 * (w + np.append(w[1:], w[-1]))
    w = w[m]
    rms_ref = float(np.sqrt(np.mean(ref * ref))) if ref.size else 0.0
    if rms_ref <= 0.0:
        return None
    cap = bridge_torque_capacity(el, w, lowest_dc_link(el, w, v_o[m]))
    sign = np.where(ref * w < 0.0, -1.0, 1.0)  # -1: the reference asks for a driving torque
    t_ref = np.abs(ref)
    if not rise:
        short = np.where(sign > 0, np.maximum(t_ref - cap, 0.0), t_ref)
        return float(np.sqrt(np.mean(short * short))) / rms_ref
    t = result.signals["t_s"][m]
    dt = np.diff(t, append=t[-1] + (t[-1] - t[-2] if t.size > 1 else 0.0))
    kr = K_RECT * el.K_e
    kc = 3.0 * el.p * el.L_s / math.pi
    aw = np.abs(w)
    i_cap = np.maximum(kr * aw - 2.0 * el.V_f, 0.0) / (2.0 * el.r_s + 2.0 * el.R_d + kc * aw)
    # the levels span the currents the reference can use: up to its largest torque's current (a path above it only
    # adds error), at most the capacity's (2 V_f at 0 V on the link) and the torque's maximum at k_r/(2 k_c)
    t_peak = float(np.max(t_ref))
    i_top = kr / (2.0 * kc) if kc > 0 else float(np.max(i_cap))
    if kc > 0 and t_peak < kr * kr / (4.0 * kc):
        i_top = (kr - math.sqrt(kr * kr - 4.0 * kc * t_peak)) / (2.0 * kc)
    elif kc <= 0:
        i_top = t_peak / kr
    i_top = max(min(i_top, float(np.max(i_cap))), 1e-12)
    total = _rise_limited_floor(
        t_ref,
        sign,
        kr * aw - 2.0 * el.V_f,
        2.0 * el.r_s + 2.0 * el.R_d + kc * aw,
        cap,
        dt,
        kr,
        kc,
        2.0 * el.L_s,
        i_top,
        FLOOR_LEVELS,
    )
    return math.sqrt(total / float(np.sum(dt))) / rms_ref


@dataclass(frozen=True)
class OperatingPoint:
    """The averaged chain at a constant rotor speed under a constant reference (theory §3.3)."""

    omega: float  #: rotor speed [rad/s]
    i_dc: float  #: generator (bridge DC) current I₀ [A]
    v_dc: float  #: DC-link voltage v₀ [V]
    r_dc: float  #: the bridge's DC-side resistance 2 r_s + 2 R_d + k_c ω [Ω]
    conductance: float  #: the converter's conductance g₀ = I₀ / v₀ [S]


def operating_point(el: ElectricalParameters, lead: float, omega: float, c_ref: float) -> OperatingPoint:
    """The averaged chain's steady state at rotor speed ``omega`` [rad/s] under the reference ``c_ref`` [N·s/m]
    (ball-screw lead ``lead`` [m/rev]): ``T_ref = c_ref ω / G²``, ``(k_r − k_c I₀) I₀ = T_ref``,
    ``v₀ = k_r ω − 2 V_f − (2 r_s + 2 R_d + k_c ω) I₀``."""
    G = 2.0 * math.pi / lead
    kr = K_RECT * el.K_e
    kc = 3.0 * el.p * el.L_s / math.pi
    t_ref = c_ref * abs(omega) / G**2
    disc = kr * kr - 4.0 * kc * t_ref
    i0 = (kr - math.sqrt(disc)) / (2.0 * kc) if kc > 0 and disc >= 0 else t_ref / kr
    r_dc = 2.0 * el.r_s + 2.0 * el.R_d + kc * abs(omega)
    v0 = kr * abs(omega) - 2.0 * el.V_f - r_dc * i0
    if v0 <= 0.0:
        raise ValueError(f"the bridge cannot carry {i0:.3g} A at {omega:g} rad/s: no operating point")
    return OperatingPoint(float(omega), i0, v0, r_dc, i0 / v0)


def plant_state_space(el: ElectricalParameters, op: OperatingPoint, delay_s: float | None = None):
    """The averaged converter's small-signal model around ``op``, from the controller's correction ``u`` [A]
    (added to the converter's current command) to the measured generator current ``ΔI_g`` [A], as a
    python-control system (theory §3.3):

        2 L_s dΔI/dt = −R ΔI − Δv,   C_in dΔv/dt = ΔI − Δi_sw,   Δi_sw = u + g₀ (Δv − Δv_f),
        dΔv_f/dt = ω_v (Δv − Δv_f),   ΔI_g = (1 − 2 k_c I₀ / k_r) ΔI

    (the conductance schedule ``i_sw = (i_cmd / v_f) v``), times a first-order Padé delay of ``delay_s``
    (default 1.5 T_pwm: the sample at the period start and the duty held over it)."""
    import control

    _, _, omega_v = controller_gains(el)
    kr = K_RECT * el.K_e
    kc = 3.0 * el.p * el.L_s / math.pi
    L2 = 2.0 * el.L_s
    g0 = op.conductance
    A = np.array(
        [
            [-op.r_dc / L2, -1.0 / L2, 0.0],
            [1.0 / el.C_in, -g0 / el.C_in, g0 / el.C_in],
            [0.0, omega_v, -omega_v],
        ]
    )
    B = np.array([[0.0], [-1.0 / el.C_in], [0.0]])
    C = np.array([[1.0 - 2.0 * kc * op.i_dc / kr, 0.0, 0.0]])
    sys = control.ss(A, B, C, np.zeros((1, 1)))
    tau = 1.5 / el.f_pwm if delay_s is None else delay_s
    if tau > 0:
        num, den = control.pade(tau, 1)
        sys = sys * control.tf(num, den)
    return sys


def loop_transfer(el: ElectricalParameters, lead: float, omega: float, c_ref: float):
    """The current loop's gain ``L(s) = (K_p + K_i/s) P(s)`` at the operating point (:func:`operating_point`,
    :func:`plant_state_space`), a python-control system: its margins and crossover are the loop's stability
    margins and bandwidth (theory §3.3)."""
    import control

    k_p, k_i, _ = controller_gains(el)
    plant = plant_state_space(el, operating_point(el, lead, omega, c_ref))
    return control.tf([k_p, k_i], [1.0, 0.0]) * plant


def closed_loop_response(el: ElectricalParameters, lead: float, omega: float, c_ref: float):
    """The closed loop from the generator-current reference to the generator current, with the feedforward of
    the reference (``i_cmd = I_ref + (K_p + K_i/s) e``): ``(1 + C) P / (1 + C P)``, a python-control system."""
    import control

    k_p, k_i, _ = controller_gains(el)
    plant = plant_state_space(el, operating_point(el, lead, omega, c_ref))
    ctrl = control.tf([k_p, k_i], [1.0, 0.0])
    return (1 + ctrl) * plant / (1 + ctrl * plant)


def closed_loop_step_rise_time(el: ElectricalParameters, lead: float, omega: float, c_ref: float) -> float:
    """10–90 % rise time [s] of :func:`closed_loop_response`'s step response."""
    import control

    sys = control.minreal(closed_loop_response(el, lead, omega, c_ref), verbose=False)
    t = np.linspace(0.0, 0.05, 20001)
    _, y = control.step_response(sys, t)
    y = np.asarray(y).ravel()
    final = y[-1]
    return float(t[np.argmax(y >= 0.9 * final)] - t[np.argmax(y >= 0.1 * final)])
