"""Progress bars: drawn on a terminal with a count, silent otherwise, and the results unchanged."""

from __future__ import annotations

import os
import subprocess
import sys

from regensus.progress import progress_bar


def test_silent_off_a_terminal(capsys):
    with progress_bar(3, "work") as advance:
        for _ in range(3):
            advance()
    assert capsys.readouterr().err == ""  # pytest's stderr is not a terminal


def test_bar_on_a_terminal_shows_count_and_eta():
    # stderr on a pseudo-terminal: rich draws the bar with "n/N", elapsed and ETA
    code = (
        "import time\nfrom regensus.progress import progress_bar\n"
        "with progress_bar(4, 'runs') as advance:\n"
        "    for i in range(4):\n        time.sleep(0.15)\n        advance(description=f'runs: {i + 1} done')\n"
    )
    primary, secondary = os.openpty()
    proc = subprocess.Popen([sys.executable, "-c", code], stderr=secondary, env={**os.environ, "COLUMNS": "120"})
    os.close(secondary)
    proc.wait(timeout=120)
    chunks = []
    while True:
        try:
            data = os.read(primary, 65536)
        except OSError:
            break
        if not data:
            break
        chunks.append(data)
    os.close(primary)
    err = b"".join(chunks).decode(errors="replace")
    assert proc.returncode == 0, err
    assert "/4" in err and "ETA" in err and "runs" in err, err


def test_pso_result_is_the_same_with_and_without_progress():
    from regensus.design.optimize import optimize_pso

    a = optimize_pso("wang_1hz", pop_size=8, n_gen=4, progress=False)
    b = optimize_pso("wang_1hz", pop_size=8, n_gen=4, progress=True)
    assert a.x.tolist() == b.x.tolist() and a.history.tolist() == b.history.tolist()
