"""What a render shows: spheres, a ground plane, lights, and the light's falloff.

Surfaces
    ``Sphere(center, radius, brdf)``: the shading frame at p has the normal
    n = (p − c)/r and the tangent x along the sphere's longitude, the unit
    vector of ∂p/∂φ for p = c + r (sin θ cos φ, sin θ sin φ, cos θ) about the
    sphere's z axis: t = (−sin φ, cos φ, 0) = ẑ × n / |ẑ × n|. At the two
    poles (n = ±z, where ∂p/∂φ = 0) t = +x. In the default view the north
    pole faces the camera, so an anisotropic lobe's tangent circles the image
    centre. ``Plane(height, brdf)``: the ground z = height, normal +z,
    tangent +x. ``Mesh`` (:mod:`brdfkit.render.mesh`): triangles with a normal
    at each vertex, shaded flat, Gouraud or Phong.

Lights (the ``--light`` syntax)
    ``point:X,Y,Z:I`` at the point (X, Y, Z); ``dir:X,Y,Z:I`` from the
    direction (X, Y, Z), which points toward the light (like wi) and need not
    be unit length. I is one number, ``r,g,b`` (linear sRGB), or a CIE
    illuminant name (``D65``, ``A``, ...): on wavelengths its spectral power
    scaled so that its luminance Y is 1, on RGB bands that spectrum's linear
    sRGB colour (no white balance). A number is flat over wavelengths; an RGB
    triple is upsampled on wavelengths as every spectral quantity is (Mallett
    & Yuksel 2019). A light adds f(wi, wo) I f_att (N·L): I is the radiance
    times solid angle (the irradiance at normal incidence when f_att = 1).

Attenuation (point lights only; a directional light has no distance)
    ``none`` (f_att = 1), ``inverse-square`` (1/d², a physical point light of
    intensity I) or ``C1,C2,C3``: min(1/(c1 + c2 d + c3 d²), 1), Foley et al.
    1990, Eq. 16.8.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.geometry.vectors import normalize
from brdfkit.numbers import numbers_or_none
from brdfkit.spectral.bands import Bands
from brdfkit.spectral.colorimetry import (
    illuminant_spd,
    spectrum_to_xyz,
    xyz_to_linear_srgb,
)
from brdfkit.spectral.quantity import PROJECTION_BANDS, as_spectrum

if TYPE_CHECKING:
    from brdfkit.render.mesh import Mesh

Z = np.array([0.0, 0.0, 1.0])
X = np.array([1.0, 0.0, 0.0])


def longitude_tangent(n: np.ndarray) -> np.ndarray:
    """The longitude tangent ẑ × n, normalized; +x where n = ±z (module doc)."""
    t = np.cross(Z, n)
    length = np.linalg.norm(t, axis=-1, keepdims=True)
    return np.where(length > 1e-12, t / np.where(length > 0, length, 1.0), X)


@dataclass(frozen=True)
class Sphere:
    center: tuple[float, float, float]
    radius: float
    brdf: object

    def tangent(self, n: np.ndarray) -> np.ndarray:
        """The longitude tangent ẑ × n, normalized; +x at the poles (module doc)."""
        return longitude_tangent(n)


@dataclass(frozen=True)
class Plane:
    height: float
    brdf: object


@dataclass(frozen=True)
class Light:
    kind: str  # point | dir
    vector: tuple[float, float, float]
    intensity: object = 1.0  # number, r,g,b, or an illuminant name

    def spectrum(self, bands: Bands) -> np.ndarray:
        return emission(self.intensity, bands)


@dataclass(frozen=True)
class Attenuation:
    """f_att(d) = min(1 / (c1 + c2 d + c3 d²), 1), or 1/d² unclamped (module doc)."""

    c: tuple[float, float, float] = (1.0, 0.0, 0.0)
    inverse_square: bool = False

    def __call__(self, d):
        d = np.asarray(d, dtype=np.float64)
        with np.errstate(divide="ignore"):
            if self.inverse_square:
                return 1.0 / d**2
            c1, c2, c3 = self.c
            return np.minimum(1.0 / (c1 + c2 * d + c3 * d * d), 1.0)

    @classmethod
    def parse(cls, text) -> Attenuation:
        if isinstance(text, Attenuation):
            return text
        t = str(text).strip().lower()
        if t == "none":
            return cls()
        if t == "inverse-square":
            return cls(inverse_square=True)
        c = numbers_or_none(t)
        if c is None or len(c) != 3 or not all(np.isfinite(c)) or min(c) < 0 or sum(c) <= 0:
            raise BRDFKitError(f"attenuation must be none, inverse-square or C1,C2,C3 (three "
                               f"non-negative numbers, not all 0); got {text!r}")
        return cls(tuple(c))


@dataclass
class Scene:
    """Spheres, an optional ground plane, lights, ambient light, an environment, meshes."""

    spheres: list[Sphere]
    lights: list[Light] = field(default_factory=list)
    ground: Plane | None = None
    ambient: object = 0.0
    attenuation: Attenuation = field(default_factory=Attenuation)
    environment: object = None
    meshes: list[Mesh] = field(default_factory=list)

    @property
    def brdfs(self) -> list:
        """The BRDF of each object: the spheres, the ground, then the meshes."""
        return ([s.brdf for s in self.spheres] + ([self.ground.brdf] if self.ground else [])
                + [m.brdf for m in self.meshes])

    @property
    def first_mesh(self) -> int:
        """The object index of the first mesh (the objects of :attr:`brdfs`)."""
        return len(self.spheres) + (self.ground is not None)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """The corners (x, y, z) of the box around the spheres and meshes."""
        c = np.array([s.center for s in self.spheres], float).reshape(-1, 3)
        r = np.array([s.radius for s in self.spheres], float)[:, None]
        lo = np.concatenate([c - r] + [m.vertices for m in self.meshes])
        hi = np.concatenate([c + r] + [m.vertices for m in self.meshes])
        if not len(lo):
            raise BRDFKitError("the scene holds no sphere and no mesh")
        return lo.min(0), hi.max(0)

    def extent(self) -> tuple[np.ndarray, np.ndarray]:
        """The corners (x, y) of the box the camera frames (:meth:`bounds` seen from above)."""
        lo, hi = self.bounds()
        return lo[:2], hi[:2]


def parse_light(text) -> Light:
    """``point:X,Y,Z:I`` or ``dir:X,Y,Z:I`` (module doc)."""
    if isinstance(text, Light):
        return text
    parts = str(text).split(":")
    usage = (f"a light is point:X,Y,Z:I or dir:X,Y,Z:I with I a number, r,g,b or an "
             f"illuminant name; got {text!r}")
    if len(parts) != 3 or parts[0].strip().lower() not in ("point", "dir"):
        raise BRDFKitError(usage)
    v = numbers_or_none(parts[1])
    if v is None or len(v) != 3 or not all(np.isfinite(v)):
        raise BRDFKitError(usage)
    v = tuple(v)
    kind = parts[0].strip().lower()
    if kind == "dir" and not any(v):
        raise BRDFKitError(f"light {text!r}: a direction cannot be 0,0,0")
    intensity = parts[2].strip()
    emission(intensity, Bands.rgb())  # check it now
    return Light(kind, v, intensity)


def emission(value, bands: Bands) -> np.ndarray:
    """A light's or environment's spectrum on ``bands`` (module doc), shape (nb,)."""
    if isinstance(value, str) and value.strip() and numbers_or_none(value) is None:
        name = value.strip()
        if bands.is_rgb:
            spd = illuminant_spd(name, PROJECTION_BANDS)
            xyz = spectrum_to_xyz(spd, PROJECTION_BANDS, None)
            return xyz_to_linear_srgb(xyz / xyz[1])
        spd = illuminant_spd(name, bands)
        return spd / spectrum_to_xyz(spd, bands, None)[1]
    s = as_spectrum(value)
    values = s.on(bands)
    if np.any(s.numbers() < 0):
        raise BRDFKitError(f"light intensity {value!r} is negative")
    return values


def lit_sphere(brdf, **scene) -> Scene:
    """The default view's scene: one unit sphere at the origin."""
    return Scene([Sphere((0.0, 0.0, 0.0), 1.0, brdf)], **scene)


def sphere_grid(brdfs, columns: int | None = None, spacing: float = 2.25, **scene) -> Scene:
    """Unit spheres in rows of ``columns`` (default: as square as possible), left to
    right and top to bottom in the order of ``brdfs`` (a parameter sweep)."""
    brdfs = list(brdfs)
    if not brdfs:
        raise BRDFKitError("a sphere grid needs at least one BRDF")
    columns = columns or int(np.ceil(np.sqrt(len(brdfs))))
    spheres = []
    for k, b in enumerate(brdfs):
        row, col = divmod(k, columns)
        spheres.append(Sphere((col * spacing, -row * spacing, 0.0), 1.0, b))
    return Scene(spheres, **scene)


def light_direction(light: Light) -> np.ndarray:
    return normalize(np.asarray(light.vector, float))


def three_spheres(brdfs, spacing: float = 2.2, **scene) -> Scene:
    """Three unit spheres in a row along x on a ground plane at z = −1 (lambert, albedo
    0.5 unless ``ground`` is given): the benchmark's and the examples' global scene."""
    if "ground" not in scene:
        from brdfkit.models.registry import make_model

        scene["ground"] = Plane(-1.0, make_model("lambert"))
    spheres = [Sphere((k * spacing, 0.0, 0.0), 1.0, b) for k, b in zip((-1, 0, 1), brdfs,
                                                                        strict=True)]
    return Scene(spheres, **scene)
