"""Study B's part of the gallery: tire damping, sensitivity, damping optimisation, the segment run, the bench."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from regensus.analysis.harmonic import harmonic_response
from regensus.design.bench_emulation import bench_sweep
from regensus.design.optimize import CASES, evaluate_goal, grid_search, optimize_pso
from regensus.design.sensitivity import (
    DEFAULT_PARAMETERS,
    sensitivity_coefficients,
    sensitivity_curves,
)
from regensus.mechanics.quarter_car import QuarterCar
from regensus.mechanics.time_domain import simulate_samples
from regensus.plotting import new_figure, plot_time_series
from regensus.reporting.gallery.settings import BENCH_SETTINGS, FOUR_SEGMENTS
from regensus.reporting.page import Page, Section
from regensus.roads import SteppedSine

#: the figures each section writes, in order (the gallery's progress bar counts them up front)
SENSITIVITY_FIGURES = ("tire_damping_law", "sensitivity_efficiency")
DESIGN_FIGURES = ("damping_tradeoff", "four_segment_sine", "bench_sweep")
#: bench_emulation's column names → the table rule of regensus.quantities.column_name (N·s/m → ``_ns_m``)
_BENCH_COLUMNS = {"c_s_ns_per_m": "c_s_ns_m", "c_t_ns_per_m": "c_t_ns_m"}


def sensitivity_section(page: Page, S: dict, tick) -> None:
    """Tire damping law and the sensitivity of η to the vehicle parameters (theory §1.2, §5)."""

    tick("study B: tire damping and sensitivity")
    car = QuarterCar.from_preset("wang_hybrid")
    p = car.params
    sec = Section(
        "Study B — hybrid suspension (hydraulic damper + linear PM motor): tire damping, sensitivity",
        "study-b-sensitivity",
    )
    sec.paragraphs.append(
        f"Preset <code>wang_hybrid</code>: c_s = {p.c_s:g} N·s/m, c_e = k_e k_f / R_int = "
        f"{p.em_damping:.1f} N·s/m, c_t(f) = {p.c_t_alpha:g} f^{p.c_t_beta:g}."
    )
    f = np.geomspace(0.5, 30.0, 200)
    ct = p.tire_damping_at(f)
    fig, ax = new_figure()
    ax[0, 0].loglog(f, ct, label=f"c_t(f) = {p.c_t_alpha:g} f^{p.c_t_beta:g}")
    for fz in (1.0, 10.0):
        v = float(p.tire_damping_at(fz))
        ax[0, 0].plot([fz], [v], "o", color="C3")
        ax[0, 0].annotate(f"{v:.0f} N·s/m at {fz:g} Hz", (fz, v), xytext=(5, 5), textcoords="offset points", fontsize=8)
    ax[0, 0].set_xlabel("excitation frequency f [Hz]")
    ax[0, 0].set_ylabel("tire damping c_t [N·s/m]")
    ax[0, 0].legend()
    page.figure(
        sec,
        fig,
        "tire_damping_law",
        "Frequency-dependent tire damping c_t(f) = 2283 f^−0.9667",
        "theory §1.2",
        "Harmonic analyses take c_t at the excitation frequency.",
        pd.DataFrame({"frequency_hz": f, "c_t_ns_m": ct}),
    )
    page.add("wang_c_t_at_1hz", p.tire_damping_at(1.0), "N·s/m", "theory §1.2", "wang_hybrid: c_t at 1 Hz")
    page.add("wang_c_t_at_10hz", p.tire_damping_at(10.0), "N·s/m", "theory §1.2", "wang_hybrid: c_t at 10 Hz")

    fs = np.geomspace(0.5, 20.0, S["sensitivity_points"])
    curves = sensitivity_curves(p, fs, 0.01, DEFAULT_PARAMETERS)
    fig, ax = new_figure(1, len(curves.parameters), figsize=(13, 3.4), sharey=True)
    curves.plot(axes=ax, metrics=("efficiency",))
    for a in ax[0]:
        a.set_xlabel("frequency [Hz]")
    cd = curves.to_dataframe()[["parameter", "factor", "value", "frequency_hz", "efficiency"]]
    page.figure(
        sec,
        fig,
        "sensitivity_efficiency",
        "Energy efficiency index η against excitation frequency for changes of m_s, m_u, c_s, k_s and k_t",
        "theory §4, §5",
        "η = p_out / (p_cs + p_ct + p_out); each parameter "
        "scaled by 0.5, 0.75, 1, 1.5, 2 with the others at their preset values (m_t of study B is m_u); "
        "0.5–20 Hz (η does not depend on the road amplitude).",
        cd,
    )
    coef = sensitivity_coefficients(p, [1.0, 10.0], 0.01, DEFAULT_PARAMETERS)
    crow = [
        {
            "parameter": n,
            "frequency_hz": fz,
            **{
                f"S_{m}": float(coef.normalised[m][k][j])
                for m in ("efficiency", "body_acceleration_rms", "tire_load_rms")
            },
        }
        for k, n in enumerate(coef.parameters)
        for j, fz in enumerate(coef.frequency_hz)
    ]
    page.table(
        sec,
        "sensitivity_coefficients",
        "Normalised sensitivity coefficients (∂y/∂p)(p/y) at 1 and 10 Hz",
        "theory §5",
        pd.DataFrame(crow),
    )
    page.write(sec)


def design_section(page: Page, S: dict, tick) -> None:
    """Damping optimisation, the four-segment sine run and the bench emulation (theory §5, §1.2, §2)."""
    tick("study B: damping trade-off and PSO")
    car = QuarterCar.from_preset("wang_hybrid")
    sec = Section("Study B — damping optimisation, four-segment sine run, bench emulation", "study-b-design")
    _optimisation(page, sec, S)
    _four_segment_run(page, sec, S, car, tick)
    _bench(page, sec, S, car.params, tick)
    page.write(sec)


def _optimisation(page: Page, sec: Section, S: dict) -> None:

    # --- theory §5: damping optimisation
    sec.paragraphs.append(
        "Goal (minimised): J = −r1 η² + r2 ⟨z̈_s²⟩ + r3 ⟨(k_t (z_t − z_g))²⟩ with 0 ≤ η ≤ 1, peak |z̈_s| ≤ 4 m/s², "
        "peak tire load ≤ 3000 N (theory §5 prints the goal without signs; this reading rewards recovery and penalises "
        "discomfort and tire load). Cases <code>wang_1hz</code> (15 mm, r = 6.3e4, 3.4e4, 0) and "
        "<code>wang_10hz</code> (5 mm, r = 7.8e4, 0, 4.8e4), c_s ∈ [0, 5000] N·s/m."
    )
    fig, ax = new_figure(4, 2, figsize=(11, 10), sharex=True)
    trade, opt_rows = [], []
    for col, name in enumerate(("wang_1hz", "wang_10hz")):
        goal = CASES[name]
        lo, hi = goal.variables["c_s"]
        cs = np.linspace(lo, hi, S["tradeoff_points"])
        ev = evaluate_goal(goal, cs[:, None])
        ok = np.all(ev.constraints <= 0, axis=1)
        pso = optimize_pso(goal, pop_size=S["pso_pop"], n_gen=S["pso_gen"], seed=1)
        grid = grid_search(goal, S["grid_points"])
        ba = ev.body_acceleration_peak / math.sqrt(2.0)
        tl = ev.tire_load_peak / math.sqrt(2.0)
        for r, (y, lab, lim) in enumerate(
            (
                (ev.efficiency, "η [-]", None),
                (ba, "RMS body acceleration [m/s²]", goal.max_body_acceleration_peak),
                (tl, "RMS dynamic tire load [N]", goal.max_tire_load_peak),
            )
        ):
            a = ax[r, col]
            a.plot(cs, np.where(ok, y, np.nan), label="feasible")
            a.plot(cs, np.where(ok, np.nan, y), "--", color="0.5", label="infeasible")
            if lim is not None:
                a.axhline(lim / math.sqrt(2.0), color="C3", lw=0.7, ls=":", label="limit (peak / √2)")
            a.axvline(pso.x[0], color="C3", lw=0.8)
            a.set_ylabel(lab)
            if r == 0:
                a.set_title(f"{name}: {goal.frequency_hz:g} Hz, {goal.amplitude_m * 1e3:g} mm")
                a.legend(fontsize=7)
        pso.plot(ax=ax[3, col], goal=goal)
        ax[3, col].axvline(pso.x[0], color="C3", lw=0.8)
        ax[3, col].set_xlabel("hydraulic damping c_s [N·s/m]")
        trade.append(
            pd.DataFrame(
                {
                    "case": name,
                    "c_s_ns_m": cs,
                    "efficiency": ev.efficiency,
                    "body_acceleration_rms": ba,
                    "tire_load_rms": tl,
                    "goal": ev.goal,
                    "feasible": ok,
                }
            )
        )
        for rr in (pso, grid):
            d = {}
            for k, v in rr.to_dict().items():
                if k in ("settings", "weights"):
                    continue
                if isinstance(v, dict):  # nested results (e.g. the goal's terms) become one column each
                    d.update({f"{k}_{sub}": x for sub, x in v.items()})
                else:
                    d[k] = v
            opt_rows.append(d)
        page.add(f"{name}_optimum_c_s_pso", pso.x[0], "N·s/m", "theory §5", f"{name}: PSO optimum c_s")
        page.add(f"{name}_optimum_c_s_grid", grid.x[0], "N·s/m", "theory §5", f"{name}: brute-force grid optimum c_s")
        page.add(f"{name}_optimum_efficiency", pso.efficiency, "1", "theory §5", f"{name}: η at the PSO optimum")
    page.figure(
        sec,
        fig,
        "damping_tradeoff",
        "Damping trade-off at 1 Hz and 10 Hz: η, RMS body acceleration, RMS tire "
        "load and goal J against c_s, with the optimum",
        "theory §5",
        f"Harmonic response on a grid of {S['tradeoff_points']} values of c_s; vertical line: pymoo PSO optimum "
        f"(population {S['pso_pop']}, c1 = c2 = 2, w = 0.8, {S['pso_gen']} generations, seed 1). At 10 Hz the "
        "tire-load term dominates J with the printed weights, so that case is in effect a road-holding "
        "optimisation.",
        pd.concat(trade, ignore_index=True),
    )
    page.table(
        sec, "optimum", "Optimum damping per case: PSO and brute-force grid", "theory §5", pd.DataFrame(opt_rows)
    )


def _four_segment_run(page: Page, sec: Section, S: dict, car, tick) -> None:
    p = car.params

    # --- four-segment sine, c_t frozen per segment (theory §1.2 "simple option", one value per segment)
    tick("study B: four-segment sine run")
    seg_s = S["segment_s"]
    road = SteppedSine(tuple((fz, A, seg_s) for fz, A in FOUR_SEGMENTS))
    fs_rate = 1000.0
    t = np.arange(int(round(road.duration * fs_rate)) + 1) / fs_rate
    g = road.sample(t)
    bounds = np.rint(np.cumsum([0.0] + [seg_s] * len(FOUR_SEGMENTS)) * fs_rate).astype(int)
    sims, seg_rows, tabs, x0 = [], [], [], None
    residual, scale = 0.0, 0.0
    for k, (fz, A) in enumerate(FOUR_SEGMENTS):
        sl = slice(bounds[k], bounds[k + 1] + 1)  # segments share their boundary sample
        ctk = float(p.tire_damping_at(fz))
        m = car.with_overrides(label=f"{fz:g} Hz / {A * 1e3:g} mm, c_t = {ctk:.0f} N·s/m")
        s = simulate_samples(m, t[sl], g[sl], x0=x0, tire_damping_frequency=fz, road_description=road.describe())
        x0 = s.states[-1]
        sims.append(s)
        residual += s.energy.residual_j
        scale = max(scale, abs(s.energy.road_work_j))
        n_per = max(int(math.floor(0.5 * seg_s * fz)), 1)  # last whole periods of the second half
        win = s.time_s >= s.time_s[-1] - n_per / fz - 1e-9
        win[-1] = False  # whole periods: drop the repeated end sample
        h = harmonic_response(p, fz, A)
        seg_rows.append(
            {
                "segment": k + 1,
                "frequency_hz": fz,
                "amplitude_m": A,
                "c_t_ns_m": ctk,
                "body_acceleration_rms": float(np.sqrt(np.mean(s["body_acceleration"][win] ** 2))),
                "tire_load_rms": float(np.sqrt(np.mean(s["tire_load"][win] ** 2))),
                "harmonic_body_acceleration_rms": float(h.body_acceleration_rms),
                "harmonic_tire_load_rms": float(h.tire_load_rms),
                "energy_relative_residual": s.energy.relative_residual,
            }
        )
        d = s.to_dataframe()[["time_s", "road_m", "body_acceleration_m_s2", "tire_load_n"]]
        tabs.append((d.iloc[1:] if k else d).assign(segment=k + 1, frequency_hz=fz, c_t_ns_m=ctk))
    fig, ax = new_figure(2, 1, figsize=(10, 5.5), sharex=True)
    plot_time_series(sims, outputs=("body_acceleration", "tire_load"), axes=ax[:, 0])
    for a in ax[:, 0]:
        for b in bounds[1:-1] / fs_rate:
            a.axvline(b, color="0.5", lw=0.6, ls=":")
    ax[0, 0].legend(fontsize=7, ncol=2)
    page.figure(
        sec,
        fig,
        "four_segment_sine",
        "Body acceleration and dynamic tire load of wang_hybrid on a four-segment sine road",
        "theory §1.2, §2",
        "The study does not define the segments; chosen: "
        + ", ".join(f"{fz:g} Hz / {A * 1e3:g} mm" for fz, A in FOUR_SEGMENTS)
        + f", {seg_s:g} s each, from rest (regensus.roads.SteppedSine). The tire-damping law is frozen per "
        "segment at that segment's frequency: each segment is one exact simulate_samples run with its own "
        "c_t, started from the previous segment's end state.",
        pd.concat(tabs, ignore_index=True),
    )
    seg = pd.DataFrame(seg_rows)
    page.table(
        sec,
        "segment_sine",
        "Four-segment sine: steady-state RMS per segment against the harmonic response",
        "theory §1.2, §4",
        seg,
    )
    for r in seg_rows:
        page.add(
            f"segment_{r['frequency_hz']:g}hz_ba_rms",
            r["body_acceleration_rms"],
            "m/s²",
            "theory §1.2",
            f"four-segment sine, {r['frequency_hz']:g} Hz segment: RMS body acceleration (steady state)",
        )
    page.add(
        "segment_energy_relative_residual",
        abs(residual) / max(scale, 1e-300),
        "1",
        "theory §3.4",
        "four-segment sine: energy balance residual / largest road work",
    )


def _bench(page: Page, sec: Section, S: dict, p, tick) -> None:

    # --- theory §5 bench emulation
    tick("study B: bench emulation")
    bench = bench_sweep(
        p, BENCH_SETTINGS, road=SteppedSine.study_b_bench(S["bench_step_s"]), step_rate_hz=S["bench_rate_hz"]
    )
    axes = bench.plot()
    steps = bench.to_dataframe().drop(columns=list(_BENCH_COLUMNS))  # the deprecated names: the new ones are there
    sig = pd.concat(
        [r.signals()[["c_s_ns_per_m", "time_s", "terminal_voltage_v"]] for r in bench.runs], ignore_index=True
    ).rename(columns=_BENCH_COLUMNS)
    page.figure(
        sec,
        axes[0, 0].figure,
        "bench_sweep",
        "Bench emulation for c_s = 200, 400, 1000 N·s/m: RMS body "
        "acceleration, RMS tire dynamic load and supercapacitor voltage",
        "theory §5",
        f"Study B stepped sine (0.5, 1, 2 … 7 Hz at 15 mm; 8 … 15 Hz at 5 mm; {S['bench_step_s']:g} s steps); "
        "the linear motor charges a 1 F / 50 mΩ supercapacitor (assumed) through a diode bridge; c_t frozen per "
        "step. RMS over the last whole periods of each step's second half. CSV: per-step rows (series = step) "
        "and the voltage record (series = signal).",
        pd.concat([steps.assign(series="step"), sig.assign(series="signal")], ignore_index=True),
    )
    page.table(
        sec,
        "bench_steps",
        "Bench emulation: per-step RMS body acceleration, RMS tire load, terminal voltage",
        "theory §5",
        steps,
    )
    for r in bench.runs:
        page.add(
            f"bench_terminal_voltage_end_v_cs{r.c_s:g}",
            r.terminal_voltage_v[-1],
            "V",
            "theory §5",
            f"bench, c_s = {r.c_s:g} N·s/m: supercap terminal voltage at the end",
        )
        page.add(
            f"bench_capacitor_energy_j_cs{r.c_s:g}",
            r.ledger.capacitor_change_j,
            "J",
            "theory §5",
            f"bench, c_s = {r.c_s:g} N·s/m: energy stored in the supercap",
        )
        page.add(
            f"bench_ba_rms_1hz_cs{r.c_s:g}",
            float(r.body_acceleration_rms[r.frequency_hz == 1.0][0]),
            "m/s²",
            "theory §5",
            f"bench, c_s = {r.c_s:g} N·s/m: RMS body acceleration at 1 Hz",
        )
