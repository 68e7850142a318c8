"""Study pipeline: scenario → models → analyses → results (+ files via :mod:`regensus.reporting.study_report`).

A :class:`Scenario` (TOML or Python) lists the suspensions to compare and the
settings of each analysis; :func:`run_study` evaluates them all and returns a
:class:`StudyResult` whose fields carry units. The default scenario is the
study-A comparison of the EMD car (``li2019_car``) with the passive car
(``li2019_car_passive``).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from regensus.analysis.frequency import FrequencyResponse, frequency_response
from regensus.analysis.harmonic import HarmonicResult, harmonic_response
from regensus.analysis.loop import ForceLoop, damper_loop
from regensus.analysis.modal import InertanceSweep, ModalResult, modal_analysis, natural_frequencies_vs_inertance
from regensus.analysis.random_road import RandomRoadStatistics, random_road_statistics
from regensus.checks import require_finite, warnings_about
from regensus.errors import InputFileError, ParameterError, PlausibilityWarning, RegensusError, SettingsError
from regensus.mechanics.control_laws import Machine, preset_machine
from regensus.mechanics.quarter_car import QuarterCar
from regensus.mechanics.time_domain import SimulationResult, simulate
from regensus.parameters.suspension import INERTANCE_MAX_KG
from regensus.parameters.validation import Real
from regensus.progress import progress_bar
from regensus.roads import ISO_CLASSES, parse_road
from regensus.roads.checks import MAX_FREQUENCY_HZ, MAX_SPEED_M_S

#: most suspensions one scenario compares (every analysis runs for each; a report of more is unreadable)
MAX_SUSPENSIONS = 12
#: most entries of a scenario's lists (inertances, report frequencies, classes, speeds, loop amplitudes)
MAX_LIST_ITEMS = 50
#: largest road amplitude [m] of a sine or loop: beyond 1 m there is no road (plausibility warnings start at 0.3 m)
MAX_AMPLITUDE_M = 1.0

Frequency = Annotated[Real, Field(gt=0, le=MAX_FREQUENCY_HZ)]
Amplitude = Annotated[Real, Field(gt=0, le=MAX_AMPLITUDE_M)]
Speed = Annotated[Real, Field(gt=0, le=MAX_SPEED_M_S)]
Inertance = Annotated[Real, Field(ge=0, le=INERTANCE_MAX_KG)]


def _first_error(e: ValidationError) -> str:
    """``where: what`` of the first error of a scenario validation (its value if it is a number)."""
    err = e.errors()[0]
    loc = ".".join(str(x) for x in err["loc"]) or "top level"
    got = err.get("input")
    shown = f" (got {got!r})" if isinstance(got, (int, float)) and not isinstance(got, bool) else ""
    return f"{loc}: {err['msg'].replace('Value error, ', '')}{shown}"


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class SuspensionSpec(_Strict):
    """One suspension of the comparison: a preset plus overrides."""

    label: str = Field(min_length=1, max_length=200)
    preset: str = Field(min_length=1, max_length=200)
    set: dict[str, Real | str | None] = Field(default_factory=dict)

    def model(self) -> QuarterCar:
        return QuarterCar.from_preset(self.preset, label=self.label, **self.set)


class _Band(_Strict):
    """A frequency band [Hz]; the subclasses set the defaults."""

    f_min_hz: Frequency = 0.1
    f_max_hz: Frequency = 100.0

    @model_validator(mode="after")
    def _band(self):
        lo, hi = self.f_min_hz, self.f_max_hz
        if not hi > lo:
            raise ValueError(f"f_max_hz ({hi:g}) must be above f_min_hz ({lo:g})")
        return self


class FrequencyResponseSettings(_Band):
    f_min_hz: Frequency = 0.1
    f_max_hz: Frequency = 100.0
    n_points: int = Field(400, ge=10, le=100_000)
    #: extra inertances [kg] of the first suspension, plotted side by side (theory §1.4); empty for none
    inertances_kg: list[Inertance] = Field(default_factory=lambda: [3.0, 15.0], max_length=MAX_LIST_ITEMS)


class HarmonicSettings(_Band):
    amplitude_m: Amplitude = 0.008
    f_min_hz: Frequency = 0.5
    f_max_hz: Frequency = 15.0
    n_points: int = Field(300, ge=10, le=100_000)
    #: frequencies [Hz] reported in the summary table; empty for none
    report_hz: list[Frequency] = Field(default_factory=lambda: [2.0, 3.0], max_length=MAX_LIST_ITEMS)


class RandomRoadSettings(_Strict):
    classes: list[str] = Field(default_factory=lambda: ["B", "C", "D"], min_length=1, max_length=MAX_LIST_ITEMS)
    speeds_m_s: list[Speed] = Field(
        default_factory=lambda: [10.0, 16.667, 30.0], min_length=1, max_length=MAX_LIST_ITEMS
    )  #: 36, 60, 108 km/h
    headline_class: str = "C"
    headline_speed_m_s: Speed = 16.667

    @field_validator("classes")
    @classmethod
    def _classes(cls, v):
        bad = [c for c in v if c.upper() not in ISO_CLASSES]
        if bad:
            raise ValueError(f"unknown ISO 8608 class(es) {bad}; use A–H")
        return [c.upper() for c in v]

    @field_validator("headline_class")
    @classmethod
    def _headline(cls, v):
        if v.upper() not in ISO_CLASSES:
            raise ValueError(f"unknown ISO 8608 class {v!r}; use A–H")
        return v.upper()


class SimulationSettings(_Strict):
    road: str = "iso:C:16.667:1"
    duration_s: Real = Field(20.0, gt=0)
    sample_rate_hz: Real = Field(1000.0, gt=0)
    #: frequency [Hz] at which a tire-damping law c_t(f) is frozen for the run (default: see simulate())
    tire_damping_frequency_hz: Frequency | None = None


class LoopSettings(_Strict):
    frequency_hz: Frequency = 3.0
    amplitudes_m: list[Amplitude] = Field(
        default_factory=lambda: [0.003, 0.004, 0.005], min_length=1, max_length=MAX_LIST_ITEMS
    )


class Scenario(_Strict):
    """Everything a study run needs; the TOML scenario file maps onto it one to one."""

    title: str = "EMD (ball screw + PMSM) vs conventional oil damper, study A quarter car"
    suspensions: list[SuspensionSpec] = Field(
        default_factory=lambda: [
            SuspensionSpec(label="EMD", preset="li2019_car"),
            SuspensionSpec(label="passive", preset="li2019_car_passive"),
        ],
        min_length=1,
        max_length=MAX_SUSPENSIONS,
    )
    frequency_response: FrequencyResponseSettings = FrequencyResponseSettings()
    harmonic: HarmonicSettings = HarmonicSettings()
    random_road: RandomRoadSettings = RandomRoadSettings()
    simulation: SimulationSettings = SimulationSettings()
    loop: LoopSettings = LoopSettings()

    def __init__(self, **data: Any) -> None:
        """Validate ``data``; :class:`SettingsError` in one line naming the first bad field (``loop.amplitudes_m``)."""
        try:
            super().__init__(**data)
        except ValidationError as e:
            raise SettingsError(f"scenario: {_first_error(e)}") from None

    @classmethod
    def from_toml(cls, path: str | Path) -> Scenario:
        """Read a scenario file; raises :class:`InputFileError` with the offending key."""
        from regensus.files import read_toml

        data = read_toml(path, "scenario")
        try:
            return cls(**data)
        except SettingsError as e:
            raise InputFileError(f"scenario file '{Path(path)}': {str(e).removeprefix('scenario: ')}") from None


@dataclass
class SuspensionResult:
    """All analyses of one suspension."""

    model: QuarterCar
    modes: ModalResult
    inertance_sweep: InertanceSweep
    frequency_response: FrequencyResponse
    harmonic: HarmonicResult  #: sweep at the scenario's amplitude
    random_road: list[RandomRoadStatistics]
    simulation: SimulationResult
    loops: list[ForceLoop]
    #: the EMD's machine (winding resistance known: :func:`~regensus.mechanics.control_laws.preset_machine`), or None
    machine: Machine | None = None

    def electrical_share(self) -> float | None:
        """The share ``1 − c_e / c_sc`` [-] of the power into c_e that the machine delivers to its load (theory
        §10.10; the winding loss deducted, the converter's not): 1 without EM damping (nothing to lose), None
        when c_e > 0 and no machine is known."""
        c_e = float(self.model.params.em_damping)
        if c_e == 0.0:
            return 1.0
        if self.machine is None:
            return None
        return float(self.machine.electrical_power(c_e, 1.0)) / c_e


@dataclass
class StudyResult:
    """Results of :func:`run_study`; ``variants`` are the extra-inertance responses of theory §1.4."""

    scenario: Scenario
    suspensions: list[SuspensionResult]
    variants: list[FrequencyResponse] = field(default_factory=list)
    elapsed_s: float = 0.0  #: wall time of the analyses [s]
    #: the plausibility warnings of the analyses, each with the design it belongs to: ``{"design", "warning"}``
    warnings: list[dict[str, str]] = field(default_factory=list)

    def to_dataframe(self):
        """Headline numbers in long form: ``design, quantity, condition, value, unit`` (``summary.csv``;
        :func:`regensus.studies.tables.long_summary`)."""
        from regensus.studies.tables import long_summary

        return long_summary(self)

    def summary(self) -> list[dict[str, Any]]:
        """Headline numbers, one dict per suspension (units in the keys)."""
        sc = self.scenario
        rows = []
        for r in self.suspensions:
            p = r.model.params
            head = next(
                s
                for s in r.random_road
                if s.road_class == sc.random_road.headline_class.upper()
                and abs(s.speed_m_s - sc.random_road.headline_speed_m_s) < 1e-9
            )
            row = {
                "suspension": r.model.label,
                "preset": next(s.preset for s in sc.suspensions if s.label == r.model.label),
                "c_s_ns_per_m": p.c_s,
                "c_e_ns_per_m": p.em_damping,
                "b_kg": p.inertance,
                "body_mode_hz": float(r.modes.natural_frequencies_hz[0]),
                "wheel_hop_mode_hz": float(r.modes.natural_frequencies_hz[1]),
                "body_damping_ratio": float(r.modes.damping_ratios[0]),
            }
            tag = f"{head.road_class}_at_{sc.random_road.headline_speed_m_s:g}_m_s"
            row.update(
                {
                    f"ba_rms_m_s2_{tag}": head.body_acceleration_rms,
                    f"dtd_rms_m_{tag}": head.tire_deflection_rms,
                    f"sws_rms_m_{tag}": head.suspension_stroke_rms,
                    f"tire_load_rms_n_{tag}": head.tire_load_rms,
                    f"power_absorbed_w_{tag}": head.power_absorbed_w,
                    f"power_motor_w_{tag}": head.power_motor_w,
                }
            )
            share = r.electrical_share()
            if share is not None:
                row[f"power_electrical_w_{tag}"] = share * head.power_motor_w
            for fr in sc.harmonic.report_hz:
                h = harmonic_response(p, fr, sc.harmonic.amplitude_m)
                row[f"ba_rms_m_s2_sine_{fr:g}hz"] = float(h.body_acceleration_rms)
                row[f"power_motor_w_sine_{fr:g}hz"] = float(h.power_motor_w)
                if share is not None:
                    row[f"power_electrical_w_sine_{fr:g}hz"] = share * float(h.power_motor_w)
            row["sim_ba_rms_m_s2"] = r.simulation.rms("body_acceleration")
            row["sim_mean_power_motor_w"] = r.simulation.mean_power_motor_w
            if share is not None:
                row["sim_mean_power_electrical_w"] = share * r.simulation.mean_power_motor_w
            row["sim_energy_relative_residual"] = r.simulation.energy.relative_residual
            for lp in r.loops:
                row[f"loop_c_eq_ns_per_m_{lp.amplitude_m * 1e3:g}mm"] = lp.equivalent_damping
            rows.append(row)
        return rows


#: the study's analyses that are linear (all of them take the damper as c_s + c_e with the inertance b)
LINEAR_ANALYSES = ("modes", "frequency response", "harmonic", "random-road", "simulation", "force loops")


def require_linear_study(model: QuarterCar) -> None:
    """:class:`ParameterError` in one line when ``model``'s damper is nonlinear (theory §10.1): every analysis of
    the study (:data:`LINEAR_ANALYSES`) is linear, so the study refuses it before any runs, naming where the
    nonlinear damper does run."""
    p = model.params
    if not p.damper_is_linear:
        raise ParameterError(
            f"suspension '{model.label}': the study's analyses ({', '.join(LINEAR_ANALYSES)}) are linear, but "
            f"{', '.join(p.nonlinear_elements)} set a nonlinear damper: run it with `regensus simulate` or "
            '`regensus loop`, or a sweep with analysis = "time_domain"; or leave those unset'
        )


def study_steps(scenario: Scenario | None = None) -> int:
    """Number of stages :func:`run_study` runs for ``scenario``: three per suspension.

    The stages of each suspension are its modes and frequency response; its harmonic and
    random-road analysis; its time-domain simulation and force loops.

    Parameters
    ----------
    scenario : Scenario, optional
        The study. Default: :class:`Scenario` ().

    Returns
    -------
    int
        ``3 * len(scenario.suspensions)``.
    """
    return 3 * len((scenario or Scenario()).suspensions)


def run_study(scenario: Scenario | None = None, progress: bool | Callable[[str], None] | None = False) -> StudyResult:
    """Evaluate every analysis of a scenario for each suspension.

    Parameters
    ----------
    scenario : Scenario, optional
        The study. Default: :class:`Scenario` () (li2019_car EMD against li2019_car_passive).
    progress : bool or callable, default False
        ``True``: show a progress bar (stage n of :func:`study_steps`, ETA) on an interactive
        stderr. A function of one message: called before each stage and once more with
        ``"analyses done"`` at the end (:func:`study_steps` + 1 calls), for a caller's own display.

    Returns
    -------
    StudyResult
        Every analysis per suspension; its :meth:`StudyResult.summary` has been checked finite.

    Raises
    ------
    SettingsError
        For a ``scenario`` that is not a :class:`Scenario`, or labels that are not unique.
    PresetError, ParameterError
        For a suspension's unknown preset or bad override (before any analysis runs).
    ResultCheckError
        If a headline number of the summary is not finite.
    """
    if scenario is not None and not isinstance(scenario, Scenario):
        raise SettingsError(
            f"run_study needs a Scenario (regensus.studies.Scenario or Scenario.from_toml(path)), "
            f"got {type(scenario).__name__}"
        )
    if progress is not None and not isinstance(progress, bool) and not callable(progress):
        raise SettingsError(f"progress must be True/False or a function of one message, got {type(progress).__name__}")
    sc = scenario or Scenario()
    if callable(progress):
        return _run_study(sc, progress)
    with progress_bar(study_steps(sc), "study", bool(progress)) as advance:
        started = False

        def tick(msg: str) -> None:  # a message opens a stage and closes the one before it
            nonlocal started
            advance(1 if started else 0, msg)
            started = True

        return _run_study(sc, tick)


def _run_study(sc: Scenario, tick: Callable[[str], None]) -> StudyResult:
    import time

    t0 = time.perf_counter()
    road = parse_road(sc.simulation.road)
    f_fr = np.geomspace(sc.frequency_response.f_min_hz, sc.frequency_response.f_max_hz, sc.frequency_response.n_points)
    f_h = np.linspace(sc.harmonic.f_min_hz, sc.harmonic.f_max_hz, sc.harmonic.n_points)
    labels = [s.label for s in sc.suspensions]
    if len(set(labels)) != len(labels):
        raise SettingsError(f"suspension labels must be unique, got {labels}")
    models = [spec.model() for spec in sc.suspensions]  # every preset and override checked before any analysis
    for m in models:
        require_linear_study(m)
    results, raised = [], []
    for spec, m in zip(sc.suspensions, models):
        with warnings.catch_warnings(record=True) as caught:  # each warning kept with its design, then passed on
            warnings.simplefilter("always", PlausibilityWarning)
            with warnings_about(m.label):  # each warning names its design ("EMD: ISO 8608 class D …")
                results.append(_analyse(sc, spec.preset, m, road, f_fr, f_h, tick))
        for w in caught:
            if issubclass(w.category, PlausibilityWarning):
                text = str(w.message)
                named = text.startswith(f"{m.label}: ")
                raised.append({"design": m.label, "warning": text[len(m.label) + 2 :] if named else text})
                warnings.warn(text, PlausibilityWarning, stacklevel=2)
            else:
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    variants = []
    first = models[0]
    for b in sc.frequency_response.inertances_kg:
        v = first.with_overrides(label=f"{first.label} b = {b:g} kg", b=b)
        variants.append(frequency_response(v, f_fr))
    tick("analyses done")
    result = StudyResult(sc, results, variants, time.perf_counter() - t0, raised)
    for row in result.summary():
        require_finite(
            {k: v for k, v in row.items() if isinstance(v, (int, float)) and not isinstance(v, bool)},
            f"study summary of '{row['suspension']}'",
        )
    return result


def _analyse(
    sc: Scenario, preset: str, m: QuarterCar, road, f_fr, f_h, tick: Callable[[str], None]
) -> SuspensionResult:
    """Every analysis of one suspension ``m`` (of ``preset``)."""
    tick(f"{m.label}: modes and frequency response")
    modes = modal_analysis(m)
    sweep = natural_frequencies_vs_inertance(m)
    fr = frequency_response(m, f_fr)
    tick(f"{m.label}: harmonic and random-road analysis")
    harm = harmonic_response(m.params, f_h, sc.harmonic.amplitude_m)
    rand = [random_road_statistics(m.params, c, v) for c in sc.random_road.classes for v in sc.random_road.speeds_m_s]
    if not any(
        s.road_class == sc.random_road.headline_class.upper()
        and abs(s.speed_m_s - sc.random_road.headline_speed_m_s) < 1e-9
        for s in rand
    ):
        rand.append(random_road_statistics(m.params, sc.random_road.headline_class, sc.random_road.headline_speed_m_s))
    tick(f"{m.label}: time-domain simulation")
    sim = simulate(
        m,
        road,
        sc.simulation.duration_s,
        sc.simulation.sample_rate_hz,
        tire_damping_frequency=sc.simulation.tire_damping_frequency_hz,
    )
    loops = [
        damper_loop(m.damping, m.params.inertance, sc.loop.frequency_hz, a, label=m.label) for a in sc.loop.amplitudes_m
    ]
    machine = preset_machine(preset, m.params) if m.params.em_damping > 0 else None
    return SuspensionResult(m, modes, sweep, fr, harm, rand, sim, loops, machine)


__all__ = ["Scenario", "StudyResult", "SuspensionResult", "run_study", "study_steps", "RegensusError"]
