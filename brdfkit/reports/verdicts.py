"""Reciprocity and energy conservation of each fitted model (brdfkit.checks), and whether
the best fit of a table reproduces it.

Each fitted model (its fitted parameters: energy depends on them) gets
``check_reciprocity`` (1024 random pairs) and ``check_albedo`` (directional
albedo ≤ 1 at θi = 0, 45, 75, 89°, φi = 0 and 90°, adaptive quadrature to a relative
:data:`ALBEDO_RTOL`) — a reduced set of the angles ``brdfkit check`` uses, and a tenth of
the tolerance the verdict decides on in place of its 1e-5, to keep a report quick.
The verdict is set against what the model claims (``describe()``): "ok",
"fails, as claimed", "holds (not claimed)" or "CONTRADICTS CLAIM"; the page
words an albedo above 1 of a model that claims energy conservation as "albedo
> 1 at the fitted parameters", since the claims hold only under the
conditions in each model's ``energy_note``, which a fit may leave. The
model's family — empirical or physically based — is the model's own
(``BRDFModel.family``).

:func:`fit_verdict` says whether a table's best fit reproduces it, from the fit's
statistics (``FitResult.stats``): "within-noise" where the table carries standard
errors and the reduced χ² is at most :data:`WITHIN_NOISE_CHI2` (the residuals are
what the noise alone would leave); "no-model-fits" where the relative RMSE (the
weighted RMSE over the weighted RMS of the measured values) exceeds
:data:`NO_FIT_RELATIVE_RMSE` or the reduced χ² exceeds :data:`NO_FIT_CHI2` (the
residuals are ten times the noise); "fits" otherwise. Within-noise is tested
first: residuals the noise explains cannot reject a model, however noisy the table.
"""

from __future__ import annotations

from brdfkit.checks import check_albedo, check_reciprocity
from brdfkit.models.registry import make_model

ALBEDO_THETA_DEG = (0.0, 45.0, 75.0, 89.0)
ALBEDO_PHI_DEG = (0.0, 90.0)
RECIPROCITY_PAIRS = 1024
ALBEDO_RTOL = 1e-4
"""The albedo quadrature's relative tolerance: a tenth of the 1e-3 by which an albedo may
pass 1 (:data:`brdfkit.checks.energy.TOL`). Measured on the 90 fits of the shipped tables
(2026-12-15): against ``brdfkit check``'s 1e-5, the maximum albedo moved by at most 3.7e-5
relative and no verdict changed, in a seventh of the time (22 s against 157 s of checks)."""
WITHIN_NOISE_CHI2 = 2.0
"""A best fit whose reduced χ² is at most this is within the measurement noise."""
NO_FIT_RELATIVE_RMSE = 0.5
"""A best fit whose relative RMSE is above this does not reproduce the table."""
NO_FIT_CHI2 = 100.0
"""Nor does one whose reduced χ² is above this (residuals ~10× the standard errors)."""


def family(spec: str) -> str:
    """'physically based' when every term of ``spec`` is, else 'empirical'."""
    return make_model(spec).family


def verdicts(brdf, seed: int = 0) -> dict:
    """{"reciprocity": {...}, "energy": {...}} of a fitted model (CheckResult dicts, without
    the bulky details)."""
    d = brdf.describe()
    out = {}
    for name, result in (
            ("reciprocity", check_reciprocity(brdf, "rgb", n=RECIPROCITY_PAIRS, seed=seed,
                                              claimed=d["reciprocal"])),
            ("energy", check_albedo(brdf, "rgb", claimed=d["energy_conserving"],
                                    claim_note=d.get("energy_note", ""),
                                    theta_deg=ALBEDO_THETA_DEG, phi_deg=ALBEDO_PHI_DEG,
                                    mc_samples=4096, seed=seed, rtol=ALBEDO_RTOL))):
        r = result.to_dict()
        r.pop("details", None)
        out[name] = r
    return out


def fit_verdict(spec: str | None, stats: dict) -> dict:
    """{"verdict", "verdict_reason"} of the best fit ``spec`` of a table (module doc), from
    its ``FitResult.stats``; ``spec`` None: no model could be fitted."""
    if spec is None:
        return {"verdict": "no-model-fits", "verdict_reason": "No model could be fitted."}
    rel, chi2 = stats["relative_rmse"], stats["chi2_reduced"]
    if rel is None:  # the table is 0 in every band the loss counts
        return {"verdict": "no-model-fits" if chi2 is not None and chi2 > NO_FIT_CHI2 else
                "fits", "verdict_reason": (
                    f"The table is 0 in every band, so no relative error is defined; the best "
                    f"fit is {spec}" + ("." if chi2 is None else f", at a reduced χ² of "
                                                                 f"{chi2:.3g}."))}
    if chi2 is not None and chi2 <= WITHIN_NOISE_CHI2:
        return {"verdict": "within-noise", "verdict_reason": (
            f"The best fit, {spec}, is within the measurement noise: reduced χ² {chi2:.3g} ≤ "
            f"{WITHIN_NOISE_CHI2:g} against the table's standard errors (relative RMSE "
            f"{rel:.2g}).")}
    misses = ([f"relative RMSE {rel:.2g} > {NO_FIT_RELATIVE_RMSE:g}"]
              if rel > NO_FIT_RELATIVE_RMSE else [])
    if chi2 is not None and chi2 > NO_FIT_CHI2:
        misses.append(f"reduced χ² {chi2:.3g} > {NO_FIT_CHI2:g} (residuals about "
                      f"{chi2 ** 0.5:.0f} times the table's standard errors, at a relative "
                      f"RMSE of {rel:.2g})")
    if misses:
        return {"verdict": "no-model-fits", "verdict_reason": (
            f"Even the best fit, {spec}, misses the table: {' and '.join(misses)}.")}
    if chi2 is None:
        return {"verdict": "fits", "verdict_reason": (
            f"The best fit, {spec}, fits: relative RMSE {rel:.2g} ≤ {NO_FIT_RELATIVE_RMSE:g}. "
            "The table carries no standard errors, so whether its residuals are within the "
            "measurement noise cannot be told.")}
    return {"verdict": "fits", "verdict_reason": (
        f"The best fit, {spec}, fits: relative RMSE {rel:.2g} ≤ {NO_FIT_RELATIVE_RMSE:g} and "
        f"reduced χ² {chi2:.3g} ≤ {NO_FIT_CHI2:g}; but its residuals exceed the table's "
        f"standard errors (reduced χ² > {WITHIN_NOISE_CHI2:g}).")}
