"""Grids of operating points and parameter values (a sweep's ``[grid]``, ``tune --over``).

A grid is a table whose keys are ``f_s`` [Hz], ``T_l`` [N·m] or dotted parameter keys
(``"reducer.ratio"``), each a list of values or a range ``{start, stop, num}``
(``numpy.linspace``); the points are every combination, the keys' order kept.

Examples
--------
>>> from ifmdh_tf.parameters import grid
>>> grid.grid_axis("over", "T_l", {"start": 0.0, "stop": 100.0, "num": 3}).tolist()
[0.0, 50.0, 100.0]
>>> grid.grid_axis("over", "f_s", [30.0, 30.0])
Traceback (most recent call last):
...
ifmdh_tf.errors.ParameterError: over: grid 'f_s' repeats the value 30
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError

__all__ = ["INPUTS", "grid_number", "grid_axis", "check_grid_key"]

#: the operating inputs a grid may hold beside parameter keys
INPUTS = ("f_s", "T_l")


def _err(where, msg):
    return ParameterError(f"{where}: {msg}")


def grid_number(where: str, key: str, v) -> float:
    """``v`` as a finite float, else a ParameterError naming ``where`` and ``key``."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise _err(where, f"'{key}' values must be numbers, got {v!r}")
    if not math.isfinite(v):
        raise _err(where, f"'{key}' values must be finite, got {v!r}")
    return float(v)


def grid_axis(where: str, key: str, spec) -> np.ndarray:
    """The values of one grid key: a list, or ``{start, stop, num}``; no value twice."""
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
        start = grid_number(where, f"grid.{key}.start", spec["start"])
        stop = grid_number(where, f"grid.{key}.stop", spec["stop"])
        vals = np.linspace(start, stop, num)
    elif isinstance(spec, list):
        if not spec:
            raise _err(where, f"grid '{key}' is empty")
        vals = np.array([grid_number(where, f"grid.{key}", v) for v in spec], float)
    else:
        raise _err(where, f"grid '{key}' must be a list or {{start, stop, num}}, got {spec!r}")
    uniq, counts = np.unique(vals, return_counts=True)
    if np.any(counts > 1):
        raise _err(where, f"grid '{key}' repeats the value {uniq[counts > 1][0]:g}")
    return vals


def check_grid_key(where: str, key: str, section: str = "grid") -> None:
    """Refuse a key that is neither an operating input nor a parameter key."""
    from .params import field_info

    if key in INPUTS:
        return
    try:
        field_info(key)
    except ParameterError:
        raise _err(where, f"[{section}] '{key}' is not f_s, T_l or a parameter key "
                          "(dotted, e.g. 'reducer.ratio')") from None  # fmt: skip
