"""Local and direct illumination: the lecture's lighting equation over numpy arrays.

All camera rays of a batch of samples per pixel travel together; each bounce
intersects every active ray with every sphere and the ground at once, shades
the hits object by object (one BRDF call per object), and keeps the paths
that go on. Python loops run over bounces, lights, objects and batches only.
Objects are the spheres, the ground and the triangle meshes
(:mod:`brdfkit.render.mesh`, cast by Embree).

At each hit the estimate adds (Veach 1997, "Robust Monte Carlo Methods for
Light Transport Simulation", ch. 9):

- the lights (Scene.lights): f I_p f_att (N·L) per light, times its visibility;
- the environment by light sampling: f L_e cos / p_light · w_light;
- then a BRDF-sampled direction (the BRDF's ``sample(wo, u)``; cosine-weighted
  where it has none) continues the path; when it escapes, L_e · w_brdf is
  added; the weights are the power heuristic, w_a = p_a² / (p_a² + p_b²).

Modes: ``local``: one bounce, nothing occludes (no shadow rays; a sampled
environment direction is never blocked). ``direct``: one bounce with shadow
rays (spheres shadow each other and the ground). Global illumination
(interreflection, glass, fog) renders through Mitsuba 3
(:mod:`brdfkit.render.mitsuba`); the multi-bounce path tracer that was here is
retired. The ambient term I_a k_a O_d is added once, at the camera ray's
first hit, in every mode. A camera ray that hits nothing sees the environment.
Surfaces do not emit.

Meshes render in ``local`` and ``direct`` mode, shaded ``flat``, ``gouraud`` or
``phong`` (where :func:`brdfkit.render.shading.shading_points` evaluates the
lighting equation; a shadow ray leaves from the pixel's own hit); global
illumination of meshes renders through Mitsuba. Gouraud shading lights the
vertices by the point and directional lights: an environment on a mesh needs
flat or phong shading.
"""

from __future__ import annotations

from functools import partial

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.geometry.quadrature import cosine_hemisphere, cosine_hemisphere_pdf
from brdfkit.geometry.vectors import dot, normalize
from brdfkit.render.intersect import ray_plane, ray_spheres
from brdfkit.render.mesh import SHADINGS, MeshTracer
from brdfkit.render.scene import Scene, emission
from brdfkit.render.shading import (
    ambient_reflectance,
    by_object,
    eval_local,
    light_at,
    shading_points,
)
from brdfkit.spectral.bands import Bands

MODES = ("local", "direct")
"""The modes this renderer has; ``global`` renders through Mitsuba 3
(:mod:`brdfkit.render.mitsuba`)."""


def intersect(scene: Scene, o, d, tmax=None, meshes: MeshTracer | None = None):
    """(t, object index (−1 none), triangle, barycentrics (n, 3)) of the nearest hit; objects
    are the spheres, the ground, then the meshes (cast by ``meshes``); the triangle is −1
    off the meshes."""
    c = [s.center for s in scene.spheres]
    r = [s.radius for s in scene.spheres]
    t, k = ray_spheres(o, d, c, r)
    if scene.ground is not None:
        tg = ray_plane(o, d, np.array([0.0, 0.0, 1.0]), scene.ground.height)
        closer = tg < t
        t, k = np.where(closer, tg, t), np.where(closer, len(c), k)
    tri, bary = np.full(len(t), -1), None
    if meshes is not None:
        tm, km, tri, bary = meshes.intersect(o, d)
        closer = tm < t
        t, k = np.where(closer, tm, t), np.where(closer, scene.first_mesh + km, k)
        tri = np.where(closer, tri, -1)
    if tmax is not None:
        k = np.where(t < tmax, k, -1)
    return t, k, tri, bary


def blocked(scene: Scene, o, d, tmax=None, meshes: MeshTracer | None = None):
    """(n,) bool: whether an object lies on the ray o + t d for 0 < t (< tmax)."""
    hit = intersect(scene, o, d, tmax)[1] >= 0
    if meshes is not None:
        hit |= meshes.occluded(o, d, np.inf if tmax is None else tmax)
    return hit


def sample_brdf(brdf, wo, u):
    """(wi, pdf) from the BRDF's sampler, or cosine-weighted where it has none."""
    if callable(getattr(brdf, "sample", None)):
        wi, pdf = brdf.sample(wo, u)
        return np.asarray(wi, float), np.asarray(pdf, float)
    return cosine_hemisphere(u)


def brdf_pdf(brdf, wi, wo):
    if callable(getattr(brdf, "pdf", None)):
        return np.asarray(brdf.pdf(wi, wo), float)
    return cosine_hemisphere_pdf(wi)


def power_heuristic(a, b):
    with np.errstate(invalid="ignore", divide="ignore"):
        w = a * a / (a * a + b * b)
    return np.where(np.isfinite(w), w, 0.0)


def trace(scene: Scene, origins, dirs, bands: Bands, rng, mode: str = "local", ka=None,
          shading: str = "phong") -> np.ndarray:
    """Radiance (n, nb) along each camera ray (module doc); ``shading`` shades the meshes."""
    if mode not in MODES:
        raise BRDFKitError(f"illumination must be one of {', '.join(MODES)}, got {mode!r}")
    if shading not in SHADINGS:
        raise BRDFKitError(f"shading must be one of {', '.join(SHADINGS)}, got {shading!r}")
    bounces = 1  # the camera ray's hit; a BRDF-sampled direction may then see the environment
    occlude = mode != "local"
    env = scene.environment
    meshes = None
    if scene.meshes:
        if shading == "gouraud" and env is not None:
            raise BRDFKitError("Gouraud shading lights a mesh's vertices by point and "
                               "directional lights; an environment needs flat or phong shading")
        meshes = MeshTracer(scene.meshes)
    nb = len(bands)
    brdfs = scene.brdfs
    ev = partial(eval_local, bands=bands)
    ambient = emission(scene.ambient, bands)
    ka_o = ([ambient_reflectance(b, bands, ka) * ambient for b in brdfs] if np.any(ambient)
            else None)
    n_rays = len(origins)
    L = np.zeros((n_rays, nb))
    beta = None  # the path throughput (n, nb); None while it is 1
    idx = np.arange(n_rays)
    o, d = np.asarray(origins, float), np.asarray(dirs, float)
    pdf_prev = None  # the BRDF pdf of the direction that made the current rays
    for bounce in range(bounces + 1):
        if bounce > 0 and not occlude:
            t, obj, tri, bary = np.full(len(o), np.inf), np.full(len(o), -1), None, None
        else:
            t, obj, tri, bary = intersect(scene, o, d, meshes=meshes)
        miss = obj < 0
        if env is not None and miss.any():
            le = env.radiance(d[miss], bands)
            if pdf_prev is not None:
                le = le * power_heuristic(pdf_prev[miss], env.pdf(d[miss]))[:, None]
            L[idx[miss]] += le if beta is None else beta[miss] * le
        if bounce == bounces:
            break
        hit = ~miss
        if not hit.all():
            o, d, t, obj, idx = o[hit], d[hit], t[hit], obj[hit], idx[hit]
            tri = None if tri is None else tri[hit]
            bary = None if bary is None else bary[hit]
            beta = None if beta is None else beta[hit]
        if not len(o):
            break
        p = o + t[:, None] * d
        sp = shading_points(scene, obj, p, d, shading, tri, bary)
        frame, n, p_off = sp.frame, sp.frame.n, sp.origin
        wo = frame.to_local(-sp.of_samples(d))
        Lh = np.zeros((len(p), nb))  # what this bounce adds, before the throughput
        if bounce == 0 and ka_o is not None:
            Lh += by_object(ka_o, obj, nb, lambda a: a)
        for light in scene.lights:
            wi, dist, radiance = light_at(light, sp.p, scene, bands)
            cos = dot(wi, n)
            wi_l = frame.to_local(wi)
            f = by_object(brdfs, sp.obj, nb, ev, wi_l, wo)
            term = sp.gather(f * radiance * np.where(cos > 0, cos, 0.0)[:, None])
            if occlude:  # the shadow ray leaves the hit itself (module doc)
                wv, dv = (wi, dist) if sp.p is p else light_at(light, p, scene, bands)[:2]
                term = np.where(blocked(scene, p_off, wv, dv * (1 - 1e-9), meshes)[:, None],
                                0.0, term)
            Lh += term
        need_next = env is not None
        if env is not None:
            u = rng.random((len(p), 2))
            wl, pdf_l = env.sample(u)
            cos = dot(wl, n)
            ok = (cos > 0) & (pdf_l > 0)
            if occlude:
                ok &= ~blocked(scene, p_off, wl, meshes=meshes)
            wl_l = frame.to_local(wl)
            f = by_object(brdfs, obj, nb, ev, wl_l, wo)
            pb = by_object(brdfs, obj, 1, brdf_pdf, wl_l, wo)[:, 0]
            w = power_heuristic(pdf_l, pb)
            with np.errstate(divide="ignore", invalid="ignore"):
                scale = np.where(ok, cos * w / pdf_l, 0.0)
            Lh += f * env.radiance(wl, bands) * scale[:, None]
        L[idx] += Lh if beta is None else beta * Lh
        if not need_next:
            break
        u = rng.random((len(p), 2))
        wi_l, pdf_b = np.zeros_like(wo), np.zeros(len(wo))
        for k, b in enumerate(brdfs):
            sel = obj == k
            if sel.any():
                wi_l[sel], pdf_b[sel] = sample_brdf(b, wo[sel], u[sel])
        wi_l = normalize(wi_l)
        f = by_object(brdfs, obj, nb, ev, wi_l, wo)
        good = (pdf_b > 0) & (wi_l[:, 2] > 0) & np.isfinite(pdf_b)
        with np.errstate(divide="ignore", invalid="ignore"):
            weight = np.where(good[:, None], f * (wi_l[:, 2] / pdf_b)[:, None], 0.0)
        beta = weight if beta is None else beta * weight
        alive = good & (beta.max(1) > 0)
        d = frame.to_world(wi_l)
        o, d, beta, idx, pdf_prev = p_off[alive], normalize(d[alive]), beta[alive], idx[alive], \
            pdf_b[alive]
    return L
