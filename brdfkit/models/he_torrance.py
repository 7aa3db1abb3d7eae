"""He, Torrance, Sillion & Greenberg's physical reflection model (the class docstring has
the formulas); its directional-diffuse series is summed by :func:`log_series` and, by
default, read from a table of it (:func:`log_series_table`)."""

from __future__ import annotations

import functools
import hashlib
import math
from pathlib import Path

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.files import atomic_write, tables_dir
from brdfkit.geometry.vectors import reflect
from brdfkit.models import fast_math, kernels, pieces
from brdfkit.models.base import BRDFModel
from brdfkit.models.fast_math import fast_erfc, fast_exp, fast_log
from brdfkit.models.kernels import BLOCK, CHUNK, U, not_unit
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
from brdfkit.terms.namespace import erfc, exp, gammaln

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

TABLE_X = (-12.0, 12.5, 0.05)
"""(first, last, step) of x = ln g on the grid of :func:`log_series_table`."""
TABLE_Y = ((0.0, 10.0, 0.025), (10.0, 48.0, 0.05))
"""Its two uniform pieces of y = √(b/(1 + g)): (first, last, step) each (finer below 10,
where ln S is most curved in y: near y = 0 for g ~ 1-10, and where the first terms of the
series take over from each other at small g)."""
TABLE_FLOOR = LOG_ZERO - 100.0
"""Grid values below this (-inf included) are stored as it, so that the interpolant stays
finite next to a region where the series underflows."""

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
# Each is written once, with arithmetic, np.sqrt/np.minimum/np.maximum and the module-level
# exp, log and erfc only, so that it runs on numpy arrays in the readable form (numpy's exp
# and log, scipy's erfc) and, compiled by numba, on scalars in the fused kernel, where exp,
# log and erfc are fast_math's (:func:`_kernels`): branch-free, so that its per-pair loop
# vectorizes.
log = np.log


def slope_terms(c, sigma0, tau):
    """(K, S(θ)) of one direction, cos θ = ``c`` in (0, 1], sharing a = τ cot θ/(2σ0) and
    erfc(a): K = tan θ erfc(a) of the effective roughness (He et al. Eqs. 82-83) and the
    shadowing S = (1 - erfc(a)/2) / (Λ + 1) of Eqs. 24-25 with the errata's e^{-a²}, Λ =
    (e^{-a²}/(√π a) - erfc(a))/2 (sin θ kept above 1e-100, which only normal incidence
    reaches: S = 1, K = 0 there)."""
    t = np.maximum(np.sqrt(np.maximum(1.0 - c * c, 0.0)), 1e-100) / c
    a = tau / (2 * sigma0 * t)
    e = erfc(a)
    lam = 0.5 * (exp(-a * a) / (_SQRT_PI * a) - e)
    return t * e, (1.0 - 0.5 * e) / (1.0 + lam)


def shadowing(c, sigma0, tau):
    """S(θ) of He et al. Eqs. 24-25 (:func:`slope_terms`)."""
    return slope_terms(c, sigma0, tau)[1]


def roughness_from(kk, sigma0):
    """σ = σ0/√(1 + x²) (He et al. Eq. 80) for ``kk`` = K_i + K_o (:func:`slope_terms`): x =
    z0/σ0 the root of x e^{x²/2} = f = kk/√(8π) (Eq. 81, √(π/2) z0 = (σ0/4)(K_i + K_o)
    e^{-z0²/(2σ0²)}), by Halley's method on y = ln x for h(y) = y + e^{2y}/2 - ln f = 0,
    convex and increasing, from y0 = min(ln f, ln √(2 ln(1 + f))) (the small-f and large-f
    roots; ln(1 + f) rounds to 0 below f ~ 1e-16, where y0 = ln f all the same): 3 steps
    reach machine precision (tested against root bracketing)."""
    f = kk / _SQRT_8PI
    lf = log(np.maximum(f, 1e-300))
    y = np.minimum(lf, 0.5 * log(2.0 * log(1.0 + f) + 1e-300))
    for _ in range(3):
        e2 = exp(2.0 * y)
        h = y + 0.5 * e2 - lf
        d1 = 1.0 + e2
        y = y - h * d1 / (d1 * d1 - h * e2)
    return sigma0 / np.sqrt(1.0 + exp(2.0 * y))


def effective_roughness(ci, co, sigma0, tau):
    """σ of He et al. Eqs. 80-83 for the cosines ci, co (:func:`roughness_from`)."""
    return roughness_from(slope_terms(ci, sigma0, tau)[0] + slope_terms(co, sigma0, tau)[0],
                          sigma0)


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
    g, b = kernels.read_only(g.ravel()), kernels.read_only(b.ravel())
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
        g, b = kernels.read_only(g), kernels.read_only(b)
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


# the tabulated series ---------------------------------------------------------------------
def log_series_table(g, b, compiled: bool | None = None) -> np.ndarray:
    """:func:`log_series` read from a table (the default ``series``): ln S at x = ln g, y =
    √(b/(1 + g)) by tensor cubic Lagrange interpolation (4 x 4 nodes) on the grid of
    :data:`TABLE_X` and :data:`TABLE_Y`, whose nodes are :func:`log_series` itself
    (:func:`series_table`). Within 1e-6 of ln S (a relative 1e-6 of S) where ln S >= -200
    on the whole grid (g from e^-12 to e^12.5; tested against the exact series); where
    y > 48, S < e^{-200} (:func:`series_table` gives the bound, S falls with b) and it is 0
    here; where x is off the grid, the exact series. ``compiled`` as for
    :func:`log_series` (the same arithmetic, in one numba loop)."""
    g, b = np.broadcast_arrays(np.asarray(g, np.float64), np.asarray(b, np.float64))
    shape = g.shape
    g, b = kernels.read_only(g.ravel()), kernels.read_only(b.ravel())
    table, meta = series_table()
    if kernels.enabled() if compiled is None else compiled:
        out = np.empty(g.shape)
        _kernels()[2](g, b, out, table, meta, TOL, *_hermite_tables(), _ratios())
        return out.reshape(shape)
    x = np.log(g)
    out = _interpolate(table, meta, x, np.sqrt(b / (1.0 + g)))
    off = np.flatnonzero((x < meta[0]) | (x > meta[1]))
    if off.size:
        out[off] = log_series(g[off], b[off], compiled=False)
    return out.reshape(shape)


def lagrange_weights(t):
    """The cubic Lagrange weights of the nodes -1, 0, 1, 2 at t (arrays or scalars)."""
    tm, tp, t2 = t - 1.0, t + 1.0, t - 2.0
    return (-t * tm * t2 * (1 / 6), tp * tm * t2 * 0.5, -tp * t * t2 * 0.5, tp * t * tm * (1 / 6))


def _interpolate(table, meta, x, y):
    """The table's cubic interpolant at (x, y) arrays (numpy form of :func:`_table_one`);
    -inf where y > meta[4]."""
    u = (x - meta[0]) * meta[2]
    i = np.clip(np.floor(u), 0.0, meta[3] - 1.0)
    fine = y < meta[5]
    v = np.where(fine, y * meta[6], (y - meta[5]) * meta[7])
    j = np.clip(np.floor(v), 0.0, np.where(fine, meta[8] - 1.0, meta[9] - 1.0))
    row = np.where(fine, j, j + meta[8] + 3.0)
    first = (i * meta[10] + row).astype(np.intp)
    wx, wy = lagrange_weights(u - i), lagrange_weights(v - j)
    width = int(meta[10])
    out = 0.0
    for a in range(4):
        part = 0.0
        for c in range(4):
            part = part + wy[c] * table[first + (a * width + c)]
        out = out + wx[a] * part
    return np.where(y > meta[4], -np.inf, out)


@functools.cache
def series_table():
    """(table, meta): ln S (:func:`log_series`, at least :data:`TABLE_FLOOR`) on the grid,
    flat row-major (x major), each piece of y with one node before its first and two after
    its last (a cell's 4 x 4 nodes start at its index, :func:`_table_one`); meta = (x
    first, x last, 1/x step, x cells, y last, y split, 1/fine step, 1/coarse step, fine
    cells, coarse cells, row length, the largest ln S on the last y row: the bound beyond
    it). Built once (about 3e5 exact sums, seconds) and kept in brdfkit's table cache
    (:func:`brdfkit.files.tables_dir`), named by the digest of this file (older tables
    there are removed)."""
    (x0, x1, hx), ((_, y_split, hf), (_, y1, hc)) = TABLE_X, TABLE_Y
    nx, nf, nc = (round((x1 - x0) / hx), round(y_split / hf), round((y1 - y_split) / hc))
    xs = x0 + hx * np.arange(-1, nx + 2)
    ys = np.concatenate([hf * np.arange(-1, nf + 2), y_split + hc * np.arange(-1, nc + 2)])
    meta = np.array([x0, x1, 1 / hx, nx, y1, y_split, 1 / hf, 1 / hc, nf, nc, len(ys), 0.0])
    path = tables_dir() / f"he_series_{_source_digest()}.npy"
    try:
        table = np.load(path)
    except (OSError, ValueError):
        table = None
    if table is None or table.shape != (len(xs) * len(ys),):
        g = np.exp(xs)[:, None]
        table = np.maximum(log_series(g, ys[None, :] ** 2 * (1 + g)), TABLE_FLOOR).ravel()
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            with atomic_write(path) as f:
                np.save(f, table)
            for stale in path.parent.glob("he_series_*.npy"):  # tables of earlier versions
                if stale != path:
                    stale.unlink(missing_ok=True)
        except OSError:
            pass  # a read-only install builds it in each process
    last = table.reshape(len(xs), len(ys))[1:-1, len(ys) - 2]  # y = y1 on the grid's x
    meta[11] = last.max()
    return table, meta


def _source_digest() -> str:
    """12 hex digits of this file's bytes."""
    return hashlib.sha256(Path(__file__).read_bytes()).hexdigest()[:12]


# the lobe ---------------------------------------------------------------------------------
def wavelengths_um(bands: Bands) -> np.ndarray:
    """λ in µm per band: :data:`RGB_WAVELENGTHS_UM` on RGB bands, the grid on spectral ones."""
    if bands.is_rgb:
        return np.array(RGB_WAVELENGTHS_UM)
    return bands.wavelengths_nm / 1000.0


SERIES_CODES = {"table": 0, "exact": 1, "westin": 2}
"""The ``series`` choices, as the compiled kernel reads them."""


def lobe(wi, wo, lam, n, k, sigma0, tau, series: str = "exact",
         compiled: bool | None = None) -> np.ndarray:
    """F S(θi) S(θo) G D / (π cos θi cos θo), shape (N, nb), for (N, 3) directions above the
    horizon and (nb,) wavelengths ``lam`` (µm), n, k (the class docstring has the formulas);
    D's series by :func:`log_series_table` (``series="table"``), :func:`log_series`
    (``"exact"``) or :func:`log_westin_series` (``"westin"``). ``compiled`` (default
    :func:`brdfkit.models.kernels.enabled`): the model's fused numba loop over the pairs."""
    lam, n, k = (np.ascontiguousarray(np.broadcast_to(np.asarray(x, np.float64), np.shape(lam)))
                 for x in (lam, n, k))
    if kernels.enabled() if compiled is None else compiled:
        return compiled_lobe(np.asarray(wi, np.float64), np.asarray(wo, np.float64), lam, n,
                             k, 1.0, 0.0, sigma0, tau, series)
    ci, co = wi[:, 2], wo[:, 2]
    s = wi + wo
    s_xy2 = s[:, 0] ** 2 + s[:, 1] ** 2
    s2 = s_xy2 + s[:, 2] ** 2
    cos_d = np.minimum(np.sqrt(s2) / 2, 1.0)  # wi·h = |wi + wo|/2
    sigma = effective_roughness(ci, co, sigma0, tau)
    kz = (2 * np.pi / lam) ** 2  # (2π/λ)²
    g = (sigma * s[:, 2])[:, None] ** 2 * kz
    b = (tau * tau / 4) * s_xy2[:, None] * kz
    ls = {"table": log_series_table, "exact": log_series,
          "westin": log_westin_series}[series](g, b, compiled=False)
    log_norm = np.log(np.pi**2 * tau * tau / 4) - 2 * np.log(lam)
    log_geo = 2 * np.log(s2) - 2 * np.log(s[:, 2]) - np.log(np.pi * ci * co)
    shadow = shadowing(ci, sigma0, tau) * shadowing(co, sigma0, tau)
    fres = conductor_reflectance(cos_d[:, None], n, k)
    return (fres * shadow[:, None]) * np.exp(ls + log_norm + log_geo[:, None])


def compiled_lobe(wi, wo, lam, n, k, ks, kd, sigma0, tau, series: str) -> np.ndarray:
    """kd/π + ks × :func:`lobe` by the fused kernel (:func:`_pair_kernel`), shape
    ``wi.shape[:-1] + (nb,)`` in the directions' precision (float32 or float64; the kernel
    computes in float64: ln S spans hundreds, beyond float32's 1e-6), 0 at or below the
    horizon; ``lam``, n, k, ks, kd broadcast to the bands. Where ks is 0 on every band (a
    fit's diffuse basis) the lobe is not evaluated."""
    nb = np.shape(lam)[0]
    lam = np.asarray(lam, np.float64)
    kz = (2 * np.pi / lam) ** 2
    table, meta = series_table()
    return kernels.run_pairs(
        _kernels()[3], wi, wo, nb, np.log(kz), kz,
        np.log(np.pi**2 * tau * tau / 4) - 2 * np.log(lam),
        *(kernels.band_factor(x, nb, np.float64) for x in (n, k, ks, np.asarray(kd) / np.pi)),
        float(sigma0), float(tau), SERIES_CODES[series] if np.any(np.asarray(ks) != 0) else -1,
        table, meta, TOL, *_hermite_tables(), _ratios())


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


def _table_kernel(g, b, out, table, meta, tol, bounds, counts, xs, ws, ratios):
    for i in prange(g.shape[0]):
        x = np.log(g[i])
        if x < meta[0] or x > meta[1]:
            out[i] = _series_one(g[i], b[i], tol, bounds, counts, xs, ws, ratios)
        else:
            out[i] = _table_one(table, meta, x, np.sqrt(b[i] / (1.0 + g[i])))


def _table_one(table, meta, x, y):
    """:func:`_interpolate` of one (x, y); -inf, without reading the table, where y is
    beyond it (far from the lobe: most pairs of a narrow one)."""
    if y > meta[4]:
        return -np.inf
    u = (x - meta[0]) * meta[2]
    fi = min(max(np.floor(u), 0.0), meta[3] - 1.0)
    fine = y < meta[5]
    v = y * meta[6] if fine else (y - meta[5]) * meta[7]
    fj = min(max(np.floor(v), 0.0), meta[8] - 1.0 if fine else meta[9] - 1.0)
    first = U(fi * meta[10] + (fj if fine else fj + meta[8] + 3.0))
    width = U(meta[10])
    x0, x1, x2, x3 = lagrange_weights(u - fi)
    y0, y1, y2, y3 = lagrange_weights(v - fj)
    r0, r1, r2, r3 = first, first + width, first + U(2) * width, first + U(3) * width
    acc = x0 * (y0 * table[r0] + y1 * table[r0 + U(1)] + y2 * table[r0 + U(2)]
                + y3 * table[r0 + U(3)])
    acc += x1 * (y0 * table[r1] + y1 * table[r1 + U(1)] + y2 * table[r1 + U(2)]
                 + y3 * table[r1 + U(3)])
    acc += x2 * (y0 * table[r2] + y1 * table[r2 + U(1)] + y2 * table[r2 + U(2)]
                 + y3 * table[r2 + U(3)])
    acc += x3 * (y0 * table[r3] + y1 * table[r3 + U(1)] + y2 * table[r3 + U(2)]
                 + y3 * table[r3 + U(3)])
    return acc


def _exp64(x):
    return fast_exp(x, np.float64)


def _log64(x):
    return fast_log(x, np.float64)


def _erfc64(x):
    return fast_erfc(x, np.float64)


def _pair_kernel(wi, wo, lk, kz, log_norm, n, k, ks, kd, sigma0, tau, mode, table, meta,
                 stol, bounds, counts, xs, ws, ratios, out, tol, real):
    """kd + ks × :func:`lobe` in the calling convention of
    :func:`brdfkit.models.kernels.run_pairs`: per chunk of pairs, one branch-free loop over
    the pairs (σ, S(θi) S(θo) and the geometry, in fast_math's erfc, exp and log: it
    vectorizes; a pair below the horizon is computed with its cosines raised to 1e-300 and
    then given the values that read the table harmlessly), then per band a branch-free loop
    reading the table (``mode`` 0; the exact sums of ``mode`` 1 and 2 per element), the few
    x off the grid by the exact series, and one loop for F and the output."""
    pairs, nb = U(wi.shape[0] // 3), U(kz.shape[0])
    tasks = (pairs + U(BLOCK - 1)) // U(BLOCK)
    not_units = np.zeros(tasks, np.float64)
    quarter = tau * tau / 4
    kz_min = kz.min() if nb else 1.0
    for task in prange(tasks):
        bad_here = 0.0
        lsz, gq, bq = np.empty(CHUNK), np.empty(CHUNK), np.empty(CHUNK)
        pre, cd, ls = np.empty(CHUNK), np.empty(CHUNK), np.empty(CHUNK)
        ok, bad = np.empty(CHUNK, np.bool_), np.empty(CHUNK)
        start = task * U(BLOCK)
        for lo in range(start, min(pairs, start + U(BLOCK)), U(CHUNK)):
            m = min(pairs, lo + U(CHUNK)) - lo
            for q in range(m):  # per pair
                i = U(3) * (lo + q)
                bad[q] = not_unit(wi, i, tol, real) + not_unit(wo, i, tol, real)
                ci, co = np.float64(wi[i + U(2)]), np.float64(wo[i + U(2)])
                up = (ci > 0.0) & (co > 0.0)
                ok[q] = up
                ci, co = max(ci, 1e-300), max(co, 1e-300)
                sx = np.float64(wi[i]) + np.float64(wo[i])
                sy = np.float64(wi[i + U(1)]) + np.float64(wo[i + U(1)])
                sz = ci + co
                s_xy2 = sx * sx + sy * sy
                s2 = s_xy2 + sz * sz
                ki, si = slope_terms(ci, sigma0, tau)
                ko, so = slope_terms(co, sigma0, tau)
                ss = sz * roughness_from(ki + ko, sigma0)
                cd[q] = min(np.sqrt(s2) / 2, 1.0) if up else 1.0
                lsz[q] = 2.0 * log(ss) if up else 0.0
                gq[q] = ss * ss if up else 1.0
                bq[q] = quarter * s_xy2 if up else 0.0
                pre[q] = log(si * so * s2 * s2 / (np.pi * ci * co * sz * sz)) if up else 0.0
            for q in range(m):  # (a sum in the loop above would keep it scalar)
                bad_here += bad[q]
            for c in range(nb):
                kc, lkc = kz[c], lk[c]
                if mode == 0:
                    for q in range(m):
                        ls[q] = _table_one(table, meta, lsz[q] + lkc,
                                           np.sqrt(bq[q] * kc / (1.0 + gq[q] * kc)))
                    for q in range(m):  # g off the grid: the exact series
                        x = lsz[q] + lkc
                        if ok[q] and (x < meta[0] or x > meta[1]):
                            ls[q] = _series_one(gq[q] * kc, bq[q] * kc, stol, bounds, counts,
                                                xs, ws, ratios)
                elif mode < 0:  # ks = 0: no lobe
                    for q in range(m):
                        ls[q] = -np.inf
                elif mode == 1:
                    for q in range(m):
                        ls[q] = (_series_one(gq[q] * kc, bq[q] * kc, stol, bounds, counts, xs,
                                             ws, ratios) if ok[q] else -np.inf)
                else:
                    for q in range(m):
                        ls[q] = (_westin_one(gq[q] * kc, bq[q] * kc, gq[q] * kz_min, stol,
                                             ratios) if ok[q] else -np.inf)
                a, e, s, d, ln_c = n[c], k[c], ks[c], kd[c], log_norm[c]
                for q in range(m):
                    f = d
                    if ls[q] > -np.inf:  # (no F or exp where the lobe is 0)
                        f += s * (conductor_reflectance(cd[q], a, e, np.float64)
                                  * np.exp(ls[q] + pre[q] + ln_c))
                    out[(lo + q) * nb + c] = real(f) if ok[q] else real(0)
        not_units[task] = bad_here
    return int(not_units.sum())


@functools.cache
def _kernels():
    """(series, westin, table, pairs): :func:`log_series`, :func:`log_westin_series`,
    :func:`log_series_table` and :func:`compiled_lobe` compiled by numba (imported here, on
    the first call that needs one): the loops above in a namespace holding the compiled
    formulas, each cached on disk."""
    from brdfkit.parallel import compile_kernels

    inline = [*fast_math.inline(), ("exp", _exp64), ("log", _log64), ("erfc", _erfc64),
              slope_terms, roughness_from, shadowing, effective_roughness,
              _log_integrand, _saddle, conductor_reflectance, lagrange_weights, _table_one,
              not_unit]
    called = [_direct_loop, _hermite_one, _series_one, _westin_one]
    return (compile_kernels(globals(), [_series_kernel, _westin_kernel, _table_kernel],
                            inline=inline, called=called)
            + compile_kernels(globals(), [_pair_kernel], inline=inline, called=called, rows=3))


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

    The series (``series`` parameter): ``table`` (the default) interpolates ln S in a table
    of the exact series, within 1e-6 of it (a relative 1e-6 of the lobe) wherever ln S >=
    -200, and is 0 where S < e^-200 (:func:`log_series_table`); ``exact`` sums it to a
    relative remainder below 1e-10 where its largest term lies below m = 30, and otherwise
    evaluates it as an integral by Gauss-Hermite quadrature over √m about its saddle point,
    within 1e-9 of the full sum (:func:`log_series`, tested against a long plain-Python
    sum); ``westin`` is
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
    compared = False  # ``--models he-torrance`` adds it (a MERL-size fit: ~40 s CPU here)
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
        ParameterSpec("series", "table", choices=tuple(SERIES_CODES),
                      doc="evaluation of the directional-diffuse series: table (to 1e-6), "
                          "exact (to 1e-9) or Westin's (bbm NganHe: 64 terms, rough limit "
                          "for g > 18)"),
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
        ks = np.broadcast_to(np.asarray(p["ks"], np.float64), (nb,))
        if i.size and np.any(ks != 0):  # a lobe scaled by 0 is 0 (a fit's diffuse basis)
            f[i] = lobe(wi[i], wo[i], lam, n, k, sigma0, tau, p["series"], compiled=False)
        f *= ks
        f += np.broadcast_to(np.asarray(p["kd"], np.float64), (nb,)) / np.pi
        return f.reshape(*shape, nb)

    def _eval_compiled(self, wi, wo, bands, p):
        n, k = conductor_index(p["eta"], p["k"])
        return compiled_lobe(wi, wo, wavelengths_um(bands), n, k, p["ks"], p["kd"],
                             p["sigma0"], p["tau"], p["series"])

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
