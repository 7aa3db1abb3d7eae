"""What a SOURCE on the command line names: a model spec, or a file.

``load_source(text, params)`` returns something that keeps the BRDF protocol.
A text that looks like a path (it has a path separator or a suffix, which no
model spec has) is a file: it is read by the loader that
``LOADERS`` maps its suffix to (measured tables and fit results add theirs
there), and a suffix with no loader is a clear error. Anything else is a
model spec such as ``lambert+phong``, built with ``make_model`` and the
parameter values (strings are fine: each parameter's spec parses them), or the
name of a MERL material (``pink-felt``), its file fetched into the user cache.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from pathlib import Path

from brdfkit.brdf import BRDF
from brdfkit.errors import BRDFKitError
from brdfkit.measured.fetch import MERL_NAMES, fetched
from brdfkit.measured.formats import FORMATS, read_table
from brdfkit.models.registry import make_model

LOADERS: dict[str, Callable[[Path, Mapping], BRDF]] = {}
"""File suffix (lower case, with the dot) -> loader(path, params) returning a BRDF."""


def _load_table(path: Path, params: Mapping) -> BRDF:
    if params:
        raise BRDFKitError(f"{path}: a measured table takes no parameters "
                           f"(got {next(iter(params))})")
    return read_table(path)


LOADERS.update(dict.fromkeys(FORMATS, _load_table))


def _load_fit(path: Path, params: Mapping) -> BRDF:
    """A brdfkit fit result (JSON with "brdfkit": "fit"); fitting is imported on demand."""
    from brdfkit.fitting.result import load_fit_source

    return load_fit_source(path, params)


LOADERS[".json"] = _load_fit


def load_source(text: str, params: Mapping | None = None) -> BRDF:
    """The BRDF that ``text`` names (see the module doc)."""
    params = dict(params or {})
    path = Path(text)
    if os.sep in text or "/" in text or path.suffix:
        return _load_file(path, params)
    if text in MERL_NAMES:
        return _load_file(table_path(text), params)
    return make_model(text, params)


def table_path(text) -> Path:
    """A table file's path: ``text`` itself, or, for the name of a MERL material (no model
    has one), its file fetched by ``brdfkit fetch merl NAME`` into the user cache."""
    path = Path(text)
    if str(text) not in MERL_NAMES or path.exists():
        return path
    found = fetched(str(text))
    if found is None:
        raise BRDFKitError(f"MERL material {text!r} is not fetched yet: brdfkit fetch merl "
                           f"{text} saves it into the user cache")
    return found


def _load_file(path: Path, params: Mapping) -> BRDF:
    if not path.exists():
        raise BRDFKitError(f"{path}: no such file (and not a model spec)")
    if path.is_dir():
        raise BRDFKitError(f"{path}: is a directory, not a BRDF file")
    loader = LOADERS.get(path.suffix.lower())
    if loader is None:
        known = ", ".join(sorted(LOADERS)) or "none yet"
        raise BRDFKitError(f"{path}: unsupported file type {path.suffix or '(no suffix)'!r}; "
                           f"readable BRDF files: {known}")
    return loader(path, params)
