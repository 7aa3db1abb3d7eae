"""Triangle meshes in brdfkit's own renderer: the surface, files, a tessellated sphere, Embree.

``Mesh(vertices, faces, normals, brdf, tangents=None)``: V vertices (V, 3),
F triangles (F, 3) of vertex indices, a unit normal at each vertex (V, 3)
(normalized when built) and one BRDF. The vertex normals say which side is
outside: seen from behind, a surface has f = 0 (wo below its horizon) and
shows its ambient term only. The tangent (the x axis of the shading frame,
the ``u`` axis of an anisotropic BRDF) is the per-vertex ``tangents`` where
given, interpolated like the normal and made orthogonal to the shading normal
(Gram-Schmidt), else the longitude rule of :class:`~brdfkit.render.scene.Sphere`
applied to the shading normal, ẑ × n / |ẑ × n| (+x where n = ±z).

Shading (Foley, van Dam, Feiner & Hughes 1990, "Computer Graphics: Principles
and Practice", 2nd ed., §16.2), with p = b0 V0 + b1 V1 + b2 V2 the hit on a
triangle (V0, V1, V2) and (b0, b1, b2) its barycentric coordinates:

- ``flat`` (§16.2.1, constant shading): the lighting equation once per
  triangle, at its centroid, with the face normal: the unit geometric normal
  (V1 − V0) × (V2 − V0) / |…|, turned to the side of the vertex normals
  (N0 + N1 + N2). Every pixel of a triangle has the same value.
- ``gouraud`` (§16.2.4): the lighting equation at each of the three vertices,
  with the vertex's position V_k, its normal N_k, its own wi toward each light
  and its wo toward the camera, then L = Σ b_k L_k.
- ``phong`` (§16.2.5): the normal interpolated, n = Σ b_k N_k / |Σ b_k N_k|,
  and the lighting equation at p with n.

The ambient term I_a k_a O_d is the object's constant in all three. In
``direct`` mode a light's shadow term S_i (Foley et al. §16.4: 0 where an
object blocks the light, else 1) is tested per pixel, by a shadow ray from p,
and multiplies that light's flat, interpolated or per-pixel term. A shadow ray
leaves p off the triangle's plane on the side the camera ray came from, so a
light behind that plane is blocked by the mesh itself (the polygonal shadow
terminator, seen where the vertex normals still face the light).

Files: :func:`load_mesh` reads any format trimesh reads (OBJ, PLY, STL, OFF,
glTF/GLB, …). trimesh rather than meshio: trimesh computes vertex normals where
a file has none (the mean of the adjacent face normals weighted by the face's
angle at the vertex, Thürmer & Wüthrich 1998), keeps a file's own normals where
it has them, merges a triangle soup (STL) into shared vertices, reads OBJ, PLY
and GLB scenes with their transforms, and is widely used and actively kept;
meshio reads and writes cell arrays for simulation formats (VTK, Gmsh, XDMF)
and neither reads GLB nor computes normals.

Ray casting: Intel Embree (Wald et al. 2014, "Embree: A Kernel Framework for
Efficient CPU Ray Tracing", ACM TOG 33(4)) through embreex finds each ray's
nearest triangle in single precision; the hit's t and barycentrics are then
solved again in double precision on that triangle (Möller & Trumbore 1997,
:func:`brdfkit.render.intersect.ray_triangles`). The goniometer's
:class:`~brdfkit.goniometer.tracer.Tracer` casts into one periodic tile (its
rays wrap at the tile's sides) and returns no barycentrics, so it is not
reused here.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.geometry.vectors import dot, normalize, orthonormal_basis
from brdfkit.render.intersect import ray_triangles
from brdfkit.render.scene import longitude_tangent

SHADINGS = ("flat", "gouraud", "phong")


@dataclass(frozen=True, eq=False)
class Mesh:
    """Triangles with a unit normal at each vertex and one BRDF (module doc)."""

    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray
    brdf: object
    tangents: np.ndarray | None = None

    def __post_init__(self):
        v = _vectors(self.vertices, "vertices")
        faces = np.asarray(self.faces)
        if faces.ndim != 2 or faces.shape[1] != 3 or not len(faces):
            raise BRDFKitError(f"a mesh needs faces of shape (F, 3) with F ≥ 1, got "
                               f"{faces.shape}")
        if not np.issubdtype(faces.dtype, np.integer) or faces.min() < 0 \
                or faces.max() >= len(v):
            raise BRDFKitError(f"mesh faces must be integer indices into its {len(v)} vertices")
        n = _vectors(self.normals, "normals", len(v))
        length = np.linalg.norm(n, axis=1)
        if np.any(length == 0):
            raise BRDFKitError(f"mesh vertex {int(np.argmin(length))} has a zero normal")
        object.__setattr__(self, "vertices", v)
        object.__setattr__(self, "faces", faces.astype(np.int64))
        object.__setattr__(self, "normals", n / length[:, None])
        if self.tangents is not None:
            object.__setattr__(self, "tangents", _vectors(self.tangents, "tangents", len(v)))

    @cached_property
    def face_normals(self) -> np.ndarray:
        """(F, 3) unit geometric normals, on the side of the vertex normals (module doc)."""
        a, b, c = (self.vertices[self.faces[:, k]] for k in range(3))
        g = normalize(np.cross(b - a, c - a))
        side = dot(g, self.normals[self.faces].sum(1))
        return np.where(side[:, None] < 0, -g, g)

    def shading_samples(self, tri, bary, p, shading: str):
        """Where and how each hit (triangle ``tri``, barycentrics ``bary`` (k, 3), point ``p``)
        is lit: (points, normals, tangents), each (s, k, 3), and weights (s, k), with s = 3
        samples (the vertices) for ``gouraud`` and one for ``flat`` and ``phong``."""
        corners = self.faces[tri]  # (k, 3)
        if shading == "gouraud":
            points = self.vertices[corners].transpose(1, 0, 2)
            normals = self.normals[corners].transpose(1, 0, 2)
            return points, normals, self._tangents(corners, None, normals), bary.T
        if shading == "flat":
            points = self.vertices[corners].mean(1)
            normals = self.face_normals[tri]
            at = np.full((3, len(tri)), 1 / 3)  # the centroid's barycentrics
        else:
            points = p
            normals = normalize(np.einsum("kj,kjc->kc", bary, self.normals[corners]))
            at = bary.T
        return (points[None], normals[None], self._tangents(corners, at, normals)[None],
                np.ones((1, len(tri))))

    def _tangents(self, corners, weights, n):
        """Tangents at the shading normals ``n``: the vertex tangents (weighted by ``weights``
        (3, k); None: each vertex's own), else the longitude rule (module doc)."""
        if self.tangents is None:
            return longitude_tangent(n)
        t = self.tangents[corners]  # (k, 3, 3)
        t = t.transpose(1, 0, 2) if weights is None else np.einsum("jk,kjc->kc", weights, t)
        t = t - dot(t, n)[..., None] * n
        return np.where(np.linalg.norm(t, axis=-1, keepdims=True) > 1e-12, t,
                        longitude_tangent(n))


def _vectors(a, what: str, rows: int | None = None) -> np.ndarray:
    a = np.asarray(a, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 3 or (rows is not None and len(a) != rows) or not len(a):
        want = f"({rows}, 3)" if rows is not None else "(V, 3) with V ≥ 1"
        raise BRDFKitError(f"mesh {what} must have the shape {want}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise BRDFKitError(f"mesh {what} must be finite")
    return a


def load_mesh(path, brdf) -> Mesh:
    """The triangles of a mesh file read by trimesh (module doc), with their vertex normals
    (the file's, else trimesh's) and the BRDF ``brdf``; a scene's meshes are joined with
    their transforms applied."""
    import trimesh

    path = Path(path)
    if not path.is_file():
        raise BRDFKitError(f"mesh file {path} does not exist")
    try:
        loaded = trimesh.load(path)
    except Exception as e:  # trimesh raises many kinds for a file it cannot parse
        raise BRDFKitError(f"cannot read the mesh {path}: {e}") from None
    if isinstance(loaded, trimesh.Scene):
        parts = []
        for node in loaded.graph.nodes_geometry:
            transform, name = loaded.graph[node]
            part = loaded.geometry[name]
            if isinstance(part, trimesh.Trimesh):
                part = part.copy(include_cache=True)  # keeps the file's vertex normals
                part.apply_transform(transform)
                parts.append(part)
    else:
        parts = [loaded] if isinstance(loaded, trimesh.Trimesh) else []
    parts = [m for m in parts if len(m.faces)]
    if not parts:
        raise BRDFKitError(f"the mesh file {path} holds no triangles")
    mesh = parts[0] if len(parts) == 1 else trimesh.util.concatenate(parts)
    return Mesh(np.array(mesh.vertices), np.array(mesh.faces), np.array(mesh.vertex_normals),
                brdf)


def tessellated_sphere(center, radius, brdf, rings: int = 6, segments: int = 12,
                       pole=(0.0, 0.0, 1.0)) -> Mesh:
    """A UV sphere of 2 · segments · (rings − 1) triangles with the exact normals (p − c)/r.

    The vertices are the two poles c ± r a and, for i = 1 … rings − 1 and
    j = 0 … segments − 1, c + r (sin θ_i cos φ_j e1 + sin θ_i sin φ_j e2 + cos θ_i a)
    with θ_i = π i / rings, φ_j = 2π j / segments, a the unit ``pole`` and
    (e1, e2, a) a right-handed frame. Triangles wind counter-clockwise seen from
    outside; the caps are fans around the poles.
    """
    if int(rings) != rings or int(segments) != segments or rings < 2 or segments < 3:
        raise BRDFKitError(f"a tessellated sphere needs rings ≥ 2 and segments ≥ 3 (integers), "
                           f"got {rings} and {segments}")
    if not np.isfinite(radius) or radius <= 0:
        raise BRDFKitError(f"a sphere's radius must be positive, got {radius}")
    rings, segments = int(rings), int(segments)
    a = normalize(np.asarray(pole, float))
    if not np.any(a):
        raise BRDFKitError("a tessellated sphere's pole cannot be 0,0,0")
    e1, e2 = orthonormal_basis(a)
    theta = np.pi * np.arange(1, rings) / rings
    phi = 2 * np.pi * np.arange(segments) / segments
    st, ct = np.sin(theta)[:, None, None], np.cos(theta)[:, None, None]
    ring = (st * (np.cos(phi)[:, None] * e1 + np.sin(phi)[:, None] * e2) + ct * a).reshape(-1, 3)
    n = np.concatenate([a[None], ring, -a[None]])
    south = len(n) - 1
    j = np.arange(segments)
    k = (j + 1) % segments

    def at(i, col):  # the vertex index of ring i (0-based), column col
        return 1 + i * segments + col

    north_cap = np.stack([np.zeros_like(j), at(0, j), at(0, k)], -1)
    south_cap = np.stack([np.full_like(j, south), at(rings - 2, k), at(rings - 2, j)], -1)
    i = np.arange(rings - 2)[:, None]
    upper = np.stack(np.broadcast_arrays(at(i, j), at(i + 1, j), at(i + 1, k)), -1)
    lower = np.stack(np.broadcast_arrays(at(i, j), at(i + 1, k), at(i, k)), -1)
    faces = np.concatenate([north_cap, upper.reshape(-1, 3), lower.reshape(-1, 3), south_cap])
    return Mesh(np.asarray(center, float) + radius * n, faces, n, brdf)


class MeshTracer:
    """Nearest hits and shadow tests against meshes with Embree (module doc); mesh k is
    Embree's geometry k."""

    def __init__(self, meshes):
        try:
            from embreex.mesh_construction import TriangleMesh
            from embreex.rtcore_scene import EmbreeScene
        except ImportError:  # pragma: no cover - embreex is a dependency
            raise BRDFKitError("rendering meshes needs embreex (pip install embreex)") from None
        self.meshes = list(meshes)
        self.scene = EmbreeScene()
        self._geometry = [TriangleMesh(self.scene, m.vertices.astype(np.float32),
                                       m.faces.astype(np.int32)) for m in self.meshes]

    def intersect(self, o, d):
        """(t (n,), mesh index (n,) (−1 none), triangle (n,), barycentrics (n, 3)) of the
        nearest hit of each ray o + t d, t > 0 (``inf``, −1, −1, 0 where none)."""
        o, d = np.asarray(o, float), np.asarray(d, float)
        n = len(o)
        hit = self.scene.run(o.astype(np.float32), d.astype(np.float32), query="INTERSECT",
                             output=True)
        mesh, tri = np.asarray(hit["geomID"], np.int64), np.asarray(hit["primID"], np.int64)
        t, bary = np.full(n, np.inf), np.zeros((n, 3))
        for k, m in enumerate(self.meshes):
            sel = np.flatnonzero(mesh == k)
            if not len(sel):
                continue
            v = m.vertices[m.faces[tri[sel]]]
            t[sel], u, w = ray_triangles(o[sel], d[sel], v[:, 0], v[:, 1], v[:, 2])
            bary[sel] = np.stack([1 - u - w, u, w], -1)
        return t, mesh, tri, bary

    def occluded(self, o, d, tmax) -> np.ndarray:
        """(n,) bool: whether a mesh lies on the ray o + t d for 0 < t < tmax."""
        n = len(o)
        hit = self.scene.run(np.asarray(o, np.float32), np.asarray(d, np.float32),
                             dists=np.broadcast_to(tmax, (n,)).astype(np.float32),
                             query="OCCLUDED")
        return np.asarray(hit) >= 0
