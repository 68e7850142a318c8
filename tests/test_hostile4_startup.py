"""Hostile pass on the lazily loaded CLI (issue 24, answers in under 0.5 s).

The commands are now built on first look-up (regensus.cli.app.LazyCommands) and the one-shot commands run the
harmonic kernel interpreted while numba is not loaded (regensus.jit). Each case runs in-process through the
console entry point (tests/cli_helpers.run_main, whose usage errors are one line, as a user sees them):
every command and subcommand's ``--help`` works (the app is walked, not listed by hand), every command refuses
an unknown option with one line and exit 2, bad values to the four one-shot commands are one-line refusals,
and their good answers are checked against closed forms or an independent solve.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import typer

from cli_helpers import run_main
from regensus.cli import app


def _walk() -> list[list[str]]:
    root = typer.main.get_command(app)
    out: list[list[str]] = [[]]
    for n in root.list_commands(typer.Context(root)):
        sub = root.get_command(typer.Context(root), n)
        out.append([n])
        if hasattr(sub, "list_commands"):
            out += [[n, m] for m in sub.list_commands(typer.Context(sub))]
    return out


COMMAND_PATHS = _walk()
LEAVES = [c for c in COMMAND_PATHS if c and not (len(c) == 1 and c[0] in ("study", "fmu"))]


def test_the_walk_finds_every_command():
    # the lazy table and the eager groups together: 15 commands, 2 groups, 3 studies and 1 fmu subcommand
    assert len(COMMAND_PATHS) == 1 + 15 + 2 + 3 + 1
    assert ["modes"] in COMMAND_PATHS and ["study", "laws"] in COMMAND_PATHS and ["fmu", "export"] in COMMAND_PATHS


@pytest.mark.parametrize("command", COMMAND_PATHS, ids=lambda c: " ".join(c) or "regensus")
def test_help_works_for_every_command(command):
    code, out, err = run_main([*command, "--help"])
    assert code == 0, err
    assert out.startswith("Usage: ") and "--help" in out and err == ""
    assert "Traceback" not in out


@pytest.mark.parametrize("command", LEAVES, ids=" ".join)
def test_every_command_refuses_an_unknown_option_in_one_line(command):
    code, out, err = run_main([*command, "--bogus-option"])
    lines = [ln for ln in err.splitlines() if ln]
    assert code == 2 and len(lines) == 1, err
    assert "No such option: --bogus-option" in lines[0] and f"regensus {' '.join(command)} --help" in lines[0]
    assert "Traceback" not in out + err


REFUSALS = [
    # (args, substring of the one stderr line)
    (["mdoes"], "Did you mean 'modes'"),
    (["study", "lwas"], "Did you mean 'laws'"),
    (["fmu", "bogus"], "No such command 'bogus'"),
    (["modes", "--preset", "nosuch"], "unknown preset 'nosuch'"),
    (["modes", "--set", "m_s=-1"], "m_s = -1.0 is invalid"),
    (["modes", "--set", "m_s=nan"], "finite number"),
    (["modes", "--set", "m_s=inf"], "finite number"),
    (["modes", "--set", "k_t=0"], "k_t = 0.0 is invalid"),
    (["modes", "--set", "b=1e30"], "b = 1e+30 is invalid"),
    (["modes", "--set", "m_s"], "--set expects NAME=VALUE"),
    (["modes", "--set", "nosuch=1"], "unknown parameter 'nosuch'"),
    (["modes", "--model", "half"], "--model applies to vehicle presets"),
    (["modes", "--preset", "generic_sedan", "--model", "quarter"], "--model must be full or half"),
    (["harmonic", "-f", "1"], "Missing option '--amplitude'"),
    (["harmonic", "-a", "0.01"], "Missing option '--frequency'"),
    (["harmonic", "-f", "nan", "-a", "0.01"], "--frequency must be finite"),
    (["harmonic", "-f", "inf", "-a", "0.01"], "--frequency must be finite"),
    (["harmonic", "-f", "-1", "-a", "0.01"], "must be > 0 Hz"),
    (["harmonic", "-f", "0", "-a", "0.01"], "must be > 0 Hz"),
    (["harmonic", "-f", "1", "-a", "-0.01"], "must be >= 0 m"),
    (["harmonic", "-f", "1e9", "-a", "0.01"], "--frequency must be <= 1000 Hz"),
    (["harmonic", "-f", "1", "-a", "1e9"], "--amplitude must be <= 10 m"),
    (["harmonic", "-f", "abc", "-a", "0.01"], "Invalid value for '--frequency'"),
    (["harmonic", "-f", "1", "-a", "0.01", "--set", "F_c=50"], "set a nonlinear damper"),
    (["harmonic", "-f", "1", "-a", "0.01", "--model", "full"], "No such option: --model"),
    (["harmonic", "-f", "1", "-a", "0.01", "--preset", "generic_sedan"], "takes a quarter car"),
    (["harmonic", "-f", "1", "-a", "0.01", "--set", "c_e=-5"], "c_e = -5.0 is invalid"),
    (["random", "--road-class", "C"], "Missing option '--speed'"),
    (["random", "--speed", "16.67"], "Missing option '--road-class'"),
    (["random", "--road-class", "Z", "--speed", "16.67"], "unknown ISO 8608 road class 'Z'"),
    (["random", "--road-class", "CC", "--speed", "16.67"], "unknown ISO 8608 road class 'CC'"),
    (["random", "--road-class", "", "--speed", "16.67"], "road class"),
    (["random", "--road-class", "C", "--speed", "0"], "--speed must be > 0 m/s"),
    (["random", "--road-class", "C", "--speed", "-5"], "--speed must be > 0 m/s"),
    (["random", "--road-class", "C", "--speed", "nan"], "--speed must be finite"),
    (["random", "--road-class", "C", "--speed", "inf"], "--speed must be finite"),
    (["random", "--road-class", "C", "--speed", "1e6"], "--speed must be <= 150 m/s"),
    (["random", "--road-class", "C", "--speed", "fast"], "--speed 'fast' is not a number"),
    (["random", "--road-class", "C", "--speed", "16.67", "--set", "F_c=50"], "set a nonlinear damper"),
    (["random", "--road-class", "C", "--speed", "16.67", "--tracks", "identical"], "--tracks applies to vehicle"),
    (["random", "--road-class", "C", "--speed", "16.67", "--seat", "1,1"], "--seat applies to vehicle"),
    (["random", "--road-class", "C", "--speed", "16.67", "--model", "half"], "--model applies to vehicle"),
    (["loop", "-f", "3"], "Missing option '--amplitude'"),
    (["loop", "-f", "0", "-a", "0.004"], "--frequency must be > 0 Hz"),
    (["loop", "-f", "-3", "-a", "0.004"], "--frequency must be > 0 Hz"),
    (["loop", "-f", "3", "-a", "0"], "--amplitude must be > 0 m"),
    (["loop", "-f", "3", "-a", "-0.004"], "--amplitude must be > 0 m"),
    (["loop", "-f", "nan", "-a", "0.004"], "--frequency must be finite"),
    (["loop", "-f", "3", "-a", "inf"], "--amplitude must be finite"),
    (["loop", "-f", "1e9", "-a", "0.004"], "--frequency must be <= 1000 Hz"),
    (["loop", "-f", "3", "-a", "0.004", "--set", "c_s=-1"], "c_s = -1.0 is invalid"),
    (["loop", "-f", "3", "-a", "0.004", "--model", "full"], "No such option: --model"),
    (["loop", "-f", "3", "-a", "0.004", "--preset", "generic_sedan"], "takes a quarter car"),
]


@pytest.mark.parametrize(("args", "message"), REFUSALS, ids=lambda a: " ".join(a) if isinstance(a, list) else "")
def test_bad_input_is_one_line_exit_2(args, message):
    code, out, err = run_main([*args, "--json"] if args[0] not in ("mdoes", "study", "fmu") else args)
    lines = [ln for ln in err.splitlines() if ln]
    assert code == 2 and len(lines) == 1, (code, err)
    assert lines[0].startswith("error: ") and message in lines[0], lines[0]
    assert "Traceback" not in out + err and out == ""


def _json(args: list[str]) -> tuple[dict, list[str]]:
    code, out, err = run_main([*args, "--json"])
    assert code == 0, err
    assert "Traceback" not in err
    return json.loads(out), [ln for ln in err.splitlines() if ln]


LI = {"m_s": 317.5, "m_u": 32.5}


def _preset_values(name: str = "li2019_car") -> dict[str, float]:
    code, out, err = run_main(["presets", name, "--json"])
    assert code == 0, err
    return {k: v["value"] for k, v in json.loads(out)["parameters"].items()}


def _solve(p: dict[str, float], f_hz: float, z3: float, **over: float) -> tuple[complex, complex]:
    """Independent oracle: numpy's complex solve of (K − ω² M + jω C) Z = [0, (k_t + jω c_t) z3] (theory §4)."""
    p = {**p, **over}
    w = 2 * math.pi * f_hz
    b, c = p["b"], p["c_s"] + p["c_e"]
    M = np.array([[p["m_s"] + b, -b], [-b, p["m_u"] + b]])
    K = np.array([[p["k_s"], -p["k_s"]], [-p["k_s"], p["k_s"] + p["k_t"]]])
    C = np.array([[c, -c], [-c, c + p["c_t"]]])
    z = np.linalg.solve(K - w * w * M + 1j * w * C, np.array([0.0, (p["k_t"] + 1j * w * p["c_t"]) * z3]))
    return complex(z[0]), complex(z[1])


@pytest.mark.parametrize(("f_hz", "a_m"), [(1.0, 0.01), (3.0, 0.004), (11.6, 0.002), (0.2, 0.05), (40.0, 1e-4)])
def test_harmonic_answers_match_a_linear_solve(f_hz, a_m):
    # li2019_car has c_s = c_t = 0: all dissipation is c_e's, so η = 1 exactly (closed form); p_out and the stroke
    # against numpy's solve at 1e-10 relative (Cramer's rule against LU on a well-conditioned 2x2 system)
    p = _preset_values()
    out, warnings = _json(["harmonic", "-f", str(f_hz), "-a", str(a_m)])
    z1, z2 = _solve(p, f_hz, a_m)
    w = 2 * math.pi * f_hz
    assert out["efficiency"] == pytest.approx(1.0, abs=1e-15)
    assert out["stroke_amplitude_m"] == pytest.approx(abs(z1 - z2), rel=1e-10)
    assert out["power_motor_w"] == pytest.approx(0.5 * p["c_e"] * w * w * abs(z1 - z2) ** 2, rel=1e-10)
    assert out["power_damper_w"] == 0.0 and out["power_tire_w"] == 0.0


def test_harmonic_with_tire_and_passive_damping_splits_the_power():
    p = _preset_values()
    out, _ = _json(["harmonic", "-f", "2", "-a", "0.01", "--set", "c_s=400", "--set", "c_t=150"])
    z1, z2 = _solve(p, 2.0, 0.01, c_s=400.0, c_t=150.0)
    w = 2 * math.pi * 2.0
    p_cs, p_ce = 0.5 * 400 * w * w * abs(z1 - z2) ** 2, 0.5 * p["c_e"] * w * w * abs(z1 - z2) ** 2
    p_ct = 0.5 * 150 * w * w * abs(z2 - 0.01) ** 2
    # tolerance 1e-10 relative (two solvers of one 2x2 system)
    assert out["power_damper_w"] == pytest.approx(p_cs, rel=1e-10)
    assert out["power_tire_w"] == pytest.approx(p_ct, rel=1e-10)
    assert out["efficiency"] == pytest.approx(p_ce / (p_cs + p_ce + p_ct), rel=1e-10)


@pytest.mark.parametrize("a_m", ["0", "1e-300"])
def test_harmonic_at_zero_or_underflowing_amplitude_gives_the_limit_efficiency(a_m):
    # η does not depend on A (theory §4): at A = 0 (or powers underflowing) it is the unit-amplitude ratio, 1 here
    out, _ = _json(["harmonic", "-f", "1", "-a", a_m])
    assert out["efficiency"] == 1.0 and out["power_motor_w"] == 0.0


def test_harmonic_undamped_off_resonance_dissipates_nothing():
    out, _ = _json(["harmonic", "-f", "1", "-a", "0.01", "--set", "c_e=0", "--set", "c_s=0"])
    assert out["efficiency"] == 0.0 and out["power_motor_w"] == 0.0 and out["power_damper_w"] == 0.0


def test_harmonic_large_amplitude_warns_the_tire_leaves_the_road():
    out, lines = _json(["harmonic", "-f", "1", "-a", "0.2"])
    assert any("tire leaves the road" in ln for ln in lines) and lines[0].startswith("warning: ")
    assert any("tire leaves the road" in w for w in out["warnings"])


def test_random_road_class_letter_case_is_the_same_road():
    a, _ = _json(["random", "--road-class", "c", "--speed", "16.67"])
    b, _ = _json(["random", "--road-class", "C", "--speed", "16.67"])
    assert a == b


@pytest.mark.parametrize(("lo", "hi"), [("A", "B"), ("B", "C"), ("C", "D")])
def test_random_powers_scale_with_the_iso_class_level(lo, hi):
    # a linear model: every mean power and mean-square is proportional to the PSD level G_d(n0), which is 4x per
    # ISO class (ISO 8608); so powers ratio 4 and RMS ratio 2, to rounding (1e-12 relative)
    a, _ = _json(["random", "--road-class", lo, "--speed", "16.67"])
    b, _ = _json(["random", "--road-class", hi, "--speed", "16.67"])
    assert b["power_motor_w"] / a["power_motor_w"] == pytest.approx(4.0, rel=1e-12)
    assert b["body_acceleration_rms"] / a["body_acceleration_rms"] == pytest.approx(2.0, rel=1e-12)
    assert b["tire_load_rms"] / a["tire_load_rms"] == pytest.approx(2.0, rel=1e-12)


def test_random_at_a_walking_pace_and_at_a_rough_class_answer_or_warn():
    slow, lines = _json(["random", "--road-class", "A", "--speed", "0.01"])
    assert slow["power_motor_w"] > 0 and math.isfinite(slow["body_acceleration_rms"]) and lines == []
    rough, lines = _json(["random", "--road-class", "H", "--speed", "40"])
    assert any("tire leaves the road" in ln for ln in lines)


def test_random_tire_damping_takes_power():
    base, _ = _json(["random", "--road-class", "C", "--speed", "16.67"])
    damped, _ = _json(["random", "--road-class", "C", "--speed", "16.67", "--set", "c_t=100"])
    assert base["power_tire_w"] == 0.0 and damped["power_tire_w"] > 0.0
    assert damped["power_absorbed_w"] == pytest.approx(damped["power_damper_w"] + damped["power_motor_w"], rel=1e-15)


@pytest.mark.parametrize("preset", ["li2019_car", "li2019_car_passive", "wang_hybrid", "li2019_rig"])
def test_modes_against_an_eigen_solve(preset):
    # oracle: the eigenvalues of M^-1 K (numpy's general eigen solver), tolerance 1e-10 relative
    p = _preset_values(preset)
    b = p.get("b", 0.0)
    M = np.array([[p["m_s"] + b, -b], [-b, p["m_u"] + b]])
    K = np.array([[p["k_s"], -p["k_s"]], [-p["k_s"], p["k_s"] + p["k_t"]]])
    ref = np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(M, K)).real)) / (2 * math.pi)
    out, _ = _json(["modes", "--preset", preset])
    np.testing.assert_allclose(out["natural_frequencies_hz"], ref, rtol=1e-10)
    assert all(0 <= z <= 1 for z in out["damping_ratios"]) and out["mode_names"] == ["body", "wheel_hop"]


@pytest.mark.parametrize(("f_hz", "a_m"), [(3.0, 0.004), (0.5, 0.05), (20.0, 0.001)])
def test_loop_work_is_the_linear_closed_form(f_hz, a_m):
    # a linear damper c = c_s + c_e: W = π ω c X², c_eq = c (theory §3.5); tolerance 1e-9 relative (the
    # command integrates the sampled loop)
    p = _preset_values()
    c = p["c_s"] + p["c_e"]
    out, _ = _json(["loop", "-f", str(f_hz), "-a", str(a_m)])
    assert out["equivalent_damping"] == pytest.approx(c, rel=1e-9)
    assert out["loop_work_j"] == pytest.approx(math.pi * 2 * math.pi * f_hz * c * a_m**2, rel=1e-9)


def test_loop_beyond_the_travel_warns():
    out, lines = _json(["loop", "-f", "3", "-a", "10"])
    assert len(lines) == 1 and "beyond a typical travel" in lines[0] and out["warnings"]
