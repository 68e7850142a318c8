"""Analyses of the half and full car: named modes, MIMO frequency responses, two-track random-road
statistics with the cross-spectra (theory §9.1, §9.2).

Every analysis works on the state space of :class:`~regensus.mechanics.vehicle.Vehicle`
(inputs: the road displacement and velocity under each corner). Random-road
statistics integrate the output PSD ``S_y(f) = H(f) S_u(f) H(f)ᴴ`` over the ISO band,
where ``S_u`` is the corners' cross-spectral matrix of one ISO 8608 road: the track
coherence between left and right, the wheelbase delay between front and rear. There
is no sampling noise: the cross-spectra are exact.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from regensus.analysis.modal import undamped_modes
from regensus.analysis.spectral_grid import MIN_DAMPING_RATIO, refined_grid, require_damped, unresolved
from regensus.checks import require_finite, require_fraction, require_memory
from regensus.errors import ParameterError, ResultCheckError, SettingsError
from regensus.mechanics.vehicle import CORNER_OUTPUTS, Vehicle
from regensus.roads import ISO_BAND, ISO_CLASSES, iso8608_psd_temporal
from regensus.roads.checks import check_array, check_number
from regensus.roads.two_track import check_tracks

#: Bytes per frequency held by :func:`vehicle_frequency_response` (complex systems and solutions) [B]
BYTES_PER_FREQUENCY = 16 * 14 * (14 + 8) * 4
#: Bytes per frequency the spectral engine holds for one design (nodes, weights, PSD, road columns, phases) [B]
ENGINE_BYTES_PER_FREQUENCY = 8 * 64


def _check_vehicle(vehicle) -> None:
    if not isinstance(vehicle, Vehicle):
        raise ParameterError(
            f"vehicle must be a Vehicle, got {type(vehicle).__name__}; build one with Vehicle.from_preset(name)"
        )


# --------------------------------------------------------------------------------------------- modes
@dataclass(frozen=True)
class VehicleModes:
    """Modes of a half or full car, ascending in undamped natural frequency.

    ``mode_names[i]`` names mode ``i`` by where its kinetic energy is: ``heave``,
    ``pitch``, ``roll`` (the body), ``wheel_hop_front``/``wheel_hop_rear`` (an axle's wheels in phase; the
    half car's wheel, which is its axle),
    ``axle_tramp_<axle>`` (in anti-phase), or ``wheel_hop_<corner>`` (one wheel).
    ``mode_shapes[i]`` holds mode ``i``'s coordinates in ``dofs`` order, max ``|·|`` = 1.
    """

    natural_frequencies_hz: np.ndarray  #: (n_modes,) undamped, ascending [Hz]
    mode_names: tuple[str, ...]
    damped_frequencies_hz: np.ndarray  #: (n_modes,) |Im λ| / 2π of the eigenvalue paired with each mode [Hz]
    damping_ratios: np.ndarray  #: (n_modes,) −Re λ / |λ| [-]
    mode_shapes: np.ndarray  #: (n_modes, n_dofs) [-]
    energy_fractions: np.ndarray  #: (n_modes, n_dofs) share of each coordinate in the mode's kinetic energy [-]
    dofs: tuple[str, ...]
    label: str = ""

    def to_dict(self) -> dict:
        return {
            "natural_frequencies_hz": self.natural_frequencies_hz.tolist(),
            "mode_names": list(self.mode_names),
            "damped_frequencies_hz": self.damped_frequencies_hz.tolist(),
            "damping_ratios": self.damping_ratios.tolist(),
        }

    def to_dataframe(self):
        """One row per mode: ``mode``, ``natural_frequency_hz``, ``damped_frequency_hz``, ``damping_ratio``,
        then ``shape_<dof>`` [-]."""
        import pandas as pd

        d = {
            "mode": list(self.mode_names),
            "natural_frequency_hz": self.natural_frequencies_hz,
            "damped_frequency_hz": self.damped_frequencies_hz,
            "damping_ratio": self.damping_ratios,
        }
        for j, name in enumerate(self.dofs):
            d[f"shape_{name}"] = self.mode_shapes[:, j]
        return pd.DataFrame(d)


def _mode_name(fractions: np.ndarray, shape: np.ndarray, vehicle: Vehicle) -> str:
    """The name of one mode from its kinetic-energy fractions per coordinate (see :class:`VehicleModes`)."""
    body = {"z": "heave", "theta": "pitch", "phi": "roll"}
    nb = len(vehicle.body_dofs)
    if fractions[:nb].sum() >= fractions[nb:].sum():
        return body[vehicle.body_dofs[int(np.argmax(fractions[:nb]))]]
    wheel = fractions[nb:] / fractions[nb:].sum()
    corners = vehicle.corners
    top = int(np.argmax(wheel))
    if vehicle.model == "half":  # the half car's wheel is its axle: named as the full car's in-phase wheel hop
        return f"wheel_hop_{'front' if corners[top] == 'f' else 'rear'}"
    if wheel[top] > 0.9:
        return f"wheel_hop_{corners[top]}"
    axle = corners[top][0]
    i, j = corners.index(axle + "l"), corners.index(axle + "r")
    in_phase = shape[nb + i] * shape[nb + j] > 0
    return f"{'wheel_hop' if in_phase else 'axle_tramp'}_{'front' if axle == 'f' else 'rear'}"


def vehicle_modes(vehicle: Vehicle) -> VehicleModes:
    """Undamped and damped modes of a half or full car, named.

    Returns
    -------
    VehicleModes
        Undamped natural frequencies [Hz] from ``K φ = ω² M φ`` (``scipy.linalg.eigh``), the mode names, the
        damped frequencies [Hz] and damping ratios [-] of the eigenvalues of ``A`` paired with each mode by the
        largest modal assurance criterion of the eigenvector's displacement part, and the shapes.

    Raises
    ------
    ParameterError
        For a ``vehicle`` that is not a :class:`Vehicle`.
    ResultCheckError
        When a value is not finite, ``M`` or ``K`` is not positive definite, or a damping ratio lies outside [0, 1].

    Notes
    -----
    A mode's kinetic-energy fraction in coordinate ``j`` is ``|φ_j (M φ)_j| / Σ_k |φ_k (M φ)_k|``. The body
    modes are named by the body coordinate with the largest share (``heave`` for ``z``, ``pitch``, ``roll``),
    the wheel modes by the wheel that holds more than 90 % of the wheels' share, else by the axle and the
    phase of its wheels.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §9.1.
    """
    out = modes_unchecked(vehicle)
    for z in out.damping_ratios:
        require_fraction("damping ratio", float(z), f"modal analysis of {vehicle.label or 'the vehicle'}")
    return out


def modes_unchecked(vehicle: Vehicle) -> VehicleModes:
    """:func:`vehicle_modes` without the check of the damping ratios' range: an undamped mode's ratio may be
    −1e-16, which the random-road statistics refuse naming the mode (theory §8.3)."""
    _check_vehicle(vehicle)
    what = f"modal analysis of {vehicle.label or 'the vehicle'}"
    M, K = vehicle.mass_matrix(), vehicle.stiffness_matrix()
    require_finite({"mass matrix": M, "stiffness matrix": K}, what)
    lam, vec = undamped_modes(K, M, what)
    if not np.all(lam > 0):
        raise ResultCheckError(f"{what}: a mode has no stiffness (ω² = {float(np.min(lam)):.3g}); check the springs")
    fn = np.sqrt(lam) / (2 * np.pi)
    shapes = (vec / np.max(np.abs(vec), axis=0)).T
    energy = np.abs(shapes * (shapes @ M))  # φ_j (M φ)_j per mode (M symmetric)
    fractions = energy / energy.sum(axis=1, keepdims=True)
    names = [_mode_name(fractions[i], shapes[i], vehicle) for i in range(len(fn))]
    seen: dict[str, int] = {}
    for i, nm in enumerate(names):  # a repeated name (a symmetric design's near-twin modes) gets a count
        seen[nm] = seen.get(nm, 0) + 1
        if seen[nm] > 1:
            names[i] = f"{nm}_{seen[nm]}"
    A = vehicle.state_space()[0]
    ev, evec = np.linalg.eig(A)
    n = len(vehicle.dofs)
    fd, zeta = np.empty(len(fn)), np.empty(len(fn))
    osc = ev.imag >= 0  # one of each conjugate pair, and the real ones
    ev, evec = ev[osc], evec[:n, osc]
    taken = np.zeros(ev.size, bool)
    for i in range(len(fn)):
        phi = vec[:, i]
        mac = np.abs(phi @ evec) ** 2 / ((phi @ phi) * np.sum(np.abs(evec) ** 2, axis=0))
        mac[taken] = -1.0
        k = int(np.argmax(mac))
        taken[k] = True
        fd[i] = abs(ev[k].imag) / (2 * np.pi)
        zeta[i] = -ev[k].real / abs(ev[k])
    out = VehicleModes(fn, tuple(names), fd, zeta, shapes, fractions, vehicle.dofs, vehicle.label)
    require_finite(
        {"natural frequencies": fn, "damped frequencies": fd, "damping ratios": zeta, "mode shapes": shapes}, what
    )
    return out


# --------------------------------------------------------------------------------------------- frequency response
@dataclass(frozen=True)
class VehicleFrequencyResponse:
    """Complex response of every output to the road displacement under every corner.

    ``values`` has shape ``(n_frequencies, n_outputs, n_corners)``: ``values[k, i, j]`` is output ``i`` per
    metre of road under corner ``j`` (the others flat) at ``frequency_hz[k]``, in the output's unit per metre.
    """

    frequency_hz: np.ndarray  #: (n_frequencies,) [Hz]
    outputs: tuple[str, ...]
    corners: tuple[str, ...]
    values: np.ndarray  #: complex (n_frequencies, n_outputs, n_corners) [output unit per m of x_g]
    label: str = ""

    def __getitem__(self, key) -> np.ndarray:
        """``fr[output, corner]``: shape ``(n_frequencies,)``; ``fr[output]``: ``(n_frequencies, n_corners)``."""
        out, corner = (key, None) if isinstance(key, str) else key
        if out not in self.outputs:
            raise KeyError(f"unknown output '{out}'; outputs: {', '.join(self.outputs)}")
        col = self.values[:, self.outputs.index(out)]
        if corner is None:
            return col
        if corner not in self.corners:
            raise KeyError(f"unknown corner '{corner}'; corners: {', '.join(self.corners)}")
        return col[:, self.corners.index(corner)]

    def to_dataframe(self):
        """Long table: ``frequency_hz``, ``output``, ``corner`` (the road input), ``magnitude``, ``phase_deg``."""
        import pandas as pd

        nf, ny, nc = self.values.shape
        return pd.DataFrame(
            {
                "frequency_hz": np.repeat(self.frequency_hz, ny * nc),
                "output": np.tile(np.repeat(self.outputs, nc), nf),
                "corner": np.tile(self.corners, nf * ny),
                "magnitude": np.abs(self.values).ravel(),
                "phase_deg": np.degrees(np.angle(self.values)).ravel(),
            }
        )


def vehicle_frequency_response(vehicle: Vehicle, frequency_hz) -> VehicleFrequencyResponse:
    """Frequency responses of every output to the road under every corner.

    Parameters
    ----------
    vehicle : Vehicle
        The half or full car.
    frequency_hz : array_like
        Frequencies [Hz], > 0, 1-D.

    Returns
    -------
    VehicleFrequencyResponse

    Notes
    -----
    ``H(jω) = (C (jωI − A)⁻¹ B + D) [I; jω I]``: the inputs are the road displacement and velocity of each
    corner, so the road velocity's path through the tire damping is exact.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §9.1.
    """
    _check_vehicle(vehicle)
    f = check_array("frequency", frequency_hz, lo=0.0, strict=True, unit="Hz")
    if f.ndim != 1 or f.size == 0:
        raise SettingsError("frequency_hz must be a 1-D array of at least one frequency [Hz]")
    require_memory(f.size * BYTES_PER_FREQUENCY, "the frequency response", "use fewer frequencies")
    H = _transfer(vehicle, f)
    require_finite({"frequency response": H}, f"frequency response of {vehicle.label or 'the vehicle'}")
    return VehicleFrequencyResponse(f, tuple(vehicle.outputs), vehicle.corners, H, vehicle.label)


def _transfer(vehicle: Vehicle, f: np.ndarray, chunk: int = 4096) -> np.ndarray:
    """``H`` (n_f, n_y, n_c) per metre of each corner's road displacement."""
    A, B, C, D = vehicle.state_space()
    m = len(vehicle.corners)
    n2 = A.shape[0]
    out = np.empty((f.size, C.shape[0], m), complex)
    eye = np.eye(n2)
    for s in range(0, f.size, chunk):
        w = 2j * np.pi * f[s : s + chunk]
        Bw = B[:, :m][None] + w[:, None, None] * B[:, m:][None]  # [I; jωI]: displacement and velocity
        Dw = D[:, :m][None] + w[:, None, None] * D[:, m:][None]
        X = np.linalg.solve(w[:, None, None] * eye[None] - A[None], Bw)
        out[s : s + chunk] = C[None] @ X + Dw
    return out


# --------------------------------------------------------------------------------------------- random road
def corner_cross_spectra(vehicle: Vehicle, frequency_hz, road_class: str, speed_m_s: float, tracks: str):
    """Cross-spectral matrix of the corners' road displacements [m²/Hz], shape ``(n_f, n_c, n_c)``.

    ``S_ij(f) = G_d(f) γ_ij(n) e^{−jω(τ_i − τ_j)}`` with ``n = f/u``, ``γ`` 1 on a track and the track
    coherence (:func:`~regensus.roads.two_track.track_coherence`) across the tracks, and ``τ`` 0 for the
    front corners, ``(l_f + l_r)/u`` for the rear ones (theory §9.2). The half car's corners are the axles on
    the mean of their two tracks (:func:`~regensus.mechanics.vehicle_time.corners_from_tracks`), so their
    coherence is ``(1 + γ)/2`` (1 on identical tracks, ½ on independent ones). Formed from the spectral engine's
    own factor (:func:`~regensus.analysis.spectral_engine.road_columns`, ``S = D (Σ_k sgn_k R_k R_kᵀ) D*``).
    """
    _check_vehicle(vehicle)
    tracks = check_tracks(tracks)
    u = check_number("speed", speed_m_s, lo=0.0, strict=True, unit="m/s")
    from regensus.analysis import spectral_engine as engine

    f = np.atleast_1d(np.asarray(frequency_hz, float))
    G = iso8608_psd_temporal(f, road_class, u)
    p = vehicle.params
    cols = engine.road_columns(f, G, u, tracks, vehicle.model, p.w_f, p.w_r)  # the engine's own factor of S_u
    if vehicle.model == "full":  # back from the axles' sum (f+, r+) and difference (f−, r−) to fl, fr, rl, rr
        (Rs, ss), (Ra, sa) = cols
        R = np.concatenate(
            [np.pad(Rs, ((0, 0), (0, 0), (0, 0), (0, 2))), np.pad(Ra, ((0, 0), (0, 0), (0, 0), (2, 0)))], 2
        )
        R, sgn = R @ engine.CORNER_SUM_DIFFERENCE, np.concatenate([ss, sa], axis=2)
    else:
        R, sgn = cols
    S0 = np.einsum("fkc,fk,fkd->fcd", R[0], sgn[0], R[0])
    tau = np.array([0.0 if c[0] == "f" else p.wheelbase / u for c in vehicle.corners])
    D = np.exp(-2j * np.pi * f[:, None] * tau[None, :])
    m = tau.size
    S = np.empty((f.size, m, m), complex)
    for i in range(m):
        for j in range(i, m):
            S[:, i, j] = D[:, i] * S0[:, i, j] * np.conj(D[:, j])
            S[:, j, i] = np.conj(S[:, i, j])
    return S


@dataclass(frozen=True)
class VehicleRandomRoadStatistics:
    """Stationary statistics of a half or full car on a two-track ISO 8608 road at constant speed.

    ``rms`` maps every output (:attr:`Vehicle.outputs`) to its RMS value in its unit; ``corners`` maps each
    corner to its ``power_damper_w``, ``power_motor_w`` (the EM damping ``c_e``), ``power_tire_w``,
    ``power_absorbed_w`` [W], ``suspension_stroke_rms`` [m], ``tire_deflection_rms`` [m] and
    ``tire_load_rms`` [N].
    """

    road_class: str
    speed_m_s: float
    tracks: str
    band_hz: tuple[float, float]
    rms: dict[str, float]
    corners: dict[str, dict[str, float]]
    body_acceleration_wk_rms: float  #: ISO 2631-1 Wk-weighted RMS vertical acceleration at the seat [m/s²]
    seat_position_m: tuple[float, float]  #: (x ahead of the centre of gravity, y to the left) [m]
    label: str = ""

    @property
    def power_absorbed_w(self) -> float:
        """Mean power absorbed by all the dampers and tires [W]."""
        return float(sum(c["power_absorbed_w"] for c in self.corners.values()))

    @property
    def power_motor_w(self) -> float:
        """Mean power into the EM damping of all corners [W]."""
        return float(sum(c["power_motor_w"] for c in self.corners.values()))

    def total(self, key: str) -> float:
        """A per-corner mean power summed over the corners [W]."""
        return float(sum(c[key] for c in self.corners.values()))

    def worst(self, key: str) -> float:
        """A per-corner RMS value, the largest over the corners."""
        return float(max(c[key] for c in self.corners.values()))

    def to_dict(self) -> dict:
        """The quarter car's keys — the body's heave acceleration at the centre of gravity, the largest corner's
        RMS stroke, tire deflection and tire load, the powers summed over the corners — then the pitch and roll
        accelerations, the comfort at the seat and the ``corners``."""
        d = {
            "road_class": self.road_class,
            "speed_m_s": self.speed_m_s,
            "tracks": self.tracks,
            "band_hz": list(self.band_hz),
            "body_acceleration_rms": self.rms["heave_acceleration"],
            "tire_deflection_rms": self.worst("tire_deflection_rms"),
            "suspension_stroke_rms": self.worst("suspension_stroke_rms"),
            "tire_load_rms": self.worst("tire_load_rms"),
            "power_damper_w": self.total("power_damper_w"),
            "power_motor_w": self.power_motor_w,
            "power_tire_w": self.total("power_tire_w"),
            "power_load_w": self.total("power_load_w"),
            "power_absorbed_w": self.power_absorbed_w,
            "pitch_acceleration_rms": self.rms["pitch_acceleration"],
            "body_acceleration_wk_rms": self.body_acceleration_wk_rms,
            "seat_position_m": list(self.seat_position_m),
            "corners": self.corners,
        }
        if "roll_acceleration" in self.rms:
            d["roll_acceleration_rms"] = self.rms["roll_acceleration"]
        return d


def check_half_car_seat(model: str, y_seat: float) -> None:
    """:class:`SettingsError` for a seat off the centre line (``y`` != 0) of the half car, which has no roll."""
    if model == "half" and y_seat != 0.0:
        raise SettingsError(
            f"seat y = {y_seat:g} m: the half car (pitch plane) has no roll, so a seat left or right of the centre "
            "line changes nothing; give y = 0 or use the full car"
        )


def _seat_coordinate(axis: str, value, bound: float, where: str) -> float:
    """A seat coordinate [m] within ``±bound`` (on the body), else :class:`SettingsError` saying so."""
    v = check_number(f"seat {axis}", value, unit="m")  # a number, finite
    if abs(v) > bound:
        raise SettingsError(
            f"seat {axis} = {v:g} m is off the body: give {axis} within ±{bound:.4g} m {where}; the seat "
            "position is in metres from the centre of gravity"
        )
    return v


@functools.lru_cache(maxsize=4)
def _output_names(model: str) -> list[str]:
    """:attr:`Vehicle.outputs` of a model, in order (they depend on the model only)."""
    return list(Vehicle.from_preset("generic_sedan", model).outputs)  # type: ignore[arg-type]


@functools.lru_cache(maxsize=64)
def _engine_system(params, model: str):
    """The one-design arrays of the spectral engine for a vehicle's (immutable) parameters and model, built once:
    the per-corner rates, the :class:`~regensus.analysis.spectral_engine.CornerSystem` and the eigenvalues of
    the state matrix (one of each conjugate pair) [1/s]."""
    from regensus.analysis.spectral_engine import state_poles, system_arrays

    K, M, C, r, system = system_arrays(params, {}, 1, model, engine=True, tire_law=True)  # c_t(f) on an axle
    ev = state_poles(K, M, C, model)[0]
    for a in (*r.values(), system.K, system.M, system.C, system.kt, system.ct, system.cb, system.g, system.behind_m):
        a.setflags(write=False)
    return r, system, ev[ev.imag >= 0]


def vehicle_random_road_statistics(
    vehicle: Vehicle,
    road_class: str,
    speed_m_s: float,
    tracks: str = "isotropic",
    band=ISO_BAND,
    n_points: int = 4001,
    seat_position_m=(0.0, 0.0),
) -> VehicleRandomRoadStatistics:
    """RMS responses and mean powers per corner of a half or full car on a two-track ISO 8608 road.

    Parameters
    ----------
    vehicle : Vehicle
    road_class : str
        ISO 8608 class ``"A"`` … ``"H"``.
    speed_m_s : float
        Speed [m/s], > 0.
    tracks : {"isotropic", "identical", "independent"}, default "isotropic"
        Coherence of the left and right tracks (theory §9.2); the half car runs on the mean of each axle's two.
    band : tuple of float, default ISO_BAND
        Spatial band ``(n_min, n_max)`` [cycles/m].
    n_points : int, default 4001
        Log-spaced grid size for Simpson's rule in ``ln f``, in [101, 1e6].
    seat_position_m : (float, float), default (0, 0)
        Where the comfort is taken: ``x`` ahead of the centre of gravity and ``y`` to its left [m]; the seat's
        vertical acceleration ``z̈ + x θ̈ + y φ̈`` is ISO 2631-1 Wk-weighted (the half car has no roll: ``y``
        must be 0).

    Returns
    -------
    VehicleRandomRoadStatistics

    Notes
    -----
    ``σ_y² = ∫ (H S_u Hᴴ)_yy df`` with the corners' cross-spectral matrix ``S_u``
    (:func:`corner_cross_spectra`); a corner's mean power into damping ``c`` is ``c σ²_ṡ``. The comfort is
    ``a_w² = ∫ |W_k(f)|² (h S_u hᴴ) df`` with ``h = H_z + x H_θ + y H_φ`` the seat's row (theory §9.4).

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §9.2.
    """
    _check_vehicle(vehicle)
    tracks = check_tracks(tracks)
    u = check_number("speed", speed_m_s, lo=0.0, strict=True, unit="m/s")
    try:
        x_seat, y_seat = seat_position_m
    except (TypeError, ValueError):
        raise SettingsError(f"seat_position_m must be (x, y) [m], got {seat_position_m!r}") from None
    p = vehicle.params
    x_seat = _seat_coordinate("x", x_seat, 2 * p.wheelbase, "ahead of the centre of gravity (twice the wheelbase)")
    y_seat = _seat_coordinate("y", y_seat, max(p.w_f, p.w_r), "left of the centre of gravity (the wider track)")
    check_half_car_seat(vehicle.model, y_seat)
    if isinstance(n_points, bool) or not isinstance(n_points, int | np.integer) or not 101 <= n_points <= 1_000_001:
        raise SettingsError(f"n_points must be an integer in [101, 1000001], got {n_points!r}")
    if isinstance(band, (str, bytes)) or np.size(band) != 2:
        raise SettingsError(f"band must be two numbers (n_min, n_max) in cycles/m, got {band!r}")
    lo, hi = (check_number("band", b, lo=0.0, strict=True, unit="cycles/m") for b in band)
    if not lo < hi:
        raise SettingsError(f"band must be (n_min, n_max) with n_min < n_max, got {band!r}")
    if isinstance(road_class, str):
        road_class = road_class.upper()
    if road_class not in ISO_CLASSES:
        raise SettingsError(f"road_class must be an ISO 8608 class A–H, got {road_class!r}")
    what = f"random-road statistics of {vehicle.label or 'the vehicle'} (class {road_class} at {u:g} m/s)"
    band_hz = (lo * u, hi * u)
    if not (band_hz[0] > 0 and math.isfinite(band_hz[1])):
        raise SettingsError(
            f"the band's temporal frequencies n u = {band_hz[0]:.3g}-{band_hz[1]:.3g} Hz are not usable"
        )
    from regensus.analysis import spectral_engine as engine
    from regensus.analysis.vehicle_spectral_kernel import PER_CORNER, SLOTS, TIRE_POWER

    r, system, ev = _engine_system(p, vehicle.model)
    seat = np.array([1.0, x_seat, y_seat][: len(vehicle.body_dofs)])
    # the grid must resolve every mode: Simpson panels bisected around the lightly damped ones (theory §8.3)
    with np.errstate(all="ignore"):
        fn, zeta = np.abs(ev) / (2 * np.pi), -ev.real / np.abs(ev)
    if not (np.all(np.isfinite(zeta)) and np.all(zeta >= MIN_DAMPING_RATIO)):  # name the mode (its shapes)
        modes = modes_unchecked(vehicle)
        require_damped(
            modes.natural_frequencies_hz,
            modes.damping_ratios,
            modes.mode_names,
            what,
            "give every corner suspension damping (c_s_f/c_e_f and c_s_r/c_e_r > 0)",
        )
        fn, zeta = modes.natural_frequencies_hz, modes.damping_ratios
    if np.any(unresolved(band_hz, int(n_points), fn, zeta)):
        f, wts = refined_grid(band_hz, int(n_points), fn, zeta)
    else:  # refined_grid's own answer then: the uniform log grid (shared, read-only)
        f, wts = engine.uniform_grid(band_hz[0], band_hz[1], int(n_points) | 1)
    if f.size * ENGINE_BYTES_PER_FREQUENCY > 2**26:  # below 64 MiB nothing to check
        require_memory(f.size * ENGINE_BYTES_PER_FREQUENCY, "the random-road statistics", "use fewer points")
    G_d, wk2 = engine.road_psd(f, road_class, u)
    out = engine.moments(system, f, wts, G_d, wk2, u, tracks, road_class, seat)[0]
    nb = len(vehicle.body_dofs)
    names = _output_names(vehicle.model)
    var = np.empty(len(names))
    var[:nb] = out[:nb]
    for i, c in enumerate(vehicle.corners):
        o = nb + 1 + PER_CORNER * i
        for name, slot in SLOTS.items():
            var[names.index(f"{name}_{c}")] = out[o + slot]
    require_finite({"variances": var, "seat acceleration": out[nb]}, what)
    if np.any(var < -1e-12 * np.max(np.abs(var))):
        raise ResultCheckError(f"{what}: a negative variance")
    rms = {k: float(math.sqrt(max(v, 0.0))) for k, v in zip(names, var)}
    wk = float(math.sqrt(max(float(out[nb]), 0.0)))
    corners = {}
    for i, c in enumerate(vehicle.corners):
        v_s = var[names.index(f"stroke_velocity_{c}")]
        p_tire = float(out[nb + 1 + PER_CORNER * i + TIRE_POWER])
        pd, pm = float(r["c_s"][0, i] * v_s), float(r["c_e"][0, i] * v_s)
        corners[c] = {
            "power_damper_w": pd,
            "power_motor_w": pm,
            "power_load_w": float(r["c_e"][0, i] * v_s * r["load_fraction"][0, i]),
            "suspension_stroke_rms": rms[f"suspension_stroke_{c}"],
            "tire_deflection_rms": rms[f"tire_deflection_{c}"],
            "tire_load_rms": rms[f"tire_load_{c}"],
            "power_tire_w": p_tire,
            "power_absorbed_w": pd + pm + p_tire,
        }
    p_tire = sum(corners[c]["power_tire_w"] for c in vehicle.corners)
    if p_tire > 0.0:
        from regensus.checks import check_band_limited_tire_power

        # dP_t/dn_max = u dP_t/df: the integrand c_t ω² S_dd at the band's top, summed over the corners (theory §2)
        top = f[-1:]
        G_top, wk2_top = engine.road_psd(top, road_class, u)
        o = engine.moments(system, top, np.ones(1), G_top, wk2_top, u, tracks, seat=seat)[0]
        rate = sum(float(o[nb + 1 + PER_CORNER * i + TIRE_POWER]) for i in range(len(vehicle.corners)))
        check_band_limited_tire_power(
            p_tire, u * rate, band_hz[1] / u, band_hz[1], f"ISO 8608 class {road_class} at {u:g} m/s"
        )
    return VehicleRandomRoadStatistics(
        road_class, u, tracks, band_hz, rms, corners, wk, (x_seat, y_seat), vehicle.label
    )


__all__ = [
    "CORNER_OUTPUTS",
    "VehicleFrequencyResponse",
    "VehicleModes",
    "VehicleRandomRoadStatistics",
    "corner_cross_spectra",
    "vehicle_frequency_response",
    "vehicle_modes",
    "vehicle_random_road_statistics",
]
