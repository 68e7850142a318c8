"""Quarter-car model shared by both studies (theory §1.1, §1.2).

Two masses (body ``x_s``, wheel ``x_u``), spring ``k_s``, viscous damping
``c = c_s + c_e``, an inerter ``b`` between the masses, tire stiffness
``k_t`` and tire damping ``c_t`` to the road ``x_g``::

    M z̈ + C ż + K z = [0, k_t x_g + c_t ẋ_g]ᵀ,   z = [x_s, x_u]
    M = [[m_s + b, −b], [−b, m_u + b]]
    C = [[c, −c], [−c, c + c_t]],   K = [[k_s, −k_s], [−k_s, k_s + k_t]]

State ``x = [x_s, v_s, x_u, v_u]`` [m, m/s]; inputs ``u = [x_g, v_g]`` (road
displacement [m] and velocity [m/s]), so that tire damping needs no input
derivative; from ``x_g`` alone the transfer is ``G(s) = H(s) [1, s]ᵀ``.
Coordinates are measured from static equilibrium (gravity drops out).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from regensus.checks import require_finite
from regensus.errors import ParameterError, SettingsError
from regensus.parameters.presets import parameters as _preset_parameters
from regensus.parameters.suspension import SuspensionParameters
from regensus.quantities import QUARTER_CAR_OUTPUTS

STATES = ("x_s", "v_s", "x_u", "v_u")
INPUTS = ("x_g", "v_g")
#: output name -> (unit, description); order is the row order of the output matrices
OUTPUTS: dict[str, tuple[str, str]] = QUARTER_CAR_OUTPUTS


@dataclass(frozen=True)
class QuarterCar:
    """A quarter car built from validated :class:`SuspensionParameters`.

    ``c_t`` given by the law ``c_t(f)`` (theory §1.2) is evaluated at a
    frequency: harmonic analyses use the excitation frequency; a state-space
    model for time-domain runs needs ``tire_damping_frequency`` [Hz].

    Parameters
    ----------
    params : SuspensionParameters
        Masses [kg], stiffnesses [N/m], damping [N·s/m] and inertance [kg].
    label : str, default ""
        Name carried by the results (legends, tables).

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §1.1 (model), §1.2 (damping).
    """

    params: SuspensionParameters
    label: str = ""

    def __post_init__(self):
        if not isinstance(self.params, SuspensionParameters):
            raise ParameterError(
                f"QuarterCar needs SuspensionParameters, got {type(self.params).__name__}; "
                "use QuarterCar.from_preset(name, **overrides)"
            )
        if not isinstance(self.label, str):
            raise ParameterError(f"QuarterCar label must be a string, got {type(self.label).__name__}")

    @classmethod
    def from_preset(cls, name: str, label: str | None = None, **overrides: Any) -> QuarterCar:
        """Quarter car of a named preset, with parameters changed.

        Parameters
        ----------
        name : str
            Preset name, e.g. ``"li2019_car"``, ``"wang_hybrid"``.
        label : str, optional
            Label of the model. Default: ``name``.
        **overrides
            Canonical parameter symbols and their values [SI], e.g. ``c_e=1500.0``.

        Returns
        -------
        QuarterCar

        Raises
        ------
        PresetError
            For an unknown preset.
        ParameterError
            For an unknown parameter name or a value out of range.
        """
        return cls(_preset_parameters(name, overrides), label if label is not None else name)

    def with_overrides(self, label: str | None = None, **overrides: Any) -> QuarterCar:
        """A copy with parameters changed.

        Parameters
        ----------
        label : str, optional
            New label. Default: this model's.
        **overrides
            Canonical parameter symbols and their values [SI].

        Returns
        -------
        QuarterCar

        Raises
        ------
        ParameterError
            For an unknown name or a value out of range.
        """
        return QuarterCar(self.params.with_overrides(overrides), self.label if label is None else label)

    # ------------------------------------------------------------ matrices
    @property
    def damping(self) -> float:
        """Total suspension damping ``c = c_s + c_e`` [N·s/m] (theory §1.2)."""
        return self.params.c_s + self.params.em_damping

    def tire_damping(self, frequency_hz=None) -> np.ndarray:
        """Tire damping ``c_t``: the constant, or the law ``c_t(f) = α f^β``.

        Parameters
        ----------
        frequency_hz : float or array_like, optional
            Frequency [Hz] at which the law is evaluated, > 0. Required with the
            law, ignored for a constant ``c_t``.

        Returns
        -------
        numpy.ndarray
            ``c_t`` [N·s/m]: 0-d for a constant, the shape of ``frequency_hz`` with the law.

        Raises
        ------
        SettingsError
            With the law and no ``frequency_hz``.

        References
        ----------
        .. [1] regensus theory manual, docs/theory.md §1.2.
        """
        if self.params.c_t == "law":
            if frequency_hz is None:
                raise SettingsError(
                    "c_t follows the law c_t(f): give tire_damping_frequency (Hz) for a "
                    "time-domain model, or set c_t to a constant"
                )
            return self.params.tire_damping_at(frequency_hz)
        return np.asarray(float(self.params.c_t))

    def mass_matrix(self) -> np.ndarray:
        """Mass matrix ``M = [[m_s + b, −b], [−b, m_u + b]]`` [kg] in ``z = [x_s, x_u]``, shape ``(2, 2)`` (theory §1.3)."""
        p, b = self.params, self.params.inertance
        return np.array([[p.m_s + b, -b], [-b, p.m_u + b]])

    def stiffness_matrix(self) -> np.ndarray:
        """Stiffness matrix ``K = [[k_s, −k_s], [−k_s, k_s + k_t]]`` [N/m], shape ``(2, 2)`` (theory §1.3)."""
        p = self.params
        return np.array([[p.k_s, -p.k_s], [-p.k_s, p.k_s + p.k_t]])

    def damping_matrix(self, tire_damping_frequency=None) -> np.ndarray:
        """Damping matrix ``C = [[c, −c], [−c, c + c_t]]`` [N·s/m], with ``c = c_s + c_e``.

        Parameters
        ----------
        tire_damping_frequency : float or array_like, optional
            Frequency [Hz] at which the tire-damping law is evaluated (see
            :meth:`tire_damping`).

        Returns
        -------
        numpy.ndarray
            Shape ``(2, 2)``, or ``(n_f, 2, 2)`` for an array of frequencies.

        References
        ----------
        .. [1] regensus theory manual, docs/theory.md §1.1.
        """
        c, ct = self.damping, self.tire_damping(tire_damping_frequency)
        out = np.empty(np.shape(ct) + (2, 2))
        out[..., 0, 0], out[..., 0, 1], out[..., 1, 0] = c, -c, -c
        out[..., 1, 1] = c + ct
        return out

    def state_space(self, tire_damping_frequency=None):
        """State-space matrices of ``ẋ = A x + B u``, ``y = C x + D u``.

        State ``x = [x_s, v_s, x_u, v_u]`` [m, m/s], input ``u = [x_g, v_g]``
        [m, m/s], outputs ``y`` in the order of :data:`OUTPUTS`.

        Parameters
        ----------
        tire_damping_frequency : float or array_like, optional
            Frequency [Hz] at which the tire-damping law is evaluated (see
            :meth:`tire_damping`). With an array the matrices get a leading axis:
            one model per frequency.

        Returns
        -------
        A, B, C, D : numpy.ndarray
            Shapes ``(4, 4)``, ``(4, 2)``, ``(5, 4)``, ``(5, 2)``, each with a
            leading ``(n_f,)`` axis for an array of frequencies.

        Notes
        -----
        From ``M z̈ + C ż + K z = [0, k_t x_g + c_t ẋ_g]ᵀ`` with ``z = [x_s, x_u]``,
        the accelerations are ``z̈ = M⁻¹ (−K z − C ż + [0, k_t x_g + c_t v_g]ᵀ)``.
        The outputs are BA = ``ẍ_s``, DTD = ``x_g − x_u``, SWS = ``x_u − x_s``,
        the tire load ``k_t (x_g − x_u) + c_t (v_g − v_u)`` and the damper force
        on the body ``b (ẍ_u − ẍ_s) + c (v_u − v_s)``.

        References
        ----------
        .. [1] regensus theory manual, docs/theory.md §1.1.
        """
        p = self.params
        b, c = p.inertance, self.damping
        ct = self.tire_damping(tire_damping_frequency)
        det = p.m_s * p.m_u + b * (p.m_s + p.m_u)
        Minv = np.array([[p.m_u + b, b], [b, p.m_s + b]]) / det
        K = self.stiffness_matrix()
        shape = np.shape(ct)
        Cm = self.damping_matrix(tire_damping_frequency)
        A = np.zeros(shape + (4, 4))
        A[..., 0, 1] = 1.0
        A[..., 2, 3] = 1.0
        MK = -Minv @ K  # (2, 2)
        MC = -np.einsum("ij,...jk->...ik", Minv, Cm)
        for r, row in ((0, 1), (1, 3)):
            A[..., row, 0] = MK[r, 0]
            A[..., row, 2] = MK[r, 1]
            A[..., row, 1] = MC[..., r, 0]
            A[..., row, 3] = MC[..., r, 1]
        B = np.zeros(shape + (4, 2))
        for r, row in ((0, 1), (1, 3)):
            B[..., row, 0] = Minv[r, 1] * p.k_t
            B[..., row, 1] = Minv[r, 1] * ct
        # outputs: accelerations are rows 1 and 3 of [A | B]
        n = len(OUTPUTS)
        C = np.zeros(shape + (n, 4))
        D = np.zeros(shape + (n, 2))
        C[..., 0, :], D[..., 0, :] = A[..., 1, :], B[..., 1, :]  # BA
        C[..., 1, 2], D[..., 1, 0] = -1.0, 1.0  # DTD
        C[..., 2, 2], C[..., 2, 0] = 1.0, -1.0  # SWS
        C[..., 3, 2], C[..., 3, 3] = -p.k_t, -ct  # tire load
        D[..., 3, 0], D[..., 3, 1] = p.k_t, ct
        # damper force on the body: b (a_u − a_s) + c (v_u − v_s)
        C[..., 4, :] = b * (A[..., 3, :] - A[..., 1, :])
        C[..., 4, 3] += c
        C[..., 4, 1] -= c
        D[..., 4, :] = b * (B[..., 3, :] - B[..., 1, :])
        return A, B, C, D

    def to_control(self, tire_damping_frequency=None):
        """The state-space model as a python-control ``StateSpace``.

        Parameters
        ----------
        tire_damping_frequency : float, optional
            Frequency [Hz] at which the tire-damping law is evaluated. Needs one
            value, not an array.

        Returns
        -------
        control.StateSpace
            Inputs ``x_g, v_g``; states ``x_s, v_s, x_u, v_u``; outputs as
            :data:`OUTPUTS`. Named after the label, or ``"quarter_car"``.

        Raises
        ------
        SettingsError
            For an array of tire-damping frequencies.
        """
        import control

        A, B, C, D = self.state_space(tire_damping_frequency)
        if A.ndim != 2:
            raise SettingsError("to_control needs one tire-damping frequency, not an array")
        return control.ss(
            A,
            B,
            C,
            D,
            inputs=list(INPUTS),
            outputs=list(OUTPUTS),
            states=list(STATES),
            name=self.label or "quarter_car",
        )

    # ------------------------------------------------------------ energy
    def energy_stored(self, x: np.ndarray, x_g: np.ndarray) -> np.ndarray:
        """Stored (kinetic + potential) energy of the quarter car.

        Parameters
        ----------
        x : array_like
            States ``[x_s, v_s, x_u, v_u]`` [m, m/s] along the last axis, shape ``(..., 4)``.
        x_g : array_like
            Road displacement [m], shape ``(...)``.

        Returns
        -------
        numpy.ndarray
            Energy [J], shape ``(...)``.

        Notes
        -----
        ``E = ½ m_s v_s² + ½ m_u v_u² + ½ b (v_u − v_s)² + ½ k_s (x_u − x_s)² + ½ k_t (x_g − x_u)²``.
        The ``b`` term is the inerter's flywheel energy. Coordinates are measured
        from static equilibrium.

        References
        ----------
        .. [1] regensus theory manual, docs/theory.md §3.4.
        """
        p = self.params
        x_s, v_s, x_u, v_u = np.moveaxis(np.asarray(x), -1, 0)
        return 0.5 * (
            p.m_s * v_s**2
            + p.m_u * v_u**2
            + p.inertance * (v_u - v_s) ** 2
            + p.k_s * (x_u - x_s) ** 2
            + p.k_t * (x_g - x_u) ** 2
        )


def natural_frequencies(m_s, m_u, k_s, k_t, b=0.0) -> np.ndarray:
    """Undamped natural frequencies of the two-mass quarter car with an inerter.

    Parameters
    ----------
    m_s : float or array_like
        Sprung (body) mass [kg].
    m_u : float or array_like
        Unsprung (wheel) mass [kg].
    k_s : float or array_like
        Suspension spring stiffness [N/m].
    k_t : float or array_like
        Tire stiffness [N/m].
    b : float or array_like, default 0.0
        Inertance between the masses [kg].

    Returns
    -------
    numpy.ndarray
        Natural frequencies [Hz], ascending (body, wheel hop), shape
        ``broadcast(m_s, m_u, k_s, k_t, b) + (2,)``.

    Raises
    ------
    ParameterError
        For arguments that are not numbers or do not broadcast.

    Notes
    -----
    ``det(K − ω² M) = 0`` with ``M = [[m_s + b, −b], [−b, m_u + b]]`` and
    ``K = [[k_s, −k_s], [−k_s, k_s + k_t]]`` is the quadratic in ``λ = ω²``::

        a λ² − q λ + k_s k_t = 0,
        a = m_s m_u + b (m_s + m_u),
        q = (m_s + b)(k_s + k_t) + (m_u + b) k_s − 2 b k_s,

    with roots ``λ = (q ∓ √(q² − 4 a k_s k_t)) / 2a`` and ``f = √λ / 2π``. The
    smaller root is computed as ``2 k_s k_t / (q + √(q² − 4 a k_s k_t))`` to avoid
    cancellation, and a negative discriminant from rounding is clipped to 0.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §1.3.
    """
    try:
        if any(isinstance(v, (str, bytes, bool, np.bool_)) or v is None for v in (m_s, m_u, k_s, k_t, b)):
            raise TypeError
        m_s, m_u, k1, k2, b = np.broadcast_arrays(*(np.asarray(v, float) for v in (m_s, m_u, k_s, k_t, b)))
    except (TypeError, ValueError):
        raise ParameterError(
            "natural_frequencies needs numbers or broadcastable arrays of numbers for m_s, m_u, k_s, k_t and b"
        ) from None
    for name, v, floor in (("m_s", m_s, 0.0), ("m_u", m_u, 0.0), ("k_s", k1, 0.0), ("k_t", k2, 0.0)):
        if not (np.all(np.isfinite(v)) and np.all(v > floor)):
            raise ParameterError(f"natural_frequencies: {name} must be finite and > 0 (SI units)")
    if not (np.all(np.isfinite(b)) and np.all(b >= 0)):
        raise ParameterError("natural_frequencies: b must be finite and >= 0 [kg]")
    a = m_s * m_u + b * (m_s + m_u)
    q = (m_s + b) * (k1 + k2) + (m_u + b) * k1 - 2.0 * b * k1
    disc = np.sqrt(np.maximum(q * q - 4.0 * a * k1 * k2, 0.0))
    lam = np.stack([(q - disc) / (2 * a), (q + disc) / (2 * a)], axis=-1)
    # the smaller root by the stable form 2c/(q + disc) avoids cancellation
    lam[..., 0] = 2.0 * k1 * k2 / (q + disc)
    f = np.sqrt(lam) / (2.0 * np.pi)
    require_finite({"natural frequencies": f}, "natural_frequencies")
    return f
