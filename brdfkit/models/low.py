"""Löw, Kronander, Ynnerman & Unger's smooth-surface and microfacet BRDFs (2012); the class
docstrings have the formulas.

Both models are built on the ABC ("K-correlation") curve (1 + B x)^(-C) of Church's
surface power spectrum S(f) = A / (1 + B f²)^((C+1)/2), which the paper writes with the
exponent (C+1)/2 renamed C and the scale A left free. The paper's A is not normalized: it
multiplies a curve whose integral depends on B and C. Here each lobe is scaled by ``ks``
relative to the ABC curve normalized by its integral (:func:`smooth_normalization`,
:func:`abc_normalization`), so that ks = 1 is a lobe that reflects all the light it can at
normal incidence before Fresnel, whatever B and C, and a fit's ks does not trade off against
B and C; a paper value maps exactly onto ks = A N(B, C) (times the 1/π → 1/4 change of the
microfacet normalization).

The formulas and equation numbers are those of bbm (the BRDF benchmark of the published
fits: include/bsdfmodel/lowsmooth.h, lowmicrofacet.h, low.h, include/ndf/low.h,
include/bbm/fresnel_cook.h, include/maskingshadowing/vgroove.h), which cite the paper's
equations.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.geometry.vectors import reflect
from brdfkit.models import kernels, pieces
from brdfkit.models.base import BRDFModel
from brdfkit.models.kernels import BLOCK, U, not_unit, power
from brdfkit.models.lobes import half_vector_jacobian, upper_half_vector
from brdfkit.models.registry import make_model, register
from brdfkit.params import ParameterSpec
from brdfkit.terms.fresnel import dielectric_rs_rp
from brdfkit.terms.masking import v_cavity_g


# the ABC curve's integrals --------------------------------------------------------------
def _power_integral(p: float, log1p_b: float) -> float:
    """∫_1^{1+B} x^(p-1) dx = ((1+B)^p - 1) / p (ln(1+B) at p = 0), from ln(1+B)."""
    return log1p_b if p == 0 else math.expm1(p * log1p_b) / p


def _checked(b, c) -> tuple[float, float]:
    b, c = float(b), float(c)
    if not (b > 0 and c > 0 and math.isfinite(b) and math.isfinite(c)):
        raise BRDFKitError(f"the ABC curve needs B > 0 and C > 0, got B={b:g}, C={c:g}")
    return b, c


def smooth_normalization(b, c) -> float:
    """N_S(B, C) = ∫ (1 + B |p|²)^(-C) dA over the unit disc = π ∫_0^1 (1 + B s)^(-C) ds
    = π ((1+B)^(1-C) - 1) / (B (1-C)) (π ln(1+B) / B at C = 1)."""
    b, c = _checked(b, c)
    return math.pi * _power_integral(1.0 - c, math.log1p(b)) / b


def abc_mass(b, c) -> float:
    """∫ (1 + B (1 - cos θh))^(-C) dω_h over the hemisphere = 2π ∫_0^1 (1 + B t)^(-C) dt
    (the normalization of the density that :class:`LowMicrofacet` samples h with)."""
    return 2.0 * smooth_normalization(b, c)


def abc_normalization(b, c) -> float:
    """N_D(B, C) = ∫ (1 + B (1 - cos θh))^(-C) cos θh dω_h = 2π ∫_0^1 (1 + B t)^(-C)(1 - t) dt
    = 2π [(B+1) J(1-C) - J(2-C)] / B², J(p) = ∫_1^{1+B} x^(p-1) dx (x = 1 + B t). The
    difference loses about log10(2/B) digits for B < 1: none that matter above B = 1e-3."""
    b, c = _checked(b, c)
    lb = math.log1p(b)
    return (2.0 * math.pi * ((b + 1.0) * _power_integral(1.0 - c, lb)
                             - _power_integral(2.0 - c, lb)) / (b * b))


def _fresnel(cos_d, eta: float) -> np.ndarray:
    """Cook & Torrance's unpolarized dielectric reflectance (g² = η² + c² - 1), which for
    η >= 1 (the declared bounds) is the exact (Rs + Rp)/2 of brdfkit.terms.fresnel."""
    rs, rp = dielectric_rs_rp(np.clip(cos_d, 0.0, 1.0), float(eta))
    return 0.5 * (rs + rp)


def _spec_b(default):
    return ParameterSpec("b", default, (1e-3, 1e8), log=True,
                         doc="the paper's B: the ABC curve's width, 1/B its squared "
                             "half-width (larger is sharper)")


def _spec_c(default):
    return ParameterSpec("c", default, (1e-3, 10.0), log=True,
                         doc="the paper's C: the ABC curve's fall-off exponent (smaller "
                             "is a longer tail)")


ETA_LOW = ParameterSpec("eta", 1.5, (1.0, 100.0), log=True,
                        doc="the paper's eta: the index of refraction of the Fresnel factor "
                            "(real, shared by the bands)")


# the smooth-surface model ---------------------------------------------------------------
def _low_smooth(a, b, p, bbm_literal):
    """Löw et al. 2012 ``LowSmooth(A, B, C, eta)`` (bbm lowsmooth.h: f = A (1 + B |Dp|²)^(-C)
    F(θd)) with Lambertian albedo a: ``lambert+low-smooth`` with ks = A N_S(B, C), the albedo
    and A in the file's units, which include the MERL channel scales (``published_in_table_units``);
    bbm's code and the paper read the same (``bbm_literal`` changes nothing)."""
    ks = np.asarray(p["A"], dtype=np.float64) * smooth_normalization(p["B"], p["C"])
    return make_model("lambert+low-smooth", {"albedo": a, "ks": ks, "b": p["B"],
                                             "c": p["C"], "eta": p["eta"]})


@register
class LowSmooth(BRDFModel):
    """Löw et al.'s smooth-surface BRDF: the ABC spectrum of Rayleigh-Rice scattering.

    A lobe about the mirror direction in the plane of projected directions, shaped by the
    ABC (K-correlation) surface spectrum of Rayleigh-Rice theory, times a Fresnel factor
    [1]_; the diffuse term is a separate Lambertian (``lambert+low-smooth``).

    Notes
    -----
    With Ip, Op the projections of wi, wo on the surface plane (their x, y), the paper's
    smooth-surface model (Eqs. 10, 12 and 14, as bbm's lowsmooth.h evaluates them) is

        f = A S(|Dp|) Q,   S = (1 + B |Dp|²)^(-C),   |Dp|² = |Ip + Op|²   (Eqs. 10, 12)
        Q = F(θd),   cos θd = sqrt(1 - |Ip - Op|² / 4)                    (Eq. 14)

    with F the unpolarized dielectric Fresnel reflectance of index η in Cook & Torrance's
    form (exact for η >= 1). |Dp| is the distance from the mirror direction in the
    projected disc (0 at the mirror direction): Rayleigh-Rice's spatial frequency times the
    wavelength; the paper folds the wavelength and the exponent (C+1)/2 of Church's
    S(f) = A / (1 + B f²)^((C+1)/2) into its B and C. Q stands for Rayleigh-Rice's
    polarization factor, approximated by the Fresnel reflectance at the projected θd (the
    mirror direction's cos θd is cos θi). There is no obliquity factor cos θi cos θo of
    Rayleigh-Rice's, and bbm evaluates the model's geometric factor as G = 1 (so do we); A
    absorbs the constants.

    Normalization: the paper's A is a free spectral scale; S is not normalized. We write
    f = ks S Q / N_S(B, C) with N_S = ∫_disc S(|p|) dA = π ((1+B)^(1-C) - 1) / (B(1-C))
    (π ln(1+B)/B at C = 1): the directional albedo ∫ f cos θi dωi = ∫_disc f dA is then
    ks ⟨Q⟩ at normal incidence, and the paper's A is ks / N_S (ks = A N_S), which keeps the
    lobe's energy fixed while a fit moves B and C. bbm's approximate reflectance
    2π A R0 ((1+B)^(1-C) - 1)/(2B(1-C)) is ks R0 in this form. At any other incidence the
    disc is off-centre from the lobe's peak and the integral of the radially decreasing S
    over it is smaller (Anderson's inequality), so the albedo is at most ks max Q <= ks.
    f depends on Ip + Op and |Ip - Op| only: reciprocal.

    Sampling (the paper's Eqs. 17-22 as bbm implements them, the lobe with C = 1 as the
    proposal): the projected point p = Ip is drawn in the unit disc with density
    M_d / (1 + B |p + Op|²), M_d = B / (π ln((1 + B(1-ro²) + sqrt(1 + 2B(1+ro²) +
    B²(1-ro²)²)) / 2)) (Eq. 19), ro = |Op|: its radius from E = 2 exp(u0 B / (π M_d))
    (Eq. 22), ri² = (E-2)(E + 2B ro²) / (2 E B) (Eq. 20), its azimuth about -Op from
    2 atan(tan(π(u1 - 1/2)) sqrt((1 + B(ri-ro)²) / (1 + B(ri+ro)²))) (Eq. 21); then
    pdf(wi) = cos θi M_d / (1 + B |Ip + Op|²) per solid angle (Eqs. 17-18), exactly the
    density of the sampler for every C.

    Published fits: bbm's ``LowSmooth(A, B, C, eta)`` is this model with ks = A N_S(B, C),
    b = B, c = C, eta = η; A is a colour scale (a bbm Spectrum) in the units of the fit's
    Lambertian albedo, which for Löw et al.'s fits already include the MERL channel scales
    (``published_in_table_units``): neither is scaled again. B, C, η are scalars there as here.
    """

    name = "low-smooth"
    published_fits = {"LowSmooth": _low_smooth}
    published_in_table_units = frozenset(published_fits)
    family = "physically based"
    diffuse_partner = "lambert"
    title = "Löw smooth surface (ABC)"
    reference = ("J. Löw, J. Kronander, A. Ynnerman, J. Unger, 2012, BRDF Models for Accurate "
                 "and Efficient Rendering of Glossy Surfaces, ACM Transactions on Graphics 31(1)")
    doi = "10.1145/2077341.2077350"
    reciprocal = True
    energy_conserving = True
    energy_note = ("for ks <= 1: the albedo is at most ks max F (ks exactly at normal incidence "
                   "with F = 1); at the defaults (ks 1, eta 1.5) it is 0.040 at normal "
                   "incidence, rising to 0.084 at 89.5 deg; the lobes of the published fits "
                   "reach 0.34 (polyethylene, 89.5 deg)")
    normalization = ("paper: f = A (1 + B |Dp|^2)^-C F, A unnormalized; implemented: f = ks "
                     "(1 + B |Dp|^2)^-C F / N_S, N_S = pi ((1+B)^(1-C) - 1)/(B (1-C)) (the "
                     "curve's integral over the projected disc); A = ks / N_S")
    parameter_specs = (
        ParameterSpec("ks", 1.0, (0.0, 100.0), spectral=True,
                      doc="spectral scale of the normalized lobe (the paper's A times N_S)"),
        _spec_b(100.0), _spec_c(1.0), ETA_LOW,
    )

    def _eval(self, wi, wo, bands, p):
        b, c = p["b"], p["c"]
        sx, sy = wi[..., 0] + wo[..., 0], wi[..., 1] + wo[..., 1]
        dx, dy = wi[..., 0] - wo[..., 0], wi[..., 1] - wo[..., 1]
        s = (1.0 + b * (sx * sx + sy * sy)) ** -c
        cos_d = np.sqrt(np.maximum(1.0 - 0.25 * (dx * dx + dy * dy), 0.0))
        lobe = s * _fresnel(cos_d, p["eta"])
        return (np.asarray(p["ks"]) / smooth_normalization(b, c)) * lobe[..., None]

    def _eval_compiled(self, wi, wo, bands, p):
        """:meth:`_eval` in one compiled pass (:func:`_low_smooth_kernel`)."""
        real, b, c = wi.dtype.type, p["b"], p["c"]
        scale = kernels.band_factor(np.asarray(p["ks"]) / smooth_normalization(b, c),
                                    len(bands), real)
        return kernels.run_pairs(_kernels()[0], wi, wo, len(bands), scale, real(b), real(c),
                                 real(p["eta"]))

    # sampling: the paper's disc sampler (class doc) -------------------------------------
    def _disc(self, wo):
        """(B, ro² = sin²θo, L1) for outgoing directions wo, L1 = ∫_disc dA / (1 + B |p +
        Op|²) times B/π = ln((1 + B cos²θo + sqrt(1 + 2B(1 + ro²) + B² cos⁴θo)) / 2), so that
        M_d = B / (π L1) (Eq. 19)."""
        b = float(self.params["b"])
        ro2 = np.minimum(wo[..., 0] ** 2 + wo[..., 1] ** 2, 1.0)
        cos2 = wo[..., 2] ** 2
        q1_minus_1 = 2 * b * (1 + ro2) + (b * cos2) ** 2
        # L1 = ln((1 + B cos²θo + sqrt(q1)) / 2), written with log1p for small B
        l1 = np.log1p(0.5 * (b * cos2 + q1_minus_1 / (np.sqrt(1.0 + q1_minus_1) + 1.0)))
        return b, ro2, l1

    def sample(self, wo, u):
        wo = np.asarray(wo, dtype=np.float64)
        u = np.asarray(u, dtype=np.float64)
        b, ro2, l1 = self._disc(wo)
        e = 2.0 * np.exp(u[..., 0] * l1)
        ri2 = np.clip(np.expm1(u[..., 0] * l1) * (e + 2 * b * ro2) / (e * b), 0.0, 1.0)
        ri, ro = np.sqrt(ri2), np.sqrt(ro2)
        k = np.sqrt((1 + b * (ri - ro) ** 2) / (1 + b * (ri + ro) ** 2))
        phi = (np.arctan2(-wo[..., 1], -wo[..., 0])
               + 2.0 * np.arctan(k * np.tan(np.pi * (u[..., 1] - 0.5))))
        wi = np.stack([ri * np.cos(phi), ri * np.sin(phi), np.sqrt(1.0 - ri2)], -1)
        return wi, self.pdf(wi, wo)

    def pdf(self, wi, wo):
        wi, wo = np.asarray(wi, dtype=np.float64), np.asarray(wo, dtype=np.float64)
        b, _, l1 = self._disc(wo)
        sx, sy = wi[..., 0] + wo[..., 0], wi[..., 1] + wo[..., 1]
        with np.errstate(divide="ignore", invalid="ignore"):
            p = b / (np.pi * l1) / (1.0 + b * (sx * sx + sy * sy)) * wi[..., 2]
        return np.where((wi[..., 2] > 0) & (wo[..., 2] > 0) & np.isfinite(p), p, 0.0)

    def export_pieces(self):
        """A GGX lobe (approximate): near the mirror direction |Dp|² ≈ 4 sin²θh, so the
        lobe's curvature there is that of GGX with alpha = 1/sqrt(2 B C); scale ks, the
        dielectric Fresnel of η, V-cavity masking."""
        p = self._rgb_values()
        alpha = float(np.clip(1.0 / math.sqrt(2 * p["b"] * p["c"]), 1e-3, 1.0))
        return [pieces.lobe("ggx", alpha, alpha, p["ks"], fresnel="conductor", eta=p["eta"],
                            k=0.0, masking="v-cavity", exact=False,
                            note=f"{self.name}: ABC lobe (B {p['b']:.4g}, C {p['c']:.4g}) as "
                                 f"GGX alpha {alpha:.4g} of the same curvature at its peak "
                                 "(approximate)")]


# the microfacet model -------------------------------------------------------------------
def _low_microfacet(a, b, p, bbm_literal):
    """Löw et al. 2012 ``LowMicrofacetFit(A, B, C, eta)`` (bbm low.h / lowmicrofacet.h: f =
    A D G F / (π cos θi cos θo), D = (1 + B(1 - cos θh))^(-C), V-groove G, Cook-Torrance F;
    the fits carry the 1/π that the paper's Eq. 15 does not) with Lambertian albedo a:
    ``lambert+low-microfacet`` with ks = 4 A N_D(B, C) / π, the albedo and A in the file's
    units (``published_in_table_units``); ``bbm_literal`` changes nothing (the fits' own
    normalization either way)."""
    ks = 4.0 * np.asarray(p["A"], dtype=np.float64) * abc_normalization(p["B"], p["C"]) / np.pi
    return make_model("lambert+low-microfacet", {"albedo": a, "ks": ks,
                                                 "b": p["B"], "c": p["C"], "eta": p["eta"]})


@register
class LowMicrofacet(BRDFModel):
    """Löw et al.'s microfacet BRDF: the ABC curve as a microfacet distribution.

    The ABC curve of the smooth-surface model, in 1 - cos θh, as the distribution of
    mirror microfacets, with V-groove shadowing and the dielectric Fresnel factor [1]_; the
    diffuse term is a separate Lambertian (``lambert+low-microfacet``).

    Notes
    -----
    The paper's microfacet model (Eq. 15; bbm lowmicrofacet.h, include/ndf/low.h) is

        f = A D(h) G(wi, wo, h) F(wi·h) / (cos θi cos θo),   D = (1 + B (1 - cos θh))^(-C),

    h the half vector, G the V-groove (Torrance-Sparrow / Cook-Torrance) shadowing-masking
    min(1, 2 cos θh cos θi / (wi·h), 2 cos θh cos θo / (wo·h)) and F Cook & Torrance's
    unpolarized dielectric Fresnel reflectance of index η (exact for η >= 1). The published
    fits (bbm ``LowMicrofacetFit``) divide this by π besides: bbm notes that the paper's
    Eq. 15 has no normalization factor and the supplemental fits include π.

    Normalization: the paper's D is not normalized and A is a free spectral scale. We
    write the physical form (Walter et al. 2007 Eq. 20)

        f = ks F D_n G / (4 cos θi cos θo),   D_n = D / N_D,
        N_D = ∫ D cos θh dω_h = 2π [(B+1) J(1-C) - J(2-C)] / B²,  J(p) = ((1+B)^p - 1)/p,

    so that ∫ D_n cos θh dω_h = 1 and ks = 1 is the physical lobe; the fits' A (with 1/π)
    is ks = 4 A N_D / π, the paper's (without) ks = 4 A N_D. With the V-groove G and
    F <= 1, the directional albedo is at most ks. Symmetric in wi and wo: reciprocal.

    Sampling (bbm ndf/low.h, closed form): h with density D / ∫ D dω_h, ∫ D dω_h =
    2π J(1-C)/B, by inverting its CDF in x = 1 + B(1 - cos θh): x = (1 + u0((1+B)^(1-C) -
    1))^(1/(1-C)) ((1+B)^u0 at C = 1), φh = 2π u1; wi = 2 (wo·h) h - wo, p(wi) = p(h) /
    (4 wo·h). A wi below the horizon keeps its density (f = 0 there).

    Published fits: bbm's ``LowMicrofacetFit(A, B, C, eta)`` is this model with ks =
    4 A N_D(B, C) / π, b = B, c = C, eta = η, A (a colour scale) and the Lambertian albedo
    in the file's units, which include the MERL channel scales (``published_in_table_units``).
    """

    name = "low-microfacet"
    published_fits = {"LowMicrofacetFit": _low_microfacet}
    published_in_table_units = frozenset(published_fits)
    family = "physically based"
    diffuse_partner = "lambert"
    title = "Löw microfacet (ABC distribution)"
    reference = LowSmooth.reference
    doi = LowSmooth.doi
    reciprocal = True
    energy_conserving = True
    energy_note = ("for ks <= 1 (normalized D, V-groove masking, F <= 1); at the defaults "
                   "(ks 1, eta 1.5) the albedo is 0.032 at normal incidence, rising to 0.40 at "
                   "89.5 deg; the lobes of the published fits reach 0.72 (red-metallic-paint, "
                   "89.5 deg); multiple scattering is lost")
    normalization = ("paper (Eq. 15): f = A D G F / (cos_i cos_o), D = (1 + B (1 - cos_h))^-C "
                     "unnormalized, the published fits with a further 1/pi; implemented: f = "
                     "ks F D G / (4 N_D cos_i cos_o), N_D = int D cos_h dw (so D / N_D is "
                     "normalized); fits' A = pi ks / (4 N_D)")
    parameter_specs = (
        ParameterSpec("ks", 1.0, (0.0, 100.0), spectral=True,
                      doc="spectral scale of the lobe (1 = the physical model; the fits' A "
                          "times 4 N_D / pi)"),
        _spec_b(100.0), _spec_c(1.0), ETA_LOW,
    )

    def _eval(self, wi, wo, bands, p):
        b, c = p["b"], p["c"]
        hx, hy, hz = wi[..., 0] + wo[..., 0], wi[..., 1] + wo[..., 1], wi[..., 2] + wo[..., 2]
        hxy2 = hx * hx + hy * hy
        n = np.sqrt(hxy2 + hz * hz)  # |wi + wo| = 2 cos θd
        cos_h, cos_d = hz / n, 0.5 * n
        one_minus = hxy2 / (n * (n + hz))  # 1 - cos θh, without cancellation
        ci, co = wi[..., 2], wo[..., 2]
        lobe = ((1.0 + b * one_minus) ** -c * v_cavity_g(cos_h, cos_d, ci, co)
                * _fresnel(cos_d, p["eta"]) / (ci * co))
        lobe = np.where(np.isfinite(lobe) & (cos_h > 0), lobe, 0.0)
        return (np.asarray(p["ks"]) / (4.0 * abc_normalization(b, c))) * lobe[..., None]

    def _eval_compiled(self, wi, wo, bands, p):
        """:meth:`_eval` in one compiled pass (:func:`_low_microfacet_kernel`)."""
        real, b, c = wi.dtype.type, p["b"], p["c"]
        scale = kernels.band_factor(np.asarray(p["ks"]) / (4.0 * abc_normalization(b, c)),
                                    len(bands), real)
        return kernels.run_pairs(_kernels()[1], wi, wo, len(bands), scale, real(b), real(c),
                                 real(p["eta"]))

    # sampling ---------------------------------------------------------------------------
    def _sample_h(self, u):
        b, c = _checked(self.params["b"], self.params["c"])
        p, lb = 1.0 - c, math.log1p(b)
        log_x = u[..., 0] * lb if p == 0 else np.log1p(u[..., 0] * math.expm1(p * lb)) / p
        t = np.clip(np.expm1(log_x) / b, 0.0, 1.0)  # 1 - cos θh
        sin_h = np.sqrt(t * (2.0 - t))
        phi = 2 * np.pi * u[..., 1]
        return np.stack([sin_h * np.cos(phi), sin_h * np.sin(phi), 1.0 - t], -1)

    def _pdf_h(self, h):
        b, c = _checked(self.params["b"], self.params["c"])
        one_minus = (h[..., 0] ** 2 + h[..., 1] ** 2) / (1.0 + h[..., 2])
        return np.where(h[..., 2] > 0, (1.0 + b * one_minus) ** -c / abc_mass(b, c), 0.0)

    def sample(self, wo, u):
        wo = np.asarray(wo, dtype=np.float64)
        wi = reflect(wo, self._sample_h(np.asarray(u, dtype=np.float64)))
        return wi, self.pdf(wi, wo)

    def pdf(self, wi, wo):
        wi, wo = np.asarray(wi, dtype=np.float64), np.asarray(wo, dtype=np.float64)
        h = upper_half_vector(wi, wo)
        with np.errstate(all="ignore"):
            p = self._pdf_h(h) * half_vector_jacobian(wi, wo, h)
        return np.where(np.isfinite(p) & (h[..., 2] > 0) & (wo[..., 2] > 0), p, 0.0)

    def export_pieces(self):
        """A GGX lobe (approximate): D ≈ (1 + B θh²/2)^(-C) near its peak has the curvature
        of GGX with alpha = 2/sqrt(B C); scale ks, the dielectric Fresnel of η, V-cavity
        masking."""
        p = self._rgb_values()
        alpha = float(np.clip(2.0 / math.sqrt(p["b"] * p["c"]), 1e-3, 1.0))
        return [pieces.lobe("ggx", alpha, alpha, p["ks"], fresnel="conductor", eta=p["eta"],
                            k=0.0, masking="v-cavity", exact=False,
                            note=f"{self.name}: ABC distribution (B {p['b']:.4g}, C "
                                 f"{p['c']:.4g}) as GGX alpha {alpha:.4g} of the same "
                                 "curvature at its peak (approximate)")]


# compiled kernels (brdfkit.parallel.compile_kernels; the calling convention of
# kernels.run_pairs): each is the ``_eval`` above on one pair at a time ---------------------
prange = range  # numba's prange in the compiled namespace


def dielectric_mean(c, eta, real):
    """(Rs + Rp) / 2 of brdfkit.terms.fresnel at cos θ = c clipped to [0, 1] (:func:`_fresnel`)."""
    rs, rp = dielectric_rs_rp(min(max(c, real(0)), real(1)), eta, real)
    return real(0.5) * (rs + rp)


def _low_smooth_kernel(wi, wo, scale, b, c, eta, out, tol, real):
    """scale (1 + B |Ip + Op|²)^(-C) F(θd) (:meth:`LowSmooth._eval`), 0 below the horizon."""
    pairs, nb = U(wi.shape[0] // 3), U(scale.shape[0])
    tasks = (pairs + U(BLOCK - 1)) // U(BLOCK)
    not_units = np.zeros(tasks, real)
    for task in prange(tasks):
        bad = real(0)
        start = task * U(BLOCK)
        for p in range(start, min(pairs, start + U(BLOCK))):
            i = U(3) * p
            sx, sy = wi[i] + wo[i], wi[i + U(1)] + wo[i + U(1)]
            dx, dy = wi[i] - wo[i], wi[i + U(1)] - wo[i + U(1)]
            s = real(1) / power(real(1) + b * (sx * sx + sy * sy), c, real)
            cos_d = np.sqrt(max(real(1) - real(0.25) * (dx * dx + dy * dy), real(0)))
            lobe = s * dielectric_mean(cos_d, eta, real)
            above = (wi[i + U(2)] > real(0)) & (wo[i + U(2)] > real(0))
            bad += not_unit(wi, i, tol, real) + not_unit(wo, i, tol, real)
            for k in range(nb):
                out[p * nb + k] = scale[k] * lobe if above else real(0)
        not_units[task] = bad
    return int(not_units.sum())


def _low_microfacet_kernel(wi, wo, scale, b, c, eta, out, tol, real):
    """scale D G F / (cos θi cos θo) with D = (1 + B (1 - cos θh))^(-C)
    (:meth:`LowMicrofacet._eval`), 0 below the horizon or where it is not finite."""
    pairs, nb = U(wi.shape[0] // 3), U(scale.shape[0])
    tasks = (pairs + U(BLOCK - 1)) // U(BLOCK)
    not_units = np.zeros(tasks, real)
    for task in prange(tasks):
        bad = real(0)
        start = task * U(BLOCK)
        for p in range(start, min(pairs, start + U(BLOCK))):
            i = U(3) * p
            ci, co = wi[i + U(2)], wo[i + U(2)]
            hx, hy, hz = wi[i] + wo[i], wi[i + U(1)] + wo[i + U(1)], ci + co
            hxy2 = hx * hx + hy * hy
            n = np.sqrt(hxy2 + hz * hz)
            cos_h, cos_d = hz / n, real(0.5) * n
            one_minus = hxy2 / (n * (n + hz))
            lobe = (real(1) / power(real(1) + b * one_minus, c, real)
                    * v_cavity_g(cos_h, cos_d, ci, co, real)
                    * dielectric_mean(cos_d, eta, real) / (ci * co))
            ok = (abs(lobe) < real(np.inf)) & (cos_h > real(0)) & (ci > real(0)) & (co > real(0))
            bad += not_unit(wi, i, tol, real) + not_unit(wo, i, tol, real)
            for k in range(nb):
                out[p * nb + k] = scale[k] * lobe if ok else real(0)
        not_units[task] = bad
    return int(not_units.sum())


@functools.cache
def _kernels():
    """(low-smooth, low-microfacet) kernels, compiled (or loaded from numba's disk cache)
    on the first call."""
    from brdfkit.parallel import FAST_MATH, compile_kernels

    return compile_kernels(globals(), [_low_smooth_kernel, _low_microfacet_kernel],
                           inline=[not_unit, power, dielectric_rs_rp, v_cavity_g,
                                   dielectric_mean],
                           fastmath=FAST_MATH - {"reassoc"}, rows=3)
