"""Export a linear suspension model as a native FMI 2.0 co-simulation FMU (theory §11, docs/howto-fmu.md).

:func:`export_fmu` writes the FMU of a :class:`~regensus.mechanics.quarter_car.QuarterCar` or a half or full
:class:`~regensus.mechanics.vehicle.Vehicle`: generated C sources (C99 and libm only), modelDescription.xml and,
with a C compiler, the binary for this platform. No Python is needed to run it. With ``electrical=`` (a quarter
car's chain) the FMU is the quarter car with its averaged harvesting chain (:mod:`regensus.fmu.chain`, theory §11).
"""

from regensus.fmu.export import FmuExport, export_fmu
from regensus.fmu.model import FmuModel, fmu_model

__all__ = ["FmuExport", "FmuModel", "export_fmu", "fmu_model"]
