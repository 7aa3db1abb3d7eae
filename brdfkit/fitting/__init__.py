"""Fitting models to measured tables: losses, the nlopt driver, FitResult,
published fits and batch fitting.

losses.py (the metrics), data.py (a table's samples, prepared once, bin
averages, the held-out split), setup.py (what a fit varies: ties, fixes, isotropy,
one diffuse term, meaningful Fresnel), constraints.py (directional albedo <= 1),
objective.py (the loss of a parameter vector, linear parameters solved
exactly), driver.py (global + local nlopt search), uncertainty.py (standard
errors, covariance), stats.py (n, k, AIC, BIC, reduced χ², held-out loss),
result.py (FitResult), published.py (the literature's fits),
cache.py (finished fits on disk, keyed by everything that made them), batch.py
(many fits, resumable, local pool or Dask).
"""

from brdfkit.fitting.driver import fit
from brdfkit.fitting.losses import LOSS_NAMES, get_loss
from brdfkit.fitting.result import FitResult

__all__ = ["LOSS_NAMES", "FitResult", "fit", "get_loss"]
