"""Vehicle parameters: the body, and each axle's corner in the quarter car's symbols (theory §9.1).

A full car (7 DOF) or half car (4 DOF) is a body — sprung mass ``m_s``, pitch and
roll inertias ``I_y``, ``I_x``, the centre of gravity ``l_f`` behind the front
axle and ``l_r`` ahead of the rear axle, track widths ``w_f``, ``w_r``, anti-roll
bars ``k_arb_f``, ``k_arb_r`` — on four corners. Every corner symbol of
:class:`~regensus.parameters.suspension.SuspensionParameters` except ``m_s``
exists once per axle with the suffix ``_f`` (front) or ``_r`` (rear): ``m_u_f``,
``k_s_r``, ``c_e_f``, ``lead_r``, … (the left and right corners of an axle are
alike). The corner's damper is any transducer of the quarter car: passive ``c_s``,
a rotary EMD (``c_e`` with ``lead``, ``J_M``, ``J_S`` giving its inertance ``b``),
a linear motor (``k_e``, ``k_f``, ``R_int``, ``R_load``), or a hybrid of these.

Spring, damper and inerter values are given where they act (at the damper) and
taken to the wheel by the axle's motion ratio ``r = damper travel / wheel
travel``: ``k_wheel = r² k``, ``c_wheel = r² c``, ``b_wheel = r² b`` (the
virtual-work transformation). Tire values are at the wheel.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar, Literal

from pydantic import BaseModel, ConfigDict, ValidationError, create_model

from regensus.errors import ParameterError
from regensus.parameters.suspension import LINEAR_DEFAULTS, MASS_KG, SuspensionParameters, make_parameters
from regensus.parameters.validation import check_names, field, field_info, format_validation_error

Axle = Literal["f", "r"]
AXLES: tuple[Axle, Axle] = ("f", "r")
AXLE_NAMES = {"f": "front", "r": "rear"}

#: pitch and roll inertia [kg·m²]: 1e-3 (a bench model) to 1e7 (above a loaded truck's pitch inertia ~1e6)
INERTIA_KG_M2 = (1e-3, 1e7)
#: centre-of-gravity distance to an axle [m]: 1 cm to 20 m (a long bus has a 7 m wheelbase)
AXLE_DISTANCE_M = (1e-2, 20.0)
#: track width [m]: 5 cm (a model car) to 5 m (a mining truck)
TRACK_WIDTH_M = (5e-2, 5.0)
#: anti-roll bar stiffness [N·m/rad of axle roll]: 0 (none) to 1e8 (a rigid bar on a truck axle is ~1e6)
ANTI_ROLL_MAX_NM_RAD = 1e8
#: motion ratio (damper travel / wheel travel): 0.1 to 10 (cars have 0.5–1)
MOTION_RATIO = (0.1, 10.0)

#: the nonlinear damper's fields of a corner (theory §10.1): the vehicle models refuse them when set
NONLINEAR_FIELDS = tuple(LINEAR_DEFAULTS)

#: the quarter-car symbols that exist once per axle (every one but the body mass)
CORNER_SYMBOLS: tuple[str, ...] = tuple(n for n in SuspensionParameters.model_fields if n != "m_s")


def _body_fields() -> dict[str, Any]:
    return {
        "m_s": (float, field(..., "kg", "sprung (body) mass of the whole vehicle", ge=MASS_KG[0], le=MASS_KG[1])),
        "I_y": (
            float,
            field(
                ..., "kg·m²", "body pitch inertia about the centre of gravity", ge=INERTIA_KG_M2[0], le=INERTIA_KG_M2[1]
            ),
        ),
        "I_x": (
            float,
            field(
                ..., "kg·m²", "body roll inertia about the centre of gravity", ge=INERTIA_KG_M2[0], le=INERTIA_KG_M2[1]
            ),
        ),
        "l_f": (
            float,
            field(..., "m", "centre of gravity behind the front axle", ge=AXLE_DISTANCE_M[0], le=AXLE_DISTANCE_M[1]),
        ),
        "l_r": (
            float,
            field(..., "m", "centre of gravity ahead of the rear axle", ge=AXLE_DISTANCE_M[0], le=AXLE_DISTANCE_M[1]),
        ),
        "w_f": (float, field(..., "m", "front track width", ge=TRACK_WIDTH_M[0], le=TRACK_WIDTH_M[1])),
        "w_r": (float, field(..., "m", "rear track width", ge=TRACK_WIDTH_M[0], le=TRACK_WIDTH_M[1])),
        "k_arb_f": (
            float,
            field(
                0.0, "N·m/rad", "front anti-roll bar stiffness (per radian of axle roll)", ge=0, le=ANTI_ROLL_MAX_NM_RAD
            ),
        ),
        "k_arb_r": (
            float,
            field(
                0.0, "N·m/rad", "rear anti-roll bar stiffness (per radian of axle roll)", ge=0, le=ANTI_ROLL_MAX_NM_RAD
            ),
        ),
    }


def _axle_fields() -> dict[str, Any]:
    out: dict[str, Any] = {}
    for axle in AXLES:
        for name in CORNER_SYMBOLS:
            f = SuspensionParameters.model_fields[name]
            unit = str(f.json_schema_extra["unit"])  # type: ignore[index]
            constraints = {}
            for m in f.metadata:
                for attr in ("ge", "gt", "le", "lt"):
                    v = getattr(m, attr, None)
                    if v is not None:
                        constraints[attr] = v
            default = ... if f.is_required() else f.default
            out[f"{name}_{axle}"] = (
                f.annotation,
                field(default, unit, f"{AXLE_NAMES[axle]} corner: {f.description}", **constraints),
            )
        out[f"motion_ratio_{axle}"] = (
            float,
            field(
                1.0,
                "1",
                f"{AXLE_NAMES[axle]} motion ratio: damper (and spring) travel per wheel travel",
                ge=MOTION_RATIO[0],
                le=MOTION_RATIO[1],
            ),
        )
    return out


class _VehicleBase(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    axles: ClassVar[tuple[Axle, Axle]] = AXLES

    def __init__(self, **values: Any) -> None:
        """Validate ``values``; :class:`ParameterError` in one line for unknown names, booleans or values out of range."""
        check_names(values, list(type(self).model_fields))
        try:
            super().__init__(**values)
        except ValidationError as err:
            raise ParameterError(format_validation_error(err, vehicle_parameter_info(), type(self))) from None
        for axle in AXLES:  # each axle's corner must be a valid quarter car (consistency of the damper's symbols)
            self.corner(axle)

    @property
    def wheelbase(self) -> float:
        """``l_f + l_r`` [m]."""
        return float(self.l_f + self.l_r)  # type: ignore[attr-defined]

    def corner_values(self, axle: Axle) -> dict[str, Any]:
        """The quarter-car symbols of one corner of ``axle`` (``"f"`` or ``"r"``), as given (at the damper)."""
        if axle not in AXLES:
            raise ParameterError(f"axle must be 'f' (front) or 'r' (rear), got {axle!r}")
        return {name: getattr(self, f"{name}_{axle}") for name in CORNER_SYMBOLS}

    def static_corner_mass(self, axle: Axle) -> float:
        """The body mass a corner of ``axle`` carries at rest [kg]: ``m_s l_r / (2 L)`` front, ``m_s l_f / (2 L)`` rear."""
        share = self.l_r if axle == "f" else self.l_f  # type: ignore[attr-defined]
        return float(self.m_s * share / (2.0 * self.wheelbase))  # type: ignore[attr-defined]

    def corner(self, axle: Axle) -> SuspensionParameters:
        """One corner of ``axle`` as the quarter car's parameters, as given (at the damper), with the corner's
        static share of the body mass as ``m_s`` (:meth:`static_corner_mass`).

        Raises :class:`ParameterError` when the corner's damper symbols are inconsistent (e.g. ``J_M_f``
        without ``lead_f``), naming the axle.
        """
        values = {"m_s": self.static_corner_mass(axle), **self.corner_values(axle)}
        try:
            return make_parameters(values)
        except ParameterError as e:
            raise ParameterError(f"{AXLE_NAMES[axle]} corner (symbols ending in _{axle}): {e}") from None

    def wheel_rates(self, axle: Axle) -> dict[str, float]:
        """Spring, damping and inertance of one corner of ``axle`` at the wheel: ``k_s``, ``c_s``, ``c_e``, ``b``
        (motion ratio ``r``: ``r²`` times the damper's values), and ``m_u``, ``k_t``, ``c_t`` (at the wheel).

        ``c_t`` is the constant tire damping; a corner with the law ``c_t(f)`` raises :class:`ParameterError`
        (the vehicle models take a constant tire damping)."""
        p = self.corner(axle)
        nonlinear = p.nonlinear_elements
        if nonlinear:
            raise ParameterError(
                f"{', '.join(f'{n}_{axle}' for n in nonlinear)}: the linear half and full car (modes, random road, "
                "route, study vehicle, FMU) take linear dampers (friction, asymmetric dampers, stops and damper maps "
                "run in the time domain: simulate)"
            )
        r2 = float(getattr(self, f"motion_ratio_{axle}")) ** 2
        if p.c_t == "law":
            raise ParameterError(
                f"c_t_{axle} = 'law': the vehicle models need a constant tire damping (the c_t(f) law runs on the random "
                f"road only: regensus random, a route's ISO segments); set c_t_{axle} to a number"
            )
        return {
            "m_u": p.m_u,
            "k_s": r2 * p.k_s,
            "c_s": r2 * p.c_s,
            "c_e": r2 * p.em_damping,
            "b": r2 * p.inertance,
            "k_t": p.k_t,
            "c_t": float(p.c_t),
        }

    def values(self) -> dict[str, Any]:
        """Every canonical parameter with each axle's derived ``b_<axle>`` and ``c_e_<axle>`` filled in (at the damper)."""
        d = self.model_dump()
        for axle in AXLES:
            p = self.corner(axle)
            d[f"b_{axle}"] = p.inertance
            d[f"c_e_{axle}"] = p.em_damping
        return d

    def with_overrides(self, overrides: Mapping[str, Any] | None = None, /, **changes: Any) -> VehicleParameters:
        """A copy with parameters changed (canonical vehicle names, SI); :class:`ParameterError` for unknown names."""
        merged = {**check_names(overrides if overrides is not None else {}, vehicle_parameter_names()), **changes}
        return make_vehicle_parameters({**self.model_dump(), **check_names(merged, vehicle_parameter_names())})


VehicleParameters = create_model(
    "VehicleParameters",
    __base__=_VehicleBase,
    __doc__="Body and per-axle corner parameters of a half or full car in SI units (theory §9.1, §9.5).",
    **_body_fields(),
    **_axle_fields(),
)


def vehicle_parameter_names() -> list[str]:
    """The canonical vehicle parameter names (body, then ``<symbol>_f``, ``<symbol>_r``) accepted by presets and ``--set``."""
    return list(VehicleParameters.model_fields)


def vehicle_parameter_info() -> dict[str, dict[str, str]]:
    """Unit, description and range of every vehicle parameter."""
    return field_info(VehicleParameters)


def make_vehicle_parameters(values: Mapping[str, Any]) -> Any:
    """Validate ``values`` into :class:`VehicleParameters`, raising :class:`ParameterError` in one line."""
    return VehicleParameters(**check_names(values, vehicle_parameter_names()))
