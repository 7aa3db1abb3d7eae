"""The Blinn-Phong BRDF and its two lobe normalizations (the class docstring has the formulas)."""

from __future__ import annotations

import numpy as np

from brdfkit.geometry.vectors import half_vector, spherical_to_cartesian
from brdfkit.models import kernels, pieces
from brdfkit.models.base import BRDFModel
from brdfkit.models.lobes import HalfVectorSampling, mean_weights
from brdfkit.models.registry import REGISTRY, register
from brdfkit.params import ParameterSpec


def blinn_ndf(cos_h, n):
    """The normalized Blinn NDF D(h) = (n+2)/(2π) cos^n θh (0 below the horizon)."""
    return (n + 2) / (2 * np.pi) * np.maximum(cos_h, 0.0) ** n


def normal_lobe_integral(n):
    """∫ (N·H)^n cos θi dωi at normal incidence: 8π (2^{-n/2} + n) / ((n+2)(n+4))."""
    return 8 * np.pi * (2.0 ** (-n / 2) + n) / ((n + 2) * (n + 4))


def lobe_scale(n, normalization: str):
    """c(n) of the :class:`BlinnPhong` docstring."""
    if normalization == "ngan":
        return (n + 2) / (2 * np.pi)
    return 1.0 / normal_lobe_integral(n)


def _ngan_blinn_phong(a, b, p, bbm_literal):
    """``NganBlinnPhong(albedo=B, sharpness=S)`` with Lambertian A: kd = A, ks = B, n = S,
    normalization = ngan, f_s = B (S+2)/(2π) (N·H)^S (the paper). bbm's code aliases it to
    its Phong lobe B (S+2)/(2π) (R·V)^S: with ``bbm_literal`` that reading,
    ``modified-phong`` with ks = B, n = S."""
    if bbm_literal:
        return REGISTRY["modified-phong"]({"kd": a, "ks": b, "n": p["sharpness"]})
    return BlinnPhong({"kd": a, "ks": b, "n": p["sharpness"], "normalization": "ngan"})


@register
class BlinnPhong(HalfVectorSampling, BRDFModel):
    """The Blinn-Phong BRDF: a Lambert term plus a half-vector cosine lobe.

    Blinn's change to Phong's model [1]_ (Computer Graphics 11(2)): Phong's (R·V)^n replaced
    by (N·H)^n, H = (L+V)/|L+V|, as a BRDF with one of two published lobe normalizations.

    Notes
    -----
    As implemented,

        f = kd / π + ks c(n) max(0, N·H)^n,

    with the lobe scale c(n) chosen by the categorical ``normalization``:

    - ``giesen`` (default): c(n) = (n+2)(n+4) / (8π (2^{-n/2} + n)), so that the lobe's
      directional albedo at normal incidence is exactly ks (F. Giesen, 2009, "Derivation of
      Phong and Blinn-Phong BRDF normalization factors": ∫ cos^n(θ/2) cos θ dω = 8π
      (2^{-n/2} + n) / ((n+2)(n+4))). Away from normal incidence the albedo is lower
      (quadrature in the tests).
    - ``ngan``: c(n) = (n+2)/(2π), i.e. f_s = ks D(h) with the normalized NDF D(h) =
      (n+2)/(2π) cos^n θh (∫ D cos θh dω = 1). This is Ngan, Durand & Matusik 2005,
      "Experimental Analysis of BRDF Models" (EGSR): a fit line
      ``Aggregate(Lambertian(albedo=A), NganBlinnPhong(albedo=B, sharpness=S))`` maps
      exactly to kd = A, ks = B, n = S, normalization = ngan. Its lobe albedo at normal
      incidence is 4 (2^{-n/2} + n)/(n+4) ks ≈ 4 ks. (The bbm source aliases NganBlinnPhong
      to its R·V Phong lobe; we follow the paper's half-vector lobe: the published sharpness
      values are about 4 times the Lafortune (R·V) exponents fitted to the same materials,
      as a half-angle lobe needs.)

    Either normalization maps exactly onto the other: ks_giesen = ks_ngan (n+2) /
    (2π c_giesen(n)). H and N·H are symmetric in L and V.

    Sampling: h with density (n+1)/(2π) cos^n θh, wi = 2 (wo·h) h - wo, mixed with
    cosine-weighted sampling by kd : ks × (lobe albedo at normal incidence).
    """

    name = "blinn-phong"
    published_fits = {"NganBlinnPhong": _ngan_blinn_phong}
    has_diffuse = True
    diffuse_parameter = "kd"
    title = "Blinn-Phong"
    reference = ("J. F. Blinn, 1977, Models of Light Reflection for Computer Synthesized "
                 "Pictures, SIGGRAPH '77")
    doi = "10.1145/563858.563893"
    reciprocal = True
    energy_conserving = True
    energy_note = ("giesen: for kd + ks <= 1 (lobe albedo ks at normal incidence, less "
                   "elsewhere); ngan: for kd + 4 ks <= 1")
    normalization = ("Blinn 1977 gave no normalization; implemented f = kd/pi + ks c(n) (N.H)^n "
                     "with c = (n+2)(n+4)/(8 pi (2^(-n/2)+n)) (giesen, default) or (n+2)/(2 pi) "
                     "(ngan, Ngan et al. 2005)")
    parameter_specs = (
        ParameterSpec("kd", 0.3, (0.0, 1.0), spectral=True, doc="diffuse albedo"),
        ParameterSpec("ks", 0.5, (0.0, np.inf), spectral=True,
                      doc="specular scale (albedo at normal incidence for giesen)"),
        ParameterSpec("n", 50.0, (0.01, 1e6), log=True, doc="specular exponent"),
        ParameterSpec("normalization", "giesen", choices=("giesen", "ngan"),
                      doc="lobe normalization c(n)"),
    )

    def _eval(self, wi, wo, bands, p):
        """kd/π + ks c(n) max(0, N·H)^n, the reference form of :meth:`_eval_compiled`."""
        n = p["n"]
        cos_h = np.minimum(half_vector(wi, wo)[..., 2], 1.0)
        lobe = np.where(cos_h > 0, np.maximum(cos_h, 0.0) ** n, 0.0)[..., None]
        ks = np.asarray(p["ks"] * lobe_scale(n, p["normalization"]))
        return np.asarray(p["kd"]) / np.pi + np.where(lobe > 0, ks * lobe, 0.0)

    def _eval_compiled(self, wi, wo, bands, p):
        n = p["n"]
        return kernels.blinn_phong(wi, wo, p["kd"] / np.pi,
                                   p["ks"] * lobe_scale(n, p["normalization"]), n, len(bands))

    def _weights(self):
        kd, ks = mean_weights(self.params, "kd", "ks")
        n = self.params["n"]
        return kd, ks * lobe_scale(n, self.params["normalization"]) * normal_lobe_integral(n)

    def _sample_h(self, u):
        cos_h = u[..., 1] ** (1.0 / (self.params["n"] + 1.0))
        return spherical_to_cartesian(np.arccos(cos_h), 2 * np.pi * u[..., 0])

    def _pdf_h(self, h):
        n = self.params["n"]
        return (n + 1) / (2 * np.pi) * np.maximum(h[..., 2], 0.0) ** n

    def export_pieces(self):
        p = self._rgb_values()
        return pieces.phong_like(self.name, p["kd"], p["ks"], p["n"])
