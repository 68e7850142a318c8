"""Parameters of the study-A harvesting chain (theory §3, §6): PMSM, rectifier, buck-boost, store, screw.

Flat canonical names, settable with ``--set NAME=VALUE`` like the suspension
parameters (the two sets share one namespace; see ``docs/nomenclature.md``).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, ValidationError, model_validator

from regensus.errors import ParameterError
from regensus.parameters.validation import check_names, field, field_info, format_validation_error


class ElectricalParameters(BaseModel):
    """PMSM → three-phase diode bridge + C_in → inverting buck-boost → battery or supercapacitor.

    Every value has an upper bound beyond any machine of this kind (and a lower bound where the
    model needs one: ``R_bat`` >= 1 µΩ keeps ``(v_o − V_oc)/R_bat`` above rounding, inductances >= 1 pH and
    capacitances >= 1 fF keep every reciprocal and time constant finite); combinations the
    time-domain kernels cannot integrate are refused when a run starts (``docs/power-chain.md`` §11).
    """

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    # PMSM (theory §3.1): star connected, surface magnets (L_d = L_q = L_s)
    r_s: float = field(..., "Ω", "PMSM stator resistance per phase", gt=0, le=100)
    L_s: float = field(..., "H", "PMSM synchronous inductance per phase", ge=1e-12, le=1)
    K_e: float = field(..., "V·s/rad", "PMSM phase back-EMF peak per mechanical rad/s (= p ψ_f)", gt=0, le=100)
    p: int = field(..., "1", "PMSM pole pairs", ge=1, le=64)
    # rectifier and DC link
    C_in: float = field(..., "F", "DC-link (rectifier filter) capacitance", ge=1e-15, le=10)
    V_f: float = field(0.7, "V", "diode threshold voltage of the piecewise-linear diode (all diodes)", ge=0, le=5)
    R_d: float = field(0.01, "Ω", "diode on-state slope resistance (all diodes)", ge=0, le=10)
    # inverting buck-boost (theory §3.2)
    L_f: float = field(..., "H", "buck-boost inductor", ge=1e-12, le=1)
    R_Lf: float = field(0.05, "Ω", "series resistance of the buck-boost inductor", ge=0, le=10)
    R_on: float = field(0.05, "Ω", "MOSFET on-state resistance", ge=0, le=10)
    C_out: float = field(..., "F", "buck-boost output capacitance", ge=1e-15, le=10)
    f_pwm: float = field(10e3, "Hz", "PWM switching frequency", gt=10, le=1e6)
    # store
    store: Literal["battery", "supercap"] = field(
        "battery", "-", "energy store: 'battery' (fixed V_oc) or 'supercap' (V_oc = V_oc + q/C_sc)"
    )
    V_oc: float = field(..., "V", "store open-circuit voltage (supercapacitor: initial voltage)", ge=0, le=1000)
    R_bat: float = field(..., "Ω", "store internal resistance (battery) or ESR (supercapacitor)", ge=1e-6, le=100)
    Q_bat: float = field(7.0, "A·h", "battery capacity, for the state of charge", gt=0, le=1e5)
    SOC_0: float = field(0.5, "1", "initial battery state of charge", ge=0, le=1)
    C_sc: float = field(10.0, "F", "supercapacitor capacitance (store = 'supercap')", ge=1e-15, le=1e5)
    # mechanics of the transducer
    eta_screw: float = field(0.90, "1", "ball-screw efficiency (theory §3.4)", gt=0, le=1)
    # controller (theory §3.3)
    K_p: float = field(0.2, "1/(N·m)", "PI proportional gain from torque error to duty", ge=0, le=1e4)
    K_i: float = field(150.0, "1/(N·m·s)", "PI integral gain from torque error to duty", ge=0, le=1e8)
    duty_min: float = field(0.0, "1", "lowest duty the controller may set", ge=0, lt=1)
    duty_max: float = field(0.9, "1", "highest duty the controller may set", gt=0, lt=1)
    f_ctrl: float | None = field(
        None, "Hz", "controller sample rate, at most f_pwm (default: once per PWM period)", gt=0, le=1e6
    )
    encoder_lines: int = field(
        0, "1", "encoder lines for angle quantisation (x4 counts; 0 = ideal angle)", ge=0, le=10_000_000
    )
    speed_window: int = field(
        10, "1", "controller periods over which the encoder speed is differenced", ge=1, le=100_000
    )
    adc_bits: int = field(0, "1", "ADC resolution of the current sensing (0 = ideal)", ge=0, le=24)
    adc_range: float = field(20.0, "A", "ADC full scale of the phase-current sensing (±)", gt=0, le=1e4)

    @model_validator(mode="after")
    def _check(self) -> ElectricalParameters:
        if self.duty_min >= self.duty_max:
            raise ValueError(f"duty_min ({self.duty_min}) must be below duty_max ({self.duty_max})")
        if self.f_ctrl is not None and self.f_ctrl > self.f_pwm * (1 + 1e-12):
            raise ValueError(
                f"f_ctrl ({self.f_ctrl:g} Hz) must be at most f_pwm ({self.f_pwm:g} Hz): the controller samples "
                "at most once per PWM period"
            )
        return self

    @property
    def psi_f(self) -> float:
        """Magnet flux linkage ψ_f = K_e / p [V·s/rad electrical]."""
        return self.K_e / self.p


def electrical_names() -> list[str]:
    """The electrical-chain parameter names (part of the ``--set`` namespace)."""
    return list(ElectricalParameters.model_fields)


def electrical_info() -> dict[str, dict[str, str]]:
    """Unit and description of every electrical-chain parameter."""
    return field_info(ElectricalParameters)


def make_electrical(values: Mapping[str, Any]) -> ElectricalParameters:
    """Validate electrical-chain values into :class:`ElectricalParameters`, raising :class:`ParameterError`."""
    check_names(values, electrical_names())
    try:
        return ElectricalParameters(**values)
    except ValidationError as err:
        raise ParameterError(format_validation_error(err, electrical_info(), ElectricalParameters)) from None
