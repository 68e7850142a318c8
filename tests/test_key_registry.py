"""Issue 24, one naming and unit scheme: every key of every command's JSON and every column of its CSV tables is a
registered quantity or follows the column rule (a registered unit suffix), renamed keys keep their old name for one
release with the same value and a correct ``deprecated_keys`` map, and every speed option reads m/s or ``kmh``."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest

from cli_helpers import run_error, runner
from regensus.cli import app
from regensus.quantities import (
    DEPRECATED_COLUMNS,
    LAW_STUDY_KEYS,
    QUANTITIES,
    RENAMED_KEYS,
    RENAMED_PREFIXES,
    WORST_CORNER_KEYS,
    follows_column_rule,
    unit_of_key,
    with_new_keys,
)

SEDAN = "generic_sedan_emd"
GOLDEN = Path(__file__).parent / "golden"

#: mappings whose keys are names (corners, parameters, files, outputs), not quantities: their values are walked
NAME_KEYED = {
    "corners",
    "normalised_coefficients",
    "efficiency_normalised",
    "on_bound",
    "files",
    "deprecated_keys",
    "parameters",  # the FMU's parameters: the preset's symbols (nomenclature (a))
    "parameter_units",
}

ROUTE = """title = "registry route"
[[segment]]
label = "a"
road_class = "C"
speed_m_s = 20.0
length_m = 500.0
"""


def _profile(path):
    import numpy as np

    x = np.arange(0.0, 40.0, 0.25)
    path.write_text("distance,height\n" + "\n".join(f"{a},{0.005 * np.sin(a)}" for a in x), encoding="utf-8")
    return path


def commands(tmp):
    """The commands with --json output, on small fast inputs: (name, args, folder of CSV tables or None)."""
    route = tmp / "route.toml"
    route.write_text(ROUTE, encoding="utf-8")
    return [
        ("modes", ["modes"], None),
        ("modes vehicle", ["modes", "-p", SEDAN], None),
        ("modes half", ["modes", "-p", SEDAN, "--model", "half"], None),
        ("harmonic", ["harmonic", "-f", "2", "-a", "0.01"], None),
        ("random", ["random", "-c", "C", "-u", "16.667"], None),
        ("random vehicle", ["random", "-p", SEDAN, "-c", "C", "-u", "60kmh"], None),
        ("random half", ["random", "-p", SEDAN, "--model", "half", "-c", "C", "-u", "20"], None),
        ("loop", ["loop", "-f", "3", "-a", "0.004"], None),
        ("response", ["response", "-o", str(tmp / "resp")], tmp / "resp"),
        ("simulate", ["simulate", "--road", "iso:C:60kmh:1", "--duration", "1"], None),
        ("simulate vehicle", ["simulate", "-p", SEDAN, "--road", "iso:C:20:1", "--duration", "0.5"], None),
        (
            "simulate chain",
            [
                "simulate",
                "-p",
                "li2019_rig",
                "--road",
                "sine:3:0.008",
                "--control",
                "constant:1000",
                "--fidelity",
                "averaged",
                "--duration",
                "2",
            ],
            None,
        ),
        ("iri", ["iri", str(_profile(tmp / "profile.csv"))], None),
        ("fmu export", ["fmu", "export", "-p", "li2019_car", "-o", str(tmp / "q.fmu")], None),
        ("route", ["route", str(route)], None),
        ("route quarter", ["route", str(route), "-p", "li2019_car"], None),
        (
            "sensitivity",
            ["sensitivity", "--points", "8", "--sobol-samples", "0", "-o", str(tmp / "sens")],
            tmp / "sens",
        ),
        (
            "optimize",
            ["optimize", "--generations", "2", "--pop-size", "6", "--grid-points", "11", "-o", str(tmp / "opt")],
            tmp / "opt",
        ),
        (
            "study laws",
            ["study", "laws", "--laws", "constant:1500", "-t", "1", "-o", str(tmp / "laws")],
            tmp / "laws",
        ),
        (
            "study vehicle",
            ["study", "vehicle", "--classes", "C", "--speeds", "60kmh", "--duration", "1", "-o", str(tmp / "veh")],
            tmp / "veh",
        ),
    ]


def walk_keys(obj, parent=""):
    """(parent, key) of every mapping key in a JSON document, except the keys of name-keyed mappings."""
    if isinstance(obj, list):
        for x in obj:
            yield from walk_keys(x, parent)
    elif isinstance(obj, dict):
        for k, v in obj.items():
            if parent not in NAME_KEYED:
                yield parent, k
            yield from walk_keys(v, k if parent not in NAME_KEYED else parent)


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("registry")
    out = {}
    for name, args, folder in commands(tmp):
        res = runner.invoke(app, [*args, "--json"])
        assert res.exit_code == 0, (name, res.output)
        out[name] = (json.loads(res.stdout), folder)
    return out


def test_every_json_key_is_registered_or_follows_the_column_rule(outputs):
    # a deprecated key is kept for one release beside its new name (checked in the deprecated_keys test)
    bad = sorted(
        {
            (name, f"{p}.{k}" if p else k)
            for name, (d, _) in outputs.items()
            for p, k in walk_keys(d)
            if not follows_column_rule(k)
            and k not in d.get("deprecated_keys", {})
            and f"{p}.{k}" not in d.get("deprecated_keys", {})
        }
    )
    assert not bad, "\n".join(map(str, bad))


def test_every_csv_column_is_registered_or_follows_the_column_rule(outputs):
    seen, bad = 0, []
    for name, (_, folder) in outputs.items():
        for path in sorted(folder.glob("*.csv")) if folder is not None else []:
            with path.open(encoding="utf-8") as f:
                header = next(csv.reader(f))
            seen += 1
            bad += [(name, path.name, c) for c in header if not follows_column_rule(c) and c not in DEPRECATED_COLUMNS]
            for old, new in DEPRECATED_COLUMNS.items():  # an old column is kept beside its new name
                assert old not in header or new in header, (path.name, old)
    assert seen >= 8, seen  # the response, sensitivity, optimize and vehicle study tables were read
    assert not bad, "\n".join(map(str, bad))


def test_the_registry_gives_the_issue_s_units():
    # issue 24: these were shown with unit "1" or none
    assert unit_of_key("body_acceleration_peak_gain") == "1/s²"  # (m/s²)/m
    assert unit_of_key("equivalent_damping") == "N·s/m"
    assert unit_of_key("natural_frequencies_hz") == "Hz"
    assert unit_of_key("initial_slope") == "m/m"
    assert unit_of_key("tire_load_rms_max_corner_n") == "N"
    assert unit_of_key("power_motor_w_C_at_16.667_m_s") == "W"  # the condition tag's "_m_s" is not the unit
    assert all(isinstance(u, str) and d for u, d in QUANTITIES.values())


def test_deprecated_keys_carry_the_old_key_with_the_same_value(outputs):
    checked = 0
    for name, (d, _) in outputs.items():
        dep = d.get("deprecated_keys", {})
        for old, new in dep.items():
            scoped = old in RENAMED_KEYS and "." in old  # "energy.copper": inside the mapping "energy"
            parent, o = old.split(".", 1) if scoped else ("", old)
            n = new.split(".", 1)[1] if scoped else new
            holders = [x for p, x in _mappings(d) if o in x and (not parent or p == parent)]
            if old in WORST_CORNER_KEYS and name.startswith("random"):
                holders = [d]  # a top-level rename: the corners keep their own names
            assert holders, (name, old)
            for x in holders:
                assert n in x, (name, old, new)
                a, b = x[o], x[n]
                assert a == b or (isinstance(a, float) and math.isclose(a, b, rel_tol=0, abs_tol=0)), (name, old)
                checked += 1
            # the mapping is the registry's
            expect = RENAMED_KEYS.get(old) or WORST_CORNER_KEYS.get(old) or LAW_STUDY_KEYS.get(old)
            if expect is None:
                pre = next(p for p in RENAMED_PREFIXES if old.startswith(p))
                expect = RENAMED_PREFIXES[pre] + old[len(pre) :]
            assert new == expect, (name, old, new)
    assert checked >= 20, checked


def _mappings(obj, parent=""):
    if isinstance(obj, list):
        for x in obj:
            yield from _mappings(x, parent)
    elif isinstance(obj, dict):
        yield parent, obj
        for k, v in obj.items():
            if k != "deprecated_keys":
                yield from _mappings(v, k)


def test_the_renames_the_issue_names(outputs):
    sim = outputs["simulate"][0]
    assert sim["power_motor_w"] == sim["power_motor_mean_w"] and sim["c_t_used_ns_m"] == sim["c_t_used_ns_per_m"]
    # a mean power of simulate has random's name: the same quantity on the same road agrees within the run's
    # statistical error (1 s of class C: 20 % covers it; the oracle is the spectral integral)
    rnd = outputs["random"][0]
    assert abs(sim["power_motor_w"] / rnd["power_motor_w"] - 1) < 0.3
    veh = outputs["random vehicle"][0]
    corners = veh["corners"].values()
    for old, new in WORST_CORNER_KEYS.items():
        assert veh[new] == veh[old] == max(c[old] for c in corners)  # the worst corner's, exactly
        assert veh["deprecated_keys"][old] == new
    vs = outputs["simulate vehicle"][0]
    assert vs["energy"]["residual_j"] == vs["energy_residual_j"]  # nested ledger, as the quarter car's
    assert vs["power_road_w"] == vs["road_power_mean_w"]
    chain = outputs["simulate chain"][0]
    assert chain["energy"]["copper_j"] == chain["energy"]["copper"]
    assert chain["deprecated_keys"]["energy.copper"] == "energy.copper_j"
    half = outputs["modes half"][0]["mode_names"]
    full = outputs["modes vehicle"][0]["mode_names"]
    assert {"wheel_hop_front", "wheel_hop_rear"} <= set(half) and {"wheel_hop_front", "wheel_hop_rear"} <= set(full)
    laws = outputs["study laws"][0]
    from regensus.mechanics.control_laws import DEFAULT_C_MAX

    assert laws["c_max_ns_m"] == laws["c_max"] == DEFAULT_C_MAX == 10000.0  # one default bound [N·s/m] everywhere
    assert laws["laws"][0]["power_motor_w"] == laws["laws"][0]["power_harvested_mean_w"]
    with (outputs["study laws"][1] / "laws.csv").open(encoding="utf-8") as f:
        header = next(csv.reader(f))
    assert "warning_count" in header and "warnings" not in header  # a count, named as one
    assert {"power_motor_w", "body_acceleration_rms_m_s2"} <= set(header) and "a_rms_m_s2" not in header
    study = outputs["study vehicle"][0]
    assert [r["preset"] for r in study["summary"]] == [SEDAN, "generic_sedan"]  # was "" for both
    row = study["summary"][0]
    tag = "C_at_16.6667_m_s"  # 60kmh
    assert row[f"body_acceleration_wk_rms_m_s2_{tag}"] == row[f"wk_rms_m_s2_{tag}"]
    assert row[f"suspension_stroke_rms_max_corner_m_{tag}"] == row[f"stroke_rms_m_{tag}"]


def test_human_tables_show_new_names_only():
    res = runner.invoke(app, ["simulate", "--duration", "1"])
    assert res.exit_code == 0, res.output
    assert "power_motor_w" in res.stdout and "power_motor_mean_w" not in res.stdout
    assert "c_t_used_ns_m" in res.stdout and "ns_per_m" not in res.stdout


def test_with_new_keys_is_idempotent_and_scoped():
    d, found = with_new_keys({"copper": 1.0, "energy": {"copper": 2.0}, "power_motor_mean_w": 3.0})
    assert d == {
        "copper": 1.0,
        "energy": {"copper": 2.0, "copper_j": 2.0},
        "power_motor_mean_w": 3.0,
        "power_motor_w": 3.0,
    }
    assert found == {"energy.copper": "energy.copper_j", "power_motor_mean_w": "power_motor_w"}
    again, found2 = with_new_keys(d)
    assert again == d and found2 == {}  # the new keys already there: nothing added twice


# ------------------------------------------------------------------------------------------------ speeds
def test_kmh_parser():
    from regensus.roads.checks import parse_speed, parse_speeds

    # oracle: 60 km/h = 60 000 m / 3600 s = 16.6̄ m/s (1e-12: a division's rounding)
    assert abs(parse_speed("60kmh") - 16.6666666666666667) < 1e-12
    assert abs(parse_speed("60 km/h") - 50.0 / 3.0) < 1e-12
    assert parse_speed("16.667") == 16.667 and parse_speed("20m/s") == 20.0
    assert parse_speeds("36kmh,20, 108kmh") == pytest.approx([10.0, 20.0, 30.0], rel=1e-15)


def test_a_kmh_speed_is_the_m_s_speed():
    # oracle: the same speed typed two ways gives the same spectral result (1e-12)
    a = json.loads(runner.invoke(app, ["random", "-c", "C", "-u", "72kmh", "--json"]).stdout)
    b = json.loads(runner.invoke(app, ["random", "-c", "C", "-u", "20", "--json"]).stdout)
    assert abs(a["power_motor_w"] / b["power_motor_w"] - 1) < 1e-12 and a["speed_m_s"] == pytest.approx(20, 1e-15)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["random", "-c", "C", "-u", "60mph"], "kmh"),
        (["random", "-c", "C", "-u", "fast"], "m/s"),
        (["random", "-c", "C", "-u", "-5"], "> 0"),
        (["random", "-c", "C", "-u", "nan"], "finite"),
        (["random", "-c", "C", "-u", "1e400"], "finite"),
        (["random", "-c", "C", "-u", "600kmh"], "<= 150"),
        (["simulate", "--road", "iso:C:60kph"], "speed"),
        (["study", "vehicle", "--speeds", "10,,x", "--duration", "1"], "--speeds"),
        (["study", "vehicle", "--speeds", ",", "--duration", "1"], "empty"),
        (["sensitivity", "--speed", "20kmhh"], "--speed"),
        (["optimize", "--speed", "20"], "NSGA-II"),
    ],
)
def test_bad_speeds_are_refused_in_one_line(args, message):
    assert message in run_error(*args)


def test_a_bare_kmh_lookalike_warns():
    res = runner.invoke(app, ["random", "-c", "C", "-u", "108"])
    assert res.exit_code == 0, res.output
    assert "read as 108 m/s" in res.stderr and "108kmh" in res.stderr


def _parameter_names() -> set[str]:
    from regensus.parameters.electrical import electrical_info
    from regensus.parameters.suspension import parameter_info

    return set(parameter_info()) | set(electrical_info())


@pytest.mark.parametrize("path", sorted(p.name for p in GOLDEN.glob("*.json") if not p.name.startswith("presets")))
def test_golden_outputs_follow_the_registry(path):
    # the recorded JSON of run, rig-efficiency, bench-sweep, sweep, optimize, sensitivity and the chain's simulate
    # (tests/test_golden_cli.py) walked as the commands above: every key registered, a sweep's or optimum's
    # parameter columns named as the parameters
    d = json.loads((GOLDEN / path).read_text(encoding="utf-8"))
    dep = d.get("deprecated_keys", {})
    names = _parameter_names()
    bad = [
        (p, k)
        for p, k in walk_keys(d)
        if not follows_column_rule(k) and k not in names and k not in dep and f"{p}.{k}" not in dep
    ]
    assert not bad, bad
