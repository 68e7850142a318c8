"""The FMU's view of a quarter car with its averaged harvesting chain (theory §3.2, §11; ``template_chain.c``).

The C code runs the averaged kernel's step (:func:`regensus.harvesting.averaged.run_averaged`) as it is: the same
states, the same explicit midpoint step, the same damping controller, limits and store step, and the same ledger.
Its tunable parameters are the preset's symbols the chain reads: the quarter car's (``m_s`` … ``c_t``, ``b`` or
``J_M``/``J_S``, ``lead``, the mechanism's friction) and the chain's (``r_s`` … ``duty_max``, the limits with 0 for
off), plus ``step_max``, the longest midpoint step. The damping reference ``c_ref`` is an input, held over a
communication step (a constant or piecewise reference of regensus; a semi-active law is the importer's to run).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from regensus.errors import SettingsError
from regensus.fmu.model import Parameter, ParameterSet, Variable, c_float, c_identifier, field_bounds, field_unit_info
from regensus.harvesting.guards import AVERAGED_MAX_STEP_S, MAX_REFERENCE_DAMPING
from regensus.harvesting.layout import Ledger
from regensus.mechanics.quarter_car import QuarterCar
from regensus.parameters.electrical import ElectricalParameters
from regensus.parameters.suspension import SuspensionParameters

#: the damping reference's start value [N·s/m]: `regensus simulate`'s default reference, constant:1000
C_REF_START = 1000.0
#: the run length [s] for which regensus's step guard chooses step_max (`regensus simulate`'s default duration; the
#: guard bounds each mode's growth over the run)
GUARD_RUN_S = 10.0
#: the chain's limits: 0 in the FMU is "off" (None in regensus)
LIMITS = ("T_max", "I_max", "V_dc_max", "I_charge_max", "soc_max")
#: the ledger's terms the FMU integrates (the averaged model has no load resistor)
LEDGER_TERMS = tuple(t.name for t in Ledger if t is not Ledger.load_resistor)


@dataclass
class ChainModel:
    """The model-specific part of the chain FMU (the module docstring); the interface of
    :class:`~regensus.fmu.model.FmuModel` that the export reads."""

    identifier: str
    label: str
    code_c: str  #: C statements: Chain *k from const double *p
    supercap: bool
    ocv: tuple[tuple[float, ...], tuple[float, ...]] | None
    step: float  #: regensus's averaged step for these parameters [s] (step_max's start)
    parameters: list[Parameter] = field(default_factory=list)
    fixed: dict[str, float] = field(default_factory=dict)
    kind: str = "chain"
    corners: tuple[str, ...] = ("",)
    harvest_note: str = "u_bat i_bat, the power into the store's terminals (the chain's P_out, theory §3.4)"
    template = "template_chain.c"
    substeps_note = (
        "least explicit midpoint steps per communication step (raised to ceil(H/step_max) for a step H longer than "
        "substeps·step_max)"
    )

    @property
    def code(self) -> str:
        return self.code_c

    @property
    def inputs(self) -> tuple[Variable, ...]:
        return (
            Variable("x_g", "m", "road height under the wheel"),
            Variable("v_g", "m/s", "road rate under the wheel: the slope of the road over the coming step"),
            Variable(
                "c_ref",
                "N·s/m",
                f"damping reference c_eq of the controller, T_ref = ω c_ref/G² (held over the step; in [0, "
                f"{MAX_REFERENCE_DAMPING:g}])",
                C_REF_START,
            ),
        )

    @property
    def outputs(self) -> tuple[Variable, ...]:
        out = [
            Variable("body_acceleration", "m/s²", "body (sprung-mass) acceleration ẍ_s"),
            Variable("suspension_stroke", "m", "stroke s = x_u − x_s (wheel relative to body)"),
            Variable("tire_load", "N", "dynamic tire load k_t (x_g − x_u) + c_t (v_g − ẋ_u)"),
            Variable("power_motor", "W", "generator power P_M = −T_act ω out of the PMSM (6-pulse average)"),
            Variable("power_harvested", "W", "harvested power u_bat i_bat into the store's terminals"),
            Variable("generator_current", "A", "the rectifier's DC-side (generator) current I_dc"),
            Variable("generator_torque", "N·m", "the generator's torque T_act (opposes the rotor's speed)"),
            Variable("dc_link_voltage", "V", "DC-link (C_in) voltage v_dc"),
            Variable("inductor_current", "A", "the buck-boost's averaged inductor current ī_L"),
            Variable("store_voltage", "V", "store terminal (C_out) voltage u_bat"),
            Variable("store_current", "A", "store current i_bat = (u_bat − V_oc(q))/R_bat, positive charging"),
            Variable("store_open_circuit_voltage", "V", "store open-circuit voltage V_oc(q)"),
            Variable("store_charge", "C", "charge into the store since initialisation q"),
            Variable("duty", "1", "the converter's duty over the last midpoint step"),
            Variable(
                "torque_reference", "N·m", "T_ref at the last controller sample (after the T_max, I_charge_max limits)"
            ),
            Variable("energy_motor", "J", "∫ P_M dt since initialisation (the ledger's generator term)"),
            Variable("energy_harvested", "J", "∫ u_bat i_bat dt since initialisation (store + store_resistance)"),
        ]
        docs = {t.name: t.doc for t in Ledger}
        out += [Variable(f"energy_{t}", "J", f"ledger: {docs[t]} since initialisation") for t in LEDGER_TERMS]
        out += [
            Variable("energy_stored_change", "J", "change of the energy in the quarter car, L_s, C_in, L_f and C_out"),
            Variable(
                "energy_residual",
                "J",
                "road work − stored change − losses − into the store (the ledger's residual, midpoint rule)",
            ),
        ]
        if not self.supercap:
            out.append(Variable("state_of_charge", "1", "battery state of charge SOC_0 + q/(3600 Q_bat)"))
        return tuple(out)

    @property
    def states(self) -> tuple[Variable, ...]:
        return (
            Variable("x_s", "m", "body displacement"),
            Variable("v_s", "m/s", "body velocity"),
            Variable("x_u", "m", "wheel displacement"),
            Variable("v_u", "m/s", "wheel velocity"),
            Variable("I_dc", "A", "rectifier DC-side current (behind 2 L_s)"),
            Variable("v_dc", "V", "DC-link (C_in) voltage"),
            Variable("i_L", "A", "averaged inductor current"),
            Variable("v_out", "V", "output-capacitor voltage"),
            Variable("q_store", "C", "charge into the store"),
            Variable("theta_m", "rad", "rotor mechanical angle (unused on the road)"),
        )

    def describe(self) -> str:
        store = "supercapacitor" if self.supercap else "battery" + (" with an OCV(SOC) table" if self.ocv else "")
        return (
            f"regensus quarter car {self.label} with its averaged harvesting chain (PMSM, diode bridge, buck-boost, "
            f"{store}, the damping controller; theory §3.2, §11): explicit midpoint steps as regensus's averaged "
            "model, the road first-order hold inside a communication step"
        )

    def c_subs(self) -> dict[str, str]:
        soc, v = self.ocv if self.ocv else ((), ())
        return {
            "NOUT": str(len(self.outputs)),
            "CHAIN": self.code_c,
            "SUPERCAP": "1" if self.supercap else "0",
            "N_OCV": str(len(soc)),
            "OCV_SOC": ", ".join(c_float(x) for x in soc),
            "OCV_V": ", ".join(c_float(x) for x in v),
            "SOC_OUT": "0" if self.supercap else "1",
            "PAR_WHOLE": ", ".join("1" if p.name == "p" else "0" for p in self.parameters),
            "PAR_LO_OPEN": ", ".join("1" if p.lo_open else "0" for p in self.parameters),
            "PAR_HI_OPEN": ", ".join("1" if p.hi_open else "0" for p in self.parameters),
            "C_REF": repr(C_REF_START),
            "C_REF_MAX": repr(MAX_REFERENCE_DAMPING),
        }


def chain_model(qc: QuarterCar, el: ElectricalParameters, identifier: str | None = None) -> ChainModel:
    """The chain FMU's view of the quarter car ``qc`` with the chain ``el``; the refusals of
    :func:`regensus.harvesting.chain.simulate_averaged` (a nonlinear damper but for the mechanism's friction, the
    c_t(f) law, no ball-screw lead) as :class:`~regensus.errors.SettingsError` or
    :class:`~regensus.errors.ParameterError`."""
    from regensus.harvesting import guards
    from regensus.harvesting.chain import require_linear_car
    from regensus.harvesting.control_loop import controller_gains

    if not isinstance(qc, QuarterCar):
        raise SettingsError(f"the chain FMU is a quarter car's, got {type(qc).__name__}: a QuarterCar")
    if not isinstance(el, ElectricalParameters):
        raise SettingsError(
            f"electrical must be ElectricalParameters (electrical_parameters(preset)), got {type(el).__name__}"
        )
    sp = qc.params
    require_linear_car(sp)
    if sp.c_t == "law":
        raise SettingsError("the harvesting chain takes a constant c_t: set c_t to a number")
    if sp.lead is None:
        raise SettingsError("the ball-screw lead is needed (set lead, m/rev) to couple the PMSM")
    mech = sp.values()
    P = ParameterSet(
        mech,
        lambda n: field_unit_info(SuspensionParameters, n),
        lambda n: field_bounds(SuspensionParameters, n),
        SuspensionParameters.model_fields,
    )
    lines = [f"k->{n} = {P(n)};" for n in ("m_s", "m_u", "k_s", "k_t", "c_s", "c_t")]
    if sp.b is None:  # b = (J_M + J_S)(2π/lead)², theory §1.1
        lines.append(f"k->b = ({P('J_M')} + {P('J_S')}) * pow(2.0 * M_PI / {P('lead')}, 2);")
    else:
        lines.append(f"k->b = {P('b')};")
    lines.append(f"k->G = 2.0 * M_PI / {P('lead')};")
    lines += [f"k->F_c = {P('F_c')};", f"k->c_fric = {P('c_fric')};"]
    lines.append(f"k->inv_v_eps = 1.0 / {P('friction_smoothing_m_s')};")
    mech_params = P.build(lambda n: mech[n])
    mech_code = P.code(lines)

    K_p, K_i, _ = controller_gains(el)
    ev = {n: getattr(el, n) for n in ElectricalParameters.model_fields}
    ev.update({"K_p": K_p, "K_i": K_i, **{n: ev[n] or 0.0 for n in LIMITS}})
    E = ParameterSet(
        ev,
        lambda n: field_unit_info(ElectricalParameters, n),
        lambda n: field_bounds(ElectricalParameters, n),
        ElectricalParameters.model_fields,
    )
    el_lines = [f"k->{n} = {E(n)};" for n in ("r_s", "L_s", "K_e", "p", "C_in", "V_f", "R_d", "L_f", "R_Lf", "R_on")]
    el_lines += [f"k->C_out = {E('C_out')};", f"k->T_pwm = 1.0 / {E('f_pwm')};"]
    if not el.has_ocv_table:
        el_lines.append(f"k->V_oc = {E('V_oc')};")
    el_lines += [f"k->R_bat = {E('R_bat')};", f"k->inv_Q_bat = 1.0 / (3600.0 * {E('Q_bat')});"]
    el_lines.append(f"k->soc_0 = {E('SOC_0')};")
    if el.store == "supercap":
        el_lines.append(f"k->inv_C_sc = 1.0 / {E('C_sc')};")
    el_lines += [f"k->{n} = {E(n)};" for n in ("eta_screw", "K_p", "K_i", "duty_min", "duty_max", *LIMITS)]
    # the DC-link filter's corner ω_v = ω₀/3, ω₀ = 1/√(2 L_s C_in): the rule of theory §3.3 (control_loop.loop_design)
    el_lines.append(f"k->omega_v = (1.0 / 3.0) * (1.0 / sqrt(2.0 * {E('L_s')} * {E('C_in')}));")
    el_params = E.build(lambda n: ev[n])
    el_params = [_chain_parameter(p, el) for p in el_params]
    n_mech = len(mech_params)
    el_code = E.code(el_lines)
    for i in reversed(range(len(E.order))):  # the electrical parameters follow the mechanical ones in p[]
        el_code = el_code.replace(f"p[{i}]", f"p[{i + n_mech}]")
    modes = guards.fastest_modes(el, qc, sp.lead, None, None, "averaged", None)
    step = guards.averaged_step(None, modes, GUARD_RUN_S)
    i_step = n_mech + len(el_params)
    step_param = Parameter(
        "step_max",
        step,
        "s",
        "longest explicit midpoint step [s] (0: substeps only); at export regensus's averaged step for these "
        f"parameters and a {GUARD_RUN_S:g} s run, stable and resolving the circuit's fastest mode",
        0.0,
        AVERAGED_MAX_STEP_S,
    )
    code = "\n".join([mech_code, el_code, f"    k->step_max = p[{i_step}];"])
    fixed: dict[str, float] = {}
    ocv = None
    if el.has_ocv_table:
        assert el.ocv_soc is not None and el.ocv_v is not None
        ocv = (tuple(el.ocv_soc), tuple(el.ocv_v))
        fixed["ocv_points"] = float(len(el.ocv_soc))
    return ChainModel(
        identifier=c_identifier(identifier or f"{qc.label or 'quarter_car'}_chain"),
        label=qc.label,
        code_c=code,
        supercap=el.store == "supercap",
        ocv=ocv,
        step=step,
        parameters=[*mech_params, *el_params, step_param],
        fixed=fixed,
    )


def _open_bounds(name: str) -> tuple[bool, bool]:
    """Whether an electrical parameter's lower and upper bounds are strict (``gt``, ``lt``)."""
    lo_open = hi_open = False
    for m in ElectricalParameters.model_fields[name].metadata:
        lo_open |= getattr(m, "gt", None) is not None
        hi_open |= getattr(m, "lt", None) is not None
    return lo_open, hi_open


def _chain_parameter(p: Parameter, el: ElectricalParameters) -> Parameter:
    """A chain parameter with the FMU's meaning where it differs from regensus's: a limit's 0 is off, an unset
    gain is the rule's value at export; a strict bound of regensus's (K_e > 0, duty_max < 1) stays strict."""
    lo_open, hi_open = _open_bounds(p.name)
    if p.name in LIMITS:
        return Parameter(p.name, p.value, p.unit, f"{p.description} (0: off)", 0.0, p.hi, False, hi_open)
    desc = p.description
    if p.name in ("K_p", "K_i") and getattr(el, p.name) is None:
        desc = f"{p.description.split(' (default')[0]}: the rule of theory §3.3 at export"
    return Parameter(p.name, p.value, p.unit, desc, p.lo, p.hi, lo_open, hi_open)
