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
A pair that failed (any exception of its fit, an unreadable table included) is
kept with its error and tried again on the next run. A database from before keys
(no ``key`` column) gets the column, empty: its pairs are fitted again once.

Every option is checked before any work starts (:func:`check_options`): the loss,
the optimizers, the cutoff, the seed, the budgets, and the fixes, starts, bounds
and ties against the batch's models (each model takes the ones that name its
parameters, as in ``brdfkit compare``: :func:`brdfkit.fitting.setup.options_for`).

Workers: ``concurrent.futures.ProcessPoolExecutor`` (``workers``, default the
CPU count; "spawn" processes), or, with ``scheduler``, a Dask distributed
cluster: an address such as ``tcp://host:8786`` or a ``dask.distributed``
Client / cluster object (install the ``dask`` extra). A local worker dies with
the process that started it, however that ends (SIGKILL included): a small
:class:`Reaper` process kills the workers once the batch's process is gone, and
each worker's initializer sets the parent-death signal and watches its parent
(:func:`die_with_parent`); an exception in the batch (an interrupt) kills the
workers at once rather than waiting for their fits. Local workers first compile the
batch's kernels, each once (:mod:`brdfkit.models.warm`). Under Dask, a worker
started by ``dask worker`` runs under a nanny, which it dies with, and a fit
whose worker is lost is run again on another.
"""

from __future__ import annotations

import csv
import ctypes
import inspect
import io
import json
import math
import numbers
import os
import signal
import sqlite3
import subprocess
import sys
import threading
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from multiprocessing import get_context
from pathlib import Path

from brdfkit.errors import BRDFKitError
from brdfkit.files import atomic_write
from brdfkit.fitting.cache import FitCache, table_hash
from brdfkit.interrupts import reraise_interrupt
from brdfkit.models.warm import compile_models, kernel_groups
from brdfkit.parallel import share_cores
from brdfkit.progress import Progress

DB_NAME = "results.sqlite"
COLUMNS = ("table_path", "model", "loss", "status", "loss_value", "rmse", "nfev", "time_s",
           "fit_file", "error", "finished", "key")
SCHEMA = """CREATE TABLE IF NOT EXISTS fits (
    table_path TEXT, model TEXT, loss TEXT, status TEXT, loss_value REAL, rmse TEXT,
    nfev INTEGER, time_s REAL, fit_file TEXT, error TEXT, finished TEXT, key TEXT,
    PRIMARY KEY (table_path, model, loss))"""


PARENT_POLL_S = 1.0
"""How often a local worker looks whether its parent is still there (where the
parent-death signal is not available, and after it as a fallback)."""
PR_SET_PDEATHSIG = 1
"""prctl(2): the signal the calling process gets when its parent dies (Linux)."""
SETUP_KEYS = ("fix", "start", "bounds", "ties", "vary", "anisotropic", "constrained")
NAMED = {"fix": "--fix", "start": "--set", "bounds": "--bound", "ties": "--tie",
         "vary": "--vary", "material": "--material"}
"""fit() options that name model parameters (or a material), and their command-line flags."""


def fit_pair(table_path: str, spec: str, options: dict) -> dict:
    """Fit one pair (runs in a worker): {"fit": FitResult dict} or {"error": message}.
    Any exception of the fit is the pair's error (one bad table fails its pairs, not the
    batch). ``options`` go through :func:`brdfkit.fitting.setup.options_for`: the model
    takes the fixes, starts, bounds and ties that name its parameters.

    A worker process takes its share of the cores for the compiled kernels (one thread
    where the pool's size is not known: brdfkit.parallel.share_cores)."""
    share_cores()
    from brdfkit.fitting.driver import fit
    from brdfkit.fitting.setup import options_for
    from brdfkit.measured.formats import read_table
    from brdfkit.models.registry import make_model

    try:
        model = make_model(spec)
        result = fit(model, read_table(table_path), progress=False, **options_for(model, options))
        return {"fit": result.to_dict()}
    except BRDFKitError as e:
        return {"error": str(e)}
    except Exception as e:  # recorded as the pair's failure, the batch goes on, unless it
        reraise_interrupt(e)  # stands for an interrupt (nlopt wraps one in SystemError)
        return {"error": f"{type(e).__name__}: {e}"}


def die_with_parent(parent: int, poll_s: float = PARENT_POLL_S) -> None:
    """Make this process end when process ``parent`` does (a local worker's initializer).

    On Linux the kernel sends SIGKILL when the parent dies (prctl PR_SET_PDEATHSIG); on
    every system a daemon thread also ends the process (``os._exit``) once
    ``os.getppid()`` is no longer ``parent`` (the orphan was taken over by init or a
    subreaper), looking every ``poll_s`` seconds. A parent already gone when this runs is
    caught by the same test, made right after the prctl call."""
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
    if os.getppid() != parent:
        os._exit(1)

    def watch():
        while os.getppid() == parent:
            time.sleep(poll_s)
        os._exit(1)

    threading.Thread(target=watch, name="brdfkit-parent-watch", daemon=True).start()


def _worker_start(size: int, parent: int) -> None:
    """The initializer of a local worker: die with the parent, leave Ctrl-C to it (the
    parent ends the workers on an interrupt), take a share of the cores."""
    die_with_parent(parent)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    share_cores(size)


def check_options(specs, options: dict) -> None:
    """Raise BRDFKitError for an option that every fit of the batch would refuse, before any
    work starts: one that fit() does not take, an unknown loss or optimizer, a cutoff
    outside (0, 90] degrees, a negative or non-integer seed, budgets below 1, a holdout
    outside [0, 1), an unknown spectral mode; a fix, start, bound, tie or vary that names a
    parameter of none of the models, or that a model that has it refuses (a value out of
    its bounds, an unknown name in a tie's expression, a material it cannot take)."""
    from brdfkit.fitting.driver import GLOBAL, LOCAL, _materials, fit
    from brdfkit.fitting.losses import get_loss
    from brdfkit.fitting.setup import options_for, prepare
    from brdfkit.models.registry import make_model

    known = list(inspect.signature(fit).parameters)[2:]
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise BRDFKitError(f"unknown fit option {unknown[0]!r}; known: {', '.join(known)}")
    get_loss(options.get("loss", "ngan"))
    glob = options.get("global_optimizer", "crs2")
    if glob is not None and glob not in GLOBAL:
        raise BRDFKitError(f"unknown global optimizer {glob!r}; known: {', '.join(GLOBAL)} "
                           "(or none)")
    local = options.get("local_optimizer", "lbfgs")
    if local not in LOCAL:
        raise BRDFKitError(f"unknown local optimizer {local!r}; known: {', '.join(LOCAL)}")
    cutoff = options.get("cutoff_deg", 80.0)
    if not (isinstance(cutoff, int | float) and 0 < cutoff <= 90):
        raise BRDFKitError(f"--cutoff must be in (0, 90] degrees, got {cutoff}")
    seed = options.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or not 0 <= seed < 2**32:
        raise BRDFKitError(f"--seed must be an integer in [0, 2^32), got {seed}")
    for name in ("starts", "global_samples", "global_evals", "local_evals"):
        value = options.get(name)
        if value is not None and (isinstance(value, bool)
                                  or not isinstance(value, numbers.Integral) or value < 1):
            raise BRDFKitError(f"{name} must be a positive integer, got {value}")
    holdout = options.get("holdout", 0.2)
    if not (isinstance(holdout, int | float) and math.isfinite(holdout)
            and 0 <= holdout < 1):
        raise BRDFKitError(f"the holdout fraction must be in [0, 1), got {holdout}")
    if options.get("spectral", "joint") not in ("joint", "per-channel"):
        raise BRDFKitError(f"spectral must be joint or per-channel, got "
                           f"{options['spectral']!r}")
    taken = {key: set() for key in NAMED}
    for spec in specs:
        model = make_model(spec)
        mine = options_for(model, options)
        for key, names in taken.items():
            value = mine.get(key) or ()
            names.update([value] if isinstance(value, str) else value)
        for material in _materials(model, mine.get("material")):
            prepare(model, None, material=material,
                    **{k: mine[k] for k in SETUP_KEYS if k in mine})
    for key, names in taken.items():
        given = options.get(key) or ()
        stray = [n for n in ([given] if isinstance(given, str) else given) if n not in names]
        if stray:
            what = ("a conductor Fresnel term to take it" if key == "material"
                    else "a parameter of that name")
            raise BRDFKitError(f"{NAMED[key]} {stray[0]}: no model of the batch "
                               f"({', '.join(specs)}) has {what}")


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
    check_options(specs, options)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):
        raise BRDFKitError(f"workers must be a positive integer, got {workers}")
    if out.exists() and not out.is_dir():
        raise BRDFKitError(f"{out}: exists and is not a directory")
    fit_options = {k: v for k, v in options.items() if k not in ("loss", "seed")}
    stores = {t: FitCache(out / "fits", table_hash(t), fit_options) for t in set(tables)}
    out.mkdir(parents=True, exist_ok=True)
    db = _connect(out / DB_NAME)
    try:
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
    except sqlite3.Error as e:  # a database damaged beyond its header, a full disk
        raise _db_error(out / DB_NAME, e) from None
    finally:
        db.close()
    return counts


def _db_error(path: Path, error: sqlite3.Error) -> BRDFKitError:
    return BRDFKitError(f"{path}: not a readable fit-batch database ({error}); move it away "
                        "or choose another --out")


def _connect(path: Path):
    """The results database, its table made, or one from before keys given its (empty) key
    column; BRDFKitError, the file left as it is, where it is not an SQLite database or
    holds other tables than fit-batch's."""
    db = sqlite3.connect(path)
    try:
        tables = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = "
                                           "'table'")}
        have = {r[1] for r in db.execute("PRAGMA table_info(fits)")}
        missing = [c for c in COLUMNS if c != "key" and c not in have]
        if tables and missing:
            raise BRDFKitError(f"{path}: not fit-batch's database (its tables: "
                               f"{', '.join(sorted(tables))}; no fits table with a "
                               f"{missing[0]} column); move it away or choose another --out")
        db.execute(SCHEMA)
        if have and "key" not in have:
            with db:
                db.execute("ALTER TABLE fits ADD COLUMN key TEXT")
    except sqlite3.Error as e:
        db.close()
        raise _db_error(path, e) from None
    except BaseException:
        db.close()
        raise
    return db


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
    with Progress(progress) as shown:
        fitted = shown.task("fit-batch", len(pending))
        if scheduler is not None:
            yield from _dask(pending, options, scheduler, fitted)
            return
        yield from _local(pending, options, workers or os.cpu_count() or 1, fitted)


def _local(pending, options, size: int, bar):
    pool = ProcessPoolExecutor(max_workers=size, mp_context=get_context("spawn"),
                               initializer=_worker_start, initargs=(size, os.getpid()))
    reaper = Reaper()
    try:
        groups = kernel_groups(dict.fromkeys(s for _, s in pending))
        for fut in as_completed([pool.submit(compile_models, g) for g in groups]):
            fut.exception()  # each kernel compiled once, before the fits (models.warm); one
            # that fails fails its fits, which record it
        futures = {pool.submit(fit_pair, t, s, options): (t, s) for t, s in pending}
        reaper.watch(pool._processes)  # every worker is started by now (one per submit)
        for fut in as_completed(futures):
            bar.advance()
            try:
                outcome = fut.result()
            except BrokenProcessPool:
                t, s = futures[fut]
                raise BRDFKitError(f"a worker process died (killed, or out of memory?) while "
                                   f"fitting {s} to {t}; the finished fits are kept: run "
                                   "the batch again to go on") from None
            yield futures[fut], outcome
    except BaseException:  # an interrupt, or the caller stopped: end the running fits now
        processes = list(pool._processes.values())  # no public kill before Python 3.14
        pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            process.kill()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
        reaper.close()


REAPER = """import os, signal
data = b""
while chunk := os.read(0, 4096):
    data += chunk
words = data.split()
if b"end" not in words:
    for pid in words:
        try:
            os.kill(int(pid), signal.SIGKILL)
        except OSError:
            pass
"""
"""The reaper's program: read worker pids from stdin until end of file; unless it was told
``end`` (the batch ended its workers itself), SIGKILL them."""


class Reaper:
    """A small process (``python -I -S``: no site, no brdfkit) that kills the workers when
    the batch's process ends without ending them, however it ends: the batch holds the
    write end of the reaper's stdin, which the kernel closes when the batch dies.

    It covers the seconds in which a new worker imports brdfkit (the console script,
    then the fit modules) before its initializer (:func:`die_with_parent`) runs: a
    worker is a "spawn" process, whose first code of ours is that initializer."""

    def __init__(self):
        self.process = subprocess.Popen([sys.executable, "-I", "-S", "-c", REAPER],
                                        stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                        stderr=subprocess.DEVNULL, start_new_session=True)

    def watch(self, pids) -> None:
        self.process.stdin.write("".join(f"{int(p)}\n" for p in pids).encode())
        self.process.stdin.flush()

    def close(self) -> None:
        """The workers are ended: tell the reaper so, and wait for it to exit."""
        try:
            self.process.stdin.write(b"end\n")
            self.process.stdin.close()
        except OSError:  # the reaper is gone already
            pass
        self.process.wait()


def _dask(pending, options, scheduler, bar):
    try:
        from dask.distributed import Client
        from dask.distributed import as_completed as dask_completed
    except ImportError:
        raise BRDFKitError("a Dask scheduler needs dask.distributed: pip install "
                           "'brdfkit[dask]'") from None
    own = not isinstance(scheduler, Client)
    try:  # an address or a cluster object
        client = Client(scheduler) if own else scheduler
    except (OSError, ValueError, TypeError) as e:
        raise BRDFKitError(f"cannot reach the Dask scheduler {scheduler}: {e}") from None
    try:
        futures = {client.submit(fit_pair, t, s, options, pure=False): (t, s)
                   for t, s in pending}
        try:
            for fut in dask_completed(list(futures)):
                bar.advance()
                try:
                    outcome = fut.result()
                except Exception as e:  # the cluster lost it (KilledWorker: it killed workers)
                    outcome = {"error": f"{type(e).__name__}: {e}"}
                yield futures[fut], outcome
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
