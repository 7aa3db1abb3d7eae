"""What a fit varies, before it starts: the model's own restrictions, the table's isotropy
and the user's fixes, starts, bounds and ties.

:func:`prepare` returns a copy of the model whose ``params`` carry, for each parameter,
vary / bounds / tie (lmfit's semantics, :mod:`brdfkit.params`), and the notes that say
why, in this order (a later step overrides an earlier one):

1. **One diffuse term.** A sum never carries two. A Lambert beside a lobe whose own
   diffuse term is a Lambertian too (Blinn-Phong's kd) is redundant and dropped (its
   albedo fixed at 0). A pure diffuse model beside a lobe whose own term is another
   function (``lambertian_diffuse`` False: Ashikhmin-Shirley's coupled term), or an
   Oren-Nayar beside any lobe, is what the sum asks for: it is kept and the lobe's own
   term fixed at 0 (``lambert+ashikhmin-shirley`` is then Ngan et al.'s form of the
   model, whose lobe scale ``ks`` varies too: ``BRDFModel.published_free``). Of two
   lobes with diffuse terms the first keeps its own; two pure diffuse models are
   refused.
2. **Parameters the settings ignore** (a Fresnel input another Fresnel term reads,
   ``BRDFModel.unused_parameters``) are fixed: the data cannot determine them.
3. **Physical constraints** (``constrained``; by default where the model is physically
   based): a conductor Fresnel is one material's n + ik (``material``) or F0 per band
   (``BRDFModel.meaningful_fresnel``), never free n and k per band; the driver adds the
   directional-albedo constraint (:mod:`brdfkit.fitting.constraints`). A ``material``
   given to an unconstrained fit is used as well.
4. **Isotropy.** A table of an isotropic surface (:func:`brdfkit.measured.isotropy.
   isotropy`) is fitted with the model's ``isotropic_ties`` (α_y = α_x, n_v = n_u),
   unless ``anisotropic``.
5. **The user's options**: ``start`` {name: value}, ``bounds`` {name: (lo, hi)},
   ``fix`` {name: value} and ``ties`` {name: expression}; names may be bare in a sum or
   aliases (``alpha``), as ``-p`` takes them.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence

from brdfkit.errors import BRDFKitError
from brdfkit.measured.isotropy import isotropy
from brdfkit.params import resolve_expression


def components(model) -> list[tuple[str, object]]:
    """(prefix, model) of each term: ``("", model)`` for a model that is not a sum."""
    if hasattr(model, "components"):
        return [(f"{p}.", c) for p, c in zip(model.prefixes, model.components, strict=True)]
    return [("", model)]


def prepare(model, table=None, *, fix: Mapping | None = None, start: Mapping | None = None,
            bounds: Mapping | None = None, ties: Mapping | None = None,
            vary: Sequence[str] = (), anisotropic: bool = False,
            constrained: bool | None = None,
            material: str | None = None) -> tuple[object, list[str], bool]:
    """(model copy ready to fit, notes, constrained); see the module doc."""
    model = copy.deepcopy(model)
    params = model.params
    notes: list[str] = []
    constrained = model.family == "physically based" if constrained is None else constrained
    notes += _one_diffuse_term(model)
    if constrained or material:
        changes, reason = model.meaningful_fresnel(dict(params.items()), material)
        for name, value in changes.items():
            params[name] = value
            if not params.parameter(name).spec.categorical:
                params.parameter(name).vary = False
        if reason:
            notes.append(f"Fresnel: {reason}")
    unused = model.unused_parameters(dict(params.items()))
    for name in unused:
        params.parameter(name).vary = False
    if unused:
        notes.append(f"fixed (the chosen Fresnel term does not read them): {', '.join(unused)}")
    ties = dict(ties or {})
    if table is not None and model.isotropic_ties:
        iso, why = isotropy(table)
        if iso and not anisotropic:
            for name, expr in model.isotropic_ties.items():
                ties.setdefault(name, expr)
            notes.append("isotropic table (" + why + "): tied " + ", ".join(
                f"{a} = {b}" for a, b in model.isotropic_ties.items()))
    for name in vary:
        for target in _names(model, name):
            params.set(target, vary=True)
    for name, value in (start or {}).items():
        for target in _names(model, name):
            params.set(target, value=value)
    for name, (lo, hi) in (bounds or {}).items():
        for target in _names(model, name):
            params.set(target, min=lo, max=hi)
    for name, value in (fix or {}).items():
        for target in _names(model, name):
            params.set(target, value=value, vary=False, expr="")
    for name, expr in ties.items():
        full = resolve_expression(expr, model.canonical_name)
        for target in _names(model, name):
            params.set(target, expr=full)
    params.apply_ties()
    return model, notes, constrained


def options_for(model, options: Mapping | None) -> dict:
    """``options`` (fit() keywords) without the fixes, starts, bounds and ties that name
    parameters ``model`` does not have, and without a material where it has no conductor
    Fresnel: what a comparison of several models passes each one (an option may concern
    only some of them)."""
    out = dict(options or {})
    if out.get("material") and not model.meaningful_fresnel(dict(model.params.items()),
                                                            "Au")[0]:
        out.pop("material")
    for key in ("fix", "start", "bounds", "ties"):
        if out.get(key):
            out[key] = {name: v for name, v in out[key].items() if _known(model, name)}
    if out.get("vary"):
        out["vary"] = [name for name in out["vary"] if _known(model, name)]
    return out


def _known(model, name: str) -> bool:
    try:
        return all(n in model.params for n in _names(model, name))
    except BRDFKitError:  # ambiguous in a sum
        return False


def _names(model, name: str) -> list[str]:
    """The parameters that ``name`` (bare in a sum, or an alias) names."""
    return [model.canonical_name(t) for t in model.alias_targets(name)]


def _one_diffuse_term(model) -> list[str]:
    """Fix the redundant diffuse terms of a sum at 0 (module doc, step 1)."""
    carriers = [(p, c) for p, c in components(model) if c.diffuse_parameter]
    if len(carriers) < 2:
        return []
    pure = [(p, c) for p, c in carriers if c.diffuse_only]
    lobes = [(p, c) for p, c in carriers if not c.diffuse_only]
    if len(pure) > 1:
        raise BRDFKitError(f"{model.spec}: {' and '.join(c.name for _, c in pure)} are both "
                           "diffuse terms; a sum carries one: fit one of them")
    redundant = not pure or (pure[0][1].lambertian_diffuse
                             and lobes[0][1].lambertian_diffuse)
    keep = lobes[0] if redundant else pure[0]
    dropped = [pc for pc in carriers if pc != keep]
    for p, c in dropped:
        name = p + c.diffuse_parameter
        model.params[name] = 0.0
        model.params.parameter(name).vary = False
        if c.published_partner == keep[1].name:  # the published form: its scale varies
            for free in c.published_free:
                model.params.parameter(p + free).vary = True
    kept = f"{keep[0]}{keep[1].diffuse_parameter}"
    why = (f"{keep[1].name} has its own ({kept})" if redundant else
           f"{keep[1].name} ({kept}) in place of the lobe's own, another function")
    return [f"one diffuse term: {why}; dropped "
            + ", ".join(f"{p}{c.diffuse_parameter}" for p, c in dropped) + " (fixed at 0)"]
