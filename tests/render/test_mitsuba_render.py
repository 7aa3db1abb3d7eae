"""Global illumination through Mitsuba 3 with brdfkit BSDFs (skipped without mitsuba).

- brdfkit's ``ggx`` conductor and ``lambert`` on the Cornell box agree with Mitsuba's
  built-in ``roughconductor`` and ``diffuse``: the mean per channel within 1 % and a
  per-pixel RMSE no larger than Monte Carlo noise explains (1.5 × the RMSE between two
  renders of the built-in with different seeds); the evaluated (numpy) path too;
- brdfkit's own ``direct`` and ``local`` renders of a sphere scene under a point light
  (inverse-square, no ambient) equal Mitsuba's ``direct`` integrator on the same scene
  per pixel, within the pixel-jitter noise;
- a spectral render of grey materials has the RGB render's mean;
- the written scene XML loads back and renders what the dictionary renders;
- no pixel is NaN or inf, and ``clamp`` bounds every channel.
"""

import numpy as np
import pytest
from scipy import ndimage

mitsuba = pytest.importorskip("mitsuba")

from brdfkit.models import make_model  # noqa: E402
from brdfkit.render import render, scene_and_camera  # noqa: E402
from brdfkit.render.mitsuba import scenes, variant  # noqa: E402
from brdfkit.render.mitsuba.bsdf import bsdf  # noqa: E402
from brdfkit.render.mitsuba.render import (  # noqa: E402
    material_function,
    render_cornell,
    render_dict,
    render_spheres,
)
from brdfkit.render.mitsuba.xml import scene_xml  # noqa: E402

GGX = {"alpha": 0.3, "fresnel": "conductor", "eta": 0.2, "k": 3}
ROUGHCONDUCTOR = {"type": "roughconductor", "distribution": "ggx", "alpha": 0.3,
                  "eta": {"type": "rgb", "value": [0.2] * 3},
                  "k": {"type": "rgb", "value": [3.0] * 3}}
DIFFUSE = {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.6] * 3}}
CASES = {"ggx": (("ggx", GGX), ROUGHCONDUCTOR), "lambert": (("lambert", {"albedo": 0.6}),
                                                             DIFFUSE)}
POINT = dict(lights=["point:2,2,3:8"], attenuation="inverse-square")


@pytest.fixture(scope="module")
def mi():
    return variant.use()


def cornell(bsdf_object, size, spp):
    """The Cornell box (no glass) building with ``bsdf_object`` (a brdfkit BSDF or a
    built-in's dictionary) on the sphere."""
    return lambda: scenes.cornell_scene(None, lambda brdf: bsdf_object, size=size, spp=spp,
                                        glass=False)


def rmse(a, b):
    return float(np.sqrt(np.mean((a - b) ** 2)))


@pytest.mark.slow
@pytest.mark.parametrize("size, spp", [
    (64, 64), pytest.param(128, 256, marks=pytest.mark.heavy, id="acceptance-128-256")])
@pytest.mark.parametrize("case", sorted(CASES))
def test_cornell_agrees_with_builtin(mi, case, size, spp):
    """Ours (seed 1) against the built-in (seeds 0 and 2); the built-in's own seed-to-seed
    RMSE is the noise yardstick. CI runs 64² at 64 spp; the issue's acceptance size, 128²
    at 256 spp, runs with ``pytest -m heavy`` (measured there: means within 0.2 %, RMSE
    ratio 0.91)."""
    (name, params), builtin = CASES[case]
    model = make_model(name, params)

    ours, info = render_dict(lambda: cornell(bsdf(model), size, spp)(), spp=spp, seed=1)
    assert info["bsdfs"] == [f"BrdfkitBSDF[{name}, traced]"] and info["symbolic_loops"]
    theirs = [render_dict(cornell(builtin, size, spp), spp=spp, seed=s)[0]
              for s in (0, 2)]
    np.testing.assert_allclose(ours.mean((0, 1)), theirs[0].mean((0, 1)), rtol=0.01)
    assert rmse(ours, theirs[0]) <= 1.5 * rmse(theirs[0], theirs[1])


def smooth_interior(*images):
    """Pixels off the border whose 3 × 3 neighbourhood holds no edge (a silhouette, a shadow
    boundary): the range of values there under 5 % of the image's maximum in every image."""
    mask = np.ones(images[0].shape[:2], bool)
    for im in images:
        hi = ndimage.maximum_filter(im.max(-1), 3)
        lo = ndimage.minimum_filter(im.min(-1), 3)
        mask &= (hi - lo) < 0.05 * im.max()
    mask[[0, -1], :] = mask[:, [0, -1]] = False
    return mask


def assert_equal_within_jitter(ours, theirs, spp):
    """Per-pixel agreement of two renders of one scene with a delta light.

    With a point light and no environment, the only randomness in either engine's direct
    estimate is where each of the spp samples falls inside its pixel (uniform, a box filter):
    the shading at a point is deterministic. Where the radiance is smooth over the pixel,
    L(x) ≈ L(c) + ∇L·(x − c), so one sample's variance is |∇L|² Δ²/12 (Δ = one pixel, the
    gradient taken per pixel from the images) and the pixel mean's is |∇L|²/(12 spp); the
    difference of two independent renders has twice that. 6 σ of that difference, plus
    1e-5 of the image's maximum for float32 rounding in Mitsuba, bounds every smooth
    interior pixel (silhouettes and shadow edges break the linear model and are left out;
    the image means cover them)."""
    np.testing.assert_allclose(ours.mean((0, 1)), theirs.mean((0, 1)), rtol=0.005)
    gy, gx = np.gradient((ours + theirs) / 2, axis=(0, 1))
    sigma = np.sqrt(2 * (gx ** 2 + gy ** 2) / (12 * spp))
    mask = smooth_interior(ours, theirs)
    assert mask.mean() > 0.3
    tolerance = 6 * sigma + 1e-5 * theirs.max()
    assert np.all(np.abs(ours - theirs)[mask] <= tolerance[mask])


@pytest.mark.parametrize("name, params", [("ggx", {"alpha": 0.3}), ("lambert", {})])
def test_direct_equals_mitsuba_direct(mi, name, params):
    model = make_model(name, params)
    kw = dict(POINT, illumination="direct", ground=True, size=48)
    spp = 64
    ours = render(model, spp=spp, seed=1, **kw).values
    scene, camera = scene_and_camera(model, **kw)
    theirs, info = render_dict(lambda: scenes.sphere_scene(
        scene, camera, material_function(), mode="direct", spp=spp), spp=spp, seed=0)
    assert info["integrator"] == "direct"
    assert_equal_within_jitter(ours, theirs, spp)


def test_local_equals_mitsuba_direct_where_nothing_occludes(mi):
    """One sphere and no ground: nothing casts a shadow, so local = direct."""
    model = make_model("ggx", {"alpha": 0.3})
    kw = dict(POINT, illumination="local", ground=False, size=48)
    spp = 64
    ours = render(model, spp=spp, seed=1, **kw).values
    scene, camera = scene_and_camera(model, **kw)
    theirs, _ = render_dict(lambda: scenes.sphere_scene(
        scene, camera, material_function(), mode="direct", spp=spp), spp=spp, seed=0)
    assert_equal_within_jitter(ours, theirs, spp)


def test_spectral_mean_matches_rgb_for_grey_materials(mi):
    models = [make_model("lambert", {"albedo": 0.5}),
              make_model("ggx", {"alpha": 0.3, "fresnel": "schlick", "f0": 0.5})]
    scene, camera = scene_and_camera(models, **POINT, illumination="global", size=32)
    spectral, info = render_spheres(scene, camera, bands="380:780:10", spp=16)
    assert info["variant"].endswith("_spectral")
    rgb, info = render_spheres(scene, camera, spp=16)
    assert info["variant"].endswith("_rgb")
    np.testing.assert_allclose(spectral.mean((0, 1)), rgb.mean((0, 1)), rtol=0.03)


def test_written_xml_renders_what_the_dict_renders(mi, tmp_path):
    model = make_model("ggx", GGX)
    scene, camera = scene_and_camera([model, make_model("lambert", {"albedo": 0.6})],
                                     **POINT, illumination="global", size=24)
    d = scenes.sphere_scene(scene, camera, material_function(), spp=8)
    path = tmp_path / "scene.xml"
    path.write_text(scene_xml(d))
    values, _ = render_dict(lambda: d, spp=8, seed=3)
    loaded = mi.load_file(str(path))
    again = np.array(mi.render(loaded, spp=8, seed=3), dtype=np.float64)[..., :3]
    np.testing.assert_allclose(again.mean((0, 1)), values.mean((0, 1)), rtol=1e-4)


def test_near_mirror_has_no_non_finite_pixels_and_clamp_bounds(mi):
    mirror = make_model("ggx", dict(GGX, alpha=0.001))
    values, info = render_cornell(mirror, size=32, spp=16)
    assert np.isfinite(values).all() and info["non_finite_pixels"] >= 0
    assert values.max() > 0.5
    clamped, info = render_cornell(mirror, size=32, spp=16, clamp=0.5)
    assert np.isfinite(clamped).all() and clamped.max() <= 0.5 and info["clamp"] == 0.5


def test_cornell_evaluated_path_agrees_with_builtin(mi):
    """The same ggx through brdfkit's numpy eval/sample/pdf (evaluated loops), 64² at 64
    spp: the mean per channel within 2 % of the built-in's. While an evaluated brdfkit BSDF
    is alive every render in the process runs with symbolic loops off
    (``bsdf.EVALUATED``: Dr.Jit traces every live BSDF instance into its calls)."""
    size, spp = 64, 64
    theirs, _ = render_dict(cornell(ROUGHCONDUCTOR, size, spp), spp=spp, seed=0)
    ours_bsdf = bsdf(make_model("ggx", GGX))
    ours_bsdf.traced = False
    ours, info = render_dict(cornell(ours_bsdf, size, spp), spp=spp, seed=1)
    del ours_bsdf
    assert info["bsdfs"] == ["BrdfkitBSDF[ggx, evaluated]"] and not info["symbolic_loops"]
    np.testing.assert_allclose(ours.mean((0, 1)), theirs.mean((0, 1)), rtol=0.02)


def test_symbolic_loops_stay_off_while_an_evaluated_bsdf_lives(mi):
    """A built-in-only render after an evaluated brdfkit BSDF was made still runs (it
    failed with "remains dirty" when it was symbolic)."""
    held = bsdf(make_model("ggx", GGX))
    held.traced = False
    values, info = render_dict(cornell(ROUGHCONDUCTOR, 16, 4), spp=4)
    assert not info["symbolic_loops"] and np.isfinite(values).all()
    del held


def test_rgl_table_agrees_with_mitsuba_measured(mi, tmp_path):
    """An RGL .bsdf table (random positive tables in the RGL layout, as tests/measured
    writes them) read by brdfkit and rendered through the evaluated path, against
    Mitsuba's own ``measured`` plugin reading the same file, 64² at 128 spp: the mean per
    channel within 2 % (both are Monte Carlo estimates; their samplers differ: cosine
    here, the table's VNDF there)."""
    import gc
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parents[1] / "measured"))
    try:
        from test_rgl import material, write_tensor
    finally:
        sys.path.pop(0)
    from brdfkit.measured import read_table

    path = write_tensor(tmp_path / "random.bsdf", **material(seed=4, n=16))
    size, spp = 64, 128
    theirs, _ = render_dict(cornell({"type": "measured", "filename": str(path)}, size, spp),
                            spp=spp, seed=0)
    ours_bsdf = bsdf(read_table(path))
    ours, info = render_dict(cornell(ours_bsdf, size, spp), spp=spp, seed=1)
    del ours_bsdf
    gc.collect()
    assert info["bsdfs"][0].endswith("evaluated]")
    np.testing.assert_allclose(ours.mean((0, 1)), theirs.mean((0, 1)), rtol=0.02)
