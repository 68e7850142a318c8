"""regensus's switched chain against ngspice on the dynamometer case of the issue (theory §3.2).

Generator at 64 rad/s, K_e 0.30, p 4, r_s 1.2 Ω, L_s 3 mH (star), six-diode bridge, C_in 470 µF,
inverting buck-boost (R_on 0.05 Ω, L_f 220 µH + 0.05 Ω, freewheeling diode, C_out 470 µF),
10 kHz at duty 0.40, battery 12 V + 0.10 Ω. Both sides start from rest and are averaged over the
same window (the last 7 electrical periods before t_stop, see tests/oracles/ngspice_dyno.py).

Diodes: ngspice uses a Shockley model (IS, N, RS); regensus a piecewise-linear diode
v = V_f + R_d i. The line is the least-squares fit of ngspice's I–V curve over 0.05–10 A
(`pwl_diode_fit`, max error printed by the oracle's tests), so both sides use the same curve
to within that error. ngspice also has small RC snubbers across the diodes (a numerical
necessity there, ≈ 0.02 W); regensus has none. Tolerance: 2 % on every mean (the issue's bound).
"""

import numpy as np
import pytest

from regensus.harvesting import ConstantSpeed, simulate_harvester
from regensus.harvesting.references import FixedDuty
from regensus.parameters.electrical import make_electrical
from regensus.parameters.presets import electrical_parameters

oracle = pytest.importorskip("oracles.ngspice_dyno")

pytestmark = pytest.mark.skipif(
    not oracle.ngspice_available(), reason="needs ngspice: apt-get install ngspice (.ci/run installs it)"
)


@pytest.fixture(scope="module")
def both():
    P = oracle.DYNO
    spice = oracle.run_dyno(P)
    V_f, R_d, _ = oracle.pwl_diode_fit(P["diode"])
    el = make_electrical(
        {
            **electrical_parameters("li2019_rig").model_dump(),
            "r_s": P["r_s"],
            "L_s": P["L_s"],
            "K_e": P["K_e"],
            "p": P["p"],
            "C_in": P["C_in"],
            "R_on": P["R_on"],
            "L_f": P["L_f"],
            "R_Lf": P["R_Lf"],
            "C_out": P["C_out"],
            "f_pwm": P["f_pwm"],
            "V_oc": P["V_oc"],
            "R_bat": P["R_bat"],
            "V_f": V_f,
            "R_d": R_d,
        }
    )
    ours = simulate_harvester(None, el, ConstantSpeed(P["omega_m"]), FixedDuty(P["duty"]), spice.t_stop_s, lead=0.016)
    return spice, ours


def _window_mean(ours, name, window):
    t = ours.signals["t_s"]
    m = (t >= window[0]) & (t < window[1])
    return float(np.mean(ours.signals[name][m]))


@pytest.mark.parametrize(
    "ours_key, spice_key",
    [
        ("p_gen", "generator_power_w"),
        ("i_bat", "battery_current_a"),
        ("v_dc_mean", "dc_link_voltage_v"),
        ("i_L_mean", "inductor_current_mean_a"),
    ],
)
def test_means_match_ngspice(both, ours_key, spice_key):
    spice, ours = both
    assert spice.settle_check < 5e-3  # the oracle reached its periodic steady state
    got = _window_mean(ours, ours_key, spice.window_s)
    assert got == pytest.approx(getattr(spice, spice_key), rel=0.02)


def test_ripple_and_mode_match_ngspice(both):
    spice, ours = both
    t = ours.signals["t_s"]
    m = (t >= spice.window_s[0]) & (t < spice.window_s[1])
    ripple = float(np.mean(ours.signals["i_L_max"][m] - ours.signals["i_L_min"][m]))
    assert ripple == pytest.approx(spice.inductor_current_ripple_a, rel=0.02)
    assert ours.conduction_mode == spice.conduction_mode
