"""regensus — design, simulate and evaluate energy-harvesting vehicle suspensions.

The Python API in one place (the CLI and report are thin layers over it)::

    import regensus as rs
    car = rs.QuarterCar.from_preset("li2019_car", c_e=1200.0)
    rs.modal_analysis(car).natural_frequencies_hz
    rs.frequency_response(car).plot()
    rs.harmonic_response(car.params, frequency_hz=[1, 2, 3], amplitude_m=0.008).efficiency
    rs.random_road_statistics(car.params, "C", 60 / 3.6).body_acceleration_rms
    rs.simulate(car, rs.roads.ISO8608Road("C", 16.7, seed=1), duration_s=30).energy
    rs.simulate(car, "iso:C:16.7:1", 30, control="skyhook:2500").engine   # 'semi-active': the engine inferred
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import lazy_loader as lazy

from regensus.errors import (
    InputFileError,
    OutputError,
    ParameterError,
    PlausibilityWarning,
    PresetError,
    RegensusError,
    ResultCheckError,
    SettingsError,
)
from regensus.version import __version__

# The API is imported on first use (lazy_loader, PEP 562), so that `import regensus` and the CLI's start-up
# stay fast: numpy, scipy and numba load only when a model or an analysis is touched.
__getattr__, _lazy_dir, _LAZY = lazy.attach(
    __name__,
    submodules=["fmu", "roads"],
    submod_attrs={
        "analysis.frequency": ["FrequencyResponse", "frequency_response"],
        "analysis.harmonic": ["HarmonicResult", "harmonic_response"],
        "analysis.loop": ["ForceLoop", "damper_loop", "equivalent_damping", "loop_work"],
        "analysis.modal": ["ModalResult", "modal_analysis", "natural_frequencies", "natural_frequencies_vs_inertance"],
        "analysis.random_road": ["RandomRoadStatistics", "random_road_statistics"],
        "analysis.vehicle": ["vehicle_frequency_response", "vehicle_modes", "vehicle_random_road_statistics"],
        "fmu.export": ["export_fmu"],
        "mechanics.nonlinear": ["simulate_nonlinear"],
        "mechanics.vehicle": ["Vehicle"],
        "mechanics.vehicle_time": ["VehicleSimulationResult", "simulate_vehicle", "simulate_vehicle_samples"],
        "mechanics.quarter_car": ["OUTPUTS", "QuarterCar"],
        "mechanics.time_domain": ["EnergyLedger", "SimulationResult", "simulate_samples"],
        "parameters.presets": ["Preset", "load_preset", "preset_names"],
        "parameters.suspension": ["SuspensionParameters", "make_parameters", "parameter_names"],
        "simulation": ["TimeResponse", "infer_engine", "simulate"],
        "studies.scenario": ["Scenario", "StudyResult", "run_study"],
    },
)

if TYPE_CHECKING:  # for type checkers and IDEs: the same names, imported eagerly
    from regensus import fmu, roads
    from regensus.analysis.frequency import FrequencyResponse, frequency_response
    from regensus.analysis.harmonic import HarmonicResult, harmonic_response
    from regensus.analysis.loop import ForceLoop, damper_loop, equivalent_damping, loop_work
    from regensus.analysis.modal import (
        ModalResult,
        modal_analysis,
        natural_frequencies,
        natural_frequencies_vs_inertance,
    )
    from regensus.analysis.random_road import RandomRoadStatistics, random_road_statistics
    from regensus.analysis.vehicle import (
        vehicle_frequency_response,
        vehicle_modes,
        vehicle_random_road_statistics,
    )
    from regensus.fmu.export import export_fmu
    from regensus.mechanics.nonlinear import simulate_nonlinear
    from regensus.mechanics.quarter_car import OUTPUTS, QuarterCar
    from regensus.mechanics.time_domain import EnergyLedger, SimulationResult, simulate_samples
    from regensus.mechanics.vehicle import Vehicle
    from regensus.mechanics.vehicle_time import VehicleSimulationResult, simulate_vehicle, simulate_vehicle_samples
    from regensus.parameters.presets import Preset, load_preset, preset_names
    from regensus.parameters.suspension import SuspensionParameters, make_parameters, parameter_names
    from regensus.simulation import TimeResponse, infer_engine, simulate
    from regensus.studies.scenario import Scenario, StudyResult, run_study


__all__ = [  # the lazily imported names, then the errors and the version
    "fmu",
    "roads",
    "export_fmu",
    "vehicle_frequency_response",
    "vehicle_modes",
    "vehicle_random_road_statistics",
    "simulate_nonlinear",
    "Vehicle",
    "VehicleSimulationResult",
    "simulate_vehicle",
    "simulate_vehicle_samples",
    "FrequencyResponse",
    "frequency_response",
    "HarmonicResult",
    "harmonic_response",
    "ForceLoop",
    "damper_loop",
    "equivalent_damping",
    "loop_work",
    "ModalResult",
    "modal_analysis",
    "natural_frequencies",
    "natural_frequencies_vs_inertance",
    "RandomRoadStatistics",
    "random_road_statistics",
    "OUTPUTS",
    "QuarterCar",
    "EnergyLedger",
    "SimulationResult",
    "simulate",
    "simulate_samples",
    "TimeResponse",
    "infer_engine",
    "Preset",
    "load_preset",
    "preset_names",
    "SuspensionParameters",
    "make_parameters",
    "parameter_names",
    "Scenario",
    "StudyResult",
    "run_study",
    "InputFileError",
    "OutputError",
    "ParameterError",
    "PlausibilityWarning",
    "PresetError",
    "RegensusError",
    "ResultCheckError",
    "SettingsError",
    "__version__",
]


def __dir__() -> list[str]:
    return sorted(__all__)
