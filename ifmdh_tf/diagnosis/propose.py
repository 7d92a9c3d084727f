"""Term proposal: a sparse formula for the unknown input that the location stage found.

The unknown input ``d(t)`` of the located balance equation is scaled to that equation's
physical unit (torque balances: N·m, via the inertia; the line: m³/s, via G2 = V/E_eff) and
regressed on a library of functions of the trajectory - speed ω of that equation, ω·abs(ω),
tanh(ω/1 rad/s), P, sign(P)·sqrt(abs(P)), ω·P, a constant, and sin/cos at the dominant
frequency of d - by sequentially thresholded least squares (STLSQ: least squares, drop the
terms whose normalised coefficient is below a threshold, repeat).  A dozen fixed
columns do not need PySINDy's machinery (it is built for derivatives of measured states,
which the output-error workflow never takes); the fifteen lines here keep the library
physical and the units explicit.

The proposal is reported as a note; it is not yet added to the symbolic model.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["propose", "stlsq"]

_SPEED = {"e_motor": 0, "pump": 1, "hydraulic_motor": 3, "load": 4, "line": 1}
_UNIT = {"e_motor": "N·m", "pump": "N·m", "hydraulic_motor": "N·m", "load": "N·m",
         "line": "m³/s"}  # fmt: skip


def stlsq(X: np.ndarray, y: np.ndarray, threshold: float = 0.1, iterations: int = 10):
    """Sequentially thresholded least squares on normalised columns; coefficients of ``X``.

    Examples
    --------
    >>> import numpy as np
    >>> from ifmdh_tf.diagnosis.propose import stlsq
    >>> rng = np.random.default_rng(0)
    >>> X = rng.normal(size=(200, 4))
    >>> c = stlsq(X, 2.0 * X[:, 1] - 0.5 * X[:, 3] + rng.normal(0, 0.01, 200))
    >>> np.round(c, 2).tolist()
    [0.0, 2.0, 0.0, -0.5]
    """
    norms = np.linalg.norm(X, axis=0)
    norms[norms == 0] = 1.0
    Xn = X / norms
    keep = np.ones(X.shape[1], bool)
    c = np.zeros(X.shape[1])
    for _ in range(iterations):
        c = np.zeros(X.shape[1])
        c[keep], *_ = np.linalg.lstsq(Xn[:, keep], y, rcond=None)
        big = np.abs(c) >= threshold * np.max(np.abs(c)) if np.any(c) else keep
        if np.array_equal(big, keep):
            break
        keep = big
    return c / norms


def _library(t, X, d, dt, row):
    w = X[row]
    P = X[6]
    pad = 16 * d.size  # zero-padded: the peak to a sixteenth of the record's resolution
    spec = np.abs(np.fft.rfft(d - d.mean(), n=pad))
    f = np.fft.rfftfreq(pad, dt)
    f_dom = float(f[1 + int(np.argmax(spec[1:]))]) if d.size > 4 else 0.0
    lib = {
        "1": np.ones_like(w), "ω": w, "ω·abs(ω)": w * np.abs(w), "tanh(ω)": np.tanh(w),
        "P": P, "sign(P)·sqrt(abs(P))": np.sign(P) * np.sqrt(np.abs(P)), "ω·P": w * P,
        f"sin(2π·{f_dom:.3g}·t)": np.sin(2 * math.pi * f_dom * t),
        f"cos(2π·{f_dom:.3g}·t)": np.cos(2 * math.pi * f_dom * t),
    }  # fmt: skip
    return lib


def propose(params, df, equation: str, d: np.ndarray) -> str:
    """A sparse formula (string, SI) for the unknown input ``d`` of ``equation``."""
    from ..simulation import run

    res = run(params, df)
    t = np.asarray(res.t, float) - float(res.t[0])
    X = np.asarray(res.x, float)
    scale = {"e_motor": params.motor.J_e, "pump": params.pump.J_p,
             "hydraulic_motor": params.hydraulic_motor.J_m, "load": params.load.J_T,
             "line": params.line.V / params.line.E_eff}[equation]  # fmt: skip
    y = np.asarray(d, float) * scale
    lib = _library(t, X, y, float(np.mean(np.diff(t))), _SPEED[equation])
    names = list(lib)
    c = stlsq(np.column_stack([lib[k] for k in names]), y)
    fit = np.column_stack([lib[k] for k in names]) @ c
    r2 = 1.0 - float(np.sum((y - fit) ** 2)) / max(float(np.sum((y - y.mean()) ** 2)), 1e-300)
    terms = [f"{c[i]:+.3g}·{n}" if n != "1" else f"{c[i]:+.3g}" for i, n in enumerate(names)
             if c[i] != 0]  # fmt: skip
    if not terms:
        return ""
    return f"{' '.join(terms)} [{_UNIT[equation]}] (R² = {r2:.2f} of the estimated input)"
