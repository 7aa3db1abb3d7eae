"""What a fit varies: ties, fixes and bounds (lmfit's semantics), isotropy, one diffuse
term, meaningful Fresnel parameters and the directional-albedo constraint."""

import json

import numpy as np
import pytest

from brdfkit.checks import check_albedo
from brdfkit.cli import main
from brdfkit.errors import BRDFKitError
from brdfkit.fitting import FitResult, fit
from brdfkit.fitting.objective import _constrained_quadratic
from brdfkit.fitting.setup import prepare
from brdfkit.geometry.vectors import spherical_to_cartesian
from brdfkit.measured import MeasuredBRDF, read_table, write_table
from brdfkit.measured.isotropy import isotropy
from brdfkit.models.registry import make_model
from brdfkit.spectral.bands import Bands
from tests.fitting.fit_tables import noisy_table

SHIPPED = ("red_plastic", "rough_gold", "brushed_aluminium", "retroreflective_beads")
HEAVY = ("rough_gold", "brushed_aluminium", "retroreflective_beads")  # CI: red_plastic
"""Tables whose fit takes longest: run with ``pytest -m heavy`` (not in CI)."""


def shipped(name):
    return read_table(f"measurements/{name}.csv")


# ties ------------------------------------------------------------------------------
def test_ties_follow_their_expression_and_leave_the_vector():
    params = make_model("lambert+ward").params
    params.set("ward.alpha_y", expr="2 * ward.alpha_x")
    params.set("lambert.albedo", expr="sqrt(ward.rd)")
    assert "ward.alpha_y" not in params.vector_names()
    assert "lambert.albedo" not in params.vector_names()
    x = params.to_vector()
    names = params.vector_names()
    x[names.index("ward.alpha_x")] = np.log(0.2)  # log-scale entry
    x[names.index("ward.rd")] = 0.49
    q = params.from_vector(x)
    assert q["ward.alpha_y"] == pytest.approx(0.4)
    assert q["lambert.albedo"].numbers() == pytest.approx([0.7])
    d = q.to_dict()
    assert d["ward.alpha_y"]["expr"] == "2 * ward.alpha_x"
    again = make_model("lambert+ward").params.update_from_dict(json.loads(json.dumps(d)))
    assert again.parameter("ward.alpha_y").expr == "2 * ward.alpha_x"


def test_ties_read_hyphenated_model_names_and_minus_signs():
    """A sum's names carry the model's name, hyphens included (``ashikhmin-shirley.nu``);
    between plain names a hyphen is a minus sign."""
    params = make_model("lambert+ashikhmin-shirley").params
    params.set("ashikhmin-shirley.nv", expr="ashikhmin-shirley.nu")
    params.set("lambert.albedo", expr="ashikhmin-shirley.rd-ashikhmin-shirley.rs")
    x = params.to_vector()
    names = params.vector_names()
    x[names.index("ashikhmin-shirley.nu")] = np.log(250.0)  # log-scale entry
    q = params.from_vector(x)
    assert q["ashikhmin-shirley.nv"] == pytest.approx(250.0)
    rd, rs = q["ashikhmin-shirley.rd"].numbers(), q["ashikhmin-shirley.rs"].numbers()
    assert q["lambert.albedo"].numbers() == pytest.approx(np.subtract(rd, rs))


def test_bad_ties_are_refused_and_change_nothing():
    params = make_model("ward").params
    params.set("alpha_y", expr="alpha_x")
    with pytest.raises(BRDFKitError, match="ties form a cycle"):
        params.set("alpha_x", expr="alpha_y")
    assert params.parameter("alpha_x").expr is None
    with pytest.raises(BRDFKitError, match="unknown parameter 'beta'"):
        params.set("rs", expr="beta + 1")
    with pytest.raises(BRDFKitError, match="only numbers, parameter names"):
        params.set("rs", expr="alpha_x < 1")
    with pytest.raises(BRDFKitError, match="is a setting"):
        params.set("rs", expr="normalization")
    with pytest.raises(BRDFKitError, match="leave its declared range"):
        params.set("alpha_x", min=0.0, max=0.5)


# isotropy --------------------------------------------------------------------------
def _two_plane_table(model, noise=0.0):
    """``model`` at θi = 40° in the planes φi = 0° and 90°, on one grid of outgoing
    directions that is symmetric under a 90° turn."""
    to, po = np.meshgrid(np.radians(np.arange(5.0, 80.0, 10.0)), np.radians(np.arange(0, 360,
                                                                                      15.0)))
    wo = spherical_to_cartesian(to.ravel(), po.ravel())
    wi = np.concatenate([np.broadcast_to(spherical_to_cartesian(np.radians(40), p), wo.shape)
                         for p in (0.0, np.pi / 2)])
    wo = np.concatenate([wo, wo])
    f = model.eval(wi, wo, "rgb")
    rng = np.random.default_rng(0)
    return MeasuredBRDF.from_samples(wi, wo, f * (1 + noise * rng.standard_normal(f.shape)),
                                     Bands.rgb())


def test_isotropy_from_metadata_and_values():
    assert isotropy(shipped("red_plastic"))[0]
    assert not isotropy(shipped("brushed_aluminium"))[0]
    iso = _two_plane_table(make_model("ward", {"alpha_x": 0.2, "alpha_y": 0.2}), noise=0.01)
    aniso = _two_plane_table(make_model("ward", {"alpha_x": 0.1, "alpha_y": 0.4}), noise=0.01)
    assert isotropy(iso)[0]
    assert not isotropy(aniso)[0]
    assert "spread" in isotropy(iso)[1]


def test_ward_on_red_plastic_is_isotropic():
    """Acceptance: Ward fitted to the isotropic red plastic has α_x = α_y (tied)."""
    result = fit(make_model("ward"), shipped("red_plastic"))
    assert result.params["alpha_x"] == result.params["alpha_y"]
    assert any("isotropic table" in n for n in result.settings["setup"])
    report = result.fit_report()
    assert "[[Setup]]" in report and "tied alpha_y = alpha_x" in report
    assert "alpha_y:" in report and "== 'alpha_x'" in report
    free = fit(make_model("ward"), shipped("red_plastic"), anisotropic=True)
    assert free.params.parameter("alpha_y").expr is None


# one diffuse term, Fresnel -----------------------------------------------------------
def test_one_diffuse_term():
    model, notes, _ = prepare(make_model("lambert+blinn-phong"))
    assert model.params["lambert.albedo"].numbers() == pytest.approx([0.0])
    assert not model.params.parameter("lambert.albedo").vary
    assert model.params.parameter("blinn-phong.kd").vary
    assert "dropped lambert.albedo" in notes[0]
    model, _, _ = prepare(make_model("ward+blinn-phong"))
    assert model.params.parameter("ward.rd").vary
    assert not model.params.parameter("blinn-phong.kd").vary
    with pytest.raises(BRDFKitError, match="lambert and oren-nayar are both diffuse terms"):
        prepare(make_model("lambert+oren-nayar"))


def test_a_lambertian_beside_a_lobe_with_another_diffuse_term_is_kept():
    """Ashikhmin-Shirley's coupled diffuse term is not a Lambertian: lambert + the model is
    Ngan et al.'s form (a Lambertian beside the lobe, rd = 0), and Oren-Nayar beside
    Blinn-Phong is the diffuse term that sum asks for."""
    model, notes, _ = prepare(make_model("lambert+ashikhmin-shirley"))
    assert model.params.parameter("lambert.albedo").vary
    assert model.params["ashikhmin-shirley.rd"].numbers() == pytest.approx([0.0])
    assert not model.params.parameter("ashikhmin-shirley.rd").vary
    assert model.params.parameter("ashikhmin-shirley.ks").vary  # Ngan's albedo B
    alone, _, _ = prepare(make_model("ashikhmin-shirley"))
    assert not alone.params.parameter("ks").vary  # the paper's model: ks = 1
    assert notes[0] == ("one diffuse term: lambert (lambert.albedo) in place of the lobe's own, "
                        "another function; dropped ashikhmin-shirley.rd (fixed at 0)")
    model, _, _ = prepare(make_model("oren-nayar+blinn-phong"))
    assert model.params.parameter("oren-nayar.albedo").vary
    assert not model.params.parameter("blinn-phong.kd").vary
    # a table made by that form (the NganAshikhminShirley mapping) is fitted to its noise
    truth = make_model("lambert+ashikhmin-shirley", {"albedo": "0.3,0.2,0.1", "rd": 0.0,
                                                     "rs": 0.05, "nu": 60.0, "nv": 60.0,
                                                     "ks": 3.0})
    table = noisy_table(truth, n=400, noise=0.0, seed=3)
    result = fit(make_model("lambert+ashikhmin-shirley"), table, loss="l2", seed=0)
    assert result.params["lambert.albedo"].numbers() == pytest.approx([0.3, 0.2, 0.1], rel=1e-3)
    assert result.params["ashikhmin-shirley.nu"] == pytest.approx(60.0, rel=1e-3)
    f, r = result.eval(table.wi, table.wo), table.values
    assert np.sqrt(np.mean((f - r) ** 2) / np.mean(r**2)) < 1e-3


def test_fresnel_parameters_only_where_used():
    ggx, notes, constrained = prepare(make_model("ggx"))
    assert constrained and ggx.params["fresnel"] == "schlick"
    assert not ggx.params.parameter("eta").vary and not ggx.params.parameter("k").vary
    assert ggx.params.parameter("f0").vary
    free, _, constrained = prepare(make_model("ggx"), constrained=False)
    assert not constrained and free.params["fresnel"] == "conductor"
    assert not free.params.parameter("f0").vary  # the conductor F does not read it
    ct, _, _ = prepare(make_model("cook-torrance"))
    assert ct.params.parameter("eta").vary and not ct.params.parameter("k").vary
    assert ct.params["k"].numbers() == pytest.approx([0.0])
    au, _, _ = prepare(make_model("lambert+cook-torrance"), material="Au")
    assert au.params["cook-torrance.eta"].material == "Au"
    assert au.params.parameter("cook-torrance.eta").size == 0
    with pytest.raises(BRDFKitError, match="no conductor Fresnel"):
        fit(make_model("ward"), shipped("red_plastic"), material="Au")


def test_material_is_chosen_among_candidates():
    """The gold table was measured with Johnson & Christy's gold: of Au, Al and Cu, the fit
    keeps Au."""
    result = fit(make_model("ggx"), shipped("rough_gold"), material="Al,Au,Cu", starts=1,
                 global_optimizer=None)
    assert result.params["eta"].material == "Au"
    losses = result.settings["material_candidates"]
    assert set(losses) == {"Al", "Au", "Cu"} and min(losses, key=losses.get) == "Au"


# the albedo constraint ------------------------------------------------------------------
def _albedo(brdf):
    """brdfkit check's adaptive quadrature at θi = 0–80° (steps of 10°), φi = 0° and 90°
    (its Monte Carlo estimate beside it kept small: the quadrature decides)."""
    return check_albedo(brdf, theta_deg=tuple(float(t) for t in range(0, 81, 10)),
                        mc_samples=256, levels=1)


def test_constrained_quadratic_matches_a_closed_form():
    """min (x − t)ᵀ(x − t) s.t. x1 + x2 <= 1, x >= 0, t = (0.8, 0.6): the projection onto
    the line, x = t − (t1 + t2 − 1)/2 (1, 1) = (0.6, 0.4)."""
    h, g = np.eye(2), np.array([0.8, 0.6])
    x, nu = _constrained_quadratic(h, g, np.zeros(2), np.full(2, np.inf), np.ones((1, 2)),
                                   np.array([1.0]), g.copy())
    assert x == pytest.approx([0.6, 0.4], abs=1e-7)
    # stationarity of the Lagrangian: 2 (x − t) + ν (1, 1) = 0, so ν = 0.4
    assert nu == pytest.approx([0.4], abs=1e-7)


def test_constrained_quadratic_multipliers_are_the_derivative_of_the_minimum():
    """ν_i = −∂ min / ∂b_i: central differences of the minimum in each bound, on a random
    positive-definite problem with x >= 0, the third row slack (ν = 0)."""
    rng = np.random.default_rng(3)
    m = rng.normal(size=(5, 3))
    free = np.array([1.0, 2.0, 0.5])  # the unconstrained minimum, inside the bounds
    h = m.T @ m
    g = h @ free
    big_g = np.abs(rng.normal(size=(3, 3)))
    lo, hi = np.zeros(3), np.full(3, np.inf)
    bound = big_g @ free * np.array([0.5, 0.6, 2.0])

    def minimum(b):
        x = _constrained_quadratic(h, g, lo, hi, big_g, b, free)[0]
        assert np.all(big_g @ x <= b + 1e-9)
        return x @ h @ x - 2 * g @ x

    nu = _constrained_quadratic(h, g, lo, hi, big_g, bound, free)[1]
    step = 1e-6
    for i in range(3):
        db = np.zeros(3)
        db[i] = step
        assert -(minimum(bound + db) - minimum(bound - db)) / (2 * step) == pytest.approx(
            nu[i], rel=1e-4, abs=1e-6)
    assert nu[2] == 0.0 and np.all(nu >= 0)


def test_too_bright_table_is_fitted_within_albedo_one():
    """A table brighter than any energy-conserving lambert+ggx (albedo 0.8 + a white lobe:
    its own albedo is far above 1, by brdfkit check's independent quadrature): the
    constrained fit stays at albedo <= 1, and misses the table for it. The roughness is
    held at the truth, so that the fit is the constrained least squares in the others."""
    truth = make_model("lambert+ggx", {"albedo": 0.8, "alpha": 0.3, "fresnel": "schlick",
                                       "f0": 1.0, "ks": 1.0})
    assert _albedo(truth).worst.value > 1.5
    held = fit(make_model("lambert+ggx"), noisy_table(truth, n=150, noise=0.0),
               fix={"alpha": 0.3}, starts=1, global_optimizer=None)
    assert held.settings["constrained"]
    assert _albedo(held).worst.value <= 1 + 1e-3
    assert held.settings["max_albedo"]["value"] <= 1 + 1e-4
    assert held.stats["relative_rmse"] > 0.05


@pytest.mark.slow
@pytest.mark.parametrize("name", [
    pytest.param(n, marks=pytest.mark.heavy) if n in HEAVY else n for n in SHIPPED])
def test_lambert_ggx_on_shipped_tables_conserves_energy(name):
    """Acceptance: no lambert+ggx fit on the shipped tables has an albedo above 1
    (adaptive quadrature, θi up to 80°, φi = 0° and 90°)."""
    check = _albedo(fit(make_model("lambert+ggx"), shipped(name)))
    assert check.worst.value <= 1 + 1e-3, check.summary


# the command line -----------------------------------------------------------------------
def test_cli_fix_set_bound_tie(tmp_path, capsys):
    table = tmp_path / "t.csv"
    truth = make_model("ward", {"rd": 0.3, "rs": 0.1, "alpha_x": 0.15, "alpha_y": 0.3})
    write_table(noisy_table(truth, n=200), table)
    out = tmp_path / "fit.json"
    assert main(["fit", str(table), "--model", "lambert+ward", "--fix", "rd=0.3",
                 "--set", "alpha_x=0.2", "--bound", "alpha_x=0.05:0.5",
                 "--tie", "alpha_y=2*alpha_x", "--out", str(out), "--json"]) == 0
    result = FitResult.load(out)
    p = result.params
    assert p["ward.rd"].numbers() == pytest.approx([0.3]) and not p.parameter("ward.rd").vary
    assert p.parameter("ward.alpha_x").bounds == (0.05, 0.5)
    assert p["ward.alpha_y"] == pytest.approx(2 * p["ward.alpha_x"])
    assert not p.parameter("lambert.albedo").vary  # ward carries the diffuse term
    capsys.readouterr()
    for bad, message in ((["--bound", "alpha_x=0.1"], "--bound takes NAME=LO:HI"),
                         (["--tie", "alpha_y=gamma"], "unknown parameter 'gamma'"),
                         (["--fix", "alpha_x"], "--fix takes NAME=VALUE")):
        assert main(["fit", str(table), "--model", "ward", *bad]) == 2
        assert message in capsys.readouterr().err


def test_vary_frees_what_a_model_keeps_fixed(tmp_path, capsys):
    """Bagher's shadowing and F1 stay at their defaults unless freed (``--vary``); a bare
    name in a sum and an unknown or categorical name behave as for --fix."""
    model, _, _ = prepare(make_model("lambert+bagher-sgd"))
    assert not model.params.parameter("bagher-sgd.Lambda").vary
    model, _, _ = prepare(make_model("lambert+bagher-sgd"), vary=["Lambda", "bagher-sgd.f1"])
    assert model.params.parameter("bagher-sgd.Lambda").vary
    assert model.params.parameter("bagher-sgd.f1").vary
    assert not model.params.parameter("bagher-sgd.c").vary
    with pytest.raises(BRDFKitError, match="unknown parameter"):
        prepare(make_model("ward"), vary=["Lambda"])
    table = tmp_path / "t.csv"
    write_table(noisy_table(make_model("ward", {"rd": 0.3, "rs": 0.1}), n=100), table)
    capsys.readouterr()
    assert main(["fit", str(table), "--model", "ward", "--vary", "normalization"]) == 2
    assert "normalization" in capsys.readouterr().err
