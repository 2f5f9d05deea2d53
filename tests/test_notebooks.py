"""The notebooks in experiments/notebooks run against the installed package (install cell skipped,
parameters cell replaced by small settings), so they cannot rot."""

from __future__ import annotations

from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOKS = Path(__file__).resolve().parents[1] / "experiments" / "notebooks"
RESULTS = NOTEBOOKS.parent / "results"
SMALL = {
    "quickstart.ipynb": f"SECONDS = 4.0\nCARTPOLE_RESULT = {str(RESULTS / 'cartpole')!r}",
    "legacy_parking_and_table1.ipynb": (
        "ROUNDS = 2\nPOP = 16\nEPISODES = (2, 1)\nSTEPS = 3\nMODELS = ('TDNN-10D-10-3', 'LSTM-4-3')"
    ),
    "noise_resilience.ipynb": (
        "STDS_MV = (0.0, 5.0)\nSEEDS = 2\nEPISODES = 2\nSTEPS = 3\nRNN = 'LSTM-4-3'"
    ),
}


def test_every_notebook_has_small_settings():
    assert sorted(p.name for p in NOTEBOOKS.glob("*.ipynb")) == sorted(SMALL)


@pytest.mark.parametrize("name", sorted(SMALL))
def test_notebook_runs(name, tmp_path):
    book = nbformat.read(NOTEBOOKS / name, as_version=4)
    tags = [set(c.get("metadata", {}).get("tags", [])) for c in book.cells]
    assert tags[1] == {"install"} and sum("parameters" in t for t in tags) == 1
    cells = []
    for cell, t in zip(book.cells, tags, strict=True):
        if "install" in t:
            continue
        if "parameters" in t:
            cell.source = SMALL[name]
        cells.append(cell)
    book.cells = cells
    client = nbclient.NotebookClient(
        book, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()
    errors = [
        o
        for c in book.cells
        if c.cell_type == "code"
        for o in c.outputs
        if o.output_type == "error"
    ]
    assert not errors
