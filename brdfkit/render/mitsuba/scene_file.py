"""``--scene FILE``: a small scene description in TOML or JSON, read into a Mitsuba 3 scene
dictionary (the input of ``mitsuba.load_dict``).

``load_scene_file(path, material)`` reads ``path`` (``.toml`` through the standard library's
``tomllib``, or ``.json``), checks every key and value, and returns the dictionary.
``material(source, params)`` is the caller's: it turns a brdfkit SOURCE (a model spec such as
``ggx`` or ``lambert+cook-torrance``, a fit JSON file, a measured table) and its parameter
values into a Mitsuba BSDF dictionary. The transforms in the result are Mitsuba objects, so a
Mitsuba variant must be set (``mitsuba.set_variant``) before the call.

The format
==========

Top-level keys (any other key is an error, at every level: a typo never passes silently):

``camera`` (required)
    ``origin``, ``target``: points [x, y, z]; ``up``: a vector (default [0, 1, 0], not
    parallel to the view direction); ``fov``: the field of view across the image width, in
    degrees (0 < fov < 180); ``width``, ``height``: the image size in pixels (positive
    integers); ``spp``: samples per pixel of the ``independent`` sampler (default 16; a render
    may override it); ``filter``: the film's reconstruction filter, ``"gaussian"`` (Mitsuba's
    default) or ``"box"`` (each sample counts in its own pixel only). A perspective camera
    with an ``hdrfilm`` (RGB, no alpha).
``integrator`` (optional)
    ``max_depth``: the longest path in segments, an integer >= 1, or -1 for unbounded (the
    default; Russian roulette ends paths). 1 shows only the emitters seen directly, 2 adds
    direct lighting and no more. The integrator is Mitsuba's ``path``, or ``volpath`` as soon
    as an object's ``interior`` or the top-level ``medium`` names a medium.
``objects`` (optional, a list; ``[[objects]]`` in TOML); each object has a ``type``:
    ``sphere``: ``center`` [x, y, z], ``radius`` > 0.

    ``rectangle``: ``center``, ``size`` (a number for a square, or [width, height]),
    ``normal`` (the side that reflects and, for an area light, emits), ``up`` (optional: the
    direction of the height side, projected onto the plane; default the world +y, or +z when
    the rectangle is horizontal). A rectangle has no inside, so no ``interior``.

    ``cube``: an axis-aligned box, ``center`` and ``size`` (edge length: a number, or
    [sx, sy, sz]).

    ``mesh``: ``file``, an ``.obj`` or ``.ply`` triangle mesh, relative to the scene file's
    folder; optional ``scale`` (a number, or [sx, sy, sz]) then ``translate`` [x, y, z]
    (applied in that order).

    Every object also takes:

    ``material``: either a brdfkit SOURCE string, with an optional sibling ``params`` table
    of parameter values handed to ``material`` as they are (a SOURCE that is a file path, with
    a separator or a suffix as brdfkit's SOURCE rule has it, is relative to the scene file's
    folder and must exist); or ``{mitsuba = {...}}``, a Mitsuba BSDF dictionary passed through
    verbatim (glass: ``{mitsuba = {type = "dielectric", int_ior = 1.5}}``; a bare medium
    boundary: ``{mitsuba = {type = "null"}}``). Required, except on an emitting object, whose
    default is black (a pure light).

    ``emission`` (optional): the radiance it emits from its outside (the ``normal`` side of a
    rectangle), making it an area light.

    ``interior`` (optional): the name of a medium in ``media`` filling the object.
``lights`` (optional, a list; ``[[lights]]`` in TOML); each light has a ``type``:
    ``point``: ``position`` [x, y, z], ``intensity`` (W/sr per unit of colour).

    ``directional``: ``direction``, the direction *toward* the light (from the scene),
    ``irradiance`` (on a surface facing it).

    ``environment``: either ``file``, a latitude-longitude ``.exr``/``.hdr``/``.pfm`` image
    relative to the scene file's folder (Mitsuba's ``envmap``: +y is up in the image), with an
    optional ``scale`` > 0; or ``radiance``, a constant sky (Mitsuba's ``constant``). One
    environment light at most.
``media`` (optional, a table of name -> medium)
    Homogeneous media (Mitsuba's ``homogeneous`` with a Henyey-Greenstein ``hg`` phase
    function): ``sigma_t`` the extinction coefficient per scene unit (a colour, >= 0),
    ``albedo`` the single-scattering albedo sigma_s / sigma_t (a colour in [0, 1]), ``g`` the
    HG asymmetry (-1 < g < 1, default 0, isotropic). A name is letters, digits, ``_`` or ``-``.
``medium`` (optional)
    The name of the medium the camera sits in: fog filling the scene. It is also every
    object's outside, except that of an object whose ``interior`` is this same medium: that
    object bounds the fog, with nothing (vacuum) outside it, and the camera and the other
    objects are meant to lie inside it (a ``cube`` with ``material = {mitsuba = {type =
    "null"}}``). Unbounded fog extinguishes everything that comes from infinitely far: an
    ``environment`` or ``directional`` light adds nothing inside it, so light an unbounded fog
    with point and area lights, or bound it. Media do not nest otherwise: an object inside
    another object's ``interior`` still has the top-level medium outside it.

Colours are a number or an [r, g, b] list (linear sRGB), >= 0. A number is a grey: Mitsuba
``rgb`` [v, v, v] for light (so that a grey light is white, D65, in the spectral variants too),
and a plain ``float`` (a flat spectrum) for medium coefficients. Points and vectors are lists of
three numbers, in scene units. Angles are in degrees (the only one is ``camera.fov``).

Every mistake (a missing or unknown key, a wrong type, a value out of range, an unknown object
or light type, a file that does not exist, an unknown medium name) raises
:class:`~brdfkit.errors.BRDFKitError` with one line naming the file and the key path, such as
``scene.toml: objects[2].radius must be a positive number``.

A complete example (``examples/scenes/fog_spheres.toml`` is another)::

    medium = "fog"

    [camera]
    origin = [0, 1.5, 6]
    target = [0, 0.8, 0]
    up = [0, 1, 0]
    fov = 40
    width = 320
    height = 240
    spp = 64

    [integrator]
    max_depth = 12

    [media.fog]
    sigma_t = 0.05
    albedo = 0.9
    g = 0.3

    [media.smoke]
    sigma_t = [2.0, 2.5, 3.0]
    albedo = 0.6

    [[objects]]                      # the floor
    type = "rectangle"
    center = [0, 0, 0]
    size = [10, 10]
    normal = [0, 1, 0]
    material = "lambert"
    params = { albedo = [0.6, 0.6, 0.6] }

    [[objects]]
    type = "sphere"
    center = [-1.2, 0.8, 0]
    radius = 0.8
    material = "ggx"
    params = { alpha_u = 0.3, alpha_v = 0.3 }

    [[objects]]                      # a glass sphere full of smoke
    type = "sphere"
    center = [1.2, 0.8, 0]
    radius = 0.8
    material = { mitsuba = { type = "dielectric", int_ior = 1.5 } }
    interior = "smoke"

    [[objects]]
    type = "mesh"
    file = "bunny.ply"
    scale = 2
    translate = [0, 0, -1.5]
    material = "fits/gold.json"

    [[objects]]                      # the fog's bounds, the camera inside: the sky shines in
    type = "cube"
    center = [0, 3, 0]
    size = [12, 6.2, 16]
    material = { mitsuba = { type = "null" } }
    interior = "fog"

    [[objects]]                      # a soft overhead light
    type = "rectangle"
    center = [0, 4, 0]
    size = 1.5
    normal = [0, -1, 0]
    emission = [12, 11, 10]

    [[lights]]
    type = "point"
    position = [3, 4, 3]
    intensity = 20

    [[lights]]
    type = "directional"
    direction = [-1, 2, 1]
    irradiance = 1.5

    [[lights]]
    type = "environment"
    file = "sky.exr"
    scale = 0.5

The same in JSON has the same keys: ``{"medium": "fog", "camera": {"origin": [0, 1.5, 6],
...}, "media": {"fog": {...}}, "objects": [{"type": "sphere", ...}], "lights": [...]}``.

The dictionary's keys: ``integrator``; the media used, as ``medium_<name>`` (referenced by
``{"type": "ref", "id": "medium_<name>"}``); ``camera``; ``object_<i>`` and ``light_<i>`` by
their place in the lists.
"""

from __future__ import annotations

import copy
import json
import math
import os
import re
import tomllib
from collections.abc import Callable, Mapping
from pathlib import Path

from brdfkit.errors import BRDFKitError

Material = Callable[[str, dict[str, object]], dict]
"""``material(source, params) -> Mitsuba BSDF dictionary`` (see the module doc)."""

_TOP = {"camera", "integrator", "objects", "lights", "media", "medium"}
_CAMERA = {"origin", "target", "up", "fov", "width", "height", "spp", "filter"}
_COMMON = {"type", "material", "params", "emission", "interior"}
_SHAPES = {
    "sphere": {"center", "radius"},
    "rectangle": {"center", "size", "normal", "up"},
    "cube": {"center", "size"},
    "mesh": {"file", "scale", "translate"},
}
_SHAPE_REQUIRED = {
    "sphere": {"center", "radius"},
    "rectangle": {"center", "size", "normal"},
    "cube": {"center", "size"},
    "mesh": {"file"},
}
_LIGHTS = {
    "point": ({"position", "intensity"}, set()),
    "directional": ({"direction", "irradiance"}, set()),
    "environment": (set(), {"file", "scale", "radiance"}),
}
_MEDIUM = {"sigma_t", "albedo", "g"}
_MESH_SUFFIXES = {".obj": "obj", ".ply": "ply"}
_ENV_SUFFIXES = {".exr", ".hdr", ".pfm"}
_NAME = re.compile(r"[A-Za-z0-9_-]+")
_BLACK = {"type": "diffuse", "reflectance": 0.0}


def load_scene_file(path: str | os.PathLike, material: Material) -> dict:
    """The Mitsuba scene dictionary that the TOML or JSON scene file ``path`` describes.

    ``material(source, params)`` turns each object's SOURCE into a Mitsuba BSDF dictionary;
    a :class:`BRDFKitError` it raises comes back prefixed with the file and key path. The
    format is the module doc's. Needs a Mitsuba variant set.
    """
    return _Reader(Path(path), material).scene()


class _Reader:
    """One scene file being read: where it is (for relative paths) and what to call it."""

    def __init__(self, path: Path, material: Material):
        self.path = path
        self.folder = path.parent
        self.label = str(path)
        self.material = material
        self.used: set[str] = set()

    def fail(self, key: str, message: str) -> BRDFKitError:
        return BRDFKitError(f"{self.label}: {key} {message}" if key else f"{self.label}: {message}")

    # -- the file ------------------------------------------------------------------------

    def read(self) -> dict:
        suffix = self.path.suffix.lower()
        if suffix not in (".toml", ".json"):
            raise self.fail("", "a scene file is .toml or .json")
        try:
            text = self.path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise self.fail("", "no such scene file") from None
        except (OSError, UnicodeDecodeError) as err:
            raise self.fail("", f"cannot read: {err}") from None
        try:
            data = tomllib.loads(text) if suffix == ".toml" else json.loads(text)
        except (tomllib.TOMLDecodeError, json.JSONDecodeError) as err:
            raise self.fail("", f"is not valid {suffix[1:].upper()}: {err}") from None
        return self.table(data, "")

    def scene(self) -> dict:
        import mitsuba as mi

        transform = mi.ScalarTransform4f
        data = self.read()
        self.keys(data, "", {"camera"}, _TOP)
        media = self.media(data.get("media", {}))
        camera_medium = None
        if "medium" in data:
            camera_medium = self.medium_name(data["medium"], "medium", media)
        objects = self.array(data.get("objects", []), "objects")
        lights = self.array(data.get("lights", []), "lights")
        shapes = [self.shape(obj, f"objects[{i}]", media, camera_medium, transform)
                  for i, obj in enumerate(objects)]
        emitters = self.lights(lights)
        integrator = self.integrator(data.get("integrator", {}), volumetric=bool(self.used))
        scene = {"type": "scene", "integrator": integrator}
        scene.update({f"medium_{name}": media[name] for name in sorted(self.used)})
        scene["camera"] = self.camera(data["camera"], camera_medium, transform)
        scene.update({f"object_{i}": shape for i, shape in enumerate(shapes)})
        scene.update({f"light_{i}": emitter for i, emitter in enumerate(emitters)})
        return scene

    # -- sections ------------------------------------------------------------------------

    def camera(self, value, medium: str | None, transform) -> dict:
        cam = self.table(value, "camera")
        self.keys(cam, "camera", {"origin", "target", "fov", "width", "height"}, _CAMERA)
        origin = self.vector(cam["origin"], "camera.origin")
        target = self.vector(cam["target"], "camera.target")
        up = self.vector(cam.get("up", [0, 1, 0]), "camera.up", nonzero=True)
        view = [t - o for t, o in zip(target, origin, strict=True)]
        if _norm(view) == 0:
            raise self.fail("camera.target", "must differ from camera.origin")
        if _norm(_cross(view, up)) <= 1e-6 * _norm(view) * _norm(up):
            raise self.fail("camera.up", "must not be parallel to the view direction")
        fov = self.number(cam["fov"], "camera.fov")
        if not 0 < fov < 180:
            raise self.fail("camera.fov", "must be between 0 and 180 degrees")
        rfilter = cam.get("filter", "gaussian")
        if rfilter not in ("gaussian", "box"):
            raise self.fail("camera.filter", 'must be "gaussian" or "box"')
        sensor = {
            "type": "perspective",
            "fov": fov,
            "fov_axis": "x",
            "to_world": transform().look_at(origin=origin, target=target, up=up),
            "film": {
                "type": "hdrfilm",
                "width": self.count(cam["width"], "camera.width"),
                "height": self.count(cam["height"], "camera.height"),
                "pixel_format": "rgb",
                "rfilter": {"type": rfilter},
            },
            "sampler": {"type": "independent",
                        "sample_count": self.count(cam.get("spp", 16), "camera.spp")},
        }
        if medium is not None:
            sensor["medium"] = _ref(medium)
        return sensor

    def integrator(self, value, volumetric: bool) -> dict:
        table = self.table(value, "integrator")
        self.keys(table, "integrator", set(), {"max_depth"})
        integrator = {"type": "volpath" if volumetric else "path"}
        if "max_depth" in table:
            depth = table["max_depth"]
            if not _is_int(depth) or not (depth >= 1 or depth == -1):
                raise self.fail("integrator.max_depth", "must be an integer >= 1, or -1")
            integrator["max_depth"] = depth
        return integrator

    def media(self, value) -> dict[str, dict]:
        table = self.table(value, "media")
        media = {}
        for name, spec in table.items():
            key = f"media.{name}"
            if not _NAME.fullmatch(name):
                raise self.fail(key, "is not a medium name (letters, digits, _ and - only)")
            spec = self.table(spec, key)
            self.keys(spec, key, {"sigma_t", "albedo"}, _MEDIUM)
            g = self.number(spec.get("g", 0), f"{key}.g")
            if not -1 < g < 1:
                raise self.fail(f"{key}.g", "must lie strictly between -1 and 1")
            sigma_t = self.colour(spec["sigma_t"], f"{key}.sigma_t", light=False)
            # Mitsuba reads an rgb sigma_t as a reflectance (each channel <= 1): a larger one
            # goes in as sigma_t / max times scale = max
            scale = max(sigma_t["value"]) if isinstance(sigma_t, dict) else 1.0
            if scale > 1:
                sigma_t["value"] = [v / scale for v in sigma_t["value"]]
            media[name] = {
                "type": "homogeneous",
                "sigma_t": sigma_t,
                "scale": max(scale, 1.0),
                "albedo": self.colour(spec["albedo"], f"{key}.albedo", light=False, top=1),
                "phase": {"type": "hg", "g": g},
            }
        return media

    def medium_name(self, value, key: str, media: Mapping) -> str:
        if not isinstance(value, str):
            raise self.fail(key, "must be the name of a medium in media")
        if value not in media:
            known = ", ".join(media) or "none"
            raise self.fail(key, f"names no medium {value!r} (media: {known})")
        self.used.add(value)
        return value

    def shape(self, value, key: str, media: Mapping, outside: str | None, transform) -> dict:
        obj = self.table(value, key)
        kind = obj.get("type")
        if kind not in _SHAPES:
            raise self.fail(f"{key}.type", f"must be one of {', '.join(_SHAPES)} (got {kind!r})")
        self.keys(obj, key, _SHAPE_REQUIRED[kind] | {"type"}, _SHAPES[kind] | _COMMON)
        shape = getattr(self, kind)(obj, key, transform)
        if "emission" in obj:
            shape["emitter"] = {"type": "area",
                                "radiance": self.colour(obj["emission"], f"{key}.emission")}
        if "params" in obj and not isinstance(obj.get("material"), str):
            raise self.fail(f"{key}.params", "goes with a SOURCE string material only")
        if "material" in obj:
            shape["bsdf"] = self.bsdf(obj, key)
        elif "emission" in obj:
            shape["bsdf"] = copy.deepcopy(_BLACK)
        else:
            raise self.fail(f"{key}.material", "is missing (only an emitting object may omit it)")
        if "interior" in obj:
            if kind == "rectangle":
                raise self.fail(f"{key}.interior", "cannot be set: a rectangle has no inside")
            shape["interior"] = _ref(self.medium_name(obj["interior"], f"{key}.interior", media))
        if outside is not None and obj.get("interior") != outside:
            shape["exterior"] = _ref(outside)
        return shape

    def sphere(self, obj: dict, key: str, transform) -> dict:
        return {"type": "sphere", "center": self.vector(obj["center"], f"{key}.center"),
                "radius": self.number(obj["radius"], f"{key}.radius", positive=True)}

    def rectangle(self, obj: dict, key: str, transform) -> dict:
        center = self.vector(obj["center"], f"{key}.center")
        normal = _unit(self.vector(obj["normal"], f"{key}.normal", nonzero=True))
        width, height = self.sizes(obj["size"], f"{key}.size", 2)
        if "up" in obj:
            up = self.vector(obj["up"], f"{key}.up", nonzero=True)
            if _norm(_cross(up, normal)) <= 1e-6 * _norm(up):
                raise self.fail(f"{key}.up", "must not be parallel to the normal")
        else:
            up = [0.0, 0.0, 1.0] if abs(normal[1]) > 0.999 else [0.0, 1.0, 0.0]
        # look_at's frame: x = up x normal, y = normal x x, z = normal; Mitsuba's rectangle
        # spans [-1, 1]^2 in z = 0, facing +z
        frame = transform().look_at(origin=center,
                                    target=[c + n for c, n in zip(center, normal, strict=True)],
                                    up=up)
        return {"type": "rectangle",
                "to_world": frame @ transform().scale([width / 2, height / 2, 1.0])}

    def cube(self, obj: dict, key: str, transform) -> dict:
        center = self.vector(obj["center"], f"{key}.center")
        size = self.sizes(obj["size"], f"{key}.size", 3)
        # Mitsuba's cube spans [-1, 1]^3
        return {"type": "cube", "to_world": transform().translate(center)
                @ transform().scale([s / 2 for s in size])}

    def mesh(self, obj: dict, key: str, transform) -> dict:
        file = self.file(obj["file"], f"{key}.file", _MESH_SUFFIXES)
        shape = {"type": _MESH_SUFFIXES[file.suffix.lower()], "filename": str(file)}
        if "scale" in obj or "translate" in obj:
            scale = self.sizes(obj.get("scale", 1), f"{key}.scale", 3)
            offset = self.vector(obj.get("translate", [0, 0, 0]), f"{key}.translate")
            shape["to_world"] = transform().translate(offset) @ transform().scale(scale)
        return shape

    def bsdf(self, obj: dict, where: str) -> dict:
        spec = obj["material"]
        key = f"{where}.material"
        if isinstance(spec, str):
            params = self.table(obj.get("params", {}), f"{where}.params")
            if not spec.strip():
                raise self.fail(key, "must not be empty")
            if os.sep in spec or "/" in spec or Path(spec).suffix:
                source = self.folder / spec
                if not source.is_file():
                    raise self.fail(key, f"names no file {spec!r} (relative to the scene file)")
                spec = str(source)
            try:
                return self.material(spec, dict(params))
            except BRDFKitError as err:
                raise self.fail(f"{key}:", str(err)) from err
        table = self.table(spec, key)
        self.keys(table, key, {"mitsuba"}, {"mitsuba"})
        bsdf = self.table(table["mitsuba"], f"{key}.mitsuba")
        if not isinstance(bsdf.get("type"), str):
            raise self.fail(f"{key}.mitsuba.type", "must be a Mitsuba BSDF plugin name")
        return copy.deepcopy(bsdf)

    def lights(self, lights: list) -> list[dict]:
        emitters = []
        environment = None
        for i, value in enumerate(lights):
            key = f"lights[{i}]"
            light = self.table(value, key)
            kind = light.get("type")
            if kind not in _LIGHTS:
                raise self.fail(f"{key}.type",
                                f"must be one of {', '.join(_LIGHTS)} (got {kind!r})")
            required, optional = _LIGHTS[kind]
            self.keys(light, key, required | {"type"}, required | optional | {"type"})
            if kind == "point":
                emitters.append({"type": "point",
                                 "position": self.vector(light["position"], f"{key}.position"),
                                 "intensity": self.colour(light["intensity"],
                                                          f"{key}.intensity")})
            elif kind == "directional":
                toward = self.vector(light["direction"], f"{key}.direction", nonzero=True)
                # Mitsuba's direction is the one the light travels in: from the light
                emitters.append({"type": "directional", "direction": [-c for c in toward],
                                 "irradiance": self.colour(light["irradiance"],
                                                           f"{key}.irradiance")})
            else:
                if environment is not None:
                    raise self.fail(key, f"is a second environment light ({environment} is one)")
                environment = key
                emitters.append(self.environment(light, key))
        return emitters

    def environment(self, light: dict, key: str) -> dict:
        if ("file" in light) == ("radiance" in light):
            raise self.fail(key, "needs either file or radiance (not both)")
        if "radiance" in light:
            if "scale" in light:
                raise self.fail(f"{key}.scale", "goes with file only")
            return {"type": "constant", "radiance": self.colour(light["radiance"],
                                                                 f"{key}.radiance")}
        file = self.file(light["file"], f"{key}.file", _ENV_SUFFIXES)
        return {"type": "envmap", "filename": str(file),
                "scale": self.number(light.get("scale", 1), f"{key}.scale", positive=True)}

    # -- values --------------------------------------------------------------------------

    def keys(self, table: Mapping, key: str, required: set, allowed: set) -> None:
        prefix = f"{key}." if key else ""
        for name in table:
            if name not in allowed:
                raise self.fail(f"{prefix}{name}",
                                f"is not a known key (known: {', '.join(sorted(allowed))})")
        for name in sorted(required):
            if name not in table:
                raise self.fail(f"{prefix}{name}", "is missing")

    def table(self, value, key: str) -> dict:
        if not isinstance(value, dict):
            raise self.fail(key or "the file", "must be a table (an object in JSON)")
        return value

    def array(self, value, key: str) -> list:
        if not isinstance(value, list):
            raise self.fail(key, "must be a list")
        return value

    def number(self, value, key: str, positive: bool = False) -> float:
        if not _is_number(value) or not math.isfinite(value) or (positive and value <= 0):
            raise self.fail(key, "must be a positive number" if positive else "must be a number")
        return float(value)

    def count(self, value, key: str) -> int:
        if not _is_int(value) or value < 1:
            raise self.fail(key, "must be a positive integer")
        return value

    def vector(self, value, key: str, nonzero: bool = False) -> list[float]:
        if (not isinstance(value, list) or len(value) != 3
                or not all(_is_number(v) and math.isfinite(v) for v in value)):
            raise self.fail(key, "must be a list of three numbers")
        if nonzero and not any(value):
            raise self.fail(key, "must not be the zero vector")
        return [float(v) for v in value]

    def sizes(self, value, key: str, n: int) -> list[float]:
        """A positive number for all ``n`` axes, or a list of ``n`` positive numbers."""
        values = value if isinstance(value, list) else [value] * n
        if len(values) != n or not all(_is_number(v) and math.isfinite(v) and v > 0
                                       for v in values):
            raise self.fail(key, f"must be a positive number or a list of {n} positive numbers")
        return [float(v) for v in values]

    def colour(self, value, key: str, light: bool = True, top: float = math.inf):
        """A number or [r, g, b] in [0, top]: Mitsuba ``rgb`` (always, for light) or a float."""
        values = value if isinstance(value, list) else [value]
        if len(values) != (3 if isinstance(value, list) else 1) or not all(
                _is_number(v) and math.isfinite(v) and 0 <= v <= top for v in values):
            within = "in [0, 1]" if top == 1 else ">= 0"
            raise self.fail(key, f"must be a number or a list [r, g, b] of numbers {within}")
        if isinstance(value, list) or light:
            return {"type": "rgb", "value": [float(v) for v in values] * (3 // len(values))}
        return float(value)

    def file(self, value, key: str, suffixes) -> Path:
        if not isinstance(value, str) or not value:
            raise self.fail(key, "must be a file name")
        path = self.folder / value
        if path.suffix.lower() not in suffixes:
            raise self.fail(key, f"must be a {' or '.join(sorted(suffixes))} file (got {value!r})")
        if not path.is_file():
            raise self.fail(key, f"names no file {value!r} (relative to the scene file)")
        return path.resolve()


def _ref(medium: str) -> dict:
    return {"type": "ref", "id": f"medium_{medium}"}


def _is_number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _is_int(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _norm(v) -> float:
    return math.sqrt(sum(c * c for c in v))


def _unit(v) -> list[float]:
    n = _norm(v)
    return [c / n for c in v]


def _cross(a, b) -> list[float]:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
