"""Slot layouts of the harvesting kernels, declared once and by name (theory §1.1, §3).

The compiled kernels (:mod:`~regensus.harvesting.switched`,
:mod:`~regensus.harvesting.averaged`) exchange flat float arrays with Python:
the parameter vector, the states, the record rows, the energy ledger, the
controller state and their own scratch vectors. Each layout is an
:class:`enum.IntEnum` below: a member is one slot, its value the index, and
it carries the slot's unit (``.unit``, SI, ``"1"`` for dimensionless) and
meaning (``.doc``); record columns also say how they are sampled (``.kind``).
Both sides index by member, ``P[Param.K_e]``, ``rec[:, Rec.x_g]``.

Why ``IntEnum`` (numba 0.68): a member referenced in ``@njit`` code is frozen
as a compile-time integer constant; indexing arrays with it, adding to it and
``range(member)`` compile to the same machine code as a literal integer
(checked: the assembly of a kernel is identical either way). In Python the
members are ints (NumPy indexing works as usual), and the layout knows its
names, units and size. One limit: numba cannot index a *tuple* with a member
(``static_getitem`` has no lowering for it; ``member.value`` works). The
kernels here index arrays only.

Invariants the kernels rely on (checked at import, below):

* :class:`SwState` and :class:`AvState` begin with the mechanical states of
  :class:`Mech` (``mechanics`` and ``record_start`` serve both kernels);
* the first ``N_LEDGER`` channels of :class:`Power` are the rates [W] of the
  :class:`Ledger` terms, same names and positions (``E[k] += pw[k] h``);
* ``Ledger.load_resistor`` is the last term (the averaged model has none).

numba caches each kernel keyed on its own source file only, so the slot
numbers baked into a cached kernel would not follow an edit of this module (nor
would the averaged kernels follow an edit of the switched module's helpers they inline).
:func:`drop_stale_kernels` (run by :mod:`~regensus.harvesting.chain` before the first
kernel call of a process) guards against that with :data:`FINGERPRINT`.
"""

from __future__ import annotations

import enum
import zlib
from pathlib import Path

from numba.core.dispatcher import Dispatcher


class Slots(enum.IntEnum):
    """A flat array layout: members are numbered 0, 1, … in declaration order.

    Declared as ``name = unit, meaning`` (record columns: ``unit, meaning, kind``).
    """

    unit: str  #: SI unit of the slot ("1": dimensionless)
    doc: str  #: what the slot holds
    kind: str  #: record columns: start, mean, extreme or flag

    def __new__(cls, unit: str, doc: str = "", kind: str = ""):
        index = len(cls.__members__)
        obj = int.__new__(cls, index)
        obj._value_ = index
        obj.unit = unit
        obj.doc = doc
        obj.kind = kind
        return obj


# ---- parameter vector P (SI units) ---------------------------------------------------
class Param(Slots):
    """The kernels' parameter vector ``P``, filled by :func:`regensus.harvesting.chain.param_vector`."""

    m_s = "kg", "sprung (body) mass"
    m_u = "kg", "unsprung (wheel) mass"
    k_s = "N/m", "suspension stiffness"
    k_t = "N/m", "tire stiffness"
    c_s = "N·s/m", "passive damper"
    c_t = "N·s/m", "tire damping (constant)"
    b = "kg", "inertance"
    G = "rad/m", "ball-screw ratio 2π/l (l the lead)"
    r_s = "Ω", "stator phase resistance"
    L_s = "H", "stator phase inductance"
    K_e = "V·s/rad", "back-EMF constant, e_k = −K_e ω sin(θ_e − φ_k)"
    p = "1", "pole pairs"
    C_in = "F", "DC-link capacitor"
    V_f = "V", "diode forward drop"
    R_d = "Ω", "diode on-resistance"
    L_f = "H", "buck-boost inductor"
    R_Lf = "Ω", "inductor resistance"
    R_on = "Ω", "MOSFET on-resistance"
    C_out = "F", "output capacitor"
    T_pwm = "s", "PWM period 1/f_pwm"
    V_oc = "V", "store open-circuit voltage at q = 0"
    R_bat = "Ω", "store series resistance"
    inv_C_sc = "1/F", "1/C_sc of a supercapacitor store (0: battery)"
    eta_screw = "1", "ball-screw efficiency η"
    K_p = "1", "current loop, proportional gain (converter input current per generator-current error)"
    K_i = "1/s", "current loop, integral gain"
    duty_min = "1", "duty lower limit"
    duty_max = "1", "duty upper limit"
    encoder_lines = "1", "encoder lines (0: ideal angle)"
    speed_window = "1", "controller samples in the encoder speed estimate"
    adc_step = "A", "ADC quantum 2 range / 2^bits (0: ideal)"
    adc_range = "A", "ADC full scale ±range"
    dyno = "1", "flag: 1 rotor driven at constant speed (dynamometer), 0 quarter car"
    omega_dyno = "rad/s", "dynamometer speed"
    n_sub = "1", "midpoint steps per switch state"
    fixed_duty = "1", "flag: 1 open loop at duty, 0 torque control"
    duty = "1", "open-loop duty"
    R_load = "Ω", "resistor on the DC link instead of converter and store (0: none)"
    n_ctrl = "1", "PWM periods per controller sample"
    omega_v = "rad/s", "corner of the controller's DC-link voltage filter (theory §3.3)"
    # reciprocals, filled by fill_reciprocals (multiplications are much cheaper than divisions in the kernels)
    inv_L_s = "1/H", "1/L_s"
    inv_C_in = "1/F", "1/C_in"
    inv_L_f = "1/H", "1/L_f"
    inv_R_bat = "1/Ω", "1/R_bat"
    inv_C_out = "1/F", "1/C_out"
    inv_det_M = "1/kg²", "1/det M, M the mass matrix with the inerter (0 on the dynamometer)"
    inv_eta_screw = "1", "1/η"
    # limits (theory §10: generator, converter and store limits); 0 in a slot: that limit is off
    T_max = "N·m", "torque limit: the controller clips T_ref to ±T_max (0: none)"
    I_max = "A", "cycle-by-cycle peak inductor current limit (0: none)"
    V_dc_max = "V", "DC-link over-voltage threshold: duty_max while v_dc > V_dc_max (0: none)"
    I_charge_max = "A", "store charge-current limit, as the cap |T_ref| <= I_charge_max u_bat / |ω| (0: none)"
    soc_max = "1", "charge limit: converter disabled while SOC >= soc_max (0: none)"
    soc_0 = "1", "initial state of charge SOC_0"
    inv_Q_bat = "1/C", "1/(3600 Q_bat): SOC per coulomb into the store"
    n_ocv = "1", "points of the battery's OCV(SOC) table (0: V_oc + q/C_sc)"
    # the damper mechanism's friction F_f = F_c tanh(v_rel/v_ε) + c_fric v_rel between body and wheel (theory §10)
    F_c = "N", "Coulomb friction of the damper mechanism (0: none)"
    c_fric = "N·s/m", "viscous friction of the damper mechanism (0: none)"
    inv_v_eps = "s/m", "1/v_ε, v_ε = friction_smoothing_m_s the Coulomb friction's smoothing velocity"
    ocv_table = "", "first of the 2 n_ocv slots ending P: the table's SOC [1] (increasing), then its OCV [V]"


# ---- states --------------------------------------------------------------------------
class Mech(Slots):
    """The mechanical states, the first slots of both kernels' states."""

    x_s = "m", "body displacement"
    v_s = "m/s", "body velocity"
    x_u = "m", "wheel displacement"
    v_u = "m/s", "wheel velocity"


class SwState(Slots):
    """State ``y`` of the switched kernel."""

    x_s = "m", "body displacement"
    v_s = "m/s", "body velocity"
    x_u = "m", "wheel displacement"
    v_u = "m/s", "wheel velocity"
    j_a = "A", "phase current a, generator convention"
    j_b = "A", "phase current b (j_c = −j_a − j_b)"
    v_dc = "V", "DC-link (C_in) voltage"
    i_L = "A", "inductor current"
    v_out = "V", "output-capacitor voltage"
    q_store = "C", "charge into the store"
    theta_m = "rad", "rotor mechanical angle (dynamometer; coupled: from the stroke)"


class AvState(Slots):
    """State ``y`` of the averaged kernel."""

    x_s = "m", "body displacement"
    v_s = "m/s", "body velocity"
    x_u = "m", "wheel displacement"
    v_u = "m/s", "wheel velocity"
    I_dc = "A", "rectifier DC-side current (behind 2 L_s)"
    v_dc = "V", "DC-link (C_in) voltage"
    i_L = "A", "averaged inductor current ī"
    v_out = "V", "output-capacitor voltage"
    q_store = "C", "charge into the store"
    theta_m = "rad", "rotor mechanical angle (dynamometer)"


class Phase(Slots):
    """Per-phase 3-vectors of the switched kernel (phase sines, currents, terminal voltages, diode
    states); the unit is that of the vector."""

    a = "", "phase a, φ = 0"
    b = "", "phase b, φ = 2π/3"
    c = "", "phase c, φ = −2π/3"


# ---- record columns (one row per PWM period or per averaged record interval) ---------
class Rec(Slots):
    """Columns of a record row. Kind: ``start`` the value at the start of the row's interval,
    ``mean`` the mean over it, ``extreme`` its max or min, ``flag`` 0 or 1."""

    t_s = "s", "time", "start"
    x_s = "m", "body displacement", "start"
    v_s = "m/s", "body velocity", "start"
    x_u = "m", "wheel displacement", "start"
    v_u = "m/s", "wheel velocity", "start"
    omega = "rad/s", "motor speed ω (true, not the encoder's)", "start"
    theta_m = "rad", "rotor mechanical angle", "start"
    j_a = "A", "phase current a, generator convention (averaged: 0)", "start"
    j_b = "A", "phase current b (averaged: 0)", "start"
    j_c = "A", "phase current c (averaged: 0)", "start"
    v_dc = "V", "DC-link (C_in) voltage", "start"
    i_L = "A", "inductor current", "start"
    v_out = "V", "output-capacitor voltage = store terminal voltage u_bat", "start"
    q_store = "C", "charge into the store since t = 0", "start"
    duty = "1", "duty applied in the interval", "start"
    torque_ref = "N·m", "T_ref at the last controller sample", "start"
    torque_meas = "N·m", "T_act as the controller measures it at the last sample", "start"
    p_gen = "W", "generator power P_M = −T_act ω", "mean"
    p_out = "W", "u_bat i_bat at the store's terminals", "mean"
    i_L_mean = "A", "inductor current", "mean"
    i_L_max = "A", "inductor current maximum within the period", "extreme"
    i_L_min = "A", "inductor current minimum within the period", "extreme"
    dcm = "1", "1 if the inductor current reached zero (DCM)", "flag"
    force_em = "N", "screw force Q on the wheel (−Q on the body)", "mean"
    v_rel = "m/s", "stroke velocity ẋ_u − ẋ_s", "mean"
    x_g = "m", "road displacement", "start"
    i_bat = "A", "store current, positive charging", "mean"
    torque_act = "N·m", "true electromagnetic torque T_act", "mean"
    a_s = "m/s²", "body acceleration ẍ_s", "mean"
    stroke = "m", "stroke x_u − x_s", "mean"
    a_rel = "m/s²", "relative acceleration ẍ_u − ẍ_s", "mean"
    v_dc_mean = "V", "DC-link (C_in) voltage", "mean"
    force_fric = "N", "mechanism friction F_f on the body (−F_f on the wheel)", "mean"


class LimRec(Slots):
    """Columns of the limit record (theory §10), written by the kernels beside :class:`Rec` only when a limit
    is set: 1 while the limit acts in the row's PWM period (averaged: the fraction of the row's steps)."""

    torque_limited = "1", "T_ref clipped to ±T_max", "flag"
    current_limited = "1", "the peak current limit I_max ended the on-time (averaged: capped the duty)", "flag"
    voltage_limited = "1", "v_dc > V_dc_max: the over-voltage clamp raised the duty", "flag"
    soc_limited = "1", "SOC >= soc_max: the converter disabled", "flag"
    charge_limited = "1", "the charge-current limit I_charge_max capped T_ref", "flag"


# ---- energy ledger ---------------------------------------------------------------------
class Ledger(Slots):
    """Energy accumulators ``E`` [J] over the run."""

    road_work = "J", "work of the road on the tire"
    generator = "J", "generator output ∫ P_M dt"
    screw_loss = "J", "ball-screw loss"
    damper_cs = "J", "passive damper c_s"
    tire_ct = "J", "tire damping c_t"
    copper = "J", "stator copper loss"
    rectifier_diodes = "J", "bridge diodes"
    switch = "J", "MOSFET conduction"
    inductor = "J", "inductor resistance"
    freewheel_diode = "J", "freewheeling diode"
    store_resistance = "J", "store series resistance"
    store = "J", "into the store's open-circuit voltage ∫ V_oc i_bat dt"
    friction = "J", "damper mechanism friction ∫ F_f v_rel dt"
    load_resistor = "J", "DC-link load resistor (resistive baseline)"


# ---- instantaneous channels of the rate functions ---------------------------------------
class Power(Slots):
    """Vector ``pw`` written by the rate functions: the rates of the ledger terms (first,
    same names and positions as :class:`Ledger`), then signals for the record."""

    road_work = "W", "f_tire ẋ_g"
    generator = "W", "P_M = Σ e_k j_k"
    screw_loss = "W", "ball-screw loss"
    damper_cs = "W", "c_s v_rel²"
    tire_ct = "W", "c_t (ẋ_g − ẋ_u)²"
    copper = "W", "r_s Σ j_k²"
    rectifier_diodes = "W", "bridge diodes"
    switch = "W", "MOSFET conduction"
    inductor = "W", "R_Lf i_L²"
    freewheel_diode = "W", "freewheeling diode"
    store_resistance = "W", "R_bat i_bat²"
    store = "W", "V_oc i_bat"
    friction = "W", "F_f v_rel"
    load_resistor = "W", "v_dc²/R_load"
    torque_act = "N·m", "T_act"
    force_em = "N", "screw force Q on the wheel"
    a_s = "m/s²", "body acceleration"
    i_bat = "A", "store current (switched kernel)"
    p_out = "W", "u_bat i_bat"
    a_rel = "m/s²", "relative acceleration ẍ_u − ẍ_s"
    i_diode = "A", "averaged diode current into C_out (averaged kernel)"
    dcm = "1", "averaged: 1 in DCM"
    i_pk = "A", "averaged: ripple ΔI (CCM) or peak current (DCM)"
    i_dcm = "A", "averaged: algebraic DCM inductor current, −1 in CCM"
    force_fric = "N", "mechanism friction F_f on the body"


# ---- per-row sums ---------------------------------------------------------------------
class PeriodSum(Slots):
    """Switched kernel, vector ``per``: integrals over one PWM period (÷ T for the record's
    means), named after the record column they give, and the inductor-current extremes."""

    p_gen = "J", "∫ P_M dt"
    p_out = "J", "∫ u_bat i_bat dt"
    i_L_mean = "A·s", "∫ i_L dt"
    force_em = "N·s", "∫ Q dt"
    v_rel = "m", "∫ v_rel dt"
    torque_act = "N·m·s", "∫ T_act dt"
    a_s = "m/s", "∫ ẍ_s dt"
    i_bat = "A·s", "∫ i_bat dt"
    i_L_max = "A", "max i_L"
    i_L_min = "A", "min i_L"
    stroke = "m·s", "∫ (x_u − x_s) dt"
    a_rel = "m/s", "∫ (ẍ_u − ẍ_s) dt"
    v_dc_mean = "V·s", "∫ v_dc dt"
    force_fric = "N·s", "∫ F_f dt"


class RowSum(Slots):
    """Averaged kernel, vector ``acc``: sums over the steps of one record row (÷ their number
    for the record's means), named after the record column they give."""

    p_gen = "W", "Σ P_M"
    p_out = "W", "Σ u_bat i_bat"
    i_L_mean = "A", "Σ ī_L (midpoint)"
    force_em = "N", "Σ Q"
    v_rel = "m/s", "Σ v_rel (midpoint)"
    torque_act = "N·m", "Σ T_act"
    a_s = "m/s²", "Σ ẍ_s"
    i_bat = "A", "Σ i_bat"
    dcm = "1", "Σ DCM flag"
    stroke = "m", "Σ (x_u − x_s) (midpoint)"
    a_rel = "m/s²", "Σ (ẍ_u − ẍ_s)"
    i_pk = "A", "Σ ripple ΔI or DCM peak"
    v_dc_mean = "V", "Σ v_dc (midpoint)"
    force_fric = "N", "Σ F_f"


# ---- controller states --------------------------------------------------------------------
class SwCtrl(Slots):
    """Switched kernel's controller state ``ctrl`` (theory §3.3), carried between calls.

    Length ``sw_ctrl_length(speed_window)``: these slots, the last of which starts
    the ring of the ``speed_window`` latest quantised encoder angles.
    """

    integrator = "A", "current-loop integrator (converter input current)"
    duty = "1", "duty applied until the next sample (set the initial duty here)"
    filled = "1", "ring slots filled so far (up to speed_window)"
    ring_index = "1", "angles written to the ring so far (next slot: theta_ring + ring_index % speed_window)"
    counter = "1", "PWM periods since the start (samples when counter % n_ctrl == 0)"
    t_ref = "N·m", "T_ref at the last sample"
    t_meas = "N·m", "measured T_act at the last sample"
    torque_limited = "1", "1 if the last sample clipped T_ref to ±T_max"
    voltage_limited = "1", "1 if the last sample found v_dc > V_dc_max"
    soc_limited = "1", "1 if the last sample found SOC >= soc_max"
    current_limited = "1", "1 if I_max ended the last period's on-time (the controller's integrator holds)"
    v_filt = "V", "the DC-link voltage low-passed at omega_v (the controller's conductance schedule)"
    charge_limited = "1", "1 if the last sample capped T_ref for I_charge_max"
    theta_ring = "rad", "first of speed_window slots: the latest encoder angles"


class AvCtrl(Slots):
    """Averaged kernel's controller state ``ctrl`` (one sample per step, no quantisation)."""

    integrator = "A", "current-loop integrator (converter input current)"
    t_meas = "N·m", "mean T_act over the previous step"
    current_limited = "1", "1 if I_max capped the previous step's duty (the controller's integrator holds)"
    v_filt = "V", "the DC-link voltage low-passed at omega_v (the controller's conductance schedule)"
    dcm = "1", "1 if the previous step ran in discontinuous conduction (the next step's first guess of the mode)"


def sw_ctrl_length(speed_window: int) -> int:
    """Length of the switched kernel's controller state."""
    return int(SwCtrl.theta_ring) + int(speed_window)


def param_length(n_ocv: int) -> int:
    """Length of the parameter vector ``P`` with an OCV table of ``n_ocv`` points (0: none).

    The table's ``2 n_ocv`` values start at :attr:`Param.ocv_table`, the last slot.
    """
    return max(int(Param.ocv_table) + 2 * int(n_ocv), len(Param))


# ---- sizes and names -------------------------------------------------------------------------
N_PARAMS = len(Param)
N_MECH = len(Mech)
N_STATE = len(SwState)
N_AV_STATE = len(AvState)
N_PHASE = len(Phase)
N_REC = len(Rec)
N_LEDGER = len(Ledger)
N_POWER = len(Power)
N_PERIOD_SUM = len(PeriodSum)
N_ROW_SUM = len(RowSum)
N_AV_CTRL = len(AvCtrl)
N_LIM = len(LimRec)
LIM = tuple(LimRec.__members__)  #: limit-record column names, in column order

REC = tuple(Rec.__members__)  #: record column names, in column order
REC_UNITS = {c.name: c.unit for c in Rec}  #: record column -> SI unit ("1": dimensionless)
LEDGER = tuple(Ledger.__members__)  #: energy-ledger term names, in slot order

LAYOUTS = (Param, Mech, SwState, AvState, Phase, Rec, LimRec, Ledger, Power, PeriodSum, RowSum, SwCtrl, AvCtrl)


# ---- invariants the kernels rely on ------------------------------------------------------------
def _check_invariants() -> None:
    mech = [(m.name, int(m)) for m in Mech]
    for state in (SwState, AvState):
        if [(m.name, int(m)) for m in state][:N_MECH] != mech:
            raise RuntimeError(f"{state.__name__} must begin with the Mech slots")
    if tuple(Power.__members__)[:N_LEDGER] != LEDGER:
        raise RuntimeError("the first Power channels must be the Ledger terms, in order")
    if Ledger.load_resistor != N_LEDGER - 1:
        raise RuntimeError("Ledger.load_resistor must be the last term")
    if Param.ocv_table != len(Param) - 1:
        raise RuntimeError("Param.ocv_table must be the last slot (the OCV table follows it)")
    if SwCtrl.theta_ring != len(SwCtrl) - 1:
        raise RuntimeError("SwCtrl.theta_ring must be the last slot (the ring follows it)")


_check_invariants()

#: the source of the switched kernel module, whose shared helpers (mechanics, the store's OCV, the limits) the
#: averaged kernels inline: numba keys the averaged module's cache on its own file only
_SHARED_SOURCE = Path(__file__).with_name("switched.py").read_bytes()

#: checksum of every layout's names and slots and of the shared helpers' source; compiled into each kernel
#: module's probe
FINGERPRINT = zlib.crc32(repr([(c.__name__, [(m.name, int(m)) for m in c]) for c in LAYOUTS]).encode() + _SHARED_SOURCE)


_checked: set[str] = set()


def drop_stale_kernels(namespace: dict, probe, fingerprint: int | None = None) -> bool:
    """Discard a kernel module's on-disk numba cache if it may hold kernels compiled against
    other layouts; done once per process and module (the kernels' callers run it first).

    The slot numbers are compiled into the kernels as constants, but numba keys each
    cached kernel on its own source file only: after an edit of this module a cached
    kernel would keep the old slots. ``probe`` is a cached ``@njit`` function of the
    kernel module returning :data:`FINGERPRINT`. Loaded from the cache with the current
    fingerprint, it vouches for the kernels cached with it; otherwise (another
    fingerprint, or compiled afresh: no cache entry to vouch with) every dispatcher
    defined in ``namespace`` (the module's ``globals()``) has its cache emptied
    (``Dispatcher.recompile``) and compiles on its next call. Returns True if it did. ``fingerprint``: the one
    the probe returns when not :data:`FINGERPRINT` (a module that also inlines another kernel module's pieces).
    """
    module = namespace["__name__"]
    if module in _checked:
        return False
    _checked.add(module)
    expected = FINGERPRINT if fingerprint is None else fingerprint
    if probe() == expected and not probe.stats.cache_misses:
        return False
    for obj in list(namespace.values()):
        if isinstance(obj, Dispatcher) and obj.py_func.__module__ == module and obj is not probe:
            obj.recompile()
    if probe() != expected:
        probe.recompile()
    return True


__all__ = [
    "Slots",
    "Param",
    "Mech",
    "SwState",
    "AvState",
    "Phase",
    "Rec",
    "LimRec",
    "Ledger",
    "Power",
    "PeriodSum",
    "RowSum",
    "SwCtrl",
    "AvCtrl",
    "sw_ctrl_length",
    "param_length",
    "N_PARAMS",
    "N_MECH",
    "N_STATE",
    "N_AV_STATE",
    "N_PHASE",
    "N_REC",
    "N_LEDGER",
    "N_POWER",
    "N_PERIOD_SUM",
    "N_ROW_SUM",
    "N_AV_CTRL",
    "N_LIM",
    "LIM",
    "REC",
    "REC_UNITS",
    "LEDGER",
    "LAYOUTS",
    "FINGERPRINT",
    "drop_stale_kernels",
]
