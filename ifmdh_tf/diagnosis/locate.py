"""Location stage: which balance equation or sensor carries what is left unexplained?

For an unexplained record, a smooth unknown additive input ``d(t) = Σ_b c_b·φ_b(t)``
(``φ_b`` the first DCT-II cosines of the record, up to 2 Hz) is placed in each balance
equation in turn - e-motor, pump and hydraulic-motor torque balances, load, line flow
balance - and on each sensor channel, and fitted by linear least squares on the whitened
residual of the diagnosed model.  Its output response comes from the model linearised
along the diagnosed trajectory, discretised exactly for inputs held over a sample
(zero-order hold, ``expm`` of the augmented matrix), starting from the steady state
that the unknown input would shift (as every run starts at a steady state).

``share`` of a location is the part of the residual's excess χ² (above its noise
expectation) that its unknown input removes; locations whose input does not pay its
BIC penalty are not listed.

Examples
--------
>>> from ifmdh_tf.diagnosis.locate import EQUATIONS
>>> list(EQUATIONS)
['e_motor', 'pump', 'line', 'hydraulic_motor', 'load']
"""

from __future__ import annotations

import math

import numpy as np

from ..physics import model
from ..physics.effects import EQUATION_NAMES

__all__ = ["EQUATIONS", "locate", "responses"]

#: balance equation -> row of the state equations it is (docs/model.md)
EQUATIONS = {"e_motor": 0, "pump": 1, "line": 6, "hydraulic_motor": 3, "load": 4}
assert tuple(EQUATIONS) == EQUATION_NAMES  # the per-equation effects name these
#: most basis functions per location
MAX_BASIS = 24


def _basis(n: int, B: int) -> np.ndarray:
    """The first ``B`` orthonormal DCT-II cosines on ``n`` samples, shape (n, B)."""
    k = np.arange(B)
    i = np.arange(n)[:, None]
    phi = np.cos(math.pi * k[None, :] * (i + 0.5) / n) * math.sqrt(2.0 / n)
    phi[:, 0] /= math.sqrt(2.0)
    return phi


def periodic_basis(n: int, dt: float, frequencies) -> np.ndarray:
    """Unit-norm sine and cosine columns at each of ``frequencies`` [Hz], shape (n, 2·F)."""
    t = np.arange(n) * float(dt)
    cols = [g(2 * math.pi * float(f) * t) for f in frequencies for g in (np.sin, np.cos)]
    X = np.column_stack(cols) if cols else np.zeros((n, 0))
    return X / np.maximum(np.linalg.norm(X, axis=0), 1e-300)


def responses(params, df, B: int, frequencies=(), smooth: bool = True):
    """Output responses (9 SI outputs × n × columns) to a unit input in each equation: the
    first ``B`` smooth DCT cosines (if ``smooth``) and a sine and cosine at each of
    ``frequencies`` [Hz] (a spectral line of the residual).  Returns ``(responses, basis)``."""
    from scipy.linalg import expm

    from ..numeric import codegen
    from ..simulation import fast_path as simulation

    run = simulation.run(params, df)
    bound = codegen.bind(params)
    t, X, U = run.t, np.asarray(run.x), np.asarray(run.u)
    n = t.size
    dt = np.diff(t, append=t[-1] + (t[-1] - t[-2]))
    phi = np.hstack([_basis(n, B) if smooth else np.zeros((n, 0)),
                     periodic_basis(n, float(np.mean(dt[:-1])), frequencies)])  # fmt: skip
    B = phi.shape[1]
    rows = list(EQUATIONS.values())
    E = np.zeros((7, len(rows)))
    E[rows, range(len(rows))] = 1.0
    S = np.zeros((len(rows), 7, B))  # state response per equation
    out = np.zeros((len(rows), 9, n, B))
    for k in range(n):
        A, _B, C, _D = bound.linear_matrices(float(t[k]) - float(t[0]), X[:, k], U[:, k])
        if k == 0:
            for j in range(len(rows)):
                S[j] = -np.linalg.solve(A, np.outer(E[:, j], phi[0]))
        out[:, :, k, :] = np.einsum("oi,jib->job", C, S)
        M = np.zeros((7 + len(rows), 7 + len(rows)))
        M[:7, :7], M[:7, 7:] = A, E
        F = expm(M * dt[k])
        Phi, Gam = F[:7, :7], F[:7, 7:]
        for j in range(len(rows)):
            S[j] = Phi @ S[j] + np.outer(Gam[:, j], phi[k])
    return {name: out[j] for j, name in enumerate(EQUATIONS)}, phi


def locate(su, final, resid: dict, noise, opts, inputs: dict | None = None, *,
           frequencies=(), smooth: bool = True) -> list:  # fmt: skip
    """``[{"equation", "share"}, ...]`` for the residual of model ``final``, largest first.

    ``inputs``, when given, receives the estimated unknown input ``d(t)`` of every listed
    balance equation (SI units of that state derivative).  ``frequencies`` [Hz] add a sine
    and cosine at each spectral line of the residual to the unknown input; ``smooth=False``
    leaves the smooth cosines out (a residual with lines but no smooth gap).
    """
    channels = list(resid)
    n = len(su.fit_df)
    B = int(min(MAX_BASIS, max(noise.smooth_order, 4), n // 4))
    resp, phi = responses(final, su.fit_df, B, frequencies, smooth)
    B = phi.shape[1]
    rw = noise.weighted(resid)
    N = rw.size
    excess = max(float(rw @ rw) - N, 1e-300)
    design = {}
    for name, dy in resp.items():
        cols = []
        for c in channels:
            m = noise.channels[c]
            so, fac = model.CHANNELS[c]
            cols.append(m.whiten(dy[model.OUTPUT_NAMES.index(so)] * fac / m.sigma))
        design[name] = np.concatenate(cols, axis=0)
    for c in channels:
        m = noise.channels[c]
        blocks = [np.zeros((n, B)) if c2 != c else m.whiten(phi / m.sigma) for c2 in channels]
        design[f"sensor:{c}"] = np.concatenate(blocks, axis=0)
    out = []
    for name, X in design.items():
        if not np.any(X):
            continue
        coef, *_ = np.linalg.lstsq(X, rw, rcond=None)
        gain = float(rw @ rw - np.sum((rw - X @ coef) ** 2))
        if gain - B * math.log(N) > 0:
            out.append({"equation": name, "share": min(gain / excess, 1.0), "_gain": gain})
            if inputs is not None and name in EQUATIONS:
                inputs[name] = phi @ coef
    # ties of share 1 (a line that the noise model partly took for noise): the larger gain
    out.sort(key=lambda d: (-d["share"], -d.pop("_gain")))
    return out
