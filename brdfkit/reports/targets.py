"""How Mitsuba 3, pbrt-v4 and glTF 2.0 evaluate an exported material, and how far that is
from the fit: the number every export states (:mod:`brdfkit.reports.export`).

The error
---------
g = f(wi, wo) cos θi, the BRDF times the cosine of the light direction wi (what a renderer
multiplies incident radiance by; Mitsuba's ``BSDF.eval`` returns it), per RGB channel, on
10^4 direction pairs (:func:`direction_pairs`) drawn with ``numpy.random.default_rng(0)``:
wo uniform on the upper hemisphere; wi uniform too for the first half of the pairs, and
for the second half drawn from the fit's own sampler (its lobes; a sample at or below the
horizon is replaced by the uniform one); every direction rounded to float32 (Mitsuba's
precision) and renormalized, so cos θi and cos θo lie in (0, 1]. Then

    max_rel_error = max over pairs and channels of |g_target − g_fit| / max(g_fit, ε),
    ε = 0.01 · (mean of g_fit over the uniform half, all channels),

the relative error wherever the fit's g is at least 1 % of its mean under uniform
directions (that mean is the average directional albedo / 2π), and below that the
absolute error in units of that level: pairs where g → 0 (cos θi → 0, the far tails of a
lobe) cannot dominate the number, and an error in a dim diffuse term is not hidden behind
a bright specular peak, as a normalization by the maximum would hide it. Where g is not
small the ratio counts in full: near-grazing mirror pairs, where two masking functions
(separable and height-correlated Smith, say) differ by factors of several, set the max of
most approximate mappings; the header also states the 99th percentile. The fit's f is
reciprocal for every exported lobe, so g is f cos of either direction in the sense the
renderer's integrator uses it.

The evaluators
--------------
- Mitsuba 3 (:func:`mitsuba_values`): the exported BSDF loaded by Mitsuba itself
  (``load_string`` / ``load_dict``) and evaluated with ``BSDF.eval(ctx, si, wo)``, whose
  ``si.wi`` (local frame) is the direction toward the viewer (our wo) and whose argument is
  the light direction (our wi); it returns f · cos θ of the light direction. The
  ``scalar_rgb`` variant, pair by pair: 10^4 pairs take about 0.2 s, where the vectorized
  ``llvm_ad_rgb`` needs a subprocess probe first (an old LLVM can crash the interpreter)
  and a kernel compile, about 1 s together; every Mitsuba wheel has ``scalar_rgb``.
- Material trees (:func:`tree_values`), brdfkit's forms of the targets' BSDFs, with
  nodes ``{"type": "diffuse", "albedo"}`` (f = albedo/π: Mitsuba ``diffuse``, pbrt-v4
  ``DiffuseBxDF``), ``{"type": "lobe", ...}`` (f = ks F(wi·h) D G / (4 cos θi cos θo),
  D and G from :mod:`brdfkit.terms` as the microfacet models compose them, F the
  conductor Fresnel of η + ik (:func:`brdfkit.terms.fresnel.conductor`), or 1 where η is
  None: Mitsuba ``roughconductor`` with separable Smith G (Walter 2007's rational Λ for
  Beckmann);
  pbrt-v4 ``ConductorBxDF::f`` in src/pbrt/bxdfs.h, Trowbridge-Reitz D and the
  height-correlated G = 1/(1 + Λ(wo) + Λ(wi)) of ``TrowbridgeReitzDistribution`` in
  src/pbrt/util/scattering.h, F = ``FrComplex(|wo·wm|, η + ik)``) and ``{"type": "mix",
  "weight": w, "a", "b"}`` (f = (1 − w) f_a + w f_b: Mitsuba ``blendbsdf``; pbrt-v4
  ``MixMaterial``, whose ``ChooseMaterial`` in src/pbrt/materials.h picks materials[1]
  with probability ``amount``, hashed on the shading point and wo, so its mean over the
  surface is this mixture). Used for pbrt-v4, and for Mitsuba where Mitsuba is not
  importable. pbrt-v4 renders spectrally and upsamples RGB parameters
  (``RGBAlbedoSpectrum``, ``RGBUnboundedSpectrum``); the trees are per RGB channel.
- glTF 2.0 metallic-roughness (:func:`gltf_values`): the glTF 2.0 Specification, Appendix
  B "BRDF Implementation", sections "Specular BRDF" (Trowbridge-Reitz D and the
  height-correlated Smith G with α = roughness²), "Fresnel" (Schlick, conductor_fresnel,
  fresnel_mix with ior 1.5, f0 = 0.04) and "Metal BRDF and Dielectric BRDF":
  f = (1 − m)[(1 − F_0.04) base/π + F_0.04 V D] + m F_base V D, F_x = x + (1 − x)(1 −
  |V·H|)⁵. Schlick's F is linear in its f0, so the two specular terms are one, F_f0 V D
  with f0 = (1 − m) 0.04 + m base.
"""

from __future__ import annotations

import numpy as np

from brdfkit.geometry.quadrature import uniform_hemisphere
from brdfkit.geometry.vectors import dot, half_vector
from brdfkit.terms import GGX, distribution, fresnel, masking

PAIRS = 10_000
SEED = 0
FLOOR = 0.01
"""ε as a fraction of the fit's mean g over the uniform pairs (module doc)."""
ERROR_DEFINITION = ("max over 10^4 seeded direction pairs (half uniform, half from the fit's "
                    "sampler) and RGB channels of |g_target - g_fit| / max(g_fit, 1 % of the "
                    "fit's mean g on the uniform pairs), g = f cos(theta_i); "
                    "brdfkit/reports/targets.py")
GLTF_DIELECTRIC_F0 = 0.04
"""glTF 2.0's dielectric f0, ((1 − ior)/(1 + ior))² with ior = 1.5."""


def _unit32(w: np.ndarray) -> np.ndarray:
    w = w.astype(np.float32).astype(np.float64)
    return w / np.linalg.norm(w, axis=-1, keepdims=True)


def direction_pairs(fit, n: int = PAIRS, seed: int = SEED) -> tuple[np.ndarray, np.ndarray]:
    """(wi, wo), each (n, 3), as the module doc draws them; the first n // 2 are uniform."""
    rng = np.random.default_rng(seed)
    wo, _ = uniform_hemisphere(1.0 - rng.random((n, 2)))  # cos θ = 1 - u in (0, 1]
    wi, _ = uniform_hemisphere(1.0 - rng.random((n, 2)))
    half = n // 2
    lobe, _ = fit.sample(wo[half:], rng.random((n - half, 2)))
    wi[half:] = np.where(lobe[:, 2:3] > 0, lobe, wi[half:])
    return _unit32(wi), _unit32(wo)


def relative_errors(fit_g: np.ndarray, target_g: np.ndarray) -> np.ndarray:
    """Per pair, the module doc's relative error of ``target_g`` against ``fit_g`` (pairs ×
    RGB, on :func:`direction_pairs`, whose first half is the uniform one), the worst channel;
    the max of it is the number an export states."""
    floor = max(FLOOR * float(np.mean(fit_g[:len(fit_g) // 2])), 1e-300)
    return np.max(np.abs(target_g - fit_g) / np.maximum(fit_g, floor), axis=-1)


# material trees -------------------------------------------------------------------
def _microfacet(distribution_name, masking_name, beckmann_g1, alpha_u, alpha_v, wi, wo):
    """(D G / (4 cos θi cos θo) of shape (n,), cos θd = wi·h), D and G from
    :mod:`brdfkit.terms` (the numpy forms; no model, so no kernel to compile and no
    parameter bounds)."""
    d = distribution(distribution_name, alpha_u, alpha_v, g1=beckmann_g1)
    h = half_vector(wi, wo)
    with np.errstate(all="ignore"):
        shape = d.D(h) * masking(masking_name)(d, wi, wo, h) / (4 * wi[:, 2] * wo[:, 2])
    return np.where(np.isfinite(shape), shape, 0.0), np.clip(dot(wi, h), 0.0, 1.0)


def tree_values(node: dict, wi, wo) -> np.ndarray:
    """g = f cos θi (n, 3) of a material tree (module doc), above the horizon."""
    if node["type"] == "mix":
        w = node["weight"]
        return (1 - w) * tree_values(node["a"], wi, wo) + w * tree_values(node["b"], wi, wo)
    if node["type"] == "diffuse":
        return np.asarray(node["albedo"]) / np.pi * wi[:, 2:3]
    shape, cos_d = _microfacet(node["distribution"], node["masking"], node["beckmann_g1"],
                               node["alpha_u"], node["alpha_v"], wi, wo)
    f = (np.ones((len(cos_d), 3)) if node["eta"] is None
         else fresnel.conductor(cos_d, np.asarray(node["eta"]), np.asarray(node["k"])))
    return np.asarray(node["ks"]) * f * (shape * wi[:, 2])[:, None]


# Mitsuba 3 ------------------------------------------------------------------------
def mitsuba_values(load, wi, wo) -> np.ndarray:
    """g = f cos θi (n, 3) of the BSDF ``load(mi)`` returns (``mi.load_string`` of the
    exported XML, or ``mi.load_dict``), evaluated by Mitsuba 3 in ``scalar_rgb``; the
    variant that was set before is set again afterwards."""
    import mitsuba as mi

    previous = mi.variant()
    mi.set_variant("scalar_rgb")
    try:
        bsdf = load(mi)
        ctx, si = mi.BSDFContext(), mi.SurfaceInteraction3f()
        si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
        out = np.empty((len(wi), 3))
        for n, (light, view) in enumerate(zip(wi.tolist(), wo.tolist(), strict=True)):
            si.wi = mi.Vector3f(view)  # toward the viewer: our wo
            out[n] = bsdf.eval(ctx, si, mi.Vector3f(light))  # f cos θ of the light direction
        return out
    finally:
        if previous not in (None, "scalar_rgb"):
            mi.set_variant(previous)


# glTF 2.0 -------------------------------------------------------------------------
def gltf_values(material: dict, wi, wo) -> np.ndarray:
    """g = f cos θi (n, 3) of a glTF 2.0 metallic-roughness material (``baseColorFactor``
    rgb, ``metallicFactor``, ``roughnessFactor``), as the module doc writes it."""
    base = np.asarray(material["baseColorFactor"][:3], dtype=np.float64)
    m, alpha = material["metallicFactor"], material["roughnessFactor"] ** 2
    shape, cos_d = _microfacet(GGX.name, "smith-correlated", "exact", alpha, alpha, wi, wo)
    f0 = (1 - m) * GLTF_DIELECTRIC_F0 + m * base
    specular = fresnel.schlick(cos_d, f0) * shape[:, None]
    diffuse = ((1 - m) * (1 - fresnel.schlick(cos_d, GLTF_DIELECTRIC_F0)))[..., None] \
        * base / np.pi
    return (specular + diffuse) * wi[:, 2:3]
