"""Exceptions raised by regensus for bad input.

Every error a user can cause derives from :class:`RegensusError`; its message
is one line saying what is wrong and how to fix it. The CLI prints that line
and exits with code 2.
"""


class RegensusError(ValueError):
    """Base class of every user-facing regensus error."""


class ParameterError(RegensusError):
    """A physical parameter is unknown, out of range or not finite."""


class PresetError(RegensusError):
    """A preset name is unknown or a preset file is malformed."""


class InputFileError(RegensusError):
    """A file (road profile, scenario) cannot be read or parsed."""


class SettingsError(RegensusError):
    """A numerical setting (sample rate, band, duration) is not usable."""


class ResultCheckError(RegensusError):
    """A computed result failed its own check: an energy-ledger residual above the model's
    stated bound, a non-finite output, or an efficiency outside [0, 1]. The CLI prints
    ``error: result failed its own check: …`` and exits with code 3."""


class OutputError(RegensusError):
    """An output file or folder cannot be written (exists as a file, not a folder, read-only, disk full)."""


class PlausibilityWarning(UserWarning):
    """The result is computed correctly but lies where the model or the input is implausible
    (tire lift-off, road amplitudes or speeds no road has, a stroke beyond typical travel,
    an efficiency at a bound). The CLI prints it as ``warning: …`` on stderr and lists it
    under ``warnings`` in every JSON result; it does not change the exit code."""
