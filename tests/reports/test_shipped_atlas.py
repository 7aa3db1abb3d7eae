"""The shipped atlas of the 100 MERL stand-ins (reports/merl-standins-atlas, issue 19): whole,
self-consistent, and with brdfkit's fits not worse than the published ones in at least 90 %
of the pairs."""

import json
import re
from pathlib import Path

import pytest

from brdfkit.reports.atlas_sections import TIE_TOLERANCE

ATLAS = Path(__file__).resolve().parents[2] / "reports" / "merl-standins-atlas"


@pytest.fixture(scope="module")
def atlas():
    return json.loads((ATLAS / "atlas.json").read_text())


def test_every_model_on_every_stand_in(atlas):
    assert len(atlas["materials"]) == 100
    assert atlas["failed"] == []
    for material in atlas["materials"]:
        assert set(atlas["fits"][material]) == set(atlas["models"])
    assert "not the measurements" in atlas["source_description"]


def test_own_fits_not_worse_than_the_published_in_90_percent(atlas):
    """The counts are those of the rows, and each row's verdict is that of its two losses."""
    ovp = atlas["own_vs_published"]
    rows = ovp["rows"]
    assert ovp["pairs"] == len(rows) >= 1000
    for r in rows:
        assert r["not_worse"] == (r["own_loss"] <= r["published_loss"] * (1 + TIE_TOLERANCE))
    assert ovp["not_worse"] == sum(r["not_worse"] for r in rows)
    assert ovp["not_worse"] >= 0.9 * ovp["pairs"]
    assert {r["source"] for r in rows} == {"Ngan et al. 2005", "Low 2012", "Bagher 2012"}


def test_the_page_shows_its_figures_and_no_path_of_the_machine_it_ran_on():
    page = (ATLAS / "index.html").read_text()
    figures = re.findall(r'src="([^"]+\.png)"', page)
    assert len(figures) == 4
    assert all((ATLAS / f).is_file() for f in figures)
    for text in (page, (ATLAS / "atlas.json").read_text()):
        assert not re.search(r"/(work|tmp|home|root)/", text)
