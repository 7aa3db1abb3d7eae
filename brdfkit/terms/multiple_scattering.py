"""Multiple-scattering energy compensation of a microfacet lobe (Kulla & Conty 2017).

A microfacet BRDF f_ss counts one bounce on the microsurface; the light that its masking
G removes is lost, up to ~70 % of it for a rough GGX lobe. C. Kulla and A. Conty,
"Revisiting Physically Based Shading at Imageworks", SIGGRAPH 2017 course "Physically
Based Shading in Theory and Practice" (slides; the energy-compensation section, after
Kelemen & Szirmay-Kalos 2001, "A Microfacet Based Coupled Specular-Matte BRDF Model with
Importance Sampling", Eurographics short papers, section 2.2), add the lobe

    f_ms(wi, wo) = (1 - E(μi)) (1 - E(μo)) / (π (1 - E_avg)),                         (KC 1)
    E(μ) = ∫ f_ss(wi, wo) cos θi dωi  with F = 1 (the directional albedo, μ = cos θo),
    E_avg = 2 ∫₀¹ E(μ) μ dμ,

whose albedo ∫ f_ms cos θi dωi is 1 - E(μo) exactly, so that with F = 1 the sum reflects
all light at every incidence; it is symmetric in μi, μo (reciprocal). With Fresnel, the
light that bounces k >= 2 times is weighted by F_avg^k, F_avg = 2 ∫₀¹ F(μ) μ dμ the
hemispherical average of F; the series E_avg F_avg² (1 - E_avg) Σ_k [F_avg (1 - E_avg)]^k
over the F = 1 energy (1 - E_avg) gives the factor

    F_ms = F_avg² E_avg / (1 - F_avg (1 - E_avg)),       f_ms' = F_ms f_ms,          (KC 2)

(1 for F_avg = 1). (KC 1) and (KC 2) are this module's labels: the slide deck was not at
hand to cite slide numbers, and the forms here are re-derived above and agree with the
implementations that cite it (DreamWorks MoonRay's CookTorranceEnergyCompensation, which
gives (KC 1) as Kelemen 2001 section 2.2, and others), the slide for F_avg being cited by
one of them as slide 18.

F_avg: for Schlick's F, 2 ∫ (F0 + (1 - F0)(1 - μ)⁵) μ dμ = F0 + (1 - F0)/21 =
(20 F0 + 1)/21 exactly (2 ∫ (1 - μ)⁵ μ dμ = 2 B(2, 6) = 1/21). For the exact dielectric
and conductor F, Gauss-Legendre quadrature per band: F = 1 on [0, μc], μc = sqrt(1 - n²)
the critical cosine of a real index n < 1 (0 otherwise), and 32 nodes in y on [μc, 1]
with μ = μc + (1 - μc) y², which removes the square-root behaviour of F just above the
critical angle (the result meets the identity 1 - F_avg(1/η) = (1 - F_avg(η))/η² to
1e-12).

E(μ, α) is tabulated once per (distribution, masking, Beckmann Λ form) with F = 1, on
32 x 32 nodes: μ_j = (j/31)² (dense toward grazing, where E changes fastest) and
α_k = (k/31)², i.e. uniform in sqrt(α) over [0, 1] (α = 0 is the mirror, E = 1; the μ = 0
node is E at μ = 1e-5). Between nodes E is bilinear in (μ, sqrt α); E_avg is the exact
integral of that interpolant over μ, so that the albedo of f_ms is exactly 1 - E_table(μo)
and a white furnace sees 1 + E(μo) - E_table(μo): only the interpolation error. Measured
against :func:`directional_albedo` with 80 x 40 nodes at 40 random α in [0.01, 1]
(log-uniform) times 45 random μ, max |E_table - E| is 8e-4 (ggx), 1.3e-3 (beckmann,
gaussian) for θ <= 80 deg (1e-3 for α >= 0.2) and 5.3e-3 from 80 to 89.7 deg, every
masking; blinn with a Smith masking up to 8e-3, where its E crosses 1 (clipped, below).
α above 1 is clamped to 1. An anisotropic lobe takes
the table of α = sqrt(αu αv) (an approximation: E of an anisotropic lobe depends on the
azimuth of wo too). Where the single-scattering albedo exceeds 1 (blinn and gaussian with
a Smith masking borrow Beckmann's Λ) the table holds 1 there and f_ms adds nothing.

Each node is the half-vector quadrature E(μo) = ∫ D(h) G(wi, wo, h) (wo·h)/μo dω_h with
wi = 2 (wo·h) h - wo (dωi = 4 |wo·h| dω_h): θh on two panels split where the ring of
constant θh starts to cross the horizon of wi, θh = (π/2 - θo)/2, and ends there,
(π/2 + θo)/2 (above it every wi is below the horizon), in the variable v with
s = 1 - (1 - v)², s = tan²θh / (α² + tan²θh) (the GGX slope CDF of width α, so a lobe of
any width is resolved; the square root removes the (1 - s)^(-1/2) of (wo·h)/μo for
grazing wo); φh on [0, φb(θh)] (mirror symmetric), φb where wi meets the horizon, so the
integrand is smooth on every panel (Smith: error < 1e-6 with 40 x 20 nodes per panel;
v-cavity, whose min() kinks inside, < 1e-4). The D and G are those of
:mod:`brdfkit.terms`, the same objects the models evaluate.

Tables are computed at first use (about a second each), kept in memory, and cached as
``.npy`` files in ``$BRDFKIT_CACHE_DIR/tables`` (else platformdirs'
``user_cache_dir("brdfkit")``), written atomically (:func:`brdfkit.files.atomic_write`);
the file name carries :data:`VERSION`, the grid, the quadrature and a digest of the D, Λ
and G code, so a change to any of them computes a new table. No numbers are shipped.
"""

from __future__ import annotations

import functools
import hashlib
import re
import threading
from pathlib import Path

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.files import atomic_write, tables_dir
from brdfkit.terms import fresnel
from brdfkit.terms.distribution import BECKMANN_G1, DISTRIBUTIONS, distribution
from brdfkit.terms.masking import (
    MASKING,
    masking,
    smith_correlated_g,
    smith_g,
    v_cavity_g,
)

VERSION = 1
"""The table format and method; bump it to make every cached table be recomputed."""
N_MU = 32
N_ALPHA = 32
MU_NODES = (np.arange(N_MU) / (N_MU - 1)) ** 2
"""μ_j = (j/31)²: dense toward grazing incidence."""
SQRT_ALPHA_NODES = np.arange(N_ALPHA) / (N_ALPHA - 1)
"""sqrt(α_k): α_k = (k/31)² over [0, 1]."""
MU_ZERO = 1e-5
"""The μ at which the μ = 0 column is evaluated (E has a finite limit there)."""
QUADRATURE = (40, 20)
"""Nodes per θh panel (two panels) and per φh range of each :func:`directional_albedo`."""
FRESNEL_NODES = 32
CHOICES = ("none", "kulla-conty")

_MEMORY: dict[tuple, AlbedoTable] = {}
_LOCK = threading.Lock()


def directional_albedo(dist: str, mask: str, g1: str, mu, alpha: float,
                       nodes: tuple[int, int] = QUADRATURE) -> np.ndarray:
    """E(μ) = ∫ f_ss(wi, wo) cos θi dωi (F = 1, ks = 1) of the lobe with distribution
    ``dist`` (isotropic, roughness ``alpha``), masking ``mask`` and Beckmann Λ form ``g1``,
    for wo at cos θo = ``mu`` (an array, each in (0, 1]); the module doc has the rule."""
    mu = np.atleast_1d(np.asarray(mu, dtype=np.float64))
    if np.any(~(mu > 0)) or np.any(mu > 1):
        raise BRDFKitError("directional_albedo: every mu must lie in (0, 1]")
    d = distribution(dist, alpha, alpha, g1=g1)
    g_func = masking(mask)
    n_s, n_phi = nodes
    sin_o = np.sqrt(np.maximum(0.0, 1.0 - mu * mu))
    theta_o = np.arctan2(sin_o, mu)
    a2 = float(alpha) ** 2

    def v_of(theta):  # v of θh: s = tan²/(α² + tan²), v = 1 - sqrt(1 - s)
        t2 = np.tan(np.minimum(theta, np.pi / 2)) ** 2
        return 1.0 - np.sqrt(a2 / (a2 + t2))

    x, wx = np.polynomial.legendre.leggauss(n_s)
    edges = np.stack([np.zeros_like(mu), v_of((np.pi / 2 - theta_o) / 2),
                      v_of((np.pi / 2 + theta_o) / 2)], -1)          # (n_mu, 3)
    lo, width = edges[:, :-1, None], np.diff(edges, axis=-1)[..., None]
    v = (lo + width * 0.5 * (x + 1)).reshape(len(mu), -1)
    wv = (width * 0.5 * wx).reshape(len(mu), -1)
    one_v = 1.0 - v
    s = 1.0 - one_v * one_v
    ws = wv * 2.0 * one_v
    t = np.sqrt(s / one_v**2)                    # tan θh / α = sqrt(s / (1 - s))
    theta = np.arctan(float(alpha) * t)
    with np.errstate(divide="ignore", invalid="ignore"):
        dtheta = np.where(t > 0, float(alpha) / (1 + a2 * t * t) / (2 * t * one_v**4), 0.0)
    hz, hs = np.cos(theta)[..., None], np.sin(theta)[..., None]
    m, so = mu[:, None, None], sin_o[:, None, None]
    # wi_z = 2 (wo·h) h_z - μ > 0  <=>  cos φ > μ (1 - 2 h_z²) / (2 h_z sin θo sin θh)
    num, den = m * (1 - 2 * hz * hz), 2 * hz * so * hs
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.where(den > 0, num / np.where(den > 0, den, 1.0),
                     np.where(num < 0, -np.inf, np.inf))
    phi_b = np.arccos(np.clip(q, -1.0, 1.0))
    xp, wp = np.polynomial.legendre.leggauss(n_phi)
    phi = phi_b * 0.5 * (xp + 1)
    weights = (ws * dtheta * np.sin(theta))[..., None] * phi_b * wp   # x 2: φ and -φ
    h = np.stack(np.broadcast_arrays(hs * np.cos(phi), hs * np.sin(phi), hz), -1)
    wo = np.stack(np.broadcast_arrays(so, np.zeros_like(so), m), -1)
    c = np.sum(h * wo, -1)
    wi = 2 * c[..., None] * h - wo
    with np.errstate(all="ignore"):
        value = d.D(h) * g_func(d, wi, np.broadcast_to(wo, wi.shape), h) * np.maximum(c, 0) / m
    value = np.where(np.isfinite(value), value, 0.0)
    return np.sum(value * weights, axis=(1, 2))


def _average_over_mu(e: np.ndarray) -> np.ndarray:
    """2 ∫₀¹ E(μ) μ dμ of E piecewise linear in μ between :data:`MU_NODES` (last axis):
    on a cell [a, b], 2 ∫ E μ dμ = (b - a) (E_a (2a + b) + E_b (a + 2b)) / 3."""
    a, b = MU_NODES[:-1], MU_NODES[1:]
    return np.sum((b - a) * (e[..., :-1] * (2 * a + b) + e[..., 1:] * (a + 2 * b)), -1) / 3


class AlbedoTable:
    """E(μ, α) on the module's grid (``values`` of shape (N_ALPHA, N_MU)) with its
    bilinear lookup and the matching E_avg(α)."""

    def __init__(self, key: tuple[str, str, str], values: np.ndarray):
        values = np.asarray(values, dtype=np.float64)
        if values.shape != (N_ALPHA, N_MU) or not np.all(np.isfinite(values)):
            raise BRDFKitError(f"an albedo table needs {N_ALPHA} x {N_MU} finite values")
        self.key = key
        self.values = np.clip(values, 0.0, 1.0)
        self.averages = _average_over_mu(self.values)

    def _alpha_cell(self, alpha):
        x = np.sqrt(np.clip(np.asarray(alpha, dtype=np.float64), 0.0, 1.0)) * (N_ALPHA - 1)
        with np.errstate(invalid="ignore"):
            k = np.clip(x.astype(np.intp), 0, N_ALPHA - 2)
        return k, x - k

    def albedo(self, mu, alpha) -> np.ndarray:
        """E(μ, α), bilinear in (μ, sqrt α); μ clipped to [0, 1], α to [0, 1]."""
        mu = np.clip(np.asarray(mu, dtype=np.float64), 0.0, 1.0)
        with np.errstate(invalid="ignore"):  # NaN: any cell, NaN out
            j = np.clip((np.sqrt(mu) * (N_MU - 1)).astype(np.intp), 0, N_MU - 2)
        t = (mu - MU_NODES[j]) / (MU_NODES[j + 1] - MU_NODES[j])
        k, u = self._alpha_cell(alpha)
        e = self.values
        return ((1 - u) * ((1 - t) * e[k, j] + t * e[k, j + 1])
                + u * ((1 - t) * e[k + 1, j] + t * e[k + 1, j + 1]))

    def row(self, alpha: float) -> np.ndarray:
        """E at the μ nodes for one α (linear in sqrt α between the table's rows)."""
        k, u = self._alpha_cell(float(alpha))
        return (1 - u) * self.values[k] + u * self.values[k + 1]

    def average(self, alpha) -> np.ndarray:
        """E_avg(α) = 2 ∫ E(μ, α) μ dμ of the interpolant (linear in sqrt α between nodes)."""
        k, u = self._alpha_cell(alpha)
        return (1 - u) * self.averages[k] + u * self.averages[k + 1]


def table_key(dist: str, mask: str, g1: str) -> tuple[str, str, str]:
    """(distribution, masking, Λ form) with the Λ form that the lobe actually reads: the
    V-cavity G reads no Λ, and a distribution with one Λ (GGX) ignores the choice."""
    cls = DISTRIBUTIONS.get(str(dist).strip().lower())
    if cls is None:
        raise BRDFKitError(f"unknown microfacet distribution {dist!r}")
    if str(mask).strip().lower() not in MASKING:
        raise BRDFKitError(f"unknown masking function {mask!r}")
    if g1 not in BECKMANN_G1:
        raise BRDFKitError(f"unknown Beckmann G1 form {g1!r}")
    read = g1 if (mask != "v-cavity" and g1 in cls.lambda_formulas) else "exact"
    return cls.name, str(mask).strip().lower(), read


def albedo_table(dist: str, mask: str, g1: str = "exact", cache=None) -> AlbedoTable:
    """The table of E for that lobe: from memory, else from the disk cache, else computed
    (and then stored in both); ``cache`` overrides the cache folder (module doc)."""
    key = table_key(dist, mask, g1)
    folder = tables_dir(cache)
    with _LOCK:
        table = _MEMORY.get((key, folder))
        if table is None:
            table = _load_or_compute(key, folder)
            _MEMORY[(key, folder)] = table
        return table


def table_path(key: tuple[str, str, str], folder: Path) -> Path | None:
    """The cache file of a table (None where a name is not a plain file name)."""
    name = "-".join(key)
    if not re.fullmatch(r"[A-Za-z0-9_.\-]+", name):
        return None
    return folder / (f"kulla-conty-E-v{VERSION}-{name}-mu{N_MU}sq-alpha{N_ALPHA}sqrt-"
                     f"q{QUADRATURE[0]}x{QUADRATURE[1]}-{_digest(key)}.npy")


def _load_or_compute(key, folder: Path) -> AlbedoTable:
    path = table_path(key, folder)
    if path is not None and path.is_file():
        try:
            return AlbedoTable(key, np.load(path, allow_pickle=False))
        except (OSError, ValueError, BRDFKitError):
            pass  # unreadable or of another shape: compute it again
    table = AlbedoTable(key, compute_table(*key))
    if path is not None:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            with atomic_write(path) as f:
                np.save(f, table.values, allow_pickle=False)
        except OSError:
            pass  # a read-only cache costs the computation next time, nothing else
    return table


def compute_table(dist: str, mask: str, g1: str) -> np.ndarray:
    """E on the grid, (N_ALPHA, N_MU): 1 at α = 0 (a mirror), quadrature elsewhere."""
    mu = np.maximum(MU_NODES, MU_ZERO)
    rows = [np.ones(N_MU)]
    rows += [directional_albedo(dist, mask, g1, mu, a * a) for a in SQRT_ALPHA_NODES[1:]]
    return np.array(rows)


def _digest(key) -> str:
    """8 hex digits of the code that E depends on: the distribution's D, Λ and constants,
    the masking function and its formula, and this module's quadrature."""
    cls = DISTRIBUTIONS[key[0]]
    d = cls(0.5, 0.5, g1=key[2])
    funcs = [cls.d_formula, d.lambda_formula, cls.constants, cls.D, cls.lambda_,
             cls._alpha2_tan2, MASKING[key[1]], v_cavity_g, smith_g, smith_correlated_g,
             directional_albedo, compute_table]
    h = hashlib.sha1()
    for f in funcs:
        _hash_code(h, getattr(f, "__func__", f).__code__)
    return h.hexdigest()[:8]


def _hash_code(h, code) -> None:
    h.update(code.co_code)
    h.update(repr(code.co_names).encode())
    for c in code.co_consts:
        if hasattr(c, "co_code"):
            _hash_code(h, c)
        else:
            h.update(repr(c).encode())


# Fresnel ----------------------------------------------------------------------------------
def fresnel_average(kind: str, a=0.0, b=0.0, n: int = FRESNEL_NODES) -> np.ndarray:
    """F_avg = 2 ∫₀¹ F(μ) μ dμ of the Fresnel term ``kind`` with its inputs (a, b) as the
    microfacet models pass them: schlick (F0, -), dielectric (η, -), conductor (n, k),
    none (-, -). Scalar inputs give a scalar, (nb,) ones (nb,) (module doc)."""
    if kind == "none":
        return np.float64(1.0)
    if kind == "schlick":
        f0 = np.asarray(a, dtype=np.float64)
        return (20.0 * f0 + 1.0) / 21.0
    if kind == "dielectric":
        n_real, k = fresnel.dielectric_index(a), np.zeros_like(np.asarray(a, dtype=np.float64))
    elif kind == "conductor":
        n_real, k = (np.asarray(v, dtype=np.float64) for v in np.broadcast_arrays(a, b))
    else:
        raise BRDFKitError(f"unknown Fresnel term {kind!r}")
    n_real, k = np.broadcast_arrays(np.asarray(n_real, np.float64), np.asarray(k, np.float64))
    mu_c = np.where((k == 0) & (n_real < 1), np.sqrt(np.maximum(0.0, 1.0 - n_real**2)), 0.0)
    y, wy = _unit_gauss(n)                          # μ = μc + (1 - μc) y²: F - 1 goes as
    span = (1 - mu_c)[..., None]                    # sqrt(μ - μc) above the critical angle
    mu = mu_c[..., None] + span * y * y             # (..., n)
    wmu = span * 2 * y * wy
    if kind == "dielectric":
        f = fresnel.dielectric_rs_rp(mu, n_real[..., None])
        f = 0.5 * (f[0] + f[1])
    else:
        with np.errstate(divide="ignore", invalid="ignore"):
            f = fresnel.conductor_reflectance(mu, n_real[..., None], k[..., None])
    return mu_c**2 + 2 * np.sum(wmu * mu * f, -1)


@functools.lru_cache(maxsize=8)
def _unit_gauss(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [0, 1]."""
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1), 0.5 * w


def fresnel_factor(f_avg, e_avg) -> np.ndarray:
    """F_ms = F_avg² E_avg / (1 - F_avg (1 - E_avg)) (KC 2)."""
    f_avg, e_avg = np.asarray(f_avg, np.float64), np.asarray(e_avg, np.float64)
    return f_avg * f_avg * e_avg / (1.0 - f_avg * (1.0 - e_avg))


def kulla_conty(mu_i, mu_o, alpha: float, table: AlbedoTable, f_avg=1.0) -> np.ndarray:
    """F_ms (1 - E(μi)) (1 - E(μo)) / (π (1 - E_avg)) of shape (..., nb) (nb from
    ``f_avg``, 1 for a scalar), 0 where μi or μo <= 0 or where E_avg = 1 (a mirror)."""
    lobe, factor = kulla_conty_parts(mu_i, mu_o, alpha, table, f_avg)
    return lobe[..., None] * factor


def kulla_conty_parts(mu_i, mu_o, alpha: float, table: AlbedoTable, f_avg=1.0):
    """(f_ms of shape (...,), F_ms of shape (nb,)): :func:`kulla_conty` = their product,
    which a caller may form band by band."""
    mu_i, mu_o = np.asarray(mu_i, np.float64), np.asarray(mu_o, np.float64)
    e_avg = float(table.average(alpha))
    loss_avg = 1.0 - e_avg
    factor = fresnel_factor(np.atleast_1d(np.asarray(f_avg, np.float64)), e_avg)
    if loss_avg <= 1e-12:
        return np.zeros(np.broadcast_shapes(mu_i.shape, mu_o.shape)), factor
    # for one α the bilinear lookup is linear interpolation in μ along that α's row, here as
    # a + b μ on the cell j = floor(31 sqrt μ) (no search: 7x faster than np.interp)
    row = 1.0 - table.row(alpha)
    slope = np.diff(row) / np.diff(MU_NODES)
    slope = np.append(slope, slope[-1])                  # μ = 1 falls in cell 31: the last
    intercept = np.append(row[:-1], row[-2]) - slope * np.append(MU_NODES[:-1], MU_NODES[-2])

    def loss(mu):
        m = np.clip(mu, 0.0, 1.0)
        with np.errstate(invalid="ignore"):  # NaN: any cell, NaN out, then 0 (not above)
            j = np.clip((np.sqrt(m) * (N_MU - 1)).astype(np.intp), 0, N_MU - 1)
        return intercept[j] + m * slope[j]

    lobe = loss(mu_i)
    lobe *= loss(mu_o)
    lobe *= 1.0 / (np.pi * loss_avg)
    return np.where((mu_i > 0) & (mu_o > 0), lobe, 0.0), factor
