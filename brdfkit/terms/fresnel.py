"""Fresnel reflectance: Schlick, exact dielectric, exact conductor.

``cos_theta_i`` is the cosine between the incident direction and the
(micro)normal, shape ``(...,)``. A scalar η (or F0) gives ``(...,)``; a
spectral one of shape ``(nb,)`` gives ``(..., nb)``.

- ``schlick``: Schlick 1994, "An Inexpensive BRDF Model for Physically-based
  Rendering" (CGF 13(3)), F = F0 + (1 - F0)(1 - cos θ)⁵.
- ``dielectric``: unpolarized (Rs + Rp)/2 of the Fresnel equations for a real
  relative index η = η_t/η_i (Born & Wolf §1.5; pbrt-v4 ``FrDielectric``);
  a negative cosine means incidence from inside (η → 1/η); total internal
  reflection gives 1. ``dielectric_polarized`` returns (Rs, Rp).
- ``conductor``: the same equations with a complex η = n + ik, written in real
  arithmetic with a² + b² = |η² - sin²θi| (pbrt-v3 ``FrConductor``, the form of
  Mitsuba 3's ``fresnel_conductor``; algebraically pbrt-v4's complex
  ``FrComplex``). η may be a material name, looked up with
  :func:`brdfkit.spectral.optical.complex_ior_on` on the given bands.

Each reflectance is written once, as an elementwise formula of cos θ in [0, 1]
(``schlick_reflectance``, ``dielectric_rs_rp``, ``conductor_reflectance``): it
runs on numpy arrays here and, compiled by numba, on scalars inside the fused
microfacet kernel (:mod:`brdfkit.models.kernels`). The formulas use only
arithmetic, ``np.sqrt`` and ``np.maximum``, so both readings agree, and pass
every constant through ``real``, the float type of the result (numba types a
bare ``0.5`` as float64, which would turn float32 arithmetic into float64).
"""

from __future__ import annotations

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.spectral.optical import complex_ior_on


def _spectral(cos_theta, value, dtype=np.float64):
    cos_theta = np.asarray(cos_theta, dtype=np.float64)
    value = np.asarray(value, dtype=dtype)
    if value.ndim > 1:
        raise BRDFKitError(
            f"a spectral Fresnel parameter must be a scalar or (nb,), got shape {value.shape}"
        )
    if value.ndim == 1:
        cos_theta = cos_theta[..., None]
    return cos_theta, value


# elementwise formulas, cos θ in [0, 1] (numpy arrays or numba scalars) --------------------
def schlick_reflectance(c, f0, real=np.float64):
    """F0 + (1 - F0)(1 - c)⁵."""
    m = real(1) - c
    m2 = m * m
    return f0 + (real(1) - f0) * (m2 * m2 * m)


def dielectric_rs_rp(c, eta, real=np.float64):
    """(Rs, Rp) for a real η > 0; total internal reflection (cos θt = 0) gives 1, 1.
    c is kept above 1e-30 so that grazing incidence with η ≤ 1 is 1 and not 0/0."""
    c = np.maximum(c, real(1e-30))
    sin2_t = (real(1) - c * c) / (eta * eta)
    ct = np.sqrt(np.maximum(real(0), real(1) - sin2_t))
    rs = (c - eta * ct) / (c + eta * ct)
    rp = (eta * c - ct) / (eta * c + ct)
    return rs * rs, rp * rp


def conductor_reflectance(c, n, k, real=np.float64):
    """(Rs + Rp) / 2 for η = n + ik (pbrt-v3 ``FrConductor``), with its two quotients
    Rs = (t1 - t2)/(t1 + t2) and Rp = Rs (t3 - t4)/(t3 + t4) taken as one:
    (Rs + Rp)/2 = Rs t3/(t3 + t4). c is kept above 1.1e-19 so that c² stays a normal
    float32 (else η = 1 at grazing incidence is 0/0); F changes there by under 1e-18."""
    c = np.maximum(c, real(1.1e-19))
    c2 = c * c
    s2 = real(1) - c2
    n2 = n * n
    t0 = n2 - k * k - s2
    a2b2 = np.sqrt(t0 * t0 + real(4) * n2 * k * k)
    a = np.sqrt(np.maximum(real(0), real(0.5) * (a2b2 + t0)))
    t1 = a2b2 + c2
    t2 = real(2) * c * a
    t3 = c2 * a2b2 + s2 * s2
    return (t1 - t2) * t3 / ((t1 + t2) * (t3 + t2 * s2))


# checked parameters ---------------------------------------------------------------------
def dielectric_index(eta) -> np.ndarray:
    """``eta`` as a float array, refused unless every entry is positive and finite."""
    eta = np.asarray(eta, dtype=np.float64)
    if np.any(~np.isfinite(eta)) or np.any(eta <= 0):
        raise BRDFKitError(f"a dielectric index of refraction must be positive, got {eta}")
    return eta


def conductor_index(eta, k=0.0, bands=None) -> tuple[np.ndarray, np.ndarray]:
    """(n, k) float arrays of η = ``eta`` + i ``k`` (see :func:`conductor`), refused
    unless n > 0 and k >= 0."""
    if isinstance(eta, str):
        if bands is None:
            raise BRDFKitError(f"conductor {eta!r}: a material name needs bands to look up n, k")
        if np.any(np.asarray(k) != 0):
            raise BRDFKitError("conductor: give either a material name or k, not both")
        eta = complex_ior_on(eta, bands)
    eta = np.asarray(eta, dtype=np.complex128) + 1j * np.asarray(k)
    if np.any(~np.isfinite(eta)) or np.any(eta.real <= 0) or np.any(eta.imag < 0):
        raise BRDFKitError(f"a conductor index n + ik needs n > 0 and k >= 0, got {eta}")
    return eta.real.copy(), eta.imag.copy()


# the array API --------------------------------------------------------------------------
def schlick(cos_theta, f0) -> np.ndarray:
    """Schlick's approximation with (spectral) normal-incidence reflectance ``f0``."""
    c, f0 = _spectral(cos_theta, f0)
    return schlick_reflectance(np.clip(c, 0.0, 1.0), f0)


def _oriented(cos_theta_i, eta):
    """|cos θi| and η, with η → 1/η where the cosine is negative (incidence from inside)."""
    c, eta = _spectral(cos_theta_i, eta)
    eta = dielectric_index(eta)
    return np.minimum(np.abs(c), 1.0), np.where(c < 0, 1 / eta, eta)


def dielectric_polarized(cos_theta_i, eta) -> tuple[np.ndarray, np.ndarray]:
    """(Rs, Rp) for a real relative index ``eta`` (scalar or (nb,))."""
    return dielectric_rs_rp(*_oriented(cos_theta_i, eta))


def dielectric(cos_theta_i, eta) -> np.ndarray:
    """Unpolarized dielectric reflectance (total internal reflection gives 1)."""
    rs, rp = dielectric_rs_rp(*_oriented(cos_theta_i, eta))
    return 0.5 * (rs + rp)


def conductor(cos_theta_i, eta, k=0.0, bands=None) -> np.ndarray:
    """Unpolarized reflectance for η = ``eta`` + i ``k``.

    ``eta`` is a number, a complex number, an (nb,) array, or a material name
    (then ``bands`` is required and ``k`` must stay 0). Cosines are clipped to
    [0, 1].
    """
    n, k = conductor_index(eta, k, bands)
    c, n = _spectral(cos_theta_i, n)
    with np.errstate(divide="ignore", invalid="ignore"):  # 0/0 only for η = 1 at grazing
        return conductor_reflectance(np.clip(c, 0.0, 1.0), n, k)
