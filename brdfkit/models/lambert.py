"""Lambert's perfectly diffuse reflector (the class docstring has the formula)."""

from __future__ import annotations

import functools

import numpy as np

from brdfkit.models import pieces
from brdfkit.models.base import BRDFModel
from brdfkit.models.kernels import BLOCK, U, band_factor, not_unit, run_pairs
from brdfkit.models.registry import register
from brdfkit.parallel import compile_kernels
from brdfkit.params import ParameterSpec


@register
class Lambert(BRDFModel):
    """Lambert's perfectly diffuse reflector.

    The same radiance in every direction whatever the incidence: the diffuse term that the
    specular lobes are paired with (``lambert+cook-torrance``).

    Notes
    -----
    As implemented, f = ρ / π with ρ the ``albedo``, so the directional albedo ∫ f cos θ dω
    is ρ at every incidence.
    """

    name = "lambert"
    family = "physically based"
    has_diffuse = True
    diffuse_parameter = "albedo"
    diffuse_only = True
    title = "Lambert"
    reference = "J. H. Lambert, 1760, Photometria, sive de mensura et gradibus luminis"
    energy_note = "for albedo <= 1"
    normalization = "f = albedo / pi (directional albedo = albedo)"
    parameter_specs = (
        ParameterSpec("albedo", 0.5, (0.0, 1.0), spectral=True,
                      doc="diffuse reflectance (directional albedo)"),
    )

    def _eval(self, wi, wo, bands, p):
        """albedo/π, the reference form of :meth:`_eval_compiled`."""
        shape = np.broadcast_shapes(wi.shape[:-1], wo.shape[:-1])
        return np.broadcast_to(p["albedo"] / np.pi, (*shape, len(bands)))

    def pair_formula(self):
        return _albedo_over_pi

    def _eval_compiled(self, wi, wo, bands, p):
        nb = len(bands)
        return run_pairs(_kernel(), wi, wo, nb, band_factor(p["albedo"] / np.pi, nb,
                                                            wi.dtype.type))

    def export_pieces(self):
        return [pieces.diffuse(self._rgb_values()["albedo"], True, "exact")]


def _albedo_over_pi(ns, wi, wo, p):
    """albedo/π in any array namespace (:meth:`BRDFModel.pair_formula`)."""
    return p["albedo"] * ns.real(1 / np.pi) + ns.real(0) * wi[2]


# the compiled kernel (brdfkit.parallel.compile_kernels; see brdfkit.models.kernels) -------
prange = range  # numba's prange in the compiled namespace


def _lambert_kernel(wi, wo, a, out, tol, real):
    pairs, nb = U(wi.shape[0] // 3), U(a.shape[0])
    tasks = (pairs + U(BLOCK - 1)) // U(BLOCK)
    not_units = np.zeros(tasks, real)
    for task in prange(tasks):
        bad = real(0)
        start = task * U(BLOCK)
        for p in range(start, min(pairs, start + U(BLOCK))):
            i = U(3) * p
            above = (wi[i + U(2)] > real(0)) & (wo[i + U(2)] > real(0))
            bad += not_unit(wi, i, tol, real) + not_unit(wo, i, tol, real)
            for c in range(nb):
                out[p * nb + c] = a[c] if above else real(0)
        not_units[task] = bad
    return int(not_units.sum())


@functools.cache
def _kernel():
    return compile_kernels(globals(), [_lambert_kernel], inline=[not_unit], rows=3)[0]
