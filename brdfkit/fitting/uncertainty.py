"""Standard errors, covariance and correlations of fitted parameters, and warnings for
parameters at a bound.

With the weighted residuals e_sc = sqrt(K_c ŵ_s) g_sc (so that Σ e² is the
loss, ``losses``), their Jacobian J with respect to every fitted entry (the
linear ones included; central differences, step 10⁻⁵ × max(1, |x|), in the
optimizer's coordinates, one-sided at a bound) and N residuals, p entries
(``stats.fitted_entries``):

    cov = s² (JᵀJ)⁻¹,   s² = Σ e² / (N − p)

(the weighted least-squares covariance, as lmfit and scipy's curve_fit
report it). J is computed on a seeded subsample of at most 20,000 samples;
since the weights are normalized, JᵀJ of the subsample estimates the full
one, and N is the full table's count. (JᵀJ)⁻¹ comes from the eigenvectors of
JᵀJ scaled to unit diagonal (D^-½ JᵀJ D^-½, D its diagonal); eigenvalues at
or below 10⁻¹⁰ of the largest count as 0, directions of infinite variance.
An entry in log coordinates gets the error of its value by the delta method,
σ_v = v σ_log v (covariances likewise). Residuals of the log losses are not
affine in f, so their errors are a linearization.

An entry is **undetermined** (no standard error; null in the covariance; the
report says so) when

- its standard error is undefined: the loss does not depend on it (a zero
  column of J) or JᵀJ is singular along it (a component above 10⁻⁶ in an
  eigenvector of eigenvalue 0: two diffuse terms whose split the data cannot
  tell), or
- σ > 100 max(|v|, 0.01): an error a hundred times the value, or, for a value
  near 0 (|v| < 0.01), an error above 1 (a dielectric's extinction k =
  4·10⁻⁵ ± 279, whose Fresnel term is flat in k at 0).

``covariance`` is ``{"names": entry names (Parameters.vector_names), "matrix":
[[...]] (in the parameters' values), "undetermined": [names]}``;
:func:`correlations` gives C_ij = cov_ij / (σ_i σ_j).
"""

from __future__ import annotations

import math

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.fitting.objective import vector_slices
from brdfkit.fitting.stats import fitted_entries

MAX_SAMPLES = 20_000
STEP = 1e-5
AT_BOUND = 1e-6
RCOND = 1e-10
NULL_COMPONENT = 1e-6
UNDETERMINED_RATIO = 100.0
NEAR_ZERO = 0.01
MIN_CORRELATION = 0.1


def standard_errors(objective, params, x, data, loss, value) -> tuple[list[str], dict | None]:
    """Set ``stderr`` of each fitted parameter in ``params`` (None where undetermined);
    return (warnings, covariance) (module doc)."""
    entries = np.flatnonzero(fitted_entries(params, data.channels))
    p = len(entries)
    if p == 0:
        return [], None
    n_resid = data.n * int(np.count_nonzero(data.channels))
    if n_resid <= p:
        return ["no standard errors: not more residuals than parameters"], None
    sub = data.subsample(MAX_SAMPLES, np.random.default_rng(0))
    k = np.sqrt(loss.channel_weights(data.channels))
    scale = np.sqrt(sub.w_hat)[:, None] * k

    def residuals(xv):
        f = objective.eval(xv, sub)
        return (scale * loss.residuals(f, sub.r, sub.cos_i, sub.cos_o)).ravel()

    jac = np.empty((sub.r.size, p))
    for col, i in enumerate(entries):
        h = STEP * max(1.0, abs(x[i]))
        up, down = x.copy(), x.copy()
        up[i] = min(x[i] + h, objective.hi[i])   # one-sided at a bound: the model may
        down[i] = max(x[i] - h, objective.lo[i])  # refuse values outside (k < 0)
        try:
            jac[:, col] = (residuals(up) - residuals(down)) / (up[i] - down[i])
        except BRDFKitError as e:
            return [f"no standard errors: {e}"], None
    if not np.all(np.isfinite(jac)):
        return ["no standard errors: the residuals are not finite near the optimum"], None
    cov, undefined = _covariance(jac.T @ jac, value / (n_resid - p))
    logs = _log_entries(params)[entries]
    with np.errstate(over="ignore"):  # a log entry far out: its value is inf, undetermined
        v = np.where(logs, np.exp(x[entries]), x[entries])
    factor = np.where(logs, v, 1.0)
    cov *= np.outer(factor, factor)
    sigma = np.sqrt(np.diag(cov))
    undetermined = undefined | ~(sigma <= UNDETERMINED_RATIO * np.maximum(np.abs(v), NEAR_ZERO))
    cov[undetermined] = np.nan
    cov[:, undetermined] = np.nan
    full = np.full(len(x), np.nan)
    full[entries] = np.where(undetermined, np.nan, sigma)
    slices = vector_slices(params)
    for pr in params.varying():
        s = [None if math.isnan(e) else float(e) for e in full[slices[pr.spec.name]]]
        pr.stderr = s if len(s) > 1 or pr.spec.spectral else s[0]
    names = [objective.names[i] for i in entries]
    lost = [name for name, u in zip(names, undetermined, strict=True) if u]
    covariance = {"names": names,
                  "matrix": [[None if math.isnan(c) else float(c) for c in row] for row in cov],
                  "undetermined": lost}
    warnings = []
    if lost:
        warnings.append(f"undetermined: {', '.join(lost)} (the data do not fix them: no "
                        f"standard error, or one above {UNDETERMINED_RATIO:g} × "
                        f"max(|value|, {NEAR_ZERO:g}))")
    return warnings, covariance


def _covariance(jtj, s2) -> tuple[np.ndarray, np.ndarray]:
    """(s² (JᵀJ)⁻¹ with NaN where undefined, the entries whose variance is undefined)."""
    d = np.diag(jtj)
    live = d > 0
    cov = np.full(jtj.shape, np.nan)
    undefined = ~live
    if live.any():
        sd = np.sqrt(d[live])
        lam, q = np.linalg.eigh(jtj[np.ix_(live, live)] / np.outer(sd, sd))
        null = lam <= RCOND * lam.max()
        inverse = (q[:, ~null] / lam[~null]) @ q[:, ~null].T
        cov[np.ix_(live, live)] = s2 * inverse / np.outer(sd, sd)
        undefined[np.flatnonzero(live)] = (np.abs(q[:, null]) > NULL_COMPONENT).any(axis=1)
    return cov, undefined


def correlations(covariance: dict | None, minimum: float = MIN_CORRELATION) -> list[tuple]:
    """[(name a, name b, C_ab)] for the pairs of determined entries with |C| > ``minimum``,
    largest |C| first."""
    if not covariance:
        return []
    names = covariance["names"]
    cov = np.array(covariance["matrix"], dtype=np.float64)  # None -> NaN
    sigma = np.sqrt(np.diag(cov))
    with np.errstate(invalid="ignore"):
        c = cov / np.outer(sigma, sigma)
    pairs = [(names[i], names[j], float(c[i, j])) for i in range(len(names))
             for j in range(i + 1, len(names)) if abs(c[i, j]) > minimum]
    return sorted(pairs, key=lambda t: -abs(t[2]))


def _log_entries(params) -> np.ndarray:
    """Per optimizer entry, whether it is the log of the value."""
    flags = [[p.spec.log] * p.size for p in params.varying()]
    return np.concatenate(flags).astype(bool) if flags else np.zeros(0, dtype=bool)


def bound_warnings(objective, x) -> list[str]:
    """One line per fitted entry within 10⁻⁶ of the box width of a bound."""
    out = []
    lo, hi = objective.lo, objective.hi
    width = np.where(np.isfinite(hi - lo), hi - lo, 1.0)
    logs = _log_entries(objective.params)
    for i, name in enumerate(objective.names):
        for bound, side in ((lo[i], "lower"), (hi[i], "upper")):
            if abs(x[i] - bound) <= AT_BOUND * max(width[i], 1e-300):
                value = math.exp(bound) if logs[i] else bound
                out.append(f"{name} is at its {side} bound ({value:g})")
    return out
