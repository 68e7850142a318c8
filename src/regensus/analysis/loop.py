"""Force–displacement loops and equivalent damping (theory §3.5).

Under a sinusoidal stroke of amplitude ``A`` at ``ω = 2πf`` the loop area
``ΔW = ∮ F dx`` gives ``c_eq = ΔW / (π ω A²)``. An inerter tilts the loop
(force in phase with displacement) but adds no area.

The area is computed as ``∮ F dx = ∫ F ẋ dt`` over whole periods, with ``ẋ``
from the spectral (FFT) derivative of the sampled stroke: for a periodic,
band-limited record this is exact to rounding, unlike a trapezoid on the
(x, F) polygon whose relative error is ``(ω Δt)²/6``.
"""

from __future__ import annotations

import numbers
from dataclasses import dataclass

import numpy as np

from regensus.checks import check_stroke, require_finite
from regensus.errors import ParameterError, ResultCheckError, SettingsError
from regensus.parameters.suspension import SuspensionParameters
from regensus.roads.checks import check_number, float_array

#: Most samples of the one period :func:`damper_loop` records (2^20: the FFT derivative is exact far below).
MAX_SAMPLES_PER_PERIOD = 2**20
#: Relative tolerance of a loop's own check, ``c_eq`` against the closed form ``c`` (theory §3.5) [-];
#: the inerter's ``b ω² x`` term adds the absolute rounding allowance ``LOOP_INERTER_TOL · b ω``.
LOOP_TOL = 1e-6
LOOP_INERTER_TOL = 1e-10


def loop_work(stroke, force, dt: float) -> float:
    """Work ``∮ F dx`` of a periodic force–displacement record.

    Parameters
    ----------
    stroke : array_like
        Stroke ``x`` [m], 1-D, at least 8 samples. The record must span a whole
        number of periods: its last sample is one step before the first repeats.
    force : array_like
        Force ``F`` [N], the same shape as ``stroke``.
    dt : float
        Sample step [s], > 0.

    Returns
    -------
    float
        Work done by the force over the record [J]. For a damper this is the loop
        area, > 0 when it dissipates.

    Raises
    ------
    SettingsError
        For a step that is not a number > 0, arrays that are not numbers, not 1-D
        and of the same length (>= 8 samples), or values that are not finite.
    ResultCheckError
        When the work overflows.

    Notes
    -----
    ``∮ F dx = ∫ F ẋ dt ≈ Δt Σ_k F_k ẋ_k``, with ``ẋ`` the spectral (FFT)
    derivative of the stroke (the Nyquist bin of an even-length record is
    zeroed). For a periodic, band-limited record this is exact to rounding.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §3.5.
    """
    x = float_array("stroke", stroke)
    F = float_array("force", force)
    dt = check_number("the sample step dt", dt, lo=0.0, strict=True, unit="s")
    if x.shape != F.shape or x.ndim != 1 or x.size < 8:
        raise SettingsError("stroke and force must be 1-D arrays of the same length (>= 8 samples)")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(F))):
        raise SettingsError("stroke and force must be finite")
    n = x.size
    omega_k = 2 * np.pi * np.fft.rfftfreq(n, dt)
    X = np.fft.rfft(x)
    if n % 2 == 0:
        X[-1] = 0.0  # Nyquist bin has no well-defined derivative
    with np.errstate(all="ignore"):  # overflow is caught by the check below
        v = np.fft.irfft(1j * omega_k * X, n)
        work = float(np.sum(F * v) * dt)
    require_finite({"loop work": work}, "force-displacement loop")
    return work


def equivalent_damping(stroke, force, dt: float, frequency_hz: float, amplitude_m: float | None = None) -> float:
    """Equivalent viscous damping of a force–displacement loop under sine stroke.

    Parameters
    ----------
    stroke : array_like
        Stroke ``x`` [m], 1-D, spanning a whole number of periods of
        ``frequency_hz`` (last sample one step before the first repeats).
    force : array_like
        Force ``F`` [N], the same shape as ``stroke``.
    dt : float
        Sample step [s], > 0.
    frequency_hz : float
        Stroke frequency ``f`` [Hz], > 0.
    amplitude_m : float, optional
        Stroke amplitude ``A`` [m], > 0. Default: half the peak-to-peak stroke.

    Returns
    -------
    float
        Equivalent damping ``c_eq`` [N·s/m].

    Raises
    ------
    SettingsError
        For a non-positive frequency or amplitude, a record that is not a whole
        number of periods, or the errors of :func:`loop_work`.

    Notes
    -----
    ``c_eq = ΔW / (π ω A²)`` with ``ω = 2π f`` and ``ΔW`` the work of one loop
    (:func:`loop_work` divided by the number of periods). A linear damper
    ``F = c ẋ`` gives ``c_eq = c``. An inerter's force is in phase with the
    displacement and adds no area.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §3.5.
    """
    frequency_hz = check_number("frequency", frequency_hz, lo=0.0, strict=True, unit="Hz")
    x = float_array("stroke", stroke)
    work = loop_work(x, force, dt)
    A = 0.5 * (x.max() - x.min()) if amplitude_m is None else check_number("amplitude", amplitude_m, unit="m")
    if not (np.isfinite(A) and A > 0):
        raise SettingsError("the stroke amplitude must be finite and > 0 to compute equivalent damping")
    periods = x.size * dt * frequency_hz
    if periods < 0.999 or abs(periods - round(periods)) > 1e-6 * periods:
        raise SettingsError(
            f"the record spans {periods:.6g} periods of {frequency_hz:g} Hz: "
            "give a whole number of periods (the last sample one step before the first repeats)"
        )
    with np.errstate(all="ignore"):  # numpy division: an underflowed A² gives inf, refused below
        c_eq = np.float64(work) / (round(periods) * np.pi * 2 * np.pi * frequency_hz * np.float64(A) ** 2)
    require_finite({"equivalent damping": c_eq}, "force-displacement loop")
    return float(c_eq)


@dataclass(frozen=True)
class ForceLoop:
    """A damper's force–displacement loop under prescribed sine stroke.

    Arrays have shape ``(n_samples,)`` over one period.

    :meth:`to_dataframe` has one row per sample. Its columns end in the SI unit
    (see :mod:`regensus.analysis`): ``time_s``, ``stroke_m``, ``force_n``.
    """

    frequency_hz: float
    amplitude_m: float
    time_s: np.ndarray  #: [s]
    stroke_m: np.ndarray  #: x = A sin ωt [m]
    force_n: np.ndarray  #: F = b ẍ + c ẋ [N]
    work_j: float  #: loop area ΔW [J]
    equivalent_damping: float  #: c_eq [N·s/m]
    label: str = ""

    def to_dataframe(self):
        """One row per sample: ``time_s``, ``stroke_m``, ``force_n``."""
        import pandas as pd

        return pd.DataFrame({"time_s": self.time_s, "stroke_m": self.stroke_m, "force_n": self.force_n})

    def plot(self, ax=None, **kw):
        from regensus.plotting import plot_force_loops

        return plot_force_loops([self], ax=ax, **kw)


def damper_loop(
    damping: float,
    inertance: float,
    frequency_hz: float,
    amplitude_m: float,
    samples_per_period: int = 512,
    label: str = "",
) -> ForceLoop:
    """Force–displacement loop of a linear damper in parallel with an inerter.

    The stroke is prescribed, as on a damper test machine: the damper alone,
    with no vehicle.

    Parameters
    ----------
    damping : float
        Viscous damping ``c`` [N·s/m], >= 0.
    inertance : float
        Inertance ``b`` [kg], >= 0.
    frequency_hz : float
        Stroke frequency ``f`` [Hz], > 0.
    amplitude_m : float
        Stroke amplitude ``A`` [m], > 0.
    samples_per_period : int, default 512
        Samples over the one period recorded.
    label : str, default ""
        Label carried by the result (legends).

    Returns
    -------
    ForceLoop
        One period of stroke [m] and force [N], the loop work ``ΔW`` [J] and
        ``c_eq`` [N·s/m].

    Raises
    ------
    SettingsError
        For a frequency or amplitude that is not a number > 0, damping or inertance
        that is not a number >= 0, or ``samples_per_period`` that is not an integer in
        [8, :data:`MAX_SAMPLES_PER_PERIOD`].
    ResultCheckError
        When the record or its work is not finite, or ``c_eq`` differs from ``c`` by
        more than ``LOOP_TOL · c + LOOP_INERTER_TOL · b ω`` (its own closed-form check).

    Warns
    -----
    PlausibilityWarning
        For an amplitude beyond a typical travel (:data:`regensus.checks.TYPICAL_TRAVEL_M`).

    Notes
    -----
    ``x = A sin ωt`` and ``F = b ẍ + c ẋ`` with ``ω = 2π f``. The loop work is
    ``ΔW = π c ω A²``, so ``c_eq = ΔW / (π ω A²) = c`` for any ``b``.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §3.5.
    """
    frequency_hz = check_number("frequency", frequency_hz, lo=0.0, strict=True, unit="Hz")
    amplitude_m = check_number("amplitude", amplitude_m, lo=0.0, strict=True, unit="m")
    damping = check_number("damping", damping, lo=0.0, unit="N·s/m")
    inertance = check_number("inertance", inertance, lo=0.0, unit="kg")
    if isinstance(samples_per_period, bool) or not isinstance(samples_per_period, numbers.Integral):
        raise SettingsError(f"samples_per_period must be an integer, got {samples_per_period!r}")
    if not 8 <= samples_per_period <= MAX_SAMPLES_PER_PERIOD:
        raise SettingsError(
            f"samples_per_period must be between 8 and {MAX_SAMPLES_PER_PERIOD}, got {samples_per_period}"
        )
    n = int(samples_per_period)
    what = f"damper loop{' ' + label if label else ''} ({frequency_hz:g} Hz, {amplitude_m:g} m)"
    w = 2 * np.pi * frequency_hz
    with np.errstate(all="ignore"):  # overflow is caught by the checks below
        dt = 1.0 / (frequency_hz * n)
        t = np.arange(n) * dt
        x = amplitude_m * np.sin(w * t)
        F = inertance * (-w * w * x) + damping * amplitude_m * w * np.cos(w * t)
    require_finite({"time": t, "stroke": x, "force": F, "sample step": dt}, what)
    if not dt > 0:
        raise ResultCheckError(f"{what}: the sample step underflows to 0 s; lower the frequency")
    work = loop_work(x, F, dt)
    with np.errstate(all="ignore"):  # numpy division: an underflowed A² gives inf, refused below
        c_eq = np.float64(work) / (np.pi * w * np.float64(amplitude_m) ** 2)
    require_finite({"equivalent damping": c_eq}, what)
    # the loop checks itself against the closed form c_eq = c (ΔW = π c ω A², theory §3.5)
    tol = LOOP_TOL * damping + LOOP_INERTER_TOL * inertance * w
    if not abs(c_eq - damping) <= tol:
        raise ResultCheckError(
            f"{what}: the loop's equivalent damping {c_eq:.6g} N·s/m differs from the damper's {damping:.6g} N·s/m "
            f"by more than {tol:.3g}: the inputs are beyond what the record resolves in floating point"
        )
    check_stroke(amplitude_m, what)
    return ForceLoop(frequency_hz, amplitude_m, t, x, F, work, float(c_eq), label)


#: Relative agreement [-] of a nonlinear loop's work on all its samples and on every other one: its own check
#: that the period is resolved (the trapezoid on a periodic record; errors O(Δt²) at a blow-off knee).
NONLINEAR_LOOP_TOL = 1e-5
#: Samples per period of a nonlinear loop by default (resolves friction smoothing down to ~1e-3 of X ω)
NONLINEAR_SAMPLES_PER_PERIOD = 2**14


@dataclass(frozen=True)
class DamperLoop(ForceLoop):
    """:class:`ForceLoop` of the nonlinear damper (theory §10.3), with the work of each element [J] per loop:
    ``work_passive_j``, ``work_motor_j``, ``work_friction_j``, ``work_stop_j`` (elastic: 0 to rounding).
    ``force_n`` is the total ``b s̈ + F_passive + c_e ṡ + F_friction + F_stop``."""

    work_passive_j: float = 0.0
    work_motor_j: float = 0.0
    work_friction_j: float = 0.0
    work_stop_j: float = 0.0
    #: with the motion rectifier (theory §10.4): the share of the period the clutch is engaged [-] (None without)
    engaged_fraction: float | None = None
    #: with a lossy ball screw (theory §10.1): the screw's loss per loop [J] (closed form, :func:`screw_loop_work`)
    work_screw_j: float = 0.0


def rectifier_phases(params, frequency_hz: float) -> tuple[float, float]:
    """Clutch phases of a motion rectifier under the sine stroke ``s = X sin ωt`` (theory §10.4).

    In each half period ``|ṡ| = X ω |cos u|`` (``u = ωt``, the half period ``u ∈ [−π/2, π/2]``) the generator
    disengages at ``u_d = atan(c_e / (b_g ω))`` (where the clutch force ``b_g d|ṡ|/dt + c_e |ṡ|`` falls to 0),
    coasts as ``w = X ω cos u_d · exp(−κ (u − u_d))``, ``κ = c_e/(b_g ω)``, and re-engages at ``u_r ∈ (π/2, π]``
    where ``|cos u_r| = cos u_d exp(−κ (u_r − u_d))`` (bisection to rounding). Independent of ``X``.

    Returns
    -------
    tuple of float
        ``(u_d, u_r)`` [rad]; the clutch is engaged for ``u ∈ [u_r − π, u_d]`` of every half period.
    """
    c_e, b_g = params.em_damping, params.generator_inertance
    w = 2 * np.pi * frequency_hz
    if b_g == 0:
        return np.pi / 2, np.pi / 2  # never disengages
    u_d = float(np.arctan2(c_e, b_g * w))
    kappa = c_e / (b_g * w)
    lo, hi = np.pi / 2, np.pi
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if -np.cos(mid) >= np.cos(u_d) * np.exp(-kappa * (mid - u_d)):
            hi = mid
        else:
            lo = mid
        if hi - lo <= 4e-16 * hi:
            break
    return u_d, hi


def parameters_loop(
    params, frequency_hz: float, amplitude_m: float, samples_per_period: int | None = None, label: str = ""
):
    """Force–displacement loop of a parameter set's damper under a prescribed sine stroke ``s = X sin ωt``.

    Parameters
    ----------
    params : SuspensionParameters
        The damper: ``c_s`` (or ``c_s_comp``/``c_s_reb``, blow-off, or the map ``damper_map``), ``c_e``, ``b``,
        friction ``F_c``, ``c_fric``, ``friction_smoothing_m_s``, stops ``stroke_max``/``k_stop``/``c_stop``.
    frequency_hz : float
        Stroke frequency [Hz], > 0.
    amplitude_m : float
        Stroke amplitude ``X`` [m], > 0 (same sense as SWS: positive in compression).
    samples_per_period : int, optional
        Samples over the period. Default: 512 for a linear damper, :data:`NONLINEAR_SAMPLES_PER_PERIOD` otherwise.
    label : str, default ""
        Label carried by the result.

    Returns
    -------
    ForceLoop or DamperLoop
        For a linear damper (:func:`regensus.mechanics.nonlinear.is_linear`) exactly :func:`damper_loop` with
        ``c = c_s + c_e``; otherwise a :class:`DamperLoop` with the work of each element.

    Raises
    ------
    ParameterError
        For ``params`` that are not :class:`~regensus.parameters.suspension.SuspensionParameters`.
    SettingsError
        As :func:`damper_loop`.
    ResultCheckError
        When the record is not finite, or its work on all samples and on every other sample differ by more than
        :data:`NONLINEAR_LOOP_TOL` of the loop's work scale (the period is not resolved: raise samples_per_period).

    Warns
    -----
    PlausibilityWarning
        For an amplitude beyond a typical travel, and a stroke velocity beyond the damper map's table.

    Notes
    -----
    With the stroke prescribed no ODE is solved: ``ṡ = X ω cos ωt``, ``s̈ = −ω² s`` are exact and
    ``W = ∮ F ds = ∫ F ṡ dt`` is the periodic trapezoid ``Δt Σ F_k ṡ_k``. Oracles: Coulomb friction gives
    ``4 F_c X`` in the sharp limit, ``4 F_c X (1 − π² v_ε² / (24 X² ω²))`` to leading order with the tanh
    smoothing; a bilinear damper ``π ω X² (c_comp + c_reb)/2``; stops and the inerter add no work.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §3.5, §10.3.
    """
    if not isinstance(params, SuspensionParameters):
        raise ParameterError(
            f"params must be SuspensionParameters, got {type(params).__name__}; e.g. QuarterCar.from_preset(name).params"
        )
    if params.damper_is_linear:  # the closed form; the nonlinear module (numba) is not loaded
        return damper_loop(
            params.c_s + params.em_damping,
            params.inertance,
            frequency_hz,
            amplitude_m,
            512 if samples_per_period is None else samples_per_period,
            label,
        )
    return _nonlinear_loop(params, frequency_hz, amplitude_m, samples_per_period, label)


def _nonlinear_loop(params, frequency_hz, amplitude_m, samples_per_period: int | None, label: str) -> DamperLoop:
    """:func:`parameters_loop` of a nonlinear damper: sampled over one period, each element's work, the work of
    the elements whose force jumps in closed form, checked for resolution (n/2 against n samples)."""
    from regensus.mechanics.nonlinear import check_map_range, damper_force

    frequency_hz = check_number("frequency", frequency_hz, lo=0.0, strict=True, unit="Hz")
    amplitude_m = check_number("amplitude", amplitude_m, lo=0.0, strict=True, unit="m")
    n = _samples_per_period(NONLINEAR_SAMPLES_PER_PERIOD if samples_per_period is None else samples_per_period)
    what = f"damper loop{' ' + label if label else ''} ({frequency_hz:g} Hz, {amplitude_m:g} m)"
    w = 2 * np.pi * frequency_hz
    with np.errstate(all="ignore"):
        dt = 1.0 / (frequency_hz * n)
        t = np.arange(n) * dt
        x = amplitude_m * np.sin(w * t)
        v = amplitude_m * w * np.cos(w * t)
        forces, F, engaged_fraction = _loop_forces(params, frequency_hz, t, x, v, damper_force(params, x, v))
        works = {k: float(np.sum(f * v) * dt) for k, f in forces.items()}
        halves = {k: float(np.sum(f[::2] * v[::2]) * 2 * dt) for k, f in forces.items()}
        work = float(np.sum(F * v) * dt)
        work = _exact_jump_works(params, frequency_hz, amplitude_m, forces, works, halves, work)
    require_finite({"time": t, "stroke": x, "force": F, "loop work": work, **works}, what)
    if not dt > 0:
        raise ResultCheckError(f"{what}: the sample step underflows to 0 s; lower the frequency")
    _check_resolved(works, halves, F, amplitude_m, n, what)
    with np.errstate(all="ignore"):
        c_eq = np.float64(work) / (np.pi * w * np.float64(amplitude_m) ** 2)
    require_finite({"equivalent damping": c_eq}, what)
    check_stroke(amplitude_m, what)
    check_map_range(params, -amplitude_m * w, amplitude_m * w, what)
    return DamperLoop(
        frequency_hz,
        amplitude_m,
        t,
        x,
        F,
        work,
        float(c_eq),
        label,
        works["passive"],
        works["motor"],
        works["friction"],
        works["stop"],
        engaged_fraction,
        works.get("screw", 0.0),
    )


def _samples_per_period(n: int) -> int:
    """``samples_per_period`` of a nonlinear loop: an even integer in [8, :data:`MAX_SAMPLES_PER_PERIOD`]."""
    if isinstance(n, bool) or not isinstance(n, numbers.Integral):
        raise SettingsError(f"samples_per_period must be an integer, got {n!r}")
    if not 8 <= n <= MAX_SAMPLES_PER_PERIOD or n % 2:
        raise SettingsError(
            f"samples_per_period must be an even integer between 8 and {MAX_SAMPLES_PER_PERIOD}, got {n}"
        )
    return int(n)


def _loop_forces(params, frequency_hz: float, t, x, v, forces: dict) -> tuple[dict, np.ndarray, float | None]:
    """The element forces of a prescribed sine stroke ``x``, ``v`` (from :func:`damper_force`, ``forces``) with
    the transmission applied, the total damper force (with the inerter's) and the rectifier's engaged fraction.

    Rectifier: the generator's force (EM and flywheel) reaches the stroke only while engaged. A lossy screw adds
    ``forces["screw"]``: the stroke supplies F_g/η_fwd while P_g = F_g ṡ > 0 and receives F_g·η_back while
    P_g < 0 (theory §3.5). Runs inside the caller's ``np.errstate``.
    """
    w = 2 * np.pi * frequency_hz
    engaged_fraction = None
    if params.transmission == "rectifier":  # the generator's force reaches the stroke only while engaged
        u_d, u_r = rectifier_phases(params, frequency_hz)
        u = np.mod(w * t + np.pi / 2, np.pi) - np.pi / 2  # phase within the half period, in [−π/2, π/2)
        on = ((u >= u_r - np.pi) & (u <= u_d)).astype(float)
        engaged_fraction = (u_d - u_r + np.pi) / np.pi
        b_g = params.generator_inertance
        forces["motor"] = forces["motor"] * on + b_g * (-w * w * x) * on  # the generator's: EM and flywheel
        F = (params.inertance - b_g) * (-w * w * x) + sum(forces.values())
    else:
        lossy = params.eta_screw_fwd != 1.0 or params.eta_screw_back != 1.0
        if lossy:  # the stroke supplies F_g/η_fwd while P_g = F_g ṡ > 0, receives F_g·η_back while P_g < 0
            f_g = params.inertance * (-w * w * x) + forces["motor"]
            p_g = f_g * v
            e = np.where(p_g > 0, 1.0 / params.eta_screw_fwd, np.where(p_g < 0, params.eta_screw_back, 1.0))
            forces["screw"] = (e - 1.0) * f_g
        F = params.inertance * (-w * w * x) + sum(forces.values())
    return forces, F, engaged_fraction


def _exact_jump_works(params, frequency_hz: float, amplitude_m: float, forces: dict, works: dict, halves: dict, work):
    """The loop work with the elements whose force jumps (the rectifier's generator at engagement, the stop
    dashpot at contact, the lossy screw at ṡ = 0) in closed form: ``works`` and ``halves`` updated in place."""
    if params.transmission == "rectifier":  # the generator's work in closed form (its force jumps at engagement)
        exact = rectifier_loop_work(params, frequency_hz, amplitude_m)
        work += exact - works["motor"]
        works["motor"] = halves["motor"] = exact
    if params.c_stop > 0.0 and params.stroke_max is not None:  # the stop dashpot's force jumps at contact
        exact = stop_loop_work(params, frequency_hz, amplitude_m)  # and the stop spring does no net work
        work += exact - works["stop"]
        works["stop"] = halves["stop"] = exact
    if "screw" in forces:  # the screw's loss in closed form (its force jumps at ṡ = 0)
        exact = screw_loop_work(params, frequency_hz, amplitude_m)
        work += exact - works["screw"]
        works["screw"] = halves["screw"] = exact
    return work


def _check_resolved(works: dict, halves: dict, F, amplitude_m: float, n: int, what: str) -> None:
    """Refuse (ResultCheckError) a loop whose element works change between n/2 and n samples per period by more
    than :data:`NONLINEAR_LOOP_TOL` of their size (the friction smoothing or blow-off knee is not resolved)."""
    scale = sum(abs(u) for u in works.values()) + float(np.max(np.abs(F)) * amplitude_m) * 1e-9
    worst = max(abs(works[k] - halves[k]) for k in works)
    if not worst <= NONLINEAR_LOOP_TOL * scale:
        raise ResultCheckError(
            f"{what}: the loop work changes by {worst / scale:.2g} of its size between {n // 2} and {n} samples per "
            f"period: raise samples_per_period (the friction smoothing or blow-off knee is not resolved)"
        )


def rectifier_loop_work(params, frequency_hz: float, amplitude_m: float) -> float:
    """Work per period [J] the sine stroke ``s = X sin ωt`` does on a motion rectifier's generator (theory §10.4).

    Over the engaged part of each half period, ``∫ (b_g s̈ + c_e ṡ) ṡ dt = ½ b_g [ṡ²] + c_e X² ω ∫ cos² u du``
    between ``u_r − π`` and ``u_d`` (:func:`rectifier_phases`), twice per period: the stroke-side form. (Its
    energy-side twin, the generator's EM dissipation ``c_e ∫ w² dt`` over engaged and coasting parts, is the
    test's oracle.)
    """
    c_e, b_g = params.em_damping, params.generator_inertance
    w = 2 * np.pi * frequency_hz
    u_d, u_r = rectifier_phases(params, frequency_hz)
    a, b = u_r - np.pi, u_d
    em = c_e * amplitude_m**2 * w * ((b - a) / 2 + (np.sin(2 * b) - np.sin(2 * a)) / 4)
    fly = 0.5 * b_g * (amplitude_m * w) ** 2 * (np.cos(b) ** 2 - np.cos(a) ** 2)
    return float(2 * (em + fly))


def stop_loop_work(params, frequency_hz: float, amplitude_m: float) -> float:
    """Work per period [J] of the travel stops under the sine stroke ``s = X sin ωt`` (theory §10.1): the stop spring
    returns what it takes, the stop dashpot ``c_stop ṡ`` dissipates ``c_stop ∫ ṡ² dt`` over the contact intervals
    ``|sin ωt| > s_max/X``: ``4 c_stop X² ω (π/4 − θ₀/2 − sin(2θ₀)/4)``, ``θ₀ = asin(s_max/X)``; 0 when ``X <= s_max``."""
    s_max = params.stroke_max
    if s_max is None or params.c_stop == 0.0 or amplitude_m <= s_max:
        return 0.0
    w = 2 * np.pi * frequency_hz
    th0 = float(np.arcsin(s_max / amplitude_m))
    return float(4.0 * params.c_stop * amplitude_m**2 * w * (np.pi / 4 - th0 / 2 - np.sin(2 * th0) / 4))


def screw_loop_work(params, frequency_hz: float, amplitude_m: float) -> float:
    """The ball screw's loss per period [J] under the sine stroke ``s = X sin ωt`` (theory §10.1).

    The generator side demands ``F_g = b s̈ + c_e ṡ = X ω R cos(ωt + φ)``, ``R = √((bω)² + c_e²)``,
    ``φ = atan2(bω, c_e)``, and takes the power ``P_g = F_g ṡ = ½ X² ω² R (cos(2ωt + φ) + cos φ)``. Over a
    period it takes ``E₊ = X² ω (bω + (π − φ) c_e)`` while ``P_g > 0`` and gives back ``E₋ = X² ω (bω − φ c_e)``
    while ``P_g < 0`` (``E₊ − E₋ = π c_e ω X²``, the EM dissipation). The screw loses
    ``(1/η_fwd − 1) E₊ + (1 − η_back) E₋``.

    Parameters
    ----------
    params : SuspensionParameters
        ``b``, ``c_e``, ``eta_screw_fwd``, ``eta_screw_back``.
    frequency_hz : float
        Stroke frequency ``f`` [Hz].
    amplitude_m : float
        Stroke amplitude ``X`` [m].

    Returns
    -------
    float
        The loss per period [J], >= 0.
    """
    b, c_e = params.inertance, params.em_damping
    w = 2 * np.pi * frequency_hz
    phi = float(np.arctan2(b * w, c_e))
    e_in = amplitude_m**2 * w * (b * w + (np.pi - phi) * c_e)
    e_out = amplitude_m**2 * w * (b * w - phi * c_e)
    return float((1.0 / params.eta_screw_fwd - 1.0) * e_in + (1.0 - params.eta_screw_back) * e_out)
