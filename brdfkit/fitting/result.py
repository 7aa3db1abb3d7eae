"""FitResult: what a fit found, how well, at what cost; it evaluates like a model.

A FitResult holds the fitted parameters (with standard errors), their
covariance (``uncertainty``), the loss it minimized and the value of every
other loss at the optimum, the RMSE per band (1/sr), the statistics to choose
between models (``stats``: AIC, BIC, reduced χ², the held-out loss, the
relative RMSE), the objective and model evaluation counts, the time, the
optimizer's trace (each improvement: stage, evaluation count, loss), success
and message, warnings (a parameter at a bound, undetermined parameters), the
settings and the table it was fitted to. ``eval``, ``sample`` and ``pdf``
delegate to the model rebuilt with the fitted values, so a fit can be
plotted, rendered or used as a SOURCE (``brdfkit eval FIT.json``). ``fit_report()`` prints it
in the manner of lmfit's ``fit_report``: statistics, variables (an
undetermined standard error written so), correlations above 0.1.

JSON (``save`` is atomic; ``load`` checks the marker): ``{"brdfkit": "fit",
"version": 1, "model": SPEC, "parameters": Parameters.to_dict(), "loss":
..., "losses": {...}, "rmse": [...], "covariance": {"names": [...], "matrix":
[[...]], "undetermined": [...]}, "stats": {...}, ...}``; a file written before
covariance and stats existed reads with them absent (None, {}).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from brdfkit.errors import BRDFKitError
from brdfkit.files import atomic_write
from brdfkit.fitting.uncertainty import MIN_CORRELATION, correlations
from brdfkit.models.registry import make_model
from brdfkit.spectral.quantity import Spectrum

MARKER = "fit"
VERSION = 1


@dataclass(eq=False)
class FitResult:
    model_spec: str
    params: object
    loss: str
    loss_value: float
    losses: dict
    rmse: list
    nfev: int
    model_evals: int
    time_s: float
    trace: list
    success: bool
    message: str
    warnings: list = field(default_factory=list)
    settings: dict = field(default_factory=dict)
    table: dict = field(default_factory=dict)
    model: object = None
    covariance: dict | None = None
    stats: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.model is None:
            self.model = make_model(self.model_spec)
            self.model.params = self.params.copy()

    # the BRDF protocol ------------------------------------------------------
    def eval(self, wi, wo, bands="rgb"):
        return self.model.eval(wi, wo, bands)

    def sample(self, wo, u):
        return self.model.sample(wo, u)

    def pdf(self, wi, wo):
        return self.model.pdf(wi, wo)

    @property
    def spec(self) -> str:
        return self.model_spec

    # report -----------------------------------------------------------------
    def fit_report(self) -> str:
        st = self.stats
        samples = (f"{st['n']} fitted, {st['heldout_n']} held out" if st
                   else self.table.get("samples", "?"))
        lines = ["[[Fit Statistics]]",
                 f"    model              = {self.model_spec}",
                 f"    table              = {self.table.get('source') or '(in memory)'}",
                 f"    samples            = {samples} (θ <= "
                 f"{self.settings.get('cutoff_deg', '?')}°)",
                 f"    loss ({self.loss:<10})  = {self.loss_value:.6g}"]
        if st:
            lines += [f"    {label:<18} = {_number(st.get(key))}" for label, key in (
                ("held-out loss", "heldout"), ("relative RMSE", "relative_rmse"),
                ("# variables", "k"), ("reduced chi-square", "chi2_reduced"),
                ("Akaike info crit", "aic"), ("Bayesian info crit", "bic"))]
        lines += [f"    RMSE [1/sr]        = {', '.join(f'{x:.4g}' for x in self.rmse)}",
                 f"    function evals     = {self.nfev} ({self.model_evals} model evaluations)",
                 f"    time               = {self.time_s:.2f} s",
                 f"    success            = {self.success} ({self.message})",
                 "[[Losses]]"]
        lines += [f"    {name:<18} = {value:.6g}" for name, value in self.losses.items()]
        setup = list(self.settings.get("setup") or [])
        albedo = self.settings.get("max_albedo")
        if albedo:
            setup.append(f"constrained: max directional albedo {albedo['value']:.4g} (θi "
                         f"{albedo['theta_i_deg']:g}°, φi {albedo['phi_i_deg']:g}°)")
        if setup:
            lines.append("[[Setup]]")
            lines += [f"    {note}" for note in setup]
        lines.append("[[Variables]]")
        linear = set(self.settings.get("linear", []))
        undetermined = set((self.covariance or {}).get("undetermined", []))
        for name, p in ((n, self.params.parameter(n)) for n in self.params):
            if p.spec.categorical:
                lines.append(f"    {name + ':':<22} {p.value} (fixed)")
                continue
            values = p.value.numbers() if isinstance(p.value, Spectrum) else [p.value]
            errs = p.stderr if isinstance(p.stderr, list) else [p.stderr] * len(values)
            parts = []
            for i, (v, e) in enumerate(zip(values, errs, strict=False)):
                text = f"{v:.6g}"
                if (name if len(values) == 1 else f"{name}[{i}]") in undetermined:
                    text += " +/- undetermined"
                elif e is not None and v:
                    text += f" +/- {e:.3g} ({100 * abs(e / v):.2f}%)"
                elif e is not None:
                    text += f" +/- {e:.3g}"
                parts.append(text)
            note = (" (linear, solved exactly)" if name in linear
                    else f" == '{p.expr}'" if p.expr else "" if p.vary else " (fixed)")
            lines.append(f"    {name + ':':<22} {', '.join(parts)}{note}")
        pairs = correlations(self.covariance)
        if pairs:
            lines.append(f"[[Correlations]] (unreported correlations are < "
                         f"{MIN_CORRELATION:.3f})")
            width = max(len(a) + len(b) for a, b, _ in pairs)
            lines += [f"    C({a}, {b}){' ' * (width - len(a) - len(b))} = {c:+.4f}"
                      for a, b, c in pairs]
        if self.warnings:
            lines.append("[[Warnings]]")
            lines += [f"    {w}" for w in self.warnings]
        return "\n".join(lines)

    # JSON -------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {"brdfkit": MARKER, "version": VERSION, "model": self.model_spec,
                "parameters": self.params.to_dict(), "loss": self.loss,
                "loss_value": self.loss_value, "losses": self.losses, "rmse": self.rmse,
                "nfev": self.nfev, "model_evals": self.model_evals, "time_s": self.time_s,
                "success": self.success, "message": self.message, "warnings": self.warnings,
                "settings": self.settings, "table": self.table, "trace": self.trace,
                "covariance": self.covariance, "stats": self.stats}

    def save(self, path) -> Path:
        path = Path(path)
        with atomic_write(path, "w") as f:
            json.dump(self.to_dict(), f, indent=1)
        return path

    @classmethod
    def from_dict(cls, d: dict, where: str = "fit") -> FitResult:
        if not isinstance(d, dict) or d.get("brdfkit") != MARKER:
            raise BRDFKitError(f"{where}: not a brdfkit fit result (no \"brdfkit\": \"fit\")")
        if d.get("version") != VERSION:
            raise BRDFKitError(f"{where}: fit result version {d.get('version')!r}; this "
                               f"brdfkit reads version {VERSION}")
        try:
            model = make_model(d["model"])
            model.params.update_from_dict(d["parameters"])
            return cls(d["model"], model.params.copy(), d["loss"], d["loss_value"],
                       d["losses"], d["rmse"], d["nfev"], d.get("model_evals", 0),
                       d["time_s"], d.get("trace", []), d["success"], d["message"],
                       d.get("warnings", []), d.get("settings", {}), d.get("table", {}), model,
                       d.get("covariance"), d.get("stats", {}))
        except KeyError as e:
            raise BRDFKitError(f"{where}: fit result lacks the field {e.args[0]!r}") from None

    @classmethod
    def load(cls, path) -> FitResult:
        path = Path(path)
        try:
            d = json.loads(path.read_text(encoding="utf-8"))
        except json.JSONDecodeError as e:
            raise BRDFKitError(f"{path}: not valid JSON ({e.msg}, line {e.lineno})") from None
        return cls.from_dict(d, str(path))


def _number(x) -> str:
    return "n/a" if x is None else f"{x:.6g}"


def load_fit_source(path, params) -> FitResult:
    """The SOURCE loader for fit JSON files (sources.LOADERS)."""
    if params:
        raise BRDFKitError(f"{path}: a fit result takes no parameters "
                           f"(got {next(iter(params))})")
    return FitResult.load(path)
