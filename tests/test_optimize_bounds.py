"""Optimisation results say where they are: an optimum on a bound is flagged (and warned), the goal's terms add up."""

from __future__ import annotations

import warnings

import pytest

from regensus.design.optimize import BOUND_TOLERANCE, HarmonicGoal, grid_search, variable_label
from regensus.errors import PlausibilityWarning


def _grid(frequency_hz, weights, low=0.0, high=20000.0, n=401):
    goal = HarmonicGoal(name="t", frequency_hz=frequency_hz, weights=weights, variables={"c_s": (low, high)})
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = grid_search(goal, n)
    return res, [str(w.message) for w in caught if issubclass(w.category, PlausibilityWarning)]


def test_optimum_on_the_lower_bound_is_flagged_and_warned():
    res, warned = _grid(1.0, (6.3e4, 3.4e4, 0.0))
    assert res.x[0] == 0.0 and res.on_bound == {"c_s": "lower"}
    assert res.to_dict()["on_bound"] == {"c_s": "lower"}
    assert len(warned) == 1 and "lower bound" in warned[0] and "physical limit" in warned[0]


def test_optimum_on_the_upper_bound_is_flagged():
    res, warned = _grid(1.0, (1e3, 3.4e4, 0.0))
    assert res.on_bound == {"c_s": "upper"} and "widen it" in warned[0]


def test_interior_optimum_is_not_flagged():
    res, warned = _grid(10.0, (6.3e4, 3.4e4, 0.0))
    lo, hi = res.bounds[0]
    assert lo + BOUND_TOLERANCE * (hi - lo) < res.x[0] < hi - BOUND_TOLERANCE * (hi - lo)
    assert res.on_bound == {} and warned == []


@pytest.mark.parametrize("weights", [(6.3e4, 3.4e4, 0.0), (6.3e4, 3.4e4, 1e-2)])
def test_goal_terms_add_up_to_the_goal(weights):
    # oracle: the definition J = −r1 η² + r2 ⟨z̈_s²⟩ + r3 ⟨F_t²⟩ with the RMS values the result reports (rounding)
    res, _ = _grid(10.0, weights)
    t = res.goal_terms
    assert t["efficiency_term"] + t["comfort_term"] + t["road_holding_term"] == pytest.approx(res.goal, rel=1e-9)


def test_axis_label_names_the_variable_and_its_unit():
    assert variable_label("c_s") == "c_s [N·s/m]" and variable_label("m_s") == "m_s [kg]"
