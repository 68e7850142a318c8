"""The one simulation entry point (regensus.simulate): the engine it infers, that it changes no engine's numbers,
the one time-response type, and the CLI reduced to calling it.

Oracles: each engine called directly (the entry must give its numbers: the same code, so to rounding, 1e-12
relative), each run's own energy ledger (closed to its engine's bound), the CLI's JSON (the response's summary is
what ``regensus simulate --json`` prints), and the source itself (no engine is chosen in cli/ or design/).
"""

from __future__ import annotations

import ast
import json
import warnings
from pathlib import Path

import numpy as np
import pytest

import regensus as rs
from cli_helpers import runner
from regensus.cli import app
from regensus.errors import ParameterError, PlausibilityWarning, SettingsError
from regensus.roads import ISO8608Road, Sine
from regensus.simulation import ENGINES, TimeResponse, infer_engine

SRC = Path(__file__).resolve().parents[1] / "src" / "regensus"
#: the same code runs either way: equal to rounding (the runs are deterministic; 1e-12 leaves room for a BLAS
#: that picks another kernel between two calls)
SAME = 1e-12


def qc(preset="li2019_car", **kw):
    return rs.QuarterCar.from_preset(preset, **kw)


def full(**kw):
    return rs.Vehicle.from_preset("generic_sedan_emd", "full", **kw)


# ------------------------------------------------------------------------------------------ the inference
@pytest.mark.parametrize(
    "system, options, engine",
    [
        (lambda: qc(), {}, "linear"),
        (lambda: qc("wang_hybrid"), {"tire_damping": "network"}, "tire-network"),
        (lambda: qc("wang_hybrid"), {"tire_damping": "frozen"}, "linear"),
        (lambda: qc(F_c=20.0), {}, "nonlinear"),
        (lambda: qc(stroke_max=0.05), {}, "nonlinear"),
        (lambda: qc(), {"control": "skyhook:2500"}, "semi-active"),
        (lambda: qc(), {"control": "constant:1500"}, "semi-active"),
        (lambda: qc(), {"control": "max-harvest"}, "semi-active"),
        (lambda: qc(), {"control": "piecewise:0:100"}, "chain-switched"),  # the chain's form: refused at its run
        (lambda: qc("li2019_rig"), {"control": "constant:1000", "electrical": object()}, "chain-switched"),
        (
            lambda: qc("li2019_rig"),
            {"control": "skyhook:2500", "electrical": object(), "fidelity": "averaged"},
            "chain-averaged",
        ),
        (lambda: qc("li2019_rig"), {"drive": "constant-speed:100"}, "chain-switched"),
        (lambda: full(), {}, "vehicle-linear"),
        (lambda: full(F_c_f=20.0), {}, "vehicle-nonlinear"),
        (lambda: full(), {"control": "skyhook:2500"}, "vehicle-nonlinear"),
        (lambda: full(), {"control": "constant:1000", "electrical": object()}, "vehicle-chain"),
        (lambda: full(), {"drive": "constant-speed:100"}, "vehicle-chain"),
    ],
)
def test_infer_engine_follows_the_table(system, options, engine):
    got = infer_engine(system(), **options)
    assert got.name == engine and got is ENGINES[engine]


def test_every_engine_has_a_runner_and_reads_known_options():
    from regensus.simulation.engines import OPTIONS, RUNNERS

    assert set(RUNNERS) == set(ENGINES)
    for e in ENGINES.values():
        assert e.reads <= set(OPTIONS), e.name


# ------------------------------------------------------------------------ the engines' numbers unchanged
def _close(a, b):
    np.testing.assert_allclose(a, b, rtol=SAME, atol=0.0)


def test_linear_old_call_gives_time_domain_simulate():
    from regensus.mechanics.time_domain import simulate as direct

    car, road = qc(c_e=1200.0), ISO8608Road("C", 16.7, seed=1)
    r = rs.simulate(car, road, 3.0, 500.0)  # the old positional signature
    d = direct(car, road, 3.0, 500.0)
    assert isinstance(r, TimeResponse) and r.engine == "linear"
    _close(r.result.states, d.states)
    _close(r.result.outputs, d.outputs)
    assert r.energy.relative_residual == pytest.approx(d.energy.relative_residual, abs=1e-15)  # delegated
    assert r.energy.dissipated_motor_j == pytest.approx(d.energy.dissipated_motor_j, rel=SAME)
    assert r.rms("body_acceleration") == pytest.approx(d.rms("body_acceleration"), rel=SAME)
    assert r.energy_relative_residual < 1e-6  # the linear ledger's bound (time_domain.LEDGER_RESIDUAL_BOUND)


def test_road_string_is_the_parsed_road():
    car = qc()
    a = rs.simulate(car, "sine:2:0.01", 2.0)
    b = rs.simulate(car, Sine(0.01, 2.0), 2.0)
    _close(a.result.states, b.result.states)


def test_nonlinear_and_semiactive_give_simulate_nonlinear():
    from regensus.mechanics.control_laws import parse_law
    from regensus.mechanics.nonlinear import simulate_nonlinear

    road = ISO8608Road("C", 16.7, seed=2)
    car = qc(F_c=20.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlausibilityWarning)
        r = rs.simulate(car, road, 2.0)
        d = simulate_nonlinear(car, road, 2.0)
        assert r.engine == "nonlinear"
        _close(r.result.states, d.states)
        assert r.energy.dissipated_friction_j == pytest.approx(d.energy.dissipated_friction_j, rel=SAME)
        law = parse_law("skyhook:2500", 0.0, 1e4)
        s = rs.simulate(qc(), road, 2.0, control="skyhook:2500")
        ds = simulate_nonlinear(qc(), road, 2.0, law=law)
    assert s.engine == "semi-active"
    _close(s.result.states, ds.states)
    assert s.energy_relative_residual < 1e-6


def test_tire_network_gives_simulate_tire_network():
    from regensus.mechanics.tire_law import DEFAULT_BAND_HZ
    from regensus.mechanics.tire_time import simulate_tire_network

    car, road = qc("wang_hybrid"), Sine(0.01, 2.0)
    r = rs.simulate(car, road, 2.0, tire_damping="network")
    d = simulate_tire_network(car, road, 2.0, 1000.0, band_hz=DEFAULT_BAND_HZ)
    assert r.engine == "tire-network"
    _close(r.result.states, d.states)
    assert r.summary()["tire_network"]["n_branches"] == d.fit.n_branches


def test_chain_averaged_gives_simulate_harvester():
    from regensus.harvesting.chain import simulate_harvester
    from regensus.harvesting.references import ConstantDamping
    from regensus.parameters.presets import electrical_parameters

    car, el, road = qc("li2019_rig"), electrical_parameters("li2019_rig"), Sine(0.008, 3.0)
    r = rs.simulate(car, road, 1.0, control="constant:1000", electrical=el, fidelity="averaged")
    d = simulate_harvester(car, el, road, ConstantDamping(1000.0), 1.0, fidelity="averaged")
    assert r.engine == "chain-averaged"
    assert r.summary()["power_stored_w"] == pytest.approx(d.power_stored_w, rel=SAME)
    _close(r.time_s, d.signals["t_s"])
    assert r.energy_relative_residual == pytest.approx(d.ledger["relative_residual"], abs=1e-15)
    from regensus.harvesting.guards import AVERAGED_LEDGER_BOUND

    assert r.energy_relative_residual < AVERAGED_LEDGER_BOUND  # the averaged chain's own bound (5e-2, guards.py)


def test_vehicle_gives_simulate_vehicle_and_per_corner_arrays():
    from regensus.mechanics.vehicle_time import simulate_vehicle
    from regensus.roads.two_track import TwoTrackISORoad

    v, road = full(), TwoTrackISORoad("C", 16.7, "isotropic", seed=1)
    r = rs.simulate(v, road, 2.0)
    d = simulate_vehicle(v, road, 2.0)
    assert r.engine == "vehicle-linear" and r.corners == ("fl", "fr", "rl", "rr")
    pytest.importorskip("matplotlib")
    axes = r.plot()
    assert len(axes) == 3 and len(axes[1].lines) == 4  # a stroke per corner
    s, ds = r.summary(), d.summary()
    for c in r.corners:
        assert s["corners"][c]["power_motor_mean_w"] == pytest.approx(ds["corners"][c]["power_motor_mean_w"], rel=SAME)
        corner = r.corner(c)
        _close(corner["suspension_stroke"], d[f"suspension_stroke_{c}"])
    # the ledger closes per corner and in total (vehicle_time's own bound is 1e-6)
    assert r.energy_relative_residual < 1e-6
    total = sum(s["corners"][c]["power_motor_mean_w"] for c in r.corners)
    assert s["power_motor_mean_w"] == pytest.approx(total, rel=1e-12)  # the total is the corners' sum


# ------------------------------------------------------------------------------------- the response type
def test_response_table_plot_and_outputs():
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    r = rs.simulate(qc(), Sine(0.01, 2.0), 1.0)
    df = r.to_dataframe()
    assert {"time_s", "body_acceleration_m_s2", "power_motor_w"} <= set(df.columns)
    assert len(df) == r.time_s.size == 1001
    axes = r.plot()
    assert len(axes) == 3
    _close(r.outputs["body_acceleration"], r["body_acceleration"])
    assert r.corner("qc").keys() == r.outputs.keys()
    with pytest.raises(SettingsError, match="unknown corner"):
        r.corner("fl")


def test_response_warnings_recorded_and_emitted():
    road = ISO8608Road("D", 30.0, seed=1)  # rough enough for the tire to leave the road
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always", PlausibilityWarning)
        r = rs.simulate(qc(), road, 2.0)
    emitted = [str(x.message) for x in w if issubclass(x.category, PlausibilityWarning)]
    assert r.warnings and list(r.warnings) == emitted


def test_summary_is_what_the_cli_prints():
    res = runner.invoke(app, ["simulate", "--road", "sine:2:0.01", "--duration", "1", "--json"])
    assert res.exit_code == 0, res.output
    cli = json.loads(res.stdout)
    s = rs.simulate(qc(), "sine:2:0.01", 1.0).summary()
    assert set(cli) - {"warnings", "power_motor_w", "c_t_used_ns_m", "deprecated_keys"} == set(s)
    assert cli["power_motor_mean_w"] == pytest.approx(s["power_motor_mean_w"], rel=SAME)


# ----------------------------------------------------------------------------------- refusals (the API)
@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: rs.simulate(qc(), "sine:2:0.01", 1.0, tracks="identical"), "tracks= is not read by"),
        (lambda: rs.simulate(qc(), "sine:2:0.01", 1.0, rtol=1e-6), "rtol= is not read by"),
        (lambda: rs.simulate(qc(), "sine:2:0.01", 1.0, fidelity="averaged"), "fidelity= sets the harvesting chain"),
        (lambda: rs.simulate(qc(), "sine:2:0.01", 1.0, c_max=5000.0), "c_max= bounds a control= law"),
        (lambda: rs.simulate(qc(), "sine:2:0.01", 1.0, converter="bidirectional"), "converter= sets the ideal"),
        (lambda: rs.simulate(qc(), "sine:2:0.01", 1.0, tire_damping_frequency=3.0), "c_t is a constant"),
        (lambda: rs.simulate(qc(), "sine:2:0.01", 1.0, control="piecewise:0:100"), "has none ([electrical] table)"),
        (lambda: rs.simulate(full(), "sine:2:0.01", 1.0, drive="constant-speed:100"), "turns the chain alone"),
        (lambda: rs.simulate(full(), Sine(0.01, 2.0), 1.0, tracks="identical"), "tracks= sets the coherence"),
        (lambda: rs.simulate(qc(), "sine:2:0.01"), "duration_s is needed"),
        (lambda: rs.simulate(qc(), 3.0, 1.0), "road must be a Road"),
    ],
)
def test_api_refusals_name_the_keyword(call, message):
    with pytest.raises((SettingsError, ParameterError)) as e:
        call()
    assert message in str(e.value) and "\n" not in str(e.value)


def test_api_refuses_a_system_that_is_not_a_car():
    with pytest.raises(ParameterError, match="must be a QuarterCar or a Vehicle"):
        rs.simulate({"m_s": 300}, "sine:2:0.01", 1.0)


def test_chain_refuses_x0_and_sample_rate():
    from regensus.parameters.presets import electrical_parameters

    el = electrical_parameters("li2019_rig")
    with pytest.raises(SettingsError, match="sample_rate_hz= sets the linear car's samples"):
        rs.simulate(qc("li2019_rig"), "sine:3:0.008", 1.0, 1000.0, control="constant:1000", electrical=el)
    with pytest.raises(SettingsError, match="x0= is not read by the harvesting chain"):
        rs.simulate(qc("li2019_rig"), "sine:3:0.008", 1.0, x0=[0, 0, 0, 0], control="constant:1000", electrical=el)


# ------------------------------------------------------------------------------- no engine choice elsewhere
ENGINE_FUNCTIONS = {"simulate_nonlinear", "simulate_tire_network", "simulate_vehicle", "simulate_harvester"}


def _calls(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            for a in node.names:
                if a.name in ENGINE_FUNCTIONS or (node.module.endswith("time_domain") and a.name == "simulate"):
                    found.add(f"{node.module}.{a.name}")
    return found


@pytest.mark.parametrize("path", sorted([*(SRC / "cli").glob("*.py"), *(SRC / "design").rglob("*.py")]), ids=str)
def test_cli_and_design_import_no_engine(path):
    # the engines are imported only by the entry point (regensus.simulation) and the layers below it; the
    # harvester sweep's averaged kernel (simulate_averaged) is that analysis' own kernel, not a choice
    assert not _calls(path), f"{path.relative_to(SRC)} imports an engine: call regensus.simulation.simulate"


def test_warnings_of_a_failed_run_are_still_emitted(monkeypatch):
    from regensus.checks import plausibility
    from regensus.errors import ResultCheckError
    from regensus.simulation import engines

    def failing(run):
        plausibility("first the warning")
        raise ResultCheckError("then the failure")

    monkeypatch.setitem(engines.RUNNERS, "linear", failing)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always", PlausibilityWarning)
        with pytest.raises(ResultCheckError, match="then the failure"):
            rs.simulate(qc(), "sine:2:0.01", 1.0)
    assert [str(x.message) for x in w] == ["first the warning"]


def test_vehicle_engines_run_through_the_entry():
    # the two vehicle engines, through the entry and directly: the same numbers (1e-12 relative, the same call)
    from regensus.harvesting.corners_chain import simulate_vehicle_chain
    from regensus.mechanics.control_laws import parse_law
    from regensus.mechanics.vehicle_nonlinear import simulate_vehicle_nonlinear
    from regensus.parameters.presets import electrical_parameters
    from regensus.roads import Bump, Sine

    road = Bump(0.02, 1.0, 10.0)
    r = rs.simulate(full(), road, 1.0, control="skyhook:2500", c_max=5000.0)
    assert r.engine == "vehicle-nonlinear" and r.info["law"].law == "skyhook" and r.info["law"].c_max == 5000.0
    direct = simulate_vehicle_nonlinear(full(), road, 1.0, law=parse_law("skyhook:2500", 0.0, 5000.0))
    assert r.summary()["power_motor_mean_w"] == pytest.approx(direct.summary()["power_motor_mean_w"], rel=SAME)
    f = rs.simulate(full(F_c_f=20.0), road, 1.0)
    assert f.engine == "vehicle-nonlinear" and f.summary()["corners"]["fl"]["power_friction_mean_w"] > 0
    el = electrical_parameters("li2019_rig")
    sine = Sine(0.01, 2.0)  # a periodic road: 10 s: the chain's averaging window is steady
    c = rs.simulate(full(), sine, 10.0, control="constant:1000", electrical=el, fidelity="averaged")
    assert c.engine == "vehicle-chain"
    d = simulate_vehicle_chain(full(), sine, 10.0, control="constant:1000", electrical=el)
    assert c.summary()["power_in_w"] == pytest.approx(d.power_in_w, rel=SAME)
    with pytest.raises(SettingsError, match="the chain at every corner is the averaged one"):
        rs.simulate(full(), road, 1.0, control="constant:1000", electrical=el, fidelity="switched")
    with pytest.raises(SettingsError, match="x0= is not read by"):
        rs.simulate(full(), road, 1.0, x0=np.zeros(14), control="skyhook:2500")
