"""Help texts show their units as written, and ``--version`` prints the installed version."""

from importlib import metadata

import pytest
from typer.testing import CliRunner

from regensus.cli import app

runner = CliRunner()


def _help(*args):
    res = runner.invoke(app, [*args, "--help"])
    assert res.exit_code == 0, res.output
    return " ".join(res.output.split())  # join wrapped lines


@pytest.mark.parametrize(
    "command, text",
    [
        (["harmonic"], "road displacement amplitude [m]"),
        (["harmonic"], "excitation frequency [Hz]"),
        (["random"], "vehicle speed [m/s]; km/h with the suffix kmh (60kmh)"),
        (["study", "vehicle"], "a bare number is m/s"),
        (["sensitivity"], "[m/s]; km/h with the suffix kmh"),
        (["loop"], "stroke amplitude [m]"),
        (["simulate"], "simulated time [s]"),
        (["simulate"], "chirp:A:F0:F1:T"),  # not turned into an emoji
        (["study", "rig-efficiency"], "simulated time per point [s]"),
    ],
)
def test_help_keeps_units_and_road_forms(command, text):
    assert text in _help(*command)


def test_version_is_the_installed_one():
    res = runner.invoke(app, ["--version"])
    assert res.exit_code == 0
    assert res.output.strip() == f"regensus {metadata.version('regensus')}"
