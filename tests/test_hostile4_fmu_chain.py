"""Hostile pass over the chain FMU: `regensus fmu export` on a preset with an electrical chain (--chain, --set of
the chain's and the car's names, the options the chain does not read) and the exported chain FMU's FMI calls.

Each CLI case is the arguments (run in-process through the console entry point, tests/cli_helpers.run_main) and the
expected outcome: exit 2 with exactly one stderr line holding a substring and no traceback (and no file written),
or exit 0 with a checked value. The FMI cases drive the exported binary through fmpy's FMU2Slave: a bad call
returns fmi2Error (fmpy raises) and leaves the model as it was, never a NaN or a crash.
"""

from __future__ import annotations

import json
import math
import shutil

import pytest
from typer.testing import CliRunner

import regensus as rs
from cli_helpers import run_main
from regensus.cli import app

runner = CliRunner()
R = ("fmu", "export", "--preset", "li2019_rig")

# (id, args after `regensus`, expected stderr substring); OUT is replaced by a fresh .fmu path, TMP by the folder
REFUSED = [
    # --chain's values, and presets that have no chain
    ("chain-word", (*R, "-o", "OUT", "--chain", "switched"), "--chain must be averaged or none"),
    ("chain-upper", (*R, "-o", "OUT", "--chain", "AVERAGED"), "--chain must be averaged or none"),
    ("chain-empty", (*R, "-o", "OUT", "--chain", ""), "--chain must be averaged or none"),
    ("chain-number", (*R, "-o", "OUT", "--chain", "1"), "--chain must be averaged or none"),
    ("chain-list", (*R, "-o", "OUT", "--chain", "averaged,none"), "--chain must be averaged or none"),
    ("chain-on-li2019_car", ("fmu", "export", "-p", "li2019_car", "-o", "OUT", "--chain", "averaged"), "has none"),
    ("chain-none-on-li2019_car", ("fmu", "export", "-p", "li2019_car", "-o", "OUT", "--chain", "none"), "has none"),
    ("chain-on-wang", ("fmu", "export", "-p", "wang_hybrid", "-o", "OUT", "--chain", "averaged"), "has none"),
    ("chain-on-passive", ("fmu", "export", "-p", "li2019_car_passive", "-o", "OUT", "--chain", "averaged"), "has none"),
    ("chain-on-vehicle", ("fmu", "export", "-p", "generic_sedan", "-o", "OUT", "--chain", "averaged"), "vehicle"),
    ("chain-none-on-vehicle", ("fmu", "export", "-p", "generic_sedan_emd", "-o", "OUT", "--chain", "none"), "vehicle"),
    ("chain-bad-on-vehicle", ("fmu", "export", "-p", "generic_sedan", "-o", "OUT", "--chain", "x"), "averaged or none"),
    (
        "chain-on-vehicle-chain",
        ("fmu", "export", "-p", "generic_sedan_chain", "-o", "OUT", "--chain", "averaged"),
        "not in the FMU export yet",
    ),
    # the options the chain does not read
    ("chain-model-full", (*R, "-o", "OUT", "--model", "full"), "applies to vehicle presets"),
    ("chain-model-half", (*R, "-o", "OUT", "--model", "half"), "applies to vehicle presets"),
    ("chain-model-bad", (*R, "-o", "OUT", "--model", "chain"), "--model must be quarter, half or full"),
    ("chain-tdf", (*R, "-o", "OUT", "--tire-damping-frequency", "3"), "constant c_t"),
    ("chain-tdf-nan", (*R, "-o", "OUT", "--tire-damping-frequency", "nan"), "constant c_t"),
    ("chain-set-c_e", (*R, "-o", "OUT", "--set", "c_e=1500"), "input c_ref"),
    ("chain-set-k_e", (*R, "-o", "OUT", "--set", "k_e=10"), "not read by the chain FMU"),
    ("chain-set-k_f", (*R, "-o", "OUT", "--set", "k_f=10"), "not read by the chain FMU"),
    ("chain-set-R_int", (*R, "-o", "OUT", "--set", "R_int=1"), "not read by the chain FMU"),
    ("chain-set-R_load", (*R, "-o", "OUT", "--set", "R_load=1"), "not read by the chain FMU"),
    ("chain-set-ct-alpha", (*R, "-o", "OUT", "--set", "c_t_alpha=100"), "not read by the chain FMU"),
    ("chain-set-encoder", (*R, "-o", "OUT", "--set", "encoder_lines=1000"), "switched-fidelity"),
    ("chain-set-speed-window", (*R, "-o", "OUT", "--set", "speed_window=4"), "switched-fidelity"),
    ("chain-set-adc-bits", (*R, "-o", "OUT", "--set", "adc_bits=12"), "switched-fidelity"),
    ("chain-set-adc-range", (*R, "-o", "OUT", "--set", "adc_range=10"), "switched-fidelity"),
    ("chain-set-f-ctrl", (*R, "-o", "OUT", "--set", "f_ctrl=5000"), "switched-fidelity"),
    ("chain-set-C_sc-battery", (*R, "-o", "OUT", "--set", "C_sc=5"), "store is a battery"),
    ("chain-none-set-electrical", (*R, "-o", "OUT", "--chain", "none", "--set", "K_e=0.5"), "--chain none"),
    ("chain-none-set-store", (*R, "-o", "OUT", "--chain", "none", "--set", "store=supercap"), "--chain none"),
    # the chain's values out of range
    ("chain-K_e-negative", (*R, "-o", "OUT", "--set", "K_e=-1"), "K_e"),
    ("chain-K_e-nan", (*R, "-o", "OUT", "--set", "K_e=nan"), "K_e"),
    ("chain-L_s-zero", (*R, "-o", "OUT", "--set", "L_s=0"), "L_s"),
    ("chain-C_in-inf", (*R, "-o", "OUT", "--set", "C_in=inf"), "C_in"),
    ("chain-R_bat-zero", (*R, "-o", "OUT", "--set", "R_bat=0"), "R_bat"),
    ("chain-p-fraction", (*R, "-o", "OUT", "--set", "p=2.5"), "p"),
    ("chain-p-zero", (*R, "-o", "OUT", "--set", "p=0"), "p"),
    ("chain-duty-order", (*R, "-o", "OUT", "--set", "duty_min=0.95"), "duty_min"),
    ("chain-soc-max-below", (*R, "-o", "OUT", "--set", "soc_max=0.4"), "soc_max"),
    ("chain-T_max-negative", (*R, "-o", "OUT", "--set", "T_max=-1"), "T_max"),
    ("chain-T_max-zero", (*R, "-o", "OUT", "--set", "T_max=0"), "T_max"),
    ("chain-store-word", (*R, "-o", "OUT", "--set", "store=lead"), "store"),
    ("chain-f-pwm-low", (*R, "-o", "OUT", "--set", "f_pwm=5"), "f_pwm"),
    ("chain-eta-above-1", (*R, "-o", "OUT", "--set", "eta_screw=1.5"), "eta_screw"),
    ("chain-K_p-bool", (*R, "-o", "OUT", "--set", "K_p=true"), "must be a number"),
    ("chain-ocv-list", (*R, "-o", "OUT", "--set", "ocv_soc=0,1"), "ocv_table"),
    ("chain-ocv-missing-file", (*R, "-o", "OUT", "--set", "ocv_table=TMP/none.csv"), "none.csv"),
    ("chain-ocv-garbage-file", (*R, "-o", "OUT", "--set", "ocv_table=TMP/garbage.csv"), "garbage.csv"),
    ("chain-fast-circuit", (*R, "-o", "OUT", "--set", "L_f=1e-9", "--set", "C_in=1e-12"), "too fast"),
    # the car's values the chain cannot take
    ("chain-m_s-negative", (*R, "-o", "OUT", "--set", "m_s=-1"), "m_s"),
    ("chain-k_s-nan", (*R, "-o", "OUT", "--set", "k_s=nan"), "k_s"),
    ("chain-F_c-negative", (*R, "-o", "OUT", "--set", "F_c=-5"), "F_c"),
    ("chain-stops", (*R, "-o", "OUT", "--set", "stroke_max=0.1"), "stroke_max"),
    ("chain-rectifier", (*R, "-o", "OUT", "--set", "transmission=rectifier"), "transmission"),
    ("chain-ct-law", (*R, "-o", "OUT", "--set", "c_t=law"), "constant c_t"),
    ("chain-lead-none", (*R, "-o", "OUT", "--set", "lead=none"), "lead"),
    ("chain-unknown-name", (*R, "-o", "OUT", "--set", "nosuch=1"), "nosuch"),
    ("chain-vehicle-name", (*R, "-o", "OUT", "--set", "k_s_f=1"), "k_s_f"),
    # the export's own options on the chain
    ("chain-substeps-0", (*R, "-o", "OUT", "--substeps", "0"), "substeps must be a whole number"),
    ("chain-substeps-neg", (*R, "-o", "OUT", "--substeps", "-2"), "substeps must be a whole number"),
    ("chain-substeps-huge", (*R, "-o", "OUT", "--substeps", "1000001"), "substeps must be a whole number"),
    ("chain-substeps-float", (*R, "-o", "OUT", "--substeps", "1.5"), "--substeps"),
    ("chain-step-zero", (*R, "-o", "OUT", "--step-size", "0"), "step_size must be a number > 0"),
    ("chain-step-nan", (*R, "-o", "OUT", "--step-size", "nan"), "step_size must be a number > 0"),
    ("chain-step-negative", (*R, "-o", "OUT", "--step-size", "-1"), "step_size must be a number > 0"),
    ("chain-suffix", (*R, "-o", "TMP/a.zip"), "must end in .fmu"),
    ("chain-missing-folder", (*R, "-o", "TMP/no/a.fmu"), "does not exist"),
    ("chain-output-folder", (*R, "-o", "TMP/dir.fmu"), "is a folder"),
    ("chain-json-one-line", (*R, "-o", "OUT", "--chain", "x", "--json"), "--chain"),
    ("chain-unknown-option", (*R, "-o", "OUT", "--control", "constant:1000"), "--control"),
    ("chain-fidelity-option", (*R, "-o", "OUT", "--fidelity", "averaged"), "--fidelity"),
]


@pytest.fixture
def paths(tmp_path):
    (tmp_path / "dir.fmu").mkdir()
    (tmp_path / "garbage.csv").write_bytes(b"\xef\xbb\xbfnot,a\ntable,\x00\n")

    def sub(args):
        return [str(tmp_path / "out.fmu") if a == "OUT" else a.replace("TMP", str(tmp_path)) for a in args]

    return sub


@pytest.mark.parametrize("args, needle", [c[1:] for c in REFUSED], ids=[c[0] for c in REFUSED])
def test_chain_refused_in_one_line(paths, tmp_path, args, needle):
    code, out, err = run_main(paths(args))
    assert code == 2, out + err
    lines = [ln for ln in err.strip().splitlines() if ln]
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in err, err
    assert needle.lower() in lines[0].lower(), lines[0]
    assert not (tmp_path / "out.fmu").exists()  # a refused export writes nothing
    assert not list(tmp_path.glob("*.part"))


def _ok(paths, *args):
    res = runner.invoke(app, [*paths(args), "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def _md(path):
    import fmpy

    return fmpy.read_model_description(str(path))


def _start(path, name):
    return next(v.start for v in _md(path).modelVariables if v.name == name)


# (id, extra args, check of the JSON and the FMU file)
OK = [
    ("default-is-the-chain", (), lambda d, p: d["model"] == "chain" and d["inputs"] == ["x_g", "v_g", "c_ref"]),
    ("explicit-averaged", ("--chain", "averaged"), lambda d, p: d["model"] == "chain"),
    (
        "none-is-the-linear-model",
        ("--chain", "none"),
        lambda d, p: d["model"] == "quarter" and "c_e" in d["parameters"],
    ),
    ("model-quarter", ("--model", "quarter"), lambda d, p: d["model"] == "chain"),
    ("set-K_e", ("--set", "K_e=0.5"), lambda d, p: d["parameters"]["K_e"] == 0.5 and float(_start(p, "K_e")) == 0.5),
    (
        "supercap",
        ("--set", "store=supercap", "--set", "C_sc=3"),
        lambda d, p: d["parameters"]["C_sc"] == 3.0 and "state_of_charge" not in d["outputs"],
    ),
    ("battery-soc-output", (), lambda d, p: "state_of_charge" in d["outputs"] and "C_sc" not in d["parameters"]),
    ("limit-T_max", ("--set", "T_max=0.5"), lambda d, p: d["parameters"]["T_max"] == 0.5),
    ("limits-off-are-0", (), lambda d, p: all(d["parameters"][n] == 0.0 for n in ("I_max", "V_dc_max", "soc_max"))),
    ("substeps", ("--substeps", "5"), lambda d, p: d["substeps"] == 5 and int(_start(p, "substeps")) == 5),
    ("step-size", ("--step-size", "1e-4"), lambda d, p: float(_md(p).defaultExperiment.stepSize) == 1e-4),
    ("K_p-zero", ("--set", "K_p=0"), lambda d, p: d["parameters"]["K_p"] == 0.0),
    ("friction", ("--set", "F_c=3", "--set", "c_fric=20"), lambda d, p: d["parameters"]["F_c"] == 3.0),
    ("c_s", ("--set", "c_s=150"), lambda d, p: d["parameters"]["c_s"] == 150.0),
    ("b-given", ("--set", "b=5"), lambda d, p: d["parameters"]["b"] == 5.0 and "J_M" not in d["parameters"]),
    ("p-whole", ("--set", "p=2"), lambda d, p: d["parameters"]["p"] == 2.0),
    (
        "units",
        (),
        lambda d, p: d["parameter_units"]["L_s"] == "H" and d["parameter_units"]["Q_bat"] == "A·h",
    ),
    # step_max: regensus's averaged step for the parameters (a slower circuit: the longer step)
    ("step-max-rig", (), lambda d, p: d["parameters"]["step_max"] == pytest.approx(3.3e-5, rel=1e-12)),
    ("step-max-slow-circuit", ("--set", "C_in=470e-6"), lambda d, p: d["parameters"]["step_max"] > 3.3e-5),
    ("ocv-table", ("--set", "ocv_table=TMP/ocv.csv"), lambda d, p: "V_oc" not in d["parameters"]),
]


@pytest.mark.parametrize("extra, check", [c[1:] for c in OK], ids=[c[0] for c in OK])
def test_chain_export_ok(paths, tmp_path, extra, check):
    (tmp_path / "ocv.csv").write_text("soc,ocv_v\n0,11.5\n0.5,12\n1,12.8\n")
    d = _ok(paths, *R, "-o", "OUT", *extra)
    assert check(d, tmp_path / "out.fmu"), d


def test_chain_human_table_names_units(paths):
    res = runner.invoke(app, paths((*R, "-o", "OUT")))
    assert res.exit_code == 0 and "averaged harvesting chain" in res.stdout and " H" in res.stdout


# ------------------------------------------------------------------ the chain FMU's own refusals (FMI calls)
CC = shutil.which("cc")


@pytest.fixture(scope="module")
def slave(tmp_path_factory):
    fmpy = pytest.importorskip("fmpy")
    if CC is None:
        pytest.skip("needs cc: apt-get install gcc")
    from fmpy.fmi2 import FMU2Slave

    from regensus.parameters.presets import electrical_parameters

    d = tmp_path_factory.mktemp("hostile_chain")
    qc = rs.QuarterCar.from_preset("li2019_rig")
    exp = rs.export_fmu(qc, d / "c.fmu", electrical=electrical_parameters("li2019_rig"))
    unzipped = fmpy.extract(str(exp.path), str(d / "x"))
    md = fmpy.read_model_description(str(exp.path))
    vr = {v.name: v.valueReference for v in md.modelVariables}

    def make(initialize=True, before=None):
        s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=exp.identifier)
        s.instantiate()
        if before:
            before(s, vr)
        if initialize:
            s.setupExperiment(startTime=0.0)
            s.enterInitializationMode()
            s.exitInitializationMode()
        return s

    return make, vr


def _raises_fmi(fn):
    from fmpy.fmi1 import FMICallException

    with pytest.raises(FMICallException) as e:
        fn()
    return e


FMI_BAD = [
    ("c_ref-negative", lambda s, vr: s.setReal([vr["c_ref"]], [-1.0])),
    ("c_ref-nan", lambda s, vr: s.setReal([vr["c_ref"]], [math.nan])),
    ("c_ref-huge", lambda s, vr: s.setReal([vr["c_ref"]], [1e12])),
    ("x_g-inf", lambda s, vr: s.setReal([vr["x_g"]], [math.inf])),
    ("v_g-nan", lambda s, vr: s.setReal([vr["v_g"]], [math.nan])),
    ("K_e-negative", lambda s, vr: s.setReal([vr["K_e"]], [-0.3])),
    ("L_s-zero", lambda s, vr: s.setReal([vr["L_s"]], [0.0])),
    ("C_in-nan", lambda s, vr: s.setReal([vr["C_in"]], [math.nan])),
    ("p-fraction", lambda s, vr: s.setReal([vr["p"]], [2.5])),
    ("p-zero", lambda s, vr: s.setReal([vr["p"]], [0.0])),
    ("R_bat-zero", lambda s, vr: s.setReal([vr["R_bat"]], [0.0])),
    ("T_max-negative", lambda s, vr: s.setReal([vr["T_max"]], [-1.0])),
    ("duty_max-one", lambda s, vr: s.setReal([vr["duty_max"]], [1.0])),
    ("K_e-zero", lambda s, vr: s.setReal([vr["K_e"]], [0.0])),
    ("r_s-zero", lambda s, vr: s.setReal([vr["r_s"]], [0.0])),
    ("f_pwm-at-its-open-bound", lambda s, vr: s.setReal([vr["f_pwm"]], [10.0])),
    ("step_max-above-2ms", lambda s, vr: s.setReal([vr["step_max"]], [1e-2])),
    ("step_max-negative", lambda s, vr: s.setReal([vr["step_max"]], [-1e-5])),
    ("lead-zero", lambda s, vr: s.setReal([vr["lead"]], [0.0])),
    ("m_s-inf", lambda s, vr: s.setReal([vr["m_s"]], [math.inf])),
    ("set-an-output", lambda s, vr: s.setReal([vr["power_harvested"]], [1.0])),
    ("set-a-state", lambda s, vr: s.setReal([vr["v_dc"]], [10.0])),
    ("get-unknown-vr", lambda s, vr: s.getReal([100_000])),
    ("substeps-0", lambda s, vr: s.setInteger([vr["substeps"]], [0])),
    ("substeps-huge", lambda s, vr: s.setInteger([vr["substeps"]], [10**7])),
    ("step-zero", lambda s, vr: s.doStep(0.0, 0.0)),
    ("step-negative", lambda s, vr: s.doStep(0.0, -1e-3)),
    ("step-nan", lambda s, vr: s.doStep(0.0, math.nan)),
    ("step-inf", lambda s, vr: s.doStep(0.0, math.inf)),
    ("step-needs-too-many-substeps", lambda s, vr: s.doStep(0.0, 100.0)),
    ("input-derivatives", lambda s, vr: s.setRealInputDerivatives([vr["x_g"]], [1], [1.0])),
]


@pytest.mark.parametrize("call", [c[1] for c in FMI_BAD], ids=[c[0] for c in FMI_BAD])
def test_chain_fmi_bad_call_is_an_error_and_leaves_the_model_usable(slave, call):
    make, vr = slave
    s = make()
    keep = [vr[n] for n in ("K_e", "L_s", "c_ref", "x_g", "p", "step_max")]
    before = s.getReal(keep)
    _raises_fmi(lambda: call(s, vr))
    assert s.getReal(keep) == before  # the bad value was not taken
    s.doStep(0.0, 1e-3)  # and the model still steps
    assert all(math.isfinite(x) for x in s.getReal([vr["body_acceleration"], vr["energy_harvested"], vr["v_dc"]]))
    s.terminate()
    s.freeInstance()


def _set(**values):
    def before(s, vr):
        s.setReal([vr[k] for k in values], list(values.values()))

    return before


# parameters each valid alone that give no valid model together, or a step too long for the circuit
FMI_BAD_JOINT = [
    ("duty-order", _set(duty_min=0.5, duty_max=0.4), "init"),
    ("soc-max-below-start", _set(soc_max=0.3), "init"),
    ("step-max-too-long", _set(step_max=2e-3), "step"),
    ("fast-circuit", _set(L_f=1e-9, C_in=1e-12), "step"),
    ("stiff-wheel-long-step", _set(m_u=1e-3, k_t=1e9), "step"),
]


@pytest.mark.parametrize("before, when", [c[1:] for c in FMI_BAD_JOINT], ids=[c[0] for c in FMI_BAD_JOINT])
def test_chain_fmi_joint_parameters_refused(slave, before, when):
    make, vr = slave
    s = make(initialize=False, before=before)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    if when == "init":
        _raises_fmi(s.exitInitializationMode)
    else:
        s.exitInitializationMode()
        _raises_fmi(lambda: s.doStep(0.0, 1e-3))
    s.freeInstance()


def test_chain_fmi_step_before_initialisation_is_refused(slave):
    make, _ = slave
    s = make(initialize=False)
    _raises_fmi(lambda: s.doStep(0.0, 1e-3))
    s.freeInstance()


def test_chain_fmi_still_road_stays_at_rest(slave):
    """A still road at 0.01 m for 0.2 s: nothing moves, nothing is generated, the battery stays at V_oc (oracle:
    the rest state, exact; the controller only integrates a zero error)."""
    make, vr = slave
    s = make(before=_set(x_g=0.01, v_g=0.0))
    for k in range(200):
        s.doStep(k * 1e-3, 1e-3)
    x_s, x_u, v_dc, v_out, e = s.getReal([vr["x_s"], vr["x_u"], vr["v_dc"], vr["v_out"], vr["energy_road_work"]])
    assert (x_s, x_u, v_dc, e) == (0.01, 0.01, 0.0, 0.0) and v_out == 12.0
    s.terminate()
    s.freeInstance()


def test_chain_fmi_zero_reference_harvests_nothing_into_the_store(slave):
    """c_ref = 0 on a rough road for 0.3 s: the converter stays off (duty_min = 0), nothing reaches the store
    (oracle: the controller's zero reference), the DC link still charges from the bridge."""
    import numpy as np

    make, vr = slave
    s = make(before=_set(c_ref=0.0))
    rng = np.random.default_rng(1)
    g = 0.0
    for k in range(300):
        v = float(rng.normal(0.0, 0.3))
        s.setReal([vr["x_g"], vr["v_g"]], [g, v])
        s.doStep(k * 1e-3, 1e-3)
        g += v * 1e-3
    q, duty, vdc = s.getReal([vr["q_store"], vr["duty"], vr["v_dc"]])
    assert q == 0.0 and duty == 0.0 and vdc > 0.0
    s.terminate()
    s.freeInstance()


def test_chain_fmi_reset_returns_to_the_start_values(slave):
    make, vr = slave
    s = make(before=_set(K_e=0.4))
    s.setReal([vr["v_g"]], [0.2])
    s.doStep(0.0, 1e-3)
    s.reset()
    assert s.getReal([vr["K_e"], vr["c_ref"], vr["energy_road_work"]]) == [0.3, 1000.0, 0.0]
    s.freeInstance()


# ------------------------------------------------------------------ the API's refusals (export_fmu(electrical=...))
def _api_cases():
    from regensus.mechanics.vehicle import Vehicle
    from regensus.parameters.presets import electrical_parameters

    el = electrical_parameters("li2019_rig")
    rig = rs.QuarterCar.from_preset("li2019_rig")
    return [
        ("electrical-dict", lambda p: rs.export_fmu(rig, p, electrical={"K_e": 0.3}), "ElectricalParameters"),
        (
            "vehicle-with-chain",
            lambda p: rs.export_fmu(Vehicle.from_preset("generic_sedan"), p, electrical=el),
            "quarter car",
        ),
        ("tdf-with-chain", lambda p: rs.export_fmu(rig, p, electrical=el, tire_damping_frequency=3.0), "constant c_t"),
        ("ct-law-car", lambda p: rs.export_fmu(rig.with_overrides(c_t="law"), p, electrical=el), "constant c_t"),
        ("stops-car", lambda p: rs.export_fmu(rig.with_overrides(stroke_max=0.1), p, electrical=el), "stroke_max"),
        ("bad-path", lambda p: rs.export_fmu(rig, p.with_suffix(".zip"), electrical=el), "must end in .fmu"),
        ("substeps-bool", lambda p: rs.export_fmu(rig, p, electrical=el, substeps=True), "substeps"),
    ]


API = [
    "electrical-dict",
    "vehicle-with-chain",
    "tdf-with-chain",
    "ct-law-car",
    "stops-car",
    "bad-path",
    "substeps-bool",
]


@pytest.mark.parametrize("case", API)
def test_chain_api_refusals_are_settings_errors(tmp_path, case):
    name, call, needle = next(c for c in _api_cases() if c[0] == case)
    with pytest.raises((rs.errors.SettingsError, rs.errors.ParameterError), match=needle):
        call(tmp_path / "a.fmu")
    assert not (tmp_path / "a.fmu").exists()


def test_chain_api_li2019_car_with_a_chain_exports(tmp_path):
    """A car without a preset chain takes one through the API (li2019_car's mechanics, li2019_rig's chain)."""
    from regensus.parameters.presets import electrical_parameters

    e = rs.export_fmu(
        rs.QuarterCar.from_preset("li2019_car"), tmp_path / "a.fmu", electrical=electrical_parameters("li2019_rig")
    )
    assert e.kind == "chain" and e.model.parameters[0].name == "m_s" and e.model.parameters[0].value == 317.5


def test_vehicle_chain_preset_exports_its_mechanics_and_says_so(tmp_path):
    # generic_sedan_chain: the chain at every corner is not in a vehicle FMU; the export says so (a warning, never
    # silently), and --chain none exports the same mechanics without it
    import json

    from cli_helpers import runner
    from regensus.cli import app

    res = runner.invoke(app, ["fmu", "export", "-p", "generic_sedan_chain", "-o", str(tmp_path / "a.fmu"), "--json"])
    assert res.exit_code == 0, res.output
    assert "harvesting chain at every corner is not in the FMU export yet" in res.stderr
    out = json.loads(res.stdout)
    assert any("not in the FMU export yet" in w for w in out["warnings"])
    res = runner.invoke(
        app, ["fmu", "export", "-p", "generic_sedan_chain", "-o", str(tmp_path / "b.fmu"), "--chain", "none", "--json"]
    )
    assert res.exit_code == 0 and "not in the FMU export yet" not in res.stderr, res.output
