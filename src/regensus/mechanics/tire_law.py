"""A realisable time-domain tire damping: the law ``c_t(f) = α f^β`` as a passive network (theory §10.7).

The law ``c_t(f) = α f^β`` (theory §1.2) is a frequency-dependent damper: it
has no time-domain form of its own. Over a band ``[f_lo, f_hi]`` it is
approximated by a passive, realisable network in parallel with the tire
spring: a dashpot ``c_0`` plus ``N`` Maxwell branches (spring ``k_i`` in
series with damper ``c_i``, relaxation time ``τ_i = c_i / k_i``). The network's
complex stiffness is::

    K(jω) = k_t' + jω c_0 + Σ k_i jωτ_i / (1 + jωτ_i)
          = k_t' + k'(ω) + jω c_eq(ω),
    c_eq(ω) = c_0 + Σ c_i / (1 + (ωτ_i)²),
    k'(ω)   = Σ k_i (ωτ_i)² / (1 + (ωτ_i)²).

The fit fixes ``τ_i`` log-spaced over the band (widened by a factor chosen
from a few candidates) and solves a linear programme for ``c_0, c_i >= 0``
(passivity) minimising the maximum relative error of ``c_eq`` against the law
over a log-spaced grid; ``N`` is the smallest that meets the target error.

The branches add storage ``k'(ω)``, which rises across the band (a causal
damper that follows the law must, by Kramers–Kronig). The parallel spring is
compensated, ``k_t' = k_t − k'(ω_ref)``, so that the total storage equals
``k_t`` at a reference frequency: by default the wheel-hop frequency, where
the tire stiffness matters most.

Each branch adds one state, the branch spring's deflection ``e_i``::

    ė_i = ḋ − e_i / τ_i,   branch force k_i e_i,   d = x_g − x_u,

with the tire force ``F_t = k_t' d + c_0 ḋ + Σ k_i e_i`` on the wheel. Its
ledger terms: tire dissipated power ``c_0 ḋ² + Σ (k_i / τ_i) e_i²`` and tire
stored energy ``½ k_t' d² + ½ Σ k_i e_i²``.
"""

from __future__ import annotations

import functools
import math
import numbers
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog

from regensus.checks import require_finite
from regensus.errors import ParameterError, SettingsError
from regensus.mechanics.quarter_car import OUTPUTS, STATES, QuarterCar, natural_frequencies
from regensus.roads.checks import check_number

#: default fitting band [Hz]: body bounce (~1 Hz) to beyond wheel hop (~10 Hz), the band of road excitation
DEFAULT_BAND_HZ = (0.5, 30.0)
#: target of the maximum relative error of c_eq(f) against the law over the band [-]
TARGET_MAX_RELATIVE_ERROR = 0.02
#: most Maxwell branches tried when choosing N [-]
MAX_BRANCHES = 12
#: admissible exponents β [-]: a dashpot–Maxwell network's damping falls with frequency, at most as f^-2
#: (reached only far above a branch's corner): up to -1.9 the fit meets the target with <= 6 branches
BETA_RANGE = (-1.9, 0.0)
#: widest band f_hi / f_lo [-]
MAX_BAND_RATIO = 1e4
#: log-spaced points of the fitting grid [-]
FIT_GRID_POINTS = 400
#: log-spaced points on which the reported errors are measured [-]
ERROR_GRID_POINTS = 2000
#: factors by which the span of relaxation frequencies 1/(2π τ_i) is widened beyond the band [-]
POLE_SPREADS = (1.0, 1.5, 2.0, 3.0)


def _real(name: str, value, unit: str) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise ParameterError(f"{name} must be a finite real number [{unit}], got {value!r}")
    return float(value)


def _check_band(band_hz) -> tuple[float, float]:
    try:
        f_lo, f_hi = band_hz
    except (TypeError, ValueError):
        raise SettingsError(f"band_hz must be a pair (f_lo, f_hi) in Hz, got {band_hz!r}") from None
    f_lo = check_number("band f_lo", f_lo, lo=0.0, strict=True, unit="Hz")
    f_hi = check_number("band f_hi", f_hi, lo=0.0, strict=True, unit="Hz")
    if not f_hi > f_lo:
        raise SettingsError(f"band_hz needs f_lo < f_hi, got ({f_lo:g}, {f_hi:g}) Hz; e.g. band_hz=(0.5, 30)")
    if f_hi / f_lo > MAX_BAND_RATIO:
        raise SettingsError(
            f"band_hz ({f_lo:g}, {f_hi:g}) Hz spans more than {MAX_BAND_RATIO:g}× in frequency; narrow the band"
        )
    return f_lo, f_hi


def _basis(f: np.ndarray, tau: np.ndarray) -> np.ndarray:
    """Columns ``[1, 1/(1+(ωτ_i)²)...]``: ``c_eq = basis @ [c_0, c_i...]``."""
    w = 2.0 * np.pi * f
    return np.concatenate([np.ones(f.shape + (1,)), 1.0 / (1.0 + (w[..., None] * tau) ** 2)], axis=-1)


def _minimax(beta: float, f: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, float] | None:
    """Coefficients ``x >= 0`` minimising ``max |basis x / f^β − 1|`` (law normalised by α); None if the LP fails."""
    M = _basis(f, tau) / (f**beta)[:, None]
    n, m = M.shape[1], len(f)
    ones = np.ones((m, 1))
    res = linprog(
        np.r_[np.zeros(n), 1.0],
        A_ub=np.block([[M, -ones], [-M, -ones]]),
        b_ub=np.r_[np.ones(m), -np.ones(m)],
        bounds=[(0.0, None)] * (n + 1),
        method="highs",
    )
    if res.status != 0:
        return None
    return res.x[:n], float(res.x[n])


@functools.lru_cache(maxsize=64)
def _fit_normalised(beta: float, f_lo: float, f_hi: float, n: int) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """Best ``(x, τ)`` over :data:`POLE_SPREADS` for the law ``f^β`` with ``n`` branches (α = 1)."""
    f = np.geomspace(f_lo, f_hi, FIT_GRID_POINTS)
    best: tuple[float, np.ndarray, np.ndarray] | None = None
    for spread in POLE_SPREADS:
        tau = 1.0 / (2.0 * np.pi * np.geomspace(f_lo / spread, f_hi * spread, n))
        out = _minimax(beta, f, tau)
        if out is not None and (best is None or out[1] < best[0]):
            best = (out[1], out[0], tau)
    if best is None:  # pragma: no cover - HiGHS solves these small LPs
        raise SettingsError("the tire damping fit did not converge; try another band_hz or n_branches")
    return tuple(best[1]), tuple(best[2])


@dataclass(frozen=True)
class TireDampingFit:
    """A passive network ``c_0`` + Maxwell branches fitted to ``c_t(f) = α f^β`` over a band.

    Attributes
    ----------
    alpha : float
        Law coefficient α [N·s/m·Hz^-β].
    beta : float
        Law exponent β [-].
    band_hz : tuple of float
        Fitting band ``(f_lo, f_hi)`` [Hz].
    c0 : float
        Parallel dashpot ``c_0`` [N·s/m], >= 0.
    branches : tuple of (float, float)
        Maxwell branches ``(k_i [N/m], c_i [N·s/m])``, all > 0, by increasing ``τ_i``.
    max_relative_error : float
        ``max |c_eq(f) / c_t(f) − 1|`` over :data:`ERROR_GRID_POINTS` log-spaced points of the band [-].
    rms_relative_error : float
        RMS of that relative error over the same points [-].

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §10.7 (fit), §1.2 (law).
    """

    alpha: float
    beta: float
    band_hz: tuple[float, float]
    c0: float
    branches: tuple[tuple[float, float], ...]
    max_relative_error: float
    rms_relative_error: float

    @property
    def n_branches(self) -> int:
        """Number of Maxwell branches ``N`` (extra states) [-]."""
        return len(self.branches)

    @property
    def stiffnesses(self) -> np.ndarray:
        """Branch springs ``k_i`` [N/m], shape ``(N,)``."""
        return np.array([k for k, _ in self.branches], dtype=float)

    @property
    def dampings(self) -> np.ndarray:
        """Branch dampers ``c_i`` [N·s/m], shape ``(N,)``."""
        return np.array([c for _, c in self.branches], dtype=float)

    @property
    def tau(self) -> np.ndarray:
        """Relaxation times ``τ_i = c_i / k_i`` [s], shape ``(N,)``."""
        return self.dampings / self.stiffnesses

    def law(self, frequency_hz) -> np.ndarray:
        """The law ``c_t(f) = α f^β`` [N·s/m] at ``frequency_hz`` [Hz] (> 0), the shape of ``frequency_hz``."""
        f = _frequencies(frequency_hz)
        return self.alpha * f**self.beta

    def c_eq(self, frequency_hz) -> np.ndarray:
        """Equivalent damping of the network [N·s/m].

        Parameters
        ----------
        frequency_hz : float or array_like
            Frequency [Hz], >= 0.

        Returns
        -------
        numpy.ndarray
            ``c_eq(ω) = c_0 + Σ c_i / (1 + (ωτ_i)²)``, ``ω = 2π f``, the shape of ``frequency_hz``.
        """
        f = _frequencies(frequency_hz, allow_zero=True)
        return _basis(f, self.tau) @ np.r_[self.c0, self.dampings]

    def storage_stiffness(self, frequency_hz) -> np.ndarray:
        """Storage stiffness the branches add [N/m].

        Parameters
        ----------
        frequency_hz : float or array_like
            Frequency [Hz], >= 0.

        Returns
        -------
        numpy.ndarray
            ``k'(ω) = Σ k_i (ωτ_i)² / (1 + (ωτ_i)²)``, the shape of ``frequency_hz``; 0 at 0 Hz,
            ``Σ k_i`` at high frequency.
        """
        f = _frequencies(frequency_hz, allow_zero=True)
        wt2 = (2.0 * np.pi * f[..., None] * self.tau) ** 2
        return (self.stiffnesses * wt2 / (1.0 + wt2)).sum(axis=-1)

    def complex_stiffness(self, frequency_hz, k_t_parallel: float = 0.0) -> np.ndarray:
        """Complex stiffness of the tire ``K(jω) = k_t' + jω c_0 + Σ k_i jωτ_i / (1 + jωτ_i)`` [N/m].

        Parameters
        ----------
        frequency_hz : float or array_like
            Frequency [Hz], >= 0.
        k_t_parallel : float, default 0.0
            Parallel spring ``k_t'`` [N/m].

        Returns
        -------
        numpy.ndarray
            Complex, the shape of ``frequency_hz``: real part ``k_t' + k'(ω)``, imaginary part
            ``ω c_eq(ω)`` (>= 0: passive).
        """
        f = _frequencies(frequency_hz, allow_zero=True)
        jwt = 1j * 2.0 * np.pi * f[..., None] * self.tau
        return k_t_parallel + 1j * 2.0 * np.pi * f * self.c0 + (self.stiffnesses * jwt / (1.0 + jwt)).sum(axis=-1)

    def compensated_k_t(self, k_t: float, reference_frequency_hz: float) -> float:
        """Parallel spring ``k_t' = k_t − k'(ω_ref)`` so that the storage equals ``k_t`` at ``f_ref``.

        Parameters
        ----------
        k_t : float
            Nominal tire stiffness [N/m], > 0.
        reference_frequency_hz : float
            Frequency [Hz] at which the total storage equals ``k_t``, > 0.

        Returns
        -------
        float
            ``k_t'`` [N/m].

        Raises
        ------
        SettingsError
            When ``k'(ω_ref) >= k_t``: the branches alone are stiffer than the tire.
        """
        k_t = check_number("k_t", k_t, lo=0.0, strict=True, unit="N/m")
        f_ref = check_number("reference_frequency_hz", reference_frequency_hz, lo=0.0, strict=True, unit="Hz")
        k_add = float(self.storage_stiffness(f_ref))
        if k_add >= k_t:
            raise SettingsError(
                f"the tire damping network adds {k_add:.4g} N/m of storage at {f_ref:g} Hz, "
                f">= k_t = {k_t:.4g} N/m: a causal law needs a stiffer tire; raise k_t, narrow the fitted band, or lower "
                "c_t_alpha (API: a lower reference_frequency_hz)"
            )
        return k_t - k_add

    def to_dict(self) -> dict:
        """The fit as plain data (SI units): law, band, ``c0``, branches with ``tau_s``, and the errors."""
        return {
            "alpha": self.alpha,
            "beta": self.beta,
            "band_hz": list(self.band_hz),
            "c0_ns_m": self.c0,
            "branches": [{"k_n_m": k, "c_ns_m": c, "tau_s": c / k} for k, c in self.branches],
            "n_branches": self.n_branches,
            "max_relative_error": self.max_relative_error,
            "rms_relative_error": self.rms_relative_error,
        }


def _frequencies(frequency_hz, allow_zero: bool = False) -> np.ndarray:
    try:
        f = np.asarray(frequency_hz, dtype=float)
    except (TypeError, ValueError):
        raise SettingsError("frequency_hz must be a number or an array of numbers in Hz") from None
    ok = np.isfinite(f) & ((f >= 0) if allow_zero else (f > 0))
    if not np.all(ok):
        raise SettingsError(f"frequency_hz must be finite and {'>= 0' if allow_zero else '> 0'} Hz")
    return f


def relative_error_grid(band_hz) -> np.ndarray:
    """The :data:`ERROR_GRID_POINTS` log-spaced frequencies [Hz] over ``band_hz`` on which errors are reported."""
    f_lo, f_hi = _check_band(band_hz)
    return np.geomspace(f_lo, f_hi, ERROR_GRID_POINTS)


def fit_tire_damping(
    alpha: float,
    beta: float,
    band_hz=DEFAULT_BAND_HZ,
    n_branches: int | None = None,
    max_error: float = TARGET_MAX_RELATIVE_ERROR,
) -> TireDampingFit:
    """Fit a passive dashpot + Maxwell network to the tire damping law ``c_t(f) = α f^β``.

    Parameters
    ----------
    alpha : float
        Law coefficient α [N·s/m·Hz^-β], > 0 (study B: 2283).
    beta : float
        Law exponent β [-], in :data:`BETA_RANGE` (study B: −0.9667).
    band_hz : tuple of float, default (0.5, 30.0)
        Band ``(f_lo, f_hi)`` [Hz] over which the law is fitted, ``0 < f_lo < f_hi``.
    n_branches : int, optional
        Number of Maxwell branches ``N`` (1–:data:`MAX_BRANCHES`). Default: the smallest
        whose maximum relative error is <= ``max_error``.
    max_error : float, default 0.02
        Target maximum relative error [-] when choosing ``N``.

    Returns
    -------
    TireDampingFit
        ``c_0``, branches ``(k_i, c_i)`` and the errors over the band. Branches whose damper the
        fit sets to 0 are dropped, so ``n_branches`` of the result can be below the one asked.

    Raises
    ------
    ParameterError
        For ``alpha`` not > 0 or ``beta`` outside :data:`BETA_RANGE`.
    SettingsError
        For a band that is not ``0 < f_lo < f_hi`` (at most :data:`MAX_BAND_RATIO` wide), ``n_branches``
        not an integer in 1–:data:`MAX_BRANCHES`, ``max_error`` not in (0, 1), or no ``N`` meeting
        ``max_error``.

    Notes
    -----
    With ``τ_i = 1/(2π f_i)``, ``f_i`` log-spaced over ``[f_lo/s, f_hi s]`` for each spread ``s`` in
    :data:`POLE_SPREADS`, the linear programme

        minimise t  subject to  |Σ_j x_j φ_j(f_k) / (α f_k^β) − 1| <= t,  x_j >= 0,

    with ``φ = [1, 1/(1+(ωτ_i)²)]`` over :data:`FIT_GRID_POINTS` log-spaced ``f_k`` gives
    ``x = [c_0, c_i]`` (scipy.optimize.linprog, HiGHS); the spread with the smallest ``t`` is kept,
    and ``k_i = c_i / τ_i``. ``x >= 0`` makes the network passive: ``Im K(jω) = ω c_eq(ω) >= 0``
    at every frequency. The law is fitted with α = 1 and scaled: the fit is linear in α.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §10.7, §1.2.
    .. [2] Park, S. W. (2001). Analytical modeling of viscoelastic dampers for structural and
       vibration control. International Journal of Solids and Structures 38, 8065–8092
       (Prony series of Maxwell elements).
    """
    a = _real("c_t_alpha", alpha, "N·s/m·Hz^-β")
    if not a > 0:
        raise ParameterError(f"c_t_alpha must be > 0 N·s/m·Hz^-β, got {a:g}")
    b = _real("c_t_beta", beta, "-")
    if not BETA_RANGE[0] <= b <= BETA_RANGE[1]:
        raise ParameterError(
            f"c_t_beta = {b:g} is outside [{BETA_RANGE[0]:g}, {BETA_RANGE[1]:g}]: a passive dashpot–Maxwell "
            "network's damping falls with frequency, not faster than f^-2; freeze the law with tire_damping_frequency"
        )
    f_lo, f_hi = _check_band(band_hz)
    target = check_number("max_error", max_error, lo=0.0, strict=True, hi=1.0)
    if n_branches is not None and (
        isinstance(n_branches, (bool, np.bool_))
        or not isinstance(n_branches, numbers.Integral)
        or not 1 <= n_branches <= MAX_BRANCHES
    ):
        raise SettingsError(f"n_branches must be an integer in 1–{MAX_BRANCHES}, got {n_branches!r}")
    f_err = np.geomspace(f_lo, f_hi, ERROR_GRID_POINTS)
    law = f_err**b
    best = math.inf
    for n in [int(n_branches)] if n_branches is not None else range(1, MAX_BRANCHES + 1):
        x, tau = (np.array(v) for v in _fit_normalised(b, f_lo, f_hi, n))
        rel = _basis(f_err, tau) @ x / law - 1.0
        err = float(np.max(np.abs(rel)))
        best = min(best, err)
        if n_branches is not None or err <= target:
            break
    else:
        raise SettingsError(
            f"no network of up to {MAX_BRANCHES} branches fits c_t(f) within {target:g} over "
            f"({f_lo:g}, {f_hi:g}) Hz (best {best:.3g}); narrow band_hz or raise max_error"
        )
    keep = x[1:] > 1e-12 * max(float(x.max()), 1.0)
    c = a * x[1:][keep]
    k = c / tau[keep]
    order = np.argsort(tau[keep])
    fit = TireDampingFit(
        alpha=a,
        beta=b,
        band_hz=(f_lo, f_hi),
        c0=float(a * x[0]),
        branches=tuple((float(k[i]), float(c[i])) for i in order),
        max_relative_error=err,
        rms_relative_error=float(np.sqrt(np.mean(rel**2))),
    )
    require_finite({"c0": fit.c0, "branches": np.array(fit.branches)}, "fit_tire_damping")
    return fit


def fit_for_model(
    model: QuarterCar, band_hz=DEFAULT_BAND_HZ, n_branches: int | None = None, max_error=TARGET_MAX_RELATIVE_ERROR
) -> TireDampingFit:
    """:func:`fit_tire_damping` of a quarter car's law (``c_t_alpha``, ``c_t_beta``).

    Raises
    ------
    SettingsError
        When the model's ``c_t`` is a constant, not the law.
    """
    if not isinstance(model, QuarterCar):
        raise ParameterError(f"fit_for_model needs a QuarterCar, got {type(model).__name__}")
    if model.params.c_t != "law":
        raise SettingsError("the model's c_t is a constant: the tire damping network is for c_t = 'law'")
    return fit_tire_damping(model.params.c_t_alpha, model.params.c_t_beta, band_hz, n_branches, max_error)


@dataclass(frozen=True)
class AugmentedQuarterCar:
    """The quarter car with the tire damping network: ``4 + N`` states.

    State ``x = [x_s, v_s, x_u, v_u, e_1 … e_N]`` [m, m/s, m], input ``u = [x_g, v_g]``,
    outputs in the order of :data:`~regensus.mechanics.quarter_car.OUTPUTS`.

    Attributes
    ----------
    A, B, C, D : numpy.ndarray
        Shapes ``(n, n)``, ``(n, 2)``, ``(5, n)``, ``(5, 2)``, ``n = 4 + N``.
    states : tuple of str
        State names.
    k_t_parallel : float
        Parallel tire spring ``k_t'`` [N/m] (compensated, see :meth:`TireDampingFit.compensated_k_t`).
    reference_frequency_hz : float
        Frequency [Hz] at which the storage equals the nominal ``k_t``.
    dissipation_form : numpy.ndarray
        ``Q``, shape ``(n + 2, n + 2)``: tire dissipated power ``zᵀ Q z`` [W], ``z = [x, u]``.
    branch_dissipation_forms : numpy.ndarray
        Shape ``(N + 1, n + 2, n + 2)``: ``c_0`` then each branch damper; they sum to ``Q``.
    storage_form : numpy.ndarray
        ``S``, shape ``(n + 2, n + 2)``: tire stored energy ``½ zᵀ S z`` [J].
    fit : TireDampingFit
        The network.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    states: tuple[str, ...]
    k_t_parallel: float
    reference_frequency_hz: float
    dissipation_form: np.ndarray
    branch_dissipation_forms: np.ndarray
    storage_form: np.ndarray
    fit: TireDampingFit

    def tire_dissipated_power(self, x, u) -> np.ndarray:
        """Tire dissipated power ``c_0 ḋ² + Σ (k_i/τ_i) e_i²`` [W] for states ``x (..., n)`` and inputs ``u (..., 2)``."""
        z = np.concatenate([np.asarray(x, float), np.asarray(u, float)], axis=-1)
        return np.einsum("...i,ij,...j->...", z, self.dissipation_form, z)

    def tire_energy_stored(self, x, u) -> np.ndarray:
        """Tire stored energy ``½ k_t' d² + ½ Σ k_i e_i²`` [J] for states ``x (..., n)`` and inputs ``u (..., 2)``."""
        z = np.concatenate([np.asarray(x, float), np.asarray(u, float)], axis=-1)
        return 0.5 * np.einsum("...i,ij,...j->...", z, self.storage_form, z)

    def frequency_response(self, frequency_hz) -> np.ndarray:
        """Complex gains per metre of road displacement ``(C (jωI − A)⁻¹ B + D) [1, jω]ᵀ``, shape ``(n_f, 5)``."""
        f = np.atleast_1d(_frequencies(frequency_hz))
        s = 2j * np.pi * f
        n = self.A.shape[0]
        bu = self.B @ np.stack([np.ones_like(s), s])  # (n, n_f)
        xs = np.linalg.solve(s[:, None, None] * np.eye(n) - self.A, bu.T[..., None])[..., 0]
        return xs @ self.C.T + (self.D @ np.stack([np.ones_like(s), s])).T


def augment(model: QuarterCar, fit: TireDampingFit, reference_frequency_hz: float | None = None) -> AugmentedQuarterCar:
    """State space of the quarter car with the tire damping network (one state per Maxwell branch).

    Parameters
    ----------
    model : QuarterCar
        The quarter car; its ``c_t`` is replaced by the network (its ``k_t`` is the nominal stiffness).
    fit : TireDampingFit
        The network, e.g. from :func:`fit_for_model`.
    reference_frequency_hz : float, optional
        Frequency [Hz] at which the total tire storage ``k_t' + k'(ω)`` equals ``k_t``. Default: the
        model's wheel-hop natural frequency.

    Returns
    -------
    AugmentedQuarterCar

    Raises
    ------
    ParameterError
        For a ``model`` that is not a :class:`QuarterCar` or a ``fit`` that is not a :class:`TireDampingFit`.
    SettingsError
        For a bad ``reference_frequency_hz``, or a network stiffer than ``k_t`` there.

    Notes
    -----
    With ``d = x_g − x_u`` the tire force on the wheel is ``F_t = k_t' d + c_0 ḋ + Σ k_i e_i`` and
    ``ė_i = ḋ − e_i / τ_i``. The first four rows are :meth:`QuarterCar.state_space` with
    ``k_t → k_t'`` and ``c_t → c_0``, plus the branch forces ``M⁻¹ [0, Σ k_i e_i]ᵀ``; the tire-load
    output gains ``Σ k_i e_i``. Energy: ``F_t ḋ = d/dt(½ k_t' d² + ½ Σ k_i e_i²) + c_0 ḋ² + Σ (k_i/τ_i) e_i²``.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §10.7, §1.1.
    """
    if not isinstance(model, QuarterCar):
        raise ParameterError(f"augment needs a QuarterCar, got {type(model).__name__}")
    if not isinstance(fit, TireDampingFit):
        raise ParameterError(f"augment needs a TireDampingFit, got {type(fit).__name__}")
    p = model.params
    if reference_frequency_hz is None:
        reference_frequency_hz = float(natural_frequencies(p.m_s, p.m_u, p.k_s, p.k_t, p.inertance)[1])
    k_par = fit.compensated_k_t(p.k_t, reference_frequency_hz)
    base = model.with_overrides(c_t=fit.c0, k_t=k_par)
    A0, B0, C0, D0 = base.state_space()
    N = fit.n_branches
    n = 4 + N
    k, tau = fit.stiffnesses, fit.tau
    minv_wheel = np.linalg.solve(base.mass_matrix(), np.array([0.0, 1.0]))  # M⁻¹ [0, 1]ᵀ
    A = np.zeros((n, n))
    B = np.zeros((n, 2))
    A[:4, :4], B[:4] = A0, B0
    for r, row in ((0, 1), (1, 3)):
        A[row, 4:] = minv_wheel[r] * k
    A[4:, 3] = -1.0
    A[4:, 4:] = np.diag(-1.0 / tau)
    B[4:, 1] = 1.0
    C = np.zeros((len(OUTPUTS), n))
    D = D0.copy()
    C[:, :4] = C0
    C[0, :], D[0, :] = A[1, :], B[1, :]  # body acceleration
    C[3, 4:] = k  # tire load
    b, c = p.inertance, base.damping
    C[4, :] = b * (A[3, :] - A[1, :])
    C[4, 3] += c
    C[4, 1] -= c
    D[4, :] = b * (B[3, :] - B[1, :])
    # quadratic forms over z = [x (n), x_g, v_g]
    m = n + 2
    ddot = np.zeros(m)
    ddot[n + 1], ddot[3] = 1.0, -1.0  # ḋ = v_g − v_u
    d = np.zeros(m)
    d[n], d[2] = 1.0, -1.0  # d = x_g − x_u
    forms = np.zeros((N + 1, m, m))
    forms[0] = fit.c0 * np.outer(ddot, ddot)
    for i in range(N):
        forms[1 + i, 4 + i, 4 + i] = k[i] / tau[i]
    S = k_par * np.outer(d, d)
    S[4:n, 4:n] += np.diag(k)
    require_finite({"A": A, "B": B, "C": C, "D": D}, "augment")
    return AugmentedQuarterCar(
        A=A,
        B=B,
        C=C,
        D=D,
        states=STATES + tuple(f"e_{i + 1}" for i in range(N)),
        k_t_parallel=k_par,
        reference_frequency_hz=float(reference_frequency_hz),
        dissipation_form=forms.sum(axis=0),
        branch_dissipation_forms=forms,
        storage_form=S,
        fit=fit,
    )
