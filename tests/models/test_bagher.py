"""bagher-sgd (Bagher, Soler & Holzschuch 2012): the incomplete gamma function against
quadrature and closed forms, the SGD's normalization by quadrature over the hemisphere,
p = 0 as Beckmann, the whole BRDF against its formula written out here in plain numpy
(with closed-form normalizations), reciprocity, positivity and the clamps, the directional
albedo against its closed form, the sampler (its proposal, chi-square at 0/45/80 deg), and a
recovery fit of lambert+bagher-sgd on a table made from the model."""

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import integrate, special

from brdfkit.checks.sampling import chi2_test
from brdfkit.fitting import fit
from brdfkit.models import make_model
from brdfkit.models.bagher import (
    sample_sgd_tan2,
    sgd_d,
    sgd_proposal_pdf,
    shadowing_g1,
    upper_gamma,
)

sys.path.insert(0, str(Path(__file__).parent))
sys.path.insert(0, str(Path(__file__).parents[1] / "fitting"))
from fit_tables import noisy_table  # noqa: E402
from microfacet_quadrature import albedo  # noqa: E402


def direction(theta, phi=0.0):
    return np.array([math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi),
                     math.cos(theta)])


def random_pairs(n, seed=0, max_theta=1.45):
    rng = np.random.default_rng(seed)
    ti, to = rng.uniform(0, max_theta, n), rng.uniform(0, max_theta, n)
    pi_, po = rng.uniform(0, 2 * np.pi, n), rng.uniform(0, 2 * np.pi, n)
    wi = np.stack([np.sin(ti) * np.cos(pi_), np.sin(ti) * np.sin(pi_), np.cos(ti)], -1)
    wo = np.stack([np.sin(to) * np.cos(po), np.sin(to) * np.sin(po), np.cos(to)], -1)
    wm = np.stack([-wi[:, 0], -wi[:, 1], wi[:, 2]], -1) + rng.normal(scale=0.05, size=(n, 3))
    wm[:, 2] = np.abs(wm[:, 2])
    wm /= np.linalg.norm(wm, axis=-1, keepdims=True)
    return np.concatenate([wi, wi]), np.concatenate([wo, wm])


# the incomplete gamma function and the normalization -----------------------------------

def _gamma_by_quadrature(s, x):
    """∫_x^∞ t^(s-1) e^(-t) dt as ∫ e^(s u - e^u) du over u = log t (e^-60: the rest)."""
    return integrate.quad(lambda u: math.exp(s * u - math.exp(u)), math.log(x), math.log(60.0),
                          limit=400, epsabs=0.0, epsrel=1e-13)[0]


@pytest.mark.parametrize("s", [0.9, 0.5, 0.05, 5e-5, 0.0, -5e-5, -1e-3, -0.5, -0.99999, -1.0,
                               -1.3, -2.0])
def test_upper_gamma_against_quadrature(s):
    x = np.array([1e-6, 1e-3, 0.1, 1.0, 3.0])
    want = [_gamma_by_quadrature(s, v) for v in x]
    np.testing.assert_allclose(upper_gamma(s, x), want, rtol=2e-10)


def test_upper_gamma_closed_forms():
    x = np.array([1e-5, 0.01, 0.5, 2.0, 10.0])
    np.testing.assert_allclose(upper_gamma(1.0, x), np.exp(-x), rtol=1e-13)
    root = np.sqrt(x)
    half = math.sqrt(math.pi) * special.erfc(root)     # Γ(1/2, x)
    np.testing.assert_allclose(upper_gamma(0.5, x), half, rtol=1e-12)
    # Γ(-1/2, x) = 2 (e^-x / √x - Γ(1/2, x)) and Γ(1 - n, x) = x^(1-n) E_n(x)
    np.testing.assert_allclose(upper_gamma(-0.5, x), 2 * (np.exp(-x) / root - half), rtol=1e-11)
    for n in (1, 2, 3):
        np.testing.assert_allclose(upper_gamma(1.0 - n, x), x ** (1 - n) * special.expn(n, x),
                                   rtol=1e-11)


@pytest.mark.parametrize("alpha,p", [(0.01, 0.5), (1e-4, 0.2), (0.05, 0.0), (0.3, 1.2),
                                     (0.02, 1.0), (1e-3, 2.5), (2.0, 3.0), (1e-6, 0.99)])
def test_d_is_normalized(alpha, p):
    """∫ D(h) cos θh dω = 2π ∫ D sin θ cos θ dθ, in u = log tan θ so any width resolves."""
    def integrand(u):
        tan = math.exp(u)
        theta = math.atan(tan)
        return (2 * math.pi * float(sgd_d(tan * tan, alpha, p)) * math.sin(theta)
                * math.cos(theta) * tan / (1 + tan * tan))
    total = integrate.quad(integrand, -40.0, 12.0, limit=2000, epsrel=1e-12)[0]
    assert total == pytest.approx(1.0, abs=1e-9)


def test_p_zero_is_beckmann():
    alpha = np.array([1e-4, 0.01, 0.3, 2.0])
    tan2 = np.array([0.0, 1e-4, 0.02, 0.5, 3.0])[:, None]
    cos4 = 1 / (1 + tan2) ** 2
    want = np.exp(-tan2 / alpha) / (np.pi * alpha * cos4)   # m² = α
    np.testing.assert_allclose(sgd_d(tan2, alpha, 0.0), want, rtol=1e-12)


# the BRDF against its formula ------------------------------------------------------------

CASE = {"ks": [0.8, 1.3, 0.4], "alpha": [0.02, 0.1, 0.4], "p": [0.5, 0.0, 1.0],
        "f0": [0.05, 2.0, 0.9], "f1": [0.1, 1.5, -0.5], "Lambda": [3.0, 8.0, 0.5],
        "c": [1e-7, 5e-4, 1e20], "k": [40.0, 8.0, 50.0], "theta0": [0.2, -0.3, 0.9]}
"""Per-channel values: channel 1's F0 < F1 makes F < 0 for θd below about 53° (clamped);
channel 3's G1 reaches 0 past θ ≈ 1.30 rad (clamped); channel 2 has F0 > 1."""


def _closed_form_k(alpha, p):
    """K = 1/(α Γ(1-p, α)) for p = 0, 1/2, 1: e^α/α, 1/(α √π erfc √α), 1/(α E1(α))."""
    gamma = {0.0: math.exp(-alpha), 0.5: math.sqrt(math.pi) * special.erfc(math.sqrt(alpha)),
             1.0: special.exp1(alpha)}[p]
    return 1.0 / (alpha * gamma)


def _formula(wi, wo, v):
    """The paper's BRDF in the physical normalization, per channel, written out."""
    h = wi + wo
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    cos_h, cos_d = h[:, 2], np.sum(wi * h, -1)
    out = []
    for j in range(3):
        a, p = v["alpha"][j], v["p"][j]
        t = a + (1 - cos_h**2) / (cos_h**2 * a)
        d = _closed_form_k(a, p) * np.exp(-t) / (t**p * np.pi * cos_h**4)

        def g1(w, j=j):
            theta = np.arccos(w[:, 2])
            with np.errstate(over="ignore"):   # exp(c x^k) = inf where G1 is far below 0
                g = 1 + v["Lambda"][j] * (1 - np.exp(
                    v["c"][j] * np.maximum(theta - v["theta0"][j], 0.0) ** v["k"][j]))
            return np.clip(np.where(theta > v["theta0"][j], g, 1.0), 0.0, 1.0)

        f0, f1 = v["f0"][j], v["f1"][j]
        fres = np.maximum(f0 + (1 - f0) * (1 - cos_d) ** 5 - f1 * cos_d, 0.0)
        out.append(v["ks"][j] * fres * d * g1(wi) * g1(wo) / (4 * wi[:, 2] * wo[:, 2]))
    return np.stack(out, -1)


def test_eval_is_the_formula():
    wi, wo = random_pairs(300, seed=1)
    got = make_model("bagher-sgd", CASE).eval(wi, wo)
    want = _formula(wi, wo, CASE)
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-300)
    assert np.any(got[:, 0] == 0) and np.any(got[:, 0] > 0)   # the F clamp is reached
    assert np.any(got[:, 2] == 0) and np.any(got[:, 2] > 0)   # the G1 clamp is reached
    assert np.all(got[:, 1] > 0)


def test_fresnel_clamped_at_zero_where_f0_below_f1():
    """F0 < F1 (published blue-fabric, white-fabric2, white-paint): F < 0 near θd = 0."""
    model = make_model("bagher-sgd", {"f0": 0.2, "f1": 0.3, "theta0": math.pi / 2})
    z = np.array([0.0, 0.0, 1.0])
    assert model.eval(z, z)[0] == 0.0
    wi, wo = direction(0.6), direction(0.6, math.pi)
    assert np.all(model.eval(wi, wo) == 0.0)   # θd = 0 at the mirror pair
    wi, wo = random_pairs(200, seed=2)
    f = model.eval(wi, wo)
    assert np.all(f >= 0) and np.any(f > 0)


def test_g1_formula_limits_and_clamp():
    lam, c, k, theta0 = np.array([3.0]), np.array([1e-7]), np.array([40.0]), np.array([0.2])
    theta = np.array([0.0, 0.1, 0.2, 0.7, 1.2, 1.5])
    got = shadowing_g1(np.cos(theta), lam, c, k, theta0)[:, 0]
    x = np.maximum(theta - 0.2, 0.0)
    want = np.where(theta > 0.2, 1 + 3.0 * (1 - np.exp(1e-7 * x**40)), 1.0)
    np.testing.assert_allclose(got, want, rtol=1e-12)
    assert np.all(got[:3] == 1.0)
    # a huge c (published up to 1.6e109) with a huge k: G1 falls from 1 to 0 within a few
    # hundredths of a radian around θ0 + c^(-1/k) = 1.0 + 0.380
    g = shadowing_g1(np.cos(np.array([1.0, 1.37, 1.375, 1.39, 1.5])), np.array([2.0]),
                     np.array([1e84]), np.array([200.0]), np.array([1.0]))[:, 0]
    assert g[0] == 1.0 and 0.98 < g[1] < 1 and 0 < g[2] < g[1] and np.all(g[3:] == 0.0)


def test_reciprocal():
    rng = np.random.default_rng(5)
    wi, wo = random_pairs(200, seed=3)
    for _ in range(5):
        values = {"ks": rng.uniform(0.1, 2, 3).tolist(), "alpha": rng.uniform(0.005, 0.8, 3),
                  "p": rng.uniform(0, 2, 3), "f0": rng.uniform(0, 3, 3),
                  "f1": rng.uniform(-1, 1, 3), "Lambda": rng.uniform(0.5, 10, 3),
                  "c": 10 ** rng.uniform(-8, 2, 3), "k": rng.uniform(2, 60, 3),
                  "theta0": rng.uniform(-0.5, 1.2, 3)}
        model = make_model("bagher-sgd", {k: list(v) for k, v in values.items()})
        np.testing.assert_allclose(model.eval(wi, wo), model.eval(wo, wi), rtol=1e-12)


def test_zero_below_horizon_and_finite_at_grazing():
    model = make_model("bagher-sgd", {"alpha": 1e-6, "p": 3.0, "ks": 100.0})
    wi = np.array([[1.0, 0.0, 1e-12], [0.0, 0.6, -0.8], [1.0, 0.0, 0.0]])
    wo = np.array([[-1.0, 0.0, 1e-12], [0.0, 0.0, 1.0], [-1.0, 0.0, 0.0]])
    wi /= np.linalg.norm(wi, axis=-1, keepdims=True)
    wo /= np.linalg.norm(wo, axis=-1, keepdims=True)
    f = model.eval(wi, wo)
    assert np.all(np.isfinite(f)) and np.all(f[1:] == 0.0) and np.all(f[0] >= 0)


# energy --------------------------------------------------------------------------------

@pytest.mark.parametrize("alpha,p", [(1.0, 0.5), (0.3, 0.5), (0.5, 0.0), (0.05, 0.5)])
def test_albedo_at_normal_incidence_is_the_mass_within_45_degrees(alpha, p):
    """With F = G1 = 1 (F0 = 1, F1 = 0, θ0 = π/2) and wo = n, wi lies above the horizon
    for θh < 45°: a = ks (1 - Γ(1-p, α + 1/α) / Γ(1-p, α)), in erfc (p = 1/2) or exp
    (p = 0) closed form. Quadrature over θh in [0, 45°] (f is isotropic about wo = n):
    a = 2π ∫ f(wi(θh), n) cos θi 4 cos θh sin θh dθh, wi(θh) at polar angle 2θh."""
    model = make_model("bagher-sgd", {"ks": 0.7, "alpha": alpha, "p": p, "f0": 1.0,
                                      "f1": 0.0, "theta0": math.pi / 2})
    n = np.array([0.0, 0.0, 1.0])

    def integrand(theta_h):
        wi = direction(2 * theta_h)
        return (2 * np.pi * model.eval(wi, n)[0] * wi[2] * 4 * math.cos(theta_h)
                * math.sin(theta_h))
    got = integrate.quad(integrand, 0.0, math.pi / 4, limit=400, epsrel=1e-11,
                         points=[math.atan(math.sqrt(alpha))])[0]
    if p == 0.5:
        want = 1 - special.erfc(math.sqrt(alpha + 1 / alpha)) / special.erfc(math.sqrt(alpha))
    else:
        want = 1 - math.exp(-1 / alpha)
    assert got == pytest.approx(0.7 * want, rel=1e-8)


def test_albedo_exceeds_one_at_grazing_as_documented():
    """The documented non-conservation: G1 = F = 1, α = 0.3, p = 0.5: 1.31 at 80°."""
    model = make_model("bagher-sgd", {"alpha": 0.3, "p": 0.5, "f0": 1.0, "f1": 0.0,
                                      "theta0": math.pi / 2})
    a80 = albedo(model, direction(math.radians(80)), math.sqrt(0.3), n_s=128, n_phi=128)
    assert a80 == pytest.approx(np.full(3, 1.3086), abs=5e-4)   # 1.30860 with 1024²


# sampling ------------------------------------------------------------------------------

@pytest.mark.parametrize("alpha,p", [(0.01, 0.5), (0.3, 1.3), (1e-4, 2.9), (0.05, 0.0),
                                     (2.0, 3.0), (1e-6, 0.99)])
def test_proposal_is_normalized_and_close_to_d_cos(alpha, p):
    def integrand(u):
        tan = math.exp(u)
        theta = math.atan(tan)
        return (2 * math.pi * float(sgd_proposal_pdf(tan * tan, alpha, p)) * math.sin(theta)
                * tan / (1 + tan * tan))
    # the proposal's density jumps slightly at its bins' edges: integrate bin by bin
    # (t_j = α 1.1^j, tan²θh = α (t - α), u = log tan θh)
    t_edges = alpha * 1.1 ** np.arange(1, 400)
    u_edges = [-40.0, *[u for u in 0.5 * np.log(alpha * (t_edges - alpha)) if -40 < u < 12],
               12.0]
    total = sum(integrate.quad(integrand, a, b, epsabs=1e-13)[0]
                for a, b in zip(u_edges[:-1], u_edges[1:], strict=True))
    assert total == pytest.approx(1.0, abs=1e-8)
    u = np.random.default_rng(0).random(20000)
    tan2 = sample_sgd_tan2(alpha, p, u)
    ratio = sgd_proposal_pdf(tan2, alpha, p) * np.sqrt(1 + tan2) / sgd_d(tan2, alpha, p)
    assert np.all(np.abs(ratio - 1) < 0.005)


def test_sampled_tan2_follow_the_sgd_cdf():
    """Beckmann (p = 0): P(tan²θh < X) = 1 - e^(-X/α), to the sample noise."""
    tan2 = sample_sgd_tan2(0.3, 0.0, np.random.default_rng(1).random(200000))
    for x in (0.01, 0.1, 0.3, 1.0):
        assert np.mean(tan2 < x) == pytest.approx(1 - math.exp(-x / 0.3), abs=0.004)


@pytest.mark.parametrize("params", [
    {"alpha": 0.05, "p": 0.5},
    {"alpha": 0.2, "p": 1.5},
    {"alpha": 0.5, "p": 0.0},
    {"alpha": [0.03, 0.1, 0.3], "p": [0.2, 1.2, 0.0]},
], ids=["glossy", "p>1", "beckmann", "per-band"])
def test_chi_square(params):
    model = make_model("bagher-sgd", params)
    for theta in (0.0, 45.0, 80.0):
        r = chi2_test(model, direction(math.radians(theta), 0.3), sample_count=2**16,
                      seed=int(theta) + 1, test_count=12)
        assert r.passed, (params, theta, r.messages)


def test_chi_square_with_the_diffuse_partner():
    model = make_model("lambert+bagher-sgd", {"albedo": 0.3, "alpha": 0.08, "p": 0.7,
                                              "ks": 0.5})
    for theta in (0.0, 45.0, 80.0):
        r = chi2_test(model, direction(math.radians(theta), 1.0), sample_count=2**16, seed=3,
                      test_count=3)
        assert r.passed, (theta, r.messages)


def test_export_is_an_approximate_beckmann_lobe():
    model = make_model("bagher-sgd", {"alpha": [0.01, 0.04, 0.04], "f0": 0.6, "f1": 0.2,
                                      "ks": 2.0})
    (piece,) = model.export_pieces()
    assert piece["distribution"] == "beckmann" and not piece["exact"]
    assert piece["alpha_u"] == pytest.approx(math.sqrt(0.03))
    assert piece["f0"] == pytest.approx([0.4] * 3) and piece["scale"] == [2.0] * 3


# fitting -------------------------------------------------------------------------------

def test_recovery_fit():
    """lambert+bagher-sgd fitted back, within 2 %, from a noisy table of its own (2 %
    multiplicative noise, as tests/fitting/test_recovery.py) with the shadowing and F1 fixed
    at their true values. Unconstrained: this truth's albedo exceeds 1 near grazing
    incidence (G1 is still 0.997 at 89°), which the default albedo constraint of a
    physically based model would forbid."""
    true = {"albedo": [0.3, 0.2, 0.1], "ks": [0.6, 0.7, 0.8], "alpha": 0.03, "p": 0.6,
            "f0": 0.1}
    fixed = {"f1": 0.02, "Lambda": 4.0, "c": 1e-6, "k": 30.0, "theta0": 0.3}
    truth = make_model("lambert+bagher-sgd", {**true, **fixed})
    table = noisy_table(truth, n=300, seed=3)
    model = make_model("lambert+bagher-sgd", fixed)
    for name in fixed:
        model.params.parameter(model.canonical_name(name)).vary = False
    result = fit(model, table, loss="relative", seed=1, constrained=False, local_evals=800)
    assert result.success, result.message
    for name, want in true.items():
        got = result.params[model.canonical_name(name)].numbers()
        np.testing.assert_allclose(got, np.broadcast_to(want, got.shape), rtol=0.02,
                                   err_msg=name)
