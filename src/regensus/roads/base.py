"""The road interface: a displacement input x_g(t) [m] sampled on a time grid."""

from __future__ import annotations

import abc

import numpy as np

from regensus.roads.checks import MAX_AMPLITUDE_M, MAX_FREQUENCY_HZ, check_number


class Road(abc.ABC):
    """A road displacement input x_g(t) [m] (theory §2)."""

    @property
    def dominant_frequency(self) -> float | None:
        """Single excitation frequency [Hz] if the road has one, else None."""
        return None

    @property
    def max_frequency(self) -> float | None:
        """Highest frequency content [Hz] if known, else None."""
        return None

    @property
    def amplitude_m(self) -> float | None:
        """Largest displacement amplitude [m] the road is built with (a sine's or chirp's amplitude, a bump's
        height), else None (random roads and measured profiles, whose size the class or the data set)."""
        return None

    def check_bounds(self) -> None:
        """Refuse a road beyond the bounds of the linear analyses (theory §8.10).

        Raises
        ------
        SettingsError
            For an amplitude above :data:`~regensus.roads.checks.MAX_AMPLITUDE_M` [m], content above
            :data:`~regensus.roads.checks.MAX_FREQUENCY_HZ` [Hz] or a speed above
            :data:`~regensus.roads.checks.MAX_SPEED_M_S` [m/s]. The constructors accept any finite
            value; the analyses that use a road (``simulate``) call this first.
        """
        a = self.amplitude_m
        if a is not None:
            check_number(f"the amplitude of the {self.describe()}", a, unit="m", hi=MAX_AMPLITUDE_M)
        f = self.max_frequency
        if f is not None:
            check_number(f"the highest frequency of the {self.describe()}", f, unit="Hz", hi=MAX_FREQUENCY_HZ)

    @abc.abstractmethod
    def sample(self, t) -> np.ndarray:
        """Road displacement x_g [m] at times ``t`` [s] (1-D, increasing)."""

    @abc.abstractmethod
    def describe(self) -> str:
        """One line for reports."""
