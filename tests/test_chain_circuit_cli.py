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
