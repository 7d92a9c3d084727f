"""Flow-correction maps C_p(ω_p, P) and C_m(ω_m, P) (paper Section 4, :ref:`model-equations`).

A map is a table over (speed, pressure), interpolated bilinearly and clamped
at the edges (constant beyond the last grid line), zero when absent.  These are
the "time-varying parameters" of the pressure link: the model re-evaluates
them from the state at every step.  This module evaluates a map and its
partial derivatives, vectorised (numpy) and as fast scalar closures for the
generated right-hand side.
"""

from __future__ import annotations

from bisect import bisect_right

import numpy as np

__all__ = ["evaluate", "gradient", "scalar_functions", "vector_functions", "zero_functions"]


def _locate(axis: np.ndarray, x: np.ndarray):
    """Cell index and weight for clamped linear interpolation; dweight/dx (0 when clamped)."""
    n = axis.size
    if n == 1:
        z = np.zeros_like(x, dtype=int)
        return z, np.zeros_like(x, dtype=float), np.zeros_like(x, dtype=float)
    xc = np.clip(x, axis[0], axis[-1])
    i = np.clip(np.searchsorted(axis, xc, side="right") - 1, 0, n - 2)
    h = axis[i + 1] - axis[i]
    w = (xc - axis[i]) / h
    inside = (x >= axis[0]) & (x <= axis[-1])
    dw = np.where(inside, 1.0 / h, 0.0)
    return i, w, dw


def evaluate(cmap, speed, pressure):
    """Correction flow [m³/s] of ``cmap`` at ``speed`` [rad/s] and ``pressure`` [Pa].

    Examples
    --------
    >>> from ifmdh_tf.parameters.params import CorrectionMap
    >>> m = CorrectionMap([0.0, 100.0], [0.0, 1e7], [[0.0, 1e-6], [2e-6, 3e-6]])
    >>> round(float(evaluate(m, 50.0, 5e6)), 15)
    1.5e-06
    >>> float(evaluate(m, 500.0, 2e7))   # clamped at the edges
    3e-06
    """
    return _bilinear(cmap, speed, pressure)[0]


def gradient(cmap, speed, pressure):
    """Partial derivatives (∂C/∂speed, ∂C/∂P) of the map (zero where it is clamped).

    Examples
    --------
    >>> from ifmdh_tf.parameters.params import CorrectionMap
    >>> m = CorrectionMap([0.0, 100.0], [0.0, 1e7], [[0.0, 1e-6], [2e-6, 3e-6]])
    >>> [round(float(g), 20) for g in gradient(m, 50.0, 5e6)]
    [2e-08, 1e-13]
    """
    _, dw, dp = _bilinear(cmap, speed, pressure)
    return dw, dp


def _bilinear(cmap, speed, pressure):
    s = np.asarray(speed, dtype=float)
    p = np.asarray(pressure, dtype=float)
    s, p = np.broadcast_arrays(s, p)
    v = cmap.values
    i, a, da = _locate(cmap.speeds, s)
    j, b, db = _locate(cmap.pressures, p)
    ni, nj = v.shape
    i1 = np.minimum(i + 1, ni - 1)
    j1 = np.minimum(j + 1, nj - 1)
    v00, v01, v10, v11 = v[i, j], v[i, j1], v[i1, j], v[i1, j1]
    val = (1 - a) * ((1 - b) * v00 + b * v01) + a * ((1 - b) * v10 + b * v11)
    d_s = da * ((1 - b) * (v10 - v00) + b * (v11 - v01))
    d_p = db * ((1 - a) * (v01 - v00) + a * (v11 - v10))
    return val, d_s, d_p


def scalar_functions(cmap):
    """Fast scalar closures ``(f, f_speed, f_pressure)`` for the generated RHS.

    They agree with :func:`evaluate` and :func:`gradient` to rounding.

    Examples
    --------
    >>> from ifmdh_tf.parameters.params import CorrectionMap
    >>> f, f_w, f_p = scalar_functions(CorrectionMap([0.0, 100.0], [0.0, 1e7], [[0.0, 1e-6],
    ...     [2e-6, 3e-6]]))
    >>> round(f(50.0, 5e6), 15)
    1.5e-06
    """
    if cmap is None:
        return zero_functions()
    S = [float(x) for x in cmap.speeds]
    P = [float(x) for x in cmap.pressures]
    V = [[float(x) for x in row] for row in cmap.values]
    ns, np_ = len(S), len(P)

    def loc(axis, n, x):
        if n == 1:
            return 0, 0, 0.0, 0.0
        if x <= axis[0]:
            return 0, 1, 0.0, 0.0 if x < axis[0] else 1.0 / (axis[1] - axis[0])
        if x >= axis[-1]:
            return n - 2, n - 1, 1.0, 0.0 if x > axis[-1] else 1.0 / (axis[-1] - axis[-2])
        k = bisect_right(axis, x) - 1
        h = axis[k + 1] - axis[k]
        return k, k + 1, (x - axis[k]) / h, 1.0 / h

    def parts(w, p):
        i, i1, a, da = loc(S, ns, w)
        j, j1, b, db = loc(P, np_, p)
        return V[i][j], V[i][j1], V[i1][j], V[i1][j1], a, b, da, db

    def f(w, p):
        v00, v01, v10, v11, a, b, _, _ = parts(w, p)
        return (1 - a) * ((1 - b) * v00 + b * v01) + a * ((1 - b) * v10 + b * v11)

    def f_w(w, p):
        v00, v01, v10, v11, a, b, da, _ = parts(w, p)
        return da * ((1 - b) * (v10 - v00) + b * (v11 - v01))

    def f_p(w, p):
        v00, v01, v10, v11, a, b, _, db = parts(w, p)
        return db * ((1 - a) * (v01 - v00) + a * (v11 - v10))

    return f, f_w, f_p


def vector_functions(cmap):
    """Vectorised closures ``(f, f_speed, f_pressure)`` of :func:`evaluate` and
    :func:`gradient`, for the generated vectorised functions (outputs, steady states).

    Examples
    --------
    >>> import numpy as np
    >>> from ifmdh_tf.parameters.params import CorrectionMap
    >>> f, f_w, f_p = vector_functions(CorrectionMap([0.0, 100.0], [0.0, 1e7], [[0.0, 1e-6],
    ...     [2e-6, 3e-6]]))
    >>> np.round(f(np.array([0.0, 50.0]), np.array([0.0, 5e6])), 15).tolist()
    [0.0, 1.5e-06]
    """
    if cmap is None:
        return zero_functions()

    def f(w, p):
        return evaluate(cmap, w, p)

    def f_w(w, p):
        return gradient(cmap, w, p)[0]

    def f_p(w, p):
        return gradient(cmap, w, p)[1]

    return f, f_w, f_p


def _zero(w, p):
    return 0.0 * w * p


def zero_functions():
    """Closures of an absent map (identically zero).

    Examples
    --------
    >>> f, _, _ = zero_functions()
    >>> f(10.0, 1e6)
    0.0
    """
    return _zero, _zero, _zero
