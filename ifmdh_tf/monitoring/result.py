"""The result of a monitoring run: the trend table, its trends and changes, the figure."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from .table import HEAD, STDERR, TAIL, effects_of
from .trend import presence_changes, shifts, trend

__all__ = ["MonitorResult", "summarise", "parameter_keys"]


def parameter_keys(table: pd.DataFrame) -> list:
    """The parameter columns of a trend table (without their ``_stderr`` partners)."""
    return [c for c in table.columns
            if c not in HEAD and c not in TAIL and not c.endswith(STDERR)]  # fmt: skip


def _series(ok: pd.DataFrame, key: str):
    v = ok[key].to_numpy(float)
    s = ok[key + STDERR].to_numpy(float)
    keep = np.isfinite(v)
    return ok["index"].to_numpy(float)[keep], v[keep], s[keep], ok["record"].to_numpy()[keep]


def _plain(x):
    return None if x is None or not math.isfinite(float(x)) else float(x)


def _wmean(v, s):
    ok = np.isfinite(v) & np.isfinite(s) & (s > 0)
    if ok.any():
        return float(np.sum(v[ok] / s[ok] ** 2) / np.sum(1 / s[ok] ** 2))
    return float(np.mean(v)) if v.size else None


def _effect_changes(ok: pd.DataFrame, keys: list) -> list:
    """Where an effect appears or disappears for good (at least two records)."""
    present = [effects_of(r) for r in ok.to_dict("records")]
    seen = sorted({e for p in present for e in p},
                  key=lambda e: min(i for i, p in enumerate(present) if e in p))  # fmt: skip
    out = []
    idx, names = ok["index"].to_numpy(int), ok["record"].to_numpy()
    for e in seen:
        main = next((k for k in keys if k.startswith(f"effects.{e}.")), None)
        flags = [e in p for p in present]
        changes = presence_changes(flags)
        bounds = [pos for pos, _ in changes] + [len(flags)]
        for (pos, how), end in zip(changes, bounds[1:], strict=True):
            value = None
            if main is not None:
                part = ok.iloc[pos:end] if how == "appears" else ok.iloc[:pos]
                part = part[part[main].notna()]
                value = _wmean(part[main].to_numpy(float), part[main + STDERR].to_numpy(float))
            out.append({"index": int(idx[pos]), "record": str(names[pos]),
                        "what": f"{e} {how}", "before": value if how == "disappears" else None,
                        "after": value if how == "appears" else None})  # fmt: skip
    return out


def summarise(table: pd.DataFrame) -> dict:
    """``trends``, ``changes`` and ``failed`` of a trend table (the SUMMARY.json parts)."""
    ok = table[table["error"] == ""]
    keys = parameter_keys(table)
    last = float(len(table) - 1)
    trends = {}
    changes = _effect_changes(ok, keys)
    for k in keys:
        x, y, s, names = _series(ok, k)
        t = trend(x, y, s, last=last)
        trends[k] = {"slope_per_record": t["slope_per_record"], "stderr": t["stderr"],
                     "significant": t["significant"], "last": t["last"]}  # fmt: skip
        pos = {float(i): n for i, n in zip(x, names, strict=True)}
        for at, before, after in shifts(x, y, s):
            changes.append({"index": int(at), "record": str(pos[float(at)]),
                            "what": f"{k} shifts", "before": before, "after": after})  # fmt: skip
    changes.sort(key=lambda c: (c["index"], c["what"]))
    failed = [{"record": r["record"], "error": r["error"]}
              for r in table.to_dict("records") if r["error"]]  # fmt: skip
    return {"trends": trends, "changes": changes, "failed": failed}


class MonitorResult:
    """Result of :func:`ifmdh_tf.monitor`.

    Attributes
    ----------
    table : DataFrame
        The trend table, one row per record in order (the ``TREND.csv`` columns).
    order : str
        ``"recorded"`` (by the records' ``# recorded:`` times) or ``"name"``.
    trends : dict
        Per parameter key: ``slope_per_record`` (SI unit of the key per record),
        ``stderr``, ``significant``, ``last`` (the trend's value at the last record).
    changes : list of dict
        ``index``, ``record``, ``what`` (``"NAME appears"``, ``"NAME disappears"``,
        ``"KEY shifts"``), ``before``, ``after`` (the value on each side, None where the
        effect is absent).
    failed : list of dict
        ``record``, ``error`` of each record that could not be diagnosed.
    recalibrate : tuple of str
    engine : str
        Where the records ran (``"embedded"``, ``"processes (N)"``, ``"dask (ADDRESS)"``).
    figures : dict
        Record name -> path of its diagnosis figure (when figures were asked for).
    """

    def __init__(self, table: pd.DataFrame, *, order: str, recalibrate=(), engine: str = "",
                 figures=None):  # fmt: skip
        self.table = table
        self.order = order
        self.recalibrate = tuple(recalibrate)
        self.engine = engine
        self.figures = dict(figures or {})
        summary = summarise(table)
        self.trends = summary["trends"]
        self.changes = summary["changes"]
        self.failed = summary["failed"]

    @property
    def keys(self) -> list:
        """The parameter keys of the table, in column order."""
        return parameter_keys(self.table)

    def to_dict(self) -> dict:
        """The ``SUMMARY.json`` object: ``records``, ``order``, ``trends``, ``changes``,
        ``failed``."""
        trends = {k: {f: (_plain(v) if f != "significant" else bool(v)) for f, v in t.items()}
                  for k, t in self.trends.items()}  # fmt: skip
        changes = [{**c, "before": _plain(c["before"]), "after": _plain(c["after"])}
                   for c in self.changes]  # fmt: skip
        return {"records": int(len(self.table)), "order": self.order, "trends": trends,
                "changes": changes, "failed": [dict(f) for f in self.failed]}  # fmt: skip

    def plot(self, *, ax=None):
        """Each parameter against the record index with its standard error, the trend and
        the changes marked; the effects as presence bands below.  Returns the Figure.

        ``ax``: as many Axes as the figure has panels (one per parameter, one for the
        effects), or None for a new figure.
        """
        from .plot import plot_monitor

        return plot_monitor(self, ax=ax)

    def __repr__(self):
        n_ok = len(self.table) - len(self.failed)
        lines = [f"<MonitorResult: {len(self.table)} records ({n_ok} diagnosed, "
                 f"{len(self.failed)} failed), order={self.order!r}, "
                 f"engine={self.engine!r}"]  # fmt: skip
        for k, t in self.trends.items():
            if t["slope_per_record"] is None:
                lines.append(f"  {k}: too few records for a trend")
                continue
            mark = " (significant)" if t["significant"] else ""
            lines.append(f"  {k}: {t['slope_per_record']:+.4g} ± {t['stderr']:.2g} per record"
                         f"{mark}, {t['last']:.4g} at the last record")  # fmt: skip
        for c in self.changes:
            lines.append(f"  change at {c['index']} ({c['record']}): {c['what']}")
        for f in self.failed:
            lines.append(f"  failed: {f['record']}: {f['error']}")
        return "\n".join(lines) + ">"
