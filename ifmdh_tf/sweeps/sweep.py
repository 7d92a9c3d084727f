"""Batch sweeps over operating points and parameters, to netCDF.

Configuration and result formats: :ref:`sweep-config`, :ref:`sweep-netcdf`.

The configuration (a TOML file: ``params``, ``compute``, ``[grid]``, ``[fixed]``)
is read and checked by :mod:`ifmdh_tf.sweeps.config` before any work starts.

The result is an :class:`xarray.Dataset` with one dimension per grid key and the
variables ``n_e_rpm`` ... ``T_sh_Nm`` (the data-file outputs, ``steady``),
``K_s_paper``, ``K_s_secant``, ``K_s_local`` (N·m/rpm, output side; see
:mod:`ifmdh_tf.analysis.stiffness`), ``pole_re``/``pole_im`` (rad/s, extra dimension
``pole``, sorted by magnitude), ``gain_margin_dB``, ``phase_margin_deg``,
``crossover_rad_s``, ``loop_stable`` (``margins``: the speed loop of the
configuration's controller, :func:`ifmdh_tf.closed_loop.design.margins`),
``K_s_dynamic_abs`` (N·m/rpm) and ``K_s_dynamic_phase_deg`` (degree) with an
extra dimension ``omega`` (rad/s, the configuration's ``omega = [...]``):
``stiffness.dynamic``, the open-loop ``−1/G(jω)`` of the load path at the
output side (:func:`ifmdh_tf.speed_stiffness` with ``definition="dynamic"``),
and with ``controller = "CTRL.toml"`` also ``K_s_dynamic_cl_abs`` and
``K_s_dynamic_cl_phase_deg``, the closed loop
(:func:`ifmdh_tf.closed_loop.design.dynamic_stiffness`), and ``reason``
(empty, or why a point has no
values: NaN there, and the sweep goes on).  Units are in each variable's
``units`` attribute; the configuration, the parameter set and the toolbox
version are in the global attributes (:mod:`ifmdh_tf.sweeps.output`).

Work is split into tasks (one parameter combination, up to ``chunk_size``
operating points, evaluated vectorised).  With an output file each finished
task is written atomically to ``RESULT.nc.partial/`` next to it, so an
interrupted sweep resumes from what it wrote; the directory is removed when the
netCDF file is complete.  Tasks run in-process by default, on local processes
with ``workers=N``, or on any :class:`concurrent.futures.Executor` - including a
Dask ``distributed.Client`` (``executor=client`` or ``scheduler=ADDRESS``).

Examples
--------
>>> from ifmdh_tf.sweeps.sweep import parse_config, run_sweep
>>> cfg = parse_config({"params": "paper", "compute": ["steady", "stiffness.secant"],
...                     "grid": {"f_s": [20.0, 30.0], "T_l": [50.0, 100.0, 150.0]}})
>>> ds = run_sweep(cfg, progress=False)
>>> dict(ds.sizes)
{'f_s': 2, 'T_l': 3}
>>> ds["K_s_secant"].attrs["units"]
'N·m/rpm'
>>> bool((ds["n_T_rpm"].sel(T_l=150.0) < ds["n_T_rpm"].sel(T_l=50.0)).all())
True
>>> dyn = run_sweep({"params": "paper", "compute": ["stiffness.dynamic"],
...                  "omega": [0.1, 30.0, 1000.0], "grid": {"f_s": [30.0], "T_l": [100.0]}},
...                 progress=False)
>>> dyn["K_s_dynamic_abs"].dims, dyn["omega"].attrs["units"]
(('f_s', 'T_l', 'omega'), 'rad/s')
>>> k = dyn.sel(f_s=30.0, T_l=100.0)
>>> bool(k["K_s_dynamic_abs"].sel(omega=30.0) < 0.5 * k["K_s_dynamic_abs"].sel(omega=0.1))
True
>>> round(float(k["K_s_dynamic_phase_deg"].sel(omega=1000.0)))   # inertia: K_s -> jωJ
90
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import os
import shutil
import sys
from pathlib import Path

import numpy as np

from ..errors import ParameterError
from .config import COMPUTE, SweepConfig, load_config, parse_config
from .output import dataset, sweep_summary, write_netcdf
from .tasks import POINT_ERRORS, run_task, split_tasks, variable_shapes

__all__ = ["COMPUTE", "SweepConfig", "load_config", "parse_config", "run_sweep", "cli_sweep",
           "sweep_summary", "POINT_ERRORS", "check_engine_options",
           "connect_scheduler"]  # fmt: skip

#: how long to wait for a Dask scheduler given by address
SCHEDULER_TIMEOUT = "10s"


# ---------------------------------------------------------------------------------------------
# partial results (resume)
# ---------------------------------------------------------------------------------------------
class _Partial:
    """``RESULT.nc.partial/``: one atomically written .npz per finished task plus a manifest."""

    def __init__(self, out: Path, cfg: SweepConfig, n_tasks: int):
        self.dir = out.with_name(out.name + ".partial")
        self.fingerprint = cfg.fingerprint()
        self.n_tasks = n_tasks
        self.discarded = 0

    def open(self) -> dict:
        """Create or reuse the directory; return {task index: saved arrays} already done."""
        man = self.dir / "manifest.json"
        done: dict = {}
        if self.dir.is_dir():
            try:
                info = json.loads(man.read_text(encoding="utf-8"))
            except (OSError, ValueError):
                info = {}
            if info.get("fingerprint") != self.fingerprint or info.get("n_tasks") != self.n_tasks:
                self.discarded = len(list(self.dir.glob("task_*.npz")))
                shutil.rmtree(self.dir)
            else:
                for fpath in sorted(self.dir.glob("task_*.npz")):
                    try:
                        k = int(fpath.stem.split("_")[1])
                        with np.load(fpath, allow_pickle=False) as z:
                            done[k] = {name: z[name] for name in z.files}
                    except (OSError, ValueError, KeyError, IndexError):
                        fpath.unlink(missing_ok=True)  # unreadable: compute again
        self.dir.mkdir(parents=True, exist_ok=True)
        tmp = man.with_suffix(".tmp")
        tmp.write_text(json.dumps({"fingerprint": self.fingerprint, "n_tasks": self.n_tasks}),
                       encoding="utf-8")  # fmt: skip
        os.replace(tmp, man)
        return done

    def save(self, index: int, arrays: dict):
        path = self.dir / f"task_{index:07d}.npz"
        tmp = self.dir / f".task_{index:07d}.tmp"
        with open(tmp, "wb") as fh:
            arrs = {k: np.asarray(v) if k not in ("reason", "limits")
                    else np.asarray(v, dtype=str) for k, v in arrays.items()}  # fmt: skip
            np.savez(fh, **arrs)  # type: ignore[arg-type]  # numpy's stub types **kwds as bool
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)

    def remove(self):
        shutil.rmtree(self.dir, ignore_errors=True)


# ---------------------------------------------------------------------------------------------
# running
# ---------------------------------------------------------------------------------------------
def _as_executor(executor):
    if executor is None:
        return None
    if isinstance(executor, cf.Executor):
        return executor
    get = getattr(executor, "get_executor", None)  # distributed.Client
    if callable(get):
        return get()
    raise ParameterError(
        f"executor must be a concurrent.futures.Executor or a distributed.Client, got "
        f"{type(executor).__name__}"
    )


def run_sweep(config, out=None, *, workers: int | None = None, executor=None,
              scheduler: str | None = None, progress: bool | None = None):  # fmt: skip
    """Run a sweep and return it as an :class:`xarray.Dataset` (written to ``out`` if given).

    Parameters
    ----------
    config : SweepConfig, dict or path
        A validated configuration, its dict form or a TOML file.
    out : path, optional
        netCDF file to write.  Finished tasks are kept in ``OUT.partial/`` until the file
        is complete; running again after an interruption reuses them.
    workers : int, optional
        Run the tasks on this many local processes.
    executor : concurrent.futures.Executor or distributed.Client, optional
        Run the tasks there (e.g. a Dask cluster).
    scheduler : str, optional
        Address of a Dask scheduler to connect to (needs ``distributed``).
    progress : bool, optional
        Show a tqdm progress bar on stderr (default: when stderr is a terminal).

    Returns
    -------
    xarray.Dataset
        One dimension per grid key (see the module documentation for the variables).

    Raises
    ------
    ParameterError
        For an invalid configuration, engine choice or output directory (before any work).

    Examples
    --------
    >>> from ifmdh_tf.sweeps.sweep import run_sweep
    >>> ds = run_sweep({"params": "paper", "compute": ["stiffness.secant"],
    ...                 "grid": {"reducer.ratio": [1.0, 2.0, 4.0]},
    ...                 "fixed": {"f_s": 27.74, "T_l": 50.0}}, progress=False)
    >>> dict(ds.sizes), ds.attrs["engine"], ds.attrs["failed_points"]
    ({'reducer.ratio': 3}, 'embedded', 0)
    >>> k = ds["K_s_secant"]
    >>> (k / k.isel({"reducer.ratio": 0})).round(1).values.tolist()   # K_s grows as r²
    [1.0, 4.0, 16.0]
    """
    from tqdm import tqdm  # the text bar on stderr (tqdm.auto would want widgets in Jupyter)

    if isinstance(config, SweepConfig):
        cfg = config
    elif isinstance(config, dict):
        cfg = parse_config(config)
    else:
        cfg = load_config(config)
    check_engine_options(workers, executor, scheduler)
    tasks, n_plane = split_tasks(cfg)
    out_path = None if out is None else Path(out)
    if out_path is not None and out_path.parent and not out_path.parent.exists():
        raise ParameterError(f"output directory '{out_path.parent}' does not exist")
    partial, done = _open_partial(out_path, cfg, len(tasks))
    results = _Results(cfg, tasks, n_plane)
    bar = tqdm(total=cfg.size, unit="pt", desc="sweep", file=sys.stderr, leave=False,
               disable=(None if progress is None else not progress))  # fmt: skip
    try:
        for k, res in done.items():
            if k in results.by_index:
                bar.update(results.store(k, res))
        todo = [t for t in tasks if t.index not in done]

        def finished(index, res):
            if partial is not None:
                partial.save(index, res)
            bar.update(results.store(index, res))

        engine = _run_tasks(cfg, todo, finished, workers, executor, scheduler)
    finally:
        bar.close()

    ds = dataset(cfg, results.arrays, results.reason, engine, results.limits)
    if out_path is not None:
        write_netcdf(ds, out_path)  # atomic: temporary file, then rename
        if partial is not None:
            partial.remove()
    return ds


def check_engine_options(workers, executor, scheduler):
    """Refuse more than one engine or a worker count below one (ParameterError)."""
    given = sum(x is not None for x in (workers, executor, scheduler))
    if given > 1:
        raise ParameterError("give at most one of workers, executor and scheduler")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):  # fmt: skip
        raise ParameterError(f"workers must be a positive integer, got {workers!r}")


def _open_partial(out_path, cfg, n_tasks):
    """The partial-results store of ``out_path`` (None without a file) and what it holds."""
    if out_path is None:
        return None, {}
    partial = _Partial(out_path, cfg, n_tasks)
    done = partial.open()
    if partial.discarded:
        print(f"sweep: discarded {partial.discarded} partial task files from a different "
              f"configuration in {partial.dir}", file=sys.stderr)  # fmt: skip
    elif done:
        print(f"sweep: resuming, {len(done)} of {n_tasks} tasks already done",
              file=sys.stderr)  # fmt: skip
    return partial, done


class _Results:
    """The sweep's arrays, (parameter combination, point of the (f_s, T_l) plane[, pole or
    omega])."""

    def __init__(self, cfg, tasks, n_plane):
        names = variable_shapes(cfg.compute, cfg.omega, cfg.controller is not None)
        n_combo = max(1, int(np.prod([len(cfg.grid[a]) for a in cfg.param_axes],
                                     dtype=np.int64)))  # fmt: skip
        self.arrays = {k: np.full((n_combo, n_plane, *extra), np.nan)
                       for k, extra in names.items()}  # fmt: skip
        self.reason = np.full((n_combo, n_plane), "", dtype=object)
        self.limits = np.full((n_combo, n_plane), "", dtype=object)
        self.combo_shape = tuple(len(cfg.grid[a]) for a in cfg.param_axes)
        self.by_index = {t.index: t for t in tasks}

    def store(self, index, res) -> int:
        """Put the result of task ``index`` in place; the number of points it holds."""
        t = self.by_index[index]
        c = int(np.ravel_multi_index(t.combo, self.combo_shape)) if self.combo_shape else 0
        for k in self.arrays:
            self.arrays[k][c, t.start : t.stop] = res[k]
        self.reason[c, t.start : t.stop] = np.asarray(res["reason"], dtype=object)
        if "limits" in res:  # partial files of older versions have none
            self.limits[c, t.start : t.stop] = np.asarray(res["limits"], dtype=object)
        return t.stop - t.start


def _run_tasks(cfg, todo, finished, workers, executor, scheduler) -> str:
    """Run ``todo`` in-process or on the chosen engine, calling ``finished(index, result)``
    for each; returns the engine's description."""
    engine = "embedded"
    client = None
    ex = None
    own = False
    try:
        if scheduler is not None:
            client = connect_scheduler(scheduler)
            ex = client.get_executor()
            engine = f"dask ({scheduler})"
        elif executor is not None:
            ex = _as_executor(executor)
            engine = f"executor ({type(executor).__name__})"
        elif workers is not None and workers > 1 and len(todo) > 1:
            ex = cf.ProcessPoolExecutor(max_workers=workers)
            own = True
            engine = f"processes ({workers})"
        if ex is None:
            for t in todo:
                finished(*run_task(cfg.params, t, cfg.compute, cfg.controller, cfg.omega))
        else:
            futures = [ex.submit(run_task, cfg.params, t, cfg.compute, cfg.controller, cfg.omega)
                       for t in todo]  # fmt: skip
            for fut in cf.as_completed(futures):
                finished(*fut.result())
    finally:
        if own and ex is not None:
            ex.shutdown(cancel_futures=True)
        if client is not None:
            client.close()
    return engine


def connect_scheduler(scheduler):
    """A ``distributed.Client`` of the Dask scheduler at ``scheduler`` (ParameterError, one
    line, when it cannot be reached within ``SCHEDULER_TIMEOUT``)."""
    try:
        from distributed import Client
    except ImportError:  # pragma: no cover - distributed is a dependency here
        raise ParameterError("--scheduler needs the 'distributed' package") from None
    try:
        return Client(scheduler, timeout=SCHEDULER_TIMEOUT)
    except (OSError, TimeoutError, ValueError) as exc:
        raise ParameterError(
            f"cannot connect to the Dask scheduler at '{scheduler}': {exc}"
        ) from None


# ---------------------------------------------------------------------------------------------
def cli_sweep(args) -> int:
    """``ifmdh sweep CONFIG.toml --out RESULT.nc [--workers N] [--scheduler ADDRESS]``.

    Parameters
    ----------
    args : argparse.Namespace
        ``config``, ``out``, ``workers``, ``scheduler`` (see
        :func:`ifmdh_tf.cli.build_parser`).

    Returns
    -------
    int
        0; one summary line on stdout (points without a steady state are NaN in the
        file, with a reason, and do not fail the command).

    Raises
    ------
    ParameterError
        For an invalid configuration or options.

    Examples
    --------
    >>> import shutil, tempfile
    >>> from pathlib import Path
    >>> import xarray as xr
    >>> from ifmdh_tf.cli import main
    >>> d = Path(tempfile.mkdtemp())
    >>> _ = (d / "sweep.toml").write_text('''
    ... params = "paper"
    ... compute = ["steady", "poles"]
    ... [grid]
    ... f_s = [20.0, 40.0]
    ... T_l = [0.0, 100.0, 5000.0]
    ... ''', encoding="utf-8")
    >>> main(["sweep", str(d / "sweep.toml"), "--out", str(d / "result.nc")])  # doctest: +ELLIPSIS
    wrote .../result.nc (f_s 2 x T_l 3 = 6 points, 2 without values)
    0
    >>> with xr.open_dataset(d / "result.nc") as ds:
    ...     why = str(ds["reason"].sel(f_s=20.0, T_l=5000.0).values)
    ...     stable = bool((ds["pole_re"].sel(T_l=100.0) < 0).all())
    >>> "more than its breakdown torque" in why, stable   # NaN and why; poles in the LHP
    (True, True)
    >>> sorted(p.name for p in d.iterdir())               # the .partial directory is gone
    ['result.nc', 'sweep.toml']
    >>> shutil.rmtree(d)
    """
    cfg = load_config(args.config)
    if args.workers is not None and args.workers < 1:
        raise ParameterError(f"--workers must be a positive integer, got {args.workers}")
    if args.workers is not None and args.scheduler is not None:
        raise ParameterError("give either --workers or --scheduler, not both")
    out = Path(args.out)
    ds = run_sweep(cfg, out, workers=args.workers, scheduler=args.scheduler, progress=None)
    n_bad = int(ds.attrs["failed_points"])
    dims = " x ".join(f"{k} {n}" for k, n in ds.sizes.items() if k not in ("pole", "omega"))
    print(f"wrote {out} ({dims} = {cfg.size} points, {n_bad} without values)")
    for line in sweep_summary(ds):
        print(line, file=sys.stderr)
    return 0
