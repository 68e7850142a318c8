"""CLI of the harvesting chain: `simulate --control/--drive` and `study rig-efficiency`.

Oracles: the CLI returns what the Python API returns (thin layer); the
physics is checked in test_harvesting.py / test_averaged.py / test_ngspice_dyno.py.
"""

import json

import pytest
from typer.testing import CliRunner

from regensus.cli import app
from regensus.harvesting import simulate_harvester
from regensus.harvesting.references import ConstantDamping
from regensus.mechanics.quarter_car import QuarterCar
from regensus.parameters.presets import electrical_parameters
from regensus.roads import Sine

runner = CliRunner()
KEYS = (
    "power_in_w",
    "power_out_w",
    "power_stored_w",
    "efficiency_dcdc",
    "efficiency_system",
    "equivalent_damping",
    "energy_residual_j",
)
DYNO_KEYS = (
    "power_generator_w",
    "dc_link_voltage_v",
    "inductor_current_mean_a",
    "inductor_current_ripple_a",
    "conduction_mode",
)


def invoke_json(*args):
    res = runner.invoke(app, [*args, "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


@pytest.mark.parametrize("fidelity", ["switched", "averaged"])
def test_simulate_chain_keys_match_api(fidelity):
    d = invoke_json(
        "simulate",
        "--preset",
        "li2019_rig",
        "--road",
        "sine:3:0.008",
        "--control",
        "constant:1000",
        "--fidelity",
        fidelity,
        "--duration",
        "1.5",
    )
    for k in KEYS:
        assert isinstance(d[k], float), k
    api = simulate_harvester(
        QuarterCar.from_preset("li2019_rig"),
        electrical_parameters("li2019_rig"),
        Sine(0.008, 3.0),
        ConstantDamping(1000.0),
        1.5,
        fidelity=fidelity,
    )
    assert d["power_in_w"] == pytest.approx(api.power_in_w, rel=1e-12)
    assert d["power_out_w"] == pytest.approx(api.power_out_w, rel=1e-12)


def test_dynamometer_mode(tmp_path):
    d = invoke_json(
        "simulate",
        "--preset",
        "li2019_rig",
        "--drive",
        "constant-speed:64",
        "--control",
        "fixed-duty:0.4",
        "--duration",
        "0.3",
        "--set",
        "L_f=300e-6",
        "--set",
        "C_in=470e-6",  # the ramp law below holds to 1 % where v_dc is flat over the on-time (the preset's 22 µF ripples)
        "--output",
        str(tmp_path),
    )
    for k in KEYS + DYNO_KEYS:
        assert k in d, k
    assert d["conduction_mode"] in ("ccm", "dcm")
    assert (tmp_path / "harvest.parquet").exists() and (tmp_path / "harvest.png").exists()
    # oracle: CCM on-time ramp ΔI = (v_dc − (R_on + R_Lf) ī) α T / L_f (inductor law over the on-time),
    # preset R_on = R_Lf = 0.05 Ω; 1 % for the DC-link voltage ripple
    v_l = d["dc_link_voltage_v"] - 0.10 * d["inductor_current_mean_a"]
    assert d["inductor_current_ripple_a"] == pytest.approx(v_l * 0.4 / 10e3 / 300e-6, rel=0.01)


@pytest.mark.parametrize(
    "args, needle",
    [
        (
            ["simulate", "--preset", "li2019_car", "--drive", "constant-speed:64", "--control", "fixed-duty:0.4"],
            "electrical",
        ),
        (["simulate", "--preset", "li2019_rig", "--drive", "constant-speed:64", "--control", "fixed-duty:1.5"], "duty"),
        (["simulate", "--preset", "li2019_rig", "--drive", "warp:9", "--control", "fixed-duty:0.4"], "drive"),
        (["simulate", "--preset", "li2019_rig", "--road", "sine:3:0.008", "--control", "constant:-5"], "damping"),
        (
            [
                "simulate",
                "--preset",
                "li2019_rig",
                "--road",
                "sine:3:0.008",
                "--control",
                "constant:1000",
                "--fidelity",
                "exact",
            ],
            "fidelity",
        ),
        (["simulate", "--preset", "li2019_rig", "--control", "constant:1000", "--set", "r_s=-1"], "r_s"),
        (["simulate", "--preset", "li2019_rig", "--control", "constant:1000", "--set", "R_bat=0"], "R_bat"),
        (["modes", "--set", "K_e=0.3"], "electrical"),
        (["study", "rig-efficiency", "--preset", "wang_hybrid"], "electrical"),
    ],
)
def test_chain_bad_input(args, needle):
    res = runner.invoke(app, args)
    assert res.exit_code == 2, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and needle.lower() in lines[0].lower(), res.stderr


def test_rig_efficiency_study(tmp_path):
    d = invoke_json("study", "rig-efficiency", "--duration", "1.5", "--output", str(tmp_path))
    assert [r["frequency_hz"] for r in d["power"]] == [1.5, 2.0, 3.0, 4.0]
    assert [r["measured_power_in_w"] for r in d["power"]] == [1.61, 2.17, 3.66, 4.02]  # theory §6 table
    assert [r["measured_emd"] for r in d["loops"]] == [1146.0, 1150.0, 1127.0]
    for r in d["power"]:
        assert 0 < r["efficiency_dcdc"] < 1  # a passive chain cannot create energy
    assert (tmp_path / "report.html").exists() and (tmp_path / "rig_power.csv").exists()
    html = (tmp_path / "report.html").read_text()
    assert html.count("<svg") >= 3
