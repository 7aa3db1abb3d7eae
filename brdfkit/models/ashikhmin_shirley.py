"""Ashikhmin & Shirley's anisotropic Phong BRDF (the class docstring has the formulas)."""

from __future__ import annotations

import functools

import numpy as np

from brdfkit.models import fast_math, pieces
from brdfkit.models.base import BRDFModel
from brdfkit.models.fast_math import UNDERFLOW, fast_exp, fast_log
from brdfkit.models.kernels import BLOCK, CHUNK, U, band_factor, not_unit, run_pairs
from brdfkit.models.lobes import HalfVectorSampling
from brdfkit.models.registry import make_model, register
from brdfkit.parallel import FAST_MATH, compile_kernels
from brdfkit.params import ParameterSpec
from brdfkit.spectral.bands import Bands
from brdfkit.terms.fresnel import schlick_reflectance
from brdfkit.terms.namespace import NUMPY, components, half_vector, on


def _ngan_ashikhmin_shirley(a, b, p, bbm_literal):
    """``NganAshikhminShirley(albedo=B, fresnelReflectance=F0, sharpness=n)`` (bbm's
    isotropic lobe (n+1)/(8π) (n·h)^n F_Schlick(F0, k·h) / ((k·h) max(cos θi, cos θo))
    scaled by B, without the coupled diffuse term) with Lambertian A:
    ``lambert+ashikhmin-shirley`` with albedo = A, rd = 0, rs = F0, nu = nv = n, ks = B."""
    return make_model("lambert+ashikhmin-shirley", {
        "albedo": a, "rd": 0.0, "rs": p["fresnelReflectance"], "nu": p["sharpness"],
        "nv": p["sharpness"], "ks": b})


@register
class AshikhminShirley(HalfVectorSampling, BRDFModel):
    """Ashikhmin & Shirley's anisotropic Phong BRDF.

    An anisotropic Phong lobe on the half vector with Schlick's Fresnel, and a diffuse term
    whose energy is coupled to it [1]_ (pp. 25-32).

    Notes
    -----
    With k1 = wi, k2 = wo, h their half vector, u = x (tangent) and v = y (bitangent), the
    paper's Eqs. 4-6:

        ρ_s = sqrt((nu+1)(nv+1)) / (8π) · (n·h)^((nu (h·u)² + nv (h·v)²) / (1 - (h·n)²))
              / ((h·k) max(n·k1, n·k2)) · F(k·h),   F = rs + (1 - rs)(1 - k·h)⁵ (Schlick)
        ρ_d = 28 rd / (23π) (1 - rs) (1 - (1 - n·k1/2)⁵) (1 - (1 - n·k2/2)⁵)

    implemented as printed, with one addition: a spectral scale ``ks`` on ρ_s (1, the
    default, is the paper's model), the generalization Ngan, Durand & Matusik 2005 fitted
    (their NganAshikhminShirley(albedo=B, ...) is ks = B with rd = 0 beside a Lambert
    term); ρ_d keeps the paper's (1 - rs) coupling. A fit keeps ks fixed unless asked to
    vary it (with ks free, ks and rs differ only through the Fresnel term's grazing rise
    and are nearly degenerate), except in ``lambert+ashikhmin-shirley``, Ngan's form,
    where ks is their B and varies (brdfkit.fitting.setup). Isotropic when nu = nv. The
    paper designs ρ_d so that diffuse and specular energy are coupled.

    Sampling follows the paper's Eqs. 9-10: the half vector from

        φ = atan(sqrt((nu+1)/(nv+1)) tan(π ξ1 / 2)),
        cos θh = (1 - ξ2)^(1 / (nu cos²φ + nv sin²φ + 1)),

    with density p_h = sqrt((nu+1)(nv+1)) / (2π) (n·h)^(nu cos²φ + nv sin²φ) and p(wi) =
    p_h / (4 |wo·h|) (h the upper-hemisphere half vector, so the density also covers the
    samples reflected below the horizon, where f = 0), mixed with cosine sampling of the
    diffuse term.
    """

    name = "ashikhmin-shirley"
    published_fits = {"NganAshikhminShirley": _ngan_ashikhmin_shirley}
    has_diffuse = True
    diffuse_parameter = "rd"
    lambertian_diffuse = False  # the coupled term of Eq. 5
    published_partner = "lambert"  # NganAshikhminShirley: a Lambertian beside the lobe
    published_free = ("ks",)  # ... scaled by its albedo B
    isotropic_ties = {"nv": "nu"}
    title = "Ashikhmin-Shirley (anisotropic Phong)"
    reference = ("M. Ashikhmin, P. Shirley, 2000, An Anisotropic Phong BRDF Model, "
                 "Journal of Graphics Tools 5(2)")
    doi = "10.1080/10867651.2000.10487522"
    energy_note = ("claimed by the paper for rs, rd <= 1 and ks = 1; the check reports the "
                   "albedo it measures")
    normalization = ("as printed in the paper: sqrt((nu+1)(nv+1))/(8 pi) for the specular lobe, "
                     "28/(23 pi) for the coupled diffuse term")
    parameter_specs = (
        ParameterSpec("rd", 0.3, (0.0, 1.0), spectral=True, doc="diffuse reflectance R_d"),
        ParameterSpec("rs", 0.05, (0.0, 1.0), spectral=True,
                      doc="specular reflectance at normal incidence R_s (Schlick F0)"),
        ParameterSpec("ks", 1.0, (0.0, np.inf), spectral=True, vary=False,
                      doc="scale of the specular lobe (1: the paper's model; fixed in fits "
                          "unless set to vary)"),
        ParameterSpec("nu", 100.0, (0.01, 1e6), log=True, doc="Phong exponent along the tangent x"),
        ParameterSpec("nv", 100.0, (0.01, 1e6), log=True,
                      doc="Phong exponent along the bitangent y"),
    )

    def _eval(self, wi, wo, bands, p):
        """ρ_s + ρ_d, the reference form of :meth:`_eval_compiled`: the pair formula on
        numpy arrays."""
        return self._pair(NUMPY, components(wi), components(wo), p)

    def pair_formula(self):
        return self._pair

    @staticmethod
    def _pair(ns, wi, wo, p):
        """ρ_s + ρ_d (class doc) in the array namespace ``ns`` (:mod:`brdfkit.terms.namespace`)."""
        real, nu, nv = ns.real, p["nu"], p["nv"]
        h, kh = half_vector(ns, wi, wo)
        sx, sy = h[0] * h[0], h[1] * h[1]
        sin2 = sx + sy
        e = ns.where(sin2 > real(0), (real(nu) * sx + real(nv) * sy)
                     / ns.where(sin2 > real(0), sin2, real(1)), real(0))
        lobe = real(np.sqrt((nu + 1) * (nv + 1)) / (8 * np.pi)) * ns.power(
            ns.maximum(h[2], real(0)), e) / (kh * ns.maximum(wi[2], wo[2]))
        f = on(schlick_reflectance, ns)(ns.minimum(ns.maximum(kh, real(0)), real(1)),
                                        p["rs"], real)
        mi, mo = real(1) - wi[2] * real(0.5), real(1) - wo[2] * real(0.5)
        mi2, mo2 = mi * mi, mo * mo
        a = (real(1) - mi2 * mi2 * mi) * (real(1) - mo2 * mo2 * mo)
        d = real(28 / (23 * np.pi)) * p["rd"] * (real(1) - p["rs"])
        return lobe * (p["ks"] * f) + d * a

    def _eval_compiled(self, wi, wo, bands, p):
        real, nb, nu, nv = wi.dtype.type, len(bands), p["nu"], p["nv"]
        d = (28 / (23 * np.pi)) * p["rd"] * (1 - p["rs"])
        return run_pairs(_kernel(), wi, wo, nb, band_factor(p["ks"], nb, real),
                         band_factor(p["rs"], nb, real), band_factor(d, nb, real), real(nu),
                         real(nv), real(np.sqrt((nu + 1) * (nv + 1)) / (8 * np.pi)),
                         real(UNDERFLOW[real]), band_major=True)

    @staticmethod
    def _exponent(h, nu, nv):
        sin2 = h[..., 0] ** 2 + h[..., 1] ** 2
        return np.where(sin2 > 0, (nu * h[..., 0] ** 2 + nv * h[..., 1] ** 2)
                        / np.where(sin2 > 0, sin2, 1.0), 0.0)

    def _lobe_pdf_h(self, h, nu, nv):
        """The paper's half-vector density p_h(h) (per solid angle of h)."""
        nh = np.maximum(h[..., 2], 0.0)
        return np.sqrt((nu + 1) * (nv + 1)) / (2 * np.pi) * nh ** self._exponent(h, nu, nv)

    # sampling (HalfVectorSampling: the paper's h density mixed with cosine sampling) ------
    def _weights(self):
        """(diffuse, specular) mixture weights: rd (1 - rs) and ks rs (RGB means)."""
        rgb = Bands.rgb()
        rs = float(np.mean(self.params["ks"].on(rgb) * self.params["rs"].on(rgb)))
        rd = float(np.mean(self.params["rd"].on(rgb) * (1 - self.params["rs"].on(rgb))))
        return rd, rs

    def _sample_h(self, u):
        """The paper's Eq. 9 on the first quadrant, mapped onto all four."""
        nu, nv = self.params["nu"], self.params["nv"]
        quadrant = np.floor(4 * u[..., 0])
        xi = 4 * u[..., 0] - quadrant
        phi = np.arctan(np.sqrt((nu + 1) / (nv + 1)) * np.tan(np.pi * xi / 2))
        phi = np.select([quadrant == 0, quadrant == 1, quadrant == 2],
                        [phi, np.pi - phi, np.pi + phi], 2 * np.pi - phi)
        e = nu * np.cos(phi) ** 2 + nv * np.sin(phi) ** 2
        cos_t = (1 - u[..., 1]) ** (1 / (e + 1))
        sin_t = np.sqrt(np.maximum(0.0, 1 - cos_t**2))
        return np.stack([sin_t * np.cos(phi), sin_t * np.sin(phi), cos_t], -1)

    def _pdf_h(self, h):
        return self._lobe_pdf_h(h, self.params["nu"], self.params["nv"])

    def export_pieces(self):
        p = self._rgb_values()
        return pieces.phong_like(self.name, p["rd"], p["rs"], p["nu"], p["nv"])


# the compiled kernel (brdfkit.parallel.compile_kernels; see brdfkit.models.kernels) -------
prange = range  # numba's prange in the compiled namespace


def _ashikhmin_shirley_kernel(wi, wo, ks, rs, d, nu, nv, scale, underflow, out, tol, real):
    """``d``: 28/(23π) rd (1 - rs) on each band; ``scale``: sqrt((nu+1)(nv+1))/(8π);
    (n·h)^e = exp(e ln(n·h)) by :mod:`brdfkit.models.fast_math` (branch-free: a loop of it
    vectorizes, where libm's pow or repeated squaring did not), 0 where e ln(n·h) <
    -``underflow`` (:data:`brdfkit.models.fast_math.UNDERFLOW`). Per chunk of pairs, one
    vectorizable loop reads the directions, a second raises cos θh to e (in one loop with
    the first, LLVM kept the pair loop scalar: 2x the time), and one per band writes that
    band's row of the band-major ``out``."""
    pairs, nb = U(wi.shape[0] // 3), U(ks.shape[0])
    tasks = (pairs + U(BLOCK - 1)) // U(BLOCK)
    not_units = np.zeros(tasks, real)
    for task in prange(tasks):
        bad_here = real(0)
        lobe, a, c = np.empty(CHUNK, real), np.empty(CHUNK, real), np.empty(CHUNK, real)
        e, den = np.empty(CHUNK, real), np.empty(CHUNK, real)
        ok, bad = np.empty(CHUNK, np.bool_), np.empty(CHUNK, real)
        start = task * U(BLOCK)
        for lo in range(start, min(pairs, start + U(BLOCK)), U(CHUNK)):
            m = min(pairs, lo + U(CHUNK)) - lo
            for q in range(m):  # lobe: cos θh, until the next loop raises it to e
                i = U(3) * (lo + q)
                xi, yi, zi, zo = wi[i], wi[i + U(1)], wi[i + U(2)], wo[i + U(2)]
                x, y, z = xi + wo[i], yi + wo[i + U(1)], zi + zo
                sx, sy = x * x, y * y  # e is the same of h and of wi + wo
                sin2 = sx + sy
                inv_r = real(1) / np.sqrt(sin2 + z * z)
                kh = (xi * x + yi * y + zi * z) * inv_r
                e[q] = (nu * sx + nv * sy) / sin2 if sin2 > real(0) else real(0)
                lobe[q] = max(z * inv_r, real(0))
                den[q] = kh * max(zi, zo)
                mi, mo = real(1) - zi / real(2), real(1) - zo / real(2)
                mi2, mo2 = mi * mi, mo * mo
                a[q] = (real(1) - mi2 * mi2 * mi) * (real(1) - mo2 * mo2 * mo)
                c[q] = min(max(kh, real(0)), real(1))
                ok[q] = (zi > real(0)) & (zo > real(0))
                bad[q] = not_unit(wi, i, tol, real) + not_unit(wo, i, tol, real)
            for q in range(m):
                bad_here += bad[q]
            for q in range(m):
                t = e[q] * fast_log(lobe[q], real)
                lobe_h = fast_exp(max(t, -underflow), real) if t > -underflow else real(0)
                lobe[q] = scale * lobe_h / den[q]
            for b in range(nb):  # each band into its row of out
                j = b * pairs + lo
                for q in range(m):
                    v = lobe[q] * (ks[b] * schlick_reflectance(c[q], rs[b], real)) + d[b] * a[q]
                    out[j + q] = v if ok[q] else real(0)
        not_units[task] = bad_here
    return int(not_units.sum())


@functools.cache
def _kernel():
    return compile_kernels(globals(), [_ashikhmin_shirley_kernel],
                           inline=[not_unit, schlick_reflectance, *fast_math.inline()],
                           fastmath=FAST_MATH - {"reassoc"}, rows=3)[0]
