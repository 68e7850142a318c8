"""The notebooks of examples/ run top to bottom, and git holds them with their outputs stripped.

Each notebook is executed in memory with nbclient on the ``python3`` kernel (ipykernel's spec, which
jupyter_client finds in the venv and starts with this interpreter), from the repository root and with
``MPLBACKEND=Agg``. The notebooks carry their own oracle checks as ``assert`` cells (closed-form natural
frequencies and input powers, energy ledgers, the harmonic power balance against a numpy solve), so a
notebook that runs is a notebook whose numbers passed them. The file on disk is never rewritten.
"""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
NOTEBOOKS = (
    "tutorial.ipynb",
    "study_a_damping_choice.ipynb",
    "study_b_energy_split.ipynb",
    "vehicle_harvest.ipynb",
    "real_dampers.ipynb",
    "fmu_export.ipynb",
    "control_loop.ipynb",
    "whole_car.ipynb",
)
#: per-cell limit [s]: generous, since a fresh install compiles the numba kernels on first use
CELL_TIMEOUT_S = 600


def run_notebook(path: Path) -> None:
    """Execute the notebook at ``path`` in memory; on an error, fail with the failing cell's index and source."""
    nb = nbformat.read(path, as_version=4)
    started: list[int] = []
    client = NotebookClient(
        nb,
        timeout=CELL_TIMEOUT_S,
        kernel_name="python3",
        resources={"metadata": {"path": str(ROOT)}},
        on_cell_execute=lambda cell, cell_index: started.append(cell_index),
    )
    try:
        client.execute()
    except CellExecutionError as e:
        i = started[-1] if started else -1
        source = nb.cells[i].source if started else "(no cell started)"
        pytest.fail(f"{path.name}: cell {i} failed\n--- source ---\n{source}\n--- error ---\n{e}", pytrace=False)
    n_code = sum(1 for c in nb.cells if c.cell_type == "code")
    ran = sum(1 for c in nb.cells if c.cell_type == "code" and c.get("execution_count") is not None)
    assert ran == n_code, f"{path.name}: {ran} of {n_code} code cells ran"


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_runs(name, monkeypatch):
    monkeypatch.chdir(ROOT)
    monkeypatch.setenv("MPLBACKEND", "Agg")  # the kernel inherits the environment: no display needed
    run_notebook(EXAMPLES / name)


def test_a_failing_cell_is_reported_with_its_source(tmp_path, monkeypatch):
    """The runner above must fail, and name the cell: a notebook whose second cell's assert is false."""
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = nbformat.v4.new_notebook(
        cells=[nbformat.v4.new_code_cell("x = 1"), nbformat.v4.new_code_cell("assert x == 2, 'x is not 2'")],
        metadata={"kernelspec": {"name": "python3", "display_name": "Python 3", "language": "python"}},
    )
    path = tmp_path / "broken.ipynb"
    nbformat.write(nb, path)
    with pytest.raises(pytest.fail.Exception) as info:
        run_notebook(path)
    message = str(info.value)
    assert "cell 1 failed" in message and "assert x == 2, 'x is not 2'" in message and "AssertionError" in message


def test_committed_notebooks_are_stripped():
    found = sorted(p.name for p in EXAMPLES.glob("*.ipynb"))
    assert set(NOTEBOOKS) <= set(found), f"examples/ lacks {sorted(set(NOTEBOOKS) - set(found))}"
    for name in found:
        nb = nbformat.read(EXAMPLES / name, as_version=4)
        nbformat.validate(nb)
        assert nb.metadata.get("kernelspec", {}).get("name") == "python3", f"examples/{name}: kernelspec is not python3"
        for i, cell in enumerate(nb.cells):
            if cell.cell_type != "code":
                continue
            assert cell.outputs == [], f"examples/{name}: code cell {i} has outputs; strip them before committing"
            assert cell.execution_count is None, f"examples/{name}: code cell {i} has an execution count"


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_has_a_figure_and_an_oracle(name):
    """Each notebook explains, draws and checks: markdown cells, a figure, and an assert with its oracle named."""
    nb = nbformat.read(EXAMPLES / name, as_version=4)
    code = [c.source for c in nb.cells if c.cell_type == "code"]
    assert sum(c.cell_type == "markdown" for c in nb.cells) >= 3, f"examples/{name}: too little explanation"
    assert any("plt.subplots" in s for s in code), f"examples/{name}: no figure"
    checked = [s for s in code if "assert " in s]
    assert checked, f"examples/{name}: no assert"
    assert all("# oracle:" in s for s in checked), f"examples/{name}: an assert cell does not name its oracle"
