"""Batch sweeps over operating points and parameters, to netCDF (MODEL.md §8).

A sweep configuration is a TOML file::

    params  = "paper"                      # a preset name or a parameter file (relative to
                                           # the configuration file)
    compute = ["steady", "stiffness.secant", "stiffness.local", "stiffness.paper", "poles"]
    chunk_size = 20000                     # optional: points per task (resume granularity)
    description = "..."                    # optional, copied into the file's attributes
    controller = "pi.toml"                 # needed by compute "margins" (relative to the
                                           # configuration file)

    [grid]                                 # one dimension per key, in this order
    f_s = {start = 10.0, stop = 50.0, num = 41}
    T_l = [0.0, 50.0, 100.0, 150.0]
    "reducer.ratio" = [1.0, 2.0, 4.0]      # any dotted parameter key (quoted)

    [fixed]                                # optional: scalars for f_s, T_l or parameter keys
    "reducer.efficiency" = 0.96

The whole configuration is checked before any work starts (unknown keys, empty
grids, grid values a parameter refuses, missing inputs): a problem is one
:class:`~ifmdh_tf.errors.ParameterError` line naming the key.

The result is an :class:`xarray.Dataset` with one dimension per grid key and the
variables ``n_e_rpm`` ... ``T_sh_Nm`` (the data-file outputs, ``steady``),
``K_s_paper``, ``K_s_secant``, ``K_s_local`` (N·m/rpm, output side; see
:mod:`ifmdh_tf.stiffness`), ``pole_re``/``pole_im`` (rad/s, extra dimension
``pole``, sorted by magnitude), ``gain_margin_dB``, ``phase_margin_deg``,
``crossover_rad_s``, ``loop_stable`` (``margins``: the speed loop of the
configuration's controller, :func:`ifmdh_tf.design.margins`) and ``reason``
(empty, or why a point has no
values: NaN there, and the sweep goes on).  Units are in each variable's
``units`` attribute; the configuration, the parameter set and the toolbox
version are in the global attributes.

Work is split into tasks (one parameter combination, up to ``chunk_size``
operating points, evaluated vectorised).  With an output file each finished
task is written atomically to ``RESULT.nc.partial/`` next to it, so an
interrupted sweep resumes from what it wrote; the directory is removed when the
netCDF file is complete.  Tasks run in-process by default, on local processes
with ``workers=N``, or on any :class:`concurrent.futures.Executor` - including a
Dask ``distributed.Client`` (``executor=client`` or ``scheduler=ADDRESS``).

Examples
--------
>>> from ifmdh_tf.sweep import parse_config, run_sweep
>>> cfg = parse_config({"params": "paper", "compute": ["steady", "stiffness.secant"],
...                     "grid": {"f_s": [20.0, 30.0], "T_l": [50.0, 100.0, 150.0]}})
>>> ds = run_sweep(cfg, progress=False)
>>> dict(ds.sizes)
{'f_s': 2, 'T_l': 3}
>>> ds["K_s_secant"].attrs["units"]
'N·m/rpm'
>>> bool((ds["n_T_rpm"].sel(T_l=150.0) < ds["n_T_rpm"].sel(T_l=50.0)).all())
True
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import itertools
import json
import math
import os
import shutil
import sys
import tomllib
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from . import model
from .errors import IfmdhError, ParameterError

__all__ = ["COMPUTE", "SweepConfig", "load_config", "parse_config", "run_sweep", "cli_sweep"]

#: what a sweep can compute
COMPUTE = ("steady", "stiffness.paper", "stiffness.secant", "stiffness.local", "poles", "margins")
#: speed-loop margins (compute "margins", with ``controller = "CTRL.toml"``): name -> (unit, text)
MARGINS = {
    "gain_margin_dB": ("dB", "gain margin of the speed loop"),
    "phase_margin_deg": ("degree", "phase margin of the speed loop"),
    "crossover_rad_s": ("rad/s", "gain-crossover frequency of the speed loop"),
    "loop_stable": ("1", "1 when the linearised closed loop is stable, else 0"),
}
INPUTS = ("f_s", "T_l")
_TOP_KEYS = ("params", "compute", "grid", "fixed", "chunk_size", "description", "controller")
_DEFAULT_CHUNK = 20000
#: how long to wait for a Dask scheduler given by address
SCHEDULER_TIMEOUT = "10s"
_N_POLES = len(model.STATE_NAMES)
_UNITS = {"rpm": "rpm", "MPa": "MPa", "Lmin": "L/min", "Nm": "N·m"}
_LONG = {
    "n_e_rpm": "e-motor speed", "n_p_rpm": "pump speed", "n_m_rpm": "hydraulic-motor speed",
    "n_T_rpm": "load speed", "p_MPa": "system pressure", "q_p_Lmin": "pump outlet flow",
    "q_m_Lmin": "motor inlet flow", "T_e_Nm": "e-motor torque", "T_sh_Nm": "pump shaft torque",
}  # fmt: skip


# ---------------------------------------------------------------------------------------------
# configuration
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SweepConfig:
    """A validated sweep configuration.

    Attributes
    ----------
    params : Params
        The base parameter set with the ``[fixed]`` parameter values applied.
    params_source : str
        Preset name or parameter-file path as resolved.
    grid : dict
        Grid key -> 1-D float array, in dimension order.
    fixed : dict
        ``[fixed]`` scalars (inputs and parameters).
    compute : tuple of str
    chunk_size : int
    description : str
    text : str
        The configuration as given (TOML text), for provenance.

    Examples
    --------
    >>> from ifmdh_tf.sweep import parse_config
    >>> cfg = parse_config({"params": "paper", "compute": ["steady"],
    ...                     "grid": {"reducer.ratio": [1.0, 2.0], "T_l": [0.0, 50.0, 100.0]},
    ...                     "fixed": {"f_s": 30.0, "reducer.efficiency": 0.96}})
    >>> cfg.dims, cfg.shape, cfg.size
    (('reducer.ratio', 'T_l'), (2, 3), 6)
    >>> cfg.param_axes, cfg.input_values("f_s").tolist()
    (('reducer.ratio',), [30.0])
    >>> cfg.params.reducer.efficiency                    # [fixed] parameters are applied
    0.96
    >>> other = parse_config({"params": "paper", "compute": ["steady"],
    ...                       "grid": {"reducer.ratio": [1.0, 2.0], "T_l": [0.0, 50.0, 100.0]},
    ...                       "fixed": {"f_s": 30.0, "reducer.efficiency": 0.95}})
    >>> cfg.fingerprint() == other.fingerprint()         # resuming needs the same numbers
    False
    """

    params: object
    params_source: str
    grid: dict
    fixed: dict
    compute: tuple
    chunk_size: int = _DEFAULT_CHUNK
    description: str = ""
    text: str = ""
    where: str = field(default="sweep config", compare=False)
    controller: object = None

    @property
    def dims(self) -> tuple:
        return tuple(self.grid)

    @property
    def shape(self) -> tuple:
        return tuple(len(v) for v in self.grid.values())

    @property
    def size(self) -> int:
        return int(np.prod(self.shape, dtype=np.int64))

    @property
    def param_axes(self) -> tuple:
        return tuple(k for k in self.grid if k not in INPUTS)

    def input_values(self, name) -> np.ndarray:
        if name in self.grid:
            return self.grid[name]
        return np.array([float(self.fixed[name])])

    def fingerprint(self) -> str:
        """SHA-256 of everything that determines the numbers (for resuming)."""
        from . import __version__

        blob = json.dumps(
            {
                "params": _jsonable(self.params.to_dict()),
                "effects": list(self.params.effect_names),
                "grid": {k: v.tolist() for k, v in self.grid.items()},
                "fixed": self.fixed,
                "compute": list(self.compute),
                "chunk_size": self.chunk_size,
                "controller": self.controller.to_dict() if self.controller is not None else None,
                "version": __version__,
            },
            sort_keys=True,
        )
        return hashlib.sha256(blob.encode()).hexdigest()


def _jsonable(d):
    out = {}
    for k, v in d.items():
        if isinstance(v, np.ndarray):
            v = v.tolist()
        elif isinstance(v, np.generic):
            v = v.item()
        out[k] = v
    return out


def _err(where, msg):
    return ParameterError(f"{where}: {msg}")


def _number(where, key, v):
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise _err(where, f"'{key}' values must be numbers, got {v!r}")
    if not math.isfinite(v):
        raise _err(where, f"'{key}' values must be finite, got {v!r}")
    return float(v)


def _axis(where, key, spec) -> np.ndarray:
    if isinstance(spec, dict):
        extra = sorted(set(spec) - {"start", "stop", "num"})
        if extra:
            raise _err(where, f"grid '{key}': unknown key '{extra[0]}' (use start, stop, num)")
        for k in ("start", "stop", "num"):
            if k not in spec:
                raise _err(where, f"grid '{key}': missing '{k}' (a range needs start, stop, num)")
        num = spec["num"]
        if isinstance(num, bool) or not isinstance(num, int):
            raise _err(where, f"grid '{key}': num must be an integer, got {num!r}")
        if num < 1:
            raise _err(where, f"grid '{key}' is empty (num = {num})")
        start = _number(where, f"grid.{key}.start", spec["start"])
        stop = _number(where, f"grid.{key}.stop", spec["stop"])
        vals = np.linspace(start, stop, num)
    elif isinstance(spec, list):
        if not spec:
            raise _err(where, f"grid '{key}' is empty")
        vals = np.array([_number(where, f"grid.{key}", v) for v in spec], float)
    else:
        raise _err(where, f"grid '{key}' must be a list or {{start, stop, num}}, got {spec!r}")
    uniq, counts = np.unique(vals, return_counts=True)
    if np.any(counts > 1):
        raise _err(where, f"grid '{key}' repeats the value {uniq[counts > 1][0]:g}")
    return vals


def _check_key(where, params, key, section):
    from .params import field_info

    if key in INPUTS:
        return
    try:
        field_info(key)
    except ParameterError:
        raise _err(where, f"[{section}] '{key}' is not f_s, T_l or a parameter key "
                          "(dotted, e.g. 'reducer.ratio')") from None  # fmt: skip


def _check_input(where, key, vals):
    v = np.asarray(vals, float)
    if key == "f_s" and np.any(v <= 0):
        raise _err(where, f"'f_s' values must be positive frequencies [Hz], got {v[v <= 0][0]:g}")


def load_config(path) -> SweepConfig:
    """Read and validate a sweep configuration file (TOML; never executed).

    Parameters
    ----------
    path : path
        The TOML file; a parameter file named in it is relative to the file's directory.

    Returns
    -------
    SweepConfig

    Raises
    ------
    ParameterError
        One line naming the file and what is wrong.

    Examples
    --------
    >>> import shutil, tempfile
    >>> from pathlib import Path
    >>> from ifmdh_tf import presets
    >>> from ifmdh_tf.params import save_params
    >>> from ifmdh_tf.sweep import load_config
    >>> d = Path(tempfile.mkdtemp())
    >>> _ = save_params(presets.e_motor2(), d / "motor2.toml")
    >>> _ = (d / "sweep.toml").write_text('''
    ... params = "motor2.toml"
    ... compute = ["steady", "stiffness.local"]
    ... [grid]
    ... f_s = {start = 20.0, stop = 50.0, num = 4}
    ... T_l = [0.0, 100.0]
    ... ''', encoding="utf-8")
    >>> cfg = load_config(d / "sweep.toml")
    >>> cfg.grid["f_s"].tolist(), cfg.compute
    ([20.0, 30.0, 40.0, 50.0], ('steady', 'stiffness.local'))
    >>> Path(cfg.params_source) == d / "motor2.toml"     # relative to the configuration
    True
    >>> round(cfg.params.motor.R_r, 4)                   # E-motor2's rotor resistance [ohm]
    0.2744
    >>> shutil.rmtree(d)
    """
    p = Path(path)
    where = f"sweep config '{p}'"
    if not p.is_file():
        raise ParameterError(f"{where} not found")
    try:
        text = p.read_text(encoding="utf-8")
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{where} is not valid TOML: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ParameterError(f"cannot read {where}: {exc}") from None
    return parse_config(data, base_dir=p.parent, text=text, where=where)


def parse_config(data, *, base_dir=None, text: str | None = None,
                 where: str = "sweep config") -> SweepConfig:  # fmt: skip
    """Validate a configuration given as a dict (the TOML structure); see the module docs.

    Every grid value of every parameter key is applied to the parameter set (all
    combinations of the parameter axes) so that a value a parameter refuses is an
    error here, before any work.

    Examples
    --------
    >>> from ifmdh_tf.sweep import parse_config
    >>> parse_config({"params": "paper", "compute": ["steady"],
    ...               "grid": {"f_s": [30.0], "T_l": [], }})
    Traceback (most recent call last):
    ...
    ifmdh_tf.errors.ParameterError: sweep config: grid 'T_l' is empty
    """
    from .params import Params, load_params

    if not isinstance(data, dict):
        raise _err(where, "must be a table")
    unknown = sorted(set(data) - set(_TOP_KEYS))
    if unknown:
        raise _err(
            where, f"unknown key '{unknown[0]}'; a sweep config takes: {', '.join(_TOP_KEYS)}"
        )
    # params
    if "params" not in data:
        raise _err(where, "missing 'params' (a preset name or a parameter file)")
    src = data["params"]
    if isinstance(src, Params):
        params, source = src, src.name
    elif isinstance(src, str):
        from . import presets

        if src in presets.NAMES:
            source = src
        else:
            path = Path(src)
            if base_dir is not None and not path.is_absolute():
                path = Path(base_dir) / path
            source = str(path)
        try:
            params = load_params(source)
        except ParameterError as exc:
            raise _err(where, f"params: {exc}") from None
    else:
        raise _err(where, f"'params' must be a preset name or a file path, got {src!r}")
    # compute
    if "compute" not in data:
        raise _err(where, f"missing 'compute' (any of {', '.join(COMPUTE)})")
    comp = data["compute"]
    if isinstance(comp, str):
        comp = [comp]
    if not isinstance(comp, list) or not comp:
        raise _err(where, f"'compute' must be a non-empty list of {', '.join(COMPUTE)}")
    for c in comp:
        if c not in COMPUTE:
            raise _err(where, f"compute: unknown item {c!r}; choose from {', '.join(COMPUTE)}")
    if len(set(comp)) != len(comp):
        raise _err(where, "compute lists an item twice")
    compute = tuple(c for c in COMPUTE if c in comp)
    controller = _controller(where, data.get("controller"), "margins" in compute, base_dir)
    # chunk size, description
    chunk = data.get("chunk_size", _DEFAULT_CHUNK)
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise _err(where, f"'chunk_size' must be a positive integer, got {chunk!r}")
    desc = data.get("description", "")
    if not isinstance(desc, str):
        raise _err(where, "'description' must be a string")
    # fixed
    fixed_raw = data.get("fixed", {}) or {}
    if not isinstance(fixed_raw, dict):
        raise _err(where, "[fixed] must be a table of scalars")
    fixed = {}
    for k, v in fixed_raw.items():
        _check_key(where, params, k, "fixed")
        fixed[k] = _number(where, f"fixed.{k}", v)
        if k in INPUTS:
            _check_input(where, k, [fixed[k]])
    # grid
    grid_raw = data.get("grid")
    if grid_raw is None:
        raise _err(where, "missing [grid]")
    if not isinstance(grid_raw, dict) or not grid_raw:
        raise _err(where, "[grid] must be a non-empty table (keys f_s, T_l or parameter keys)")
    grid = {}
    for k, spec in grid_raw.items():
        _check_key(where, params, k, "grid")
        if k in fixed:
            raise _err(where, f"'{k}' is both in [grid] and in [fixed]")
        grid[k] = _axis(where, k, spec)
        if k in INPUTS:
            _check_input(where, k, grid[k])
    for k in INPUTS:
        if k not in grid and k not in fixed:
            raise _err(where, f"'{k}' is neither in [grid] nor in [fixed]")
    # apply the fixed parameters, then check every value of every parameter axis
    fixed_params = {k: v for k, v in fixed.items() if k not in INPUTS}
    if fixed_params:
        try:
            params = params.replace(fixed_params)
        except ParameterError as exc:
            raise _err(where, f"[fixed]: {exc}") from None
    axes = [k for k in grid if k not in INPUTS]
    for k in axes:
        for v in grid[k]:
            try:
                params.replace({k: float(v)})
            except ParameterError as exc:
                raise _err(where, f"grid '{k}' value {v:g}: {exc}") from None
    if len(axes) > 1:
        for combo in itertools.product(*(grid[k] for k in axes)):
            try:
                params.replace(dict(zip(axes, map(float, combo), strict=True)))
            except ParameterError as exc:
                vals = ", ".join(f"{k} = {v:g}" for k, v in zip(axes, combo, strict=True))
                raise _err(where, f"grid combination {vals}: {exc}") from None
    if text is None:
        text = json.dumps({k: v for k, v in data.items() if k != "params"} | {"params": source},
                          default=str)  # fmt: skip
    return SweepConfig(params=params, params_source=source, grid=grid, fixed=fixed,
                       compute=compute, chunk_size=chunk, description=desc, text=text,
                       where=where, controller=controller)  # fmt: skip


def _controller(where, src, needed: bool, base_dir):
    """The sweep's controller (``controller = "CTRL.toml"``), required by ``margins``."""
    from .controller import Controller, load_controller

    if src is None:
        if needed:
            raise _err(where, "compute 'margins' needs controller = \"CTRL.toml\" in the config")
        return None
    if isinstance(src, Controller):
        return src
    if not isinstance(src, str):
        raise _err(where, f"'controller' must be a controller file path, got {src!r}")
    path = Path(src)
    if base_dir is not None and not path.is_absolute():
        path = Path(base_dir) / path
    try:
        return load_controller(path)
    except ParameterError as exc:
        raise _err(where, f"controller: {exc}") from None


# ---------------------------------------------------------------------------------------------
# tasks
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class _Task:
    index: int
    combo: tuple  # indices into the parameter axes
    start: int  # first flat index in the (f_s, T_l) plane
    stop: int
    changes: dict  # parameter key -> value for this combination
    f: np.ndarray
    T: np.ndarray


def _tasks(cfg: SweepConfig):
    f_vals, T_vals = cfg.input_values("f_s"), cfg.input_values("T_l")
    F, TT = np.meshgrid(f_vals, T_vals, indexing="ij")
    F, TT = F.ravel(), TT.ravel()
    n_plane = F.size
    axes = cfg.param_axes
    tasks = []
    k = 0
    for combo in itertools.product(*(range(len(cfg.grid[a])) for a in axes)):
        changes = {a: float(cfg.grid[a][i]) for a, i in zip(axes, combo, strict=True)}
        for start in range(0, n_plane, cfg.chunk_size):
            stop = min(start + cfg.chunk_size, n_plane)
            tasks.append(_Task(k, combo, start, stop, changes, F[start:stop], TT[start:stop]))
            k += 1
    return tasks, n_plane


def _variables(compute):
    names = []
    if "steady" in compute:
        names += list(model.CHANNELS)
    for c in compute:
        if c.startswith("stiffness."):
            names.append("K_s_" + c.split(".", 1)[1])
    if "margins" in compute:
        names += list(MARGINS)
    return names


@lru_cache(maxsize=16)
def _jac_vec(signature):
    """Vectorised ∂f/∂x of the symbolic model (for the poles)."""
    from . import codegen

    m = model.specialise(*signature)
    code = codegen.compiled(*signature)
    args = [m.t, list(m.states), list(m.inputs), list(code.param_syms)]
    J = m.rhs.jacobian(list(m.states))
    return codegen.lambdify(args, [e + 0 * m.inputs[0] for e in J], vectorised=True)


def _poles(params, op, f, T):
    from . import codegen

    bound = codegen.bind(params)
    fn = bound.bind_function(_jac_vec(model.signature(params)), vectorised=True)
    n = f.size
    x = np.asarray(op.x, float).reshape(7, n)
    out = np.full((n, _N_POLES), np.nan + 0j)
    ok = np.all(np.isfinite(x), axis=0)
    if not np.any(ok):
        return out
    xs = [v[ok] for v in x]
    with np.errstate(all="ignore"):
        vals = fn(0.0, xs, [f[ok], T[ok]], bound.p)
    m = int(ok.sum())
    A = np.array([np.broadcast_to(np.asarray(v, float), (m,)) for v in vals]).reshape(7, 7, m)
    eig = np.linalg.eigvals(np.moveaxis(A, -1, 0))
    order = np.lexsort((eig.imag, np.abs(eig)), axis=-1)
    out[ok] = np.take_along_axis(eig, order, axis=-1)
    return out


def _margins(params, controller, f, T, reason):
    from .design import margins

    out = {k: np.full(f.size, np.nan) for k in MARGINS}
    for k in np.flatnonzero(reason == ""):
        m = margins(params, controller, float(f[k]), float(T[k]))
        out["gain_margin_dB"][k] = m.gain_margin_dB
        out["phase_margin_deg"][k] = m.phase_margin_deg
        out["crossover_rad_s"][k] = m.crossover_rad_s
        out["loop_stable"][k] = float(m.stable)
    return out


def _evaluate(params, f, T, compute, controller=None):
    """All requested quantities at flat points (one parameter set); dict of arrays."""
    from .steady import steady_state
    from .stiffness import RPM, _core

    out = {}
    stiff = [c.split(".", 1)[1] for c in compute if c.startswith("stiffness.")]
    if stiff:
        res = _core(params, f, T, sides=("output",))
        op = res["op"]
        reason = res["reason"].astype(str)
        for d in stiff:
            out[f"K_s_{d}"] = res["output"][f"K_{d}"] / RPM
    else:
        op = steady_state(params, f, T, check_stability=False)
        reason = np.asarray(op.reason, dtype=str).ravel()
    if "steady" in compute:
        for ch in model.CHANNELS:
            v = np.array(np.asarray(op[ch], float).ravel())
            v[reason != ""] = np.nan
            out[ch] = v
    if "poles" in compute:
        P = _poles(params, op, f, T)
        P[reason != ""] = np.nan
        out["pole_re"] = P.real.copy()
        out["pole_im"] = P.imag.copy()
    if "margins" in compute:
        out.update(_margins(params, controller, f, T, reason))
    out["reason"] = reason
    return out


def _empty(names, n, reason):
    out = {k: np.full(n, np.nan) for k in names if not k.startswith("pole")}
    if "pole_re" in names:
        out["pole_re"] = np.full((n, _N_POLES), np.nan)
        out["pole_im"] = np.full((n, _N_POLES), np.nan)
    out["reason"] = np.full(n, reason, dtype=object)
    return out


def _run_task(base, task: _Task, compute, controller=None):
    """Evaluate one task; never raises for a failing point (NaN and a reason instead)."""
    names = _names(compute)
    n = task.stop - task.start
    try:
        params = base.replace(task.changes) if task.changes else base
    except IfmdhError as exc:
        return task.index, _empty(names, n, f"parameters refused: {' '.join(str(exc).split())}")
    try:
        return task.index, _evaluate(params, task.f, task.T, compute, controller)
    except Exception:  # noqa: BLE001 - isolate the failing point(s), keep the sweep going
        out = _empty(names, n, "")
        for k in range(n):
            try:
                one = _evaluate(params, task.f[k : k + 1], task.T[k : k + 1], compute, controller)
            except Exception as exc:  # noqa: BLE001
                msg = " ".join(str(exc).split()) or type(exc).__name__
                out["reason"][k] = f"failed: {type(exc).__name__}: {msg}"[:500]
                continue
            for name, v in one.items():
                out[name][k] = v[0]
        return task.index, out


def _names(compute):
    names = _variables(compute)
    if "poles" in compute:
        names += ["pole_re", "pole_im"]
    return names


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
            np.savez(fh, **{k: np.asarray(v) if k != "reason" else np.asarray(v, dtype=str)
                            for k, v in arrays.items()})  # fmt: skip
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
    >>> from ifmdh_tf.sweep import run_sweep
    >>> ds = run_sweep({"params": "paper", "compute": ["stiffness.secant"],
    ...                 "grid": {"reducer.ratio": [1.0, 2.0, 4.0]},
    ...                 "fixed": {"f_s": 27.74, "T_l": 50.0}}, progress=False)
    >>> dict(ds.sizes), ds.attrs["engine"], ds.attrs["failed_points"]
    ({'reducer.ratio': 3}, 'embedded', 0)
    >>> k = ds["K_s_secant"]
    >>> (k / k.isel({"reducer.ratio": 0})).round(1).values.tolist()   # K_s grows as r²
    [1.0, 4.0, 16.0]
    """
    from tqdm.auto import tqdm

    if isinstance(config, SweepConfig):
        cfg = config
    elif isinstance(config, dict):
        cfg = parse_config(config)
    else:
        cfg = load_config(config)
    given = sum(x is not None for x in (workers, executor, scheduler))
    if given > 1:
        raise ParameterError("give at most one of workers, executor and scheduler")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or workers < 1):  # fmt: skip
        raise ParameterError(f"workers must be a positive integer, got {workers!r}")
    tasks, n_plane = _tasks(cfg)
    names = _names(cfg.compute)
    out_path = None if out is None else Path(out)
    if out_path is not None and out_path.parent and not out_path.parent.exists():
        raise ParameterError(f"output directory '{out_path.parent}' does not exist")
    partial = None
    done: dict = {}
    if out_path is not None:
        partial = _Partial(out_path, cfg, len(tasks))
        done = partial.open()
        if partial.discarded:
            print(f"sweep: discarded {partial.discarded} partial task files from a different "
                  f"configuration in {partial.dir}", file=sys.stderr)  # fmt: skip
        elif done:
            print(f"sweep: resuming, {len(done)} of {len(tasks)} tasks already done",
                  file=sys.stderr)  # fmt: skip

    n_combo = max(1, int(np.prod([len(cfg.grid[a]) for a in cfg.param_axes], dtype=np.int64)))
    arrays = {k: np.full((n_combo, n_plane), np.nan) for k in names if not k.startswith("pole")}
    if "pole_re" in names:
        arrays["pole_re"] = np.full((n_combo, n_plane, _N_POLES), np.nan)
        arrays["pole_im"] = np.full((n_combo, n_plane, _N_POLES), np.nan)
    reason = np.full((n_combo, n_plane), "", dtype=object)
    combo_shape = tuple(len(cfg.grid[a]) for a in cfg.param_axes)
    by_index = {t.index: t for t in tasks}

    def store(index, res):
        t = by_index[index]
        c = int(np.ravel_multi_index(t.combo, combo_shape)) if combo_shape else 0
        for k in arrays:
            arrays[k][c, t.start : t.stop] = res[k]
        reason[c, t.start : t.stop] = np.asarray(res["reason"], dtype=object)

    bar = tqdm(total=cfg.size, unit="pt", desc="sweep", file=sys.stderr, leave=False,
               disable=(None if progress is None else not progress))  # fmt: skip
    try:
        for k, res in done.items():
            if k in by_index:
                store(k, res)
                bar.update(by_index[k].stop - by_index[k].start)
        todo = [t for t in tasks if t.index not in done]
        engine = "embedded"
        client = None
        ex = None
        own = False
        try:
            if scheduler is not None:
                try:
                    from distributed import Client
                except ImportError:  # pragma: no cover - distributed is a dependency here
                    raise ParameterError("--scheduler needs the 'distributed' package") from None
                try:
                    client = Client(scheduler, timeout=SCHEDULER_TIMEOUT)
                except (OSError, TimeoutError, ValueError) as exc:
                    raise ParameterError(
                        f"cannot connect to the Dask scheduler at '{scheduler}': {exc}"
                    ) from None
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
                    index, res = _run_task(cfg.params, t, cfg.compute, cfg.controller)
                    if partial is not None:
                        partial.save(index, res)
                    store(index, res)
                    bar.update(t.stop - t.start)
            else:
                futures = [ex.submit(_run_task, cfg.params, t, cfg.compute, cfg.controller)
                           for t in todo]  # fmt: skip
                for fut in cf.as_completed(futures):
                    index, res = fut.result()
                    if partial is not None:
                        partial.save(index, res)
                    store(index, res)
                    bar.update(by_index[index].stop - by_index[index].start)
        finally:
            if own:
                ex.shutdown(cancel_futures=True)
            if client is not None:
                client.close()
    finally:
        bar.close()

    ds = _dataset(cfg, arrays, reason, engine)
    if out_path is not None:
        tmp = out_path.with_name(f".{out_path.name}.tmp")
        _write_netcdf(ds, tmp)
        os.replace(tmp, out_path)
        partial.remove()
    return ds


def _netcdf_engine() -> str:
    """netCDF4 when importable, else h5netcdf (which needs h5py)."""
    for engine, module in (("netcdf4", "netCDF4"), ("h5netcdf", "h5py")):
        try:
            __import__(module)
        except ImportError:
            continue
        return engine
    raise ParameterError("writing netCDF needs the netCDF4 package (or h5netcdf with h5py)")


def _write_netcdf(ds, path):
    ds.to_netcdf(path, engine=_netcdf_engine())


def _dataset(cfg: SweepConfig, arrays, reason, engine):
    import xarray as xr

    from . import __version__
    from .params import field_info

    axes = cfg.param_axes
    inputs = [k for k in INPUTS if k in cfg.grid]
    internal = list(axes) + inputs  # storage order: parameter axes, then f_s, T_l
    shape_int = tuple(len(cfg.grid[k]) for k in internal)
    order = [internal.index(k) for k in cfg.dims]

    def shaped(a, extra=()):
        a = a.reshape(shape_int + extra)
        return np.transpose(a, order + list(range(len(shape_int), len(shape_int) + len(extra))))

    data = {}
    for name, a in arrays.items():
        if name.startswith("pole"):
            part = "real" if name == "pole_re" else "imaginary"
            data[name] = (cfg.dims + ("pole",), shaped(a, (_N_POLES,)),
                          {"units": "rad/s", "long_name": f"{part} part of the linearised "
                           "plant's poles, sorted by magnitude"})  # fmt: skip
        elif name in MARGINS:
            unit, long = MARGINS[name]
            data[name] = (cfg.dims, shaped(a), {"units": unit, "long_name": long})
        elif name.startswith("K_s_"):
            d = name[4:]
            long = f"speed stiffness, definition '{d}', output side (MODEL.md §6)"
            data[name] = (cfg.dims, shaped(a), {"units": "N·m/rpm", "long_name": long})
        else:
            unit = _UNITS[name.rsplit("_", 1)[1]]
            data[name] = (cfg.dims, shaped(a), {"units": unit, "long_name": _LONG[name]})
    data["reason"] = (cfg.dims, shaped(np.asarray(reason, dtype=object)),
                      {"long_name": "empty, or why the point has no values (NaN)"})  # fmt: skip
    coords = {}
    for k in cfg.dims:
        unit = {"f_s": "Hz", "T_l": "N·m"}.get(k) or field_info(k)["unit"]
        long = {"f_s": "supply frequency", "T_l": "load torque"}.get(k) or field_info(k)["doc"]
        coords[k] = (k, cfg.grid[k], {"units": unit, "long_name": long})
    if "poles" in cfg.compute:
        coords["pole"] = ("pole", np.arange(_N_POLES))
    n_bad = int(np.sum(np.asarray(reason, dtype=str) != ""))
    prov = ""
    from . import presets

    if cfg.params_source in presets.NAMES:
        prov = json.dumps(
            {k: v["source"] for k, v in presets.provenance(cfg.params_source).items()}
        )
    import datetime as _dt

    attrs = {
        "title": "ifmdh_tf sweep",
        "description": cfg.description,
        "ifmdh_tf_version": __version__,
        "created_utc": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        "engine": engine,
        "config": cfg.text,
        "config_sha256": cfg.fingerprint(),
        "params_source": cfg.params_source,
        "params_name": cfg.params.name,
        "params_json": json.dumps(_jsonable(cfg.params.to_dict()), sort_keys=True),
        "params_effects": ", ".join(cfg.params.effect_names),
        "params_provenance": prov,
        "fixed_json": json.dumps(cfg.fixed, sort_keys=True),
        "compute": ", ".join(cfg.compute),
        "stiffness_side": "output",
        "stiffness_notes": (
            "K_s_paper: Eqs. (20)-(22) as printed; K_s_secant: T_l/(w_0 - w_T) with the no-load "
            "speed at the same f_s, its T_l -> 0 limit (the local value) where |T_l| < 1e-6 N·m; "
            "K_s_local: -dT_l/dw_T (implicit-function theorem). N·m/rpm."
        ),
        "failed_points": n_bad,
        "Conventions": "units in each variable's 'units' attribute; SI parameters",
    }
    return xr.Dataset(data, coords=coords, attrs=attrs)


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
    dims = " x ".join(f"{k} {n}" for k, n in ds.sizes.items() if k != "pole")
    print(f"wrote {out} ({dims} = {cfg.size} points, {n_bad} without values)")
    return 0
