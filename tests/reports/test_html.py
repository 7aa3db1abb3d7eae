"""The report pages come from the package's jinja2 templates, with autoescaping: whatever a
report holds (a table named like markup, an error message) is text on the page."""

import copy
import json
from html import unescape

import jinja2
import pytest

from brdfkit.reports import run_compare
from brdfkit.reports.compare import times
from brdfkit.reports.html import environment, num, overview_page, table_page, verdict

NASTY = "<script>alert('x')</script> & \"q\""


@pytest.fixture(scope="module")
def reports(tmp_path_factory, table_path, make_table):
    out = tmp_path_factory.mktemp("html")
    second = make_table(out / "tiny_lambert.csv", "lambert", {"albedo": "0.5,0.4,0.3"})
    done = run_compare([table_path, second], out / "r", ["lambert", "ward"], progress=False,
                       figures=False)
    report = json.loads((out / "r" / "tiny_ward" / "report.json").read_text())
    return report, json.loads((out / "r" / "overview.json").read_text()), done


def test_templates_are_package_data_and_escape():
    env = environment()
    assert isinstance(env.loader, jinja2.PackageLoader)
    assert {"base.html.j2", "table.html.j2", "overview.html.j2"} <= set(env.list_templates())
    for name in ("table.html.j2", "overview.html.j2", "macros.html.j2"):
        assert env.get_template(name).environment.autoescape(name) is True


def test_the_written_page_is_the_template_rendering(reports, tmp_path):
    report, _, done = reports
    written = (done["index"].parent / "tiny_ward" / "index.html").read_text(encoding="utf-8")
    assert written == table_page(report, {})
    assert written.startswith("<!DOCTYPE html>\n") and written.rstrip().endswith("</html>")


def test_report_text_is_escaped(reports):
    report, ov, _ = reports
    report = copy.deepcopy(report)
    report["table"] = NASTY
    report["headline"] = NASTY
    report["verdict_reason"] = NASTY
    report["failed"] = [{"spec": "phong", "loss": report["primary_loss"], "status": "error",
                         "error": NASTY}]
    page = table_page(report, {"ranking": "a\"b.png"})
    assert "<script>" not in page
    assert f"<h1>Which BRDF model reproduces <em>{NASTY}</em>?</h1>" in unescape(page)
    assert f'<p class="headline fits">{NASTY}</p>' in unescape(page)
    assert f"</b>\n{NASTY}</p>" in unescape(page)
    assert f"failed: {NASTY}" in unescape(page)
    assert 'src="a&#34;b.png"' in page
    ov = copy.deepcopy(ov)
    ov["headline"] = NASTY
    links = {m: f"{m}/<index>.html" for m in ov["materials"]}
    page = overview_page(ov, {}, links)
    assert "<script>" not in page and "&lt;index&gt;.html" in page
    assert f'<p class="headline">{NASTY}</p>' in unescape(page)


def test_the_first_line_is_the_verdict_then_the_headline_and_the_ranking_reason(reports):
    report, _, _ = reports
    page = unescape(table_page(report, {}))
    body = page.split("<body>\n", 1)[1]
    assert body.startswith(f'<p class="verdict fits"><b>Verdict: a model fits, not shown to be '
                           f'within the noise.</b>\n{report["verdict_reason"]}</p>\n<h1>')
    assert body.index(report["headline"]) < body.index(report["rank_reason"])
    assert '<h2>Ranking</h2>\n<p class="note">By held-out ngan error: ' in body
    assert '<tr class="win">' in body  # a winner: the table is Ward's own


def test_no_model_fits_names_no_winner(reports):
    report, ov, _ = reports
    report = copy.deepcopy(report)
    report.update(verdict="no-model-fits", winner=None, verdict_reason="misses.")
    page = unescape(table_page(report, {}))
    assert page.split("<body>\n", 1)[1].startswith(
        '<p class="verdict no-model-fits"><b>Verdict: no model reproduces the table.</b>')
    assert '<p class="why">Closest: lowest held-out ngan error of' in page
    assert '<tr class="win">' not in page
    ov = copy.deepcopy(ov)
    ov["winners"]["tiny_ward"], ov["verdicts"]["tiny_ward"] = None, "no-model-fits"
    page = unescape(overview_page(ov, {}, {m: f"{m}/index.html" for m in ov["materials"]}))
    assert ('<a href="tiny_ward/index.html">tiny_ward</a>:\n<span class="bad">no model fits'
            f'</span> (closest: {ov["best"]["tiny_ward"]})') in page


def test_overview_table_has_every_model_and_material(reports):
    _, ov, _ = reports
    page = overview_page(ov, {"overview": "overview.png"}, {m: f"{m}/index.html"
                                                             for m in ov["materials"]})
    assert page.count("<tr") == 1 + len(ov["summary"])
    for m in ov["materials"]:
        assert page.count(f'<a href="{m}/index.html">{m}</a>') == 2  # header and winners
    assert '<img src="overview.png"' in page
    assert "Ranked by the geometric mean over the\nmaterials of each model's error divided by "\
           "the best model's error on that material" in page
    for s in ov["summary"]:
        assert f"<td>{times(s['geomean_ratio'])}</td><td>{times(s['worst_ratio'])}</td>" in page


def test_numbers_and_verdicts_as_text():
    assert num(None) == "—" and num(float("nan")) == "nan" and num(0.000123456) == "0.000123"
    assert verdict(None) is None and verdict({"summary": "x"}) is None
    v = verdict({"property": "albedo", "verdict": "fails", "passed": False, "claimed": True,
                 "contradicts_claim": True, "summary": "s",
                 "worst": {"value": 1.23456, "wi": [30.0, 0.0]}})
    assert v == {"text": "albedo > 1 at the fitted parameters (max 1.23 at θi 30°)",
                 "cls": "bad", "title": "s"}
