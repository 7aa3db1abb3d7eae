"""Polygon shading, exactly: a 40-triangle sphere shaded flat, Gouraud and Phong against the
lighting equation evaluated in the test where each pixel's ray meets its triangle (issue 16).

The test finds each pixel's triangle itself: the ray x, y down −z meets the plane of the
triangle (A, B, C) with normal g = (B − A) × (C − A) at z = A_z − (g_x (x − A_x) +
g_y (y − A_y)) / g_z; the barycentrics are the signed areas b_A = ((B − p) × (C − p))·g / g·g
(and cyclically); the pixel sees the nearest triangle with all three ≥ 0. The lighting
equation (Foley et al. 1990, Eq. 16.14) is written out: Lambert f (N·L) = ρ/π (N·L), Phong
f (N·L) = kd (N·L) + ks max(R·V, 0)^n with R = 2 (N·L) N − L, V = +z, both 0 unless N·L > 0
and N·V > 0.
"""

import numpy as np
import pytest

from brdfkit.errors import BRDFKitError
from brdfkit.models import make_model
from brdfkit.render import (
    Attenuation,
    Mesh,
    OrthographicCamera,
    Plane,
    Scene,
    Sphere,
    load_mesh,
    parse_light,
    render,
    render_scene,
    tessellated_sphere,
)
from brdfkit.render.environment import UniformEnvironment
from brdfkit.render.mesh import MeshTracer

N = 32
CENTER, RADIUS = np.array([0.05, -0.03, 0.0]), 0.9
POLE = (0.2, 0.7, 0.6)  # tilted: no triangle is seen edge-on
RHO = 0.7
KD, KS, EXPONENT = 0.4, 0.5, 20.0
MODELS = {"lambert": {"albedo": RHO}, "phong": {"kd": KD, "ks": KS, "n": EXPONENT}}
LIGHTS = {"point": ("point:-1.5,2,3:6", "inverse-square"), "dir": ("dir:1,-0.5,1:0.8", "none")}


def sphere_mesh(brdf=None):
    return tessellated_sphere(CENTER, RADIUS, brdf, rings=3, segments=10, pole=POLE)


def pixel_grid(n=N):
    """x, y (n, n) of the pixel centres of the default camera (x, y ∈ [−1, 1])."""
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    return 2 * (j + 0.5) / n - 1, 1 - 2 * (i + 0.5) / n


def pixel_hits(vertices, faces, x, y):
    """(seen (n, n) bool, triangle (n, n), barycentrics (n, n, 3), point (n, n, 3)): the
    nearest triangle each pixel's ray meets (module doc)."""
    a, b, c = (vertices[faces[:, k]] for k in range(3))  # (F, 3)
    g = np.cross(b - a, c - a)
    gg = (g * g).sum(-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = a[:, 2] - (g[:, 0] * (x[..., None] - a[:, 0])
                       + g[:, 1] * (y[..., None] - a[:, 1])) / g[:, 2]
    p = np.stack(np.broadcast_arrays(x[..., None], y[..., None], z), -1)  # (n, n, F, 3)

    def area(u, v):
        return (np.cross(u - p, v - p) * g).sum(-1) / gg

    bary = np.stack([area(b, c), area(c, a), area(a, b)], -1)
    inside = np.all(bary >= 0, -1) & np.isfinite(z)
    k = np.argmax(np.where(inside, z, -np.inf), -1)
    take = np.take_along_axis
    return (inside.any(-1), k, take(bary, k[..., None, None], -2)[..., 0, :],
            take(p, k[..., None, None], -2)[..., 0, :])


def outward_normals(corners):
    """Unit normals (…, 3) of triangles (…, 3 corners, 3), turned away from the centre."""
    g = np.cross(corners[..., 1, :] - corners[..., 0, :], corners[..., 2, :] - corners[..., 0, :])
    g = g / np.linalg.norm(g, axis=-1, keepdims=True)
    return np.where(((corners.mean(-2) - CENTER) * g).sum(-1, keepdims=True) < 0, -g, g)


def light_terms(light, points):
    """wi (…, 3) and I f_att (…) of ``LIGHTS[light]`` at ``points``."""
    if light == "dir":
        wi = np.broadcast_to(np.array([1.0, -0.5, 1.0]) / 1.5, points.shape)
        return wi, np.full(points.shape[:-1], 0.8)
    to = np.array([-1.5, 2.0, 3.0]) - points
    d2 = (to * to).sum(-1)
    return to / np.sqrt(d2)[..., None], 6.0 / d2


def lighting(model, light, points, normals):
    """The lighting equation's light term at points with unit normals (module doc)."""
    wi, i_fatt = light_terms(light, points)
    nl, nv = (normals * wi).sum(-1), normals[..., 2]
    if model == "lambert":
        value = RHO / np.pi * nl
    else:
        r = 2 * nl[..., None] * normals - wi
        value = KD * nl + KS * np.maximum(r[..., 2], 0.0) ** EXPONENT
    return np.where((nl > 0) & (nv > 0), i_fatt * value, 0.0)


def expected_image(model, light, shading, vertices, faces, x, y):
    seen, k, bary, p = pixel_hits(vertices, faces, x, y)
    corners = vertices[faces[k]]  # (n, n, 3 corners, 3)
    vertex_normals = (corners - CENTER) / RADIUS
    if shading == "flat":
        value = lighting(model, light, corners.mean(-2), outward_normals(corners))
    elif shading == "gouraud":
        value = (bary * lighting(model, light, corners, vertex_normals)).sum(-1)
    else:
        n = (bary[..., None] * vertex_normals).sum(-2)
        value = lighting(model, light, p, n / np.linalg.norm(n, axis=-1, keepdims=True))
    return np.where(seen, value, 0.0), seen


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
@pytest.mark.parametrize("light", ["point", "dir"])
@pytest.mark.parametrize("model", ["lambert", "phong"])
def test_polygon_shading_closed_form(model, light, shading):
    brdf = make_model(model, MODELS[model])
    mesh = sphere_mesh(brdf)
    assert len(mesh.faces) == 40
    spec, attenuation = LIGHTS[light]
    scene = Scene([], [parse_light(spec)], meshes=[mesh],
                  attenuation=Attenuation.parse(attenuation))
    img = render_scene(scene, OrthographicCamera(N), shading=shading).values
    x, y = pixel_grid()
    expected, seen = expected_image(model, light, shading, mesh.vertices, mesh.faces, x, y)
    assert seen.sum() > 0.5 * N * N and np.count_nonzero(expected) > 0.3 * N * N
    np.testing.assert_allclose(img[..., 1], expected, rtol=1e-6, atol=1e-12)
    assert np.array_equal(img[..., 0], img[..., 2])


def test_flat_is_constant_per_triangle_and_gouraud_differs_from_phong():
    mesh = sphere_mesh(make_model("phong", MODELS["phong"]))
    scene = Scene([], [parse_light(LIGHTS["point"][0])], meshes=[mesh])
    images = {s: render_scene(scene, OrthographicCamera(N), shading=s).values[..., 1]
              for s in ("flat", "gouraud", "phong")}
    seen, k, _, _ = pixel_hits(mesh.vertices, mesh.faces, *pixel_grid())
    for tri in np.unique(k[seen]):
        on = seen & (k == tri)
        assert np.ptp(images["flat"][on]) <= 1e-12 * max(1.0, images["flat"][on].max())
    assert np.abs(images["gouraud"] - images["phong"]).max() > 0.01


def test_ambient_term_on_a_mesh():
    brdf = make_model("lambert", {"albedo": RHO})
    scene = Scene([], [], meshes=[sphere_mesh(brdf)], ambient=0.5)
    img = render_scene(scene, OrthographicCamera(N), shading="gouraud", ka=0.3).values[..., 0]
    seen = pixel_hits(sphere_mesh().vertices, sphere_mesh().faces, *pixel_grid())[0]
    np.testing.assert_allclose(img, np.where(seen, 0.15, 0.0), rtol=1e-12, atol=0)


def ray_hits_sphere(p, direction, center, radius):
    """(n, …) signed margin: > 0 where the ray p + s d (s > 0) passes inside the sphere."""
    oc = p - center
    b = (oc * direction).sum(-1)
    miss = (oc * oc).sum(-1) - b * b  # squared distance of the line from the centre
    return np.where(b < 0, radius**2 - miss, -np.inf)


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_direct_mode_shadows(shading):
    """A sphere shadows the mesh, the mesh shadows the ground and itself; lit pixels keep
    the closed form, shadowed ones show the ambient term I_a k_a O_d only."""
    ambient, ka = 0.5, 0.2
    lam = make_model("lambert", {"albedo": RHO})
    l_hat = np.array([1.0, -0.5, 1.0]) / 1.5
    blocker_c, blocker_r = np.array([-0.4, 0.1, 0.6]) + 1.6 * l_hat, 0.35
    mesh = sphere_mesh(lam)
    scene = Scene([Sphere(tuple(blocker_c), blocker_r, lam)], [parse_light(LIGHTS["dir"][0])],
                  ground=Plane(-1.0, lam), ambient=ambient, meshes=[mesh])
    size = 48
    camera = OrthographicCamera(size, center=(0.2, 0.0), half_width=1.2)
    img = render_scene(scene, camera, illumination="direct", shading=shading, ka=ka).values
    x, y = pixel_grid(size)
    x, y = 0.2 + 1.2 * x, 1.2 * y
    seen, k, _, p = pixel_hits(mesh.vertices, mesh.faces, x, y)
    on_blocker_image = ray_hits_sphere(np.stack([x, y, np.full_like(x, 10.0)], -1),
                                       np.array([0.0, 0.0, -1.0]), blocker_c, blocker_r)
    mesh_px = seen & (on_blocker_image < -1e-3)  # the mesh, not hidden by the blocker
    lit_value, _ = expected_image("lambert", "dir", shading, mesh.vertices, mesh.faces, x, y)
    towards = (outward_normals(mesh.vertices[mesh.faces[k]]) * l_hat).sum(-1)
    shadow = ray_hits_sphere(p, l_hat, blocker_c, blocker_r)
    in_shadow = mesh_px & (shadow > 1e-3) & (towards > 1e-3)
    lit = mesh_px & (shadow < -1e-3) & (towards > 1e-3)
    self_shadow = mesh_px & (towards < -1e-3)
    base = ka * ambient
    assert in_shadow.sum() >= 10 and lit.sum() >= 100 and self_shadow.sum() >= 10
    np.testing.assert_allclose(img[in_shadow, 1], base, rtol=1e-9)
    np.testing.assert_allclose(img[self_shadow, 1], base, rtol=1e-9)
    np.testing.assert_allclose(img[lit, 1], lit_value[lit] + base, rtol=1e-6)
    # the ground at z = −1: shadowed where the shadow ray passes inside the mesh's inscribed
    # sphere, lit where it misses its circumscribed sphere and the blocker
    ground = ~seen & (on_blocker_image < -1e-3)
    q = np.stack([x, y, np.full_like(x, -1.0)], -1)
    corners = mesh.vertices[mesh.faces]
    inner = ((corners[:, 0] - CENTER) * outward_normals(corners)).sum(-1).min()
    under_mesh = ground & (ray_hits_sphere(q, l_hat, CENTER, inner) > 1e-3)
    open_sky = (ground & (ray_hits_sphere(q, l_hat, CENTER, RADIUS) < -1e-3)
                & (ray_hits_sphere(q, l_hat, blocker_c, blocker_r) < -1e-3))
    assert under_mesh.sum() >= 10 and open_sky.sum() >= 100
    np.testing.assert_allclose(img[under_mesh, 1], base, rtol=1e-9)
    np.testing.assert_allclose(img[open_sky, 1], 0.8 * RHO / np.pi * l_hat[2] + base,
                               rtol=1e-9)


def test_tessellated_sphere_geometry():
    mesh = sphere_mesh()
    assert mesh.vertices.shape == (22, 3) and mesh.faces.shape == (40, 3)
    r = mesh.vertices - CENTER
    np.testing.assert_allclose(np.linalg.norm(r, axis=1), RADIUS, rtol=1e-14)
    np.testing.assert_allclose(mesh.normals, r / RADIUS, atol=1e-14)
    a, b, c = (mesh.vertices[mesh.faces[:, k]] for k in range(3))
    centroid = (a + b + c) / 3
    assert np.all((np.cross(b - a, c - a) * (centroid - CENTER)).sum(-1) > 0)  # outward winding
    edges = np.sort(np.concatenate([mesh.faces[:, [0, 1]], mesh.faces[:, [1, 2]],
                                    mesh.faces[:, [2, 0]]]), 1)
    assert np.all(np.unique(edges, axis=0, return_counts=True)[1] == 2)  # closed
    pole = np.array(POLE) / np.linalg.norm(POLE)
    np.testing.assert_allclose(mesh.vertices[0], CENTER + RADIUS * pole, atol=1e-14)
    assert len(tessellated_sphere((0, 0, 0), 1, None, rings=8, segments=16).faces) == 224
    with pytest.raises(BRDFKitError, match="rings"):
        tessellated_sphere((0, 0, 0), 1, None, rings=1)


def test_embree_hits_and_barycentrics():
    """One triangle: t, the triangle and (u, v) of p = (1 − u − v) A + u B + v C by hand."""
    v = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 1.0, 0.5]])
    mesh = Mesh(v, [[0, 1, 2]], [[0, 0, 1]] * 3, None)
    u, w = np.array([0.2, 0.5, 0.9]), np.array([0.3, 0.1, 0.4])  # the last one misses
    target = (1 - u - w)[:, None] * v[0] + u[:, None] * v[1] + w[:, None] * v[2]
    o = target + np.array([0.0, 0.0, 3.0])
    t, k, tri, bary = MeshTracer([mesh]).intersect(o, np.tile([0.0, 0.0, -1.0], (3, 1)))
    np.testing.assert_array_equal(k, [0, 0, -1])
    np.testing.assert_array_equal(tri, [0, 0, -1])
    np.testing.assert_allclose(t[:2], 3.0, rtol=1e-14)
    np.testing.assert_allclose(bary[:2], np.stack([1 - u - w, u, w], -1)[:2], atol=1e-14)
    assert np.isinf(t[2])
    blocked = MeshTracer([mesh]).occluded(o, np.tile([0.0, 0.0, -1.0], (3, 1)), [2.9, 3.1, 9])
    np.testing.assert_array_equal(blocked, [False, True, False])


def write_obj(path, vertices, faces, normals=None):
    def row(tag, xyz):
        return " ".join([tag, *(repr(float(c)) for c in xyz)])

    lines = [row("v", p) for p in vertices]
    if normals is not None:
        lines += [row("vn", n) for n in normals]
        lines += [f"f {a + 1}//{a + 1} {b + 1}//{b + 1} {c + 1}//{c + 1}" for a, b, c in faces]
    else:
        lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_obj_round_trip(tmp_path):
    brdf = make_model("phong", MODELS["phong"])
    mesh = sphere_mesh(brdf)
    path = write_obj(tmp_path / "sphere.obj", mesh.vertices, mesh.faces, mesh.normals)
    loaded = load_mesh(path, brdf)
    assert loaded.brdf is brdf
    np.testing.assert_array_equal(loaded.vertices[loaded.faces], mesh.vertices[mesh.faces])
    np.testing.assert_allclose(loaded.normals[loaded.faces], mesh.normals[mesh.faces],
                               atol=1e-15)
    a = render(brdf, mesh=path, shading="gouraud", size=16, lights=[LIGHTS["point"][0]])
    b = render(brdf, mesh=mesh, shading="gouraud", size=16, lights=[LIGHTS["point"][0]])
    np.testing.assert_array_equal(a.values, b.values)
    assert a.shading == "gouraud" and np.count_nonzero(a.values) > 50


def test_obj_without_normals_gets_outward_vertex_normals(tmp_path):
    mesh = sphere_mesh()
    loaded = load_mesh(write_obj(tmp_path / "bare.obj", mesh.vertices, mesh.faces), None)
    outward = ((loaded.vertices - CENTER) / RADIUS * loaded.normals).sum(-1)
    assert len(loaded.faces) == 40 and np.all(outward > 0.95)
    np.testing.assert_allclose(np.linalg.norm(loaded.normals, axis=1), 1.0, rtol=1e-12)


@pytest.mark.parametrize("name, text, match", [
    ("garbage.obj", "this is not a mesh\n", "no triangles"),
    ("broken.ply", "not a ply file\n", "cannot read the mesh"),
    ("points.obj", "v 0 0 0\nv 1 0 0\n", "no triangles"),
])
def test_bad_mesh_file(tmp_path, name, text, match):
    (tmp_path / name).write_text(text)
    with pytest.raises(BRDFKitError, match=match):
        load_mesh(tmp_path / name, None)


def test_bad_meshes_and_modes(tmp_path):
    with pytest.raises(BRDFKitError, match="does not exist"):
        load_mesh(tmp_path / "missing.obj", None)
    v = np.eye(3)
    with pytest.raises(BRDFKitError, match="indices"):
        Mesh(v, [[0, 1, 3]], v, None)
    with pytest.raises(BRDFKitError, match="zero normal"):
        Mesh(v, [[0, 1, 2]], [[0, 0, 1], [0, 0, 0], [0, 0, 1]], None)
    with pytest.raises(BRDFKitError, match="normals must have the shape"):
        Mesh(v, [[0, 1, 2]], v[:2], None)
    lam = make_model("lambert")
    scene = Scene([], [parse_light("dir:0,0,1:1")], meshes=[sphere_mesh(lam)])
    with pytest.raises(BRDFKitError, match="Mitsuba"):
        render_scene(scene, OrthographicCamera(4), illumination="global")
    with pytest.raises(BRDFKitError, match="shading must be one of"):
        render_scene(scene, OrthographicCamera(4), shading="smooth")
    scene.environment = UniformEnvironment(1.0)
    with pytest.raises(BRDFKitError, match="environment"):
        render_scene(scene, OrthographicCamera(4), shading="gouraud")
    with pytest.raises(BRDFKitError, match="one BRDF"):
        render([lam, lam], mesh=sphere_mesh(lam))


def test_vertex_tangents_are_used():
    """Under Gouraud each vertex has its own frame: tangents given as the longitude rule at the
    vertex normals render exactly as the rule itself; other tangents turn an anisotropic
    lobe."""
    ward = make_model("ward", {"rd": 0.1, "rs": 0.3, "alpha_x": 0.2, "alpha_y": 0.6})
    mesh = sphere_mesh(ward)
    z = np.array([0.0, 0.0, 1.0])
    rule = np.cross(z, mesh.normals)
    rule /= np.linalg.norm(rule, axis=1, keepdims=True)
    images = []
    for tangents in (None, rule, np.cross(mesh.normals, rule)):
        m = Mesh(mesh.vertices, mesh.faces, mesh.normals, ward, tangents)
        scene = Scene([], [parse_light(LIGHTS["point"][0])], meshes=[m])
        images.append(render_scene(scene, OrthographicCamera(N), shading="gouraud").values)
    np.testing.assert_allclose(images[1], images[0], rtol=1e-12, atol=1e-15)
    assert np.abs(images[2] - images[0]).max() > 0.02


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_meshes_and_spheres_in_one_scene(shading):
    """Side by side in local mode (nothing occludes), each object's pixels are those it has
    alone: two meshes with their own BRDFs and a sphere. (No pixel centre lies on an edge,
    where flat shading may take either triangle: the first mesh is off the pixel diagonals.)"""
    lights = [parse_light(LIGHTS["point"][0]), parse_light(LIGHTS["dir"][0])]
    a = tessellated_sphere((-2.2, 0.013, 0), 1, make_model("phong", MODELS["phong"]), 4, 8)
    b = tessellated_sphere((0, 0, 0), 1, make_model("lambert", {"albedo": RHO}), 3, 10, POLE)
    s = Sphere((2.2, 0, 0), 1, make_model("ward"))
    camera = OrthographicCamera(90, 30, half_width=3.3)

    def image(spheres, meshes):
        return render_scene(Scene(spheres, lights, meshes=meshes), camera,
                            shading=shading).values

    together = image([s], [a, b])
    np.testing.assert_allclose(together, image([], [a]) + image([], [b]) + image([s], []),
                               rtol=1e-12, atol=1e-15)
