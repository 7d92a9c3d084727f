"""The package's structure: no import circles, no module shadowed by a function, sizes.

The source is read with :mod:`ast` (nothing is imported or run).  Every import
counts, at module level or inside a function (a deferred import is still a
dependency).  ``from pkg import name`` depends on the submodule ``pkg.name`` when
there is one, else on ``pkg`` itself (for the package: its ``__init__.py``).

Sizes: a module is at most :data:`MAX_MODULE_LINES` lines; a function (or method)
at most :data:`MAX_FUNCTION_LINES` lines from its ``def`` to its last line, not
counting its docstring (documentation with doctested examples is not work the
function does).  The few exceptions are listed below with their reason; an entry
that is no longer needed fails too, so the lists only shrink.

The checks are first run on small packages written to a temporary directory, so
each is seen to fail on what it forbids.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "ifmdh_tf"
MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 80

#: module -> reason it may be longer than MAX_MODULE_LINES
ALLOW_LONG_MODULES = {
    "ifmdh_tf.diagnosis.synthetic": "record builders (inputs, noise models, faults, hidden "
    "effects; the paper's cases moved to paper.cases) at 605 lines; to be split by concept",
}
#: module.function -> reason it may be longer than MAX_FUNCTION_LINES
ALLOW_LONG_FUNCTIONS = {
    "ifmdh_tf.physics.model._build": "assembles the physics modules' equations in one place (the "
    "single symbolic source): splitting it would scatter the model over functions",
    "ifmdh_tf.fit.solver.fit": "the least-squares driver with its bounded-step guards (86 lines)",
    "ifmdh_tf.sweeps.output.dataset": "one netCDF variable block per result kind (84 lines)",
}
#: top-level name -> reason it may share its name with a submodule
ALLOW_SHADOWING: dict[str, str] = {}


# -- the walker ------------------------------------------------------------------------------
def modules(package: Path) -> dict[str, Path]:
    """Dotted module name -> file, for every ``.py`` file of ``package``."""
    out = {}
    for path in sorted(package.rglob("*.py")):
        parts = list(path.relative_to(package.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _is_package(name: str, mods: dict[str, Path]) -> bool:
    return mods[name].name == "__init__.py"


def imports(name: str, path: Path, mods: dict[str, Path]) -> set[str]:
    """The modules of the package that module ``name`` imports (anywhere in its body)."""
    here = name if _is_package(name, mods) else name.rpartition(".")[0]
    top = next(iter(mods)).split(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            for a in node.names:
                target = a.name
                while target and target not in mods:
                    target = target.rpartition(".")[0]
                if target:
                    out.add(target)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here.split(".")
                base = base[: len(base) - (node.level - 1)]
                base = ".".join(base + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            if base.split(".")[0] != top:
                continue
            for a in node.names:
                sub = f"{base}.{a.name}"
                if sub in mods:
                    out.add(sub)
                elif base in mods:
                    out.add(base)
    out.discard(name)
    return out


def graph(package: Path) -> dict[str, set[str]]:
    mods = modules(package)
    return {name: imports(name, path, mods) for name, path in mods.items()}


def circles(g: dict[str, set[str]]) -> list[list[str]]:
    """The import circles of ``g`` (strongly connected components of more than one module)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out = []

    def visit(v):  # Tarjan
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(g.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(g):
        if v not in index:
            visit(v)
    return out


def _docstring_lines(node) -> int:
    first = node.body[0]
    if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
        if isinstance(first.value.value, str):
            return first.end_lineno - first.lineno + 1
    return 0


def long_functions(package: Path, limit: int = MAX_FUNCTION_LINES) -> dict[str, int]:
    """``module.function`` (methods as ``module.Class.method``) -> lines, over ``limit``."""
    out = {}
    for name, path in modules(package).items():
        tree = ast.parse(path.read_text(encoding="utf-8"))

        def walk(node, prefix):
            for child in ast.iter_child_nodes(node):
                if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
                    n = child.end_lineno - child.lineno + 1 - _docstring_lines(child)
                    if n > limit:
                        out[f"{prefix}.{child.name}"] = n
                    walk(child, f"{prefix}.{child.name}")
                elif isinstance(child, ast.ClassDef):
                    walk(child, f"{prefix}.{child.name}")
                else:
                    walk(child, prefix)

        walk(tree, name)
    return out


def long_modules(package: Path, limit: int = MAX_MODULE_LINES) -> dict[str, int]:
    out = {}
    for name, path in modules(package).items():
        n = len(path.read_text(encoding="utf-8").splitlines())
        if n > limit:
            out[name] = n
    return out


def shadowed(package: Path) -> dict[str, str]:
    """Names the package's ``__init__.py`` binds to something other than the submodule
    of the same name -> what it binds (``ifmdh_tf.plant`` the function, not the module)."""
    mods = modules(package)
    subs = {m.split(".")[1] for m in mods if m.count(".") >= 1}
    tree = ast.parse((package / "__init__.py").read_text(encoding="utf-8"))
    out = {}
    for node in tree.body:
        if isinstance(node, ast.ImportFrom):
            for a in node.names:
                bound = a.asname or a.name
                is_itself = node.level == 1 and node.module is None and a.name == bound
                if bound in subs and not is_itself:
                    out[bound] = f"from {'.' * node.level}{node.module or ''} import {a.name}"
        elif isinstance(node, ast.FunctionDef | ast.ClassDef) and node.name in subs:
            out[node.name] = f"def/class {node.name}"
        elif isinstance(node, ast.Assign):
            for t in node.targets:
                if isinstance(t, ast.Name) and t.id in subs:
                    out[t.id] = f"{t.id} = ..."
    return out


# -- the checks see what they forbid ----------------------------------------------------------
def _package(tmp_path: Path, files: dict[str, str]) -> Path:
    pkg = tmp_path / "pkg"
    for rel, text in files.items():
        p = pkg / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text, encoding="utf-8")
    return pkg


def test_walker_finds_circles_through_deferred_and_package_imports(tmp_path):
    pkg = _package(tmp_path, {
        "__init__.py": "from .a import f\n",
        "a.py": "from . import b\ndef f():\n    return b\n",
        "b.py": "def g():\n    from .sub.c import h\n    return h\n",
        "sub/__init__.py": "",
        "sub/c.py": "def h():\n    from ..a import f\n    return f\n",
        "d.py": "import pkg.a\nfrom pkg import b\n",
    })  # fmt: skip
    g = graph(pkg)
    assert g["pkg.d"] == {"pkg.a", "pkg.b"}
    assert g["pkg.sub.c"] == {"pkg.a"}
    assert circles(g) == [["pkg.a", "pkg.b", "pkg.sub.c"]]
    (pkg / "sub" / "c.py").write_text("def h():\n    return 1\n", encoding="utf-8")
    assert circles(graph(pkg)) == []


def test_walker_measures_functions_without_docstrings_and_modules(tmp_path):
    body = "".join(f"    x{k} = {k}\n" for k in range(10))
    doc = '    """' + "\n" * 30 + '    """\n'
    method = (body + body).replace("    ", "        ")
    pkg = _package(tmp_path, {
        "__init__.py": "",
        "m.py": f"def short():\n{doc}{body}\nclass C:\n    def long(self):\n{method}\n",
    })  # fmt: skip
    assert long_functions(pkg, limit=12) == {"pkg.m.C.long": 21}
    assert long_modules(pkg, limit=50) == {"pkg.m": len((pkg / "m.py").read_text().splitlines())}


def test_walker_finds_shadowing(tmp_path):
    pkg = _package(tmp_path, {
        "__init__.py": "from . import presets\nfrom .plant import plant\nfrom .x import y as z\n",
        "presets.py": "", "plant.py": "def plant():\n    pass\n", "x.py": "y = 1\n",
        "z.py": "",
    })  # fmt: skip
    assert shadowed(pkg) == {"plant": "from .plant import plant", "z": "from .x import y"}


# -- the package ------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def package_graph():
    return graph(PACKAGE)


def test_the_walker_sees_the_package(package_graph):
    assert {
        "ifmdh_tf.physics.model",
        "ifmdh_tf.paper.reproduce",
        "ifmdh_tf.parameters.presets",
    } <= set(package_graph)
    assert "ifmdh_tf.physics.model" in package_graph["ifmdh_tf.numeric.codegen"]
    assert "ifmdh_tf.parameters.params" in package_graph["ifmdh_tf.parameters.presets"]


def test_no_import_circles(package_graph):
    found = circles(package_graph)
    assert not found, "import circles: " + "; ".join(" <-> ".join(c) for c in found)


def test_no_module_is_shadowed_by_a_function():
    found = {k: v for k, v in shadowed(PACKAGE).items() if k not in ALLOW_SHADOWING}
    assert not found, f"top-level names that hide a submodule: {found}"
    stale = set(ALLOW_SHADOWING) - set(shadowed(PACKAGE))
    assert not stale, f"no longer shadowed, remove from ALLOW_SHADOWING: {sorted(stale)}"


def test_modules_are_short():
    found = long_modules(PACKAGE)
    over = {k: v for k, v in found.items() if k not in ALLOW_LONG_MODULES}
    assert not over, f"modules over {MAX_MODULE_LINES} lines: {over}"
    stale = set(ALLOW_LONG_MODULES) - set(found)
    assert not stale, f"now short, remove from ALLOW_LONG_MODULES: {sorted(stale)}"


def test_functions_are_short():
    found = long_functions(PACKAGE)
    over = {k: v for k, v in found.items() if k not in ALLOW_LONG_FUNCTIONS}
    assert not over, f"functions over {MAX_FUNCTION_LINES} lines (docstring not counted): {over}"
    stale = set(ALLOW_LONG_FUNCTIONS) - set(found)
    assert not stale, f"now short, remove from ALLOW_LONG_FUNCTIONS: {sorted(stale)}"


# -- layers: each folder imports only from the folders below it ------------------------------
#: the layer folders, bottom up (ifmdh_tf.__init__._SUBPACKAGES has the same order)
LAYERS = ("support", "physics", "parameters", "numeric", "analysis", "blocks", "closed_loop",
          "simulation", "sweeps", "fit", "diagnosis", "monitoring", "fmu", "paper")  # fmt: skip
#: the modules at the top of the package: the foundation (below every layer) and the face
BASE = {"errors", "_version"}
FACE = {"", "cli", "_aliases"}
#: (importer, imported) -> why an import from a higher layer is right
ALLOW_UPWARD: dict[tuple[str, str], str] = {}
#: (importer, imported.name) -> why a private name crosses modules
ALLOW_PRIVATE: dict[tuple[str, str], str] = {}


def layer_of(module: str) -> int:
    """Rank of a module: the foundation -1, the layers 0…, the package's face above them."""
    top, _, rest = module.partition(".")
    head = rest.split(".")[0]
    if head in BASE:
        return -1
    if head in LAYERS:
        return LAYERS.index(head)
    if rest in FACE:
        return len(LAYERS)
    raise AssertionError(f"{module} is in no layer (add it to a layer folder)")


def upward(g: dict[str, set[str]]) -> dict[tuple[str, str], tuple[int, int]]:
    """(importer, imported) -> (their ranks), for every import from a higher layer."""
    return {(a, b): (layer_of(a), layer_of(b)) for a, deps in g.items() for b in deps
            if layer_of(b) > layer_of(a)}  # fmt: skip


def private_imports(package: Path) -> set[tuple[str, str]]:
    """(importer, module.name) for every ``from module import _name`` across modules."""
    mods = modules(package)
    out = set()
    for name, path in mods.items():
        here = name if _is_package(name, mods) else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom):
                base = here.split(".")
                if node.level:
                    base = base[: len(base) - (node.level - 1)]
                    src = ".".join(base + ([node.module] if node.module else []))
                else:
                    src = node.module or ""
                for a in node.names:
                    private = a.name.startswith("_") and not a.name.startswith("__")
                    if private and f"{src}.{a.name}" not in mods and src != name:
                        out.add((name, f"{src}.{a.name}"))
    return out


def test_walker_finds_upward_and_private_imports(tmp_path):
    pkg = _package(tmp_path, {
        "__init__.py": "", "errors.py": "",
        "physics/__init__.py": "", "physics/m.py": "from ..analysis.s import _f\n",
        "analysis/__init__.py": "", "analysis/s.py": "from ..physics import m\ndef _f(): pass\n",
    })  # fmt: skip
    g = graph(pkg)
    assert upward(g) == {("pkg.physics.m", "pkg.analysis.s"): (1, 4)}
    assert private_imports(pkg) == {("pkg.physics.m", "pkg.analysis.s._f")}


def test_the_top_folder_holds_only_the_face_and_the_layers():
    files = {p.name for p in PACKAGE.iterdir() if p.suffix == ".py"}
    assert files == {"__init__.py", "cli.py", "errors.py", "_version.py", "_aliases.py"}
    folders = {p.name for p in PACKAGE.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    assert folders == set(LAYERS)
    import ifmdh_tf

    assert ifmdh_tf._SUBPACKAGES == LAYERS


def test_no_import_from_a_higher_layer(package_graph):
    found = {k: v for k, v in upward(package_graph).items() if k not in ALLOW_UPWARD}
    assert not found, "imports from a higher layer: " + "; ".join(
        f"{a} -> {b}" for a, b in sorted(found)
    )
    stale = set(ALLOW_UPWARD) - set(upward(package_graph))
    assert not stale, f"no longer imported, remove from ALLOW_UPWARD: {sorted(stale)}"


def test_no_private_name_crosses_modules():
    found = private_imports(PACKAGE) - set(ALLOW_PRIVATE)
    assert not found, "private names imported across modules: " + "; ".join(
        f"{a} <- {b}" for a, b in sorted(found)
    )
    stale = set(ALLOW_PRIVATE) - private_imports(PACKAGE)
    assert not stale, f"no longer imported, remove from ALLOW_PRIVATE: {sorted(stale)}"
