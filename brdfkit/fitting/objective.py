"""The function the optimizer sees: a loss of the model's parameter vector, with the
parameters in which the model is linear solved exactly inside it.

Vectors are ``Parameters.to_vector`` ones (log-transformed where a spec says
so). Fit bounds are each parameter's bounds; an infinite bound of a parameter
that the optimizer moves becomes start ± 1000 × max(|start|, 1) (log-scale
parameters: start × / ÷ 10⁴ in value), since the global algorithms need a
box. A start outside its bounds is an error.

Linear parameters (albedos, lobe scales) are found numerically, once, on a
probe of the table's directions, from the one declaration every model makes
(``ParameterSpec``): a spectral, non-log parameter qualifies when the model's
response to it is affine (f(2a) − f(a) = f(a) − f(0)), and each of its entries
drives only its own band (or it has one entry for all bands). Candidates are
taken in the order of how much of f vanishes when they are 0 (a lobe scale
first), and kept while the set stays jointly affine (f(x) = f(0) + Σ_j x_j B_j
at random points). For a loss that is affine in f (``Loss.affine``) the
optimizer then moves only the other parameters: at each of its points the
responses B_j (one model evaluation per linear parameter, plus f(0) unless
it was found to vanish) give the normal equations of the weighted least
squares in the linear entries, solved under their bounds (``scipy.optimize.
nnls`` for [0, ∞), ``lsq_linear`` (BVLS) otherwise) — variable projection,
Golub & Pereyra 1973. For the log losses every parameter is optimized.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import lsq_linear, minimize, nnls

from brdfkit.errors import BRDFKitError
from brdfkit.params import Parameters
from brdfkit.spectral.quantity import Spectrum

INF_SPAN = 1e3
LOG_INF_SPAN = math.log(1e4)
PROBE = 256
PENALTY = 1e3
"""Loss factor 1 + PENALTY (max a − 1) of an infeasible point with no linear entry."""


@dataclass(frozen=True)
class LinearParam:
    name: str
    index: np.ndarray      # its entries in the full vector
    per_band: bool         # one entry per band (else one entry for every band)
    lo: np.ndarray
    hi: np.ndarray


def vector_slices(params: Parameters) -> dict[str, np.ndarray]:
    """Parameter name -> indices of its entries in ``to_vector``."""
    out, i = {}, 0
    for p in params.varying():
        out[p.spec.name] = np.arange(i, i + p.size)
        i += p.size
    return out


def fit_bounds(params: Parameters) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(start, lo, hi) of the optimizer vector; infinite bounds made finite (module doc)."""
    x0 = params.to_vector()
    lo, hi = params.vector_bounds()
    names = params.vector_names()
    logs = np.concatenate([[p.spec.log] * p.size for p in params.varying()] or [[]]).astype(bool)
    for i, name in enumerate(names):
        if lo[i] > hi[i]:
            raise BRDFKitError(f"parameter {name}: fit bounds [{_value(lo[i], logs[i]):g}, "
                               f"{_value(hi[i], logs[i]):g}] are empty")
        if not lo[i] <= x0[i] <= hi[i]:
            raise BRDFKitError(f"parameter {name}: start {_value(x0[i], logs[i]):g} is outside "
                               f"its fit bounds [{_value(lo[i], logs[i]):g}, "
                               f"{_value(hi[i], logs[i]):g}]")
    span = np.where(logs, LOG_INF_SPAN, INF_SPAN * np.maximum(np.abs(x0), 1.0))
    lo = np.where(np.isfinite(lo), lo, x0 - span)
    hi = np.where(np.isfinite(hi), hi, x0 + span)
    return x0, lo, hi


def _value(x, log):
    return math.exp(x) if log else x


class Objective:
    """loss(z) for the optimizer's vector z (the non-linear entries); see the module doc."""

    def __init__(self, model, params: Parameters, loss, probe_data, linear: bool = True,
                 seed: int = 0, constraint=None):
        self.model, self.params, self.loss = model, params, loss
        self.bands = probe_data.bands
        self.x0, self.lo, self.hi = fit_bounds(params)
        self.names = params.vector_names()
        self.nfev = 0
        self.evals = 0
        self.constraint = constraint
        """An ``AlbedoQuadrature`` (brdfkit.fitting.constraints): a ≤ 1 is imposed."""
        rng = np.random.default_rng(seed)
        self.linear: list[LinearParam] = []
        self.zero_offset = False
        self.solve_linear = linear and loss.affine
        if linear and (loss.affine or constraint is not None):
            self._detect_linear(probe_data, rng)
        lin = (np.concatenate([lp.index for lp in self.linear])
               if self.linear and self.solve_linear else np.zeros(0, int))
        self.nl_index = np.setdiff1d(np.arange(len(self.x0)), lin)
        self._weights = {}
        self.violation = 0.0

    # evaluation --------------------------------------------------------------
    def eval(self, x, data) -> np.ndarray:
        """The model's values on ``data`` as its ``evaluate`` gives them (``FitData``: bin
        averages for a binned table), or at the directions of a set without one (the
        linear-parameter probe)."""
        self.evals += 1  # a compiled kernel picks one thread for a small set (brdfkit.parallel)
        params = self.params.from_vector(x)

        def values(wi, wo):
            return self.model.eval(wi, wo, self.bands, params=params)
        return data.evaluate(values)

    def full_vector(self, z, data) -> tuple[np.ndarray, np.ndarray]:
        """(x, f): the full vector for non-linear entries z, with the linear ones solved
        (under the albedo constraint, if any: module doc of ``constraints``)."""
        x = self.x0.copy()
        x[self.nl_index] = z
        self.violation = 0.0
        if not (self.linear and self.solve_linear):
            return self._feasible(x, data)
        zero = self._at(x, self.linear, 0.0)
        f0 = 0.0 if self.zero_offset else self.eval(zero, data)
        basis = np.empty((len(self.linear), len(self.bands), data.n))  # (J, nb, n): BLAS rows
        for j, lp in enumerate(self.linear):
            xj = zero.copy()
            xj[lp.index] = 1.0
            basis[j] = (self.eval(xj, data) - f0).T
        target = np.ascontiguousarray((data.r - f0).T)
        coef = self._solve(basis, target, self._weight(data))
        self._fill(x, coef)
        if self.constraint is not None and self._albedo(x).max() > self.constraint.limit:
            coef = self._solve(basis, target, self._weight(data), self._albedo_basis(zero))
            self._fill(x, coef)
        return x, f0 + np.einsum("jcs,jc->cs", basis, coef).T

    def _fill(self, x, coef) -> None:
        for lp, c in zip(self.linear, coef, strict=True):
            x[lp.index] = c if lp.per_band else c[:1]

    def _albedo(self, x) -> np.ndarray:
        """a (K, nb) at the constraint's incidences for the full vector x."""
        return self.constraint.albedo(self.eval(x, self.constraint))

    def _albedo_basis(self, zero):
        """(A (J, K, nb), a0 (K, nb)): the albedo of each linear parameter's response and
        of the rest, at the constraint's incidences; None without a constraint."""
        if self.constraint is None:
            return None
        q = self.constraint
        a0 = 0.0 if self.zero_offset else q.albedo(self.eval(zero, q))
        out = np.empty((len(self.linear), len(q.incidences), len(self.bands)))
        for j, lp in enumerate(self.linear):
            xj = zero.copy()
            xj[lp.index] = 1.0
            out[j] = q.albedo(self.eval(xj, q)) - a0
        return out, np.broadcast_to(a0, out.shape[1:])

    def _feasible(self, x, data):
        """(x, f) with the linear entries scaled down until a ≤ 1 (the loss is not affine
        or nothing is solved); with no linear entry, ``violation`` records max a − 1."""
        if self.constraint is not None:
            q = self.constraint
            a, limit = self._albedo(x), q.limit
            if a.max() > limit:
                if not self.linear:
                    self.violation = float(a.max() - limit)
                else:
                    zero = self._at(x, self.linear, 0.0)
                    a0 = 0.0 if self.zero_offset else q.albedo(self.eval(zero, q))
                    with np.errstate(all="ignore"):
                        s = np.where(a - a0 > 0, (limit - a0) / (a - a0), np.inf).min()
                    for lp in self.linear:
                        x[lp.index] *= max(min(s, 1.0), 0.0)
        return x, self.eval(x, data)

    def __call__(self, z, data) -> float:
        self.nfev += 1
        _, f = self.full_vector(z, data)
        value = self.loss.value(f, data.r, data.cos_i, data.cos_o, data.w_hat, data.channels)
        value *= 1.0 + PENALTY * self.violation
        return value if math.isfinite(value) else 1e300

    def _weight(self, data) -> np.ndarray:
        """W (nb, n), W_cs = K_c ŵ_s m_sc², of the normal equations, cached per data set."""
        key = id(data)
        if key not in self._weights:
            m = self.loss.multiplier(data.r, data.cos_i, data.cos_o)
            w = data.w_hat[:, None] * m**2 * self.loss.channel_weights(data.channels)
            self._weights = {key: np.ascontiguousarray(w.T)}
        return self._weights[key]

    def _solve(self, basis, target, weight, albedo=None) -> np.ndarray:
        """Per-band coefficients (J, nb) minimizing Σ W (Σ_j c_j B_j − t)² under the bounds;
        ``basis`` (J, nb, n), ``target`` and ``weight`` (nb, n); ``albedo`` (A, a0) of
        :meth:`_albedo_basis` adds Σ_j c_j A_j + a0 ≤ 1 per incidence and band."""
        nj, nb, _ = basis.shape
        gram = np.empty((nj, nj, nb))
        rhs = np.empty((nj, nb))
        for c in range(nb):
            bw = basis[:, c] * weight[c]
            gram[:, :, c] = bw @ basis[:, c].T
            rhs[:, c] = bw @ target[c]
        # entries: (j, c) for a per-band parameter, (j, all bands) for a shared one
        entries = [(j, c) for j, lp in enumerate(self.linear)
                   for c in (range(nb) if lp.per_band else [None])]
        lo = np.array([self.linear[j].lo[0 if c is None else c] for j, c in entries])
        hi = np.array([self.linear[j].hi[0 if c is None else c] for j, c in entries])
        h = np.zeros((len(entries), len(entries)))
        g = np.zeros(len(entries))
        for a, (j, c) in enumerate(entries):
            g[a] = rhs[j].sum() if c is None else rhs[j, c]
            for b, (k, d) in enumerate(entries):
                if c is None and d is None:
                    h[a, b] = gram[j, k].sum()
                elif c is None or d is None or c == d:
                    h[a, b] = gram[j, k, d if c is None else c]
        x = _bounded_quadratic(h, g, lo, hi)
        if albedo is not None:
            a, a0 = albedo
            rows = [(k, c) for k in range(a.shape[1]) for c in range(nb)]
            big_g = np.array([[a[j, k, c] if e is None or e == c else 0.0 for j, e in entries]
                              for k, c in rows])
            bound = np.array([self.constraint.limit - a0[k, c] for k, c in rows])
            if np.any(big_g @ x > bound + 1e-12):
                x = _constrained_quadratic(h, g, lo, hi, big_g, bound, x)
        coef = np.zeros((nj, nb))
        for (j, c), v in zip(entries, x, strict=True):
            if c is None:
                coef[j] = v
            else:
                coef[j, c] = v
        return coef

    # linear parameters --------------------------------------------------------
    def _detect_linear(self, data, rng):
        pick = rng.choice(data.n, size=min(PROBE, data.n), replace=False)
        probe = _Probe(data.wi[pick], data.wo[pick])
        slices = vector_slices(self.params)
        nb = len(self.bands)
        points = [self.x0, rng.uniform(self.lo, self.hi)]
        scored = []
        for p in self.params.varying():
            idx = slices[p.spec.name]
            if not isinstance(p.value, Spectrum) or p.spec.log or p.size not in (1, nb):
                continue
            per_band = p.size == nb and nb > 1
            try:
                score = self._affine_score(probe, points, idx, per_band)
            except BRDFKitError:  # a value the model refuses (eta = 0): not a scale
                score = None
            if score is not None:
                lo, hi = (np.array([b] * p.size, float) for b in p.bounds)
                scored.append((score, LinearParam(p.spec.name, idx, per_band, lo, hi)))
        chosen = []
        for _, lp in sorted(scored, key=lambda t: t[0]):
            if _refused(self._jointly_affine, probe, points, [*chosen, lp], rng):
                chosen.append(lp)
        self.linear = chosen
        if chosen:
            zeros = [self._at(x, chosen, 0.0) for x in points]
            self.zero_offset = all(np.all(self.eval(x, probe) == 0) for x in zeros)

    @staticmethod
    def _at(x, lps, value):
        x = x.copy()
        for lp in lps:
            x[lp.index] = value
        return x

    def _affine_score(self, probe, points, idx, per_band):
        """|f(0)| / |f(1)| if f is affine in these entries (per band if ``per_band``), else None."""
        scores = []
        for x in points:
            f = []
            for a in (0.0, 1.0, 2.0):
                xa = x.copy()
                xa[idx] = a
                f.append(self.eval(xa, probe))
            scale = max(np.abs(f).max(), 1e-300)
            if not np.all(np.isfinite(f)) or np.abs(f[2] - 2 * f[1] + f[0]).max() > 1e-9 * scale:
                return None
            if per_band:
                for k, i in enumerate(idx):
                    xk = x.copy()
                    xk[idx] = 0.0
                    xk[i] = 1.0
                    delta = self.eval(xk, probe) - f[0]
                    if np.abs(np.delete(delta, k, axis=-1)).max() > 1e-9 * scale:
                        return None
            scores.append(np.abs(f[0]).sum() / max(np.abs(f[1]).sum(), 1e-300))
        return max(scores)

    def _jointly_affine(self, probe, points, lps, rng) -> bool:
        for x in points:
            base = self.eval(self._at(x, lps, 0.0), probe)
            xr = self._at(x, lps, 0.0)
            predicted = base.copy()
            for lp in lps:
                values = rng.uniform(0.2, 1.0, len(lp.index))
                xr[lp.index] = values
                xj = self._at(x, lps, 0.0)
                xj[lp.index] = values
                predicted += self.eval(xj, probe) - base
            f = self.eval(xr, probe)
            if np.abs(f - predicted).max() > 1e-9 * max(np.abs(f).max(), 1e-300):
                return False
        return True


def _refused(check, *args) -> bool:
    try:
        return check(*args)
    except BRDFKitError:
        return False


@dataclass
class _Probe:
    wi: np.ndarray
    wo: np.ndarray

    def evaluate(self, fn) -> np.ndarray:
        """``fn`` at the probe's directions (the FitData protocol)."""
        return fn(self.wi, self.wo)


def _constrained_quadratic(h, g, lo, hi, big_g, bound, x) -> np.ndarray:
    """argmin xᵀHx − 2gᵀx over lo <= x <= hi and G x <= b (SLSQP), from ``x`` scaled
    toward 0 until feasible; the scaled start where SLSQP fails or leaves the set."""
    with np.errstate(all="ignore"):
        excess = big_g @ x
        ratio = np.where(excess > bound, np.maximum(bound, 0.0) / excess, 1.0)
    start = np.clip(x * float(np.nan_to_num(ratio.min(), nan=0.0)), lo, hi)
    res = minimize(lambda v: (v @ h @ v - 2 * g @ v, 2 * (h @ v) - 2 * g), start, jac=True,
                   method="SLSQP",
                   bounds=[(None if not np.isfinite(a) else a, None if not np.isfinite(b) else b)
                           for a, b in zip(lo, hi, strict=True)],
                   constraints=[{"type": "ineq", "fun": lambda v: bound - big_g @ v,
                                 "jac": lambda v: -big_g}],
                   options={"ftol": 1e-12, "maxiter": 200})
    feasible = np.all(big_g @ res.x <= bound + 1e-9) and np.all(res.x >= lo - 1e-12)
    better = res.x @ h @ res.x - 2 * g @ res.x <= start @ h @ start - 2 * g @ start
    return np.clip(res.x, lo, hi) if feasible and better else start


def _bounded_quadratic(h, g, lo, hi) -> np.ndarray:
    """argmin xᵀHx − 2gᵀx over lo <= x <= hi, H symmetric positive semi-definite."""
    lam, q = np.linalg.eigh(h)
    keep = lam > 1e-12 * max(lam.max(initial=0.0), 1e-300)
    if not keep.any():
        return np.clip(np.zeros(len(g)), lo, hi)
    a = np.sqrt(lam[keep])[:, None] * q[:, keep].T
    b = (q[:, keep].T @ g) / np.sqrt(lam[keep])
    if np.all(lo == 0) and np.all(np.isinf(hi)):
        return nnls(a, b)[0]
    return lsq_linear(a, b, bounds=(lo, hi), method="bvls").x
