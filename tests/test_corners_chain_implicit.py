"""The chain at every corner with its DC side implicit (harvesting/corners_chain.py, averaged.implicit_half_step;
theory §3.6), and the machine's rating warning (guards.rating_excess, chain._rating_note).

Oracles: the implicit midpoint rule on the DC side's linear system against the closed-form matrix exponential
(the exact solution over a step) and its energy identity; the implicit run against an explicit run at a step 16x
shorter than the explicit rule's own (the converged reference); the decoupled car's corners against the
one-corner vehicle with the same numerics; the ledgers; the ratings against the record's own peak and RMS.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import scipy.linalg

from regensus.errors import SettingsError
from regensus.harvesting import averaged as av
from regensus.harvesting import guards
from regensus.harvesting.chain import param_vector, simulate_averaged
from regensus.harvesting.corners_chain import simulate_vehicle_chain
from regensus.harvesting.layout import N_AV_STATE, AvState
from regensus.harvesting.references import ConstantDamping
from regensus.mechanics.quarter_car import QuarterCar
from regensus.mechanics.vehicle import Vehicle
from regensus.parameters.presets import electrical_parameters
from regensus.roads import ISO8608Road
from regensus.roads.deterministic import Sine
from regensus.roads.two_track import TwoTrackISORoad

EL = electrical_parameters("li2019_rig")
CAR = QuarterCar.from_preset("li2019_rig")


@pytest.fixture(autouse=True)
def _quiet(monkeypatch):
    # the implicit DC side is refused to users (corners_chain.IMPLICIT_CIRCUIT_VALIDATED, theory §3.6); these
    # tests keep its numerics measured where it holds
    from regensus.harvesting import corners_chain

    monkeypatch.setattr(corners_chain, "IMPLICIT_CIRCUIT_VALIDATED", True)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


@pytest.mark.xfail(
    strict=True,
    reason="the implicit DC side departs from the converged run at high power while its ledger closes "
    "(class D at 20 m/s: 592 W stored against 681 W explicit): why it is refused",
)
def test_implicit_holds_on_class_d():
    v = Vehicle.from_preset("generic_sedan_chain")
    road = TwoTrackISORoad("D", 20.0, "isotropic", None, 0)
    ctl = {c: f"constant:{1800 if c.startswith('f') else 1600}" for c in v.corners}
    implicit = simulate_vehicle_chain(v, road, 10.0, control=ctl, circuit="implicit")
    explicit = simulate_vehicle_chain(v, road, 10.0, control=ctl)
    # the 1 % this file bounds the implicit rule by on class C; measured 13 % here
    assert implicit.power_stored_w == pytest.approx(explicit.power_stored_w, rel=1e-2)


def _P():
    return param_vector(CAR, EL, CAR.params.lead, None, ConstantDamping(1000.0), 2, None)


def _dc_matrix(P, omega, d, mode):
    """The DC side's A, b (I_dc, v_dc, ī_L) written from theory §3.2's averaged equations, not from the kernel."""
    el = EL
    aw = abs(omega)
    kr = 3 * math.sqrt(3) / math.pi * el.K_e
    kc = 3 / math.pi * el.p * el.L_s
    r_dc = kc * aw + 2 * el.r_s + 2 * el.R_d
    A = np.zeros((3, 3))
    b = np.zeros(3)
    A[0, 0], A[0, 1], b[0] = -r_dc / (2 * el.L_s), -1 / (2 * el.L_s), (kr * aw - 2 * el.V_f) / (2 * el.L_s)
    A[1, 0] = 1 / el.C_in
    if mode == "ccm":
        A[1, 2] = -d / el.C_in
        A[2, 1] = d / el.L_f
        A[2, 2] = -(d * el.R_on + (1 - d) * el.R_d + el.R_Lf) / el.L_f
    else:
        A[1, 1] = -d * d / (2 * el.L_f * el.f_pwm * el.C_in)
    return A, b


@pytest.mark.parametrize("mode, iL0", [("ccm", 3.0), ("dcm", 0.0)])
@pytest.mark.parametrize("h", [2e-4, 1e-5])
def test_implicit_half_step_is_the_trapezoidal_rule_of_the_linear_dc_side(mode, iL0, h):
    """The kernel's midpoint is (x0 + x1)/2 with x1 the trapezoidal rule's, (1 − hA/2)⁻¹(1 + hA/2) x0 + ..., to 1e-12
    (rounding of a 3x3 solve); against the exact exponential x1 its error is O(h³) per step: at h = 10 µs below
    1e-6 of the state's scale, at 0.2 ms (hω = 2.6 on the d/√(L_f C_in) mode) bounded, |x1| within the exact's
    energy scale (A-stable: no growth)."""
    P = _P()
    omega, d, vo = 300.0, 0.7 if mode == "ccm" else 0.1, 12.0  # d = 0.1: d + d2 = 0.57 < 1, DCM
    y = np.zeros(N_AV_STATE)
    y[AvState.I_dc], y[AvState.v_dc], y[AvState.i_L], y[AvState.v_out] = 4.0, 60.0, iL0, vo
    ym = y.copy()
    av.implicit_half_step(P, y, ym, omega, d, mode == "ccm", h)
    x0 = np.array([4.0, 60.0, iL0])
    xm = np.array([ym[AvState.I_dc], ym[AvState.v_dc], ym[AvState.i_L]])
    A, b = _dc_matrix(P, omega, d, mode)
    if mode == "ccm":
        b[2] = -(1 - d) * (vo + EL.V_f) / EL.L_f
    eye = np.eye(3)
    x1 = np.linalg.solve(eye - 0.5 * h * A, (eye + 0.5 * h * A) @ x0 + h * b)
    if mode == "dcm":
        x1[2] = x0[2]  # ī_L is algebraic in DCM: not stepped
    assert np.max(np.abs(xm - 0.5 * (x0 + x1))) <= 1e-12 * np.max(np.abs(x0))
    # the exact solution over the step (the augmented matrix exponential)
    Aug = np.zeros((4, 4))
    Aug[:3, :3], Aug[:3, 3] = A, b
    ex = scipy.linalg.expm(Aug * h) @ np.append(x0, 1.0)
    if mode == "dcm":
        ex[2] = x0[2]
    err = np.max(np.abs(x1 - ex[:3])) / np.max(np.abs(x0))
    if h <= 1e-5:
        # the trapezoidal rule's local error (h³/12) x''' = (h³/12) A²(A x0 + b) + O(h⁴): bounded by twice
        # (h³/12) ‖A‖₂² |A x0 + b| (measured 2.2e-5 and 2.6e-6 of the state's scale, CCM and DCM)
        bound = 2 * h**3 / 12 * np.linalg.norm(A, 2) ** 2 * np.linalg.norm(A @ x0 + b) / np.max(np.abs(x0))
        assert err < bound
    else:
        assert np.max(np.abs(x1)) < 2 * np.max(np.abs(x0)) + 100.0  # bounded at hω = 2.6 (A-stable)


def test_implicit_midpoint_conserves_the_dc_side_energy_balance():
    """Over one step the DC side's stored energy ½(2L_s)I² + ½C_in v² + ½L_f ī² changes by exactly h times the
    midpoint powers (the midpoint rule's quadratic invariant for a linear system): to 1e-10 of the energy moved."""
    P = _P()
    el = EL
    omega, d, vo, h = 300.0, 0.7, 12.0, 2e-4
    y = np.zeros(N_AV_STATE)
    y[AvState.I_dc], y[AvState.v_dc], y[AvState.i_L], y[AvState.v_out] = 4.0, 60.0, 3.0, vo
    ym = y.copy()
    av.implicit_half_step(P, y, ym, omega, d, True, h)
    x0 = np.array([4.0, 60.0, 3.0])
    xm = np.array([ym[AvState.I_dc], ym[AvState.v_dc], ym[AvState.i_L]])
    x1 = 2 * xm - x0
    w = np.array([2 * el.L_s, el.C_in, el.L_f])
    dE = 0.5 * float(np.sum(w * (x1**2 - x0**2)))
    I, v, iL = xm
    kr = 3 * math.sqrt(3) / math.pi * el.K_e
    kc = 3 / math.pi * el.p * el.L_s
    p_in = (kr - kc * I) * omega * I  # the generator's power into the DC side
    losses = 2 * (el.r_s + el.R_d) * I * I + 2 * el.V_f * I + d * el.R_on * iL**2 + el.R_Lf * iL**2
    losses += (1 - d) * (el.V_f * iL + el.R_d * iL**2)
    p_out = (1 - d) * vo * iL
    assert dE == pytest.approx(h * (p_in - losses - p_out), rel=1e-10, abs=1e-10 * h * p_in)


def test_explicit_step_is_refused_where_the_implicit_one_runs():
    """The explicit rule needs ≤ 33 µs for li2019_rig's C_in (its d/√(L_f C_in) and L_s–C_in modes); the implicit DC
    side runs at 0.2 ms, bound only by the stroke's modes."""
    with pytest.raises(SettingsError, match="too fast for the averaged step"):
        simulate_vehicle_chain(
            CAR, Sine(0.01, 2.0), 0.5, control="constant:1000", electrical=EL, step_s=2e-4, circuit="explicit"
        )
    r = simulate_vehicle_chain(
        CAR, Sine(0.01, 2.0), 0.5, control="constant:1000", electrical=EL, step_s=2e-4, circuit="implicit"
    )
    assert r.step_s == 2e-4
    imp = simulate_vehicle_chain(CAR, Sine(0.01, 2.0), 0.5, control="constant:1000", electrical=EL, circuit="implicit")
    assert imp.step_s == 2e-4
    ex = simulate_vehicle_chain(CAR, Sine(0.01, 2.0), 0.5, control="constant:1000", electrical=EL)  # the default
    assert ex.step_s == pytest.approx(3.3e-5)


@pytest.mark.parametrize("road", [ISO8608Road("C", 20.0, seed=3), Sine(0.01, 2.0)], ids=["iso-C", "sine"])
def test_implicit_run_is_the_converged_explicit_one(road):
    """The one-corner vehicle at 0.2 ms, DC side implicit, against the quarter car's explicit chain at 2 µs (16x
    below the explicit rule's 33 µs: converged; 2 µs against 1 µs differs by < 1e-4). Stored energy and generator
    work within 1 % (measured: +0.46 %, +0.07 % on ISO C; +0.49 %, −0.25 % on the sine): the same bound the
    explicit rule's own default step meets on ISO C (+0.98 %). The error is first order where the converter
    switches between DCM and CCM (the mode is held over a step) and second order between: 1 % at 0.2 ms."""
    ctl = ConstantDamping(1000.0)
    ref = simulate_averaged(CAR, EL, road, ctl, 2.0, step_s=2e-6)
    v = simulate_vehicle_chain(CAR, road, 2.0, control=ctl, electrical=EL, circuit="implicit").corners["qc"]
    for row in ("store", "generator", "road_work"):
        assert v.ledger[row] == pytest.approx(ref.ledger[row], rel=1e-2), row
    # and the ledger closes within the chain's bound (measured 3.5e-3 and 7.1e-3: the DCM current's algebraic
    # reset at the mode changes, O(h))
    assert 0.0 < v.ledger["relative_residual"] < 0.25 * guards.AVERAGED_LEDGER_BOUND


def test_full_car_implicit_against_the_explicit_reference():
    """generic_sedan_chain, full car, ISO C at 20 m/s on isotropic tracks, 2 s: each corner's stored energy within
    1 % of an explicit run at 5 µs (measured +0.02 %; the explicit default 33 µs: −0.24 %)."""
    v = Vehicle.from_preset("generic_sedan_chain")
    road = TwoTrackISORoad("C", 20.0, seed=1)
    imp = simulate_vehicle_chain(v, road, 2.0, control="constant:1000", circuit="implicit")
    ref = simulate_vehicle_chain(v, road, 2.0, control="constant:1000", circuit="explicit", step_s=5e-6)
    assert imp.step_s == 2e-4
    for c in ("fl", "fr", "rl", "rr"):
        assert imp.corners[c].ledger["store"] == pytest.approx(ref.corners[c].ledger["store"], rel=1e-2), c
    assert imp.energy_stored_j == pytest.approx(ref.energy_stored_j, rel=1e-2)
    assert 0.0 < imp.ledger["relative_residual"] < 0.1 * guards.AVERAGED_LEDGER_BOUND


@pytest.mark.parametrize("model", ["full", "half"])
def test_decoupled_car_splits_into_one_corner_vehicles_with_the_implicit_dc_side(model):
    """The split oracle with the implicit numerics: a car whose corners decouple (dynamic index 1, no bars, one road
    in time) has each corner equal to the one-corner vehicle of that corner's parameters to 1e-11 (rounding of
    the mass matrix's inverse, as the explicit split oracle in test_corners_chain.py)."""
    v = Vehicle.from_preset("generic_sedan_chain", model)
    p = v.params
    v = v.with_overrides(I_y=p.m_s * p.l_f * p.l_r, k_arb_f=0.0, k_arb_r=0.0)
    road = Sine(0.01, 2.0)
    r = simulate_vehicle_chain(v, road, 2.0, control="constant:1500", circuit="implicit")
    for c, res in r.corners.items():
        q = simulate_vehicle_chain(
            QuarterCar(v.params.corner(c[0])),
            road,
            2.0,
            control="constant:1500",
            electrical=v.electrical,
            circuit="implicit",
        ).corners["qc"]
        for row in ("store", "generator", "road_work"):
            assert res.ledger[row] == pytest.approx(q.ledger[row], rel=1e-11), (c, row)


def test_circuit_option_is_checked():
    for bad in ("Implicit", "", None, 1, True):
        with pytest.raises(SettingsError, match="circuit must be 'implicit' or 'explicit'"):
            simulate_vehicle_chain(CAR, Sine(0.01, 2.0), 0.5, control="constant:1000", electrical=EL, circuit=bad)


# ------------------------------------------------------------------------------------- the machine's rating
def test_rating_excess_names_each_exceeded_quantity():
    el = EL.model_copy(update={"P_rated": 100.0, "T_rated": 1.0, "omega_max_rated": 500.0})
    s = guards.rating_excess(el, 600.0, 1.5, 50.0)
    assert "peak rotor speed 600 rad/s above omega_max_rated = 500 rad/s (1.2x)" in s
    assert "RMS torque 1.5 N·m above T_rated = 1 N·m (1.5x)" in s
    assert "P_rated" not in s  # 50 W is below 100 W
    assert guards.rating_excess(el, 500.0, 1.0, 100.0) == ""  # at the rating: not beyond it
    none = EL.model_copy(update={"P_rated": None, "T_rated": None, "omega_max_rated": None})
    assert guards.rating_excess(none, 1e9, 1e9, 1e9) == ""


def _rating_warnings(cls, u, duration=4.0):
    v = Vehicle.from_preset("generic_sedan_chain")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = simulate_vehicle_chain(v, TwoTrackISORoad(cls, u, seed=1), duration, control="constant:1000")
    return r, [str(w.message) for w in caught if "beyond its rating" in str(w.message)]


@pytest.mark.parametrize("u", [20.0, 30.0])
def test_class_d_warns_once_per_corner_with_the_record_values(u):
    """ISO class D at 72 and 108 km/h: every corner's machine beyond its 628 rad/s maximum speed (and its rated
    torque); one warning per corner naming the corner, the quantity, the value and the rating. The value is the
    record's own peak |ω| (the warning's number, to its 4 digits)."""
    r, msgs = _rating_warnings("D", u)
    assert len(msgs) == 4
    for c in ("fl", "fr", "rl", "rr"):
        (m,) = [x for x in msgs if f"at corner {c} " in x]
        peak = float(np.max(np.abs(r.corners[c].signals["omega"])))
        assert peak > 628.0
        assert f"peak rotor speed {peak:.4g} rad/s above omega_max_rated = 628 rad/s" in m
        assert "T_rated = 1.27 N·m" in m


@pytest.mark.parametrize("cls, u", [("A", 30.0), ("A", 20.0), ("C", 20.0)])
def test_gentle_roads_do_not_warn(cls, u):
    r, msgs = _rating_warnings(cls, u)
    assert msgs == []
    for c in r.corners.values():
        assert float(np.max(np.abs(c.signals["omega"]))) < 628.0


def test_quarter_car_chain_warns_through_the_same_check():
    """The quarter car's chain (simulate_averaged) reads the same ratings: one warning, no corner named."""
    el = EL.model_copy(update={"omega_max_rated": 20.0})  # the 2 Hz, 10 mm sine peaks at 47 rad/s
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        simulate_averaged(CAR, el, Sine(0.01, 2.0), ConstantDamping(1000.0), 2.0)
    msgs = [str(w.message) for w in caught if "beyond its rating" in str(w.message)]
    assert len(msgs) == 1 and "at corner" not in msgs[0] and "omega_max_rated = 20 rad/s" in msgs[0]


def test_ratings_do_not_change_the_run():
    """The ratings are read by the check only: a run with them unset is the same to the last bit (1e-15)."""
    v = Vehicle.from_preset("generic_sedan_chain")
    road = Sine(0.01, 2.0)
    a = simulate_vehicle_chain(v, road, 0.5, control="constant:1000")
    el = v.electrical.model_copy(update={"P_rated": None, "T_rated": None, "omega_max_rated": None})
    b = simulate_vehicle_chain(v, road, 0.5, control="constant:1000", electrical=el)
    assert np.max(np.abs(a.corners["fl"].record - b.corners["fl"].record)) <= 1e-15 * np.max(
        np.abs(a.corners["fl"].record)
    )


def test_implicit_dc_side_on_the_dcm_ccm_boundary_refuses_itself():
    """The known limit (theory §3.6): a generator barely above the bridge's drops (ISO A at 1 m/s, the controller at
    duty_max) slides the converter along the DCM/CCM boundary; the implicit step's energy identity fails there
    (ledger residual ≈ 0.3) and the run refuses itself in one line; the explicit default closes to ~1e-6."""
    from regensus.errors import ResultCheckError

    v = Vehicle.from_preset("generic_sedan_chain")
    qc = QuarterCar(v.params.corner("f"))
    road = ISO8608Road("A", 1.0, seed=1)
    with pytest.raises(ResultCheckError, match="energy balance does not close") as e:
        simulate_vehicle_chain(qc, road, 3.0, control="constant:1800", electrical=v.electrical, circuit="implicit")
    assert "\n" not in str(e.value)
    r = simulate_vehicle_chain(qc, road, 3.0, control="constant:1800", electrical=v.electrical)
    assert r.corners["qc"].ledger["relative_residual"] < 1e-4


# ------------------------------------------------------------------------------------- one store for the vehicle
def _symmetric_car():
    """generic_sedan_chain with the rear axle made the front's (l_r = l_f, its springs, tires, masses, bar): on a road
    in time every corner moves alike."""
    v = Vehicle.from_preset("generic_sedan_chain")
    p = v.params
    return v.with_overrides(
        l_r=p.l_f, w_r=p.w_f, k_arb_r=p.k_arb_f, m_u_r=p.m_u_f, k_s_r=p.k_s_f, k_t_r=p.k_t_f, c_t_r=p.c_t_f
    )


def test_shared_store_of_identical_corners_is_four_stores_of_four_times_r_bat():
    """Four identical corners on one node (4 C_out behind R_bat, the diode currents summed) are four stores of
    C_out behind 4 R_bat: C_out v̇ = i_D − (v − V_oc)/(4 R_bat) at each. Every ledger row to 1e-12 (rounding; measured
    1e-16); each corner's ledger closes to the chain's bound, the vehicle's in total."""
    v = _symmetric_car()
    el = v.electrical
    a = simulate_vehicle_chain(v, Sine(0.01, 2.0), 2.0, control="constant:1000", store="shared")
    b = simulate_vehicle_chain(
        v, Sine(0.01, 2.0), 2.0, control="constant:1000", electrical=el.model_copy(update={"R_bat": 4 * el.R_bat})
    )
    for row in ("store", "store_resistance", "generator", "road_work", "copper", "switch"):
        assert a.ledger[row] == pytest.approx(b.ledger[row], rel=1e-12), row
    assert a.ledger["relative_residual"] < 0.01 * guards.AVERAGED_LEDGER_BOUND  # measured 2.5e-5
    for c in a.corners.values():
        assert c.ledger["relative_residual"] < 0.01 * guards.AVERAGED_LEDGER_BOUND


def test_shared_ideal_battery_changes_nothing():
    """An ideal battery (R_bat = 1 µΩ, constant V_oc): the node sits at V_oc whoever charges it, so the shared and
    the per-corner stores give the same energy, to the node's rise R_bat Σ i_bat / V_oc (1 µΩ · 40 A / 12 V ≈ 3e-6;
    measured 1.1e-6; bound 1e-5)."""
    v = Vehicle.from_preset("generic_sedan_chain")
    el = v.electrical.model_copy(update={"R_bat": 1e-6})
    road = TwoTrackISORoad("C", 20.0, seed=1)
    a = simulate_vehicle_chain(v, road, 2.0, control="constant:1000", electrical=el, store="shared")
    b = simulate_vehicle_chain(v, road, 2.0, control="constant:1000", electrical=el)
    assert a.energy_stored_j == pytest.approx(b.energy_stored_j, rel=1e-5)
    for c in a.corners:
        assert a.corners[c].ledger["store"] == pytest.approx(b.corners[c].ledger["store"], rel=1e-4), c


def test_shared_battery_loses_more_in_r_bat():
    """A finite R_bat carries the sum of the corners' currents: its loss R_bat ∫(Σ i)² exceeds the per-corner
    Σ R_bat ∫ i² by 2 R_bat Σ_{j<k} ∫ i_j i_k >= 0 when the currents are positively correlated (they are: all
    harvest, i >= 0), and at most 4x (Cauchy–Schwarz for four EMDs); the ledgers close either way."""
    v = Vehicle.from_preset("generic_sedan_chain")
    road = TwoTrackISORoad("C", 20.0, seed=1)
    a = simulate_vehicle_chain(v, road, 4.0, control="constant:1000", store="shared")
    b = simulate_vehicle_chain(v, road, 4.0, control="constant:1000")
    ratio = a.ledger["store_resistance"] / b.ledger["store_resistance"]
    assert 1.0 < ratio <= 4.0 + 1e-9  # measured 1.84 over 10 s
    assert a.energy_stored_j < b.energy_stored_j
    assert a.ledger["relative_residual"] < 0.01 * guards.AVERAGED_LEDGER_BOUND


@pytest.mark.parametrize(
    "kw, sub",
    [
        (dict(store="bogus"), "store must be 'corner'"),
        (dict(store=None), "store must be 'corner'"),
        (dict(store="shared", electrical=EL.model_copy(update={"store": "supercap"})), "takes a battery"),
        (
            dict(store="shared", electrical={"fl": EL, "fr": EL, "rl": EL, "rr": EL.model_copy(update={"V_oc": 24.0})}),
            "corner rr's V_oc differ",
        ),
    ],
)
def test_shared_store_refusals(kw, sub):
    with pytest.raises(SettingsError, match=None) as e:
        simulate_vehicle_chain(Vehicle.from_preset("generic_sedan_chain"), Sine(0.01, 2.0), 0.5,
                               control="constant:1000", **kw)  # fmt: skip
    assert sub in str(e.value)
