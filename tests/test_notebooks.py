"""The tutorial notebooks: stored clean, in sync with their generator, and they run.

Every notebook is executed top to bottom in a fresh kernel; the notebooks assert
the physics they show, so a wrong number fails here, not only an exception.
"""

from __future__ import annotations

import importlib.util

import nbformat
import pytest

import nbrunner

PATHS = nbrunner.notebook_paths()
NAMES = [p.stem for p in PATHS]


def _generator():
    spec = importlib.util.spec_from_file_location("_nb_build", nbrunner.NOTEBOOK_DIR / "_build.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_there_are_notebooks():
    assert NAMES == ["01_block_diagram", "02_linearisation", "03_experiments", "04_stiffness",
                     "05_identification", "06_diagnose", "07_speed_control",
                     "08_monitoring"]  # fmt: skip


@pytest.mark.parametrize("path", PATHS, ids=NAMES)
def test_stored_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    assert nb.metadata["kernelspec"]["name"] == nbrunner.KERNEL
    for k, cell in enumerate(nb.cells):
        if cell.cell_type == "code":
            assert cell.outputs == [], f"{path.name}: cell {k} has stored outputs"
            assert cell.execution_count is None, f"{path.name}: cell {k} has an execution count"


def test_in_sync_with_generator():
    gen = _generator()
    assert sorted(gen.NOTEBOOKS) == NAMES, "notebooks/ and _build.py list different notebooks"
    for name in NAMES:
        stored = nbformat.read(nbrunner.NOTEBOOK_DIR / f"{name}.ipynb", as_version=4)
        built = gen.build(name)
        got = [(c.cell_type, c.source) for c in stored.cells]
        want = [(c.cell_type, c.source) for c in built.cells]
        assert got == want, f"{name}.ipynb is stale: run python notebooks/_build.py"


def test_only_public_api():
    """Notebooks import the package's public modules only (no ``_private`` names)."""
    for path in PATHS:
        nb = nbformat.read(path, as_version=4)
        for cell in nb.cells:
            if cell.cell_type != "code":
                continue
            for line in cell.source.splitlines():
                assert "ifmdh_tf._" not in line and "from ifmdh_tf._" not in line, (path.name, line)
                assert "._rhs(" not in line and "._bound" not in line, (path.name, line)


@pytest.mark.parametrize("name", NAMES)
def test_runs_top_to_bottom(name):
    run = nbrunner.execute(name)
    print(f"{name}.ipynb executed in {run.seconds:.1f} s")
    assert run.ok, f"{name}.ipynb failed after {run.seconds:.1f} s:\n{run.error}"
    outputs = [o for c in run.notebook.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    assert any("image/png" in o.get("data", {}) for o in outputs), f"{name}: no figure rendered"


@pytest.mark.parametrize("name", NAMES)
def test_outputs_are_clean(name):
    """No warning on stderr, no bare python-control signal arrays, no stray matplotlib reprs."""
    run = nbrunner.execute(name)
    assert run.ok, run.error
    for k, cell in enumerate(run.notebook.cells):
        for out in cell.get("outputs", []):
            text = out.get("text", "") if out.get("output_type") == "stream" else ""
            text += out.get("data", {}).get("text/plain", "")
            assert "Warning" not in text, (name, k, text[:300])
            assert "NamedSignal(" not in text, (name, k, text[:300])
            assert not text.startswith(("Text(", "<matplotlib.")), (name, k, text[:120])


@pytest.mark.parametrize("name", NAMES)
def test_opens_with_what_it_shows_and_ends_with_a_takeaway(name):
    nb = nbformat.read(nbrunner.NOTEBOOK_DIR / f"{name}.ipynb", as_version=4)
    first, last = nb.cells[0], nb.cells[-1]
    assert first.cell_type == "markdown" and first.source.startswith(f"# {name[:2]} · ")
    assert len(first.source.split()) > 30, "the first cell says what the notebook shows"
    assert last.cell_type == "markdown" and last.source.startswith("## Takeaway"), name
    for cell in nb.cells:
        if cell.cell_type == "markdown":
            assert "{ref}" not in cell.source and "{doc}" not in cell.source, (name, cell.source)
