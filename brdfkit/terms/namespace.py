"""One formula, several array libraries: the elementwise term formulas read through an
array namespace.

The elementwise formulas of :mod:`brdfkit.terms` (D and Λ of ``distribution``, G of
``masking``, F of ``fresnel``) are written against numpy's names (``np.exp``,
``np.sqrt``, ``np.maximum``, …) with every constant passed through ``real``. numpy reads
them as they are and numba compiles them on scalars (:mod:`brdfkit.models.kernels`).
:func:`on` reads the same code against another namespace: a copy of the function whose
global ``np`` (and ``erf``) is that namespace, so that Dr.Jit, for one, traces it into a
Mitsuba 3 kernel (:mod:`brdfkit.render.mitsuba`) with no third copy of any formula.

A namespace is an object with the attributes of :data:`NUMPY`: ``where`` (select),
``exp``, ``log``, ``log1p``, ``sqrt``, ``power``, ``maximum``, ``minimum``, ``abs``,
``arctan2``, ``erf``, ``pi`` and ``real`` (the constant type the formulas pass their
numbers through: a scalar constructor that also turns a boolean array into 0/1).

A model's pair formula (``BRDFModel.pair_formula``) is written against a namespace too:
``f(ns, wi, wo, p)`` with ``wi``, ``wo`` tuples (x, y, z) of arrays in the local frame and
``p`` the model's resolved parameters, a spectral one as band values that broadcast
against the direction arrays (numpy: components of shape (..., 1) and bands (nb,), giving
(..., nb)); it returns f above the horizon, not yet zeroed below it.
"""

from __future__ import annotations

import types

import numpy as np


def _special():
    import scipy.special

    return scipy.special


def _lazy_special(name: str, what: str):
    """scipy.special's ``name`` behind a plain function that imports scipy.special at its
    first call: that import takes about as long as the import of numpy, which every command
    would pay. Each is a function of its own, so numba can overload it (the kernels read
    ``erf`` as math.erf)."""
    def special(x):
        return getattr(_special(), name)(x)

    special.__name__ = special.__qualname__ = name
    special.__doc__ = f"scipy.special.{name}, {what}, imported at its first call."
    return special


erf = _lazy_special("erf", "the error function")
erfinv = _lazy_special("erfinv", "the inverse error function")
dawsn = _lazy_special("dawsn", "the Dawson integral")
erfc = _lazy_special("erfc", "the complementary error function")
gammaln = _lazy_special("gammaln", "ln Γ")
wofz = _lazy_special("wofz", "the Faddeeva function")


def exp(x):
    """numpy's exp, for the term formulas whose loops should vectorize when compiled: the
    kernels read it as :func:`brdfkit.models.fast_math.fast_exp` (libm's exp keeps a loop
    scalar), :func:`on` as the namespace's ``exp``."""
    return np.exp(x)


def polar_angle(s, c):
    """θ = atan2(s, c) for s >= 0, the angle from the axis of a unit vector whose sin θ and
    cos θ are s and c (s² + c² = 1 within rounding): numpy's arctan2 here; the compiled
    kernels read it as a form that vectorizes
    (:func:`brdfkit.models.fast_math.fast_polar_angle`), and :func:`on` as the
    namespace's ``arctan2``."""
    return np.arctan2(s, c)


def _real64(x):
    return np.asarray(x, np.float64) if isinstance(x, np.ndarray) else np.float64(x)


NUMPY = types.SimpleNamespace(
    where=np.where, exp=np.exp, log=np.log, log1p=np.log1p, sqrt=np.sqrt, power=np.power,
    maximum=np.maximum, minimum=np.minimum, abs=np.abs, arctan2=np.arctan2, erf=erf,
    pi=np.pi, real=_real64)
"""numpy (and scipy's erf), float64."""


def on(formula, ns):
    """``formula`` reading its array functions from ``ns`` (module doc); itself for numpy."""
    if ns is NUMPY:
        return formula
    key = (formula, id(ns))
    if key not in _REBOUND:
        scope = dict(formula.__globals__, np=ns, erf=ns.erf, exp=ns.exp,
                     polar_angle=ns.arctan2)
        _REBOUND[key] = types.FunctionType(formula.__code__, scope, formula.__name__,
                                           formula.__defaults__, formula.__closure__)
    return _REBOUND[key]


_REBOUND: dict = {}
"""(formula, id(namespace)) -> the formula read against that namespace (namespaces live
as long as the process: module-level objects)."""


def components(w) -> tuple:
    """(x, y, z) of numpy directions (..., 3), each (..., 1): the numpy reading of a pair
    formula's direction arguments."""
    w = np.asarray(w, np.float64)
    return w[..., 0:1], w[..., 1:2], w[..., 2:3]


def half_vector(ns, wi, wo):
    """(h, wi·h at most 1) of two direction tuples."""
    x, y, z = wi[0] + wo[0], wi[1] + wo[1], wi[2] + wo[2]
    r = ns.real(1) / ns.sqrt(x * x + y * y + z * z)
    h = (x * r, y * r, z * r)
    return h, ns.minimum(wi[0] * h[0] + wi[1] * h[1] + wi[2] * h[2], ns.real(1))
