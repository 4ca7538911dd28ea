"""The notebooks of experiments/notebooks run end to end (small sizes) and are committed clean.

Each notebook reads ``GUIDE_DOG_QUICK=1`` (short sweeps and runs) and writes into
``GUIDE_DOG_OUT``; both are set here, so ``make test`` keeps them from rotting.
"""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOK_DIR = Path(__file__).resolve().parents[2] / "experiments" / "notebooks"
EXPECTED = ("estimator_frequency_response", "passivity", "study_analysis")
NOTEBOOKS = sorted(NOTEBOOK_DIR.glob("*.ipynb"))


def test_expected_notebooks_exist():
    assert {p.stem for p in NOTEBOOKS} >= set(EXPECTED)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_is_committed_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert not cell.outputs and cell.execution_count is None, (
                f"{path.name}: clear the outputs before committing"
            )


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs(path, tmp_path, monkeypatch):
    monkeypatch.setenv("GUIDE_DOG_QUICK", "1")
    monkeypatch.setenv("GUIDE_DOG_OUT", str(tmp_path))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(nb, timeout=600, kernel_name="python3",
                            resources={"metadata": {"path": str(path.parent)}})
    client.execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs
              if o.output_type == "error"]
    assert not errors
