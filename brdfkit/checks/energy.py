"""Energy: directional albedo and the white furnace.

- Directional albedo, a(wi) = ∫ f(wi, wo) cos θo dωo: the fraction of the
  light arriving from wi that is reflected.
- White furnace, F(wo) = ∫ f(wi, wo) cos θi dωi: the radiance reflected toward
  wo under a uniform environment of radiance 1.

For a reciprocal BRDF the two are the same function; for a non-reciprocal
one (Phong) they differ, and energy conservation needs both <= 1.

Each is computed by quadrature in polar coordinates about the mirror
direction, on panels graded toward it (:func:`brdfkit.geometry.quadrature.
mirror_quadrature`), so that lobes from diffuse to near-mirror are resolved
and the horizon is a boundary of the node grid. Accuracy is controlled by
refinement: the node counts (per panel, azimuth) start at ``start`` and double
until two successive estimates agree to ``rtol`` (relative, per band) or
``levels`` doublings are spent; the last difference is reported as the
quadrature error and ``converged`` says whether it met ``rtol``. A Monte
Carlo estimate with the model's own sampler (``sample(wo, u) -> (wi, pdf)``),
with its standard error, is reported beside it as an independent estimate;
for the albedo the sampler is asked for directions around wi, which is
unbiased for any sampler whose pdf covers the lobe.
"""

from __future__ import annotations

import functools

import numpy as np

from brdfkit.checks.result import CheckResult, WorstCase
from brdfkit.geometry.quadrature import mirror_quadrature
from brdfkit.geometry.vectors import spherical_to_cartesian
from brdfkit.spectral.bands import Bands

THETA_DEG = (0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 85.0, 89.0, 89.5)
PHI_DEG = (0.0, 90.0)
"""Azimuths swept: the tangent and bitangent axes of an anisotropic model."""
TOL = 1e-3
"""An albedo or furnace value up to 1 + TOL passes."""
LEVELS = 2
"""Doublings of the node counts :func:`refined_sweep` may spend."""


def sweep_work(count: int, levels: int = LEVELS) -> int:
    """The work of :func:`refined_sweep` over ``count`` directions, in estimates at the
    starting node counts (a doubling of both costs four times as much): the steps it
    advances a progress task by."""
    return count * sum(4**level for level in range(levels + 1))


def sweep_directions(theta_deg=THETA_DEG, phi_deg=PHI_DEG) -> tuple[np.ndarray, np.ndarray]:
    """(angles (K, 2) in degrees, unit vectors (K, 3)) of the θ × φ sweep."""
    t, p = np.meshgrid(np.asarray(theta_deg, float), np.asarray(phi_deg, float), indexing="ij")
    angles = np.stack([t.ravel(), p.ravel()], -1)
    return angles, spherical_to_cartesian(np.radians(angles[:, 0]), np.radians(angles[:, 1]))


def refined_sweep(integrand, directions, rtol: float = 1e-5, start=(8, 128),
                  levels: int = LEVELS, task=None):
    """∫_H² integrand(w, ω) cos θω dω for each w of ``directions`` (K, 3), refined (see the
    module doc).

    ``integrand(w, nodes (M, 3)) -> (M, nb)``. Returns (values (K, nb), error estimates (K,),
    node counts (per panel, azimuth) per direction, whether every direction converged).
    ``task`` (a :class:`brdfkit.progress.Task`) advances by :func:`sweep_work` in all.
    """

    def estimate(w, nodes):
        dirs, cosine_weights = cached_quadrature(tuple(float(c) for c in w), *nodes)
        return cosine_weights @ integrand(w, dirs)

    def step(n: int) -> None:
        if task is not None:
            task.advance(n)

    nodes = tuple(start)
    values = []
    for w in directions:
        values.append(estimate(w, nodes))
        step(1)
    values = np.array(values)
    errors = np.full(len(directions), np.inf)
    used = [nodes] * len(directions)
    done = np.zeros(len(directions), dtype=bool)
    for level in range(1, levels + 1):
        nodes = (2 * nodes[0], 2 * nodes[1])
        step(4**level * int(done.sum()))  # converged already: nothing to refine
        for k in np.flatnonzero(~done):
            finer = estimate(directions[k], nodes)
            errors[k] = np.max(np.abs(finer - values[k]))
            values[k], used[k] = finer, nodes
            done[k] = errors[k] <= rtol * max(1.0, float(np.max(np.abs(finer))))
            step(4**level)
        if done.all():
            step(sweep_work(len(directions), levels) - sweep_work(len(directions), level))
            break
    return values, errors, used, bool(done.all())


@functools.lru_cache(maxsize=64)
def cached_quadrature(w: tuple, *nodes) -> tuple[np.ndarray, np.ndarray]:
    """The nodes of :func:`~brdfkit.geometry.quadrature.mirror_quadrature` of direction
    ``w`` (a tuple), C-contiguous, and their weights times each node's cos θ, kept per
    process (not to be written: writable, since numba compiles a read-only array as
    another type): every check of a report sweeps the same directions at the same node
    counts, and building the nodes costs as much as evaluating a model on them."""
    dirs, weights = mirror_quadrature(np.array(w), *nodes)
    return np.ascontiguousarray(dirs), weights * dirs[:, 2]


def albedo_quadrature(brdf, directions, bands, **refine):
    """a(wi) for each wi of ``directions`` (K, 3), as returned by :func:`refined_sweep`."""
    return refined_sweep(lambda w, d: brdf.eval(_along(w, d), d, bands), directions, **refine)


def furnace_quadrature(brdf, directions, bands, **refine):
    """F(wo) for each wo of ``directions`` (K, 3), as returned by :func:`refined_sweep`."""
    return refined_sweep(lambda w, d: brdf.eval(d, _along(w, d), bands), directions, **refine)


def _along(w, nodes) -> np.ndarray:
    """The fixed direction ``w`` repeated for each of ``nodes``, contiguous: a kernel reads
    flat contiguous rows, and a sum's terms would each copy a broadcast view."""
    return np.tile(np.asarray(w, nodes.dtype), (len(nodes), 1))


def albedo_mc(model, directions, bands, n: int = 2**14, seed: int = 0):
    """Monte Carlo a(wi) with the model's sampler: (mean (K, nb), standard error (K, nb))."""
    return _mc(model, directions, bands, n, seed, albedo=True)


def furnace_mc(model, directions, bands, n: int = 2**14, seed: int = 0):
    """Monte Carlo F(wo) with the model's sampler: (mean (K, nb), standard error (K, nb))."""
    return _mc(model, directions, bands, n, seed, albedo=False)


def _mc(model, directions, bands, n, seed, albedo):
    bands = Bands.parse(bands)
    fixed = np.broadcast_to(np.asarray(directions, float)[:, None, :], (len(directions), n, 3))
    u = np.random.default_rng(seed).random((len(directions), n, 2))
    w, pdf = model.sample(fixed, u)
    valid = (pdf > 0) & np.isfinite(pdf) & np.all(np.isfinite(w), axis=-1)
    w = np.where(valid[..., None], w, np.array([0.0, 0.0, 1.0]))
    f = model.eval(fixed, w, bands) if albedo else model.eval(w, fixed, bands)
    with np.errstate(divide="ignore", invalid="ignore"):
        weight = np.where(valid, np.maximum(w[..., 2], 0.0) / pdf, 0.0)
    g = f * weight[..., None]
    return g.mean(axis=1), g.std(axis=1, ddof=1) / np.sqrt(n)


def check_albedo(brdf, bands: Bands | str = "rgb", claimed: bool | None = None,
                 theta_deg=THETA_DEG, phi_deg=PHI_DEG, tol: float = TOL,
                 mc_samples: int = 2**14, seed: int = 0, claim_note: str = "",
                 **refine) -> CheckResult:
    """Energy conservation from the incident side: max over the sweep of a(wi) <= 1 + tol.
    ``refine``: :func:`refined_sweep`'s keywords (``task`` included)."""
    return _check("albedo", "wi", albedo_quadrature, albedo_mc, brdf, bands, claimed, claim_note,
                  theta_deg, phi_deg, tol, mc_samples, seed, refine)


def check_furnace(brdf, bands: Bands | str = "rgb", claimed: bool | None = None,
                  theta_deg=THETA_DEG, phi_deg=PHI_DEG, tol: float = TOL,
                  mc_samples: int = 2**14, seed: int = 0, claim_note: str = "",
                  **refine) -> CheckResult:
    """Energy conservation under a white furnace: max over the sweep of F(wo) <= 1 + tol.
    ``refine``: :func:`refined_sweep`'s keywords (``task`` included)."""
    return _check("furnace", "wo", furnace_quadrature, furnace_mc, brdf, bands, claimed, claim_note,
                  theta_deg, phi_deg, tol, mc_samples, seed, refine)


def _check(prop, side, quadrature, mc, brdf, bands, claimed, claim_note, theta_deg, phi_deg,
           tol, mc_samples, seed, refine):
    bands = Bands.parse(bands)
    angles, dirs = sweep_directions(theta_deg, phi_deg)
    values, errors, nodes, converged = quadrature(brdf, dirs, bands, **refine)
    k, b = np.unravel_index(np.argmax(values), values.shape)
    where = tuple(float(a) for a in angles[k])
    worst = WorstCase(float(values[k, b]), **{side: where}, band=bands.labels[b])
    details = {"theta_deg": angles[:, 0], "phi_deg": angles[:, 1], "bands": bands.labels,
               "quadrature": values, "quadrature_error": errors, "nodes": nodes[k],
               "converged": converged}
    summary = (f"max {prop} {values[k, b]:.6g} (quadrature error {errors[k]:.2g}, "
               f"{nodes[k][0]}x{nodes[k][1]} nodes)")
    if hasattr(brdf, "sample"):
        mean, se = mc(brdf, dirs, bands, mc_samples, seed)
        agrees = bool(np.all(np.abs(mean - values) <= 5 * se + 1e-6 * (1 + np.abs(values))))
        details.update(monte_carlo=mean, standard_error=se, monte_carlo_agrees=agrees)
        summary += f"; Monte Carlo {mean[k, b]:.6g} ± {se[k, b]:.2g}"
    if not converged:
        summary += "; quadrature not converged"
    return CheckResult(prop, bool(values[k, b] <= 1 + tol), claimed, worst,
                       f"max {prop} <= 1 + {tol:g}", summary=summary, details=details,
                       claim_note=claim_note)
