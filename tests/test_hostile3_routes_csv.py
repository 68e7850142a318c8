"""Third hostile pass (issue 20, part B): routes and the numeric CSV files, replayed through the real CLI.

Each case is CLI arguments (in-process, typer's runner) and the expected outcome: exit 0 with a value checked
against an oracle, or exit 2 with one stderr line holding a substring and no traceback, or a warning. The
oracles: the same numbers with and without a byte-order mark or header (rel 1e-15), the converged route energy
(the rate refined until it no longer changes), the first-order hold's own sinc⁴ loss, the spectral mean power.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from regensus.cli import app
from regensus.errors import ParameterError
from regensus.parameters.electrical import make_electrical
from regensus.parameters.presets import load_preset

runner = CliRunner()


def invoke(*args):
    """(exit code, parsed JSON or None, stderr lines) of ``regensus ARGS --json``."""
    res = runner.invoke(app, [*map(str, args), "--json"])
    lines = [ln for ln in res.stderr.strip().splitlines() if ln]
    out = json.loads(res.stdout) if res.exit_code == 0 else None
    assert "Traceback" not in res.output, res.output
    return res.exit_code, out, lines


def refused(needle, *args):
    """Exit 2, exactly one stderr line holding ``needle``."""
    code, _, lines = invoke(*args)
    assert code == 2 and len(lines) == 1 and needle in lines[0], (code, lines)
    return lines[0]


# ============================================================================ the numeric CSV readers
# Every reader of a numeric CSV: how to run it on a file, the value of the run, and its table's columns.
PROFILE_D = np.round(np.arange(0.0, 20.0 + 1e-9, 0.05), 2)  # 401 points, 5 cm apart [m]
PROFILE_H = np.round(0.01 * np.sin(2 * np.pi * PROFILE_D / 5.0), 6)  # a 5 m wave, 10 mm [m]
TRACE_T = np.arange(0.0, 11.0)  # [s]
TRACE_U = np.round(np.r_[np.linspace(0, 15, 6), np.linspace(12, 0, 5)], 3)  # up to 15 m/s, then a stop [m/s]
OCV_ROWS = np.array([[0.0, 11.0], [0.25, 11.8], [0.5, 12.2], [0.75, 12.6], [1.0, 13.5]])
MAP_ROWS = np.array([[-1.0, -1500.0], [-0.25, -500.0], [0.25, 500.0], [1.0, 1500.0]])


def _route(tmp_path, body: str) -> str:
    p = tmp_path / "route.toml"
    p.write_text(body, encoding="utf-8")
    return str(p)


def _run_route_profile(tmp_path, csv):
    return invoke("route", _route(tmp_path, f'[[segment]]\nprofile = "{csv}"\nspeed_m_s = 10.0\n'))


def _run_route_trace(tmp_path, csv):
    return invoke("route", _route(tmp_path, f'[[segment]]\nspeed_trace = "{csv}"\nroad_class = "C"\n'))


def _run_simulate_csv(tmp_path, csv):
    return invoke("simulate", "-p", "li2019_car", "--road", f"csv:{csv}:10", "--duration", "1.5")


def _run_simulate_csv3(tmp_path, csv):
    return invoke("simulate", "-p", "generic_sedan_emd", "--road", f"csv:{csv}:10", "--duration", "1.5")


def _run_iri(tmp_path, csv):
    return invoke("iri", csv)


def _run_loop(tmp_path, csv):
    return invoke("loop", "--frequency", "3", "--amplitude", "0.004", "--set", f"damper_map={csv}")


def _run_ocv(tmp_path, csv):
    """The OCV table through the electrical parameters (the API: ``--set ocv_table`` is a string option the
    CLI's ``--set`` does not take yet)."""
    el = load_preset("li2019_rig").electrical
    try:
        e = make_electrical({**el.model_dump(), "ocv_table": csv})
    except ParameterError as exc:
        return 2, None, [str(exc)]
    return 0, {"ocv": [*e.ocv_soc, *e.ocv_v]}, []


READERS = {
    # name: (run, columns, header, value of a run)
    "route-profile": (_run_route_profile, np.c_[PROFILE_D, PROFILE_H], "distance_m,height_m", "energy_wh"),
    "route-profile-3": (
        _run_route_profile,
        np.c_[PROFILE_D, PROFILE_H, 0.5 * PROFILE_H],
        "distance_m,left_m,right_m",
        "energy_wh",
    ),
    "route-trace": (_run_route_trace, np.c_[TRACE_T, TRACE_U], "time_s,speed_m_s", "energy_wh"),
    "simulate-csv": (_run_simulate_csv, np.c_[PROFILE_D, PROFILE_H], "distance_m,height_m", "power_motor_mean_w"),
    "simulate-csv-3": (
        _run_simulate_csv3,
        np.c_[PROFILE_D, PROFILE_H, 0.5 * PROFILE_H],
        "distance_m,left_m,right_m",
        "power_motor_mean_w",
    ),
    "iri": (_run_iri, np.c_[PROFILE_D, PROFILE_H], "distance_m,height_m", "iri_m_per_km"),
    "damper-map": (_run_loop, MAP_ROWS, "velocity_m_s,force_n", "work_passive_j"),
    "ocv-table": (_run_ocv, OCV_ROWS, "soc,ocv_v", "ocv"),
}
#: readers whose file must have a header (the damper map's 'velocity_m_s,force_n')
HEADER_REQUIRED = {"damper-map"}


def _rows(cols: np.ndarray, sep: str = ",") -> list[str]:
    return [sep.join(f"{x:.10g}" for x in row) for row in cols]


def _write(tmp_path, name: str, data: bytes) -> str:
    p = tmp_path / name
    p.write_bytes(data)
    return str(p)


_REFERENCE: dict[str, object] = {}


def reference(reader: str, tmp_path_factory):
    """The reader's value on the plain file (header, UTF-8, no mark), computed once."""
    if reader not in _REFERENCE:
        run, cols, header, key = READERS[reader]
        folder = tmp_path_factory.mktemp(reader)
        text = "\n".join([header, *_rows(cols)]) + "\n"
        code, out, lines = run(folder, _write(folder, "plain.csv", text.encode()))
        assert code == 0, lines
        _REFERENCE[reader] = out[key]
    return _REFERENCE[reader]


def _same(reader, value, ref):
    # oracle: the same numbers as the plain file; a mark, a header, comments or separators change no number,
    # so the runs agree to rounding (rel 1e-15; the arrays read are equal)
    if isinstance(ref, list):
        np.testing.assert_allclose(value, ref, rtol=1e-15, atol=0)
    else:
        assert value == pytest.approx(ref, rel=1e-15, abs=0)


# Variants of the file that must give the same numbers (or, for a reader that needs a header, a refusal).
SAME_VARIANTS = {
    "bom-no-header": lambda h, rows: b"\xef\xbb\xbf" + ("\n".join(rows) + "\n").encode(),
    "bom-header": lambda h, rows: b"\xef\xbb\xbf" + ("\n".join([h, *rows]) + "\n").encode(),
    "no-header": lambda h, rows: ("\n".join(rows) + "\n").encode(),
    "crlf-comments-blank": lambda h, rows: (
        "# a comment line\r\n\r\n" + "\r\n".join([h, *[r + "  # trailing note" for r in rows]]) + "\r\n\r\n"
    ).encode(),
    "tabs-no-final-newline": lambda h, rows: "\n".join(
        [h.replace(",", "\t"), *[r.replace(",", "\t") for r in rows]]
    ).encode(),
    "excel-sep-line-quoted": lambda h, rows: (
        "\n".join(
            [
                "sep=,",
                ",".join(f'"{c}"' for c in h.split(",")),
                *[",".join(f'"{c}"' for c in r.split(",")) for r in rows],
            ]
        )
    ).encode(),
    "utf8-header-with-units": lambda h, rows: ("\n".join(["distance (m) – höhe (m) °", *rows]) + "\n").encode("utf-8"),
}


@pytest.mark.parametrize("variant", list(SAME_VARIANTS))
@pytest.mark.parametrize("reader", list(READERS))
def test_same_numbers_whatever_the_mark_header_and_separators(tmp_path, tmp_path_factory, reader, variant):
    run, cols, header, key = READERS[reader]
    data = SAME_VARIANTS[variant](header, _rows(cols))
    code, out, lines = run(tmp_path, _write(tmp_path, "f.csv", data))
    if reader in HEADER_REQUIRED and variant in ("bom-no-header", "no-header", "utf8-header-with-units"):
        assert code == 2 and len(lines) == 1 and "the header must be 'velocity_m_s,force_n'" in lines[0], lines
        return
    assert code == 0, lines
    _same(reader, out[key], reference(reader, tmp_path_factory))


def _latin1(h, rows):
    return ("\n".join(["# Profil gemessen am Straßenrand, Höhe in m", h, *rows]) + "\n").encode("latin-1")


REFUSED_VARIANTS = {
    # variant: (file content from header and rows, substring of the one-line refusal)
    "latin-1": (_latin1, "is not UTF-8 text"),
    "utf-16": (lambda h, rows: ("\n".join([h, *rows]) + "\n").encode("utf-16"), "UTF-16, not UTF-8"),
    "binary": (lambda h, rows: b"\x00\x01\x02\x03PK\x05\x06" * 20, "NUL bytes"),
    "empty": (lambda h, rows: b"", "no rows of numbers"),
    "header-only": (lambda h, rows: (h + "\n").encode(), "no rows of numbers"),
    "nan": (lambda h, rows: "\n".join([h, rows[0], "nan," + rows[1].split(",", 1)[1], *rows[2:]]).encode(), "finite"),
    "inf": (
        lambda h, rows: "\n".join([h, *rows[:-1], rows[-1].split(",")[0] + ",inf" * (rows[-1].count(","))]).encode(),
        "finite",
    ),
    "empty-cell": (
        lambda h, rows: "\n".join([h, rows[0], rows[1].split(",")[0] + ",", *rows[2:]]).encode(),
        "empty cell",
    ),
    "second-header": (
        lambda h, rows: "\n".join([h, "m,m" + ",m" * (rows[0].count(",") - 1), *rows]).encode(),
        "only the first line may be a header",
    ),
    "mixed-first-line": (lambda h, rows: "\n".join(["0,abc", *rows]).encode(), "a header line has no numbers"),
    "decimal-commas": (lambda h, rows: "\n".join([h, *rows, "1000,5;0"]).encode(), "separated by ';'"),
    "semicolons": (lambda h, rows: "\n".join([h, *[r.replace(",", ";") for r in rows]]).encode(), "separated by ';'"),
    "column-count": (lambda h, rows: "\n".join([h, *rows[:2], rows[2] + ",7,8", *rows[3:]]).encode(), "columns"),
    "missing": (None, "does not exist"),
}


@pytest.mark.parametrize("variant", list(REFUSED_VARIANTS))
@pytest.mark.parametrize("reader", list(READERS))
def test_bad_files_are_refused_in_one_line_naming_the_file(tmp_path, reader, variant):
    run, cols, header, key = READERS[reader]
    make, needle = REFUSED_VARIANTS[variant]
    path = str(tmp_path / "absent.csv") if make is None else _write(tmp_path, "f.csv", make(header, _rows(cols)))
    code, _, lines = run(tmp_path, path)
    if reader in HEADER_REQUIRED and variant == "mixed-first-line":
        needle = "the header must be"
    if reader in HEADER_REQUIRED and variant == "empty":
        needle = "is empty: give the header"
    assert code == 2 and len(lines) == 1, (code, lines)
    assert needle in lines[0] and ("absent.csv" in lines[0] or "f.csv" in lines[0]), lines[0]
    assert "Straßenrand" not in lines[0] and "abc" not in lines[0]  # never the file's content


ORDER_NEEDLES = {
    "route-profile": "strictly increasing",
    "route-profile-3": "strictly increasing",
    "route-trace": "strictly increasing",
    "simulate-csv": "strictly increasing",
    "simulate-csv-3": "strictly increasing",
    "iri": "increasing",
    "damper-map": "strictly increasing",
    "ocv-table": "increase strictly",
}


@pytest.mark.parametrize("reader", list(READERS))
def test_first_column_out_of_order_is_refused(tmp_path, reader):
    run, cols, header, key = READERS[reader]
    bad = cols.copy()
    bad[[-2, -1], 0] = bad[[-1, -2], 0]  # the last two rows swap their first column
    code, _, lines = run(tmp_path, _write(tmp_path, "f.csv", ("\n".join([header, *_rows(bad)]) + "\n").encode()))
    assert code == 2 and len(lines) == 1 and ORDER_NEEDLES[reader] in lines[0], lines


ONE_ROW = {
    "route-profile": (2, "fewer than 2"),
    "route-profile-3": (2, "fewer than 2"),
    "route-trace": (2, "fewer than 2"),
    "simulate-csv": (2, "fewer than 2"),
    "simulate-csv-3": (2, "fewer than 2"),
    "iri": (2, "fewer than 2"),
    "damper-map": (0, None),  # one point and the inserted (0, 0): a map
    "ocv-table": (2, "at least 2 points"),
}


@pytest.mark.parametrize("reader", list(READERS))
def test_one_data_row(tmp_path, reader):
    run, cols, header, key = READERS[reader]
    code, out, lines = run(tmp_path, _write(tmp_path, "f.csv", f"{header}\n{_rows(cols)[-1]}\n".encode()))
    want, needle = ONE_ROW[reader]
    assert code == want, lines
    if needle:
        assert len(lines) == 1 and needle in lines[0], lines
    else:  # oracle: the map (0, 0)–(1, 1500) is c = 1500 N·s/m: the loop's work is π c ω a² (rel 1e-6)
        assert out[key] == pytest.approx(math.pi * 1500.0 * 6 * math.pi * 0.004**2, rel=1e-6)


# ============================================================================ route files
def route(tmp_path, body: str, *extra) -> tuple[int, dict | None, list[str]]:
    (tmp_path / "p.csv").write_text("\n".join(["distance_m,height_m", *_rows(np.c_[PROFILE_D, PROFILE_H])]) + "\n")
    (tmp_path / "t.csv").write_text("\n".join(["time_s,speed_m_s", *_rows(np.c_[TRACE_T, TRACE_U])]) + "\n")
    return invoke("route", _route(tmp_path, body), *extra)


ISO = 'road_class = "C"\nspeed_m_s = 20.0\nlength_m = 1000.0\n'
PROF = 'profile = "p.csv"\nspeed_m_s = 10.0\n'
TRACE = 'speed_trace = "t.csv"\nroad_class = "C"\n'

ROUTE_REFUSALS = [
    # (route file, substring of the one-line refusal)
    (f"[[segment]]\n{ISO}seed = 3\n", "'seed' is not read by an ISO segment"),
    (f"[[segment]]\n{PROF}tracks = 'independent'\n", "'tracks' is not read by a profile segment"),
    (f"[[segment]]\n{PROF}seed = 4\n", "'seed' is not read by a profile segment"),
    (f"[[segment]]\n{PROF}road_class = 'C'\n", "'road_class' is not read by a profile segment"),
    (f"[[segment]]\n{PROF}length_m = 20.0\n", "'length_m' is not read by a profile segment"),
    (f"[[segment]]\n{TRACE}speed_m_s = 20.0\n", "'speed_m_s' is not read by a speed_trace segment"),
    (f"[[segment]]\n{TRACE}length_km = 2.0\n", "'length_km' is not read by a speed_trace segment"),
    (f"seed = 1\n[[segment]]\n{ISO}", "'seed' (the seeds of the speed-trace"),
    (f"sample_rate_hz = 2000\n[[segment]]\n{ISO}", "'sample_rate_hz' (the time step"),
    (f"tracks = 'identical'\n[[segment]]\n{PROF}", "'tracks' (the coherence"),
    (f"[[segment]]\n{ISO}sped_m_s = 3\n", "sped_m_s"),
    (f"[[segment]]\nlabel = 'x'\n{ISO.replace('20.0', '0.0')}", "speed must be > 0"),
    (f"[[segment]]\n{ISO.replace('20.0', '-5.0')}", "greater than or equal to 0"),
    (f"[[segment]]\n{ISO.replace('20.0', '200.0')}", "less than or equal to 150"),
    (f"[[segment]]\n{ISO.replace('20.0', 'nan')}", "finite"),
    (f"[[segment]]\n{ISO.replace('1000.0', '0.0')}", "greater than 0"),
    (f"[[segment]]\n{ISO.replace('C', 'Z')}", "road_class must be one of"),
    (f"[[segment]]\n{ISO}tracks = 'sideways'\n", "tracks"),
    (f"[[segment]]\n{TRACE}seed = -1\n", "greater than or equal to 0"),
    (f"sample_rate_hz = 10\n[[segment]]\n{PROF}", "greater than or equal to 50"),
    (f"sample_rate_hz = 30000\n[[segment]]\n{PROF}", "less than or equal to 20000"),
    ("[[segment]]\nprofile = 'none.csv'\nspeed_m_s = 10.0\n", "does not exist"),
    ("[[segment]]\nprofile = ''\nspeed_m_s = 10.0\n", "at least 1 character"),
    (f"[[segment]]\n{PROF}speed_trace = 't.csv'\n", "not both"),
    (f"[[segment]]\n{ISO}speed_km_h = 72.0\n", "speed_m_s or speed_km_h, not both"),
    ("title = 'empty'\n", "no segments"),
    ("[[segment]]\nlabel = 'only a label'\n", "an ISO segment needs road_class"),
    (f"[[segment]]\n{PROF.replace('speed_m_s = 10.0', 'speed_km_h = 600')}", "less than or equal to 540"),
    (f"[[segment]]\n{ISO}label = {'x' * 300!r}\n", "at most 200 characters"),
    ("consumption_wh_per_km = -3\n[[segment]]\n" + ISO, "greater than 0"),
]


@pytest.mark.parametrize("body, needle", ROUTE_REFUSALS)
def test_route_refusals(tmp_path, body, needle):
    code, _, lines = route(tmp_path, body)
    assert code == 2 and len(lines) == 1 and needle in lines[0], (code, lines)


def test_refusal_names_the_segment_and_what_its_kind_takes(tmp_path):
    code, _, lines = route(tmp_path, f"[[segment]]\n{ISO}\n[[segment]]\nlabel = 'hump'\n{PROF}tracks = 'identical'\n")
    assert (
        code == 2 and "segment 2 ('hump')" in lines[0] and "it takes label, profile, speed_m_s, speed_km_h" in lines[0]
    )


# ---------------------------------------------------------------------------- sample rate of a route
def _sharp(tmp_path):
    d = np.round(np.arange(0.0, 20.0 + 1e-9, 0.01), 2)
    h = np.where((d > 5.0) & (d < 5.3), 0.02, 0.0)  # a 20 mm × 0.3 m plate, 1 cm spacing
    (tmp_path / "sharp.csv").write_text("\n".join(["d,h", *_rows(np.c_[d, h])]) + "\n")


@pytest.mark.parametrize("fs", [50, 500, 999])
def test_profile_below_its_rate_is_refused_naming_rate_and_option(tmp_path, fs):
    # before: 50 Hz gave 0.0436 Wh, 500 Hz 0.0848 Wh against the converged 0.08836 Wh, silently
    _sharp(tmp_path)
    msg = refused(
        "use a sample rate of at least 1000 Hz: set sample_rate_hz",
        "route",
        _route(tmp_path, f"sample_rate_hz = {fs}\n[[segment]]\nprofile = 'sharp.csv'\nspeed_m_s = 10.0\n"),
    )
    assert "segment 1" in msg


def test_profile_route_energy_converges(tmp_path):
    _sharp(tmp_path)
    e = {}
    for fs in (1000, 4000):
        code, out, _ = invoke(
            "route", _route(tmp_path, f"sample_rate_hz = {fs}\n[[segment]]\nprofile = 'sharp.csv'\nspeed_m_s = 10.0\n")
        )
        assert code == 0
        e[fs] = out["energy_wh"]
    # oracle: the converged energy. At u/Δd = 1000 Hz every profile point is a sample, so the first-order hold is
    # the profile itself, as at 4000 Hz: the two agree to rounding (measured 7e-14; tolerance 1e-9)
    assert e[1000] == pytest.approx(e[4000], rel=1e-9)


def _trace_energy(tmp_path, fs):
    return route(tmp_path, f"sample_rate_hz = {fs}\n[[segment]]\n{TRACE}")


def test_trace_below_nyquist_is_refused(tmp_path):
    code, _, lines = _trace_energy(tmp_path, 80)
    # content up to 2.83 cycles/m × 15 m/s = 42.45 Hz: the rate needed is 84.9 Hz
    assert code == 2 and len(lines) == 1 and "at least 84.9 Hz: set sample_rate_hz" in lines[0], lines


def test_trace_near_nyquist_warns_with_the_loss_it_has(tmp_path):
    code, low, lines = _trace_energy(tmp_path, 100)
    assert code == 0
    warn = [w for w in low["warnings"] if "wheel hop" in w]
    assert len(warn) == 1 and "route segment 'segment 1'" in warn[0]
    kept = float(warn[0].split("keeps about ")[1].split("%")[0]) / 100
    _, ref, _ = _trace_energy(tmp_path, 2000)  # converged: 2000 Hz and 4000 Hz agree within 1e-4
    ratio = low["energy_wh"] / ref["energy_wh"]
    # oracle: the first-order hold's sinc⁴(f/fs) at the wheel hop (the warning's estimate) bounds the loss of a
    # broadband harvest from below in size (the harvest spreads below the hop): measured 0.95 against 0.93
    assert kept - 0.005 <= ratio < 1.0 and ratio < 0.99


def test_trace_at_the_default_rate_is_converged_and_silent(tmp_path):
    code, out, _ = _trace_energy(tmp_path, 1000)
    _, ref, _ = _trace_energy(tmp_path, 2000)
    assert not [w for w in out["warnings"] if "wheel hop" in w]
    # oracle: the converged energy; the hold keeps sinc⁴(11.5/1000) = 99.9 % (tolerance 0.3 %)
    assert out["energy_wh"] == pytest.approx(ref["energy_wh"], rel=3e-3)


# ---------------------------------------------------------------------------- plausibility per segment
@pytest.mark.parametrize("preset", ["generic_sedan_emd", "li2019_car"])
def test_class_h_at_40_m_s_warns_lift_off_per_segment(tmp_path, preset):
    # before: 815 kW and a tire-load RMS 10.8× the static load without a warning on the vehicle
    code, out, _ = route(
        tmp_path, "[[segment]]\nlabel = 'rough'\nroad_class = 'H'\nspeed_m_s = 40\nlength_m = 500\n", "-p", preset
    )
    assert code == 0
    lift = [w for w in out["warnings"] if "tire leaves the road" in w]
    assert len(lift) == 1 and lift[0].startswith(f"{preset}: route segment 'rough': ISO 8608 class H at 40 m/s")
    # oracle: the warning's criterion, 3σ of the dynamic load over the static load, from the route's own ratio
    assert 3 * out["tire_load_rms_ratio_max"] > 1
    assert any("beyond a typical travel" in w for w in out["warnings"])


def test_smooth_iso_segment_is_silent(tmp_path):
    code, out, _ = route(tmp_path, f"[[segment]]\n{ISO}")
    assert code == 0 and out["warnings"] == []


def test_speed_beyond_a_road_vehicle_warns(tmp_path):
    code, out, _ = route(tmp_path, "[[segment]]\nroad_class = 'A'\nspeed_m_s = 100\nlength_m = 1000\n")
    assert code == 0 and any("beyond a road vehicle's" in w and "route segment" in w for w in out["warnings"])


def test_iso_segment_is_the_spectral_mean(tmp_path):
    from regensus.analysis.vehicle import vehicle_random_road_statistics
    from regensus.mechanics.vehicle import Vehicle

    code, out, _ = route(tmp_path, f"[[segment]]\n{ISO}")
    s = vehicle_random_road_statistics(Vehicle.from_preset("generic_sedan_emd"), "C", 20.0, "isotropic")
    # oracle: E = P̄ L / u with the spectral mean power (rounding only, rel 1e-12)
    assert out["energy_wh"] == pytest.approx(s.power_motor_w * 50.0 / 3600.0, rel=1e-12)


def test_quarter_car_iso_segment_is_randoms_mean(tmp_path):
    code, out, _ = route(tmp_path, f"[[segment]]\n{ISO}", "-p", "li2019_car")
    c2, rnd, _ = invoke("random", "-p", "li2019_car", "-c", "C", "-u", "20")
    # oracle: the ``random`` command's mean power times the duration 50 s (rel 1e-12)
    assert out["energy_wh"] == pytest.approx(rnd["power_motor_w"] * 50.0 / 3600.0, rel=1e-12)


# ============================================================================ simulate's shared check
def test_simulate_refusal_names_the_option():
    refused("set --sample-rate", "simulate", "--road", "iso:C:30", "--sample-rate", "100", "--duration", "1")


@pytest.mark.parametrize("preset", ["li2019_car", "generic_sedan_emd"])
def test_simulate_warns_near_nyquist_and_the_loss_is_real(preset):
    code, low, _ = invoke("simulate", "-p", preset, "--road", "iso:C:20", "--sample-rate", "150", "--duration", "30")
    _, ref, _ = invoke("simulate", "-p", preset, "--road", "iso:C:20", "--sample-rate", "2000", "--duration", "30")
    warn = [w for w in low["warnings"] if "wheel hop" in w]
    assert code == 0 and len(warn) == 1
    kept = float(warn[0].split("keeps about ")[1].split("%")[0]) / 100
    ratio = low["power_motor_mean_w"] / ref["power_motor_mean_w"]
    # oracle: sinc⁴ at the wheel hop, as above (measured 0.966 against 0.961 on li2019_car)
    assert kept - 0.005 <= ratio < 0.99


# ============================================================================ more hostile inputs
def test_quarter_car_refuses_tracks(tmp_path):
    # a quarter car has one track: a route's tracks would be silently ignored
    code, _, lines = route(tmp_path, f"tracks = 'independent'\n[[segment]]\n{ISO}", "-p", "li2019_car")
    assert code == 2 and len(lines) == 1 and "which a quarter car (one track) does not read" in lines[0]


def test_quarter_car_route_without_tracks_runs(tmp_path):
    code, out, _ = route(tmp_path, f"[[segment]]\n{ISO}\n[[segment]]\n{PROF}\n[[segment]]\n{TRACE}", "-p", "li2019_car")
    assert code == 0 and out["model"] == "quarter" and out["segment_count"] == 3
    # oracle: energies add over segments (definition; rounding, rel 1e-12)
    assert out["energy_wh"] == pytest.approx(sum(s["energy_wh"] for s in out["segments"]), rel=1e-12)


@pytest.mark.parametrize(
    "args, needle",
    [
        (["iri", "{three}"], "has 3 columns (distance, left, right)"),
        (["simulate", "-p", "li2019_car", "--road", "csv:{three}:10", "--duration", "1"], "has 3 columns"),
        (["iri", "{bom_only}"], "no rows of numbers"),
        (["iri", "/dev/null"], "not a regular file"),
        (["iri", "{folder}"], "not a regular file"),
        (["simulate", "-p", "li2019_car", "--road", "csv:{bom_only}:10", "--duration", "1"], "no rows of numbers"),
        (
            ["simulate", "-p", "li2019_car", "--road", "csv:{plain}:10", "--duration", "1", "--sample-rate", "150"],
            "at least 200 Hz: set --sample-rate",
        ),
        (
            [
                "simulate",
                "-p",
                "generic_sedan_emd",
                "--road",
                "csv:{three}:10",
                "--duration",
                "1",
                "--sample-rate",
                "100",
            ],
            "at least 200 Hz: set --sample-rate",
        ),
    ],
)
def test_more_csv_refusals(tmp_path, args, needle):
    three = tmp_path / "three.csv"
    three.write_text("\n".join(["d,l,r", *_rows(np.c_[PROFILE_D, PROFILE_H, PROFILE_H])]) + "\n")
    plain = tmp_path / "plain.csv"
    plain.write_text("\n".join(["d,h", *_rows(np.c_[PROFILE_D, PROFILE_H])]) + "\n")
    (tmp_path / "bom.csv").write_bytes(b"\xef\xbb\xbf")
    names = {"three": three, "plain": plain, "bom_only": tmp_path / "bom.csv", "folder": tmp_path}
    refused(needle, *[a.format(**names) for a in args])


def test_route_api_checks_the_rate_too():
    from regensus.errors import SettingsError
    from regensus.mechanics.vehicle import Vehicle
    from regensus.studies.route import ProfileSegment, Route, run_route

    seg = ProfileSegment(PROFILE_D, PROFILE_H, 10.0, "hump")
    with pytest.raises(SettingsError, match="route segment 'hump'.*at least 200 Hz"):
        run_route(Route((seg,), sample_rate_hz=150.0), Vehicle.from_preset("generic_sedan_emd"))


def test_route_file_with_a_byte_order_mark_reads_the_same(tmp_path):
    code, plain, _ = route(tmp_path, f"[[segment]]\n{ISO}")
    (tmp_path / "bom.toml").write_bytes(b"\xef\xbb\xbf" + f"[[segment]]\n{ISO}".encode())
    code2, bom, lines = invoke("route", tmp_path / "bom.toml")
    # oracle: the same route, the same numbers (rel 1e-15)
    assert code == code2 == 0 and bom["energy_wh"] == pytest.approx(plain["energy_wh"], rel=1e-15), lines


def test_latin1_route_file_is_refused(tmp_path):
    (tmp_path / "l1.toml").write_bytes(f"title = 'Straße'\n[[segment]]\n{ISO}".encode("latin-1"))
    refused("is not UTF-8 text", "route", tmp_path / "l1.toml")


@pytest.mark.parametrize(
    "speeds, needle",
    [
        ([0, 5, -1, 5], "speed must be in [0, 150] m/s"),
        ([0, 5, 200, 5], "divide km/h by 3.6"),
        ([0, 0, 0, 0], "every speed is 0"),
        ([0, 5, float("nan"), 5], "finite"),
    ],
)
def test_bad_speed_traces(tmp_path, speeds, needle):
    (tmp_path / "bad.csv").write_text("t,u\n" + "\n".join(f"{i},{u}" for i, u in enumerate(speeds)) + "\n")
    refused(needle, "route", _route(tmp_path, "[[segment]]\nspeed_trace = 'bad.csv'\nroad_class = 'B'\n"))


def test_profile_too_fine_for_any_route_rate_says_to_resample(tmp_path):
    d = np.round(np.arange(0.0, 2.0 + 1e-9, 0.001), 3)  # 1 mm spacing at 30 m/s: 30 kHz needed
    (tmp_path / "fine.csv").write_text("\n".join(["d,h", *_rows(np.c_[d, 0.001 * np.sin(d)])]) + "\n")
    msg = refused("at least 30000 Hz", "route", _route(tmp_path, "[[segment]]\nprofile = 'fine.csv'\nspeed_m_s = 30\n"))
    assert "resample the profile to a coarser spacing" in msg


@pytest.mark.parametrize("height, outcome", [(20.0, "warn"), (50.0, "refuse")])
def test_profile_heights_in_millimetres(tmp_path, height, outcome):
    # heights typed in mm: simulate warns beyond 0.3 m and refuses beyond 10 m (half the peak-to-peak); so does a route
    h = np.where((PROFILE_D > 5) & (PROFILE_D < 5.5), height, 0.0)
    (tmp_path / "mm.csv").write_text("\n".join(["d,h", *_rows(np.c_[PROFILE_D, h])]) + "\n")
    path = _route(tmp_path, "[[segment]]\nprofile = 'mm.csv'\nspeed_m_s = 10\n")
    if outcome == "refuse":
        refused("must be <= 10 m, got 25 m", "route", path)
    else:
        code, out, _ = invoke("route", path)
        assert code == 0 and any("a road amplitude of 10 m is beyond any road" in w for w in out["warnings"])


def _chain_with_ocv(path):
    return invoke(
        "simulate", "-p", "li2019_rig", "--drive", "constant-speed:64", "--control", "fixed-duty:0.4",
        "--duration", "0.3", "--fidelity", "averaged", "--set", f"ocv_table={path}", "--set", "Q_bat=0.001",
        "--set", "SOC_0=0.3",
    )  # fmt: skip


def test_ocv_table_through_set_with_and_without_a_mark(tmp_path):
    # before: --set ocv_table=... was refused ("the value must be a number"): the table was unreachable from the CLI
    rows = _rows(OCV_ROWS)
    plain = _write(tmp_path, "plain.csv", ("\n".join(["soc,ocv_v", *rows]) + "\n").encode())
    bom = _write(tmp_path, "bom.csv", b"\xef\xbb\xbf" + ("\n".join(rows) + "\n").encode())
    c1, a, l1 = _chain_with_ocv(plain)
    c2, b, l2 = _chain_with_ocv(bom)
    assert c1 == c2 == 0, (l1, l2)
    # oracle: the same table, the same run (rel 1e-15)
    assert b["power_stored_w"] == pytest.approx(a["power_stored_w"], rel=1e-15)
    latin = _write(tmp_path, "l1.csv", ("# Ladezustand à 25 °C\n" + "\n".join(rows)).encode("latin-1"))
    code, _, lines = _chain_with_ocv(latin)
    assert code == 2 and len(lines) == 1 and "is not UTF-8 text" in lines[0] and "l1.csv" in lines[0], lines


@pytest.mark.parametrize("key", ["label", "title"])
def test_multi_line_labels_are_refused(tmp_path, key):
    # a label goes into every one-line message and warning of its segment: a line break would split them
    where = "[[segment]]\nlabel = '''a\nb'''\n" + ISO if key == "label" else "title = '''a\nb'''\n[[segment]]\n" + ISO
    code, _, lines = route(tmp_path, where)
    assert code == 2 and len(lines) == 1 and f"{key} must be one line" in lines[0], lines


def test_trace_accelerating_beyond_a_road_vehicle_warns(tmp_path):
    # 0 to 10 m/s in 1 µs (times typed in the wrong unit): 1e7 m/s², beyond any road vehicle's 15 m/s²
    (tmp_path / "fast.csv").write_text("t,u\n0,0\n1e-6,10\n2,10\n")
    code, out, _ = invoke("route", _route(tmp_path, "[[segment]]\nspeed_trace = 'fast.csv'\nroad_class = 'C'\n"))
    assert code == 0 and any("accelerates or brakes at up to 1e+07 m/s²" in w for w in out["warnings"]), out


def test_example_trace_is_silent(tmp_path):
    # the shipped example trace (urban start, stop, 90 km/h): a plausible trace warns about nothing of its own
    from pathlib import Path

    ex = Path(__file__).resolve().parents[1] / "examples" / "speed_trace_example.csv"
    (tmp_path / "ex.csv").write_bytes(ex.read_bytes())
    code, out, _ = invoke("route", _route(tmp_path, "[[segment]]\nspeed_trace = 'ex.csv'\nroad_class = 'A'\n"))
    assert code == 0 and not [w for w in out["warnings"] if "accelerates" in w or "wheel hop" in w], out["warnings"]
