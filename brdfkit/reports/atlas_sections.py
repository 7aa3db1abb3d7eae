"""The sections of ``atlas.json``, from the fits the atlas read (the entries of
:class:`brdfkit.reports.atlas.Analyser`).

- ``ngan`` (Ngan et al. 2005, figure 4): each model's error on each material (the error
  :func:`brdfkit.reports.compare.error_metric` names for the ranking statistic: the
  held-out loss by default), the materials sorted by the best model's error, and each
  error divided by the best error on its material (the normalized error). The models are
  ranked as ``brdfkit compare``'s overview ranks them (:func:`brdfkit.reports.overview.
  overview`: by the geometric mean of the normalized errors), from per-material rankings
  made as compare makes them (:func:`brdfkit.reports.compare.ranked`).
- ``classes``: per class (:mod:`brdfkit.reports.classes`), each model's median
  normalized error over the class's materials, the winner (lowest median, among the
  models fitted to every material of the class), its margin over the runner-up (the
  ratio of their medians), and the materials no model reproduces
  (:func:`brdfkit.reports.verdicts.fit_verdict`: relative RMSE above 0.5).
- ``own_vs_published``: every (material, model) with a published fit, both losses on the
  whole table; brdfkit's fit is not worse where own ≤ published × (1 + 10⁻⁶)
  (:data:`TIE_TOLERANCE`, for ties only).
- ``selection``: per material the model each criterion chooses (held-out loss, fitted
  loss, AIC, BIC: ``FitResult.stats``), how often each model is chosen, and how often two
  criteria agree.
- ``validity``: the fits whose directional albedo exceeds 1 + :data:`~brdfkit.fitting.
  constraints.CHECK_TOL` at some incidence, and those with a parameter at a bound.
- ``time``: the median fit time per model.
"""

from __future__ import annotations

import numpy as np

from brdfkit.fitting.constraints import CHECK_TOL, LIMIT
from brdfkit.reports.classes import class_order
from brdfkit.reports.compare import error_metric, ranked, ranking_key, times
from brdfkit.reports.overview import overview
from brdfkit.reports.verdicts import family, fit_verdict

TIE_TOLERANCE = 1e-6
"""Own ≤ published × (1 + this) counts as not worse: a tie, not a win."""
CRITERIA = ("heldout", "loss", "aic", "bic")
"""What a model may be chosen by (``selection``); "loss" is the fitted loss."""
CRITERION_LABELS = {"heldout": "held-out loss", "loss": "fitted loss", "aic": "AIC",
                    "bic": "BIC"}
AGREEMENT = (("heldout", "loss"), ("heldout", "aic"), ("heldout", "bic"), ("aic", "bic"))
ALBEDO_LIMIT = LIMIT + CHECK_TOL
UNKNOWN = "unknown"
"""The verdict of a material whose best fit has no relative RMSE (a band of the table is 0
everywhere: brdfkit.fitting.stats divides by its RMS), which fit_verdict needs."""


def summarise(entries, failed, materials, specs, class_of, loss: str, rank: str,
              unpaired: int = 0) -> dict:
    """atlas.json without its provenance (module doc). ``entries``: the fits read;
    ``failed``: [{"material", "spec", "error"}]; ``class_of``: {material: {"class",
    "why"}} (brdfkit.reports.classes.classify)."""
    fits = {m: {} for m in materials}
    for e in entries:
        fits[e["material"]][e["spec"]] = e
    families = {s: family(s) for s in specs}
    fitted = [m for m in materials if fits[m]]  # a material without any fit is in "failed"
    reports = [_report(m, fits[m], families, loss, rank) for m in fitted or materials]
    ov = overview(reports)
    by, metric = error_metric(rank, loss)
    selection = _selection(reports, loss)
    best = {r["table"]: r["rankings"][loss][by][0] for r in reports if r["rankings"][loss][by]}
    order = sorted(best, key=lambda m: best[m]["value"])
    wins = {s: sum(1 for b in best.values() if b["spec"] == s) for s in specs}
    summary = [{**s, "wins": wins[s["spec"]]} for s in ov["summary"]]
    classes = _classes(ov, fits, class_of, specs)
    atlas = {
        "brdfkit": "atlas", "version": 1, "loss": loss, "rank": rank, "metric": metric,
        "error_key": by, "models": list(specs), "families": families,
        "materials": list(materials),
        "cutoff_deg": sorted({e["cutoff_deg"] for e in entries}),
        "ngan": {"metric": metric, "order": order, "errors": ov["matrix"],
                 "normalized": ov["ratios"], "ranks": ov["ranks"], "best": best},
        "overall": {"summary": summary, "best": summary[0]["spec"] if summary else None,
                    "headline": ov["headline"]},
        "verdicts": ov["verdicts"],
        "fits": {m: {s: _compact(e) for s, e in fits[m].items()} for m in materials},
        "classes": classes,
        "own_vs_published": _own_vs_published(entries, loss, unpaired),
        "selection": selection,
        "validity": _validity(entries, specs),
        "time": _time(entries, specs),
        "failed": list(failed),
    }
    atlas["headline"] = headline(atlas)
    return atlas


def _compact(e: dict) -> dict:
    """One fit's numbers in atlas.json (the whole fit is in ``OUT/fits/``)."""
    return {"status": e["status"], "loss": e["loss_value"], "heldout": e["stats"]["heldout"],
            "aic": e["stats"]["aic"], "bic": e["stats"]["bic"],
            "relative_rmse": e["stats"]["relative_rmse"], "time_s": e["time_s"],
            "nfev": e["nfev"], "max_albedo": e["max_albedo"], "at_bound": e["at_bound"],
            "fit_file": e["fit_file"]}


def _report(material: str, fits: dict, families: dict, loss: str, rank: str) -> dict:
    """One material's fits in the form of a compare report, as far as
    :func:`brdfkit.reports.overview.overview` reads one."""
    records = [{"spec": s, "status": e["status"], "stats": e["stats"], "rmse": e["rmse"],
                "losses": {**e["losses"], loss: e["loss_value"]}} for s, e in fits.items()]
    rankings = {_key(c, loss): ranked(records, _key(c, loss)) for c in CRITERIA}
    ranking = rankings[ranking_key(rank, loss)]
    best = ranking[0]["spec"] if ranking else None
    stats = fits[best]["stats"] if best else None
    verdict = (UNKNOWN if stats and stats["relative_rmse"] is None
               else fit_verdict(best, stats)["verdict"])
    return {"table": material, "primary_loss": loss, "rank": rank,
            "rankings": {loss: rankings}, "best": best, "verdict": verdict,
            "winner": None if verdict == "no-model-fits" else best,
            "fits": {loss: {s: {"family": f} for s, f in families.items()}}}


def _classes(ov: dict, fits: dict, class_of: dict, specs) -> dict:
    members = {}
    for m in ov["materials"]:
        members.setdefault(class_of[m]["class"], []).append(m)
    by_class = {}
    for c in class_order(members):
        mats = members[c]
        medians = {}
        for s in specs:
            q = [ov["ratios"][s][m] for m in mats if m in ov["ratios"].get(s, {})]
            if q:
                medians[s] = {"median_normalized": float(np.median(q)), "materials": len(q)}
        full = [s for s in medians if medians[s]["materials"] == len(mats)] or list(medians)
        ranking = sorted(full, key=lambda s: medians[s]["median_normalized"])
        winner = ranking[0] if ranking else None
        runner = ranking[1] if len(ranking) > 1 else None
        unfit = [m for m in mats if ov["verdicts"][m] == "no-model-fits"]
        rel = [fits[m][winner]["stats"]["relative_rmse"] for m in mats
               if winner in fits[m] and fits[m][winner]["stats"].get("relative_rmse")
               is not None]
        by_class[c] = {
            "materials": mats, "models": medians, "ranking": ranking, "winner": winner,
            "runner_up": runner,
            "margin": (medians[runner]["median_normalized"]
                       / medians[winner]["median_normalized"]) if runner else None,
            "winner_median_relative_rmse": float(np.median(rel)) if rel else None,
            "no_model_fits": unfit,
            "best_per_material": {m: ov["best"][m] for m in mats}}
    return {"of": class_of, "by_class": by_class}


def _terms_differ(own: str, published: str) -> dict:
    """{"terms": {"own", "published"}} where brdfkit's fit describes other BRDFs than the
    published fit it is set against (:func:`brdfkit.reports.atlas.counterpart`: Ngan's
    Ashikhmin-Shirley is a Lambertian beside the lobe, brdfkit's the paper's model with its
    coupled diffuse term, whose ``lambertian_diffuse`` is False), else {}."""
    from brdfkit.fitting.setup import components
    from brdfkit.models import make_model

    if make_model(own).spec == make_model(published).spec or all(
            c.lambertian_diffuse for _, c in components(make_model(own)) if c.has_diffuse):
        return {}  # the same BRDFs: a lobe's own Lambertian in place of lambert's
    return {"terms": {"own": own, "published": published}}


def _own_vs_published(entries, loss: str, unpaired: int) -> dict:
    rows, errors = [], []
    for e in entries:
        for p in e["published"]:
            base = {"material": e["material"], "model": e["spec"], "published_spec": p["spec"],
                    "published_model": p["model"], "file": p["file"], "source": p["source"],
                    "form_differs": {**p["form"], **_terms_differ(e["spec"], p["spec"])}}
            if "error" in p:
                errors.append({**base, "error": p["error"]})
                continue
            own, pub = e["own_on_table"], p["loss"]
            rows.append({**base, "own_loss": own, "published_loss": pub,
                         "ratio": own / pub if pub > 0 else None,
                         "not_worse": bool(own <= pub * (1 + TIE_TOLERANCE))})
    by_source = {}
    for r in rows:
        s = by_source.setdefault(r["source"], {"pairs": 0, "not_worse": 0})
        s["pairs"] += 1
        s["not_worse"] += r["not_worse"]
    same = [r for r in rows if not r["form_differs"]]
    n, k = len(rows), sum(r["not_worse"] for r in rows)
    return {"pairs": n, "not_worse": k, "fraction": k / n if n else None,
            "tolerance": TIE_TOLERANCE, "loss": loss, "by_source": by_source,
            "same_form": {"pairs": len(same), "not_worse": sum(r["not_worse"] for r in same)},
            "unpaired": unpaired, "errors": errors, "rows": rows}


def _key(criterion: str, loss: str) -> str:
    """The key of a material's rankings that ``criterion`` reads."""
    return loss if criterion == "loss" else criterion


def _selection(reports, loss: str) -> dict:
    chosen = {}
    for r in reports:
        picks = {c: r["rankings"][loss][_key(c, loss)][0]["spec"] for c in CRITERIA
                 if r["rankings"][loss][_key(c, loss)]}
        if picks:
            chosen[r["table"]] = picks
    counts = {c: {} for c in CRITERIA}
    for picks in chosen.values():
        for c, s in picks.items():
            counts[c][s] = counts[c].get(s, 0) + 1
    agreement = {}
    for a, b in AGREEMENT:
        both = [p for p in chosen.values() if a in p and b in p]
        agreement[f"{a}_vs_{b}"] = {"agree": sum(p[a] == p[b] for p in both),
                                    "materials": len(both),
                                    "label": f"{CRITERION_LABELS[a]} and {CRITERION_LABELS[b]}"}
    return {"criteria": list(CRITERIA), "labels": CRITERION_LABELS, "counts": counts,
            "agreement": agreement, "chosen": chosen}


def _validity(entries, specs) -> dict:
    above = [e for e in entries if e["max_albedo"]["value"] > ALBEDO_LIMIT]
    bound = [e for e in entries if e["at_bound"]]
    by_model = {}
    for s in specs:
        mine = [e for e in entries if e["spec"] == s]
        by_model[s] = {"fits": len(mine),
                       "albedo_above_1": sum(e in above for e in mine),
                       "at_bound": sum(bool(e["at_bound"]) for e in mine),
                       "max_albedo": max((e["max_albedo"]["value"] for e in mine),
                                         default=None)}
    n = len(entries)
    return {"fits": n, "albedo_limit": ALBEDO_LIMIT,
            "albedo_above_1": {"count": len(above), "fraction": len(above) / n if n else None,
                               "fits": [{"material": e["material"], "model": e["spec"],
                                         **e["max_albedo"]} for e in above]},
            "at_bound": {"count": len(bound), "fraction": len(bound) / n if n else None,
                         "fits": [{"material": e["material"], "model": e["spec"],
                                   "warnings": e["at_bound"]} for e in bound]},
            "by_model": by_model}


def _time(entries, specs) -> dict:
    per = {s: [e["time_s"] for e in entries if e["spec"] == s] for s in specs}
    return {"median_s": {s: float(np.median(v)) for s, v in per.items() if v},
            "fits": {s: len(v) for s, v in per.items()},
            "total_fit_s": float(sum(e["time_s"] for e in entries))}


def headline(atlas: dict) -> str:
    """The page's opening sentences: the best model overall, per class (by how much, and
    where no model fits), and the own-vs-published count."""
    parts = [atlas["overall"]["headline"]]
    for c, s in atlas["classes"]["by_class"].items():
        n = len(s["materials"])
        if s["winner"] is None:
            parts.append(f"{c.capitalize()} ({n}): no model could be fitted.")
            continue
        text = (f"{c.capitalize()} ({n}): {s['winner']} is best, "
                f"{times(s['models'][s['winner']]['median_normalized'])} the best error per "
                "material (median)")
        if s["runner_up"]:
            text += (f", ahead of {s['runner_up']} "
                     f"({times(s['models'][s['runner_up']]['median_normalized'])})")
        unfit = len(s["no_model_fits"])
        if unfit == n:
            text += "; but no model reproduces any of them"
        elif unfit:
            text += f"; no model reproduces {unfit} of them"
        parts.append(text + ".")
    failed = atlas["failed"]
    if failed:
        unfitted = [m for m, by in atlas["fits"].items() if not by]
        parts.append(f"{len(failed)} fits failed and are left out"
                     + (f" ({len(unfitted)} materials have none: {', '.join(unfitted)})"
                        if unfitted else "") + ".")
    ovp = atlas["own_vs_published"]
    if ovp["pairs"]:
        parts.append(f"brdfkit's fit is not worse than the published one in {ovp['not_worse']}"
                     f" of {ovp['pairs']} pairs ({100 * ovp['fraction']:.0f} %).")
    return " ".join(parts)
