"""Compiled (numba) evaluation kernels, for models whose numpy form is too slow.

Why: on 10^6 direction pairs on a 2-core machine, numpy Blinn-Phong took
about 107 ms (RGB) and 405 ms (81 bands): the power alone is ~30 ms and each
(N, nb) temporary is another pass over up to 648 MB. The fused loop below
reads each pair once and writes the result once, on every core (measured with
benchmarks/bench_eval.py; numbers in benchmarks/results/eval.json).

numba is imported, and each kernel compiled or loaded from its on-disk cache,
on the first call that needs it (about 0.4 s import plus the cache load per
process), so importing brdfkit and evaluating other models never pay for it.
Each kernel is the only implementation of its formula in model evaluation; the
model module keeps the scalar factors (normalizations) and the docstring. The
microfacet kernel compiles the elementwise formulas of :mod:`brdfkit.terms`
(D and Λ of ``distribution``, G of ``masking``, F of ``fresnel``): one
implementation of each, read on numpy arrays by the terms and on scalars here.

Precision follows the directions (:func:`brdfkit.brdf.precision`): each kernel
takes ``real``, np.float32 or np.float64, computes in it and returns it
(numba compiles one version of each). float32 halves the memory traffic and
doubles the SIMD width; its relative error is ~1e-6 on smooth lobes and grows with a
lobe's sharpness (a power n multiplies the rounding of cos θh by n); the tests hold it
to float64 within 1e-4 (n·2^-21 for Blinn-Phong's power n).
Each kernel also counts the direction pairs that are not finite unit vectors and
zeroes f at or below the horizon, in its one pass over the directions, so that
``eval`` skips its own passes for these (``BRDFModel.compiled_eval``); the
wrappers below raise through :func:`brdfkit.brdf.check_unit` where the count is
not 0.
"""

from __future__ import annotations

import functools
import math
import os

import numpy as np

from brdfkit.brdf import NORM2_TOLERANCE, as_rows, check_unit
from brdfkit.models import fast_math
from brdfkit.parallel import FAST_MATH, compile_kernels
from brdfkit.terms.distribution import formulas
from brdfkit.terms.fresnel import conductor_reflectance, dielectric_rs_rp, schlick_reflectance
from brdfkit.terms.masking import smith_correlated_g, smith_g, v_cavity_g


def band_factor(x, nb: int, real) -> np.ndarray:
    """A factor that broadcasts to (nb,), as a contiguous (nb,) array of ``real``."""
    return np.ascontiguousarray(np.broadcast_to(np.asarray(x, real), (nb,)))


def run_pairs(kernel, wi, wo, nb: int, *args, band_major: bool = False) -> np.ndarray:
    """f of shape ``wi.shape[:-1] + (nb,)`` and the dtype of ``wi`` from a compiled pair
    kernel ``kernel(wi, wo, *args, out, tol, real) -> count``: ``wi``, ``wo`` flat (3N,)
    read-only direction arrays, ``out`` the flat pair-major (N nb,) result (``band_major``:
    (nb N,), each band contiguous, returned as a view of shape (..., nb), as
    :func:`microfacet` returns), ``tol`` the squared-norm tolerance and ``real`` the float
    type; the kernel returns how many pairs are not finite unit vectors (:func:`not_unit`),
    and this raises where that is not 0. ``wi``, ``wo``: (..., 3) of one shape and dtype
    (as_directions broadcasts them); ``args``: already in the kernel's types
    (:func:`band_factor`, ``real(x)``)."""
    real = wi.dtype.type
    out = np.empty((nb, *wi.shape[:-1]) if band_major else (*wi.shape[:-1], nb), real)
    args = [read_only(a) if isinstance(a, np.ndarray) else a for a in args]
    bad = kernel(read_only(as_rows(wi).reshape(-1)), read_only(as_rows(wo).reshape(-1)), *args,
                 out.reshape(-1), real(NORM2_TOLERANCE), real)
    _refuse_not_unit(bad, wi, wo)
    return np.moveaxis(out, 0, -1) if band_major else out


def read_only(a: np.ndarray) -> np.ndarray:
    """``a`` C-contiguous and read-only (a view where it already is contiguous). numba
    compiles a kernel once per layout and writeable flag of each array argument (tens of
    seconds for some), so every input array reaches a kernel in this one form: a scalar
    parameter broadcast to the bands, a per-band one, a direction array that is a copy or
    a view, all give one signature."""
    a = np.ascontiguousarray(a)
    if a.flags.writeable:
        a = a.view()
        a.flags.writeable = False
    return a


def blinn_phong(wi, wo, diffuse, specular, n, nb: int) -> np.ndarray:
    """``diffuse + specular max(0, N·H)^n`` with H = (wi + wo) / |wi + wo|, of shape
    ``wi.shape[:-1] + (nb,)`` and the dtype of ``wi``, for ``wi``, ``wo`` (..., 3) of one
    shape and dtype (as_directions broadcasts them) and factors that broadcast to (nb,);
    0 where either direction is at or below the horizon."""
    real = wi.dtype.type
    return run_pairs(_blinn_phong(), wi, wo, nb, band_factor(diffuse, nb, real),
                     band_factor(specular, nb, real), real(n))


# Loops on scalars, compiled by :func:`brdfkit.parallel.compile_kernels`: they call each
# other by module-level name (never by closure), so numba's on-disk cache serves them in
# every process.
prange = range  # numba's prange in the compiled namespace
U = np.uint64  # unsigned indices: with them numba emits no negative-index wraparound,
# which would keep LLVM from vectorizing the strided loads (2x on the half-vector step)


def not_unit(w, i, tol, real):
    """1 where the direction at entries i..i+2 of a flat direction array is not a finite
    unit vector, else 0."""
    x, y, z = w[i], w[i + U(1)], w[i + U(2)]
    return real(0) if abs(x * x + y * y + z * z - real(1)) <= tol else real(1)


def power(x, n, real):
    """x^n for x > 0: by repeated squaring where n is a whole number up to 1024 (relative
    error below ~n·1e-16; pow() costs ~30 ns, about 60% of a Blinn-Phong RGB eval), else
    pow."""
    k = int(n)
    if k != n or not 0 <= k <= 1024:
        return x ** n
    r = real(1)
    while k:
        if k & 1:
            r *= x
        x *= x
        k >>= 1
    return r


def _blinn_phong_kernel(wi, wo, diffuse, specular, n, out, tol, real):
    pairs, nb = U(wi.shape[0] // 3), U(diffuse.shape[0])
    tasks = (pairs + U(BLOCK - 1)) // U(BLOCK)
    not_units = np.zeros(tasks, real)
    for task in prange(tasks):
        bad = real(0)
        start = task * U(BLOCK)
        for p in range(start, min(pairs, start + U(BLOCK))):
            i = U(3) * p
            hx, hy, hz = wi[i] + wo[i], wi[i + U(1)] + wo[i + U(1)], wi[i + U(2)] + wo[i + U(2)]
            # at most 1: |wi + wo|² can underflow for opposite grazing pairs in float32
            cos_h = min(hz / np.sqrt(hx * hx + hy * hy + hz * hz), real(1))
            lobe = power(cos_h, n, real) if cos_h > real(0) else real(0)
            above = (wi[i + U(2)] > real(0)) & (wo[i + U(2)] > real(0))
            bad += not_unit(wi, i, tol, real) + not_unit(wo, i, tol, real)
            for c in range(nb):  # (a huge ks times lobe 0 is 0, not inf * 0)
                spec = specular[c] * lobe if lobe > real(0) else real(0)
                out[p * nb + c] = diffuse[c] + spec if above else real(0)
        not_units[task] = bad
    return int(not_units.sum())


@functools.cache
def _blinn_phong():
    return compile_kernels(globals(), [_blinn_phong_kernel], inline=[not_unit, power],
                           rows=3)[0]


MASKING_CODES = {"v-cavity": 0, "smith": 1, "smith-correlated": 2}
FRESNEL_CODES = {"none": 0, "schlick": 1, "dielectric": 2, "conductor": 3}


def enabled() -> bool:
    """Whether models evaluate through their compiled kernels: yes unless the environment
    variable ``BRDFKIT_KERNELS`` is ``0``, which makes every model (sums included) use its
    readable numpy form, the reference the kernels are tested against."""
    return os.environ.get("BRDFKIT_KERNELS", "1").strip() != "0"


def microfacet(wi, wo, d, masking: str, fresnel_kind: str, ks, fa, fb, nb: int) -> np.ndarray:
    """ks F(wi·h) D(h) G(wi, wo, h) / (4 cos θi cos θo) of shape ``wi.shape[:-1] + (nb,)``
    and the dtype of ``wi``, stored band-major (each band contiguous, as Mitsuba 3 keeps a
    spectrum: the kernel writes each band in one vectorized pass); ``np.ascontiguousarray``
    gives the pair-major layout.

    ``d`` is a :class:`brdfkit.terms.distribution.Distribution`: its ``d_formula`` with its
    ``constants()`` gives D, its ``lambda_formula`` Λ; the kernel dispatches over the
    formulas of every registered distribution (:func:`brdfkit.terms.distribution.formulas`).
    ``masking`` is a name of :data:`MASKING_CODES`; ``fresnel_kind`` one of
    :data:`FRESNEL_CODES` with its inputs ``fa``, ``fb`` (schlick: f0; dielectric: η;
    conductor: n, k), each broadcasting to (nb,), checked by the caller. 0 where wi·h <= 0
    or either direction is at or below the horizon, and where a factor of f overflows at
    this precision (directions within ~1e-19 of the horizon in float32, ~1e-150 in float64:
    1/(cos θi cos θo) or α² tan² θ).
    """
    real = wi.dtype.type
    d_forms, lambda_forms = formulas()
    c0, c1 = d.constants()
    ks, fa, fb = (band_factor(x, nb, real) for x in (ks, fa, fb))
    out = np.empty((nb, *wi.shape[:-1]), real)
    bad = _microfacet(d_forms, lambda_forms)(
        as_rows(wi).reshape(-1), as_rows(wo).reshape(-1), d_forms.index(type(d).d_formula),
        lambda_forms.index(d.lambda_formula), MASKING_CODES[masking],
        FRESNEL_CODES[fresnel_kind], real(d.alpha_u), real(d.alpha_v), real(c0), real(c1),
        ks, fa, fb, _first_equal_band(ks, fa, fb), out.reshape(-1), real(NORM2_TOLERANCE), real)
    _refuse_not_unit(bad, wi, wo)
    return np.moveaxis(out, 0, -1)


def _first_equal_band(*inputs) -> np.ndarray:
    """For each band, the first band whose inputs are all equal to its own (itself if none):
    a spectrally flat F (a scalar η or F0, a grey conductor) is then computed once and
    copied, as Mitsuba 3's JIT merges identical channels."""
    return first_equal_rows(np.stack(inputs, -1))


def first_equal_rows(rows: np.ndarray) -> np.ndarray:
    """For each row of ``rows`` (nb, m), the first row equal to it (a row holding a NaN is
    its own): an O(nb²) comparison, cheaper than sorting for the few bands of a spectrum,
    and called on every evaluation of a fit."""
    equal = (rows[:, None, :] == rows[None, :, :]).all(axis=-1)
    np.fill_diagonal(equal, True)
    return np.argmax(equal, axis=1).astype(np.int64)


def _refuse_not_unit(bad: int, wi, wo) -> None:
    """Raise the error of :func:`brdfkit.brdf.check_unit` where a kernel counted ``bad`` > 0
    pairs that are not finite unit vectors."""
    if bad:
        check_unit("wi", wi)
        check_unit("wo", wo)


CHUNK = 256
"""Pairs per step: each step below is a branch-free loop over L1-resident buffers of
this length, which LLVM vectorizes (about 2x faster than one branchy loop per pair)."""
BLOCK = 16 * CHUNK
"""Pairs per parallel task; a task allocates its buffers once."""


@functools.cache
def _jit(numba, formula):
    """An elementwise formula of brdfkit.terms compiled for inlining."""
    return numba.njit(inline="always")(formula)


@functools.cache
def _erf_for_numba():
    """The erf that the Beckmann Λ calls (scipy's, through brdfkit.terms.namespace) read
    by numba as math.erf."""
    from numba.extending import overload

    from brdfkit.terms.namespace import erf

    overload(erf)(lambda x: lambda x: math.erf(x))


@functools.cache
def _vectorizable_forms_for_numba():
    """The term formulas' brdfkit.terms.namespace.exp and polar_angle (the Beckmann and
    Gaussian D) read by numba as :func:`brdfkit.models.fast_math.fast_exp` and
    :func:`~brdfkit.models.fast_math.fast_polar_angle` in the argument's precision: libm's
    exp and atan2 kept the loop around them scalar (torrance-sparrow took 3.6x ggx's
    time)."""
    from numba import types
    from numba.extending import overload

    from brdfkit.terms import namespace

    fast = dict(fast_math.inline())
    fast_exp, fast_polar = fast["fast_exp"], fast["fast_polar_angle"]

    def exp32(x):
        return fast_exp(x, np.float32)

    def exp64(x):
        return fast_exp(x, np.float64)

    def polar32(s, c):
        return fast_polar(s, c, np.float32)

    def polar64(s, c):
        return fast_polar(s, c, np.float64)

    def single(x):
        return isinstance(x, types.Float) and x.bitwidth == 32

    overload(namespace.exp)(lambda x: exp32 if single(x) else exp64)
    overload(namespace.polar_angle)(lambda s, c: polar32 if single(s) else polar64)


def _d_dispatch(numba, forms):
    """``run(code, hx, hy, hz, c0, c1, lobe, m, real)``: lobe[q] *= D(h_q) for q < m, with D
    the formula ``forms[code]``; an if/else chain over ``forms``, each branch one inlined
    vectorizable loop (generated from the registry, so a new distribution needs no edit)."""
    d = _jit(numba, forms[0])
    rest = _d_dispatch(numba, forms[1:]) if len(forms) > 1 else None

    @numba.njit(inline="always")
    def leaf(code, hx, hy, hz, c0, c1, lobe, m, real):
        for q in range(m):
            lobe[q] *= d(hx[q], hy[q], hz[q], c0, c1, real)

    @numba.njit(inline="always")
    def branch(code, hx, hy, hz, c0, c1, lobe, m, real):
        if code == 0:
            leaf(code, hx, hy, hz, c0, c1, lobe, m, real)
        else:
            rest(code - 1, hx, hy, hz, c0, c1, lobe, m, real)

    return branch if rest else leaf


def _lambda_dispatch(numba, forms):
    """``run(code, t_i, t_o, m, real)``: t[q] = Λ(t[q]) in place on both arrays, with Λ the
    formula ``forms[code]`` (as :func:`_d_dispatch`)."""
    lam = _jit(numba, forms[0])
    rest = _lambda_dispatch(numba, forms[1:]) if len(forms) > 1 else None

    @numba.njit(inline="always")
    def leaf(code, t_i, t_o, m, real):
        for q in range(m):
            t_i[q], t_o[q] = lam(t_i[q], real), lam(t_o[q], real)

    @numba.njit(inline="always")
    def branch(code, t_i, t_o, m, real):
        if code == 0:
            leaf(code, t_i, t_o, m, real)
        else:
            rest(code - 1, t_i, t_o, m, real)

    return branch if rest else leaf


def half_vector(wi, wo, i, real):
    """h, wi·h (= wo·h, at most 1), 1 / cos θi, 1 / cos θo and the support test of the
    pair at entries i..i+2 of the flat direction arrays."""
    xi, yi, zi = wi[i], wi[i + U(1)], wi[i + U(2)]
    x, y, z = xi + wo[i], yi + wo[i + U(1)], zi + wo[i + U(2)]
    r = real(1) / np.sqrt(x * x + y * y + z * z)
    c = (xi * x + yi * y + zi * z) * r
    zo = wo[i + U(2)]
    return (x * r, y * r, z * r, min(c, real(1)), real(1) / zi, real(1) / zo,
            (c > real(0)) & (zi > real(0)) & (zo > real(0)))


def alpha2_tan2(w, i, au, av, inv_z):
    """α² tan² θ of the direction at entries i..i+2, α projected on its azimuth, from
    ``inv_z`` = 1 / cos θ."""
    x, y = au * w[i] * inv_z, av * w[i + U(1)] * inv_z
    return x * x + y * y


apply_d = apply_lambda = None
"""Bound, in the kernel's compiled namespace, to the dispatch over the registered D and Λ
formulas (:func:`_d_dispatch`, :func:`_lambda_dispatch`)."""


def _microfacet_kernel(wi, wo, d_code, lambda_code, g_kind, f_kind, au, av, c0, c1, ks, fa,
                       fb, same, out, tol, real):
    n, nb = U(wi.shape[0] // 3), U(ks.shape[0])
    k_bound = real(2) * np.abs(ks).max() if nb else real(0)  # |ks F|: |F| <= 1.5
    tasks = (n + U(BLOCK - 1)) // U(BLOCK)
    not_units = np.zeros(tasks, real)  # per task: a prange reduction here trips numba
    for task in prange(tasks):
        bad_here = real(0)
        hx, hy, hz = np.empty(CHUNK, real), np.empty(CHUNK, real), np.empty(CHUNK, real)
        cos_d, lobe = np.empty(CHUNK, real), np.empty(CHUNK, real)
        g_i, g_o = np.empty(CHUNK, real), np.empty(CHUNK, real)
        ok, bad = np.empty(CHUNK, np.bool_), np.empty(CHUNK, real)
        start = task * U(BLOCK)
        for lo in range(start, min(n, start + U(BLOCK)), U(CHUNK)):
            m = min(n, lo + U(CHUNK)) - lo
            if g_kind == 0:  # h; g_i, g_o: cos θi, cos θo for the V-cavity
                for q in range(m):
                    i = U(3) * (lo + q)
                    hx[q], hy[q], hz[q], cos_d[q], vi, vo, ok[q] = half_vector(wi, wo, i, real)
                    lobe[q] = real(0.25) * vi * vo
                    g_i[q], g_o[q] = wi[i + U(2)], wo[i + U(2)]
                    bad[q] = not_unit(wi, i, tol, real) + not_unit(wo, i, tol, real)
            else:  # h; g_i, g_o: α² tan² θ of wi and wo for Λ
                for q in range(m):
                    i = U(3) * (lo + q)
                    hx[q], hy[q], hz[q], cos_d[q], vi, vo, ok[q] = half_vector(wi, wo, i, real)
                    lobe[q] = real(0.25) * vi * vo
                    g_i[q] = alpha2_tan2(wi, i, au, av, vi)
                    g_o[q] = alpha2_tan2(wo, i, au, av, vo)
                    bad[q] = not_unit(wi, i, tol, real) + not_unit(wo, i, tol, real)
            apply_d(d_code, hx, hy, hz, c0, c1, lobe, m, real)  # D
            if g_kind == 0:  # G
                for q in range(m):
                    lobe[q] *= v_cavity_g(hz[q], cos_d[q], g_i[q], g_o[q], real)
            else:
                apply_lambda(lambda_code, g_i, g_o, m, real)  # Λ
                if g_kind == 1:
                    for q in range(m):
                        lobe[q] *= smith_g(g_i[q], g_o[q], real)
                else:
                    for q in range(m):
                        lobe[q] *= smith_correlated_g(g_i[q], g_o[q], real)
            for q in range(m):  # f finite (|F| <= 1.5: a projected f0 may pass 1); count
                # the directions that are not unit vectors
                ok[q] = ok[q] & (abs(lobe[q]) * k_bound < real(np.inf))
                bad_here += bad[q]
            for b in range(nb):  # ks F on each band, into that band's row of out
                k, a, e = ks[b], fa[b], fb[b]
                j = b * n + lo
                if same[b] != b:  # the inputs of an earlier band: copy its values
                    src = U(same[b]) * n + lo
                    for q in range(m):
                        out[j + q] = out[src + q]
                elif f_kind == 3:
                    for q in range(m):
                        v = k * conductor_reflectance(cos_d[q], a, e, real) * lobe[q]
                        out[j + q] = v if ok[q] else real(0)
                elif f_kind == 1:
                    for q in range(m):
                        v = k * schlick_reflectance(cos_d[q], a, real) * lobe[q]
                        out[j + q] = v if ok[q] else real(0)
                elif f_kind == 2:
                    for q in range(m):
                        rs, rp = dielectric_rs_rp(cos_d[q], a, real)
                        v = k * real(0.5) * (rs + rp) * lobe[q]
                        out[j + q] = v if ok[q] else real(0)
                else:
                    for q in range(m):
                        v = k * lobe[q]
                        out[j + q] = v if ok[q] else real(0)
        not_units[task] = bad_here
    return int(not_units.sum())



@functools.cache
def _microfacet(d_forms, lambda_forms):
    """The fused microfacet kernel for these D and Λ formulas (see :func:`microfacet`)."""
    import numba

    _erf_for_numba()
    _vectorizable_forms_for_numba()
    terms = [v_cavity_g, smith_g, smith_correlated_g, schlick_reflectance, dielectric_rs_rp,
             conductor_reflectance]
    return compile_kernels(
        globals(), [_microfacet_kernel],
        inline=[half_vector, alpha2_tan2, not_unit, *terms,
                ("apply_d", _d_dispatch(numba, d_forms)),
                ("apply_lambda", _lambda_dispatch(numba, lambda_forms))],
        fastmath=FAST_MATH - {"reassoc"}, rows=3,  # see FAST_MATH
        depends=(*d_forms, *lambda_forms, fast_math.fast_exp, fast_math.fast_polar_angle))[0]
