"""The fast path of the Figure-2 diagram: its linear blocks collapsed into one state space,
only the nonlinear blocks evaluated per call
(:meth:`ifmdh_tf.blocks.diagram.FigureTwoSystem.compiled`).
"""

from __future__ import annotations

import control as ct
import numpy as np

from .nonlinear import FastBlock

__all__ = ["CompiledDiagram", "blkdiag", "as_index"]


def blkdiag(blocks_, rows, cols):
    out = np.zeros((sum(rows), sum(cols)))
    r = c = 0
    for b, nr, nc in zip(blocks_, rows, cols, strict=True):
        if nr and nc:
            out[r : r + nr, c : c + nc] = b
        r += nr
        c += nc
    return out


def as_index(idx):
    """A slice when the indices are a contiguous ascending range (fast views), else an array."""
    idx = list(idx)
    if idx and idx == list(range(idx[0], idx[-1] + 1)):
        return slice(idx[0], idx[-1] + 1)
    return np.array(idx, dtype=int)


class CompiledDiagram:
    """Fast path for a :class:`~ifmdh_tf.blocks.diagram.FigureTwoSystem`: the linear blocks
    collapsed into one state space, only the nonlinear blocks (motor, H5) evaluated per call.

    Same states, inputs and outputs as the diagram; ``simulate`` integrates with
    LSODA (odeint) and the exact Jacobian.

    Examples
    --------
    >>> import numpy as np, ifmdh_tf
    >>> p = ifmdh_tf.presets.paper()
    >>> diag = ifmdh_tf.block_diagram(p)
    >>> x, u = ifmdh_tf.diagram_state(p, 30.0, 100.0, diagram=diag)
    >>> bool(np.allclose(diag.compiled().rhs(0.0, x, u), diag.dynamics(0.0, x, u)))
    True
    """

    def __init__(self, diag: ct.InterconnectedSystem):
        self.diag = diag
        lin_idx = [k for k, s_ in enumerate(diag.syslist) if isinstance(s_, ct.StateSpace)]
        nl_idx = [k for k, s_ in enumerate(diag.syslist) if not isinstance(s_, ct.StateSpace)]
        if not all(isinstance(diag.syslist[k], FastBlock) for k in nl_idx):
            raise TypeError("compiled path needs generated nonlinear blocks")
        self._nl = [diag.syslist[k] for k in nl_idx]
        M, N, O = diag.connect_map, diag.input_map, diag.output_map
        ny_all = M.shape[1]
        nu_all = M.shape[0]

        def idx(offsets, attr, which) -> list[int]:
            out: list[int] = []
            for k in which:
                out.extend(range(offsets[k], offsets[k] + getattr(diag.syslist[k], attr)))
            return out

        xs_L = idx(diag.state_offset, "nstates", lin_idx)
        xs_N = idx(diag.state_offset, "nstates", nl_idx)
        us_L = idx(diag.input_offset, "ninputs", lin_idx)
        us_N = idx(diag.input_offset, "ninputs", nl_idx)
        ys_L = idx(diag.output_offset, "noutputs", lin_idx)
        ys_N = idx(diag.output_offset, "noutputs", nl_idx)
        mats = [diag.syslist[k] for k in lin_idx]
        nxl = [m.nstates for m in mats]
        nul = [m.ninputs for m in mats]
        nyl = [m.noutputs for m in mats]
        AL = blkdiag([m.A for m in mats], nxl, nxl)
        BL = blkdiag([m.B for m in mats], nxl, nul)
        CL = blkdiag([m.C for m in mats], nyl, nxl)
        DL = blkdiag([m.D for m in mats], nyl, nul)
        M_LL, M_LN = M[np.ix_(us_L, ys_L)], M[np.ix_(us_L, ys_N)]
        M_NL, M_NN = M[np.ix_(us_N, ys_L)], M[np.ix_(us_N, ys_N)]
        N_L, N_N = N[us_L], N[us_N]
        K = np.linalg.inv(np.eye(len(ys_L)) - DL @ M_LL)
        Gx, Gn, Gu = K @ CL, K @ DL @ M_LN, K @ DL @ N_L  # y_L = Gx x_L + Gn y_N + Gu u
        Wn = M_NL @ Gn + M_NN
        if np.any(Wn != 0):
            raise TypeError("algebraic loop through nonlinear blocks; no compiled path")
        self.Wx, self.Wu = M_NL @ Gx, M_NL @ Gu + N_N  # u_N = Wx x_L + Wu u
        uL_x, uL_n, uL_u = M_LL @ Gx, M_LL @ Gn + M_LN, M_LL @ Gu + N_L
        self.Ax = AL + BL @ uL_x  # ẋ_L = Ax x_L + An y_N + Au u
        self.An = BL @ uL_n
        self.Au = BL @ uL_u
        self.xs_L, self.xs_N = as_index(xs_L), as_index(xs_N)
        self._iL, self._iN = np.array(xs_L, dtype=int), np.array(xs_N, dtype=int)
        # outputs: y = O [y_all; u_all]
        self._O = O
        self._gx, self._gn, self._gu = Gx, Gn, Gu
        self._uL = (uL_x, uL_n, uL_u)
        self._ys_L, self._ys_N, self._us_L, self._us_N = ys_L, ys_N, us_L, us_N
        self._ny_all, self._nu_all = ny_all, nu_all
        # per nonlinear block: slices into x_N, u_N, y_N
        self._nl_slices = []
        ox = ou = oy = 0
        for b in self._nl:
            self._nl_slices.append((slice(ox, ox + b.nstates), slice(ou, ou + b.ninputs),
                                    slice(oy, oy + b.noutputs)))  # fmt: skip
            ox += b.nstates
            ou += b.ninputs
            oy += b.noutputs
        self.nstates = diag.nstates

    def _nl_eval(self, xN, uN):
        yN, dN = [], []
        xl, ul = xN.tolist(), uN.tolist()
        for b, (sx, su, _sy) in zip(self._nl, self._nl_slices, strict=True):
            v = xl[sx] + ul[su]
            yN += b._f_out(v)
            if b.nstates:
                dN += b._f_rhs(v)
        return np.array(yN), dN

    def rhs(self, t, x, u):
        """ẋ of the diagram (same state order as the python-control system)."""
        x = np.asarray(x, float)
        xL, xN = x[self.xs_L], x[self.xs_N]
        uN = self.Wx @ xL + self.Wu @ u
        yN, dN = self._nl_eval(xN, uN)
        out = np.empty(self.nstates)
        out[self.xs_L] = self.Ax @ xL + self.An @ yN + self.Au @ u
        out[self.xs_N] = dN
        return out

    def jac(self, t, x, u):
        """Exact ∂ẋ/∂x."""
        x = np.asarray(x, float)
        xL, xN = x[self.xs_L], x[self.xs_N]
        uN = self.Wx @ xL + self.Wu @ u
        nxN, nyN, nuN = xN.size, sum(b.noutputs for b in self._nl), uN.size
        Cn = np.zeros((nyN, nxN))
        Dn = np.zeros((nyN, nuN))
        An = np.zeros((nxN, nxN))
        Bn = np.zeros((nxN, nuN))
        for b, (sx, su, sy) in zip(self._nl, self._nl_slices, strict=True):
            A, B, C, D = b.matrices(t, xN[sx], uN[su])
            Cn[sy, sx], Dn[sy, su] = C, D
            if b.nstates:
                An[sx, sx], Bn[sx, su] = A, B
        J = np.zeros((self.nstates, self.nstates))
        L, Nn = self._iL, self._iN
        dyN_dxL = Dn @ self.Wx
        J[np.ix_(L, L)] = self.Ax + self.An @ dyN_dxL
        J[np.ix_(L, Nn)] = self.An @ Cn
        J[np.ix_(Nn, L)] = Bn @ self.Wx
        J[np.ix_(Nn, Nn)] = An
        return J

    def outputs(self, t, X, U):
        """Diagram outputs for states X (n, k) and inputs U (2, k), vectorised over samples."""
        return self._O @ np.vstack(self.signals(X, U))

    def signals(self, X, U) -> tuple[np.ndarray, np.ndarray]:
        """All subsystem outputs and inputs for states X (n, k) and inputs U (2, k).

        Returns
        -------
        yall : ndarray, shape (sum of subsystem outputs, k)
            Stacked as python-control stacks them (``output_offset`` of the diagram).
        uall : ndarray, shape (sum of subsystem inputs, k)
            Stacked at the diagram's ``input_offset``.
        """
        X = np.atleast_2d(np.asarray(X, float))
        U = np.atleast_2d(np.asarray(U, float))
        if X.shape[0] != self.nstates:
            X = X.T
        if U.shape[0] != 2:
            U = U.T
        k = X.shape[1]
        XL, XN = X[self.xs_L], X[self.xs_N]
        UN = self.Wx @ XL + self.Wu @ U
        rows: list = []
        for b, (sx, su, _sy) in zip(self._nl, self._nl_slices, strict=True):
            vals = [XN[i] for i in range(sx.start, sx.stop)] + [
                UN[i] for i in range(su.start, su.stop)
            ]
            rows.extend(np.broadcast_to(np.asarray(v, float), (k,)) for v in b._f_out_vec(vals))
        YN = np.array(rows).reshape(-1, k)
        YL = self._gx @ XL + self._gn @ YN + self._gu @ U
        UL = self._uL[0] @ XL + self._uL[1] @ YN + self._uL[2] @ U
        yall = np.zeros((self._ny_all, k))
        uall = np.zeros((self._nu_all, k))
        yall[self._ys_L], yall[self._ys_N] = YL, YN
        uall[self._us_L], uall[self._us_N] = UL, UN
        return yall, uall

    def simulate(self, timepts, inputs, x0, *, rtol=1e-6, atol=None):
        """Integrate from ``x0`` with inputs linear between ``timepts`` (odeint/LSODA).

        Returns
        -------
        X : ndarray, shape (nstates, len(timepts))
        Y : ndarray, shape (6, len(timepts))
        """
        from scipy.integrate import odeint

        from ..numeric.signals import InputSignal

        t = np.asarray(timepts, float)
        U = np.asarray(inputs, float)
        sig = InputSignal(t - t[0], U[0], U[1])
        if atol is None:
            atol = rtol * np.maximum(np.abs(x0), 1e-3 * (np.max(np.abs(x0)) + 1.0))

        def f(y, tt):
            return self.rhs(tt, y, np.array(sig(tt)))

        def j(y, tt):
            return self.jac(tt, y, np.array(sig(tt)))

        X, info = odeint(f, np.asarray(x0, float), t - t[0], Dfun=j, rtol=rtol, atol=atol,
                         full_output=True, mxstep=200000)  # fmt: skip
        if info["message"] != "Integration successful.":
            from ..errors import SimulationError

            raise SimulationError(f"diagram simulation failed: {info['message']}")
        X = X.T
        return X, self.outputs(t, X, U)
