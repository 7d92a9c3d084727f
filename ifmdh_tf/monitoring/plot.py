"""The monitoring figure: parameters against the record index, effects as presence bands."""

from __future__ import annotations

import numpy as np

from .table import STDERR, effects_of

__all__ = ["plot_monitor"]


def _short(key: str) -> str:
    return key[len("effects.") :] if key.startswith("effects.") else key


def _parameter_panel(ax, res, key, n):
    ok = res.table[res.table["error"] == ""]
    x = ok["index"].to_numpy(float)
    y = ok[key].to_numpy(float)
    s = ok[key + STDERR].to_numpy(float)
    keep = np.isfinite(y)
    ax.errorbar(x[keep], y[keep], yerr=np.where(np.isfinite(s[keep]), s[keep], 0.0), fmt="o",
                ms=3.5, capsize=2, lw=1, label="estimate ± stderr")  # fmt: skip
    t = res.trends.get(key, {})
    if t.get("slope_per_record") is not None:
        xs = np.array([x[keep].min(), n - 1.0])
        y_last = t["last"]
        line = y_last + t["slope_per_record"] * (xs - (n - 1.0))
        style = "-" if t["significant"] else ":"
        what = "trend" if t["significant"] else "trend (not significant)"
        ax.plot(xs, line, style, color="C3", lw=1.2, label=what)
    for c in res.changes:
        if c["what"] == f"{key} shifts":
            ax.axvline(c["index"] - 0.5, color="C1", lw=1.5, ls="--")
            ax.annotate("shift", (c["index"] - 0.5, 1.0), xycoords=("data", "axes fraction"),
                        fontsize="x-small", color="C1", ha="left", va="top")  # fmt: skip
    ax.set_ylabel(_short(key), fontsize="small")
    ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4))
    ax.legend(fontsize="x-small", loc="best")


def _effects_panel(ax, res):
    rows = res.table.to_dict("records")
    names = sorted({e for r in rows for e in effects_of(r)})
    for j, e in enumerate(names):
        spans = [(r["index"] - 0.45, 0.9) for r in rows if e in effects_of(r)]
        ax.broken_barh(spans, (j - 0.35, 0.7), color=f"C{j % 10}", alpha=0.8)
    bad = [r["index"] for r in rows if r["error"]]
    if bad:
        ax.plot(bad, [-0.9] * len(bad), "x", color="k", label="failed record")
        ax.legend(fontsize="x-small", loc="upper left")
    for c in res.changes:
        if c["what"].endswith((" appears", " disappears")):
            ax.axvline(c["index"] - 0.5, color="k", lw=1, ls="--")
            ax.annotate(f" {c['what'].rpartition(' ')[2]} at {c['index']}", (c["index"] - 0.5,
                        -1.2), fontsize="x-small", ha="left", va="bottom")  # fmt: skip
    ax.set_yticks(range(len(names)), names or [], fontsize="x-small")
    ax.set_ylim(-1.4, max(len(names), 1) - 0.4)
    ax.set_ylabel("effects", fontsize="small")
    ax.set_xlabel("record index" + (" (by recorded time)" if res.order == "recorded" else ""))


def plot_monitor(res, *, ax=None):
    """The figure of :meth:`ifmdh_tf.monitoring.result.MonitorResult.plot`; returns the Figure."""
    from ..support.plotting import new_figure

    keys = res.keys
    n = len(res.table)
    fig, axes = new_figure(len(keys) + 1, 1, ax=ax, sharex=True,
                           figsize=(7.5, 1.9 * len(keys) + 1.8))  # fmt: skip
    axes = axes[:, 0]
    for a, k in zip(axes, keys, strict=False):
        _parameter_panel(a, res, k, n)
        for c in res.changes:
            if c["what"].endswith((" appears", " disappears")):
                a.axvline(c["index"] - 0.5, color="k", lw=0.8, ls=":")
    _effects_panel(axes[-1], res)
    axes[-1].set_xlim(-0.7, max(n - 1, 0) + 0.7)
    fig.suptitle(f"monitoring: {n} records, {len(res.changes)} change(s)", fontsize="medium")
    return fig
