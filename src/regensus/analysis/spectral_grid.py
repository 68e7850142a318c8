"""Frequency grids of the random-road spectral integrals that resolve every lightly damped resonance (theory §8.3).

A variance ``σ² = ∫ S_y(f) df`` is integrated with Simpson's rule in ``x = ln f``. Near a mode of natural
frequency ``f_n`` and damping ratio ``ζ`` the integrand is, in ``x − ln f_n``, a Lorentzian of half-width ``ζ``
(the half-power bandwidth ``2 ζ f_n`` in ``f``), so a grid of spacing ``Δ`` in ``ln f`` resolves the mode only
when ``ζ ≥ DAMPING_PER_SPACING · Δ``: a coarser grid steps over the peak and returns a grid-dependent number
(an undamped mode's variance is infinite, yet every grid gives a finite one).

:func:`refined_grid` keeps the uniform log grid and bisects its Simpson panels around every under-resolved
mode (a graded mesh: spacing ``ζ / DAMPING_PER_SPACING`` at the pole, growing as ``distance / GRADING`` away
from it), so the variance converges to :data:`RELATIVE_TOLERANCE` whatever ``ζ``. Single designs integrate on
it directly; the vectorised paths (one grid for many designs) check every design's poles with
:func:`unresolved` and integrate only the designs the shared grid does not resolve again on their own grid.

Either way a mode with ``ζ <`` :data:`MIN_DAMPING_RATIO` (undamped: its variance is unbounded) is refused
(:func:`require_damped`).
"""

from __future__ import annotations

import math

import numpy as np

from regensus.errors import ParameterError, ResultCheckError, SettingsError

#: Simpson's rule in ``ln f`` on a log grid of spacing ``Δ`` integrates a resonance of damping ratio ζ to a
#: relative error ≤ 1e-4 when ``ζ ≥ DAMPING_PER_SPACING · Δ`` (measured on a Lorentzian: ζ = 3 Δ gives
#: ≤ 2.5e-5, ζ = 2 Δ 5e-4; the bound of the trapezoidal part, (2/3) e^(−π ζ/Δ), is 1.1e-5 at 3.5)
DAMPING_PER_SPACING = 3.5
#: away from a pole the refined grid's spacing is its distance to the pole over GRADING (Simpson's error on
#: the Lorentzian's 1/x² tail is then ≤ 1e-5 of the tail: measured against the closed form, tests)
GRADING = 12.0
#: a mode with less damping than this is treated as undamped (its variance is unbounded) and refused
MIN_DAMPING_RATIO = 1e-6
#: relative accuracy the refined grid aims at on every variance (the measured bound of the two constants above)
RELATIVE_TOLERANCE = 1e-4
#: most nodes a refined grid may add (a thousand lightly damped modes); beyond it the input is refused
MAX_REFINED_NODES = 200_000


def simpson_weights(n: int, h: float) -> np.ndarray:
    """Composite Simpson weights of ``n`` (odd) equally spaced points of spacing ``h``."""
    w = np.full(n, 2.0)
    w[1::2] = 4.0
    w[0] = w[-1] = 1.0
    return w * h / 3.0


def log_grid(band_hz: tuple[float, float], n_points: int) -> tuple[np.ndarray, np.ndarray]:
    """``(f, w)``: ``n_points | 1`` log-spaced frequencies [Hz] over ``band_hz`` and the weights [Hz] of
    Simpson's rule in ``ln f`` for ``∫ S df = Σ w_k S(f_k)``."""
    n = int(n_points) | 1
    f = np.geomspace(band_hz[0], band_hz[1], n)
    return f, simpson_weights(n, math.log(band_hz[1] / band_hz[0]) / (n - 1)) * f


def _local_spacing(lo: np.ndarray, hi: np.ndarray, x_p: np.ndarray, zeta: np.ndarray) -> np.ndarray:
    """The spacing [in ln f] each interval ``[lo, hi]`` needs for the poles at ``x_p`` (ln f_n) of damping ``zeta``:
    ``min_p max(ζ_p / DAMPING_PER_SPACING, d_p / GRADING)``, ``d_p`` the pole's distance to the interval."""
    d = np.maximum(0.0, np.maximum(lo[:, None] - x_p[None, :], x_p[None, :] - hi[:, None]))
    return np.min(np.maximum(zeta[None, :] / DAMPING_PER_SPACING, d / GRADING), axis=1)


def unresolved(band_hz, n_points: int, fn_hz, zeta) -> np.ndarray:
    """Mask of the modes (``fn_hz`` [Hz], damping ratios ``zeta``, any shape) that the uniform log grid of
    ``n_points`` over ``band_hz`` does not resolve to :data:`RELATIVE_TOLERANCE`."""
    a, b = math.log(band_hz[0]), math.log(band_hz[1])
    delta = (b - a) / ((int(n_points) | 1) - 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.log(np.asarray(fn_hz, float))
    d = np.maximum(0.0, np.maximum(a - x, x - b))
    z = np.asarray(zeta, float)
    return (z < DAMPING_PER_SPACING * delta) & (d < GRADING * delta)


def refined_grid(band_hz, n_points: int, fn_hz, zeta) -> tuple[np.ndarray, np.ndarray]:
    """``(f, w)`` as :func:`log_grid`, with every Simpson panel near an under-resolved mode bisected until its
    spacing is the local one of :func:`_local_spacing`; without such a mode, exactly :func:`log_grid`.

    ``fn_hz`` [Hz] and ``zeta`` [-] are the modes' natural frequencies and damping ratios (1-D). Each leaf panel
    ``[l, r]`` keeps Simpson's weights ``(r − l)/6 · (1, 4, 1)`` in ``ln f``, so the rule stays exact for cubics in
    ``ln f`` and the mesh is graded (panel widths change by factors of two).
    """
    f, w = log_grid(band_hz, n_points)
    fn = np.asarray(fn_hz, float).ravel()
    z = np.asarray(zeta, float).ravel()
    need = unresolved(band_hz, n_points, fn, z)
    if not np.any(need):
        return f, w
    x_p, z_p = np.log(fn[need]), np.maximum(z[need], MIN_DAMPING_RATIO)
    x = np.log(f)
    x[0], x[-1] = math.log(band_hz[0]), math.log(band_hz[1])
    lo, hi = x[:-2:2], x[2::2]  # the base panels (pairs of intervals)
    todo = _local_spacing(lo, hi, x_p, z_p) < 0.5 * (hi - lo) * (1.0 - 1e-9)
    keep_lo, keep_hi = [lo[~todo]], [hi[~todo]]
    lo, hi = lo[todo], hi[todo]
    total = 0
    while lo.size:
        mid = 0.5 * (lo + hi)
        lo, hi = np.concatenate([lo, mid]), np.concatenate([mid, hi])
        total += lo.size
        if total > MAX_REFINED_NODES:
            raise SettingsError(
                f"resolving {x_p.size} lightly damped modes (damping ratios down to {float(np.min(z_p)):.3g}) "
                f"needs more than {MAX_REFINED_NODES} frequencies; give the design more damping"
            )
        todo = _local_spacing(lo, hi, x_p, z_p) < 0.5 * (hi - lo) * (1.0 - 1e-9)
        keep_lo.append(lo[~todo])
        keep_hi.append(hi[~todo])
        lo, hi = lo[todo], hi[todo]
    lo, hi = np.concatenate(keep_lo), np.concatenate(keep_hi)
    order = np.argsort(lo)
    lo, hi = lo[order], hi[order]
    nodes = np.empty(2 * lo.size + 1)
    nodes[0:-1:2] = lo
    nodes[1::2] = 0.5 * (lo + hi)
    nodes[-1] = hi[-1]
    width = hi - lo
    wx = np.zeros(nodes.size)
    wx[0:-1:2] += width / 6.0
    wx[2::2] += width / 6.0
    wx[1::2] += 4.0 * width / 6.0
    fr = np.exp(nodes)
    fr[0], fr[-1] = band_hz[0], band_hz[1]
    return fr, wx * fr


def require_damped(fn_hz, zeta, names, what: str, fix: str) -> None:
    """:class:`ParameterError` in one line naming the first mode whose damping ratio is below
    :data:`MIN_DAMPING_RATIO` (an undamped mode: its random-road variances are unbounded);
    :class:`ResultCheckError` when a mode is not finite (parameters beyond floating point)."""
    z = np.asarray(zeta, float).ravel()
    if not (np.all(np.isfinite(z)) and np.all(np.isfinite(np.asarray(fn_hz, float)))):
        raise ResultCheckError(
            f"{what}: the modes are not finite in floating point; bring the parameters back towards physical values"
        )
    low = np.flatnonzero(~(z >= MIN_DAMPING_RATIO))
    if low.size:
        i = int(low[np.argmin(np.nan_to_num(z[low], nan=-1.0))])
        fn = float(np.asarray(fn_hz, float).ravel()[i])
        raise ParameterError(
            f"{what}: the {names[i]} mode ({fn:.3g} Hz) is undamped (damping ratio {max(float(z[i]), 0.0):.2g} < "
            f"{MIN_DAMPING_RATIO:g}), so its random-road variances are unbounded; {fix}"
        )


__all__ = [
    "DAMPING_PER_SPACING",
    "GRADING",
    "MIN_DAMPING_RATIO",
    "log_grid",
    "refined_grid",
    "require_damped",
    "simpson_weights",
    "unresolved",
]
