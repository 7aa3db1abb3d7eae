"""Statistics to choose between models (brdfkit.fitting.stats) and the covariance of the
parameters (brdfkit.fitting.uncertainty), against numbers computed here by hand: the
stated Gaussian likelihood, a reduced χ² of known noise, the loss on held-out samples,
the covariance of a linear fit in closed form, and undetermined parameters."""

import math
import re

import numpy as np
import pytest
from fit_tables import BLINN_PHONG, noisy_table

from brdfkit.fitting import FitResult, fit, get_loss
from brdfkit.fitting.data import FitData
from brdfkit.fitting.objective import Objective
from brdfkit.fitting.uncertainty import standard_errors
from brdfkit.measured import MeasuredBRDF
from brdfkit.models import make_model

COS_CUT = math.cos(math.radians(80.0))


def kept(table):
    """How many samples the fit may use: θi, θo <= 80° (by hand)."""
    return int(np.sum((table.wi[:, 2] >= COS_CUT) & (table.wo[:, 2] >= COS_CUT)))


def inside(table):
    """The table cut to θi, θo <= 80°, so its rows are FitData's rows, in order."""
    keep = (table.wi[:, 2] >= COS_CUT) & (table.wo[:, 2] >= COS_CUT)
    meta = {"stderr": np.array(table.metadata["stderr"])[keep].tolist()} \
        if "stderr" in table.metadata else {}
    return MeasuredBRDF.from_samples(table.wi[keep], table.wo[keep], table.values[keep],
                                     table.bands, metadata=meta)


def held_rows(table, seed):
    """Which rows of an ``inside`` table the fit with ``seed`` holds out."""
    data = FitData.from_table(table)
    _, held = data.split(0.2, seed)
    ids = {r.tobytes() for r in held.r}
    return np.array([r.tobytes() in ids for r in data.r])


def _m2lnl(loss_value, n_resid):
    """−2 ln L̂ of N Gaussian weighted residuals of one variance, at its maximum."""
    return n_resid * (math.log(2 * math.pi * loss_value / n_resid) + 1)


def test_aic_and_bic_from_the_likelihood(table, result):
    st = result.stats
    total = kept(table)
    n = total - round(0.2 * total)
    assert (st["n"], st["heldout_n"]) == (n, total - n)
    assert st["k"] == 7  # kd and ks per band, n
    m2 = _m2lnl(result.loss_value, 3 * n)
    assert st["aic"] == pytest.approx(m2 + 2 * 7, rel=1e-12)
    assert st["bic"] == pytest.approx(m2 + 7 * math.log(n), rel=1e-12)
    assert st["aic"] - st["bic"] == pytest.approx(7 * (2 - math.log(n)), rel=1e-9)
    assert st["chi2_reduced"] is None  # the table has no standard errors


def test_k_leaves_out_fixed_and_tied_parameters(table):
    model = make_model("blinn-phong")
    model.params.parameter("n").vary = False
    fixed = fit(model, table, loss="relative", seed=0, global_evals=60)
    assert fixed.stats["k"] == 6
    ward = noisy_table(make_model("ward", {"rd": "0.2,0.3,0.4", "rs": 0.1, "alpha_x": 0.2,
                                           "alpha_y": 0.2}), n=150, seed=2)
    tied = fit(make_model("ward"), ward, loss="relative", seed=0, global_evals=60,
               ties={"alpha_y": "alpha_x"})
    assert tied.stats["k"] == 3 + 3 + 1  # rd, rs per band, alpha_x; alpha_y = alpha_x
    n = tied.stats["n"]
    assert tied.stats["aic"] - tied.stats["bic"] == pytest.approx(7 * (2 - math.log(n)),
                                                                  rel=1e-9)
    # per channel: one entry of each spectral parameter counts
    per = fit(make_model("lambert"), table, loss="l2", spectral="per-channel")
    for r in per:
        assert r.stats["k"] == 1
        m2 = _m2lnl(r.loss_value, r.stats["n"])  # one band: N = n
        assert r.stats["aic"] == pytest.approx(m2 + 2, rel=1e-12)


@pytest.mark.slow
def test_chi2_reduced_of_the_true_model_and_known_noise():
    values = {"albedo": "0.3,0.2,0.1", "alpha_u": 0.2, "alpha_v": 0.2, "f0": "0.6,0.4,0.3",
              "fresnel": "schlick", "ks": 1.0}
    table = noisy_table(make_model("lambert+ggx", values), n=300, noise=0.01, seed=7,
                        stderr=True)
    # the same model, fitted from the truth (the statistic is under test, not the search)
    model = make_model("lambert+ggx", values)
    model.params.parameter(model.canonical_name("ks")).vary = False
    result = fit(model, table, loss="relative", seed=3, global_optimizer=None)
    st = result.stats
    assert 0.7 <= st["chi2_reduced"] <= 1.5
    # by hand, on the samples the fit saw
    fitted, _ = FitData.from_table(table).split(0.2, 3)
    z = (result.eval(fitted.wi, fitted.wo) - fitted.r) / fitted.sigma
    assert st["chi2_reduced"] == pytest.approx(np.sum(z**2) / (z.size - st["k"]), rel=1e-9)
    # a model that misses the lobe: far above 1
    diffuse = fit(make_model("lambert"), table, loss="relative", seed=3)
    assert diffuse.stats["chi2_reduced"] > 10


def test_split_is_seeded_disjoint_and_renormalized():
    table = inside(noisy_table(make_model("lambert"), n=100, seed=3, stderr=True))
    data = FitData.from_table(table)
    fitted, held = data.split(0.2, seed=7)
    rows = {r.tobytes(): i for i, r in enumerate(data.r)}
    fi = np.array([rows[r.tobytes()] for r in fitted.r])
    hi = np.array([rows[r.tobytes()] for r in held.r])
    assert len(hi) == round(0.2 * data.n) and len(fi) == data.n - len(hi)
    assert not set(fi) & set(hi) and set(fi) | set(hi) == set(range(data.n))
    for part, idx in ((fitted, fi), (held, hi)):
        np.testing.assert_array_equal(part.wi, data.wi[idx])
        np.testing.assert_array_equal(part.wo, data.wo[idx])
        np.testing.assert_array_equal(part.sigma, data.sigma[idx])
        np.testing.assert_allclose(part.w_hat, data.w_hat[idx] / data.w_hat[idx].sum())
    again, _ = data.split(0.2, seed=7)
    np.testing.assert_array_equal(again.r, fitted.r)
    other, _ = data.split(0.2, seed=8)
    assert not np.array_equal(other.r, fitted.r)
    assert data.split(0.0, seed=7) == (data, None)


def test_heldout_loss_is_on_samples_the_fit_did_not_see():
    table = inside(noisy_table(make_model("blinn-phong", BLINN_PHONG), n=150, seed=1))
    held = held_rows(table, seed=4)
    values = table.values.copy()
    values[held] *= 3.0  # only the held-out samples change
    spoiled = MeasuredBRDF.from_samples(table.wi, table.wo, values, table.bands)
    a, b = (fit(make_model("blinn-phong"), t, loss="l2", seed=4, global_evals=80)
            for t in (table, spoiled))
    assert a.params.to_dict() == b.params.to_dict()  # the fit never saw them
    assert a.loss_value == b.loss_value
    # l2 on the held-out samples by hand: equal weights, mean over samples and bands
    f = a.eval(table.wi[held], table.wo[held])
    assert a.stats["heldout"] == pytest.approx(np.mean((f - table.values[held]) ** 2),
                                               rel=1e-10)
    assert b.stats["heldout"] > 100 * a.stats["heldout"]
    # relative RMSE on the fitted samples by hand
    fitted = ~held
    f = a.eval(table.wi[fitted], table.wo[fitted])
    r = table.values[fitted]
    want = np.mean(np.sqrt(np.mean((f - r) ** 2, axis=0) / np.mean(r**2, axis=0)))
    assert a.stats["relative_rmse"] == pytest.approx(want, rel=1e-10)


def test_covariance_of_a_linear_fit_in_closed_form():
    # l2 loss, Lambert: e_sc = sqrt(ŵ_s / 3) (a_c / π − r_sc), so JᵀJ = I / (3π²) and
    # cov = s² 3π² I with s² = L / (3n − 3): σ_a = π sqrt(L / (n − 1)), no correlation
    table = noisy_table(make_model("lambert", {"albedo": "0.6,0.4,0.2"}), n=200, seed=0)
    result = fit(make_model("lambert"), table, loss="l2", seed=0)
    n, loss = result.stats["n"], result.loss_value
    sigma = math.pi * math.sqrt(loss / (n - 1))
    np.testing.assert_allclose(result.params.parameter("albedo").stderr, [sigma] * 3,
                               rtol=1e-6)
    cov = np.array(result.covariance["matrix"])
    assert result.covariance["names"] == ["albedo[0]", "albedo[1]", "albedo[2]"]
    np.testing.assert_allclose(cov, np.diag([sigma**2] * 3), rtol=1e-6,
                               atol=1e-9 * sigma**2)
    assert "[[Correlations]]" not in result.fit_report()


def test_correlations_section(result):
    text = result.fit_report()
    head = "[[Correlations]] (unreported correlations are < 0.100)"
    assert head in text
    lines = text.split(head)[1].split("[[")[0].strip("\n").splitlines()
    pattern = re.compile(r"^    C\((\S+), (\S+)\)( *) = ([+-]\d\.\d{4})$")
    printed = {}
    for line in lines:
        m = pattern.match(line)
        assert m, line
        printed[(m[1], m[2])] = float(m[4])
    assert len({line.index("=") for line in lines}) == 1  # aligned, as lmfit aligns them
    magnitudes = [abs(c) for c in printed.values()]
    assert magnitudes == sorted(magnitudes, reverse=True)
    # by hand from the covariance matrix
    names = result.covariance["names"]
    cov = np.array(result.covariance["matrix"])
    corr = cov / np.outer(np.sqrt(np.diag(cov)), np.sqrt(np.diag(cov)))
    want = {(names[i], names[j]): corr[i, j] for i in range(len(names))
            for j in range(i + 1, len(names)) if abs(corr[i, j]) > 0.1}
    assert set(printed) == set(want)
    for pair, c in want.items():
        assert printed[pair] == pytest.approx(c, abs=5e-5)


def test_undetermined_parameters(result):
    # well determined: every error printed, no warning
    assert "undetermined" not in result.fit_report()
    assert result.covariance["undetermined"] == []
    # a lobe fitted to a Lambertian table: its exponent and scale are not fixed by the data
    flat = noisy_table(make_model("lambert", {"albedo": "0.5,0.4,0.3"}), n=200, seed=2)
    result = fit(make_model("blinn-phong"), flat, loss="relative", seed=0)
    text = result.fit_report()
    assert re.search(r"    n: +\S+ \+/- undetermined", text)
    assert "n" in result.covariance["undetermined"]
    assert result.params.parameter("n").stderr is None
    assert any(w.startswith("undetermined: ") for w in result.warnings)
    i = result.covariance["names"].index("n")
    assert all(c is None for c in result.covariance["matrix"][i])


def test_two_diffuse_terms_make_jtj_singular():
    # lambert.albedo / π and blinn-phong's kd / π are the same response: only their sum is
    # determined; the lobe is not affected
    model = make_model("lambert+blinn-phong", {"albedo": 0.2, "kd": 0.1, "ks": 0.3, "n": 40.0})
    table = noisy_table(model, n=150, seed=4)
    data = FitData.from_table(table)
    loss = get_loss("l2")
    objective = Objective(model, model.params, loss, data)
    x = objective.x0
    f = objective.eval(x, data)
    value = loss.value(f, data.r, data.cos_i, data.cos_o, data.w_hat, data.channels)
    params = model.params.copy()
    warnings, covariance = standard_errors(objective, params, x, data, loss, value)
    assert set(covariance["undetermined"]) == {"lambert.albedo", "blinn-phong.kd"}
    assert params.parameter("blinn-phong.n").stderr > 0
    assert params.parameter("lambert.albedo").stderr == [None]
    assert warnings and warnings[0].startswith("undetermined: lambert.albedo, blinn-phong.kd")


def test_json_keeps_covariance_and_stats_and_reads_old_files(result, tmp_path):
    back = FitResult.load(result.save(tmp_path / "fit.json"))
    assert back.covariance == result.covariance and back.stats == result.stats
    assert back.fit_report() == result.fit_report()
    old = result.to_dict()
    del old["covariance"], old["stats"]
    legacy = FitResult.from_dict(old)
    assert legacy.covariance is None and legacy.stats == {}
    text = legacy.fit_report()
    assert "[[Correlations]]" not in text and "Akaike" not in text


def test_relative_rmse_leaves_out_a_band_that_is_zero_everywhere():
    """A table dark in one band (a saturated blue filter, say): the relative RMSE is the mean
    over the other bands, and a table dark in every band has none, and still gets a verdict."""
    from brdfkit.reports.compare import headline
    from brdfkit.reports.verdicts import fit_verdict

    table = inside(noisy_table(make_model("lambert", {"albedo": "0.6,0.4,0.2"}), n=200, seed=0))
    values = table.values.copy()
    values[:, 2] = 0.0
    dark = MeasuredBRDF.from_samples(table.wi, table.wo, values, table.bands)
    result = fit(make_model("lambert"), dark, loss="l2", seed=0)
    rel = result.stats["relative_rmse"]
    fitted = ~held_rows(dark, seed=0)  # the statistics are of the fitted samples
    f, r = result.eval(dark.wi[fitted], dark.wo[fitted]), values[fitted]
    per_band = np.sqrt(np.mean((f - r) ** 2, axis=0)[:2] / np.mean(r[:, :2] ** 2, axis=0))
    assert rel == pytest.approx(np.mean(per_band), rel=1e-6)
    black = MeasuredBRDF.from_samples(table.wi, table.wo, 0.0 * values, table.bands)
    stats = fit(make_model("lambert"), black, loss="l2", seed=0).stats
    assert stats["relative_rmse"] is None
    v = fit_verdict("lambert", stats)
    assert v["verdict"] == "fits" and "0 in every band" in v["verdict_reason"]
    assert fit_verdict("lambert", {"relative_rmse": None, "chi2_reduced": 150.0})["verdict"] \
        == "no-model-fits"
    ranking = [{"spec": "lambert", "value": 1.0, "ratio_to_best": 1.0}]
    text = headline("t", ranking, "loss", "no-model-fits",
                    {"relative_rmse": None, "chi2_reduced": 150.0})
    assert text == ("No model reproduces t within its measurement noise: the closest by loss, "
                    "lambert, still misses it, about 12 times the table's standard errors "
                    "(reduced χ² 150).")
