"""Sphinx configuration of brdfkit's API reference and user guide.

Build: ``python -m sphinx -W -b html docs docs/_build`` (warnings are errors; CI runs it in
tests/test_docs.py).
"""

import re

import brdfkit

project = "brdfkit"
author = "the brdfkit developers"
release = version = brdfkit.__version__
extensions = ["sphinx.ext.autodoc", "sphinx.ext.autosummary", "sphinx.ext.mathjax", "numpydoc",
              "myst_parser"]
autosummary_generate = True
autodoc_default_options = {"members": True, "undoc-members": False, "show-inheritance": True,
                           "ignore-module-all": True}
autodoc_typehints = "none"
autodoc_mock_imports = []
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
exclude_patterns = ["_build", "images"]
html_theme = "alabaster"
suppress_warnings = ["myst.header"]
myst_heading_anchors = 3


LITERAL = re.compile(r"(``.*?``|:[a-z:]+:`[^`]*`)")


def plain_text_symbols(app, what, name, obj, options, lines):
    """brdfkit's docstrings write formulas as plain text: |x| is an absolute value and *
    a product, not reStructuredText substitutions and emphasis; escape both outside
    literals and roles."""
    for i, line in enumerate(lines):
        parts = LITERAL.split(line)
        lines[i] = "".join(p if k % 2 else p.replace("|", "\\|").replace("*", "\\*")
                           for k, p in enumerate(parts))


def indent(line: str) -> int:
    return len(line) - len(line.lstrip())


def formula_blocks(app, what, name, obj, options, lines):
    """An indented block after a blank line (a formula set off in the text) is a literal
    block: the paragraph before it gets the ``::`` marker."""
    for i in range(2, len(lines)):
        text, blank, line = lines[i - 2], lines[i - 1], lines[i]
        if (line.strip() and not blank.strip() and text.strip()
                and indent(line) > indent(text) and not text.rstrip().endswith("::")):
            lines[i - 2] = text.rstrip() + (":" if text.rstrip().endswith(":") else " ::")


def setup(app):
    app.connect("autodoc-process-docstring", formula_blocks, priority=390)
    app.connect("autodoc-process-docstring", plain_text_symbols, priority=400)
