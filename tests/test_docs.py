"""The documentation site builds with warnings as errors and shows what it claims to show.

This runs the build command of the docs (``python -m sphinx -W --keep-going -b html docs
OUT``) into a temporary directory.  The notebooks are executed first through the shared
session runner (``nbrunner``), which stores them in the docs' jupyter cache, so the
build renders their outputs without executing them again.
"""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

import ifmdh_tf

import nbrunner

ROOT = nbrunner.ROOT
PAGES = ("index", "getting_started", "cli", "model", "hblocks", "claims", "benchmarks", "api",
         "stiffness", "diagnose", "architecture", "fmu")  # fmt: skip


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
    for mod in ("params", "presets", "steady", "simulation", "linearization", "blocks",
                "diagram", "stiffness", "identify", "sweep", "paper.experiments",
                "paper.reproduce"):  # fmt: skip
        page = site / "generated" / f"ifmdh_tf.{mod}.html"
        assert page.is_file(), mod
    text = _text(site, "generated/ifmdh_tf.steady")
    assert "Stable steady operating point(s) of the plant." in text
    assert "OperatingPointError" in text


def test_cli_help_is_generated(site):
    text = _text(site, "cli")
    for cmd in ("steady", "simulate", "stiffness", "sweep", "identify", "diagnose", "reproduce"):
        assert f"ifmdh {cmd} --help" in text, cmd
