"""Oren & Nayar's rough diffuse reflector (the class docstring has the formulas)."""

from __future__ import annotations

import functools

import numpy as np

from brdfkit.models import fast_math, pieces
from brdfkit.models.base import BRDFModel
from brdfkit.models.fast_math import acos01  # noqa: F401 (the kernel's, by name)
from brdfkit.models.kernels import BLOCK, CHUNK, U, band_factor, not_unit, run_pairs
from brdfkit.models.registry import register
from brdfkit.parallel import FAST_MATH, compile_kernels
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
    lambertian_diffuse = False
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
        """The full or qualitative form of the class docstring, the reference form of
        :meth:`_eval_compiled`."""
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

    def _eval_compiled(self, wi, wo, bands, p):
        real, nb = wi.dtype.type, len(bands)
        rho, s = p["albedo"], p["sigma"] ** 2
        constants = (1 - 0.5 * s / (s + 0.33), 0.45 * s / (s + 0.09), 0.125 * s / (s + 0.09),
                     0.17 * s / (s + 0.13))
        return run_pairs(_kernel(), wi, wo, nb, band_factor(rho / np.pi, nb, real),
                         band_factor(rho ** 2 / np.pi, nb, real),
                         *(real(c) for c in constants), p["form"] == "full")

    def export_pieces(self):
        return [pieces.diffuse(self._rgb_values()["albedo"], False,
                               "Oren-Nayar as Lambertian with its albedo (approximate)")]


# the compiled kernel (brdfkit.parallel.compile_kernels; see brdfkit.models.kernels) -------
prange = range  # numba's prange in the compiled namespace
def _cosines(wi, wo, i, real):
    """cos α, cos β (α = max(θi, θo), β = min), sin α, sin β, cos Δ (0 where either direction
    is the normal) and whether both directions are above the horizon, for the pair at i."""
    xi, yi, xo, yo = wi[i], wi[i + U(1)], wo[i], wo[i + U(1)]
    zi = min(max(wi[i + U(2)], real(-1)), real(1))
    zo = min(max(wo[i + U(2)], real(-1)), real(1))
    ca, cb = min(zi, zo), max(zi, zo)
    sa = np.sqrt((real(1) - ca) * (real(1) + ca))
    sb = np.sqrt((real(1) - cb) * (real(1) + cb))
    norm = np.sqrt((xi * xi + yi * yi) * (xo * xo + yo * yo))
    cd = (xi * xo + yi * yo) / norm
    cd = min(max(cd, real(-1)), real(1)) if norm > real(0) else real(0)
    return ca, cb, sa, sb, cd, (zi > real(0)) & (zo > real(0))


def _oren_nayar_kernel(wi, wo, a, b, c1, b0, c3, k2, full, out, tol, real):
    """f = max(0, a direct + b inter) (full) or a (c1 + b0 max(0, cos Δ) sin α tan β)
    (qualitative), with a = ρ/π, b = ρ²/π, c1 = C1 = A, b0 = B = 0.45 s/(s+0.09),
    c3 = 0.125 s/(s+0.09), k2 = 0.17 s/(s+0.13). Sines and tangents come from the cosines
    (tan((α+β)/2) = (sin α + sin β)/(cos α + cos β)), α and β of the full form from
    :func:`acos01`; per chunk of pairs, one vectorizable loop computes direct and inter,
    a second writes the bands."""
    pairs, nb = U(wi.shape[0] // 3), U(a.shape[0])
    tasks = (pairs + U(BLOCK - 1)) // U(BLOCK)
    not_units = np.zeros(tasks, real)
    for task in prange(tasks):
        bad_here = real(0)
        direct, inter = np.empty(CHUNK, real), np.empty(CHUNK, real)
        ok, bad = np.empty(CHUNK, np.bool_), np.empty(CHUNK, real)
        start = task * U(BLOCK)
        for lo in range(start, min(pairs, start + U(BLOCK)), U(CHUNK)):
            m = min(pairs, lo + U(CHUNK)) - lo
            if full:
                for q in range(m):
                    i = U(3) * (lo + q)
                    ca, cb, sa, sb, cd, ok[q] = _cosines(wi, wo, i, real)
                    alpha = acos01(max(ca, real(0)), real)
                    beta = acos01(max(cb, real(0)), real)
                    bp = real(2) * beta / real(np.pi)
                    c2 = b0 * (sa if cd >= real(0) else sa - bp * bp * bp)
                    t = real(4) * alpha * beta / real(np.pi ** 2)
                    direct[q] = (c1 + cd * c2 * (sb / cb) + (real(1) - abs(cd))
                                 * (c3 * (t * t)) * ((sa + sb) / (ca + cb)))
                    inter[q] = k2 * (real(1) - cd * (bp * bp))
                    bad[q] = not_unit(wi, i, tol, real) + not_unit(wo, i, tol, real)
            else:
                for q in range(m):
                    i = U(3) * (lo + q)
                    ca, cb, sa, sb, cd, ok[q] = _cosines(wi, wo, i, real)
                    direct[q] = c1 + b0 * max(cd, real(0)) * sa * (sb / cb)
                    bad[q] = not_unit(wi, i, tol, real) + not_unit(wo, i, tol, real)
            for q in range(m):
                bad_here += bad[q]
            for q in range(m):
                j = (lo + q) * nb
                if not ok[q]:
                    for c in range(nb):
                        out[j + c] = real(0)
                elif full:
                    for c in range(nb):
                        out[j + c] = max(a[c] * direct[q] + b[c] * inter[q], real(0))
                else:
                    for c in range(nb):
                        out[j + c] = a[c] * direct[q]
        not_units[task] = bad_here
    return int(not_units.sum())


@functools.cache
def _kernel():
    return compile_kernels(globals(), [_oren_nayar_kernel],
                           inline=[not_unit, *fast_math.inline(), _cosines],
                           fastmath=FAST_MATH - {"reassoc"}, rows=3)[0]
