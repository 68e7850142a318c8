"""Half car (4 DOF, pitch plane) and full car (7 DOF) with a damper of any kind at each corner (theory §9.1).

Coordinates from static equilibrium, vertical displacements positive up:
body heave ``z`` [m] at the centre of gravity, pitch ``θ`` [rad] positive nose
up, roll ``φ`` [rad] positive left side up, and the wheels ``z_u,i`` [m]. The body
point above corner ``i`` moves by

    ``z_b,i = z + a_i θ + e_i φ``,   ``a = +l_f`` (front), ``−l_r`` (rear),   ``e = +w/2`` (left), ``−w/2`` (right)

(small angles). Each corner has the quarter car's elements between ``z_b,i`` and
``z_u,i`` — spring ``k_s``, damping ``c = c_s + c_e``, inerter ``b`` acting on the
stroke ``s_i = z_u,i − z_b,i`` — and the tire (``k_t``, ``c_t``) between the wheel
and its road ``x_g,i``. An anti-roll bar of stiffness ``k_arb`` [N·m/rad] acts on
its axle's roll relative to the body, ``(s_left − s_right) / w``. With the stroke
map ``s = G q`` and the wheel map ``z_u = U q``:

    ``M = M_0 + Gᵀ diag(b) G``,  ``K = Gᵀ (diag(k_s) + K_arb) G + Uᵀ diag(k_t) U``,
    ``C = Gᵀ diag(c) G + Uᵀ diag(c_t) U``,   ``M q̈ + C q̇ + K q = Uᵀ (diag(k_t) x_g + diag(c_t) ẋ_g)``

with ``M_0 = diag(m_s, I_y, [I_x,] m_u, …)``. The half car has one corner per axle,
each the sum of the axle's two corners (twice their masses and rates), on one
track. State ``x = [q, q̇]``; inputs ``u = [x_g,1 … x_g,n, ẋ_g,1 … ẋ_g,n]`` (one road per corner).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from regensus.checks import require_finite
from regensus.errors import ParameterError, SettingsError
from regensus.parameters.presets import load_preset as _load_preset
from regensus.parameters.presets import vehicle_parameters as _preset_vehicle_parameters
from regensus.parameters.vehicle import VehicleParameters

Model = Literal["full", "half"]
MODELS: tuple[Model, Model] = ("full", "half")

#: corner name -> (axle, side): side +1 left, −1 right, 0 the half car's axle
FULL_CORNERS: dict[str, tuple[str, int]] = {"fl": ("f", 1), "fr": ("f", -1), "rl": ("r", 1), "rr": ("r", -1)}
HALF_CORNERS: dict[str, tuple[str, int]] = {"f": ("f", 0), "r": ("r", 0)}

#: per-corner output -> (unit, description); the outputs are these for each corner, after the body's
CORNER_OUTPUTS: dict[str, tuple[str, str]] = {
    "body_acceleration": ("m/s²", "vertical acceleration of the body above the corner z̈_b"),
    "suspension_stroke": ("m", "stroke s = z_u − z_b (wheel relative to body)"),
    "stroke_velocity": ("m/s", "stroke velocity ṡ"),
    "tire_deflection": ("m", "dynamic tire deformation x_g − z_u"),
    "tire_load": ("N", "dynamic tire load k_t (x_g − z_u) + c_t (ẋ_g − ż_u)"),
    "damper_force": ("N", "damper force on the body b s̈ + c ṡ"),
}
#: body output -> (unit, description)
BODY_OUTPUTS: dict[str, tuple[str, str]] = {
    "heave_acceleration": ("m/s²", "body heave acceleration z̈ at the centre of gravity"),
    "pitch_acceleration": ("rad/s²", "body pitch acceleration θ̈"),
    "roll_acceleration": ("rad/s²", "body roll acceleration φ̈"),
}


#: The c_t(f) law's coefficients per corner (theory §1.2): read only with ``c_t = "law"``.
TIRE_LAW_SYMBOLS = ("c_t_alpha", "c_t_beta")


def _refuse_unread_tire_law(params) -> None:
    """A c_t(f) law's coefficient changed on an axle whose tires have a constant ``c_t`` is read by nothing (the
    half and full car take the constant): refused, naming it, instead of dropped silently."""
    fields = type(params).model_fields
    for axle in ("f", "r"):
        c_t = getattr(params, f"c_t_{axle}")
        if c_t == "law":
            continue  # the law is the vehicle models' own refusal (wheel_rates), naming c_t_<axle>
        for sym in TIRE_LAW_SYMBOLS:
            name = f"{sym}_{axle}"
            value = getattr(params, name)
            if value != fields[name].default:
                raise ParameterError(
                    f"{name} = {value:g} sets a c_t(f) law's coefficient, and the tires of this axle have a constant "
                    f"c_t_{axle} = {float(c_t):g} N·s/m, which is all the half and full car read: drop {name} "
                    f"(set c_t_{axle} [N·s/m] for the tire damping)"
                )


@dataclass(frozen=True)
class Vehicle:
    """A half or full car built from validated :class:`~regensus.parameters.vehicle.VehicleParameters`.

    Parameters
    ----------
    params : VehicleParameters
        Body and per-axle corner parameters [SI].
    model : {"full", "half"}, default "full"
        The 7-DOF full car, or the 4-DOF half car (pitch plane) of the same vehicle.
    label : str, default ""
        Name carried by the results.
    electrical : ElectricalParameters, optional
        The harvesting chain at every corner (a preset's ``[electrical]`` table, e.g. ``generic_sedan_chain``),
        read by :func:`~regensus.harvesting.corners_chain.simulate_vehicle_chain`; None: no chain.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §9.1.
    """

    params: Any
    model: Model = "full"
    label: str = ""
    electrical: Any = None

    def __post_init__(self):
        if not isinstance(self.params, VehicleParameters):
            raise ParameterError(
                f"Vehicle needs VehicleParameters, got {type(self.params).__name__}; "
                "use Vehicle.from_preset(name, **overrides)"
            )
        if self.model not in MODELS:
            raise SettingsError(f"model must be 'full' or 'half', got {self.model!r}")
        if not isinstance(self.label, str):
            raise ParameterError(f"Vehicle label must be a string, got {type(self.label).__name__}")
        from regensus.parameters.electrical import ElectricalParameters

        if self.electrical is not None and not isinstance(self.electrical, ElectricalParameters):
            raise ParameterError(
                f"Vehicle electrical must be ElectricalParameters or None, got {type(self.electrical).__name__}"
            )
        _refuse_unread_tire_law(self.params)

    @classmethod
    def from_preset(cls, name: str, model: Model = "full", label: str | None = None, **overrides: Any) -> Vehicle:
        """The vehicle of a named preset (e.g. ``"generic_sedan"``) with parameters changed.

        Raises :class:`~regensus.errors.PresetError` for an unknown or quarter-car preset and
        :class:`ParameterError` for an unknown name or a value out of range.
        """
        params = _preset_vehicle_parameters(name, overrides)
        electrical = _load_preset(name).electrical  # the chain at every corner, if the preset has one
        return cls(params, model, label if label is not None else name, electrical)

    def with_overrides(self, label: str | None = None, **overrides: Any) -> Vehicle:
        """A copy with parameters changed (canonical vehicle names [SI])."""
        return Vehicle(
            self.params.with_overrides(overrides), self.model, self.label if label is None else label, self.electrical
        )

    def half(self) -> Vehicle:
        """The half car (pitch plane) of this vehicle."""
        return Vehicle(self.params, "half", self.label, self.electrical)

    # ------------------------------------------------------------ layout
    @property
    def corners(self) -> tuple[str, ...]:
        """Corner names: ``fl, fr, rl, rr`` (full) or ``f, r`` (half)."""
        return tuple(FULL_CORNERS if self.model == "full" else HALF_CORNERS)

    @property
    def body_dofs(self) -> tuple[str, ...]:
        """Body coordinates: ``z, theta, phi`` (full) or ``z, theta`` (half)."""
        return ("z", "theta", "phi") if self.model == "full" else ("z", "theta")

    @property
    def dofs(self) -> tuple[str, ...]:
        """Generalised coordinates ``q``: the body's, then the wheels' ``z_u_<corner>``."""
        return self.body_dofs + tuple(f"z_u_{c}" for c in self.corners)

    @property
    def states(self) -> tuple[str, ...]:
        """State names ``x = [q, q̇]``: ``z, theta, …, v_z, v_theta, …``."""
        return self.dofs + tuple(f"v_{d}" for d in self.dofs)

    @property
    def inputs(self) -> tuple[str, ...]:
        """Input names: road displacement ``x_g_<corner>`` [m], then road velocity ``v_g_<corner>`` [m/s]."""
        return tuple(f"x_g_{c}" for c in self.corners) + tuple(f"v_g_{c}" for c in self.corners)

    @property
    def body_outputs(self) -> tuple[str, ...]:
        """The body's outputs, in output order."""
        return tuple(BODY_OUTPUTS)[: len(self.body_dofs)]

    @property
    def outputs(self) -> dict[str, tuple[str, str]]:
        """Output name -> (unit, description), in the row order of ``C``, ``D``: the body's, then per corner."""
        out = {k: BODY_OUTPUTS[k] for k in self.body_outputs}
        for c in self.corners:
            for k, (unit, desc) in CORNER_OUTPUTS.items():
                out[f"{k}_{c}"] = (unit, f"{desc}, corner {c}")
        return out

    def corner_geometry(self) -> tuple[np.ndarray, np.ndarray]:
        """``(a, e)`` [m] per corner: ``z_b,i = z + a_i θ + e_i φ`` (``e`` is 0 for the half car)."""
        p = self.params
        table = FULL_CORNERS if self.model == "full" else HALF_CORNERS
        a = np.array([p.l_f if axle == "f" else -p.l_r for axle, _ in table.values()])
        e = np.array([side * 0.5 * (p.w_f if axle == "f" else p.w_r) for axle, side in table.values()])
        return a, e

    def corner_rates(self) -> dict[str, np.ndarray]:
        """Per-corner values at the wheel: ``m_u, k_s, c_s, c_e, b, k_t, c_t`` (arrays in corner order; the half
        car's are twice a corner's)."""
        table = FULL_CORNERS if self.model == "full" else HALF_CORNERS
        scale = 1.0 if self.model == "full" else 2.0
        rates = {ax: self.params.wheel_rates(ax) for ax in ("f", "r")}
        keys = ("m_u", "k_s", "c_s", "c_e", "b", "k_t", "c_t")
        return {k: np.array([scale * rates[axle][k] for axle, _ in table.values()]) for k in keys}

    def stroke_map(self) -> np.ndarray:
        """``G`` (n_corners, n_dofs): ``s = G q``, the strokes ``z_u,i − z_b,i``."""
        a, e = self.corner_geometry()
        nb, nc = len(self.body_dofs), len(self.corners)
        G = np.zeros((nc, nb + nc))
        G[:, 0] = -1.0
        G[:, 1] = -a
        if self.model == "full":
            G[:, 2] = -e
        G[:, nb:] = np.eye(nc)
        return G

    def wheel_map(self) -> np.ndarray:
        """``U`` (n_corners, n_dofs): ``z_u = U q``."""
        nb, nc = len(self.body_dofs), len(self.corners)
        U = np.zeros((nc, nb + nc))
        U[:, nb:] = np.eye(nc)
        return U

    def body_point_map(self) -> np.ndarray:
        """``P`` (n_corners, n_dofs): ``z_b = P q``, the body points above the corners."""
        return self.wheel_map() - self.stroke_map()

    def anti_roll_stiffness(self) -> np.ndarray:
        """``K_arb`` (n_corners, n_corners) [N/m] in stroke coordinates: ``k_arb / w²`` on each axle's
        ``(s_left − s_right)²``; zero for the half car (no roll)."""
        nc = len(self.corners)
        K = np.zeros((nc, nc))
        if self.model == "half":
            return K
        p = self.params
        for axle, k_arb, w in (("f", p.k_arb_f, p.w_f), ("r", p.k_arb_r, p.w_r)):
            i, j = (self.corners.index(axle + s) for s in ("l", "r"))
            k = k_arb / w**2
            K[i, i] += k
            K[j, j] += k
            K[i, j] -= k
            K[j, i] -= k
        return K

    # ------------------------------------------------------------ matrices
    def mass_matrix(self) -> np.ndarray:
        """``M = diag(m_s, I_y, [I_x], m_u…) + Gᵀ diag(b) G`` [kg, kg·m²] (theory §9.1)."""
        p, r, G = self.params, self.corner_rates(), self.stroke_map()
        body = [p.m_s, p.I_y] + ([p.I_x] if self.model == "full" else [])
        return _symmetric(np.diag(np.concatenate([body, r["m_u"]])) + G.T @ np.diag(r["b"]) @ G)

    def stiffness_matrix(self) -> np.ndarray:
        """``K = Gᵀ (diag(k_s) + K_arb) G + Uᵀ diag(k_t) U`` [N/m, N·m/rad] (theory §9.1)."""
        r, G, U = self.corner_rates(), self.stroke_map(), self.wheel_map()
        return _symmetric(G.T @ (np.diag(r["k_s"]) + self.anti_roll_stiffness()) @ G + U.T @ np.diag(r["k_t"]) @ U)

    def damping_matrix(self) -> np.ndarray:
        """``C = Gᵀ diag(c_s + c_e) G + Uᵀ diag(c_t) U`` [N·s/m] (theory §9.1)."""
        r, G, U = self.corner_rates(), self.stroke_map(), self.wheel_map()
        return _symmetric(G.T @ np.diag(r["c_s"] + r["c_e"]) @ G + U.T @ np.diag(r["c_t"]) @ U)

    def state_space(self):
        """State-space matrices of ``ẋ = A x + B u``, ``y = C x + D u``.

        Returns
        -------
        A, B, C, D : numpy.ndarray
            Shapes ``(2n, 2n)``, ``(2n, 2m)``, ``(n_y, 2n)``, ``(n_y, 2m)`` with ``n`` = len(:attr:`dofs`),
            ``m`` corners, rows of ``C``, ``D`` in :attr:`outputs` order.

        Notes
        -----
        ``q̈ = M⁻¹ (−K q − C q̇ + Uᵀ (k_t x_g + c_t ẋ_g))``. The per-corner outputs are the body point's
        acceleration ``P q̈``, the stroke ``G q``, its rate ``G q̇``, the tire deflection ``x_g − U q``, the tire
        load ``k_t (x_g − U q) + c_t (ẋ_g − U q̇)`` and the damper force on the body ``b G q̈ + c G q̇``.

        References
        ----------
        .. [1] regensus theory manual, docs/theory.md §9.1.
        """
        n, m = len(self.dofs), len(self.corners)
        M, K, Cm = self.mass_matrix(), self.stiffness_matrix(), self.damping_matrix()
        r, G, U, P = self.corner_rates(), self.stroke_map(), self.wheel_map(), self.body_point_map()
        Minv = np.linalg.inv(M)
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -Minv @ K
        A[n:, n:] = -Minv @ Cm
        B = np.zeros((2 * n, 2 * m))
        B[n:, :m] = Minv @ U.T @ np.diag(r["k_t"])
        B[n:, m:] = Minv @ U.T @ np.diag(r["c_t"])
        acc_x, acc_u = A[n:], B[n:]  # q̈ = acc_x x + acc_u u
        nb = len(self.body_dofs)
        rows_C, rows_D = [acc_x[:nb]], [acc_u[:nb]]
        pos = np.hstack([np.eye(n), np.zeros((n, n))])  # q = pos x
        vel = np.hstack([np.zeros((n, n)), np.eye(n)])  # q̇ = vel x
        c = r["c_s"] + r["c_e"]
        per_corner_C = {
            "body_acceleration": (P @ acc_x, P @ acc_u),
            "suspension_stroke": (G @ pos, np.zeros((m, 2 * m))),
            "stroke_velocity": (G @ vel, np.zeros((m, 2 * m))),
            "tire_deflection": (-U @ pos, np.hstack([np.eye(m), np.zeros((m, m))])),
            "tire_load": (
                -np.diag(r["k_t"]) @ U @ pos - np.diag(r["c_t"]) @ U @ vel,
                np.hstack([np.diag(r["k_t"]), np.diag(r["c_t"])]),
            ),
            "damper_force": (
                np.diag(r["b"]) @ G @ acc_x + np.diag(c) @ G @ vel,
                np.diag(r["b"]) @ G @ acc_u,
            ),
        }
        Cc = np.zeros((m * len(CORNER_OUTPUTS), 2 * n))
        Dc = np.zeros((m * len(CORNER_OUTPUTS), 2 * m))
        for j, (cx, du) in enumerate(per_corner_C.values()):  # row: corner i, quantity j
            Cc[j :: len(CORNER_OUTPUTS)] = cx
            Dc[j :: len(CORNER_OUTPUTS)] = du
        C = np.vstack(rows_C + [Cc])
        D = np.vstack(rows_D + [Dc])
        require_finite({"state matrix": A, "input matrix": B}, f"state space of {self.label or 'the vehicle'}")
        return A, B, C, D

    # ------------------------------------------------------------ energy
    def energy_stored(self, x: np.ndarray, x_g: np.ndarray) -> np.ndarray:
        """Stored energy [J] ``½ q̇ᵀ M q̇ + ½ sᵀ (diag(k_s) + K_arb) s + ½ Σ k_t (x_g − z_u)²`` of states ``x``
        (``(..., 2n)``) on roads ``x_g`` (``(..., m)``); the inerter's energy is in ``M`` (theory §9.1)."""
        x = np.asarray(x, float)
        n = len(self.dofs)
        q, v = x[..., :n], x[..., n:]
        G, U, r = self.stroke_map(), self.wheel_map(), self.corner_rates()
        s = q @ G.T
        d = np.asarray(x_g, float) - q @ U.T
        Ks = np.diag(r["k_s"]) + self.anti_roll_stiffness()
        M = self.mass_matrix()
        return 0.5 * (
            np.einsum("...i,ij,...j->...", v, M, v)
            + np.einsum("...i,ij,...j->...", s, Ks, s)
            + np.sum(r["k_t"] * d**2, axis=-1)
        )


def _symmetric(m: np.ndarray) -> np.ndarray:
    """``(m + mᵀ) / 2``: the congruence products ``Gᵀ D G`` are symmetric up to rounding; make them exactly so."""
    return 0.5 * (m + m.T)
