"""Comparing semi-active laws on one road: harvest, comfort and road holding, and their Pareto front (theory §10.10).

:func:`compare_laws` runs the semi-active quarter car (:func:`regensus.simulation.simulate` with a
:class:`~regensus.mechanics.control_laws.DampingLaw`: the engine ``semi-active``,
:func:`regensus.mechanics.nonlinear.simulate_nonlinear`) once per law and gains on the same road, and
tabulates the mean harvested power, the smallest instantaneous power, the body acceleration (plain and ISO 2631-1
Wk-weighted RMS), the dynamic tire load RMS and whether the law powers itself.
:meth:`LawStudyResult.pareto` is the non-dominated set on (harvested power ↑, Wk RMS ↓, tire load RMS ↓), by
pymoo's non-dominated sorting. :func:`regensus.reporting.law_report.write_law_report` writes the report.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from regensus.analysis.comfort import weighted_rms
from regensus.checks import G_ACC, plausibility, strip_design
from regensus.errors import PlausibilityWarning, SettingsError
from regensus.mechanics.control_laws import (
    DEFAULT_C_MAX,
    HARVEST_LAW,
    DampingLaw,
    Machine,
    parse_law,
    preset_machine,
)
from regensus.mechanics.nonlinear import NonlinearSimulationResult
from regensus.mechanics.quarter_car import QuarterCar
from regensus.roads import parse_road
from regensus.roads.iso8608 import ISO8608Road

#: the default grid of laws and gains [N·s/m] (``add``'s gain is its own c_max)
DEFAULT_LAWS: tuple[str, ...] = (
    "constant:500",
    "constant:1000",
    "constant:1500",
    "constant:2500",
    "constant:4000",
    "skyhook:1000",
    "skyhook:2500",
    "skyhook:5000",
    "groundhook:1000",
    "groundhook:2500",
    "hybrid:2500:1000",
    "hybrid:1000:2500",
    "add:2000",
    "add:4000",
    HARVEST_LAW,
)
#: columns of :meth:`LawStudyResult.to_dataframe`
COLUMNS: tuple[str, ...] = (
    "label",
    "law",
    "gains",
    "power_harvested_mean_w",
    "power_motor_min_w",
    "power_electrical_mean_w",
    "body_acceleration_rms",
    "body_acceleration_wk_rms",
    "tire_load_rms",
    "suspension_stroke_rms",
    "energy_spent_j",
    "self_powered",
    "energy_relative_residual",
    "wheel_lifts",
    "warnings",
)
#: the objectives of :meth:`LawStudyResult.pareto`: column and sense (+1 maximised, −1 minimised); "power" is the
#: electrical power to the store where the machine is known (:attr:`LawStudyResult.power_column`)
OBJECTIVES: dict[str, tuple[str, int]] = {
    "power": ("power_harvested_mean_w", +1),
    "comfort": ("body_acceleration_wk_rms", -1),
    "road_holding": ("tire_load_rms", -1),
}
#: output sample rate of the study's runs [Hz] (above the Wk weighting's least 200 Hz)
SAMPLE_RATE_HZ = 1000.0
#: longest run of the study [s] (one hour: 3.6 million samples per law)
MAX_DURATION_S = 3600.0
#: the study's car: study A's EMD with a small parallel oil damper, so a law at c = 0 keeps the wheel hop damped
DEFAULT_PRESET = "li2019_car_semiactive"
#: standard deviations of the dynamic tire load that must stay below the static load (the package's random-road
#: lift-off check, :func:`regensus.checks.check_gaussian_response`): beyond, the tire leaves the road > 0.13 % of
#: the time and the law is marked ``wheel_lifts`` and kept off the Pareto front. A law whose run saw its dynamic
#: tire load pass the static load (the run's own lift-off warning, :func:`regensus.checks.check_tire_contact`) is
#: marked too: the report must not choose a law its own warnings say lifts the wheel
LIFT_SIGMAS = 3.0


@dataclass(frozen=True)
class LawStudyResult:
    """The laws' rows on one road (see :func:`compare_laws`)."""

    preset: str
    road: str
    duration_s: float
    c_min: float
    c_max: float
    laws: tuple[DampingLaw, ...]
    labels: tuple[str, ...]
    rows: tuple[dict[str, Any], ...]
    machine: Machine | None = None
    elapsed_s: float = 0.0
    runs: dict[str, NonlinearSimulationResult] = field(default_factory=dict, repr=False, compare=False)

    @property
    def power_column(self) -> str:
        """The power the study ranks the laws on: ``power_electrical_mean_w`` (delivered to the store) where the
        machine is known, else ``power_harvested_mean_w`` (into the EM damping)."""
        return "power_electrical_mean_w" if self.machine is not None else "power_harvested_mean_w"

    def lifting(self) -> list[int]:
        """Row indices of the laws whose tire leaves the road (:data:`LIFT_SIGMAS` σ of the dynamic tire load
        above the static load)."""
        return [i for i, r in enumerate(self.rows) if r["wheel_lifts"]]

    def to_dataframe(self) -> pd.DataFrame:
        """One row per law and gains, columns :data:`COLUMNS` (powers [W], accelerations [m/s²], tire load [N],
        stroke [m]; ``power_electrical_mean_w`` is NaN-free: None when the machine is unknown)."""
        return pd.DataFrame([{c: r[c] for c in COLUMNS} for r in self.rows], columns=list(COLUMNS))

    def pareto(self, objectives: Sequence[str] = ("power", "comfort", "road_holding")) -> list[int]:
        """Row indices of the non-dominated set (pymoo's non-dominated sorting), sorted.

        Parameters
        ----------
        objectives : sequence of {"power", "comfort", "road_holding"}
            Harvested mean power (maximised), Wk-weighted body acceleration RMS and tire load RMS (minimised);
            at least two. Default all three.

        Returns
        -------
        list of int
            Indices into :meth:`to_dataframe`'s rows. A row is dominated when another is at least as good in
            every objective and better in one; equal rows are both kept. The power is :attr:`power_column`; laws
            that lift the wheel (:meth:`lifting`) are left out unless every law does.
        """
        from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

        df = self.to_dataframe()
        lifts = set(self.lifting())
        keep = [i for i in range(len(df)) if i not in lifts] or list(range(len(df)))
        F = objective_matrix(df.iloc[keep], objectives, self.power_column)
        if F.shape[0] == 1:
            return [keep[0]]
        front = NonDominatedSorting().do(F, only_non_dominated_front=True)
        return sorted(keep[int(i)] for i in front)

    def tolerances(self) -> dict[str, float]:
        """Relative tolerance [-] of each ranked column: two standard errors of its estimate from one run of
        :attr:`duration_s` (:mod:`regensus.studies.verdicts`; the largest over the laws): a smaller difference
        between two laws is no difference."""
        from regensus.studies.verdicts import (
            ERROR_MULTIPLE,
            mean_square_relative_error,
            rms_relative_error,
            statistical_bandwidth_hz,
        )

        out = {"body_acceleration_wk_rms": 0.0, "tire_load_rms": 0.0, self.power_column: 0.0}
        for r in self.runs.values():
            t = float(r.time_s[-1] - r.time_s[0])
            e_a = rms_relative_error(statistical_bandwidth_hz(r["body_acceleration"], SAMPLE_RATE_HZ), t)
            e_f = rms_relative_error(statistical_bandwidth_hz(r["tire_load"], SAMPLE_RATE_HZ), t)
            v = r.states[:, 3] - r.states[:, 1]
            e_p = mean_square_relative_error(statistical_bandwidth_hz(v, SAMPLE_RATE_HZ), t)
            out["body_acceleration_wk_rms"] = max(out["body_acceleration_wk_rms"], ERROR_MULTIPLE * e_a)
            out["tire_load_rms"] = max(out["tire_load_rms"], ERROR_MULTIPLE * e_f)
            out[self.power_column] = max(out[self.power_column], ERROR_MULTIPLE * e_p)
        return out

    def recommendation(self):
        """The law to choose (:func:`regensus.studies.verdicts.recommend`) on electrical power (harvest),
        Wk RMS (comfort) and tire load RMS (road holding), differences within :meth:`tolerances` no difference,
        laws that lift the wheel not chosen."""
        from regensus.studies.verdicts import Criterion, recommend

        tol = self.tolerances()
        pc = self.power_column
        crit = [
            Criterion(
                "electrical power to the store" if self.machine is not None else "power into the EM damping",
                "W",
                tuple(float(r[pc]) for r in self.rows),
                +1,
                tol[pc],
                "harvest",
            ),
            Criterion(
                "Wk-weighted RMS body acceleration",
                "m/s²",
                tuple(float(r["body_acceleration_wk_rms"]) for r in self.rows),
                -1,
                tol["body_acceleration_wk_rms"],
                "comfort",
            ),
            Criterion(
                "RMS dynamic tire load",
                "N",
                tuple(float(r["tire_load_rms"]) for r in self.rows),
                -1,
                tol["tire_load_rms"],
                "road holding",
            ),
        ]
        excluded = [
            f"its tire leaves the road: {LIFT_SIGMAS:g}σ of its dynamic tire load exceeds the static load"
            if r["wheel_lifts"]
            else None
            for r in self.rows
        ]
        return recommend(self.labels, crit, excluded)

    def plot(self, ax=None):
        """Comfort (Wk RMS) against the power the laws are ranked on (:attr:`power_column`: electrical where the
        machine is known), one marker per law family, each point labelled with its gains, the 2-objective
        (power, comfort) front drawn as a line, the 3-objective set circled and laws that lift the wheel crossed
        out; returns the axes."""
        from regensus.plotting import new_figure

        if ax is None:
            _, axes = new_figure()
            ax = axes[0, 0]
        df = self.to_dataframe()
        pc = self.power_column
        markers = {"constant": "s", "skyhook": "^", "groundhook": "v", "hybrid": "D", "add": "P", HARVEST_LAW: "*"}
        for fam, sub in df.groupby("law", sort=False):
            ax.plot(
                sub[pc],
                sub.body_acceleration_wk_rms,
                markers.get(str(fam), "o"),
                ms=9 if fam == HARVEST_LAW else 6,
                label=str(fam),
            )
        for r in df.itertuples():
            gains = r.gains if r.law != HARVEST_LAW else f"c = {float(r.gains):.0f}"
            ax.annotate(
                str(gains),
                (getattr(r, pc), r.body_acceleration_wk_rms),
                textcoords="offset points",
                xytext=(5, 4),
                fontsize=7,
                color="0.25",
            )
        lifts = df.iloc[self.lifting()]
        if len(lifts):
            ax.plot(
                lifts[pc],
                lifts.body_acceleration_wk_rms,
                "x",
                color="tab:red",
                ms=14,
                mew=2,
                label="tire leaves the road (off the front)",
            )
        keep = [i for i in range(len(df)) if i not in set(self.lifting())] or list(range(len(df)))
        sub = df.iloc[keep].reset_index(drop=True)
        if len(sub) > 1:
            from pymoo.util.nds.non_dominated_sorting import NonDominatedSorting

            F2 = objective_matrix(sub, ("power", "comfort"), pc)
            idx = NonDominatedSorting().do(F2, only_non_dominated_front=True)
            front2 = sub.iloc[sorted(int(i) for i in idx)].sort_values(pc)
        else:
            front2 = sub
        ax.plot(front2[pc], front2.body_acceleration_wk_rms, "k-", lw=1, label="front (power, Wk)")
        front3 = df.iloc[self.pareto()]
        ax.plot(
            front3[pc],
            front3.body_acceleration_wk_rms,
            "o",
            mfc="none",
            mec="k",
            ms=13,
            label="non-dominated (power, Wk, tire load)",
        )
        ax.set_xlabel(
            "electrical mean power to the store [W]" if self.machine is not None else "harvested mean power [W]"
        )
        ax.set_ylabel("body acceleration, Wk RMS [m/s²]")
        ax.set_title(f"{self.preset}: {self.road}, {self.duration_s:g} s", fontsize=10)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)  # off the points
        return ax

    def summary(self) -> dict[str, Any]:
        """``laws`` (the rows, with their index), ``pareto`` (row indices), ``pareto_labels``, and the run's
        settings (the JSON of ``regensus study laws``)."""
        return {
            "preset": self.preset,
            "road": self.road,
            "duration_s": self.duration_s,
            "c_min": self.c_min,
            "c_max": self.c_max,
            "machine": None if self.machine is None else self.machine.source,
            "c_matched_ns_m": None if self.machine is None else self.machine.c_match,
            "pareto_objectives": [
                f"{self.power_column} (max)",
                "body_acceleration_wk_rms (min)",
                "tire_load_rms (min)",
            ],
            "laws": [{"index": i, **{c: r[c] for c in COLUMNS}} for i, r in enumerate(self.rows)],
            "pareto": self.pareto(),
            "pareto_labels": [self.labels[i] for i in self.pareto()],
            "wheel_lifting": self.lifting(),
            "recommended": self.labels[self.recommendation().choice],
            "verdict": self.recommendation().sentence,
            "elapsed_s": self.elapsed_s,
        }


def objective_matrix(df: pd.DataFrame, objectives: Sequence[str], power_column: str | None = None) -> np.ndarray:
    """The rows' objectives as a matrix to minimise (maximised ones negated), "power" read from ``power_column``
    (default :data:`OBJECTIVES`'s); :class:`SettingsError` for an unknown or repeated objective, or fewer than
    two."""
    if isinstance(objectives, str) or not all(isinstance(o, str) for o in objectives):
        raise SettingsError(f"objectives is a sequence of names out of {', '.join(OBJECTIVES)}")
    bad = [o for o in objectives if o not in OBJECTIVES]
    if bad or len(set(objectives)) != len(objectives) or len(objectives) < 2:
        raise SettingsError(f"objectives must be two or three distinct names out of {', '.join(OBJECTIVES)}")
    cols = [
        df[power_column if o == "power" and power_column else OBJECTIVES[o][0]].to_numpy(float) * -OBJECTIVES[o][1]
        for o in objectives
    ]
    return np.column_stack(cols)


def machine_summary(result: NonlinearSimulationResult, machine: Machine | None) -> dict[str, Any]:
    """The machine's keys of a semi-active run: ``machine`` (its source), ``c_short_circuit_ns_m``,
    ``c_matched_ns_m`` [N·s/m] and ``power_electrical_mean_w`` [W], the mean of ``c ṡ² (1 − c/c_sc)`` over the
    samples (trapezoidal rule; theory §10.10). All None without a machine."""
    if machine is None:
        return dict.fromkeys(("machine", "c_short_circuit_ns_m", "c_matched_ns_m", "power_electrical_mean_w"))
    beyond = beyond_short_circuit(result, machine)
    if beyond is not None:
        plausibility(beyond)
    return {
        "machine": machine.source,
        "c_short_circuit_ns_m": machine.c_sc,
        "c_matched_ns_m": machine.c_match,
        "power_electrical_mean_w": electrical_power_mean_w(result, machine),
    }


def beyond_short_circuit(result: NonlinearSimulationResult, machine: Machine | None) -> str | None:
    """The message when the run's damping exceeds the machine's short-circuit damping ``c_sc`` (a resistive load
    cannot give it: the machine would have to be driven from the store, its electrical output is then below
    zero at times), else None."""
    if machine is None:
        return None
    c = result.em_damping_signal if result.em_damping_signal is not None else np.array([result.c_e])
    c_peak = float(np.max(c))
    if c_peak <= machine.c_sc:
        return None
    return (
        f"the damping reaches {c_peak:.6g} N·s/m, above the machine's short-circuit damping c_sc = "
        f"{machine.c_sc:.6g} N·s/m: no passive load gives it (the machine would be driven from the store); "
        "lower c_max below c_sc"
    )


def electrical_power_mean_w(result: NonlinearSimulationResult, machine: Machine) -> float:
    """Mean electrical power the machine delivers to its load over a semi-active run [W]: the time mean
    (trapezoidal rule over the samples) of ``c ṡ² (1 − c/c_sc)`` with the law's damping ``c`` at the samples."""
    sdot = result.states[:, 3] - result.states[:, 1]
    c = result.em_damping_signal if result.em_damping_signal is not None else np.full(sdot.shape, result.c_e)
    p = machine.electrical_power(c, sdot)
    t = result.time_s
    return float(np.trapezoid(p, t) / (t[-1] - t[0]))


def compare_laws(
    preset: str = DEFAULT_PRESET,
    road: str = "iso:C:20:1",
    laws: Sequence[str | DampingLaw] | None = None,
    duration_s: float = 60.0,
    c_min: float = 0.0,
    c_max: float = DEFAULT_C_MAX,
    seed: int | None = None,
    overrides: dict[str, Any] | None = None,
    bidirectional: bool = False,
) -> LawStudyResult:
    """Run the semi-active car once per law on one road and tabulate harvest, comfort and road holding.

    Parameters
    ----------
    preset : str, default :data:`DEFAULT_PRESET`
        Quarter-car preset (its EMD is the semi-active damper, theory §10.9). The default, li2019_car_semiactive,
        is study A's car with a small parallel oil damper: li2019_car has none, so a law at c = 0 leaves its wheel
        hop undamped and the tire leaves the road.
    road : str, default "iso:C:20:1"
        Road in the command-line form (:func:`regensus.roads.parse_road`).
    laws : sequence of str or DampingLaw, optional
        Laws in the form ``skyhook:2500`` … or ``max-harvest`` (bounded by ``c_min``/``c_max``; ``add:G`` takes
        ``G`` as its c_max), or :class:`DampingLaw` objects (their own bounds). Default :data:`DEFAULT_LAWS`.
    duration_s : float, default 60
        Simulated time per law [s], in (0, 3600].
    c_min, c_max : float, default 0, :data:`~regensus.mechanics.control_laws.DEFAULT_C_MAX`
        Bounds of the damping [N·s/m], ``0 <= c_min <= c_max`` (the defaults of ``regensus simulate --control``).
    seed : int, optional
        Seed of an ISO 8608 road, replacing the road string's.
    overrides : dict, optional
        Parameter overrides of the preset (``c_e`` is refused: the laws set it).
    bidirectional : bool, default False
        A converter that can also drive the motor: ``c_min`` may be negative (down to ``−c_max``), and a row's
        ``energy_spent_j`` is then what the store supplied (theory §10.8).

    Returns
    -------
    LawStudyResult

    Raises
    ------
    SettingsError
        For an unknown law, a bad bound or duration, ``constant:C`` outside ``[c_min, c_max]``, repeated laws,
        ``max-harvest`` on a preset whose EMD has no winding resistance, or ``c_e`` in ``overrides``.

    Warns
    -----
    PlausibilityWarning
        Each run's, prefixed with its law (and kept in the row's ``warnings``).

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §10.8–§10.10.
    """
    started = time.perf_counter()
    duration_s = check_duration(duration_s)
    car = _study_car(preset, overrides)
    road_in = _study_road(road, seed)
    specs = list(DEFAULT_LAWS if laws is None else laws)
    if isinstance(laws, str) or not specs:
        raise SettingsError("laws is a non-empty list of law forms such as ['skyhook:2500', 'max-harvest']")
    machine = preset_machine(preset, car.params)
    built, notes = _built_laws(specs, c_min, c_max, machine, bidirectional)
    labels = [law_label(b) if not isinstance(s, str) else s.strip().lower() for s, b in zip(specs, built)]
    if len(set(labels)) != len(labels):
        raise SettingsError(f"the laws repeat: {', '.join(sorted({x for x in labels if labels.count(x) > 1}))}")
    rows, runs = [], {}
    for label, law, note in zip(labels, built, notes):
        runs[label], row = _law_run(car, road_in, duration_s, label, law, note, machine)
        rows.append(row)
    return LawStudyResult(
        preset=preset,
        road=road_in.describe(),
        duration_s=duration_s,
        c_min=float(c_min),
        c_max=float(c_max),
        laws=tuple(built),
        labels=tuple(labels),
        rows=tuple(rows),
        machine=machine,
        elapsed_s=time.perf_counter() - started,
        runs=runs,
    )


def _study_car(preset, overrides: dict[str, Any] | None) -> QuarterCar:
    """The quarter car of the law study: a quarter-car preset (a vehicle's is refused) with ``overrides``, whose
    ``c_e`` the laws set (refused)."""
    if overrides and "c_e" in overrides:
        raise SettingsError("the laws set the EM damping c_e: drop the c_e override")
    from regensus.parameters.presets import load_preset

    if isinstance(preset, str) and load_preset(preset).model == "vehicle":
        raise SettingsError(
            f"preset '{preset}' is a vehicle: the law study runs one quarter car's semi-active EMD; use a quarter-car "
            "preset such as li2019_car"
        )
    return QuarterCar.from_preset(preset, **(overrides or {}))


def _study_road(road, seed: int | None):
    """The road (its command-line form parsed), with ``seed`` on an ISO 8608 road only; bounds checked."""
    road_in = parse_road(road) if isinstance(road, str) else road
    if seed is not None:
        if not isinstance(road_in, ISO8608Road):
            raise SettingsError(f"seed applies to an ISO 8608 road (iso:CLASS:SPEED), got {road_in.describe()}")
        road_in = ISO8608Road(road_in.road_class, road_in.speed, seed=seed, band=road_in.band)
    road_in.check_bounds()
    return road_in


def _built_laws(specs: list, c_min: float, c_max: float, machine, bidirectional: bool):
    """Each law built within the bounds (a refusal names its law), with the plausibility notes its building raised
    (max-harvest clipped to the bounds: its row says so); a bidirectional converter that no law uses is refused."""
    built, notes = [], []
    for spec_i in specs:
        try:
            with warnings.catch_warnings(record=True) as caught:  # max-harvest clipped to the bounds: its row says so
                warnings.simplefilter("always", PlausibilityWarning)
                built.append(build_law(spec_i, c_min, c_max, machine, bidirectional))
        except SettingsError as e:  # name the law whose bounds or gains are refused
            name = spec_i.strip() if isinstance(spec_i, str) else law_label(spec_i)
            raise SettingsError(f"law {name}: {e}") from None
        notes.append([strip_design(str(w.message)) for w in caught if issubclass(w.category, PlausibilityWarning)])
    if bidirectional and all(b.law == "constant" and b.gains[0] >= 0.0 for b in built):
        raise SettingsError(
            "a bidirectional converter drives the motor only where a law's damping is below 0, and every law given "
            "holds a constant c >= 0: drop the bidirectional converter (--converter), or add a law that goes below 0"
        )
    return built, notes


def _law_run(car: QuarterCar, road, duration_s: float, label: str, law: DampingLaw, note: list[str], machine):
    """One law's run of the semi-active car (:func:`regensus.simulation.simulate`, engine ``semi-active``) and its
    row; its plausibility warnings (``note``, the run's, beyond the short circuit) re-raised named by ``label``."""
    from regensus.simulation import simulate

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PlausibilityWarning)
        try:
            r = simulate(car, road, duration_s, SAMPLE_RATE_HZ, control=law).result
        except SettingsError as e:  # name the law that failed (an unstable active law, a stiff design)
            raise SettingsError(f"law {label}: {e}") from None
    msgs = note + [strip_design(str(w.message)) for w in caught if issubclass(w.category, PlausibilityWarning)]
    beyond = beyond_short_circuit(r, machine)
    if beyond is not None:
        msgs.append(beyond)
    for w in caught:  # other warnings pass on as they were
        if not issubclass(w.category, PlausibilityWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    for m in msgs:
        plausibility(f"{label}: {m}")
    return r, law_row(label, law, r, machine, msgs, (car.params.m_s + car.params.m_u) * G_ACC)


def check_duration(duration_s) -> float:
    """``duration_s`` as a float in (0, :data:`MAX_DURATION_S`] s; :class:`SettingsError` in one line else."""
    if isinstance(duration_s, bool):
        raise SettingsError(f"the duration must be a number of seconds, got {duration_s!r}")
    try:
        d = float(duration_s)
    except (TypeError, ValueError):
        raise SettingsError(f"the duration must be a number of seconds, got {duration_s!r}") from None
    if not (math.isfinite(d) and 0.0 < d <= MAX_DURATION_S):
        raise SettingsError(f"the duration must be > 0 and at most {MAX_DURATION_S:g} s, got {d:g}")
    return d


def build_law(
    spec: str | DampingLaw, c_min: float, c_max: float, machine: Machine | None, bidirectional: bool = False
) -> DampingLaw:
    """The :class:`DampingLaw` of one entry of :func:`compare_laws`'s ``laws``: a form within the bounds (``add:G``
    with ``G`` as its c_max; ``constant:C`` outside the bounds refused), or a law as given."""
    if isinstance(spec, DampingLaw):
        return spec
    if not isinstance(spec, str):
        raise SettingsError(f"a law is a form such as 'skyhook:2500' or a DampingLaw, got {type(spec).__name__}")
    law = parse_law(spec, c_min, c_max, machine, bidirectional=bidirectional)
    if law.law == "constant" and not law.label and not law.c_min <= law.gains[0] <= law.c_max:
        raise SettingsError(
            f"{spec.strip()} lies outside c_min {law.c_min:g} .. c_max {law.c_max:g} N·s/m: widen the bounds or "
            "change the damping"
        )
    return law


def law_label(law: DampingLaw) -> str:
    """The command-line form of ``law`` (``skyhook:2500``, ``max-harvest``)."""
    if law.label:
        return law.label
    return ":".join([law.law, *(f"{g:g}" for g in law.gains)])


def law_row(
    label: str,
    law: DampingLaw,
    r: NonlinearSimulationResult,
    machine: Machine | None,
    msgs: list[str],
    static_load_n: float = math.inf,
) -> dict[str, Any]:
    """One row of the study (:data:`COLUMNS`) from the run ``r`` of ``law``; ``wheel_lifts`` when
    :data:`LIFT_SIGMAS` σ of the dynamic tire load, or its peak over the run, exceed ``static_load_n`` [N]."""
    family = law.label or law.law
    p_el = None if machine is None else electrical_power_mean_w(r, machine)
    return {
        "label": label,
        "law": family,
        "gains": ":".join(f"{g:g}" for g in law.gains),
        "power_harvested_mean_w": float(r.mean_power_motor_w),
        "power_motor_min_w": float(r.power_motor_min_w),
        "power_electrical_mean_w": p_el,
        "body_acceleration_rms": float(r.rms("body_acceleration")),
        "body_acceleration_wk_rms": float(weighted_rms(r.time_s, r["body_acceleration"], "Wk")),
        "tire_load_rms": float(r.rms("tire_load")),
        "suspension_stroke_rms": float(r.rms("suspension_stroke")),
        "energy_spent_j": float(r.energy_spent_j),
        # with the machine known: also its electrical output must be >= 0 (above c_sc it is driven from the store)
        "self_powered": bool(r.self_powered) and (p_el is None or p_el >= 0.0),
        "energy_relative_residual": float(r.energy.relative_residual),
        "wheel_lifts": bool(
            max(LIFT_SIGMAS * float(r.rms("tire_load")), float(np.max(np.abs(r["tire_load"])))) > static_load_n
        ),
        "warnings": "; ".join(msgs),
    }
