"""Bagher, Soler & Holzschuch's Shifted Gamma Distribution (SGD) microfacet BRDF (the class
docstring has the formulas), with the upper incomplete gamma function its normalization
needs."""

from __future__ import annotations

import functools
import math
from functools import lru_cache

import numpy as np

from brdfkit.geometry.mixture import mixture_sample
from brdfkit.geometry.vectors import reflect, spherical_to_cartesian
from brdfkit.models import fast_math, kernels, pieces
from brdfkit.models.base import BRDFModel, resolve_values
from brdfkit.models.fast_math import fast_acos, fast_exp, fast_expm1, fast_log
from brdfkit.models.kernels import BLOCK, CHUNK, U, not_unit
from brdfkit.models.lobes import half_vector_jacobian, upper_half_vector
from brdfkit.models.registry import make_model, register
from brdfkit.params import ParameterSpec
from brdfkit.spectral.bands import Bands

NEAR_ZERO = 1e-4
"""|s| below which Γ(s, x) is the quadratic through s = -NEAR_ZERO, 0, NEAR_ZERO (both
routes to Γ(s, x) divide by s there)."""
T_MAX = 700.0
"""The cap on log(c (θ - θ0)^k) in G1 (exp overflows past ~709; G1 is 0 long before)."""
TABLE_RATIO = 1.1
"""The ratio of neighbouring bin edges in t of the sampler's table (:func:`sgd_table`)."""
TABLE_SPAN = 40.0
"""The table's last finite edge lies past α + TABLE_SPAN (e^-40: the mass beyond it)."""


def _scipy_upper(s, x):
    """Γ(s, x) = Γ(s) Q(s, x) for s > 0 (scipy's regularized upper incomplete gamma)."""
    from scipy import special  # here, not at the top: the import takes about a second

    return special.gamma(s) * special.gammaincc(s, x)


def _upper_near_zero(s, x):
    """Γ(s, x) for |s| <= NEAR_ZERO: the quadratic in s through Γ(-δ, x), Γ(0, x) = E1(x)
    and Γ(δ, x), δ = NEAR_ZERO (error O(δ³ |log x|⁴), below 1e-10 relative for x >= 1e-6)."""
    d = NEAR_ZERO
    g_plus = _scipy_upper(d, x)
    g_minus = (_scipy_upper(1 - d, x) - np.exp(-d * np.log(x) - x)) / (-d)
    from scipy import special

    g0 = special.exp1(x)
    slope = (g_plus - g_minus) / (2 * d)
    curvature = (g_plus - 2 * g0 + g_minus) / (2 * d * d)
    return g0 + s * slope + s * s * curvature


def upper_gamma(s, x) -> np.ndarray:
    """The upper incomplete gamma function Γ(s, x) = ∫_x^∞ t^(s-1) e^(-t) dt for x > 0 and
    any real s, vectorized.

    s > 0: scipy.special.gamma(s) · gammaincc(s, x). s <= 0 (where scipy has none):
    the recurrence Γ(s, x) = (Γ(s+1, x) - x^s e^(-x)) / s (DLMF 8.8.2) from s + n in
    [-δ, 1 - δ), δ = NEAR_ZERO, with Γ(s, x) for |s| < δ the quadratic through s = -δ, 0,
    δ (Γ(0, x) = E1(x), DLMF 8.4.4), since both routes divide by s there.
    """
    s, x = np.broadcast_arrays(np.asarray(s, dtype=np.float64), np.asarray(x, dtype=np.float64))
    n = np.where(s >= NEAR_ZERO, 0.0, np.maximum(np.ceil(-NEAR_ZERO - s), 0.0))
    s0 = s + n
    near = s0 < NEAR_ZERO
    g = np.empty(s.shape)
    if np.any(near):
        g[near] = _upper_near_zero(s0[near], x[near])
    if not np.all(near):
        g[~near] = _scipy_upper(s0[~near], x[~near])
    for _ in range(int(n.max(initial=0))):
        down = n > 0
        s0 = np.where(down, s0 - 1, s0)
        g = np.where(down, (g - np.exp(s0 * np.log(x) - x)) / np.where(down, s0, 1.0), g)
        n = n - down
    return g


def sgd_log_normalization(alpha, p) -> np.ndarray:
    """log K with K = 1 / (α Γ(1 - p, α)): the constant that normalizes the SGD,
    ∫ D(h) cos θh dω = 1 (see the class doc)."""
    alpha = np.asarray(alpha, dtype=np.float64)
    return -np.log(alpha) - np.log(upper_gamma(1.0 - np.asarray(p, dtype=np.float64), alpha))


def sgd_d(tan2, alpha, p, log_k=None) -> np.ndarray:
    """The normalized SGD D(h) = K e^(-t) t^(-p) / (π cos⁴θh), t = α + tan²θh / α, for
    tan²θh ``tan2`` broadcast against ``alpha`` and ``p`` (1/cos⁴ = (1 + tan²)²); 0 where
    tan²θh is infinite (θh = 90°). ``log_k``: log K(α, p), when the caller has it."""
    alpha, p = np.asarray(alpha, dtype=np.float64), np.asarray(p, dtype=np.float64)
    log_k = sgd_log_normalization(alpha, p) if log_k is None else log_k
    tan2 = np.asarray(tan2, dtype=np.float64)
    with np.errstate(all="ignore"):
        t = tan2 / alpha
        t += alpha
        d = np.log(t)
        d *= -p
        d -= t
        d += 2 * np.log1p(tan2)
        d += log_k - math.log(math.pi)
        d = np.exp(d)
    return np.where(np.isfinite(d), d, 0.0)


def shadowing_g1(cos_theta, lam, c, k, theta0) -> np.ndarray:
    """The fitted one-direction shadowing G1(θ) = 1 + Λ (1 - exp(c (θ - θ0)^k)) for θ > θ0,
    1 for θ <= θ0, clamped at 0 (it is at most 1 for Λ, c >= 0); ``cos_theta`` (...,)
    against per-band parameters (nb,) gives (..., nb). c (θ - θ0)^k is formed as
    exp(log c + k log(θ - θ0)), with θ - θ0 raised to 1e-300 (so G1 rounds to 1 below θ0)
    and the exponent capped at T_MAX (G1 is 0 there)."""
    theta = np.arccos(np.clip(cos_theta, -1.0, 1.0))[..., None]
    with np.errstate(all="ignore"):
        a = np.log(np.maximum(theta - theta0, 1e-300))
        a *= k
        a += np.log(c)
        np.minimum(a, T_MAX, out=a)
        np.exp(a, out=a)
        np.expm1(a, out=a)
        a *= -np.asarray(lam, dtype=np.float64)
    a += 1.0
    return np.maximum(a, 0.0, out=a)


def bagher_fresnel(cos_d, f0, f1) -> np.ndarray:
    """F(θd) = F0 + (1 - F0)(1 - cos θd)^5 - F1 cos θd, clamped at 0; ``cos_d`` (...,)
    against per-band F0, F1 (nb,) gives (..., nb)."""
    c = np.clip(cos_d, 0.0, 1.0)[..., None]
    return np.maximum(f0 + (1.0 - f0) * (1.0 - c) ** 5 - f1 * c, 0.0)


@lru_cache(maxsize=64)
def sgd_table(alpha: float, p: float) -> tuple[np.ndarray, ...]:
    """The sampler's tabulated proposal for t = α + tan²θh / α, whose exact density is
    P22 (see the class doc): edges t_j = α r^j (r = TABLE_RATIO) up to α + TABLE_SPAN and
    a last bin to ∞; bin j holds the SGD's exact mass m_j = (Γ(s, t_j) - Γ(s, t_j+1)) /
    Γ(s, α), s = 1 - p, with density ∝ e^(-λ_j t) inside, λ_j = 1 + p log(t_j+1/t_j) /
    (t_j+1 - t_j) (e^(-t) t^(-p) interpolated log-linearly across the bin; λ = 1 in the
    last bin). Returns (edges, widths, masses, cumulative masses, rates)."""
    count = int(math.ceil(math.log((alpha + TABLE_SPAN) / alpha) / math.log(TABLE_RATIO)))
    edges = alpha * TABLE_RATIO ** np.arange(count + 1)
    tail = np.concatenate([upper_gamma(1.0 - p, edges), [0.0]])
    mass = np.maximum(-np.diff(tail), 0.0)
    mass /= mass.sum()
    widths = np.concatenate([np.diff(edges), [np.inf]])
    rates = np.concatenate([1.0 + p * np.log(TABLE_RATIO) / widths[:-1], [1.0]])
    cumulative = np.concatenate([[0.0], np.cumsum(mass)[:-1]])
    return edges, widths, mass, cumulative, rates


def sample_sgd_tan2(alpha: float, p: float, u) -> np.ndarray:
    """tan²θh from uniform ``u`` in [0, 1) with the density of :func:`sgd_t_density`: a
    bin of :func:`sgd_table` by its mass, then the truncated exponential inside it by
    inversion, t = t_j - log(1 - r (1 - e^(-λ Δ))) / λ."""
    edges, widths, mass, cumulative, rates = sgd_table(float(alpha), float(p))
    u = np.asarray(u, dtype=np.float64)
    j = np.clip(np.searchsorted(cumulative, u, side="right") - 1, 0, len(mass) - 1)
    r = np.clip((u - cumulative[j]) / mass[j], 0.0, np.nextafter(1.0, 0.0))
    lam = rates[j]
    with np.errstate(all="ignore"):
        spread = np.where(np.isfinite(widths[j]), np.expm1(-lam * widths[j]), -1.0)
        t = edges[j] - np.log1p(r * spread) / lam
    return alpha * (t - alpha)


def sgd_t_density(alpha: float, p: float, t) -> np.ndarray:
    """The density in t of :func:`sample_sgd_tan2`'s draws (0 below t = α)."""
    edges, widths, mass, cumulative, rates = sgd_table(float(alpha), float(p))
    t = np.asarray(t, dtype=np.float64)
    j = np.clip(np.searchsorted(edges, t, side="right") - 1, 0, len(mass) - 1)
    lam = rates[j]
    with np.errstate(all="ignore"):
        norm = np.where(np.isfinite(widths[j]), -np.expm1(-lam * widths[j]), 1.0)
        q = mass[j] * lam * np.exp(-lam * (t - edges[j])) / norm
    return np.where((t >= alpha) & np.isfinite(q), q, 0.0)


def sgd_proposal_pdf(tan2, alpha: float, p: float) -> np.ndarray:
    """The solid-angle density of the sampled half vectors: q_t(t) / α per unit tan²θh,
    times dtan²/dω = 1 / (π cos³θh) for φ uniform; t = α + tan²θh / α."""
    tan2 = np.asarray(tan2, dtype=np.float64)
    with np.errstate(all="ignore"):
        q = sgd_t_density(alpha, p, alpha + tan2 / alpha) / alpha * (1 + tan2) ** 1.5 / np.pi
    return np.where(np.isfinite(q), q, 0.0)


def _bagher(a, b, p, bbm_literal):
    """Bagher et al. 2012 ``Bagher(albedo=B, alpha=α, p=p, eta=[F0, F1], K=K, Lambda=Λ,
    c=c, k=k, theta0=θ0)`` (bbm bagher.h, ndf/sgd.h: B K e^(-t) t^(-p) / (π cos⁴θh) · G1(θi)
    G1(θo) · F(θd) / (π cos θi cos θo), every parameter per channel; ``eta`` holds the two
    coefficients F0, F1 of the modified Schlick term, not a complex index) with
    Lambertian A: ``lambert+bagher-sgd`` with the same α, p, F0, F1, Λ, c, k, θ0 and
    ks = 4 B K / (π K(α, p)), K(α, p) = 1 / (α Γ(1 - p, α)) (1/π in place of 1/4, and the
    fitted K in place of the normalization; the published K equal K(α, p) to 4e-6)."""
    alpha, shape = np.asarray(p["alpha"], float), np.asarray(p["p"], float)
    f0, f1 = (np.asarray(row, dtype=float) for row in p["eta"])
    k_norm = np.exp(sgd_log_normalization(alpha, shape))
    ks = 4.0 * np.asarray(b) * np.asarray(p["K"], float) / (np.pi * k_norm)
    return make_model("lambert+bagher-sgd", {
        "albedo": a, "ks": ks.tolist(), "alpha": alpha.tolist(), "p": shape.tolist(),
        "f0": f0.tolist(), "f1": f1.tolist(), "Lambda": list(p["Lambda"]), "c": list(p["c"]),
        "k": list(p["k"]), "theta0": list(p["theta0"])})


def _spectral(name, default, bounds, doc, *, log=False, unit="", material_allowed=False,
              vary=True):
    return ParameterSpec(name, default, bounds, unit=unit, spectral=True, log=log, doc=doc,
                         material_allowed=material_allowed, vary=vary)


@register
class BagherSGD(BRDFModel):
    """Bagher, Soler & Holzschuch's Shifted Gamma Distribution microfacet BRDF.

    A microfacet lobe with the Shifted Gamma Distribution (SGD) of normals, the paper's
    fitted one-direction shadowing G1 and its modified Schlick Fresnel [1]_, every
    parameter per band (the paper fits each colour channel on its own), in the physical
    normalization. A specular lobe: ``lambert+bagher-sgd`` adds the paper's diffuse term.

    Notes
    -----
    The formulas as the paper's fits are evaluated by the bbm implementation (bbm
    include/bsdfmodel/bagher.h and include/ndf/sgd.h), which agrees with ALTA's
    shifted_gamma_function, Dupuy's dj_brdf ``sgd`` and a Mitsuba 0.x ``sgd`` plugin
    (equation numbers of the paper are not given here: its text was not available to
    check them). With h = (wi + wo)/|wi + wo|, θh its polar angle, θd the angle between wi
    and h, θi and θo those of wi and wo:

        f = ks F(θd) D(h) G1(θi) G1(θo) / (4 cos θi cos θo),
        D(h) = K e^(-t) / (t^p π cos⁴θh),   t = α + tan²θh / α,
        K = K(α, p) = 1 / (α Γ(1 - p, α)),
        G1(θ) = 1 + Λ (1 - exp(c (θ - θ0)^k)) for θ > θ0, 1 for θ <= θ0,
        F(θd) = F0 + (1 - F0)(1 - cos θd)^5 - F1 cos θd.

    The SGD is a distribution of slopes: with x = tan²θh, D cos θh dω = P22(x) dx dφ/(2π)
    with P22(x) = K e^(-t) t^(-p), and ∫₀^∞ e^(-t) t^(-p) dx = α Γ(1 - p, α) (t = α + x/α),
    so K(α, p) normalizes D: ∫ D(h) cos θh dω = 1. Γ(s, x) is the upper incomplete gamma
    function (:func:`upper_gamma`: scipy.special for s > 0, the recurrence DLMF 8.8.2
    below, E1 at s = 0); K is computed once per band and call. p = 0 is Beckmann's
    distribution of RMS slope m = √α (K = e^α/α); p > 0 moves mass toward θh = 0 (a
    sharper peak). The paper fits K as a free parameter; the published fits' K equals K(α, p)
    to 4e-6, so this model takes K(α, p) and no K parameter.

    Normalization (paper/bbm against implemented): bbm (as ALTA, dj_brdf, Mitsuba) evaluates
    ρs F D G1 G1 / (π cos θi cos θo) with the fitted K; this model uses the physical 1/4
    with K(α, p), so ρs and K map to ks = 4 ρs K / (π K(α, p)). Published fits,
    ``Aggregate(Lambertian(albedo=A), Bagher(albedo=B, alpha=α, p=p, eta=[F0, F1], K, Lambda,
    c, k, theta0))``: ``lambert+bagher-sgd`` with albedo A, ks = 4 B K / (π K(α, p)) and the
    other parameters as they are (bbm's ``eta`` is the 2 × 3 array of F0 and F1 of
    ``fresnel::bagher``, not a complex index: F1 is often negative).

    Where the sources differ, this model clamps G1 to [0, 1] (as dj_brdf; bbm does not
    clamp; Mitsuba's plugin zeroes a G1 or F with a negative channel) and F at 0 (bbm
    does not; Mitsuba zeroes it): so f >= 0. For the published fits G1 < 0 only within
    0.005° of the horizon, and F < 0 only near normal incidence of θd for three materials
    (blue-fabric, white-fabric2, white-paint, where F0 < F1). G1 <= 1 for Λ, c >= 0 (the
    bounds). The G1 here depends on θ alone (not on h), as in the paper's fit; F is
    evaluated at wi·h = wo·h, so f is reciprocal.

    Energy: not conserved in general. G1 is a fitted function, not a Smith masking
    function of the SGD, and is 1 below θ0, so the lobe keeps the 1/cos θo growth of an
    unmasked microfacet lobe (with ks = F = G1 = 1, α = 0.3, p = 0.5 the directional albedo
    is 0.984 at normal incidence, 1.31 at 80° and about 7.9 at 89°); F exceeds 1 where
    F0 > 1 (published F0 up to 8.5). With G1 = F = 1 the albedo at normal incidence is
    ks (1 - Γ(1 - p, α + 1/α) / Γ(1 - p, α)), the SGD's mass within θh <= 45°.

    Family and fitting: a microfacet form whose shadowing G1 and Fresnel F are fitted curves
    rather than derived from the SGD, so brdfkit counts it empirical and does not bound
    its albedo in fits: with G1 = 1 below θ0 its albedo grows toward grazing for any lobe
    of real strength, and an albedo bound at 85-89° starves the lobe (on
    red_plastic.csv: ngan 5.6e-4 bounded, 8.6e-5 free, in 196 s against 42 s). A fit
    varies ks, α, p and F0 per band; F1 and the shadowing Λ, c, k, θ0 stay at their
    defaults (F1 = 0, G1 within 5e-4 of 1 up to 80°, the default cutoff of a fit) unless
    freed (``--vary Lambda``, ...), which the paper does per material (24 more numbers).

    Sampling: h from a tabulated proposal close to D(h) cos θh with its exact density
    (:func:`sgd_table`): in t = α + tan²θh / α, whose density is P22 = K e^(-t) t^(-p), bins
    with edges α·1.1^j hold the SGD's exact masses (from Γ(1 - p, t_j), computed once per
    (α, p) and cached), and inside a bin a density e^(-λ t) whose ratio between the edges
    is that of e^(-t) t^(-p), sampled by inversion; φh uniform. The proposal is within
    0.5 % of D cos θh (the tests). (Inverting the CDF itself needs the inverse of Γ(1 - p,
    ·) per sample: about 20 µs per sample with scipy's gammainccinv here, and for p >= 1,
    where scipy has none, Newton's method on Γ at about 0.3 ms; the table needs exp and
    log.) The bands' (α, p) on RGB are mixed with equal weights
    (one component when they agree); wi = 2 (wo·h) h - wo, p(wi) = Σ_j w_j q_j(h) / (4
    |wo·h|). A wi below the horizon keeps its density (f = 0 there).
    """

    name = "bagher-sgd"
    published_fits = {"Bagher": _bagher}
    published_in_table_units = frozenset(published_fits)
    family = "empirical"
    diffuse_partner = "lambert"
    title = "Shifted Gamma Distribution (Bagher et al. 2012)"
    reference = ("M. M. Bagher, C. Soler, N. Holzschuch, 2012, Accurate fitting of measured "
                 "reflectances using a Shifted Gamma micro-facet distribution, Computer "
                 "Graphics Forum 31(4)")
    doi = "10.1111/j.1467-8659.2012.03147.x"
    reciprocal = True
    energy_conserving = False
    energy_note = ("no: the fitted G1 is not a Smith masking function (1 below theta0), so "
                   "the albedo exceeds ks at grazing incidence (F = G1 = 1, alpha 0.3, p 0.5: "
                   "1.31 at 80 deg), and F exceeds 1 for F0 > 1")
    normalization = ("paper/bbm: rho_s F D G1 G1 / (pi cos_i cos_o), D = K e^-t t^-p / (pi "
                     "cos^4), K fitted; implemented: f = ks F D G1 G1 / (4 cos_i cos_o) with "
                     "K = 1/(alpha Gamma(1-p, alpha)), int D cos dw = 1; "
                     "ks = 4 rho_s K / (pi K(alpha, p))")
    parameter_specs = (
        _spectral("ks", 1.0, (0.0, 100.0), "spectral scale of the lobe (1 = the physical "
                  "model; the paper's rho_s is pi ks / 4)", material_allowed=True),
        _spectral("alpha", 0.01, (1e-6, 2.0), "SGD width alpha (scale of tan^2 theta_h; "
                  "p = 0 is Beckmann with m = sqrt(alpha))", log=True),
        _spectral("p", 0.5, (0.0, 3.0), "SGD shape p (0: Beckmann)"),
        _spectral("f0", 0.05, (0.0, 10.0), "Fresnel F0 (F at grazing is 1, at normal "
                  "incidence F0 - F1)", material_allowed=True),
        _spectral("f1", 0.0, (-2.0, 10.0), "Fresnel F1, the coefficient of -cos theta_d",
                  vary=False),
        _spectral("Lambda", 3.0, (1e-9, 1e8), "shadowing Lambda (depth of G1's fall)",
                  log=True, vary=False),
        _spectral("c", 1e-7, (1e-9, 1e120), "shadowing c, the scale of (theta - theta0)^k",
                  log=True, vary=False),
        _spectral("k", 40.0, (1.0, 1000.0), "shadowing exponent k", log=True, vary=False),
        _spectral("theta0", 0.2, (-math.pi / 2, math.pi / 2), "shadowing onset theta0 "
                  "(G1 = 1 below it)", unit="rad", vary=False),
    )

    def _eval(self, wi, wo, bands, p):
        alpha, shape = p["alpha"], p["p"]
        big = wi + wo
        hz2 = big[..., 2] ** 2
        tan2 = (big[..., 0] ** 2 + big[..., 1] ** 2) / hz2
        d = sgd_d(tan2[..., None], alpha, shape, sgd_log_normalization(alpha, shape))
        cos_d = np.sum(wi * big, axis=-1) / np.sqrt(hz2 + big[..., 0] ** 2 + big[..., 1] ** 2)
        shadow = (shadowing_g1(wi[..., 2], p["Lambda"], p["c"], p["k"], p["theta0"])
                  * shadowing_g1(wo[..., 2], p["Lambda"], p["c"], p["k"], p["theta0"]))
        f = (p["ks"] * bagher_fresnel(cos_d, p["f0"], p["f1"]) * d * shadow
             / (4.0 * wi[..., 2] * wo[..., 2])[..., None])
        return np.where(np.isfinite(f), f, 0.0)

    def _eval_compiled(self, wi, wo, bands, p):
        """:meth:`_eval` in one compiled pass (:func:`_sgd_kernel`): D, the two G1 and F
        once per distinct set of their per-band parameters (:func:`sgd_kernel_inputs`)."""
        real = wi.dtype.type
        inputs = sgd_kernel_inputs(p, len(bands))
        return kernels.run_pairs(_sgd_kernel_compiled(), wi, wo, len(bands),
                                 kernels.band_factor(p["ks"], len(bands), real),
                                 *(np.ascontiguousarray(x, real) for x in inputs[:3]),
                                 *inputs[3:], band_major=True)

    # sampling ---------------------------------------------------------------
    def _components(self) -> tuple[list[tuple[float, float]], list[float]]:
        """The distinct (α, p) of the RGB bands and their weights (1/3 per band)."""
        v = resolve_values(dict(self.params.items()), Bands.rgb())
        pairs = list(zip(np.broadcast_to(v["alpha"], 3).tolist(),
                         np.broadcast_to(v["p"], 3).tolist(), strict=True))
        distinct = sorted(set(pairs))
        return distinct, [pairs.count(q) / 3.0 for q in distinct]

    def sample(self, wo, u):
        wo = np.asarray(wo, dtype=np.float64)
        comps, weights = self._components()

        def lobe(alpha, shape):
            def draw(w, v):
                tan2 = sample_sgd_tan2(alpha, shape, v[..., 1])
                h = spherical_to_cartesian(np.arctan(np.sqrt(tan2)), 2 * np.pi * v[..., 0])
                return reflect(w, h)
            return draw

        wi = mixture_sample(wo, u, weights, [lobe(a, s) for a, s in comps])
        return wi, self.pdf(wi, wo)

    def pdf(self, wi, wo):
        wi, wo = np.asarray(wi, dtype=np.float64), np.asarray(wo, dtype=np.float64)
        h = upper_half_vector(wi, wo)
        comps, weights = self._components()
        with np.errstate(all="ignore"):
            tan2 = (h[..., 0] ** 2 + h[..., 1] ** 2) / h[..., 2] ** 2
            density = sum(w * sgd_proposal_pdf(tan2, a, s)
                          for (a, s), w in zip(comps, weights, strict=True))
            pdf = density * half_vector_jacobian(wi, wo, h)
        return np.where(np.isfinite(pdf) & (h[..., 2] > 0), pdf, 0.0)

    def export_pieces(self):
        """A Beckmann lobe of alpha √(mean α) (exact for p = 0), Schlick's F with F0 the
        SGD F at normal incidence (F0 - F1, clipped to [0, 1]) and Smith masking in place
        of the fitted G1: approximate."""
        v = self._rgb_values()
        m = math.sqrt(float(np.mean(v["alpha"])))
        f0 = np.clip(np.asarray(v["f0"]) - np.asarray(v["f1"]), 0.0, 1.0)
        return [pieces.lobe("beckmann", m, m, v["ks"], fresnel="schlick", f0=f0,
                            masking="smith", exact=False,
                            note=f"{self.name}: SGD as Beckmann alpha sqrt(mean alpha) = "
                                 f"{m:.4g}, Schlick F0 = F0 - F1, Smith masking in place of "
                                 "the fitted G1 (approximate)")]


# the compiled kernel (brdfkit.parallel.compile_kernels; the calling convention of
# kernels.run_pairs): BagherSGD._eval in chunks of pairs -------------------------------------
prange = range  # numba's prange in the compiled namespace
ONE_MARGIN = 2.0**-56
"""Λ (e^(c (θ - θ0)^k) - 1) below which G1 = 1 - that rounds to 1 in float64 (half its ulp
below 1 is 2^-54; a factor 4 to spare)."""


def _groups(*columns) -> tuple[np.ndarray, np.ndarray]:
    """(the distinct rows (m, len(columns)) of the per-band columns, each band's row)."""
    rows = np.stack(np.broadcast_arrays(*columns), -1)
    first = kernels.first_equal_rows(rows)
    distinct = np.flatnonzero(first == np.arange(len(first)))
    return rows[distinct], np.searchsorted(distinct, first).astype(np.int64)


def sgd_kernel_inputs(p, nb: int) -> tuple[np.ndarray, ...]:
    """The tables of :func:`_sgd_kernel`: D rows (α, -p, log K - log π); G1 rows (cos θ
    below which G1 is exactly 1, θ0, k, c, -Λ); F rows (F0, F1); then each band's row of
    each. Below the cosine limit G1 = 1 - Λ (e^(c (θ - θ0)^k) - 1) rounds to 1
    (:data:`ONE_MARGIN`): there θ - θ0 < ((log(ONE_MARGIN / Λ) - log c) / k) (less 1e-9 of
    it), which the kernel tests on cos θ without arccos, pow or exp."""
    f = np.float64
    alpha, shape = (np.broadcast_to(np.asarray(p[k], f), (nb,)) for k in ("alpha", "p"))
    lam, c, k, theta0 = (np.broadcast_to(np.asarray(p[n], f), (nb,))
                         for n in ("Lambda", "c", "k", "theta0"))
    d_rows, d_of = _groups(alpha, -shape, sgd_log_normalization(alpha, shape) - math.log(math.pi))
    with np.errstate(all="ignore"):
        reach = np.where(lam > 0, np.exp((np.log(ONE_MARGIN / lam) - np.log(c)) / k), 0.0)
        limit = theta0 + reach * (1 - 1e-9)
        cos_limit = np.where(limit <= 0, np.inf, np.where(limit >= np.pi, -np.inf,
                                                           np.cos(np.clip(limit, 0, np.pi))))
    g_rows, g_of = _groups(cos_limit, theta0, k, c, -lam)
    f_rows, f_of = _groups(p["f0"], p["f1"])
    return d_rows, g_rows, f_rows, d_of, g_of, f_of


def sgd_shadowing(cos_theta, cos_limit, theta0, k, log_c, neg_lam, real):
    """G1 of :func:`shadowing_g1` for one direction and one row of the G1 table (log c in
    place of c): 1 above ``cos_limit``, else max(0, 1 - Λ expm1(exp(a))), a = k log(max(θ -
    θ0, 1e-300)) + log c within [-700, T_MAX], θ = acos(cos θ) (G1 rounds to 1 below a =
    -700 for Λ <= 1e8, the bound: raising a to -700 keeps the subnormals out); branch-free,
    in :mod:`fast_math`'s functions (a loop of it vectorizes)."""
    m = fast_acos(min(max(cos_theta, real(-1)), real(1)), real) - theta0
    a = min(max(k * fast_log(max(m, real(1e-300)), real) + log_c, real(-700)), real(T_MAX))
    g = max(fast_expm1(fast_exp(a, real), real) * neg_lam + real(1), real(0))
    return real(1) if cos_theta > cos_limit else g


def sgd_density(tan2, alpha, neg_p, log_k, real):
    """D of :func:`sgd_d` for tan²θh = tan2 and one row of the D table: exp(-p log t - t +
    2 log(1 + tan²θh) + log K - log π) (``log_k`` holds log K - log π), 0 where not
    finite; branch-free, in :mod:`fast_math`'s functions."""
    t = tan2 / alpha + alpha
    d = fast_exp(fast_log(t, real) * neg_p - t + real(2) * fast_log(real(1) + tan2, real)
                 + log_k, real)
    return d if abs(d) < real(np.inf) else real(0)


def _sgd_kernel(wi, wo, ks, d_rows, g_rows, f_rows, d_of, g_of, f_of, out, tol, real):
    """ks F D G1(θi) G1(θo) / (4 cos θi cos θo) (:meth:`BagherSGD._eval`), 0 below the
    horizon and where it is not finite. Per chunk of pairs (:data:`kernels.CHUNK`): one
    vectorizable loop for the geometry, one per row of the D, G1 and F tables, then one per
    band into that band's row of the band-major ``out``."""
    pairs, nb = U(wi.shape[0] // 3), U(ks.shape[0])
    nd, ng, nf = U(d_rows.shape[0]), U(g_rows.shape[0]), U(f_rows.shape[0])
    chunk = U(CHUNK)
    tasks = (pairs + U(BLOCK - 1)) // U(BLOCK)
    not_units = np.zeros(tasks, real)
    for task in prange(tasks):
        bad_here = real(0)
        tan2, cd, m5 = np.empty(CHUNK, real), np.empty(CHUNK, real), np.empty(CHUNK, real)
        ci, co, inv_den = np.empty(CHUNK, real), np.empty(CHUNK, real), np.empty(CHUNK, real)
        ok, bad = np.empty(CHUNK, np.bool_), np.empty(CHUNK, real)
        d, g, fr = (np.empty(nd * chunk, real), np.empty(ng * chunk, real),
                    np.empty(nf * chunk, real))
        start = task * U(BLOCK)
        for lo in range(start, min(pairs, start + U(BLOCK)), chunk):
            m = min(pairs, lo + chunk) - lo
            for q in range(m):
                i = U(3) * (lo + q)
                zi, zo = wi[i + U(2)], wo[i + U(2)]
                bx, by, bz = wi[i] + wo[i], wi[i + U(1)] + wo[i + U(1)], zi + zo
                hz2 = bz * bz
                tan2[q] = (bx * bx + by * by) / hz2
                cos_d = (wi[i] * bx + wi[i + U(1)] * by + zi * bz) / np.sqrt(
                    hz2 + bx * bx + by * by)
                c = min(max(cos_d, real(0)), real(1))
                mc = real(1) - c
                cd[q], m5[q] = c, mc * mc * mc * mc * mc
                ci[q], co[q], inv_den[q] = zi, zo, real(0.25) / (zi * zo)
                ok[q] = (zi > real(0)) & (zo > real(0))
                bad[q] = not_unit(wi, i, tol, real) + not_unit(wo, i, tol, real)
            for j in range(nd):
                alpha, neg_p, log_k = d_rows[j, 0], d_rows[j, 1], d_rows[j, 2]
                row = j * chunk
                for q in range(m):
                    d[row + q] = sgd_density(tan2[q], alpha, neg_p, log_k, real)
            for j in range(ng):
                limit, theta0, k = g_rows[j, 0], g_rows[j, 1], g_rows[j, 2]
                log_c, neg_lam = np.log(g_rows[j, 3]), g_rows[j, 4]
                row = j * chunk
                for q in range(m):
                    g[row + q] = (sgd_shadowing(ci[q], limit, theta0, k, log_c, neg_lam, real)
                                  * sgd_shadowing(co[q], limit, theta0, k, log_c, neg_lam,
                                                  real))
            for j in range(nf):
                f0, f1 = f_rows[j, 0], f_rows[j, 1]
                row = j * chunk
                for q in range(m):
                    fr[row + q] = max(f0 + (real(1) - f0) * m5[q] - f1 * cd[q], real(0))
            for q in range(m):
                bad_here += bad[q]
            for b in range(nb):  # each band into its row of out
                j, kb = b * pairs + lo, ks[b]
                fb, db, gb = U(f_of[b]) * chunk, U(d_of[b]) * chunk, U(g_of[b]) * chunk
                for q in range(m):
                    v = kb * fr[fb + q] * d[db + q] * g[gb + q] * inv_den[q]
                    out[j + q] = v if ok[q] & (abs(v) < real(np.inf)) else real(0)
        not_units[task] = bad_here
    return int(not_units.sum())


@functools.cache
def _sgd_kernel_compiled():
    from brdfkit.parallel import FAST_MATH, compile_kernels

    return compile_kernels(globals(), [_sgd_kernel],
                           inline=[not_unit, *fast_math.inline(), sgd_shadowing, sgd_density],
                           fastmath=FAST_MATH - {"reassoc"}, rows=3)[0]
