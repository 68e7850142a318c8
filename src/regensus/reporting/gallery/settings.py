"""The gallery's fixed choices (theory leaves them open) and its run lengths (default or ``quick``)."""

from __future__ import annotations

#: study B four-segment sine (the study does not define it): (frequency [Hz], road amplitude [m]) per segment
FOUR_SEGMENTS = ((1.0, 0.015), (3.0, 0.015), (7.0, 0.015), (10.0, 0.005))
#: inertances of the Bode comparison (theory §1.4) as fractions of li2019_car's b (7.48 kg), and 15 kg
BODE_INERTANCE_FRACTIONS = (0.0, 0.5, 1.0)
BODE_EXTRA_INERTANCE_KG = 15.0
#: load resistances [Ω] of the PMSM-on-a-resistor figure (theory §3.1)
RESISTIVE_LOADS_OHM = (2.0, 5.0, 10.0, 20.0)
#: dynamometer speed [rad/s] of the resistive-load runs
DYNO_SPEED_RAD_S = 64.0
#: bench damper settings c_s [N·s/m] (theory §5)
BENCH_SETTINGS = (200.0, 400.0, 1000.0)
SINE_AMPLITUDE_M = 0.008  #: study A sine road (theory §6 rig table)


def run_settings(quick: bool) -> dict:
    """Run lengths and grid sizes: the default run, or the shortened ``quick`` one."""
    if quick:
        return dict(
            bode_points=120,
            rig_duration_s=2.5,  # the harvesting chain refuses windows before its start-up transient decays
            sine_duration_s=3.0,
            sine_shown_s=1.0,
            resistive_duration_s=0.04,
            sensitivity_points=60,
            tradeoff_points=101,
            pso_pop=20,
            pso_gen=10,
            grid_points=401,
            segment_s=2.0,
            bench_step_s=1.0,
            bench_rate_hz=1000.0,
            harmonic_points=46,
            psd_points=121,
        )
    return dict(
        bode_points=400,
        rig_duration_s=3.0,
        sine_duration_s=8.0,
        sine_shown_s=2.0,
        resistive_duration_s=0.06,
        sensitivity_points=160,
        tradeoff_points=501,
        pso_pop=100,
        pso_gen=60,
        grid_points=2001,
        segment_s=5.0,
        bench_step_s=5.0,
        bench_rate_hz=5000.0,
        harmonic_points=181,
        psd_points=301,
    )
