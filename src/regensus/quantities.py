"""Named quantities: unit and description, shared by the models, the plots and the tables; the column rule."""

from __future__ import annotations

import re

#: quarter-car output name -> (unit, description); the order is the row order of the output matrices
QUARTER_CAR_OUTPUTS: dict[str, tuple[str, str]] = {
    "body_acceleration": ("m/s²", "body acceleration BA = ẍ_s"),
    "tire_deflection": ("m", "dynamic tire deformation DTD = x_g − x_u"),
    "suspension_stroke": ("m", "suspension workspace SWS = x_u − x_s"),
    "tire_load": ("N", "dynamic tire load k_t (x_g − x_u) + c_t (ẋ_g − ẋ_u)"),
    "damper_force": ("N", "damper force F = b (ẍ_u − ẍ_s) + c (ẋ_u − ẋ_s) on the body"),
}

#: the half and full car's body motions and the comfort measures -> SI unit (theory §9)
BODY_MOTION_UNITS: dict[str, str] = {
    "heave_acceleration": "m/s²",
    "pitch_acceleration": "rad/s²",
    "roll_acceleration": "rad/s²",
    "body_acceleration_wk": "m/s²",
    "seat_acceleration": "m/s²",
    "stroke_velocity": "m/s",
}

#: quarter-car state name -> SI unit
QUARTER_CAR_STATE_UNITS: dict[str, str] = {"x_s": "m", "v_s": "m/s", "x_u": "m", "v_u": "m/s"}


def unit_suffix(unit: str) -> str:
    """Column suffix of an SI ``unit``: ``"m/s²"`` → ``"_m_s2"``, ``"N·s/m"`` → ``"_ns_m"``, ``"1"`` → ``""``.

    The unit in lower case with ``/`` → ``_``, ``²`` → ``2``, ``³`` → ``3``, ``·`` and spaces dropped;
    no suffix for a dimensionless quantity (``""``, ``"1"`` or ``"-"``).
    """
    if unit in ("", "1", "-"):
        return ""
    s = unit.replace("²", "2").replace("³", "3").replace("·", "").replace("/", "_").replace(" ", "")
    return "_" + s.lower()


def column_name(name: str, unit: str) -> str:
    """A table column: ``name`` followed by the suffix of ``unit`` (:func:`unit_suffix`): ``("j_a", "A")`` →
    ``"j_a_a"``, ``("tire_load", "N")`` → ``"tire_load_n"``, ``("efficiency", "1")`` → ``"efficiency"``.

    The suffix is always appended: a name that already carries its unit (``stroke_amplitude_m``) is
    given with the unit ``""``.
    """
    return name + unit_suffix(unit)


#: key suffix -> unit, for naming the unit of a result key in human tables (longest suffix first)
_KEY_SUFFIX_UNITS: tuple[tuple[str, str], ...] = (
    ("_ns_per_m", "N·s/m"),
    ("_per_s", "1/s"),
    ("_m_per_km", "m/km"),
    ("_m_s2", "m/s²"),
    ("_m3", "m³"),
    ("_rad_s", "rad/s"),
    ("_ns_m", "N·s/m"),
    ("_m_s", "m/s"),
    ("_kg", "kg"),
    ("_nm", "N·m"),
    ("_deg", "°"),
    ("_ohm", "Ω"),
    ("_hz", "Hz"),
    ("_mm", "mm"),
    ("_wh", "Wh"),
    ("_km", "km"),
    ("_pct", "%"),
    ("_w", "W"),
    ("_j", "J"),
    ("_m", "m"),
    ("_s", "s"),
    ("_n", "N"),
    ("_v", "V"),
    ("_a", "A"),
)
_STAT_SUFFIXES = ("_rms", "_peak", "_amplitude", "_mean", "_max", "_min", "_std")
_DIMENSIONLESS = (
    "efficiency",
    "ratio",
    "relative_residual",
    "damping_ratios",
    "gain",
    "fraction",
    "coefficient",
    "share",
)


def unit_of_key(key: str) -> str:
    """The SI unit a result key stands for: a registered quantity's (:data:`QUANTITIES`:
    ``body_acceleration_peak_gain`` → ``"1/s²"``), else from its suffix (``power_motor_w`` → ``"W"``) or from the
    quantity it names (``body_acceleration_rms`` → ``"m/s²"``); ``""`` when the key gives none (counts, names)."""
    registered = QUANTITIES.get(key) or QUANTITIES.get(strip_condition(key))
    if registered and registered[0]:
        return registered[0]
    k = strip_condition(key).lower()
    if k.endswith(("wh_per_100km", "wh_100km")):  # the JSON's and the column rule's spelling of Wh/100 km
        return "Wh/100 km"
    for suffix, unit in _KEY_SUFFIX_UNITS:
        if k.endswith(suffix) and len(k) > len(suffix):
            return unit
    base = k
    for stat in _STAT_SUFFIXES:
        if base.endswith(stat):
            base = base[: -len(stat)]
            break
    if base in QUARTER_CAR_OUTPUTS:
        return QUARTER_CAR_OUTPUTS[base][0]
    if base in BODY_MOTION_UNITS:
        return BODY_MOTION_UNITS[base]
    padded = f"_{k}_"
    if any(f"_{word}_" in padded for word in _DIMENSIONLESS):  # whole words: "acceleration" is not a "ratio"
        return "1"
    return ""


# ---------------------------------------------------------------------------------------------------------------
# The registry of output quantities: one name per quantity, with its SI unit (docs/nomenclature.md, "Output names")
# ---------------------------------------------------------------------------------------------------------------

#: statistic suffixes a registered quantity may carry (``tire_load`` → ``tire_load_rms``)
_STATISTICS: dict[str, str] = {
    "_rms": "RMS",
    "_peak": "amplitude (zero to peak)",
    "_rms_max_corner": "RMS of the worst corner",
    "_rms_max": "largest RMS",
}


def _registry() -> dict[str, tuple[str, str]]:
    q: dict[str, tuple[str, str]] = {}
    for name, (unit, what) in {
        **QUARTER_CAR_OUTPUTS,
        **{k: (u, k.replace("_", " ")) for k, u in BODY_MOTION_UNITS.items()},
    }.items():
        for stat, how in _STATISTICS.items():
            q[name + stat] = (unit, f"{how} of the {what}")
    q.update(
        {
            # numbers whose unit the name does not say
            "body_acceleration_peak_gain": ("1/s²", "largest |body acceleration / road displacement| gain"),
            "equivalent_damping": ("N·s/m", "equivalent damping from the loop work, ΔW / (π ω A²)"),
            "initial_slope": ("m/m", "profile slope over the IRI's first 11 m (its initial condition)"),
            "efficiency": ("1", "energy efficiency index η (harmonic), or a converter efficiency"),
            "efficiency_dcdc": ("1", "η_DC/DC: the converter's output over input energy"),
            "efficiency_system": ("1", "η_sys: the store's energy over the mechanical input"),
            "measured_efficiency_dcdc": ("1", "η_DC/DC of the published rig measurement"),
            "damping_ratios": ("1", "modal damping ratios ζ"),
            "relative_residual": ("1", "|energy residual| over the run's energy scale"),
            "energy_relative_residual": ("1", "|energy residual| over the run's energy scale"),
            "tire_load_rms_ratio": ("1", "RMS dynamic tire load over the static wheel load"),
            "tire_load_rms_ratio_max": ("1", "RMS dynamic over static tire load of the worst corner"),
            "tire_load_rms_ratio_max_corner": ("1", "RMS dynamic over static tire load of the worst corner"),
            "state_of_charge_end": ("1", "store state of charge at the end of the run"),
            "torque_tracking_error_relative": ("1", "RMS torque tracking error over the RMS reference"),
            "tracking_error_relative": ("1", "RMS torque tracking error over the RMS reference"),
            "tracking_floor_relative": ("1", "tracking error floor set by the PWM ripple"),
            "goal": ("1", "value of the optimisation goal J"),
            "comfort_term": ("1", "comfort term r2 ⟨z̈_s²⟩ of the goal J"),
            "efficiency_term": ("1", "efficiency term −r1 η² of the goal J"),
            "road_holding_term": ("1", "road-holding term r3 ⟨(k_t (z_t − z_g))²⟩ of the goal J"),
            "weights": ("1", "weights r1, r2, r3 of the goal J"),
            "S1": ("1", "first-order Sobol index"),
            "S1_conf": ("1", "confidence half-width of S1"),
            "ST": ("1", "total-order Sobol index"),
            "ST_conf": ("1", "confidence half-width of ST"),
            "low": ("", "lower bound of the parameter (its own unit)"),
            "high": ("", "upper bound of the parameter (its own unit)"),
            "wh_per_100km": ("Wh/100 km", "energy per 100 km"),
            "relative_change": ("1", "design over baseline, minus 1"),
            "capacitance_f": ("F", "capacitance of the bench's supercapacitor"),
            "harvest_fraction": ("1", "motor power over all absorbed power, tires included"),
            "charge_limited_fraction": ("1", "share of the run with the charge-current limit active"),
            "current_limited_fraction": ("1", "share of the run with the converter current limit active"),
            "soc_limited_fraction": ("1", "share of the run with the converter off at the charge limit"),
            "torque_limited_fraction": ("1", "share of the run with the torque limit active"),
            "voltage_limited_fraction": ("1", "share of the run with the DC-link over-voltage cap active"),
            # the rig study's equivalent dampings [N·s/m]
            "measured_emd": ("N·s/m", "published equivalent damping of the EMD"),
            "measured_oil_damper": ("N·s/m", "published equivalent damping of the oil damper"),
            "simulated_emd": ("N·s/m", "simulated equivalent damping of the EMD"),
            "simulated_emd_chain": ("N·s/m", "simulated equivalent damping of the EMD with its chain"),
            "fitted_emd": ("N·s/m", "equivalent damping with the fitted friction"),
            "linear_oil_damper": ("N·s/m", "the oil damper's linear coefficient"),
            "friction_c_eq": ("N·s/m", "equivalent damping of the friction"),
            "coulomb_c_eq_per_newton": ("N·s/m/N", "equivalent damping per newton of Coulomb friction"),
            "residual": ("N·s/m", "fitted minus measured equivalent damping"),
            "residual_without_friction": ("N·s/m", "simulated minus measured equivalent damping, no friction"),
            # chain ledger [J] (the harvesting chain's energy accounting, theory §3.4)
            **{f"{k}_j": ("J", f"energy: {k.replace('_', ' ')}") for k in CHAIN_LEDGER_TERMS},
        }
    )
    #: text, counts, flags, paths and containers: no unit
    for name in (
        "preset",
        "model",
        "name",
        "title",
        "notes",
        "source",
        "description",
        "road",
        "road_class",
        "tracks",
        "fidelity",
        "conduction_mode",
        "mode_names",
        "samples",
        "format",
        "csv",
        "png",
        "svg",
        "timeseries",
        "report",
        "output",
        "files",
        "summary",
        "warnings",
        "deprecated_keys",
        "corners",
        "energy",
        "segments",
        "segment_count",
        "label",
        "kind",
        "method",
        "law",
        "gains",
        "design",
        "suspension",
        "case",
        "feasible",
        "on_bound",
        "settings",
        "goal_definition",
        "goal_terms",
        "grid",
        "pso",
        "pareto",
        "runs",
        "harvester",
        "parameters",
        "sobol",
        "output",
        "normalised_coefficients",
        "efficiency_normalised",
        "friction_fit",
        "loops",
        "power",
        "tracking",
        "n_points",
        "profile",
        "route",
        "iso_class_equivalent",
        "n_evaluations",
        "dataset",
        "result",
        "rows",
        "schema",
        "values",
        "chunk_warnings",
        "chunks_computed",
        "chunks_recomputed",
        "chunks_skipped",
        "designs_computed",
        "designs_failed",
        "engine",
        "engine_reason",
        "evaluations",
        "manifest",
        "n_chunks",
        "n_designs",
        "outputs",
        "scheduler",
        "machine",
        "self_powered",
        "algorithm",
        "n_gen",
        "pop_size",
        "seed",
        "adaptive",
        "points_per_variable",
        "c1",
        "c2",
        "w",
        "version",
        "created",
        "fmu",
        "variables",
        "substeps",
        "figures",
        "tables",
        "parameter",
        "corner",
        "mode",
        "metric",
        # long (tidy) tables: the value's unit is the row's ``unit``
        "quantity",
        "condition",
        "value",
        "unit",
        "value_design",
        "value_baseline",
        "derivative",
        "normalised",
        "model_identifier",
        "guid",
        "fmi_version",
        "fmi_type",
        "binary",
        "sources",
        "inputs",
        "parameter_units",
        "harvested_power",
        "front",
        "warning",
        "warning_count",
        "integrator_steps",
        "rejected_steps",
        "laws",
        "index",
        "pareto_labels",
        "pareto_objectives",
        "wheel_lifts",
        "wheel_lifting",
        "tire_leaves_road",
        "recommended",
        "verdict",
        "winner",
        "tolerance",
    ):
        q.setdefault(name, ("", name.replace("_", " ")))
    return q


#: the harvesting chain's energy-ledger rows of losses and outputs (theory §3.4); their JSON keys end in ``_j``
CHAIN_LEDGER_TERMS = (
    "copper",
    "damper_cs",
    "freewheel_diode",
    "friction",
    "generator",
    "inductor",
    "load_resistor",
    "rectifier_diodes",
    "screw_loss",
    "shaft_work",
    "store",
    "store_resistance",
    "switch",
    "tire_ct",
)

#: canonical output name → (SI unit, description); unit ``""`` for a text, count, flag, path or container
QUANTITIES: dict[str, tuple[str, str]] = _registry()

#: the unit suffixes of the column rule (:func:`unit_suffix`) and their units, longest first
UNIT_SUFFIXES: tuple[tuple[str, str], ...] = tuple(
    (s, u)
    for s, u in _KEY_SUFFIX_UNITS
    if s != "_ns_per_m"  # "_ns_per_m" is the deprecated spelling of "_ns_m"
)

#: endings of dimensionless names (the column rule gives them no unit suffix)
DIMENSIONLESS_SUFFIXES: tuple[str, ...] = (
    "_damping_ratio",
    "_ratio",
    "_fraction",
    "_relative",
    "_relative_residual",
    "_relative_difference",
    "_efficiency",
    "_normalised",
)

#: the statistics a sweep takes of each output over its frequencies or runs (``efficiency_mean``)
_SWEEP_AGGREGATES: tuple[str, ...] = ("_mean", "_max", "_min", "_std")

#: a condition tag at the end of a summary key: ``_C_at_16.667_m_s``, ``_sine_2hz``, ``_3mm``, ``_at_1hz``
_CONDITION_TAG = re.compile(r"_(?:[A-H]_at_[0-9.]+_m_s|sine_[0-9.]+hz|[0-9.]+mm|at_[0-9.]+hz)$")


def strip_condition(key: str) -> str:
    """``key`` without its condition tag (``power_motor_w_C_at_16.667_m_s`` → ``power_motor_w``)."""
    return _CONDITION_TAG.sub("", key)


def follows_column_rule(key: str) -> bool:
    """Whether a result key is a registered quantity (:data:`QUANTITIES`) or ends in a registered unit suffix
    (:data:`UNIT_SUFFIXES`), after its condition tag (:func:`strip_condition`) is taken off."""
    base = strip_condition(key)
    if base in QUANTITIES or key in QUANTITIES:
        return True
    for agg in _SWEEP_AGGREGATES:  # a sweep's window statistic of an output: power_motor_w_mean
        if base.endswith(agg) and len(base) > len(agg) and follows_column_rule(base[: -len(agg)]):
            return True
    k = base.lower()
    if k.endswith(("wh_per_100km", "wh_100km")) or k.endswith(DIMENSIONLESS_SUFFIXES) or k.startswith("shape_"):
        return True  # shape_<dof>: a mode shape's component, max |·| = 1
    return any(k.endswith(s) and len(k) > len(s) for s, _ in UNIT_SUFFIXES)


# ---------------------------------------------------------------------------------------------------------------
# Renamed keys: the old name is kept beside the new one for one release (docs/nomenclature.md, "Deprecated keys")
# ---------------------------------------------------------------------------------------------------------------

#: old key → new key, wherever the old key appears in an output (a dotted ``parent.key`` applies inside that parent)
RENAMED_KEYS: dict[str, str] = {
    # simulate (quarter car, half and full car): a mean power is named as in random and harmonic
    "power_motor_mean_w": "power_motor_w",
    "power_damper_mean_w": "power_damper_w",
    "power_tire_mean_w": "power_tire_w",
    "road_power_mean_w": "power_road_w",
    # study laws and simulate --control max-harvest: the EMD's mean absorbed power c ṡ² is power_motor_w (it is not
    # all harvested: the winding takes its share), its electrical output power_electrical_w
    "power_harvested_mean_w": "power_motor_w",
    "power_electrical_mean_w": "power_electrical_w",
    # the column rule's N·s/m suffix is _ns_m (quantities.unit_suffix)
    "c_t_used_ns_per_m": "c_t_used_ns_m",
    "damping_set_ns_per_m": "damping_set_ns_m",
    "c_s_ns_per_m": "c_s_ns_m",
    "c_e_ns_per_m": "c_e_ns_m",
    "c_t_ns_per_m": "c_t_ns_m",
    # route (and study vehicle's route_*): the mean motor power ∫ c_e ṡ² dt / T named as everywhere else; the
    # largest tire load ratio is the worst corner's
    "mean_power_w": "power_motor_w",
    "route_mean_power_w": "route_power_motor_w",
    "tire_load_rms_ratio_max": "tire_load_rms_ratio_max_corner",
    # run: the summary's names are the quantities' own
    "sim_ba_rms_m_s2": "sim_body_acceleration_rms_m_s2",
    "sim_mean_power_motor_w": "sim_power_motor_w",
    "sim_mean_power_electrical_w": "sim_power_electrical_w",
    # the harvesting chain's ledger: its terms in J, as the linear ledger's
    **{
        f"energy.{k}": f"energy.{k}_j"
        for k in (
            *CHAIN_LEDGER_TERMS,
            "road_work",
            "stored_change",
            "residual",
        )
    },
}

#: old key prefix → new prefix, for the keys of the study summaries that end in a condition tag
RENAMED_PREFIXES: dict[str, str] = {
    # run
    "ba_rms_m_s2_": "body_acceleration_rms_m_s2_",
    "dtd_rms_m_": "tire_deflection_rms_m_",
    "sws_rms_m_": "suspension_stroke_rms_m_",
    "loop_c_eq_ns_per_m_": "loop_c_eq_ns_m_",
    # study vehicle (the stroke and the tire load ratio are the worst corner's)
    "wk_rms_m_s2_": "body_acceleration_wk_rms_m_s2_",
    "heave_rms_m_s2_": "heave_acceleration_rms_m_s2_",
    "stroke_rms_m_": "suspension_stroke_rms_max_corner_m_",
    "tire_load_ratio_max_": "tire_load_rms_ratio_max_corner_",
}

#: CSV columns renamed, old → new: the old column is kept beside the new one for one release
DEPRECATED_COLUMNS: dict[str, str] = {
    "c_s_ns_per_m": "c_s_ns_m",  # bench-sweep: bench_steps.csv, bench_energy.csv, bench_signals.parquet
    "c_t_ns_per_m": "c_t_ns_m",  # bench-sweep: bench_steps.csv
}

#: a half or full car's top-level random-road statistics are its worst corner's (``random`` on a vehicle preset)
WORST_CORNER_KEYS: dict[str, str] = {
    "suspension_stroke_rms": "suspension_stroke_rms_max_corner_m",
    "tire_deflection_rms": "tire_deflection_rms_max_corner_m",
    "tire_load_rms": "tire_load_rms_max_corner_n",
}


#: the law study's damping bounds carry their unit (``study laws``, top level)
LAW_STUDY_KEYS: dict[str, str] = {"c_min": "c_min_ns_m", "c_max": "c_max_ns_m"}


def new_key(key: str, parent: str = "", renames: dict[str, str] | None = None) -> str | None:
    """The new name of a deprecated ``key`` (inside the mapping named ``parent``), None when it is not renamed."""
    table = renames if renames is not None else RENAMED_KEYS
    if parent and f"{parent}.{key}" in table:
        return table[f"{parent}.{key}"].rsplit(".", 1)[-1]
    if key in table:
        return table[key]
    if renames is None:
        for old, new in RENAMED_PREFIXES.items():
            if key.startswith(old) and len(key) > len(old):
                return new + key[len(old) :]
    return None


def with_new_keys(
    data: dict, top_level: dict[str, str] | None = None, keep_old: bool = True
) -> tuple[dict, dict[str, str]]:
    """``data`` with each deprecated key followed by its new name (:data:`RENAMED_KEYS`, :data:`RENAMED_PREFIXES`
    and the mapping ``top_level``, which applies to the top level only), recursively through mappings and lists;
    and the ``{old: new}`` mapping of the keys renamed (``parent.old`` for a key renamed inside ``parent``).

    ``keep_old=False`` gives the new names alone (the human tables). A new key already present is left as it is.
    """
    found: dict[str, str] = {}

    def walk(obj, parent: str, top: bool):
        if isinstance(obj, list):
            return [walk(x, parent, False) for x in obj]
        if not isinstance(obj, dict):
            return obj
        out: dict = {}
        for k, v in obj.items():
            k = str(k)
            new = (top_level or {}).get(k) if top else None
            new = new or new_key(k, parent)
            v = walk(v, k, False)
            if new is None or new in obj:
                out[k] = v
                continue
            if keep_old:
                out[k] = v
            out[new] = v
            scoped = f"{parent}.{k}" in RENAMED_KEYS
            found[f"{parent}.{k}" if scoped else k] = f"{parent}.{new}" if scoped else new
        return out

    return walk(data, "", True), found


def with_deprecations(data: dict, top_level: dict[str, str] | None = None) -> dict:
    """``data`` with its renamed keys' new names beside the old ones (:func:`with_new_keys`) and, when any was
    renamed, ``deprecated_keys`` (old → new): the shape of every JSON output (stdout and ``summary.json``)."""
    out, found = with_new_keys(data, top_level)
    return {**out, "deprecated_keys": found} if found else out
