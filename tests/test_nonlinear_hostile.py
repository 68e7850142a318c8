"""Hostile inputs to the issue-13 features (nonlinear damper, semi-active laws, loop): one test per defect found,
each with its reproducer; every refusal is one line (exit 2 on the command line)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from cli_helpers import run_error, run_json
from regensus.analysis.loop import parameters_loop
from regensus.errors import ParameterError, PlausibilityWarning, SettingsError
from regensus.mechanics.control_laws import DampingLaw, parse_law
from regensus.mechanics.nonlinear import damper_force, law_damping
from regensus.mechanics.quarter_car import QuarterCar
from regensus.parameters.suspension import SuspensionParameters


@pytest.mark.parametrize(
    ("args", "fix"),
    [
        (["--set", "c_s_comp=5", "--set", "c_s_reb=1e8"], "lower the passive damping"),
        (["--set", "c_fric=1e8"], "lower c_fric"),
        (["--control", "skyhook:2500", "--c-max", "1e8"], "lower c_e (or --c-max)"),
        (["--set", "F_c=1e5", "--set", "friction_smoothing_m_s=1e-5"], "raise friction_smoothing_m_s"),
    ],
)
def test_too_stiff_refusal_names_its_cause(args, fix):
    # D1: the refusal named F_c/k_stop whatever made the model stiff; it now names the largest rate term
    msg = run_error("simulate", "--preset", "li2019_car", "-t", "1", *args)
    assert "steps per sample" in msg and fix in msg


@pytest.mark.parametrize(
    "args",
    [
        ["--control", "skyhook:2500", "--fidelity", "averaged"],
        ["--control", "skyhook:2500", "--substeps", "3"],
        ["--fidelity", "averaged"],
        ["--c-max", "100"],
        ["--c-min", "10"],
    ],
)
def test_chain_options_without_the_chain_are_refused(args):
    # D3: --fidelity/--substeps/--c-min/--c-max were silently ignored on the semi-active and the linear car
    msg = run_error("simulate", "--preset", "li2019_car", "-t", "1", *args)
    assert "drop --" in msg


@pytest.mark.parametrize("preset", ["li2019_car", "li2019_rig"])
def test_add_with_a_different_c_max_is_refused(preset):
    # D4: add:C_MAX replaced --c-max silently
    msg = run_error("simulate", "--preset", preset, "-t", "0.05", "--control", "add:5000", "--c-max", "100")
    assert "add:5000 sets the law's c_max itself" in msg


@pytest.mark.parametrize("setting", ["stroke_max=0.05", "c_s_comp=500"])
def test_the_chain_refuses_nonlinear_elements(setting):
    # D5: the harvesting chain's linear mechanics silently ignored the nonlinear damper elements; the mechanism's
    # friction (F_c, c_fric) is in the chain's quarter car now (tests/test_chain_friction.py), the others still not
    msg = run_error("simulate", "--preset", "li2019_rig", "-t", "0.05", "--control", "skyhook:2500", "--set", setting)
    assert msg.startswith("error: the harvesting chain (--control/--drive) has no ") and "drop --control" in msg
    assert "F_c" not in msg


def test_the_chain_refuses_other_elements_beside_friction():
    # friction with a stop: the stop is refused and named, the friction is not
    msg = run_error(
        "simulate",
        "--preset",
        "li2019_rig",
        "-t",
        "0.05",
        "--control",
        "skyhook:2500",
        "--set",
        "F_c=100",
        "--set",
        "stroke_max=0.05",
    )
    assert msg.startswith("error: the harvesting chain (--control/--drive) has no stroke_max = 0.05")
    assert "F_c" not in msg


def test_the_chain_with_a_law_refuses_set_c_e():
    # D6: the law sets the chain's damping; --set c_e was silently ignored there (the car refused it)
    msg = run_error(
        "simulate", "--preset", "li2019_rig", "-t", "0.05", "--control", "skyhook:2500", "--set", "c_e=1000"
    )
    assert "--set c_e is not read by the harvesting chain" in msg and "constant:C" in msg


@pytest.mark.parametrize(
    ("kwargs", "text"),
    [
        ({"law": "skyhook", "gains": 2500.0}, "gains must be a tuple"),
        ({"law": "skyhook", "gains": None}, "gains must be a tuple"),
        ({"law": ["skyhook"], "gains": (1.0,)}, "unknown damping law"),
    ],
)
def test_damping_law_wrong_types_are_refused(kwargs, text):
    # D8: a float/None gains or a list name raised TypeError
    with pytest.raises(SettingsError, match=text):
        DampingLaw(**kwargs)


@pytest.mark.parametrize("fn", ["numpy", "compiled"])
def test_a_law_refuses_nan_motion(fn):
    # D10: a NaN velocity gave c_min silently
    law = parse_law("skyhook:2500")
    with pytest.raises(SettingsError, match="must be finite"):
        law.damping(np.nan, 0.0) if fn == "numpy" else law_damping(law, np.nan, 0.0)


def test_law_damping_refuses_strings_and_shape_mismatch():
    # D11: raw numpy ValueErrors
    law = parse_law("skyhook:2500")
    with pytest.raises(SettingsError, match="array of numbers"):
        law_damping(law, "a", 0.0)
    with pytest.raises(SettingsError, match="broadcastable"):
        law_damping(law, np.zeros(3), np.zeros(4))
    p = QuarterCar.from_preset("li2019_car", F_c=50.0).params
    with pytest.raises(SettingsError, match="broadcastable"):
        damper_force(p, np.zeros(3), np.zeros(4))


def test_damper_force_and_loop_refuse_a_non_parameter_set():
    # D12, D13: a preset name instead of the parameters raised AttributeError
    with pytest.raises(ParameterError, match="SuspensionParameters"):
        damper_force("li2019_car", 0.0, 0.0)
    with pytest.raises(ParameterError, match="SuspensionParameters"):
        parameters_loop("li2019_car", 1.0, 0.01)


@pytest.mark.parametrize(
    ("setting", "needs"),
    [({"k_stop": 1e5}, "stroke_max"), ({"c_stop": 100.0}, "stroke_max"), ({"friction_smoothing_m_s": 0.1}, "F_c")],
)
def test_a_shaping_parameter_without_its_element_warns(setting, needs):
    # D14: k_stop / friction_smoothing_m_s given with their element off were silently ignored
    with pytest.warns(PlausibilityWarning, match=f"has no effect without {needs}"):
        SuspensionParameters(m_s=300.0, m_u=40.0, k_s=2e4, k_t=2e5, **setting)
    with_element = {"stroke_max": 0.05} if needs == "stroke_max" else {"F_c": 10.0}
    with warnings.catch_warnings():
        warnings.simplefilter("error", PlausibilityWarning)  # with the element on: no warning
        SuspensionParameters(m_s=300.0, m_u=40.0, k_s=2e4, k_t=2e5, **setting, **with_element)


def test_a_shaping_parameter_without_its_element_warns_on_the_command_line():
    # D14 at the CLI: the warning is in the JSON result's warnings
    out = run_json("loop", "--frequency", "3", "--amplitude", "0.004", "--set", "k_stop=1e5")
    assert any("k_stop = 100000 has no effect without stroke_max" in w for w in out["warnings"])


def test_add_law_with_a_different_c_max_is_refused_at_the_api():
    # D15: DampingLaw("add", (g,), c_max=x) used g silently
    with pytest.raises(SettingsError, match="add:5000 sets the law's c_max itself"):
        DampingLaw("add", (5000.0,), c_max=100.0)
    assert DampingLaw("add", (5000.0,)).c_max == 5000.0  # the default c_max: the gain
    assert DampingLaw("add", (5000.0,), c_max=5000.0).c_max == 5000.0


@pytest.mark.parametrize(("c", "lo", "hi"), [(20000.0, 0.0, 1e4), (50.0, 100.0, 1e4)])
def test_constant_law_outside_its_bounds_is_refused_at_the_api(c, lo, hi):
    # D16: a constant law above c_max (or below c_min) was clipped silently
    with pytest.raises(SettingsError, match="lies outside --c-min .* would be clipped"):
        DampingLaw("constant", (c,), lo, hi)


def test_vehicle_sweep_refuses_a_nonlinear_design_variable_before_writing(tmp_path):
    # a hostile pass: F_c on a vehicle preset suggested F_c_f/F_c_r, which were refused after the manifest was written
    spec = tmp_path / "v.toml"
    spec.write_text(
        'preset = "generic_sedan"\nanalysis = "time_domain"\n[design]\nmethod = "grid"\n[design.parameters]\n'
        'F_c = { values = [0.0, 20.0] }\n[time_domain]\nroad = "iso:C:20:1"\nduration_s = 2.0\n',
        encoding="utf-8",
    )
    msg = run_error("sweep", str(spec), "--output", str(tmp_path / "out"), "--serial")
    assert "nonlinear damper element" in msg and "quarter-car preset" in msg
    assert not (tmp_path / "out").exists()


def test_empty_damper_map_path_is_named():
    msg = run_error("loop", "-f", "3", "-a", "0.004", "--set", "damper_map=")
    assert msg == "error: damper_map is empty: give the path of a CSV file (columns velocity_m_s, force_n)"
