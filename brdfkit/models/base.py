"""The model base class and the sum of models.

A model declares its parameters once (``parameter_specs``), its reference,
whether it is reciprocal and whether (and when) it conserves energy, and the
normalization its paper used against the one implemented. ``eval`` checks the
directions, resolves every spectral parameter onto the bands, and returns
f(wi, wo) in 1/sr with the spectral axis last, 0 at or below the horizon.
"""

from __future__ import annotations

import inspect
from collections.abc import Mapping
from typing import ClassVar

import numpy as np

from brdfkit.brdf import as_directions, precision
from brdfkit.errors import BRDFKitError
from brdfkit.geometry.mixture import mixture_sample
from brdfkit.geometry.quadrature import cosine_hemisphere, cosine_hemisphere_pdf
from brdfkit.models import kernels
from brdfkit.models.pieces import NotRepresentable
from brdfkit.params import Parameters, ParameterSpec
from brdfkit.spectral.bands import Bands
from brdfkit.spectral.quantity import Spectrum


class BRDFModel:
    """Base class of analytic BRDF models (see the module doc)."""

    name: ClassVar[str] = ""
    title: ClassVar[str] = ""
    reference: ClassVar[str] = ""
    """Author(s), year, title and venue of the model's paper."""
    doi: ClassVar[str] = ""
    """The paper's DOI, where it has one."""
    family: ClassVar[str] = "empirical"
    """``"physically based"`` (derived from a physical account of reflection: a Lambertian
    surface, V-cavities, microfacets) or ``"empirical"`` (designed to look right and fit)."""
    diffuse_partner: ClassVar[str | None] = None
    """The model a comparison adds to this one, for a specular lobe with no diffuse term of
    its own (``"lambert"``); None where the model stands alone."""
    has_diffuse: ClassVar[bool] = False
    """Whether the model has a diffuse term of its own (or is one)."""
    diffuse_parameter: ClassVar[str | None] = None
    """The parameter that scales the model's diffuse term (``kd``, ``rd``, ``albedo``)."""
    published_partner: ClassVar[str | None] = None
    """The diffuse model that published fits put beside this model in place of its own
    diffuse term, where that term is another function (Ngan et al.'s Lambertian beside
    Ashikhmin-Shirley's lobe): an atlas fits that form too. None elsewhere."""
    published_free: ClassVar[tuple[str, ...]] = ()
    """Parameters that the model's own form keeps fixed and its published form beside
    ``published_partner`` fits (Ngan et al.'s albedo B, Ashikhmin-Shirley's ``ks``):
    brdfkit.fitting.setup frees them in that sum."""
    lambertian_diffuse: ClassVar[bool] = True
    """Whether that diffuse term is a Lambertian (``kd/π``), so that the model and
    ``lambert`` + the model describe the same BRDFs; False for Oren-Nayar's, Burley's and
    Ashikhmin-Shirley's coupled term."""
    diffuse_only: ClassVar[bool] = False
    """Whether the model is a diffuse term and nothing else (Lambert, Oren-Nayar)."""
    isotropic_ties: ClassVar[dict[str, str]] = {}
    """Ties that make an anisotropic model isotropic (``{"alpha_v": "alpha_u"}``); a fit to
    an isotropic table applies them unless told the surface is anisotropic."""
    compared: ClassVar[bool] = True
    """Whether ``brdfkit compare`` fits it by default (a generic model whose published
    instances are registered models is not, nor one whose fit alone would take a good part
    of the main job's ten minutes: he-torrance)."""
    compared_sums: ClassVar[tuple[str, ...]] = ()
    """Further sums with this model that ``brdfkit compare`` fits by default, beside the
    model and its ``diffuse_partner`` sum (a retro lobe with a forward specular lobe)."""
    published_fits: ClassVar[dict] = {}
    """bbm model name -> ``build(diffuse, lobe, params, bbm_literal) -> BRDFModel``: how a
    published fit of that model (``brdfkit.fitting.published``) maps onto this one;
    ``diffuse`` and ``lobe`` are the fit's Lambertian and lobe albedos (RGB, MERL channel
    scales applied), ``params`` the fit's other values."""
    published_in_table_units: ClassVar[frozenset[str]] = frozenset()
    """The bbm model names of ``published_fits`` whose files already hold every albedo in a
    MERL table's units, the channel scales (1, 1.15, 1.66) included (Löw et al. 2012's and
    Bagher et al. 2012's fits; Ngan et al. 2005's exclude them)."""
    reciprocal: ClassVar[bool] = True
    energy_conserving: ClassVar[bool] = True
    energy_note: ClassVar[str] = ""
    normalization: ClassVar[str] = ""
    parameter_specs: ClassVar[tuple[ParameterSpec, ...]] = ()
    aliases: ClassVar[dict[str, tuple[str, ...]]] = {}
    """Names that set several parameters at once, e.g. ``alpha`` -> (alpha_u, alpha_v)."""
    compiled_eval: ClassVar[bool] = False
    """True where the model has ``_eval_compiled``, a compiled kernel
    (:mod:`brdfkit.models.kernels`) that accelerates its readable ``_eval``; set by the
    class itself (a subclass or mixin with its own ``_eval`` drops out of it). The kernel
    tests the directions for unit length in its own pass over them, zeroes f at or below
    the horizon and returns a new array of the full shape and the directions' precision,
    so that ``eval`` leaves those passes to it. ``BRDFKIT_KERNELS=0`` turns every kernel
    off (:func:`brdfkit.models.kernels.enabled`)."""

    def __init_subclass__(cls, **kwargs):
        """A class is compiled where its ``_eval_compiled`` is at least as derived as its
        ``_eval``: a subclass or mixin with its own ``_eval`` has not compiled that. A class
        that declares its own parameters or reference gets the numpydoc sections built from
        them appended to its docstring (:func:`_documented`), so each is written once."""
        super().__init_subclass__(**kwargs)
        cls.compiled_eval = (hasattr(cls, "_eval_compiled")
                             and cls._own("_eval_compiled") <= cls._own("_eval"))
        if "reference" in vars(cls):
            cls.__doc__ = _documented(cls)

    @classmethod
    def _own(cls, name: str) -> int:
        """How far up the MRO ``name`` is defined (0: in cls itself)."""
        return next(i for i, k in enumerate(cls.__mro__) if name in vars(k))

    def __init__(self, params: Mapping | None = None, **values):
        self.params = Parameters(self.specs(), aliases=self._alias_names)
        self.set(dict(params or {}, **values))

    def _alias_names(self, name: str) -> tuple[str, ...]:
        """The parameters ``name`` stands for (its alias targets, canonical)."""
        targets = tuple(self.canonical_name(t) for t in self.alias_targets(name))
        return () if targets == (name,) else targets

    def specs(self) -> list[ParameterSpec]:
        """This instance's parameter declarations (the class's, unless it builds them)."""
        return list(self.parameter_specs)

    def set(self, values: Mapping) -> BRDFModel:
        """Set parameter values by name (checked against the specs); returns self."""
        for name, value in values.items():
            for target in self.alias_targets(name):
                self.params[self.canonical_name(target)] = value
        return self

    def canonical_name(self, name: str) -> str:
        return name

    def alias_targets(self, name: str) -> tuple[str, ...]:
        """The parameter names that setting ``name`` sets (itself unless an alias)."""
        return self.aliases.get(name, (name,))

    # evaluation -------------------------------------------------------------
    def eval(self, wi, wo, bands: Bands | str = "rgb", params: Parameters | None = None):
        """f(wi, wo) in 1/sr, shape ``(..., len(bands))``, float32 for float32 directions
        (:func:`brdfkit.brdf.precision`), else float64; ``params`` overrides self.params."""
        dtype = precision(wi, wo)  # the numpy forms compute in float64, then cast
        compiled = self.compiled_eval and kernels.enabled()
        wi, wo = as_directions(wi, wo, dtype if compiled else np.float64, unit=not compiled)
        bands = Bands.parse(bands)
        values = self._resolve(dict((params if params is not None else self.params).items()),
                               bands)
        with np.errstate(all="ignore"):
            if compiled:
                return self._eval_compiled(wi, wo, bands, values)
            f = self._eval(wi, wo, bands, values)
        above = (wi[..., 2] > 0) & (wo[..., 2] > 0)
        return _zero_below(f, above, len(bands), (wi, wo), dtype)

    def _eval(self, wi, wo, bands: Bands, p: dict) -> np.ndarray:
        """f for directions above the horizon; ``p`` maps names to resolved values.

        Return a new array, never one the model keeps (the base zeroes it below
        the horizon in place), or a view such as ``np.broadcast_to(albedo / pi,
        shape)``, or anything that broadcasts to ``(..., len(bands))``.
        """
        raise NotImplementedError

    # A compiled model also defines ``_eval_compiled(wi, wo, bands, p)`` (see compiled_eval).

    def _resolve(self, raw: dict, bands: Bands) -> dict:
        """The values ``_eval`` gets: spectral ones resolved onto ``bands`` (a model that
        reads a spectral parameter differently, e.g. a material name as n + ik, overrides)."""
        return resolve_values(raw, bands)

    def resolved(self, bands: Bands | str = "rgb") -> dict:
        """The current parameter values as ``_eval`` (and :meth:`pair_formula`) get them,
        spectral ones on ``bands``."""
        return self._resolve(dict(self.params.items()), Bands.parse(bands))

    def pair_formula(self):
        """``f(ns, wi, wo, p)``: this model's f written against an array namespace
        (:mod:`brdfkit.terms.namespace`), for ``p`` = :meth:`resolved`, or None where the
        model has none (Mitsuba then calls :meth:`eval` through numpy)."""
        return None

    # sampling ---------------------------------------------------------------
    def sample(self, wo, u):
        """(wi, pdf) for uniform numbers ``u`` (..., 2): cosine-weighted unless a
        model samples its own lobe."""
        wi, pdf = cosine_hemisphere(u)
        return wi, pdf

    def pdf(self, wi, wo) -> np.ndarray:
        """The density (per solid angle) with which :meth:`sample` returns ``wi``."""
        return cosine_hemisphere_pdf(wi)

    # description ------------------------------------------------------------
    @property
    def spec(self) -> str:
        """The registry spec that rebuilds this model's structure."""
        return self.name

    def unused_parameters(self, values: Mapping) -> tuple[str, ...]:
        """The parameters that the settings in ``values`` ignore (a Fresnel input of another
        Fresnel term): a fit leaves them fixed, since the data cannot determine them."""
        return ()

    def meaningful_fresnel(self, values: Mapping, material=None) -> tuple[dict, str]:
        """({name: value}, reason) that make a fit's Fresnel term one a material could have
        (``material``: a material name whose n, k the fit uses); ({}, "") where the model
        has no conductor Fresnel to restrict. A name set to None is fixed at its value."""
        return {}, ""

    def export_pieces(self) -> list[dict]:
        """This model at its current parameters as renderer-neutral pieces
        (:mod:`brdfkit.models.pieces`), for ``brdfkit export``; raises
        :class:`~brdfkit.models.pieces.NotRepresentable`, saying why, where there is none."""
        raise NotRepresentable(f"{self.name} has no export mapping")

    def _rgb_values(self) -> dict:
        """The current parameter values resolved on RGB bands (for export mappings)."""
        try:
            return self._resolve(dict(self.params.items()), Bands.rgb())
        except BRDFKitError as e:
            raise NotRepresentable(f"cannot export {self.name}: {e}") from None

    def describe(self) -> dict:
        return {
            "name": self.name,
            "title": self.title,
            "reference": self.reference,
            "doi": self.doi,
            "family": self.family,
            "reciprocal": self.reciprocal,
            "energy_conserving": self.energy_conserving,
            "energy_note": self.energy_note,
            "normalization": self.normalization,
            "parameters": [s.describe() for s in self.specs()],
        }

    def __add__(self, other: BRDFModel) -> Sum:
        return Sum([*_terms(self), *_terms(other)])

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(f'{k}={v}' for k, v in self.params.items())})"


def _documented(cls) -> str:
    """The class docstring with numpydoc sections made from its declarations: Parameters
    (from ``parameter_specs``), the claims in Notes, and References (``reference``, ``doi``).
    A hand-written Notes section (the formulas, with the paper's equation numbers) stays
    first in Notes."""
    doc = inspect.cleandoc(cls.__doc__ or cls.title)
    head, sep, notes = doc.partition("\nNotes\n-----\n")
    params = ["Parameters", "----------"]
    for s in cls.parameter_specs or cls().specs():  # a model that builds its specs
        kind = ("{" + ", ".join(repr(c) for c in s.choices) + "}" if s.choices else
                "spectral" if s.spectral else "float")
        params += [f"{s.name} : {kind}, default {s.default!r}",
                   f"    {s.doc or s.name}" + (f" [{s.unit}]" if s.unit else "")
                   + ("" if s.choices else f"; bounds {s.bounds[0]:g} to {s.bounds[1]:g}")]
    claims = [f"Family: {cls.family}. Reciprocal: {'yes' if cls.reciprocal else 'no'}. "
              f"Energy conserving: {'yes' if cls.energy_conserving else 'no'}"
              + (f" ({cls.energy_note})" if cls.energy_note else "") + ".",
              "", f"Normalization: {cls.normalization}."]
    refs = [f".. [1] {cls.reference}" + (f", https://doi.org/{cls.doi}" if cls.doi else "")]
    return "\n".join([head.rstrip(), "", *params, "", "Notes", "-----",
                      *([notes.strip(), ""] if sep else []), *claims, "",
                      "References", "----------", *refs, ""])


def _zero_below(f, above: np.ndarray, nb: int, inputs=(), dtype=np.float64) -> np.ndarray:
    """``np.where(above[..., None], f, 0.0)`` of shape ``above.shape + (nb,)`` and
    ``dtype``, writing that array only once where f has that dtype.

    An array of ``dtype`` and the full shape that owns its memory is the model's new
    result (the ``_eval`` contract) and is zeroed in place unless it overlaps one
    of ``inputs``; a view or a smaller array of ``dtype`` that broadcasts is copied
    once, then zeroed; any other dtype goes through ``np.where`` and a cast.
    """
    shape = (*above.shape, nb)
    f = np.asarray(f)
    fits = f.ndim <= len(shape) and all(a in (1, b) for a, b in zip(f.shape[::-1], shape[::-1],
                                                                      strict=False))
    if f.dtype != dtype or not fits:
        return np.where(np.broadcast_to(above[..., None], shape), f, 0.0).astype(dtype,
                                                                                 copy=False)
    if (f.shape != shape or not (f.flags.writeable and f.flags.owndata)
            or any(np.may_share_memory(f, x) for x in inputs)):
        f = np.array(np.broadcast_to(f, shape))
    if not above.all():
        f[~above] = 0.0
    return f


def resolve_values(params: Mapping, bands: Bands) -> dict:
    """Parameter values with every spectral one resolved onto ``bands``."""
    return {name: (v.on(bands) if isinstance(v, Spectrum) else v) for name, v in params.items()}


def _terms(model: BRDFModel) -> list[BRDFModel]:
    return list(model.components) if isinstance(model, Sum) else [model]


class Sum(BRDFModel):
    """The sum of several lobes, f = Σ f_k, e.g. ``lambert+cook-torrance``.

    Parameters are named ``component.parameter`` (``lambert.albedo``); a name
    that only one component has may be given bare (``albedo``). A component
    that appears twice is numbered (``ward.1.alpha``, ``ward.2.alpha``).
    Reciprocal when every component is; energy conserving only under the
    condition that the components' albedos sum to at most 1, which the
    checks test numerically. A component's alias (``cook-torrance.alpha``, or
    bare ``alpha`` when one component has it) sets what it sets there.

    Sampling is a mixture: component k is picked with probability w_k, by
    remapping u[..., 0] onto its share of [0, 1), and samples with its own
    sampler; pdf = Σ w_k pdf_k. The weights are each component's albedo at
    normal incidence (RGB mean), estimated by Monte Carlo with its own sampler
    on a fixed 16 x 16 grid of uniform numbers, so a sharp lobe is estimated
    as well as a wide one; equal weights where every estimate is 0.
    """

    name = "sum"
    title = "Sum of lobes"

    def __init__(self, components, params: Mapping | None = None, **values):
        if len(components) < 2:
            raise BRDFKitError("a sum needs at least two models")
        self.components = list(components)
        names = [c.name for c in self.components]
        self.prefixes = [
            f"{n}.{names[:i].count(n) + 1}" if names.count(n) > 1 else n
            for i, n in enumerate(names)
        ]
        self.reciprocal = all(c.reciprocal for c in self.components)
        self.compiled_eval = type(self).compiled_eval and any(c.compiled_eval
                                                              for c in self.components)
        self.energy_conserving = all(c.energy_conserving for c in self.components)
        self.energy_note = "when the lobes' albedos sum to at most 1"
        self.family = ("physically based" if all(c.family == "physically based"
                                                 for c in self.components) else "empirical")
        self.has_diffuse = any(c.has_diffuse for c in self.components)
        self.isotropic_ties = {f"{prefix}.{a}": f"{prefix}.{b}"
                               for prefix, c in zip(self.prefixes, self.components, strict=True)
                               for a, b in c.isotropic_ties.items()}
        super().__init__()
        # start from each component's current values
        for prefix, c in zip(self.prefixes, self.components, strict=True):
            for pname, pvalue in c.params.items():
                self.params[f"{prefix}.{pname}"] = pvalue
        self.set(dict(params or {}, **values))

    def specs(self) -> list[ParameterSpec]:
        out = []
        for prefix, c in zip(self.prefixes, self.components, strict=True):
            for s in c.specs():
                out.append(ParameterSpec(**{**s.__dict__, "name": f"{prefix}.{s.name}"}))
        return out

    def canonical_name(self, name: str) -> str:
        if name in self.params:
            return name
        matches = [n for n in self.params if n.split(".")[-1] == name]
        if len(matches) == 1:
            return matches[0]
        if len(matches) > 1:
            raise BRDFKitError(f"parameter {name!r} is ambiguous in {self.spec}; use one of "
                               f"{', '.join(matches)}")
        return name  # Parameters raises the unknown-name error

    def alias_targets(self, name: str) -> tuple[str, ...]:
        if name in self.params:
            return (name,)
        prefix, _, bare = name.rpartition(".")
        hits = [(p, c) for p, c in zip(self.prefixes, self.components, strict=True)
                if (not prefix or p == prefix) and bare in c.aliases]
        if len(hits) > 1:
            raise BRDFKitError(f"parameter {name!r} is ambiguous in {self.spec}; use one of "
                               f"{', '.join(f'{p}.{bare}' for p, _ in hits)}")
        if hits:
            p, c = hits[0]
            return tuple(f"{p}.{t}" for t in c.aliases[bare])
        return (name,)

    @property
    def spec(self) -> str:
        return "+".join(c.spec for c in self.components)

    def split(self, p: Mapping) -> list[dict]:
        """Per-component value dicts from this sum's flat one."""
        out = []
        for prefix in self.prefixes:
            n = len(prefix) + 1
            out.append({k[n:]: v for k, v in p.items() if k.startswith(prefix + ".")})
        return out

    def _resolve(self, raw, bands):
        out = {}
        for prefix, c, part in zip(self.prefixes, self.components, self.split(raw), strict=True):
            out.update({f"{prefix}.{k}": v for k, v in c._resolve(part, bands).items()})
        return out

    def _eval(self, wi, wo, bands, p):
        return self._summed("_eval", wi, wo, bands, p)

    def _eval_compiled(self, wi, wo, bands, p):
        """The compiled components' kernels, plus the numpy form of the others (zeroed
        below the horizon, in the directions' precision: the kernel contract)."""
        above = None
        f = None
        for c, part in zip(self.components, self.split(p), strict=True):
            if c.compiled_eval:
                g = c._eval_compiled(wi, wo, bands, part)
            else:
                if above is None:
                    above = (wi[..., 2] > 0) & (wo[..., 2] > 0)
                g = _zero_below(c._eval(wi, wo, bands, part), above, len(bands), (wi, wo),
                                wi.dtype)
            f = g if f is None else np.add(f, g, out=f if f.shape == g.shape else None)
        return f

    def pair_formula(self):
        """The sum of the components' pair formulas, where every component has one."""
        forms = [c.pair_formula() for c in self.components]
        if any(f is None for f in forms):
            return None

        def summed(ns, wi, wo, p):
            parts = self.split(p)
            f = forms[0](ns, wi, wo, parts[0])
            for form, part in zip(forms[1:], parts[1:], strict=True):
                f = f + form(ns, wi, wo, part)
            return f

        return summed

    def _summed(self, method: str, wi, wo, bands, p):
        parts = self.split(p)
        f = getattr(self.components[0], method)(wi, wo, bands, parts[0])
        for c, part in zip(self.components[1:], parts[1:], strict=True):
            f = f + getattr(c, method)(wi, wo, bands, part)
        return f

    # sampling ---------------------------------------------------------------
    def _synced(self) -> list[BRDFModel]:
        """The components, their parameters set to this sum's current values."""
        for c, part in zip(self.components, self.split(self.params), strict=True):
            for k, v in part.items():
                c.params[k] = v
        return self.components

    def mixture_weights(self) -> np.ndarray:
        """w_k: each component's normal-incidence albedo estimate, normalized (class doc)."""
        g = (np.arange(16) + 0.5) / 16
        u = np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)
        wo = np.broadcast_to(np.array([0.0, 0.0, 1.0]), u.shape[:-1] + (3,))
        a = []
        for c in self._synced():
            wi, pdf = c.sample(wo, u)
            f = c.eval(np.where(pdf[..., None] > 0, wi, wo), wo, Bands.rgb()).mean(-1)
            with np.errstate(all="ignore"):
                est = np.where(pdf > 0, f * np.maximum(wi[..., 2], 0.0) / pdf, 0.0)
            a.append(float(np.mean(np.nan_to_num(est, posinf=0.0))))
        a = np.maximum(np.array(a), 0.0)
        return a / a.sum() if a.sum() > 0 else np.full(len(a), 1.0 / len(a))

    def sample(self, wo, u):
        w = self.mixture_weights()
        wi = mixture_sample(wo, u, w, [lambda v, x, c=c: c.sample(v, x)[0]
                                       for c in self.components])
        return wi, self._pdf(wi, wo, w)

    def pdf(self, wi, wo):
        return self._pdf(wi, wo, self.mixture_weights())

    def _pdf(self, wi, wo, w):
        return sum(wk * c.pdf(wi, wo) for wk, c in zip(w, self._synced(), strict=True))

    def export_pieces(self) -> list[dict]:
        return [piece for c in self._synced() for piece in c.export_pieces()]

    def unused_parameters(self, values):
        return tuple(f"{prefix}.{name}"
                     for prefix, c, part in zip(self.prefixes, self.components,
                                                self.split(values), strict=True)
                     for name in c.unused_parameters(part))

    def meaningful_fresnel(self, values, material=None):
        changes, reasons = {}, []
        for prefix, c, part in zip(self.prefixes, self.components, self.split(values),
                                   strict=True):
            part_changes, reason = c.meaningful_fresnel(part, material)
            changes.update({f"{prefix}.{k}": v for k, v in part_changes.items()})
            reasons += [f"{prefix}: {reason}"] if reason else []
        return changes, "; ".join(reasons)

    def describe(self) -> dict:
        d = super().describe()
        d["doi"] = "; ".join(c.doi for c in self.components if c.doi)
        d["title"] = " + ".join(c.title for c in self.components)
        d["reference"] = "; ".join(c.reference for c in self.components)
        d["components"] = [c.name for c in self.components]
        return d
