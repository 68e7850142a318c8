"""What a report concludes: which design wins a quantity, when a difference is no difference, and the design
to choose (theory §10.10, "Reading a comparison").

Every report (the study, the vehicle, the laws, the rig and the gallery) compares designs on a few user
quantities: comfort (RMS body acceleration, lower is better), road holding (RMS dynamic tire load, lower),
and the electrical power delivered to the store (higher). Two values count as *no difference* when their
relative difference is below the value's error:

* a spectral (exact) value: the stated :data:`EXACT_VALUE_TOLERANCE` of 1 % (the quadrature error is far
  smaller; 1 % is below what the presets' parameters are known to, so a smaller difference is no reason to
  choose one design over another);
* a value estimated from one random run of length ``T``: twice its standard error (about 95 %), from the
  record length and the signal's statistical bandwidth ``B_e`` (Bendat & Piersol, *Random Data*, §8.2): the
  mean square of a Gaussian signal has the normalised random error ``1 / √(B_e T)``, its RMS half that
  (:func:`rms_relative_error`, :func:`mean_square_relative_error`).

:func:`recommend` then names the design to choose from the quantities, and :func:`winner` names the
winner of one quantity (or "no difference").
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

#: relative difference [-] below which two spectral (exact) values are shown as "no difference"
EXACT_VALUE_TOLERANCE = 0.01
#: standard errors a random-run difference must exceed to count (2: about 95 % for a Gaussian estimate)
ERROR_MULTIPLE = 2.0
#: most designs a recommendation compares the chosen one with one by one (beyond: only the non-dominated ones)
MAX_LISTED = 4
#: what a row shows when no design wins it
NO_DIFFERENCE = "no difference"


def statistical_bandwidth_hz(signal, sample_rate_hz: float, segment_s: float = 4.0) -> float:
    """The statistical bandwidth ``B_e = (∫G df)² / ∫G² df`` [Hz] of a signal (Bendat & Piersol §8.2), its
    one-sided PSD ``G`` by Welch's method (Hann, ``segment_s`` segments, 50 % overlap), the mean removed.

    A white band of width ``B`` gives ``B_e = B``; a narrow-band (lightly damped) response gives about
    ``π f_n ζ`` per mode, so fewer independent averages per second.
    """
    from scipy.signal import welch

    x = np.asarray(signal, dtype=float)
    x = x - np.mean(x)
    n = int(min(len(x), max(16, round(segment_s * sample_rate_hz))))
    f, G = welch(x, fs=sample_rate_hz, nperseg=n)
    df = float(f[1] - f[0]) if len(f) > 1 else sample_rate_hz
    s2 = float(np.sum(G * G) * df)
    if s2 <= 0.0:
        return math.inf  # a constant signal: no random error
    return float((np.sum(G) * df) ** 2 / s2)


def mean_square_relative_error(bandwidth_hz: float, duration_s: float) -> float:
    """Normalised random error ``1 / √(B_e T)`` [-] of a mean-square (or mean-power) estimate over a record of
    ``duration_s`` [s] of a Gaussian signal of statistical bandwidth ``bandwidth_hz`` [Hz]."""
    bt = float(bandwidth_hz) * float(duration_s)
    return 0.0 if math.isinf(bt) else 1.0 / math.sqrt(bt) if bt > 0 else math.inf


def rms_relative_error(bandwidth_hz: float, duration_s: float) -> float:
    """Normalised random error ``1 / (2 √(B_e T))`` [-] of an RMS estimate (half the mean square's)."""
    return 0.5 * mean_square_relative_error(bandwidth_hz, duration_s)


def is_difference(d: float | None, tolerance: float) -> bool:
    """Whether a relative difference ``d`` is more than ``tolerance`` (None: no relative change defined, so
    no difference is claimed)."""
    return d is not None and math.isfinite(d) and abs(d) > tolerance


def _relative(a: float, b: float) -> float:
    """|a − b| relative to the larger magnitude (0 when both are 0)."""
    m = max(abs(a), abs(b))
    return 0.0 if m == 0 else abs(a - b) / m


def winners(values: Sequence[float], direction: int, tolerance: float) -> list[int]:
    """Indices of the designs that win a quantity: the best value and those tied with it within ``tolerance``
    (relative); empty when every design is within it (no difference) or there is no preference
    (``direction`` 0) or fewer than two values."""
    if direction == 0 or len(values) < 2:
        return []
    v = [float(x) for x in values]
    k = int(np.argmax(v) if direction > 0 else np.argmin(v))
    tied = [j for j in range(len(v)) if _relative(v[j], v[k]) <= tolerance]
    return [] if len(tied) == len(v) else tied


def winner(labels: Sequence[str], values: Sequence[float], direction: int, tolerance: float) -> str:
    """The label of the design that wins a quantity, or :data:`NO_DIFFERENCE`.

    ``direction`` +1: higher is better, −1: lower is better (0: no preference, "" returned). The best value
    wins when it beats every other design by more than ``tolerance`` (relative); designs tied with it within
    ``tolerance`` share the row ("A and B"), and when every design is within it there is no difference.
    """
    if direction == 0 or len(values) < 2:
        return ""
    won = winners(values, direction, tolerance)
    if not won:
        return NO_DIFFERENCE
    names = [labels[j] for j in won]
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


@dataclass(frozen=True)
class Criterion:
    """One quantity a design is chosen on: its name in the user's terms, unit, per-design values, which way is
    better (+1 higher, −1 lower) and the relative tolerance below which two values are no difference."""

    name: str
    unit: str
    values: tuple[float, ...]
    direction: int
    tolerance: float = EXACT_VALUE_TOLERANCE
    goal: str = ""  #: what the user gains by a better value ("comfort", "road holding", "harvest"); default the name

    @property
    def aim(self) -> str:
        return self.goal or self.name

    def change(self, a: int, b: int) -> str:
        """ "1.3 % lower RMS body acceleration (1.28 against 1.29 m/s²)": design ``a`` against ``b``."""
        va, vb = self.values[a], self.values[b]
        unit = "" if self.unit in ("", "-", "1") else f" {self.unit}"
        if vb != 0:
            how = f"{abs(va / vb - 1) * 100:.1f} % {'higher' if va > vb else 'lower'} "
        else:
            how = "higher " if va > vb else "lower "
        if self.direction > 0 and vb != 0:
            how = how.replace("higher", "more").replace("lower", "less")
        elif self.direction > 0:
            how = "more " if va > vb else "less "
        return f"{how}{self.name} ({fmt(va)} against {fmt(vb)}{unit})"


def _better(c: Criterion, a: int, b: int) -> int:
    """+1 when design ``a`` beats ``b`` on ``c`` by more than its tolerance, −1 when it loses, 0 else."""
    va, vb = c.values[a], c.values[b]
    if _relative(va, vb) <= c.tolerance:
        return 0
    return 1 if (va - vb) * c.direction > 0 else -1


@dataclass(frozen=True)
class Recommendation:
    """The design to choose (an index into the designs), the designs no other beats in every quantity, and the
    sentence saying why."""

    choice: int
    non_dominated: tuple[int, ...]
    sentence: str


def fmt(v: float) -> str:
    """A number in a sentence: 3 significant digits, no exponent between 1e-3 and 1e5 (704, 80.7, 1.28)."""
    a = abs(v)
    if a == 0:
        return "0"
    if 100 <= a < 1e5:
        return f"{v:.0f}"
    if 1e-3 <= a < 100:
        return f"{v:.3g}"
    return f"{v:.2e}"


def recommend(
    labels: Sequence[str], criteria: Sequence[Criterion], excluded: Sequence[str | None] = ()
) -> Recommendation:
    """The design to choose from ``criteria``, with the reason in words.

    A design is *dominated* when another is no worse in every criterion (within its tolerance) and better in
    one. Designs with a reason in ``excluded`` (e.g. "the wheel leaves the road") are not chosen unless every
    design is excluded. Of the non-dominated rest the choice is the one that wins the most criteria outright
    against the others (ties: the first criterion decides, then the order of ``labels``); the sentence names what
    it gains and what it costs against each other candidate.
    """
    n = len(labels)
    excluded = list(excluded) + [None] * (n - len(excluded))
    pool = [i for i in range(n) if not excluded[i]] or list(range(n))
    nd = [
        i
        for i in pool
        if not any(
            all(_better(c, j, i) >= 0 for c in criteria) and any(_better(c, j, i) > 0 for c in criteria)
            for j in pool
            if j != i
        )
    ]

    def score(i: int) -> tuple:
        wins = sum(1 for c in criteria for j in nd if j != i and _better(c, i, j) > 0)
        first = criteria[0].values[i] * criteria[0].direction if criteria else 0.0
        return (wins, first, -i)

    choice = max(nd, key=score)
    won = [c for c in criteria if all(_better(c, choice, j) >= 0 for j in range(n) if j != choice)]
    head = f"Choose {labels[choice]}"
    if won:
        head += f": it is best or tied in {', '.join(c.aim for c in won)}"
        head += " (every criterion)" if len(won) == len(criteria) else f" ({len(won)} of {len(criteria)} criteria)"
    if excluded[choice]:
        head += f"; but {excluded[choice]}"
    parts = []
    # few designs: against each; many: against the other non-dominated ones (the rest lose to some design anyway)
    against = [j for j in range(n) if j != choice and (n <= MAX_LISTED or j in nd)]
    for j in against:
        gains = [c for c in criteria if _better(c, choice, j) > 0]
        costs = [c for c in criteria if _better(c, choice, j) < 0]
        same = [c for c in criteria if _better(c, choice, j) == 0]
        bits = []
        if gains:
            bits.append("it gains " + "; ".join(f"{c.aim}: {c.change(choice, j)}" for c in gains))
        if costs:
            bits.append("it costs " + "; ".join(f"{c.aim}: {c.change(choice, j)}" for c in costs))
        if same:
            bits.append(
                f"{' and '.join(c.aim for c in same)} {'is' if len(same) == 1 else 'are'} no different (within the error)"
            )
        why = f" (not chosen: {excluded[j]})" if excluded[j] else ""
        alt = ""
        if costs and j in nd and not excluded[j]:
            alt = f"; choose {labels[j]} instead if {' and '.join(c.aim for c in costs)} matter{'s' if len(costs) == 1 else ''} more"
        parts.append(f"Against {labels[j]}{why} " + ", ".join(bits) + alt)
    rest = n - 1 - len(against)
    if rest:
        lifted = sum(1 for j in range(n) if excluded[j] and j != choice and j not in against)
        parts.append(
            f"The other {rest} design{'s are' if rest > 1 else ' is'} no better in any respect than one of these"
            + (f" or lift{'s' if rest == 1 else ''} the wheel ({lifted} of them)" if lifted else "")
        )
    sentence = head + "." + ("".join(f" {p}." for p in parts))
    return Recommendation(choice, tuple(nd), sentence)


def output_direction(name: str) -> int:
    """Which way a result column is better: +1 for a power or efficiency, −1 for a body acceleration, tire load,
    stroke or tire deflection, 0 else."""
    n = name.lower()
    if "power" in n or "efficiency" in n or "energy" in n:
        return +1
    if any(w in n for w in ("acceleration", "tire_load", "stroke", "deflection")):
        return -1
    return 0


def sweep_verdict(df, names: Sequence[str], outputs: Sequence[str]) -> str:
    """What a design sweep concludes: for each output with a preferred direction (:func:`output_direction`),
    the design that is best and its parameters, and the design to choose: the best harvester (the first power or
    efficiency output) among the designs whose comfort and road-holding outputs are within 10 % of their best."""
    import pandas as pd

    def params(i) -> str:
        return ", ".join(f"{n} = {fmt(float(df.at[i, n]))}" for n in names)

    ranked = [o for o in outputs if output_direction(o) and o in df.columns and pd.api.types.is_numeric_dtype(df[o])]
    if not ranked or len(df) == 0:
        return "No output of the sweep has a preferred direction: nothing to choose between."
    best = {o: (df[o].idxmax() if output_direction(o) > 0 else df[o].idxmin()) for o in ranked}
    parts = [f"best {o}: {fmt(float(df.at[best[o], o]))} at {params(best[o])}" for o in ranked]
    gains = [o for o in ranked if output_direction(o) > 0]
    costs = [o for o in ranked if output_direction(o) < 0]
    head = ""
    if gains:
        ok = pd.Series(True, index=df.index)
        for o in costs:
            lo = float(df[o].min())
            ok &= df[o] <= lo + 0.1 * abs(lo)
        pick = df.loc[ok, gains[0]].idxmax() if ok.any() else best[gains[0]]
        head = (
            f"Choose {params(pick)}: the most {gains[0]} ({fmt(float(df.at[pick, gains[0]]))})"
            + (f" of the designs within 10 % of the best {', '.join(costs)}" if costs and ok.any() else "")
            + (f" (no design is within 10 % of the best {', '.join(costs)} at once)" if costs and not ok.any() else "")
            + ". "
        )
    return head + "Per output: " + "; ".join(parts) + "."


__all__ = [
    "ERROR_MULTIPLE",
    "NO_DIFFERENCE",
    "EXACT_VALUE_TOLERANCE",
    "Criterion",
    "Recommendation",
    "is_difference",
    "mean_square_relative_error",
    "output_direction",
    "recommend",
    "sweep_verdict",
    "rms_relative_error",
    "statistical_bandwidth_hz",
    "winner",
    "winners",
]
