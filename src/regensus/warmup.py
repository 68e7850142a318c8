"""Compile (or load from numba's on-disk cache) every regensus kernel once: ``python -m regensus.warmup``.

``make run``'s install step runs it after ``pip install``, so that the first study, simulation or
sweep does not stop to compile. Each kernel group is driven through the public API on a tiny input
(a fraction of a second of compute once compiled); the compile notice of :mod:`regensus.jit` prints
``compiling … (first run only; cached on disk afterwards) …`` for every kernel that compiles, and
nothing for one loaded from the cache. One line per group follows with its time.
"""

from __future__ import annotations

import importlib
import inspect
import re
import sys
import time
import warnings
from collections.abc import Callable
from typing import IO, Any

import numpy as np

from regensus.errors import RegensusError
from regensus.jit import announce_compiles, prefer_compiled

# the modules that define numba kernels (tests/test_warmup checks the list against the source)
KERNEL_MODULES = (
    "regensus.mechanics.kernel",
    "regensus.mechanics.vehicle_kernel",
    "regensus.mechanics.nonlinear_kernel",
    "regensus.mechanics.corners",
    "regensus.mechanics.corners_kernel",
    "regensus.harvesting.corners_chain",
    "regensus.analysis.vehicle_spectral_kernel",
    "regensus.analysis.harmonic",
    "regensus.harvesting.switched",
    "regensus.harvesting.averaged",
    "regensus.harvesting.guards",
    "regensus.harvesting.control_loop",
    "regensus.design.bench_emulation",
    "regensus.design.sensitivity",
)


def _quarter_car() -> None:
    from regensus.mechanics.quarter_car import QuarterCar
    from regensus.mechanics.time_domain import simulate
    from regensus.roads import Sine

    simulate(QuarterCar.from_preset("li2019_rig"), Sine(0.008, 3.0), 0.2)


def _nonlinear() -> None:
    from regensus.analysis.loop import parameters_loop
    from regensus.mechanics.control_laws import parse_law
    from regensus.mechanics.nonlinear import law_damping, simulate_nonlinear
    from regensus.mechanics.quarter_car import QuarterCar
    from regensus.roads import Sine

    car = QuarterCar.from_preset("li2019_car", F_c=20.0, stroke_max=0.03)
    simulate_nonlinear(car, Sine(0.01, 3.0), 0.2)
    parameters_loop(car.params, 3.0, 0.004)
    simulate_nonlinear(car.with_overrides(transmission="rectifier"), Sine(0.01, 3.0), 0.2)  # the rectifier kernel
    simulate_nonlinear(car.with_overrides(eta_screw_fwd=0.9), Sine(0.01, 3.0), 0.2)  # the lossy screw's kernel
    law = parse_law("skyhook:2500")
    simulate_nonlinear(QuarterCar.from_preset("li2019_car"), Sine(0.01, 3.0), 0.2, law=law)  # a semi-active run
    law_damping(law, np.zeros(2), np.ones(2), np.zeros(2))


def _vehicle() -> None:
    from regensus.mechanics import vehicle_time
    from regensus.mechanics.vehicle import Vehicle
    from regensus.roads.two_track import TwoTrackISORoad

    v = Vehicle.from_preset("generic_sedan_emd")
    road = TwoTrackISORoad("C", 20.0, seed=1)
    for model in ("full", "half"):
        r = vehicle_time.simulate_vehicle(Vehicle(v.params, model), road, 0.5, 200.0)
        r.outputs  # noqa: B018 (formed on first access: compiles its kernels)
    from regensus.analysis.vehicle_spectral import vehicle_spectral_statistics

    vehicle_spectral_statistics({"c_e_f": np.array([1800.0, 2000.0])}, v, "C", 20.0)  # the sweeps' kernel
    limit = vehicle_time.MODAL_CONDITION_LIMIT
    try:  # the exact-basis path, which runs for a nearly defective Φ: force it once
        vehicle_time.MODAL_CONDITION_LIMIT = 0.0
        vehicle_time.simulate_vehicle(v, road, 0.5, 200.0)
    finally:
        vehicle_time.MODAL_CONDITION_LIMIT = limit


def _whole_car() -> None:
    from regensus.harvesting.corners_chain import simulate_vehicle_chain
    from regensus.mechanics.control_laws import parse_law
    from regensus.mechanics.vehicle import Vehicle
    from regensus.mechanics.vehicle_nonlinear import simulate_vehicle_nonlinear
    from regensus.roads import Bump, Sine

    v = Vehicle.from_preset("generic_sedan_emd", F_c_f=20.0, stroke_max_r=0.05)
    for model in ("full", "half"):  # the corners' integrator: real dampers and a law at every corner
        simulate_vehicle_nonlinear(Vehicle(v.params, model), Bump(0.02, 1.0, 10.0), 0.2)
        simulate_vehicle_nonlinear(Vehicle(v.params, model), Bump(0.02, 1.0, 10.0), 0.2, law=parse_law("skyhook:2500"))
    chain = Vehicle.from_preset("generic_sedan_chain")
    simulate_vehicle_chain(chain, Sine(0.005, 2.0), 0.05, control="constant:1000")  # the chain at every corner
    simulate_vehicle_chain(chain, Sine(0.005, 2.0), 0.05, control="skyhook:2500")


def _harmonic() -> None:
    from regensus.analysis.harmonic import harmonic_response, harmonic_summary
    from regensus.mechanics.quarter_car import QuarterCar

    params = QuarterCar.from_preset("li2019_rig").params
    harmonic_response(params, 1.0, 0.01)  # the CLI's call: scalars
    harmonic_response(params, [0.5, 1.0, 2.0], 0.01)  # a frequency grid
    design = {"m_s": np.ones(2), "m_u": 1.0, "k_s": 1.0, "k_t": 1.0, "c_s": 1.0}  # a sweep's design arrays
    harmonic_response({**design, "m_s": np.ones((2, 1))}, np.ones(2))
    harmonic_summary(design, np.ones(2), 0.01, ["efficiency"])


def _chain() -> None:
    from regensus.harvesting.chain import simulate_harvester
    from regensus.harvesting.drives import ConstantSpeed
    from regensus.harvesting.references import ConstantDamping, FixedDuty
    from regensus.mechanics.quarter_car import QuarterCar
    from regensus.parameters.presets import electrical_parameters
    from regensus.roads import Sine

    car = QuarterCar.from_preset("li2019_rig")
    el = electrical_parameters("li2019_rig")
    simulate_harvester(None, el, ConstantSpeed(100.0), FixedDuty(0.4), 0.01, lead=car.params.lead)
    r = simulate_harvester(car, el, Sine(0.008, 3.0), ConstantDamping(1000.0), 0.05, fidelity="averaged")
    from regensus.harvesting.control_loop import tracking_floor

    tracking_floor(r, el)  # its dynamic programme's kernel
    from regensus.harvesting.references import law_control
    from regensus.mechanics.control_laws import parse_law

    law = law_control(parse_law("skyhook:2500"))  # the averaged kernel's law variant compiles separately
    simulate_harvester(car, el, Sine(0.008, 3.0), law, 0.05, fidelity="averaged")


def _design() -> None:
    from regensus.design.bench_emulation import SupercapHarvester, bench_run
    from regensus.design.sensitivity import harmonic_derivatives
    from regensus.mechanics.quarter_car import QuarterCar
    from regensus.roads import SteppedSine

    params = QuarterCar.from_preset("wang_hybrid").params
    bench_run(params, 400.0, SupercapHarvester(), SteppedSine(((2.0, 0.005, 0.5),)))
    harmonic_derivatives(params, [0.5, 1.0, 2.0], 0.01)


GROUPS: tuple[tuple[str, Callable[[], None]], ...] = (
    ("quarter car (time domain)", _quarter_car),
    ("nonlinear damper (friction, stops)", _nonlinear),
    ("half and full car (time domain, spectral)", _vehicle),
    ("whole car (real dampers, laws and the chain at every corner)", _whole_car),
    ("harmonic response", _harmonic),
    ("harvesting chain (switched, averaged)", _chain),
    ("design (bench emulation, sensitivities)", _design),
)


def kernels() -> list[Any]:
    """The package's entry kernels: every numba dispatcher called from Python. Helpers called only by
    other kernels of their module (and ``inline="always"`` ones) are compiled into their callers, and a
    caller loaded from the disk cache does not load them, so they are left out."""
    from numba.core.registry import CPUDispatcher

    found = []
    for name in KERNEL_MODULES:
        module = importlib.import_module(name)
        own = [o for o in vars(module).values() if isinstance(o, CPUDispatcher) and o.py_func.__module__ == name]
        sources = {o: inspect.getsource(o.py_func) for o in own}
        for obj in own:
            callee = re.compile(rf"\b{obj.py_func.__name__}\(")
            called = any(callee.search(src) for other, src in sources.items() if other is not obj)
            if not called and obj.targetoptions.get("inline", "never") != "always":
                found.append(obj)
    return found


def warm(stream: IO[str] | None = None) -> dict[str, float]:
    """Compile or load every kernel group; one line per group on ``stream`` (default stderr).

    Parameters
    ----------
    stream : file-like, optional
        Where the compile notices and the group lines go; default ``sys.stderr``.

    Returns
    -------
    dict
        Wall time [s] per group.

    Raises
    ------
    RegensusError
        If a group's tiny run fails (a defect: each input is valid).
    """
    stream = sys.stderr if stream is None else stream
    announce_compiles(stream, only_interactive=False)
    prefer_compiled()  # the tiny inputs below would otherwise run interpreted (regensus.jit.interpret)
    times = {}
    for label, run in GROUPS:
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # tiny runs: plausibility warnings are no news here
            run()
        times[label] = time.perf_counter() - t0
        print(f"kernels ready: {label} ({times[label]:.1f} s)", file=stream, flush=True)
    return times


def main() -> int:
    t0 = time.perf_counter()
    print("warming regensus's compiled kernels (they compile only on the first run) …", file=sys.stderr, flush=True)
    try:
        warm()
    except RegensusError as e:
        print(f"error: warming the kernels failed: {e}", file=sys.stderr)
        return 1
    print(f"all kernels ready in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
