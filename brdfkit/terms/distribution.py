"""Microfacet normal distributions D(h), Smith Λ(w), and microfacet-normal sampling.

Directions are local-frame unit vectors ``(..., 3)`` (z = normal, x = the
``alpha_u`` axis, y = the ``alpha_v`` axis); every result is ``(...,)``.
Each D is normalized so that ∫ D(h) (n·h) dω_h = 1 and is 0 for h.z <= 0.

- ``beckmann``: Beckmann 1963 as written by Walter et al. 2007, "Microfacet
  Models for Refraction through Rough Surfaces" (EGSR), eq. 25, anisotropic
  form of Heitz 2014 (JCGT 3(2)) eq. 84:
  D = exp(-(x²/αu² + y²/αv²)/z²) / (π αu αv z⁴).
  Λ exact (Walter eq. 27 with a = 1/(α tan θ), α the roughness projected on
  the azimuth of w): Λ = (erf(a) - 1)/2 + exp(-a²)/(2a√π). With
  ``g1="walter2007"`` G1 = 1/(1 + Λ) is Walter's rational fit (eq. 27,
  < 0.35 % error, the one Mitsuba 3 uses): (3.535a + 2.181a²)/(1 + 2.276a
  + 2.577a²) for a < 1.6, else 1; Λ is then 1/G1 - 1.
- ``ggx``: Trowbridge & Reitz 1975 / Walter et al. 2007 eq. 33, anisotropic
  form of Heitz 2014 eq. 85: D = 1/(π αu αv (x²/αu² + y²/αv² + z²)²);
  Λ = (-1 + sqrt(1 + α² tan² θ))/2 (Heitz 2014 eq. 86), exact.
- ``blinn``: Blinn 1977 power cosine, D = (n+2)/(2π) cos^n θh, isotropic
  only; the exponent follows from α by Walter 2007 eq. 30, n = 2/α² - 2
  (``Blinn.from_exponent(n)`` gives α = sqrt(2/(n+2))). Blinn has no
  closed-form Smith Λ: as Walter 2007 suggests, Λ is the Beckmann Λ of the
  same α, so the Smith identity holds only approximately.
- ``gaussian``: the facet-angle Gaussian of Torrance & Sparrow 1967,
  D = C exp(-(θh/m)²), isotropic only, parameter α = m (radians). C makes
  π C ∫₀^{π/2} exp(-(θ/m)²) sin 2θ dθ = 1; the integral has the closed form
  m F(m) - m (√π/2) Im[exp(-x² + iπ) w(m + ix)], x = π/(2m), with Dawson's F
  and the Faddeeva w (complete the square in exp(-(θ/m)² + 2iθ)). Λ is the
  Beckmann Λ of α = m (θ ≈ tan θ for small slopes), approximate as for Blinn.

Anisotropy: Beckmann and GGX are stretch-invariant (Heitz 2014 §5), so their
anisotropic Λ and visible sampling are exact. The Blinn and Gaussian lobes
are functions of the angle θh alone; an elliptical version is not a stretch of
them and has no Smith Λ, so they are isotropic only.

Sampling (``sample(wo, u)`` with u uniform ``(..., 2)`` and wo above the horizon,
density ``pdf(wo, h)``):
- GGX: visible normals, Heitz 2018, "Sampling the GGX Distribution of Visible
  Normals" (JCGT 7(4)), listing 1.
- Beckmann: visible normals, Heitz & d'Eon 2014 (EGSR) with the numerical
  inversion of Jakob 2014, "An Improved Visible Normal Sampling Routine for
  the Beckmann Distribution", as Mitsuba 3 implements it (Newton in the erf
  domain; 6 steps here, Mitsuba takes 3).
- Blinn and Gaussian: h drawn from D(h) (n·h), independent of wo (Blinn:
  cos θh = u^{1/(n+2)}; Gaussian: Newton on its closed-form CDF).
The visible-normal density is D_wo(h) = G1(wo, h) max(0, wo·h) D(h) / cos θo
(Heitz 2014 eq. 38); ``pdf_visible`` evaluates it for every distribution.

D and Λ are written once, as elementwise formulas (``ggx_d``, ``beckmann_d``,
``blinn_d``, ``gaussian_d``, ``ggx_lambda``, ``beckmann_lambda``,
``beckmann_lambda_walter``). Every D formula has the signature
D(x, y, z, c0, c1, real), of the components of a unit h with z > 0 and two
constants that its distribution computes once for its roughness
(``Distribution.constants()``); every Λ formula is Λ(t, real), of
t = α² tan² θ >= 0. Both pass every constant through ``real``, the float type
of the result. A distribution is a :class:`Distribution` subclass naming its
``d_formula`` and ``lambda_formulas``, registered with
:func:`register_distribution`. The classes read the formulas on numpy arrays,
and the fused microfacet kernel (:mod:`brdfkit.models.kernels`) compiles them
with numba on scalars, as :mod:`brdfkit.terms.fresnel` does for F, dispatching
over :func:`formulas` of the registry (every distinct D and Λ formula of the
registered distributions).
"""

from __future__ import annotations

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.geometry import dot, normalize
from brdfkit.terms.namespace import dawsn, erf, erfinv, exp, polar_angle, wofz

SQRT_PI = np.sqrt(np.pi)
BECKMANN_G1 = ("exact", "walter2007")


# elementwise formulas (numpy arrays or numba scalars) -------------------------------------
# Every D formula has one signature, D(x, y, z, c0, c1, real), of a unit h = (x, y, z) with
# z > 0 and two constants that its distribution computes once (``Distribution.constants``);
# every Λ formula is Λ(t, real) of t = α² tan² θ. The fused kernel relies on nothing else.
def ggx_d(x, y, z, inv_au, inv_av, real=np.float64):
    """1 / (π αu αv (x²/αu² + y²/αv² + z²)²) with c0, c1 = 1/αu, 1/αv."""
    sx, sy = x * inv_au, y * inv_av
    s = sx * sx + sy * sy + z * z
    return real(1 / np.pi) * inv_au * inv_av / (s * s)


def beckmann_d(x, y, z, inv_au, inv_av, real=np.float64):
    """exp(-(x²/αu² + y²/αv²)/z²) / (π αu αv z⁴) with c0, c1 = 1/αu, 1/αv. z² is kept
    above 1e-18 (D is 0 there in float64 too) so that z⁴ cannot underflow to 0/0 in float32."""
    sx, sy = x * inv_au, y * inv_av
    z2 = np.maximum(z * z, real(1e-18))
    return exp(-(sx * sx + sy * sy) / z2) * (inv_au * inv_av) / (real(np.pi) * z2 * z2)


def blinn_d(x, y, z, exponent, unused, real=np.float64):
    """(n + 2)/(2π) cos^n θh with c0 = n, ln cos θh = log1p(-sin²θh)/2 from x² + y², so that
    a sharp lobe (n = 2/α² - 2) does not amplify the rounding of z near 1."""
    return (exponent + real(2)) * real(0.5 / np.pi) * np.exp(
        exponent * real(0.5) * np.log1p(-(x * x + y * y)))


def gaussian_d(x, y, z, m, norm, real=np.float64):
    """C exp(-(θh/m)²) with c0, c1 = m, C, and θh = atan2(sin, cos) (accurate near θh = 0,
    where arccos(z) is not; :func:`brdfkit.terms.namespace.polar_angle`)."""
    t = polar_angle(np.sqrt(x * x + y * y), z) / m
    return norm * exp(-t * t)


def ggx_lambda(t, real=np.float64):
    """GGX Λ = (sqrt(1 + t) - 1)/2 of t = α² tan² θ."""
    return real(0.5) * (np.sqrt(real(1) + t) - real(1))


def beckmann_lambda(t, real=np.float64):
    """Exact Beckmann Λ = (erf(a) - 1)/2 + exp(-a²)/(2a√π), a = 1/sqrt(t) (0 at t = 0)."""
    a = real(1) / np.sqrt(t)
    return real(0.5) * (erf(a) - real(1)) + np.exp(-a * a) * real(0.5 / SQRT_PI) / a


def beckmann_lambda_walter(t, real=np.float64):
    """Λ = 1/G1 - 1 of Walter 2007's rational G1, a = 1/sqrt(t): 0 for a >= 1.6."""
    a = real(1) / np.sqrt(t)
    b = np.minimum(a, real(1.6))  # keeps t = 0 (a = inf) finite before the cut
    lam = (real(1) - real(1.259) * b + real(0.396) * b * b) / (real(3.535) * b
                                                                + real(2.181) * b * b)
    return lam * real(a < real(1.6))


def _positive(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise BRDFKitError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(v) or v <= 0:
        raise BRDFKitError(f"{name} must be a positive finite number, got {value!r}")
    return v


class Distribution:
    """Base of the microfacet distributions; see the module doc.

    A distribution is its elementwise formulas and their constants: ``d_formula``
    (D of a unit h, :data:`D(x, y, z, c0, c1, real)`), ``constants()`` (c0, c1 for this
    roughness) and ``lambda_formulas`` (Λ(t) by the name of its form). :meth:`D` and
    :meth:`lambda_` read them on numpy arrays and the fused kernel compiles them, so a new
    distribution is a subclass registered with :func:`register_distribution`.
    """

    name = ""
    anisotropic = False
    visible_sampling = False
    d_formula = None
    lambda_formulas: dict = {}

    def __init__(self, alpha_u, alpha_v=None, g1: str = "exact"):
        self.alpha_u = _positive("alpha_u", alpha_u)
        self.alpha_v = self.alpha_u if alpha_v is None else _positive("alpha_v", alpha_v)
        if self.alpha_v != self.alpha_u and not self.anisotropic:
            raise BRDFKitError(
                f"the {self.name} distribution is isotropic only: alpha_u and alpha_v must be equal"
            )
        if g1 not in BECKMANN_G1:
            raise BRDFKitError(f"unknown Beckmann G1 form {g1!r}; choose one of {BECKMANN_G1}")
        self.g1 = g1
        self.lambda_formula = self.lambda_formulas.get(g1, self.lambda_formulas["exact"])

    def __repr__(self) -> str:
        return f"{type(self).__name__}(alpha_u={self.alpha_u:g}, alpha_v={self.alpha_v:g})"

    def constants(self) -> tuple[float, float]:
        """(c0, c1) of ``d_formula`` for this roughness."""
        raise NotImplementedError

    def _alpha2_tan2(self, w) -> np.ndarray:
        """α² tan² θ of w, α projected on w's azimuth: (αu² x² + αv² y²) / z²."""
        w = np.asarray(w, dtype=np.float64)
        with np.errstate(divide="ignore", invalid="ignore"):
            xy = (self.alpha_u * w[..., 0]) ** 2 + (self.alpha_v * w[..., 1]) ** 2
            return xy / w[..., 2] ** 2

    def D(self, h) -> np.ndarray:
        """D(h), 0 for h.z <= 0."""
        h = np.asarray(h, dtype=np.float64)
        z = h[..., 2]
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            d = type(self).d_formula(h[..., 0], h[..., 1], z, *self.constants())
        return np.where(z > 0, d, 0.0)

    def lambda_(self, w) -> np.ndarray:
        """Smith Λ(w)."""
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            return self.lambda_formula(self._alpha2_tan2(w))

    def G1(self, w, h) -> np.ndarray:
        """Smith masking 1/(1 + Λ(w)) with χ+((w·h)(w·n)) (no back-facing microfacets)."""
        w = np.asarray(w, dtype=np.float64)
        facing = dot(w, h) * w[..., 2] > 0
        return np.where(facing, 1.0 / (1.0 + self.lambda_(w)), 0.0)

    def pdf_visible(self, wo, h) -> np.ndarray:
        """D_wo(h) = G1(wo, h) max(0, wo·h) D(h) / cos θo (0 for wo at or below the horizon)."""
        wo = np.asarray(wo, dtype=np.float64)
        with np.errstate(divide="ignore", invalid="ignore"):
            p = self.G1(wo, h) * np.maximum(dot(wo, h), 0.0) * self.D(h) / wo[..., 2]
        return np.where(wo[..., 2] > 0, p, 0.0)

    def sample(self, wo, u) -> np.ndarray:
        """A microfacet normal for uniform ``u`` (..., 2); its density is :meth:`pdf`."""
        raise NotImplementedError

    def pdf(self, wo, h) -> np.ndarray:
        """Solid-angle density of :meth:`sample` at h."""
        raise NotImplementedError


DISTRIBUTIONS: dict[str, type[Distribution]] = {}
"""The registered distributions by name: the ``microfacet`` model's choices and the
formulas the fused kernel compiles (:func:`formulas`)."""


def register_distribution(cls: type[Distribution]) -> type[Distribution]:
    """Class decorator: make a distribution available by its ``name``."""
    if not cls.name or cls.name in DISTRIBUTIONS:
        raise BRDFKitError(f"distribution name {cls.name!r} is empty or registered twice")
    DISTRIBUTIONS[cls.name] = cls
    return cls


def formulas() -> tuple[tuple, tuple]:
    """(every distinct D formula, every distinct Λ formula) of the registered
    distributions, in registration order: what the fused kernel dispatches over."""
    d = tuple(dict.fromkeys(cls.d_formula for cls in DISTRIBUTIONS.values()))
    lam = tuple(dict.fromkeys(f for cls in DISTRIBUTIONS.values()
                              for f in cls.lambda_formulas.values()))
    return d, lam


class _Stretched(Distribution):
    """Beckmann and GGX: anisotropic, visible-normal sampling by stretching wo."""

    anisotropic = True
    visible_sampling = True

    def constants(self):
        return 1.0 / self.alpha_u, 1.0 / self.alpha_v

    def sample(self, wo, u):
        return self.sample_visible(wo, u)

    def pdf(self, wo, h):
        return self.pdf_visible(wo, h)

    def sample_visible(self, wo, u) -> np.ndarray:
        raise NotImplementedError


@register_distribution
class Beckmann(_Stretched):
    """Beckmann distribution; ``g1`` is ``"exact"`` (erf) or ``"walter2007"`` (rational fit)."""

    name = "beckmann"
    d_formula = staticmethod(beckmann_d)
    lambda_formulas = {"exact": beckmann_lambda, "walter2007": beckmann_lambda_walter}

    def sample_visible(self, wo, u):
        """Jakob 2014's inversion of the α = 1 visible-slope distribution, stretched."""
        wo = np.asarray(wo, dtype=np.float64)
        u = np.clip(np.asarray(u, dtype=np.float64), 1e-6, 1 - 1e-6)
        ws = normalize(wo * np.array([self.alpha_u, self.alpha_v, 1.0]))
        cos_t = ws[..., 2]
        r = np.hypot(ws[..., 0], ws[..., 1])
        cos_p = np.where(r > 0, ws[..., 0] / np.where(r > 0, r, 1), 1.0)
        sin_p = np.where(r > 0, ws[..., 1] / np.where(r > 0, r, 1), 0.0)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            tan_t = np.sqrt(np.maximum(0.0, 1 - cos_t * cos_t)) / cos_t
            cot_t = 1.0 / tan_t
            top = erf(cot_t)
            # CDF of the first slope in the erf domain x = erf(slope): 1 + x + tanθ e^{-s²}/√π,
            # normalized by its value at x = erf(cot θ).
            target = u[..., 0] * (1 + top + tan_t * np.exp(-cot_t * cot_t) / SQRT_PI)
            x = top - (top + 1) * erf(np.sqrt(-np.log(u[..., 0])))
            for _ in range(6):
                s = erfinv(x)
                value = 1 + x + tan_t * np.exp(-s * s) / SQRT_PI - target
                x = np.clip(x - value / (1 - s * tan_t), -1 + 1e-12, top)
            sx = erfinv(x)
        sy = erfinv(2 * u[..., 1] - 1)
        mx = (cos_p * sx - sin_p * sy) * self.alpha_u
        my = (sin_p * sx + cos_p * sy) * self.alpha_v
        return normalize(np.stack([-mx, -my, np.ones_like(mx)], -1))


@register_distribution
class GGX(_Stretched):
    """GGX / Trowbridge-Reitz distribution (its Λ is exact; ``g1`` is ignored)."""

    name = "ggx"
    d_formula = staticmethod(ggx_d)
    lambda_formulas = {"exact": ggx_lambda}

    def sample_visible(self, wo, u):
        """Heitz 2018, listing 1: uniform disk on the stretched hemisphere, projected."""
        wo = np.asarray(wo, dtype=np.float64)
        u = np.asarray(u, dtype=np.float64)
        vh = normalize(wo * np.array([self.alpha_u, self.alpha_v, 1.0]))
        lensq = vh[..., 0] ** 2 + vh[..., 1] ** 2
        inv = np.where(lensq > 0, 1 / np.sqrt(np.where(lensq > 0, lensq, 1)), 0.0)
        t1 = np.stack([-vh[..., 1] * inv, vh[..., 0] * inv, np.zeros_like(inv)], -1)
        t1 = np.where((lensq > 0)[..., None], t1, np.array([1.0, 0.0, 0.0]))
        t2 = np.cross(vh, t1)
        r = np.sqrt(u[..., 0])
        phi = 2 * np.pi * u[..., 1]
        p1, p2 = r * np.cos(phi), r * np.sin(phi)
        s = 0.5 * (1 + vh[..., 2])
        p2 = (1 - s) * np.sqrt(np.maximum(0.0, 1 - p1 * p1)) + s * p2
        p3 = np.sqrt(np.maximum(0.0, 1 - p1 * p1 - p2 * p2))
        nh = p1[..., None] * t1 + p2[..., None] * t2 + p3[..., None] * vh
        return normalize(np.stack([self.alpha_u * nh[..., 0], self.alpha_v * nh[..., 1],
                                   np.maximum(nh[..., 2], 0.0)], -1))


class _AngleLobe(Distribution):
    """Blinn and Gaussian: isotropic lobes in θh, Beckmann Λ of the same α, D cos θh sampling."""

    lambda_formulas = Beckmann.lambda_formulas

    def pdf(self, wo, h):
        h = np.asarray(h, dtype=np.float64)
        return self.D(h) * np.maximum(h[..., 2], 0.0)

    def sample(self, wo, u):
        u = np.asarray(u, dtype=np.float64)
        theta = self._theta_from_cdf(u[..., 0])
        phi = 2 * np.pi * u[..., 1]
        s = np.sin(theta)
        return np.stack([s * np.cos(phi), s * np.sin(phi), np.cos(theta)], -1)

    def _theta_from_cdf(self, u) -> np.ndarray:
        raise NotImplementedError


@register_distribution
class Blinn(_AngleLobe):
    """Blinn 1977 power-cosine lobe, exponent n = 2/α² - 2 (Walter 2007 eq. 30)."""

    name = "blinn"
    d_formula = staticmethod(blinn_d)

    def __init__(self, alpha_u, alpha_v=None, g1: str = "exact"):
        super().__init__(alpha_u, alpha_v, g1)
        self.exponent = 2.0 / self.alpha_u**2 - 2.0

    @classmethod
    def from_exponent(cls, n, g1: str = "exact") -> Blinn:
        n = float(n)
        if not np.isfinite(n) or n <= -2:
            raise BRDFKitError(f"the Blinn exponent must be a finite number > -2, got {n!r}")
        return cls(np.sqrt(2.0 / (n + 2.0)), g1=g1)

    def constants(self):
        return self.exponent, 0.0

    def _theta_from_cdf(self, u):
        # P(cos θ >= c) = 1 - c^{n+2}, so cos θ = (1 - u)^{1/(n+2)}.
        return np.arccos((1 - u) ** (1 / (self.exponent + 2)))


@register_distribution
class Gaussian(_AngleLobe):
    """Torrance & Sparrow 1967 Gaussian of the facet angle, D = C exp(-(θh/m)²), m = α."""

    name = "gaussian"
    d_formula = staticmethod(gaussian_d)

    def __init__(self, alpha_u, alpha_v=None, g1: str = "exact"):
        super().__init__(alpha_u, alpha_v, g1)
        self.m = self.alpha_u
        self.norm = 1.0 / (np.pi * self._integral(np.pi / 2))

    def constants(self):
        return self.m, self.norm

    def _integral(self, theta):
        """∫₀^θ exp(-(t/m)²) sin 2t dt in closed form (see the module doc)."""
        m = self.m
        x = np.asarray(theta, dtype=np.float64) / m
        with np.errstate(under="ignore"):
            tail = np.imag(np.exp(-x * x + 2j * np.asarray(theta)) * wofz(m + 1j * x))
        return m * dawsn(m) - m * 0.5 * SQRT_PI * tail

    def _theta_from_cdf(self, u):
        """Invert the closed-form CDF: a tabulated guess, then Newton kept inside its cell."""
        grid = np.linspace(0.0, min(np.pi / 2, 10 * self.m), 1025)
        cdf = np.pi * self.norm * self._integral(grid)
        cell = np.clip(np.searchsorted(cdf, u) - 1, 0, grid.size - 2)
        lo, hi = grid[cell], grid[cell + 1]
        theta = np.interp(u, cdf, grid)
        for _ in range(8):
            slope = np.pi * self.norm * np.exp(-(theta / self.m) ** 2) * np.sin(2 * theta)
            step = np.pi * self.norm * self._integral(theta) - u
            theta = np.clip(theta - np.divide(step, slope, out=np.zeros_like(step),
                                              where=slope > 0), lo, hi)
        return theta


def distribution(name: str, alpha_u, alpha_v=None, g1: str = "exact") -> Distribution:
    """A registered distribution by name (``beckmann``, ``ggx``, ``blinn``, ``gaussian``, or
    one added with :func:`register_distribution`).

    ``g1`` picks the Beckmann Λ (also the one Blinn and Gaussian borrow);
    GGX ignores it.
    """
    cls = DISTRIBUTIONS.get(str(name).strip().lower())
    if cls is None:
        raise BRDFKitError(
            f"unknown microfacet distribution {name!r}; choose one of {', '.join(DISTRIBUTIONS)}"
        )
    return cls(alpha_u, alpha_v, g1=g1)
