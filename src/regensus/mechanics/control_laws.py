"""Semi-active damping laws: the damping coefficient a controller asks of the damper (theory §10.8).

Each law maps the measured motion — body velocity ``v_s``, wheel velocity ``v_u``,
body acceleration ``a_s`` [SI] — to a damping coefficient ``c`` [N·s/m] in
``[c_min, c_max]``. The damper's force on the body is ``F = c ṡ`` with the stroke
velocity ``ṡ = v_u − v_s`` (positive in compression, as SWS): with ``c ≥ 0`` the
force always has the sign of the stroke velocity, so the damper only brakes — the
passivity of semi-active hardware — whatever the law asks for. A law that wants a
force of the other sign gets ``c_min``.

* **skyhook** ``c_sky``: the body force of a damper to the sky, ``F = −c_sky v_s``:
  ``c = −c_sky v_s / ṡ`` where that is ≥ 0, else ``c_min`` (Karnopp 1974);
* **groundhook** ``c_gnd``: the wheel force of a damper to the ground, ``−F = −c_gnd v_u``:
  ``c = c_gnd v_u / ṡ`` where ≥ 0, else ``c_min``;
* **hybrid** ``c_sky, c_gnd``: the sum of both wanted forces, ``F = −c_sky v_s + c_gnd v_u``;
* **add** (acceleration-driven damping, Savaresi et al. 2005) ``c_max``: ``c_max`` when
  ``a_s ṡ < 0`` (the damper then brakes the body's acceleration), else ``c_min``;
* **constant** ``c``: ``c`` at all times;
* **max-harvest** (no gains): the constant ``c_match = c_sc / 2`` that draws the most electrical power from a
  machine with winding resistance at a given stroke velocity (matched load), clipped to ``[c_min, c_max]``.
  ``c_sc`` is the machine's short-circuit damping (:class:`Machine`); the law is a ``constant`` law once the
  machine is known (:func:`max_harvest_law`), so the compiled integrator needs no code of its own.

Every law is a pure, vectorised function of arrays (any broadcastable shape), used by
the harvesting chain's controller and by post-processing; the compiled integrator's
copy (:func:`regensus.mechanics.nonlinear_kernel.law_damping`) is tested equal to it
bit for bit.

References
----------
.. [1] D. Karnopp, M. J. Crosby, R. A. Harwood, "Vibration control using semi-active force
   generators", *Journal of Engineering for Industry* 96(2) (1974).
.. [2] S. M. Savaresi, E. Silani, S. Bittanti, "Acceleration-Driven-Damper (ADD): an optimal
   control algorithm for comfort-oriented semiactive suspensions", *Journal of Dynamic
   Systems, Measurement, and Control* 127(2) (2005).
.. [3] regensus theory manual, docs/theory.md §10.8, §10.10 (max-harvest).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from regensus.errors import SettingsError

#: the laws and the gains each takes (in the order of the CLI form ``law:G1:G2``)
LAWS: dict[str, tuple[str, ...]] = {
    "constant": ("c",),
    "skyhook": ("c_sky",),
    "groundhook": ("c_gnd",),
    "hybrid": ("c_sky", "c_gnd"),
    "add": ("c_max",),
}
#: largest gain or damping accepted [N·s/m] (a rigid link, as the parameters' bound)
MAX_GAIN_NS_M = 1e8
#: stroke velocity [m/s] below which the stroke is taken as at rest (the ratio −c_sky v_s / ṡ is then not formed)
REST_STROKE_VELOCITY = 1e-9
#: default upper bound of a law's damping [N·s/m]
DEFAULT_C_MAX = 1e4


@dataclass(frozen=True)
class DampingLaw:
    """A semi-active damping law and its bounds.

    Parameters
    ----------
    law : {"constant", "skyhook", "groundhook", "hybrid", "add"}
    gains : tuple of float
        The law's gains [N·s/m], in :data:`LAWS` order (``add``: its ``c_max``).
    c_min, c_max : float
        Bounds of the damping the hardware can give [N·s/m], ``0 <= c_min <= c_max``; a ``constant`` law's ``c``
        must lie within them, and an ``add`` law's ``c_max`` is its gain (another value than the default is
        refused).

    Raises
    ------
    SettingsError
        In one line, for an unknown law, gains of the wrong number or type, bounds out of order, a ``constant``
        ``c`` outside the bounds, or an ``add`` law with a ``c_max`` other than its gain (or the default).
    label : str, default ""
        What set the gains (``"max-harvest"`` for :func:`max_harvest_law`); only :meth:`describe` shows it.
    bidirectional : bool, default False
        A bidirectional converter that can also drive the motor: ``c_min`` may then be negative (down to
        ``−c_max``), so the law's force may have the opposite sign of the stroke velocity (active use, the energy
        drawn from the store, theory §10.8). Passive hardware (the default) keeps ``c_min >= 0``.
    """

    law: str
    gains: tuple[float, ...]
    c_min: float = 0.0
    c_max: float = DEFAULT_C_MAX
    label: str = ""  #: what set the gains, e.g. "max-harvest" (shown by :meth:`describe`; no effect on ``c``)
    bidirectional: bool = False  #: a converter that can drive the motor: c_min may be < 0 (active use)

    def __post_init__(self):
        if not isinstance(self.law, str) or self.law not in LAWS:
            raise SettingsError(f"unknown damping law '{self.law}': use one of {', '.join(LAWS)}")
        names = LAWS[self.law]
        if isinstance(self.gains, str) or not isinstance(self.gains, tuple | list | np.ndarray):
            raise SettingsError(
                f"the {self.law} law's gains must be a tuple of {len(names)} number(s) ({', '.join(names)}) [N·s/m], "
                f"got {type(self.gains).__name__}"
            )
        if len(self.gains) != len(names):
            raise SettingsError(f"the {self.law} law takes {len(names)} gain(s) ({', '.join(names)}) [N·s/m]")
        gains = tuple(_gain(g, f"{self.law} {n}") for g, n in zip(self.gains, names))
        object.__setattr__(self, "gains", gains)
        if not isinstance(self.bidirectional, bool | np.bool_):
            raise SettingsError(f"bidirectional must be True or False, got {self.bidirectional!r}")
        object.__setattr__(self, "bidirectional", bool(self.bidirectional))
        hi = _gain(self.c_max, "c_max")
        lo = _number(self.c_min, "c_min")
        if lo < 0.0 and not self.bidirectional:
            raise SettingsError(
                f"c_min = {lo:g} N·s/m < 0 asks the motor to push: passive hardware only brakes; use c_min >= 0, or "
                "on the ideal semi-active car (a preset without an electrical chain) --converter bidirectional"
            )
        lo = -_gain(-lo, "−c_min") if lo < 0.0 else _gain(lo, "c_min")  # bidirectional: c_min down to −c_max
        if self.law == "add":  # its gain is its c_max: a different c_max (other than the default) is refused
            if hi not in (DEFAULT_C_MAX, gains[0]):
                raise SettingsError(
                    f"add:{gains[0]:g} sets the law's c_max itself, but c_max = {hi:g} was given: drop c_max or "
                    "make it equal to the add gain [N·s/m]"
                )
            hi = gains[0]
        if not lo <= hi:
            raise SettingsError(f"c_min = {lo:g} must not exceed c_max = {hi:g} N·s/m")
        if lo < -hi:
            raise SettingsError(f"c_min = {lo:g} N·s/m must not lie below −c_max = {-hi:g} N·s/m")
        if self.law == "constant" and not lo <= gains[0] <= hi:
            raise SettingsError(
                f"constant:{gains[0]:g} lies outside --c-min {lo:g} .. --c-max {hi:g} N·s/m (the law's c_min, c_max) "
                "and would be clipped: widen the bounds or change the damping"
            )
        object.__setattr__(self, "c_min", lo)
        object.__setattr__(self, "c_max", hi)

    def damping(self, v_s, v_u, a_s=0.0) -> np.ndarray:
        """The damping ``c`` [N·s/m] the law asks for, clipped to ``[c_min, c_max]`` (see the module docstring).

        Parameters
        ----------
        v_s, v_u : array_like
            Body and wheel velocity [m/s].
        a_s : array_like, default 0
            Body acceleration [m/s²] (the ``add`` law).

        Returns
        -------
        numpy.ndarray
            ``c`` in ``[c_min, c_max]``, the broadcast shape of the inputs.
        """
        v_s, v_u, a_s = motion_arrays(v_s, v_u, a_s)
        sdot = v_u - v_s
        if self.law == "constant":
            c = np.broadcast_to(self.gains[0], np.broadcast(v_s, v_u).shape).astype(float)
        elif self.law == "add":
            c = np.where(a_s * sdot < 0.0, self.c_max, self.c_min)
        else:
            c_sky = self.gains[0] if self.law in ("skyhook", "hybrid") else 0.0
            c_gnd = self.gains[-1] if self.law in ("groundhook", "hybrid") else 0.0
            wanted = -c_sky * v_s + c_gnd * v_u  # the force on the body the law wants [N]
            moving = np.abs(sdot) > REST_STROKE_VELOCITY
            with np.errstate(divide="ignore", invalid="ignore"):
                c = np.where(moving, wanted / np.where(moving, sdot, 1.0), self.c_min)
        return np.clip(c, self.c_min, self.c_max)

    def describe(self) -> str:
        g = ", ".join(f"{n} = {v:g}" for n, v in zip(LAWS[self.law], self.gains))
        text = f"{self.law} ({g} N·s/m; c in [{self.c_min:g}, {self.c_max:g}] N·s/m"
        text += "; bidirectional converter)" if self.bidirectional else ")"
        return f"{self.label}: {text}" if self.label else text


def motion_arrays(v_s, v_u, a_s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``v_s``, ``v_u``, ``a_s`` as broadcast float arrays; :class:`SettingsError` in one line for values that
    are not numbers, not finite (a NaN would silently give ``c_min``) or not broadcastable."""
    out = []
    for name, x in (("v_s", v_s), ("v_u", v_u), ("a_s", a_s)):
        try:
            a = np.asarray(x, dtype=float)
        except (TypeError, ValueError):
            raise SettingsError(f"{name} must be an array of numbers [SI], got {type(x).__name__}") from None
        if not np.all(np.isfinite(a)):
            raise SettingsError(f"{name} must be finite (no NaN or inf): the law cannot set a damping from it")
        out.append(a)
    try:
        b = np.broadcast_arrays(*out)
    except ValueError:
        shapes = ", ".join(str(a.shape) for a in out)
        raise SettingsError(f"v_s, v_u and a_s must have broadcastable shapes, got {shapes}") from None
    return b[0], b[1], b[2]


def _number(value: Any, what: str) -> float:
    """``value`` as a float; :class:`SettingsError` in one line for a bool or a non-number."""
    if isinstance(value, bool | np.bool_):
        raise SettingsError(f"{what} must be a number [N·s/m], got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise SettingsError(f"{what} must be a number [N·s/m], got {value!r}") from None


def _gain(value: Any, what: str) -> float:
    if isinstance(value, bool | np.bool_):
        raise SettingsError(f"{what} must be a number [N·s/m], got {value!r}")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise SettingsError(f"{what} must be a number [N·s/m], got {value!r}") from None
    if not (math.isfinite(v) and 0.0 <= v <= MAX_GAIN_NS_M):
        raise SettingsError(f"{what} must be in [0, {MAX_GAIN_NS_M:g}] N·s/m, got {v:g}")
    return v


def parse_law(
    spec: str,
    c_min: float = 0.0,
    c_max: float = DEFAULT_C_MAX,
    machine: Machine | None = None,
    bidirectional: bool = False,
) -> DampingLaw:
    """A :class:`DampingLaw` from its command-line form ``skyhook:2500``, ``groundhook:C``,
    ``hybrid:C_SKY:C_GND``, ``add:C_MAX``, ``constant:C`` (gains in N·s/m) or ``max-harvest`` (no gains: the
    matched damping of ``machine``, :func:`max_harvest_law`); :class:`SettingsError` in one line for anything
    else, and for ``max-harvest`` without a ``machine``."""
    if not isinstance(spec, str):
        raise SettingsError(f"a damping law is a string such as 'skyhook:2500', got {type(spec).__name__}")
    name, *parts = spec.strip().split(":")
    name = name.strip().lower()
    if name == HARVEST_LAW:
        if parts:
            raise SettingsError(f"{HARVEST_LAW} takes no gains (its damping is the machine's matched one): drop ':…'")
        return max_harvest_law(machine, c_min, c_max, bidirectional)
    if name not in LAWS:
        raise SettingsError(
            f"cannot read the damping law '{spec[:60]}': use skyhook:C_SKY, groundhook:C_GND, hybrid:C_SKY:C_GND, "
            "add:C_MAX, constant:C (N·s/m) or max-harvest"
        )
    gains = tuple(_gain(g, f"{name} gain '{g[:20]}'") for g in parts)
    if name == "add" and len(gains) == 1:  # add:C_MAX: its gain is its c_max (the caller refuses a different one)
        c_max = gains[0]
    return DampingLaw(name, gains, c_min, c_max, bidirectional=bidirectional)


#: the command-line name of the harvest-maximising law (a ``constant`` law once its machine is known)
HARVEST_LAW = "max-harvest"
#: mean over an electrical period of sin²(θ + π/3 − kπ/3) on its 60° sectors: the ripple factor of a three-phase
#: bridge's squared line-to-line back-EMF, ½ + 3√3/(4π) (theory §3.1, :func:`regensus.harvesting.pmsm.resistive_load_damping`)
BRIDGE_RIPPLE_MEAN = 0.5 + 3.0 * math.sqrt(3.0) / (4.0 * math.pi)
#: quarter-car presets without an electrical table whose EMD is that of another preset's electrical chain: study
#: A's car and rig share one ball screw and motor (lead 0.016 m, J_M, J_S; li2019_rig's notes), so the car's
#: machine is the PMSM of li2019_rig's [electrical] table (tested: the two presets' lead, J_M, J_S are equal)
MACHINE_OF_PRESET: dict[str, str] = {"li2019_car": "li2019_rig", "li2019_car_semiactive": "li2019_rig"}


@dataclass(frozen=True)
class Machine:
    """An EMD's machine seen from the stroke: its short-circuit damping and where that comes from (theory §10.10).

    A machine of back-EMF ``e = k ṡ`` and loop resistance ``R`` on a load ``R_L`` damps the stroke with
    ``c = k² / (R + R_L)``: ``c_sc = k² / R`` on a short circuit, and the load takes the share
    ``R_L / (R + R_L) = 1 − c / c_sc`` of the absorbed power ``c ṡ²`` (inductance neglected).

    Parameters
    ----------
    c_sc : float
        Short-circuit damping [N·s/m], > 0.
    source : str
        Where ``c_sc`` comes from (shown in results).
    """

    c_sc: float
    source: str

    def __post_init__(self):
        c = _gain(self.c_sc, "the machine's short-circuit damping c_sc")
        if c <= 0.0:
            raise SettingsError("the machine's short-circuit damping c_sc must be > 0 N·s/m")
        object.__setattr__(self, "c_sc", c)

    @property
    def c_match(self) -> float:
        """Matched-load damping ``c_sc / 2`` [N·s/m]: the load resistance equals the loop resistance."""
        return 0.5 * self.c_sc

    def electrical_power(self, c, stroke_velocity) -> np.ndarray:
        """Electrical power delivered to the load [W] at damping ``c`` [N·s/m] and stroke velocity [m/s]:
        ``c ṡ² (1 − c / c_sc)``; negative where ``c > c_sc`` (a damping beyond the short circuit needs a negative
        load: a converter driving current from the store)."""
        c = np.asarray(c, dtype=float)
        return c * np.asarray(stroke_velocity, dtype=float) ** 2 * (1.0 - c / self.c_sc)


def linear_motor_machine(k_e: float, k_f: float, R_int: float) -> Machine:
    """:class:`Machine` of a linear motor: ``c_sc = k_e k_f / R_int`` [N·s/m] (theory §1.2 with ``R_load = 0``).

    Parameters
    ----------
    k_e : float
        Back-EMF constant [V·s/m].
    k_f : float
        Force constant [N/A].
    R_int : float
        Winding resistance [Ω], > 0.
    """
    return Machine(k_e * k_f / R_int, f"linear motor k_e k_f / R_int = {k_e:g}·{k_f:g}/{R_int:g}")


def pmsm_machine(K_e: float, r_s: float, lead: float, R_d: float = 0.0) -> Machine:
    """:class:`Machine` of a three-phase PMSM behind a diode bridge, through a ball screw (theory §3.1, §10.10).

    Two phases conduct at a time: the loop resistance is ``2 r_s + 2 R_d`` and the rotary damping on a DC load
    ``R_L`` averages ``3 κ K_e² / (2 r_s + 2 R_d + R_L)`` over an electrical period (``κ`` =
    :data:`BRIDGE_RIPPLE_MEAN`), so ``c_sc = 3 κ K_e² / (2 r_s + 2 R_d) · (2π / lead)²`` [N·s/m].
    Diode thresholds and the inductance are neglected.

    Parameters
    ----------
    K_e : float
        Phase back-EMF peak per mechanical rad/s [V·s/rad].
    r_s : float
        Stator resistance per phase [Ω].
    lead : float
        Ball-screw lead [m/rev].
    R_d : float, default 0
        Diode slope resistance [Ω].
    """
    loop = 2.0 * r_s + 2.0 * R_d
    c_sc = 3.0 * BRIDGE_RIPPLE_MEAN * K_e**2 / loop * (2.0 * math.pi / lead) ** 2
    return Machine(c_sc, f"PMSM K_e = {K_e:g} V·s/rad, r_s = {r_s:g} Ω, R_d = {R_d:g} Ω through lead {lead:g} m")


def machine_of(params: Any, electrical: Any = None, where: str = "") -> Machine | None:
    """The :class:`Machine` of a quarter car's EMD, or None when no machine resistance is known.

    Parameters
    ----------
    params : SuspensionParameters
        The car's parameters: a linear motor (``k_e``, ``k_f``, ``R_int`` all set) is used first.
    electrical : ElectricalParameters, optional
        A PMSM chain (``K_e``, ``r_s``, ``R_d``), converted through ``params.lead``.
    where : str
        Where ``electrical`` comes from (appended to the machine's source).
    """
    if params.k_e is not None and params.k_f is not None and params.R_int is not None:
        return linear_motor_machine(params.k_e, params.k_f, params.R_int)
    if electrical is not None and params.lead is not None:
        m = pmsm_machine(electrical.K_e, electrical.r_s, params.lead, electrical.R_d)
        return Machine(m.c_sc, m.source + (f" ({where})" if where else ""))
    return None


def preset_machine(preset: str, params: Any) -> Machine | None:
    """The :class:`Machine` of a quarter-car preset's EMD with the run's ``params``: its linear motor, else its
    own ``[electrical]`` PMSM, else the PMSM of the preset sharing its EMD (:data:`MACHINE_OF_PRESET`), else None.

    Raises
    ------
    PresetError
        For an unknown preset.
    """
    from regensus.parameters.presets import load_preset

    pr = load_preset(preset)
    if pr.electrical is not None:
        return machine_of(params, pr.electrical, f"{preset} [electrical]")
    other = MACHINE_OF_PRESET.get(preset)
    if other is not None:
        return machine_of(params, load_preset(other).electrical, f"{other} [electrical], the same EMD")
    return machine_of(params)


def max_harvest_law(
    machine: Machine | None, c_min: float = 0.0, c_max: float = DEFAULT_C_MAX, bidirectional: bool = False
) -> DampingLaw:
    """The harvest-maximising law: the constant matched damping ``c_sc / 2`` of ``machine`` clipped to
    ``[c_min, c_max]`` [N·s/m] (theory §10.10), a ``constant`` :class:`DampingLaw` labelled ``max-harvest``.

    Raises
    ------
    SettingsError
        When ``machine`` is None (no winding resistance known, so no matched load), or for bad bounds.
    """
    if machine is None:
        raise SettingsError(
            f"{HARVEST_LAW} needs the machine's winding resistance, and this model gives none (an ideal EMD, or no EMD): give a "
            "linear motor with --set k_e=… --set k_f=… --set R_int=…, or use a preset with an electrical chain"
        )
    if not isinstance(machine, Machine):
        raise SettingsError(f"machine must be a Machine (control_laws.pmsm_machine, …), got {type(machine).__name__}")
    hi = _gain(c_max, "c_max")
    lo = _number(c_min, "c_min")
    if not lo <= hi:
        raise SettingsError(f"c_min = {lo:g} must not exceed c_max = {hi:g} N·s/m")
    # the matched damping is > 0: a bidirectional converter's negative c_min never binds it
    c = min(max(machine.c_match, lo, 0.0), hi)
    note = harvest_clip_note(machine, c)
    if note is not None:
        from regensus.checks import plausibility

        plausibility(note)
    return DampingLaw("constant", (c,), lo, hi, label=HARVEST_LAW, bidirectional=bidirectional)


def harvest_clip_note(machine: Machine, c: float) -> str | None:
    """The warning when ``max-harvest`` runs at ``c`` [N·s/m] instead of the machine's matched damping ``c_sc/2``
    (clipped to the bounds ``c_min``/``c_max``: the run then does not harvest the most), else None."""
    if c == machine.c_match:
        return None
    bound = "c_max" if c < machine.c_match else "c_min"
    return (
        f"{HARVEST_LAW} runs at c = {c:.6g} N·s/m, its {bound}, not at the machine's matched damping c_sc/2 = "
        f"{machine.c_match:.6g} N·s/m: {'raise' if bound == 'c_max' else 'lower'} --{bound.replace('_', '-')} to "
        f"{machine.c_match:.6g} to harvest the most"
    )
