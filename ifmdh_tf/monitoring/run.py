"""Running a monitoring sequence: every record diagnosed with the same nominal model, in
parallel, each finished record saved at once.

The records are diagnosed by :func:`ifmdh_tf.diagnose` on local processes
(:class:`concurrent.futures.ProcessPoolExecutor`, ``workers`` of them; by default as many as
there are cores, at most one per record; ``workers=1`` runs in this process) or on a Dask
cluster (``scheduler=ADDRESS``, or ``executor=`` a ``distributed.Client`` or any
:class:`concurrent.futures.Executor`), as :func:`ifmdh_tf.sweeps.sweep.run_sweep` runs its
tasks.  Each task is a pure function of the record and the parameter set, so the rows do
not depend on where they ran.

With ``out`` (the trend table) a run resumes: records already in the table without an error
are not diagnosed again; failed ones are tried again (the file may have been fixed).  Rows of
records that are not among ``records`` are left out of the new table.
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import io
import os
import re
import sys
from pathlib import Path

from ..errors import IfmdhError, ParameterError
from .records import load_records
from .result import MonitorResult
from .table import failed_row, read_table, row_of, to_frame, write_table

__all__ = ["monitor", "diagnose_record", "figure_name", "FIGURE_DPI"]

FIGURE_DPI = 90


def figure_name(record: str) -> str:
    """File name of a record's diagnosis figure: its stem and a short hash of its name.

    Examples
    --------
    >>> from ifmdh_tf.monitoring.run import figure_name
    >>> figure_name("bench/day 2.csv")[:6], figure_name("a/day2.csv") != figure_name("b/day2.csv")
    ('day_2-', True)
    """
    stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", Path(record).stem) or "record"
    return f"{stem}-{hashlib.sha1(record.encode()).hexdigest()[:8]}.png"


def diagnose_record(name, frame, params, recalibrate, effects=None, figure=False) -> dict:
    """Diagnose one record: ``{"row": trend-table row, "figure": PNG bytes or None}``.

    A record the diagnosis refuses or cannot simulate (an
    :class:`~ifmdh_tf.errors.IfmdhError`) gives a row with its ``error``.
    """
    from ..diagnosis import diagnose
    from ..support.plotting import detached

    try:
        rep = diagnose(frame, params, recalibrate=tuple(recalibrate), effects=effects)
    except IfmdhError as exc:
        return {"row": failed_row(name, str(exc)), "figure": None}
    png = None
    if figure:
        buf = io.BytesIO()
        with detached():
            fig = rep.plot()
        fig.savefig(buf, format="png", dpi=FIGURE_DPI)
        png = buf.getvalue()
    return {"row": row_of(rep, name), "figure": png}


def _keys(recalibrate) -> tuple:
    if isinstance(recalibrate, str):
        recalibrate = recalibrate.split(",")
    keys = tuple(k.strip() for k in recalibrate if k and k.strip())
    if len(set(keys)) != len(keys):
        raise ParameterError(f"recalibration key listed twice in {list(keys)}")
    return keys


class _Engine:
    """Where the records run: in-process, local processes or a Dask cluster."""

    def __init__(self, n_todo, workers, executor, scheduler):
        from ..sweeps.sweep import check_engine_options, connect_scheduler

        check_engine_options(workers, executor, scheduler)
        self.client = self.ex = None
        self.own = False
        if scheduler is not None:
            self.client = connect_scheduler(scheduler)
            self.ex, self.name = self.client.get_executor(), f"dask ({scheduler})"
        elif executor is not None:
            get = getattr(executor, "get_executor", None)
            self.ex = get() if callable(get) else executor
            if not isinstance(self.ex, cf.Executor):
                raise ParameterError(
                    "executor must be a concurrent.futures.Executor or a distributed.Client, "
                    f"got {type(executor).__name__}"
                )
            self.name = f"executor ({type(executor).__name__})"
        else:
            n = min(os.cpu_count() or 1, n_todo) if workers is None else min(workers, n_todo)
            if n > 1:
                self.ex, self.own = cf.ProcessPoolExecutor(max_workers=n), True
            self.name = f"processes ({n})" if n > 1 else "embedded"

    def run(self, calls, finished):
        """Call ``finished(result)`` for each ``(fn, *args)`` of ``calls``, as they finish."""
        if self.ex is None:
            for fn, *args in calls:
                finished(fn(*args))
            return
        futures = [self.ex.submit(fn, *args) for fn, *args in calls]
        for fut in cf.as_completed(futures):
            finished(fut.result())

    def close(self):
        if self.own and self.ex is not None:
            self.ex.shutdown(cancel_futures=True)
        if self.client is not None:
            self.client.close()


def _resume(out, recalibrate, records):
    """Finished rows of ``out`` for the given records; a note on what was left out."""
    if out is None:
        return {}
    names = {r.name for r in records}
    old = read_table(out, recalibrate)
    done = {r["record"]: r for r in old if not r.get("error") and r["record"] in names}
    gone = sum(r["record"] not in names for r in old)
    if done:
        print(f"monitor: resuming, {len(done)} of {len(records)} records already in {out}",
              file=sys.stderr)  # fmt: skip
    if gone:
        print(f"monitor: {gone} row(s) of {out} are of records not given now and are left out",
              file=sys.stderr)  # fmt: skip
    return done


def monitor(records, params, *, recalibrate=(), workers: int | None = None,
            scheduler: str | None = None, executor=None, out=None, effects=None,
            figures=None, progress: bool | None = False, exclude=()) -> MonitorResult:  # fmt: skip
    """Diagnose a sequence of records with one nominal model; trends and changes across them.

    Parameters
    ----------
    records : sequence of path, glob, folder or DataFrame
        The records (data-file format).  Ordered by their ``# recorded: ISO-8601`` first
        lines when every record has one, else by natural file-name order
        (:mod:`ifmdh_tf.monitoring.records`).
    params : Params or str
        The nominal model (a preset name or parameter file also accepted).
    recalibrate : sequence of str or str
        Declared parameters (dotted keys) estimated in every record: their trend is the
        story of the sequence (e.g. ``pump.C_pp`` for a pump's growing leakage).
    workers : int, optional
        Local processes (default: the cores, at most one per record; 1: in this process).
    scheduler : str, optional
        Address of a Dask scheduler to run the records on instead.
    executor : concurrent.futures.Executor or distributed.Client, optional
        Run the records there instead.
    out : path, optional
        The trend table (CSV) to write after each record, and to resume from.
    effects : sequence of str, optional
        Candidate effects of each diagnosis (default the whole catalogue).
    figures : path, optional
        A folder where each diagnosed record's figure is written
        (``figure_name``).
    progress : bool, optional
        A progress bar over the records on stderr (None: when stderr is a terminal).
    exclude : sequence of path
        Files never taken as records (the run's own outputs, which a folder or glob of
        records may match).

    Returns
    -------
    MonitorResult

    Raises
    ------
    DataError
        No record matches, records differ in their channels, or ``out`` is not a trend
        table of the same recalibrated keys.
    ParameterError
        For an unknown key, effect or engine option.

    Examples
    --------
    Four short records of a pump whose leakage grows by 4 % of its nominal value a day:

    >>> import ifmdh_tf
    >>> from ifmdh_tf import synthetic
    >>> p = ifmdh_tf.presets.paper()
    >>> inp = synthetic.protocol(3, duration=3.0, sample_rate=50.0)
    >>> recs = [synthetic.record(p.replace({"pump.C_pp": 3.392e-12 * (1 + 0.04 * d)}), inp,
    ...                          channels=["p_MPa", "n_m_rpm"], seed=d) for d in range(4)]
    >>> res = ifmdh_tf.monitor(recs, p, recalibrate=["pump.C_pp"], effects=(), workers=1)
    >>> res.order, len(res.table), res.failed
    ('name', 4, [])
    >>> t = res.trends["pump.C_pp"]
    >>> round(t["slope_per_record"] / 3.392e-12, 2), t["significant"]
    (0.04, True)
    """
    from tqdm import tqdm

    from ..parameters.files import as_params

    params = as_params(params)
    recalibrate = _keys(recalibrate)
    recs, order = load_records(records, exclude=exclude)
    done = _resume(out, recalibrate, recs)
    rows = {name: row for name, row in done.items()}
    fig_dir = None if figures is None else Path(figures)
    if fig_dir is not None:
        fig_dir.mkdir(parents=True, exist_ok=True)
    for r in recs:
        if r.frame is None and r.name not in rows:
            rows[r.name] = failed_row(r.name, r.error)
    todo = [r for r in recs if r.name not in rows]
    where = {r.name: (i, r.recorded.isoformat() if r.recorded is not None else "")
             for i, r in enumerate(recs)}  # fmt: skip

    def table():
        ordered = [dict(rows[r.name], index=where[r.name][0], recorded=where[r.name][1])
                   for r in recs if r.name in rows]  # fmt: skip
        return to_frame(ordered, recalibrate)

    if out is not None:
        write_table(table(), out)
    bar = tqdm(total=len(recs), initial=len(recs) - len(todo), unit="record", desc="monitor",
               file=sys.stderr, leave=False,
               disable=(None if progress is None else not progress))  # fmt: skip

    def finished(res):
        row = res["row"]
        rows[row["record"]] = row
        if out is not None:
            write_table(table(), out)
        if fig_dir is not None and res["figure"] is not None:
            (fig_dir / figure_name(row["record"])).write_bytes(res["figure"])
        bar.update(1)

    engine = _Engine(len(todo), workers, executor, scheduler)
    try:
        calls = [(diagnose_record, r.name, r.frame, params, recalibrate, effects,
                  fig_dir is not None) for r in todo]  # fmt: skip
        engine.run(calls, finished)
    finally:
        engine.close()
        bar.close()
    figs = {}
    if fig_dir is not None:
        figs = {r.name: fig_dir / figure_name(r.name) for r in recs
                if (fig_dir / figure_name(r.name)).is_file()}  # fmt: skip
    return MonitorResult(table(), order=order, recalibrate=recalibrate, engine=engine.name,
                         figures=figs)  # fmt: skip
