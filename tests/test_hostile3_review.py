"""Hostile review of the merged issues 19, 20 (parts A-D) and 23 (part 1), at their seams: every new or changed
option (--tracks, --model, --seat, --sample-rate, --output, CSV roads with 2/3 columns and byte-order marks, sweep
files, ``fmu export``) tried in every command that accepts it, quarter car, half car and full car.

Each case is CLI arguments run in-process (tests/cli_helpers.py) with its expected outcome: exit 0 with a value
checked against an independent oracle (another command's answer, linearity, symmetry), exit 0 with a ``warning:``
line that is also in the JSON ``warnings``, or exit 2 with exactly one stderr line naming the problem, no traceback,
and (for a command given ``--output``) nothing created.
"""

from __future__ import annotations

import inspect
import json
import zipfile
from pathlib import Path

import pandas as pd
import pytest
import typer

from cli_helpers import run_error, run_json, runner
from regensus.cli import app

QC, SEDAN, RIG = "li2019_car", "generic_sedan_emd", "li2019_rig"


def rel(a: float, b: float) -> float:
    return abs(a / b - 1.0)


@pytest.fixture(scope="module")
def d(tmp_path_factory) -> Path:
    """A folder with the profiles, maps, tables, routes and sweep files of the cases."""
    import numpy as np

    root = tmp_path_factory.mktemp("review")
    x = np.arange(801) * 0.05  # a 75 mm, 3.7 m hump at 10 m on a 40 m profile
    h = np.where((x >= 10) & (x <= 13.7), 0.5 * 0.075 * (1 - np.cos(2 * np.pi * (x - 10) / 3.7)), 0.0)
    np.savetxt(root / "h2.csv", np.column_stack([x, h]), delimiter=",")
    np.savetxt(root / "h3.csv", np.column_stack([x, h, h]), delimiter=",")
    np.savetxt(root / "left.csv", np.column_stack([x, h, 0 * h]), delimiter=",")
    t2, t3 = (root / "h2.csv").read_text(), (root / "h3.csv").read_text()
    (root / "h2bom.csv").write_bytes(("\ufeffdistance_m,height_m\n" + t2).encode())
    (root / "h3bom.csv").write_bytes(("\ufeff" + t3).encode())
    xi = np.arange(0, 200, 0.25)  # IRI profile: 200 m of a 3 mm, 10 m sine
    zi = 0.003 * np.sin(2 * np.pi * xi / 10)
    np.savetxt(root / "iri2.csv", np.column_stack([xi, zi]), delimiter=",")
    np.savetxt(root / "iri3.csv", np.column_stack([xi, zi, zi]), delimiter=",")
    ti = (root / "iri2.csv").read_text()
    (root / "iri2bom.csv").write_bytes(("\ufeff" + ti).encode())
    (root / "iri2bomh.csv").write_bytes(("\ufeffdistance_m,height_m\n" + ti).encode())
    (root / "iri2utf16.csv").write_bytes(("distance_m,height_m\n" + ti).encode("utf-16"))
    np.savetxt(root / "iri2x.csv", np.column_stack([xi, 2 * zi]), delimiter=",")
    np.savetxt(root / "iriflat.csv", np.column_stack([xi, 0 * xi]), delimiter=",")
    np.savetxt(root / "irishort.csv", np.column_stack([xi[:40], zi[:40]]), delimiter=",")
    xn = np.sort(np.r_[xi, [0.1]])
    np.savetxt(root / "irinonuni.csv", np.column_stack([xn, 0 * xn]), delimiter=",")
    (root / "map.csv").write_text("velocity_m_s,force_n\n-1,-1000\n0,0\n1,1000\n")
    (root / "mapbom.csv").write_bytes(b"\xef\xbb\xbfvelocity_m_s,force_n\n-1,-1000\n0,0\n1,1000\n")
    (root / "map3.csv").write_text("velocity_m_s,force_n,x\n-1,-1000,0\n0,0,0\n1,1000,0\n")
    (root / "mapsemi.csv").write_text("velocity_m_s;force_n\n-1;-1000\n0;0\n1;1000\n")
    (root / "mapdesc.csv").write_text("velocity_m_s,force_n\n1,1000\n0,0\n-1,-1000\n")
    (root / "mapneg.csv").write_text("velocity_m_s,force_n\n-1,1000\n0,0\n1,-1000\n")
    (root / "ocvbom.csv").write_bytes(b"\xef\xbb\xbfsoc,ocv_v\n0,10\n1,14\n")
    (root / "ocv3.csv").write_text("soc,ocv_v,x\n0,10,1\n1,14,1\n")
    (root / "afile").write_text("x\n")
    iso = '[[segment]]\nroad_class = "C"\nspeed_m_s = 20.0\nlength_m = 1000.0\n'
    routes = {
        "r_iso": 'title = "iso"\n' + iso,
        "r_iso_identical": 'title = "iso"\ntracks = "identical"\n' + iso,
        "r_iso_rate": 'title = "iso"\nsample_rate_hz = 500.0\n' + iso,
        "r_p_low": f'title = "p"\nsample_rate_hz = 5.0\n[[segment]]\nprofile = "{root}/h2bom.csv"\nspeed_m_s = 8.0\n',
        "r_p_50": f'title = "p"\nsample_rate_hz = 50.0\n[[segment]]\nprofile = "{root}/h2bom.csv"\nspeed_m_s = 8.0\n',
        "r_p_bom": f'title = "p"\n[[segment]]\nprofile = "{root}/h2bom.csv"\nspeed_m_s = 8.0\n',
        "r_p_left": f'title = "p"\n[[segment]]\nprofile = "{root}/left.csv"\nspeed_m_s = 8.0\n',
    }
    (root / "trace.csv").write_bytes(b"\xef\xbb\xbftime_s,speed_m_s\r\n0,0\r\n10,10\r\n20,10\r\n")
    routes.update(
        {
            "r_t_50": f'title = "t"\nsample_rate_hz = 50.0\n[[segment]]\nspeed_trace = "{root}/trace.csv"\n'
            'road_class = "B"\n',
            "r_cons": 'title = "t"\nconsumption_wh_per_km = -5\n' + iso,
            "r_seg_tracks": 'title = "t"\n' + iso + 'tracks = "independent"\n',
            "r_seg_seed": 'title = "t"\n' + iso + "seed = 3\n",
            "r_seed": 'title = "t"\nseed = 3\n' + iso,
            "r_p_huge": f'title = "p"\nsample_rate_hz = 1e9\n[[segment]]\nprofile = "{root}/h2.csv"\nspeed_m_s = 8.0\n',
            "r_p_len": f'title = "p"\n[[segment]]\nprofile = "{root}/h2.csv"\nspeed_m_s = 8.0\nlength_m = 40.0\n',
        }
    )
    for name, text in routes.items():
        (root / f"{name}.toml").write_text(text)
    grid_q = '[design]\nmethod = "grid"\n[design.parameters]\nc_e = { values = [1000.0, 2000.0] }\n'
    grid_v = '[design]\nmethod = "grid"\n[design.parameters]\nc_e_f = { values = [1000.0, 2000.0] }\n'
    td_q = f'preset = "{QC}"\nanalysis = "time_domain"\n' + grid_q + "[time_domain]\nduration_s = 2.0\n"
    td_v = f'preset = "{SEDAN}"\nanalysis = "time_domain"\n' + grid_v + "[time_domain]\nduration_s = 2.0\n"
    sweeps = {
        "s_q_low": td_q + 'road = "iso:C:20:1"\nsample_rate_hz = 10.0\n',
        "s_v_low": td_v + 'road = "bump:0.05:0.5:10"\nsample_rate_hz = 10.0\n',
        "s_q_sine": td_q + 'road = "sine:3:0.01"\nsample_rate_hz = 20.0\n',
        "s_q_csv3": td_q + f'road = "csv:{root}/h3.csv:8"\n',
        "s_q_csvbom": td_q + f'road = "csv:{root}/h2bom.csv:8"\nsample_rate_hz = 1000.0\n',
        "s_q_tdf": td_q + 'road = "sine:3:0.01"\nsample_rate_hz = 500.0\ntire_damping_frequency_hz = 7.0\n',
        "s_q_huge": td_q + 'road = "sine:3:0.01"\nsample_rate_hz = 1e9\n',
        "s_q_tracks": td_q + 'road = "iso:C:20:1"\ntracks = "identical"\n',
        "s_q_model": td_q + 'road = "iso:C:20:1"\nmodel = "half"\n',
        "s_v_half": td_v + 'road = "iso:C:20:2"\nsample_rate_hz = 1000.0\nmodel = "half"\ntracks = "independent"\n',
        "s_h_rate": f'preset = "{RIG}"\nanalysis = "harvester"\n' + grid_q + "[harvester]\n"
        'road = "sine:3:0.008"\nduration_s = 2.0\nsample_rate_hz = 100.0\n',
        "s_v_rr_half": f'preset = "{SEDAN}"\nanalysis = "random_road"\n' + grid_v + "[random_road]\n"
        'road_class = "C"\nspeed_m_s = 20.0\nmodel = "half"\ntracks = "identical"\nseat_position_m = [0.3, 0.0]\n'
        'outputs = ["power_motor_w", "body_acceleration_wk_rms", "pitch_acceleration_rms"]\n',
        "s_v_rr_seatoff": f'preset = "{SEDAN}"\nanalysis = "random_road"\n' + grid_v + "[random_road]\n"
        'road_class = "C"\nspeed_m_s = 20.0\nseat_position_m = [0.3, 5.0]\n',
        "s_q_rr_seat": f'preset = "{QC}"\nanalysis = "random_road"\n' + grid_q + "[random_road]\n"
        'road_class = "C"\nspeed_m_s = 20.0\nseat_position_m = [0.3, 0.0]\n',
        "s_q_rr_model": f'preset = "{QC}"\nanalysis = "random_road"\n' + grid_q + "[random_road]\n"
        'road_class = "C"\nspeed_m_s = 20.0\nmodel = "half"\n',
        "s_q_set_swept": f'preset = "{QC}"\nanalysis = "random_road"\nset = {{ c_e = 5.0 }}\n'
        + grid_q
        + '[random_road]\nroad_class = "C"\nspeed_m_s = 20.0\n',
    }
    for name, text in sweeps.items():
        (root / f"{name}.toml").write_text(text)
    return root


def fill(args, d: Path) -> list[str]:
    return [a.format(d=d) for a in args]


# --------------------------------------------------------------------------- refusals: exit 2, one line
NEW = "{d}/new_out"  # an --output that must not exist after a refused run

REFUSALS = [
    # --tracks / --model / --seat on a quarter car, in every command that takes them
    (["simulate", "-p", QC, "--road", "iso:C:20:1", "--tracks", "identical", "-t", "2"], "--tracks applies to vehicle"),
    (["simulate", "-p", QC, "--road", "iso:C:20:1", "--model", "half", "-t", "2"], "--model applies to vehicle"),
    (["simulate", "-p", RIG, "--road", "sine:3:0.008", "-t", "1", "--tracks", "identical"], "is a quarter car"),
    (["simulate", "-p", RIG, "--road", "sine:3:0.008", "-t", "1", "--model", "half"], "is a quarter car"),
    (["random", "-p", QC, "-c", "C", "-u", "20", "--tracks", "identical"], "--tracks applies to vehicle"),
    (["random", "-p", QC, "-c", "C", "-u", "20", "--model", "half"], "--model applies to vehicle"),
    (["random", "-p", QC, "-c", "C", "-u", "20", "--seat", "0.1,0"], "--seat applies to vehicle"),
    (["random", "-p", RIG, "-c", "C", "-u", "20", "--tracks", "identical"], "--tracks applies to vehicle"),
    (["modes", "-p", QC, "--model", "half"], "--model applies to vehicle"),
    (["modes", "-p", SEDAN, "--model", "quarter"], "--model must be full or half"),
    (["random", "-p", SEDAN, "-c", "C", "-u", "20", "--model", "quarter"], "--model must be full or half"),
    (["random", "-p", SEDAN, "-c", "C", "-u", "20", "--model", "HALF"], "--model must be full or half"),
    (["route", "{d}/r_iso.toml", "-p", QC, "--model", "half"], "--model applies to vehicle"),
    (["route", "{d}/r_iso_identical.toml", "-p", QC], "a quarter car (one track)"),
    (["study", "vehicle", "-p", SEDAN, "--tracks", "bogus", "-o", NEW], "tracks must be one of"),
    (["study", "vehicle", "-p", SEDAN, "--model", "quarter", "-o", NEW], "--model must be full or half"),
    (["study", "vehicle", "-p", QC, "-o", NEW], "is a quarter car, not a vehicle"),
    (["simulate", "-p", SEDAN, "--road", "iso:C:20:1", "--tracks", "bogus", "-t", "1", "-o", NEW], "tracks must be"),
    # --seat forms
    (["random", "-p", SEDAN, "-c", "C", "-u", "20", "--seat", "1"], "--seat must be X,Y"),
    (["random", "-p", SEDAN, "-c", "C", "-u", "20", "--seat", "1,2,3"], "--seat must be X,Y"),
    (["random", "-p", SEDAN, "-c", "C", "-u", "20", "--seat", "a,b"], "--seat must be X,Y"),
    (["random", "-p", SEDAN, "-c", "C", "-u", "20", "--seat", ""], "--seat must be X,Y"),
    (["random", "-p", SEDAN, "-c", "C", "-u", "20", "--seat", "100,0"], "off the body"),
    # --sample-rate: Nyquist below the road's content, not positive, not finite; the chain does not read it
    (["simulate", "-p", QC, "--road", "sine:3:0.01", "-t", "2", "--sample-rate", "5"], "at least 6 Hz"),
    (["simulate", "-p", QC, "--road", "sine:3:0.01", "-t", "2", "--sample-rate", "0"], "must be > 0 Hz"),
    (["simulate", "-p", QC, "--road", "sine:3:0.01", "-t", "2", "--sample-rate", "-5"], "must be > 0 Hz"),
    (["simulate", "-p", QC, "--road", "sine:3:0.01", "-t", "2", "--sample-rate", "nan"], "must be finite"),
    (["simulate", "-p", QC, "--road", "sine:3:0.01", "-t", "2", "--sample-rate", "inf"], "must be finite"),
    (["simulate", "-p", QC, "--road", "iso:C:20:1", "-t", "2", "--sample-rate", "10"], "at least 113.2 Hz"),
    (["simulate", "-p", QC, "--road", "bump:0.05:0.5:10", "-t", "2", "--sample-rate", "10"], "at least 80 Hz"),
    (["simulate", "-p", QC, "--road", "pothole:0.05:0.5:10", "-t", "2", "--sample-rate", "30"], "at least 80 Hz"),
    (["simulate", "-p", QC, "--road", "chirp:0.01:1:20:2", "-t", "2", "--sample-rate", "30"], "at least 40 Hz"),
    (["simulate", "-p", QC, "--road", "stepped", "-t", "2", "--sample-rate", "10"], "at least 30 Hz"),
    (["simulate", "-p", QC, "--road", "csv:{d}/h2.csv:8", "-t", "2", "--sample-rate", "10"], "at least 160 Hz"),
    (["simulate", "-p", SEDAN, "--road", "iso:C:20:1", "-t", "2", "--sample-rate", "10"], "at least 113.2 Hz"),
    (["simulate", "-p", SEDAN, "--road", "bump:0.05:0.5:10", "-t", "2", "--sample-rate", "10"], "at least 80 Hz"),
    (["simulate", "-p", SEDAN, "--road", "csv:{d}/h2.csv:8", "-t", "2", "--sample-rate", "10"], "at least 160 Hz"),
    (["simulate", "-p", SEDAN, "--road", "stepped", "-t", "2", "--sample-rate", "10"], "at least 30 Hz"),
    (
        ["simulate", "-p", SEDAN, "--model", "half", "--road", "iso:C:20:1", "-t", "2", "--sample-rate", "10"],
        "at least 113.2 Hz",
    ),
    (["simulate", "-p", QC, "--road", "sine:3:0.01", "-t", "1", "--sample-rate", "1", "-o", NEW], "at least 3 samples"),
    (
        [
            "simulate",
            "-p",
            RIG,
            "--road",
            "sine:3:0.008",
            "-t",
            "0.5",
            "--control",
            "constant:1000",
            "--sample-rate",
            "37",
        ],
        "drop --sample-rate",
    ),
    (
        [
            "simulate",
            "-p",
            RIG,
            "--road",
            "sine:3:0.008",
            "-t",
            "0.5",
            "--control",
            "constant:1000",
            "--fidelity",
            "averaged",
            "--sample-rate",
            "37",
        ],
        "drop --sample-rate",
    ),
    (["simulate", "-p", RIG, "--drive", "constant-speed:50", "-t", "0.5", "--sample-rate", "37"], "drop --sample-rate"),
    (["route", "{d}/r_p_low.toml", "-p", QC], "greater than or equal to 50"),
    (["route", "{d}/r_p_50.toml", "-p", QC], "at least 160 Hz: set sample_rate_hz at the top of the route file"),
    (["route", "{d}/r_p_50.toml", "-p", SEDAN], "at least 160 Hz: set sample_rate_hz at the top of the route file"),
    (["route", "{d}/r_p_50.toml", "-p", SEDAN, "--model", "half"], "at least 160 Hz: set sample_rate_hz"),
    (["route", "{d}/r_iso_rate.toml", "-p", SEDAN], "'sample_rate_hz' (the time step of profile"),
    (["study", "vehicle", "-p", SEDAN, "--route", "{d}/r_p_low.toml", "-o", NEW], "greater than or equal to 50"),
    (["route", "{d}/r_t_50.toml", "-p", QC], "at least 56.6 Hz: set sample_rate_hz"),
    (["route", "{d}/r_t_50.toml", "-p", SEDAN, "--model", "half"], "at least 56.6 Hz: set sample_rate_hz"),
    (["route", "{d}/r_cons.toml", "-p", QC], "consumption_wh_per_km: Input should be greater than 0"),
    (["route", "{d}/r_seg_tracks.toml", "-p", QC], "a quarter car (one track) does not read"),
    (["route", "{d}/r_seg_seed.toml", "-p", SEDAN], "'seed' is not read by an ISO segment"),
    (["route", "{d}/r_seed.toml", "-p", SEDAN], "'seed' (the seeds of the speed-trace"),
    (["route", "{d}/r_p_len.toml", "-p", SEDAN], "'length_m' is not read by a profile segment"),
    # CSV roads: 3 columns on one track, UTF-16, wrong speed, missing, a folder
    (["simulate", "-p", QC, "--road", "csv:{d}/h3.csv:8", "-t", "2"], "has 3 columns"),
    (["simulate", "-p", QC, "--road", "csv:{d}/h3bom.csv:8", "-t", "2"], "has 3 columns"),
    (["iri", "{d}/iri3.csv"], "has 3 columns"),
    (["iri", "{d}/h3bom.csv"], "has 3 columns"),
    (["iri", "{d}/iri2utf16.csv"], "is UTF-16, not UTF-8"),
    (["simulate", "-p", QC, "--road", "csv:{d}/h2.csv:0", "-t", "2"], "must be > 0 m/s"),
    (["simulate", "-p", QC, "--road", "csv:{d}/h2.csv:nan", "-t", "2"], "must be finite"),
    (["simulate", "-p", QC, "--road", "csv:{d}/h2.csv:1e6", "-t", "2"], "must be <= 150 m/s"),
    (["simulate", "-p", QC, "--road", "csv:{d}/nope.csv:8", "-t", "2"], "does not exist"),
    (["simulate", "-p", QC, "--road", "csv:{d}:8", "-t", "2"], "is not a regular file"),
    (
        [
            "simulate",
            "-p",
            QC,
            "--set",
            "damper_map={d}/map3.csv",
            "--set",
            "c_s=0",
            "--road",
            "sine:2:0.01",
            "-t",
            "3",
        ],
        "the header must be 'velocity_m_s,force_n'",
    ),
    (
        ["harmonic", "-p", QC, "--set", "damper_map={d}/map.csv", "--set", "c_s=0", "-f", "2", "-a", "0.01"],
        "the harmonic response is linear",
    ),
    (
        # the whole car's simulate takes a damper map at every corner (theory §9.7); its linear analyses refuse it
        ["modes", "-p", SEDAN, "--set", "damper_map_f={d}/mapbom.csv"],
        "take linear dampers",
    ),
    (
        [
            "simulate",
            "-p",
            RIG,
            "--set",
            "ocv_table={d}/ocv3.csv",
            "--road",
            "sine:3:0.008",
            "--control",
            "constant:1000",
            "-t",
            "2",
        ],
        "must have exactly 2 columns",
    ),
    (
        ["simulate", "-p", RIG, "--set", "ocv_table={d}/ocvbom.csv", "--road", "sine:3:0.008", "-t", "2"],
        "apply only to `regensus simulate --control/--drive`",
    ),
    (["random", "-p", RIG, "--set", "ocv_table={d}/ocvbom.csv", "-c", "C", "-u", "20"], "electrical-chain"),
    (["iri", "{d}/irishort.csv"], "needs at least 11.25 m"),
    (["iri", "{d}/irinonuni.csv"], "spacing is not uniform"),
    (["iri", "{d}/afile"], "has no rows of numbers"),
    (["iri", "{d}"], "is not a regular file"),
    (["simulate", "-p", RIG, "--road", "csv:{d}/h3bom.csv:8", "-t", "2", "--control", "constant:1000"], "3 columns"),
    (["simulate", "-p", QC, "--road", "csv:{d}/h3bom.csv:8", "-t", "2", "--control", "skyhook:2000"], "3 columns"),
    (["study", "laws", "-p", QC, "-r", "csv:{d}/h3bom.csv:8", "-t", "2", "-o", NEW], "has 3 columns"),
    (["study", "laws", "-p", SEDAN, "-r", "iso:C:20:1", "-t", "2", "-o", NEW], "use a quarter-car preset"),
    # sweep files: the same checks as simulate/random, vehicle-only keys on a quarter car, a set name also swept
    (["sweep", "{d}/s_q_low.toml", "--serial", "--no-report", "-o", NEW], "at least 113.2 Hz"),
    (["sweep", "{d}/s_v_low.toml", "--serial", "--no-report", "-o", NEW], "at least 80 Hz"),
    (["sweep", "{d}/s_q_csv3.toml", "--serial", "--no-report", "-o", NEW], "has 3 columns"),
    (["sweep", "{d}/s_q_huge.toml", "--serial", "--no-report", "-o", NEW], "2 s x 1e+09 Hz per run"),
    (
        ["simulate", "-p", QC, "--road", "sine:3:0.01", "-t", "10", "--sample-rate", "1e9", "-o", NEW],
        "more than 200000000",
    ),
    (["simulate", "-p", SEDAN, "--road", "iso:C:20:1", "-t", "10", "--sample-rate", "1e9"], "more than 200000000"),
    (["route", "{d}/r_p_huge.toml", "-p", SEDAN], "less than or equal to 20000"),
    (["sweep", "{d}/s_q_tracks.toml", "--serial", "--no-report", "-o", NEW], "time_domain.tracks is for vehicle"),
    (["sweep", "{d}/s_q_model.toml", "--serial", "--no-report", "-o", NEW], "time_domain.model is for vehicle"),
    (["sweep", "{d}/s_h_rate.toml", "--serial", "--no-report", "-o", NEW], "harvester.sample_rate_hz: unknown key"),
    (["sweep", "{d}/s_q_rr_seat.toml", "--serial", "--no-report", "-o", NEW], "seat_position_m is for vehicle"),
    (["sweep", "{d}/s_q_rr_model.toml", "--serial", "--no-report", "-o", NEW], "random_road.model is for vehicle"),
    (["sweep", "{d}/s_q_sine.toml", "--serial", "--no-report", "-p", SEDAN, "-o", NEW], "use the per-axle names"),
    (["sweep", "{d}/s_v_half.toml", "--serial", "--no-report", "-p", QC, "-o", NEW], "is a vehicle parameter"),
    (["sweep", "{d}/s_q_sine.toml", "--serial", "--workers", "2", "-o", NEW], "give one of them"),
    # reproducer: the swept values silently replaced --set c_e=5 (and a file's set = { c_e = 5 })
    (["sweep", "{d}/s_q_sine.toml", "--serial", "--no-report", "--set", "c_e=5", "-o", NEW], "is both set"),
    (["sweep", "{d}/s_q_set_swept.toml", "--serial", "--no-report", "-o", NEW], "is both set"),
    # reproducers: options the run did not read, accepted silently (c_t_used 0 N·s/m; no file written)
    (["simulate", "-p", QC, "--road", "sine:3:0.01", "-t", "2", "--tire-damping-frequency", "7"], "c_t is a constant"),
    (
        ["simulate", "-p", QC, "--set", "c_t=300", "--road", "iso:C:20:1", "-t", "2", "--tire-damping-frequency", "7"],
        "c_t is a constant",
    ),
    (
        [
            "simulate",
            "-p",
            QC,
            "--road",
            "sine:3:0.01",
            "-t",
            "2",
            "--control",
            "skyhook:100",
            "--tire-damping-frequency",
            "3",
        ],
        "c_t is a constant",
    ),
    (["simulate", "-p", QC, "--road", "sine:3:0.01", "-t", "2", "--format", "csv"], "add --output DIR"),
    (["simulate", "-p", QC, "--road", "sine:3:0.01", "-t", "2", "--format", "parquet"], "add --output DIR"),
    (["simulate", "-p", SEDAN, "--road", "iso:C:20:1", "-t", "2", "--format", "csv"], "add --output DIR"),
    (
        ["simulate", "-p", SEDAN, "--model", "half", "--road", "bump:0.05:0.5:10", "-t", "2", "--format", "csv"],
        "add --output DIR",
    ),
    (
        ["simulate", "-p", QC, "--road", "sine:3:0.01", "-t", "2", "--control", "skyhook:100", "--format", "csv"],
        "add --output DIR",
    ),
    (
        ["simulate", "-p", RIG, "--road", "sine:3:0.008", "-t", "2", "--control", "constant:1000", "--format", "csv"],
        "add --output DIR",
    ),
    (["sweep", "{d}/s_q_tdf.toml", "--serial", "--no-report", "-o", NEW], "has the constant c_t = 0 N·s/m"),
    # --output in the way, for every command that writes
    (["simulate", "-p", QC, "--road", "sine:3:0.01", "-t", "1", "-o", "{d}/afile"], "exists and is not a folder"),
    (["simulate", "-p", QC, "--road", "sine:3:0.01", "-t", "1", "-o", "{d}/afile/sub"], "a part of the path is a file"),
    (["simulate", "-p", QC, "--road", "sine:3:0.01", "-t", "1", "-o", "/proc/x"], "pseudo-filesystem"),
    (["simulate", "-p", SEDAN, "--road", "iso:C:20:1", "-t", "1", "-o", "/sys/x"], "pseudo-filesystem"),
    (["simulate", "-p", QC, "--road", "sine:3:0.01", "-t", "-1", "-o", NEW], "duration must be > 0 s"),
    (["simulate", "-p", QC, "--road", "sine:3:0.01", "-t", "1", "--format", "xlsx", "-o", NEW], "--format must be"),
    (["response", "-p", QC, "--f-min", "-1", "-o", NEW], "--f-min must be > 0 Hz"),
    (["response", "-p", QC, "--points", "1", "-o", NEW], "--points >= 2"),
    (["response", "-p", QC, "--set", "m_s=-1", "-o", NEW], "m_s = -1.0 is invalid"),
    (["response", "-p", SEDAN, "-o", NEW], "takes a quarter car"),
    # the list of commands that take a vehicle named neither study vehicle nor fmu export
    (["harmonic", "-p", "generic_sedan", "-f", "2", "-a", "0.01"], "sweep / study vehicle / fmu export`"),
    (["loop", "-p", "generic_sedan", "-f", "2", "-a", "0.01"], "study vehicle / fmu export"),
    (["sensitivity", "-p", "generic_sedan", "-o", NEW], "study vehicle / fmu export"),
    (["sweep", "{d}/s_v_rr_seatoff.toml", "--serial", "--no-report", "-o", NEW], "is off the body"),
    (
        [
            "simulate",
            "-p",
            QC,
            "--set",
            "damper_map={d}/mapsemi.csv",
            "--set",
            "c_s=0",
            "--road",
            "sine:2:0.01",
            "-t",
            "1",
        ],
        "separated by ';'",
    ),
    (
        [
            "simulate",
            "-p",
            QC,
            "--set",
            "damper_map={d}/mapdesc.csv",
            "--set",
            "c_s=0",
            "--road",
            "sine:2:0.01",
            "-t",
            "1",
        ],
        "strictly increasing",
    ),
    (
        [
            "simulate",
            "-p",
            QC,
            "--set",
            "damper_map={d}/mapneg.csv",
            "--set",
            "c_s=0",
            "--road",
            "sine:2:0.01",
            "-t",
            "1",
        ],
        "a passive damper only brakes",
    ),
    (["response", "-p", QC, "-o", "{d}/afile"], "exists and is not a folder"),
    (["study", "vehicle", "-p", SEDAN, "-o", "{d}/afile"], "exists and is not a folder"),
    (["study", "vehicle", "-p", SEDAN, "--speeds", "0", "-o", NEW], "--speeds must be > 0 m/s"),
    (["study", "vehicle", "-p", SEDAN, "--classes", "Z", "-o", NEW], "ISO 8608 classes"),
    (["study", "laws", "-p", QC, "--laws", "bogus:1", "-o", NEW], "cannot read the damping law"),
    (["study", "laws", "-p", QC, "-t", "0", "-o", NEW], "must be > 0"),
    (["study", "laws", "-p", QC, "-o", "{d}/afile"], "exists and is not a folder"),
    (["study", "laws", "-p", QC, "-o", "/dev/x"], "pseudo-filesystem"),
    (["study", "rig-efficiency", "-t", "0", "-o", NEW], "duration must be finite and > 0 s"),
    (["study", "rig-efficiency", "--fidelity", "bogus", "-o", NEW], "fidelity must be"),
    (["study", "rig-efficiency", "-o", "{d}/afile"], "exists and is not a folder"),
    (["study", "rig-efficiency", "-o", "/proc/x"], "pseudo-filesystem"),
    (["run", "-o", "{d}/afile"], "exists and is not a folder"),
    (["run", "-o", "{d}/afile/x"], "a part of the path is a file"),
    (["sensitivity", "-p", QC, "-o", "{d}/afile"], "exists and is not a folder"),
    (["sensitivity", "-p", QC, "--set", "m_s=nan", "-o", NEW], "m_s = nan is invalid"),
    (["optimize", "-p", QC, "-o", "{d}/afile"], "exists and is not a folder"),
    (["optimize", "-p", QC, "--set", "m_s=nan", "-o", NEW], "m_s = nan is invalid"),
    (["bench-sweep", "-p", "wang_hybrid", "-o", "{d}/afile"], "exists and is not a folder"),
    (["bench-sweep", "-p", QC, "--set", "m_s=nan", "-o", NEW], "m_s = nan is invalid"),
    (["gallery", "-o", "{d}/afile"], "exists and is not a folder"),
    (["sweep", "{d}/s_q_sine.toml", "--serial", "--no-report", "-o", "{d}/afile"], "exists and is not a folder"),
    (["sweep", "{d}/s_q_sine.toml", "--serial", "--no-report", "-o", "{d}/afile/x"], "a part of the path is a file"),
    (["sweep", "{d}/nonexist.toml", "-o", NEW], "does not exist"),
    # fmu export: its options, and its --output
    (["fmu", "export", "-p", QC, "-o", "{d}/f.zip"], "must end in .fmu"),
    (["fmu", "export", "-p", QC, "-o", "{d}"], "must end in .fmu"),
    (["fmu", "export", "-p", QC, "-o", "{d}/nodir/f.fmu"], "does not exist: create it first"),
    # reproducers: a file in the way was called a folder that 'does not exist'; /proc failed on a '.part' file
    (["fmu", "export", "-p", QC, "-o", "{d}/afile/f.fmu"], "'{d}/afile' exists and is not a folder"),
    (["fmu", "export", "-p", QC, "-o", "/proc/f.fmu"], "pseudo-filesystem"),
    (["fmu", "export", "-p", QC, "--model", "half", "-o", "{d}/new_f.fmu"], "--model half applies to vehicle"),
    (["fmu", "export", "-p", QC, "--model", "full", "-o", "{d}/new_f.fmu"], "--model full applies to vehicle"),
    (["fmu", "export", "-p", SEDAN, "--model", "quarter", "-o", "{d}/new_f.fmu"], "is a vehicle: --model half"),
    (["fmu", "export", "-p", SEDAN, "--model", "bogus", "-o", "{d}/new_f.fmu"], "quarter, half or full"),
    (["fmu", "export", "-p", SEDAN, "--tire-damping-frequency", "10", "-o", "{d}/new_f.fmu"], "constant c_t"),
    (["fmu", "export", "-p", QC, "--tire-damping-frequency", "0", "-o", "{d}/new_f.fmu"], "leave it unset"),
    (["fmu", "export", "-p", QC, "--substeps", "0", "-o", "{d}/new_f.fmu"], "substeps must be a whole number"),
    (["fmu", "export", "-p", QC, "--substeps", "100000000", "-o", "{d}/new_f.fmu"], "substeps must be"),
    (["fmu", "export", "-p", QC, "--step-size", "0", "-o", "{d}/new_f.fmu"], "step_size must be a number > 0 s"),
    (["fmu", "export", "-p", QC, "--step-size", "nan", "-o", "{d}/new_f.fmu"], "step_size must be a number > 0 s"),
    (["fmu", "export", "-p", QC, "--set", "m_s=-3", "-o", "{d}/new_f.fmu"], "m_s = -3.0 is invalid"),
    (["fmu", "export", "-p", QC, "--set", "bogus=3", "-o", "{d}/new_f.fmu"], "unknown parameter 'bogus'"),
    (["fmu", "export", "-p", QC, "--set", "damper_map={d}/h2.csv", "-o", "{d}/new_f.fmu"], "the header must be"),
    (["fmu", "export", "-p", "nope", "-o", "{d}/new_f.fmu"], "unknown preset 'nope'"),
    # the rig's FMU carries its chain by default (which reads these); the linear one refuses them
    (
        ["fmu", "export", "-p", RIG, "--chain", "none", "--set", "ocv_table={d}/ocvbom.csv", "-o", "{d}/new_f.fmu"],
        "sets the harvesting chain",
    ),
    (
        ["fmu", "export", "-p", RIG, "--chain", "none", "--set", "f_pwm=20000", "-o", "{d}/new_f.fmu"],
        "sets the harvesting chain",
    ),
    (["fmu", "export", "-p", QC, "--set", "F_c=50", "-o", "{d}/new_f.fmu"], "the FMU is linear"),
    (["fmu", "export", "-p", QC, "--set", "stroke_max=0.1", "-o", "{d}/new_f.fmu"], "the FMU is linear"),
    (["fmu", "export", "-p", QC, "--set", "transmission=rectifier", "-o", "{d}/new_f.fmu"], "the FMU is linear"),
    (["fmu", "export", "-p", SEDAN, "--model", "half", "--set", "c_e=2000", "-o", "{d}/new_f.fmu"], "did you mean"),
    (["fmu", "export", "-p", SEDAN, "--set", "damper_map_f={d}/map.csv", "-o", "{d}/new_f.fmu"], "linear dampers"),
    (["fmu", "export", "-p", QC, "--step-size", "inf", "-o", "{d}/new_f.fmu"], "step_size must be a number > 0 s"),
    (["fmu", "export", "-p", QC, "-o", "{d}/new_f.fmu "], "must end in .fmu"),
    (["fmu", "export", "-p", "wang_hybrid", "--tire-damping-frequency", "nan", "-o", "{d}/new_f.fmu"], "> 0 Hz"),
    (["fmu", "export", "-p", "wang_hybrid", "--tire-damping-frequency", "-1", "-o", "{d}/new_f.fmu"], "> 0 Hz"),
]


@pytest.mark.parametrize(
    "args, message", REFUSALS, ids=[" ".join(a[:3]) + f" #{i}" for i, (a, _) in enumerate(REFUSALS)]
)
def test_refused_in_one_line_and_nothing_written(d, args, message):
    line = run_error(*fill(args, d))
    assert line.startswith("error: ") and message.format(d=d) in line, line
    assert not (d / "new_out").exists() and not (d / "new_f.fmu").exists()  # a refused run creates nothing


# --------------------------------------------------------------------------- warnings: stderr and JSON
@pytest.mark.parametrize(
    "args, text",
    [
        (["simulate", "-p", QC, "--road", "sine:3:0.01", "-t", "2", "--sample-rate", "6.1"], "about 17.5%"),
        (["simulate", "-p", QC, "--road", "sine:3:0.01", "-t", "2", "--sample-rate", "20"], "about 86.1%"),
        (["sweep", "{d}/s_q_sine.toml", "--serial", "--no-report", "-o", "{d}/sw_sine"], "about 86.1%"),
        (["simulate", "-p", SEDAN, "--road", "sine:3:0.01", "-t", "2", "--sample-rate", "20"], "about 86.1%"),
        (
            ["simulate", "-p", SEDAN, "--model", "half", "--road", "sine:3:0.01", "-t", "2", "--sample-rate", "20"],
            "about 86.1%",
        ),
        (
            [
                "simulate",
                "-p",
                QC,
                "--road",
                "sine:3:0.01",
                "-t",
                "2",
                "--control",
                "skyhook:2000",
                "--sample-rate",
                "20",
            ],
            "about 86.1%",
        ),
    ],
)
def test_low_sample_rate_warns_with_the_sinc4_share(d, args, text):
    # oracle: the first-order hold keeps sinc⁴(f/fs) of a sine's power: sinc⁴(3/20) = 0.861, sinc⁴(3/6.1) = 0.175
    res = runner.invoke(app, [*fill(args, d), "--json"])
    assert res.exit_code == 0, res.output
    warn = [ln for ln in res.stderr.splitlines() if ln.startswith("warning: ")]
    assert len(warn) == 1 and text in warn[0]
    assert any(text in w for w in json.loads(res.stdout)["warnings"])


# --------------------------------------------------------------------------- right answers against oracles
def test_byte_order_mark_and_header_are_not_data_in_simulate(d):
    # oracle: the same numbers without the BOM and header (identical samples: 1e-12 relative)
    a = run_json("simulate", "-p", QC, "--road", f"csv:{d}/h2bom.csv:8", "-t", "2")
    b = run_json("simulate", "-p", QC, "--road", f"csv:{d}/h2.csv:8", "-t", "2")
    assert rel(a["power_motor_mean_w"], b["power_motor_mean_w"]) < 1e-12 and a["power_motor_mean_w"] > 1.0


def test_half_car_three_columns_with_bom_are_the_two_column_profile(d):
    # oracle: a 2-column profile is both tracks identical (theory §9.2), so h3bom (h, h) == h2 (1e-12)
    a = run_json("simulate", "-p", SEDAN, "--model", "half", "--road", f"csv:{d}/h3bom.csv:8", "-t", "2")
    b = run_json("simulate", "-p", SEDAN, "--model", "half", "--road", f"csv:{d}/h2.csv:8", "-t", "2")
    assert rel(a["power_motor_mean_w"], b["power_motor_mean_w"]) < 1e-12


@pytest.mark.parametrize("name", ["iri2bom.csv", "iri2bomh.csv"])
def test_iri_of_a_bom_file_is_the_plain_file_s(d, name):
    a, b = run_json("iri", str(d / name)), run_json("iri", str(d / "iri2.csv"))
    assert rel(a["iri_m_per_km"], b["iri_m_per_km"]) < 1e-12 and a["n_points"] == b["n_points"] == 800


def test_iri_is_linear_in_the_heights_and_zero_on_a_flat_road(d):
    # oracle: the golden car is linear and the IRI its mean rectified slope: 2x heights, 2x IRI; flat, 0 (1e-12)
    a, b = run_json("iri", str(d / "iri2.csv")), run_json("iri", str(d / "iri2x.csv"))
    assert rel(b["iri_m_per_km"], 2 * a["iri_m_per_km"]) < 1e-12 and a["iri_m_per_km"] > 0.5
    assert run_json("iri", str(d / "iriflat.csv"))["iri_m_per_km"] == pytest.approx(0.0, abs=1e-12)


def test_route_quarter_car_profile_with_bom_is_simulate(d):
    # oracle: a profile segment is `simulate` from rest over its length/speed (40 m / 8 m/s = 5 s), E = P̄ T (1e-12)
    r = run_json("route", str(d / "r_p_bom.toml"), "-p", QC)
    s = run_json("simulate", "-p", QC, "--road", f"csv:{d}/h2.csv:8", "-t", "5")
    assert r["duration_s"] == pytest.approx(5.0, rel=1e-12)
    assert rel(r["energy_wh"], s["power_motor_mean_w"] * 5.0 / 3600.0) < 1e-12


@pytest.mark.parametrize("control", ["constant:1000", "skyhook:2000"])
def test_chain_and_semi_active_car_read_a_bom_profile(d, control):
    # oracle: the BOM and header are not data: every number of the run on the plain file (1e-12)
    preset = RIG if control.startswith("constant") else QC
    a = run_json("simulate", "-p", preset, "--road", f"csv:{d}/h2bom.csv:8", "-t", "2", "--control", control)
    b = run_json("simulate", "-p", preset, "--road", f"csv:{d}/h2.csv:8", "-t", "2", "--control", control)
    numbers = [k for k, v in a.items() if isinstance(v, float) and "elapsed" not in k]
    assert len(numbers) >= 5
    for k in numbers:
        assert a[k] == pytest.approx(b[k], rel=1e-12, abs=1e-15), k


def test_failed_self_check_leaves_no_report_folder(d):
    # exit 3 (the averaging window is not settled at 1 s) must not leave an empty report folder behind
    res = runner.invoke(app, ["study", "rig-efficiency", "-t", "1", "-o", str(d / "new_out"), "--json"])
    assert res.exit_code == 3 and "failed its own check" in res.stderr
    assert not (d / "new_out").exists()


def test_linear_damper_map_with_bom_is_the_linear_damper(d):
    # oracle: a map through (-1, -1000), (0, 0), (1, 1000) is c_s = 1000 N·s/m (measured 3.4e-11: 1e-8)
    a = run_json(
        "simulate",
        "-p",
        QC,
        "--set",
        f"damper_map={d}/mapbom.csv",
        "--set",
        "c_s=0",
        "--road",
        "sine:2:0.01",
        "-t",
        "3",
    )
    b = run_json("simulate", "-p", QC, "--set", "c_s=1000", "--road", "sine:2:0.01", "-t", "3")
    for k in ("body_acceleration_rms", "power_motor_mean_w", "suspension_stroke_rms"):
        assert rel(a[k], b[k]) < 1e-8, k


def test_ocv_table_with_bom_reaches_the_chain(d):
    # the chain runs (exit 0) with a BOM'd OCV table; the ledger closes
    res = runner.invoke(
        app,
        [
            "simulate",
            "-p",
            RIG,
            "--set",
            f"ocv_table={d}/ocvbom.csv",
            "--road",
            "sine:3:0.008",
            "--control",
            "constant:1000",
            "-t",
            "2",
            "--json",
        ],
    )
    assert res.exit_code == 0, res.output


def test_linearity_of_the_sample_rate_run():
    # oracle: the linear car from rest is linear in the road: twice the amplitude, 4x the power (1e-9)
    a = run_json("simulate", "-p", QC, "--road", "sine:2:0.01", "-t", "3")
    b = run_json("simulate", "-p", QC, "--road", "sine:2:0.02", "-t", "3")
    assert rel(b["power_motor_mean_w"], 4 * a["power_motor_mean_w"]) < 1e-9
    assert rel(b["body_acceleration_rms"], 2 * a["body_acceleration_rms"]) < 1e-9


@pytest.mark.parametrize("preset, model", [(QC, None), (SEDAN, "half"), (SEDAN, "full")])
def test_route_iso_segment_is_random_times_its_duration(d, preset, model):
    # oracle: an ISO segment is exact spectral, E = P̄ L/u (theory §9.6): 1000 m at 20 m/s = 50 s (1e-9)
    extra = ["--model", model] if model else []
    r = run_json("route", str(d / "r_iso.toml"), "-p", preset, *extra)
    p = run_json("random", "-p", preset, "-c", "C", "-u", "20", *extra)
    assert rel(r["energy_wh"], p["power_motor_w"] * 50.0 / 3600.0) < 1e-9


def test_route_iso_segment_tracks_are_random_s_tracks(d):
    # oracle: a segment's own tracks = `random --tracks` of the half car, times its 50 s (1e-9)
    r = run_json("route", str(d / "r_seg_tracks.toml"), "-p", SEDAN, "--model", "half")
    p = run_json("random", "-p", SEDAN, "-c", "C", "-u", "20", "--model", "half", "--tracks", "independent")
    assert rel(r["energy_wh"], p["power_motor_w"] * 50.0 / 3600.0) < 1e-9


def test_tracks_name_is_case_insensitive_and_identical_has_no_roll():
    # oracle: identical tracks on a left/right-symmetric car excite no roll (0 to 1e-12); the spelling is one
    a = run_json("random", "-p", SEDAN, "-c", "C", "-u", "20", "--tracks", "Identical")
    b = run_json("random", "-p", SEDAN, "-c", "C", "-u", "20", "--tracks", "identical")
    assert a["roll_acceleration_rms"] == pytest.approx(0.0, abs=1e-12)
    assert rel(a["power_motor_w"], b["power_motor_w"]) < 1e-12


def test_half_car_on_identical_tracks_harvests_what_the_full_car_does():
    # oracle: with identical tracks the symmetric full car does not roll, so it is the half car (1e-9)
    h = run_json("random", "-p", SEDAN, "-c", "C", "-u", "20", "--model", "half", "--tracks", "identical")
    f = run_json("random", "-p", SEDAN, "-c", "C", "-u", "20", "--tracks", "identical")
    assert rel(h["power_motor_w"], f["power_motor_w"]) < 1e-9


def test_half_car_on_independent_tracks_takes_half_the_power_of_identical_ones():
    # oracle: the half car runs on the mean of two tracks; of two independent tracks of PSD S the mean has S/2 at
    # both axles (the wheelbase delay acts on both alike): powers halve, RMS values scale by 1/√2 (1e-12)
    a = run_json("random", "-p", SEDAN, "-c", "C", "-u", "20", "--model", "half", "--tracks", "independent")
    b = run_json("random", "-p", SEDAN, "-c", "C", "-u", "20", "--model", "half", "--tracks", "identical")
    assert rel(a["power_motor_w"], 0.5 * b["power_motor_w"]) < 1e-12
    for k in ("body_acceleration_rms", "pitch_acceleration_rms", "body_acceleration_wk_rms"):
        assert rel(a[k], b[k] / 2**0.5) < 1e-12, k


def test_half_car_modes_are_the_full_car_s_symmetric_ones():
    # oracle: the left/right-symmetric full car's heave, pitch and in-phase wheel hops do not couple to roll or axle
    # tramp, so they are the half car's modes (frequencies and damping ratios, 1e-12)
    h = run_json("modes", "-p", SEDAN, "--model", "half")
    f = run_json("modes", "-p", SEDAN)
    pairs = [
        ("heave", "heave"),
        ("pitch", "pitch"),
        ("wheel_hop_front", "wheel_hop_front"),
        ("wheel_hop_rear", "wheel_hop_rear"),
    ]
    for hn, fn in pairs:
        i, j = h["mode_names"].index(hn), f["mode_names"].index(fn)
        assert rel(h["natural_frequencies_hz"][i], f["natural_frequencies_hz"][j]) < 1e-12, hn
        assert rel(h["damping_ratios"][i], f["damping_ratios"][j]) < 1e-12, hn


def test_seat_y_does_nothing_without_roll_and_the_half_car_agrees():
    # oracle: on identical tracks the symmetric full car does not roll, so a seat's y changes nothing and the
    # full car's Wk at (x, y) is the half car's at x (1e-12)
    base = ("random", "-p", SEDAN, "-c", "C", "-u", "20", "--tracks", "identical", "--seat")
    a = run_json(*base, "0.3,0")["body_acceleration_wk_rms"]
    b = run_json(*base, "0.3,0.5")["body_acceleration_wk_rms"]
    c = run_json(*base, "0.3,0", "--model", "half")["body_acceleration_wk_rms"]
    assert rel(b, a) < 1e-12 and rel(c, a) < 1e-12


def test_full_car_seat_is_the_api_s():
    # oracle: the API's spectral statistics at the same seat (the CLI is a thin layer; 1e-12)
    from regensus.analysis.vehicle import vehicle_random_road_statistics
    from regensus.mechanics.vehicle import Vehicle

    a = run_json("random", "-p", SEDAN, "-c", "C", "-u", "20", "--seat", "0.5, 0.3")
    st = vehicle_random_road_statistics(Vehicle.from_preset(SEDAN), "C", 20.0, seat_position_m=(0.5, 0.3))
    assert rel(a["body_acceleration_wk_rms"], st.body_acceleration_wk_rms) < 1e-12


def sweep_rows(d: Path, name: str) -> pd.DataFrame:
    out = d / f"out_{name}"
    res = runner.invoke(app, ["sweep", str(d / f"{name}.toml"), "--serial", "--no-report", "-o", str(out), "--json"])
    assert res.exit_code == 0, res.output
    return pd.concat(pd.read_parquet(p) for p in sorted((out / "data").glob("*.parquet"))).sort_values("design")


def test_half_car_time_domain_sweep_is_simulate(d):
    # oracle: `simulate` of the same car, road, tracks and rate (the sweep calls the same stepping; 1e-9)
    rows = sweep_rows(d, "s_v_half")
    for c_e_f, row in zip((1000.0, 2000.0), rows.itertuples(), strict=True):
        s = run_json(
            "simulate",
            "-p",
            SEDAN,
            "--model",
            "half",
            "--tracks",
            "independent",
            "--road",
            "iso:C:20:2",
            "-t",
            "2",
            "--set",
            f"c_e_f={c_e_f}",
        )
        assert rel(row.power_motor_mean_w, s["power_motor_mean_w"]) < 1e-9


def test_half_car_random_sweep_with_seat_is_random(d):
    rows = sweep_rows(d, "s_v_rr_half")
    for c_e_f, row in zip((1000.0, 2000.0), rows.itertuples(), strict=True):
        r = run_json(
            "random",
            "-p",
            SEDAN,
            "-c",
            "C",
            "-u",
            "20",
            "--model",
            "half",
            "--tracks",
            "identical",
            "--seat",
            "0.3,0",
            "--set",
            f"c_e_f={c_e_f}",
        )
        assert rel(row.power_motor_w, r["power_motor_w"]) < 1e-6  # the sweep's 201-point grid vs refined: 1e-6
        assert rel(row.body_acceleration_wk_rms, r["body_acceleration_wk_rms"]) < 1e-6


@pytest.mark.parametrize("preset, name", [(QC, "c_e"), (SEDAN, "c_e_f")])
def test_lightly_damped_random_sweep_is_random(d, tmp_path, preset, name):
    # oracle: `random` (the refined spectral grid) at c_e = 30 N·s/m (a lightly damped corner) and 1500 N·s/m;
    # the sweep's grid agrees to 5.4e-7 measured: 1e-5
    sweep_file = tmp_path / "light.toml"
    sweep_file.write_text(
        f'preset = "{preset}"\nanalysis = "random_road"\n[design]\nmethod = "grid"\n[design.parameters]\n'
        f'{name} = {{ values = [30.0, 1500.0] }}\n[random_road]\nroad_class = "C"\nspeed_m_s = 20.0\n'
        'outputs = ["power_motor_w", "body_acceleration_rms", "tire_load_rms"]\n'
    )
    res = runner.invoke(app, ["sweep", str(sweep_file), "--serial", "--no-report", "-o", str(tmp_path / "o"), "--json"])
    assert res.exit_code == 0, res.output
    rows = pd.concat(pd.read_parquet(p) for p in sorted((tmp_path / "o" / "data").glob("*.parquet")))
    for v, row in zip((30.0, 1500.0), rows.sort_values("design").itertuples(), strict=True):
        r = run_json("random", "-p", preset, "-c", "C", "-u", "20", "--set", f"{name}={v}")
        for k in ("power_motor_w", "body_acceleration_rms", "tire_load_rms"):
            assert rel(getattr(row, k), r[k]) < 1e-5, (v, k)


def test_quarter_car_sweep_on_a_bom_profile_is_simulate(d):
    rows = sweep_rows(d, "s_q_csvbom")
    for c_e, row in zip((1000.0, 2000.0), rows.itertuples(), strict=True):
        s = run_json("simulate", "-p", QC, "--road", f"csv:{d}/h2.csv:8", "-t", "2", "--set", f"c_e={c_e}")
        assert rel(row.power_motor_mean_w, s["power_motor_mean_w"]) < 1e-9


def test_frozen_tire_law_sweep_is_simulate(d):
    # the sweep's tire_damping_frequency_hz is read when c_t is a law. oracle: `simulate` at the same frequency (1e-9)
    out = d / "out_tdf"
    args = ["sweep", str(d / "s_q_tdf.toml"), "--serial", "--no-report", "--set", "c_t=law", "-o", str(out), "--json"]
    assert runner.invoke(app, args).exit_code == 0
    rows = pd.concat(pd.read_parquet(p) for p in sorted((out / "data").glob("*.parquet"))).sort_values("design")
    for c_e, row in zip((1000.0, 2000.0), rows.itertuples(), strict=True):
        s = run_json(
            "simulate",
            "-p",
            QC,
            "--set",
            "c_t=law",
            "--set",
            f"c_e={c_e}",
            "--road",
            "sine:3:0.01",
            "-t",
            "2",
            "--sample-rate",
            "500",
            "--tire-damping-frequency",
            "7",
        )
        assert rel(row.power_motor_mean_w, s["power_motor_mean_w"]) < 1e-9


def test_fmu_frozen_tire_damping_is_the_power_law(d):
    # oracle: c_t = α f^β (theory §1.2) at the given frequency, and by default at the undamped wheel-hop frequency
    # that `modes` reports (1e-12)
    from regensus.parameters.presets import parameters

    p = parameters("wang_hybrid")
    e = run_json("fmu", "export", "-p", "wang_hybrid", "--tire-damping-frequency", "10", "-o", str(d / "w10.fmu"))
    assert rel(e["parameters"]["c_t"], p.c_t_alpha * 10.0**p.c_t_beta) < 1e-12
    f_hop = run_json("modes", "-p", "wang_hybrid")["natural_frequencies_hz"][1]
    e = run_json("fmu", "export", "-p", "wang_hybrid", "-o", str(d / "w.fmu"))
    assert rel(e["fixed_at_export"]["tire_damping_frequency_hz"], f_hop) < 1e-12
    assert rel(e["parameters"]["c_t"], p.c_t_alpha * f_hop**p.c_t_beta) < 1e-12


def test_study_vehicle_route_keeps_its_file_s_tracks(d):
    # the study's --tracks sets its spectral tables; its route runs on the route file's tracks (help says so).
    # oracle: `route` of the same file (1e-9)
    s = run_json(
        "study",
        "vehicle",
        "-p",
        SEDAN,
        "--route",
        str(d / "r_iso_identical.toml"),
        "--tracks",
        "independent",
        "--classes",
        "C",
        "--speeds",
        "72kmh",
        "-t",
        "2",
        "-o",
        str(d / "sv"),
    )
    r = run_json("route", str(d / "r_iso_identical.toml"), "-p", SEDAN)
    assert rel(s["summary"][0]["route_energy_wh"], r["energy_wh"]) < 1e-9
    assert "a --route keeps its file's tracks" in " ".join(
        runner.invoke(app, ["study", "vehicle", "--help"]).output.split()
    )


@pytest.mark.parametrize(
    "preset, model", [(QC, None), ("wang_hybrid", None), (SEDAN, "half"), (SEDAN, "full"), ("generic_sedan", None)]
)
def test_fmu_export_writes_the_model_asked(d, preset, model):
    out = d / f"{preset}_{model}.fmu"
    extra = ["--model", model] if model else []
    e = run_json("fmu", "export", "-p", preset, *extra, "-o", str(out))
    assert e["model"] == (model or ("full" if "sedan" in preset else "quarter"))
    with zipfile.ZipFile(out) as z:
        assert "modelDescription.xml" in z.namelist()


def test_route_quarter_car_on_two_different_tracks_is_refused_as_simulate(d):
    # reproducer: route ran a quarter car on a 3-column profile's left track and dropped the right one silently,
    # where simulate refuses the file for a quarter car; identical tracks (no data lost) still run
    line = run_error("route", str(d / "r_p_left.toml"), "-p", QC)
    assert "left and right tracks differ" in line and "segment 1" in line
    assert run_json("route", str(d / "r_p_left.toml"), "-p", SEDAN)["energy_wh"] > 0


@pytest.mark.parametrize(
    "args",
    [
        ["modes", "-p", QC, "--model", "full"],
        ["random", "-p", QC, "-c", "C", "-u", "20", "--model", "full"],
        ["simulate", "-p", QC, "--road", "sine:3:0.01", "-t", "1", "--model", "full"],
        ["random", "-p", QC, "-c", "C", "-u", "20", "--tracks", "isotropic"],
        ["random", "-p", QC, "-c", "C", "-u", "20", "--seat", "0,0"],
        ["route", "examples/route_mixed.toml", "-p", QC, "--model", "full"],
    ],
)
def test_vehicle_option_typed_at_its_default_on_a_quarter_car_is_refused(args):
    assert "applies to vehicle presets" in run_error(*args)


# --------------------------------------------------------------------------- help: nothing cut
def all_commands() -> list[list[str]]:
    root = typer.main.get_command(app)
    ctx = typer.Context(root)
    out = [[]]
    for n in root.list_commands(ctx):
        sub = root.get_command(ctx, n)
        out.append([n])
        if hasattr(sub, "list_commands"):  # a group (typer's own click, not the click package)
            out += [[n, m] for m in sub.list_commands(typer.Context(sub))]
    return out


@pytest.mark.parametrize("command", all_commands(), ids=lambda c: " ".join(c) or "regensus")
def test_help_renders_without_cut_text(command):
    # reproducer: group listings cut each command's line mid-sentence ("Natural frequencies ... named...")
    res = runner.invoke(app, [*command, "--help"])
    assert res.exit_code == 0, res.output
    body = [ln for ln in res.output.splitlines() if not ln.startswith("Usage:")]
    assert not any(ln.rstrip().endswith("...") or "…" in ln for ln in body), res.output


@pytest.mark.parametrize("group", [[], ["study"], ["fmu"]], ids=lambda g: " ".join(g) or "regensus")
def test_group_listing_shows_each_first_paragraph_whole(group):
    root = typer.main.get_command(app)
    grp = root
    for g in group:
        grp = grp.get_command(typer.Context(grp), g)
    text = "".join(runner.invoke(app, [*group, "--help"]).output.split())  # wrapping may break at hyphens
    for n in grp.list_commands(typer.Context(grp)):
        cmd = grp.get_command(typer.Context(grp), n)
        first = "".join((inspect.cleandoc(cmd.help or "")).split("\n\n")[0].split())
        assert first and first in text, (n, first)


@pytest.mark.parametrize(
    "args",
    [
        ["presets", QC],
        ["presets", SEDAN],
        ["presets", "wang_hybrid"],
        ["route", "{d}/r_p_bom.toml", "-p", QC],
        ["route", "{d}/r_iso.toml", "-p", SEDAN, "--model", "half"],
        ["route", "{d}/r_p_bom.toml", "-p", SEDAN],
        ["random", "-c", "C", "-u", "20", "-p", SEDAN],
        ["simulate", "-p", SEDAN, "--model", "half", "--road", "bump:0.05:0.5:10", "-t", "2"],
        ["fmu", "export", "-p", SEDAN, "-o", "{d}/human.fmu"],
    ],
    ids=lambda a: " ".join(a[:3]),
)
def test_human_tables_cut_no_value(d, args):
    # reproducer: at 80 columns route's segments table printed '13.…', '551…' for 13.8195 Wh and 551.322 Wh/100 km,
    # and presets cut symbols ('friction_smoot…'): a too-wide list is now a table per item, presets fold their text
    res = runner.invoke(app, fill(args, d))
    assert res.exit_code == 0, res.output
    assert "…" not in res.stdout, res.stdout


@pytest.mark.xfail(
    strict=True,
    reason="a resumed sweep with nothing left to compute reports no warnings: the sample-rate warning of its "
    "time-domain runs is raised inside each run (chunks.py), so the JSON of the rerun says warnings=[] for a "
    "dataset computed at a lossy rate; raising the check once from the spec needs the road and the car's wheel "
    "hop there (not a small change): left",
)
def test_resumed_sweep_repeats_its_settings_warning(d, tmp_path):
    args = ["sweep", str(d / "s_q_sine.toml"), "--serial", "--no-report", "-o", str(tmp_path / "o"), "--json"]
    first = runner.invoke(app, args)
    assert first.exit_code == 0 and any("about 86.1%" in w for w in json.loads(first.stdout)["warnings"])
    again = runner.invoke(app, args)
    assert again.exit_code == 0 and any("about 86.1%" in w for w in json.loads(again.stdout)["warnings"])


@pytest.mark.parametrize("preset, road", [(QC, "sine:3:0.01"), (SEDAN, "bump:0.05:0.5:10")])
def test_rerun_in_the_other_format_leaves_one_time_series(tmp_path, preset, road):
    # reproducer: parquet, then --format csv into the same --output left both files, the parquet an earlier run's
    out = tmp_path / "o"
    base = ["simulate", "-p", preset, "--road", road, "-t", "1", "-o", str(out)]
    run_json(*base)
    d = run_json(*base, "--set", "c_e_f=2000" if preset == SEDAN else "c_e=2000", "--format", "csv")
    assert (out / "simulation.csv").exists() and not (out / "simulation.parquet").exists()
    assert d["timeseries"] == str(out / "simulation.csv")
    run_json(*base)
    assert (out / "simulation.parquet").exists() and not (out / "simulation.csv").exists()
