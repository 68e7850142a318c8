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
from regensus.analysis.spectral_engine import (
    corner_rates,
    moments,
    road_psd,
    state_eigenvalues,
    state_poles,
    system_arrays,
)
from regensus.analysis.spectral_grid import (
    DAMPING_PER_SPACING,
    MIN_DAMPING_RATIO,
    refined_grid,
    require_damped,
    simpson_weights,
    unresolved,
)
from regensus.analysis.vehicle import check_half_car_seat, modes_unchecked
from regensus.analysis.vehicle_spectral_kernel import (
    DEFLECTION,
    PER_CORNER,
    STROKE,
    STROKE_RATE,
    TIRE_LOAD,
    TIRE_POWER,
)
from regensus.checks import require_memory
from regensus.errors import ParameterError, ResultCheckError, SettingsError
from regensus.mechanics.vehicle import FULL_CORNERS, HALF_CORNERS, MODELS, Vehicle
from regensus.parameters.vehicle import VehicleParameters, vehicle_parameter_names
from regensus.roads import ISO_BAND, iso8608_psd_temporal
from regensus.roads.checks import check_number
from regensus.roads.two_track import check_tracks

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
    R_k R_kᵀ) D*`` (:func:`~regensus.analysis.spectral_engine.road_columns`), so each output's PSD is ``Σ_k sgn_k
    |h R_k|²``: the one spectral engine (:mod:`regensus.analysis.spectral_engine`) on the grid of
    :func:`~regensus.analysis.vehicle.vehicle_random_road_statistics`, accumulated in the compiled kernel.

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
    if isinstance(band, (str, bytes)) or np.size(band) != 2:
        raise SettingsError(f"band must be two numbers (n_min, n_max) in cycles/m, got {band!r}")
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
    G_d, wk2 = road_psd(f, road_class.upper(), u)
    corners = tuple(FULL_CORNERS if model == "full" else HALF_CORNERS)
    nb, nc = (3, 4) if model == "full" else (2, 2)
    zeta_min = required_damping_ratio(nf, (float(f[0]), float(f[-1])))
    per_design = 8 * (3 * (nb + nc) ** 2 + nc * (nb + 12) + nb + 1 + PER_CORNER * nc) + 8 * nf * 20 * nc
    require_memory(min(n, BLOCK) * per_design + 8 * nf * 40, "the vehicle spectral statistics", "use fewer points")
    metrics = vehicle_metrics(model)
    res = {k: np.empty(n) for k in metrics}
    what = f"random-road statistics of the designs (class {road_class.upper()} at {u:g} m/s)"
    band_hz = (float(f[0]), float(f[-1]))
    for s in range(0, n, BLOCK):
        sub = {k: v[s : s + BLOCK] for k, v in cols.items()}
        m = min(BLOCK, n - s)
        K, M, C, r, system = system_arrays(base, sub, m, model, engine=True, seat_position=(x_seat, y_seat))
        fine = _check_damping(r, base, sub, m, model, zeta_min, nf, s, K, M, C, band_hz, what)
        out = moments(system, f, wts, G_d, wk2, u, tracks, road_class.upper())
        # a design whose modes the shared grid does not resolve: again on its own refined grid (cost only there)
        for i, (fn_i, z_i) in fine.items():
            fq, wq = refined_grid(band_hz, nf, fn_i, z_i)
            gq, wkq = iso8608_psd_temporal(fq, road_class, u), weighting_magnitude(fq, "Wk") ** 2
            out[i] = moments(system.take(slice(i, i + 1)), fq, wq, gq, wkq, u, tracks)[0]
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


_poles, _state_eigenvalues = state_poles, state_eigenvalues  # the names the hostile-case tests know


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
    ev = state_poles(K[sus], M[sus], C[sus], model)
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
        ss, sv, dd, pt, tl = (out[:, o + j] for j in (STROKE, STROKE_RATE, DEFLECTION, TIRE_POWER, TIRE_LOAD))
        pd, pm = r["c_s"][:, i] * sv, r["c_e"][:, i] * sv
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
    "corner_rates",
    "system_arrays",
    "corner_metric",
    "required_damping_ratio",
    "vehicle_metrics",
    "vehicle_spectral_statistics",
]
