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
    model's albedo as the whole quadrature does, at every constrained incidence."""
    model = make_model(name)
    full = constraints._nodes(constraints.THETA_DEG, (0.0,), constraints.NODES, False)
    half = constraints._nodes(constraints.THETA_DEG, (0.0,), constraints.NODES, True)
    assert 2 * len(half[1]) == len(full[1])
    np.testing.assert_allclose(_albedo(model, half), _albedo(model, full), rtol=1e-12,
                               atol=1e-300)


def test_an_anisotropic_fit_keeps_every_node():
    """Where the fit may make the model anisotropic the constraint keeps all the nodes."""
    iso, aniso = constraints.AlbedoQuadrature(False), constraints.AlbedoQuadrature(True)
    assert aniso.n == 4 * iso.n
