"""OpenCRG files as two-track profiles (regensus.roads.crg, optional extra ``regensus[crg]``: pycrg).

The reader's tests are skipped when pycrg is not installed; the missing-extra refusal is tested always.
Oracle: the elevation grid written into the test's own text (LRFI) CRG file; OpenCRG keeps the grid
in single precision, so values agree to float32 rounding (≤ 4e-9 m for heights ≤ 0.06 m: tolerance 1e-8 m).
"""

import sys

import numpy as np
import pytest

from regensus.errors import InputFileError, SettingsError
from regensus.roads.crg import read_crg
from regensus.roads.two_track import TwoTrackProfile

DU = 0.5  # [m] between cross sections
V = np.array([-1.0, -0.5, 0.0, 0.5, 1.0])  # [m] long sections, right to left
# the grid written into the file: z[i, j] = 0.01 i + 0.001 j [m] at u = DU i, v = V[j]
Z = np.array([[0.01 * i + 0.001 * j for j in range(V.size)] for i in range(6)])


def write_crg(path, z=Z):
    rows = "\n".join("".join(f"{x:10.7f}" for x in r) for r in z)  # LRFI: fixed columns of 10 characters
    path.write_text(
        "$CT\nregensus test road\n$\n$ROAD_CRG\n"
        f"REFERENCE_LINE_INCREMENT = {DU}\nLONG_SECTION_V_RIGHT = {V[0]}\nLONG_SECTION_V_LEFT = {V[-1]}\n"
        f"LONG_SECTION_V_INCREMENT = {V[1] - V[0]}\n$\n$ROAD_CRG_MODS\n$\n$KD_Definition\n#:LRFI\n"
        + "".join(f"D:long section {k + 1},m\n" for k in range(V.size))
        + "$\n$$$$\n"
        + rows
        + "\n",
        encoding="utf-8",
    )
    return path


def test_missing_extra_is_one_line(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "pycrg", None)  # import pycrg raises ImportError
    with pytest.raises(SettingsError, match=r'pip install "regensus\[crg\]"') as e:
        read_crg(write_crg(tmp_path / "road.crg"), 10.0, 1.0)
    assert "\n" not in str(e.value)


def test_tracks_on_long_sections_are_the_file_grid(tmp_path):
    pytest.importorskip("pycrg")
    prof = read_crg(write_crg(tmp_path / "road.crg"), 15.0, 1.0)  # v = ±0.5: the long sections 2 and 4
    assert isinstance(prof, TwoTrackProfile) and prof.speed == 15.0
    np.testing.assert_allclose(prof.distance, DU * np.arange(6), atol=1e-12)
    # oracle: the file's own grid (left v = +0.5 is column 3, right v = −0.5 is column 1); float32 storage
    np.testing.assert_allclose(prof.left, Z[:, 3], atol=1e-8)
    np.testing.assert_allclose(prof.right, Z[:, 1], atol=1e-8)
    assert prof.left[4] == pytest.approx(0.043, abs=1e-8)  # one elevation, typed in from the grid


def test_tracks_between_long_sections_interpolate_linearly(tmp_path):
    pytest.importorskip("pycrg")
    prof = read_crg(write_crg(tmp_path / "road.crg"), 15.0, 1.5)  # v = ±0.75: half-way between sections
    # oracle: OpenCRG interpolates the grid linearly across: the mean of the neighbouring long sections
    np.testing.assert_allclose(prof.left, 0.5 * (Z[:, 3] + Z[:, 4]), atol=1e-8)
    np.testing.assert_allclose(prof.right, 0.5 * (Z[:, 0] + Z[:, 1]), atol=1e-8)


def test_bad_inputs_are_one_line(tmp_path):
    pytest.importorskip("pycrg")
    road = write_crg(tmp_path / "road.crg")
    bad = tmp_path / "bad.crg"
    bad.write_text("secret line of the file\n", encoding="utf-8")
    cases = [
        (lambda: read_crg(tmp_path / "none.crg", 10.0, 1.0), InputFileError, "does not exist"),
        (lambda: read_crg(tmp_path, 10.0, 1.0), InputFileError, "is a folder"),
        (lambda: read_crg(bad, 10.0, 1.0), InputFileError, "not an OpenCRG file"),
        (lambda: read_crg(road, 10.0, 2.5), SettingsError, "give a track width up to 2 m"),
        (lambda: read_crg(road, 0.0, 1.0), SettingsError, "speed"),
        (lambda: read_crg(road, 10.0, -1.0), SettingsError, "track width"),
    ]
    for call, kind, words in cases:
        with pytest.raises(kind) as e:
            call()
        msg = str(e.value)
        assert words in msg and "\n" not in msg, msg
        assert "secret" not in msg  # never echo the file's contents


def test_nan_on_a_track_is_refused(tmp_path):
    pytest.importorskip("pycrg")
    z = Z.copy()
    z[2, 3] = np.nan  # an inner NaN on the left track (v = +0.5): not a border value OpenCRG fills
    p = tmp_path / "nan.crg"
    write_crg(p, z)
    text = p.read_text(encoding="utf-8").replace("       nan", " *missing*")
    p.write_text(text, encoding="utf-8")
    # OpenCRG fills NaN at the borders only; an inner one makes the interpolated surface NaN next to it
    with pytest.raises(InputFileError, match="no finite elevation on the left track") as e:
        read_crg(p, 10.0, 1.0)
    assert "\n" not in str(e.value)


def test_cli_simulates_a_vehicle_on_a_crg_road(tmp_path):
    """``simulate --preset generic_sedan_emd --road crg:FILE:SPEED``: the file's two tracks drive the car (front track
    width), the ledger closes (its own bound, checked by the run) and a flat file harvests nothing."""
    pytest.importorskip("pycrg")
    from cli_helpers import run_error, run_json

    u = 0.1 * np.arange(200)  # 20 m of road
    z = np.array([[0.005 * np.sin(2 * np.pi * x / 2.0 + 0.3 * j) for j in range(V.size)] for x in u])
    path = tmp_path / "wavy.crg"
    text = write_crg(path, z).read_text().replace(f"REFERENCE_LINE_INCREMENT = {DU}", "REFERENCE_LINE_INCREMENT = 0.1")
    path.write_text(text, encoding="utf-8")
    out = run_json("simulate", "--preset", "generic_sedan_emd", "--road", f"crg:{path}:10", "--duration", "1", "--json")
    assert out["power_motor_mean_w"] > 0.0 and out["energy_relative_residual"] < 1e-9
    assert "\n" not in run_error("simulate", "--preset", "generic_sedan_emd", "--road", f"crg:{path}", "--json")
