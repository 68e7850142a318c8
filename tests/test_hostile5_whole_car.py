"""Hostile pass of the whole car's new options in every command that takes them (issue 21).

The half and full car's real-damper elements per corner (``--set F_c_f=20``, ``stroke_max_r``, ``c_s_comp_f``,
``damper_map_f``, …; theory §9.7), a law per corner (``--control skyhook:2500`` on generic_sedan_emd), the averaged
chain at every corner (generic_sedan_chain, ``--control constant:1000``; theory §3.6), in ``simulate``, ``route``,
``study vehicle``, ``sweep``, ``random``, ``modes``, ``harmonic``, ``loop``, ``fmu export`` and ``presets``.

Each case: CLI arguments run in-process (typer's CliRunner) and the outcome — a clean refusal (exit 2, one stderr
line holding a substring, no traceback), a failed self-check (exit 3, one line), or a run (exit 0) whose value is
checked against an oracle (the energy ledger, the corners' sum, the exact linear path, stored < in).
"""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from cli_helpers import run_error, run_json, runner
from regensus.cli import app

V, E, C = "generic_sedan", "generic_sedan_emd", "generic_sedan_chain"
BUMP = ["-r", "bump:0.02:2:10"]
SINE = ["-r", "sine:2:0.01"]
SIM = ["simulate", "-p", V, *BUMP, "-t", "0.5"]  # the nonlinear car at every corner (a --set element)
LAW = ["simulate", "-p", E, *BUMP, "-t", "0.5", "--control", "skyhook:2500"]  # a law at every corner
CHAIN = ["simulate", "-p", C, *SINE, "-t", "10", "--control", "constant:1000"]  # the chain at every corner


@pytest.fixture(scope="module")
def d(tmp_path_factory):
    root = tmp_path_factory.mktemp("whole_car")
    (root / "map.csv").write_text("velocity_m_s,force_n\n-1,-1000\n0,0\n1,1000\n", encoding="utf-8")
    (root / "mapbom.csv").write_bytes(b"\xef\xbb\xbfvelocity_m_s,force_n\n-1,-1000\n0,0\n1,1000\n")
    (root / "empty.csv").write_text("", encoding="utf-8")
    (root / "garbage.csv").write_text("velocity_m_s,force_n\nabc,def\n", encoding="utf-8")
    (root / "route.toml").write_text(
        'title = "t"\n[[segment]]\nroad_class = "C"\nspeed_m_s = 20\nlength_m = 400\n', encoding="utf-8"
    )
    (root / "route_v0.toml").write_text('[[segment]]\nroad_class = "C"\nspeed_m_s = 0\nlength_m = 400\n')
    (root / "route_long.toml").write_text('[[segment]]\nroad_class = "C"\nspeed_m_s = 20\nlength_m = 1e12\n')
    (root / "route_bom.toml").write_bytes(
        b'\xef\xbb\xbftitle = "t"\n[[segment]]\nroad_class = "C"\nspeed_m_s = 20\nlength_m = 400\n'
    )
    (root / "route_prof.toml").write_text('[[segment]]\nprofile = "prof.csv"\nspeed_m_s = 10\n', encoding="utf-8")
    (root / "trace.csv").write_text("0 0\n1 5\n4 5\n5 0\n", encoding="utf-8")
    (root / "route_trace.toml").write_text('[[segment]]\nspeed_trace = "trace.csv"\nroad_class = "C"\n')
    x = np.arange(0.0, 120.0, 0.05)
    np.savetxt(root / "prof.csv", np.column_stack([x, 0.01 * np.sin(2 * np.pi * x / 5.0)]), delimiter=",")
    (root / "scen_vehicle.toml").write_text(
        'title = "t"\n[[suspensions]]\nlabel = "c"\npreset = "generic_sedan_chain"\n', encoding="utf-8"
    )
    (root / "scen_corner_name.toml").write_text(
        'title = "t"\n[[suspensions]]\nlabel = "c"\npreset = "li2019_car"\nset = { F_c_f = 20.0 }\n', encoding="utf-8"
    )
    sweep = (
        'preset = "{p}"\nanalysis = "{a}"\n{fixed}\n[design]\nmethod = "grid"\n[design.parameters]\n{var}\n'
        '[time_domain]\nroad = "sine:1.5:0.01"\nduration_s = 1.0\n'
    )
    for name, p, a, fixed, var in [
        ("sw_fixed", V, "time_domain", "set = { F_c_f = 20.0 }", "c_s_f = { values = [1000.0, 2000.0] }"),
        ("sw_var", V, "time_domain", "", "F_c_f = { values = [0.0, 20.0] }"),
        ("sw_stop", V, "time_domain", "", "stroke_max_r = { values = [0.05, 0.1] }"),
        ("sw_rr", V, "random_road", "set = { stroke_max_r = 0.05 }", "c_s_f = { values = [1000.0, 2000.0] }"),
        ("sw_chain", C, "time_domain", "", "c_e_f = { values = [1000.0, 2000.0] }"),
        ("sw_quarter_name", V, "time_domain", "", "F_c = { values = [0.0, 20.0] }"),
        ("sw_harvester", C, "harvester", "", "c_e_f = { values = [1000.0, 2000.0] }"),
    ]:
        text = sweep.format(p=p, a=a, fixed=fixed, var=var)
        if a == "random_road":
            text = text.split("[time_domain]")[0]
        (root / f"{name}.toml").write_text(text, encoding="utf-8")
    return root


def fill(args, d):
    return [a.replace("{d}", str(d)) for a in args]


# (args, message substring): exit 2, one stderr line, no traceback
REFUSALS = [
    # --- simulate: per-corner element values
    ([*SIM, "--set", "F_c_f=nan"], "finite number"),
    ([*SIM, "--set", "F_c_f=inf"], "finite number"),
    ([*SIM, "--set", "F_c_f=-inf"], "finite number"),
    ([*SIM, "--set", "F_c_f=-5"], "must be in [0, 100000] N"),
    ([*SIM, "--set", "F_c_f=1e12"], "must be in [0, 100000] N"),
    ([*SIM, "--set", "F_c_f=abc"], "the value must be a number"),
    ([*SIM, "--set", "F_c_f="], "F_c_f"),
    ([*SIM, "--set", "F_c_x=20"], "did you mean F_c_r"),
    ([*SIM, "--set", "F_c=20"], "F_c"),
    ([*SIM, "--set", "stroke_max_r=-0.05"], "stroke_max_r = -0.05 is invalid"),
    ([*SIM, "--set", "stroke_max_r=0"], "stroke_max_r = 0.0 is invalid"),
    ([*SIM, "--set", "stroke_max_r=nan"], "stroke_max_r"),
    ([*SIM, "--set", "stroke_max_r=5"], "stroke_max_r"),
    ([*SIM, "--set", "c_s_comp_f=-1"], "c_s_comp_f"),
    ([*SIM, "--set", "c_s_comp_f=nan"], "c_s_comp_f"),
    ([*SIM, "--set", "v_blowoff_r=0.3"], "set both or neither"),
    ([*SIM, "--set", "v_blowoff_r=-0.3", "--set", "c_blowoff_r=500"], "v_blowoff_r"),
    ([*SIM, "--set", "damper_map_f={d}/map.csv"], "damper_map replaces the passive damper"),
    ([*SIM, "--set", "damper_map_f={d}/none.csv", "--set", "c_s_f=0"], "does not exist"),
    ([*SIM, "--set", "damper_map_f={d}/empty.csv", "--set", "c_s_f=0"], "damper_map"),
    ([*SIM, "--set", "damper_map_f={d}/garbage.csv", "--set", "c_s_f=0"], "damper_map"),
    (
        [*SIM, "--set", "F_c_f=20", "--set", "K_e=0.3"],
        "electrical-chain parameter(s) apply only to",
    ),  # a car without a chain
    ([*SIM, "--set", "F_c_f=20", "--set", "r_s=1"], "electrical-chain parameter(s) apply only to"),
    # --- simulate: options the nonlinear car does not read
    ([*SIM, "--set", "F_c_f=20", "--fidelity", "averaged"], "--fidelity"),
    ([*SIM, "--set", "F_c_f=20", "--substeps", "4"], "--substeps"),
    ([*SIM, "--set", "F_c_f=20", "--c-max", "3000"], "--c-max bounds a --control law"),
    ([*SIM, "--set", "F_c_f=20", "--c-min", "100"], "--c-min bounds a --control law"),
    ([*SIM, "--set", "F_c_f=20", "--converter", "bidirectional"], "--converter"),
    ([*SIM, "--set", "F_c_f=20", "--tire-damping", "network"], "--tire-damping"),
    ([*SIM, "--set", "F_c_f=20", "--tire-damping-frequency", "5"], "--tire-damping"),
    ([*SIM, "--set", "F_c_f=20", "--drive", "constant-speed:10"], "--drive"),
    ([*SIM, "--set", "F_c_f=20", "--model", "quarter"], "--model"),
    ([*SIM, "--set", "F_c_f=20", "--tracks", "sideways"], "tracks"),
    ([*SIM, "--set", "F_c_f=20", "--format", "xlsx"], "--format"),
    # --- simulate: duration and sample rate on the nonlinear car
    (["simulate", "-p", V, *BUMP, "--set", "F_c_f=20", "-t", "0"], "duration"),
    (["simulate", "-p", V, *BUMP, "--set", "F_c_f=20", "-t", "-1"], "duration"),
    (["simulate", "-p", V, *BUMP, "--set", "F_c_f=20", "-t", "nan"], "duration"),
    (["simulate", "-p", V, *BUMP, "--set", "F_c_f=20", "-t", "inf"], "duration"),
    (["simulate", "-p", V, *BUMP, "--set", "F_c_f=20", "-t", "1e9"], "samples"),
    ([*SIM, "--set", "F_c_f=20", "--sample-rate", "0"], "sample rate"),
    ([*SIM, "--set", "F_c_f=20", "--sample-rate", "-100"], "sample rate"),
    ([*SIM, "--set", "F_c_f=20", "--sample-rate", "nan"], "sample rate"),
    ([*SIM, "--set", "F_c_f=20", "--sample-rate", "1e12"], "samples"),
    # --- simulate: a law at every corner
    ([*LAW[:-1], "skyhook:-2500"], "must be in [0, 1e+08]"),
    ([*LAW[:-1], "skyhook:nan"], "must be in [0, 1e+08]"),
    ([*LAW[:-1], "skyhook:inf"], "skyhook"),
    ([*LAW[:-1], "skyhook"], "skyhook"),
    ([*LAW[:-1], "skyhok:2500"], "cannot read control 'skyhok:2500'"),  # fixed: said "no chain"
    ([*LAW[:-1], "2500"], "cannot read control '2500'"),  # fixed: said "has no harvesting chain"
    (["simulate", "-p", V, *BUMP, "-t", "0.5", "--control", "skyhok:1"], "cannot read control"),  # fixed
    ([*LAW[:-1], "hybrid:1000"], "hybrid"),
    ([*LAW, "--converter", "bidirectional"], "--c-min < 0"),
    ([*LAW, "--fidelity", "averaged"], "--fidelity sets the harvesting chain"),
    ([*LAW, "--substeps", "4"], "--substeps sets the harvesting chain"),
    ([*LAW, "--drive", "constant-speed:10"], "a vehicle runs its chains on a road"),
    ([*LAW, "--c-min", "nan"], "c_min must be in"),
    ([*LAW, "--c-min", "3000", "--c-max", "1000"], "c"),
    ([*LAW, "--set", "c_e_f=500"], "drop --set c_e_f"),  # fixed: was silently dropped
    ([*LAW, "--set", "R_load_r=3"], "drop --set R_load_r"),  # fixed: was silently dropped
    ([*LAW, "--set", "K_e=0.3"], "electrical-chain parameter(s) apply only to"),
    # --- simulate: the chain at every corner
    ([*CHAIN, "--fidelity", "switched"], "the chain at every corner is the averaged one"),
    ([*CHAIN, "--fidelity", "exact"], "fidelity"),
    ([*CHAIN, "--substeps", "4"], "--substeps is not read"),
    ([*CHAIN, "--substeps", "-1"], "substeps"),
    ([*CHAIN, "--drive", "constant-speed:10"], "a vehicle runs its chains on a road"),
    ([*CHAIN, "--converter", "bidirectional"], "--converter"),
    ([*CHAIN, "--c-max", "3000"], "--c-max is not read"),
    ([*CHAIN, "--c-min", "100"], "--c-min is not read"),
    ([*CHAIN, "--sample-rate", "100"], "--sample-rate is not read"),
    ([*CHAIN, "--tire-damping", "network"], "--tire-damping"),
    ([*CHAIN, "--set", "c_e_f=3000"], "drop --set c_e_f"),  # fixed: was silently dropped
    ([*CHAIN, "--set", "k_e_r=30"], "drop --set k_e_r"),  # fixed: was silently dropped
    ([*CHAIN, "--set", "stroke_max_r=0.05"], "stroke"),
    ([*CHAIN[:-1], "constant:-1000"], "corner fl: reference damping must be finite, >= 0"),
    ([*CHAIN[:-1], "constant:nan"], "corner fl: reference damping must be finite"),
    ([*CHAIN[:-1], "fixed-duty:1.5"], "duty"),
    (["simulate", "-p", C, *SINE, "-t", "0", "--control", "constant:1000"], "duration"),
    (["simulate", "-p", C, *SINE, "-t", "nan", "--control", "constant:1000"], "duration"),
    (["simulate", "-p", C, *SINE, "-t", "-5", "--control", "constant:1000"], "duration"),
    (["simulate", "-p", C, "-r", "csv:{d}/none.csv:10", "-t", "10", "--control", "constant:1000"], "none.csv"),
    (["simulate", "-p", C, "-r", "crg:{d}/none.crg:10", "-t", "10", "--control", "constant:1000"], "none.crg"),
    (["simulate", "-p", C, "-r", "iso:Z:20", "-t", "10", "--control", "constant:1000"], "class"),
    (["simulate", "-p", C, "-r", "iso:C:-20", "-t", "10", "--control", "constant:1000"], "speed"),
    (
        ["simulate", "-p", C, "-r", "bump:0.02:2:10", "-t", "10", "--control", "constant:1000", "--tracks", "x"],
        "tracks",
    ),
    # --- more edges of the new engines
    ([*LAW[:-1], "max-harvest"], "has no machine"),  # fixed: advised --set k_e=… (no vehicle name)
    (["simulate", "-p", V, *SINE, "-t", "1", "--set", "F_c_f=20", "--control", "max-harvest"], "has no machine"),
    ([*CHAIN[:-1], "fixed-duty:0.5"], "takes a constant reference or a semi-active law"),
    ([*CHAIN[:-1], "piecewise:0:1000,5:2000"], "takes a constant reference or a semi-active law"),
    ([*CHAIN[:-1], "constant:1e9"], "beyond any damper"),
    (["simulate", "-p", V, *BUMP, "--set", "F_c_f=20", "-t", "0.0001"], "at least 3 samples"),
    ([*SIM, "--set", "F_c_f=20", "--sample-rate", "10"], "above the Nyquist frequency"),
    ([*SIM, "--set", "F_c_f=20", "-r", "crg:{d}/x.crg:10"], "does not exist"),
    ([*SIM, "--set", "c_s_comp_f=1e9"], "c_s_comp_f = 1000000000.0 is invalid"),
    ([*LAW, "--model", "half", "--tracks", "identical"], "read for iso: roads only"),
    ([*LAW, "--c-min", "-500", "--converter", "bidirectional"], "--converter sets the ideal semi-active quarter"),
    (["random", "-p", C, "-c", "C", "-u", "20", "--seat", "0.5:0.3"], "--seat must be X,Y"),
    (["run", "{d}/scen_vehicle.toml", "-o", "{d}/run1"], "is a vehicle"),
    (["run", "{d}/scen_corner_name.toml", "-o", "{d}/run2"], "unknown parameter 'F_c_f'"),
    ([*CHAIN, "--set", "c_t_alpha_f=1"], "a c_t(f) law's"),  # fixed: was silently dropped (the quarter's refuses)
    ([*CHAIN, "--set", "c_t_beta_r=1"], "a c_t(f) law's"),  # fixed
    ([*CHAIN, "--set", "c_s_comp_f=3000", "--set", "c_s_f=1000"], "has no c_s_comp"),
    ([*CHAIN, "--set", "damper_map_f={d}/map.csv", "--set", "c_s_f=0"], "has no damper_map"),
    ([*CHAIN, "--set", "eta_screw_fwd_f=0.8"], "has no eta_screw_fwd"),
    (
        [*LAW, "--set", "eta_screw_fwd_f=0.8"],
        "a semi-active law with eta_screw_fwd_f",
    ),  # the screw runs on a vehicle; with a law refused
    (["simulate", "-p", V, *BUMP, "-t", "0.5", "--substeps", "4"], "--substeps sets the harvesting chain"),
    (["simulate", "-p", V, *BUMP, "-t", "0.5", "--fidelity", "averaged"], "--fidelity sets the harvesting chain"),
    (["simulate", "-p", C, *BUMP, "-t", "0.5", "--drive", "constant-speed:10"], "a vehicle runs its chains"),
    (["simulate", "-p", C, *BUMP, "-t", "0.5", "--c-max", "3000"], "--c-max bounds a --control law"),
    (["simulate", "-p", C, *BUMP, "-t", "0.5", "--converter", "bidirectional"], "--converter"),
    ([*CHAIN, "--format", "parquet"], "add --output DIR"),
    (["simulate", "-p", C, *SINE, "-t", "1e7", "--control", "constant:1000"], "shorten the run"),
    (["simulate", "-p", C, *SINE, "-t", "1e6", "--control", "constant:1000", "-o", "{d}/big"], "shorten the run"),
    # --- the commands whose half and full car are linear
    (["modes", "-p", V, "--set", "F_c_f=20"], "take linear dampers"),
    (["modes", "-p", C, "--set", "stroke_max_r=0.05"], "take linear dampers"),
    (["modes", "-p", V, "--set", "damper_map_f={d}/mapbom.csv", "--set", "c_s_f=0"], "take linear dampers"),
    (["modes", "-p", C, "--set", "K_e=0.3"], "this run does not read it"),
    (["modes", "-p", C, "--model", "quarter"], "--model"),
    (["random", "-p", V, "-c", "C", "-u", "20", "--set", "F_c_f=20"], "take linear dampers"),
    (["random", "-p", C, "-c", "C", "-u", "20", "--set", "c_s_comp_r=3000"], "take linear dampers"),
    (["random", "-p", C, "-c", "C", "-u", "20", "--set", "K_e=0.3"], "this run does not read it"),
    (["random", "-p", C, "-c", "C", "-u", "nan"], "speed"),
    (["route", "{d}/route.toml", "-p", V, "--set", "F_c_f=20"], "take linear dampers"),
    (["route", "{d}/route.toml", "-p", C, "--set", "stroke_max_r=0.05"], "take linear dampers"),
    (["route", "{d}/route.toml", "-p", C, "--set", "F_c_f=nan"], "finite number"),
    (["route", "{d}/nothere.toml", "-p", C], "nothere.toml"),
    (["route", "{d}/route_v0.toml", "-p", C], "speed must be > 0"),
    (["route", "{d}/route_long.toml", "-p", C], "less than or equal to 100000000"),
    (["route", "{d}/route.toml", "-p", C, "--model", "quarter"], "--model must be full or half"),
    (
        ["study", "vehicle", "-p", V, "--set", "F_c_f=20", "--classes", "C", "--speeds", "20", "-t", "1"],
        "take linear dampers",
    ),
    (["fmu", "export", "-p", V, "--set", "F_c_f=20", "-o", "{d}/b.fmu"], "take linear dampers"),
    (["fmu", "export", "-p", E, "--set", "stroke_max_r=0.05", "-o", "{d}/c.fmu"], "take linear dampers"),
    # fixed: the chain-left-out warning came first, so a refused export printed two lines
    (["fmu", "export", "-p", C, "--set", "K_e=0.3", "-o", "{d}/d.fmu"], "this run does not read it"),
    # fixed: --chain none checked a vehicle's --set against the quarter car's names ("did you mean F_c?")
    (["fmu", "export", "-p", C, "--chain", "none", "--set", "F_c_f=20", "-o", "{d}/e.fmu"], "take linear dampers"),
    (["fmu", "export", "-p", C, "--chain", "averaged", "-o", "{d}/f.fmu"], "not in the FMU export yet"),
    (["fmu", "export", "-p", C, "--chain", "both", "-o", "{d}/f.fmu"], "--chain must be averaged or none"),
    (["fmu", "export", "-p", C, "--model", "quarter", "-o", "{d}/g.fmu"], "--model"),
    # --- the quarter-car commands refuse a vehicle preset whatever is set
    (["harmonic", "-p", C, "-f", "2", "-a", "0.01"], "is a vehicle"),
    (["harmonic", "-p", V, "--set", "F_c_f=20", "-f", "2", "-a", "0.01"], "is a vehicle"),
    (["loop", "-p", C, "-f", "2", "-a", "0.01"], "is a vehicle"),
    (["loop", "-p", E, "--set", "F_c_f=20", "-f", "2", "-a", "0.01"], "is a vehicle"),
    # --- sweeps over a vehicle: its half and full car are linear (the nonlinear corners run in simulate)
    (["sweep", "{d}/sw_fixed.toml", "-o", "{d}/o1", "--serial", "--no-report"], "regensus simulate"),
    (["sweep", "{d}/sw_var.toml", "-o", "{d}/o2", "--serial", "--no-report"], "regensus simulate"),
    (["sweep", "{d}/sw_stop.toml", "-o", "{d}/o3", "--serial", "--no-report"], "nonlinear damper element"),
    (["sweep", "{d}/sw_rr.toml", "-o", "{d}/o4", "--serial", "--no-report"], "take linear dampers"),
    (["sweep", "{d}/sw_quarter_name.toml", "-o", "{d}/o5", "--serial", "--no-report"], "F_c"),
    # fixed: said "use Vehicle.from_preset('generic_sedan_chain') (CLI: --model full|half)" in a sweep file
    (["sweep", "{d}/sw_harvester.toml", "-o", "{d}/o6", "--serial", "--no-report"], "analysis 'harvester' sweeps"),
]


@pytest.mark.parametrize(
    "args, message", REFUSALS, ids=[f"{' '.join(a[:3])} #{i}" for i, (a, _) in enumerate(REFUSALS)]
)
def test_refused_in_one_line(d, args, message):
    line = run_error(*fill(args, d))
    assert message in line, line
    assert line.startswith(("error:", "Error:", "Usage")), line


# (args, message substring): the run fails its own check, exit 3 in one line
CHECK_FAILS = [
    (["simulate", "-p", C, *SINE, "-t", "1", "--control", "constant:1000"], "the window is too short"),
    # the corner named is the one asking for the longest run (its advice covers the others)
    (["simulate", "-p", C, "-r", "iso:C:20:1", "-t", "2", "--control", "constant:1000"], "at corner "),
    (
        ["simulate", "-p", C, "-r", "iso:C:20:1", "-t", "2", "--control", "constant:1000", "--model", "half"],
        "corner f ",
    ),
    (["simulate", "-p", C, "-r", "pothole:0.03:0.5:10", "-t", "2", "--control", "constant:1000"], "steady state"),
]


@pytest.mark.parametrize("args, message", CHECK_FAILS, ids=[f"#{i}" for i in range(len(CHECK_FAILS))])
def test_failed_self_check_is_exit_3_in_one_line(args, message):
    res = runner.invoke(app, args)
    # one error line (plausibility warnings are their own "warning:" lines: the pothole drives every corner's
    # machine beyond its maximum speed)
    lines = [ln for ln in res.stderr.strip().splitlines() if ln and not ln.startswith("warning:")]
    assert res.exit_code == 3 and len(lines) == 1 and "Traceback" not in res.output, res.output
    assert message in lines[0] and "failed its own check" in lines[0], lines[0]


def test_chain_on_a_bump_advice_is_reachable():
    base = ["simulate", "-p", C, *BUMP, "--control", "constant:1000"]
    res = runner.invoke(app, [*base, "-t", "1"])
    assert res.exit_code == 3
    need = float(re.search(r"run at least ([0-9.e+]+) s", res.stderr).group(1))
    res2 = runner.invoke(app, [*base, "-t", f"{math.ceil(need)}", "--json"])
    assert res2.exit_code == 0, res2.stderr


# ------------------------------------------------------------------------------------------- runs
def _ledger_closes(data, tol):
    """The energy ledger's relative residual: |road work − dissipated − stored change| / road work."""
    assert abs(data["energy_relative_residual"]) < tol, data["energy_relative_residual"]


def test_friction_at_every_corner_closes_its_ledger_and_corners_sum():
    data = run_json(*SIM, "--set", "F_c_f=20")
    assert data["model"] == "full" and set(data["corners"]) == {"fl", "fr", "rl", "rr"}
    # the compiled integrator's ledger (theory §9.7) closes to its rtol-level: 1e-6 (measured 5e-10)
    _ledger_closes(data, 1e-6)
    # the corners' friction sums to the total (the same sums: 1e-12); the rear has none (F_c_r = 0)
    fr = {c: v["power_friction_mean_w"] for c, v in data["corners"].items()}
    assert sum(fr.values()) == pytest.approx(data["power_friction_mean_w"], rel=1e-12)
    assert fr["fl"] > 0 and fr["rl"] == 0 and fr["fl"] == pytest.approx(fr["fr"], rel=1e-9)  # symmetric bump
    assert data["power_friction_mean_w"] == pytest.approx(data["energy_dissipated_friction_j"] / 0.5, rel=1e-12)


def test_inactive_stop_is_the_exact_linear_car():
    # a stop at 0.2 m is never reached on a 20 mm bump: the compiled integrator's run equals the exact
    # discretisation of the linear car (another solver) to its error control: 1e-5 relative (measured 1.5e-10)
    lin = run_json("simulate", "-p", V, *BUMP, "-t", "0.5")
    stop = run_json("simulate", "-p", V, *BUMP, "-t", "0.5", "--set", "stroke_max_r=0.2")
    assert stop["stop_contacts"] == 0
    for key in ("body_acceleration_rms", "pitch_acceleration_rms", "power_damper_mean_w", "road_power_mean_w"):
        assert stop[key] == pytest.approx(lin[key], rel=1e-5), key


def test_stop_that_is_hit_counts_contacts_and_dissipates():
    data = run_json("simulate", "-p", V, "-r", "bump:0.1:1:10", "-t", "0.5", "--set", "stroke_max_r=0.01")
    assert data["stop_contacts"] > 0 and data["energy"]["dissipated_stop_j"] >= 0
    _ledger_closes(data, 1e-5)  # the stop's stiff contact: 1e-5 (measured below 1e-7)


def test_law_at_every_corner_half_car_is_the_full_car_without_roll(d):
    half = run_json(*LAW, "--model", "half")
    full = run_json(*LAW)
    assert half["model"] == "half" and set(half["corners"]) == {"f", "r"}
    _ledger_closes(half, 1e-6)
    assert all(c["law"] for c in half["corners"].values())
    # the half car's corner is an axle (both wheels): its motor power is the corners' sum, and on a bump under
    # both tracks (no roll) it equals the full car's axle, fl + fr (another model, 4 vs 7 DOF): 1e-6 relative,
    # the two integrators' error control (measured 2.5e-8)
    assert half["power_motor_mean_w"] == pytest.approx(sum(c["power_motor_mean_w"] for c in half["corners"].values()))
    fc = full["corners"]
    assert half["corners"]["f"]["power_motor_mean_w"] == pytest.approx(
        fc["fl"]["power_motor_mean_w"] + fc["fr"]["power_motor_mean_w"], rel=1e-6
    )
    assert half["power_motor_mean_w"] == pytest.approx(full["power_motor_mean_w"], rel=1e-6)


def test_damper_map_with_bom_at_every_corner_is_its_linear_damper(d):
    # the map (-1, -1000), (0, 0), (1, 1000) is c = 1000 N·s/m, extrapolated with its end slopes: the compiled
    # integrator with the map at the front corners equals the exact linear car with c_s_f = 1000 (another
    # solver) to its error control: 1e-5 relative (measured below 1e-8)
    data = run_json(*fill([*SIM, "--set", "damper_map_f={d}/mapbom.csv", "--set", "c_s_f=0"], d))
    lin = run_json(*SIM, "--set", "c_s_f=1000")
    _ledger_closes(data, 1e-6)
    for key in ("body_acceleration_rms", "pitch_acceleration_rms", "power_damper_mean_w"):
        assert data[key] == pytest.approx(lin[key], rel=1e-5), key


def test_chain_at_every_corner_stored_below_in_and_corners_sum():
    data = run_json(*CHAIN)
    assert set(data["corners"]) == {"fl", "fr", "rl", "rr"} and data["fidelity"] == "averaged"
    # the averaged chain's ledger: 1e-3 (the chain's own check; measured 1.6e-5)
    _ledger_closes(data, 1e-3)
    for key in ("power_in_w", "power_out_w", "power_stored_w"):
        assert sum(c[key] for c in data["corners"].values()) == pytest.approx(data[key], rel=1e-9), key
    assert 0 < data["power_stored_w"] < data["power_out_w"] < data["power_in_w"]
    # the converter's efficiency is its output over its input (the same window's means: 1e-9)
    assert data["efficiency_dcdc"] == pytest.approx(data["power_out_w"] / data["power_in_w"], rel=1e-9)
    assert 0 < data["efficiency_system"] < data["efficiency_dcdc"] < 1


def test_chain_half_car_and_friction():
    data = run_json(*CHAIN, "--model", "half", "--set", "F_c_f=20")
    assert data["model"] == "half" and set(data["corners"]) == {"f", "r"}
    _ledger_closes(data, 1e-3)
    assert data["corners"]["f"]["energy"]["friction_j"] > 0 and data["corners"]["r"]["energy"]["friction_j"] == 0


def test_chain_output_time_series_is_its_summary(tmp_path):
    import pandas as pd

    out = tmp_path / "o"
    data = run_json(*CHAIN, "-o", str(out))
    df = pd.read_parquet(out / "harvest.parquet")
    assert {"p_stored_w_fl", "p_stored_w_rr", "p_gen_w_fl"} <= set(df.columns)
    t = df.time_s.to_numpy()
    m = t >= 5.0  # the summary's window: the run's second half
    # the written stored power's trapezoid mean over the window is the corner's summary: 1e-3 (the record's
    # 1 ms sampling of a 33 µs step; measured 1.9e-4); the generator's mean is the corner's power in: 1e-6
    stored = np.trapezoid(df.p_stored_w_fl.to_numpy()[m], t[m]) / (t[m][-1] - t[m][0])
    assert stored == pytest.approx(data["corners"]["fl"]["power_stored_w"], rel=1e-3)
    assert df.p_gen_w_fl[m].mean() == pytest.approx(data["corners"]["fl"]["power_in_w"], rel=1e-6)


def test_chain_output_csv(tmp_path):
    out = tmp_path / "o"
    res = runner.invoke(app, [*CHAIN, "-o", str(out), "--format", "csv", "--json"])
    assert res.exit_code == 0, res.output
    header = (out / "harvest.csv").read_text(encoding="utf-8").splitlines()[0]
    assert "p_stored_w_fl" in header and "p_stored_w_rr" in header, header


def test_nonlinear_output_time_series_is_its_ledger(tmp_path):
    import pandas as pd

    out = tmp_path / "o"
    data = run_json(*SIM, "--set", "F_c_f=20", "-o", str(out))
    df = pd.read_parquet(out / "simulation.parquet")
    f, v, t = (df[k].to_numpy() for k in ("force_friction_fl_n", "stroke_velocity_fl_m_s", "time_s"))
    # the smoothed Coulomb force F_c tanh(ṡ/v_ε) never exceeds F_c = 20 N (c_fric = 0): 1e-9
    assert np.abs(f).max() <= 20.0 * (1 + 1e-9)
    # ∫ F_f ṡ dt by the trapezoid rule on the written samples is the corner's friction energy of the
    # integrator's own quadrature: 1e-3 (1 kHz samples; measured 2e-9)
    assert np.trapezoid(f * v, t) == pytest.approx(data["corners"]["fl"]["energy_dissipated_friction_j"], rel=1e-3)


@pytest.mark.parametrize("args", [CHAIN, [*SIM, "--set", "F_c_f=20"]], ids=["chain", "nonlinear"])
def test_vehicle_output_writes_a_figure(tmp_path, args):
    res = runner.invoke(app, [*args, "-o", str(tmp_path / "o"), "--json"])
    assert res.exit_code == 0, res.output
    assert any(p.suffix in (".png", ".svg") for p in (tmp_path / "o").iterdir())


@pytest.mark.parametrize("tracks", ["identical", "independent", "isotropic"])
def test_iso_road_with_tracks_nonlinear(tracks):
    data = run_json("simulate", "-p", V, "-r", "iso:C:20:1", "-t", "0.5", "--set", "F_c_f=20", "--tracks", tracks)
    _ledger_closes(data, 1e-6)
    fl, fr = data["corners"]["fl"]["body_acceleration_rms"], data["corners"]["fr"]["body_acceleration_rms"]
    if tracks == "identical":  # the same profile under both tracks: no roll, left = right (1e-9)
        assert fl == pytest.approx(fr, rel=1e-9) and abs(data["roll_acceleration_rms"]) < 1e-9
    else:
        assert data["roll_acceleration_rms"] > 0


def test_tracks_on_a_bump_is_refused_or_unread():
    res = runner.invoke(app, [*SIM, "--set", "F_c_f=20", "--tracks", "independent"])
    lines = [ln for ln in res.stderr.strip().splitlines() if ln]
    assert res.exit_code == 2 and len(lines) == 1 and "tracks" in lines[0], res.output


def test_csv_profile_chain(d):
    data = run_json("simulate", "-p", C, "-r", f"csv:{d}/prof.csv:10", "-t", "11", "--control", "constant:1000")
    assert 0 < data["power_stored_w"] < data["power_in_w"]


def test_very_short_duration_nonlinear():
    data = run_json("simulate", "-p", V, *BUMP, "-t", "0.01", "--set", "F_c_f=20")
    assert data["samples"] == 11


def test_law_skyhook_zero_is_the_constant_zero_damping():
    # skyhook:0 sets zero EM damping at every corner: the motors absorb nothing (exactly 0)
    data = run_json(*LAW[:-1], "skyhook:0")
    assert data["power_motor_mean_w"] == 0.0


def test_modes_and_random_of_the_chain_preset_are_its_linear_car():
    # generic_sedan_chain is generic_sedan_emd with a chain: its linear analyses are the same car (1e-12)
    a, b = run_json("modes", "-p", C), run_json("modes", "-p", E)
    assert a["natural_frequencies_hz"] == pytest.approx(b["natural_frequencies_hz"], rel=1e-12)
    r1 = run_json("random", "-p", C, "-c", "C", "-u", "20")
    r2 = run_json("random", "-p", E, "-c", "C", "-u", "20")
    assert r1["body_acceleration_rms"] == pytest.approx(r2["body_acceleration_rms"], rel=1e-12)


def test_route_chain_stored_below_in(d):
    data = run_json("route", str(d / "route.toml"), "-p", C)
    assert set(data["corners"]) == {"fl", "fr", "rl", "rr"}
    assert 0 < data["energy_stored_wh"] < data["energy_wh"]
    assert data["energy_stored_wh"] == pytest.approx(
        sum(c["energy_stored_wh"] for c in data["corners"].values()), rel=1e-12
    )


def test_fmu_export_chain_preset_warns_once_and_chain_none_takes_vehicle_names(d):
    res = runner.invoke(app, ["fmu", "export", "-p", C, "-o", str(d / "w.fmu"), "--json"])
    assert res.exit_code == 0, res.output
    w = json.loads(res.stdout)["warnings"]
    assert len(w) == 1 and "chain at every corner" in w[0]
    # fixed: --chain none on a vehicle refused its own c_s_f ("unknown parameter 'c_s_f' (did you mean c_s?)")
    data = run_json("fmu", "export", "-p", C, "--chain", "none", "--set", "c_s_f=100", "-o", str(d / "n.fmu"))
    assert data["warnings"] == [] and data["parameters"]


def test_presets_lists_the_chain_preset():
    data = run_json("presets")
    assert C in data and E in data and V in data


def test_sweep_chain_preset_linear_time_domain(d):
    data = run_json("sweep", str(d / "sw_chain.toml"), "-o", str(d / "oc"), "--serial", "--no-report")
    assert data["n_designs"] == 2 and data["designs_failed"] == 0


def test_warnings_name_the_corner():
    # a 100 kN friction at the front corners lifts the front tires: the warning names each corner, on stderr and
    # in the JSON warnings list, and the rear corners (no friction) are not named
    res = runner.invoke(app, ["simulate", "-p", V, *BUMP, "-t", "0.2", "--set", "F_c_f=100000", "--json"])
    assert res.exit_code == 0, res.output
    w = json.loads(res.stdout)["warnings"]
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("warning:")]
    assert len(lines) == len(w) >= 2
    assert any("corner fl" in x for x in w) and any("corner fr" in x for x in w)
    assert not any("corner rl" in x or "corner rr" in x for x in w)


@pytest.mark.parametrize(
    "args",
    [
        [*CHAIN],
        [*SIM, "--set", "F_c_f=20", "--model", "half"],
        [*LAW],
    ],
    ids=["chain", "nonlinear-half", "law"],
)
def test_human_output_runs(args):
    res = runner.invoke(app, args)
    assert res.exit_code == 0 and res.stdout.strip() and "Traceback" not in res.output, res.output


def test_chain_max_harvest_stores_less_than_constant_absorbs():
    # max-harvest (the machine's matched damping) at every corner: the ledger closes (1e-3, the chain's check)
    data = run_json(*CHAIN[:-1], "max-harvest")
    _ledger_closes(data, 1e-3)
    assert 0 < data["power_stored_w"] < data["power_in_w"]


UNREAD_TIRE_LAW = [
    ["simulate", "-p", V, *SINE, "-t", "0.5", "--set", "c_t_alpha_f=1"],
    ["simulate", "-p", V, *SINE, "-t", "0.5", "--set", "F_c_f=20", "--set", "c_t_alpha_f=1"],
    ["modes", "-p", V, "--set", "c_t_beta_r=1"],
    ["random", "-p", C, "-c", "C", "-u", "20", "--set", "c_t_alpha_f=1"],
]


@pytest.mark.parametrize(
    "args", UNREAD_TIRE_LAW, ids=[" ".join(a[:3]) + f" #{i}" for i, a in enumerate(UNREAD_TIRE_LAW)]
)
def test_unread_tire_law_coefficients_are_refused(args):
    # a c_t(f) law's coefficient on an axle with a constant c_t is read by no vehicle engine: one line, exit 2
    line = run_error(*args)
    assert "c_t(f) law's coefficient" in line and "drop c_t_" in line


def _route_consistent(data):
    """Stored energy is the corners' sum (1e-12) and below what the motors absorb (the chain's losses)."""
    assert data["energy_stored_wh"] == pytest.approx(
        sum(c["energy_stored_wh"] for c in data["corners"].values()), rel=1e-12
    )
    assert 0 < data["energy_stored_wh"] < data["energy_wh"]


@pytest.mark.parametrize("name", ["route_prof", "route_trace", "route_bom"])
def test_route_chain_time_domain_and_bom(d, name):
    _route_consistent(run_json("route", str(d / f"{name}.toml"), "-p", C))


def test_route_chain_reads_c_e_as_its_reference(d):
    # on a route the chain's reference is each corner's c_e (the preset's note): c_e_f changes the stored energy
    a = run_json("route", str(d / "route_prof.toml"), "-p", C)
    b = run_json("route", str(d / "route_prof.toml"), "-p", C, "--set", "c_e_f=500")
    _route_consistent(b)
    assert b["corners"]["fl"]["energy_stored_wh"] != pytest.approx(a["corners"]["fl"]["energy_stored_wh"], rel=1e-3)
