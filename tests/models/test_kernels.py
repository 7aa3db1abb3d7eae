"""The compiled kernels (brdfkit/models/kernels.py).

Blinn-Phong against the formula written out in numpy: cos θh from the half-vector's
polar angle, computed by arctan2 rather than by normalizing wi + wo. The microfacet
kernel against the product F D G / (4 cos θi cos θo) assembled from the numpy API of
brdfkit.terms for every distribution, masking and Fresnel form (the terms themselves are
held to closed forms and Mitsuba 3 in tests/terms). Every registered model in float32
against the same model in float64 on the same (float32-rounded) directions, and the
unit-length test and horizon that the kernels do in their own pass.
"""

import itertools

import numpy as np
import pytest

from brdfkit import make_model
from brdfkit.errors import BRDFKitError
from brdfkit.geometry import half_vector
from brdfkit.models import model_names
from brdfkit.spectral.bands import Bands
from brdfkit.terms import conductor, dielectric, distribution, masking, schlick


def expected_blinn_phong(wi, wo, kd, ks, n):
    s = wi + wo
    theta_h = np.arctan2(np.hypot(s[..., 0], s[..., 1]), s[..., 2])
    scale = (n + 2) / (2 * np.pi)  # the ngan normalization
    f = kd / np.pi + ks * scale * np.maximum(np.cos(theta_h), 0.0)[..., None] ** n
    above = (wi[..., 2] > 0) & (wo[..., 2] > 0)
    return np.where(above[..., None], f, 0.0)


def random_dirs(rng, shape):
    v = rng.normal(size=(*shape, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


@pytest.mark.parametrize("n", [37.0, 37.3, 1.0, 2000.0])
@pytest.mark.parametrize("bands", ["rgb", "400:700:50"])
def test_broadcast_and_horizon(n, bands):
    rng = np.random.default_rng(7)
    wi = random_dirs(rng, (30, 1))   # half of them below the horizon
    wo = random_dirs(rng, (1, 20))
    kd, ks = np.array([0.2, 0.3, 0.4]), np.array([0.5, 0.6, 0.7])
    model = make_model("blinn-phong", {"kd": kd.tolist(), "ks": ks.tolist(), "n": n,
                                       "normalization": "ngan"})
    got = model.eval(wi, wo, bands)
    if bands == "rgb":
        want = expected_blinn_phong(wi, wo, kd, ks, n)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-300)
    assert got.shape == (30, 20, 3 if bands == "rgb" else 7)
    below = (wi[..., 2] <= 0) | (wo[..., 2] <= 0)
    assert np.all(got[below] == 0.0)


def test_single_pair_shape():
    model = make_model("blinn-phong")
    assert model.eval([0, 0, 1], [0, 0, 1]).shape == (3,)


FRESNEL_INPUTS = {"none": {}, "schlick": {"f0": [0.04, 0.5, 0.9]},
                  "dielectric": {"eta": [1.2, 1.5, 2.4]},
                  "conductor": {"eta": [0.2, 0.2, 1.1], "k": [3.0, 3.0, 2.2]}}  # 2 equal bands


def terms_product(wi, wo, dist, mask, fresnel, g1, alpha_u, alpha_v, inputs):
    """ks F(wi·h) D(h) G / (4 cos θi cos θo) (ks = 1) from the numpy terms, RGB."""
    d = distribution(dist, alpha_u, alpha_v, g1=g1)
    h = half_vector(wi, wo)
    cos_d = np.einsum("...i,...i->...", wi, h)
    f = {"none": lambda: np.ones((*cos_d.shape, 3)),
         "schlick": lambda: schlick(cos_d, inputs["f0"]),
         "dielectric": lambda: dielectric(cos_d, inputs["eta"]),
         "conductor": lambda: conductor(cos_d, inputs["eta"], inputs["k"])}[fresnel]()
    g = masking(mask)(d, wi, wo, h)
    value = f * (d.D(h) * g / (4 * wi[..., 2] * wo[..., 2]))[..., None]
    return np.where(((wi[..., 2] > 0) & (wo[..., 2] > 0))[..., None], value, 0.0)


@pytest.mark.parametrize("dist,mask,fresnel,g1", [
    *itertools.product(("beckmann", "ggx", "blinn", "gaussian"),
                       ("v-cavity", "smith", "smith-correlated"),
                       ("none", "schlick", "dielectric", "conductor"), ("exact",)),
    ("beckmann", "smith", "conductor", "walter2007"),
    ("beckmann", "smith-correlated", "schlick", "walter2007"),
    ("blinn", "smith", "none", "walter2007"),
])
def test_microfacet_kernel_is_the_terms_product(dist, mask, fresnel, g1):
    rng = np.random.default_rng(3)
    wi, wo = random_dirs(rng, (400,)), random_dirs(rng, (400,))  # a quarter both above
    alphas = (0.35, 0.12) if dist in ("beckmann", "ggx") else (0.35, 0.35)
    inputs = FRESNEL_INPUTS[fresnel]
    model = make_model("microfacet", {"distribution": dist, "masking": mask,
                                      "fresnel": fresnel, "beckmann_g1": g1,
                                      "alpha_u": alphas[0], "alpha_v": alphas[1], **inputs})
    got = model.eval(wi, wo, "rgb")
    want = terms_product(wi, wo, dist, mask, fresnel, g1, *alphas, inputs)
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-300)
    assert np.count_nonzero(got) > 50


def test_microfacet_kernel_on_spectral_bands_and_broadcast_shapes():
    """Band-major storage does not show: shape, values and broadcasting as for any array."""
    rng = np.random.default_rng(5)
    wi, wo = random_dirs(rng, (30, 1)), random_dirs(rng, (1, 20))
    model = make_model("ggx", {"alpha": 0.3, "eta": "Au"})
    bands = Bands.parse("400:700:25")
    got = model.eval(wi, wo, bands)
    assert got.shape == (30, 20, len(bands))
    pairwise = np.stack([model.eval(np.broadcast_to(wi, (30, 20, 3))[:, j],
                                    np.broadcast_to(wo, (30, 20, 3))[:, j], bands)
                         for j in range(20)], axis=1)
    np.testing.assert_array_equal(got, pairwise)
    np.testing.assert_array_equal(np.ascontiguousarray(got), got)


MODEL_CASES = [(name, {}, 1e-4) for name in model_names()] + [
    ("lambert+ggx", {}, 1e-4), ("lambert+cook-torrance", {"m": 0.1}, 1e-4),
    ("microfacet", {"distribution": "beckmann", "masking": "smith", "fresnel": "conductor",
                    "eta": 0.2, "k": 3.0, "alpha": 0.05}, 1e-4),
    # cos θh carries float32 rounding (~6e-8) and x^n multiplies it by n
    ("blinn-phong", {"n": 2000.0}, 2000 * 2.0**-23 * 4),
]


@pytest.mark.parametrize("spec,params,rtol", MODEL_CASES,
                         ids=[c[0] + str(i) for i, c in enumerate(MODEL_CASES)])
def test_float32_directions_give_float32_close_to_float64(spec, params, rtol):
    """Precision follows the directions; float32 arithmetic stays within 1e-4 of float64 on
    the same directions (relative, or 1e-6 of the largest value where f is tiny)."""
    rng = np.random.default_rng(11)
    wi = random_dirs(rng, (3000,)).astype(np.float32)
    wo = np.concatenate([random_dirs(rng, (2000,)),  # and 1000 near the mirror direction
                         wi[2000:] * [-1, -1, 1] + rng.normal(0, 0.02, (1000, 3))])
    wo = (wo / np.linalg.norm(wo, axis=-1, keepdims=True)).astype(np.float32)
    model = make_model(spec, params)
    single = model.eval(wi, wo, "rgb")
    double = model.eval(wi.astype(np.float64), wo.astype(np.float64), "rgb")
    assert single.dtype == np.float32 and double.dtype == np.float64
    assert single.shape == double.shape == (3000, 3)
    scale = np.abs(double).max()
    np.testing.assert_allclose(single, double, rtol=rtol, atol=1e-6 * scale)
    below = (wi[:, 2] <= 0) | (wo[:, 2] <= 0)
    assert np.all(single[below] == 0)
    if not model.compiled_eval:  # numpy models compute in float64 and cast
        np.testing.assert_array_equal(single, double.astype(np.float32))


SPECIAL = np.array([[0.0, 0.0, 1.0], [0.6, 0.0, 0.8], [-0.6, 0.0, 0.8], [0.0, 0.6, 0.8],
                    [1.0, 0.0, 1e-6], [-1.0, 0.0, 1e-6], [0.0, 1.0, 1e-18], [0.0, -1.0, 1e-18],
                    [1.0, 0.0, 1e-30], [-1.0, 0.0, 1e-30], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


@pytest.mark.parametrize("dist,mask", list(itertools.product(
    ("beckmann", "ggx", "blinn", "gaussian"), ("v-cavity", "smith", "smith-correlated"))))
@pytest.mark.parametrize("g1", ["exact", "walter2007"])
@pytest.mark.parametrize("alpha", [0.05, 0.3])
def test_special_directions_in_both_precisions(dist, mask, g1, alpha):
    """Along the normal (Λ's t = 0), mirror pairs, grazing down to 1e-30 and the horizon,
    ks at its bound 100: float32 agrees with float64 where f is representable in float32,
    and is finite everywhere (0 where a factor of f overflows float32: directions within
    ~1e-19 of the horizon); a conductor with η = 1 (F = 0/0 at grazing if unguarded) too."""
    w = SPECIAL / np.linalg.norm(SPECIAL, axis=-1, keepdims=True)
    wi, wo = np.repeat(w, len(w), 0), np.tile(w, (len(w), 1))
    params = {"distribution": dist, "masking": mask, "beckmann_g1": g1, "fresnel": "conductor",
              "eta": [0.2, 0.5, 1.1], "k": [3.0, 2.5, 2.2], "ks": 100.0, "alpha": alpha}
    model = make_model("microfacet", params)
    double = model.eval(wi, wo)
    single = model.eval(wi.astype(np.float32), wo.astype(np.float32))
    assert np.all(np.isfinite(double)) and np.all(np.isfinite(single))
    unit_index = make_model("microfacet", {**params, "eta": 1.0, "k": 0.0})
    for dtype in (np.float32, np.float64):
        assert np.all(np.isfinite(unit_index.eval(wi.astype(dtype), wo.astype(dtype))))
    normal = (wi[:, 2] == 1) | (wo[:, 2] == 1)
    assert np.all(double[normal & (wi[:, 2] > 0) & (wo[:, 2] > 0)] > 0)
    fits = (np.abs(double) < 1e30) & (np.minimum(wi[:, 2], wo[:, 2]) > 1e-10)[:, None]
    np.testing.assert_allclose(single[fits], double[fits], rtol=1e-4,
                               atol=1e-6 * np.abs(double).max())


def test_a_subclass_with_its_own_eval_is_checked_by_eval():
    """compiled_eval is not inherited by a subclass (or a mixin, or a Sum subclass) that
    brings its own _eval."""
    from brdfkit.models import Sum
    from brdfkit.models.ggx import GGXModel

    def flat(self, wi, wo, bands, p):
        return np.full((*wi.shape[:-1], len(bands)), 0.5)

    class Flat(GGXModel):
        _eval = flat

    class Mixin:
        _eval = flat

    class Mixed(Mixin, GGXModel):
        pass

    class Average(Sum):
        _eval = flat

    models = [Flat(), Mixed(), Average([make_model("ggx"), make_model("blinn-phong")])]
    for model in models:
        assert not model.compiled_eval
        assert np.all(model.eval([0.0, 0.6, -0.8], [0.0, 0.0, 1.0]) == 0)
        with pytest.raises(BRDFKitError, match="wi must be unit vectors"):
            model.eval([0.0, 0.0, 2.0], [0.0, 0.0, 1.0])
    assert make_model("ggx+blinn-phong").compiled_eval


@pytest.mark.parametrize("spec,params", [
    ("torrance-sparrow", {"m": 1e-3}), ("torrance-sparrow", {"m": 1e-2}),
    ("microfacet", {"distribution": "blinn", "alpha": 1e-3}),
    ("microfacet", {"distribution": "gaussian", "alpha": 1e-3}),
    ("microfacet", {"distribution": "beckmann", "alpha": 1e-3}),
    ("ggx", {"alpha": 1e-3}),
])
def test_sharp_lobes_in_float32(spec, params):
    """Near-specular pairs of a lobe at the smallest roughness: D is computed from the
    half vector's x, y (sin θh), not from cos θh, so float32 stays within 1e-4 of float64
    on the same directions."""
    rng = np.random.default_rng(4)
    wo = random_dirs(rng, (4000,))
    wo[:, 2] = np.abs(wo[:, 2]) + 0.05
    wo /= np.linalg.norm(wo, axis=-1, keepdims=True)
    wi = wo * [-1, -1, 1] + rng.normal(0, 2e-3, (4000, 3))
    wi = (wi / np.linalg.norm(wi, axis=-1, keepdims=True)).astype(np.float32)
    wo = wo.astype(np.float32)
    model = make_model(spec, params)
    double = model.eval(wi.astype(np.float64), wo.astype(np.float64))
    single = model.eval(wi, wo)
    assert np.count_nonzero(double[:, 0] > 1e-3 * double.max()) > 100
    np.testing.assert_allclose(single, double, rtol=1e-4, atol=1e-6 * np.abs(double).max())


def test_blinn_phong_huge_specular_scale_is_zero_off_the_lobe():
    model = make_model("blinn-phong", {"n": 1e6, "ks": 1e35, "kd": 0.3})
    wi = np.array([[0.6, 0.0, 0.8]], np.float32)
    wo = np.array([[0.0, 0.6, 0.8]], np.float32)
    np.testing.assert_allclose(model.eval(wi, wo), 0.3 / np.pi, rtol=1e-6)


def test_mixed_precision_is_float64():
    model = make_model("ggx")
    wi = np.array([[0.0, 0.6, 0.8]], np.float32)
    assert model.eval(wi, wi.astype(np.float64)).dtype == np.float64
    assert model.eval(wi, [0.0, 0.0, 1.0]).dtype == np.float64


@pytest.mark.parametrize("spec", ["ggx", "blinn-phong", "cook-torrance", "ggx+blinn-phong"])
@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_compiled_eval_refuses_directions_that_are_not_unit(spec, dtype):
    """The kernels test unit length in their own pass; the error names the first bad one."""
    rng = np.random.default_rng(2)
    wi, wo = random_dirs(rng, (5000,)).astype(dtype), random_dirs(rng, (5000,)).astype(dtype)
    model = make_model(spec)
    long = wi.copy()
    long[4321] *= 1.001
    with pytest.raises(BRDFKitError, match=r"wi must be unit vectors: wi\[4321\]"):
        model.eval(long, wo)
    nan = wo.copy()
    nan[17, 1] = np.nan
    with pytest.raises(BRDFKitError, match=r"wo must be unit vectors: wo\[17\].*length nan"):
        model.eval(wi, nan)
    inf = wo.copy()
    inf[0] = [np.inf, 0, 0]
    with pytest.raises(BRDFKitError, match="wo must be unit vectors"):
        model.eval(wi, inf)
    model.eval(wi * (1 + 9e-6 / 2), wo)  # within the tolerance: no error
