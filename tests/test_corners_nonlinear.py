"""The nonlinear engine of the body on corners (theory §9.7): oracles.

a. the one-corner vehicle (a QuarterCar) through simulate_vehicle_nonlinear against simulate_nonlinear (both on the
   one integrator since issue 21: these check the two front ends' state, ledger and force mappings; the engine's
   own oracles are tests/test_one_integrator.py: main's former integrate_foh recorded, and solve_ivp DOP853);
b. a full car of dynamic index 1 without anti-roll bars on identical tracks splits into quarter cars (also through a
   motion ratio r != 1, against the quarter car with the wheel-side equivalent elements);
c. a full car with friction, bilinear dampers, anti-roll bars and r != 1 on two different tracks against scipy's
   DOP853 on an independent numpy right-hand side written from the equations of theory §9.7;
d. every ledger closes per corner and in total, and the body-work rows sum to the body's energy change;
e. the linear full car through the engine against the exact first-order-hold stepping.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from regensus.mechanics.control_laws import DampingLaw
from regensus.mechanics.nonlinear import NONLINEAR_LEDGER_BOUND, simulate_nonlinear, simulate_nonlinear_samples
from regensus.mechanics.quarter_car import QuarterCar
from regensus.mechanics.vehicle import Vehicle
from regensus.mechanics.vehicle_nonlinear import simulate_vehicle_nonlinear
from regensus.mechanics.vehicle_time import simulate_vehicle
from regensus.roads.deterministic import Bump
from regensus.roads.iso8608 import ISO8608Road

pytestmark = pytest.mark.filterwarnings("ignore::regensus.errors.PlausibilityWarning")

BUMP = Bump(0.06, 2.0, 10.0, 0.1)


def _qc():
    return QuarterCar.from_preset("li2019_car", F_c=40.0, stroke_max=0.03, k_stop=2e5, c_s_comp=800.0, c_s_reb=2000.0)


def _peak_error(a, b):
    """max |a − b| over the samples, relative to each column's peak, the largest over the columns."""
    return float(np.max(np.max(np.abs(a - b), axis=0) / np.maximum(np.max(np.abs(b), axis=0), 1e-300)))


# ----------------------------------------------------------------------------- a. one corner
def test_one_corner_reproduces_the_quarter_car_passive():
    car = _qc()
    a = simulate_nonlinear(car, BUMP, 1.5, 1000.0)
    b = simulate_vehicle_nonlinear(car, BUMP, 1.5, 1000.0)
    # the engine's state is [x_s, x_u, v_s, v_u]; the quarter car's [x_s, v_s, x_u, v_u]
    # tolerance 1e-12 of each state's peak (the brief; measured 6.6e-15): the same step sequence (steps, stop
    # contacts equal), the only difference the rounding of M⁻¹ against the closed form of the accelerations
    assert b.steps == a.steps and b.stop_contacts == a.stop_contacts > 0
    assert _peak_error(b.states, a.states[:, [0, 2, 1, 3]]) < 1e-12
    # ledger rows to 1e-12 relative (same quadrature on the same steps)
    for row in ("dissipated_motor_j", "dissipated_friction_j", "dissipated_damper_j", "road_work_j"):
        assert float(getattr(b.ledger, row)[0]) == pytest.approx(getattr(a.energy, row), rel=1e-12)
    # the element forces at the samples: the same routine on the same states
    np.testing.assert_allclose(
        b.forces["friction"][:, 0],
        a["power_friction_w"] / np.where((v := a.states[:, 3] - a.states[:, 1]) == 0, 1.0, v),
        rtol=1e-9,
        atol=1e-9 * 40.0,
    )


@pytest.mark.parametrize(
    "law",
    [
        DampingLaw("skyhook", (2500.0,)),
        DampingLaw("hybrid", (2000.0, 1000.0)),
        DampingLaw("groundhook", (1500.0,)),
        DampingLaw("add", (3000.0,), c_max=3000.0),
    ],
    ids=lambda law: law.law,
)
def test_one_corner_reproduces_the_quarter_car_with_a_law(law):
    """A law's switches (skyhook at ṡ = 0 and v_s = 0, ADD's on/off) amplify rounding: the quarter car against
    itself with its road perturbed by ±1, 2 ulp differs by up to 4e-9 (skyhook), 2e-12 (hybrid), 1e-10
    (groundhook), 1e-7 (ADD) of the peak on this bump (measured). The engine, whose only difference is the
    rounding of the accelerations (M⁻¹ products against the closed form), must stay within 3x that spread (the
    1e-12 of the brief holds without a law, above; with a switching law the quarter car is not reproducible
    to 1e-12 even by itself)."""
    car = _qc()
    a = simulate_nonlinear(car, BUMP, 1.5, 1000.0, law=law)
    b = simulate_vehicle_nonlinear(car, BUMP, 1.5, 1000.0, law=law)
    spread = max(
        _peak_error(simulate_nonlinear_samples(car, a.time_s, a.road_m * (1 + f * 2**-52), law=law).states, a.states)
        for f in (1, -1, 2)
    )
    assert spread > 0.0  # the oracle's spread is measurable
    assert _peak_error(b.states, a.states[:, [0, 2, 1, 3]]) <= 3 * spread
    # EM energy to 1e-6 relative (the ledger's own bound), whatever the spread
    assert float(b.ledger.dissipated_motor_j[0]) == pytest.approx(a.energy.dissipated_motor_j, rel=1e-6)


# ----------------------------------------------------------------------------- b. the split
def _index_one(**over):
    """generic_sedan with dynamic index 1 (I_y = m_s l_f l_r), no anti-roll bars."""
    v = Vehicle.from_preset("generic_sedan", k_arb_f=0.0, k_arb_r=0.0, **over)
    p = v.params
    return v.with_overrides(I_y=p.m_s * p.l_f * p.l_r)


def _equivalent_quarter(params, r: float) -> QuarterCar:
    """The quarter car at the wheel of a corner with motion ratio r (theory §9.7): rates r², forces r, the
    friction's smoothing and the stops' travel 1/r."""
    over = dict(
        k_s=r * r * params.k_s,
        c_s=r * r * params.c_s,
        c_e=r * r * params.em_damping,
        F_c=r * params.F_c,
        friction_smoothing_m_s=params.friction_smoothing_m_s / r,
        c_fric=r * r * params.c_fric,
        k_stop=r * r * params.k_stop,
    )
    if params.stroke_max is not None:
        over["stroke_max"] = params.stroke_max / r
    d = {**params.model_dump(), **over}
    for k in ("lead", "J_M", "J_S", "k_e", "k_f", "R_int", "R_load", "b"):
        d.pop(k, None)
    from regensus.parameters.suspension import make_parameters

    return QuarterCar(make_parameters({k: v for k, v in d.items() if v is not None}), "equivalent")


@pytest.mark.parametrize(
    ("over", "law"),
    [
        (dict(F_c_f=30.0, F_c_r=30.0, c_e_f=800.0, c_e_r=800.0), None),  # friction
        (dict(stroke_max_f=0.02, stroke_max_r=0.02, k_stop_f=2e5, k_stop_r=2e5, c_e_f=800.0, c_e_r=800.0), None),
        (dict(F_c_f=20.0, F_c_r=20.0), DampingLaw("skyhook", (2000.0,))),  # skyhook
        # a motion ratio: the front corner's elements at the damper, the equivalent quarter car's at the wheel
        (dict(motion_ratio_f=0.7, F_c_f=30.0, c_e_f=1500.0, stroke_max_f=0.015, k_stop_f=3e5, c_e_r=800.0), None),
        (dict(motion_ratio_f=0.8, F_c_f=20.0), DampingLaw("skyhook", (2000.0,))),
    ],
)
def test_index_one_full_car_splits_into_quarter_cars(over, law):
    v = _index_one(**over)
    rtol = 1e-11
    res = simulate_vehicle_nonlinear(v, BUMP, 1.2, 1000.0, law=law, rtol=rtol)
    assert res.stop_contacts > 0 or "stroke_max_f" not in over
    delay = v.params.wheelbase / BUMP.speed
    for i, c in enumerate(res.corners):
        ax = c[0]
        r = float(getattr(v.params, f"motion_ratio_{ax}"))
        qc = _equivalent_quarter(v.params.corner(ax), r)
        road = BUMP if ax == "f" else Bump(BUMP.height, BUMP.length, BUMP.speed, BUMP.start_time + delay)
        claw = (
            None
            if law is None
            else DampingLaw(law.law, tuple(r * r * g for g in law.gains), r * r * law.c_min, r * r * law.c_max)
        )
        q = simulate_nonlinear(qc, road, 1.2, 1000.0, law=claw, rtol=rtol)
        # tolerance 1e-7 relative: two integrations at rtol 1e-11 on different step sequences (the vehicle's steps
        # serve all corners), the rear road sampled as the delayed bump (rounding of t − τ); measured ≤ 3e-9
        for row in ("dissipated_motor_j", "dissipated_friction_j", "road_work_j"):
            ref = getattr(q.energy, row)
            assert float(getattr(res.ledger, row)[i]) == pytest.approx(
                ref, rel=1e-7, abs=1e-9 * abs(q.energy.road_work_j)
            ), (c, row)
        # the stroke at the wheel, 1e-7 of its peak
        assert _peak_error(res.stroke[:, i], q.states[:, 2] - q.states[:, 0]) < 1e-7
    # identical tracks, a symmetric car: no roll (rounding only)
    assert float(np.max(np.abs(res.states[:, 2]))) < 1e-12


def test_half_car_is_the_symmetric_full_car():
    """The half car (scale 2) on the mean of each axle's tracks equals a left-right symmetric full car on identical
    tracks (theory §9.1): each axle's energy is twice a corner's; tolerance 1e-7 (two integrations at rtol 1e-11)."""
    v = Vehicle.from_preset("generic_sedan", F_c_f=30.0, F_c_r=30.0, c_e_f=800.0, c_e_r=800.0, stroke_max_r=0.02)
    full = simulate_vehicle_nonlinear(v, BUMP, 1.0, 1000.0, rtol=1e-11)
    half = simulate_vehicle_nonlinear(v.half(), BUMP, 1.0, 1000.0, rtol=1e-11)
    for ax, (left, right) in (("f", (0, 1)), ("r", (2, 3))):
        j = half.corners.index(ax)
        for row in ("dissipated_motor_j", "dissipated_friction_j"):
            a = getattr(full.ledger, row)
            assert float(getattr(half.ledger, row)[j]) == pytest.approx(float(a[left] + a[right]), rel=1e-7)


# ----------------------------------------------------------------------------- c. DOP853
def _oracle_rhs(v: Vehicle, g: np.ndarray, hs: float):
    """An independent right-hand side of the full car (theory §9.1, §9.7), numpy, written from the equations:
    body heave, pitch, roll and four wheels; each corner's spring, bilinear damper, EM damper, friction at the damper
    through its motion ratio; the anti-roll bars on each axle's roll; the tire between wheel and road."""
    p = v.params
    a = np.array([p.l_f, p.l_f, -p.l_r, -p.l_r])
    e = np.array([p.w_f, -p.w_f, p.w_r, -p.w_r]) / 2
    ax = ["f", "f", "r", "r"]
    par = {k: np.array([getattr(p, f"{k}_{x}") for x in ax]) for k in ("m_u", "k_s", "k_t", "c_t", "F_c", "c_s")}
    cpar = [p.corner(x) for x in ax]
    c_e = np.array([c.em_damping for c in cpar])
    c_comp = np.array([c.c_s if c.c_s_comp is None else c.c_s_comp for c in cpar])
    c_reb = np.array([c.c_s if c.c_s_reb is None else c.c_s_reb for c in cpar])
    v_eps = np.array([c.friction_smoothing_m_s for c in cpar])
    r = np.array([getattr(p, f"motion_ratio_{x}") for x in ax])
    m_body = np.array([p.m_s, p.I_y, p.I_x])
    arb = [(p.k_arb_f, p.w_f, 0, 1), (p.k_arb_r, p.w_r, 2, 3)]

    def rhs(t, y):
        z, th, ph = y[0:3]
        zu = y[3:7]
        vz, vth, vph = y[7:10]
        vu = y[10:14]
        zb = z + a * th + e * ph
        vb = vz + a * vth + e * vph
        s, sd = zu - zb, vu - vb
        k = min(int(t / hs), g.shape[0] - 2)
        tau = t - k * hs
        slope = (g[k + 1] - g[k]) / hs
        road = g[k] + slope * tau
        ds, dv = r * s, r * sd  # at the damper
        passive = np.where(dv > 0, c_comp, c_reb) * dv
        fd = passive + c_e * dv + par["F_c"] * np.tanh(dv / v_eps)
        f = r * (par["k_s"] * ds + fd)  # along the stroke at the wheel, pushing body and wheel apart
        for k_arb, w, i, j in arb:  # M_arb = k_arb (s_i − s_j)/w on the strokes ±1/w
            fa = k_arb * (s[i] - s[j]) / w**2
            f = f + np.array([fa if q == i else -fa if q == j else 0.0 for q in range(4)])
        tire = par["k_t"] * (road - zu) + par["c_t"] * (slope - vu)
        acc_b = np.array([np.sum(f), np.sum(a * f), np.sum(e * f)]) / m_body
        acc_u = (tire - f) / par["m_u"]
        return np.concatenate([y[7:14], acc_b, acc_u])

    return rhs


def test_full_car_with_friction_against_dop853():
    from scipy.integrate import solve_ivp

    v = Vehicle.from_preset(
        "generic_sedan",
        F_c_f=25.0,
        F_c_r=25.0,
        c_e_f=900.0,
        c_e_r=700.0,
        c_s_comp_f=1200.0,
        c_s_reb_f=2600.0,
        motion_ratio_f=0.75,
        motion_ratio_r=0.9,
    )
    road = ISO8608Road("C", 20.0, seed=3)
    res = simulate_vehicle_nonlinear(v, road, 0.25, 1000.0, tracks="independent", rtol=1e-11)
    g, hs = res.road_m, 1e-3
    assert float(np.max(np.abs(g[:, 0] - g[:, 1]))) > 1e-3  # two different tracks: roll and the bars act
    rhs = _oracle_rhs(v, g, hs)
    y = res.states[0].copy()
    out = [y]
    for k in range(g.shape[0] - 1):  # interval by interval: the road's slope jumps at every sample
        sol = solve_ivp(rhs, (k * hs, (k + 1) * hs), y, method="DOP853", rtol=1e-12, atol=1e-14)
        y = sol.y[:, -1]
        out.append(y)
    ref = np.array(out)
    # tolerance 1e-6 of the peak (the brief): the engine at rtol 1e-11 against DOP853 at rtol 1e-12
    err = np.max(np.abs(res.states - ref), axis=0) / np.max(np.abs(ref), axis=0)
    assert float(np.max(err)) < 1e-6, err


# ----------------------------------------------------------------------------- d. ledgers
@pytest.mark.parametrize(
    ("system", "law"),
    [
        (
            Vehicle.from_preset(
                "generic_sedan", F_c_f=20.0, F_c_r=20.0, stroke_max_f=0.01, k_stop_f=3e5, c_stop_f=500.0
            ),
            None,
        ),
        (Vehicle.from_preset("generic_sedan", F_c_f=20.0, motion_ratio_r=0.6, lead_f=0.01, J_M_f=1e-4), None),
        (Vehicle.from_preset("generic_sedan", F_c_r=20.0).half(), {"f": DampingLaw("add", (3000.0,), c_max=3000.0)}),
        (Vehicle.from_preset("generic_sedan"), DampingLaw("groundhook", (1500.0,))),
    ],
    ids=["stops+c_stop", "inerter+ratio", "half+add", "groundhook"],
)
def test_ledgers_close_per_corner_and_in_total(system, law):
    road = ISO8608Road("C", 20.0, seed=5)
    res = simulate_vehicle_nonlinear(system, road, 1.0, 1000.0, law=law, tracks=None)
    L = res.ledger
    # the conservation law, per corner and in total: measured ≤ 1e-8 at the default rtol; bound 1e-6 (the quarter
    # car's NONLINEAR_LEDGER_BOUND)
    assert L.relative_residual < NONLINEAR_LEDGER_BOUND
    assert float(np.max(L.corner_relative_residual)) < NONLINEAR_LEDGER_BOUND
    # the body-work rows sum to the body's Δ energy (kinetic with M0, the bars' ½ sᵀ K_arb s), formed here from the
    # states: tolerance 1e-6 of the run's energy scale
    from regensus.mechanics.corners import corner_layout

    lay = corner_layout(system)
    nb, n = lay.n_body, lay.n_dofs
    M0 = lay.mass - lay.stroke_map.T @ np.diag(lay.wheel_inertance()) @ lay.stroke_map

    def body(k):
        vb = res.states[k, n : n + nb]
        s = res.stroke[k]
        return 0.5 * vb @ M0[:nb, :nb] @ vb + 0.5 * s @ lay.anti_roll @ s

    scale = max(float(np.sum(np.abs(L.road_work_j))), float(np.sum(L.dissipated())))
    assert float(np.sum(L.body_work_j)) == pytest.approx(body(-1) - body(0), abs=1e-6 * scale)
    # the per-corner summary carries the quarter car's keys
    s = res.summary()
    for c in res.corners:
        for key in ("power_motor_mean_w", "energy_relative_residual", "power_friction_mean_w"):
            assert math.isfinite(s["corners"][c][key])


# ----------------------------------------------------------------------------- e. linear
def test_linear_full_car_against_exact_foh():
    v = Vehicle.from_preset("generic_sedan", c_e_f=600.0, c_e_r=500.0)
    road = ISO8608Road("C", 20.0, seed=2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        exact = simulate_vehicle(v, road, 2.0, 1000.0)
    res = simulate_vehicle_nonlinear(v, road, 2.0, 1000.0, rtol=1e-10)
    # tolerance 1e-7 of the largest state's peak: the integrator at rtol 1e-10 (measured 1.8e-9 at 1e-9) against
    # exact stepping; each state against the largest (roll is ~0 on identical tracks)
    X = exact.states
    assert float(np.max(np.abs(res.states - X)) / np.max(np.abs(X))) < 1e-7
    np.testing.assert_allclose(res.ledger.dissipated_motor_j, exact.ledger.dissipated_motor_j, rtol=1e-7)
    np.testing.assert_allclose(res.ledger.road_work_j, exact.ledger.road_work_j, rtol=1e-7)


def test_a_map_on_one_axle_is_packed_with_the_other_bilinear(tmp_path):
    """A force–velocity map on the front axle only (its coefficient row longer, the rear row padded): the map
    (−8, −8 c_reb), (0, 0), (8, 8 c_comp) gives c ṡ in the same operations as the bilinear damper (8 a power of 2:
    the slopes exact, the segments anchored at 0), so the run equals the bilinear one to rounding (1e-13 of the
    peak) — a wrong padding or row would change the rear corner or the front's force by O(1)."""
    path = tmp_path / "map.csv"
    path.write_text("velocity_m_s,force_n\n-8,-4000\n0,0\n8,12000\n", encoding="utf-8")
    common = dict(F_c_f=20.0, F_c_r=20.0, c_s_comp_r=1100.0, c_s_reb_r=2500.0)
    bil = Vehicle.from_preset("generic_sedan", c_s_comp_f=1500.0, c_s_reb_f=500.0, **common)
    mapped = Vehicle.from_preset("generic_sedan", c_s_f=0.0, damper_map_f=str(path), **common)
    a = simulate_vehicle_nonlinear(bil, BUMP, 1.0, 1000.0)
    b = simulate_vehicle_nonlinear(mapped, BUMP, 1.0, 1000.0)
    assert b.steps == a.steps
    assert float(np.max(np.abs(b.states - a.states)) / np.max(np.abs(a.states))) < 1e-13
    np.testing.assert_allclose(b.ledger.dissipated_damper_j, a.ledger.dissipated_damper_j, rtol=1e-12)


# ----------------------------------------------------------------------------- b'. the split with a lossy screw
@pytest.mark.parametrize(
    "over",
    [
        dict(
            b_f=15.0,
            b_r=15.0,
            c_e_f=800.0,
            c_e_r=800.0,
            eta_screw_fwd_f=0.9,
            eta_screw_back_f=0.8,
            eta_screw_fwd_r=0.85,
            eta_screw_back_r=0.75,
            F_c_f=20.0,
            F_c_r=20.0,
        ),
        # a motion ratio and stops with the screw at the front only
        dict(
            motion_ratio_f=0.8,
            b_f=20.0,
            c_e_f=1200.0,
            eta_screw_fwd_f=0.9,
            eta_screw_back_f=0.7,
            stroke_max_f=0.02,
            k_stop_f=2e5,
            c_e_r=800.0,
        ),
    ],
)
def test_index_one_full_car_with_lossy_screws_splits_into_quarter_cars(over):
    # oracle: the split (theory §9.7) with the screw's direction mode per corner (theory §10.1). Each corner equals
    # the quarter car at the wheel (rates r², the inerter r² b, the screw's efficiencies unchanged: its direction is
    # the sign of the generator side's power, the same at the damper and at the wheel) run on its own; tolerance
    # 1e-7 relative as the split above (two integrations at rtol 1e-11 on different step sequences: the vehicle's
    # steps and its mode switches serve all corners, a corner's switch costs the others a retaken step); measured
    # 3.0e-11 on the ledger rows and 3.8e-10 of the peak on the stroke
    v = _index_one(**over)
    rtol = 1e-11
    res = simulate_vehicle_nonlinear(v, BUMP, 1.2, 1000.0, rtol=rtol)
    screw = res.ledger.dissipated_screw_j
    assert screw is not None and screw[0] > 0.0  # the screw's loss is exercised
    assert "dissipated_screw_j" in res.ledger.to_dict()["corners"]["fl"]
    delay = v.params.wheelbase / BUMP.speed
    back = 0
    for i, c in enumerate(res.corners):
        ax = c[0]
        p = v.params.corner(ax)
        r = float(getattr(v.params, f"motion_ratio_{ax}"))
        qc = _equivalent_quarter(p, r)
        qc = QuarterCar(qc.params.model_copy(update={"b": r * r * p.inertance}), "equivalent")
        assert qc.params.inertance == pytest.approx(r * r * p.inertance, rel=1e-15)
        road = BUMP if ax == "f" else Bump(BUMP.height, BUMP.length, BUMP.speed, BUMP.start_time + delay)
        q = simulate_nonlinear(qc, road, 1.2, 1000.0, rtol=rtol)
        back += q.screw_switches
        for row in ("dissipated_motor_j", "dissipated_friction_j", "road_work_j", "dissipated_screw_j"):
            ref = getattr(q.energy, row)
            assert float(getattr(res.ledger, row)[i]) == pytest.approx(
                ref, rel=1e-7, abs=1e-9 * abs(q.energy.road_work_j)
            ), (c, row)
        assert _peak_error(res.stroke[:, i], q.states[:, 2] - q.states[:, 0]) < 1e-7
    assert back > 0  # the direction switches (forward <-> back-driven) are exercised
    assert float(np.max(res.ledger.corner_relative_residual)) < NONLINEAR_LEDGER_BOUND
    assert res.ledger.relative_residual < NONLINEAR_LEDGER_BOUND


def test_screw_law_on_a_vehicle_is_refused_in_one_line():
    from regensus.errors import SettingsError

    v = _index_one(eta_screw_fwd_f=0.9, b_f=10.0)
    with pytest.raises(SettingsError, match="corner fl: a semi-active law with eta_screw_fwd_f") as e:
        simulate_vehicle_nonlinear(v, BUMP, 0.2, 1000.0, law=DampingLaw("skyhook", (2000.0,)))
    assert "\n" not in str(e.value)
