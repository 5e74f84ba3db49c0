"""examples/quickstart.ipynb runs top to bottom (nbclient), with a short duration."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

NOTEBOOK = Path(__file__).resolve().parents[1] / "examples" / "quickstart.ipynb"


def test_quickstart_notebook_executes(tmp_path: Path, monkeypatch) -> None:
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("ipykernel")
    # the kernel inherits the environment: a short run into this test's folder
    monkeypatch.setenv("POREGRAIN_NOTEBOOK_DURATION", os.environ.get("NB_DURATION", "1e-3"))
    monkeypatch.setenv("POREGRAIN_NOTEBOOK_OUT", str(tmp_path / "run"))
    monkeypatch.delenv("MPLBACKEND", raising=False)  # the notebook draws inline
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()
    outputs = [o for cell in nb.cells if cell.cell_type == "code" for o in cell.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    text = "".join(o.get("text", "") for o in outputs if o.get("output_type") == "stream")
    assert "stopped: stop_time" in text and "P_mean =" in text and "second half: mu_a" in text
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) == 2  # the state and the time series
    assert (tmp_path / "run" / "output.h5").exists()
