"""The default study's report as a person sees it: served on localhost, opened in headless Chromium.

Checks that every figure loaded with a non-zero size, that the summary table holds finite
numbers, and saves a screenshot in pytest's tmp folder (the suite writes nowhere else).
Needs Debian's chromium (installed by .ci/run) and the playwright package (test extras).
"""

import functools
import http.server
import math
import shutil
import threading
from pathlib import Path

import pytest

from regensus.reporting.study_report import write_report
from regensus.studies.scenario import Scenario, run_study

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
sync_api = pytest.importorskip("playwright.sync_api")
pytestmark = pytest.mark.skipif(
    not Path(CHROMIUM).exists(), reason="needs chromium: apt-get install chromium chromium-driver (.ci/run installs it)"
)
ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-quic",
    "--no-first-run",
    "--disable-component-update",
    "--disable-sync",
]


@pytest.fixture(scope="module")
def served(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    write_report(run_study(Scenario()), out, command="pytest tests/test_browser.py")
    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(out))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{server.server_address[1]}/report.html", out
    server.shutdown()


def test_report_in_headless_chromium(served, tmp_path):
    url, out = served
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        page = browser.new_page(viewport={"width": 1366, "height": 900})
        failed = []
        page.on("requestfailed", lambda r: failed.append(r.url))
        page.goto(url, wait_until="load")
        figures = page.query_selector_all("figure svg")
        assert len(figures) >= 6
        for svg in figures:
            box = svg.bounding_box()
            assert box is not None and box["width"] > 100 and box["height"] > 50, box
        cells = page.eval_on_selector_all("#summary-table td.num", "els => els.map(e => e.textContent.trim())")
        assert len(cells) > 20
        for text in cells:
            assert math.isfinite(float(text)), text
        assert not failed, failed  # self-contained: nothing else was requested
        shot = tmp_path / "report.png"
        page.screenshot(path=str(shot), full_page=False)
        assert shot.stat().st_size > 10_000
        browser.close()
    print(f"screenshot: {shot}")  # the suite writes only to temporary folders (issue 19)
