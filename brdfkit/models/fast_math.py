"""exp, expm1, log, pow, acos, atan2 (of a unit vector's sin >= 0 and cos) and erfc
(float64) in arithmetic, bit operations and a few divisions or square roots, for the
compiled kernels: a loop that calls them vectorizes.

Why: numba here has no SVML (PyPI's llvmlite is built without it), so each ``np.exp``,
``np.log``, ``**`` or ``np.arccos`` in a kernel is a scalar libm call, which keeps LLVM
from vectorizing the loop around it (bagher-sgd took 8-9x ggx's time for that).

Each function takes ``real`` (np.float32 or np.float64), computes in that precision and is
written for numba's scalars (pass it to ``compile_kernels(..., inline=[...])``; the
``real is np.float64`` tests fold away when compiled). Accuracy, measured against numpy
over dense ranges (tests/models/test_fast_math.py), in ulps of the exact value: exp and log
within 1 (0.96 and 0.81 measured), acos within 1.25, expm1 within 1.83 (just above ln 2 /
2), in either precision; pow within ~(1 + 3 |y ln x|) (exp of y ln x). Special values as
libm's: exp underflows to 0 (through the subnormals) and overflows to inf, log(0) = -inf,
log(x < 0) = NaN, NaN stays NaN.

Methods: exp and expm1 as fdlibm's (Sun Microsystems 1993; e_exp.c, s_expm1.c): x = k ln 2
+ r, |r| <= ln 2 / 2 (Cody & Waite's two-part ln 2), a polynomial in r (Taylor to r^13 in
float64, r^7 in float32: truncation below 2^-60 and 2^-27 relative), times 2^k built in
the exponent bits (in two factors, so that 2^k stays normal down to the subnormal results).
log as fdlibm's e_log.c and e_logf.c: x = 2^k (1 + f), sqrt(2)/2 <= 1 + f < sqrt(2), from
the bits, s = f / (2 + f), log(1 + f) = f - f²/2 + s (f²/2 + R(s²)) with fdlibm's
minimax R. acos as fdlibm's e_acos.c (see :func:`acos01`). erfc as fdlibm's s_erf.c (see
:func:`fast_erfc`).
"""

from __future__ import annotations

import functools
import types

import numpy as np

UNDERFLOW = {np.float64: 746.0, np.float32: 87.0}
"""x from which a kernel takes exp(-x) as 0: in float64 where it rounds to 0 (2^-1075 =
e^-745.13), in float32 where it is below the smallest normal number (2^-126 = e^-87.3; a
subnormal f is ~10^-38 of an rs of 1, far below float32's rounding of the lobe, and costs
~100 cycles an operation). A kernel passes max(-x, -UNDERFLOW) to :func:`fast_exp`, so
that no lane computes a subnormal it throws away."""

_LOG2E = 1.4426950408889634
# ln 2 in two parts (fdlibm): hi has trailing zero bits, so k hi is exact for |k| < 2^11
_LN2_HI, _LN2_LO = 6.93147180369123816490e-01, 1.90821492927058770002e-10
_LN2_HI_F, _LN2_LO_F = 6.9314575195e-01, 1.4286067653e-06
_LOG_LN2_HI_F, _LOG_LN2_LO_F = 6.9313812256e-01, 9.0580006145e-06  # e_logf.c's split
_LG = (6.666666666666735130e-01, 3.999999999940941908e-01, 2.857142874366239149e-01,
       2.222219843214978396e-01, 1.818357216161805012e-01, 1.531383769920937332e-01,
       1.479819860511658591e-01)
_LG_F = (0.66666662693, 0.40000972152, 0.28498786688, 0.24279078841)  # e_logf.c (musl)
_INV_FACTORIAL = tuple(1.0 / float(np.prod(np.arange(1, n + 1))) for n in range(14))


def _exp_poly(r, real):
    """exp(r) - 1 - r for |r| <= ln 2 / 2, Horner (Taylor terms r² / 2 to r^13 / 13!, or to
    r^7 / 7! in float32)."""
    c = _INV_FACTORIAL
    if real is np.float64:
        p = real(c[13])
        p = p * r + real(c[12])
        p = p * r + real(c[11])
        p = p * r + real(c[10])
        p = p * r + real(c[9])
        p = p * r + real(c[8])
        p = p * r + real(c[7])
    else:
        p = real(c[7])
    p = p * r + real(c[6])
    p = p * r + real(c[5])
    p = p * r + real(c[4])
    p = p * r + real(c[3])
    p = p * r + real(c[2])
    return p * (r * r)


def _reduce(x, real):
    """(k, r) with x = k ln 2 + r, k a whole number (as a float), |r| <= ~ln 2 / 2."""
    k = np.floor(x * real(_LOG2E) + real(0.5))
    if real is np.float64:
        return k, (x - k * real(_LN2_HI)) - k * real(_LN2_LO)
    return k, (x - k * real(_LN2_HI_F)) - k * real(_LN2_LO_F)


def _two_to(k, real):
    """2^k for a whole number k (a float) with a normal 2^k, from its exponent bits."""
    if real is np.float64:
        return np.int64((np.int64(k) + np.int64(1023)) << np.int64(52)).view(np.float64)
    return np.int32((np.int32(k) + np.int32(127)) << np.int32(23)).view(np.float32)


def fast_exp(x, real):
    """exp(x) within ~1 ulp: 0 below ln of half the smallest subnormal, inf past ln of the
    largest finite number, NaN for NaN. Where the result is 0 the lane computes exp(0):
    no multiplication underflows (on Intel each costs a ~100-cycle microcode assist, for
    the whole vector), only those whose result is subnormal."""
    low = real(-745.2) if real is np.float64 else real(-104)  # exp rounds to 0 below
    zero = x < low
    xc = min(real(0) if zero else x, real(710) if real is np.float64 else real(89))
    k, r = _reduce(xc, real)
    p = real(1) + (r + _exp_poly(r, real))
    half = np.floor(k * real(0.5))  # two normal factors (the product may be subnormal)
    e = p * _two_to(half, real) * _two_to(k - half, real)
    return real(0) if zero else (e if x == x else x)


def fast_expm1(x, real):
    """exp(x) - 1 within ~1 ulp (relative, also for |x| near 0): -1 below -60 (-30 in
    float32), inf past ln of the largest finite number, NaN for NaN. 2^k (1 + q) - 1 =
    2^k q + (2^k - 1), q = expm1(r), with k = 0 for |x| <= ln 2 / 2 (fdlibm's s_expm1.c)."""
    if real is np.float64:
        xc = min(max(x, real(-60)), real(710))
        big, kmax = real(709), real(1023)
    else:
        xc = min(max(x, real(-30)), real(89))
        big, kmax = real(88), real(127)
    k, r = _reduce(xc, real)
    small = abs(xc) <= real(0.34657359027997264)
    r = xc if small else r
    k = real(0) if small else k
    q = r + _exp_poly(r, real)
    s = _two_to(min(k, kmax), real)  # (normal: where k > kmax, xc > big)
    half = np.floor(k * real(0.5))
    large = (real(1) + q) * _two_to(half, real) * _two_to(k - half, real)
    e = large if xc > big else s * q + (s - real(1))
    return e if x == x else x


def fast_log(x, real):
    """log(x) within ~1 ulp: -inf at 0, NaN below 0 and for NaN, inf at inf; subnormal x
    included."""
    if real is np.float64:
        tiny = x < real(2.2250738585072014e-308)
        xs = x * real(18014398509481984.0) if tiny else x  # 2^54
        ix = np.float64(xs).view(np.int64) + np.int64(0x3FF00000 - 0x3FE6A09E) * np.int64(1 << 32)
        k = (ix >> np.int64(52)) - np.int64(1023)
        m = np.int64((ix & np.int64(0x000FFFFFFFFFFFFF))
                     + np.int64(0x3FE6A09E) * np.int64(1 << 32)).view(np.float64)
        dk = real(k) - (real(54) if tiny else real(0))
        f = m - real(1)
        s = f / (real(2) + f)
        z = s * s
        w = z * z
        lg1, lg2, lg3, lg4, lg5, lg6, lg7 = _LG
        t1 = w * (real(lg2) + w * (real(lg4) + w * real(lg6)))
        t2 = z * (real(lg1) + w * (real(lg3) + w * (real(lg5) + w * real(lg7))))
        hfsq = real(0.5) * f * f
        v = dk * real(_LN2_HI) - ((hfsq - (s * (hfsq + t1 + t2) + dk * real(_LN2_LO))) - f)
    else:
        tiny = x < real(1.1754943508222875e-38)
        xs = x * real(33554432.0) if tiny else x  # 2^25
        ix = np.float32(xs).view(np.int32) + np.int32(0x3F800000 - 0x3F3504F3)
        k = (ix >> np.int32(23)) - np.int32(127)
        m = np.int32((ix & np.int32(0x007FFFFF)) + np.int32(0x3F3504F3)).view(np.float32)
        dk = real(k) - (real(25) if tiny else real(0))
        f = m - real(1)
        s = f / (real(2) + f)
        z = s * s
        w = z * z
        lg1, lg2, lg3, lg4 = _LG_F
        t1 = w * (real(lg2) + w * real(lg4))
        t2 = z * (real(lg1) + w * real(lg3))
        hfsq = real(0.5) * f * f
        v = (s * (hfsq + t1 + t2) + dk * real(_LOG_LN2_LO_F) - hfsq + f
             + dk * real(_LOG_LN2_HI_F))
    finite = (x > real(0)) & (x < real(np.inf))
    return v if finite else (-real(np.inf) if x == real(0) else (x if x > real(0) else
                                                               real(np.nan)))


def fast_pow(x, y, real):
    """x^y = exp(y log x) for x >= 0 (0^y: 0 for y > 0, inf for y < 0; NaN for x < 0):
    within ~(1 + 3 |y ln x|) ulp (the rounding of log x and of y log x, times y log x,
    which libm's pow avoids by carrying extra digits)."""
    return fast_exp(y * fast_log(x, real), real)


_ASIN_P = (1.66666666666666657415e-01, -3.25565818622400915405e-01, 2.01212532134862925881e-01,
           -4.00555345006794114027e-02, 7.91534994289814532176e-04, 3.47933107596021167570e-05)
_ASIN_Q = (-2.40339491173441421878e+00, 2.02094576023350569471e+00,
           -6.88283971605453293030e-01, 7.70381505559019352791e-02)


def asin_rational(z, real):
    """R(z) of fdlibm's asin/acos (e_asin.c, Sun Microsystems 1993): asin(x) = x + x R(x²)
    on [0, 1/2]."""
    p0, p1, p2, p3, p4, p5 = _ASIN_P
    q1, q2, q3, q4 = _ASIN_Q
    p = z * (real(p0) + z * (real(p1) + z * (real(p2) + z * (real(p3) + z * (real(p4)
                                                                             + z * real(p5))))))
    return p / (real(1) + z * (real(q1) + z * (real(q2) + z * (real(q3) + z * real(q4)))))


def acos01(x, real):
    """acos(x) for x in [0, 1] as fdlibm computes it (π/2 - asin(x) to 1/2, 2 asin(sqrt((1 -
    x)/2)) above; within 1 ulp of np.arccos in float64), in arithmetic and one sqrt, so that a
    loop calling it vectorizes (libm's acos does not)."""
    small = real(np.pi / 2) - (x + x * asin_rational(x * x, real))
    z = (real(1) - x) * real(0.5)
    s = np.sqrt(z)
    large = real(2) * (s + s * asin_rational(z, real))
    return small if x <= real(0.5) else large


def fast_acos(x, real):
    """acos(x) for x in [-1, 1] (π - acos(-x) below 0; NaN outside [-1, 1] and for NaN)."""
    a = acos01(abs(x), real)
    return a if x >= real(0) else real(np.pi) - a


def fast_polar_angle(s, c, real):
    """atan2(s, c) of a unit vector's s = sin θ >= 0 and c = cos θ (s² + c² = 1 within
    rounding; :func:`brdfkit.terms.namespace.polar_angle`), as fdlibm's asin and acos
    (e_asin.c, e_acos.c) split the circle: asin(s) where s <= 1/2 (θ <= 30° or >= 150°, where
    acos(c) would lose θ's digits), π/2 - asin(c) where |c| <= 1/2, else 2 asin(sqrt((1 -
    |c|)/2)); each an asin of an argument u with u² <= 1/4, u + u R(u²), so that one rational
    (one division) and one square root serve every lane, and a loop calling it vectorizes."""
    ac = abs(c)
    axis = s <= real(0.5)
    equator = (ac <= real(0.5)) & (s > real(0.5))
    w = np.sqrt(max(real(1) - ac, real(0)) * real(0.5))
    u = s if axis else (c if equator else w)
    a = u + u * asin_rational(u * u, real)
    twice = a if axis else real(2) * a
    return real(np.pi / 2) - a if equator else (twice if c > real(0) else real(np.pi) - twice)


# fdlibm's s_erf.c (Sun Microsystems 1993), each tuple from its constant term up
_ERX = 8.45062911510467529297e-01
_ERF_PP = (1.28379167095512558561e-01, -3.25042107247001499370e-01,
           -2.84817495755985104766e-02, -5.77027029648944159157e-03,
           -2.37630166566501626084e-05)
_ERF_QQ = (1.0, 3.97917223959155352819e-01, 6.50222499887672944485e-02,
           5.08130628187576562776e-03, 1.32494738004321644526e-04,
           -3.96022827877536812320e-06)
_ERF_PA = (-2.36211856075265944077e-03, 4.14856118683748331666e-01,
           -3.72207876035701323847e-01, 3.18346619901161753674e-01,
           -1.10894694282396677476e-01, 3.54783043256182359371e-02,
           -2.16637559486879084300e-03)
_ERF_QA = (1.0, 1.06420880400844228286e-01, 5.40397917702171048937e-01,
           7.18286544141962662868e-02, 1.26171219808761642112e-01,
           1.36370839120290507362e-02, 1.19844998467991074170e-02)
_ERFC_RA = (-9.86494403484714822705e-03, -6.93858572707181764372e-01,
            -1.05586262253232909814e+01, -6.23753324503260060396e+01,
            -1.62396669462573470355e+02, -1.84605092906711035994e+02,
            -8.12874355063065934246e+01, -9.81432934416914548592e+00)
_ERFC_SA = (1.0, 1.96512716674392571292e+01, 1.37657754143519042600e+02,
            4.34565877475229228821e+02, 6.45387271733267880336e+02,
            4.29008140027567833386e+02, 1.08635005541779435134e+02,
            6.57024977031928170135e+00, -6.04244152148580987438e-02)
_ERFC_RB = (-9.86494292470009928597e-03, -7.99283237680523006574e-01,
            -1.77579549177547519889e+01, -1.60636384855821916062e+02,
            -6.37566443368389627722e+02, -1.02509513161107724954e+03,
            -4.83519191608651397019e+02)
_ERFC_SB = (1.0, 3.03380607434824582924e+01, 3.25792512996573918826e+02,
            1.53672958608443695994e+03, 3.19985821950859553908e+03,
            2.55305040643316442583e+03, 4.74528541206955367215e+02,
            -2.24409524465858183362e+01)


def horner(t, c, real):
    """c[0] + c[1] t + c[2] t² + … (Horner) for a tuple of constants c."""
    p = real(c[len(c) - 1])
    for j in range(len(c) - 2, -1, -1):
        p = p * t + real(c[j])
    return p


def fast_erfc(x, real):
    """erfc(x) for x >= 0 (NaN for NaN), float64 only, as fdlibm's s_erf.c computes it:
    below 0.84375 1 - (x + x P(x²)/Q(x²)); below 1.25 1 - erx - P(s)/Q(s), s = x - 1; beyond
    exp(-z² - 0.5625) exp((z - x)(z + x) + R(1/x²)/S(1/x²))/x, z = x with its low 32 bits
    cleared (so that z² is exact), R/S fdlibm's (ra, sa) below 1/0.35 and (rb, sb) above;
    0 from ~27.3 (where fdlibm's is below the smallest subnormal) to inf. All branches are
    computed and one is selected, so that a loop calling it vectorizes (libm's erfc does
    not)."""
    y = horner(x * x, _ERF_PP, real) / horner(x * x, _ERF_QQ, real)
    small = (real(1) - (x + x * y) if x < real(0.25)
             else real(0.5) - (x * y + (x - real(0.5))))
    s = x - real(1)
    middle = real(1 - _ERX) - horner(s, _ERF_PA, real) / horner(s, _ERF_QA, real)
    xl = min(max(x, real(1.25)), real(28))  # (1/x² finite where another piece is taken;
    # erfc is 0 from 27.3)
    s = real(1) / (xl * xl)
    far = xl >= real(1 / 0.35)
    r = horner(s, _ERFC_RB, real) if far else horner(s, _ERFC_RA, real)
    q = horner(s, _ERFC_SB, real) if far else horner(s, _ERFC_SA, real)
    z = np.int64(np.float64(xl).view(np.int64) & np.int64(-4294967296)).view(np.float64)
    large = (fast_exp(-z * z - real(0.5625), real)
             * fast_exp((z - xl) * (z + xl) + r / q, real) / xl)
    v = small if x < real(0.84375) else (middle if x < real(1.25) else large)
    return v if x == x else x


FUNCTIONS = (_exp_poly, _reduce, _two_to, fast_exp, fast_expm1, fast_log, fast_pow,
             asin_rational, acos01, fast_acos, fast_polar_angle, horner, fast_erfc)
"""Every function of this module, in the order a kernel passes them to ``compile_kernels``'s
``inline`` (each calls only those before it)."""


@functools.cache
def inline():
    """(name, numba function) pairs of :data:`FUNCTIONS`, compiled for inlining over one
    namespace (so they call each other by name): pass them in ``compile_kernels``'s
    ``inline`` (it binds each by its name in the kernel's namespace, and the kernel's cache
    name carries this file's digest)."""
    from brdfkit.parallel import _numba

    numba = _numba()
    env = dict(globals())
    for f in FUNCTIONS:
        env[f.__name__] = numba.njit(inline="always", error_model="numpy")(
            types.FunctionType(f.__code__, env, f.__name__, f.__defaults__))
    return tuple((f.__name__, env[f.__name__]) for f in FUNCTIONS)
