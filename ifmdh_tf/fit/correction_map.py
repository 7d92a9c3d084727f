"""Correction maps fitted to scattered residuals: the tables of Section 4 of the paper.

:func:`correction_map` turns the residual flow of an identification (measured minus
the fitted plane, at scattered speeds and pressures) into a
:class:`~ifmdh_tf.parameters.params.CorrectionMap` (bilinear, edge-clamped; evaluated by
:mod:`ifmdh_tf.physics.correction`).
"""

from __future__ import annotations

import math

import numpy as np

from ..parameters.sections import CorrectionMap

__all__ = ["correction_map"]


def _levels(v: np.ndarray, max_nodes: int) -> np.ndarray:
    """Grid lines for one axis: the set-point levels if the data cluster, else quantiles."""
    lo, hi = float(v.min()), float(v.max())
    if hi <= lo:
        return np.array([lo])
    tol = 0.02 * (hi - lo)
    s = np.sort(v)
    groups = np.split(s, np.flatnonzero(np.diff(s) > tol) + 1)
    if 2 <= len(groups) <= max_nodes + 2:
        lv = np.array([g.mean() for g in groups])
    else:
        k = int(min(max_nodes, max(2, round(math.sqrt(v.size / 4)))))
        lv = np.quantile(v, np.linspace(0, 1, k))
    lv[0], lv[-1] = lo, hi
    lv = np.unique(lv)
    return lv


def correction_map(speed, pressure, values, *, speeds=None, pressures=None,
                   max_nodes: int = 8, smoothing: float = 1e-3):  # fmt: skip
    """Fit a :class:`~ifmdh_tf.parameters.params.CorrectionMap` to scattered residuals.

    Node values ``v`` minimise ``‖A v − r‖² + λ‖L v‖²`` where ``A`` is the map's own
    bilinear interpolation at the data points and ``L`` the second differences along each
    axis; ``λ = smoothing·mean(diag AᵀA)``, so nodes with data follow the data and nodes
    without data are filled smoothly.

    Parameters
    ----------
    speed, pressure, values : array_like
        Scattered points: speed [rad/s], pressure [Pa], correction flow [m³/s].
    speeds, pressures : array_like, optional
        Grid lines (SI); default the set-point levels of the data (or quantiles).
    max_nodes : int
        Most grid lines per axis when they are chosen automatically.
    smoothing : float
        Relative weight of the second-difference penalty.

    Returns
    -------
    CorrectionMap

    Examples
    --------
    A residual that is bilinear in speed and pressure has no second differences, so the
    fitted map reproduces it exactly, also between the set points:

    >>> import numpy as np
    >>> from ifmdh_tf.fit.correction_map import correction_map
    >>> w, P = np.meshgrid([30.0, 60.0, 90.0], [5e6, 1e7, 1.5e7, 2e7], indexing="ij")
    >>> r = 1e-6 * (w / 100 + P / 2e7)                 # m³/s
    >>> cmap = correction_map(w.ravel(), P.ravel(), r.ravel())
    >>> cmap.values.shape                              # 3 speed x 4 pressure levels
    (3, 4)
    >>> round(float(cmap(45.0, 1.25e7)) / 1e-6, 6)     # 0.45 + 0.625 (µ m³/s)
    1.075
    """
    w = np.asarray(speed, float).ravel()
    P = np.asarray(pressure, float).ravel()
    r = np.asarray(values, float).ravel()
    S = _levels(w, max_nodes) if speeds is None else np.asarray(speeds, float)
    Pg = _levels(P, max_nodes) if pressures is None else np.asarray(pressures, float)
    ns, npr = S.size, Pg.size
    probe = CorrectionMap(S, Pg, np.zeros((ns, npr)), where="correction grid")
    A = np.empty((w.size, ns * npr))
    for j in range(ns * npr):
        e = np.zeros(ns * npr)
        e[j] = 1.0
        A[:, j] = CorrectionMap(probe.speeds, probe.pressures, e.reshape(ns, npr))(w, P)
    rows = []
    for i in range(ns):
        for j in range(1, npr - 1):
            d = np.zeros((ns, npr))
            d[i, j - 1], d[i, j], d[i, j + 1] = 1, -2, 1
            rows.append(d.ravel())
    for j in range(npr):
        for i in range(1, ns - 1):
            d = np.zeros((ns, npr))
            d[i - 1, j], d[i, j], d[i + 1, j] = 1, -2, 1
            rows.append(d.ravel())
    L = np.array(rows) if rows else np.zeros((0, ns * npr))
    AtA = A.T @ A
    lam = smoothing * float(np.mean(np.diag(AtA))) if AtA.size else 0.0
    M = AtA + lam * (L.T @ L) + 1e-12 * max(float(np.mean(np.diag(AtA))), 1e-300) * np.eye(ns * npr)
    v = np.linalg.solve(M, A.T @ r)
    return CorrectionMap(S, Pg, v.reshape(ns, npr), where="correction")
