"""What the CLI prints: each warning names its design (and corner), warnings print above a progress bar, and
nothing is cut with '…' on a narrow terminal (COLUMNS=60), paths and descriptions included."""

from __future__ import annotations

import io
import json
import re
import warnings

import pytest

import regensus as rs
from cli_helpers import runner
from regensus.checks import about_design, collected_plausibility, plausibility, strip_design, warnings_about
from regensus.cli import app
from regensus.errors import PlausibilityWarning

LIFT = "tire leaves the road"


def run(*args, env=None):
    res = runner.invoke(app, list(args), env=env)
    return res.exit_code, res.stdout, res.stderr


def run_json(*args):
    code, out, err = run(*args, "--json")
    assert code == 0, err
    return json.loads(out), [ln[len("warning: ") :] for ln in err.splitlines() if ln.startswith("warning: ")]


# --- warnings name their design and corner ------------------------------------------------------------------


def test_warnings_about_names_the_innermost_design_once():
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always", PlausibilityWarning)
        plausibility("no design")
        with warnings_about("outer"):
            plausibility("a")
            plausibility("outer: already named")  # not named twice
            with warnings_about("inner"):  # a study's car inside a command run on --preset: the car's name
                plausibility("b")
                assert strip_design("inner: x") == "x" and strip_design("other: x") == "other: x"
            with warnings_about(""):  # no design: as written
                plausibility("c")
    assert [str(x.message) for x in w] == ["no design", "outer: a", "outer: already named", "inner: b", "c"]
    assert about_design("x") == "x"  # outside any block


def test_collected_warnings_carry_the_design():
    with warnings_about("EMD 800"), collected_plausibility() as got:
        plausibility("class D: lift-off")
    assert got == ["EMD 800: class D: lift-off"]


def test_quarter_car_command_warning_names_the_preset():
    out, err = run_json("random", "-c", "E", "-u", "30", "-p", "li2019_car_passive")
    lift = [w for w in out["warnings"] if LIFT in w]
    assert len(lift) == 1 and lift[0].startswith("li2019_car_passive: ISO 8608 class E at 30 m/s: ")
    assert err == out["warnings"]  # stderr and the JSON list: the same text, in the same order


def test_vehicle_warning_names_the_preset_and_the_worst_corner():
    from regensus.mechanics.vehicle_time import static_corner_loads

    out, err = run_json("random", "-c", "E", "-u", "30", "-p", "generic_sedan")
    (lift,) = [w for w in out["warnings"] if LIFT in w]
    corner = re.match(r"generic_sedan: ISO 8608 class E at 30 m/s, corner (\w+): ", lift).group(1)
    # oracle: the corner named is the one whose tire-load RMS is the largest share of its static load
    v = rs.Vehicle.from_preset("generic_sedan")
    static = dict(zip(v.corners, static_corner_loads(v)))
    worst = max(out["corners"], key=lambda c: out["corners"][c]["tire_load_rms"] / static[c])
    assert corner == worst
    assert err == out["warnings"]


def test_study_warnings_name_each_design():
    # `make run`'s two "class D … tire leaves the road" warnings, one per car: each names its car
    from regensus.studies.scenario import run_study

    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always", PlausibilityWarning)
        run_study()
    lift = [str(x.message) for x in w if LIFT in str(x.message)]
    assert {t.split(":")[0] for t in lift} == {"EMD", "passive"}, lift
    assert all(re.match(r"(EMD|passive): ISO 8608 class D at ", t) for t in lift)
    assert len(set(lift)) == len(lift) == 4  # two speeds per car, no two alike


def test_route_warnings_name_the_design_and_the_segment(tmp_path):
    route = tmp_path / "r.toml"
    route.write_text("[[segment]]\nlabel = 'rough'\nroad_class = 'G'\nspeed_m_s = 30\nlength_m = 500\n", "utf-8")
    out, _ = run_json("route", str(route), "-p", "generic_sedan_emd")
    (lift,) = [w for w in out["warnings"] if LIFT in w]
    assert re.match(r"generic_sedan_emd: route segment 'rough': ISO 8608 class G at 30 m/s, corner \w+: ", lift)


def test_law_study_warnings_name_the_preset_and_the_law():
    # li2019_car: no passive damper, so skyhook with c_min 0 leaves the wheel hop undamped and the tire lifts
    out, err = run_json("study", "laws", "--preset", "li2019_car", "--laws", "skyhook:2500", "--duration", "5")
    lift = [w for w in out["warnings"] if LIFT in w]
    assert lift and all(w.startswith("li2019_car: skyhook:2500: ") for w in lift), lift
    assert not any("skyhook:2500: li2019_car: " in w for w in out["warnings"])  # not named again at a re-raise
    assert all(w.count("li2019_car") == 1 for w in lift), (
        lift
    )  # nor inside: "nonlinear simulation", not "… of li2019_car"


def test_vehicle_study_warnings_name_each_car():
    from regensus.studies.vehicle_study import run_vehicle_study

    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always", PlausibilityWarning)
        run_vehicle_study("generic_sedan_emd", "generic_sedan", ("F",), (30.0,), duration_s=2.0)
    lift = [str(x.message) for x in w if LIFT in str(x.message)]
    assert {t.split(":")[0] for t in lift} == {"generic_sedan_emd", "generic_sedan"}, lift
    assert all(", corner " in t for t in lift)


# --- warnings above the progress bar ----------------------------------------------------------------------------

ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


def test_warning_prints_above_the_progress_bar(monkeypatch, capsys):
    from rich.console import Console

    import regensus.progress as progress
    from regensus.cli.common import guard, raised_warnings

    buf = io.StringIO()
    console = Console(file=buf, force_terminal=True, width=60, color_system=None)
    monkeypatch.setattr(progress, "bar_console", lambda: console)

    def command():
        with progress.progress_bar(3, "study stage", enabled=True) as advance:
            advance(1, "EMD: random road")
            plausibility("class D: the tire leaves the road")
            advance(1, "passive: random road")
        return raised_warnings()

    with warnings_about("EMD"):
        got = guard(command)()
    assert got == ["EMD: class D: the tire leaves the road"]
    raw = buf.getvalue()
    text = ANSI.sub("", raw)
    lines = [ln for ln in re.split(r"[\r\n]", text)]
    warn = [ln for ln in lines if "warning:" in ln]
    # a line of its own, whole, with no bar on it ("━", "1/3", "elapsed"), printed through the bar's console
    assert warn == ["warning: EMD: class D: the tire leaves the road"], lines
    # the bar is drawn again below it (rich moves it down a line): a bar line follows the warning
    after = text[text.index("warning:") :]
    assert "passive: random road" in after or "━" in after
    assert capsys.readouterr().err == ""  # not also on stderr, where it would have broken the bar's line


@pytest.mark.parametrize("width", [40, 60, 120])
def test_progress_bar_never_cuts_its_description(width, monkeypatch):
    from rich.console import Console

    import regensus.progress as progress

    buf = io.StringIO()
    console = Console(file=buf, force_terminal=True, width=width, color_system=None)
    monkeypatch.setattr(progress, "bar_console", lambda: console)
    description = "generic_sedan_emd: class D at 108 km/h, time-domain check (60 s)"
    with progress.progress_bar(10, description, enabled=True) as advance:
        advance(3)
    text = ANSI.sub("", buf.getvalue())
    assert "…" not in text
    assert description.replace(" ", "") in "".join(re.split(r"[\r\n]", text)).replace(" ", "") or width < 100
    assert "3/10" in text and "elapsed" in text and "ETA" in text


def test_without_a_bar_warnings_go_to_stderr(capsys):
    from regensus.cli.common import guard

    def command():
        with warnings_about("li2019_car"):
            plausibility("x")

    guard(command)()
    assert capsys.readouterr().err == "warning: li2019_car: x\n"


def test_print_above_bar_is_silent_without_a_bar():
    from regensus.progress import print_above_bar

    assert print_above_bar("line") is False


# --- nothing is cut with '…' at 60 columns ----------------------------------------------------------------------

NARROW = {"COLUMNS": "60", "LINES": "40"}


def all_commands():
    import typer.main

    out = []

    def walk(cmd, path):
        if hasattr(cmd, "commands"):
            out.append(path)
            for name, sub in cmd.commands.items():
                walk(sub, [*path, name])
        else:
            out.append(path)

    walk(typer.main.get_command(app), [])
    return out


@pytest.mark.parametrize("path", all_commands(), ids=lambda p: " ".join(p) or "regensus")
def test_help_is_never_cut(path):
    code, out, _ = run(*path, "--help", env=NARROW)
    assert code == 0
    text = out.replace("[ARGS]...", "")  # click's usage syntax, not a cut
    assert "…" not in text and "..." not in text, text


def test_group_listings_show_each_description_whole():
    from regensus.cli.app import COMMANDS, STUDY_COMMANDS, command_function, short_help

    code, out, _ = run("--help", env=NARROW)
    flat = " ".join(out.split())
    for _, module, attr in COMMANDS:
        assert " ".join(short_help(command_function(module, attr)).split()) in flat.replace(
            "- ", "-"
        )  # words wrap, hyphenated words split
    assert "Reproduce the published studies' tables and figures." in flat
    code, out, _ = run("study", "--help", env=NARROW)
    flat = " ".join(out.split()).replace("- ", "-")
    for _, module, attr in STUDY_COMMANDS:
        assert " ".join(short_help(command_function(module, attr)).split()) in flat


def _squeeze(text: str) -> str:
    """The text without box drawing and whitespace: a value folded over several lines of a cell joins up."""
    return re.sub(r"[\s│┃┏┓┗┛┡┩┣┫━─┳┻╇╈┼┬┴└┘┌┐╭╮╰╯]", "", text)


@pytest.fixture
def long_folder(tmp_path):
    d = tmp_path / ("a_folder_name_that_is_much_longer_than_a_narrow_terminal_" + "x" * 40) / "and_deeper_still"
    return d


def test_long_output_path_is_whole_at_60_columns(long_folder):
    code, out, err = run("response", "--points", "20", "-o", str(long_folder / "resp"), env=NARROW)
    assert code == 0, err
    assert "…" not in out
    flat = _squeeze(out)
    for name in ("frequency_response.csv", "frequency_response.png", "frequency_response.svg"):
        assert _squeeze(str(long_folder / "resp" / name)) in flat


@pytest.mark.parametrize(
    "args",
    [
        ["modes"],
        ["modes", "-p", "generic_sedan"],
        ["harmonic", "-f", "2", "-a", "0.01"],
        ["random", "-c", "C", "-u", "20"],
        ["random", "-c", "C", "-u", "20", "-p", "generic_sedan_emd"],
        ["loop", "-f", "3", "-a", "0.004", "--set", "F_c=20"],
        ["presets"],
        ["presets", "li2019_rig"],
        ["presets", "generic_sedan_emd"],
        ["simulate", "--duration", "2"],
        ["simulate", "-p", "generic_sedan", "--duration", "2"],
        ["study", "laws", "--laws", "skyhook:2500,max-harvest", "--duration", "5"],
    ],
    ids=lambda a: " ".join(a),
)
def test_tables_are_never_cut_at_60_columns(args):
    code, out, err = run(*args, env=NARROW)
    assert code == 0, err
    assert "…" not in out, out
    if args != ["presets"]:  # the list of presets is plain lines (the terminal wraps them), not a table
        assert all(len(ln) <= 60 for ln in out.splitlines()), max(out.splitlines(), key=len)


def test_law_table_keeps_units_in_its_headers():
    # "a RMS [m/s²]" was shown as "a RMS": rich read "[m/s²]" as markup; wide or narrow, the unit is shown
    for env in (NARROW, {"COLUMNS": "200"}):
        code, out, _ = run("study", "laws", "--laws", "skyhook:2500", "--duration", "5", env=env)
        assert code == 0
        assert "a RMS [m/s²]" in out and "Wk RMS [m/s²]" in out, out


def test_print_table_splits_a_table_too_wide_into_rows():
    from rich.console import Console
    from rich.table import Table

    from regensus.cli.common import print_table

    t = Table(title="wide [mm] table")
    for c in ("label", "a very long header one [mm]", "another long header [m/s²]", "third [N]"):
        t.add_column(c)
    t.add_row("first row label", "1.234567", "2.345678", "3.456789")
    t.add_row("second", "4.5", "5.6", "6.7")
    buf = io.StringIO()
    print_table(t, Console(file=buf, width=40, color_system=None))
    out = buf.getvalue()
    assert "…" not in out and "wide [mm] table" in out and "[m/s²]" in out
    assert "first row label" in out and "1.234567" in out and "6.7" in out
    assert all(len(ln) <= 40 for ln in out.splitlines())
    buf = io.StringIO()
    print_table(t, Console(file=buf, width=200, color_system=None))  # fits: one table, as it is
    assert buf.getvalue().count("first row label") == 1 and "another long header [m/s²]" in buf.getvalue()
