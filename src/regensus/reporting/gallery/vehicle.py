"""The whole vehicle's part of the gallery: modes, body responses, harvest per corner and comfort (theory §9).

Every number comes from the Python API on the presets ``generic_sedan_emd`` (study A's
ball-screw EMD at each corner of a generic sedan) and ``generic_sedan`` (the same car with
passive dampers): :func:`~regensus.analysis.vehicle.vehicle_modes`,
:func:`~regensus.analysis.vehicle.vehicle_frequency_response` and
:func:`~regensus.analysis.vehicle.vehicle_random_road_statistics`; nothing is read from the
vehicle report's files.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from regensus.analysis.vehicle import vehicle_frequency_response, vehicle_modes, vehicle_random_road_statistics
from regensus.mechanics.vehicle import Vehicle
from regensus.plotting import new_figure
from regensus.reporting.page import Page, Section

#: the figures the section writes, in order (the gallery's progress bar counts them up front)
VEHICLE_FIGURES = ("vehicle_modes", "vehicle_body_response", "vehicle_corner_power", "vehicle_comfort")
#: the car studied and the passive car it is compared with (vehicle presets, theory §9.5)
VEHICLE_PRESET = "generic_sedan_emd"
BASELINE_PRESET = "generic_sedan"
#: ISO 8608 classes and speeds [m/s] of the harvest figure (36, 72, 108 km/h)
VEHICLE_CLASSES = ("A", "B", "C", "D")
VEHICLE_SPEEDS_M_S = (10.0, 20.0, 30.0)
#: left/right track coherence of every random-road figure (theory §9.2)
VEHICLE_TRACKS = "isotropic"
#: ISO 2631-1:1997 Annex C.2.3 comfort reactions: (lower bound [m/s²], reaction), drawn on the comfort figure
COMFORT_REACTIONS = (
    (0.315, "a little uncomfortable"),
    (0.5, "fairly uncomfortable"),
    (0.8, "uncomfortable"),
    (1.25, "very uncomfortable"),
    (2.0, "extremely uncomfortable"),
)
#: body responses of the frequency-response figure: (output, road inputs in phase, title, unit per m of road)
BODY_PANELS = (
    ("heave_acceleration", ("fl", "fr", "rl", "rr"), "heave acceleration, all four wheels in phase", "(m/s²)/m"),
    ("pitch_acceleration", ("fl", "fr"), "pitch acceleration, front wheels in phase", "(rad/s²)/m"),
    ("roll_acceleration", ("fl", "rl"), "roll acceleration, left wheels in phase", "(rad/s²)/m"),
)
#: the body mode marked in each panel of the frequency-response figure
_PANEL_MODE = {"heave_acceleration": "heave", "pitch_acceleration": "pitch", "roll_acceleration": "roll"}
_CORNER_COLOURS = {"fl": "C0", "fr": "C1", "rl": "C2", "rr": "C3"}


def run_settings(quick: bool) -> dict:
    """Grid sizes of the vehicle section: the default run, or the thinned ``quick`` one."""
    if quick:
        return dict(vehicle_response_points=150, vehicle_psd_points=801, vehicle_comfort_speeds=6)
    return dict(vehicle_response_points=400, vehicle_psd_points=4001, vehicle_comfort_speeds=15)


def vehicle_section(page: Page, S: dict, tick) -> None:
    """The full car: named modes, body responses, per-corner harvest on classes A–D, comfort (theory §9)."""
    tick("vehicle: modes and body responses")
    car = Vehicle.from_preset(VEHICLE_PRESET)
    base = Vehicle.from_preset(BASELINE_PRESET)
    p = car.params
    sec = Section("Whole vehicle — full car (7 DOF) with an EMD at each corner: modes, responses, harvest", "vehicle")
    sec.paragraphs.append(
        f"Preset <code>{VEHICLE_PRESET}</code> (assumed generic sedan, theory §9.5): m_s = {p.m_s:g} kg, "
        f"I_y = {p.I_y:g} kg·m², I_x = {p.I_x:g} kg·m², l_f = {p.l_f:g} m, l_r = {p.l_r:g} m, tracks "
        f"{p.w_f:g} / {p.w_r:g} m; study A's ball-screw EMD at each corner (c_e = {p.corner('f').c_e:g} / "
        f"{p.corner('r').c_e:g} N·s/m front / rear, inertance b = {p.corner('f').inertance:.2f} kg, no oil damper). "
        f"Compared with <code>{BASELINE_PRESET}</code>, the same car with passive dampers of the same damping. "
        "Random roads: ISO 8608, two tracks with the isotropic left/right coherence and the wheelbase delay, "
        "exact spectral statistics (no sampling noise)."
    )
    modes = vehicle_modes(car)
    _modes_figure(page, sec, car, modes)
    _response_figure(page, sec, car, modes, S)
    tick("vehicle: harvest per corner, comfort")
    _corner_power_figure(page, sec, car, S)
    _comfort_figure(page, sec, car, base, S)
    page.write(sec)


def _modes_figure(page: Page, sec: Section, car: Vehicle, modes) -> None:
    names = [n.replace("_", " ") for n in modes.mode_names]
    x = np.arange(len(names))
    fig, ax = new_figure(1, 2, figsize=(11, 3.8))
    ax[0, 0].bar(x - 0.2, modes.natural_frequencies_hz, 0.4, label="undamped natural frequency")
    ax[0, 0].bar(x + 0.2, modes.damped_frequencies_hz, 0.4, label="damped frequency")
    for k, fn in enumerate(modes.natural_frequencies_hz):
        ax[0, 0].annotate(
            f"{fn:.2f}", (k - 0.2, fn), xytext=(0, 2), textcoords="offset points", ha="center", fontsize=7
        )
    ax[0, 0].set_ylabel("frequency [Hz]")
    ax[0, 0].legend(loc="upper left", fontsize=8)
    ax[0, 1].bar(x, modes.damping_ratios, 0.6, color="C2")
    ax[0, 1].set_ylabel("damping ratio ζ [-]")
    for a in ax[0]:
        a.set_xticks(x, names, rotation=30, ha="right")
    df = modes.to_dataframe()
    page.figure(
        sec,
        fig,
        "vehicle_modes",
        f"Named modes of the full car {car.label}: frequencies and damping ratios",
        "theory §9.1",
        "Undamped natural frequencies from K φ = ω² M φ (the EMD's inertance in M); damped frequencies and damping "
        "ratios of the eigenvalues of A paired with each mode. Each mode is named by where its kinetic energy is: "
        "body heave, pitch, roll; wheel hop (an axle's wheels in phase) and axle tramp (in anti-phase).",
        df,
    )
    cols = ["mode", "natural_frequency_hz", "damped_frequency_hz", "damping_ratio"]  # the shapes: in the CSV
    page.table(sec, "vehicle_modes", f"Named modes of {car.label}", "theory §9.1", df[cols])
    for name, fn in zip(modes.mode_names, modes.natural_frequencies_hz, strict=True):
        if name in ("heave", "pitch", "roll"):
            page.add(f"vehicle_{name}_frequency_hz", fn, "Hz", "theory §9.1", f"{car.label}: {name} mode, undamped")


def _response_figure(page: Page, sec: Section, car: Vehicle, modes, S: dict) -> None:
    f = np.geomspace(0.3, 30.0, S["vehicle_response_points"])
    fr = vehicle_frequency_response(car, f)
    fig, ax = new_figure(1, len(BODY_PANELS), figsize=(12, 3.8))
    frames = []
    for a, (out, inputs, title, unit) in zip(ax[0], BODY_PANELS, strict=True):
        h = sum(fr[out, c] for c in inputs)
        mag = np.abs(h)
        a.loglog(f, mag)
        fn = float(modes.natural_frequencies_hz[list(modes.mode_names).index(_PANEL_MODE[out])])
        a.axvline(fn, color="0.4", ls=":", lw=0.8)
        a.annotate(f"{_PANEL_MODE[out]} {fn:.2f} Hz", (fn, mag.max()), xytext=(4, -10), textcoords="offset points")
        a.set_title(title, fontsize=9)
        a.set_xlabel("frequency [Hz]")
        a.set_ylabel(f"|response| [{unit}]")
        frames.append(
            pd.DataFrame(
                {
                    "frequency_hz": f,
                    "output": out,
                    "inputs": "+".join(inputs),
                    "magnitude": mag,
                    "phase_deg": np.degrees(np.angle(h)),
                }
            )
        )
    page.figure(
        sec,
        fig,
        "vehicle_body_response",
        f"Body heave, pitch and roll acceleration of {car.label} per metre of road",
        "theory §9.1",
        "H(jω) = (C (jωI − A)⁻¹ B + D) [I; jωI] with the road displacement and velocity under each corner; each "
        "panel is the sum of the responses to the named wheels' roads moving together (the others flat), so it "
        "excites mainly one body mode (dotted: its undamped natural frequency). Pitch and roll in rad/s² per m of road.",
        pd.concat(frames, ignore_index=True),
    )


def _corner_power_figure(page: Page, sec: Section, car: Vehicle, S: dict) -> None:
    rows = []
    for cls in VEHICLE_CLASSES:
        for u in VEHICLE_SPEEDS_M_S:
            st = vehicle_random_road_statistics(car, cls, u, VEHICLE_TRACKS, n_points=S["vehicle_psd_points"])
            rows += [
                {
                    "road_class": cls,
                    "speed_m_s": u,
                    "speed_km_h": u * 3.6,
                    "corner": c,
                    "power_motor_w": v["power_motor_w"],
                    "total_power_motor_w": st.power_motor_w,
                }
                for c, v in st.corners.items()
            ]
    df = pd.DataFrame(rows)
    fig, ax = new_figure(1, len(VEHICLE_CLASSES), figsize=(12, 3.8))
    for a, cls in zip(ax[0], VEHICLE_CLASSES, strict=True):
        sub = df[df.road_class == cls]
        x = np.arange(len(VEHICLE_SPEEDS_M_S))
        bottom = np.zeros(x.size)
        for c, colour in _CORNER_COLOURS.items():
            pc = sub[sub.corner == c].set_index("speed_m_s").loc[list(VEHICLE_SPEEDS_M_S), "power_motor_w"].to_numpy()
            a.bar(x, pc, 0.6, bottom=bottom, color=colour, label=c)
            bottom += pc
        for k, tot in enumerate(bottom):
            a.annotate(f"{tot:.1f} W", (k, tot), xytext=(0, 2), textcoords="offset points", ha="center", fontsize=7)
        a.set_ylim(0, 1.15 * bottom.max())
        a.set_xticks(x, [f"{u * 3.6:.0f}" for u in VEHICLE_SPEEDS_M_S])
        a.set_title(f"ISO 8608 class {cls}", fontsize=9)
        a.set_xlabel("speed [km/h]")
        a.set_ylabel("mean harvested power [W]")
    ax[0, 0].legend(title="corner", fontsize=7, loc="upper left")
    page.figure(
        sec,
        fig,
        "vehicle_corner_power",
        f"Harvested power per corner of {car.label} on ISO 8608 classes A–D at 36, 72 and 108 km/h",
        "theory §9.2",
        "Mean power into the EM damping c_e of each corner, c_e σ²_ṡ, stacked; the number on each bar is the whole "
        "car's. σ²_ṡ = ∫ (H S_u Hᴴ) df over the ISO band with the corners' cross-spectral matrix S_u (isotropic "
        "left/right coherence, the rear wheels delayed by the wheelbase / speed). The power scales with G_d(n0) "
        "(×4 per class) and about linearly with speed.",
        df,
    )
    tab = df.pivot_table(index=["road_class", "speed_km_h"], columns="corner", values="power_motor_w").reset_index()
    tab.columns = [c if c in ("road_class", "speed_km_h") else f"power_motor_w_{c}" for c in tab.columns]
    tab["total_power_motor_w"] = tab[[f"power_motor_w_{c}" for c in car.corners]].sum(axis=1)
    page.table(sec, "vehicle_harvest", f"Harvested power per corner of {car.label} [W]", "theory §9.2", tab)
    for u in VEHICLE_SPEEDS_M_S:
        total = float(
            df[(df.road_class == "C") & (df.speed_m_s == u) & (df.corner == "fl")]["total_power_motor_w"].iloc[0]
        )
        page.add(
            f"vehicle_power_motor_w_C_{u * 3.6:.0f}kmh",
            total,
            "W",
            "theory §9.2",
            f"{car.label}: harvested power, whole car, class C at {u * 3.6:.0f} km/h",
        )


def _comfort_figure(page: Page, sec: Section, car: Vehicle, base: Vehicle, S: dict) -> None:
    speeds = np.linspace(5.0, 35.0, S["vehicle_comfort_speeds"])
    rows = []
    for v, passive in ((car, False), (base, True)):
        for cls in VEHICLE_CLASSES:
            for u in speeds:
                st = vehicle_random_road_statistics(v, cls, float(u), VEHICLE_TRACKS, n_points=S["vehicle_psd_points"])
                rows.append(
                    {
                        "design": v.label,
                        "passive": passive,
                        "road_class": cls,
                        "speed_m_s": float(u),
                        "speed_km_h": float(u) * 3.6,
                        "wk_rms_m_s2": st.body_acceleration_wk_rms,
                        "heave_acceleration_rms_m_s2": st.rms["heave_acceleration"],
                    }
                )
    df = pd.DataFrame(rows)
    fig, ax = new_figure(figsize=(9, 4.6))
    a = ax[0, 0]
    for k, cls in enumerate(VEHICLE_CLASSES):
        for v, ls in ((car, "-"), (base, "--")):
            s = df[(df.design == v.label) & (df.road_class == cls)]
            a.plot(
                s.speed_km_h,
                s.wk_rms_m_s2,
                linestyle=ls,
                marker="o" if ls == "-" else "s",
                mfc="none" if ls == "--" else None,
                ms=3,
                color=f"C{k}",
                label=f"{v.label}, class {cls}",
            )
    a.set_yscale("log")
    lo, hi = a.get_ylim()
    shown = [(b, r) for b, r in COMFORT_REACTIONS if lo < b < hi]
    for bound, _ in shown:
        a.axhline(bound, color="0.6", lw=0.6, ls=":")
    reactions = a.secondary_yaxis("right")  # the comfort reactions as labels outside the plot
    reactions.set_yticks([b for b, _ in shown], [f"{b:g}: {r}" for b, r in shown], fontsize=7, color="0.35")
    reactions.minorticks_off()
    a.set_xlabel("speed [km/h]")
    a.set_ylabel("Wk-weighted RMS body acceleration a_w [m/s²]")
    a.legend(fontsize=7, ncols=2, loc="lower right", handlelength=3.5)  # long enough to show the dashes
    page.figure(
        sec,
        fig,
        "vehicle_comfort",
        f"Comfort: Wk-weighted RMS body acceleration against speed, {car.label} and {base.label}",
        "theory §9.4",
        "a_w² = ∫ |W_k(f)|² h S_u hᴴ df at a seat at the centre of gravity (h = H_z), ISO 2631-1 Wk weighting, "
        "classes A–D, isotropic tracks. Solid: the EMD car; dashed: the passive car (same damping, no inertance). "
        "Dotted: the lower bounds of ISO 2631-1:1997 Annex C's comfort reactions (a guide for public transport).",
        df,
    )
