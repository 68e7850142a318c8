"""Sensitivity of the energy efficiency index and the ride metrics (theory §5).

Three studies on the harmonic response of theory §4:

* **curves** (:func:`sensitivity_curves`): η, RMS body acceleration, RMS tire
  load and absorbed power against excitation frequency while one parameter
  (m_s, m_u, c_s, k_s, k_t, … ) takes several values, a family of curves per
  parameter; one broadcast call of :func:`regensus.harmonic_response`.
* **normalised coefficients** (:func:`sensitivity_coefficients`):
  S = (∂y/∂p)(p/y), exact. The derivatives come from differentiating the
  2×2 complex solve: with D Z = r, D = K − ω²M + jωC, r = [0, (k_t + jωc_t) z3]ᵀ,
  ∂Z/∂p = D⁻¹ (∂r/∂p − (∂D/∂p) Z), then ∂|x|/∂p = Re(x̄ ∂x/∂p)/|x| and the
  quotient rule for η. Compiled (numba), vectorised over designs × frequencies.
* **global** (:func:`sobol_indices`): first-order and total Sobol indices
  (SALib, Saltelli sampling) of η at given frequencies and of the ISO 8608
  random-road metrics over user-given parameter ranges.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numba
import numpy as np

from regensus.analysis import harmonic as _harmonic
from regensus.analysis.harmonic import DESIGN_VARIABLES, design_arrays, harmonic_response
from regensus.checks import plausibility, require_finite, require_fraction, require_memory
from regensus.design.variables import (
    as_parameters,
    base_mapping,
    check_count,
    check_number,
    check_parameter_name,
    check_ranges,
    check_seed,
    design_mapping,
    random_road_metrics,
)
from regensus.errors import ParameterError, ResultCheckError, SettingsError
from regensus.jit import announce_compiles, compiled
from regensus.parameters.suspension import SuspensionParameters
from regensus.progress import progress_bar

announce_compiles()  # "compiling … (first run only)" on an interactive stderr
solve_point = compiled(_harmonic.solve_point)  # numba's dispatcher: _derivative_kernel inlines it

#: parameters of theory §5's sensitivity study (m_t of study B is m_u)
DEFAULT_PARAMETERS = ("m_s", "m_u", "c_s", "k_s", "k_t")
#: parameters with an exact derivative (the harmonic kernel's design variables)
DIFFERENTIABLE = DESIGN_VARIABLES  # m_s, m_u, k_s, k_t, c_s, c_e, b, c_t
#: harmonic metrics of the sensitivity studies and their units
METRICS = {
    "efficiency": "1",
    "body_acceleration_rms": "m/s²",
    "tire_load_rms": "N",
    "power_absorbed_w": "W",
    "power_motor_w": "W",
}
#: the metrics' DataFrame columns, with the unit suffix of :mod:`regensus.analysis`
METRIC_COLUMNS = {
    "efficiency": "efficiency",
    "body_acceleration_rms": "body_acceleration_rms_m_s2",
    "tire_load_rms": "tire_load_rms_n",
    "power_absorbed_w": "power_absorbed_w",
    "power_motor_w": "power_motor_w",
}
_LABELS = {
    "efficiency": "η [-]",
    "body_acceleration_rms": "RMS body acc. [m/s²]",
    "tire_load_rms": "RMS tire load [N]",
    "power_absorbed_w": "absorbed power [W]",
    "power_motor_w": "motor power [W]",
}


#: most frequencies of one sensitivity study (a log grid of 1e5 points resolves any quarter-car curve)
MAX_FREQUENCIES = 100_000
#: most levels (factors) of the curve families
MAX_LEVELS = 1000
#: largest Saltelli base sample N: N (D + 2) model runs, about a minute at 2**16 with five parameters
MAX_SOBOL_BASE = 2**16
#: most sine frequencies whose η is a Sobol output (each output is analysed with its own bootstrap)
MAX_SOBOL_FREQUENCIES = 50
#: most bootstrap resamples of the Sobol confidence intervals
MAX_RESAMPLES = 10_000
#: largest spectral grid of the random-road integrals
MAX_RANDOM_ROAD_POINTS = 100_000
#: model runs per block of :func:`sobol_indices` (one progress step each; the runs are independent)
SOBOL_BLOCK_RUNS = 4096
#: bytes per evaluated (design, frequency) point of the harmonic solve and its derivatives, measured
#: with tracemalloc (~130 B for the curves, ~320 B per parameter for the coefficients) with margin
_BYTES_PER_POINT = 512


def _params(p) -> SuspensionParameters:
    return as_parameters(p, "params")


def _check_parameters(parameters, allowed=DIFFERENTIABLE) -> tuple[str, ...]:
    if isinstance(parameters, str):
        parameters = [s.strip() for s in parameters.split(",") if s.strip()]
    try:
        names = list(parameters)
    except TypeError:
        raise SettingsError(f"parameters must be a list of names, got {type(parameters).__name__}") from None
    out = []
    for name in names:
        if not isinstance(name, str):
            raise ParameterError(f"parameter names must be strings, got {name!r}")
        check_parameter_name(name)
        if name not in allowed:
            raise ParameterError(f"no exact derivative for '{name}': choose among {', '.join(allowed)}")
        if name in out:
            raise SettingsError(f"parameter '{name}' is given twice: list each parameter once")
        out.append(name)
    if not out:
        raise SettingsError("give at least one parameter")
    return tuple(out)


def _frequencies(frequency_hz) -> np.ndarray:
    """A 1-D array of frequencies [Hz], finite and > 0, at most MAX_FREQUENCIES."""
    try:
        f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
    except (TypeError, ValueError):
        raise SettingsError("frequency_hz must be numbers [Hz]") from None
    if f.ndim != 1:
        raise SettingsError("frequency_hz must be a 1-D array of frequencies [Hz]")
    if f.size == 0 or f.size > MAX_FREQUENCIES:
        raise SettingsError(f"give 1 to {MAX_FREQUENCIES} frequencies, got {f.size}")
    if not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise SettingsError("frequencies must be finite and > 0 Hz")
    return f


def _amplitude(amplitude_m) -> float:
    a = check_number("amplitude_m", amplitude_m, "m")
    if a <= 0:
        raise SettingsError(f"amplitude_m must be > 0 m, got {a:g}")
    return a


def _check_metrics(values: Mapping[str, np.ndarray], what: str) -> None:
    """Every metric finite and η in [0, 1] (ResultCheckError otherwise)."""
    require_finite(values, what)
    eta = np.asarray(values["efficiency"], float)
    if eta.size:
        require_fraction("efficiency (lowest)", float(eta.min()), what)
        require_fraction("efficiency (highest)", float(eta.max()), what)


def _metric(h, name) -> np.ndarray:
    return np.asarray(getattr(h, name))


# ------------------------------------------------------------------ exact derivatives
@numba.njit(cache=True, boundscheck=False, fastmath=True, error_model="numpy")  # as solve_point, which it inlines
def _derivative_kernel(m_s, m_u, k_s, k_t, c_s, c_e, b, c_t, f, z3, which, out):
    """∂y/∂p of the 5 metrics (η, BA rms, tire-load rms, p_cs + p_out, p_out) at every point.

    Inputs are 2-D (broadcast views); ``which`` holds indices into
    DESIGN_VARIABLES; ``out`` is (len(which), 5, rows, cols).
    """
    r2inv = 1.0 / math.sqrt(2.0)
    for i in range(f.shape[0]):
        for j in range(f.shape[1]):
            w = 2.0 * math.pi * f[i, j]
            w2 = w * w
            ms, mu, ks, kt = m_s[i, j], m_u[i, j], k_s[i, j], k_t[i, j]
            cs, ce, bb, ct, a = c_s[i, j], c_e[i, j], b[i, j], c_t[i, j], z3[i, j]
            c = cs + ce
            d11, d12, d22, ktc, det, z1, z2 = solve_point(ms, mu, ks, kt, cs, ce, bb, ct, w, a)
            x1 = z1 - z2
            x2 = z2 - a
            A = x1.real * x1.real + x1.imag * x1.imag  # |x1|²
            B = x2.real * x2.real + x2.imag * x2.imag  # |x2|²
            T = c * A + ct * B
            a1 = abs(z1)
            ak = abs(ktc)
            ax2 = math.sqrt(B)
            jw = complex(0.0, w)
            for q in range(which.shape[0]):
                p = which[q]
                e11 = 0j
                e12 = 0j
                e22 = 0j
                dr = 0j
                dcs = 0.0
                dce = 0.0
                dct = 0.0
                dkt = 0.0
                if p == 0:  # m_s
                    e11 = complex(-w2, 0.0)
                elif p == 1:  # m_u
                    e22 = complex(-w2, 0.0)
                elif p == 2:  # k_s
                    e11 = 1.0 + 0j
                    e12 = -1.0 + 0j
                    e22 = 1.0 + 0j
                elif p == 3:  # k_t: matrix and right-hand side
                    e22 = 1.0 + 0j
                    dr = complex(a, 0.0)
                    dkt = 1.0
                elif p == 4 or p == 5:  # c_s, c_e
                    e11 = jw
                    e12 = -jw
                    e22 = jw
                    if p == 4:
                        dcs = 1.0
                    else:
                        dce = 1.0
                elif p == 6:  # b
                    e11 = complex(-w2, 0.0)
                    e12 = complex(w2, 0.0)
                    e22 = complex(-w2, 0.0)
                else:  # c_t
                    e22 = jw
                    dr = jw * a
                    dct = 1.0
                g1 = -(e11 * z1 + e12 * z2)
                g2 = dr - (e12 * z1 + e22 * z2)
                dz1 = (d22 * g1 - d12 * g2) / det
                dz2 = (d11 * g2 - d12 * g1) / det
                dx1 = dz1 - dz2
                dA = 2.0 * (x1.real * dx1.real + x1.imag * dx1.imag)
                dB = 2.0 * (x2.real * dz2.real + x2.imag * dz2.imag)
                dc = dcs + dce
                dT = dc * A + c * dA + dct * B + ct * dB
                out[q, 0, i, j] = ((dce * A + ce * dA) * T - ce * A * dT) / (T * T) if T > 0.0 else 0.0
                da1 = (z1.real * dz1.real + z1.imag * dz1.imag) / a1 if a1 > 0.0 else 0.0
                out[q, 1, i, j] = w2 * da1 * r2inv
                dak = (kt * dkt + w2 * ct * dct) / ak
                dax2 = 0.5 * dB / ax2 if ax2 > 0.0 else 0.0
                out[q, 2, i, j] = (dak * ax2 + ak * dax2) * r2inv
                out[q, 3, i, j] = 0.5 * w2 * (dc * A + c * dA)
                out[q, 4, i, j] = 0.5 * w2 * (dce * A + ce * dA)


def harmonic_derivatives(params, frequency_hz, amplitude_m=1.0, parameters=DEFAULT_PARAMETERS) -> np.ndarray:
    """Exact derivatives of the harmonic metrics with respect to design parameters.

    Parameters
    ----------
    params : SuspensionParameters or mapping of array_like
        One design, or a design mapping of arrays (as for
        :func:`regensus.harmonic_response`).
    frequency_hz : float or array_like
        Excitation frequency [Hz], finite and > 0.
    amplitude_m : float or array_like, default 1.0
        Road amplitude ``z3`` [m].
    parameters : sequence of str, default DEFAULT_PARAMETERS
        Names of :data:`DIFFERENTIABLE`.

    Returns
    -------
    numpy.ndarray
        ``∂y/∂p`` [unit of y per SI unit of p], shape ``(n_par, 5, *shape)``:
        parameters in ``parameters`` order, then the :data:`METRICS` in order, then
        the broadcast shape of the design arrays, frequencies and amplitudes.

    Raises
    ------
    ParameterError
        For an unknown name or a parameter without an exact derivative.
    SettingsError
        For frequencies that are not finite and > 0.

    Notes
    -----
    With ``D Z = r``, ``D = K − ω²M + jωC`` and ``r = [0, (k_t + jωc_t) z3]ᵀ``,
    ``∂Z/∂p = D⁻¹ (∂r/∂p − (∂D/∂p) Z)``. Then ``∂|x|/∂p = Re(x̄ ∂x/∂p) / |x|`` and
    the quotient rule for ``η``. ``∂/∂c_t`` is taken at fixed frequency: with the
    law ``c_t(f) = α f^β`` it equals ``(∂y/∂α)(α/c_t)``, so the normalised
    coefficient with respect to ``c_t`` is the one with respect to ``α``.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §1.2 (tire damping), §4 (harmonic response), §5 (sensitivity).
    """
    names = _check_parameters(parameters)
    if not isinstance(params, Mapping):
        params = _params(params)
    try:
        f = np.asarray(frequency_hz, dtype=float)
        z3 = np.asarray(amplitude_m, dtype=float)
    except (TypeError, ValueError):
        raise SettingsError("frequency_hz and amplitude_m must be numbers [Hz], [m]") from None
    if not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise SettingsError("frequencies must be finite and > 0 Hz")
    if not np.all(np.isfinite(z3)):
        raise SettingsError("amplitude_m must be finite [m]")
    d = design_arrays(params, f)
    arrays = [d[k] for k in DESIGN_VARIABLES] + [f, z3]
    try:
        shape = np.broadcast_shapes(*(np.shape(a) for a in arrays))
    except ValueError:
        raise SettingsError("the design arrays, frequencies and amplitudes do not broadcast together") from None
    n_points = math.prod(shape)
    require_memory(
        float(n_points) * len(names) * 5 * 8 + float(n_points) * _BYTES_PER_POINT,
        f"derivatives at {n_points} points",
        "give fewer designs, frequencies or parameters",
    )
    shape2 = (int(np.prod(shape[:-1], dtype=np.int64)), shape[-1]) if len(shape) else (1, 1)
    views = [np.broadcast_to(a, shape).reshape(shape2) for a in arrays]
    which = np.array([DESIGN_VARIABLES.index(n) for n in names], dtype=np.int64)
    out = np.empty((len(names), len(METRICS)) + shape2)
    _derivative_kernel(*views, which, out)  # type: ignore[call-arg]  # numba dispatcher
    require_finite({"derivatives": out}, "harmonic derivatives")
    return out.reshape((len(names), len(METRICS)) + shape)


@dataclass(frozen=True)
class SensitivityCoefficients:
    """Normalised sensitivity coefficients S = (∂y/∂p)(p/y) against frequency (theory §5).

    ``values[m]`` has shape ``(n_f,)``; ``derivatives[m]`` and ``normalised[m]``
    have shape ``(n_par, n_f)`` in ``parameters`` order (parameter first, the
    frequency last). S is dimensionless (% change of y per % change of p); NaN
    where y = 0 (e.g. η without c_e).

    :meth:`to_dataframe` is a long table, one row per (metric, parameter,
    frequency). Columns: ``frequency_hz``, ``parameter``, ``metric``, ``unit``,
    ``value``, ``derivative``, ``normalised``. Following :mod:`regensus.analysis`,
    the columns whose quantity changes from row to row carry no suffix:
    ``value`` is in ``unit`` (the metric's unit), ``derivative`` in ``unit`` per
    SI unit of ``parameter``, and ``normalised`` is dimensionless.
    """

    frequency_hz: np.ndarray  #: [Hz]
    amplitude_m: float  #: road amplitude z3 [m]
    parameters: tuple[str, ...]  #: canonical names
    parameter_values: np.ndarray  #: nominal values p [SI unit of each parameter]
    values: dict  #: metric -> y(f) [unit in METRICS]
    derivatives: dict  #: metric -> ∂y/∂p (n_par, n_f) [unit of y / unit of p]
    normalised: dict  #: metric -> (∂y/∂p)(p/y) (n_par, n_f) [-]

    def to_dataframe(self):
        """Long table: frequency_hz, parameter, metric, unit, value, derivative, normalised."""
        import pandas as pd

        rows = []
        for m in self.normalised:
            for k, p in enumerate(self.parameters):
                rows.append(
                    pd.DataFrame(
                        {
                            "frequency_hz": self.frequency_hz,
                            "parameter": p,
                            "metric": m,
                            "unit": METRICS[m],
                            "value": self.values[m],
                            "derivative": self.derivatives[m][k],
                            "normalised": self.normalised[m][k],
                        }
                    )
                )
        return pd.concat(rows, ignore_index=True)

    def plot(self, axes=None, metrics=("efficiency", "body_acceleration_rms", "tire_load_rms", "power_absorbed_w")):
        """One axis per metric: S against frequency, one line per parameter."""
        from regensus.plotting import flat_axes

        axs = flat_axes(axes, len(metrics), ncols=2)
        for ax, m in zip(axs, metrics):
            for k, p in enumerate(self.parameters):
                ax.semilogx(self.frequency_hz, self.normalised[m][k], label=p)
            ax.axhline(0.0, color="0.5", lw=0.6)
            ax.set_xlabel("frequency [Hz]")
            ax.set_ylabel(f"(∂y/∂p)(p/y), y = {m}")
            ax.set_title(_LABELS[m])
        axs[0].legend()
        return axs


def sensitivity_coefficients(
    params, frequency_hz, amplitude_m: float = 0.01, parameters: Sequence[str] = DEFAULT_PARAMETERS
) -> SensitivityCoefficients:
    """Exact normalised sensitivity coefficients of the harmonic metrics against frequency.

    The metrics are η, RMS body acceleration, RMS tire load, and absorbed and
    motor power (:data:`METRICS`).

    Parameters
    ----------
    params : SuspensionParameters or QuarterCar
        The nominal design.
    frequency_hz : float or array_like
        Excitation frequencies [Hz], 1-D.
    amplitude_m : float, default 0.01
        Road amplitude ``z3`` [m].
    parameters : sequence of str, default DEFAULT_PARAMETERS
        Names of :data:`DIFFERENTIABLE`.

    Returns
    -------
    SensitivityCoefficients
        ``values``, ``derivatives`` and ``normalised`` per metric.

    Raises
    ------
    ParameterError
        For an unknown name or a parameter without an exact derivative.
    SettingsError
        For frequencies that are not a 1-D array.

    Notes
    -----
    ``S = (∂y/∂p)(p/y)`` with the exact ``∂y/∂p`` of :func:`harmonic_derivatives`.
    For ``c_t`` the nominal ``p`` is ``c_t`` at each frequency (the law, or the
    constant). ``S`` is NaN where ``y = 0``.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §4 (harmonic response), §5 (sensitivity).
    """
    p = _params(params)
    names = _check_parameters(parameters)
    f = _frequencies(frequency_hz)
    amplitude_m = _amplitude(amplitude_m)
    h = harmonic_response(p, f, amplitude_m)
    der = harmonic_derivatives(p, f, amplitude_m, names)
    nominal = np.array([float(design_arrays(p, f)[n].mean()) if n == "c_t" else float(p.values()[n]) for n in names])
    ct_f = np.asarray(design_arrays(p, f)["c_t"], float) * np.ones_like(f)
    pv = np.array([ct_f if n == "c_t" else np.full_like(f, nominal[k]) for k, n in enumerate(names)])
    values, derivs, norm = {}, {}, {}
    for m_i, m in enumerate(METRICS):
        y = _metric(h, m)
        values[m] = y
        derivs[m] = der[:, m_i]
        with np.errstate(divide="ignore", invalid="ignore"):
            norm[m] = np.where(y != 0, der[:, m_i] * pv / y, np.nan)
    what = "sensitivity coefficients"
    _check_metrics(values, what)
    require_finite({f"∂{m}/∂p": d for m, d in derivs.items()}, what)
    for m, y in values.items():  # NaN only where y = 0, by definition
        bad = ~np.isfinite(norm[m]) & (np.broadcast_to(y, norm[m].shape) != 0)
        if np.any(bad):
            raise ResultCheckError(f"{what}: normalised coefficient of {m} not finite where {m} is not 0")
    return SensitivityCoefficients(f, float(amplitude_m), names, nominal, values, derivs, norm)


# ------------------------------------------------------------------ curves
@dataclass(frozen=True)
class SensitivityCurves:
    """Metrics against frequency while each parameter takes several values (theory §5).

    Arrays ``(n_par, n_levels, n_f)``: row k varies ``parameters[k]`` through
    ``factors × nominal`` with every other parameter at its nominal value.

    :meth:`to_dataframe` is a long table, one row per (parameter, level,
    frequency). Columns: ``frequency_hz``, ``parameter``, ``factor`` [-],
    ``value`` (the parameter's value in its SI unit, so no suffix), then the
    metrics with the unit suffix of :mod:`regensus.analysis`: ``efficiency``,
    ``body_acceleration_rms_m_s2``, ``tire_load_rms_n``, ``power_absorbed_w``,
    ``power_motor_w``.
    """

    frequency_hz: np.ndarray  #: [Hz]
    amplitude_m: float  #: road amplitude [m]
    parameters: tuple[str, ...]
    factors: np.ndarray  #: relative levels p / p_nominal [-]
    values: np.ndarray  #: absolute levels (n_par, n_levels) [SI unit of each parameter]
    efficiency: np.ndarray  #: η [-]
    body_acceleration_rms: np.ndarray  #: [m/s²]
    tire_load_rms: np.ndarray  #: [N]
    power_absorbed_w: np.ndarray  #: p_cs + p_out [W]
    power_motor_w: np.ndarray  #: p_out [W]

    def to_dataframe(self):
        """Long table: frequency_hz, parameter, factor, value and the metrics (unit-suffixed)."""
        import pandas as pd

        P, L, F = self.efficiency.shape
        k, l, j = np.meshgrid(np.arange(P), np.arange(L), np.arange(F), indexing="ij")
        return pd.DataFrame(
            {
                "frequency_hz": self.frequency_hz[j.ravel()],
                "parameter": np.asarray(self.parameters)[k.ravel()],
                "factor": self.factors[l.ravel()],
                "value": self.values[k.ravel(), l.ravel()],
                **{METRIC_COLUMNS[m]: getattr(self, m).ravel() for m in METRICS},
            }
        )

    def plot(self, axes=None, metrics=("efficiency", "body_acceleration_rms", "tire_load_rms", "power_absorbed_w")):
        """A grid: one row per metric, one column per parameter, one curve per level."""
        from regensus.plotting import new_figure

        P = len(self.parameters)
        if axes is None:
            _, axes = new_figure(len(metrics), P, figsize=(2.6 * P, 2.2 * len(metrics)), sharex=True)
        axes = np.asarray(axes).reshape(len(metrics), P)
        for r, m in enumerate(metrics):
            for k, p in enumerate(self.parameters):
                ax = axes[r, k]
                for l, fac in enumerate(self.factors):
                    ax.semilogx(
                        self.frequency_hz, getattr(self, m)[k, l], label=f"{fac:g}×", lw=1.5 if fac == 1 else 0.9
                    )
                if r == 0:
                    ax.set_title(f"varying {p}")
                if k == 0:
                    ax.set_ylabel(_LABELS[m])
                if r == len(metrics) - 1:
                    ax.set_xlabel("frequency [Hz]")
        axes[0, 0].legend(title="p / p₀")
        return axes


def sensitivity_curves(
    params,
    frequency_hz,
    amplitude_m: float = 0.01,
    parameters: Sequence[str] = DEFAULT_PARAMETERS,
    factors: Sequence[float] = (0.5, 0.75, 1.0, 1.5, 2.0),
) -> SensitivityCurves:
    """Harmonic metrics against frequency, each parameter in turn scaled by several factors.

    Parameters
    ----------
    params : SuspensionParameters or QuarterCar
        The nominal design.
    frequency_hz : float or array_like
        Excitation frequencies [Hz].
    amplitude_m : float, default 0.01
        Road amplitude ``z3`` [m].
    parameters : sequence of str, default DEFAULT_PARAMETERS
        Names of :data:`DIFFERENTIABLE` to vary, one at a time.
    factors : sequence of float, default (0.5, 0.75, 1.0, 1.5, 2.0)
        Levels ``p / p_nominal`` [-], finite and >= 0.

    Returns
    -------
    SensitivityCurves
        η [-], RMS body acceleration [m/s²], RMS tire load [N], absorbed and
        motor power [W], each of shape ``(n_par, n_levels, n_f)``.

    Raises
    ------
    ParameterError
        For an unknown name, or a level outside a parameter's range.
    SettingsError
        For bad factors, ``c_t`` varied while it follows the law, or a parameter
        whose nominal value is 0.

    Notes
    -----
    One broadcast harmonic solve over ``(n_par, n_levels, n_f)``. Row ``k`` sets
    ``parameters[k] = factor × nominal`` with the other parameters at nominal.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §4 (harmonic response), §5 (sensitivity).
    """
    p = _params(params)
    names = _check_parameters(parameters)
    try:
        fac = np.asarray(factors, dtype=float)
    except (TypeError, ValueError):
        fac = np.array([np.nan])
    if fac.ndim != 1 or fac.size == 0 or np.any(~np.isfinite(fac)) or np.any(fac < 0):
        raise SettingsError("factors must be a non-empty list of finite numbers >= 0, e.g. 0.5,1,2")
    if fac.size > MAX_LEVELS:
        raise SettingsError(f"give at most {MAX_LEVELS} factors, got {fac.size}")
    f = _frequencies(frequency_hz)
    amplitude_m = _amplitude(amplitude_m)
    require_memory(
        float(len(names)) * fac.size * f.size * _BYTES_PER_POINT,
        f"sensitivity curves of {len(names)} parameters × {fac.size} levels × {f.size} frequencies",
        "give fewer frequencies, factors or parameters",
    )
    base = base_mapping(p)
    nominal = {}
    for n in names:
        if n == "c_t":
            if p.c_t == "law":
                raise SettingsError(
                    "c_t follows the law c_t(f) in this design: vary c_t_alpha through a sweep, "
                    "or set c_t to a constant"
                )
            nominal[n] = float(p.c_t)
        else:
            nominal[n] = float(p.values()[n])
        if nominal[n] == 0.0:
            raise SettingsError(
                f"{n} is 0 in this design, so relative changes of it are all 0: "
                f"set a nominal value first (e.g. --set {n}=1000)"
            )
    P, L = len(names), fac.size
    vals = np.array([nominal[n] * fac for n in names])
    cols = {}
    for k, n in enumerate(names):
        a = np.broadcast_to(np.asarray(base.get(n, nominal[n]), float), (P, L)).copy()
        a[k] = vals[k]
        cols[n] = a[..., None]
    for n, a in cols.items():  # validate the extreme levels through params.py
        p.with_overrides({n: float(a.min())})
        p.with_overrides({n: float(a.max())})
    m = design_mapping(p, cols, validate=False)
    h = harmonic_response(m, f, amplitude_m)
    shp = (P, L, f.size)
    g = lambda name: np.broadcast_to(_metric(h, name), shp).copy()  # noqa: E731
    metrics = {mt: g(mt) for mt in METRICS}
    _check_metrics(metrics, "sensitivity curves")
    return SensitivityCurves(f, float(amplitude_m), names, fac, vals, *metrics.values())


# ------------------------------------------------------------------ global (Sobol)
@dataclass(frozen=True)
class SobolResult:
    """First-order and total Sobol indices (SALib) of several outputs (theory §5).

    Arrays ``(n_outputs, n_par)``; ``*_conf`` are the 95 % bootstrap half-widths.

    :meth:`to_dataframe` is a long table, one row per (output, parameter):
    ``output``, ``parameter``, ``low``, ``high``, ``S1``, ``S1_conf``, ``ST``,
    ``ST_conf``. The indices are dimensionless, and ``low``/``high`` are in the
    parameter's SI unit, so no column carries a suffix (:mod:`regensus.analysis`).
    The CLI prints these rows as JSON.
    """

    parameters: tuple[str, ...]
    ranges: tuple[tuple[float, float], ...]  #: (low, high) of each parameter [SI]
    outputs: tuple[str, ...]
    n_base: int  #: N of Saltelli's scheme; the model ran N (D + 2) times
    S1: np.ndarray  #: first-order indices [-]
    S1_conf: np.ndarray  #: [-]
    ST: np.ndarray  #: total-order indices [-]
    ST_conf: np.ndarray  #: [-]

    def to_dataframe(self):
        """Long table, one row per (output, parameter): range and indices [-]."""
        import pandas as pd

        rows = [
            {
                "output": o,
                "parameter": p,
                "low": self.ranges[k][0],
                "high": self.ranges[k][1],
                "S1": self.S1[i, k],
                "S1_conf": self.S1_conf[i, k],
                "ST": self.ST[i, k],
                "ST_conf": self.ST_conf[i, k],
            }
            for i, o in enumerate(self.outputs)
            for k, p in enumerate(self.parameters)
        ]
        return pd.DataFrame(rows)

    def plot(self, axes=None):
        """Bars of S1 and ST per parameter, one axis per output."""
        from regensus.plotting import flat_axes

        axs = flat_axes(axes, len(self.outputs), ncols=min(3, len(self.outputs)))
        x = np.arange(len(self.parameters))
        for ax, i in zip(axs, range(len(self.outputs))):
            ax.bar(x - 0.2, self.S1[i], 0.4, yerr=self.S1_conf[i], label="first order S1")
            ax.bar(x + 0.2, self.ST[i], 0.4, yerr=self.ST_conf[i], label="total ST")
            ax.set_xticks(x, self.parameters)
            ax.set_ylim(0, max(1.0, float(np.nanmax(self.ST[i] + self.ST_conf[i]))))
            ax.set_title(self.outputs[i])
            ax.set_ylabel("Sobol index [-]")
        axs[0].legend()
        return axs


def sobol_analysis(
    model: Callable[[dict], Mapping[str, np.ndarray]],
    ranges: Mapping[str, tuple[float, float]],
    n_base: int = 512,
    seed: int = 1,
    num_resamples: int = 100,
    progress: bool = False,
) -> SobolResult:
    """Sobol indices of a vectorised model over uniform parameter ranges (SALib, Saltelli sampling).

    Parameters
    ----------
    model : callable
        Maps a dict of ``(n,)`` arrays, one per name of ``ranges``, to a dict of
        ``(n,)`` outputs. It is called once, on all ``N (D + 2)`` samples.
    ranges : mapping of str to (float, float)
        ``{name: (low, high)}``, finite with ``low < high``.
    n_base : int, default 512
        Saltelli's ``N``, a power of 2 (to balance the Sobol' sequence).
    seed : int, default 1
        Seed of the sampling and of the bootstrap.
    num_resamples : int, default 100
        Bootstrap resamples for the confidence intervals.
    progress : bool, default False
        Show a progress bar (outputs analysed, ETA) on an interactive stderr once the model has run.

    Returns
    -------
    SobolResult
        ``S1``, ``ST`` and their 95 % half-widths, shape ``(n_outputs, n_par)``.

    Raises
    ------
    SettingsError
        For no ranges, a bad range, ``n_base`` not a power of 2 in [2, MAX_SOBOL_BASE], or a
        model that does not return one finite value per run for each output.
    ResultCheckError
        For indices that are not finite.

    Warns
    -----
    PlausibilityWarning
        For an output that is constant over the ranges (its indices are undefined): it is left out.

    Notes
    -----
    First-order ``S1_i = V[E(Y | X_i)] / V(Y)`` and total
    ``ST_i = E[V(Y | X_~i)] / V(Y)``, estimated from ``N (D + 2)`` model
    evaluations of a Saltelli sample (no second-order indices).

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §5.
    """
    if not callable(model):
        raise SettingsError(f"model must be a function of a dict of arrays, got {type(model).__name__}")
    problem, X, num_resamples, seed = _saltelli_sample(ranges, n_base, seed, num_resamples)
    Y = model({n: X[:, k] for k, n in enumerate(problem["names"])})
    if not isinstance(Y, Mapping) or not Y:
        raise SettingsError("the model must return a non-empty dict of output arrays")
    with progress_bar(len(Y), "Sobol indices: outputs analysed", progress) as advance:
        return _sobol_of(problem, X.shape[0], Y, n_base, seed, num_resamples, advance)


def _saltelli_sample(ranges, n_base, seed, num_resamples) -> tuple[dict, np.ndarray, int, int]:
    """Check the Sobol settings; the SALib problem, the Saltelli sample ``(N (D + 2), D)``, resamples and seed."""
    from SALib.sample import sobol as sobol_sample

    if not isinstance(ranges, Mapping):
        raise SettingsError(f"ranges must be a mapping {{name: (low, high)}}, got {type(ranges).__name__}")
    names = tuple(ranges)
    if not names:
        raise SettingsError("give at least one parameter range")
    bounds = []
    for n in names:
        try:
            lo, hi = (float(v) for v in ranges[n])
        except (TypeError, ValueError):
            raise SettingsError(f"range of {n} must be two numbers (low, high), got {ranges[n]!r}") from None
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise SettingsError(f"range of {n} must satisfy low < high (finite), got ({lo}, {hi})")
        bounds.append((lo, hi))
    n_base = check_count("n_base", n_base, 2, MAX_SOBOL_BASE, "Saltelli's N; the model runs N (D + 2) times")
    if n_base & (n_base - 1):
        raise SettingsError(f"n_base must be a power of 2 (e.g. 256, 512, 1024), got {n_base}")
    num_resamples = check_count("num_resamples", num_resamples, 1, MAX_RESAMPLES)
    n_runs = n_base * (len(names) + 2)
    require_memory(
        float(n_runs) * (2 * len(names) + 64) * 8,
        f"Sobol sample of {n_runs} model runs",
        "lower n_base (--sobol-samples)",
    )
    problem = {"num_vars": len(names), "names": list(names), "bounds": [list(b) for b in bounds]}
    seed = check_seed(seed)
    X = sobol_sample.sample(problem, n_base, calc_second_order=False, seed=seed)
    return problem, X, num_resamples, seed


def _sobol_of(problem, n_runs, Y, n_base, seed, num_resamples, advance) -> SobolResult:
    """The indices of the model outputs ``Y`` on the Saltelli sample; ``advance()`` once per output."""
    from SALib.analyze import sobol as sobol_analyze

    Y = {str(o): np.asarray(v, float) for o, v in Y.items()}
    for o, v in Y.items():
        if v.shape != (n_runs,):
            raise SettingsError(f"model output '{o}' has shape {v.shape}, expected ({n_runs},), one value per run")
    require_finite(Y, "Sobol model outputs")
    outs = []
    for o, v in Y.items():
        spread = float(np.ptp(v))
        if spread <= 1e-12 * float(np.max(np.abs(v))) or spread == 0.0:
            plausibility(
                f"Sobol analysis: output {o} is constant over the ranges, so its indices are undefined; it is left out"
            )
            advance()
        else:
            outs.append(o)
    if not outs:
        raise SettingsError("every Sobol output is constant over these ranges: widen them or choose other outputs")
    res = []
    for o in outs:
        res.append(
            sobol_analyze.analyze(problem, Y[o], calc_second_order=False, num_resamples=num_resamples, seed=seed)
        )
        advance(description=f"Sobol indices: {o} analysed")
    st = lambda key: np.array([r[key] for r in res])  # noqa: E731
    names, bounds = tuple(problem["names"]), tuple(tuple(b) for b in problem["bounds"])
    out = SobolResult(names, bounds, tuple(outs), int(n_base), st("S1"), st("S1_conf"), st("ST"), st("ST_conf"))
    require_finite({"S1": out.S1, "S1_conf": out.S1_conf, "ST": out.ST, "ST_conf": out.ST_conf}, "Sobol indices")
    return out


def sobol_indices(
    params,
    ranges: Mapping[str, tuple[float, float]],
    frequencies_hz: Sequence[float] = (1.0, 10.0),
    amplitude_m: float = 0.01,
    road_class: str | None = "C",
    speed_m_s: float = 16.667,
    n_base: int = 256,
    seed: int = 1,
    n_points: int = 1001,
    progress: bool = False,
) -> SobolResult:
    """Global sensitivity of recovery, comfort and road holding: Sobol indices over parameter ranges.

    Parameters
    ----------
    params : SuspensionParameters or QuarterCar
        The design whose other parameters stay fixed.
    ranges : mapping of str to (float, float)
        ``{name: (low, high)}`` of canonical parameters [SI], sampled uniformly.
    frequencies_hz : sequence of float, default (1.0, 10.0)
        Sine frequencies [Hz] at which η is an output. Empty for none.
    amplitude_m : float, default 0.01
        Sine road amplitude [m].
    road_class : str or None, default "C"
        ISO 8608 class of the random-road outputs, or ``None`` for none.
    speed_m_s : float, default 16.667
        Vehicle speed on the random road [m/s].
    n_base : int, default 256
        Saltelli's ``N``, a power of 2.
    seed : int, default 1
        Seed of the sampling and of the bootstrap.
    n_points : int, default 1001
        Spectral grid of the random-road integrals.
    progress : bool, default False
        Show a progress bar on an interactive stderr: the model runs in blocks of
        :data:`SOBOL_BLOCK_RUNS` samples, then each output is analysed (one step each, ETA).

    Returns
    -------
    SobolResult
        Outputs ``efficiency_at_<f>hz`` [-] and ``rr_body_acceleration_rms``
        [m/s²], ``rr_tire_load_rms`` [N], ``rr_power_motor_w`` [W],
        ``rr_efficiency`` [-].

    Raises
    ------
    ParameterError
        For an unknown name or a range end out of the parameter's range.
    SettingsError
        For no outputs (no frequencies and no road class) or a bad range.

    Notes
    -----
    η from the harmonic response at each frequency; the random-road metrics
    by spectral integration of the ISO 8608 PSD. See :func:`sobol_analysis`.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §2 (ISO 8608 PSD), §4 (harmonic response), §5 (sensitivity).
    """
    p = _params(params)
    ranges = check_ranges(p, ranges)
    f = _sobol_frequencies(frequencies_hz)
    amplitude_m = _amplitude(amplitude_m)
    n_points = check_count("n_points", n_points, 3, MAX_RANDOM_ROAD_POINTS)
    if road_class is None and not f.size:
        raise SettingsError("nothing to analyse: give frequencies or a road class")
    model = _sobol_model(p, f, amplitude_m, road_class, speed_m_s, n_points)
    problem, X, num_resamples, seed = _saltelli_sample(ranges, n_base, seed, 100)
    n_runs = X.shape[0]
    n_blocks = -(-n_runs // SOBOL_BLOCK_RUNS)
    n_outputs = f.size + (4 if road_class is not None else 0)
    with progress_bar(n_blocks + n_outputs, f"Sobol indices: {n_runs} model runs", progress) as advance:
        parts = []
        for start in range(0, n_runs, SOBOL_BLOCK_RUNS):  # rows are independent: blocks give the same numbers
            parts.append(model({n: X[start : start + SOBOL_BLOCK_RUNS, k] for k, n in enumerate(problem["names"])}))
            advance(description=f"Sobol indices: {min(start + SOBOL_BLOCK_RUNS, n_runs)} of {n_runs} model runs")
        Y = {o: np.concatenate([q[o] for q in parts]) for o in parts[0]}
        return _sobol_of(problem, n_runs, Y, n_base, seed, num_resamples, advance)


def _sobol_frequencies(frequencies_hz) -> np.ndarray:
    """The Sobol η outputs' frequencies [Hz]: a 1-D list of at most :data:`MAX_SOBOL_FREQUENCIES`, finite, > 0
    (empty: no harmonic outputs)."""
    try:
        f = np.atleast_1d(np.asarray(frequencies_hz, dtype=float))
    except (TypeError, ValueError):
        raise SettingsError("frequencies_hz must be numbers [Hz]") from None
    if f.ndim != 1 or f.size > MAX_SOBOL_FREQUENCIES:
        raise SettingsError(f"give at most {MAX_SOBOL_FREQUENCIES} Sobol frequencies as a 1-D list, got {f.size}")
    if f.size and (not np.all(np.isfinite(f)) or np.any(f <= 0)):
        raise SettingsError("Sobol frequencies must be finite and > 0 Hz")
    return f


def _sobol_model(p, f: np.ndarray, amplitude_m: float, road_class, speed_m_s: float, n_points: int):
    """The model the Sobol analysis samples: a block of designs (a column per parameter) to its outputs, η at each
    frequency of ``f`` (the sine of ``amplitude_m``) and, with ``road_class``, the random road's four metrics."""

    def model(cols):
        m = design_mapping(p, {k: v[:, None] for k, v in cols.items()}, validate=False)
        out = {}
        if f.size:
            h = harmonic_response(m, f, amplitude_m)
            eta = np.broadcast_to(h.efficiency, (len(next(iter(cols.values()))), f.size))
            for j, fj in enumerate(f):
                out[f"efficiency_at_{fj:g}hz"] = eta[:, j]
        if road_class is not None:
            flat = design_mapping(p, cols, validate=False)
            rr = random_road_metrics(flat, road_class, speed_m_s, n_points=n_points)
            for k in ("body_acceleration_rms", "tire_load_rms", "power_motor_w", "efficiency"):
                out[f"rr_{k}"] = rr[k]
        return out

    return model
