"""Routes and drive cycles (theory §9.6): energies against their definitions and independent runs, refusals."""

from __future__ import annotations

import numpy as np
import pytest
from tests import cli_helpers

from regensus.analysis.vehicle import vehicle_random_road_statistics
from regensus.errors import InputFileError, SettingsError
from regensus.mechanics.quarter_car import QuarterCar
from regensus.mechanics.vehicle import Vehicle
from regensus.studies.route import (
    IsoSegment,
    ProfileSegment,
    Route,
    TraceSegment,
    read_route,
    run_route,
    trace_positions,
)


def _cli():
    """``tests.cli_helpers`` on the app once ``route`` is registered there; until then on an app of its own
    with the same ``guard`` (so the exit codes and one-line errors are those of the real command)."""
    import typer

    from regensus.cli.app import COMMANDS
    from regensus.cli.common import guard
    from regensus.cli.route import route_command

    if not any(name == "route" for name, *_ in COMMANDS):  # the app's commands, registered by name
        local = typer.Typer()
        local.command("route")(guard(route_command))
        local.command("version")(lambda: None)  # two commands: typer keeps the command name
        cli_helpers.app = local  # the helpers read the module's app at call time
    return cli_helpers


def run_json(*args):
    return _cli().run_json(*args)


def run_error(*args):
    return _cli().run_error(*args)


@pytest.fixture(scope="module")
def sedan():
    return Vehicle.from_preset("generic_sedan_emd")


def test_iso_segment_energy_is_spectral_power_times_duration(sedan):
    r = run_route(Route((IsoSegment("C", 20.0, 5000.0),)), sedan)
    s = vehicle_random_road_statistics(sedan, "C", 20.0, "isotropic")
    # oracle: definition E = P̄ L / u with the spectral mean power; rounding only (rel 1e-12)
    assert r.energy_wh == pytest.approx(s.power_motor_w * 250.0 / 3600.0, rel=1e-12)
    d = r.to_dict()
    assert d["mean_power_w"] == pytest.approx(s.power_motor_w, rel=1e-12)  # definition E / T
    assert d["wh_per_100km"] == pytest.approx(100 * d["energy_wh"] / 5.0, rel=1e-12)  # definition


def test_iso_segment_against_long_time_domain_run(sedan):
    # oracle: an independent seeded time-domain run of 600 s at 20 m/s on class B (constant-speed speed trace,
    # synthesised in space, ledger energy); statistical tolerance 5 % (600 s is ~6000 periods of the body mode,
    # the relative standard error of the stroke-velocity variance is ~1-2 %)
    t = np.array([0.0, 600.0])
    u = np.array([20.0, 20.0])
    td = run_route(Route((TraceSegment(t, u, "B", seed=3),), sample_rate_hz=500.0), sedan)
    sp = run_route(Route((IsoSegment("B", 20.0, 12000.0),)), sedan)
    assert td.segments[0].method == "time-domain" and sp.segments[0].method == "spectral"
    assert td.distance_m == pytest.approx(12000.0, rel=1e-12)  # trapezoid of a constant speed: exact
    assert td.energy_wh == pytest.approx(sp.energy_wh, rel=0.05)
    for c in sedan.corners:  # per corner, same statistical tolerance widened to 8 % (a quarter of the data)
        assert td.corner_energy_wh()[c] == pytest.approx(sp.corner_energy_wh()[c], rel=0.08)


def test_zero_height_profile_harvests_nothing(sedan):
    d = np.linspace(0.0, 50.0, 101)
    r = run_route(Route((ProfileSegment(d, np.zeros((101, 2)), 10.0),)), sedan)
    # oracle: a level road does no work, so nothing is dissipated (exact: the ledger's flat-road rule)
    assert r.energy_wh == 0.0
    assert r.duration_s == pytest.approx(5.0, abs=1e-3)  # definition L / u, to one sample (1 ms)


def test_profile_hump_harvests_and_rear_follows_front(sedan):
    d = np.arange(0.0, 40.0, 0.05)
    h = np.where((d >= 10) & (d <= 13.7), 0.075 * np.sin(np.pi * (d - 10) / 3.7) ** 2, 0.0)
    r = run_route(Route((ProfileSegment(d, np.column_stack([h, h]), 8.0),)), sedan)
    e = r.corner_energy_wh()
    assert r.energy_wh > 0
    # oracle: symmetry, identical left and right tracks give identical left and right corners (rounding, 1e-9)
    assert e["fl"] == pytest.approx(e["fr"], rel=1e-9)
    assert e["rl"] == pytest.approx(e["rr"], rel=1e-9)


def test_energy_adds_over_segments(sedan):
    a, b = IsoSegment("B", 25.0, 3000.0), IsoSegment("D", 10.0, 500.0)
    ra, rb = run_route(Route((a,)), sedan), run_route(Route((b,)), sedan)
    rab = run_route(Route((a, b)), sedan)
    # oracle: additivity of energy, distance and duration (rounding, 1e-12)
    assert rab.energy_wh == pytest.approx(ra.energy_wh + rb.energy_wh, rel=1e-12)
    assert rab.distance_m == pytest.approx(3500.0, rel=1e-12)
    assert rab.duration_s == pytest.approx(120.0 + 50.0, rel=1e-12)
    d = rab.to_dict()
    assert d["mean_power_w"] == pytest.approx(d["energy_wh"] * 3600 / 170.0, rel=1e-12)  # definition
    assert [s["energy_wh"] for s in d["segments"]] == pytest.approx([ra.energy_wh, rb.energy_wh], rel=1e-12)


def test_trace_positions_trapezoid():
    t = np.linspace(0.0, 10.0, 1001)
    x = trace_positions(np.array([0.0, 10.0]), np.array([0.0, 5.0]), t)
    # oracle: closed form x = ½ a t² for a linear ramp (trapezoid exact for a linear speed, 1e-12)
    assert x == pytest.approx(0.25 * t**2, abs=1e-12)


def test_quarter_car_route():
    car = QuarterCar.from_preset("li2019_car")
    r = run_route(Route((IsoSegment("C", 20.0, 1000.0),)), car)
    from regensus.analysis.random_road import random_road_statistics

    q = random_road_statistics(car.params, "C", 20.0)
    # oracle: definition E = P̄ T with the quarter car's spectral power (rounding, 1e-12)
    assert r.energy_wh == pytest.approx(q.power_motor_w * 50.0 / 3600.0, rel=1e-12)
    assert r.corners == ("quarter_car",)


def test_route_file_and_cli(tmp_path):
    (tmp_path / "trace.csv").write_text("# my own trace\ntime_s,speed_m_s\n0,0\n10,10\n20,10\n")
    (tmp_path / "p.csv").write_text("distance,height\n0,0\n20,0\n")
    (tmp_path / "r.toml").write_text(
        'title = "t"\nconsumption_wh_per_km = 150\nsample_rate_hz = 250\n'
        '[[segment]]\nroad_class = "C"\nspeed_km_h = 72\nlength_km = 1\n'
        '[[segment]]\nprofile = "p.csv"\nspeed_m_s = 10\n'
        '[[segment]]\nspeed_trace = "trace.csv"\nroad_class = "B"\n'
    )
    route = read_route(tmp_path / "r.toml")
    assert [s.kind for s in route.segments] == ["iso", "profile", "speed-trace"]
    d = run_json("route", str(tmp_path / "r.toml"), "--preset", "generic_sedan_emd")
    for k in ("distance_km", "duration_s", "energy_wh", "wh_per_100km", "mean_power_w", "segments", "corners"):
        assert k in d
    assert len(d["segments"]) == 3 and set(d["segments"][0]) >= {"distance_km", "energy_wh", "wh_per_100km"}
    # oracle: definitions, distance 1 km + 20 m + trapezoid of the trace (50 + 100 m); share = E / (c · km)
    assert d["distance_km"] == pytest.approx(1.17, rel=1e-9)
    assert d["consumption_share"] == pytest.approx(d["energy_wh"] / (150 * 1.17), rel=1e-12)
    assert d["segments"][1]["energy_wh"] == 0.0  # a level profile harvests nothing (exact)
    df = run_route(route, Vehicle.from_preset("generic_sedan_emd", "half")).to_dataframe()
    assert list(df["kind"]) == ["iso", "profile", "speed-trace"] and "energy_f_wh" in df.columns


@pytest.mark.parametrize(
    "toml, needle",
    [
        ('[[segment]]\nroad_class = "C"\nspeed_m_s = 10\nlenght_m = 5\n', "lenght_m"),
        ('title = "x"\n', "no segments"),
        ('[[segment]]\nroad_class = "C"\nspeed_m_s = -3\nlength_m = 5\n', "speed_m_s"),
        ('[[segment]]\nroad_class = "Q"\nspeed_m_s = 3\nlength_m = 5\n', "road_class"),
        ('[[segment]]\nspeed_trace = "missing.csv"\nroad_class = "C"\n', "does not exist"),
        ('[[segment]]\nspeed_trace = "bad.csv"\nroad_class = "C"\n', "speed"),
        ('[[segment]]\nprofile = "bad.csv"\n', "speed"),
    ],
)
def test_refusals_one_line(tmp_path, toml, needle):
    (tmp_path / "bad.csv").write_text("t,u\n0,0\n1,-5\n")
    (tmp_path / "r.toml").write_text(toml)
    line = run_error("route", str(tmp_path / "r.toml"), "--preset", "generic_sedan_emd")
    assert needle in line


def test_api_refusals(sedan):
    with pytest.raises(SettingsError, match="no segments"):
        Route(())
    with pytest.raises(SettingsError, match="must move"):
        TraceSegment(np.array([0.0, 1.0]), np.array([0.0, 0.0]), "C")
    with pytest.raises(InputFileError):
        read_route("/nonexistent/route.toml")
    # a trace far beyond memory is refused before allocating
    huge = TraceSegment(np.array([0.0, 3e7]), np.array([30.0, 30.0]), "C")
    with pytest.raises(SettingsError, match="memory|more than"):
        run_route(Route((huge,)), sedan)
