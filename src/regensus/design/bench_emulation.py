"""Bench emulation of study B's stepped-sine test with a supercapacitor harvester (theory §2, §5).

The quarter car of theory §1.2 (hydraulic damper ``c_s`` in parallel with the
linear PM motor) runs through the stepped sine of
:meth:`regensus.roads.SteppedSine.study_b_bench`. The motor's back-EMF
``e = k_e (ż_s − ż_t)`` [V] feeds a supercapacitor (capacitance ``C`` [F],
series resistance ``ESR`` [Ω]) through the winding resistance ``R_int`` [Ω]
and a full-wave diode bridge (two diodes conduct, ``V_d`` [V] each). With
the motor inductance neglected the current is algebraic:

    I = max(k_e |v| − 2 V_d − v_C, 0) / (R_int + ESR),   v = ż_s − ż_t
    F = k_f I sign(v)  (on the body, opposing v; −F on the wheel),   C dv_C/dt = I
    terminal voltage  v_term = v_C + ESR · I

so current flows only while |e| exceeds the capacitor voltage plus the diode
drops; with v_C = V_d = ESR = 0 the motor is the linear damper
c_e = k_e k_f / R_int of theory §1.2. The tire damping law c_t(f) is frozen in
each segment at that segment's frequency.

Energy balance (theory §3.4), every term integrated along the run:

    W_road = ΔE_mech + E_cs + E_ct + E_winding + E_diode + E_ESR + E_transducer + ΔE_cap
    E_transducer = ∫ (k_f − k_e) |v| I dt

(the preset's k_f ≠ k_e, so mechanical power k_f I |v| absorbed by the
motor exceeds the electrical power k_e |v| I it generates; the difference is
booked as a transducer loss, zero for an ideal machine k_f = k_e).

Integration: classical RK4 on the 5 states and the 8 energy integrals
(numba, cached), steps aligned with the segments (an even whole number per
excitation period, so every segment and RMS window holds whole periods).
"""

from __future__ import annotations

import enum
import math
from collections import namedtuple
from dataclasses import dataclass

import numba
import numpy as np

from regensus.checks import require_finite, require_memory, require_residual
from regensus.design.variables import as_parameters, check_number
from regensus.errors import SettingsError
from regensus.jit import announce_compiles
from regensus.parameters.suspension import SuspensionParameters
from regensus.roads import SteppedSine

announce_compiles()  # "compiling … (first run only)" on an interactive stderr

#: highest RK4 rate [steps/s]: 1e8 resolves modes up to ~10 MHz, far beyond a quarter car
MAX_STEP_RATE_HZ = 1e8
#: most RK4 steps of one run or sweep (about 90 s of the compiled kernel, ~1.1e7 steps/s)
MAX_STEPS = 10**9
#: most damper settings of one sweep
MAX_SETTINGS = 100
#: the RK4 step times the fastest rate of the linearised bench (|eigenvalue| [1/s]) may not exceed this
#: (well inside RK4's stability limit of ~2.8; at 0.25 the energy ledger closes to ~2e-5, at 0.5 only to ~4e-4)
MAX_STEP_TIMES_RATE = 0.25
#: relative residual of the energy ledger a run must close to (measured ~3e-6 at the coarsest allowed step)
LEDGER_BOUND = 1e-4

#: energy integrals of the kernel, in slot order (the :class:`BenchLedger` fields they fill)
LEDGER_TERMS = ("road_work_j", "damper_j", "tire_j", "winding_j", "diode_j", "esr_j", "transducer_j", "capacitor_in_j")

# ---- slot layouts of the kernel ------------------------------------------------------------------


class BenchParam(enum.IntEnum):
    """Parameter vector ``P`` of :func:`_bench_kernel` (SI units)."""

    m_s = 0  #: body mass [kg]
    m_u = 1  #: wheel mass [kg]
    k_s = 2  #: suspension stiffness [N/m]
    k_t = 3  #: tire stiffness [N/m]
    c_s = 4  #: hydraulic damper [N·s/m]
    k_e = 5  #: motor back-EMF constant [V·s/m]
    k_f = 6  #: motor force constant [N/A]
    R = 7  #: R_int + ESR [Ω]
    esr = 8  #: supercap series resistance [Ω]
    C = 9  #: supercap capacitance [F]
    V_d = 10  #: forward drop of one bridge diode [V]


class BenchState(enum.IntEnum):
    """State ``y`` of the bench kernel."""

    z_s = 0  #: body displacement [m]
    v_s = 1  #: body velocity [m/s]
    z_u = 2  #: wheel displacement [m]
    v_u = 3  #: wheel velocity [m/s]
    v_C = 4  #: supercap (internal) voltage [V]


class SegmentOut(enum.IntEnum):
    """Columns of the kernel's ``seg_out``, one row per stepped-sine segment."""

    acc_sq_sum = 0  #: Σ z̈_s² over the RMS window [m²/s⁴]
    tire_sq_sum = 1  #: Σ F_t² over the RMS window [N²]
    count = 2  #: samples in the RMS window
    terminal_voltage_end_v = 3  #: v_C + ESR·I at the segment's end [V]
    capacitor_voltage_end_v = 4  #: v_C at the segment's end [V]


class BenchRecord(enum.IntEnum):
    """Columns of the kernel's ``rec``, named after the :class:`BenchRun` fields they fill."""

    time_s = 0  #: [s]
    road_m = 1  #: z_g [m]
    body_acceleration_m_s2 = 2  #: z̈_s [m/s²]
    tire_load_n = 3  #: dynamic tire load [N]
    terminal_voltage_v = 4  #: v_C + ESR·I [V]
    capacitor_voltage_v = 5  #: v_C [V]
    current_a = 6  #: I [A]


#: what :func:`_rhs` returns: the rates of the :class:`BenchState` slots (same order), the rates of the
#: :data:`LEDGER_TERMS` integrals (same order), the current I and the dynamic tire load F_t
_Rhs = namedtuple(
    "_Rhs",
    [
        "d_z_s",
        "d_v_s",
        "d_z_u",
        "d_v_u",
        "d_v_C",
        "rate_road_work_j",
        "rate_damper_j",
        "rate_tire_j",
        "rate_winding_j",
        "rate_diode_j",
        "rate_esr_j",
        "rate_transducer_j",
        "rate_capacitor_in_j",
        "current",
        "tire_load",
    ],
)
_N_BENCH_STATE = len(BenchState)
_N_BENCH_LEDGER = len(LEDGER_TERMS)
_RHS_LEDGER = _N_BENCH_STATE  # first ledger rate in _Rhs
if _Rhs._fields[: _RHS_LEDGER + _N_BENCH_LEDGER] != (
    *("d_" + m.name for m in BenchState),
    *("rate_" + t for t in LEDGER_TERMS),
):  # the kernel's loops
    raise RuntimeError("_Rhs must list the BenchState rates, then the LEDGER_TERMS rates, in order")


@numba.njit(cache=True, inline="always")
def _rhs(tl, zs, vs, zu, vu, vc, w, A, ct, ms, mu, ks, kt, cs, ke, kf, R, resr, cap, vd):
    zg = A * math.sin(w * tl)
    vg = A * w * math.cos(w * tl)
    vr = vs - vu
    avr = abs(vr)
    drive = ke * avr - 2.0 * vd - vc
    I = drive / R if drive > 0.0 else 0.0
    Fm = kf * I if vr >= 0.0 else -kf * I
    Fs = ks * (zu - zs) + cs * (vu - vs)
    Ft = kt * (zg - zu) + ct * (vg - vu)
    a_s = (Fs - Fm) / ms
    a_u = (Ft - Fs + Fm) / mu
    dvg = vg - vu
    return _Rhs(
        vs,
        a_s,
        vu,
        a_u,
        I / cap,
        Ft * vg,
        cs * vr * vr,
        ct * dvg * dvg,
        I * I * (R - resr),
        2.0 * vd * I,
        I * I * resr,
        (kf - ke) * avr * I,
        vc * I,
        I,
        Ft,
    )


@numba.njit(cache=True, boundscheck=False)
def _bench_kernel(freq, amp, ct_seg, nsteps, hseg, wstart, dec, y0, P, seg_out, rec, ledger):
    """RK4 through the segments. P: :class:`BenchParam`; y0: :class:`BenchState`.

    seg_out (n_seg, :class:`SegmentOut`): Σa_s², ΣF_t², count over each RMS window, v_term and v_C at
    the segment end. rec (n_rec, :class:`BenchRecord`): t, x_g, a_s, F_t, v_term, v_C, I.
    ledger (:data:`LEDGER_TERMS`,): the energy integrals.
    """
    ms, mu, ks, kt, cs = P[BenchParam.m_s], P[BenchParam.m_u], P[BenchParam.k_s], P[BenchParam.k_t], P[BenchParam.c_s]
    ke, kf, R, resr = P[BenchParam.k_e], P[BenchParam.k_f], P[BenchParam.R], P[BenchParam.esr]
    cap, vd = P[BenchParam.C], P[BenchParam.V_d]
    Z_S, V_S, Z_U, V_U, V_C = BenchState.z_s, BenchState.v_s, BenchState.z_u, BenchState.v_u, BenchState.v_C
    y = y0.copy()
    E = np.zeros(_N_BENCH_LEDGER)
    t0 = 0.0
    r = 0
    for k in range(freq.shape[0]):
        w = 2.0 * math.pi * freq[k]
        A = amp[k]
        ct = ct_seg[k]
        h = hseg[k]
        n = nsteps[k]
        s_acc = 0.0
        s_tl = 0.0
        cnt = 0
        for i in range(n + 1):
            tl = i * h
            d = _rhs(tl, y[Z_S], y[V_S], y[Z_U], y[V_U], y[V_C], w, A, ct, ms, mu, ks, kt, cs, ke, kf, R, resr, cap, vd)
            if i >= wstart[k] and i < n:
                s_acc += d.d_v_s * d.d_v_s
                s_tl += d.tire_load * d.tire_load
                cnt += 1
            if (i % dec[k] == 0 and i < n) or (k == freq.shape[0] - 1 and i == n):
                rec[r, BenchRecord.time_s] = t0 + tl
                rec[r, BenchRecord.road_m] = A * math.sin(w * tl)
                rec[r, BenchRecord.body_acceleration_m_s2] = d.d_v_s
                rec[r, BenchRecord.tire_load_n] = d.tire_load
                rec[r, BenchRecord.terminal_voltage_v] = y[V_C] + resr * d.current
                rec[r, BenchRecord.capacitor_voltage_v] = y[V_C]
                rec[r, BenchRecord.current_a] = d.current
                r += 1
            if i == n:
                seg_out[k, SegmentOut.terminal_voltage_end_v] = y[V_C] + resr * d.current
                break
            k1 = d
            hh = 0.5 * h
            k2 = _rhs(
                tl + hh,
                y[Z_S] + hh * k1.d_z_s,
                y[V_S] + hh * k1.d_v_s,
                y[Z_U] + hh * k1.d_z_u,
                y[V_U] + hh * k1.d_v_u,
                y[V_C] + hh * k1.d_v_C,
                w,
                A,
                ct,
                ms,
                mu,
                ks,
                kt,
                cs,
                ke,
                kf,
                R,
                resr,
                cap,
                vd,
            )
            k3 = _rhs(
                tl + hh,
                y[Z_S] + hh * k2.d_z_s,
                y[V_S] + hh * k2.d_v_s,
                y[Z_U] + hh * k2.d_z_u,
                y[V_U] + hh * k2.d_v_u,
                y[V_C] + hh * k2.d_v_C,
                w,
                A,
                ct,
                ms,
                mu,
                ks,
                kt,
                cs,
                ke,
                kf,
                R,
                resr,
                cap,
                vd,
            )
            k4 = _rhs(
                tl + h,
                y[Z_S] + h * k3.d_z_s,
                y[V_S] + h * k3.d_v_s,
                y[Z_U] + h * k3.d_z_u,
                y[V_U] + h * k3.d_v_u,
                y[V_C] + h * k3.d_v_C,
                w,
                A,
                ct,
                ms,
                mu,
                ks,
                kt,
                cs,
                ke,
                kf,
                R,
                resr,
                cap,
                vd,
            )
            h6 = h / 6.0
            for j in range(_N_BENCH_STATE):  # the state rates lead _Rhs, in state order
                y[j] += h6 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
            for j in range(_N_BENCH_LEDGER):
                q = _RHS_LEDGER + j
                E[j] += h6 * (k1[q] + 2.0 * k2[q] + 2.0 * k3[q] + k4[q])
        seg_out[k, SegmentOut.acc_sq_sum] = s_acc
        seg_out[k, SegmentOut.tire_sq_sum] = s_tl
        seg_out[k, SegmentOut.count] = cnt
        seg_out[k, SegmentOut.capacitor_voltage_end_v] = y[V_C]
        t0 += n * h
    for j in range(_N_BENCH_LEDGER):
        ledger[j] = E[j]
    return y


@dataclass(frozen=True)
class SupercapHarvester:
    """Linear-motor harvester charging a supercapacitor (theory §5 bench emulation).

    Values marked *assumed* are not from the study (theory §5): a small 1 F module with 50 mΩ ESR,
    ideal diodes by default.
    """

    capacitance_f: float = 1.0  #: supercapacitor capacitance C [F] (assumed)
    esr_ohm: float = 0.05  #: equivalent series resistance [Ω] (assumed)
    diode_drop_v: float = 0.0  #: forward drop of one bridge diode V_d [V]; two conduct
    initial_voltage_v: float = 0.0  #: capacitor voltage at t = 0 [V]

    def __post_init__(self):
        # bounds: supercap modules hold up to ~1e4 F, and 1e9 F stands for an ideal voltage sink (v_C ≈ 0);
        # an ESR above 1 kΩ or a diode above 10 V harvests nothing; 10 kV is beyond any vehicle store
        for name, v, strict, hi, unit in (
            ("capacitance_f", self.capacitance_f, True, 1e9, "F"),
            ("esr_ohm", self.esr_ohm, False, 1e3, "Ω"),
            ("diode_drop_v", self.diode_drop_v, False, 10.0, "V"),
            ("initial_voltage_v", self.initial_voltage_v, False, 1e4, "V"),
        ):
            ok = not isinstance(v, bool) and isinstance(v, (int, float, np.integer, np.floating))
            if not ok or not np.isfinite(v) or v < 0 or (strict and v == 0) or v > hi:
                raise SettingsError(f"{name} = {v!r} is invalid: must be in {'(' if strict else '['}0, {hi:g}] {unit}")


@dataclass(frozen=True)
class BenchLedger:
    """Energy balance of one bench run [J] (theory §3.4)."""

    road_work_j: float  #: ∫ F_t ż_g dt
    mechanical_change_j: float  #: Δ(kinetic + potential)
    damper_j: float  #: ∫ c_s v² dt, hydraulic damper
    tire_j: float  #: ∫ c_t (ż_g − ż_t)² dt
    winding_j: float  #: ∫ I² R_int dt
    diode_j: float  #: ∫ 2 V_d I dt
    esr_j: float  #: ∫ I² ESR dt
    transducer_j: float  #: ∫ (k_f − k_e) |v| I dt
    capacitor_change_j: float  #: ½ C (v_C,end² − v_C,0²), energy stored in the supercap
    capacitor_in_j: float  #: ∫ v_C I dt (equals capacitor_change_j up to integration error)

    @property
    def residual_j(self) -> float:
        """W_road − ΔE_mech − every loss − ΔE_cap [J]."""
        return (
            self.road_work_j
            - self.mechanical_change_j
            - self.damper_j
            - self.tire_j
            - self.winding_j
            - self.diode_j
            - self.esr_j
            - self.transducer_j
            - self.capacitor_change_j
        )

    @property
    def relative_residual(self) -> float:
        """|residual| / road work [-]."""
        return abs(self.residual_j) / max(abs(self.road_work_j), 1e-300)

    def to_dict(self) -> dict:
        from dataclasses import asdict

        return {**asdict(self), "residual_j": self.residual_j, "relative_residual": self.relative_residual}


@dataclass(frozen=True)
class BenchRun:
    """One damper setting through the stepped sine: per-step metrics and recorded signals."""

    c_s: float  #: hydraulic damper setting [N·s/m]
    frequency_hz: np.ndarray  #: step frequencies [Hz]
    amplitude_m: np.ndarray  #: step road amplitudes [m]
    body_acceleration_rms: np.ndarray  #: RMS z̈_s over the last whole periods of each step's second half [m/s²]
    tire_load_rms: np.ndarray  #: RMS dynamic tire load k_t(z_g − z_t) + c_t(ż_g − ż_t), same window [N]
    terminal_voltage_end_v: np.ndarray  #: supercap terminal voltage at the end of each step [V]
    capacitor_voltage_end_v: np.ndarray  #: supercap (internal) voltage at the end of each step [V]
    time_s: np.ndarray  #: recorded times [s]
    road_m: np.ndarray  #: z_g [m]
    body_acceleration_m_s2: np.ndarray  #: z̈_s [m/s²]
    tire_load_n: np.ndarray  #: dynamic tire load [N]
    terminal_voltage_v: np.ndarray  #: v_C + ESR·I [V]
    capacitor_voltage_v: np.ndarray  #: v_C [V]
    current_a: np.ndarray  #: harvesting current I [A]
    ledger: BenchLedger
    c_t_ns_per_m: np.ndarray  #: tire damping used in each step [N·s/m]

    def to_dataframe(self):
        """One row per step."""
        import pandas as pd

        return pd.DataFrame(
            {
                "c_s_ns_per_m": self.c_s,  # deprecated name (issue 24), kept one release beside c_s_ns_m
                "c_s_ns_m": self.c_s,
                "frequency_hz": self.frequency_hz,
                "amplitude_m": self.amplitude_m,
                "body_acceleration_rms": self.body_acceleration_rms,
                "tire_load_rms": self.tire_load_rms,
                "terminal_voltage_end_v": self.terminal_voltage_end_v,
                "c_t_ns_per_m": self.c_t_ns_per_m,
                "c_t_ns_m": self.c_t_ns_per_m,
            }
        )

    def signals(self):
        """The recorded signals as a DataFrame."""
        import pandas as pd

        return pd.DataFrame(
            {
                "c_s_ns_per_m": self.c_s,  # deprecated name, kept one release beside c_s_ns_m
                "c_s_ns_m": self.c_s,
                "time_s": self.time_s,
                "x_g": self.road_m,
                "body_acceleration": self.body_acceleration_m_s2,
                "tire_load": self.tire_load_n,
                "terminal_voltage_v": self.terminal_voltage_v,
                "capacitor_voltage_v": self.capacitor_voltage_v,
                "current_a": self.current_a,
            }
        )


@dataclass(frozen=True)
class BenchSweep:
    """Several damper settings through the same stepped sine (theory §5)."""

    runs: tuple[BenchRun, ...]
    harvester: SupercapHarvester
    step_rate_hz: float  #: nominal integration rate [steps/s]

    def to_dataframe(self):
        import pandas as pd

        return pd.concat([r.to_dataframe() for r in self.runs], ignore_index=True)

    def plot(self, axes=None):
        """Three panels per setting (rows): RMS body acceleration and RMS tire load against
        frequency, supercap terminal voltage against time."""
        from regensus.plotting import new_figure

        n = len(self.runs)
        if axes is None:
            _, axes = new_figure(n, 3, figsize=(11, 2.6 * n))
        axes = np.asarray(axes).reshape(n, 3)
        for row, r in zip(axes, self.runs):
            row[0].plot(r.frequency_hz, r.body_acceleration_rms, "o-")
            row[0].set_ylabel("RMS body acc. [m/s²]")
            row[1].plot(r.frequency_hz, r.tire_load_rms, "o-", color="C1")
            row[1].set_ylabel("RMS tire load [N]")
            row[2].plot(r.time_s, r.terminal_voltage_v, lw=0.6, color="C2")
            row[2].set_ylabel("terminal voltage [V]")
            for ax in row[:2]:
                ax.set_xlabel("frequency [Hz]")
            row[2].set_xlabel("time [s]")
            row[0].set_title(f"c_s = {r.c_s:g} N·s/m")
        return axes


def _step_rate(step_rate_hz) -> float:
    rate = check_number("step_rate_hz", step_rate_hz, "1/s")
    if not 0 < rate <= MAX_STEP_RATE_HZ:
        raise SettingsError(f"step_rate_hz = {rate:g} is invalid: must be in (0, {MAX_STEP_RATE_HZ:g}] steps/s")
    return rate


def _n_steps(road: SteppedSine, step_rate_hz: float) -> float:
    """RK4 steps of one run through ``road`` (as float: it may be beyond int64)."""
    f, _, d = np.asarray(road.segments, float).T
    return float(np.sum(np.rint(2 * f * d) * np.ceil(step_rate_hz / (2 * f))))


def _check_steps(n_steps: float, runs: int = 1) -> None:
    if n_steps * runs > MAX_STEPS:
        what = f"{runs} runs of {n_steps:.3g}" if runs > 1 else f"{n_steps:.3g}"
        raise SettingsError(
            f"the bench emulation needs {what} RK4 steps, more than {MAX_STEPS:.0e} (~90 s of compute): "
            "shorten the steps (step_duration), lower step_rate_hz or give fewer settings"
        )


def _fastest_rate(p: SuspensionParameters, R: float, capacitance_f: float) -> float:
    """Largest |eigenvalue| [1/s] of the bench linearised with the motor conducting (c = c_s + k_e k_f / R),
    or the supercap's charging rate 1/(R C) if larger."""
    assert p.k_e is not None and p.k_f is not None
    ct = float(np.max(p.tire_damping_at(np.array([0.5, 15.0])))) if p.c_t == "law" else float(p.c_t)
    c = p.c_s + p.k_e * p.k_f / R
    A = np.array(
        [
            [0.0, 1.0, 0.0, 0.0],
            [-p.k_s / p.m_s, -c / p.m_s, p.k_s / p.m_s, c / p.m_s],
            [0.0, 0.0, 0.0, 1.0],
            [p.k_s / p.m_u, c / p.m_u, -(p.k_s + p.k_t) / p.m_u, -(c + ct) / p.m_u],
        ]
    )
    return max(float(np.max(np.abs(np.linalg.eigvals(A)))), 1.0 / (R * capacitance_f))


def _check_motor(p: SuspensionParameters):
    if p.k_e is None or p.k_f is None or p.R_int is None:
        raise SettingsError(
            "bench emulation needs a linear motor: the preset must set k_e, k_f and R_int (e.g. --preset wang_hybrid)"
        )


def bench_run(
    params: SuspensionParameters,
    c_s: float,
    harvester: SupercapHarvester = SupercapHarvester(),
    road: SteppedSine | None = None,
    step_rate_hz: float = 5000.0,
    record_rate_hz: float = 200.0,
) -> BenchRun:
    """Run one damper setting ``c_s`` [N·s/m] through the stepped sine ``road`` (default study B's
    bench, 5 s steps) with the supercap ``harvester``; ``step_rate_hz`` sets the RK4 step
    (rounded per step to an even whole number per period); ``record_rate_hz`` the signals kept.

    Raises
    ------
    SettingsError
        For a preset without a linear motor, a step rate below 40 × the highest road frequency or
        below 1 / MAX_STEP_TIMES_RATE × the design's fastest rate |λ|, more than MAX_STEPS steps, a
        recording larger than the memory this machine can give, or settings of the wrong type.
    ResultCheckError
        If an output is not finite or the energy ledger does not close to LEDGER_BOUND.
    """
    params = as_parameters(params, "params")
    _check_motor(params)
    if not isinstance(harvester, SupercapHarvester):
        raise SettingsError(f"harvester must be a SupercapHarvester, got {type(harvester).__name__}")
    road = road or SteppedSine.study_b_bench(5.0)
    if not isinstance(road, SteppedSine):
        raise SettingsError("the bench emulation needs a SteppedSine road (regensus.roads.SteppedSine)")
    step_rate_hz = _step_rate(step_rate_hz)
    record_rate_hz = check_number("record_rate_hz", record_rate_hz, "Hz")
    if not record_rate_hz > 0:
        raise SettingsError(f"record_rate_hz = {record_rate_hz:g} is invalid: must be > 0 Hz")
    p = params.with_overrides({"c_s": check_number("c_s", c_s, "N·s/m")})
    seg = np.asarray(road.segments, float)
    f, a, d = seg.T  # SteppedSine.segments rows: (frequency [Hz], amplitude [m], duration [s])
    if step_rate_hz < 40 * f.max():
        raise SettingsError(
            f"step_rate_hz = {step_rate_hz:g} is too coarse for {f.max():g} Hz: use >= {40 * f.max():g}"
        )
    assert p.R_int is not None and p.k_e is not None and p.k_f is not None  # _check_motor
    R = p.R_int + harvester.esr_ohm
    _check_fastest_mode(p, R, harvester, step_rate_hz)
    _check_steps(_n_steps(road, step_rate_hz))
    n, h, wstart, dec, n_rec = _step_grid(f, d, step_rate_hz, record_rate_hz)
    ct = p.tire_damping_at(f) if p.c_t == "law" else np.full_like(f, float(p.c_t))
    P = _kernel_parameters(p, R, harvester)
    if p.inertance != 0:
        raise SettingsError("the bench emulation models study B (no inerter): set b=0")
    y0 = np.zeros(len(BenchState))
    y0[BenchState.v_C] = harvester.initial_voltage_v
    seg_out = np.zeros((f.size, len(SegmentOut)))
    rec = np.zeros((n_rec, len(BenchRecord)))
    led = np.zeros(len(LEDGER_TERMS))
    y = _bench_kernel(f, a, ct, n, h, wstart, dec, y0, P, seg_out, rec, led)
    rec = rec[:n_rec]
    ledger = _ledger(p, harvester, y, led)
    cnt = seg_out[:, SegmentOut.count]
    what = f"bench run at c_s = {p.c_s:g} N·s/m"
    require_finite(
        {
            "state": y,
            "segment metrics": seg_out,
            "recorded signals": rec,
            **{k: v for k, v in ledger.to_dict().items() if k != "relative_residual"},
        },
        what,
    )
    require_residual(ledger.relative_residual, LEDGER_BOUND, what, "raise step_rate_hz")
    return BenchRun(
        float(p.c_s),
        f,
        a,
        np.sqrt(seg_out[:, SegmentOut.acc_sq_sum] / cnt),
        np.sqrt(seg_out[:, SegmentOut.tire_sq_sum] / cnt),
        seg_out[:, SegmentOut.terminal_voltage_end_v].copy(),
        seg_out[:, SegmentOut.capacitor_voltage_end_v].copy(),
        **{c.name: rec[:, c].copy() for c in BenchRecord},
        ledger=ledger,
        c_t_ns_per_m=np.asarray(ct, float),
    )


def _check_fastest_mode(p, R: float, harvester: SupercapHarvester, step_rate_hz: float) -> None:
    """Refuse a step rate below 1 / :data:`MAX_STEP_TIMES_RATE` × the design's fastest rate |λ| (of the
    stiffness, damping and supercap time constant): RK4 would be unstable."""
    rate = _fastest_rate(p, R, harvester.capacitance_f)
    if step_rate_hz * MAX_STEP_TIMES_RATE < rate:
        raise SettingsError(
            f"step_rate_hz = {step_rate_hz:g} is too coarse for this design's fastest mode "
            f"(|λ| = {rate:.4g} 1/s of the stiffness, damping and supercap time constant): use >= "
            f"{rate / MAX_STEP_TIMES_RATE:.4g}"
        )


def _step_grid(f: np.ndarray, d: np.ndarray, step_rate_hz: float, record_rate_hz: float):
    """Each segment's RK4 grid: its steps ``n`` (whole half periods, an even number of steps per period), step
    ``h`` [s], the first step of its window (whole periods in the second half), the recording's decimation and
    the recorded samples in all (its memory checked)."""
    m_f = 2 * np.ceil(step_rate_hz / (2 * f))  # steps per period, even
    half_f = np.rint(2 * f * d)  # half periods per segment
    m = m_f.astype(np.int64)
    half = half_f.astype(np.int64)
    n = half * m // 2
    h = 1.0 / (f * m)
    periods = np.floor(half / 4).astype(np.int64)  # whole periods in the second half
    wstart = np.where(periods >= 1, n - periods * m, 0)
    dec = np.maximum(1, np.floor(1.0 / (record_rate_hz * h))).astype(np.int64)
    n_rec = int(np.sum(-(-n // dec))) + 1
    require_memory(
        float(n_rec) * (len(BenchRecord) + 8) * 8,
        f"bench run recording {n_rec} samples",
        "lower record_rate_hz or shorten the steps",
    )
    return n, h, wstart, dec, n_rec


def _kernel_parameters(p, R: float, harvester: SupercapHarvester) -> np.ndarray:
    """The kernel's parameter vector, in :class:`BenchParam` order (``R``: winding plus ESR resistance [Ω])."""
    values = {
        BenchParam.m_s: p.m_s,
        BenchParam.m_u: p.m_u,
        BenchParam.k_s: p.k_s,
        BenchParam.k_t: p.k_t,
        BenchParam.c_s: p.c_s,
        BenchParam.k_e: p.k_e,
        BenchParam.k_f: p.k_f,
        BenchParam.R: R,
        BenchParam.esr: harvester.esr_ohm,
        BenchParam.C: harvester.capacitance_f,
        BenchParam.V_d: harvester.diode_drop_v,
    }
    return np.array([values[m] for m in BenchParam])


def _ledger(p, harvester: SupercapHarvester, y: np.ndarray, led: np.ndarray) -> BenchLedger:
    """The run's energy ledger: the kernel's terms, the mechanical energy change (the road ends at z_g = 0 after
    whole half periods, started at rest: ΔE_mech = E_mech(end)) and the capacitor's."""
    zs, vs, zu, vu, vc = (y[m] for m in BenchState)
    e_mech = 0.5 * (p.m_s * vs**2 + p.m_u * vu**2 + p.k_s * (zu - zs) ** 2 + p.k_t * zu**2)
    # the road ends at z_g = 0 (whole half periods), started at rest: ΔE_mech = E_mech(end)
    C = harvester.capacitance_f
    return BenchLedger(
        **dict(zip(LEDGER_TERMS, led)),
        mechanical_change_j=float(e_mech),
        capacitor_change_j=0.5 * C * (vc**2 - harvester.initial_voltage_v**2),
    )


def bench_sweep(
    params: SuspensionParameters,
    settings=(200.0, 400.0, 1000.0),
    harvester: SupercapHarvester = SupercapHarvester(),
    road: SteppedSine | None = None,
    step_rate_hz: float = 5000.0,
    record_rate_hz: float = 200.0,
) -> BenchSweep:
    """Study B's stepped-sine bench test for several damper settings c_s [N·s/m] (theory §5):
    RMS body acceleration [m/s²], RMS tire dynamic load [N] and supercap terminal voltage [V]."""
    try:
        settings = [check_number("damper setting c_s", s, "N·s/m") for s in settings]
    except TypeError:
        raise SettingsError(f"settings must be a list of damper settings c_s [N·s/m], got {settings!r}") from None
    if not settings or len(settings) > MAX_SETTINGS:
        raise SettingsError(f"give 1 to {MAX_SETTINGS} damper settings c_s [N·s/m], got {len(settings)}")
    if isinstance(road, SteppedSine):  # bench_run refuses other roads
        _check_steps(_n_steps(road, _step_rate(step_rate_hz)), len(settings))
    elif road is None:
        _check_steps(_n_steps(SteppedSine.study_b_bench(5.0), _step_rate(step_rate_hz)), len(settings))
    runs = tuple(bench_run(params, s, harvester, road, step_rate_hz, record_rate_hz) for s in settings)
    return BenchSweep(runs, harvester, float(step_rate_hz))
