"""Determinism, shadows, the environment sampler, output files, SOURCEs and the CLI."""

import numpy as np
import pytest

from brdfkit.cli import main
from brdfkit.errors import BRDFKitError
from brdfkit.measured import MeasuredBRDF
from brdfkit.models import make_model
from brdfkit.render import (
    LatLongEnvironment,
    OrthographicCamera,
    Plane,
    Scene,
    Sphere,
    parse_light,
    render,
    render_scene,
    sky,
)
from brdfkit.render.environment import read_image


def test_deterministic_for_a_seed():
    args = dict(lights=["point:2,2,3:8"], env="sky", illumination="direct", size=12, spp=4)
    m = make_model("phong")
    a, b = render(m, seed=7, **args).values, render(m, seed=7, **args).values
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, render(m, seed=8, **args).values)


def test_direct_shadow_on_the_ground():
    """Light from dir (1, 0, 1): the ground point (−1.2, 0, −1) is behind the sphere
    (its ray toward the light passes 0.14 from the centre), (1.2, 0, −1) is lit."""
    rho = 0.5
    scene = Scene([Sphere((0, 0, 0), 1.0, make_model("lambert"))],
                  lights=[parse_light("dir:1,0,1:2")],
                  ground=Plane(-1.0, make_model("lambert", {"albedo": rho})))
    camera = OrthographicCamera(20, half_width=2.0)  # pixel centres at x = ±1.2 on row 10
    x = camera.pixel_xy()[:, 0].reshape(20, 20)[9]
    jl, jr = np.argmin(np.abs(x + 1.2)), np.argmin(np.abs(x - 1.2))
    lit = 2 * rho / np.pi * np.cos(np.pi / 4)
    direct = render_scene(scene, camera, illumination="direct").values[9, :, 0]
    assert direct[jl] == 0.0
    np.testing.assert_allclose(direct[jr], lit, rtol=1e-9)
    local = render_scene(scene, camera, illumination="local").values[9, :, 0]
    np.testing.assert_allclose(local[[jl, jr]], lit, rtol=1e-9)  # nothing occludes


def test_environment_sampler_matches_its_pdf_and_integral():
    env = sky(16)
    h, w = env.rgb.shape[:2]
    theta = np.pi * np.arange(h + 1) / h
    solid = (np.cos(theta[:-1]) - np.cos(theta[1:]))[:, None] * (2 * np.pi / w)
    exact = (env.rgb * solid[..., None]).sum((0, 1))  # ∫ L dω, texel by texel
    u = np.random.default_rng(0).random((400_000, 2))
    d, pdf = env.sample(u)
    est = env.radiance(d, __import__("brdfkit").Bands.rgb()) / pdf[:, None]
    se = est.std(0) / np.sqrt(len(u))
    assert np.all(np.abs(est.mean(0) - exact) < 5 * se + 1e-9)
    np.testing.assert_allclose(est.mean(0), exact, rtol=0.01)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0)
    np.testing.assert_allclose(env.pdf(d), pdf)


def test_bad_environment_image():
    with pytest.raises(BRDFKitError, match="H x W x 3"):
        LatLongEnvironment(np.ones((4, 4)))
    with pytest.raises(BRDFKitError, match="no such environment file"):
        render(make_model("lambert"), env="missing.exr", size=4)


def test_outputs(tmp_path):
    r = render(make_model("phong"), lights=["dir:0,1,1:2"], bands="400:700:10", size=10)
    r.save(tmp_path / "a.npy")
    np.testing.assert_array_equal(np.load(tmp_path / "a.npy"), r.values)
    assert np.load(tmp_path / "a.npy").shape == (10, 10, 31)
    r.save(tmp_path / "a.exr")
    np.testing.assert_allclose(read_image(tmp_path / "a.exr"), r.rgb, rtol=1e-6, atol=1e-7)
    r.save(tmp_path / "a.png")
    import imageio.v3 as iio

    png = iio.imread(tmp_path / "a.png")
    from brdfkit.spectral import encode_srgb

    assert png.shape == (10, 10, 3) and png.dtype == np.uint8
    np.testing.assert_array_equal(png, np.round(encode_srgb(r.rgb) * 255))
    (tmp_path / "keep.png").write_bytes(b"old")
    with pytest.raises(BRDFKitError, match="must end in .png, .exr, .npy"):
        r.save(tmp_path / "keep.jpg")
    assert (tmp_path / "keep.png").read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.exr", "a.npy", "a.png",
                                                          "keep.png"]


def test_measured_table_as_source():
    """A tabulated Lambert renders like the model (the renderer sees only eval)."""
    m = make_model("lambert", {"albedo": 0.6})
    table = MeasuredBRDF.sampled(m)
    a = render(table, lights=["dir:1,1,1:1"], size=12, ka=None).values
    b = render(m, lights=["dir:1,1,1:1"], size=12).values
    np.testing.assert_allclose(a, b, rtol=1e-3, atol=1e-6)


def test_sphere_grid_layout():
    brdfs = [make_model("lambert", {"albedo": a}) for a in (0.2, 0.5, 0.8)]
    r = render(brdfs, lights=["dir:0,0,1:1"], size=20, columns=3)
    h, w = r.values.shape[:2]
    assert h == 20 and w > 2.5 * h
    centres = r.values[h // 2, [w // 6, w // 2, 5 * w // 6], 0]
    assert np.all(np.diff(centres) > 0)


def test_cli_render(tmp_path, capsys):
    out = tmp_path / "s.npy"
    assert main(["render", "lambert", "-p", "albedo=0.8", "--light", "dir:0,0,1:1",
                 "--size", "8", "--out", str(out)]) == 0
    expected = render(make_model("lambert", {"albedo": 0.8}), lights=["dir:0,0,1:1"], size=8)
    np.testing.assert_array_equal(np.load(out), expected.values)
    capsys.readouterr()
    assert main(["render", "lambert", "--light", "dir:0,0:1", "--out",
                 str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "point:X,Y,Z:I or dir:X,Y,Z:I" in err
    assert main(["render", "lambert", "--attenuation", "2", "--out",
                 str(tmp_path / "x.png")]) == 2
    assert "C1,C2,C3" in capsys.readouterr().err
    assert not (tmp_path / "x.png").exists()


def test_environment_from_exr(tmp_path):
    """A lat-long EXR written by the renderer's writer and read back as an environment:
    the direction at a texel's centre sees that texel (row v: θ from +z; column u: φ)."""
    from brdfkit.geometry import spherical_to_cartesian
    from brdfkit.render.environment import load_environment
    from brdfkit.render.image import write_image
    from brdfkit.spectral import Bands

    img = np.random.default_rng(0).random((8, 16, 3))
    write_image(tmp_path / "env.exr", img, Bands.rgb())
    env = load_environment(str(tmp_path / "env.exr"))
    d = spherical_to_cartesian(np.pi * 2.5 / 8, 2 * np.pi * 5.5 / 16)[None]
    np.testing.assert_allclose(env.radiance(d, Bands.rgb())[0], img[2, 5], rtol=1e-6)
    (tmp_path / "env.hdr").write_bytes(b"#?RADIANCE\n")
    with pytest.raises(BRDFKitError, match="env.hdr: cannot read this image"):
        load_environment(str(tmp_path / "env.hdr"))
