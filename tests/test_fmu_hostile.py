"""Hostile pass over `regensus fmu export` and the exported FMU's FMI calls (replayable cases).

Each CLI case is the arguments (run in-process with typer's CliRunner) and the expected outcome: exit 2 with
exactly one stderr line holding a substring and no traceback, or exit 0 with a checked value. The FMI cases
drive the exported binary through fmpy's FMU2Slave: a bad call returns fmi2Error (fmpy raises), never a NaN or
a crash.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import zipfile

import pytest
from typer.testing import CliRunner

import regensus as rs
from cli_helpers import run_main
from regensus.cli import app

runner = CliRunner()
Q = ("fmu", "export", "--preset", "li2019_car")
V = ("fmu", "export", "--preset", "generic_sedan")

# (id, args after `regensus`, expected stderr substring); OUT is replaced by a fresh .fmu path
REFUSED = [
    ("no-preset", ("fmu", "export", "-o", "OUT"), "--preset"),
    ("no-output", (*Q,), "--output"),
    ("unknown-preset", ("fmu", "export", "--preset", "nosuch", "-o", "OUT"), "unknown preset"),
    ("empty-preset", ("fmu", "export", "--preset", "", "-o", "OUT"), "preset"),
    ("suffix-txt", (*Q, "-o", "TMP/a.txt"), "must end in .fmu"),
    ("no-suffix", (*Q, "-o", "TMP/a"), "must end in .fmu"),
    ("missing-folder", (*Q, "-o", "TMP/no/such/a.fmu"), "does not exist"),
    ("output-is-folder", (*Q, "-o", "TMP/dir.fmu"), "is a folder"),
    ("empty-output", (*Q, "-o", ""), ".fmu"),
    ("substeps-0", (*Q, "-o", "OUT", "--substeps", "0"), "substeps must be a whole number"),
    ("substeps-neg", (*Q, "-o", "OUT", "--substeps", "-3"), "substeps must be a whole number"),
    ("substeps-huge", (*Q, "-o", "OUT", "--substeps", "1000001"), "substeps must be a whole number"),
    ("substeps-word", (*Q, "-o", "OUT", "--substeps", "abc"), "--substeps"),
    ("substeps-float", (*Q, "-o", "OUT", "--substeps", "2.5"), "--substeps"),
    ("model-quarter-on-vehicle", (*V, "-o", "OUT", "--model", "quarter"), "is a vehicle"),
    ("model-full-on-quarter", (*Q, "-o", "OUT", "--model", "full"), "applies to vehicle presets"),
    ("model-half-on-quarter", ("fmu", "export", "-p", "wang_hybrid", "-o", "OUT", "--model", "half"), "vehicle"),
    ("model-bad", (*Q, "-o", "OUT", "--model", "tri"), "--model must be quarter, half or full"),
    ("model-bad-vehicle", (*V, "-o", "OUT", "--model", "QUARTER"), "--model must be"),
    ("set-negative-mass", (*Q, "-o", "OUT", "--set", "m_s=-1"), "m_s"),
    ("set-tiny-mass", (*Q, "-o", "OUT", "--set", "m_s=1e-4"), "m_s"),
    ("set-nan", (*Q, "-o", "OUT", "--set", "m_s=nan"), "m_s"),
    ("set-inf", (*Q, "-o", "OUT", "--set", "k_s=inf"), "k_s"),
    ("set-unknown", (*Q, "-o", "OUT", "--set", "nosuch=1"), "nosuch"),
    ("set-no-value", (*Q, "-o", "OUT", "--set", "k_s"), "NAME=VALUE"),
    ("set-word", (*Q, "-o", "OUT", "--set", "k_s=abc"), "must be a number"),
    ("set-bool", (*Q, "-o", "OUT", "--set", "k_s=true"), "must be a number"),
    ("set-huge-damping", (*Q, "-o", "OUT", "--set", "c_e=1e9"), "c_e"),
    ("set-friction", (*Q, "-o", "OUT", "--set", "F_c=10"), "nonlinear damper"),
    ("set-stops", (*Q, "-o", "OUT", "--set", "stroke_max=0.1"), "nonlinear damper"),
    ("set-rectifier", (*Q, "-o", "OUT", "--set", "transmission=rectifier"), "nonlinear damper"),
    ("set-electrical", (*Q, "-o", "OUT", "--set", "V_oc=12"), "electrical-chain"),
    ("set-lead-none", (*Q, "-o", "OUT", "--set", "lead=none"), "lead"),
    ("set-huge-inertia", (*Q, "-o", "OUT", "--set", "J_M=10"), "inertance"),
    ("set-vehicle-name-on-quarter", (*Q, "-o", "OUT", "--set", "k_s_f=1"), "k_s_f"),
    ("set-quarter-name-on-vehicle", (*V, "-o", "OUT", "--set", "k_s=1"), "k_s"),
    ("vehicle-ct-law", (*V, "-o", "OUT", "--set", "c_t_f=law"), "constant tire damping"),
    ("vehicle-friction", (*V, "-o", "OUT", "--set", "F_c_r=5"), "F_c_r"),
    ("vehicle-negative-arb", (*V, "-o", "OUT", "--set", "k_arb_f=-1"), "k_arb_f"),
    ("vehicle-motion-ratio-0", (*V, "-o", "OUT", "--set", "motion_ratio_f=0"), "motion_ratio_f"),
    ("vehicle-lead-none", ("fmu", "export", "-p", "generic_sedan_emd", "-o", "OUT", "--set", "lead_f=none"), "lead"),
    ("tdf-on-constant-ct", (*Q, "-o", "OUT", "--tire-damping-frequency", "3"), "leave it unset"),
    ("tdf-on-vehicle", (*V, "-o", "OUT", "--tire-damping-frequency", "3"), "leave it unset"),
    ("tdf-negative", ("fmu", "export", "-p", "wang_hybrid", "-o", "OUT", "--tire-damping-frequency", "-1"), "> 0"),
    ("tdf-zero", ("fmu", "export", "-p", "wang_hybrid", "-o", "OUT", "--tire-damping-frequency", "0"), "> 0"),
    ("tdf-nan", ("fmu", "export", "-p", "wang_hybrid", "-o", "OUT", "--tire-damping-frequency", "nan"), "> 0"),
    ("tdf-word", ("fmu", "export", "-p", "wang_hybrid", "-o", "OUT", "--tire-damping-frequency", "x"), "frequency"),
    ("step-zero", (*Q, "-o", "OUT", "--step-size", "0"), "step_size must be a number > 0"),
    ("step-negative", (*Q, "-o", "OUT", "--step-size", "-1e-3"), "step_size must be a number > 0"),
    ("step-nan", (*Q, "-o", "OUT", "--step-size", "nan"), "step_size must be a number > 0"),
    ("step-inf", (*Q, "-o", "OUT", "--step-size", "inf"), "step_size must be a number > 0"),
    ("json-still-one-line", (*Q, "-o", "OUT", "--substeps", "0", "--json"), "substeps"),
    ("unknown-option", (*Q, "-o", "OUT", "--duration", "3"), "--duration"),
    ("unknown-subcommand", ("fmu", "import"), "import"),
]


@pytest.fixture
def paths(tmp_path):
    (tmp_path / "dir.fmu").mkdir()

    def sub(args):
        return [str(tmp_path / "out.fmu") if a == "OUT" else a.replace("TMP", str(tmp_path)) for a in args]

    return sub


@pytest.mark.parametrize("args, needle", [c[1:] for c in REFUSED], ids=[c[0] for c in REFUSED])
def test_refused_in_one_line(paths, tmp_path, args, needle):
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


def _start(path, name):
    import fmpy

    md = fmpy.read_model_description(str(path))
    return next(v.start for v in md.modelVariables if v.name == name)


def test_ok_ct_law_frozen_at_the_wheel_hop(paths, tmp_path):
    """c_t = law on li2019_car: frozen at the undamped wheel hop (oracle: natural_frequencies, closed form)."""
    d = _ok(paths, *Q, "-o", "OUT", "--set", "c_t=law")
    p = rs.QuarterCar.from_preset("li2019_car").params
    f = float(rs.mechanics.quarter_car.natural_frequencies(p.m_s, p.m_u, p.k_s, p.k_t, p.inertance)[1])
    assert d["fixed_at_export"]["tire_damping_frequency_hz"] == pytest.approx(f, rel=1e-12)
    assert d["parameters"]["c_t"] == pytest.approx(p.c_t_alpha * f**p.c_t_beta, rel=1e-12)


def test_ok_ct_law_at_a_given_frequency(paths):
    d = _ok(paths, "fmu", "export", "-p", "wang_hybrid", "-o", "OUT", "--tire-damping-frequency", "5")
    assert d["parameters"]["c_t"] == pytest.approx(2283.0 * 5.0**-0.9667, rel=1e-12)


def test_ok_set_reaches_the_fmu_start_value(paths, tmp_path):
    d = _ok(paths, *Q, "-o", "OUT", "--set", "k_s=30000")
    assert d["parameters"]["k_s"] == 30000.0 and float(_start(tmp_path / "out.fmu", "k_s")) == 30000.0


def test_ok_substeps_is_the_start_value(paths, tmp_path):
    d = _ok(paths, *Q, "-o", "OUT", "--substeps", "5")
    assert d["substeps"] == 5 and int(_start(tmp_path / "out.fmu", "substeps")) == 5


def test_ok_step_size_longer_than_ten_seconds(paths, tmp_path):
    import fmpy

    _ok(paths, *Q, "-o", "OUT", "--step-size", "20")
    de = fmpy.read_model_description(str(tmp_path / "out.fmu")).defaultExperiment
    assert float(de.stepSize) == 20.0 and float(de.stopTime) == 200.0


def test_ok_r_int_alone_makes_the_harvested_share_zero(paths):
    d = _ok(paths, *Q, "-o", "OUT", "--set", "R_int=1")
    assert "R_load" in d["parameters"] and d["parameters"]["R_load"] == 0.0 and "R_load" in d["harvested_power"]


def test_ok_quarter_model_named(paths):
    assert _ok(paths, *Q, "-o", "OUT", "--model", "quarter")["model"] == "quarter"


def test_ok_existing_file_replaced(paths, tmp_path):
    (tmp_path / "out.fmu").write_text("garbage")
    _ok(paths, *Q, "-o", "OUT")
    assert zipfile.is_zipfile(tmp_path / "out.fmu")


def test_ok_upper_case_suffix_and_spaces(paths, tmp_path):
    d = _ok(paths, *Q, "-o", str(tmp_path / "my car.FMU"))
    assert zipfile.is_zipfile(d["fmu"])


def test_ok_vehicle_full_has_roll(paths):
    d = _ok(paths, *V, "-o", "OUT")
    assert d["model"] == "full" and "roll_acceleration" in d["outputs"] and len(d["inputs"]) == 8


def test_ok_half_has_no_roll_symbols(paths):
    d = _ok(paths, *V, "-o", "OUT", "--model", "half")
    assert "roll_acceleration" not in d["outputs"] and not {"I_x", "w_f", "k_arb_f"} & set(d["parameters"])


def test_ok_identifier_is_a_c_name(paths):
    assert _ok(paths, "fmu", "export", "-p", "generic_sedan_emd", "-o", "OUT")["model_identifier"].isidentifier()


def test_no_compiler_is_a_warning_line_and_in_the_json(paths, tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))  # no cc on it
    monkeypatch.delenv("CC", raising=False)
    res = runner.invoke(app, [*paths((*Q, "-o", "OUT")), "--json"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert d["binary"] is None and any("no C compiler" in w for w in d["warnings"])
    assert res.stderr.startswith("warning: no C compiler") and len(res.stderr.strip().splitlines()) == 1


def test_fmu_group_without_a_command_shows_help():
    code, out, _ = run_main(["fmu"])
    assert code == 0 and "export" in out


@pytest.mark.skipif(hasattr(os, "geteuid") and os.geteuid() == 0, reason="root writes into a read-only folder")
def test_unwritable_folder_one_line(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        res = runner.invoke(app, [*Q, "-o", str(ro / "a.fmu")])
    finally:
        ro.chmod(0o700)
    assert res.exit_code == 2 and len(res.stderr.strip().splitlines()) == 1


# ------------------------------------------------------------------ the FMU's own refusals (FMI calls)
CC = shutil.which("cc")


@pytest.fixture(scope="module")
def slave(tmp_path_factory):
    fmpy = pytest.importorskip("fmpy")
    if CC is None:
        pytest.skip("needs cc: apt-get install gcc")
    from fmpy.fmi2 import FMU2Slave

    d = tmp_path_factory.mktemp("hostile")
    exp = rs.export_fmu(rs.QuarterCar.from_preset("li2019_car"), d / "q.fmu")
    unzipped = fmpy.extract(str(exp.path), str(d / "x"))
    md = fmpy.read_model_description(str(exp.path))
    vr = {v.name: v.valueReference for v in md.modelVariables}

    def make(initialize=True, guid=None):
        s = FMU2Slave(guid=guid or md.guid, unzipDirectory=unzipped, modelIdentifier=exp.identifier)
        s.instantiate()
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
    ("param-nan", lambda s, vr: s.setReal([vr["m_s"]], [math.nan])),
    ("param-negative", lambda s, vr: s.setReal([vr["m_s"]], [-1.0])),
    ("param-above-max", lambda s, vr: s.setReal([vr["k_s"]], [1e11])),
    ("param-inf", lambda s, vr: s.setReal([vr["c_e"]], [math.inf])),
    ("lead-zero", lambda s, vr: s.setReal([vr["lead"]], [0.0])),
    ("ct-negative", lambda s, vr: s.setReal([vr["c_t"]], [-1.0])),
    ("input-nan", lambda s, vr: s.setReal([vr["x_g"]], [math.nan])),
    ("input-inf", lambda s, vr: s.setReal([vr["v_g"]], [-math.inf])),
    ("set-an-output", lambda s, vr: s.setReal([vr["tire_load"]], [1.0])),
    ("set-a-state", lambda s, vr: s.setReal([vr["x_s"]], [1.0])),
    ("get-unknown-vr", lambda s, vr: s.getReal([10_000])),
    ("substeps-0", lambda s, vr: s.setInteger([vr["substeps"]], [0])),
    ("substeps-negative", lambda s, vr: s.setInteger([vr["substeps"]], [-5])),
    ("substeps-huge", lambda s, vr: s.setInteger([vr["substeps"]], [10**7])),
    ("step-zero", lambda s, vr: s.doStep(0.0, 0.0)),
    ("step-negative", lambda s, vr: s.doStep(0.0, -1e-3)),
    ("step-nan", lambda s, vr: s.doStep(0.0, math.nan)),
    ("input-derivatives", lambda s, vr: s.setRealInputDerivatives([vr["x_g"]], [1], [1.0])),
]


@pytest.mark.parametrize("call", [c[1] for c in FMI_BAD], ids=[c[0] for c in FMI_BAD])
def test_fmi_bad_call_is_an_error_and_leaves_the_model_usable(slave, call):
    make, vr = slave
    s = make()
    before = s.getReal([vr["k_s"], vr["m_s"], vr["x_g"]])
    _raises_fmi(lambda: call(s, vr))
    assert s.getReal([vr["k_s"], vr["m_s"], vr["x_g"]]) == before  # the bad value was not taken
    s.doStep(0.0, 1e-3)  # and the model still steps
    assert all(math.isfinite(x) for x in s.getReal([vr["body_acceleration"], vr["energy_motor"]]))
    s.terminate()
    s.freeInstance()


def test_fmi_wrong_guid_is_refused(slave):
    """fmi2Instantiate returns NULL for another FMU's GUID (fmpy raises 'Failed to instantiate')."""
    make, _ = slave
    with pytest.raises(Exception, match="nstantiate"):
        make(initialize=False, guid="{00000000-0000-0000-0000-000000000000}")


def test_fmi_step_before_initialisation_is_refused(slave):
    make, _ = slave
    s = make(initialize=False)
    _raises_fmi(lambda: s.doStep(0.0, 1e-3))
    s.freeInstance()


def test_fmi_a_huge_step_stays_finite_and_settles(slave):
    """One 1000 s step on a constant road of 0.01 m: the damped car settles on it (oracle: the static
    equilibrium x_s = x_u = x_g, a closed form)."""
    make, vr = slave
    s = make()
    s.setReal([vr["x_g"], vr["v_g"]], [0.01, 0.0])
    s.doStep(0.0, 1000.0)
    x_s, x_u = s.getReal([vr["x_s"], vr["x_u"]])
    assert x_s == pytest.approx(0.01, abs=1e-12) and x_u == pytest.approx(0.01, abs=1e-12)
    s.terminate()
    s.freeInstance()


def test_fmi_stiff_parameters_at_their_bounds_step(slave):
    """m_u at 1 g on a 1e10 N/m tire (the parameters' bounds): the exact stepping still holds the car on a
    still road at rest (oracle: zero motion, exact)."""
    make, vr = slave
    s = make(initialize=False)
    s.setReal([vr["m_u"], vr["k_t"]], [1e-3, 1e10])
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    for k in range(10):
        s.doStep(k * 1e-3, 1e-3)
    assert s.getReal([vr["x_s"], vr["x_u"], vr["energy_motor"]]) == [0.0, 0.0, 0.0]
    s.terminate()
    s.freeInstance()


def test_without_fmpy_the_export_says_how_to_get_the_headers(paths, tmp_path, monkeypatch):
    """The FMI headers come from the installed fmpy: without it, one line naming the extra, and no file."""
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if name == "fmpy" else real(name, *a))
    code, out, err = run_main(paths((*Q, "-o", "OUT")))
    assert code == 2 and err.count("\n") == 1 and "pip install 'regensus[fmu]'" in err, err
    assert not (tmp_path / "out.fmu").exists()
