"""Semi-active damping laws (theory §10.8): passivity of every law, the closed forms, the CLI forms, refusals."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from regensus.errors import SettingsError
from regensus.mechanics.control_laws import LAWS, DampingLaw, parse_law

speeds = st.floats(min_value=-5.0, max_value=5.0, allow_nan=False)


@settings(max_examples=200, deadline=None, derandomize=True)
@given(
    v_s=speeds, v_u=speeds, a_s=st.floats(min_value=-50, max_value=50, allow_nan=False), law=st.sampled_from(list(LAWS))
)
def test_every_law_is_passive_and_bounded(v_s, v_u, a_s, law):
    # oracle: passivity by definition — c in [c_min, c_max] with c_min >= 0, so the damper power F ṡ = c ṡ² >= 0
    gains = tuple(1500.0 for _ in LAWS[law])
    lw = DampingLaw(law, gains, c_min=100.0, c_max=1500.0 if law == "add" else 3000.0)  # add:G's c_max is G
    c = float(lw.damping(v_s, v_u, a_s))
    assert lw.c_min <= c <= lw.c_max
    assert c * (v_u - v_s) ** 2 >= 0.0


def test_skyhook_gives_the_sky_force_where_it_can():
    # oracle: the definition F = c ṡ = −c_sky v_s where that c lies within the bounds (Karnopp 1974)
    lw = DampingLaw("skyhook", (2500.0,), c_min=0.0, c_max=1e5)
    v_s, v_u = np.array([0.3, -0.2]), np.array([-0.1, 0.4])  # body moving against the stroke: realisable
    c = lw.damping(v_s, v_u)
    np.testing.assert_allclose(c * (v_u - v_s), -2500.0 * v_s, rtol=1e-14)
    # body moving with the stroke: the wanted force would push — the law falls back to c_min
    assert float(lw.damping(0.3, 0.5)) == 0.0


def test_groundhook_hybrid_and_add():
    # oracle: the definitions — groundhook −F = −c_gnd v_u on the wheel; hybrid the sum of both wanted forces;
    # add: c_max when a_s ṡ < 0
    g = DampingLaw("groundhook", (1800.0,), c_max=1e5)
    v_s, v_u = 0.05, 0.35
    assert float(g.damping(v_s, v_u)) * (v_u - v_s) == pytest.approx(1800.0 * v_u, rel=1e-14)
    h = DampingLaw("hybrid", (1000.0, 500.0), c_max=1e5)
    assert float(h.damping(-0.2, 0.1)) * 0.3 == pytest.approx(-1000.0 * -0.2 + 500.0 * 0.1, rel=1e-14)
    a = DampingLaw("add", (4000.0,), c_min=200.0)
    assert float(a.damping(0.0, 0.1, -3.0)) == 4000.0 and float(a.damping(0.0, 0.1, 3.0)) == 200.0
    assert a.c_max == 4000.0


def test_cli_forms_and_refusals():
    assert parse_law("skyhook:2500").gains == (2500.0,)
    assert parse_law("hybrid:1000:500").gains == (1000.0, 500.0)
    for bad, msg in (
        ("sky:1", "cannot read the damping law"),
        ("skyhook", "takes 1 gain"),
        ("hybrid:1", "takes 2 gain"),
        ("skyhook:-5", "must be in \\[0"),
        ("skyhook:nan", "must be in \\[0"),
        ("skyhook:abc", "must be a number"),
    ):
        with pytest.raises(SettingsError, match=msg):
            parse_law(bad)
    with pytest.raises(SettingsError, match="must not exceed"):
        DampingLaw("skyhook", (1.0,), c_min=10.0, c_max=1.0)


def test_a_law_on_the_chain_pinned_to_one_value_is_the_constant_reference():
    # oracle: a skyhook law whose bounds are both 1000 N·s/m always asks 1000: the chain run (reference updated
    # every 1 ms from the measured signals) equals the constant:1000 run bit for bit (the blocked kernel is the
    # unblocked one, tests/test_chain_progress.py); and parse_control reads the law forms
    from regensus.harvesting.chain import simulate_harvester
    from regensus.harvesting.references import ConstantDamping, law_control, parse_control
    from regensus.mechanics.quarter_car import QuarterCar
    from regensus.parameters.presets import electrical_parameters
    from regensus.roads import Sine

    car, el = QuarterCar.from_preset("li2019_rig"), electrical_parameters("li2019_rig")
    road = Sine(0.008, 3.0)
    pinned = law_control(DampingLaw("skyhook", (2500.0,), c_min=1000.0, c_max=1000.0))
    a = simulate_harvester(car, el, road, pinned, 0.3)
    b = simulate_harvester(car, el, road, ConstantDamping(1000.0), 0.3)
    np.testing.assert_array_equal(a.to_dataframe().to_numpy(), b.to_dataframe().to_numpy())
    assert "skyhook" in parse_control("skyhook:2500").describe()
    with pytest.raises(SettingsError, match="semi-active law"):
        parse_control("skyhock:2500")
