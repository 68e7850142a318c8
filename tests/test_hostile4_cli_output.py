"""Hostile pass over what the CLI prints (issue 24 items 3, 4 and the band-limit half of 6), replayable.

Each case is a command line run in-process through the console entry point (``cli_helpers.run_main``: usage
errors are one line, as a user sees them) with an environment (a terminal width), and its expected outcome:

- ``ok``: exit 0, nothing cut with '…', and a check on the output (an oracle where there is a number);
- ``refused``: exit 2, exactly one stderr line containing the substring, no traceback;
- ``warns``: exit 0 and a ``warning:`` line containing the substring (the JSON ``warnings`` list the same).

Counts (this file): 136 command-line cases tried; 112 right answers (ok/warns, each with its check), 24 clean
refusals, 0 still wrong. Found and fixed in this pass: a terminal reporting fewer than 40 columns (COLUMNS=0, 1,
5) printed no table or one character per line (cli.common.terminal: at least 40 columns); headers with a
lower-case unit in brackets ("[m/s²]", "[mm]") lost it as rich markup; a path containing "[bold]" printed as
markup; the study group's description was cut with "..." in `regensus --help`; the band warning quoted the
closed-form asymptote where the band's top is below the wheel hop (1 m/s) or the wheel is locked to the road
(c_t = 1e8): it now quotes the power's own growth at the band's top.
"""

from __future__ import annotations

import json
import re
import warnings

import pytest

import regensus as rs
from cli_helpers import run_main
from regensus.roads import tire_power_per_band_top

# --- the command paths, for --help at every width --------------------------------------------------------------


def _paths():
    import typer.main

    from regensus.cli import app

    out = []

    def walk(cmd, path):
        out.append(path)
        for name, sub in getattr(cmd, "commands", {}).items():
            walk(sub, [*path, name])

    walk(typer.main.get_command(app), [])
    return out


PATHS = _paths()
assert len(PATHS) == 22, [" ".join(p) for p in PATHS]


def _run(args, monkeypatch, columns="60"):
    monkeypatch.setenv("COLUMNS", str(columns))
    monkeypatch.setenv("LINES", "40")
    return run_main([str(a) for a in args])


def _one_refusal(code, out, err, substring):
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2, (code, out, err)
    assert len(lines) == 1 and "Traceback" not in err + out, err
    assert substring in lines[0], lines[0]


@pytest.mark.parametrize("columns", ["40", "60", "200"])
@pytest.mark.parametrize("path", PATHS, ids=lambda p: " ".join(p) or "regensus")
def test_help_whole_at_any_width(path, columns, monkeypatch):
    code, out, err = _run([*path, "--help"], monkeypatch, columns)
    assert code == 0, err
    text = out.replace("[ARGS]...", "")  # click's usage syntax, not a cut
    assert "…" not in text and "..." not in text, text
    assert out.strip().startswith("Usage:")


# --- tables at hostile widths: never empty, never cut --------------------------------------------------------


def _squeeze(text: str) -> str:
    return re.sub(r"[\s│┃┏┓┗┛┡┩┣┫━─┳┻╇╈┼┬┴└┘┌┐╭╮╰╯]", "", text)


@pytest.mark.parametrize("columns", ["0", "1", "5", "abc", "-3", "100000"])
@pytest.mark.parametrize(
    "args, key",
    [(["modes"], "natural_frequencies_hz"), (["random", "-c", "C", "-u", "20"], "body_acceleration_rms")],
    ids=["modes", "random"],
)
def test_tables_at_hostile_widths(args, key, columns, monkeypatch):
    code, out, err = _run(args, monkeypatch, columns)
    assert code == 0, err
    assert out.strip() and "…" not in out
    first = "".join(ln.split("│")[1].strip() for ln in out.splitlines() if ln.startswith("│"))
    assert key in first  # the key is shown whole in its column (folded over lines at most)


@pytest.mark.parametrize(
    "name",
    [
        "[bold]x[/bold]",  # rich markup: printed as written
        "[red]",
        "ünï_çødé_名前",
        "with space and 'quote'",
        "l" * 120,
    ],
    ids=["markup", "open-tag", "unicode", "space-quote", "long"],
)
def test_output_paths_printed_as_written(name, tmp_path, monkeypatch):
    folder = tmp_path / name
    code, out, err = _run(["response", "--points", "20", "-o", folder], monkeypatch)
    assert code == 0, err
    assert "…" not in out
    assert _squeeze(str(folder / "frequency_response.csv")) in _squeeze(out)  # oracle: the path given


# --- options a command does not take: refused (the README's list, checked by tests/test_docs.py) -------------


@pytest.mark.parametrize(
    "args",
    [
        ["run", "--preset", "li2019_car"],
        ["run", "--set", "c_e=1000"],
        ["gallery", "--preset", "li2019_car"],
        ["gallery", "--set", "c_e=1000"],
        ["iri", "examples/road_profile_iso_c.csv", "--preset", "li2019_car"],
        ["iri", "examples/road_profile_iso_c.csv", "--set", "c_e=1"],
        ["presets", "--preset", "li2019_car"],
        ["presets", "--set", "c_e=1"],
        ["study", "laws", "--set", "c_e=1000"],
    ],
    ids=lambda a: " ".join(a[:3]),
)
def test_options_a_command_does_not_take_are_refused(args, monkeypatch):
    code, out, err = _run(args, monkeypatch)
    _one_refusal(code, out, err, "No such option")


# --- the design (and corner) in every warning -----------------------------------------------------------------


@pytest.mark.parametrize(
    "preset", ["li2019_car", "li2019_car_passive", "li2019_rig", "wang_hybrid", "generic_sedan", "generic_sedan_emd"]
)
def test_every_preset_names_itself_in_its_warnings(preset, monkeypatch):
    code, out, err = _run(["random", "-c", "F", "-u", "30", "-p", preset, "--json"], monkeypatch)
    assert code == 0, err
    data = json.loads(out)
    assert data["warnings"], "class F at 108 km/h lifts every car's wheels"
    assert all(w.startswith(f"{preset}: ") and not w.startswith(f"{preset}: {preset}") for w in data["warnings"])
    if preset.startswith("generic"):
        assert any(", corner " in w for w in data["warnings"])
    assert [ln[len("warning: ") :] for ln in err.splitlines() if ln.startswith("warning: ")] == data["warnings"]


@pytest.mark.parametrize(
    "args, substring",
    [
        (["random", "-c", "C", "-u", "20", "-p", "no_such"], "unknown preset"),
        (["random", "-c", "C", "-u", "20", "-p", ""], "preset"),
        (["random", "-c", "C", "-u", "20", "-p", "[red]x"], "preset"),
    ],
    ids=["unknown", "empty", "markup"],
)
def test_bad_preset_names_are_refused(args, substring, monkeypatch):
    code, out, err = _run(args, monkeypatch)
    _one_refusal(code, out, err, substring)


# --- the band-limited tire-damping warning, hostile values ----------------------------------------------------

BAND = "tire-damping power"


def _json_warnings(args, monkeypatch):
    code, out, err = _run([*args, "--json"], monkeypatch)
    assert code == 0, err
    data = json.loads(out)
    return data, [w for w in data["warnings"] if BAND in w]


@pytest.mark.parametrize(
    "args, substring",
    [
        (["random", "-c", "C", "-u", "20", "--set", "c_t=nan"], "c_t"),
        (["random", "-c", "C", "-u", "20", "--set", "c_t=inf"], "c_t"),
        (["random", "-c", "C", "-u", "20", "--set", "c_t=-1"], "c_t"),
        (["random", "-c", "C", "-u", "20", "--set", "c_t=1e9"], "c_t"),
        (["random", "-c", "C", "-u", "20", "--set", "c_t=abc"], "c_t=abc"),
        (["random", "-c", "C", "-u", "20", "--set", "c_t="], "c_t"),
        (["random", "-c", "C", "-u", "20", "-p", "generic_sedan", "--set", "c_t_f=nan"], "c_t_f"),
        (["random", "-c", "C", "-u", "20", "-p", "generic_sedan", "--set", "c_t_f=-5"], "front corner"),
        (["random", "-c", "C", "-u", "0", "--set", "c_t=1500"], "--speed"),
        (["random", "-c", "C", "-u", "-5", "--set", "c_t=1500"], "--speed"),
        (["random", "-c", "C", "-u", "nan", "--set", "c_t=1500"], "--speed"),
        (["random", "-c", "Z", "-u", "20", "--set", "c_t=1500"], "class"),
    ],
    ids=lambda x: " ".join(x) if isinstance(x, list) else x,
)
def test_band_inputs_refused(args, substring, monkeypatch):
    code, out, err = _run(args, monkeypatch)
    _one_refusal(code, out, err, substring)


@pytest.mark.parametrize(
    "c_t, u, cls",
    [(500.0, 20.0, "C"), (1500.0, 16.667, "C"), (4000.0, 30.0, "A"), (1500.0, 83.0, "B"), (1500.0, 1.0, "h")],
)
def test_band_warning_rate_matches_the_closed_form_order(c_t, u, cls, monkeypatch):
    data, band = _json_warnings(["random", "-c", cls, "-u", u, "--set", f"c_t={c_t}"], monkeypatch)
    (w,) = band
    assert w.startswith("li2019_car: ISO 8608 class " + cls.upper()) and "n_max = 2.83 cycles/m" in w
    rate = float(re.search(r"dissipates ([0-9.e+-]+) W more", w).group(1))
    # oracle 1: the power's own growth, a central difference of the API's powers (3 digits printed: 0.5 %)
    p = rs.QuarterCar.from_preset("li2019_car", c_t=c_t).params

    def power(n):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return rs.random_road_statistics(p, cls, u, band=(0.011, n)).power_tire_w

    assert rate == pytest.approx((power(2.83 * 1.001) - power(2.83 * 0.999)) / (2 * 2.83e-3), rel=5e-3)
    # oracle 2: the closed form c_t (2π n0 u)² G_d(n0), to which the band top's integrand tends well above the
    # wheel hop (11.6 Hz); at 2.83 cycles/m the residual response (κ = (k_t + k_s)/(ω² m_u), the inerter, c_e)
    # keeps it within a factor 2; below the wheel hop (1 m/s: f_max = 2.83 Hz) the wheel follows the road
    closed = tire_power_per_band_top(c_t, cls.upper(), u)
    if 2.83 * u > 3 * 11.6:
        assert 0.5 * closed < rate < 2.0 * closed, (rate, closed)
    else:
        assert rate < 0.1 * closed
    assert f"({data['power_tire_w']:.4g} W)" in w


@pytest.mark.parametrize(
    "args",
    [
        ["random", "-c", "C", "-u", "20", "--set", "c_t=1e8"],  # a rigid link: still band-set (P ∝ n_max³)
        ["random", "-c", "C", "-u", "20", "--set", "c_t=1e-6"],  # tiny, yet all of it from the band's top
        ["random", "-c", "C", "-u", "20", "-p", "wang_hybrid"],  # the law c_t(f) = α f^β
        ["random", "-c", "c", "-u", "20", "-p", "generic_sedan", "--set", "c_t_f=500"],
        ["random", "-c", "C", "-u", "20", "-p", "generic_sedan_emd", "--model", "half", "--set", "c_t_r=800"],
        ["random", "-c", "C", "-u", "20", "-p", "generic_sedan", "--tracks", "identical", "--set", "c_t_f=500"],
        ["simulate", "--road", "iso:C:20:1", "--duration", "2", "--set", "c_t=1500"],
        ["simulate", "--road", "iso:A:10", "--duration", "2", "-p", "wang_hybrid"],
        ["simulate", "-p", "generic_sedan", "--road", "iso:C:20:1", "--duration", "2", "--set", "c_t_f=500"],
    ],
    ids=lambda a: " ".join(a),
)
def test_band_warning_in_every_command_reporting_it(args, monkeypatch):
    data, band = _json_warnings(args, monkeypatch)
    assert len(band) == 1, data["warnings"]
    preset = args[args.index("-p") + 1] if "-p" in args else "li2019_car"
    assert band[0].startswith(f"{preset}: ") and "n_max = 2.83 cycles/m" in band[0] and "theory §2" in band[0]


@pytest.mark.parametrize(
    "args",
    [
        ["random", "-c", "C", "-u", "20"],  # c_t = 0
        ["random", "-c", "C", "-u", "20", "--set", "c_t=0"],
        ["random", "-c", "C", "-u", "20", "-p", "generic_sedan"],
        ["simulate", "--road", "sine:2:0.01", "--duration", "2", "--set", "c_t=1500"],  # a sine has no band
        ["simulate", "--road", "bump:0.05:1:10", "--duration", "2", "--set", "c_t=1500"],
        ["harmonic", "-f", "2", "-a", "0.01", "--set", "c_t=1500"],
        ["simulate", "--road", "iso:C:20:1", "--duration", "2"],
    ],
    ids=lambda a: " ".join(a),
)
def test_no_band_warning_without_an_iso_band_or_tire_damping(args, monkeypatch):
    _, band = _json_warnings(args, monkeypatch)
    assert band == []


def test_route_iso_segment_band_warning(tmp_path, monkeypatch):
    route = tmp_path / "r.toml"
    route.write_text("[[segment]]\nlabel = 's1'\nroad_class = 'B'\nspeed_m_s = 25\nlength_m = 1000\n", "utf-8")
    data, band = _json_warnings(["route", route, "--set", "c_t_f=600", "--set", "c_t_r=600"], monkeypatch)
    (w,) = band
    assert w.startswith("generic_sedan_emd: route segment 's1': ISO 8608 class B at 25 m/s")


def test_route_profile_segment_has_no_band(tmp_path, monkeypatch):
    import numpy as np

    csv = tmp_path / "p.csv"
    d = np.arange(0, 200.0, 0.05)
    np.savetxt(csv, np.column_stack([d, 0.005 * np.sin(d), 0.005 * np.cos(d)]), delimiter=",")
    route = tmp_path / "r.toml"
    route.write_text(f"[[segment]]\nprofile = '{csv}'\nspeed_m_s = 10\n", "utf-8")
    _, band = _json_warnings(["route", route, "--set", "c_t_f=600"], monkeypatch)
    assert band == []  # a measured profile's band is the profile's, not the ISO law's
