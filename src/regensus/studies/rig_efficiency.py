"""Study A's rig efficiency test, simulated beside the measurement (theory §6, ``li2019_rig``).

Sine road of 8 mm at 1.5, 2, 3, 4 Hz under a constant reference damping of
1000 N·s/m: ``P_in_ave``, ``P_out_ave`` and ``η_DC/DC`` over whole excitation
periods in steady state (theory §3.4); and the equivalent damping from the
force–displacement loop at 3 Hz for road amplitudes of 3, 4 and 5 mm
(theory §3.5), beside the rig's measured values; the torque tracking error
per frequency; the mechanism's friction ``F_c tanh(ṡ/v_ε) + c_fric ṡ`` in the rig's
dynamics, and the Coulomb ``F_c`` fitted to the measured EMD loops with it (theory §10).
"""

from __future__ import annotations

import dataclasses
import functools
import warnings
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import pandas as pd

from regensus.checks import require_finite, require_fraction
from regensus.errors import ParameterError, SettingsError
from regensus.harvesting.chain import unread_parameter
from regensus.harvesting.control_loop import tracking_floor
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
    #: per frequency: RMS T_ref, RMS tracking error T_brake − T_ref [N·m], their ratio [-] and the bridge's floor [-]
    tracking: pd.DataFrame = field(default_factory=pd.DataFrame)
    #: per amplitude: measured and frictionless simulated c_eq, the fitted friction's c_eq and the residual [N·s/m]
    friction_fit: pd.DataFrame = field(default_factory=pd.DataFrame)
    fitted_friction_n: float = 0.0  #: Coulomb F_c fitted to the measured EMD loops (c_fric = 0) [N]
    warnings: tuple[str, ...] = ()  #: the runs' plausibility warnings, each once, in order (also raised)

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
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, fontsize=8)  # off the loops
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
    car, el, ctl = _rig_chain(preset, overrides, fidelity, reference_damping)
    run = functools.partial(_chain_run, car, el, ctl, duration_s, fidelity)
    runs, rows = {}, []
    n_runs = len(MEASURED_POWER) + (2 + FIT_EXPECTED_ROUNDS) * len(MEASURED_LOOPS)
    with progress_bar(n_runs, f"rig efficiency ({fidelity})", progress) as advance:
        for f in MEASURED_POWER["frequency_hz"]:
            r = run(Sine(0.008, float(f)))
            runs[f"power_{f:g}hz"] = r
            advance(description=f"rig efficiency ({fidelity}): {f:g} Hz done")
            rows.append(_power_row(f, r))
        loop_rows = []
        for a in MEASURED_LOOPS["amplitude_m"]:
            r = run(Sine(float(a), 3.0))
            runs[f"loop_{a * 1e3:g}mm"] = r
            advance(description=f"rig efficiency ({fidelity}): {a * 1e3:g} mm loop done")
            loop_rows.append(_loop_row(a, r, reference_damping, car.params))

        def loops_at(f_c: float) -> list[HarvestResult]:
            """The three loop runs with the Coulomb friction ``f_c`` [N] (c_fric = 0) in the dynamics."""
            fitted = car.params.model_copy(update={"F_c": f_c, "c_fric": 0.0})
            rig = car if (f_c, 0.0) == (car.params.F_c, car.params.c_fric) else QuarterCar(fitted, preset)
            out = []
            for a in MEASURED_LOOPS["amplitude_m"]:
                out.append(_chain_run(rig, el, ctl, duration_s, fidelity, Sine(float(a), 3.0)))
                advance(description=f"rig efficiency ({fidelity}): friction fit, F_c = {f_c:.4g} N, {a * 1e3:g} mm")
            return out

        fit, f_c, fit_runs = fit_friction_exact(
            loops_at, car.params, [runs[f"loop_{a * 1e3:g}mm"] for a in MEASURED_LOOPS["amplitude_m"]]
        )
    power, loops = _checked_tables(rows, loop_rows)
    tracking = pd.DataFrame([_tracking_row(f, runs[f"power_{f:g}hz"], el) for f in MEASURED_POWER["frequency_hz"]])
    for a, r in zip(MEASURED_LOOPS["amplitude_m"], fit_runs):
        runs[f"fit_{a * 1e3:g}mm"] = r
    return RigEfficiencyResult(power, loops, runs, fidelity, tracking, fit, f_c)


def _rig_chain(preset: str, overrides: dict | None, fidelity, reference_damping):
    """The rig study's quarter car (its mechanism's friction in the dynamics, theory §10; no other nonlinear
    element), its electrical chain and the constant reference damping; a setting the chain does not read refused."""
    from regensus.parameters.overrides import split_overrides

    if fidelity not in ("switched", "averaged"):
        raise SettingsError(f"fidelity must be 'switched' or 'averaged', got {fidelity!r}")
    if isinstance(reference_damping, bool) or not isinstance(reference_damping, (int, float)):
        raise SettingsError(f"reference_damping must be a number [N·s/m], got {type(reference_damping).__name__}")

    mech, elec = split_overrides(overrides or {})
    if "c_e" in mech or "R_load" in mech:
        name = "c_e" if "c_e" in mech else "R_load"
        raise SettingsError(
            f"{name} is not read by the rig study: its chain runs at the rig's reference damping of "
            f"{float(reference_damping):g} N·s/m (the measurements'), and its PMSM replaces the ideal EMD: drop {name}"
        )
    car = QuarterCar.from_preset(preset, **mech)
    other = [k for k in car.params.nonlinear_elements if k not in FRICTION_FIELDS]
    if other:
        raise ParameterError(
            f"the rig study's chain is linear but {', '.join(other)} set a nonlinear damper: only the mechanism's "
            "friction (F_c, c_fric) is in the rig's quarter car; leave the others unset"
        )
    # the mechanism's friction is in the chain's quarter car (theory §10): every run has it in its dynamics
    el = electrical_parameters(preset, elec)
    ctl = ConstantDamping(reference_damping)
    unread = unread_parameter(mech, elec, el, fidelity, ctl, dyno=False)  # every run is on a sine road
    if unread is not None:
        raise SettingsError(unread.replace("this run of the harvesting chain", "the rig study's chain"))
    return car, el, ctl


def _chain_run(car: QuarterCar, el, ctl, duration_s: float, fidelity, road) -> HarvestResult:
    """One run of the rig's chain on a sine road through :func:`regensus.simulation.simulate` (engine
    ``chain-switched`` or ``chain-averaged``): the chain's own :class:`HarvestResult`."""
    from regensus.simulation import simulate

    return simulate(car, road, duration_s, control=ctl, electrical=el, fidelity=fidelity).result


def _loop_row(amplitude_m: float, r: HarvestResult, reference_damping: float, params: SuspensionParameters) -> dict:
    """A loop's row: the EMD's equivalent damping, the chain's and the friction's parts of it, beside the rig's
    reference damping (the linear oil damper the measured loops used)."""
    total = r.equivalent_damping
    fric = r.friction_equivalent_damping
    return {
        "amplitude_m": amplitude_m,
        "simulated_emd": total,
        "linear_oil_damper": reference_damping,
        "simulated_emd_chain": total - fric,
        "friction_c_eq": fric,
        "coulomb_c_eq_per_newton": coulomb_unit_damping(r, params),
    }


def _checked_tables(rows: list[dict], loop_rows: list[dict]) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The power table and the loop table, each row checked finite (the efficiencies in [0, 1]), merged with
    the measurements (the measured η_DC/DC added)."""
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
    return power, loops


_run_rig_efficiency = run_rig_efficiency


@functools.wraps(_run_rig_efficiency)  # type: ignore[no-redef]
def run_rig_efficiency(*args, **kwargs) -> RigEfficiencyResult:  # the docstring is the wrapped one's
    from regensus.errors import PlausibilityWarning

    seen: list[str] = []
    caught: list = []
    try:
        with warnings.catch_warnings(record=True) as caught:  # kept for the report's Warnings table, then raised
            warnings.simplefilter("always", PlausibilityWarning)
            res = _run_rig_efficiency(*args, **kwargs)
    finally:  # raised again even when the run is refused, as they were before
        for w in caught:
            if not issubclass(w.category, PlausibilityWarning):
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
            elif str(w.message) not in seen:
                seen.append(str(w.message))
                warnings.warn(str(w.message), PlausibilityWarning, stacklevel=2)
    return dataclasses.replace(res, warnings=tuple(seen))


#: the friction fit's re-runs expected (the superposition's estimate, then one exact correction; theory §10)
FIT_EXPECTED_ROUNDS = 2
#: the friction fit stops when its next correction would move no loop's c_eq by more than this [N·s/m] (the
#: measured loops are given to 1 N·s/m)
FIT_TOLERANCE_NS_M = 0.05
#: at most this many exact rounds of the friction fit (each three loop runs)
FIT_MAX_ROUNDS = 5


def fit_friction_exact(loops_at, params: SuspensionParameters, runs: list[HarvestResult]):
    """Least-squares Coulomb ``F_c`` [N] (``c_fric = 0``) with the friction in the chain's dynamics (theory §10).

    Secant Gauss–Newton on ``r_i(F) = c_meas,i − c_i(F)``, ``c_i(F)`` the exact c_eq of the loop run with the
    friction ``F`` in its dynamics: from the superposition estimate on the frictionless loops
    (:func:`fit_coulomb_friction`), each round re-runs the three loops at ``F_k`` and corrects
    ``F_{k+1} = F_k + Σ d_i r_i / Σ d_i²`` with ``d_i = (c_i(F_k) − c_i(0))/F_k`` each loop's slope from the
    frictionless run; it stops when that correction would move no loop's c_eq by
    more than :data:`FIT_TOLERANCE_NS_M` N·s/m, and reports ``F_k`` with the values of its own runs. (``c_i`` is
    nearly linear in ``F``; li2019_rig at 3 s: two rounds.)

    Parameters
    ----------
    loops_at : callable
        ``loops_at(F_c)``: the three loop runs (3, 4, 5 mm at 3 Hz) with the Coulomb friction ``F_c`` [N].
    params : SuspensionParameters
        The rig's parameters (its ``F_c``, ``c_fric`` those of ``runs``; ``friction_smoothing_m_s`` the fit's v_ε).
    runs : list of HarvestResult
        The study's loop runs with ``params``' friction.

    Returns
    -------
    (pandas.DataFrame, float, list of HarvestResult)
        Per amplitude: ``measured_emd``, ``simulated_emd_chain`` (the frictionless c_eq), ``fitted_emd`` (the
        exact re-run at the fitted ``F_c``), ``residual`` (measured − fitted) and ``residual_without_friction``
        [N·s/m]; the fitted ``F_c`` [N]; and the runs at it.
    """
    measured = MEASURED_LOOPS["measured_emd"].to_numpy(dtype=float)
    frictionless = runs if params.F_c == 0.0 and params.c_fric == 0.0 else loops_at(0.0)
    c0 = np.array([r.equivalent_damping for r in frictionless])
    a0 = np.array([coulomb_unit_damping(r, params) for r in frictionless])  # the superposition's slopes
    _, f_c = fit_coulomb_friction(
        pd.DataFrame(
            {
                "amplitude_m": MEASURED_LOOPS["amplitude_m"],
                "measured_emd": measured,
                "simulated_emd_chain": c0,
                "coulomb_c_eq_per_newton": a0,
            }
        )
    )
    current = frictionless
    if f_c > 0.0:
        for k in range(FIT_MAX_ROUNDS):
            same = params.c_fric == 0.0 and f_c == params.F_c
            current = runs if same else loops_at(f_c)
            c = np.array([r.equivalent_damping for r in current])
            # each loop's dc_eq/dF_c: the secant from the frictionless run (a long base: the secant through the last two
            # rounds, 0.006 N apart, scattered and made the rounds wander by 0.06 N)
            d = (c - c0) / f_c
            step = float(np.sum(d * (measured - c)) / np.sum(d * d))
            step = max(f_c + step, 0.0) - f_c
            if float(np.max(np.abs(d * step))) <= FIT_TOLERANCE_NS_M or k == FIT_MAX_ROUNDS - 1:
                break  # F_c is the value of the runs in `current`
            f_c += step
    fitted = np.array([r.equivalent_damping for r in current])
    fit = pd.DataFrame(
        {
            "amplitude_m": MEASURED_LOOPS["amplitude_m"],
            "measured_emd": measured,
            "simulated_emd_chain": c0,
            "fitted_emd": fitted,
            "residual": measured - fitted,
            "residual_without_friction": measured - c0,
        }
    )
    return fit, f_c, list(current)


#: the nonlinear damper's fields the rig study takes: the mechanism's friction (theory §10)
FRICTION_FIELDS = ("F_c", "c_fric")


def coulomb_unit_damping(r: HarvestResult, params: SuspensionParameters) -> float:
    """Equivalent damping [N·s/m per N of F_c] of a unit Coulomb friction ``tanh(ṡ/v_ε)`` on a run's stroke.

    ``Σ tanh(ṡ/v_ε) ṡ / Σ ṡ²`` over the averaging window, on the run's own stroke: the superposition estimate of
    the friction's part (it neglects the friction's effect on the stroke, 2.9 % of that part at 3 mm on li2019_rig),
    with which the exact friction fit (:func:`fit_friction_exact`) starts.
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


def _tracking_row(frequency_hz: float, r: HarvestResult, el) -> dict:
    """One row of the tracking table: RMS T_ref, the RMS tracking error, their ratio and beside it the floor the
    bridge forces (:func:`~regensus.harvesting.control_loop.tracking_floor`, theory §10.6)."""
    ref, _ = r.torque_tracking_error()
    rel = r.torque_tracking_error_relative
    floor = tracking_floor(r, el)
    return {
        "frequency_hz": frequency_hz,
        "torque_ref_rms_nm": float(np.sqrt(np.mean(ref * ref))) if ref.size else 0.0,
        "tracking_error_rms_nm": r.torque_tracking_error_rms,
        "tracking_error_relative": rel if rel is not None else 0.0,  # 0: a zero reference (nothing to track)
        "tracking_floor_relative": floor if floor is not None else 0.0,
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
