"""Fit every model to one measured table and rank the fits under every metric.

The default model list (:data:`DEFAULT_MODELS`) is read from the model classes:
every registered model that is ``compared`` (the generic ``microfacet`` is not:
its published instances are registered models): a model that carries its own
diffuse term (or is one) alone, since a second diffuse term only duplicates it; a
specular lobe with no diffuse term of its own (a ``diffuse_partner``) as
``partner + model`` only, since that sum holds the lobe alone (at a diffuse albedo
of 0) and a measured material's lobe alone is a fit no one reads; and the further
sums a class names (``compared_sums``: a retro-reflective lobe with a forward
specular lobe). ``--models`` fits any other spec, a lobe alone included.

Each model is fitted with :func:`brdfkit.fitting.fit` exactly as ``brdfkit
fit TABLE --model SPEC --loss L --seed S`` does (same defaults), so the
numbers agree. A fit is made under each requested loss; a FitResult also
holds the value of every other metric at its optimum, so the ranking is
given under every metric (``LOSS_NAMES`` and the mean RMSE), each from the
fits made under the first loss. A model that raises or does not converge is
recorded with its error, not fatal.

Each fit record carries the fit's statistics (``FitResult.stats``: samples n,
parameters varied k, AIC, BIC, reduced χ², held-out loss, relative RMSE). The
report's own ranking — the one its headline, winner and verdict speak of — is by
one statistic (``rank``, :data:`RANKS`): the fitted loss, AIC, BIC or the held-out
loss, by default :data:`DEFAULT_RANK`, for the reason in ``RANKS[DEFAULT_RANK]``
(written into report.json as ``rank_reason``). The verdict
(:func:`brdfkit.reports.verdicts.fit_verdict`) judges the best fit under it;
where no model fits, the report names no winner and its headline says so.
"""

from __future__ import annotations

import time
import traceback

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.fitting import LOSS_NAMES, fit
from brdfkit.fitting.cache import FitCache
from brdfkit.fitting.losses import get_loss
from brdfkit.fitting.score import score
from brdfkit.fitting.setup import options_for
from brdfkit.interrupts import reraise_interrupt
from brdfkit.models.registry import REGISTRY, make_model, model_names
from brdfkit.reports.verdicts import NO_FIT_RELATIVE_RMSE, family, fit_verdict, verdicts


def default_models(names=None) -> tuple[str, ...]:
    """The specs compared by default (see the module doc), from the registered classes;
    ``names``: those of these registered models (default: every ``compared`` one)."""
    compared = (list(names) if names is not None
                else [name for name in model_names() if REGISTRY[name].compared])
    alone = [name for name in compared if not REGISTRY[name].diffuse_partner]
    pairs = [f"{REGISTRY[name].diffuse_partner}+{name}" for name in compared
             if REGISTRY[name].diffuse_partner]
    sums = [spec for name in compared for spec in REGISTRY[name].compared_sums]
    return (*alone, *pairs, *sums)


DEFAULT_MODELS = default_models()
METRICS = (*LOSS_NAMES, "rmse")
"""Every error metric a ranking is given under: the losses, and the mean RMSE over bands (1/sr)."""
INFORMATION_CRITERIA = ("aic", "bic")
"""Statistics that are log-likelihoods plus a penalty: compared by difference, not ratio."""
STATISTICS = ("heldout", *INFORMATION_CRITERIA)
"""The fit statistics (``FitResult.stats``) a ranking is also given under."""
RANKS = {
    "heldout": "Ranked by the held-out loss: the fitted loss on a seeded random 20 % of the "
               "samples that the fit did not see. It is in the loss's own units, needs no "
               "model of the noise, and a model with more parameters gains nothing on it by "
               "fitting noise. AIC and BIC count the samples as independent Gaussian errors, "
               "while a BRDF model's misfit is systematic and alike in neighbouring "
               "directions, so their penalty rests on a false count; and on 10⁵–10⁶ samples "
               "it decides only between losses closer than about k ln n / n, so they rank as "
               "the loss does while looking more rigorous.",
    "loss": "Ranked by the fitted loss on the samples the fit saw: a model with more "
            "parameters can only gain on it, so it favours the larger models.",
    "aic": "Ranked by AIC (−2 ln of the fit's likelihood plus 2k): it counts the samples as "
           "independent Gaussian errors, which a systematic misfit is not, and on a large "
           "table its penalty hardly matters: it ranks as the loss does.",
    "bic": "Ranked by BIC (−2 ln of the fit's likelihood plus k ln n): it counts the samples "
           "as independent Gaussian errors, which a systematic misfit is not, and on a large "
           "table its penalty hardly matters: it ranks as the loss does.",
}
"""The statistics a report can be ranked by (``rank``), each with the sentence that says what
it measures and what it assumes (``rank_reason`` in report.json and on the page)."""
DEFAULT_RANK = "heldout"


def check_specs(specs) -> list[str]:
    """The specs, each parsed once so an unknown model fails before any work starts."""
    specs = list(dict.fromkeys(specs))
    if not specs:
        raise BRDFKitError("compare needs at least one model spec")
    for s in specs:
        make_model(s)
    return specs


def check_losses(losses) -> list[str]:
    """The losses, each read once (:func:`brdfkit.fitting.losses.get_loss`), so that an
    unknown one fails before any work starts instead of failing every fit."""
    losses = list(dict.fromkeys(losses))
    if not losses:
        raise BRDFKitError("compare needs at least one loss")
    for loss in losses:
        get_loss(loss)
    return losses


def check_rank(rank: str) -> None:
    """A clear error unless ``rank`` is one of :data:`RANKS`."""
    if rank not in RANKS:
        raise BRDFKitError(f"unknown ranking statistic {rank!r}; known: {', '.join(RANKS)}")


def ranking_key(rank: str, loss: str) -> str:
    """The key of ``report["rankings"][loss]`` that ranking statistic ``rank`` reads."""
    return loss if rank == "loss" else rank


def error_metric(rank: str, loss: str) -> tuple[str, str]:
    """(key of ``report["rankings"][loss]``, name) of the error that a chart on a log axis or
    the overview's ratios show for a report ranked by ``rank``: the ranking statistic where it
    is an error, else (an information criterion, which may be negative) the fitted loss."""
    return ("heldout", f"held-out {loss}") if rank == "heldout" else (loss, loss)


def statistic_label(rank: str, loss: str) -> str:
    """How the headline and the page name ranking statistic ``rank`` of fits under ``loss``."""
    return {"loss": f"{loss} error", "heldout": f"held-out {loss} error", "aic": "AIC",
            "bic": "BIC"}[rank]


def metric_value(record: dict, metric: str) -> float | None:
    """A successful fit record's value under ``metric`` (an error metric or a statistic);
    None where the fit has no such statistic."""
    if metric == "rmse":
        return float(np.mean(record["rmse"]))
    if metric in STATISTICS:
        value = record["stats"][metric]
        return None if value is None else float(value)
    return float(record["losses"][metric])


def fit_record(spec: str, table, loss: str, seed: int, cache: FitCache | None,
               with_checks: bool = True, fit_options: dict | None = None):
    """(record dict, FitResult or None): one model's fit, from the cache where it is there.
    ``fit_options``: further keyword arguments of :func:`brdfkit.fitting.fit` (the cache must
    have been made with the same, so that they are part of its key)."""
    result = cache.load(spec, loss, seed) if cache else None
    if result is not None and not result.stats:
        result = None  # cached before fits had statistics: fit again
    cached = result is not None
    if result is None:
        try:
            model = make_model(spec)
            result = fit(model, table, loss=loss, seed=seed, progress=False,
                         **options_for(model, fit_options))
        except Exception as e:  # a model that raises is reported, not fatal
            reraise_interrupt(e)
            return {"spec": spec, "loss": loss, "status": "error",
                    "error": f"{type(e).__name__}: {e}",
                    "traceback": traceback.format_exc(limit=3), "family": family(spec)}, None
        if cache and result.success:
            cache.save(result, spec, loss, seed)
    record = {"spec": spec, "loss": loss, "family": family(spec),
              "status": "ok" if result.success else "not converged", "cached": cached,
              "fit": {k: v for k, v in result.to_dict().items() if k not in ("trace", "stats")},
              "stats": result.stats, "losses": result.losses, "rmse": result.rmse,
              "loss_value": result.loss_value, "time_s": result.time_s, "nfev": result.nfev}
    if with_checks:
        checks = cache.load_checks(spec, loss, seed) if cache else None
        if checks is None:
            t0 = time.perf_counter()
            try:
                checks = verdicts(result.model, seed=seed)
            except Exception as e:
                reraise_interrupt(e)
                checks = {"error": f"{type(e).__name__}: {e}"}
            checks["time_s"] = time.perf_counter() - t0
            if cache and "error" not in checks:
                cache.save_checks(checks, spec, loss, seed)
        record["checks"] = checks
    return record, result


def ranked(records: list[dict], metric: str) -> list[dict]:
    """The successful records that have a value under ``metric``, sorted by it (best first),
    each with its value, its difference to the best and, for an error (not an information
    criterion, which may be negative), its ratio to the best."""
    values = [(metric_value(r, metric), r) for r in records if r["status"] != "error"]
    ok = sorted(((v, r) for v, r in values if v is not None), key=lambda vr: vr[0])
    if not ok:
        return []
    best = ok[0][0]
    error = metric not in INFORMATION_CRITERIA
    return [{"spec": r["spec"], "value": v, "delta_to_best": v - best,
             "ratio_to_best": v / best if error and best > 0 else None,
             "status": r["status"]} for v, r in ok]


def headline(name: str, ranking: list[dict], label: str, verdict: str = "fits",
             stats: dict | None = None) -> str:
    """The one sentence at the top of a report: who wins, by how much, under which statistic
    (``label``); where no model fits (``verdict``), that none does and the closest one's error
    (its ``stats``) — no winner."""
    if not ranking:
        return f"No model could be fitted to {name}."
    win = ranking[0]
    if verdict == "no-model-fits":
        chi2, rel = stats["chi2_reduced"], stats["relative_rmse"]
        noise = rel is None or rel <= NO_FIT_RELATIVE_RMSE  # then the reduced χ² says it
        return (f"No model reproduces {name}" + (" within its measurement noise" if noise
                                                  else "")
                + f": the closest by {label}, {win['spec']}, still misses it"
                + ("" if rel is None else f" by a relative RMSE of {rel:.2g}")
                + ("" if chi2 is None else (f", about {chi2 ** 0.5:.0f} times the table's "
                                            f"standard errors" if noise else "")
                   + f" (reduced χ² {chi2:.3g})") + ".")
    digits = 3 if win["ratio_to_best"] is not None else 6  # an information criterion: to 0.1
    text = f"{win['spec']} reproduces {name} best: its {label} is {win['value']:.{digits}g}"
    if len(ranking) > 1:
        second, last = ranking[1], ranking[-1]
        text += (f", {_better(win, second)} the runner-up {second['spec']} "
                 f"({second['value']:.{digits}g})")
        if len(ranking) > 2:
            text += f" and {_better(win, last)} {last['spec']}"
    if verdict == "within-noise":
        text += (f"; its residuals are within the measurement noise (reduced χ² "
                 f"{stats['chi2_reduced']:.3g})")
    return text + "."


def _better(win: dict, other: dict) -> str:
    """"2.00× lower than" (an error) or "56.3 below" (an information criterion)."""
    if other["ratio_to_best"] is None:
        return f"{other['value'] - win['value']:.3g} below"
    factor = other["value"] / win["value"] if win["value"] > 0 else float("inf")
    return f"{times(factor)} lower than"


def times(factor: float) -> str:
    """A ratio as the headlines write it: "1.005×", "2.00×", "20×", "4.35e+29×", or
    "infinitely"."""
    if not np.isfinite(factor):
        return "infinitely"
    return (f"{factor:.3f}×" if factor < 1.1 else f"{factor:.2f}×" if factor < 10
            else f"{factor:.3g}×")


def compare_table(table, name: str, specs, losses=("ngan",), seed: int = 0,
                  cache: FitCache | None = None, published=None, on_fit=None,
                  with_checks: bool = True, rank: str = DEFAULT_RANK,
                  fit_options: dict | None = None):
    """Fit ``specs`` to ``table`` under ``losses``; returns (report dict, {loss: {spec:
    FitResult}}). ``published``: {label: PublishedFit} scored on the table;
    ``on_fit(spec, loss, record)`` is called after each fit (progress); ``rank``: the
    statistic of the report's ranking (:data:`RANKS`); ``fit_options``: further keyword
    arguments of :func:`brdfkit.fitting.fit`, the same as ``cache`` was made with."""
    specs = check_specs(specs)
    check_rank(rank)
    losses = list(dict.fromkeys(losses))
    records, results = {}, {}
    for loss in losses:
        records[loss], results[loss] = {}, {}
        for spec in specs:
            record, result = fit_record(spec, table, loss, seed, cache, with_checks,
                                        fit_options)
            records[loss][spec] = record
            if result is not None:
                results[loss][spec] = result
            if on_fit is not None:
                on_fit(spec, loss, record)
    primary = losses[0]
    rankings = {loss: {m: ranked(list(records[loss].values()), m)
                       for m in (*METRICS, *STATISTICS)} for loss in losses}
    ranking = rankings[primary][ranking_key(rank, primary)]
    best = ranking[0]["spec"] if ranking else None
    stats = records[primary][best]["stats"] if best else None
    verdict = fit_verdict(best, stats)
    label = statistic_label(rank, primary)
    report = {
        "brdfkit": "compare", "version": 1, "table": name, "seed": seed, "losses": losses,
        "primary_loss": primary, "models": specs, "rank": rank, "rank_label": label,
        "rank_reason": RANKS[rank], **verdict,
        "headline": headline(name, ranking, label, verdict["verdict"], stats),
        "best": best, "winner": None if verdict["verdict"] == "no-model-fits" else best,
        "ranking": ranking, "rankings": rankings, "fits": records,
        "failed": [{"spec": r["spec"], "loss": r["loss"], "status": r["status"],
                    "error": r.get("error", r.get("fit", {}).get("message", ""))}
                   for loss in losses for r in records[loss].values() if r["status"] != "ok"],
        "published": [],
    }
    for label, pf in (published or {}).items():
        s = score(pf, table)
        ours = results[primary].get(pf.spec)  # scored on the same samples: the whole table,
        report["published"].append({  # not the fit's share of it (FitResult.losses)
            "file": label, "model": pf.model, "spec": pf.spec, "losses": s["losses"],
            "rmse": s["rmse"], "brdfkit_spec": pf.spec,
            "brdfkit_losses": None if ours is None else score(ours.model, table)["losses"]})
    return report, results
