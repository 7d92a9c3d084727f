"""Optional numba-compiled functions (``pip install "ifmdh_tf[jit]"``): the switch, and the
generated right-hand side and Jacobian with odeint's signature.

``jit=True`` (or ``IFMDH_TF_JIT=1``) of ``simulate`` and the loops runs the whole integration
in compiled code (:mod:`ifmdh_tf.numeric.solver`: Rodas4 with the generated functions,
cached on disk);
:func:`enabled` is that switch.  :func:`functions` are the plant's
generated right-hand side and Jacobian of :mod:`.codegen` compiled with numba together with
the piecewise-linear input interpolation, with the signature of
:func:`scipy.integrate.odeint` (LSODA then calls machine code, one call per evaluation), for
other solvers (the benchmarks pass them to SUNDIALS' CVODE).  Their compilation costs a
second or two per model specialisation and process.

Specialisations with correction maps are not compiled (their table lookup is a
Python closure); they run on the plain path.  Everything works without numba.

Examples
--------
>>> from ifmdh_tf.numeric import jit
>>> isinstance(jit.available(), bool)
True
"""

from __future__ import annotations

import contextlib
import contextvars
import functools
import math
import os
import types

import numpy as np

__all__ = ["available", "enabled", "functions", "loop_args", "default", "scoped"]

_CACHE: dict = {}
#: the default of ``jit=None`` inside :func:`default` (None: the environment variable)
_DEFAULT: contextvars.ContextVar = contextvars.ContextVar("ifmdh_tf_jit", default=None)


def available() -> bool:
    """True when numba can be imported.

    Examples
    --------
    >>> from ifmdh_tf.numeric import jit
    >>> isinstance(jit.available(), bool)
    True
    """
    try:
        import numba  # noqa: F401
    except Exception:  # pragma: no cover - depends on the environment
        return False
    return True


def enabled(requested: bool | None) -> bool:
    """Whether to use the compiled path: ``requested``, else the default of the enclosing
    :func:`default` block, else the ``IFMDH_TF_JIT`` variable.

    Examples
    --------
    >>> from ifmdh_tf.numeric import jit
    >>> jit.enabled(False)
    False
    """
    if requested is None:
        requested = _DEFAULT.get()
    if requested is None:
        requested = os.environ.get("IFMDH_TF_JIT", "0").lower() in ("1", "true", "yes")
    return bool(requested) and available()


@contextlib.contextmanager
def default(requested: bool | None):
    """Within the block, ``jit=None`` means ``requested`` (None: unchanged): how a workflow
    (a fit, a diagnosis) passes its ``jit`` to every simulation and sensitivity it runs.

    Raises
    ------
    ParameterError
        For ``requested=True`` without numba.

    Examples
    --------
    >>> from ifmdh_tf.numeric import jit
    >>> with jit.default(False):
    ...     jit.enabled(None)
    False
    """
    if requested and not available():
        from ..errors import ParameterError

        raise ParameterError("jit=True needs numba: pip install 'ifmdh_tf[jit]'")
    token = _DEFAULT.set(_DEFAULT.get() if requested is None else bool(requested))
    try:
        yield
    finally:
        _DEFAULT.reset(token)


def scoped(fn):
    """Decorate a workflow whose keyword ``jit`` is the default of every simulation and
    sensitivity inside it (:func:`default`).

    Examples
    --------
    >>> from ifmdh_tf.numeric import jit
    >>> @jit.scoped
    ... def work(*, jit=None):
    ...     from ifmdh_tf.numeric.jit import enabled
    ...     return enabled(None)
    >>> work(jit=False)
    False
    """

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with default(kwargs.get("jit")):
            return fn(*args, **kwargs)

    return wrapper


def _helpers(nb):
    @nb.njit(cache=False)
    def ssqrt(x):
        return math.copysign(math.sqrt(abs(x)), x)

    @nb.njit(cache=False)
    def ssqrt_d(x):
        return 0.5 / math.sqrt(max(abs(x), 1.0))  # runtime.SSQRT_FLOOR

    @nb.njit(cache=False)
    def pospart(x):
        return x if x > 0 else 0.0

    @nb.njit(cache=False)
    def step(x):
        return 1.0 if x > 0 else 0.0

    @nb.njit(cache=False)
    def qround(x):
        return math.floor(x + 0.5)

    @nb.njit(cache=False)
    def qabs(x):
        return x * abs(x)

    @nb.njit(cache=False)
    def absd(x):
        return 2.0 * abs(x)

    return {"ssqrt": ssqrt, "ssqrt_d": ssqrt_d, "pospart": pospart, "step": step,
            "qround": qround, "qabs": qabs, "absd": absd}  # fmt: skip


def _jitted(nb, helpers, fn):
    g = dict(fn.__globals__)
    g.update(helpers)
    return nb.njit(types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__))


def _compile(code):
    import numba as nb

    helpers = _helpers(nb)
    f_model = _jitted(nb, helpers, code.rhs)
    j_model = _jitted(nb, helpers, code.jac_x)

    @nb.njit
    def inputs(t, tab):
        tb = tab[0]
        n = tb.size
        k = np.searchsorted(tb, t, side="right") - 1
        if k < 0:
            return tab[1, 0], tab[3, 0]
        if k >= n - 1:
            return tab[1, n - 1], tab[3, n - 1]
        dt = t - tb[k]
        return tab[1, k] + tab[2, k] * dt, tab[3, k] + tab[4, k] * dt

    # two arguments after (y, t): each array argument costs odeint's call into numba
    # its unboxing, and the right-hand side is called thousands of times per record
    @nb.njit
    def rhs(y, t, tab, p):
        r = f_model(t, y, inputs(t, tab), p)
        out = np.empty(7)
        for i in range(7):
            out[i] = r[i]
        return out

    @nb.njit
    def jac(y, t, tab, p):
        r = j_model(t, y, inputs(t, tab), p)
        out = np.empty((7, 7))
        for i in range(7):
            for j in range(7):
                out[i, j] = r[i][j]
        return out

    return rhs, jac


def functions(bound):
    """Compiled ``(rhs, jac)`` with odeint's signature ``f(y, t, *args)``, or None.

    ``args`` are ``(tab, p)``: the input table (``input_table``) and the parameter
    vector (see ``odeint_args``).  None when numba is missing or
    the specialisation has correction maps.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.numeric import codegen, jit
    >>> from ifmdh_tf.parameters.params import CorrectionMap
    >>> flat = CorrectionMap([0.0], [0.0], [[0.0]])
    >>> p = ifmdh_tf.presets.paper().replace({"pump.correction": flat})
    >>> jit.functions(codegen.bind(p)) is None      # maps run on the plain path
    True
    """
    if not available() or any(bound.code.maps):
        return None
    key = (bound.code.effects, bound.code.maps)
    fns = _CACHE.get(key)
    if fns is None:
        fns = _compile(bound.code)
        _CACHE[key] = fns
    return fns


def input_table(sig) -> np.ndarray:
    """The breakpoints, values and slopes of an
    :class:`~ifmdh_tf.numeric.signals.InputSignal` as one (5, n) table: t, f_s, its slope,
    T_l, its slope (the slopes end with 0: held after the last breakpoint)."""
    n = len(sig.t)
    return np.array([np.asarray(sig.t, float), np.asarray(sig.f, float),
                     np.append(np.asarray(sig.sf, float), 0.0)[:n], np.asarray(sig.T, float),
                     np.append(np.asarray(sig.sT, float), 0.0)[:n]])  # fmt: skip


def odeint_args(sig, p) -> tuple:
    """The extra odeint arguments of :func:`functions` for an
    :class:`~ifmdh_tf.simulation.fast_path.InputSignal`: its ``input_table`` and the
    parameter vector ``p``."""
    return input_table(sig), np.asarray(p, float)


def loop_args(sig, ff, c) -> tuple:
    """The compiled loop's ``data`` (:func:`ifmdh_tf.numeric.solver.pack`): the inputs (an
    :class:`~ifmdh_tf.numeric.signals.InputSignal` of the reference and T_l) and the feedforward
    signal (or None) as tables of breakpoints, values and slopes, and the constants ``c``
    of the loop's code."""
    tab = input_table(sig)
    fftab = np.zeros((3, 1)) if ff is None else input_table(ff)[:3]
    return tab, fftab, np.asarray(c["rhs"], float), np.asarray(c["jac"], float)
