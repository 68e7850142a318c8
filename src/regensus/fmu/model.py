"""What an FMU holds for a linear suspension model: its parameters, variables and the C code of its corner rates.

:func:`fmu_model` reads a :class:`~regensus.mechanics.quarter_car.QuarterCar` or a
:class:`~regensus.mechanics.vehicle.Vehicle` into an :class:`FmuModel`: the tunable parameters (the preset's own
symbols, with their units and ranges), the inputs (road height and rate under each corner), the outputs and the C
statements that turn the parameters into the corner rates at the wheel. Everything else the C code does is the
same for every model (``template.c``): it assembles ``M``, ``C``, ``K`` from those rates and the stroke map
``s = G q`` exactly as :meth:`Vehicle.mass_matrix` … do (theory §9.1; the quarter car is the case of one body
degree of freedom and one corner, theory §1.1), and steps them exactly (theory §11).

Which symbols become parameters follows the preset: an inertance ``b`` given directly is a parameter; derived from
the ball screw (``b`` unset, ``lead`` set) the parameters are ``lead``, ``J_M``, ``J_S`` and the C code derives
``b = (J_M + J_S)(2π/lead)²``. Likewise ``c_e``, or ``k_e``, ``k_f``, ``R_int``, ``R_load`` with
``c_e = k_e k_f/(R_int + R_load)`` (theory §1.2). The harvested power is the share ``R_load/(R_int + R_load)`` of
the motor's (the part into the load) where ``R_int`` is given; without it the transducer is ideal and all of the
motor's power counts as harvested (:attr:`SuspensionParameters.load_fraction`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from regensus.errors import ParameterError, SettingsError
from regensus.mechanics.quarter_car import QuarterCar, natural_frequencies
from regensus.mechanics.vehicle import FULL_CORNERS, HALF_CORNERS, Vehicle
from regensus.parameters.suspension import DAMPING_MAX_NS_M, SuspensionParameters
from regensus.parameters.vehicle import VehicleParameters

#: regensus unit -> (FMI unit name, SI base-unit exponents kg, m, s, A)
UNITS: dict[str, tuple[str, dict[str, int]]] = {
    "kg": ("kg", {"kg": 1}),
    "m": ("m", {"m": 1}),
    "m/s": ("m/s", {"m": 1, "s": -1}),
    "m/s²": ("m/s2", {"m": 1, "s": -2}),
    "rad": ("rad", {}),
    "rad/s": ("rad/s", {"s": -1}),
    "rad/s²": ("rad/s2", {"s": -2}),
    "N": ("N", {"kg": 1, "m": 1, "s": -2}),
    "W": ("W", {"kg": 1, "m": 2, "s": -3}),
    "J": ("J", {"kg": 1, "m": 2, "s": -2}),
    "N/m": ("N/m", {"kg": 1, "s": -2}),
    "N·s/m": ("N.s/m", {"kg": 1, "s": -1}),
    "N·m/rad": ("N.m/rad", {"kg": 1, "m": 2, "s": -2}),
    "kg·m²": ("kg.m2", {"kg": 1, "m": 2}),
    "m/rev": ("m/rev", {"m": 1}),
    "V·s/m": ("V.s/m", {"kg": 1, "m": 1, "s": -2, "A": -1}),
    "N/A": ("N/A", {"kg": 1, "m": 1, "s": -2, "A": -1}),
    "Ω": ("Ohm", {"kg": 1, "m": 2, "s": -3, "A": -2}),
    "1": ("1", {}),
    # the harvesting chain's (a "factor" scales to the SI base units)
    "s": ("s", {"s": 1}),
    "1/s": ("1/s", {"s": -1}),
    "Hz": ("Hz", {"s": -1}),
    "A": ("A", {"A": 1}),
    "V": ("V", {"kg": 1, "m": 2, "s": -3, "A": -1}),
    "H": ("H", {"kg": 1, "m": 2, "s": -2, "A": -2}),
    "F": ("F", {"kg": -1, "m": -2, "s": 4, "A": 2}),
    "C": ("C", {"s": 1, "A": 1}),
    "A·h": ("A.h", {"s": 1, "A": 1, "factor": 3600}),
    "N·m": ("N.m", {"kg": 1, "m": 2, "s": -2}),
    "V·s/rad": ("V.s/rad", {"kg": 1, "m": 2, "s": -2, "A": -1}),
}


@dataclass(frozen=True)
class Parameter:
    """One tunable parameter of the FMU: a preset symbol [SI]."""

    name: str
    value: float
    unit: str  #: regensus unit (nomenclature.md)
    description: str
    lo: float
    hi: float
    lo_open: bool = False  #: the value must be above lo (not equal)
    hi_open: bool = False  #: the value must be below hi (not equal)


@dataclass(frozen=True)
class Variable:
    """An input, output or state of the FMU."""

    name: str
    unit: str
    description: str
    start: float = 0.0  #: an input's start value


@dataclass
class FmuModel:
    """The model-specific part of an FMU (see the module docstring)."""

    identifier: str  #: modelIdentifier: a C identifier, the shared library's name
    kind: str  #: "quarter", "half" or "full"
    label: str
    corners: tuple[str, ...]
    body_outputs: tuple[Variable, ...]
    states: tuple[Variable, ...]
    rates_c: str  #: C statements: Rates *r from const double *p
    harvest_note: str  #: what "harvested" means for this model
    parameters: list[Parameter] = field(default_factory=list)
    fixed: dict[str, float] = field(default_factory=dict)  #: values frozen at export (e.g. c_t from its law)

    @property
    def inputs(self) -> tuple[Variable, ...]:
        sfx = self._suffixes()
        return tuple(Variable(f"x_g{s}", "m", f"road height under the wheel{w}") for s, w in sfx) + tuple(
            Variable(f"v_g{s}", "m/s", f"road rate under the wheel{w}: the slope of the road over the coming step")
            for s, w in sfx
        )

    @property
    def outputs(self) -> tuple[Variable, ...]:
        out = list(self.body_outputs)
        for s, w in self._suffixes():
            out += [
                Variable(f"suspension_stroke{s}", "m", f"stroke s = z_u − z_b (wheel relative to body){w}"),
                Variable(f"tire_load{s}", "N", f"dynamic tire load k_t (x_g − z_u) + c_t (v_g − ż_u){w}"),
                Variable(f"power_motor{s}", "W", f"power absorbed by the EM damping c_e ṡ²{w}"),
                Variable(f"power_harvested{s}", "W", f"harvested power ({self.harvest_note}){w}"),
            ]
        out += [
            Variable("energy_motor", "J", "∫ Σ c_e ṡ² dt since initialisation, exact per step"),
            Variable("energy_harvested", "J", "∫ Σ harvested power dt since initialisation, exact per step"),
        ]
        return tuple(out)

    def describe(self) -> str:
        """The modelDescription's description."""
        title = {"quarter": "quarter car", "half": "half car (pitch plane)", "full": "full car (7 DOF)"}[self.kind]
        return (
            f"regensus {title} {self.label}: linear model, exact first-order-hold stepping of the road "
            f"(x_g + v_g·t inside a communication step); harvested power: {self.harvest_note}"
        )

    #: the Integer parameter's description
    substeps_note = "exact first-order-hold substeps per communication step"

    def c_subs(self) -> dict[str, str]:
        """The model's substitutions into its C template."""
        return {"NB": str(len(self.body_outputs)), "NC": str(len(self.corners)), "RATES": self.rates_c}

    template = "template.c"

    @property
    def code(self) -> str:
        """The generated model code (part of the GUID's key)."""
        return self.rates_c

    def _suffixes(self) -> list[tuple[str, str]]:
        if self.kind == "quarter":
            return [("", "")]
        return [(f"_{c}", f", corner {c}") for c in self.corners]


def c_float(v: float) -> str:
    if math.isinf(v):
        return "HUGE_VAL" if v > 0 else "-HUGE_VAL"
    return repr(float(v))


class ParameterSet:
    """Collects the parameters the generated C code reads, in the order first used."""

    def __init__(self, values, info, bounds, names):
        self.values, self.info, self.bounds, self.names = values, info, bounds, list(names)
        self.used: set[str] = set()

    def __call__(self, name: str) -> str:
        self.used.add(name)
        return f"p[@{name}@]"

    @property
    def order(self) -> list[str]:
        """The parameters used, in the parameter set's field order (the preset's)."""
        return [n for n in self.names if n in self.used]

    def code(self, lines: list[str]) -> str:
        """The C statements with each parameter's index in :attr:`order`."""
        text = "\n".join("    " + ln for ln in lines)
        for i, n in enumerate(self.order):
            text = text.replace(f"p[@{n}@]", f"p[{i}]")
        return text

    def build(self, value_of) -> list[Parameter]:
        out = []
        for n in self.order:
            lo, hi = self.bounds(n)
            unit, desc = self.info(n)
            out.append(Parameter(n, float(value_of(n)), unit, desc, lo, hi))
        return out


def field_bounds(model_cls, name: str) -> tuple[float, float]:
    f = model_cls.model_fields[name]
    lo, hi = -math.inf, math.inf
    for m in f.metadata:
        for attr in ("ge", "gt"):
            v = getattr(m, attr, None)
            if v is not None:
                lo = float(v)
        for attr in ("le", "lt"):
            v = getattr(m, attr, None)
            if v is not None:
                hi = float(v)
    if name in ("c_t", "c_t_f", "c_t_r"):  # a constant, or 'law' (frozen at export): the constant's range
        lo, hi = 0.0, DAMPING_MAX_NS_M
    if name.startswith("b") and lo == -math.inf:
        lo = 0.0
    return lo, hi


def field_unit_info(model_cls, name: str) -> tuple[str, str]:
    f = model_cls.model_fields[name]
    return str(f.json_schema_extra["unit"]), str(f.description)


def _corner_rates(P, sp: SuspensionParameters, sfx: str, scale: str, ratio: str, i: int, ct_value: str) -> list[str]:
    """C statements for corner ``i`` from the corner's symbols (suffix ``sfx``): the wheel's rates."""

    def s(n: str) -> str:
        return P(n + sfx)

    lines = [f"r->mu[{i}] = {scale}{s('m_u')};", f"r->kt[{i}] = {scale}{s('k_t')};", f"r->ct[{i}] = {scale}{ct_value};"]
    lines += [f"r->ks[{i}] = {scale}{ratio}{s('k_s')};", f"r->cs[{i}] = {scale}{ratio}{s('c_s')};"]
    if sp.b is None and sp.lead is not None:  # b = (J_M + J_S)(2π/lead)², theory §1.1
        b = f"({s('J_M')} + {s('J_S')}) * pow(2.0 * M_PI / {s('lead')}, 2)"
    else:
        b = s("b")
    lines.append(f"r->b[{i}] = {scale}{ratio}{b};")
    if sp.c_e is None and sp.k_e is not None:  # c_e = k_e k_f/(R_int + R_load), theory §1.2
        ce = f"{s('k_e')} * {s('k_f')} / ({s('R_int')} + {s('R_load')})"
    else:
        ce = s("c_e")
    lines.append(f"r->ce[{i}] = {scale}{ratio}{ce};")
    if sp.R_int is not None:
        lines.append(f"r->lf[{i}] = {s('R_load')} / ({s('R_int')} + {s('R_load')});")
    else:
        lines.append(f"r->lf[{i}] = 1.0;")
    return lines


def _harvest_note(corners: list[SuspensionParameters]) -> str:
    if all(sp.R_int is not None for sp in corners):
        return "the part of the motor's power into R_load: R_load/(R_int + R_load) of it"
    if not any(sp.R_int is not None for sp in corners):
        return "no R_int/R_load in the model: an ideal transducer, all of the motor's power"
    return "R_load/(R_int + R_load) of the motor's power where R_int is given, else all of it"


def c_identifier(text: str) -> str:
    ident = "".join(ch if ch.isalnum() or ch == "_" else "_" for ch in text) or "regensus_model"
    if ident[0].isdigit():
        ident = "m_" + ident
    return ident


def fmu_model(system, identifier: str | None = None, tire_damping_frequency: float | None = None) -> FmuModel:
    """The FMU's view of ``system``, a :class:`QuarterCar` or a :class:`Vehicle` (half or full car).

    A quarter car with the tire damping law ``c_t(f)`` gets the constant ``c_t`` of the law at
    ``tire_damping_frequency`` [Hz] (default: the undamped wheel-hop frequency, as :func:`regensus.simulate`),
    a tunable parameter like the others. :class:`ParameterError` for a nonlinear damper (the FMU is the linear
    model) and :class:`SettingsError` for anything that is not one of these models.
    """
    if isinstance(system, QuarterCar):
        return _quarter(system, identifier, tire_damping_frequency)
    if isinstance(system, Vehicle):
        if tire_damping_frequency is not None:
            raise SettingsError(
                "tire_damping_frequency applies to a quarter car with the law c_t(f); the vehicle models take a "
                "constant c_t: leave it unset"
            )
        return _vehicle(system, identifier)
    raise SettingsError(
        f"an FMU is exported from a QuarterCar or a Vehicle (half or full car), got {type(system).__name__}; "
        "build one with QuarterCar.from_preset(name) or Vehicle.from_preset(name, model)"
    )


def _quarter(qc: QuarterCar, identifier: str | None, tdf: float | None) -> FmuModel:
    sp = qc.params
    sp.require_linear_damper("the FMU")
    fixed: dict[str, float] = {}
    if sp.c_t == "law":
        if tdf is None:
            tdf = float(natural_frequencies(sp.m_s, sp.m_u, sp.k_s, sp.k_t, sp.inertance)[1])
        elif not (isinstance(tdf, (int, float)) and not isinstance(tdf, bool) and math.isfinite(tdf) and tdf > 0):
            raise SettingsError(f"tire_damping_frequency must be a number > 0 Hz, got {tdf!r}")
        fixed["tire_damping_frequency"] = float(tdf)
    elif tdf is not None:
        raise SettingsError(
            f"tire_damping_frequency applies to the tire damping law c_t(f); this model's c_t is the constant "
            f"{float(sp.c_t):g} N·s/m: leave it unset"
        )
    values = sp.values()
    if sp.c_t == "law":
        values["c_t"] = float(qc.tire_damping(fixed["tire_damping_frequency"]))
    P = ParameterSet(
        values,
        lambda n: field_unit_info(SuspensionParameters, n),
        lambda n: field_bounds(SuspensionParameters, n),
        SuspensionParameters.model_fields,
    )
    lines = [f"r->m0[0] = {P('m_s')};", "r->a[0] = 0.0;", "r->e[0] = 0.0;"]
    lines += _corner_rates(P, sp, "", "", "", 0, P("c_t"))
    params = P.build(lambda n: values[n])
    if sp.c_t == "law":
        params = [
            Parameter(
                p.name,
                p.value,
                p.unit,
                f"tire damping, the law c_t(f) = c_t_alpha·f^c_t_beta frozen at {fixed['tire_damping_frequency']:.6g} "
                "Hz at export",
                p.lo,
                p.hi,
            )
            if p.name == "c_t"
            else p
            for p in params
        ]
    return FmuModel(
        identifier=c_identifier(identifier or qc.label or "quarter_car"),
        kind="quarter",
        label=qc.label,
        corners=("",),
        body_outputs=(Variable("body_acceleration", "m/s²", "body (sprung-mass) acceleration ẍ_s"),),
        states=(
            Variable("x_s", "m", "body displacement"),
            Variable("x_u", "m", "wheel displacement"),
            Variable("v_s", "m/s", "body velocity"),
            Variable("v_u", "m/s", "wheel velocity"),
        ),
        rates_c=P.code(lines),
        harvest_note=_harvest_note([sp]),
        parameters=params,
        fixed=fixed,
    )


def _vehicle(v: Vehicle, identifier: str | None) -> FmuModel:
    vp = v.params
    for axle in ("f", "r"):
        v.params.wheel_rates(axle)  # refuses nonlinear dampers and the c_t law, naming the axle
    values = {k: val for k, val in vp.values().items()}
    P = ParameterSet(
        values,
        lambda n: field_unit_info(VehicleParameters, n),
        lambda n: field_bounds(VehicleParameters, n),
        VehicleParameters.model_fields,
    )
    full = v.model == "full"
    lines = [f"r->m0[0] = {P('m_s')};", f"r->m0[1] = {P('I_y')};"]
    if full:
        lines.append(f"r->m0[2] = {P('I_x')};")
    table = FULL_CORNERS if full else HALF_CORNERS
    scale = "" if full else "2.0 * "
    for i, (axle, side) in enumerate(table.values()):
        sp = vp.corner(axle)
        ratio = f"pow({P(f'motion_ratio_{axle}')}, 2) * "
        lines.append(f"r->a[{i}] = {P('l_f') if axle == 'f' else '-' + P('l_r')};")
        lines.append(f"r->e[{i}] = {f'{side * 0.5!r} * ' + P(f'w_{axle}') if full else '0.0'};")
        lines += _corner_rates(P, sp, f"_{axle}", scale, ratio, i, P(f"c_t_{axle}"))
    if full:
        corners = list(table)
        for axle in ("f", "r"):
            i, j = corners.index(axle + "l"), corners.index(axle + "r")
            k = f"{P(f'k_arb_{axle}')} / pow({P(f'w_{axle}')}, 2)"
            lines += [
                f"r->karb[{i}][{i}] += {k};",
                f"r->karb[{j}][{j}] += {k};",
                f"r->karb[{i}][{j}] -= {k};",
                f"r->karb[{j}][{i}] -= {k};",
            ]
    body = [
        Variable("heave_acceleration", "m/s²", "body heave acceleration z̈ at the centre of gravity"),
        Variable("pitch_acceleration", "rad/s²", "body pitch acceleration θ̈ (nose up)"),
    ]
    if full:
        body.append(Variable("roll_acceleration", "rad/s²", "body roll acceleration φ̈ (left side up)"))
    units = {"z": "m", "theta": "rad", "phi": "rad"}
    dofs = v.dofs
    states = tuple(Variable(d, units.get(d, "m"), f"coordinate {d}") for d in dofs) + tuple(
        Variable(f"v_{d}", units.get(d, "m") + "/s", f"rate of {d}") for d in dofs
    )
    return FmuModel(
        identifier=c_identifier(identifier or f"{v.label or 'vehicle'}_{v.model}"),
        kind=v.model,
        label=v.label,
        corners=tuple(table),
        body_outputs=tuple(body),
        states=states,
        rates_c=P.code(lines),
        harvest_note=_harvest_note([vp.corner("f"), vp.corner("r")]),
        parameters=P.build(lambda n: values[n]),
    )


def check_parameter_names(model: FmuModel, names) -> None:
    """:class:`ParameterError` naming any of ``names`` that is not a parameter of ``model``."""
    known = [p.name for p in model.parameters]
    bad = [n for n in names if n not in known]
    if bad:
        raise ParameterError(f"{', '.join(bad)}: not a parameter of this FMU; its parameters: {', '.join(known)}")
