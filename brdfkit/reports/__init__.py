"""Reports: fit every model to measured tables, rank them, and write HTML + JSON.

compare.py (the fits and the ranking of one table, kept on disk in the fit
store, brdfkit.fitting.cache), verdicts.py (reciprocity and energy checks of
each fitted model), overview.py (the
ranking across materials), figures.py (each figure of a report), html.py
(index.html), run.py (``brdfkit compare``: all of it, with progress),
export.py (a fit as a Mitsuba 3, pbrt-v4 or glTF 2.0 material), targets.py (those
targets' BSDFs and the measured error of an export).
"""

from brdfkit.reports.compare import DEFAULT_MODELS, compare_table
from brdfkit.reports.run import default_tables, run_compare

__all__ = ["DEFAULT_MODELS", "compare_table", "default_tables", "run_compare"]
