"""Pair formulas (``BRDFModel.pair_formula``, read against an array namespace) against each
model's eval: the traced form Mitsuba runs is the same function as the numpy one."""

import numpy as np
import pytest

from brdfkit.models import make_model
from brdfkit.terms.namespace import NUMPY, components

CASES = [
    ("lambert", {"albedo": [0.2, 0.5, 0.9]}),
    ("ggx", {}),
    ("ggx", {"alpha_u": 0.1, "alpha_v": 0.4, "fresnel": "conductor", "eta": "Au"}),
    ("cook-torrance", {}),
    ("torrance-sparrow", {}),
    ("microfacet", {"distribution": "beckmann", "masking": "smith", "fresnel": "dielectric"}),
    ("microfacet", {"distribution": "blinn", "masking": "v-cavity", "fresnel": "schlick"}),
    ("microfacet", {"distribution": "beckmann", "beckmann_g1": "walter2007",
                    "masking": "smith-correlated"}),
    ("ashikhmin-shirley", {"nu": 10, "nv": 300}),
    ("lambert+ggx", {}),
]


def directions(n, rng):
    v = rng.normal(size=(n, 3))
    v[:, 2] = np.abs(v[:, 2]) + 1e-3
    return v / np.linalg.norm(v, axis=1, keepdims=True)


@pytest.mark.parametrize("bands", ["rgb", "400:700:50"])
@pytest.mark.parametrize(("spec", "params"), CASES)
def test_pair_formula_is_eval(spec, params, bands):
    rng = np.random.default_rng(3)
    wi, wo = directions(3000, rng), directions(3000, rng)
    model = make_model(spec, params)
    expected = model.eval(wi, wo, bands)
    got = model.pair_formula()(NUMPY, components(wi), components(wo), model.resolved(bands))
    np.testing.assert_allclose(np.broadcast_to(got, expected.shape), expected, rtol=1e-11,
                               atol=1e-14 * expected.max())


def test_no_pair_formula_where_none_is_written():
    assert make_model("ward").pair_formula() is None
    assert make_model("lambert+ward").pair_formula() is None
    assert make_model("ggx", {"multiple_scattering": "kulla-conty"}).pair_formula() is None
