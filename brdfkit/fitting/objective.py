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

Cost. A sum is evaluated component by component, each component's values kept for its
last parameter values on each data set, so a term the optimizer does not move (the
Lambertian response) is evaluated once, and a component that vanishes where its linear
entries are 0 (found on the probe) is never evaluated there. The loss is read from the
normal equations, Σ W (B c − t)² = cᵀ G c − 2 cᵀ g + Σ W t², without forming f, unless
that cancels below 10⁻⁶ of Σ W t². On the gold-metallic-paint stand-in
(lambert+cook-torrance) this took an objective call on the full table from ~377 to ~113
ms and on the 8192-sample subsample from ~15 to ~8.5 ms (same run, loaded 2-core Xeon).
``gradient`` gives ∂L/∂z for the gradient-based local stages (its doc).
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import lsq_linear, minimize, nnls

from brdfkit.errors import BRDFKitError
from brdfkit.models.base import Sum
from brdfkit.params import Parameters, _expression_names, _snap
from brdfkit.spectral.quantity import Spectrum

INF_SPAN = 1e3
LOG_INF_SPAN = math.log(1e4)
PROBE = 256
PENALTY = 1e3
"""Loss factor 1 + PENALTY (max a − 1) of an infeasible point with no linear entry."""
KEPT = 2
KEPT_SETS = 4
"""Values kept per component and data set, and data sets kept (``Objective._component``)."""
GRAD_STEP = 1e-5
"""Relative step of the central differences of f in :meth:`Objective.gradient`."""
CANCEL = 1e-6
"""Below this fraction of Σ W t² the loss is summed from the residuals, not taken from the
normal equations (whose terms then cancel)."""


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
        self.components = list(model.components) if isinstance(model, Sum) else [model]
        self._cache: OrderedDict = OrderedDict()
        self._rows: OrderedDict = OrderedDict()
        self._part_cache: OrderedDict = OrderedDict()
        self._vanish: frozenset = frozenset()
        self._substitute = False
        """Whether :meth:`_raw` may put the linear values into a shared ``from_vector``."""
        self._raw_base: tuple = (None, None)
        """The components that are 0 where the linear entries are 0 (module doc)."""
        rng = np.random.default_rng(seed)
        self.linear: list[LinearParam] = []
        self.zero_offset = False
        self.solve_linear = linear and loss.affine
        if linear and (loss.affine or constraint is not None):
            self._detect_linear(probe_data, rng)
        lin = (np.concatenate([lp.index for lp in self.linear])
               if self.linear and self.solve_linear else np.zeros(0, int))
        self.nl_index = np.setdiff1d(np.arange(len(self.x0)), lin)
        self._weights = (None, None)
        self.violation = 0.0
        self.active = False
        """Whether the last solve met the albedo constraint."""
        self.multipliers = None
        """The albedo rows' multipliers ν (K, nb) of the last solve where it met the
        constraint and solved it exactly (else None: then :meth:`gradient` is None)."""
        self._groups = None
        self._last_solved = None
        """(z, data set, :meth:`_solved`'s result, the state it set) of the last solve."""

    # evaluation --------------------------------------------------------------
    def eval(self, x, data) -> np.ndarray:
        """The model's values on ``data`` as its ``evaluate`` gives them (``FitData``: bin
        averages for a binned table), or at the directions of a set without one (the
        linear-parameter probe); read-only where it is one component's kept values."""
        return _total([self._component(k, part, data)
                       for k, part in enumerate(self._parts(x))])

    def _parts(self, x) -> list[dict]:
        """The raw parameter values of each component for the full vector x (kept for the
        last few vectors: a call reads each of them once per data set)."""
        key = np.asarray(x, dtype=np.float64).tobytes()
        parts = self._part_cache.get(key)
        if parts is None:
            raw = self._raw(x)
            parts = self.model.split(raw) if len(self.components) > 1 else [raw]
            self._part_cache[key] = parts
            while len(self._part_cache) > 4 * (len(self.linear) + 2):
                self._part_cache.popitem(last=False)
        return parts

    def _raw(self, x) -> dict:
        """{name: raw value} of ``Parameters.from_vector(x)``. Vectors that differ only in
        the linear entries (the basis rows of one point) share one ``from_vector``: its
        values with the linear parameters' own put in as ``from_vector`` makes them, where
        no tie reads a linear parameter (the same dict, for a fraction of the cost)."""
        if not self._substitute:
            return dict(self.params.from_vector(x, check=False).items())
        key = self._at(x, self.linear, 0.0).tobytes()
        if self._raw_base[0] != key:
            self._raw_base = (key, dict(self.params.from_vector(x, check=False).items()))
            return dict(self._raw_base[1])
        raw = dict(self._raw_base[1])
        for lp in self.linear:
            p = self.params.parameter(lp.name)
            values = _snap(np.asarray(x[lp.index], dtype=np.float64), p.spec.bounds)
            raw[lp.name] = replace(p.value, values=tuple(float(v) for v in values))
        return raw

    def _component(self, k: int, part: dict, data) -> np.ndarray:
        """Component k's values on ``data`` (read-only), kept for the last
        :data:`KEPT` values of its parameters on each of the last data sets: a component
        whose parameters the optimizer does not move (a Lambertian basis) is evaluated
        once per data set (module doc)."""
        key = _key(part)
        slot = self._cache.get((k, id(data)))
        if slot is None or slot[0] is not data:  # (id reuse after a set is gone)
            slot = (data, OrderedDict())
            self._cache[(k, id(data))] = slot
            while len(self._cache) > KEPT_SETS * len(self.components):
                self._cache.popitem(last=False)
        self._cache.move_to_end((k, id(data)))
        kept = slot[1]
        if key is not None and key in kept:
            kept.move_to_end(key)
            return kept[key]
        self.evals += 1  # a compiled kernel picks one thread for a small set (brdfkit.parallel)
        c = self.components[k]
        f = np.asarray(data.evaluate(lambda wi, wo: c.eval(wi, wo, self.bands, params=part)))
        f.setflags(write=False)
        if key is not None:
            kept[key] = f
            while len(kept) > KEPT:
                kept.popitem(last=False)
        return f

    def _basis(self, zero, data, scale=None) -> tuple:
        """(f0, B (J, nb, n)): the values with every linear entry 0 (0.0 where they vanish)
        and each linear parameter's response B_j = f(zero, x_j = 1) − f0, from only the
        components that x_j changes; each row times ``scale`` (nb, n) if given. A row whose
        components' values are the kept ones of the last call is reused: the rows are one
        buffer per data set, valid until the next call on that set (which forgets the kept
        solve that read them)."""
        self._last_solved = None
        parts0 = self._parts(zero)
        f0 = _total([self._component(k, p, data) for k, p in enumerate(parts0)
                     if k not in self._vanish]) if len(self._vanish) < len(parts0) else 0.0
        slot = (id(data), scale is None)
        kept = self._rows.get(slot)
        if kept is None or kept[0] is not data:  # one buffer per data set, rows kept in it
            kept = (data, np.empty((len(self.linear), len(self.bands), data.n)),
                    [None] * len(self.linear))  # (J, nb, n): BLAS rows
            self._rows[slot] = kept
            while len(self._rows) > 2 * KEPT_SETS:
                self._rows.popitem(last=False)
        self._rows.move_to_end(slot)
        basis, row_keys = kept[1], kept[2]
        for j, lp in enumerate(self.linear):
            xj = zero.copy()
            xj[lp.index] = 1.0
            terms = [(k, pj, p0) for k, (pj, p0) in enumerate(zip(self._parts(xj), parts0,
                                                                   strict=True))
                     if not _same(pj, p0)]
            keys = [(k, _key(pj), k in self._vanish or _key(p0)) for k, pj, p0 in terms]
            if None not in sum(keys, ()) and row_keys[j] == keys:
                continue  # the row in the buffer is this one (None: a value with no key)
            row_keys[j] = None
            d = None  # Σ over the changed components of f_k(x_j) − f_k(zero)
            for k, pj, p0 in terms:
                dk = self._component(k, pj, data)
                if k not in self._vanish:
                    dk = dk - self._component(k, p0, data)
                d = dk if d is None else d + dk
            if d is None:
                basis[j] = 0.0
            elif scale is None:
                basis[j] = np.transpose(d)
            else:
                np.multiply(np.transpose(d), scale, out=basis[j])
            row_keys[j] = keys
        return f0, basis

    def full_vector(self, z, data) -> tuple[np.ndarray, np.ndarray]:
        """(x, f): the full vector for non-linear entries z, with the linear ones solved
        (under the albedo constraint, if any: module doc of ``constraints``)."""
        x, f0, basis, coef, _ = self._solved(z, data)
        if basis is None:
            return x, f0
        basis = self._basis(self._at(x, self.linear, 0.0), data)[1]  # unweighted
        return x, f0 + np.einsum("jcs,jc->cs", basis, coef).T

    def _solved(self, z, data):
        """(x, f0, B, coef, (gram, rhs, Σ W t²)) with the linear entries solved; where
        nothing is solved (x, f, None, None, None). The last one is kept: a gradient-based
        stage asks for the loss and then the gradient at the same point, and both solve."""
        key = np.asarray(z, dtype=np.float64).tobytes()
        last = self._last_solved
        if last is not None and last[0] == key and last[1] is data:
            self.violation, self.active, self.multipliers = last[3]
            return last[2]
        solved = self._solve_at(z, data)
        self._last_solved = (key, data, solved, (self.violation, self.active,
                                                 self.multipliers))
        return solved

    def _solve_at(self, z, data):
        """:meth:`_solved`, computed."""
        x = self.x0.copy()
        x[self.nl_index] = z
        self.violation = 0.0
        if not (self.linear and self.solve_linear):
            return (*self._feasible(x, data), None, None, None)
        zero = self._at(x, self.linear, 0.0)
        sw, st, tt = self._weight(data)
        f0, basis = self._basis(zero, data, sw)
        if np.ndim(f0):  # √W (r − f0)
            st = np.ascontiguousarray((data.r - f0).T) * sw
            tt = float(np.einsum("cs,cs->", st, st))
        gram, rhs = _normal(basis, st)
        coef = self._solve(gram, rhs)
        self.active = False
        self.multipliers = None
        if self.constraint is not None:
            albedo = self._albedo_basis(zero)
            a = albedo[1] + np.einsum("jkc,jc->kc", albedo[0], coef)
            if a.max() > self.constraint.limit:
                coef = self._solve(gram, rhs, albedo)
                self.active = True
        self._fill(x, coef)
        return x, f0, basis, coef, (gram, rhs, tt)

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
        f0, basis = self._basis(zero, q)
        a0 = q.albedo(f0) if np.ndim(f0) else np.zeros((len(q.incidences), len(self.bands)))
        out = np.add.reduceat(basis * q.weight, q.starts, axis=2).transpose(0, 2, 1)
        return out, a0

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
        x, f, basis, coef, normal = self._solved(z, data)
        value = None
        if basis is not None:  # Σ W (B c − t)² = Σ cᵀ G c − 2 cᵀ g + Σ W t², unless that
            gram, rhs, tt = normal  # cancels below CANCEL of Σ W t² (an almost exact fit)
            value = float(np.einsum("jc,jkc,kc->", coef, gram, coef)
                          - 2 * np.einsum("jc,jc->", coef, rhs) + tt)
            if not value > CANCEL * tt:
                x, f = self.full_vector(z, data)
                value = None
        if value is None:
            value = self.loss.value(f, data.r, data.cos_i, data.cos_o, data.w_hat,
                                    data.channels)
        value *= 1.0 + PENALTY * self.violation
        return value if math.isfinite(value) else 1e300

    def gradient(self, z, data) -> np.ndarray | None:
        """∂L/∂z at z, or None where nothing is solved, or the albedo constraint binds and
        its multipliers are not known.

        L(z) = min_c Φ(z, c) over a fixed box, so ∂L/∂z = ∂Φ/∂z at the solved c
        (Danskin's theorem; variable projection, Golub & Pereyra 1973):
        2 Σ W (f − r) ∂f/∂z, with ∂f/∂z by central differences of the components that an
        entry changes (step :data:`GRAD_STEP` × max(1, |z|), one-sided at a bound). Where
        the albedo constraint a(z, c) ≤ limit binds, the derivative of the Lagrangian:
        Σ ν ∂a/∂z is added, ν its multipliers (:func:`_constrained_quadratic`), ∂a/∂z by
        the same differences on the constraint's nodes. The entries of a per-band
        parameter whose each entry drives only its own band (checked once) are stepped
        together: one pair of evaluations for all bands."""
        x, f0, basis, coef, _ = self._solved(z, data)
        if basis is None or (self.active and self.multipliers is None):
            return None
        nu = self.multipliers if self.active else None
        if nu is not None and not np.any(nu > 0):
            nu = None
        sw, st, _ = self._weight(data)
        if np.ndim(f0):
            st = np.ascontiguousarray((data.r - f0).T) * sw
        e = np.einsum("jcs,jc->cs", basis, coef) - st  # √W (f − r), (nb, n)
        e *= sw
        parts = self._parts(x)
        g = np.zeros(len(z))
        for group in self._gradient_groups(x, data):
            up, down = x.copy(), x.copy()
            idx = self.nl_index[group]
            h = GRAD_STEP * np.maximum(1.0, np.abs(x[idx]))
            up[idx] = np.minimum(x[idx] + h, self.hi[idx])
            down[idx] = np.maximum(x[idx] - h, self.lo[idx])
            d = self._difference(up, down, parts, data)  # (n, nb)
            if len(group) == 1:
                g[group[0]] = 2 * np.einsum("cs,sc->", e, d) / (up[idx[0]] - down[idx[0]])
            else:
                g[group] = 2 * np.einsum("cs,sc->c", e, d) / (up[idx] - down[idx])
            if nu is not None:  # Σ ν Δa (K, nb): the bands together, or each its own
                da = nu * self.constraint.albedo(self._difference(up, down, parts,
                                                                  self.constraint))
                if len(group) == 1:
                    g[group[0]] += da.sum() / (up[idx[0]] - down[idx[0]])
                else:
                    g[group] += da.sum(axis=0) / (up[idx] - down[idx])
        return g

    def _difference(self, up, down, parts, data):
        """f(up) − f(down) from the components whose values the two vectors change."""
        d = 0.0
        for k, (pu, pd, p) in enumerate(zip(self._parts(up), self._parts(down), parts,
                                            strict=True)):
            if not (_same(pu, p) and _same(pd, p)):
                d = d + (self._component(k, pu, data) - self._component(k, pd, data))
        return np.broadcast_to(d, (data.n, len(self.bands)))

    def _gradient_groups(self, x, data) -> list[list[int]]:
        """Positions in z stepped together by :meth:`gradient`: the entries of one per-band
        parameter where each changes only its own band (tested once, at x on data), else
        one entry each."""
        if self._groups is None:
            nb = len(self.bands)
            slices = vector_slices(self.params)
            where = {int(i): pos for pos, i in enumerate(self.nl_index)}
            groups, parts = [], self._parts(x)
            for p in self.params.varying():
                pos = [where[int(i)] for i in slices[p.spec.name] if int(i) in where]
                if len(pos) == nb > 1 and self._band_local(x, pos, parts, data):
                    groups.append(pos)
                else:
                    groups += [[q] for q in pos]
            self._groups = groups
        return self._groups

    def _band_local(self, x, pos, parts, data) -> bool:
        """Whether stepping z[pos[b]] changes band b of f alone, for each band b."""
        for b, q in enumerate(pos):
            i = self.nl_index[q]
            up = x.copy()
            h = GRAD_STEP * max(1.0, abs(x[i]))
            up[i] = x[i] + h if x[i] + h <= self.hi[i] else x[i] - h
            try:
                d = np.asarray(self._difference(up, x, parts, data))
            except BRDFKitError:
                return False
            if np.any(np.delete(d, b, axis=-1) != 0):
                return False
        return True

    def _weight(self, data) -> tuple[np.ndarray, np.ndarray, float]:
        """(√W, √W r, Σ W r²), each (nb, n) but the last, W_cs = K_c ŵ_s m_sc² of the normal
        equations, kept for the last data set."""
        if self._weights[0] is not data:
            m = self.loss.multiplier(data.r, data.cos_i, data.cos_o)
            sw = np.ascontiguousarray(np.sqrt(data.w_hat[:, None] * m**2 * self.loss
                                              .channel_weights(data.channels)).T)
            st = sw * data.r.T
            self._weights = (data, (sw, st, float(np.einsum("cs,cs->", st, st))))
        return self._weights[1]

    def _solve(self, gram, rhs, albedo=None) -> np.ndarray:
        """Per-band coefficients (J, nb) minimizing Σ W (Σ_j c_j B_j − t)² under the bounds,
        from the normal equations ``gram`` (J, J, nb) and ``rhs`` (J, nb) (:func:`_normal`);
        ``albedo`` (A, a0) of :meth:`_albedo_basis` adds Σ_j c_j A_j + a0 ≤ 1 per incidence
        and band."""
        nj, nb = rhs.shape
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
                x, nu = _constrained_quadratic(h, g, lo, hi, big_g, bound, x)
                self.multipliers = None if nu is None else nu.reshape(a.shape[1], nb)
            else:
                self.multipliers = np.zeros((a.shape[1], nb))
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
        items = self.params._items
        read = {n for p in items.values() if p.expr for n in _expression_names(p.expr, items)}
        self._substitute = bool(chosen) and not read & {lp.name for lp in chosen} and all(
            isinstance(self.params.parameter(lp.name).value, Spectrum)
            and not self.params.parameter(lp.name).spec.log for lp in chosen)
        if chosen:
            zeros = [self._parts(self._at(x, chosen, 0.0)) for x in points]
            self._vanish = frozenset(
                k for k in range(len(self.components))
                if all(np.all(self._component(k, parts[k], probe) == 0) for parts in zeros))
            self.zero_offset = len(self._vanish) == len(self.components)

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


def _total(values: list) -> np.ndarray:
    """The sum of component values (the one array itself where there is one)."""
    if len(values) == 1:
        return values[0]
    f = values[0] + values[1]
    for v in values[2:]:
        f += v
    return f


def _key(part: dict):
    """A hashable key of a component's raw values, or None."""
    try:
        key = tuple(part.items())
        hash(key)
    except TypeError:
        return None
    return key


def _same(a: dict, b: dict) -> bool:
    """Whether two components' raw values are the same (then so are their values)."""
    ka, kb = _key(a), _key(b)
    return ka is not None and ka == kb


def _normal(basis, target) -> tuple[np.ndarray, np.ndarray]:
    """(G (J, J, nb), g (J, nb)): G_c = B_c B_cᵀ, g_c = B_c t_c per band c, for the rows
    B (J, nb, n) and t (nb, n) already weighted by √W."""
    nj, nb, _ = basis.shape
    gram = np.empty((nj, nj, nb))
    rhs = np.empty((nj, nb))
    for c in range(nb):
        gram[:, :, c] = basis[:, c] @ basis[:, c].T
        rhs[:, c] = basis[:, c] @ target[c]
    return gram, rhs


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


def _constrained_quadratic(h, g, lo, hi, big_g, bound, x) -> tuple[np.ndarray, np.ndarray | None]:
    """(x, ν): argmin xᵀHx − 2gᵀx over lo <= x <= hi and G x <= b, and the multipliers ν of
    the rows of G (∂ of the minimum with respect to b is −ν). Exactly, as a least-distance
    problem solved by NNLS (:func:`_least_distance`); where that fails, SLSQP (Kraft 1988)
    from ``x`` scaled toward 0 until feasible (ν None), or that scaled start where SLSQP
    fails or leaves the set."""
    with np.errstate(all="ignore"):
        excess = big_g @ x
        ratio = np.where(excess > bound, np.maximum(bound, 0.0) / excess, 1.0)
    start = np.clip(x * float(np.nan_to_num(ratio.min(), nan=0.0)), lo, hi)

    def value(v):
        return v @ h @ v - 2 * g @ v

    exact = _least_distance(h, g, lo, hi, big_g, bound)
    if exact is EMPTY:  # no feasible point: SLSQP would end at the start, unmoved
        return start, (np.zeros(len(bound)) if ratio.min() <= 0 else None)
    if exact is not None and value(exact[0]) <= value(start) + 1e-12 * abs(value(start)):
        return exact
    res = minimize(lambda v: (value(v), 2 * (h @ v) - 2 * g), start, jac=True,
                   method="SLSQP",
                   bounds=[(None if not np.isfinite(a) else a, None if not np.isfinite(b) else b)
                           for a, b in zip(lo, hi, strict=True)],
                   constraints=[{"type": "ineq", "fun": lambda v: bound - big_g @ v,
                                 "jac": lambda v: -big_g}],
                   options={"ftol": 1e-12, "maxiter": 200})
    feasible = np.all(big_g @ res.x <= bound + 1e-9) and np.all(res.x >= lo - 1e-12)
    better = value(res.x) <= value(start)
    return (np.clip(res.x, lo, hi) if feasible and better else start), None


RIDGE = 1e-12
"""Eigenvalues of H below this fraction of its largest are raised to it in
:func:`_least_distance` (a semi-definite H: the solution is then the one of least such
norm; the loss changes by that fraction at most)."""


EMPTY = "empty"
"""What :func:`_least_distance` answers where no point meets the constraints."""


def _least_distance(h, g, lo, hi, big_g, bound):
    """(x, ν) of :func:`_constrained_quadratic` by Lawson & Hanson's reduction (Solving Least
    Squares Problems, 1974, ch. 23): with H = QΛQᵀ, x = QΛ^(-1/2) y + H⁻¹g turns the problem
    into min |y|² s.t. E y >= f (LDP), whose solution is y = Eᵀu / (1 − fᵀu) for u the NNLS
    solution of min |[Eᵀ; fᵀ] u − (0, 1)|, with multipliers 2u / (1 − fᵀu) (1 − fᵀu is the
    squared residual: 0 where the set is empty). :data:`EMPTY` where it is, None where the
    answer is not feasible to rounding (then the caller tries SLSQP)."""
    lam, q = np.linalg.eigh(h)
    top = lam.max(initial=0.0)
    if not top > 0:
        return None
    lam = np.maximum(lam, RIDGE * top)
    t = q / np.sqrt(lam)                     # x = t y + x_u
    x_u = q @ ((q.T @ g) / lam)
    eye = np.eye(len(g))
    up, down = np.isfinite(hi), np.isfinite(lo)
    rows = np.concatenate([big_g, eye[up], -eye[down]])
    limits = np.concatenate([bound, hi[up], -lo[down]])
    e = -rows @ t                            # rows x <= limits  <=>  e y >= f
    f = rows @ x_u - limits
    scale = np.maximum(np.abs(e).max(axis=1), np.abs(f))
    scale = np.where(scale > 0, scale, 1.0)  # row scaling: the same set, better conditioned
    e, f = e / scale[:, None], f / scale
    n = len(g)
    a = np.zeros((n + 1, len(f)))
    a[:n] = e.T
    a[n] = f
    rhs = np.zeros(n + 1)
    rhs[n] = 1.0
    try:
        u = nnls(a, rhs, maxiter=50 * a.shape[1])[0]
    except RuntimeError:  # NNLS iteration limit
        return None
    denom = 1.0 - f @ u
    if not denom > 1e-300:
        return EMPTY
    x = t @ (e.T @ u / denom) + x_u
    slack = limits - rows @ x
    if np.any(slack < -1e-9 * np.maximum(1.0, np.abs(limits))):
        return EMPTY if denom < 1e-10 else None
    x = np.clip(x, lo, hi)
    nu = 2 * u / denom / scale               # per row of the unscaled constraints
    return x, nu[:len(bound)]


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
