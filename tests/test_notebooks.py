"""Every notebook executes (at the tiny scale), so they cannot rot."""

import os
from pathlib import Path

import pytest

import forcehet

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOKS = sorted((Path(__file__).parent.parent / "notebooks").glob("*.ipynb"))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_notebook_runs(path, tmp_path, monkeypatch):
    monkeypatch.setenv("FORCEHET_STORE", str(tmp_path / "study.h5"))
    monkeypatch.setenv("FORCEHET_SCALE", "tiny")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    # The kernel runs in another folder: point it at the forcehet this test imports (an
    # installed one, or a developer's PYTHONPATH=python given relative to the checkout).
    here = str(Path(forcehet.__file__).resolve().parent.parent)
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([here, os.environ.get("PYTHONPATH", "")]))
    nb = nbformat.read(path, as_version=4)
    nbclient.NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) >= 10
