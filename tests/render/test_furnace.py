"""Monte Carlo modes against closed forms: the white furnace, the sky view factor of
direct lighting, and brdfkit's direct = the first bounce of Mitsuba's global (issues 6, 16)."""

import numpy as np

from brdfkit.models import make_model
from brdfkit.render import (
    OrthographicCamera,
    Plane,
    Scene,
    Sphere,
    UniformEnvironment,
    render,
    render_scene,
)


def white(albedo=1.0):
    return make_model("lambert", {"albedo": albedo})


def within(values, expected, k=4.0):
    """|mean − expected| within k standard errors (pixels are independent estimates)."""
    values = np.asarray(values).ravel()
    se = values.std(ddof=1) / np.sqrt(values.size)
    assert abs(values.mean() - expected) <= k * se + 1e-12, (values.mean(), expected, se)
    return se


def test_white_furnace_global():
    """Albedo-1 spheres on an albedo-1 ground in a uniform environment of radiance 1:
    every surface is in equilibrium at radiance 1, interreflections included."""
    scene = Scene([Sphere((-1.1, 0, 0), 1.0, white()), Sphere((1.1, 0, 0.3), 1.0, white())],
                  ground=Plane(-1.0, white()), environment=UniformEnvironment(1.0))
    camera = OrthographicCamera(24, 12, half_width=2.4)
    r = render_scene(scene, camera, illumination="global", spp=16, seed=3, max_bounces=64)
    se = within(r.values[..., 1], 1.0)
    assert se < 0.01
    # direct lighting alone misses the light that the ground and the spheres exchange
    d = render_scene(scene, camera, illumination="direct", spp=16, seed=3)
    assert d.values[..., 1].mean() < 1 - 10 * se


def test_white_furnace_single_sphere():
    r = render(white(), lights=[], env=1.0, illumination="global", ground=False, size=16,
               spp=8, seed=1)
    within(r.values[..., 2], 1.0)
    assert np.abs(r.values - 1).mean() < 0.1  # 8 samples per pixel


def test_direct_sky_view_factor():
    """A Lambert sphere resting on the ground under a uniform sky: a point with normal n
    sees the sky over the part of its hemisphere with z > 0, so L = ρ (1 + n_z)/2."""
    rho = 0.8
    r = render(white(rho), lights=[], env=1.0, illumination="direct", size=16, spp=32, seed=2)
    n = 16
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    x, y = 2 * (j + 0.5) / n - 1, 1 - 2 * (i + 0.5) / n
    inside = x * x + y * y < 1
    nz = np.sqrt(1 - x * x - y * y, where=inside, out=np.zeros_like(x))
    residual = r.values[..., 0][inside] - rho * (1 + nz[inside]) / 2
    within(residual, 0.0)
    assert np.abs(residual).mean() < 0.1  # per-pixel noise at 32 samples


def test_direct_is_first_bounce_of_global():
    brdfs = [white(0.8), make_model("phong", {"kd": 0.2, "ks": 0.5, "n": 30}), white(0.4)]
    common = dict(lights=["point:-3,3,4:20"], attenuation="inverse-square", env=0.3,
                  size=16, spp=8)
    direct = render(brdfs, illumination="direct", seed=1, **common).values
    first = render(brdfs, illumination="global", max_bounces=1, seed=2, **common).values
    within(direct - first, 0.0)
    full = render(brdfs, illumination="global", seed=2, **common).values
    assert full.mean() > direct.mean()  # interreflection only adds light
