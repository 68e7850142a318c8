"""The vehicle study: a half or full car with regenerative dampers against a baseline car (theory §9).

:func:`run_vehicle_study` computes, for both cars, the named modes, the frequency responses, the
exact spectral statistics on two-track ISO 8608 roads over classes and speeds (per corner and in
total), a time-domain check with the energy ledger per corner, and optionally the energy over a
route. :func:`regensus.reporting.vehicle_report.write_vehicle_report` turns the result into a report.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from regensus.analysis.vehicle import (
    VehicleFrequencyResponse,
    VehicleModes,
    VehicleRandomRoadStatistics,
    check_half_car_seat,
    vehicle_frequency_response,
    vehicle_modes,
    vehicle_random_road_statistics,
)
from regensus.checks import check_gaussian_response, require_finite, require_fraction, warnings_about
from regensus.errors import ParameterError, PlausibilityWarning, SettingsError
from regensus.mechanics.vehicle import Vehicle
from regensus.mechanics.vehicle_time import VehicleSimulationResult, static_corner_loads
from regensus.progress import progress_bar
from regensus.roads import ISO_CLASSES
from regensus.roads.two_track import TwoTrackISORoad, check_tracks
from regensus.studies.route import (
    CHAIN_ISO_MAX_RUN_S,
    CHAIN_ISO_RUN_S,
    Route,
    RouteResult,
    chain_iso_run,
    read_route,
    run_route,
)

#: frequencies of the frequency responses [Hz]
FREQUENCY_HZ = np.geomspace(0.2, 50.0, 400)
#: columns of :meth:`VehicleStudyResult.to_dataframe` (``summary.csv``)
LONG_COLUMNS = ("design", "quantity", "condition", "value", "unit")
#: summary-key prefix → (quantity of the long summary, unit, kind); kind: "modal", "road" (rest of the key:
#: CLASS_at_SPEED_m_s), "simulation", "route"
QUANTITIES: tuple[tuple[str, str, str, str], ...] = (
    ("mode_", "natural_frequency", "Hz", "modal"),
    ("wk_rms_m_s2", "body_acceleration_wk_rms", "m/s²", "road"),
    ("heave_rms_m_s2", "heave_acceleration_rms", "m/s²", "road"),
    ("tire_load_ratio_max", "tire_load_rms_ratio_max", "1", "road"),
    ("stroke_rms_m", "suspension_stroke_rms_max", "m", "road"),
    ("power_motor_w", "power_motor", "W", "road"),
    ("power_damper_w", "power_damper", "W", "road"),
    ("power_suspension_w", "power_suspension", "W", "road"),
    ("harvest_wh_per_100km", "harvest_wh_per_100km", "Wh/100km", "road"),
    ("harvest_fraction", "harvest_fraction", "1", "road"),
    ("power_in_w", "power_in", "W", "road"),
    ("power_stored_w", "power_stored", "W", "road"),
    ("efficiency_system", "efficiency_system", "1", "road"),
    ("stored_wh_per_100km", "stored_wh_per_100km", "Wh/100km", "road"),
    ("sim_power_motor_w", "power_motor", "W", "simulation"),
    ("sim_power_suspension_w", "power_suspension", "W", "simulation"),
    ("sim_spectral_power_suspension_w", "spectral_power_suspension", "W", "simulation"),
    ("sim_power_relative_difference", "power_relative_difference", "1", "simulation"),
    ("sim_energy_relative_residual", "energy_relative_residual", "1", "simulation"),
    ("route_distance_km", "distance", "km", "route"),
    ("route_energy_wh", "energy", "Wh", "route"),
    ("route_wh_per_100km", "wh_per_100km", "Wh/100km", "route"),
    ("route_mean_power_w", "mean_power", "W", "route"),
)
J_PER_WH = 3600.0


def condition_tag(road_class: str, speed_m_s: float) -> str:
    """The summary-key suffix of a class and speed: ``C_at_20_m_s``."""
    return f"{road_class}_at_{speed_m_s:g}_m_s"


def wh_per_100km(power_w: float, speed_m_s: float) -> float:
    """Energy per distance of a mean power at a speed: ``P · (100 km / u) / 3600`` [Wh/100 km]."""
    return power_w * 1e5 / speed_m_s / J_PER_WH


@dataclass(frozen=True)
class VehicleDesignResult:
    """One car's results in a :class:`VehicleStudyResult`."""

    label: str
    preset: str  #: the preset's name ("" for a Vehicle given directly)
    vehicle: Vehicle
    modes: VehicleModes
    frequency_response: VehicleFrequencyResponse
    random_road: tuple[VehicleRandomRoadStatistics, ...]  #: classes × speeds, class-major
    static_loads_n: dict[str, float]  #: static tire load per corner [N]
    simulation: VehicleSimulationResult  #: the time-domain check
    check_statistics: VehicleRandomRoadStatistics  #: the spectral statistics of the time-domain check's road
    route: RouteResult | None = None
    #: the averaged chain at every corner per condition (classes × speeds, class-major), for a car with a
    #: harvesting chain (:attr:`Vehicle.electrical`); None without
    chain: tuple[Any, ...] | None = None

    @property
    def passive(self) -> bool:
        """Whether the car has no EM damping at any corner (it harvests nothing)."""
        return bool(np.all(self.vehicle.corner_rates()["c_e"] == 0))

    def tire_load_ratio(self, s: VehicleRandomRoadStatistics) -> dict[str, float]:
        """RMS dynamic tire load over the static load per corner [-]."""
        return {c: s.corners[c]["tire_load_rms"] / self.static_loads_n[c] for c in s.corners}


@dataclass(frozen=True)
class VehicleStudyResult:
    """A vehicle study (:func:`run_vehicle_study`): ``designs[0]`` the car studied, ``designs[1]`` the baseline."""

    designs: tuple[VehicleDesignResult, ...]
    classes: tuple[str, ...]
    speeds_m_s: tuple[float, ...]
    tracks: str
    check_class: str
    check_speed_m_s: float
    duration_s: float
    sample_rate_hz: float
    seed: int
    seat_position_m: tuple[float, float]
    route_title: str = ""
    elapsed_s: float = 0.0
    warnings: tuple[str, ...] = ()  #: plausibility warnings raised by the analyses, each once

    @property
    def design(self) -> VehicleDesignResult:
        return self.designs[0]

    @property
    def baseline(self) -> VehicleDesignResult:
        return self.designs[-1]

    @property
    def conditions(self) -> list[tuple[str, float]]:
        """(class, speed [m/s]) of the random-road grid, class-major."""
        return [(c, u) for c in self.classes for u in self.speeds_m_s]

    def check_road(self) -> str:
        """The time-domain check's road in words."""
        return (
            f"ISO 8608 class {self.check_class} at {self.check_speed_m_s * 3.6:.4g} km/h, {self.tracks} tracks, "
            f"{self.duration_s:g} s at {self.sample_rate_hz:g} Hz (seed {self.seed})"
        )

    def summary(self) -> list[dict[str, Any]]:
        """One mapping per design: ``design``, ``preset``, then its numbers under machine keys [SI].

        Keys: ``mode_<name>_hz``, ``mode_<name>_damping_ratio``; per condition tag ``CLASS_at_SPEED_m_s``:
        ``wk_rms_m_s2`` (ISO 2631-1 Wk RMS at the seat), ``heave_rms_m_s2`` (centre of gravity),
        ``tire_load_ratio_max`` (RMS dynamic over static tire load, worst corner), ``stroke_rms_m`` (worst
        corner), ``power_motor_w`` (harvested, c_e), ``power_damper_w`` (dissipated, c_s),
        ``power_suspension_w`` (both), ``harvest_wh_per_100km``, ``harvest_fraction`` (harvested over all
        absorbed, tires included); for a car with a harvesting chain, at its batteries (the averaged chain at every
        corner under each corner's constant c_e, theory §3.6): ``power_in_w`` (the generators' P_M),
        ``power_stored_w`` (into the stores), ``efficiency_system`` (stores' terminals over the screws' shaft power),
        ``stored_wh_per_100km``; the time-domain check ``sim_*``; the route ``route_*`` when given.
        """
        rows = []
        for d in self.designs:
            r: dict[str, Any] = {"design": d.label, "preset": d.preset}
            for name, f, z in zip(d.modes.mode_names, d.modes.natural_frequencies_hz, d.modes.damping_ratios):
                r[f"mode_{name}_hz"] = float(f)
                r[f"mode_{name}_damping_ratio"] = float(z)
            for s in d.random_road:
                t = condition_tag(s.road_class, s.speed_m_s)
                absorbed = s.power_absorbed_w
                r[f"wk_rms_m_s2_{t}"] = s.body_acceleration_wk_rms
                r[f"heave_rms_m_s2_{t}"] = s.rms["heave_acceleration"]
                r[f"tire_load_ratio_max_{t}"] = max(d.tire_load_ratio(s).values())
                r[f"stroke_rms_m_{t}"] = s.worst("suspension_stroke_rms")
                r[f"power_motor_w_{t}"] = s.power_motor_w
                r[f"power_damper_w_{t}"] = s.total("power_damper_w")
                r[f"power_suspension_w_{t}"] = s.power_motor_w + s.total("power_damper_w")
                r[f"harvest_wh_per_100km_{t}"] = wh_per_100km(s.power_motor_w, s.speed_m_s)
                r[f"harvest_fraction_{t}"] = s.power_motor_w / absorbed if absorbed > 0 else 0.0
            for (c, u), ch in zip(self.conditions, d.chain or ()):  # at the batteries (theory §3.6)
                t = condition_tag(c, u)
                r[f"power_in_w_{t}"] = ch.power_in_w
                r[f"power_stored_w_{t}"] = ch.power_stored_w
                r[f"efficiency_system_{t}"] = ch.efficiency_system
                r[f"stored_wh_per_100km_{t}"] = wh_per_100km(ch.power_stored_w, u)
            sim = d.simulation.summary()
            spec = d.check_statistics.power_motor_w + d.check_statistics.total("power_damper_w")
            p_sim = sim["power_motor_mean_w"] + sim["power_damper_mean_w"]
            r["sim_power_motor_w"] = sim["power_motor_mean_w"]
            r["sim_power_suspension_w"] = p_sim
            r["sim_spectral_power_suspension_w"] = spec
            r["sim_power_relative_difference"] = (p_sim - spec) / spec if spec > 0 else 0.0
            r["sim_energy_relative_residual"] = sim["energy_relative_residual"]
            if d.route is not None:
                rd = d.route.to_dict()
                r["route_distance_km"] = rd["distance_km"]
                r["route_energy_wh"] = rd["energy_wh"]
                r["route_wh_per_100km"] = rd["wh_per_100km"]
                r["route_mean_power_w"] = rd["mean_power_w"]
            rows.append(r)
        return rows

    def to_dataframe(self):
        """The summary in long (tidy) form, as ``summary.csv``: columns ``design, quantity, condition, value,
        unit`` (SI; ``"1"`` when dimensionless), the values of :meth:`summary` bit for bit. ``condition`` is
        ``modal analysis``, ``ISO C 72 km/h isotropic``, ``simulated ISO C 72 km/h isotropic 60 s`` or
        ``route <title>``; a mode's quantity is ``natural_frequency <name>`` or ``damping_ratio <name>``."""
        import pandas as pd

        rows = []
        for r in self.summary():
            for key, value in r.items():
                if key in ("design", "preset"):
                    continue
                quantity, condition, unit = self.describe_key(key)
                rows.append((r["design"], quantity, condition, float(value), unit))
        return pd.DataFrame(rows, columns=list(LONG_COLUMNS))

    def describe_key(self, key: str) -> tuple[str, str, str]:
        """(quantity, condition, unit) of a summary key (see :meth:`to_dataframe`)."""
        if key.startswith("mode_"):
            if key.endswith("_damping_ratio"):
                return f"damping_ratio {key[5:-14]}", "modal analysis", "1"
            return f"natural_frequency {key[5:-3]}", "modal analysis", "Hz"
        sim = f"simulated ISO {self.check_class} {self.check_speed_m_s * 3.6:.4g} km/h {self.tracks} {self.duration_s:g} s"
        for prefix, quantity, unit, kind in sorted(QUANTITIES, key=lambda q: -len(q[0])):
            if kind == "modal" or not (key == prefix or key.startswith(prefix + "_")):
                continue
            if kind == "simulation":
                return quantity, sim, unit
            if kind == "route":
                return quantity, f"route {self.route_title}", unit
            cls, _, rest = key[len(prefix) + 1 :].partition("_at_")
            u = float(rest.removesuffix("_m_s"))
            return quantity, f"ISO {cls} {u * 3.6:.4g} km/h {self.tracks}", unit
        return key, "", "1"  # pragma: no cover - every key of summary() is listed


def _vehicle(v, model: str, what: str) -> tuple[Vehicle, str]:
    if isinstance(v, Vehicle):
        return v, ""
    if isinstance(v, str):
        return Vehicle.from_preset(v, model), v  # type: ignore[arg-type]
    raise ParameterError(f"{what} must be a vehicle preset name or a Vehicle, got {type(v).__name__}")


def _check_speeds(speeds) -> tuple[float, ...]:
    try:
        out = tuple(float(u) for u in speeds)
    except (TypeError, ValueError):
        raise SettingsError(f"speeds_m_s must be a list of speeds [m/s], got {speeds!r}") from None
    if not out or not all(math.isfinite(u) and u > 0 for u in out):
        raise SettingsError(f"speeds_m_s must be one or more speeds > 0 [m/s], got {speeds!r}")
    return out


def _check_classes(classes) -> tuple[str, ...]:
    if isinstance(classes, str):
        classes = tuple(classes)
    out = tuple(str(c).upper() for c in classes)
    if not out or any(c not in ISO_CLASSES for c in out):
        raise SettingsError(f"classes must be ISO 8608 classes among {', '.join(ISO_CLASSES)}, got {classes!r}")
    return out


def _self_check(d: VehicleDesignResult, s: VehicleRandomRoadStatistics) -> None:
    road = f"ISO 8608 class {s.road_class} at {s.speed_m_s * 3.6:.4g} km/h"
    what = f"{d.label} on {road}"  # a warning names the car through warnings_about: "label: ISO 8608 class …"
    require_finite(
        {"powers": [c["power_absorbed_w"] for c in s.corners.values()], "comfort": s.body_acceleration_wk_rms}, what
    )
    if s.power_absorbed_w > 0:
        require_fraction("harvest fraction (harvested / absorbed)", s.power_motor_w / s.power_absorbed_w, what)
    # one warning per car and road: the worst corner (3σ, the probable peak of a Gaussian response)
    check_gaussian_response(
        road,
        {c: s.corners[c]["tire_load_rms"] for c in s.corners},
        d.static_loads_n,
        {c: s.corners[c]["suspension_stroke_rms"] for c in s.corners},
    )


def _require_chain_window(ch, road_class: str, speed_m_s: float) -> None:
    """:class:`SettingsError` when a condition's chain run would need longer than
    :data:`~regensus.studies.route.CHAIN_ISO_MAX_RUN_S` for its steady-state window (a very low speed: the
    generators achieve little damping and the car's transient is slow): the condition is out of the study's reach,
    not a result that failed."""
    late = [r.steady for r in ch.corners.values() if r.steady is not None and not r.steady.ok]
    need = max((st.min_duration_s for st in late), default=0.0)
    if late and not any(st.fix for st in late) and need > CHAIN_ISO_MAX_RUN_S:
        raise SettingsError(
            f"the harvesting chain at every corner on ISO 8608 class {road_class} at {speed_m_s * 3.6:.4g} km/h needs "
            f"a run of at least {need:.3g} s for its steady-state window, beyond the study's {CHAIN_ISO_MAX_RUN_S:g} s: "
            "drop that class or speed from --classes/--speeds (or study the car without its chain)"
        )


def study_steps(n_conditions: int, route: bool, chains: int = 0) -> int:
    """Progress steps of :func:`run_vehicle_study`: per design, the modes and frequency responses, each
    condition, the time-domain check and the route; and each condition's chain run for each of the ``chains``
    designs with a harvesting chain."""
    return 2 * (1 + n_conditions + 1 + int(route)) + chains * n_conditions


def run_vehicle_study(
    vehicle: str | Vehicle = "generic_sedan_emd",
    baseline: str | Vehicle = "generic_sedan",
    classes=("A", "B", "C", "D"),
    speeds_m_s=(10.0, 20.0, 30.0),
    tracks: str = "isotropic",
    route: str | Path | Route | None = None,
    duration_s: float = 60.0,
    check_class: str = "C",
    check_speed_m_s: float = 20.0,
    sample_rate_hz: float = 1000.0,
    seed: int = 0,
    seat_position_m=(0.0, 0.0),
    model: str = "full",
    progress: bool = False,
    presets: tuple[str, str] | None = None,
    chain_duration_s: float = CHAIN_ISO_RUN_S,
) -> VehicleStudyResult:
    """A car with regenerative dampers against a baseline car: modes, responses, harvest, comfort, routes.

    Parameters
    ----------
    vehicle : str or Vehicle, default "generic_sedan_emd"
        The car studied: a vehicle preset name or a :class:`~regensus.mechanics.vehicle.Vehicle`.
    baseline : str or Vehicle, default "generic_sedan"
        The car it is compared with (same model, half or full).
    classes : sequence of str, default ("A", "B", "C", "D")
        ISO 8608 road classes.
    speeds_m_s : sequence of float, default (10, 20, 30)
        Speeds [m/s] (36, 72, 108 km/h).
    tracks : {"isotropic", "identical", "independent"}, default "isotropic"
        Left/right track coherence (theory §9.2) of the spectral tables and the time-domain check.
    route : path or Route, optional
        A route file (:func:`~regensus.studies.route.read_route`) or a Route: its energy for both cars, on the
        route's own tracks (its ``tracks``, isotropic when it names none; ``tracks`` here does not change them).
    duration_s : float, default 60.0
        Length of the time-domain check [s], > 0.
    check_class : str, default "C"
        ISO 8608 class of the time-domain check.
    check_speed_m_s : float, default 20.0
        Speed of the time-domain check [m/s].
    sample_rate_hz : float, default 1000.0
        Sample rate of the time-domain check [Hz].
    seed : int, default 0
        Seed of the time-domain check's road.
    seat_position_m : (float, float), default (0, 0)
        Where the ISO 2631-1 Wk comfort is taken: ahead of and left of the centre of gravity [m].
    model : {"full", "half"}, default "full"
        The model of the cars named by preset.
    presets : (str, str), optional
        The preset names of ``vehicle`` and ``baseline`` when they are given as Vehicles built from presets
        (the summary's ``preset``; "" otherwise).
    progress : bool, default False
        Show a progress bar of counted steps (:func:`study_steps`) on stderr.
    chain_duration_s : float, default :data:`~regensus.studies.route.CHAIN_ISO_RUN_S` (10 s)
        A car with a harvesting chain: the length of each condition's chain run on a two-track ISO road (seed
        ``seed``, ``tracks``), run longer while a corner's steady-state window asks for it
        (:func:`~regensus.studies.route.chain_iso_run`); generic_sedan_chain passes from 4 s.

    Returns
    -------
    VehicleStudyResult

    Raises
    ------
    ParameterError
        For a car that is neither a preset name nor a Vehicle, or an unknown preset.
    SettingsError
        For bad classes, speeds, tracks, durations, two cars of different models or with the same label.
    ResultCheckError
        When a result fails its own check: a non-finite value, a harvest fraction outside [0, 1], a
        time-domain energy ledger that does not balance, a chain run whose ledger fails or whose window is not in
        steady state.

    Warns
    -----
    PlausibilityWarning
        A 3σ stroke beyond a typical travel, a 3σ dynamic tire load above the static load (each once, also
        listed in :attr:`VehicleStudyResult.warnings`).
    """
    started = time.perf_counter()
    car, car_preset = _vehicle(vehicle, model, "vehicle")
    base, base_preset = _vehicle(baseline, model, "baseline")
    if presets is not None:  # Vehicles built from presets (and --set): the summary names their presets
        car_preset, base_preset = (str(p) for p in presets)
    _check_pair(car, base)
    classes = _check_classes(classes)
    speeds = _check_speeds(speeds_m_s)
    tracks = check_tracks(tracks)
    # before the spectral analyses, which take seconds: the time-domain check's duration refused now
    _check_seconds(duration_s, "the time-domain check's duration")
    check_class = _check_classes([check_class])[0]
    u_check = _check_speeds([check_speed_m_s])[0]
    seat = _check_seat(seat_position_m, car.model)
    route = _check_route(route)
    _check_seconds(chain_duration_s, "the chain run's duration")
    plan = _Plan(
        [(c, u) for c in classes for u in speeds],
        tracks,
        seat,
        check_class,
        u_check,
        TwoTrackISORoad(check_class, u_check, tracks, None, int(seed)),
        duration_s,
        sample_rate_hz,
        seed,
        route,
        chain_duration_s,
    )
    chains = sum(v.electrical is not None for v in (car, base))
    with (
        progress_bar(
            study_steps(len(plan.conditions), route is not None, chains), "vehicle study", enabled=progress
        ) as advance,
        warnings.catch_warnings(record=True) as caught,
    ):
        warnings.simplefilter("always", PlausibilityWarning)
        designs = [_design_result(v, preset, plan, advance) for v, preset in ((car, car_preset), (base, base_preset))]
    raised: list[str] = []
    for w in caught:
        text = str(w.message)
        if issubclass(w.category, PlausibilityWarning) and text not in raised:
            raised.append(text)
    result = VehicleStudyResult(
        tuple(designs),
        classes,
        speeds,
        tracks,
        check_class,
        u_check,
        float(duration_s),
        float(sample_rate_hz),
        int(seed),
        (seat[0], seat[1]),
        route.title if route is not None else "",
        time.perf_counter() - started,
        tuple(raised),
    )
    for r in result.summary():
        values = {k: v for k, v in r.items() if k not in ("design", "preset")}
        require_finite(values, f"the vehicle study's numbers of {r['design']}")
    for text in raised:  # shown by the caller (the CLI prints them and lists them in its JSON)
        warnings.warn(text, PlausibilityWarning, stacklevel=2)
    return result


@dataclass(frozen=True)
class _Plan:
    """The checked settings of one vehicle study that both cars' analyses read (see :func:`run_vehicle_study`)."""

    conditions: list[tuple[str, float]]  # (ISO class, speed [m/s]) of the spectral tables and the chain runs
    tracks: str
    seat: tuple[float, float]
    check_class: str
    u_check: float
    road: TwoTrackISORoad  # the time-domain check's road
    duration_s: float
    sample_rate_hz: float
    seed: int
    route: Route | None
    chain_duration_s: float


def _check_pair(car: Vehicle, base: Vehicle) -> None:
    """The car and its baseline: the same model (half or full), distinct labels."""
    if car.model != base.model:
        raise SettingsError(f"the vehicle is a {car.model} car and the baseline a {base.model} car: use the same model")
    if (car.label or "vehicle") == (base.label or "vehicle"):
        raise SettingsError(
            f"the vehicle and the baseline have the same label '{car.label}': give them distinct labels"
        )


def _check_seconds(value, what: str) -> None:
    """A duration [s]: a finite number > 0 (not a bool); ``what`` names it in the message."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not 0 < value < math.inf:
        raise SettingsError(f"{what} must be a number of seconds > 0, got {value!r}")


def _check_seat(seat_position_m, model: str) -> tuple[float, float]:
    """The seat position (x, y) [m] as floats; the half car (no roll) takes y = 0 only."""
    try:
        x_seat, y_seat = (float(x) for x in seat_position_m)
    except (TypeError, ValueError):
        raise SettingsError(f"seat_position_m must be (x, y) [m], got {seat_position_m!r}") from None
    check_half_car_seat(model, y_seat)  # before any analysis: the half car has no roll
    return (x_seat, y_seat)


def _check_route(route) -> Route | None:
    """A route file read into a Route; a Route or None as given."""
    if isinstance(route, str | Path):
        return read_route(route)
    if route is not None and not isinstance(route, Route):
        raise SettingsError(f"route must be a route file or a Route, got {type(route).__name__}")
    return route


def _design_result(v: Vehicle, preset: str, plan: _Plan, advance) -> VehicleDesignResult:
    """One car's analyses: modes, frequency responses, the spectral tables, the time-domain check, the route and,
    with a chain, the chain runs; each warning names the car. ``advance`` counts the progress steps.

    The time-domain check runs through :func:`regensus.simulation.simulate`: a car here is linear (its modes
    refuse a nonlinear damper), so the engine is ``vehicle-linear``
    (:func:`~regensus.mechanics.vehicle_time.simulate_vehicle`), its result the engine's own."""
    from regensus.simulation import simulate

    label = v.label or "vehicle"
    with warnings_about(label):  # each warning names its car (and corner: the checks name it)
        advance(0, f"{label}: modes and frequency responses")
        modes = vehicle_modes(v)
        fr = vehicle_frequency_response(v, FREQUENCY_HZ)
        advance(1)
        stats = []
        for c, u in plan.conditions:
            advance(0, f"{label}: class {c} at {u * 3.6:.4g} km/h")
            stats.append(vehicle_random_road_statistics(v, c, u, plan.tracks, seat_position_m=plan.seat))
            advance(1)
        advance(0, f"{label}: time-domain check ({plan.duration_s:g} s)")
        sim = simulate(v, plan.road, plan.duration_s, plan.sample_rate_hz).result  # engine vehicle-linear
        check = next(
            (s for s in stats if s.road_class == plan.check_class and s.speed_m_s == plan.u_check), None
        ) or vehicle_random_road_statistics(v, plan.check_class, plan.u_check, plan.tracks, seat_position_m=plan.seat)
        advance(1)
        rr = None
        if plan.route is not None:
            advance(0, f"{label}: route")
            rr = run_route(plan.route, v)
            advance(1)
        chain = _chain_runs(v, label, plan, advance) if v.electrical is not None else None
        static = dict(zip(v.corners, (float(x) for x in static_corner_loads(v))))
        d = VehicleDesignResult(label, preset, v, modes, fr, tuple(stats), static, sim, check, rr, chain)
        for s in stats:
            _self_check(d, s)
    return d


def _chain_runs(v: Vehicle, label: str, plan: _Plan, advance) -> tuple[Any, ...]:
    """At the batteries: the chain at every corner on each condition's two-track ISO road, each run checked."""
    runs = []
    for c, u in plan.conditions:
        advance(0, f"{label}: chain at every corner, class {c} at {u * 3.6:.4g} km/h")
        with warnings_about(f"{label}, class {c} at {u * 3.6:.4g} km/h"):  # which condition a corner warns on
            road = TwoTrackISORoad(c, u, plan.tracks, None, int(plan.seed))
            ch = chain_iso_run(v, road, float(plan.chain_duration_s))
            _require_chain_window(ch, c, u)
            ch.summary()  # its own checks: the steady-state window, finite values (ResultCheckError)
        runs.append(ch)
        advance(1)
    return tuple(runs)


__all__ = [
    "FREQUENCY_HZ",
    "LONG_COLUMNS",
    "VehicleDesignResult",
    "VehicleStudyResult",
    "condition_tag",
    "run_vehicle_study",
    "study_steps",
    "wh_per_100km",
]
