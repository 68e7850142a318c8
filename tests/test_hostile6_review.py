"""Sixth hostile pass, review (issue 21, helper H): this round's new behaviour probed as a new user would.

``--store corner|shared`` (the chain at every corner) and its refusal by every engine that does not read it; the
machine ratings (``P_rated``, ``T_rated``, ``omega_max_rated``); the c_t(f) law on a vehicle (the random road
only); the chain on a single road event (bump, pothole: the advice "run at least X s" followed once must pass,
for the quarter car at both fidelities and the vehicle, whose rear wheels meet the event later); the quarter car's
nonlinear path (friction, laws) on the corners' integrator; ``--output`` on the vehicle; the studies through
``rs.simulate``.

Each case is CLI arguments run in-process (typer's runner; usage errors through the console entry point, which
prints them on one line) and an expected outcome: exit 2 with exactly one stderr line holding a substring and no
traceback, or exit 0 with a checked value. Oracle of the runs: the energy ledger closes (conservation of energy,
``energy_relative_residual`` within the engine's bound).
"""

from __future__ import annotations

import json
import math
import re
import warnings

import pytest
from typer.testing import CliRunner

from cli_helpers import run_main
from regensus.cli import app
from regensus.errors import SettingsError
from regensus.harvesting.guards import AVERAGED_LEDGER_BOUND, SWITCHED_LEDGER_BOUND

runner = CliRunner()
CHAIN = ["simulate", "--preset", "generic_sedan_chain", "--fidelity", "averaged", "--control", "constant:1000"]
RIG = ["simulate", "--preset", "li2019_rig", "--fidelity", "averaged", "--control", "constant:1000"]
RIG_SW = ["simulate", "--preset", "li2019_rig", "--fidelity", "switched", "--control", "constant:1000"]
ISO = ["--road", "iso:C:20:1"]
#: the nonlinear quarter car's ledger closes to round-off of the compiled integrator (measured 1e-9 .. 1e-10
#: on li2019_car, 2 s); 1e-6 leaves three decades and still fails an unclosed ledger (a dropped term is > 1e-3)
NONLINEAR_LEDGER = 1e-6
ADVICE = re.compile(r"run at least ([0-9.e+]+) s")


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


# ============================================================================ refusals in the command
REFUSALS = [
    # --store's values: named as the CLI spells it
    *[
        (f"store-{v or 'empty'}", [*CHAIN, *ISO, "-t", "2", "--store", v], "--store must be corner")
        for v in ("bogus", "", "SHARED", "1", "corner ")
    ],
    # --store on every engine that does not read it
    ("store-rig-averaged", [*RIG, "--road", "sine:0.01:2", "-t", "1", "--store", "corner"], "--store is not read"),
    ("store-rig-switched", [*RIG_SW, "--road", "sine:0.01:2", "-t", "1", "--store", "shared"], "--store is not read"),
    (
        "store-qc-linear",
        ["simulate", "--preset", "li2019_car", "--road", "sine:0.01:2", "-t", "1", "--store", "corner"],
        "--store is not read",
    ),
    (
        "store-qc-friction",
        [
            "simulate",
            "--preset",
            "li2019_car",
            "--set",
            "F_c=20",
            "--road",
            "sine:0.01:2",
            "-t",
            "1",
            "--store",
            "corner",
        ],
        "--store is not read",
    ),
    (
        "store-qc-law",
        [
            "simulate",
            "--preset",
            "li2019_car",
            "--control",
            "skyhook:2500",
            "--road",
            "sine:0.01:2",
            "-t",
            "1",
            "--store",
            "shared",
        ],
        "--store is not read",
    ),
    (
        "store-vehicle-linear",
        ["simulate", "--preset", "generic_sedan", *ISO, "-t", "1", "--store", "shared"],
        "--store is not read",
    ),
    (
        "store-vehicle-law",
        ["simulate", "--preset", "generic_sedan", "--control", "skyhook:2500", *ISO, "-t", "1", "--store", "shared"],
        "--store is not read",
    ),
    (
        "store-chain-preset-no-control",
        ["simulate", "--preset", "generic_sedan_chain", *ISO, "-t", "1", "--store", "shared"],
        "--store is not read",
    ),
    (
        "store-chain-switched",
        [
            "simulate",
            "--preset",
            "generic_sedan_chain",
            "--fidelity",
            "switched",
            "--control",
            "constant:1000",
            *ISO,
            "-t",
            "1",
            "--store",
            "shared",
        ],
        "averaged",
    ),
    # the ratings on the quarter car's chain (li2019_rig sets none: they are given here)
    *[
        (f"rating-rig-{n}-{v}", [*RIG, *ISO, "-t", "2", "--set", f"{n}={v}"], sub)
        for n, v, sub in (
            ("P_rated", "-1", "is invalid"),
            ("P_rated", "nan", "finite number"),
            ("P_rated", "0", "is invalid"),
            ("T_rated", "abc", "must be a number"),
            ("T_rated", "inf", "finite number"),
            ("omega_max_rated", "0", "is invalid"),
            ("omega_max_rated", "-5", "is invalid"),
            ("P_rated", "", "P_rated"),
        )
    ],
    (
        "rating-no-chain-qc",
        ["simulate", "--preset", "li2019_car", *ISO, "-t", "1", "--set", "T_rated=1"],
        "electrical-chain parameter",
    ),
    # c_t(f) on a vehicle: the random road only
    (
        "ct-law-simulate",
        ["simulate", "--preset", "generic_sedan", "--set", "c_t_f=law", *ISO, "-t", "1"],
        "random road only",
    ),
    ("ct-law-modes", ["modes", "--preset", "generic_sedan", "--set", "c_t_f=law"], "random road only"),
    ("ct-law-modes-rear", ["modes", "--preset", "generic_sedan", "--set", "c_t_r=law"], "random road only"),
    ("ct-law-chain", [*CHAIN, "--set", "c_t_f=law", *ISO, "-t", "1"], "constant c_t"),
    (
        "ct-alpha-constant-axle",
        ["random", "--preset", "generic_sedan", "--set", "c_t_alpha_f=0.001", "-c", "C", "-u", "20"],
        "c_t_alpha_f",
    ),
    (
        "ct-beta-other-axle",
        [
            "random",
            "--preset",
            "generic_sedan",
            "--set",
            "c_t_f=law",
            "--set",
            "c_t_beta_r=0.01",
            "-c",
            "C",
            "-u",
            "20",
        ],
        "c_t_beta_r",
    ),
    ("ct-lawx", ["random", "--preset", "generic_sedan", "--set", "c_t_f=lawx", "-c", "C", "-u", "20"], "c_t_f"),
    ("ct-nan", ["random", "--preset", "generic_sedan", "--set", "c_t_f=nan", "-c", "C", "-u", "20"], "c_t_f"),
    # road-event syntax
    ("bump-start-nan", [*RIG, "--road", "bump:0.02:0.5:10:nan", "-t", "1"], "finite"),
    ("bump-length-0", [*RIG, "--road", "bump:0.02:0:10", "-t", "1"], "length must be > 0"),
    ("bump-speed-0", [*RIG, "--road", "bump:0.02:0.5:0", "-t", "1"], "speed must be > 0"),
    ("bump-height-inf", [*RIG, "--road", "bump:inf:0.5:10", "-t", "1"], "finite"),
    (
        "bump-huge",
        ["simulate", "--preset", "li2019_car", "--set", "F_c=20", "--road", "bump:1e6:0.5:10", "-t", "1"],
        "must be <= 10 m",
    ),
    ("pothole-negative", [*RIG, "--road", "pothole:-0.02:0.5:10", "-t", "1"], "DEPTH must be > 0"),
    ("bump-too-many", [*CHAIN, "--road", "bump:0.02:0.5:10:0:1", "-t", "1"], "bump"),
    # the quarter car's nonlinear path: friction and laws
    *[
        (
            f"fc-{v}",
            ["simulate", "--preset", "li2019_car", "--set", f"F_c={v}", "--road", "bump:0.02:0.5:10", "-t", "1"],
            sub,
        )
        for v, sub in (
            ("nan", "finite"),
            ("-5", "is invalid"),
            ("inf", "finite"),
            ("1e12", "is invalid"),
            ("x", "must be a number"),
        )
    ],
    *[
        (f"law-{c}", ["simulate", "--preset", "li2019_car", "--control", c, *ISO, "-t", "1"], sub)
        for c, sub in (
            ("skyhook:nan", "skyhook gain"),
            ("skyhook:-1", "skyhook gain"),
            ("skyhook:1e30", "skyhook gain"),
            ("skyhok:2500", "skyhok"),
            ("groundhook:", "groundhook"),
        )
    ],
    # the studies through rs.simulate: options validated as before
    (
        "study-vehicle-ct-law",
        ["study", "vehicle", "--preset", "generic_sedan", "--set", "c_t_f=law"],
        "random road only",
    ),
    ("study-vehicle-bad-set", ["study", "vehicle", "--preset", "generic_sedan", "--set", "m_s=-1"], "m_s"),
    (
        "study-vehicle-rating-bad",
        ["study", "vehicle", "--preset", "generic_sedan_chain", "--set", "P_rated=-1"],
        "P_rated",
    ),
    ("study-vehicle-quarter-car", ["study", "vehicle", "--preset", "li2019_car"], "not a vehicle"),
    ("study-laws-c-min", ["study", "laws", "--laws", "skyhook:2500", "-t", "2", "--c-min", "-1"], "c_min"),
    (
        "study-laws-converter",
        ["study", "laws", "--laws", "skyhook:2500", "-t", "2", "--converter", "bogus"],
        "--converter must be",
    ),
    ("study-laws-law", ["study", "laws", "--laws", "skyhok:2500", "-t", "2"], "skyhok"),
    ("study-laws-duration-nan", ["study", "laws", "--laws", "skyhook:2500", "-t", "nan"], "duration"),
    (
        "study-laws-vehicle",
        ["study", "laws", "--laws", "skyhook:2500", "-p", "generic_sedan", "-t", "2"],
        "is a vehicle",
    ),
    ("study-rig-fidelity", ["study", "rig-efficiency", "--fidelity", "bogus"], "--fidelity must be switched"),
    ("study-rig-duration-0", ["study", "rig-efficiency", "-t", "0"], "duration"),
    ("study-rig-rating", ["study", "rig-efficiency", "--set", "P_rated=-1"], "P_rated"),
    ("study-rig-no-chain", ["study", "rig-efficiency", "-p", "li2019_car"], "no electrical chain"),
    (
        "simulate-fidelity-bogus",
        [
            "simulate",
            "--preset",
            "li2019_rig",
            "--control",
            "constant:1000",
            "--fidelity",
            "bogus",
            "--road",
            "sine:0.01:2",
            "-t",
            "1",
        ],
        "--fidelity must be switched",
    ),
    (
        "simulate-fidelity-empty",
        [
            "simulate",
            "--preset",
            "li2019_rig",
            "--control",
            "constant:1000",
            "--fidelity",
            "",
            "--road",
            "sine:0.01:2",
            "-t",
            "1",
        ],
        "--fidelity must be switched",
    ),
]


@pytest.mark.parametrize("args, sub", [c[1:] for c in REFUSALS], ids=[c[0] for c in REFUSALS])
def test_refusals(args, sub):
    _refused(args, sub)


# ============================================================================ usage errors: one line at the console
USAGE = [
    ("modes-store", ["modes", "--preset", "generic_sedan_chain", "--store", "shared"], "--store"),
    ("random-store", ["random", "--preset", "generic_sedan_chain", "--store", "shared"], "--store"),
    ("study-vehicle-store", ["study", "vehicle", "--preset", "generic_sedan_chain", "--store", "shared"], "--store"),
    ("study-laws-store", ["study", "laws", "--store", "shared"], "--store"),
    ("study-rig-store", ["study", "rig-efficiency", "--store", "shared"], "--store"),
    ("fmu-store", ["fmu", "export", "--preset", "generic_sedan_chain", "--store", "shared"], "--store"),
    ("route-store", ["route", "x.toml", "--preset", "generic_sedan_chain", "--store", "shared"], "--store"),
    ("route-fidelity", ["route", "x.toml", "--preset", "generic_sedan_chain", "--fidelity", "averaged"], "--fidelity"),
    (
        "drive-extra-arg",
        [
            "simulate",
            "--preset",
            "generic_sedan_chain",
            "--drive",
            "--fidelity",
            "averaged",
            "-t",
            "1",
            "--store",
            "shared",
        ],
        "error",
    ),
]


@pytest.mark.parametrize("args, sub", [c[1:] for c in USAGE], ids=[c[0] for c in USAGE])
def test_usage_errors_one_line(args, sub):
    code, _, err = run_main(args)
    lines = [ln for ln in err.strip().splitlines() if ln]
    assert code == 2 and len(lines) == 1 and "Traceback" not in err, err
    assert sub in lines[0], lines[0]


# ============================================================================ --store runs
def test_store_shared_and_corner_close_their_ledgers():
    """Both stores close the vehicle's ledger within the averaged bound; one battery shared loses more in its
    R_bat than four (the corners' currents add in one resistance: i²R grows faster than the sum), so less reaches
    the stores' open-circuit voltage for the same road (measured 234 W against 253 W, ISO C 20 m/s)."""
    shared, _ = _ok([*CHAIN, *ISO, "-t", "8", "--store", "shared"])
    corner, _ = _ok([*CHAIN, *ISO, "-t", "8", "--store", "corner"])
    default, _ = _ok([*CHAIN, *ISO, "-t", "8"])
    for d in (shared, corner):
        assert d["energy_relative_residual"] < AVERAGED_LEDGER_BOUND
    assert shared["power_stored_w"] < corner["power_stored_w"]
    # same road, same machines: the generators' power differs only through the store's voltage (within 10 %)
    assert shared["power_in_w"] == pytest.approx(corner["power_in_w"], rel=0.1)
    assert default["power_stored_w"] == pytest.approx(corner["power_stored_w"], rel=1e-12)  # corner is the default


def test_store_shared_half_car():
    d, _ = _ok([*CHAIN, "--model", "half", *ISO, "-t", "8", "--store", "shared"])
    assert d["energy_relative_residual"] < AVERAGED_LEDGER_BOUND and d["power_stored_w"] > 0


def test_store_api_names_the_keyword():
    import regensus as rs
    from regensus.harvesting.corners_chain import simulate_vehicle_chain
    from regensus.mechanics.vehicle import Vehicle
    from regensus.roads.two_track import TwoTrackISORoad

    v = Vehicle.from_preset("generic_sedan_chain")
    road = TwoTrackISORoad("C", 20.0, seed=1)
    with pytest.raises(SettingsError, match="store= must be corner"):
        rs.simulate(v, road, 2.0, control="constant:1000", fidelity="averaged", store="bogus")
    with pytest.raises(SettingsError, match="store"):
        simulate_vehicle_chain(v, road, 2.0, control="constant:1000", store="bogus")


def _route(tmp_path):
    f = tmp_path / "r.toml"
    f.write_text('[[segment]]\nroad_class = "C"\nspeed_m_s = 20.0\nlength_m = 200.0\n')
    return str(f)


def test_route_chain_preset_runs_and_refuses(tmp_path):
    """The route on generic_sedan_chain (through rs.simulate): it runs, and a bad rating or a c_t(f) law on a chain
    is refused in one line, as on simulate."""
    r = _route(tmp_path)
    d, _ = _ok(["route", r, "--preset", "generic_sedan_chain"])
    assert json.dumps(d).lower().count("nan") == 0
    _refused(["route", r, "--preset", "generic_sedan_chain", "--set", "P_rated=-1"], "P_rated")
    _refused(["route", r, "--preset", "generic_sedan_chain", "--set", "c_t_f=law"], "constant c_t")


@pytest.mark.xfail(
    strict=True,
    reason="skyhook on the quarter car's chain, ISO C: the slowest time constant is "
    "measured from the damping achieved and grows with the run (4 s -> 34 s advice, 34 s -> 73 s): "
    "the advice is not reachable in one step",
)
def test_law_random_road_advice_followed_once_passes():
    args = ["simulate", "--preset", "li2019_rig", "--fidelity", "averaged", "--control", "skyhook:2500", *ISO]
    t1 = _advice([*args, "-t", "4"])
    _ok([*args, "-t", t1])


# ============================================================================ ratings
def test_rating_quarter_car_chain_p_rated_warns():
    d, err = _ok([*RIG, *ISO, "-t", "8", "--set", "P_rated=10"])
    w = [x for x in d["warnings"] if "beyond its rating" in x]
    assert len(w) == 1 and "P_rated = 10 W" in w[0] and "at corner" not in w[0]
    # the warning's own number: the mean generator power is the run's power_in_w (3 significant figures)
    m = re.search(r"mean generator power ([0-9.]+) W", w[0])
    assert m and float(m.group(1)) == pytest.approx(d["power_in_w"], rel=5e-3)
    assert err.count("warning:") >= 1


def test_rating_class_a_silent_class_d_per_corner():
    a, _ = _ok([*CHAIN, "--road", "iso:A:30:1", "-t", "8"])
    assert not [x for x in a["warnings"] if "beyond its rating" in x]
    d, _ = _ok([*CHAIN, "--road", "iso:D:30:1", "-t", "8"])
    w = [x for x in d["warnings"] if "beyond its rating" in x]
    assert sorted(c for c in ("fl", "fr", "rl", "rr") for x in w if f"at corner {c} " in x) == ["fl", "fr", "rl", "rr"]


# ============================================================================ c_t(f) on the vehicle's random road
@pytest.mark.parametrize(
    "extra",
    [
        ["--set", "c_t_f=law"],
        ["--set", "c_t_r=law"],
        ["--set", "c_t_f=law", "--set", "c_t_alpha_f=0.001"],
        ["--set", "c_t_r=law", "--set", "c_t_beta_r=0.01"],
    ],
    ids=["front", "rear", "alpha-f", "beta-r"],
)
def test_ct_law_random_runs(extra):
    d, _ = _ok(["random", "--preset", "generic_sedan", *extra, "-c", "C", "-u", "20"])
    flat = json.dumps(d)
    assert "nan" not in flat.lower() and "inf" not in flat.lower().replace("info", "")


# ============================================================================ the chain on a single road event
def _advice(args):
    res = runner.invoke(app, [*args, "--json"])
    assert res.exit_code == 3, res.output
    m = ADVICE.search(res.stderr)
    assert m, res.stderr
    return m.group(1)


EVENTS = [
    # base args, road, first duration, ledger bound
    pytest.param(RIG, "bump:0.02:0.5:10:0.9", "1", AVERAGED_LEDGER_BOUND, id="rig-bump-late"),
    pytest.param(RIG, "bump:0.02:0.5:0.5", "1", AVERAGED_LEDGER_BOUND, id="rig-bump-slow"),
    pytest.param(RIG, "bump:0.02:0.5:0.5", "0.5", AVERAGED_LEDGER_BOUND, id="rig-bump-mid"),
    pytest.param(RIG, "bump:0.02:0.5:10:2", "1", AVERAGED_LEDGER_BOUND, id="rig-bump-after-run"),
    pytest.param(RIG_SW, "bump:0.02:0.5:10:0.9", "1", SWITCHED_LEDGER_BOUND, id="rig-sw-bump-late"),
    pytest.param(CHAIN, "bump:0.02:0.5:10", "1", AVERAGED_LEDGER_BOUND, id="car-bump"),
    pytest.param(CHAIN, "pothole:0.02:0.5:10", "1", AVERAGED_LEDGER_BOUND, id="car-pothole"),
    pytest.param(CHAIN, "bump:0.02:0.5:1", "1", AVERAGED_LEDGER_BOUND, id="car-bump-1ms"),
    pytest.param(CHAIN, "bump:0.02:0.5:3", "1.5", AVERAGED_LEDGER_BOUND, id="car-bump-3ms"),
    pytest.param(CHAIN, "bump:0.02:0.5:10:0.95", "1", AVERAGED_LEDGER_BOUND, id="car-bump-late"),
    pytest.param(CHAIN, "bump:0.02:0.5:10:2", "1", AVERAGED_LEDGER_BOUND, id="car-bump-after-run"),
    pytest.param(CHAIN, "bump:0.02:0.5:10", "0.2", AVERAGED_LEDGER_BOUND, id="car-bump-short-run"),
    pytest.param([*CHAIN, "--model", "half"], "bump:0.02:0.5:10", "1", AVERAGED_LEDGER_BOUND, id="half-car-bump"),
    pytest.param([*CHAIN, "--store", "shared"], "bump:0.02:0.5:10", "1", AVERAGED_LEDGER_BOUND, id="car-shared-bump"),
    pytest.param(
        RIG,
        "bump:0.02:0.5:0.01",
        "1",
        AVERAGED_LEDGER_BOUND,
        marks=pytest.mark.xfail(
            strict=True,
            reason="a bump crossed at 0.01 m/s: the generator never conducts, the "
            "achieved damping (the decay's time constant) is measured ~0 and grows with the run "
            "(1 s -> 180 s -> 3.2e6 s advice): the advice is not reachable",
        ),
        id="rig-bump-crawl",
    ),
    pytest.param(
        RIG,
        "bump:0.02:5:1",
        "2",
        AVERAGED_LEDGER_BOUND,
        marks=pytest.mark.xfail(
            strict=True,
            reason="a 5 m bump at 1 m/s: quasi-static, the achieved damping after "
            "the event is ~0 (tau 3e3 s at 6 s): the advice grows without bound",
        ),
        id="rig-bump-quasistatic",
    ),
]


@pytest.mark.parametrize("base, road, t0, bound", EVENTS)
def test_event_advice_followed_once_passes(base, road, t0, bound):
    """The refusal's advice (a run of X s) followed once passes, and its ledger closes (conservation of energy,
    within the fidelity's bound)."""
    args = [*base, "--road", road]
    t1 = _advice([*args, "-t", t0])
    d, _ = _ok([*args, "-t", t1])
    assert d["energy_relative_residual"] < bound
    assert d["power_stored_w"] >= 0.0


def test_event_pothole_mirrors_bump_on_the_quarter_car():
    """A pothole of depth h is the bump of height -h: the chain's energies on a symmetric linear quarter car of
    a raised-cosine event are the same to the averaged ledger's bound (the rectifier takes |EMF|)."""
    b, _ = _ok([*RIG, "--road", "bump:0.02:0.5:10", "-t", "1"])
    p, _ = _ok([*RIG, "--road", "pothole:0.02:0.5:10", "-t", "1"])
    assert p["power_stored_w"] == pytest.approx(b["power_stored_w"], rel=1e-3)


@pytest.mark.parametrize(
    "base, road",
    [(RIG, "bump:0.02:0.5:10:-1"), (RIG_SW, "pothole:0.02:0.5:10:-1"), (CHAIN, "bump:0.02:0.5:10:-1")],
    ids=["rig-averaged", "rig-switched", "vehicle"],
)
def test_event_before_the_run_is_refused_as_input(base, road):
    """A bump over under every wheel before t = 0 (the rear's end is the front's + L/u = -0.95 + 0.27 s at 10 m/s)
    leaves a level road: refused as input (before: exit 3, 'never decays (no damping): add damping')."""
    _refused([*base, "--road", road, "-t", "1"], "before the run starts")


@pytest.mark.xfail(
    strict=True,
    reason="the front corners' event is over at t = 0, the rear's is not: the front chains "
    "see only the body's pitch, their achieved damping is measured ~0 (generator below the bridge's "
    "threshold) and the decay's time constant 117 s asks for a 480 s run: each corner's decay should "
    "start at the last wheel's end, at the damping the vehicle achieves",
)
def test_event_behind_the_front_axle_only_still_runs():
    """The front wheels' event is over at t = 0 but the rear's is not (-0.2 + 0.05 + 0.27 s > 0): the run is read."""
    d, _ = _ok([*CHAIN, "--road", "bump:0.02:0.5:10:-0.2", "-t", "4"])
    assert d["energy_relative_residual"] < AVERAGED_LEDGER_BOUND and d["corners"]["rl"]["power_in_w"] > 0


# ============================================================================ the quarter car's nonlinear path
@pytest.mark.parametrize(
    "extra, road",
    [
        (["--set", "F_c=20"], "bump:0.02:0.5:10"),
        (["--set", "F_c=20"], "pothole:0.02:0.5:10"),
        (["--control", "skyhook:2500"], "bump:0.02:0.5:10"),
        (["--control", "skyhook:2500"], "iso:C:20:1"),
        (["--control", "groundhook:2500"], "iso:C:20:1"),
        (["--set", "F_c=20", "--control", "skyhook:2500"], "iso:C:20:1"),
        (["--set", "F_c=1e5"], "sine:0.01:2"),
        (["--set", "F_c=0"], "sine:0.01:2"),
    ],
    ids=[
        "friction-bump",
        "friction-pothole",
        "skyhook-bump",
        "skyhook-iso",
        "groundhook-iso",
        "friction-skyhook",
        "friction-max",
        "friction-zero",
    ],
)
def test_quarter_car_nonlinear_ledger_closes(extra, road):
    d, _ = _ok(["simulate", "--preset", "li2019_car", *extra, "--road", road, "-t", "2"])
    e = d["energy"]
    assert e["relative_residual"] < NONLINEAR_LEDGER
    assert math.isfinite(d["body_acceleration_rms"]) and d["body_acceleration_rms"] > 0
    if "F_c=20" in extra:
        assert e["dissipated_friction_j"] > 0.0


# ============================================================================ --output on the vehicle
@pytest.mark.parametrize("model, corners", [("half", ["f", "r"]), ("full", ["fl", "fr", "rl", "rr"])])
def test_vehicle_output_dir(tmp_path, model, corners):
    """The arrays formed in one pass, with c_t != 0: the figure files and the CSV, whose columns agree with one
    another: the tire deflection is road - z_u exactly (same samples; 1e-12 m), and the body's heave velocity is
    the derivative of its heave (central differences on the 1 ms grid: an error of order dt^2 times the third
    derivative, measured 0.47 % of the velocity's RMS; 2 % bound)."""
    import numpy as np
    import pandas as pd

    out = tmp_path / model
    res = runner.invoke(
        app,
        [
            "simulate",
            "--preset",
            "generic_sedan",
            "--model",
            model,
            "--set",
            "c_t_f=50",
            *ISO,
            "-t",
            "1",
            "--output",
            str(out),
            "--format",
            "csv",
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output
    assert {p.name for p in out.iterdir()} >= {"simulation.csv", "simulation.png", "simulation.svg"}
    d = pd.read_csv(out / "simulation.csv")
    assert len(d) == 1001 and np.all(np.isfinite(d.to_numpy()))
    for c in corners:
        for col in (f"road_{c}_m", f"z_u_{c}_m", f"tire_deflection_{c}_m", f"tire_load_{c}_n", f"damper_force_{c}_n"):
            assert col in d.columns, col
        err = np.max(np.abs(d[f"tire_deflection_{c}_m"] - (d[f"road_{c}_m"] - d[f"z_u_{c}_m"])))
        assert err < 1e-12, (c, err)
    t, z, v = d["time_s"].to_numpy(), d["z_m"].to_numpy(), d["v_z_m_s"].to_numpy()
    assert np.max(np.abs(np.gradient(z, t) - v)) < 0.02 * np.sqrt(np.mean(v**2))
