"""Oren & Nayar's rough diffuse reflector (the class docstring has the formulas)."""

from __future__ import annotations

import numpy as np

from brdfkit.models import pieces
from brdfkit.models.base import BRDFModel
from brdfkit.models.registry import register
from brdfkit.params import ParameterSpec


def cos_azimuth_difference(wi, wo):
    """cos(φo - φi) from the directions' tangent-plane parts (0 where undefined)."""
    pi_, po = wi[..., :2], wo[..., :2]
    norm = np.sqrt(np.sum(pi_ * pi_, -1) * np.sum(po * po, -1))
    c = np.sum(pi_ * po, -1) / np.where(norm > 0, norm, 1.0)
    return np.where(norm > 0, np.clip(c, -1.0, 1.0), 0.0)


@register
class OrenNayar(BRDFModel):
    """Oren & Nayar's rough diffuse reflector (V-cavities with Gaussian slopes).

    A surface of Lambertian V-cavity facets of albedo ρ whose slope angles are Gaussian
    [1]_: the paper's ``full`` approximation, with interreflection, or its ``qualitative``
    model.

    Notes
    -----
    With α = max(θi, θo), β = min(θi, θo), Δ = φo - φi, s = σ² (σ the standard deviation of
    the facet slope angle, in radians) and ρ the facet albedo, the ``full`` model (the
    paper's direct term L1 with C1, C2, C3 plus the interreflection term L2, divided by
    E0 cos θi) is

        C1 = 1 - 0.5 s/(s+0.33)
        C2 = 0.45 s/(s+0.09) sin α                    if cos Δ ≥ 0
             0.45 s/(s+0.09) (sin α - (2β/π)³)        otherwise
        C3 = 0.125 s/(s+0.09) (4αβ/π²)²
        f  = ρ/π [C1 + cos Δ C2 tan β + (1 - |cos Δ|) C3 tan((α+β)/2)]
           + 0.17 ρ²/π s/(s+0.13) [1 - cos Δ (2β/π)²],

    and the ``qualitative`` model (the paper's simplified form) is

        f = ρ/π [A + B max(0, cos Δ) sin α tan β],  A = 1 - 0.5 s/(s+0.33),
        B = 0.45 s/(s+0.09).

    cos Δ is taken as 0 where either direction is the normal (β = 0 there, so every term
    it multiplies vanishes). Near forward grazing (cos Δ = -1, α, β → 90°) cos Δ C2 tan β
    tends to -0.45 s/(s+0.09) (6/π), which outweighs C1 for σ ≳ 0.65 rad (small ρ) and
    drives the full model below 0, an artefact of the approximation; the full form is
    therefore clamped at 0. Both reduce to Lambert (ρ/π) at σ = 0, and both are symmetric
    in the two directions.

    The model is a fit to a V-cavity model, and its directional albedo is not bounded by ρ:
    tan β and tan((α+β)/2) grow without bound as both directions approach grazing.
    """

    name = "oren-nayar"
    family = "physically based"
    has_diffuse = True
    diffuse_parameter = "albedo"
    diffuse_only = True
    title = "Oren-Nayar"
    reference = ("M. Oren & S. K. Nayar, 1994, Generalization of Lambert's Reflectance Model, "
                 "SIGGRAPH '94")
    doi = "10.1145/192161.192213"
    reciprocal = True
    energy_conserving = False
    energy_note = "not in general: the albedo can exceed the facet albedo for large sigma"
    normalization = "the paper's (f = L / (E0 cos theta_i)), as implemented"
    parameter_specs = (
        ParameterSpec("albedo", 0.5, (0.0, 1.0), spectral=True, doc="facet albedo rho"),
        ParameterSpec("sigma", 0.3, (0.0, np.pi / 2), unit="rad",
                      doc="standard deviation of the facet slope angle"),
        ParameterSpec("form", "full", choices=("full", "qualitative"),
                      doc="full model with interreflection, or the qualitative model"),
    )

    def _eval(self, wi, wo, bands, p):
        rho, s = p["albedo"], p["sigma"] ** 2
        ti = np.arccos(np.clip(wi[..., 2], -1.0, 1.0))
        to = np.arccos(np.clip(wo[..., 2], -1.0, 1.0))
        alpha, beta = np.maximum(ti, to), np.minimum(ti, to)
        cd = cos_azimuth_difference(wi, wo)
        b0 = 0.45 * s / (s + 0.09)
        if p["form"] == "qualitative":
            a = 1 - 0.5 * s / (s + 0.33)
            g = a + b0 * np.maximum(cd, 0.0) * np.sin(alpha) * np.tan(beta)
            return rho / np.pi * g[..., None]
        c1 = 1 - 0.5 * s / (s + 0.33)
        c2 = b0 * np.where(cd >= 0, np.sin(alpha), np.sin(alpha) - (2 * beta / np.pi) ** 3)
        c3 = 0.125 * s / (s + 0.09) * (4 * alpha * beta / np.pi ** 2) ** 2
        direct = c1 + cd * c2 * np.tan(beta) + (1 - np.abs(cd)) * c3 * np.tan((alpha + beta) / 2)
        inter = 0.17 * s / (s + 0.13) * (1 - cd * (2 * beta / np.pi) ** 2)
        f = rho / np.pi * direct[..., None] + (rho ** 2 / np.pi) * inter[..., None]
        return np.maximum(f, 0.0)

    def export_pieces(self):
        return [pieces.diffuse(self._rgb_values()["albedo"], False,
                               "Oren-Nayar as Lambertian with its albedo (approximate)")]
