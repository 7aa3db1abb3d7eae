"""Parameter declarations (ParameterSpec) and values (Parameters).

Each model declares its parameters once, in the spirit of lmfit's
``Parameters``: name, default, bounds, unit, spectral or scalar, log scale,
choices for a categorical setting, and a one-line doc. Fitting, the command
line, reports and JSON files all read that one declaration.

A scalar parameter holds a float; a spectral one a
:class:`~brdfkit.spectral.Spectrum` (scalar, RGB, spectrum or material
name); a categorical one a string from ``choices``.

A fit reads each value's state with lmfit's semantics (``Parameter.set(value=,
vary=, min=, max=, expr=)``): whether it varies, its fit bounds (inside the
declared ones), and a tie by expression (``alpha_v = alpha_u``): a tied
parameter is not an optimizer entry; its value is the expression of the
others', evaluated after every change (:meth:`Parameters.apply_ties`).
Expressions take numbers, parameter names (dotted names of a sum's components
included), ``+ - * / **``, unary minus and ``sqrt exp log abs``.

Units: a value is in its spec's ``unit`` everywhere in the library (angles in
radians, as DESIGN.md says). The command line writes angles in degrees: a spec's
``cli_unit`` is the unit the command line takes (:data:`CLI_UNITS`), and
:meth:`ParameterSpec.from_cli` is the one conversion of a command-line value.
"""

from __future__ import annotations

import ast
import functools
import json
import math
import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, replace

import numpy as np

from brdfkit.errors import BRDFKitError
from brdfkit.numbers import numbers_or_none
from brdfkit.spectral.quantity import Spectrum, as_spectrum

CLI_UNITS = {"rad": ("deg", math.pi / 180)}
"""The library units the command line writes in another: unit -> (the command line's unit,
library units per command-line unit). Angles: radians in the library, degrees on the
command line."""


def in_cli_unit(value: float, unit: str) -> float:
    """A number in the library's ``unit`` in the command line's (radians to degrees)."""
    return value / CLI_UNITS[unit][1] if unit in CLI_UNITS else value


@dataclass(frozen=True)
class ParameterSpec:
    """The declaration of one model parameter."""

    name: str
    default: float | str | tuple
    bounds: tuple[float, float] = (-math.inf, math.inf)
    unit: str = ""
    spectral: bool = False
    log: bool = False
    doc: str = ""
    choices: tuple[str, ...] = ()
    material_allowed: bool = True
    vary: bool = True
    """Whether a fit varies it unless told otherwise (categorical ones never vary)."""

    def __post_init__(self):
        if self.log and self.bounds[0] <= 0:
            raise ValueError(f"{self.name}: a log-scale parameter needs a positive lower bound")

    @property
    def categorical(self) -> bool:
        return bool(self.choices)

    @property
    def cli_unit(self) -> str:
        """The unit the command line takes this parameter in (degrees for an angle)."""
        return CLI_UNITS.get(self.unit, (self.unit,))[0]

    def from_cli(self, value):
        """A value written on the command line (text, or a number, in :attr:`cli_unit`) in
        this parameter's unit; checked against the bounds in the command line's unit, so
        that a message says what the user wrote. A value that is not numbers is returned
        as it is (:meth:`coerce` says what is wrong with it)."""
        if self.cli_unit == self.unit or self.categorical:
            return value
        numbers = numbers_or_none(value) if isinstance(value, str) else \
            np.atleast_1d(np.asarray(value, dtype=np.float64)).tolist()
        if numbers is None:
            return value
        factor = CLI_UNITS[self.unit][1]
        shown = replace(self, bounds=tuple(b / factor for b in self.bounds), unit=self.cli_unit)
        shown._check_range(np.array(numbers))
        # a value on a bound in degrees stays on it in radians, whatever the rounding
        out = np.clip(np.array(numbers) * factor, *self.bounds).tolist()
        return out[0] if len(out) == 1 else tuple(out)

    def to_cli(self, value: float) -> float:
        """A number in this parameter's unit in :attr:`cli_unit` (degrees for an angle)."""
        return in_cli_unit(value, self.unit)

    def coerce(self, value):
        """Check ``value`` against this declaration and return it in canonical form."""
        if self.categorical:
            text = str(value).strip().lower()
            if text not in self.choices:
                raise BRDFKitError(
                    f"parameter {self.name} must be one of {', '.join(self.choices)}; got {value!r}"
                )
            return text
        if self.spectral:
            s = as_spectrum(value)
            if s.is_material:
                if not self.material_allowed:
                    raise BRDFKitError(f"parameter {self.name} takes numbers, not a material name")
                from brdfkit.spectral.optical import find_material

                find_material(s.material)  # raises for an unknown name
                return s
            self._check_range(s.numbers())
            return s
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise BRDFKitError(f"parameter {self.name} must be a number; got {value!r}") from None
        self._check_range(np.array([number]))
        return number

    def _check_range(self, numbers: np.ndarray) -> None:
        lo, hi = self.bounds
        if not np.all(np.isfinite(numbers)):
            raise BRDFKitError(f"parameter {self.name} must be finite; got {numbers.tolist()}")
        bad = numbers[(numbers < lo) | (numbers > hi)]
        if bad.size:
            raise BRDFKitError(
                f"parameter {self.name} = {bad[0]:g} is outside its bounds [{lo:g}, {hi:g}]"
                + (f" ({self.unit})" if self.unit else "")
            )

    def describe(self) -> dict:
        """A JSON-ready description, for ``brdfkit models --json`` and reports: default and
        bounds in ``unit`` (the library's), and ``cli_unit``, the unit the command line
        takes the parameter in (``"deg"`` where ``unit`` is ``"rad"``, else ``unit``)."""
        d = {
            "name": self.name,
            "default": _to_json(self.default),
            "unit": self.unit,
            "cli_unit": self.cli_unit,
            "doc": self.doc,
        }
        if self.categorical:
            d["choices"] = list(self.choices)
        else:
            d.update(bounds=[_finite_or_none(b) for b in self.bounds],
                     spectral=self.spectral, log=self.log)
        return d


@dataclass
class Parameter:
    """A parameter's value, whether it varies in a fit, its (fit) bounds and its tie."""

    spec: ParameterSpec
    value: object
    vary: bool = True
    bounds: tuple[float, float] = field(default=(-math.inf, math.inf))
    stderr: object = None
    expr: str | None = None
    """A tie: the value is this expression of other parameters (not an optimizer entry)."""

    @property
    def size(self) -> int:
        """How many optimizer entries this parameter takes (0 when fixed or tied)."""
        if not self.vary or self.spec.categorical or self.expr:
            return 0
        if isinstance(self.value, Spectrum):
            return 0 if self.value.is_material else len(self.value.values)
        return 1

    def set(self, value=None, vary: bool | None = None, min: float | None = None,  # noqa: A002
            max: float | None = None, expr: str | None = None) -> Parameter:  # noqa: A002
        """Change what is given, as lmfit's ``Parameter.set`` does: a start ``value``,
        whether it ``vary``s, fit bounds ``min``/``max`` (inside the declared bounds),
        a tie ``expr`` (``""`` removes the tie). Returns self."""
        name = self.spec.name
        if self.spec.categorical and (vary or min is not None or max is not None or expr):
            raise BRDFKitError(f"parameter {name} is a setting ({', '.join(self.spec.choices)}); "
                               "it can be set, not fitted, bounded or tied")
        if value is not None:
            self.value = self.spec.coerce(value)
        if vary is not None:
            self.vary = bool(vary)
        lo, hi = self.bounds
        lo = lo if min is None else float(min)
        hi = hi if max is None else float(max)
        if min is not None or max is not None:
            declared = self.spec.bounds
            if not lo <= hi:
                raise BRDFKitError(f"parameter {name}: bounds {lo:g}:{hi:g} are empty")
            if lo < declared[0] or hi > declared[1]:
                raise BRDFKitError(f"parameter {name}: bounds {lo:g}:{hi:g} leave its declared "
                                   f"range [{declared[0]:g}, {declared[1]:g}]")
            self.bounds = (lo, hi)
        if expr is not None:
            self.expr = expr.strip() or None
        return self


class Parameters(Mapping):
    """An ordered set of parameter values checked against their specs."""

    def __init__(self, specs: Iterable[ParameterSpec], values: Mapping | None = None,
                 aliases=None):
        """``aliases(name) -> names``: the parameters a name that is not one of the specs
        stands for (a model's ``alpha`` for ``alpha_u`` and ``alpha_v``), so that
        ``params["alpha"] = 0.3`` sets both and ``params["alpha"]`` reads the first."""
        self._items: dict[str, Parameter] = {}
        self._aliases = aliases
        for spec in specs:
            self._items[spec.name] = Parameter(spec, spec.coerce(spec.default),
                                               vary=spec.vary and not spec.categorical,
                                               bounds=spec.bounds)
        for name, value in (values or {}).items():
            self[name] = value

    # Mapping interface: name -> current value
    def __getitem__(self, name):
        return self.parameter(name).value

    def __iter__(self):
        return iter(self._items)

    def __len__(self):
        return len(self._items)

    def __contains__(self, name):
        return name in self._items

    def __setitem__(self, name, value):
        for target in self._targets(name):
            p = self.parameter(target)
            p.value = p.spec.coerce(value)

    def _targets(self, name) -> tuple:
        if name in self._items or self._aliases is None:
            return (name,)
        return tuple(self._aliases(name)) or (name,)

    def set(self, name: str, **changes) -> Parameters:
        """``parameter(name).set(**changes)``, then the ties are checked and applied; on an
        error nothing changes."""
        p = self.parameter(name)
        before = (p.value, p.vary, p.bounds, p.expr)
        try:
            p.set(**changes)
            if changes.get("expr"):
                self._check_ties()
            self.apply_ties()
        except BRDFKitError:
            p.value, p.vary, p.bounds, p.expr = before
            raise
        return self

    def parameter(self, name: str) -> Parameter:
        try:
            return self._items[self._targets(name)[0]]
        except KeyError:
            known = ", ".join(self._items) or "none"
            raise BRDFKitError(f"unknown parameter {name!r}; known: {known}") from None

    @property
    def specs(self) -> list[ParameterSpec]:
        return [p.spec for p in self._items.values()]

    def copy(self) -> Parameters:
        """A copy whose parameters can be changed apart (the values, checked already and
        immutable, are shared)."""
        other = Parameters((), aliases=self._aliases)
        other._items = {name: Parameter(p.spec, p.value, p.vary, p.bounds, p.stderr, p.expr)
                        for name, p in self._items.items()}
        return other

    # ties -------------------------------------------------------------------
    def tied(self) -> list[Parameter]:
        return [p for p in self._items.values() if p.expr]

    def _check_ties(self) -> None:
        """Every tie names known numeric parameters, parses, and no tie depends on itself."""
        for p in self.tied():
            for name in _expression_names(p.expr, self._items):
                if self._items[name].spec.categorical:
                    raise BRDFKitError(f"tie {p.spec.name} = {p.expr}: {name} is a setting, "
                                       "not a number")
        self._tie_order()

    def _tie_order(self) -> list[Parameter]:
        """The tied parameters, each after those its expression reads."""
        order, state = [], {}

        def visit(p, path):
            if state.get(p.spec.name) == "done":
                return
            if state.get(p.spec.name) == "open":
                raise BRDFKitError("ties form a cycle: " + " -> ".join([*path, p.spec.name]))
            state[p.spec.name] = "open"
            for name in _expression_names(p.expr, self._items):
                q = self._items[name]
                if q.expr:
                    visit(q, [*path, p.spec.name])
            state[p.spec.name] = "done"
            order.append(p)

        for p in self.tied():
            visit(p, [])
        return order

    def apply_ties(self) -> Parameters:
        """Set each tied parameter to its expression of the current values."""
        for p in self._tie_order():
            names = _expression_names(p.expr, self._items)
            env = {n: np.atleast_1d(np.asarray(_numbers(self._items[n].value), float))
                   for n in names}
            result = np.atleast_1d(_evaluate(p.expr, env, self._items))
            p.value = self._tied_value(p, result, [self._items[n].value for n in names])
        return self

    @staticmethod
    def _tied_value(p: Parameter, result: np.ndarray, sources: list):
        """The tie's result in the form of ``p``'s value (a spectrum keeps a kind)."""
        if not isinstance(p.value, Spectrum):
            if result.size != 1:
                raise BRDFKitError(f"tie {p.spec.name} = {p.expr} gives {result.size} values; "
                                   f"{p.spec.name} takes one")
            return p.spec.coerce(float(result[0]))
        like = next((v for v in [p.value, *sources] if isinstance(v, Spectrum)
                     and not v.is_material and len(v.values) == result.size), None)
        if like is None:
            if result.size != 1:
                raise BRDFKitError(f"tie {p.spec.name} = {p.expr} gives {result.size} values, "
                                   f"which fit no spectrum it reads")
            like, result = p.value, np.full(len(p.value.values), result[0])
        value = replace(like, values=tuple(float(v) for v in result))
        p.spec._check_range(np.asarray(value.values))
        return value

    # optimizer vectors ----------------------------------------------------
    def varying(self) -> list[Parameter]:
        return [p for p in self._items.values() if p.size]

    def to_vector(self) -> np.ndarray:
        """The varying numeric values, log-transformed where the spec says so."""
        out = [_transform(p, np.atleast_1d(_numbers(p.value))) for p in self.varying()]
        return np.concatenate(out) if out else np.zeros(0)

    def vector_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of :meth:`to_vector`, in the same transform."""
        lo, hi = [], []
        for p in self.varying():
            lo += [_transform(p, np.array([p.bounds[0]]))[0]] * p.size
            hi += [_transform(p, np.array([p.bounds[1]]))[0]] * p.size
        return np.array(lo), np.array(hi)

    def vector_names(self) -> list[str]:
        names = []
        for p in self.varying():
            if p.size == 1:
                names.append(p.spec.name)
            else:
                names += [f"{p.spec.name}[{i}]" for i in range(p.size)]
        return names

    def from_vector(self, x, check: bool = True) -> Parameters:
        """A copy with the varying values taken from an optimizer vector. An entry that is
        NaN or infinite, or a value outside its declared bounds (after a rounding's snap onto
        one), is a BRDFKitError, as :meth:`ParameterSpec.coerce` makes it; ``check=False``
        takes them as they are (the fitting objective probes values outside on purpose)."""
        x = np.asarray(x, dtype=np.float64)
        if x.size != sum(p.size for p in self.varying()):
            raise BRDFKitError(f"optimizer vector has {x.size} entries, expected "
                               f"{sum(p.size for p in self.varying())}")
        out = self.copy()
        i = 0
        for p in self.varying():
            chunk = x[i:i + p.size]
            i += p.size
            with np.errstate(over="ignore"):
                values = _snap(np.exp(chunk) if p.spec.log else chunk, p.spec.bounds)
            if check:
                p.spec._check_range(values)
            q = out._items[p.spec.name]
            # a spectrum keeps its kind (constant, RGB and its upsampling, grid)
            q.value = replace(p.value, values=tuple(float(v) for v in values)) \
                if isinstance(p.value, Spectrum) else float(values[0])
        return out.apply_ties()

    # JSON -----------------------------------------------------------------
    def to_dict(self) -> dict:
        return {
            name: {"value": _to_json(p.value), "vary": p.vary,
                   "bounds": [_finite_or_none(b) for b in p.bounds],
                   **({"expr": p.expr} if p.expr else {}),
                   **({"stderr": _to_json(p.stderr)} if p.stderr is not None else {})}
            for name, p in self._items.items()
        }

    def update_from_dict(self, data: Mapping) -> Parameters:
        for name, entry in data.items():
            if not isinstance(entry, Mapping):
                entry = {"value": entry}
            p = self.parameter(name)
            p.value = p.spec.coerce(entry["value"])
            p.vary = bool(entry.get("vary", p.vary))
            if "bounds" in entry:
                b = entry["bounds"]
                p.bounds = (-math.inf if b[0] is None else b[0], math.inf if b[1] is None else b[1])
            p.stderr = entry.get("stderr")
            p.expr = entry.get("expr") or None
        self._check_ties()
        return self

    def to_json(self) -> str:
        return json.dumps(self.to_dict())

    def __repr__(self) -> str:
        inner = ", ".join(f"{k}={v}" for k, v in self.items())
        return f"Parameters({inner})"


def _snap(values: np.ndarray, bounds) -> np.ndarray:
    """Values a rounding outside a declared bound (exp(log(hi)) > hi) put on it; others
    as they are (the search for linear parameters probes values outside on purpose)."""
    out = np.array(values, dtype=np.float64)
    for b in bounds:
        if math.isfinite(b):
            near = np.abs(out - b) <= 1e-12 * max(1.0, abs(b))
            out[near] = b
    return out


def _numbers(value) -> np.ndarray | float:
    return value.numbers() if isinstance(value, Spectrum) else value


def _transform(p: Parameter, values: np.ndarray) -> np.ndarray:
    return np.log(values) if p.spec.log else values.astype(np.float64)


def _to_json(value):
    if isinstance(value, Spectrum):
        return value.to_json()
    if isinstance(value, tuple):
        return list(value)
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _finite_or_none(x: float):
    return x if math.isfinite(x) else None


# tie expressions ------------------------------------------------------------
_FUNCTIONS = {"sqrt": np.sqrt, "exp": np.exp, "log": np.log, "abs": np.abs}
_OPERATORS = {ast.Add: np.add, ast.Sub: np.subtract, ast.Mult: np.multiply,
              ast.Div: np.divide, ast.Pow: np.power}
_NAME = re.compile(r"(?<![\w.])(?:[A-Za-z_]\w*(?:-[A-Za-z_]\w*)*\.)*[A-Za-z_]\w*")
"""A parameter name: a word, after dotted prefixes that may hold hyphens (a sum's
``ashikhmin-shirley.nu``); outside a prefix a hyphen is a minus sign (``nu-nv``)."""


def _placeholders(expr: str, known: Mapping) -> tuple[str, dict[str, str]]:
    """``expr`` with each parameter name replaced by ``_pN`` (dotted names parse as one),
    and the map placeholder -> name; an unknown name is an error."""
    mapping: dict[str, str] = {}

    def sub(m):
        word = m.group(0)
        if word in _FUNCTIONS:
            return word
        if word not in known:
            raise BRDFKitError(f"tie expression {expr!r}: unknown parameter {word!r}; known: "
                               f"{', '.join(known)}")
        key = next((k for k, v in mapping.items() if v == word), f"_p{len(mapping)}")
        mapping[key] = word
        return key
    return _names(known).sub(sub, expr), mapping


def _names(known) -> re.Pattern:
    """:data:`_NAME`, trying the known names first (longest first), so that
    ``a-b.rd-a-b.rs`` reads as two names and a minus sign."""
    words = sorted(map(re.escape, known), key=len, reverse=True)
    if not words:
        return _NAME
    return re.compile(rf"(?<![\w.])(?:{'|'.join(words)})(?![\w.])|{_NAME.pattern}")


def _parse(expr: str, known: Mapping):
    """(syntax tree, {placeholder: name}) of a tie expression over the ``known`` names,
    checked (only arithmetic and :data:`_FUNCTIONS`); kept per process, since a fit's
    every ``from_vector`` applies the model's ties."""
    return _parsed(expr, tuple(known))


@functools.lru_cache(maxsize=1024)
def _parsed(expr: str, known: tuple):
    text, mapping = _placeholders(expr, known)
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError:
        raise BRDFKitError(f"tie expression {expr!r} does not parse") from None
    for node in ast.walk(tree):
        ok = isinstance(node, (ast.Expression, ast.BinOp, ast.UnaryOp, ast.Name, ast.Load,
                               ast.USub, ast.UAdd, ast.Call, *_OPERATORS)) or (
            isinstance(node, ast.Constant) and isinstance(node.value, int | float))
        if isinstance(node, ast.Call) and not (isinstance(node.func, ast.Name)
                                               and node.func.id in _FUNCTIONS
                                               and len(node.args) == 1 and not node.keywords):
            ok = False
        if not ok:
            raise BRDFKitError(f"tie expression {expr!r}: only numbers, parameter names, "
                               f"+ - * / **, and {', '.join(_FUNCTIONS)} are allowed")
    return tree, mapping


def _expression_names(expr: str, known: Mapping) -> list[str]:
    """The parameter names ``expr`` reads."""
    return list(dict.fromkeys(_parse(expr, known)[1].values()))


def _evaluate(expr: str, env: Mapping[str, np.ndarray], known: Mapping) -> np.ndarray:
    tree, mapping = _parse(expr, known)

    def ev(node):
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant):
            return np.asarray(float(node.value))
        if isinstance(node, ast.Name):
            return env[mapping[node.id]]
        if isinstance(node, ast.UnaryOp):
            return -ev(node.operand) if isinstance(node.op, ast.USub) else ev(node.operand)
        if isinstance(node, ast.Call):
            return _FUNCTIONS[node.func.id](ev(node.args[0]))
        return _OPERATORS[type(node.op)](ev(node.left), ev(node.right))
    with np.errstate(all="ignore"):
        out = np.asarray(ev(tree), dtype=np.float64)
    if not np.all(np.isfinite(out)):
        raise BRDFKitError(f"tie expression {expr!r} is not finite at the current values")
    return out


def resolve_expression(expr: str, resolve: Callable[[str], str]) -> str:
    """``expr`` with each name replaced by ``resolve(name)`` (a sum's bare names made
    full, e.g. ``alpha_x`` -> ``ward.alpha_x``); function names stay."""
    return _NAME.sub(lambda m: m.group(0) if m.group(0) in _FUNCTIONS else resolve(m.group(0)),
                     expr)
