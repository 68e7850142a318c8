"""``--circuit`` and ``--store`` of ``regensus simulate`` (the chain at every corner, theory §3.6)."""

from __future__ import annotations

import pytest

from cli_helpers import run_error, run_json

CHAIN = ["simulate", "-p", "generic_sedan_chain", "-r", "iso:C:20:1", "--control", "constant:1000"]
AVG = [*CHAIN, "--fidelity", "averaged", "-t", "8"]


def test_implicit_circuit_against_a_converged_explicit_run():
    """Both DC-side integrations against the explicit one at an 8 µs step (4x below the default's 33 µs, its
    converged value: a further halving changes the corners' P_in by < 0.1 %). Measured on 8 s of ISO C at 20 m/s:
    the implicit midpoint rule within 0.06 % per corner, the explicit default within 1.5 % (its step is at the
    edge of the C_in modes' stability, theory §3.6)."""
    from regensus.harvesting.corners_chain import simulate_vehicle_chain
    from regensus.mechanics.vehicle import Vehicle
    from regensus.roads.parse import parse_vehicle_road

    v = Vehicle.from_preset("generic_sedan_chain")
    road = parse_vehicle_road("iso:C:20:1", None, float(v.params.w_f))
    ref = simulate_vehicle_chain(v, road, 8.0, control="constant:1000", circuit="explicit", step_s=8e-6)
    implicit = run_json(*AVG, "--circuit", "implicit")
    explicit = run_json(*AVG, "--circuit", "explicit")
    assert run_json(*AVG)["power_stored_w"] == pytest.approx(explicit["power_stored_w"], rel=1e-12)  # the default
    for c, r in ref.corners.items():
        assert implicit["corners"][c]["power_in_w"] == pytest.approx(r.power_in_w, rel=3e-3), c
        assert implicit["corners"][c]["power_stored_w"] == pytest.approx(r.power_stored_w, rel=3e-3), c
        assert explicit["corners"][c]["power_in_w"] == pytest.approx(r.power_in_w, rel=2.5e-2), c
    assert abs(implicit["energy_relative_residual"]) < 5e-2  # the chain's ledger bound


@pytest.mark.parametrize(
    "args, message",
    [
        ([*AVG, "--circuit", "bogus"], "--circuit must be explicit or implicit, got 'bogus'"),
        ([*AVG, "--store", "bogus"], "--store must be corner or shared, got 'bogus'"),
        ([*AVG, "--circuit", ""], "--circuit must be explicit or implicit"),
        (
            [
                "simulate",
                "-p",
                "li2019_rig",
                "-r",
                "iso:C:20:1",
                "--control",
                "constant:1000",
                "-t",
                "2",
                "--circuit",
                "implicit",
            ],
            "--circuit is not read",
        ),
        (
            ["simulate", "-p", "generic_sedan", "-r", "iso:C:20:1", "-t", "2", "--circuit", "implicit"],
            "--circuit is not read",
        ),
        (
            ["simulate", "-p", "li2019_car", "-r", "iso:C:20:1", "-t", "2", "--circuit", "explicit"],
            "--circuit is not read",
        ),
    ],
)
def test_circuit_and_store_refusals(args, message):
    assert message in run_error(*args)
