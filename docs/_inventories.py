"""Offline intersphinx inventories, written from the installed packages.

Intersphinx normally downloads each project's ``objects.inv``.  The machines that build
these pages have no internet access (only package registries), so this module writes the
inventories itself: it walks the public names of the installed packages (the modules listed
in :data:`PROJECTS`) and gives each the address its project's documentation uses for it
(``URL`` + the project's page pattern).  The files go to ``docs/_inv/<project>.inv`` in
Sphinx's own format (version 2, zlib), and ``conf.py`` points ``intersphinx_mapping`` at
them, so a reference such as ``control.StateSpace`` resolves and links to the real page,
while a reference to a name the package does not have fails the nitpicky build.

``conf.py`` regenerates a file when it is missing or was written for another version of
the package; ``python docs/_inventories.py`` regenerates all of them.  The addresses
follow each project's documented page scheme (autosummary pages per object); they cannot
be checked offline, which is the price of building without a network.
"""

from __future__ import annotations

import importlib
import inspect
import zlib
from pathlib import Path

HERE = Path(__file__).resolve().parent
INV_DIR = HERE / "_inv"


def _gen(prefix):
    """Pattern "<prefix><fullname>.html#<fullname>" (autosummary: one page per object)."""
    return lambda full, owner=None: f"{prefix}{owner or full}.html#{full}"


PROJECTS = {
    "python": {
        "url": "https://docs.python.org/3/",
        "package": None,
        "modules": ("builtins", "math", "os", "pathlib", "json", "warnings", "tomllib",
                    "dataclasses", "typing", "collections.abc", "concurrent.futures",
                    "contextlib", "argparse", "functools", "enum", "io"),
    },
    "control": {"url": "https://python-control.readthedocs.io/en/0.10.2/", "package": "control",
                "modules": ("control",), "page": _gen("generated/")},
    "numpy": {"url": "https://numpy.org/doc/stable/", "package": "numpy",
              "modules": ("numpy", "numpy.random", "numpy.linalg", "numpy.lib.mixins"),
              "page": _gen("reference/generated/"),
              "special": {"numpy.random.default_rng":
                          "reference/random/generator.html#numpy.random.default_rng",
                          "numpy.random.Generator":
                          "reference/random/generator.html#numpy.random.Generator"}},
    "scipy": {"url": "https://docs.scipy.org/doc/scipy/", "package": "scipy",
              "modules": ("scipy.integrate", "scipy.optimize", "scipy.interpolate",
                          "scipy.linalg", "scipy.signal", "scipy.stats"),
              "page": _gen("reference/generated/")},
    "pandas": {"url": "https://pandas.pydata.org/docs/", "package": "pandas",
               "modules": ("pandas",), "page": _gen("reference/api/"), "methods_own_page": True},
    "xarray": {"url": "https://docs.xarray.dev/en/stable/", "package": "xarray",
               "modules": ("xarray",), "page": _gen("generated/"), "methods_own_page": True},
    "matplotlib": {"url": "https://matplotlib.org/stable/", "package": "matplotlib",
                   "modules": ("matplotlib.pyplot", "matplotlib.figure", "matplotlib.axes"),
                   "page": _gen("api/_as_gen/"), "methods_own_page": True,
                   "special": {"matplotlib.figure.Figure":
                               "api/figure_api.html#matplotlib.figure.Figure",
                               "matplotlib.axes.Axes": "api/axes_api.html#matplotlib.axes.Axes"}},
}  # fmt: skip

_PY_TYPES = {"dict", "list", "tuple", "set", "frozenset", "str", "bytes", "int", "float",
             "complex", "bool", "range", "memoryview", "bytearray", "object", "type"}  # fmt: skip
#: builtin types that the Python docs describe among the built-in functions
_PY_FUNCTIONS = {"int", "float", "str", "bool", "object", "type", "complex"}


def _public(mod):
    names = getattr(mod, "__all__", None)
    if names is None:
        names = [n for n in dir(mod) if not n.startswith("_")]
    for n in names:
        try:
            yield n, getattr(mod, n)
        except AttributeError:
            continue


def _role(obj) -> str:
    if inspect.ismodule(obj):
        return "module"
    if inspect.isclass(obj):
        return "exception" if issubclass(obj, BaseException) else "class"
    if callable(obj):
        return "function"
    return "data"


def _python_entries():
    out = []
    for modname in PROJECTS["python"]["modules"]:
        mod = importlib.import_module(modname)
        if modname != "builtins":
            out.append((modname, "module", f"library/{modname}.html#module-{modname}"))
        for n, obj in _public(mod):
            role = _role(obj)
            if role == "module":
                continue
            if modname == "builtins":
                if role == "exception":
                    uri = f"library/exceptions.html#{n}"
                elif n in _PY_TYPES - _PY_FUNCTIONS:
                    uri = f"library/stdtypes.html#{n}"
                else:
                    uri = f"library/functions.html#{n}"
                out.append((n, role, uri))
            else:
                out.append((f"{modname}.{n}", role, f"library/{modname}.html#{modname}.{n}"))
    return out


def _entries(name: str):
    if name == "python":
        return _python_entries()
    spec = PROJECTS[name]
    page, special = spec["page"], spec.get("special", {})
    own = spec.get("methods_own_page", False)
    out, aliases = [], []
    for modname in spec["modules"]:
        mod = importlib.import_module(modname)
        out.append((modname, "module", "index.html"))  # module pages differ per project
        for n, obj in _public(mod):
            full = f"{modname}.{n}"
            role = _role(obj)
            if role == "module":
                continue
            uri = special.get(full, page(full))
            out.append((full, role, uri))
            if not inspect.isclass(obj):
                continue
            real = f"{obj.__module__}.{obj.__qualname__}"
            if real != full and real.startswith(spec["package"]):
                aliases.append((real, role, uri))  # the name autodoc writes for a base class
            for m in dir(obj):  # inherited members too: pandas documents them per class
                if m.startswith("_"):
                    continue
                try:
                    member = inspect.getattr_static(obj, m)
                except AttributeError:
                    continue
                mrole = "method" if callable(member) or isinstance(member, (classmethod,
                        staticmethod)) else "attribute"  # fmt: skip
                mfull = f"{full}.{m}"
                muri = page(mfull) if own else page(mfull, owner=full)
                out.append((mfull, mrole, special.get(mfull, muri)))
    return out + aliases  # a name listed in its own module wins over an alias of it


def write(name: str, path: Path | None = None) -> Path:
    """Write the inventory of project ``name`` (a key of :data:`PROJECTS`)."""
    import platform

    spec = PROJECTS[name]
    pkg = spec["package"]
    version = platform.python_version() if pkg is None else importlib.import_module(pkg).__version__
    seen, lines = set(), []
    for full, role, uri in _entries(name):
        key = (full, role)
        if key in seen:
            continue
        seen.add(key)
        lines.append(f"{full} py:{role} 1 {uri} -")
    path = INV_DIR / f"{name}.inv" if path is None else Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    header = (f"# Sphinx inventory version 2\n# Project: {name}\n# Version: {version}\n"
              "# The remainder of this file is compressed using zlib.\n")  # fmt: skip
    path.write_bytes(header.encode() + zlib.compress("\n".join(sorted(lines)).encode() + b"\n"))
    return path


def recorded_version(path: Path) -> str | None:
    try:
        with path.open("rb") as fh:
            for _ in range(3):
                line = fh.readline().decode()
                if line.startswith("# Version: "):
                    return line[len("# Version: ") :].strip()
    except OSError:
        return None
    return None


def ensure_all() -> dict:
    """``intersphinx_mapping`` for conf.py; (re)writes inventories missing or out of date."""
    import platform

    mapping = {}
    for name, spec in PROJECTS.items():
        path = INV_DIR / f"{name}.inv"
        pkg = spec["package"]
        want = (
            platform.python_version() if pkg is None else importlib.import_module(pkg).__version__
        )
        if recorded_version(path) != want:
            write(name, path)
        mapping[name] = (spec["url"], str(path))
    return mapping


if __name__ == "__main__":  # pragma: no cover
    for n in PROJECTS:
        print(write(n))
