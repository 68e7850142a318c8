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
