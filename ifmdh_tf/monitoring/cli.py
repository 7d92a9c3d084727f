"""``ifmdh monitor``: the command-line face of :func:`ifmdh_tf.monitor`."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ..errors import DataError
from .run import monitor

__all__ = ["cli_monitor"]


def cli_monitor(args) -> int:
    """``ifmdh monitor RECORDS... --params P --out TREND.csv [--recalibrate K,…]
    [--json SUMMARY.json] [--plot TREND.png] [--html REPORT.html] [--workers N]
    [--scheduler ADDRESS] [--quiet]``.

    Prints the result's ``repr`` to stdout; writes the trend table after each record and
    the summary, figure and report at the end.  Exit code 2 (a one-line error) when no
    record could be diagnosed; failed records are rows with their error otherwise.

    Examples
    --------
    >>> import contextlib, io, json, pathlib, tempfile
    >>> import ifmdh_tf
    >>> from ifmdh_tf import cli, synthetic
    >>> from ifmdh_tf.simulation import data
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> p = ifmdh_tf.presets.paper()
    >>> inp = synthetic.protocol(3, duration=3.0, sample_rate=50.0)
    >>> for day in (1, 2, 10):
    ...     rec = synthetic.record(p, inp, channels=["p_MPa", "n_m_rpm"], seed=day)
    ...     _ = data.write_csv(rec, d / f"day{day}.csv")
    >>> _ = (d / "day3.csv").write_text("time_s,f_s_Hz\\n0,x\\n")
    >>> out = io.StringIO()
    >>> with contextlib.redirect_stdout(out):
    ...     rc = cli.main(["monitor", str(d), "--params", "paper", "--recalibrate",
    ...                    "hydraulic_motor.C_pm", "--out", str(d / "trend.csv"),
    ...                    "--json", str(d / "summary.json"), "--workers", "1", "--quiet"])
    >>> rc, out.getvalue().splitlines()[0]
    (0, "<MonitorResult: 4 records (3 diagnosed, 1 failed), order='name', engine='embedded'")
    >>> s = json.loads((d / "summary.json").read_text())
    >>> s["records"], s["order"], s["changes"], [pathlib.Path(f["record"]).name
    ...                                          for f in s["failed"]]
    (4, 'name', [], ['day3.csv'])
    >>> import pandas as pd
    >>> t = pd.read_csv(d / "trend.csv")
    >>> [pathlib.Path(r).name for r in t["record"]]
    ['day1.csv', 'day2.csv', 'day3.csv', 'day10.csv']
    >>> list(t.columns[5:7])
    ['hydraulic_motor.C_pm', 'hydraulic_motor.C_pm_stderr']
    """
    from ..parameters.files import load_params

    params = load_params(args.params)
    recal = args.recalibrate or ()
    if isinstance(recal, str):
        recal = tuple(k.strip() for k in recal.split(",") if k.strip())
    outputs = [args.out, args.json_out, args.plot, args.html]
    figures = None
    if args.html:
        figures = Path(args.html).with_name(f"{Path(args.html).stem}_records")
    res = monitor(args.records, params, recalibrate=recal, workers=args.workers,
                  scheduler=args.scheduler, out=args.out, figures=figures,
                  progress=False if args.quiet else None, exclude=outputs)  # fmt: skip
    print(repr(res))
    print(f"wrote {args.out}", file=sys.stderr)
    if args.json_out:
        from ..support.fileio import write_text

        write_text(args.json_out, json.dumps(res.to_dict(), indent=2))
        print(f"wrote {args.json_out}", file=sys.stderr)
    figure = None
    if args.plot:
        from ..support.fileio import save_figure

        figure = save_figure(res.plot(), args.plot, dpi=120)
        print(f"wrote {args.plot}", file=sys.stderr)
    if args.html:
        from .html import write_report

        write_report(res, args.html, figure=figure)
        print(f"wrote {args.html}", file=sys.stderr)
    if res.failed and len(res.failed) == len(res.table):
        first = res.failed[0]
        raise DataError(f"no record could be diagnosed ({len(res.failed)} failed; first: "
                        f"{first['record']}: {first['error']})")  # fmt: skip
    return 0
