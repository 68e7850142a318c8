"""Time-domain simulation of the whole study-A harvesting system (SPEC §3).

Road → quarter car → ball screw → PMSM → rectifier → buck-boost → store, under
the damping controller; or the electrical chain alone on a dynamometer
(rotor at constant speed). Results follow SPEC §3.4: ``P_in_ave`` (generator
power ``P_M = −T_act ω``), ``P_out_ave`` (mean ``u_bat i_bat``),
``η_DC/DC = P_out_ave / P_in_ave``, ``η_sys = η_screw η_DC/DC``, the achieved
equivalent damping and a full energy ledger whose residual is reported.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from .control import CallableDamping, Control, FixedDuty
from .electrical import switched as sw
from .electrical.parameters import ElectricalParameters
from .errors import SettingsError
from .roads import Road
from .vehicle import QuarterCar


@dataclass(frozen=True)
class ConstantSpeed:
    """Dynamometer drive: the rotor turns at ``omega`` [rad/s] (no vehicle)."""

    omega: float

    def __post_init__(self):
        if not (np.isfinite(self.omega) and self.omega > 0):
            raise SettingsError(f"drive speed must be finite and > 0 rad/s, got {self.omega}")

    def describe(self) -> str:
        return f"rotor at constant {self.omega:g} rad/s"


def parse_drive(spec: str) -> ConstantSpeed:
    """CLI form ``constant-speed:RAD_S``."""
    kind, _, rest = spec.partition(":")
    if kind.strip().lower() == "constant-speed":
        try:
            return ConstantSpeed(float(rest))
        except ValueError:
            pass
    raise SettingsError(f"cannot read drive '{spec}': use constant-speed:RAD_PER_S")


@dataclass(frozen=True)
class HarvestResult:
    """One run of the harvesting chain. Signals are sampled once per PWM period (start values,
    or period means for powers and forces: see :data:`regensus.electrical.switched.REC`)."""

    fidelity: str
    signals: dict[str, np.ndarray]  #: per-period signals, SI units, names of ``REC``
    ledger: dict[str, float]  #: energy terms [J] (names of ``LEDGER`` + stored changes)
    window_s: tuple[float, float]  #: averaging window (whole excitation periods in steady state) [s]
    eta_screw: float  #: ball-screw efficiency used [-]
    description: str = ""

    # ------------------------------------------------------------------ means
    def window_mask(self) -> np.ndarray:
        """Boolean mask of the signal samples inside the averaging window."""
        t = self.signals["t_s"]
        return (t >= self.window_s[0] - 1e-12) & (t < self.window_s[1] - 1e-12)

    def mean(self, name: str) -> float:
        """Mean of a per-period signal over the averaging window."""
        return float(np.mean(self.signals[name][self.window_mask()]))

    def mean_abs(self, name: str) -> float:
        """Mean magnitude of a per-period signal over the averaging window."""
        return float(np.mean(np.abs(self.signals[name][self.window_mask()])))

    @property
    def power_in_w(self) -> float:
        """``P_in_ave``: mean generator power ``P_M = −T_act ω`` [W] (SPEC §3.4)."""
        return self.mean("p_gen")

    @property
    def power_out_w(self) -> float:
        """``P_out_ave``: mean ``u_bat i_bat`` at the store's terminals [W]."""
        return self.mean("p_out")

    @property
    def power_stored_w(self) -> float:
        """Mean power into the store's open-circuit voltage, ``V_oc i_bat`` [W]."""
        return self.mean("p_stored")

    @property
    def efficiency_dcdc(self) -> float:
        """``η_DC/DC = P_out_ave / P_in_ave`` [-] (0 when nothing is generated)."""
        p = self.power_in_w
        return self.power_out_w / p if p > 0 else 0.0

    @property
    def efficiency_system(self) -> float:
        """``η_sys = η_screw η_DC/DC`` [-] (SPEC §3.4)."""
        return self.eta_screw * self.efficiency_dcdc

    @property
    def equivalent_damping(self) -> float:
        """Achieved ``c_eq`` [N·s/m]: ``∫F v dt / ∫v² dt`` over the window, F the EMD force on the body.

        For a sinusoidal stroke this is SPEC §3.5's ``ΔW / (π ω A²)`` per loop
        (``∫ v² dt`` over n periods is ``n π ω A²``); the inerter adds nothing.
        """
        m = self.window_mask()
        v = self.signals["v_rel"][m]
        F = self.damper_force_n[m]
        den = float(np.sum(v * v))
        return float(np.sum(F * v)) / den if den > 0 else 0.0

    @property
    def damper_force_n(self) -> np.ndarray:
        """EMD force on the body ``b (ẍ_u − ẍ_s) − Q`` [N], period means."""
        return self.signals["b_a_rel"] - self.signals["force_em"]

    def equivalent_damping_series(self, window_s: float = 0.1) -> np.ndarray:
        """Sliding ``Σ F v / Σ v²`` over ``window_s`` [s] (NaN-free: 0 where the stroke is at rest)."""
        t = self.signals["t_s"]
        dt = t[1] - t[0] if t.size > 1 else 1.0
        n = max(int(round(window_s / dt)), 1)
        v = self.signals["v_rel"]
        k = np.ones(n)
        num = np.convolve(self.damper_force_n * v, k, "same")
        den = np.convolve(v * v, k, "same")
        out = np.zeros_like(num)
        ok = den > 1e-12 * max(den.max(), 1e-300)
        out[ok] = num[ok] / den[ok]
        return out

    @property
    def torque_tracking_error_rms(self) -> float:
        """RMS of ``|T_ref| − |T_act,meas|`` over the window [N·m]."""
        m = self.window_mask()
        e = np.abs(self.signals["torque_ref"][m]) - np.abs(self.signals["torque_meas"][m])
        return float(np.sqrt(np.mean(e * e)))

    @property
    def conduction_mode(self) -> str:
        """'dcm' if the inductor current reached zero in most PWM periods of the window, else 'ccm'."""
        return "dcm" if self.mean("dcm") > 0.5 else "ccm"

    @property
    def inductor_current_ripple_a(self) -> float:
        """Mean peak-to-peak inductor current within a PWM period [A]."""
        return self.mean("i_L_max") - self.mean("i_L_min")

    @property
    def energy_residual_j(self) -> float:
        """Road (or shaft) work − Δ stored energy − every loss − energy into the store [J]."""
        return self.ledger["residual"]

    @property
    def state_of_charge(self) -> np.ndarray:
        return self.signals["soc"]

    def summary(self) -> dict[str, Any]:
        """The headline numbers (the CLI's JSON keys)."""
        return {
            "power_in_w": self.power_in_w,
            "power_out_w": self.power_out_w,
            "power_stored_w": self.power_stored_w,
            "efficiency_dcdc": self.efficiency_dcdc,
            "efficiency_system": self.efficiency_system,
            "equivalent_damping": self.equivalent_damping,
            "energy_residual_j": self.energy_residual_j,
            "energy_relative_residual": self.ledger["relative_residual"],
            "torque_tracking_error_rms_nm": self.torque_tracking_error_rms,
            "power_generator_w": self.power_in_w,
            "dc_link_voltage_v": self.mean("v_dc_mean"),
            "inductor_current_mean_a": self.mean("i_L_mean"),
            "inductor_current_ripple_a": self.inductor_current_ripple_a,
            "conduction_mode": self.conduction_mode,
            "battery_current_mean_a": self.mean("i_bat"),
            "state_of_charge_end": float(self.signals["soc"][-1]),
            "window_s": list(self.window_s),
            "fidelity": self.fidelity,
        }

    def to_dataframe(self):
        import pandas as pd

        return pd.DataFrame(self.signals)


def road_samples(road: Road, t: np.ndarray) -> np.ndarray:
    """Road displacement at the uniform times ``t``; a long ISO 8608 road is synthesised on a
    0.5 ms grid of FFT-friendly length and interpolated linearly (its band ends below 100 Hz)."""
    from scipy.fft import next_fast_len

    from .roads import ISO8608Road

    dt = t[1] - t[0]
    if isinstance(road, ISO8608Road) and t.size > 100_000 and dt < 5e-4:
        n = next_fast_len(int(math.ceil((t[-1] - t[0]) / 5e-4)) + 2, real=True)
        tc = t[0] + np.arange(n) * 5e-4
        return np.interp(t, tc, road.sample(tc))
    return np.asarray(road.sample(t), dtype=float)


def drive_samples(drive, t_b: np.ndarray, electrical: ElectricalParameters, max_fraction: float):
    """Road samples at the step boundaries ``t_b`` (zeros for a dynamometer) and the excitation
    period [s] used for the averaging window (the electrical period on a dynamometer)."""
    if isinstance(drive, ConstantSpeed):
        return np.zeros(t_b.size), 2 * math.pi / (electrical.p * drive.omega)
    h = t_b[1] - t_b[0]
    fmax = drive.max_frequency
    if fmax is not None and fmax > max_fraction / h:
        raise SettingsError(f"the road has content up to {fmax:g} Hz: use a step below {max_fraction / fmax:.3g} s")
    period = 1.0 / drive.dominant_frequency if drive.dominant_frequency else None
    return np.ascontiguousarray(road_samples(drive, t_b)), period


def _param_vector(car: QuarterCar | None, el: ElectricalParameters, lead: float, dyno_omega: float | None,
                  control: Control, n_sub: int, r_load: float | None) -> np.ndarray:
    P = np.zeros(sw.N_PARAMS)
    if car is not None:
        p = car.params
        P[sw.P_MS], P[sw.P_MU], P[sw.P_KS], P[sw.P_KT] = p.m_s, p.m_u, p.k_s, p.k_t
        P[sw.P_CS] = p.c_s
        P[sw.P_CT] = float(car.tire_damping(None if p.c_t != "law" else 10.0))
        P[sw.P_B] = p.inertance
    P[sw.P_G] = 2 * math.pi / lead
    P[sw.P_RS], P[sw.P_LS], P[sw.P_KE], P[sw.P_NP] = el.r_s, el.L_s, el.K_e, el.p
    P[sw.P_CIN], P[sw.P_VF], P[sw.P_RD] = el.C_in, el.V_f, el.R_d
    P[sw.P_LF], P[sw.P_RLF], P[sw.P_RON], P[sw.P_COUT] = el.L_f, el.R_Lf, el.R_on, el.C_out
    P[sw.P_T] = 1.0 / el.f_pwm
    P[sw.P_VOC], P[sw.P_RBAT] = el.V_oc, el.R_bat
    P[sw.P_INVC] = 1.0 / el.C_sc if el.store == "supercap" else 0.0
    P[sw.P_ETA] = el.eta_screw
    P[sw.P_KP], P[sw.P_KI], P[sw.P_DMIN], P[sw.P_DMAX] = el.K_p, el.K_i, el.duty_min, el.duty_max
    P[sw.P_ENC] = el.encoder_lines
    P[sw.P_WIN] = el.speed_window
    P[sw.P_ADCQ] = 2 * el.adc_range / 2**el.adc_bits if el.adc_bits > 0 else 0.0
    P[sw.P_ADCR] = el.adc_range
    P[sw.P_DYNO] = 1.0 if dyno_omega is not None else 0.0
    P[sw.P_OMEGA] = dyno_omega or 0.0
    P[sw.P_NSUB] = n_sub
    P[sw.P_FIXED] = 1.0 if isinstance(control, FixedDuty) else 0.0
    P[sw.P_DUTY] = control.duty if isinstance(control, FixedDuty) else 0.0
    P[sw.P_RLOAD] = r_load or 0.0
    n_ctrl = 1 if el.f_ctrl is None else max(int(round(el.f_pwm / el.f_ctrl)), 1)
    P[sw.P_CTRL_N] = n_ctrl
    return sw.fill_reciprocals(P)


def _window(duration: float, T: float, period: float | None) -> tuple[float, float]:
    """The last whole excitation periods in the second half of the run (or the second half)."""
    if period is None or period <= 0:
        return (0.5 * duration, duration)
    n = max(int(math.floor(0.5 * duration / period)), 1)
    if n * period > duration:
        return (0.0, duration)
    end = T * math.floor(duration / T + 1e-9)
    return (end - n * period, end)


def simulate_harvester(car: QuarterCar | None, electrical: ElectricalParameters, drive: Road | ConstantSpeed,
                       control: Control, duration_s: float, lead: float | None = None,
                       fidelity: Literal["switched", "averaged"] = "switched", substeps: int = 8,
                       resistive_load: float | None = None, averaged_options: dict | None = None) -> HarvestResult:
    """Simulate the harvesting chain for ``duration_s`` [s].

    ``drive`` is a :class:`Road` (the quarter car ``car`` is then required)
    or a :class:`ConstantSpeed` dynamometer drive. ``lead`` [m/rev] defaults
    to the car's ``lead``. ``resistive_load`` [Ω] replaces the converter and
    store by a resistor on the DC link (the SPEC §3.1 baseline). ``averaged_options``
    go to :func:`regensus.electrical.averaged.simulate_averaged` (``step_s``, ``record_every_s``).
    """
    if fidelity not in ("switched", "averaged"):
        raise SettingsError(f"fidelity must be 'switched' or 'averaged', got '{fidelity}'")
    if fidelity == "averaged":
        from .electrical.averaged import simulate_averaged

        if resistive_load is not None:
            raise SettingsError("the resistive-load baseline is a switched-fidelity model: use fidelity='switched'")
        return simulate_averaged(car, electrical, drive, control, duration_s, lead, **(averaged_options or {}))
    if not (np.isfinite(duration_s) and duration_s > 0):
        raise SettingsError(f"duration must be > 0 s, got {duration_s}")
    if not (2 <= substeps <= 1000):
        raise SettingsError("substeps must be between 2 and 1000 per switch state")
    dyno = isinstance(drive, ConstantSpeed)
    if not dyno and car is None:
        raise SettingsError("a road drive needs a quarter car; use a ConstantSpeed drive for the chain alone")
    if lead is None:
        lead = car.params.lead if car is not None else None
    if lead is None or not (lead > 0):
        raise SettingsError("the ball-screw lead is needed (set lead, m/rev) to couple the PMSM to the stroke")
    if resistive_load is not None and not (np.isfinite(resistive_load) and resistive_load > 0):
        raise SettingsError(f"resistive load must be > 0 Ω, got {resistive_load}")
    T = 1.0 / electrical.f_pwm
    n_periods = int(round(duration_s / T))
    if n_periods < 2:
        raise SettingsError("the run must span at least two PWM periods")
    if n_periods > 50_000_000:
        raise SettingsError("more than 5e7 PWM periods: shorten the run or use fidelity='averaged'")
    t_b = np.arange(n_periods + 1) * T
    g, period = drive_samples(drive, t_b, electrical, max_fraction=0.5)
    if car is not None and car.params.c_t == "law" and not dyno:
        raise SettingsError("the harvesting chain takes a constant c_t: set c_t to a number")
    P = _param_vector(None if dyno else car, electrical, lead, drive.omega if dyno else None, control,
                      substeps, resistive_load)
    y = np.zeros(sw.N_STATE)
    if not dyno:
        y[sw.Y_XS] = y[sw.Y_XU] = g[0]
    y[sw.Y_VO] = electrical.V_oc if resistive_load is None else 0.0
    cond = np.zeros(3, dtype=np.int64)
    ctrl = np.zeros(7 + electrical.speed_window)
    ctrl[1] = control.duty if isinstance(control, FixedDuty) else electrical.duty_min
    E = np.zeros(sw.N_LEDGER)
    rec = np.zeros((n_periods, sw.N_REC))
    y0 = y.copy()
    if isinstance(control, CallableDamping):
        n_block = max(int(round(control.update_period_s / T)), 1)
        t, k = 0.0, 0
        c_now = 0.0
        while k < n_periods:
            last = rec[k - 1] if k > 0 else np.zeros(sw.N_REC)
            c_now = float(control.fn(t, dict(zip(sw.REC, last.tolist()))))
            if not (np.isfinite(c_now) and c_now >= 0):
                raise SettingsError(f"the damping callable returned {c_now} at t = {t:g} s: it must be finite and >= 0")
            m = min(n_block, n_periods - k)
            t = sw.run_periods(P, y, cond, ctrl, t, m, g[k:k + m + 1], np.full(m, c_now), E, rec[k:k + m])
            k += m
    else:
        c_ref = np.ascontiguousarray(control.values(t_b[:-1]), dtype=float)
        sw.run_periods(P, y, cond, ctrl, 0.0, n_periods, g, c_ref, E, rec)
    return _result("switched", P, y0, y, E, rec, electrical, car if not dyno else None, duration_s, T, period,
                   f"{drive.describe()}; {control.describe()}")


def _stored_energy(P, y, el: ElectricalParameters, car: QuarterCar | None, x_g: float) -> float:
    j = np.array([y[sw.Y_JA], y[sw.Y_JB], -y[sw.Y_JA] - y[sw.Y_JB]])
    e = 0.5 * el.L_s * float(j @ j) + 0.5 * el.C_in * y[sw.Y_VDC] ** 2
    e += 0.5 * el.L_f * y[sw.Y_IL] ** 2 + 0.5 * el.C_out * y[sw.Y_VO] ** 2
    if car is not None:
        e += float(car.energy_stored(y[[sw.Y_XS, sw.Y_VS, sw.Y_XU, sw.Y_VU]], x_g))
    return e


def _result(fidelity, P, y0, y, E, rec, el, car, duration, T, period, description,
            extra_stored: float = 0.0) -> HarvestResult:
    led = dict(zip(sw.LEDGER, (float(v) for v in E)))
    g_end = rec[-1, 25] + (rec[-1, 25] - rec[-2, 25]) if rec.shape[0] > 1 else rec[-1, 25]
    stored = _stored_energy(P, y, el, car, g_end) - _stored_energy(P, y0, el, car, rec[0, 25]) + extra_stored
    losses = (led["damper_cs"] + led["tire_ct"] + led["screw_loss"] + led["copper"] + led["rectifier_diodes"]
              + led["switch"] + led["inductor"] + led["freewheel_diode"] + led["store_resistance"]
              + led["load_resistor"])
    if car is None:  # dynamometer: the shaft supplies the generator power and the screw loss
        led["shaft_work"] = led["generator"] + led["screw_loss"]
        source = led["shaft_work"]
    else:
        source = led["road_work"]
    led["stored_change"] = stored
    led["residual"] = source - stored - losses - led["store"]
    scale = max(abs(source), abs(stored), losses + abs(led["store"]), 1e-300)
    led["relative_residual"] = abs(led["residual"]) / scale
    sig = {name: rec[:, i] for i, name in enumerate(sw.REC)}  # views of the record (no copy)
    b = P[sw.P_B]
    sig["b_a_rel"] = b * sig["a_rel"]
    sig["soc"] = el.SOC_0 + sig["q_store"] / (3600.0 * el.Q_bat)
    inv_c = 1.0 / el.C_sc if el.store == "supercap" else 0.0
    sig["v_oc"] = el.V_oc + sig["q_store"] * inv_c
    sig["p_stored"] = sig["v_oc"] * sig["i_bat"]
    return HarvestResult(fidelity, sig, led, _window(duration, T, period), el.eta_screw, description)
