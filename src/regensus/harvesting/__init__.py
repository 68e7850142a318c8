"""The study-A harvesting chain: PMSM → diode bridge → buck-boost → store, under the damping controller.

Components' closed forms (:mod:`~regensus.harvesting.pmsm`,
:mod:`~regensus.harvesting.converter`), what drives the chain
(:mod:`~regensus.harvesting.drives`), damping references
(:mod:`~regensus.harvesting.references`), the compiled kernels
(:mod:`~regensus.harvesting.switched`, :mod:`~regensus.harvesting.averaged`),
their run (:mod:`~regensus.harvesting.chain`) and its result
(:mod:`~regensus.harvesting.result`); the chain at every corner of a vehicle
(:mod:`~regensus.harvesting.corners_chain`).
"""

from regensus.harvesting.chain import param_vector, simulate_averaged, simulate_harvester
from regensus.harvesting.corners_chain import CornerRoads, VehicleChainResult, simulate_vehicle_chain
from regensus.harvesting.drives import ConstantSpeed, parse_drive
from regensus.harvesting.references import (
    CallableDamping,
    ConstantDamping,
    Control,
    FixedDuty,
    PiecewiseDamping,
    parse_control,
)
from regensus.harvesting.result import HarvestResult

__all__ = [
    "param_vector",
    "simulate_averaged",
    "simulate_harvester",
    "simulate_vehicle_chain",
    "VehicleChainResult",
    "CornerRoads",
    "ConstantSpeed",
    "parse_drive",
    "CallableDamping",
    "ConstantDamping",
    "Control",
    "FixedDuty",
    "PiecewiseDamping",
    "parse_control",
    "HarvestResult",
]
