"""Binned goniometer tables are scored as they were measured: a model is averaged over
each outgoing bin in projected solid angle (FitData.evaluate), so a lobe narrower than a
bin cannot win by matching the tables' values at the bin centres; standard errors and
sub-bin nodes stay aligned with their rows."""

import math
from pathlib import Path

import numpy as np
import pytest

from brdfkit.errors import BRDFKitError
from brdfkit.fitting import fit
from brdfkit.fitting.data import FitData
from brdfkit.fitting.score import score
from brdfkit.geometry import spherical_to_cartesian
from brdfkit.measured import MeasuredBRDF, read_table
from brdfkit.models import make_model
from brdfkit.spectral.bands import Bands

MEASUREMENTS = Path(__file__).resolve().parents[2] / "measurements"
N_THETA, N_PHI = 9, 24
THETA = np.radians(np.linspace(0.0, 90.0, N_THETA + 1))
PHI = np.radians(np.linspace(0.0, 360.0, N_PHI + 1))
COS_CUT = math.cos(math.radians(80.0))


def binned_table(brdf, incidences_deg, bins=True, q=24):
    """One row per (incidence, bin) of the 8 rings below 80°: wo the bin's centroid in
    sin²θ and the middle of its sector, the value f's average over the bin in projected
    solid angle by a q x q midpoint rule in (θ, φ) with weights sin θ cos θ (not the
    code under test's scheme), weight the bin's solid angle."""
    s = (np.arange(q) + 0.5) / q
    rows = []
    for ti, pi in incidences_deg:
        wi = spherical_to_cartesian(math.radians(ti), math.radians(pi))
        for i in range(N_THETA - 1):
            th = THETA[i] + (THETA[i + 1] - THETA[i]) * s
            centre = math.asin(math.sqrt(0.5 * (math.sin(THETA[i]) ** 2
                                                + math.sin(THETA[i + 1]) ** 2)))
            for j in range(N_PHI):
                t, p = np.meshgrid(th, PHI[j] + (PHI[j + 1] - PHI[j]) * s, indexing="ij")
                w = np.sin(t) * np.cos(t)
                f = brdf.eval(np.broadcast_to(wi, t.shape + (3,)), spherical_to_cartesian(t, p),
                              "rgb")
                rows.append((wi, spherical_to_cartesian(centre, 0.5 * (PHI[j] + PHI[j + 1])),
                             np.einsum("ab,abc->c", w, f) / w.sum(),
                             (math.cos(THETA[i]) - math.cos(THETA[i + 1])) * (PHI[j + 1] - PHI[j])))
    wi, wo, values, weights = (np.array(c) for c in zip(*rows, strict=True))
    return MeasuredBRDF.from_samples(wi, wo, values, Bands.rgb(), weights=weights,
                                     metadata={"bins": {"n_theta": N_THETA, "n_phi": N_PHI}}
                                     if bins else {})


def test_bin_average_is_the_midpoint_rule_in_sin2_theta_and_phi():
    # f = u² (2 + cos 4φ), u = sin²θo: separable, so its average over the 4 x 4 sub-bin
    # midpoints (equal weights) is a product of closed forms. Over [u1, u2] the 4-point
    # midpoint mean of u² is (u1² + u1 u2 + u2²)/3 − h²/12 (h = Δu/4); over a sector the
    # midpoints' mean of cos 4φ is the exact mean (sin 4φ2 − sin 4φ1)/(4Δφ) divided by
    # sinc(g/2), g = 4Δφ/4 the sub-sector's width in 4φ.
    table = binned_table(make_model("lambert"), [(30.0, 0.0)], q=2)
    data = FitData.from_table(table)

    def fn(wi, wo):
        u = 1.0 - wo[..., 2] ** 2
        phi = np.arctan2(wo[..., 1], wo[..., 0])
        return np.repeat((u**2 * (2 + np.cos(4 * phi)))[..., None], 3, axis=-1)

    got = data.evaluate(fn)
    u_edges = np.sin(THETA) ** 2
    want = []
    for i in range(N_THETA - 1):
        u1, u2 = u_edges[i], u_edges[i + 1]
        mean_u2 = (u1 * u1 + u1 * u2 + u2 * u2) / 3 - ((u2 - u1) / 4) ** 2 / 12
        for j in range(N_PHI):
            d = PHI[j + 1] - PHI[j]
            g = d  # 4 Δφ / 4
            mean_cos = (math.sin(4 * PHI[j + 1]) - math.sin(4 * PHI[j])) / (4 * d)
            want.append(mean_u2 * (2 + mean_cos / (math.sin(g / 2) / (g / 2))))
    np.testing.assert_allclose(got, np.repeat(np.array(want)[:, None], 3, axis=1), rtol=1e-12)
    # at the centres the value differs (not what the table measured)
    assert np.abs(fn(data.wi, data.wo) / got - 1).max() > 0.01


def test_tables_without_bins_are_evaluated_at_their_directions():
    table = binned_table(make_model("lambert"), [(30.0, 0.0)], bins=False, q=2)
    data = FitData.from_table(table)
    assert data.nodes is None
    model = make_model("blinn-phong", {"n": 80.0})
    np.testing.assert_array_equal(data.evaluate(lambda wi, wo: model.eval(wi, wo, "rgb")),
                                  model.eval(data.wi, data.wo, "rgb"))


@pytest.fixture(scope="module")
def narrow():
    """A Phong lobe (n = 300: about 3.3° wide, a bin is 10° x 15°) in bins, at incidences
    whose mirror direction falls on a sector edge (φi = 0) or a sector middle (7.5°)."""
    truth = make_model("phong", {"kd": 0.05, "ks": 0.8, "n": 300.0})
    incidences = [(20.0, 0.0), (35.0, 7.5), (50.0, 0.0), (65.0, 7.5)]
    binned = binned_table(truth, incidences)
    centres = MeasuredBRDF.from_samples(binned.wi, binned.wo, binned.values, binned.bands,
                                        weights=binned.weights)  # the same rows, no bins
    return truth, binned, centres


def _fit_lobe(table):
    model = make_model("phong", {"kd": 0.05})
    model.params.parameter("kd").vary = False
    return fit(model, table, loss="l2", seed=0, holdout=0)


def test_a_lobe_right_only_at_the_bin_centres_does_not_win(narrow):
    truth, binned, centres = narrow
    by_bins, by_centres = _fit_lobe(binned), _fit_lobe(centres)
    # scored at the centres, a wide, weak lobe through the bin averages wins over the truth
    assert by_centres.params["n"] < 0.6 * 300
    assert score(by_centres, centres)["losses"]["l2"] < score(truth, centres)["losses"]["l2"]
    # scored as measured, the truth (up to the 4 x 4 rule's error) beats it by far
    binned_loss = {name: score(b, binned)["losses"]["l2"]
                   for name, b in (("truth", truth), ("bins", by_bins), ("centres", by_centres))}
    assert binned_loss["truth"] < binned_loss["centres"] / 100
    assert binned_loss["bins"] < binned_loss["centres"] / 100
    assert by_bins.params["n"] == pytest.approx(300, rel=0.06)
    assert by_bins.params["ks"].numbers()[0] == pytest.approx(0.8, rel=0.06)


def test_stderr_and_nodes_follow_their_rows():
    table = read_table(MEASUREMENTS / "red_plastic.csv")
    stderr = np.array(table.metadata["stderr"])
    keep = (table.wi[:, 2] >= COS_CUT) & (table.wo[:, 2] >= COS_CUT)
    data = FitData.from_table(table)
    np.testing.assert_array_equal(data.sigma, stderr[keep])
    np.testing.assert_array_equal(data.r, table.values[keep])
    # each row's 16 nodes lie in the row's bin (θ ring and φ sector of its centroid)
    assert data.nodes.shape == (data.n, 16, 3)

    def ring_sector(w):
        theta = np.arccos(np.clip(w[..., 2], -1, 1))
        phi = np.mod(np.arctan2(w[..., 1], w[..., 0]), 2 * np.pi)
        return np.floor(theta / (np.pi / 18)), np.floor(phi / (np.pi / 12))

    for a, b in zip(ring_sector(data.nodes), ring_sector(data.wo[:, None]), strict=True):
        np.testing.assert_array_equal(a, np.broadcast_to(b, a.shape))
    sub = data.subsample(100, np.random.default_rng(1))
    rows = {r.tobytes(): i for i, r in enumerate(data.r)}
    pick = [rows[r.tobytes()] for r in sub.r]
    np.testing.assert_array_equal(sub.sigma, data.sigma[pick])
    np.testing.assert_array_equal(sub.nodes, data.nodes[pick])
    one = data.only_band(1)
    assert one.sigma is data.sigma and one.nodes is data.nodes


def test_bad_bins_and_stderr_metadata():
    table = binned_table(make_model("lambert"), [(30.0, 0.0)], q=1)
    bad = MeasuredBRDF.from_samples(table.wi, table.wo, table.values, table.bands,
                                    metadata={"bins": {"n_theta": 9}})
    with pytest.raises(BRDFKitError, match="metadata bins must give the integers n_theta"):
        FitData.from_table(bad)
    short = MeasuredBRDF.from_samples(table.wi, table.wo, table.values, table.bands,
                                      metadata={"stderr": [[0.1, 0.1, 0.1]]})
    with pytest.raises(BRDFKitError, match=r"metadata stderr has shape \(1, 3\)"):
        FitData.from_table(short)
