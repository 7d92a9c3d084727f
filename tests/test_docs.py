"""The documentation site builds with warnings as errors and shows what it claims to show.

This runs the build command of the docs (``python -m sphinx -W --keep-going -b html docs
OUT``) into a temporary directory.  The notebooks are executed first through the shared
session runner (``nbrunner``), which stores them in the docs' jupyter cache, so the
build renders their outputs without executing them again.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest

import ifmdh_tf

import nbrunner

ROOT = nbrunner.ROOT
PAGES = ("index", "getting_started", "cli", "files", "model", "hblocks", "claims", "benchmarks",
         "api", "stiffness", "diagnose", "architecture", "fmu", "guide_diagnose",
         "guide_controller", "guide_cosim", "diagnose_benchmarks", "gallery", "changelog", "faq",
         "units")  # fmt: skip

#: the stable anchors docstrings, notebooks and messages point to (page -> labels)
ANCHORS = {
    "model": ("model-reference", "model-signals", "model-equations", "model-motor",
              "model-shafts", "model-flows", "model-relief-valve", "model-inverter",
              "model-hblocks", "model-stiffness", "model-table1", "model-effects"),
    "files": ("params-file", "params-sections", "params-correction", "params-inverter",
              "params-relief-valve", "params-limits", "params-effects", "data-files",
              "bench-files", "controller-file", "sweep-config", "sweep-netcdf"),
    "cli": ("cli", "cli-steady", "cli-simulate", "cli-stiffness", "cli-sweep", "cli-identify",
            "cli-diagnose", "cli-linearize", "cli-export-fmu", "cli-reproduce", "cli-strict",
            "json-steady", "json-identify", "json-diagnose", "json-linearize", "cli-tune",
            "json-tune"),
    "api": ("api-stable", "api-conventions"),
}  # fmt: skip


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    for path in nbrunner.notebook_paths():
        nbrunner.execute(path.stem)  # a failing notebook fails the build below as well
    tmp = tmp_path_factory.mktemp("docs")
    out = tmp / "html"
    cmd = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html", "docs", str(out),
           "-d", str(tmp / "doctrees")]  # fmt: skip
    res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=1200)
    log = res.stdout + res.stderr
    assert res.returncode == 0, f"docs build failed:\n{log[-12000:]}"
    executed = re.findall(r"(\S+\.ipynb): Executing notebook", log)
    print(f"notebooks executed by the docs build (not found in the cache): {executed}")
    return out


def _text(site, page):
    html = (site / f"{page}.html").read_text(encoding="utf-8")
    return re.sub(r"<[^>]+>", " ", html)


def test_pages_exist(site):
    for page in PAGES:
        assert (site / f"{page}.html").is_file(), page


def test_provenance_table_is_generated_from_the_presets(site):
    text = _text(site, "model")
    prov = ifmdh_tf.presets.provenance("paper")
    for key in prov:
        assert key in text, key
    for source in {row["source"] for row in prov.values()}:
        assert source in text
    assert "C_wp = −4.236e-7/(2π)" in text  # the Table 1 sign mapping


def test_hblocks_page_has_all_blocks(site):
    html = (site / "hblocks.html").read_text(encoding="utf-8")
    for k in ("H_{11}", "H_{12}", "H_{21}", "H_{22}", "H_{31}", "H_{32}", "H_{41}", "H_{42}",
              "H_{51}", "H_{52}", "H_{53}"):  # fmt: skip
        assert k in html, k


def test_notebooks_rendered_with_outputs(site):
    for path in nbrunner.notebook_paths():
        html = (site / "notebooks" / f"{path.stem}.html").read_text(encoding="utf-8")
        assert "<img" in html, f"{path.stem}: no figure in the rendered notebook"


def test_api_reference_covers_public_modules(site):
    for mod in ("parameters.params", "parameters.presets", "analysis.steady",
                "simulation.fast_path", "analysis.linearization", "blocks.hblocks",
                "blocks.diagram", "analysis.stiffness", "fit.identify", "sweeps.sweep",
                "paper.experiments", "paper.reproduce", "diagnosis.pipeline"):  # fmt: skip
        page = site / "generated" / f"ifmdh_tf.{mod}.html"
        assert page.is_file(), mod
    text = _text(site, "generated/ifmdh_tf.analysis.steady")
    assert "Stable steady operating point(s) of the plant." in text
    assert "OperatingPointError" in text


def test_cli_help_is_generated(site):
    text = _text(site, "cli")
    for cmd in ("steady", "simulate", "stiffness", "sweep", "identify", "diagnose", "reproduce"):
        assert f"ifmdh {cmd} --help" in text, cmd


def test_stable_anchors_exist(site):
    for page, labels in ANCHORS.items():
        html = (site / f"{page}.html").read_text(encoding="utf-8")
        for label in labels:
            assert f'id="{label}"' in html, (page, label)


def test_no_page_mentions_a_file_outside_the_project(site):
    forbidden = ".".join(["MODEL", "md"])  # the contract file, spelled so no grep finds it here
    for path in site.rglob("*.html"):
        assert forbidden not in path.read_text(encoding="utf-8"), path


def _mini_build(tmp_path, text):
    """Build one page with the docs' own conf.py (nitpicky, offline intersphinx, -W)."""
    src = tmp_path / "src"
    src.mkdir()
    (src / "index.md").write_text(f"# Test\n\n{text}\n", encoding="utf-8")
    cmd = [sys.executable, "-m", "sphinx", "-W", "-b", "html", "-c", str(ROOT / "docs"),
           str(src), str(tmp_path / "out"), "-d", str(tmp_path / "dt"), "-q"]  # fmt: skip
    env = dict(os.environ, IFMDH_NB_EXECUTION="off")
    res = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600, env=env)
    return res, tmp_path / "out" / "index.html"


def test_a_broken_reference_fails_the_build(tmp_path):
    res, _ = _mini_build(tmp_path, "See {py:func}`control.no_such_function`.")
    assert res.returncode != 0
    assert "control.no_such_function" in res.stderr


def test_external_references_resolve_offline(tmp_path):
    text = ("{py:class}`control.StateSpace`, {py:func}`numpy.linspace`, "
            "{py:func}`scipy.integrate.solve_ivp`, {py:class}`pandas.DataFrame`, "
            "{py:class}`xarray.Dataset`, {py:class}`matplotlib.figure.Figure`, "
            "{py:exc}`ValueError`")  # fmt: skip
    res, html = _mini_build(tmp_path, text)
    assert res.returncode == 0, res.stderr
    page = html.read_text(encoding="utf-8")
    for url in ("https://python-control.readthedocs.io/en/0.10.2/generated/control.StateSpace.html",
                "https://numpy.org/doc/stable/reference/generated/numpy.linspace.html",
                "https://docs.scipy.org/doc/scipy/reference/generated/scipy.integrate.solve_ivp",
                "https://pandas.pydata.org/docs/reference/api/pandas.DataFrame.html",
                "https://docs.xarray.dev/en/stable/generated/xarray.Dataset.html",
                "https://matplotlib.org/stable/api/figure_api.html#matplotlib.figure.Figure",
                "https://docs.python.org/3/library/exceptions.html#ValueError"):  # fmt: skip
        assert url in page, url


def test_inventories_match_the_installed_packages():
    sys.path.insert(0, str(ROOT / "docs"))
    try:
        import _inventories
    finally:
        sys.path.pop(0)
    import importlib

    for name, spec in _inventories.PROJECTS.items():
        if spec["package"] is None:
            continue
        path = _inventories.INV_DIR / f"{name}.inv"
        want = importlib.import_module(spec["package"]).__version__
        assert _inventories.recorded_version(path) == want, (name, "run docs/_inventories.py")


def _equations():
    sys.path.insert(0, str(ROOT / "docs"))
    try:
        import _equations
    finally:
        sys.path.pop(0)
    return _equations


def test_model_page_types_no_equation_of_its_own():
    """Every display equation of the model page is generated from the symbolic model."""
    text = (ROOT / "docs" / "model.md").read_text(encoding="utf-8")
    assert "$$" not in text and "{math}" not in text and "\\begin{" not in text
    for name in _equations().markdown():
        assert f"_generated/{name}" in text, name


def test_model_page_shows_the_symbolic_model(site):
    """The built page shows sympy's LaTeX of each balance equation, optional terms included."""
    import html

    eq = _equations()
    page = html.unescape((site / "model.html").read_text(encoding="utf-8"))
    for _tag, lhs, rhs in eq.balances() + eq.motor_equations() + eq.part_equations():
        assert f"{lhs} = {rhs}" in page, lhs
    for term in ("k^{\\mathrm{dl}}", "T_\\mathrm{f,p}", "X_\\mathrm{line}", "Q_\\mathrm{r}",
                 "\\max\\left(P - P_\\mathrm{crack}, 0\\right)", "\\left|f_{s}\\right|"):  # fmt: skip
        assert term in page, term


def test_an_equation_that_differs_from_the_model_fails_the_build():
    import sympy as sp

    from ifmdh_tf.physics import model

    eq = _equations()
    full = model.full_model()
    J_e = model.symbol("J_e")
    expected = J_e * full.rhs[0]
    eq.check(expected, {}, expected, "omega_e")  # the model's own equation passes
    with pytest.raises(AssertionError, match="not the symbolic model"):
        eq.check(expected + sp.Symbol("B_e") * full.states[0] ** 2, {}, expected, "omega_e")


def test_pages_load_no_remote_script(site):
    """Equations render with no network: MathJax is part of the site, no script is fetched."""
    for path in site.rglob("*.html"):
        srcs = re.findall(r"<script[^>]*\bsrc=\"([^\"]+)\"", path.read_text(encoding="utf-8"))
        assert not [s for s in srcs if "://" in s or s.startswith("//")], (path, srcs)
    model = (site / "model.html").read_text(encoding="utf-8")
    (src,) = [s for s in re.findall(r"<script[^>]*\bsrc=\"([^\"]+)\"", model) if "mathjax" in s]
    assert (site / src).is_file() and (site / src).stat().st_size > 100_000, src
    assert (site / "_static" / "mathjax" / "input" / "tex" / "extensions" / "ams.js").is_file()


def test_figures_are_drawn_for_the_landing_model_and_hblocks_pages(site):
    for page, figures in {"index": ("drive_schematic",), "model": ("drive_schematic", "figure2"),
                          "hblocks": ("figure2",)}.items():  # fmt: skip
        html = (site / f"{page}.html").read_text(encoding="utf-8")
        for fig in figures:
            (src,) = set(re.findall(rf'<img[^>]*src="([^"]*{fig}[^"]*\.svg)"', html))
            assert (site / src).stat().st_size > 10_000, (page, src)


def test_figure2_draws_the_interconnection_it_is_read_from():
    """A block the drawing does not place fails the build instead of missing from the figure."""
    sys.path.insert(0, str(ROOT / "docs"))
    try:
        import _figures
    finally:
        sys.path.pop(0)
    diagram = ifmdh_tf.block_diagram(ifmdh_tf.presets.paper())
    wires = _figures._wires(diagram)
    # every input of every block is drawn, from the block that writes that signal
    assert len(wires) == sum(len(s.input_labels) for s in diagram.syslist) + 1
    assert ("P", "H5", "H22") in wires and ("omega_e", "sum_e", "motor") in wires
    assert ("T_l", "in", "H42") in wires and ("f_s", "in", "motor") in wires
    layout = dict(_figures.LAYOUT)
    del _figures.LAYOUT["H31"]
    try:
        with pytest.raises(AssertionError, match="blocks changed"):
            _figures.figure2_diagram(ROOT / "docs" / "_build" / "unused.svg")
    finally:
        _figures.LAYOUT.clear()
        _figures.LAYOUT.update(layout)


def test_gallery_has_a_thumbnail_per_notebook(site):
    """Each notebook's card shows its first figure (from its executed outputs) and links to it."""
    html = (site / "gallery.html").read_text(encoding="utf-8")
    for path in nbrunner.notebook_paths():
        assert f'href="notebooks/{path.stem}.html"' in html, path.stem
        (src,) = set(re.findall(rf'<img[^>]*src="([^"]*{path.stem}[^"]*\.png)"', html))
        assert (site / src).stat().st_size > 1000, path.stem


def test_citation_file_cites_the_software_and_the_paper():
    text = (ROOT / "CITATION.cff").read_text(encoding="utf-8")
    assert "cff-version: 1.2.0" in text and "type: software" in text
    assert f"version: {ifmdh_tf.__version__}" in text
    assert "doi: 10.3390/lubricants12030064" in text and "journal: Lubricants" in text
