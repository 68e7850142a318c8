"""The battery's open-circuit voltage against its state of charge (an OCV table) and its charge limit (theory §10).

Oracles: a linear table is a capacitor, so the run equals the supercapacitor store's (another model of the same
physics); the energy into the open-circuit voltage (the ledger's ``store`` row) equals the closed-form integral
∫ OCV(q) dq of the piecewise-linear table; the terminal voltage follows the table's OCV path plus R_bat i_bat; the
energy ledger closes; the switched and averaged runs agree within tests/test_averaged.py's tolerance.
"""

import warnings

import numpy as np
import pytest

import regensus as rs
from regensus.errors import ParameterError, PlausibilityWarning
from regensus.harvesting import ConstantSpeed, simulate_harvester
from regensus.harvesting.chain import limit_fractions
from regensus.harvesting.guards import AVERAGED_LEDGER_BOUND, SWITCHED_LEDGER_BOUND
from regensus.harvesting.references import ConstantDamping, FixedDuty
from regensus.parameters.electrical import make_electrical, read_ocv_table
from regensus.parameters.presets import electrical_parameters
from regensus.roads import Sine

# the rig's chain with a DC link and controller that track the torque reference (C_in 47 µF, K_p 0.05, K_i 75), pinned
# so that the limits, not the tracking error, are what the tests see and the measured values quoted do not move with
# the preset's tuning
EL = make_electrical({**electrical_parameters("li2019_rig").model_dump(), "C_in": 47e-6, "K_p": 0.05, "K_i": 75.0})
CAR = rs.QuarterCar.from_preset("li2019_rig")
SOC = (0.0, 0.2, 0.5, 0.8, 1.0)
OCV = (11.0, 11.8, 12.2, 12.6, 13.5)
# a 1 mA·h battery (3.6 C): the dynamometer's ~5 A moves its SOC by about 0.4 in 0.3 s, across the 0.5 breakpoint
SMALL = dict(Q_bat=1e-3, SOC_0=0.3, ocv_soc=SOC, ocv_v=OCV)


def el_with(**over):
    return make_electrical({**EL.model_dump(), **over})


def dyno(el, duration=0.3, fidelity="switched"):
    return simulate_harvester(None, el, ConstantSpeed(64.0), FixedDuty(0.4), duration, lead=0.016, fidelity=fidelity)


def q_end(r, duration):
    """Charge into the store at the end of the run: the last row's start plus its mean current × its length."""
    s = r.signals
    return float(s["q_store"][-1] + s["i_bat"][-1] * (duration - s["t_s"][-1]))


def test_v_oc_is_the_table_at_soc_0():
    el = el_with(**SMALL)
    assert el.V_oc == pytest.approx(np.interp(0.3, SOC, OCV), rel=1e-15)  # 11.93 V by the table
    assert el.has_ocv_table and not EL.has_ocv_table


@pytest.mark.parametrize("fidelity", ["switched", "averaged"])
def test_stored_energy_is_the_integral_of_the_table(fidelity):
    el = el_with(**SMALL)
    r = dyno(el, fidelity=fidelity)
    s = r.signals
    assert s["soc"][0] < 0.5 < s["soc"][-1]  # the run crosses a breakpoint
    # oracle: ∫ OCV dq of the piecewise-linear table in closed form (trapezoids between breakpoints) against the
    # ledger's store row, which the kernels integrate step by step with V_oc(q) from the table; measured 5e-9
    # (switched, midpoint) and 1e-5 (averaged, OCV held over a step); tolerance 1e-3
    assert r.ledger["store"] == pytest.approx(el.chemical_energy(q_end(r, 0.3)), rel=1e-3)
    bound = SWITCHED_LEDGER_BOUND if fidelity == "switched" else AVERAGED_LEDGER_BOUND
    assert r.ledger["relative_residual"] < bound / 2  # the ledger closes with the stored energy ∫ OCV dq
    np.testing.assert_allclose(s["v_oc"], np.interp(s["soc"], SOC, OCV), rtol=1e-12)  # the signal is the table's


@pytest.mark.parametrize("fidelity", ["switched", "averaged"])
def test_linear_table_is_a_capacitor(fidelity):
    # OCV = V0 + (SOC − SOC_0) 3600 Q_bat / C_sc is the supercapacitor V_oc + q/C_sc
    c_sc, q_bat, v0 = 2.0, 1e-3, 12.0
    k = 3600 * q_bat / c_sc
    table = el_with(Q_bat=q_bat, SOC_0=0.5, ocv_soc=(0.0, 1.0), ocv_v=(v0 - 0.5 * k, v0 + 0.5 * k))
    cap = el_with(store="supercap", C_sc=c_sc, V_oc=v0)
    a, b = dyno(table, fidelity=fidelity), dyno(cap, fidelity=fidelity)
    # another model of the same physics; equal up to rounding (measured 5e-15), tolerance 1e-9
    for name in ("v_out", "q_store", "p_gen", "i_bat"):
        np.testing.assert_allclose(a.signals[name], b.signals[name], rtol=1e-9, atol=1e-12)
    assert a.ledger["store"] == pytest.approx(b.ledger["store"], rel=1e-9)


def test_table_fidelities_agree():
    el = el_with(Q_bat=0.01, ocv_soc=SOC, ocv_v=OCV)  # 36 C: the SOC rises by about 0.08 in 3 s on the rig

    def pair(e):
        sw = simulate_harvester(CAR, e, Sine(0.008, 3.0), ConstantDamping(1000.0), 3.0)
        av = simulate_harvester(CAR, e, Sine(0.008, 3.0), ConstantDamping(1000.0), 3.0, fidelity="averaged")
        return sw, av

    sw, av = pair(el)
    sw0, av0 = pair(EL)
    # the table changes the fidelities' agreement by less than 0.5 % (measured 0.13 %): the OCV table enters both
    # kernels the same way; their own disagreement (measured 3.9 % on P_in at this point)
    # is the averaging's, tested in tests/test_averaged.py
    assert av.power_in_w / sw.power_in_w == pytest.approx(av0.power_in_w / sw0.power_in_w, abs=5e-3)
    assert av.power_out_w / sw.power_out_w == pytest.approx(av0.power_out_w / sw0.power_out_w, abs=5e-3)
    assert av.power_out_w == pytest.approx(sw.power_out_w, rel=0.06)  # test_averaged.py's P_out tolerance
    # the SOC path: the charge is the integral of the battery current, within the P_out agreement
    assert av.signals["soc"][-1] - el.SOC_0 == pytest.approx(sw.signals["soc"][-1] - el.SOC_0, rel=0.06)


@pytest.mark.parametrize("fidelity", ["switched", "averaged"])
def test_soc_max_stops_charging(fidelity):
    el = el_with(**SMALL, soc_max=0.5)
    with pytest.warns(PlausibilityWarning, match="reached soc_max"):
        r = dyno(el, fidelity=fidelity)
    s = r.signals
    free = dyno(el_with(**SMALL), fidelity=fidelity)
    assert free.signals["soc"][-1] > 0.6  # without the limit the battery charges past soc_max
    # charging stops at soc_max: the SOC overshoots by the charge left in L_f and C_out when the converter is
    # disabled (measured 2e-4 of SOC); tolerance 5e-3
    assert np.max(s["soc"]) < 0.5 + 5e-3
    assert limit_fractions(r, window=False)["soc_limited_fraction"] > 0.3
    assert np.max(np.abs(s["p_out"][s["t_s"] > 0.25])) < 0.05 * np.max(free.signals["p_out"])  # no more charging


def test_ocv_csv(tmp_path):
    f = tmp_path / "ocv.csv"
    f.write_text("soc,ocv_v\n" + "\n".join(f"{a},{b}" for a, b in zip(SOC, OCV)) + "\n", encoding="utf-8")
    assert read_ocv_table(f) == (SOC, OCV)
    el = el_with(Q_bat=1e-3, SOC_0=0.3, ocv_table=str(f))
    assert el.ocv_soc == SOC and el.ocv_v == OCV
    again = make_electrical(el.model_dump())  # re-validating a dumped set reads the same table
    assert again == el


@pytest.mark.parametrize(
    "text, part",
    [
        ("soc,ocv_v\n0,11\n0.5,x\n1,13\n", "cannot parse"),
        ("soc,ocv_v\n0,11,1\n1,13,2\n", "exactly 2 columns"),
        ("soc,ocv_v\n0,11\n0.6,12\n0.5,12.5\n1,13\n", "increase strictly"),
        ("soc,ocv_v\n0,11\n0.5,12.5\n1,12\n", "falls"),
        ("soc,ocv_v\n", "no data rows"),
        ("soc,ocv_v\n0,11\n1.5,13\n", "outside"),
    ],
)
def test_bad_ocv_csv_refused(tmp_path, text, part):
    f = tmp_path / "ocv.csv"
    f.write_text(text, encoding="utf-8")
    with pytest.raises(ParameterError, match=part) as e:
        el_with(ocv_table=str(f))
    assert "\n" not in str(e.value) and "x\n" not in str(e.value)  # one line, no file content


def test_ocv_refusals(tmp_path):
    with pytest.raises(ParameterError, match="does not exist"):
        el_with(ocv_table=str(tmp_path / "none.csv"))
    with pytest.raises(ParameterError, match="not a regular file"):
        el_with(ocv_table=str(tmp_path))
    with pytest.raises(ParameterError, match="both ocv_soc"):
        el_with(ocv_soc=SOC)
    with pytest.raises(ParameterError, match="one OCV per SOC"):
        el_with(ocv_soc=SOC, ocv_v=OCV[:-1])
    with pytest.raises(ParameterError, match="battery model"):
        el_with(store="supercap", ocv_soc=SOC, ocv_v=OCV)
    with pytest.raises(ParameterError, match="not finite"):
        el_with(ocv_soc=SOC, ocv_v=(11.0, float("nan"), 12.0, 12.5, 13.0))


def test_default_store_unchanged():
    # no table: the battery keeps its constant V_oc (the kernels' default path, bit for bit: test_chain_limits.py)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        r = dyno(EL, duration=0.05)
    assert np.all(r.signals["v_oc"] == EL.V_oc)
