"""Hostile pass of the linear half and full car's time path and of the c_t(f) law's names on a vehicle.

Two things changed: ``arrays=True`` (``simulate_vehicle_samples`` / ``simulate_vehicle``; what ``rs.simulate``
asks for when the caller forms the table, e.g. ``regensus simulate --output``) forms the states and outputs in
the run's one pass, and a c_t(f) law's coefficient (``c_t_alpha_<axle>``, ``c_t_beta_<axle>``) changed on an
axle whose tires have a constant ``c_t`` is refused by every vehicle command (the half and full car read the
constant only). Each case: exit 0 with a value checked against an oracle (the arrays formed on first access,
``scipy.signal.lsim``, the ledger), or exit 2 with one readable line naming the problem.
"""

from __future__ import annotations

import json
import warnings

import numpy as np
import pandas as pd
import pytest
import scipy.signal

import regensus as rs
import regensus.mechanics.vehicle_time as vt
from cli_helpers import run_error, run_json, runner
from regensus.cli import app
from regensus.errors import ParameterError, PlausibilityWarning, SettingsError
from regensus.mechanics.vehicle import Vehicle
from regensus.mechanics.vehicle_time import simulate_vehicle, simulate_vehicle_samples, static_equilibrium
from regensus.roads import ISO8608Road, Sine

S, E, C = "generic_sedan", "generic_sedan_emd", "generic_sedan_chain"
SINE = ["-r", "sine:2:0.01", "-t", "0.5"]
FS = 1000.0
LAW_MESSAGE = "c_t(f) law's coefficient"


@pytest.fixture(scope="module")
def route(tmp_path_factory):
    p = tmp_path_factory.mktemp("h6") / "route.toml"
    p.write_text('title = "t"\n[[segment]]\nroad_class = "C"\nspeed_m_s = 20\nlength_m = 400\n', encoding="utf-8")
    return p


def quiet(fn, *args, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlausibilityWarning)
        return fn(*args, **kw)


def rel(a, b) -> float:
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


# ----------------------------------------------------------------------------------- the c_t(f) law's names
REFUSED_LAW_NAMES = [  # (args, the name the line must give)
    (["simulate", "-p", S, *SINE, "--set", "c_t_alpha_f=1"], "c_t_alpha_f"),
    (["simulate", "-p", S, *SINE, "--set", "c_t_alpha_r=1"], "c_t_alpha_r"),
    (["simulate", "-p", S, *SINE, "--set", "c_t_beta_f=0.5"], "c_t_beta_f"),
    (["simulate", "-p", S, *SINE, "--set", "c_t_beta_r=-0.5"], "c_t_beta_r"),
    (["simulate", "-p", S, *SINE, "--model", "half", "--set", "c_t_alpha_f=1"], "c_t_alpha_f"),
    (["simulate", "-p", E, *SINE, "--control", "skyhook:2500", "--set", "c_t_alpha_r=5"], "c_t_alpha_r"),
    (["simulate", "-p", E, *SINE, "--set", "F_c_r=20", "--set", "c_t_beta_r=0.2"], "c_t_beta_r"),
    (
        ["simulate", "-p", C, "-r", "sine:2:0.01", "-t", "10", "--control", "constant:1000", "--set", "c_t_beta_f=0"],
        "c_t_beta_f",
    ),
    (["simulate", "-p", S, *SINE, "--set", "c_t_f=300", "--set", "c_t_alpha_f=1"], "c_t_f = 300"),
    (["modes", "-p", S, "--set", "c_t_alpha_r=10"], "c_t_alpha_r"),
    (["modes", "-p", E, "--model", "half", "--set", "c_t_beta_f=0.1"], "c_t_beta_f"),
    (["random", "-p", E, "-c", "C", "-u", "20", "--set", "c_t_alpha_f=1"], "c_t_alpha_f"),
    (["random", "-p", S, "-c", "B", "-u", "10", "--model", "half", "--set", "c_t_beta_r=0"], "c_t_beta_r"),
]


@pytest.mark.parametrize(
    "args, name", REFUSED_LAW_NAMES, ids=[" ".join(a[0][:4]) + f" #{i}" for i, a in enumerate(REFUSED_LAW_NAMES)]
)
def test_law_coefficient_on_a_constant_tire_is_refused(args, name):
    line = run_error(*args)
    assert LAW_MESSAGE in line and name in line and "drop " in line, line


def test_law_coefficient_refused_on_a_route(route):
    line = run_error("route", str(route), "-p", E, "--set", "c_t_alpha_f=1")
    assert LAW_MESSAGE in line and "c_t_alpha_f" in line


def test_law_coefficient_refused_on_the_chain_route(route):
    line = run_error("route", str(route), "-p", C, "--set", "c_t_beta_r=0.5")
    assert LAW_MESSAGE in line and "c_t_beta_r" in line


def test_law_coefficient_refused_by_fmu_export(tmp_path):
    line = run_error("fmu", "export", "-p", E, "--set", "c_t_alpha_f=1", "-o", str(tmp_path / "x.fmu"))
    assert LAW_MESSAGE in line and not (tmp_path / "x.fmu").exists()


@pytest.mark.parametrize(
    "value, word",
    [("nan", "c_t_alpha_f"), ("-1", "c_t_alpha_f"), ("1e30", "c_t_alpha_f"), ("abc", "c_t_alpha_f")],
    ids=["nan", "negative", "huge", "garbage"],
)
def test_bad_law_coefficient_values_are_refused(value, word):
    assert word in run_error("simulate", "-p", S, *SINE, "--set", f"c_t_alpha_f={value}")


def test_law_with_its_coefficients_is_the_vehicle_models_refusal():
    # c_t_f = 'law' is read by no vehicle engine: its own message, naming c_t_f (not the coefficient's)
    line = run_error("simulate", "-p", S, *SINE, "--set", "c_t_f=law", "--set", "c_t_alpha_f=1")
    assert "c_t_f = 'law'" in line


def test_quarter_car_law_name_without_axle_is_unknown_on_a_vehicle():
    line = run_error("simulate", "-p", S, *SINE, "--set", "c_t_alpha=1")
    assert "c_t_alpha" in line


def test_api_vehicle_refuses_a_law_coefficient():
    with pytest.raises(ParameterError, match="c_t_beta_r = 0.3 sets a c_t"):
        Vehicle.from_preset(S, c_t_beta_r=0.3)
    with pytest.raises(ParameterError, match="c_t_alpha_f"):
        Vehicle.from_preset(E).with_overrides(c_t_alpha_f=10.0)


def test_constant_tire_damping_is_read():
    # c_t_f = 300 alone runs: the front tires dissipate (> 0), the rear ones (c_t = 0) not, the ledger closes
    data = run_json("simulate", "-p", S, *SINE, "--set", "c_t_f=300")
    tire = {c: v["power_tire_mean_w"] for c, v in data["corners"].items()}
    assert tire["fl"] > 0 and tire["fr"] > 0 and tire["rl"] == 0 == tire["rr"]
    assert data["energy_relative_residual"] < 1e-6  # the ledger's own bound (LEDGER_RESIDUAL_BOUND)


@pytest.mark.xfail(
    strict=True,
    reason="a law coefficient given at its default value (c_t_alpha_f = 2283) cannot be told from the preset's "
    "own by the vehicle's parameters (every field is set on a copy): it passes silently; the CLI's --set names "
    "would have to reach Vehicle",
)
def test_law_coefficient_at_its_default_is_refused_too():
    run_error("simulate", "-p", S, *SINE, "--set", "c_t_alpha_f=2283")


# ----------------------------------------------------------------------------------- arrays in the run
def _road(v, n, seed=0):
    """Independent class-C roads under the corners; a short run (< 1 s) takes seeded random heights (1 mm)."""
    t = np.arange(n) / FS
    if n < 1000:
        return t, 1e-3 * np.random.default_rng(seed).standard_normal((n, len(v.corners)))
    return t, np.column_stack([ISO8608Road("C", 20.0, seed=seed + i).sample(t) for i in range(len(v.corners))])


@pytest.mark.parametrize("value", ["yes", 1, None, 0.0], ids=["str", "int", "None", "float"])
def test_arrays_must_be_a_bool(value):
    v = Vehicle.from_preset(E)
    t, g = _road(v, 50)
    with pytest.raises(SettingsError, match="arrays must be True or False"):
        simulate_vehicle_samples(v, t, g, arrays=value)


def test_arrays_accepts_numpy_bool():
    v = Vehicle.from_preset(E)
    t, g = _road(v, 50)
    r = quiet(simulate_vehicle_samples, v, t, g, arrays=np.bool_(True))
    assert r.signals._states is not None


@pytest.mark.parametrize(
    "n", [3, 4, vt.BLOCK_SAMPLES - 1, vt.BLOCK_SAMPLES, vt.BLOCK_SAMPLES + 1], ids=["3", "4", "B-1", "B", "B+1"]
)
def test_arrays_in_the_run_at_block_edges(n):
    # the one pass against the arrays formed on first access (the recursion run again): the same operations
    # (tolerance 1e-15 of each signal's peak); the minimum run (3 samples) and every block edge
    v = Vehicle.from_preset(E)
    t, g = _road(v, n, seed=n)
    one, lazy = quiet(simulate_vehicle_samples, v, t, g, arrays=True), quiet(simulate_vehicle_samples, v, t, g)
    assert one.states.shape == (n, 14) and one.outputs.shape == (n, len(v.outputs))
    assert rel(one.states, lazy.states) <= 1e-15 and rel(one.outputs, lazy.outputs) <= 1e-15


@pytest.mark.parametrize("model", ["half", "full"])
def test_arrays_in_the_run_against_lsim_from_a_given_state(model):
    # oracle: scipy.signal.lsim(interp=True) on the same A, B, C, D from a state off equilibrium (1 cm heave,
    # 0.1 m/s on every rate); tolerance 1e-9 of each signal's peak (the existing lsim oracle's)
    v = Vehicle.from_preset(E, model=model)
    t, g = _road(v, 1500, seed=7)
    n = len(v.dofs)
    x0 = static_equilibrium(v, g[0])
    x0[0] += 0.01
    x0[n:] += 0.1
    r = quiet(simulate_vehicle_samples, v, t, g, x0, arrays=True)
    A, B, Cm, D = v.state_space()
    slope = np.vstack([np.diff(g, axis=0) * FS, (g[-1] - g[-2]) * FS])
    _, y, x = scipy.signal.lsim((A, B, Cm, D), np.hstack([g, slope]), t, X0=x0, interp=True)
    assert rel(r.states, x) < 1e-9
    assert max(rel(r.outputs[:, j], y[:, j]) for j in range(y.shape[1])) < 1e-9


def test_arrays_in_the_run_on_the_exact_basis_path(monkeypatch):
    # a Φ without a modal basis runs the exact-basis path: arrays=True is then its own (states stored as made)
    monkeypatch.setattr(vt, "_modal_form", lambda _phi: None)
    v = Vehicle.from_preset(E)
    t, g = _road(v, 800, seed=2)
    one, lazy = quiet(simulate_vehicle_samples, v, t, g, arrays=True), quiet(simulate_vehicle_samples, v, t, g)
    assert one.method == lazy.method == "exact-basis"
    assert rel(one.outputs, lazy.outputs) <= 1e-15


def test_arrays_on_a_road_in_time_drives_every_corner_in_phase():
    # a sine has no speed: every corner's road is the same, so the arrays' road columns are equal (exactly)
    v = Vehicle.from_preset(E)
    r = quiet(simulate_vehicle, v, Sine(0.01, 2.0), 1.0, 500.0, arrays=True)
    names = list(v.outputs)
    d = r.outputs[:, [names.index(f"tire_deflection_{c}") for c in v.corners]] + r.states[:, 3:7]  # = road
    assert np.max(np.abs(d - d[:, :1])) < 1e-15
    assert r.ledger.relative_residual < 1e-6


def test_rms_from_the_second_moments_matches_the_arrays_in_the_run():
    # the summary's RMS (exact quadratic forms of the run's second moments) = RMS of the arrays (1e-10 relative)
    v = Vehicle.from_preset(E)
    t, g = _road(v, 3000, seed=11)
    r = quiet(simulate_vehicle_samples, v, t, g, arrays=True)
    for name in ("heave_acceleration", "tire_load_fl", "suspension_stroke_rr", "damper_force_rl"):
        assert r.rms(name) == pytest.approx(np.sqrt(np.mean(r[name] ** 2)), rel=1e-10)


def test_rs_simulate_with_the_table_forms_arrays_in_the_run():
    v = Vehicle.from_preset(E)
    road = ISO8608Road("C", 20.0, seed=4)
    a = quiet(rs.simulate, v, road, 1.0, output_table=True)
    b = quiet(rs.simulate, v, road, 1.0)
    assert a.result.signals._states is not None and b.result.signals._states is None
    assert rel(a.result.outputs, b.result.outputs) <= 1e-15
    assert len(a.to_dataframe()) == 1001


def test_cli_output_table_is_the_runs_arrays(tmp_path):
    # simulate --output (the table formed in the run) against the API's arrays formed on first access
    res = runner.invoke(
        app,
        ["simulate", "-p", E, "-r", "sine:2:0.01", "-t", "0.5", "--output", str(tmp_path), "--format", "csv", "--json"],
    )
    assert res.exit_code == 0, res.output
    json.loads(res.stdout)
    files = list(tmp_path.rglob("*.csv"))
    assert files, list(tmp_path.rglob("*"))
    table = pd.read_csv(files[0])
    ref = quiet(simulate_vehicle, Vehicle.from_preset(E), Sine(0.01, 2.0), 0.5, 1000.0)
    col = next(c for c in table.columns if c.startswith("tire_load_fl"))
    # the CSV's decimal text against float64: 1e-9 of the signal's peak
    assert rel(table[col].to_numpy(), ref["tire_load_fl"]) < 1e-9


# ----------------------------------------------------------------------------------- the law c_t(f) on the random road
def test_random_takes_the_tire_law_on_a_vehicle():
    # the CLI's random on c_t_f = law: exit 0 and each corner's tire power is the API's (1e-12: the same call)
    from regensus.analysis.vehicle import vehicle_random_road_statistics

    data = run_json("random", "-p", S, "-c", "C", "-u", "20", "--set", "c_t_f=law")
    ref = quiet(vehicle_random_road_statistics, Vehicle.from_preset(S, c_t_f="law"), "C", 20.0)
    for c in ("fl", "rr"):
        assert data["corners"][c]["power_tire_w"] == pytest.approx(ref.corners[c]["power_tire_w"], rel=1e-12)
    assert data["corners"]["fl"]["power_tire_w"] > 1.0 and data["corners"]["rr"]["power_tire_w"] == 0.0


def test_random_reads_the_law_coefficients_on_a_law_axle():
    # with c_t_f = law, c_t_alpha_f is read: a 10x smaller α dissipates less in the front tires (half car)
    a = run_json("random", "-p", S, "-c", "C", "-u", "20", "--model", "half", "--set", "c_t_f=law")
    b = run_json(
        "random", "-p", S, "-c", "C", "-u", "20", "--model", "half", "--set", "c_t_f=law", "--set", "c_t_alpha_f=228.3"
    )
    assert 0 < b["corners"]["f"]["power_tire_w"] < a["corners"]["f"]["power_tire_w"]


def test_random_law_on_one_axle_refuses_a_coefficient_on_the_other():
    line = run_error("random", "-p", S, "-c", "C", "-u", "20", "--set", "c_t_f=law", "--set", "c_t_alpha_r=5")
    assert LAW_MESSAGE in line and "c_t_alpha_r" in line


@pytest.mark.parametrize(
    "args",
    [
        ["simulate", "-p", S, *SINE, "--set", "c_t_r=law"],
        ["modes", "-p", S, "--set", "c_t_r=law"],
        ["modes", "-p", E, "--model", "half", "--set", "c_t_f=law"],
    ],
    ids=["simulate", "modes", "modes-half"],
)
def test_law_refused_outside_the_random_road(args):
    line = run_error(*args)
    assert "= 'law'" in line and "random road only" in line


def test_route_iso_segment_takes_the_law(route):
    data = run_json("route", str(route), "-p", S, "--set", "c_t_f=law")
    assert data["energy_wh"] >= 0.0 and "corners" in data


def test_arrays_with_tire_damping_against_the_exact_basis_path(monkeypatch):
    # c_t ≠ 0: the outputs read the road slopes too (the modal output map keeps their columns). Oracle: the
    # exact-basis path (dense recursion, y = C x + D u from the physical state); 1e-9 of each signal's peak
    v = Vehicle.from_preset(E, c_t_f=300.0, c_t_r=200.0)
    t, g = _road(v, 2500, seed=9)
    fast = quiet(simulate_vehicle_samples, v, t, g, arrays=True)
    monkeypatch.setattr(vt, "_modal_form", lambda _phi: None)
    exact = quiet(simulate_vehicle_samples, v, t, g)
    assert fast.method == "modal" and exact.method == "exact-basis"
    names = list(v.outputs)
    for j in (names.index("tire_load_fl"), names.index("damper_force_rr"), names.index("heave_acceleration")):
        assert rel(fast.outputs[:, j], exact.outputs[:, j]) < 1e-9, names[j]
    assert rel(fast.states, exact.states) < 1e-9


def test_arrays_in_the_run_give_the_same_plausibility_warnings():
    # with arrays the peaks come from the outputs' strokes and tire loads, else from a product of their own: the
    # same peaks to rounding, so the same warnings (a road 30x class C: every tire lifts, the strokes exceed travel)
    v = Vehicle.from_preset(E)
    t, g = _road(v, 2000, seed=3)

    def warned(**kw):
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always", PlausibilityWarning)
            simulate_vehicle_samples(v, t, 30.0 * g, **kw)
        return sorted(str(x.message) for x in w if issubclass(x.category, PlausibilityWarning))

    lazy, one = warned(), warned(arrays=True)
    assert len(lazy) >= 4 and one == lazy
