"""docs/examples/first-drop.ipynb runs from top to bottom (nbclient), so it never goes stale."""

from __future__ import annotations

from pathlib import Path

import pytest

NOTEBOOK = Path(__file__).resolve().parents[2] / "docs" / "examples" / "first-drop.ipynb"


@pytest.mark.slow
def test_first_drop_notebook_runs(tmp_path):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    text = "".join(o.get("text", "") for o in outputs)
    assert "v0 = 2.37" in text or "v0 = 2.38" in text  # the sample's impact speed
    assert (tmp_path / "first-drop" / "fits" / "summary.json").exists()
    assert (tmp_path / "first-drop" / "first-drop.png").stat().st_size > 10_000
