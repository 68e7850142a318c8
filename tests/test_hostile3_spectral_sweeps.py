"""Hostile pass 3 (issue 20, part C): spectral statistics of lightly damped and undamped designs, and sweeps.

Oracles (independent of the spectral code):

* **Lyapunov**: the quarter car (with its inerter b) driven by white road velocity — the ISO 8608 n^-2 law is
  white road velocity, one-sided PSD (2π n0)² G0 u — has the stationary covariance P of
  ``F P + P Fᵀ + W G Gᵀ = 0`` (scipy.linalg.solve_continuous_lyapunov), W = (2π n0)² G0 u / 2.
* **Energy injection** (closed form): with c_t = 0 the road feeds each tire the mean power
  ``k_t W / 2 = (2π n0)² G0 u k_t / 4`` (Itô: the tire spring's energy gains ½ k_t per unit variance of the
  white road displacement increment), whatever the damping, and all of it is dissipated in the suspension:
  ``P_motor + P_damper = (2π n0)² G0 u k_t / 4`` per wheel, independent of c. For the half car with the
  dynamic index I_y = m_s l_f l_r the axles decouple into two quarter cars, so the total holds there too.

Each CLI case runs in-process (typer's CliRunner): exit 0 with a checked value, or exit 2 with one readable
stderr line (no traceback) containing a substring.
"""

from __future__ import annotations

import json
import math
import warnings

import numpy as np
import pytest
import scipy.linalg

from cli_helpers import runner
from regensus.analysis.random_road import random_road_statistics, spectral_statistics
from regensus.analysis.spectral_grid import log_grid, refined_grid
from regensus.analysis.vehicle import vehicle_random_road_statistics
from regensus.analysis.vehicle_spectral import vehicle_spectral_statistics
from regensus.cli import app
from regensus.errors import ParameterError
from regensus.mechanics.vehicle import Vehicle
from regensus.parameters.presets import parameters

N0 = 0.1  # cycles/m, ISO 8608 reference spatial frequency
#: ISO 8608 G_d(n0) per class [m³] (geometric means: 16e-6 for A, ×4 per class)
G0 = {c: 16e-6 * 4**i for i, c in enumerate("ABCDEFGH")}


def injected_power(cls: str, u: float, k_t: float) -> float:
    """Mean power the white road velocity feeds one tire of stiffness k_t [W]: (2π n0)² G0 u k_t / 4."""
    return (2 * math.pi * N0) ** 2 * G0[cls] * u * k_t / 4


def lyapunov(p, cls: str, u: float) -> dict[str, float]:
    """Variances of the quarter car (inerter b, constant c_t = 0) under white road velocity (module docstring).

    States y = [x_s − x_g, x_u − x_g, v_s, v_u]; M = [[m_s + b, −b], [−b, m_u + b]], the road enters only as
    ẏ_1,2 −= v_g (with c_t = 0 there is no force from v_g)."""
    b, c = p.inertance, p.c_s + p.em_damping
    M = np.array([[p.m_s + b, -b], [-b, p.m_u + b]])
    K = np.array([[p.k_s, -p.k_s], [-p.k_s, p.k_s + p.k_t]])
    C = np.array([[c, -c], [-c, c]])
    Mi = np.linalg.inv(M)
    F = np.zeros((4, 4))
    F[:2, 2:] = np.eye(2)
    F[2:, :2] = -Mi @ K
    F[2:, 2:] = -Mi @ C
    G = np.array([-1.0, -1.0, 0.0, 0.0])
    W = (2 * math.pi * N0) ** 2 * G0[cls] * u / 2
    P = scipy.linalg.solve_continuous_lyapunov(F, -W * np.outer(G, G))
    acc = F[2]
    return {
        "body_acceleration": float(acc @ P @ acc),
        "stroke": float(P[0, 0] + P[1, 1] - 2 * P[0, 1]),
        "tire_deflection": float(P[1, 1]),
        "rel_velocity": float(P[2, 2] + P[3, 3] - 2 * P[2, 3]),
    }


WIDE = (1e-6, 1e5)  # cycles/m: at 20 m/s 2e-5 … 2e6 Hz; the tails beyond are < 2e-6 of every variance below


# ----------------------------------------------------------------------------- oracles through the API
@pytest.mark.parametrize("c_e", [10.0, 100.0, 1500.0])
def test_quarter_car_converges_to_lyapunov(c_e):
    p = parameters("li2019_car", {"c_e": c_e})  # c_s = 0, c_t = 0, inerter b = 7.48 kg
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        st = random_road_statistics(p, "C", 20.0, band=WIDE)  # default 4001 points, refined around the modes
    ref = lyapunov(p, "C", 20.0)
    # tolerance 2e-4: the refined grid's 1e-4 (measured ≤ 4e-5 on a Lorentzian) plus the band's tails (< 2e-6:
    # stroke and rel. velocity decay as f^-4 and faster, the tire deflection as f^-2: tail 2.6e-11 m² of 1.6e-5)
    assert st.body_acceleration_rms**2 == pytest.approx(ref["body_acceleration"], rel=2e-4)
    assert st.suspension_stroke_rms**2 == pytest.approx(ref["stroke"], rel=2e-4)
    assert st.tire_deflection_rms**2 == pytest.approx(ref["tire_deflection"], rel=2e-4)
    assert st.power_motor_w == pytest.approx(c_e * ref["rel_velocity"], rel=2e-4)
    # and the energy-injection closed form, independent of c (same tolerance)
    assert st.power_motor_w == pytest.approx(injected_power("C", 20.0, p.k_t), rel=2e-4)


def test_vectorised_quarter_car_refines_the_unresolved_designs():
    designs = [10.0, 1500.0, 0.05]
    p = [parameters("li2019_car", {"c_e": c}) for c in designs]
    d = {k: np.array([q.values()[k] for q in p]) for k in ("m_s", "m_u", "k_s", "k_t", "c_s", "c_e", "b")}
    d["c_t"] = np.zeros(3)
    f, w = log_grid((WIDE[0] * 20, WIDE[1] * 20), 4001)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        got = spectral_statistics(d, "C", 20.0, band=WIDE, n_points=4001)
    for i, q in enumerate(p):
        ref = lyapunov(q, "C", 20.0)
        # the shared 4001-point grid resolves design 1 only; designs 0 and 2 are integrated again on their own
        # refined grids: 2e-4 (refined grid 1e-4, band tails < 2e-6) against the Lyapunov solution
        assert float(got["body_acceleration_rms"][i]) ** 2 == pytest.approx(ref["body_acceleration"], rel=2e-4)
        assert float(got["suspension_stroke_rms"][i]) ** 2 == pytest.approx(ref["stroke"], rel=2e-4)
        assert float(got["power_motor_w"][i]) == pytest.approx(injected_power("C", 20.0, q.k_t), rel=2e-4)
    # the uniform grid alone (what every path used before) is far off at c_e = 10 over this band
    from regensus.analysis.harmonic import harmonic_response
    from regensus.roads import iso8608_psd_temporal

    hr = harmonic_response({k: v[:1, None] for k, v in d.items()}, f, 1.0)
    plain = float(np.sum(hr.body_acceleration_peak[0] ** 2 * iso8608_psd_temporal(f, "C", 20.0) * w))
    assert abs(plain / lyapunov(p[0], "C", 20.0)["body_acceleration"] - 1) > 0.01


def test_refined_grid_stays_small_and_is_the_uniform_grid_when_resolved():
    band = (0.22, 56.6)
    f0, w0 = log_grid(band, 4001)
    f, w = refined_grid(band, 4001, [1.2, 11.0], [0.3, 0.25])
    assert np.array_equal(f, f0) and np.array_equal(w, w0)  # nothing to refine: exactly the old grid
    f, w = refined_grid(band, 4001, [1.2, 11.0], [1e-6, 1e-6])
    assert f.size < 4001 + 2 * 400  # a few hundred points per mode, whatever ζ
    assert np.all(np.diff(f) > 0) and w.sum() == pytest.approx(band[1] - band[0], rel=1e-12)  # ∫ 1 df exact


def test_undamped_quarter_car_is_refused():
    p = parameters("li2019_car", {"c_e": 0.0})
    with pytest.raises(ParameterError, match="body mode .* undamped"):
        random_road_statistics(p, "C", 20.0)


def test_decoupled_half_car_matches_two_quarter_cars():
    v = Vehicle.from_preset("generic_sedan_emd", "half", c_e_f=10.0, c_e_r=10.0, I_y=1400 * 1.2 * 1.5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        st = vehicle_random_road_statistics(v, "C", 20.0, "identical", band=WIDE)
    # identical tracks (the half car runs on the mean of each axle's tracks, theory §9.2: identical tracks make
    # that mean the one track); I_y = m_s l_f l_r: each axle is a quarter car with m_s l_r / L (front) on its two wheels (rates ×2)
    for c, share in (("f", 1.5 / 2.7), ("r", 1.2 / 2.7)):
        w = v.params.wheel_rates(c)  # the preset's corner at the wheel (motion ratio 1)
        corner = parameters(
            "li2019_car",
            {
                "m_s": 1400 * share / 2,
                "m_u": w["m_u"],
                "k_s": w["k_s"],
                "k_t": w["k_t"],
                "c_e": 10.0,
                "c_s": 0.0,
                "c_t": 0.0,
                "b": w["b"],
            },
        )
        ref = lyapunov(corner, "C", 20.0)
        # tolerance 2e-4 as the quarter car's (refined grid 1e-4, band tails < 2e-6)
        assert st.corners[c]["suspension_stroke_rms"] ** 2 == pytest.approx(ref["stroke"], rel=2e-4)
        assert st.corners[c]["tire_deflection_rms"] ** 2 == pytest.approx(ref["tire_deflection"], rel=2e-4)
    assert st.power_motor_w == pytest.approx(4 * injected_power("C", 20.0, 200000.0), rel=2e-4)


def test_vehicle_kernel_refuses_undamped_and_refines_the_unresolved():
    v = Vehicle.from_preset("generic_sedan_emd")
    with pytest.raises(ParameterError, match="design 1: the .* mode .* undamped"):
        vehicle_spectral_statistics({"c_e_f": [1800.0, 0.0], "c_e_r": [1800.0, 0.0]}, v, "C", 20.0)
    got = vehicle_spectral_statistics({"c_e_f": [1800.0, 100.0, 5.0], "c_e_r": [1800.0, 100.0, 5.0]}, v, "C", 20.0)
    for i, ce in enumerate((1800.0, 100.0, 5.0)):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ref = vehicle_random_road_statistics(v.with_overrides(c_e_f=ce, c_e_r=ce), "C", 20.0, n_points=16001)
        # the kernel (201 points, refined for designs 1 and 2) against the state-space path on a refined 16001-point
        # grid: each ≤ 1e-4 of the converged value, so 2e-4
        assert got["body_acceleration_rms"][i] == pytest.approx(ref.rms["heave_acceleration"], rel=2e-4)
        assert got["power_motor_w"][i] == pytest.approx(ref.power_motor_w, rel=2e-4)
        assert got["tire_load_rms"][i] == pytest.approx(ref.worst("tire_load_rms"), rel=2e-4)


def test_symmetric_split_of_the_full_car_poles_matches_the_full_state_matrix():
    from regensus.analysis.vehicle_spectral import _poles, _state_eigenvalues, design_arrays, system_arrays

    rng = np.random.default_rng(3)
    v = Vehicle.from_preset("generic_sedan_emd")
    d = {
        "c_e_f": rng.uniform(0, 5000, 64),
        "I_x": rng.uniform(100, 2000, 64),
        "k_arb_f": rng.uniform(0, 2e5, 64),
        "b_r": rng.uniform(0, 100, 64),
        "w_r": rng.uniform(1.2, 1.8, 64),
    }
    cols, n = design_arrays(d, v.params)
    K, M, C = system_arrays(v.params, cols, n, "full")[:3]
    a, b = np.sort_complex(_poles(K, M, C, "full")), np.sort_complex(_state_eigenvalues(K, M, C))
    # oracle: the 14×14 state matrix's eigenvalues; the 8×8 + 6×6 blocks are an exact similarity, so they agree
    # to rounding (tolerance 1e-9 of the largest |λ|, ~1e4 times the eigenvalue solver's 1e-13)
    assert np.max(np.abs(a - b)) < 1e-9 * np.max(np.abs(b))


def test_tire_damping_law_alone_is_resolved():
    for ce in (0.0, 10.0):
        p = parameters("li2019_car", {"c_e": ce, "c_t": "law"})  # the law damps the body mode only weakly
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            a = random_road_statistics(p, "C", 20.0)
            b = random_road_statistics(p, "C", 20.0, n_points=200001)  # refined too: a 50× finer base grid
        for k in ("body_acceleration_rms", "tire_load_rms", "power_tire_w"):
            # both ≤ 1e-4 of the converged value (theory §8.3), so 2e-4 between them
            assert getattr(a, k) == pytest.approx(getattr(b, k), rel=2e-4), (ce, k)


# ----------------------------------------------------------------------------- the CLI cases
def _run(args):
    return runner.invoke(app, [str(a) for a in args])


def _power_qc(cls="C", u=20.0, k_t=192000.0, tol=3e-3):
    """Check: the quarter car's P_motor + P_damper is the injected power (module docstring). Tolerance 0.3 %:
    the ISO band (0.011–2.83 cycles/m) misses the dissipation outside it (≤ 0.23 % measured at 20 m/s for
    c_e from 0.05 to 1e5 N·s/m; an unresolved grid was 0.8 % off at c_e = 10 and 100 % at c_e = 0)."""

    def check(d):
        assert d["power_motor_w"] + d["power_damper_w"] == pytest.approx(injected_power(cls, u, k_t), rel=tol)

    return check


def _power_half(cls="C", u=20.0, tol=3e-3):
    """The decoupled half car (I_y = m_s l_f l_r) of generic_sedan_emd: four tires of k_t = 2e5 N/m."""

    def check(d):
        assert d["power_absorbed_w"] == pytest.approx(4 * injected_power(cls, u, 200000.0), rel=tol)

    return check


def _converged(ce, tracks="isotropic", cls="C"):
    """Check: the CLI's full car equals the same car on a 4× finer (also refined) grid to 2e-4 (each ≤ 1e-4)."""

    def check(d):
        v = Vehicle.from_preset("generic_sedan_emd", c_e_f=ce, c_e_r=ce)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ref = vehicle_random_road_statistics(v, cls, 20.0, tracks, n_points=16001).to_dict()
        for k in ("body_acceleration_rms", "tire_load_rms", "power_motor_w", "roll_acceleration_rms"):
            assert d[k] == pytest.approx(ref[k], rel=2e-4, abs=1e-6 * ref["body_acceleration_rms"]), k  # roll ≈ 0

    return check


def _qc_converged(preset, **over):
    """Check: the CLI's quarter car equals the same car on a 16× finer (also refined) grid to 2e-4 (each ≤ 1e-4)."""

    def check(d):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ref = random_road_statistics(parameters(preset, over), "C", 20.0, n_points=64001).to_dict()
        for k in ("body_acceleration_rms", "tire_load_rms", "suspension_stroke_rms", "power_motor_w", "power_damper_w"):
            assert d[k] == pytest.approx(ref[k], rel=2e-4, abs=1e-12), k

    return check


def _finite(d):
    assert all(math.isfinite(d[k]) for k in ("body_acceleration_rms", "tire_load_rms", "power_motor_w"))


Q = ["random", "-p", "li2019_car", "-c", "C", "-u", "20"]
V = ["random", "-p", "generic_sedan_emd", "-c", "C", "-u", "20"]
HALF = [
    *V,
    "--model",
    "half",
    "--set",
    "I_y=2520",
    "--tracks",
    "identical",
]  # the mean of identical tracks is the one track (theory §9.2)


def both(ce):
    return ["--set", f"c_e_f={ce}", "--set", f"c_e_r={ce}"]


RANDOM_CASES = [
    # quarter car: undamped and nearly undamped
    ("qc c_e=0", [*Q, "--set", "c_e=0"], 2, "body mode (1.24 Hz) is undamped"),
    ("qc c_e=1e-4", [*Q, "--set", "c_e=1e-4"], 2, "undamped"),
    ("qc all zero", [*Q, "--set", "c_e=0", "--set", "c_s=0", "--set", "c_t=0"], 2, "give it suspension damping"),
    (
        "qc passive c_s=0",
        ["random", "-p", "li2019_car_passive", "-c", "C", "-u", "20", "--set", "c_s=0"],
        2,
        "undamped",
    ),
    ("qc c_e=0 c_s=500", [*Q, "--set", "c_e=0", "--set", "c_s=500"], 0, _power_qc()),
    ("qc c_e=0 c_t=law", [*Q, "--set", "c_e=0", "--set", "c_t=law"], 0, _finite),
    ("qc c_e=0 c_t=100", [*Q, "--set", "c_e=0", "--set", "c_t=100"], 0, _finite),
    *[(f"qc c_e={c}", [*Q, "--set", f"c_e={c}"], 0, _power_qc()) for c in (0.05, 1, 10, 100, 1500, 5000, 1e5)],
    ("qc c_e=10 b=200", [*Q, "--set", "c_e=10", "--set", "b=200"], 0, _power_qc()),
    ("qc c_e=10 b=0", [*Q, "--set", "c_e=10", "--set", "b=0"], 0, _power_qc()),
    ("qc c_e=10 k_t=4e5", [*Q, "--set", "c_e=10", "--set", "k_t=4e5"], 0, _power_qc(k_t=4e5)),
    *[
        (f"qc class {c}", ["random", "-p", "li2019_car", "-c", c, "-u", "20", "--set", "c_e=10"], 0, _power_qc(c))
        for c in "ABDEFGH"
    ],
    (
        "qc class lower-case",
        ["random", "-p", "li2019_car", "-c", "c", "-u", "20", "--set", "c_e=10"],
        0,
        _power_qc("C"),
    ),
    *[
        (
            f"qc speed {u}",
            ["random", "-p", "li2019_car", "-c", "C", "-u", u, "--set", "c_e=10"],
            0,
            _power_qc(u=float(u), tol=5e-3),
        )
        for u in (10, 40, 70)
    ],
    *[
        (f"preset {p}", ["random", "-p", p, "-c", "C", "-u", "20"], 0, _qc_converged(p))
        for p in ("li2019_car", "li2019_car_passive", "li2019_rig", "wang_hybrid")
    ],
    (
        "wang_hybrid undamped but the tire law",
        ["random", "-p", "wang_hybrid", "-c", "C", "-u", "20", "--set", "c_s=0", "--set", "c_e=0"],
        0,
        _qc_converged("wang_hybrid", c_s=0.0, c_e=0.0),
    ),
    ("qc class Z", ["random", "-p", "li2019_car", "-c", "Z", "-u", "20"], 2, "class"),
    ("qc speed 0", ["random", "-p", "li2019_car", "-c", "C", "-u", "0"], 2, "speed"),
    ("qc speed nan", ["random", "-p", "li2019_car", "-c", "C", "-u", "nan"], 2, "speed"),
    ("qc speed -5", ["random", "-p", "li2019_car", "-c", "C", "-u", "-5"], 2, "speed"),
    ("qc c_e=-1", [*Q, "--set", "c_e=-1"], 2, "c_e"),
    ("qc c_e=nan", [*Q, "--set", "c_e=nan"], 2, "c_e"),
    ("qc vehicle name", [*Q, "--set", "c_e_f=10"], 2, "c_e_f"),
    ("qc --tracks", [*Q, "--tracks", "identical"], 2, "--tracks"),
    # full car
    ("full all zero", [*V, *both(0)], 2, "mode (1.95 Hz) is undamped"),
    ("full tiny", [*V, *both(1e-3)], 2, "undamped"),
    ("full front zero", [*V, "--set", "c_e_f=0"], 2, "wheel_hop_front mode"),
    ("full rear zero", [*V, "--set", "c_e_r=0"], 2, "undamped"),
    ("full zero, tracks identical", [*V, *both(0), "--tracks", "identical"], 2, "undamped"),
    ("full zero, seat", [*V, *both(0), "--seat", "0.3,0.2"], 2, "undamped"),
    (
        "full passive zero",
        ["random", "-p", "generic_sedan", "-c", "C", "-u", "20", "--set", "c_s_f=0", "--set", "c_s_r=0"],
        2,
        "undamped",
    ),
    *[(f"full c_e={c}", [*V, *both(c)], 0, _converged(c)) for c in (1, 10, 100, 1800)],
    ("full c_e=10 independent", [*V, *both(10), "--tracks", "independent"], 0, _converged(10, "independent")),
    ("full c_e=10 identical", [*V, *both(10), "--tracks", "identical"], 0, _converged(10, "identical")),
    (
        "full c_e=10 class H",
        ["random", "-p", "generic_sedan_emd", "-c", "H", "-u", "20", *both(10)],
        0,
        _converged(10, cls="H"),
    ),
    ("full quarter name", [*V, "--set", "c_e=10"], 2, "c_e"),
    ("full bad tracks", [*V, "--tracks", "bogus"], 2, "tracks"),
    ("full bad seat", [*V, "--seat", "x"], 2, "--seat"),
    ("full rectifier", [*V, "--set", "transmission_f=rectifier"], 2, "linear dampers"),
    ("full F_c", [*V, "--set", "F_c_r=5"], 2, "linear dampers"),
    # half car, decoupled (I_y = m_s l_f l_r): closed-form power
    ("half all zero", [*V, "--model", "half", *both(0)], 2, "undamped"),
    *[(f"half c_e={c}", [*HALF, *both(c)], 0, _power_half()) for c in (1, 10, 100, 1800)],
    *[
        (
            f"half class {c}",
            [
                "random",
                "-p",
                "generic_sedan_emd",
                "-c",
                c,
                "-u",
                "20",
                "--model",
                "half",
                "--set",
                "I_y=2520",
                "--tracks",
                "identical",
                *both(10),
            ],
            0,
            _power_half(c),
        )
        for c in "AE"
    ],
    ("half bad model", [*V, "--model", "quarter"], 2, "--model"),
    # other commands on the same spectral path
    ("modes undamped", ["modes", "-p", "li2019_car", "--set", "c_e=0"], 0, lambda d: None),
    (
        "harmonic undamped",
        ["harmonic", "-p", "li2019_car", "--set", "c_e=0", "-f", "3", "-a", "0.01"],
        0,
        lambda d: None,
    ),
]


@pytest.mark.parametrize("name, args, code, expect", RANDOM_CASES, ids=[c[0] for c in RANDOM_CASES])
def test_random_cli(name, args, code, expect):
    res = _run([*args, "--json"] if code == 0 else args)
    assert res.exit_code == code, (res.stdout, res.stderr)
    assert "Traceback" not in res.output
    if code == 0:
        expect(json.loads(res.stdout))
    else:
        lines = [ln for ln in res.stderr.strip().splitlines() if ln]
        assert len(lines) == 1, res.stderr
        assert expect in lines[0], lines[0]


# ----------------------------------------------------------------------------- sweeps
VEHICLE_TOML = """
preset = "generic_sedan_emd"
analysis = "{analysis}"
{set}
[design]
method = "grid"
[design.parameters]
{params}
{settings}
"""
RR = '[random_road]\nroad_class = "C"\nspeed_m_s = 20\n'
TD = '[time_domain]\nroad = "sine:1.5:0.01"\nduration_s = 0.5\n'
QC_TOML = """
preset = "li2019_car"
analysis = "random_road"
{set}
[design]
method = "grid"
[design.parameters]
{params}
[random_road]
road_class = "C"
speed_m_s = 20
{extra}
"""
CE_F = "c_e_f = { min = 1500, max = 2500, n = 2 }"


def _sweep_file(tmp_path, text):
    p = tmp_path / "s.toml"
    p.write_text(text, encoding="utf-8")
    return p


def V_T(set_="", params=CE_F, settings=RR, analysis="random_road"):
    return VEHICLE_TOML.format(set=set_, params=params, settings=settings, analysis=analysis)


def Q_T(set_="", params="c_e = { values = [1000.0, 2000.0] }", extra=""):
    return QC_TOML.format(set=set_, params=params, extra=extra)


SWEEP_CASES = [
    # item 2: nonlinear elements on a vehicle random-road sweep
    *[
        (f"vehicle set {s}", V_T(f"set = {{ {s} }}"), [], 2, "linear dampers")
        for s in (
            "F_c_f = 50.0",
            'transmission_f = "rectifier"',
            "stroke_max_f = 0.1",
            "c_s_comp_r = 1000.0",
            "eta_screw_fwd_f = 0.9",
            "c_fric_r = 10.0",
            "v_blowoff_f = 0.3, c_blowoff_f = 500.0, c_s_f = 1000.0",
        )
    ],
    ("vehicle set v_blowoff alone", V_T("set = { v_blowoff_f = 0.3 }"), [], 2, "needs both v_blowoff"),
    *[
        (f"vehicle design {p}", V_T(params=f"{p} = {{ values = [1.0, 2.0] }}"), [], 2, "nonlinear damper element")
        for p in ("F_c_f", "stroke_max_r", "friction_smoothing_m_s_f", "k_stop_r", "c_stop_f")
    ],
    ("vehicle --set F_c_f", V_T(), ["--set", "F_c_f=5"], 2, "linear dampers"),
    ("vehicle --set rectifier", V_T(), ["--set", "transmission_r=rectifier"], 2, "linear dampers"),
    (
        "vehicle time-domain F_c_f",
        V_T("set = { F_c_f = 50.0 }", settings=TD, analysis="time_domain"),
        [],
        2,
        "linear dampers",
    ),
    # item 3: engine options
    ("--serial --workers", V_T(), ["--serial", "--workers", "1000"], 2, "--workers"),
    ("--engine serial --workers", V_T(), ["--engine", "serial", "--workers", "2"], 2, "--workers"),
    ("--serial --scheduler", V_T(), ["--serial", "--scheduler", "tcp://127.0.0.1:1"], 2, "not both"),
    ("--serial --engine dask", V_T(), ["--serial", "--engine", "dask"], 2, "not both"),
    ("--engine serial --scheduler", V_T(), ["--engine", "serial", "--scheduler", "tcp://127.0.0.1:1"], 2, "not both"),
    ("--workers 0", V_T(), ["--workers", "0"], 2, "--workers"),
    ("--workers -3", V_T(), ["--workers", "-3"], 2, "--workers"),
    ("--engine bogus", V_T(), ["--engine", "bogus"], 2, "engine"),
    # item 4: --set names on a vehicle preset
    ("vehicle --set c_e", V_T(), ["--set", "c_e=2000"], 2, "c_e_f and c_e_r"),
    ("vehicle --set k_s", V_T(), ["--set", "k_s=2000"], 2, "k_s_f and k_s_r"),
    ("vehicle set c_e", V_T("set = { c_e = 2000.0 }"), [], 2, "c_e_f and c_e_r"),
    ("vehicle --set typo", V_T(), ["--set", "c_e_rr=2000"], 2, "did you mean c_e_r"),
    ("quarter --set c_e_r", Q_T(), ["--set", "c_e_r=2000"], 2, "did you mean c_e"),
    # item 5: lists and tables in set
    ("set ocv_soc list", Q_T("set = { ocv_soc = [0.0, 0.5, 1.0] }"), [], 2, 'ocv_table = "ocv.csv"'),
    ("set ocv_v list", Q_T("set = { ocv_v = [3.0, 4.2] }"), [], 2, "got a list"),
    ("set table", Q_T("set = { k_s = { a = 1 } }"), [], 2, "got a table"),
    # spectral checks of the sweeps
    ("quarter sweep undamped", Q_T(params="c_e = { values = [0.0, 1000.0] }"), [], 2, "design 0: the body mode"),
    ("quarter sweep refined", Q_T(params="c_e = { values = [10.0, 1000.0] }"), [], 0, None),
    (
        "vehicle sweep undamped",
        V_T(params="c_e_f = { values = [1800.0, 0.0] }\nc_e_r = { values = [0.0] }"),
        [],
        2,
        "undamped",
    ),
    ("vehicle sweep refined", V_T(params="c_e_f = { values = [1800.0, 100.0] }"), [], 0, None),
    # bad keys and values
    ("unknown top key", Q_T("bogus = 1"), [], 2, "unknown key"),
    ("n_points 50", Q_T(extra="n_points = 50"), [], 2, "n_points"),
    ("n_points text", Q_T(extra='n_points = "x"'), [], 2, "n_points"),
    ("road class Z", Q_T().replace('road_class = "C"', 'road_class = "Z"'), [], 2, "road_class"),
    ("speed -1", Q_T().replace("speed_m_s = 20", "speed_m_s = -1"), [], 2, "speed_m_s"),
    ("speed nan", Q_T().replace("speed_m_s = 20", "speed_m_s = nan"), [], 2, "speed_m_s"),
    ("vehicle tracks bogus", V_T(settings=RR + 'tracks = "bogus"\n'), [], 2, "tracks"),
    ("vehicle model quarter", V_T(settings=RR + 'model = "quarter"\n'), [], 2, "model"),
    ("vehicle output unknown", V_T(settings=RR + 'outputs = ["bogus"]\n'), [], 2, "bogus"),
    ("vehicle design unknown", V_T(params="c_e_x = { values = [1.0] }"), [], 2, "unknown vehicle parameter"),
    ("vehicle quarter-car design name", V_T(params="c_e = { values = [1.0] }"), [], 2, "c_e_f and c_e_r"),
    ("quarter tracks", Q_T(extra='tracks = "identical"'), [], 2, "vehicle presets"),
    ("unknown preset", Q_T().replace('"li2019_car"', '"nope"'), [], 2, "nope"),
    # and the runs that must work
    ("vehicle --set c_e_r runs", V_T(), ["--set", "c_e_r=2000"], 0, None),
    (
        "vehicle resolved at n_points",
        V_T(params="c_e_f = { values = [100.0] }\nc_e_r = { values = [100.0] }", settings=RR + "n_points = 1401\n"),
        [],
        0,
        None,
    ),
]


@pytest.mark.parametrize("name, text, extra, code, expect", SWEEP_CASES, ids=[c[0] for c in SWEEP_CASES])
def test_sweep_cli(tmp_path, name, text, extra, code, expect):
    f = _sweep_file(tmp_path, text)
    out = tmp_path / "out"
    res = _run(["sweep", f, "-o", out, "--no-report", *extra, *(["--json"] if code == 0 else [])])
    assert res.exit_code == code, (res.stdout, res.stderr)
    assert "Traceback" not in res.output
    if code == 0:
        d = json.loads(res.stdout)
        assert d["designs_computed"] == d["n_designs"] > 0
        return
    lines = [ln for ln in res.stderr.strip().splitlines() if ln]
    assert len(lines) == 1, res.stderr
    assert expect in lines[0], lines[0]
    assert "function-before" not in lines[0] and "refuse_bool" not in lines[0]
    assert not out.exists(), "a refused sweep wrote its folder"


# ----------------------------------------------------------------------------- routes: stationary segments
ROUTE = '[[segment]]\nroad_class = "C"\nspeed_m_s = 20\nlength_m = 1000\n'
ROUTE_CASES = [
    ("route vehicle undamped", ["--set", "c_e_f=0", "--set", "c_e_r=0"], 2, "undamped"),
    ("route quarter undamped", ["-p", "li2019_car", "--set", "c_e=0"], 2, "body mode"),
    ("route quarter c_e=1", ["-p", "li2019_car", "--set", "c_e=1"], 0, 192000.0),
    ("route quarter c_e=1500", ["-p", "li2019_car"], 0, 192000.0),
]


@pytest.mark.parametrize("name, extra, code, expect", ROUTE_CASES, ids=[c[0] for c in ROUTE_CASES])
def test_route_cli(tmp_path, name, extra, code, expect):
    f = tmp_path / "r.toml"
    f.write_text(ROUTE, encoding="utf-8")
    res = _run(["route", f, *extra, *(["--json"] if code == 0 else [])])
    assert res.exit_code == code, (res.stdout, res.stderr)
    assert "Traceback" not in res.output
    if code == 0:
        d = json.loads(res.stdout)
        # the segment's energy over its 50 s is the injected power (R_load = 0: all of P_motor), tolerance 0.3 %
        # as _power_qc's (the ISO band's cut-offs)
        assert d["energy_wh"] * 3600 / d["duration_s"] == pytest.approx(injected_power("C", 20.0, expect), rel=3e-3)
    else:
        lines = [ln for ln in res.stderr.strip().splitlines() if ln]
        assert len(lines) == 1 and expect in lines[0], res.stderr
