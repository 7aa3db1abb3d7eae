"""The classic lighting equation at surface points, through the BRDF protocol only.

Foley, van Dam, Feiner & Hughes 1990, "Computer Graphics: Principles and
Practice", Eq. 16.14, with the BRDF in place of the Phong terms:

    L = I_a k_a O_d + Σ_lights f(wi, wo) I_p f_att (N·L),

wi toward the light and wo toward the viewer in the hit's local frame (z the
normal, x the tangent; :mod:`brdfkit.render.scene` says which tangent).

Where it is evaluated (:func:`shading_points`): at the hit itself on a sphere
or the ground; on a mesh by its shading mode (:mod:`brdfkit.render.mesh`):
flat at the triangle's centroid with the face normal, Phong at the hit with
the interpolated normal, Gouraud at the triangle's three vertices, the three
values weighted by the hit's barycentrics. wo is −d, the reverse of the camera
ray, at every sample: the direction toward the orthographic camera from any
point, a vertex's included.

The ambient reflectance k_a O_d is, in this order: ``ka`` when given (a number,
r,g,b or spectrum), the BRDF's own ``ambient_reflectance(bands)`` when it has
that optional method (not part of the protocol), else its directional albedo
at normal incidence, ∫ f(wi, z) cos θi dωi by Gauss-Legendre quadrature
(exact for Lambert: ρ; a sharp lobe is under-resolved by the 48 × 96 nodes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from brdfkit.geometry.quadrature import integrate_hemisphere
from brdfkit.geometry.vectors import NORMAL, Frame, dot, normalize
from brdfkit.render.scene import Light, Scene, light_direction, longitude_tangent
from brdfkit.spectral.bands import Bands
from brdfkit.spectral.quantity import as_spectrum

EPS = 1e-7
"""Relative offset of secondary-ray origins off a sphere or the ground."""
MESH_EPS = 1e-5
"""Relative offset off a mesh, which Embree intersects in single precision."""


@dataclass
class ShadingPoints:
    """Where the lighting equation is evaluated for n hits (module doc): one sample per hit,
    in hit order, then two more for each hit in ``extra`` (Gouraud's second and third
    vertices: all second ones, then all third ones)."""

    p: np.ndarray
    """(m, 3) the sample points."""
    frame: Frame
    """m shading frames (normal, tangent)."""
    obj: np.ndarray
    """(m,) the object of each sample."""
    weight: np.ndarray | None
    """(m,) the samples' weights (barycentrics), None where all are 1."""
    extra: np.ndarray
    """(g,) the hits that own three samples."""
    origin: np.ndarray
    """(n, 3) where secondary rays (shadow, next bounce) leave each hit."""

    def of_samples(self, x):
        """Per-hit values ``x`` (n, …) at each sample (m, …)."""
        return x if not len(self.extra) else np.concatenate([x, x[self.extra], x[self.extra]])

    def gather(self, c):
        """(n, nb): the per-sample terms ``c`` (m, nb), weighted and summed per hit."""
        if self.weight is not None:
            c = c * self.weight[:, None]
        g = len(self.extra)
        if not g:
            return c
        n = len(c) - 2 * g
        out = c[:n].copy()
        out[self.extra] += c[n:n + g] + c[n + g:]
        return out


def sphere_normals(scene: Scene, obj, p):
    """Unit normals at hits p on the spheres and the ground (0 elsewhere)."""
    n = np.zeros_like(p)
    for k, s in enumerate(scene.spheres):
        sel = obj == k
        n[sel] = (p[sel] - np.asarray(s.center)) / s.radius
    if scene.ground is not None:
        n[obj == len(scene.spheres)] = (0.0, 0.0, 1.0)
    return normalize(n)


def shading_points(scene: Scene, obj, p, d, shading: str = "phong", tri=None,
                   bary=None) -> ShadingPoints:
    """The samples of hits ``p`` on objects ``obj`` seen along rays ``d`` (module doc);
    ``tri`` and ``bary`` (n, 3) say where each mesh hit lies on which triangle."""
    n = sphere_normals(scene, obj, p)
    t = np.broadcast_to(np.array([1.0, 0.0, 0.0]), n.shape).copy()
    on_sphere = obj < len(scene.spheres)
    if on_sphere.any():  # the same longitude rule on every sphere
        t[on_sphere] = longitude_tangent(n[on_sphere])
    scale = EPS * (1.0 + np.abs(p).max(1, keepdims=True))
    if not scene.meshes:
        return ShadingPoints(p, Frame(n, t), obj, None, np.zeros(0, int), p + scale * n)
    points, offset, weight = p.copy(), n.copy(), np.ones(len(p))
    more = []  # under Gouraud, per mesh: (its hits, their 2nd and 3rd samples' p, n, t, w)
    for k, mesh in enumerate(scene.meshes):
        sel = np.flatnonzero(obj == scene.first_mesh + k)
        if not len(sel):
            continue
        ps, ns, ts, ws = mesh.shading_samples(tri[sel], bary[sel], p[sel], shading)
        points[sel], n[sel], t[sel], weight[sel] = ps[0], ns[0], ts[0], ws[0]
        g = mesh.face_normals[tri[sel]]
        offset[sel] = np.where(dot(g, d[sel])[:, None] > 0, -g, g)  # toward the camera ray
        scale[sel] *= MESH_EPS / EPS
        if len(ps) > 1:
            more.append((sel, ps[1:], ns[1:], ts[1:], ws[1:]))
    if not more:
        return ShadingPoints(points, Frame(n, t), obj, None, np.zeros(0, int),
                             p + scale * offset)
    hits = np.concatenate([m[0] for m in more])

    def stack(first, i):  # the hits' own samples, then all second ones, then all third ones
        return np.concatenate([first] + [np.concatenate([m[i][s] for m in more]) for s in (0, 1)])

    points, n, t, weight = (stack(x, i) for i, x in enumerate((points, n, t, weight), 1))
    return ShadingPoints(points, Frame(n, t), np.concatenate([obj, obj[hits], obj[hits]]),
                         weight, hits, p + scale * offset)


def light_at(light: Light, p: np.ndarray, scene: Scene, bands: Bands):
    """(wi (n, 3) world, distance (n,), I_p f_att (n, nb)) of one light at points p."""
    spectrum = light.spectrum(bands)
    if light.kind == "dir":
        wi = np.broadcast_to(light_direction(light), p.shape)
        return wi, np.full(len(p), np.inf), np.broadcast_to(spectrum, (len(p), len(bands)))
    to_light = np.asarray(light.vector, float) - p
    dist = np.sqrt(dot(to_light, to_light))
    return normalize(to_light), dist, scene.attenuation(dist)[:, None] * spectrum


def eval_local(brdf, wi, wo, bands: Bands) -> np.ndarray:
    """f(wi, wo) for local directions (unit already: the frames are orthonormal)."""
    return brdf.eval(wi, wo, bands)


def by_object(values, obj: np.ndarray, nb: int, func, *arrays) -> np.ndarray:
    """(n, nb): ``func(values[k], *(a[sel] for a in arrays))`` on the hits ``sel`` of each
    object k (``sel`` is a full slice when every hit is on one object)."""
    present = [k for k in range(len(values)) if (obj == k).any()]
    if len(present) == 1:
        result = func(values[present[0]], *arrays)
        return np.broadcast_to(np.reshape(result, (-1, nb)), (len(obj), nb))
    out = np.zeros((len(obj), nb))
    for k in present:
        sel = obj == k
        out[sel] = np.reshape(func(values[k], *(a[sel] for a in arrays)), (-1, nb))
    return out


def ambient_reflectance(brdf, bands: Bands, ka=None) -> np.ndarray:
    """k_a O_d on ``bands`` (module doc)."""
    if ka is not None:
        return as_spectrum(ka).on(bands)
    own = getattr(brdf, "ambient_reflectance", None)
    if callable(own):
        return np.asarray(own(bands), dtype=np.float64)

    def integrand(d):
        wo = np.broadcast_to(NORMAL, d.shape)
        return brdf.eval(d, wo, bands) * d[:, 2:3]

    return integrate_hemisphere(integrand)
