"""Hostile pass of the one simulation entry point (issue 21): every ``regensus simulate`` option on quarter-car,
chain and vehicle presets, run in-process, and the API's keywords.

Each case is the arguments and the expected outcome: exit 2 with a message substring on exactly one stderr line
and no traceback; exit 3 (the result's own check) on one line; or exit 0 with a value checked against an oracle
(the run's own energy ledger, conservation of power along the chain, the sum of the corners, the same road
without its byte-order mark).
"""

from __future__ import annotations

import json

import pytest

import regensus as rs
from cli_helpers import runner
from regensus.cli import app
from regensus.errors import ParameterError, SettingsError

QC = ["--duration", "1"]
RIG = ["--preset", "li2019_rig", "--duration", "1"]
RIG_SINE = [*RIG, "--road", "sine:3:0.008", "--fidelity", "averaged"]
CAR = ["--preset", "generic_sedan_emd", "--duration", "1"]

#: (arguments, substring of the one stderr line) for exit 2
REFUSED = [
    # the quarter car (li2019_car): run settings
    (["--sample-rate", "0", *QC], "sample rate must be > 0 Hz"),
    (["--sample-rate", "nan", *QC], "sample rate must be finite"),
    (["--sample-rate", "-5", *QC], "sample rate must be > 0 Hz"),
    (["--sample-rate", "inf", *QC], "sample rate must be finite"),
    (["--sample-rate", "1e9", *QC], "samples is more than"),
    (["--duration", "0"], "duration must be > 0 s"),
    (["--duration", "-1"], "duration must be > 0 s"),
    (["--duration", "nan"], "duration must be finite"),
    (["--duration", "inf"], "duration must be finite"),
    (["--duration", "1e12"], "samples is more than"),
    # the tire damping
    (["--tire-damping-frequency", "3", *QC], "--tire-damping-frequency freezes a c_t(f) law, and this preset's c_t"),
    (["--tire-damping", "network", *QC], "--tire-damping network realises a c_t(f) law"),
    (["--tire-damping", "bogus", *QC], "--tire-damping must be frozen or network"),
    (["--tire-damping", "network:1", "--preset", "wang_hybrid", *QC], "--tire-damping must be frozen or network"),
    (["--tire-damping", "network:a:b", "--preset", "wang_hybrid", *QC], "needs two numbers in Hz"),
    (
        ["--tire-damping", "network:0.5:30", "--tire-damping-frequency", "3", "--preset", "wang_hybrid", *QC],
        "--tire-damping-frequency freezes the law: drop it with --tire-damping network",
    ),
    (["--tire-damping", "network:-1:30", "--preset", "wang_hybrid", "--road", "sine:2:0.01", *QC], "f_lo must be > 0"),
    (["--tire-damping-frequency", "0", "--preset", "wang_hybrid", *QC], "--tire-damping-frequency must be > 0 Hz"),
    (["--tire-damping-frequency", "nan", "--preset", "wang_hybrid", *QC], "must be finite"),
    (["--set", "F_c=20", "--tire-damping", "network", *QC], "--tire-damping network realises a c_t(f) law"),
    # the chain's and the law's options without them
    (["--fidelity", "averaged", *QC], "--fidelity sets the harvesting chain, which this run does not use"),
    (["--substeps", "4", *QC], "--substeps sets the harvesting chain, which this run does not use"),
    (["--c-min", "10", *QC], "--c-min bounds a --control law, and none is given"),
    (["--c-max", "5000", *QC], "--c-max bounds a --control law, and none is given"),
    (["--c-max", "10000", *QC], "--c-max bounds a --control law, and none is given"),  # typed at its default
    (["--converter", "bidirectional", *QC], "--converter sets the ideal semi-active car's converter"),
    (["--converter", "bogus", *QC], "--converter sets the ideal semi-active car's converter"),
    (["--tracks", "identical", *QC], "--tracks applies to vehicle presets"),
    (["--model", "half", *QC], "--model applies to vehicle presets"),
    (["--format", "csv", *QC], "--format sets the file format of --output's time series"),
    (["--format", "xlsx", *QC], "--format must be parquet or csv"),
    # the ideal semi-active car (a law on li2019_car)
    (["--control", "skyhook:abc", *QC], "skyhook gain 'abc' must be a number"),
    (["--control", "skyhook:-5", *QC], "must be in [0, 1e+08]"),
    (["--control", "skyhook:nan", *QC], "must be in [0, 1e+08]"),
    (["--control", "hybrid:1000", *QC], "the hybrid law takes 2 gain(s)"),
    (["--control", "bogus:1", *QC], "cannot read control 'bogus:1'"),
    (["--control", "", *QC], "cannot read control ''"),
    (["--control", "skyhook:2500", "--fidelity", "averaged", *QC], "which the ideal semi-active car"),
    (["--control", "skyhook:2500", "--substeps", "4", *QC], "which the ideal semi-active car"),
    (["--control", "skyhook:2500", "--set", "c_e=100", *QC], "--control sets the EM damping c_e by its law"),
    (["--control", "skyhook:2500", "--set", "R_load=5", *QC], "--set R_load sets the linear motor's c_e"),
    (["--control", "skyhook:2500", "--converter", "bidirectional", *QC], "--c-min >= 0 never lets it"),
    (
        ["--control", "constant:1500", "--converter", "bidirectional", "--c-min", "-100", *QC],
        "constant holds c = 1500 N·s/m",
    ),
    (["--control", "add:3000", "--c-max", "5000", *QC], "add:3000 sets the law's c_max itself"),
    (["--control", "max-harvest:3", *QC], "max-harvest takes no gains"),
    (["--control", "skyhook:2500", "--tire-damping", "network", *QC], "--tire-damping network realises"),
    (["--control", "skyhook:2500", "--c-min", "500", "--c-max", "100", *QC], "must not exceed c_max"),
    (["--control", "constant:1e9", *QC], "must be in [0, 1e+08]"),
    (["--control", "skyhook:2500", "--sample-rate", "nan", *QC], "sample rate must be finite"),
    (["--control", "piecewise:0:100", *QC], "--control piecewise runs the harvesting chain, and preset 'li2019_car'"),
    (["--control", "fixed-duty:0.5", *QC], "--control fixed-duty runs the harvesting chain"),
    (["--drive", "constant-speed:100", *QC], "--drive runs the harvesting chain, and preset 'li2019_car' has none"),
    # the harvesting chain (li2019_rig)
    (["--control", "constant:1000", "--sample-rate", "1000", *RIG], "--sample-rate sets the linear car's samples"),
    (["--control", "constant:1000", "--tire-damping", "frozen", *RIG], "--tire-damping sets a c_t(f) law"),
    (["--control", "constant:1000", "--tire-damping-frequency", "3", *RIG], "--tire-damping-frequency sets a"),
    (
        ["--control", "constant:1000", "--fidelity", "averaged", "--substeps", "4", *RIG],
        "--fidelity averaged has none",
    ),
    (["--control", "constant:1000", "--converter", "passive", *RIG], "the harvesting chain has its own buck-boost"),
    (["--control", "constant:1000", "--converter", "bidirectional", *RIG], "--converter sets the ideal semi-active"),
    (["--control", "constant:1000", "--c-min", "0", *RIG], "constant sets the reference itself: drop --c-min"),
    (["--control", "fixed-duty:0.5", "--c-max", "100", *RIG], "fixed-duty sets the reference itself: drop --c-max"),
    (["--drive", "constant-speed:100", "--road", "sine:3:0.008", *RIG], "--road drives the quarter car"),
    (["--drive", "constant-speed:100", "--control", "skyhook:2500", *RIG], "--control skyhook reads the car's motion"),
    (["--drive", "constant-speed:100", "--set", "c_s=100", *RIG], "--set c_s sets the quarter car"),
    (["--drive", "constant-speed:abc", *RIG], "cannot read drive 'constant-speed:abc'"),
    (["--drive", "constant-speed:nan", *RIG], "drive speed must be finite"),
    (["--control", "constant:1000", "--set", "c_e=100", *RIG], "--set c_e is not read by the harvesting chain"),
    (["--control", "skyhook:2500", "--set", "c_e=100", *RIG], "--set c_e is not read by the harvesting chain"),
    (["--control", "constant:1000", "--set", "c_t_alpha=1", *RIG], "--set c_t_alpha is not read"),
    (["--control", "fixed-duty:0.5", "--set", "K_p=1", *RIG], "--set K_p is not read by this run"),
    (
        ["--control", "constant:1000", "--fidelity", "averaged", "--set", "encoder_lines=100", *RIG],
        "--set encoder_lines is not read by this run",
    ),
    (["--control", "constant:1000", "--fidelity", "bogus", *RIG], "--fidelity must be switched or averaged"),
    (["--control", "constant:1000", "--substeps", "1", *RIG], "substeps must be between 2 and"),
    (["--control", "constant:1000", "--tracks", "identical", *RIG], "--tracks applies to vehicle presets"),
    (
        ["--control", "constant:1000", "--set", "stroke_max=0.05", *RIG],
        "the harvesting chain (--control/--drive) has no",
    ),
    (["--control", "skyhook:2500", "--c-max", "1e12", "--fidelity", "averaged", *RIG], "c_max must be in"),
    (["--control", "constant:-5", "--fidelity", "averaged", *RIG], "reference damping must be finite, >= 0"),
    (["--control", "constant:0", "--fidelity", "averaged", *RIG], "keeps the converter off"),
    (["--preset", "li2019_rig", "--control", "constant:1000", "--duration", "nan"], "duration must be"),
    (["--set", "K_e=0.1", *RIG], "electrical-chain parameter(s) apply only to"),
    # the full and half car (generic_sedan_emd)
    (["--model", "bogus", *CAR], "--model must be full or half"),
    (["--tracks", "diag", *CAR], "tracks must be one of isotropic, identical, independent"),
    (["--tracks", "identical", "--road", "sine:2:0.01", *CAR], "is read for iso: roads only"),
    (["--drive", "constant-speed:100", *CAR], "turns the chain alone on a quarter-car preset"),
    (
        ["--drive", "constant-speed:100", "--control", "constant:1000", "--preset", "generic_sedan_chain"],
        "turns the chain alone on a quarter-car preset",
    ),
    (
        ["--fidelity", "switched", "--control", "constant:1000", "--preset", "generic_sedan_chain", "--duration", "1"],
        "the chain at every corner is the averaged one",
    ),
    (["--fidelity", "averaged", *CAR], "--fidelity sets the harvesting chain"),
    (["--substeps", "4", *CAR], "--substeps sets the harvesting chain"),
    (["--c-min", "10", *CAR], "--c-min bounds a --control law"),
    (["--tire-damping", "network", *CAR], "a vehicle preset's tires have a constant c_t"),
    (["--tire-damping", "frozen", *CAR], "a vehicle preset's tires have a constant c_t"),  # typed at its default
    (["--tire-damping-frequency", "3", *CAR], "a vehicle preset's tires have a constant c_t"),
    (["--converter", "bidirectional", *CAR], "--converter sets the ideal semi-active quarter car's converter"),
    (["--set", "F_c=20", *CAR], "unknown parameter 'F_c'"),
    (["--set", "c_e_f=nan", *CAR], "c_e_f = nan is invalid"),
    (["--sample-rate", "0", *CAR], "sample rate must be > 0 Hz"),
    (["--duration", "-1", "--preset", "generic_sedan_emd"], "duration must be > 0 s"),
    (["--road", "iso:Z:20", *CAR], "unknown ISO 8608 road class 'Z'"),
    (["--road", "iso:C:0", *CAR], "speed must be > 0 m/s"),
    (["--preset", "generic_sedan", "--sample-rate", "50", "--duration", "1"], "above the Ny"),
    # the presets, the parameters, the roads and the output
    (["--preset", "nosuch", *QC], "unknown preset 'nosuch'"),
    (["--set", "bogus=1", *QC], "unknown parameter 'bogus'"),
    (["--set", "c_e=-1", *QC], "c_e = -1.0 is invalid"),
    (["--set", "m_s=0", *QC], "m_s = 0.0 is invalid"),
    (["--road", "", *QC], "road spec must be a non-empty string"),
    (["--road", "sine:3", *QC], "has 1 field(s) after 'sine'"),
    (["--road", "csv:/nonexistent-regensus.csv:10", *QC], "it does not exist"),
    (["--duration", "1e-3"], "the run must have at least 3 samples"),
    (["--road", "crg:/nonexistent.crg:10", *QC], "an OpenCRG road has two tracks"),
    (["--road", "crg:/nonexistent.crg:10", *CAR], "does not exist"),
    (["--tracks", "", *CAR], "tracks must be one of isotropic, identical, independent, got ''"),
    (["--model", "", *CAR], "--model must be full or half, got ''"),
    (
        ["--set", "c_t=law", "--set", "c_t_alpha=1", "--set", "c_t_beta=0.5", "--tire-damping", "network", *QC],
        "c_t_beta = 0.5 is outside",
    ),
    (["--preset", "li2019_rig", "--drive", "constant-speed:100", "--duration", "1e6"], "PWM periods, more than"),
    (
        ["--preset", "li2019_rig", "--drive", "constant-speed:100", "--fidelity", "averaged", "--duration", "1e9"],
        "averaged steps of",
    ),
    (["--control", "piecewise:0:100,0.5:2000", "--c-min", "5", *RIG], "piecewise sets the reference itself"),
    (["--control", "constant:1000", "--set", "K_e=-1", *RIG], "K_e = -1.0 is invalid"),
    (["--control", "constant:1000", "--set", "lead=0", *RIG], "lead = 0.0 is invalid"),
    (["--control", "constant:1000", "--converter", "bidirectional", "--c-min", "-10", *QC], "constant holds c = 1000"),
]

#: (arguments, substring) for exit 3: a run whose averaging window is not in steady state after 1 s
FAILED_CHECK = [
    (["--control", "skyhook:2500", *RIG_SINE], "not in steady state"),
    (["--control", "max-harvest", *RIG_SINE], "not in steady state"),
]


def _invoke(args):
    res = runner.invoke(app, ["simulate", *args])
    lines = [ln for ln in res.stderr.strip().splitlines() if ln]
    return res, lines


@pytest.mark.parametrize("args, message", REFUSED, ids=[" ".join(a) for a, _ in REFUSED])
def test_refused_in_one_line(args, message):
    res, lines = _invoke(args)
    assert res.exit_code == 2, res.output
    assert len(lines) == 1 and "Traceback" not in res.output, res.stderr
    assert lines[0].startswith("error: ") and message in lines[0], lines[0]


@pytest.mark.parametrize("args, message", FAILED_CHECK, ids=[" ".join(a) for a, _ in FAILED_CHECK])
def test_failed_own_check_in_one_line(args, message):
    res, lines = _invoke(args)
    assert res.exit_code == 3, res.output
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in res.output


def _json(*args):
    res = runner.invoke(app, ["simulate", *args, "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


# ------------------------------------------------------------------------------------- exit 0 with oracles
def test_tire_network_run_closes_its_ledger():
    d = _json("--tire-damping", "network", "--preset", "wang_hybrid", "--road", "sine:2:0.01", *QC)
    assert d["c_t_used_ns_per_m"] is None and d["tire_network"]["n_branches"] >= 1
    assert d["energy"]["relative_residual"] < 1e-6  # the exact stepping's ledger bound (time_domain)


def test_frozen_law_reads_its_frequency():
    d = _json("--tire-damping-frequency", "3", "--preset", "wang_hybrid", "--road", "sine:2:0.01", *QC)
    # oracle: the law c_t(f) = alpha f^-beta... as the car's own tire_damping at 3 Hz
    expected = rs.QuarterCar.from_preset("wang_hybrid").tire_damping(3.0)
    assert d["c_t_used_ns_per_m"] == pytest.approx(expected, rel=1e-12)


def test_semiactive_net_energy_is_the_ledger():
    d = _json("--control", "skyhook:2500", *QC)
    # oracle: the ledger's ∫ c ṡ² dt over the run is the mean power times the duration (passive: nothing spent)
    assert d["net_energy_j"] == pytest.approx(d["power_motor_mean_w"] * d["duration_s"], rel=1e-9)
    assert d["energy_spent_j"] == 0.0 and d["energy_relative_residual"] < 1e-6


def test_bidirectional_spends_at_most_what_it_harvests_net():
    d = _json("--control", "skyhook:2500", "--converter", "bidirectional", "--c-min", "-1000", *QC)
    # oracle: harvested − spent is the ledger's net exactly (semiactive_summary's definition)
    assert d["energy_harvested_j"] - d["energy_spent_j"] == pytest.approx(d["net_energy_j"], rel=1e-9)


def test_max_harvest_on_the_car_has_its_machine():
    d = _json("--control", "max-harvest", *QC)
    # oracle: the matched damping is half the short-circuit damping (theory §10.10)
    assert d["c_matched_ns_m"] == pytest.approx(d["c_short_circuit_ns_m"] / 2, rel=1e-12)
    assert d["power_electrical_mean_w"] <= d["power_motor_mean_w"]  # the winding's loss is not negative


@pytest.mark.parametrize("extra", [[], ["--set", "F_c=20"]], ids=["linear", "friction"])
def test_chain_conserves_power(extra):
    d = _json("--control", "constant:1000", *RIG_SINE, *extra)
    # oracle: power only decreases along the chain (generator ≥ terminals ≥ open-circuit voltage)
    assert 0.0 <= d["power_stored_w"] <= d["power_out_w"] <= d["power_in_w"]
    assert 0.0 <= d["efficiency_system"] <= 1.0
    from regensus.harvesting.guards import AVERAGED_LEDGER_BOUND

    assert d["energy_relative_residual"] < AVERAGED_LEDGER_BOUND  # the averaged chain's own bound (guards.py)


def test_dynamometer_runs_the_chain_alone():
    d = _json("--preset", "li2019_rig", "--drive", "constant-speed:100", "--duration", "0.2", "--fidelity", "averaged")
    assert d["fidelity"] == "averaged" and 0.0 <= d["power_out_w"] <= d["power_in_w"]


def test_rig_without_control_is_the_linear_car():
    d = _json(*RIG)
    car = rs.QuarterCar.from_preset("li2019_rig")
    r = rs.simulate(car, "iso:C:16.667:1", 1.0)
    assert r.engine == "linear"
    assert d["power_motor_mean_w"] == pytest.approx(r.mean_power_motor_w, rel=1e-12)  # oracle: the API run


@pytest.mark.parametrize("model, corners", [("full", ["fl", "fr", "rl", "rr"]), ("half", ["f", "r"])])
def test_vehicle_total_is_the_sum_of_its_corners(model, corners):
    d = _json(*CAR, "--model", model)
    assert sorted(d["corners"]) == sorted(corners)
    total = sum(d["corners"][c]["power_motor_mean_w"] for c in corners)
    assert d["power_motor_mean_w"] == pytest.approx(total, rel=1e-12)  # oracle: the sum of the corners
    assert d["energy_relative_residual"] < 1e-6  # vehicle_time's ledger bound


def test_vehicle_tracks_default_passes_on_a_road_given_in_time():
    d = _json("--tracks", "isotropic", "--road", "sine:2:0.01", *CAR)
    assert "in phase" in d["road"]


def test_vehicle_identical_tracks_have_no_roll_excitation():
    d = _json("--tracks", "identical", *CAR)
    # oracle: identical tracks and a symmetric car excite no roll (rounding of the modal recursion only)
    assert d["roll_acceleration_rms"] < 1e-9 * d["body_acceleration_rms"]


def test_bom_road_is_the_road_without_its_mark(tmp_path):
    rows = "distance_m,height_m\n0,0\n1,0.001\n2,0\n3,0.002\n4,0\n5,0.001\n"
    (tmp_path / "bom.csv").write_bytes(b"\xef\xbb\xbf" + rows.encode())
    (tmp_path / "plain.csv").write_text(rows)
    a = _json("--road", f"csv:{tmp_path / 'bom.csv'}:1", *QC)
    b = _json("--road", f"csv:{tmp_path / 'plain.csv'}:1", *QC)
    assert a["power_motor_mean_w"] == pytest.approx(b["power_motor_mean_w"], rel=1e-12)


def test_empty_road_file_refused(tmp_path):
    (tmp_path / "empty.csv").write_text("")
    res, lines = _invoke(["--road", f"csv:{tmp_path / 'empty.csv'}:1", *QC])
    assert res.exit_code == 2 and len(lines) == 1 and "has no rows of numbers" in lines[0]


def test_output_that_is_a_file_refused(tmp_path):
    (tmp_path / "afile").write_text("x")
    res, lines = _invoke(["--output", str(tmp_path / "afile"), *QC])
    assert res.exit_code == 2 and len(lines) == 1 and "exists and is not a folder" in lines[0]


@pytest.mark.parametrize(
    "args, stem",
    [
        (["--road", "sine:3:0.008", *QC, "--format", "csv"], "simulation.csv"),
        (["--road", "sine:3:0.008", *CAR], "simulation.parquet"),
        (["--control", "constant:1000", *RIG_SINE], "harvest.parquet"),
    ],
    ids=["quarter-car-csv", "vehicle", "chain"],
)
def test_output_writes_the_engine_series(tmp_path, args, stem):
    d = _json(*args, "--output", str(tmp_path / "out"))
    assert d["timeseries"].endswith(stem) and (tmp_path / "out" / stem).exists()


def test_aliased_sine_warns_and_runs():
    res, lines = _invoke(["--road", "sine:300:0.008", *QC])
    assert (
        res.exit_code == 0 and len(lines) == 1 and lines[0].startswith("warning: ") and "samples per period" in lines[0]
    )


# ----------------------------------------------------------------------------------------------- the API
@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"sample_rate_hz": "abc"}, "sample rate"),
        ({"x0": [1.0, 2.0]}, "x0 must be 4 finite numbers"),
        ({"rtol": 1e-6}, "rtol= is not read by the linear quarter car"),
        ({"machine": object()}, "machine= is not read by"),
        ({"substeps": 4}, "substeps= sets the harvesting chain"),
        ({"converter": "passive"}, "converter= is not read by the linear quarter car"),  # given at its default
        ({"control": 123}, "has none ([electrical] table)"),
        ({"control": "skyhook:2500", "converter": "sideways"}, "converter= must be passive or bidirectional"),
        ({"control": "skyhook:2500", "c_min": -1.0}, "asks the motor to push"),
        ({"tire_damping": 5}, "tire_damping= must be frozen or network"),
        ({"drive": "constant-speed:100"}, "road= drives the quarter car"),
    ],
)
def test_api_keywords(kwargs, message):
    car = rs.QuarterCar.from_preset("li2019_car")
    with pytest.raises((SettingsError, ParameterError)) as e:
        rs.simulate(car, "sine:2:0.01", 1.0, **kwargs)
    assert message in str(e.value) and "\n" not in str(e.value)


def _law(spec="skyhook:2500"):
    from regensus.mechanics.control_laws import parse_law

    return parse_law(spec, 0.0, 1e4)


def _el():
    from regensus.parameters.presets import electrical_parameters

    return electrical_parameters("li2019_rig")


@pytest.mark.parametrize(
    "call, message",
    [
        (
            lambda: rs.simulate(rs.QuarterCar.from_preset("li2019_car"), "sine:2:0.01", 1.0, control=_law(), c_max=5e3),
            "the DampingLaw given carries its own",
        ),
        (
            lambda: rs.simulate(
                rs.QuarterCar.from_preset("li2019_car"), "sine:2:0.01", 1.0, control=_law(), converter="bidirectional"
            ),
            "the DampingLaw given carries its own",
        ),
        (
            lambda: rs.simulate(
                rs.QuarterCar.from_preset("li2019_rig"),
                "sine:3:0.008",
                1.0,
                control=__import__("regensus.harvesting.references", fromlist=["x"]).ConstantDamping(1e3),
                electrical=_el(),
                c_min=10.0,
            ),
            "reference sets the reference itself",
        ),
        (
            lambda: rs.simulate(
                rs.QuarterCar.from_preset("li2019_rig"),
                "sine:3:0.008",
                1.0,
                control="constant:1000",
                electrical="not a chain",
            ),
            "electrical must be ElectricalParameters",
        ),
        (
            lambda: rs.simulate(
                rs.QuarterCar.from_preset("li2019_rig"),
                "sine:3:0.008",
                1.0,
                control="constant:1000",
                electrical=_el(),
                machine=object(),
            ),
            "machine= is not read by the harvesting chain",
        ),
        (
            lambda: rs.simulate(
                rs.Vehicle.from_preset("generic_sedan_emd"), rs.roads.Sine(0.01, 2.0), 1.0, tracks="independent"
            ),
            "tracks= sets the coherence of a road given as a string",
        ),
        (lambda: rs.simulate(rs.Vehicle.from_preset("generic_sedan_emd"), "sine:2:0.01", 1.0, x0=[0.0]), "x0"),
        (lambda: rs.simulate(None, None, 1.0), "must be a QuarterCar or a Vehicle"),
        (
            lambda: rs.simulate(
                rs.QuarterCar.from_preset("li2019_car"), "sine:2:0.01", 1.0, rtol=1e-6, control="skyhook:2500"
            ),
            None,
        ),  # the semi-active car reads rtol: runs
    ],
)
def test_api_objects(call, message):
    if message is None:
        assert call().engine == "semi-active"
        return
    with pytest.raises((SettingsError, ParameterError)) as e:
        call()
    assert message in str(e.value) and "\n" not in str(e.value)


def test_api_law_object_runs_the_chain_with_its_own_bounds():
    r = rs.simulate(
        rs.QuarterCar.from_preset("li2019_rig"),
        "sine:3:0.008",
        2.0,
        control=_law("add:3000"),
        electrical=_el(),
        fidelity="averaged",
    )
    from regensus.harvesting.guards import AVERAGED_LEDGER_BOUND

    # the run's window needs 8.7 s to settle (its summary is refused before): its ledger closes regardless
    assert r.engine == "chain-averaged" and r.energy_relative_residual < AVERAGED_LEDGER_BOUND


def test_stepped_road_on_the_full_car_closes_its_ledger():
    d = _json("--road", "stepped", *CAR)
    assert "in phase" in d["road"] and d["energy_relative_residual"] < 1e-6  # vehicle_time's ledger bound


def test_semiactive_on_a_tire_law_preset_freezes_it():
    d = _json("--preset", "wang_hybrid", "--control", "skyhook:2500", "--tire-damping-frequency", "3", *QC)
    expected = rs.QuarterCar.from_preset("wang_hybrid").tire_damping(3.0)  # oracle: the law at 3 Hz
    assert d["c_t_used_ns_per_m"] == pytest.approx(expected, rel=1e-12) and d["energy_relative_residual"] < 1e-6


# a real damper and a law at every corner: the runs the vehicle refused before (issue 21), each against its ledger
VEHICLE_RUNS = [
    ["--set", "F_c_f=20", *CAR, "--road", "bump:0.03:1:10"],
    ["--set", "stroke_max_r=0.05", *CAR, "--road", "bump:0.05:1:10"],
    ["--control", "skyhook:2500", "--c-min", "500", *CAR, "--road", "bump:0.03:1:10"],
    ["--control", "constant:1000", *CAR, "--road", "bump:0.03:1:10"],
    ["--control", "constant:1000", *CAR, "--road", "bump:0.03:1:10", "--model", "half"],
]


@pytest.mark.parametrize("args", VEHICLE_RUNS, ids=[" ".join(a) for a in VEHICLE_RUNS])
def test_vehicle_runs_its_real_dampers_and_laws(args):
    import json

    res, _ = _invoke([*args, "--json"])
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    # the corners' motor powers add to the total (the ledger is per corner): 1e-12 relative, rounding of a sum
    total = sum(c["power_motor_mean_w"] for c in d["corners"].values())
    assert total == pytest.approx(d["power_motor_mean_w"], rel=1e-12)
    # every ledger closes: the nonlinear integrator's bound (mechanics.nonlinear.NONLINEAR_LEDGER_BOUND, 1e-6)
    assert d["energy_relative_residual"] < 1e-6
    assert all(c["energy_relative_residual"] < 1e-6 for c in d["corners"].values())
