"""Data files: measured and simulated records in one CSV format (:ref:`data-files`).

One header row; columns named ``symbol_unit``; ``time_s`` strictly increasing.
Inputs ``f_s_Hz``, ``T_l_Nm``; outputs (any subset) ``n_e_rpm``, ``n_p_rpm``,
``n_m_rpm``, ``n_T_rpm``, ``p_MPa``, ``q_p_Lmin``, ``q_m_Lmin``, ``T_e_Nm``,
``T_sh_Nm``.  A simulation writes the same format, so simulation and
measurement compare column by column.  A column may carry another unit of its quantity
(pressure ``MPa``, ``bar``, ``kPa``, ``Pa``, ``psi``; speed ``rpm``, ``rad_s``; flow
``Lmin``, ``m3_s``; torque ``Nm``): it is converted on reading, so every consumer sees the
canonical columns.  Other well-formed columns are kept and ignored (a warning each when a
file is read).  Lines before the header that start with ``#`` are comments (e.g.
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
from . import units

__all__ = [
    "INPUT_COLUMNS",
    "OUTPUT_COLUMNS",
    "read_csv",
    "leading_comments",
    "write_csv",
    "validate",
    "warn_ignored",
    "resample",
    "input_arrays",
    "output_columns",
]

INPUT_COLUMNS = ("f_s_Hz", "T_l_Nm")
OUTPUT_COLUMNS = tuple(CHANNELS)
#: bad cells named in one error message (the rest are counted)
MAX_SHOWN = 10
_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9]*(_[A-Za-z0-9]+)*_[A-Za-z0-9%]+$")


def validate(df: pd.DataFrame, *, need_time: bool = True, need_inputs: bool = False,
             where: str = "data") -> pd.DataFrame:  # fmt: skip
    """Check a record and return it with float columns.

    A column in another unit of its quantity (``p_bar``, ``n_T_rad_s``, ``q_p_m3_s``; the
    table in :mod:`ifmdh_tf.simulation.units`) is converted to the canonical one and renamed
    (``p_MPa``); ``df.attrs["columns"]`` then says ``{"used": [...], "converted":
    {original: canonical}, "ignored": [...]}`` (ignored: a well-formed name whose symbol or
    unit is not known; kept, but no consumer reads it).

    Raises
    ------
    DataError
        Naming the file/frame and what is wrong: every bad cell (column and data row; the
        first ten, then a count), a unit of another quantity (``p_rpm``, with the units it
        may have), two columns of one quantity, a time axis that does not increase.

    Examples
    --------
    >>> import pandas as pd
    >>> from ifmdh_tf.simulation import data
    >>> data.validate(pd.DataFrame({"time_s": [0, 1], "p_MPa": ["1.5", "2"]}))["p_MPa"].tolist()
    [1.5, 2.0]
    >>> df = data.validate(pd.DataFrame({"time_s": [0, 1], "p_bar": [15.0, 20.0]}))
    >>> df["p_MPa"].tolist(), df.attrs["columns"]["converted"]
    ([1.5, 2.0], {'p_bar': 'p_MPa'})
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
    bad = []
    for c in cols:
        raw = df[c]
        num = pd.to_numeric(raw, errors="coerce")
        vals = num.to_numpy(dtype=float)
        for j in np.flatnonzero(~np.isfinite(vals)):
            i = int(j)
            cell = raw.iloc[i]
            if pd.isna(cell):
                what = "an empty cell is not a number"
            elif pd.isna(num.iloc[i]):
                what = f"{_plain(cell)!r} is not a number"
            else:
                what = "value is not finite"
            bad.append((i, c, what))
        df[c] = vals
    if bad:
        bad.sort()
        shown = "; ".join(f"column '{c}', data row {i + 1}: {w}" for i, c, w in bad[:MAX_SHOWN])
        more = f" (and {len(bad) - MAX_SHOWN} more bad cells)" if len(bad) > MAX_SHOWN else ""
        raise DataError(f"{where}: {shown}{more}")
    df = _convert(df, where)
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


def _convert(df: pd.DataFrame, where: str) -> pd.DataFrame:
    """Columns in another unit of their quantity converted to the canonical one (renamed);
    what was used, converted and ignored in ``df.attrs["columns"]``."""
    prior = df.attrs.get("columns")
    used, converted, ignored = [], dict(prior["converted"]) if prior else {}, []
    renames: dict[str, str] = {}
    seen: dict[str, str] = {}
    for c in df.columns:
        parsed = units.parse(c)
        if parsed is None or not units.check_unit(c, *parsed):
            ignored.append(c)
            continue
        name = units.canonical(parsed[0])
        if name in seen:
            raise DataError(f"{where}: columns '{seen[name]}' and '{c}' are the same quantity "
                            f"('{name}'); keep one")  # fmt: skip
        seen[name] = c
        if name != c:
            df[c] = df[c].to_numpy(float) * units.factor(*parsed)
            renames[c] = name
            converted[c] = name
        used.append(name)
    if renames:
        df = df.rename(columns=renames)
    df.attrs["columns"] = {"used": used, "converted": converted, "ignored": ignored}
    return df


def warn_ignored(df: pd.DataFrame, where: str) -> None:
    """One :class:`~ifmdh_tf.errors.IfmdhWarning` per ignored column of a validated record
    (once per record: a record already warned about is not warned about again)."""
    import warnings

    from ..errors import IfmdhWarning

    if df.attrs.get("warned"):
        return
    df.attrs["warned"] = True
    for c in df.attrs.get("columns", {}).get("ignored", []):
        msg = (f"{where}: column '{c}' is ignored (not a known symbol with one of its units; "
               "docs/files.md, 'Data files')")  # fmt: skip
        warnings.warn(msg, IfmdhWarning, stacklevel=3)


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
    df = validate(df, need_time=need_time, need_inputs=need_inputs, where=str(p))
    warn_ignored(df, str(p))
    return df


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


def resample(
    df: pd.DataFrame, sample_rate: float, *, where: str = "record"
) -> tuple[pd.DataFrame, list]:
    """A validated record put on a uniform grid of ``rate`` Hz by linear interpolation.

    The grid starts at the first sample and ends at or before the last; every column is
    interpolated linearly between its neighbouring samples (no filtering: a rate well
    below the record's own aliases what lies above half of it).  Gaps - spacings longer
    than two samples of the new grid - are bridged by the same straight line and named.

    Parameters
    ----------
    df : DataFrame
        A validated record (``time_s`` strictly increasing).
    sample_rate : float
        Sample rate of the grid [Hz], > 0.

    Returns
    -------
    (DataFrame, list of str)
        The resampled record and notes (the resampling, and each gap bridged: the first
        ten, then a count).

    Raises
    ------
    DataError
        For a rate that is not a positive finite number, or a grid of fewer than 2 samples.

    Examples
    --------
    >>> import pandas as pd
    >>> from ifmdh_tf.simulation import data
    >>> df = data.validate(pd.DataFrame({"time_s": [0.0, 0.09, 0.2, 0.6],
    ...                                  "p_MPa": [1.0, 1.9, 3.0, 7.0]}))
    >>> out, notes = data.resample(df, 10.0)
    >>> out["time_s"].round(6).tolist(), out["p_MPa"].round(6).tolist()
    ([0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6], [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0])
    >>> notes[1]
    'record: a gap of 0.4 s from t = 0.2 s to 0.6 s, bridged by a straight line'
    """
    try:
        rate = float(sample_rate)
    except (TypeError, ValueError):
        raise DataError(
            f"{where}: resample rate must be a number [Hz], got {sample_rate!r}"
        ) from None
    if not (np.isfinite(rate) and rate > 0):
        raise DataError(f"{where}: resample rate must be a positive, finite rate [Hz], "
                        f"got {rate!r}")  # fmt: skip
    t = df["time_s"].to_numpy(float)
    n = int(np.floor((t[-1] - t[0]) * rate * (1 + 1e-12))) + 1
    if n < 2:
        raise DataError(f"{where}: {rate:g} Hz gives fewer than 2 samples over "
                        f"{t[-1] - t[0]:g} s")  # fmt: skip
    grid = t[0] + np.arange(n) / rate
    out = pd.DataFrame({c: (grid if c == "time_s" else np.interp(grid, t, df[c].to_numpy(float)))
                        for c in df.columns})  # fmt: skip
    out.attrs = dict(df.attrs)
    dt = np.diff(t)
    gaps = np.flatnonzero(dt > 2.0 / rate)
    notes = [f"{where}: resampled to {rate:g} Hz by linear interpolation ({len(t)} samples -> "
             f"{n})"]  # fmt: skip
    notes += [f"{where}: a gap of {dt[i]:.6g} s from t = {t[i]:.6g} s to {t[i + 1]:.6g} s, "
              "bridged by a straight line" for i in gaps[:MAX_SHOWN]]  # fmt: skip
    if gaps.size > MAX_SHOWN:
        notes.append(f"{where}: and {gaps.size - MAX_SHOWN} more gaps")
    return out, notes
