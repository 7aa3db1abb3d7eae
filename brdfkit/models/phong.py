"""Phong's lighting model as a BRDF (the class docstring has the formulas)."""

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
class Phong(MirrorLobeSampling, BRDFModel):
    """Phong's lighting model as a BRDF, exactly as the classic lighting equation.

    Phong's diffuse and specular terms [1]_ read off the lighting equation as a BRDF: a
    diffuse term without the 1/π of a Lambertian one and a cosine lobe about the mirror
    direction, divided by the light's cosine.

    Notes
    -----
    The lighting equation in the form of Foley, van Dam, Feiner & Hughes (2nd ed., 1990),
    Eq. 16.14:

        I = I_a k_a O_d + Σ f_att I_p [k_d O_d (N·L) + k_s O_s (R·V)^n]

    A light of radiance contribution I_p f_att arriving with cosine N·L is the BRDF times
    I_p f_att (N·L), so the equation is the BRDF

        f = kd + ks max(0, R·V)^n / (N·L),    R = 2 (N·L) N - L,

    with kd standing for k_d O_d and ks for k_s O_s (spectral). No 1/π: the lighting
    equation's kd multiplies the irradiance directly, so a Phong kd equals π times a
    Lambert albedo. The 1/(N·L) divides by the light's cosine only, which is what makes f
    non-reciprocal.

    Sampling: f cos θi = kd cos θi + ks (R·V)^n, so the lobe is sampled about R(V) with
    density (n+1)/(2π) cos^n α (Lafortune & Willems 1994) and mixed with cosine-weighted
    sampling by the weights π kd : 2π ks/(n+1) (RGB means).
    """

    name = "phong"
    has_diffuse = True
    diffuse_parameter = "kd"
    title = "Phong (classic lighting equation)"
    reference = ("B. T. Phong, 1975, Illumination for Computer Generated Pictures, CACM 18(6); "
                 "Foley et al., 1990, Computer Graphics: Principles and Practice, Eq. 16.14")
    doi = "10.1145/360825.360839"
    reciprocal = False
    energy_conserving = False
    energy_note = "never: kd alone reflects pi*kd, and ks/(N.L) diverges at grazing light"
    normalization = "none, as in the lighting equation: f = kd + ks (R.V)^n / (N.L)"
    parameter_specs = (
        ParameterSpec("kd", 0.3, (0.0, 1.0), spectral=True, doc="diffuse coefficient k_d O_d"),
        ParameterSpec("ks", 0.5, (0.0, 1.0), spectral=True, doc="specular coefficient k_s O_s"),
        ParameterSpec("n", 20.0, (0.01, 1e6), log=True, doc="specular exponent"),
    )

    def _eval(self, wi, wo, bands, p):
        """kd + ks max(0, R·V)^n / (N·L), the reference form of :meth:`_eval_compiled`."""
        rv = np.maximum(dot(reflect(wi), wo), 0.0)
        lobe = rv ** p["n"] / wi[..., 2]
        return p["kd"] + p["ks"] * lobe[..., None]

    def _eval_compiled(self, wi, wo, bands, p):
        real, nb = wi.dtype.type, len(bands)
        return run_pairs(_kernel(), wi, wo, nb, band_factor(p["kd"], nb, real),
                         band_factor(p["ks"], nb, real), real(p["n"]))

    def _weights(self):
        kd, ks = mean_weights(self.params, "kd", "ks")
        return np.pi * kd, 2 * np.pi * ks / (self.params["n"] + 1)

    def export_pieces(self):
        p = self._rgb_values()
        return pieces.phong_like(self.name, p["kd"] * np.pi, p["ks"], p["n"])


# the compiled kernel (brdfkit.parallel.compile_kernels; see brdfkit.models.kernels) -------
prange = range  # numba's prange in the compiled namespace


def _phong_kernel(wi, wo, kd, ks, n, out, tol, real):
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
            write_bands(out, p * nb, nb, kd, ks, power(rv, n, real) / zi,
                        (zi > real(0)) & (zo > real(0)), real)
        not_units[task] = bad
    return int(not_units.sum())


@functools.cache
def _kernel():
    return compile_kernels(globals(), [_phong_kernel], inline=[not_unit, power, write_bands],
                           fastmath=FAST_MATH - {"reassoc"}, rows=3)[0]
