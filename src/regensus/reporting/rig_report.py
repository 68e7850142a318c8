"""The rig-efficiency study's output folder: tables, figures and ``report.html``."""

from __future__ import annotations

import html

import numpy as np
import pandas as pd

from regensus.errors import SettingsError
from regensus.plotting import new_figure, plot_harvest
from regensus.reporting.page import Section
from regensus.studies.rig_efficiency import RigEfficiencyResult


def write_rig_report(result: RigEfficiencyResult, output_dir, command: str = "") -> dict:
    """Tables, figures and ``report.html`` of the rig study; returns the paths written.

    Raises :class:`~regensus.errors.SettingsError` for a ``result`` that is not a
    :class:`RigEfficiencyResult` and :class:`~regensus.errors.OutputError` for an unusable folder.
    """
    if not isinstance(result, RigEfficiencyResult):
        raise SettingsError(
            f"write_rig_report needs the RigEfficiencyResult of run_rig_efficiency, got {type(result).__name__}"
        )
    sec = Section("Rig efficiency: simulated beside measured (theory §6, li2019_rig)", "rig-efficiency")
    sec.paragraphs.append(
        "Sine road 8 mm, reference damping 1000 N·s/m, averages over whole periods in the second half of "
        f"each run ({result.fidelity} fidelity). The PMSM, converter and battery values are assumed "
        "(see the preset file), so the comparison tests the model's structure, not a calibration."
    )
    sec.paragraphs.insert(0, f'<b id="verdict">Verdict: {html.escape(rig_verdict(result.power))}</b>')
    sec.paragraphs.append(html.escape(rig_gap_text(result.power)))
    if result.warnings:
        sec.table(
            "rig_warnings",
            f"Warnings ({len(result.warnings)}), each with the design it belongs to",
            pd.DataFrame(
                {"design": ["the rig (its preset's chain)"] * len(result.warnings), "warning": list(result.warnings)}
            ),
        )
    else:
        sec.paragraphs.append("Warnings: none (every run stayed within the model's range).")
    sec.table("rig_power", "Input and output power against frequency", result.power)
    sec.table("rig_loops", "Equivalent damping from force loops at 3 Hz", result.loops)
    fig, ax = new_figure(1, 2, figsize=(10, 3.4))
    result.plot_power(ax[0])
    sec.figure(
        fig,
        "rig_power",
        "Rig power and efficiency, simulated and measured (theory §6). " + rig_gap_text(result.power),
        result.power,
    )
    run = result.runs["power_2hz"]
    fig, ax = new_figure(4, 1, figsize=(9, 8), sharex=True)
    plot_harvest(run, axes=ax[:, 0], t_range=(run.window_s[0], run.window_s[1]))
    sec.figure(
        fig,
        "rig_signals_2hz",
        "Speed and torque, powers, battery voltage and current, duty at 8 mm / 2 Hz.",
        run.to_dataframe(),
    )
    if len(result.tracking):
        sec.table(
            "rig_tracking",
            "Torque tracking: RMS of T_brake − T_ref (T_brake = −T_act) against frequency, absolute and relative "
            "to RMS T_ref, beside the floor the diode bridge forces (tracking_floor_relative: the reference the bridge "
            "cannot carry at the stroke's speed, zero torque in its dead zone near zero velocity, and the current's "
            "rise through the phase inductance after it; theory §10.6)",
            result.tracking,
        )
    if "power_2hz" in result.runs:
        fig, ax = new_figure(figsize=(9, 3.4))
        result.plot_tracking(ax[0, 0])
        sec.figure(
            fig,
            "rig_tracking_2hz",
            "Torque reference T_ref against the actual torque (braking sense −T_act, period means) over the last "
            f"two periods at 8 mm / 2 Hz ({result.fidelity} fidelity).",
            result.tracking_signals(),
        )
    fig, ax = new_figure()
    result.plot_loops(ax[0, 0])
    sec.figure(
        fig,
        "rig_loops",
        "Simulated EMD force–displacement loops at 3 Hz (theory §3.5).",
        result.loop_signals(),
    )
    if len(result.friction_fit):
        sec.paragraphs.append(html.escape(friction_fit_text(result)))
        sec.table("rig_friction_fit", "Coulomb friction fitted to the measured EMD loops at 3 Hz", result.friction_fit)
    summary = {
        "fidelity": result.fidelity,
        "power": result.power.to_dict(orient="records"),
        "loops": result.loops.to_dict(orient="records"),
        "tracking": result.tracking.to_dict(orient="records"),
        "friction_fit": result.friction_fit.to_dict(orient="records"),
        "fitted_friction_n": result.fitted_friction_n,
    }
    return sec.write(output_dir, summary, command)


def rig_verdict(p: pd.DataFrame) -> str:
    """What the rig study concludes, from its power table ``p``: the frequency to harvest at (the most output
    power, and the best DC/DC efficiency) and what of the model to trust (the efficiency's worst gap to the
    measured one, in percentage points, against the input power's ratio)."""
    best_p = p.loc[p.power_out_w.idxmax()]
    best_e = p.loc[p.efficiency_dcdc.idxmax()]
    gap = float(np.max(np.abs(p.efficiency_dcdc - p.measured_efficiency_dcdc)))
    ratio = float(np.max(p.power_in_w / p.measured_power_in_w))
    where = (
        f"run the harvester at {best_p.frequency_hz:g} Hz: it delivers the most output power there "
        f"({best_p.power_out_w:.3g} W simulated, {best_p.measured_power_out_w:.3g} W measured)"
    )
    if best_e.frequency_hz != best_p.frequency_hz:
        where += f", while the DC/DC efficiency is best at {best_e.frequency_hz:g} Hz ({best_e.efficiency_dcdc:.3g})"
    if gap <= RIG_TRUST_GAP:
        trust = (
            f"Trust the model's efficiency (within {100 * gap:.1f} percentage points of the measured η_DC/DC at "
            f"every frequency) more than its absolute power (the simulated P_in reaches {ratio:.1f}× the measured; "
            "see below)."
        )
    else:
        trust = (
            f"The model is not calibrated to this rig: its η_DC/DC differs from the measured by up to {100 * gap:.1f} "
            f"percentage points and its P_in reaches {ratio:.1f}× the measured (see below); use it for the trend "
            "between frequencies, not for absolute numbers."
        )
    return f"Of the frequencies tested, {where}. {trust}"


#: largest gap [-] between simulated and measured η_DC/DC for which the rig verdict trusts the model's efficiency
RIG_TRUST_GAP = 0.05


def rig_gap_text(p: pd.DataFrame) -> str:
    """Why the simulated rig input power exceeds the measured one above 1.5 Hz (docs/power-chain.md §9),
    with the ratios and strokes of the table ``p``."""
    lo, hi = p.iloc[0], p.iloc[-1]
    ratio = hi.power_in_w / hi.measured_power_in_w
    c_ref = 1000.0  # the rig runs' reference damping [N·s/m]
    x_meas = np.sqrt(2.0 * hi.measured_power_in_w / c_ref) / (2.0 * np.pi * hi.frequency_hz)
    return (
        f"Why simulated and measured P_in part above {lo.frequency_hz:g} Hz: at {lo.frequency_hz:g} Hz they agree "
        f"({lo.power_in_w:.3g} against {lo.measured_power_in_w:.3g} W), at {hi.frequency_hz:g} Hz the simulated "
        f"P_in is {ratio:.1f}× the measured ({hi.power_in_w:.3g} against {hi.measured_power_in_w:.3g} W). "
        "The controller holds the damping at the reference, so P_in ≈ ½ c_ref (2πf)² X² depends on the stroke X: "
        f"the model's stroke grows above the body mode towards the 8 mm road amplitude "
        f"({lo.stroke_amplitude_m * 1e3:.2g} → {hi.stroke_amplitude_m * 1e3:.2g} mm), while the measured P_in implies "
        f"a stroke of only {x_meas * 1e3:.2g} mm at {hi.frequency_hz:g} Hz. The study did not report the rig's stroke; "
        "the likely causes are a servo actuator that did not deliver 8 mm at higher frequency, rig masses or "
        "compliance different from the preset, or scatter in the 3 s windows. The simulated η_DC/DC stays "
        "nearly constant, as a chain with fixed components should (docs/power-chain.md §9)."
    )


def friction_fit_text(result: RigEfficiencyResult) -> str:
    """The friction fit in one paragraph: the fitted F_c and how well the three loop amplitudes then match."""
    f = result.friction_fit
    res = ", ".join(f"{r * 1e3:g} mm {d:+.3g}" for r, d in zip(f.amplitude_m, f.residual))
    return (
        f"Friction fit (theory §10): a Coulomb friction F_c = {result.fitted_friction_n:.3g} N in the screw and motor "
        "(c_fric = 0, least squares over the three amplitudes, in the chain's dynamics: the loops re-run with it) "
        f"brings the simulated EMD loops to {', '.join(f'{c:.0f}' for c in f.fitted_emd)} N·s/m against the measured "
        f"{', '.join(f'{c:.0f}' for c in f.measured_emd)}: residuals {res} N·s/m, RMS {_rms(f.residual):.3g} against "
        f"{_rms(f.residual_without_friction):.3g} without friction. Run with --set F_c=… to run the rig with a friction."
    )


def _rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(np.asarray(x, dtype=float)))))
