"""Damping references and converter commands for the harvesting chain (theory §3.3).

The vehicle control unit gives a reference damping ``c_eq_ref`` [N·s/m]:
constant, piecewise constant in time, or any function of the measured
signals (a Python callable, evaluated at ``update_period_s``). A bench test
may instead hold the duty fixed. The controller itself (torque reference
``T_ref = ω c_em_ref``, ``c_em_ref = c_eq_ref (l/2π)²``, PI on
``|T_ref| − |T_act|`` with anti-windup and duty limits) runs inside the
compiled kernel at ``f_ctrl``, see :mod:`regensus.harvesting.switched`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from regensus.errors import SettingsError
from regensus.harvesting.guards import MAX_REFERENCE_DAMPING, as_real, kind_of

#: latest time [s] a piecewise reference may switch at (about 30 years; beyond any run)
MAX_SWITCH_TIME_S = 1e9


def _damping(value, what: str) -> float:
    c = as_real(value, what, "N·s/m")
    if not (math.isfinite(c) and 0 <= c <= MAX_REFERENCE_DAMPING):
        raise SettingsError(
            f"{what} must be finite, >= 0 and <= {MAX_REFERENCE_DAMPING:g} N·s/m (beyond any damper), got {value}"
        )
    return c


@dataclass(frozen=True)
class ConstantDamping:
    """``c_eq_ref`` [N·s/m] held constant, 0 … 1e7."""

    c_eq: float

    def __post_init__(self):
        _damping(self.c_eq, "reference damping")

    def values(self, t: np.ndarray) -> np.ndarray:
        return np.full(np.shape(t), float(self.c_eq))

    def describe(self) -> str:
        return f"constant c_eq_ref = {self.c_eq:g} N·s/m"


@dataclass(frozen=True)
class PiecewiseDamping:
    """``c_eq_ref`` [N·s/m] switching to ``values[i]`` at ``times[i]`` [s] (``times[0]`` = 0)."""

    times: tuple[float, ...]
    c_eq: tuple[float, ...]

    def __post_init__(self):
        if isinstance(self.times, str | bytes) or isinstance(self.c_eq, str | bytes):
            raise SettingsError("piecewise damping takes sequences of numbers: times [s] and c_eq [N·s/m]")
        try:
            times, values = list(self.times), list(self.c_eq)
        except TypeError:
            raise SettingsError("piecewise damping takes sequences of numbers: times [s] and c_eq [N·s/m]") from None
        t = np.array([as_real(x, "a piecewise damping time", "s") for x in times])
        for x in values:
            _damping(x, "a piecewise damping value")
        if not np.all(np.isfinite(t)) or np.any(np.abs(t) > MAX_SWITCH_TIME_S):
            raise SettingsError(
                f"piecewise damping times must be finite and at most {MAX_SWITCH_TIME_S:g} s, got {list(times)}"
            )
        if t.size == 0 or t.size != len(values) or t[0] != 0 or np.any(np.diff(t) <= 0):
            raise SettingsError("piecewise damping needs times starting at 0 and increasing, one value each")
        object.__setattr__(self, "times", tuple(float(x) for x in t))
        object.__setattr__(self, "c_eq", tuple(float(x) for x in values))

    def values(self, t: np.ndarray) -> np.ndarray:
        idx = np.searchsorted(np.asarray(self.times), t, side="right") - 1
        return np.asarray(self.c_eq, float)[np.clip(idx, 0, None)]

    def describe(self) -> str:
        return "piecewise c_eq_ref " + ", ".join(f"{c:g} N·s/m from {t:g} s" for t, c in zip(self.times, self.c_eq))


@dataclass(frozen=True)
class CallableDamping:
    """``c_eq_ref = fn(t, signals)`` [N·s/m], evaluated every ``update_period_s`` [s].

    ``signals`` is a mapping of the latest measured values (names of
    :data:`regensus.harvesting.switched.REC`: ``v_rel`` stroke velocity, ``a_s``
    body acceleration, ``omega``, ``torque_meas`` …).
    """

    fn: Callable[[float, Mapping[str, float]], float]
    update_period_s: float = 1e-3

    def __post_init__(self):
        if not callable(self.fn):
            raise SettingsError(f"the damping callable must be a function fn(t, signals), got {kind_of(self.fn)}")
        u = as_real(self.update_period_s, "the callable's update period", "s")
        if not (math.isfinite(u) and 0 < u <= MAX_SWITCH_TIME_S):
            raise SettingsError(f"the callable's update period must be finite and > 0 s, got {self.update_period_s}")

    def describe(self) -> str:
        return f"callable c_eq_ref ({getattr(self.fn, '__name__', 'function')}, every {self.update_period_s:g} s)"


@dataclass(frozen=True)
class FixedDuty:
    """No damping control: the converter's duty is held at ``duty`` (a generator test bench)."""

    duty: float

    def __post_init__(self):
        d = as_real(self.duty, "duty", "[0, 1)")
        if not (math.isfinite(d) and 0 <= d < 1):
            raise SettingsError(f"duty must be in [0, 1), got {self.duty}")

    def values(self, t: np.ndarray) -> np.ndarray:
        return np.zeros(np.shape(t))

    def describe(self) -> str:
        return f"fixed duty {self.duty:g}"


Control = ConstantDamping | PiecewiseDamping | CallableDamping | FixedDuty


class LawReference:
    """``fn(t, signals)`` of a semi-active damping law (:mod:`regensus.mechanics.control_laws`) for
    :class:`CallableDamping`: the law's ``c`` from the measured body and wheel velocities ``v_s``, ``v_u`` and body
    acceleration ``a_s`` (theory §10.8)."""

    def __init__(self, law):
        self.law = law
        self.__name__ = law.describe()

    def __call__(self, t: float, signals: Mapping[str, float]) -> float:
        return float(self.law.damping(signals["v_s"], signals["v_u"], signals["a_s"]))


def law_control(law, update_period_s: float = 1e-3) -> CallableDamping:
    """The chain's damping reference from a semi-active law, updated every ``update_period_s`` [s] from the
    latest measured signals (both fidelities: the switched one calls the law on its last record row, the
    averaged one runs its compiled twin in the kernel on the same signals of its last step, theory §10.8).

    A law whose ``c_max`` exceeds the reference's range (:data:`MAX_REFERENCE_DAMPING`) is refused at once (it was
    refused mid-run, at the first update that reached it)."""
    c_max = getattr(law, "c_max", None)
    if isinstance(c_max, float) and c_max > MAX_REFERENCE_DAMPING:
        raise SettingsError(
            f"{law.describe()} may ask for up to {c_max:g} N·s/m, above the chain's reference range of "
            f"{MAX_REFERENCE_DAMPING:g} N·s/m: lower its c_max (--c-max, or add's gain) to at most "
            f"{MAX_REFERENCE_DAMPING:g}"
        )
    return CallableDamping(LawReference(law), update_period_s)


def law_of(control):
    """The semi-active :class:`~regensus.mechanics.control_laws.DampingLaw` of a :func:`law_control` reference,
    or None for any other control (a constant, piecewise or fixed-duty one, or an arbitrary callable)."""
    if isinstance(control, CallableDamping) and isinstance(control.fn, LawReference):
        return control.fn.law
    return None


def chain_machine(electrical, lead: float | None):
    """The :class:`~regensus.mechanics.control_laws.Machine` of the chain's PMSM behind its diode bridge, through
    the ball screw of lead ``lead`` [m/rev]: ``c_sc = 3 κ K_e² / (2 r_s + 2 R_d) (2π/lead)²`` (theory §10.10;
    diode thresholds, the inductance, C_in and the converter's losses neglected)."""
    from regensus.mechanics.control_laws import pmsm_machine

    if lead is None:
        raise SettingsError("max-harvest needs the ball-screw lead to convert the PMSM's damping: set lead (m/rev)")
    return pmsm_machine(electrical.K_e, electrical.r_s, lead, electrical.R_d)


def parse_control(spec: str, machine=None, bounds: tuple[float, float] | None = None) -> Control:
    """Damping reference or fixed duty from its command-line form.

    Parameters
    ----------
    spec : str
        ``constant:C`` (``C`` in N·s/m, 0 … 1e7), ``piecewise:T0:C0,T1:C1,…`` (finite times [s]
        from 0, increasing; damping [N·s/m]), ``fixed-duty:D`` (duty [-] in [0, 1)), or a semi-active law
        ``skyhook:C_SKY``, ``groundhook:C_GND``, ``hybrid:C_SKY:C_GND``, ``add:C_MAX`` (gains [N·s/m]; the
        reference is updated every 1 ms from the measured motion, both fidelities), or ``max-harvest``
        (the constant matched damping ``c_sc / 2`` of ``machine``, theory §10.10).
        NaN and infinite values are refused.
    machine : regensus.mechanics.control_laws.Machine, optional
        The machine whose matched damping ``max-harvest`` takes (:func:`chain_machine`); required for it.
    bounds : (float, float), optional
        ``(c_min, c_max)`` [N·s/m] the ``max-harvest`` damping is clipped to; default ``(0, 1e4)``.

    Returns
    -------
    ConstantDamping, PiecewiseDamping, FixedDuty, or CallableDamping (a law)

    Raises
    ------
    SettingsError
        For a form that cannot be read or a value out of range, and ``max-harvest`` without a ``machine``.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §3.3.
    """
    if not isinstance(spec, str):
        raise SettingsError(f"a control spec is a string such as 'constant:1000', got {kind_of(spec)}")
    kind, _, rest = spec.strip().partition(":")
    kind = kind.lower()
    try:
        if kind == "constant":
            value = float(rest)
        elif kind == "fixed-duty":
            value = float(rest)
        elif kind == "piecewise":
            pairs = [p.split(":") for p in rest.split(",") if p]
            times, values = tuple(float(a) for a, _ in pairs), tuple(float(b) for _, b in pairs)
    except (TypeError, ValueError):
        kind = "bad"
    if kind == "constant":
        return ConstantDamping(value)
    if kind == "fixed-duty":
        return FixedDuty(value)
    if kind == "piecewise":
        return PiecewiseDamping(times, values)
    from regensus.mechanics.control_laws import HARVEST_LAW, LAWS, max_harvest_law, parse_law

    if kind in LAWS and kind != "constant":
        return law_control(parse_law(spec))
    if kind == HARVEST_LAW:
        if rest.strip():
            raise SettingsError(f"{HARVEST_LAW} takes no gains (its damping is the machine's matched one): drop ':…'")
        if machine is None:
            raise SettingsError(
                f"{HARVEST_LAW} needs the chain's machine (its K_e, r_s, R_d and the ball-screw lead) for its "
                "matched damping c_sc/2: run it on a preset with an electrical chain, or give constant:C_EQ"
            )
        return ConstantDamping(max_harvest_law(machine, *(bounds or (0.0, 1e4))).gains[0])
    raise SettingsError(
        f"cannot read control '{spec}': use constant:C_EQ, piecewise:0:C0,T1:C1, fixed-duty:D, or a semi-active "
        "law skyhook:C_SKY, groundhook:C_GND, hybrid:C_SKY:C_GND, add:C_MAX, max-harvest"
    )
