"""FitResult: JSON round trip, report, evaluation as a SOURCE; `brdfkit fit`; bad input."""

import json
import math

import numpy as np
import pytest
from fit_tables import BLINN_PHONG, noisy_table

from brdfkit.cli import main
from brdfkit.errors import BRDFKitError
from brdfkit.fitting import FitResult, fit
from brdfkit.measured import MeasuredBRDF, write_table
from brdfkit.models import make_model
from brdfkit.sources import load_source
from brdfkit.spectral.bands import Bands


def test_json_round_trip(result, tmp_path):
    path = result.save(tmp_path / "fit.json")
    back = FitResult.load(path)
    assert back.model_spec == "blinn-phong"
    assert back.params.to_dict() == result.params.to_dict()
    for key in ("loss", "loss_value", "losses", "rmse", "nfev", "success", "warnings",
                "settings", "trace"):
        assert getattr(back, key) == getattr(result, key), key
    wi, wo = np.array([[0.3, 0.0, math.sqrt(0.91)]]), np.array([[-0.3, 0.1, math.sqrt(0.9)]])
    np.testing.assert_array_equal(back.eval(wi, wo), result.eval(wi, wo))
    # the fitted model itself, rebuilt by hand from the printed values
    manual = make_model("blinn-phong", {k: result.params[k] for k in ("kd", "ks", "n")})
    np.testing.assert_allclose(back.eval(wi, wo), manual.eval(wi, wo), rtol=1e-15)
    assert back.pdf(wi, wo).shape == (1,)


def test_result_reports_every_loss_and_uncertainties(result):
    assert set(result.losses) == {"ngan", "low-e1", "low-e2", "bieron", "bieron-l2", "l2",
                                  "relative", "log"}
    assert result.losses["relative"] == result.loss_value
    assert sorted(result.settings["linear"]) == ["kd", "ks"]  # found numerically, solved exactly
    assert result.params.parameter("n").stderr > 0
    text = result.fit_report()
    for part in ("[[Fit Statistics]]", "[[Variables]]", "n:", "+/-", "(linear, solved exactly)"):
        assert part in text
    stages = {t["stage"] for t in result.trace}
    assert any(s.startswith("global crs2") for s in stages)
    for stage in stages:  # the trace records each stage's improvements
        losses = [t["loss"] for t in result.trace if t["stage"] == stage]
        assert all(b < a for a, b in zip(losses, losses[1:], strict=False))


def test_bound_warning():
    # a table of a pure lobe: the diffuse albedo ends at its lower bound 0
    t = noisy_table(make_model("blinn-phong", {**BLINN_PHONG, "kd": 0.0}), n=150, seed=1, noise=0.0)
    r = fit(make_model("blinn-phong"), t, loss="l2", seed=0, global_evals=60)
    assert any(w.startswith("kd[0] is at its lower bound (0)") for w in r.warnings)


def test_fit_cli_and_fit_as_source(table, tmp_path, capsys):
    csv_path = tmp_path / "t.csv"
    write_table(table, csv_path)
    out = tmp_path / "fit.json"
    assert main(["fit", str(csv_path), "--model", "blinn-phong", "--loss", "relative",
                 "--seed", "2", "--out", str(out), "--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["brdfkit"] == "fit" and printed["model"] == "blinn-phong"
    n = printed["parameters"]["n"]["value"]
    assert n == pytest.approx(40.0, rel=0.02)
    # the fit JSON as a SOURCE: the Blinn-Phong formula with the fitted values
    assert main(["eval", str(out), "--wi", "0,0", "--wo", "0,0", "--json"]) == 0
    values = json.loads(capsys.readouterr().out)["values"][0]
    kd = np.array(printed["parameters"]["kd"]["value"])
    ks = np.array(printed["parameters"]["ks"]["value"])
    giesen = (n + 2) * (n + 4) / (8 * math.pi * (2 ** (-n / 2) + n))
    np.testing.assert_allclose(values, kd / math.pi + ks * giesen, rtol=1e-9)
    assert isinstance(load_source(str(out)), FitResult)
    assert main(["fit", str(csv_path), "--model", "lambert", "--seed", "1"]) == 0
    assert "[[Variables]]" in capsys.readouterr().out


def test_cli_errors(table, tmp_path, capsys):
    csv_path = tmp_path / "t.csv"
    write_table(table, csv_path)
    assert main(["fit", str(csv_path), "--model", "lambert+"]) == 2
    assert "cannot parse model spec 'lambert+'" in capsys.readouterr().err
    assert main(["fit", str(csv_path), "--model", "lambert", "--optimizer", "crs2"]) == 2
    assert "--optimizer takes GLOBAL+LOCAL" in capsys.readouterr().err
    assert main(["fit", str(csv_path), "--model", "lambert", "--optimizer", "x+bobyqa"]) == 2
    assert "unknown global optimizer 'x'" in capsys.readouterr().err
    bad = tmp_path / "bad.json"
    bad.write_text('{"hello": 1}')
    assert main(["eval", str(bad), "--wi", "0,0", "--wo", "0,0"]) == 2
    assert "not a brdfkit fit result" in capsys.readouterr().err


def test_bad_tables_and_bounds():
    empty = MeasuredBRDF.from_samples(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)),
                                      Bands.rgb())
    with pytest.raises(BRDFKitError, match="the table is empty"):
        fit(make_model("lambert"), empty)
    t = noisy_table(make_model("lambert"), n=20, seed=0)
    values = t.values.copy()
    values[:, 1] = np.nan
    nan_band = MeasuredBRDF.from_samples(t.wi, t.wo, values, Bands.rgb())
    with pytest.raises(BRDFKitError, match="band G of the table has no finite value"):
        fit(make_model("lambert"), nan_band)
    model = make_model("blinn-phong")
    model.params.parameter("n").bounds = (100.0, 200.0)
    with pytest.raises(BRDFKitError, match="parameter n: start 50 is outside its fit bounds "
                                           r"\[100, 200\]"):
        fit(model, t)
    with pytest.raises(BRDFKitError, match="no table samples left"):
        fit(make_model("lambert"), t, cutoff_deg=0.5)
    with pytest.raises(BRDFKitError, match="unknown local optimizer"):
        fit(make_model("lambert"), t, local_optimizer="newton")


def test_per_channel_and_lbfgs():
    t = noisy_table(make_model("ward", {"rd": "0.1,0.2,0.3", "rs": 0.1, "alpha_x": 0.2,
                                        "alpha_y": 0.2}), n=150, seed=4, noise=0.0)
    results = fit(make_model("ward"), t, loss="l2", spectral="per-channel",
                  local_optimizer="lbfgs", global_optimizer="direct-l", global_evals=100)
    assert [r.settings["band"] for r in results] == ["R", "G", "B"]
    for c, r in enumerate(results):
        assert r.params["rd"].numbers()[c] == pytest.approx(0.1 * (c + 1), rel=1e-3)
        assert r.params["alpha_x"] == pytest.approx(0.2, rel=1e-3)
