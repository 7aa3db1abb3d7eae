"""A fitted material for other renderers: Mitsuba 3, pbrt-v4, glTF 2.0.

``export(fit, to) -> Export`` (``to``: "mitsuba" XML, "mitsuba-dict" JSON, "pbrt",
"gltf"): the text, whether the mapping is exact, and the maximum relative error of
f cos θi between the target's evaluation of the written material and the fit, measured
as :mod:`brdfkit.reports.targets` defines it (10^4 seeded direction pairs, relative error
with a floor at 1 % of the fit's mean). Every file states both in its header: an XML
comment, pbrt comments, glTF ``materials[0].extras.brdfkit``, and the ``brdfkit`` entry
of the Mitsuba JSON ``{"bsdf": <mi.load_dict dictionary>, "brdfkit": {...}}``.

Each model maps itself onto renderer-neutral pieces (``BRDFModel.export_pieces``,
:mod:`brdfkit.models.pieces`: a diffuse term, a microfacet lobe with its Fresnel and its
spectral scale ks); a piece says whether it is the model's f exactly. This module maps
pieces onto the targets; the file is exact where every piece is and the target evaluates
each one as it is.

Sums (Mitsuba and pbrt). The diffuse pieces add into one (exact). The terms become a chain
of two-way mixtures f = (1 − w) f_a + w f_b (Mitsuba ``blendbsdf``, pbrt-v4 ``mix``) in
which term i carries weight w_i in all (Σ w_i = 1) and its reflectance (albedo, or ks)
divided by w_i, so that the chain is the sum, exactly. Mitsuba: w_i in proportion to each
term's albedo estimate (a diffuse albedo's peak, a lobe's mirror albedo max over RGB of
∫ ks F(c) 2c dc), which is also how blendbsdf samples. pbrt-v4: w_i is the term's peak
factor (the largest channel of its albedo or ks), so that a diffuse reflectance peaks at
1 and a lobe's ks / w_i at 1 (a grey ks is then exact), with a black diffuse term taking
the rest; where the factors add past 1, in proportion. A term that reflects nothing is
left out.

Mitsuba 3 (plugin reference, https://mitsuba.readthedocs.io: ``diffuse``,
``roughconductor``, ``blendbsdf``, the ``srgb`` spectrum). A lobe is ``roughconductor``:
exact for ggx, and for beckmann with Walter 2007's rational Λ (Mitsuba's), under the
separable Smith masking, with a conductor F (``eta``, ``k`` per RGB channel) or F = 1
(``material none``); its ks (over its mix weight) is ``specular_reflectance``, a diffuse
albedo is ``reflectance``. Other masking, Beckmann's exact Λ and Schlick's F (as the
conductor closest to its curve, :func:`conductor_fit`) are approximate. Values (found by experiment
with Mitsuba 3.9.1): a grey one is a ``float`` (a uniform spectrum, exact in every variant,
reflectances above 1 included); else ``rgb``, exact in the RGB variants (scalar_rgb,
llvm_ad_rgb) and upsampled by the spectral ones (which turn an ``rgb`` eta 1.5, k 0 into
F = 0). An ``rgb`` reflectance above 1 is refused in every variant
(``SRGBReflectanceSpectrum``: "must be in the range [0, 1]"), so it is an ``srgb``
texture with ``unbounded`` true: exact in the RGB variants, clipped to 1 in the spectral
ones.

pbrt-v4 (src/pbrt/materials.h, materials.cpp, scene.cpp). A lobe is ``conductor``
(Trowbridge-Reitz D, height-correlated Smith G, ``FrComplex`` F; ``remaproughness``
false, so u/vroughness are the alphas): exact for a ggx, smith-correlated conductor lobe of
scale 1. pbrt's conductor has no scale, so any other F × ks (Schlick's, F = 1, a
conductor with ks ≠ 1 or over a mix weight) becomes the conductor whose Fresnel curve is
closest to it (:func:`conductor_fit`; pbrt's own ``reflectance`` parameter, the conductor
η = 1, k = 2√r/√(1 − r) of F(0°) = r, is one of its starts); Beckmann becomes
Trowbridge-Reitz of the same alpha (pbrt-v4 has no Beckmann), other masking the correlated
one: approximate. ``diffuse`` reflectance is clamped to [0, 1] by pbrt (a clipped one is
approximate). Each node is a ``MakeNamedMaterial`` (a sum: nested ``mix``); the material
is ``NamedMaterial "brdfkit"``, for the world block.

glTF 2.0 metallic-roughness (Specification, section 3.9.2 and Appendix B). One GGX lobe
with height-correlated Smith G and Schlick F; roughness = √alpha (alpha = roughness²),
anisotropy averaged: alpha = √(alpha_u alpha_v). From the diffuse albedo A (the diffuse
pieces' sum) and the strongest lobe's normal-incidence reflectance S = ks F(0°), a
metallic factor m gives the baseColor solving (1 − m)(1 − 0.04) base = A and (1 − m) 0.04 +
m base = S per channel in least squares (clipped to [0, 1]); m is 1 without a diffuse
term, 0 without a lobe, else the one of least mean relative error on the measurement's
pairs (a grid of 21, then a bounded scalar search beside its best; the max is a poor
objective, held up at grazing pairs where the masking differs whatever m is). Weaker lobes
are left out. Exact only for one isotropic ggx, smith-correlated Schlick lobe of ks = 1
(m = 1, baseColor = F0).

The XML is written with :mod:`xml.etree.ElementTree`.
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares, minimize_scalar

from brdfkit.errors import BRDFKitError
from brdfkit.models.pieces import rgb
from brdfkit.reports import targets
from brdfkit.terms import fresnel
from brdfkit.terms.distribution import GGX, Beckmann

FORMATS = ("mitsuba", "mitsuba-dict", "pbrt", "gltf")
REFUSE_ABOVE = 0.05
"""The largest max relative error that ``brdfkit export`` writes without --approximate."""
COS_GRID = np.linspace(0.0, 1.0, 65)
"""cos θd nodes on which Fresnel curves are matched (:func:`conductor_fit`) and averaged."""
BSDF_PLUGINS = ("diffuse", "roughconductor", "blendbsdf")
METALLIC_STEPS = 20
"""The grid of glTF metallic factors searched first (module doc)."""


@dataclass(frozen=True)
class Export:
    """An exported material and what its header states."""

    text: str
    exact: bool
    max_rel_error: float
    p99_rel_error: float
    measured_with: str
    notes: tuple[str, ...]


def export(fit, to: str) -> Export:
    """The fit in format ``to`` (see FORMATS), measured against the fit."""
    if to not in WRITERS:
        raise BRDFKitError(f"unknown export format {to!r}; known: {', '.join(FORMATS)}")
    pieces = fit.model.export_pieces()
    wi, wo = targets.direction_pairs(fit)
    reference = fit.eval(wi, wo, "rgb") * wi[:, 2:3]

    def error(values) -> np.ndarray:
        return targets.relative_errors(reference, values)

    return WRITERS[to](fit, pieces, wi, wo, error)


# pieces ---------------------------------------------------------------------------
def fresnel_curve(piece: dict, c) -> np.ndarray:
    """F(c) of a lobe piece at cos θd = c, shape (len(c), 3)."""
    c = np.asarray(c, dtype=np.float64)
    if piece["fresnel"] == "conductor":
        return fresnel.conductor(c, np.asarray(piece["eta"]), np.asarray(piece["k"]))
    if piece["fresnel"] == "schlick":
        return fresnel.schlick(c, np.asarray(piece["f0"]))
    return np.ones((len(c), 3))


def _mirror_albedo(piece: dict) -> float:
    """A term's albedo estimate: a diffuse albedo's peak, a lobe's max over RGB of
    ∫ ks F(c) 2c dc (a mirror's albedo)."""
    if piece["kind"] == "diffuse":
        return max(piece["albedo"])
    mirror = np.trapezoid(fresnel_curve(piece, COS_GRID) * 2 * COS_GRID[:, None], COS_GRID,
                          axis=0)
    return float(np.max(np.asarray(piece["scale"]) * mirror))


def _peak_factor(piece: dict) -> float:
    """A term's peak reflectance factor: a diffuse albedo's or a lobe's ks's largest channel."""
    return max(piece["albedo"] if piece["kind"] == "diffuse" else piece["scale"])


def _normal_reflectance(piece: dict) -> np.ndarray:
    """ks F(0°) of a lobe piece, per channel."""
    return np.asarray(piece["scale"]) * fresnel_curve(piece, [1.0])[0]


def conductor_fit(target: np.ndarray) -> tuple[list[float], list[float], float]:
    """(η, k per channel, the worst relative difference) of the conductor whose Fresnel
    reflectance is closest to ``target`` (COS_GRID × 3), in least squares of the relative
    difference (below 1 % of the channel's peak, relative to that), from two starts: pbrt's
    η = 1, k = 2√r/√(1 − r) and the dielectric η = (1 + √r)/(1 − √r), k = 0, with r the
    target at normal incidence (kept in [1e-4, 0.9999]). A black channel is η = 1, k = 0."""
    eta, k, worst = [], [], 0.0
    for t in np.asarray(target).T:
        if t.max() <= 0:
            eta.append(1.0)
            k.append(0.0)
            continue
        scale = np.maximum(t, 0.01 * t.max())

        def residual(x, t=t, scale=scale):
            return (fresnel.conductor(COS_GRID, x[0], x[1]) - t) / scale

        r = float(np.clip(t[-1], 1e-4, 0.9999))
        starts = ((1.0, 2 * math.sqrt(r) / math.sqrt(1 - r)),
                  (min((1 + math.sqrt(r)) / (1 - math.sqrt(r)), 50.0), 1e-6))
        best = min((least_squares(residual, x0, bounds=([1e-3, 0.0], [50.0, 1e4]))
                    for x0 in starts), key=lambda found: found.cost)
        eta.append(float(best.x[0]))
        k.append(float(best.x[1]))
        worst = max(worst, float(np.max(np.abs(best.fun))))
    return eta, k, worst


BLACK = {"type": "diffuse", "albedo": [0.0, 0.0, 0.0]}


def _weighted(pieces, weight, absorb: bool) -> list[tuple[dict, float]]:
    """The terms of a mixture chain with their weights (module doc: Sums): ``weight(term)``
    in proportion, or, with ``absorb`` while they add to less than 1, as they are, a black
    diffuse term taking the rest."""
    diffuse = [p for p in pieces if p["kind"] == "diffuse"]
    terms = ([{"kind": "diffuse", "albedo": rgb(np.sum([p["albedo"] for p in diffuse], 0))}]
             if diffuse else []) + [p for p in pieces if p["kind"] == "lobe"]
    kept = [(p, w) for p in terms if (w := weight(p)) > 0]
    total = sum(w for _, w in kept)
    if absorb and total < 1:
        return kept + [({"kind": "black"}, 1 - total)]
    return [(p, w / total) for p, w in kept] or [({"kind": "black"}, 1.0)]


def _tree(pieces, leaf, weight, absorb: bool = False) -> tuple[dict, list[str]]:
    """The material tree of the pieces (targets module doc) with ``leaf(term, weight) ->
    (node, notes)`` making each leaf (a black term is a black diffuse one), and the notes
    of what the leaves approximate."""
    leaves, notes = [], []
    for p, w in _weighted(pieces, weight, absorb):
        node, said = (BLACK, []) if p["kind"] == "black" else leaf(p, w)
        leaves.append((node, w))
        notes += said
    return _chain(leaves), notes


def _chain(leaves) -> dict:
    """Nested two-way mixtures whose leaf i carries weight w_i in all."""
    (node, w), rest = leaves[0], leaves[1:]
    if not rest:
        return node
    others = sum(v for _, v in rest)
    return {"type": "mix", "weight": others / (w + others), "a": node,
            "b": _chain([(n, v / others) for n, v in rest])}


def _summary(fit, exact: bool, errors: np.ndarray, measured_with: str, notes) -> dict:
    return {"fit": fit.model_spec, "loss": fit.loss, "loss_value": fit.loss_value,
            "exact": exact, "max_rel_error": float(np.max(errors)),
            "p99_rel_error": float(np.quantile(errors, 0.99)),
            "error": targets.ERROR_DEFINITION, "measured_with": measured_with,
            "notes": list(notes)}


def _export(text: str, summary: dict) -> Export:
    return Export(text, summary["exact"], summary["max_rel_error"], summary["p99_rel_error"],
                  summary["measured_with"], tuple(summary["notes"]))


def _header(summary: dict) -> list[str]:
    return [f"brdfkit fit of {summary['fit']} (loss {summary['loss']} = "
            f"{summary['loss_value']:.6g})",
            f"exact: {'yes' if summary['exact'] else 'no'}; max relative error of "
            f"f cos(theta_i): {summary['max_rel_error']:.3g} (99 % of the pairs within "
            f"{summary['p99_rel_error']:.3g})",
            f"error: {summary['error']}", f"measured with: {summary['measured_with']}",
            *summary["notes"]]


def _verdict(pieces, approximations: list[str]) -> tuple[bool, list[str]]:
    """Whether the file is exact (every piece is, and the target approximates none), and
    the header's notes: each piece's, then the target's approximations."""
    exact = all(p["exact"] for p in pieces) and not approximations
    return exact, [f"{p['kind']}: {p['note']}" for p in pieces] + approximations


# Mitsuba 3 ------------------------------------------------------------------------
def _mitsuba_leaf(p: dict, w: float) -> tuple[dict, list[str]]:
    if p["kind"] == "diffuse":
        return {"type": "diffuse", "albedo": rgb(np.asarray(p["albedo"]) / w)}, []
    notes = []
    beckmann = p["distribution"] == Beckmann.name
    if beckmann and p["beckmann_g1"] != "walter2007":
        notes.append("Beckmann's exact (erf) Lambda as Mitsuba's rational fit (Walter 2007)")
    if p["masking"] != "smith":
        notes.append(f"{p['masking']} masking as Mitsuba's separable Smith")
    eta, k = p["eta"], p["k"]
    if p["fresnel"] == "schlick":
        eta, k, worst = conductor_fit(fresnel_curve(p, COS_GRID))
        notes.append(f"Schlick F0 {_numbers(p['f0'], 4)} as the conductor closest to its "
                     f"curve (worst |dF|/F {worst:.2g})")
    return {"type": "lobe", "distribution": p["distribution"], "masking": "smith",
            "beckmann_g1": "walter2007" if beckmann else "exact", "alpha_u": p["alpha_u"],
            "alpha_v": p["alpha_v"], "eta": eta, "k": k,
            "ks": rgb(np.asarray(p["scale"]) / w)}, notes


def _spectrum(v: list[float], reflectance: bool = True):
    """An RGB value as Mitsuba takes it (module doc): a grey one as a float (a uniform
    spectrum), else rgb, or for a reflectance above 1 an unbounded srgb."""
    if min(v) == max(v):
        return v[0]
    if max(v) <= 1 or not reflectance:
        return {"type": "rgb", "value": v}
    return {"type": "srgb", "color": v, "unbounded": True}


def _mitsuba_bsdf(node: dict) -> dict:
    """The ``mi.load_dict`` form of a material tree."""
    if node["type"] == "mix":
        return {"type": "blendbsdf", "weight": node["weight"], "a": _mitsuba_bsdf(node["a"]),
                "b": _mitsuba_bsdf(node["b"])}
    if node["type"] == "diffuse":
        return {"type": "diffuse", "reflectance": _spectrum(node["albedo"])}
    d = {"type": "roughconductor", "distribution": node["distribution"],
         "alpha_u": node["alpha_u"], "alpha_v": node["alpha_v"],
         "specular_reflectance": _spectrum(node["ks"])}
    if node["eta"] is None:
        d["material"] = "none"
    else:
        d["eta"], d["k"] = (_spectrum(node[key], reflectance=False) for key in ("eta", "k"))
    return d


def _numbers(v, digits: int = 9) -> str:
    return ", ".join(f"{x:.{digits}g}" for x in v)


def _element(d: dict, parent: ET.Element, name: str | None = None) -> ET.Element:
    """The XML of a ``load_dict`` entry under ``parent``: ``<bsdf>`` (nested ones in
    order), ``<texture name=...>``, and ``<rgb>``, ``<boolean>``, ``<string>``, ``<float>``
    properties."""
    texture = d["type"] not in BSDF_PLUGINS
    el = ET.SubElement(parent, "texture" if texture else "bsdf",
                       {"type": d["type"], **({"name": name} if texture else {})})
    for key, v in d.items():
        if key == "type":
            continue
        if isinstance(v, dict) and v["type"] == "rgb":
            ET.SubElement(el, "rgb", name=key, value=_numbers(v["value"]))
        elif isinstance(v, dict):
            _element(v, el, key)
        elif isinstance(v, list):
            ET.SubElement(el, "rgb", name=key, value=_numbers(v))
        elif isinstance(v, bool):
            ET.SubElement(el, "boolean", name=key, value=str(v).lower())
        elif isinstance(v, str):
            ET.SubElement(el, "string", name=key, value=v)
        else:
            ET.SubElement(el, "float", name=key, value=f"{float(v):.9g}")
    return el


def _mitsuba_values(load, tree, wi, wo) -> tuple[np.ndarray, str]:
    """f cos θi of the written BSDF by Mitsuba 3, or by brdfkit's forms of its plugins
    where Mitsuba is not importable; and which of the two it was."""
    try:
        import mitsuba
    except ImportError:
        return targets.tree_values(tree, wi, wo), (
            "brdfkit's forms of Mitsuba's diffuse, roughconductor and blendbsdf "
            "(brdfkit/reports/targets.py; Mitsuba 3 is not importable here)")
    return (targets.mitsuba_values(load, wi, wo),
            f"Mitsuba {mitsuba.__version__} scalar_rgb, on the BSDF of this file")


def _mitsuba(fit, pieces, wi, wo, error, as_dict: bool = False) -> Export:
    tree, notes = _tree(pieces, _mitsuba_leaf, _mirror_albedo)
    exact, notes = _verdict(pieces, notes)
    notes.append("measured in an RGB variant; a spectral variant upsamples the rgb values "
                 "(and clips the unbounded srgb ones to 1); float values are exact there too")
    bsdf = _mitsuba_bsdf(tree)
    if as_dict:
        values, measured_with = _mitsuba_values(lambda mi: mi.load_dict(bsdf), tree, wi, wo)
        summary = _summary(fit, exact, error(values), measured_with, notes)
        return _export(json.dumps({"bsdf": bsdf, "brdfkit": summary}, indent=1) + "\n",
                       summary)
    scene = ET.Element("scene", version="3.0.0")
    _element(bsdf, scene).set("id", "material")
    alone = ET.fromstring(ET.tostring(scene)).find("bsdf")  # the file's BSDF, on its own
    del alone.attrib["id"]
    alone.set("version", "3.0.0")
    xml = ET.tostring(alone, encoding="unicode")
    values, measured_with = _mitsuba_values(lambda mi: mi.load_string(xml), tree, wi, wo)
    summary = _summary(fit, exact, error(values), measured_with, notes)
    text = "\n".join(f"     {n}" for n in _header(summary)).replace("--", "- -")
    scene.insert(0, ET.Comment(f"\n{text}\n  "))
    ET.indent(scene)
    return _export(ET.tostring(scene, encoding="unicode") + "\n", summary)


# pbrt-v4 --------------------------------------------------------------------------
def _pbrt_leaf(p: dict, w: float) -> tuple[dict, list[str]]:
    if p["kind"] == "diffuse":
        albedo = np.asarray(p["albedo"]) / w
        notes = (["a diffuse reflectance above 1 clipped to 1 (pbrt-v4 clamps it to [0, 1])"]
                 if albedo.max() > 1 + 1e-12 else [])
        return {"type": "diffuse", "albedo": rgb(np.clip(albedo, 0, 1))}, notes
    notes = []
    if p["distribution"] != GGX.name:
        notes.append(f"{p['distribution']} lobe as pbrt-v4's Trowbridge-Reitz of the same "
                     "alpha (pbrt-v4 has no Beckmann)")
    if p["masking"] != "smith-correlated":
        notes.append(f"{p['masking']} masking as pbrt-v4's height-correlated Smith")
    scale = np.asarray(p["scale"]) / w
    eta, k = p["eta"], p["k"]
    if p["fresnel"] != "conductor" or np.max(np.abs(scale - 1)) > 1e-12:
        eta, k, worst = conductor_fit(scale * fresnel_curve(p, COS_GRID))
        notes.append(f"{p['fresnel']} Fresnel x {_numbers(scale, 4)} as the conductor closest "
                     f"to it (pbrt-v4's conductor has no scale; worst |dF|/F {worst:.2g})")
    return {"type": "lobe", "distribution": GGX.name, "masking": "smith-correlated",
            "beckmann_g1": "exact", "alpha_u": p["alpha_u"], "alpha_v": p["alpha_v"],
            "eta": eta, "k": k, "ks": [1.0, 1.0, 1.0]}, notes


def _pbrtrgb(v) -> str:
    return "[ " + " ".join(f"{x:.9g}" for x in v) + " ]"


def _pbrt_materials(tree: dict) -> str:
    """``MakeNamedMaterial`` blocks of a material tree, its root named "brdfkit"."""
    blocks = []

    def emit(node, name):
        if node["type"] == "mix":
            a, b = emit(node["a"], f"{name}.a"), emit(node["b"], f"{name}.b")
            params = ['"string type" [ "mix" ]', f'"string materials" [ "{a}" "{b}" ]',
                      f'"float amount" [ {node["weight"]:.9g} ]']
        elif node["type"] == "diffuse":
            params = ['"string type" [ "diffuse" ]',
                      f'"rgb reflectance" {_pbrtrgb(node["albedo"])}']
        else:
            params = ['"string type" [ "conductor" ]', f'"rgb eta" {_pbrtrgb(node["eta"])}',
                      f'"rgb k" {_pbrtrgb(node["k"])}',
                      f'"float uroughness" [ {node["alpha_u"]:.9g} ]',
                      f'"float vroughness" [ {node["alpha_v"]:.9g} ]',
                      '"bool remaproughness" false']
        blocks.append(f'MakeNamedMaterial "{name}"\n' + "".join(f"    {p}\n" for p in params))
        return name

    emit(tree, "brdfkit")
    return "".join(blocks) + 'NamedMaterial "brdfkit"\n'


def _pbrt(fit, pieces, wi, wo, error) -> Export:
    tree, notes = _tree(pieces, _pbrt_leaf, _peak_factor, absorb=True)
    exact, notes = _verdict(pieces, notes)
    notes += [
        "pbrt-v4 upsamples these RGB values to spectra; the error is per RGB channel",
        'for the world block; the material is NamedMaterial "brdfkit"']
    measured_with = ("brdfkit's forms of pbrt-v4's conductor, diffuse and mix "
                     "(brdfkit/reports/targets.py)")
    summary = _summary(fit, exact, error(targets.tree_values(tree, wi, wo)), measured_with,
                       notes)
    head = "".join(f"# {n}\n" for n in _header(summary))
    return _export(head + _pbrt_materials(tree), summary)


# glTF 2.0 -------------------------------------------------------------------------
def _gltf_lobe_notes(lobe: dict) -> list[str]:
    notes = []
    if lobe["distribution"] != GGX.name:
        notes.append(f"{lobe['distribution']} lobe as glTF's GGX of the same alpha")
    if lobe["masking"] != "smith-correlated":
        notes.append(f"{lobe['masking']} masking as glTF's height-correlated Smith")
    if lobe["alpha_u"] != lobe["alpha_v"]:
        notes.append("anisotropic alpha averaged: sqrt(alpha_u alpha_v)")
    if lobe["fresnel"] != "schlick" or any(s != 1 for s in lobe["scale"]):
        notes.append(f"ks x {lobe['fresnel']} Fresnel as Schlick's with F0 = ks F(0 deg)")
    if max(_normal_reflectance(lobe)) > 1:
        notes.append("a baseColor above 1 clipped to 1")
    return notes


def _gltf(fit, pieces, wi, wo, error) -> Export:
    diffuse = [p for p in pieces if p["kind"] == "diffuse"]
    lobes = sorted((p for p in pieces if p["kind"] == "lobe"), key=_mirror_albedo,
                   reverse=True)
    albedo = np.sum([p["albedo"] for p in diffuse], 0) if diffuse else np.zeros(3)
    notes = []
    if diffuse:
        notes.append("diffuse term as glTF's dielectric base: (1 - F) baseColor/pi under its "
                     "fixed F0 = 0.04 layer")
    if len(lobes) > 1:
        notes.append(f"{len(lobes) - 1} weaker lobe(s) left out (glTF 2.0 has one)")
    if lobes:
        lobe = lobes[0]
        alpha, specular = math.sqrt(lobe["alpha_u"] * lobe["alpha_v"]), _normal_reflectance(lobe)
        notes += _gltf_lobe_notes(lobe)
    else:
        alpha, specular = 1.0, np.zeros(3)
        notes.append("no lobe: roughness 1 (glTF always has its specular layer)")
    roughness = min(1.0, math.sqrt(alpha))

    def material(m: float) -> dict:
        d = (1 - m) * (1 - targets.GLTF_DIELECTRIC_F0)
        base = (d * albedo + m * (specular - targets.GLTF_DIELECTRIC_F0 * (1 - m))) \
            / (d * d + m * m)
        return {"baseColorFactor": [*rgb(np.clip(base, 0, 1)), 1.0], "metallicFactor": m,
                "roughnessFactor": roughness}

    def mean_error(m: float) -> float:
        return float(np.mean(error(targets.gltf_values(material(m), wi, wo))))

    if not lobes or not albedo.any():
        metallic = 0.0 if not lobes else 1.0
    else:  # the grid's best, then a bounded search around it
        grid = np.linspace(0.0, 1.0, METALLIC_STEPS + 1)
        best = min(grid, key=mean_error)
        found = minimize_scalar(mean_error, method="bounded", options={"xatol": 1e-4},
                                bounds=(max(best - grid[1], 0.0), min(best + grid[1], 1.0)))
        metallic = min((float(best), float(found.x)), key=mean_error)
    exact, notes = _verdict(pieces, notes)
    measured_with = "brdfkit's form of glTF 2.0 Appendix B (brdfkit/reports/targets.py)"
    summary = _summary(fit, exact, error(targets.gltf_values(material(metallic), wi, wo)),
                       measured_with, notes)
    doc = {"asset": {"version": "2.0", "generator": "brdfkit export"},
           "materials": [{"name": fit.model_spec, "pbrMetallicRoughness": material(metallic),
                          "extras": {"brdfkit": {**summary, "alpha": alpha}}}]}
    return _export(json.dumps(doc, indent=1) + "\n", summary)


WRITERS = {"mitsuba": _mitsuba,
           "mitsuba-dict": lambda *args: _mitsuba(*args, as_dict=True),
           "pbrt": _pbrt, "gltf": _gltf}
