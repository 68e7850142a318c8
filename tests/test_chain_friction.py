"""The damper mechanism's friction in the harvesting chain's quarter car (issue 13, theory §10): the Coulomb and
viscous friction ``F_f = F_c tanh(ṡ/v_ε) + c_fric ṡ`` between body and wheel at both fidelities, its own ledger
row, the loop work of a sine stroke, the two fidelities' agreement, and the default run unchanged."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

import regensus as rs
from cli_helpers import run_json
from regensus.harvesting import simulate_harvester
from regensus.harvesting.guards import AVERAGED_LEDGER_BOUND, SWITCHED_LEDGER_BOUND
from regensus.harvesting.references import ConstantDamping
from regensus.parameters.presets import electrical_parameters
from regensus.roads import Sine

# the 470 µF DC link the preset had before issue 22: its 0.2 ms averaged step divides 1 s into whole rows, so the 1 s
# run's record is the longer run's first second bit for bit (the preset's 22 µF link takes 33 µs steps)
EL = electrical_parameters("li2019_rig", {"C_in": 470e-6})
F_HZ = 3.0
OMEGA = 2 * math.pi * F_HZ
GOLDEN = Path(__file__).parent / "golden"
FIDELITIES = ["switched", "averaged"]


def stiff_car(**friction):
    """The rig with a 2000 kg body on a 1e7 N/m tire (as tests/test_chain_limits.py): the wheel follows the road and
    the body barely moves, so the stroke is nearly the road's sine."""
    return rs.QuarterCar.from_preset("li2019_rig", m_s=2000.0, k_t=1e7, **friction)


def fundamental(t, s):
    """Amplitude of the 3 Hz component of ``s`` (least squares beside an offset and a linear drift: the heavy body's
    slow mode still settles)."""
    A = np.column_stack([np.sin(OMEGA * t), np.cos(OMEGA * t), np.ones_like(t), t])
    c = np.linalg.lstsq(A, s, rcond=None)[0]
    return math.hypot(c[0], c[1])


@pytest.mark.parametrize("fidelity", FIDELITIES)
@pytest.mark.parametrize("c_fric", [0.0, 200.0])
def test_friction_loss_is_the_loop_work(fidelity, c_fric):
    # the ledger's friction row over n = 3 whole periods: the difference of two runs of 1 s and 1 s + 3 periods (the
    # kernels are causal: the longer run's first second is the shorter run, checked bit for bit)
    car = stiff_car(F_c=3.44, c_fric=c_fric)
    d1, n = 1.0, 3
    a = simulate_harvester(car, EL, Sine(0.004, F_HZ), ConstantDamping(1000.0), d1, fidelity=fidelity)
    b = simulate_harvester(car, EL, Sine(0.004, F_HZ), ConstantDamping(1000.0), d1 + n / F_HZ, fidelity=fidelity)
    assert np.array_equal(a.signals["p_gen"], b.signals["p_gen"][: a.signals["p_gen"].size])
    loss = b.ledger["friction"] - a.ledger["friction"]
    m = b.signals["t_s"] >= d1 - 1e-12
    x = fundamental(b.signals["t_s"][m], b.signals["stroke"][m])
    v_eps = car.params.friction_smoothing_m_s
    smoothing = math.pi**2 * v_eps**2 / (24 * x**2 * OMEGA**2)
    # oracle: per cycle of a sine stroke X sin ωt the loop work of F_c tanh(ṡ/v_ε) is 4 F_c X (1 − π² v_ε²/(24 X² ω²))
    # (closed form, next term O((v_ε/ωX)⁴) ≈ 3e-5 here) and that of c_fric ṡ is π c_fric ω X². Tolerance 3e-3
    # (measured 0.5e-3…1.4e-3): the stroke is not quite a sine (the body moves 2.6 %, the bridge's torque pulses)
    # and drifts slowly; the smoothing's correction itself is 6.9e-3, so the test sees it
    exact = n * (4 * 3.44 * x * (1 - smoothing) + math.pi * c_fric * OMEGA * x * x)
    assert smoothing > 2 * 3e-3
    assert loss == pytest.approx(exact, rel=3e-3)


@pytest.mark.parametrize("fidelity", FIDELITIES)
def test_ledger_closes_with_friction(fidelity):
    # a large friction (20 N, c_fric 300 N·s/m: 29 % of the road's work) on the rig itself
    car = rs.QuarterCar.from_preset("li2019_rig", F_c=20.0, c_fric=300.0)
    r = simulate_harvester(car, EL, Sine(0.008, F_HZ), ConstantDamping(1000.0), 2.0, fidelity=fidelity)
    led = r.ledger
    assert led["friction"] > 0.1 * led["road_work"]  # the friction is a large term of the balance
    # oracle: conservation of energy, road work = stored change + every loss (friction its own row) + the store;
    # the same bounds as without friction (measured 1.5e-4 switched, 8.2e-4 averaged)
    bound = SWITCHED_LEDGER_BOUND if fidelity == "switched" else AVERAGED_LEDGER_BOUND
    assert led["relative_residual"] < bound / 2
    # the row against an independent sum: Σ F_f ṡ Δt over the record's rows (period or row means of F_f and ṡ;
    # tolerance 1e-3, the mean of a product against the product of means, measured 1.3e-6 switched, 4.8e-5 averaged)
    dt = np.diff(np.append(r.signals["t_s"], 2.0))
    direct = float(np.sum(r.signals["force_fric"] * r.signals["v_rel"] * dt))
    assert led["friction"] == pytest.approx(direct, rel=1e-3)


def test_fidelities_agree_with_friction():
    car = rs.QuarterCar.from_preset("li2019_rig", F_c=3.44)
    el = electrical_parameters("li2019_rig")  # the preset's chain, whose loop tracks (on 470 µF P_in is 3.2 % apart)
    sw = simulate_harvester(car, el, Sine(0.008, F_HZ), ConstantDamping(1000.0), 3.0)
    av = simulate_harvester(car, el, Sine(0.008, F_HZ), ConstantDamping(1000.0), 3.0, fidelity="averaged")
    # oracle: the switched model; the repo's tolerances for the averaged model (tests/test_averaged.py: P_in 3 %,
    # c_eq 4 %; measured −0.16 % and −0.04 %), the friction being the same law in the same shared mechanics
    assert av.power_in_w == pytest.approx(sw.power_in_w, rel=0.03)
    assert av.equivalent_damping == pytest.approx(sw.equivalent_damping, rel=0.04)
    # the friction's part of c_eq at both: 4 F_c/(π ω X) (1 − smoothing) on the run's own stroke; tolerance 3 % (the
    # stroke's harmonics and drift, measured −1.6 % at both)
    for r in (sw, av):
        m = r.window_rows
        x = fundamental(r.signals["t_s"][m], r.signals["stroke"][m])
        v_ratio = car.params.friction_smoothing_m_s / (OMEGA * x)
        exact = 4 * 3.44 / (math.pi * OMEGA * x) * (1 - math.pi**2 / 24 * v_ratio**2)
        assert r.friction_equivalent_damping == pytest.approx(exact, rel=0.03)


@pytest.mark.parametrize("fidelity", FIDELITIES)
def test_no_friction_is_the_frictionless_chain(fidelity):
    # oracles: (1) the golden outputs recorded before the friction existed (tests/golden/simulate_<fidelity>.json),
    # at the golden files' tolerance for the chain commands (test_golden_cli.COMMAND_RTOL: 1e-5, since another
    # CPU's kernels can move one branch decision of the chain); (2) in this process, F_c = 0 given explicitly is the
    # default run bit for bit (the same kernels, the same inputs: on one machine identity is the property);
    # the friction row exactly 0
    from test_golden_cli import assert_matches

    name = f"simulate_{fidelity}"
    ref = json.loads((GOLDEN / f"{name}.json").read_text())
    duration = "1" if fidelity == "switched" else "2"
    args = ["simulate", "--preset", "li2019_rig", "--road", "sine:3:0.008", "--control", "constant:1000",
            "--fidelity", fidelity, "--duration", duration]  # fmt: skip
    got = run_json(*args)
    keys = ("power_in_w", "power_out_w", "equivalent_damping", "energy_residual_j", "energy_relative_residual")
    assert_matches({k: got[k] for k in keys}, {k: ref[k] for k in keys}, name)
    explicit = run_json(*args, "--set", "F_c=0")
    for key in keys:
        assert explicit[key] == got[key]
    assert got["energy"]["friction"] == 0.0


@pytest.mark.parametrize("fidelity", FIDELITIES)
def test_cli_runs_the_chain_with_friction(fidelity):
    # the command: accepted now, with the friction in the energy ledger
    d = run_json(
        "simulate", "--preset", "li2019_rig", "--road", "sine:3:0.004", "--control", "constant:1000",
        "--set", "F_c=3.44", "--fidelity", fidelity,
    )  # fmt: skip
    renamed = {k.split(".", 1)[1] for k in d["deprecated_keys"].values() if k.startswith("energy.")}
    e = {k: v for k, v in d["energy"].items() if k not in renamed}  # the old names (each row once)
    assert e["friction"] > 0
    # the row is part of the balance: the residual recomputed from the rows is the reported one (1e-9 J)
    losses = sum(v for k, v in e.items() if k not in ("road_work", "generator", "store", "stored_change",
                                                        "residual", "relative_residual"))  # fmt: skip
    assert e["road_work"] - e["stored_change"] - losses - e["store"] == pytest.approx(e["residual"], abs=1e-9)
    bound = SWITCHED_LEDGER_BOUND if fidelity == "switched" else AVERAGED_LEDGER_BOUND
    assert d["energy_relative_residual"] < bound
