"""Fit many (table, model) pairs, on a local process pool or a Dask cluster, resumably.

Results live in ``DIR/results.sqlite`` (table ``fits``, one row per (table,
model, loss), committed as each fit arrives), each fit's JSON in ``DIR/fits/``
(the fit store, :mod:`brdfkit.fitting.cache`), and exports ``DIR/results.csv``
and ``DIR/results.json`` (rewritten atomically at the end of every run, also an
interrupted one). Each row carries the fit's key (:func:`brdfkit.fitting.cache.
fit_key`: the table's content, the spec, the loss, the seed, the other fit
options, brdfkit's version). A rerun skips every pair whose row says ``done``
under the key the run would give it, and takes a pair whose fit is already in
the store under that key from there; so killing a batch and rerunning it loses
no finished fit and redoes none, while a rerun with another seed, cutoff or
optimizer, or after a table changed, fits again (and replaces the pair's row).
A pair that failed is kept with its error and tried again on the next run. A
database from before keys (no ``key`` column) gets the column, empty: its
pairs are fitted again once.

Workers: ``concurrent.futures.ProcessPoolExecutor`` (``workers``, default the
CPU count; "spawn" processes), or, with ``scheduler``, a Dask distributed
cluster: an address such as ``tcp://host:8786`` or a ``dask.distributed``
Client / cluster object (install the ``dask`` extra).
"""

from __future__ import annotations

import csv
import io
import json
import os
import sqlite3
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from multiprocessing import get_context
from pathlib import Path

from brdfkit.errors import BRDFKitError
from brdfkit.files import atomic_write
from brdfkit.fitting.cache import FitCache, table_hash
from brdfkit.parallel import share_cores

DB_NAME = "results.sqlite"
COLUMNS = ("table_path", "model", "loss", "status", "loss_value", "rmse", "nfev", "time_s",
           "fit_file", "error", "finished", "key")
SCHEMA = """CREATE TABLE IF NOT EXISTS fits (
    table_path TEXT, model TEXT, loss TEXT, status TEXT, loss_value REAL, rmse TEXT,
    nfev INTEGER, time_s REAL, fit_file TEXT, error TEXT, finished TEXT, key TEXT,
    PRIMARY KEY (table_path, model, loss))"""


def fit_pair(table_path: str, spec: str, options: dict) -> dict:
    """Fit one pair (runs in a worker): {"fit": FitResult dict} or {"error": message}.

    A worker process takes its share of the cores for the compiled kernels (one thread
    where the pool's size is not known: brdfkit.parallel.share_cores)."""
    share_cores()
    from brdfkit.fitting.driver import fit
    from brdfkit.measured.formats import read_table
    from brdfkit.models.registry import make_model

    try:
        result = fit(make_model(spec), read_table(table_path), **options)
        return {"fit": result.to_dict()}
    except BRDFKitError as e:
        return {"error": str(e)}


def run_batch(tables, specs, out_dir, *, workers: int | None = None, scheduler=None,
              options: dict | None = None, progress: bool = False, on_result=None) -> dict:
    """Fit every (table, spec) pair not yet done; returns counts and the export paths.

    ``options``: keyword arguments of :func:`brdfkit.fitting.fit` (default loss ngan,
    seed 0). ``on_result(row)`` is called after each row is committed (an exception
    there stops the batch, as a kill would, after that row)."""
    options = dict(options or {})
    loss = options.setdefault("loss", "ngan")
    seed = options.get("seed", 0)
    out = Path(out_dir)
    tables = [str(Path(t).resolve()) for t in tables]
    for t in tables:
        if not Path(t).is_file():
            raise BRDFKitError(f"{t}: no such table file")
    _check_specs(specs)
    fit_options = {k: v for k, v in options.items() if k not in ("loss", "seed")}
    stores = {t: FitCache(out / "fits", table_hash(t), fit_options) for t in set(tables)}
    out.mkdir(parents=True, exist_ok=True)
    db = sqlite3.connect(out / DB_NAME)
    try:
        _open(db)
        done = set(db.execute("SELECT table_path, model, key FROM fits "
                              "WHERE status = 'done' AND loss = ?", (loss,)))
        pairs = [(t, s) for t in tables for s in specs]
        todo = [(t, s) for t, s in pairs if (t, s, stores[t].key(s, loss, seed)) not in done]
        counts = {"pairs": len(pairs), "skipped": len(pairs) - len(todo), "fitted": 0,
                  "failed": 0}

        def record(t, s, outcome, stored=False):
            row = _record(db, out, stores[t], t, s, loss, seed, outcome, stored)
            counts["skipped" if stored else "fitted" if row["status"] == "done"
                   else "failed"] += 1
            if on_result is not None:
                on_result(row)

        try:
            pending = []
            for t, s in todo:  # a fit the store already holds under this key: no refit
                stored = stores[t].load(s, loss, seed)
                if stored is None:
                    pending.append((t, s))
                else:
                    record(t, s, {"fit": stored.to_dict()}, stored=True)
            for (t, s), outcome in _execute(pending, options, workers, scheduler, progress):
                record(t, s, outcome)
        finally:
            counts.update(export(db, out))
    finally:
        db.close()
    return counts


def _open(db) -> None:
    """Create the table, or give one from before keys its (empty) key column."""
    db.execute(SCHEMA)
    if "key" not in {r[1] for r in db.execute("PRAGMA table_info(fits)")}:
        with db:
            db.execute("ALTER TABLE fits ADD COLUMN key TEXT")


def _check_specs(specs):
    from brdfkit.models.registry import make_model

    if not specs:
        raise BRDFKitError("a batch needs at least one model spec (specs is empty)")
    for s in specs:
        make_model(s)  # an unknown or unparsable spec fails before any work starts


def _execute(pending, options, workers, scheduler, progress):
    """Yield ((table, spec), outcome) as the fits finish."""
    if not pending:
        return
    bar = _bar(progress, len(pending))
    try:
        if scheduler is not None:
            yield from _dask(pending, options, scheduler, bar)
            return
        size = workers or os.cpu_count() or 1
        with ProcessPoolExecutor(max_workers=size, mp_context=get_context("spawn"),
                                 initializer=share_cores, initargs=(size,)) as pool:
            futures = {pool.submit(fit_pair, t, s, options): (t, s) for t, s in pending}
            try:
                for fut in as_completed(futures):
                    bar.advance()
                    yield futures[fut], fut.result()
            finally:
                for fut in futures:
                    fut.cancel()
    finally:
        bar.close()


def _dask(pending, options, scheduler, bar):
    try:
        from dask.distributed import Client
        from dask.distributed import as_completed as dask_completed
    except ImportError:
        raise BRDFKitError("a Dask scheduler needs dask.distributed: pip install "
                           "'brdfkit[dask]'") from None
    own = not isinstance(scheduler, Client)
    client = Client(scheduler) if own else scheduler  # an address or a cluster object
    try:
        futures = {client.submit(fit_pair, t, s, options, pure=False): (t, s)
                   for t, s in pending}
        try:
            for fut in dask_completed(list(futures)):
                bar.advance()
                yield futures[fut], fut.result()
        finally:
            client.cancel(list(futures))
    finally:
        if own:
            client.close()


def _record(db, out: Path, store: FitCache, table: str, spec: str, loss: str, seed: int,
            outcome: dict, stored: bool = False) -> dict:
    """Commit one pair's row, after writing its fit into the store (unless it came from
    there, ``stored``)."""
    finished = time.strftime("%Y-%m-%dT%H:%M:%S")
    row = dict.fromkeys(COLUMNS)
    row.update(table_path=table, model=spec, loss=loss, finished=finished,
               key=store.key(spec, loss, seed))
    if "fit" in outcome:
        d = outcome["fit"]
        path = store.path(spec, loss, seed) if stored else store.save(d, spec, loss, seed)
        row.update(status="done", loss_value=d["loss_value"], rmse=json.dumps(d["rmse"]),
                   nfev=d["nfev"], time_s=d["time_s"], fit_file=path.relative_to(out).as_posix())
    else:
        row.update(status="error", error=outcome["error"])
    with db:
        db.execute(f"INSERT OR REPLACE INTO fits ({', '.join(COLUMNS)}) "
                   f"VALUES ({', '.join('?' * len(COLUMNS))})", [row[c] for c in COLUMNS])
    return row


def export(db, out: Path) -> dict:
    """Write results.csv and results.json from the database (atomically)."""
    rows = [dict(zip(COLUMNS, r, strict=True)) for r in db.execute(
        f"SELECT {', '.join(COLUMNS)} FROM fits ORDER BY table_path, model, loss")]
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=COLUMNS)
    writer.writeheader()
    writer.writerows(rows)
    with atomic_write(out / "results.csv", "w") as f:
        f.write(buf.getvalue())
    with atomic_write(out / "results.json", "w") as f:
        json.dump(rows, f, indent=1)
    return {"database": str(out / DB_NAME), "csv": str(out / "results.csv"),
            "json": str(out / "results.json")}


class _NoBar:
    def advance(self):
        pass

    def close(self):
        pass


class _RichBar:
    def __init__(self, total):
        from rich.progress import Progress

        self.progress = Progress(transient=True)
        self.progress.start()
        self.task = self.progress.add_task("fit-batch", total=total)

    def advance(self):
        self.progress.advance(self.task)

    def close(self):
        self.progress.stop()


def _bar(enabled: bool, total: int):
    return _RichBar(total) if enabled else _NoBar()
