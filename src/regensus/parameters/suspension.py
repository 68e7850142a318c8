"""Suspension parameters: validation, derived values and overrides (theory §6).

One flat namespace of canonical symbols (see ``docs/nomenclature.md``) is used
by presets, the Python API and the CLI's ``--set NAME=VALUE``. Every value is
checked for finiteness and range (physical bounds for a road-vehicle corner or a
test rig that also keep the model inside float64: see the constants below);
unknown names are rejected with the list of valid ones. Derived values are computed unless set explicitly:

* inertance  ``b = (J_M + J_S) (2π / lead)²``            (theory §1.1)
* EM damping ``c_e = k_e k_f / (R_int + R_load)``         (theory §1.2)
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, PrivateAttr, ValidationError, model_validator

from regensus.checks import plausibility
from regensus.errors import ParameterError
from regensus.parameters.damper_map import DamperMap, read_damper_map
from regensus.parameters.validation import check_names, field, field_info, format_validation_error

TireDamping = float | Literal["law"]

# Bounds of the parameters. Each keeps a value physical for a road-vehicle corner or a test rig, with
# margin, and keeps every product the model forms well inside float64: with masses >= 1e-3 kg and
# stiffnesses <= 1e10 N/m the squared natural frequencies stay <= 1e13 rad²/s², and the dynamic
# stiffness, forces and energies of any road (amplitude <= 1 m) stay below ~1e30, far from 1.8e308.
#: body or wheel mass [kg]: 1 g (a bench carriage) to 100 t (a heavy-truck corner is ~10 t)
MASS_KG = (1e-3, 1e5)
#: spring and tire stiffness [N/m]: 0.01 N/m (softer than any spring) to 1e10 N/m (a rigid steel fixture)
STIFFNESS_N_M = (1e-2, 1e10)
#: damping coefficients c_s, c_e, c_t [N·s/m]: 1e8 is ~1e4 times a truck damper, in effect a rigid link
DAMPING_MAX_NS_M = 1e8
#: inertance b [kg]: 1e5 kg is ~100 times the largest inerter built
INERTANCE_MAX_KG = 1e5
#: ball-screw lead [m/rev]: 0.1 mm (finer than any ball screw) to 1 m per revolution
LEAD_M = (1e-4, 1.0)
#: rotor and screw inertia [kg·m²]: 10 kg·m² exceeds a 100 kW motor's rotor (~0.1 kg·m²)
ROTOR_INERTIA_MAX_KG_M2 = 10.0
#: linear-motor constants k_e [V·s/m] and k_f [N/A]: tubular machines have 1–500
MOTOR_CONSTANT = (1e-4, 1e4)
#: winding resistance [Ω]: 1 µΩ to 1 MΩ
WINDING_OHM = (1e-6, 1e6)
#: load resistance [Ω]: 1e9 Ω is an open circuit (0 a short)
LOAD_MAX_OHM = 1e9
#: coefficient α of the tire damping law [N·s/m·Hz^-β]: 1e-3 (no damping) to 1e8
TIRE_ALPHA = (1e-3, 1e8)
#: Coulomb friction of the damper mechanism [N]: 1e5 N is ~100 times a seized ball screw's breakaway force
FRICTION_MAX_N = 1e5
#: velocity scale v_ε of the friction's tanh smoothing [m/s]: 1e-5 m/s (near the sharp law) to 1 m/s
FRICTION_SMOOTHING_M_S = (1e-5, 1.0)
#: blow-off knee velocity [m/s]: 1 mm/s to 20 m/s (beyond any stroke velocity on a road)
BLOWOFF_VELOCITY_M_S = (1e-3, 20.0)
#: travel to a stop [m]: 1 mm to 1 m from static equilibrium
STROKE_MAX_M = (1e-3, 1.0)
#: stop stiffness [N/m]: 1e3 N/m (a soft bump rubber) to 1e9 N/m (steel on steel)
STOP_STIFFNESS_N_M = (1e3, 1e9)
#: default stop stiffness with stroke_max [N/m]: an elastomer bump stop (~1e5–1e6 N/m at full compression)
STOP_STIFFNESS_DEFAULT_N_M = 1e6
#: stop damping [N·s/m] (a dashpot acting in stop contact only): up to the parameters' damping bound
STOP_DAMPING_MAX_NS_M = DAMPING_MAX_NS_M
#: default velocity scale of the friction smoothing [m/s] (theory §10.1)
FRICTION_SMOOTHING_DEFAULT_M_S = 0.01
#: the transmissions between the ball screw and the generator (theory §10.4): ``"direct"`` (the generator turns
#: with the screw both ways) or ``"rectifier"`` (a mechanical motion rectifier: two one-way clutches, the
#: generator always turns one way and coasts when the stroke slows faster than it)
TRANSMISSIONS = ("direct", "rectifier")
Transmission = Literal["direct", "rectifier"]
#: efficiency of the quarter car's ball screw by direction of the power (theory §10.1): the smallest accepted
#: (1e-3: a screw that all but locks) to 1 (lossless, the default)
SCREW_EFFICIENCY = (1e-3, 1.0)
#: the nonlinear damper's fields (theory §10.1, §10.4) and their defaults, at which the damper is linear
LINEAR_DEFAULTS: dict[str, float | str | None] = {
    "F_c": 0.0,
    "c_fric": 0.0,
    "c_s_comp": None,
    "c_s_reb": None,
    "v_blowoff": None,
    "c_blowoff": None,
    "stroke_max": None,
    "transmission": "direct",
    "damper_map": None,
    "eta_screw_fwd": 1.0,
    "eta_screw_back": 1.0,
}
#: fields that only shape the nonlinear elements (no effect while those are off), and their defaults
SHAPE_DEFAULTS: dict[str, float] = {
    "friction_smoothing_m_s": FRICTION_SMOOTHING_DEFAULT_M_S,
    "k_stop": STOP_STIFFNESS_DEFAULT_N_M,
    "c_stop": 0.0,
}
#: the element each shaping field of :data:`SHAPE_DEFAULTS` needs, and how to switch it on
SHAPE_NEEDS: dict[str, tuple[str, str]] = {
    "friction_smoothing_m_s": ("F_c", "set F_c > 0 (N)"),
    "k_stop": ("stroke_max", "set stroke_max (m)"),
    "c_stop": ("stroke_max", "set stroke_max (m)"),
}


class SuspensionParameters(BaseModel):
    """Quarter-car and damper parameters in SI units (canonical symbols, theory §6).

    ``b`` and ``c_e`` may be left as ``None``: they are then derived from the
    ball screw (``lead``, ``J_M``, ``J_S``) and the linear motor (``k_e``,
    ``k_f``, ``R_int``, ``R_load``) respectively, or are zero when those are
    absent. Use :attr:`inertance` and :attr:`em_damping` for the values in force.
    """

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    def __init__(self, **values: Any) -> None:
        """Validate ``values``; :class:`ParameterError` in one line for unknown names, booleans or values out of range."""
        check_names(values, list(type(self).model_fields))
        try:
            super().__init__(**values)
        except ValidationError as err:
            raise ParameterError(format_validation_error(err, parameter_info(), type(self))) from None

    m_s: float = field(..., "kg", "sprung (body) mass of the quarter car", ge=MASS_KG[0], le=MASS_KG[1])
    m_u: float = field(..., "kg", "unsprung (wheel) mass, m_t in study B", ge=MASS_KG[0], le=MASS_KG[1])
    k_s: float = field(..., "N/m", "suspension spring stiffness", ge=STIFFNESS_N_M[0], le=STIFFNESS_N_M[1])
    k_t: float = field(..., "N/m", "tire vertical stiffness", ge=STIFFNESS_N_M[0], le=STIFFNESS_N_M[1])
    c_s: float = field(0.0, "N·s/m", "passive (oil / hydraulic) damping coefficient", ge=0, le=DAMPING_MAX_NS_M)
    c_e: float | None = field(
        None, "N·s/m", "electromagnetic damping as an equivalent linear coefficient", ge=0, le=DAMPING_MAX_NS_M
    )
    c_t: TireDamping = field(0.0, "N·s/m", "tire damping: a constant, or 'law' for c_t(f) = c_t_alpha·f^c_t_beta")
    c_t_alpha: float = field(
        2283.0,
        "N·s/m·Hz^-β",
        "coefficient α of the tire damping law c_t(f) = α f^β",
        ge=TIRE_ALPHA[0],
        le=TIRE_ALPHA[1],
    )
    c_t_beta: float = field(-0.9667, "1", "exponent β of the tire damping law c_t(f) = α f^β", ge=-3, le=1)
    b: float | None = field(None, "kg", "inertance of the damper's rotating parts", ge=0, le=INERTANCE_MAX_KG)
    lead: float | None = field(None, "m/rev", "ball-screw lead (travel per revolution)", ge=LEAD_M[0], le=LEAD_M[1])
    J_M: float = field(0.0, "kg·m²", "motor rotor inertia", ge=0, le=ROTOR_INERTIA_MAX_KG_M2)
    J_S: float = field(0.0, "kg·m²", "ball-screw inertia", ge=0, le=ROTOR_INERTIA_MAX_KG_M2)
    k_e: float | None = field(
        None, "V·s/m", "linear-motor back-EMF constant", ge=MOTOR_CONSTANT[0], le=MOTOR_CONSTANT[1]
    )
    k_f: float | None = field(None, "N/A", "linear-motor force constant", ge=MOTOR_CONSTANT[0], le=MOTOR_CONSTANT[1])
    R_int: float | None = field(
        None, "Ω", "linear-motor winding (internal) resistance", ge=WINDING_OHM[0], le=WINDING_OHM[1]
    )
    R_load: float = field(0.0, "Ω", "external load resistance of the linear motor", ge=0, le=LOAD_MAX_OHM)
    # nonlinear damper elements (theory §10.1); at their defaults the model is linear
    F_c: float = field(0.0, "N", "Coulomb friction of the damper mechanism, F_c·tanh(ṡ/v_ε)", ge=0, le=FRICTION_MAX_N)
    c_fric: float = field(0.0, "N·s/m", "viscous friction of the damper mechanism", ge=0, le=DAMPING_MAX_NS_M)
    friction_smoothing_m_s: float = field(
        FRICTION_SMOOTHING_DEFAULT_M_S,
        "m/s",
        "velocity scale v_ε of the Coulomb friction's tanh smoothing",
        ge=FRICTION_SMOOTHING_M_S[0],
        le=FRICTION_SMOOTHING_M_S[1],
    )
    c_s_comp: float | None = field(
        None, "N·s/m", "passive damping in compression (ṡ > 0); default c_s", ge=0, le=DAMPING_MAX_NS_M
    )
    c_s_reb: float | None = field(
        None, "N·s/m", "passive damping in rebound (ṡ < 0); default c_s", ge=0, le=DAMPING_MAX_NS_M
    )
    v_blowoff: float | None = field(
        None,
        "m/s",
        "stroke velocity of the passive damper's blow-off knee; default none",
        ge=BLOWOFF_VELOCITY_M_S[0],
        le=BLOWOFF_VELOCITY_M_S[1],
    )
    c_blowoff: float | None = field(
        None, "N·s/m", "passive damping beyond the blow-off knee (needs v_blowoff)", ge=0, le=DAMPING_MAX_NS_M
    )
    stroke_max: float | None = field(
        None,
        "m",
        "travel from static equilibrium to a stop, both ways; default no stops",
        ge=STROKE_MAX_M[0],
        le=STROKE_MAX_M[1],
    )
    k_stop: float = field(
        STOP_STIFFNESS_DEFAULT_N_M,
        "N/m",
        "stiffness of the travel stops (used with stroke_max)",
        ge=STOP_STIFFNESS_N_M[0],
        le=STOP_STIFFNESS_N_M[1],
    )
    c_stop: float = field(
        0.0,
        "N·s/m",
        "damping of the travel stops, c_stop ṡ while in stop contact (used with stroke_max)",
        ge=0,
        le=STOP_DAMPING_MAX_NS_M,
    )
    damper_map: str | None = field(
        None,
        "path",
        "CSV force–velocity map of the passive damper (columns velocity_m_s, force_n); replaces c_s, "
        "c_s_comp/c_s_reb and the blow-off",
    )

    eta_screw_fwd: float = field(
        1.0,
        "1",
        "ball-screw efficiency while the stroke drives the generator side (b, c_e): force F_g/η",
        ge=SCREW_EFFICIENCY[0],
        le=SCREW_EFFICIENCY[1],
    )
    eta_screw_back: float = field(
        1.0,
        "1",
        "ball-screw efficiency while the generator side (its flywheel b) drives the stroke: force F_g·η",
        ge=SCREW_EFFICIENCY[0],
        le=SCREW_EFFICIENCY[1],
    )

    transmission: Transmission = field(
        "direct",
        "option",
        "between screw and generator: 'direct', or 'rectifier' (two one-way clutches; the generator's inertia "
        "J_M(2π/lead)², or all of b when b is set, acts only while engaged)",
    )

    _passive_map: DamperMap | None = PrivateAttr(default=None)

    @model_validator(mode="after")
    def _check_consistency(self) -> SuspensionParameters:
        if isinstance(self.c_t, float) and not (math.isfinite(self.c_t) and 0 <= self.c_t <= DAMPING_MAX_NS_M):
            raise ValueError(f"c_t must be a number in [0, {DAMPING_MAX_NS_M:g}] N·s/m or 'law'")
        if self.b is None and self.lead is None and (self.J_M > 0 or self.J_S > 0):
            raise ValueError("J_M/J_S are set but lead is not: set lead (m/rev) to derive b, or set b")
        motor = [self.k_e, self.k_f, self.R_int]
        if self.c_e is None and any(v is not None for v in motor) and not all(v is not None for v in motor):
            raise ValueError("the linear motor needs all of k_e, k_f and R_int to derive c_e (or set c_e)")
        if self.b is None and not self.inertance <= INERTANCE_MAX_KG:
            raise ValueError(
                f"the derived inertance b = (J_M + J_S)(2π/lead)² = {self.inertance:.4g} kg exceeds "
                f"{INERTANCE_MAX_KG:g} kg: lengthen lead or lower J_M/J_S"
            )
        if self.c_e is None and not self.em_damping <= DAMPING_MAX_NS_M:
            raise ValueError(
                f"the derived EM damping c_e = k_e k_f/(R_int + R_load) = {self.em_damping:.4g} N·s/m exceeds "
                f"{DAMPING_MAX_NS_M:g} N·s/m: raise R_int or R_load, or lower k_e/k_f"
            )
        if (self.v_blowoff is None) != (self.c_blowoff is None):
            raise ValueError("the blow-off needs both v_blowoff (m/s) and c_blowoff (N·s/m): set both or neither")
        if self.v_blowoff is not None and self.c_s_comp is None and self.c_s_reb is None and self.c_s == 0:
            raise ValueError("v_blowoff/c_blowoff are set but the passive damper is 0: set c_s or c_s_comp/c_s_reb")
        if self.transmission == "rectifier" and self.em_damping == 0 and self.generator_inertance == 0:
            raise ValueError(
                "transmission = 'rectifier' needs a generator behind the clutches: set c_e (or k_e, k_f, R_int) "
                "or its inertia (J_M with lead, or b)"
            )
        lossy = [n for n in ("eta_screw_fwd", "eta_screw_back") if getattr(self, n) != 1.0]
        if lossy and self.transmission == "rectifier":
            raise ValueError(
                f"{', '.join(lossy)} < 1 with transmission = 'rectifier' is not modelled: set the screw "
                "efficiencies to 1, or use transmission = 'direct'"
            )
        if lossy and self.inertance == 0 and self.em_damping == 0:
            plausibility(
                f"{', '.join(lossy)} < 1 has no effect without a generator behind the screw: set c_e (or k_e, k_f, "
                "R_int) or b (or lead with J_M/J_S), or drop them"
            )
        if self.damper_map is not None:
            given = [n for n in ("c_s_comp", "c_s_reb", "v_blowoff", "c_blowoff") if getattr(self, n) is not None]
            if self.c_s != 0:
                given.insert(0, "c_s")
            if given:
                raise ValueError(
                    f"damper_map replaces the passive damper, but {', '.join(given)} also set it: set c_s = 0 and "
                    "leave c_s_comp/c_s_reb/v_blowoff/c_blowoff unset, or drop damper_map"
                )
            try:
                self._passive_map = read_damper_map(self.damper_map)
            except ValueError as e:  # the file's one-line refusal, as the parameter's
                raise ValueError(str(e)) from None
        for name, (needs, fix) in SHAPE_NEEDS.items():
            if getattr(self, name) != SHAPE_DEFAULTS[name] and getattr(self, needs) == LINEAR_DEFAULTS[needs]:
                plausibility(f"{name} = {getattr(self, name):g} has no effect without {needs}: {fix} or drop {name}")
        return self

    @property
    def passive_map(self) -> DamperMap | None:
        """The passive damper's force–velocity map read from ``damper_map`` (None without it; theory §10.1)."""
        return self._passive_map

    # ----------------------------------------------------------------- derived
    @property
    def generator_inertance(self) -> float:
        """Inertance of the generator side of a motion rectifier's clutches [kg] (theory §10.4): the rotor's
        ``J_M (2π/lead)²`` when ``b`` is derived from the screw, else all of ``b`` (set directly, it is taken as
        the generator's). The rest, ``J_S (2π/lead)²``, stays on the stroke."""
        if self.b is None and self.lead is not None:
            return self.J_M * (2.0 * math.pi / self.lead) ** 2
        return self.inertance

    @property
    def inertance(self) -> float:
        """Inertance in force [kg]: ``b`` if set, else ``(J_M + J_S)(2π/lead)²``, else 0 (theory §1.1)."""
        if self.b is not None:
            return self.b
        if self.lead is None:
            return 0.0
        return (self.J_M + self.J_S) * (2.0 * math.pi / self.lead) ** 2

    @property
    def em_damping(self) -> float:
        """EM damping in force [N·s/m]: ``c_e`` if set, else ``k_e k_f/(R_int+R_load)``, else 0 (theory §1.2)."""
        if self.c_e is not None:
            return self.c_e
        if self.k_e is None or self.k_f is None or self.R_int is None:  # the validator requires all or none
            return 0.0
        return self.k_e * self.k_f / (self.R_int + self.R_load)

    @property
    def damper_is_linear(self) -> bool:
        """Whether the damper is linear: no friction, no asymmetric, blow-off or mapped damper, no stops, a lossless
        screw (theory §10.1); an asymmetric pair equal to ``c_s`` is linear. Then the exact linear time stepping
        applies."""
        if self.F_c != 0 or self.c_fric != 0 or self.stroke_max is not None or self.v_blowoff is not None:
            return False
        if self.transmission != "direct" or self.damper_map is not None:
            return False
        if self.eta_screw_fwd != 1.0 or self.eta_screw_back != 1.0:
            return False
        return all(c is None or c == self.c_s for c in (self.c_s_comp, self.c_s_reb))

    @property
    def nonlinear_elements(self) -> list[str]:
        """Names of the nonlinear damper's parameters that are set (theory §10.1)."""
        return [k for k, v in LINEAR_DEFAULTS.items() if getattr(self, k) != v]

    def require_linear_damper(self, what: str) -> None:
        """:class:`ParameterError` when the damper is nonlinear (friction, asymmetric or blow-off damper, stops)
        for a linear analysis ``what``."""
        if not self.damper_is_linear:
            raise ParameterError(
                f"{what} is linear but {', '.join(self.nonlinear_elements)} set a nonlinear damper: "
                "use simulate or loop, or leave those unset"
            )

    @property
    def load_fraction(self) -> float:
        """Share of the motor's absorbed power delivered to ``R_load`` [-]: ``R_load/(R_int+R_load)``.

        1 when no winding resistance is given (an ideal transducer)."""
        if self.R_int is None:
            return 1.0
        return self.R_load / (self.R_int + self.R_load)

    def tire_damping_at(self, f_hz):
        """Tire damping at an excitation frequency.

        Parameters
        ----------
        f_hz : float or array_like
            Excitation frequency [Hz], > 0 for the law.

        Returns
        -------
        numpy.ndarray
            ``c_t`` [N·s/m], the shape of ``f_hz``: the law ``c_t(f) = α f^β``
            (``α = c_t_alpha``, ``β = c_t_beta``), or the constant ``c_t``
            repeated.

        Raises
        ------
        ParameterError
            With the law, for a frequency <= 0.

        References
        ----------
        .. [1] regensus theory manual, docs/theory.md §1.2.
        """
        import numpy as np

        f = np.asarray(f_hz, dtype=float)
        if self.c_t == "law":
            if np.any(f <= 0):
                raise ParameterError("the tire damping law c_t(f) needs frequencies > 0 Hz")
            return self.c_t_alpha * f**self.c_t_beta
        return np.full_like(f, float(self.c_t))

    # --------------------------------------------------------------- overrides
    def with_overrides(self, overrides: Mapping[str, Any] | None = None, /, **changes: Any) -> SuspensionParameters:
        """A copy with parameters changed.

        Parameters
        ----------
        overrides : mapping of str to value, optional
            Canonical names and their values [SI].
        **changes
            More canonical names and values [SI] (applied after ``overrides``).

        Returns
        -------
        SuspensionParameters

        Raises
        ------
        ParameterError
            For an unknown name, a value that is not a number, or one out of its range.
        """
        merged = {**check_names(overrides if overrides is not None else {}, parameter_names()), **changes}
        return make_parameters({**self.model_dump(exclude_unset=False), **check_names(merged, parameter_names())})

    def values(self) -> dict[str, Any]:
        """Every canonical parameter with derived ``b``/``c_e`` filled in."""
        d = self.model_dump()
        d["b"] = self.inertance
        d["c_e"] = self.em_damping
        return d


def parameter_names() -> list[str]:
    """The canonical parameter names accepted by presets, the API and ``--set``."""
    return list(SuspensionParameters.model_fields)


def parameter_info() -> dict[str, dict[str, str]]:
    """Unit and description of every canonical parameter."""
    return field_info(SuspensionParameters)


def make_parameters(values: Mapping[str, Any]) -> SuspensionParameters:
    """Validate ``values`` into :class:`SuspensionParameters`, raising :class:`ParameterError`."""
    values = check_names(values, parameter_names())
    try:
        return SuspensionParameters(**values)
    except ValidationError as err:
        raise ParameterError(format_validation_error(err, parameter_info(), SuspensionParameters)) from None
