"""Hostile pass of issue 24's naming and units (speeds in m/s with ``kmh``, the registry, deprecated keys): each
case is CLI arguments and an expected outcome, run in-process (tests/cli_helpers.py).

Outcomes: ``("ok", check)`` exit 0 and ``check(json)`` holds; ``("refused", text)`` exit 2, exactly one stderr
line containing ``text``, no traceback; ``("warns", text)`` exit 0 with a ``warning:`` line containing ``text``.
"""

from __future__ import annotations

import json

import pytest

from cli_helpers import run_main, runner
from regensus.cli import app

SEDAN = "generic_sedan_emd"
KMH = 1.0 / 3.6  # oracle: 1 km/h = 1000 m / 3600 s


def speed_is(u_m_s, rel=1e-12):
    """The result's speed_m_s is ``u_m_s`` (rel 1e-12: one division's rounding)."""
    return lambda d: abs(d["speed_m_s"] / u_m_s - 1) < rel


def road_reads(text):
    return lambda d: text in d["road"]


def has_deprecated(old, new):
    return lambda d: d["deprecated_keys"].get(old) == new and d[old] == d[new]


# ------------------------------------------------------------------------------------ random --speed: forms
RANDOM = ["random", "-c", "C"]
CASES: list[tuple[str, list[str], tuple]] = [
    ("bare m/s", [*RANDOM, "-u", "16.667"], ("ok", speed_is(16.667))),
    ("kmh", [*RANDOM, "-u", "60kmh"], ("ok", speed_is(60 * KMH))),
    ("KMH upper case", [*RANDOM, "-u", "60KMH"], ("ok", speed_is(60 * KMH))),
    ("km/h written out", [*RANDOM, "-u", "60km/h"], ("ok", speed_is(60 * KMH))),
    ("km/h with a space", [*RANDOM, "-u", "60 km/h"], ("ok", speed_is(60 * KMH))),
    ("m/s written out", [*RANDOM, "-u", "20m/s"], ("ok", speed_is(20.0))),
    ("m_s suffix", [*RANDOM, "-u", "20m_s"], ("ok", speed_is(20.0))),
    ("exponent", [*RANDOM, "-u", "2e1"], ("ok", speed_is(20.0))),
    ("leading dot", [*RANDOM, "-u", ".5"], ("ok", speed_is(0.5))),
    ("plus sign", [*RANDOM, "-u", "+20"], ("ok", speed_is(20.0))),
    ("trailing dot kmh", [*RANDOM, "-u", "72.kmh"], ("ok", speed_is(20.0))),
    ("spaces around", [*RANDOM, "-u", "  20  "], ("ok", speed_is(20.0))),
    ("top speed 150", [*RANDOM, "-u", "150"], ("warns", "read as 150 m/s")),
    ("540kmh is 150 m/s", [*RANDOM, "-u", "540kmh"], ("ok", speed_is(150.0))),
    ("vehicle kmh", ["random", "-p", SEDAN, "-c", "C", "-u", "72kmh"], ("ok", speed_is(20.0))),
    ("half car kmh", ["random", "-p", SEDAN, "--model", "half", "-c", "C", "-u", "36kmh"], ("ok", speed_is(10.0))),
    # garbage
    ("empty", [*RANDOM, "-u", ""], ("refused", "is not a number")),
    ("unit alone", [*RANDOM, "-u", "kmh"], ("refused", "is not a number")),
    ("mph", [*RANDOM, "-u", "60mph"], ("refused", "60kmh")),
    ("kph", [*RANDOM, "-u", "60kph"], ("refused", "kmh")),
    ("words", [*RANDOM, "-u", "sixty"], ("refused", "is not a number")),
    ("double suffix", [*RANDOM, "-u", "60kmhkmh"], ("refused", "is not a number")),
    ("km/h/h", [*RANDOM, "-u", "60km/h/h"], ("refused", "is not a number")),
    ("hex", [*RANDOM, "-u", "0x10"], ("refused", "is not a number")),
    ("underscore digits", [*RANDOM, "-u", "1_0"], ("refused", "is not a number")),
    ("full-width digits", [*RANDOM, "-u", "６０"], ("refused", "is not a number")),
    ("BOM", [*RANDOM, "-u", "\ufeff20"], ("refused", "is not a number")),
    ("comma decimal", [*RANDOM, "-u", "16,7"], ("refused", "is not a number")),
    ("two numbers", [*RANDOM, "-u", "16 17"], ("refused", "is not a number")),
    ("nan", [*RANDOM, "-u", "nan"], ("refused", "finite")),
    ("inf", [*RANDOM, "-u", "inf"], ("refused", "finite")),
    ("overflow", [*RANDOM, "-u", "1e400"], ("refused", "finite")),
    ("zero", [*RANDOM, "-u", "0"], ("refused", "> 0")),
    ("zero kmh", [*RANDOM, "-u", "0kmh"], ("refused", "> 0")),
    ("negative", [*RANDOM, "-u", "-20"], ("refused", "> 0")),
    ("negative kmh", [*RANDOM, "-u", "-60kmh"], ("refused", "> 0")),
    ("tiny negative", [*RANDOM, "-u", "-1e-300"], ("refused", "> 0")),
    ("beyond 150 m/s", [*RANDOM, "-u", "151"], ("refused", "<= 150")),
    ("beyond 540 km/h", [*RANDOM, "-u", "541kmh"], ("refused", "<= 150")),
    ("huge", [*RANDOM, "-u", "1e300"], ("refused", "<= 150")),
    ("vehicle garbage", ["random", "-p", SEDAN, "-c", "C", "-u", "fast"], ("refused", "--speed")),
    # a bare value that looks like km/h
    ("108 looks like km/h", [*RANDOM, "-u", "108"], ("warns", "for km/h write 108kmh")),
    ("70.5 looks like km/h", [*RANDOM, "-u", "70.5"], ("warns", "read as 70.5 m/s")),
    ("70 does not", [*RANDOM, "-u", "70"], ("ok", speed_is(70.0))),
    ("108kmh does not", [*RANDOM, "-u", "108kmh"], ("ok", speed_is(30.0))),
    ("vehicle 108", ["random", "-p", SEDAN, "-c", "C", "-u", "108"], ("warns", "108kmh")),
]

# ---------------------------------------------------------------------------------- road strings' SPEED
SIM = ["simulate", "--duration", "0.2"]
CASES += [
    ("iso kmh", [*SIM, "--road", "iso:C:60kmh:1"], ("ok", road_reads("16.67 m/s"))),
    ("iso m/s", [*SIM, "--road", "iso:C:20:1"], ("ok", road_reads("20 m/s"))),
    ("iso km/h", [*SIM, "--road", "iso:C:72km/h:1"], ("ok", road_reads("20 m/s"))),
    ("bump kmh", [*SIM, "--road", "bump:0.05:0.5:36kmh"], ("ok", lambda d: d["samples"] > 0)),
    ("pothole kmh", [*SIM, "--road", "pothole:0.03:0.4:18kmh:0.05"], ("ok", lambda d: d["samples"] > 0)),
    (
        "vehicle iso kmh",
        ["simulate", "-p", SEDAN, "--duration", "0.2", "--road", "iso:C:72kmh:1"],
        ("ok", lambda d: abs(d["wheelbase_delay_s"] * 20.0 / 2.7 - 1) < 1e-9),
    ),  # oracle: tau = (l_f + l_r) / u
    ("iso garbage", [*SIM, "--road", "iso:C:fast:1"], ("refused", "speed")),
    ("iso mph", [*SIM, "--road", "iso:C:60mph"], ("refused", "kmh")),
    ("iso negative", [*SIM, "--road", "iso:C:-20"], ("refused", "> 0")),
    ("iso zero kmh", [*SIM, "--road", "iso:C:0kmh"], ("refused", "> 0")),
    ("iso beyond", [*SIM, "--road", "iso:C:600kmh"], ("refused", "<= 150")),
    ("iso nan", [*SIM, "--road", "iso:C:nan"], ("refused", "speed")),
    ("iso empty speed", [*SIM, "--road", "iso:C:"], ("refused", "speed")),
    ("bump garbage", [*SIM, "--road", "bump:0.05:0.5:x"], ("refused", "speed")),
    ("pothole inf", [*SIM, "--road", "pothole:0.03:0.4:inf"], ("refused", "speed")),
    ("csv garbage speed", [*SIM, "--road", "csv:missing.csv:fast"], ("refused", "speed")),
    ("crg garbage speed", ["simulate", "-p", SEDAN, "--road", "crg:missing.crg:slow"], ("refused", "speed")),
    ("iso 108 warns", [*SIM, "--road", "iso:C:108:1"], ("warns", "108kmh")),
    ("laws road garbage", ["study", "laws", "--road", "iso:C:quick:1", "-t", "1"], ("refused", "speed")),
]

# ------------------------------------------------------------------------ study vehicle --speeds (m/s now)
VS = ["study", "vehicle", "--classes", "C", "--duration", "1"]
CASES += [
    ("speeds empty", [*VS, "--speeds", ""], ("refused", "empty")),
    ("speeds commas", [*VS, "--speeds", ",,"], ("refused", "empty")),
    ("speeds inner empty", [*VS, "--speeds", "10,,20"], ("refused", "empty entry")),
    ("speeds trailing comma", [*VS, "--speeds", "10,"], ("refused", "empty entry")),
    ("speeds semicolon", [*VS, "--speeds", "10;20"], ("refused", "--speeds")),
    ("speeds garbage", [*VS, "--speeds", "a,b"], ("refused", "--speeds")),
    ("speeds negative", [*VS, "--speeds", "10,-20"], ("refused", "> 0")),
    ("speeds zero", [*VS, "--speeds", "0"], ("refused", "> 0")),
    ("speeds nan", [*VS, "--speeds", "nan"], ("refused", "finite")),
    ("speeds beyond", [*VS, "--speeds", "10,700kmh"], ("refused", "<= 150")),
    ("speeds mph", [*VS, "--speeds", "30mph"], ("refused", "kmh")),
]

# -------------------------------------------------------------------- sensitivity and optimize --speed
CASES += [
    ("sensitivity garbage", ["sensitivity", "--speed", "fast"], ("refused", "--speed")),
    ("sensitivity negative", ["sensitivity", "--speed", "-1kmh"], ("refused", "> 0")),
    (
        "sensitivity unread",
        ["sensitivity", "--sobol-samples", "0", "--points", "4", "--speed", "20"],
        ("refused", "--sobol-samples 0"),
    ),
    (
        "sensitivity unread road class",
        ["sensitivity", "--sobol-samples", "0", "--points", "4", "--road-class", "D"],
        ("refused", "--road-class"),
    ),
    ("optimize garbage", ["optimize", "--speed", "x"], ("refused", "--speed")),
    ("optimize pso unread", ["optimize", "--speed", "20"], ("refused", "NSGA-II")),
    ("optimize nsga2 harmonic unread", ["optimize", "--method", "nsga2", "--speed", "60kmh"], ("refused", "random")),
    (
        "optimize beyond",
        ["optimize", "--method", "nsga2", "--criterion", "random", "--speed", "9e9"],
        ("refused", "<= 150"),
    ),
]

# --------------------------------------------------------------- commands that take no speed: usage error
CASES += [
    ("modes --speed", ["modes", "--speed", "20"], ("refused", "--speed")),
    ("harmonic --speed", ["harmonic", "-f", "1", "-a", "0.01", "--speed", "20"], ("refused", "--speed")),
    ("loop --speed", ["loop", "-f", "3", "-a", "0.004", "--speed", "20"], ("refused", "--speed")),
    ("simulate --speed", ["simulate", "--speed", "20"], ("refused", "--speed")),
    ("route --speed", ["route", "examples/route_mixed.toml", "--speed", "20"], ("refused", "--speed")),
    ("study vehicle --speed", [*VS, "--speed", "20"], ("refused", "--speed")),
]

# ----------------------------------------------------------------------------- deprecated keys, renamed
CASES += [
    (
        "simulate power",
        ["simulate", "--duration", "0.5"],
        ("ok", has_deprecated("power_motor_mean_w", "power_motor_w")),
    ),
    ("simulate c_t", ["simulate", "--duration", "0.5"], ("ok", has_deprecated("c_t_used_ns_per_m", "c_t_used_ns_m"))),
    (
        "loop damping",
        ["loop", "-f", "3", "-a", "0.004"],
        ("ok", has_deprecated("damping_set_ns_per_m", "damping_set_ns_m")),
    ),
    (
        "vehicle worst stroke",
        ["random", "-p", SEDAN, "-c", "C", "-u", "20"],
        ("ok", has_deprecated("suspension_stroke_rms", "suspension_stroke_rms_max_corner_m")),
    ),
    (
        "vehicle worst tire load",
        ["random", "-p", SEDAN, "-c", "C", "-u", "20"],
        ("ok", lambda d: d["tire_load_rms_max_corner_n"] == max(c["tire_load_rms"] for c in d["corners"].values())),
    ),
    (
        "vehicle worst deflection",
        ["random", "-p", SEDAN, "-c", "D", "-u", "30", "--model", "half"],
        (
            "ok",
            lambda d: (
                d["tire_deflection_rms_max_corner_m"] == max(c["tire_deflection_rms"] for c in d["corners"].values())
            ),
        ),
    ),
    (
        "quarter car keeps its names",
        ["random", "-c", "C", "-u", "20"],
        ("ok", lambda d: "deprecated_keys" not in d and "tire_load_rms_max_corner_n" not in d),
    ),
    (
        "vehicle simulate road power",
        ["simulate", "-p", SEDAN, "--duration", "0.3"],
        ("ok", has_deprecated("road_power_mean_w", "power_road_w")),
    ),
    (
        "vehicle simulate corners renamed",
        ["simulate", "-p", SEDAN, "--duration", "0.3"],
        ("ok", lambda d: all(c["power_motor_w"] == c["power_motor_mean_w"] for c in d["corners"].values())),
    ),
    (
        "vehicle simulate nested ledger",
        ["simulate", "-p", SEDAN, "--duration", "0.3"],
        ("ok", lambda d: d["energy"]["relative_residual"] == d["energy_relative_residual"]),
    ),
    (
        "half modes named as full",
        ["modes", "-p", SEDAN, "--model", "half"],
        (
            "ok",
            lambda d: (
                d["mode_names"][2:] in (["wheel_hop_front", "wheel_hop_rear"], ["wheel_hop_rear", "wheel_hop_front"])
            ),
        ),
    ),
    (
        "route mean power",
        ["route", "examples/route_mixed.toml"],
        ("ok", has_deprecated("mean_power_w", "power_motor_w")),
    ),
    (
        "route segments renamed",
        ["route", "examples/route_mixed.toml"],
        ("ok", lambda d: all(g["power_motor_w"] == g["mean_power_w"] for g in d["segments"])),
    ),
    ("modes has nothing renamed", ["modes"], ("ok", lambda d: "deprecated_keys" not in d)),
    (
        "harmonic has nothing renamed",
        ["harmonic", "-f", "1", "-a", "0.01"],
        ("ok", lambda d: "deprecated_keys" not in d),
    ),
]


def _run(args):
    code, out, err = run_main(list(args))
    return code, out, err


@pytest.mark.parametrize(("name", "args", "expect"), CASES, ids=[c[0] for c in CASES])
def test_hostile_naming(name, args, expect):
    kind, what = expect
    if kind == "refused":
        code, out, err = _run(args)
        lines = [ln for ln in err.strip().splitlines() if ln]
        assert code == 2, (code, out, err)
        assert len(lines) == 1 and "Traceback" not in err + out, err
        assert what in lines[0], lines[0]
        return
    res = runner.invoke(app, [*args, "--json"])
    assert res.exit_code == 0, res.output
    if kind == "warns":
        assert any(ln.startswith("warning:") and what in ln for ln in res.stderr.splitlines()), res.stderr
        assert any(what in w for w in json.loads(res.stdout)["warnings"])  # and in the JSON's warnings
    else:
        assert what(json.loads(res.stdout)), res.stdout[:400]


def test_case_count():
    assert len(CASES) >= 80, len(CASES)
