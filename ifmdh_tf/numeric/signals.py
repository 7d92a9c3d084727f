"""The inputs of a record between its samples: piecewise linear in time (f_s, T_l), fast to
evaluate at a scalar time, as every solver path integrates them.

Examples
--------
>>> from ifmdh_tf.numeric.signals import InputSignal
>>> InputSignal([0.0, 1.0], [20.0, 30.0], [0.0, 0.0])(0.25)
[22.5, 0.0]
"""

from __future__ import annotations

from bisect import bisect_right

import numpy as np

__all__ = ["InputSignal"]


class InputSignal:
    """Piecewise-linear inputs (f_s, T_l) of a record, fast to evaluate at a scalar time.

    Collinear samples are dropped (exactly, to rounding), so a ramp sampled at
    2560 Hz is four breakpoints; ``kinks`` are the remaining breakpoints.

    Examples
    --------
    >>> sig = InputSignal([0.0, 1.0, 2.0], [10.0, 20.0, 30.0], [5.0, 5.0, 5.0])
    >>> sig.n, sig(0.5)
    (2, [15.0, 5.0])
    """

    def __init__(self, t, f_s, T_l):
        t = np.asarray(t, float)
        f = np.asarray(f_s, float)
        T = np.asarray(T_l, float)
        keep = _breakpoints(t, [f, T])
        self.t = t[keep].tolist()
        self.f = f[keep].tolist()
        self.T = T[keep].tolist()
        n = len(self.t)
        if n == 1:
            self.sf = [0.0]
            self.sT = [0.0]
        else:
            self.sf = [
                (self.f[k + 1] - self.f[k]) / (self.t[k + 1] - self.t[k]) for k in range(n - 1)
            ]
            self.sT = [
                (self.T[k + 1] - self.T[k]) / (self.t[k + 1] - self.t[k]) for k in range(n - 1)
            ]
        self.n = n

    @property
    def kinks(self) -> np.ndarray:
        return np.asarray(self.t[1:-1])

    def __call__(self, t: float) -> list:
        k = bisect_right(self.t, t) - 1
        if k < 0:
            return [self.f[0], self.T[0]]
        if k >= self.n - 1:
            return [self.f[-1], self.T[-1]]
        dt = t - self.t[k]
        return [self.f[k] + self.sf[k] * dt, self.T[k] + self.sT[k] * dt]

    def vector(self, t) -> np.ndarray:
        t = np.asarray(t, float)
        return np.array([np.interp(t, self.t, self.f), np.interp(t, self.t, self.T)])


def _breakpoints(t, ys) -> np.ndarray:
    """Indices of the samples where some input's slope changes (ends always kept)."""
    n = t.size
    if n <= 2:
        return np.arange(n)
    keep = np.zeros(n, bool)
    keep[0] = keep[-1] = True
    dt = np.diff(t)
    for y in ys:
        s = np.diff(y) / dt
        scale = np.max(np.abs(s)) + 1e-300
        keep[1:-1] |= np.abs(np.diff(s)) > 1e-9 * scale
    return np.flatnonzero(keep)
