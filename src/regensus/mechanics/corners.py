"""A vehicle is a body on corners (theory §9.7): the one layout every engine of the nonlinear and chain runs reads.

The body has heave ``z`` (+ pitch ``θ``, + roll ``φ``) and sits on 1, 2 or 4 corners; **the quarter car is the
one-corner vehicle** (body ``z = x_s``, no pitch or roll). Each corner ``i`` has an unsprung mass, a tire and a
suspension whose elements act on its stroke ``s_i = z_u,i − z_b,i`` (wheel relative to the body point above it,
``z_b,i = z + a_i θ + e_i φ``). With the generalised coordinates ``q = [body…, z_u,1 … z_u,n]``, the stroke map
``s = G q`` and the suspension's forces ``f_i`` along the strokes (positive: pushing body and wheel apart, the
spring's sign) and the tire loads ``t_i``:

    ``M q̈ = −Gᵀ (f + K_arb s) + Uᵀ t``,    ``M = diag(m_s, [I_y], [I_x], m_u,i …) + Gᵀ diag(b) G``

(:func:`generalised_accelerations`; ``U`` picks the wheels). The suspension's elements are given at the damper and
act at the wheel through the corner's motion ratio ``r`` (damper travel per wheel travel): at damper stroke
``r s`` and rate ``r ṡ`` an element of force ``F_d`` gives ``r F_d`` at the wheel (the virtual-work transformation;
a linear element's rate becomes ``r²`` times its own). The half car lumps an axle's two corners into one: its
``scale`` is 2 (twice the masses, rates and element forces).

:func:`corner_layout` builds the layout from a :class:`~regensus.mechanics.quarter_car.QuarterCar` or a
:class:`~regensus.mechanics.vehicle.Vehicle`; the compiled kernels read its arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from regensus.errors import ParameterError
from regensus.parameters.suspension import SuspensionParameters

#: the one corner of the quarter car (the one-corner vehicle)
QUARTER_CORNER = "qc"


@dataclass(frozen=True)
class CornerLayout:
    """The body and its corners as arrays [SI] (theory §9.7).

    Attributes
    ----------
    label : str
        The system's name.
    model : {"quarter", "half", "full"}
        The model it was built from.
    corners : tuple of str
        Corner names (``("qc",)``; ``("f", "r")``; ``("fl", "fr", "rl", "rr")``).
    body_dofs : tuple of str
        ``("z",)``, ``("z", "theta")`` or ``("z", "theta", "phi")``.
    params : tuple of SuspensionParameters
        Each corner's quarter-car parameters as given (at the damper), ``m_s`` its static share of the body.
    ratio : numpy.ndarray
        (n_c,) motion ratio ``r`` [-] (1 on the quarter car).
    scale : numpy.ndarray
        (n_c,) corners lumped into each (2 on the half car, else 1).
    mass, mass_inv : numpy.ndarray
        (n, n) mass matrix ``M`` [kg, kg·m²] with the inerters, and its inverse.
    stroke_map : numpy.ndarray
        (n_c, n) ``G``: ``s = G q``.
    anti_roll : numpy.ndarray
        (n_c, n_c) ``K_arb`` [N/m] in stroke coordinates.
    static_load : numpy.ndarray
        (n_c,) static tire load [N] (``(scale m_u + m_s share) g``).
    """

    label: str
    model: str
    corners: tuple[str, ...]
    body_dofs: tuple[str, ...]
    params: tuple[SuspensionParameters, ...]
    ratio: np.ndarray
    scale: np.ndarray
    mass: np.ndarray
    mass_inv: np.ndarray
    stroke_map: np.ndarray
    anti_roll: np.ndarray
    static_load: np.ndarray

    @property
    def n_corners(self) -> int:
        """Number of corners."""
        return len(self.corners)

    @property
    def n_body(self) -> int:
        """Number of body coordinates (1, 2 or 3)."""
        return len(self.body_dofs)

    @property
    def n_dofs(self) -> int:
        """Number of generalised coordinates ``q`` (body, then one wheel per corner)."""
        return self.n_body + self.n_corners

    @property
    def body_point_map(self) -> np.ndarray:
        """``P`` (n_c, n): ``z_b = P q``, the body points above the corners (``U − G``)."""
        P = -self.stroke_map.copy()
        P[:, self.n_body :] += np.eye(self.n_corners)
        return P

    def wheel_inertance(self) -> np.ndarray:
        """(n_c,) each corner's inerter at the wheel [kg]: ``scale r² b``."""
        return np.array([s * r * r * p.inertance for p, r, s in zip(self.params, self.ratio, self.scale, strict=True)])


def corner_layout(system) -> CornerLayout:
    """The body-on-corners layout of a quarter car (one corner) or a half or full car (theory §9.7).

    Raises :class:`ParameterError` for anything else.
    """
    from regensus.mechanics.quarter_car import QuarterCar
    from regensus.mechanics.vehicle import Vehicle

    g = 9.80665
    if isinstance(system, QuarterCar):
        p = system.params
        b = p.inertance
        M = np.array([[p.m_s + b, -b], [-b, p.m_u + b]])
        G = np.array([[-1.0, 1.0]])
        return CornerLayout(
            system.label,
            "quarter",
            (QUARTER_CORNER,),
            ("z",),
            (p,),
            np.ones(1),
            np.ones(1),
            M,
            np.linalg.inv(M),
            G,
            np.zeros((1, 1)),
            np.array([(p.m_s + p.m_u) * g]),
        )
    if isinstance(system, Vehicle):
        v = system
        table = v.corners
        axles = [c[0] for c in table]
        scale = np.full(len(table), 1.0 if v.model == "full" else 2.0)
        params = tuple(v.params.corner(ax) for ax in axles)
        ratio = np.array([float(getattr(v.params, f"motion_ratio_{ax}")) for ax in axles])
        G = v.stroke_map()
        body = [v.params.m_s, v.params.I_y] + ([v.params.I_x] if v.model == "full" else [])
        m_u = scale * np.array([p.m_u for p in params])
        b = scale * ratio**2 * np.array([p.inertance for p in params])
        M = np.diag(np.concatenate([body, m_u])) + G.T @ np.diag(b) @ G
        M = 0.5 * (M + M.T)
        share = np.array([scale[i] * params[i].m_s for i in range(len(table))])
        return CornerLayout(
            v.label,
            v.model,
            tuple(table),
            tuple(v.body_dofs),
            params,
            ratio,
            scale,
            M,
            np.linalg.inv(M),
            G,
            v.anti_roll_stiffness(),
            (share + m_u) * g,
        )
    raise ParameterError(f"expected a QuarterCar or a Vehicle, got {type(system).__name__}")


@numba.njit(cache=True, inline="always")  # inlined into the corners' kernels; callable from Python too
def generalised_accelerations(mass_inv, stroke_map, anti_roll, n_body, s, f_susp, f_tire, work, qdd):
    """``q̈ = M⁻¹ (−Gᵀ (f + K_arb s) + Uᵀ t)`` into ``qdd`` (n,) (theory §9.7).

    ``s`` (n_c,) strokes [m], ``f_susp`` (n_c,) the suspension's forces along the strokes at the wheel [N]
    (positive pushing body and wheel apart), ``f_tire`` (n_c,) tire loads [N] (positive pushing the wheel up);
    ``work`` (n,) scratch for the generalised forces. ``stroke_map`` is the layout's: corner ``i``'s row has the
    body's columns and its own wheel's (:func:`corner_layout`).
    """
    accelerations_into(mass_inv, False, stroke_map, anti_roll, True, n_body, s, f_susp, f_tire, work, qdd)


@numba.njit(cache=True, inline="always")
def accelerations_into(mass_inv, diagonal, stroke_map, anti_roll, with_arb, n_body, s, f_susp, f_tire, work, qdd):
    """:func:`generalised_accelerations` (the one formula) with the layout's structure known: ``diagonal`` when
    ``M`` is (no inerter), ``with_arb`` when ``K_arb`` is not zero; the rows of ``G`` touch the body's columns and
    the corner's own wheel only."""
    n = qdd.size
    nc = s.size
    for j in range(n_body):
        work[j] = 0.0
    for i in range(nc):
        f = f_susp[i]
        if with_arb:
            for k in range(nc):
                f += anti_roll[i, k] * s[k]
        for j in range(n_body):
            work[j] -= stroke_map[i, j] * f
        w = n_body + i
        work[w] = f_tire[i] - stroke_map[i, w] * f
    if diagonal:
        for j in range(n):
            qdd[j] = mass_inv[j, j] * work[j]
    else:
        for j in range(n):
            acc = 0.0
            for k in range(n):
                acc += mass_inv[j, k] * work[k]
            qdd[j] = acc
