"""``brdfkit compare``: fit, check, draw and write a report per table, and an overview.

With no table it runs on the project's own measurements (:func:`default_tables`:
the table files (every suffix :data:`brdfkit.measured.FORMATS` reads) in
``$BRDFKIT_MEASUREMENTS``, else the shipped ones: the
repository's top-level ``measurements/`` folder, which travels in the wheel as
the package ``brdfkit.measurements`` (pyproject.toml) and is read
through :mod:`importlib.resources`, so an installed brdfkit finds it as a
checkout's editable install does). Output (``out``):

- one table: ``out`` (default ``reports/<table name>/``) holds index.html,
  report.json, the figures (PNG) and ``fits/`` (the cache);
- several: ``out`` (default ``reports/compare/``, or ``reports/measurements/``
  for the shipped set) holds the overview (index.html, overview.json,
  overview.png) and one sub-report per table in ``out/<table name>/``.

Published fits: when a table's file name (its stem) is a MERL material name
found in the published-fit files (``$BRDFKIT_PUBLISHED_FITS``, else
``../shared/data/published-fits`` from the working directory, i.e. beside the
repository when run from its root; they are not shipped), each mapped
published fit is scored on the table with every loss, beside brdfkit's own
fit of the same model.
"""

from __future__ import annotations

import json
import os
import signal
import time
from collections import deque
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, as_completed, wait
from contextlib import contextmanager
from importlib import resources
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from brdfkit import __version__
from brdfkit.errors import BRDFKitError
from brdfkit.files import atomic_write, check_directory
from brdfkit.fitting.cache import FitCache, table_hash
from brdfkit.interrupts import reraise_interrupt
from brdfkit.measured import FORMATS, read_table
from brdfkit.models.warm import compile_models, kernel_groups
from brdfkit.parallel import share_cores
from brdfkit.progress import Progress
from brdfkit.reports import figures as fig
from brdfkit.reports.compare import (
    DEFAULT_MODELS,
    DEFAULT_RANK,
    check_losses,
    check_rank,
    check_specs,
    compare_table,
    error_metric,
    fit_record,
)
from brdfkit.reports.html import overview_page, table_page
from brdfkit.reports.overview import overview

SHIPPED_MEASUREMENTS = "brdfkit.measurements"
"""The package that holds the shipped measurement tables (package data, see pyproject.toml)."""
PUBLISHED_FITS = Path("..", "shared", "data", "published-fits")
"""Where the published fits are looked for without $BRDFKIT_PUBLISHED_FITS (working dir)."""
ERROR_MAP_MODELS = 3
"""The error-map figure shows the best few fits and the worst."""


def default_tables() -> list[Path]:
    """The tables ``brdfkit compare`` reads when given none: the table files (a suffix
    that :data:`~brdfkit.measured.FORMATS` reads) in ``$BRDFKIT_MEASUREMENTS``, else the
    shipped measurements (see the module doc), sorted by name."""
    if os.environ.get("BRDFKIT_MEASUREMENTS"):
        where = Path(os.environ["BRDFKIT_MEASUREMENTS"])
        tables = sorted(t for t in where.iterdir() if _is_table(t)) if where.is_dir() else []
        if not tables:
            raise BRDFKitError(f"{where} (BRDFKIT_MEASUREMENTS): no measurement tables "
                               f"({', '.join(sorted(FORMATS))}) found; give TABLE files")
        return tables
    try:
        shipped = resources.files(SHIPPED_MEASUREMENTS)
    except ModuleNotFoundError:
        shipped = None
    tables = sorted((t for t in shipped.iterdir() if _is_table(t)),
                    key=lambda t: t.name) if shipped is not None else []
    if not tables:
        raise BRDFKitError(f"the shipped measurements ({SHIPPED_MEASUREMENTS}) are not "
                           "installed; give TABLE files, set BRDFKIT_MEASUREMENTS, or install "
                           "brdfkit (pip install .)")
    if not all(isinstance(t, Path) for t in tables):  # e.g. brdfkit imported from a zip file
        raise BRDFKitError(f"the shipped measurements ({SHIPPED_MEASUREMENTS}) are not files "
                           "on disk; give TABLE files, or set BRDFKIT_MEASUREMENTS")
    return tables


def _is_table(path) -> bool:
    """Whether ``path`` names a file of a table format (by its suffix)."""
    return path.is_file() and Path(path.name).suffix.lower() in FORMATS


def published_fits(name: str) -> dict:
    """{fit file name: PublishedFit} of the published fits of MERL material ``name``."""
    return published_fits_of([name])[name]


def published_fits_of(names) -> dict[str, dict]:
    """{name: {fit file name: PublishedFit}} of MERL materials ``names``, each file read once."""
    from brdfkit.fitting.published import read_fits

    out = {name: {} for name in names}
    where = Path(os.environ.get("BRDFKIT_PUBLISHED_FITS") or PUBLISHED_FITS)
    if not where.is_dir():
        return out
    for path in sorted(where.glob("*.fit")):
        fits = read_fits(path)
        for name in out:
            if name in fits:
                out[name][path.name] = fits[name]
    return out


def _json(path: Path, data) -> None:
    with atomic_write(path, "w") as f:
        json.dump(data, f, separators=(",", ":"), default=_plain)


def _plain(x):
    if isinstance(x, np.generic):
        return x.item()
    if isinstance(x, np.ndarray):
        return x.tolist()
    raise TypeError(f"not JSON serializable: {type(x).__name__}")


def _figure_view(table):
    """The table as figures evaluate it: isotropic lookup where every incidence has φi = 0
    (the shipped isotropic measurements), so a sphere lit from any azimuth finds its
    rotated twin; the fits never see this (they use the samples themselves)."""
    from dataclasses import replace

    if table.is_grid or table.wi is None or np.any(np.abs(table.wi[:, 1]) > 1e-9):
        return table
    return replace(table, space="isotropic")


def _incidences_deg(table) -> np.ndarray:
    if table.is_grid:
        return np.array([0.0, 30.0, 60.0])
    return np.unique(np.round(np.degrees(np.arccos(np.clip(table.wi[:, 2], -1, 1))), 3))


def make_figures(report: dict, table, results: dict, out: Path, log=print) -> dict:
    """Draw every figure of one table's report into ``out``; returns {key: file name}.
    A figure that fails is logged and left out, not fatal."""
    loss = report["primary_loss"]
    ranking = report["ranking"]
    files = {}
    if not ranking:
        return files
    best_spec = report["best"]
    best = results[loss][best_spec]
    chart_key, chart_metric = error_metric(report["rank"], loss)  # the chart's axis is log
    view = _figure_view(table)
    inc = _incidences_deg(table)
    families = {s: r["family"] for s, r in report["fits"][loss].items()}
    picks = [r["spec"] for r in ranking[:ERROR_MAP_MODELS]]
    if len(ranking) > ERROR_MAP_MODELS:
        picks.append(ranking[-1]["spec"])
    jobs = {
        "ranking": ("ranking.png", lambda p: fig.ranking_chart(
            report["rankings"][loss][chart_key], families, chart_metric, p,
            title=f"{report['table']}: {chart_metric} error per model")),
        "spheres": ("spheres.png", lambda p: report.__setitem__(
            "spheres", fig.spheres(view, best, p, label=best_spec))),
        "lobes": ("lobes.png", lambda p: fig.lobes(
            view, best, p, float(inc[np.argmin(np.abs(inc - 45))]), label=best_spec)),
        "polar": ("polar.png", lambda p: fig.polar_slices(
            view, best, p, tuple(inc[np.linspace(0, len(inc) - 1, min(3, len(inc)))
                                    .round().astype(int)]), label=best_spec)),
        "errors": ("errors.png", lambda p: fig.error_maps(
            table, {s: results[loss][s] for s in picks}, p)),
    }
    for key, (name, draw) in jobs.items():
        t0 = time.perf_counter()
        try:
            draw(out / name)
            files[key] = name
        except Exception as e:  # a figure that cannot be drawn is noted, not fatal
            reraise_interrupt(e)
            report.setdefault("figure_errors", {})[key] = f"{type(e).__name__}: {e}"
            log(f"figure {key} failed: {type(e).__name__}: {e}")
        report.setdefault("figure_times_s", {})[key] = time.perf_counter() - t0
    return files


def report_table(path: Path, out: Path, specs, losses, seed: int, progress=None,
                 figures: bool = True, command: str = "", rank: str = DEFAULT_RANK,
                 fit_options: dict | None = None) -> dict:
    """Fit, check, draw and write one table's report into ``out``; returns the report.
    ``rank`` and ``fit_options``: as for :func:`run_compare`."""
    path = Path(path)
    table = read_table(path)
    name = path.stem
    out.mkdir(parents=True, exist_ok=True)
    digest = table_hash(path)
    cache = FitCache(out / "fits", digest, options=fit_options)
    task = (progress or Progress(False)).task(f"{name}: fitting", len(specs) * len(losses) + 1)

    def on_fit(spec, loss, record):
        task.advance()
        task.retitle(f"{name}: {spec} ({loss}) {record['status']}")

    t0 = time.perf_counter()
    report, results = compare_table(table, name, specs, losses, seed, cache,
                                    published_fits(name), on_fit, rank=rank,
                                    fit_options=fit_options)
    report.update(table_path=str(path), table_sha256=digest, brdfkit_version=__version__,
                  command=command, table_metadata={k: v for k, v in table.metadata.items()
                                                   if isinstance(v, str | int | float)},
                  time_fits_s=time.perf_counter() - t0)
    files = {}
    if figures:
        task.retitle(f"{name}: figures")
        files = make_figures(report, table, results, out,
                             log=(progress.log if progress is not None else print))
    report["figures"] = files
    report["time_total_s"] = time.perf_counter() - t0
    _json(out / "report.json", report)
    with atomic_write(out / "index.html", "w") as f:
        f.write(table_page(report, files))
    task.advance()
    task.retitle(f"{name}: done")
    return report


def run_compare(tables=None, out=None, specs=DEFAULT_MODELS, losses=("ngan",), seed: int = 0,
                progress: bool | None = None, figures: bool = True, command: str = "",
                rank: str = DEFAULT_RANK, fit_options: dict | None = None,
                workers: int = 1) -> dict:
    """The whole ``brdfkit compare`` run; returns {"index": path, "reports": [...],
    "overview": dict or None}. ``rank``: the statistic each report ranks by
    (:data:`brdfkit.reports.compare.RANKS`); ``fit_options``: further keyword arguments of
    :func:`brdfkit.fitting.fit` for every fit (fixed, tied, bounded parameters), part of the
    fits' cache key. ``workers`` > 1: the fits and their checks are made on that many
    processes (:func:`prefit`, one kernel thread each), and each table's report (its
    figures) on them too once its fits are in its fit store, from which it reads them, so
    the reports are the same as with one."""
    check_rank(rank)
    shipped = not tables
    tables = [Path(t) for t in (tables or default_tables())]
    for t in tables:
        if not t.is_file():
            raise BRDFKitError(f"{t}: no such table file")
    names = [t.stem for t in tables]
    if len(set(names)) != len(names):
        raise BRDFKitError("two tables share a file name; each sub-report is named after its "
                           "table: rename one")
    specs = check_specs(specs)
    losses = check_losses(losses)
    if out is None:
        out = Path("reports") / (names[0] if len(tables) == 1
                                 else "measurements" if shipped else "compare")
    out = check_directory(out, "the report directory")
    single = len(tables) == 1
    dirs = [out if single else check_directory(out / t.stem, "a sub-report's directory")
            for t in tables]
    report_args = (specs, losses, seed, None, figures, command, rank, fit_options)
    made = (prefit(tables, dirs, specs, losses, seed, fit_options, workers, progress,
                   report_args) if workers > 1 else {})
    with Progress(progress if len(made) < len(tables) else False) as p:
        reports = [made[i] if i in made else
                   report_table(t, d, specs, losses, seed, p, figures, command, rank,
                                fit_options)
                   for i, (t, d) in enumerate(zip(tables, dirs, strict=True))]
        if single:
            return {"index": out / "index.html", "reports": reports, "overview": None}
        ov = overview(reports)
        files = {}
        if figures:
            fig.overview_chart(ov["matrix"], ov["metric"], out / "overview.png",
                               [x["spec"] for x in ov["summary"]])
            files["overview"] = "overview.png"
        _json(out / "overview.json", ov)
        with atomic_write(out / "index.html", "w") as f:
            f.write(overview_page(ov, files, {n: f"{n}/index.html" for n in names}))
    return {"index": out / "index.html", "reports": reports, "overview": ov}


def prefit(tables, dirs, specs, losses, seed: int, fit_options, workers: int,
           progress: bool | None = None, report_args=None) -> dict:
    """Make every (table, spec, loss) fit and its checks on ``workers`` processes ("spawn",
    one kernel thread each: :func:`brdfkit.parallel.share_cores`), each into
    its table's fit store (``DIR/fits/``), where :func:`report_table` then finds them;
    a fit that fails is left to the report, which records the error. With
    ``report_args`` (:func:`report_table`'s arguments after ``out``), each table's report
    is made on the processes too, as soon as its fits are done (before further fits, so
    that the figures overlap the fits); returns {table index: report}. The largest tables'
    fits go first, so that the last jobs to finish are small. Before any fit, each kernel
    the specs need is compiled (or loaded) by one process (:mod:`brdfkit.models.warm`):
    on a cold numba cache two fits starting together compiled the same kernel twice."""
    order = sorted(range(len(tables)), key=lambda i: -Path(tables[i]).stat().st_size)
    fits = deque((i, (str(tables[i]), str(Path(dirs[i]) / "fits"), spec, loss))
                 for i in order for loss in losses for spec in specs)
    left = {i: len(losses) * len(specs) for i in range(len(tables))}
    ready: deque = deque()  # tables whose fits are all done
    reports = {}
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=get_context("spawn"),
                               initializer=_worker_start, initargs=(workers, os.getpid()))
    groups = kernel_groups(specs)
    with Progress(progress) as p, pool:
        total = len(groups) + len(fits) + (len(tables) if report_args is not None else 0)
        task = p.task(f"fitting on {workers} processes", total)
        running = {}

        def submit():
            with _sigint_held():  # a worker it starts holds SIGINT until it ignores it
                while len(running) < workers and (ready or fits):
                    if ready:
                        i = ready.popleft()
                        fut = pool.submit(report_table, tables[i], dirs[i], *report_args)
                        running[fut] = (i, None)
                    else:
                        i, job = fits.popleft()
                        running[pool.submit(_prefit_one, *job, seed, fit_options)] = (i, job)

        try:
            with _sigint_held():  # each kernel compiled once, before the fits (models.warm)
                compiling = {pool.submit(compile_models, group): group for group in groups}
            for fut in as_completed(compiling):
                fut.exception()  # a kernel that fails fails its fits, which report it
                task.advance()
                task.retitle(f"compiled {', '.join(compiling[fut])}")
            submit()
            while running:
                done, _ = wait(running, return_when=FIRST_COMPLETED)
                for fut in done:
                    i, job = running.pop(fut)
                    if job is None:
                        reports[i] = fut.result()
                        text = f"{Path(tables[i]).stem}: report done"
                    else:
                        status = fut.result()
                        left[i] -= 1
                        if left[i] == 0 and report_args is not None:
                            ready.append(i)
                        text = f"{Path(job[0]).stem}: {job[2]} ({job[3]}) {status}"
                    task.advance()
                    task.retitle(text)
                submit()
        except BaseException:  # an interrupt, or a job's error: stop now, not after the jobs
            _stop_workers(pool)
            raise
    return reports


def _worker_start(workers: int, parent: int) -> None:
    """A :func:`prefit` process: it dies with its parent (even a SIGKILLed one), takes its
    share of the cores, and ignores SIGINT (Ctrl-C reaches the whole process group; the
    parent alone stops, and ends the workers). It was started with SIGINT blocked
    (:func:`_sigint_held`), so that a Ctrl-C while it imports prints no traceback."""
    from brdfkit.fitting.batch import die_with_parent

    die_with_parent(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # a pending one is dropped
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    share_cores(workers)


@contextmanager
def _sigint_held():
    """SIGINT blocked on this thread inside (POSIX; elsewhere nothing changes): a process
    started here inherits the block; one that arrives meanwhile waits, and is handled on
    the way out (or by another thread), never lost."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def _stop_workers(pool) -> None:
    """Cancel the jobs not started and end the running ones at once (the executor's own
    shutdown waits for them; Python 3.14's ``terminate_workers`` does this)."""
    processes = list((pool._processes or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()


def _prefit_one(table_path: str, fits_dir: str, spec: str, loss: str, seed: int,
                fit_options) -> str:
    """One fit of :func:`prefit` in a worker process; returns its status."""
    table = read_table(table_path)
    cache = FitCache(Path(fits_dir), table_hash(table_path), options=fit_options)
    record, _ = fit_record(spec, table, loss, seed, cache, True, fit_options)
    return record["status"]
