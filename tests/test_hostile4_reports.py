"""Hostile pass of the report-writing commands (issue 24, reports that recommend): ``run``, ``study laws``,
``study vehicle``, ``study rig-efficiency``, ``gallery`` and ``sweep``'s report, tried with bad output folders,
bad files, NaN/inf/negative/huge numbers, options a run does not read, and edge values.

Each case is CLI arguments run in-process (tests/cli_helpers.py) with its expected outcome: exit 2 with exactly one
stderr line naming the problem and no traceback (and, for ``--output``, nothing created), or exit 0 with a value
checked against an independent oracle.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from cli_helpers import run_error, runner
from regensus.cli import app


@pytest.fixture(scope="module")
def d(tmp_path_factory) -> Path:
    """A folder with a file where a folder is expected, bad scenario files and a sweep file."""
    root = tmp_path_factory.mktemp("hostile4")
    (root / "afile").write_text("not a folder")
    (root / "empty.toml").write_text("")
    (root / "garbage.toml").write_bytes(b"\x00\xff\xfe garbage [[[")
    (root / "bom.toml").write_bytes('\ufefftitle = "t"\n[simulation]\nduration_s = -1\n'.encode())
    (root / "unknown.toml").write_text('titel = "typo"\n')
    (root / "nan.toml").write_text("[simulation]\nduration_s = nan\n")
    (root / "inf.toml").write_text("[harmonic]\namplitude_m = inf\n")
    (root / "dup.toml").write_text(
        '[[suspensions]]\nlabel = "a"\npreset = "li2019_car"\n[[suspensions]]\nlabel = "a"\npreset = "li2019_car"\n'
    )
    (root / "badpreset.toml").write_text('[[suspensions]]\nlabel = "a"\npreset = "no_such_car"\n')
    (root / "vehicle.toml").write_text('[[suspensions]]\nlabel = "a"\npreset = "generic_sedan"\n')
    (root / "badset.toml").write_text('[[suspensions]]\nlabel = "a"\npreset = "li2019_car"\nset = { m_s = -5 }\n')
    (root / "class.toml").write_text('[random_road]\nclasses = ["Z"]\n')
    (root / "speed.toml").write_text("[random_road]\nspeeds_m_s = [0]\n")
    (root / "amp.toml").write_text("[loop]\namplitudes_m = [2.0]\n")
    (root / "band.toml").write_text("[harmonic]\nf_min_hz = 5\nf_max_hz = 2\n")
    (root / "road.toml").write_text('[simulation]\nroad = "iso:Z:20"\n')
    (root / "many.toml").write_text(
        "".join(f'[[suspensions]]\nlabel = "s{i}"\npreset = "li2019_car"\n' for i in range(13))
    )
    (root / "nonlinear.toml").write_text('[[suspensions]]\nlabel = "a"\npreset = "li2019_car"\nset = { F_c = 20 }\n')
    (root / "sweep_bad.toml").write_text("this is = = not toml")
    return root


def _no_dir(path: Path) -> None:
    assert not path.exists(), f"{path} was created by a refused run"


# --- bad output folders, every report-writing command -----------------------------------------------------------
_COMMANDS = {
    "run": ["run"],
    "laws": ["study", "laws", "--duration", "1"],
    "vehicle": ["study", "vehicle", "--duration", "1"],
    "rig": ["study", "rig-efficiency", "--duration", "0.5"],
    "gallery": ["gallery", "--quick"],
}
_BAD_OUT = {
    "a file": ("afile", "not a folder"),
    "under a file": ("afile/sub", "file"),
    "proc": ("/proc/regensus_report", ""),
    "figures is a file": ("figfile", "figures"),
}


@pytest.mark.parametrize("cmd", list(_COMMANDS))
@pytest.mark.parametrize("bad", list(_BAD_OUT))
def test_bad_output_folder_refused_before_any_run(d, cmd, bad):
    where, needle = _BAD_OUT[bad]
    if bad == "figures is a file":
        (d / "figfile").mkdir(exist_ok=True)
        (d / "figfile" / "figures").write_text("a file where figures/ goes")
    out = where if where.startswith("/") else str(d / where)
    line = run_error(*_COMMANDS[cmd], "--output", out)
    assert line.startswith("error:") and (needle in line or needle == "")


# --- run: scenario files ------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("name", "needle"),
    [
        ("missing.toml", "missing.toml"),
        ("garbage.toml", "scenario"),
        ("bom.toml", "duration_s"),
        ("unknown.toml", "titel"),
        ("nan.toml", "duration_s"),
        ("inf.toml", "amplitude_m"),
        ("dup.toml", "unique"),
        ("badpreset.toml", "no_such_car"),
        ("vehicle.toml", "generic_sedan"),
        ("badset.toml", "m_s"),
        ("class.toml", "Z"),
        ("speed.toml", "speeds_m_s"),
        ("amp.toml", "amplitudes_m"),
        ("band.toml", "f_max_hz"),
        ("road.toml", "Z"),
        ("many.toml", "suspensions"),
        ("nonlinear.toml", "nonlinear"),
    ],
)
def test_run_bad_scenario_one_line(d, tmp_path, name, needle):
    line = run_error("run", str(d / name), "--output", str(tmp_path / "out"))
    assert needle in line, line
    _no_dir(tmp_path / "out")


def test_run_options_it_does_not_read_refused(tmp_path):
    for opt in (["--preset", "li2019_car"], ["--set", "c_e=100"], ["--duration", "3"]):
        res = runner.invoke(app, ["run", *opt, "--output", str(tmp_path / "o")])
        assert res.exit_code == 2 and "Traceback" not in res.output, res.output
        _no_dir(tmp_path / "o")


# --- study laws ---------------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--c-max", "nan"], "c_max"),
        (["--c-max", "inf"], "c_max"),
        (["--c-max", "-1"], "c_max"),
        (["--c-max", "0"], "c_max"),
        (["--c-min", "nan"], "c_min"),
        (["--c-min", "6000", "--c-max", "5000"], "c_min"),
        (["--c-min", "-100"], "bidirectional"),
        (["--duration", "0"], "duration"),
        (["--duration", "-1"], "duration"),
        (["--duration", "nan"], "duration"),
        (["--duration", "inf"], "duration"),
        (["--duration", "1e9"], "duration"),
        (["--laws", ""], "laws"),
        (["--laws", ","], "empty entry"),
        (["--laws", "skyhook:"], "skyhook"),
        (["--laws", "foo:1"], "foo"),
        (["--laws", "constant:-5"], "constant"),
        (["--laws", "constant:20000"], "lies outside"),
        (["--laws", "skyhook:2500,skyhook:2500"], "repeat"),
        (["--laws", "skyhook:nan"], "skyhook"),
        (["--laws", "add:2000", "--c-max", "3000"], "--c-max"),
        (["--converter", "foo"], "--converter"),
        (["--converter", "bidirectional"], "c-min"),
        (["--preset", "generic_sedan"], "vehicle"),
        (["--preset", "no_such_car"], "no_such_car"),
        (["--preset", "li2019_car_passive", "--laws", "max-harvest"], "max-harvest"),
        (["--road", "garbage"], "road"),
        (["--road", "iso:Z:20"], "Z"),
        (["--road", "iso:C:-5"], "speed"),
        (["--road", "iso:C:nan"], "speed"),
    ],
)
def test_laws_hostile_one_line(tmp_path, args, needle):
    line = run_error("study", "laws", "--duration", "1", *args, "--output", str(tmp_path / "o"))
    assert needle.lower() in line.lower(), line
    _no_dir(tmp_path / "o")


@pytest.fixture(scope="module")
def laws_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("laws") / "report"
    res = runner.invoke(
        app,
        [
            "study",
            "laws",
            "--laws",
            "constant:1000,skyhook:2500,max-harvest",
            "--duration",
            "3",
            "-o",
            str(out),
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout), out


def test_laws_report_files_and_verdict(laws_run):
    data, out = laws_run
    page = (out / "report.html").read_text(encoding="utf-8")
    assert data["recommended"] in data["pareto_labels"]  # the choice is on the front
    assert f"Verdict: Choose {data['recommended']}" in page
    assert (out / "laws.csv").exists() and (out / "figures" / "law_pareto.png").exists()


def test_laws_default_c_max_runs_max_harvest_at_the_matched_damping(laws_run):
    data, _ = laws_run
    from regensus.mechanics.control_laws import BRIDGE_RIPPLE_MEAN
    from regensus.parameters.presets import load_preset

    el = load_preset("li2019_rig").electrical
    c_sc = 3 * BRIDGE_RIPPLE_MEAN * el.K_e**2 / (2 * el.r_s + 2 * el.R_d) * (2 * math.pi / 0.016) ** 2
    row = next(r for r in data["laws"] if r["label"] == "max-harvest")
    # the c_max default (10000, as simulate's) no longer clips the matched damping c_sc/2 = 7794 N·s/m
    assert float(row["gains"]) == pytest.approx(c_sc / 2, rel=1e-5)  # gains printed with %g: 6 digits
    assert data["c_max"] == 10000.0


def test_laws_json_marks_wheel_lifting_consistently(laws_run):
    data, _ = laws_run
    static = (317.5 + 32.5) * 9.81
    for r in data["laws"]:  # oracle: the 3σ rule written out, or the run's own lift-off warning for that law
        warned = any(f"{r['label']}: " in w and "the tire leaves the road" in w for w in data["warnings"])
        assert r["wheel_lifts"] == (3 * r["tire_load_rms"] > static or warned)
    assert set(data["wheel_lifting"]).isdisjoint(data["pareto"])


def test_laws_electrical_below_harvested(laws_run):
    data, _ = laws_run
    for r in data["laws"]:  # the winding loss: the load takes 1 − c/c_sc of c ṡ², never more
        assert 0 < r["power_electrical_mean_w"] <= r["power_harvested_mean_w"] * (1 + 1e-12)


def test_simulate_and_laws_share_the_max_harvest_damping():
    res = runner.invoke(
        app, ["simulate", "--preset", "li2019_car", "--control", "max-harvest", "--duration", "0.5", "--json"]
    )
    assert res.exit_code == 0, res.output
    text = res.stdout
    assert "7794" in text  # c = c_sc/2 = 7794.18 N·s/m under the default --c-max, as in study laws


# --- study vehicle ------------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--speeds", "abc"], "--speeds"),
        (["--speeds", "nan"], "speed"),
        (["--speeds", "-36"], "speed"),
        (["--speeds", ""], "--speeds"),
        (["--classes", "Z"], "Z"),
        (["--classes", ""], "class"),
        (["--duration", "0"], "duration"),
        (["--duration", "nan"], "duration"),
        (["--duration", "-5"], "duration"),
        (["--preset", "generic_sedan"], "both"),
        (["--preset", "li2019_car"], "li2019_car"),
        (["--baseline", "li2019_car"], "li2019_car"),
        (["--model", "quarter"], "--model"),
        (["--tracks", "foo"], "tracks"),
        (["--set", "nosuch=1"], "nosuch"),
        (["--set", "m_s=-1"], "m_s"),
        (["--route", "/no/such/route.toml"], "route"),
    ],
)
def test_vehicle_hostile_one_line(tmp_path, args, needle):
    line = run_error("study", "vehicle", "--duration", "1", *args, "--output", str(tmp_path / "o"))
    assert needle.lower() in line.lower(), line
    _no_dir(tmp_path / "o")


# --- study rig-efficiency -----------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--fidelity", "foo"], "fidelity"),
        (["--duration", "0"], "duration"),
        (["--duration", "-1"], "duration"),
        (["--duration", "nan"], "duration"),
        (["--preset", "li2019_car"], "electrical"),
        (["--preset", "no_such"], "no_such"),
        (["--set", "nosuch=1"], "nosuch"),
        (["--set", "K_e=-1"], "K_e"),
    ],
)
def test_rig_hostile_one_line(tmp_path, args, needle):
    line = run_error("study", "rig-efficiency", *args, "--output", str(tmp_path / "o"))
    assert needle.lower() in line.lower(), line
    _no_dir(tmp_path / "o")


# --- gallery ------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--fidelity", "foo"], "fidelity"),
        (["--fidelity", ""], "fidelity"),
        (["--preset", "li2019_car"], "--preset"),
        (["--set", "c_e=1"], "--set"),
    ],
)
def test_gallery_hostile_one_line(tmp_path, args, needle):
    res = runner.invoke(app, ["gallery", *args, "--output", str(tmp_path / "o")])
    assert res.exit_code == 2 and "Traceback" not in res.output, res.output
    assert needle.lower() in res.output.lower()
    _no_dir(tmp_path / "o")


# --- sweep's report -----------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["/no/such/sweep.toml"], "sweep"),
        (["{d}/sweep_bad.toml"], "sweep"),
        (["{d}/empty.toml"], ""),
        (["examples/sweep_harmonic.toml", "--workers", "0"], "--workers"),
        (["examples/sweep_harmonic.toml", "--preset", "no_such"], "no_such"),
        (["examples/sweep_harmonic.toml", "--set", "nosuch=1"], "nosuch"),
        (["examples/sweep_harmonic.toml", "--engine", "foo"], "engine"),
        (["examples/sweep_harmonic.toml", "--output", "{d}/afile"], "folder"),
    ],
)
def test_sweep_hostile_one_line(d, args, needle):
    root = Path(__file__).resolve().parents[1]
    args = [a.replace("{d}", str(d)) for a in args]
    args = [str(root / a) if a.startswith("examples/") else a for a in args]
    out = [] if "--output" in args else ["--output", str(d / "sweep_out")]
    line = run_error("sweep", *args, *out, "--serial")
    assert needle.lower() in line.lower(), line


def test_sweep_report_axes_have_units(tmp_path):
    root = Path(__file__).resolve().parents[1]
    res = runner.invoke(
        app, ["sweep", str(root / "examples" / "sweep_harmonic.toml"), "--serial", "--output", str(tmp_path / "s")]
    )
    assert res.exit_code == 0, res.output
    svg = (tmp_path / "s" / "figures" / "sweep_scatter.svg").read_text(encoding="utf-8")
    assert "[N·s/m]" in svg or "[kg]" in svg or "[N/m]" in svg  # the swept parameter's unit on the x axis
    page = (tmp_path / "s" / "report.html").read_text(encoding="utf-8")
    assert "<div class='table-wrap'><table>" in page


def test_run_empty_scenario_is_the_default(d):
    from regensus.studies.scenario import Scenario

    assert Scenario.from_toml(d / "empty.toml") == Scenario()


def test_run_short_scenario_report_recommends(d, tmp_path):
    (d / "short.toml").write_text(
        '[simulation]\nduration_s = 2.0\n[random_road]\nclasses = ["C", "D"]\nspeeds_m_s = [16.667]\n'
    )
    res = runner.invoke(app, ["run", str(d / "short.toml"), "--output", str(tmp_path / "o"), "--json"])
    assert res.exit_code == 0, res.output
    page = (tmp_path / "o" / "report.html").read_text(encoding="utf-8")
    assert "Choose EMD" in page and 'id="warnings-table"' in page
    data = json.loads(res.stdout)
    emd = data["summary"][0]
    tag = "C_at_16.667_m_s"
    assert emd[f"power_electrical_w_{tag}"] < emd[f"power_motor_w_{tag}"]
