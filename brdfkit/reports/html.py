"""index.html of a report: one self-contained page, the figures (PNG) beside it.

The pages are jinja2 templates shipped with the package (``brdfkit/reports/templates``:
``table.html.j2`` for one table, ``overview.html.j2`` across materials, both extending
``base.html.j2``, with ``report.css`` inline and the shared pieces in ``macros.html.j2``),
loaded through :class:`jinja2.PackageLoader`, so they work from an installed wheel as from a
checkout, and rendered with autoescaping on: every value from the report is text. A table's
page follows report.json: the verdict first (does the best fit reproduce the table, and
why), then the headline sentence, why the ranking statistic was chosen, the ranking chart and
table with each fit's statistics, the same fits under other metrics, the spheres, lobes,
slices, error maps, the parameters with their standard errors, the physical checks, the
published fits, failures and provenance. No scripts, no external resources.

This module only formats numbers and verdicts as plain text for the templates.
"""

from __future__ import annotations

from functools import cache

import jinja2
import numpy as np

from brdfkit.reports.compare import times

TABLE_METRICS = ("ngan", "low-e2", "bieron", "rmse")
"""The metrics the page shows each fit under (all are in report.json)."""
VERDICT_TITLES = {"within-noise": "the best fit is within the measurement noise",
                  "fits": "a model fits, not shown to be within the noise",
                  "no-model-fits": "no model reproduces the table"}
"""What the first line of a page says for each verdict (brdfkit.reports.verdicts.fit_verdict)."""


def num(x, digits: int = 3) -> str:
    """A number with ``digits`` significant digits; "—" for None, "nan"/"inf" as they are."""
    if x is None:
        return "—"
    x = float(x)
    return f"{x:.{digits}g}" if np.isfinite(x) else str(x)


def verdict(check: dict | None) -> dict | None:
    """What a check's cell says: {"text", "cls" ("ok", "bad" or ""), "title" (its numbers)},
    or None where there is no verdict."""
    if not check or "verdict" not in check:
        return None
    text = check["verdict"]
    worst = check.get("worst", {})
    if check.get("property") == "albedo" and isinstance(worst.get("value"), float):
        if not check["passed"] and check.get("claimed") is not False:
            # a fitted model's parameters may leave the range its energy claim names
            # (claim_note): say what was found, not that the model's claim is wrong
            where = f" at θi {worst['wi'][0]:g}°" if worst.get("wi") else ""
            text = f"albedo > 1 at the fitted parameters (max {worst['value']:.3g}{where})"
        else:
            text += f" (max {worst['value']:.3g})"
    cls = "bad" if check.get("contradicts_claim") else "ok" if check["verdict"] == "ok" else ""
    return {"text": text, "cls": cls, "title": check.get("summary", "")}


def parameter_text(p: dict) -> str:
    """A fitted parameter's value(s) ± standard error(s), one per band, comma separated."""
    value, err = p.get("value"), p.get("stderr")
    values = value if isinstance(value, list) else [value]
    errs = err if isinstance(err, list) else [err] * len(values)
    return ", ".join(
        (f"{v:.4g}" if isinstance(v, int | float) else str(v))
        + (f" ± {e:.2g}" if isinstance(e, int | float) and isinstance(v, int | float) else "")
        for v, e in zip(values, errs, strict=False))


@cache
def environment() -> jinja2.Environment:
    """The templates' environment (autoescaping on, undefined names are errors)."""
    env = jinja2.Environment(
        loader=jinja2.PackageLoader("brdfkit.reports", "templates"),
        autoescape=jinja2.select_autoescape(("html.j2", "html"), default=True),
        undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True,
        keep_trailing_newline=True)
    env.filters.update(num=num, times=times, parameter_text=parameter_text,
                       mean=lambda v: float(np.mean(v)))
    env.globals.update(describe_verdict=verdict, table_metrics=TABLE_METRICS,
                       verdict_titles=VERDICT_TITLES)
    return env


def table_page(report: dict, figures: dict) -> str:
    """One table's index.html; ``figures`` maps figure keys to file names."""
    return environment().get_template("table.html.j2").render(report=report, figures=figures)


def overview_page(ov: dict, figures: dict, links: dict) -> str:
    """The overview index.html across materials; ``links`` maps material -> sub-report."""
    return environment().get_template("overview.html.j2").render(ov=ov, figures=figures,
                                                                 links=links)
