"""The records of a monitoring run: found, ordered, read and checked.

``RECORDS`` are files, folders (every ``*.csv`` in them) or glob patterns.  They are
ordered by the time of a first-line comment ``# recorded: ISO-8601`` when every record
has one (order ``"recorded"``), else by natural file-name order, ``day2`` before
``day10`` (order ``"name"``).  A record given as a DataFrame is named by its
``attrs["record"]`` (default ``record0``, ``record1``, ... by position) and timed by its
``attrs["recorded"]``.

A record that cannot be read becomes a :class:`Record` with its ``error`` (it is a
failed row of the trend table, not a reason to stop); records that differ in their
output channels are refused (:class:`~ifmdh_tf.errors.DataError`): a trend across
records that measure different things compares different fits.

Examples
--------
>>> from ifmdh_tf.monitoring.records import natural_key
>>> sorted(["day10.csv", "day2.csv", "day1.csv"], key=natural_key)
['day1.csv', 'day2.csv', 'day10.csv']
"""

from __future__ import annotations

import datetime as _dt
import glob
import re
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from ..errors import DataError, IfmdhError
from ..simulation import data

__all__ = ["Record", "natural_key", "expand", "recorded_time", "load_records", "order_records",
           "check_channels"]  # fmt: skip

_GLOB = re.compile(r"[*?\[]")


@dataclass
class Record:
    """One record of the sequence.

    Attributes
    ----------
    name : str
        The path as found (or the DataFrame's name).
    recorded : datetime or None
        The time of its ``# recorded:`` comment.
    frame : DataFrame or None
        The validated record (None when it could not be read).
    error : str
        Why it could not be read ("" when it could).
    """

    name: str
    recorded: _dt.datetime | None = None
    frame: pd.DataFrame | None = None
    error: str = ""

    @property
    def channels(self) -> tuple:
        return () if self.frame is None else tuple(data.output_columns(self.frame))


def natural_key(name: str) -> tuple:
    """Sort key of a file name in natural order: digit runs compare as numbers."""
    base = Path(str(name)).name
    parts = re.split(r"(\d+)", base)
    return tuple((0, int(p), "") if p.isdigit() else (1, 0, p.lower()) for p in parts if p), str(
        name
    )


def expand(sources, exclude=()) -> list:
    """Paths and DataFrames of ``sources`` (files, folders, globs, DataFrames), each once.

    A folder stands for its ``*.csv`` files, a glob for its matches; a path that matches
    nothing stays (it becomes a failed record: "not found").  Files in ``exclude`` (the
    run's own outputs) are left out of folders and globs.  No record at all is a
    :class:`~ifmdh_tf.errors.DataError`.
    """
    if isinstance(sources, (str, Path, pd.DataFrame)):
        sources = [sources]
    out: list = []
    seen: set = {str(Path(e).resolve()) for e in exclude if e is not None}
    for s in sources:
        if isinstance(s, pd.DataFrame):
            out.append(s)
            continue
        if not isinstance(s, (str, Path)):
            raise DataError(f"a record is a path or a DataFrame, got {type(s).__name__}")
        p = Path(s)
        if p.is_dir():
            found = sorted(str(q) for q in p.glob("*.csv") if q.is_file())
        elif _GLOB.search(str(s)):
            found = sorted(q for q in glob.glob(str(s)) if Path(q).is_file())
        else:
            found = [str(s)]
        for q in found:
            key = str(Path(q).resolve())
            if key not in seen:
                seen.add(key)
                out.append(q)
    if not out:
        shown = ", ".join(str(s) for s in sources if not isinstance(s, pd.DataFrame)) or "none"
        raise DataError(f"no record matches {shown} (give files, folders of .csv files or globs)")
    return out


def _parse_time(text, where: str) -> _dt.datetime:
    if isinstance(text, _dt.datetime):
        return text
    try:
        return _dt.datetime.fromisoformat(str(text).strip())
    except ValueError:
        raise DataError(f"{where}: 'recorded: {text}' is not an ISO-8601 time "
                        "(e.g. 2026-03-02T06:00:00)") from None  # fmt: skip


def recorded_time(path) -> _dt.datetime | None:
    """The time of a file's first-line comment ``# recorded: ISO-8601`` (None without one).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from ifmdh_tf.monitoring.records import recorded_time
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "day1.csv"
    >>> _ = p.write_text("# recorded: 2026-03-02T06:00:00\\ntime_s,p_MPa\\n0,1\\n")
    >>> recorded_time(p).isoformat()
    '2026-03-02T06:00:00'
    """
    lines = data.leading_comments(path)
    if not lines:
        return None
    key, sep, value = lines[0].partition(":")
    if not sep or key.strip().lower() != "recorded":
        return None
    return _parse_time(value, str(path))


def _read(src, i: int) -> Record:
    if isinstance(src, pd.DataFrame):
        name = str(src.attrs.get("record", f"record{i}"))
        when = src.attrs.get("recorded")
        rec = Record(name, _parse_time(when, name) if when is not None else None)
        try:
            rec.frame = data.validate(src, need_time=True, need_inputs=True, where=name)
        except IfmdhError as exc:
            rec.error = " ".join(str(exc).split())
        return rec
    rec = Record(str(src))
    try:
        if Path(src).is_file():
            rec.recorded = recorded_time(src)
        rec.frame = data.read_csv(src, need_inputs=True)
    except IfmdhError as exc:
        rec.error = " ".join(str(exc).split())
    except (OSError, UnicodeDecodeError) as exc:
        rec.error = f"data file '{src}' cannot be read: {exc}"
    return rec


def order_records(records: list) -> tuple[list, str]:
    """``records`` in order and the order used (``"recorded"`` or ``"name"``)."""
    if records and all(r.recorded is not None for r in records):
        aware = {r.recorded.utcoffset() is not None for r in records}
        if len(aware) > 1:
            raise DataError("the records' 'recorded:' times mix times with and without a UTC "
                            "offset; give all or none an offset")  # fmt: skip
        return sorted(records, key=lambda r: (r.recorded, natural_key(r.name))), "recorded"
    return sorted(records, key=lambda r: natural_key(r.name)), "name"


def check_channels(records: list) -> tuple:
    """The output channels every readable record has; records that differ are refused."""
    first = None
    for r in records:
        if r.frame is None:
            continue
        if first is None:
            first = r
        elif r.channels != first.channels:
            raise DataError(
                f"records differ in their channels: '{first.name}' has "
                f"{', '.join(first.channels) or 'none'}, '{r.name}' has "
                f"{', '.join(r.channels) or 'none'}; monitor records of one kind"
            )
    return first.channels if first is not None else ()


def load_records(sources, exclude=()) -> tuple[list, str]:
    """Found, read, ordered and checked records: ``(records, order)``."""
    found = expand(sources, exclude)
    names = [str(s.attrs.get("record", f"record{i}")) if isinstance(s, pd.DataFrame) else str(s)
             for i, s in enumerate(found)]  # fmt: skip
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise DataError(f"two records are named '{sorted(dup)[0]}'")
    records = [_read(s, i) for i, s in enumerate(found)]
    records, order = order_records(records)
    check_channels(records)
    return records, order
