"""Human-readable CLI output: tables with a unit column, nested results as tables of their own, never a raw dict."""

from __future__ import annotations

import re

import pytest
from typer.testing import CliRunner

from regensus.cli import app
from regensus.cli.common import key_unit
from regensus.quantities import unit_of_key


@pytest.mark.parametrize(
    ("args", "expect"),
    [
        # the tables show the new names of renamed keys (power_motor_mean_w → power_motor_w, quantities.RENAMED_KEYS)
        (["simulate", "--duration", "2"], [("power_motor_w", "W"), ("road_work_j", "J"), ("tire_load_rms", "N")]),
        (["modes"], [("inertance_kg", "kg"), ("natural_frequencies_hz", "Hz"), ("damping_ratios", "1")]),
        # issue 24: units from the registry (quantities.QUANTITIES), not guessed from a word of the key
        (["response", "--output", "{tmp}"], [("body_acceleration_peak_gain", "1/s²")]),
        (["loop", "-f", "3", "-a", "0.004"], [("equivalent_damping", "N·s/m")]),
        (
            ["optimize", "--case", "wang_1hz", "--generations", "3", "--pop-size", "6", "--grid-points", "11"],
            [("c_s", "N·s/m")],
        ),
        (["harmonic", "-f", "2", "-a", "0.01"], [("power_motor_w", "W"), ("body_acceleration_rms", "m/s²")]),
    ],
)
def test_tables_carry_units_and_no_raw_dicts(args, expect, tmp_path):
    res = CliRunner().invoke(app, [a.replace("{tmp}", str(tmp_path / "out")) for a in args])
    assert res.exit_code == 0, res.output
    out = res.stdout
    assert "{" not in out and "}" not in out and "': " not in out, out  # no printed Python dict
    for key, unit in expect:
        row = next(line for line in out.splitlines() if re.search(rf"\b{re.escape(key)}\b", line))
        assert unit in row, row


def test_unit_of_a_key():
    # the key's suffix names the unit; a quantity name takes its unit from the output table; parameters their own
    assert unit_of_key("power_motor_w") == "W"
    assert unit_of_key("c_t_used_ns_per_m") == "N·s/m"
    assert unit_of_key("body_acceleration_rms") == "m/s²"
    assert unit_of_key("samples") == ""
    assert key_unit("c_s") == "N·s/m"  # not "s": the parameter's own unit wins over the suffix rule
    assert key_unit("L_s") == "H"
