"""Burley's Disney "principled" BRDF (the class docstring has the formulas)."""

from __future__ import annotations

import functools
from functools import lru_cache

import numpy as np

from brdfkit.geometry.mixture import mixture_sample
from brdfkit.geometry.quadrature import cosine_hemisphere, cosine_hemisphere_pdf
from brdfkit.geometry.vectors import reflect
from brdfkit.models import kernels, pieces
from brdfkit.models.base import BRDFModel, resolve_values
from brdfkit.models.kernels import BLOCK, U, not_unit
from brdfkit.models.lobes import half_vector_jacobian, upper_half_vector
from brdfkit.models.registry import register
from brdfkit.params import ParameterSpec
from brdfkit.spectral.bands import Bands
from brdfkit.spectral.colorimetry import spectrum_to_xyz
from brdfkit.terms.distribution import GGX
from brdfkit.terms.fresnel import dielectric, dielectric_rs_rp

LUMINANCE_RGB = {"disney": (0.3, 0.6, 0.1), "rec709": (0.212671, 0.715160, 0.072169)}
"""Luminance weights on linear RGB: the BRDF Explorer shader's approximation, and the
Rec. 709 / sRGB Y row (Mitsuba 3's ``luminance``)."""

ALPHA_MIN = 1e-3
"""The shader's floor on the specular alphas, max(0.001, ...)."""

CLEARCOAT_G_ALPHA = 0.25
"""The clearcoat's fixed GGX G roughness (the shader's ``smithG_GGX(., .25)``: α = 0.25)."""


def specular_alphas(roughness, anisotropic) -> tuple[float, float]:
    """(αx, αy) of the primary lobe: α = roughness², aspect = sqrt(1 - 0.9 anisotropic),
    αx = max(0.001, α/aspect), αy = max(0.001, α aspect) (the notes' addendum)."""
    aspect = np.sqrt(1.0 - 0.9 * anisotropic)
    a = roughness * roughness
    return max(ALPHA_MIN, a / aspect), max(ALPHA_MIN, a * aspect)


def clearcoat_alpha(gloss) -> float:
    """The GTR1 α of the clearcoat: mix(0.1, 0.001, clearcoat_gloss)."""
    return 0.1 + (0.001 - 0.1) * gloss


def specular_eta(specular):
    """The dielectric index whose normal reflectance is 0.08 specular:
    ((η - 1)/(η + 1))² = 0.08 s, η = 2 / (1 - sqrt(0.08 s)) - 1 (Mitsuba 3's mapping)."""
    return 2.0 / (1.0 - np.sqrt(0.08 * np.asarray(specular, dtype=np.float64))) - 1.0


@lru_cache(maxsize=64)
def _spectral_luminance_weights(nm: tuple[float, ...]) -> np.ndarray:
    """Weights w (nb,) with Σ w c = the CIE Y of reflectance c under D65 (a flat c gives
    c); uniform weights where the grid lies outside the observer's range."""
    bands = Bands.wavelengths(nm)
    with np.errstate(all="ignore"):
        w = spectrum_to_xyz(np.eye(len(nm)), bands, "D65")[:, 1]
    return w if np.all(np.isfinite(w)) and w.sum() > 0 else np.full(len(nm), 1.0 / len(nm))


def luminance_weights(kind: str, bands: Bands) -> np.ndarray:
    """The weights of the luminance that normalizes the tints (class doc)."""
    if bands.is_rgb:
        return np.asarray(LUMINANCE_RGB[kind])
    return _spectral_luminance_weights(bands.nm)


def tint_color(base, kind: str, bands: Bands) -> np.ndarray:
    """C_tint = base / lum(base), 1 where the luminance is 0 (hue and saturation only)."""
    base = np.broadcast_to(np.asarray(base, dtype=np.float64), (len(bands),))
    lum = float(base @ luminance_weights(kind, bands))
    return base / lum if lum > 0 else np.ones(len(bands))


# elementwise formulas (numpy arrays or numba scalars, constants through ``real``, as in
# brdfkit.terms.fresnel), read by Disney._eval and compiled in its kernel
def _schlick_weight(c, real=np.float64):
    """Schlick's weight (1 - c)⁵, 1 - c clipped to [0, 1]."""
    m = np.minimum(np.maximum(real(1) - c, real(0)), real(1))
    m2 = m * m
    return m2 * m2 * m


def _visibility(x, y, z, ax, ay, real=np.float64):
    """G1(w) / (2 cos θ) of GGX for w = (x, y, z), 1 / (z + sqrt((αx x)² + (αy y)² + z²)):
    the shader's smithG_GGX_aniso (smithG_GGX where αx = αy), finite at grazing."""
    ax_x, ay_y = ax * x, ay * y
    return real(1) / (z + np.sqrt(ax_x * ax_x + ay_y * ay_y + z * z))


def _gtr1(cos_h, alpha, real=np.float64):
    """The normalized GTR1 distribution, Eq. (4) of the notes' appendix B.2."""
    a2 = alpha * alpha
    return (a2 - real(1)) / (real(np.pi) * np.log(a2)
                             * (real(1) + (a2 - real(1)) * cos_h * cos_h))


def _gtr1_sample(u, alpha):
    """Half vectors with density D_GTR1(h) cos θh: φ = 2π ξ1 (Eq. 2), cos θh =
    sqrt((1 - (α²)^(1-ξ2)) / (1 - α²)) (Eq. 5)."""
    a2 = alpha * alpha
    cos2 = np.clip((1.0 - a2 ** (1.0 - u[..., 1])) / (1.0 - a2), 0.0, 1.0)
    sin_t = np.sqrt(1.0 - cos2)
    phi = 2 * np.pi * u[..., 0]
    return np.stack([sin_t * np.cos(phi), sin_t * np.sin(phi), np.sqrt(cos2)], -1)


def _colours(p, bands) -> tuple[np.ndarray, tuple[float, float]]:
    """The colours c_k (4, nb) of f = Σ_k s_k c_k (:meth:`Disney._eval`): the diffuse
    (1 - m) C/π, the sheen colour, the F0 share (1 - FH) and 1 (what reaches 1 at grazing);
    and the weights of F_exact and FH in that last factor with fresnel=dielectric."""
    base = np.broadcast_to(np.asarray(p["base_color"], dtype=np.float64), (len(bands),))
    m, st = p["metallic"], p["specular_tint"]
    tint = tint_color(base, p["luminance"], bands)
    colors = np.zeros((4, len(bands)))
    colors[0] = ((1.0 - m) / np.pi) * base
    colors[1] = (1.0 - m) * p["sheen"] * (1.0 + p["sheen_tint"] * (tint - 1.0))
    f0_dielectric = 0.08 * p["specular"]
    if p["fresnel"] == "schlick":  # F0 = C_spec0, tinted dielectric and metal
        colors[2] = (1.0 - m) * (f0_dielectric * (1.0 + st * (tint - 1.0))) + m * base
    else:  # R0: the tinted dielectric and metallic normal reflectances
        colors[2] = (1.0 - m) * st * f0_dielectric * tint + m * base
    colors[3] = 1.0
    return colors, ((1.0 - m) * (1.0 - st), (1.0 - m) * st + m)


@register
class Disney(BRDFModel):
    """Burley's Disney "principled" BRDF.

    One base colour and ten scalar parameters [1]_ (§5.2): a retro-reflective diffuse
    term, an anisotropic GTR2 (GGX) specular lobe blended between dielectric and metal,
    a sheen lobe for cloth and a GTR1 clearcoat lobe; ``subsurface`` blends the diffuse
    shape toward a Hanrahan-Krueger-like one. As in Disney's reference shader (BRDF
    Explorer ``disney.brdf``), which the notes' formulas leave partly implicit.

    Notes
    -----
    With l = wi, v = wo, h their half vector, θd the angle between l and h, FL, FV, FH the
    Schlick weights (1 - cos)⁵ of cos θl, cos θv, cos θd, C the base colour (linear, as
    given: no gamma), m = metallic:

        f = (1 - m) [C/π mix(Fd, ss, subsurface) + f_sheen] + f_spec + f_coat

    - Diffuse (§5.3): Fd = (1 + (F_D90 - 1) FL)(1 + (F_D90 - 1) FV), F_D90 = 0.5 +
      2 roughness cos²θd. Subsurface (§5.3, shader): ss = 1.25 [Fss (1/(cos θl + cos θv)
      - 0.5) + 0.5], Fss = (1 + (F_SS90 - 1) FL)(1 + (F_SS90 - 1) FV), F_SS90 =
      roughness cos²θd.
    - Sheen (addendum "Sheen details"): f_sheen = sheen FH C_sheen, C_sheen =
      mix(1, C_tint, sheen_tint) (no 1/π, as in the shader).
    - Specular (§5.4-5.6, Appendix B.2): f_spec = F D G / (4 cos θl cos θv), D the
      anisotropic GTR2 of Eq. (13), 1/(π αx αy ((h·x)²/αx² + (h·y)²/αy² + (h·n)²)²),
      α = roughness², aspect = sqrt(1 - 0.9 anisotropic), αx = max(0.001, α/aspect), αy =
      max(0.001, α aspect) (addendum "Anisotropic specular details"; x is the tangent).
      F = Schlick (§5.5) F0 + (1 - F0) FH with F0 = C_spec0 = mix(0.08 specular
      mix(1, C_tint, specular_tint), C, m) (``specular`` maps [0, 1] to a normal
      reflectance of [0, 0.08], §5.4). ``masking`` picks G:
      ``remapped`` (default, §5.6 as printed in 2012): the separable Smith G of GGX
      (Walter 2007) G1(l) G1(v), isotropic, of α_g = (0.5 + roughness/2)²;
      ``smith`` (the notes' 2014 addendum "Specular G revisited", following Heitz 2014,
      and today's disney.brdf): the separable anisotropic Smith G1(l) G1(v) of αx, αy.
    - Clearcoat (§5.4, §5.6): f_coat = 0.25 clearcoat F_c D_c G_c / (4 cos θl cos θv), D_c
      the GTR1 of Eq. (4) with α_c = mix(0.1, 0.001, clearcoat_gloss), F_c = Schlick with
      F0 = 0.04 (IOR 1.5), G_c the separable isotropic Smith GGX G of α = 0.25 (the
      notes: "fixed roughness of 0.25"; the shader passes 0.25 as α).
    - C_tint = C / lum(C) (1 where lum(C) = 0). ``luminance``: ``disney`` (default) is the
      shader's 0.3 R + 0.6 G + 0.1 B; ``rec709`` the sRGB Y row 0.2127 R + 0.7152 G +
      0.0722 B (Mitsuba 3's). On a wavelength grid both are the CIE 1931 Y of C as a
      reflectance under D65 (a flat C gives lum = C), of which the RGB weights are
      approximations; the choice matters on RGB bands only.
    - ``fresnel``: ``schlick`` (default, §5.5) as above; ``dielectric`` is Mitsuba 3's
      ``principled``: the untinted dielectric share (1 - m)(1 - specular_tint) of F uses
      the exact dielectric reflectance of η = 2/(1 - sqrt(0.08 specular)) - 1 (the index
      whose normal reflectance is 0.08 specular), the tinted and metallic shares keep
      Schlick.

    Mitsuba 3's ``principled`` (3.9, its reflection: spec_trans = 0) is this model with
    masking=smith, fresnel=dielectric, luminance=rec709 and ``subsurface`` as its
    ``flatness``, except that its clearcoat lacks the 1/(4 cos θl cos θv) (it evaluates
    0.25 clearcoat F_c D_c G1(l) G1(v)); specular = 0 gives it η = 1, which switches its
    whole specular lobe off, metallic part included; its spectral variants estimate the
    tints' luminance from the sampled wavelengths; its defaults differ (base_color 0.5,
    sheen_tint 0, clearcoat_gloss 0). It writes the diffuse as Burley 2015's f_diff +
    f_retro, algebraically the product Fd above. The shader's baseColor is a monitor
    colour (pow 2.2 in ``mon2lin``); ``base_color`` here is linear.

    ``diffuse_parameter`` is None: a fit's setup fixes that parameter at 0 to drop a
    duplicate diffuse term, and no parameter scales this diffuse term alone (base_color
    is also the metal's F0 and the tint colour; 1 - metallic also scales the sheen).
    ``family`` is empirical: the notes call the model "principled" rather than physical,
    the diffuse, sheen and clearcoat are fits to the MERL data and to artists' taste.

    Every term is symmetric in l and v (θd, h and the product forms), so f is reciprocal.
    It is not energy conserving: the retro-reflective diffuse factor reaches 2.5² at
    grazing, sheen and clearcoat add energy on top of the base layer ("we don't subtract
    any energy from the base layer", §5.4), and the diffuse ignores the energy the
    specular took. Measured directional albedos (tests/models/test_disney.py): in the
    class attribute ``energy_note``.

    Sampling: a mixture of cosine-weighted directions (diffuse, subsurface, sheen), GGX
    visible normals of αx, αy (Heitz 2018; the specular) and h from D_GTR1(h) cos θh
    (Eqs. 2, 5; the clearcoat), each wi = 2 (wo·h) h - wo; weights (1 - m)(mean C + 0.1
    sheen), mean C_spec0 + 0.05 and 0.0225 clearcoat (RGB means; each about its lobe's
    albedo); pdf = Σ w_k p_k exactly, with p(wi) = p_h(h) / (4 |wo·h|).
    """

    name = "disney"
    title = "Disney principled BRDF (Burley 2012)"
    reference = ("B. Burley, 2012, Physically-Based Shading at Disney, SIGGRAPH 2012 Course: "
                 "Practical Physically Based Shading in Film and Game Production (course "
                 "notes, revised 2014; reference shader disney.brdf of Disney's BRDF "
                 "Explorer)")
    family = "empirical"
    has_diffuse = True
    diffuse_parameter = None
    lambertian_diffuse = False  # Burley's retro-reflective diffuse
    isotropic_ties = {"anisotropic": "0"}
    reciprocal = True
    energy_conserving = False
    energy_note = (
        "it is not: directional albedo by quadrature, max over RGB and incidence 0-89 deg: "
        "0.58 at the defaults; 1.09 at base_color 1; 1.57 at base_color 1, roughness 1 "
        "(retro-reflection); 1.38 with subsurface 1; 1.65 with sheen 1 at roughness 1; 1.77 "
        "with base_color 1, roughness 1, specular 2, sheen 1, clearcoat 1; a white metal "
        "stays <= 1 with masking smith, but the 2012 remapped isotropic G on an anisotropic "
        "D reaches 1.56 (roughness 1, anisotropic 1, along the tangent at 89 deg)")
    normalization = ("the notes' and shader's: C/pi times the diffuse factors, microfacet "
                     "F D G / (4 cos_l cos_v) with D normalized (int D cos_h dw = 1), "
                     "clearcoat scaled by 0.25 clearcoat, sheen without 1/pi")
    parameter_specs = (
        ParameterSpec("masking", "remapped", choices=("remapped", "smith"),
                      doc="specular G: remapped (2012, isotropic, alpha_g = (0.5 + r/2)^2) or "
                          "smith (2014 addendum, anisotropic alpha_x, alpha_y)"),
        ParameterSpec("fresnel", "schlick", choices=("schlick", "dielectric"),
                      doc="specular F of the untinted dielectric share: Schlick (Burley) or "
                          "the exact dielectric Fresnel (Mitsuba 3)"),
        ParameterSpec("luminance", "disney", choices=tuple(LUMINANCE_RGB),
                      doc="luminance that normalizes the tints on RGB bands: disney "
                          "(0.3, 0.6, 0.1) or rec709 (Mitsuba 3)"),
        ParameterSpec("base_color", 0.5, (0.0, 1.0), spectral=True,
                      doc="base colour C (linear): diffuse albedo, metal F0, tint colour"),
        ParameterSpec("metallic", 0.0, (0.0, 1.0), doc="dielectric (0) to metal (1)"),
        ParameterSpec("subsurface", 0.0, (0.0, 1.0),
                      doc="blend of the diffuse toward the Hanrahan-Krueger-like shape"),
        ParameterSpec("specular", 0.5, (0.0, 2.0),
                      doc="dielectric normal reflectance / 0.08 (0.5: IOR 1.5)"),
        ParameterSpec("specular_tint", 0.0, (0.0, 1.0),
                      doc="tint of the dielectric F0 toward the base hue"),
        ParameterSpec("roughness", 0.5, (np.sqrt(ALPHA_MIN), 1.0), log=True,
                      doc="perceptual roughness r (alpha = r^2; below sqrt(0.001) the "
                          "specular alpha is clamped)"),
        ParameterSpec("anisotropic", 0.0, (0.0, 1.0),
                      doc="anisotropy (aspect sqrt(1 - 0.9 anisotropic); tangent x rougher)"),
        ParameterSpec("sheen", 0.0, (0.0, 1.0), doc="grazing sheen lobe for cloth"),
        ParameterSpec("sheen_tint", 0.5, (0.0, 1.0), doc="tint of the sheen toward the base hue"),
        ParameterSpec("clearcoat", 0.0, (0.0, 1.0), doc="clearcoat lobe (scale 0.25 clearcoat)"),
        ParameterSpec("clearcoat_gloss", 1.0, (0.0, 1.0),
                      doc="clearcoat gloss: GTR1 alpha = mix(0.1, 0.001, gloss)"),
    )

    # evaluation ---------------------------------------------------------------------
    def _eval(self, wi, wo, bands, p):
        """f = Σ_k s_k c_k (below), the reference form of :meth:`_eval_compiled`."""
        r = p["roughness"]
        colors, (w_exact, w_fh) = _colours(p, bands)
        lx, ly, cos_l = wi[..., 0], wi[..., 1], wi[..., 2]
        vx, vy, cos_v = wo[..., 0], wo[..., 1], wo[..., 2]
        hx, hy, hz = lx + vx, ly + vy, cos_l + cos_v
        inv = 1.0 / np.sqrt(hx * hx + hy * hy + hz * hz)
        hx, hy, cos_h = hx * inv, hy * inv, hz * inv
        cos_d = np.minimum((lx * hx + ly * hy + cos_l * cos_h), 1.0)
        fl, fv, fh = _schlick_weight(cos_l), _schlick_weight(cos_v), _schlick_weight(cos_d)
        rc2 = r * cos_d * cos_d

        # f = Σ_k s_k c_k: four direction factors s_k (...) times colours c_k (nb): the
        # diffuse (1 - m) C/π, the sheen colour, the Schlick F0 share (1 - FH) and what
        # reaches 1 at grazing (FH, the exact dielectric share, the clearcoat)
        s = np.empty((*cos_l.shape, 4))

        # diffuse, subsurface and sheen: the (1 - m) share
        fd90m1 = 2.0 * rc2 - 0.5
        shape = (1.0 + fd90m1 * fl) * (1.0 + fd90m1 * fv)
        if p["subsurface"] > 0:
            fss = (1.0 + (rc2 - 1.0) * fl) * (1.0 + (rc2 - 1.0) * fv)
            ss = 1.25 * (fss * (1.0 / (cos_l + cos_v) - 0.5) + 0.5)
            shape = shape + p["subsurface"] * (ss - shape)
        s[..., 0] = shape
        s[..., 1] = fh

        # specular: F D G / (4 cos_l cos_v), G / (4 cos_l cos_v) as visibilities
        ax, ay = specular_alphas(r, p["anisotropic"])
        sx, sy = hx / ax, hy / ay
        t = sx * sx + sy * sy + cos_h * cos_h
        d = 1.0 / ((np.pi * ax * ay) * t * t)
        if p["masking"] == "remapped":
            ag = (0.5 + 0.5 * r) ** 2
            vis = _visibility(lx, ly, cos_l, ag, ag) * _visibility(vx, vy, cos_v, ag, ag)
        else:
            vis = _visibility(lx, ly, cos_l, ax, ay) * _visibility(vx, vy, cos_v, ax, ay)
        dv = d * vis
        if p["fresnel"] == "schlick":  # F = F0 (1 - FH) + FH, F0 = C_spec0 (colors[2])
            grazing = dv * fh
        else:  # F = (1 - m)(1 - st) F_exact + R0 (1 - FH) + (m + (1 - m) st) FH
            exact = dielectric(cos_d, specular_eta(p["specular"]))
            grazing = dv * (w_exact * exact + w_fh * fh)
        s[..., 2] = dv * (1.0 - fh)

        # clearcoat: 0.25 clearcoat F_c D_c G_c / (4 cos_l cos_v)
        if p["clearcoat"] > 0:
            dc = _gtr1(cos_h, clearcoat_alpha(p["clearcoat_gloss"]))
            a = CLEARCOAT_G_ALPHA
            vis_c = _visibility(lx, ly, cos_l, a, a) * _visibility(vx, vy, cos_v, a, a)
            grazing = grazing + (0.25 * p["clearcoat"]) * (0.04 + 0.96 * fh) * dc * vis_c
        s[..., 3] = grazing
        return s @ colors

    def _eval_compiled(self, wi, wo, bands, p):
        """:meth:`_eval` in one compiled pass (:func:`_disney_kernel`), every option."""
        real, nb, r = wi.dtype.type, len(bands), p["roughness"]
        colors, (w_exact, w_fh) = _colours(p, bands)
        ax, ay = specular_alphas(r, p["anisotropic"])
        gx, gy = ((0.5 + 0.5 * r) ** 2,) * 2 if p["masking"] == "remapped" else (ax, ay)
        dielectric_f = p["fresnel"] != "schlick"
        eta = float(specular_eta(p["specular"])) if dielectric_f else 1.0
        return kernels.run_pairs(
            _disney_kernel_compiled(), wi, wo, nb,
            *(kernels.band_factor(c, nb, real) for c in colors[:3]),
            *(real(x) for x in (r, p["subsurface"], ax, ay, np.pi * ax * ay, gx, gy)),
            dielectric_f, *(real(x) for x in (w_exact, w_fh, eta, 0.25 * p["clearcoat"],
                                              clearcoat_alpha(p["clearcoat_gloss"]))))

    # sampling -----------------------------------------------------------------------
    def _sampling(self):
        """(weights (diffuse, specular, clearcoat), GGX of αx, αy, clearcoat α) from the
        current parameters (class doc)."""
        p = resolve_values(dict(self.params.items()), Bands.rgb())
        rgb = Bands.rgb()
        base = np.broadcast_to(np.asarray(p["base_color"], dtype=np.float64), (3,))
        m = p["metallic"]
        tint = tint_color(base, p["luminance"], rgb)
        f0 = (1 - m) * 0.08 * p["specular"] * (1 + p["specular_tint"] * (tint - 1)) + m * base
        w = np.array([(1 - m) * (float(np.mean(base)) + 0.1 * p["sheen"]),
                      float(np.mean(f0)) + 0.05, 0.0225 * p["clearcoat"]])
        ax, ay = specular_alphas(p["roughness"], p["anisotropic"])
        return w / w.sum(), GGX(ax, ay), clearcoat_alpha(p["clearcoat_gloss"])

    def sample(self, wo, u):
        w, ggx, ac = self._sampling()
        samplers = (lambda v, x: cosine_hemisphere(x)[0],
                    lambda v, x: reflect(v, ggx.sample(v, x)),
                    lambda v, x: reflect(v, _gtr1_sample(x, ac)))
        wi = mixture_sample(wo, u, w, samplers)
        return wi, self._pdf(wi, np.broadcast_to(np.asarray(wo, dtype=np.float64), wi.shape),
                             w, ggx, ac)

    def pdf(self, wi, wo):
        wi, wo = np.asarray(wi, dtype=np.float64), np.asarray(wo, dtype=np.float64)
        return self._pdf(wi, wo, *self._sampling())

    @staticmethod
    def _pdf(wi, wo, w, ggx, ac):
        h = upper_half_vector(wi, wo)
        with np.errstate(all="ignore"):
            jac = half_vector_jacobian(wi, wo, h)
            p = w[0] * cosine_hemisphere_pdf(wi)
            p = p + w[1] * np.where(h[..., 2] > 0, ggx.pdf_visible(wo, h), 0.0) * jac
            if w[2] > 0:
                ph = np.where(h[..., 2] > 0, _gtr1(h[..., 2], ac) * h[..., 2], 0.0)
                p = p + w[2] * ph * jac
        return np.where(np.isfinite(p), p, 0.0)

    # export ---------------------------------------------------------------------------
    def export_pieces(self):
        """Approximate: a Lambertian (1 - metallic) base_color, the specular as a GGX lobe
        of αx, αy with Schlick F0 = C_spec0 and the separable Smith G, and where clearcoat
        > 0 a GGX lobe of the clearcoat α with F0 = 0.04 and scale 0.25 clearcoat (GTR1 as
        GGX). The retro-reflective diffuse factor, subsurface and sheen are dropped."""
        p = self._rgb_values()
        base = np.broadcast_to(np.asarray(p["base_color"], dtype=np.float64), (3,))
        m = p["metallic"]
        tint = tint_color(base, p["luminance"], Bands.rgb())
        f0 = (1 - m) * 0.08 * p["specular"] * (1 + p["specular_tint"] * (tint - 1)) + m * base
        ax, ay = specular_alphas(p["roughness"], p["anisotropic"])
        dropped = "retro-reflective diffuse factor" + (
            ", subsurface" if p["subsurface"] > 0 else "") + (", sheen" if p["sheen"] > 0 else "")
        out = [pieces.diffuse((1 - m) * base, False,
                              f"{self.name}: Lambertian (1 - metallic) base_color; the "
                              f"{dropped} dropped (approximate)"),
               pieces.lobe("ggx", ax, ay, 1.0, fresnel="schlick", f0=f0, masking="smith",
                           exact=False,
                           note=f"{self.name}: specular GTR2 = GGX of alpha {ax:.4g}, {ay:.4g}, "
                                "Schlick F0 = C_spec0, separable Smith G"
                                + (" (the 2012 remapped G is not)" if p["masking"] == "remapped"
                                   else "")
                                + (", exact dielectric share as Schlick"
                                   if p["fresnel"] == "dielectric" else "") + " (approximate)")]
        if p["clearcoat"] > 0:
            ac = clearcoat_alpha(p["clearcoat_gloss"])
            out.append(pieces.lobe("ggx", ac, ac, 0.25 * p["clearcoat"], fresnel="schlick",
                                   f0=0.04, masking="smith", exact=False,
                                   note=f"{self.name}: clearcoat GTR1 of alpha {ac:.4g} as GGX, "
                                        "G of its own alpha (approximate)"))
        return out


# the compiled kernel (brdfkit.parallel.compile_kernels; the calling convention of
# kernels.run_pairs): Disney._eval on one pair at a time ------------------------------------
prange = range  # numba's prange in the compiled namespace


def _disney_kernel(wi, wo, c0, c1, c2, r, sub, ax, ay, d_norm, gx, gy, dielectric_f, w_exact,
                   w_fh, eta, coat, coat_alpha, out, tol, real):
    """s0 c0 + s1 c1 + s2 c2 + s3 of :meth:`Disney._eval` (d_norm = π αx αy; gx, gy: the
    specular G's alphas; coat = 0.25 clearcoat), 0 below the horizon."""
    pairs, nb = U(wi.shape[0] // 3), U(c0.shape[0])
    tasks = (pairs + U(BLOCK - 1)) // U(BLOCK)
    not_units = np.zeros(tasks, real)
    g_coat = real(CLEARCOAT_G_ALPHA)
    for task in prange(tasks):
        bad = real(0)
        start = task * U(BLOCK)
        for p in range(start, min(pairs, start + U(BLOCK))):
            i = U(3) * p
            lx, ly, cos_l = wi[i], wi[i + U(1)], wi[i + U(2)]
            vx, vy, cos_v = wo[i], wo[i + U(1)], wo[i + U(2)]
            hx, hy, hz = lx + vx, ly + vy, cos_l + cos_v
            inv = real(1) / np.sqrt(hx * hx + hy * hy + hz * hz)
            hx, hy, cos_h = hx * inv, hy * inv, hz * inv
            cos_d = min(lx * hx + ly * hy + cos_l * cos_h, real(1))
            fl, fv = _schlick_weight(cos_l, real), _schlick_weight(cos_v, real)
            fh = _schlick_weight(cos_d, real)
            rc2 = r * cos_d * cos_d
            fd90m1 = real(2) * rc2 - real(0.5)
            shape = (real(1) + fd90m1 * fl) * (real(1) + fd90m1 * fv)
            if sub > real(0):
                fss = (real(1) + (rc2 - real(1)) * fl) * (real(1) + (rc2 - real(1)) * fv)
                ss = real(1.25) * (fss * (real(1) / (cos_l + cos_v) - real(0.5)) + real(0.5))
                shape = shape + sub * (ss - shape)
            sx, sy = hx / ax, hy / ay
            t = sx * sx + sy * sy + cos_h * cos_h
            dv = (real(1) / (d_norm * t * t) * _visibility(lx, ly, cos_l, gx, gy, real)
                  * _visibility(vx, vy, cos_v, gx, gy, real))
            if dielectric_f:
                rs, rp = dielectric_rs_rp(min(abs(cos_d), real(1)),
                                          eta if cos_d >= real(0) else real(1) / eta, real)
                grazing = dv * (w_exact * (real(0.5) * (rs + rp)) + w_fh * fh)
            else:
                grazing = dv * fh
            spec = dv * (real(1) - fh)
            if coat > real(0):
                vis_c = (_visibility(lx, ly, cos_l, g_coat, g_coat, real)
                         * _visibility(vx, vy, cos_v, g_coat, g_coat, real))
                grazing = grazing + (coat * (real(0.04) + real(0.96) * fh)
                                     * _gtr1(cos_h, coat_alpha, real) * vis_c)
            above = (cos_l > real(0)) & (cos_v > real(0))
            bad += not_unit(wi, i, tol, real) + not_unit(wo, i, tol, real)
            for k in range(nb):
                v = shape * c0[k] + fh * c1[k] + spec * c2[k] + grazing
                out[p * nb + k] = v if above else real(0)
        not_units[task] = bad
    return int(not_units.sum())


@functools.cache
def _disney_kernel_compiled():
    from brdfkit.parallel import FAST_MATH, compile_kernels

    return compile_kernels(globals(), [_disney_kernel],
                           inline=[not_unit, dielectric_rs_rp, _schlick_weight, _visibility,
                                   _gtr1],
                           fastmath=FAST_MATH - {"reassoc"}, rows=3)[0]
