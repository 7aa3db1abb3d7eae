"""examples/tour.ipynb executes from top to bottom (nbclient, a fresh python3 kernel), as a
user runs it from examples/, and shows what it promises: HTML summaries of the table, the
fit, the check report and the comparison, and pictures of the lobe, the slices and the
sphere."""

from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_tour_executes_and_shows_its_objects(monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    notebook = nbformat.read(EXAMPLES / "tour.ipynb", as_version=4)
    nbclient.NotebookClient(notebook, timeout=600, kernel_name="python3",
                            resources={"metadata": {"path": str(EXAMPLES)}}).execute()
    outputs = [o for c in notebook.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    html = [o["data"]["text/html"] for o in outputs if "text/html" in o.get("data", {})]
    pngs = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(html) >= 4, "table, fit, check report and comparison show as HTML"
    assert any("lambert+ggx" in h for h in html)
    assert len(pngs) >= 3, "the lobe, the polar slices and the sphere are pictures"
