"""The modified (energy-normalized) Phong BRDF (the class docstring has the formulas)."""

from __future__ import annotations

import functools

import numpy as np

from brdfkit.geometry.vectors import dot, reflect
from brdfkit.models import pieces
from brdfkit.models.base import BRDFModel
from brdfkit.models.kernels import BLOCK, U, band_factor, not_unit, power, run_pairs
from brdfkit.models.lobes import MirrorLobeSampling, mean_weights, write_bands
from brdfkit.models.registry import register
from brdfkit.parallel import FAST_MATH, compile_kernels
from brdfkit.params import ParameterSpec


@register
class ModifiedPhong(MirrorLobeSampling, BRDFModel):
    """The modified (energy-normalized) Phong BRDF.

    Lewis's physically plausible form of Phong's model [1]_: a Lambertian term plus a cosine
    lobe about the mirror direction, scaled so that the lobe reflects ks at normal incidence.

    Notes
    -----
    As implemented,

        f = kd / π + ks (n+2)/(2π) max(0, R·V)^n,    R = 2 (N·L) N - L.

    The factor (n+2)/(2π) makes the lobe's directional albedo exactly ks at normal
    incidence (∫ cos^n θ cos θ dω = 2π/(n+2)) and at most ks elsewhere (the horizon only
    cuts the lobe). R(L)·V = R(V)·L, so f is symmetric in L and V.

    Sampling, as in E. P. Lafortune & Y. D. Willems, 1994, "Using the Modified Phong
    Reflectance Model for Physically Based Rendering" (report CW197, KU Leuven): the Phong
    lobe about R(V) with density (n+1)/(2π) cos^n α, mixed with cosine-weighted sampling by
    the weights kd : ks (RGB means).
    """

    name = "modified-phong"
    has_diffuse = True
    diffuse_parameter = "kd"
    title = "Modified Phong (Lewis 1994)"
    reference = ("R. R. Lewis, 1994, Making Shaders More Physically Plausible, "
                 "Computer Graphics Forum 13(2)")
    reciprocal = True
    energy_conserving = True
    energy_note = "for kd + ks <= 1 (the lobe's albedo is ks at normal incidence, less elsewhere)"
    normalization = "Lewis 1994: f = kd/pi + ks (n+2)/(2 pi) (R.V)^n, as implemented"
    parameter_specs = (
        ParameterSpec("kd", 0.3, (0.0, 1.0), spectral=True, doc="diffuse albedo"),
        ParameterSpec("ks", 0.5, (0.0, 1.0), spectral=True,
                      doc="specular albedo at normal incidence"),
        ParameterSpec("n", 20.0, (0.01, 1e6), log=True, doc="specular exponent"),
    )

    def _eval(self, wi, wo, bands, p):
        """kd/π + ks (n+2)/(2π) max(0, R·V)^n, the reference form of :meth:`_eval_compiled`."""
        n = p["n"]
        lobe = (n + 2) / (2 * np.pi) * np.maximum(dot(reflect(wi), wo), 0.0) ** n
        return p["kd"] / np.pi + p["ks"] * lobe[..., None]

    def _eval_compiled(self, wi, wo, bands, p):
        real, nb, n = wi.dtype.type, len(bands), p["n"]
        return run_pairs(_kernel(), wi, wo, nb, band_factor(p["kd"] / np.pi, nb, real),
                         band_factor(p["ks"], nb, real), real(n), real((n + 2) / (2 * np.pi)))

    def _weights(self):
        kd, ks = mean_weights(self.params, "kd", "ks")
        return kd, ks

    def export_pieces(self):
        p = self._rgb_values()
        return pieces.phong_like(self.name, p["kd"], p["ks"], p["n"])


# the compiled kernel (brdfkit.parallel.compile_kernels; see brdfkit.models.kernels) -------
prange = range  # numba's prange in the compiled namespace


def _modified_phong_kernel(wi, wo, kd, ks, n, scale, out, tol, real):
    pairs, nb = U(wi.shape[0] // 3), U(kd.shape[0])
    tasks = (pairs + U(BLOCK - 1)) // U(BLOCK)
    not_units = np.zeros(tasks, real)
    for task in prange(tasks):
        bad = real(0)
        start = task * U(BLOCK)
        for p in range(start, min(pairs, start + U(BLOCK))):
            i = U(3) * p
            zi, zo = wi[i + U(2)], wo[i + U(2)]
            rv = max(-wi[i] * wo[i] - wi[i + U(1)] * wo[i + U(1)] + zi * zo, real(0))
            bad += not_unit(wi, i, tol, real) + not_unit(wo, i, tol, real)
            write_bands(out, p * nb, nb, kd, ks, scale * power(rv, n, real),
                        (zi > real(0)) & (zo > real(0)), real)
        not_units[task] = bad
    return int(not_units.sum())


@functools.cache
def _kernel():
    return compile_kernels(globals(), [_modified_phong_kernel],
                           inline=[not_unit, power, write_bands],
                           fastmath=FAST_MATH - {"reassoc"}, rows=3)[0]
