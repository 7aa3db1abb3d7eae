"""He, Torrance, Sillion & Greenberg's physical reflection model (the class docstring has
the formulas); its directional-diffuse series is summed by :func:`log_series`."""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy.special import erfc, gammaln

from brdfkit.errors import BRDFKitError
from brdfkit.geometry.vectors import reflect
from brdfkit.models import kernels, pieces
from brdfkit.models.base import BRDFModel
from brdfkit.models.lobes import (
    half_vector_jacobian,
    lobe_fraction,
    lobe_or_diffuse,
    mixture_pdf,
    upper_half_vector,
)
from brdfkit.models.microfacet import ETA, K, with_material_index
from brdfkit.models.registry import register
from brdfkit.params import ParameterSpec
from brdfkit.spectral.bands import Bands
from brdfkit.spectral.quantity import Spectrum
from brdfkit.terms.distribution import distribution
from brdfkit.terms.fresnel import conductor_index, conductor_reflectance

RGB_WAVELENGTHS_UM = (0.645, 0.526, 0.444)
"""λ of the R, G, B channels in µm: bbm's ``Config::wavelength()`` (backbone.h), which its
NganHe evaluates each channel at."""

TOL = 1e-10
"""The series is summed until the bound on all its remaining terms is below TOL times the
partial sum (:func:`log_series`)."""

SWITCH_M = 30
"""Where the summand's continuous maximum m* is at or beyond SWITCH_M, the series is
evaluated as an integral by Gauss-Hermite quadrature (:func:`log_series`)."""

WESTIN_G = 18.0
"""Westin's rough-surface threshold in bbm's NganHe (``RoughApproxThreshold``)."""
WESTIN_TERMS = 64
"""Westin's (bbm's NganHe) number of series terms."""

LOG_ZERO = -800.0
"""A series whose log is below this is 0: D·G/(π cos θi cos θo) underflows even with the
largest geometric factor (cos θ down to 1e-12 gives at most e^115)."""

SAMPLING_WAVELENGTH_UM = 0.7
"""λ of the diffraction width λ/(2πτ) added to the sampler's Beckmann slope."""

NEWTON_STEPS = 3
"""Newton steps for the saddle point (2 already give the quadrature's accuracy)."""

_BLOCKS = (12, 24, 48, 96, 192)
_CAP = 400
_HERMITE = {n: np.polynomial.hermite.hermgauss(n) for n in (4, 6, 8, 12, 16)}
_HERMITE_TIERS = ((45.0, 16), (200.0, 12), (2000.0, 8), (1e4, 6), (math.inf, 4))
"""(saddle point m* below, nodes): measured against the long sum, each tier is within 1e-9
relative (the error falls as m* grows, the summand being closer to a Gaussian in √m)."""
_PSI_SWITCH = sum(1.0 / j for j in range(1, SWITCH_M + 1)) - 0.5772156649015329  # ψ(31)
_HALF_LOG_2PI = 0.5 * math.log(2 * math.pi)
_SQRT_8PI = math.sqrt(8 * math.pi)
_SQRT_PI = math.sqrt(math.pi)


# elementwise formulas (numpy arrays or numba scalars) -------------------------------------
# Each is written once, with arithmetic, np.sqrt/np.log/np.exp/np.log1p/np.minimum/np.maximum
# and scipy's erfc only, so that it runs on numpy arrays in the readable form and, compiled
# by numba (erfc read as math.erfc), on scalars in the fused kernel (:func:`_kernels`).
def shadowing(c, sigma0, tau):
    """S(θ) of He et al. Eqs. 24-25 with the errata's e^{-a²}: (1 - erfc(a)/2) / (Λ + 1),
    Λ = (e^{-a²}/(√π a) - erfc(a))/2, a = τ cot θ/(2σ0), for cos θ = ``c`` in (0, 1]
    (sin θ kept above 1e-100, which only normal incidence reaches: S = 1 there)."""
    a = tau * c / (2 * sigma0 * np.maximum(np.sqrt(np.maximum(1.0 - c * c, 0.0)), 1e-100))
    e = erfc(a)
    lam = 0.5 * (np.exp(-a * a) / (_SQRT_PI * a) - e)
    return (1.0 - 0.5 * e) / (1.0 + lam)


def effective_roughness(ci, co, sigma0, tau):
    """σ = σ0/√(1 + x²) (He et al. Eq. 80), x = z0/σ0 the root of x e^{x²/2} = f =
    (K_i + K_o)/√(8π) (Eq. 81, √(π/2) z0 = (σ0/4)(K_i + K_o) e^{-z0²/(2σ0²)}), K = tan θ
    erfc(τ/(2σ0 tan θ)) (Eqs. 82-83; 0 at normal incidence, where sin θ is kept at
    1e-100): Newton on y = ln x for y + e^{2y}/2 = ln f, convex and increasing, from
    y0 = min(ln f, ln √(2 ln(1 + f))) (the small-f and large-f roots); 5 steps reach
    machine precision (tested against root bracketing)."""
    f = 0.0
    for c in (ci, co):
        t = np.maximum(np.sqrt(np.maximum(1.0 - c * c, 0.0)), 1e-100) / c
        f = f + t * erfc(tau / (2 * sigma0 * t)) / _SQRT_8PI
    lf = np.log(np.maximum(f, 1e-300))
    y = np.minimum(lf, 0.5 * np.log(2.0 * np.log1p(f) + 1e-300))
    for _ in range(5):
        e2 = np.exp(2.0 * y)
        y = y - (y + 0.5 * e2 - lf) / (1.0 + e2)
    return sigma0 / np.sqrt(1.0 + np.exp(2.0 * y))


def _log_integrand(m, lg, g, ig, b):
    """ln of the summand at (continuous) m times dm/du = 2√m, u = √m: -g φ(m/g) - ln m
    - b/m - (Stirling's ln m! remainder) - ln √(2π) + ln 2, with ln m = ln g + ln(1 + d),
    d = m/g - 1 (ig = 1/g), and φ = (1 + d) ln(1 + d) - d."""
    d = m * ig - 1.0
    l1 = np.log1p(d)
    im = 1.0 / m
    i2 = im * im
    stirling = im * (1 / 12 - i2 * (1 / 360 - i2 * (1 / 1260 - i2 / 1680)))
    return (-g * ((1.0 + d) * l1 - d) - lg - l1 - b * im - stirling
            + (math.log(2.0) - _HALF_LOG_2PI))


def _saddle(lg, g, b):
    """(u*, s): the saddle point u* = √m* of the summand in u = √m, by NEWTON_STEPS Newton
    steps from a start near it, and √2 times the standard deviation of the Gaussian there;
    ψ and ψ' (of m + 1 >= 2) by their asymptotic series (errors below 2e-6 and 1e-5)."""
    m = g + np.sqrt(b / np.maximum(1.0, np.log1p(np.sqrt(b) / g)))
    u = np.sqrt(np.maximum(m, SWITCH_M / 2))
    f2 = u
    for step in range(NEWTON_STEPS + 1):
        m = u * u
        ix = 1.0 / (m + 1.0)
        i2 = ix * ix
        d = lg - (np.log(m + 1.0) - 0.5 * ix - i2 * (1 / 12 - i2 * (1 / 120 - i2 / 252)))
        psi1 = ix + 0.5 * i2 + ix * i2 * (1 / 6 - i2 * (1 / 30 - i2 / 42))
        f2 = 2 * d - 4 * m * psi1 - 6 * b / (m * m) + 1 / m
        if step < NEWTON_STEPS:
            f1 = 2 * u * d + 2 * b / (m * u) - 1 / u
            u = np.minimum(np.maximum(u - f1 / np.minimum(f2, -1e-12), 0.5 * u), 2 * u)
    return u, np.sqrt(2.0 / np.maximum(-f2, 1e-300))


# the directional-diffuse series (readable numpy form) --------------------------------------
def log_series(g, b, tol: float = TOL, compiled: bool | None = None) -> np.ndarray:
    """ln Σ_{m≥1} g^m e^{-g} / (m! m) · e^{-b/m} (He et al. 1991 Eq. 78 without its
    prefactor) for g > 0, b >= 0 (arrays that broadcast); -inf where it is below
    e^LOG_ZERO.

    The summand is a Poisson(g) weight times e^{-b/m}/m, whose ratio of successive terms
    r_m = g m/(m+1)² e^{b/(m(m+1))} decreases in m. Its continuous maximum m* solves
    ψ(m+1) + 1/m = ln g + b/m². Where m* < SWITCH_M the terms are summed from m = 1 until
    the remainder after the last term t_M is bounded by t_M r_M/(1 - r_M) <= tol × the
    partial sum (a geometric bound, valid once r_M < 1); the cap of 192 terms (400
    compiled) is never reached there. Where m* >= SWITCH_M the sum is, to within
    e^{-2π² σ_m²} (Poisson summation; σ_m >= 2 the spread of the terms), the integral of its
    continuous extension (ln m! by Stirling's series, m ln g - g - m ln m + m = -g φ(m/g)
    with φ(t) = t ln t - t + 1 written stably), taken over u = √m (which nearly symmetrizes
    a Poisson weight) by Gauss-Hermite quadrature about the saddle point, with 16 to 4 nodes
    as m* grows; each tier is within 1e-9 of the long sum (tested against a plain-Python
    sum).

    ``compiled`` (default: :func:`brdfkit.models.kernels.enabled`) runs the same algorithm
    as a numba loop per element; the numpy form computes the terms in blocks of 12, 24, ...
    192 and stops at the same M, so the two agree to rounding.
    """
    g, b = np.broadcast_arrays(np.asarray(g, np.float64), np.asarray(b, np.float64))
    shape = g.shape
    g, b = np.ascontiguousarray(g.ravel()), np.ascontiguousarray(b.ravel())
    if kernels.enabled() if compiled is None else compiled:
        out = np.empty(g.shape)
        _kernels()[0](g, b, out, tol, *_hermite_tables(), _ratios())
        return out.reshape(shape)
    lg = np.log(g)
    out = np.empty(g.shape)
    # h(m) = ln g - ψ(m+1) - 1/m + b/m² decreases in m: m* >= SWITCH_M where h(SWITCH_M) >= 0
    big = lg - _PSI_SWITCH - 1.0 / SWITCH_M + b / SWITCH_M**2 >= 0
    for where, part in ((big, _hermite_sum), (~big, _direct_sum)):
        i = np.flatnonzero(where)
        if i.size:
            out[i] = part(lg[i], g[i], b[i], tol)
    return out.reshape(shape)


def _direct_sum(lg, g, b, tol, cap=_BLOCKS[-1]):
    """ln of the series summed from m = 1 up to the first M (at most ``cap``) where the
    geometric bound t_M r_M/(1 - r_M) on the rest is at most tol × the partial sum, the
    terms computed in blocks of 12, 24, ... (the compiled loop stops at the same M)."""
    out = np.empty(g.shape)
    blocks = [n for n in _BLOCKS if n < cap] + [cap]
    need = g + 7.0 * np.sqrt(g + 1.0) + 8.0  # terms a Poisson(g) weight alone needs
    block = np.minimum(np.searchsorted(blocks, need), len(blocks) - 1)
    carry = np.empty(0, dtype=np.intp)
    for j, size in enumerate(blocks):
        todo = np.concatenate([carry, np.flatnonzero(block == j)])
        if not todo.size:
            continue
        m = np.arange(1.0, size + 1.0)
        lt = (lg[todo, None] * m - g[todo, None]) - (gammaln(m + 1) + np.log(m)) \
            - b[todo, None] / m
        top = lt.max(-1, keepdims=True)
        t = np.exp(lt - top)
        s = np.cumsum(t, -1)
        ratios = _ratios()[:, 1:size + 1]
        lr = lg[todo, None] + ratios[0] + b[todo, None] * ratios[1]
        r = np.exp(np.minimum(lr, 0.0))
        stop = (lr < 0) & (t * r <= tol * s * (1 - r))
        stop[:, -1] |= j == len(blocks) - 1  # the cap
        done = stop.any(-1)
        first = stop[done].argmax(-1)
        out[todo[done]] = top[done, 0] + np.log(s[done, first])
        carry = todo[~done]
    return np.where(out < LOG_ZERO, -np.inf, out)


def _hermite_sum(lg, g, b, tol):
    """ln of the series as the Gauss-Hermite integral over u = √m about its saddle point."""
    u, s = _saddle(lg, g, b)
    m = u * u
    ig = 1.0 / g
    f0 = _log_integrand(m, lg, g, ig, b)
    out = np.full(g.shape, -np.inf)
    live = f0 + np.log(_SQRT_PI * s) > LOG_ZERO + 10  # the Laplace estimate, with margin
    low = 0.0
    for high, n in _HERMITE_TIERS:
        i = np.flatnonzero(live & (m >= low) & (m < high))
        low = high
        if not i.size:
            continue
        x, w = _HERMITE[n]
        uk = u[i, None] + s[i, None] * x
        ok = uk > 0
        mk = np.where(ok, uk * uk, 1.0)
        fk = (_log_integrand(mk, lg[i, None], g[i, None], ig[i, None], b[i, None])
              - f0[i, None] + x * x)
        terms = np.where(ok, w * np.exp(np.minimum(fk, 700.0)), 0.0)
        out[i] = f0[i] + np.log(s[i] * terms.sum(-1))
    return np.where(out < LOG_ZERO, -np.inf, out)


def log_westin_series(g, b, compiled: bool | None = None) -> np.ndarray:
    """ln of the series as Westin's code and bbm's NganHe evaluate it (he.h,
    he_eq78::Westin with RoughApproxThreshold 18 and 64 Taylor terms), for g, b of shape
    (N, nb), the bands of each pair on the last axis: with g_min the least g over a pair's
    bands, T = Σ_{m=1}^{64} of the terms where g_min <= 19 (else 0), R = e^{-b/g}/g
    (Beckmann's rough-surface limit) and T + w (R - T), w = clip(g_min - 18, 0, 1).
    The 64-term sum stops early where the bound on the rest of its terms is below TOL of it,
    as :func:`log_series` does; ``compiled`` as there; -inf where the sum is 0."""
    g, b = np.broadcast_arrays(np.asarray(g, np.float64), np.asarray(b, np.float64))
    if kernels.enabled() if compiled is None else compiled:
        g, b = np.ascontiguousarray(g), np.ascontiguousarray(b)
        out = np.empty(g.shape)
        _kernels()[1](g, b, out, TOL, _ratios())
        return out
    g_min = g.min(-1, keepdims=True) + np.zeros_like(g)
    log_t = np.full(g.shape, -np.inf)
    taylor = g_min <= WESTIN_G + 1
    if np.any(taylor):  # the 64 terms, to within TOL of their sum
        log_t[taylor] = _direct_sum(np.log(g[taylor]), g[taylor], b[taylor], TOL,
                                    cap=WESTIN_TERMS)
    w = np.clip(g_min - WESTIN_G, 0.0, 1.0)
    with np.errstate(divide="ignore"):
        return np.logaddexp(np.log1p(-w) + log_t, np.log(w) - b / g - np.log(g))


@functools.cache
def _ratios() -> np.ndarray:
    """(ln m - 2 ln(m+1), 1/(m(m+1))) for m = 0 .. _CAP (m = 0 unused): ln r_m = ln g +
    the first + b × the second."""
    m = np.maximum(np.arange(_CAP + 1.0), 1.0)
    return np.stack([np.log(m) - 2 * np.log(m + 1), 1.0 / (m * (m + 1))])


@functools.cache
def _hermite_tables():
    """(m* bounds, node counts, nodes, weights) of the Gauss-Hermite tiers, padded to 16."""
    bounds = np.array([t[0] for t in _HERMITE_TIERS])
    counts = np.array([t[1] for t in _HERMITE_TIERS], dtype=np.int64)
    xs, ws = np.zeros((len(counts), 16)), np.zeros((len(counts), 16))
    for j, n in enumerate(counts):
        xs[j, :n], ws[j, :n] = _HERMITE[int(n)]
    return bounds, counts, xs, ws


# the lobe ---------------------------------------------------------------------------------
def wavelengths_um(bands: Bands) -> np.ndarray:
    """λ in µm per band: :data:`RGB_WAVELENGTHS_UM` on RGB bands, the grid on spectral ones."""
    if bands.is_rgb:
        return np.array(RGB_WAVELENGTHS_UM)
    return bands.wavelengths_nm / 1000.0


def lobe(wi, wo, lam, n, k, sigma0, tau, westin: bool = False,
         compiled: bool | None = None) -> np.ndarray:
    """F S(θi) S(θo) G D / (π cos θi cos θo), shape (N, nb), for (N, 3) directions above the
    horizon and (nb,) wavelengths ``lam`` (µm), n, k (the class docstring has the formulas);
    D's series by :func:`log_series` or, ``westin``, :func:`log_westin_series`. ``compiled``
    (default :func:`brdfkit.models.kernels.enabled`): one fused numba loop over the pairs."""
    lam, n, k = (np.ascontiguousarray(np.broadcast_to(np.asarray(x, np.float64), np.shape(lam)))
                 for x in (lam, n, k))
    if kernels.enabled() if compiled is None else compiled:
        out = np.empty((wi.shape[0], lam.shape[0]))
        _kernels()[2](np.ascontiguousarray(wi, np.float64), np.ascontiguousarray(wo, np.float64),
                      lam, n, k, float(sigma0), float(tau), bool(westin), TOL,
                      *_hermite_tables(), _ratios(), out)
        return out
    ci, co = wi[:, 2], wo[:, 2]
    s = wi + wo
    s_xy2 = s[:, 0] ** 2 + s[:, 1] ** 2
    s2 = s_xy2 + s[:, 2] ** 2
    cos_d = np.minimum(np.sqrt(s2) / 2, 1.0)  # wi·h = |wi + wo|/2
    sigma = effective_roughness(ci, co, sigma0, tau)
    kz = (2 * np.pi / lam) ** 2  # (2π/λ)²
    g = (sigma * s[:, 2])[:, None] ** 2 * kz
    b = (tau * tau / 4) * s_xy2[:, None] * kz
    if westin:
        ls = log_westin_series(g, b, compiled=False)
    else:
        ls = log_series(g, b, compiled=False)
    log_norm = np.log(np.pi**2 * tau * tau / 4) - 2 * np.log(lam)
    log_geo = 2 * np.log(s2) - 2 * np.log(s[:, 2]) - np.log(np.pi * ci * co)
    shadow = shadowing(ci, sigma0, tau) * shadowing(co, sigma0, tau)
    fres = conductor_reflectance(cos_d[:, None], n, k)
    return (fres * shadow[:, None]) * np.exp(ls + log_norm + log_geo[:, None])


# compiled ---------------------------------------------------------------------------------
# The loops below are plain Python on scalars; :func:`_kernels` compiles them with numba in
# a namespace where the formulas above (and erfc, prange) are their compiled forms. They
# name those by module-level names rather than closing over them, so that numba's on-disk
# cache recognizes them in the next process (a closure's cell contents are part of its key).
prange = range


def _direct_loop(lg, g, b, tol, terms, ratios):
    """ln Σ_{m=1}^{terms} of the series, stopped at the first M where the remainder bound
    t_M r_M/(1 - r_M) is at most tol × the partial sum (:func:`_direct_sum`): the terms by
    their ratios r_m (one exp a term), kept as t and s over the scale e^c."""
    c, s, t = lg - g - b, 1.0, 1.0  # the m = 1 term is e^c
    for m in range(1, terms):
        x = lg + ratios[0, m] + b * ratios[1, m]
        if x < 0:
            r = np.exp(x)
            if t * r <= tol * s * (1 - r):
                break
            t *= r
        elif x > 200:  # e^x times t (< 1e200) could overflow: rescale to the new term
            c += np.log(t) + x
            s, t = s / t * np.exp(-x), 1.0
        else:
            t *= np.exp(x)
        s += t
        if t > 1e200:
            c += np.log(t)
            s, t = s / t, 1.0
    return c + np.log(s)


def _hermite_one(lg, g, b, bounds, counts, xs, ws):
    """ln of the series by Gauss-Hermite quadrature (:func:`_hermite_sum`), one element."""
    u, s = _saddle(lg, g, b)
    m = u * u
    ig = 1.0 / g
    f0 = _log_integrand(m, lg, g, ig, b)
    if not f0 + np.log(_SQRT_PI * s) > LOG_ZERO + 10:
        return -np.inf
    tier = 0
    while m >= bounds[tier]:
        tier += 1
    acc = 0.0
    for j in range(counts[tier]):
        x = xs[tier, j]
        uk = u + s * x
        if uk > 0:
            acc += ws[tier, j] * np.exp(min(_log_integrand(uk * uk, lg, g, ig, b) - f0
                                            + x * x, 700.0))
    return f0 + np.log(s * acc)


def _series_one(g, b, tol, bounds, counts, xs, ws, ratios):
    """:func:`log_series` of one element."""
    lg = np.log(g)
    if lg - _PSI_SWITCH - 1.0 / SWITCH_M + b / (SWITCH_M * SWITCH_M) >= 0:
        v = _hermite_one(lg, g, b, bounds, counts, xs, ws)
    else:
        v = _direct_loop(lg, g, b, tol, _CAP, ratios)
    return v if v >= LOG_ZERO else -np.inf


def _westin_one(g, b, g_min, tol, ratios):
    """:func:`log_westin_series` of one element, with g_min that of its pair."""
    log_t = -np.inf
    if g_min <= WESTIN_G + 1:  # the 64 terms, to within tol of their sum
        log_t = _direct_loop(np.log(g), g, b, tol, WESTIN_TERMS, ratios)
    w = min(max(g_min - WESTIN_G, 0.0), 1.0)
    return np.logaddexp(np.log1p(-w) + log_t, np.log(w) - b / g - np.log(g))


def _series_kernel(g, b, out, tol, bounds, counts, xs, ws, ratios):
    for i in prange(g.shape[0]):
        out[i] = _series_one(g[i], b[i], tol, bounds, counts, xs, ws, ratios)


def _westin_kernel(g, b, out, tol, ratios):
    for i in prange(g.shape[0]):
        g_min = g[i, 0]
        for c in range(1, g.shape[1]):
            g_min = min(g_min, g[i, c])
        for c in range(g.shape[1]):
            out[i, c] = _westin_one(g[i, c], b[i, c], g_min, tol, ratios)


def _lobe_kernel(wi, wo, lam, n, k, sigma0, tau, westin, tol, bounds, counts, xs, ws, ratios,
                 out):
    """:func:`lobe` fused: one pass over the pairs, the bands of each in turn."""
    log_norm = np.log(np.pi * np.pi * tau * tau / 4)
    for i in prange(wi.shape[0]):
        ci, co = wi[i, 2], wo[i, 2]
        sx, sy, sz = wi[i, 0] + wo[i, 0], wi[i, 1] + wo[i, 1], ci + co
        s_xy2 = sx * sx + sy * sy
        s2 = s_xy2 + sz * sz
        cos_d = min(np.sqrt(s2) / 2, 1.0)
        sigma = effective_roughness(ci, co, sigma0, tau)
        shadow = shadowing(ci, sigma0, tau) * shadowing(co, sigma0, tau)
        log_geo = 2 * np.log(s2) - 2 * np.log(sz) - np.log(np.pi * ci * co)
        g_min = np.inf
        for c in range(lam.shape[0]):
            g_min = min(g_min, (sigma * sz) ** 2 * (2 * np.pi / lam[c]) ** 2)
        for c in range(lam.shape[0]):
            kz = (2 * np.pi / lam[c]) ** 2
            g, b = (sigma * sz) ** 2 * kz, (tau * tau / 4) * s_xy2 * kz
            if westin:
                ls = _westin_one(g, b, g_min, tol, ratios)
            else:
                ls = _series_one(g, b, tol, bounds, counts, xs, ws, ratios)
            f = conductor_reflectance(cos_d, n[c], k[c], np.float64) * shadow
            out[i, c] = f * np.exp(ls + log_norm - 2 * np.log(lam[c]) + log_geo)


@functools.cache
def _kernels():
    """(series, westin, lobe): :func:`log_series`, :func:`log_westin_series` and
    :func:`lobe` compiled by numba (imported here, on the first call that needs one): the
    loops above in a namespace holding the compiled formulas, each cached on disk."""
    from numba.extending import overload

    from brdfkit.parallel import compile_kernels

    overload(erfc)(lambda x: lambda x: math.erfc(x))
    return compile_kernels(globals(), [_series_kernel, _westin_kernel, _lobe_kernel],
                           inline=[shadowing, effective_roughness, _log_integrand, _saddle,
                                   conductor_reflectance, _series_one, _westin_one],
                           called=[_direct_loop, _hermite_one])


def _ngan_he(a, b, p, bbm_literal):
    """Ngan et al. 2005 ``NganHe(albedo=B, autocorrelation=τ, roughness=σ0, eta=η)`` (bbm
    ngan.h: scaledmodel of he_base with fresnel::cook, he_eq25::Errata, he_eq78::Westin, 4
    Newton steps, 64 Taylor terms, RoughApproxThreshold 18; channels at λ = 0.645, 0.526,
    0.444 µm, σ0 and τ in µm) with Lambertian A: ``he-torrance`` with kd = A, ks = B,
    sigma0 = σ0, tau = τ, eta = η, k = 0, series = westin. A line whose η is printed as 1.0
    is refused: F(η = 1) is 0, so the lobe (an albedo of 10^5 to 10^9 times a Fresnel
    factor of η - 1 ~ 10^-5 that three digits lost) cannot be rebuilt."""
    eta = float(p["eta"])
    if eta <= 1.0:
        raise BRDFKitError(f"NganHe eta = {eta:g} makes F = 0: the printed fit lost its lobe "
                           f"(albedo {max(np.atleast_1d(p['albedo'])):.3g}) to rounding")
    return HeTorrance({"kd": a, "ks": b, "sigma0": p["roughness"], "tau": p["autocorrelation"],
                       "eta": eta, "k": 0.0, "series": "westin"})


@register
class HeTorrance(BRDFModel):
    """He, Torrance, Sillion & Greenberg's comprehensive physical reflection model.

    Kirchhoff (physical-optics) scattering from a Gaussian random surface of RMS height σ0
    and autocorrelation length τ with complex index n + ik [1]_, in the unpolarized form of
    its appendix: a coherent specular spike, a directional-diffuse lobe and a uniform-diffuse
    term. It depends on wavelength through σ0/λ and τ/λ: on RGB bands each channel is taken
    at bbm's λ = 0.645, 0.526, 0.444 µm (:data:`RGB_WAVELENGTHS_UM`), on a wavelength grid at
    its wavelengths. σ0 and τ are in µm.

    Notes
    -----
    As implemented, with ci = cos θi, co = cos θo, h = (wi + wo)/|wi + wo|:

        f = kd/π + ks F(wi·h) S(θi) S(θo) G D / (π ci co)

    - F: the exact unpolarized Fresnel reflectance of n + ik at the local angle wi·h
      (conductor form; k = 0 is the exact dielectric one, bbm's ``fresnel::cook``).
    - S (Eqs. 24-25): S(θ) = (1 - erfc(a)/2) / (Λ(a) + 1), Λ = (e^{-a²}/(√π a) -
      erfc(a))/2, a = τ cot θ/(2σ0). The paper's Eq. 25 lacks the factor e^{-a²}; the
      errata (Westin's and Holzschuch & Pacanowski's code, bbm's NganHe) restore it, and we
      follow them: Λ is then Smith's Λ of a Beckmann surface of RMS slope 2σ0/τ.
    - G (Eq. 76): (v·v/v_z)² [(s_r·k_i)² + (p_r·k_i)²][(s_i·k_r)² + (p_i·k_r)²] /
      |k_r × k_i|⁴ with v = k_r - k_i = wo + wi (unit k). Since (s, p, k) is an
      orthonormal triad each bracket is 1 - (k_i·k_r)² = |k_r × k_i|², so G = |wi + wo|⁴ /
      (ci + co)² exactly (bbm computes the brackets, and puts G = 1 where |k_r × k_i|⁴ is
      below its epsilon: within about 1° of wi = wo in its float configuration, where the
      exact G is 4/cos²θ; that guard is not kept).
    - D (Eqs. 78-79): D = (π²τ²/(4λ²)) Σ_{m≥1} g^m e^{-g}/(m! m) exp(-τ² v_xy²/(4m)),
      g = (2πσ (ci + co)/λ)², with v = (2π/λ)(k_r - k_i) the wave-vector difference of
      Eq. 84, v_xy² = (2π/λ)² |(wi + wo)_xy|². This is the dimensionally consistent
      reading (τ v_xy is a number), Westin's code and bbm's NganHe; bbm's plain ``he``
      reads v_xy of unit vectors there. For g → ∞ the series tends to e^{-b/g}/g
      (Beckmann's rough limit, b = τ²v_xy²/4), and f_dd to F S D_B/(4 ci co) with D_B the
      Beckmann distribution of slope 2σ/τ: the microfacet model (derived in the tests).
    - σ (Eqs. 80-83): the effective roughness σ = σ0/√(1 + z0²/σ0²), with √(π/2) z0 =
      (σ0/4)(K_i + K_o) e^{-z0²/(2σ0²)} and K = tan θ erfc(τ/(2σ0 tan θ)); solved by Newton
      in ln form to machine precision (bbm takes 4 plain Newton steps, which leave σ within
      2e-8 of the root up to θ = 74.5° on the published fits, 2e-7 at 89°).

    The series (``series`` parameter): ``exact`` sums it to a relative remainder below
    1e-10 where its largest term lies below m = 30, and otherwise evaluates it as an
    integral by Gauss-Hermite quadrature over √m about its saddle point, within 1e-9 of the
    full sum (:func:`log_series`, tested against a long plain-Python sum); ``westin`` is
    Westin's evaluation that bbm's NganHe keeps (:func:`log_westin_series`): 64 terms
    where the least g over the bands is at most 19, the rough limit e^{-b/g}/g beyond 18,
    blended linearly between. The rough limit differs from the series by O(1/g): 6 % at the
    lobe's peak at g = 18, 15 % in its flanks (b/g = 5), 0.1 % at g = 1000. bbm's loop also
    stops at the first m where the least term over the channels is below its epsilon and
    falling, which cuts the other channels short (by up to 20 % of the lobe's peak in its
    float configuration, 0.5 % in double, on the published fits); that stop is not kept:
    the 64 terms are summed to within 1e-10.

    The specular spike (Eq. 74), ρ_sp = ks F(θi) e^{-g} S(θi)² Δ/(ci dω_i) with g at the
    mirror direction, is a delta: it is not a finite BRDF value, and ``eval`` leaves it
    out, as bbm's he_base (whose eval is the directional-diffuse term alone), its NganHe
    and Holzschuch & Pacanowski's code do. :meth:`specular_reflectance` gives the fraction
    of light it reflects, for energy sums. The uniform-diffuse term a(λ) of the paper is
    kd/π here: the model carries its own diffuse term (no Lambertian partner), onto which a
    published fit's Lambertian maps exactly.

    Published fits: ``Aggregate(Lambertian(albedo=A), NganHe(albedo=B, autocorrelation=τ,
    roughness=σ0, eta=η))`` map to kd = A, ks = B, sigma0 = σ0, tau = τ, eta = η, k = 0,
    series = westin (bbm's NganHe; the albedo B scales the directional-diffuse term).

    Sampling: a mixture of cosine-weighted directions and Beckmann visible normals of slope
    α = √((2σ0/τ)² + (λ/(2πτ))²), λ = 0.7 µm (the geometric slope plus the diffraction
    width of the m = 1 term), wi = reflect(wo, h); the lobe is picked with kd's and
    ks F(0)'s share, kept in [0.1, 0.9] so that neither part is ever unsampled.
    """

    name = "he-torrance"
    compared = False  # its fit takes 2-3 min a table here: ``--models he-torrance`` adds it
    published_fits = {"NganHe": _ngan_he}
    family = "physically based"
    has_diffuse = True
    diffuse_parameter = "kd"
    title = "He-Torrance-Sillion-Greenberg"
    reference = ("X. D. He, K. E. Torrance, F. X. Sillion, D. P. Greenberg, 1991, A Comprehensive "
                 "Physical Model for Light Reflection, SIGGRAPH '91 (Computer Graphics 25(4))")
    doi = "10.1145/127719.122738"
    reciprocal = True
    energy_conserving = False
    energy_note = ("not by construction (Kirchhoff's tangent-plane approximation, separable "
                   "shadowing); measured, spike + lobe at ks = 1, kd = 0: F(0) at normal "
                   "incidence for small slopes, at most 1.0014 (85 deg, sigma0 0.05, tau 5 um, "
                   "n + ik = 1 + 50i); rough surfaces shadow much of the light")
    normalization = ("paper: rho_dd = F S G D / (pi cos_i cos_o), rho_ud = a(lambda); "
                     "implemented as is, with ks scaling rho_dd (1 = the physical model) and "
                     "kd = pi a(lambda)")
    parameter_specs = (
        ParameterSpec("kd", 0.3, (0.0, 1.0), spectral=True,
                      doc="uniform-diffuse albedo (the paper's a(lambda) = kd/pi)"),
        ParameterSpec("ks", 1.0, (0.0, 1e4), spectral=True,
                      doc="spectral scale of the directional-diffuse term (1 = physical)"),
        ParameterSpec("sigma0", 0.18, (1e-3, 20.0), unit="um", log=True,
                      doc="RMS surface height sigma_0"),
        ParameterSpec("tau", 3.0, (0.1, 500.0), unit="um", log=True,
                      doc="autocorrelation length tau of the surface heights"),
        ETA, K,
        ParameterSpec("series", "exact", choices=("exact", "westin"),
                      doc="evaluation of the directional-diffuse series: exact (to 1e-9) or "
                          "Westin's (bbm NganHe: 64 terms, rough limit for g > 18)"),
    )

    def _resolve(self, raw, bands):
        return with_material_index(raw, super()._resolve(raw, bands), bands)

    def _eval(self, wi, wo, bands, p):
        shape = wi.shape[:-1]
        wi, wo = wi.reshape(-1, 3), wo.reshape(-1, 3)
        nb = len(bands)
        lam = wavelengths_um(bands)
        n, k = conductor_index(p["eta"], p["k"])
        sigma0, tau = p["sigma0"], p["tau"]
        above = (wi[:, 2] > 0) & (wo[:, 2] > 0)
        f = np.zeros((wi.shape[0], nb))
        i = np.flatnonzero(above)
        if i.size:
            f[i] = lobe(wi[i], wo[i], lam, n, k, sigma0, tau, p["series"] == "westin")
        f *= np.broadcast_to(np.asarray(p["ks"], np.float64), (nb,))
        f += np.broadcast_to(np.asarray(p["kd"], np.float64), (nb,)) / np.pi
        return f.reshape(*shape, nb)

    def specular_reflectance(self, wi, bands: Bands | str = "rgb") -> np.ndarray:
        """The fraction of light from ``wi`` that the specular spike (Eq. 74) reflects into
        the mirror direction, ks F(θi) e^{-g} S(θi)² with g = (4πσ cos θi/λ)² and σ the
        effective roughness of the mirror pair; shape (..., nb), 0 at or below the horizon."""
        bands = Bands.parse(bands)
        wi = np.asarray(wi, np.float64)
        p = self._resolve(dict(self.params.items()), bands)
        n, k = conductor_index(p["eta"], p["k"])
        c = np.clip(wi[..., 2], 0.0, 1.0)
        cs = np.maximum(c, 1e-300)
        with np.errstate(divide="ignore", invalid="ignore"):
            sigma = effective_roughness(cs, cs, p["sigma0"], p["tau"])
            g = (4 * np.pi * sigma * c)[..., None] ** 2 / wavelengths_um(bands) ** 2
            r = (np.asarray(p["ks"], np.float64) * conductor_reflectance(cs[..., None], n, k)
                 * np.exp(-g) * shadowing(cs, p["sigma0"], p["tau"])[..., None] ** 2)
        return np.where((c > 0)[..., None], r, 0.0)

    # sampling ---------------------------------------------------------------------------
    def _proposal(self):
        """(the Beckmann distribution of the lobe proposal, the lobe's sampling fraction)."""
        p = self._resolve(dict(self.params.items()), Bands.rgb())
        alpha = math.hypot(2 * p["sigma0"] / p["tau"],
                           SAMPLING_WAVELENGTH_UM / (2 * np.pi * p["tau"]))
        n, k = conductor_index(p["eta"], p["k"])
        f0 = float(np.mean(conductor_reflectance(1.0, n, k)))
        lobe = float(np.mean(p["ks"])) * f0
        fraction = min(max(lobe_fraction(float(np.mean(p["kd"])), lobe), 0.1), 0.9)
        return distribution("beckmann", min(max(alpha, 1e-4), 50.0)), fraction

    def sample(self, wo, u):
        d, fraction = self._proposal()
        wo = np.asarray(wo, np.float64)
        wi = lobe_or_diffuse(wo, np.asarray(u, np.float64), fraction,
                             lambda w, v: reflect(w, d.sample(w, v)))
        return wi, self._pdf(wi, wo, d, fraction)

    def pdf(self, wi, wo):
        return self._pdf(np.asarray(wi, np.float64), np.asarray(wo, np.float64),
                         *self._proposal())

    @staticmethod
    def _pdf(wi, wo, d, fraction):
        h = upper_half_vector(wi, wo)
        with np.errstate(all="ignore"):
            lobe = d.pdf(wo, h) * half_vector_jacobian(wi, wo, h)
        lobe = np.where(np.isfinite(lobe) & (h[..., 2] > 0), lobe, 0.0)
        return mixture_pdf(wi, fraction, lobe)

    # description ------------------------------------------------------------------------
    def unused_parameters(self, values):
        """``k`` where ``eta`` names a material (its n + ik are used)."""
        eta = values.get("eta")
        return ("k",) if isinstance(eta, Spectrum) and eta.is_material else ()

    def meaningful_fresnel(self, values, material=None):
        """Never free n and k per band: a material's n + ik, else k = 0 and n per band (as
        Ngan et al. fitted the model, with a real index)."""
        eta = values.get("eta")
        if isinstance(eta, Spectrum) and eta.is_material:
            return {}, ""
        if material:
            return {"eta": material, "k": 0.0}, f"conductor Fresnel with n + ik of {material}"
        return {"k": 0.0}, "k = 0 and n per band (a real index, as Ngan et al. 2005 fit He)"

    def export_pieces(self):
        """The uniform-diffuse term (exact) and the directional-diffuse lobe as its
        geometric-optics limit: a Beckmann lobe of slope 2σ0/τ with Smith masking and the
        same Fresnel (approximate: the wave-optics narrowing at small σ0/λ and the specular
        spike are lost)."""
        p = self._rgb_values()
        alpha = 2 * p["sigma0"] / p["tau"]
        n, k = conductor_index(p["eta"], p["k"])
        return [pieces.diffuse(p["kd"], True, f"{self.name} uniform-diffuse term kd/pi"),
                pieces.lobe("beckmann", alpha, alpha, p["ks"], fresnel="conductor", eta=n,
                            k=k, masking="smith", exact=False,
                            note=f"{self.name}: directional-diffuse lobe as its rough "
                                 f"(g -> inf) limit, Beckmann alpha = 2 sigma0/tau = "
                                 f"{alpha:.4g} (approximate)")]
