"""``brdfkit render`` through Mitsuba: the triptych, the scenes, the scene file, errors."""

import json
import subprocess
import sys

import pytest

pytest.importorskip("mitsuba")


def run(*args, cwd):
    code = "import sys; from brdfkit.cli import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.run([sys.executable, "-c", code, "render", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=300)


def test_triptych_and_scene_file(tmp_path):
    r = run("lambert", "ggx", "--illumination", "local,direct,global", "--size", "24",
            "--spp", "4", "--attenuation", "inverse-square", "--light", "point:2,2,4:30",
            "--out", "t.png", "--mitsuba-scene", "t.xml", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["illumination"] == ["local", "direct", "global"]
    assert [x["engine"] for x in out["renders"]][:2] == ["brdfkit", "brdfkit"]
    assert out["renders"][2]["engine"].startswith("Mitsuba")
    assert all(x["non_finite_pixels"] == 0 for x in out["renders"])
    from PIL import Image

    assert "brdfkit" in Image.open(tmp_path / "t.png").info.get("Description", "")
    xml = (tmp_path / "t.xml").read_text()
    assert '<bsdf type="brdfkit"' in xml and '<integrator type="path"' in xml

    from brdfkit.render.mitsuba import variant
    from brdfkit.render.mitsuba.bsdf import plugin

    mi = variant.use()
    plugin(mi.variant())
    scene = mi.load_file(str(tmp_path / "t.xml"))
    assert len(scene.shapes()) == 3  # two spheres and the ground


def test_cornell_with_fog_and_clamp(tmp_path):
    r = run("ggx", "--scene", "cornell", "--size", "24", "--spp", "4", "--fog", "0.5:0.9:0.3",
            "--clamp", "0.8", "--out", "c.exr", "--json", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    info = json.loads(r.stdout)["renders"][0]
    assert info["integrator"] == "volpath" and info["clamp"] == 0.8


@pytest.mark.parametrize(("args", "message"), [
    (["--illumination", "glob"], "--illumination takes"),
    (["--scene", "cornell", "--illumination", "local"], "local illumination"),
    (["--scene", "nothing.toml"], "does not exist"),
    (["--illumination", "global", "--fog", "-1"], "--fog is SIGMA_T"),
    (["--fog", "0.5"], "participating medium"),
    (["--illumination", "global", "--ambient", "0.2"], "ambient term"),
    (["--illumination", "global", "--light", "point:1,1,3:4"], "inverse-square"),
    (["--mitsuba-scene", "x.txt"], ".xml"),
])
def test_bad_input_is_one_line(tmp_path, args, message):
    r = run("ggx", *args, "--size", "8", "--out", "o.png", cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert message in r.stderr and "Traceback" not in r.stderr
    assert not (tmp_path / "o.png").exists()


@pytest.mark.heavy  # two Mitsuba processes, 12 s: CI time; pytest -m heavy runs it
def test_scalar_variant_fallback(tmp_path):
    """BRDFKIT_MITSUBA_VARIANT=scalar (what a machine without LLVM gets): a traced and an
    evaluated brdfkit BSDF render, one ray at a time, to the llvm variant's mean within
    Monte Carlo noise."""
    import os

    means = {}
    for forced in ("scalar", "llvm"):
        code = ("import sys, json; from brdfkit.render import render; "
                "from brdfkit.models import make_model; "
                "r = render([make_model('lambert+ggx'), make_model('ward')], "
                "illumination='global', size=12, spp=16, seed=3); "
                "print(json.dumps([r.info['variant'], r.values.mean().item()]))")
        env = dict(os.environ, BRDFKIT_MITSUBA_VARIANT=forced)
        run_ = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                              text=True, timeout=300, cwd=tmp_path)
        if forced == "llvm" and run_.returncode != 0:
            pytest.skip("no LLVM for Mitsuba's llvm variants")
        assert run_.returncode == 0, run_.stderr
        variant, mean = json.loads(run_.stdout.strip().splitlines()[-1])
        assert variant == {"scalar": "scalar_rgb", "llvm": "llvm_ad_rgb"}[forced]
        means[forced] = mean
    assert means["scalar"] == pytest.approx(means["llvm"], rel=0.05)
