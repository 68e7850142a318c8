"""Study A's rig efficiency test, simulated beside the measurement (theory §6, ``li2019_rig``).

Sine road of 8 mm at 1.5, 2, 3, 4 Hz under a constant reference damping of
1000 N·s/m: ``P_in_ave``, ``P_out_ave`` and ``η_DC/DC`` over whole excitation
periods in steady state (theory §3.4); and the equivalent damping from the
force–displacement loop at 3 Hz for road amplitudes of 3, 4 and 5 mm
(theory §3.5), beside the rig's measured values; the torque tracking error
per frequency; the mechanism's friction ``F_c tanh(ṡ/v_ε) + c_fric ṡ`` added to
the loops, and the Coulomb ``F_c`` fitted to the measured EMD loops (theory §10).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import pandas as pd

from regensus.checks import require_finite, require_fraction
from regensus.errors import ParameterError, SettingsError
from regensus.harvesting.chain import simulate_harvester
from regensus.harvesting.references import ConstantDamping
from regensus.harvesting.result import HarvestResult
from regensus.mechanics.nonlinear import damper_force
from regensus.mechanics.quarter_car import QuarterCar
from regensus.parameters.presets import electrical_parameters
from regensus.parameters.suspension import SuspensionParameters
from regensus.progress import progress_bar
from regensus.roads import Sine

#: theory §6: rig measurements (reference damping 1000 N·s/m, 8 mm sine, 3 s windows)
MEASURED_POWER = pd.DataFrame(
    {
        "frequency_hz": [1.5, 2.0, 3.0, 4.0],
        "measured_power_in_w": [1.61, 2.17, 3.66, 4.02],
        "measured_power_out_w": [1.16, 1.25, 2.62, 3.36],
    }
)
#: theory §6: equivalent damping from loops at 3 Hz [N·s/m]
MEASURED_LOOPS = pd.DataFrame(
    {
        "amplitude_m": [0.003, 0.004, 0.005],
        "measured_oil_damper": [1167.0, 1113.0, 930.0],
        "measured_emd": [1146.0, 1150.0, 1127.0],
    }
)


@dataclass
class RigEfficiencyResult:
    """Simulated rig table and loops beside the measured ones."""

    power: pd.DataFrame  #: per frequency: simulated and measured P_in, P_out [W], η_DC/DC [-]
    loops: pd.DataFrame  #: per amplitude: simulated EMD c_eq, linear oil damper c_eq, measured [N·s/m]
    runs: dict[str, HarvestResult]  #: every simulation, keyed "power_<f>hz" / "loop_<A>mm"
    fidelity: str
    #: per frequency: RMS T_ref, RMS tracking error T_brake − T_ref [N·m] and their ratio [-]
    tracking: pd.DataFrame = field(default_factory=pd.DataFrame)
    #: per amplitude: measured and frictionless simulated c_eq, the fitted friction's c_eq and the residual [N·s/m]
    friction_fit: pd.DataFrame = field(default_factory=pd.DataFrame)
    fitted_friction_n: float = 0.0  #: Coulomb F_c fitted to the measured EMD loops (c_fric = 0) [N]

    def tracking_signals(self, periods: float = 2.0) -> pd.DataFrame:
        """The 2 Hz run's ``time_s``, ``torque_ref_nm`` and ``torque_brake_nm`` (``−T_act``, period means) over
        the last ``periods`` excitation periods of its averaging window."""
        r = self.runs["power_2hz"]
        t = r.signals["t_s"]
        t0 = max(r.window_s[0], r.window_s[1] - periods / 2.0)
        m = r.window_mask() & (t >= t0 - 1e-12)
        return pd.DataFrame(
            {
                "time_s": t[m],
                "torque_ref_nm": r.signals["torque_ref"][m],
                "torque_brake_nm": -r.signals["torque_act"][m],
            }
        )

    def plot_tracking(self, ax=None, periods: float = 2.0):
        """T_ref against the true braking torque ``T_brake = −T_act`` over the last ``periods`` excitation
        periods of the 2 Hz run's averaging window (theory §10)."""
        from regensus.plotting import new_figure

        if ax is None:
            ax = new_figure()[1][0, 0]
        sig = self.tracking_signals(periods)
        ax.plot(sig["time_s"], sig["torque_brake_nm"], lw=0.6, label="T_act (braking sense, −T_act)")
        ax.plot(sig["time_s"], sig["torque_ref_nm"], lw=1.2, label="T_ref")
        row = self.tracking[self.tracking["frequency_hz"] == 2.0]
        if len(row):
            ax.set_title(
                f"2 Hz, 8 mm: RMS error {row['tracking_error_rms_nm'].iloc[0]:.3g} N·m "
                f"({100 * row['tracking_error_relative'].iloc[0]:.3g} % of RMS T_ref)"
            )
        ax.set_xlabel("time [s]")
        ax.set_ylabel("torque [N·m]")
        ax.legend()
        return ax

    def loop_signals(self) -> pd.DataFrame:
        """The simulated 3 Hz loops as one tidy table: ``amplitude_m``, ``time_s``, ``stroke_m``, ``force_n``
        (EMD force on the body), over each run's averaging window."""
        rows = []
        for a in self.loops["amplitude_m"]:
            r = self.runs[f"loop_{a * 1e3:g}mm"]
            m = r.window_mask()
            rows.append(
                pd.DataFrame(
                    {
                        "amplitude_m": a,
                        "time_s": r.signals["t_s"][m],
                        "stroke_m": r.signals["stroke"][m],
                        "force_n": r.damper_force_n[m],
                    }
                )
            )
        return pd.concat(rows, ignore_index=True)

    def plot_loops(self, ax=None):
        """Simulated EMD force–displacement loops at 3 Hz, one per road amplitude, labelled with their c_eq."""
        from regensus.plotting import new_figure

        if ax is None:
            ax = new_figure()[1][0, 0]
        sig = self.loop_signals()
        for a, c_eq in zip(self.loops["amplitude_m"], self.loops["simulated_emd"]):
            s = sig[sig["amplitude_m"] == a]
            ax.plot(s["stroke_m"] * 1e3, s["force_n"], lw=0.8, label=f"road {a * 1e3:g} mm: c_eq = {c_eq:.0f} N·s/m")
        ax.set_xlabel("stroke [mm]")
        ax.set_ylabel("EMD force [N]")
        ax.legend()
        return ax

    def plot_power(self, axes=None):
        """Two panels: P_in, P_out and η_DC/DC against frequency, simulated (solid) beside measured (dashed)."""
        from regensus.plotting import new_figure

        if axes is None:
            axes = new_figure(1, 2, figsize=(10, 3.4))[1][0]
        p = self.power
        axes[0].plot(p.frequency_hz, p.measured_power_in_w, "o--", label="P_in measured")
        axes[0].plot(p.frequency_hz, p.power_in_w, "o-", label="P_in simulated")
        axes[0].plot(p.frequency_hz, p.measured_power_out_w, "s--", label="P_out measured")
        axes[0].plot(p.frequency_hz, p.power_out_w, "s-", label="P_out simulated")
        axes[0].set_xlabel("frequency [Hz]")
        axes[0].set_ylabel("mean power [W]")
        axes[0].legend()
        axes[1].plot(p.frequency_hz, p.measured_efficiency_dcdc, "o--", label="measured")
        axes[1].plot(p.frequency_hz, p.efficiency_dcdc, "o-", label="simulated")
        axes[1].set_xlabel("frequency [Hz]")
        axes[1].set_ylabel("η_DC/DC [-]")
        axes[1].legend()
        return axes


def run_rig_efficiency(
    preset: str = "li2019_rig",
    overrides: dict | None = None,
    fidelity: Literal["switched", "averaged"] = "switched",
    duration_s: float = 3.0,
    reference_damping: float = 1000.0,
    progress: bool = False,
) -> RigEfficiencyResult:
    """Simulate the rig table and loops of theory §6 beside the measurements.

    Parameters
    ----------
    preset : str, default "li2019_rig"
        A preset with an electrical chain.
    overrides : mapping, optional
        Canonical names of both parameter sets and their values [SI].
    fidelity : {"switched", "averaged"}, default "switched"
        Model of the harvesting chain.
    duration_s : float, default 3.0
        Simulated time per point [s].
    reference_damping : float, default 1000.0
        Constant damping the controller asks for [N·s/m].
    progress : bool, default False
        Show a progress bar (runs done, ETA) on an interactive stderr.

    Returns
    -------
    RigEfficiencyResult
        Power table and loops, each checked finite, the efficiencies in [0, 1].

    Raises
    ------
    PresetError, ParameterError, SettingsError
        For a bad preset, override or setting.
    ResultCheckError
        If a simulated number is not finite or an efficiency lies outside [0, 1].
    """
    from regensus.parameters.overrides import split_overrides

    if fidelity not in ("switched", "averaged"):
        raise SettingsError(f"fidelity must be 'switched' or 'averaged', got {fidelity!r}")
    if isinstance(reference_damping, bool) or not isinstance(reference_damping, (int, float)):
        raise SettingsError(f"reference_damping must be a number [N·s/m], got {type(reference_damping).__name__}")

    mech, elec = split_overrides(overrides or {})
    full = QuarterCar.from_preset(preset, **mech)
    other = [k for k in full.params.nonlinear_elements if k not in FRICTION_FIELDS]
    if other:
        raise ParameterError(
            f"the rig study's chain is linear but {', '.join(other)} set a nonlinear damper: only the mechanism's "
            "friction (F_c, c_fric) is added to the rig loops; leave the others unset"
        )
    # the chain runs on the frictionless rig; the friction's force is added to the loops (theory §10)
    car = QuarterCar.from_preset(preset, **{k: v for k, v in mech.items() if k not in ("F_c", "c_fric")})
    el = electrical_parameters(preset, elec)
    ctl = ConstantDamping(reference_damping)
    runs, rows = {}, []
    n_runs = len(MEASURED_POWER) + len(MEASURED_LOOPS)
    with progress_bar(n_runs, f"rig efficiency ({fidelity})", progress) as advance:
        for f in MEASURED_POWER["frequency_hz"]:
            r = simulate_harvester(car, el, Sine(0.008, float(f)), ctl, duration_s, fidelity=fidelity)
            runs[f"power_{f:g}hz"] = r
            advance(description=f"rig efficiency ({fidelity}): {f:g} Hz done")
            rows.append(_power_row(f, r))
        loop_rows = []
        for a in MEASURED_LOOPS["amplitude_m"]:
            r = simulate_harvester(car, el, Sine(float(a), 3.0), ctl, duration_s, fidelity=fidelity)
            runs[f"loop_{a * 1e3:g}mm"] = r
            advance(description=f"rig efficiency ({fidelity}): {a * 1e3:g} mm loop done")
            chain = r.equivalent_damping
            unit = coulomb_unit_damping(r, full.params)
            fric = full.params.F_c * unit + full.params.c_fric
            loop_rows.append(
                {
                    "amplitude_m": a,
                    "simulated_emd": chain + fric,
                    "linear_oil_damper": reference_damping,
                    "simulated_emd_chain": chain,
                    "friction_c_eq": fric,
                    "coulomb_c_eq_per_newton": unit,
                }
            )
    for row in rows:
        what = f"rig efficiency at {row['frequency_hz']:g} Hz"
        require_finite(row, what)
        require_fraction("efficiency_dcdc", row["efficiency_dcdc"], what)
        require_fraction("efficiency_system", row["efficiency_system"], what)
    power = MEASURED_POWER.merge(pd.DataFrame(rows), on="frequency_hz")
    power["measured_efficiency_dcdc"] = power["measured_power_out_w"] / power["measured_power_in_w"]
    for row in loop_rows:
        require_finite(row, f"rig loop at {row['amplitude_m'] * 1e3:g} mm")
    loops = MEASURED_LOOPS.merge(pd.DataFrame(loop_rows), on="amplitude_m")
    tracking = pd.DataFrame([_tracking_row(f, runs[f"power_{f:g}hz"]) for f in MEASURED_POWER["frequency_hz"]])
    fit, f_c = fit_coulomb_friction(loops)
    return RigEfficiencyResult(power, loops, runs, fidelity, tracking, fit, f_c)


#: the nonlinear damper's fields the rig study takes: the mechanism's friction (theory §10)
FRICTION_FIELDS = ("F_c", "c_fric")


def coulomb_unit_damping(r: HarvestResult, params: SuspensionParameters) -> float:
    """Equivalent damping [N·s/m per N of F_c] of a unit Coulomb friction ``tanh(ṡ/v_ε)`` on a run's stroke.

    The rig imposes the road, not the stroke: the friction's force is added to the chain's force on the
    run's own stroke, ``Σ tanh(ṡ/v_ε) ṡ / Σ ṡ²`` over the averaging window. Neglected: the friction's effect
    on the stroke itself (below 1 % of the friction's part at 3 Hz, theory §10; tests/test_rig_friction.py).
    For a sine stroke of amplitude X at ω it is ``4/(π ω X)·(1 − (π²/24)(v_ε/(ωX))²)`` to leading order.

    Parameters
    ----------
    r : HarvestResult
        A chain run on the rig.
    params : SuspensionParameters
        The rig's parameters; their ``friction_smoothing_m_s`` is the friction's velocity scale ``v_ε`` [m/s].

    Returns
    -------
    float
        ``c_eq`` per newton of ``F_c`` [N·s/m/N] (0 for a stroke at rest).
    """
    m = r.window_rows
    s = r.signals["stroke"][m]
    v = r.signals["v_rel"][m]
    f = damper_force(params.model_copy(update={"F_c": 1.0, "c_fric": 0.0}), s, v)["friction"]
    den = float(np.sum(v * v))
    return float(np.sum(f * v)) / den if den > 0 else 0.0


def fit_coulomb_friction(loops: pd.DataFrame) -> tuple[pd.DataFrame, float]:
    """Least-squares Coulomb ``F_c`` [N] (``c_fric = 0``) that brings the frictionless simulated EMD loops
    onto the measured ones: ``c_meas,i ≈ c_chain,i + F_c a_i`` with ``a_i`` the unit friction's damping on
    each run's stroke (:func:`coulomb_unit_damping`); ``F_c = Σ a_i d_i / Σ a_i²`` (``d_i`` the gaps), at
    least 0.

    Returns
    -------
    (pandas.DataFrame, float)
        Per amplitude: ``measured_emd``, ``simulated_emd_chain``, ``fitted_emd`` (chain + friction) and
        ``residual`` (measured − fitted) [N·s/m]; and the fitted ``F_c`` [N].
    """
    a = loops["coulomb_c_eq_per_newton"].to_numpy(dtype=float)
    d = (loops["measured_emd"] - loops["simulated_emd_chain"]).to_numpy(dtype=float)
    den = float(np.sum(a * a))
    f_c = max(float(np.sum(a * d)) / den, 0.0) if den > 0 else 0.0
    fitted = loops["simulated_emd_chain"].to_numpy(dtype=float) + f_c * a
    fit = pd.DataFrame(
        {
            "amplitude_m": loops["amplitude_m"],
            "measured_emd": loops["measured_emd"],
            "simulated_emd_chain": loops["simulated_emd_chain"],
            "fitted_emd": fitted,
            "residual": loops["measured_emd"].to_numpy(dtype=float) - fitted,
            "residual_without_friction": d,
        }
    )
    return fit, f_c


def _tracking_row(frequency_hz: float, r: HarvestResult) -> dict:
    """One row of the tracking table: RMS T_ref, the RMS tracking error and their ratio."""
    ref, _ = r.torque_tracking_error()
    rel = r.torque_tracking_error_relative
    return {
        "frequency_hz": frequency_hz,
        "torque_ref_rms_nm": float(np.sqrt(np.mean(ref * ref))) if ref.size else 0.0,
        "tracking_error_rms_nm": r.torque_tracking_error_rms,
        "tracking_error_relative": rel if rel is not None else 0.0,  # 0: a zero reference (nothing to track)
    }


def _power_row(frequency_hz: float, r) -> dict:
    """One row of the power table: a run's powers, efficiencies, stroke, damping and ledger residual."""
    return {
        "frequency_hz": frequency_hz,
        "power_in_w": r.power_in_w,
        "power_out_w": r.power_out_w,
        "efficiency_dcdc": r.efficiency_dcdc,
        "efficiency_system": r.efficiency_system,
        "stroke_amplitude_m": 0.5 * float(np.ptp(r.signals["stroke"][r.window_mask()])),
        "equivalent_damping": r.equivalent_damping,
        "energy_relative_residual": r.ledger["relative_residual"],
    }
