"""The Mitsuba 3 scene file of a render (``--mitsuba-scene OUT.xml``).

Mitsuba 3.9's Python package reads XML (``mi.load_file``) but has no writer, so this
writes the subset of ``mi.load_dict`` dictionaries that :mod:`.scenes` and
:mod:`.scene_file` build, in the format of Mitsuba's scene-file documentation
(https://mitsuba.readthedocs.io, "File format"): one element per plugin, tagged by its
kind (the key it sits under, or the plugin's kind for a top-level entry, which keeps its
key as ``id``); numbers, strings, booleans, ``rgb`` values, points and vectors, and 4 × 4
transforms as ``<matrix>``. A brdfkit BSDF is ``<bsdf type="brdfkit">`` with its SOURCE
text and parameters as JSON: Mitsuba reads it once ``brdfkit.render.mitsuba.use()`` has
registered the plugin (the file's header says so); every other element is plain Mitsuba.
"""

from __future__ import annotations

import json
from xml.sax.saxutils import quoteattr

import numpy as np

from brdfkit.errors import BRDFKitError

KINDS = {
    "sensor": ("orthographic", "perspective"), "film": ("hdrfilm",),
    "sampler": ("independent", "stratified"), "rfilter": ("box", "gaussian", "tent"),
    "integrator": ("path", "volpath", "direct"),
    "shape": ("sphere", "rectangle", "cube", "obj", "ply", "disk"),
    "emitter": ("point", "directional", "constant", "area", "envmap"),
    "medium": ("homogeneous",), "phase": ("hg", "isotropic"), "texture": ("bitmap",),
}
KEYED = {"bsdf": "bsdf", "film": "film", "sampler": "sampler", "rfilter": "rfilter",
         "phase": "phase", "emitter": "emitter", "integrator": "integrator",
         "sensor": "sensor"}
POINTS = ("center", "position", "origin", "target")
HEADER = ("Written by brdfkit (brdfkit.render.mitsuba.xml). A <bsdf type=\"brdfkit\"> needs "
          "the brdfkit plugin: in Python, `import brdfkit.render.mitsuba as bm; mi = bm.use(); "
          "scene = mi.load_file(PATH)`; everything else is plain Mitsuba 3.")


def scene_xml(scene: dict, note: str = "") -> str:
    """The XML text of a scene dictionary (module doc)."""
    lines = ['<?xml version="1.0" encoding="utf-8"?>', f"<!-- {HEADER} -->"]
    if note:
        lines.append(f"<!-- {note.replace('--', '- -')} -->")
    lines.append('<scene version="3.0.0">')
    for key, value in scene.items():
        if key == "type":
            continue
        lines += _element(key, value, top=True, depth=1)
    lines.append("</scene>")
    return "\n".join(lines) + "\n"


def _kind(key: str, plugin: str) -> str:
    if key in KEYED:
        return KEYED[key]
    for kind, plugins in KINDS.items():
        if plugin in plugins:
            return kind
    if key in ("interior", "exterior"):
        return "medium"
    return "bsdf"


def _element(key, value, top=False, depth=1) -> list[str]:
    pad = "    " * depth
    name = f"name={quoteattr(key)}"
    if hasattr(value, "source_text"):  # a brdfkit BSDF
        if value.source_text is None:
            raise BRDFKitError(f"cannot write {value.brdf!r} into a scene file: name it by "
                               f"a model spec or a file")
        return [f'{pad}<bsdf type="brdfkit"{"" if top else " " + name}>',
                f'{pad}    <string name="source" value={quoteattr(value.source_text)}/>',
                f'{pad}    <string name="params" '
                f'value={quoteattr(json.dumps(value.source_params))}/>', f"{pad}</bsdf>"]
    if isinstance(value, dict):
        plugin = value.get("type")
        if plugin == "rgb":
            return [f"{pad}<rgb {name} value={quoteattr(_numbers(value['value']))}/>"]
        if plugin == "ref":
            return [f"{pad}<ref {'' if key.startswith('_') else name + ' '}"
                    f"id={quoteattr(value['id'])}/>"]
        if plugin is None:
            raise BRDFKitError(f"scene entry {key!r} has no plugin type")
        kind = _kind(key, plugin)
        attr = f"id={quoteattr(key)}" if top else (name if kind in ("texture",) else "")
        head = f"{pad}<{kind} type={quoteattr(plugin)}{' ' + attr if attr else ''}>"
        body = [x for k, v in value.items() if k != "type"
                for x in _element(k, v, depth=depth + 1)]
        return [head, *body, f"{pad}</{kind}>"]
    if hasattr(value, "matrix"):  # a ScalarTransform4f
        m = np.array(value.matrix, float).reshape(4, 4)
        return [f"{pad}<transform {name}>",
                f"{pad}    <matrix value={quoteattr(_numbers(m.reshape(-1)))}/>",
                f"{pad}</transform>"]
    if isinstance(value, bool):
        return [f"{pad}<boolean {name} value=\"{str(value).lower()}\"/>"]
    if isinstance(value, int):
        return [f"{pad}<integer {name} value=\"{value}\"/>"]
    if isinstance(value, float):
        return [f"{pad}<float {name} value=\"{value!r}\"/>"]
    if isinstance(value, str):
        return [f"{pad}<string {name} value={quoteattr(value)}/>"]
    if isinstance(value, list | tuple) and len(value) == 3:
        tag = "point" if key in POINTS else "vector"
        x, y, z = (float(v) for v in value)
        return [f'{pad}<{tag} {name} x="{x!r}" y="{y!r}" z="{z!r}"/>']
    raise BRDFKitError(f"cannot write scene entry {key!r} ({type(value).__name__}) as XML")


def _numbers(values) -> str:
    return ", ".join(repr(float(v)) for v in np.asarray(values, float).reshape(-1))
