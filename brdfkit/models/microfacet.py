"""The generic microfacet BRDF, and the machinery the named microfacet models share.

B. Walter, S. R. Marschner, H. Li, K. E. Torrance, 2007, "Microfacet Models
for Refraction through Rough Surfaces", EGSR, Eq. 20 (reflection):

    f(wi, wo) = ks F(wi·h) D(h) G(wi, wo, h) / (4 |n·wi| |n·wo|),   h = (wi + wo)/|wi + wo|,

with D normalized, ∫ D(h) (n·h) dω_h = 1, so that with F = 1 and G = 1 the
lobe reflects all light (the physical normalization; ks = 1 is the physical
model, ks is a spectral scale for fitting). The pieces come from
:mod:`brdfkit.terms`, picked by the categorical parameters:

- ``distribution``: beckmann, ggx (anisotropic: alpha_u along the tangent x,
  alpha_v along the bitangent y), blinn, gaussian (isotropic only: alpha_u
  must equal alpha_v, else evaluation is an error);
- ``masking``: v-cavity, smith (separable), smith-correlated;
- ``beckmann_g1``: the Beckmann Λ, exact (erf) or walter2007 (rational fit,
  Mitsuba 3's); also used by blinn and gaussian, which borrow Beckmann's Λ;
- ``fresnel``: schlick (``f0``), dielectric (real ``eta``), conductor
  (``eta`` + i ``k``), none (F = 1).

``alpha`` is an alias that sets alpha_u and alpha_v together (``-p alpha=0.2``;
in a sum ``ggx.alpha`` or bare ``alpha``). ``eta`` may be a material name
(``-p eta=Au``): the conductor Fresnel then uses that material's complex index
n + ik from :func:`brdfkit.spectral.optical.complex_ior_on` (on RGB bands the
Mitsuba 3 projection of n and k), and ``k`` must stay 0; with ``fresnel=
dielectric`` a material's real part n is used. ``f0`` as a material name is
that material's normal-incidence reflectance (the Spectrum convention).

Reciprocal: F is evaluated at wi·h = wo·h and every G is symmetric. Energy:
with F ≤ 1 and ks ≤ 1 the albedo stays ≤ 1 for beckmann and ggx under every
masking and for every D under v-cavity (the tests measure it; multiple
scattering is ignored, so rough surfaces lose energy). Blinn and gaussian
have no Smith Λ of their own and borrow Beckmann's: with smith or
smith-correlated their albedo exceeds 1 at grazing incidence for α ≳ 0.3
(measured: blinn α = 1 smith 1.30 at 89°, gaussian α = 1 smith-correlated
1.04 at 89°).

Sampling: h from the distribution's sampler (visible normals for beckmann and
ggx, Heitz & d'Eon 2014; D(h)(n·h) for blinn and gaussian), wi = 2 (wo·h) h -
wo, p(wi) = p(h) / (4 |wo·h|) (Walter 2007 Eq. 14). A model whose sampled wi
falls below the horizon keeps its density there (f = 0).
"""

from __future__ import annotations

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.geometry.vectors import reflect
from brdfkit.models import kernels
from brdfkit.models.base import BRDFModel
from brdfkit.models.lobes import half_vector_jacobian, upper_half_vector
from brdfkit.models.registry import register
from brdfkit.params import ParameterSpec
from brdfkit.spectral.optical import complex_ior_on
from brdfkit.spectral.quantity import Spectrum
from brdfkit.terms import distribution
from brdfkit.terms.fresnel import conductor_index, dielectric_index

FRESNEL = ("schlick", "dielectric", "conductor", "none")


def roughness_specs(default: float = 0.2) -> tuple[ParameterSpec, ...]:
    return (
        ParameterSpec("alpha_u", default, (1e-3, 1.0), log=True,
                      doc="roughness along the tangent x (alias alpha sets both)"),
        ParameterSpec("alpha_v", default, (1e-3, 1.0), log=True,
                      doc="roughness along the bitangent y"),
    )


KS = ParameterSpec("ks", 1.0, (0.0, 100.0), spectral=True,
                   doc="spectral scale of the lobe (1 = the physical model)")
ETA = ParameterSpec("eta", 1.5, (1e-3, 20.0), spectral=True,
                    doc="index of refraction n (real part), or a material name for n + ik")
K = ParameterSpec("k", 0.0, (0.0, 50.0), spectral=True, material_allowed=False,
                  doc="extinction coefficient k (conductor Fresnel)")
F0 = ParameterSpec("f0", 0.04, (0.0, 1.0), spectral=True,
                   doc="normal-incidence reflectance (Schlick Fresnel)")


class MicrofacetModel(BRDFModel):
    """Shared evaluation and sampling; subclasses fix pieces through :meth:`_config`."""

    compiled_eval = True
    aliases = {"alpha": ("alpha_u", "alpha_v")}

    def _config(self, p) -> tuple[str, str, str, str]:
        """(distribution, masking, fresnel, beckmann_g1) for parameter values ``p``."""
        return p["distribution"], p["masking"], p["fresnel"], p["beckmann_g1"]

    def _distribution(self, p):
        name, _, _, g1 = self._config(p)
        return distribution(name, *self._alphas(p), g1=g1)

    def _alphas(self, p) -> tuple[float, float]:
        return p["alpha_u"], p["alpha_v"]

    def _resolve(self, raw, bands):
        eta = raw.get("eta")
        material = eta.material if isinstance(eta, Spectrum) and eta.is_material else None
        p = super()._resolve(raw, bands)
        if material is not None:
            if np.any(p["k"] != 0):
                raise BRDFKitError(f"eta={material} gives n + ik of that material; leave k at 0")
            nk = complex_ior_on(material, bands)
            p["eta"], p["k"] = nk.real, nk.imag
        return p

    def _fresnel_inputs(self, kind, p):
        """The (checked) Fresnel inputs the kernel reads for ``kind``."""
        if kind == "schlick":
            return p["f0"], 0.0
        if kind == "dielectric":
            return dielectric_index(p["eta"]), 0.0
        if kind == "conductor":
            return conductor_index(p["eta"], p["k"])
        return 0.0, 0.0

    def _eval(self, wi, wo, bands, p):
        d = self._distribution(p)
        _, g_name, f_name, _ = self._config(p)
        fa, fb = self._fresnel_inputs(f_name, p)
        return kernels.microfacet(wi, wo, d, g_name, f_name, p["ks"], fa, fb, len(bands))

    # sampling ---------------------------------------------------------------
    def _current(self) -> dict:
        return dict(self.params.items())

    def sample(self, wo, u):
        wo = np.asarray(wo, dtype=np.float64)
        h = self._distribution(self._current()).sample(wo, u)
        wi = reflect(wo, h)
        return wi, self.pdf(wi, wo)

    def pdf(self, wi, wo):
        wi, wo = np.asarray(wi, dtype=np.float64), np.asarray(wo, dtype=np.float64)
        h = upper_half_vector(wi, wo)
        with np.errstate(all="ignore"):
            p = self._distribution(self._current()).pdf(wo, h) * half_vector_jacobian(wi, wo, h)
        return np.where(np.isfinite(p) & (h[..., 2] > 0), p, 0.0)


@register
class Microfacet(MicrofacetModel):
    name = "microfacet"
    title = "Microfacet (configurable D, G, F)"
    reference = ("B. Walter, S. R. Marschner, H. Li, K. E. Torrance, 2007, Microfacet Models for "
                 "Refraction through Rough Surfaces, EGSR")
    energy_note = ("for ks F <= 1 with beckmann or ggx (any masking) or v-cavity (any D); "
                   "blinn and gaussian with a Smith masking borrow Beckmann's Lambda and exceed "
                   "1 at grazing incidence (blinn alpha 1, smith: 1.30 at 89 deg); the energy "
                   "of multiple scattering is lost")
    normalization = ("physical: f = ks F D G / (4 cos_i cos_o) with D normalized, "
                     "int D (n.h) dw = 1 (Walter et al. 2007 Eq. 20)")
    parameter_specs = (
        ParameterSpec("distribution", "ggx", choices=("beckmann", "ggx", "blinn", "gaussian"),
                      doc="microfacet normal distribution D"),
        ParameterSpec("masking", "smith", choices=("v-cavity", "smith", "smith-correlated"),
                      doc="shadowing-masking G"),
        ParameterSpec("fresnel", "schlick", choices=FRESNEL, doc="Fresnel term F"),
        ParameterSpec("beckmann_g1", "exact", choices=("exact", "walter2007"),
                      doc="Beckmann Smith Lambda: exact erf form or Walter 2007's rational fit"),
        *roughness_specs(),
        ETA, K, F0, KS,
    )
