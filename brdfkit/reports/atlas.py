"""``brdfkit atlas``: every model fitted to every table of a database, resumably, locally or
on Dask, and the comparison of Ngan, Durand & Matusik 2005 ("Experimental Analysis of BRDF
Models", EGSR) made from the fits, extended with Löw et al. 2012, Bagher et al. 2012 and
GGX.

:func:`atlas_main` does the whole command:

1. The inputs are table files and directories; a directory stands for its table files (a
   suffix :data:`brdfkit.measured.FORMATS` reads), not its subdirectories. A material is
   its table's file name without the suffix: two tables may not share one.
2. Every (table, model) pair is fitted through fit-batch's store
   (:func:`brdfkit.fitting.batch.run_batch`: ``OUT/results.sqlite``, ``OUT/fits/``), on
   local processes or a Dask scheduler; a rerun refits nothing finished, a killed run
   loses no finished fit.
3. Each finished fit is then read once more (:class:`Analyser`, from ``OUT/fits/``, while
   the batch's workers go on): its largest directional albedo (the fit's own check where
   it made one, ``settings["max_albedo"]``, else :func:`brdfkit.fitting.constraints.
   max_albedo` on the same nodes) and, for each published fit of its material that maps
   onto its model (:func:`counterpart`), the loss of the published fit and of brdfkit's
   fit, both on the whole table (every sample within the fit's cutoff, the held-out ones
   included) under the atlas's loss. These numbers are kept beside the fit
   (``….atlas.json``), so a rerun computes none again.
4. :func:`brdfkit.reports.atlas_sections.summarise` makes the sections of ``atlas.json``
   from the fits; :mod:`brdfkit.reports.atlas_figures` draws the figures;
   ``templates/atlas.html.j2`` is the page (``index.html``).

No per-material report is written: ``brdfkit compare TABLE`` makes one on demand.

:data:`DEFAULT_MODELS`: the compared form (:func:`brdfkit.reports.compare.default_models`:
a lobe without a diffuse term beside ``lambert``) of every registered model that a
published fit maps onto (Ngan's Ward, Blinn-Phong, Lafortune, Ashikhmin-Shirley,
Cook-Torrance as the generic microfacet model, He; Löw's Cook-Torrance, smooth-surface and
microfacet models; Bagher's SGD), and GGX; and, for a model whose published fits put a
diffuse model beside it in place of its own diffuse term (``published_partner``:
Ashikhmin-Shirley's coupled term), also that published form (brdfkit.fitting.setup keeps
the partner and fixes the model's own term at 0), so that its fits are set against the
published ones in the same form.
"""

from __future__ import annotations

import hashlib
import json
import re
import time
from collections import OrderedDict
from functools import cache
from pathlib import Path

from brdfkit import __version__
from brdfkit.errors import BRDFKitError
from brdfkit.files import atomic_write, check_directory
from brdfkit.fitting.data import HOLDOUT
from brdfkit.interrupts import reraise_interrupt
from brdfkit.measured import FORMATS
from brdfkit.models.ggx import GGXModel
from brdfkit.models.registry import REGISTRY, make_model, model_names
from brdfkit.progress import bar
from brdfkit.reports.classes import classify
from brdfkit.reports.compare import (
    DEFAULT_RANK,
    check_losses,
    check_rank,
    check_specs,
    default_models,
)
from brdfkit.reports.run import _is_table, _json

_PUBLISHED = [name for name in model_names()
              if REGISTRY[name].published_fits or name == GGXModel.name]
DEFAULT_MODELS = default_models(_PUBLISHED) + tuple(
    f"{REGISTRY[name].published_partner}+{name}" for name in _PUBLISHED
    if REGISTRY[name].published_partner)
"""The models an atlas fits by default (module doc)."""
CACHE_SUFFIX = ".atlas.json"
"""Beside a fit ``….json`` in ``OUT/fits/``: what :class:`Analyser` computed from it."""
FIGURES = ("ngan", "classes", "published", "selection")


def expand_inputs(inputs) -> list[Path]:
    """The table files of ``inputs`` (files and directories, module doc), in order, each
    once; BRDFKitError for a path that is neither, a directory without tables, a file of
    no table format, or two tables with one name."""
    tables, seen = [], set()
    for item in inputs:
        path = Path(item)
        if path.is_dir():
            found = sorted(t for t in path.iterdir() if _is_table(t))
            if not found:
                raise BRDFKitError(f"{path}: no table files ({', '.join(sorted(FORMATS))}) "
                                   "in this directory")
        elif path.is_file():
            if not _is_table(path):
                raise BRDFKitError(f"{path}: not a table file (suffixes: "
                                   f"{', '.join(sorted(FORMATS))})")
            found = [path]
        else:
            raise BRDFKitError(f"{path}: no such table file or directory")
        for t in found:
            if t.resolve() not in seen:
                seen.add(t.resolve())
                tables.append(t)
    if not tables:
        raise BRDFKitError("an atlas needs at least one table file or directory of tables")
    names = {}
    for t in tables:
        if t.stem in names:
            raise BRDFKitError(f"{names[t.stem]} and {t}: two tables named {t.stem}; a "
                               "material is its table's name: rename one")
        names[t.stem] = t
    return tables


def counterpart(spec: str, fitted) -> str | None:
    """The spec among ``fitted`` whose fit a published fit mapped onto ``spec`` is set
    against: ``spec`` itself, else ``spec`` without its pure diffuse term where another term
    carries its own diffuse term (``ward`` for ``lambert+ward``: brdfkit.fitting.setup drops
    a Lambertian beside a lobe with its own, so the two fit the same BRDFs; for
    ``ashikhmin-shirley``, whose own term is another function, the atlas marks the pair as
    another form, :func:`brdfkit.reports.atlas_sections._terms_differ`); None where none
    was fitted. ``fitted`` maps normalized specs to the given ones."""
    if spec in fitted:
        return fitted[spec]
    from brdfkit.fitting.setup import components

    parts = [c for _, c in components(make_model(spec))]
    lobes = [c for c in parts if not c.diffuse_only]
    if len(lobes) < len(parts) and any(c.diffuse_parameter for c in lobes):
        return fitted.get("+".join(c.name for c in lobes))
    return None


@cache
def citation(path: str) -> str:
    """The paper a published-fit file names in its header (``[Ngan et al. 2005]``), else
    the file's name."""
    with open(path, encoding="utf-8") as f:
        for line in f:
            if not line.startswith("#"):
                break
            found = re.search(r"\[([^\]]+)\]", line)
            if found:
                return found.group(1)
    return Path(path).stem


def categoricals(models) -> dict:
    """{bare parameter name: value} of the categorical parameters of ``models``."""
    out = {}
    for model in models:
        for name, value in model.params.items():
            if model.params.parameter(name).spec.categorical:
                out[name.rsplit(".", 1)[-1]] = value
    return out


class Analyser:
    """The numbers the atlas reads from each finished fit of ``OUT`` (module doc, step 3).

    ``names``: {resolved table path: material}; ``specs``: the fitted specs; published
    fits are read on first use (:func:`brdfkit.reports.run.published_fits_of`)."""

    def __init__(self, out: Path, names: dict, specs, loss: str):
        self.out, self.names, self.loss = Path(out), names, loss
        self.fitted = {make_model(s).spec: s for s in specs}
        self._published, self._unpaired = None, 0
        self._data = OrderedDict()
        self.errors = {}

    def pairs(self, material: str) -> dict:
        """{own spec: [(cache key, file, PublishedFit)]} of ``material``."""
        self._load()
        return self._published.get(material, {})

    def unpaired(self) -> int:
        """How many published fits of the materials have no fitted counterpart."""
        self._load()
        return self._unpaired

    def _load(self) -> None:
        if self._published is not None:
            return
        from brdfkit.reports.run import published_fits_of

        self._published, self._unpaired = {}, 0
        for name, fits in published_fits_of(sorted(set(self.names.values()))).items():
            mine = self._published.setdefault(name, {})
            for file, pf in fits.items():
                own = counterpart(pf.spec, self.fitted)
                if own is None:
                    self._unpaired += 1
                    continue
                digest = hashlib.sha256(json.dumps(pf.raw, sort_keys=True, default=str)
                                        .encode()).hexdigest()[:12]
                mine.setdefault(own, []).append((f"{file}:{digest}", file, pf))

    def on_result(self, row: dict) -> None:
        """run_batch's ``on_result``: analyse a finished fit now (an error is kept and the
        fit analysed again later, never stops the batch)."""
        if row["status"] != "done":
            return
        try:
            self.entry(row)
        except Exception as e:
            reraise_interrupt(e)
            self.errors[(row["table_path"], row["model"])] = f"{type(e).__name__}: {e}"

    def data(self, table_path: str, cutoff_deg: float):
        """FitData of a table (the last two kept: a batch's results come table by table)."""
        from brdfkit.fitting.data import FitData
        from brdfkit.measured import read_table

        key = (table_path, cutoff_deg)
        if key not in self._data:
            self._data[key] = FitData.from_table(read_table(table_path), cutoff_deg)
            while len(self._data) > 2:
                self._data.popitem(last=False)
        return self._data[key]

    def entry(self, row: dict) -> dict:
        """One finished fit as the atlas reads it (computed parts from its cache file)."""
        fit_path = self.out / row["fit_file"]
        d = json.loads(fit_path.read_text(encoding="utf-8"))
        cache_path = fit_path.with_name(fit_path.name.removesuffix(".json") + CACHE_SUFFIX)
        try:
            cached = json.loads(cache_path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            cached = {}
        material = self.names[row["table_path"]]
        wanted = self.pairs(material).get(row["model"], [])
        known = cached.get("published", {})
        missing = [p for p in wanted if p[0] not in known]
        changed = "max_albedo" not in cached or bool(missing)
        result = None
        if changed:
            from brdfkit.fitting.result import FitResult

            result = FitResult.load(fit_path)
        if "max_albedo" not in cached:
            cached["max_albedo"] = _max_albedo(d, result)
        if missing:
            data = self.data(row["table_path"], d["settings"]["cutoff_deg"])
            if "own_on_table" not in cached:
                cached["own_on_table"] = loss_on(result.model, data, self.loss)
            own_forms = categoricals([result.model])
            for key, file, pf in missing:
                known[key] = _published_row(pf, file, data, self.loss, own_forms)
        cached["published"] = {p[0]: known[p[0]] for p in wanted}
        if changed:
            with atomic_write(cache_path, "w") as f:
                json.dump(cached, f, indent=1)
        return {"material": material, "spec": row["model"], "table_path": row["table_path"],
                "fit_file": row["fit_file"], "status": "ok" if d["success"] else "not converged",
                "loss_value": d["loss_value"], "losses": d["losses"], "rmse": d["rmse"],
                "stats": d["stats"], "time_s": d["time_s"], "nfev": d["nfev"],
                "cutoff_deg": d["settings"]["cutoff_deg"], "max_albedo": cached["max_albedo"],
                "at_bound": [w for w in d["warnings"] if AT_BOUND.search(w)],
                "own_on_table": cached.get("own_on_table"),
                "published": list(cached["published"].values())}


AT_BOUND = re.compile(r" is at its (lower|upper) bound ")
"""A fit's warning that a parameter ended at a bound (brdfkit.fitting.uncertainty)."""


def _max_albedo(d: dict, result) -> dict:
    """{"value", "theta_i_deg", "phi_i_deg", "from"}: the fit's own check (constrained fits
    make it), else computed on the same nodes."""
    if d["settings"].get("max_albedo"):
        return {**d["settings"]["max_albedo"], "from": "fit"}
    from brdfkit.fitting.constraints import max_albedo
    from brdfkit.spectral.bands import Bands

    value, (theta, phi), _ = max_albedo(result.model, Bands.parse(d["settings"]["bands"]))
    return {"value": value, "theta_i_deg": theta, "phi_i_deg": phi, "from": "computed"}


def loss_on(brdf, data, loss: str) -> float:
    """The loss ``loss`` of ``brdf`` on FitData ``data`` (as brdfkit.fitting.score does)."""
    from brdfkit.fitting.losses import get_loss

    f = data.evaluate(lambda wi, wo: brdf.eval(wi, wo, data.bands))
    return float(get_loss(loss, data.r, data.w_hat).value(f, data.r, data.cos_i, data.cos_o,
                                                          data.w_hat, data.channels))


def _published_row(pf, file: str, data, loss: str, own_forms: dict) -> dict:
    """A published fit scored on the table: its loss (or its error), and the categorical
    parameters in which its form differs from brdfkit's fit."""
    row = {"file": file, "model": pf.model, "spec": pf.spec, "source": citation(pf.source)}
    theirs = categoricals(pf.terms)
    row["form"] = {k: {"own": own_forms[k], "published": v} for k, v in theirs.items()
                   if k in own_forms and own_forms[k] != v}
    try:
        row["loss"] = loss_on(pf, data, loss)
    except Exception as e:  # a published fit that cannot be evaluated here is noted
        reraise_interrupt(e)
        row["error"] = f"{type(e).__name__}: {e}"
    return row


def atlas_main(inputs, models=DEFAULT_MODELS, out="reports/atlas", *, workers=None,
               scheduler=None, loss: str = "ngan", seed: int = 0, classes=None,
               progress: bool | None = None, rank: str = DEFAULT_RANK,
               fit_options: dict | None = None, source_description: str | None = None,
               command: str = "", figures: bool = True) -> dict:
    """The whole ``brdfkit atlas`` (module doc); returns its summary (``--json``).

    ``inputs``: table files and directories; ``models``: specs; ``workers`` or
    ``scheduler`` (a Dask address or Client): where the fits run (run_batch);
    ``classes``: a {material: class} dict or JSON file overriding the class rules
    (:mod:`brdfkit.reports.classes`); ``rank``: the error the atlas compares models by
    (:data:`brdfkit.reports.compare.RANKS`; an information criterion compares by the
    fitted loss); ``fit_options``: further keyword arguments of every fit (cutoff,
    optimizers, fixes, …); ``source_description``: what the tables are (the page says it
    first, e.g. that they are stand-ins and not measurements). Every option is checked
    before any work; a failed pair is kept in the store with its error, left out of the
    atlas and counted in the summary's ``failed``."""
    from brdfkit.fitting.batch import check_options, run_batch
    from brdfkit.reports.atlas_sections import summarise

    t0 = time.perf_counter()
    tables = expand_inputs(inputs)
    specs = check_specs(models)
    check_losses([loss])
    check_rank(rank)
    options = {**(fit_options or {}), "loss": loss, "seed": seed}
    if rank == "heldout" and options.get("holdout", HOLDOUT) == 0:
        raise BRDFKitError("ranking by the held-out loss needs a holdout fraction above 0")
    names = {str(t.resolve()): t.stem for t in tables}
    class_of = classify(list(names.values()), classes)
    out = check_directory(out, "the atlas directory")
    check_options(specs, options)
    analyser = Analyser(out, names, specs, loss)
    counts = run_batch(tables, specs, out, workers=workers, scheduler=scheduler,
                       options=options, progress=progress, on_result=analyser.on_result)
    rows = [r for r in json.loads((out / "results.json").read_text(encoding="utf-8"))
            if r["table_path"] in names and r["model"] in specs and r["loss"] == loss]
    done = [r for r in rows if r["status"] == "done"]
    entries, failed = [], [{"material": names[r["table_path"]], "spec": r["model"],
                            "error": r["error"]} for r in rows if r["status"] != "done"]
    with bar("atlas: reading the fits", len(done), progress) as b:
        for r in done:
            try:
                entries.append(analyser.entry(r))
            except Exception as e:  # a fit file that cannot be read: that pair fails
                reraise_interrupt(e)
                failed.append({"material": names[r["table_path"]], "spec": r["model"],
                               "error": f"{type(e).__name__}: {e}"})
            b.advance()
    atlas = summarise(entries, failed, list(names.values()), specs, class_of, loss, rank,
                      unpaired=analyser.unpaired())
    atlas.update(
        brdfkit_version=__version__, command=command, seed=seed,
        holdout=options.get("holdout", HOLDOUT),
        source_description=source_description, batch=counts,
        fit_options={k: v for k, v in options.items() if k not in ("loss", "seed")},
        tables={name: path for path, name in names.items()},
        time_total_s=time.perf_counter() - t0)
    files = _figures(atlas, out, progress) if figures else {}
    atlas["figures"] = files
    _json(out / "atlas.json", atlas)
    from brdfkit.reports.html import environment

    page = environment().get_template("atlas.html.j2").render(atlas=atlas, figures=files)
    with atomic_write(out / "index.html", "w") as f:
        f.write(page)
    return {"index": str(out / "index.html"), "atlas": str(out / "atlas.json"),
            "headline": atlas["headline"], "materials": len(names), "models": len(specs),
            "pairs": counts["pairs"], "fitted": counts["fitted"], "skipped": counts["skipped"],
            "failed": len(failed),
            "own_vs_published": {k: atlas["own_vs_published"][k]
                                 for k in ("pairs", "not_worse")},
            "best_overall": atlas["overall"]["best"],
            "best_by_class": {c: s["winner"] for c, s in atlas["classes"]["by_class"].items()}}


def _figures(atlas: dict, out: Path, progress) -> dict:
    """Draw the atlas's figures into ``out``; {key: file name}; a figure that fails is noted
    in ``atlas["figure_errors"]``, not fatal."""
    from brdfkit.reports import atlas_figures

    files = {}
    with bar("atlas: figures", len(FIGURES), progress) as b:
        for key in FIGURES:
            name = f"{key}.png"
            try:
                if getattr(atlas_figures, key)(atlas, out / name):
                    files[key] = name
            except Exception as e:
                reraise_interrupt(e)
                atlas.setdefault("figure_errors", {})[key] = f"{type(e).__name__}: {e}"
            b.advance()
    return files
