"""The back-vector retro-reflective lobes of Belcour et al. 2014 (the class docstrings have
the formulas).

Both lobes replace the half vector by Schlick's back vector k, the half vector of wi and
the mirror image M wo = (-wo_x, -wo_y, wo_z) of wo about the normal, so that they peak at
wi = wo (k = n) instead of the mirror direction. In the local frame

    tan²θk = ((wi_x - wo_x)² + (wi_y - wo_y)²) / (wi_z + wo_z)²

needs no normalization (and stays accurate near the peak, where 1 - cos θk loses its
digits), and
swapping wi and wo maps k to M k, of the same θk: an isotropic lobe in θk is reciprocal.

Both take ``cos_power`` q, a factor (cos θi cos θo)^q that is brdfkit's extension, not the
paper's (q = 0, the default, is the paper's lobe; a fit starts there and varies q, since
real sheeting needs it, and ``--fix cos_power=0`` fits the paper's lobe): see
:class:`RetroBeckmann`.

Sampling (either lobe, given wo): k is drawn with the density p_k(k) = D(k) cos θk of
its distribution, and wi = 2 (v·k) k - v is the reflection of v = M wo about k, the
half-vector construction with v in place of wo, so p(wi) = p_k(k) / (4 |v·k|) with k the
upper-hemisphere half vector of (wi, v) (``lobes.half_vector_jacobian``). M preserves
solid angle, so this is exact; samples that leave below the horizon keep their density
and get f = 0.
"""

from __future__ import annotations

import functools

import numpy as np

from brdfkit.geometry.vectors import reflect
from brdfkit.models import fast_math, kernels, pieces
from brdfkit.models.base import BRDFModel
from brdfkit.models.fast_math import UNDERFLOW, fast_exp
from brdfkit.models.kernels import BLOCK, CHUNK, U, not_unit, power
from brdfkit.models.lobes import half_vector_jacobian, upper_half_vector
from brdfkit.models.registry import register
from brdfkit.params import ParameterSpec

MIRROR = np.array([-1.0, -1.0, 1.0])
"""M: the mirror image about the normal, (x, y, z) -> (-x, -y, z)."""

REFERENCE = ("L. Belcour, R. Pacanowski, M. Delahaie, A. Laville-Geay, L. Eupherte, 2014, "
             "Bidirectional reflectance distribution function measurements and analysis of "
             "retroreflective materials, JOSA A 31(12), 2561-2572 (hal-01083366)")
DOI = "10.1364/JOSAA.31.002561"
KS = ParameterSpec("ks", 0.1, (0.0, np.inf), spectral=True,
                   doc="retro lobe scale (about its albedo at normal incidence when narrow)")
COS_POWER = ParameterSpec("cos_power", 0.0, (0.0, 20.0),
                          doc="q of the factor (cos θi cos θo)^q, brdfkit's extension (0, "
                              "the default, is the paper's lobe; fits vary it from there)")


def back_tan2(wi, wo) -> np.ndarray:
    """tan²θk of the back vector of (wi, wo) (module doc); inf where wi_z + wo_z <= 0."""
    dx = wi[..., 0] - wo[..., 0]
    dy = wi[..., 1] - wo[..., 1]
    z = wi[..., 2] + wo[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(z > 0, (dx * dx + dy * dy) / (z * z), np.inf)


class _BackVectorLobe(BRDFModel):
    """f = ks D(k) / 4 of an isotropic distribution D of the back vector (module doc)."""

    family = "empirical"
    diffuse_partner = "lambert"
    reciprocal = True
    energy_conserving = True

    def _eval(self, wi, wo, bands, p):
        lobe = self._quarter_d(back_tan2(wi, wo), p)
        q = p["cos_power"]
        if q:
            lobe = lobe * np.maximum(wi[..., 2] * wo[..., 2], 0.0) ** q
        return np.asarray(p["ks"]) * lobe[..., None]

    def _quarter_d(self, t, p) -> np.ndarray:
        """D(k) / 4 as a function of t = tan²θk (0 for t = inf)."""
        raise NotImplementedError

    def _eval_compiled(self, wi, wo, bands, p):
        """:meth:`_eval` in one compiled pass (:func:`_retro_kernel`), every cos_power."""
        real = wi.dtype.type
        kind, c0, c1, c2 = self._kernel_constants(p, real)
        return kernels.run_pairs(_retro_kernel_compiled(), wi, wo, len(bands),
                                 kernels.band_factor(p["ks"], len(bands), real), kind,
                                 real(c0), real(c1), real(c2), real(p["cos_power"]),
                                 real(UNDERFLOW[real]), band_major=True)

    def _kernel_constants(self, p, real) -> tuple[int, float, float, float]:
        """(lobe code: 0 :func:`beckmann_quarter_d`, 1 :func:`blinn_quarter_d`; its three
        constants) in precision ``real``."""
        raise NotImplementedError

    # sampling ---------------------------------------------------------------
    def sample(self, wo, u):
        wo = np.asarray(wo, dtype=np.float64)
        u = np.asarray(u, dtype=np.float64)
        shape = np.broadcast_shapes(wo.shape[:-1], u.shape[:-1])
        v = np.broadcast_to(wo * MIRROR, (*shape, 3))
        k = self._sample_k(np.broadcast_to(u, (*shape, 2)))
        wi = reflect(v, k)
        return wi, self.pdf(wi, wo)

    def pdf(self, wi, wo):
        wi = np.asarray(wi, dtype=np.float64)
        v = np.asarray(wo, dtype=np.float64) * MIRROR
        k = upper_half_vector(wi, v)
        with np.errstate(all="ignore"):
            p = np.where(k[..., 2] > 0, self._pdf_k(k), 0.0) * half_vector_jacobian(wi, v, k)
        return np.where(np.isfinite(p), p, 0.0)

    def _sample_k(self, u) -> np.ndarray:
        """Back vectors with density D(k) cos θk for uniform u (..., 2)."""
        raise NotImplementedError

    def _pdf_k(self, k) -> np.ndarray:
        """D(k) cos θk of unit back vectors k (k_z > 0)."""
        raise NotImplementedError

    def _from_sin2(self, sin2, u) -> np.ndarray:
        """The unit vector of sin²θ = ``sin2`` at azimuth 2π u[..., 0]."""
        phi = 2 * np.pi * u[..., 0]
        s = np.sqrt(np.clip(sin2, 0.0, 1.0))
        c = np.sqrt(np.clip(1.0 - sin2, 0.0, 1.0))
        return np.stack([s * np.cos(phi), s * np.sin(phi), c], -1)

    # export -----------------------------------------------------------------
    def export_pieces(self):
        ks = self._rgb_values()["ks"]
        albedo = np.asarray(ks, dtype=np.float64) * self.normal_albedo()
        return [pieces.diffuse(albedo, False,
                               f"{self.name}: the retro lobe as a diffuse term of its albedo at "
                               "normal incidence (no renderer piece reflects back toward the "
                               "light; approximate)")]

    def normal_albedo(self, n_t: int = 256) -> float:
        """The lobe's directional albedo at normal incidence for ks = 1: ∫ f cos θo dωo with
        wi = n, where θo = 2θk and dωo = 4 cos θk dωk, so it is ∫ D(k) cos θk cos^(1+q) 2θk
        dωk over θk < 45° (Gauss-Legendre in the CDF of D cos θk, whose variable resolves
        any width)."""
        x, w = np.polynomial.legendre.leggauss(n_t)
        u1 = 0.5 * (x + 1)
        u = np.stack([np.zeros_like(u1), u1], -1)
        k = self._sample_k(u)  # the CDF's inverse: D cos θk dω = du (per 2π in azimuth)
        cos2 = np.maximum(2 * k[:, 2] ** 2 - 1, 0.0)
        return float(np.sum(0.5 * w * cos2 ** (1.0 + self.params["cos_power"])))


@register
class RetroBeckmann(_BackVectorLobe):
    """The retro-reflective Beckmann lobe of Belcour et al. 2014 (ALTA's retrobeckmann).

    A Beckmann distribution of the back vector k in place of the half vector [1]_: a lobe
    about the direction back toward the light. Paired with a Lambert term
    (``lambert+retro-beckmann``) and, for a surface with a forward highlight too, with a
    specular lobe (``lambert+retro-beckmann+ggx``).

    Notes
    -----
    With k = (wi + M wo) / |wi + M wo|, M wo = (-wo_x, -wo_y, wo_z) the mirror image of wo
    about the normal (Schlick's back vector; ALTA's SCHLICK_VK parametrization, params.cpp:
    k = (L_x - V_x, L_y - V_y, L_z + V_z) normalized) and q = ``cos_power``,

        f = ks D(k) / 4 · (cos θi cos θo)^q,   D(k) = exp(-tan²θk / α²) / (π α² cos⁴θk),

    D the normalized Beckmann NDF (∫ D cos θk dω = 1), computed as ks (1 + t)² exp(-t/α²)
    / (4π α²) of t = tan²θk. With q = 0 (the default) this is the evaluation of ALTA's
    ``nonlinear_function_retrobeckmann`` plugin (its ``Ks``, ``a`` are ks, alpha), the
    model with which the paper fits its retro-reflective measurements, implemented as
    written. The paper's own text was not available to us, so its equation numbers are
    not cited here: the plugin is the reference. Where the sources disagree: the plugin's
    header names the back vector (L - V)/|L - V|, while its code (params.cpp) and the
    shader it exports use L + M V, which we follow (it is the one that peaks at L = V);
    the exported shader divides by 4π α² (n·l)(n·v) without the cos⁴θk, while the
    plugin's evaluation, which the fits use and we follow, has the cos⁴θk and no
    (n·l)(n·v) (that factor is commented out there).

    The factor (cos θi cos θo)^q is brdfkit's extension. The paper's lobe peaks at
    ks/(4π α²) at every incidence, while the retro-reflection of a sheeting falls with the
    entrance angle: the CEA gray tape of ``measurements/`` peaks at f = 75, 49 and 2.3
    sr⁻¹ at 15°, 30° and 60° incidence. The factor is symmetric in wi and wo and at most 1,
    so it keeps reciprocity and the energy bound below. A fit varies q from 0 (``--fix
    cos_power=0`` keeps the paper's lobe); on the tape (ngan loss) lambert+retro-beckmann
    fits to 17.1 with q = 0 and to 6.08 with q free (q = 1.98).

    Symmetric in wi and wo (k -> M k keeps θk). At normal incidence θo = 2θk, so the
    directional albedo is ks ∫ D cos θk cos^(1+q) 2θk dωk <= ks (ks (1 - 2α²) to first
    order for q = 0). A narrow lobe's albedo at incidence θi is about ks cos^(2+2q) θi
    (dωo = 4 cos θi dωk at the peak, where cos θo = cos θi); the albedo measured by
    quadrature is at most ks at every incidence for α in [1e-3, 1] (the tests), so ks <= 1
    conserves energy. Sampling: k with density D(k) cos θk (tan²θk = -α² ln(1 - u)), wi
    the reflection of M wo about k (module doc); the factor is left to the weights.
    """

    name = "retro-beckmann"
    compared_sums = ("lambert+retro-beckmann+ggx",)
    title = "Retro-reflective Beckmann (Belcour et al. 2014)"
    reference = REFERENCE
    doi = DOI
    energy_note = "for ks <= 1 (its albedo is at most ks, measured by quadrature)"
    normalization = ("ALTA's retrobeckmann evaluation: f = ks D(k)/4 with the normalized "
                     "Beckmann D of the back vector (ALTA's Ks = ks, a = alpha), no "
                     "1/(cos_i cos_o); times (cos_i cos_o)^cos_power, brdfkit's extension "
                     "(0: the paper's lobe)")
    parameter_specs = (
        KS,
        ParameterSpec("alpha", 0.1, (1e-3, 1.0), log=True,
                      doc="Beckmann RMS slope of the back vector"),
        COS_POWER,
    )

    def _kernel_constants(self, p, real):
        a2 = p["alpha"] ** 2
        return 0, a2, 4 * np.pi * a2, 0.0

    def _quarter_d(self, t, p):
        a2 = p["alpha"] ** 2
        with np.errstate(over="ignore", invalid="ignore"):
            d = np.exp(-t / a2) * (1 + t) ** 2 / (4 * np.pi * a2)
        return np.where(np.isfinite(t), d, 0.0)

    def _sample_k(self, u):
        t = -self.params["alpha"] ** 2 * np.log1p(-np.clip(u[..., 1], 0.0, 1.0 - 1e-16))
        return self._from_sin2(t / (1 + t), u)

    def _pdf_k(self, k):
        a2 = self.params["alpha"] ** 2
        z2 = np.maximum(k[..., 2] ** 2, 1e-300)
        t = (k[..., 0] ** 2 + k[..., 1] ** 2) / z2
        return np.exp(-t / a2) / (np.pi * a2 * z2 * k[..., 2])


@register
class RetroBlinn(_BackVectorLobe):
    """The retro-reflective Blinn lobe of Belcour et al. 2014 (ALTA's retroblinn).

    Blinn's power cosine of the back vector k in place of the half vector [1]_: a lobe
    about the direction back toward the light, paired with a Lambert term
    (``lambert+retro-blinn``) and, for a surface with a forward highlight too, with a
    specular lobe (``lambert+retro-blinn+blinn-phong``).

    Notes
    -----
    With the back vector k of :class:`RetroBeckmann` (k = (wi + M wo)/|wi + M wo|) and
    q = ``cos_power``,

        f = ks D(k) / 4 · (cos θi cos θo)^q = ks (n + 2) / (8π) cos^n θk · (cos θi cos θo)^q,

    D(k) = (n+2)/(2π) cos^n θk the normalized Blinn NDF (∫ D cos θk dω = 1), computed as
    ks (n+2)/(8π) exp(-(n/2) log1p(t)) of t = tan²θk. ALTA's
    ``nonlinear_function_retroblinn`` plugin evaluates Ks (k·n)^N on its COS_TK
    parametrization (the same back vector, k_z = (L_z + V_z)/|L + M V|) with no
    normalization; with q = 0 it maps exactly onto this one by Ks = ks (n+2)/(8π), N = n.
    We normalize the lobe like :class:`RetroBeckmann`, so that ks is about its albedo at
    normal incidence for a narrow lobe and the two lobes' ks compare (a fit solves ks
    exactly either way). The plugin's header calls the lobe |L·V|^a; its code, which we
    follow, uses k·n. (The paper's text was not available to us: the plugin is the
    reference.) The factor (cos θi cos θo)^q is brdfkit's extension, as for
    :class:`RetroBeckmann` (q = 0 is the plugin's lobe; a fit varies q from there); on the
    CEA gray tape lambert+retro-blinn fits to 17.1 with q = 0 and 6.08
    with q free, as retro-beckmann does (n = 2/α² there).

    Symmetric in wi and wo. The directional albedo at normal incidence is ks ∫ D cos θk
    cos^(1+q) 2θk dωk <= ks, and its maximum over incidence measured by quadrature is at
    most ks (the tests), so ks <= 1 conserves energy. Sampling: k with density D(k) cos θk
    = (n+2)/(2π) cos^(n+1) θk (cos θk = (1 - u)^(1/(n+2))), wi the reflection of M wo
    about k.
    """

    name = "retro-blinn"
    title = "Retro-reflective Blinn (Belcour et al. 2014)"
    reference = REFERENCE
    doi = DOI
    energy_note = "for ks <= 1 (its albedo is at most ks, measured by quadrature)"
    normalization = ("f = ks (n+2)/(8 pi) cos^n theta_k = ks D(k)/4 (normalized Blinn D of the "
                     "back vector); ALTA's retroblinn Ks (k.n)^N unnormalized: Ks = "
                     "ks (n+2)/(8 pi); times (cos_i cos_o)^cos_power, brdfkit's extension "
                     "(0: the plugin's lobe)")
    parameter_specs = (
        KS,
        ParameterSpec("n", 200.0, (0.01, 1e6), log=True, doc="back-vector exponent"),
        COS_POWER,
    )

    def _kernel_constants(self, p, real):
        """c2 = n/2 where (cos²θk)^(n/2) by pow or repeated squaring, one call in place of
        exp and log1p, is within 1e-12 (its rounding, about n/2 ulps of cos²θk, is
        amplified by n/2; float64 up to n = 9000), else 0 (the exp-log1p form)."""
        n = p["n"]
        half = 0.5 * n if 0.5 * n * np.finfo(real).eps <= 1e-12 else 0.0
        return 1, (n + 2) / (8 * np.pi), -0.5 * n, half

    def _quarter_d(self, t, p):
        n = p["n"]
        with np.errstate(invalid="ignore"):
            d = (n + 2) / (8 * np.pi) * np.exp(-0.5 * n * np.log1p(t))
        return np.where(np.isfinite(t), d, 0.0)

    def _sample_k(self, u):
        log_cos = np.log(np.clip(1.0 - u[..., 1], 1e-300, 1.0)) / (self.params["n"] + 2)
        return self._from_sin2(-np.expm1(2 * log_cos), u)

    def _pdf_k(self, k):
        n = self.params["n"]
        log_cos = 0.5 * np.log1p(-np.minimum(k[..., 0] ** 2 + k[..., 1] ** 2, 1.0))
        return (n + 2) / (2 * np.pi) * np.exp((n + 1) * log_cos)


# the compiled kernel (brdfkit.parallel.compile_kernels; the calling convention of
# kernels.run_pairs): ``_BackVectorLobe._eval`` on one pair at a time -----------------------
prange = range  # numba's prange in the compiled namespace


def blinn_quarter_d(d2, z2, c0, c1, c2, real):
    """D(k) / 4 of the back vector's Blinn lobe (kind 1 of :meth:`_kernel_constants`; kind
    0 is :func:`beckmann_quarter_d`) with tan²θk = d2 / z2: c0 exp(c1 log1p(t)) (c0 =
    (n+2)/(8π), c1 = -n/2), or c0 (cos²θk)^c2 where c2 = n/2 > 0
    (:meth:`RetroBlinn._kernel_constants`) unless that is near the underflow, where the
    exp-log1p form is kept (as the readable form, in the subnormals too); 0 where the
    exponential is 0 (t = inf included)."""
    t = d2 / z2
    if c2 > real(0):  # float64 only (c2 = 0 in float32)
        e = power(z2 / (z2 + d2), c2, real)
        if e >= real(1e-290):
            return c0 * e
    e = np.exp(c1 * np.log1p(t))
    return c0 * e if e > real(0) else real(0)


def beckmann_quarter_d(t, c0, c1, underflow, real):
    """D(k) / 4 of the back vector's Beckmann lobe, exp(-t/c0) (1 + t)² / c1 (c0 = α², c1 =
    4π α²) of t = tan²θk, by :func:`brdfkit.models.fast_math.fast_exp`: 0 where the
    exponent is below -``underflow`` (t = inf included); branch-free, so that a loop of it
    vectorizes."""
    x = -t / c0
    e = fast_exp(max(x, -underflow), real)
    return e * ((real(1) + t) * (real(1) + t)) / c1 if x > -underflow else real(0)


def _retro_kernel(wi, wo, ks, kind, c0, c1, c2, q, underflow, out, tol, real):
    """ks D(k)/4 (cos θi cos θo)^q of the back vector k, 0 below the horizon. Per chunk of
    pairs: one loop reads the directions, one computes D (the Beckmann one vectorized),
    one the cosine power where q is not 0, and one per band writes its row of the
    band-major ``out``."""
    pairs, nb = U(wi.shape[0] // 3), U(ks.shape[0])
    tasks = (pairs + U(BLOCK - 1)) // U(BLOCK)
    not_units = np.zeros(tasks, real)
    for task in prange(tasks):
        bad_here = real(0)
        d2, z2, lobe = np.empty(CHUNK, real), np.empty(CHUNK, real), np.empty(CHUNK, real)
        cc, ok, bad = np.empty(CHUNK, real), np.empty(CHUNK, np.bool_), np.empty(CHUNK, real)
        start = task * U(BLOCK)
        for lo in range(start, min(pairs, start + U(BLOCK)), U(CHUNK)):
            m = min(pairs, lo + U(CHUNK)) - lo
            for p in range(m):
                i = U(3) * (lo + p)
                ci, co = wi[i + U(2)], wo[i + U(2)]
                dx, dy, z = wi[i] - wo[i], wi[i + U(1)] - wo[i + U(1)], ci + co
                d2[p], z2[p], cc[p] = dx * dx + dy * dy, z * z, ci * co
                ok[p] = (ci > real(0)) & (co > real(0))
                bad[p] = not_unit(wi, i, tol, real) + not_unit(wo, i, tol, real)
            for p in range(m):
                bad_here += bad[p]
            if kind == 0:
                for p in range(m):
                    lobe[p] = beckmann_quarter_d(d2[p] / z2[p], c0, c1, underflow, real)
            else:
                for p in range(m):
                    lobe[p] = (blinn_quarter_d(d2[p], z2[p], c0, c1, c2, real) if ok[p]
                               else real(0))
            if q != real(0):
                for p in range(m):
                    lobe[p] = lobe[p] * power(cc[p], q, real) if ok[p] else real(0)
            for b in range(nb):  # (a huge ks times lobe 0 is 0, not inf * 0)
                j, k = b * pairs + lo, ks[b]
                for p in range(m):
                    out[j + p] = k * lobe[p] if ok[p] & (lobe[p] > real(0)) else real(0)
        not_units[task] = bad_here
    return int(not_units.sum())


@functools.cache
def _retro_kernel_compiled():
    from brdfkit.parallel import FAST_MATH, compile_kernels

    return compile_kernels(globals(), [("_retro_kernel", _retro_kernel)],
                           inline=[not_unit, power, *fast_math.inline(), blinn_quarter_d,
                                   beckmann_quarter_d],
                           fastmath=FAST_MATH - {"reassoc"}, rows=3)[0]
