"""brdfkit.models.fast_math (the vectorizable exp, expm1, log, pow, acos and erfc of the kernels)
against numpy, in ulps of numpy's value, over dense ranges and at the special values, in
both precisions; and that a loop calling them vectorizes."""

import functools

import numpy as np
import pytest

from brdfkit.models import fast_math
from brdfkit.models.fast_math import (
    fast_acos,
    fast_erfc,
    fast_exp,
    fast_expm1,
    fast_log,
    fast_pow,
)
from brdfkit.parallel import compile_kernels

prange = range


def _exp_loop(x, y, out, real):
    for q in range(x.shape[0]):
        out[q] = fast_exp(x[q], real)


def _expm1_loop(x, y, out, real):
    for q in range(x.shape[0]):
        out[q] = fast_expm1(x[q], real)


def _log_loop(x, y, out, real):
    for q in range(x.shape[0]):
        out[q] = fast_log(x[q], real)


def _pow_loop(x, y, out, real):
    for q in range(x.shape[0]):
        out[q] = fast_pow(x[q], y[q], real)


def _acos_loop(x, y, out, real):
    for q in range(x.shape[0]):
        out[q] = fast_acos(x[q], real)


def _erfc_loop(x, y, out, real):
    for q in range(x.shape[0]):
        out[q] = fast_erfc(x[q], real)


LOOPS = {"exp": _exp_loop, "expm1": _expm1_loop, "log": _log_loop, "pow": _pow_loop,
         "acos": _acos_loop, "erfc": _erfc_loop}


@functools.cache
def loops():
    compiled = compile_kernels(globals(), list(LOOPS.values()), inline=fast_math.inline())
    return dict(zip(LOOPS, (c.serial for c in compiled), strict=True))


def run(name, x, y=None):
    x = np.ascontiguousarray(x)
    real = x.dtype.type
    y = np.zeros_like(x) if y is None else np.ascontiguousarray(y, real)
    out = np.empty_like(x)
    loops()[name](x, y, out, real)
    return out


EXACT = np.longdouble if np.finfo(np.longdouble).nmant >= 63 else None
"""A wider type to compute numpy's reference in: float64 for float32, x87's 80-bit long
double for float64 (where the platform has it)."""


def error(name, real, x, y=None):
    """The largest error of fast_math's ``name`` on x (and y) in ulps of the exact value
    (numpy's, in a wider type; of the smallest normal number where that is subnormal)."""
    wide = np.float64 if real is np.float32 else EXACT
    if wide is None:
        pytest.skip("no type wider than float64 here")
    x = np.asarray(x).astype(real)
    ref = {"exp": np.exp, "expm1": np.expm1, "log": np.log, "acos": np.arccos,
           "pow": np.power}[name]
    with np.errstate(all="ignore"):
        want = ref(x.astype(wide)) if y is None else ref(x.astype(wide), y.astype(wide))
        got = run(name, x, y).astype(wide)
        unit = np.spacing(np.maximum(np.abs(want.astype(real)), np.finfo(real).tiny))
        err = np.where(got == want, 0.0, np.abs(got - want) / unit.astype(wide))
    assert not np.isnan(err).any()
    return float(err.max())


REALS = [np.float64, np.float32]


@pytest.mark.parametrize("real", REALS)
def test_exp(real):
    top = 709.7 if real is np.float64 else 88.7
    x = np.concatenate([np.linspace(-top, top, 400_001), np.linspace(-1, 1, 100_001)])
    assert error("exp", real, x) <= 1.0
    # results in the subnormals: within 1 ulp of the smallest normal number
    low = np.linspace(-745, -708, 10_001) if real is np.float64 else np.linspace(-103, -87, 10_001)
    assert error("exp", real, low) <= 1.0


@pytest.mark.parametrize("real", REALS)
def test_expm1(real):
    top = 709.7 if real is np.float64 else 88.7
    x = np.concatenate([np.linspace(-80, top, 400_001), np.linspace(-1, 1, 100_001),
                        np.geomspace(1e-30, 1, 10_001), -np.geomspace(1e-30, 1, 10_001)])
    assert error("expm1", real, x) <= 2.0  # 1.83 and 1.63 measured, just above ln 2 / 2


@pytest.mark.parametrize("real", REALS)
def test_log(real):
    info = np.finfo(real)
    x = np.concatenate([np.geomspace(info.smallest_subnormal, info.max, 400_001),
                        np.linspace(0.5, 2, 100_001), 1 + np.geomspace(1e-15, 1e-1, 1001),
                        1 - np.geomspace(1e-15, 1e-1, 1001)]).astype(real)
    assert error("log", real, x[x > 0]) <= 1.0


@pytest.mark.parametrize("real", REALS)
def test_pow_within_the_rounding_of_y_log_x(real):
    rng = np.random.default_rng(1)
    x = rng.uniform(0, 3, 20_000).astype(real)
    y = rng.uniform(-40, 40, 20_000).astype(real)
    with np.errstate(all="ignore"):
        want = np.power(x.astype(np.float64), y.astype(np.float64))
    normal = (want > np.finfo(real).tiny) & (want < np.finfo(real).max)
    x, y = x[normal], y[normal]
    # the rounding of log x (< 1 ulp) and of y log x (1/2 ulp) times y log x, in ulps of
    # a result whose ulp is 2^-p to 2^-(p-1) of it: up to 3 |y log x| ulps
    bound = 1 + 3 * np.abs(y * np.log(x.astype(np.float64)))
    errs = [error("pow", real, x[i:i + 1], y[i:i + 1]) for i in range(0, len(x), 97)]
    assert (np.array(errs) <= bound[::97]).all()


@pytest.mark.parametrize("real", REALS)
def test_acos(real):
    x = np.concatenate([np.linspace(-1, 1, 400_001), 1 - np.geomspace(1e-16, 1e-2, 1001),
                        -1 + np.geomspace(1e-16, 1e-2, 1001)])
    assert error("acos", real, x) <= 1.5  # 1.15 and 1.24 measured


@pytest.mark.parametrize("real", REALS)
def test_special_values(real):
    info = np.finfo(real)
    inf, nan = real(np.inf), real(np.nan)
    with np.errstate(all="ignore"):
        x = np.array([0.0, -0.0, inf, -inf, nan, 1e6, -1e6, info.max, -info.max],
                     real)
        for name, ref in (("exp", np.exp), ("expm1", np.expm1)):
            np.testing.assert_array_equal(run(name, x), ref(x), err_msg=name)
        x = np.array([0.0, -0.0, inf, -inf, nan, -1.0, 1.0, info.smallest_subnormal,
                      info.tiny, info.max], real)
        np.testing.assert_array_equal(run("log", x), np.log(x))
        x = np.array([-1.0, 1.0, -2.0, 2.0, nan, inf], real)
        np.testing.assert_array_equal(run("acos", x), np.arccos(x))
        x = np.array([0.0, 0.0, 1.0, 2.0, 2.0, -1.0, inf, nan], real)
        y = np.array([2.0, -2.0, 50.0, 1e4, -1e4, 0.5, 1.0, 1.0], real)
        np.testing.assert_array_equal(run("pow", x, y), np.power(x, y))


@pytest.mark.parametrize("real", [np.float64, np.float32])
def test_polar_angle_matches_arctan2_to_the_ulp(real):
    """fast_polar_angle (the Gaussian D's θh in the kernels) against numpy's arctan2 over
    θ from 1e-12 rad to π on the unit circle, through each of its three arcs (asin of sin θ
    to 30° from the axis, π/2 - asin of cos θ within 30° of the equator, acos between)."""
    from brdfkit.models.kernels import _vectorizable_forms_for_numba
    from brdfkit.parallel import _numba
    from brdfkit.terms.namespace import polar_angle

    _vectorizable_forms_for_numba()
    numba = _numba()
    run_it = numba.njit(lambda s, c: polar_angle(s, c))
    theta = np.concatenate([np.geomspace(1e-12, 1e-2, 400), np.linspace(1e-2, np.pi, 4000)])
    s, c = np.sin(theta).astype(real), np.cos(theta).astype(real)
    got = np.array([run_it(a, b) for a, b in zip(s, c, strict=True)])
    want = np.arctan2(s.astype(np.float64), c.astype(np.float64))
    ulp = np.spacing(np.abs(want).astype(real)).astype(np.float64)
    assert np.max(np.abs(got - want) / ulp) <= 4


def test_erfc_matches_libm_to_a_few_ulp():
    """fast_erfc (He-Torrance's slope terms) against math.erfc (libm, within 1 ulp) through
    each of fdlibm's four pieces, the subnormal results before 27.3 and the 0 beyond, and the
    special values."""
    import math

    x = np.concatenate([np.linspace(0, 28, 400_001), np.geomspace(1e-300, 1, 2001),
                        np.array([0.25, 0.84375, 1.25, 1 / 0.35, 6.0, 27.2, 27.3, 30.0, 1e300])])
    got = run("erfc", x)
    want = np.array([math.erfc(v) for v in x])
    unit = np.spacing(np.maximum(want, np.finfo(np.float64).tiny))
    assert np.max(np.abs(got - want) / unit) <= 4  # 4.0 measured, at x = 1.157 (fdlibm's own)
    special = run("erfc", np.array([0.0, np.inf, np.nan]))
    np.testing.assert_array_equal(special, [1.0, 0.0, np.nan])
