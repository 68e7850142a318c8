"""The rig-efficiency study's output folder: tables, figures and ``report.html``."""

from __future__ import annotations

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
    sec.table("rig_power", "Input and output power against frequency", result.power)
    sec.table("rig_loops", "Equivalent damping from force loops at 3 Hz", result.loops)
    fig, ax = new_figure(1, 2, figsize=(10, 3.4))
    result.plot_power(ax[0])
    sec.figure(fig, "rig_power", "Rig power and efficiency, simulated and measured (theory §6).", result.power)
    run = result.runs["power_2hz"]
    fig, ax = new_figure(4, 1, figsize=(9, 8), sharex=True)
    plot_harvest(run, axes=ax[:, 0], t_range=(run.window_s[0], run.window_s[1]))
    sec.figure(
        fig,
        "rig_signals_2hz",
        "Speed and torque, powers, battery voltage and current, duty at 8 mm / 2 Hz.",
        run.to_dataframe(),
    )
    fig, ax = new_figure()
    result.plot_loops(ax[0, 0])
    sec.figure(
        fig,
        "rig_loops",
        "Simulated EMD force–displacement loops at 3 Hz (theory §3.5).",
        result.loop_signals(),
    )
    summary = {
        "fidelity": result.fidelity,
        "power": result.power.to_dict(orient="records"),
        "loops": result.loops.to_dict(orient="records"),
    }
    return sec.write(output_dir, summary, command)
