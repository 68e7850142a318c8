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

from regensus.roads.base import Road
from regensus.roads.checks import MAX_AMPLITUDE_M, MAX_FREQUENCY_HZ, MAX_SPEED_M_S
from regensus.roads.deterministic import Bump, Chirp, Sine, SteppedSine
from regensus.roads.iso8608 import (
    ISO_BAND,
    ISO_CLASSES,
    N0,
    ISO8608Road,
    iso8608_psd_spatial,
    iso8608_psd_temporal,
    iso8608_variance,
)
from regensus.roads.parse import parse_road
from regensus.roads.profile import Profile

__all__ = [
    "MAX_AMPLITUDE_M",
    "MAX_FREQUENCY_HZ",
    "MAX_SPEED_M_S",
    "ISO_CLASSES",
    "N0",
    "ISO_BAND",
    "iso8608_psd_spatial",
    "iso8608_psd_temporal",
    "iso8608_variance",
    "Road",
    "Sine",
    "SteppedSine",
    "Chirp",
    "Bump",
    "ISO8608Road",
    "Profile",
    "parse_road",
]
