"""Sphinx configuration of the ifmdh_tf documentation.

Build (warnings are errors)::

    python -m sphinx -W --keep-going -b html docs docs/_build/html

Pages that show numbers are generated from the package at build time (never
typed in): the parameter provenance table (``ifmdh_tf.presets.provenance``),
the H-blocks (``ifmdh_tf.blocks.transfer_functions``), the command-line help
(``ifmdh_tf.cli.build_parser``) and the table of top-level names.  They are
written to ``docs/_generated/`` and included by the hand-written pages.

Notebooks (``docs/notebooks`` → ``../notebooks``) are rendered by myst-nb in
``cache`` mode: a notebook whose code cells match an entry of
``docs/_build/.jupyter_cache`` is shown with the cached outputs, any other is
executed once and cached.  ``tests/test_notebooks.py`` stores every notebook it
executes in that cache, so a docs build after the tests executes nothing.  Set
``IFMDH_NB_EXECUTION=force`` to re-execute every notebook, ``off`` to render
them without outputs.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

from _gen import generate_all  # noqa: E402

import ifmdh_tf  # noqa: E402

project = "ifmdh_tf"
author = "ifmdh_tf developers"
copyright = "2024-2026, ifmdh_tf developers"  # noqa: A001
release = ifmdh_tf.__version__
version = release

extensions = [
    "myst_nb",  # Markdown (MyST) pages and notebooks; includes myst_parser
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
]

source_suffix = {".rst": "restructuredtext", ".md": "myst-nb", ".ipynb": "myst-nb"}
root_doc = "index"
exclude_patterns = [
    "_build",
    "_generated",
    "Thumbs.db",
    ".DS_Store",
    "notebooks/.ipynb_checkpoints",
    "notebooks/_build.py",
    "**/.ipynb_checkpoints",
]

# -- MyST / myst-nb ---------------------------------------------------------------------------
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist"]
myst_heading_anchors = 3
nb_execution_mode = os.environ.get("IFMDH_NB_EXECUTION", "cache")
nb_execution_cache_path = str(HERE / "_build" / ".jupyter_cache")
nb_execution_timeout = 300
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_merge_streams = True

# -- autodoc / numpydoc (one automodule page per public module, written by _gen.py) ------------
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # numpydoc documents the types
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_validation_checks: set = set()

# -- HTML ---------------------------------------------------------------------------------------
html_theme = "alabaster"
html_title = f"ifmdh_tf {release}"
html_theme_options = {
    "description": "Control-systems toolbox for inverter-fed, motor-driven hydraulic drives",
    "fixed_sidebar": True,
    "page_width": "1180px",
    "sidebar_width": "240px",
}
html_static_path: list = []
html_sidebars = {"**": ["about.html", "navigation.html", "relations.html", "searchbox.html"]}


def _generate(app):
    generate_all(HERE / "_generated")


def setup(app):
    app.connect("builder-inited", _generate)
