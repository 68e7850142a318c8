"""The study's headline numbers as tables: the long (tidy) summary of ``summary.csv``."""

from __future__ import annotations

import re
from typing import TYPE_CHECKING

from regensus.errors import SettingsError

if TYPE_CHECKING:
    import pandas as pd


#: summary-key prefix → quantity of the long summary (the metric's name, without its unit) and the condition
#: kind: "parameter", "modal", "random" (rest of the key: CLASS_at_SPEED_m_s), "harmonic" (sine_Fhz),
#: "simulation", "loop" (Amm)
_LONG = (
    ("c_s_ns_per_m", "c_s", "parameter"),
    ("c_e_ns_per_m", "c_e", "parameter"),
    ("b_kg", "b", "parameter"),
    ("body_mode_hz", "body_natural_frequency", "modal"),
    ("wheel_hop_mode_hz", "wheel_hop_natural_frequency", "modal"),
    ("body_damping_ratio", "body_damping_ratio", "modal"),
    ("ba_rms_m_s2", "body_acceleration_rms", "road"),
    ("dtd_rms_m", "tire_deflection_rms", "road"),
    ("sws_rms_m", "suspension_stroke_rms", "road"),
    ("tire_load_rms_n", "tire_load_rms", "road"),
    ("power_absorbed_w", "power_absorbed", "road"),
    ("power_motor_w", "power_motor", "road"),
    ("power_electrical_w", "power_electrical", "road"),
    ("sim_ba_rms_m_s2", "body_acceleration_rms", "simulation"),
    ("sim_mean_power_motor_w", "power_motor", "simulation"),
    ("sim_mean_power_electrical_w", "power_electrical", "simulation"),
    ("sim_energy_relative_residual", "energy_relative_residual", "simulation"),
    ("loop_c_eq_ns_per_m", "loop_equivalent_damping", "loop"),
)
#: columns of the long summary (``summary.csv``, :func:`long_summary`)
LONG_COLUMNS = ("design", "quantity", "condition", "value", "unit")


def summary_condition(kind: str, rest: str, scenario) -> str:
    """The condition label of a summary key: ``"ISO C 60 km/h"``, ``"harmonic 2 Hz 8 mm"``,
    ``"simulated iso:C:16.667:1 20 s"``, ``"loop 3 Hz 4 mm"``, ``"modal analysis"``, ``"parameter"``."""
    if kind == "parameter":
        return "parameter"
    if kind == "modal":
        return "modal analysis"
    if kind == "simulation":
        return f"simulated {scenario.simulation.road} {scenario.simulation.duration_s:g} s"
    m = re.fullmatch(r"([A-H])_at_([\d.]+)_m_s", rest)
    if m:
        return f"ISO {m[1]} {float(m[2]) * 3.6:.4g} km/h"
    m = re.fullmatch(r"sine_([\d.]+)hz", rest)
    if m:
        return f"harmonic {m[1]} Hz {scenario.harmonic.amplitude_m * 1e3:g} mm"
    m = re.fullmatch(r"([\d.]+)mm", rest)
    if m and kind == "loop":
        return f"loop {scenario.loop.frequency_hz:g} Hz {m[1]} mm"
    return rest


def long_summary(result, summary: list[dict] | None = None) -> pd.DataFrame:
    """The study's headline numbers in long (tidy) form, as ``summary.csv``.

    Parameters
    ----------
    result : StudyResult
        A study's results (:func:`~regensus.studies.scenario.run_study`).
    summary : list of dict, optional
        ``result.summary()``, if already computed.

    Returns
    -------
    pandas.DataFrame
        Columns ``design, quantity, condition, value, unit``: one row per design × metric × condition.
        ``quantity`` is the metric's name without its unit (``body_acceleration_rms``), ``condition`` the
        analysis condition (``ISO C 60 km/h``, ``harmonic 2 Hz 8 mm``, ``simulated iso:C:16.667:1 20 s``,
        ``loop 3 Hz 4 mm``, ``modal analysis``, ``parameter``), ``value`` the number in SI units and ``unit`` its
        unit (:func:`regensus.quantities.unit_of_key`; ``"1"`` when dimensionless). The values are those of
        :meth:`StudyResult.summary` (``summary.json``), bit for bit.

    Raises
    ------
    SettingsError
        For a ``result`` that is not a StudyResult.
    """
    import pandas as pd

    from regensus.quantities import unit_of_key

    if not (callable(getattr(result, "summary", None)) and hasattr(result, "scenario")):  # a StudyResult
        raise SettingsError(f"long_summary needs the StudyResult of run_study, got {type(result).__name__}")
    rows = []
    prefixes = sorted(_LONG, key=lambda q: -len(q[0]))
    for row in summary if summary is not None else result.summary():
        for key, value in row.items():
            if key in ("suspension", "preset"):
                continue
            hit = next((q for q in prefixes if key == q[0] or key.startswith(q[0] + "_")), None)
            prefix, quantity, kind = hit if hit else (key, key, "")
            condition = summary_condition(kind, key[len(prefix) + 1 :], result.scenario)
            rows.append((row["suspension"], quantity, condition, float(value), unit_of_key(prefix)))
    return pd.DataFrame(rows, columns=list(LONG_COLUMNS))
