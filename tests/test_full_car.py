"""Half and full car: parameters, matrices, named modes, MIMO frequency responses, two-track random-road
statistics — each against an independent oracle (the quarter car's own, separately tested code paths, the
identical-track reduction, python-control, the coherence function's limits)."""

from __future__ import annotations

import numpy as np
import pytest

from regensus.analysis.frequency import frequency_response
from regensus.analysis.random_road import random_road_statistics
from regensus.analysis.vehicle import (
    corner_cross_spectra,
    vehicle_frequency_response,
    vehicle_modes,
    vehicle_random_road_statistics,
)
from regensus.errors import ParameterError, PresetError, SettingsError
from regensus.mechanics.quarter_car import QuarterCar, natural_frequencies
from regensus.mechanics.vehicle import Vehicle
from regensus.parameters.suspension import make_parameters
from regensus.parameters.vehicle import vehicle_parameter_names
from regensus.roads.two_track import track_coherence


def index_one(name: str = "generic_sedan_emd", **extra) -> Vehicle:
    """The preset with dynamic index 1 (I_y = m_s l_f l_r): the half car splits into two quarter cars."""
    v = Vehicle.from_preset(name, **extra)
    p = v.params
    return v.with_overrides(I_y=p.m_s * p.l_f * p.l_r)


def axle_quarter_car(v: Vehicle, axle: str) -> QuarterCar:
    """The half car's axle as a quarter car: body mass m_s l_other / L, each rate twice a corner's."""
    p = v.params
    share = (p.l_r if axle == "f" else p.l_f) / p.wheelbase
    r = p.wheel_rates(axle)
    return QuarterCar(
        make_parameters(
            {
                "m_s": p.m_s * share,
                "m_u": 2 * r["m_u"],
                "k_s": 2 * r["k_s"],
                "k_t": 2 * r["k_t"],
                "c_s": 2 * r["c_s"],
                "c_e": 2 * r["c_e"],
                "b": 2 * r["b"],
                "c_t": 2 * r["c_t"],
            }
        )
    )


def test_parameters_per_axle_and_refusals():
    names = vehicle_parameter_names()
    for n in ("m_s", "I_y", "I_x", "l_f", "l_r", "w_f", "w_r", "k_arb_f", "k_arb_r", "m_u_f", "k_s_r", "c_e_f", "b_r"):
        assert n in names
    with pytest.raises(ParameterError, match="unknown parameter 'k_s'"):
        Vehicle.from_preset("generic_sedan", k_s=1.0)
    with pytest.raises(ParameterError, match="I_y = -1"):
        Vehicle.from_preset("generic_sedan", I_y=-1.0)
    with pytest.raises(ParameterError, match="front corner"):
        Vehicle.from_preset("generic_sedan", J_M_f=1e-4)  # J_M without a lead
    with pytest.raises(PresetError, match="is a vehicle"):
        QuarterCar.from_preset("generic_sedan")
    with pytest.raises(PresetError, match="is a quarter car"):
        Vehicle.from_preset("li2019_car")
    with pytest.raises(SettingsError, match="full' or 'half"):
        Vehicle(Vehicle.from_preset("generic_sedan").params, "quarter")


def test_emd_preset_inertance():
    # oracle: b = (J_M + J_S)(2π/lead)² with study A's J_M, J_S, lead (theory §1.1): 7.4793 kg
    r = Vehicle.from_preset("generic_sedan_emd").corner_rates()
    b = (4.73e-5 + 1.20e-6) * (2 * np.pi / 0.016) ** 2
    np.testing.assert_allclose(r["b"], b, rtol=1e-12)  # same formula, exact to rounding
    np.testing.assert_allclose(r["c_e"], [1800, 1800, 1600, 1600], rtol=0)


def test_motion_ratio_scales_rates():
    # oracle: virtual work, k_wheel = r² k at the damper (r = 0.6 → 0.36)
    v = Vehicle.from_preset("generic_sedan_emd", motion_ratio_f=0.6)
    base = Vehicle.from_preset("generic_sedan_emd").corner_rates()
    r = v.corner_rates()
    for k in ("k_s", "c_e", "b"):
        np.testing.assert_allclose(r[k][:2], 0.36 * base[k][:2], rtol=1e-14)
        np.testing.assert_allclose(r[k][2:], base[k][2:], rtol=0)
    np.testing.assert_allclose(r["k_t"], base["k_t"], rtol=0)  # tire values are at the wheel


def test_matrices_symmetric_positive_definite():
    # M, K, C are symmetric (Lagrange's equations of a passive system) and M, K positive definite
    for model in ("full", "half"):
        v = Vehicle.from_preset("generic_sedan_emd", model=model)
        for mat in (v.mass_matrix(), v.stiffness_matrix(), v.damping_matrix()):
            np.testing.assert_allclose(mat, mat.T, atol=0)
        assert np.all(np.linalg.eigvalsh(v.mass_matrix()) > 0)
        assert np.all(np.linalg.eigvalsh(v.stiffness_matrix()) > 0)


def test_dynamic_index_one_splits_into_quarter_cars():
    # oracle: with I_y = m_s l_f l_r the half car is two independent quarter cars (theory §9.1), whose
    # natural frequencies have the closed form natural_frequencies (theory §1.3); tolerance 1e-10 relative
    v = index_one().half()
    m = vehicle_modes(v)
    expected = []
    for axle in ("f", "r"):
        q = axle_quarter_car(v, axle).params
        expected.extend(natural_frequencies(q.m_s, q.m_u, q.k_s, q.k_t, q.inertance))
    np.testing.assert_allclose(m.natural_frequencies_hz, np.sort(expected), rtol=1e-10)


def test_dynamic_index_one_frequency_response_matches_quarter_car():
    # oracle: the quarter car's frequency response (analysis.frequency, its own state space): the front
    # body point's acceleration and stroke per metre of front road equal the front quarter car's; 1e-9 relative
    v = index_one().half()
    f = np.geomspace(0.3, 40, 60)
    fr = vehicle_frequency_response(v, f)
    for axle in ("f", "r"):
        q = frequency_response(axle_quarter_car(v, axle), f)
        np.testing.assert_allclose(fr[f"body_acceleration_{axle}", axle], q["body_acceleration"], rtol=1e-9)
        np.testing.assert_allclose(fr[f"suspension_stroke_{axle}", axle], q["suspension_stroke"], rtol=1e-9)
        np.testing.assert_allclose(fr[f"tire_load_{axle}", axle], q["tire_load"], rtol=1e-9)
        np.testing.assert_allclose(fr[f"damper_force_{axle}", axle], q["damper_force"], rtol=1e-9)
        other = "r" if axle == "f" else "f"
        assert np.max(np.abs(fr[f"suspension_stroke_{axle}", other])) < 1e-9 * np.max(np.abs(q["suspension_stroke"]))


def test_dynamic_index_one_random_road_power_is_two_quarter_cars():
    # oracle: random_road_statistics of the two quarter cars (harmonic kernel, theory §4), summed; the wheelbase
    # delay does not matter when the axles are decoupled; Simpson on the same 4001-point grid: 1e-8 relative.
    # The quarter car runs on one track: the half car on identical tracks (its road is the mean of the two)
    v = index_one().half()
    st = vehicle_random_road_statistics(v, "C", 20.0, "identical")
    for axle in ("f", "r"):
        q = random_road_statistics(axle_quarter_car(v, axle).params, "C", 20.0)
        c = st.corners[axle]
        assert c["power_motor_w"] == pytest.approx(q.power_motor_w, rel=1e-8)
        assert c["suspension_stroke_rms"] == pytest.approx(q.suspension_stroke_rms, rel=1e-8)
        assert c["tire_load_rms"] == pytest.approx(q.tire_load_rms, rel=1e-8)


def test_full_car_on_identical_tracks_is_the_half_car():
    # oracle: with identical left and right tracks the full car's heave and pitch response equals the half
    # car's (theory §9.1), also with anti-roll bars (they act on roll only); 1e-9 relative
    v = Vehicle.from_preset("generic_sedan_emd")
    full = vehicle_random_road_statistics(v, "C", 20.0, "identical")
    half = vehicle_random_road_statistics(v.half(), "C", 20.0, "identical")
    for k in ("heave_acceleration", "pitch_acceleration"):
        assert full.rms[k] == pytest.approx(half.rms[k], rel=1e-9)
    # no roll input: the roll response is the rounding of H_roll,left − H_roll,right (~1e-9 of heave)
    assert full.rms["roll_acceleration"] < 1e-7 * full.rms["heave_acceleration"]
    assert full.power_motor_w == pytest.approx(half.power_motor_w, rel=1e-9)
    for axle in ("f", "r"):
        assert full.corners[axle + "l"]["power_motor_w"] == pytest.approx(
            0.5 * half.corners[axle]["power_motor_w"], rel=1e-9
        )


def test_full_car_modes_named_and_matched():
    # oracle: the half car's four modes are the full car's heave, pitch and in-phase wheel hops (symmetric
    # car: the anti-symmetric modes do not couple in); 1e-10 relative
    v = Vehicle.from_preset("generic_sedan")
    full, half = vehicle_modes(v), vehicle_modes(v.half())
    assert full.mode_names == (
        "heave",
        "pitch",
        "roll",
        "wheel_hop_front",
        "axle_tramp_front",
        "wheel_hop_rear",
        "axle_tramp_rear",
    )
    assert half.mode_names == ("heave", "pitch", "wheel_hop_front", "wheel_hop_rear")
    by_name = dict(zip(full.mode_names, full.natural_frequencies_hz))
    for hn, fname in zip(half.mode_names, ("heave", "pitch", "wheel_hop_front", "wheel_hop_rear")):
        assert by_name[fname] == pytest.approx(dict(zip(half.mode_names, half.natural_frequencies_hz))[hn], rel=1e-10)
    assert np.all((full.damping_ratios > 0) & (full.damping_ratios < 1))


def test_frequency_response_against_python_control():
    # oracle: python-control's frequency response of the same state space (its own evaluation); 1e-10 relative
    control = pytest.importorskip("control")
    v = Vehicle.from_preset("generic_sedan_emd")
    A, B, C, D = v.state_space()
    f = np.array([0.5, 1.3, 4.0, 11.0, 30.0])
    sys = control.ss(A, B, C, D)
    resp = sys(2j * np.pi * f)  # (n_y, n_u, n_f)
    m = len(v.corners)
    expected = resp[:, :m, :] + (2j * np.pi * f) * resp[:, m:, :]
    got = vehicle_frequency_response(v, f).values
    np.testing.assert_allclose(got, np.moveaxis(expected, -1, 0), rtol=1e-10, atol=1e-12 * np.abs(expected).max())


def test_track_coherence_limits():
    # oracle: ζ K_1(ζ) → 1 as ζ → 0 (K_1(ζ) ~ 1/ζ) and ~ sqrt(πζ/2) e^{-ζ} for large ζ (Abramowitz & Stegun 9.7.2)
    n = np.array([0.0, 1e-6, 10.0])
    g = track_coherence(n, 1.5)
    assert g[0] == 1.0
    assert g[1] == pytest.approx(1.0, abs=1e-9)
    z = 2 * np.pi * 10.0 * 1.5
    assert g[2] == pytest.approx(np.sqrt(np.pi * z / 2) * np.exp(-z) * (1 + 3 / (8 * z)), rel=1e-4)
    assert np.all(track_coherence(n, 1.5, "identical") == 1) and np.all(track_coherence(n, 1.5, "independent") == 0)
    with pytest.raises(SettingsError, match="tracks must be one of"):
        track_coherence(n, 1.5, "diagonal")


def test_cross_spectra_hermitian_with_delay():
    # oracle: the rear corner's road is the front's delayed by L/u: X_r = X_f e^{−jωτ}, so S_rf = E[X_r X_f*] = S_ff e^{−jωτ}, and
    # the matrix is Hermitian positive semi-definite
    v = Vehicle.from_preset("generic_sedan")
    f = np.array([0.7, 3.0])
    S = corner_cross_spectra(v, f, "C", 20.0, "isotropic")
    np.testing.assert_allclose(S, np.conj(np.swapaxes(S, 1, 2)), atol=0)
    tau = v.params.wheelbase / 20.0
    i_fl, i_rl = v.corners.index("fl"), v.corners.index("rl")
    np.testing.assert_allclose(S[:, i_rl, i_fl], S[:, i_fl, i_fl] * np.exp(-2j * np.pi * f * tau), rtol=1e-14)
    assert np.all(np.linalg.eigvalsh(S) > -1e-12 * np.abs(S).max())


def test_seat_comfort_over_an_axle_is_the_quarter_car_comfort():
    # oracle: at dynamic index 1 the body point over the front axle moves as the front quarter car's body, so
    # its Wk-weighted RMS equals random_road_statistics' body_acceleration_wk_rms of that quarter car (its own
    # path: the harmonic kernel); Simpson on the same grid: 1e-8 relative
    v = index_one().half()
    p = v.params
    for axle, x in (("f", p.l_f), ("r", -p.l_r)):
        st = vehicle_random_road_statistics(v, "C", 20.0, "identical", seat_position_m=(x, 0.0))
        q = random_road_statistics(axle_quarter_car(v, axle).params, "C", 20.0)
        assert st.body_acceleration_wk_rms == pytest.approx(q.body_acceleration_wk_rms, rel=1e-8)
        assert q.body_acceleration_wk_rms < q.body_acceleration_rms  # |Wk| < 1 below 4 Hz, where BA lives
    with pytest.raises(SettingsError, match="seat x"):
        vehicle_random_road_statistics(v, "C", 20.0, seat_position_m=(100.0, 0.0))
