"""Third hostile pass over the harvesting chain's options (issue 20, part D): `simulate` on its chain paths (both
fidelities, the dynamometer drive, control laws), the ideal semi-active car, `study laws` and `study rig-efficiency`.

Principle under test: an option a run does not read is refused (exit 2, one line saying why and what to set
instead); bad values are refused the same way; the runs that answer are checked against an independent value.
"""

from __future__ import annotations

import json
import math

import pytest
from typer.testing import CliRunner

from cli_helpers import run_error, run_json
from regensus.cli import app

RIG = ["simulate", "--preset", "li2019_rig"]
CAR = ["simulate", "--preset", "li2019_car"]
ROAD = [*RIG, "--road", "sine:3:0.008", "--duration", "0.5"]  # refused before any run: the duration is never spent
CHAIN = [*ROAD, "--control", "constant:1000"]
AVG = [*CHAIN, "--fidelity", "averaged"]
DYNO = [*RIG, "--drive", "constant-speed:64", "--duration", "0.2"]
DUTY = [*DYNO, "--control", "fixed-duty:0.4"]
SEMI = [*CAR, "--road", "iso:C:20:1", "--duration", "0.5"]
ISO = [*RIG, "--road", "iso:C:20:1", "--duration", "0.5"]  # a random road (refused before any run)
LAWS = ["study", "laws", "--duration", "1"]
RIGEFF = ["study", "rig-efficiency", "--duration", "0.5"]

#: the rig's OCV table used by the file cases (SOC [1], OCV [V])
TABLE = "soc,ocv_v\n0,11.5\n0.5,12.2\n1,12.8\n"


def _files(tmp_path):
    """The OCV table files of the cases: a good one, a BOM one, an empty one, a garbage one, a directory."""
    files = {
        "good": TABLE,
        "bom": "\ufeff0,11.5\n0.5,12.2\n1,12.8\n",
        "empty": "",
        "garbage": "soc,ocv_v\n0,abc\n1,12\n",
        "falling": "0,12.8\n1,11.5\n",
        "flat": "0,12\n1,12\n",
    }
    out = {}
    for name, text in files.items():
        p = tmp_path / f"{name}.csv"
        p.write_text(text, encoding="utf-8")
        out[name] = str(p)
    sweep = (
        'preset = "li2019_rig"\nanalysis = "harvester"\n{extra}\n[design]\nmethod = "grid"\n'
        "[design.parameters]\n{param} = {{ values = [{values}] }}\n[harvester]\n{drive}\nduration_s = 0.5\n"
    )
    road, dyno = 'road = "sine:2:0.008"', 'drive = "constant-speed:100"\ncontrol = "fixed-duty:0.4"'
    for name, extra, param, values, drive in (
        ("sweep_c_e", "set = { c_e = 500.0 }", "c_ref", "800.0, 1200.0", road),
        ("sweep_C_sc", "set = { C_sc = 3.0 }", "c_ref", "800.0", road),
        ("sweep_encoder", "", "encoder_lines", "100, 200", road),
        ("sweep_dyno_m_s", "set = { m_s = 50.0 }", "K_e", "0.3", dyno),
        ("sweep_c_ref_0", "", "c_ref", "0.0, 1000.0", 'road = "iso:C:20:1"'),
    ):
        p = tmp_path / f"{name}.toml"
        p.write_text(sweep.format(extra=extra, param=param, values=values, drive=drive), encoding="utf-8")
        out[name] = str(p)
    out["dir"] = str(tmp_path)
    out["missing"] = str(tmp_path / "none.csv")
    return out


# (case id, args, substring of the one stderr line); every case must exit 2 with exactly one line and no traceback
REFUSED = [
    # --- options the chain does not read
    ("road-beside-drive", [*DUTY, "--road", "sine:2:0.01"], "give one of them"),
    ("default-road-beside-drive", [*DUTY, "--road", "iso:C:16.667:1"], "give one of them"),
    ("sample-rate-switched", [*CHAIN, "--sample-rate", "2000"], "--sample-rate"),
    ("sample-rate-default-value", [*CHAIN, "--sample-rate", "1000"], "--sample-rate"),
    ("sample-rate-averaged", [*AVG, "--sample-rate", "500"], "--sample-rate"),
    ("sample-rate-drive", [*DUTY, "--sample-rate", "500"], "--sample-rate"),
    ("tire-network-chain", [*CHAIN, "--tire-damping", "network"], "constant c_t"),
    ("tire-network-band-drive", [*DUTY, "--tire-damping", "network:1:20"], "constant c_t"),
    ("tire-frequency-chain", [*CHAIN, "--tire-damping-frequency", "3"], "--tire-damping-frequency"),
    ("tire-garbage-chain", [*AVG, "--tire-damping", "bogus"], "--tire-damping"),
    ("substeps-averaged", [*AVG, "--substeps", "10"], "--substeps"),
    ("format-without-output", [*CHAIN, "--format", "csv"], "--output"),
    ("format-without-output-drive", [*DUTY, "--format", "parquet"], "--output"),
    ("format-bad", [*CHAIN, "--format", "xlsx"], "--format must be"),
    # --- the ideal EMD's symbols on the chain (its PMSM gives the damping)
    ("c_e-constant", [*CHAIN, "--set", "c_e=500"], "reference constant:C"),
    ("c_e-averaged", [*AVG, "--set", "c_e=500"], "c_e"),
    ("c_e-law", [*ROAD, "--control", "skyhook:1000", "--set", "c_e=500"], "c_e"),
    ("c_e-max-harvest", [*ROAD, "--control", "max-harvest", "--set", "c_e=500"], "c_e"),
    ("c_e-piecewise", [*ROAD, "--control", "piecewise:0:500,0.2:1000", "--set", "c_e=500"], "c_e"),
    ("k_e", [*CHAIN, "--set", "k_e=20"], "K_e"),
    ("k_f", [*CHAIN, "--set", "k_f=20"], "K_e"),
    ("R_int", [*CHAIN, "--set", "R_int=2"], "r_s"),
    ("linear-motor", [*CHAIN, "--set", "k_e=20", "--set", "k_f=20", "--set", "R_int=2"], "PMSM"),
    ("R_load", [*AVG, "--set", "R_load=5"], "reference constant:C"),
    ("c_t_alpha", [*CHAIN, "--set", "c_t_alpha=100"], "constant c_t"),
    ("c_t_beta", [*CHAIN, "--set", "c_t_beta=0.5"], "constant c_t"),
    ("c_t-law", [*CHAIN, "--set", "c_t=law"], "constant c_t"),
    # --- the car's symbols on the dynamometer (only the lead is read)
    ("dyno-c_e", [*DUTY, "--set", "c_e=500"], "dynamometer"),
    ("dyno-m_s", [*DUTY, "--set", "m_s=50"], "dynamometer"),
    ("dyno-k_s", [*DUTY, "--set", "k_s=1000"], "dynamometer"),
    ("dyno-F_c", [*DUTY, "--set", "F_c=3"], "dynamometer"),
    ("dyno-stroke_max", [*DUTY, "--set", "stroke_max=0.05"], "dynamometer"),
    ("dyno-J_M", [*DUTY, "--set", "J_M=1e-4"], "dynamometer"),
    # --- chain symbols a run does not read
    ("C_sc-battery", [*DUTY, "--set", "C_sc=3"], "store=supercap"),
    ("averaged-encoder", [*AVG, "--set", "encoder_lines=1000"], "--fidelity switched"),
    ("averaged-speed_window", [*AVG, "--set", "speed_window=5"], "--fidelity switched"),
    ("averaged-adc_bits", [*AVG, "--set", "adc_bits=12"], "--fidelity switched"),
    ("averaged-adc_range", [*AVG, "--set", "adc_range=10"], "--fidelity switched"),
    ("averaged-f_ctrl", [*AVG, "--set", "f_ctrl=5000"], "--fidelity switched"),
    ("speed_window-no-encoder", [*CHAIN, "--set", "encoder_lines=0", "--set", "speed_window=5"], "encoder_lines"),
    ("adc_range-no-adc", [*CHAIN, "--set", "adc_range=10"], "adc_bits"),
    ("fixed-duty-K_p", [*DUTY, "--set", "K_p=1"], "fixed duty"),
    ("fixed-duty-K_i", [*DUTY, "--set", "K_i=10"], "fixed duty"),
    ("fixed-duty-duty_min", [*DUTY, "--set", "duty_min=0.1"], "fixed duty"),
    ("fixed-duty-T_max", [*DUTY, "--set", "T_max=5"], "fixed duty"),
    ("fixed-duty-I_charge_max", [*DUTY, "--set", "I_charge_max=5"], "fixed duty"),
    ("fixed-duty-duty_max", [*DUTY, "--set", "duty_max=0.8"], "fixed duty"),
    # --- law bounds beside references that set the damping themselves, laws on the dynamometer
    ("constant-c-max", [*CHAIN, "--c-max", "500"], "drop --c-max"),
    ("constant-c-min", [*CHAIN, "--c-min", "100"], "drop --c-min"),
    ("piecewise-c-max", [*ROAD, "--control", "piecewise:0:500,0.2:1000", "--c-max", "800"], "drop --c-max"),
    ("fixed-duty-c-max", [*DUTY, "--c-max", "500"], "drop --c-max"),
    ("skyhook-on-dyno", [*DYNO, "--control", "skyhook:1000"], "dynamometer"),
    ("add-on-dyno", [*DYNO, "--control", "add:3000"], "dynamometer"),
    ("hybrid-on-dyno", [*DYNO, "--control", "hybrid:1000:1000"], "dynamometer"),
    ("converter-on-chain", [*CHAIN, "--converter", "bidirectional"], "drop --converter"),
    ("converter-passive-given-on-chain", [*CHAIN, "--converter", "passive"], "drop --converter"),
    ("tire-frozen-given-on-chain", [*CHAIN, "--tire-damping", "frozen"], "constant c_t"),
    ("c-max-default-given-constant", [*CHAIN, "--c-max", "10000"], "drop --c-max"),
    ("c-min-default-given-drive", [*RIG, "--drive", "constant-speed:64", "--c-min", "0"], "drop --c-min"),
    ("fidelity-on-semiactive", [*SEMI, "--control", "skyhook:1000", "--fidelity", "averaged"], "--fidelity"),
    ("substeps-on-semiactive", [*SEMI, "--control", "skyhook:1000", "--substeps", "4"], "--substeps"),
    # --- a zero reference on a road: no steady state exists (the converter is off), said at once
    ("constant-0-switched", [*ISO, "--control", "constant:0"], "keeps the converter off"),
    ("constant-0-averaged", [*ISO, "--control", "constant:0", "--fidelity", "averaged"], "reference > 0"),
    ("fixed-duty-0-road", [*ISO, "--control", "fixed-duty:0"], "keeps the converter off"),
    ("piecewise-ending-0", [*ISO, "--control", "piecewise:0:1000,0.2:0"], "piecewise reference ending at 0"),
    # --- control laws with bad gains and bounds
    ("skyhook-negative", [*ROAD, "--control", "skyhook:-100"], "skyhook"),
    ("skyhook-nan", [*ROAD, "--control", "skyhook:nan"], "skyhook gain"),
    ("skyhook-inf", [*ROAD, "--control", "skyhook:inf"], "skyhook gain"),
    ("hybrid-one-gain", [*ROAD, "--control", "hybrid:1000"], "2 gain"),
    ("constant-negative", [*ROAD, "--control", "constant:-5"], ">= 0"),
    ("constant-huge", [*ROAD, "--control", "constant:1e300"], "<= 1e+07"),
    ("constant-nan", [*ROAD, "--control", "constant:nan"], "finite"),
    ("fixed-duty-1", [*DYNO, "--control", "fixed-duty:1"], "[0, 1)"),
    ("fixed-duty-negative", [*DYNO, "--control", "fixed-duty:-0.1"], "[0, 1)"),
    ("piecewise-not-at-0", [*ROAD, "--control", "piecewise:1:1000"], "starting at 0"),
    ("piecewise-not-increasing", [*ROAD, "--control", "piecewise:0:1000,0:2000"], "increasing"),
    ("max-harvest-gain", [*ROAD, "--control", "max-harvest:5"], "takes no gains"),
    ("unknown-control", [*ROAD, "--control", "bogus:1"], "cannot read control"),
    ("empty-control", [*ROAD, "--control", ""], "cannot read control ''"),
    ("add-beyond-reference-range", [*ROAD, "--control", "add:5e7"], "reference range"),
    ("skyhook-c-max-beyond-reference-range", [*ROAD, "--control", "skyhook:1000", "--c-max", "5e7"], "reference range"),
    ("c-min-above-c-max", [*ROAD, "--control", "skyhook:1000", "--c-min", "6000", "--c-max", "5000"], "c_min"),
    ("c-min-negative-passive", [*ROAD, "--control", "skyhook:1000", "--c-min", "-100"], "passive hardware"),
    ("c-max-inf", [*ROAD, "--control", "skyhook:1000", "--c-max", "inf"], "c_max"),
    ("c-min-nan", [*ROAD, "--control", "skyhook:1000", "--c-min", "nan"], "c_min"),
    ("add-with-other-c-max", [*SEMI, "--control", "add:3000", "--c-max", "2000"], "add gain"),
    # --- fidelity, substeps, limits
    ("fidelity-bogus", [*CHAIN, "--fidelity", "exact"], "fidelity"),
    ("fidelity-empty", [*CHAIN, "--fidelity", ""], "got ''"),
    ("substeps-1", [*CHAIN, "--substeps", "1"], "substeps"),
    ("substeps-huge", [*CHAIN, "--substeps", "1000000000"], "substeps"),
    ("T_max-nan", [*CHAIN, "--set", "T_max=nan"], "T_max"),
    ("T_max-negative", [*CHAIN, "--set", "T_max=-1"], "T_max"),
    ("I_max-zero", [*CHAIN, "--set", "I_max=0"], "I_max"),
    ("V_dc_max-inf", [*CHAIN, "--set", "V_dc_max=inf"], "V_dc_max"),
    ("V_dc_max-text", [*CHAIN, "--set", "V_dc_max=high"], "must be a number"),
    # --- OCV tables: the right way named, bad files refused
    ("ocv_soc-list", [*DUTY, "--set", "ocv_soc=0,1"], "--set ocv_table=FILE.csv"),
    ("ocv_v-list", [*DUTY, "--set", "ocv_v=12,13"], "--set ocv_table=FILE.csv"),
    ("ocv-missing", [*DUTY, "--set", "ocv_table={missing}"], "does not exist"),
    ("ocv-dir", [*DUTY, "--set", "ocv_table={dir}"], "not a regular file"),
    ("ocv-empty", [*DUTY, "--set", "ocv_table={empty}"], "no data rows"),
    ("ocv-garbage", [*DUTY, "--set", "ocv_table={garbage}"], "cannot parse"),
    ("ocv-falling", [*DUTY, "--set", "ocv_table={falling}"], "falls"),
    ("ocv-supercap", [*DUTY, "--set", "ocv_table={good}", "--set", "store=supercap"], "battery model"),
    ("ocv-with-V_oc", [*DUTY, "--set", "ocv_table={good}", "--set", "V_oc=13"], "OCV table"),
    ("ocv-on-linear-car", [*RIG, "--set", "ocv_table={good}"], "electrical-chain"),
    # --- the ideal semi-active car: the law sets the damping
    ("semi-c_e", [*SEMI, "--control", "skyhook:1000", "--set", "c_e=500"], "c_e"),
    ("semi-R_load", [*SEMI, "--control", "skyhook:1000", "--set", "R_load=3"], "R_load"),
    ("semi-R_load-max-harvest", [*SEMI, "--control", "max-harvest", "--set", "R_load=3"], "R_load"),
    ("semi-k_e-skyhook", [*SEMI, "--control", "skyhook:1000", "--set", "k_e=20"], "max-harvest"),
    ("semi-tire-frequency", [*SEMI, "--control", "skyhook:1000", "--tire-damping-frequency", "3"], "constant"),
    ("semi-tire-network", [*SEMI, "--control", "skyhook:1000", "--tire-damping", "network"], "c_t"),
    ("semi-format", [*SEMI, "--control", "skyhook:1000", "--format", "csv"], "--output"),
    ("semi-bidirectional-c-min-0", [*SEMI, "--control", "skyhook:1000", "--converter", "bidirectional"], "--c-min < 0"),
    (
        "semi-bidirectional-constant",
        [*SEMI, "--control", "constant:1000", "--converter", "bidirectional", "--c-min", "-1000"],
        "drop --converter",
    ),
    (
        "semi-bidirectional-max-harvest",
        [*SEMI, "--control", "max-harvest", "--converter", "bidirectional", "--c-min", "-1000"],
        "drop --converter",
    ),
    ("semi-electrical-set", [*SEMI, "--control", "skyhook:1000", "--set", "K_e=0.3"], "electrical-chain"),
    # --- study laws
    ("laws-bidirectional-c-min-0", [*LAWS, "--converter", "bidirectional"], "--c-min < 0"),
    ("laws-converter-bogus", [*LAWS, "--converter", "active"], "passive or bidirectional"),
    (
        "laws-bidirectional-constants-only",
        [*LAWS, "--converter", "bidirectional", "--c-min", "-1000", "--laws", "constant:1000,max-harvest"],
        "drop the bidirectional converter",
    ),
    ("laws-c-min-negative-passive", [*LAWS, "--laws", "skyhook:1000", "--c-min", "-100"], "passive hardware"),
    ("laws-output-is-a-file", [*LAWS, "--output", "{good}"], "not a folder"),
    ("laws-empty-entry", [*LAWS, "--laws", "skyhook:1000,,add:2000"], "empty entry"),
    ("laws-repeat", [*LAWS, "--laws", "skyhook:1000,skyhook:1000"], "repeat"),
    ("laws-c-min-above", [*LAWS, "--laws", "skyhook:1000", "--c-min", "12000"], "c_min"),
    ("laws-duration-0", ["study", "laws", "--duration", "0"], "duration"),
    ("laws-duration-nan", ["study", "laws", "--duration", "nan"], "duration"),
    ("laws-duration-huge", ["study", "laws", "--duration", "1e9"], "duration"),
    ("laws-unknown", [*LAWS, "--laws", "bogus:1"], "bogus"),
    ("laws-constant-outside", [*LAWS, "--laws", "constant:12000"], "c_max"),
    ("laws-vehicle", [*LAWS, "--preset", "generic_sedan"], "vehicle"),
    ("laws-bad-road", [*LAWS, "--road", "warp:9"], "road"),
    ("laws-c-max-all-add", [*LAWS, "--laws", "add:2000,add:3000", "--c-max", "3000"], "takes G as its c_max"),
    # --- chain-only references on a preset without a chain
    ("piecewise-no-chain", [*SEMI, "--control", "piecewise:0:1000,0.2:500"], "has none ([electrical] table)"),
    ("fixed-duty-no-chain", [*SEMI, "--control", "fixed-duty:0.3"], "ideal semi-active car"),
    ("drive-no-chain", [*CAR, "--drive", "constant-speed:64"], "--drive runs the harvesting chain"),
    ("bad-form-no-chain", [*SEMI, "--control", "bogus:3"], "cannot read control"),
    ("drive-zero-speed", [*RIG, "--drive", "constant-speed:0", "--control", "fixed-duty:0.4"], "> 0"),
    ("drive-nan-speed", [*RIG, "--drive", "constant-speed:nan", "--control", "fixed-duty:0.4"], "finite"),
    ("duration-inf", [*RIG, "--drive", "constant-speed:64", "--control", "fixed-duty:0.4", "-t", "inf"], "finite"),
    (
        "duration-huge-switched",
        [*RIG, "--drive", "constant-speed:64", "--control", "fixed-duty:0.4", "-t", "1e9"],
        "PWM",
    ),
    ("duration-below-two-periods", [*RIG, "--road", "sine:3:0.008", "--control", "constant:1000", "-t", "1e-4"], "PWM"),
    # --- study rig-efficiency
    ("rig-c_e", [*RIGEFF, "--set", "c_e=500"], "reference damping"),
    ("rig-R_load", [*RIGEFF, "--set", "R_load=5"], "reference damping"),
    ("rig-k_e", [*RIGEFF, "--set", "k_e=5"], "K_e"),
    ("rig-C_sc", [*RIGEFF, "--set", "C_sc=4"], "store=supercap"),
    ("rig-averaged-adc", [*RIGEFF, "--fidelity", "averaged", "--set", "adc_bits=10"], "--fidelity switched"),
    ("rig-fidelity-bogus", [*RIGEFF, "--fidelity", "exact"], "fidelity"),
    ("rig-duration-nan", ["study", "rig-efficiency", "--duration", "nan"], "duration"),
    ("rig-duration-negative", ["study", "rig-efficiency", "--duration", "-1"], "duration"),
    ("rig-stroke-stops", [*RIGEFF, "--set", "stroke_max=0.05"], "nonlinear"),
    ("rig-no-chain", [*RIGEFF, "--preset", "li2019_car"], "electrical chain"),
    ("rig-ocv-list", [*RIGEFF, "--set", "ocv_soc=0,1"], "--set ocv_table=FILE.csv"),
    # --- harvester sweeps: a set or design name the averaged chain does not read
    ("sweep-set-c_e", ["sweep", "{sweep_c_e}", "--serial", "--no-report"], "set/design name c_e"),
    ("sweep-set-C_sc", ["sweep", "{sweep_C_sc}", "--serial", "--no-report"], "store=supercap"),
    ("sweep-design-encoder", ["sweep", "{sweep_encoder}", "--serial", "--no-report"], "switched fidelity"),
    ("sweep-dyno-set-m_s", ["sweep", "{sweep_dyno_m_s}", "--serial", "--no-report"], "dynamometer"),
    ("sweep-c_ref-from-0", ["sweep", "{sweep_c_ref_0}", "--serial", "--no-report"], "start c_ref above 0"),
    ("skyhook-0", [*ISO, "--control", "skyhook:0", "--fidelity", "averaged"], "its damping is 0 everywhere"),
    ("add-0", [*ISO, "--control", "add:0"], "its damping is 0 everywhere"),
    # --- study vehicle: the same preset twice names the fix
    ("vehicle-same-preset", ["study", "vehicle", "-p", "generic_sedan", "-b", "generic_sedan"], "--set NAME=VALUE"),
]


@pytest.mark.parametrize("case,args,expected", REFUSED, ids=[c[0] for c in REFUSED])
def test_refused_in_one_line(case, args, expected, tmp_path):
    files = _files(tmp_path)
    args = [a.format(**files) if "{" in a else a for a in args]
    if args[:2] in (["study", "rig-efficiency"], ["study", "vehicle"]) or args[0] == "sweep":
        args = [*args, "--output", str(tmp_path / "out")]
    line = run_error(*args)
    assert expected in line, line


# ------------------------------------------------------------------------------------ runs that answer


def _run(*args):
    """``regensus ARGS --json``: exit 0, the JSON and the stderr lines."""
    res = CliRunner().invoke(app, [*args, "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout), [ln for ln in res.stderr.splitlines() if ln]


def test_ocv_table_by_set_is_read(tmp_path):
    """Oracle: equivalence. A flat 12 V table is the preset's fixed 12 V battery: the same run within 1e-9 relative
    (only the OCV lookup differs; float rounding of the interpolation, ~1e-15). A rising table starts at
    OCV(SOC_0 = 0.5) = 12.2 V: the same run as the fixed battery at V_oc = 12.2 within 1e-4 relative (the charge of
    0.2 s, ~1 C, moves the SOC by 4e-5 of 7 A·h, the OCV by 1e-4 V, ~1e-5 of the power)."""
    f = _files(tmp_path)
    base = run_json(*DUTY)
    flat = run_json(*DUTY, "--set", f"ocv_table={f['flat']}")
    assert math.isclose(flat["power_out_w"], base["power_out_w"], rel_tol=1e-9)
    fixed = run_json(*DUTY, "--set", "V_oc=12.2")
    table = run_json(*DUTY, "--set", f"ocv_table={f['good']}")
    assert math.isclose(table["power_out_w"], fixed["power_out_w"], rel_tol=1e-4)
    assert abs(table["power_out_w"] - base["power_out_w"]) > 1e-3 * base["power_out_w"]  # the table was read


def test_ocv_table_with_bom_keeps_its_first_row(tmp_path):
    """A byte-order mark used to make the first data row look like a header, silently dropped (the table then
    started at SOC 0.5). Oracle: the same table without the mark, read exactly (the same numbers)."""
    from regensus.parameters.electrical import read_ocv_table

    f = _files(tmp_path)
    assert read_ocv_table(f["bom"]) == ((0.0, 0.5, 1.0), (11.5, 12.2, 12.8)) == read_ocv_table(f["good"])


def test_zero_reference_is_legal_on_the_dynamometer():
    """No torque is a legal reference where a steady state exists (the rotor at a set speed charges C_in to the
    EMF's peak once). Oracle: conservation — with the converter off nothing reaches the store, P_out = 0 (to
    1e-9 W, rounding of the record)."""
    data, _ = _run(*DYNO, "--control", "constant:0")
    assert abs(data["power_out_w"]) <= 1e-9


def test_zero_reference_rule_keeps_the_runs_that_settle():
    """The zero-reference refusal is for a converter that stays off only: duty_min > 0 or a V_dc_max keep it running."""
    from regensus.harvesting.chain import zero_reference_refusal
    from regensus.harvesting.references import ConstantDamping, FixedDuty, PiecewiseDamping
    from regensus.parameters.presets import electrical_parameters

    el = electrical_parameters("li2019_rig")
    assert zero_reference_refusal(el, ConstantDamping(0.0), 1.0) is not None
    assert zero_reference_refusal(el, ConstantDamping(1.0), 1.0) is None
    assert zero_reference_refusal(el, FixedDuty(0.1), 1.0) is None
    assert zero_reference_refusal(el, PiecewiseDamping((0.0, 2.0), (1000.0, 0.0)), 1.0) is None  # 0 after the run
    assert zero_reference_refusal(electrical_parameters("li2019_rig", {"duty_min": 0.05}), FixedDuty(0.0), 1.0) is None
    assert (
        zero_reference_refusal(electrical_parameters("li2019_rig", {"V_dc_max": 40}), ConstantDamping(0), 1.0) is None
    )


def _matched_damping_rig() -> float:
    """c_sc/2 of the rig's PMSM behind its bridge, from theory §10.10 written out: c_sc = 3 κ K_e² / (2 r_s + 2 R_d)
    (2π/lead)², κ = ½ + 3√3/(4π) (K_e 0.30 V·s/rad, r_s 1.2 Ω, R_d 0.02 Ω, lead 0.016 m: li2019_rig)."""
    kappa = 0.5 + 3 * math.sqrt(3) / (4 * math.pi)
    return 0.5 * 3 * kappa * 0.30**2 / (2 * 1.2 + 2 * 0.02) * (2 * math.pi / 0.016) ** 2


def test_max_harvest_clipped_by_c_max_says_so():
    """simulate runs max-harvest at its matched damping (7794 N·s/m) under --c-max 10000, at 5000 under --c-max
    5000: the second now warns, naming the clip and the matched value (oracle: the closed form, 1e-9 relative)."""
    c_match = _matched_damping_rig()
    free, lines = _run(*SEMI, "--control", "max-harvest", "--c-max", "10000")
    assert math.isclose(free["c_matched_ns_m"], c_match, rel_tol=1e-9)
    assert not any("max-harvest runs at" in ln for ln in lines)
    clipped, lines = _run(*SEMI, "--control", "max-harvest", "--c-max", "5000")
    assert any("max-harvest runs at c = 5000 N·s/m, its c_max" in ln for ln in lines), lines
    assert any("max-harvest runs at c = 5000" in w for w in clipped["warnings"])


def test_study_laws_names_the_max_harvest_clip(tmp_path):
    """study laws ran max-harvest at its c_max of 5000 without saying so: the JSON's warnings, the row's warnings
    and the report's warning table now name the clip; the row's gains are the damping run, 5000."""
    # c_max 5000, below the matched 7794 N·s/m, so the law is clipped (the default c_max is 10000)
    data, lines = _run(
        *LAWS, "--laws", "max-harvest,constant:1000", "--c-max", "5000", "--output", str(tmp_path / "laws")
    )
    report = (tmp_path / "laws" / "report.html").read_text(encoding="utf-8")
    assert "max-harvest runs at c = 5000" in report
    row = next(r for r in data["laws"] if r["law"] == "max-harvest")
    assert row["gains"] == "5000"
    assert "runs at c = 5000 N·s/m, its c_max" in row["warnings"]
    assert any("max-harvest: max-harvest runs at c = 5000" in w for w in data["warnings"])
    assert math.isclose(data["c_matched_ns_m"], _matched_damping_rig(), rel_tol=1e-9)
    other = next(r for r in data["laws"] if r["law"] == "constant")
    assert "max-harvest runs at" not in other["warnings"]


def test_chain_max_harvest_at_its_matched_damping_on_the_dynamometer():
    """max-harvest on the chain under the default bounds (0 … 1e4) is not clipped: no warning, and the reference
    is the closed-form c_sc/2 (1e-9 relative)."""
    # 1 s: the designed current loop (theory §3.3) settles the DC link later than 0.2 s on the dynamometer
    data, lines = _run(*RIG, "--drive", "constant-speed:64", "--duration", "1", "--control", "max-harvest")
    assert math.isclose(data["c_matched_ns_m"], _matched_damping_rig(), rel_tol=1e-9)
    assert not any("max-harvest runs at" in ln for ln in lines)


def test_vehicle_study_same_preset_with_set_is_labelled(tmp_path):
    """-p X -b X with --set compares the changed car with the preset: the car's row is labelled with the change."""
    data, _ = _run(
        "study", "vehicle", "-p", "generic_sedan", "-b", "generic_sedan", "--set", "c_s_f=1500",
        "--classes", "C", "--speeds", "72kmh", "--duration", "2", "--output", str(tmp_path / "v"),
    )  # fmt: skip
    designs = [row["design"] for row in data["summary"]]
    assert designs[0] == "generic_sedan with c_s_f=1500" and designs[1] == "generic_sedan"


def test_zero_reference_on_a_sine_road_keeps_the_length_advice():
    """A zero reference on a sine road is not refused up front: its EMF peak is fixed and the run settles (0 W at
    2, 8 and 20 s, li2019_rig 3 Hz 8 mm averaged); a run too short gets the usual advice (exit 3, one line)."""
    res = CliRunner().invoke(app, [*ROAD, "--control", "constant:0", "--fidelity", "averaged", "--json"])
    lines = [ln for ln in res.stderr.splitlines() if ln]
    assert res.exit_code == 3 and len(lines) == 1 and "Traceback" not in res.output, res.output
    assert "run at least" in lines[0] and "does not settle" not in lines[0], lines[0]


def test_window_with_nothing_reaching_the_store_on_a_random_road_says_so():
    """A reference that is 0 at every update (here a callable, which the up-front rule cannot see) on an ISO road:
    the window fails rule 1 (the DC link charges to ever higher peaks) and the error says that a longer run does
    not settle it, instead of asking for twice the run each time."""
    from regensus.errors import ResultCheckError
    from regensus.harvesting import simulate_harvester
    from regensus.harvesting.references import CallableDamping
    from regensus.mechanics.quarter_car import QuarterCar
    from regensus.parameters.presets import electrical_parameters
    from regensus.roads import parse_road

    car, el = QuarterCar.from_preset("li2019_rig"), electrical_parameters("li2019_rig")
    r = simulate_harvester(car, el, parse_road("iso:C:20:1"), CallableDamping(lambda t, s: 0.0), 0.5)
    with pytest.raises(ResultCheckError, match="a longer run does not settle") as err:
        r.power_in_w
    assert "run at least" not in str(err.value)


def test_max_harvest_clipped_up_by_c_min_says_so():
    """--c-min above the matched damping lifts max-harvest to c_min: the warning names the bound and the value."""
    data, lines = _run(*SEMI, "--control", "max-harvest", "--c-min", "9000")
    assert any("max-harvest runs at c = 9000 N·s/m, its c_min" in ln and "lower --c-min" in ln for ln in lines)
