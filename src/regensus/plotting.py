"""Figures with one consistent style: labelled axes with units, legends, log axes for spectra.

Every function takes result objects and optional matplotlib axes, and returns the axes.
Figures are built with the object-oriented API (no pyplot state), so they work headless.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from regensus.quantities import QUARTER_CAR_OUTPUTS as OUTPUTS

#: default figure size [in]
FIGSIZE: tuple[float, float] = (7.0, 4.2)
STYLE: dict[str, Any] = {
    "figure.figsize": FIGSIZE,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "axes.titlesize": 10,
    "axes.labelsize": 9,
    "legend.fontsize": 8,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
}

_TF_UNITS = {
    "body_acceleration": "|BA / x_g| [1/s²]",
    "tire_deflection": "|DTD / x_g| [-]",
    "suspension_stroke": "|SWS / x_g| [-]",
    "tire_load": "|F_t / x_g| [N/m]",
    "damper_force": "|F / x_g| [N/m]",
}


def new_figure(nrows: int = 1, ncols: int = 1, figsize=None, **kw):
    """A matplotlib Figure (not registered with pyplot) and its axes, in the regensus style."""
    import matplotlib

    with matplotlib.rc_context(STYLE):  # type: ignore[arg-type]  # stubs want literal rc keys
        fig = Figure(figsize=figsize or FIGSIZE, layout="constrained")
        axes = fig.subplots(nrows, ncols, squeeze=False, **kw)
    return fig, axes


def flat_axes(axes, n, ncols=None) -> list:
    """A flat list of ``n`` axes: ``axes`` raveled if given, else a new figure's grid.

    A new figure has ``ncols`` columns (default ``min(n, 3)``), and its unused
    cells are hidden.
    """
    if axes is not None:
        return list(np.ravel(axes))
    ncols = ncols or min(n, 3)
    nrows = int(np.ceil(n / ncols))
    fig, ax = new_figure(nrows, ncols, figsize=(3.4 * ncols, 2.9 * nrows))
    flat = list(ax.ravel())
    for extra in flat[n:]:
        extra.set_visible(False)
    return flat[:n]


def plot_frequency_responses(responses: Sequence, outputs=None, axes=None, **line_kw):
    """Bode magnitude (log–log) of several :class:`FrequencyResponse` side by side, one axis per output."""
    names = list(outputs or responses[0].outputs)
    axs = flat_axes(axes, len(names))
    for r in responses:
        for ax, name in zip(axs, names):
            ax.loglog(r.frequency_hz, np.abs(r[name]), label=r.label or None, **line_kw)
    for ax, name in zip(axs, names):
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(_TF_UNITS.get(name, name))
        ax.set_title(OUTPUTS[name][1].split(" = ")[0] if name in OUTPUTS else name)
    if any(r.label for r in responses):
        axs[0].legend()
    return axs


def plot_inertance_sweep(sweep, ax=None, mark_kg: float | None = None):
    """Natural frequencies against inertance (theory §1.3), log frequency axis with 1–2–5 ticks.

    The limits enclose both modes with a margin, so the lowest mode never sits below the first tick.
    ``mark_kg`` [kg], when given, draws a vertical line there and labels both modes' frequencies.
    """
    from matplotlib.ticker import FixedLocator, NullFormatter, NullLocator

    ax = ax or flat_axes(None, 1)[0]
    b = np.asarray(sweep.inertance_kg, dtype=float)
    fn = np.asarray(sweep.natural_frequencies_hz, dtype=float)
    ax.plot(b, fn[:, 0], label="body mode")
    ax.plot(b, fn[:, 1], label="wheel-hop mode")
    ax.set_xlabel("inertance b [kg]")
    ax.set_ylabel("natural frequency [Hz]")
    ax.set_yscale("log")
    lo, hi = float(np.min(fn[:, :2])) / 1.5, float(np.max(fn[:, :2])) * 1.5
    ax.set_ylim(lo, hi)
    decades = range(int(np.floor(np.log10(lo))), int(np.ceil(np.log10(hi))) + 1)
    ticks = [m * 10.0**d for d in decades for m in (1.0, 2.0, 5.0) if lo <= m * 10.0**d <= hi]
    ax.yaxis.set_major_locator(FixedLocator(ticks))
    ax.set_yticklabels([f"{t:g}" for t in ticks])
    ax.yaxis.set_minor_locator(NullLocator())
    ax.yaxis.set_minor_formatter(NullFormatter())
    if mark_kg is not None:
        ax.axvline(mark_kg, color="0.4", ls=":", lw=0.8)
        for k in range(2):
            f = float(np.interp(mark_kg, b, fn[:, k]))
            ax.plot([mark_kg], [f], "o", color=f"C{k}", ms=4)
            ax.annotate(
                f"{f:.3g} Hz at b = {mark_kg:.3g} kg",
                (mark_kg, f),
                xytext=(6, 6),
                textcoords="offset points",
                fontsize=8,
                color=f"C{k}",
            )
    ax.legend(loc="center right")
    return ax


_LINESTYLES = ("-", "--", ":", "-.")


def plot_force_loops(loops: Sequence, ax=None, **kw):
    """Force–displacement loops (theory §3.5), stroke in mm.

    Colour keys the amplitude and line style the damper (its label); the legend lists each
    amplitude once and each damper once with its c_eq (a range when the amplitudes differ),
    outside the axes so it never covers a loop.
    """
    from matplotlib.lines import Line2D

    ax = ax or flat_axes(None, 1)[0]
    amps = sorted({round(float(lp.amplitude_m), 12) for lp in loops})
    labels = list(dict.fromkeys(lp.label for lp in loops))
    for lp in loops:
        x = np.append(lp.stroke_m, lp.stroke_m[:1]) * 1e3
        F = np.append(lp.force_n, lp.force_n[:1])
        style = dict(color=f"C{amps.index(round(float(lp.amplitude_m), 12)) % 10}")
        style["ls"] = _LINESTYLES[labels.index(lp.label) % len(_LINESTYLES)]
        ax.plot(x, F, **{**style, **kw})
    handles = []
    for j, lab in enumerate(labels):
        c = [float(lp.equivalent_damping) for lp in loops if lp.label == lab]
        ceq = f"{min(c):.0f}" if f"{min(c):.0f}" == f"{max(c):.0f}" else f"{min(c):.0f}–{max(c):.0f}"
        name = f"{lab}: c_eq = {ceq} N·s/m" if lab else f"c_eq = {ceq} N·s/m"
        handles.append(Line2D([], [], color="0.2", ls=_LINESTYLES[j % len(_LINESTYLES)], label=name))
    handles += [Line2D([], [], color=f"C{k % 10}", label=f"amplitude {a * 1e3:g} mm") for k, a in enumerate(amps)]
    ax.set_xlabel("stroke [mm]")
    ax.set_ylabel("damper force [N]")
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    return ax


#: time-series signal → (axis label, factor from the SI signal to the plotted unit)
_TS_LABELS: dict[str, tuple[str, float]] = {
    "road": ("road input x_g [mm]", 1e3),
    "body_acceleration": ("BA [m/s²]", 1.0),
    "tire_deflection": ("DTD [mm]", 1e3),
    "suspension_stroke": ("stroke SWS [mm]", 1e3),
    "tire_load": ("tire load [N]", 1.0),
    "damper_force": ("damper force [N]", 1.0),
    "power_motor_w": ("harvested power (c_e) [W]", 1.0),
    "power_damper": ("damper power [W]", 1.0),
}


def _signal(r, name: str) -> np.ndarray:
    if name == "road":
        return np.asarray(r.road_m)
    if name == "power_damper":  # power absorbed by c_s + c_e: harvested by the EMD, heat in an oil damper
        return (r.c_s + r.c_e) * (r.states[:, 3] - r.states[:, 1]) ** 2
    return np.asarray(r[name])


def plot_time_series(
    results: Sequence,
    outputs=("body_acceleration", "tire_deflection", "suspension_stroke"),
    axes=None,
    t_range=None,
    figure_legend: bool = False,
):
    """Time histories of several :class:`SimulationResult` (stacked axes, shared time).

    Each result has its own colour and line style (legend on the first axis). ``outputs`` are
    signal names of the result, ``"road"`` (the road input) or ``"power_damper"`` (power into
    c_s + c_e). Lengths are plotted in mm, the rest in SI units; ``t_range`` = (start, end) [s].
    ``figure_legend`` puts the legend above the axes (outside them) instead of on the first one.
    """
    axs = flat_axes(axes, len(outputs), ncols=1)
    for j, r in enumerate(results):
        sel = slice(None)
        if t_range is not None:
            sel = (r.time_s >= t_range[0]) & (r.time_s <= t_range[1])
        style = dict(color=f"C{j % 10}", ls=_LINESTYLES[j % len(_LINESTYLES)], lw=0.9 if j == 0 else 1.1)
        for ax, name in zip(axs, outputs):
            if name == "road" and j > 0:
                continue  # one road for all
            scale = _TS_LABELS.get(name, (name, 1.0))[1]
            lab = "road" if name == "road" else (r.label or None)
            ax.plot(
                r.time_s[sel],
                _signal(r, name)[sel] * scale,
                label=lab,
                **(style if name != "road" else {"color": "0.3", "lw": 0.9}),
            )
    for ax, name in zip(axs, outputs):
        ax.set_ylabel(_TS_LABELS.get(name, (name, 1.0))[0])
    axs[-1].set_xlabel("time [s]")
    first = next((ax for ax, name in zip(axs, outputs) if name != "road"), None)
    if first is not None and any(r.label for r in results):
        if figure_legend:
            h, lab = first.get_legend_handles_labels()
            first.figure.legend(h, lab, loc="outside upper center", ncol=len(results))
        else:
            first.legend(loc="upper right", ncol=len(results))
    return axs


#: PSD signal → (axis label, factor from SI)
_PSD_LABELS: dict[str, tuple[str, float]] = {
    "road": ("road x_g PSD [m²/Hz]", 1.0),
    "body_acceleration": ("BA PSD [(m/s²)²/Hz]", 1.0),
    "tire_deflection": ("DTD PSD [m²/Hz]", 1.0),
    "suspension_stroke": ("SWS PSD [m²/Hz]", 1.0),
    "tire_load": ("tire load PSD [N²/Hz]", 1.0),
    "damper_force": ("damper force PSD [N²/Hz]", 1.0),
}


def welch_psd(r, name: str, segment_s: float = 4.0):
    """One-sided Welch PSD of a result's signal (Hann, 50 % overlap, ``segment_s`` [s] segments, mean removed).

    Returns (frequency [Hz], PSD [unit²/Hz]) without the 0 Hz bin.
    """
    from scipy.signal import welch

    t = np.asarray(r.time_s)
    fs = 1.0 / float(np.median(np.diff(t)))
    y = _signal(r, name)
    nper = int(min(len(y), max(16, round(segment_s * fs))))
    f, G = welch(y, fs=fs, nperseg=nper, detrend="constant")
    return f[1:], G[1:]


def plot_output_psds(
    results: Sequence,
    outputs=("body_acceleration", "suspension_stroke", "tire_load"),
    axes=None,
    road_psd=None,
    theory: dict | None = None,
    f_range=(0.2, 50.0),
    segment_s: float = 4.0,
):
    """Welch PSDs of the road input and of outputs of several :class:`SimulationResult`, log–log.

    The first axis shows the road input's PSD (estimate from the first result, and ``road_psd``
    = (f [Hz], G_d [m²/Hz]), the road model's PSD, dashed); the others show each output per result
    in that result's colour and line style, with ``theory[(label, output)]`` = (f, |H|² G_d)
    drawn thin where given. ``f_range`` [Hz] limits the x axis.
    """
    names = ["road", *outputs]
    axs = flat_axes(axes, len(names))
    f, G = welch_psd(results[0], "road", segment_s)
    axs[0].loglog(f, G, color="0.3", lw=0.9, label="road input, Welch estimate")
    f_hi = float(f_range[1])
    if road_psd is not None:
        axs[0].loglog(road_psd[0], road_psd[1], color="k", ls="--", lw=1.0, label="road model PSD")
        # the synthesised road is band-limited: stop the axes where its estimate falls below 1 % of the model
        model = np.interp(np.log(f), np.log(road_psd[0]), road_psd[1])
        inside = (f >= f_range[0]) & (G >= 0.01 * model)
        if np.any(inside):
            f_hi = min(f_hi, 0.95 * float(f[inside][-1]))
    for j, r in enumerate(results):
        style = dict(color=f"C{j % 10}", ls=_LINESTYLES[j % len(_LINESTYLES)])
        for ax, name in zip(axs[1:], outputs):
            f, G = welch_psd(r, name, segment_s)
            ax.loglog(f, G, lw=1.0, label=r.label or None, **style)
            if theory and (r.label, name) in theory:
                ft, Gt = theory[(r.label, name)]
                ax.loglog(
                    ft, Gt, color=style["color"], lw=0.6, alpha=0.7, label=f"{r.label}: |H|² G_d" if r.label else None
                )
    for ax, name in zip(axs, names):
        ax.set_xlim(f_range[0], f_hi)
        ax.autoscale(axis="y")
        parts = []
        for ln in ax.get_lines():
            x, y = np.asarray(ln.get_xdata(), dtype=float), np.asarray(ln.get_ydata(), dtype=float)
            y = y[(x >= f_range[0]) & (x <= f_hi)]
            parts.append(y[y > 0])
        ys = np.concatenate(parts) if parts else np.array([])
        if ys.size:
            ax.set_ylim(float(ys.min()) / 2, float(ys.max()) * 2)
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(_PSD_LABELS.get(name, (f"{name} PSD", 1.0))[0])
        ax.legend(loc="lower left", fontsize=7)
    return axs


def plot_harmonic_sweep(results: Sequence, labels: Sequence[str], quantity: str, ylabel: str, ax=None, logy=False):
    """A harmonic quantity against frequency for several designs."""
    ax = ax or flat_axes(None, 1)[0]
    for r, lab in zip(results, labels):
        ax.plot(np.ravel(r.frequency_hz), np.ravel(getattr(r, quantity)), label=lab)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(ylabel)
    if logy:
        ax.set_yscale("log")
    ax.legend()
    return ax


def plot_road_psd(frequency_hz, psd_by_label: dict, ax=None, estimates: dict | None = None):
    """Road displacement PSDs [m²/Hz] on log–log axes."""
    ax = ax or flat_axes(None, 1)[0]
    for lab, G in psd_by_label.items():
        ax.loglog(frequency_hz, G, label=lab)
    for lab, (f, G) in (estimates or {}).items():
        ax.loglog(f, G, lw=0.6, alpha=0.7, label=lab)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("G_d(f) [m²/Hz]")
    ax.legend(ncol=2)
    return ax


def save_figure(fig, path_stem) -> dict:
    """Write ``<stem>.png`` and ``<stem>.svg``; returns their paths."""
    from pathlib import Path

    stem = Path(path_stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    png, svg = stem.with_suffix(".png"), stem.with_suffix(".svg")
    import matplotlib

    fig.savefig(png, dpi=130)
    with matplotlib.rc_context({"svg.fonttype": "none"}):  # text stays text: searchable, selectable, smaller
        fig.savefig(svg)
    return {"png": str(png), "svg": str(svg)}


def plot_harvest(result, axes=None, t_range=None):
    """Harvesting-chain signals (theory §3.4): speed and torque, powers, store voltage and current, duty."""
    axs = flat_axes(axes, 4, ncols=1)
    s = result.signals
    t = s["t_s"]
    sel = slice(None) if t_range is None else (t >= t_range[0]) & (t <= t_range[1])
    ax = axs[0]
    ax.plot(t[sel], s["omega"][sel], lw=0.8, color="C0", label="ω (left axis)")
    _axis_colour(ax, "motor speed ω [rad/s]", "C0", "left")
    tw = ax.twinx()
    tw.grid(False)
    tw.plot(t[sel], np.abs(s["torque_ref"][sel]), lw=0.8, color="C3", label="|T_ref| (right axis)")
    tw.plot(t[sel], np.abs(s["torque_meas"][sel]), lw=0.6, color="C2", ls="--", label="|T_act| (right axis)")
    _axis_colour(tw, "torque |T_ref|, |T_act| [N·m]", "C3", "right")
    lines = ax.get_lines() + tw.get_lines()
    tw.legend(lines, [ln.get_label() for ln in lines], loc="upper right", fontsize=7)
    axs[1].plot(t[sel], s["p_gen"][sel], lw=0.8, label="P_M (generator)")
    axs[1].plot(t[sel], s["p_out"][sel], lw=0.8, label="u_bat i_bat (output)")
    axs[1].set_ylabel("power [W]")
    axs[1].legend()
    axs[2].plot(t[sel], s["v_out"][sel], lw=0.8, color="C0", label="u_bat (left axis)")
    _axis_colour(axs[2], "store voltage u_bat [V]", "C0", "left")
    tw2 = axs[2].twinx()
    tw2.grid(False)
    tw2.plot(t[sel], s["i_bat"][sel], lw=0.8, color="C1", ls="--", label="i_bat (right axis)")
    _axis_colour(tw2, "store current i_bat [A]", "C1", "right")
    lines = axs[2].get_lines() + tw2.get_lines()
    tw2.legend(lines, [ln.get_label() for ln in lines], loc="upper right", fontsize=7)
    axs[3].plot(t[sel], s["duty"][sel], lw=0.8, label="duty")
    axs[3].plot(t[sel], s["v_dc"][sel] / max(float(np.max(np.abs(s["v_dc"]))), 1e-12), lw=0.6, label="v_dc / max")
    axs[3].set_ylabel("duty, v_dc [-]")
    axs[3].set_xlabel("time [s]")
    axs[3].legend()
    return axs


def _axis_colour(ax, label: str, colour: str, side: str) -> None:
    """Key a twin-axis panel by colour: the y label, ticks and spine of ``side`` in its line's colour."""
    ax.set_ylabel(label, color=colour)
    ax.tick_params(axis="y", colors=colour)
    ax.spines[side].set_color(colour)
