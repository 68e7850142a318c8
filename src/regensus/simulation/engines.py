"""Which engine runs a time-domain simulation: the table of engines and the one rule that picks one.

The rule reads the system and the options, the way pvlib's ``ModelChain`` infers its models from the system
(:func:`infer_engine`; docs/architecture.md draws it):

==================  ===================================================================  ==========================
engine              when                                                                 runs
==================  ===================================================================  ==========================
vehicle-chain       a half or full car with ``control`` and a chain (``electrical`` given,  the chain at every corner
                    or the vehicle's own, a preset's ``[electrical]``), or a ``control``  (averaged, §3.6)
                    that is not a damping law
vehicle-nonlinear   a half or full car with a nonlinear element at a corner or a law     corners' integrator (§9.7)
vehicle-linear      a half or full car                                                   exact FOH, modal (§9.3)
chain-switched      ``drive``, or ``control`` that is not a damping law, or ``control``  the harvesting chain (§3)
                    with ``electrical`` (``fidelity`` switched, the default)
chain-averaged      as chain-switched, ``fidelity="averaged"``                           the averaged chain (§3.2)
semi-active         ``control`` a damping law and no ``electrical``                      compiled integrator (§10.9)
tire-network        ``tire_damping="network[:F_LO:F_HI]"``                               exact FOH + network (§10.7)
nonlinear           a nonlinear element (friction, stops, bilinear, blow-off, map, …)    compiled integrator (§10.2)
linear              the linear quarter car                                               exact FOH (§1, §3.4)
==================  ===================================================================  ==========================

Each engine's runner is in :mod:`regensus.simulation.entry` (:data:`RUNNERS`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

#: the options of :func:`regensus.simulation.simulate` that select or parametrise an engine (not the system,
#: the road or the duration); each engine reads a subset of them and refuses the others
OPTIONS = (
    "sample_rate_hz",
    "x0",
    "tire_damping_frequency",
    "tire_damping",
    "control",
    "c_min",
    "c_max",
    "converter",
    "machine",
    "fidelity",
    "substeps",
    "electrical",
    "drive",
    "tracks",
    "rtol",
    "store",
)

#: the damping laws' names (``--control`` forms the semi-active car runs; ``constant:C`` too)
LAW_FORMS = ("constant", "skyhook", "groundhook", "hybrid", "add", "max-harvest")


@dataclass(frozen=True)
class Engine:
    """One engine of :func:`regensus.simulation.simulate`: its ``name`` (the response's ``engine``), the options
    it reads, what it is (for the messages) and the function that runs it (set by :mod:`regensus.simulation.entry`
    through :data:`RUNNERS`)."""

    name: str
    reads: frozenset[str]
    description: str
    vehicle: bool = False
    chain: bool = False
    extra: dict[str, Any] = field(default_factory=dict, compare=False)

    def run(self, *args, **kwargs):
        """Run the engine (its function in :data:`RUNNERS`)."""
        return RUNNERS[self.name](*args, **kwargs)


_QC = frozenset({"sample_rate_hz", "x0", "tire_damping_frequency"})
_CHAIN = frozenset({"control", "c_min", "c_max", "fidelity", "substeps", "electrical", "drive"})

#: every engine, by name
ENGINES: dict[str, Engine] = {
    e.name: e
    for e in (
        Engine("linear", _QC | {"tire_damping"}, "the linear quarter car (exact first-order hold)"),
        Engine("tire-network", _QC | {"tire_damping"}, "the quarter car with its tire-damping network"),
        Engine("nonlinear", _QC | {"tire_damping", "rtol"}, "the nonlinear quarter car (compiled integrator)"),
        Engine(
            "semi-active",
            _QC | {"tire_damping", "rtol", "control", "c_min", "c_max", "converter", "machine"},
            "the ideal semi-active car (a law on a preset without an electrical chain)",
        ),
        Engine("chain-switched", _CHAIN, "the harvesting chain (switched)", chain=True),
        Engine("chain-averaged", _CHAIN - {"substeps"}, "the harvesting chain (averaged)", chain=True),
        Engine("vehicle-linear", frozenset({"sample_rate_hz", "x0", "tracks"}), "the half or full car", vehicle=True),
        Engine(
            "vehicle-nonlinear",
            frozenset({"sample_rate_hz", "tracks", "control", "c_min", "c_max"}),
            "the half or full car with nonlinear elements",
            vehicle=True,
        ),
        Engine(
            "vehicle-chain",
            frozenset({"tracks", "control", "fidelity", "electrical", "store"}),
            "the half or full car with the harvesting chain at every corner",
            vehicle=True,
            chain=True,
        ),
    )
}

#: the function that runs each engine (filled by :mod:`regensus.simulation.entry`)
RUNNERS: dict[str, Callable[..., Any]] = {}


def control_kind(control) -> str:
    """The form of a ``control``: a string's name before its first ``:`` (lower case), ``"law"`` for a
    :class:`~regensus.mechanics.control_laws.DampingLaw`, ``"reference"`` for a chain reference object."""
    if isinstance(control, str):
        return control.strip().partition(":")[0].strip().lower()
    from regensus.mechanics.control_laws import DampingLaw

    return "law" if isinstance(control, DampingLaw) else "reference"


def is_law(control) -> bool:
    """Whether ``control`` is a damping law (or ``constant:C``), which the semi-active car can run."""
    kind = control_kind(control)
    return kind == "law" or kind in LAW_FORMS


def is_vehicle(system) -> bool:
    """Whether ``system`` is a half or full car (:class:`~regensus.mechanics.vehicle.Vehicle`)."""
    from regensus.mechanics.vehicle import Vehicle

    return isinstance(system, Vehicle)


def vehicle_is_linear(vehicle) -> bool:
    """Whether every corner of a half or full car has a linear damper."""
    return all(vehicle.params.corner(a).damper_is_linear for a in vehicle.params.axles)


def infer_engine(system, *, control=None, fidelity=None, tire_damping=None, electrical=None, drive=None) -> Engine:
    """The engine that runs ``system`` with these options (the rule of the module's table).

    Parameters
    ----------
    system : QuarterCar or Vehicle or None
        The quarter car (None only on the dynamometer, ``drive`` given), or the half or full car.
    control, fidelity, tire_damping, electrical, drive
        As :func:`regensus.simulation.simulate`; only whether they are given (and the form of ``control``,
        ``fidelity`` and ``tire_damping``) matters here.

    Returns
    -------
    Engine
        One of :data:`ENGINES`; ``.name`` is what :attr:`TimeResponse.engine` reports.
    """
    chain = drive is not None or (control is not None and (electrical is not None or not is_law(control)))
    if is_vehicle(system):
        # a vehicle carries its chain (Vehicle.electrical, a preset's [electrical] table): a control then drives it
        if chain or (control is not None and getattr(system, "electrical", None) is not None):
            return ENGINES["vehicle-chain"]
        linear = control is None and vehicle_is_linear(system)
        return ENGINES["vehicle-linear" if linear else "vehicle-nonlinear"]
    if chain:
        averaged = isinstance(fidelity, str) and fidelity.strip().lower() == "averaged"
        return ENGINES["chain-averaged" if averaged else "chain-switched"]
    if control is not None:
        return ENGINES["semi-active"]
    if isinstance(tire_damping, str) and tire_damping.strip().lower().partition(":")[0] == "network":
        return ENGINES["tire-network"]
    if system is not None and not system.params.damper_is_linear:
        return ENGINES["nonlinear"]
    return ENGINES["linear"]
