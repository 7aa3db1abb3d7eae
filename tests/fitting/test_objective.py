"""The objective's fast paths against independent numbers: its values and loss against the
model evaluated directly and a weighted least squares solved here, its gradient against a
closed form (Blinn-Phong's exponent) and against central differences of the loss itself."""

import numpy as np
import pytest
from fit_tables import noisy_table

from brdfkit.fitting.constraints import AlbedoQuadrature
from brdfkit.fitting.data import FitData
from brdfkit.fitting.driver import per_band_params
from brdfkit.fitting.losses import get_loss
from brdfkit.fitting.objective import Objective
from brdfkit.fitting.setup import prepare
from brdfkit.models import make_model


def _objective(truth, fitted, loss="ngan", constrained=False, n=300):
    table = noisy_table(make_model(*truth), n=n, seed=3)
    model, _, physical = prepare(make_model(fitted), table)
    data = FitData.from_table(table)
    params = per_band_params(model.params, data.bands)
    q = AlbedoQuadrature(False) if constrained and physical else None
    obj = Objective(model, params, get_loss(loss, data.r, data.w_hat), data, constraint=q)
    return obj, model, data


def _loss_by_hand(model, params, data, loss):
    """L = K Σ ŵ Σ_c g², with the model evaluated directly (no objective involved)."""
    f = model.eval(data.wi, data.wo, data.bands, params=params)
    g = loss.residuals(f, data.r, data.cos_i, data.cos_o)
    return float(np.einsum("s,sc,sc,c->", data.w_hat, g, g, loss.channel_weights(data.channels)))


CASES = [(("lambert+cook-torrance", {"albedo": "0.1,0.2,0.3", "m": 0.3, "eta": 1.6}),
          "lambert+cook-torrance"),
         (("blinn-phong", {"kd": "0.2,0.3,0.4", "ks": "0.3,0.3,0.2", "n": 40.0}),
          "blinn-phong"),
         (("lambert+ggx", {"albedo": 0.2, "alpha": 0.2}), "lambert+ggx")]


@pytest.mark.parametrize("truth,fitted", CASES)
def test_values_and_loss_match_the_model_evaluated_directly(truth, fitted):
    obj, model, data = _objective(truth, fitted)
    z = obj.x0[obj.nl_index] + 0.1
    value = obj(z, data)  # the loss from the normal equations
    x, f = obj.full_vector(z, data)
    params = obj.params.from_vector(x)
    direct = model.eval(data.wi, data.wo, data.bands, params=params)
    np.testing.assert_allclose(f, direct, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(obj.eval(x, data), direct, rtol=1e-12, atol=1e-15)
    assert value == pytest.approx(_loss_by_hand(model, params, data, obj.loss), rel=1e-10)
    obj(z + 0.05, data)  # another point, then back: the kept values must not leak
    assert obj(z, data) == pytest.approx(value, rel=1e-12)


def test_linear_entries_are_the_weighted_least_squares_solution():
    """Blinn-Phong's kd, ks per band at a fixed n: numpy's lstsq on √W [1/π, c(n) cos^n]."""
    obj, model, data = _objective(*CASES[1], loss="l2")
    z = np.array([np.log(25.0)])
    x, _ = obj.full_vector(z, data)
    p = obj.params.from_vector(x)
    n = 25.0
    h = data.wi + data.wo
    cos_h = h[:, 2] / np.linalg.norm(h, axis=-1)
    c = (n + 2) * (n + 4) / (8 * np.pi * (2 ** (-n / 2) + n))  # giesen, the default
    a = np.stack([np.full(data.n, 1 / np.pi), c * cos_h**n], -1) * np.sqrt(data.w_hat)[:, None]
    for band in range(3):
        coef = np.linalg.lstsq(a, data.r[:, band] * np.sqrt(data.w_hat), rcond=None)[0]
        assert p["kd"].values[band] == pytest.approx(coef[0], rel=1e-7)
        assert p["ks"].values[band] == pytest.approx(coef[1], rel=1e-7)


def test_gradient_matches_the_closed_form_of_blinn_phong():
    """f = kd/π + ks (n+2)/(2π) cos^n θh (ngan normalization), z = ln n: ∂f/∂z = ks n
    [cos^n + (n+2) cos^n ln cos] / (2π); ∂L/∂z = 2 K Σ ŵ (f − r) ∂f/∂z at the solved kd,
    ks (loss l2, K = 1/3)."""
    table = noisy_table(make_model("blinn-phong", {"kd": "0.2,0.3,0.4", "ks": "0.3,0.3,0.2",
                                                   "n": 40.0, "normalization": "ngan"}),
                        n=300, seed=4)
    model = make_model("blinn-phong", {"normalization": "ngan"})
    data = FitData.from_table(table)
    params = per_band_params(model.params, data.bands)
    obj = Objective(model, params, get_loss("l2"), data)
    for n in (10.0, 30.0, 80.0):
        z = np.array([np.log(n)])
        x, f = obj.full_vector(z, data)
        p = obj.params.from_vector(x)
        ks = np.array(p["ks"].values)
        h = data.wi + data.wo
        cos_h = np.minimum(h[:, 2] / np.linalg.norm(h, axis=-1), 1.0)
        dfdz = (ks * n / (2 * np.pi) * (cos_h**n * (1 + (n + 2) * np.log(cos_h)))[:, None])
        expected = 2 / 3 * np.einsum("s,sc,sc->", data.w_hat, f - data.r, dfdz)
        assert obj.gradient(z, data)[0] == pytest.approx(expected, rel=1e-7)


@pytest.mark.parametrize("truth,fitted", CASES)
def test_gradient_matches_central_differences_of_the_loss(truth, fitted):
    """The loss re-solved at each point (linear entries included) against the gradient at
    the solved entries (Danskin's theorem)."""
    obj, _, data = _objective(truth, fitted)
    z = obj.x0[obj.nl_index] + 0.07
    g = obj.gradient(z, data)
    assert g is not None and g.shape == z.shape
    for i in range(len(z)):
        h = 1e-6 * max(1.0, abs(z[i]))
        up, down = z.copy(), z.copy()
        up[i] += h
        down[i] -= h
        fd = (obj(up, data) - obj(down, data)) / (2 * h)
        assert g[i] == pytest.approx(fd, rel=1e-5, abs=1e-9 * max(abs(g).max(), 1e-300))


def test_per_band_entries_are_stepped_together():
    obj, _, data = _objective(*CASES[0])
    obj.gradient(obj.x0[obj.nl_index], data)
    names = [obj.names[i] for i in obj.nl_index]
    groups = [[names[q] for q in grp] for grp in obj._groups]
    assert ["cook-torrance.eta[0]", "cook-torrance.eta[1]", "cook-torrance.eta[2]"] in groups


def test_gradient_where_the_albedo_constraint_binds():
    """A Lambertian table of albedo 0.99 fitted by lambert+ggx: the solved albedo plus the
    lobe's would pass 1, the constraint binds, and the gradient (the Lagrangian's, with the
    solve's multipliers) equals central differences of the constrained loss."""
    obj, _, data = _objective(("lambert", {"albedo": 0.99}), "lambert+ggx", constrained=True)
    z = obj.x0[obj.nl_index]
    obj(z, data)
    assert obj.active
    g = obj.gradient(z, data)
    assert g is not None and np.any(obj.multipliers > 0)
    a = obj._albedo(obj.full_vector(z, data)[0])
    assert a.max() <= obj.constraint.limit + 1e-9
    for i in range(len(z)):
        h = 1e-6 * max(1.0, abs(z[i]))
        up, down = z.copy(), z.copy()
        up[i] += h
        down[i] -= h
        fd = (obj(up, data) - obj(down, data)) / (2 * h)
        assert g[i] == pytest.approx(fd, rel=1e-4, abs=1e-7 * max(abs(g).max(), 1e-300))
