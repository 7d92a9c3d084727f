"""Where generated code runs: its namespace and helper functions, without sympy.

sympy's ``lambdify`` (:mod:`ifmdh_tf.numeric.codegen`) writes the model's functions as Python
source that calls the model's helpers (signed square root, correction maps, ...) and
math or numpy by their bare names.  The same source, pre-generated in
``ifmdh_tf.numeric._generated``, is run here in the namespace lambdify would give it, built
the same way but without importing sympy: a steady state from pre-generated code starts
without the symbolic machinery (tests/test_startup.py checks the namespace is sympy's,
name for name).

Examples
--------
>>> from ifmdh_tf.numeric import runtime
>>> f = runtime.from_source("def f(x): return [ssqrt(x), exp(0.0)]", "f", False)
>>> f(-4.0)
[-2.0, 1.0]
"""

from __future__ import annotations

import builtins
import math
import types
from functools import lru_cache

import numpy as np

__all__ = ["SSQRT_FLOOR", "SCALAR_FUNCS", "NUMPY_FUNCS", "MAP_NAMES", "placeholder", "namespace",
           "from_source", "rebind"]  # fmt: skip


def _scalar_ssqrt(x):
    return math.copysign(math.sqrt(abs(x)), x)


#: below this abs(P) [Pa] the slope of sign(P)·sqrt(abs(P)) is held at its value there: the true
#: slope is infinite at P = 0, where a record at standstill sits, and 0·inf (a neutral
#: turbulent leakage) would make the Jacobian and the sensitivities NaN
SSQRT_FLOOR = 1.0


def _scalar_ssqrt_d(x):
    return 0.5 / math.sqrt(max(abs(x), SSQRT_FLOOR))


#: the model's helper functions in scalar (math) code
SCALAR_FUNCS = {
    "ssqrt": _scalar_ssqrt,
    "ssqrt_d": _scalar_ssqrt_d,
    "pospart": lambda x: x if x > 0 else 0.0,
    "step": lambda x: 1.0 if x > 0 else 0.0,
    "qround": lambda x: float(math.floor(x + 0.5)),
    "qabs": lambda x: x * abs(x),
    "absd": lambda x: 2.0 * abs(x),
}


def _np_ssqrt_d(x):
    return 0.5 / np.sqrt(np.maximum(np.abs(x), SSQRT_FLOOR))


#: the model's helper functions in vectorised (numpy) code
NUMPY_FUNCS = {
    "ssqrt": lambda x: np.sign(x) * np.sqrt(np.abs(x)),
    "ssqrt_d": _np_ssqrt_d,
    "pospart": lambda x: np.maximum(x, 0.0),
    "step": lambda x: np.where(np.asarray(x) > 0, 1.0, 0.0),
    "qround": lambda x: np.floor(np.asarray(x, float) + 0.5),
    "qabs": lambda x: x * np.abs(x),
    "absd": lambda x: 2.0 * np.abs(x),
}
#: the correction-map functions, bound to a parameter set's maps by :func:`rebind`
MAP_NAMES = ("C_p", "C_p_dw", "C_p_dP", "C_m", "C_m_dw", "C_m_dP")


def placeholder(*_a):  # replaced by codegen.bind(); never called
    raise RuntimeError("correction map not bound")


@lru_cache(maxsize=2)
def _base_namespace(vectorised: bool) -> dict:
    """What ``lambdify(..., modules=[helpers, "numpy" or "math"])`` gives its functions as
    globals, built the way sympy builds it but without importing sympy (pre-generated code
    runs in it; tests/test_startup.py checks it is the namespace sympy gives, name for name).
    """
    ns: dict = {}
    if vectorised:  # sympy's "numpy" module entry: its imports, default I and translations
        ns["I"] = 1j
        exec("import numpy; from numpy import *; from numpy.linalg import *", {}, ns)
        ns["Heaviside"] = ns["heaviside"]
    else:  # "math"
        exec("from math import *", {}, ns)
        ns.update(ceiling=ns["ceil"], E=ns["e"], ln=ns["log"])
    ns.setdefault("Abs", abs)
    ns.update(NUMPY_FUNCS if vectorised else SCALAR_FUNCS)
    ns.update({n: placeholder for n in MAP_NAMES})
    ns.update({"builtins": builtins, "range": range})
    return ns


def namespace(vectorised: bool) -> dict:
    """The globals lambdify gives generated code (math or numpy, plus the helper functions)."""
    return dict(_base_namespace(vectorised))


def from_source(src: str, name: str, vectorised: bool):
    """The function ``name`` defined by the generated source ``src``."""
    import hashlib
    import linecache

    ns = namespace(vectorised)
    filename = f"<ifmdh_tf generated {name} {hashlib.sha1(src.encode()).hexdigest()[:12]}>"
    # kept by linecache (no mtime: never checked), so inspect.getsource finds the text, as it
    # does for lambdify's functions (the compiled solver reads it)
    linecache.cache[filename] = (len(src), None, src.splitlines(True), filename)
    exec(compile(src, filename, "exec"), ns)  # trusted package text
    return ns[name]


def rebind(fn, mapping: dict):
    """A copy of a generated function whose globals resolve the map names to ``mapping``."""
    g = dict(fn.__globals__)
    g.update(mapping)
    return types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__, fn.__closure__)
