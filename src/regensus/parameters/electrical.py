"""Parameters of the study-A harvesting chain (theory §3, §6): PMSM, rectifier, buck-boost, store, screw.

Flat canonical names, settable with ``--set NAME=VALUE`` like the suspension
parameters (the two sets share one namespace; see ``docs/nomenclature.md``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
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
    V_oc: float = field(
        ...,
        "V",
        "store open-circuit voltage (supercapacitor: initial voltage; battery with an OCV table: OCV(SOC_0), "
        "set from the table)",
        ge=0,
        le=1000,
    )
    R_bat: float = field(..., "Ω", "store internal resistance (battery) or ESR (supercapacitor)", ge=1e-6, le=100)
    Q_bat: float = field(7.0, "A·h", "battery capacity, for the state of charge", gt=0, le=1e5)
    SOC_0: float = field(0.5, "1", "initial battery state of charge", ge=0, le=1)
    C_sc: float = field(10.0, "F", "supercapacitor capacitance (store = 'supercap')", ge=1e-15, le=1e5)
    ocv_soc: tuple[float, ...] | None = field(
        None, "1", "battery OCV table: state of charge breakpoints, increasing in [0, 1] (with ocv_v)"
    )
    ocv_v: tuple[float, ...] | None = field(
        None, "V", "battery OCV table: open-circuit voltage at each ocv_soc, non-decreasing (with ocv_soc)"
    )
    ocv_table: str | None = field(
        None, "-", "battery OCV table as a CSV file with the columns soc, ocv_v (instead of ocv_soc, ocv_v)"
    )
    soc_max: float | None = field(
        None, "1", "charge limit: the converter is disabled while the state of charge is >= soc_max", gt=0, le=1
    )
    I_charge_max: float | None = field(
        None, "A", "store charge-current limit (caps the torque reference at I_charge_max u_bat / |ω|)", gt=0, le=1e5
    )
    # generator and converter limits (theory §10)
    T_max: float | None = field(None, "N·m", "generator torque limit: T_ref is clipped to ±T_max", gt=0, le=1e4)
    I_max: float | None = field(
        None, "A", "converter peak inductor current limit (cycle by cycle: the switch turns off at I_max)", gt=0, le=1e5
    )
    V_dc_max: float | None = field(
        None, "V", "DC-link over-voltage threshold: the converter runs at duty_max while v_dc > V_dc_max", gt=0, le=1e4
    )
    # the machine's rating (theory §3.6): read only by the plausibility check after a run, never by the model
    P_rated: float | None = field(
        None, "W", "machine's rated (continuous) power: a run whose mean generator power exceeds it warns", gt=0, le=1e7
    )
    T_rated: float | None = field(
        None, "N·m", "machine's rated (continuous) torque: a run whose RMS torque exceeds it warns", gt=0, le=1e5
    )
    omega_max_rated: float | None = field(
        None, "rad/s", "machine's maximum speed: a run whose peak rotor speed exceeds it warns", gt=0, le=1e6
    )
    # mechanics of the transducer
    eta_screw: float = field(0.90, "1", "ball-screw efficiency (theory §3.4)", gt=0, le=1)
    # controller (theory §3.3)
    K_p: float | None = field(
        None,
        "1",
        "current loop's proportional gain, A of converter current per A of error (default: the rule)",
        ge=0,
        le=1e4,
    )
    K_i: float | None = field(
        None,
        "1/s",
        "current loop's integral gain (default: the rule of theory §3.3 from L_s, C_in, f_pwm)",
        ge=0,
        le=1e8,
    )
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

    @model_validator(mode="before")
    @classmethod
    def _ocv(cls, data: Any) -> Any:
        """Read the OCV table (inline or from CSV), check it, and set ``V_oc`` to OCV(SOC_0)."""
        if not isinstance(data, Mapping):
            return data
        path, soc, ocv = data.get("ocv_table"), data.get("ocv_soc"), data.get("ocv_v")
        if path is None and soc is None and ocv is None:
            return data
        data = dict(data)
        if path is not None:
            if not isinstance(path, str | Path):
                raise ValueError(f"ocv_table must be the path of a CSV file, got {type(path).__name__}")
            f_soc, f_ocv = read_ocv_table(path)
            if (soc is not None or ocv is not None) and (
                _as_tuple(soc, "ocv_soc") != f_soc or _as_tuple(ocv, "ocv_v") != f_ocv
            ):
                raise ValueError(
                    "give the OCV table either as ocv_table (a CSV file) or as ocv_soc and ocv_v, not both"
                )
            soc, ocv = f_soc, f_ocv
            data["ocv_table"] = str(path)
        if soc is None or ocv is None:
            raise ValueError("an OCV table needs both ocv_soc [1] and ocv_v [V], one value each")
        soc, ocv = check_ocv_table(_as_tuple(soc, "ocv_soc"), _as_tuple(ocv, "ocv_v"), "the OCV table")
        if data.get("store", "battery") != "battery":
            raise ValueError(
                "an OCV table is a battery model: use store = 'battery' (a supercapacitor has V_oc + q/C_sc)"
            )
        data["ocv_soc"], data["ocv_v"] = soc, ocv
        soc_0 = data.get("SOC_0", cls.model_fields["SOC_0"].default)
        if isinstance(soc_0, int | float) and not isinstance(soc_0, bool) and math.isfinite(soc_0):
            data["V_oc"] = float(np.interp(soc_0, soc, ocv))
        return data

    @model_validator(mode="after")
    def _check(self) -> ElectricalParameters:
        if self.duty_min >= self.duty_max:
            raise ValueError(f"duty_min ({self.duty_min}) must be below duty_max ({self.duty_max})")
        if self.f_ctrl is not None and self.f_ctrl > self.f_pwm * (1 + 1e-12):
            raise ValueError(
                f"f_ctrl ({self.f_ctrl:g} Hz) must be at most f_pwm ({self.f_pwm:g} Hz): the controller samples "
                "at most once per PWM period"
            )
        if self.soc_max is not None and self.soc_max <= self.SOC_0:
            raise ValueError(
                f"soc_max ({self.soc_max}) must be above SOC_0 ({self.SOC_0}): the battery would start full"
            )
        return self

    @property
    def has_ocv_table(self) -> bool:
        """True if the battery's open-circuit voltage follows an OCV(SOC) table."""
        return self.ocv_soc is not None

    def open_circuit_voltage(self, q: Any) -> np.ndarray:
        """Store open-circuit voltage [V] after the charge ``q`` [C] into it: the OCV table at
        ``SOC = SOC_0 + q / (3600 Q_bat)`` (held at its end values outside it), ``V_oc + q/C_sc`` for a
        supercapacitor, ``V_oc`` for a battery without a table."""
        q = np.asarray(q, dtype=float)
        if self.ocv_soc is not None and self.ocv_v is not None:
            return np.interp(self.SOC_0 + q / (3600.0 * self.Q_bat), self.ocv_soc, self.ocv_v)
        inv_c = 1.0 / self.C_sc if self.store == "supercap" else 0.0
        return self.V_oc + q * inv_c

    def chemical_energy(self, q: float) -> float:
        """Energy [J] into the store's open-circuit voltage for the charge ``q`` [C] from the start,
        ``∫_0^q V_oc(q') dq'`` (exact for the piecewise-linear OCV table: trapezoids between its breakpoints)."""
        if self.ocv_soc is None or self.ocv_v is None:
            inv_c = 1.0 / self.C_sc if self.store == "supercap" else 0.0
            return float(self.V_oc * q + 0.5 * inv_c * q * q)
        k = 3600.0 * self.Q_bat
        s0, s1 = self.SOC_0, self.SOC_0 + q / k
        lo, hi = min(s0, s1), max(s0, s1)
        xs = np.array([lo, *[x for x in self.ocv_soc if lo < x < hi], hi])
        vs = np.interp(xs, self.ocv_soc, self.ocv_v)
        e = float(np.sum(0.5 * (vs[1:] + vs[:-1]) * np.diff(xs))) * k
        return e if s1 >= s0 else -e

    @property
    def psi_f(self) -> float:
        """Magnet flux linkage ψ_f = K_e / p [V·s/rad electrical]."""
        return self.K_e / self.p


#: largest OCV table file read into memory [bytes]; a table is a few hundred bytes
MAX_OCV_TABLE_BYTES = 2**20


def _as_tuple(values: Any, name: str) -> tuple[float, ...]:
    if isinstance(values, str | bytes) or not isinstance(values, Sequence | np.ndarray):
        raise ValueError(f"{name} must be a list of numbers, got {type(values).__name__}")
    out = []
    for v in values:
        if isinstance(v, bool | np.bool_) or not isinstance(v, int | float | np.integer | np.floating):
            raise ValueError(f"{name} must be a list of numbers, got an element of type {type(v).__name__}")
        out.append(float(v))
    return tuple(out)


def check_ocv_table(
    soc: Sequence[float], ocv: Sequence[float], what: str
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The OCV table as two tuples, checked: at least 2 points, one OCV per SOC, finite, SOC strictly increasing
    in [0, 1], OCV non-decreasing in [0, 1000] V. Raises ValueError in one line naming the first bad row."""
    s = np.asarray(soc, dtype=float)
    v = np.asarray(ocv, dtype=float)
    if s.size != v.size:
        raise ValueError(f"{what} has {s.size} SOC values and {v.size} OCV values: give one OCV per SOC")
    if s.size < 2:
        raise ValueError(f"{what} needs at least 2 points (SOC, OCV), got {s.size}")
    if s.size > 10_000:
        raise ValueError(f"{what} has {s.size} points, more than 10000: thin the table")
    bad = np.flatnonzero(~(np.isfinite(s) & np.isfinite(v)))
    if bad.size:
        raise ValueError(f"{what}: row {bad[0]} is not finite: give finite SOC [1] and OCV [V]")
    bad = np.flatnonzero((s < 0) | (s > 1))
    if bad.size:
        raise ValueError(f"{what}: the SOC of row {bad[0]} ({s[bad[0]]:g}) is outside [0, 1]")
    bad = np.flatnonzero(np.diff(s) <= 0)
    if bad.size:
        raise ValueError(f"{what}: the SOC must increase strictly, but row {bad[0] + 1} does not: sort the table")
    bad = np.flatnonzero((v < 0) | (v > 1000))
    if bad.size:
        raise ValueError(f"{what}: the OCV of row {bad[0]} ({v[bad[0]]:g} V) is outside [0, 1000] V")
    bad = np.flatnonzero(np.diff(v) < 0)
    if bad.size:
        raise ValueError(
            f"{what}: the OCV falls from row {bad[0]} to row {bad[0] + 1}: a battery's open-circuit voltage "
            "does not fall with the state of charge; check the table"
        )
    return tuple(float(x) for x in s), tuple(float(x) for x in v)


def read_ocv_table(path: str | Path) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Read a battery OCV table from CSV: two columns soc [1], ocv_v [V], by the rules of
    :func:`regensus.files.read_numeric_csv` (a first line without numbers is a header, ``#`` starts a comment).

    Raises ValueError in one line (never echoing the file's content) for a file that is missing, not a regular
    file, too large, not UTF-8 text, malformed, or a table :func:`check_ocv_table` refuses.
    """
    from regensus.errors import InputFileError
    from regensus.files import read_numeric_csv

    what = f"OCV table '{Path(path)}'"
    try:  # the package's one numeric CSV reader (UTF-8 with or without a byte-order mark, one-line messages)
        data = read_numeric_csv(path, "OCV table", (2,), "soc [1], ocv_v [V]", MAX_OCV_TABLE_BYTES, min_rows=1).data
    except InputFileError as e:
        raise ValueError(str(e)) from None
    return check_ocv_table(data[:, 0].tolist(), data[:, 1].tolist(), what + " (data rows counted from 0)")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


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
