"""The report of ``ifmdh reproduce``: sections of figures, tables and numbers, as HTML.

A :class:`Section` collects what one part of the reproduction shows; a section
function writes into it through a :class:`Context` and signals a reproduction that
does not hold with :class:`CheckFailed`.  :class:`ReproduceReport` is one run;
:func:`write_html` renders it as one page.  The sections themselves are
:mod:`ifmdh_tf.paper.sections`; running them is :mod:`ifmdh_tf.paper.reproduce`.
"""

from __future__ import annotations

import datetime as _dt
import html
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import IfmdhError
from ..support.fileio import save_figure, write_text

__all__ = ["FIG_DIR", "Section", "Context", "CheckFailed", "ReproduceReport", "write_html"]

FIG_DIR = "figures"
_DPI = 110


@dataclass
class Section:
    """One section of the report: what it shows and whether it ran.

    Attributes
    ----------
    key, title : str
    paper : str
        The part of the paper the section reproduces.
    figures : list of (str, str)
        (file name under ``figures/``, caption).
    tables : list of (str, DataFrame)
        (caption, table).
    notes : list of str
        Paragraphs of explanation (plain text).
    numbers : dict
        Key results (JSON-ready floats, strings, booleans).
    ok : bool
    error : str or None
        One-line error message when the section failed.
    detail : str or None
        Traceback when the failure was not an ``IfmdhError`` (a bug).
    seconds : float

    Examples
    --------
    >>> from ifmdh_tf.paper.report import Section
    >>> s = Section("demo", "A demo section", "Table 2")
    >>> s.to_dict()["ok"], s.to_dict()["figures"]
    (True, [])
    """

    key: str
    title: str
    paper: str = ""
    figures: list = field(default_factory=list)
    tables: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    numbers: dict = field(default_factory=dict)
    ok: bool = True
    error: str | None = None
    detail: str | None = None
    seconds: float = 0.0

    def to_dict(self) -> dict:
        return {
            "key": self.key, "title": self.title, "paper": self.paper, "ok": self.ok,
            "error": self.error, "seconds": round(self.seconds, 3),
            "figures": [f"{FIG_DIR}/{name}" for name, _ in self.figures],
            "numbers": jsonable(self.numbers),
        }  # fmt: skip


def jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


class Context:
    """What a section function writes into: figures, tables, notes, numbers."""

    def __init__(self, section: Section, fig_dir: Path):
        self.section = section
        self.fig_dir = fig_dir

    def figure(self, fig, name: str, caption: str) -> None:
        fname = f"{self.section.key}_{name}.png"
        save_figure(fig, self.fig_dir / fname, dpi=_DPI)
        self.section.figures.append((fname, caption))

    def table(self, df: pd.DataFrame, caption: str) -> None:
        self.section.tables.append((caption, df))

    def note(self, text: str) -> None:
        self.section.notes.append(" ".join(text.split()))

    def number(self, key: str, value) -> None:
        self.section.numbers[key] = value


class CheckFailed(IfmdhError):
    """A reproduction check did not hold (reported in the section)."""


class ReproduceReport:
    """The sections of one ``reproduce`` run and where they were written.

    Attributes
    ----------
    out_dir : Path
    sections : list of Section
    seconds : float
        Wall time of the run.

    Examples
    --------
    >>> import tempfile
    >>> from ifmdh_tf.paper.reproduce import reproduce
    >>> with tempfile.TemporaryDirectory() as d:
    ...     rep = reproduce(d, sections=["parameters"], progress=False)
    >>> rep.ok, [s.key for s in rep.failed], rep.to_dataframe()["key"].tolist()
    (True, [], ['parameters'])
    """

    def __init__(self, out_dir: Path, sections: list[Section], seconds: float):
        self.out_dir = out_dir
        self.sections = sections
        self.seconds = seconds

    @property
    def ok(self) -> bool:
        """True when every section ran."""
        return all(s.ok for s in self.sections)

    @property
    def failed(self) -> list[Section]:
        return [s for s in self.sections if not s.ok]

    @property
    def html_path(self) -> Path:
        return self.out_dir / "report.html"

    @property
    def figures(self) -> list[Path]:
        return [self.out_dir / FIG_DIR / name for s in self.sections for name, _ in s.figures]

    def to_dict(self) -> dict:
        from .._version import __version__

        return {"version": __version__, "seconds": round(self.seconds, 3), "ok": self.ok,
                "sections": [s.to_dict() for s in self.sections]}  # fmt: skip

    def to_dataframe(self) -> pd.DataFrame:
        """One row per section: key, title, ok, error, seconds, number of figures."""
        return pd.DataFrame([{"key": s.key, "title": s.title, "ok": s.ok, "error": s.error,
                              "seconds": s.seconds, "figures": len(s.figures)}
                             for s in self.sections])  # fmt: skip

    def plot(self, *, ax=None):
        """Bar chart of the time each section took (red: failed), into ``ax`` if given."""
        from ..support.plotting import new_figure

        fig, ax = new_figure(1, 1, ax=ax)
        names = [s.key for s in self.sections]
        ax[0, 0].barh(names, [s.seconds for s in self.sections],
                      color=["tab:blue" if s.ok else "tab:red" for s in self.sections])  # fmt: skip
        ax[0, 0].invert_yaxis()
        ax[0, 0].set_xlabel("time [s]")
        return fig

    def __repr__(self):
        bad = ", ".join(s.key for s in self.failed)
        status = "all sections ok" if self.ok else f"failed: {bad}"
        return (f"<ReproduceReport {self.out_dir}: {len(self.sections)} sections, "
                f"{len(self.figures)} figures, {self.seconds:.1f} s, {status}>")  # fmt: skip


def _html_table(df: pd.DataFrame) -> str:
    def fmt(v):
        if v is None:
            return ""
        if isinstance(v, bool | np.bool_):
            return "✔" if v else "✘"
        if isinstance(v, float | np.floating):
            return f"{v + 0.0:.6g}" if math.isfinite(v) else "–"  # + 0.0: no "-0"
        return str(v)

    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in df.columns)
    body = []
    for _, row in df.iterrows():
        cells = []
        for v in row.to_numpy():
            cls = ""
            if isinstance(v, bool | np.bool_):
                cls = ' class="yes"' if v else ' class="no"'
            cells.append(f"<td{cls}>{html.escape(fmt(v))}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:70rem;
margin:2rem auto;padding:0 1rem;color:#222;line-height:1.45}
h1{font-size:1.6rem}h2{border-bottom:1px solid #ccc;padding-bottom:.2rem;margin-top:2.2rem}
.paper{color:#555;font-style:italic}.error{background:#fde8e8;border:1px solid #e0a0a0;
padding:.6rem;border-radius:4px}pre{white-space:pre-wrap;font-size:.8rem}
table{border-collapse:collapse;margin:.6rem 0;font-size:.85rem}th,td{border:1px solid #ccc;
padding:.2rem .45rem;text-align:left;vertical-align:top}th{background:#f3f3f3}
td.yes{color:#176d17;font-weight:bold}td.no{color:#b00;font-weight:bold}
figure{margin:1rem 0}figure img{max-width:100%;border:1px solid #eee}
figcaption{font-size:.85rem;color:#444}.caption{font-size:.85rem;color:#444;margin-bottom:0}
.ok{color:#176d17}.bad{color:#b00}
"""


def write_html(report: ReproduceReport) -> Path:
    """Write ``report.html`` into the report's directory; its path."""
    from .._version import __version__

    when = _dt.datetime.now().strftime("%Y-%m-%d %H:%M")
    toc = []
    parts = []
    for s in report.sections:
        mark = '<span class="ok">ok</span>' if s.ok else '<span class="bad">FAILED</span>'
        toc.append(f'<li><a href="#{s.key}">{html.escape(s.title)}</a> — {mark} '
                   f"({s.seconds:.1f} s)</li>")  # fmt: skip
        out = [f'<h2 id="{s.key}">{html.escape(s.title)}</h2>']
        if s.paper:
            out.append(f'<p class="paper">Paper: {html.escape(s.paper)}</p>')
        if not s.ok:
            detail = f"<pre>{html.escape(s.detail)}</pre>" if s.detail else ""
            out.append('<div class="error"><b>This section failed:</b> '
                       f"{html.escape(s.error or '')}{detail}</div>")  # fmt: skip
        out += [f"<p>{html.escape(n)}</p>" for n in s.notes]
        for caption, df in s.tables:
            out.append(f'<p class="caption">{html.escape(caption)}</p>{_html_table(df)}')
        for name, caption in s.figures:
            out.append(f'<figure><a href="{FIG_DIR}/{name}"><img src="{FIG_DIR}/{name}" '
                       f'alt="{html.escape(caption)}"></a><figcaption>{html.escape(caption)}'
                       "</figcaption></figure>")  # fmt: skip
        parts.append("\n".join(out))
    status = ("All sections ran." if report.ok else
              f"{len(report.failed)} section(s) failed: "
              + ", ".join(s.title for s in report.failed) + ".")  # fmt: skip
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<title>ifmdh_tf: reproduction of Geng et al. (2024)</title><style>{_CSS}</style></head><body>
<h1>Reproduction of Geng et al., <i>Lubricants</i> 2024, 12, 64</h1>
<p>Generated by <code>ifmdh reproduce</code> (ifmdh_tf {html.escape(__version__)}) on {when} in
{report.seconds:.1f} s from the embedded defaults. {html.escape(status)}</p>
<ul>{"".join(toc)}</ul>
{"".join(parts)}
</body></html>
"""
    write_text(report.html_path, page)
    return report.html_path
