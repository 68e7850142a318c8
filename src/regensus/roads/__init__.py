"""Road displacement inputs x_g(t) [m] (theory §2).

Closed-form excitations (sine, stepped-sine sweep, chirp, bump / pothole), the
ISO 8608 random road and a measured profile read from a file. Each road is a
frozen dataclass with a vectorised ``sample(t)``; :func:`parse_road` builds one
from a CLI string.

ISO 8608 (theory §2): one-sided displacement PSD
``G_d(n) = G_d(n0) (n / n0)^-2`` [m^3], ``n0 = 0.1`` cycles/m; at speed ``u``
[m/s] the temporal frequency is ``f = n u`` and ``G_d(f) = G_d(n = f/u) / u``
[m^2/Hz]. Time histories are made by harmonic superposition with random
phases, evaluated with one inverse FFT (see :meth:`ISO8608Road.sample`).

Every bad input raises :class:`~regensus.errors.SettingsError` (numbers,
settings, specs) or :class:`~regensus.errors.InputFileError` (files), with a
one-line message saying what is wrong and how to fix it.
"""

from typing import TYPE_CHECKING

import lazy_loader as lazy

# imported on first use (lazy_loader): `regensus.roads.checks` and the quarter car must not load scipy.fft
__getattr__, __dir__, __all__ = lazy.attach(
    __name__,
    submod_attrs={
        "base": ["Road"],
        "checks": ["MAX_AMPLITUDE_M", "MAX_FREQUENCY_HZ", "MAX_SPEED_M_S"],
        "deterministic": ["Bump", "Chirp", "Sine", "SteppedSine"],
        "iso8608": [
            "ISO_BAND",
            "ISO_CLASSES",
            "N0",
            "ISO8608Road",
            "iso8608_psd_spatial",
            "iso8608_psd_temporal",
            "iso8608_variance",
            "iso8608_velocity_psd",
            "tire_power_per_band_top",
        ],
        "iri": ["IRIResult", "gd_for_iri", "iri", "iri_of_iso_class", "iso_class_for_iri", "profile_from_csv"],
        "parse": ["parse_road", "parse_vehicle_road"],
        "two_track": ["TRACK_MODELS", "OneTrackRoad", "TwoTrackISORoad", "as_two_track", "track_coherence"],
        "profile": ["Profile"],
    },
)

if TYPE_CHECKING:  # the same names for type checkers (explicit re-exports)
    from regensus.roads.base import Road as Road
    from regensus.roads.checks import MAX_AMPLITUDE_M as MAX_AMPLITUDE_M
    from regensus.roads.checks import MAX_FREQUENCY_HZ as MAX_FREQUENCY_HZ
    from regensus.roads.checks import MAX_SPEED_M_S as MAX_SPEED_M_S
    from regensus.roads.deterministic import Bump as Bump
    from regensus.roads.deterministic import Chirp as Chirp
    from regensus.roads.deterministic import Sine as Sine
    from regensus.roads.deterministic import SteppedSine as SteppedSine
    from regensus.roads.iri import IRIResult as IRIResult
    from regensus.roads.iri import gd_for_iri as gd_for_iri
    from regensus.roads.iri import iri as iri
    from regensus.roads.iri import iri_of_iso_class as iri_of_iso_class
    from regensus.roads.iri import iso_class_for_iri as iso_class_for_iri
    from regensus.roads.iri import profile_from_csv as profile_from_csv
    from regensus.roads.iso8608 import ISO_BAND as ISO_BAND
    from regensus.roads.iso8608 import ISO_CLASSES as ISO_CLASSES
    from regensus.roads.iso8608 import N0 as N0
    from regensus.roads.iso8608 import ISO8608Road as ISO8608Road
    from regensus.roads.iso8608 import iso8608_psd_spatial as iso8608_psd_spatial
    from regensus.roads.iso8608 import iso8608_psd_temporal as iso8608_psd_temporal
    from regensus.roads.iso8608 import iso8608_variance as iso8608_variance
    from regensus.roads.iso8608 import iso8608_velocity_psd as iso8608_velocity_psd
    from regensus.roads.iso8608 import tire_power_per_band_top as tire_power_per_band_top
    from regensus.roads.parse import parse_road as parse_road
    from regensus.roads.parse import parse_vehicle_road as parse_vehicle_road
    from regensus.roads.profile import Profile as Profile
    from regensus.roads.two_track import TRACK_MODELS as TRACK_MODELS
    from regensus.roads.two_track import OneTrackRoad as OneTrackRoad
    from regensus.roads.two_track import TwoTrackISORoad as TwoTrackISORoad
    from regensus.roads.two_track import as_two_track as as_two_track
    from regensus.roads.two_track import track_coherence as track_coherence
