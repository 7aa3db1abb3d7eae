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


def test_a_fetched_merl_material_is_found_by_name(tmp_path, monkeypatch, capsys):
    """``brdfkit info pink-felt`` (and any SOURCE ``pink-felt``) reads the file that
    ``brdfkit fetch merl pink-felt`` saved into the user cache; before that, one line says
    how to fetch it."""
    import numpy as np

    from brdfkit.measured.fetch import FILE_BYTES
    from brdfkit.sources import load_source

    monkeypatch.setenv("BRDFKIT_CACHE_DIR", str(tmp_path))
    assert main(["info", "pink-felt"]) == 2
    assert "not fetched yet: brdfkit fetch merl pink-felt" in capsys.readouterr().err
    merl = tmp_path / "merl"
    merl.mkdir()
    with open(merl / "pink-felt.binary", "wb") as f:  # a MERL file of constant 0.1
        np.array([90, 90, 180], np.int32).tofile(f)
        np.full(3 * 90 * 90 * 180, 0.1).tofile(f)
    assert (merl / "pink-felt.binary").stat().st_size == FILE_BYTES
    assert main(["info", "pink-felt", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["format"] == "merl"
    table = load_source("pink-felt")
    assert table.eval(np.array([0, 0, 1.0]), np.array([0, 0, 1.0]), "rgb").max() > 0


def test_compare_models_option_leaves_tables_to_the_tables(monkeypatch, tmp_path, capsys):
    """``compare --models ward gold.csv`` takes gold.csv as a TABLE, not a model name."""
    import brdfkit.reports

    seen = {}

    def fake(tables, out, models, *args, **kwargs):
        seen.update(tables=[str(t) for t in tables], models=list(models))
        return {"reports": [], "overview": None, "index": tmp_path / "r" / "index.html"}

    monkeypatch.setattr(brdfkit.reports, "run_compare", fake)
    table = str(ROOT / "measurements" / "red_plastic.csv")
    main(["compare", "--models", "ward", "lambert+ggx", table, "--out", str(tmp_path / "r")])
    assert seen == {"tables": [table], "models": ["ward", "lambert+ggx"]}
