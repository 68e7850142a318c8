"""Cases a hostile-user pass found after the first round of guards: each now answers correctly or refuses."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from typer.testing import CliRunner

import regensus as rs
from cli_helpers import run_json
from regensus.cli import app
from regensus.errors import ParameterError, PlausibilityWarning, RegensusError, SettingsError
from regensus.mechanics.time_domain import LEDGER_RESIDUAL_BOUND, simulate_samples
from regensus.parameters.suspension import make_parameters
from regensus.roads import Profile

CAR = rs.QuarterCar.from_preset("li2019_car")


def test_long_averaged_chain_run_answers():
    # 410 s raised OverflowError in the steady-state rule (e^{L/τ} − 1 overflowed): now an answer
    data = run_json(
        "simulate", "--preset", "li2019_rig", "--road", "sine:3:0.008", "--control", "constant:1000",
        "--fidelity", "averaged", "--duration", "410",
    )  # fmt: skip
    assert 0 < data["efficiency_dcdc"] <= 1  # a bounded efficiency (the chain's own check, theory §3.4)


@pytest.mark.parametrize(
    "call",
    [
        lambda: make_parameters({"m_s": np.bool_(True), "m_u": 40, "k_s": 2e4, "k_t": 2e5}),
        lambda: CAR.params.with_overrides(m_s=np.bool_(True)),
        lambda: rs.harmonic_response(CAR.params, True, 0.01),
        lambda: rs.harmonic_response(CAR.params, 1.0, True),
        lambda: rs.harmonic_response(CAR.params, np.bool_(True), 0.01),
        lambda: rs.natural_frequencies(300, 40, 2e4, 2e5, b=True),
    ],
)
def test_booleans_are_not_numbers(call):
    with pytest.raises(RegensusError):
        call()


def test_toml_true_is_not_one_kilogram(tmp_path):
    sc = tmp_path / "sc.toml"
    sc.write_text('title = "x"\n[[suspensions]]\nlabel = "x"\npreset = "li2019_car"\nset = { m_s = true }\n')
    res = CliRunner().invoke(app, ["run", str(sc), "--output", str(tmp_path / "o"), "--json"])
    assert res.exit_code == 2 and "boolean" in res.stderr, res.output


@pytest.mark.parametrize(
    "args", [(-1, 1, 1, 1), (0, 0, 0, 0), (np.inf, 40, 2e4, 2e5), (np.nan, 40, 2e4, 2e5), (300, 40, 2e4, 2e5, -1e9)]
)
def test_natural_frequencies_refuse_non_physical_values(args):
    with pytest.raises(ParameterError):
        rs.natural_frequencies(*args)


@pytest.mark.parametrize("height", [0.05, 1e-3, 5.0])
def test_flat_road_at_an_offset_gives_zero_response(height):
    # a constant road at static equilibrium moves nothing (oracle: the exact solution is rest);
    # the ledger's energy scale no longer lets rounding of the offset fail the check
    t = np.arange(5001) / 1000.0
    r = simulate_samples(CAR, t, np.full_like(t, height))
    assert r.energy.relative_residual <= LEDGER_RESIDUAL_BOUND
    assert r.mean_power_motor_w < 1e-20 and r.rms("body_acceleration") < 1e-10 * max(height, 1.0)


def test_profile_height_variation_is_bounded(tmp_path):
    d = np.arange(0, 200, 0.1)
    (tmp_path / "huge.csv").write_text("\n".join(f"{x},{1e6 * np.sin(0.1 * i)}" for i, x in enumerate(d)))
    (tmp_path / "offset.csv").write_text("\n".join(f"{x},{1000 + 0.01 * np.sin(0.1 * i)}" for i, x in enumerate(d)))
    with pytest.raises(SettingsError):
        Profile.from_csv(tmp_path / "huge.csv", 10.0).check_bounds()
    Profile.from_csv(tmp_path / "offset.csv", 10.0).check_bounds()  # an elevation offset is not an amplitude


def test_sine_near_nyquist_warns_of_the_hold_loss():
    # sinc⁴(f/fs): at 250 Hz and 1 kHz the piecewise-linear road keeps ~66 % of the sine's power
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rs.simulate(CAR, rs.roads.Sine(0.001, 250.0), 0.2)
    msgs = [str(w.message) for w in caught if issubclass(w.category, PlausibilityWarning)]
    assert any("65.7%" in m and "raise the sample rate" in m for m in msgs), msgs


def test_state_of_charge_beyond_one_warns():
    data = run_json(
        "simulate", "--preset", "li2019_rig", "--road", "sine:3:0.008", "--duration", "1", "--control",
        "constant:1000", "--set", "Q_bat=1e-9",
    )  # fmt: skip
    assert data["state_of_charge_end"] > 1 and any("state of charge" in w for w in data["warnings"])
