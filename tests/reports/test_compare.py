"""brdfkit compare on a tiny table: the numbers are brdfkit fit's, the winner is the model
the table was made from, failures are reported, reruns reuse the fits (and refit when the
fit options change), the overview ranks by the geometric mean of the errors' ratios to the
best (test_verdicts has the numbers)."""

import contextlib
import io
import json
from html import unescape
from pathlib import Path

import numpy as np
import pytest

import brdfkit.reports.compare as compare_module
from brdfkit.cli import main
from brdfkit.errors import BRDFKitError
from brdfkit.reports import run_compare
from brdfkit.reports.compare import DEFAULT_MODELS, headline, ranked

SPECS = ["lambert", "ward"]


def _cli_json(argv) -> dict:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(argv) == 0
    return json.loads(out.getvalue())


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory, table_path):
    out = tmp_path_factory.mktemp("report")
    run_compare([table_path], out, SPECS, seed=3, progress=False, figures=False)
    return out


def test_report_numbers_equal_brdfkit_fit(report_dir, table_path):
    report = json.loads((report_dir / "report.json").read_text())
    for spec in SPECS:
        fit = _cli_json(["fit", str(table_path), "--model", spec, "--seed", "3", "--json"])
        rec = report["fits"]["ngan"][spec]
        assert rec["loss_value"] == fit["loss_value"]
        assert rec["losses"] == fit["losses"]
        assert rec["rmse"] == fit["rmse"]
        assert rec["fit"]["parameters"] == fit["parameters"]


def test_the_generating_model_wins(report_dir):
    report = json.loads((report_dir / "report.json").read_text())
    assert report["winner"] == "ward"  # the table is a Ward BRDF: ward fits it (near) exactly
    ward, lam = (report["fits"]["ngan"][s]["losses"]["ngan"] for s in ("ward", "lambert"))
    assert ward < 1e-3 * lam
    assert report["rank"] == "heldout" and report["verdict"] == "fits"  # no standard errors
    assert report["headline"].startswith("ward reproduces tiny_ward best: its held-out ngan "
                                          "error is")
    assert "lower than the runner-up lambert" in report["headline"]
    html = (report_dir / "index.html").read_text()
    assert report["headline"] in unescape(html)
    for metric in ("ngan", "low-e2", "rmse", "heldout", "aic", "bic"):
        assert [r["spec"] for r in report["rankings"]["ngan"][metric]][0] == "ward"
    assert report["ranking"] == report["rankings"]["ngan"]["heldout"]


def test_checks_match_the_claims(report_dir):
    report = json.loads((report_dir / "report.json").read_text())
    lam = report["fits"]["ngan"]["lambert"]["checks"]
    # a fitted Lambertian: f = A/π is reciprocal and its albedo is A <= 1
    assert lam["reciprocity"]["passed"] and lam["energy"]["passed"]
    albedo = max(report["fits"]["ngan"]["lambert"]["fit"]["parameters"]["albedo"]["value"])
    assert lam["energy"]["worst"]["value"] == pytest.approx(albedo, rel=1e-6)
    assert report["fits"]["ngan"]["lambert"]["family"] == "physically based"
    assert report["fits"]["ngan"]["ward"]["family"] == "empirical"


def test_rerun_reuses_the_fits(report_dir, table_path, monkeypatch):
    def no_fit(*a, **k):
        raise AssertionError("refitted although the fit was cached")

    monkeypatch.setattr(compare_module, "fit", no_fit)
    done = run_compare([table_path], report_dir, SPECS, seed=3, progress=False, figures=False)
    recs = done["reports"][0]["fits"]["ngan"]
    assert all(recs[s]["cached"] for s in SPECS)
    first = json.loads((report_dir / "report.json").read_text())
    assert first["fits"]["ngan"]["ward"]["losses"] == recs["ward"]["losses"]


def test_another_seed_is_not_reused(report_dir, table_path, monkeypatch):
    calls = []
    real = compare_module.fit

    def counting(*a, **k):
        calls.append(k["seed"])
        return real(*a, **k)

    monkeypatch.setattr(compare_module, "fit", counting)
    run_compare([table_path], report_dir / "other", ["lambert"], seed=4, progress=False,
                figures=False)
    assert calls == [4]


def test_a_failing_model_is_reported_not_fatal(tmp_path, table_path, monkeypatch):
    real = compare_module.fit

    def flaky(model, table, **k):
        if model.spec == "lambert":
            raise FloatingPointError("did not converge (test)")
        return real(model, table, **k)

    monkeypatch.setattr(compare_module, "fit", flaky)
    done = run_compare([table_path], tmp_path, SPECS, progress=False, figures=False)
    report = done["reports"][0]
    assert report["winner"] == "ward"
    assert report["failed"] == [{"spec": "lambert", "loss": "ngan", "status": "error",
                                 "error": "FloatingPointError: did not converge (test)"}]
    assert "did not converge (test)" in (tmp_path / "index.html").read_text()
    assert not list((tmp_path / "fits").glob("lambert__*"))  # a failure is not cached


def test_fit_options_reach_fit_and_the_cache_key(report_dir, table_path, monkeypatch):
    calls = []
    real = compare_module.fit

    def recording(*a, **k):
        calls.append(k)
        return real(*a, **k)

    monkeypatch.setattr(compare_module, "fit", recording)
    out = report_dir / "options"
    options = {"global_evals": 150}  # any fit() keyword argument
    for fit_options in (None, options, options):
        run_compare([table_path], out, ["lambert"], seed=3, progress=False, figures=False,
                    fit_options=fit_options)
    # the fit without options is not reused with them; the one with them is cached under them
    # (and compare's own progress display holds the fits' bars off)
    quiet = {"loss": "ngan", "seed": 3, "progress": False}
    assert calls == [quiet, {**quiet, **options}]


def test_overview_across_tables(tmp_path, table_path, make_table):
    second = make_table(tmp_path / "tiny_lambert.csv", "lambert", {"albedo": "0.5,0.4,0.3"})
    done = run_compare([table_path, second], tmp_path / "both", SPECS, progress=False,
                       figures=False)
    ov = done["overview"]
    assert ov["materials"] == ["tiny_ward", "tiny_lambert"]
    assert ov["metric"] == "held-out ngan"
    values = {s: [r["fits"]["ngan"][s]["stats"]["heldout"] for r in done["reports"]]
              for s in SPECS}
    best = np.min(list(values.values()), axis=0)
    for row in ov["summary"]:
        ratios = np.array(values[row["spec"]]) / best
        assert row["geomean_ratio"] == pytest.approx(np.prod(ratios) ** 0.5)
        assert row["median"] == pytest.approx(np.median(values[row["spec"]]))
    assert ov["winners"] == {"tiny_ward": "ward", "tiny_lambert": done["reports"][1]["winner"]}
    assert (tmp_path / "both" / "tiny_ward" / "index.html").is_file()
    assert 'href="tiny_lambert/index.html"' in (tmp_path / "both" / "index.html").read_text()


def test_rank_and_headline_numbers():
    records = [{"spec": s, "status": "ok", "losses": {"ngan": v}, "rmse": [v]}
               for s, v in (("a", 4.0), ("b", 1.0), ("c", 2.0))]
    records.append({"spec": "d", "status": "error"})
    r = ranked(records, "ngan")
    assert [x["spec"] for x in r] == ["b", "c", "a"]
    assert [x["ratio_to_best"] for x in r] == [1.0, 2.0, 4.0]
    assert [x["delta_to_best"] for x in r] == [0.0, 1.0, 3.0]
    assert headline("m", r, "ngan error") == ("b reproduces m best: its ngan error is 1, 2.00× "
                                              "lower than the runner-up c (2) and 4.00× lower "
                                              "than a.")


def test_default_models_are_registered_and_distinct():
    from brdfkit.models.registry import make_model

    assert len(set(DEFAULT_MODELS)) == len(DEFAULT_MODELS)
    for spec in DEFAULT_MODELS:
        make_model(spec)


def test_bad_input_is_one_line(tmp_path, capsys):
    assert main(["compare", str(tmp_path / "missing.csv"), "--out", str(tmp_path)]) == 2
    assert capsys.readouterr().err.strip() == (f"brdfkit: error: {tmp_path / 'missing.csv'}: "
                                               "no such table file")
    assert main(["compare", "--models", "nosuchmodel", "--out", str(tmp_path)]) == 2
    assert "nosuchmodel" in capsys.readouterr().err


def test_an_unknown_ranking_statistic_fails_before_any_work(tmp_path, table_path):
    with pytest.raises(BRDFKitError, match="unknown ranking statistic 'median'; known: "
                                           "heldout, loss, aic, bic") as e:
        run_compare([table_path], tmp_path / "r", ["lambert"], rank="median", progress=False)
    assert "\n" not in str(e.value) and not (tmp_path / "r").exists()


PUBLISHED = Path(__file__).resolve().parents[3] / "shared" / "data" / "published-fits"


@pytest.mark.skipif(not PUBLISHED.is_dir(), reason="shared published fits are absent")
def test_published_fits_beside_ours(tmp_path, make_table, monkeypatch):
    from brdfkit.fitting.cache import FitCache, table_hash
    from brdfkit.fitting.published import read_fits
    from brdfkit.fitting.score import score
    from brdfkit.measured import read_table

    monkeypatch.setenv("BRDFKIT_PUBLISHED_FITS", str(PUBLISHED))
    path = make_table(tmp_path / "alum-bronze.csv")  # a MERL material's name
    done = run_compare([path], tmp_path / "r", ["ward"], progress=False, figures=False)
    published = {p["file"]: p for p in done["reports"][0]["published"]}
    assert "ngan_ward.fit" in published
    theirs = read_fits(PUBLISHED / "ngan_ward.fit")["alum-bronze"]
    assert published["ngan_ward.fit"]["losses"] == score(theirs, read_table(path))["losses"]
    assert published["ngan_ward.fit"]["brdfkit_spec"] == "ward"
    fitted = FitCache(tmp_path / "r" / "fits", table_hash(path)).load("ward", "ngan", 0)
    ours = score(fitted.model, read_table(path))["losses"]  # the same samples as theirs
    assert published["ngan_ward.fit"]["brdfkit_losses"] == ours
    assert ours != done["reports"][0]["fits"]["ngan"]["ward"]["losses"]  # the fit's 80 %
    assert "ngan_ward.fit" in (tmp_path / "r" / "index.html").read_text()


@pytest.mark.heavy  # 30 s warm, a minute cold: CI time; pytest -m heavy runs it
def test_workers_make_the_same_reports(tmp_path, table_path, make_table):
    """compare --workers 2 (fits, checks and each table's report with its figures made on
    two processes) writes the reports and figures that one process writes."""
    second = make_table(tmp_path / "tiny_lambert.csv", "lambert", {"albedo": "0.5,0.4,0.3"})
    one = run_compare([table_path, second], tmp_path / "one", SPECS, progress=False)
    two = run_compare([table_path, second], tmp_path / "two", SPECS, progress=False,
                      workers=2)
    for a, b in zip(one["reports"], two["reports"], strict=True):
        assert a["table"] == b["table"] and a["figures"] == b["figures"] and a["figures"]
        for spec in SPECS:
            fa, fb = a["fits"]["ngan"][spec], b["fits"]["ngan"][spec]
            assert fa["loss_value"] == fb["loss_value"]
            assert fa["fit"]["parameters"] == fb["fit"]["parameters"]
        for name in b["figures"].values():
            assert (tmp_path / "two" / b["table"] / name).is_file()
    assert two["overview"]["summary"] == one["overview"]["summary"]
