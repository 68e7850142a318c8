"""The whole car to its batteries: the vehicle study's power at the batteries, its report, and ``--set`` of the
chain's electrical names on a vehicle preset with a chain (theory §3.6, §9)."""

from __future__ import annotations

import json
from unittest import mock

import pytest

from cli_helpers import run_error, run_json, runner
from regensus.cli import app
from regensus.errors import ResultCheckError
from regensus.harvesting.corners_chain import simulate_vehicle_chain
from regensus.harvesting.references import ConstantDamping
from regensus.mechanics.vehicle import Vehicle
from regensus.parameters.presets import electrical_parameters
from regensus.roads.two_track import TwoTrackISORoad
from regensus.studies.route import CHAIN_ISO_RUN_S
from regensus.studies.vehicle_study import run_vehicle_study

PRESET = "generic_sedan_chain"
#: the same arithmetic on the same inputs: only the order of float sums may differ (a few ulp)
SAME_RUN_RTOL = 1e-12


@pytest.fixture(scope="module")
def study():
    """The sedan with its chain against the passive sedan on class C at 20 m/s (a short time-domain check)."""
    return run_vehicle_study(PRESET, "generic_sedan", classes="C", speeds_m_s=(20.0,), duration_s=2.0, seed=3)


def _direct(vehicle: Vehicle, road_class: str, speed: float, seed: int, duration: float):
    """The averaged chain at every corner, each under a constant reference equal to its own c_e, written here
    from the parameters (not through the study's helper)."""
    control = {c: ConstantDamping(vehicle.params.corner(c[0]).em_damping) for c in vehicle.corners}
    road = TwoTrackISORoad(road_class, speed, "isotropic", None, seed)
    return simulate_vehicle_chain(vehicle, road, duration, control=control)


def test_study_stored_power_equals_a_direct_chain_run(study):
    # oracle: a direct simulate_vehicle_chain run on the same two-track ISO road (seed 3) for the study's chain
    # duration (CHAIN_ISO_RUN_S passes generic_sedan_chain's steady-state check on class C, so it is not extended)
    r = study.summary()[0]
    direct = _direct(Vehicle.from_preset(PRESET), "C", 20.0, 3, CHAIN_ISO_RUN_S)
    assert study.design.chain[0].duration_s == pytest.approx(CHAIN_ISO_RUN_S, rel=1e-12)
    # tolerance: SAME_RUN_RTOL (same kernel, same inputs)
    assert r["power_stored_w_C_at_20_m_s"] == pytest.approx(direct.power_stored_w, rel=SAME_RUN_RTOL)
    assert r["power_in_w_C_at_20_m_s"] == pytest.approx(direct.power_in_w, rel=SAME_RUN_RTOL)
    assert r["efficiency_system_C_at_20_m_s"] == pytest.approx(direct.efficiency_system, rel=SAME_RUN_RTOL)
    # Wh/100 km = P · (1e5 m / u) / 3600 (a definition): to rounding
    assert r["stored_wh_per_100km_C_at_20_m_s"] == pytest.approx(
        direct.power_stored_w * 1e5 / 20.0 / 3600.0, rel=SAME_RUN_RTOL
    )


def test_stored_below_generated_below_mechanical(study):
    # conservation (theory §3.4): the stores get less than the generators give (copper, switch, diode, ESR losses),
    # the generators less than the screws take (screw efficiency); strict inequalities, no tolerance needed
    r = study.summary()[0]
    t = "C_at_20_m_s"
    assert 0 < r[f"power_stored_w_{t}"] < r[f"power_in_w_{t}"]
    assert 0 < r[f"efficiency_system_{t}"] < 1
    # the chain's ledger closes over the run: within the averaged chain's own bound (guards.AVERAGED_LEDGER_BOUND,
    # the midpoint rule's error on the PWM-averaged circuit; measured 2.1e-5 here)
    from regensus.harvesting.guards import AVERAGED_LEDGER_BOUND

    for ch in study.design.chain:
        assert ch.ledger["relative_residual"] < AVERAGED_LEDGER_BOUND
    # the passive baseline has no chain: no key at the batteries
    assert study.baseline.chain is None
    assert not any(k.startswith("power_stored_w") for k in study.summary()[1])


def test_long_summary_names_the_new_quantities(study):
    df = study.to_dataframe()
    row = df[(df.quantity == "power_stored") & (df.design == PRESET)]
    assert len(row) == 1 and row.unit.iloc[0] == "W" and row.condition.iloc[0] == "ISO C 72 km/h isotropic"
    # the long form carries the summary's value bit for bit (to_dataframe's contract): rel 0
    assert row.value.iloc[0] == pytest.approx(study.summary()[0]["power_stored_w_C_at_20_m_s"], rel=0, abs=0)


def test_report_shows_stored_power_beside_mechanical(study, tmp_path):
    from regensus.reporting.vehicle_report import write_vehicle_report

    path = write_vehicle_report(study, tmp_path)
    html = path.read_text(encoding="utf-8")
    assert 'id="battery-table"' in html and "power stored at the battery" in html
    assert "mechanical power into the motors" in html
    assert "—" in html.split('id="battery-table"', 1)[1].split("</table>", 1)[0]  # the passive car stores nothing
    assert (tmp_path / "battery.csv").is_file()
    assert any(
        "stores" in s and "at its batteries" in s
        for s in json.loads((tmp_path / "summary.json").read_text(encoding="utf-8"))["verdict"]
    )


def test_report_without_chain_has_no_battery_table(tmp_path):
    from regensus.reporting.vehicle_report import write_vehicle_report

    r = run_vehicle_study("generic_sedan_emd", "generic_sedan", classes="A", speeds_m_s=(10.0,), duration_s=1.0)
    html = write_vehicle_report(r, tmp_path).read_text(encoding="utf-8")
    assert 'id="battery-table"' not in html and not (tmp_path / "battery.csv").exists()


def test_set_c_in_reaches_every_corner_chain():
    # oracle: the same run with a Vehicle built in Python with that electrical value (rs.simulate on the same road)
    import regensus as rs

    args = ["--control", "constant:1000", "--fidelity", "averaged", "--road", "iso:C:20:1", "--duration", "10"]
    cli = run_json("simulate", "--preset", PRESET, "--set", "C_in=470e-6", *args)
    v = Vehicle.from_preset(PRESET)
    v = Vehicle(v.params, v.model, v.label, electrical_parameters(PRESET, {"C_in": 470e-6}))
    api = rs.simulate(v, "iso:C:20:1", 10.0, control="constant:1000", fidelity="averaged", tracks="isotropic")
    s = api.summary()
    for c in ("fl", "fr", "rl", "rr"):  # tolerance: SAME_RUN_RTOL (same kernel, same inputs)
        assert cli["corners"][c]["power_in_w"] == pytest.approx(s["corners"][c]["power_in_w"], rel=SAME_RUN_RTOL)
    assert cli["power_stored_w"] == pytest.approx(s["power_stored_w"], rel=SAME_RUN_RTOL)
    # the value reached the chains: the default C_in gives another stored power (measured: 249.5 W against
    # 245.3 W at 470 µF; 1e-3 is far above the run's rounding, far below the difference)
    base = run_json("simulate", "--preset", PRESET, *args)
    assert abs(base["power_stored_w"] - cli["power_stored_w"]) > 1e-3 * base["power_stored_w"]


def test_set_electrical_refused_without_chain():
    line = run_error(
        "simulate",
        "--preset",
        "generic_sedan_emd",
        "--set",
        "C_in=470e-6",
        "--control",
        "constant:1000",
        "--road",
        "iso:C:20:1",
        "--duration",
        "10",
    )
    assert "electrical-chain parameter(s) apply only to" in line and "'generic_sedan_emd' has none" in line


def test_study_chain_check_failure_exits_3():
    # a chain run that fails its own check is an error of the result (exit 3), not of the input
    def fail(*a, **k):
        raise ResultCheckError("harvesting chain at every corner: ledger residual 1e-2 above its bound")

    with mock.patch("regensus.harvesting.corners_chain.simulate_vehicle_chain", fail):
        res = runner.invoke(
            app,
            [
                "study",
                "vehicle",
                "--preset",
                PRESET,
                "--classes",
                "A",
                "--speeds",
                "10",
                "--duration",
                "1",
                "--output",
                "/tmp/regensus-v-exit3",
                "--json",
            ],
        )
    assert res.exit_code == 3, res.output
    assert "result failed its own check" in res.stderr
