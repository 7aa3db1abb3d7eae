"""Lafortune's generalized cosine lobes (the class docstring has the formulas)."""

from __future__ import annotations

import functools

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.models import pieces
from brdfkit.models.base import BRDFModel
from brdfkit.models.kernels import BLOCK, U, band_factor, not_unit, power, run_pairs
from brdfkit.models.lobes import write_bands
from brdfkit.models.registry import register
from brdfkit.parallel import FAST_MATH, compile_kernels
from brdfkit.params import ParameterSpec

LOBE_SPECS = (
    ("rho", 1.0, (0.0, np.inf), True, False, "lobe scale rho (1/sr)"),
    ("cx", -1.0, (-1.0, 1.0), False, False, "lobe coefficient Cx (tangent)"),
    ("cy", -1.0, (-1.0, 1.0), False, False, "lobe coefficient Cy (bitangent)"),
    ("cz", 1.0, (-1.0, 1.0), False, False, "lobe coefficient Cz (normal)"),
    ("n", 10.0, (0.01, 1e6), False, True, "lobe exponent"),
)


def _ngan_lafortune(a, b, p, bbm_literal):
    """``NganLafortune(albedo=B, Cxy=c, Cz=z, sharpness=s)`` (bbm: B [c(ux vx + uy vy) +
    z uz vz]₊^s (s+2)/(2π) / max(c², z²)^{s/2}) with Lambertian A: kd = A,
    rho1 = B (s+2)/(2π), cx1 = cy1 = c/m, cz1 = z/m, n1 = s, m = max(|c|, |z|)."""
    s, c, z = float(p["sharpness"]), float(p["Cxy"]), float(p["Cz"])
    m = max(abs(c), abs(z))
    return Lafortune({"kd": a, "rho1": np.asarray(b) * (s + 2) / (2 * np.pi), "cx1": c / m,
                      "cy1": c / m, "cz1": z / m, "n1": s})


@register
class Lafortune(BRDFModel):
    """Lafortune's generalized cosine lobes.

    A Lambertian term plus any number of lobes [1]_, each a power of a weighted product of
    the two directions. The constructor takes the number of lobes (``Lafortune(lobes=2)``;
    the registry name builds one); lobe k's parameters are ``rho{k}``, ``cx{k}``, ``cy{k}``,
    ``cz{k}``, ``n{k}`` (k = 1, 2, ...), beside ``kd``.

    Notes
    -----
    The paper's Eq. 4-6, as implemented:

        f = kd / π + Σ_k ρ_k max(0, Cx_k ux vx + Cy_k uy vy + Cz_k uz vz)^{n_k}

    with u = wi, v = wo in the local frame. Cx = Cy = -1, Cz = 1 is the Phong lobe (R·V)^n;
    Cx = Cy > 0 a retro-reflective lobe, Cx = Cy = 0 an off-specular one. ρ carries the
    lobe's scale. The C's are bounded to [-1, 1]: the bracket is then at most 1, and a lobe
    with larger C's maps exactly onto it by moving max|C|^n into ρ.

    Ngan, Durand & Matusik 2005 fits ``Aggregate(Lambertian(albedo=A),
    NganLafortune(albedo=B, Cxy=c, Cz=z, sharpness=s))`` (bbm: f = B (s+2)/(2π) [c(ux vx +
    uy vy) + z uz vz]^s / max(c², z²)^{s/2}) map exactly to kd = A, ρ = B (s+2)/(2π),
    Cx = Cy = c/m, Cz = z/m, n = s with m = max(|c|, |z|).

    A lobe is isotropic where Cx = Cy: a fit to an isotropic table ties cy_k = cx_k
    (``isotropic_ties``; ``--anisotropic`` frees them).

    The bracket is symmetric in u and v. Energy is not conserved by construction: since
    the bracket is at most max|C| cos ψ (ψ the angle between v and C∘u), a lobe's directional
    albedo is at most ρ 2π max|C|^n / (n+1), which gives the sufficient condition
    kd + Σ_k ρ_k 2π max|C_k|^{n_k} / (n_k+1) ≤ 1 (not a necessary one).
    """

    name = "lafortune"
    published_fits = {"NganLafortune": _ngan_lafortune}
    has_diffuse = True
    diffuse_parameter = "kd"
    title = "Lafortune (generalized cosine lobes)"
    reference = ("E. P. F. Lafortune, S.-C. Foo, K. E. Torrance, D. P. Greenberg, 1997, "
                 "Non-Linear Approximation of Reflectance Functions, SIGGRAPH '97")
    doi = "10.1145/258734.258801"
    reciprocal = True
    energy_conserving = True
    energy_note = ("when kd + sum_k rho_k 2 pi max|C_k|^n_k / (n_k + 1) <= 1 "
                   "(sufficient condition)")
    normalization = "none, as in the paper: rho_k scales lobe k (the class doc gives Ngan's)"

    def __init__(self, params=None, *, lobes: int = 1, **values):
        if isinstance(lobes, bool) or not isinstance(lobes, int | np.integer) or lobes < 1:
            raise BRDFKitError(f"lafortune needs a whole number of lobes >= 1; got {lobes!r}")
        self.lobes = int(lobes)
        self.isotropic_ties = {f"cy{k}": f"cx{k}" for k in range(1, self.lobes + 1)}
        super().__init__(params, **values)

    def specs(self) -> list[ParameterSpec]:
        out = [ParameterSpec("kd", 0.3, (0.0, 1.0), spectral=True, doc="diffuse albedo")]
        for k in range(1, self.lobes + 1):
            for name, default, bounds, spectral, log, doc in LOBE_SPECS:
                out.append(ParameterSpec(f"{name}{k}", default, bounds, spectral=spectral,
                                         log=log, doc=f"{doc}, lobe {k}"))
        return out

    def _eval(self, wi, wo, bands, p):
        """kd/π + Σ_k ρ_k max(0, C_k·(u∘v))^{n_k}, the reference form of
        :meth:`_eval_compiled`."""
        uv = wi * wo
        f = p["kd"] / np.pi
        for k in range(1, self.lobes + 1):
            c = np.array([p[f"cx{k}"], p[f"cy{k}"], p[f"cz{k}"]])
            lobe = np.maximum(uv @ c, 0.0) ** p[f"n{k}"]
            f = f + p[f"rho{k}"] * lobe[..., None]
        return np.broadcast_to(f, (*uv.shape[:-1], len(bands)))

    def _eval_compiled(self, wi, wo, bands, p):
        real, nb, ks = wi.dtype.type, len(bands), range(1, self.lobes + 1)
        c = np.array([[p[f"cx{k}"], p[f"cy{k}"], p[f"cz{k}"]] for k in ks], real).reshape(-1)
        n = np.array([p[f"n{k}"] for k in ks], real)
        rho = np.concatenate([band_factor(p[f"rho{k}"], nb, real) for k in ks])
        return run_pairs(_kernel(), wi, wo, nb, band_factor(p["kd"] / np.pi, nb, real), c, n,
                         rho)

    def export_pieces(self):
        p = self._rgb_values()
        return pieces.phong_like(self.name, p["kd"], p["rho1"], p["n1"])


# the compiled kernel (brdfkit.parallel.compile_kernels; see brdfkit.models.kernels) -------
prange = range  # numba's prange in the compiled namespace


def _lafortune_kernel(wi, wo, kd, c, n, rho, out, tol, real):
    """c: (Cx, Cy, Cz) of each lobe, flat; n: the exponents; rho: each lobe's bands, flat."""
    pairs, nb, lobes = U(wi.shape[0] // 3), U(kd.shape[0]), U(n.shape[0])
    tasks = (pairs + U(BLOCK - 1)) // U(BLOCK)
    not_units = np.zeros(tasks, real)
    for task in prange(tasks):
        bad = real(0)
        lobe = np.empty(lobes, real)
        start = task * U(BLOCK)
        for p in range(start, min(pairs, start + U(BLOCK))):
            i = U(3) * p
            ux, uy = wi[i] * wo[i], wi[i + U(1)] * wo[i + U(1)]
            uz = wi[i + U(2)] * wo[i + U(2)]
            for k in range(lobes):
                j = U(3) * k
                t = ux * c[j] + uy * c[j + U(1)] + uz * c[j + U(2)]
                lobe[k] = power(max(t, real(0)), n[k], real)
            above = (wi[i + U(2)] > real(0)) & (wo[i + U(2)] > real(0))
            bad += not_unit(wi, i, tol, real) + not_unit(wo, i, tol, real)
            if lobes == U(1):
                write_bands(out, p * nb, nb, kd, rho, lobe[0], above, real)
                continue
            for b in range(nb):
                v = kd[b]
                for k in range(lobes):
                    v = v + rho[k * nb + b] * lobe[k]
                out[p * nb + b] = v if above else real(0)
        not_units[task] = bad
    return int(not_units.sum())


@functools.cache
def _kernel():
    return compile_kernels(globals(), [_lafortune_kernel], inline=[not_unit, power, write_bands],
                           fastmath=FAST_MATH - {"reassoc"}, rows=3)[0]
