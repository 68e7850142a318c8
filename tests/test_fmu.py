"""The FMI 2.0 co-simulation FMU (regensus.fmu, `regensus fmu export`, theory §11) checked against regensus itself.

Oracles: regensus's own exact time stepping (:func:`regensus.simulate` for the quarter car,
:func:`~regensus.mechanics.vehicle_time.simulate_vehicle` for the half and full car) and its energy ledger,
``scipy.linalg.expm`` (Van Loan's block exponential for the energy Gramian), and fmpy's validator. Both sides
take the road as first-order hold between its samples. The FMU runs in fmpy and in a C importer without Python
(tests/fmu_c/importer.c: dlopen, fmi2Instantiate … fmi2DoStep, fmi2GetReal).

Timing: fmpy reports its output at ``t_{k+1}`` right after ``fmi2DoStep``, before it sets the inputs of
``t_{k+1}``; the FMU then holds the road height extrapolated to ``t_{k+1}`` (exactly ``x_g,k+1`` of a sampled
road) and the rate of the step just taken, so the oracle's outputs are ``C x_{k+1} + D [x_g,k+1, s_k]`` (with
``s_k`` the slope of the interval ``k``; regensus's own outputs use ``s_{k+1}``, which differs only through
``c_t``).
"""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

import regensus as rs
from regensus.mechanics.vehicle import Vehicle
from regensus.mechanics.vehicle_time import simulate_vehicle, simulate_vehicle_samples
from regensus.roads.parse import parse_road
from regensus.roads.two_track import TwoTrackISORoad

fmpy = pytest.importorskip("fmpy", reason="needs fmpy: pip install 'regensus[fmu]'")
from fmpy.validation import validate_fmu  # noqa: E402

from regensus.fmu import export_fmu  # noqa: E402

CC = shutil.which("cc")
needs_cc = pytest.mark.skipif(CC is None, reason="needs cc: apt-get install gcc")
HERE = Path(__file__).parent / "fmu_c"
#: agreement with regensus, relative to the signal's peak (the brief's bound; measured 2e-14 … 3e-12)
RTOL_PEAK = 1e-9
FS = 1000.0


def _slopes(t, g):
    """The slope of the interval starting at each sample (the last repeats), per column."""
    g2 = g.reshape(len(t), -1)
    s = np.empty_like(g2)
    s[:-1] = np.diff(g2, axis=0) / np.diff(t)[:, None]
    s[-1] = s[-2]
    return s


def _left_rates(s):
    """The road rate the FMU holds at each communication point: s_0 at t_0, then the step just taken's."""
    out = s.copy()
    out[1:] = s[:-1]
    return out


def _run_fmpy(path, names_in, t, g, outputs, start_values=None):
    g2 = g.reshape(len(t), -1)
    s = _slopes(t, g2)
    nc = g2.shape[1]
    sig = np.zeros(len(t), dtype=[("time", float)] + [(n, float) for n in names_in])
    sig["time"] = t
    for i in range(nc):
        sig[names_in[i]] = g2[:, i]
        sig[names_in[nc + i]] = s[:, i]
    h = float(t[1] - t[0])
    return fmpy.simulate_fmu(
        str(path),
        stop_time=float(t[-1]),
        step_size=h,
        output_interval=h,
        input=sig,
        output=outputs,
        start_values=start_values or {},
    )


def _rel_peak(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(np.max(np.abs(b)), 1e-300))


def _quarter_oracle(qc, res, tdf=None):
    """{output name: expected} of the FMU from regensus's states (module docstring's timing)."""
    A, B, C, D = qc.state_space(tdf)
    s = _left_rates(_slopes(res.time_s, res.road_m))[:, 0]
    u = np.column_stack([res.road_m, s])
    Y = res.states @ C.T + u @ D.T
    names = list(rs.mechanics.quarter_car.OUTPUTS)
    vrel = res.states[:, 3] - res.states[:, 1]
    return {
        "body_acceleration": Y[:, names.index("body_acceleration")],
        "suspension_stroke": Y[:, names.index("suspension_stroke")],
        "tire_load": Y[:, names.index("tire_load")],
        "power_motor": qc.params.em_damping * vrel**2,
    }


def _vehicle_oracle(v, res):
    A, B, C, D = v.state_space()
    g = res.road_m
    s = _left_rates(_slopes(res.time_s, g))
    Y = res.states @ C.T + np.hstack([g, s]) @ D.T
    names = list(v.outputs)
    out = {n: Y[:, names.index(n)] for n in v.body_outputs}
    ce = v.corner_rates()["c_e"]
    for i, c in enumerate(v.corners):
        out[f"suspension_stroke_{c}"] = Y[:, names.index(f"suspension_stroke_{c}")]
        out[f"tire_load_{c}"] = Y[:, names.index(f"tire_load_{c}")]
        out[f"power_motor_{c}"] = ce[i] * Y[:, names.index(f"stroke_velocity_{c}")] ** 2
    return out


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    d = tmp_path_factory.mktemp("fmus")
    systems = {
        "li2019_car": rs.QuarterCar.from_preset("li2019_car"),
        # R_load > 0 so that the harvested share R_load/(R_int + R_load) is not 0 (the preset's is)
        "wang_hybrid": rs.QuarterCar.from_preset("wang_hybrid", R_load=5.0),
        "full": Vehicle.from_preset("generic_sedan_emd", "full"),
        "half": Vehicle.from_preset("generic_sedan_emd", "half"),
    }
    out = {}
    for key, system in systems.items():
        out[key] = (system, export_fmu(system, d / f"{key}.fmu", compiler="auto" if CC else None))
    return out


ROADS = {
    "chirp": lambda: parse_road("chirp:0.004:0.5:20:3"),
    "iso": lambda: rs.roads.ISO8608Road("C", 20.0, seed=3),
}


# ------------------------------------------------------------------ the package
@pytest.mark.parametrize("key", ["li2019_car", "wang_hybrid", "full", "half"])
def test_validate_fmu_finds_no_problems(fmus, key):
    path = fmus[key][1].path
    assert validate_fmu(str(path)) == []
    names = zipfile.ZipFile(path).namelist()
    ident = fmus[key][1].identifier
    for member in ("modelDescription.xml", f"sources/{ident}.c", "sources/fmi2Functions.h"):
        assert member in names
    if CC:
        assert f"binaries/linux64/{ident}.so" in names


def test_parameters_are_the_presets_tunable_symbols(fmus):
    md = fmpy.read_model_description(str(fmus["li2019_car"][1].path))
    pars = {v.name: v for v in md.modelVariables if v.causality == "parameter"}
    # li2019_car gives c_e directly and b through the ball screw: lead, J_M, J_S are the parameters, not b
    assert {"m_s", "m_u", "k_s", "k_t", "c_s", "c_e", "c_t", "lead", "J_M", "J_S", "substeps"} == set(pars)
    assert all(v.variability == "tunable" for v in pars.values())
    assert pars["k_s"].unit == "N/m" and float(pars["k_s"].start) == 22000.0
    md = fmpy.read_model_description(str(fmus["wang_hybrid"][1].path))
    names = {v.name for v in md.modelVariables if v.causality == "parameter"}
    assert {"k_e", "k_f", "R_int", "R_load", "b"} <= names and "c_e" not in names  # c_e derived in the C code


@pytest.mark.parametrize("key", ["li2019_car", "wang_hybrid", "full", "half"])
def test_every_parameter_has_the_range_regensus_accepts(fmus, key):
    """min/max of each parameter are its regensus bounds (the C code refuses a value outside them)."""
    from regensus.parameters.suspension import SuspensionParameters
    from regensus.parameters.vehicle import VehicleParameters

    md = fmpy.read_model_description(str(fmus[key][1].path))
    cls = SuspensionParameters if key in ("li2019_car", "wang_hybrid") else VehicleParameters
    for v in md.modelVariables:
        if v.causality != "parameter" or v.name == "substeps":
            continue
        assert v.min is not None and v.max is not None, v.name
        lo, hi = float(v.min), float(v.max)
        assert lo <= float(v.start) <= hi, v.name
        with pytest.raises(rs.errors.ParameterError):  # just outside the range: regensus refuses it too
            cls(**{**_set_values(fmus[key][0]), v.name: hi * 1.5 + 1.0})


def _set_values(system):
    p = system.params
    return {k: val for k, val in p.model_dump().items() if val is not None}


# ------------------------------------------------------------------ agreement with regensus (fmpy)
@needs_cc
@pytest.mark.parametrize("road", sorted(ROADS))
@pytest.mark.parametrize("key", ["li2019_car", "wang_hybrid"])
def test_quarter_car_in_fmpy_agrees_with_simulate(fmus, key, road):
    qc, exp = fmus[key]
    res = rs.simulate(qc, ROADS[road](), 3.0, FS)
    tdf = exp.model.fixed.get("tire_damping_frequency")
    want = _quarter_oracle(qc, res, tdf)
    got = _run_fmpy(exp.path, ["x_g", "v_g"], res.time_s, res.road_m, [*want, "energy_motor", "energy_harvested"])
    assert len(got) == len(res.time_s)
    for name, w in want.items():
        assert _rel_peak(got[name], w) < RTOL_PEAK, name
    # energies: the exact ledger's ∫ c_e ṡ² dt (1e-9 relative; measured 4e-15), and its R_load share
    e = res.energy.dissipated_motor_j
    assert got["energy_motor"][-1] == pytest.approx(e, rel=1e-9)
    assert got["energy_harvested"][-1] == pytest.approx(e * qc.params.load_fraction, rel=1e-9)


@needs_cc
@pytest.mark.parametrize("road", sorted(ROADS))
@pytest.mark.parametrize("key", ["full", "half"])
def test_vehicle_in_fmpy_agrees_with_simulate_vehicle(fmus, key, road):
    v, exp = fmus[key]
    r = TwoTrackISORoad("C", 20.0, seed=3) if road == "iso" else ROADS[road]()
    res = simulate_vehicle(v, r, 3.0, FS)
    want = _vehicle_oracle(v, res)
    got = _run_fmpy(exp.path, [x.name for x in exp.model.inputs], res.time_s, res.road_m, [*want, "energy_motor"])
    for name, w in want.items():
        if np.max(np.abs(w)) < 1e-12:  # a chirp drives every corner in phase: no roll, no relative error
            assert np.max(np.abs(got[name])) < 1e-9
            continue
        assert _rel_peak(got[name], w) < RTOL_PEAK, name
    assert got["energy_motor"][-1] == pytest.approx(res.ledger.dissipated_motor_j.sum(), rel=1e-9)


@needs_cc
@pytest.mark.parametrize("model", ["full", "half"])
def test_vehicle_motors_motion_ratio_and_harvested_share(tmp_path, model):
    """A linear motor at the front (c_e_f derived from k_e_f, k_f_f, R_int_f, R_load_f, through a motion ratio 0.8)
    and c_e_r given with R_int_r, R_load_r at the rear: strokes and the energies as regensus's run and ledger
    (harvested = Σ_corners R_load/(R_int + R_load) ∫ c_e ṡ² dt)."""
    v = Vehicle.from_preset(
        "generic_sedan",
        model,
        motion_ratio_f=0.8,
        c_s_f=300.0,
        k_e_f=40.0,
        k_f_f=40.0,
        R_int_f=0.5,
        R_load_f=1.5,
        c_e_r=1200.0,
        R_int_r=1.0,
        R_load_r=1.0,
    )
    exp = export_fmu(v, tmp_path / "m.fmu")
    names = {p.name for p in exp.model.parameters}
    assert {"k_e_f", "k_f_f", "R_int_f", "R_load_f", "c_e_r", "R_int_r", "R_load_r"} <= names
    assert "c_e_f" not in names and "k_e_r" not in names
    res = simulate_vehicle(v, TwoTrackISORoad("C", 20.0, seed=11), 2.0, FS)
    want = _vehicle_oracle(v, res)
    got = _run_fmpy(exp.path, [x.name for x in exp.model.inputs], res.time_s, res.road_m, [*want, "energy_harvested"])
    for name, w in want.items():
        assert _rel_peak(got[name], w) < RTOL_PEAK, name
    share = np.array([0.75 if c.startswith("f") else 0.5 for c in v.corners])  # 1.5/2 front, 1/2 rear
    assert got["energy_harvested"][-1] == pytest.approx(float(share @ res.ledger.dissipated_motor_j), rel=1e-9)


STIFF = {
    "light-wheel-stiff-tire": {"m_u": 1.0, "k_t": 1e8},
    "heavy-damping": {"m_u": 0.01, "k_t": 1e9, "c_e": 1e6},
    "at-the-bounds": {"m_u": 1e-3, "k_t": 1e10},
    "stiff-spring": {"k_s": 1e8, "c_e": 1e7},
}


@needs_cc
@pytest.mark.parametrize("overrides", list(STIFF.values()), ids=list(STIFF))
def test_stiff_designs_agree_with_simulate(tmp_path, overrides):
    """Designs up to the parameters' bounds (‖Ā‖h up to ~3e3 at 1 kHz, ~13 doublings): still within 1e-9 of the
    peak and of the ledger's energy (measured: ≤ 1.5e-10 of the peak, ≤ 4.6e-10 of the energy at m_u = 1 g,
    k_t = 1e10 N/m; the C code does not balance Ā, regensus does, theory §11)."""
    qc = rs.QuarterCar.from_preset("li2019_car", **overrides)
    exp = export_fmu(qc, tmp_path / "stiff.fmu")
    res = rs.simulate(qc, ROADS["iso"](), 2.0, FS)
    want = _quarter_oracle(qc, res)
    got = _run_fmpy(exp.path, ["x_g", "v_g"], res.time_s, res.road_m, [*want, "energy_motor"])
    for name, w in want.items():
        assert _rel_peak(got[name], w) < RTOL_PEAK, name
    assert got["energy_motor"][-1] == pytest.approx(res.energy.dissipated_motor_j, rel=1e-9)


@needs_cc
def test_substeps_change_nothing_at_the_communication_points(fmus):
    """The stepping is exact at any step: 7 substeps give the same outputs as 1 (to rounding, 1e-11)."""
    qc, exp = fmus["li2019_car"]
    res = rs.simulate(qc, ROADS["iso"](), 1.0, 200.0)
    out = ["body_acceleration", "suspension_stroke", "energy_motor"]
    one = _run_fmpy(exp.path, ["x_g", "v_g"], res.time_s, res.road_m, out)
    seven = _run_fmpy(exp.path, ["x_g", "v_g"], res.time_s, res.road_m, out, {"substeps": 7})
    for name in out:
        assert _rel_peak(seven[name], one[name]) < 1e-11, name


@needs_cc
def test_a_start_value_changes_the_result_as_regensus_predicts(fmus):
    qc, exp = fmus["li2019_car"]
    stiff = qc.with_overrides(k_s=30000.0, c_e=2500.0, lead=0.02)
    res = rs.simulate(stiff, ROADS["chirp"](), 2.0, FS)
    want = _quarter_oracle(stiff, res)
    got = _run_fmpy(
        exp.path, ["x_g", "v_g"], res.time_s, res.road_m, list(want), {"k_s": 30000.0, "c_e": 2500.0, "lead": 0.02}
    )
    base = _quarter_oracle(qc, rs.simulate(qc, ROADS["chirp"](), 2.0, FS))
    assert _rel_peak(base["body_acceleration"], want["body_acceleration"]) > 1e-2  # the change matters
    for name, w in want.items():
        assert _rel_peak(got[name], w) < RTOL_PEAK, name


# ------------------------------------------------------------------ without Python: a C importer
def _extract_sources(exp, d: Path) -> Path:
    src = d / "sources"
    with zipfile.ZipFile(exp.path) as z:
        for n in z.namelist():
            if n.startswith("sources/"):
                z.extract(n, d)
            if n.startswith("binaries/"):
                z.extract(n, d)
    return src


def _build(tmp_path, exp, program: str, extra: list[str]):
    src = _extract_sources(exp, tmp_path)
    out = tmp_path / program
    subprocess.run(
        [CC, "-O2", "-std=gnu99", "-I", str(src), "-o", str(out), str(HERE / f"{program}.c"), *extra],
        check=True,
        capture_output=True,
        timeout=60,
    )
    return out, src


def _run_importer(tmp_path, exp, t, g, args=()):
    exe, _ = _build(tmp_path, exp, "importer", ["-ldl"])
    g2 = g.reshape(len(t), -1)
    u = np.hstack([g2, _slopes(t, g2)])
    ny = len(exp.model.outputs)
    inp = tmp_path / "inputs.txt"
    with open(inp, "w") as f:
        f.write(f"{u.shape[1]} {ny} {len(t)}\n")
        np.savetxt(f, u, fmt="%.17g")
    lib = tmp_path / "binaries" / "linux64" / f"{exp.identifier}.so"
    h = float(t[1] - t[0])
    res = subprocess.run(
        [str(exe), str(lib), exp.guid, str(inp), repr(h), "1", *args], capture_output=True, text=True, timeout=60
    )
    assert res.returncode == 0, res.stderr
    y = np.loadtxt(res.stdout.splitlines()).reshape(len(t), ny)
    us = float(res.stderr.split("us_per_step")[1].split()[0])
    return {v.name: y[:, i] for i, v in enumerate(exp.model.outputs)}, us


@needs_cc
def test_c_importer_without_python_agrees_with_simulate(fmus, tmp_path):
    qc, exp = fmus["li2019_car"]
    res = rs.simulate(qc, ROADS["iso"](), 3.0, FS)
    want = _quarter_oracle(qc, res)
    got, us = _run_importer(tmp_path, exp, res.time_s, res.road_m)
    for name, w in want.items():
        assert _rel_peak(got[name], w) < RTOL_PEAK, name
    assert got["energy_motor"][-1] == pytest.approx(res.energy.dissipated_motor_j, rel=1e-9)
    assert 0 < us < 1e3  # µs per step (measured ~0.2 µs); a bound that only catches a broken timer or a hang


@needs_cc
@pytest.mark.skipif(shutil.which("nm") is None, reason="needs nm (binutils)")
def test_the_binary_needs_only_libc_and_libm(fmus, tmp_path):
    """The issue's pythonfmu FMU failed in a C importer on `undefined symbol: _Py_NoneStruct`: this one's
    undefined symbols are a few of libc's and libm's, none of Python's."""
    exp = fmus["full"][1]
    _extract_sources(exp, tmp_path)
    lib = tmp_path / "binaries" / "linux64" / f"{exp.identifier}.so"
    out = subprocess.run(["nm", "-D", "--undefined-only", str(lib)], capture_output=True, text=True, check=True)
    undefined = {ln.split()[-1].split("@")[0] for ln in out.stdout.splitlines() if ln.split()[0] == "U"}
    assert undefined and not any(u.startswith(("Py", "_Py")) for u in undefined)
    assert undefined <= {
        "calloc",
        "free",
        "ldexp",
        "log2",
        "snprintf",
        "vsnprintf",
        "strcmp",
        "memset",
        "memcpy",
        "ceil",
        "fabs",
        "pow",
        "__stack_chk_fail",
        "__memcpy_chk",
        "__vsnprintf_chk",
        "__snprintf_chk",
        "isfinite",
    }, undefined


@needs_cc
def test_c_importer_full_car(fmus, tmp_path):
    v, exp = fmus["full"]
    res = simulate_vehicle(v, TwoTrackISORoad("C", 20.0, seed=5), 2.0, FS)
    want = _vehicle_oracle(v, res)
    got, _ = _run_importer(tmp_path, exp, res.time_s, res.road_m)
    for name, w in want.items():
        assert _rel_peak(got[name], w) < RTOL_PEAK, name


@needs_cc
def test_a_parameter_changed_at_runtime_re_forms_the_model(fmus, tmp_path):
    """c_e set from 1800 to 4000 N·s/m at the front corners of the full car half way through the run: the second
    half matches regensus's run with c_e_f = 4000 from the first half's final state."""
    v, exp = fmus["full"]
    n_half = 1000
    road = TwoTrackISORoad("C", 20.0, seed=7)
    res = simulate_vehicle(v, road, 2.0, FS)
    t, g = res.time_s, res.road_m
    v2 = v.with_overrides(c_e_f=4000.0)
    first = simulate_vehicle_samples(v, t[: n_half + 1], g[: n_half + 1])
    second = simulate_vehicle_samples(v2, t[n_half:], g[n_half:], x0=first.states[-1])
    vr = 2 * len(v.corners) + len(exp.model.outputs) + len(exp.model.states)
    vr += [p.name for p in exp.model.parameters].index("c_e_f")
    got, _ = _run_importer(tmp_path, exp, t, g, [f"{vr}=4000@{n_half}"])
    w2 = _vehicle_oracle(v2, second)
    w1 = _vehicle_oracle(v, first)
    for name in ("heave_acceleration", "suspension_stroke_fl", "power_motor_fl"):
        assert _rel_peak(got[name][: n_half + 1], w1[name]) < RTOL_PEAK, name
        assert _rel_peak(got[name][n_half + 1 :], w2[name][1:]) < RTOL_PEAK, name
    energy = first.ledger.dissipated_motor_j.sum() + second.ledger.dissipated_motor_j.sum()
    assert got["energy_motor"][-1] == pytest.approx(energy, rel=1e-9)
    unchanged = _vehicle_oracle(v, res)["suspension_stroke_fl"][n_half + 1 :]
    assert _rel_peak(got["suspension_stroke_fl"][n_half + 1 :], unchanged) > 1e-3  # the change is seen


# ------------------------------------------------------------------ the matrix exponential in C
def _gramian_quadrature(Abar, Q, h, nodes=10):
    """∫_0^h exp(Āᵀt) Q exp(Āt) dt by composite Gauss–Legendre quadrature of scipy.linalg.expm (an oracle
    independent of any doubling; Van Loan's block exponential loses ~exp(ρh)·eps for a damped Ā at h = 0.5 s)."""
    import scipy.linalg

    x, w = np.polynomial.legendre.leggauss(nodes)
    W = np.zeros_like(Q)
    edges = np.linspace(0.0, h, max(1, int(np.ceil(h / 0.025))) + 1)  # ≲ 4 rad of the fastest mode per piece
    for a, b in zip(edges[:-1], edges[1:]):
        for xi, wi in zip(x, w):
            E = scipy.linalg.expm(Abar * (0.5 * (b - a) * xi + 0.5 * (a + b)))
            W += 0.5 * (b - a) * wi * (E.T @ Q @ E)
    return W


@pytest.fixture(scope="module")
def discretise_exe(fmus, tmp_path_factory):
    """The FMU's discretisation as a program, one per FMU (built once)."""
    built = {}

    def get(key):
        if key not in built:
            d = tmp_path_factory.mktemp(f"discretise_{key}")
            exp = fmus[key][1]
            src = _extract_sources(exp, d)
            built[key] = _build(d, exp, "discretise", [f'-DFMU_SOURCE="{src / (exp.identifier + ".c")}"', "-lm"])[0]
        return built[key]

    return get


@needs_cc
@pytest.mark.parametrize("h", [1e-3, 0.05, 0.5])
@pytest.mark.parametrize("key", ["wang_hybrid", "full"])
def test_discretisation_matches_scipy_expm(fmus, discretise_exe, key, h):
    import scipy.linalg

    system, exp = fmus[key]
    exe = discretise_exe(key)
    out = subprocess.run([str(exe), repr(h)], capture_output=True, text=True, check=True, timeout=60).stdout.split()
    nx, nz = int(out[0]), int(out[1])
    vals = np.array(out[2:], float)
    Phi, W = vals[: nx * nz].reshape(nx, nz), vals[nx * nz :].reshape(nz, nz)
    # the same model from regensus, in the FMU's state order [q, q̇]
    if key == "full":
        A, B, _, _ = system.state_space()
        ce, G = system.corner_rates()["c_e"], system.stroke_map()
    else:
        A, B, _, _ = system.state_space(exp.model.fixed["tire_damping_frequency"])
        perm = [0, 2, 1, 3]  # [x_s, v_s, x_u, v_u] -> [x_s, x_u, v_s, v_u]
        A, B = A[np.ix_(perm, perm)], B[perm]
        ce, G = np.array([system.params.em_damping]), np.array([[-1.0, 1.0]])
    n, m = A.shape[0], B.shape[1] // 2
    Abar = np.zeros((nz, nz))
    Abar[:n, :n], Abar[:n, n:] = A, B
    Abar[n : n + m, n + m :] = np.eye(m)
    q = n // 2
    Q = np.zeros((nz, nz))
    Q[q : 2 * q, q : 2 * q] = G.T @ np.diag(ce) @ G
    Phi_ref = scipy.linalg.expm(Abar * h)[:n]
    W_ref = _gramian_quadrature(Abar, Q, h)
    # tolerances: 1e-10 of the matrices' size (rounding of ~log2(‖Ā‖h) squarings; measured below 1e-12)
    e_phi = np.max(np.abs(Phi - Phi_ref)) / np.max(np.abs(Phi_ref))
    e_w = np.max(np.abs(W - W_ref)) / np.max(np.abs(W_ref))
    print(f"{key} h={h}: Phi {e_phi:.2e}, W {e_w:.2e}")
    assert e_phi < 1e-10 and e_w < 1e-10


# ------------------------------------------------------------------ sources only
def test_without_a_compiler_the_export_warns_and_writes_sources_only(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))  # no cc on it
    monkeypatch.delenv("CC", raising=False)
    qc = rs.QuarterCar.from_preset("li2019_car")
    with pytest.warns(rs.errors.PlausibilityWarning, match="no C compiler"):
        exp = export_fmu(qc, tmp_path / "q.fmu")
    assert exp.binary is None
    names = zipfile.ZipFile(exp.path).namelist()
    assert not any(n.startswith("binaries/") for n in names) and "sources/li2019_car.c" in names
    assert validate_fmu(str(exp.path)) == []


@needs_cc
def test_a_sources_only_fmu_compiles_with_fmpy(tmp_path):
    """What an importer does with a sources-only FMU: `fmpy compile` (cmake + cc, ~6 s), then a run."""
    import sys

    if not _has_cmake_module() and shutil.which("cmake") is None:
        pytest.skip("fmpy compile needs cmake: pip install cmake")
    qc = rs.QuarterCar.from_preset("li2019_rig")
    exp = export_fmu(qc, tmp_path / "rig.fmu", compiler=None)
    done = subprocess.run(
        [sys.executable, "-m", "fmpy", "compile", str(exp.path)], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert "binaries/linux64/li2019_rig.so" in zipfile.ZipFile(exp.path).namelist()
    res = rs.simulate(qc, ROADS["chirp"](), 1.0, FS)
    want = _quarter_oracle(qc, res)
    got = _run_fmpy(exp.path, ["x_g", "v_g"], res.time_s, res.road_m, list(want))
    for name, w in want.items():
        assert _rel_peak(got[name], w) < RTOL_PEAK, name


def _has_cmake_module() -> bool:
    import importlib.util

    return importlib.util.find_spec("cmake") is not None


# ------------------------------------------------------------------ the command
def test_cli_export_writes_a_valid_fmu(tmp_path):
    from tests.cli_helpers import run_json

    out = tmp_path / "s.fmu"
    data = run_json("fmu", "export", "--preset", "generic_sedan", "--model", "half", "--set", "c_s_f=2100", "-o", out)
    assert data["model"] == "half" and data["parameters"]["c_s_f"] == 2100.0
    assert data["inputs"] == ["x_g_f", "x_g_r", "v_g_f", "v_g_r"]
    assert validate_fmu(str(out)) == []
    md = fmpy.read_model_description(str(out))
    start = {v.name: v.start for v in md.modelVariables}
    assert float(start["c_s_f"]) == 2100.0


def test_the_guid_follows_the_model_description(tmp_path):
    """The same export twice has one GUID (reproducible); any start value changed gives another (an importer
    caching binaries by GUID never mixes two models)."""
    qc = rs.QuarterCar.from_preset("li2019_car")
    guid = [
        export_fmu(qc, tmp_path / "a.fmu", compiler=None).guid,
        export_fmu(qc, tmp_path / "b.fmu", compiler=None).guid,
        export_fmu(qc.with_overrides(k_s=22001.0), tmp_path / "c.fmu", compiler=None).guid,
        export_fmu(qc, tmp_path / "d.fmu", substeps=2, compiler=None).guid,
    ]
    assert guid[0] == guid[1] and len(set(guid)) == 3
