"""The averaged harvesting chain at every corner of a vehicle (harvesting/corners_chain.py, theory §3.6).

Oracles: the one-corner vehicle against today's quarter-car chain (simulate_averaged; both with the DC side
explicit, ``circuit="explicit"``: the same step pieces); a full and a half car
whose corners decouple (dynamic index 1, no anti-roll bars, the same road under every wheel) against one
quarter-car chain per corner; a motion ratio against the quarter car it is equivalent to; the ledgers (energy
conservation) per corner and in total.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from regensus.errors import ParameterError, SettingsError
from regensus.harvesting.chain import simulate_averaged
from regensus.harvesting.corners_chain import simulate_vehicle_chain
from regensus.harvesting.guards import AVERAGED_LEDGER_BOUND
from regensus.harvesting.layout import Rec
from regensus.harvesting.references import ConstantDamping, law_control
from regensus.mechanics.control_laws import parse_law
from regensus.mechanics.quarter_car import QuarterCar
from regensus.mechanics.vehicle import Vehicle
from regensus.parameters.presets import electrical_parameters
from regensus.roads import ISO8608Road
from regensus.roads.deterministic import Sine

EL = electrical_parameters("li2019_rig")


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def _decoupled(model="full", **extra) -> Vehicle:
    """generic_sedan_chain with dynamic index 1 (I_y = m_s l_f l_r) and no anti-roll bars: its corners decouple
    into quarter cars (each the corner's static share of the body) under the same road at every wheel."""
    v = Vehicle.from_preset("generic_sedan_chain", model)
    p = v.params
    return v.with_overrides(I_y=p.m_s * p.l_f * p.l_r, k_arb_f=0.0, k_arb_r=0.0, **extra)


# ------------------------------------------------------------------------------------- one corner
@pytest.mark.parametrize(
    "label, overrides, control, duration",
    [
        ("constant", {}, ConstantDamping(1000.0), 2.0),
        ("friction", {"F_c": 20.0}, ConstantDamping(1000.0), 2.0),
        ("skyhook", {}, law_control(parse_law("skyhook:2500")), 0.5),
    ],
)
def test_one_corner_vehicle_is_the_quarter_car_chain(label, overrides, control, duration):
    car = QuarterCar.from_preset("li2019_rig", **overrides)
    road = ISO8608Road("C", 20.0, seed=3)
    v = simulate_vehicle_chain(car, road, duration, control=control, electrical=EL, circuit="explicit")
    q = simulate_averaged(car, EL, road, control, duration)
    a, b = v.corners["qc"].record, q.record
    peak = float(np.max(np.abs(b[:, Rec.p_gen])))
    # 1e-12 of the peak generator power (the bound for the one-corner vehicle; measured ~1e-16: the same
    # step pieces, only M⁻¹ formed by np.linalg.inv instead of 1/det)
    assert np.max(np.abs(a[:, Rec.p_gen] - b[:, Rec.p_gen])) <= 1e-12 * peak
    assert np.max(np.abs(a[:, Rec.p_out] - b[:, Rec.p_out])) <= 1e-12 * peak
    # the stored energy to 1e-12 of itself (same bound)
    e_v, e_q = v.corners["qc"].ledger["store"], q.ledger["store"]
    assert abs(e_v - e_q) <= 1e-12 * abs(e_q)
    assert v.energy_stored_j == pytest.approx(e_q, rel=1e-12)


# ------------------------------------------------------------------------------------- decoupled corners
@pytest.mark.parametrize("model", ["full", "half"])
def test_decoupled_car_splits_into_quarter_car_chains(model):
    v = _decoupled(model)
    road = Sine(0.01, 2.0)  # a road in time: every wheel in phase (the same road under each)
    r = simulate_vehicle_chain(v, road, 2.0, control="constant:1500", circuit="explicit")
    for c, res in r.corners.items():
        qc = QuarterCar(v.params.corner(c[0]))
        q = simulate_averaged(qc, v.electrical, road, ConstantDamping(1500.0), 2.0, step_s=r.step_s)
        # the corner's stored energy and generator work equal the quarter car's to 1e-11 (rounding of the 7- or
        # 4-DOF mass matrix's inverse against the quarter car's 1/det, carried through the DCM/CCM decisions;
        # measured ~1e-15)
        assert res.ledger["store"] == pytest.approx(q.ledger["store"], rel=1e-11)
        assert res.ledger["generator"] == pytest.approx(q.ledger["generator"], rel=1e-11)
        assert res.ledger["road_work"] == pytest.approx(q.ledger["road_work"], rel=1e-11)
        assert r.emds[c] == (1 if model == "full" else 2)
    # the total counts every EMD (the half car's axle corner is two)
    total = sum(r.emds[c] * res.ledger["store"] for c, res in r.corners.items())
    assert r.energy_stored_j == pytest.approx(total, rel=1e-12)


def test_decoupled_car_skyhook_reads_the_body_above_each_corner():
    v = _decoupled()
    road = Sine(0.01, 1.5)
    ctl = law_control(parse_law("skyhook:2500"))
    r = simulate_vehicle_chain(v, road, 0.6, control=ctl, circuit="explicit")
    for c in ("fl", "rr"):
        q = simulate_averaged(QuarterCar(v.params.corner(c[0])), v.electrical, road, ctl, 0.6, step_s=r.step_s)
        # the law on the body point above the corner = the quarter car's body: 1e-11 (as above, measured ~1e-15)
        assert r.corners[c].ledger["store"] == pytest.approx(q.ledger["store"], rel=1e-11)


def test_motion_ratio_is_the_equivalent_quarter_car():
    """A corner of motion ratio r with lead l and reference C is the quarter car at the wheel with lead l/r (rotor
    speed G r ṡ), k_s r², c_s r² (b = J (2π r/l)² follows) and reference r² C (the same torque), theory §3.6."""
    r_m = 0.8
    v = _decoupled(motion_ratio_f=r_m, motion_ratio_r=r_m)
    road = Sine(0.01, 2.0)
    res = simulate_vehicle_chain(v, road, 1.5, control="constant:1500", circuit="explicit")
    p = v.params.corner("f")
    qc = QuarterCar(p.with_overrides({"lead": p.lead / r_m, "k_s": p.k_s * r_m**2, "c_s": p.c_s * r_m**2}))
    assert qc.params.inertance == pytest.approx(p.inertance * r_m**2, rel=1e-12)
    q = simulate_averaged(qc, v.electrical, road, ConstantDamping(1500.0 * r_m**2), 1.5, step_s=res.step_s)
    # 1e-11 as the decoupled car above (rounding only)
    assert res.corners["fl"].ledger["store"] == pytest.approx(q.ledger["store"], rel=1e-11)
    assert res.corners["fl"].ledger["road_work"] == pytest.approx(q.ledger["road_work"], rel=1e-11)


# ------------------------------------------------------------------------------------- ledgers
def test_full_car_ledgers_close_per_corner_and_in_total():
    v = Vehicle.from_preset("generic_sedan_chain")
    r = simulate_vehicle_chain(v, ISO8608Road("C", 20.0, seed=5), 8.0, control="constant:1000", tracks="isotropic")
    # the quarter car's chain bound (AVERAGED_LEDGER_BOUND, guards.py); the midpoint rule's O(h²) error gives
    # ~1e-5 here, so a tenth of the bound leaves room only for a real leak
    assert 0.0 < r.ledger["relative_residual"] < 0.1 * AVERAGED_LEDGER_BOUND
    for res in r.corners.values():
        assert 0.0 < res.ledger["relative_residual"] < 0.1 * AVERAGED_LEDGER_BOUND
    # the vehicle's ledger is the corners' rows summed (store, losses), with the vehicle's stored energy
    assert r.ledger["store"] == pytest.approx(sum(x.ledger["store"] for x in r.corners.values()), rel=1e-12)
    assert r.ledger["road_work"] == pytest.approx(sum(x.ledger["road_work"] for x in r.corners.values()), rel=1e-12)
    s = r.summary()
    assert set(s["corners"]) == {"fl", "fr", "rl", "rr"}
    for key in ("power_in_w", "power_stored_w", "efficiency_system", "energy_relative_residual"):
        assert np.isfinite(s[key]) and all(np.isfinite(c[key]) for c in s["corners"].values())
    # efficiency: stored power below the generators' (losses), the stores' terminals over the shafts' power
    assert 0.0 < s["power_stored_w"] < s["power_out_w"] < s["power_in_w"]
    assert 0.0 < s["efficiency_system"] < 1.0


def test_per_corner_controls_and_electrical():
    v = Vehicle.from_preset("generic_sedan_chain", "half")
    r = simulate_vehicle_chain(
        v, Sine(0.01, 2.0), 1.0, control={"f": "constant:1800", "r": "constant:800"}, electrical={"f": EL, "r": EL}
    )
    # each corner's controller holds its own reference: T_ref = ω C / G² at every row's first step (theory §3.3),
    # to rounding (1e-12 of the largest)
    G = 2 * np.pi / v.params.lead_f
    for c, C in (("f", 1800.0), ("r", 800.0)):
        sig = r.corners[c].signals
        want = sig["omega"] * C / G**2
        assert np.max(np.abs(sig["torque_ref"] - want)) <= 1e-12 * np.max(np.abs(want))
    with pytest.raises(SettingsError, match="no control for r"):
        simulate_vehicle_chain(v, Sine(0.01, 2.0), 1.0, control={"f": "constant:1800"})


def test_refusals_name_the_corner():
    with pytest.raises(ParameterError, match="no harvesting chain"):
        simulate_vehicle_chain(Vehicle.from_preset("generic_sedan_emd"), Sine(0.01, 2.0), 1.0, control="constant:1")
    with pytest.raises(SettingsError, match="piecewise"):
        simulate_vehicle_chain(Vehicle.from_preset("generic_sedan_chain"), Sine(0.01, 2.0), 1.0,
                               control="piecewise:0:100,0.5:200")  # fmt: skip
    with pytest.raises(ParameterError, match="corner rl: .*stroke_max"):
        simulate_vehicle_chain(Vehicle.from_preset("generic_sedan_chain", stroke_max_r=0.05),
                               Sine(0.01, 2.0), 1.0, control="constant:1000")  # fmt: skip


def test_preset_is_the_emd_sedan_with_a_chain():
    from regensus.parameters.presets import load_preset

    chain, emd = load_preset("generic_sedan_chain"), load_preset("generic_sedan_emd")
    assert chain.model == "vehicle" and chain.electrical is not None
    assert chain.parameters == emd.parameters  # the linear vehicle analyses see generic_sedan_emd
    # li2019_rig's chain, with the machine's rating added (theory §3.6; the rig's own dynamometer point exceeds it)
    ratings = {"P_rated": 400.0, "T_rated": 1.27, "omega_max_rated": 628.0}
    assert {k: getattr(chain.electrical, k) for k in ratings} == ratings
    assert chain.electrical.model_copy(update=dict.fromkeys(ratings)) == electrical_parameters("li2019_rig")
    assert all(chain.sources.get(k) for k in chain.electrical.model_fields_set)  # every value has its source
    assert {"K_e", "r_s", "V_oc"} <= chain.assumed


@pytest.mark.parametrize("control", ["constant:1500", "skyhook:2500"])
def test_decoupled_car_on_a_bump_with_friction(control):
    """The bump in space reaches the rear axle (l_f + l_r)/u later: each corner is the quarter car on the bump
    started that much later; with the mechanism's friction at every corner (F_c 20 N, theory §10)."""
    from regensus.roads.deterministic import Bump

    v = _decoupled(F_c_f=20.0, F_c_r=20.0)
    u, t0 = 10.0, 0.05
    r = simulate_vehicle_chain(v, Bump(0.03, 0.5, u, t0), 0.8, control=control, circuit="explicit")
    delay = v.params.wheelbase / u
    ctl = ConstantDamping(1500.0) if control.startswith("constant") else law_control(parse_law(control))
    for c in ("fl", "rr"):
        bump = Bump(0.03, 0.5, u, t0 + (delay if c[0] == "r" else 0.0))
        q = simulate_averaged(QuarterCar(v.params.corner(c[0])), v.electrical, bump, ctl, 0.8, step_s=r.step_s)
        # stored, friction and road energy to 1e-11 (rounding; the rear bump's start time t0 + L/u against the
        # delayed sampling t − L/u differs in the last bits; measured ~3e-15)
        for row in ("store", "friction", "road_work"):
            assert r.corners[c].ledger[row] == pytest.approx(q.ledger[row], rel=1e-11), row
        assert r.corners[c].ledger["friction"] > 0


def test_blocked_run_is_the_unblocked_one(monkeypatch):
    """A run in blocks (the progress bar's) carries every state across the block edges: the same record as one call
    (bit for bit expected; asserted to 1e-15 of the peak)."""
    from regensus.harvesting import chain as ch

    v = Vehicle.from_preset("generic_sedan_chain", "half")
    road = ISO8608Road("C", 20.0, seed=2)
    one = simulate_vehicle_chain(v, road, 0.5, control="skyhook:2500")
    monkeypatch.setattr(ch, "PROGRESS_MIN_S", 0.0)
    monkeypatch.setattr(ch, "PROGRESS_BLOCK_S", 1e-3)
    assert len(ch.progress_blocks(25000, 2 * 250e-9, True, 50)) > 3  # it does run in blocks
    blocks = simulate_vehicle_chain(v, road, 0.5, control="skyhook:2500", progress=True)
    for c in ("f", "r"):
        a, b = one.corners[c].record, blocks.corners[c].record
        assert np.max(np.abs(a - b)) <= 1e-15 * np.max(np.abs(a))
