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


def _steps(params, df, B: int, frequencies, smooth: bool, outputs=range(9)):
    """One pass along the diagnosed trajectory: per sample the exact zero-order-hold step
    ``(Φ_k, Γ_k)`` of the linearisation, the rows ``outputs`` (SI output indices) of its
    output matrix ``C_k``, the basis and the starting state responses.  Kept per sample
    (7×7 + 7×5 + 7 per output numbers) so the responses can then be formed one equation at
    a time."""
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
    rows = list(EQUATIONS.values())
    ne = len(rows)
    E = np.zeros((7, ne))
    E[rows, range(ne)] = 1.0
    rows_out = list(outputs)
    Phi, Gam, C = np.empty((n, 7, 7)), np.empty((n, 7, ne)), np.empty((n, len(rows_out), 7))
    S0 = np.empty((ne, 7, phi.shape[1]))
    M = np.zeros((7 + ne, 7 + ne))
    for k in range(n):
        A, _B, Ck, _D = bound.linear_matrices(float(t[k]) - float(t[0]), X[:, k], U[:, k])
        C[k] = Ck[rows_out]
        if k == 0:
            for j in range(ne):
                S0[j] = -np.linalg.solve(A, np.outer(E[:, j], phi[0]))
        M[:7, :7], M[:7, 7:] = A, E
        F = expm(M * dt[k])
        Phi[k], Gam[k] = F[:7, :7], F[:7, 7:]
    return Phi, Gam, C, S0, phi


def _response(steps, j: int, rows=None) -> np.ndarray:
    """Responses of the outputs of ``steps`` (or of its output rows ``rows``) to the basis
    as an input of equation ``j`` (an index into :data:`EQUATIONS`), shape
    (outputs, n, B)."""
    Phi, Gam, Cs, S0, phi = steps
    n, B = phi.shape
    if rows is not None:
        Cs = Cs[:, list(rows), :]
    out = np.empty((Cs.shape[1], n, B))
    S = S0[j].copy()
    for k in range(n):
        out[:, k, :] = Cs[k] @ S
        S = Phi[k] @ S + np.outer(Gam[k][:, j], phi[k])
    return out


def responses(params, df, B: int, frequencies=(), smooth: bool = True):
    """Output responses (9 SI outputs × n × columns) to a unit input in each equation: the
    first ``B`` smooth DCT cosines (if ``smooth``) and a sine and cosine at each of
    ``frequencies`` [Hz] (a spectral line of the residual).  Returns ``(responses, basis)``.

    All equations at once (5·9·n·B numbers); :func:`locate` forms them one equation and
    only the measured outputs at a time.
    """
    steps = _steps(params, df, B, frequencies, smooth)
    return {name: _response(steps, j) for j, name in enumerate(EQUATIONS)}, steps[4]


#: rows of a whitened design reduced at a time by the location stage's least squares
#: (memory only: the result is the same, to round-off, for any size)
CHUNK_ROWS = 1 << 15
#: most response values (samples × basis columns × channels) the location stage holds at
#: once; beyond it an equation's responses are formed a few channels at a time (the
#: propagation then runs once per group: memory against time, the same numbers)
RESPONSE_VALUES = 1 << 21


def _lstsq_gain(blocks, n_cols: int, n_rows: int):
    """Least squares of the stacked row ``blocks`` ``(X_i, y_i)`` without stacking them:
    ``(coef, gain)``, ``gain = ‖y‖² − ‖y − X·coef‖²``, or None when X is all zero.

    The triangular factor of ``[X | y]`` is updated block by block (of at most
    :data:`CHUNK_ROWS` rows), so only it and one block are held; the minimum-norm solution
    is then that of ``numpy.linalg.lstsq`` on the whole of X (same singular values, same
    cut-off ``eps·max(rows, columns)``).
    """
    from ..fit.trf import fold_rows

    R = None
    nonzero = False
    for X, y in blocks:
        nonzero = nonzero or bool(np.any(X))
        for i in range(0, X.shape[0], CHUNK_ROWS):
            R = fold_rows(R, X[i : i + CHUNK_ROWS], y[i : i + CHUNK_ROWS])
        del X, y  # before the next block is formed
    if not nonzero or R is None:
        return None
    if R.shape[0] < n_cols + 1:
        R = np.vstack([R, np.zeros((n_cols + 1 - R.shape[0], n_cols + 1))])
    Rx, z = R[:n_cols, :n_cols], R[:n_cols, n_cols]
    rcond = np.finfo(float).eps * max(n_rows, n_cols)
    coef, *_ = np.linalg.lstsq(Rx, z, rcond=rcond)
    return coef, float(z @ z - np.sum((z - Rx @ coef) ** 2))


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
    outputs = [model.OUTPUT_NAMES.index(model.CHANNELS[c][0]) for c in channels]
    steps = _steps(final, su.fit_df, B, frequencies, smooth, outputs)
    phi = steps[4]
    B = phi.shape[1]
    rws = {c: m.whiten(np.asarray(resid[c], float) / m.sigma) for c, m in noise.channels.items()}
    rw_sq = sum(float(v @ v) for v in rws.values())
    N = sum(v.size for v in rws.values())
    excess = max(rw_sq - N, 1e-300)

    group = max(1, RESPONSE_VALUES // phi.size)  # channels whose responses are held at once

    def equation_blocks(j):
        for g in range(0, len(channels), group):
            dy = _response(steps, j, range(g, min(g + group, len(channels))))
            for i, c in enumerate(channels[g : g + group]):
                m = noise.channels[c]
                x = dy[i]
                x *= model.CHANNELS[c][1]  # in place: each response is used once
                x /= m.sigma
                yield m.whiten(x), rws[c]
                del x
            del dy

    def sensor_blocks(c):
        m = noise.channels[c]
        yield m.whiten(phi / m.sigma), rws[c]

    designs = [(name, equation_blocks(j)) for j, name in enumerate(EQUATIONS)]
    designs += [(f"sensor:{c}", sensor_blocks(c)) for c in channels]
    out = []
    for name, blocks in designs:
        fitted = _lstsq_gain(blocks, B, N)
        if fitted is None:
            continue
        coef, gain = fitted
        if gain - B * math.log(N) > 0:
            out.append({"equation": name, "share": min(gain / excess, 1.0), "_gain": gain})
            if inputs is not None and name in EQUATIONS:
                inputs[name] = phi @ coef
    # ties of share 1 (a line that the noise model partly took for noise): the larger gain
    out.sort(key=lambda d: (-d["share"], -d.pop("_gain")))
    return out
