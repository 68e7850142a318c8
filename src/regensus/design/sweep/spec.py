"""The sweep file's schema (TOML → :class:`SweepSpec`): design, analysis settings, chunking, spec hash."""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from regensus.design.variables import NONLINEAR_PARAMETERS, NUMERIC_PARAMETERS, RANDOM_ROAD_METRICS, check_values
from regensus.errors import InputFileError, SettingsError
from regensus.parameters.suspension import parameter_names
from regensus.parameters.validation import Real

#: format of the dataset folder (2: chunk records with SHA-256 in the manifest, the client renames chunks
#: after recording them, a lock file); part of the spec hash, so a folder of another format is refused
FORMAT = "regensus-sweep/2"
#: most designs one sweep may hold (refused up front beyond): the manifest, the disk and the run time of a
#: larger sweep are beyond what a single dataset folder should carry; split it into several sweeps
MAX_DESIGNS = 1_000_000_000
#: most chunks (files) one sweep may hold: a chunk record is ~120 bytes of manifest, rewritten as chunks finish
MAX_CHUNKS = 100_000
#: most values a ``values = [...]`` list may hold (it is stored in the manifest)
MAX_VALUES = 1_000_000
#: revision of the per-point arithmetic behind the results; part of the spec hash, so a folder started by a
#: regensus whose numbers differ in the last bits is refused rather than finished with mixed chunks
#: (2: harmonic solve through conj(det)/|det|² instead of a complex division; 3: the averaged chain drains the
#: inductor current through the freewheeling diode at zero duty instead of dropping it)
RESULTS_REVISION = 3
HARMONIC_OUTPUTS = (
    "efficiency",
    "body_acceleration_rms",
    "tire_load_rms",
    "power_motor_w",
    "power_damper_w",
    "power_tire_w",
    "power_load_w",
    "power_absorbed_w",
    "body_amplitude_m",
    "wheel_amplitude_m",
    "stroke_amplitude_m",
    "tire_deflection_amplitude_m",
    "body_acceleration_peak",
    "tire_load_peak",
)
TIME_DOMAIN_OUTPUTS = (
    "body_acceleration_rms",
    "tire_deflection_rms",
    "suspension_stroke_rms",
    "tire_load_rms",
    "power_motor_mean_w",
    "energy_relative_residual",
)
#: the columns a quarter-car time-domain sweep adds when its damper is nonlinear (nonlinear elements in ``set``
#: or as design variables, theory §10.2): the mean power of the mechanism friction from the run's energy ledger
#: [W] (``dissipated_friction_j`` over the duration) and the stop contact changes the integrator located [-]
#: (entries and exits; 0 without ``stroke_max``); 0 for a design whose damper is linear
NONLINEAR_TIME_DOMAIN_OUTPUTS = ("power_friction_mean_w", "stop_contacts")
#: design-frequency points per chunk of a harmonic sweep, store = "summary": about 0.1 s of kernel per
#: chunk, so Dask's per-task cost (≈ 10 ms of CPU on the 2-vCPU VM, scheduler and worker together) stays
#: small; 1 M designs × 50 frequencies is 10 chunks (2.5 M points per chunk measured 1.56-1.60x on
#: 2 workers, 5 M 1.67-1.89x, in alternating runs of bench/bench_design.py)
HARMONIC_POINTS_PER_CHUNK = 5_000_000
#: the same for store = "full", whose chunk table holds a row per point (≈ 64 MB per 1 M points)
HARMONIC_FULL_POINTS_PER_CHUNK = 1_000_000
#: at most this many designs per harmonic chunk (few frequencies would otherwise make huge chunks)
HARMONIC_MAX_DESIGNS_PER_CHUNK = 200_000
#: designs per chunk of a vehicle random-road sweep: about 0.4 s of kernel at 10 000 designs/s
VEHICLE_CHUNK = 4096
#: designs per chunk of a harvester sweep: 8 averaged 60 s runs are about 0.3 s (li2019_rig, 37 ms each on the
#: 2-vCPU VM), long beside Dask's per-task cost, and 200 designs make 25 chunks, which balance on 2 workers
HARVESTER_CHUNK = 8


def hashed_parameters(values: dict) -> dict:
    """The resolved parameters a sweep's hash covers: the nonlinear damper's fields (theory §10.1) left out
    while they are at their defaults, per axle for a vehicle, so that a dataset written before they existed
    still resumes."""
    from regensus.parameters.suspension import LINEAR_DEFAULTS, SHAPE_DEFAULTS

    defaults = {**LINEAR_DEFAULTS, **SHAPE_DEFAULTS}
    defaults.update({f"{k}_{axle}": v for k, v in list(defaults.items()) for axle in ("f", "r")})
    return {k: v for k, v in values.items() if not (k in defaults and v == defaults[k])}


class StrictModel(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class ParameterRange(StrictModel):
    """Values of one parameter: ``values = [...]``, or ``min``/``max`` (+ ``n`` levels for a grid)."""

    min: Real | None = None
    max: Real | None = None
    n: int | None = Field(None, ge=1, le=10_000_000)  #: grid levels (grid designs only)
    values: list[Real] | None = Field(None, max_length=MAX_VALUES)
    scale: Literal["linear", "log"] = "linear"

    @model_validator(mode="after")
    def _check(self):
        if self.values is not None:
            if self.min is not None or self.max is not None or self.n is not None:
                raise ValueError("give either values = [...] or min/max(/n), not both")
            if not self.values:
                raise ValueError("values must not be empty")
        else:
            if self.min is None or self.max is None:
                raise ValueError("give min and max (SI units), or values = [...]")
            if not self.min <= self.max:
                raise ValueError(f"min must be <= max, got {self.min} > {self.max}")
            if self.scale == "log" and self.min <= 0:
                raise ValueError("a log scale needs min > 0")
        return self


class DesignSpec(StrictModel):
    """How designs are chosen: a full ``grid``, or ``n_samples`` points of a seeded ``lhs`` / ``sobol`` design."""

    method: Literal["grid", "lhs", "sobol"] = "grid"
    n_samples: int | None = Field(None, ge=1, le=100_000_000)
    seed: int = Field(1, ge=0, le=2**32 - 1)
    parameters: dict[str, ParameterRange] = Field(min_length=1)

    @model_validator(mode="after")
    def _check(self):
        if self.method == "grid":
            if self.n_samples is not None:
                raise ValueError("n_samples is for lhs/sobol designs; a grid uses n (or values) per parameter")
            for k, r in self.parameters.items():
                if r.values is None and r.n is None:
                    raise ValueError(f"grid parameter {k} needs n (number of levels) or values")
        else:
            if self.n_samples is None:
                raise ValueError(f"a {self.method} design needs n_samples")
            for k, r in self.parameters.items():
                if r.values is not None or r.n is not None:
                    raise ValueError(f"{self.method} parameter {k} takes min/max (and scale) only")
        n = self.count()
        if n > MAX_DESIGNS:
            raise ValueError(
                f"the design has {n:.3g} designs, more than the {MAX_DESIGNS:.0e} one sweep may hold: "
                "use fewer levels or samples, or split it into several sweeps"
            )
        return self

    def count(self) -> int:
        """Number of designs (exact, a Python integer: a grid's is the product of its levels)."""
        if self.method != "grid":
            assert self.n_samples is not None  # checked by _check
            return int(self.n_samples)
        sizes = [len(r.values) if r.values is not None else int(r.n or 0) for r in self.parameters.values()]
        return math.prod(sizes)


class FrequencyGrid(StrictModel):
    min: Real = Field(0.5, gt=0)
    max: Real = Field(15.0, gt=0)
    n: int = Field(50, ge=1, le=100_000)
    spacing: Literal["log", "linear"] = "log"

    def values(self) -> np.ndarray:
        if self.max < self.min:
            raise SettingsError(f"harmonic.frequencies_hz: max {self.max} < min {self.min}")
        return (np.geomspace if self.spacing == "log" else np.linspace)(self.min, self.max, self.n)


def check_outputs_now(names: list[str], allowed, kind: str) -> list[str]:
    """:class:`SettingsError` for output names not in ``allowed``."""
    try:
        return check_outputs(names, allowed, kind)
    except ValueError as e:
        raise SettingsError(f"random_road.outputs: {e}") from None


def check_outputs(names: list[str], allowed, kind: str) -> list[str]:
    """Reject output names not in ``allowed`` (pydantic validator body)."""
    bad = [o for o in names if o not in allowed]
    if bad:
        raise ValueError(f"unknown {kind} output(s) {bad}; choose from {', '.join(allowed)}")
    return names


class HarmonicSettings(StrictModel):
    """Sine road of ``amplitude_m`` [m] at every frequency [Hz] (theory §4)."""

    frequencies_hz: FrequencyGrid | Annotated[list[Real], Field(max_length=100_000)] = FrequencyGrid()
    amplitude_m: Real = Field(0.01, gt=0)
    outputs: list[str] = Field(
        default_factory=lambda: ["efficiency", "body_acceleration_rms", "tire_load_rms", "power_motor_w"], min_length=1
    )
    #: "summary": per design <output>_mean and <output>_max over the frequencies; "full": a row per design × frequency
    store: Literal["summary", "full"] = "summary"

    @field_validator("outputs")
    @classmethod
    def _outs(cls, v):
        return check_outputs(v, HARMONIC_OUTPUTS, "harmonic")

    def frequencies(self) -> np.ndarray:
        f = (
            self.frequencies_hz.values()
            if isinstance(self.frequencies_hz, FrequencyGrid)
            else np.asarray(self.frequencies_hz, float)
        )
        if f.size == 0 or np.any(f <= 0):
            raise SettingsError("harmonic.frequencies_hz must be non-empty and > 0 Hz")
        return f


#: spectral grid of a quarter-car random-road sweep without ``n_points``
QUARTER_CAR_N_POINTS = 1001
#: the ``[random_road]`` keys that only a vehicle preset takes (and their defaults)
VEHICLE_RANDOM_ROAD_DEFAULTS = {"tracks": "isotropic", "model": "full", "seat_position_m": [0.0, 0.0]}


class RandomRoadSettings(StrictModel):
    """ISO 8608 road class and speed [m/s]; spectral grid of ``n_points`` (theory §2); for a vehicle preset
    also the ``tracks`` coherence, the ``model`` (full or half car) and the ``seat_position_m`` (theory §9.2)."""

    road_class: str = "C"
    speed_m_s: Real = Field(16.667, gt=0)
    #: default 1001 (quarter car) or :data:`~regensus.analysis.vehicle_spectral.DEFAULT_N_POINTS` (vehicle)
    n_points: int | None = Field(None, ge=101, le=100_001)
    outputs: list[str] = Field(
        default_factory=lambda: ["body_acceleration_rms", "tire_load_rms", "power_motor_w", "efficiency"], min_length=1
    )
    tracks: Literal["isotropic", "identical", "independent"] | None = None  #: vehicle presets only
    model: Literal["full", "half"] | None = None  #: vehicle presets only
    seat_position_m: Annotated[list[Real], Field(min_length=2, max_length=2)] | None = None  #: vehicle presets only

    @field_validator("outputs")
    @classmethod
    def _outs(cls, v):
        from regensus.analysis.vehicle_spectral import vehicle_metrics

        return check_outputs(
            v, {**RANDOM_ROAD_METRICS, **vehicle_metrics("full"), **vehicle_metrics("half")}, "random-road"
        )

    def resolved(self, vehicle: bool) -> dict:
        """The settings with the defaults of a quarter-car or a vehicle preset filled in (the vehicle keys only
        for a vehicle: a quarter-car sweep's hash is the one it had before they existed)."""
        from regensus.analysis.vehicle_spectral import DEFAULT_N_POINTS

        d = self.model_dump(mode="json", exclude={"tracks", "model", "seat_position_m"})
        if d["n_points"] is None:
            d["n_points"] = DEFAULT_N_POINTS if vehicle else QUARTER_CAR_N_POINTS
        if vehicle:
            for k, default in VEHICLE_RANDOM_ROAD_DEFAULTS.items():
                v = getattr(self, k)
                d[k] = default if v is None else (list(v) if isinstance(v, list) else v)
        return d


class TimeDomainSettings(StrictModel):
    """A :func:`regensus.mechanics.time_domain` run per design on ``road`` (CLI road syntax); for a vehicle preset
    a :func:`regensus.mechanics.vehicle_time.simulate_vehicle` run, with the ``tracks`` coherence of an ``iso:`` road
    and the ``model`` (full or half car, theory §9.3)."""

    road: str = "iso:C:16.667:1"
    duration_s: Real = Field(5.0, gt=0, le=3600)
    sample_rate_hz: Real = Field(500.0, gt=0)
    tire_damping_frequency_hz: Real | None = Field(None, gt=0)
    tracks: Literal["isotropic", "identical", "independent"] | None = None
    model: Literal["full", "half"] | None = None

    def resolved(self, vehicle: bool) -> dict:
        """The settings that determine the results: the quarter car's as before (so that their hash is
        unchanged), a vehicle's with ``tracks`` and ``model`` filled in."""
        d = self.model_dump(mode="json")
        extra = {k: d.pop(k) for k in VEHICLE_TIME_DOMAIN_DEFAULTS}
        if vehicle:
            d.pop("tire_damping_frequency_hz")
            d.update({k: VEHICLE_TIME_DOMAIN_DEFAULTS[k] if v is None else v for k, v in extra.items()})
        return d


class HarvesterSettings(StrictModel):
    """A :func:`regensus.harvesting.chain.simulate_averaged` run of the preset's harvesting chain per design
    (theory §3, §10): the preset's quarter car on ``road`` (CLI road syntax), or the chain alone on a
    dynamometer ``drive`` (``constant-speed:RAD_S``), for ``duration_s`` under ``control`` (CLI ``--control``
    syntax: a reference, a fixed duty or a semi-active law such as ``skyhook:2500``, whose gains may be design
    variables). Checked against the preset by :func:`regensus.design.sweep.harvester.validate_harvester`."""

    road: str | None = None  #: default ``iso:C:20:1`` unless ``drive`` is given
    drive: str | None = None
    duration_s: Real = Field(60.0, gt=0, le=3600)
    control: str = "constant:1000"
    #: "averaged" only: "switched" is refused with the reason (see harvester.validate_harvester)
    fidelity: str = "averaged"
    step_s: Real | None = Field(None, gt=0)  #: averaged step [s] (default: the chain's choice)
    record_every_s: Real = Field(1e-3, gt=0)  #: spacing of the recorded signals [s]

    def resolved(self) -> dict:
        """The settings that determine the results, the road's default filled in."""
        d = self.model_dump(mode="json")
        if d["road"] is None and d["drive"] is None:
            d["road"] = HARVESTER_DEFAULT_ROAD
        return d


#: the road of a harvester sweep that gives neither ``road`` nor ``drive``
HARVESTER_DEFAULT_ROAD = "iso:C:20:1"


#: the vehicle-only settings of ``[time_domain]`` and their defaults
VEHICLE_TIME_DOMAIN_DEFAULTS = {"tracks": "isotropic", "model": "full"}


def vehicle_time_domain_outputs(model: str) -> list[str]:
    """The columns of a vehicle time-domain sweep: totals, then per corner (``_<corner>`` suffix)."""
    from regensus.mechanics.vehicle import FULL_CORNERS, HALF_CORNERS

    corners = FULL_CORNERS if model == "full" else HALF_CORNERS
    totals = ["body_acceleration_rms", "pitch_acceleration_rms"] + (
        ["roll_acceleration_rms"] if model == "full" else []
    )
    totals += ["power_motor_mean_w", "energy_relative_residual"]
    per = ("power_motor_mean_w", "suspension_stroke_rms", "tire_load_rms")
    return totals + [f"{q}_{c}" for c in corners for q in per]


class SweepSpec(StrictModel):
    """A sweep file maps onto this one to one (unknown keys are rejected)."""

    title: str = "design sweep"
    preset: str = "wang_hybrid"
    set: dict[str, Real | str | None] = Field(default_factory=dict)
    analysis: Literal["harmonic", "random_road", "time_domain", "harvester"] = "harmonic"
    chunk_size: int | None = Field(None, ge=1, le=10_000_000)  #: designs per chunk (default: per analysis)
    design: DesignSpec
    harmonic: HarmonicSettings = HarmonicSettings()
    random_road: RandomRoadSettings = RandomRoadSettings()
    time_domain: TimeDomainSettings = TimeDomainSettings()
    harvester: HarvesterSettings = HarvesterSettings()

    @classmethod
    def from_toml(cls, path: str | Path, preset: str | None = None, overrides: dict | None = None) -> SweepSpec:
        """Read a sweep file; ``preset``/``overrides`` (from the CLI) replace/extend the file's.

        Parameters
        ----------
        path : str or path-like
            The sweep file (TOML).
        preset : str, optional
            Replaces the file's ``preset``.
        overrides : dict, optional
            Parameter overrides (canonical names, SI units) added to the file's ``set``.

        Returns
        -------
        SweepSpec

        Raises
        ------
        InputFileError
            For an unreadable or invalid file, or arguments of the wrong type.
        """
        from regensus.files import read_toml

        if not isinstance(path, (str, os.PathLike)):
            raise InputFileError(f"sweep file must be a path (str or pathlib.Path), got {type(path).__name__}")
        if preset is not None and not isinstance(preset, str):
            raise InputFileError(f"preset must be a preset name (str), got {type(preset).__name__}")
        if overrides is not None and not isinstance(overrides, dict):
            raise InputFileError(f"overrides must be a dict of NAME: value, got {type(overrides).__name__}")
        p = Path(path)
        if p.is_dir():
            raise InputFileError(f"sweep file '{p}' is a folder: give the sweep's TOML file")
        data = read_toml(p, "sweep")
        if preset is not None:
            data["preset"] = preset
        if overrides:
            data["set"] = {**data.get("set", {}), **overrides}
        return cls.parse(data, source=f"sweep file '{p}'")

    @classmethod
    def parse(cls, data: dict, source: str = "sweep spec") -> SweepSpec:
        """The spec of a mapping with the sweep file's keys; :class:`InputFileError` naming the first bad key."""
        if not isinstance(data, dict):
            raise InputFileError(f"{source}: must be a mapping of the sweep file's keys, got {type(data).__name__}")
        if any(not isinstance(k, str) for k in data):
            raise InputFileError(f"{source}: keys must be strings")
        try:
            return cls(**data)
        except ValidationError as e:
            err = e.errors()[0]
            # pydantic's validator and union-member names (``function-before[refuse_bool(), float]``) are no keys
            keys = [str(x) for x in err["loc"] if not any(c in str(x) for c in "[]()")]
            loc = ".".join(keys)
            msg = err["msg"].replace("Value error, ", "")
            if len(keys) == 2 and keys[0] == "set" and isinstance(data.get("set"), dict):
                val = data["set"].get(keys[1])
                if isinstance(val, (list, dict)):
                    kind = "a list" if isinstance(val, list) else "a table"
                    hint = (
                        ': give the OCV curve as a file, ocv_table = "ocv.csv" (columns soc, ocv_v)'
                        if keys[1] in ("ocv_soc", "ocv_v")
                        else ""
                    )
                    msg = f"set takes one number, word or none per name, got {kind}{hint}"
            if err["type"] == "extra_forbidden":
                msg = "unknown key (see examples/sweep_harmonic.toml for the format)"
            raise InputFileError(f"{source}: {loc or 'top level'}: {msg}") from None

    # ----------------------------------------------------------------- derived
    @functools.cached_property
    def is_vehicle(self) -> bool:
        """Whether the preset is a vehicle (half and full car, theory §9.5) rather than a quarter car."""
        from regensus.parameters.presets import load_preset

        return load_preset(self.preset).model == "vehicle"

    @functools.cached_property
    def base(self):
        """The preset's parameters with ``set``: :class:`SuspensionParameters`, or ``VehicleParameters`` for a
        vehicle preset."""
        from regensus.parameters.presets import parameters, vehicle_parameters

        if self.analysis == "harvester":  # ``set`` holds car and chain names: the car's part here
            from regensus.parameters.overrides import split_overrides

            return parameters(self.preset, split_overrides(self.set)[0])
        if self.is_vehicle:
            from regensus.parameters.vehicle import vehicle_parameter_names

            names = set(vehicle_parameter_names())
            for name in self.set:
                if name not in names and f"{name}_f" in names:
                    raise SettingsError(
                        f"set gives '{name}', a quarter-car name, but preset '{self.preset}' is a vehicle: use the "
                        f"per-axle names {name}_f and {name}_r (or a quarter-car preset)"
                    )
            return vehicle_parameters(self.preset, self.set)
        return parameters(self.preset, self.set)

    @functools.cached_property
    def electrical(self):
        """The preset's electrical chain with the chain names of ``set`` (harvester sweeps):
        :class:`~regensus.parameters.electrical.ElectricalParameters`."""
        from regensus.parameters.overrides import split_overrides
        from regensus.parameters.presets import electrical_parameters

        return electrical_parameters(self.preset, split_overrides(self.set)[1])

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.design.parameters)

    def validate_all(self) -> None:
        """Check every parameter range against params.py, the analysis settings and the road."""
        both = [n for n in self.design.parameters if n in self.set]
        if both:  # the swept values replaced the set one, silently
            raise SettingsError(
                f"'{both[0]}' is both set (set = {{...}} in the file, or --set) and swept in [design.parameters]: "
                "the design's values would replace the set one; drop one of them"
            )
        if self.analysis == "harvester":
            if self.is_vehicle:  # before the quarter car is built from it (whose message names the Python API)
                raise SettingsError(
                    f"analysis 'harvester' sweeps the quarter car's chain, and preset '{self.preset}' is a half/full "
                    "car: use a quarter-car preset with a chain (li2019_rig); the chain at every corner runs in "
                    "`regensus simulate --control` and `regensus route`"
                )
            from regensus.design.sweep.harvester import validate_harvester

            validate_harvester(self)
            self.check_chunk_count()
            return
        base = self.base
        if self.is_vehicle:
            self.validate_vehicle()
        else:
            given = [k for k in VEHICLE_RANDOM_ROAD_DEFAULTS if getattr(self.random_road, k) is not None]
            if given:
                raise SettingsError(
                    f"random_road.{given[0]} is for vehicle presets (half and full car); preset '{self.preset}' "
                    "is a quarter car: remove it"
                )
            from regensus.parameters.vehicle import vehicle_parameter_names

            vehicle_only = set(vehicle_parameter_names()) - set(parameter_names())
            for name in self.design.parameters:
                if name in vehicle_only:
                    raise SettingsError(
                        f"design parameter '{name}' is a vehicle parameter, but preset '{self.preset}' is a quarter "
                        f"car: use quarter-car names ({', '.join(NUMERIC_PARAMETERS)}) or a vehicle preset"
                    )
            if self.analysis != "time_domain":  # the harmonic and spectral kernels are linear
                from regensus.parameters.suspension import LINEAR_DEFAULTS, SHAPE_DEFAULTS

                if not base.damper_is_linear:
                    raise SettingsError(
                        f"a {self.analysis} sweep is linear, but set gives {', '.join(base.nonlinear_elements)} (a "
                        'nonlinear damper): use analysis = "time_domain", or leave them unset'
                    )
                swept = [n for n in self.design.parameters if n in LINEAR_DEFAULTS or n in SHAPE_DEFAULTS]
                if swept:
                    raise SettingsError(
                        f"design parameter '{swept[0]}' is a nonlinear damper element: a {self.analysis} sweep is "
                        'linear; sweep it with analysis = "time_domain"'
                    )
            if self.analysis == "random_road":
                check_outputs_now(self.random_road.outputs, RANDOM_ROAD_METRICS, "quarter-car random-road")
            td_given = [k for k in VEHICLE_TIME_DOMAIN_DEFAULTS if getattr(self.time_domain, k) is not None]
            if td_given:
                raise SettingsError(
                    f"time_domain.{td_given[0]} is for vehicle presets (half and full car); preset '{self.preset}' "
                    "is a quarter car: remove it"
                )
            tdf = self.time_domain.tire_damping_frequency_hz
            if self.analysis == "time_domain" and tdf is not None and base.c_t != "law":  # it was ignored silently
                raise SettingsError(
                    f"time_domain.tire_damping_frequency_hz freezes a c_t(f) law, and preset '{self.preset}' has the "
                    f'constant c_t = {base.c_t:g} N·s/m: remove it (or set c_t = "law" with c_t_alpha, c_t_beta)'
                )
        for name, r in self.design.parameters.items():
            if self.is_vehicle:
                break
            vals = r.values if r.values is not None else [r.min, r.max]
            check_values(base, name, vals, nonlinear=self.analysis == "time_domain")
        if self.analysis == "harmonic":
            self.harmonic.frequencies()
            if base.c_t == "law" and "c_t" not in self.design.parameters and np.any(self.harmonic.frequencies() <= 0):
                raise SettingsError("frequencies must be > 0 Hz")  # pragma: no cover
        elif self.analysis == "random_road":
            from regensus.roads import ISO_CLASSES

            if self.random_road.road_class.upper() not in ISO_CLASSES:
                raise SettingsError(
                    f"random_road.road_class '{self.random_road.road_class}' is not an ISO 8608 class A–H"
                )
        elif self.is_vehicle:  # both tracks, the rear axle delayed by the wheelbase (theory §9.2)
            from regensus.roads.parse import parse_vehicle_road

            parse_vehicle_road(self.time_domain.road, self.time_domain.tracks, float(self.base.w_f))
        else:
            from regensus.roads import parse_road

            parse_road(self.time_domain.road)
        self.check_chunk_count()

    def check_chunk_count(self) -> None:
        """:class:`SettingsError` for more than :data:`MAX_CHUNKS` chunks."""
        if self.n_chunks > MAX_CHUNKS:
            raise SettingsError(
                f"chunk_size = {self.effective_chunk_size} cuts the {self.n_designs} designs into {self.n_chunks} "
                f"chunks, more than the {MAX_CHUNKS} one sweep may hold: set chunk_size to at least "
                f"{-(-self.n_designs // MAX_CHUNKS)}"
            )

    def refuse_vehicle_nonlinear(self) -> None:
        """:class:`SettingsError` for a nonlinear damper element (friction, asymmetric damper, stops, the motion
        rectifier, a damper map, screw efficiencies; theory §10.1) in ``set`` or among the design parameters of a
        vehicle preset: the half and full car take linear dampers, so the element would be dropped."""
        from regensus.parameters.suspension import LINEAR_DEFAULTS, SHAPE_DEFAULTS

        where = (
            "the nonlinear corners of a half and full car run in `regensus simulate`; a sweep runs them on a "
            "quarter-car preset"
        )
        for axle in ("f", "r"):
            given = [f"{n}_{axle}" for n in self.base.corner(axle).nonlinear_elements]
            if given:
                raise SettingsError(
                    f"set gives {', '.join(given)} (a nonlinear damper), but the half and full car of a "
                    f"{self.analysis} sweep are linear and take linear dampers: remove it ({where})"
                )
        for name in self.design.parameters:
            stem, _, axle = name.rpartition("_")
            if axle in ("f", "r") and (stem in LINEAR_DEFAULTS or stem in SHAPE_DEFAULTS):
                raise SettingsError(
                    f"design parameter '{name}' is a nonlinear damper element, and the half and full car of a sweep "
                    'are linear and take linear dampers: sweep it on a quarter-car preset (analysis = "time_domain"), '
                    "or run the car's nonlinear corners with `regensus simulate`"
                )

    def validate_vehicle(self) -> None:
        """The checks of a vehicle preset: the analysis, the parameter names and ranges, the outputs."""
        from regensus.analysis.vehicle_spectral import vehicle_metrics
        from regensus.parameters.vehicle import vehicle_parameter_names

        if self.analysis == "harmonic":
            raise SettingsError(
                f"analysis 'harmonic' is not yet for vehicle presets: use random_road or time_domain "
                f"(preset '{self.preset}' is a half/full car)"
            )
        names = vehicle_parameter_names()
        self.refuse_vehicle_nonlinear()  # before the ranges: an element the model drops is the first problem
        for name, r in self.design.parameters.items():
            if name not in names:
                if name in parameter_names():
                    from regensus.parameters.suspension import LINEAR_DEFAULTS, SHAPE_DEFAULTS

                    if name in LINEAR_DEFAULTS or name in SHAPE_DEFAULTS:  # the vehicle's corners are linear
                        raise SettingsError(
                            f"design parameter '{name}' is a nonlinear damper element, and the half and full car take "
                            'linear dampers: sweep it on a quarter-car preset (analysis = "time_domain")'
                        )
                    raise SettingsError(
                        f"design parameter '{name}' is a quarter-car name, but preset '{self.preset}' is a vehicle: "
                        f"use the per-axle names {name}_f and {name}_r (or a quarter-car preset)"
                    )
                import difflib

                hint = difflib.get_close_matches(name, names, n=1)
                did = f" (did you mean {hint[0]}?)" if hint else ""
                raise SettingsError(f"unknown vehicle parameter '{name}'{did}; names end in _f / _r per axle")
            vals = np.asarray(r.values if r.values is not None else [r.min, r.max], float)
            for v in (float(vals.min()), float(vals.max())):
                self.base.with_overrides({name: v})  # ParameterError naming the parameter and its range
        if self.analysis == "time_domain":
            if self.time_domain.tire_damping_frequency_hz is not None:
                raise SettingsError(
                    "time_domain.tire_damping_frequency_hz is for quarter-car presets (the vehicle models take a "
                    "constant c_t): remove it"
                )
            return
        model = self.random_road.resolved(True)["model"]
        check_outputs_now(self.random_road.outputs, vehicle_metrics(model), f"{model}-car random-road")
        x, y = self.random_road.resolved(True)["seat_position_m"]
        lim_x, lim_y = 2 * self.base.wheelbase, max(self.base.w_f, self.base.w_r)
        if not (abs(x) <= lim_x and abs(y) <= lim_y):
            raise SettingsError(
                f"random_road.seat_position_m = [{x:g}, {y:g}] is off the body: give x within ±{lim_x:g} m of the "
                f"centre of gravity and y within ±{lim_y:g} m"
            )
        if model == "half" and y != 0:
            raise SettingsError(
                f"random_road.seat_position_m = [{x:g}, {y:g}]: the half car (pitch plane) has no roll, so a seat "
                'left or right of the centre line changes nothing: give y = 0 or model = "full"'
            )

    def levels(self, name: str) -> np.ndarray:
        r = self.design.parameters[name]
        if r.values is not None:
            return np.asarray(r.values, float)
        assert r.min is not None and r.max is not None and r.n is not None  # checked by ParameterRange
        if r.scale == "log":
            return np.geomspace(r.min, r.max, r.n)
        return np.linspace(r.min, r.max, r.n)

    @classmethod
    def from_relevant(cls, relevant: dict, source: str = "manifest spec") -> SweepSpec:
        """The spec recorded in a manifest (the dict of :meth:`relevant`), without resolving its preset."""
        if not isinstance(relevant, dict):
            raise InputFileError(f"{source}: not a JSON object")
        keys = {"preset", "set", "analysis", "design", "chunk_size", "harmonic", "random_road", "time_domain"}
        keys.add("harvester")
        return cls.parse({k: v for k, v in relevant.items() if k in keys}, source)

    @property
    def n_designs(self) -> int:
        """Number of designs (exact, at most :data:`MAX_DESIGNS`)."""
        return self.design.count()

    @property
    def rows_per_design(self) -> int:
        """Table rows per design: the number of frequencies for a harmonic ``store = "full"``, else 1."""
        if self.analysis == "harmonic" and self.harmonic.store == "full":
            return int(self.harmonic.frequencies().size)
        return 1

    @property
    def n_rows(self) -> int:
        """Rows of the whole dataset."""
        return self.n_designs * self.rows_per_design

    @property
    def columns(self) -> list[str]:
        """The columns of every chunk's table, in order."""
        return ["design", *self.names, *self.outputs()]

    @property
    def effective_chunk_size(self) -> int:
        if self.chunk_size is not None:
            return int(self.chunk_size)
        if self.analysis == "harmonic":
            points = HARMONIC_FULL_POINTS_PER_CHUNK if self.harmonic.store == "full" else HARMONIC_POINTS_PER_CHUNK
            return max(1000, min(HARMONIC_MAX_DESIGNS_PER_CHUNK, points // self.harmonic.frequencies().size))
        if self.analysis == "random_road":
            return VEHICLE_CHUNK if self.is_vehicle else 512
        if self.analysis == "harvester":
            return HARVESTER_CHUNK
        return 16

    @property
    def n_chunks(self) -> int:
        return max(1, -(-self.n_designs // self.effective_chunk_size))

    def chunk_length(self, index: int) -> int:
        """Number of designs in chunk ``index``."""
        cs = self.effective_chunk_size
        return max(0, min(cs, self.n_designs - index * cs))

    def relevant(self) -> dict:
        """The part of the spec that determines the results (hashed)."""
        d = self.model_dump(mode="json", include={"preset", "set", "analysis", "design"})
        if self.analysis == "random_road":
            d["random_road"] = self.random_road.resolved(self.is_vehicle)
        elif self.analysis == "time_domain":
            d["time_domain"] = self.time_domain.resolved(self.is_vehicle)
        elif self.analysis == "harvester":
            from regensus.design.sweep.harvester import hashed_electrical

            d["harvester"] = self.harvester.resolved()
            d["resolved_electrical"] = hashed_electrical(self.electrical)
        else:
            d[self.analysis] = getattr(self, self.analysis).model_dump(mode="json")
        d["chunk_size"] = self.effective_chunk_size
        if self.has_nonlinear_outputs:  # absent otherwise: a linear sweep's hash is the one it had before
            d["nonlinear_outputs"] = list(NONLINEAR_TIME_DOMAIN_OUTPUTS)
        d["resolved_parameters"] = hashed_parameters(self.base.model_dump(mode="json"))
        d["format"] = FORMAT
        d["results_revision"] = RESULTS_REVISION
        return d

    @functools.cached_property
    def spec_hash(self) -> str:
        return hashlib.sha256(json.dumps(self.relevant(), sort_keys=True).encode()).hexdigest()

    def outputs(self) -> list[str]:
        if self.analysis == "harmonic":
            if self.harmonic.store == "full":
                return ["frequency_hz", *self.harmonic.outputs]
            return [f"{o}_{s}" for o in self.harmonic.outputs for s in ("mean", "max")]
        if self.analysis == "random_road":
            return list(self.random_road.outputs)
        if self.analysis == "harvester":
            from regensus.design.sweep.harvester import harvester_outputs

            return harvester_outputs(self.harvester.resolved()["drive"] is None)
        if self.is_vehicle:
            return vehicle_time_domain_outputs(self.time_domain.resolved(True)["model"])
        return list(TIME_DOMAIN_OUTPUTS) + (list(NONLINEAR_TIME_DOMAIN_OUTPUTS) if self.has_nonlinear_outputs else [])

    @property
    def has_nonlinear_outputs(self) -> bool:
        """Whether the sweep is a quarter-car time-domain sweep with a nonlinear damper (nonlinear elements in
        ``set``, or among the design variables): its table then has the columns of
        :data:`NONLINEAR_TIME_DOMAIN_OUTPUTS` too."""
        if self.analysis != "time_domain" or self.is_vehicle:
            return False
        return any(n in NONLINEAR_PARAMETERS for n in self.names) or not self.base.damper_is_linear
