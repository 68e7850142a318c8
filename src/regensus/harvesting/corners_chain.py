"""The averaged harvesting chain at every corner of a vehicle: road to battery on 1, 2 or 4 corners (theory §3.6).

The body on its corners is :mod:`regensus.mechanics.corners`' layout (the quarter car is the one-corner vehicle);
each corner carries study A's EMD with its own averaged chain (rectifier, buck-boost, store; theory §3.2), its
own parameter vector, state, controller and store. One fixed midpoint step advances everything together, as
:func:`~regensus.harvesting.averaged.run_averaged` does for the quarter car, with the same pieces:

* at each corner the damper-side stroke rate ``r ṡ`` (``r`` the motion ratio) turns the rotor at ``ω = G r ṡ``;
  :func:`~regensus.harvesting.averaged.chain_rates` gives the chain's rates and torque, and
  :func:`~regensus.harvesting.switched.screw_force` the screw's force ``Q`` on the stroke;
* the suspension's force at the damper ``F_d = k_s r s + c_s r ṡ − Q + F_f`` (``F_f`` the mechanism's friction,
  :func:`~regensus.harvesting.switched.mechanism_friction`) acts at the wheel as ``scale · r · F_d`` (the half
  car's axle corner is two corners, ``scale`` 2), the tire's load ``scale (k_t (x_g − z_u) + c_t (ẋ_g − ż_u))``;
* the body's and wheels' accelerations are :func:`~regensus.mechanics.corners.generalised_accelerations`.

The controller of each corner runs once per step (:func:`~regensus.harvesting.averaged.controller_step`) on a
constant reference or a semi-active law evaluated on that corner's damper-side body-point and wheel velocities
(:func:`~regensus.harvesting.averaged.law_reference`; skyhook reads the body above the corner).

Each corner's record and ledger are one EMD's (at the damper: its stroke, rate and force are ``r`` times the
wheel's); a half car's axle corner holds two, so its powers and energies are twice its chain's. Each corner's
ledger closes from the screw's shaft to the store; the vehicle's ledger closes from the road work under every
wheel through the body's, wheels', springs', bars' and tires' stored energy, every loss and every chain to the
stores.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numba
import numpy as np

from regensus.checks import require_residual
from regensus.errors import ParameterError, SettingsError
from regensus.harvesting import averaged as av
from regensus.harvesting import guards
from regensus.harvesting import switched as sw
from regensus.harvesting.drives import road_samples
from regensus.harvesting.layout import (
    FINGERPRINT,
    N_AV_CTRL,
    N_AV_STATE,
    N_LEDGER,
    N_LIM,
    N_POWER,
    N_REC,
    N_ROW_SUM,
    N_STATE,
    AvCtrl,
    AvState,
    Ledger,
    Param,
    Power,
    SwState,
    drop_stale_kernels,
)
from regensus.harvesting.references import CallableDamping, ConstantDamping, law_of, parse_control
from regensus.harvesting.result import HarvestResult, build_result
from regensus.mechanics.corners import CornerLayout, corner_layout, generalised_accelerations
from regensus.mechanics.quarter_car import QuarterCar
from regensus.parameters.electrical import ElectricalParameters
from regensus.progress import progress_bar
from regensus.roads.base import Road

#: the vehicle's averaged chain costs about this per step and corner [ns] (generic_sedan_chain, full car, ISO C at
#: 20 m/s, 2-core VM, numba 0.68: 0.25 µs), for the progress bar's estimate
NS_PER_CORNER_STEP = 250.0


# --------------------------------------------------------------------------------------------- kernel
#: :func:`~regensus.mechanics.corners.generalised_accelerations` itself, inlined into the step (called, it made the
#: one-corner step three times slower: 0.21 s against 0.065 s for li2019_rig, ISO C at 20 m/s, 10 s)
_accelerations = numba.njit(cache=True, inline="always")(generalised_accelerations.py_func)


@numba.njit(cache=True, inline="always")
def _damper_motion(yc, q, qd, G, B, n_body, i, r):
    """Write corner ``i``'s damper-side motion into the chain state's mechanical slots: body point ``r z_b``,
    wheel ``r z_u`` and their rates (``x_u − x_s`` is the damper's stroke ``r s``)."""
    zb = 0.0
    zbd = 0.0
    for j in range(n_body):
        zb += B[i, j] * q[j]
        zbd += B[i, j] * qd[j]
    yc[AvState.x_s] = r * zb
    yc[AvState.v_s] = r * zbd
    yc[AvState.x_u] = r * q[n_body + i]
    yc[AvState.v_u] = r * qd[n_body + i]


@numba.njit(cache=True, fastmath=True, inline="always")
def _rates(
    Ps,
    ys,
    q,
    qd,
    t,
    g0,
    slope,
    t0,
    duty,
    ccm,
    dys,
    pws,
    s,
    f_susp,
    f_tire,
    work,
    qdd,
    Minv,
    G,
    B,
    K_arb,
    n_body,
    ratio,
    scale,
    light,
):
    """Every corner's chain rates and powers, the suspension's and tires' forces, and ``q̈`` (theory §3.6).

    ``light``: only the generator's torque and power from the state's ``I_dc`` (the first stage of a step whose DC
    side is implicit: its rates there are not used), not the chain's rates."""
    nc = s.size
    for i in range(nc):
        P = Ps[i]
        y = ys[i]
        r = ratio[i]
        sc = scale[i]
        si = 0.0
        sdi = 0.0
        for j in range(q.size):
            si += G[i, j] * q[j]
            sdi += G[i, j] * qd[j]
        s[i] = si
        rel = r * si
        v_rel = r * sdi
        omega = P[Param.G] * v_rel
        pw = pws[i]
        if light:
            torque, p_gen = av.generator_torque(P, y[AvState.I_dc], omega)
        else:
            torque, p_gen = av.chain_rates(P, y, omega, duty[i], dys[i], pw, ccm[i])
        Qf, p_screw = sw.screw_force(P, torque, p_gen)
        dys[i, AvState.theta_m] = omega
        cs = P[Param.c_s]
        f_d = P[Param.k_s] * rel + cs * v_rel - Qf
        f_fric = 0.0
        if sw.has_friction(P):
            f_fric = sw.mechanism_friction(P, v_rel)
            f_d += f_fric
        f_susp[i] = sc * r * f_d
        zu = q[n_body + i]
        zud = qd[n_body + i]
        xg = g0[i] + slope[i] * (t - t0)
        ct = P[Param.c_t]
        ft = P[Param.k_t] * (xg - zu) + ct * (slope[i] - zud)  # one wheel's
        f_tire[i] = sc * ft
        pw[Power.road_work] = ft * slope[i]
        pw[Power.screw_loss] = p_screw
        pw[Power.damper_cs] = cs * v_rel * v_rel
        pw[Power.tire_ct] = ct * (slope[i] - zud) * (slope[i] - zud)
        pw[Power.force_em] = Qf
        pw[Power.friction] = f_fric * v_rel
        pw[Power.force_fric] = f_fric
    _accelerations(Minv, G, K_arb, n_body, s, f_susp, f_tire, work, qdd)
    for i in range(nc):
        r = ratio[i]
        ab = 0.0
        for j in range(n_body):
            ab += B[i, j] * qdd[j]
        pws[i, Power.a_s] = r * ab
        pws[i, Power.a_rel] = r * (qdd[n_body + i] - ab)


@numba.njit(cache=True, fastmath=True)
def run_corners(
    Ps,
    ys,
    ctrls,
    laws,
    q,
    qd,
    t,
    n_steps,
    g,
    E,
    rec,
    lrec,
    row0,
    h,
    rec_every,
    Minv,
    G,
    B,
    K_arb,
    n_body,
    ratio,
    scale,
    implicit=False,
    shared=False,
):
    """Advance the body on its corners and every corner's averaged chain ``n_steps`` midpoint steps of ``h`` [s].

    ``Ps`` (n_c, n_P) the corners' parameter vectors; ``ys`` (n_c, N_AV_STATE) their chain states (the mechanical
    slots hold the damper-side motion, rewritten from ``q``, ``q̇`` each step); ``ctrls`` (n_c, N_AV_CTRL); ``laws``
    (n_c, N_LAW) each corner's law vector (a constant reference: the ``constant`` law with ``c_min = c_max = C``);
    ``q``, ``qd`` (n,) the generalised coordinates and rates; ``g`` (n_steps + 1, n_c) the road under each wheel
    at the step boundaries [m]; ``E`` (n_c, N_LEDGER) each corner's ledger (one EMD's); ``rec`` (n_c, rows, N_REC)
    and ``lrec`` (n_c, rows or 1, N_LIM) as :func:`~regensus.harvesting.averaged.run_averaged`, this call's first
    row ``row0`` (its first step begins a row); ``Minv``, ``G``
    (the stroke map), ``B`` (the body-point map), ``K_arb``, ``n_body`` the layout's; ``ratio``, ``scale`` (n_c,).
    Returns the new time.
    """
    nc = Ps.shape[0]
    n = q.size
    dys = np.zeros((nc, N_AV_STATE))
    ym = np.zeros((nc, N_AV_STATE))
    pws = np.zeros((nc, N_POWER))
    acc = np.zeros((nc, N_ROW_SUM))
    lim = np.zeros((nc, N_LIM))
    lim_acc = np.zeros((nc, N_LIM))
    s = np.zeros(nc)
    f_susp = np.zeros(nc)
    f_tire = np.zeros(nc)
    work = np.zeros(n)
    qdd = np.zeros(n)
    qdd2 = np.zeros(n)
    qm = np.zeros(n)
    qdm = np.zeros(n)
    duty = np.zeros(nc)
    ccm = np.zeros(nc, dtype=np.bool_)
    slope = np.zeros(nc)
    e_store = np.zeros(nc)
    f_store = np.zeros(nc)
    limits = np.zeros(nc, dtype=np.bool_)
    i_share = np.zeros(nc)
    c_tot = 0.0
    for i in range(nc):
        c_tot += scale[i] * Ps[i, Param.C_out]
    tau_sh = Ps[0, Param.R_bat] * c_tot
    e_sh = math.exp(-h / tau_sh)
    f_sh = tau_sh / h * (1.0 - e_sh)
    for i in range(nc):
        pws[i, Power.dcm] = ctrls[i, AvCtrl.dcm]
        tau = Ps[i, Param.R_bat] * Ps[i, Param.C_out]
        e_store[i] = math.exp(-h / tau)
        f_store[i] = tau / h * (1.0 - e_store[i])
        limits[i] = sw.has_limits(Ps[i])
    row = row0 - 1
    for kp in range(n_steps):
        new_row = kp % rec_every == 0
        if new_row:
            row += 1
        for i in range(nc):
            P = Ps[i]
            y = ys[i]
            _damper_motion(y, q, qd, G, B, n_body, i, ratio[i])
            omega = P[Param.G] * (y[AvState.v_u] - y[AvState.v_s])
            theta = P[Param.G] * (y[AvState.x_u] - y[AvState.x_s])
            ctrl = ctrls[i]
            t_meas = ctrl[AvCtrl.t_meas]
            law = laws[i]
            if law[av.LAW_CODE] == 0.0 and law[av.LAW_C_MIN] == law[av.LAW_C_MAX]:
                c_now = law[av.LAW_G1]  # a constant reference (the constant law would give the same)
            else:
                c_now = av.law_reference(
                    law, int(law[av.LAW_CODE]), int(law[av.LAW_N_UPDATE]), y[AvState.v_s], y[AvState.v_u]
                )
            duty[i], t_ref = av.controller_step(P, y, ctrl, omega, c_now, t_meas, h, limits[i], lim[i])
            if new_row:
                sw.record_start(
                    rec[i, row],
                    t,
                    y,
                    omega,
                    theta,
                    y[AvState.v_dc],
                    y[AvState.i_L],
                    y[AvState.v_out],
                    y[AvState.q_store],
                    duty[i],
                    t_ref,
                    t_meas,
                    g[kp, i],
                )
                acc[i, :] = 0.0
            slope[i] = (g[kp + 1, i] - g[kp, i]) / h
            ccm[i] = pws[i, Power.dcm] < 0.5
        _rates(
            Ps,
            ys,
            q,
            qd,
            t,
            g[kp],
            slope,
            t,
            duty,
            ccm,
            dys,
            pws,
            s,
            f_susp,
            f_tire,
            work,
            qdd,
            Minv,
            G,
            B,
            K_arb,
            n_body,
            ratio,
            scale,
            implicit,
        )
        for j in range(n):
            qm[j] = q[j] + 0.5 * h * qd[j]
            qdm[j] = qd[j] + 0.5 * h * qdd[j]
        for i in range(nc):
            av.half_step(ys[i], dys[i], ym[i], h)
            _damper_motion(ym[i], qm, qdm, G, B, n_body, i, ratio[i])
            if implicit:  # the DC side by the implicit midpoint rule at the mechanics' midpoint speed
                omega_m = Ps[i, Param.G] * (ym[i, AvState.v_u] - ym[i, AvState.v_s])
                av.implicit_half_step(Ps[i], ys[i], ym[i], omega_m, duty[i], ccm[i], h)
        _rates(
            Ps,
            ym,
            qm,
            qdm,
            t + 0.5 * h,
            g[kp],
            slope,
            t,
            duty,
            ccm,
            dys,
            pws,
            s,
            f_susp,
            f_tire,
            work,
            qdd2,
            Minv,
            G,
            B,
            K_arb,
            n_body,
            ratio,
            scale,
            False,
        )
        for j in range(n):
            q[j] += h * qdm[j]
            qd[j] += h * qdd2[j]
        if shared:  # one store: the diode currents summed into the node of every C_out (theory §3.6)
            i_tot = 0.0
            for i in range(nc):
                av.dc_full_step(ys[i], dys[i], h, pws[i])
                i_tot += scale[i] * pws[i, Power.i_diode]
            v_old = ys[0, AvState.v_out]
            v_new, i_sh, voc = av.shared_store_step(Ps[0], v_old, i_tot, ys[0, AvState.q_store], e_sh, f_sh)
            q_new = ys[0, AvState.q_store] + i_sh * h
            u_bat = voc + Ps[0, Param.R_bat] * i_sh
            for i in range(nc):
                # each EMD's current into the battery: its diode current less what charges its C_out
                i_share[i] = pws[i, Power.i_diode] - Ps[i, Param.C_out] * (v_new - v_old) / h
                ys[i, AvState.v_out] = v_new
                ys[i, AvState.q_store] = q_new
                pws[i, Power.store_resistance] = Ps[0, Param.R_bat] * i_sh * i_share[i]
                pws[i, Power.store] = voc * i_share[i]
                pws[i, Power.p_out] = u_bat * i_share[i]
        for i in range(nc):
            pw = pws[i]
            if shared:
                i_bat = i_share[i]
            else:
                i_bat = av.full_step(Ps[i], ys[i], dys[i], pw, h, e_store[i], f_store[i])
            ctrls[i, AvCtrl.t_meas] = pw[Power.torque_act]
            ctrls[i, AvCtrl.dcm] = pw[Power.dcm]
            laws[i, av.LAW_A_S] = pw[Power.a_s]
            av.accumulate(E[i], acc[i], pw, ym[i], i_bat, h)
            if limits[i]:
                for k in range(N_LIM):
                    lim_acc[i, k] += lim[i, k]
        t += h
        if kp % rec_every == rec_every - 1 or kp == n_steps - 1:
            inv = 1.0 / (kp % rec_every + 1)
            for i in range(nc):
                av.close_row(rec[i, row], acc[i], inv)
                if limits[i]:
                    for k in range(N_LIM):
                        lrec[i, row, k] = lim_acc[i, k] * inv
                        lim_acc[i, k] = 0.0
    for i in range(nc):
        _damper_motion(ys[i], q, qd, G, B, n_body, i, ratio[i])
    return t


#: the slot layouts' fingerprint with the sources this module's kernels inline (the averaged module's step pieces,
#: mechanics.corners' accelerations): numba keys this module's cache on its own file only
KERNEL_PRINT = FINGERPRINT ^ zlib.crc32(
    Path(av.__file__).read_bytes() + Path(generalised_accelerations.py_func.__code__.co_filename).read_bytes()
)


@numba.njit(cache=True)
def _compiled_layout():
    """The fingerprint this module's cached kernels were compiled with."""
    return KERNEL_PRINT


def check_kernel_cache() -> bool:
    """Drop this module's cached kernels if they may predate the current layouts or step pieces (once per
    process; :func:`~regensus.harvesting.layout.drop_stale_kernels`)."""
    return drop_stale_kernels(globals(), _compiled_layout, KERNEL_PRINT)


# --------------------------------------------------------------------------------------------- result
@dataclass(frozen=True)
class VehicleChainResult:
    """The averaged chain at every corner of a vehicle (theory §3.6).

    ``corners`` maps each corner to its chain's :class:`~regensus.harvesting.result.HarvestResult` (one EMD's, at
    its damper; its ledger closes from the screw's shaft to the store). ``emds`` counts the EMDs a corner stands
    for (2 on the half car's axles, else 1): the totals count each. ``ledger`` is the vehicle's (road work under
    every wheel to the stores, through the mechanical and electrical stored energy and every loss) [J].
    """

    label: str
    model: str  #: "quarter", "half" or "full"
    corners: dict[str, HarvestResult]
    emds: dict[str, int]
    ledger: dict[str, float]
    duration_s: float
    step_s: float
    description: str = ""

    def _total(self, name: str) -> float:
        return float(sum(self.emds[c] * getattr(r, name) for c, r in self.corners.items()))

    @property
    def power_in_w(self) -> float:
        """Σ the generators' mean power ``P_M`` over the window [W] (every EMD)."""
        return self._total("power_in_w")

    @property
    def power_out_w(self) -> float:
        """Σ the mean ``u_bat i_bat`` at the stores' terminals [W]."""
        return self._total("power_out_w")

    @property
    def power_stored_w(self) -> float:
        """Σ the mean power into the stores' open-circuit voltage ``V_oc i_bat`` [W]: the power at the battery."""
        return self._total("power_stored_w")

    @property
    def efficiency_dcdc(self) -> float:
        """``Σ P_out / Σ P_in`` [-] (0 when nothing is generated)."""
        p = self.power_in_w
        return self.power_out_w / p if p > 0 else 0.0

    @property
    def efficiency_system(self) -> float:
        """``Σ P_out / Σ (P_in / η_screw)`` [-]: the stores' terminals over the screws' shaft power (each corner's
        ``η_sys = η_screw η_DC/DC``, theory §3.4)."""
        shaft = sum(self.emds[c] * r.power_in_w / r.eta_screw for c, r in self.corners.items())
        return self.power_out_w / shaft if shaft > 0 else 0.0

    @property
    def energy_stored_j(self) -> float:
        """Σ the energy into the stores' open-circuit voltage over the whole run [J] (ledger row ``store``)."""
        return float(self.ledger["store"])

    def corner_energy_stored_j(self) -> dict[str, float]:
        """Each corner's energy into its store over the run [J] (``emds`` times one chain's)."""
        return {c: self.emds[c] * float(r.ledger["store"]) for c, r in self.corners.items()}

    def summary(self) -> dict[str, Any]:
        """Totals (``power_in_w``, ``power_out_w``, ``power_stored_w``, ``efficiency_dcdc``, ``efficiency_system``,
        ``energy_stored_j``, ``energy_residual_j``, ``energy_relative_residual``, ``energy``: the vehicle's ledger)
        and ``corners``: each corner's chain summary (:meth:`HarvestResult.summary`, one EMD's) with ``emds``.

        Raises
        ------
        ResultCheckError
            If a corner's window is not in steady state, or a value is not finite.
        """
        failing = [(r, r.steady) for r in self.corners.values() if r.steady is not None and not r.steady.ok]
        if failing:  # the advice that covers every corner: the longest run one asks for (a rear wheel meets a bump
            # later by the wheelbase delay, so the front's advice alone is not enough), a stated fix first
            def need(pair):
                d = pair[1].min_duration_s
                return (bool(pair[1].fix) or not math.isfinite(d), d if math.isfinite(d) else 0.0)

            worst, steady = max(failing, key=need)
            raise guards.window_refusal(worst.check_what or "harvesting chain (averaged)", steady)
        corners = {c: {**r.summary(), "emds": self.emds[c]} for c, r in self.corners.items()}
        return {
            "model": self.model,
            "power_in_w": self.power_in_w,
            "power_out_w": self.power_out_w,
            "power_stored_w": self.power_stored_w,
            "efficiency_dcdc": self.efficiency_dcdc,
            "efficiency_system": self.efficiency_system,
            "energy_stored_j": self.energy_stored_j,
            "energy_residual_j": self.ledger["residual"],
            "energy_relative_residual": self.ledger["relative_residual"],
            "energy": dict(self.ledger),
            "step_s": self.step_s,
            "fidelity": "averaged",
            "corners": corners,
        }


# --------------------------------------------------------------------------------------------- inputs
@dataclass(frozen=True, eq=False)
class CornerRoads(Road):
    """The road under each wheel on a time grid [s], linear between the samples (a route's profile or speed-trace
    segment, as :func:`~regensus.mechanics.vehicle_time.corner_roads` gives it).

    ``time_s`` (N,) increasing from 0, ``heights_m`` (N, n_c) in the vehicle's corner order [m].
    """

    time_s: np.ndarray
    heights_m: np.ndarray
    label: str = "road under each wheel"

    def __post_init__(self):
        t = np.asarray(self.time_s, float)
        x = np.asarray(self.heights_m, float)
        if x.ndim == 1:
            x = x[:, None]
        if t.ndim != 1 or t.size < 2 or x.shape[0] != t.size or not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
            raise SettingsError("CornerRoads needs time_s (N,) and heights_m (N, n_c), N >= 2, finite")
        if np.any(np.diff(t) <= 0):
            raise SettingsError("CornerRoads' time_s must be strictly increasing")
        object.__setattr__(self, "time_s", t - t[0])
        object.__setattr__(self, "heights_m", x)

    def sample_corners(self, t) -> np.ndarray:
        """(len(t), n_c) heights at ``t`` [s] (held at the ends)."""
        t = np.asarray(t, float)
        return np.column_stack(
            [np.interp(t, self.time_s, self.heights_m[:, j]) for j in range(self.heights_m.shape[1])]
        )

    def sample(self, t) -> np.ndarray:
        """The first corner's height at ``t`` [s] (the Road interface)."""
        return np.interp(np.asarray(t, float), self.time_s, self.heights_m[:, 0])

    def describe(self) -> str:
        return f"{self.label} ({self.time_s.size} samples over {self.time_s[-1]:.4g} s)"


#: the store's parameters the corners must agree on to share one store
SHARED_STORE_FIELDS = ("store", "V_oc", "R_bat", "Q_bat", "SOC_0", "ocv_soc", "ocv_v", "soc_max", "I_charge_max")


def _check_shared_store(els: list, names: tuple[str, ...]) -> None:
    """One store for every corner: a battery, with the same store parameters at every corner."""
    for el, c in zip(els, names):
        if isinstance(el, ElectricalParameters) and el.store != "battery":
            raise SettingsError(
                f"store='shared' takes a battery, and corner {c}'s store is a {el.store}: use store='corner'"
            )
    first = els[0]
    for el, c in zip(els[1:], names[1:]):
        if not isinstance(el, ElectricalParameters) or not isinstance(first, ElectricalParameters):
            continue
        diff = [k for k in SHARED_STORE_FIELDS if getattr(el, k) != getattr(first, k)]
        if diff:
            raise SettingsError(
                f"store='shared' is one battery, and corner {c}'s {', '.join(diff)} differ from corner {names[0]}'s: "
                "give every corner the same store, or use store='corner'"
            )


def _per_corner(value, corners: tuple[str, ...], what: str) -> list:
    """``value`` for every corner, or a mapping of every corner's name to its own (no corner missing or extra)."""
    if isinstance(value, Mapping):
        keys = [str(k) for k in value]
        if keys and not set(keys) & set(corners):
            raise SettingsError(
                f"{what} is one for every corner or a mapping of the corners ({', '.join(corners)}) to one each; got "
                f"a mapping of {', '.join(keys[:3])}{', …' if len(keys) > 3 else ''}"
            )
        extra = sorted(set(keys) - set(corners))
        missing = [c for c in corners if c not in keys]
        if extra or missing:
            bad = f"unknown corner(s) {', '.join(extra)}" if extra else f"no {what} for {', '.join(missing)}"
            raise SettingsError(f"{what} per corner: {bad}; the corners are {', '.join(corners)}")
        return [value[c] for c in corners]
    return [value] * len(corners)


def _control(spec, electrical: ElectricalParameters, lead: float):
    """A corner's control: ``constant:C`` or a semi-active law, as a string or a reference object."""
    if isinstance(spec, str):
        from regensus.harvesting.references import chain_machine

        spec = parse_control(spec, chain_machine(electrical, lead))
    if isinstance(spec, ConstantDamping) or law_of(spec) is not None:
        return spec
    raise SettingsError(
        "the chain at a vehicle's corners takes a constant reference or a semi-active law (constant:C, skyhook:C, "
        "groundhook:C, hybrid:C_SKY:C_GND, add:C_MAX, max-harvest), got "
        f"{spec.describe() if hasattr(spec, 'describe') else guards.kind_of(spec)}: run a piecewise reference, a "
        "fixed duty or a callable on the quarter car (simulate_harvester)"
    )


def _law_vector(control, h: float) -> np.ndarray:
    """The kernel's law vector: a law's, or the constant law holding ``C`` (``c_min = c_max = C``)."""
    law = law_of(control)
    if law is not None:
        assert isinstance(control, CallableDamping)
        return av.law_vector(law, int(round(control.update_period_s / h)))
    v = np.zeros(av.N_LAW)
    v[av.LAW_CODE] = 0.0  # the constant law (LAW_CODES["constant"])
    v[av.LAW_G1] = v[av.LAW_G2] = v[av.LAW_C_MIN] = v[av.LAW_C_MAX] = float(control.c_eq)
    v[av.LAW_N_UPDATE] = 1.0
    return v


def _roads(system, road, tracks, t_b: np.ndarray, h: float) -> tuple[np.ndarray, float | None]:
    """The road under each corner at the step boundaries (n + 1, n_c) [m], and the excitation period [s]."""
    from regensus.mechanics.vehicle import Vehicle
    from regensus.mechanics.vehicle_time import corner_roads
    from regensus.roads.iso8608 import ISO8608Road
    from regensus.roads.two_track import as_two_track, check_tracks

    if tracks is not None:
        tracks = check_tracks(tracks)
        if not isinstance(system, Vehicle):
            raise SettingsError(
                "tracks (the coherence of the left and right tracks) is not read by a quarter car (one "
                "track): drop tracks"
            )
        if not isinstance(road, ISO8608Road):
            raise SettingsError(
                "tracks is read for an ISO 8608 road only (a two-track road has its own coherence, a profile its "
                "columns, a road in time drives every wheel in phase): drop tracks"
            )
        road = as_two_track(road, tracks)
    if isinstance(road, CornerRoads):
        if road.heights_m.shape[1] != len(corner_layout(system).corners):
            raise SettingsError(
                f"CornerRoads has {road.heights_m.shape[1]} column(s), the vehicle "
                f"{len(corner_layout(system).corners)} corners"
            )
        return np.ascontiguousarray(road.sample_corners(t_b)), None
    fmax = getattr(road, "max_frequency", None)
    if fmax is not None and fmax > 0.05 / h:
        raise SettingsError(f"the road has content up to {fmax:g} Hz: use a step below {0.05 / fmax:.3g} s")
    dom = getattr(road, "dominant_frequency", None)
    period = 1.0 / dom if dom else None
    if isinstance(system, Vehicle):
        return np.ascontiguousarray(corner_roads(system, road, t_b), dtype=float), period
    return np.ascontiguousarray(np.asarray(road_samples(road, t_b), float)[:, None]), period


def _static_state(lay: CornerLayout, ks_wheel: np.ndarray, kt_wheel: np.ndarray, g0: np.ndarray) -> np.ndarray:
    """``q`` at rest in static equilibrium on the road heights ``g0`` under the wheels (from the static
    equilibrium on a level road)."""
    G = lay.stroke_map
    n = lay.n_dofs
    U = np.zeros((lay.n_corners, n))
    U[:, lay.n_body :] = np.eye(lay.n_corners)
    K = G.T @ (np.diag(ks_wheel) + lay.anti_roll) @ G + U.T @ np.diag(kt_wheel) @ U
    return np.linalg.solve(K, U.T @ (kt_wheel * g0))


def _mechanical_energy(lay, ks_wheel, kt_wheel, q, qd, xg) -> float:
    """The body's, wheels' and inerters' kinetic and the springs', bars' and tires' potential energy [J]."""
    s = lay.stroke_map @ q
    zu = q[lay.n_body :]
    e = 0.5 * float(qd @ lay.mass @ qd) + 0.5 * float(s @ ((np.diag(ks_wheel) + lay.anti_roll) @ s))
    return e + 0.5 * float(np.sum(kt_wheel * (xg - zu) ** 2))


#: the ledger rows of a corner that are mechanical (the vehicle's ledger closes them in total)
MECHANICAL_ROWS = ("road_work", "damper_cs", "tire_ct", "friction")


# --------------------------------------------------------------------------------------------- run
def simulate_vehicle_chain(
    vehicle,
    road,
    duration_s: float,
    *,
    control,
    electrical: ElectricalParameters | Mapping[str, ElectricalParameters] | None = None,
    tracks: str | None = None,
    step_s: float | None = None,
    record_every_s: float = 1e-3,
    progress: bool = False,
    circuit: str = "explicit",
    store: str = "corner",
) -> VehicleChainResult:
    """The averaged harvesting chain at every corner of a vehicle, road to battery (theory §3.6).

    Parameters
    ----------
    vehicle : Vehicle or QuarterCar
        A full car (corners ``fl, fr, rl, rr``), a half car (``f, r``, each two EMDs) or a quarter car (the
        one-corner vehicle, ``qc``). Each corner's damper is linear but for the mechanism's friction (``F_c``,
        ``c_fric``); its c_e is not read (the control gives the damping).
    road : Road
        As :func:`~regensus.mechanics.vehicle_time.corner_roads` (a road in space: the rear axle delayed by the
        wheelbase; in time: every wheel in phase).
    duration_s : float
        Run length [s].
    control : str, reference, or mapping of corner -> either
        ``constant:C`` or a semi-active law (``skyhook:C``, ``groundhook:C``, ``hybrid:C_SKY:C_GND``,
        ``add:C_MAX``, ``max-harvest``; gains at the damper [N·s/m]), or its reference object
        (:class:`~regensus.harvesting.references.ConstantDamping`, :func:`~regensus.harvesting.references.law_control`);
        one for every corner, or a mapping giving each corner its own. A law reads the body point above its corner.
    electrical : ElectricalParameters or mapping of corner -> ElectricalParameters, optional
        Each corner's chain; default the vehicle's (``Vehicle.from_preset("generic_sedan_chain")``).
    tracks : {"isotropic", "identical", "independent"}, optional
        The coherence of an :class:`~regensus.roads.ISO8608Road`'s left and right tracks (default identical, as
        :func:`~regensus.mechanics.vehicle_time.corner_roads`); refused for other roads and the quarter car.
    step_s : float, optional
        The midpoint step [s], as :func:`~regensus.harvesting.chain.simulate_averaged` (default 0.2 ms, 20 µs under
        a law, shortened for the fastest corner's circuit).
    record_every_s : float, default 1e-3
        Each corner's record spacing [s].
    progress : bool, default False
        A progress bar for runs estimated above 2 s of compute.
    circuit : {"explicit", "implicit"}, default "explicit"
        How the DC side (``I_dc``, ``v_dc``, ``ī_L``) is stepped (theory §3.6): ``"explicit"`` by the quarter car's
        explicit midpoint rule (its step bound by the circuit's fastest mode, 33 µs for li2019_rig's C_in; the
        one-corner vehicle reproduces :func:`~regensus.harvesting.chain.simulate_averaged` to rounding);
        ``"implicit"`` by the implicit midpoint rule (A-stable: 0.2 ms, 20 µs under a law, shortened only for the
        stroke's and the store's modes and to resolve the L_s–C_in resonance), about 5x faster, within 1 % of the
        converged explicit run where the converter stays clear of the DCM/CCM boundary; on it (a generator
        barely above the bridge's drops: ISO A at 1–3 m/s) its ledger misses up to 30 % and the run refuses
        itself (ResultCheckError). Refused (:data:`IMPLICIT_CIRCUIT_VALIDATED`): on class D at 20 m/s it stores
        13 % less than the explicit rule with a closing ledger.

    store : {"corner", "shared"}, default "corner"
        One store per corner (each EMD's own battery), or one battery every corner charges (theory §3.6): the
        converters' outputs join at one node (``Σ C_out``) behind the battery's ``R_bat``, so each corner's
        converter sees the others' current; the store's parameters (``V_oc``, ``R_bat``, ``Q_bat``, ``SOC_0``,
        the OCV table) are the corners' (equal at every corner); a battery only. Each corner's ledger then ends
        at its share of the battery's current (its diode current less what charges its ``C_out``).

    Returns
    -------
    VehicleChainResult

    Raises
    ------
    SettingsError, ParameterError
        In one line, for inputs of the wrong type or out of range (naming the corner where one is at fault).
    ResultCheckError
        When a corner's chain or the vehicle's ledger fails its check (as the quarter car's chain).

    Warns
    -----
    PlausibilityWarning
        The quarter car's chain's warnings, each naming its corner.
    """
    from regensus.harvesting import chain as ch
    from regensus.mechanics.vehicle import Vehicle

    if not isinstance(vehicle, Vehicle | QuarterCar):
        raise ParameterError(
            f"vehicle must be a Vehicle or a QuarterCar, got {guards.kind_of(vehicle)}; build one with "
            "Vehicle.from_preset('generic_sedan_chain')"
        )
    lay = corner_layout(vehicle)
    names = lay.corners
    if electrical is None:
        electrical = getattr(vehicle, "electrical", None)
        if electrical is None:
            raise ParameterError(
                f"{vehicle.label or 'the vehicle'} has no harvesting chain: give electrical=ElectricalParameters "
                "(electrical_parameters('li2019_rig')), or use a preset with one (generic_sedan_chain)"
            )
    els = _per_corner(electrical, names, "electrical")
    ch.refuse_event_before_run(_event_ends(vehicle, lay, road))
    if store == "shared":
        _check_shared_store(els, names)
    from regensus.harvesting.drives import ConstantSpeed
    from regensus.roads.iso8608 import ISOBandRoad

    if not isinstance(road, Road | ConstantSpeed):
        raise SettingsError(f"road must be a Road (regensus.roads), got {guards.kind_of(road)}")
    duration = guards.as_real(duration_s, "duration", "s")
    if not (math.isfinite(duration) and duration > 0):
        raise SettingsError(f"duration must be finite and > 0 s, got {duration_s}")
    if isinstance(road, ConstantSpeed):
        raise SettingsError(
            "a vehicle runs on a road: the dynamometer (ConstantSpeed) drives one chain alone, "
            "simulate_harvester(None, electrical, ConstantSpeed(ω), …)"
        )
    if not isinstance(progress, bool):
        raise SettingsError(f"progress must be True or False, got {guards.kind_of(progress)}")
    if not (isinstance(circuit, str) and circuit in ("implicit", "explicit")):
        raise SettingsError(f"circuit must be 'implicit' or 'explicit', got {circuit!r}")
    implicit = circuit == "implicit"
    if implicit and not IMPLICIT_CIRCUIT_VALIDATED:
        raise SettingsError(IMPLICIT_CIRCUIT_REFUSAL)
    if not (isinstance(store, str) and store in ("corner", "shared")):
        raise SettingsError(f"store must be 'corner' (one per corner) or 'shared' (one for the vehicle), got {store!r}")
    shared = store == "shared"
    specs = _per_corner(control, names, "control")
    cars: list[QuarterCar] = []
    leads: list[float] = []
    controls: list[Any] = []
    modes: list[guards.Modes] = []
    keys: list[tuple] = []
    for i, c in enumerate(names):
        where = f"corner {c}: " if lay.n_corners > 1 else ""
        try:
            car = QuarterCar(lay.params[i], f"{vehicle.label} {c}".strip())
            el = els[i]
            if not isinstance(el, ElectricalParameters):
                raise ParameterError(
                    "electrical must be ElectricalParameters (electrical_parameters('li2019_rig')), got "
                    f"{guards.kind_of(el)}"
                )
            lead = car.params.lead
            if lead is None:
                raise SettingsError("the corner's EMD needs the ball-screw lead (lead_f, lead_r, m/rev)")
            ctl = _control(specs[i], el, lead)
            duration, checked = ch._check_inputs(car, el, road, ctl, duration_s, None)
            assert checked is not None  # a road run: the lead is the corner's
            lead = checked
            zero = ch.zero_reference_refusal(el, ctl, duration) if isinstance(road, ISOBandRoad) else None
            if zero is not None:  # a two-track ISO road is random too (the quarter car's check sees ISO8608Road)
                raise SettingsError(zero)
        except (SettingsError, ParameterError) as e:
            raise type(e)(f"{where}{e}") from None
        cars.append(car)
        leads.append(float(lead))
        controls.append(ctl)
        key = (el, car.params, lead)  # identical corners (left and right) share their modes
        same = next((j for j in range(i) if keys[j] == key), None)
        keys.append(key)
        modes.append(
            modes[same] if same is not None else guards.fastest_modes(el, car, lead, None, None, "averaged", None)
        )
    laws = any(law_of(ctl) is not None for ctl in controls)
    step_s, record_every_s = ch.averaged_steps(step_s, laws, record_every_s, duration)
    h = min(guards.averaged_step(step_s, m.explicit_part() if implicit else m, duration) for m in modes)
    n = int(round(duration / h))
    if n < 2:
        raise SettingsError(f"the run must span at least two steps of {h:g} s")
    if n > guards.MAX_AVERAGED_STEPS:
        raise SettingsError(
            f"{duration:g} s is {n:.3g} averaged steps of {h:g} s, more than {guards.MAX_AVERAGED_STEPS:.0e}: "
            f"shorten the run (at most {guards.MAX_AVERAGED_STEPS * h:g} s)"
        )
    nc = lay.n_corners
    rec_every = max(int(round(record_every_s / h)), 1)
    n_rows = -(-n // rec_every)
    guards.check_resources(
        n * nc, n_rows * nc, f"a vehicle chain run of {duration:g} s", "shorten the run or record less often"
    )
    av.check_kernel_cache()
    check_kernel_cache()
    t_b = np.arange(n + 1) * h
    g, period = _roads(vehicle, road, tracks, t_b, h)
    del t_b
    Pv = [ch.param_vector(cars[i], els[i], leads[i], None, controls[i], 2, None) for i in range(nc)]
    Ps = np.zeros((nc, max(p.size for p in Pv)))
    for i, p in enumerate(Pv):
        Ps[i, : p.size] = p
    ks_wheel = np.array([lay.scale[i] * lay.ratio[i] ** 2 * Ps[i, Param.k_s] for i in range(nc)])
    kt_wheel = np.array([lay.scale[i] * Ps[i, Param.k_t] for i in range(nc)])
    q = _static_state(lay, ks_wheel, kt_wheel, g[0])
    qd = np.zeros(lay.n_dofs)
    q0, qd0 = q.copy(), qd.copy()
    ys = np.zeros((nc, N_AV_STATE))
    for i in range(nc):
        ys[i, AvState.v_out] = els[i].V_oc
        _damper_motion(ys[i], q, qd, lay.stroke_map, lay.body_point_map, lay.n_body, i, float(lay.ratio[i]))
    ys0 = ys.copy()
    ctrls = np.zeros((nc, N_AV_CTRL))
    law_vecs = np.ascontiguousarray(np.array([_law_vector(ctl, h) for ctl in controls]))
    E = np.zeros((nc, N_LEDGER))
    rec = np.zeros((nc, n_rows, N_REC))
    lrec = np.zeros((nc, n_rows if any(ch.has_limits(el) for el in els) else 1, N_LIM))
    B = np.ascontiguousarray(lay.body_point_map)
    Gm = np.ascontiguousarray(lay.stroke_map)
    edges = ch.progress_blocks(n, nc * NS_PER_CORNER_STEP * 1e-9, progress, rec_every)
    t = 0.0
    label = f"vehicle chain: {duration:g} s ({n} steps, {nc} corners)"
    with progress_bar(len(edges) - 1, label, len(edges) > 2) as advance:
        for a, b in zip(edges[:-1], edges[1:]):
            t = run_corners(
                Ps,
                ys,
                ctrls,
                law_vecs,
                q,
                qd,
                t,
                b - a,
                g[a : b + 1],
                E,
                rec,
                lrec,
                a // rec_every,
                h,
                rec_every,
                lay.mass_inv,
                Gm,
                B,
                lay.anti_roll,
                lay.n_body,
                lay.ratio,
                lay.scale,
                implicit,
                shared,
            )
            advance()
    return _results(
        _CornersRun(
            vehicle,
            lay,
            road,
            cars,
            els,
            leads,
            controls,
            modes,
            Ps,
            ys0,
            ys,
            E,
            rec,
            lrec,
            q0,
            qd0,
            q,
            qd,
            g,
            ks_wheel,
            kt_wheel,
            h,
            rec_every,
            period,
            duration,
            implicit,
        )
    )


def _event_ends(vehicle, lay: CornerLayout, road) -> list[float | None]:
    """The end [s] of a single road event (a bump or pothole) under each corner: the front's, and the rear's
    later by the wheelbase delay on a road given in space (:func:`~regensus.mechanics.vehicle_time.wheelbase_delay`);
    None for every corner on any other road."""
    from regensus.harvesting import chain as ch
    from regensus.mechanics.vehicle_time import wheelbase_delay

    end = ch.event_end(road)
    if end is None:
        return [None] * lay.n_corners
    delay = wheelbase_delay(vehicle, road) if lay.n_corners > 1 else None
    return [end + (delay if delay is not None and c.startswith("r") else 0.0) for c in lay.corners]


#: Whether ``circuit="implicit"`` may run. It may not: on ISO 8608 class D at 20 m/s (generic_sedan_chain,
#: 10 s) it stores 592 W against 681 W explicit and 883 W at 30 m/s against 871 W, its DC link peaking at 340 V
#: against 110 V, while its ledger closes (5e-4), so no check of the run catches it; within 1 % on class C at 20 m/s.
#: Its tests and bench set this to True to keep its numerics measured (theory §3.6).
IMPLICIT_CIRCUIT_VALIDATED = False
IMPLICIT_CIRCUIT_REFUSAL = (
    "circuit='implicit' is not validated: on ISO class D at 20 m/s it stores 13 % less than the explicit DC side "
    "while its ledger closes (theory §3.6); use circuit='explicit' (the default)"
)


@dataclass(frozen=True, eq=False)
class _CornersRun:
    """One run of :func:`run_corners`: the vehicle, each corner's pieces, the states at the start and the end, the
    ledgers and records (what :func:`_results` checks and packs)."""

    vehicle: Any  #: the Vehicle or QuarterCar
    lay: CornerLayout  #: its corner layout
    road: Any  #: the road
    cars: list[QuarterCar]  #: each corner's quarter car
    els: list[ElectricalParameters]  #: each corner's chain
    leads: list[float]  #: each corner's lead [m/rev]
    controls: list[Any]  #: each corner's reference
    modes: list[guards.Modes]  #: each corner's fastest modes
    Ps: np.ndarray  #: (n_c, n_P) the kernel's parameter vectors
    ys0: np.ndarray  #: (n_c, N_AV_STATE) the chains' states at the start
    ys: np.ndarray  #: the same at the end
    E: np.ndarray  #: (n_c, N_LEDGER) each corner's ledger [J]
    rec: np.ndarray  #: (n_c, rows, N_REC) the records
    lrec: np.ndarray  #: (n_c, rows or 1, N_LIM) the limits' records
    q0: np.ndarray  #: the generalised coordinates at the start
    qd0: np.ndarray  #: their rates at the start
    q: np.ndarray  #: the coordinates at the end
    qd: np.ndarray  #: their rates at the end
    g: np.ndarray  #: (n + 1, n_c) the road under each wheel at the steps [m]
    ks_wheel: np.ndarray  #: (n_c,) the springs at the wheel [N/m]
    kt_wheel: np.ndarray  #: (n_c,) the tires [N/m]
    h: float  #: the step [s]
    rec_every: int  #: steps per record row
    period: float | None  #: the excitation's period [s] or None
    duration: float  #: the run's length [s]
    implicit: bool  #: the DC side stepped implicitly


def _results(run: _CornersRun) -> VehicleChainResult:
    """Each corner's checked :class:`HarvestResult` and the vehicle's ledger (checked against the chain's bound)."""
    from regensus.harvesting import chain as ch

    vehicle, lay, road, cars, els, leads, controls, modes = (
        run.vehicle,
        run.lay,
        run.road,
        run.cars,
        run.els,
        run.leads,
        run.controls,
        run.modes,
    )
    Ps, ys0, ys, E, rec, lrec, q0, qd0, q, qd, g = (
        run.Ps,
        run.ys0,
        run.ys,
        run.E,
        run.rec,
        run.lrec,
        run.q0,
        run.qd0,
        run.q,
        run.qd,
        run.g,
    )
    ks_wheel, kt_wheel, h, rec_every, period, duration = (
        run.ks_wheel,
        run.kt_wheel,
        run.h,
        run.rec_every,
        run.period,
        run.duration,
    )
    from regensus.roads.iso8608 import ISOBandRoad

    random_road = isinstance(road, ISOBandRoad)
    ends = _event_ends(vehicle, lay, road)
    out: dict[str, HarvestResult] = {}
    emds = {c: int(round(lay.scale[i])) for i, c in enumerate(lay.corners)}
    for i, c in enumerate(lay.corners):
        el = els[i]
        e_chain = E[i].copy()
        for row in MECHANICAL_ROWS:  # closed in the vehicle's ledger: the corner's closes from the shaft
            e_chain[Ledger[row]] = 0.0
        ysw, ysw0 = np.zeros(N_STATE), np.zeros(N_STATE)
        for dst, src in ((ysw, ys[i]), (ysw0, ys0[i])):
            for name in ("x_s", "v_s", "x_u", "v_u", "v_dc", "i_L", "v_out"):
                dst[SwState[name]] = src[AvState[name]]
        extra = el.L_s * (ys[i, AvState.I_dc] ** 2 - ys0[i, AvState.I_dc] ** 2)
        desc = f"{road.describe()}; {controls[i].describe()} (averaged, corner {c})"
        r = build_result(
            "averaged",
            Ps[i],
            ysw0,
            ysw,
            e_chain,
            rec[i],
            el,
            None,
            duration,
            h * rec_every,
            period,
            desc,
            extra_stored=extra,
        )
        for row in MECHANICAL_ROWS:
            r.ledger[row] = float(E[i, Ledger[row]])
        where = f" at corner {c}" if lay.n_corners > 1 else ""
        lr = lrec[i] if lrec.shape[1] > 1 else lrec[i, :1]
        out[c] = ch._self_check(
            r,
            rec[i],
            lr,
            "averaged",
            el,
            cars[i],
            leads[i],
            controls[i],
            None,
            modes[i],
            ys[i],
            E[i],
            h,
            h * rec_every,
            period,
            duration,
            random_road=random_road,
            where=where,
            event_end=ends[i],
            implicit_circuit=run.implicit,
        )
    # the vehicle's ledger: every EMD counted
    w = lay.scale
    led = {k: float(np.sum(w * E[:, Ledger[k]])) for k in (m.name for m in Ledger)}
    e_mech = _mechanical_energy(lay, ks_wheel, kt_wheel, q, qd, g[-1]) - _mechanical_energy(
        lay, ks_wheel, kt_wheel, q0, qd0, g[0]
    )
    e_el = float(sum(emds[c] * out[c].ledger["stored_change"] for c in lay.corners))
    losses = sum(
        led[k]
        for k in (
            "damper_cs",
            "tire_ct",
            "screw_loss",
            "copper",
            "rectifier_diodes",
            "switch",
            "inductor",
            "freewheel_diode",
            "store_resistance",
            "friction",
        )
    )
    led["mechanical_stored_change"] = e_mech
    led["electrical_stored_change"] = e_el
    led["stored_change"] = e_mech + e_el
    led["residual"] = led["road_work"] - led["stored_change"] - losses - led["store"]
    scale = max(abs(led["road_work"]), abs(led["stored_change"]), losses + abs(led["store"]), 1e-300)
    led["relative_residual"] = abs(led["residual"]) / scale
    what = f"harvesting chain at every corner of {vehicle.label or 'the vehicle'} (averaged, {duration:.4g} s)"
    require_residual(led["relative_residual"], guards.AVERAGED_LEDGER_BOUND, what, "use a shorter step_s")
    return VehicleChainResult(
        vehicle.label, lay.model, out, emds, led, duration, h, f"{road.describe()} ({lay.model} car, averaged chain)"
    )


__all__ = ["CornerRoads", "VehicleChainResult", "run_corners", "simulate_vehicle_chain"]
