"""Hostile pass (issue 21, helper V): ``--set`` of the chain's electrical names on every vehicle and quarter-car
preset, and ``regensus study vehicle`` on the sedan with its chain at the edges of --classes, --speeds, --model,
--tracks and --duration. Each case: the CLI in-process and its expected outcome (exit 0 with a checked value, exit 2
with one stderr line naming the problem, or exit 3 for a result that failed its own check)."""

from __future__ import annotations

import json

import pytest

from cli_helpers import run_main, runner
from regensus.cli import app

CHAIN = "generic_sedan_chain"
#: a chain run on the sedan: constant:1000 at every corner needs 10 s for its window (slowest mode 0.9 s)
RUN = ["--control", "constant:1000", "--fidelity", "averaged", "--road", "iso:C:20:1", "--duration", "10"]
#: the smallest study: one class, one speed, a 1 s time-domain check
SMALL = ["--classes", "A", "--speeds", "10", "--duration", "1"]
HAS_NONE = "electrical-chain parameter(s) apply only to"


def _run(args: list[str]):
    res = runner.invoke(app, args)
    return res.exit_code, res.stdout, res.stderr


def _refused(args: list[str], needle: str) -> None:
    code, _out, err = _run(args)
    lines = [ln for ln in err.strip().splitlines() if ln]
    assert code == 2, (code, err)
    assert len(lines) == 1 and "Traceback" not in err, err
    assert needle in lines[0], lines[0]


def _ok(args: list[str]) -> dict:
    code, out, err = _run([*args, "--json"])
    assert code == 0, (code, err)
    return json.loads(out)


# ----------------------------------------------------------------------------- --set electrical names: refusals
REFUSED_SET = [
    # presets without a chain, every command that takes a vehicle preset
    (["simulate", "--preset", "generic_sedan_emd", "--set", "C_in=470e-6", *RUN], "'generic_sedan_emd' has none"),
    (["simulate", "--preset", "generic_sedan", "--set", "R_bat=0.1", *RUN], "'generic_sedan' has none"),
    (["simulate", "--preset", "generic_sedan_emd", "--set", "store=supercap"], HAS_NONE),
    (["modes", "--preset", "generic_sedan_emd", "--set", "eta_screw=0.8"], HAS_NONE),
    (["random", "-c", "C", "--speed", "20", "--preset", "generic_sedan", "--set", "V_oc=48"], HAS_NONE),
    (
        ["study", "vehicle", "--preset", "generic_sedan_emd", "--set", "C_in=1e-4", *SMALL, "-o", "/tmp/rs-h5"],
        "'generic_sedan_emd' has none",
    ),
    # the chain preset in a run that does not read its chain
    (["simulate", "--preset", CHAIN, "--set", "C_in=470e-6", "--road", "iso:C:20:1"], "this run does not read it"),
    (["modes", "--preset", CHAIN, "--set", "C_in=470e-6"], "this run does not read it"),
    (["random", "-c", "C", "--speed", "20", "--preset", CHAIN, "--set", "L_f=1e-3"], "this run does not read it"),
    (["modes", "--preset", CHAIN, "--model", "half", "--set", "R_bat=0.1"], "this run does not read it"),
    # bad values of an electrical name on the chain preset (its own range, one line)
    (["simulate", "--preset", CHAIN, "--set", "C_in=-1", *RUN], "C_in"),
    (["simulate", "--preset", CHAIN, "--set", "C_in=nan", *RUN], "C_in"),
    (["simulate", "--preset", CHAIN, "--set", "C_in=inf", *RUN], "C_in"),
    (["simulate", "--preset", CHAIN, "--set", "C_in=abc", *RUN], "must be a number"),
    (["simulate", "--preset", CHAIN, "--set", "C_in=", *RUN], "C_in"),
    (["simulate", "--preset", CHAIN, "--set", "eta_screw=1.5", *RUN], "eta_screw"),
    (["simulate", "--preset", CHAIN, "--set", "store=flywheel", *RUN], "store"),
    # electrical names take no axle suffix: one chain for every corner
    (["simulate", "--preset", CHAIN, "--set", "C_in_f=470e-6", *RUN], "C_in_f"),
    (["simulate", "--preset", CHAIN, "--set", "cin=470e-6", *RUN], "cin"),
    # quarter-car presets: the quarter car's own message
    (["simulate", "--preset", "li2019_car", "--set", "C_in=470e-6"], HAS_NONE),
    (["modes", "--preset", "li2019_car", "--set", "R_bat=0.1"], HAS_NONE),
    (["random", "-c", "C", "--speed", "20", "--preset", "li2019_rig", "--set", "C_in=470e-6"], HAS_NONE),
]


@pytest.mark.parametrize(
    "args, needle", REFUSED_SET, ids=[" ".join(a[:4]) + f" [{i}]" for i, (a, _) in enumerate(REFUSED_SET)]
)
def test_set_electrical_refused(args, needle):
    _refused(args, needle)


def test_set_c_in_and_r_bat_together_run_on_every_corner():
    # two electrical names at once on the chain preset: accepted, and the stored power stays below the generated
    # power at every corner (conservation, theory §3.4: strict, no tolerance)
    d = _ok(["simulate", "--preset", CHAIN, "--set", "C_in=470e-6", "--set", "R_bat=0.2", *RUN])
    for c in ("fl", "fr", "rl", "rr"):
        assert 0 < d["corners"][c]["power_stored_w"] < d["corners"][c]["power_in_w"]


def test_set_eta_screw_lowers_the_stored_power():
    # oracle: the screw's efficiency scales the shaft power the generators see; a worse screw (0.5 against the
    # preset's) stores less at the same constant reference (measured: ~2x less; 10 % is a safe margin)
    low = _ok(["simulate", "--preset", CHAIN, "--set", "eta_screw=0.5", *RUN])
    base = _ok(["simulate", "--preset", CHAIN, *RUN])
    assert low["power_stored_w"] < 0.9 * base["power_stored_w"]


def test_quarter_car_chain_still_takes_electrical_names():
    d = _ok(
        [
            "simulate",
            "--preset",
            "li2019_rig",
            "--set",
            "C_in=470e-6",
            "--control",
            "constant:1000",
            "--fidelity",
            "averaged",
            "--road",
            "iso:C:20:1",
            "--duration",
            "6",
        ]
    )
    assert 0 < d["power_stored_w"] < d["power_in_w"]


def test_route_refuses_electrical_on_a_preset_without_chain(tmp_path):
    f = tmp_path / "r.toml"
    f.write_text('[[segment]]\nroad_class = "C"\nspeed_m_s = 20\nlength_m = 100\n', encoding="utf-8")
    _refused(["route", str(f), "--preset", "generic_sedan_emd", "--set", "C_in=470e-6"], "'generic_sedan_emd' has none")


def test_route_reads_electrical_on_the_chain_preset(tmp_path):
    # the route runs the chain on its ISO segment: the value is read (stored energy > 0, below the mechanical)
    f = tmp_path / "r.toml"
    f.write_text('[[segment]]\nroad_class = "C"\nspeed_m_s = 20\nlength_m = 200\n', encoding="utf-8")
    d = _ok(["route", str(f), "--preset", CHAIN, "--set", "C_in=470e-6"])
    assert 0 < d["energy_stored_wh"] < d["energy_wh"]


# ----------------------------------------------------------------------------- study vehicle at the edges
STUDY = ["study", "vehicle", "--preset", CHAIN]

REFUSED_STUDY = [
    (["--classes", "", "--speeds", "10"], "classes"),
    (["--classes", "Z", "--speeds", "10"], "classes"),
    (["--classes", "A1", "--speeds", "10"], "classes"),
    (["--classes", "A", "--speeds", "0"], "--speeds"),
    (["--classes", "A", "--speeds", "-10"], "--speeds"),
    (["--classes", "A", "--speeds", "nan"], "--speeds"),
    (["--classes", "A", "--speeds", "inf"], "--speeds"),
    (["--classes", "A", "--speeds", "1e9"], "--speeds"),
    (["--classes", "A", "--speeds", ""], "--speeds"),
    (["--classes", "A", "--speeds", "ten"], "--speeds"),
    (["--classes", "A", "--speeds", "10", "--model", "quarter"], "--model"),
    (["--classes", "A", "--speeds", "10", "--tracks", "sideways"], "tracks"),
    (["--classes", "A", "--speeds", "10", "--duration", "0"], "duration"),
    (["--classes", "A", "--speeds", "10", "--duration", "-1"], "duration"),
    (["--classes", "A", "--speeds", "10", "--duration", "nan"], "duration"),
    (["--classes", "A", "--speeds", "10", "--duration", "inf"], "duration"),
    (["--classes", "A", "--speeds", "10", "--duration", "1e-9"], "samples"),
    # the chain's window would need 1.3e4 s at 0.036 km/h: out of the study's reach, refused naming the condition
    (["--classes", "A", "--speeds", "0.01", "--duration", "1"], "steady-state window"),
    (["--baseline", CHAIN, *SMALL], "both"),
    (["--preset", "li2019_car", *SMALL], "quarter car"),
]


@pytest.mark.parametrize("extra, needle", REFUSED_STUDY, ids=[" ".join(e) for e, _ in REFUSED_STUDY])
def test_study_refused(extra, needle, tmp_path):
    args = [*STUDY, *extra, "--output", str(tmp_path / "o")]
    if extra[:1] == ["--preset"]:
        args = ["study", "vehicle", *extra, "--output", str(tmp_path / "o")]
    _refused(args, needle)


def test_study_duration_not_a_number_is_one_line():
    # typer's usage error through the console entry point: one line, exit 2
    code, _out, err = run_main([*STUDY, *SMALL[:4], "--duration", "abc", "--json"])
    lines = [ln for ln in err.strip().splitlines() if ln]
    assert code == 2 and len(lines) == 1 and "duration" in lines[0], err


def _stored(d: dict, design: int = 0) -> dict:
    return {k: v for k, v in d["summary"][design].items() if k.startswith(("power_stored_w", "power_in_w"))}


@pytest.mark.parametrize(
    "extra, tag",
    [
        (["--tracks", "identical"], "A_at_10_m_s"),
        (["--tracks", "independent"], "A_at_10_m_s"),
        (["--speeds", "36kmh"], "A_at_10_m_s"),
        (["--speeds", "1"], "A_at_1_m_s"),
        (["--classes", "a"], "A_at_10_m_s"),
    ],
)
def test_study_edges_run_and_check_themselves(extra, tag, tmp_path):
    base = ["--classes", "A", "--speeds", "10", "--duration", "1"]
    args = base.copy()
    for i in range(0, len(extra), 2):  # the case's option replaces the base's
        if extra[i] in args:
            args[args.index(extra[i]) + 1] = extra[i + 1]
        else:
            args += extra[i : i + 2]
    d = _ok([*STUDY, *args, "--output", str(tmp_path / "o")])
    s = d["summary"][0]
    # conservation (theory §3.4): stored < generated, both > 0; the passive baseline stores nothing
    assert 0 < s[f"power_stored_w_{tag}"] < s[f"power_in_w_{tag}"], s
    assert 0 < s[f"efficiency_system_{tag}"] < 1
    assert _stored(d, 1) == {}


def test_study_half_car_equals_a_direct_half_car_chain_run(tmp_path):
    # oracle: a direct simulate_vehicle_chain run on the half car (two EMDs per axle) on the same road (seed 0,
    # the study's) for the study's chain duration; tolerance 1e-12 (same kernel, same inputs)
    from regensus.harvesting.corners_chain import simulate_vehicle_chain
    from regensus.harvesting.references import ConstantDamping
    from regensus.mechanics.vehicle import Vehicle
    from regensus.roads.two_track import TwoTrackISORoad
    from regensus.studies.route import CHAIN_ISO_RUN_S

    d = _ok([*STUDY, "--model", "half", *SMALL, "--output", str(tmp_path / "o")])
    v = Vehicle.from_preset(CHAIN, "half")
    ctl = {c: ConstantDamping(v.params.corner(c[0]).em_damping) for c in v.corners}
    r = simulate_vehicle_chain(v, TwoTrackISORoad("A", 10.0, "isotropic", None, 0), CHAIN_ISO_RUN_S, control=ctl)
    assert d["summary"][0]["power_stored_w_A_at_10_m_s"] == pytest.approx(r.power_stored_w, rel=1e-12)


def test_study_baseline_with_chain_and_car_without(tmp_path):
    # the chain belongs to whichever car has it: here the baseline
    d = _ok(["study", "vehicle", "--preset", "generic_sedan_emd", "--baseline", CHAIN, *SMALL, "-o", str(tmp_path)])
    assert _stored(d, 0) == {} and "power_stored_w_A_at_10_m_s" in d["summary"][1]


def test_study_same_preset_changed_by_set_c_in(tmp_path):
    # both cars carry the chain; --set C_in changes only the studied one (measured: a different stored power)
    d = _ok(["study", "vehicle", "--baseline", CHAIN, *STUDY[2:], "--set", "C_in=470e-6", *SMALL, "-o", str(tmp_path)])
    a, b = d["summary"][0]["power_stored_w_A_at_10_m_s"], d["summary"][1]["power_stored_w_A_at_10_m_s"]
    assert a > 0 and b > 0 and abs(a - b) > 1e-6 * b


def test_study_class_h_diverges_is_a_failed_check(tmp_path):
    # class H at 10 m/s drives the sedan's chain past its circuit's resonance: the chain's own check fails and says
    # how (exit 3, one line), rather than a number
    code, _out, err = _run([*STUDY, "--classes", "H", "--speeds", "10", "--duration", "1", "-o", str(tmp_path)])
    assert code == 3, (code, err)
    assert "result failed its own check" in err and "Traceback" not in err
