"""Road strings of the CLI (``sine:F:A``, ``iso:C:U[:SEED]``, …) → :class:`~regensus.roads.base.Road`."""

from __future__ import annotations

from regensus.errors import SettingsError
from regensus.roads.base import Road
from regensus.roads.deterministic import Bump, Chirp, Sine, SteppedSine
from regensus.roads.iso8608 import ISO8608Road
from regensus.roads.profile import Profile

FORMS = (
    "sine:FREQ_HZ:AMP_M[:PHASE_RAD], iso:CLASS:SPEED_M_S[:SEED], "
    "chirp:AMP_M:F0_HZ:F1_HZ:DURATION_S[:linear|logarithmic], bump:HEIGHT_M:LENGTH_M:SPEED_M_S[:START_S], "
    "pothole:DEPTH_M:LENGTH_M:SPEED_M_S[:START_S], csv:PATH:SPEED_M_S, stepped[:STEP_DURATION_S]; "
    "vehicle presets also crg:PATH:SPEED_M_S (an OpenCRG file); a SPEED in km/h carries the suffix kmh (60kmh)"
)


def _num(spec: str, name: str, text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise SettingsError(f"road spec {spec!r}: {name} {text!r} is not a number; accepted forms: {FORMS}") from None


def _speed(spec: str, text: str) -> float:
    """A road string's SPEED field [m/s]: a bare number in m/s or with the suffix kmh (``iso:C:60kmh``)."""
    from regensus.roads.checks import parse_speed

    return parse_speed(text.strip(), f"road spec {spec!r}: speed")


def parse_road(spec: str) -> Road:
    """Build a :class:`Road` from a CLI string (theory §2); the accepted forms are

    ``sine:FREQ_HZ:AMP_M[:PHASE]``, ``iso:CLASS:SPEED_M_S[:SEED]``,
    ``chirp:AMP:F0:F1:DURATION[:linear|logarithmic]``, ``bump:HEIGHT:LENGTH:SPEED[:START]``,
    ``pothole:DEPTH:LENGTH:SPEED[:START]`` (depth > 0 gives height −depth),
    ``csv:PATH:SPEED`` and ``stepped`` / ``stepped:STEP_DURATION``.
    """
    if not isinstance(spec, str) or not spec.strip():
        raise SettingsError(f"road spec must be a non-empty string, got {spec!r}; accepted forms: {FORMS}")
    spec = spec.strip()
    kind, _, rest = spec.partition(":")
    kind = kind.strip().lower()
    if kind == "csv":  # the path may itself contain ':'
        path, sep, speed = rest.rpartition(":")
        if not sep or not path.strip():
            raise SettingsError(f"road spec {spec!r}: expected csv:PATH:SPEED_M_S; accepted forms: {FORMS}")
        return Profile.from_csv(path.strip(), _speed(spec, speed))
    if kind == "crg":
        raise SettingsError(
            f"road spec {spec[:80]!r}: an OpenCRG road has two tracks: use it with a vehicle preset (e.g. --preset "
            "generic_sedan_emd), or give one track as csv:PATH:SPEED_M_S"
        )
    fields = [s.strip() for s in rest.split(":")] if rest else []
    arity = {"sine": (2, 3), "iso": (2, 3), "chirp": (4, 5), "bump": (3, 4), "pothole": (3, 4), "stepped": (0, 1)}
    if kind not in arity:
        raise SettingsError(f"unknown road kind {kind!r} in {spec!r}; accepted forms: {FORMS}")
    lo, hi = arity[kind]
    if not lo <= len(fields) <= hi:
        raise SettingsError(
            f"road spec {spec!r} has {len(fields)} field(s) after {kind!r}, expected "
            f"{lo}{'' if lo == hi else f' or {hi}'}; accepted forms: {FORMS}"
        )
    if kind == "sine":
        phase = _num(spec, "PHASE", fields[2]) if len(fields) > 2 else 0.0
        return Sine(amplitude=_num(spec, "AMP", fields[1]), frequency=_num(spec, "FREQ", fields[0]), phase=phase)
    if kind == "iso":
        seed = 0
        if len(fields) > 2:
            try:
                seed = int(fields[2])
            except ValueError:
                raise SettingsError(f"road spec {spec!r}: SEED {fields[2]!r} must be an integer >= 0") from None
        return ISO8608Road(fields[0], _speed(spec, fields[1]), seed=seed)
    if kind == "chirp":
        names = ("AMP", "F0", "F1", "DURATION")
        a, f0, f1, dur = (_num(spec, n, v) for n, v in zip(names, fields[:4], strict=True))
        return Chirp(a, f0, f1, dur, method=fields[4] if len(fields) > 4 else "linear")
    if kind in ("bump", "pothole"):
        names = ("HEIGHT" if kind == "bump" else "DEPTH", "LENGTH", "SPEED", "START")
        vals = [_speed(spec, v) if n == "SPEED" else _num(spec, n, v) for n, v in zip(names, fields)]
        if kind == "pothole":
            if not vals[0] > 0:
                raise SettingsError(
                    f"road spec {spec!r}: pothole DEPTH must be > 0 m (depth below the road); "
                    "use bump:HEIGHT:... for a raised bump"
                )
            vals[0] = -vals[0]
        return Bump(*vals)
    # stepped
    return SteppedSine.study_b_bench(_num(spec, "STEP_DURATION", fields[0])) if fields else SteppedSine.study_b_bench()


#: the road kinds whose ``--tracks`` coherence is read (the others carry their own tracks)
COHERENCE_KINDS = ("iso",)


def parse_vehicle_road(spec: str, tracks: str | None = None, track_width_m: float | None = None) -> Road:
    """The road a half or full car runs on, from a CLI string (theory §9.2): one description of the left and
    right tracks under the front axle, which the rear axle meets ``L / u`` later.

    ``iso:`` is a :class:`~regensus.roads.two_track.TwoTrackISORoad` of coherence ``tracks`` (default
    isotropic); ``csv:PATH:SPEED`` a :class:`~regensus.roads.two_track.TwoTrackProfile` (three columns
    distance, left, right; two columns give identical tracks); ``crg:PATH:SPEED`` an OpenCRG surface at
    ``track_width_m``; ``bump``/``pothole`` a :class:`~regensus.roads.two_track.OneTrackRoad` (across the
    lane). A road given in time (``sine``, ``chirp``, ``stepped``) is returned as it is: it has no speed, and
    the vehicle runs it under every wheel in phase (a four-post rig).

    Raises
    ------
    SettingsError
        As :func:`parse_road`, and for ``tracks`` given (not None) with a road that is not ``iso:`` (its
        tracks are the file's, or one profile for both), or an unknown coherence model.
    InputFileError
        For a profile or OpenCRG file that cannot be read.
    """
    from regensus.roads.two_track import TwoTrackProfile, as_two_track, check_tracks

    if not isinstance(spec, str) or not spec.strip():
        raise SettingsError(f"road spec must be a non-empty string, got {spec!r}; accepted forms: {FORMS}")
    kind, _, rest = spec.strip().partition(":")
    kind = kind.strip().lower()
    if tracks is not None:
        tracks = check_tracks(tracks)
        if kind not in COHERENCE_KINDS:
            whose = {"csv": "the file's columns", "crg": "the file's surface", "bump": "one profile across the lane"}
            what = whose.get("bump" if kind == "pothole" else kind)
            raise SettingsError(
                f"the track coherence ({tracks}) is read for iso: roads only; "
                + (
                    f"a {kind}: road's tracks are {what}"
                    if what
                    else f"a {kind or 'this'} road drives every wheel in phase"
                )
                + ": drop the tracks setting (--tracks)"
            )
    if kind in ("csv", "crg"):
        path, sep, speed = rest.rpartition(":")
        if not sep or not path.strip():
            raise SettingsError(f"road spec {spec[:80]!r}: expected {kind}:PATH:SPEED_M_S; accepted forms: {FORMS}")
        u = _speed(spec[:80], speed)
        if kind == "csv":
            return TwoTrackProfile.from_csv(path.strip(), u)
        if track_width_m is None:
            raise SettingsError("an OpenCRG road needs the vehicle's track width to place its wheels")
        from regensus.roads.crg import read_crg

        return read_crg(path.strip(), u, track_width_m)
    road = parse_road(spec)
    two = as_two_track(road, tracks or "isotropic")
    return road if two is None else two
