"""The compiled kernels of issue 14's models (low-smooth, low-microfacet, retro-beckmann,
retro-blinn, disney, bagher-sgd) against their readable numpy forms (``BRDFKIT_KERNELS=0``,
the reference) over every option and per-band parameters, in float64 (rtol 1e-10) and
float32 (within 1e-4 of float64 on the same directions), and the unit-length check that
each kernel does in its own pass."""

import numpy as np
import pytest

from brdfkit import make_model
from brdfkit.errors import BRDFKitError

RTOL = 1e-10
ATOL = 1e-300
"""Subnormal values (a lobe's far tail) carry fewer digits than RTOL: absolute there."""


def pairs(n=2000, seed=9):
    """Random pairs (a quarter both above the horizon) and pairs near the mirror and the
    retro-reflection directions, where the lobes are."""
    rng = np.random.default_rng(seed)

    def unit(v):
        return v / np.linalg.norm(v, axis=-1, keepdims=True)

    wi = unit(rng.normal(size=(3 * n, 3)))
    wo = unit(rng.normal(size=(3 * n, 3)))
    up = np.abs(wi[n:]) * [1, 1, 1]
    wi[n:, 2] = up[:, 2] + 0.02
    wi = unit(wi)
    wo[n:2 * n] = unit(wi[n:2 * n] * [-1, -1, 1] + rng.normal(0, 0.05, (n, 3)))
    wo[2 * n:] = unit(wi[2 * n:] + rng.normal(0, 0.05, (n, 3)))
    return wi, wo


def both_ways(model, wi, wo, bands, monkeypatch):
    compiled = model.eval(wi, wo, bands)
    monkeypatch.setenv("BRDFKIT_KERNELS", "0")
    readable = model.eval(wi, wo, bands)
    monkeypatch.delenv("BRDFKIT_KERNELS")
    return compiled, readable


CASES = [
    ("low-smooth", {}), ("low-smooth", {"b": 0.5, "c": 0.3, "eta": 1.2, "ks": [1, 0.5, 0.2]}),
    ("low-smooth", {"b": 3e4, "c": 2.0, "eta": 3.0}),
    ("low-smooth", {"b": 30.0, "c": 1.37, "eta": 1.05}),
    ("low-microfacet", {}), ("low-microfacet", {"b": 0.5, "c": 0.3, "eta": 1.2}),
    ("low-microfacet", {"b": 5e4, "c": 1.4, "eta": 2.5, "ks": [1, 0.5, 0.2]}),
    ("low-microfacet", {"b": 300.0, "c": 3.0}),
    ("retro-beckmann", {}), ("retro-beckmann", {"alpha": 0.5, "cos_power": 2.0}),
    ("retro-beckmann", {"alpha": 0.02, "cos_power": 1.37, "ks": [1, 0.5, 0.2]}),
    ("retro-blinn", {}),  # n/2 = 100: repeated squaring in float64
    ("retro-blinn", {"n": 37.3, "cos_power": 0.5}),  # pow
    ("retro-blinn", {"n": 1e5, "cos_power": 3.0}),  # the exp-log1p form
    ("retro-blinn", {"n": 2.0, "ks": [1, 0.5, 0.2]}),
    ("disney", {}),
    ("disney", {"masking": "smith", "fresnel": "dielectric", "luminance": "rec709",
                "base_color": [0.8, 0.3, 0.1], "metallic": 0.3, "subsurface": 0.6,
                "specular": 1.3, "specular_tint": 0.4, "roughness": 0.3, "anisotropic": 0.7,
                "sheen": 0.5, "sheen_tint": 0.2, "clearcoat": 0.8, "clearcoat_gloss": 0.4}),
    ("disney", {"masking": "remapped", "fresnel": "dielectric", "specular": 0.0,
                "base_color": [0.2, 0.5, 0.9], "roughness": 1.0, "clearcoat": 1.0,
                "clearcoat_gloss": 0.5}),  # (gloss 1: 1 - cos²θh (1 - α²) loses float32)
    ("disney", {"fresnel": "schlick", "metallic": 1.0, "anisotropic": 1.0,
                "roughness": 0.1, "subsurface": 1.0}),
    ("bagher-sgd", {}),
    ("bagher-sgd", {"ks": [1, 0.5, 0.2], "alpha": [0.01, 0.05, 0.3], "p": [0.5, 0.0, 1.3],
                    "f0": [0.05, 0.5, 2.0], "f1": [0.0, -0.3, 0.4],
                    "Lambda": [3.0, 0.5, 30.0], "c": [1e-7, 1e-3, 2.0], "k": [40.0, 5.0, 1.5],
                    "theta0": [0.2, -0.3, 1.0]}),
    ("bagher-sgd", {"alpha": 1e-4, "p": 2.5, "f0": 0.9, "Lambda": 1e3, "c": 1e-2,
                    "k": 3.0, "theta0": 0.0}),
    ("bagher-sgd", {"alpha": [0.3, 0.3, 0.02], "p": [0.7, 0.7, 0.7], "c": [1e-9, 1e-9, 1e3]}),
]
IDS = [f"{name}-{i}" for i, (name, _) in enumerate(CASES)]


@pytest.mark.parametrize("name,params", CASES, ids=IDS)
@pytest.mark.parametrize("bands", ["rgb", "400:700:20"])
def test_kernel_is_the_readable_form(name, params, bands, monkeypatch):
    model = make_model(name, params)
    assert model.compiled_eval
    wi, wo = pairs()
    compiled, readable = both_ways(model, wi, wo, bands, monkeypatch)
    assert compiled.dtype == readable.dtype == np.float64
    assert compiled.shape == readable.shape
    assert np.count_nonzero(readable > 0) > 500
    np.testing.assert_allclose(compiled, readable, rtol=RTOL, atol=ATOL)


@pytest.mark.parametrize("name,params", CASES, ids=IDS)
def test_float32_close_to_float64(name, params):
    wi, wo = pairs(seed=4)
    single_in = wi.astype(np.float32), wo.astype(np.float32)
    model = make_model(name, params)
    single = model.eval(*single_in)
    double = model.eval(*(w.astype(np.float64) for w in single_in))
    assert single.dtype == np.float32
    np.testing.assert_allclose(single, double, rtol=1e-4, atol=1e-6 * np.abs(double).max())
    below = (single_in[0][:, 2] <= 0) | (single_in[1][:, 2] <= 0)
    assert np.all(single[below] == 0)


def test_bagher_equal_bands_are_computed_once_and_agree():
    """Bands with equal parameters share one D, G1 and F (the kernel's tables); the result
    is the same as for distinct tables band by band."""
    wi, wo = pairs(500)
    grey = make_model("bagher-sgd", {"ks": [1.0, 0.5, 0.25]})
    one = make_model("bagher-sgd").eval(wi, wo)
    np.testing.assert_allclose(grey.eval(wi, wo), one * [1.0, 0.5, 0.25], rtol=1e-15,
                               atol=ATOL)


@pytest.mark.parametrize("name", ["low-smooth", "low-microfacet", "retro-beckmann",
                                  "retro-blinn", "disney", "bagher-sgd"])
@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_kernel_refuses_directions_that_are_not_unit(name, dtype):
    wi, wo = (w.astype(dtype) for w in pairs(1000))
    model = make_model(name)
    long = wi.copy()
    long[1234] *= 1.001
    with pytest.raises(BRDFKitError, match=r"wi must be unit vectors: wi\[1234\]"):
        model.eval(long, wo)
    nan = wo.copy()
    nan[7, 0] = np.nan
    with pytest.raises(BRDFKitError, match=r"wo must be unit vectors: wo\[7\]"):
        model.eval(wi, nan)
