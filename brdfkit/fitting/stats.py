"""Statistics to choose between fits: information criteria, reduced χ², the loss on
samples the fit did not see, the relative RMSE.

A fit of n samples minimizes L = Σ_sc K_c ŵ_s g_sc² (``losses``) over the N = n nc
residuals of the nc bands its loss counts. The likelihood: the weighted residuals
e_sc = sqrt(K_c ŵ_s) g_sc are independent Gaussian with one unknown variance s²,
under which minimizing L is maximum likelihood (weighted least squares). At its
maximum, s² = L / N:

    −2 ln L̂ = N (ln(2π L / N) + 1),
    AIC = −2 ln L̂ + 2k          (Akaike 1974, "A new look at the statistical model
                                 identification", IEEE Trans. Autom. Control 19(6)),
    BIC = −2 ln L̂ + k ln n      (Schwarz 1978, "Estimating the dimension of a model",
                                 Annals of Statistics 6(2)),

n the number of observations (a sample is one observation of its nc bands), so
AIC − BIC = k (2 − ln n) exactly. k counts the optimizer's entries
(``Parameters.varying``: fixed and tied parameters are not among them), the
linear ones solved exactly included; an entry per band of a spectral parameter
counts only for a band the loss counts (per-channel fits). The Jacobian of the
map r → e, which does not depend on the model, is left out: compare AIC or BIC
between fits of one table with one loss only; lower is better.

``chi2_reduced`` = Σ ((f − r) / σ)² / (N_σ − k) over the residuals whose table
standard error σ is positive (N_σ of them: an empty goniometer bin has σ = 0), null
for a table without standard errors. About 1 when the model explains the data up to
their noise; well above 1, the model misses structure the noise cannot account for.

``heldout``: the fit's loss on the held-out samples (``FitData.split``), which the
fit never saw; a model that follows the noise of the fitted samples scores worse
there. ``relative_rmse``: sqrt(Σ ŵ (f − r)²) / sqrt(Σ ŵ r²) per band, the mean over
the bands the loss counts where the table is not 0 throughout (a band that is 0
everywhere has no relative error); null where every band is 0.
"""

from __future__ import annotations

import math

import numpy as np

from brdfkit.spectral.quantity import Spectrum

TINY = float(np.finfo(np.float64).tiny)
"""The loss an exact fit (L = 0) is given in the likelihood, so that AIC and BIC exist."""

def fitted_entries(params, channels) -> np.ndarray:
    """Per optimizer entry (``Parameters.to_vector`` order), whether the fit determines
    it: all, except the per-band entries of a spectral parameter for bands the loss does
    not count."""
    channels = np.asarray(channels) > 0
    nb = len(channels)
    out = []
    for p in params.varying():
        per_band = isinstance(p.value, Spectrum) and p.size == nb > 1
        out.append(channels if per_band else np.ones(p.size, dtype=bool))
    return np.concatenate(out) if out else np.zeros(0, dtype=bool)


def fit_statistics(loss, value: float, f, data, k: int, heldout=None, f_heldout=None) -> dict:
    """{"n", "k", "aic", "bic", "chi2_reduced", "heldout", "heldout_n", "relative_rmse"}
    of a fit with loss ``value`` and values ``f`` on ``data``; ``f_heldout`` its values on
    ``heldout`` (module doc). Numbers that are not defined are None."""
    counted = np.asarray(data.channels) > 0
    n = data.n
    n_resid = n * int(counted.sum())
    # an exact fit (L = 0) at the smallest positive L, so that it still ranks first
    m2lnl = n_resid * (math.log(2 * math.pi * max(value, TINY) / n_resid) + 1)
    held = None
    if heldout is not None:
        held = loss.value(f_heldout, heldout.r, heldout.cos_i, heldout.cos_o, heldout.w_hat,
                          heldout.channels)
    rel = relative_rmse(f, data.r, data.w_hat)[counted]
    rel = float(np.mean(rel[np.isfinite(rel)])) if np.isfinite(rel).any() else None
    return {"n": n, "k": k, "aic": _finite(m2lnl + 2 * k),
            "bic": _finite(m2lnl + k * math.log(n)),
            "chi2_reduced": _chi2_reduced(f, data, k, counted), "heldout": _finite(held),
            "heldout_n": 0 if heldout is None else heldout.n, "relative_rmse": _finite(rel)}


def relative_rmse(f, r, w_hat) -> np.ndarray:
    """sqrt(Σ ŵ (f − r)²) / sqrt(Σ ŵ r²) per band."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.sqrt(w_hat @ (f - r) ** 2 / (w_hat @ r**2))


def _chi2_reduced(f, data, k, counted):
    if data.sigma is None:
        return None
    sigma = data.sigma[:, counted]
    known = sigma > 0
    dof = int(known.sum()) - k
    if dof <= 0:
        return None
    z = (f[:, counted] - data.r[:, counted])[known] / sigma[known]
    return _finite(float(z @ z / dof))


def _finite(x):
    return float(x) if x is not None and math.isfinite(x) else None
