"""Study A's part of the gallery: mechanics (modes, Bode), the sine road, the electrical chain on the rig."""

from __future__ import annotations

import html
from typing import Literal

import numpy as np
import pandas as pd

from regensus.analysis.frequency import frequency_response
from regensus.analysis.harmonic import harmonic_response
from regensus.analysis.loop import damper_loop
from regensus.analysis.modal import modal_analysis, natural_frequencies_vs_inertance
from regensus.harvesting import ConstantSpeed, pmsm, simulate_harvester
from regensus.harvesting.references import FixedDuty
from regensus.mechanics.quarter_car import OUTPUTS, QuarterCar
from regensus.mechanics.time_domain import simulate
from regensus.parameters.electrical import make_electrical
from regensus.parameters.presets import electrical_parameters
from regensus.plotting import (
    new_figure,
    plot_force_loops,
    plot_frequency_responses,
    plot_harmonic_sweep,
    plot_harvest,
    plot_road_psd,
    plot_time_series,
)
from regensus.quantities import column_name
from regensus.reporting.gallery.settings import (
    BODE_EXTRA_INERTANCE_KG,
    BODE_INERTANCE_FRACTIONS,
    DYNO_SPEED_RAD_S,
    RESISTIVE_LOADS_OHM,
    SINE_AMPLITUDE_M,
)
from regensus.reporting.page import Page, Section
from regensus.reporting.rig_report import rig_gap_text
from regensus.roads import ISO_CLASSES, N0, Sine, iso8608_psd_temporal
from regensus.studies.rig_efficiency import run_rig_efficiency

#: the figures each section writes, in order (the gallery's progress bar counts them up front)
MECHANICS_FIGURES = ("modes_vs_inertance", "bode_inertance", "iso8608_psd")
SINE_FIGURES = ("sine_time_response", "sine_amplitude_frequency")
ELECTRICAL_FIGURES = ("pmsm_resistive_damping", "rig_harvest_signals_2hz", "rig_efficiency", "force_loops")


def mechanics_section(page: Page, S: dict, tick) -> None:

    tick("study A: modes, frequency responses, road PSDs")
    car = QuarterCar.from_preset("li2019_car")
    passive = QuarterCar.from_preset("li2019_car_passive")
    sec = Section(
        "Study A — quarter car with a ball-screw EMD: modes, frequency responses, road inputs", "study-a-mechanics"
    )
    sec.paragraphs.append(
        "Presets <code>li2019_car</code> (EMD: c_e = 1500 N·s/m, b = 7.48 kg derived from J_M + J_S and the lead) "
        "and <code>li2019_car_passive</code> (oil damper c_s = 1500 N·s/m, b = 0)."
    )

    _inertance_figure(page, sec, car)
    _modes_table(page, sec, car, passive)
    _bode_figure(page, sec, S, car, passive)
    _road_psd_figure(page, sec, S)
    page.write(sec)


def _inertance_figure(page: Page, sec: Section, car: QuarterCar) -> None:
    """Theory §1.3: the undamped natural frequencies of li2019_car against its inertance b."""
    sweep = natural_frequencies_vs_inertance(car, np.linspace(0.0, 20.0, 201))
    fig, ax = new_figure()
    sweep.plot(ax=ax[0, 0])
    b0 = car.params.inertance
    ax[0, 0].axvline(b0, color="0.4", ls=":", lw=0.8)
    ax[0, 0].annotate(
        f"li2019_car: b = {b0:.2f} kg",
        (b0, ax[0, 0].get_ylim()[0]),
        xytext=(4, 6),
        textcoords="offset points",
        fontsize=8,
    )
    page.figure(
        sec,
        fig,
        "modes_vs_inertance",
        "Undamped natural frequencies against inertance b, li2019_car",
        "theory §1.3",
        "det(K − ω² M) = 0 with M = [[m_s + b, −b], [−b, m_u + b]]; the inerter lowers both modes, "
        "the wheel-hop mode most.",
        sweep.to_dataframe(),
    )


def _modes_table(page: Page, sec: Section, car: QuarterCar, passive: QuarterCar) -> None:
    """Theory §1.3: natural and damped frequencies and damping ratios of the EMD car (b as preset, b = 0)
    and of the passive car; the two presets' undamped modes as page values."""
    rows = []
    for label, m in (
        ("li2019_car (b = 7.48 kg)", car),
        ("li2019_car with b = 0", car.with_overrides(b=0.0)),
        ("li2019_car_passive", passive),
    ):
        mr = modal_analysis(m)
        rows.append(
            {
                "suspension": label,
                "inertance_kg": m.params.inertance,
                "body_mode_hz": mr.natural_frequencies_hz[0],
                "wheel_hop_mode_hz": mr.natural_frequencies_hz[1],
                "body_damped_hz": mr.damped_frequencies_hz[0],
                "wheel_hop_damped_hz": mr.damped_frequencies_hz[1],
                "body_damping_ratio": mr.damping_ratios[0],
                "wheel_hop_damping_ratio": mr.damping_ratios[1],
            }
        )
    modes = pd.DataFrame(rows)
    page.table(
        sec, "natural_frequencies", "Natural frequencies and damping ratios of the study A cars", "theory §1.3", modes
    )
    for key, r in (("li2019_car", rows[0]), ("li2019_car_passive", rows[2])):
        page.add(f"{key}_body_mode_hz", r["body_mode_hz"], "Hz", "theory §1.3", f"{key}: body mode (undamped)")
        page.add(
            f"{key}_wheel_hop_mode_hz", r["wheel_hop_mode_hz"], "Hz", "theory §1.3", f"{key}: wheel-hop mode (undamped)"
        )


def _bode_figure(page: Page, sec: Section, S: dict, car: QuarterCar, passive: QuarterCar) -> None:
    """Theory §1.4: Bode magnitudes of BA, DTD and SWS for several inertances against the passive car."""
    b0 = car.params.inertance
    f = np.geomspace(0.1, 100.0, S["bode_points"])
    outs = ["body_acceleration", "tire_deflection", "suspension_stroke"]
    bs = [k * b0 for k in BODE_INERTANCE_FRACTIONS] + [BODE_EXTRA_INERTANCE_KG]
    variants = [car.with_overrides(label=f"EMD, b = {b:.3g} kg", b=b) for b in bs]
    responses = [frequency_response(v, f, outs) for v in variants]
    conv = frequency_response(passive.with_overrides(label="conventional (li2019_car_passive)"), f, outs)
    fig, ax = new_figure(1, 3, figsize=(11, 3.8))
    plot_frequency_responses(responses, outputs=outs, axes=ax[0])
    plot_frequency_responses([conv], outputs=outs, axes=ax[0], color="k", ls="--", lw=1.0)
    data = pd.concat(
        [
            r.to_dataframe().assign(suspension=r.label, inertance_kg=v.params.inertance)
            for r, v in zip(responses + [conv], variants + [passive])
        ],
        ignore_index=True,
    )
    page.figure(
        sec,
        fig,
        "bode_inertance",
        "Bode magnitude of BA, DTD and SWS from road displacement for several "
        "inertances, against the conventional suspension",
        "theory §1.4",
        "li2019_car (c_e = 1500 N·s/m) with b = 0, half the preset's, the preset's 7.48 kg and 15 kg; "
        "dashed: li2019_car_passive. "
        "With b = 0 the EMD car is the same linear model as the passive one, so the two curves coincide. "
        "G(s) = C (sI − A)⁻¹ F + H from the state space, 0.1–100 Hz.",
        data,
    )


def _road_psd_figure(page: Page, sec: Section, S: dict) -> None:
    """Theory §2: the ISO 8608 road displacement PSDs, classes A–H at 36 and 108 km/h."""
    fr = np.unique(np.concatenate([np.geomspace(0.1, 100.0, S["psd_points"]), [N0 * 10.0, N0 * 30.0]]))
    fig, ax = new_figure(1, 2, figsize=(10, 3.8))
    cols = {"frequency_hz": fr}
    for k, u in enumerate((10.0, 30.0)):
        curves = {f"class {c}": iso8608_psd_temporal(fr, c, u) for c in ISO_CLASSES}
        plot_road_psd(fr, curves, ax=ax[0, k])
        ax[0, k].set_title(f"u = {u:g} m/s ({u * 3.6:g} km/h)")
        cols.update({f"G_d_class_{c}_{u:g}m_s": v for c, v in zip(ISO_CLASSES, curves.values())})
    page.figure(
        sec,
        fig,
        "iso8608_psd",
        "ISO 8608 road displacement PSDs, classes A–H at 36 and 108 km/h",
        "theory §2",
        "One-sided temporal PSD G_d(f) = G_d(n0)(n/n0)^−2 / u at f = n u, n0 = 0.1 cycles/m [m²/Hz].",
        pd.DataFrame(cols),
    )


def sine_section(page: Page, S: dict, tick) -> None:

    tick("study A: sine responses")
    cars = [QuarterCar.from_preset("li2019_car"), QuarterCar.from_preset("li2019_car_passive")]
    A = SINE_AMPLITUDE_M
    sec = Section("Study A — response to an 8 mm sine road: EMD against oil damper", "study-a-sine")
    dur, shown = S["sine_duration_s"], S["sine_shown_s"]
    outs = ("body_acceleration", "tire_deflection", "suspension_stroke")
    fig, ax = new_figure(3, 2, figsize=(11, 6.5), sharex="col")
    tabs, steady = [], []
    for col, fz in enumerate((2.0, 3.0)):
        sims = [simulate(c, Sine(A, fz), dur, 1000.0) for c in cars]
        plot_time_series(sims, outputs=outs, axes=ax[:, col], t_range=(dur - shown, dur))
        ax[0, col].set_title(f"{fz:g} Hz, {A * 1e3:g} mm")
        for c, s in zip(cars, sims):
            sel = s.time_s >= dur - shown - 1e-9
            d = s.to_dataframe().loc[sel, ["time_s", "road_m", *(column_name(o, OUTPUTS[o][0]) for o in outs)]]
            tabs.append(d.assign(suspension=c.label, frequency_hz=fz))
            h = harmonic_response(c.params, fz, A)
            for o, hv in zip(outs, (h.body_acceleration_peak, h.tire_deflection_amplitude_m, h.stroke_amplitude_m)):
                sim_amp = 0.5 * float(np.ptp(s[o][sel]))
                steady.append(
                    {
                        "suspension": c.label,
                        "frequency_hz": fz,
                        "output": o,
                        "simulated_amplitude": sim_amp,
                        "harmonic_amplitude": float(hv),
                        "relative_difference": sim_amp / float(hv) - 1.0,
                    }
                )
    page.figure(
        sec,
        fig,
        "sine_time_response",
        "Time histories of BA, DTD and SWS on an 8 mm sine road at 2 and 3 Hz",
        "theory §1.1, §2",
        f"li2019_car (EMD) and li2019_car_passive; exact first-order-hold simulation at 1 kHz "
        f"from rest, {dur:g} s, the last {shown:g} s shown (steady state).",
        pd.concat(tabs, ignore_index=True),
    )

    f = np.linspace(0.5, 5.0, S["harmonic_points"])
    hs = [harmonic_response(c.params, f, A) for c in cars]
    labels = [c.label for c in cars]
    fig, ax = new_figure(1, 3, figsize=(11, 3.6))
    plot_harmonic_sweep(hs, labels, "body_acceleration_peak", "BA amplitude [m/s²]", ax=ax[0, 0])
    plot_harmonic_sweep(hs, labels, "tire_deflection_amplitude_m", "DTD amplitude [m]", ax=ax[0, 1])
    plot_harmonic_sweep(hs, labels, "stroke_amplitude_m", "SWS amplitude [m]", ax=ax[0, 2])
    st = pd.DataFrame(steady)
    for k, o in enumerate(outs):
        for j, lab in enumerate(labels):
            pts = st[(st.output == o) & (st.suspension == lab)]
            ax[0, k].plot(
                pts.frequency_hz,
                pts.simulated_amplitude,
                "o",
                color=f"C{j}",
                mfc="none",
                label="time-domain steady state" if (k == 0 and j == 0) else None,
            )
    ax[0, 0].legend()
    data = pd.concat(
        [
            h.to_dataframe()[
                ["frequency_hz", "body_acceleration_peak_m_s2", "tire_deflection_amplitude_m", "stroke_amplitude_m"]
            ].assign(suspension=lab)
            for h, lab in zip(hs, labels)
        ],
        ignore_index=True,
    )
    page.figure(
        sec,
        fig,
        "sine_amplitude_frequency",
        "Amplitude–frequency curves of BA, DTD and SWS for an 8 mm sine, 0.5–5 Hz",
        "theory §1.4, §4",
        "Steady-state harmonic response; circles: half the peak-to-peak of the "
        "time histories at 2 and 3 Hz (the two must agree).",
        data,
    )
    page.table(
        sec,
        "sine_steady_state",
        "Steady-state amplitudes at 2 and 3 Hz: time domain against harmonic",
        "theory §1.1, §4",
        st,
    )
    for r in steady:
        if r["output"] == "body_acceleration":
            page.add(
                f"{r['suspension']}_ba_amplitude_{r['frequency_hz']:g}hz",
                r["harmonic_amplitude"],
                "m/s²",
                "theory §4",
                f"{r['suspension']}: BA amplitude, 8 mm sine at {r['frequency_hz']:g} Hz",
            )
    page.write(sec)


def electrical_section(page: Page, S: dict, fidelity: Literal["switched", "averaged"], tick) -> None:

    sec = Section(
        "Study A — electrical chain: PMSM on a resistor, harvesting on the rig, force loops", "study-a-electrical"
    )
    sec.paragraphs.append(
        "Preset <code>li2019_rig</code>: its PMSM, converter and battery values are assumed (theory §6 lost the "
        f"study's table; see the preset file). Harvesting-chain runs use the <b>{fidelity}</b> fidelity."
    )
    _resistive_load_figure(page, sec, S, tick)
    res = _rig_efficiency_figures(page, sec, S, fidelity, tick)
    _force_loop_figure(page, sec, res, fidelity)
    page.write(sec)


def _resistive_load_figure(page: Page, sec: Section, S: dict, tick) -> None:
    """Theory §3.1: the PMSM on a resistor, closed form against the switched simulation on the dynamometer."""
    # --- theory §3.1: closed form against the switched simulation on the dynamometer
    tick("study A: PMSM on a resistor (switched, dynamometer)")
    rig_el = electrical_parameters("li2019_rig")
    # as tests/test_harvesting.py: small L_s and C_in, ideal diodes, 50 kHz (the closed form neglects them)
    el = make_electrical({**rig_el.model_dump(), "L_s": 1e-4, "C_in": 1e-6, "V_f": 0.0, "R_d": 0.0, "f_pwm": 50e3})
    lead = QuarterCar.from_preset("li2019_rig").params.lead
    assert lead is not None  # the rig preset has its ball screw
    th = np.linspace(0.0, 2 * np.pi, 721)
    fig, ax = new_figure(figsize=(8, 4.2))
    a = ax[0, 0]
    rows, ratios = [], {}
    omega, dur = DYNO_SPEED_RAD_S, S["resistive_duration_s"]
    for k, R_L in enumerate(RESISTIVE_LOADS_OHM):
        c_closed = pmsm.resistive_load_damping(el.K_e, th, el.r_s, R_L)
        a.plot(th, c_closed, color=f"C{k}", lw=1.2, label=f"R_L = {R_L:g} Ω, closed form")
        rows.append(
            pd.DataFrame({"source": "closed_form", "R_L_ohm": R_L, "theta_e_rad": th, "c_em_nms_rad": c_closed})
        )
        ratios[R_L] = float(c_closed.min() / c_closed.max())
        r = simulate_harvester(
            None, el, ConstantSpeed(omega), FixedDuty(0.0), dur, lead=lead, substeps=20, resistive_load=R_L
        )
        s = r.signals
        sel = s["t_s"] > 0.5 * dur  # after the start-up transient
        th_mid = np.mod(el.p * (s["theta_m"][sel] + 0.5 * omega / el.f_pwm), 2 * np.pi)
        c_sim = -s["torque_act"][sel] / omega
        order = np.argsort(th_mid)
        a.plot(
            th_mid[order][::8],
            c_sim[order][::8],
            ".",
            ms=2.5,
            color=f"C{k}",
            label="switched simulation" if k == 0 else None,
        )
        rows.append(
            pd.DataFrame(
                {
                    "source": "switched_simulation",
                    "R_L_ohm": R_L,
                    "theta_e_rad": th_mid[order],
                    "c_em_nms_rad": c_sim[order],
                }
            )
        )
    a.set_xlabel("rotor electrical angle θ [rad]")
    a.set_ylabel("rotary damping c_em [N·m·s/rad]")
    g2 = (2 * np.pi / lead) ** 2
    sa = a.secondary_yaxis("right", functions=(lambda c: c * g2, lambda c: c / g2))
    sa.set_ylabel("linear equivalent c_em (2π/l)² [N·s/m]")
    a.legend(ncol=2, fontsize=7)
    page.figure(
        sec,
        fig,
        "pmsm_resistive_damping",
        "Position-dependent damping of the PMSM on a resistive load",
        "theory §3.1",
        f"Lines: c_em = 3 K_e² sin²(θ + π/3 − kπ/3) / (2 r_s + R_L) (K_e = {el.K_e:g} V·s/rad, "
        f"r_s = {el.r_s:g} Ω, p = {el.p}); dots: the switched chain with the bridge on R_L, rotor driven at "
        f"{omega:g} rad/s on the dynamometer (L_s = 0.1 mH, C_in = 1 µF, ideal diodes, 50 kHz; the averaged "
        "fidelity has no resistive load, so this figure always uses the switched one). The damping ripples "
        "between 3/4 and 1 of its peak; near the sector edges the simulation departs from the closed form (commutation "
        "overlap through L_s, the Δc_em term).",
        pd.concat(rows, ignore_index=True),
    )
    page.add(
        "resistive_load_ripple_ratio_closed_form",
        ratios[RESISTIVE_LOADS_OHM[0]],
        "1",
        "theory §3.1",
        "PMSM on a resistor: min/max of c_em over θ (closed form)",
    )


def _rig_efficiency_figures(page: Page, sec: Section, S: dict, fidelity: Literal["switched", "averaged"], tick):
    """Theory §3.4 / §6: the rig's signals at 2 Hz and its efficiency table beside the measured one.

    Returns the :func:`run_rig_efficiency` result, whose loops the force-loop figure shows.
    """
    # --- theory §3.4 / §6: the rig
    tick(f"study A: rig efficiency table and loops ({fidelity})")
    res = run_rig_efficiency("li2019_rig", fidelity=fidelity, duration_s=S["rig_duration_s"])
    run = res.runs["power_2hz"]
    fig, ax = new_figure(4, 1, figsize=(9, 8.5), sharex=True)
    plot_harvest(run, axes=ax[:, 0], t_range=(run.window_s[0], run.window_s[1]))
    m = run.window_mask()
    cols = [
        "time_s",
        "omega_rad_s",
        "torque_ref_nm",
        "torque_meas_nm",
        "p_gen_w",
        "p_out_w",
        "v_out_v",
        "i_bat_a",
        "duty",
        "v_dc_v",
    ]
    page.figure(
        sec,
        fig,
        "rig_harvest_signals_2hz",
        "Motor speed and torque, input and output power, battery voltage and current at 8 mm / 2 Hz on the rig",
        "theory §3.4",
        f"li2019_rig, constant reference damping 1000 N·s/m, {fidelity} fidelity, one record per PWM period "
        f"(switched) or per ms (averaged), over the averaging window {run.window_s[0]:.3g}–{run.window_s[1]:.3g} s. "
        "P_M = −T_act ω (generator), output u_bat i_bat.",
        run.to_dataframe().loc[m, cols].reset_index(drop=True),
    )
    p = res.power
    fig, ax = new_figure(1, 2, figsize=(10, 3.6))
    res.plot_power(ax[0])
    page.figure(
        sec,
        fig,
        "rig_efficiency",
        "Rig input and output power and DC/DC efficiency, simulated beside measured",
        "theory §3.4, §6",
        f"8 mm sine, reference damping 1000 N·s/m, {S['rig_duration_s']:g} s per "
        "point, means over whole periods in the second half; the measured values are theory §6's table. "
        + rig_gap_text(p),
        p,
    )
    sec.paragraphs.append(html.escape(rig_gap_text(p)))
    page.table(sec, "rig_power", "Rig efficiency table: simulated beside measured", "theory §3.4, §6", p)
    for r in p.itertuples():
        fz = f"{r.frequency_hz:g}"
        page.add(f"rig_power_in_w_{fz}hz", r.power_in_w, "W", "theory §6", f"rig P_in_ave at {fz} Hz (simulated)")
        page.add(f"rig_power_out_w_{fz}hz", r.power_out_w, "W", "theory §6", f"rig P_out_ave at {fz} Hz (simulated)")
        page.add(
            f"rig_efficiency_dcdc_{r.frequency_hz:g}hz",
            r.efficiency_dcdc,
            "1",
            "theory §3.4",
            f"rig η_DC/DC at {r.frequency_hz:g} Hz (simulated; measured {r.measured_efficiency_dcdc:.3f})",
        )
    return res


def _force_loop_figure(page: Page, sec: Section, res, fidelity: Literal["switched", "averaged"]) -> None:
    """Theory §3.5: the 3 Hz loops of the oil damper (linear c_s of li2019_car_passive) and of the EMD on the rig."""
    # --- theory §3.5: loops, oil damper (linear c_s of li2019_car_passive) and the EMD on the rig
    passive = QuarterCar.from_preset("li2019_car_passive")
    amps = list(res.loops.amplitude_m)
    oil = [damper_loop(passive.damping, passive.params.inertance, 3.0, float(A), label="oil damper") for A in amps]
    fig, ax = new_figure(1, 2, figsize=(12, 5.0))
    plot_force_loops(oil, ax=ax[0, 0])
    ax[0, 0].legend(  # below the axes: never on a loop, and the two panels keep their width
        handles=ax[0, 0].get_legend().legend_handles,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.16),
        ncol=2,
        fontsize=8,
    )
    ax[0, 0].set_title(
        f"oil damper, li2019_car_passive\nc_s = {passive.damping:g} N·s/m (prescribed stroke)", fontsize=9
    )
    data = [lp.to_dataframe().assign(damper="oil", amplitude_m=lp.amplitude_m) for lp in oil]
    res.plot_loops(ax[0, 1])
    data.append(res.loop_signals().assign(damper="emd"))
    ax[0, 1].legend(loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=1, fontsize=8)
    ax[0, 1].set_title(f"EMD on li2019_rig\nreference 1000 N·s/m ({fidelity})", fontsize=9)
    page.figure(
        sec,
        fig,
        "force_loops",
        "Force–displacement loops at 3 Hz, oil damper and EMD, with their equivalent damping",
        "theory §3.5",
        "c_eq = ΔW / (π ω A²). Left: the passive car's linear oil damper under a "
        "prescribed sine stroke of 3/4/5 mm (its c_eq is c_s exactly). Right: the EMD force b(ẍ_u − ẍ_s) − Q "
        "against stroke from the rig's harvesting chain on a 3/4/5 mm road sine (the inerter tilts the loop, "
        "adds no area). Note the oil damper modelled is the car's 1500 N·s/m, not the rig's 1000 N·s/m "
        "reference that the measured oil-damper loops used.",
        pd.concat(data, ignore_index=True),
    )
    loops = res.loops.rename(columns={"linear_oil_damper": "rig_reference_damping"})
    loops.insert(1, "simulated_oil_damper_li2019_car_passive", [lp.equivalent_damping for lp in oil])
    page.table(
        sec,
        "loop_damping",
        "Equivalent damping from the 3 Hz loops: simulated beside measured [N·s/m]",
        "theory §3.5, §6",
        loops,
    )
    for r in loops.itertuples():
        page.add(
            f"loop_c_eq_emd_{r.amplitude_m * 1e3:g}mm",
            r.simulated_emd,
            "N·s/m",
            "theory §3.5",
            f"EMD c_eq from the 3 Hz loop, {r.amplitude_m * 1e3:g} mm (simulated; measured {r.measured_emd:g})",
        )
