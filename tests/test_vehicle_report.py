"""The vehicle report concludes: contents, Δ % against the baseline, a verdict from the numbers, links, files.

The study runs once per module on a small grid (class C at 36 and 72 km/h, a 5 s time-domain check, a short
route of one ISO segment); every check reads the page and ``summary.json`` it wrote.
"""

import json
import re
from html.parser import HTMLParser
from types import SimpleNamespace

import pandas as pd
import pytest
from typer.testing import CliRunner

from regensus.cli.studies import vehicle_study
from regensus.reporting.study_report import fmt_percent, fmt_value
from regensus.reporting.vehicle_report import write_vehicle_report
from regensus.studies.route import IsoSegment, Route
from regensus.studies.vehicle_study import run_vehicle_study

TAG = "C_at_20_m_s"


class _Tags(HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags: list[tuple[str, dict]] = []
        self.verdict = ""
        self._in = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.append((tag, a))
        self._in = self._in or a.get("id") == "verdict-text"

    def handle_endtag(self, tag):
        if tag == "p":
            self._in = False

    def handle_data(self, data):
        if self._in:
            self.verdict += data


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("vehicle_report")
    route = Route((IsoSegment("C", 20.0, 10_000.0, "isotropic", "country"),), "test route")
    result = run_vehicle_study(classes="C", speeds_m_s=(10.0, 20.0), route=route, duration_s=5.0)
    path = write_vehicle_report(result, out, command="pytest tests/test_vehicle_report.py")
    page = path.read_text(encoding="utf-8")
    tags = _Tags()
    tags.feed(page)
    payload = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    summary, deprecated = payload["summary"], payload.get("deprecated_keys", {})
    return SimpleNamespace(out=out, page=page, tags=tags, summary=summary, result=result, deprecated=deprecated)


def test_contents_anchors_exist(report):
    ids = {a["id"] for _, a in report.tags.tags if "id" in a}
    nav = re.search(r'<nav id="contents".*?</nav>', report.page, re.S)[0]
    toc = re.findall(r'href="#([^"]+)"', nav)
    for needed in ("verdict", "literature", "harvest", "corners", "modes", "check", "route", "files", "fig-modes"):
        assert needed in toc, needed
    internal = [a["href"][1:] for t, a in report.tags.tags if t == "a" and a.get("href", "").startswith("#")]
    assert not [h for h in internal if h not in ids]  # every in-page link lands on an element


def test_delta_column_is_relative_change_from_summary(report):
    car, base = report.summary
    cells = [a for t, a in report.tags.tags if t == "td" and "data-delta" in a]
    # 2 conditions × 4 quantities (comfort, tire load, stroke, damper power), every baseline value non-zero
    assert len(cells) == 8
    for a in cells:
        k = a["data-key"]
        oracle = (car[k] - base[k]) / base[k]  # oracle: the definition, from summary.json; rounding only
        assert float(a["data-delta"]) == pytest.approx(oracle, abs=1e-12), k
    # the EMD car's higher tire load is marked worse (red), as the numbers say
    assert car[f"tire_load_ratio_max_{TAG}"] > base[f"tire_load_ratio_max_{TAG}"]
    cls = re.search(rf'<td class="delta (\w*)" data-key="tire_load_ratio_max_{TAG}"', report.page)[1]
    assert cls == "bad"


def test_verdict_states_the_summary_numbers(report):
    car, base = report.summary
    v = " ".join(report.tags.verdict.split())
    p = car[f"power_motor_w_{TAG}"]
    # oracle: Wh/100 km = P · (100 km / u) / 3600 s/h at u = 20 m/s, from the summary's own power
    assert car[f"harvest_wh_per_100km_{TAG}"] == pytest.approx(p * 1e5 / 20.0 / 3600.0, rel=1e-12)
    assert f"On class C at 72 km/h (isotropic tracks) generic_sedan_emd harvests {fmt_value(p)} W" in v
    assert f"({fmt_value(car[f'harvest_wh_per_100km_{TAG}'])} Wh/100 km)" in v
    for key in (f"wk_rms_m_s2_{TAG}", f"tire_load_ratio_max_{TAG}"):
        d = (car[key] - base[key]) / base[key]
        assert f"{fmt_percent(d)} % {'higher' if d > 0 else 'lower'}" in v
        assert f"({fmt_value(car[key])} against {fmt_value(base[key])}" in v
    assert f"dissipate {fmt_value(base[f'power_suspension_w_{TAG}'])} W" in v
    assert f"it harvests {fmt_value(car['route_energy_wh'])} Wh" in v


def test_numbers_check_against_oracles(report):
    car, base = report.summary
    # oracle: conservation, the passive car's c_e = 0 harvests nothing; its ledger balances to rounding (1e-9)
    assert base[f"power_motor_w_{TAG}"] == 0.0 and base["route_energy_wh"] == 0.0
    assert car["sim_energy_relative_residual"] < 1e-9 and base["sim_energy_relative_residual"] < 1e-9
    # oracle: the route's one ISO segment is the spectral power times its duration, 10 km at 20 m/s = 500 s
    assert car["route_energy_wh"] == pytest.approx(car[f"power_motor_w_{TAG}"] * 500.0 / 3600.0, rel=1e-12)
    # oracle: the EMD car has c_s = 0, so all its damper power is harvested (harvest fraction ≤ 1, tires lossless)
    assert car[f"power_suspension_w_{TAG}"] == car[f"power_motor_w_{TAG}"]
    assert 0.0 <= car[f"harvest_fraction_{TAG}"] <= 1.0 + 1e-12


def test_files_are_linked_and_tidy(report):
    hrefs = [a["href"] for t, a in report.tags.tags if t == "a" and "href" in a and not a["href"].startswith("#")]
    assert hrefs and not [h for h in hrefs if not (report.out / h).is_file()]
    written = {str(p.relative_to(report.out)) for p in report.out.rglob("*") if p.is_file()} - {"report.html"}
    assert written <= set(hrefs), written - set(hrefs)
    for stem in ("modes", "frequency_response", "harvest", "comfort", "time_domain_check"):
        for ext in ("png", "svg", "csv"):
            assert (report.out / "figures" / f"{stem}.{ext}").is_file()
    df = pd.read_csv(report.out / "summary.csv", keep_default_na=False)
    assert list(df.columns) == ["design", "quantity", "condition", "value", "unit"]
    new = set(report.deprecated.values())  # summary.json's new names of renamed keys repeat the old keys' values
    want = [
        (r["design"], float(v)) for r in report.summary for k, v in r.items() if k not in ("design", "preset", *new)
    ]
    assert list(zip(df["design"], df["value"])) == want  # summary.json's numbers, bit for bit
    assert not df.duplicated(["design", "quantity", "condition"]).any() and (df["unit"] != "").all()
    for p in [*report.out.glob("*.csv"), *(report.out / "figures").glob("*.csv")]:
        for c in pd.read_csv(p, nrows=1).columns:
            assert "_per_" not in c and " " not in c and "/" not in c and "²" not in c, (p.name, c)
    assert "published values" in report.page.lower() and "Zuo &amp; Zhang 2013" in report.page


def test_strokes_in_mm(report):
    car = report.summary[0]
    assert "RMS stroke, worst corner [mm]" in report.page
    assert f">{fmt_value(car[f'stroke_rms_m_{TAG}'] * 1e3)[:3]}" in report.page  # shown ×1000


def test_cli_refuses_a_quarter_car_preset(tmp_path):
    import typer

    app = typer.Typer()
    from regensus.cli.common import guard

    app.command()(guard(vehicle_study))
    r = CliRunner().invoke(app, ["--preset", "li2019_car", "--output", str(tmp_path / "o")])
    assert r.exit_code == 2 and r.stderr.count("\n") == 1 and "li2019_car" in r.stderr
