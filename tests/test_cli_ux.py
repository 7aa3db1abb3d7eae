"""Command-line behaviour a user would expect (issue 18)."""

import json
from pathlib import Path

from brdfkit.cli import main

ROOT = Path(__file__).parents[1]


def test_fetch_list_honours_json(capsys):
    assert main(["fetch", "merl", "--list", "--json"]) == 0
    names = json.loads(capsys.readouterr().out)
    assert len(names) == 100 and "pink-felt" in names


def test_info_keeps_long_metadata_for_json(capsys):
    """A table's per-bin standard errors are summarized in the human output (about 600
    lines before) and kept whole in --json."""
    path = str(ROOT / "measurements" / "rough_gold.csv")
    assert main(["info", path]) == 0
    human = capsys.readouterr().out
    assert len(human.splitlines()) < 80 and "in full with --json" in human
    assert main(["info", path, "--json"]) == 0
    full = json.loads(capsys.readouterr().out)
    assert any(isinstance(v, list) and len(v) > 20 for v in full["metadata"].values())
