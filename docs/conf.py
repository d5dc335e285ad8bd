"""Sphinx configuration of the quad-drake documentation (furo + MyST, as Drake's)."""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent
sys.path.insert(0, str(ROOT / "_ext"))
sys.path.insert(0, str(ROOT.parent))

project = "quad-drake"
author = "the quad-drake authors"
copyright = "2026, the quad-drake authors"

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "plain_docstrings",
    "pydrake_system",
    "template_systems",
    "field_reference",
]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
exclude_patterns = ["_build", "README.md"]
templates_path = ["_templates"]
html_static_path = ["_static"]
html_theme = "furo"
html_title = "quad-drake"

myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
# [text](page.md#a-heading) links resolve against GitHub-style heading slugs.
myst_heading_anchors = 4

autosummary_generate = True
# Every object is documented once, in the module that defines it.
autosummary_ignore_module_all = True
autodoc_default_options = {"members": True, "ignore-module-all": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_preserve_defaults = True

# Every cross-reference must resolve; an unresolved one is a warning, and warnings fail
# the build (-W).
nitpicky = False
suppress_warnings: list[str] = []
