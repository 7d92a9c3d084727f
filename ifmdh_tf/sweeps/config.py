"""Sweep configurations: the TOML file of ``ifmdh sweep``, read and checked (:ref:`sweep-config`).

A sweep configuration is a TOML file::

    params  = "paper"                      # a preset name or a parameter file (relative to
                                           # the configuration file)
    compute = ["steady", "stiffness.secant", "stiffness.local", "stiffness.paper", "poles"]
    chunk_size = 20000                     # optional: points per task (resume granularity)
    description = "..."                    # optional, copied into the file's attributes
    controller = "pi.toml"                 # needed by compute "margins" (relative to the
                                           # configuration file); with "stiffness.dynamic"
                                           # it adds the closed-loop dynamic stiffness
    omega = [0.1, 1.0, 10.0]               # needed by compute "stiffness.dynamic" [rad/s]

    [grid]                                 # one dimension per key, in this order
    f_s = {start = 10.0, stop = 50.0, num = 41}
    T_l = [0.0, 50.0, 100.0, 150.0]
    "reducer.ratio" = [1.0, 2.0, 4.0]      # any dotted parameter key (quoted)

    [fixed]                                # optional: scalars for f_s, T_l or parameter keys
    "reducer.efficiency" = 0.96

The whole configuration is checked before any work starts (unknown keys, empty
grids, grid values a parameter refuses, missing inputs): a problem is one
:class:`~ifmdh_tf.errors.ParameterError` line naming the key.  Running it is
:func:`ifmdh_tf.sweeps.sweep.run_sweep`.

Examples
--------
>>> from ifmdh_tf.sweeps.config import parse_config
>>> cfg = parse_config({"params": "paper", "compute": ["poles", "steady"],
...                     "grid": {"T_l": [0.0, 50.0]}, "fixed": {"f_s": 30.0}})
>>> cfg.compute, cfg.dims, cfg.size
(('steady', 'poles'), ('T_l',), 2)
"""

from __future__ import annotations

import hashlib
import itertools
import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..parameters.grid import INPUTS, check_grid_key, grid_axis, grid_number
from ..parameters.params import Params

__all__ = ["COMPUTE", "DYNAMIC", "INPUTS", "MARGINS", "SweepConfig", "load_config", "parse_config"]

#: what a sweep can compute
COMPUTE = ("steady", "stiffness.paper", "stiffness.secant", "stiffness.local", "stiffness.dynamic",
           "poles", "margins")  # fmt: skip
#: speed-loop margins (compute "margins", with ``controller = "CTRL.toml"``): name -> (unit, text)
MARGINS = {
    "gain_margin_dB": ("dB", "gain margin of the speed loop"),
    "phase_margin_deg": ("degree", "phase margin of the speed loop"),
    "crossover_rad_s": ("rad/s", "gain-crossover frequency of the speed loop"),
    "loop_stable": ("1", "1 when the linearised closed loop is stable, else 0"),
}
#: dynamic stiffness (compute "stiffness.dynamic", extra dimension ``omega``): name -> (unit, text);
#: the ``_cl_`` pair only with ``controller = "CTRL.toml"``
DYNAMIC = {
    "K_s_dynamic_abs": ("N·m/rpm", "magnitude of the open-loop dynamic stiffness -1/G(jω)"),
    "K_s_dynamic_phase_deg": ("degree", "phase of the open-loop dynamic stiffness -1/G(jω)"),
    "K_s_dynamic_cl_abs": ("N·m/rpm", "magnitude of the closed-loop dynamic stiffness"),
    "K_s_dynamic_cl_phase_deg": ("degree", "phase of the closed-loop dynamic stiffness"),
}
_TOP_KEYS = ("params", "compute", "grid", "fixed", "chunk_size", "description", "controller",
             "omega")  # fmt: skip
_DEFAULT_CHUNK = 20000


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
    >>> from ifmdh_tf.sweeps.sweep import parse_config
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

    params: Params
    params_source: str
    grid: dict
    fixed: dict
    compute: tuple
    chunk_size: int = _DEFAULT_CHUNK
    description: str = ""
    text: str = ""
    where: str = field(default="sweep config", compare=False)
    controller: Any = None  # a Controller (compute 'margins'; closed-loop 'stiffness.dynamic')
    omega: Any = None  # 1-D float array [rad/s] (compute 'stiffness.dynamic')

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
        from .._version import __version__

        blob = json.dumps(
            {
                "params": jsonable(self.params.to_dict()),
                "effects": list(self.params.effect_names),
                "grid": {k: v.tolist() for k, v in self.grid.items()},
                "fixed": self.fixed,
                "compute": list(self.compute),
                "chunk_size": self.chunk_size,
                "controller": self.controller.to_dict() if self.controller is not None else None,
                "omega": None if self.omega is None else self.omega.tolist(),
                "version": __version__,
            },
            sort_keys=True,
        )
        return hashlib.sha256(blob.encode()).hexdigest()


def jsonable(d):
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


_number = grid_number
_axis = grid_axis


def check_key(where, params, key, section):
    check_grid_key(where, key, section)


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
    >>> from ifmdh_tf.parameters.files import save_params
    >>> from ifmdh_tf.sweeps.sweep import load_config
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
    >>> from ifmdh_tf.sweeps.sweep import parse_config
    >>> parse_config({"params": "paper", "compute": ["steady"],
    ...               "grid": {"f_s": [30.0], "T_l": [], }})
    Traceback (most recent call last):
    ...
    ifmdh_tf.errors.ParameterError: sweep config: grid 'T_l' is empty
    """
    if not isinstance(data, dict):
        raise _err(where, "must be a table")
    unknown = sorted(set(data) - set(_TOP_KEYS))
    if unknown:
        raise _err(
            where, f"unknown key '{unknown[0]}'; a sweep config takes: {', '.join(_TOP_KEYS)}"
        )
    params, source = _params_of(where, data, base_dir)
    compute = _compute_of(where, data)
    omega = _omega_of(where, data, compute)
    controller = _controller(where, data.get("controller"), "margins" in compute, base_dir)
    chunk = data.get("chunk_size", _DEFAULT_CHUNK)
    if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
        raise _err(where, f"'chunk_size' must be a positive integer, got {chunk!r}")
    desc = data.get("description", "")
    if not isinstance(desc, str):
        raise _err(where, "'description' must be a string")
    fixed = _fixed_of(where, data, params)
    grid = _grid_of(where, data, params, fixed)
    params = _apply_and_check(where, params, fixed, grid)
    if text is None:
        text = json.dumps({k: v for k, v in data.items() if k != "params"} | {"params": source},
                          default=str)  # fmt: skip
    return SweepConfig(params=params, params_source=source, grid=grid, fixed=fixed,
                       compute=compute, chunk_size=chunk, description=desc, text=text,
                       where=where, controller=controller, omega=omega)  # fmt: skip


def _omega_of(where, data, compute):
    """The angular frequencies [rad/s] of ``stiffness.dynamic`` (``omega = [...]``), checked."""
    raw = data.get("omega")
    if raw is None:
        if "stiffness.dynamic" in compute:
            raise _err(where, "compute 'stiffness.dynamic' needs omega = [...] "
                              "(angular frequencies, rad/s)")  # fmt: skip
        return None
    if "stiffness.dynamic" not in compute:
        raise _err(where, "'omega' is only used with compute 'stiffness.dynamic'")
    if not isinstance(raw, list) or not raw:
        raise _err(where, f"'omega' must be a non-empty list of angular frequencies [rad/s], "
                          f"got {raw!r}")  # fmt: skip
    vals = np.array([_number(where, "omega", v) for v in raw], float)
    if np.any(vals <= 0):
        raise _err(where, f"'omega' values must be positive angular frequencies [rad/s], "
                          f"got {vals[vals <= 0][0]:g}")  # fmt: skip
    uniq, counts = np.unique(vals, return_counts=True)
    if np.any(counts > 1):
        raise _err(where, f"'omega' repeats the value {uniq[counts > 1][0]:g}")
    return vals


def _controller(where, src, needed: bool, base_dir):
    """The sweep's controller (``controller = "CTRL.toml"``), required by ``margins``."""
    from ..closed_loop.controller import Controller, load_controller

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


def _params_of(where, data, base_dir):
    """The base parameter set and its source (preset name or resolved file path)."""
    from ..parameters import presets
    from ..parameters.files import load_params
    from ..parameters.params import Params

    if "params" not in data:
        raise _err(where, "missing 'params' (a preset name or a parameter file)")
    src = data["params"]
    if isinstance(src, Params):
        return src, src.name
    if not isinstance(src, str):
        raise _err(where, f"'params' must be a preset name or a file path, got {src!r}")
    if src in presets.NAMES:
        source = src
    else:
        path = Path(src)
        if base_dir is not None and not path.is_absolute():
            path = Path(base_dir) / path
        source = str(path)
    try:
        return load_params(source), source
    except ParameterError as exc:
        raise _err(where, f"params: {exc}") from None


def _compute_of(where, data) -> tuple:
    """The ``compute`` items, in the order of :data:`COMPUTE`."""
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
    return tuple(c for c in COMPUTE if c in comp)


def _fixed_of(where, data, params) -> dict:
    """The ``[fixed]`` scalars, checked."""
    fixed_raw = data.get("fixed", {}) or {}
    if not isinstance(fixed_raw, dict):
        raise _err(where, "[fixed] must be a table of scalars")
    fixed = {}
    for k, v in fixed_raw.items():
        check_key(where, params, k, "fixed")
        fixed[k] = _number(where, f"fixed.{k}", v)
        if k in INPUTS:
            _check_input(where, k, [fixed[k]])
    return fixed


def _grid_of(where, data, params, fixed) -> dict:
    """The ``[grid]`` axes (key -> 1-D array), checked; every input is gridded or fixed."""
    grid_raw = data.get("grid")
    if grid_raw is None:
        raise _err(where, "missing [grid]")
    if not isinstance(grid_raw, dict) or not grid_raw:
        raise _err(where, "[grid] must be a non-empty table (keys f_s, T_l or parameter keys)")
    grid = {}
    for k, spec in grid_raw.items():
        check_key(where, params, k, "grid")
        if k in fixed:
            raise _err(where, f"'{k}' is both in [grid] and in [fixed]")
        grid[k] = _axis(where, k, spec)
        if k in INPUTS:
            _check_input(where, k, grid[k])
    for k in INPUTS:
        if k not in grid and k not in fixed:
            raise _err(where, f"'{k}' is neither in [grid] nor in [fixed]")
    return grid


def _apply_and_check(where, params, fixed, grid):
    """``params`` with the fixed parameters applied; every value of every parameter axis,
    and every combination of them, is tried on it (a refused value is an error now)."""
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
    return params
