"""A tire-damping power on an ISO 8608 road is set by the top of the band, and every result that reports it warns.

Oracle (theory §2, "Band-limited tire damping"): with the waviness w = 2 the road velocity is white,
G_v = (2π n0)² G_d(n0) u, and above the wheel hop the tire damper sees it whole, so the power grows with the
band's top n_max at dP_t/dn_max = c_t (2π n0 u)² G_d(n0) [W per cycle/m]. The wheel's residual response makes
|1 − H_u|² = 1 / ((1 − κ)² + γ²), κ = k / (ω² m_u), γ = c / (ω m_u), so over a band from n1 up the slope is the
closed form's to within 1/(1 − κ1)² − 1 (κ1 at n1 u, with k the wheel's stiffnesses k_t + k_s and m_u its mass
without the inerter's, both of which only make κ larger): ≈ 1.1 % at 10 cycles/m and 16.7 m/s; the tolerance
below is 2 %, and the test asserts that this bound is inside it.
"""

from __future__ import annotations

import json
import math
import re
import warnings

import numpy as np
import pytest

import regensus as rs
from cli_helpers import runner
from regensus.cli import app
from regensus.errors import PlausibilityWarning
from regensus.roads import (
    ISO_CLASSES,
    N0,
    ISO8608Road,
    TwoTrackISORoad,
    iso8608_psd_temporal,
    iso8608_velocity_psd,
    tire_power_per_band_top,
)

U = 16.667
TOL = 0.02  # relative; the wheel's residual response bound (module docstring), asserted below to be inside it


def caught(fn, *args, **kwargs):
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always", PlausibilityWarning)
        out = fn(*args, **kwargs)
    return out, [str(x.message) for x in w if issubclass(x.category, PlausibilityWarning)]


def band_warnings(texts):
    return [t for t in texts if "tire-damping power" in t]


def rate_in(text: str) -> float:
    return float(re.search(r"dissipates ([0-9.e+-]+) W more per cycle/m", text).group(1))


def tire_power(p, n_max: float) -> float:
    return caught(rs.random_road_statistics, p, "C", U, band=(0.011, n_max))[0].power_tire_w


def growth(p, n_max: float) -> float:
    """dP_t/dn_max by a central difference of the reported powers (δ = 1e-3 n_max: error O(δ²) ~ 1e-6)."""
    d = 1e-3 * n_max
    return (tire_power(p, n_max + d) - tire_power(p, n_max - d)) / (2 * d)


@pytest.mark.parametrize("cls", ["A", "C", "H"])
@pytest.mark.parametrize("u", [1.0, 16.667, 40.0])
def test_road_velocity_psd_is_white_and_the_closed_form(cls, u):
    f = np.geomspace(0.01 * u, 10 * u, 7)
    numeric = (2 * np.pi * f) ** 2 * iso8608_psd_temporal(f, cls, u)  # the displacement PSD times ω²
    closed = (2 * np.pi * N0) ** 2 * ISO_CLASSES[cls] * u
    np.testing.assert_allclose(numeric, closed, rtol=1e-12)  # rounding only
    assert iso8608_velocity_psd(cls, u) == pytest.approx(closed, rel=1e-14)
    assert tire_power_per_band_top(1500.0, cls, u) == pytest.approx(1500.0 * closed * u, rel=1e-14)


def _bound(params, n1: float, u: float) -> float:
    omega = 2 * np.pi * n1 * u
    kappa = (params.k_t + params.k_s) / (omega**2 * params.m_u)
    return 1 / (1 - kappa) ** 2 - 1


@pytest.mark.parametrize("c_t", [500.0, 1500.0, 4000.0])
def test_quarter_car_tire_power_grows_with_the_band_top_at_the_closed_form_rate(c_t):
    p = rs.QuarterCar.from_preset("li2019_car", c_t=c_t).params
    powers = {}
    for n_max in (2.83, 5.0, 10.0, 20.0):
        s, texts = caught(rs.random_road_statistics, p, "C", U, band=(0.011, n_max))
        powers[n_max] = s.power_tire_w
        (w,) = band_warnings(texts)
        assert f"n_max = {n_max:.4g} cycles/m" in w
        # the rate it states is the power's own growth, to the 3 significant digits printed (≤ 0.5 % rounding)
        assert rate_in(w) == pytest.approx(growth(p, n_max), rel=5e-3)
    rate = tire_power_per_band_top(c_t, "C", U)
    assert rate_in(w) == pytest.approx(rate, rel=TOL)  # at n_max = 20, far above the wheel hop: the closed form
    assert _bound(p, 10.0, U) < TOL
    slope = (powers[20.0] - powers[10.0]) / 10.0
    assert slope == pytest.approx(rate, rel=TOL)  # measured 0.26 % at c_t = 1500
    # it keeps growing, without bound: every doubling of the band's top adds about rate × n_max
    assert powers[2.83] < powers[5.0] < powers[10.0] < powers[20.0]


def test_the_other_powers_converge_with_the_band_top():
    # the oracle's other half: the stroke velocity falls as 1/f above the wheel hop, so c_e's power converges
    p = rs.QuarterCar.from_preset("li2019_car", c_t=1500.0).params
    a, _ = caught(rs.random_road_statistics, p, "C", U, band=(0.011, 10.0))
    b, _ = caught(rs.random_road_statistics, p, "C", U, band=(0.011, 20.0))
    assert abs(b.power_motor_w - a.power_motor_w) < 0.01 * a.power_motor_w
    assert b.power_tire_w - a.power_tire_w > 0.9 * a.power_tire_w


def test_no_tire_damping_no_warning():
    s, texts = caught(rs.random_road_statistics, rs.QuarterCar.from_preset("li2019_car").params, "C", U)
    assert s.power_tire_w == 0.0 and not band_warnings(texts)
    v = rs.Vehicle.from_preset("generic_sedan")
    _, texts = caught(rs.vehicle_random_road_statistics, v, "C", 20.0)
    assert not band_warnings(texts)


def test_tire_damping_law_warns_at_its_value_at_the_band_top():
    p = rs.QuarterCar.from_preset("wang_hybrid").params
    s, texts = caught(rs.random_road_statistics, p, "C", U)
    (w,) = band_warnings(texts)
    assert rate_in(w) == pytest.approx(growth(p, 2.83), rel=5e-3)  # 3 significant digits
    # the order of the closed form at c_t(f_max): |1 − H_u|² of this car is within 25 % of 1 at 47 Hz
    closed = tire_power_per_band_top(float(p.tire_damping_at(s.band_hz[1])), "C", U)
    assert 0.75 * closed < rate_in(w) < 1.25 * closed


@pytest.mark.parametrize("model, share", [("full", 1.0), ("half", 0.5)])
def test_vehicle_tire_power_grows_at_the_closed_form_rate(model, share):
    # full car: four wheels on their tracks, 4 c_t G_v u; half car: each axle (twice a wheel's c_t) runs on the
    # mean of two tracks, whose PSD at 10-20 cycles/m is G_d (1 + γ)/2 with the isotropic γ = ζK₁(ζ) ≈ 0
    v = rs.Vehicle.from_preset("generic_sedan", model, c_t_f=1000.0, c_t_r=1000.0)
    pt = {}
    for n_max in (10.0, 20.0):
        s, texts = caught(rs.vehicle_random_road_statistics, v, "C", 20.0, "isotropic", band=(0.011, n_max))
        pt[n_max] = sum(c["power_tire_w"] for c in s.corners.values())
        (w,) = band_warnings(texts)
        assert f"n_max = {n_max:.4g} cycles/m" in w
    rate = 4 * tire_power_per_band_top(1000.0, "C", 20.0) * share
    assert (pt[20.0] - pt[10.0]) / 10.0 == pytest.approx(rate, rel=TOL)  # measured 0.24 % (full), 0.2 % (half)
    assert rate_in(w) == pytest.approx(rate, rel=TOL)  # the integrand at n_max = 20 cycles/m


def test_rigid_tire_damper_still_warns_with_its_own_growth():
    # c_t = 1e8 N·s/m locks the wheel to the road far beyond the band (c_t / (2π m_u) ≈ 490 kHz): the closed
    # form's asymptote does not hold, but the power still grows with n_max (as n_max³: |1 − H_u|² ≈ (ω m_u/c_t)²)
    p = rs.QuarterCar.from_preset("li2019_car", c_t=1e8).params
    _, texts = caught(rs.random_road_statistics, p, "C", U, band=(0.011, 10.0))
    (w,) = band_warnings(texts)
    assert rate_in(w) == pytest.approx(growth(p, 10.0), rel=5e-3)
    assert rate_in(w) < 1e-3 * tire_power_per_band_top(1e8, "C", U)
    elasticity = rate_in(w) * 10.0 / tire_power(p, 10.0)
    assert elasticity == pytest.approx(3.0, rel=0.1)  # n_max³ (the wheel-hop region adds a little)


def test_time_domain_run_warns_with_its_synthesised_band():
    car = rs.QuarterCar.from_preset("li2019_car", c_t=1500.0)
    s, texts = caught(rs.simulate, car, ISO8608Road("C", U, seed=1), 10.0)
    (w,) = band_warnings(texts)
    mean = s.energy.dissipated_tire_j / 10.0
    assert f"({mean:.4g} W)" in w and "n_max = 2.83 cycles/m" in w and "it grows with n_max" in w
    # no tire damping: silent
    _, texts = caught(rs.simulate, rs.QuarterCar.from_preset("li2019_car"), ISO8608Road("C", U, seed=1), 2.0)
    assert not band_warnings(texts)


def test_vehicle_time_domain_run_warns():
    v = rs.Vehicle.from_preset("generic_sedan", c_t_f=1000.0, c_t_r=1000.0)
    r, texts = caught(rs.simulate_vehicle, v, TwoTrackISORoad("C", 20.0, "isotropic", seed=1), 3.0)
    (w,) = band_warnings(texts)
    assert f"({float(np.sum(r.mean_power_w('tire'))):.4g} W)" in w and "it grows with n_max" in w


def test_vehicle_sweep_kernel_warns_once_for_its_designs():
    from regensus.analysis.vehicle_spectral import vehicle_spectral_statistics

    base = rs.Vehicle.from_preset("generic_sedan").params
    designs = {"c_t_f": np.array([0.0, 500.0, 1000.0]), "c_t_r": np.array([0.0, 500.0, 1000.0])}
    res, texts = caught(vehicle_spectral_statistics, designs, base, "C", 20.0, n_points=201)
    assert res["power_tire_w"][0] == 0.0 and np.all(res["power_tire_w"][1:] > 0)
    assert len(band_warnings(texts)) == 1 and "n_max = 2.83 cycles/m" in band_warnings(texts)[0]
    _, texts = caught(vehicle_spectral_statistics, {"c_t_f": np.zeros(2)}, base, "C", 20.0, n_points=201)
    assert not band_warnings(texts)


def _json(*args):
    res = runner.invoke(app, [*args, "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout), res.stderr


@pytest.mark.parametrize(
    "args, design",
    [
        (["random", "-c", "C", "-u", "16.667", "--set", "c_t=1500"], "li2019_car"),
        (["random", "-c", "C", "-u", "16.667", "-p", "wang_hybrid"], "wang_hybrid"),
        (["random", "-c", "C", "-u", "20", "-p", "generic_sedan", "--set", "c_t_f=1000"], "generic_sedan"),
        (["simulate", "--road", "iso:C:16.667:1", "--duration", "2", "--set", "c_t=1500"], "li2019_car"),
    ],
)
def test_every_command_reporting_it_warns_naming_n_max(args, design):
    out, err = _json(*args)
    (w,) = band_warnings(out["warnings"])
    assert w.startswith(f"{design}: ") and "n_max = 2.83 cycles/m" in w and "theory §2" in w
    assert f"warning: {w}" in err.splitlines()  # the same text on stderr as in the JSON


def test_route_iso_segment_warns(tmp_path):
    route = tmp_path / "r.toml"
    route.write_text("[[segment]]\nroad_class = 'C'\nspeed_m_s = 20\nlength_m = 1000\n", encoding="utf-8")
    out, _ = _json("route", str(route), "-p", "generic_sedan", "--set", "c_t_f=1000", "--set", "c_t_r=1000")
    (w,) = band_warnings(out["warnings"])
    assert w.startswith("generic_sedan: route segment") and "n_max = 2.83 cycles/m" in w


def test_vehicle_study_warns_for_the_car_with_tire_damping():
    from regensus.studies.vehicle_study import run_vehicle_study

    car = rs.Vehicle.from_preset("generic_sedan_emd", c_t_f=800.0, c_t_r=800.0)
    base = rs.Vehicle.from_preset("generic_sedan")
    res, texts = caught(run_vehicle_study, car, base, ("C",), (20.0,), "isotropic", None, 2.0)
    lines = band_warnings(texts)
    assert lines and all(t.startswith("generic_sedan_emd: ") for t in lines), lines
    assert math.isfinite(res.elapsed_s)


def test_vehicle_sweep_command_warns_once(tmp_path):
    from pathlib import Path

    spec = Path(__file__).resolve().parents[1] / "examples" / "sweep_vehicle.toml"
    out, _ = _json("sweep", str(spec), "-o", str(tmp_path / "s"), "--serial", "--no-report", "--set", "c_t_f=500")
    (w,) = band_warnings(out["warnings"])
    assert w.startswith("random-road statistics of the designs") and "n_max = 2.83 cycles/m" in w
    out, _ = _json("sweep", str(spec), "-o", str(tmp_path / "t"), "--serial", "--no-report")
    assert not band_warnings(out["warnings"])  # c_t = 0 in the preset
