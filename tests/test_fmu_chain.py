"""The chain FMU (the quarter car with its averaged harvesting chain, theory §11) against regensus's averaged model.

Oracles: :func:`regensus.harvesting.chain.simulate_harvester` at averaged fidelity (its record's states at each
row's start and its energy ledger), the averaged kernel itself stepped once per communication step
(:func:`regensus.harvesting.averaged.run_averaged`, with its rate function ``_avg_rates`` for the instantaneous
outputs), the energy ledger's own closure, and fmpy's validator. The FMU steps as the kernel does (explicit midpoint
steps of ``h``), so with the communication step ``h`` and the road's slope over each step as ``v_g`` both runs
compute the same sums: they agree to rounding (measured ≤ 1.4e-14 of the peak on a chirp and an ISO road; the
issue's bound is 1e-4 of the peak, asserted here at 1e-9: the two compilers may order the sums differently, numba's
``fastmath`` against gcc -O2, and the DCM/CCM and clamp branches could flip at a rounding but give continuous
results).
"""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

import regensus as rs
from regensus.harvesting import averaged as av
from regensus.harvesting.chain import param_vector, simulate_harvester
from regensus.harvesting.drives import road_samples
from regensus.harvesting.guards import AVERAGED_LEDGER_BOUND
from regensus.harvesting.layout import N_AV_CTRL, N_AV_STATE, N_LEDGER, N_POWER, N_REC, AvState, Ledger, Power
from regensus.harvesting.references import ConstantDamping
from regensus.parameters.presets import electrical_parameters
from regensus.roads.parse import parse_road

fmpy = pytest.importorskip("fmpy", reason="needs fmpy: pip install 'regensus[fmu]'")
from fmpy.validation import validate_fmu  # noqa: E402

from regensus.fmu import export_fmu  # noqa: E402

CC = shutil.which("cc")
needs_cc = pytest.mark.skipif(CC is None, reason="needs cc: apt-get install gcc")
HERE = Path(__file__).parent / "fmu_c"
#: the chain's agreement with regensus, relative to the signal's peak (measured ≤ 1.4e-14; the issue's bound 1e-4)
RTOL_PEAK = 1e-9
#: the FMU's ledger against regensus's, relative to the road's work (measured ≤ 1.4e-14)
RTOL_ENERGY = 1e-9
#: the C importer with substeps against the kernel fed samples of the same linear road: the kernel recomputes each
#: midpoint step's slope from the samples (relative rounding ~1e-13), which the bridge's conduction onsets amplify
#: (measured ≤ 4.6e-10 of the peak, generator current; the issue's bound 1e-4)
RTOL_SUBSTEPS = 1e-7
C_REF = 1000.0
STATES = ("x_s", "v_s", "x_u", "v_u", "v_dc", "i_L", "v_out", "q_store")

#: chain variants: (quarter-car overrides, electrical overrides); every limit, the friction, both stores, the OCV table
VARIANTS = {
    "rig": ({}, {}),
    "limits-supercap-friction": (
        {"F_c": 5.0, "c_fric": 40.0},
        {"store": "supercap", "C_sc": 2.0, "T_max": 0.3, "I_max": 6.0, "V_dc_max": 30.0, "I_charge_max": 3.0},
    ),
    "ocv-table-soc-max": (
        {"c_s": 200.0, "c_t": 50.0},
        {"ocv_soc": (0.0, 0.5, 1.0), "ocv_v": (11.0, 12.0, 13.0), "Q_bat": 0.01, "soc_max": 0.505, "duty_min": 0.02},
    ),
}


def _system(key):
    mech, elec = VARIANTS[key]
    return rs.QuarterCar.from_preset("li2019_rig", **mech), electrical_parameters("li2019_rig", elec)


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    d = tmp_path_factory.mktemp("chain_fmus")
    out = {}
    for key in VARIANTS:
        qc, el = _system(key)
        out[key] = (qc, el, export_fmu(qc, d / f"{key}.fmu", electrical=el, compiler="auto" if CC else None))
    return out


ROADS = {
    "chirp": lambda: parse_road("chirp:0.008:0.5:8:1"),
    "iso": lambda: rs.roads.ISO8608Road("C", 20.0, seed=3),
}


def _rel_peak(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(np.max(np.abs(b)), 1e-300))


def _road(road, h, n):
    t = np.arange(n + 1) * h
    g = road_samples(road, t)
    s = np.diff(g) / h
    return t, g, np.append(s, s[-1])


def _fmpy(path, t, g, s, outputs, start_values=None):
    sig = np.zeros(len(t), dtype=[("time", float), ("x_g", float), ("v_g", float), ("c_ref", float)])
    sig["time"], sig["x_g"], sig["v_g"], sig["c_ref"] = t, g, s, C_REF
    h = float(t[1] - t[0])
    return fmpy.simulate_fmu(
        str(path),
        stop_time=float(t[-1]),
        step_size=h,
        output_interval=h,
        input=sig,
        output=list(outputs),
        start_values=start_values or {},
    )


# ------------------------------------------------------------------ the package
@pytest.mark.parametrize("key", sorted(VARIANTS))
def test_validate_chain_fmu_finds_no_problems(fmus, key):
    exp = fmus[key][2]
    assert validate_fmu(str(exp.path)) == []
    names = zipfile.ZipFile(exp.path).namelist()
    assert f"sources/{exp.identifier}.c" in names
    if CC:
        assert f"binaries/linux64/{exp.identifier}.so" in names


def test_chain_parameters_are_the_presets_symbols_with_units(fmus):
    qc, el, exp = fmus["rig"]
    md = fmpy.read_model_description(str(exp.path))
    v = {x.name: x for x in md.modelVariables}
    pars = {n for n, x in v.items() if x.causality == "parameter"}
    assert {"m_s", "k_s", "lead", "J_M", "r_s", "L_s", "K_e", "p", "C_in", "L_f", "C_out", "f_pwm", "V_oc"} <= pars
    assert {"K_p", "K_i", "T_max", "I_max", "V_dc_max", "I_charge_max", "soc_max", "step_max", "substeps"} <= pars
    assert "c_e" not in pars and "C_sc" not in pars and "encoder_lines" not in pars  # not read by the chain
    assert all(v[n].variability == "tunable" for n in pars)
    assert v["L_s"].unit == "H" and v["C_in"].unit == "F" and v["K_e"].unit == "V.s/rad" and v["Q_bat"].unit == "A.h"
    assert float(v["K_e"].start) == el.K_e and float(v["T_max"].start) == 0.0  # a limit's 0: off
    # step_max is regensus's averaged step for the preset (33 µs: the circuit's fastest mode)
    assert float(v["step_max"].start) == pytest.approx(3.3e-5, rel=1e-12)
    assert [x.name for x in md.modelVariables if x.causality == "input"] == ["x_g", "v_g", "c_ref"]
    assert float(v["c_ref"].start) == C_REF
    units = {u.name: u for u in md.unitDefinitions}
    assert units["A.h"].baseUnit.factor == 3600.0 and units["A.h"].baseUnit.A == 1
    assert "C_sc" in {p.name for p in fmus["limits-supercap-friction"][2].model.parameters}
    assert "V_oc" not in {p.name for p in fmus["ocv-table-soc-max"][2].model.parameters}  # from the table


# ------------------------------------------------------------------ agreement with simulate_harvester (fmpy)
def _agreement(fmus, key, road_name, duration):
    qc, el, exp = fmus[key]
    h = exp.model.step
    road = ROADS[road_name]()
    r = simulate_harvester(
        qc,
        el,
        road,
        ConstantDamping(C_REF),
        duration,
        fidelity="averaged",
        averaged_options={"step_s": h, "record_every_s": h},
    )
    n = int(round(duration / h))
    t, g, s = _road(road, h, n)
    out = [*STATES, "duty", *(f"energy_{k}" for k in r.ledger if k in {t.name for t in Ledger}), "energy_residual"]
    out = [o for o in out if o != "energy_load_resistor"]
    got = _fmpy(exp.path, t, g, s, out)
    assert len(got) == n + 1
    return r, got, n


@needs_cc
@pytest.mark.parametrize(
    "key,road", [("rig", "chirp"), ("rig", "iso"), ("limits-supercap-friction", "iso"), ("ocv-table-soc-max", "iso")]
)
def test_chain_in_fmpy_agrees_with_simulate_harvester(fmus, key, road):
    """States at every communication point against the record's row starts (one row per step), the duty, and every
    ledger term at the end."""
    r, got, n = _agreement(fmus, key, road, 1.0 if key == "rig" else 0.6)
    sig = r.signals
    worst = max(_rel_peak(got[name][:n], sig[name][:n]) for name in STATES)
    print(f"chain FMU {key} on {road}: largest state error {worst:.2g} of the peak")
    for name in STATES:
        assert _rel_peak(got[name][:n], sig[name][:n]) < RTOL_PEAK, name
    # the duty the FMU reports after step k is the one the record's row k applied
    assert _rel_peak(got["duty"][1 : n + 1], sig["duty"][:n]) < RTOL_PEAK
    scale = abs(r.ledger["road_work"])
    for term in (t.name for t in Ledger if t is not Ledger.load_resistor):
        assert abs(got[f"energy_{term}"][-1] - r.ledger[term]) <= RTOL_ENERGY * scale, term
    # regensus's stored change takes the road's end height extrapolated from the last two row starts, the FMU
    # the exact one: the residuals differ by ≈ k_t x ∆g (measured 1.5e-5 J of 19 J on ISO C)
    assert abs(got["energy_residual"][-1] - r.ledger["residual"]) <= 1e-5 * scale
    if key == "limits-supercap-friction":  # the limits acted, so the case tests them
        assert r.ledger["friction"] > 0
        for flag in ("torque_limited", "current_limited", "voltage_limited", "charge_limited"):
            assert np.any(sig[flag] > 0), flag
    if key == "ocv-table-soc-max":
        assert np.any(sig["soc_limited"] > 0)  # the battery filled and the converter stopped


@needs_cc
def test_chain_ledger_closes_inside_the_fmu(fmus):
    """road work = stored change + losses + into the store, within the averaged model's ledger bound (midpoint rule,
    AVERAGED_LEDGER_BOUND = 5e-2; measured 2.5e-5 on ISO C), and energy_harvested = store + store_resistance,
    energy_motor = generator, from the FMU's outputs alone."""
    qc, el, exp = fmus["rig"]
    h = exp.model.step
    n = int(round(1.0 / h))
    t, g, s = _road(ROADS["iso"](), h, n)
    terms = [f"energy_{t.name}" for t in Ledger if t is not Ledger.load_resistor]
    got = _fmpy(
        exp.path, t, g, s, [*terms, "energy_stored_change", "energy_residual", "energy_motor", "energy_harvested"]
    )
    e = {k: got[k][-1] for k in got.dtype.names}
    losses = sum(
        e[f"energy_{k}"] for k in ("screw_loss", "damper_cs", "tire_ct", "copper", "rectifier_diodes", "switch")
    )
    losses += sum(e[f"energy_{k}"] for k in ("inductor", "freewheel_diode", "store_resistance", "friction"))
    residual = e["energy_road_work"] - e["energy_stored_change"] - losses - e["energy_store"]
    assert e["energy_residual"] == pytest.approx(residual, rel=1e-12, abs=1e-12 * e["energy_road_work"])
    scale = max(abs(e["energy_road_work"]), losses + abs(e["energy_store"]))
    assert abs(e["energy_residual"]) / scale < AVERAGED_LEDGER_BOUND
    assert abs(e["energy_residual"]) / scale < 1e-3  # tighter: the measured 2.5e-5 with a margin
    assert e["energy_harvested"] == pytest.approx(e["energy_store"] + e["energy_store_resistance"], rel=1e-12)
    assert e["energy_motor"] == e["energy_generator"]
    assert e["energy_harvested"] > 0.5 * e["energy_motor"] > 0  # the chain harvests (η_DC/DC ≈ 0.8)


# ------------------------------------------------------------------ substeps: the kernel stepped per comm. step
def _kernel_oracle(qc, el, H, n_sub, t, g, s):
    """The averaged kernel run as the FMU runs it: ``n_sub`` midpoint steps of ``H/n_sub`` per communication step,
    the road linear inside it; the instantaneous outputs at each communication point from the kernel's own rate
    function at its state (the road extrapolated to the point, the rate of the step just taken). The duty and the
    converter's mode do not enter these outputs."""
    h = H / n_sub
    P = param_vector(qc, el, qc.params.lead, None, ConstantDamping(C_REF), 2, None)
    y = np.zeros(N_AV_STATE)
    y[AvState.x_s] = y[AvState.x_u] = g[0]
    y[AvState.v_out] = el.V_oc
    ctrl, E = np.zeros(N_AV_CTRL), np.zeros(N_LEDGER)
    rec, lrec = np.zeros((1, N_REC)), np.zeros((1, 5))
    names = ("body_acceleration", "power_motor", "generator_current", "store_current", "tire_load", "energy_store")
    out = {k: [] for k in names}
    dy, pw = np.zeros(N_AV_STATE), np.zeros(N_POWER)
    for k in range(len(t)):
        vg = s[k - 1] if k > 0 else s[0]
        av._avg_rates(P, y, 0.0, g[k], vg, 0.0, 0.0, dy, pw, True)
        out["body_acceleration"].append(pw[Power.a_s])
        out["power_motor"].append(pw[Power.generator])
        out["generator_current"].append(y[AvState.I_dc])
        out["store_current"].append((y[AvState.v_out] - el.V_oc) / el.R_bat)
        out["tire_load"].append(qc.params.k_t * (g[k] - y[AvState.x_u]) + float(qc.params.c_t) * (vg - y[AvState.v_u]))
        out["energy_store"].append(E[Ledger.store])
        if k < len(t) - 1:
            gk = g[k] + s[k] * h * np.arange(n_sub + 1)
            av.run_averaged(P, y, ctrl, 0.0, n_sub, gk, np.full(n_sub, C_REF), E, rec, lrec, h, n_sub, None)
    return {k: np.array(v) for k, v in out.items()}


@needs_cc
@pytest.mark.parametrize("substeps", [1, 40])
def test_c_importer_without_python_runs_the_chain_with_substeps(fmus, tmp_path, substeps):
    """A 1 ms communication step: the FMU splits it into ceil(1 ms / step_max) = 31 midpoint steps (substeps 1), or
    into 40 (substeps 40, more than step_max asks); the outputs match the kernel stepped the same way."""
    qc, el, exp = fmus["rig"]
    H = 1e-3
    n = 1000
    t, g, s = _road(ROADS["iso"](), H, n)
    u = np.column_stack([g, s, np.full(n + 1, C_REF)])
    got, us = _run_importer(tmp_path, exp, u, H, substeps)
    n_sub = max(substeps, int(np.ceil(H / exp.model.step * (1 - 1e-12))))
    assert n_sub == (31 if substeps == 1 else 40)
    want = _kernel_oracle(qc, el, H, n_sub, t, g, s)
    print(f"importer, {n_sub} midpoint steps:", {k: f"{_rel_peak(got[k], w):.2g}" for k, w in want.items()})
    for name, w in want.items():
        assert _rel_peak(got[name], w) < RTOL_SUBSTEPS, name
    assert 0 < us < 1e4  # µs per communication step (measured ≈ 8 µs for 31 midpoint steps): a broken timer or a hang
    print(f"chain FMU in the C importer: {us:.3g} µs per 1 ms step ({n_sub} midpoint steps)")


def _run_importer(tmp_path, exp, u, H, substeps, args=()):
    src = tmp_path / "sources"
    with zipfile.ZipFile(exp.path) as z:
        for n in z.namelist():
            if n.startswith(("sources/", "binaries/")):
                z.extract(n, tmp_path)
    exe = tmp_path / "importer"
    subprocess.run(
        [CC, "-O2", "-std=gnu99", "-I", str(src), "-o", str(exe), str(HERE / "importer.c"), "-ldl"],
        check=True,
        capture_output=True,
        timeout=60,
    )
    ny = len(exp.model.outputs)
    inp = tmp_path / "inputs.txt"
    with open(inp, "w") as f:
        f.write(f"{u.shape[1]} {ny} {len(u)}\n")
        np.savetxt(f, u, fmt="%.17g")
    lib = tmp_path / "binaries" / "linux64" / f"{exp.identifier}.so"
    res = subprocess.run(
        [str(exe), str(lib), exp.guid, str(inp), repr(H), str(substeps), *args],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert res.returncode == 0, res.stderr
    y = np.loadtxt(res.stdout.splitlines()).reshape(len(u), ny)
    us = float(res.stderr.split("us_per_step")[1].split()[0])
    return {v.name: y[:, i] for i, v in enumerate(exp.model.outputs)}, us


@needs_cc
@pytest.mark.skipif(shutil.which("nm") is None, reason="needs nm (binutils)")
def test_the_chain_binary_needs_only_libc_and_libm(fmus, tmp_path):
    exp = fmus["limits-supercap-friction"][2]
    with zipfile.ZipFile(exp.path) as z:
        z.extract(f"binaries/linux64/{exp.identifier}.so", tmp_path)
    lib = tmp_path / "binaries" / "linux64" / f"{exp.identifier}.so"
    out = subprocess.run(["nm", "-D", "--undefined-only", str(lib)], capture_output=True, text=True, check=True)
    undefined = {ln.split()[-1].split("@")[0] for ln in out.stdout.splitlines() if ln.split()[0] == "U"}
    assert undefined and not any(u.startswith(("Py", "_Py")) for u in undefined)
    libc_m = {"calloc", "free", "snprintf", "vsnprintf", "strcmp", "memset", "memcpy", "exp", "sqrt", "tanh", "ceil"}
    libc_m |= {"floor", "fabs", "pow", "__stack_chk_fail", "__memcpy_chk", "__vsnprintf_chk", "__snprintf_chk"}
    assert undefined <= libc_m, undefined


@needs_cc
def test_start_values_change_the_chain_as_regensus_predicts(fmus):
    """Start values of the car's and the chain's symbols (b derived from J_M, ω_v from L_s and C_in, the K_i the rule
    would not give, a limit switched on): the FMU against regensus's run of the changed chain."""
    qc, el, exp = fmus["rig"]
    mech = {"k_s": 6000.0, "J_M": 6e-5}
    elec = {"K_e": 0.35, "L_s": 4e-3, "C_in": 3e-5, "K_i": 150.0, "T_max": 0.4, "R_bat": 0.08, "Q_bat": 5.0}
    qc2 = qc.with_overrides(**mech)
    el2 = electrical_parameters("li2019_rig", elec)
    h, duration = exp.model.step, 0.6
    road = ROADS["iso"]()
    r = simulate_harvester(
        qc2,
        el2,
        road,
        ConstantDamping(C_REF),
        duration,
        fidelity="averaged",
        averaged_options={"step_s": h, "record_every_s": h},
    )
    n = int(round(duration / h))
    t, g, s = _road(road, h, n)
    got = _fmpy(exp.path, t, g, s, [*STATES, "state_of_charge"], {**mech, **elec})
    base = _fmpy(exp.path, t, g, s, ["v_dc"])
    assert _rel_peak(base["v_dc"][:n], r.signals["v_dc"][:n]) > 1e-2  # the change matters
    for name in STATES:
        assert _rel_peak(got[name][:n], r.signals[name][:n]) < RTOL_PEAK, name
    soc = el2.SOC_0 + r.signals["q_store"][:n] / (3600.0 * el2.Q_bat)
    assert _rel_peak(got["state_of_charge"][:n] - el2.SOC_0, soc - el2.SOC_0) < RTOL_PEAK


def test_every_c_template_is_package_data():
    """Oracle: pyproject's package-data patterns, matched as setuptools does (glob relative to the package). A C
    file the export reads but a wheel leaves out would break `fmu export` for a pip-installed user (template_chain.c
    was missing from the list until issue 24's merge)."""
    import fnmatch
    import tomllib
    from pathlib import Path

    import regensus.fmu

    root = Path(__file__).resolve().parents[1]
    patterns = tomllib.loads((root / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["setuptools"][
        "package-data"
    ]["regensus"]
    fmu_dir = Path(regensus.fmu.__file__).parent
    sources = sorted(p.name for p in fmu_dir.glob("*.c"))
    assert {"template.c", "template_chain.c", "fmi2_stubs.c"} <= set(sources)
    for name in sources:
        assert any(fnmatch.fnmatch(f"fmu/{name}", pat) for pat in patterns), name


@pytest.mark.parametrize("preset", ["li2019_rig", "li2019_car"])
def test_generated_source_has_no_placeholder_left(preset):
    """Oracle: the template's placeholders are all substituted (``@@NAME@@`` left in the C would be a wrong
    default instance name at best); the shared FMI calls are pasted before the substitutions."""
    from regensus.fmu.chain import chain_model
    from regensus.fmu.export import c_source
    from regensus.fmu.model import fmu_model
    from regensus.mechanics.quarter_car import QuarterCar
    from regensus.parameters.presets import electrical_parameters

    car = QuarterCar.from_preset(preset)
    model = chain_model(car, electrical_parameters(preset), "x") if preset == "li2019_rig" else fmu_model(car, "x")
    src = c_source(model, "{guid}", 1)
    assert "@@" not in src and "fmi2Instantiate" in src and src.count("fmi2Component fmi2Instantiate(") == 1
