"""Execute the tutorial notebooks once per test session (shared by test_notebooks and test_docs).

Each notebook is run top to bottom with nbclient in a fresh ``python3`` kernel, in a
temporary working directory.  A successful run is also stored in the docs' jupyter
cache (``docs/_build/.jupyter_cache``), so the Sphinx build that follows renders
the outputs without executing the notebooks a second time (myst-nb's ``cache``
execution mode matches notebooks by the hash of their code cells).
"""

from __future__ import annotations

import re
import sys
import tempfile
import time
from functools import cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK_DIR = ROOT / "notebooks"
DOCS_CACHE = ROOT / "docs" / "_build" / ".jupyter_cache"
KERNEL = "python3"
CELL_TIMEOUT = 300  # s

_ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")


def notebook_paths() -> list[Path]:
    return sorted(NOTEBOOK_DIR.glob("[0-9][0-9]_*.ipynb"))


def ensure_kernel() -> None:
    """Make the ``python3`` kernel run this interpreter.

    A kernel spec registered earlier (``--user``, by another virtual environment) may point to
    another Python, or to one that no longer exists; then a spec for ``sys.executable`` is
    written to a private folder put first on ``JUPYTER_PATH`` for this process and its kernels.
    """
    import json
    import os

    from jupyter_client.kernelspec import KernelSpecManager, NoSuchKernel

    try:
        argv = KernelSpecManager().get_kernel_spec(KERNEL).argv
    except NoSuchKernel:
        argv = []
    if argv and os.path.abspath(argv[0]) == os.path.abspath(sys.executable):
        return
    home = Path(tempfile.mkdtemp(prefix="ifmdh-jupyter-"))
    spec = home / "kernels" / KERNEL
    spec.mkdir(parents=True)
    cmd = [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"]
    (spec / "kernel.json").write_text(json.dumps(
        {"argv": cmd, "display_name": "Python 3 (ipykernel)", "language": "python"}
    ))  # fmt: skip
    os.environ["JUPYTER_PATH"] = os.pathsep.join(
        [str(home), *filter(None, [os.environ.get("JUPYTER_PATH")])]
    )


class Run:
    """Outcome of one notebook execution."""

    def __init__(self, path: Path, seconds: float, error: str | None, notebook):
        self.path = path
        self.seconds = seconds
        self.error = error
        self.notebook = notebook

    @property
    def ok(self) -> bool:
        return self.error is None


def _store_in_docs_cache(path: Path, nb) -> None:
    try:
        from jupyter_cache import get_cache
        from jupyter_cache.base import CacheBundleIn
    except ImportError:  # pragma: no cover - jupyter-cache comes with myst-nb
        return
    DOCS_CACHE.parent.mkdir(parents=True, exist_ok=True)
    cache = get_cache(str(DOCS_CACHE))
    cache.cache_notebook_bundle(CacheBundleIn(nb, str(path)), check_validity=False, overwrite=True)


@cache
def execute(name: str) -> Run:
    """Execute ``notebooks/<name>.ipynb`` (once per session) and return the :class:`Run`."""
    import nbformat
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError, CellTimeoutError, DeadKernelError

    ensure_kernel()
    path = NOTEBOOK_DIR / f"{name}.ipynb"
    nb = nbformat.read(path, as_version=4)
    t0 = time.perf_counter()
    error = None
    with tempfile.TemporaryDirectory(prefix=f"nb_{name}_") as cwd:
        client = NotebookClient(nb, kernel_name=KERNEL, timeout=CELL_TIMEOUT, record_timing=False,
                                resources={"metadata": {"path": cwd}})  # fmt: skip
        try:
            client.execute()
        except (CellExecutionError, CellTimeoutError, DeadKernelError) as exc:
            error = _ANSI.sub("", str(exc))
    seconds = time.perf_counter() - t0
    if error is None:
        _store_in_docs_cache(path, nb)
    return Run(path, seconds, error, nb)
