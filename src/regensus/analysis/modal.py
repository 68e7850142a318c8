"""Modal analysis of the quarter car with an inerter (theory §1.3).

Undamped natural frequencies solve ``det(K − ω² M) = 0`` with
``M = [[m_s + b, −b], [−b, m_u + b]]``, ``K = [[k1, −k1], [−k1, k1 + k2]]``;
in closed form the quadratic ``a λ² − q λ + k1 k2 = 0`` in ``λ = ω²`` with
``a = det M = m_s m_u + b (m_s + m_u)`` and
``q = (m_s + b)(k1 + k2) + (m_u + b) k1 − 2 b k1``. Vectorised over ``b``.
Damped modes (frequency, damping ratio) come from the eigenvalues of ``A``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from regensus.checks import require_finite, require_fraction
from regensus.errors import ParameterError, ResultCheckError, SettingsError
from regensus.mechanics.quarter_car import QuarterCar, natural_frequencies
from regensus.parameters.suspension import SuspensionParameters
from regensus.roads.checks import check_array, check_number

#: mode names, in ascending order of natural frequency
MODES = ("body", "wheel_hop")


@dataclass(frozen=True)
class ModalResult:
    """Modes of one quarter car, ascending in frequency (body, wheel hop).

    Arrays have the mode as their first axis. ``mode_shapes[i]`` holds mode
    ``i``'s coordinates ``[x_s, x_u]``.

    :meth:`to_dataframe` has one row per mode. Its columns end in the SI unit
    (no suffix when dimensionless; see :mod:`regensus.analysis`): ``mode``,
    ``natural_frequency_hz``, ``damped_frequency_hz``, ``damping_ratio``,
    ``shape_x_s``, ``shape_x_u``.
    """

    natural_frequencies_hz: np.ndarray  #: (n_modes,) undamped, ascending (body, wheel-hop) [Hz]
    damped_frequencies_hz: np.ndarray  #: (n_modes,) |Im λ|/2π of the eigenvalues of A, ascending [Hz]
    damping_ratios: np.ndarray  #: (n_modes,) −Re λ / |λ| for the same modes [-]
    mode_shapes: np.ndarray  #: (n_modes, 2) undamped mode shapes, columns [x_s, x_u], largest entry +1 per mode [-]
    label: str = ""

    def to_dict(self) -> dict:
        return {
            "natural_frequencies_hz": self.natural_frequencies_hz.tolist(),
            "damped_frequencies_hz": self.damped_frequencies_hz.tolist(),
            "damping_ratios": self.damping_ratios.tolist(),
        }

    def to_dataframe(self):
        """One row per mode: ``mode``, frequencies [Hz], damping ratio and shape [-]."""
        import pandas as pd

        return pd.DataFrame(
            {
                "mode": list(MODES[: self.natural_frequencies_hz.size]),
                "natural_frequency_hz": self.natural_frequencies_hz,
                "damped_frequency_hz": self.damped_frequencies_hz,
                "damping_ratio": self.damping_ratios,
                "shape_x_s": self.mode_shapes[:, 0],
                "shape_x_u": self.mode_shapes[:, 1],
            }
        )


def modal_analysis(model: QuarterCar, tire_damping_frequency=None) -> ModalResult:
    """Undamped and damped modes of the quarter car.

    Parameters
    ----------
    model : QuarterCar
        The quarter car.
    tire_damping_frequency : float, optional
        Frequency [Hz] at which the tire-damping law ``c_t(f)`` is evaluated for
        the damped modes. Default: each mode uses ``c_t`` at its own undamped
        natural frequency, one state-space model per mode. Ignored when ``c_t``
        is a constant.

    Returns
    -------
    ModalResult
        Undamped natural frequencies [Hz] from the closed form, damped frequencies
        [Hz] and damping ratios [-] from the eigenvalues of ``A``, and the
        undamped mode shapes ``(n_modes, 2)`` [-], each scaled so that its largest entry is +1.

    Raises
    ------
    ParameterError
        For a ``model`` that is not a :class:`QuarterCar`.
    SettingsError
        For a ``tire_damping_frequency`` that is not a number > 0 Hz.
    ResultCheckError
        When a frequency, damping ratio or mode shape is not finite, or a damping
        ratio lies outside [0, 1] (a passive model's eigenvalues are in the closed
        left half-plane).

    Notes
    -----
    The undamped modes solve the generalised eigenproblem ``K φ = ω² M φ`` (shapes in closed form,
    :func:`mode_shapes_2dof`) with
    ``M = [[m_s + b, −b], [−b, m_u + b]]`` and ``K = [[k_s, −k_s], [−k_s, k_s + k_t]]``.
    For an eigenvalue ``λ`` of the state matrix ``A`` of the damped model, the
    damped frequency is ``|Im λ| / 2π`` and the damping ratio is ``ζ = −Re λ / |λ|``.
    The eigenvalues are paired with the modes in ascending order of ``|λ|``.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §1.3.
    """
    _check_model(model)
    model.params.require_linear_damper("the modal analysis")
    if tire_damping_frequency is not None:
        tire_damping_frequency = check_number(
            "tire_damping_frequency", tire_damping_frequency, lo=0.0, strict=True, unit="Hz"
        )
    p = model.params
    what = f"modal analysis of {model.label or 'the quarter car'}"

    with np.errstate(all="ignore"):  # overflow is caught by the checks below
        fn = natural_frequencies(p.m_s, p.m_u, p.k_s, p.k_t, p.inertance)
        K, M = model.stiffness_matrix(), model.mass_matrix()
        require_finite({"natural frequencies": fn, "stiffness matrix": K, "mass matrix": M}, what)
        shapes = mode_shapes_2dof(K, M, (2.0 * np.pi * fn) ** 2)
        fd, zeta = [], []
        for i, f_mode in enumerate(fn):
            fr = f_mode if (p.c_t == "law" and tire_damping_frequency is None) else tire_damping_frequency
            A = model.state_space(fr)[0]
            require_finite({"state matrix": A}, what)
            ev = np.linalg.eigvals(A)
            ev = ev[np.argsort(np.abs(ev))]
            pair = ev[2 * i] if i < 2 else ev[0]
            fd.append(abs(pair.imag) / (2 * np.pi))
            zeta.append(-pair.real / abs(pair))
    result = ModalResult(fn, np.array(fd), np.array(zeta), shapes.copy(), model.label)
    require_finite(
        {
            "natural_frequencies_hz": result.natural_frequencies_hz,
            "damped_frequencies_hz": result.damped_frequencies_hz,
            "damping_ratios": result.damping_ratios,
            "mode_shapes": result.mode_shapes,
        },
        what,
    )
    for z in result.damping_ratios:  # a passive system's eigenvalues lie in the closed left half-plane
        require_fraction("damping ratio", float(z), what)
    return result


def quarter_car_poles(params) -> tuple[np.ndarray, np.ndarray]:
    """Natural frequencies [Hz] and damping ratios [-] of the body and wheel-hop modes, vectorised over designs.

    ``params`` is a :class:`SuspensionParameters` (arrays of shape ``(2,)``) or a mapping of design arrays of
    shape ``(n,)`` or ``(n, 1)`` as :func:`regensus.analysis.harmonic.design_arrays` takes (shape ``(n, 2)``).
    The modes are paired with the eigenvalues of ``A`` in ascending ``|λ|`` as :func:`modal_analysis` does, a
    tire-damping law evaluated at each mode's undamped natural frequency; ``f_n = |λ| / 2π``, ``ζ = −Re λ / |λ|``
    (theory §1.3). Used to grade and check the grids of the random-road integrals (theory §8.3).
    """
    from regensus.analysis.harmonic import design_arrays

    d0 = design_arrays(params, 1.0)
    shape = np.broadcast_shapes(*(np.shape(a) for a in d0.values()))
    d0 = {k: np.broadcast_to(a, shape).reshape(-1) for k, a in d0.items()}
    with np.errstate(all="ignore"):
        fn0 = natural_frequencies(d0["m_s"], d0["m_u"], d0["k_s"], d0["k_t"], d0["b"])  # (n, 2)
        n = fn0.shape[0]
        fn, zeta = np.empty((n, 2)), np.empty((n, 2))
        for i in range(2):
            if isinstance(params, SuspensionParameters):
                ct = np.broadcast_to(np.asarray(design_arrays(params, fn0[0, i])["c_t"], float), (n,))
            elif "c_t_alpha" in params:
                ct = np.broadcast_to(design_arrays(params, fn0[:, i].reshape(shape))["c_t"], shape).reshape(-1)
            else:
                ct = d0["c_t"]
            m_s, m_u, b = d0["m_s"], d0["m_u"], d0["b"]
            det = m_s * m_u + b * (m_s + m_u)
            Mi = np.stack([np.stack([m_u + b, b], -1), np.stack([b, m_s + b], -1)], -2) / det[:, None, None]
            k1, k2, c1 = d0["k_s"], d0["k_t"], d0["c_s"] + d0["c_e"]
            K = np.stack([np.stack([k1, -k1], -1), np.stack([-k1, k1 + k2], -1)], -2)
            C = np.stack([np.stack([c1, -c1], -1), np.stack([-c1, c1 + ct], -1)], -2)
            A = np.zeros((n, 4, 4))
            A[:, 0, 2] = A[:, 1, 3] = 1.0
            A[:, 2:, :2] = -Mi @ K
            A[:, 2:, 2:] = -Mi @ C
            ok = np.all(np.isfinite(A), axis=(1, 2))
            ev = np.full((n, 4), np.nan, complex)
            if np.any(ok):
                ev[ok] = np.linalg.eigvals(A[ok])
            ev = np.take_along_axis(ev, np.argsort(np.abs(ev), axis=1), axis=1)
            lam = ev[:, 2 * i]
            fn[:, i] = np.abs(lam) / (2 * np.pi)
            zeta[:, i] = -lam.real / np.abs(lam)
    if isinstance(params, SuspensionParameters):
        return fn[0], zeta[0]
    return fn, zeta


def mode_shapes_2dof(K: np.ndarray, M: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """Undamped mode shapes of a 2-DOF system in closed form: one mode per row, largest entry exactly +1.

    For each eigenvalue ``λ = ω²`` of ``K φ = λ M φ`` the matrix ``S = K − λ M`` has rank 1, so ``φ`` is
    orthogonal to its rows: ``φ = [−S_r1, S_r0]`` from the row ``r`` of larger norm (the other row may have
    lost its digits to cancellation). The same null space ``scipy.linalg.eigh(K, M)`` returns (up to scale
    and sign), without loading scipy: the quarter car's ``modes`` command starts with numpy alone.
    """
    shapes = np.empty((lam.size, 2))
    for i, lam_i in enumerate(lam):
        S = K - lam_i * M
        r = int(np.argmax(np.hypot(S[:, 0], S[:, 1])))
        phi = np.array([-S[r, 1], S[r, 0]])
        shapes[i] = phi / phi[np.argmax(np.abs(phi))]
    return shapes


def undamped_modes(K: np.ndarray, M: np.ndarray, what: str) -> tuple[np.ndarray, np.ndarray]:
    """``(λ, Φ)`` of ``K φ = λ M φ`` (``scipy.linalg.eigh``; λ = ω² ascending, one mode per column of Φ), or
    :class:`~regensus.errors.ResultCheckError` when ``M`` or ``K`` is not positive definite in floating point."""
    import scipy.linalg

    try:
        return scipy.linalg.eigh(K, M)
    except (np.linalg.LinAlgError, ValueError):
        raise ResultCheckError(
            f"{what}: the mass and stiffness matrices are not positive definite in floating point; "
            "bring the parameters back towards physical values"
        ) from None


def _check_model(model) -> None:
    if not isinstance(model, QuarterCar):
        raise ParameterError(
            f"model must be a QuarterCar, got {type(model).__name__}; build one with QuarterCar.from_preset(name)"
        )


@dataclass(frozen=True)
class InertanceSweep:
    """Natural frequencies against inertance (theory §1.3 figure).

    ``natural_frequencies_hz`` has shape ``(n_b, 2)``: the inertance (sample)
    axis first, columns body and wheel-hop mode.

    :meth:`to_dataframe` has one row per inertance. Its columns end in the SI
    unit (see :mod:`regensus.analysis`): ``inertance_kg``, ``body_mode_hz``,
    ``wheel_hop_mode_hz``.
    """

    inertance_kg: np.ndarray  #: (n_b,) b [kg]
    natural_frequencies_hz: np.ndarray  #: (n_b, 2): body, wheel-hop [Hz]
    label: str = ""

    def to_dataframe(self):
        """One row per inertance: ``inertance_kg``, ``body_mode_hz``, ``wheel_hop_mode_hz``."""
        import pandas as pd

        return pd.DataFrame(
            {
                "inertance_kg": self.inertance_kg,
                "body_mode_hz": self.natural_frequencies_hz[:, 0],
                "wheel_hop_mode_hz": self.natural_frequencies_hz[:, 1],
            }
        )

    def plot(self, ax=None):
        from regensus.plotting import plot_inertance_sweep

        return plot_inertance_sweep(self, ax=ax)


def natural_frequencies_vs_inertance(model: QuarterCar, inertance_kg=None) -> InertanceSweep:
    """Undamped natural frequencies of the quarter car against the inertance.

    Parameters
    ----------
    model : QuarterCar
        The quarter car. Its masses and stiffnesses are used, and its own
        inertance is replaced by each value of ``inertance_kg``.
    inertance_kg : array_like, optional
        Inertances ``b`` [kg], 1-D, finite and >= 0. Default: 201 points over 0–20 kg.

    Returns
    -------
    InertanceSweep
        ``natural_frequencies_hz`` of shape ``(n_b, 2)`` [Hz], body and wheel-hop mode.

    Raises
    ------
    ParameterError
        For a ``model`` that is not a :class:`QuarterCar`.
    SettingsError
        For inertances that are not a 1-D array of finite values >= 0.
    ResultCheckError
        When a natural frequency is not finite.

    Notes
    -----
    Vectorised closed form of :func:`~regensus.mechanics.quarter_car.natural_frequencies`,
    the roots ``λ = ω²`` of ``a λ² − q λ + k_s k_t = 0`` with
    ``a = m_s m_u + b (m_s + m_u)`` and ``q = (m_s + b)(k_s + k_t) + (m_u + b) k_s − 2 b k_s``.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §1.3.
    """
    _check_model(model)
    b = (
        np.linspace(0.0, 20.0, 201)
        if inertance_kg is None
        else check_array("inertance_kg", inertance_kg, lo=0.0, unit="kg")
    )
    if b.ndim != 1:
        raise SettingsError("inertance values must be a 1-D array of finite values >= 0 kg")
    p = model.params
    with np.errstate(all="ignore"):
        fn = natural_frequencies(p.m_s, p.m_u, p.k_s, p.k_t, b)
    require_finite({"natural_frequencies_hz": fn}, f"inertance sweep of {model.label or 'the quarter car'}")
    return InertanceSweep(b, fn, model.label)
