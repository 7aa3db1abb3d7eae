"""Each model owns everything about itself: the modules that use models (reports/,
fitting/, plots/, checks/, sources.py, cli.py) name no registered model in a string
constant. Docstrings and command-line help text are exempt; a model's family, diffuse
partner, export mapping and published-fit mappings are read from its class."""

import ast
import re
from pathlib import Path

import brdfkit
from brdfkit.models import REGISTRY, make_model
from brdfkit.reports.compare import DEFAULT_MODELS

PACKAGE = Path(brdfkit.__file__).parent
READERS = [*(p for d in ("reports", "fitting", "plots", "checks")
             for p in sorted((PACKAGE / d).rglob("*.py"))),
           PACKAGE / "sources.py", PACKAGE / "cli.py"]
HELP_KEYWORDS = {"help", "description", "epilog", "metavar"}


def exempt_strings(tree) -> set[int]:
    """ids of docstring constants and of help-text keyword arguments."""
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                out.add(id(body[0].value))
        if isinstance(node, ast.keyword) and node.arg in HELP_KEYWORDS:
            out.update(id(n) for n in ast.walk(node.value))
    return out


def model_name_constants(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    skip = exempt_strings(tree)
    pattern = re.compile(r"(?<![\w-])(" + "|".join(map(re.escape, REGISTRY)) + r")(?![\w-])")
    return [f"{path.relative_to(PACKAGE)}:{node.lineno}: {node.value!r}"
            for node in ast.walk(tree)
            if isinstance(node, ast.Constant) and isinstance(node.value, str)
            and id(node) not in skip and pattern.search(node.value)]


def test_scan_finds_names_where_they_are():
    # the scan itself works: a model file names its model
    assert model_name_constants(PACKAGE / "models" / "ggx.py")


def test_no_model_name_outside_the_models():
    found = [hit for path in READERS for hit in model_name_constants(path)]
    assert not found, "\n".join(found)


def test_every_model_declares_what_the_readers_need():
    for name, cls in REGISTRY.items():
        assert cls.family in ("physically based", "empirical"), name
        assert cls.reference and cls.normalization, name
        assert cls.diffuse_partner is None or cls.diffuse_partner in REGISTRY, name
        assert cls.published_partner is None or (cls.published_partner in REGISTRY
                                                 and not cls.lambertian_diffuse), name
        assert "References" in cls.__doc__ and "Parameters" in cls.__doc__, name
        pieces = cls().export_pieces()
        assert pieces and all(p["kind"] in ("diffuse", "lobe") for p in pieces), name


def test_default_comparison_from_the_classes():
    partnered = [n for n, c in REGISTRY.items() if c.compared and c.diffuse_partner]
    assert partnered and all(f"{REGISTRY[n].diffuse_partner}+{n}" in DEFAULT_MODELS
                             for n in partnered)
    assert all(REGISTRY[s].compared and not REGISTRY[s].diffuse_partner
               for s in DEFAULT_MODELS if "+" not in s)
    assert any(not c.compared for c in REGISTRY.values())  # the generic microfacet
    assert not any(s.split("+")[0] == s.split("+")[-1] for s in DEFAULT_MODELS if "+" in s)
    for cls in REGISTRY.values():  # the further sums a class names are compared, and parse
        for spec in cls.compared_sums:
            assert spec in DEFAULT_MODELS and cls.name in spec.split("+"), (cls.name, spec)
            assert make_model(spec).spec == spec
    assert len(set(DEFAULT_MODELS)) == len(DEFAULT_MODELS)
