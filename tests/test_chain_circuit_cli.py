"""``--store`` of ``regensus simulate`` (the chain at every corner, theory §3.6), and the refusal of the
unvalidated implicit DC side."""

from __future__ import annotations

import pytest

from cli_helpers import run_error, run_main

CHAIN = ["simulate", "-p", "generic_sedan_chain", "-r", "iso:C:20:1", "--control", "constant:1000"]
AVG = [*CHAIN, "--fidelity", "averaged", "-t", "8"]


@pytest.mark.parametrize(
    "args, message",
    [
        ([*AVG, "--store", "bogus"], "--store must be corner or shared, got 'bogus'"),
        ([*AVG, "--store", ""], "--store must be corner or shared, got ''"),
    ],
)
def test_store_refusals(args, message):
    assert message in run_error(*args)


def test_no_circuit_option():
    code, _, err = run_main([*AVG, "--circuit", "implicit"])
    assert code == 2 and "No such option: --circuit" in err, err


def test_implicit_circuit_is_refused_in_the_api():
    """On class D at 20 m/s the implicit DC side stores 13 % less than the explicit one with a closing ledger
    (theory §3.6): it is refused until that is fixed."""
    from regensus.errors import SettingsError
    from regensus.harvesting.corners_chain import simulate_vehicle_chain
    from regensus.mechanics.vehicle import Vehicle
    from regensus.roads.two_track import TwoTrackISORoad

    v = Vehicle.from_preset("generic_sedan_chain")
    with pytest.raises(SettingsError, match="circuit='implicit' is not validated"):
        simulate_vehicle_chain(v, TwoTrackISORoad("C", 20.0), 1.0, control="constant:1000", circuit="implicit")


def test_explicit_default_against_a_converged_run():
    """The chain at every corner's default explicit DC side (33 µs on li2019_rig's C_in) against the same rule at
    8 µs (converged: a further halving moves the corners' P_in by < 0.1 %), 8 s of ISO C at 20 m/s. Measured: the
    default within 1.5 % per corner (fl 96.18 W against 97.63 W) and 0.3 % in total; the bound 2.5 % per corner
    and 1 % in total is the accuracy the docs state for it (theory §3.6)."""
    from regensus.harvesting.corners_chain import simulate_vehicle_chain
    from regensus.mechanics.vehicle import Vehicle
    from regensus.roads.parse import parse_vehicle_road

    v = Vehicle.from_preset("generic_sedan_chain")
    road = parse_vehicle_road("iso:C:20:1", None, float(v.params.w_f))
    ref = simulate_vehicle_chain(v, road, 8.0, control="constant:1000", step_s=8e-6)
    run = simulate_vehicle_chain(v, road, 8.0, control="constant:1000")
    for c, r in ref.corners.items():
        assert run.corners[c].power_in_w == pytest.approx(r.power_in_w, rel=2.5e-2), c
        assert run.corners[c].power_stored_w == pytest.approx(r.power_stored_w, rel=2.5e-2), c
    assert run.power_stored_w == pytest.approx(ref.power_stored_w, rel=1e-2)
