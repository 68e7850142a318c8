"""The one random-road spectral engine: a body on 1, 2 or 4 corners on an ISO 8608 road (theory §2, §9.2).

The quarter car is the one-corner case, the half car two corners on one track (each axle on the mean of its two
tracks), the full car four corners on two coherent tracks with the wheelbase delay. Every random-road statistic
of the package — :func:`~regensus.analysis.random_road.random_road_statistics` (and its vectorised
:func:`~regensus.analysis.random_road.spectral_statistics`),
:func:`~regensus.analysis.vehicle.vehicle_random_road_statistics` and the sweeps'
:func:`~regensus.analysis.vehicle_spectral.vehicle_spectral_statistics` — is these integrals:

    ``σ_y² = ∫ (H S_u Hᴴ)_yy df``,   ``S_u = D (Σ_k sgn_k R_k R_kᵀ) D*``,   ``D = diag(e^{−jωτ_i})``

over the road's band with Simpson's rule in ``ln f`` (:func:`~regensus.analysis.spectral_grid.refined_grid`: the
panels bisected around every mode the grid does not resolve, theory §8.3), ``R`` a real factor of the corners'
coherence (:func:`road_columns`). The compiled kernel
(:func:`~regensus.analysis.vehicle_spectral_kernel.spectral_moments`) condenses the wheels onto the body per
frequency and accumulates the integrals. The full car's wheel block is diagonal in the sum and difference of each
axle's wheels, where the car splits into a symmetric system (heave, pitch, wheels in phase) driven by the
tracks' sum and an antisymmetric one (roll, wheels in anti-phase) driven by their difference: each corner's
moment is half the sum of its axle's two (:func:`moments`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from regensus.analysis.comfort import weighting_magnitude
from regensus.analysis.spectral_grid import log_grid
from regensus.analysis.vehicle_spectral_kernel import PER_CORNER, spectral_moments
from regensus.errors import ParameterError, ResultCheckError
from regensus.jit import interpret
from regensus.parameters.suspension import LINEAR_DEFAULTS, SHAPE_DEFAULTS
from regensus.roads import iso8608_psd_temporal

if TYPE_CHECKING:
    from regensus.parameters.vehicle import VehicleParameters

#: coherence layouts: one corner on one track, the half car's axles on the mean of their tracks, four corners
LAYOUTS = ("quarter", "half", "full")
_H = 1.0 / math.sqrt(2.0)
#: the full car's coordinates ``q = T q'``: ``q = (z, θ, φ, fl, fr, rl, rr)``, ``q' = (z, θ, f+, r+ | φ, f−, r−)``
_T = np.zeros((7, 7))
_T[0, 0] = _T[1, 1] = _T[2, 4] = 1.0
_T[3, 2] = _T[4, 2] = _T[5, 3] = _T[6, 3] = _H
_T[3, 5] = _T[5, 6] = _H
_T[4, 5] = _T[6, 6] = -_H
#: the corners' sum and difference ``s' = T_c s`` (rows f+, r+, f−, r−; orthonormal: ``s = T_cᵀ s'``)
_TC = _T[3:, [2, 3, 5, 6]].T.copy()
CORNER_SUM_DIFFERENCE = _TC


@dataclass(frozen=True)
class CornerSystem:
    """Designs of a body on corners as the engine reads them (arrays over ``n_d`` designs, [SI]).

    ``K, M, C`` (n_d, n, n) in ``q = [body, wheels]`` with ``C`` without the tire damping; ``kt`` (n_d, n_c);
    ``ct`` (n_d, n_c) the tire damping, or ``ct_law(f, rows)`` giving it (len(rows), n_c, n_f) at the
    frequencies ``f`` (the quarter car's ``c_t(f)``); ``cb`` (n_d, n_c, 2) each corner's suspension damping and
    inerter at the wheel; ``g`` (n_d, n_c, n_b) the body part of the stroke map; ``seat`` (n_b,) the seat row;
    ``behind_m`` (n_d, n_c) each corner's distance behind the front axle [m]; ``w_f, w_r`` (n_d,) track widths.
    """

    layout: str
    K: np.ndarray
    M: np.ndarray
    C: np.ndarray
    kt: np.ndarray
    ct: np.ndarray
    cb: np.ndarray
    g: np.ndarray
    seat: np.ndarray
    behind_m: np.ndarray
    w_f: np.ndarray
    w_r: np.ndarray
    ct_law: Callable | None = None
    parts: list = field(default_factory=list, repr=False, compare=False)  #: the full car's two systems, made once

    @property
    def n_designs(self) -> int:
        return self.K.shape[0]

    @property
    def n_corners(self) -> int:
        return self.kt.shape[1]

    @property
    def n_body(self) -> int:
        return self.K.shape[1] - self.kt.shape[1]

    @property
    def n_moments(self) -> int:
        """Columns of :func:`moments`: the body accelerations, the seat, :data:`PER_CORNER` per corner."""
        return self.n_body + 1 + PER_CORNER * self.n_corners

    def take(self, rows) -> CornerSystem:
        """The designs ``rows`` (a slice or index array)."""
        pick = {k: np.ascontiguousarray(getattr(self, k)[rows]) for k in _PER_DESIGN}
        law = self.ct_law
        if law is not None:
            base = np.arange(self.n_designs)[rows]

            def law_rows(f, r, law=law, base=base):
                return law(f, base[r])

            law = law_rows
        return CornerSystem(self.layout, seat=self.seat, ct_law=law, **pick)  # type: ignore[arg-type]


_PER_DESIGN = ("K", "M", "C", "kt", "ct", "cb", "g", "behind_m", "w_f", "w_r")


def block_factor(p, q, s):
    """Real columns of the 2×2 coherence block ``[[p, q], [q, s]]`` (per frequency): ``L D Lᵀ`` as
    ``(col_1, col_2, sgn_1, sgn_2)`` with ``col_1 = √|d_1| (1, ℓ)``, ``col_2 = √|d_2| (0, 1)``; a pivot below 1e-12
    of its block drops its column."""
    with np.errstate(divide="ignore", invalid="ignore"):
        ok = p > 1e-12 * (np.abs(p) + np.abs(s) + 1e-300)
        ell = np.where(ok, q / np.where(ok, p, 1.0), 0.0)
        d1 = np.where(ok, p, 0.0)
        d2 = s - ell * q
        d2 = np.where(np.abs(d2) > 1e-12 * (np.abs(s) + np.abs(p)), d2, 0.0)
    r1 = np.sqrt(np.abs(d1))
    return (r1, r1 * ell), np.sqrt(np.abs(d2)), np.sign(d1), np.sign(d2)


@functools.lru_cache(maxsize=32)
def _uniform_columns(road_class: str, u: float, lo: float, hi: float, n: int, tracks: str, layout: str, w_f, w_r):
    f, G_d, _ = _uniform_psd(road_class, u, lo, hi, n)
    return f, _columns(f, G_d, u, tracks, layout, np.array([w_f]), np.array([w_r]))


def road_columns(f, G_d, u, tracks, layout, w_f, w_r, road_class: str | None = None):
    """:func:`_columns`, cached on a uniform log grid of one road (``road_class`` given) and one pair of track
    widths (the road is the same for every design of a sweep and every call on it)."""
    w_f, w_r = np.atleast_1d(w_f), np.atleast_1d(w_r)
    if road_class is not None and f.size > 2 and np.all(w_f == w_f[0]) and np.all(w_r == w_r[0]):
        key = (road_class, float(u), float(f[0]), float(f[-1]), f.size, tracks, layout, float(w_f[0]), float(w_r[0]))
        cf, cols = _uniform_columns(*key)
        if np.array_equal(cf, f):
            return cols
    return _columns(f, G_d, u, tracks, layout, w_f, w_r)


def _columns(f, G_d, u, tracks, layout, w_f, w_r):
    """Real columns ``R`` (n_g, n_f, r, n_c) and signs (n_g, n_f, r) of the corners' road input, ``S_u = D (Σ_k
    sgn_k R_k R_kᵀ) D*`` (theory §9.2); for the full car a pair, the symmetric and antisymmetric systems' (their
    corners the axles' sum and difference, ``f±, r±``).

    One corner: ``√G_d``. The half car's inputs are the mean of each axle's two tracks, ``(1 + γ)/2`` of the
    tracks' sum block below. The full car's coherence matrix commutes with the left-right swap, so in the sum
    and difference of each axle's corners it is two 2×2 blocks, ``[[1 ± γ_f, 1 ± γ_x], [1 ± γ_x, 1 ± γ_r]]``
    (``γ_f``, ``γ_r`` the coherence at the front and rear track width, ``γ_x`` at their mean), each factored by
    :func:`block_factor`.
    """
    nf = f.size
    sq = np.sqrt(np.maximum(G_d, 0.0))
    zero = G_d <= 0
    if layout == "quarter":
        R = sq.reshape(1, nf, 1, 1).copy()
        S = np.ones((1, nf, 1))
        S[:, zero, :] = 0.0
        return R, S
    from regensus.roads.two_track import track_coherence  # the one-corner road needs no coherence (nor scipy.fft)

    w_f, w_r = np.atleast_1d(w_f), np.atleast_1d(w_r)
    if np.all(w_f == w_f[0]) and np.all(w_r == w_r[0]):
        w_f, w_r = w_f[:1], w_r[:1]
    n_sp = f / u
    ng = w_f.size

    def coh(w):
        return track_coherence(np.outer(w, n_sp), 1.0, tracks)  # γ depends on n·w only

    gf, gr, gx = coh(w_f), coh(w_r), coh(0.5 * (w_f + w_r))
    out = []
    for sign in (1.0,) if layout == "half" else (1.0, -1.0):  # the tracks' sum, then their difference
        (a1, b1), c2, s1, s2 = block_factor(1.0 + sign * gf, 1.0 + sign * gx, 1.0 + sign * gr)
        scale = _H if layout == "half" else 1.0  # the half car's corner is the axle's mean, (sum mode)/√2
        R = np.zeros((ng, nf, 2, 2))
        R[:, :, 0, 0], R[:, :, 0, 1], R[:, :, 1, 1] = scale * a1, scale * b1, scale * c2
        R *= sq[None, :, None, None]
        S = np.stack([s1, s2], axis=-1)
        S[:, zero, :] = 0.0
        keep = np.flatnonzero(np.any(S != 0, axis=(0, 1)))  # columns used at some frequency
        out.append((np.ascontiguousarray(R[:, :, keep]), np.ascontiguousarray(S[:, :, keep])))
    return out[0] if layout == "half" else out


@functools.lru_cache(maxsize=32)
def uniform_grid(lo_hz: float, hi_hz: float, n: int):
    """``(f, w)`` of :func:`~regensus.analysis.spectral_grid.log_grid` over ``(lo_hz, hi_hz)`` with ``n`` (odd)
    points, read-only and cached (every call on one road shares it)."""
    f, w = log_grid((lo_hz, hi_hz), n)
    f.setflags(write=False)
    w.setflags(write=False)
    return f, w


@functools.lru_cache(maxsize=32)
def _uniform_psd(road_class: str, u: float, lo: float, hi: float, n: int):
    f = np.geomspace(lo, hi, n)
    G_d, wk2 = iso8608_psd_temporal(f, road_class, u), weighting_magnitude(f, "Wk") ** 2
    for a in (f, G_d, wk2):
        a.setflags(write=False)
    return f, G_d, wk2


def road_psd(f, road_class: str, u: float):
    """``(G_d, |W_k|²)`` at the nodes ``f`` [Hz]: the temporal ISO 8608 PSD [m²/Hz] at speed ``u`` [m/s] and the
    squared ISO 2631-1 Wk weighting (read-only; cached for a uniform log grid, which every block of designs and
    every call on one road share)."""
    f = np.asarray(f, float)
    if f.size > 2:
        cf, G_d, wk2 = _uniform_psd(road_class, float(u), float(f[0]), float(f[-1]), f.size)
        if np.array_equal(cf, f):
            return G_d, wk2
    return iso8608_psd_temporal(f, road_class, u), weighting_magnitude(f, "Wk") ** 2


def _split(system: CornerSystem):
    """The full car's symmetric and antisymmetric systems (two-corner systems in ``f+, r+`` and ``f−, r−``).

    Raises :class:`ResultCheckError` if a design is not left-right symmetric (a coupling above 1e-12)."""
    Kt, Mt, Ct = (_T.T @ X @ _T for X in (system.K, system.M, system.C))
    for X in (Kt, Mt, Ct):
        top = np.max(np.abs(X), axis=(1, 2)) + 1e-300
        if np.any(np.max(np.abs(X[:, :4, 4:]), axis=(1, 2)) > 1e-12 * top):
            raise ResultCheckError("the full car's corners are not left-right symmetric; check the per-axle values")
    nd = system.n_designs
    G = np.concatenate([system.g, np.broadcast_to(np.eye(4), (nd, 4, 4))], axis=2)
    Gt = _TC @ G @ _T  # s' = T_c G T q'
    parts = []
    for rows, body, wheels, seat in (([0, 1], [0, 1], [2, 3], system.seat[:2]), ([2, 3], [4], [5, 6], system.seat[2:])):
        idx = body + wheels
        corner = [0, 2]  # f± take the front-left corner's values, r± the rear-left's

        def pick(X, corner=corner):
            return np.ascontiguousarray(X[:, corner])

        parts.append(
            CornerSystem(
                "full",
                np.ascontiguousarray(Kt[:, idx][:, :, idx]),
                np.ascontiguousarray(Mt[:, idx][:, :, idx]),
                np.ascontiguousarray(Ct[:, idx][:, :, idx]),
                pick(system.kt),
                pick(system.ct),
                pick(system.cb),
                np.ascontiguousarray(Gt[:, rows][:, :, body]),
                np.ascontiguousarray(seat),
                pick(system.behind_m),
                system.w_f,
                system.w_r,
            )
        )
    return parts


@functools.lru_cache(maxsize=32)
def _uniform_phase(lo: float, hi: float, n: int, tau: tuple):
    f = np.geomspace(lo, hi, n)
    out = _phase_of(np.array([tau]), 2.0 * np.pi * f)
    out.setflags(write=False)
    return f, out


def _phase(behind_m, f, omega, u) -> np.ndarray:
    """``e^{−jωτ}`` (n_p, n_f, n_c) of the corners' delays ``τ = behind / u`` (n_p = 1 when all designs share them;
    cached on a uniform log grid)."""
    tau = behind_m / u
    if np.all(tau == tau[:1]):  # one wheelbase: one phase for all designs
        tau = tau[:1]
        if f.size > 2:
            cf, out = _uniform_phase(float(f[0]), float(f[-1]), f.size, tuple(float(t) for t in tau[0]))
            if np.array_equal(cf, f):
                return out
    return _phase_of(tau, omega)


def _phase_of(tau, omega) -> np.ndarray:
    phase = np.ones((tau.shape[0], omega.size, tau.shape[1]), complex)
    for i in range(tau.shape[1]):
        for d in range(tau.shape[0]):
            if tau[d, i] != 0.0:
                x = omega * tau[d, i]
                phase[d, :, i].real, phase[d, :, i].imag = np.cos(x), -np.sin(x)
    return phase


def _kernel(system: CornerSystem, ct, R, sgn, omega, wts, wk2, phase, seat) -> np.ndarray:
    """:func:`spectral_moments` on one system with diagonal wheels (interpreted for a small problem while numba is
    not loaded, :func:`regensus.jit.interpret`)."""
    out = np.empty((system.n_designs, system.n_moments))
    args = (system.K, system.M, system.C, system.kt, ct, system.cb, system.g, seat, phase, R, sgn, omega, wts, wk2)
    # a read-only array is another numba type (another compilation): the shared, read-only caches go in as copies
    args = tuple(a if a.flags.writeable else a.copy() for a in args)  # type: ignore[assignment]
    if interpret(system.n_designs * omega.size):
        with np.errstate(all="ignore"):
            try:
                spectral_moments.interpreted()(*args, out)
                return out
            except (ZeroDivisionError, OverflowError, ValueError):
                pass
    spectral_moments(*args, out)
    return out


def moments(
    system: CornerSystem, f, wts, G_d, wk2, u: float, tracks: str, road_class: str | None = None, seat=None
) -> np.ndarray:
    """The integrals of every design on the nodes ``f`` [Hz] with quadrature weights ``wts`` [Hz] (``∫ S df =
    Σ w_k S(f_k)``), road PSD ``G_d`` and ``|W_k|²`` there, at speed ``u`` [m/s] on ``tracks``.

    Returns ``(n_d, n_b + 1 + PER_CORNER n_c)``: the body accelerations' variances, the Wk-weighted seat's, then
    per corner the slots of :data:`~regensus.analysis.vehicle_spectral_kernel.PER_CORNER`. A design whose dynamic
    stiffness is singular at a node has NaN in its first entry. ``road_class`` (the class of ``G_d``) lets a
    uniform grid's road columns come from the cache; ``seat`` (n_b,) replaces the system's seat row.
    """
    seat = system.seat if seat is None else np.ascontiguousarray(seat, dtype=float)
    f = np.ascontiguousarray(f, dtype=float)
    omega = 2.0 * np.pi * f
    wts, wk2 = np.ascontiguousarray(wts, dtype=float), np.ascontiguousarray(wk2, dtype=float)
    if system.ct_law is not None:
        ct = np.ascontiguousarray(system.ct_law(f, np.arange(system.n_designs)), dtype=float)
    else:
        ct = np.ascontiguousarray(system.ct[:, :, None], dtype=float)
    if system.layout != "full":
        R, sgn = road_columns(f, G_d, u, tracks, system.layout, system.w_f, system.w_r, road_class)
        return _kernel(system, ct, R, sgn, omega, wts, wk2, _phase(system.behind_m, f, omega, u), seat)
    (Rs, ss), (Ra, sa) = road_columns(f, G_d, u, tracks, "full", system.w_f, system.w_r, road_class)
    if not system.parts:
        system.parts[:] = _split(system)
    sym, anti = system.parts
    ct, phase = np.ascontiguousarray(ct[:, [0, 2]]), _phase(sym.behind_m, f, omega, u)
    o_s = _kernel(sym, ct, Rs, ss, omega, wts, wk2, phase, np.ascontiguousarray(seat[:2]))
    o_a = _kernel(anti, ct, Ra, sa, omega, wts, wk2, phase, np.ascontiguousarray(seat[2:]))
    out = np.empty((system.n_designs, system.n_moments))
    out[:, :2] = o_s[:, :2]  # heave, pitch
    out[:, 2] = o_a[:, 0]  # roll
    out[:, 3] = o_s[:, 2] + o_a[:, 1]  # the seat: z̈ + x θ̈ from the sum, y φ̈ from the difference
    for i, axle in enumerate((0, 0, 1, 1)):  # fl, fr, rl, rr: (Q_± of the axle)/√2 each, one system per column
        s0, a0, o = 3 + PER_CORNER * axle, 2 + PER_CORNER * axle, 4 + PER_CORNER * i
        out[:, o : o + PER_CORNER] = 0.5 * (o_s[:, s0 : s0 + PER_CORNER] + o_a[:, a0 : a0 + PER_CORNER])
    bad = np.isnan(o_s[:, 0]) | np.isnan(o_a[:, 0])
    out[bad, 0] = np.nan
    return out


# ------------------------------------------------------------------ the half and full car's designs as arrays
def corner_rates(
    base: VehicleParameters, cols: dict[str, np.ndarray], axle: str, n: int, tire_law: bool = False
) -> dict[str, np.ndarray]:
    """One corner of ``axle`` at the wheel, per design (arrays ``(n,)``): ``m_u, k_s, c_s, c_e, b, k_t, c_t``
    (motion ratio ``r``: ``r²`` times the damper-side values) and ``load_fraction``.

    A corner with the law ``c_t(f)`` (``c_t_<axle> = "law"``) is refused, unless ``tire_law`` (the caller adds
    the law per frequency, :func:`tire_damping_law`): its ``c_t`` is then 0.

    The derived values follow :mod:`regensus.parameters.suspension`: ``c_e = k_e k_f / (R_int + R_load)``
    unless ``c_e`` is given, ``b = (J_M + J_S)(2π/lead)²`` unless ``b`` is given, ``load_fraction =
    R_load / (R_int + R_load)`` (theory §1.1, §1.2).
    """
    p = base.corner(axle)  # type: ignore[arg-type]
    from regensus.parameters.vehicle import CORNER_SYMBOLS

    sw = {s: cols[f"{s}_{axle}"] for s in CORNER_SYMBOLS if f"{s}_{axle}" in cols}
    nonlinear = [f"{s}_{axle}" for s in p.nonlinear_elements] + [
        f"{s}_{axle}" for s in sw if s in LINEAR_DEFAULTS or s in SHAPE_DEFAULTS
    ]
    if nonlinear:  # the spectral model is linear: the element would be dropped
        raise ParameterError(
            f"{', '.join(nonlinear)}: the spectral half and full car take linear dampers (friction, asymmetric "
            "dampers and stops run in the time domain: simulate; the rectifier on the quarter car)"
        )

    def get(s: str) -> np.ndarray:
        if s in sw:
            return sw[s]
        v = getattr(p, s)
        return np.full(n, np.nan if v is None else float(v))

    law = "c_t" not in sw and p.c_t == "law"
    if law and not tire_law:
        raise ParameterError(
            f"c_t_{axle} = 'law': the vehicle models need a constant tire damping (the c_t(f) law runs on the random "
            f"road only: regensus random, a route's ISO segments); set c_t_{axle} to a number"
        )
    if law and any(f"{s}_{axle}" in cols for s in ("c_t_alpha", "c_t_beta")):
        raise ParameterError(
            f"c_t_alpha_{axle}, c_t_beta_{axle}: the vehicle's c_t(f) law is one per axle for all the designs; "
            f"vary c_t_{axle} (a constant) instead"
        )
    if "c_e" in sw:
        c_e = sw["c_e"]
    elif p.c_e is None and p.k_e is not None and any(s in sw for s in ("k_e", "k_f", "R_int", "R_load")):
        c_e = get("k_e") * get("k_f") / (get("R_int") + get("R_load"))
    else:
        c_e = np.full(n, float(p.em_damping))
    if "b" in sw:
        b = sw["b"]
    elif p.b is None and p.lead is not None and any(s in sw for s in ("lead", "J_M", "J_S")):
        b = (get("J_M") + get("J_S")) * (2.0 * math.pi / get("lead")) ** 2
    else:
        b = np.full(n, float(p.inertance))
    if p.R_int is not None and any(s in sw for s in ("R_int", "R_load")):
        lf = get("R_load") / (get("R_int") + get("R_load"))
    else:
        lf = np.full(n, float(p.load_fraction))
    mr = cols.get(f"motion_ratio_{axle}", np.full(n, float(getattr(base, f"motion_ratio_{axle}"))))
    r2 = mr**2
    return {
        "m_u": get("m_u"),
        "k_s": r2 * get("k_s"),
        "c_s": r2 * get("c_s"),
        "c_e": r2 * c_e,
        "b": r2 * b,
        "k_t": get("k_t"),
        "c_t": np.zeros(n) if law else get("c_t"),
        "load_fraction": lf,
    }


def tire_damping_law(base: VehicleParameters, model: str, ct: np.ndarray):
    """``ct_law(f, rows)`` of a vehicle whose tires on an axle follow ``c_t(f)`` (``c_t_<axle> = "law"``), or None:
    each corner's tire damping (rows, n_c, n_f) at the frequencies ``f`` [Hz], the law's axles from the corner's
    own :meth:`~regensus.parameters.suspension.SuspensionParameters.tire_damping_at` (the quarter car's law, theory
    §1.2; twice it for the half car's axle), the others their constant ``ct`` (n_d, n_c)."""
    from regensus.mechanics.vehicle import FULL_CORNERS, HALF_CORNERS

    table = FULL_CORNERS if model == "full" else HALF_CORNERS
    axles = [ax for ax, _ in table.values()]
    law_axles = {ax for ax in set(axles) if base.corner(ax).c_t == "law"}  # type: ignore[arg-type]
    if not law_axles:
        return None
    scale = 1.0 if model == "full" else 2.0
    corner = {ax: base.corner(ax) for ax in law_axles}  # type: ignore[arg-type]

    def law(f, rows):
        f = np.asarray(f, float)
        base_ct = np.asarray(ct, float)[rows]
        out = np.repeat(base_ct[:, :, None], f.size, axis=2)
        for i, ax in enumerate(axles):
            if ax in law_axles:
                out[:, i, :] = scale * corner[ax].tire_damping_at(f)
        return out

    return law


def system_arrays(
    base: VehicleParameters,
    cols: dict[str, np.ndarray],
    n: int,
    model: str,
    engine: bool = False,
    seat_position=(0, 0),
    tire_law: bool = False,
):
    """Per-design ``K, M, C`` (n, n_q, n_q), per-corner rates (n, n_c), stroke map body part ``g`` (n, n_c, n_b)
    and geometry of every design, assembled as :class:`~regensus.mechanics.vehicle.Vehicle` does (theory §9.1).

    With ``engine``: ``K, M, C, rates`` and the designs as the spectral engine reads them
    (:class:`~regensus.analysis.spectral_engine.CornerSystem`, the seat at ``seat_position`` (x, y) [m]); with
    ``tire_law`` too, an axle's tire law ``c_t(f)`` as its ``ct_law`` (:func:`tire_damping_law`; ``K, M, C`` and
    the rates then hold that axle's ``c_t`` as 0)."""

    def body(name: str) -> np.ndarray:
        return cols[name] if name in cols else np.full(n, float(getattr(base, name)))

    from regensus.mechanics.vehicle import FULL_CORNERS, HALF_CORNERS  # the vehicle's layout (not the quarter car's)

    table = FULL_CORNERS if model == "full" else HALF_CORNERS
    scale = 1.0 if model == "full" else 2.0
    rates_ax = {ax: corner_rates(base, cols, ax, n, tire_law and engine) for ax in ("f", "r")}
    keys = ("m_u", "k_s", "c_s", "c_e", "b", "k_t", "c_t", "load_fraction")
    r = {
        k: np.stack([(1.0 if k == "load_fraction" else scale) * rates_ax[ax][k] for ax, _ in table.values()], axis=1)
        for k in keys
    }
    l_f, l_r, w_f, w_r = body("l_f"), body("l_r"), body("w_f"), body("w_r")
    a = np.stack([l_f if ax == "f" else -l_r for ax, _ in table.values()], axis=1)
    e = np.stack([side * 0.5 * (w_f if ax == "f" else w_r) for ax, side in table.values()], axis=1)
    nb = 3 if model == "full" else 2
    nc = len(table)
    nq = nb + nc
    G = np.zeros((n, nc, nq))
    G[:, :, 0] = -1.0
    G[:, :, 1] = -a
    if model == "full":
        G[:, :, 2] = -e
    G[:, np.arange(nc), nb + np.arange(nc)] = 1.0
    Karb = np.zeros((n, nc, nc))
    if model == "full":
        corners = list(table)
        for ax, w in (("f", w_f), ("r", w_r)):
            i, j = corners.index(ax + "l"), corners.index(ax + "r")
            k = body(f"k_arb_{ax}") / w**2
            Karb[:, i, i] += k
            Karb[:, j, j] += k
            Karb[:, i, j] -= k
            Karb[:, j, i] -= k
    wheel = nb + np.arange(nc)
    masses = [body("m_s"), body("I_y")] + ([body("I_x")] if model == "full" else [])
    M = np.einsum("dci,dc,dcj->dij", G, r["b"], G)
    M[:, np.arange(nb), np.arange(nb)] += np.stack(masses, axis=1)
    M[:, wheel, wheel] += r["m_u"]
    K = np.einsum("dci,dce,dej->dij", G, Karb + r["k_s"][:, :, None] * np.eye(nc), G)
    K[:, wheel, wheel] += r["k_t"]
    C0 = np.einsum("dci,dc,dcj->dij", G, r["c_s"] + r["c_e"], G)
    for X in (M, K, C0):
        X[:] = 0.5 * (X + X.transpose(0, 2, 1))
    C = C0.copy()
    C[:, wheel, wheel] += r["c_t"]
    geometry = (l_f + l_r, w_f, w_r)
    if not engine:
        return K, M, C, r, np.ascontiguousarray(G[:, :, :nb]), geometry
    behind = np.stack([np.zeros(n) if ax == "f" else l_f + l_r for ax, _ in table.values()], axis=1)
    seat = np.array([1.0, seat_position[0], seat_position[1]][:nb])
    system = CornerSystem(
        model,
        K,
        M,
        C0,
        np.ascontiguousarray(r["k_t"]),
        np.ascontiguousarray(r["c_t"]),
        np.ascontiguousarray(np.stack([r["c_s"] + r["c_e"], r["b"]], axis=-1)),
        np.ascontiguousarray(G[:, :, :nb]),
        seat,
        behind,
        np.ascontiguousarray(w_f),
        np.ascontiguousarray(w_r),
        ct_law=tire_damping_law(base, model, r["c_t"]) if tire_law else None,
    )
    return K, M, C, r, system


def state_eigenvalues(K, M, C) -> np.ndarray:
    """Eigenvalues (n_d, 2 n) of the state matrices ``[[0, I], [−M⁻¹K, −M⁻¹C]]`` [1/s]."""
    nd, nq = K.shape[0], K.shape[1]
    A = np.zeros((nd, 2 * nq, 2 * nq))
    A[:, :nq, nq:] = np.eye(nq)
    Mi = np.linalg.inv(M)
    A[:, nq:, :nq] = -Mi @ K
    A[:, nq:, nq:] = -Mi @ C
    return np.linalg.eigvals(A)


def state_poles(K, M, C, model) -> np.ndarray:
    """Eigenvalues (n_d, 14) of the full car (8 for the half car) [1/s].

    The full car's corners are per axle, so it is symmetric left-right: in the sums and differences of each
    axle's wheels ``K, M, C`` split into a symmetric block (heave, pitch, wheels in phase) and an antisymmetric
    one (roll, wheels in anti-phase), whose 8×8 and 6×6 state matrices cost a quarter of the 14×14 one; the
    split is checked and, if a block coupling is found (above 1e-12 of the matrix), the full matrix is used."""
    if model != "full":
        return state_eigenvalues(K, M, C)
    h = 1.0 / math.sqrt(2.0)
    T = np.zeros((7, 7))  # columns: z, θ, fl+fr, rl+rr | φ, fl−fr, rl−rr (coordinates z, θ, φ, fl, fr, rl, rr)
    T[0, 0] = T[1, 1] = T[2, 4] = 1.0
    T[3, 2] = T[4, 2] = T[5, 3] = T[6, 3] = h
    T[3, 5] = T[5, 6] = h
    T[4, 5] = T[6, 6] = -h
    Kt, Mt, Ct = (T.T @ X @ T for X in (K, M, C))
    off = max(
        float(np.max(np.abs(X[:, :4, 4:]) / (np.max(np.abs(X), axis=(1, 2))[:, None, None] + 1e-300)))
        for X in (Kt, Mt, Ct)
    )
    if off > 1e-12:
        return state_eigenvalues(K, M, C)
    sym = state_eigenvalues(Kt[:, :4, :4], Mt[:, :4, :4], Ct[:, :4, :4])
    anti = state_eigenvalues(Kt[:, 4:, 4:], Mt[:, 4:, 4:], Ct[:, 4:, 4:])
    return np.concatenate([sym, anti], axis=1)


__all__ = [
    "LAYOUTS",
    "CornerSystem",
    "block_factor",
    "corner_rates",
    "moments",
    "road_columns",
    "state_poles",
    "system_arrays",
]
