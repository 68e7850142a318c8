"""Study A's rig efficiency test, simulated beside the measurement (SPEC §6, ``li2019_rig``).

Sine road of 8 mm at 1.5, 2, 3, 4 Hz under a constant reference damping of
1000 N·s/m: ``P_in_ave``, ``P_out_ave`` and ``η_DC/DC`` over whole excitation
periods in steady state (SPEC §3.4); and the equivalent damping from the
force–displacement loop at 3 Hz for road amplitudes of 3, 4 and 5 mm
(SPEC §3.5), beside the rig's measured values.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from .control import ConstantDamping
from .harvesting import HarvestResult, simulate_harvester
from .presets import electrical_parameters
from .roads import Sine
from .vehicle import QuarterCar

#: SPEC §6: rig measurements (reference damping 1000 N·s/m, 8 mm sine, 3 s windows)
MEASURED_POWER = pd.DataFrame({
    "frequency_hz": [1.5, 2.0, 3.0, 4.0],
    "measured_power_in_w": [1.61, 2.17, 3.66, 4.02],
    "measured_power_out_w": [1.16, 1.25, 2.62, 3.36],
})
#: SPEC §6: equivalent damping from loops at 3 Hz [N·s/m]
MEASURED_LOOPS = pd.DataFrame({
    "amplitude_m": [0.003, 0.004, 0.005],
    "measured_oil_damper": [1167.0, 1113.0, 930.0],
    "measured_emd": [1146.0, 1150.0, 1127.0],
})


@dataclass
class RigEfficiencyResult:
    """Simulated rig table and loops beside the measured ones."""

    power: pd.DataFrame  #: per frequency: simulated and measured P_in, P_out [W], η_DC/DC [-]
    loops: pd.DataFrame  #: per amplitude: simulated EMD c_eq, linear oil damper c_eq, measured [N·s/m]
    runs: dict[str, HarvestResult]  #: every simulation, keyed "power_<f>hz" / "loop_<A>mm"
    fidelity: str

    def plot_power(self, axes=None):
        """Two panels: P_in, P_out and η_DC/DC against frequency, simulated (solid) beside measured (dashed)."""
        from .plotting import new_figure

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


def run_rig_efficiency(preset: str = "li2019_rig", overrides: dict | None = None, fidelity: str = "switched",
                       duration_s: float = 3.0, reference_damping: float = 1000.0) -> RigEfficiencyResult:
    """Simulate the rig table and loops of SPEC §6 (``overrides``: canonical names, both sets)."""
    from .params import split_overrides

    mech, elec = split_overrides(overrides or {})
    car = QuarterCar.from_preset(preset, **mech)
    el = electrical_parameters(preset, elec)
    ctl = ConstantDamping(reference_damping)
    runs, rows = {}, []
    for f in MEASURED_POWER["frequency_hz"]:
        r = simulate_harvester(car, el, Sine(0.008, float(f)), ctl, duration_s, fidelity=fidelity)
        runs[f"power_{f:g}hz"] = r
        rows.append({"frequency_hz": f, "power_in_w": r.power_in_w, "power_out_w": r.power_out_w,
                     "efficiency_dcdc": r.efficiency_dcdc, "efficiency_system": r.efficiency_system,
                     "stroke_amplitude_m": 0.5 * float(np.ptp(r.signals["stroke"][r.window_mask()])),
                     "equivalent_damping": r.equivalent_damping, "energy_relative_residual": r.ledger["relative_residual"]})
    power = MEASURED_POWER.merge(pd.DataFrame(rows), on="frequency_hz")
    power["measured_efficiency_dcdc"] = power["measured_power_out_w"] / power["measured_power_in_w"]
    loop_rows = []
    for a in MEASURED_LOOPS["amplitude_m"]:
        r = simulate_harvester(car, el, Sine(float(a), 3.0), ctl, duration_s, fidelity=fidelity)
        runs[f"loop_{a * 1e3:g}mm"] = r
        loop_rows.append({"amplitude_m": a, "simulated_emd": r.equivalent_damping,
                          "linear_oil_damper": reference_damping})
    loops = MEASURED_LOOPS.merge(pd.DataFrame(loop_rows), on="amplitude_m")
    return RigEfficiencyResult(power, loops, runs, fidelity)


def write_rig_report(result: RigEfficiencyResult, output_dir, command: str = "") -> dict:
    """Tables, figures and ``report.html`` of the rig study; returns the paths written."""
    from .design.report import Section
    from .plotting import new_figure, plot_harvest

    sec = Section("Rig efficiency: simulated beside measured (SPEC §6, li2019_rig)", "rig-efficiency")
    sec.paragraphs.append(
        "Sine road 8 mm, reference damping 1000 N·s/m, averages over whole periods in the second half of "
        f"each run ({result.fidelity} fidelity). The PMSM, converter and battery values are assumed "
        "(see the preset file), so the comparison tests the model's structure, not a calibration.")
    sec.table("rig_power", "Input and output power against frequency", result.power)
    sec.table("rig_loops", "Equivalent damping from force loops at 3 Hz", result.loops)
    fig, ax = new_figure(1, 2, figsize=(10, 3.4))
    result.plot_power(ax[0])
    sec.figure(fig, "rig_power", "Rig power and efficiency, simulated and measured (SPEC §6).", result.power)
    run = result.runs["power_2hz"]
    fig, ax = new_figure(4, 1, figsize=(9, 8), sharex=True)
    plot_harvest(run, axes=ax[:, 0], t_range=(run.window_s[0], run.window_s[1]))
    sec.figure(fig, "rig_signals_2hz", "Speed and torque, powers, battery voltage and current, duty at 8 mm / 2 Hz.",
               run.to_dataframe())
    fig, ax = new_figure()
    loops_data = []
    for key, r in result.runs.items():
        if not key.startswith("loop_"):
            continue
        m = r.window_mask()
        ax[0, 0].plot(r.signals["stroke"][m] * 1e3, r.damper_force_n[m], lw=0.8,
                      label=f"{key[5:]}: c_eq = {r.equivalent_damping:.0f} N·s/m")
        loops_data.append(pd.DataFrame({"amplitude": key[5:], "stroke_m": r.signals["stroke"][m],
                                        "force_n": r.damper_force_n[m]}))
    ax[0, 0].set_xlabel("stroke [mm]")
    ax[0, 0].set_ylabel("EMD force [N]")
    ax[0, 0].legend()
    sec.figure(fig, "rig_loops", "Simulated EMD force–displacement loops at 3 Hz (SPEC §3.5).",
               pd.concat(loops_data) if loops_data else None)
    summary = {"fidelity": result.fidelity, "power": result.power.to_dict(orient="records"),
               "loops": result.loops.to_dict(orient="records")}
    return sec.write(output_dir, summary, command)
