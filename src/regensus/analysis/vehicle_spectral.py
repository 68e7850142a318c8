"""Random-road statistics of many half- or full-car designs at once (theory §9.2).

:func:`vehicle_spectral_statistics` gives, for arrays of designs, the metrics of
:func:`regensus.analysis.vehicle.vehicle_random_road_statistics` — totals and per corner — through the
compiled kernel :func:`regensus.analysis.vehicle_spectral_kernel.spectral_moments`: the second-order form
``Z(ω) = K − ω² M + jω C`` solved per design and frequency for the columns of a real factor of the corners'
cross-spectral matrix, and Simpson's rule in ``ln f`` accumulated in the kernel.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from regensus.analysis.comfort import weighting_magnitude
from regensus.analysis.spectral_grid import (
    DAMPING_PER_SPACING,
    MIN_DAMPING_RATIO,
    refined_grid,
    require_damped,
    simpson_weights,
    unresolved,
)
from regensus.analysis.vehicle import check_half_car_seat, modes_unchecked
from regensus.analysis.vehicle_spectral_kernel import PER_CORNER, spectral_moments
from regensus.checks import require_memory
from regensus.errors import ParameterError, ResultCheckError, SettingsError
from regensus.mechanics.vehicle import FULL_CORNERS, HALF_CORNERS, MODELS, Vehicle
from regensus.parameters.suspension import LINEAR_DEFAULTS, SHAPE_DEFAULTS
from regensus.parameters.vehicle import CORNER_SYMBOLS, VehicleParameters, vehicle_parameter_names
from regensus.roads import ISO_BAND, iso8608_psd_temporal
from regensus.roads.checks import check_number
from regensus.roads.two_track import check_tracks, track_coherence

#: default log-grid size: relative error ≤ 2e-6 against 8001 points for generic_sedan_emd designs with modal
#: damping ratios ≥ 0.11 (≤ 1e-4 whenever ζ ≥ :func:`required_damping_ratio`, 0.097 for this grid)
DEFAULT_N_POINTS = 201
#: the per-corner estimate of the damping ratios screens the designs: those it puts below SCREEN times the
#: ratio the grid resolves get their exact poles (measured on 3000 random generic_sedan_emd designs over
#: c_e, I_x, I_y, k_arb, m_s, b, k_s, k_t, m_u and the motion ratio: the estimate is 0.29–5.3 times the exact
#: smallest modal damping ratio; the exact check costs ~18 µs per screened design, +23 % of the kernel at 201 points)
SCREEN = 8.0
#: designs per kernel call (bounds the per-design matrices and road factors held at once)
BLOCK = 4096
#: metrics of the body (the quarter car's names for heave at the centre of gravity)
BODY_METRICS = {
    "body_acceleration_rms": "m/s²",
    "pitch_acceleration_rms": "rad/s²",
    "roll_acceleration_rms": "rad/s²",
    "body_acceleration_wk_rms": "m/s²",
}
#: total metrics: powers summed over the corners, RMS values the largest corner's
TOTAL_METRICS = {
    "tire_deflection_rms": "m",
    "suspension_stroke_rms": "m",
    "tire_load_rms": "N",
    "power_damper_w": "W",
    "power_motor_w": "W",
    "power_tire_w": "W",
    "power_load_w": "W",
    "power_absorbed_w": "W",
    "efficiency": "1",
}
#: per-corner metrics: ``<name>_<corner>`` for powers, ``<name>_<corner>`` for RMS values
CORNER_METRICS = {
    "power_damper": "W",
    "power_motor": "W",
    "power_tire": "W",
    "power_load": "W",
    "power_absorbed": "W",
    "suspension_stroke_rms": "m",
    "tire_deflection_rms": "m",
    "tire_load_rms": "N",
}


def corner_metric(name: str, corner: str) -> str:
    """The column of a per-corner metric: ``power_motor_fl_w``, ``suspension_stroke_rms_fl``."""
    return f"{name}_{corner}_w" if name.startswith("power_") else f"{name}_{corner}"


def vehicle_metrics(model: str = "full") -> dict[str, str]:
    """Every metric of :func:`vehicle_spectral_statistics` for ``model`` and its unit."""
    corners = FULL_CORNERS if model == "full" else HALF_CORNERS
    out = {k: u for k, u in BODY_METRICS.items() if model == "full" or k != "roll_acceleration_rms"}
    out.update(TOTAL_METRICS)
    for c in corners:
        out.update({corner_metric(k, c): u for k, u in CORNER_METRICS.items()})
    return out


def required_damping_ratio(n_points: int, band_hz: tuple[float, float]) -> float:
    """The smallest modal damping ratio the grid of ``n_points`` log points over ``band_hz`` [Hz] resolves to
    1e-4: ``DAMPING_PER_SPACING · ln(f_max/f_min) / (N − 1)`` [-]."""
    return DAMPING_PER_SPACING * math.log(band_hz[1] / band_hz[0]) / (n_points - 1)


def design_arrays(designs: Mapping[str, np.ndarray], base: VehicleParameters, validate: bool = True):
    """The swept parameters as 1-D float arrays of one length ``n``; :class:`ParameterError` /
    :class:`SettingsError` in one line for unknown names, ragged or non-finite arrays, values out of range."""
    if not isinstance(designs, Mapping):
        raise SettingsError(f"designs must be a mapping {{name: array}}, got {type(designs).__name__}")
    names = vehicle_parameter_names()
    cols: dict[str, np.ndarray] = {}
    for name, val in designs.items():
        if name not in names:
            import difflib

            hint = difflib.get_close_matches(str(name), names, n=1)
            did = f" (did you mean {hint[0]}?)" if hint else ""
            raise ParameterError(f"unknown vehicle parameter '{name}'{did}; names end in _f / _r per axle")
        try:
            a = np.atleast_1d(np.asarray(val, dtype=float))
        except (TypeError, ValueError):
            raise ParameterError(f"{name} must be an array of numbers [SI], got {type(val).__name__}") from None
        if a.ndim != 1:
            raise SettingsError(f"{name} must be a 1-D array of designs, got shape {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ParameterError(f"{name} has non-finite values; give finite numbers in SI units")
        cols[name] = a
    sizes = {a.size for a in cols.values()}
    if len(sizes) > 1:
        raise SettingsError(f"the design arrays must have one length, got {sorted(sizes)}")
    if validate:
        for name, a in cols.items():
            if a.size:
                for v in (float(a.min()), float(a.max())):
                    base.with_overrides({name: v})  # ParameterError naming the parameter and its range
    return cols, (sizes.pop() if sizes else 1)


def corner_rates(base: VehicleParameters, cols: dict[str, np.ndarray], axle: str, n: int) -> dict[str, np.ndarray]:
    """One corner of ``axle`` at the wheel, per design (arrays ``(n,)``): ``m_u, k_s, c_s, c_e, b, k_t, c_t``
    (motion ratio ``r``: ``r²`` times the damper-side values) and ``load_fraction``.

    The derived values follow :mod:`regensus.parameters.suspension`: ``c_e = k_e k_f / (R_int + R_load)``
    unless ``c_e`` is given, ``b = (J_M + J_S)(2π/lead)²`` unless ``b`` is given, ``load_fraction =
    R_load / (R_int + R_load)`` (theory §1.1, §1.2).
    """
    p = base.corner(axle)  # type: ignore[arg-type]
    sw = {s: cols[f"{s}_{axle}"] for s in CORNER_SYMBOLS if f"{s}_{axle}" in cols}
    nonlinear = [f"{s}_{axle}" for s in p.nonlinear_elements] + [
        f"{s}_{axle}" for s in sw if s in LINEAR_DEFAULTS or s in SHAPE_DEFAULTS
    ]
    if nonlinear:  # the spectral model is linear: the element would be dropped
        raise ParameterError(
            f"{', '.join(nonlinear)}: the half and full car take linear dampers (friction, asymmetric dampers, "
            "stops and the rectifier run on the quarter car: simulate, loop)"
        )

    def get(s: str) -> np.ndarray:
        if s in sw:
            return sw[s]
        v = getattr(p, s)
        return np.full(n, np.nan if v is None else float(v))

    if "c_t" not in sw and p.c_t == "law":
        raise ParameterError(
            f"c_t_{axle} = 'law': the vehicle models need a constant tire damping; set c_t_{axle} to a number"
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
        "c_t": get("c_t"),
        "load_fraction": lf,
    }


def system_arrays(base: VehicleParameters, cols: dict[str, np.ndarray], n: int, model: str):
    """Per-design ``K, M, C`` (n, n_q, n_q), per-corner rates (n, n_c), stroke map body part ``g`` (n, n_c, n_b)
    and geometry of every design, assembled as :class:`~regensus.mechanics.vehicle.Vehicle` does (theory §9.1)."""

    def body(name: str) -> np.ndarray:
        return cols[name] if name in cols else np.full(n, float(getattr(base, name)))

    table = FULL_CORNERS if model == "full" else HALF_CORNERS
    scale = 1.0 if model == "full" else 2.0
    rates_ax = {ax: corner_rates(base, cols, ax, n) for ax in ("f", "r")}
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
    C = np.einsum("dci,dc,dcj->dij", G, r["c_s"] + r["c_e"], G)
    C[:, wheel, wheel] += r["c_t"]
    for X in (M, K, C):
        X[:] = 0.5 * (X + X.transpose(0, 2, 1))
    return K, M, C, r, np.ascontiguousarray(G[:, :, :nb]), (l_f + l_r, w_f, w_r)


def road_factor(f, G_d, u, tracks, model, w_f, w_r):
    """Real columns ``R`` (n_g, n_f, r, n_c) and signs (n_g, n_f, r) with ``S_u = D (Σ_k sgn_k R_k R_kᵀ) D*``,
    ``D = diag(e^{−jωτ_i})``: the corners' cross-spectral matrix of :func:`~regensus.analysis.vehicle.
    corner_cross_spectra` without its delays (theory §9.2).

    The half car's inputs are the mean of each axle's two tracks, ``(1 + γ)/2`` of the full car's sum block below
    (one block, a corner per axle; ``√G_d (1, 1)`` on identical tracks). The full car's coherence matrix commutes
    with the left-right swap, so in the sum and difference of each axle's corners it is two 2×2 blocks,
    ``[[1 ± γ_f, 1 ± γ_x], [1 ± γ_x, 1 ± γ_r]]`` (``γ_f``, ``γ_r`` the coherence at the front and rear track
    width, ``γ_x`` at their mean), each factored as ``L D Lᵀ``; a pivot below 1e-12 of its block drops its column.
    """
    nf = f.size
    sq = np.sqrt(G_d)
    half = model == "half"
    w_f, w_r = np.atleast_1d(w_f), np.atleast_1d(w_r)
    if np.all(w_f == w_f[0]) and np.all(w_r == w_r[0]):
        w_f, w_r = w_f[:1], w_r[:1]
    n_sp = f / u
    ng = w_f.size

    def coh(w):
        return track_coherence(np.outer(w, n_sp), 1.0, tracks)  # γ depends on n·w only

    gf, gr, gx = coh(w_f), coh(w_r), coh(0.5 * (w_f + w_r))
    nc = 2 if half else 4
    R = np.zeros((ng, nf, nc, nc))
    S = np.zeros((ng, nf, nc))
    h = 1.0 / math.sqrt(2.0)
    for blk, sign in enumerate((1.0,) if half else (1.0, -1.0)):  # sum (fl + fr, rl + rr), then difference
        p, q, s = 1.0 + sign * gf, 1.0 + sign * gx, 1.0 + sign * gr
        # the half car's corners are the axles' means (fl + fr)/2 = (sum mode)/√2
        vf = np.array([h, 0.0]) if half else np.array([h, sign * h, 0.0, 0.0])
        vr = np.array([0.0, h]) if half else np.array([0.0, 0.0, h, sign * h])
        with np.errstate(divide="ignore", invalid="ignore"):
            ok = p > 1e-12 * (np.abs(p) + np.abs(s) + 1e-300)
            ell = np.where(ok, q / np.where(ok, p, 1.0), 0.0)
            d1 = np.where(ok, p, 0.0)
            d2 = s - ell * q
            d2 = np.where(np.abs(d2) > 1e-12 * (np.abs(s) + np.abs(p)), d2, 0.0)
        c1, c2 = 2 * blk, 2 * blk + 1
        R[:, :, c1, :] = np.sqrt(np.abs(d1))[..., None] * (vf + ell[..., None] * vr)
        R[:, :, c2, :] = np.sqrt(np.abs(d2))[..., None] * vr
        S[:, :, c1] = np.sign(d1)
        S[:, :, c2] = np.sign(d2)
    R *= sq[None, :, None, None]
    S[:, G_d <= 0, :] = 0.0
    return R, S


def vehicle_spectral_statistics(
    designs: Mapping[str, np.ndarray],
    base,
    road_class: str,
    speed_m_s: float,
    tracks: str = "isotropic",
    model: str | None = None,
    band=ISO_BAND,
    n_points: int = DEFAULT_N_POINTS,
    seat_position_m=(0.0, 0.0),
    validate: bool = True,
) -> dict[str, np.ndarray]:
    """Random-road metrics of many half- or full-car designs on a two-track ISO 8608 road, with the cross-spectra.

    Parameters
    ----------
    designs : mapping of str to array_like
        Swept vehicle parameters (canonical names, e.g. ``c_e_f``, ``k_s_r``, ``m_s``) [SI], 1-D arrays of one
        length; the other parameters come from ``base``.
    base : VehicleParameters or Vehicle
        The vehicle the designs change (a :class:`Vehicle` also gives the model).
    road_class : str
        ISO 8608 class ``"A"`` … ``"H"``.
    speed_m_s : float
        Speed [m/s], > 0.
    tracks : {"isotropic", "identical", "independent"}, default "isotropic"
        Coherence of the left and right tracks; the half car runs on the mean of each axle's two.
    model : {"full", "half"}, optional
        Default: the :class:`Vehicle`'s model, or ``"full"`` for parameters.
    band : tuple of float, default ISO_BAND
        Spatial band ``(n_min, n_max)`` [cycles/m].
    n_points : int, default DEFAULT_N_POINTS
        Log-grid size for Simpson's rule in ``ln f`` (made odd), in [101, 100001].
    seat_position_m : (float, float), default (0, 0)
        Seat ``x`` ahead of the centre of gravity and ``y`` to its left [m] for ``body_acceleration_wk_rms``.
    validate : bool, default True
        Check the extremes of every swept parameter against the parameter ranges.

    Returns
    -------
    dict of str to numpy.ndarray
        Every metric of :func:`vehicle_metrics` (shape ``(n_designs,)``): the body's heave
        (``body_acceleration_rms``, at the centre of gravity), pitch and roll accelerations [m/s², rad/s²], the
        Wk-weighted seat acceleration [m/s²], the largest corner's RMS stroke, tire deflection [m] and tire
        load [N], the powers summed over the corners [W], ``efficiency`` = P_motor / P_absorbed [-], and per
        corner ``power_<kind>_<corner>_w`` [W], ``suspension_stroke_rms_<corner>``,
        ``tire_deflection_rms_<corner>`` [m], ``tire_load_rms_<corner>`` [N]. The same quantities as
        :func:`~regensus.analysis.vehicle.vehicle_random_road_statistics` (its ``to_dict``) and its ``corners``.

    Raises
    ------
    ParameterError
        For an unknown name or a value out of range.
        For a design with an undamped mode (damping ratio below
        :data:`~regensus.analysis.spectral_grid.MIN_DAMPING_RATIO`), naming the mode.
    SettingsError
        For bad settings.
    ResultCheckError
        When a variance is not finite or negative, or a design's dynamic stiffness is singular.

    Notes
    -----
    A design with a mode the grid does not resolve (damping ratio below :func:`required_damping_ratio`,
    half-power bandwidth under 3.5 grid spacings) is integrated again on its own grid, bisected around its
    modes (:func:`~regensus.analysis.spectral_grid.refined_grid`, theory §8.3). The designs are screened with a
    per-corner estimate of the damping ratios (the wheel hop's ``(c + c_t) / (2 √((k_s + k_t)(m_u + b)))``,
    the body's ``c / (2 √(k_s k_t/(k_s + k_t) m_c))`` with the corner's static body mass ``m_c``); those below
    :data:`SCREEN` times the resolved ratio get their exact poles.

    ``σ_y² = ∫ (H S_u Hᴴ)_yy df`` with ``H`` from ``Z(ω) Q = Uᵀ diag(k_t + jω c_t) x_g``; ``S_u = D (Σ_k sgn_k
    R_k R_kᵀ) D*`` (:func:`road_factor`), so each output's PSD is ``Σ_k sgn_k |h R_k|²`` with one solve per
    column (one for the half car, two for the full car with equal track widths). Simpson's rule in ``ln f``
    on the grid of :func:`~regensus.analysis.vehicle.vehicle_random_road_statistics`, accumulated in the
    compiled kernel.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §9.2.
    """
    if isinstance(base, Vehicle):
        model = base.model if model is None else model
        base = base.params
    params: Any = base
    if not isinstance(params, VehicleParameters):
        raise ParameterError(
            f"base must be VehicleParameters or a Vehicle (Vehicle.from_preset('generic_sedan')), got "
            f"{type(params).__name__}"
        )
    base = params
    model = "full" if model is None else model
    if model not in MODELS:
        raise SettingsError(f"model must be 'full' or 'half', got {model!r}")
    tracks = check_tracks(tracks)
    u = check_number("speed", speed_m_s, lo=0.0, strict=True, unit="m/s")
    if isinstance(n_points, bool) or not isinstance(n_points, int | np.integer) or not 101 <= n_points <= 100_001:
        raise SettingsError(f"n_points must be an integer in [101, 100001], got {n_points!r}")
    try:
        x_seat, y_seat = seat_position_m
    except (TypeError, ValueError):
        raise SettingsError(f"seat_position_m must be (x, y) [m], got {seat_position_m!r}") from None
    x_seat = check_number("seat x", x_seat, lo=-2 * base.wheelbase, hi=2 * base.wheelbase, unit="m")
    y_seat = check_number("seat y", y_seat, lo=-max(base.w_f, base.w_r), hi=max(base.w_f, base.w_r), unit="m")
    check_half_car_seat(model, y_seat)
    lo, hi = (check_number("band", b, lo=0.0, strict=True, unit="cycles/m") for b in band)
    if not lo < hi:
        raise SettingsError(f"band must be (n_min, n_max) with n_min < n_max, got {band!r}")
    from regensus.roads import ISO_CLASSES

    if not isinstance(road_class, str) or road_class.upper() not in ISO_CLASSES:
        raise SettingsError(f"road_class must be an ISO 8608 class A–H, got {road_class!r}")
    cols, n = design_arrays(designs, base, validate)
    nf = int(n_points) | 1
    f = np.geomspace(lo * u, hi * u, nf)
    lnf = np.log(f)
    wts = simpson_weights(nf, (lnf[-1] - lnf[0]) / (nf - 1)) * f
    wk2 = weighting_magnitude(f, "Wk") ** 2
    G_d = iso8608_psd_temporal(f, road_class, u)
    corners = tuple(FULL_CORNERS if model == "full" else HALF_CORNERS)
    nb, nc = (3, 4) if model == "full" else (2, 2)
    seat = np.array([1.0, x_seat, y_seat][:nb])
    zeta_min = required_damping_ratio(nf, (float(f[0]), float(f[-1])))
    per_design = 8 * (3 * (nb + nc) ** 2 + nc * (nb + 12) + nb + 1 + PER_CORNER * nc) + 8 * nf * 20 * nc
    require_memory(min(n, BLOCK) * per_design + 8 * nf * 40, "the vehicle spectral statistics", "use fewer points")
    metrics = vehicle_metrics(model)
    res = {k: np.empty(n) for k in metrics}
    what = f"random-road statistics of the designs (class {road_class.upper()} at {u:g} m/s)"
    for s in range(0, n, BLOCK):
        sub = {k: v[s : s + BLOCK] for k, v in cols.items()}
        m = min(BLOCK, n - s)
        K, M, C, r, g, (wb, w_f, w_r) = system_arrays(base, sub, m, model)
        band_hz = (float(f[0]), float(f[-1]))
        fine = _check_damping(r, base, sub, m, model, zeta_min, nf, s, K, M, C, band_hz, what)
        tau = np.zeros((m, nc))
        tau[:, [i for i, c in enumerate(corners) if c[0] == "r"]] = (wb / u)[:, None]
        out = np.empty((m, nb + 1 + PER_CORNER * nc))

        block = (K, M, C, r, g, tau, w_f, w_r, u, tracks, model, seat)
        _moments(block, slice(None), f, wts, G_d, wk2, out)
        # a design whose modes the shared grid does not resolve: again on its own refined grid (cost only there)
        for i, (fn_i, z_i) in fine.items():
            fq, wq = refined_grid(band_hz, nf, fn_i, z_i)
            o = np.empty((1, out.shape[1]))
            gq, wkq = iso8608_psd_temporal(fq, road_class, u), weighting_magnitude(fq, "Wk") ** 2
            _moments(block, slice(i, i + 1), fq, wq, gq, wkq, o)
            out[i] = o[0]
        if np.any(np.isnan(out[:, 0])):
            i = s + int(np.flatnonzero(np.isnan(out[:, 0]))[0])
            raise ResultCheckError(
                f"{what}: design {i} has a singular dynamic stiffness (an undamped mode); give it damping"
            )
        _fill(res, out, r, corners, nb, slice(s, s + m), model)
    _finish(res, corners, what)
    tire = np.flatnonzero(res["power_tire_w"] > 0)
    if tire.size:  # one warning for all designs (their numbers differ; each run's own: vehicle_random_road_statistics)
        from regensus.checks import plausibility

        plausibility(
            f"{what}: the tire-damping powers (power_tire_w) of the designs with c_t > 0 are set by "
            f"the top of the road's band, n_max = {hi:.4g} cycles/m: the ISO 8608 road velocity is white, so c_t "
            "dissipates more the higher n_max (theory §2, band-limited tire damping); compare designs on one band"
        )
    return res


def _moments(block, rows, f, wts, G_d, wk2, out) -> None:
    """The compiled kernel for the designs ``rows`` of a block on the nodes ``f`` [Hz] with the quadrature weights
    ``wts`` [Hz], road PSD ``G_d`` and ``|W_k|²`` there, into ``out``."""
    K, M, C, r, g, tau, w_f, w_r, u, tracks, model, seat = block
    R, sgn = road_factor(f, G_d, u, tracks, model, w_f[rows], w_r[rows])
    keep = np.flatnonzero(np.any(sgn != 0, axis=(0, 1)))  # columns used at some frequency
    R, sgn = np.ascontiguousarray(R[:, :, keep]), np.ascontiguousarray(sgn[:, :, keep])
    Kr, Mr, Cr, kt, ct, gr, tr = (np.ascontiguousarray(X[rows]) for X in (K, M, C, r["k_t"], r["c_t"], g, tau))
    spectral_moments(Kr, Mr, Cr, kt, ct, gr, seat, tr, R, sgn, 2.0 * np.pi * f, wts, wk2, out)


def _state_eigenvalues(K, M, C) -> np.ndarray:
    """Eigenvalues (n_d, 2 n) of the state matrices ``[[0, I], [−M⁻¹K, −M⁻¹C]]`` [1/s]."""
    nd, nq = K.shape[0], K.shape[1]
    A = np.zeros((nd, 2 * nq, 2 * nq))
    A[:, :nq, nq:] = np.eye(nq)
    Mi = np.linalg.inv(M)
    A[:, nq:, :nq] = -Mi @ K
    A[:, nq:, nq:] = -Mi @ C
    return np.linalg.eigvals(A)


def _poles(K, M, C, model) -> np.ndarray:
    """Eigenvalues (n_d, 14) of the full car (8 for the half car) [1/s].

    The full car's corners are per axle, so it is symmetric left-right: in the sums and differences of each
    axle's wheels ``K, M, C`` split into a symmetric block (heave, pitch, wheels in phase) and an antisymmetric
    one (roll, wheels in anti-phase), whose 8×8 and 6×6 state matrices cost a quarter of the 14×14 one; the
    split is checked and, if a block coupling is found (above 1e-12 of the matrix), the full matrix is used."""
    if model != "full":
        return _state_eigenvalues(K, M, C)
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
        return _state_eigenvalues(K, M, C)
    sym = _state_eigenvalues(Kt[:, :4, :4], Mt[:, :4, :4], Ct[:, :4, :4])
    anti = _state_eigenvalues(Kt[:, 4:, 4:], Mt[:, 4:, 4:], Ct[:, 4:, 4:])
    return np.concatenate([sym, anti], axis=1)


def _check_damping(r, base, cols, n, model, zeta_min, nf, offset, K, M, C, band_hz, what) -> dict:
    """Refuse a design with an undamped mode (:class:`ParameterError`); return ``{row: (f_n, ζ)}`` of the
    designs with a mode the grid does not resolve (their exact poles, for :func:`refined_grid`, theory §8.3).

    A per-corner estimate of the damping ratios screens the designs (it costs nothing); the designs it puts
    below ``SCREEN · zeta_min`` get their exact poles, the eigenvalues of the state matrix ``[[0, I], [−M⁻¹K,
    −M⁻¹C]]``, checked with :func:`~regensus.analysis.spectral_grid.unresolved`.
    """
    c = r["c_s"] + r["c_e"]
    zw = (c + r["c_t"]) / (2.0 * np.sqrt((r["k_s"] + r["k_t"]) * (r["m_u"] + r["b"])))
    m_s = cols["m_s"] if "m_s" in cols else np.full(n, float(base.m_s))
    l_f = cols["l_f"] if "l_f" in cols else np.full(n, float(base.l_f))
    l_r = cols["l_r"] if "l_r" in cols else np.full(n, float(base.l_r))
    share = np.stack([l_r if c_[0] == "f" else l_f for c_ in (FULL_CORNERS if model == "full" else HALF_CORNERS)], 1)
    m_c = (1.0 if model == "full" else 2.0) * m_s[:, None] * share / (2.0 * (l_f + l_r))[:, None]
    k_series = r["k_s"] * r["k_t"] / (r["k_s"] + r["k_t"])
    zb = c / (2.0 * np.sqrt(k_series * m_c))
    with np.errstate(all="ignore"):
        zeta = np.minimum(zw, zb).min(axis=1)
    sus = np.flatnonzero(~(zeta >= SCREEN * zeta_min))
    if not sus.size:
        return {}
    ev = _poles(K[sus], M[sus], C[sus], model)
    ev = np.where(ev.imag >= 0, ev, np.nan)  # one of each conjugate pair
    with np.errstate(all="ignore"):
        fn = np.abs(ev) / (2.0 * np.pi)
        zt = np.where(np.isnan(ev), np.inf, -ev.real / np.abs(ev))
    low = np.flatnonzero(np.min(zt, axis=1) < MIN_DAMPING_RATIO)
    if low.size:
        i = int(sus[low[0]])
        vehicle = Vehicle(base.with_overrides({k: float(v[i]) for k, v in cols.items()}), model)
        modes = modes_unchecked(vehicle)
        fix = "give every corner suspension damping (c_s/c_e of both axles > 0)"
        require_damped(
            modes.natural_frequencies_hz, modes.damping_ratios, modes.mode_names, f"{what}: design {offset + i}", fix
        )
        raise ParameterError(f"{what}: design {offset + i} has an undamped mode; {fix}")
    fn = np.where(np.isfinite(zt), fn, 1.0)
    bad = np.flatnonzero(np.any(unresolved(band_hz, nf, fn, zt), axis=1))
    return {int(sus[k]): (fn[k], zt[k]) for k in bad}


def _fill(res, out, r, corners, nb, sl, model) -> None:
    res["body_acceleration_rms"][sl] = np.sqrt(np.maximum(out[:, 0], 0.0))
    res["pitch_acceleration_rms"][sl] = np.sqrt(np.maximum(out[:, 1], 0.0))
    if model == "full":
        res["roll_acceleration_rms"][sl] = np.sqrt(np.maximum(out[:, 2], 0.0))
    res["body_acceleration_wk_rms"][sl] = np.sqrt(np.maximum(out[:, nb], 0.0))
    for i, c in enumerate(corners):
        o = nb + 1 + PER_CORNER * i
        ss, sv, dd, dv, tl = (out[:, o + j] for j in range(PER_CORNER))
        pd, pm, pt = r["c_s"][:, i] * sv, r["c_e"][:, i] * sv, r["c_t"][:, i] * dv
        res[corner_metric("power_damper", c)][sl] = pd
        res[corner_metric("power_motor", c)][sl] = pm
        res[corner_metric("power_load", c)][sl] = pm * r["load_fraction"][:, i]
        res[corner_metric("power_tire", c)][sl] = pt
        res[corner_metric("power_absorbed", c)][sl] = pd + pm + pt
        res[corner_metric("suspension_stroke_rms", c)][sl] = np.sqrt(np.maximum(ss, 0.0))
        res[corner_metric("tire_deflection_rms", c)][sl] = np.sqrt(np.maximum(dd, 0.0))
        res[corner_metric("tire_load_rms", c)][sl] = np.sqrt(np.maximum(tl, 0.0))


def _finish(res, corners, what) -> None:
    for k in ("power_damper", "power_motor", "power_tire", "power_load", "power_absorbed"):
        res[f"{k}_w"] = np.sum([res[corner_metric(k, c)] for c in corners], axis=0)
    for k in ("suspension_stroke_rms", "tire_deflection_rms", "tire_load_rms"):
        res[k] = np.max([res[corner_metric(k, c)] for c in corners], axis=0)
    tot = res["power_absorbed_w"]
    res["efficiency"] = np.divide(res["power_motor_w"], tot, out=np.zeros_like(tot), where=tot > 0)
    bad = [k for k, v in res.items() if not np.all(np.isfinite(v))]
    if bad:
        raise ResultCheckError(f"{what}: {bad[0]} is not finite")
    neg = [k for k, v in res.items() if k.startswith("power_") and np.any(v < 0)]
    if neg:
        raise ResultCheckError(f"{what}: {neg[0]} is negative")


__all__ = [
    "DEFAULT_N_POINTS",
    "corner_metric",
    "required_damping_ratio",
    "vehicle_metrics",
    "vehicle_spectral_statistics",
]
