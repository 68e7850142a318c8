"""The harvesting chain on a single road event (a bump or pothole): theory §3.4, rule 4 of the steady state.

Before: the window was the run's second half and the decay's time constant came from the quiet tail's achieved
damping (≈ 0 there), so every refusal asked for a run that failed again (li2019_rig on a 20 mm bump at 10 m/s:
1 s -> "run at least 3.8 s", 8 s -> "4.9e+04 s"), and a passing run reported the tail's means (P_in 5e-5 W,
η_DC/DC 0.006). Now the window is the whole run, the decay is timed from the event's end at the damping the chain
achieved over the event, and the advice is reachable.
"""

from __future__ import annotations

import re

import pytest

from regensus.errors import ResultCheckError
from regensus.harvesting import ConstantDamping, simulate_harvester
from regensus.mechanics.quarter_car import QuarterCar
from regensus.parameters.presets import electrical_parameters
from regensus.roads import parse_road

CAR = QuarterCar.from_preset("li2019_rig")
EL = electrical_parameters("li2019_rig")


def run(road: str, duration: float):
    return simulate_harvester(CAR, EL, parse_road(road), ConstantDamping(1000.0), duration, fidelity="averaged")


@pytest.mark.parametrize("road", ["bump:0.02:2:10", "pothole:0.03:0.5:10"])
def test_event_advice_is_reachable_and_the_energies_settle(road):
    r = run(road, 0.3)
    with pytest.raises(ResultCheckError, match="has not decayed") as e:
        r.power_in_w
    need = float(re.search(r"run at least ([0-9.e+]+) s", str(e.value)).group(1))
    ok = run(road, need)
    assert ok.window_s == (0.0, need)
    p_in, p_out = ok.power_in_w, ok.power_out_w  # no refusal: the advice is reachable
    longer = run(road, 2.0 * need)
    # rule 4 promises the decay left at the run's end is below the 2 % tolerance of its start: the event's
    # generated and stored energies then change by less than that when the run is doubled (measured ~1e-4)
    for name in ("generator_j", "store_j"):
        a, b = ok.ledger[name.removesuffix("_j")], longer.ledger[name.removesuffix("_j")]
        assert abs(b - a) <= 0.02 * abs(b), (name, a, b)
    # the window means are the event's energies over the run's length: P_in T = ∫ P_gen dt, to the record's
    # row quadrature (rows are step means; 1e-3)
    assert p_in * need == pytest.approx(ok.ledger["generator"], rel=1e-3)
    assert 0.0 < p_out < p_in


def test_vehicle_event_advice_is_reachable_and_the_rear_ends_later():
    """The chain at every corner on a bump: each corner's event ends when its wheel leaves the bump (the rear
    axle the wheelbase delay L/u later, theory §9.2), and the refusal's advice passes."""
    from regensus.harvesting.corners_chain import simulate_vehicle_chain
    from regensus.mechanics.vehicle import Vehicle
    from regensus.roads.two_track import OneTrackRoad

    v = Vehicle.from_preset("generic_sedan_chain")
    road = OneTrackRoad(parse_road("bump:0.02:2:10"))
    short = simulate_vehicle_chain(v, road, 1.0, control="constant:1000")
    steady = short.corners["fl"].steady
    assert not steady.ok and "has not decayed" in steady.reason
    rear = short.corners["rl"].steady.reason
    delay = float(v.params.wheelbase) / 10.0
    # the rear's event end is the front's (2 m / 10 m/s) plus L/u, to the printed 4 significant digits
    assert f"({0.2 + delay:.4g} s is the event's end)" in rear, rear
    ok = simulate_vehicle_chain(v, road, steady.min_duration_s, control="constant:1000")
    for c, r in ok.corners.items():
        assert r.window_s == (0.0, steady.min_duration_s) and r.steady.ok, (c, r.steady)
    assert 0.0 < ok.power_stored_w < ok.power_in_w
