"""Random-road statistics from the ISO 8608 PSD by spectral integration (theory §2, §4).

For a linear model, an output ``y`` has variance ``σ_y² = ∫ |H_y(f)|² G_d(f) df``
where ``H_y`` is its response per metre of road displacement and
``G_d(f) = G_d(n = f/u)/u`` the temporal road PSD. We integrate over the
road's band (default the ISO 8608 band 0.011–2.83 cycles/m, i.e.
``f = n u``) on a log-spaced grid with Simpson's rule in ``ln f``.

Why spectral integration rather than a Lyapunov equation: it takes the
frequency-dependent tire damping ``c_t(f)`` of theory §1.2 exactly (each
spectral line is a harmonic at its own ``c_t``), it respects the finite ISO
band (with tire damping the tire load's PSD does not decay, so its variance
over an unbounded band is infinite) and it reuses the compiled harmonic kernel,
so sweeps over designs stay vectorised. The Lyapunov solution is the test
oracle for the constant-``c_t`` case over a wide band.

Mean absorbed powers: ``P_c = c ⟨(ẋ_u − ẋ_s)²⟩ = c ∫ ω² |H_SWS|² G_d df``.
"""

from __future__ import annotations

import functools
import math
import numbers
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from regensus.analysis.comfort import weighting_magnitude
from regensus.analysis.harmonic import harmonic_response
from regensus.analysis.modal import MODES, quarter_car_poles
from regensus.analysis.spectral_grid import MIN_DAMPING_RATIO, log_grid, refined_grid, require_damped, unresolved
from regensus.checks import (
    G_ACC,
    check_band_limited_tire_power,
    check_gaussian_response,
    check_speed,
    require_finite,
    require_memory,
)
from regensus.errors import ParameterError, SettingsError
from regensus.parameters.suspension import SuspensionParameters
from regensus.roads import ISO_BAND, iso8608_psd_temporal
from regensus.roads.checks import check_number

#: Largest spectral grid [points]: Simpson's rule on 4001 log-spaced points is already exact to ~1e-10.
MAX_N_POINTS = 1_000_001
#: Lowest temporal frequency [Hz] of the integration band n_min u (a period of 30 000 years)
MIN_FREQUENCY_HZ = 1e-12
#: Bytes per design and grid point held by the integration (harmonic outputs, PSD, integrands).
BYTES_PER_POINT = 256


@dataclass(frozen=True)
class RandomRoadStatistics:
    """Stationary statistics on an ISO 8608 road at constant speed.

    :meth:`to_dataframe` is one row (one road and speed), so that a ``pd.concat``
    of several results gives a tidy table. Its columns end in the SI unit
    (no suffix when dimensionless; see :mod:`regensus.analysis`): ``road_class``,
    ``speed_m_s``, ``band_low_hz``, ``band_high_hz``, ``body_acceleration_rms_m_s2``,
    ``body_acceleration_wk_rms_m_s2``, ``tire_deflection_rms_m``, ``suspension_stroke_rms_m``, ``tire_load_rms_n``,
    ``power_damper_w``, ``power_motor_w``, ``power_tire_w``, ``power_load_w``,
    ``power_absorbed_w``. The keys of :meth:`to_dict`, which is the CLI's JSON,
    are the field names.
    """

    road_class: str
    speed_m_s: float  #: vehicle speed u [m/s]
    band_hz: tuple[float, float]  #: integrated temporal band [Hz]
    body_acceleration_rms: float  #: [m/s²]
    tire_deflection_rms: float  #: RMS of x_g − x_u [m]
    suspension_stroke_rms: float  #: RMS of x_u − x_s [m]
    tire_load_rms: float  #: RMS dynamic tire load [N]
    power_damper_w: float  #: mean power into c_s [W]
    power_motor_w: float  #: mean power into c_e (recoverable) [W]
    power_tire_w: float  #: mean power into c_t [W]
    power_load_w: float  #: part of power_motor_w delivered to R_load [W] (theory §1.2)
    body_acceleration_wk_rms: float  #: ISO 2631-1 Wk-weighted RMS body acceleration [m/s²] (theory §9.4)

    @property
    def power_absorbed_w(self) -> float:
        """Mean power absorbed by the suspension's damping elements c_s + c_e [W]."""
        return self.power_damper_w + self.power_motor_w

    def to_dict(self) -> dict:
        d = asdict(self)
        d["band_hz"] = list(self.band_hz)
        d["power_absorbed_w"] = self.power_absorbed_w
        return d

    def to_dataframe(self):
        """One row: road, speed [m/s], band [Hz], RMS values and mean powers [W], unit-suffixed."""
        import pandas as pd

        return pd.DataFrame(
            [
                {
                    "road_class": self.road_class,
                    "speed_m_s": self.speed_m_s,
                    "band_low_hz": self.band_hz[0],
                    "band_high_hz": self.band_hz[1],
                    "body_acceleration_rms_m_s2": self.body_acceleration_rms,
                    "body_acceleration_wk_rms_m_s2": self.body_acceleration_wk_rms,
                    "tire_deflection_rms_m": self.tire_deflection_rms,
                    "suspension_stroke_rms_m": self.suspension_stroke_rms,
                    "tire_load_rms_n": self.tire_load_rms,
                    "power_damper_w": self.power_damper_w,
                    "power_motor_w": self.power_motor_w,
                    "power_tire_w": self.power_tire_w,
                    "power_load_w": self.power_load_w,
                    "power_absorbed_w": self.power_absorbed_w,
                }
            ]
        )


def _frequency_grid(road_class: str, speed_m_s: float, band, n_points: int, n_designs: int = 1):
    if not isinstance(road_class, str):
        raise SettingsError(f"road class must be a letter A-H, got {road_class!r}")
    u = check_number("speed", speed_m_s, lo=0.0, strict=True, unit="m/s")
    if isinstance(band, (str, bytes)):
        raise SettingsError(f"band must be two numbers (n_min, n_max) in cycles/m, got {band!r}")
    try:
        n1, n2 = (float(v) for v in band)
    except (TypeError, ValueError):
        raise SettingsError(f"band must be two numbers (n_min, n_max) in cycles/m, got {band!r}") from None
    if not (0 < n1 < n2 and np.isfinite(n2)):
        raise SettingsError(f"band must satisfy 0 < n_min < n_max (cycles/m), got {band}")
    if not (n1 * u >= MIN_FREQUENCY_HZ and math.isfinite(n2 * u)):
        raise SettingsError(
            f"the band's temporal frequencies n u = {n1 * u:.3g}-{n2 * u:.3g} Hz are beyond what the integration "
            f"resolves (from {MIN_FREQUENCY_HZ:g} Hz, finite): raise or lower the speed"
        )
    if isinstance(n_points, bool) or not isinstance(n_points, numbers.Integral):
        raise SettingsError(f"n_points must be an integer, got {n_points!r}")
    if not 101 <= n_points <= MAX_N_POINTS:
        raise SettingsError(f"n_points must be between 101 and {MAX_N_POINTS}, got {n_points}")
    n = int(n_points) | 1
    require_memory(
        float(n) * max(n_designs, 1) * BYTES_PER_POINT, "the spectral integration", "use fewer n_points or designs"
    )
    f = np.geomspace(n1 * u, n2 * u, n)
    return f, iso8608_psd_temporal(f, road_class, u)


@functools.lru_cache(maxsize=16)
def _wk_squared(f_lo: float, f_hi: float, n: int) -> np.ndarray:
    """``|W_k(f)|²`` on the grid ``np.geomspace(f_lo, f_hi, n)`` of :func:`_frequency_grid` (read-only; cached:
    a sweep evaluates every block of designs on the same grid)."""
    w2 = weighting_magnitude(np.geomspace(f_lo, f_hi, n), "Wk") ** 2
    w2.setflags(write=False)
    return w2


def spectral_statistics(
    params, road_class: str, speed_m_s: float, band=ISO_BAND, n_points: int = 4001
) -> dict[str, Any]:
    """RMS responses and mean powers on an ISO 8608 road, vectorised over designs.

    These are the integrals behind :class:`RandomRoadStatistics`.

    Parameters
    ----------
    params : SuspensionParameters or mapping of array_like
        One design (results are 0-d), or a mapping of design arrays of shape
        ``(n,)`` over the names of
        :func:`regensus.analysis.harmonic.design_arrays` (results have shape ``(n,)``).
    road_class : str
        ISO 8608 class, ``"A"`` … ``"H"`` (case-insensitive).
    speed_m_s : float
        Vehicle speed ``u`` [m/s], > 0.
    band : tuple of float, default ISO_BAND
        Spatial band ``(n_min, n_max)`` [cycles/m], ``0 < n_min < n_max``. The
        ISO 8608 band is 0.011–2.83 cycles/m.
    n_points : int, default 4001
        Size of the log-spaced frequency grid, >= 101. An even value is made odd
        (``n_points | 1``) for Simpson's rule.

    Returns
    -------
    dict
        ``band_hz``: the integrated temporal band ``(f_min, f_max)`` [Hz].
        ``body_acceleration_rms`` [m/s²] (and ``body_acceleration_wk_rms``, ISO 2631-1 Wk-weighted),
        ``tire_deflection_rms`` [m],
        ``suspension_stroke_rms`` [m] and ``tire_load_rms`` [N]: RMS values.
        ``power_damper_w``, ``power_motor_w``, ``power_tire_w`` and
        ``power_load_w`` [W]: mean powers into ``c_s``, ``c_e`` and ``c_t``, and
        the part of the motor's power delivered to ``R_load``.

    Raises
    ------
    ParameterError
        For ``params`` that are neither SuspensionParameters nor a mapping of design arrays, or a design with an
        undamped mode (damping ratio below :data:`~regensus.analysis.spectral_grid.MIN_DAMPING_RATIO`: its
        variances are unbounded), naming the mode.
    SettingsError
        For an unknown road class, a speed that is not a number > 0 m/s, a bad
        band, an ``n_points`` that is not an integer in [101, :data:`MAX_N_POINTS`],
        or a grid larger than the memory available.
    ResultCheckError
        When a statistic is not finite.

    Notes
    -----
    For an output ``y`` with response ``H_y(f)`` per metre of road displacement,

    ``σ_y² = ∫ |H_y(f)|² G_d(f) df``,  with  ``G_d(f) = G_d(n = f/u) / u``,

    integrated over ``f ∈ [n_min u, n_max u]`` with Simpson's rule in ``ln f``; the grid's panels are bisected
    around every mode it does not resolve (:func:`~regensus.analysis.spectral_grid.refined_grid`, theory §8.3;
    for many designs, only for the designs that need it), so each integral is within 1e-4 of its converged value.
    A mean power is ``P = c ∫ ω² |H_x(f)|² G_d(f) df``, with ``x`` the relative
    displacement across the element ``c``. The tire damping ``c_t(f)`` is
    evaluated at each spectral line.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §2 (ISO 8608 PSD), §4 (harmonic response).
    """
    if isinstance(params, SuspensionParameters):
        n_designs = 1
    elif isinstance(params, Mapping):
        n_designs = max([int(np.size(v)) for v in params.values() if not isinstance(v, (str, bytes))] or [1])
    else:
        raise ParameterError(
            f"params must be SuspensionParameters or a mapping of design arrays, got {type(params).__name__}"
        )
    f, G = _frequency_grid(road_class, speed_m_s, band, n_points, n_designs)
    band_hz = (float(f[0]), float(f[-1]))
    what = f"random-road statistics (ISO 8608 class {road_class.upper()} at {speed_m_s:g} m/s)"
    if not isinstance(params, SuspensionParameters):
        params = {
            k: (np.reshape(v, (-1, 1)) if np.ndim(v) > 0 and not isinstance(v, (str, bytes)) else v)
            for k, v in params.items()
        }
    fn, zeta = quarter_car_poles(params)  # the grid must resolve every mode (theory §8.3)
    fix = "give it suspension damping (c_s or c_e > 0)"
    if isinstance(params, SuspensionParameters):
        require_damped(fn, zeta, MODES, what, fix)
        fr, wts = refined_grid(band_hz, f.size, fn, zeta)  # bisected around lightly damped modes
        Gr = G if fr.size == f.size else iso8608_psd_temporal(fr, road_class, speed_m_s)
        out = _integrals(params, fr, wts, Gr, weighting_magnitude(fr, "Wk") ** 2)
    else:
        low = np.flatnonzero(np.any(zeta < MIN_DAMPING_RATIO, axis=1))  # a non-finite design: require_finite below
        if low.size:
            require_damped(fn[low[0]], zeta[low[0]], MODES, f"{what}: design {int(low[0])}", fix)
        out = _integrals(params, f, log_grid(band_hz, f.size)[1], G, _wk_squared(band_hz[0], band_hz[1], f.size))
        # a design whose modes the shared grid does not resolve: again on its own refined grid (cost only there)
        for i in np.flatnonzero(np.any(unresolved(band_hz, f.size, fn, zeta), axis=1)):
            one = {k: (v[i : i + 1] if np.ndim(v) > 0 and np.shape(v)[0] > 1 else v) for k, v in params.items()}
            fr, wts = refined_grid(band_hz, f.size, fn[i], zeta[i])
            d = _integrals(
                one, fr, wts, iso8608_psd_temporal(fr, road_class, speed_m_s), weighting_magnitude(fr, "Wk") ** 2
            )
            for k, v in d.items():
                out[k][i] = np.ravel(v)[0]
    require_finite(out, what)
    return {"band_hz": band_hz, **out}


def _integrals(params, f, wts, G, wk2) -> dict[str, np.ndarray]:
    """The variances and mean powers of :func:`spectral_statistics` on the nodes ``f`` [Hz] with the quadrature
    weights ``wts`` [Hz] (``∫ S df = Σ w_k S(f_k)``), the road PSD ``G`` and ``|W_k|²`` there."""
    h = harmonic_response(params, f, 1.0)
    Gw = G * wts

    def integral(y2):  # ∫ y² G df = Σ_k w_k y²(f_k) G(f_k): Simpson's rule in ln f
        return np.sum(np.broadcast_to(y2, h.power_motor_w.shape) * Gw, axis=-1)

    with np.errstate(all="ignore"):  # overflow is caught by the caller's check
        return {
            "body_acceleration_rms": np.sqrt(integral(h.body_acceleration_peak**2)),
            # ISO 2631-1 Wk: σ_w² = ∫ |W_k(f)|² |H_BA(f)|² G_d(f) df (theory §9.4)
            "body_acceleration_wk_rms": np.sqrt(integral(h.body_acceleration_peak**2 * wk2)),
            "tire_deflection_rms": np.sqrt(integral(h.tire_deflection_amplitude_m**2)),
            "suspension_stroke_rms": np.sqrt(integral(h.stroke_amplitude_m**2)),
            "tire_load_rms": np.sqrt(integral(h.tire_load_peak**2)),
            # per unit amplitude p_* = c ω² |x|²/2, so c ω² |x|² = 2 p_*
            "power_damper_w": integral(2 * h.power_damper_w),
            "power_motor_w": integral(2 * h.power_motor_w),
            "power_tire_w": integral(2 * h.power_tire_w),
            "power_load_w": integral(2 * h.power_load_w),
        }


def random_road_statistics(
    params, road_class: str, speed_m_s: float, band=ISO_BAND, n_points: int = 4001
) -> RandomRoadStatistics:
    """Stationary RMS responses and mean powers of one design on an ISO 8608 road.

    Parameters
    ----------
    params : SuspensionParameters
        The design. For many designs at once use :func:`spectral_statistics`.
    road_class : str
        ISO 8608 class, ``"A"`` … ``"H"`` (case-insensitive).
    speed_m_s : float
        Vehicle speed ``u`` [m/s], > 0.
    band : tuple of float, default ISO_BAND
        Spatial band ``(n_min, n_max)`` [cycles/m].
    n_points : int, default 4001
        Size of the log-spaced frequency grid, >= 101 (made odd for Simpson's rule).

    Returns
    -------
    RandomRoadStatistics
        RMS body acceleration [m/s²], tire deflection [m], suspension stroke [m]
        and dynamic tire load [N], and mean powers [W].

    Raises
    ------
    ParameterError
        For ``params`` that are not SuspensionParameters.
    SettingsError, ResultCheckError
        As :func:`spectral_statistics`.

    Warns
    -----
    PlausibilityWarning
        For a speed beyond a road vehicle's (:data:`regensus.checks.MAX_PLAUSIBLE_SPEED_M_S`),
        3σ of the dynamic tire load above the static load ``(m_s + m_u) g`` (the message gives
        the Gaussian probability ½ erfc(F_static / σ√2) that the tire leaves the road), or 3σ
        of the stroke beyond :data:`regensus.checks.TYPICAL_TRAVEL_M`.

    Notes
    -----
    ``σ_y² = ∫ |H_y(f)|² G_d(f) df`` over the temporal band ``f = n u``. See
    :func:`spectral_statistics`.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §2 (ISO 8608 PSD), §4 (harmonic response).
    """
    if not isinstance(params, SuspensionParameters):
        raise ParameterError(
            f"params must be SuspensionParameters, got {type(params).__name__}; for many designs at once "
            "use spectral_statistics"
        )
    d = spectral_statistics(params, road_class, speed_m_s, band, n_points)
    s = RandomRoadStatistics(
        road_class=road_class.upper(),
        speed_m_s=float(speed_m_s),
        band_hz=(float(d["band_hz"][0]), float(d.pop("band_hz")[1])),
        **{k: float(v) for k, v in d.items()},
    )
    _check_plausibility(s, params)
    return s


def _check_plausibility(s: RandomRoadStatistics, params: SuspensionParameters) -> None:
    """Speed beyond a road vehicle's, tire lift-off at 3σ of the dynamic tire load, 3σ stroke beyond travel, a
    tire-damping power set by the band's top."""
    what = f"ISO 8608 class {s.road_class} at {s.speed_m_s:g} m/s"
    check_speed(s.speed_m_s, what)
    if s.power_tire_w > 0.0:  # dP_t/dn_max = u dP_t/df: the integrand 2 P_sine G_d at the band's top (theory §2)
        f_top, u = s.band_hz[1], s.speed_m_s
        p_sine = float(np.asarray(harmonic_response(params, np.array([f_top]), 1.0).power_tire_w).ravel()[0])
        rate = u * 2.0 * p_sine * float(iso8608_psd_temporal(f_top, s.road_class, u))
        check_band_limited_tire_power(s.power_tire_w, rate, f_top / u, f_top, what)
    one = {"quarter_car": 0.0}  # the shared warnings of a Gaussian response (regensus.checks)
    check_gaussian_response(
        what,
        {k: s.tire_load_rms for k in one},
        {k: (params.m_s + params.m_u) * G_ACC for k in one},
        {k: s.suspension_stroke_rms for k in one},
    )
