"""Honest verdicts and rankings: a table made from lambert+ggx with 1 % Gaussian noise (its
standard errors in the table) is reproduced within the noise; a pure retro-reflection lobe
is reproduced by no model, and the report names no winner; every fit's AIC and BIC differ
by k(2 − ln n); the overview's geometric-mean ranking matches numbers worked out by hand;
the ranking statistic changes the order where it should (more parameters win the fitted
loss, not BIC)."""

import json
import math
from html import unescape

import numpy as np
import pytest

from brdfkit.fitting.result import FitResult
from brdfkit.geometry.vectors import spherical_to_cartesian
from brdfkit.measured import MeasuredBRDF, read_table, write_table
from brdfkit.models.registry import make_model
from brdfkit.reports import run_compare
from brdfkit.reports.compare import ranked
from brdfkit.reports.overview import overview
from brdfkit.reports.verdicts import fit_verdict
from brdfkit.spectral.bands import Bands

NOISE = 0.01
LAMBERT_GGX = {"lambert.albedo": "0.5,0.3,0.2", "ggx.alpha_u": 0.3, "ggx.alpha_v": 0.3,
               "ggx.fresnel": "schlick", "ggx.f0": 0.04, "ggx.ks": 1.0}
"""Schlick's Fresnel: the form brdfkit fits a ggx lobe's Fresnel in (F0 per band)."""
RETRO_WIDTH = np.radians(12.0)


def write_samples(path, theta_i_deg, values_of, d_theta=8.0, d_phi=20.0, noise=None, seed=0):
    """A CSV table at θi = ``theta_i_deg`` (φi = 0) and a θo × φo grid (steps ``d_theta``,
    ``d_phi`` degrees, θo < 80°) of ``values_of(wi, wo)`` (n, 3), solid-angle weights; with
    ``noise``, Gaussian noise of that fraction of each value, its standard errors written in
    the metadata ``stderr`` (one [R, G, B] per row)."""
    ti, to, po = np.meshgrid(np.radians(theta_i_deg), np.radians(np.arange(d_theta / 2, 80,
                                                                           d_theta)),
                             np.radians(np.arange(0, 360, d_phi)), indexing="ij")
    wi = spherical_to_cartesian(ti.ravel(), np.zeros(ti.size))
    wo = spherical_to_cartesian(to.ravel(), po.ravel())
    values = values_of(wi, wo)
    metadata = {}
    if noise:
        sigma = noise * values
        values = values + sigma * np.random.default_rng(seed).standard_normal(values.shape)
        metadata["stderr"] = sigma.tolist()
    weights = np.sin(to.ravel()) * np.radians(d_theta) * np.radians(d_phi)
    write_table(MeasuredBRDF.from_samples(wi, wo, values, Bands.rgb(), weights=weights,
                                          metadata=metadata), path)
    return path


def retro_lobe(wi, wo):
    """A pure retro-reflection lobe: a Gaussian of width 12° in the angle between wi and wo."""
    angle = np.arccos(np.clip(np.sum(wi * wo, axis=-1), -1.0, 1.0))
    return 3.0 * np.exp(-0.5 * (angle / RETRO_WIDTH) ** 2)[:, None] * np.array([0.9, 0.8, 0.7])


def independent_stats(record, path):
    """(reduced χ², relative RMSE) of a report's fit over all of the table's samples, from its
    fitted parameters and the table alone (no brdfkit.fitting statistics)."""
    table = read_table(path)
    wi, wo, r, w = table.to_samples()
    f = FitResult.from_dict(record["fit"]).eval(wi, wo, "rgb")
    w = w / w.sum()
    relative = float(np.mean(np.sqrt(w @ (f - r) ** 2) / np.sqrt(w @ r ** 2)))
    sigma = table.metadata.get("stderr")
    chi2 = (None if sigma is None else
            float(np.sum(((f - r) / np.asarray(sigma)) ** 2) / (r.size - record["stats"]["k"])))
    return chi2, relative


@pytest.fixture(scope="module")
def noisy(tmp_path_factory):
    out = tmp_path_factory.mktemp("noisy")
    path = write_samples(out / "noisy_lambert_ggx.csv", [10.0, 35.0, 60.0],
                         lambda wi, wo: make_model("lambert+ggx", LAMBERT_GGX).eval(wi, wo, "rgb"),
                         noise=NOISE, seed=1)
    done = run_compare([path], out / "r", ["lambert+ggx"], progress=False, figures=False)
    return path, done["reports"][0], out / "r"


@pytest.fixture(scope="module")
def retro(tmp_path_factory):
    out = tmp_path_factory.mktemp("retro")
    path = write_samples(out / "retro.csv", [30.0, 55.0], retro_lobe, d_theta=6.0, d_phi=15.0)
    done = run_compare([path], out / "r", ["lambert", "ward", "lambert+ggx"], progress=False,
                       figures=False)
    return path, done["reports"][0], out / "r"


@pytest.mark.slow
def test_the_generating_model_is_within_the_noise(noisy):
    path, report, out = noisy
    rec = report["fits"]["ngan"]["lambert+ggx"]
    stats = rec["stats"]
    # 1 % Gaussian noise and its true σ: Σ((f − r)/σ)² / (N − k) is χ²(N − k)/(N − k) for the
    # generating parameters, 1 ± √(2 / N) (N = 1620 residuals: ± 0.035)
    assert 0.85 < stats["chi2_reduced"] <= 2.0
    assert stats["relative_rmse"] == pytest.approx(NOISE, rel=0.3)  # the noise, relative
    chi2, relative = independent_stats(rec, path)
    assert 0.85 < chi2 <= 2.0 and relative == pytest.approx(NOISE, rel=0.3)
    assert report["verdict"] == "within-noise"
    assert f"reduced χ² {stats['chi2_reduced']:.3g} ≤ 2" in report["verdict_reason"]
    assert report["winner"] == report["best"] == "lambert+ggx"
    assert report["headline"].startswith("lambert+ggx reproduces noisy_lambert_ggx best")
    assert "within the measurement noise" in report["headline"]
    first = (out / "index.html").read_text(encoding="utf-8").split("<body>\n", 1)[1]
    assert unescape(first).startswith('<p class="verdict within-noise"><b>Verdict: the best fit '
                                      'is within the measurement noise.</b>')


@pytest.mark.slow
def test_a_retro_reflection_lobe_is_fitted_by_no_model(retro):
    path, report, out = retro
    assert report["verdict"] == "no-model-fits"
    assert report["winner"] is None  # no winner named as if it fitted
    best = report["best"]
    stats = report["fits"]["ngan"][best]["stats"]
    for spec, rec in report["fits"]["ngan"].items():
        # every model's lobes sit at the normal or the mirror direction, none at wo = wi
        assert rec["stats"]["relative_rmse"] > 0.5, spec
        assert independent_stats(rec, path)[1] > 0.5, spec
    assert stats["chi2_reduced"] is None  # the table carries no standard errors
    rel = f"{stats['relative_rmse']:.2g}"
    assert report["verdict_reason"] == (f"Even the best fit, {best}, misses the table: "
                                        f"relative RMSE {rel} > 0.5.")
    assert report["headline"] == (f"No model reproduces retro: the closest by held-out ngan "
                                  f"error, {best}, still misses it by a relative RMSE of {rel}.")
    page = unescape((out / "index.html").read_text(encoding="utf-8"))
    assert page.split("<body>\n", 1)[1].startswith(
        '<p class="verdict no-model-fits"><b>Verdict: no model reproduces the table.</b>')
    assert "reproduces retro best" not in page and '<tr class="win">' not in page


@pytest.mark.slow
def test_aic_and_bic_differ_by_the_parameter_penalty(noisy, retro):
    for _, report, _ in (noisy, retro):
        for spec, rec in report["fits"]["ngan"].items():
            s = rec["stats"]
            assert 0 < s["n"] <= rec["fit"]["table"]["samples"] and s["k"] >= 1, spec
            assert s["aic"] - s["bic"] == pytest.approx(s["k"] * (2 - math.log(s["n"])),
                                                        rel=1e-9, abs=1e-9), spec


def test_verdict_limits():
    def stats(rel, chi2=None):
        return {"relative_rmse": rel, "chi2_reduced": chi2}

    assert fit_verdict("m", stats(0.01, 2.0))["verdict"] == "within-noise"
    assert fit_verdict("m", stats(0.9, 1.5))["verdict"] == "within-noise"  # noise explains it
    assert fit_verdict("m", stats(0.2, 2.01))["verdict"] == "fits"
    assert fit_verdict("m", stats(0.5))["verdict"] == "fits"
    assert fit_verdict("m", stats(0.2, 100.0))["verdict"] == "fits"
    assert fit_verdict("m", stats(0.51))["verdict"] == "no-model-fits"
    v = fit_verdict("m", stats(0.2, 150.0))
    assert v == {"verdict": "no-model-fits",
                 "verdict_reason": "Even the best fit, m, misses the table: reduced χ² 150 > 100 "
                                   "(residuals about 12 times the table's standard errors, at a "
                                   "relative RMSE of 0.2)."}
    assert fit_verdict(None, {})["verdict"] == "no-model-fits"
    assert "cannot be told" in fit_verdict("m", stats(0.1))["verdict_reason"]


def _report(table, errors, rank="heldout"):
    """A minimal compare report of ``table`` whose fits have these held-out errors."""
    records = [{"spec": s, "status": "ok", "family": "empirical", "losses": {"ngan": 2 * v},
                "rmse": [v], "stats": {"heldout": v, "aic": 0.0, "bic": 0.0}}
               for s, v in errors.items()]
    best = min(errors, key=errors.get)
    return {"table": table, "primary_loss": "ngan", "rank": rank, "verdict": "fits",
            "best": best, "winner": best, "fits": {"ngan": {r["spec"]: r for r in records}},
            "rankings": {"ngan": {m: ranked(records, m) for m in ("ngan", "heldout")}}}


def test_overview_ranks_by_the_geometric_mean_of_ratios_to_the_best():
    reports = [_report("a", {"m1": 1.0, "m2": 2.0, "m3": 4.0}),
               _report("b", {"m1": 30.0, "m2": 10.0, "m3": 20.0}),
               _report("c", {"m1": 100.0, "m2": 300.0, "m3": 100.0})]
    ov = overview(reports)
    # ratios to the best per material: m1 1, 3, 1; m2 2, 1, 3; m3 4, 2, 1
    # geometric means: m1 3^(1/3) = 1.442, m2 6^(1/3) = 1.817, m3 8^(1/3) = 2
    # (the median raw error would rank m2 (10) before m3 (20) before m1 (30))
    assert [s["spec"] for s in ov["summary"]] == ["m1", "m2", "m3"]
    by = {s["spec"]: s for s in ov["summary"]}
    assert by["m1"]["geomean_ratio"] == pytest.approx(1.44225, rel=1e-5)
    assert by["m2"]["geomean_ratio"] == pytest.approx(1.81712, rel=1e-5)
    assert by["m3"]["geomean_ratio"] == pytest.approx(2.0)
    assert [by[s]["worst_ratio"] for s in ("m1", "m2", "m3")] == [3.0, 3.0, 4.0]
    assert [by[s]["median"] for s in ("m1", "m2", "m3")] == [30.0, 10.0, 20.0]
    assert ov["ratios"]["m2"] == {"a": 2.0, "b": 1.0, "c": 3.0}
    assert ov["metric"] == "held-out ngan"
    assert ov["headline"] == ("Across 3 materials, m1 comes closest to the best model of each: "
                              "its held-out ngan error is 1.44× the best one's (geometric mean "
                              "over the materials; mean rank 1.7), against 1.82× for the next, "
                              "m2.")
    # ranked by the fitted loss (2× the held-out error here) the ratios are the same
    ov = overview([_report(r["table"], {s: v["stats"]["heldout"]
                                        for s, v in r["fits"]["ngan"].items()}, rank="loss")
                   for r in reports])
    assert ov["metric"] == "ngan" and [s["spec"] for s in ov["summary"]] == ["m1", "m2", "m3"]


def test_the_ranking_statistic_orders_the_records():
    stats = {"a": (1.0, 5.0, 10.0, 30.0), "b": (2.0, 3.0, 5.0, 40.0), "c": (3.0, 4.0, 20.0, 20.0)}
    records = [{"spec": s, "status": "ok", "losses": {"ngan": v[0]}, "rmse": [v[0]],
                "stats": {"heldout": v[1], "aic": v[2], "bic": v[3]}} for s, v in stats.items()]
    order = {m: [r["spec"] for r in ranked(records, m)] for m in ("ngan", "heldout", "aic", "bic")}
    assert order == {"ngan": ["a", "b", "c"], "heldout": ["b", "c", "a"],
                     "aic": ["b", "a", "c"], "bic": ["c", "a", "b"]}
    assert [r["ratio_to_best"] for r in ranked(records, "aic")] == [None, None, None]
    assert [r["delta_to_best"] for r in ranked(records, "bic")] == [0.0, 10.0, 20.0]


@pytest.mark.slow
def test_more_parameters_win_the_loss_not_bic(tmp_path):
    # a Lambertian table with 1 % noise: ward (k = 7: rd, rs per band, one roughness) holds
    # lambert (k = 3) at rs = 0 and fits some of the noise, so its fitted loss is lower; BIC's
    # penalty for the 4 more parameters, 4 ln n ≈ 22 (n = 230 fitted samples), outweighs what
    # fitting noise gains (−2 ln L drops by about 1 per parameter)
    path = write_samples(tmp_path / "noisy_lambert.csv", [0.0, 30.0, 55.0],
                         lambda wi, wo: make_model("lambert", {"albedo": "0.5,0.4,0.3"})
                         .eval(wi, wo, "rgb"), d_theta=10.0, d_phi=30.0, noise=NOISE, seed=2)
    orders, fits = {}, {}
    for rank in ("loss", "bic", "heldout", "aic"):
        report = run_compare([path], tmp_path / "r", ["lambert", "ward"], rank=rank,
                             progress=False, figures=False)["reports"][0]
        orders[rank] = [r["spec"] for r in report["ranking"]]
        fits[rank] = {s: r["loss_value"] for s, r in report["fits"]["ngan"].items()}
        assert report["rank"] == rank and report["headline"].startswith(
            f"{report['winner']} reproduces noisy_lambert best: its {report['rank_label']} is")
        saved = json.loads((tmp_path / "r" / "report.json").read_text())
        assert saved["rank_reason"] == report["rank_reason"]
        assert report["rank_reason"] in unescape((tmp_path / "r" / "index.html").read_text())
    assert all(f == fits["loss"] for f in fits.values())  # the same fits (cached), reordered
    assert orders["loss"] == ["ward", "lambert"]
    assert orders["bic"] == ["lambert", "ward"]
