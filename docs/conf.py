"""Sphinx configuration of rodstab's documentation.

Build (offline, warnings as errors)::

    python -m sphinx -W --keep-going -b html docs docs/_build/html

The tables of end conditions, loads, drag laws and shipped scenes are generated from rodstab's
registries at build time (``docs/_ext/generated.py``), so they cannot drift from the code.
"""
import sys
from pathlib import Path

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE / "_ext"))
sys.path.insert(0, str(HERE.parent))

import rodstab  # noqa: E402

project = "rodstab"
author = "the rodstab developers"
copyright = "2026, the rodstab developers"
release = version = rodstab.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "numpydoc",
    "generated",
]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
exclude_patterns = ["_build", "_generated", "README.md"]
myst_enable_extensions = ["dollarmath"]
myst_heading_anchors = 3

# the API pages list what each module exports; numpydoc renders the sections, and its own
# class-member tables are left out (autodoc documents the members)
autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "undoc-members": False}
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

html_theme = "alabaster"
html_title = f"rodstab {release}"
html_theme_options = {"description": "follower-force rods: simulation and stability",
                      "fixed_sidebar": True}


# rodstab's docstrings write absolute values as |x| (plain-text maths); in reStructuredText a
# pair of bars is a substitution, so they are escaped before numpydoc and docutils read them
# (they hold no reStructuredText tables).
def _escape_bars(app, what, name, obj, options, lines):
    for i, line in enumerate(lines):
        lines[i] = line.replace("|", r"\|")


def setup(app):
    app.connect("autodoc-process-docstring", _escape_bars, priority=100)
