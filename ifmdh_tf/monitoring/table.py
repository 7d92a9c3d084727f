"""The trend table (``TREND.csv``): one row per record, written so that no finished record
is lost.

Columns: ``record``, ``index`` (0-based, in the run's order), ``recorded`` (ISO-8601 or
empty), ``verdict``, ``effects`` (the effect keys added, ``;``-separated: a per-channel
effect as ``NAME.CHANNEL``), then every recalibrated key and fitted effect parameter by its
dotted key (``pump.C_pp``, ``effects.coulomb_friction_motor.T_c``,
``effects.sensor_offset.p_MPa.offset``; SI, as in a parameter file) with ``KEY_stderr``
beside it, ``nrmse_before``, ``nrmse_after`` (means over the channels), ``notes`` (how many
notes the diagnosis made) and ``error`` (why a record failed; empty otherwise).  A key a
record does not estimate is empty in its row.

The file is rewritten after each finished record: into a temporary file next to it,
flushed to disk (``fsync``) and renamed onto it (:func:`ifmdh_tf.support.fileio.atomic_path`),
so at any moment the file is the complete table of a moment of the run - a killed run
loses only the records in progress.  Rewriting rather than appending also lets a key that
first appears in a later record become a column, and lets a resumed run with more records
re-number the rows.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import DataError
from ..physics.effects import CATALOGUE, effect_keys, split_key

__all__ = ["HEAD", "TAIL", "STDERR", "row_of", "failed_row", "key_columns", "order_keys",
           "to_frame", "write_table", "read_table", "effect_key"]  # fmt: skip

HEAD = ("record", "index", "recorded", "verdict", "effects")
TAIL = ("nrmse_before", "nrmse_after", "notes", "error")
STDERR = "_stderr"


def effect_key(entry: dict) -> str:
    """The effect key of a report's ``effects`` entry (``NAME`` or ``NAME.CHANNEL``)."""
    name = entry["effect"]
    spec = CATALOGUE.get(name)
    if spec is not None and spec.per:
        inst = entry["parameters"].get("channel", entry["parameters"].get("equation"))
        return f"{name}.{inst}"
    return name


def _mean(d: dict) -> float:
    vals = [float(v) for v in d.values() if v is not None and math.isfinite(float(v))]
    return float(np.mean(vals)) if vals else math.nan


def row_of(report, name: str) -> dict:
    """The trend-table row of a diagnosis report (without ``index`` and ``recorded``).

    The values and standard errors are the report's ``estimates`` (the joint fit of the
    story the record supports).  They are the same fits' numbers as the ``stderr`` beside the
    ``parameters`` of the report's ``effects`` and ``recalibrated`` objects, and cover the
    records whose verdict is ``consistent`` too (their ``recalibrated`` is empty); reading the
    standard errors from the JSON objects instead is a change of this function alone.
    """
    row: dict = {"record": name, "verdict": report.verdict,
                 "effects": ";".join(effect_key(e) for e in report.effects)}  # fmt: skip
    for k, (v, s) in report.estimates.items():
        row[k] = v
        row[k + STDERR] = s
    row.update(nrmse_before=_mean(report.nrmse_before), nrmse_after=_mean(report.nrmse_after),
               notes=len(report.notes), error="")  # fmt: skip
    return row


def failed_row(name: str, error: str) -> dict:
    """The row of a record that could not be diagnosed."""
    return {"record": name, "verdict": "", "effects": "", "nrmse_before": math.nan,
            "nrmse_after": math.nan, "notes": 0, "error": " ".join(str(error).split())}  # fmt: skip


def order_keys(keys, recalibrate=()) -> list:
    """Parameter keys in table order: the recalibrated keys as given, then effect
    parameters in catalogue order (then anything else, sorted)."""
    from ..diagnosis.stories import fitted_parameters

    rank = {k: i for i, k in enumerate(effect_keys())}
    recal = [k for k in recalibrate if k in keys]

    def pos(k):
        if not k.startswith("effects."):
            return (1, 0, 0, k)
        ek, _, pname = k[len("effects.") :].rpartition(".")
        if ek not in rank:
            return (2, 0, 0, k)
        names = fitted_parameters(ek)
        return (0, rank[ek], names.index(pname) if pname in names else len(names), k)

    return recal + sorted((k for k in keys if k not in recal), key=pos)


def key_columns(rows, recalibrate=()) -> list:
    """Every parameter key of ``rows`` (with its stderr column beside it), in table order."""
    keys = {c for r in rows for c in r
            if c not in HEAD and c not in TAIL and not c.endswith(STDERR)}  # fmt: skip
    keys |= set(recalibrate)
    out = []
    for k in order_keys(keys, recalibrate):
        out += [k, k + STDERR]
    return out


def to_frame(rows, recalibrate=()) -> pd.DataFrame:
    """The table of ``rows`` (dicts, in order; ``index`` and ``recorded`` set)."""
    cols = list(HEAD) + key_columns(rows, recalibrate) + list(TAIL)
    df = pd.DataFrame([{c: r.get(c, math.nan) for c in cols} for r in rows], columns=cols)
    for c in ("record", "recorded", "verdict", "effects", "error"):
        df[c] = df[c].fillna("").astype(str)
    df["index"] = df["index"].astype(int)
    df["notes"] = df["notes"].fillna(0).astype(int)
    return df


def write_table(df: pd.DataFrame, path) -> Path:
    """Write the table atomically and durably (temporary file, fsync, rename)."""
    from ..support.fileio import atomic_path

    p = Path(path)
    with atomic_path(p) as tmp:
        with open(tmp, "w", newline="", encoding="utf-8") as fh:
            df.to_csv(fh, index=False)
            fh.flush()
            os.fsync(fh.fileno())
    return p


def read_table(path, recalibrate=()) -> list:
    """The rows of an existing trend table (for a resumed run); ``[]`` when there is none.

    Raises
    ------
    DataError
        When the file is not a trend table, or was written with other recalibrated keys.
    """
    p = Path(path)
    if not p.is_file() or p.stat().st_size == 0:
        return []
    try:
        df = pd.read_csv(p, dtype={c: str for c in ("record", "recorded", "verdict", "effects",
                                                    "error")}, keep_default_na=False,
                         na_values=[""])  # fmt: skip
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as exc:
        raise DataError(f"'{p}' exists and is not a trend table: {exc}") from None
    cols = list(df.columns)
    if tuple(cols[: len(HEAD)]) != HEAD or tuple(cols[-len(TAIL) :]) != TAIL:
        raise DataError(f"'{p}' exists and is not a trend table (columns {', '.join(HEAD)}, "
                        f"..., {', '.join(TAIL)}); give another --out")  # fmt: skip
    keys = [c for c in cols[len(HEAD) : -len(TAIL)] if not c.endswith(STDERR)]
    old = [k for k in keys if not k.startswith("effects.")]
    if sorted(old) != sorted(recalibrate):
        raise DataError(f"'{p}' was written with --recalibrate {','.join(old) or '(none)'}; "
                        "resume with the same keys or give another --out")  # fmt: skip
    rows = []
    for rec in df.to_dict("records"):
        for c in ("record", "recorded", "verdict", "effects", "error"):
            v = rec[c]
            rec[c] = "" if v is None or (isinstance(v, float) and math.isnan(v)) else str(v)
        rows.append({k: v for k, v in rec.items()
                     if not (isinstance(v, float) and math.isnan(v)) or k in TAIL})  # fmt: skip
    return rows


def effects_of(row: dict) -> list:
    """The effect keys of a row."""
    return [e for e in str(row.get("effects", "") or "").split(";") if e]


def effect_names(row: dict) -> list:
    """The catalogue names of a row's effects."""
    return [split_key(e)[0] for e in effects_of(row)]
