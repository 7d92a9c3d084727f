"""Sphinx configuration of the ifmdh_tf documentation.

Build (warnings are errors)::

    python -m sphinx -W --keep-going -b html docs docs/_build/html

Pages that show numbers are generated from the package at build time (never
typed in): the parameter provenance table (``ifmdh_tf.presets.provenance``),
the H-blocks (``ifmdh_tf.blocks.transfer_functions``), the command-line help
(``ifmdh_tf.cli.build_parser``) and the table of top-level names.  They are
written to ``docs/_generated/`` and included by the hand-written pages.

Cross-references are checked: ``nitpicky = True`` and ``-W`` make a reference that does not
resolve an error.  References into python-control, numpy, scipy, pandas, xarray, matplotlib
and the standard library resolve through intersphinx against inventories written offline from
the installed packages (``docs/_inventories.py``; the build machines have no internet access).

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
from _inventories import ensure_all  # noqa: E402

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
    "sphinx.ext.intersphinx",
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

# -- cross-references ----------------------------------------------------------------------------
nitpicky = True
intersphinx_mapping = ensure_all()  # offline inventories, see docs/_inventories.py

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


def _public_bases(app, name, obj, options, bases):
    """Show public bases only: a private base (``_Section``) is replaced by its own bases.

    The private classes are not documented, so a "Bases:" line naming them would be a
    reference to nothing.
    """
    out = []
    todo = list(bases)
    while todo:
        b = todo.pop(0)
        if getattr(b, "__name__", "").startswith("_"):
            todo[:0] = [c for c in b.__bases__ if c is not object or not out]
        elif b not in out:
            out.append(b)
    bases[:] = out


def _toplevel_alias(app, env, node, contnode):
    """Resolve a re-exported name to where it is documented: ``ifmdh_tf.NAME`` (a top-level
    re-export, e.g. ``steady_state`` from :mod:`ifmdh_tf.analysis.steady`) and
    ``ifmdh_tf.LAYER.NAME`` (a layer folder's re-export, e.g.
    ``ifmdh_tf.blocks.transfer_functions`` from :mod:`ifmdh_tf.blocks.hblocks`).

    Only names the package really exports are mapped; anything else stays unresolved and fails
    the build.
    """
    import importlib

    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "")
    head, _, name = target.rpartition(".")
    if head != "ifmdh_tf" and not head.startswith("ifmdh_tf."):
        return None
    if head == "ifmdh_tf" and name not in getattr(ifmdh_tf, "__all__", ()):
        return None
    try:
        obj = getattr(importlib.import_module(head), name)
    except (ImportError, AttributeError):
        return None
    module = getattr(obj, "__module__", None)
    if not module or module == head or not hasattr(obj, "__qualname__"):
        return None
    node["reftarget"] = f"{module}.{obj.__qualname__}"
    domain = env.get_domain("py")
    return domain.resolve_xref(env, node.get("refdoc"), app.builder, node["reftype"],
                               node["reftarget"], node, contnode)  # fmt: skip


def setup(app):
    app.connect("builder-inited", _generate)
    app.connect("autodoc-process-bases", _public_bases)
    app.connect("missing-reference", _toplevel_alias)
