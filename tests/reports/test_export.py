"""brdfkit export: every file states whether it is exact and its max relative error of
f cos θi, and that number is what an independent evaluation of the file finds.

- Mitsuba 3: the exported XML, loaded by Mitsuba (scalar_rgb) and evaluated pair by pair
  here, reproduces the stated error on the stated pairs; the exact mappings are within
  1e-4 (float32) on other pairs too.
- pbrt-v4 and glTF 2.0: this file parses the exported text and evaluates it with its own
  forms of pbrt-v4's ConductorBxDF (Trowbridge-Reitz D, height-correlated Smith G,
  FrComplex in complex arithmetic; src/pbrt/bxdfs.h, util/scattering.h), DiffuseBxDF and
  MixMaterial, and of glTF 2.0 Appendix B (its closed-form height-correlated visibility),
  written from those sources and not from brdfkit's.
- The error metric is computed here from its definition (brdfkit/reports/targets.py): max
  over pairs and channels of |Δg| / max(g_fit, 1 % of the fit's mean g on the uniform half).

The readable numpy forms of the models are used (BRDFKIT_KERNELS=0): no kernel compiles,
so the file runs in seconds.
"""

import json
import math
import re
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from brdfkit.cli import main
from brdfkit.fitting import FitResult
from brdfkit.models.pieces import exponent_to_alpha
from brdfkit.models.registry import make_model
from brdfkit.reports.export import export
from brdfkit.reports.targets import direction_pairs

GOLD = {"eta": (0.18, 0.42, 1.37), "k": (3.42, 2.35, 1.77)}


@pytest.fixture(autouse=True)
def _numpy_forms(monkeypatch):
    monkeypatch.setenv("BRDFKIT_KERNELS", "0")


def f32(x):
    return float(np.float32(x))


def as_fit(spec, params) -> FitResult:
    model = make_model(spec, params)
    return FitResult(spec, model.params.copy(), "ngan", 0.0, {}, [0.0] * 3, 0, 0, 0.0, [],
                     True, "test")


def relative_error(ref, got):
    """The stated metric, from its definition."""
    floor = 0.01 * ref[:len(ref) // 2].mean()
    return float(np.max(np.abs(got - ref) / np.maximum(ref, floor)))


def g_of(fit, wi, wo):
    return fit.eval(wi, wo, "rgb") * wi[:, 2:3]


def exported(tmp_path, capsys, case, to, name, *extra):
    """``brdfkit export FIT --to TO --out NAME --json [extra]`` of a case's (spec, params,
    exact): (the fit, the exit status, the printed JSON, the file)."""
    fit = as_fit(*case[:2])
    fit.save(tmp_path / "fit.json")
    out = tmp_path / name
    rc = main(["export", str(tmp_path / "fit.json"), "--to", to, "--out", str(out), "--json",
               *extra])
    return fit, rc, json.loads(capsys.readouterr().out), out


def header_error(text):
    return float(re.search(r"max relative error of f cos\(theta_i\): (\S+)", text).group(1))


# Mitsuba 3 ------------------------------------------------------------------------
MITSUBA = {
    # the user's case: a plastic fit whose ks ~ 6 was clipped to 1 (0.16-0.30x)
    "lambert+ggx ks 6": ("lambert+ggx", {
        "albedo": (f32(0.3), f32(0.2), f32(0.1)), "alpha": f32(0.15), "eta": f32(1.5),
        "k": 0.0, "ks": (f32(6.0), f32(5.5), f32(6.2))}, True),
    "ggx ks": ("ggx", {
        "alpha_u": f32(0.2), "alpha_v": f32(0.45), "eta": (f32(0.2), f32(0.9), f32(1.4)),
        "k": (f32(3.1), f32(2.5), f32(1.9)), "ks": (f32(0.9), f32(0.8), f32(0.7))}, True),
    "three terms": ("lambert+ggx+microfacet", {
        "albedo": (f32(0.3), f32(0.2), f32(0.1)), "ggx.alpha": f32(0.1), "ggx.ks": f32(2.0),
        "ggx.eta": f32(1.2), "ggx.k": f32(3.0), "microfacet.distribution": "beckmann",
        "microfacet.beckmann_g1": "walter2007", "microfacet.fresnel": "conductor",
        "microfacet.alpha": f32(0.4), "microfacet.eta": f32(1.5), "microfacet.k": 0.0,
        "microfacet.ks": f32(0.7)}, True),
    "cook-torrance": ("lambert+cook-torrance", {
        "albedo": f32(0.2), "m": f32(0.3), "eta": f32(1.5), "ks": f32(2.0)}, False),
    "ggx schlick": ("ggx", {
        "alpha": f32(0.25), "fresnel": "schlick", "f0": (f32(0.9), f32(0.6), f32(0.3))},
        False),
    "blinn-phong": ("blinn-phong", {"kd": f32(0.2), "ks": f32(0.3), "n": f32(98.0)}, False),
}


def mitsuba_eval(mi, bsdf, wi, wo):
    ctx, si = mi.BSDFContext(), mi.SurfaceInteraction3f()
    si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
    out = []
    for a, b in zip(wi, wo, strict=True):
        si.wi = mi.Vector3f(b)  # Mitsuba's wi is our viewer direction wo
        out.append(list(bsdf.eval(ctx, si, mi.Vector3f(a))))  # f cos θ of the light
    return np.array(out, dtype=np.float64)


def only_bsdf(mi, path):
    """The scene file's one top-level BSDF (referenced by id), loaded on its own."""
    bsdf = ET.parse(path).getroot().find("bsdf")
    attrs = " ".join(f'{k}="{v}"' for k, v in bsdf.attrib.items() if k != "id")
    return mi.load_string(f'<bsdf version="3.0.0" {attrs}>'
                          + "".join(ET.tostring(c, encoding="unicode") for c in bsdf) + "</bsdf>")


def fresh_pairs(n, seed):
    """Other pairs: uniform, and half of them near the mirror direction (the lobes)."""
    rng = np.random.default_rng(seed)
    z = rng.uniform(0.05, 1.0, (2, n))
    phi = rng.uniform(0, 2 * np.pi, (2, n))
    d = np.stack([np.sqrt(1 - z * z) * np.cos(phi), np.sqrt(1 - z * z) * np.sin(phi), z], -1)
    wi, wo = d[0], d[1]
    wi[: n // 2] = wo[: n // 2] * np.array([-1.0, -1.0, 1.0]) + 0.05 * wi[: n // 2]
    wi[:, 2] = np.maximum(wi[:, 2], 0.05)
    wi = wi / np.linalg.norm(wi, axis=-1, keepdims=True)
    return (w.astype(np.float32).astype(np.float64) for w in (wi, wo))


@pytest.mark.parametrize("case", MITSUBA)
def test_mitsuba_file_agrees_to_its_stated_error(case, tmp_path, capsys):
    mi = pytest.importorskip("mitsuba")
    exact = MITSUBA[case][2]
    fit, rc, said, out = exported(tmp_path, capsys, MITSUBA[case], "mitsuba", "m.xml",
                                  "--approximate")
    assert rc == 0 and said["out"] == str(out) and said["exact"] is exact
    text = out.read_text()
    assert f"exact: {'yes' if exact else 'no'}" in text and "Mitsuba 3." in text
    assert header_error(text) == pytest.approx(said["max_rel_error"], rel=5e-3)
    mi.set_variant("scalar_rgb")
    mi.load_string(text)  # the whole scene file loads
    bsdf = only_bsdf(mi, out)
    wi, wo = direction_pairs(fit)
    mine = relative_error(g_of(fit, wi, wo), mitsuba_eval(mi, bsdf, wi, wo))
    assert mine == pytest.approx(said["max_rel_error"], rel=1e-3, abs=1e-6)
    if exact:
        assert said["max_rel_error"] < 1e-4
        wi, wo = fresh_pairs(400, 5)
        ref = g_of(fit, wi, wo)
        got = mitsuba_eval(mi, bsdf, wi, wo)
        assert np.max(np.abs(got - ref) / np.maximum(ref, 1e-6 * ref.max())) < 1e-4
    else:
        assert said["max_rel_error"] > 1e-3


def test_mitsuba_keeps_a_large_ks_whole():
    pytest.importorskip("mitsuba")
    spec, params, _ = MITSUBA["lambert+ggx ks 6"]
    root = ET.fromstring(export(as_fit(spec, params), "mitsuba").text)
    blend = root.find("bsdf")
    w = float(blend.find("float").get("value"))
    diffuse, lobe = blend.findall("bsdf")
    albedo = [float(v) for v in diffuse.find("rgb").get("value").split(",")]
    ks = lobe.find("texture[@name='specular_reflectance']")
    assert ks.get("type") == "srgb" and ks.find("boolean").get("value") == "true"
    ks = [float(v) for v in ks.find("rgb").get("value").split(",")]
    # blendbsdf is (1 - w) a + w b: the sum, ks whole
    assert np.allclose(np.multiply(ks, w), params["ks"], rtol=1e-7)
    assert np.allclose(np.multiply(albedo, 1 - w), params["albedo"], rtol=1e-7)


def test_mitsuba_grey_ks_above_one_is_exact_in_spectral_variants_too(tmp_path):
    mi = pytest.importorskip("mitsuba")
    fit = as_fit("lambert+ggx", {"albedo": f32(0.3), "alpha": f32(0.2), "eta": f32(1.5),
                                 "k": 0.0, "ks": f32(6.0)})
    done = export(fit, "mitsuba")
    assert done.exact and "<rgb" not in done.text and "<texture" not in done.text  # floats
    (tmp_path / "m.xml").write_text(done.text)
    mi.set_variant("scalar_spectral")
    bsdf = only_bsdf(mi, tmp_path / "m.xml")
    wi, wo = fresh_pairs(100, 7)
    ctx, si = mi.BSDFContext(), mi.SurfaceInteraction3f()
    si.sh_frame = mi.Frame3f(mi.Vector3f(0, 0, 1))
    si.wavelengths = mi.Spectrum([450.0, 520.0, 600.0, 680.0])
    got = []
    for a, b in zip(wi, wo, strict=True):
        si.wi = mi.Vector3f(b)
        got.append(list(bsdf.eval(ctx, si, mi.Vector3f(a))))
    ref = g_of(fit, wi, wo)[:, :1]  # grey: every channel and wavelength alike
    assert np.max(np.abs(np.array(got) - ref) / ref) < 1e-4


@pytest.mark.parametrize("case", ["lambert+ggx ks 6", "three terms", "cook-torrance",
                                  "ggx schlick"])
def test_without_mitsuba_the_same_error_by_brdfkits_forms(case, monkeypatch):
    pytest.importorskip("mitsuba")
    spec, params, _ = MITSUBA[case]
    fit = as_fit(spec, params)
    by_mitsuba = export(fit, "mitsuba")
    monkeypatch.setitem(sys.modules, "mitsuba", None)  # import mitsuba raises ImportError
    alone = export(fit, "mitsuba")
    assert "not importable" in alone.measured_with and "not importable" in alone.text
    assert alone.exact == by_mitsuba.exact
    assert alone.max_rel_error == pytest.approx(by_mitsuba.max_rel_error, rel=1e-3, abs=1e-4)


def test_mitsuba_dict_json(tmp_path, capsys):
    mi = pytest.importorskip("mitsuba")
    fit, rc, said, out = exported(tmp_path, capsys, MITSUBA["ggx ks"], "mitsuba", "m.json")
    doc = json.loads(out.read_text())
    assert rc == 0 and doc["brdfkit"]["exact"] and doc["brdfkit"]["max_rel_error"] < 1e-4
    assert doc["brdfkit"]["max_rel_error"] == said["max_rel_error"]
    mi.set_variant("scalar_rgb")
    wi, wo = direction_pairs(fit)
    got = mitsuba_eval(mi, mi.load_dict(doc["bsdf"]), wi[:50], wo[:50])
    assert np.allclose(got, g_of(fit, wi[:50], wo[:50]), rtol=1e-4)


# pbrt-v4 --------------------------------------------------------------------------
def parse_pbrt(text):
    """{name: {parameter: value}} of the MakeNamedMaterial blocks, and the NamedMaterial."""
    materials, name, root = {}, None, None
    for line in text.splitlines():
        if line.startswith("MakeNamedMaterial"):
            name = line.split('"')[1]
            materials[name] = {}
        elif line.startswith("NamedMaterial"):
            root = line.split('"')[1]
        elif line.startswith("    "):
            kind, key = line.split('"')[1].split()
            words = line.split('" ', 1)[1].strip().strip("[]").split()
            materials[name][key] = ([w.strip('"') for w in words] if kind == "string"
                                    else words == ["true"] if kind == "bool"
                                    else np.array(words, dtype=float))
    return materials, root


def fr_complex(cos_i, eta):
    """pbrt-v4 FrComplex(cosθi, η) in complex arithmetic."""
    sin2_i = 1 - cos_i ** 2
    cos_t = np.sqrt(1 - sin2_i / eta ** 2 + 0j)
    r_parl = (eta * cos_i - cos_t) / (eta * cos_i + cos_t)
    r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t)
    return (np.abs(r_parl) ** 2 + np.abs(r_perp) ** 2) / 2


def tr_lambda(w, ax, ay):
    """Trowbridge-Reitz Λ(w) of pbrt-v4's TrowbridgeReitzDistribution."""
    cos2 = w[:, 2] ** 2
    tan2 = (1 - cos2) / cos2
    sin2 = np.maximum(1 - cos2, 1e-300)
    alpha2 = (w[:, 0] ** 2 * ax ** 2 + w[:, 1] ** 2 * ay ** 2) / sin2
    return (np.sqrt(1 + alpha2 * tan2) - 1) / 2


def pbrt_f(materials, name, wi, wo):
    m = materials[name]
    kind = m["type"][0]
    if kind == "mix":
        a, b = m["materials"]
        amount = m["amount"][0]
        return ((1 - amount) * pbrt_f(materials, a, wi, wo)
                + amount * pbrt_f(materials, b, wi, wo))
    if kind == "diffuse":
        return np.broadcast_to(np.clip(m["reflectance"], 0, 1) / np.pi, (len(wi), 3))
    assert kind == "conductor" and m["remaproughness"] is False
    ax, ay = m["uroughness"][0], m["vroughness"][0]
    wm = (wi + wo) / np.linalg.norm(wi + wo, axis=-1, keepdims=True)
    cos2 = wm[:, 2] ** 2
    tan2 = (1 - cos2) / cos2
    sin2 = np.maximum(1 - cos2, 1e-300)
    e = tan2 * (wm[:, 0] ** 2 / ax ** 2 + wm[:, 1] ** 2 / ay ** 2) / sin2
    d = 1 / (np.pi * ax * ay * cos2 ** 2 * (1 + e) ** 2)
    g = 1 / (1 + tr_lambda(wo, ax, ay) + tr_lambda(wi, ax, ay))
    cos_d = np.abs(np.sum(wo * wm, -1))
    f = fr_complex(cos_d[:, None], m["eta"] + 1j * m["k"])
    return f * (d * g / (4 * wi[:, 2] * wo[:, 2]))[:, None]


PBRT = {
    # the user's case: a gold fit was a black coateddiffuse
    "gold lambert+ggx": ("lambert+ggx", {"albedo": (0.02, 0.015, 0.01), "alpha": 0.2,
                                         "masking": "smith-correlated", **GOLD}, False),
    "gold ggx": ("ggx", {"alpha_u": 0.15, "alpha_v": 0.3, "masking": "smith-correlated",
                         **GOLD}, True),
    # a plain ggx keeps its (grey) ks: a mix with black, exact
    "ggx ks 0.5": ("ggx", {"alpha": 0.3, "masking": "smith-correlated", "ks": 0.5, **GOLD},
                   True),
    "ggx schlick": ("ggx", {"alpha": 0.25, "fresnel": "schlick", "masking": "smith-correlated",
                            "f0": (0.9, 0.6, 0.3)}, False),
    "three terms": ("lambert+ggx+cook-torrance", {
        "albedo": 0.2, "ggx.alpha": 0.1, "ggx.ks": 0.6, "ggx.masking": "smith-correlated",
        "cook-torrance.m": 0.4, "cook-torrance.ks": 0.3}, False),
}


@pytest.mark.parametrize("case", PBRT)
def test_pbrt_file_agrees_to_its_stated_error(case, tmp_path, capsys):
    exact = PBRT[case][2]
    fit, rc, said, out = exported(tmp_path, capsys, PBRT[case], "pbrt", "m.pbrt",
                                  "--approximate")
    text = out.read_text()
    assert rc == 0 and said["exact"] is exact and "coateddiffuse" not in text
    assert header_error(text) == pytest.approx(said["max_rel_error"], rel=5e-3)
    materials, root = parse_pbrt(text)
    assert root == "brdfkit" and any(m["type"] == ["conductor"] for m in materials.values())
    wi, wo = direction_pairs(fit)
    got = pbrt_f(materials, root, wi, wo) * wi[:, 2:3]
    mine = relative_error(g_of(fit, wi, wo), got)
    assert mine == pytest.approx(said["max_rel_error"], rel=1e-4, abs=1e-7)
    assert (said["max_rel_error"] < 1e-7) is exact


def test_pbrt_gold_is_a_conductor_within_the_limit(tmp_path, capsys):
    _, rc, said, out = exported(tmp_path, capsys, PBRT["gold lambert+ggx"], "pbrt",
                                "gold.pbrt")
    assert rc == 0 and said["max_rel_error"] < 0.05  # written without --approximate
    materials, _ = parse_pbrt(out.read_text())
    conductor = next(m for m in materials.values() if m["type"] == ["conductor"])
    assert conductor["eta"][0] < conductor["eta"][2]  # gold: red reflects most


# glTF 2.0 -------------------------------------------------------------------------
def gltf_f(pbr, wi, wo):
    """glTF 2.0 Appendix B: mix(dielectric_brdf, metal_brdf, metallic)."""
    base = np.asarray(pbr["baseColorFactor"][:3])
    metallic, a = pbr["metallicFactor"], pbr["roughnessFactor"] ** 2
    h = (wi + wo) / np.linalg.norm(wi + wo, axis=-1, keepdims=True)
    nl, nv, nh = wi[:, 2], wo[:, 2], h[:, 2]
    vh = np.abs(np.sum(wo * h, -1))
    d = a * a * (nh > 0) / (np.pi * (nh * nh * (a * a - 1) + 1) ** 2)
    vis = 1 / (2 * (nv * np.sqrt(a * a + (1 - a * a) * nl * nl)
                    + nl * np.sqrt(a * a + (1 - a * a) * nv * nv)))
    specular = (vis * d)[:, None]
    fw = ((1 - vh) ** 5)[:, None]
    fr = 0.04 + (1 - 0.04) * fw
    dielectric = base / np.pi * (1 - fr) + specular * fr
    metal = specular * (base + (1 - base) * fw)
    return (1 - metallic) * dielectric + metallic * metal


GLTF = {
    "gold lambert+ggx": PBRT["gold lambert+ggx"][:2] + (False,),
    "schlick": ("ggx", {"alpha": 0.25, "fresnel": "schlick", "masking": "smith-correlated",
                        "f0": (0.9, 0.6, 0.3)}, True),
    "plastic": ("lambert+ggx", {"albedo": (0.5, 0.1, 0.1), "alpha": 0.16}, False),
    "three terms": PBRT["three terms"][:2] + (False,),
}


@pytest.mark.parametrize("case", GLTF)
def test_gltf_file_agrees_to_its_stated_error(case, tmp_path, capsys):
    exact = GLTF[case][2]
    fit, rc, said, out = exported(tmp_path, capsys, GLTF[case], "gltf", "m.gltf",
                                  "--approximate")
    doc = json.loads(out.read_text())
    material = doc["materials"][0]
    assert rc == 0 and doc["asset"]["version"] == "2.0" and said["exact"] is exact
    assert material["extras"]["brdfkit"]["max_rel_error"] == said["max_rel_error"]
    wi, wo = direction_pairs(fit)
    got = gltf_f(material["pbrMetallicRoughness"], wi, wo) * wi[:, 2:3]
    mine = relative_error(g_of(fit, wi, wo), got)
    assert mine == pytest.approx(said["max_rel_error"], rel=1e-6, abs=1e-9)


def test_gltf_conductor():
    fit = as_fit("ggx", {"alpha_u": 0.09, "alpha_v": 0.25, "eta": (0.2, 0.9, 1.4),
                         "k": (3.1, 2.5, 1.9), "ks": 1.0})
    m = json.loads(export(fit, "gltf").text)["materials"][0]["pbrMetallicRoughness"]
    assert m["roughnessFactor"] ** 2 == pytest.approx(math.sqrt(0.09 * 0.25))  # alpha = r²
    assert m["metallicFactor"] == 1.0
    n = np.array([0.2, 0.9, 1.4]) + 1j * np.array([3.1, 2.5, 1.9])
    f0 = np.abs((n - 1) / (n + 1)) ** 2  # normal-incidence Fresnel from the complex index
    assert m["baseColorFactor"][:3] == pytest.approx(f0.tolist())


def test_gltf_gold_is_mostly_metal():
    spec, params, _ = GLTF["gold lambert+ggx"]
    m = json.loads(export(as_fit(spec, params), "gltf").text)["materials"][0]
    assert m["pbrMetallicRoughness"]["metallicFactor"] > 0.9


# the command ----------------------------------------------------------------------
def test_refused_above_five_percent_writes_nothing(tmp_path, capsys):
    fit = as_fit("blinn-phong", {"kd": 0.2, "ks": 0.3, "n": 98.0})
    fit.save(tmp_path / "fit.json")
    out = tmp_path / "m.gltf"
    out.write_text("mine")
    assert main(["export", str(tmp_path / "fit.json"), "--to", "gltf", "--out", str(out)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and len(captured.err.strip().splitlines()) == 1
    assert "--approximate" in captured.err and "max relative error" in captured.err
    assert out.read_text() == "mine" and sorted(p.name for p in tmp_path.iterdir()) == [
        "fit.json", "m.gltf"]
    assert main(["export", str(tmp_path / "fit.json"), "--to", "gltf", "--out", str(out),
                 "--approximate"]) == 0
    assert "written:" in capsys.readouterr().out and json.loads(out.read_text())["materials"]


def test_json_without_out_carries_the_material(tmp_path, capsys):
    fit = as_fit("ggx", {"alpha": 0.3, "masking": "smith-correlated", **GOLD})
    fit.save(tmp_path / "fit.json")
    assert main(["export", str(tmp_path / "fit.json"), "--to", "pbrt", "--json"]) == 0
    said = json.loads(capsys.readouterr().out)
    assert said["out"] is None and said["exact"] is True and said["max_rel_error"] < 1e-12
    assert said["text"].endswith('NamedMaterial "brdfkit"\n')
    assert main(["export", str(tmp_path / "fit.json"), "--to", "pbrt"]) == 0
    assert capsys.readouterr().out == said["text"]


def test_export_bad_input(tmp_path, capsys):
    (tmp_path / "x.json").write_text("{}")
    assert main(["export", str(tmp_path / "x.json"), "--to", "pbrt"]) == 2
    assert 'not a brdfkit fit result' in capsys.readouterr().err
    assert main(["export", str(tmp_path / "x.json"), "--to", "povray"]) == 2
    assert "invalid choice: 'povray'" in capsys.readouterr().err


# pieces ---------------------------------------------------------------------------
def test_blinn_phong_alpha_matches_the_peak_of_beckmann():
    # Blinn-Phong's normalized D = (n+2)/(2π) cos^n θh and Beckmann's D(0) = 1/(π α²) agree at
    # θh = 0 exactly when α = sqrt(2/(n+2)) (Walter et al. 2007, eq. 32)
    for n in (1.0, 20.0, 500.0):
        a = exponent_to_alpha(n)
        assert 1 / (math.pi * a * a) == pytest.approx((n + 2) / (2 * math.pi), rel=1e-12)
    diffuse, spec = make_model("blinn-phong", {"kd": 0.2, "ks": 0.3, "n": 98.0}).export_pieces()
    assert spec["alpha_u"] == pytest.approx(math.sqrt(2 / 100)) and not spec["exact"]
    assert diffuse["albedo"] == pytest.approx([0.2] * 3)  # kd/π: albedo kd


def test_phong_kd_has_no_pi():
    diffuse, _ = make_model("phong", {"kd": 0.1, "ks": 0.2, "n": 10.0}).export_pieces()
    assert diffuse["albedo"] == pytest.approx([0.1 * math.pi] * 3)  # f_d = kd: albedo π kd


def test_lobe_pieces_keep_their_fresnel_and_scale():
    (schlick,) = make_model("ggx", {"fresnel": "schlick", "f0": (0.9, 0.6, 0.3),
                                    "ks": 6.0}).export_pieces()
    assert schlick["fresnel"] == "schlick" and schlick["exact"]
    assert schlick["f0"] == pytest.approx([0.9, 0.6, 0.3]) and schlick["scale"] == [6.0] * 3
    (dielectric,) = make_model("microfacet", {"fresnel": "dielectric", "eta": 1.5}
                               ).export_pieces()
    # reflection: the Fresnel equations of a real index are the k = 0 conductor's
    assert dielectric["fresnel"] == "conductor" and dielectric["k"] == [0.0] * 3
