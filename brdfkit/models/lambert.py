"""Lambert's perfectly diffuse reflector (the class docstring has the formula)."""

from __future__ import annotations

import numpy as np

from brdfkit.models import pieces
from brdfkit.models.base import BRDFModel
from brdfkit.models.registry import register
from brdfkit.params import ParameterSpec


@register
class Lambert(BRDFModel):
    """Lambert's perfectly diffuse reflector.

    The same radiance in every direction whatever the incidence: the diffuse term that the
    specular lobes are paired with (``lambert+cook-torrance``).

    Notes
    -----
    As implemented, f = ρ / π with ρ the ``albedo``, so the directional albedo ∫ f cos θ dω
    is ρ at every incidence.
    """

    name = "lambert"
    family = "physically based"
    has_diffuse = True
    diffuse_parameter = "albedo"
    diffuse_only = True
    title = "Lambert"
    reference = "J. H. Lambert, 1760, Photometria, sive de mensura et gradibus luminis"
    energy_note = "for albedo <= 1"
    normalization = "f = albedo / pi (directional albedo = albedo)"
    parameter_specs = (
        ParameterSpec("albedo", 0.5, (0.0, 1.0), spectral=True,
                      doc="diffuse reflectance (directional albedo)"),
    )

    def _eval(self, wi, wo, bands, p):
        shape = np.broadcast_shapes(wi.shape[:-1], wo.shape[:-1])
        return np.broadcast_to(p["albedo"] / np.pi, (*shape, len(bands)))

    def export_pieces(self):
        return [pieces.diffuse(self._rgb_values()["albedo"], True, "exact")]
