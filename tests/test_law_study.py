"""The harvest-maximising law (theory §10.10) and the law study: the Pareto set, a row against a direct run, the
CLI's JSON and its refusals."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

from cli_helpers import run_error, run_json
from regensus.cli.common import guard
from regensus.cli.studies import law_study
from regensus.errors import SettingsError
from regensus.harvesting.pmsm import resistive_load_damping, rotary_damping
from regensus.harvesting.references import ConstantDamping, chain_machine, parse_control
from regensus.mechanics.control_laws import (
    BRIDGE_RIPPLE_MEAN,
    MACHINE_OF_PRESET,
    Machine,
    linear_motor_machine,
    max_harvest_law,
    parse_law,
    pmsm_machine,
    preset_machine,
)
from regensus.mechanics.nonlinear import simulate_nonlinear
from regensus.mechanics.quarter_car import QuarterCar
from regensus.parameters.presets import load_preset, parameters
from regensus.parameters.suspension import SuspensionParameters
from regensus.roads import ISO8608Road
from regensus.studies.law_study import COLUMNS, LawStudyResult, compare_laws

SHORT_LAWS = ["constant:1000", "skyhook:2500", "groundhook:2500", "add:4000", "max-harvest"]


@pytest.fixture(scope="module")
def short_study() -> LawStudyResult:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a soft law may lift the wheel: warned, not tested here
        return compare_laws("li2019_car", "iso:C:20:1", SHORT_LAWS, 2.0, 0.0, 5000.0)


def brute_force_front(F: np.ndarray) -> list[int]:
    """Indices of rows no other row dominates (all <=, one <), minimising every column: the definition."""
    n = F.shape[0]
    return [i for i in range(n) if not any(np.all(F[j] <= F[i]) and np.any(F[j] < F[i]) for j in range(n) if j != i)]


def test_pareto_equals_brute_force_dominance(short_study):
    df = short_study.to_dataframe()
    # the front ranks the electrical power (the machine is known) among the laws that keep the tire on the road
    assert short_study.power_column == "power_electrical_mean_w"
    keep = [i for i in range(len(df)) if not df.wheel_lifts[i]] or list(range(len(df)))
    sub = df.iloc[keep]
    F = np.column_stack([-sub.power_electrical_mean_w, sub.body_acceleration_wk_rms, sub.tire_load_rms])
    # oracle: the dominance definition checked pair by pair on the rows (exact: same floats)
    assert short_study.pareto() == [keep[i] for i in brute_force_front(F)]
    assert short_study.pareto(("power", "comfort")) == [keep[i] for i in brute_force_front(F[:, :2])]


def test_pareto_random_rows_with_ties_equal_brute_force():
    rng = np.random.default_rng(3)
    F = rng.integers(0, 4, size=(40, 3)).astype(float)  # small integers: many ties and equal rows
    rows = tuple(
        {c: None for c in COLUMNS}
        | {"label": f"r{i}", "power_harvested_mean_w": -f[0], "body_acceleration_wk_rms": f[1], "tire_load_rms": f[2]}
        for i, f in enumerate(F)
    )
    res = LawStudyResult("x", "road", 1.0, 0.0, 1.0, (), tuple(r["label"] for r in rows), rows)
    # oracle: the dominance definition pair by pair (exact on integers); equal non-dominated rows are all kept
    assert res.pareto() == brute_force_front(F)


def test_row_equals_direct_simulation_bit_for_bit(short_study):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = simulate_nonlinear(
            QuarterCar.from_preset("li2019_car"),
            ISO8608Road("C", 20.0, seed=1),
            2.0,
            1000.0,
            law=parse_law("skyhook:2500", 0.0, 5000.0),
        )
    row = short_study.to_dataframe().set_index("label").loc["skyhook:2500"]
    # oracle: the same call made directly; the study must not alter it (exact equality)
    assert row.power_harvested_mean_w == r.mean_power_motor_w
    assert row.tire_load_rms == r.rms("tire_load")
    assert row.body_acceleration_rms == r.rms("body_acceleration")


def test_pmsm_short_circuit_damping_against_bridge_model():
    el = load_preset("li2019_rig").electrical
    assert el is not None
    theta = np.linspace(0.0, 2.0 * np.pi, 600_001)[:-1]
    # oracle: the bridge-on-resistor damping of harvesting.pmsm averaged over an electrical period at R_L = 0
    # (with 2 R_d in the loop as 2 r_s' = 2 r_s + 2 R_d), through the screw; tolerance 1e-9 (the average's grid)
    c_em = resistive_load_damping(el.K_e, theta, el.r_s + el.R_d, 0.0).mean()
    c_sc = c_em / rotary_damping(1.0, 0.016)
    m = pmsm_machine(el.K_e, el.r_s, 0.016, el.R_d)
    assert m.c_sc == pytest.approx(float(c_sc), rel=1e-9)
    assert BRIDGE_RIPPLE_MEAN == pytest.approx(0.5 + 3 * np.sqrt(3) / (4 * np.pi), rel=1e-15)
    # matched load R_L = 2 r_s + 2 R_d halves the damping (oracle: the same bridge model at that load; 1e-9)
    c_half = resistive_load_damping(el.K_e, theta, el.r_s + el.R_d, 2 * (el.r_s + el.R_d)).mean()
    assert m.c_match == pytest.approx(float(c_half / rotary_damping(1.0, 0.016)), rel=1e-9)


def test_linear_motor_matched_damping_and_load_share():
    k_e, k_f, R = 40.0, 40.0, 2.0
    m = linear_motor_machine(k_e, k_f, R)
    p = SuspensionParameters(m_s=300, m_u=30, k_s=2e4, k_t=2e5, k_e=k_e, k_f=k_f, R_int=R, R_load=R)
    # oracle: theory §1.2 c_e = k_e k_f/(R_int + R_load) at R_load = R_int, and its load share (exact formulas)
    assert m.c_match == pytest.approx(p.em_damping, rel=1e-15)
    assert float(m.electrical_power(p.em_damping, 1.0)) == pytest.approx(p.em_damping * p.load_fraction, rel=1e-15)
    # oracle: brute force over the damping at a fixed stroke velocity: the load power peaks at c_sc/2 (grid 1e-4)
    c = np.linspace(0.0, m.c_sc, 10_001)
    assert c[np.argmax(m.electrical_power(c, 0.3))] == pytest.approx(m.c_match, rel=1e-4)


def test_max_harvest_law_is_clipped_constant_and_car_shares_the_rig_machine():
    car, rig = parameters("li2019_car"), parameters("li2019_rig")
    assert MACHINE_OF_PRESET["li2019_car"] == "li2019_rig"
    assert (car.lead, car.J_M, car.J_S) == (rig.lead, rig.J_M, rig.J_S)  # the same EMD: the link's premise
    m = preset_machine("li2019_car", car)
    assert isinstance(m, Machine)
    assert m.c_sc == chain_machine(load_preset("li2019_rig").electrical, rig.lead).c_sc
    law = max_harvest_law(m, 0.0, 5000.0)
    assert (law.law, law.gains, law.label) == ("constant", (5000.0,), "max-harvest")  # c_sc/2 ≈ 7794 clipped
    assert parse_law("max-harvest", 0.0, 1e4, m).gains == (m.c_match,)
    assert preset_machine("li2019_car_passive", parameters("li2019_car_passive")) is None
    with pytest.raises(SettingsError, match="winding resistance"):
        parse_law("max-harvest", 0.0, 1e4, None)
    with pytest.raises(SettingsError, match="no gains"):
        parse_law("max-harvest:3000", 0.0, 1e4, m)


def test_parse_control_max_harvest_for_the_chain():
    el = load_preset("li2019_rig").electrical
    m = chain_machine(el, 0.016)
    assert parse_control("max-harvest", m, (0.0, 1e4)) == ConstantDamping(m.c_match)
    assert parse_control("max-harvest", m, (0.0, 3000.0)) == ConstantDamping(3000.0)
    with pytest.raises(SettingsError, match="chain's machine"):
        parse_control("max-harvest")


def test_simulate_max_harvest_keys_and_matched_electrical_output():
    d = run_json(
        "simulate", "--preset", "li2019_car", "--road", "iso:C:20:1", "--control", "max-harvest", "--duration", "2"
    )
    for key in (
        "power_motor_mean_w",
        "power_motor_min_w",
        "energy_harvested_j",
        "energy_spent_j",
        "net_energy_j",
        "self_powered",
        "body_acceleration_rms",
        "body_acceleration_wk_rms",
        "tire_load_rms",
        "energy_relative_residual",
        "power_electrical_mean_w",
        "c_matched_ns_m",
    ):
        assert key in d
    assert d["law"].startswith("max-harvest: constant (c = 7794.18")
    # oracle: at matched load the load takes exactly half the absorbed power; the electrical mean (trapezoid over
    # the samples) against the ledger's integral of c ṡ², tolerance 1e-3 (sampling of ṡ² at 1 kHz)
    assert d["power_electrical_mean_w"] == pytest.approx(0.5 * d["power_motor_mean_w"], rel=1e-3)
    assert "winding resistance" in run_error("simulate", "--preset", "li2019_car_passive", "--control", "max-harvest")


def _study_app() -> typer.Typer:
    """``regensus study laws`` as app.py registers a study command (guarded)."""
    app = typer.Typer()
    app.command("laws")(guard(law_study))
    app.command("other")(lambda: None)  # two commands: the group keeps the command name
    return app


def test_cli_json_keys_and_report(tmp_path):
    res = CliRunner().invoke(
        _study_app(),
        ["laws", "--laws", "constant:1000,skyhook:2500,max-harvest", "--duration", "1", "--json", "-o", str(tmp_path)],
    )
    assert res.exit_code == 0, res.output
    d = json.loads(res.stdout)
    assert {"laws", "pareto", "report", "warnings"} <= set(d)
    assert [r["label"] for r in d["laws"]] == ["constant:1000", "skyhook:2500", "max-harvest"]
    assert set(COLUMNS) <= set(d["laws"][0])
    assert (tmp_path / "report.html").is_file() and (tmp_path / "laws.csv").is_file()
    assert (tmp_path / "figures" / "law_pareto.png").is_file()


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--laws", "skyhock:2500"], "cannot read the damping law"),
        (["--c-min", "3000", "--c-max", "1000", "--laws", "skyhook:2500"], "must not exceed"),
        (["--duration", "0"], "duration must be > 0"),
        (["--laws", "constant:12000"], "lies outside --c-min"),
        (["--preset", "li2019_car_passive", "--laws", "max-harvest"], "winding resistance"),
        (["--laws", "skyhook:2500,skyhook:2500"], "repeat"),
    ],
)
def test_cli_hostile_one_line_exit_2(args, needle):
    res = CliRunner().invoke(
        _study_app(), ["laws", *args, "--duration", "1"] if "--duration" not in args else ["laws", *args]
    )
    assert res.exit_code == 2, res.output
    lines = [ln for ln in res.stderr.strip().splitlines() if ln]
    assert len(lines) == 1 and needle in lines[0], res.stderr


def test_simulate_max_harvest_on_the_rig_chain():
    d = run_json(
        "simulate",
        "--preset",
        "li2019_rig",
        "--road",
        "iso:C:20:1",
        "--control",
        "max-harvest",
        "--fidelity",
        "averaged",
        "--duration",
        "14",
    )
    m = chain_machine(load_preset("li2019_rig").electrical, 0.016)
    # oracle: the reference is the chain PMSM's c_sc/2 (pmsm_machine, tested above against the bridge model)
    assert d["c_matched_ns_m"] == m.c_match
    assert f"{m.c_match:g}" in d["description"]
