"""The result of a harvesting-chain run, and its energy ledger (both fidelities build the same)."""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from regensus.checks import plausibility
from regensus.harvesting.guards import SteadyState, check_summary, window_refusal
from regensus.harvesting.layout import LEDGER, REC, REC_UNITS, Param, Rec, SwState
from regensus.mechanics.quarter_car import QuarterCar
from regensus.parameters.electrical import ElectricalParameters
from regensus.quantities import column_name


@dataclass(frozen=True)
class HarvestResult:
    """One run of the harvesting chain. Signals are sampled once per PWM period (start values,
    or period means for powers and forces: see :class:`regensus.harvesting.layout.Rec`).

    The window means (:meth:`mean`, the powers, efficiencies, damping, :meth:`summary`) raise
    :class:`~regensus.errors.ResultCheckError` when the run's averaging window is not in steady
    state (:attr:`steady`, rules in ``docs/power-chain.md`` §11.4); the signals and the ledger stay readable.
    """

    fidelity: str
    signals: dict[str, np.ndarray]  #: per-period signals, SI units, names of ``REC``
    ledger: dict[str, float]  #: energy terms [J] (names of ``LEDGER`` + stored changes)
    window_s: tuple[float, float]  #: averaging window (whole excitation periods in steady state) [s]
    eta_screw: float  #: ball-screw efficiency used [-]
    description: str = ""
    steady: SteadyState | None = None  #: the window's steady-state verdict (None: not checked)
    check_what: str = ""  #: how the self-check names the run in its messages
    #: the record the signals are columns of (rows × ``REC``), for one-pass window means; optional
    record: np.ndarray | None = field(default=None, repr=False, compare=False)

    # ------------------------------------------------------------------ means
    def window_mask(self) -> np.ndarray:
        """Boolean mask of the signal samples inside the averaging window."""
        t = self.signals["t_s"]
        return (t >= self.window_s[0] - 1e-12) & (t < self.window_s[1] - 1e-12)

    @functools.cached_property
    def window_rows(self) -> slice:
        """The record rows inside the averaging window (the times increase: one slice, as :meth:`window_mask`)."""
        t = self.signals["t_s"]
        lo = int(np.searchsorted(t, self.window_s[0] - 1e-12, side="left"))
        hi = int(np.searchsorted(t, self.window_s[1] - 1e-12, side="left"))
        return slice(lo, hi)

    def require_steady(self) -> None:
        """Raise :class:`~regensus.errors.ResultCheckError` if the averaging window is not in steady state."""
        if self.steady is not None and not self.steady.ok:
            raise window_refusal(self.check_what or f"harvesting chain ({self.fidelity})", self.steady)

    def mean(self, name: str) -> float:
        """Mean of a per-period signal over the averaging window (steady state required)."""
        self.require_steady()
        cache = self.__dict__.setdefault("_means", {})  # the signals are not changed after the run
        if not cache and self.record is not None:  # every record column in one pass over the window's rows
            block = np.mean(self.record[self.window_rows], axis=0)
            cache.update(zip(REC, (float(v) for v in block)))
        if name not in cache:
            cache[name] = float(np.mean(self.signals[name][self.window_rows]))
        return cache[name]

    def mean_abs(self, name: str) -> float:
        """Mean magnitude of a per-period signal over the averaging window (steady state required)."""
        self.require_steady()
        return float(np.mean(np.abs(self.signals[name][self.window_rows])))

    @property
    def power_in_w(self) -> float:
        """``P_in_ave``: mean generator power ``P_M = −T_act ω`` [W] (theory §3.4)."""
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
        """``η_sys = η_screw η_DC/DC`` [-] (theory §3.4)."""
        return self.eta_screw * self.efficiency_dcdc

    @property
    def equivalent_damping(self) -> float:
        """Achieved ``c_eq`` [N·s/m]: ``∫F v dt / ∫v² dt`` over the window, F the EMD force on the body
        (:attr:`damper_force_n`: with the mechanism's friction, when it is set).

        For a sinusoidal stroke this is theory §3.5's ``ΔW / (π ω A²)`` per loop
        (``∫ v² dt`` over n periods is ``n π ω A²``); the inerter adds nothing.
        """
        self.require_steady()
        cache = self.__dict__.setdefault("_means", {})
        if "·c_eq" not in cache:
            m = self.window_rows
            v = self.signals["v_rel"][m]
            F = self.damper_force_n[m]
            den = float(np.sum(v * v))
            cache["·c_eq"] = float(np.sum(F * v)) / den if den > 0 else 0.0
        return cache["·c_eq"]

    @property
    def friction_equivalent_damping(self) -> float:
        """The mechanism friction's part of :attr:`equivalent_damping` [N·s/m]: ``∫ F_f v dt / ∫ v² dt`` over the
        window, ``F_f = F_c tanh(ṡ/v_ε) + c_fric ṡ`` (theory §10; 0 without friction)."""
        self.require_steady()
        m = self.window_rows
        v = self.signals["v_rel"][m]
        den = float(np.sum(v * v))
        return float(np.sum(self.signals["force_fric"][m] * v)) / den if den > 0 else 0.0

    @property
    def damper_force_n(self) -> np.ndarray:
        """EMD force on the body ``b (ẍ_u − ẍ_s) − Q`` [N], plus the mechanism's friction ``F_f`` when it is set,
        period means."""
        f = self.signals["b_a_rel"] - self.signals["force_em"]
        if self.has_friction:
            f = f + self.signals["force_fric"]
        return f

    @property
    def has_friction(self) -> bool:
        """Whether the run's damper mechanism had friction (``F_c`` or ``c_fric`` set, theory §10)."""
        f = self.signals.get("force_fric")
        return f is not None and bool(np.any(f != 0.0))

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

    def torque_tracking_error(self) -> tuple[np.ndarray, np.ndarray]:
        """The torque reference and the tracking error over the averaging window [N·m] (theory §10).

        The error is ``T_brake − T_ref`` with ``T_brake = −T_act`` the true electromagnetic torque in the
        reference's (braking) sense, ``T_ref`` the reference the controller was given (after the ``T_max`` clip
        and the ``I_charge_max`` cap; zero while ``soc_max`` disables the converter), ``P_M = T_brake ω``. A switched row holds the reference the controller set
        at its start and the period mean of ``T_act``, so they pair as they are; an averaged row holds the
        reference of its first step and the row mean of ``T_act``, so the reference is taken at the row's middle
        (the mean of the row's start value and the next row's, the last row by its own start value).

        Returns
        -------
        (numpy.ndarray, numpy.ndarray)
            ``T_ref`` and ``T_brake − T_ref`` [N·m] over the window's rows.
        """
        m = self.window_rows
        ref = self.signals["torque_ref"]  # the controller's reference after the T_max clip and I_charge_max cap
        if self.fidelity == "averaged" and ref.size > 1:
            nxt = np.append(ref[1:], ref[-1])
            ref_w = 0.5 * (ref[m] + nxt[m])
        else:
            ref_w = ref[m]
        off = self.signals.get("soc_limited")
        if off is not None and np.any(off[m] > 0):  # soc_max disabled the converter: its reference is zero
            ref_w = np.where(off[m] > 0, 0.0, ref_w)
        return ref_w, -self.signals["torque_act"][m] - ref_w

    @property
    def torque_tracking_error_rms(self) -> float:
        """RMS of ``T_brake − T_ref`` over the window [N·m] (:meth:`torque_tracking_error`)."""
        self.require_steady()
        cache = self.__dict__.setdefault("_means", {})
        if "·torque_rms" not in cache:
            ref, e = self.torque_tracking_error()
            cache["·torque_rms"] = float(np.sqrt(np.mean(e * e))) if e.size else 0.0
            cache["·torque_ref_rms"] = float(np.sqrt(np.mean(ref * ref))) if ref.size else 0.0
        return cache["·torque_rms"]

    @property
    def torque_tracking_error_relative(self) -> float | None:
        """The tracking error's RMS over the reference's RMS [-]; None when the reference is zero (fixed duty)."""
        err = self.torque_tracking_error_rms
        ref = self.__dict__["_means"]["·torque_ref_rms"]
        return err / ref if ref > 0 else None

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

    def checked(self, steady: SteadyState, what: str, window_means: dict[str, float] | None = None) -> HarvestResult:
        """This result with its self-check's steady-state verdict attached.

        ``window_means``: window means already computed (record columns by name, ``"·c_eq"`` the achieved
        damping); the means computed so far are kept too.
        """
        out = dataclasses.replace(self, steady=steady, check_what=what)
        out.__dict__["_means"] = {**self.__dict__.get("_means", {}), **(window_means or {})}
        return out

    def summary(self) -> dict[str, Any]:
        """The headline numbers (the CLI's JSON keys).

        Raises
        ------
        ResultCheckError
            If the window is not in steady state, or (for a checked run) a value is not finite or an
            efficiency lies outside [0, 1].
        """
        out = self._summary()
        if self.steady is not None:
            check_summary(out, self.check_what or f"harvesting chain ({self.fidelity})")
        soc = self.signals["soc"]
        lo, hi = float(np.min(soc)), float(np.max(soc))
        if lo < 0.0 or hi > 1.0:
            plausibility(
                f"{self.check_what or 'harvesting chain'}: the battery's state of charge reaches "
                f"{hi if hi > 1.0 else lo:.6g}, outside [0, 1]: "
                "raise Q_bat or SOC_0 headroom, set soc_max (charging stops there), or shorten the run"
            )
        return out

    def _summary(self) -> dict[str, Any]:
        return {
            "power_in_w": self.power_in_w,
            "power_out_w": self.power_out_w,
            "power_stored_w": self.power_stored_w,
            "efficiency_dcdc": self.efficiency_dcdc,
            "efficiency_system": self.efficiency_system,
            "equivalent_damping": self.equivalent_damping,
            "energy_residual_j": self.energy_residual_j,
            "energy_relative_residual": self.ledger["relative_residual"],
            "energy": dict(self.ledger),  # the ledger [J]: every loss its own row (friction: ∫ F_f ṡ dt)
            "torque_tracking_error_rms_nm": self.torque_tracking_error_rms,
            "torque_tracking_error_relative": self.torque_tracking_error_relative,
            "power_generator_w": self.power_in_w,
            "dc_link_voltage_v": self.mean("v_dc_mean"),
            "inductor_current_mean_a": self.mean("i_L_mean"),
            "inductor_current_ripple_a": self.inductor_current_ripple_a,
            "conduction_mode": self.conduction_mode,
            "battery_current_mean_a": self.mean("i_bat"),
            "state_of_charge_end": float(self.signals["soc"][-1]),
            **{  # share of the window each limit held (0 when the limit is not set; theory §10.5)
                f"{flag}_fraction": self.mean(flag) if flag in self.signals else 0.0
                for flag in ("torque_limited", "current_limited", "voltage_limited", "soc_limited", "charge_limited")
            },
            "window_s": list(self.window_s),
            "fidelity": self.fidelity,
        }

    def to_dataframe(self):
        """The signals as a pandas DataFrame, one row per record, one column per signal (the record's
        columns in ``REC`` order, then ``b_a_rel``, ``soc``, ``v_oc``, ``p_stored``).

        Columns are the signal names with their SI unit as a suffix (:data:`SIGNAL_UNITS`,
        :func:`regensus.quantities.column_name`): ``time_s``, ``x_s_m``, ``v_s_m_s``, ``omega_rad_s``,
        ``j_a_a``, ``i_L_a``, ``v_dc_v``, ``p_gen_w``, ``torque_act_nm``, ``a_s_m_s2``, ``duty``, ``soc``.
        """
        import pandas as pd

        return pd.DataFrame(
            {("time_s" if k == "t_s" else column_name(k, SIGNAL_UNITS[k])): v for k, v in self.signals.items()}
        )


#: SI unit of every signal of :attr:`HarvestResult.signals` ("1": dimensionless): the record's
#: columns (:data:`regensus.harvesting.layout.REC_UNITS`) and those added by :func:`build_result`
SIGNAL_UNITS = {**REC_UNITS, "b_a_rel": "N", "soc": "1", "v_oc": "V", "p_stored": "W"}


def averaging_window(duration: float, T: float, period: float | None) -> tuple[float, float]:
    """The last whole excitation periods in the second half of the run (or the second half)."""
    if period is None or period <= 0:
        return (0.5 * duration, duration)
    n = max(int(math.floor(0.5 * duration / period)), 1)
    if n * period > duration:
        return (0.0, duration)
    end = T * math.floor(duration / T + 1e-9)
    return (end - n * period, end)


def stored_energy(P, y, el: ElectricalParameters, car: QuarterCar | None, x_g: float) -> float:
    """Energy [J] held by the inductances, capacitors and (with a car) the quarter car, from a
    switched-layout state ``y`` (:class:`~regensus.harvesting.layout.SwState`)."""
    j = np.array([y[SwState.j_a], y[SwState.j_b], -y[SwState.j_a] - y[SwState.j_b]])
    e = 0.5 * el.L_s * float(j @ j) + 0.5 * el.C_in * y[SwState.v_dc] ** 2
    e += 0.5 * el.L_f * y[SwState.i_L] ** 2 + 0.5 * el.C_out * y[SwState.v_out] ** 2
    if car is not None:
        e += float(car.energy_stored(y[[SwState.x_s, SwState.v_s, SwState.x_u, SwState.v_u]], np.asarray(x_g)))
    return e


def build_result(
    fidelity, P, y0, y, E, rec, el, car, duration, T, period, description, extra_stored: float = 0.0
) -> HarvestResult:
    led = dict(zip(LEDGER, (float(v) for v in E)))
    x_g = rec[:, Rec.x_g]
    g_end = x_g[-1] + (x_g[-1] - x_g[-2]) if rec.shape[0] > 1 else x_g[-1]
    stored = stored_energy(P, y, el, car, g_end) - stored_energy(P, y0, el, car, x_g[0]) + extra_stored
    losses = (
        led["damper_cs"]
        + led["tire_ct"]
        + led["screw_loss"]
        + led["copper"]
        + led["rectifier_diodes"]
        + led["switch"]
        + led["inductor"]
        + led["freewheel_diode"]
        + led["store_resistance"]
        + led["load_resistor"]
        + led["friction"]
    )
    if car is None:  # dynamometer: the shaft supplies the generator power and the screw loss
        led["shaft_work"] = led["generator"] + led["screw_loss"]
        source = led["shaft_work"]
    else:
        source = led["road_work"]
    led["stored_change"] = stored
    led["residual"] = source - stored - losses - led["store"]
    scale = max(abs(source), abs(stored), losses + abs(led["store"]), 1e-300)
    led["relative_residual"] = abs(led["residual"]) / scale
    sig = {c.name: rec[:, c] for c in Rec}  # views of the record (no copy)
    b = P[Param.b]
    sig["b_a_rel"] = b * sig["a_rel"]
    sig["soc"] = el.SOC_0 + sig["q_store"] / (3600.0 * el.Q_bat)
    inv_c = 1.0 / el.C_sc if el.store == "supercap" else 0.0
    sig["v_oc"] = el.V_oc + sig["q_store"] * inv_c
    sig["p_stored"] = sig["v_oc"] * sig["i_bat"]
    return HarvestResult(
        fidelity, sig, led, averaging_window(duration, T, period), el.eta_screw, description, record=rec
    )
