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

import inspect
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
html_static_path = ["_static"]
html_css_files = ["ifmdh.css"]  # the gallery grid

# -- MathJax from the installed ``sphinx-mathjax-offline`` package, never from a CDN -------------
# (the pages must render their equations with no network).  Only the SVG output is copied (it
# needs no web fonts), with the TeX extensions MathJax loads on demand and its menu.
mathjax_path = "mathjax/tex-svg.js"
MATHJAX_PARTS = ("tex-svg.js", "input/tex/extensions", "ui", "a11y", "sre")
html_sidebars = {"**": ["about.html", "navigation.html", "relations.html", "searchbox.html"]}


def _generate(app):
    generate_all(HERE / "_generated")


def _mathjax_dir() -> Path:
    import importlib.util

    spec = importlib.util.find_spec("sphinx-mathjax-offline")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError(
            "the docs need the package sphinx-mathjax-offline (pip install -e '.[docs]'): "
            "equations are rendered by a MathJax copied into the site, not loaded from the web"
        )
    return Path(next(iter(spec.submodule_search_locations))) / "static" / "mathjax"


def _copy_mathjax(app, exc):
    """Copy the MathJax parts the pages use into ``_static/mathjax`` of the built site."""
    import shutil

    if exc is not None or app.builder.format != "html":
        return
    src, dst = _mathjax_dir(), Path(app.outdir) / "_static" / "mathjax"
    for part in MATHJAX_PARTS:
        if (src / part).is_dir():
            shutil.copytree(src / part, dst / part, dirs_exist_ok=True)
        else:
            dst.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src / part, dst / part)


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
    """Resolve ``ifmdh_tf.NAME`` (a top-level re-export) to where NAME is documented.

    ``import ifmdh_tf`` exports e.g. ``steady_state`` from :mod:`ifmdh_tf.analysis.steady`; the API
    reference documents it there.  Only names that ``ifmdh_tf`` really exports are mapped;
    anything else stays unresolved and fails the build.
    """
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "")
    domain = env.get_domain("py")
    for where in _homes(target):
        node["reftarget"] = where
        found = domain.resolve_xref(env, node.get("refdoc"), app.builder, node["reftype"],
                                    where, node, contnode)  # fmt: skip
        if found is not None:
            return found
    node["reftarget"] = target
    return None


def _homes(target: str) -> list:
    """Where the object a reference names is documented, if it is re-exported under that name.

    ``ifmdh_tf.NAME`` (a top-level name), ``ifmdh_tf.presets`` (a stable alias of
    ``ifmdh_tf.parameters.presets``) and ``ifmdh_tf.physics.model.STATE_NAMES`` (defined in
    ``ifmdh_tf.physics.names``) are the same objects as the documented ones.  Only names that
    really exist are mapped; anything else stays unresolved and fails the build.
    """
    import importlib

    parts = target.split(".")
    if parts[0] != "ifmdh_tf":
        return []
    obj, module, rest = ifmdh_tf, "ifmdh_tf", []
    for part in parts[1:]:
        try:
            obj = getattr(obj, part)
        except AttributeError:
            return []
        if inspect.ismodule(obj) and not rest:
            module = obj.__name__
        else:
            rest.append(part)
    homes = [".".join([module, *rest])]
    if rest and (inspect.isclass(obj) or inspect.isroutine(obj)):
        homes.append(f"{obj.__module__}.{obj.__qualname__}")
    elif rest:  # data: the module that defines a name for the same object
        for name in _DATA_HOMES:
            if getattr(importlib.import_module(name), rest[-1], None) is obj:
                homes.append(f"{name}.{rest[-1]}")
    return [h for h in homes if h != target]


#: modules that define data (tuples, dicts) other modules re-export
_DATA_HOMES = ("ifmdh_tf.physics.names", "ifmdh_tf.parameters.presets",
               "ifmdh_tf.physics.effects", "ifmdh_tf.diagnosis.synthetic")  # fmt: skip


def setup(app):
    _mathjax_dir()  # fail at once, with the reason, if MathJax is not installed
    app.connect("builder-inited", _generate)
    app.connect("build-finished", _copy_mathjax)
    app.connect("autodoc-process-bases", _public_bases)
    app.connect("missing-reference", _toplevel_alias)
