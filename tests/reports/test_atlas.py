"""brdfkit atlas (issue 19): every section of atlas.json against numbers recomputed here from
the fit store, the class rules on the 100 MERL names, own against published fits where the
answer is known by construction, a SIGKILLed run resumed without refitting, and the page in
headless Chromium.

Four small noisy tables named after MERL materials (so that the class rules and the published
fits apply) × lambert, ward, blinn-phong, with published fits written here: the table of
gold-metallic-paint IS its published Ward fit (no noise), so that fit's loss is 0 and
brdfkit's (another Ward normalization, noisy nothing) cannot be lower; the other published
fits are far off their tables, so brdfkit's fits are better."""

import fcntl
import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from brdfkit.errors import BRDFKitError
from brdfkit.fitting.data import FitData
from brdfkit.fitting.losses import get_loss
from brdfkit.fitting.published import read_fits
from brdfkit.fitting.result import FitResult
from brdfkit.geometry.quadrature import cosine_hemisphere
from brdfkit.measured import MeasuredBRDF, read_table, write_table
from brdfkit.models.registry import make_model
from brdfkit.reports.atlas import atlas_main
from brdfkit.reports.browser import chromium, inspect_page, screenshot
from brdfkit.reports.classes import classify
from brdfkit.spectral.bands import Bands

ROOT = Path(__file__).resolve().parents[2]
STANDIN = ROOT.parent / "shared" / "tools" / "merl_standin.py"
SPECS = ["lambert", "ward", "blinn-phong"]
FAST = {"global_evals": 60, "local_evals": 40}
"""Small optimizer budgets: the tables are small, the test is about the atlas."""
WARD_FITS = """# test fits in the published format [Test Ward 2005]
gold-metallic-paint = Aggregate(Lambertian(albedo = [0.15, 0.1, 0.03]), NganWard(albedo = [0.1, 0.08, 0.05], roughness = 0.15))
pink-felt = Aggregate(Lambertian(albedo = [0.05, 0.05, 0.05]), NganWard(albedo = [0.5, 0.5, 0.5], roughness = 0.05))
"""  # noqa: E501
OTHER_FITS = """# test fits in the published format [Test Others 2012]
red-plastic = Aggregate(Lambertian(albedo = [0.3, 0.3, 0.3]), NganBlinnPhong(albedo = [0.001, 0.001, 0.001], sharpness = 10.0))
chrome = Aggregate(Lambertian(albedo = [0.01, 0.01, 0.01]), NganLafortune(albedo = [0.5, 0.5, 0.5], Cxy = -0.577, Cz = 0.577, sharpness = 100.0))
"""  # noqa: E501
CLASSES = {"gold-metallic-paint": "paints", "pink-felt": "fabrics", "red-plastic": "plastics",
           "chrome": "metals"}


def _pairs(n, seed):
    rng = np.random.default_rng(seed)
    wi, _ = cosine_hemisphere(rng.uniform(size=(n, 2)))
    wo, _ = cosine_hemisphere(rng.uniform(size=(n, 2)))
    return wi, wo


def _write(path, brdf, noise, seed, n=700, scale=1.0):
    wi, wo = _pairs(n, seed)
    f = brdf.eval(wi, wo, "rgb") * scale
    f = f * (1 + noise * np.random.default_rng(seed + 1).standard_normal(f.shape))
    write_table(MeasuredBRDF.from_samples(wi, wo, f, Bands.rgb()), path)


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """The tables, the published fits and the atlas, made once per test session: under
    pytest-xdist the first worker to get here makes them in the workers' common directory
    (a lock file), the others read them."""
    base = tmp_path_factory.getbasetemp()
    root = (base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base) / "atlas-test"
    root.mkdir(exist_ok=True)
    with open(root / "lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not (root / "summary.json").exists():
            _build(root)
    return root


def _build(root):
    published, tables, out = root / "published", root / "tables", root / "atlas"
    published.mkdir()
    (published / "test_ward.fit").write_text(WARD_FITS)
    (published / "test_others.fit").write_text(OTHER_FITS)
    tables.mkdir()
    gold = read_fits(published / "test_ward.fit")["gold-metallic-paint"]
    _write(tables / "gold-metallic-paint.csv", gold, 0.0, 1)
    # a Lambertian of albedo 0.6, 0.3, 0: a fit's blue albedo ends at its lower bound
    _write(tables / "pink-felt.csv", make_model("lambert", {"albedo": 1.0}), 0.02, 2,
           scale=np.array([0.6, 0.3, 0.0]))
    _write(tables / "red-plastic.csv", make_model("blinn-phong", {"kd": "0.9,0.85,0.8",
                                                                  "ks": 0.5, "n": 30.0}), 0.02, 3)
    _write(tables / "chrome.csv", make_model("ward", {"rd": "0.02,0.02,0.02", "rs": 0.5,
                                                      "alpha_x": 0.1, "alpha_y": 0.1}), 0.02, 4)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("BRDFKIT_PUBLISHED_FITS", str(published))
        summary = atlas_main([tables], SPECS, out, workers=2, progress=False,
                             fit_options=FAST, source_description="synthetic test tables")
    (root / "summary.json").write_text(json.dumps(summary))


@pytest.fixture(scope="module")
def published(built):
    return built / "published"


@pytest.fixture(scope="module")
def tables(built):
    return built / "tables"


@pytest.fixture(scope="module")
def atlas(built):
    out = built / "atlas"
    return (out, json.loads((built / "summary.json").read_text()),
            json.loads((out / "atlas.json").read_text()))


def _fits(out):
    """{(material, spec): fit dict} from the store (results.json and fits/)."""
    rows = json.loads((out / "results.json").read_text())
    return {(Path(r["table_path"]).stem, r["model"]):
            json.loads((out / r["fit_file"]).read_text()) for r in rows}


def test_every_pair_fitted_and_the_files_written(atlas):
    out, summary, a = atlas
    assert summary["pairs"] == 12 and summary["fitted"] == 12 and summary["failed"] == 0
    assert set(a["figures"]) == {"ngan", "classes", "published", "selection"}
    assert all((out / f).stat().st_size > 10_000 for f in a["figures"].values())
    assert a["source_description"] == "synthetic test tables"
    assert "synthetic test tables" in (out / "index.html").read_text()


def test_ngan_section_and_ranking_from_the_store(atlas):
    out, _, a = atlas
    fits = _fits(out)
    materials = sorted(CLASSES)
    err = {(m, s): fits[m, s]["stats"]["heldout"] for m in materials for s in SPECS}
    best = {m: min(err[m, s] for s in SPECS) for m in materials}
    assert a["ngan"]["order"] == sorted(materials, key=best.get)
    for (m, s), e in err.items():
        assert a["ngan"]["errors"][s][m] == pytest.approx(e, rel=1e-12)
        assert a["ngan"]["normalized"][s][m] == pytest.approx(e / best[m], rel=1e-12)
    geomean = {s: np.exp(np.mean([np.log(err[m, s] / best[m]) for m in materials]))
               for s in SPECS}
    assert [r["spec"] for r in a["overall"]["summary"]] == sorted(SPECS, key=geomean.get)
    for r in a["overall"]["summary"]:
        assert r["geomean_ratio"] == pytest.approx(geomean[r["spec"]], rel=1e-9)
        assert r["wins"] == sum(err[m, r["spec"]] == best[m] for m in materials)


def test_classes_from_the_names_and_their_winners(atlas):
    out, _, a = atlas
    fits = _fits(out)
    assert {m: v["class"] for m, v in a["classes"]["of"].items()} == CLASSES
    # pink-felt's blue band is 0: its relative RMSE is over red and green, and it has a verdict
    assert all(fits["pink-felt", s]["stats"]["relative_rmse"] > 0 for s in SPECS)
    assert a["verdicts"]["pink-felt"] != "unknown"
    assert a["verdicts"]["chrome"] != "unknown"
    for m, c in CLASSES.items():
        section = a["classes"]["by_class"][c]
        assert section["materials"] == [m]
        ratios = {s: fits[m, s]["stats"]["heldout"] / min(fits[m, t]["stats"]["heldout"]
                                                          for t in SPECS) for s in SPECS}
        for s in SPECS:
            assert section["models"][s]["median_normalized"] == pytest.approx(ratios[s])
        assert section["winner"] == min(ratios, key=ratios.get)


def test_own_against_published_where_the_answer_is_known(atlas, tables, published):
    out, summary, a = atlas
    section = a["own_vs_published"]
    # gold: ward (its table is the published Ward fit); pink-felt: ward; red-plastic:
    # blinn-phong; chrome's Lafortune fit has no fitted model (unpaired)
    assert summary["own_vs_published"] == {"pairs": 3, "not_worse": 2}
    assert section["unpaired"] == 1
    rows = {(r["material"], r["model"]): r for r in section["rows"]}
    assert set(rows) == {("gold-metallic-paint", "ward"), ("pink-felt", "ward"),
                         ("red-plastic", "blinn-phong")}
    # Ward's and Blinn-Phong's own Lambertian stands for the published fit's: the same terms
    assert not any("terms" in r["form_differs"] for r in rows.values())
    assert rows["gold-metallic-paint", "ward"]["published_loss"] < 1e-20
    assert not rows["gold-metallic-paint", "ward"]["not_worse"]
    assert rows["pink-felt", "ward"]["not_worse"] and rows["red-plastic", "blinn-phong"][
        "not_worse"]
    fits = {**read_fits(published / "test_ward.fit"), **read_fits(published / "test_others.fit")}
    store = json.loads((out / "results.json").read_text())
    for (m, spec), row in rows.items():
        fit_file = next(r["fit_file"] for r in store
                        if Path(r["table_path"]).stem == m and r["model"] == spec)
        data = FitData.from_table(read_table(tables / f"{m}.csv"), 80.0)
        loss = get_loss("ngan", data.r, data.w_hat)

        def on_table(brdf, data=data, loss=loss):
            f = brdf.eval(data.wi, data.wo, data.bands)  # scattered: the samples themselves
            return loss.value(f, data.r, data.cos_i, data.cos_o, data.w_hat, data.channels)

        assert row["own_loss"] == pytest.approx(on_table(FitResult.load(out / fit_file).model),
                                                rel=1e-9)
        assert row["published_loss"] == pytest.approx(on_table(fits[m]), rel=1e-9, abs=1e-30)
        assert row["not_worse"] == (row["own_loss"] <= row["published_loss"] * (1 + 1e-6))


def test_a_published_fit_with_other_terms_is_marked_as_another_form():
    """Ngan's Ashikhmin-Shirley is a Lambertian beside the lobe; brdfkit fits the paper's
    model, whose coupled diffuse term takes the Lambertian's place (atlas.counterpart)."""
    from brdfkit.reports.atlas import counterpart
    from brdfkit.reports.atlas_sections import _terms_differ

    own = counterpart("lambert+ashikhmin-shirley", {"ashikhmin-shirley": "ashikhmin-shirley"})
    assert _terms_differ(own, "lambert+ashikhmin-shirley") == {
        "terms": {"own": "ashikhmin-shirley", "published": "lambert+ashikhmin-shirley"}}
    assert _terms_differ("lambert+microfacet", "lambert+microfacet") == {}


def test_selection_validity_and_time_from_the_store(atlas):
    out, _, a = atlas
    fits = _fits(out)
    materials = sorted(CLASSES)
    by = {"heldout": lambda d: d["stats"]["heldout"], "loss": lambda d: d["loss_value"],
          "aic": lambda d: d["stats"]["aic"], "bic": lambda d: d["stats"]["bic"]}
    chosen = {c: {m: min(SPECS, key=lambda s, m=m, f=f: f(fits[m, s])) for m in materials}
              for c, f in by.items()}
    sel = a["selection"]
    for c in by:
        assert sel["counts"][c] == {s: list(chosen[c].values()).count(s)
                                    for s in set(chosen[c].values())}
    assert sel["agreement"]["heldout_vs_loss"] == {
        "agree": sum(chosen["heldout"][m] == chosen["loss"][m] for m in materials),
        "materials": 4, "label": "held-out loss and fitted loss"}
    v = a["validity"]
    assert v["fits"] == 12
    for m in materials:  # a Lambertian fit's albedo is its largest band's albedo parameter
        albedo = fits[m, "lambert"]["parameters"]["albedo"]["value"]
        assert v_of(a, m, "lambert") == pytest.approx(max(albedo), rel=5e-3)
    # red-plastic is a Blinn-Phong of kd 0.9 + ks 0.5: its (unconstrained) fit reflects more
    # than it receives
    assert v_of(a, "red-plastic", "blinn-phong") > 1.1
    above = {(f["material"], f["model"]) for f in v["albedo_above_1"]["fits"]}
    assert ("red-plastic", "blinn-phong") in above
    assert v["albedo_above_1"]["count"] == len(above)
    bound = {k for k, d in fits.items()
             if any(" is at its lower bound " in w or " is at its upper bound " in w
                    for w in d["warnings"])}
    assert ("pink-felt", "lambert") in bound  # its blue albedo is 0
    assert {(f["material"], f["model"]) for f in v["at_bound"]["fits"]} == bound
    assert v["at_bound"]["fraction"] == pytest.approx(len(bound) / 12)
    for s in SPECS:
        assert a["time"]["median_s"][s] == pytest.approx(
            np.median([fits[m, s]["time_s"] for m in materials]))


def v_of(a, material, spec):
    """The largest directional albedo the atlas recorded for one fit."""
    return a["fits"][material][spec]["max_albedo"]["value"]


def test_a_rerun_refits_nothing_and_a_mapping_overrides_the_classes(atlas, tables, published,
                                                                     monkeypatch, tmp_path):
    out, _, _ = atlas
    copy = tmp_path / "atlas"
    shutil.copytree(out, copy)
    fit_times = {p.name: p.stat().st_mtime_ns for p in (copy / "fits").glob("*.json")}
    mapping = tmp_path / "classes.json"
    mapping.write_text(json.dumps({"pink-felt": "felts", "chrome": "felts"}))
    monkeypatch.setenv("BRDFKIT_PUBLISHED_FITS", str(published))
    summary = atlas_main([tables], SPECS, copy, progress=False, fit_options=FAST,
                         classes=mapping)
    assert summary["fitted"] == 0 and summary["skipped"] == 12
    assert {p.name: p.stat().st_mtime_ns for p in (copy / "fits").glob("*.json")} == fit_times
    a = json.loads((copy / "atlas.json").read_text())
    assert list(a["classes"]["by_class"]) == ["paints", "plastics", "felts"]
    assert a["classes"]["by_class"]["felts"]["materials"] == ["chrome", "pink-felt"]
    assert a["classes"]["of"]["chrome"] == {"class": "felts", "why": "user mapping"}
    assert "source_description" in a and a["source_description"] is None
    assert "nothing was said about where they come from" in (copy / "index.html").read_text()


def _done(out):
    try:
        with sqlite3.connect(out / "results.sqlite") as db:
            return {(t, m): (f, k) for t, m, f, k in db.execute(
                "SELECT table_path, model, finished, key FROM fits WHERE status = 'done'")}
    except sqlite3.Error:
        return {}


RUN = """import sys
from brdfkit.reports.atlas import atlas_main
if __name__ == "__main__":
    atlas_main([sys.argv[1]], sys.argv[3].split(","), sys.argv[2], workers=1, progress=False,
               fit_options={"global_evals": 60, "local_evals": 40})
"""


def test_a_killed_run_resumes_without_refitting(atlas, tables, tmp_path, monkeypatch):
    out, _, _ = atlas
    copy = tmp_path / "atlas"
    shutil.copytree(out, copy)  # the first run: 12 pairs done
    script = tmp_path / "run.py"
    script.write_text(RUN)
    specs = [*SPECS, "phong"]
    before = _done(copy)
    env = {**os.environ, "BRDFKIT_PUBLISHED_FITS": str(tmp_path / "none")}
    run = subprocess.Popen([sys.executable, str(script), str(tables), str(copy), ",".join(specs)],
                           env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while run.poll() is None and len(_done(copy)) <= len(before) and time.monotonic() < deadline:
        time.sleep(0.02)
    run.send_signal(signal.SIGKILL)
    run.wait()
    killed = _done(copy)
    assert len(before) < len(killed) < 16, "the second run was not stopped partway"
    files = {p.name: p.stat().st_mtime_ns for p in (copy / "fits").glob("*.json")}
    monkeypatch.setenv("BRDFKIT_PUBLISHED_FITS", str(tmp_path / "none"))
    summary = atlas_main([tables], specs, copy, workers=1, progress=False, fit_options=FAST,
                         figures=False)
    assert summary["skipped"] == len(killed) and summary["fitted"] == 16 - len(killed)
    final = _done(copy)
    assert len(final) == 16 and all(final[k] == v for k, v in killed.items())
    assert all((copy / "fits" / n).stat().st_mtime_ns == t for n, t in files.items()
               if not n.endswith(".atlas.json"))


def test_bad_inputs_are_one_error_before_any_work(tables, tmp_path):
    out = tmp_path / "out"
    empty = tmp_path / "empty"
    empty.mkdir()
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    shutil.copy(tables / "chrome.csv", tmp_path / "a")
    shutil.copy(tables / "chrome.csv", tmp_path / "b")
    bad_json = tmp_path / "classes.json"
    bad_json.write_text("[1, 2]")
    cases = [(([empty], SPECS), {}, "no table files"),
             (([tmp_path / "missing"], SPECS), {}, "no such table file or directory"),
             (([tmp_path / "a", tmp_path / "b"], SPECS), {}, "two tables named chrome"),
             (([tables], ["lambert", "nonsense"]), {}, "unknown model"),
             (([tables], SPECS), {"classes": bad_json}, "must be a JSON object"),
             (([tables], SPECS), {"classes": {"chrome": 3}}, "non-empty string"),
             (([tables], SPECS), {"loss": "nope"}, "nope"),
             (([tables], SPECS), {"fit_options": {"holdout": 0.0}}, "holdout")]
    for args, kwargs, message in cases:
        with pytest.raises(BRDFKitError, match=message):
            atlas_main(*args, out, progress=False, **kwargs)
        assert not out.exists()


@pytest.mark.skipif(not STANDIN.is_file(), reason="../shared (the MERL stand-ins) is absent")
def test_the_class_rules_on_the_100_merl_names():
    names = subprocess.run([sys.executable, str(STANDIN), "--list"], capture_output=True,
                           text=True, check=True).stdout.split()
    assert len(names) == 100
    got = {n: v["class"] for n, v in classify(names).items()}
    count = {c: sum(v == c for v in got.values()) for c in set(got.values())}
    assert count == {"metals": 11, "paints": 25, "plastics": 36, "fabrics": 13, "others": 15}
    # read off the names by hand
    assert all(got[n] == "paints" for n in names if "metallic-paint" in n)
    assert got["two-layer-gold"] == got["pearl-paint"] == got["color-changing-paint2"] == "paints"
    assert all(got[n] == "plastics" for n in names if n.endswith("phenolic"))
    assert {n for n, c in got.items() if c == "metals"} == {
        "alum-bronze", "aluminium", "black-oxidized-steel", "brass", "chrome", "chrome-steel",
        "grease-covered-steel", "nickel", "ss440", "steel", "tungsten-carbide"}
    assert {n for n, c in got.items() if c == "others"} == {
        "alumina-oxide", "aventurnine", "black-obsidian", "cherry-235", "colonial-maple-223",
        "fruitwood-241", "hematite", "ipswich-pine-221", "natural-209", "pickled-oak-260",
        "pink-jasper", "silicon-nitrade", "special-walnut-224", "white-diffuse-bball",
        "white-marble"}
    assert got["pink-felt"] == got["dark-specular-fabric"] == "fabrics"
    assert got["nylon"] == got["green-latex"] == got["polyurethane-foam"] == "plastics"


@pytest.mark.skipif(chromium() is None, reason="chromium is not installed")
def test_the_page_renders_in_chromium(atlas, tmp_path):
    from matplotlib.image import imread

    out, _, a = atlas
    seen = inspect_page(out / "index.html")
    assert seen["images"] == seen["loaded"] == len(a["figures"]) == 4
    assert seen["tables"] >= 6
    assert seen["headline"].startswith("Across 4 materials, ")
    png = screenshot(out / "index.html", tmp_path / "screenshot.png", height=1600)
    image = imread(png)[..., :3]
    assert image.shape[:2] == (1600, 1280)
    ink = np.any(image < 0.9, axis=-1).mean()
    assert 0.05 < ink < 0.95
    assert np.unique(image.reshape(-1, 3), axis=0).shape[0] > 500
