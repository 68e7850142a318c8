"""Sixth hostile pass (issue 21, helper R): the chain at every corner with its DC side implicit (``circuit``), and
the machine's ratings (``P_rated``, ``T_rated``, ``omega_max_rated``) through the CLI, ``rs.simulate`` and the API.

Each CLI case is arguments run in-process with typer's runner and an expected outcome: exit 0 with a checked
value (the rating warnings counted and named, each against the record's own numbers), or exit 2 with exactly one
stderr line holding a substring and no traceback. Each API case is a call and its outcome: a one-line refusal of
the named type, or a run whose ledger closes within the chain's bound (conservation of energy) and whose result
is compared with the explicit rule (the converged reference) where that is the oracle.
"""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest
from pydantic import ValidationError
from typer.testing import CliRunner

from regensus.cli import app
from regensus.errors import ParameterError, ResultCheckError, SettingsError
from regensus.harvesting.corners_chain import simulate_vehicle_chain
from regensus.harvesting.guards import AVERAGED_LEDGER_BOUND
from regensus.mechanics.quarter_car import QuarterCar
from regensus.mechanics.vehicle import Vehicle
from regensus.parameters.electrical import ElectricalParameters
from regensus.parameters.presets import electrical_parameters
from regensus.roads.deterministic import Sine
from regensus.roads.two_track import TwoTrackISORoad


@pytest.fixture(autouse=True)
def _implicit_enabled(monkeypatch):
    """The implicit DC side is refused to users (corners_chain.IMPLICIT_CIRCUIT_VALIDATED, theory §3.6); this pass
    keeps probing its numerics."""
    from regensus.harvesting import corners_chain

    monkeypatch.setattr(corners_chain, "IMPLICIT_CIRCUIT_VALIDATED", True)


runner = CliRunner()
EL = electrical_parameters("li2019_rig")
SINE = Sine(0.01, 2.0)
CHAIN = [
    "simulate",
    "--preset",
    "generic_sedan_chain",
    "--tracks",
    "isotropic",
    "--control",
    "constant:1000",
    "--fidelity",
    "averaged",
]
RATING = "beyond its rating"


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def _refused(args, sub):
    res = runner.invoke(app, args)
    lines = [ln for ln in res.stderr.strip().splitlines() if ln]
    assert res.exit_code == 2, res.output
    assert len(lines) == 1 and "Traceback" not in res.output, res.stderr
    assert sub in lines[0], lines[0]


def _ok(args):
    res = runner.invoke(app, [*args, "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout), res.stderr


# ============================================================================ CLI refusals
CLI_REFUSALS = [
    # (id, args, substring)
    *[
        (f"{name}-{tag}", [*CHAIN, "--road", "iso:C:20:1", "--duration", "2", "--set", f"{name}={value}"], sub)
        for name in ("P_rated", "T_rated", "omega_max_rated")
        for tag, value, sub in (
            ("negative", "-1", "is invalid"),
            ("zero", "0", "is invalid"),
            ("nan", "nan", "finite number"),
            ("inf", "inf", "finite number"),
            ("text", "abc", "must be a number"),
            ("huge", "1e99", "is invalid"),
        )
    ],
    *[
        (
            f"{name}-no-chain",
            [
                "simulate",
                "--preset",
                "generic_sedan_emd",
                "--road",
                "iso:C:20:1",
                "--duration",
                "2",
                "--set",
                f"{name}=400",
            ],
            "electrical-chain parameter",
        )
        for name in ("P_rated", "T_rated", "omega_max_rated")
    ],
    (
        "rating-linear-quarter-car",
        ["simulate", "--preset", "li2019_car", "--road", "iso:C:20:1", "--duration", "2", "--set", "P_rated=400"],
        "electrical-chain parameter",
    ),
    (
        "rating-unknown-corner-suffix",
        [*CHAIN, "--road", "iso:C:20:1", "--duration", "2", "--set", "P_rated_x=400"],
        "P_rated_x",
    ),
]


@pytest.mark.parametrize("args, sub", [c[1:] for c in CLI_REFUSALS], ids=[c[0] for c in CLI_REFUSALS])
def test_cli_refusals(args, sub):
    _refused(args, sub)


# ============================================================================ CLI runs: the rating warning
def _rating_lines(d, stderr):
    w = [x for x in d["warnings"] if RATING in x]
    assert len([ln for ln in stderr.splitlines() if ln.startswith("warning:") and RATING in ln]) == len(w)
    return w


@pytest.mark.parametrize("road", ["iso:D:20:1", "iso:D:30:1"])
def test_cli_class_d_warns_once_per_corner(road):
    d, err = _ok([*CHAIN, "--road", road, "--duration", "8"])
    w = _rating_lines(d, err)
    assert len(w) == 4
    for c in ("fl", "fr", "rl", "rr"):
        assert sum(f"at corner {c} " in x for x in w) == 1
    assert all("omega_max_rated = 628 rad/s" in x or "T_rated = 1.27 N·m" in x for x in w)


@pytest.mark.parametrize("road", ["iso:A:20:1", "iso:A:30:1", "iso:B:20:1", "iso:C:20:1"])
def test_cli_gentle_roads_do_not_warn(road):
    d, err = _ok([*CHAIN, "--road", road, "--duration", "8"])
    assert _rating_lines(d, err) == []
    assert d["power_stored_w"] > 0


def test_cli_raised_speed_rating_leaves_the_torque_warning():
    d, err = _ok([*CHAIN, "--road", "iso:D:30:1", "--duration", "8", "--set", "omega_max_rated=1e5"])
    w = _rating_lines(d, err)
    assert len(w) == 4 and not any("peak rotor speed" in x for x in w) and all("T_rated" in x for x in w)


def test_cli_all_ratings_raised_silence_the_warning():
    d, err = _ok(
        [
            *CHAIN,
            "--road",
            "iso:D:30:1",
            "--duration",
            "8",
            "--set",
            "omega_max_rated=1e5",
            "--set",
            "T_rated=1e4",
            "--set",
            "P_rated=1e6",
        ]
    )
    assert _rating_lines(d, err) == []


def test_cli_per_axle_rating():
    """``T_rated`` is an electrical name: it reaches every corner's chain (no _f/_r), as the other chain names."""
    d, err = _ok(
        [*CHAIN, "--road", "iso:D:30:1", "--duration", "8", "--set", "omega_max_rated=1e5", "--set", "T_rated=1e4"]
    )
    w = _rating_lines(d, err)
    assert len(w) == 4 and all("mean generator power" in x and "P_rated = 400 W" in x for x in w)


def test_cli_quarter_car_chain_warns_without_a_corner():
    d, err = _ok(
        [
            "simulate",
            "--preset",
            "li2019_rig",
            "--road",
            "iso:C:20:1",
            "--duration",
            "10",
            "--control",
            "constant:1000",
            "--fidelity",
            "averaged",
            "--set",
            "omega_max_rated=10",
        ]
    )
    w = _rating_lines(d, err)
    assert len(w) == 1 and "at corner" not in w[0] and "omega_max_rated = 10 rad/s" in w[0]


def test_quarter_car_switched_reads_the_ratings_too():
    from regensus.harvesting.chain import simulate_harvester
    from regensus.harvesting.references import ConstantDamping

    el = EL.model_copy(update={"T_rated": 0.01})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        simulate_harvester(
            QuarterCar.from_preset("li2019_rig"), el, SINE, ConstantDamping(1000.0), 0.3, fidelity="switched"
        )
    w = [str(x.message) for x in caught if RATING in str(x.message)]
    assert len(w) == 1 and "RMS torque" in w[0] and "T_rated = 0.01 N·m" in w[0]


def test_cli_presets_lists_the_ratings():
    res = runner.invoke(app, ["presets", "generic_sedan_chain"])
    assert res.exit_code == 0, res.output
    for name in ("P_rated", "T_rated", "omega_max_rated"):
        assert name in res.stdout


def test_rs_simulate_carries_the_rating_warnings():
    import regensus as rs

    v = Vehicle.from_preset("generic_sedan_chain")
    r = rs.simulate(v, TwoTrackISORoad("D", 30.0, seed=1), 8.0, control="constant:1000", fidelity="averaged")
    assert sum(RATING in w for w in r.warnings) == 4


# ============================================================================ API: the circuit option
def _run(vehicle=None, road=SINE, duration=0.3, **kw):
    kw.setdefault("control", "constant:1000")
    kw.setdefault("circuit", "implicit")
    v = Vehicle.from_preset("generic_sedan_chain") if vehicle is None else vehicle
    return simulate_vehicle_chain(v, road, duration, **kw)


API_REFUSALS = [
    *[
        (f"circuit-{i}", dict(circuit=bad), "circuit must be 'implicit' or 'explicit'")
        for i, bad in enumerate(("Implicit", "", None, 1, True, "implicit ", ["implicit"], "stiff"))
    ],
    ("explicit-long-step", dict(circuit="explicit", step_s=2e-4), "too fast for the averaged step"),
    ("step-too-long", dict(step_s=2.5e-3), "between 1 µs and 2 ms"),
    ("step-nan", dict(step_s=math.nan), "between 1 µs and 2 ms"),
    ("step-negative", dict(step_s=-2e-4), "between 1 µs and 2 ms"),
    ("step-str", dict(step_s="2e-4"), "must be a number"),
]


@pytest.mark.parametrize("kw, sub", [c[1:] for c in API_REFUSALS], ids=[c[0] for c in API_REFUSALS])
def test_api_refusals(kw, sub):
    with pytest.raises(SettingsError, match=None) as e:
        _run(**kw)
    assert sub in str(e.value) and "\n" not in str(e.value)


@pytest.mark.parametrize(
    "name, value", [("P_rated", -1.0), ("T_rated", math.inf), ("omega_max_rated", 0.0), ("P_rated", "many")]
)
def test_api_rating_validation(name, value):
    with pytest.raises((ValidationError, ParameterError)):
        ElectricalParameters(**{**EL.model_dump(exclude_none=True), name: value})


def _closes(r):
    assert 0.0 <= r.ledger["relative_residual"] < AVERAGED_LEDGER_BOUND
    for c in r.corners.values():
        assert 0.0 <= c.ledger["relative_residual"] < AVERAGED_LEDGER_BOUND
    return r


API_RUNS = [
    # (id, call kwargs / vehicle factory): each run's ledgers close within the chain's bound
    ("implicit-shortest-step", lambda: _run(step_s=1e-6, duration=0.003)),
    ("half-car", lambda: _run(Vehicle.from_preset("generic_sedan_chain", "half"))),
    ("friction", lambda: _run(Vehicle.from_preset("generic_sedan_chain", F_c_f=20.0, F_c_r=20.0))),
    ("supercap", lambda: _run(electrical=EL.model_copy(update={"store": "supercap", "C_sc": 5.0, "V_oc": 12.0}))),
    ("i-max", lambda: _run(electrical=EL.model_copy(update={"I_max": 2.0}))),
    ("v-dc-max", lambda: _run(electrical=EL.model_copy(update={"V_dc_max": 30.0}))),
    ("duty-max-high", lambda: _run(electrical=EL.model_copy(update={"duty_max": 0.99}))),
    ("big-c-in", lambda: _run(electrical=EL.model_copy(update={"C_in": 1e-2}))),
    ("skyhook", lambda: _run(control="skyhook:2500")),
    (
        "per-corner-controls",
        lambda: _run(
            control={"fl": "constant:500", "fr": "constant:1500", "rl": "groundhook:800", "rr": "constant:1000"}
        ),
    ),
    ("one-corner", lambda: _run(QuarterCar.from_preset("li2019_rig"), electrical=EL)),
]


@pytest.mark.parametrize("make", [c[1] for c in API_RUNS], ids=[c[0] for c in API_RUNS])
def test_api_runs_close_their_ledgers(make):
    r = _closes(make())
    # the vehicle's stored energy is every EMD's (the per-corner sums, rounding only)
    assert r.energy_stored_j == pytest.approx(sum(r.corner_energy_stored_j().values()), rel=1e-12, abs=1e-12)
    assert math.isfinite(r.energy_stored_j)


@pytest.mark.parametrize("control", ["constant:1000", "skyhook:2500"])
def test_api_implicit_matches_the_explicit_rule(control):
    """One-corner vehicle on a 2 Hz sine, 1 s: stored energy within 1 % of the explicit rule at 5 µs (the bound of
    tests/test_corners_chain_implicit.py; under a law both run at 20 µs: measured ~1e-4)."""
    car = QuarterCar.from_preset("li2019_rig")
    a = simulate_vehicle_chain(car, SINE, 1.0, control=control, electrical=EL)
    b = simulate_vehicle_chain(car, SINE, 1.0, control=control, electrical=EL, circuit="explicit", step_s=5e-6)
    assert a.energy_stored_j == pytest.approx(b.energy_stored_j, rel=1e-2)


@pytest.mark.parametrize("step", [3e-4, 1e-3, 2e-3])
def test_api_long_implicit_step_is_refused(step):
    """A step the implicit DC side is stable at but does not resolve the L_s–C_in resonance with (h ω₀ > 0.6,
    guards.IMPLICIT_RESOLVE; 0.22 ms on li2019_rig): refused before the run in one line naming the longest step
    (without the rule the ledger missed 7.9e-3 at 0.3 ms, 6e-2 at 1 ms, 0.15 at 2 ms)."""
    with pytest.raises(SettingsError, match="too fast for the averaged step") as e:
        _run(step_s=step, duration=0.5)
    assert "\n" not in str(e.value) and "use step_s <=" in str(e.value)


def test_api_tiny_c_in_is_refused_or_closes():
    """C_in = 1 nF: the explicit rule needs sub-µs steps (refused); the implicit one runs at 0.2 ms. Its ledger
    closes, or the run is refused by its own check (exit 3) — never a silent wrong number."""
    el = EL.model_copy(update={"C_in": 1e-9})
    with pytest.raises(SettingsError):
        _run(electrical=el, circuit="explicit")
    try:
        r = _run(electrical=el)
    except ResultCheckError as e:
        assert "\n" not in str(e)
    else:
        _closes(r)


def test_api_fast_friction_shortens_the_implicit_step():
    """The mechanism's friction's rate (F_c/v_ε)/m_rel stays explicit: a sharp friction law shortens the step."""
    v = Vehicle.from_preset(
        "generic_sedan_chain", F_c_f=200.0, F_c_r=200.0, friction_smoothing_m_s_f=1e-4, friction_smoothing_m_s_r=1e-4
    )
    r = _closes(_run(v, duration=0.2))
    assert r.step_s < 2e-4
    assert np.isfinite(r.energy_stored_j)


def test_vehicle_study_reports_the_rating_warnings(tmp_path):
    """``regensus study vehicle`` on the chain preset at class D, 30 m/s: the four corners' rating warnings reach its
    JSON ``warnings``, its stderr and its HTML report."""
    args = ["study", "vehicle", "--preset", "generic_sedan_chain", "--classes", "D", "--speeds", "30"]
    d, err = _ok([*args, "--duration", "10", "--output", str(tmp_path / "o")])
    w = _rating_lines(d, err)
    assert len(w) == 4 and {c for c in ("fl", "fr", "rl", "rr") if any(f"at corner {c} " in x for x in w)} == {
        "fl",
        "fr",
        "rl",
        "rr",
    }
    assert RATING in (tmp_path / "o" / "report.html").read_text(encoding="utf-8")


# ============================================================================ --store
STORE_REFUSALS = [
    ("bogus", [*CHAIN, "--road", "iso:C:20:1", "--duration", "2", "--store", "bogus"], "--store must be corner or shared, got 'bogus'"),
    ("empty", [*CHAIN, "--road", "iso:C:20:1", "--duration", "2", "--store", ""], "--store must be corner or shared, got ''"),
    ("linear-car", ["simulate", "--preset", "generic_sedan", "--road", "iso:C:20:1", "--duration", "2", "--store",
                    "shared"], "--store is not read"),
    ("quarter-car", ["simulate", "--preset", "li2019_car", "--road", "iso:C:20:1", "--duration", "2", "--store",
                     "shared"], "--store is not read"),
    ("quarter-chain", ["simulate", "--preset", "li2019_rig", "--road", "iso:C:20:1", "--duration", "2", "--control",
                       "constant:1000", "--fidelity", "averaged", "--store", "shared"], "--store is not read"),
    ("supercap", [*CHAIN, "--road", "iso:C:20:1", "--duration", "2", "--store", "shared", "--set", "store=supercap"],
     "takes a battery"),
]  # fmt: skip


@pytest.mark.parametrize("args, sub", [c[1:] for c in STORE_REFUSALS], ids=[c[0] for c in STORE_REFUSALS])
def test_cli_store_refusals(args, sub):
    _refused(args, sub)


def test_cli_shared_store_stores_less_and_closes():
    """One battery for the four corners (R_bat carries their summed current): less reaches it than four batteries
    receive; the total and every corner's ledger close; per-corner input power still reported."""
    base = [*CHAIN, "--road", "iso:C:20:1", "--duration", "8"]
    sh, _ = _ok([*base, "--store", "shared"])
    co, _ = _ok([*base, "--store", "corner"])
    df, _ = _ok(base)
    assert df["power_stored_w"] == pytest.approx(co["power_stored_w"], rel=1e-12)  # corner is the default
    assert 0 < sh["power_stored_w"] < co["power_stored_w"]
    assert sh["power_in_w"] == pytest.approx(sum(c["power_in_w"] for c in sh["corners"].values()), rel=1e-12)
    assert sh["energy_relative_residual"] < 1e-3
    assert all(c["energy_relative_residual"] < 1e-3 for c in sh["corners"].values())
