"""Parameters of the study-A harvesting chain (SPEC §3, §6): PMSM, rectifier, buck-boost, store, screw.

Flat canonical names, settable with ``--set NAME=VALUE`` like the suspension
parameters (the two sets share one namespace; see ``docs/nomenclature.md``).
"""

from __future__ import annotations

from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, model_validator


def _f(default, unit, description, **constraints):
    return Field(default, description=description, json_schema_extra={"unit": unit}, **constraints)


class ElectricalParameters(BaseModel):
    """PMSM → three-phase diode bridge + C_in → inverting buck-boost → battery or supercapacitor."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    # PMSM (SPEC §3.1): star connected, surface magnets (L_d = L_q = L_s)
    r_s: float = _f(..., "Ω", "PMSM stator resistance per phase", gt=0)
    L_s: float = _f(..., "H", "PMSM synchronous inductance per phase", gt=0)
    K_e: float = _f(..., "V·s/rad", "PMSM phase back-EMF peak per mechanical rad/s (= p ψ_f)", gt=0)
    p: int = _f(..., "1", "PMSM pole pairs", ge=1, le=64)
    # rectifier and DC link
    C_in: float = _f(..., "F", "DC-link (rectifier filter) capacitance", gt=0)
    V_f: float = _f(0.7, "V", "diode threshold voltage of the piecewise-linear diode (all diodes)", ge=0, le=5)
    R_d: float = _f(0.01, "Ω", "diode on-state slope resistance (all diodes)", ge=0, le=10)
    # inverting buck-boost (SPEC §3.2)
    L_f: float = _f(..., "H", "buck-boost inductor", gt=0)
    R_Lf: float = _f(0.05, "Ω", "series resistance of the buck-boost inductor", ge=0)
    R_on: float = _f(0.05, "Ω", "MOSFET on-state resistance", ge=0)
    C_out: float = _f(..., "F", "buck-boost output capacitance", gt=0)
    f_pwm: float = _f(10e3, "Hz", "PWM switching frequency", gt=10, le=1e6)
    # store
    store: Literal["battery", "supercap"] = _f("battery", "-", "energy store: 'battery' (fixed V_oc) or 'supercap' (V_oc = V_oc + q/C_sc)")
    V_oc: float = _f(..., "V", "store open-circuit voltage (supercapacitor: initial voltage)", ge=0)
    R_bat: float = _f(..., "Ω", "store internal resistance (battery) or ESR (supercapacitor)", gt=0)
    Q_bat: float = _f(7.0, "A·h", "battery capacity, for the state of charge", gt=0)
    SOC_0: float = _f(0.5, "1", "initial battery state of charge", ge=0, le=1)
    C_sc: float = _f(10.0, "F", "supercapacitor capacitance (store = 'supercap')", gt=0)
    # mechanics of the transducer
    eta_screw: float = _f(0.90, "1", "ball-screw efficiency (SPEC §3.4)", gt=0, le=1)
    # controller (SPEC §3.3)
    K_p: float = _f(0.2, "1/(N·m)", "PI proportional gain from torque error to duty", ge=0)
    K_i: float = _f(150.0, "1/(N·m·s)", "PI integral gain from torque error to duty", ge=0)
    duty_min: float = _f(0.0, "1", "lowest duty the controller may set", ge=0, lt=1)
    duty_max: float = _f(0.9, "1", "highest duty the controller may set", gt=0, lt=1)
    f_ctrl: float | None = _f(None, "Hz", "controller sample rate (default: once per PWM period)", gt=0)
    encoder_lines: int = _f(0, "1", "encoder lines for angle quantisation (x4 counts; 0 = ideal angle)", ge=0)
    speed_window: int = _f(10, "1", "controller periods over which the encoder speed is differenced", ge=1)
    adc_bits: int = _f(0, "1", "ADC resolution of the current sensing (0 = ideal)", ge=0, le=24)
    adc_range: float = _f(20.0, "A", "ADC full scale of the phase-current sensing (±)", gt=0)

    @model_validator(mode="after")
    def _check(self) -> "ElectricalParameters":
        if self.duty_min >= self.duty_max:
            raise ValueError(f"duty_min ({self.duty_min}) must be below duty_max ({self.duty_max})")
        return self

    @property
    def psi_f(self) -> float:
        """Magnet flux linkage ψ_f = K_e / p [V·s/rad electrical]."""
        return self.K_e / self.p


def electrical_names() -> list[str]:
    return list(ElectricalParameters.model_fields)


def electrical_info() -> dict[str, dict[str, str]]:
    return {n: {"unit": f.json_schema_extra["unit"], "description": f.description}
            for n, f in ElectricalParameters.model_fields.items()}
