"""The ``--scene FILE`` format (brdfkit.render.mitsuba.scene_file): TOML and JSON scenes load in
Mitsuba 3 (scalar_rgb, no LLVM needed) and render; a diffuse sphere under one point light and a
rectangle light seen face-on give their closed-form radiance at the pixels; every kind of
mistake names the file and the key path."""

import copy
import json
import math
import re
import textwrap
from pathlib import Path

import numpy as np
import pytest

from brdfkit.errors import BRDFKitError

mi = pytest.importorskip("mitsuba")

from brdfkit.render.mitsuba import scene_file  # noqa: E402
from brdfkit.render.mitsuba.scene_file import load_scene_file  # noqa: E402


@pytest.fixture(autouse=True)
def scalar_rgb():
    """Mitsuba's scalar RGB variant for each test, the process's variant restored after."""
    before = mi.variant()
    mi.set_variant("scalar_rgb")
    yield
    if before is not None:
        mi.set_variant(before)


def diffuse(source, params):
    return {"type": "diffuse"}


def render(scene_dict, spp):
    return np.array(mi.render(mi.load_dict(scene_dict), spp=spp))


OBJ = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3//1\nf 1//1 3//1 4//1\n"
PLY = """ply
format ascii 1.0
element vertex 3
property float x
property float y
property float z
element face 1
property list uchar int vertex_indices
end_header
0 0 0
1 0 0
0 1 0
3 0 1 2
"""

TOML = """
medium = "fog"

[camera]
origin = [0, 1.5, 6]
target = [0, 0.5, 0]
fov = 45
width = 16
height = 16
spp = 4

[integrator]
max_depth = 6

[media.fog]
sigma_t = 0.05
albedo = 0.9
g = 0.3

[media.smoke]
sigma_t = [1.0, 1.5, 2.0]
albedo = [0.5, 0.6, 0.7]

[[objects]]
type = "rectangle"
center = [0, 0, 0]
size = [8, 6]
normal = [0, 1, 0]
material = "lambert"
params = { albedo = 0.6 }

[[objects]]
type = "sphere"
center = [-1, 0.5, 0]
radius = 0.5
material = "ggx"

[[objects]]
type = "sphere"
center = [1, 0.5, 0]
radius = 0.5
material = { mitsuba = { type = "dielectric", int_ior = 1.5 } }
interior = "smoke"

[[objects]]
type = "cube"
center = [0, 0.25, -1.5]
size = 0.5
material = "lambert"

[[objects]]
type = "mesh"
file = "meshes/quad.obj"
scale = [0.5, 0.5, 0.5]
translate = [0, 0.2, 1]
material = "lambert"

[[objects]]
type = "mesh"
file = "tri.ply"
scale = 0.3
material = "lambert"

[[objects]]
type = "rectangle"
center = [0, 3, 0]
size = 1
normal = [0, -1, 0]
emission = [10, 9, 8]

[[lights]]
type = "point"
position = [2, 3, 2]
intensity = 10

[[lights]]
type = "directional"
direction = [1, 1, 1]
irradiance = [1, 1, 1]

[[lights]]
type = "environment"
file = "sky.exr"
scale = 0.5
"""

SPHERE_UNDER_POINT_LIGHT = {
    "camera": {"origin": [0, 0, 5], "target": [0, 0, 0], "fov": 0.05, "width": 15,
               "height": 15, "filter": "box"},
    "integrator": {"max_depth": 2},
    "objects": [{"type": "sphere", "center": [0, 0, 0], "radius": 1, "material": "lambert"}],
    "lights": [{"type": "point", "position": [0, 3, 4], "intensity": [10, 20, 30]}],
}


def write_json(folder, data, name="scene.json"):
    path = folder / name
    path.write_text(json.dumps(data))
    return path


@pytest.fixture
def toml_scene(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "quad.obj").write_text(OBJ)
    (tmp_path / "tri.ply").write_text(PLY)
    mi.Bitmap(np.full((8, 16, 3), 0.5, np.float32)).write(str(tmp_path / "sky.exr"))
    path = tmp_path / "scene.toml"
    path.write_text(TOML)
    return path


def test_toml_scene_loads_and_renders(toml_scene):
    calls = []

    def material(source, params):
        calls.append((source, params))
        return {"type": "diffuse"}

    scene = load_scene_file(toml_scene, material)
    assert scene["integrator"] == {"type": "volpath", "max_depth": 6}
    assert scene["camera"]["medium"] == {"type": "ref", "id": "medium_fog"}
    assert scene["object_2"]["interior"] == {"type": "ref", "id": "medium_smoke"}
    assert scene["object_2"]["bsdf"] == {"type": "dielectric", "int_ior": 1.5}
    # Mitsuba takes an rgb sigma_t <= 1 per channel, so it goes in scaled
    assert scene["medium_smoke"]["sigma_t"] == {"type": "rgb", "value": [0.5, 0.75, 1.0]}
    assert scene["medium_smoke"]["scale"] == 2.0
    assert scene["medium_fog"]["phase"] == {"type": "hg", "g": 0.3}
    assert all(scene[f"object_{i}"]["exterior"]["id"] == "medium_fog" for i in range(7))
    assert scene["object_6"]["emitter"]["radiance"]["value"] == [10.0, 9.0, 8.0]
    # toward the light in the file, the direction light travels in Mitsuba
    assert scene["light_1"]["direction"] == [-1.0, -1.0, -1.0]
    assert scene["light_0"]["intensity"] == {"type": "rgb", "value": [10.0, 10.0, 10.0]}
    assert calls[0] == ("lambert", {"albedo": 0.6})
    assert calls[1] == ("ggx", {})
    image = render(scene, spp=4)
    assert image.shape == (16, 16, 3)
    assert np.isfinite(image).all() and image.mean() > 0


def test_json_scene_without_media_uses_path(tmp_path):
    (tmp_path / "quad.obj").write_text(OBJ)
    data = {
        "camera": {"origin": [0.5, 0.5, 3], "target": [0.5, 0.5, 0], "up": [0, 1, 0],
                   "fov": 40, "width": 16, "height": 16},
        "objects": [{"type": "mesh", "file": "quad.obj", "material": "lambert"}],
        "lights": [{"type": "point", "position": [0.5, 0.5, 2], "intensity": 5},
                   {"type": "environment", "radiance": 0.1}],
    }
    scene = load_scene_file(write_json(tmp_path, data), diffuse)
    assert scene["integrator"] == {"type": "path"}
    assert scene["object_0"]["type"] == "obj" and "to_world" not in scene["object_0"]
    assert scene["light_1"] == {"type": "constant", "radiance": {"type": "rgb",
                                                                 "value": [0.1, 0.1, 0.1]}}
    loaded = mi.load_dict(scene)
    assert loaded.shapes()[0].face_count() == 2
    image = render(scene, spp=4)
    assert np.isfinite(image).all() and image.mean() > 0


def test_diffuse_sphere_under_a_point_light_has_the_closed_form_radiance(tmp_path):
    """L = (rho / pi) I cos(theta) / d^2 at the sphere's point nearest the camera, p = (0, 0, 1)
    with normal (0, 0, 1); the light at (0, 3, 4): d^2 = 18, cos(theta) = 3 / sqrt(18).

    max_depth 2 is direct light only, and a point light is sampled deterministically, so each
    sample is exact for its own position in the pixel: no Monte Carlo noise. What is left is
    the pixel's footprint. With fov 0.05 deg over 15 pixels (odd: a pixel centred on the axis)
    and the box filter, the centre pixel's samples land within 4 tan(0.025 deg) / 15 = 1.2e-4
    of p on each axis; across that, cos(theta) / d^2 changes by at most
    |delta| (1/R + 1/d) / cos(theta) + 2 |delta| / d = 4e-4 relative. So rtol 1e-3.
    """
    rho = np.array([0.2, 0.5, 0.8])

    def material(source, params):
        return {"type": "diffuse", "reflectance": {"type": "rgb", "value": rho.tolist()}}

    image = render(load_scene_file(write_json(tmp_path, SPHERE_UNDER_POINT_LIGHT), material),
                   spp=4)
    expected = rho / math.pi * np.array([10, 20, 30]) * (3 / math.sqrt(18)) / 18
    np.testing.assert_allclose(image[7, 7], expected, rtol=1e-3)


def test_rectangle_light_faces_its_normal(tmp_path):
    """Seen face-on and filling the view, an emitting rectangle is its radiance at every pixel
    (max_depth 1: emitters seen directly); seen from behind it is black."""
    data = {
        "camera": {"origin": [0, 0, 5], "target": [0, 0, 0], "fov": 20, "width": 8,
                   "height": 8, "filter": "box"},
        "integrator": {"max_depth": 1},
        "objects": [{"type": "rectangle", "center": [0, 0, 0], "size": [4, 3],
                     "normal": [0, 0, 1], "emission": [1, 2, 3]}],
    }
    front = render(load_scene_file(write_json(tmp_path, data), diffuse), spp=1)
    np.testing.assert_allclose(front, np.broadcast_to([1.0, 2.0, 3.0], front.shape), rtol=1e-6)
    data["objects"][0]["normal"] = [0, 0, -1]
    back = render(load_scene_file(write_json(tmp_path, data), diffuse), spp=1)
    assert not back.any()


def test_an_absorbing_medium_transmits_exp_minus_sigma_t(tmp_path):
    """An emitting rectangle of radiance 1 seen through a unit-thick box of ink that only
    absorbs (albedo 0): each pixel's expected value is the transmittance exp(-sigma_t), with
    sigma_t above 1 in one channel (the scaled form). volpath estimates it by free-flight
    sampling along one randomly chosen channel, reweighted for the others; the per-sample
    standard deviation is about 1 (red, measured from the pixel spread: 0.065 at 256 spp),
    so the mean over 16 x 16 x 256 samples has a standard error of about 0.004 and atol 0.02
    is 5 of them."""
    data = {
        "camera": {"origin": [0, 0, 5], "target": [0, 0, 0], "fov": 5, "width": 16,
                   "height": 16, "filter": "box"},
        "media": {"ink": {"sigma_t": [0.5, 1.0, 2.0], "albedo": 0}},
        "objects": [{"type": "cube", "center": [0, 0, 0], "size": 1, "interior": "ink",
                     "material": {"mitsuba": {"type": "null"}}},
                    {"type": "rectangle", "center": [0, 0, -1], "size": 3,
                     "normal": [0, 0, 1], "emission": 1}],
    }
    image = render(load_scene_file(write_json(tmp_path, data), diffuse), spp=256)
    np.testing.assert_allclose(image.mean((0, 1)), np.exp(-np.array([0.5, 1.0, 2.0])),
                               atol=0.02)


def test_rectangle_frame(tmp_path):
    """A floor (normal +y) of size [4, 2] centred at (1, 0, 2): width along x, height along z,
    Mitsuba's local +z onto the normal; a wall given up = +x has its height side along x."""
    data = {"camera": SPHERE_UNDER_POINT_LIGHT["camera"],
            "objects": [{"type": "rectangle", "center": [1, 0, 2], "size": [4, 2],
                         "normal": [0, 1, 0], "material": "lambert"},
                        {"type": "rectangle", "center": [0, 0, 0], "size": [4, 2],
                         "normal": [0, 0, 1], "up": [1, 0, 1], "material": "lambert"}]}
    scene = load_scene_file(write_json(tmp_path, data), diffuse)
    floor, wall = scene["object_0"]["to_world"], scene["object_1"]["to_world"]
    np.testing.assert_allclose(np.abs(floor @ mi.ScalarPoint3f(1, 0, 0) - [1, 0, 2]), [2, 0, 0],
                               atol=1e-6)
    np.testing.assert_allclose(np.abs(floor @ mi.ScalarPoint3f(0, 1, 0) - [1, 0, 2]), [0, 0, 1],
                               atol=1e-6)
    np.testing.assert_allclose(floor @ mi.ScalarVector3f(0, 0, 1), [0, 1, 0], atol=1e-6)
    np.testing.assert_allclose(wall @ mi.ScalarPoint3f(0, 1, 0), [1, 0, 0], atol=1e-6)


def test_material_files_are_relative_to_the_scene(tmp_path):
    (tmp_path / "fits").mkdir()
    (tmp_path / "fits" / "gold.json").write_text("{}")
    data = copy.deepcopy(SPHERE_UNDER_POINT_LIGHT)
    data["objects"][0]["material"] = "fits/gold.json"
    seen = []
    load_scene_file(write_json(tmp_path, data), lambda s, p: seen.append(s) or {"type": "diffuse"})
    assert seen == [str(tmp_path / "fits" / "gold.json")]


def test_a_material_error_names_the_object(tmp_path):
    def refuses(source, params):
        raise BRDFKitError(f"unknown model {source!r}")

    data = copy.deepcopy(SPHERE_UNDER_POINT_LIGHT)
    data["objects"][0]["material"] = "ggz"
    with pytest.raises(BRDFKitError, match=re.escape(
            "scene.json: objects[0].material: unknown model 'ggz'")):
        load_scene_file(write_json(tmp_path, data), refuses)


def _set(path, value):
    """A mutation of SPHERE_UNDER_POINT_LIGHT: value at the key path (a tuple), or deleted."""
    def mutate(data):
        *parents, last = path
        for key in parents:
            data = data[key]
        if value is _DELETE:
            del data[last]
        else:
            data[last] = value
    return mutate


_DELETE = object()
SPHERE = {"type": "sphere", "center": [0, 0, -2], "radius": 0.5, "material": "lambert"}


@pytest.mark.parametrize(("mutate", "message"), [
    (_set(("camera", "fov"), _DELETE), "camera.fov is missing"),
    (_set(("camera", "fvo"), 30), "camera.fvo is not a known key"),
    (_set(("cameras",), {}), "cameras is not a known key"),
    (_set(("camera", "fov"), 180), "camera.fov must be between 0 and 180 degrees"),
    (_set(("camera", "width"), 15.0), "camera.width must be a positive integer"),
    (_set(("camera", "up"), [0, 0, 2]), "camera.up must not be parallel to the view direction"),
    (_set(("camera", "filter"), "mitchell"), 'camera.filter must be "gaussian" or "box"'),
    (_set(("integrator", "max_depth"), 0), "integrator.max_depth must be an integer >= 1, or -1"),
    (_set(("objects",), {}), "objects must be a list"),
    (_set(("objects", 0, "center"), "origin"), "objects[0].center must be a list of three numbers"),
    (_set(("objects", 0, "center"), [0, 0]), "objects[0].center must be a list of three numbers"),
    (_set(("objects", 0, "radius"), True), "objects[0].radius must be a positive number"),
    (_set(("objects", 0, "type"), "torus"), "objects[0].type must be one of sphere, rectangle"),
    (_set(("objects", 0, "radius"), _DELETE), "objects[0].radius is missing"),
    (_set(("objects", 0, "material"), _DELETE), "objects[0].material is missing"),
    (_set(("objects", 0, "colour"), 1), "objects[0].colour is not a known key"),
    (_set(("objects", 0, "emission"), -1), "objects[0].emission must be a number or a list"),
    (_set(("objects", 0, "emission"), [1, 2]), "objects[0].emission must be a number or a list"),
    (_set(("objects", 0, "interior"), "fgo"), "objects[0].interior names no medium 'fgo'"),
    (_set(("objects", 0, "material"), {"mitsuba": {"type": "dielectric"}, "params": {}}),
     "objects[0].material.params is not a known key"),
    (_set(("objects", 0, "material"), {"mitsuba": {"int_ior": 1.5}}),
     "objects[0].material.mitsuba.type must be a Mitsuba BSDF plugin name"),
    (_set(("objects", 0, "material"), "fits/none.json"),
     "objects[0].material names no file 'fits/none.json'"),
    (_set(("objects", 0, "params"), [1]), "objects[0].params must be a table"),
    (_set(("objects", 1), dict(SPHERE, radius=-0.5)),
     "objects[1].radius must be a positive number"),
    (_set(("objects", 1), {"type": "mesh", "file": "bunny.obj", "material": "lambert"}),
     "objects[1].file names no file 'bunny.obj'"),
    (_set(("objects", 1), {"type": "mesh", "file": "scene.json", "material": "lambert"}),
     "objects[1].file must be a .obj or .ply file"),
    (_set(("objects", 1), {"type": "rectangle", "center": [0, 0, 0], "size": [1, 0],
                           "normal": [0, 0, 1], "material": "lambert"}),
     "objects[1].size must be a positive number or a list of 2 positive numbers"),
    (_set(("objects", 1), {"type": "rectangle", "center": [0, 0, 0], "size": 1,
                           "normal": [0, 0, 0], "material": "lambert"}),
     "objects[1].normal must not be the zero vector"),
    (_set(("lights", 0, "type"), "spot"), "lights[0].type must be one of point, directional"),
    (_set(("lights", 0, "position"), _DELETE), "lights[0].position is missing"),
    (_set(("lights", 0, "intensity"), float("nan")), "lights[0].intensity must be a number"),
    (_set(("lights", 1), {"type": "environment"}),
     "lights[1] needs either file or radiance (not both)"),
    (_set(("lights", 1), {"type": "environment", "file": "sky.hdr"}),
     "lights[1].file names no file 'sky.hdr'"),
    (_set(("medium",), "fog"), "medium names no medium 'fog' (media: none)"),
    (_set(("media",), {"fog": {"sigma_t": 1, "albedo": 1.5}}),
     "media.fog.albedo must be a number or a list [r, g, b] of numbers in [0, 1]"),
    (_set(("media",), {"fog": {"sigma_t": 1, "albedo": 0.5, "g": 1}}),
     "media.fog.g must lie strictly between -1 and 1"),
    (_set(("media",), {"fog": {"albedo": 0.5}}), "media.fog.sigma_t is missing"),
])
def test_mistakes_name_the_file_and_key(tmp_path, mutate, message):
    data = copy.deepcopy(SPHERE_UNDER_POINT_LIGHT)
    data["objects"].append(copy.deepcopy(SPHERE))
    data["lights"].append({"type": "point", "position": [1, 1, 1], "intensity": 1})
    mutate(data)
    with pytest.raises(BRDFKitError, match="^" + re.escape(f"{tmp_path / 'scene.json'}: "
                                                           f"{message}")):
        load_scene_file(write_json(tmp_path, data), diffuse)


def test_file_level_mistakes(tmp_path):
    lights = [{"type": "environment", "radiance": 1}, {"type": "environment", "radiance": 2}]
    data = dict(copy.deepcopy(SPHERE_UNDER_POINT_LIGHT), lights=lights)
    with pytest.raises(BRDFKitError, match=re.escape(
            "lights[1] is a second environment light (lights[0] is one)")):
        load_scene_file(write_json(tmp_path, data), diffuse)
    data = dict(copy.deepcopy(SPHERE_UNDER_POINT_LIGHT), media={"fog": {"sigma_t": 1,
                                                                         "albedo": 1}})
    data["objects"].append({"type": "rectangle", "center": [0, 0, 0], "size": 1,
                            "normal": [0, 0, 1], "material": "lambert", "interior": "fog"})
    with pytest.raises(BRDFKitError, match=re.escape(
            "objects[1].interior cannot be set: a rectangle has no inside")):
        load_scene_file(write_json(tmp_path, data), diffuse)
    broken = tmp_path / "broken.toml"
    broken.write_text("[camera\n")
    with pytest.raises(BRDFKitError, match=re.escape(f"{broken}: is not valid TOML")):
        load_scene_file(broken, diffuse)
    with pytest.raises(BRDFKitError, match="no such scene file"):
        load_scene_file(tmp_path / "none.json", diffuse)
    with pytest.raises(BRDFKitError, match=re.escape("a scene file is .toml or .json")):
        load_scene_file(tmp_path / "scene.yaml", diffuse)
    (tmp_path / "list.json").write_text("[]")
    with pytest.raises(BRDFKitError, match="the file must be a table"):
        load_scene_file(tmp_path / "list.json", diffuse)


def test_the_example_scene_loads():
    path = Path(__file__).parents[2] / "examples" / "scenes" / "fog_spheres.toml"
    scene = mi.load_dict(load_scene_file(path, diffuse))
    assert len(scene.shapes()) == 6 and len(scene.emitters()) == 3


def test_the_documented_example_loads(tmp_path):
    """The module doc's complete example, with the files it names, is a valid scene."""
    doc = scene_file.__doc__
    example = doc[doc.index("A complete example"):doc.index("The same in JSON")]
    (tmp_path / "scene.toml").write_text(textwrap.dedent(example.split("::", 1)[1]))
    (tmp_path / "bunny.ply").write_text(PLY)
    (tmp_path / "fits").mkdir()
    (tmp_path / "fits" / "gold.json").write_text("{}")
    mi.Bitmap(np.full((8, 16, 3), 0.5, np.float32)).write(str(tmp_path / "sky.exr"))
    scene = mi.load_dict(load_scene_file(tmp_path / "scene.toml", diffuse))
    assert len(scene.shapes()) == 6 and len(scene.emitters()) == 4
