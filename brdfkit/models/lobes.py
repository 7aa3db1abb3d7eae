"""Importance sampling shared by the lobe models (no model is defined here).

- Phong lobes about an axis (the mirror direction of ``wo``): cos α = u^{1/(n+1)},
  density (n+1)/(2π) cos^n α over the whole sphere; Lafortune & Willems 1994,
  "Using the modified Phong reflectance model for physically based rendering"
  (report CW197, KU Leuven).
- Half-vector lobes: h drawn on the upper hemisphere with density p_h(h) per
  solid angle, wi = 2 (wo·h) h - wo, so p(wi) = p_h(h) / (4 |wo·h|) with h the
  upper-hemisphere half vector of (wi, wo); Walter 2005, "Notes on the Ward BRDF"
  (Cornell PCG-05-06).
- A diffuse term mixed in by cosine-weighted sampling: the lobe is chosen with
  probability ``fraction`` (the lobe's share of the weights), reusing u[..., 0].

``MirrorLobeSampling`` and ``HalfVectorSampling`` give a model ``sample`` and
``pdf`` from these pieces. Every pdf here is the density of its sampler on the
whole sphere: lobe samples below the horizon keep their density (and get f = 0).
"""

from __future__ import annotations

import numpy as np

from brdfkit.geometry.mixture import mixture_sample
from brdfkit.geometry.quadrature import cosine_hemisphere, cosine_hemisphere_pdf
from brdfkit.geometry.vectors import Frame, dot, half_vector, reflect, spherical_to_cartesian
from brdfkit.models.base import resolve_values
from brdfkit.spectral.bands import Bands


def mean_weights(params, *names) -> list[float]:
    """The RGB mean of each named (spectral or scalar) parameter, for mixture weights."""
    values = resolve_values(params, Bands.rgb())
    return [float(np.mean(values[n])) for n in names]


def lobe_fraction(diffuse_weight: float, lobe_weight: float) -> float:
    """The probability of sampling the lobe: its share of the two weights."""
    total = diffuse_weight + lobe_weight
    return 0.5 if total <= 0 else lobe_weight / total


def phong_lobe_sample(axis, u, n) -> np.ndarray:
    """Directions about unit ``axis`` with density (n+1)/(2π) cos^n α."""
    cos_a = u[..., 1] ** (1.0 / (n + 1.0))
    local = spherical_to_cartesian(np.arccos(np.clip(cos_a, -1.0, 1.0)), 2 * np.pi * u[..., 0])
    return Frame(axis).to_world(local)


def phong_lobe_pdf(axis, wi, n) -> np.ndarray:
    return (n + 1.0) / (2 * np.pi) * np.maximum(dot(axis, wi), 0.0) ** n


def upper_half_vector(wi, wo) -> np.ndarray:
    """The half vector of (wi, wo), flipped onto the upper hemisphere."""
    h = half_vector(wi, wo)
    return np.where(h[..., 2:3] < 0, -h, h)


def half_vector_jacobian(wi, wo, h) -> np.ndarray:
    """dω_h / dω_i = 1 / (4 |wo·h|) (0 where wo·h = 0)."""
    c = np.abs(dot(wo, h))
    return np.where(c > 0, 1.0 / (4.0 * np.where(c > 0, c, 1.0)), 0.0)


def lobe_or_diffuse(wo, u, fraction: float, lobe_sample) -> np.ndarray:
    """wi from the lobe (probability ``fraction``) or cosine-weighted otherwise (a
    :func:`brdfkit.geometry.mixture.mixture_sample` of the two); ``lobe_sample(wo, u)``
    maps uniform numbers to lobe directions."""
    return mixture_sample(wo, u, (fraction, 1.0 - fraction),
                          (lobe_sample, lambda w, v: cosine_hemisphere(v)[0]))


def mixture_pdf(wi, fraction: float, lobe_pdf) -> np.ndarray:
    """(1 - fraction) cos θ/π + fraction p_lobe(wi)."""
    return (1 - fraction) * cosine_hemisphere_pdf(wi) + fraction * lobe_pdf


class MirrorLobeSampling:
    """Mixin for a diffuse term plus a Phong lobe about R(wo) of exponent ``n``.

    The model supplies ``_weights() -> (diffuse, lobe)``: each term's albedo
    scale, whose ratio sets the mixture.
    """

    def _fraction(self) -> float:
        return lobe_fraction(*self._weights())

    def sample(self, wo, u):
        n = self.params["n"]
        wi = lobe_or_diffuse(wo, u, self._fraction(),
                            lambda w, v: phong_lobe_sample(reflect(w), v, n))
        return wi, self.pdf(wi, wo)

    def pdf(self, wi, wo):
        wi, wo = np.asarray(wi, dtype=np.float64), np.asarray(wo, dtype=np.float64)
        lobe = phong_lobe_pdf(reflect(wo), wi, self.params["n"])
        return mixture_pdf(wi, self._fraction(), lobe)


class HalfVectorSampling:
    """Mixin for a diffuse term plus a half-vector lobe.

    The model supplies ``_weights() -> (diffuse, lobe)``, ``_sample_h(u)``
    (upper-hemisphere half vectors) and ``_pdf_h(h)`` (their density per
    solid angle).
    """

    def _fraction(self) -> float:
        return lobe_fraction(*self._weights())

    def sample(self, wo, u):
        wi = lobe_or_diffuse(wo, u, self._fraction(), lambda w, v: reflect(w, self._sample_h(v)))
        return wi, self.pdf(wi, wo)

    def pdf(self, wi, wo):
        wi, wo = np.asarray(wi, dtype=np.float64), np.asarray(wo, dtype=np.float64)
        h = upper_half_vector(wi, wo)
        with np.errstate(all="ignore"):
            lobe = np.where(h[..., 2] > 0, self._pdf_h(h), 0.0) * half_vector_jacobian(wi, wo, h)
        lobe = np.where(np.isfinite(lobe), lobe, 0.0)
        return mixture_pdf(wi, self._fraction(), lobe)


# compiled-kernel pieces shared by the lobe models' kernels ------------------------------
def write_bands(out, j, nb, a, b, lobe, above, real):
    """out[j + c] = a[c] + b[c] lobe for each band c < nb, 0 where not ``above``: the band
    loop of a model f = a + b lobe (a diffuse term plus one scalar lobe), inlined into its
    compiled kernel."""
    for c in range(nb):
        out[j + c] = a[c] + b[c] * lobe if above else real(0)
