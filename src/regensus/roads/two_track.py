"""Two-track roads: the left and right wheel tracks of one ISO 8608 road and their coherence (theory §9.2).

Both tracks have the ISO 8608 displacement PSD ``G_d(n)``. Their cross-PSD is
``G_LR(n) = γ(n) G_d(n)`` with the coherence function ``γ`` of the chosen model:

* ``"isotropic"``: a homogeneous, isotropic road surface of waviness 2, for which
  ``γ(n) = ζ K_1(ζ)``, ``ζ = 2π n w`` (``w`` the track width, ``K_1`` the modified
  Bessel function of the second kind of order 1); ``γ → 1`` as ``n w → 0`` (long
  waves lift both wheels) and ``→ 0`` for short waves;
* ``"identical"``: ``γ = 1`` (both tracks the same profile: no roll input);
* ``"independent"``: ``γ = 0``.

The rear wheels follow the front wheels' tracks delayed by ``τ = (l_f + l_r) / u``. Every road given in space
(a speed) reaches a vehicle in this form (:func:`as_two_track`): an ISO 8608 road, a measured profile of one or
two tracks, an OpenCRG surface, a bump or pothole across the lane (:class:`OneTrackRoad`). A road given in
time (sine, chirp, stepped sine) has no speed and so no wheelbase delay: :func:`as_two_track` returns None and
the vehicle runs it under every wheel in phase (a four-post rig, theory §9.2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import scipy.fft

from regensus.errors import InputFileError, SettingsError
from regensus.files import numeric_csv_columns, read_numeric_csv
from regensus.roads.base import Road
from regensus.roads.checks import (
    EDGE_RTOL,
    GRID_RTOL,
    MAX_AMPLITUDE_M,
    MAX_SPEED_M_S,
    check_array,
    check_number,
    check_times,
    check_window,
)
from regensus.roads.deterministic import Bump
from regensus.roads.iso8608 import (
    ISO_BAND,
    ISOBandRoad,
    band_bins,
    grid_deviation,
    iso8608_psd_temporal,
    synthesis_length,
)
from regensus.roads.profile import Profile, profile_arrays

Tracks = Literal["isotropic", "identical", "independent"]
TRACK_MODELS: tuple[str, ...] = ("isotropic", "identical", "independent")


def check_tracks(tracks) -> str:
    """``tracks`` if it names a coherence model; else :class:`SettingsError` listing them."""
    if not isinstance(tracks, str) or tracks.lower() not in TRACK_MODELS:
        raise SettingsError(f"tracks must be one of {', '.join(TRACK_MODELS)}, got {tracks!r}")
    return tracks.lower()


def track_coherence(n_cycles_per_m, track_width_m: float, tracks: str = "isotropic") -> np.ndarray:
    """Coherence function ``γ(n) = G_LR(n) / G_d(n)`` of the left and right tracks [-].

    Parameters
    ----------
    n_cycles_per_m : array_like
        Spatial frequency ``n`` [cycles/m], >= 0.
    track_width_m : float
        Distance ``w`` between the tracks [m], > 0.
    tracks : {"isotropic", "identical", "independent"}
        Coherence model.

    Returns
    -------
    numpy.ndarray
        ``γ`` in [0, 1], the shape of ``n_cycles_per_m``: ``ζ K_1(ζ)`` with ``ζ = 2π n w`` (isotropic; 1 at
        ``n = 0``), 1 (identical) or 0 (independent).

    Raises
    ------
    SettingsError
        For an unknown model, a negative or non-finite frequency, or a width that is not > 0.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §9.2.
    """
    tracks = check_tracks(tracks)
    n = check_array("spatial frequency", n_cycles_per_m, lo=0.0, unit="cycles/m")
    w = check_number("track width", track_width_m, lo=0.0, strict=True, unit="m")
    if tracks == "identical":
        return np.ones_like(n)
    if tracks == "independent":
        return np.zeros_like(n)
    from scipy.special import k1

    zeta = 2.0 * np.pi * n * w
    with np.errstate(all="ignore"):
        g = zeta * k1(zeta)
    return np.where(zeta > 0, np.where(np.isfinite(g), g, 0.0), 1.0)


# --------------------------------------------------------------------------------------------- synthesis
#: Column order of :meth:`TwoTrackISORoad.sample_corners`: the left and right tracks under the front
#: axle, then the same tracks delayed by the wheelbase (the rear axle).
CORNER_COLUMNS: tuple[str, ...] = ("front_left", "front_right", "rear_left", "rear_right")


@dataclass(frozen=True)
class TwoTrackISORoad(ISOBandRoad):
    """Seeded two-track ISO 8608 road at constant speed: left and right tracks with a coherence (theory §9.2).

    Both tracks have the ISO 8608 PSD of ``road_class`` over ``band``; their coherence is
    :func:`track_coherence` at ``track_width_m``. As a :class:`~regensus.roads.Road` it is its left
    track (:meth:`sample`); :meth:`sample_tracks` gives both, :meth:`sample_corners` both at the front
    axle and delayed by the wheelbase at the rear.

    Parameters
    ----------
    road_class : str
        ISO 8608 class ``"A"`` … ``"H"`` (lower case accepted).
    speed : float
        Speed ``u`` [m/s], > 0.
    tracks : {"isotropic", "identical", "independent"}, default "isotropic"
        Coherence model of the left and right tracks.
    track_width_m : float, optional
        Distance ``w`` between the tracks [m], > 0. Default: given when sampling (the vehicle's track).
    seed : int, default 0
        Seed (>= 0): the left track's phases are those of ``ISO8608Road(road_class, speed, seed)``, the right
        track's independent part comes from a second stream.
    band : tuple of float, default ISO_BAND
        Spatial band ``(n1, n2)`` [cycles/m].

    Notes
    -----
    Harmonic superposition per FFT bin ``k`` on a period of ``M`` samples (a fast length covering the
    record and the delay): left ``A_k e^{iφ_k}``, right ``A_k (γ_k e^{iφ_k} + √(1 − γ_k²) e^{iψ_k})`` with
    ``A_k = √(2 G_d(f_k) Δf)``, ``γ_k = γ(f_k / u)``, ``φ, ψ`` independent uniform phases; the expected
    cross-PSD is ``γ G_d`` and each track's PSD ``G_d``. A track delayed by ``τ`` is the same sum with
    ``φ_k → φ_k − 2π f_k τ``: exact for any ``τ`` (not only whole samples), ``x(t − τ)`` of the periodic record.
    """

    road_class: str
    speed: float
    tracks: str = "isotropic"
    track_width_m: float | None = None
    seed: int = 0
    band: tuple[float, float] = ISO_BAND

    def __post_init__(self):
        self.check_iso_fields("TwoTrackISORoad")
        object.__setattr__(self, "tracks", check_tracks(self.tracks))
        if self.track_width_m is not None:
            object.__setattr__(
                self, "track_width_m", check_number("track width", self.track_width_m, lo=0.0, strict=True, unit="m")
            )

    def sample(self, t) -> np.ndarray:
        """The left track x_g [m] on the uniform grid ``t`` [s]."""
        return self.sample_corners(t, None, 1.0 if self.track_width_m is None else None)[:, 0]

    def sample_tracks(self, t, track_width_m: float | None = None) -> np.ndarray:
        """Left and right tracks [m], shape ``(N, 2)``, on the uniform grid ``t`` [s] (``track_width_m`` [m]
        when the road has none)."""
        return self.sample_corners(t, None, track_width_m)[:, :2]

    def sample_corners(self, t, delay_s: float | None, track_width_m: float | None = None) -> np.ndarray:
        """Left and right tracks at the front and, delayed by ``delay_s`` [s], at the rear [m].

        Parameters
        ----------
        t : array_like
            Uniform, increasing times [s], at least 2.
        delay_s : float or None
            The rear axle's delay ``τ = (l_f + l_r) / u`` [s], >= 0; None for the front tracks only.
        track_width_m : float, optional
            Track width [m] when the road was built without one (ignored otherwise).

        Returns
        -------
        numpy.ndarray
            ``(N, 4)`` in :data:`CORNER_COLUMNS` order (``(N, 2)`` with ``delay_s`` None); rear ``= x(t − τ)``.

        Raises
        ------
        SettingsError
            For a grid that is not uniform and increasing, a band above the Nyquist frequency, a record
            without a bin in the band, a negative or non-finite delay, or no track width.
        """
        w = self.track_width_m if self.track_width_m is not None else track_width_m
        if w is None:
            raise SettingsError("the two-track road needs a track width: give track_width_m [m] (> 0)")
        w = check_number("track width", w, lo=0.0, strict=True, unit="m")
        tau = 0.0 if delay_s is None else check_number("rear-axle delay", delay_s, lo=0.0, unit="s")
        t = check_times(t)
        if t.ndim != 1 or t.size < 2:
            raise SettingsError("two-track synthesis needs a 1-D uniform time grid of at least 2 samples")
        n = t.size
        dt = (t[-1] - t[0]) / (n - 1)
        tol = GRID_RTOL * dt + 16 * np.finfo(float).eps * max(abs(t[0]), abs(t[-1]))
        if not dt > 0 or grid_deviation(t, dt) > tol:
            raise SettingsError(
                "two-track synthesis needs a uniform, increasing time grid (FFT); use t = t0 + np.arange(N) * dt"
            )
        u = self.speed
        f_lo, f_hi = self.band[0] * u, self.band[1] * u
        if f_hi > 0.5 / dt * (1 + EDGE_RTOL):
            raise SettingsError(
                f"ISO 8608 band top n2 u = {f_hi:.4g} Hz is above the Nyquist frequency {0.5 / dt:.4g} Hz: "
                f"use a sample rate of at least {2 * f_hi:.4g} Hz or lower the band's n2"
            )
        # the period covers the record and the delay: the rear sees road the front never repeats
        m = synthesis_length(n + math.ceil(tau / dt))
        df = 1.0 / (m * dt)
        k_lo, k_hi = band_bins(f_lo * (1 - EDGE_RTOL), f_hi * (1 + EDGE_RTOL), df, (m - 1) // 2)
        if k_hi < k_lo:
            raise SettingsError(
                f"the record ({n * dt:.4g} s) has no frequency bin in the ISO band {f_lo:.4g}-{f_hi:.4g} Hz; "
                "use a longer record"
            )
        f = np.arange(k_lo, k_hi + 1) * df
        phase = np.random.default_rng(self.seed).uniform(0.0, 2.0 * np.pi, k_hi + 1)[k_lo:]
        phase_ind = np.random.default_rng((self.seed, 1)).uniform(0.0, 2.0 * np.pi, k_hi + 1)[k_lo:]
        amp = 0.5 * m * np.sqrt(2.0 * iso8608_psd_temporal(f, self.road_class, u) * df)
        gamma = track_coherence(f / u, w, self.tracks)
        left = amp * np.exp(1j * phase)
        right = amp * (gamma * np.exp(1j * phase) + np.sqrt(np.clip(1.0 - gamma**2, 0.0, 1.0)) * np.exp(1j * phase_ind))
        spectra = [left, right]
        if delay_s is not None:
            shift = np.exp(-2j * np.pi * f * tau)
            spectra += [left * shift, right * shift]
        out = np.empty((n, len(spectra)))
        spectrum = np.zeros(m // 2 + 1, dtype=complex)
        for j, s in enumerate(spectra):
            spectrum[k_lo : k_hi + 1] = s
            out[:, j] = scipy.fft.irfft(spectrum, n=m)[:n]
        return out

    def describe(self) -> str:
        band = "" if self.band == ISO_BAND else f", band {self.band[0]:g}-{self.band[1]:g} cycles/m"
        return f"two-track ISO 8608 class {self.road_class} at {self.speed:.4g} m/s, {self.tracks} tracks (seed {self.seed}){band}"


# ----------------------------------------------------------------------------- measured two-track profiles
#: largest CSV file (profile, speed trace) read into memory [bytes]
MAX_CSV_BYTES = 256 * 2**20


def read_csv_columns(path, kind: str, columns: tuple[int, ...], names: str) -> np.ndarray:
    """Numeric CSV columns as ``(N, k)``, ``k`` one of ``columns``, ``N >= 2``.

    By the rules of :func:`regensus.files.read_numeric_csv` (UTF-8 with or without a byte-order mark; comma,
    semicolon or whitespace separated; ``#`` starts a comment; a first line without numbers is a header);
    every data row has the same number of columns.

    Parameters
    ----------
    path : str or Path
        The CSV file.
    kind : str
        What the file is, for messages (``"road profile"``).
    columns : tuple of int
        The accepted column counts.
    names : str
        The columns' names and units, for messages.

    Raises
    ------
    InputFileError
        In one line, never echoing the file's content: a missing, unreadable, non-text or oversized file
        (more than :data:`MAX_CSV_BYTES`), a row that does not parse, a column count not in ``columns``, or
        fewer than 2 data rows.
    """
    return read_numeric_csv(path, kind, columns, names, MAX_CSV_BYTES).data


def csv_column_count(path) -> int | None:
    """The number of columns of the first data row of a CSV file (after comments and a header line), or
    None when the file cannot be read or has no numeric row (the reader then says why)."""
    return numeric_csv_columns(path, MAX_CSV_BYTES)


@dataclass(frozen=True, eq=False)
class TwoTrackProfile(Road):
    """A measured two-track road profile crossed at constant speed (theory §9.2).

    The left and right wheel tracks ``left(d)``, ``right(d)`` [m] at distances ``d`` [m] (strictly
    increasing), interpolated linearly; the front wheels are at ``d = d_0 + u t``, the rear wheels follow at
    ``d - L`` (``L`` the wheelbase), holding the first heights before the profile starts (a level lead-in).
    As a :class:`~regensus.roads.Road` it is its left track (:meth:`sample`).

    Parameters
    ----------
    distance : array_like
        Distance along the road [m], 1-D, strictly increasing, at least 2 points.
    left, right : array_like
        Heights of the left and right tracks [m], same length as ``distance``, finite.
    speed : float
        Speed ``u`` [m/s], > 0.
    source : str, optional
        Names the data in reports.

    Raises
    ------
    SettingsError
        For arrays that are not numeric, 1-D of one length >= 2, finite, or a distance that is not strictly
        increasing; a speed that is not > 0.
    """

    distance: np.ndarray
    left: np.ndarray
    right: np.ndarray
    speed: float
    source: str = field(default="")

    def __post_init__(self):
        d, hl = profile_arrays(self.distance, self.left)
        _, hr = profile_arrays(d, self.right)
        object.__setattr__(self, "distance", d)
        object.__setattr__(self, "left", hl)
        object.__setattr__(self, "right", hr)
        object.__setattr__(self, "speed", check_number("profile speed", self.speed, lo=0.0, strict=True, unit="m/s"))

    @classmethod
    def from_csv(cls, path, speed: float) -> TwoTrackProfile:
        """Read a profile CSV: three columns distance [m], left [m], right [m] (two columns distance, height
        give identical tracks), by the rules of :func:`read_csv_columns`.

        Raises
        ------
        InputFileError
            As :func:`read_csv_columns`, and for a distance that is not strictly increasing or a non-finite
            value (naming the data row).
        """
        speed = check_number("profile speed", speed, lo=0.0, strict=True, unit="m/s")
        data = read_csv_columns(path, "road profile", (2, 3), "distance [m], left [m], right [m] or distance, height")
        right = data[:, 2] if data.shape[1] == 3 else data[:, 1]
        try:
            return cls(data[:, 0], data[:, 1], right, speed, source=str(path))
        except SettingsError as exc:
            raise InputFileError(f"road profile '{path}': {exc} (data rows counted from 0)") from None

    @property
    def max_frequency(self) -> float:
        """Highest frequency the samples can carry at speed u [Hz]: ``u / (2 min Δd)`` (their Nyquist limit)."""
        return self.speed / (2.0 * float(np.min(np.diff(self.distance))))

    @property
    def amplitude_m(self) -> float:
        """Half the larger peak-to-peak height of the two tracks [m] (an elevation offset does not count)."""
        return 0.5 * max(float(np.ptp(self.left)), float(np.ptp(self.right)))

    def check_bounds(self) -> None:
        """The speed and the height variation (:attr:`amplitude_m`); :attr:`max_frequency` is the samples'
        Nyquist limit, not the road's content, so it is not bounded."""
        check_number(f"the speed of the {self.describe()}", self.speed, unit="m/s", hi=MAX_SPEED_M_S)
        check_number(
            f"half the peak-to-peak height of the {self.describe()}", self.amplitude_m, unit="m", hi=MAX_AMPLITUDE_M
        )

    @property
    def duration(self) -> float:
        """Time [s] at which the front wheels reach the profile's end, ``(d_end − d_0) / u``."""
        return float(self.distance[-1] - self.distance[0]) / self.speed

    def sample(self, t) -> np.ndarray:
        """The left track under the front wheels [m] at ``t`` [s]."""
        return self.sample_corners(t, None)[:, 0]

    def sample_tracks(self, t, track_width_m: float | None = None) -> np.ndarray:
        """Left and right tracks under the front wheels [m], ``(N, 2)``, at ``t`` [s] (``track_width_m`` is
        ignored: the profile's columns are the tracks)."""
        return self.sample_corners(t, None)

    def sample_corners(self, t, delay_s: float | None, track_width_m: float | None = None) -> np.ndarray:
        """Left and right tracks at the front and, delayed by ``delay_s`` [s], at the rear [m].

        Parameters
        ----------
        t : array_like
            Times [s] from 0, within the profile: ``u t <= d_end − d_0``.
        delay_s : float or None
            The rear axle's delay ``τ = L / u`` [s], >= 0; None for the front tracks only.
        track_width_m : float, optional
            Ignored (the profile's columns are the tracks); accepted for the interface of
            :meth:`TwoTrackISORoad.sample_corners`.

        Returns
        -------
        numpy.ndarray
            ``(N, 4)`` in :data:`CORNER_COLUMNS` order (``(N, 2)`` with ``delay_s`` None); rear
            ``= x(t − τ)``, the first heights before the profile.

        Raises
        ------
        SettingsError
            For times that are not finite, negative, or past the profile's end, or a negative delay.
        """
        t = check_window(
            check_times(t),
            0.0,
            self.duration,
            f"this profile ({self.distance[-1] - self.distance[0]:g} m at {self.speed:g} m/s)",
        )
        x = self.distance[0] + self.speed * t
        cols = [np.interp(x, self.distance, self.left), np.interp(x, self.distance, self.right)]
        if delay_s is not None:
            tau = check_number("rear-axle delay", delay_s, lo=0.0, unit="s")
            xr = x - self.speed * tau  # np.interp holds the first heights before the profile: a level lead-in
            cols += [np.interp(xr, self.distance, self.left), np.interp(xr, self.distance, self.right)]
        return np.column_stack(cols)

    def describe(self) -> str:
        src = f" {self.source}" if self.source else ""
        return (
            f"two-track profile{src} ({self.distance.size} points, {self.distance[0]:g}-{self.distance[-1]:g} m) "
            f"at {self.speed:.4g} m/s"
        )


# ----------------------------------------------------------------------------- one profile on both tracks
@dataclass(frozen=True)
class OneTrackRoad(Road):
    """A road given in space with one profile across the lane (both tracks), crossed at constant speed
    (theory §9.2): each axle meets it at its own time, the rear ``τ = L / u`` after the front.

    Parameters
    ----------
    road : Bump
        The profile under the front wheels, ``x(t)`` defined at every time (level road outside the bump),
        with its ``speed`` [m/s]; the rear wheels see ``x(t − τ)``.
    """

    road: Bump

    def __post_init__(self):
        if not isinstance(self.road, Bump):
            raise SettingsError(f"OneTrackRoad carries a Bump (bump or pothole), got {type(self.road).__name__}")

    @property
    def speed(self) -> float:
        return self.road.speed

    @property
    def amplitude_m(self) -> float | None:
        return self.road.amplitude_m

    @property
    def max_frequency(self) -> float | None:
        return self.road.max_frequency

    def check_bounds(self) -> None:
        self.road.check_bounds()

    def sample(self, t) -> np.ndarray:
        """The profile under the front wheels [m] at ``t`` [s]."""
        return self.road.sample(t)

    def sample_tracks(self, t, track_width_m: float | None = None) -> np.ndarray:
        """Left and right tracks under the front wheels [m], ``(N, 2)`` (the same profile)."""
        x = self.road.sample(t)
        return np.column_stack([x, x])

    def sample_corners(self, t, delay_s: float | None, track_width_m: float | None = None) -> np.ndarray:
        """Both tracks at the front and, delayed by ``delay_s`` [s] (>= 0), at the rear [m]: ``(N, 4)`` in
        :data:`CORNER_COLUMNS` order (``(N, 2)`` with ``delay_s`` None); rear ``= x(t − τ)``, level before the
        bump. ``track_width_m`` is ignored (one profile across the lane)."""
        x = self.road.sample(t)
        cols = [x, x]
        if delay_s is not None:
            tau = check_number("rear-axle delay", delay_s, lo=0.0, unit="s")
            xr = self.road.sample(check_times(t) - tau)
            cols += [xr, xr]
        return np.column_stack(cols)

    def describe(self) -> str:
        return f"{self.road.describe()}, both tracks"


#: the two-track road types: ``sample_corners(t, delay_s, track_width_m)`` and a ``speed`` [m/s]
TWO_TRACK_ROADS = (TwoTrackISORoad, TwoTrackProfile, OneTrackRoad)


def as_two_track(road: Road, tracks: str = "identical") -> TwoTrackISORoad | TwoTrackProfile | OneTrackRoad | None:
    """The road as a vehicle meets it: two tracks under the front axle, the rear delayed by the wheelbase.

    A two-track road is returned as it is; an :class:`~regensus.roads.ISO8608Road` becomes a
    :class:`TwoTrackISORoad` of the same class, speed, seed and band with coherence ``tracks``; a measured
    :class:`~regensus.roads.profile.Profile` becomes a :class:`TwoTrackProfile` with identical tracks (from its
    first point at ``t = 0``); a :class:`~regensus.roads.deterministic.Bump` (bump, pothole) a
    :class:`OneTrackRoad`. A road given in time (sine, chirp, stepped sine, any other) has no speed: None (the
    vehicle then drives every wheel in phase, a four-post rig; theory §9.2).
    """
    from regensus.roads.iso8608 import ISO8608Road

    if isinstance(road, TWO_TRACK_ROADS):
        return road
    if isinstance(road, ISO8608Road):
        return TwoTrackISORoad(road.road_class, road.speed, tracks, None, road.seed, road.band)
    if isinstance(road, Profile):
        return TwoTrackProfile(road.distance, road.height, road.height, road.speed, source=road.source)
    if isinstance(road, Bump):
        return OneTrackRoad(road)
    return None
