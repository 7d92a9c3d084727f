"""``ifmdh reproduce``: regenerate the paper's analyses from the embedded defaults.

One command, no input files: every number comes from the presets of
:mod:`ifmdh_tf.parameters.presets` (with their provenance) and the toolbox's own
analyses.  The run writes PNG figures to ``OUT/figures/`` and one page,
``OUT/report.html``, that links them with tables, the paper's statements
next to what the model gives, and the claims table; ``OUT/report.json``
holds the same numbers for scripts.

Sections (each runs on its own: one that fails is reported in the page, the
others still run, and the command exits non-zero at the end):

=================  ================================================================
``parameters``     the parameter set and where every value comes from
``cases``          Table 4, Cases 1-2 simulated; the trends of Figures 7-8
``diagram``        Figure 2 as a block diagram, checked against the 7-state plant
``linear``         Bode plots of the main paths, the modes, the dynamic stiffness
``identify``       Section 4 identification on synthetic bench data: Figures 3-4, Table 1
``stiffness``      Figures 9-12 (Section 6.3) and the claims table of Sections 6, 8
``diagnose``       one discrepancy demo: a record with a hidden effect, found and added
=================  ================================================================

Examples
--------
>>> import tempfile, ifmdh_tf.paper.reproduce as rp
>>> with tempfile.TemporaryDirectory() as d:
...     rep = rp.reproduce(d, sections=["parameters"], progress=False)
...     (rep.ok, rep.html_path.name, sorted(p.name for p in rep.out_dir.iterdir()))
(True, 'report.html', ['figures', 'report.html', 'report.json'])
"""

from __future__ import annotations

import json
import sys
import time
import traceback
import warnings
from pathlib import Path

from ..errors import IfmdhError, IfmdhWarning, ParameterError
from ..support import plotting
from ..support.fileio import write_text
from .report import FIG_DIR, Context, ReproduceReport, Section, write_html
from .sections import SECTIONS

__all__ = ["reproduce", "cli_reproduce", "ReproduceReport", "Section", "SECTIONS"]


def _run_section(key: str, fig_dir: Path) -> Section:
    title, paper, fn = SECTIONS[key]
    sec = Section(key, title, paper)
    ctx = Context(sec, fig_dir)
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", IfmdhWarning)
        try:
            fn(ctx)
        except IfmdhError as exc:
            sec.ok = False
            sec.error = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
        except Exception as exc:  # a bug: keep the other sections, show the traceback
            sec.ok = False
            sec.error = f"internal error {type(exc).__name__}: {' '.join(str(exc).split())}"
            sec.detail = traceback.format_exc()
    # excursions beyond the operating envelope (and other toolbox warnings) stay visible
    found = list(dict.fromkeys(str(w.message) for w in caught if w.category is IfmdhWarning))
    sec.numbers["warnings"] = found
    for msg in found:
        sec.notes.append(f"Warning: {' '.join(msg.split())}")
    for w in caught:
        if w.category is not IfmdhWarning:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    sec.seconds = time.perf_counter() - t0
    return sec


def reproduce(out_dir="reproduce_out", *, sections=None, progress: bool = True) -> ReproduceReport:
    """Run the reproduction and write figures, ``report.html`` and ``report.json``.

    Parameters
    ----------
    out_dir : str or Path
        Output directory (created; files of an earlier run are overwritten).
    sections : list of str, optional
        Keys of ``SECTIONS`` to run (default: all, in report order).
    progress : bool
        Show a progress bar on stderr (tqdm).

    Returns
    -------
    ReproduceReport
        ``.ok`` is False when some section failed; the page still lists every section.

    Raises
    ------
    ParameterError
        For an unknown section key or an output path that is not a directory.

    Examples
    --------
    >>> import json, tempfile
    >>> from pathlib import Path
    >>> from ifmdh_tf.paper.reproduce import reproduce
    >>> with tempfile.TemporaryDirectory() as d:
    ...     rep = reproduce(d, sections=["parameters"], progress=False)
    ...     data = json.loads((Path(d) / "report.json").read_text())
    >>> data["ok"], [s["key"] for s in data["sections"]]
    (True, ['parameters'])
    """
    from tqdm import tqdm  # the text bar on stderr (tqdm.auto would want widgets in Jupyter)

    keys = list(SECTIONS) if sections is None else list(sections)
    unknown = [k for k in keys if k not in SECTIONS]
    if unknown:
        raise ParameterError(
            f"unknown report section '{unknown[0]}'; sections: {', '.join(SECTIONS)}"
        )
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ParameterError(f"--out '{out}' exists and is not a directory")
    fig_dir = out / FIG_DIR
    try:
        fig_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ParameterError(f"cannot create output directory '{out}': {exc}") from None
    t0 = time.perf_counter()
    done = []
    bar = tqdm(keys, desc="ifmdh reproduce", unit="section", file=sys.stderr, disable=not progress,
               leave=True)  # fmt: skip
    for key in bar:
        bar.set_postfix_str(key)
        with plotting.detached():  # written to files, not shown: keep them out of pyplot
            done.append(_run_section(key, fig_dir))
    bar.close()
    report = ReproduceReport(out, done, time.perf_counter() - t0)
    write_html(report)
    write_text(out / "report.json", json.dumps(report.to_dict(), indent=2, allow_nan=False))
    return report


def cli_reproduce(args) -> int:
    """``ifmdh reproduce [--out DIR]``: exit 0 when every section ran, 1 otherwise.

    Runs every section of ``SECTIONS`` into ``args.out``, prints where the figures
    and ``report.html`` are (stdout) and one line per failed section (stderr).

    Parameters
    ----------
    args : argparse.Namespace
        ``out``: the output directory (``reproduce_out`` by default).

    Returns
    -------
    int
        0 when every section ran, 1 when some failed (the page says which and why).

    Examples
    --------
    >>> from ifmdh_tf.cli import build_parser
    >>> build_parser().parse_args(["reproduce"]).out        # the default output directory
    'reproduce_out'
    """
    report = reproduce(args.out, progress=True)
    for s in report.failed:
        print(f"ifmdh reproduce: section '{s.key}' failed: {s.error}", file=sys.stderr)
    print(f"wrote {len(report.figures)} figures to {report.out_dir / FIG_DIR}")
    print(f"report: {report.html_path}")
    return 0 if report.ok else 1
