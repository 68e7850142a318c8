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
over an unbounded band is infinite) and sweeps over designs stay vectorised. The
integrals are the one spectral engine's (:mod:`regensus.analysis.spectral_engine`):
the quarter car is its one-corner body (:func:`quarter_car_system`), as the half
and full car are its two- and four-corner ones. The Lyapunov solution is the test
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
from regensus.analysis.harmonic import design_arrays, load_fraction
from regensus.analysis.modal import MODES, quarter_car_poles
from regensus.analysis.spectral_engine import CornerSystem, moments, road_psd
from regensus.analysis.spectral_grid import MIN_DAMPING_RATIO, log_grid, refined_grid, require_damped, unresolved
from regensus.analysis.vehicle_spectral_kernel import DEFLECTION, STROKE, STROKE_RATE, TIRE_LOAD, TIRE_POWER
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
    u = float(speed_m_s)
    if isinstance(params, SuspensionParameters):
        require_damped(fn, zeta, MODES, what, fix)
        fr, wts = refined_grid(band_hz, f.size, fn, zeta)  # bisected around lightly damped modes
        Gr, wk2 = road_psd(fr, road_class.upper(), u)
        out = _statistics(quarter_car_system(params, fr), fr, wts, Gr, wk2, u, road_class)
        out = {k: v[0] for k, v in out.items()}  # one design: 0-d
    else:
        low = np.flatnonzero(np.any(zeta < MIN_DAMPING_RATIO, axis=1))  # a non-finite design: require_finite below
        if low.size:
            require_damped(fn[low[0]], zeta[low[0]], MODES, f"{what}: design {int(low[0])}", fix)
        out = _batch_statistics(params, f, G, band_hz, fn, zeta, road_class, u)
    require_finite(out, what)
    return {"band_hz": band_hz, **out}


def _batch_statistics(params, f, G, band_hz, fn, zeta, road_class: str, u: float) -> dict[str, np.ndarray]:
    """:func:`spectral_statistics` of many designs (``params``' arrays as columns) on the shared grid ``f`` with
    the road PSD ``G``; a design whose modes (natural frequencies ``fn``, damping ratios ``zeta``) the shared
    grid does not resolve is computed again on its own refined grid (the cost only there)."""
    quarter = quarter_car_system(params, f)
    wts = log_grid(band_hz, f.size)[1]
    out = _statistics(quarter, f, wts, G, _wk_squared(band_hz[0], band_hz[1], f.size), u, road_class)
    # a design whose modes the shared grid does not resolve: again on its own refined grid (cost only there)
    for i in np.flatnonzero(np.any(unresolved(band_hz, f.size, fn, zeta), axis=1)):
        fr, wts = refined_grid(band_hz, f.size, fn[i], zeta[i])
        G_i, wk2_i = road_psd(fr, road_class.upper(), u)
        d = _statistics(quarter, fr, wts, G_i, wk2_i, u, road_class, slice(i, i + 1))
        for k, v in d.items():
            out[k][i] = v[0]
    return out


def quarter_car_system(params, f) -> tuple[CornerSystem, dict[str, np.ndarray]]:
    """The quarter car as the one-corner body of the spectral engine (:mod:`regensus.analysis.spectral_engine`):
    ``q = [x_s, x_u]``, ``K = [[k_s, −k_s], [−k_s, k_s + k_t]]``, ``M = [[m_s + b, −b], [−b, m_u + b]]``,
    ``C = (c_s + c_e) [[1, −1], [−1, 1]]`` (the tire damping apart, ``c_t`` or the law ``c_t(f)``), stroke
    ``s = x_u − x_s``. ``params`` as :func:`spectral_statistics` takes it (a mapping's arrays of shape ``(n,)`` or
    ``(n, 1)``), validated by :func:`regensus.analysis.harmonic.design_arrays` at the frequencies ``f`` [Hz]; and
    the rates ``c_s``, ``c_e`` [N·s/m] and ``load_fraction`` [-] per design (n,) for the mean powers."""
    if isinstance(params, SuspensionParameters):
        params.require_linear_damper("the random-road statistics")
    d = design_arrays(params, f)
    keys = ("m_s", "m_u", "k_s", "k_t", "c_s", "c_e", "b")
    flat = {k: np.asarray(d[k], float).reshape(-1) for k in keys}
    n = max(a.size for a in flat.values())
    ct = np.asarray(d["c_t"], float)
    if ct.ndim == 2 and ct.shape[0] > 1:
        n = max(n, ct.shape[0])
    v = {k: np.broadcast_to(a, (n,)) for k, a in flat.items()}
    c = v["c_s"] + v["c_e"]
    K = np.empty((n, 2, 2))
    M = np.empty((n, 2, 2))
    C = np.empty((n, 2, 2))
    K[:, 0, 0], K[:, 0, 1], K[:, 1, 1] = v["k_s"], -v["k_s"], v["k_s"] + v["k_t"]
    M[:, 0, 0], M[:, 0, 1], M[:, 1, 1] = v["m_s"] + v["b"], -v["b"], v["m_u"] + v["b"]
    C[:, 0, 0], C[:, 0, 1], C[:, 1, 1] = c, -c, c
    for X in (K, M, C):
        X[:, 1, 0] = X[:, 0, 1]
    law = None
    if ct.ndim >= 1 and ct.shape[-1] > 1 and ct.shape[-1] == np.size(f):  # the law c_t(f), at the nodes

        def law(fq, rows, params=params, n=n):
            c_q = np.asarray(design_arrays(params, fq)["c_t"], float)
            return np.broadcast_to(c_q.reshape(-1, c_q.shape[-1]), (n, np.size(fq)))[rows][:, None, :]

        ct_const = np.zeros((n, 1))
    else:
        ct_const = np.broadcast_to(ct.reshape(-1), (n,)).reshape(n, 1).copy()
    lf = np.broadcast_to(np.asarray(load_fraction(params), float).reshape(-1), (n,))
    system = CornerSystem(
        "quarter",
        K,
        M,
        C,
        np.ascontiguousarray(v["k_t"]).reshape(n, 1).copy(),
        ct_const,
        np.stack([c, v["b"]], axis=-1).reshape(n, 1, 2),
        -np.ones((n, 1, 1)),
        np.ones(1),
        np.zeros((n, 1)),
        np.zeros(n),
        np.zeros(n),
        ct_law=law,
    )
    return system, {"c_s": v["c_s"], "c_e": v["c_e"], "load_fraction": lf}


def _statistics(quarter, f, wts, G, wk2, u: float, road_class: str, rows=slice(None)) -> dict[str, np.ndarray]:
    """The variances and mean powers of :func:`spectral_statistics` from the engine's integrals on the nodes ``f``
    [Hz] with the quadrature weights ``wts`` [Hz] (``∫ S df = Σ w_k S(f_k)``), the road PSD ``G`` and ``|W_k|²``,
    for the designs ``rows`` of ``quarter`` (:func:`quarter_car_system`)."""
    system, r = quarter
    if rows != slice(None):
        system, r = system.take(rows), {k: v[rows] for k, v in r.items()}
    o = moments(system, f, wts, G, wk2, u, "identical", road_class.upper())
    c = 2  # the corner's slots after the body's and the seat's
    with np.errstate(all="ignore"):  # overflow is caught by the caller's check
        rate = o[:, c + STROKE_RATE]
        return {
            "body_acceleration_rms": np.sqrt(o[:, 0]),
            # ISO 2631-1 Wk: σ_w² = ∫ |W_k(f)|² |H_BA(f)|² G_d(f) df (theory §9.4)
            "body_acceleration_wk_rms": np.sqrt(o[:, 1]),
            "tire_deflection_rms": np.sqrt(o[:, c + DEFLECTION]),
            "suspension_stroke_rms": np.sqrt(o[:, c + STROKE]),
            "tire_load_rms": np.sqrt(o[:, c + TIRE_LOAD]),
            # c ⟨ṡ²⟩ = c ∫ ω² |H_s|² G_d df
            "power_damper_w": r["c_s"] * rate,
            "power_motor_w": r["c_e"] * rate,
            "power_tire_w": o[:, c + TIRE_POWER],
            "power_load_w": r["c_e"] * rate * r["load_fraction"],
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
    if s.power_tire_w > 0.0:  # dP_t/dn_max = u dP_t/df: the integrand c_t ω² |H_d|² G_d at the band's top (theory §2)
        f_top, u = np.array([s.band_hz[1]]), s.speed_m_s
        G_top, wk2_top = road_psd(f_top, s.road_class, u)
        top = _statistics(quarter_car_system(params, f_top), f_top, np.ones(1), G_top, wk2_top, u, s.road_class)
        rate = u * float(top["power_tire_w"][0])
        f_hz = float(f_top[0])
        check_band_limited_tire_power(s.power_tire_w, rate, f_hz / u, f_hz, what)
    one = {"quarter_car": 0.0}  # the shared warnings of a Gaussian response (regensus.checks)
    check_gaussian_response(
        what,
        {k: s.tire_load_rms for k in one},
        {k: (params.m_s + params.m_u) * G_ACC for k in one},
        {k: s.suspension_stroke_rms for k in one},
    )
