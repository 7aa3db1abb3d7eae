"""Across materials: the models × materials error matrix, and the models ranked by how far
each is, on the whole, from the best model of each material.

The error is the one :func:`brdfkit.reports.compare.error_metric` names: the statistic
the reports rank by where it is an error (the fitted or the held-out loss), else the
fitted loss. Raw errors of different materials are not comparable: a bright, glossy
material's error is orders of magnitude above a matte one's, so a mean or median of them
is decided by the few brightest materials. Each model's error on a material is therefore
divided by the best model's error on that material (1: the best there; 3: three times its
error), and the models are ranked by the geometric mean of these ratios over the
materials (the mean of their logarithms: "1.5×" means 1.5× the best error, typically). A
model fitted to fewer materials (a fit that failed) ranks after those fitted to all.
"""

from __future__ import annotations

import numpy as np

from brdfkit.reports.compare import error_metric, times


def overview(reports: list[dict]) -> dict:
    """From per-table compare reports (same primary loss and ranking statistic): {"metric",
    "materials", "matrix" {spec: {material: error}}, "ratios" {spec: {material: error / the
    best error there}}, "ranks" {spec: {material: rank}}, "summary" [{spec, family,
    geomean_ratio, worst_ratio, median, mean_rank, materials}] ranked (module doc),
    "headline", "verdicts", "best" and "winners" {material: ...}}."""
    loss = reports[0]["primary_loss"]
    by, metric = error_metric(reports[0]["rank"], loss)
    materials = [r["table"] for r in reports]
    matrix, ratios, ranks = {}, {}, {}
    for r in reports:
        rows = r["rankings"][loss][by]
        best = rows[0]["value"] if rows else None
        for k, row in enumerate(rows, start=1):
            matrix.setdefault(row["spec"], {})[r["table"]] = row["value"]
            ratios.setdefault(row["spec"], {})[r["table"]] = _ratio(row["value"], best)
            ranks.setdefault(row["spec"], {})[r["table"]] = k
    summary = []
    for spec, row in matrix.items():
        q = np.array(list(ratios[spec].values()))
        summary.append({"spec": spec, "family": reports[0]["fits"][loss][spec]["family"],
                        "geomean_ratio": float(np.exp(np.mean(np.log(q)))),
                        "worst_ratio": float(q.max()),
                        "median": float(np.median(list(row.values()))),
                        "mean_rank": float(np.mean(list(ranks[spec].values()))),
                        "materials": len(q)})
    summary.sort(key=lambda s: (-s["materials"], s["geomean_ratio"]))
    verdicts = {r["table"]: r["verdict"] for r in reports}
    head = ("No model could be fitted." if not summary
            else _headline(summary, metric, len(materials), verdicts))
    return {"metric": metric, "materials": materials, "matrix": matrix, "ratios": ratios,
            "ranks": ranks, "summary": summary, "headline": head, "verdicts": verdicts,
            "best": {r["table"]: r["best"] for r in reports},
            "winners": {r["table"]: r["winner"] for r in reports}}


def _ratio(value: float, best: float) -> float:
    """``value / best``; where the best error is 0 (an exact fit), 1 for another exact fit
    and infinity for any other."""
    if best > 0:
        return value / best
    return 1.0 if value <= best else float("inf")


def _headline(summary, metric, n, verdicts) -> str:
    best = summary[0]
    text = (f"Across {n} materials, {best['spec']} comes closest to the best model of each: "
            f"its {metric} error is {times(best['geomean_ratio'])} the best one's (geometric mean "
            f"over the materials; mean rank {best['mean_rank']:.1f})")
    if len(summary) > 1:
        second = summary[1]
        text += f", against {times(second['geomean_ratio'])} for the next, {second['spec']}"
    unfit = [m for m, v in verdicts.items() if v == "no-model-fits"]
    if unfit:
        text += (f"; no model reproduces {len(unfit)} of the {n} ({', '.join(unfit)})")
    return text + "."
