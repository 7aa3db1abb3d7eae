"""The optimizer's albedo constraint (brdfkit.fitting.constraints)."""

import numpy as np
import pytest

from brdfkit.fitting import constraints
from brdfkit.models.registry import make_model, model_names


def _albedo(model, nodes):
    wi, wo, weight, starts = nodes
    return np.add.reduceat(weight[:, None] * model.eval(wi, wo), starts, axis=0)


@pytest.mark.parametrize("name", model_names())
def test_the_mirrored_nodes_give_the_albedo_of_all_nodes(name):
    """Half the nodes (one side of the plane of incidence, weighted twice) give an isotropic
    model's albedo as the whole quadrature does, at every constrained incidence, at φi = 0
    and 90° (a sum of it with an anisotropic term is constrained at both)."""
    model = make_model(name)
    phis = (0.0, 90.0)
    full = constraints._nodes(constraints.THETA_DEG, phis, constraints.NODES, False)
    half = constraints._nodes(constraints.THETA_DEG, phis, constraints.NODES, True)
    assert 2 * len(half[1]) == len(full[1])
    np.testing.assert_allclose(_albedo(model, half), _albedo(model, full), rtol=1e-12,
                               atol=1e-300)


def _anisotropic(model):
    """``model`` with each isotropic tie's parameter moved off the value the tie gives."""
    for name, expr in model.isotropic_ties.items():
        lo, hi = model.params.parameter(name).spec.bounds
        value = 0.6 if expr.strip() == "0" else float(np.mean(model.params[expr])) * 0.4
        model.params[name] = float(np.clip(value, lo, hi))
    return model


@pytest.mark.parametrize("name", [n for n in model_names() if make_model(n).isotropic_ties])
def test_the_mirrored_nodes_give_an_anisotropic_models_albedo(name):
    """Half the nodes give the albedo of a model made anisotropic along its tangent axes,
    at φi = 0 (mirror y → -y) and 90° (x → -x), as the whole quadrature does."""
    model = _anisotropic(make_model(name))
    phis = (0.0, 90.0)
    full = constraints._nodes(constraints.THETA_DEG, phis, constraints.NODES, False)
    half = constraints._nodes(constraints.THETA_DEG, phis, constraints.NODES, True)
    assert 2 * len(half[1]) == len(full[1])
    a_full, a_half = _albedo(model, full), _albedo(model, half)
    assert not np.allclose(a_full[2::2], a_full[3::2], rtol=1e-3)  # anisotropic indeed
    np.testing.assert_allclose(a_half, a_full, rtol=1e-11, atol=1e-300)


def test_an_anisotropic_fit_keeps_both_azimuths():
    """Where the fit may make the model anisotropic the constraint is imposed at φi = 0 and
    90°, on half the nodes of each."""
    iso, aniso = constraints.AlbedoQuadrature(False), constraints.AlbedoQuadrature(True)
    assert aniso.n == 2 * iso.n
