"""One entry point for every time-domain run: :func:`simulate` infers the engine
(:func:`~regensus.simulation.engines.infer_engine`) and returns one
:class:`~regensus.simulation.response.TimeResponse` (docs/architecture.md, "One simulate").

The layer sits above the mechanics and the harvesting chain (it runs both) and below design, studies and the CLI,
which call it.
"""

from regensus.simulation.engines import ENGINES, Engine, infer_engine
from regensus.simulation.entry import CLI_FLAGS, simulate
from regensus.simulation.response import TimeResponse

__all__ = ["CLI_FLAGS", "ENGINES", "Engine", "TimeResponse", "infer_engine", "simulate"]
