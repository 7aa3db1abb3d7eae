"""Vectorized ray–sphere and ray–plane intersection (no loop over rays).

Rays are origins ``o`` and unit directions ``d``, (n, 3) each; a hit is the
smallest ``t`` in (tmin, tmax) with o + t d on the surface, ``inf`` for none.
Sphere |p − c|² = r²: t = −b ± √(b² − c') with b = (o − c)·d, c' = |o − c|² − r².
Plane n·p = h: t = (h − n·o) / (n·d).
Triangle (V0, V1, V2), one per ray: o + t d = (1 − u − v) V0 + u V1 + v V2 solved by
Cramer's rule (Möller & Trumbore 1997, "Fast, Minimum Storage Ray-Triangle
Intersection", J. Graphics Tools 2(1)): with e1 = V1 − V0, e2 = V2 − V0,
s = o − V0, P = d × e2, Q = s × e1 and det = e1·P: u = s·P/det, v = d·Q/det,
t = e2·Q/det.
"""

from __future__ import annotations

import numpy as np

from brdfkit.geometry.vectors import dot


def ray_spheres(o, d, centers, radii, tmin=0.0):
    """(t (n,), index (n,) of the nearest sphere, −1 for none)."""
    centers = np.asarray(centers, float).reshape(-1, 3)
    radii = np.asarray(radii, float).reshape(-1)
    n = len(o)
    if not len(radii):
        return np.full(n, np.inf), np.full(n, -1)
    oc = o[:, None, :] - centers[None]
    b = np.einsum("nkj,nj->nk", oc, d)
    c = np.einsum("nkj,nkj->nk", oc, oc) - radii**2
    disc = b * b - c
    sq = np.sqrt(np.maximum(disc, 0.0))
    t0, t1 = -b - sq, -b + sq
    t = np.where(t0 > tmin, t0, np.where(t1 > tmin, t1, np.inf))
    t = np.where(disc >= 0, t, np.inf)
    k = np.argmin(t, axis=1)
    best = t[np.arange(n), k]
    return best, np.where(np.isfinite(best), k, -1)


def ray_plane(o, d, normal, offset, tmin=0.0):
    """t (n,) of the plane normal·p = offset, ``inf`` where missed or parallel."""
    nd = dot(d, normal)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (offset - dot(o, normal)) / nd
    return np.where((t > tmin) & np.isfinite(t), t, np.inf)


def ray_triangles(o, d, v0, v1, v2):
    """(t, u, v) (n,) each of each ray on the plane of its own triangle (module doc); the
    hit lies inside the triangle where u, v ≥ 0 and u + v ≤ 1; not finite where the ray is
    parallel to the plane."""
    e1, e2, s = v1 - v0, v2 - v0, o - v0
    pvec, qvec = np.cross(d, e2), np.cross(s, e1)
    det = dot(e1, pvec)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / det
    return dot(e2, qvec) * inv, dot(s, pvec) * inv, dot(d, qvec) * inv
