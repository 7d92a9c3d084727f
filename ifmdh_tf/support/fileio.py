"""Checked, atomic output files.

Every file the toolbox writes goes through :func:`atomic_path`: the data are
written to a temporary file in the target's directory and renamed onto the
target only when writing succeeded, so a failed run leaves no half-written file
(and an older file of that name intact).  :func:`check_output` tests a path
before any work is done (the command line calls it for every output option):
a missing folder, a directory, a folder without write permission or a path that
is one of the inputs is a :class:`~ifmdh_tf.errors.DataError` naming the path.

Examples
--------
>>> import pathlib, tempfile
>>> from ifmdh_tf.support import fileio
>>> d = pathlib.Path(tempfile.mkdtemp())
>>> with fileio.atomic_path(d / "x.txt") as tmp:
...     _ = tmp.write_text("hello")
>>> (d / "x.txt").read_text(), sorted(p.name for p in d.iterdir())
('hello', ['x.txt'])
>>> fileio.check_output(d / "missing" / "y.csv")
Traceback (most recent call last):
...
ifmdh_tf.errors.DataError: output file '...y.csv': folder '...missing' does not exist
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

from ..errors import DataError

__all__ = ["check_output", "check_output_dir", "atomic_path", "write_text", "save_figure"]


def _same(a: Path, b: Path) -> bool:
    try:
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def check_output(path, *, inputs: Iterable = (), what: str = "output file") -> Path:
    """Check that ``path`` can be written as a file, before any work is done.

    Parameters
    ----------
    path : str or Path
        The file to be written.
    inputs : iterable of str or Path
        Files the same run reads (the output must not be one of them).
    what : str
        What the file is, for the message (e.g. ``"--json"``).

    Returns
    -------
    Path

    Raises
    ------
    DataError
        When the folder does not exist or is not writable, the path is a directory,
        or the path is one of ``inputs``.
    """
    p = Path(path)
    if str(path) == "" or p.name in ("", ".", ".."):
        raise DataError(f"{what} '{path}' is not a file name")
    if p.is_dir():
        raise DataError(f"{what} '{p}' is a directory, not a file")
    folder = p.parent if str(p.parent) else Path(".")
    if not folder.exists():
        raise DataError(f"{what} '{p}': folder '{folder}' does not exist")
    if not folder.is_dir():
        raise DataError(f"{what} '{p}': '{folder}' is not a directory")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise DataError(f"{what} '{p}': folder '{folder}' is not writable")
    if p.exists() and not os.access(p, os.W_OK):
        raise DataError(f"{what} '{p}' exists and is not writable")
    for src in inputs:
        if src is not None and (_same(p, Path(src)) or p.resolve() == Path(src).resolve()):
            raise DataError(f"{what} '{p}' is the same file as the input '{src}'")
    return p


def check_output_dir(path, *, what: str = "output directory") -> Path:
    """Check that ``path`` is (or can be created as) a writable directory.

    Raises
    ------
    DataError
        When ``path`` is a file, or its nearest existing parent is not a writable
        directory.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from ifmdh_tf.support import fileio
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "a.txt"
    >>> _ = f.write_text("x")
    >>> fileio.check_output_dir(f)
    Traceback (most recent call last):
    ...
    ifmdh_tf.errors.DataError: output directory '...a.txt' exists and is not a directory
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise DataError(f"{what} '{p}' exists and is not a directory")
    probe = p
    while not probe.exists():
        probe = probe.parent
    if not probe.is_dir():
        raise DataError(f"{what} '{p}': '{probe}' is a file, not a directory")
    if not os.access(probe, os.W_OK | os.X_OK):
        raise DataError(f"{what} '{p}': '{probe}' is not writable")
    return p


@contextlib.contextmanager
def atomic_path(path) -> Iterator[Path]:
    """A temporary path next to ``path``; renamed onto ``path`` when the block succeeds.

    The temporary file keeps the target's suffix (writers that choose a format by the
    suffix still work) and is removed when the block raises.
    """
    p = Path(path)
    folder = p.parent if str(p.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=f".tmp{p.suffix}", dir=folder)
    except OSError as exc:
        raise DataError(f"cannot write '{p}': {exc.strerror or exc}") from None
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        mode = 0o666 & ~_umask()
        os.chmod(tmp_path, mode)
        os.replace(tmp_path, p)
    except BaseException:
        with contextlib.suppress(OSError):
            tmp_path.unlink()
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from ifmdh_tf.support import fileio
    >>> p = fileio.write_text(pathlib.Path(tempfile.mkdtemp()) / "r.json", "{}")
    >>> p.read_text()
    '{}'
    """
    p = Path(path)
    with atomic_path(p) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return p


def save_figure(fig, path, **kwargs) -> Path:
    """Save a matplotlib figure to ``path`` atomically (format from the suffix)."""
    p = Path(path)
    fmt = kwargs.pop("format", None) or (p.suffix[1:] or None)
    with atomic_path(p) as tmp:
        fig.savefig(tmp, format=fmt, **kwargs)
    return p
