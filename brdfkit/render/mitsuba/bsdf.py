"""Any brdfkit SOURCE as a Mitsuba 3 BSDF: the ``brdfkit`` plugin.

``bsdf(brdf)`` returns a Mitsuba BSDF object for anything that keeps the BRDF protocol (a
model, a sum, a fit result, a measured table); ``{"type": "brdfkit", "source": SPEC,
"params": JSON}`` in a scene dictionary or file loads one by its SOURCE text (the plugin
is registered by :func:`register`, which :func:`brdfkit.render.mitsuba.use` calls).

Mitsuba's conventions (``BSDF.eval(ctx, si, wo)``): ``si.wi`` is the direction toward the
viewer (our wo), the argument the direction toward the light (our wi), both in the local
shading frame, and the result is f · cos θ of the light direction. Mitsuba's shading
frame gives the tangent (for a sphere, its ∂p/∂u), so an anisotropic lobe follows it.

Two paths, stated by :attr:`traced` and in every render's metadata:

- **traced**: where the model has a pair formula (``pair_formula``: lambert, the
  microfacet family, Ashikhmin-Shirley, and sums of these), f is that formula read
  against Dr.Jit (:data:`DRJIT`, with the term formulas of :mod:`brdfkit.terms` rebound
  by :func:`brdfkit.terms.namespace.on`), so it is traced into Mitsuba's symbolic loops
  like a built-in BSDF. Spectral parameters: RGB values as ``Color3f``; in the spectral
  variants each one is tabulated on :data:`GRID` (5 nm) and interpolated linearly at each
  ray's wavelengths. Sampling: a mixture of the model's export pieces
  (``export_pieces``: a diffuse piece is sampled by the cosine, a lobe piece by Mitsuba's
  visible-normal sampling of its GGX or Beckmann distribution of the piece's roughness,
  reflected), with weights in proportion to each piece's mean reflectance, at least
  :data:`MIN_WEIGHT`; the pdf is that mixture's, so the estimate is unbiased whatever the
  proxy's shape.
- **evaluated**: anything else (tables, fits of other models, every other model) calls
  brdfkit's numpy ``eval``, ``sample`` and ``pdf`` on the arrays of each wavefront (Dr.Jit's
  evaluated loops: :func:`needs_evaluated_loops`). In the spectral variants f is evaluated
  on :data:`GRID` and interpolated at each ray's wavelengths (binning: one eval of
  len(GRID) bands per wavefront, where per-ray wavelengths would need one eval per ray).
"""

from __future__ import annotations

import functools
import json
import math
import types
import weakref

import numpy as np

from brdfkit.spectral.bands import Bands

GRID = Bands.parse("360:830:5")
"""The wavelengths (nm) a spectral parameter or an evaluated f is tabulated on."""
MIN_WEIGHT = 0.1
"""The least share of samples any piece of the sampling mixture gets."""


def model_of(brdf):
    """The model behind a SOURCE (a fit result's model), or the SOURCE itself."""
    return getattr(brdf, "model", None) or brdf


def formula_of(brdf):
    """The SOURCE's pair formula, or None."""
    get = getattr(model_of(brdf), "pair_formula", None)
    return get() if callable(get) else None


EVALUATED = weakref.WeakSet()
"""The live evaluated brdfkit BSDFs: Dr.Jit's symbolic calls trace every live BSDF of the
variant, not only a scene's, so while one of these exists no render may be symbolic."""


def needs_evaluated_loops(bsdfs) -> bool:
    """Whether a scene holding these BSDFs must run with Dr.Jit's symbolic loops and calls
    off: any evaluated brdfkit BSDF, in it or alive anywhere (:data:`EVALUATED`), since
    numpy cannot be traced."""
    return any(getattr(b, "traced", True) is False for b in bsdfs) or len(EVALUATED) > 0


def _real(x):
    import drjit as dr

    if isinstance(x, dr.ArrayBase):
        return dr.select(x, 1.0, 0.0) if dr.is_mask_v(x) else x
    return float(x)


@functools.cache
def drjit_namespace():
    """Dr.Jit under numpy's names (:mod:`brdfkit.terms.namespace`)."""
    import drjit as dr

    return types.SimpleNamespace(
        where=dr.select, exp=dr.exp, log=dr.log, log1p=lambda x: dr.log(1.0 + x),
        sqrt=dr.sqrt, power=dr.power, maximum=dr.maximum, minimum=dr.minimum, abs=dr.abs,
        arctan2=dr.atan2, erf=dr.erf, pi=math.pi, real=_real)


@functools.cache
def plugin(variant: str):
    """The BSDF class for the current variant, registered as ``brdfkit``."""
    import drjit as dr
    import mitsuba as mi

    flags = (mi.BSDFFlags.GlossyReflection | mi.BSDFFlags.DiffuseReflection
             | mi.BSDFFlags.FrontSide)
    spectral = mi.is_spectral
    ns = drjit_namespace()

    class BrdfkitBSDF(mi.BSDF):
        """A brdfkit SOURCE (module doc)."""

        def __init__(self, props, brdf=None, text=None, params=None):
            mi.BSDF.__init__(self, props)
            if brdf is None:
                from brdfkit.sources import load_source

                text = props["source"]
                params = json.loads(props["params"]) if "params" in props else {}
                brdf = load_source(text, params)
            self.source_text, self.source_params = (text, dict(params or {})) if text else \
                _described(brdf)
            normal = np.array([[0.0, 0.0, 1.0]])
            brdf.eval(normal, normal, GRID if spectral else Bands.rgb())  # checks it now
            self.brdf = brdf
            self.m_flags = flags
            self.m_components = [flags]
            self.formula = formula_of(brdf)
            self.traced = self.formula is not None

        @property
        def traced(self) -> bool:
            """Whether f runs as a traced pair formula (else numpy, evaluated loops)."""
            return self._traced

        @traced.setter
        def traced(self, value: bool):
            self._traced = bool(value) and self.formula is not None
            if self._traced:
                self.values = _band_values(model_of(self.brdf), spectral)
                self.mixture = _mixture(model_of(self.brdf))
                EVALUATED.discard(self)
            else:
                EVALUATED.add(self)

        # f cos θ of the light direction ------------------------------------------------
        def _f(self, si, wi, active):
            wo = si.wi
            if self.traced:
                p = {k: v(si) if callable(v) else v for k, v in self.values.items()}
                f = self.formula(ns, (wi.x, wi.y, wi.z), (wo.x, wo.y, wo.z), p)
                f = mi.Spectrum(f)
            else:
                f = _evaluate(self.brdf, si, wi, spectral)
            ok = active & (mi.Frame3f.cos_theta(wi) > 0) & (mi.Frame3f.cos_theta(wo) > 0)
            f = f * mi.Frame3f.cos_theta(wi)
            return dr.select(ok & dr.all(dr.isfinite(f)), f, 0.0)

        def _pdf(self, si, wi, active):
            wo = si.wi
            if self.traced:
                p = _mixture_pdf(self.mixture, wo, wi)
            else:
                p = _evaluated_pdf(self.brdf, wo, wi)
            ok = active & (mi.Frame3f.cos_theta(wi) > 0) & (mi.Frame3f.cos_theta(wo) > 0)
            return dr.select(ok & dr.isfinite(p), p, 0.0)

        def eval(self, ctx, si, wo, active=True):
            return self._f(si, wo, active)

        def pdf(self, ctx, si, wo, active=True):
            return self._pdf(si, wo, active)

        def eval_pdf(self, ctx, si, wo, active=True):
            return self._f(si, wo, active), self._pdf(si, wo, active)

        def sample(self, ctx, si, sample1, sample2, active=True):
            if self.traced:
                wi = _mixture_sample(self.mixture, si.wi, sample1, sample2)
            else:
                wi = _evaluated_sample(self.brdf, si.wi, sample1, sample2)
            bs = mi.BSDFSample3f()
            bs.wo = wi
            bs.pdf = self._pdf(si, wi, active)
            bs.eta = 1.0
            bs.sampled_type = mi.UInt32(+mi.BSDFFlags.GlossyReflection)
            bs.sampled_component = mi.UInt32(0)
            f = self._f(si, wi, active)
            good = active & (bs.pdf > 0)
            return bs, dr.select(good, f / dr.select(good, bs.pdf, 1.0), 0.0)

        def traverse(self, callback):
            pass

        def to_string(self):
            path = "traced" if self.traced else "evaluated"
            return f"BrdfkitBSDF[{getattr(self.brdf, 'spec', type(self.brdf).__name__)}, {path}]"

    mi.register_bsdf("brdfkit", lambda props: BrdfkitBSDF(props))
    return BrdfkitBSDF


def bsdf(brdf, text: str | None = None, params: dict | None = None):
    """A Mitsuba BSDF object of the current variant for a brdfkit SOURCE object; ``text``
    and ``params``, the SOURCE as the command line named it, go into a written scene file
    (a model is otherwise described by its spec and current parameters)."""
    import mitsuba as mi

    return plugin(mi.variant())(mi.Properties(), brdf, text, params)


def _described(brdf) -> tuple[str | None, dict]:
    """(spec, parameter values as JSON numbers or strings) of a model, (None, {}) else."""
    if not (hasattr(brdf, "spec") and hasattr(brdf, "params") and hasattr(brdf, "resolved")):
        return None, {}
    values = {k: (v.to_json() if hasattr(v, "to_json") else v) for k, v in brdf.params.items()}
    return brdf.spec, json.loads(json.dumps(values, default=lambda x: np.asarray(x).tolist()))


# parameters and sampling of the traced path ----------------------------------------------
def _band_values(model, spectral: bool) -> dict:
    """The resolved parameters, a spectral one as Color3f (RGB) or as a function of the
    interaction that interpolates its table on :data:`GRID` at the ray's wavelengths."""
    import mitsuba as mi

    bands = GRID if spectral else Bands.rgb()
    values = model.resolved(bands)
    out = {}
    for k, v in values.items():
        a = np.asarray(v) if isinstance(v, np.ndarray | list | tuple) else None
        if a is None or a.dtype.kind not in "fi" or a.shape != (len(bands),):
            out[k] = v
        elif not spectral:
            out[k] = mi.Color3f(*(float(x) for x in a))
        elif np.all(a == a[0]):
            out[k] = float(a[0])
        else:
            out[k] = _interpolator(a)
    return out


def _interpolator(table: np.ndarray):
    """si -> the table on :data:`GRID` at si.wavelengths (linear, clamped at the ends)."""
    import drjit as dr
    import mitsuba as mi

    data = mi.Float(np.asarray(table, np.float32))
    nm = GRID.wavelengths_nm
    lo, step, n = float(nm[0]), float(nm[1] - nm[0]), len(GRID)

    def at(si):
        out = []
        for c in range(len(si.wavelengths)):
            x = dr.clip((si.wavelengths[c] - lo) / step, 0.0, n - 1.000001)
            i = mi.UInt32(dr.floor(x))
            out.append(dr.lerp(dr.gather(mi.Float, data, i), dr.gather(mi.Float, data, i + 1),
                               x - dr.floor(x)))
        return mi.Spectrum(*out)

    return at


def _mixture(model) -> list:
    """[(weight, Mitsuba microfacet distribution or None for the cosine)] from the model's
    export pieces (module doc); the cosine alone where it has none."""
    import mitsuba as mi

    from brdfkit.models.pieces import NotRepresentable

    try:
        pieces = model.export_pieces()
    except (NotRepresentable, AttributeError):
        pieces = []
    parts = []
    for piece in pieces:
        if piece["kind"] == "diffuse":
            parts.append((float(np.mean(piece["albedo"])), None))
        else:
            kind = (mi.MicrofacetType.GGX if piece["distribution"] == "ggx"
                    else mi.MicrofacetType.Beckmann)
            reflectance = np.mean(piece["f0"]) if piece["fresnel"] == "schlick" else 1.0
            parts.append((float(np.mean(piece["scale"]) * reflectance),
                          mi.MicrofacetDistribution(kind, piece["alpha_u"], piece["alpha_v"],
                                                    True)))
    if not parts:
        return [(1.0, None)]
    w = np.maximum(np.array([p[0] for p in parts]), 0.0)
    w = w / w.sum() if w.sum() > 0 else np.full(len(w), 1.0 / len(w))
    w = np.maximum(w, MIN_WEIGHT)
    w = w / w.sum()
    return [(float(x), d) for x, (_, d) in zip(w, parts, strict=True)]


def _mixture_sample(mixture, wo, sample1, sample2):
    import drjit as dr
    import mitsuba as mi

    wi = mi.warp.square_to_cosine_hemisphere(sample2)
    edge = 0.0
    for weight, d in mixture:
        if d is not None:
            m, _ = d.sample(wo, sample2)
            wi = dr.select((sample1 >= edge) & (sample1 < edge + weight), mi.reflect(wo, m), wi)
        edge += weight
    return wi


def _mixture_pdf(mixture, wo, wi):
    import drjit as dr
    import mitsuba as mi

    h = dr.normalize(wi + wo)
    cos_h = dr.dot(wo, h)
    pdf = 0.0
    for weight, d in mixture:
        if d is None:
            pdf += weight * mi.warp.square_to_cosine_hemisphere_pdf(wi)
        else:
            lobe = d.pdf(wo, h) / (4.0 * dr.select(cos_h > 0, cos_h, 1.0))
            pdf += weight * dr.select(cos_h > 0, lobe, 0.0)
    return pdf


# the evaluated path: numpy on each wavefront ------------------------------------------------
def _rows(v, n: int) -> np.ndarray:
    """A Dr.Jit (or scalar) n-vector as a (N, n) float64 numpy array."""
    return np.array(v, dtype=np.float64).reshape(n, -1).T


def _unit(w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(unit rows, which rows were not finite non-zero vectors: replaced by +z)."""
    norm = np.linalg.norm(w, axis=1)
    bad = ~np.isfinite(norm) | (norm < 1e-6)
    w = np.where(bad[:, None], (0.0, 0.0, 1.0), w / np.where(bad, 1.0, norm)[:, None])
    return w, bad


def _float(column: np.ndarray):
    import drjit as dr
    import mitsuba as mi

    if dr.is_jit_v(mi.Float):
        return mi.Float(np.ascontiguousarray(column, np.float32))
    return float(column[0])


def _evaluate(brdf, si, wi, spectral: bool):
    """brdfkit's eval on the wavefront (module doc): RGB, or the bands of :data:`GRID`
    interpolated at each ray's wavelengths."""
    import mitsuba as mi

    a, bad_a = _unit(_rows(wi, 3))
    b, bad_b = _unit(_rows(si.wi, 3))
    bands = GRID if spectral else Bands.rgb()
    f = np.asarray(brdf.eval(a, b, bands), np.float64).reshape(len(a), len(bands))
    f[bad_a | bad_b] = 0.0
    if not spectral:
        return mi.Color3f(*(_float(f[:, c]) for c in range(3)))
    lam = _rows(si.wavelengths, len(si.wavelengths))
    x = np.clip((lam - GRID.wavelengths_nm[0]) / (GRID.wavelengths_nm[1] - GRID.wavelengths_nm[0]),
                0, len(GRID) - 1.000001)
    i = np.floor(x).astype(np.int64)
    t = x - i
    rows = np.arange(len(f))[:, None]
    values = f[rows, i] * (1 - t) + f[rows, i + 1] * t
    return mi.Spectrum(*(_float(values[:, c]) for c in range(values.shape[1])))


def _evaluated_pdf(brdf, wo, wi):
    from brdfkit.geometry.quadrature import cosine_hemisphere_pdf

    a, bad_a = _unit(_rows(wi, 3))
    b, bad_b = _unit(_rows(wo, 3))
    own = getattr(brdf, "pdf", None)
    p = np.asarray(own(a, b) if callable(own) else cosine_hemisphere_pdf(a), np.float64)
    p = np.where(bad_a | bad_b, 0.0, p.reshape(-1))
    return _float(p)


def _evaluated_sample(brdf, wo, sample1, sample2):
    import mitsuba as mi

    from brdfkit.geometry.quadrature import cosine_hemisphere

    b, _ = _unit(_rows(wo, 3))
    u = np.clip(_rows(sample2, 2), 0.0, np.nextafter(1.0, 0.0))
    own = getattr(brdf, "sample", None)
    wi = np.asarray(own(b, u)[0] if callable(own) else cosine_hemisphere(u)[0], np.float64)
    wi, _ = _unit(wi.reshape(-1, 3))
    return mi.Vector3f(*(_float(wi[:, c]) for c in range(3)))
