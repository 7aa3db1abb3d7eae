"""The API reference and user guide build with Sphinx, warnings as errors (issue 18):
``python -m sphinx -W -b html docs docs/_build``, here into a temporary directory (the
autosummary pages land in docs/api/, which git ignores)."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]


def test_sphinx_builds_without_warnings(tmp_path):
    pytest.importorskip("sphinx")
    pytest.importorskip("numpydoc")
    pytest.importorskip("myst_parser")
    run = subprocess.run([sys.executable, "-m", "sphinx", "-W", "-q", "-b", "html",
                          str(ROOT / "docs"), str(tmp_path / "html")],
                         capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr[-3000:]
    page = (tmp_path / "html" / "api" / "brdfkit.models.ashikhmin_shirley.html").read_text()
    assert "Ashikhmin" in page and "Notes" in page


def test_the_api_reference_lists_every_module():
    """docs/api.rst names each module of the package once (autosummary makes its page)."""
    listed = [line.strip() for line in (ROOT / "docs" / "api.rst").read_text().splitlines()
              if line.strip().startswith("brdfkit")]
    modules = sorted(".".join(p.relative_to(ROOT).with_suffix("").parts).removesuffix(".__init__")
                     for p in (ROOT / "brdfkit").rglob("*.py"))
    assert sorted(listed) == modules
