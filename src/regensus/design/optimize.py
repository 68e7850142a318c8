"""Damping optimisation (theory §5): weighted goal + particle swarm, and Pareto sets (NSGA-II).

**Single objective** (:func:`optimize_pso`). For a sine road ``z_g = z3 sin ωt``
the harmonic response of theory §4 gives, for every candidate design,

    J = − r1 η² + r2 ⟨z̈_s²⟩ + r3 ⟨(k_t (z_t − z_g))²⟩        (minimised)
    ⟨z̈_s²⟩ = (ω² |z1|)² / 2   [m²/s⁴],   ⟨(k_t (z_t − z_g))²⟩ = (k_t |x2|)² / 2   [N²]

(time averages of sinusoids: amplitude² / 2), subject to

    0 ≤ η ≤ 1,   peak |z̈_s| = ω² |z1| ≤ 4 m/s²,   peak tire load |k_t + jωc_t| |x2| ≤ 3000 N.

**Reading of the signs.** The study states its goal (theory §5) as
``r1 η² + r2 z̈_s² + r3 k_t² (z_t − z_g)²`` without saying whether it is maximised or minimised; a goal that *rewards*
recovery and *penalises* discomfort and tire load must carry opposite signs
on the recovery term and the penalties, so we minimise J with −r1 η². The
goal uses the stiffness part k_t (z_t − z_g) of the tire load as printed; the
peak-load limit uses the whole dynamic load (stiffness and damping parts), the
load a wheel-force sensor would see. The weights are applied to the raw SI
quantities, as printed: with the study's 10 Hz weights the tire-load term
(~10⁴–10⁵ N² × 4.8e4) dominates the recovery term (≤ 7.8e4), so that case is in
effect a road-holding optimisation; give your own weights to rebalance.

The study's two cases are built in (:data:`CASES`): ``wang_1hz`` (body
resonance) and ``wang_10hz`` (wheel hop) on preset ``wang_hybrid``, variable
c_s ∈ [0, 5000] N·s/m. The study (theory §5) gives no road amplitude for them; we
use the bench amplitudes of theory §2: 15 mm at 1 Hz (≤ 7 Hz) and 5 mm at 10 Hz (≥ 8 Hz).

The swarm is pymoo's PSO with theory §5's settings by default (population 100,
learning factors c1 = c2 = 2, inertia w = 0.8, fixed: ``adaptive=False``),
seeded. Constraints are handled by pymoo's feasibility-first comparison.

**Multi-objective** (:func:`pareto_front`): NSGA-II over several design
variables, minimising (−recovered power, RMS body acceleration, RMS tire
load) on a harmonic criterion (mean over given frequencies) or on an ISO 8608
random road; returns the Pareto set as a table and a figure.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from regensus.analysis.harmonic import harmonic_response
from regensus.checks import plausibility, require_finite, require_fraction, require_memory
from regensus.design.variables import (
    as_parameters,
    check_count,
    check_number,
    check_ranges,
    check_seed,
    design_mapping,
    random_road_metrics,
)
from regensus.errors import SettingsError
from regensus.parameters.presets import parameters as preset_parameters
from regensus.parameters.suspension import SuspensionParameters
from regensus.progress import progress_bar

#: largest swarm or NSGA-II population: pymoo's update and non-dominated sort grow with its square
#: (a PSO generation of 1000 particles takes ~0.4 s, of 3000 ~1.5 s)
MAX_POPULATION = 2000
#: most generations of one optimisation
MAX_GENERATIONS = 10_000
#: most goal evaluations (population × generations) of one optimisation (the default is 6000)
MAX_EVALUATIONS = 10**6
#: most points of a brute-force grid (all variables together): about a minute of harmonic solves
MAX_GRID_POINTS = 10**8
#: An optimum within this fraction of a variable's range from a bound is reported as on the bound.
BOUND_TOLERANCE = 1e-3
#: grid points evaluated at once (bounds the memory of :func:`grid_search` to ~50 MB)
GRID_BLOCK = 2**18
#: bytes per design of one vectorised goal evaluation (measured ~190 B with tracemalloc), with margin
_BYTES_PER_DESIGN = 400


def _population(pop_size, n_gen) -> tuple[int, int]:
    pop = check_count("pop_size", pop_size, 2, MAX_POPULATION, "the update grows with the population squared")
    gen = check_count("n_gen", n_gen, 1, MAX_GENERATIONS)
    if pop * gen > MAX_EVALUATIONS:
        raise SettingsError(
            f"pop_size × n_gen = {pop * gen} evaluations is more than {MAX_EVALUATIONS}: "
            "lower the population or the generations"
        )
    return pop, gen


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    def __init__(self, **data) -> None:
        """Validate ``data``; :class:`SettingsError` in one line naming the first bad field."""
        try:
            super().__init__(**data)
        except ValidationError as e:
            err = e.errors()[0]
            loc = ".".join(str(x) for x in err["loc"])
            raise SettingsError(f"goal field '{loc}': {err['msg']}") from None


class HarmonicGoal(_Strict):
    """A weighted single-objective damping problem on a sine road (theory §5).

    J = −r1 η² + r2 ⟨z̈_s²⟩ + r3 ⟨(k_t (z_t − z_g))²⟩ is minimised over
    ``variables`` {name: (low, high)} [SI] subject to the peak limits.
    """

    name: str = "custom"
    preset: str = "wang_hybrid"
    set: dict[str, float | str | None] = Field(default_factory=dict)  #: fixed overrides of the preset
    frequency_hz: float = Field(1.0, gt=0)  #: excitation frequency [Hz]
    amplitude_m: float = Field(0.015, gt=0)  #: road amplitude z3 [m]
    weights: tuple[float, float, float] = (6.3e4, 3.4e4, 0.0)  #: (r1, r2, r3) [1, s⁴/m², 1/N²]
    variables: dict[str, tuple[float, float]] = Field(default_factory=lambda: {"c_s": (0.0, 5000.0)})
    max_body_acceleration_peak: float | None = Field(4.0, gt=0)  #: limit on peak |z̈_s| [m/s²]
    max_tire_load_peak: float | None = Field(3000.0, gt=0)  #: limit on the peak dynamic tire load [N]

    @field_validator("variables")
    @classmethod
    def _vars(cls, v):
        if not v:
            raise ValueError("give at least one design variable, e.g. {c_s = [0, 5000]}")
        for k, (lo, hi) in v.items():
            if not lo < hi:
                raise ValueError(f"bounds of {k} must satisfy low < high, got ({lo}, {hi})")
        return v

    def parameters(self) -> SuspensionParameters:
        """The fixed design: the preset with ``set`` applied; the variables' bounds are checked against it."""
        p = preset_parameters(self.preset, self.set)
        check_ranges(p, self.variables, "bound")
        return p


#: the study's cases (theory §5), road amplitudes from the bench of theory §2
CASES: dict[str, HarmonicGoal] = {
    "wang_1hz": HarmonicGoal(name="wang_1hz", frequency_hz=1.0, amplitude_m=0.015, weights=(6.3e4, 3.4e4, 0.0)),
    "wang_10hz": HarmonicGoal(name="wang_10hz", frequency_hz=10.0, amplitude_m=0.005, weights=(7.8e4, 0.0, 4.8e4)),
}


def make_goal(case: str | None = None, **changes) -> HarmonicGoal:
    """A damping goal: a built-in case or the default, with fields changed.

    Parameters
    ----------
    case : str, optional
        ``"wang_1hz"`` or ``"wang_10hz"`` (:data:`CASES`). Default: the default
        :class:`HarmonicGoal`.
    **changes
        Fields of :class:`HarmonicGoal` to change, e.g. ``frequency_hz`` [Hz],
        ``amplitude_m`` [m], ``weights`` ``(r1, r2, r3)`` [1, s⁴/m², 1/N²],
        ``variables`` ``{name: (low, high)}`` [SI]. ``None`` values are ignored.

    Returns
    -------
    HarmonicGoal
        The validated goal. Its variables' bounds are checked against the preset.

    Raises
    ------
    SettingsError
        For an unknown case or field, or a field value out of range.
    ParameterError
        For an unknown design variable or bound out of the parameter's range.
    PresetError
        For an unknown preset.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §5.
    """
    if case is not None and (not isinstance(case, str) or case not in CASES):
        raise SettingsError(f"unknown case '{case}'; built-in cases: {', '.join(CASES)} (or give weights/variables)")
    base = CASES[case].model_dump() if case else {}
    base.update({k: v for k, v in changes.items() if v is not None})
    goal = HarmonicGoal(**base)  # SettingsError naming the first bad field
    goal.parameters()
    return goal


@dataclass(frozen=True)
class GoalEvaluation:
    """The goal and its terms at ``n`` candidate designs (arrays ``(n,)``)."""

    goal: np.ndarray  #: J [-] (weighted SI terms)
    efficiency: np.ndarray  #: η [-]
    body_acceleration_ms2: np.ndarray  #: ⟨z̈_s²⟩ [m²/s⁴]
    tire_stiffness_load_ms: np.ndarray  #: ⟨(k_t (z_t − z_g))²⟩ [N²]
    body_acceleration_peak: np.ndarray  #: [m/s²]
    tire_load_peak: np.ndarray  #: [N]
    constraints: np.ndarray  #: (n, n_constr) values g ≤ 0 when feasible


def evaluate_goal(goal: HarmonicGoal, X: np.ndarray, params: SuspensionParameters | None = None) -> GoalEvaluation:
    """The goal J and its constraints at candidate designs.

    Parameters
    ----------
    goal : HarmonicGoal
        The damping problem.
    X : array_like
        Candidate designs, shape ``(n, n_var)``, columns in ``goal.variables``
        order [SI].
    params : SuspensionParameters, optional
        The fixed design. Default: ``goal.parameters()``.

    Returns
    -------
    GoalEvaluation
        ``J`` [-], ``η`` [-], the mean squares ``⟨z̈_s²⟩`` [m²/s⁴] and
        ``⟨(k_t x2)²⟩`` [N²], peak body acceleration [m/s²] and tire load [N], and
        the constraints ``(n, n_constr)``. Each is ``(n,)`` unless stated.

    Notes
    -----
    ``J = −r1 η² + r2 ⟨z̈_s²⟩ + r3 ⟨(k_t x2)²⟩`` with ``⟨z̈_s²⟩ = (ω² |z1|)² / 2``
    and ``⟨(k_t x2)²⟩ = (k_t |x2|)² / 2``. The constraints, feasible when ``g ≤ 0``,
    are ``[−η, η − 1, peak |z̈_s| − limit, peak tire load − limit]``. A limit set
    to ``None`` drops its constraint. One vectorised harmonic solve.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §4 (harmonic response), §5 (goal).
    """
    if not isinstance(goal, HarmonicGoal):
        raise SettingsError(f"goal must be a HarmonicGoal (see make_goal), got {type(goal).__name__}")
    p = goal.parameters() if params is None else as_parameters(params, "params")
    try:
        X = np.atleast_2d(np.asarray(X, dtype=float))
    except (TypeError, ValueError):
        raise SettingsError("X must be numbers, shape (n, n_var)") from None
    if X.ndim != 2 or X.shape[1] != len(goal.variables):
        raise SettingsError(f"X must have shape (n, {len(goal.variables)}), one column per variable, got {X.shape}")
    cols = {k: X[:, i] for i, k in enumerate(goal.variables)}
    m = design_mapping(p, cols, validate=False)
    h = harmonic_response(m, goal.frequency_hz, goal.amplitude_m)
    n = X.shape[0]
    bc = lambda a: np.broadcast_to(np.asarray(a, float), (n,))  # noqa: E731
    eta = bc(h.efficiency)
    acc_pk = bc(h.body_acceleration_peak)
    tl_pk = bc(h.tire_load_peak)
    kt = bc(m["k_t"])
    a2 = 0.5 * acc_pk**2
    t2 = 0.5 * (kt * bc(h.tire_deflection_amplitude_m)) ** 2
    r1, r2, r3 = goal.weights
    J = -r1 * eta**2 + r2 * a2 + r3 * t2
    G = [-eta, eta - 1.0]
    if goal.max_body_acceleration_peak is not None:
        G.append(acc_pk - goal.max_body_acceleration_peak)
    if goal.max_tire_load_peak is not None:
        G.append(tl_pk - goal.max_tire_load_peak)
    return GoalEvaluation(J, eta, a2, t2, acc_pk, tl_pk, np.column_stack(G))


def _problem(n_var, n_obj, n_ieq, xl, xu, fn):
    from pymoo.core.problem import Problem

    class _P(Problem):
        def __init__(self):
            super().__init__(n_var=n_var, n_obj=n_obj, n_ieq_constr=n_ieq, xl=xl, xu=xu)

        def _evaluate(self, X, out, *args, **kwargs):
            F, G = fn(X)
            out["F"] = F
            if n_ieq:
                out["G"] = G

    return _P()


@dataclass(frozen=True)
class OptimizationResult:
    """Optimum of a :class:`HarmonicGoal` (theory §5).

    :meth:`to_dataframe` is the convergence history, one row per generation:
    ``generation``, ``best_goal``. Both are dimensionless, so neither carries a
    unit suffix (:mod:`regensus.analysis`). :meth:`to_dict` is the CLI's JSON.
    """

    case: str
    method: str  #: "pso" or "grid"
    variables: tuple[str, ...]
    x: np.ndarray  #: optimum, in ``variables`` order [SI]
    goal: float  #: J at the optimum [-]
    efficiency: float  #: η at the optimum [-]
    body_acceleration_rms: float  #: [m/s²]
    tire_load_rms: float  #: whole dynamic tire load, RMS [N]
    body_acceleration_peak: float  #: [m/s²]
    tire_load_peak: float  #: [N]
    feasible: bool
    n_evaluations: int
    settings: dict  #: algorithm settings (pop_size, w, c1, c2, n_gen, seed …)
    history: np.ndarray  #: best J per generation [-]
    frequency_hz: float  #: [Hz]
    amplitude_m: float  #: [m]
    weights: tuple[float, float, float]
    bounds: tuple[tuple[float, float], ...] = ()  #: (low, high) of each variable, in ``variables`` order [SI]
    tire_spring_load_ms: float = 0.0  #: ⟨(k_t (z_t − z_g))²⟩ at the optimum, the goal's road-holding term [N²]

    @property
    def on_bound(self) -> dict[str, str]:
        """The variables whose optimum lies on a bound: {name: "lower" | "upper"}. "On" means within
        :data:`BOUND_TOLERANCE` of the variable's range from the bound."""
        out = {}
        for name, x, (lo, hi) in zip(self.variables, self.x, self.bounds):
            tol = BOUND_TOLERANCE * (hi - lo)
            if x <= lo + tol:
                out[name] = "lower"
            elif x >= hi - tol:
                out[name] = "upper"
        return out

    @property
    def goal_terms(self) -> dict[str, float]:
        """The three terms of J at the optimum [-]: ``−r1 η²``, ``r2 ⟨z̈_s²⟩`` and ``r3 ⟨(k_t (z_t − z_g))²⟩``
        (their sum is :attr:`goal`; the last is the tire spring's load only, not :attr:`tire_load_rms`)."""
        r1, r2, r3 = self.weights
        return {
            "efficiency_term": -r1 * self.efficiency**2,
            "comfort_term": r2 * self.body_acceleration_rms**2,
            "road_holding_term": r3 * self.tire_spring_load_ms,
        }

    def to_dict(self) -> dict:
        return {
            "case": self.case,
            "method": self.method,
            **{f"{k}": float(v) for k, v in zip(self.variables, self.x)},
            "goal": self.goal,
            "efficiency": self.efficiency,
            "body_acceleration_rms": self.body_acceleration_rms,
            "tire_load_rms": self.tire_load_rms,
            "body_acceleration_peak": self.body_acceleration_peak,
            "tire_load_peak": self.tire_load_peak,
            "feasible": self.feasible,
            "n_evaluations": self.n_evaluations,
            "frequency_hz": self.frequency_hz,
            "amplitude_m": self.amplitude_m,
            "weights": list(self.weights),
            "settings": self.settings,
            "on_bound": self.on_bound,
            "goal_terms": self.goal_terms,
        }

    def to_dataframe(self):
        """Convergence history: generation, best goal."""
        import pandas as pd

        return pd.DataFrame({"generation": np.arange(1, self.history.size + 1), "best_goal": self.history})

    def plot(self, ax=None, goal: HarmonicGoal | None = None, n: int = 400):
        """The goal against the first variable (others at the optimum) with the optimum marked;
        infeasible designs drawn dashed. Needs the ``goal``."""
        from regensus.plotting import flat_axes

        ax = ax or flat_axes(None, 1)[0]
        if goal is not None:
            name = self.variables[0]
            lo, hi = goal.variables[name]
            X = np.tile(self.x, (n, 1))
            X[:, 0] = np.linspace(lo, hi, n)
            ev = evaluate_goal(goal, X)
            J = ev.goal.copy()
            ok = np.all(ev.constraints <= 0, axis=1)
            ax.plot(X[:, 0], np.where(ok, J, np.nan), label="goal J (feasible)")
            ax.plot(X[:, 0], np.where(ok, np.nan, J), "--", color="0.5", label="infeasible")
            ax.set_xlabel(variable_label(name))
        ax.plot([self.x[0]], [self.goal], "o", color="C3", label=f"{self.method} optimum")
        ax.set_ylabel("J = −r1 η² + r2 ⟨z̈²⟩ + r3 ⟨(k_t x2)²⟩")
        ax.set_title(f"{self.case}: {self.frequency_hz:g} Hz, {self.amplitude_m * 1e3:g} mm")
        ax.legend()
        return ax


def _goal(goal) -> HarmonicGoal:
    if isinstance(goal, str):
        return make_goal(goal)
    if not isinstance(goal, HarmonicGoal):
        raise SettingsError(
            f"goal must be a HarmonicGoal or a case name ({', '.join(CASES)}), got {type(goal).__name__}"
        )
    return goal


def _result(goal, method, x, n_eval, settings, history) -> OptimizationResult:
    ev = evaluate_goal(goal, np.asarray(x, float)[None, :])
    what = f"{method} optimum of {goal.name}"
    require_finite(
        {
            "x": x,
            "goal": ev.goal,
            "efficiency": ev.efficiency,
            "body_acceleration_peak": ev.body_acceleration_peak,
            "tire_load_peak": ev.tire_load_peak,
        },
        what,
    )
    require_fraction("efficiency", float(ev.efficiency[0]), what)
    res = OptimizationResult(
        goal.name,
        method,
        tuple(goal.variables),
        np.asarray(x, float),
        float(ev.goal[0]),
        float(ev.efficiency[0]),
        float(ev.body_acceleration_peak[0]) / math.sqrt(2),
        float(ev.tire_load_peak[0]) / math.sqrt(2),
        float(ev.body_acceleration_peak[0]),
        float(ev.tire_load_peak[0]),
        bool(np.all(ev.constraints <= 1e-12)),
        int(n_eval),
        settings,
        np.asarray(history, float),
        goal.frequency_hz,
        goal.amplitude_m,
        tuple(goal.weights),
        tuple((float(lo), float(hi)) for lo, hi in goal.variables.values()),
        float(ev.tire_stiffness_load_ms[0]),
    )
    for name, side in res.on_bound.items():
        lo, hi = goal.variables[name]
        value = float(res.x[res.variables.index(name)])
        bound = lo if side == "lower" else hi
        physical = side == "lower" and bound == 0.0  # a coefficient that cannot be negative
        if abs(value - bound) <= 1e-9 * (hi - lo):  # the bound to rounding (PSO stops at e.g. 9.7e-15, not 0)
            value = bound
        plausibility(
            f"{what}: {name} = {value:.4g} lies on its {side} bound ({bound:g} {variable_unit(name)})"
            + (
                ", its physical limit: the goal prefers none of it"
                if physical
                else ": the optimum may lie beyond the range; widen it to check"
            )
        )
    return res


def variable_unit(name: str) -> str:
    """The SI unit of a design variable (a suspension parameter)."""
    from regensus.parameters.suspension import parameter_info

    return parameter_info().get(name, {}).get("unit", "")


def variable_label(name: str) -> str:
    """Axis label of a design variable: its name and unit, e.g. ``c_s [N·s/m]``."""
    unit = variable_unit(name)
    return f"{name} [{unit}]" if unit and unit not in ("1", "-") else name


def optimize_pso(
    goal: HarmonicGoal | str = "wang_1hz",
    pop_size: int = 100,
    w: float = 0.8,
    c1: float = 2.0,
    c2: float = 2.0,
    n_gen: int = 60,
    seed: int = 1,
    adaptive: bool = False,
    progress: bool = False,
) -> OptimizationResult:
    """Minimise a damping goal with pymoo's particle swarm.

    Parameters
    ----------
    goal : HarmonicGoal or str, default "wang_1hz"
        The problem, or the name of a built-in case (:func:`make_goal`).
    pop_size : int, default 100
        Swarm size, >= 2.
    w : float, default 0.8
        Inertia weight, >= 0 (fixed unless ``adaptive``).
    c1, c2 : float, default 2.0
        Cognitive and social learning factors, >= 0.
    n_gen : int, default 60
        Generations, >= 1.
    seed : int, default 1
        Random seed.
    adaptive : bool, default False
        Let pymoo adapt ``w``, ``c1`` and ``c2``.
    progress : bool, default False
        Show a progress bar (generations done, ETA) on an interactive stderr.

    Returns
    -------
    OptimizationResult
        The best design (the least infeasible one if none is feasible), its goal
        and metrics, and the best J per generation.

    Raises
    ------
    SettingsError
        For an unknown case, or settings out of range: ``pop_size`` in [2, MAX_POPULATION],
        ``n_gen`` in [1, MAX_GENERATIONS], ``pop_size × n_gen`` <= MAX_EVALUATIONS.
    ResultCheckError
        If the optimum is not finite or its η lies outside [0, 1].

    Notes
    -----
    Minimises ``J = −r1 η² + r2 ⟨z̈_s²⟩ + r3 ⟨(k_t x2)²⟩`` (see :func:`evaluate_goal`)
    under its constraints, using pymoo's feasibility-first comparison. The
    defaults are the study's settings: population 100, ``c1 = c2 = 2``,
    ``w = 0.8``.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §5.
    """
    from pymoo.algorithms.soo.nonconvex.pso import PSO
    from pymoo.optimize import minimize

    goal = _goal(goal)
    pop_size, n_gen = _population(pop_size, n_gen)
    for name, v in (("w", w), ("c1", c1), ("c2", c2)):
        if check_number(f"PSO {name}", v) < 0:
            raise SettingsError(f"PSO {name} must be a finite number >= 0, got {v}")
    seed = check_seed(seed)
    prob = _goal_problem(goal)
    alg = PSO(pop_size=int(pop_size), w=float(w), c1=float(c1), c2=float(c2), adaptive=bool(adaptive))
    with progress_bar(int(n_gen), f"PSO on {goal.name}", progress) as advance:
        res = minimize(
            prob,
            alg,
            ("n_gen", int(n_gen)),
            seed=seed,
            save_history=True,
            verbose=False,
            callback=lambda algorithm: advance(description=f"PSO on {goal.name}: generation {algorithm.n_gen}"),
        )
    best, hist = _best_and_history(res)
    settings = {
        "pop_size": int(pop_size),
        "w": float(w),
        "c1": float(c1),
        "c2": float(c2),
        "n_gen": int(n_gen),
        "seed": int(seed),
        "adaptive": bool(adaptive),
        "algorithm": "pymoo PSO",
    }
    return _result(goal, "pso", best, res.algorithm.evaluator.n_eval, settings, hist)


def _goal_problem(goal):
    """The pymoo problem of ``goal``: its variables within their bounds, the goal J minimised subject to its
    limits (one inequality constraint each, their number read from one evaluation at the lower bounds)."""
    p = goal.parameters()
    xl = np.array([b[0] for b in goal.variables.values()], float)
    xu = np.array([b[1] for b in goal.variables.values()], float)

    def fn(X):
        ev = evaluate_goal(goal, X, p)
        return ev.goal[:, None], ev.constraints

    n_ieq = evaluate_goal(goal, xl[None, :], p).constraints.shape[1]
    return _problem(xl.size, 1, n_ieq, xl, xu, fn)


def _best_and_history(res) -> tuple[np.ndarray, list[float]]:
    """The PSO's best design (with no feasible one: the least infeasible) and its best goal per generation."""
    hist = [float(e.opt[0].F[0]) if e.opt is not None and len(e.opt) else np.nan for e in res.history]
    if res.X is None:  # no feasible design: report the least infeasible one
        best = res.pop[np.argmin(res.pop.get("CV")[:, 0])].X
    else:
        best = np.atleast_1d(res.X)
    return best, hist


def check_grid_size(goal: HarmonicGoal, n: int) -> int:
    """The number of points of an ``n``-per-variable grid over ``goal``'s variables, refused with a
    :class:`SettingsError` above :data:`MAX_GRID_POINTS` (callers check before other long work)."""
    n_var = len(goal.variables)
    total = float(n) ** n_var
    if total > MAX_GRID_POINTS:
        raise SettingsError(
            f"a grid of {n} points per variable over {n_var} variables has {total:.3g} points, more than "
            f"{MAX_GRID_POINTS:.0e}: lower the points per variable"
        )
    return int(total)


def grid_search(goal: HarmonicGoal | str = "wang_1hz", n: int = 2001) -> OptimizationResult:
    """Minimise a damping goal by brute force on a full grid.

    Parameters
    ----------
    goal : HarmonicGoal or str, default "wang_1hz"
        The problem, or the name of a built-in case (:func:`make_goal`).
    n : int, default 2001
        Points per variable, evenly spaced over its bounds. The grid has
        ``n ** n_var`` points.

    Returns
    -------
    OptimizationResult
        The best feasible grid point, or the least infeasible one if none is
        feasible. ``history`` holds its J only.

    Raises
    ------
    SettingsError
        For a grid of more than MAX_GRID_POINTS points.
    ResultCheckError
        If the optimum is not finite or its η lies outside [0, 1].

    Notes
    -----
    ``J`` and the constraints of :func:`evaluate_goal` at every grid point, in
    one vectorised solve. This is the check on :func:`optimize_pso`.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §5.
    """
    goal = _goal(goal)
    n = check_count("n (grid points per variable)", n, 2, MAX_GRID_POINTS)
    n_var = len(goal.variables)
    total = check_grid_size(goal, n)
    require_memory(
        float(min(total, GRID_BLOCK)) * _BYTES_PER_DESIGN + float(n) * n_var * 8,
        f"grid search of {total} points",
        "lower the points per variable",
    )
    p = goal.parameters()
    axes = [np.linspace(lo, hi, n) for lo, hi in goal.variables.values()]
    shape = (n,) * n_var
    best_x, best_j, best_feasible, best_cv = None, np.inf, False, np.inf
    for start in range(0, total, GRID_BLOCK):  # blocks of grid points, in C order of the full grid
        idx = np.unravel_index(np.arange(start, min(start + GRID_BLOCK, total)), shape)
        X = np.column_stack([ax[i] for ax, i in zip(axes, idx)])
        ev = evaluate_goal(goal, X, p)
        ok = np.all(ev.constraints <= 0, axis=1)
        if ok.any():
            J = np.where(ok, ev.goal, np.inf)
            k = int(np.argmin(J))
            if not best_feasible or J[k] < best_j:
                best_x, best_j, best_feasible = X[k], float(J[k]), True
        elif not best_feasible:
            cv = np.max(ev.constraints, axis=1)
            k = int(np.argmin(cv))
            if best_x is None or cv[k] < best_cv:
                best_x, best_cv, best_j = X[k], float(cv[k]), float(ev.goal[k])
    assert best_x is not None  # total >= 2 points
    return _result(goal, "grid", best_x, total, {"points_per_variable": int(n)}, np.array([best_j]))


# ------------------------------------------------------------------ multi-objective
OBJECTIVES = ("power_motor_w", "body_acceleration_rms", "tire_load_rms")  #: maximised, minimised, minimised
_OBJ_UNITS = {"power_motor_w": "W", "body_acceleration_rms": "m/s²", "tire_load_rms": "N"}


@dataclass(frozen=True)
class ParetoResult:
    """Pareto set of recovered power vs comfort vs road holding (NSGA-II, theory §5).

    ``X`` (n, n_var) in ``variables`` order [SI]; ``F`` (n, 3) in :data:`OBJECTIVES`
    order with their natural signs: power_motor_w [W] (maximised),
    body_acceleration_rms [m/s²] and tire_load_rms [N] (minimised). The Pareto
    point (sample) axis comes first.

    :meth:`to_dataframe` has one row per Pareto point, sorted by power. Its
    columns are the variables (canonical symbols) and the :data:`OBJECTIVES`.
    They do not follow the unit-suffix rule of :mod:`regensus.analysis` yet
    (``body_acceleration_rms``, ``tire_load_rms``), because the CLI prints these
    rows as JSON.
    """

    criterion: str  #: "harmonic" or "random"
    description: str
    variables: tuple[str, ...]
    X: np.ndarray
    F: np.ndarray
    n_evaluations: int
    settings: dict

    def to_dataframe(self):
        """One row per Pareto point: the variables [SI] and the objectives, sorted by ``power_motor_w``."""
        import pandas as pd

        d = {k: self.X[:, i] for i, k in enumerate(self.variables)}
        d.update({k: self.F[:, i] for i, k in enumerate(OBJECTIVES)})
        return pd.DataFrame(d).sort_values("power_motor_w", ignore_index=True)

    def plot(self, axes=None):
        """Comfort against recovered power coloured by RMS tire load, and tire load against power."""
        from regensus.plotting import flat_axes

        axs = flat_axes(axes, 2, ncols=2)
        sc = axs[0].scatter(self.F[:, 0], self.F[:, 1], c=self.F[:, 2], s=14, cmap="viridis")
        axs[0].set_xlabel("recovered (motor) power [W]")
        axs[0].set_ylabel("RMS body acceleration [m/s²]")
        axs[0].figure.colorbar(sc, ax=axs[0], label="RMS tire load [N]")
        axs[1].scatter(self.F[:, 0], self.F[:, 2], s=14, c="C1")
        axs[1].set_xlabel("recovered (motor) power [W]")
        axs[1].set_ylabel("RMS tire load [N]")
        axs[0].set_title(f"Pareto set, {self.description}")
        return axs


def pareto_front(
    params: SuspensionParameters,
    variables: Mapping[str, tuple[float, float]],
    criterion: Literal["harmonic", "random"] = "harmonic",
    frequencies_hz: Sequence[float] = (1.0, 10.0),
    amplitudes_m: Sequence[float] | float = (0.015, 0.005),
    road_class: str = "C",
    speed_m_s: float = 16.667,
    pop_size: int = 60,
    n_gen: int = 40,
    seed: int = 1,
    n_points: int = 1001,
) -> ParetoResult:
    """Pareto set of recovered power, comfort and road holding (NSGA-II, pymoo).

    Parameters
    ----------
    params : SuspensionParameters
        The design whose other parameters stay fixed.
    variables : mapping of str to (float, float)
        Design variables ``{name: (low, high)}`` [SI], ``low < high``.
    criterion : {"harmonic", "random"}, default "harmonic"
        ``"harmonic"``: each metric is the mean over ``frequencies_hz`` of the
        sine response at ``amplitudes_m``. ``"random"``: the ISO 8608 road
        ``road_class`` at ``speed_m_s``, by spectral integration.
    frequencies_hz : sequence of float, default (1.0, 10.0)
        Sine frequencies [Hz] (harmonic criterion).
    amplitudes_m : float or sequence of float, default (0.015, 0.005)
        Sine amplitudes [m], one per frequency or one for all. The defaults are
        the bench amplitudes of theory §2.
    road_class : str, default "C"
        ISO 8608 class (random criterion).
    speed_m_s : float, default 16.667
        Vehicle speed [m/s] (random criterion).
    pop_size : int, default 60
        Population size.
    n_gen : int, default 40
        Generations.
    seed : int, default 1
        Random seed.
    n_points : int, default 1001
        Spectral grid of the random-road integrals.

    Returns
    -------
    ParetoResult
        Pareto designs ``X`` ``(n, n_var)`` [SI] and objectives ``F`` ``(n, 3)``:
        motor power [W], RMS body acceleration [m/s²], RMS tire load [N].

    Raises
    ------
    SettingsError
        For an unknown criterion, no variables or bounds with ``low >= high``.
    ParameterError
        For an unknown variable or a bound out of the parameter's range, or ``params``
        that are not SuspensionParameters or a QuarterCar.
    ResultCheckError
        If a Pareto point is not finite.

    Notes
    -----
    NSGA-II minimises ``(−P_motor, a_rms, F_t,rms)``: the recoverable power into
    ``c_e`` is maximised, and the RMS body acceleration and RMS dynamic tire
    load are minimised.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §2 (roads), §4 (harmonic response), §5 (optimisation).
    """
    params = as_parameters(params, "params")
    if criterion not in ("harmonic", "random"):
        raise SettingsError(f"criterion must be 'harmonic' or 'random', got '{criterion}'")
    if isinstance(variables, Mapping) and not variables:
        raise SettingsError("give at least one design variable, e.g. c_s=200:3000")
    variables = check_ranges(params, variables, "bound")
    pop_size, n_gen = _population(pop_size, n_gen)
    seed = check_seed(seed)
    n_points = check_count("n_points", n_points, 3, 100_000)
    names = tuple(variables)
    f, a = _sine_excitation(criterion, frequencies_hz, amplitudes_m)
    metrics = _pareto_metrics(params, names, criterion, f, a, road_class, speed_m_s, n_points)
    X, F, n_eval = _nsga2(metrics, variables, pop_size, n_gen, seed)
    desc = (
        f"sine, mean over {', '.join(f'{x:g}' for x in f)} Hz"
        if criterion == "harmonic"
        else f"ISO 8608 class {road_class.upper()} at {speed_m_s:g} m/s"
    )
    return ParetoResult(
        criterion,
        desc,
        names,
        X,
        F,
        n_eval,
        {"pop_size": int(pop_size), "n_gen": int(n_gen), "seed": int(seed), "algorithm": "pymoo NSGA-II"},
    )


def _sine_excitation(criterion: str, frequencies_hz, amplitudes_m) -> tuple[np.ndarray, np.ndarray]:
    """The harmonic criterion's frequencies [Hz] and amplitudes [m] (one amplitude or one per frequency),
    checked for that criterion (the random one does not read them)."""
    try:
        f = np.atleast_1d(np.asarray(frequencies_hz, float))
        a = np.broadcast_to(np.asarray(amplitudes_m, float), f.shape)
    except (TypeError, ValueError):
        raise SettingsError(
            "frequencies_hz and amplitudes_m must be numbers, one amplitude or one per frequency"
        ) from None
    if criterion == "harmonic" and (
        f.ndim != 1 or not 1 <= f.size <= 100 or not np.all(np.isfinite(f)) or np.any(f <= 0)
    ):
        raise SettingsError("give 1 to 100 frequencies, finite and > 0 Hz")
    if criterion == "harmonic" and (not np.all(np.isfinite(a)) or np.any(a <= 0)):
        raise SettingsError("amplitudes must be finite and > 0 m")
    return f, a


def _pareto_metrics(params, names, criterion, f, a, road_class, speed_m_s, n_points):
    """The objectives (:data:`OBJECTIVES`) of a population ``X`` (one row per design, a column per variable in
    ``names``): the mean over the sine frequencies, or the random road's exact statistics."""

    def metrics(X):
        cols = {k: X[:, i] for i, k in enumerate(names)}
        if criterion == "harmonic":
            m = design_mapping(params, {k: v[:, None] for k, v in cols.items()}, validate=False)
            h = harmonic_response(m, f, a)
            shp = (X.shape[0], f.size)
            return np.column_stack([np.broadcast_to(getattr(h, o), shp).mean(axis=1) for o in OBJECTIVES])
        rr = random_road_metrics(design_mapping(params, cols, validate=False), road_class, speed_m_s, n_points=n_points)
        return np.column_stack([rr[o] for o in OBJECTIVES])

    return metrics


def _nsga2(metrics, variables: Mapping[str, tuple[float, float]], pop_size: int, n_gen: int, seed: int):
    """pymoo's NSGA-II on ``metrics`` within the variables' bounds (the power maximised, the others minimised):
    the Pareto set's designs ``X``, objectives ``F`` (checked finite) and the number of evaluations."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.optimize import minimize

    sign = np.array([-1.0, 1.0, 1.0])
    xl = np.array([v[0] for v in variables.values()], float)
    xu = np.array([v[1] for v in variables.values()], float)
    prob = _problem(len(variables), 3, 0, xl, xu, lambda X: (metrics(X) * sign, None))
    res = minimize(prob, NSGA2(pop_size=int(pop_size)), ("n_gen", int(n_gen)), seed=seed, verbose=False)
    X = np.atleast_2d(res.X)
    F = np.atleast_2d(res.F) * sign
    require_finite({"X": X, **{o: F[:, i] for i, o in enumerate(OBJECTIVES)}}, "Pareto set")
    return X, F, res.algorithm.evaluator.n_eval
