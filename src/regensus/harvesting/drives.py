"""What drives the harvesting chain: a road under the quarter car, or a dynamometer at constant speed."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from regensus.errors import SettingsError
from regensus.harvesting.guards import as_real, kind_of
from regensus.parameters.electrical import ElectricalParameters
from regensus.roads import ISO8608Road, Road

#: highest dynamometer speed [rad/s] (≈ 95 000 r/min, beyond any suspension generator: the
#: li2019 rig's turns below 100 rad/s)
MAX_DRIVE_SPEED_RAD_S = 1e4


@dataclass(frozen=True)
class ConstantSpeed:
    """Dynamometer drive: the rotor turns at ``omega`` [rad/s] (no vehicle), 0 < omega <= 1e4."""

    omega: float

    def __post_init__(self):
        w = as_real(self.omega, "drive speed", "rad/s")
        if not (math.isfinite(w) and 0 < w <= MAX_DRIVE_SPEED_RAD_S):
            raise SettingsError(
                f"drive speed must be finite, > 0 and <= {MAX_DRIVE_SPEED_RAD_S:g} rad/s "
                f"({MAX_DRIVE_SPEED_RAD_S * 30 / math.pi:.3g} r/min), got {self.omega}"
            )
        object.__setattr__(self, "omega", w)

    def describe(self) -> str:
        return f"rotor at constant {self.omega:g} rad/s"


def parse_drive(spec: str) -> ConstantSpeed:
    """Dynamometer drive from its command-line form.

    Parameters
    ----------
    spec : str
        ``constant-speed:RAD_S``, the rotor speed [rad/s], finite, > 0 and <= 1e4.

    Returns
    -------
    ConstantSpeed

    Raises
    ------
    SettingsError
        For a form that cannot be read or a speed that is not finite and > 0.
    """
    if not isinstance(spec, str):
        raise SettingsError(f"a drive spec is a string such as 'constant-speed:64', got {kind_of(spec)}")
    kind, _, rest = spec.partition(":")
    if kind.strip().lower() == "constant-speed":
        try:
            omega = float(rest)
        except ValueError:
            pass
        else:
            return ConstantSpeed(omega)
    raise SettingsError(f"cannot read drive '{spec}': use constant-speed:RAD_PER_S")


def road_samples(road: Road, t: np.ndarray) -> np.ndarray:
    """Road displacement at uniform times.

    Parameters
    ----------
    road : Road
        Road input.
    t : numpy.ndarray
        Uniform sample times [s], 1-D.

    Returns
    -------
    numpy.ndarray
        Road displacement ``x_g`` [m] at ``t``.

    Notes
    -----
    An ISO 8608 road of more than 100 000 samples at a step below 0.5 ms is
    synthesised on a 0.5 ms grid of FFT-friendly length and interpolated
    linearly. Its band ends below 100 Hz.
    """
    from scipy.fft import next_fast_len

    dt = t[1] - t[0]
    if isinstance(road, ISO8608Road) and t.size > 100_000 and dt < 5e-4:
        n = next_fast_len(int(math.ceil((t[-1] - t[0]) / 5e-4)) + 2, real=True)
        tc = t[0] + np.arange(n) * 5e-4
        return np.interp(t, tc, road.sample(tc))
    return np.asarray(road.sample(t), dtype=float)


def drive_samples(drive, t_b: np.ndarray, electrical: ElectricalParameters, max_fraction: float):
    """Drive input at the step boundaries of a harvesting-chain run.

    Parameters
    ----------
    drive : Road or ConstantSpeed
        A road under the quarter car, or a dynamometer.
    t_b : numpy.ndarray
        Uniform step boundaries [s], 1-D.
    electrical : ElectricalParameters
        The chain's parameters (pole pairs ``p`` for a dynamometer's period).
    max_fraction : float
        Largest allowed ratio of road frequency to step rate, ``f_max h``.

    Returns
    -------
    samples : numpy.ndarray
        Road displacement [m] at ``t_b``, or zeros for a dynamometer.
    period : float or None
        Excitation period [s] for the averaging window: ``1 / f`` of the road's
        dominant frequency (``None`` when it has none), or the electrical period
        ``2π / (p ω)`` on a dynamometer.

    Raises
    ------
    SettingsError
        For a road with content above ``max_fraction / h`` Hz.
    """
    if isinstance(drive, ConstantSpeed):
        return np.zeros(t_b.size), 2 * math.pi / (electrical.p * drive.omega)
    h = t_b[1] - t_b[0]
    fmax = drive.max_frequency
    if fmax is not None and fmax > max_fraction / h:
        raise SettingsError(f"the road has content up to {fmax:g} Hz: use a step below {max_fraction / fmax:.3g} s")
    period = 1.0 / drive.dominant_frequency if drive.dominant_frequency else None
    return np.ascontiguousarray(road_samples(drive, t_b)), period
