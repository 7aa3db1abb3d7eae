"""The physical constraint of a fit: directional albedo at most 1 at every incidence.

a(ωi) = ∫ f(ωi, ωo) cos θo dωo (``brdfkit.checks.energy``), per band, is computed by the
quadrature graded toward the mirror direction (:func:`brdfkit.geometry.quadrature.
mirror_quadrature`) at incidences θi in :data:`THETA_DEG` (φi = 0°, and 90° where the
fit may be anisotropic). Its nodes do not depend on the parameters, so the constraint
is a smooth function of them, and, being linear in f, it is linear in the parameters in
which the model is linear: the objective (``objective.Objective``) solves those under
a ≤ 1 exactly, as a bounded least-squares problem with linear inequality constraints
(a least-distance problem solved by NNLS, Lawson & Hanson 1974; SLSQP where that fails),
while the optimizer moves the others, with the gradient of the Lagrangian (the solve's
multipliers times ∂a/∂z) where the limit binds. Where no parameter is
linear, or the loss is not affine in f, the linear entries are scaled down until
a ≤ 1 (a reparametrization onto the feasible set), and with none at all an infeasible
point is penalized.

With 3 nodes per panel, 16 in azimuth and panels down to 10⁻³ rad from the mirror
direction, the albedo of GGX lobes of α from 10⁻³ to 1 and of a Lambertian term is
within 0.5 % of the converged quadrature at θi up to 80°. Beyond, the horizon cuts
into the lobe and the azimuth must be resolved: 3 nodes per panel, 128 in azimuth
(:data:`GRAZING_NODES`) keep GGX lobes of α from 0.01 to 0.3 within 0.3 % of 10⁵-node
quadratures at 85° and 89°. The fit checks its result with :func:`max_albedo` on the
finer nodes of ``brdfkit check`` (and the grazing ones) at θi = 0–80° in steps of 10°,
85° and 89°, φi = 0° and 90°, and where that exceeds 1 by more than :data:`CHECK_TOL`
fits once more with the limit lowered by the excess. The optimizer's nodes are those on
one side of the plane of incidence, weighted twice (``_nodes``): the same sums on half the
nodes, for an isotropic model and for one anisotropic along the tangent axes.
"""

from __future__ import annotations

import functools

import numpy as np

from brdfkit.geometry.quadrature import mirror_quadrature
from brdfkit.geometry.vectors import spherical_to_cartesian

THETA_DEG = (0.0, 30.0, 60.0, 80.0, 85.0, 89.0)
"""Incidences at which the optimizer's constraint is imposed."""
NODES = (3, 16, 1e-3)
"""mirror_quadrature(n_per_panel, n_chi, angle_min) of the optimizer's constraint."""
GRAZING_DEG = 80.0
GRAZING_NODES = (3, 128, 1e-3)
"""The nodes beyond :data:`GRAZING_DEG` (optimizer and check), where the horizon cuts into
a lobe and azimuth needs resolving: the coarse nodes miss up to 80 % of a sharp lobe."""
CHECK_THETA_DEG = (*(float(t) for t in range(0, 81, 10)), 85.0, 89.0)
CHECK_NODES = (8, 64, 1e-4)
"""The final check's incidences and nodes (those of ``brdfkit check`` without refinement)."""
LIMIT = 1.0
CHECK_TOL = 1e-4
"""The final check's allowance above :data:`LIMIT` before the fit is made again."""


class AlbedoQuadrature:
    """Fixed quadrature nodes for a(ωi) at a set of incidences; ``albedo(f)`` of model
    values ``f`` (M, nb) at (``wi``, ``wo``) is (K, nb), one row per incidence."""

    def __init__(self, anisotropic: bool, theta_deg=THETA_DEG, nodes=NODES,
                 limit: float = LIMIT):
        self.limit = limit
        """The albedo the fit may reach (:data:`LIMIT`, or below it where the final check
        found the quadrature's error above it)."""
        phis = (0.0, 90.0) if anisotropic else (0.0,)
        self.wi, self.wo, self.weight, self.starts = _nodes(
            tuple(float(t) for t in theta_deg), phis, tuple(nodes), True)
        self.incidences = [(t, p) for t in theta_deg for p in phis]

    @property
    def n(self) -> int:
        return len(self.wo)

    def evaluate(self, fn) -> np.ndarray:
        """``fn(wi, wo)`` at the nodes (the FitData protocol)."""
        return fn(self.wi, self.wo)

    def albedo(self, f) -> np.ndarray:
        return np.add.reduceat(self.weight[:, None] * np.asarray(f), self.starts, axis=0)


@functools.lru_cache(maxsize=8)
def _nodes(theta_deg: tuple, phis: tuple, nodes: tuple, mirrored: bool = False):
    """(wi, wo, weight × cos θo, start of each incidence's nodes) of
    :class:`AlbedoQuadrature`, kept per process (a compare makes them for every fit; not
    to be written, but writable: numba compiles a read-only array as another type).

    ``mirrored``: only the nodes on one side of the plane of incidence (y > 0 at φi = 0,
    x > 0 at φi = 90°), each weighted twice. The mirror across that plane (y → -y, or x →
    -x) keeps wi, which lies in it, and keeps f: an isotropic model reads the directions
    through their dot products with each other and the normal, which any mirror keeps, and
    every registered anisotropic one through its tangent-frame coordinates squared or as
    products of wi's and wo's (x_i x_o, y_i y_o), which these mirrors keep
    (tests/fitting/test_constraints.py checks each). Its integrand is even across the
    plane, and the mirror quadrature's azimuths pair up across it
    (:func:`~brdfkit.geometry.quadrature.mirror_quadrature`), so the sum is the same on half
    the nodes."""
    wi, wo, weight, starts = [], [], [], []
    for t in theta_deg:
        for p in phis:
            w = spherical_to_cartesian(np.radians(t), np.radians(p))
            dirs, wts = mirror_quadrature(w, *(nodes if t <= GRAZING_DEG else GRAZING_NODES))
            if mirrored and p in (0.0, 90.0):
                side = dirs[:, 1 if p == 0.0 else 0] > 0
                if 2 * side.sum() != len(dirs):
                    raise AssertionError("the mirror quadrature's nodes do not pair up")
                dirs, wts = dirs[side], 2 * wts[side]
            starts.append(sum(len(x) for x in wo))
            wi.append(np.broadcast_to(w, dirs.shape))
            wo.append(dirs)
            weight.append(wts * dirs[:, 2])
    out = (np.ascontiguousarray(np.concatenate(wi)), np.ascontiguousarray(np.concatenate(wo)),
           np.concatenate(weight), np.array(starts))
    return out


def max_albedo(brdf, bands, anisotropic: bool = True) -> tuple[float, tuple, int]:
    """(max a, (θi, φi) where, band index) of ``brdf`` on the final check's nodes."""
    q = AlbedoQuadrature(anisotropic, CHECK_THETA_DEG, CHECK_NODES)
    a = q.albedo(brdf.eval(q.wi, q.wo, bands))
    k, c = np.unravel_index(np.argmax(a), a.shape)
    return float(a[k, c]), q.incidences[k], int(c)
