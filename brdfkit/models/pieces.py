"""The renderer-neutral pieces a model's export mapping is written in.

A model maps itself (``BRDFModel.export_pieces``) onto a list of two kinds of
piece, and ``brdfkit.reports.export`` writes those for each renderer:

- ``diffuse``: f = albedo / π;
- ``lobe``: a microfacet lobe f = scale F(wi·h) D G / (4 cos θi cos θo) with D
  ``distribution`` (ggx or beckmann) of roughness alpha_u, alpha_v, G the
  ``masking`` (``smith`` separable, ``smith-correlated`` or ``v-cavity``, and
  ``beckmann_g1`` for Beckmann's Λ) and F by ``fresnel``: ``conductor`` (index
  eta + i k; k = 0 is the exact dielectric reflectance), ``schlick`` (``f0``,
  Schlick 1994) or ``none`` (F = 1). ``scale`` is the lobe's spectral factor (a
  fitted ks), kept whole: the writers fold it into what each renderer accepts.

``exact`` says whether the piece is the model's f itself; ``note`` how it was
made. The walk from Phong exponents to Beckmann roughness is Walter et al. 2007,
"Microfacet Models for Refraction through Rough Surfaces", EGSR, eq. 32.
"""

from __future__ import annotations

import math

import numpy as np

from brdfkit.errors import BRDFKitError


class NotRepresentable(BRDFKitError):
    """A model (or its current parameters) has no export mapping; the message says why."""


def rgb(x) -> list[float]:
    """A scalar or RGB triple as three floats."""
    return [float(v) for v in np.broadcast_to(np.asarray(x, dtype=np.float64), (3,))]


def exponent_to_alpha(n: float) -> float:
    """Beckmann alpha of a Phong exponent: sqrt(2 / (n + 2)) (Walter et al. 2007, eq. 32)."""
    return math.sqrt(2.0 / (float(n) + 2.0))


def diffuse(albedo, exact: bool, note: str) -> dict:
    return {"kind": "diffuse", "albedo": rgb(albedo), "exact": exact, "note": note}


def lobe(distribution: str, alpha_u, alpha_v, scale, *, fresnel: str, eta=None, k=None,
         f0=None, masking: str, beckmann_g1: str = "exact", exact: bool, note: str) -> dict:
    """A microfacet lobe piece: ``fresnel`` conductor reads eta and k, schlick f0, none
    neither (each a scalar or RGB); the scale is kept >= 0."""
    conductor, schlick = fresnel == "conductor", fresnel == "schlick"
    return {"kind": "lobe", "distribution": distribution, "alpha_u": float(alpha_u),
            "alpha_v": float(alpha_v), "fresnel": fresnel,
            "eta": rgb(eta) if conductor else None, "k": rgb(k) if conductor else None,
            "f0": rgb(f0) if schlick else None, "masking": masking,
            "beckmann_g1": beckmann_g1, "scale": rgb(np.clip(scale, 0, None)), "exact": exact,
            "note": note}


def empirical(name: str, kd, scale, alpha_u: float, alpha_v: float, how: str) -> list[dict]:
    """A diffuse term plus an empirical lobe as a Beckmann lobe with F = 1 (approximate)."""
    return [diffuse(kd, False, f"{name} diffuse term"),
            lobe("beckmann", alpha_u, alpha_v, scale, fresnel="none", masking="smith",
                 exact=False, note=f"{name}: {how}; the lobe's scale as its ks, F = 1 "
                                   "(approximate)")]


def phong_like(name: str, kd, scale, nu: float, nv: float | None = None) -> list[dict]:
    """:func:`empirical` for a lobe of Phong exponents nu (and nv across), each as the
    Beckmann alpha sqrt(2/(n + 2))."""
    nv = nu if nv is None else nv
    au, av = exponent_to_alpha(nu), exponent_to_alpha(nv)
    return empirical(name, kd, scale, au, av,
                     f"exponents {nu:.4g}, {nv:.4g} -> Beckmann alpha sqrt(2/(n+2)) = "
                     f"{au:.4g}, {av:.4g}")
