"""Rendering any BRDF: brdfkit's own renderer for the lecture's lighting equation (local
and direct illumination of spheres and of triangle meshes shaded flat, Gouraud or Phong),
and global illumination (interreflection, glass, fog) through Mitsuba 3
(:mod:`brdfkit.render.mitsuba`, any SOURCE as a Mitsuba BSDF).

It knows only the BRDF protocol (``eval``; ``sample`` and ``pdf`` where a
BRDF has them). :func:`render` is the entry point; the modules hold the
camera, the scene, intersection, the lighting equation, the integrator, the
environment, the meshes and the image output.
"""

from brdfkit.render.camera import OrthographicCamera
from brdfkit.render.difference import spectral_rgb_difference
from brdfkit.render.environment import LatLongEnvironment, UniformEnvironment, sky
from brdfkit.render.mesh import SHADINGS, Mesh, load_mesh, tessellated_sphere
from brdfkit.render.modes import render_modes
from brdfkit.render.renderer import Render, render, render_scene, scene_and_camera
from brdfkit.render.scene import (
    Attenuation,
    Light,
    Plane,
    Scene,
    Sphere,
    parse_light,
    sphere_grid,
    three_spheres,
)

__all__ = [
    "SHADINGS", "Attenuation", "LatLongEnvironment", "Light", "Mesh", "OrthographicCamera",
    "Plane", "Render", "Scene", "Sphere", "UniformEnvironment", "load_mesh", "parse_light",
    "render", "render_modes", "render_scene", "scene_and_camera", "sky",
    "spectral_rgb_difference", "sphere_grid", "tessellated_sphere", "three_spheres",
]
