"""Harmonic (steady-state sine) energy analysis of the quarter car (theory §4).

For ``z_g = z3 sin ωt`` the complex 2×2 system
``(K − ω² M + jω C) Z = [0, (k_t + jω c_t) z3]ᵀ`` gives the body and wheel
amplitudes ``z1``, ``z2``; stroke ``x1 = z1 − z2``, tire deflection
``x2 = z2 − z3`` and the mean powers

    p_cs = c_s ω² |x1|² / 2,  p_ct = c_t ω² |x2|² / 2,  p_out = c_e ω² |x1|² / 2
    η    = p_out / (p_cs + p_ct + p_out)

The inerter ``b`` of study A enters ``M`` (theory §1.3) and stores but does not
dissipate energy. Everything broadcasts: design parameters and frequencies
may be arrays of any broadcast-compatible shapes (``(n_designs, 1)`` against
``(n_freq,)`` gives ``(n_designs, n_freq)``). The kernel is compiled (numba), reads broadcast views
without copying and solves the 2×2 system in closed form (Cramer's rule); a small problem in a process
that has not loaded numba runs the same source interpreted (:mod:`regensus.jit`).
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass, fields

import numpy as np

from regensus.checks import (
    G_ACC,
    check_road_amplitude,
    check_stroke,
    check_tire_contact,
    require_finite,
    require_fraction,
)
from regensus.errors import ParameterError, ResultCheckError, SettingsError
from regensus.jit import interpret, interpreted, njit
from regensus.parameters.suspension import SuspensionParameters
from regensus.quantities import column_name
from regensus.roads.checks import check_array

#: design variables of the harmonic kernel, in argument order
DESIGN_VARIABLES = ("m_s", "m_u", "k_s", "k_t", "c_s", "c_e", "b", "c_t")


class HarmonicOutput(enum.IntEnum):
    """The per-point outputs of the harmonic kernel: slots of ``v`` in :func:`_point` and rows of
    its ``out``; each is named after the :class:`HarmonicResult` field it fills (unit in the name)."""

    body_amplitude_m = 0  #: |z1|
    wheel_amplitude_m = 1  #: |z2|
    stroke_amplitude_m = 2  #: |x1| = |z1 − z2|
    tire_deflection_amplitude_m = 3  #: |x2| = |z2 − z3|
    power_damper_w = 4  #: p_cs
    power_motor_w = 5  #: p_out (c_e)
    power_tire_w = 6  #: p_ct
    efficiency = 7  #: η (at A = 0 its limit, the ratio at any amplitude)
    body_acceleration_peak = 8  #: ω² |z1| [m/s²]
    tire_load_peak = 9  #: |k_t + jω c_t| |x2| [N]


_N_OUT = len(HarmonicOutput)
#: total mean power [W] below which η is taken from the unit-amplitude solve (the powers, ∝ A², have
#: lost their precision to underflow; η = p_out / Σp does not depend on A)
_TINY_POWER = 1e-250
#: the summary kernel's extra slot after the outputs: p_cs + p_out (HarmonicResult.power_absorbed_w)
_POWER_ABSORBED = _N_OUT


class _Reduction(enum.IntEnum):
    """First axis of the summary kernel's ``out``."""

    mean = 0  #: mean over the frequencies
    max = 1  #: maximum over the frequencies


@njit(cache=True, inline="always", error_model="numpy")
def _abs2(z):
    return z.real * z.real + z.imag * z.imag


@njit(cache=True, inline="always", fastmath=True, error_model="numpy")
def solve_point(m_s, m_u, k_s, k_t, c_s, c_e, b, c_t, w, z3):
    """The 2×2 system ``D Z = [0, (k_t + jω c_t) z3]ᵀ`` of theory §4 at ω = ``w`` [rad/s], solved by Cramer's
    rule: returns (d11, d12, d22, k_t + jω c_t, det D, z1, z2). The division by det D is a multiplication by
    conj(det)/|det|² (no complex division). Shared by this kernel and the sensitivity kernel."""
    w2 = w * w
    c = c_s + c_e
    d11 = complex(k_s - w2 * (m_s + b), w * c)
    d12 = complex(-k_s + w2 * b, -w * c)
    d22 = complex(k_s + k_t - w2 * (m_u + b), w * (c + c_t))
    kt_c = complex(k_t, w * c_t)
    det = d11 * d22 - d12 * d12
    g = kt_c * det.conjugate() * (z3 / _abs2(det))
    return d11, d12, d22, kt_c, det, -d12 * g, d11 * g


@njit(cache=True, inline="always", fastmath=True, error_model="numpy")
def _point(m_s, m_u, k_s, k_t, c_s, c_e, b, c_t, f, z3, v):
    """The quantities of one point (:class:`HarmonicOutput`: amplitudes, powers, η; :func:`solve_point`) into ``v``."""
    w = 2.0 * math.pi * f
    w2 = w * w
    d11, d12, d22, kt_c, det, z1, z2 = solve_point(m_s, m_u, k_s, k_t, c_s, c_e, b, c_t, w, z3)
    x1s = _abs2(z1 - z2)
    x2s = _abs2(z2 - z3)
    x2 = math.sqrt(x2s)
    q1 = 0.5 * w2 * x1s
    p_cs = c_s * q1
    p_ce = c_e * q1
    p_ct = 0.5 * c_t * w2 * x2s
    tot = p_cs + p_ce + p_ct
    a1 = math.sqrt(_abs2(z1))
    v[HarmonicOutput.body_amplitude_m] = a1
    v[HarmonicOutput.wheel_amplitude_m] = math.sqrt(_abs2(z2))
    v[HarmonicOutput.stroke_amplitude_m] = math.sqrt(x1s)
    v[HarmonicOutput.tire_deflection_amplitude_m] = x2
    v[HarmonicOutput.power_damper_w] = p_cs
    v[HarmonicOutput.power_motor_w] = p_ce
    v[HarmonicOutput.power_tire_w] = p_ct
    if tot > _TINY_POWER:
        eta = p_ce / tot
    else:  # powers underflowed (a tiny amplitude) or A = 0: η does not depend on A, take it at 1 m
        u1, u2 = solve_point(m_s, m_u, k_s, k_t, c_s, c_e, b, c_t, w, 1.0)[5:]
        x1u = _abs2(u1 - u2)
        tot_u = (c_s + c_e) * x1u + c_t * _abs2(u2 - 1.0)
        eta = c_e * x1u / tot_u if tot_u > 0.0 else 0.0
    v[HarmonicOutput.efficiency] = eta
    v[HarmonicOutput.body_acceleration_peak] = w2 * a1
    v[HarmonicOutput.tire_load_peak] = math.sqrt(_abs2(kt_c)) * x2


@njit(cache=True, boundscheck=False, fastmath=True, nogil=True, error_model="numpy")
def _harmonic_kernel(m_s, m_u, k_s, k_t, c_s, c_e, b, c_t, f, z3, out):
    """:func:`_point` at every point of 2-D inputs (broadcast views, zero strides: nothing is copied).

    ``out`` is (_N_OUT, rows, cols), rows in :class:`HarmonicOutput` order. Returns the sum of every
    output written (all are >= 0: it is finite exactly when each one is, short of overflow of the sum)
    and the least and largest η, for the result's own check without another pass over ``out``.
    """
    v = np.empty(_N_OUT)
    total = 0.0
    eta_lo = np.inf
    eta_hi = -np.inf
    for i in range(f.shape[0]):
        for j in range(f.shape[1]):
            _point(
                m_s[i, j],
                m_u[i, j],
                k_s[i, j],
                k_t[i, j],
                c_s[i, j],
                c_e[i, j],
                b[i, j],
                c_t[i, j],
                f[i, j],
                z3[i, j],
                v,
            )
            for k in range(_N_OUT):
                out[k, i, j] = v[k]
                total += v[k]
            eta_lo = min(eta_lo, v[HarmonicOutput.efficiency])
            eta_hi = max(eta_hi, v[HarmonicOutput.efficiency])
    return total, eta_lo, eta_hi


@njit(cache=True, boundscheck=False, fastmath=True, nogil=True, error_model="numpy")
def _summary_kernel(m_s, m_u, k_s, k_t, c_s, c_e, b, c_t, f, z3, rows, scale, out):
    """Mean and maximum over the frequencies ``f`` (nf,) of selected quantities, per design.

    Designs are 1-D (n,) views, ``c_t`` is (n, nf); quantity q is ``v[rows[q]] * scale[q]``, v the
    :class:`HarmonicOutput` slots and ``v[_POWER_ABSORBED] = p_cs + p_out``; ``out`` is (2, n_q, n):
    :class:`_Reduction` mean, then max (each row contiguous). No (n, nf) intermediate is stored.
    """
    nf = f.shape[0]
    nq = rows.shape[0]
    v = np.empty(_POWER_ABSORBED + 1)
    acc = np.empty(nq)
    top = np.empty(nq)
    for i in range(m_s.shape[0]):
        for q in range(nq):
            acc[q] = 0.0
            top[q] = -np.inf
        for j in range(nf):
            _point(m_s[i], m_u[i], k_s[i], k_t[i], c_s[i], c_e[i], b[i], c_t[i, j], f[j], z3, v)
            v[_POWER_ABSORBED] = v[HarmonicOutput.power_damper_w] + v[HarmonicOutput.power_motor_w]
            for q in range(nq):
                x = v[rows[q]] * scale[q]
                acc[q] += x
                if x > top[q]:
                    top[q] = x
        for q in range(nq):
            out[_Reduction.mean, q, i] = acc[q] / nf
            out[_Reduction.max, q, i] = top[q]


def _solve(views, out) -> tuple[float, float, float]:
    """The kernel over 2-D views into ``out``: interpreted for a small problem while numba is not loaded
    (:func:`regensus.jit.interpret`: `regensus harmonic` and `random` answer without loading numba), compiled
    otherwise or on an edge the interpreter signals where numba's arithmetic gives inf/NaN."""
    if interpret(out[0].size):
        try:
            with np.errstate(all="ignore"):  # numba's error_model="numpy": inf and NaN, no warnings
                return interpreted(_harmonic_kernel)(*views, out)
        except (ZeroDivisionError, OverflowError, ValueError):
            pass
    return _harmonic_kernel(*views, out)


def _run_kernel(arrays, what: str = "harmonic response") -> np.ndarray:
    """Broadcast the inputs, view them as 2-D (no copy where possible), run the kernel, check its outputs
    (finite, 0 <= η <= 1: ResultCheckError)."""
    try:
        shape = np.broadcast_shapes(*(a.shape for a in arrays))
    except ValueError:
        shapes = dict(zip((*DESIGN_VARIABLES, "frequency", "amplitude"), (a.shape for a in arrays), strict=True))
        raise SettingsError(
            "the design variables, frequencies and amplitudes must broadcast to one shape, got "
            + ", ".join(f"{k} {v}" for k, v in shapes.items() if v)
        ) from None
    shape2 = (int(np.prod(shape[:-1], dtype=np.int64)), shape[-1]) if len(shape) >= 1 else (1, 1)
    views = [np.broadcast_to(a, shape).reshape(shape2) for a in arrays]
    out = np.empty((_N_OUT,) + shape2)
    total, eta_lo, eta_hi = _solve(views, out)
    out = out.reshape((_N_OUT,) + shape)
    if not math.isfinite(total):  # name what is not finite (one more pass, only on failure)
        require_finite({q.name: out[q] for q in HarmonicOutput}, what)
        require_finite({"outputs": out}, what)  # a sum that overflowed: the outputs are beyond floating point
    if out[0].size:
        require_fraction("efficiency", eta_lo if eta_lo < 0 else eta_hi, what)
    return out


#: units of the HarmonicResult quantities whose names do not end with one already
_RESULT_UNITS = {
    "body_acceleration_peak": "m/s²",
    "tire_load_peak": "N",
    "body_acceleration_rms": "m/s²",
    "tire_load_rms": "N",
}


@dataclass(frozen=True)
class HarmonicResult:
    """Steady-state response to ``x_g = amplitude·sin(2πft)`` (theory §4). Arrays broadcast over designs × frequencies."""

    frequency_hz: np.ndarray  #: excitation frequency [Hz]
    road_amplitude_m: np.ndarray  #: road displacement amplitude z3 [m]
    body_amplitude_m: np.ndarray  #: |z1| [m]
    wheel_amplitude_m: np.ndarray  #: |z2| [m]
    stroke_amplitude_m: np.ndarray  #: |x1| = |z1 − z2| [m]
    tire_deflection_amplitude_m: np.ndarray  #: |x2| = |z2 − z3| [m]
    power_damper_w: np.ndarray  #: p_cs, mean power dissipated by c_s [W]
    power_motor_w: np.ndarray  #: p_out, mean power absorbed by c_e (recoverable) [W]
    power_tire_w: np.ndarray  #: p_ct, mean power dissipated by c_t [W]
    efficiency: np.ndarray  #: η = p_out / (p_cs + p_ct + p_out) [-]
    body_acceleration_peak: np.ndarray  #: ω² |z1| [m/s²]
    tire_load_peak: np.ndarray  #: |k_t + jω c_t| |x2| [N]
    power_load_w: np.ndarray  #: part of p_out delivered to R_load, p_out·R_load/(R_int + R_load) [W]

    @property
    def body_acceleration_rms(self) -> np.ndarray:
        """RMS body acceleration [m/s²] (peak / √2)."""
        return self.body_acceleration_peak / math.sqrt(2.0)

    @property
    def tire_load_rms(self) -> np.ndarray:
        """RMS dynamic tire load [N] (peak / √2)."""
        return self.tire_load_peak / math.sqrt(2.0)

    @property
    def power_absorbed_w(self) -> np.ndarray:
        """Mean power absorbed by the suspension's damping elements, p_cs + p_out [W]."""
        return self.power_damper_w + self.power_motor_w

    @property
    def power_dissipated_total_w(self) -> np.ndarray:
        """Mean power into every damping element, tire included: p_cs + p_ct + p_out [W]."""
        return self.power_damper_w + self.power_motor_w + self.power_tire_w

    def to_dataframe(self):
        """A pandas DataFrame, one row per point (arrays flattened, frequency first), unit-suffixed columns.

        ``frequency_hz``, ``road_amplitude_m``, ``body_amplitude_m``, …, ``efficiency``,
        ``body_acceleration_peak_m_s2``, ``tire_load_peak_n``, ``power_load_w``,
        ``body_acceleration_rms_m_s2``, ``tire_load_rms_n``, ``power_absorbed_w``
        (:func:`regensus.quantities.column_name`).
        """
        import pandas as pd

        names = [f.name for f in fields(self)] + ["body_acceleration_rms", "tire_load_rms", "power_absorbed_w"]
        return pd.DataFrame({column_name(n, _RESULT_UNITS.get(n, "")): np.ravel(getattr(self, n)) for n in names})


def design_arrays(params: SuspensionParameters | Mapping[str, object], frequency_hz) -> dict[str, np.ndarray]:
    """Kernel inputs from a parameter set or a mapping of arrays (canonical names).

    A mapping must give ``m_s, m_u, k_s, k_t`` and may give ``c_s, c_e, b``
    (default 0) and ``c_t`` (number, default 0) or ``c_t_alpha``/``c_t_beta``
    for the law. The law ``c_t(f)`` is evaluated at the excitation frequency.
    """
    f = np.asarray(frequency_hz, dtype=float)
    if not isinstance(params, (SuspensionParameters, Mapping)):
        raise ParameterError(
            f"params must be SuspensionParameters or a mapping of design arrays, got {type(params).__name__}; "
            "use QuarterCar.from_preset(name).params"
        )
    if isinstance(params, SuspensionParameters):
        v = params.values()
        d = {k: np.asarray(v[k], dtype=float) for k in DESIGN_VARIABLES[:-1]}
        d["c_t"] = np.asarray(params.tire_damping_at(f) if params.c_t == "law" else float(params.c_t))
        return d
    unknown = set(params) - set(DESIGN_VARIABLES) - {"c_t_alpha", "c_t_beta", "load_fraction"}
    if unknown:
        raise ParameterError(
            f"unknown design variable(s) {sorted(unknown)}; valid: {', '.join(DESIGN_VARIABLES)}, c_t_alpha, c_t_beta"
        )
    d = {}
    for k in DESIGN_VARIABLES[:-1]:
        if k in params:
            d[k] = _design_array(k, params[k])
        elif k in ("m_s", "m_u", "k_s", "k_t"):
            raise ParameterError(f"design mapping is missing {k}")
        else:
            d[k] = np.asarray(0.0)
    if "c_t_alpha" in params:
        if np.any(f <= 0):
            raise ParameterError("the tire damping law c_t(f) needs frequencies > 0 Hz")
        alpha = _design_array("c_t_alpha", params["c_t_alpha"])
        beta = _design_array("c_t_beta", params.get("c_t_beta", -0.9667))
        try:
            with np.errstate(all="ignore"):
                d["c_t"] = alpha * f**beta
        except ValueError:
            raise ParameterError(
                f"c_t_alpha {alpha.shape}, c_t_beta {beta.shape} and the frequencies {f.shape} do not broadcast"
            ) from None
    else:
        d["c_t"] = _design_array("c_t", params.get("c_t", 0.0))
    for k, a in d.items():
        if not np.all(np.isfinite(a)):
            raise ParameterError(f"design variable {k} has non-finite values")
        if np.any(a < 0) or (k in ("m_s", "m_u", "k_s", "k_t") and np.any(a <= 0)):
            raise ParameterError(
                f"design variable {k} must be {'> 0' if k in ('m_s', 'm_u', 'k_s', 'k_t') else '>= 0'}"
            )
    return d


def _design_array(name: str, value) -> np.ndarray:
    """A design variable as a float array, or a one-line ParameterError."""
    if isinstance(value, (str, bytes, bool)) or value is None:
        raise ParameterError(f"design variable {name} must be a number or an array of numbers, got {value!r}")
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ParameterError(
            f"design variable {name} must be a number or an array of numbers, got {type(value).__name__}"
        ) from None


def harmonic_response(params, frequency_hz, amplitude_m=1.0) -> HarmonicResult:
    """Steady-state amplitudes, powers and η for sine road input (theory §4).

    Parameters
    ----------
    params : SuspensionParameters or mapping of array_like
        One design, or a mapping of design arrays (see :func:`design_arrays`).
    frequency_hz : array_like
        Excitation frequency [Hz], finite and > 0, any shape.
    amplitude_m : array_like, default 1.0
        Road displacement amplitude z3 [m], finite and >= 0, any shape.

    Returns
    -------
    HarmonicResult
        Arrays broadcast over the designs, frequencies and amplitudes.

    Raises
    ------
    ParameterError
        For ``params`` of another type, or a design variable that is missing, not a
        number, not finite or out of range.
    SettingsError
        For frequencies or amplitudes that are not numbers, not finite or out of range (the
        CLI bounds them further, theory §8.10).
    ResultCheckError
        When an output is not finite, or the efficiency lies outside [0, 1].

    Notes
    -----
    No plausibility warnings here (the spectral integration calls this at unit
    amplitude); :func:`check_plausibility` gives them for one design.
    """
    f = check_array("frequencies", frequency_hz, lo=0.0, strict=True, unit="Hz")
    z3 = check_array("road amplitude", amplitude_m, lo=0.0, unit="m")
    if isinstance(params, SuspensionParameters):
        params.require_linear_damper("the harmonic response")
    d = design_arrays(params, f)
    _check_magnitudes(d, f, "harmonic response")
    o = _run_kernel([d[k] for k in DESIGN_VARIABLES] + [f, z3])
    shape = o.shape[1:]
    f, z3 = np.broadcast_to(f, shape), np.broadcast_to(z3, shape)
    lf = _load_fraction(params)
    return HarmonicResult(
        frequency_hz=f,
        road_amplitude_m=z3,
        **{q.name: o[q] for q in HarmonicOutput},
        power_load_w=o[HarmonicOutput.power_motor_w] * lf,
    )


#: Largest entry of the dynamic stiffness ``K − ω² M + jω C`` [N/m] the closed-form solve takes: its
#: determinant's squared modulus (≤ 16 × this⁴) must stay below the float64 maximum, 1.8e308.
MAX_DYNAMIC_STIFFNESS = 1e75


def _check_magnitudes(d: dict[str, np.ndarray], f: np.ndarray, what: str) -> None:
    """ResultCheckError before the solve if ``|det D|²`` could overflow: the compiled Cramer's rule would then
    return amplitudes of exactly 0 (a silent wrong answer), not inf. One max per input, not per point."""
    if f.size == 0:
        return
    with np.errstate(all="ignore"):
        w = 2.0 * math.pi * float(np.max(f))
        mx = {k: float(np.max(v)) if v.size else 0.0 for k, v in d.items()}
        bound = (
            w * w * (mx["m_s"] + mx["m_u"] + 2.0 * mx["b"])
            + 2.0 * mx["k_s"]
            + mx["k_t"]
            + w * (2.0 * (mx["c_s"] + mx["c_e"]) + mx["c_t"])
        )
    if not bound <= MAX_DYNAMIC_STIFFNESS:
        raise ResultCheckError(
            f"{what}: the dynamic stiffness reaches {bound:.3g} N/m at {float(np.max(f)):.3g} Hz, beyond what the "
            "closed-form solve represents in floating point: lower the frequencies or bring the parameters back "
            "towards physical values"
        )


def check_plausibility(result: HarmonicResult, params: SuspensionParameters, what: str = "harmonic response") -> None:
    """Warn when a harmonic response of one design lies where the model or its input is implausible.

    Parameters
    ----------
    result : HarmonicResult
        A response of ``params`` (any shape: the largest values are checked).
    params : SuspensionParameters
        The design (its masses give the static tire load).
    what : str, default "harmonic response"
        What the warnings name.

    Warns
    -----
    PlausibilityWarning
        For a road amplitude above :data:`regensus.checks.MAX_PLAUSIBLE_ROAD_AMPLITUDE_M`, a
        dynamic tire-load amplitude above the static load ``(m_s + m_u) g`` (the tire would leave
        the road) or a stroke amplitude beyond :data:`regensus.checks.TYPICAL_TRAVEL_M`.
    """
    if not isinstance(params, SuspensionParameters) or result.frequency_hz.size == 0:
        return
    check_road_amplitude(float(np.max(result.road_amplitude_m)), what)
    check_tire_contact(float(np.max(result.tire_load_peak)), (params.m_s + params.m_u) * G_ACC, what)
    check_stroke(float(np.max(result.stroke_amplitude_m)), what)


def load_fraction(params) -> np.ndarray:
    """The part of the motor's power delivered to ``R_load`` [-] of one design or a mapping's designs."""
    return _load_fraction(params)


def _load_fraction(params) -> np.ndarray:
    if isinstance(params, SuspensionParameters):
        return np.asarray(params.load_fraction)
    lf = _design_array("load_fraction", params.get("load_fraction", 1.0))
    if not (np.all(np.isfinite(lf)) and np.all(lf >= 0) and np.all(lf <= 1)):
        raise ParameterError("design variable load_fraction must be in [0, 1]")
    return lf


#: quantities :func:`harmonic_summary` can reduce: name -> (slot of the per-point values, scale;
#: None: the load fraction)
_SUMMARY_ROWS = {
    **{q.name: (q, 1.0) for q in HarmonicOutput},
    "body_acceleration_rms": (HarmonicOutput.body_acceleration_peak, 1.0 / math.sqrt(2.0)),
    "tire_load_rms": (HarmonicOutput.tire_load_peak, 1.0 / math.sqrt(2.0)),
    "power_absorbed_w": (_POWER_ABSORBED, 1.0),
    "power_load_w": (HarmonicOutput.power_motor_w, None),
}


def harmonic_summary(params, frequency_hz, amplitude_m, outputs) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Mean and maximum over ``frequency_hz`` of each of ``outputs`` (names of :class:`HarmonicResult`
    quantities), for a mapping of 1-D design arrays (n,) (or scalars): ``{name: (mean (n,), max (n,))}``.

    The same per-point solve as :func:`harmonic_response`, reduced inside the compiled kernel so
    that no designs × frequencies array is stored (the memory-bound part of large sweeps).
    """
    f = np.atleast_1d(check_array("frequencies", frequency_hz, lo=0.0, strict=True, unit="Hz"))
    if f.ndim != 1:
        raise SettingsError("frequencies must be a 1-D array of finite values > 0 Hz")
    z3_arr = check_array("road amplitude", amplitude_m, lo=0.0, unit="m")
    if z3_arr.size != 1:
        raise SettingsError(f"harmonic_summary takes one road amplitude [m], got {z3_arr.size} values")
    z3 = float(z3_arr.reshape(-1)[0])
    if isinstance(outputs, str):
        outputs = [outputs]
    unknown = [o for o in outputs if o not in _SUMMARY_ROWS]
    if unknown:
        raise SettingsError(f"unknown output(s) {unknown}; valid: {', '.join(_SUMMARY_ROWS)}")
    d = design_arrays(params, f)
    _check_magnitudes(d, f, "harmonic summary")
    n = int(np.broadcast_shapes(*(np.shape(d[k]) for k in DESIGN_VARIABLES[:-1]), (1,))[0])
    # writable contiguous arrays (n floats each, copied if need be): one compiled specialisation of the
    # kernel whichever parameters vary (numba types read-only and strided arrays apart)
    design = [
        np.require(np.broadcast_to(np.reshape(d[k], -1) if np.ndim(d[k]) else d[k], (n,)), float, ["C", "W"])
        for k in DESIGN_VARIABLES[:-1]
    ]
    ct = np.asarray(d["c_t"], dtype=float)
    ct = np.broadcast_to(ct.reshape(ct.shape[0], -1) if ct.ndim == 2 else ct, (n, f.size))
    lf = float(_load_fraction(params))
    slots = [_SUMMARY_ROWS[o] for o in outputs]  # (slot, scale) per output
    rows = np.array([slot for slot, _ in slots], dtype=np.int64)
    scale = np.array([lf if sc is None else sc for _, sc in slots])
    out = np.empty((len(_Reduction), len(outputs), n))
    _summary_kernel(*design, ct, np.require(f, float, ["C", "W"]), z3, rows, scale, out)
    with np.errstate(all="ignore"):
        if not np.isfinite(float(np.sum(np.abs(out)))):
            require_finite({o: out[:, q] for q, o in enumerate(outputs)}, "harmonic summary")
            require_finite({"outputs": out}, "harmonic summary")
    if "efficiency" in outputs and n:
        e = out[:, list(outputs).index("efficiency")]
        lo, hi = float(np.min(e)), float(np.max(e))
        require_fraction("efficiency", lo if lo < 0 else hi, "harmonic summary")
    return {o: (out[_Reduction.mean, q], out[_Reduction.max, q]) for q, o in enumerate(outputs)}
