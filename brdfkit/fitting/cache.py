"""Finished fits kept on disk, named by everything that made them, so a rerun redoes none.

One store for ``brdfkit compare`` (``REPORT/fits/``) and ``brdfkit fit-batch``
(``DIR/fits/``, its SQLite rows carry the same key). A fit is its FitResult JSON,
written atomically, named ``SPEC__LOSS__sSEED__KEY.json``; the checks of a fitted
model sit beside it (``….checks.json``). KEY (:func:`fit_key`) is the first 16 hex
digits of the SHA-256 of: the table's content hash (:func:`table_hash`), the spec,
the loss, the seed, every other keyword argument of :func:`brdfkit.fitting.fit`
that can change the result, with fit's defaults filled in (cutoff, optimizers, their
budgets, starts, subsample size, spectral mode, linear solving, holdout, and the
fixed values, starts, bounds, ties, freed parameters and material; not ``progress``),
brdfkit's version and :data:`FIT_VERSION`. Change any of them, or the table's bytes, and the name
changes: the fit is made again. The table's bands are part of its bytes. An unreadable
entry counts as absent (fitted again and overwritten).
"""

from __future__ import annotations

import functools
import hashlib
import inspect
import json
import re
from pathlib import Path

from brdfkit import __version__
from brdfkit.errors import BRDFKitError
from brdfkit.files import atomic_write
from brdfkit.fitting.driver import fit
from brdfkit.fitting.result import FitResult

FIT_VERSION = 3
"""Raised whenever fit() may return something else for the same inputs (2: the objective's
normal-equation loss and the gradient-based local stages of issue 15; 3: the albedo-
constrained solve exact (NNLS) with its multipliers in the gradient, LBFGS to a finer step
tolerance, BOBYQA after it where the limit binds), so that fits kept by an older brdfkit
of the same version string are made again."""
NOT_IN_KEY = ("progress",)
"""fit() arguments that do not change the result."""


def table_hash(path) -> str:
    """The first 16 hex digits of the SHA-256 of a table file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()[:16]


def slug(text) -> str:
    """``text`` as a file-name part: runs of anything but letters, digits and ``.+-``
    become one ``_``."""
    return re.sub(r"[^A-Za-z0-9.+-]+", "_", str(text))


@functools.cache
def _fit_defaults() -> dict:
    """fit()'s keyword arguments and their defaults (the arguments after model, table)."""
    parameters = list(inspect.signature(fit).parameters.values())[2:]
    return {p.name: p.default for p in parameters if p.name not in NOT_IN_KEY}


def fit_key(table_digest: str, spec: str, loss: str, seed: int, options=None) -> str:
    """The key of one fit (module doc): 16 hex digits. ``options``: fit() keyword
    arguments other than ``loss`` and ``seed`` (those not given take fit's defaults)."""
    settings = {**_fit_defaults(), **{k: v for k, v in dict(options or {}).items()
                                      if k not in NOT_IN_KEY}}
    settings.update(loss=loss, seed=int(seed))
    text = json.dumps({"table": table_digest, "spec": spec, "fit": settings,
                       "brdfkit": __version__, "fit_version": FIT_VERSION}, sort_keys=True,
                      default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


class FitCache:
    """The fits of one table (by content hash) in ``directory``, made with fit()
    ``options`` (keyword arguments other than loss and seed; default: fit's defaults)."""

    def __init__(self, directory, table_digest: str, options=None):
        self.directory = Path(directory)
        self.digest = table_digest
        self.options = dict(options or {})

    def key(self, spec: str, loss: str, seed: int) -> str:
        return fit_key(self.digest, spec, loss, seed, self.options)

    def path(self, spec: str, loss: str, seed: int, suffix: str = ".json") -> Path:
        return self.directory / (f"{slug(spec)}__{slug(loss)}__s{int(seed)}__"
                                 f"{self.key(spec, loss, seed)}{suffix}")

    def load(self, spec: str, loss: str, seed: int) -> FitResult | None:
        path = self.path(spec, loss, seed)
        if not path.is_file():
            return None
        try:
            return FitResult.load(path)
        except (BRDFKitError, OSError):
            return None  # unreadable: fit again and overwrite

    def save(self, result: FitResult | dict, spec: str, loss: str, seed: int) -> Path:
        """Store a FitResult, or its ``to_dict()`` (what a batch worker sends back)."""
        path = self.path(spec, loss, seed)
        self._write(path, result.to_dict() if isinstance(result, FitResult) else result)
        return path

    def load_checks(self, spec: str, loss: str, seed: int) -> dict | None:
        path = self.path(spec, loss, seed, ".checks.json")
        try:
            return json.loads(path.read_text(encoding="utf-8")) if path.is_file() else None
        except (json.JSONDecodeError, OSError):
            return None

    def save_checks(self, checks: dict, spec: str, loss: str, seed: int) -> Path:
        path = self.path(spec, loss, seed, ".checks.json")
        self._write(path, checks)
        return path

    def _write(self, path: Path, data: dict) -> None:
        self.directory.mkdir(parents=True, exist_ok=True)
        with atomic_write(path, "w") as f:
            json.dump(data, f, indent=1)
