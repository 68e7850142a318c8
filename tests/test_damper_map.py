"""The passive damper's force–velocity map read from CSV and the stops' damping c_stop (theory §10.1)."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from cli_helpers import run_error, run_json
from regensus.analysis.loop import parameters_loop
from regensus.errors import ParameterError, PlausibilityWarning
from regensus.mechanics.nonlinear import simulate_nonlinear, simulate_nonlinear_samples
from regensus.mechanics.quarter_car import QuarterCar
from regensus.parameters.damper_map import MAX_MAP_BYTES, read_damper_map
from regensus.parameters.overrides import parse_assignment
from regensus.parameters.suspension import SuspensionParameters
from regensus.roads import ISO8608Road

ROAD_C = ISO8608Road("C", 20.0, seed=1)
#: a map with a knee per side, falling nowhere at its ends
MAP_ROWS = [(-1.0, -500.0), (-0.1, -100.0), (0.1, 300.0), (0.5, 700.0), (1.0, 900.0)]


def _write(path, rows, header="velocity_m_s,force_n"):
    path.write_text(header + "\n" + "".join(f"{v!r},{f!r}\n" for v, f in rows), encoding="utf-8")
    return str(path)


def _quiet(fn, *args, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # tire lift-off on the rough road: warned, not tested here
        return fn(*args, **kw)


def _map_loop_work(rows, amplitude, omega):
    """Oracle, independent of the kernel: ∮ F ds of the piecewise-linear map (with (0, 0), extended beyond the
    table) under ṡ = V cos ωt, in closed form: W = (2/ω) ∫_{−V}^{V} F(v) v / √(V² − v²) dv, segment by segment with
    ∫ v/√(V²−v²) = −√(V²−v²) and ∫ v²/√(V²−v²) = (V²/2) asin(v/V) − (v/2) √(V²−v²)."""
    pts = sorted({*rows, (0.0, 0.0)})
    V = amplitude * omega
    edges = [-math.inf] + [p[0] for p in pts[1:-1]] + [math.inf]
    total = 0.0
    for i in range(len(pts) - 1):
        (v0, f0), (v1, f1) = pts[i], pts[i + 1]
        k = (f1 - f0) / (v1 - v0)
        a = f0 - k * v0  # F = a + k v on this segment's range
        lo, hi = max(edges[i], -V), min(edges[i + 1], V)
        if lo >= hi:
            continue

        def prim(v, a=a, k=k):
            r = math.sqrt(max(V * V - v * v, 0.0))
            return -a * r + k * (0.5 * V * V * math.asin(max(-1.0, min(1.0, v / V))) - 0.5 * v * r)

        total += prim(hi) - prim(lo)
    return 2.0 * total / omega


# ------------------------------------------------------------------------------------------------------ the map
def test_two_point_per_side_map_is_the_bilinear_damper_bit_for_bit(tmp_path):
    # oracle: the bilinear c_s_comp/c_s_reb run; the map (−8, −8 c_reb), (0, 0), (8, 8 c_comp) (8 a power of 2:
    # slopes exact, segments anchored at (0, 0)) gives c ṡ in the same operations: equal bit for bit
    path = _write(tmp_path / "bilinear.csv", [(-8.0, -8 * 500.0), (0.0, 0.0), (8.0, 8 * 1500.0)])
    common = {"stroke_max": 0.03, "F_c": 20.0}
    bil = QuarterCar.from_preset("li2019_car", c_s_comp=1500.0, c_s_reb=500.0, **common)
    mapped = QuarterCar.from_preset("li2019_car", damper_map=path, **common)
    a = _quiet(simulate_nonlinear, bil, ROAD_C, 5.0)
    b = _quiet(simulate_nonlinear, mapped, ROAD_C, 5.0)
    np.testing.assert_array_equal(b.states, a.states)
    assert b.energy.dissipated_damper_j == a.energy.dissipated_damper_j
    assert b.steps == a.steps


@pytest.mark.parametrize("amplitude", [0.004, 0.02, 0.05])  # inside the table, beyond its knee, beyond the table
def test_map_loop_work_is_the_closed_form_integral(tmp_path, amplitude):
    # oracle: the closed-form ∮ F ds of the piecewise-linear map (_map_loop_work, its own code); tolerance 1e-8:
    # the loop's periodic trapezoid on 2^14 samples has O(Δt²) errors at the map's kinks, measured <= 9.1e-10
    path = _write(tmp_path / "map.csv", MAP_ROWS)
    p = SuspensionParameters(m_s=300.0, m_u=40.0, k_s=2e4, k_t=2e5, damper_map=path)
    f = 5.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", PlausibilityWarning)  # the largest amplitude leaves the table (tested below)
        loop = parameters_loop(p, f, amplitude)
    exact = _map_loop_work(MAP_ROWS, amplitude, 2 * math.pi * f)
    assert loop.work_passive_j == pytest.approx(exact, rel=1e-8)
    assert loop.work_j == pytest.approx(exact, rel=1e-8)  # no other element dissipates


def test_map_run_closes_its_ledger_and_warns_beyond_the_table(tmp_path):
    # oracle: energy conservation (the ledger's residual below the nonlinear bound 1e-6, measured ~4e-9); and the
    # passive row equals the trapezoid of F_map(ṡ) ṡ over the samples (an independent quadrature) to 1e-3
    path = _write(tmp_path / "map.csv", [(-0.05, -50.0), (0.05, 150.0)])  # a small table: the run leaves it
    car = QuarterCar.from_preset("li2019_car", damper_map=path, F_c=20.0)
    with pytest.warns(PlausibilityWarning, match="beyond the damper map's table"):
        r = simulate_nonlinear(car, ROAD_C, 5.0)
    assert r.energy.relative_residual < 1e-8
    p_w = r["power_damper_w"]
    trap = float(np.sum(0.5 * (p_w[1:] + p_w[:-1])) * (r.time_s[1] - r.time_s[0]))
    assert trap == pytest.approx(r.energy.dissipated_damper_j, rel=1e-3)


def test_the_point_zero_is_inserted_and_end_extrapolation_is_linear(tmp_path):
    # oracle: the documented law — (0, 0) joins a table without it, beyond the table the end segment continues
    m = read_damper_map(_write(tmp_path / "m.csv", [(-1.0, -400.0), (0.5, 100.0), (1.0, 300.0)]))
    assert m.velocity == (-1.0, 0.0, 0.5, 1.0) and m.force == (-400.0, 0.0, 100.0, 300.0)
    assert m.force_at(2.0) == pytest.approx(300.0 + 400.0 * 1.0, rel=1e-15)  # slope (300 − 100)/0.5
    assert m.force_at(-3.0) == pytest.approx(-400.0 * 3.0, rel=1e-15)  # slope 400 through (0, 0)
    assert m.force_at(0.25) == pytest.approx(50.0, rel=1e-15)


@pytest.mark.parametrize(
    ("content", "text"),
    [
        (None, "does not exist"),
        (b"\xff\xfe\x00bad", "not UTF-8"),
        (b"", "is empty"),
        (b"speed,force\n1,2\n", "the header must be"),
        (b"velocity_m_s,force_n\n", "has no rows"),
        (b"velocity_m_s,force_n\n1,2,3\n", "exactly 2 columns"),
        (b"velocity_m_s,force_n\nSECRET,2\n", "must be numbers"),
        (b"velocity_m_s,force_n\nnan,2\n", "must be finite"),
        (b"velocity_m_s,force_n\n1,inf\n", "must be finite"),
        (b"velocity_m_s,force_n\n1,10\n0.5,5\n", "strictly increasing"),
        (b"velocity_m_s,force_n\n1,-10\n", "opposite sign"),
        (b"velocity_m_s,force_n\n0,5\n1,10\n", "force at 0 m/s must be 0"),
        (b"velocity_m_s,force_n\n0.5,100\n1,50\n", "would turn active"),
        (b"velocity_m_s,force_n\n1e3,1\n", "|velocity| must be"),
        (b"velocity_m_s,force_n\n" + b"1," * (MAX_MAP_BYTES // 2) + b"\n", "more than"),
    ],
)
def test_bad_maps_are_refused_in_one_line_without_their_contents(tmp_path, content, text):
    path = tmp_path / "m.csv"
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(ParameterError, match=text) as err:
        SuspensionParameters(m_s=300.0, m_u=40.0, k_s=2e4, k_t=2e5, damper_map=str(path))
    msg = str(err.value)
    assert "\n" not in msg and "SECRET" not in msg


def test_map_with_the_passive_damper_is_refused(tmp_path):
    path = _write(tmp_path / "m.csv", MAP_ROWS)
    for extra in ({"c_s": 1000.0}, {"c_s_comp": 1000.0}, {"v_blowoff": 0.3, "c_blowoff": 100.0, "c_s": 1.0}):
        with pytest.raises(ParameterError, match="damper_map replaces the passive damper"):
            SuspensionParameters(m_s=300.0, m_u=40.0, k_s=2e4, k_t=2e5, damper_map=path, **extra)


def test_map_from_the_command_line(tmp_path):
    # oracle: the closed form of the map's loop (as above); --set keeps the path as given (case included)
    path = _write(tmp_path / "Map.csv", MAP_ROWS)
    assert parse_assignment(f"damper_map={path}") == ("damper_map", path)
    out = run_json("loop", "--frequency", "3", "--amplitude", "0.004", "--set", f"damper_map={path}")
    exact = _map_loop_work(MAP_ROWS, 0.004, 6 * math.pi)
    assert out["work_passive_j"] == pytest.approx(exact, rel=1e-6)
    msg = run_error("loop", "--frequency", "3", "--amplitude", "0.004", "--set", "damper_map=/nonexistent/m.csv")
    assert msg.startswith("error: damper_map '/nonexistent/m.csv' does not exist")


# ------------------------------------------------------------------------------------------ the stops' damping
def test_stop_damping_restitution_is_the_damped_contact_closed_form():
    # oracle: a linear spring–dashpot contact (relative mass μ, k_stop, c_stop) released where it started:
    # e = exp(−ζπ/√(1−ζ²)), ζ = c_stop/(2√(k_stop μ)); the springs k_s, k_t (0.01 N/m, their bound) perturb it by
    # < 1e-8; tolerance 1e-7 (the integrator's rtol 1e-11: measured 5.9e-9); and the stop row holds the lost ½ μ v0² (1 − e²)
    m, k, zeta, v0 = 1e4, 1e8, 0.2, 1.0
    mu = m * m / (2 * m)
    c = 2 * zeta * math.sqrt(k * mu)
    p = SuspensionParameters(m_s=m, m_u=m, k_s=0.01, k_t=0.01, stroke_max=0.01, k_stop=k, c_stop=c)
    t = np.arange(251) / 5000.0  # 0.05 s: approach (10 ms), contact (~23 ms), free flight (short of the other stop)
    r = simulate_nonlinear_samples(QuarterCar(p), t, np.zeros_like(t), x0=[0.0, 0.0, 0.0, v0], rtol=1e-11)
    v_end = r.states[-1, 3] - r.states[-1, 1]
    e = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    assert -v_end / v0 == pytest.approx(e, rel=1e-7)
    # one contact: its entry and exit are events (retaken steps); a retake that ends a hair short of the crossing is
    # retaken once more, which rounding decides (the former quarter-car integrator gave 3 with v0 one ulp lower,
    # this one gives 3 at v0 and 2 one ulp either side: measured), so 2 or 3
    assert 2 <= r.stop_contacts <= 3
    assert r.energy.dissipated_stop_j == pytest.approx(0.5 * mu * v0**2 * (1 - e**2), rel=1e-7)
    assert r.energy.relative_residual < 1e-9


def test_stop_damping_run_closes_its_ledger_with_its_own_row():
    # oracle: energy conservation with the stop row (residual below the bound; measured ~4e-9); c_stop = 0 is the
    # run without the parameter bit for bit (no dissipated_stop_j row then)
    base = {"F_c": 20.0, "stroke_max": 0.02}
    damped = QuarterCar.from_preset("li2019_car", c_stop=2000.0, **base)
    r = _quiet(simulate_nonlinear, damped, ROAD_C, 10.0)
    d = r.energy.to_dict()
    assert d["dissipated_stop_j"] > 0 and d["relative_residual"] < 1e-8
    a = _quiet(simulate_nonlinear, QuarterCar.from_preset("li2019_car", **base), ROAD_C, 3.0)
    b = _quiet(simulate_nonlinear, QuarterCar.from_preset("li2019_car", c_stop=0.0, **base), ROAD_C, 3.0)
    np.testing.assert_array_equal(a.states, b.states)
    assert "dissipated_stop_j" not in a.energy.to_dict()


def test_loop_with_stop_damping_against_quadrature():
    """The stop dashpot's loop work under s = X sin ωt: the closed form 4 c_stop X² ω (π/4 − θ₀/2 − sin 2θ₀/4) against
    scipy quad of c_stop ṡ² over the contact intervals |s| > s_max (an independent integration); 1e-9 relative.
    Before, ``loop`` failed its own resolution check there (the force jumps at contact)."""
    from scipy.integrate import quad

    from regensus.analysis.loop import parameters_loop
    from regensus.mechanics.quarter_car import QuarterCar

    p = QuarterCar.from_preset("li2019_car").params.with_overrides(stroke_max=0.02, c_stop=2000.0)
    f, X = 1.5, 0.03
    w = 2 * np.pi * f
    lp = parameters_loop(p, f, X)
    t0 = np.arcsin(0.02 / X) / w  # contact from t0 to T/2 − t0, and its mirror
    one, _ = quad(lambda t: 2000.0 * (X * w * np.cos(w * t)) ** 2, t0, 0.5 / f - t0, epsabs=0, epsrel=1e-12)
    assert lp.work_stop_j == pytest.approx(2 * one, rel=1e-9)
    # the whole loop: the EM damper's π c_e ω X² plus the stops (the inerter and the stop spring do no net work)
    assert lp.work_j == pytest.approx(np.pi * p.em_damping * w * X**2 + 2 * one, rel=1e-6)


def test_a_map_steeper_than_a_damping_coefficient_is_refused(tmp_path):
    # a hostile pass: 1e9 N within 1e-6 m/s (a slope of 1e15 N·s/m) was accepted and gave c_eq = 5e14 N·s/m
    from regensus.errors import InputFileError
    from regensus.parameters.damper_map import read_damper_map

    p = tmp_path / "steep.csv"
    p.write_text("velocity_m_s,force_n\n-1,-1000\n1e-6,1e9\n", encoding="utf-8")
    with pytest.raises(InputFileError, match="above 1e\\+08 N·s/m"):
        read_damper_map(str(p))
