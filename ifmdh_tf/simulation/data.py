"""Data files: measured and simulated records in one CSV format (:ref:`data-files`).

One header row; columns named ``symbol_unit``; ``time_s`` strictly increasing.
Inputs ``f_s_Hz``, ``T_l_Nm``; outputs (any subset) ``n_e_rpm``, ``n_p_rpm``,
``n_m_rpm``, ``n_T_rpm``, ``p_MPa``, ``q_p_Lmin``, ``q_m_Lmin``, ``T_e_Nm``,
``T_sh_Nm``.  A simulation writes the same format, so simulation and
measurement compare column by column.  Other well-formed columns are kept and
ignored.  Lines before the header that start with ``#`` are comments (e.g.
``# recorded: 2026-03-02T06:00:00``, which ``ifmdh monitor`` orders records by);
:func:`leading_comments` returns them.  Files are parsed as text (pandas), never executed.

Examples
--------
>>> import pandas as pd
>>> from ifmdh_tf.simulation import data
>>> df = pd.DataFrame({"time_s": [0.0, 1.0], "f_s_Hz": [25.0, 30.0], "T_l_Nm": [50.0, 50.0]})
>>> t, f, T = data.input_arrays(df)
>>> f.tolist()
[25.0, 30.0]
"""

from __future__ import annotations

import csv
import re
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import DataError
from ..physics.model import CHANNELS

__all__ = [
    "INPUT_COLUMNS",
    "OUTPUT_COLUMNS",
    "read_csv",
    "leading_comments",
    "write_csv",
    "validate",
    "input_arrays",
    "output_columns",
]

INPUT_COLUMNS = ("f_s_Hz", "T_l_Nm")
OUTPUT_COLUMNS = tuple(CHANNELS)
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9]*(_[A-Za-z0-9]+)*_[A-Za-z0-9%]+$")


def validate(df: pd.DataFrame, *, need_time: bool = True, need_inputs: bool = False,
             where: str = "data") -> pd.DataFrame:  # fmt: skip
    """Check a record and return it with float columns.

    Raises
    ------
    DataError
        Naming the file/frame, the column and the first offending row.

    Examples
    --------
    >>> import pandas as pd
    >>> from ifmdh_tf.simulation import data
    >>> data.validate(pd.DataFrame({"time_s": [0, 1], "p_MPa": ["1.5", "2"]}))["p_MPa"].tolist()
    [1.5, 2.0]
    """
    if not isinstance(df, pd.DataFrame):
        raise DataError(f"{where}: expected a pandas DataFrame, got {type(df).__name__}")
    if df.shape[0] == 0:
        raise DataError(f"{where}: no data rows")
    cols = [str(c).strip() for c in df.columns]
    dup = sorted({c for c in cols if cols.count(c) > 1})
    if dup:
        raise DataError(f"{where}: column '{dup[0]}' appears twice")
    for c in cols:
        if not _NAME.match(c):
            raise DataError(
                f"{where}: column '{c}' is not named symbol_unit (e.g. time_s, n_T_rpm, p_MPa; "
                "the columns are listed in docs/files.md, 'Data files')"
            )
    df = df.copy()
    df.columns = cols
    for c in cols:
        raw = df[c]
        num = pd.to_numeric(raw, errors="coerce")
        bad = num.isna()
        if bad.any():
            i = int(np.flatnonzero(bad.to_numpy())[0])
            cell = raw.iloc[i]
            shown = "an empty cell" if pd.isna(cell) else repr(_plain(cell))
            raise DataError(f"{where}: column '{c}', data row {i + 1}: {shown} is not a number")
        vals = num.to_numpy(dtype=float)
        if not np.all(np.isfinite(vals)):
            i = int(np.flatnonzero(~np.isfinite(vals))[0])
            raise DataError(f"{where}: column '{c}', data row {i + 1}: value is not finite")
        df[c] = vals
    if need_time:
        if "time_s" not in df:
            raise DataError(f"{where}: missing column 'time_s'")
        t = df["time_s"].to_numpy()
        dt = np.diff(t)
        if np.any(dt <= 0):
            i = int(np.flatnonzero(dt <= 0)[0])
            raise DataError(
                f"{where}: 'time_s' must be strictly increasing (data row {i + 2}: "
                f"{float(t[i + 1])!r} after {float(t[i])!r})"
            )
    if need_inputs:
        for c in INPUT_COLUMNS:
            if c not in df:
                raise DataError(
                    f"{where}: missing input column '{c}' (inputs: time_s, f_s_Hz, T_l_Nm; "
                    "docs/files.md, 'Data files')"
                )
        f = df["f_s_Hz"].to_numpy()
        if np.any(f < 0):
            i = int(np.flatnonzero(f < 0)[0])
            raise DataError(
                f"{where}: column 'f_s_Hz', data row {i + 1}: supply frequency {float(f[i])!r} "
                "must be >= 0 (the drive turns one way; 0 Hz is standstill)"
            )
    return df


def _plain(cell):
    """A cell as a plain Python value (no ``np.float64(...)`` in messages)."""
    return cell.item() if isinstance(cell, np.generic) else cell


def leading_comments(path: str | Path) -> list[str]:
    """The comment lines before a data file's header, without their ``#`` (stripped).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from ifmdh_tf.simulation import data
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "rec.csv"
    >>> _ = path.write_text("# recorded: 2026-03-02T06:00\\ntime_s,p_MPa\\n0,1.5\\n")
    >>> data.leading_comments(path)
    ['recorded: 2026-03-02T06:00']
    """
    out = []
    with Path(path).open(newline="", encoding="utf-8") as fh:
        for line in fh:
            if not line.lstrip().startswith("#"):
                break
            out.append(line.strip()[1:].strip())
    return out


def read_csv(
    path: str | Path, *, need_time: bool = True, need_inputs: bool = False
) -> pd.DataFrame:
    """Read and validate a data file (comment lines starting with ``#`` before the header
    are skipped).

    Raises
    ------
    DataError
        If the file is missing, unreadable or malformed.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from ifmdh_tf.simulation import data
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "rec.csv"
    >>> _ = path.write_text("time_s,n_T_rpm\\n0,700\\n0.1,701\\n")
    >>> data.read_csv(path)["n_T_rpm"].tolist()
    [700.0, 701.0]
    >>> _ = path.write_text("# recorded: 2026-03-02T06:00\\ntime_s,n_T_rpm\\n0,700\\n")
    >>> data.read_csv(path)["n_T_rpm"].tolist()
    [700.0]
    """
    p = Path(path)
    if p.is_dir():
        raise DataError(f"data file '{p}' is a directory, not a file")
    if not p.is_file():
        raise DataError(f"data file '{p}' not found")
    try:
        skip = len(leading_comments(p))
        with p.open(newline="", encoding="utf-8") as fh:
            for _ in range(skip):
                fh.readline()
            header = next(csv.reader(fh), [])
        names = [h.strip() for h in header]
        dup = sorted({h for h in names if names.count(h) > 1})
        if dup:
            raise DataError(f"{p}: column '{dup[0]}' appears twice")
        df = pd.read_csv(p, comment=None, skipinitialspace=True, skiprows=skip)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError, OSError) as exc:
        msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise DataError(f"data file '{p}' cannot be parsed as CSV: {msg}") from None
    return validate(df, need_time=need_time, need_inputs=need_inputs, where=str(p))


def write_csv(df: pd.DataFrame, path: str | Path) -> Path:
    """Write a record in the data-file format (shortest repr that round-trips every float).

    Examples
    --------
    >>> import tempfile, pathlib, pandas as pd
    >>> from ifmdh_tf.simulation import data
    >>> p = data.write_csv(pd.DataFrame({"time_s": [0.0], "p_MPa": [12.5]}),
    ...     pathlib.Path(tempfile.mkdtemp()) / "x.csv")
    >>> p.read_text().splitlines()
    ['time_s,p_MPa', '0.0,12.5']
    """
    from ..support.fileio import atomic_path

    p = Path(path)
    with atomic_path(p) as tmp:
        df.to_csv(tmp, index=False)
    return p


def input_arrays(df: pd.DataFrame, where: str = "inputs"):
    """(time_s, f_s_Hz, T_l_Nm) arrays of a validated input record.

    Examples
    --------
    >>> import pandas as pd
    >>> from ifmdh_tf.simulation import data
    >>> t, f, T = data.input_arrays(pd.DataFrame({"time_s": [0.0, 1.0], "f_s_Hz": 30.0,
    ...     "T_l_Nm": 5.0}))
    >>> t.tolist(), T.tolist()
    ([0.0, 1.0], [5.0, 5.0])
    """
    df = validate(df, need_time=True, need_inputs=True, where=where)
    return (df["time_s"].to_numpy(float), df["f_s_Hz"].to_numpy(float),
            df["T_l_Nm"].to_numpy(float))  # fmt: skip


def output_columns(df: pd.DataFrame) -> list[str]:
    """The output channels present in a record, in the standard order.

    Examples
    --------
    >>> import pandas as pd
    >>> from ifmdh_tf.simulation import data
    >>> data.output_columns(pd.DataFrame(columns=["time_s", "p_MPa", "n_T_rpm"]))
    ['n_T_rpm', 'p_MPa']
    """
    return [c for c in OUTPUT_COLUMNS if c in df.columns]
