"""Routes and drive cycles: the energy a half car, full car or quarter car harvests over a list of segments
(theory §9.6).

A route is a list of segments, each one of

* a stationary ISO 8608 segment (road class, constant speed, length): its statistics are the exact spectral
  ones (:func:`~regensus.analysis.vehicle.vehicle_random_road_statistics`, or
  :func:`~regensus.analysis.random_road.random_road_statistics` for a quarter car), with no sampling noise;
  its energy is the mean power times its duration, ``E = P̄ L / u``;
* a measured profile (distance, left and right heights, or one height for both tracks) crossed at a constant
  speed: exact time stepping (:func:`~regensus.mechanics.vehicle_time.simulate_vehicle_samples`), energies
  from the run's ledger;
* a speed trace (time, speed) on an ISO 8608 class: the two-track road is synthesised in space and sampled
  at the front axle's position ``x(t) = ∫ u dt`` (trapezoid) and at the rear axle's ``x(t) − (l_f + l_r)``;
  exact time stepping, energies from the ledger.

The harvested energy is the motor's absorbed energy ``∫ c_e ṡ² dt`` summed over the corners. A vehicle with a
harvesting chain at its corners (``generic_sedan_chain``) also gets the energy at its batteries: the averaged chain
at every corner (:func:`~regensus.harvesting.corners_chain.simulate_vehicle_chain`, theory §3.6) under the
constant reference of each corner's ``c_e``; an ISO segment runs it :data:`CHAIN_ISO_RUN_S` (longer while the
averaging window asks for it, up to :data:`CHAIN_ISO_MAX_RUN_S`) on a seeded road of its class, speed and tracks
and takes the window's mean power at the stores times its duration, a profile or
speed-trace segment runs it on the segment's road and takes the stores' ledger. A route file is TOML
(:func:`read_route`); :func:`run_route` evaluates it and returns a :class:`RouteResult`.
"""

from __future__ import annotations

import contextlib
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from regensus.analysis.comfort import MIN_SAMPLE_RATE_HZ, weighted_rms
from regensus.analysis.random_road import random_road_statistics
from regensus.analysis.vehicle import vehicle_random_road_statistics
from regensus.checks import (
    G_ACC,
    check_gaussian_response,
    check_road_amplitude,
    check_speed,
    plausibility,
    require_memory,
    strip_design,
)
from regensus.errors import ParameterError, PlausibilityWarning, SettingsError
from regensus.files import read_toml
from regensus.mechanics.quarter_car import QuarterCar
from regensus.mechanics.time_domain import simulate_samples, wheel_hop_frequency_hz
from regensus.mechanics.vehicle import Vehicle
from regensus.mechanics.vehicle_time import (
    bytes_per_sample,
    corners_from_tracks,
    simulate_vehicle_samples,
    static_corner_loads,
)
from regensus.parameters.validation import Real
from regensus.quantities import column_name
from regensus.roads import ISO_CLASSES
from regensus.roads.checks import MAX_AMPLITUDE_M, MAX_SPEED_M_S, check_number, check_sample_rate
from regensus.roads.iso8608 import ISO_BAND
from regensus.roads.two_track import MAX_CSV_BYTES as MAX_CSV_BYTES
from regensus.roads.two_track import TRACK_MODELS, TwoTrackISORoad, check_tracks, read_csv_columns

#: most segments of one route
MAX_SEGMENTS = 1000
#: spacing of the spatial synthesis of a speed-trace segment's road [m] (the ISO band's top, 2.83 cycles/m,
#: has 17 points per wavelength; the road between grid points is linear)
SPATIAL_STEP_M = 0.02
#: least length of a speed-trace segment's synthesised road [m]: two wavelengths of the ISO band's lowest
#: spatial frequency, so that the band has frequency bins however short the trace
MIN_SYNTHESIS_LENGTH_M = 2.0 / ISO_BAND[0]
#: bytes per point of the spatial synthesis (four corner columns, the FFT's real output and spectrum)
SYNTHESIS_BYTES_PER_POINT = 8 * 4 + 24
#: highest time step of a route's profile and speed-trace segments [Hz]
MAX_ROUTE_RATE_HZ = 20000.0
#: seconds per hour, joules per watt-hour
J_PER_WH = 3600.0
#: length of the chain's run on an ISO segment [s] (the averaging window is its second half; generic_sedan_chain's
#: slowest time constant, 0.9 s, needs at least 7.1 s for the start-up transient to decay to 2 % by the window)
CHAIN_ISO_RUN_S = 10.0
#: longest run of the chain on an ISO segment [s]: the window's rule asks for it on rough roads (class E at 30 m/s:
#: 20 s); beyond, the segment's refusal names the length it would need
CHAIN_ISO_MAX_RUN_S = 60.0

Speed = Annotated[Real, Field(ge=0, le=MAX_SPEED_M_S)]
Length = Annotated[Real, Field(gt=0, le=1e8)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


#: the keys of a ``[[segment]]`` table
SEGMENT_KEYS = (
    "label", "road_class", "speed_m_s", "speed_km_h", "length_m", "length_km", "profile", "speed_trace", "tracks",
    "seed",
)  # fmt: skip
#: the keys each kind of segment reads; any other is refused (an option a run does not read is refused)
SEGMENT_KEYS_READ = {
    "iso": ("label", "road_class", "speed_m_s", "speed_km_h", "length_m", "length_km", "tracks"),
    "profile": ("label", "profile", "speed_m_s", "speed_km_h"),
    "speed_trace": ("label", "speed_trace", "road_class", "tracks", "seed"),
}
SEGMENT_KIND_NAMES = {"iso": "an ISO segment", "profile": "a profile segment", "speed_trace": "a speed_trace segment"}
#: why a kind does not read a key, for the refusal
UNREAD_WHY = {
    ("iso", "seed"): "its statistics are the exact spectral ones, with no random realisation to seed",
    ("profile", "tracks"): "the profile's columns are its tracks (one height column gives identical tracks)",
    ("profile", "seed"): "a measured profile is not synthesised",
    ("profile", "road_class"): "the profile is the road",
    ("profile", "length_m"): "its length is the profile's",
    ("profile", "length_km"): "its length is the profile's",
    ("speed_trace", "speed_m_s"): "its speeds are the trace's",
    ("speed_trace", "speed_km_h"): "its speeds are the trace's",
    ("speed_trace", "length_m"): "its length is the distance driven, ∫ u dt",
    ("speed_trace", "length_km"): "its length is the distance driven, ∫ u dt",
}


def _one_line(text: str) -> bool:
    """Whether ``text`` has no control characters (line breaks, tabs, escapes): labels go into one-line messages."""
    return not any(ord(c) < 32 or ord(c) == 127 for c in text)


class SegmentSpec(_Strict):
    """One ``[[segment]]`` of a route file (see :func:`read_route`)."""

    label: str | None = Field(default=None, max_length=200)
    road_class: str | None = None
    speed_m_s: Speed | None = None
    speed_km_h: Annotated[Real, Field(ge=0, le=MAX_SPEED_M_S * 3.6)] | None = None
    length_m: Length | None = None
    length_km: Annotated[Real, Field(gt=0, le=1e5)] | None = None
    profile: str | None = Field(default=None, min_length=1, max_length=4096)
    speed_trace: str | None = Field(default=None, min_length=1, max_length=4096)
    tracks: Literal["isotropic", "identical", "independent"] | None = None
    seed: Annotated[int, Field(ge=0, le=2**63 - 1)] | None = None

    @model_validator(mode="after")
    def _kind(self):
        if self.label is not None and not _one_line(self.label):
            raise ValueError("label must be one line of text (no line breaks or control characters)")
        kinds = [k for k in ("profile", "speed_trace") if getattr(self, k) is not None]
        if len(kinds) > 1:
            raise ValueError("give one of profile or speed_trace, not both")
        kind = "speed_trace" if self.speed_trace is not None else "profile" if self.profile is not None else "iso"
        unread = [k for k in SEGMENT_KEYS if k in self.model_fields_set and k not in SEGMENT_KEYS_READ[kind]]
        if unread:
            k = unread[0]
            why = UNREAD_WHY.get((kind, k), "")
            drop = "tracks/seed" if kind == "profile" and k in ("tracks", "seed") else k
            raise ValueError(
                f"'{k}' is not read by {SEGMENT_KIND_NAMES[kind]}{': ' + why if why else ''}; drop {drop} "
                f"(it takes {', '.join(SEGMENT_KEYS_READ[kind])})"
            )
        if self.speed_m_s is not None and self.speed_km_h is not None:
            raise ValueError("give speed_m_s or speed_km_h, not both")
        if self.length_m is not None and self.length_km is not None:
            raise ValueError("give length_m or length_km, not both")
        if self.road_class is not None and self.road_class.upper() not in ISO_CLASSES:
            raise ValueError(f"road_class must be one of {', '.join(ISO_CLASSES)}, got {self.road_class!r}")
        speed = self.speed_m_s is not None or self.speed_km_h is not None
        length = self.length_m is not None or self.length_km is not None
        if self.speed_trace is not None:
            if self.road_class is None:
                raise ValueError("a speed_trace segment needs a road_class (A-H)")
            if speed or length:
                raise ValueError("a speed_trace segment takes its speeds and length from the trace: drop speed/length")
        elif self.profile is not None:
            if not speed:
                raise ValueError("a profile segment needs speed_m_s or speed_km_h (> 0)")
            if self.road_class is not None or length:
                raise ValueError("a profile segment takes its road and length from the profile: drop road_class/length")
            if self.tracks is not None or self.seed is not None:  # not read: the profile's columns are the tracks
                raise ValueError(
                    "a profile segment takes its tracks from the profile's columns (two give identical tracks): "
                    "drop tracks/seed"
                )
        else:
            if self.road_class is None or not speed or not length:
                raise ValueError(
                    "an ISO segment needs road_class, speed_m_s (or speed_km_h) and length_m (or length_km); "
                    "or give profile = 'file.csv' or speed_trace = 'file.csv'"
                )
            if self.seed is not None:  # not read: an ISO segment's statistics are exact spectral
                raise ValueError(
                    "an ISO segment is evaluated exactly in the frequency domain (no random road): drop seed"
                )
        if speed and not self.speed > 0:
            raise ValueError("speed must be > 0 (a stop belongs in a speed_trace)")
        return self

    @property
    def speed(self) -> float:
        return float(self.speed_m_s if self.speed_m_s is not None else (self.speed_km_h or 0.0) / 3.6)


class RouteSpec(_Strict):
    """A route file's top level (see :func:`read_route`)."""

    title: str = Field(default="route", max_length=200)
    consumption_wh_per_km: Annotated[Real, Field(gt=0, le=1e5)] | None = None
    tracks: Literal["isotropic", "identical", "independent"] = "isotropic"
    seed: Annotated[int, Field(ge=0, le=2**62)] = 0
    sample_rate_hz: Annotated[Real, Field(ge=50, le=MAX_ROUTE_RATE_HZ)] = 1000.0
    segment: list[SegmentSpec] = Field(default_factory=list, max_length=MAX_SEGMENTS)

    @model_validator(mode="after")
    def _read(self):
        if not _one_line(self.title):
            raise ValueError("title must be one line of text (no line breaks or control characters)")
        kinds = {"speed_trace" if s.speed_trace else "profile" if s.profile else "iso" for s in self.segment}
        if not self.segment:
            return self
        readers = {
            "seed": ({"speed_trace"}, "the seeds of the speed-trace segments' synthesised roads"),
            "sample_rate_hz": ({"profile", "speed_trace"}, "the time step of profile and speed-trace segments"),
            "tracks": ({"iso", "speed_trace"}, "the coherence of ISO and speed-trace segments' tracks"),
        }
        for key, (by, what) in readers.items():
            if key in self.model_fields_set and not kinds & by:
                raise ValueError(f"'{key}' ({what}) is not read by this route, which has no such segment: drop it")
        return self


# ----------------------------------------------------------------------------- segments
@dataclass(frozen=True)
class IsoSegment:
    """A stationary ISO 8608 segment: class, constant speed [m/s], length [m] (exact spectral statistics)."""

    road_class: str
    speed_m_s: float
    length_m: float
    tracks: str = "isotropic"
    label: str = ""

    def __post_init__(self):
        if not isinstance(self.road_class, str) or self.road_class.upper() not in ISO_CLASSES:
            raise SettingsError(f"road_class must be one of {', '.join(ISO_CLASSES)}, got {self.road_class!r}")
        object.__setattr__(self, "road_class", self.road_class.upper())
        _positive("segment speed", self.speed_m_s, "m/s", MAX_SPEED_M_S)
        _positive("segment length", self.length_m, "m", 1e8)
        object.__setattr__(self, "tracks", check_tracks(self.tracks))

    kind = "iso"


@dataclass(frozen=True, eq=False)
class ProfileSegment:
    """A measured two-track profile crossed at a constant speed [m/s]: ``distance_m`` (N,) strictly increasing,
    ``heights_m`` (N, 2) left and right [m]. The front axle runs from the first distance to the last; the rear
    axle, ``l_f + l_r`` behind, starts on a level lead-in at the first heights."""

    distance_m: np.ndarray
    heights_m: np.ndarray
    speed_m_s: float
    label: str = ""

    kind = "profile"

    def __post_init__(self):
        d = np.asarray(self.distance_m, float)
        h = np.asarray(self.heights_m, float)
        if h.ndim == 1:
            h = h[:, None]
        if h.ndim == 2 and h.shape[1] == 1:  # one height for both tracks
            h = np.repeat(h, 2, axis=1)
        if d.ndim != 1 or d.size < 2 or h.shape != (d.size, 2):
            raise SettingsError("a profile segment needs distance (N,) and heights (N,) or (N, 2) [m], N >= 2")
        if not (np.all(np.isfinite(d)) and np.all(np.isfinite(h))):
            raise SettingsError("a profile segment's distances and heights must be finite (no NaN or inf)")
        if np.any(np.diff(d) <= 0):
            k = int(np.argmax(np.diff(d) <= 0)) + 1
            raise SettingsError(
                f"a profile segment's distance must be strictly increasing [m], but data row {k} ({d[k]:g} m) follows "
                f"{d[k - 1]:g} m (rows counted from 0): sort the points and remove duplicates"
            )
        object.__setattr__(self, "distance_m", d)
        object.__setattr__(self, "heights_m", h)
        _positive("profile segment speed", self.speed_m_s, "m/s", MAX_SPEED_M_S)

    @property
    def length_m(self) -> float:
        return float(self.distance_m[-1] - self.distance_m[0])


@dataclass(frozen=True, eq=False)
class TraceSegment:
    """A speed trace ``time_s`` (N,) strictly increasing [s], ``speed_m_s`` (N,) >= 0 [m/s], on an ISO 8608
    class: the road is synthesised in space and sampled at ``x(t) = ∫ u dt`` (trapezoid)."""

    time_s: np.ndarray
    speed_m_s: np.ndarray
    road_class: str
    tracks: str = "isotropic"
    seed: int = 0
    label: str = ""

    kind = "speed-trace"

    def __post_init__(self):
        t = np.asarray(self.time_s, float)
        u = np.asarray(self.speed_m_s, float)
        if t.ndim != 1 or t.size < 2 or u.shape != t.shape:
            raise SettingsError("a speed trace needs time (N,) [s] and speed (N,) [m/s] of the same length N >= 2")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(u))):
            raise SettingsError("a speed trace's times and speeds must be finite (no NaN or inf)")
        if np.any(np.diff(t) <= 0):
            k = int(np.argmax(np.diff(t) <= 0)) + 1
            raise SettingsError(f"a speed trace's time must be strictly increasing, but row {k} is not [s]")
        if np.any(u < 0) or np.any(u > MAX_SPEED_M_S):
            k = int(np.argmax((u < 0) | (u > MAX_SPEED_M_S)))
            raise SettingsError(
                f"a speed trace's speed must be in [0, {MAX_SPEED_M_S:g}] m/s, got {u[k]:g} at row {k}: "
                "speeds are in m/s (divide km/h by 3.6)"
            )
        if not np.any(u > 0):
            raise SettingsError("a speed trace must move: every speed is 0")
        if not isinstance(self.road_class, str) or self.road_class.upper() not in ISO_CLASSES:
            raise SettingsError(f"road_class must be one of {', '.join(ISO_CLASSES)}, got {self.road_class!r}")
        object.__setattr__(self, "time_s", t)
        object.__setattr__(self, "speed_m_s", u)
        object.__setattr__(self, "road_class", self.road_class.upper())
        object.__setattr__(self, "tracks", check_tracks(self.tracks))

    @property
    def length_m(self) -> float:
        return float(np.trapezoid(self.speed_m_s, self.time_s))


Segment = IsoSegment | ProfileSegment | TraceSegment


@dataclass(frozen=True)
class Route:
    """A list of segments, a title and an optional stated vehicle consumption [Wh/km]."""

    segments: tuple[Segment, ...]
    title: str = "route"
    consumption_wh_per_km: float | None = None
    seed: int = 0
    sample_rate_hz: float = 1000.0  #: time step of the profile and speed-trace segments [Hz]
    tracks_given: bool = False  #: whether the route file names ``tracks`` (refused on a quarter car: one track)

    def __post_init__(self):
        segs = tuple(self.segments)
        if not segs:
            raise SettingsError("the route has no segments: add at least one [[segment]]")
        if len(segs) > MAX_SEGMENTS:
            raise SettingsError(f"the route has {len(segs)} segments, more than {MAX_SEGMENTS}: split it")
        for s in segs:
            if not isinstance(s, IsoSegment | ProfileSegment | TraceSegment):
                raise SettingsError(f"a route segment must be an IsoSegment, ProfileSegment or TraceSegment, got {s!r}")
        object.__setattr__(self, "segments", segs)
        if self.consumption_wh_per_km is not None:
            _positive("consumption_wh_per_km", self.consumption_wh_per_km, "Wh/km", 1e5)
        _positive("sample_rate_hz", self.sample_rate_hz, "Hz", MAX_ROUTE_RATE_HZ)


def _positive(name: str, value, unit: str, hi: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise SettingsError(f"{name} must be a number [{unit}], got {value!r}")
    v = float(value)
    if not (math.isfinite(v) and 0 < v <= hi):
        raise SettingsError(f"{name} must be > 0 and <= {hi:g} {unit}, got {v:g}")
    return v


# ----------------------------------------------------------------------------- files
#: the reader of the route's profiles and speed traces (comma or whitespace separated, ``#`` comments, at most
#: one header line, never echoing the content); shared with ``TwoTrackProfile.from_csv``
read_columns = read_csv_columns


def _first_error(e: ValidationError, raw: Any = None) -> str:
    err = e.errors()[0]
    parts = list(err["loc"])
    if len(parts) >= 2 and parts[0] == "segment" and isinstance(parts[1], int):  # 1-based, with its label
        i = parts[1]
        seg = raw.get("segment") if isinstance(raw, dict) else None
        label = seg[i].get("label") if isinstance(seg, list) and i < len(seg) and isinstance(seg[i], dict) else None
        parts[:2] = [f"segment {i + 1}" + (f" ({label!r})" if isinstance(label, str) else "")]
    loc = ".".join(str(x) for x in parts) or "top level"
    got = err.get("input")
    shown = f" (got {got!r})" if isinstance(got, int | float) and not isinstance(got, bool) else ""
    return f"{loc}: {err['msg'].replace('Value error, ', '')}{shown}"


def read_route(path) -> Route:
    """Read a route TOML file.

    Parameters
    ----------
    path : str or Path
        The route file. Top level: ``title``, optional ``consumption_wh_per_km`` [Wh/km], ``tracks``
        (``isotropic`` default, ``identical``, ``independent``), ``seed`` (>= 0), ``sample_rate_hz`` (time
        step of profile and speed-trace segments, default 1000 Hz), and ``[[segment]]`` entries, each either
        ``road_class``, ``speed_m_s`` (or ``speed_km_h``), ``length_m`` (or ``length_km``); or
        ``profile = "file.csv"`` (columns distance [m], left [m], right [m], or distance, height) with
        ``speed_m_s``; or ``speed_trace = "file.csv"`` (columns time [s], speed [m/s]) with ``road_class``.
        Optional per segment: ``label``, ``tracks``, ``seed``. CSV paths are relative to the route file.

    Returns
    -------
    Route

    Raises
    ------
    InputFileError
        For an unreadable route, profile or speed-trace file, or one that does not parse.
    SettingsError
        For a misspelt key, a missing or contradictory entry, a value out of range, or no segments.
    """
    raw = read_toml(path, "route")
    try:
        spec = RouteSpec.model_validate(raw)
    except ValidationError as e:
        raise SettingsError(f"route file '{path}': {_first_error(e, raw)}") from None
    if not spec.segment:
        raise SettingsError(f"route file '{path}' has no segments: add at least one [[segment]]")
    base = Path(path).parent
    segs: list[Segment] = []
    for i, s in enumerate(spec.segment):
        label = s.label or f"segment {i + 1}"
        tracks = s.tracks or spec.tracks
        try:
            if s.speed_trace is not None:
                data = read_columns(base / s.speed_trace, "speed trace", (2,), "time [s], speed [m/s]")
                seed = s.seed if s.seed is not None else spec.seed + i
                segs.append(TraceSegment(data[:, 0], data[:, 1], str(s.road_class), tracks, seed, label))
            elif s.profile is not None:
                data = read_columns(
                    base / s.profile, "road profile", (2, 3), "distance [m], left [m], right [m] or distance, height"
                )
                segs.append(ProfileSegment(data[:, 0], data[:, 1:], s.speed, label))
            else:
                length = float(s.length_m if s.length_m is not None else (s.length_km or 0.0) * 1000.0)
                segs.append(IsoSegment(str(s.road_class), s.speed, length, tracks, label))
        except SettingsError as exc:
            raise SettingsError(f"route file '{path}', {label}: {exc}") from None
    given = "tracks" in spec.model_fields_set or any("tracks" in s.model_fields_set for s in spec.segment)
    return Route(tuple(segs), spec.title, spec.consumption_wh_per_km, spec.seed, float(spec.sample_rate_hz), given)


# ----------------------------------------------------------------------------- results
@dataclass(frozen=True)
class SegmentResult:
    """One segment's harvest, comfort and road holding."""

    label: str
    kind: str  #: "iso", "profile" or "speed-trace"
    method: str  #: "spectral" (exact stationary statistics) or "time-domain" (exact stepping, ledger)
    distance_m: float
    duration_s: float
    corner_energy_j: dict[str, float]  #: ∫ c_e ṡ² dt per corner [J]
    tire_load_ratio_rms: dict[str, float]  #: RMS dynamic tire load / static load per corner [-]
    body_acceleration_wk_rms: float | None  #: ISO 2631-1 Wk RMS at the centre of gravity [m/s²]
    description: str = ""
    #: energy into each corner's store [J] (a vehicle with a harvesting chain; None without)
    stored_energy_j: dict[str, float] | None = None

    @property
    def energy_j(self) -> float:
        return float(sum(self.corner_energy_j.values()))


def _summary(distance_m, duration_s, corner_j, ratio, wk, consumption, stored_j=None) -> dict[str, Any]:
    e_wh = sum(corner_j.values()) / J_PER_WH
    km = distance_m / 1000.0
    d: dict[str, Any] = {
        "distance_km": km,
        "duration_s": duration_s,
        "energy_wh": e_wh,
        "wh_per_100km": 100.0 * e_wh / km if km > 0 else 0.0,
        "mean_power_w": e_wh * J_PER_WH / duration_s if duration_s > 0 else 0.0,
        "body_acceleration_wk_rms": wk,
        "tire_load_rms_ratio_max": max(ratio.values()),
    }
    if consumption is not None:
        d["consumption_share"] = e_wh / (consumption * km) if km > 0 else 0.0
    if stored_j is not None:  # at the batteries (the harvesting chain at every corner, theory §3.6)
        s_wh = sum(stored_j.values()) / J_PER_WH
        d["energy_stored_wh"] = s_wh
        d["stored_wh_per_100km"] = 100.0 * s_wh / km if km > 0 else 0.0
    d["corners"] = {
        c: {
            "energy_wh": corner_j[c] / J_PER_WH,
            "mean_power_w": corner_j[c] / duration_s if duration_s > 0 else 0.0,
            "tire_load_rms_ratio": ratio[c],
            **({"energy_stored_wh": stored_j[c] / J_PER_WH} if stored_j is not None else {}),
        }
        for c in corner_j
    }
    return d


@dataclass(frozen=True)
class RouteResult:
    """A route's harvest per segment and in total.

    Totals: energies and distances add; the mean power is the total energy over the total duration; the
    comfort and each corner's tire-load ratio are the duration-weighted RMS over the segments,
    ``√(Σ σ_i² T_i / Σ T_i)`` (the RMS over the whole route); ``tire_load_rms_ratio_max`` is the largest
    corner's.
    """

    title: str
    model: str  #: "full", "half" or "quarter"
    segments: tuple[SegmentResult, ...]
    consumption_wh_per_km: float | None = None
    label: str = ""
    notes: tuple[str, ...] = field(default=())

    @property
    def corners(self) -> tuple[str, ...]:
        return tuple(self.segments[0].corner_energy_j)

    @property
    def distance_m(self) -> float:
        return float(sum(s.distance_m for s in self.segments))

    @property
    def duration_s(self) -> float:
        return float(sum(s.duration_s for s in self.segments))

    @property
    def energy_wh(self) -> float:
        return float(sum(s.energy_j for s in self.segments)) / J_PER_WH

    def corner_energy_wh(self) -> dict[str, float]:
        return {c: sum(s.corner_energy_j[c] for s in self.segments) / J_PER_WH for c in self.corners}

    def _weighted_rms(self, values) -> float | None:
        pairs = list(zip(values, (s.duration_s for s in self.segments)))
        if any(v is None for v, _ in pairs):
            return None
        T = sum(t for _, t in pairs)
        return float(math.sqrt(sum(v * v * t for v, t in pairs) / T)) if T > 0 else 0.0

    def to_dict(self) -> dict[str, Any]:
        """The CLI's JSON: totals (``distance_km``, ``duration_s``, ``energy_wh``, ``wh_per_100km``,
        ``mean_power_w``, ``body_acceleration_wk_rms``, ``tire_load_rms_ratio_max``, ``consumption_share`` when
        a consumption is given, ``corners``) and ``segments`` with the same keys per segment."""
        ratio = {c: self._weighted_rms([s.tire_load_ratio_rms[c] for s in self.segments]) or 0.0 for c in self.corners}
        total_j = {c: sum(s.corner_energy_j[c] for s in self.segments) for c in self.corners}
        wk = self._weighted_rms([s.body_acceleration_wk_rms for s in self.segments])
        stored = None
        if all(s.stored_energy_j is not None for s in self.segments):
            stored = {
                c: float(sum(s.stored_energy_j[c] for s in self.segments))  # type: ignore[index,misc]
                for c in self.corners
            }
        d: dict[str, Any] = {"title": self.title, "model": self.model, "segment_count": len(self.segments)}
        d.update(_summary(self.distance_m, self.duration_s, total_j, ratio, wk, self.consumption_wh_per_km, stored))
        d["segments"] = [
            {
                "label": s.label,
                "kind": s.kind,
                "method": s.method,
                **_summary(
                    s.distance_m,
                    s.duration_s,
                    s.corner_energy_j,
                    s.tire_load_ratio_rms,
                    s.body_acceleration_wk_rms,
                    self.consumption_wh_per_km,
                    s.stored_energy_j,
                ),
            }
            for s in self.segments
        ]
        return d

    def to_dataframe(self):
        """One row per segment: ``label``, ``kind``, ``method``, ``distance_km``, ``duration_s``, ``energy_wh``,
        ``wh_per_100km``, ``mean_power_w``, ``body_acceleration_wk_rms_m_s2``, ``tire_load_rms_ratio_max``,
        ``consumption_share`` (with a consumption), and per corner ``energy_<corner>_wh``,
        ``tire_load_rms_ratio_<corner>``."""
        import pandas as pd

        rows = []
        for s in self.to_dict()["segments"]:
            row = {k: s[k] for k in ("label", "kind", "method")}
            row[column_name("distance", "km")] = s["distance_km"]
            row[column_name("duration", "s")] = s["duration_s"]
            row[column_name("energy", "Wh")] = s["energy_wh"]
            row["wh_per_100km"] = s["wh_per_100km"]
            row[column_name("mean_power", "W")] = s["mean_power_w"]
            row[column_name("body_acceleration_wk_rms", "m/s²")] = s["body_acceleration_wk_rms"]
            row["tire_load_rms_ratio_max"] = s["tire_load_rms_ratio_max"]
            if "consumption_share" in s:
                row["consumption_share"] = s["consumption_share"]
            if "energy_stored_wh" in s:
                row[column_name("energy_stored", "Wh")] = s["energy_stored_wh"]
                row["stored_wh_per_100km"] = s["stored_wh_per_100km"]
            for c, v in s["corners"].items():
                row[column_name(f"energy_{c}", "Wh")] = v["energy_wh"]
                row[f"tire_load_rms_ratio_{c}"] = v["tire_load_rms_ratio"]
            rows.append(row)
        return pd.DataFrame(rows)


# ----------------------------------------------------------------------------- evaluation
def _static_loads(model) -> dict[str, float]:
    if isinstance(model, Vehicle):
        return dict(zip(model.corners, (float(x) for x in static_corner_loads(model))))
    p = model.params
    return {"quarter_car": float((p.m_s + p.m_u) * G_ACC)}


#: acceleration or braking [m/s²] beyond which a speed trace is not a road vehicle's (≈ 1.5 g; hard braking ≈ 1 g)
MAX_PLAUSIBLE_ACCELERATION_M_S2 = 15.0


def _check_trace_acceleration(seg: TraceSegment) -> None:
    """Warn when the trace's speed changes faster than a road vehicle can (times in ms, speeds in km/h?)."""
    a = float(np.max(np.abs(np.diff(seg.speed_m_s) / np.diff(seg.time_s))))
    if a > MAX_PLAUSIBLE_ACCELERATION_M_S2:
        plausibility(
            f"the speed trace accelerates or brakes at up to {a:.4g} m/s² ({a / G_ACC:.3g} g), beyond a road "
            f"vehicle's (> {MAX_PLAUSIBLE_ACCELERATION_M_S2:g} m/s²): are its times in seconds and speeds in m/s?"
        )


@contextlib.contextmanager
def _segment_warnings(label: str):
    """Re-emit the plausibility warnings raised inside with the segment's label in front (other warnings pass)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PlausibilityWarning)
        yield
    for w in caught:
        if issubclass(w.category, PlausibilityWarning):
            plausibility(f"route segment '{label}': {strip_design(str(w.message))}")
        else:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


@contextlib.contextmanager
def _segment_errors(label: str):
    """Name the segment in a refusal raised inside."""
    try:
        yield
    except SettingsError as e:
        raise SettingsError(f"route segment '{label}': {e}") from None


def _has_chain(model) -> bool:
    """Whether the model carries a harvesting chain at its corners (a vehicle preset with ``[electrical]``)."""
    return isinstance(model, Vehicle) and model.electrical is not None


def _chain_control(model: Vehicle) -> dict:
    """Each corner's constant reference: its ``c_e`` at the damper (the damping the linear analyses give it)."""
    from regensus.harvesting.references import ConstantDamping

    return {c: ConstantDamping(model.params.corner(c[0]).em_damping) for c in model.corners}


def chain_iso_run(model: Vehicle, road, duration_s: float = CHAIN_ISO_RUN_S):
    """The averaged chain at every corner under each corner's constant reference (its ``c_e``) on a stationary
    road: :func:`~regensus.harvesting.corners_chain.simulate_vehicle_chain` (through
    :func:`regensus.simulation.simulate`) for ``duration_s``, run longer while a corner's steady-state window asks
    for it (a rough road lowers the damping the generators achieve, so the car's transient is slower), up to
    :data:`CHAIN_ISO_MAX_RUN_S`. Returns the last
    :class:`~regensus.harvesting.corners_chain.VehicleChainResult` (its ledger checked)."""
    r = _chain_run(model, road, duration_s)
    while True:
        late = [res.steady for res in r.corners.values() if res.steady is not None and not res.steady.ok]
        need = max((st.min_duration_s for st in late), default=0.0)
        if not late or any(st.fix for st in late) or not duration_s < need <= CHAIN_ISO_MAX_RUN_S:
            return r
        duration_s = need
        r = _chain_run(model, road, duration_s)


def _chain_run(model: Vehicle, road, duration_s: float):
    """The chain at every corner under each corner's constant reference (:func:`_chain_control`) through
    :func:`regensus.simulation.simulate` (engine ``vehicle-chain``): its
    :class:`~regensus.harvesting.corners_chain.VehicleChainResult`."""
    from regensus.simulation import simulate

    return simulate(model, road, duration_s, control=_chain_control(model)).result


def _chain_stored(model: Vehicle, road, duration_s: float, window_s: float | None = None) -> dict[str, float]:
    """Energy into each corner's store [J]: the chain's ledger over the run, or (``window_s``: a stationary ISO
    segment's duration) the window's mean power at the stores times it (:func:`chain_iso_run`)."""
    if window_s is None:
        return _chain_run(model, road, duration_s).corner_energy_stored_j()
    r = chain_iso_run(model, road, duration_s)
    return {c: r.emds[c] * res.power_stored_w * window_s for c, res in r.corners.items()}


def _run_iso(model, seg: IsoSegment, static: dict[str, float], seed: int = 0) -> SegmentResult:
    T = seg.length_m / seg.speed_m_s
    if isinstance(model, Vehicle):
        s = vehicle_random_road_statistics(model, seg.road_class, seg.speed_m_s, seg.tracks)
        # the warnings of a Gaussian response, as ``random`` gives them (the quarter car's come with its statistics)
        what = f"ISO 8608 class {seg.road_class} at {seg.speed_m_s:g} m/s"
        check_speed(seg.speed_m_s, what)
        check_gaussian_response(
            what,
            {c: s.corners[c]["tire_load_rms"] for c in model.corners},
            static,
            {c: s.corners[c]["suspension_stroke_rms"] for c in model.corners},
        )
        energy = {c: s.corners[c]["power_motor_w"] * T for c in model.corners}
        ratio = {c: s.corners[c]["tire_load_rms"] / static[c] for c in model.corners}
        wk = s.body_acceleration_wk_rms
    else:
        q = random_road_statistics(model.params, seg.road_class, seg.speed_m_s)
        energy = {"quarter_car": q.power_motor_w * T}
        ratio = {"quarter_car": q.tire_load_rms / static["quarter_car"]}
        wk = q.body_acceleration_wk_rms
    desc = f"ISO 8608 class {seg.road_class} at {seg.speed_m_s:.4g} m/s, {seg.tracks} tracks"
    stored = None
    if _has_chain(model):
        road = TwoTrackISORoad(seg.road_class, seg.speed_m_s, seg.tracks, None, seed)
        stored = _chain_stored(model, road, CHAIN_ISO_RUN_S, T)
    return SegmentResult(seg.label, seg.kind, "spectral", seg.length_m, T, energy, ratio, float(wk), desc, stored)


def _corner_columns(model, front_l, front_r, rear_l, rear_r) -> np.ndarray:
    """The road under each corner, ``(N, n_c)`` in the model's corner order: the full car's four, the half car
    the mean of each axle's tracks (:func:`~regensus.mechanics.vehicle_time.corners_from_tracks`), the quarter
    car the left track."""
    if isinstance(model, Vehicle):
        return corners_from_tracks(model, np.column_stack([front_l, front_r, rear_l, rear_r]))
    return np.ascontiguousarray(front_l)


def _wheelbase(model) -> float:
    return float(model.params.wheelbase) if isinstance(model, Vehicle) else 0.0


def _require_run_memory(model, n: int, what: str) -> None:
    per = bytes_per_sample(model) if isinstance(model, Vehicle) else 400
    require_memory(float(n) * (per + 8 * 6), what, "lower the route's sample_rate_hz or split the segment")


def _simulate(model, t, road, static, seg, desc) -> SegmentResult:
    fs = (t.size - 1) / (t[-1] - t[0])
    if isinstance(model, Vehicle):
        r = simulate_vehicle_samples(model, t, road, road_description=desc)
        energy = {c: float(r.ledger.dissipated_motor_j[i]) for i, c in enumerate(model.corners)}
        ratio = {c: r.rms(f"tire_load_{c}") / static[c] for c in model.corners}
        acc = "heave_acceleration"
    else:
        r = simulate_samples(model, t, road, road_description=desc)  # type: ignore[assignment]
        energy = {"quarter_car": float(r.energy.dissipated_motor_j)}  # type: ignore[attr-defined]
        ratio = {"quarter_car": r.rms("tire_load") / static["quarter_car"]}
        acc = "body_acceleration"
    wk = float(weighted_rms(t, r[acc], "Wk")) if fs >= MIN_SAMPLE_RATE_HZ else None
    stored = None
    if _has_chain(model):  # the chain on the same road under each wheel, linear between the samples
        from regensus.harvesting.corners_chain import CornerRoads

        stored = _chain_stored(model, CornerRoads(t, road, desc), float(t[-1] - t[0]))
    return SegmentResult(
        seg.label, seg.kind, "time-domain", seg.length_m, float(t[-1] - t[0]), energy, ratio, wk, desc, stored
    )


#: how a route's time step is set, named by the sample-rate refusal and warning
ROUTE_RATE_OPTION = "sample_rate_hz at the top of the route file"


def _check_rate(model, fs: float, max_frequency_hz: float, what: str) -> None:
    """The shared sample-rate check (:func:`~regensus.roads.checks.check_sample_rate`) of a time-domain segment:
    refused below twice the road's highest frequency, a warning when the first-order hold loses more than 1 % of
    the power near the wheel hop."""
    option = ROUTE_RATE_OPTION
    if 2.0 * max_frequency_hz > MAX_ROUTE_RATE_HZ:
        option += (
            f" (at most {MAX_ROUTE_RATE_HZ:g} Hz: beyond, resample the profile to a coarser spacing or lower the speed)"
        )
    check_sample_rate(fs, max_frequency_hz, what, option, key_frequency_hz=wheel_hop_frequency_hz(model))


def _run_profile(model, seg: ProfileSegment, fs: float, static) -> SegmentResult:
    d, h = seg.distance_m, seg.heights_m
    if not isinstance(model, Vehicle) and not np.array_equal(h[:, 0], h[:, 1]):  # the right track was dropped
        raise SettingsError(
            "the profile's left and right tracks differ, and a quarter car runs on one track: give the profile as "
            "distance, height (the track to run on), as simulate takes it, or choose a vehicle preset "
            "(generic_sedan, generic_sedan_emd)"
        )
    T = seg.length_m / seg.speed_m_s
    # the bounds and the plausibility of simulate's profiles: half the largest peak-to-peak height of a track
    amplitude = 0.5 * float(np.max(np.ptp(h, axis=0)))
    check_number("half the peak-to-peak height of the profile", amplitude, unit="m", hi=MAX_AMPLITUDE_M)
    check_road_amplitude(amplitude, "the profile")
    # the profile's points carry content up to u / (2 min Δd), their Nyquist limit at speed u (as simulate's Profile)
    fmax = seg.speed_m_s / (2.0 * float(np.min(np.diff(d))))
    _check_rate(model, fs, fmax, f"the profile at {seg.speed_m_s:.4g} m/s, spacing down to {np.min(np.diff(d)):.4g} m")
    n = int(math.floor(T * fs)) + 1
    if n < 3:
        raise SettingsError(
            f"the profile is crossed in {T:.3g} s, fewer than 3 samples at {fs:g} Hz: raise sample_rate_hz"
        )
    _require_run_memory(model, n, f"the profile segment ({n} samples)")
    t = np.arange(n) / fs
    x = d[0] + seg.speed_m_s * t
    xr = x - _wheelbase(model)  # np.interp holds the first heights before the profile: a level lead-in
    road = _corner_columns(
        model, np.interp(x, d, h[:, 0]), np.interp(x, d, h[:, 1]), np.interp(xr, d, h[:, 0]), np.interp(xr, d, h[:, 1])
    )
    desc = f"profile ({d.size} points, {seg.length_m:.4g} m) at {seg.speed_m_s:.4g} m/s"
    return _simulate(model, t, road, static, seg, desc)


def trace_positions(time_s: np.ndarray, speed_m_s: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Front-axle position ``x(t) = ∫ u dt`` [m] on the grid ``t`` [s] (trapezoid over the grid, with ``u``
    linear between the trace's points)."""
    u = np.interp(t, time_s, speed_m_s)
    x = np.empty_like(t)
    x[0] = 0.0
    np.cumsum(0.5 * (u[1:] + u[:-1]) * np.diff(t), out=x[1:])
    return x


def _run_trace(model, seg: TraceSegment, fs: float, static, width: float) -> SegmentResult:
    t0, t1 = float(seg.time_s[0]), float(seg.time_s[-1])
    u_max = float(np.max(seg.speed_m_s))
    _check_rate(
        model, fs, ISO_BAND[1] * u_max, f"the ISO 8608 band (to {ISO_BAND[1]:g} cycles/m) at up to {u_max:.4g} m/s"
    )
    n = int(math.floor((t1 - t0) * fs)) + 1
    if n < 3:
        raise SettingsError(f"the trace lasts {t1 - t0:.3g} s, fewer than 3 samples at {fs:g} Hz: raise sample_rate_hz")
    L = _wheelbase(model)
    length = seg.length_m
    m = int(math.ceil(max(length, MIN_SYNTHESIS_LENGTH_M) / SPATIAL_STEP_M)) + 2
    _require_run_memory(model, n, f"the speed-trace segment ({n} samples)")
    require_memory(
        float(m + L / SPATIAL_STEP_M) * SYNTHESIS_BYTES_PER_POINT,
        f"the road of the speed-trace segment ({length / 1000:.4g} km at {SPATIAL_STEP_M} m)",
        "split the trace into shorter segments",
    )
    t = t0 + np.arange(n) / fs
    x = trace_positions(seg.time_s, seg.speed_m_s, t)
    xg = np.arange(m) * SPATIAL_STEP_M
    # synthesis in space: a road at 1 m/s has its temporal spectrum in cycles/m, its delay in metres
    road_xy = TwoTrackISORoad(seg.road_class, 1.0, seg.tracks, width, seg.seed).sample_corners(xg, L)
    cols = [np.interp(x, xg, road_xy[:, j]) for j in range(4)]  # rear columns are x − L on the record
    road = _corner_columns(model, *cols)
    desc = f"speed trace ({seg.time_s.size} points, {length:.4g} m) on ISO 8608 class {seg.road_class}"
    return _simulate(model, t, road, static, seg, desc)


def run_route(route: Route, model) -> RouteResult:
    """Harvested energy, comfort and road holding of a vehicle or quarter car over a route.

    Parameters
    ----------
    route : Route
        The segments (:func:`read_route`, or built from :class:`IsoSegment`, :class:`ProfileSegment`,
        :class:`TraceSegment`).
    model : Vehicle or QuarterCar
        A half or full car (corners ``f, r`` or ``fl, fr, rl, rr``) or a quarter car (one corner,
        ``quarter_car``, on the left track).

    Returns
    -------
    RouteResult
        Per segment and in total: distance [km], duration [s], harvested energy ``∫ c_e ṡ² dt`` per corner and
        summed [Wh], Wh/100 km, mean power [W], ISO 2631-1 Wk comfort [m/s²], road holding (RMS dynamic tire
        load over static load) and the share of the stated consumption.

    Raises
    ------
    ParameterError
        For a model that is neither a Vehicle nor a QuarterCar.
    SettingsError
        For a route that is not a :class:`Route`, or a time-domain segment beyond the memory available
        (refused before allocating).
    ResultCheckError
        When a time-domain run fails its ledger check.

    Notes
    -----
    ISO segments use the exact stationary spectral statistics, ``E = P̄ L / u`` (no sampling noise, no cost
    growing with length); profile and speed-trace segments are stepped exactly at ``route.sample_rate_hz``
    from rest in static equilibrium, so each segment starts its transient afresh (theory §9.6).

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §9.6.
    """
    if not isinstance(model, Vehicle | QuarterCar):
        raise ParameterError(
            f"model must be a Vehicle or a QuarterCar, got {type(model).__name__}; build one with "
            "Vehicle.from_preset(name) or QuarterCar.from_preset(name)"
        )
    if not isinstance(route, Route):
        raise SettingsError(f"route must be a Route (read one with read_route(path)), got {type(route).__name__}")
    if isinstance(model, QuarterCar) and (
        route.tracks_given or any(getattr(s, "tracks", "isotropic") != "isotropic" for s in route.segments)
    ):
        raise SettingsError(
            "the route sets tracks (the coherence of the left and right tracks), which a quarter car (one track) "
            "does not read: drop tracks or choose a vehicle preset (generic_sedan, generic_sedan_emd)"
        )
    static = _static_loads(model)
    kind: str
    if isinstance(model, Vehicle):
        p = model.params
        width = 0.5 * (p.w_f + p.w_r)
        kind = model.model
    else:
        width, kind = 1.5, "quarter"
    out = []
    for i, seg in enumerate(route.segments):
        label = seg.label or f"segment {i + 1}"
        with _segment_warnings(label), _segment_errors(label):
            if isinstance(seg, IsoSegment):
                out.append(_run_iso(model, seg, static, route.seed + i))
            elif isinstance(seg, ProfileSegment):
                check_speed(seg.speed_m_s, seg.kind + " segment")
                out.append(_run_profile(model, seg, route.sample_rate_hz, static))
            else:
                check_speed(float(np.max(seg.speed_m_s)), "the speed trace's top speed")
                _check_trace_acceleration(seg)
                out.append(_run_trace(model, seg, route.sample_rate_hz, static, width))
    return RouteResult(route.title, kind, tuple(out), route.consumption_wh_per_km, getattr(model, "label", "") or "")


__all__ = [
    "TRACK_MODELS",
    "IsoSegment",
    "ProfileSegment",
    "Route",
    "RouteResult",
    "SegmentResult",
    "TraceSegment",
    "read_columns",
    "chain_iso_run",
    "read_route",
    "run_route",
    "trace_positions",
]
