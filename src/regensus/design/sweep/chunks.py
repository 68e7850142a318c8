"""The designs and result columns of one chunk: a pure function of (spec, chunk index)."""

from __future__ import annotations

import functools
import math
import warnings
from typing import TYPE_CHECKING

import numpy as np

from regensus.design.sweep.spec import NONLINEAR_TIME_DOMAIN_OUTPUTS, TIME_DOMAIN_OUTPUTS, SweepSpec
from regensus.design.variables import design_mapping, random_road_metrics

if TYPE_CHECKING:
    from regensus.roads import Road

BLOCK_POINTS = 250_000  # points per harmonic_response call inside a chunk (cache-sized)


@functools.lru_cache(maxsize=4)
def unit_sample(method: str, n: int, d: int, seed: int) -> np.ndarray:
    """``n`` seeded points in the unit cube [0, 1)^d: Latin hypercube (``"lhs"``) or scrambled Sobol'."""
    from scipy.stats import qmc

    if method == "lhs":
        return qmc.LatinHypercube(d=d, seed=seed).random(n)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # balance warning for n not a power of 2
        return qmc.Sobol(d=d, scramble=True, seed=seed).random(n)


def unit_rows(method: str, n: int, d: int, seed: int, start: int, stop: int) -> np.ndarray:
    """Rows ``start:stop`` of :func:`unit_sample` ``(method, n, d, seed)``, bit for bit.

    A Latin hypercube is a permutation of all ``n`` strata, so its whole sample is made (and kept, per
    process); a Sobol' sequence is fast-forwarded to ``start``, so a chunk holds only its own rows.
    """
    if method == "lhs":
        return unit_sample(method, n, d, seed)[start:stop]
    from scipy.stats import qmc

    sobol = qmc.Sobol(d=d, scramble=True, seed=seed)
    if start:
        sobol.fast_forward(start)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # balance warning for n not a power of 2
        return sobol.random(stop - start)


def chunk_memory_bytes(spec: SweepSpec) -> int:
    """Bytes one process holds at once while it computes and writes the largest chunk of ``spec`` (an
    over-estimate: peak traced allocations measured on small chunks times 1.5-3)."""
    cs = min(spec.effective_chunk_size, spec.n_designs)
    d = len(spec.names)
    if spec.analysis == "harmonic":
        o = len(spec.harmonic.outputs)
        if spec.harmonic.store == "full":  # measured 153 B per point (d = 2, o = 4)
            points = cs * spec.rows_per_design
            return 24 * (4 + d + 2 * o) * points
        return 16 * (12 + d + 4 * o) * cs  # measured 144 B per design (d = 2, o = 4)
    n_points = spec.random_road.resolved(spec.is_vehicle)["n_points"] if spec.analysis == "random_road" else 0
    if spec.analysis == "random_road" and spec.is_vehicle:  # per-design matrices and the road factor
        return 2048 * cs + 1024 * n_points + 16 * (8 + d + len(spec.random_road.outputs)) * cs
    if spec.analysis == "random_road":  # spectral blocks of 128 designs x n_points: measured 113 B per line
        block = min(cs, 128)
        return 192 * block * n_points + 16 * (22 + d) * cs
    if spec.analysis == "harvester":  # one averaged run at a time: its steps (drive, reference) and record rows
        hs = spec.harvester.resolved()
        # the default step is 0.2 ms, or shorter for a fast circuit (4x allowed for here)
        steps = math.ceil(hs["duration_s"] / hs["step_s"]) if hs["step_s"] else 4 * math.ceil(hs["duration_s"] / 2e-4)
        rows = math.ceil(hs["duration_s"] / hs["record_every_s"]) + 1
        return 32 * steps + 3 * 8 * 40 * rows + 16 * (8 + d + len(spec.outputs())) * cs
    td = spec.time_domain  # one simulation at a time: measured 180-200 B per time step
    steps = math.ceil(td.duration_s * td.sample_rate_hz) + 1
    if spec.is_vehicle:  # the vehicle run's own estimate (road, states, outputs on access)
        from regensus.mechanics.vehicle import Vehicle
        from regensus.mechanics.vehicle_time import bytes_per_sample

        v = Vehicle(spec.base, td.resolved(True)["model"])
        return 2 * bytes_per_sample(v, road_given=False) * steps + 16 * (8 + d + len(spec.outputs())) * cs
    return 400 * steps + 16 * (8 + d) * cs


def process_memory_bytes(spec: SweepSpec) -> int:
    """Bytes a process computing chunks of ``spec`` holds at most: a chunk, and a Latin hypercube's whole
    sample (peak of scipy's generator: 24 B per value)."""
    sample = 24 * spec.n_designs * len(spec.names) if spec.design.method == "lhs" else 0
    return chunk_memory_bytes(spec) + sample


def dataset_bytes(spec: SweepSpec, chunks: int | None = None) -> int:
    """Disk space of ``chunks`` chunks (default all) of ``spec``: 8 B per value, uncompressed, plus the
    Parquet footer."""
    n = spec.n_chunks if chunks is None else chunks
    per_row = 8 * len(spec.columns)
    rows = spec.effective_chunk_size * spec.rows_per_design
    return min(n, spec.n_chunks) * (per_row * rows + 4096 + 256 * len(spec.columns))


def chunk_designs(spec: SweepSpec, index: int) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Global design indices and parameter values of chunk ``index`` (pure in (spec, index))."""
    cs = spec.effective_chunk_size
    start, stop = index * cs, min((index + 1) * cs, spec.n_designs)
    idx = np.arange(start, stop, dtype=np.int64)
    names = spec.names
    if spec.design.method == "grid":
        lv = [spec.levels(k) for k in names]
        sub = np.unravel_index(idx, tuple(a.size for a in lv))
        return idx, {k: lv[j][sub[j]] for j, k in enumerate(names)}
    u = unit_rows(spec.design.method, spec.n_designs, len(names), spec.design.seed, start, stop)
    cols = {}
    for j, k in enumerate(names):
        r = spec.design.parameters[k]
        assert r.min is not None and r.max is not None  # a sampled design has ranges (checked by DesignSpec)
        if r.scale == "log":
            cols[k] = np.exp(np.log(r.min) + u[:, j] * (np.log(r.max) - np.log(r.min)))
        else:
            cols[k] = r.min + u[:, j] * (r.max - r.min)
    return idx, cols


def chunk_columns(spec: SweepSpec, index: int) -> dict[str, np.ndarray]:
    """The columns of chunk ``index`` (name -> 1-D array, in table order), a pure function of (spec, index)."""
    from regensus.analysis.harmonic import harmonic_response, harmonic_summary

    idx, cols = chunk_designs(spec, index)
    n = idx.size
    table = {"design": idx, **cols}
    if spec.analysis == "harmonic":
        hs = spec.harmonic
        f = hs.frequencies()
        block = max(1, BLOCK_POINTS // f.size)
        full = hs.store == "full"
        if not full:  # mean and max over the frequencies, reduced inside the compiled kernel
            m = design_mapping(spec.base, cols, validate=False)
            summ = harmonic_summary(m, f, hs.amplitude_m, hs.outputs)
            for o in hs.outputs:
                table[f"{o}_mean"], table[f"{o}_max"] = summ[o]
            return table
        res = {o: np.empty((n, f.size)) for o in hs.outputs}
        for s in range(0, n, block):
            sl = slice(s, min(s + block, n))
            m = design_mapping(spec.base, {k: v[sl, None] for k, v in cols.items()}, validate=False)
            h = harmonic_response(m, f, hs.amplitude_m)
            for o in hs.outputs:
                res[o][sl] = np.broadcast_to(getattr(h, o), (sl.stop - sl.start, f.size))
        rep = {k: np.repeat(v, f.size) for k, v in table.items()}
        return {**rep, "frequency_hz": np.tile(f, n), **{o: res[o].ravel() for o in hs.outputs}}
    elif spec.analysis == "random_road" and spec.is_vehicle:
        from regensus.analysis.vehicle_spectral import vehicle_spectral_statistics

        vs = spec.random_road.resolved(True)
        vr = vehicle_spectral_statistics(
            cols,
            spec.base,
            vs["road_class"],
            vs["speed_m_s"],
            vs["tracks"],
            vs["model"],
            n_points=vs["n_points"],
            seat_position_m=tuple(vs["seat_position_m"]),
            validate=False,
        )
        table.update({o: vr[o] for o in vs["outputs"]})
    elif spec.analysis == "random_road":
        rs = spec.random_road
        rr = random_road_metrics(
            design_mapping(spec.base, cols, validate=False),
            rs.road_class,
            rs.speed_m_s,
            n_points=rs.resolved(False)["n_points"],
        )
        table.update({o: rr[o] for o in rs.outputs})
    elif spec.analysis == "harvester":
        from regensus.design.sweep.harvester import harvester_columns

        table.update(harvester_columns(spec, cols, idx))
    elif spec.is_vehicle:
        table.update(vehicle_time_domain_columns(spec, cols, n))
    else:
        table.update(time_domain_columns(spec, cols, n))
    return table


def time_domain_columns(spec: SweepSpec, cols: dict[str, np.ndarray], n: int) -> dict[str, np.ndarray]:
    """One quarter-car run per design (theory §10.2) through :func:`regensus.simulation.simulate`, which infers
    the engine (the exact linear car, or the compiled integrator for a nonlinear damper), as the columns of
    :data:`~regensus.design.sweep.spec.TIME_DOMAIN_OUTPUTS` (and
    :data:`~regensus.design.sweep.spec.NONLINEAR_TIME_DOMAIN_OUTPUTS` when the sweep's damper is nonlinear)."""
    from regensus.mechanics.nonlinear import NonlinearSimulationResult
    from regensus.mechanics.quarter_car import QuarterCar
    from regensus.roads import parse_road
    from regensus.simulation import simulate

    td = spec.time_domain
    road = parse_road(td.road)
    extra = NONLINEAR_TIME_DOMAIN_OUTPUTS if spec.has_nonlinear_outputs else ()
    out = {o: np.empty(n) for o in (*TIME_DOMAIN_OUTPUTS, *extra)}
    for i in range(n):  # one simulation per design (kept small: see time_domain settings)
        car = QuarterCar(spec.base.with_overrides({k: float(v[i]) for k, v in cols.items()}))
        r = simulate(car, road, td.duration_s, td.sample_rate_hz, tire_damping_frequency=td.tire_damping_frequency_hz)
        r = r.result
        out["body_acceleration_rms"][i] = r.rms("body_acceleration")
        out["tire_deflection_rms"][i] = r.rms("tire_deflection")
        out["suspension_stroke_rms"][i] = r.rms("suspension_stroke")
        out["tire_load_rms"][i] = r.rms("tire_load")
        out["power_motor_mean_w"][i] = r.mean_power_motor_w
        out["energy_relative_residual"][i] = r.energy.relative_residual
        if extra:  # a linear design of a nonlinear sweep has neither friction nor stops: exactly 0
            nl = r if isinstance(r, NonlinearSimulationResult) else None
            out["power_friction_mean_w"][i] = nl.mean_power_friction_w if nl is not None else 0.0
            out["stop_contacts"][i] = nl.stop_contacts if nl is not None else 0.0
    return out


def vehicle_time_domain_columns(spec: SweepSpec, cols: dict[str, np.ndarray], n: int) -> dict[str, np.ndarray]:
    """One vehicle run per design (theory §9.3) through :func:`regensus.simulation.simulate`: the summary's totals
    and per-corner values, as the columns of :func:`~regensus.design.sweep.spec.vehicle_time_domain_outputs`."""
    from regensus.mechanics.vehicle import Vehicle
    from regensus.roads.parse import parse_vehicle_road
    from regensus.simulation import simulate

    td = spec.time_domain.resolved(True)
    # one description of both tracks, the rear axle delayed by the wheelbase (theory §9.2); an OpenCRG surface
    # is sampled at each design's front track width
    roads: dict[float, Road] = {}
    names = spec.outputs()
    out = {o: np.empty(n) for o in names}
    for i in range(n):
        v = Vehicle(spec.base.with_overrides({k: float(c[i]) for k, c in cols.items()}), td["model"])
        w_f = float(v.params.w_f)
        if w_f not in roads:
            roads[w_f] = parse_vehicle_road(td["road"], spec.time_domain.tracks, w_f)
        s = simulate(v, roads[w_f], td["duration_s"], td["sample_rate_hz"]).result.summary()
        for o in names:
            base, _, corner = o.rpartition("_")
            out[o][i] = s["corners"][corner][base] if corner in s["corners"] else s[o]
    return out
