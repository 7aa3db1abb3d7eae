"""Shadowing-masking G(wi, wo, h), chosen by name.

- ``v-cavity``: Torrance & Sparrow 1967 / Blinn 1977 / Cook & Torrance 1982,
  G = min(1, 2 (n·h)(n·wo)/(wo·h), 2 (n·h)(n·wi)/(wo·h)); it ignores the
  distribution. (wi·h = wo·h for the half vector, so the papers' choice of
  denominator does not matter.)
- ``smith``: the separable Smith form G1(wi, h) G1(wo, h) (Walter et al. 2007
  eq. 23, Heitz 2014 eq. 98).
- ``smith-correlated``: Smith height-correlated, 1 / (1 + Λ(wi) + Λ(wo))
  (Heitz 2014, "Understanding the Masking-Shadowing Function in
  Microfacet-Based BRDFs", JCGT 3(2), eq. 99).

Every form carries χ+(wi·h) χ+(wo·h) and is 0 where wi or wo is at or below
the horizon. Arguments are local-frame unit vectors ``(..., 3)`` and a
:class:`brdfkit.terms.distribution.Distribution`; results are ``(...,)``.
Each G is written once as an elementwise formula (``v_cavity_g``, ``smith_g``,
``smith_correlated_g``), read here on numpy arrays and compiled by numba in the
fused microfacet kernel (:mod:`brdfkit.models.kernels`), constants through
``real`` as in :mod:`brdfkit.terms.fresnel`.
"""

from __future__ import annotations

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.geometry import dot


# elementwise formulas (numpy arrays or numba scalars), for wi·h = wo·h > 0 -------------------
def v_cavity_g(cos_h, cos_d, cos_i, cos_o, real=np.float64):
    """min(1, 2 (n·h) min(n·wi, n·wo) / (wo·h)); ``cos_d`` = wo·h = wi·h."""
    return np.minimum(real(1), real(2) * cos_h * np.minimum(cos_i, cos_o) / cos_d)


def smith_g(lambda_i, lambda_o, real=np.float64):
    """G1(wi) G1(wo) = 1 / ((1 + Λ(wi)) (1 + Λ(wo)))."""
    return real(1) / ((real(1) + lambda_i) * (real(1) + lambda_o))


def smith_correlated_g(lambda_i, lambda_o, real=np.float64):
    """1 / (1 + Λ(wi) + Λ(wo))."""
    return real(1) / (real(1) + lambda_i + lambda_o)


def _sided(wi, wo, h) -> np.ndarray:
    wi = np.asarray(wi, dtype=np.float64)
    wo = np.asarray(wo, dtype=np.float64)
    return (dot(wi, h) > 0) & (dot(wo, h) > 0) & (wi[..., 2] > 0) & (wo[..., 2] > 0)


def v_cavity(distribution, wi, wo, h) -> np.ndarray:
    """The V-cavity G of Torrance-Sparrow / Blinn / Cook-Torrance (``distribution`` unused)."""
    wi = np.asarray(wi, dtype=np.float64)
    wo = np.asarray(wo, dtype=np.float64)
    h = np.asarray(h, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        g = v_cavity_g(h[..., 2], dot(wo, h), wi[..., 2], wo[..., 2])
    return np.where(_sided(wi, wo, h), g, 0.0)


def smith(distribution, wi, wo, h) -> np.ndarray:
    """Separable Smith G1(wi, h) G1(wo, h)."""
    g = smith_g(distribution.lambda_(wi), distribution.lambda_(wo))
    return np.where(_sided(wi, wo, h), g, 0.0)


def smith_correlated(distribution, wi, wo, h) -> np.ndarray:
    """Height-correlated Smith 1 / (1 + Λ(wi) + Λ(wo))."""
    g = smith_correlated_g(distribution.lambda_(wi), distribution.lambda_(wo))
    return np.where(_sided(wi, wo, h), g, 0.0)


MASKING = {"v-cavity": v_cavity, "smith": smith, "smith-correlated": smith_correlated}


def masking(name: str):
    """The G function of that name: ``f(distribution, wi, wo, h) -> (...,)``."""
    f = MASKING.get(str(name).strip().lower())
    if f is None:
        raise BRDFKitError(f"unknown masking function {name!r}; choose one of {', '.join(MASKING)}")
    return f
