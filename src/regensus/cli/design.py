"""Design-study commands: ``sensitivity``, ``optimize``, ``bench-sweep`` and ``sweep``.

Each takes ``--preset``, ``--set NAME=VALUE``, ``--json`` and ``--output DIR``
(CSV / Parquet tables, figures, ``summary.json`` and a ``report.html`` section).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Literal, Optional, cast

import typer

from regensus.cli.common import (
    SPEED_HELP,
    DesignPresetOpt,
    JsonOpt,
    OutOpt,
    SetOpt,
    assignments,
    command_line,
    emit,
    flag_typed,
    floats,
    model,
    parse_speed,
    ranges,
)
from regensus.errors import SettingsError


def sensitivity(
    preset: str = DesignPresetOpt,
    set_: Optional[list[str]] = SetOpt,
    parameters: str = typer.Option("m_s,m_u,c_s,k_s,k_t", help="comma-separated canonical parameters"),
    f_min: float = typer.Option(0.5, help="lowest frequency [Hz]"),
    f_max: float = typer.Option(15.0, help="highest frequency [Hz]"),
    points: int = typer.Option(120, help="number of log-spaced frequencies"),
    amplitude: float = typer.Option(0.01, "--amplitude", "-a", help="road amplitude [m]"),
    factors: str = typer.Option("0.5,0.75,1,1.5,2", help="levels p/p0 of the curve families"),
    range_: Optional[list[str]] = typer.Option(
        None, "--range", help="Sobol range NAME=LOW:HIGH (repeatable; default ±20 % of each parameter)"
    ),
    sobol_samples: int = typer.Option(256, help="Saltelli base sample N (power of 2); 0 skips Sobol"),
    sobol_frequencies: str = typer.Option("1,10", help="frequencies [Hz] of the Sobol η outputs"),
    road_class: str = typer.Option("C", "--road-class", help="ISO 8608 class of the Sobol random-road outputs"),
    speed_text: str = typer.Option("16.667", "--speed", help="vehicle speed of the Sobol random road: " + SPEED_HELP),
    seed: int = typer.Option(1, help="seed of the Sobol sample"),
    output: Optional[Path] = OutOpt,
    as_json: bool = JsonOpt,
):
    """Sensitivity of η, RMS body acceleration, RMS tire load and absorbed power (theory §5):
    curve families, exact normalised coefficients (∂y/∂p)(p/y) and Sobol indices."""
    import numpy as np

    from regensus.design.sensitivity import (
        MAX_FREQUENCIES,
        MAX_SOBOL_BASE,
        sensitivity_coefficients,
        sensitivity_curves,
        sobol_indices,
    )
    from regensus.design.variables import check_count, check_seed
    from regensus.files import check_report_folder

    if not (0 < f_min < f_max) or points < 2:
        raise SettingsError("need 0 < --f-min < --f-max and --points >= 2")
    check_count("--points", points, 2, MAX_FREQUENCIES, "log-spaced frequencies")  # before allocating them
    if sobol_samples:
        check_count("--sobol-samples", sobol_samples, 2, MAX_SOBOL_BASE, "Saltelli's N, a power of 2")
    check_seed(seed)
    speed = parse_speed(speed_text, "--speed")
    if not sobol_samples:
        for flag in ("--speed", "--road-class", "--sobol-frequencies", "--range"):
            if flag_typed(flag):
                raise SettingsError(f"{flag} sets the Sobol indices, which --sobol-samples 0 skips: drop {flag}")
    if output is not None:
        check_report_folder(output, "output folder")  # refuse an unusable --output now; created only when written
    p = model(preset, set_).params
    p.require_linear_damper("the sensitivity analysis")
    names = [s.strip() for s in parameters.split(",") if s.strip()]
    f = np.geomspace(f_min, f_max, points)
    coef = sensitivity_coefficients(p, f, amplitude, names)
    curves = sensitivity_curves(p, f, amplitude, names, floats(factors, "--factors"))
    sobol_ranges = ranges(range_)
    if not sobol_ranges:
        v = p.values()
        sobol_ranges = {n: (0.8 * v[n], 1.2 * v[n]) for n in names if n != "c_t" and v[n]}
    sob = None
    if sobol_samples:
        sob = sobol_indices(
            p,
            sobol_ranges,
            floats(sobol_frequencies, "--sobol-frequencies"),
            amplitude,
            road_class,
            speed,
            n_base=sobol_samples,
            seed=seed,
            progress=not as_json,
        )
    report_hz = [x for x in (1.0, 10.0) if f_min <= x <= f_max] or [float(f[0])]
    at = {
        f"{m}_at_{x:g}hz": {n: float(np.interp(x, f, coef.normalised[m][k])) for k, n in enumerate(coef.parameters)}
        for m in ("efficiency", "body_acceleration_rms", "tire_load_rms", "power_absorbed_w")
        for x in report_hz
    }
    data: dict[str, Any] = {
        "preset": preset,
        "parameters": list(coef.parameters),
        "amplitude_m": amplitude,
        "normalised_coefficients": at,
        "frequency_hz": f.tolist(),
        "efficiency_normalised": {n: coef.normalised["efficiency"][k].tolist() for k, n in enumerate(coef.parameters)},
    }
    if sob is not None:
        data["sobol"] = sob.to_dataframe().to_dict(orient="records")
    if output is not None:
        sec = _sensitivity_section(preset, amplitude, (f_min, f_max, points), names, coef, curves, sob)
        data["files"] = sec.write(output, data, command_line())
    emit(
        as_json,
        {k: v for k, v in data.items() if k not in ("frequency_hz", "efficiency_normalised", "sobol")}
        if not as_json
        else data,
        f"{preset}: sensitivity",
    )


def _sensitivity_section(preset: str, amplitude: float, band: tuple, names: list[str], coef, curves, sob):
    """The report section of ``sensitivity``: the curve families, the normalised coefficients (figure and long
    table) and, if computed, the Sobol indices. ``band``: (lowest, highest frequency [Hz], number of points)."""
    from regensus.plotting import new_figure
    from regensus.reporting.page import Section

    f_min, f_max, points = band
    sec = Section("Sensitivity of energy recovery, comfort and road holding (theory §5)", "sensitivity")
    sec.paragraphs.append(
        f"Preset <code>{preset}</code>, sine road of {amplitude * 1e3:g} mm, {points} frequencies "
        f"{f_min:g}–{f_max:g} Hz. Coefficients S = (∂y/∂p)(p/y) are exact (differentiated 2×2 "
        "complex solve); Sobol indices by SALib (Saltelli sampling) over uniform ranges."
    )
    import matplotlib
    from matplotlib.figure import Figure

    from regensus.plotting import STYLE

    with matplotlib.rc_context(STYLE):  # type: ignore[arg-type]  # many axes: a fixed layout (constrained layout costs seconds)
        fig = Figure(figsize=(2.6 * len(names) + 0.8, 8.8))
        ax = fig.subplots(4, len(names), squeeze=False, sharex=True)
        fig.subplots_adjust(left=0.08, right=0.98, bottom=0.06, top=0.95, wspace=0.4, hspace=0.15)
        curves.plot(axes=ax)
    sec.figure(
        fig,
        "sensitivity_curves",
        "Metrics against frequency, each parameter scaled by the factors.",
        curves.to_dataframe(),
    )
    fig, ax = new_figure(2, 2, figsize=(10, 6.5))
    coef.plot(axes=ax.ravel())
    sec.figure(
        fig,
        "sensitivity_coefficients",
        "Normalised sensitivity coefficients against frequency.",
        coef.to_dataframe(),
    )
    sec.table("sensitivity_coefficients", "Normalised coefficients (long table)", coef.to_dataframe())
    if sob is not None:
        fig, ax = new_figure(2, 3, figsize=(11, 6))
        for extra in ax.ravel()[len(sob.outputs) :]:
            extra.set_visible(False)
        sob.plot(axes=ax.ravel()[: len(sob.outputs)])
        sec.figure(fig, "sobol_indices", f"Sobol indices, N = {sob.n_base} (95 % bootstrap bars).", sob.to_dataframe())
        sec.table("sobol_indices", "Sobol indices", sob.to_dataframe())
    return sec


def optimize(
    case: str = typer.Option("wang_1hz", "--case", help="built-in case: wang_1hz, wang_10hz"),
    method: str = typer.Option("pso", "--method", help="pso (weighted goal) or nsga2 (Pareto set)"),
    preset: str = DesignPresetOpt,
    set_: Optional[list[str]] = SetOpt,
    variable: Optional[list[str]] = typer.Option(None, "--variable", help="design variable NAME=LOW:HIGH (repeatable)"),
    weights: Optional[str] = typer.Option(None, help="PSO goal weights r1,r2,r3"),
    frequency: Optional[float] = typer.Option(None, "--frequency", "-f", help="PSO: excitation frequency [Hz]"),
    amplitude: Optional[float] = typer.Option(None, "--amplitude", "-a", help="PSO: road amplitude [m]"),
    max_acc: Optional[float] = typer.Option(None, help="PSO: limit on peak body acceleration [m/s²]"),
    max_tire_load: Optional[float] = typer.Option(None, help="PSO: limit on peak dynamic tire load [N]"),
    pop_size: int = typer.Option(100, help="population (PSO default 100, theory §5)"),
    w: float = typer.Option(0.8, "--w", help="PSO inertia"),
    c1: float = typer.Option(2.0, "--c1", help="PSO cognitive learning factor"),
    c2: float = typer.Option(2.0, "--c2", help="PSO social learning factor"),
    generations: int = typer.Option(60, help="generations"),
    seed: int = typer.Option(1, help="random seed"),
    grid_points: int = typer.Option(2001, help="PSO: brute-force check on this many points per variable (0: none)"),
    criterion: str = typer.Option("harmonic", help="NSGA-II: harmonic or random"),
    frequencies: str = typer.Option("1,10", help="NSGA-II harmonic: frequencies [Hz]"),
    amplitudes: str = typer.Option("0.015,0.005", help="NSGA-II harmonic: amplitudes [m]"),
    road_class: str = typer.Option("C", "--road-class", help="NSGA-II random: ISO 8608 class"),
    speed_text: str = typer.Option("16.667", "--speed", help="NSGA-II random: speed, " + SPEED_HELP),
    output: Optional[Path] = OutOpt,
    as_json: bool = JsonOpt,
):
    """Damping optimisation (theory §5): PSO on J = −r1 η² + r2 ⟨z̈_s²⟩ + r3 ⟨(k_t(z_t − z_g))²⟩ with limits,
    or an NSGA-II Pareto set of recovered power vs comfort vs road holding."""
    from regensus.design.optimize import MAX_GRID_POINTS, check_grid_size, make_goal, pareto_front
    from regensus.design.variables import check_count, check_seed
    from regensus.files import check_report_folder

    check_seed(seed)
    speed = parse_speed(speed_text, "--speed")
    if (method != "nsga2" or criterion != "random") and flag_typed("--speed"):
        raise SettingsError(
            "--speed is the speed of the NSGA-II random criterion: use it with --method nsga2 "
            "--criterion random, or drop it"
        )
    if grid_points:
        check_count("--grid-points", grid_points, 2, MAX_GRID_POINTS, "points per variable of the brute-force check")
    if output is not None:
        check_report_folder(output, "output folder")  # refuse an unusable --output now; created only when written
    overrides = assignments(set_)
    model(preset, set_).params.require_linear_damper("the damping optimisation")  # its goals are harmonic
    if method == "pso":
        r = floats(weights, "--weights") if weights else None
        if r is not None and len(r) != 3:
            raise SettingsError("--weights needs three numbers r1,r2,r3")
        goal = make_goal(
            case,
            preset=preset,
            set=overrides or None,
            variables=ranges(variable, "--variable") or None,
            weights=tuple(r) if r else None,
            frequency_hz=frequency,
            amplitude_m=amplitude,
            max_body_acceleration_peak=max_acc,
            max_tire_load_peak=max_tire_load,
        )
        if grid_points and len(goal.variables) <= 2:
            check_grid_size(goal, grid_points)  # refuse an oversized check grid before the PSO runs
        _run_pso(goal, pop_size, w, c1, c2, generations, seed, grid_points, output, as_json)
        return
    if method != "nsga2":
        raise SettingsError(f"--method must be pso or nsga2, got '{method}'")
    p = model(preset, set_).params
    p.require_linear_damper("the brute-force check of the optimum")
    variables = ranges(variable, "--variable") or {
        "c_s": (100.0, 3000.0),
        "c_e": (100.0, 2000.0),
        "k_s": (10000.0, 30000.0),
    }
    fr = floats(frequencies, "--frequencies")
    am = floats(amplitudes, "--amplitudes")
    if len(am) not in (1, len(fr)):
        raise SettingsError("--amplitudes needs one value or one per frequency")
    front = pareto_front(
        p,
        variables,
        cast(Literal["harmonic", "random"], criterion),
        fr,  # the API checks it
        am if len(am) > 1 else am[0],
        road_class,
        speed,
        pop_size if pop_size != 100 else 60,
        generations,
        seed,
    )
    _emit_pareto(front, variables, output, as_json)


def _run_pso(goal, pop_size, w, c1, c2, generations, seed, grid_points, output, as_json) -> None:
    """``optimize --method pso``: the PSO on ``goal`` with its settings, the brute-force grid check (one or two
    variables, ``grid_points`` per variable; 0: none), the page section with ``--output``, and the output."""
    from regensus.design.optimize import grid_search, optimize_pso

    res = optimize_pso(goal, pop_size, w, c1, c2, generations, seed, progress=not as_json)
    data: dict[str, Any] = {
        "goal_definition": "minimise J = -r1*eta^2 + r2*<acc^2> + r3*<(k_t*(z_t-z_g))^2>",
        "pso": res.to_dict(),
    }
    grid = None
    if grid_points and len(goal.variables) <= 2:
        grid = grid_search(goal, grid_points)
        data["grid"] = grid.to_dict()
    if output is not None:
        data["files"] = _pso_section(goal, res, grid, (pop_size, w, c1, c2, generations, seed)).write(
            output, data, command_line()
        )
    emit(as_json, data, f"optimum of {goal.name}")


def _pso_section(goal, res, grid, settings: tuple):
    """The report section of a PSO optimum: its goal and convergence figure, each optimum's goal terms
    (PSO and, if run, the grid) and the optimum table. ``settings``: (population, w, c1, c2, generations, seed)."""
    import pandas as pd

    from regensus.plotting import new_figure
    from regensus.reporting.page import Section

    pop_size, w, c1, c2, generations, seed = settings
    sec = Section(f"Damping optimisation, case {goal.name} (theory §5)", "optimize")
    sec.paragraphs.append(
        f"Minimise J = −r1 η² + r2 ⟨z̈_s²⟩ + r3 ⟨(k_t (z_t − z_g))²⟩ (r = {goal.weights}) on a "
        f"{goal.amplitude_m * 1e3:g} mm sine at {goal.frequency_hz:g} Hz, subject to 0 ≤ η ≤ 1, peak |z̈_s| ≤ "
        f"{goal.max_body_acceleration_peak} m/s², peak tire load ≤ {goal.max_tire_load_peak} N. pymoo PSO, "
        f"population {pop_size}, w = {w}, c1 = {c1}, c2 = {c2}, {generations} generations, seed {seed}."
    )
    fig, ax = new_figure(1, 2, figsize=(10, 3.6))
    res.plot(ax=ax[0, 0], goal=goal)
    ax[0, 1].plot(res.history)
    ax[0, 1].set_xlabel("generation")
    ax[0, 1].set_ylabel("best J")
    sec.figure(fig, "pso_goal", "Goal against the first variable and PSO convergence.", res.to_dataframe())
    found = [res] + ([grid] if grid else [])
    for opt in found:
        terms = opt.goal_terms
        where = (
            "; on a bound: " + ", ".join(f"{k} ({v})" for k, v in opt.on_bound.items())
            if opt.on_bound
            else "; inside every variable's range"
        )
        sec.paragraphs.append(
            f"{opt.method}: J = {opt.goal:.6g} = {terms['efficiency_term']:.6g} (−r1 η², η = {opt.efficiency:.4g}) + "
            f"{terms['comfort_term']:.6g} (r2 ⟨z̈_s²⟩) + {terms['road_holding_term']:.6g} (r3 ⟨(k_t x2)²⟩) at "
            + ", ".join(f"{k} = {v:.4g}" for k, v in zip(opt.variables, opt.x))
            + where
            + "."
        )
    rows = []
    for opt in found:
        d = {k: v for k, v in opt.to_dict().items() if k not in ("settings", "weights", "on_bound", "goal_terms")}
        d.update(opt.goal_terms)
        d["on_bound"] = ", ".join(f"{k} ({v})" for k, v in opt.on_bound.items()) or "none"
        rows.append(d)
    sec.table("optimum", "Optimum (PSO and brute-force grid)", pd.DataFrame(rows))
    return sec


def _emit_pareto(front, variables: dict, output: Path | None, as_json: bool) -> None:
    """``optimize --method nsga2``: the Pareto set's output, with ``--output`` its page section and Parquet table."""
    from regensus.files import output_folder

    df = front.to_dataframe()
    data = {
        "criterion": front.criterion,
        "description": front.description,
        "variables": list(front.variables),
        "n_pareto": int(len(df)),
        "n_evaluations": front.n_evaluations,
        "settings": front.settings,
        "pareto": df.to_dict(orient="records"),
    }
    if output is not None:
        from regensus.plotting import new_figure
        from regensus.reporting.page import Section

        sec = Section(f"Pareto set: recovered power vs comfort vs road holding ({front.description})", "pareto")
        sec.paragraphs.append(
            f"NSGA-II (pymoo) over {', '.join(f'{k} ∈ [{a:g}, {b:g}]' for k, (a, b) in variables.items())}; "
            "objectives: maximise motor power, minimise RMS body acceleration and RMS tire load."
        )
        fig, ax = new_figure(1, 2, figsize=(10, 3.8))
        front.plot(axes=ax[0])
        sec.figure(fig, "pareto", "Pareto set.", df)
        sec.table("pareto", "Pareto set", df)
        pq = output_folder(output) / "pareto.parquet"
        df.to_parquet(pq, index=False)
        data["files"] = sec.write(output, {k: v for k, v in data.items() if k != "pareto"}, command_line())
        data["files"]["pareto_parquet"] = str(pq)
    emit(as_json, data if as_json else {k: v for k, v in data.items() if k != "pareto"}, "Pareto set")


def bench_sweep_cmd(
    preset: str = DesignPresetOpt,
    set_: Optional[list[str]] = SetOpt,
    settings: str = typer.Option("200,400,1000", help="damper settings c_s [N·s/m]"),
    capacitance: float = typer.Option(1.0, help="supercapacitor capacitance [F]"),
    esr: float = typer.Option(0.05, help="supercapacitor ESR [Ω]"),
    diode_drop: float = typer.Option(0.0, help="forward drop per bridge diode [V]"),
    initial_voltage: float = typer.Option(0.0, help="supercap voltage at the start [V]"),
    step_duration: float = typer.Option(5.0, help="duration of each frequency step [s]"),
    step_rate: float = typer.Option(5000.0, help="integration steps per second [1/s]"),
    output: Optional[Path] = OutOpt,
    as_json: bool = JsonOpt,
):
    """Study B's stepped-sine bench (theory §2, §5) per damper setting: RMS body acceleration,
    RMS tire load and the terminal voltage of a supercap charged by the linear motor."""
    from regensus.design.bench_emulation import SupercapHarvester, bench_sweep
    from regensus.files import check_report_folder, output_folder
    from regensus.roads import SteppedSine

    if output is not None:
        check_report_folder(output, "output folder")  # refuse an unusable --output now; created only when written
    p = model(preset, set_).params
    p.require_linear_damper("the bench emulation")
    hv = SupercapHarvester(capacitance, esr, diode_drop, initial_voltage)
    res = bench_sweep(p, floats(settings, "--settings"), hv, SteppedSine.study_b_bench(step_duration), step_rate)
    data: dict[str, Any] = {
        "preset": preset,
        "harvester": {
            "capacitance_f": capacitance,
            "esr_ohm": esr,
            "diode_drop_v": diode_drop,
            "initial_voltage_v": initial_voltage,
        },
        "runs": [
            {
                "c_s_ns_per_m": r.c_s,
                "frequency_hz": r.frequency_hz.tolist(),
                "body_acceleration_rms": r.body_acceleration_rms.tolist(),
                "tire_load_rms": r.tire_load_rms.tolist(),
                "terminal_voltage_end_v": float(r.terminal_voltage_v[-1]),
                "capacitor_energy_j": r.ledger.capacitor_change_j,
                "energy_relative_residual": r.ledger.relative_residual,
            }
            for r in res.runs
        ],
    }
    if output is not None:
        import pandas as pd

        from regensus.reporting.page import Section

        sec = Section("Bench emulation: stepped sine with a supercapacitor harvester (theory §5)", "bench")
        sec.paragraphs.append(
            f"Preset <code>{preset}</code>; steps of {step_duration:g} s (0.5–7 Hz at 15 mm, 8–15 Hz "
            f"at 5 mm); supercap {capacitance:g} F, ESR {esr:g} Ω, diode drop {diode_drop:g} V. RMS "
            "over the last whole periods of each step's second half."
        )
        sec.figure(
            res.plot()[0, 0].figure,
            "bench_sweep",
            "Per damper setting: RMS body acceleration, RMS tire load, supercap terminal voltage.",
            res.to_dataframe(),
        )
        sec.table("bench_steps", "Per-step results", res.to_dataframe())
        sec.table(
            "bench_energy",
            "Energy ledger per setting [J]",
            pd.DataFrame([{"c_s_ns_per_m": r.c_s, "c_s_ns_m": r.c_s, **r.ledger.to_dict()} for r in res.runs]),
        )
        sig = pd.concat([r.signals() for r in res.runs], ignore_index=True)
        sig.to_parquet(output_folder(output) / "bench_signals.parquet", index=False)
        data["files"] = sec.write(output, data, command_line())
        data["files"]["signals_parquet"] = str(Path(output) / "bench_signals.parquet")
    summary = (
        data
        if as_json
        else {
            f"c_s={r['c_s_ns_per_m']:g}: terminal voltage at end [V]": r["terminal_voltage_end_v"] for r in data["runs"]
        }
    )
    emit(as_json, summary, f"{preset}: bench emulation")


def sweep(
    sweep_file: Path = typer.Argument(..., help="sweep TOML file (see examples/sweep_harmonic.toml)"),
    output: Path = typer.Option(Path("out/sweep"), "--output", "-o", help="dataset folder (resumable)"),
    scheduler: Optional[str] = typer.Option(None, "--scheduler", help="address of an existing Dask scheduler"),
    scheduler_file: Optional[Path] = typer.Option(
        None, "--scheduler-file", help="the JSON file of a running Dask scheduler (dask scheduler --scheduler-file)"
    ),
    wait_workers: Optional[float] = typer.Option(
        None,
        "--wait-workers",
        help="with --scheduler/--scheduler-file: seconds to wait for workers (one, or --workers) to join "
        "(default 10; a batch-queue cluster starts with none)",
    ),
    tls_ca_file: Optional[Path] = typer.Option(None, "--tls-ca-file", help="a tls:// scheduler's CA (PEM)"),
    tls_cert: Optional[Path] = typer.Option(None, "--tls-cert", help="this client's TLS certificate (PEM)"),
    tls_key: Optional[Path] = typer.Option(None, "--tls-key", help="this client's TLS private key (PEM)"),
    workers: Optional[int] = typer.Option(
        None, "--workers", help="worker processes of the local Dask cluster (default 2; at most the CPUs)"
    ),
    serial: bool = typer.Option(False, "--serial", help="no Dask: compute in this process"),
    engine: str = typer.Option(
        "auto",
        "--engine",
        help="auto, serial or dask: auto computes in this process unless its first chunk's time says a "
        "local Dask cluster saves time (its start-up counted); dask always starts one",
    ),
    preset: Optional[str] = typer.Option(None, "--preset", "-p", help="replace the file's preset"),
    set_: Optional[list[str]] = SetOpt,
    report: bool = typer.Option(True, help="write report.html"),
    as_json: bool = JsonOpt,
):
    """Evaluate a design sweep in chunks (here or on Dask) into a Parquet dataset; rerun to resume."""
    from regensus.design.sweep import SweepSpec, run_sweep
    from regensus.design.sweep.runner import tls_security

    if workers is not None and workers < 1:
        raise SettingsError("--workers must be >= 1")
    from regensus.parameters.overrides import all_parameter_names, parse_assignment
    from regensus.parameters.vehicle import vehicle_parameter_names

    # the preset (a quarter car or a vehicle) checks the names: parse against both namespaces here
    names = sorted(set(all_parameter_names()) | set(vehicle_parameter_names()))
    overrides = dict(parse_assignment(s, names) for s in (set_ or []))
    spec = SweepSpec.from_toml(sweep_file, preset, overrides)
    run = run_sweep(
        spec,
        output,
        scheduler=scheduler,
        n_workers=workers,
        serial=serial,
        progress=not as_json,
        engine=engine,
        command=command_line(),
        scheduler_file=scheduler_file,
        wait_workers=wait_workers,
        security=tls_security(tls_ca_file, tls_cert, tls_key),
    )
    data: dict[str, Any] = {
        "title": spec.title,
        **run.to_dict(),
        "parameters": list(spec.names),
        "outputs": spec.outputs(),
        "dataset": str(Path(run.output) / "data"),
        "manifest": str(Path(run.output) / "manifest.json"),
    }
    if report and spec.n_rows <= 2_000_000:  # rows: a harmonic store = "full" has one per design × frequency
        sec = _sweep_section(spec, run, output)
        data["files"] = sec.write(output, data)  # the commands are listed per chunk above, not as one line
    emit(as_json, data, f"sweep: {spec.title}")


def _sweep_section(spec, run, output: Path):
    """The report section of ``sweep``: the verdict, the scatter of each output against the first variable, the
    provenance of the chunks, the designs' plausibility warnings and the dataset's statistics."""
    from regensus.design.sweep import load_sweep
    from regensus.plotting import new_figure
    from regensus.reporting.page import Section

    df = load_sweep(output)
    sec = Section(f"Design sweep: {spec.title}", "sweep")
    sec.paragraphs.append(
        f"{spec.n_designs} designs ({spec.design.method}) over {', '.join(spec.names)}, analysis "
        f"<code>{spec.analysis}</code>, {run.n_chunks} chunks of {spec.effective_chunk_size}; "
        f"dataset <code>data/chunk-*.parquet</code>, manifest <code>manifest.json</code>."
    )
    outs = [c for c in spec.outputs() if c != "frequency_hz"]
    fig, ax = new_figure(1, min(3, len(outs)), figsize=(11, 3.4))
    sub = df.sample(min(len(df), 20000), random_state=1) if len(df) > 20000 else df
    from regensus.reporting.page import axis_label

    for a, o in zip(ax[0], outs):
        a.scatter(sub[spec.names[0]], sub[o], s=2, alpha=0.4)
        a.set_xlabel(axis_label(spec.names[0]))
        a.set_ylabel(axis_label(o))
    import html

    from regensus.studies.verdicts import sweep_verdict

    sec.paragraphs.insert(0, f'<b id="verdict">Verdict: {html.escape(sweep_verdict(df, list(spec.names), outs))}</b>')
    sec.paragraphs.append(sweep_commands_html(run))
    if run.chunk_warnings:  # raised on the workers too, each once (the JSON's warnings list)
        import pandas as pd

        sec.table(
            "sweep_warnings",
            "Plausibility warnings of the designs this run computed",
            pd.DataFrame({"warning": list(run.chunk_warnings)}),
        )
    sec.figure(fig, "sweep_scatter", f"Outputs against {spec.names[0]} (up to 20 000 designs shown).")
    sec.table("sweep_describe", "Statistics of the dataset", df.describe().T.reset_index(names="column"))
    (Path(output) / "figures").mkdir(parents=True, exist_ok=True)
    return sec


def sweep_commands_html(run) -> str:
    """The sweep report's paragraph on provenance: each distinct command that computed chunks of the dataset
    (with how many), then this run's command and what it did (HTML, escaped)."""
    import html

    def chunks(n: int) -> str:
        return f"{n} chunk{'s' if n != 1 else ''}"

    listed = "; ".join(f"<code>{html.escape(c)}</code> ({chunks(n)})" for c, n in run.chunk_commands)
    return (
        f"Chunks computed by: {listed or 'none'}. Latest run: <code>{html.escape(run.command)}</code> "
        f"(computed {chunks(run.chunks_computed)}, found {chunks(run.chunks_skipped)} on disk and verified)."
    )
