"""The block diagram of the paper's Figure 2 as a python-control interconnection.

Subsystems (all named signals in SI units):

========  ===================================  ==============================
name      what                                 signals
========  ===================================  ==============================
motor     Eq. (1), static nonlinear            f_s, omega_e -> T_e
H11, H12  e-motor shaft, Eq. (15)              omega_p -> ·,  T_e -> ·
H21, H22  pump shaft, Eq. (16)                 omega_e -> ·,  P -> ·
H31, H32  hydraulic-motor shaft, Eq. (17)      omega_T -> ·,  P -> ·
H41, H42  load, Eq. (18)                       omega_m -> ·,  T_l -> ·
H5        pressure link, Eq. (19), nonlinear   omega_p, omega_m -> P
sum_*     summing junctions                    -> omega_e, omega_p, omega_m, omega_T
========  ===================================  ==============================

H11 … H42 are the sympy-derived blocks of :mod:`.blocks` (with the combiner-box
ratio, reducer ratio and efficiency of the parameter set), realised as state
space.  H5 realises P = H51·ω_p − H52·ω_m − H53·(C_m + C_p) with one shared
state: its right-hand side is the model's line equation, in which the
time-varying parameters G1(P), C_p(ω_p, P) and C_m(ω_m, P) are re-evaluated
from the signals at every call (the S-function of the paper's Figure 5).  The
printed H53 = 1/(G2·s² + (C_pm + C_pp)·s) acts on the Laplace transform of a
constant correction, (C_m + C_p)/s; for a correction flow c(t) that is
−c/(G2·s + C_pm + C_pp), which is what H5 computes.

The H-form differentiates each shaft balance (it multiplies by s), so the
diagram has 17 states where the physics has 7: duplicated block modes and
conserved integration constants (modes at s = 0).  :func:`diagram_state`
gives the state consistent with a physical operating point, from which the
diagram follows the 7-state plant (the tests check 10 s within 0.01 rpm).

``control.input_output_response``, ``control.linearize`` (analytic here) and
``control.find_operating_point`` work on the returned system; :meth:`FigureTwoSystem.compiled`
gives the fast path (linear blocks collapsed into one state space, only the
nonlinear blocks evaluated).

The blocks are built from the parameter set, so python-control's ``params=`` with a
dotted key of the parameter set's sections (``{"reducer.ratio": 2.0}``) is refused
with a :class:`~ifmdh_tf.errors.ParameterError` (the nonlinear blocks check the
parameters python-control hands them); build the diagram of ``params.replace({...})``
instead.  Undotted names (a controller's gains in a user's interconnection) are left
to the other subsystems.

Examples
--------
>>> import control as ct, ifmdh_tf
>>> p = ifmdh_tf.presets.paper()
>>> diag = ifmdh_tf.block_diagram(p)
>>> diag.nstates, diag.input_labels, diag.output_labels[:2]
(17, ['f_s', 'T_l'], ['omega_e', 'omega_p'])
>>> x, u = ifmdh_tf.diagram_state(p, 27.74, 100.0)
>>> bool(abs(diag.dynamics(0.0, x, u)).max() < 1e-6)
True
"""

from __future__ import annotations

import control as ct
import numpy as np

from . import blocks, codegen, model
from .errors import ParameterError

__all__ = ["block_diagram", "diagram_state", "FigureTwoSystem", "MotorBlock", "PressureLink",
           "CompiledDiagram"]  # fmt: skip

_LTI = (
    # block, input signal, partial output, junction, sign
    ("H11", "omega_p", "omega_e"),
    ("H12", "T_e", "omega_e"),
    ("H21", "omega_e", "omega_p"),
    ("H22", "P", "omega_p"),
    ("H31", "omega_T", "omega_m"),
    ("H32", "P", "omega_m"),
    ("H41", "omega_m", "omega_T"),
    ("H42", "T_l", "omega_T"),
)
_SIGNS = {"H11": 1, "H12": 1, "H21": 1, "H22": -1, "H31": 1, "H32": 1, "H41": 1, "H42": -1}


class _FastBlock(ct.NonlinearIOSystem):
    """A nonlinear block with generated scalar functions and an analytic linearisation.

    Subclasses set ``_f_out``/``_g_out`` (outputs and their gradient in [x, u]) and
    ``_f_rhs``/``_g_rhs`` (state derivative), all taking the list ``x + u``.
    """

    _f_rhs = _g_rhs = None

    def linearize(self, x0, u0=None, t=0, params=None, eps=None, copy_names=False, **kwargs):
        from .plant_system import named_statespace, point_arguments

        _refuse_params(params)  # as the update and output functions do
        x0, u0 = point_arguments(x0, u0, self.ninputs)
        A, B, C, D = self.matrices(float(t), x0, u0)
        return named_statespace(A, B, C, D, self, copy_names=copy_names, **kwargs)

    def matrices(self, t, x, u):
        v = list(map(float, x)) + list(map(float, u))
        nx = self.nstates
        G = np.array(self._g_out(v), float).reshape(self.noutputs, nx + self.ninputs)
        if nx:
            F = np.array(self._g_rhs(v), float).reshape(nx, nx + self.ninputs)
            A, B = F[:, :nx], F[:, nx:]
        else:
            A, B = np.zeros((0, 0)), np.zeros((0, self.ninputs))
        return A, B, G[:, :nx], G[:, nx:]


class MotorBlock(_FastBlock):
    """Eq. (1): T_e(f_s, ω_e) of the V/f-controlled induction motor (no states).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.diagram import MotorBlock
    >>> blk = MotorBlock(ifmdh_tf.presets.paper())
    >>> blk.input_labels, blk.output_labels
    (['f_s', 'omega_e'], ['T_e'])
    """

    def __init__(self, params, name="motor"):
        m = model.specialise((), model.signature(params)[1])
        bound = codegen.bind(params.without_effects())
        w_e = m.states[0]
        f_s = m.inputs[0]
        self._f_out, self._g_out = bound.expression((m.parts["T_e"],), (f_s, w_e))
        self._f_out_vec, _ = bound.expression((m.parts["T_e"],), (f_s, w_e), vectorised=True)
        f_out = self._f_out

        def outfcn(t, x, u, params):
            if params:
                _refuse_params(params)
            return np.array(f_out([float(u[0]), float(u[1])]))

        super().__init__(None, outfcn, inputs=["f_s", "omega_e"], outputs=["T_e"], name=name)


class PressureLink(_FastBlock):
    """H5: the nonlinear pressure link, state P, inputs ω_p and ω_m (Eq. (19)).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.diagram import PressureLink
    >>> PressureLink(ifmdh_tf.presets.paper()).state_labels
    ['P']
    """

    def __init__(self, params, name="H5"):
        m = model.specialise((), model.signature(params)[1])
        bound = codegen.bind(params.without_effects())
        _w_e, w_p, _t1, w_m, _wT, _t2, P = m.states
        self._f_rhs, self._g_rhs = bound.expression((m.rhs[6],), (P, w_p, w_m))
        self._f_out, self._g_out = bound.expression((P,), (P, w_p, w_m))
        self._f_out_vec, _ = bound.expression((P,), (P, w_p, w_m), vectorised=True)
        f_rhs = self._f_rhs

        def updfcn(t, x, u, params):
            if params:
                _refuse_params(params)
            return np.array(f_rhs([float(x[0]), float(u[0]), float(u[1])]))

        def outfcn(t, x, u, params):
            if params:
                _refuse_params(params)
            return np.array([float(x[0])])

        super().__init__(updfcn, outfcn, inputs=["omega_p", "omega_m"], outputs=["P"],
                         states=["P"], name=name)  # fmt: skip


_INPUTS = ("f_s", "T_l")
_OUTPUTS = ("omega_e", "omega_p", "omega_m", "omega_T", "P", "T_e")


def _blocks(params) -> list:
    """The subsystems of Figure 2 (linear blocks, summing junctions, motor, H5)."""
    subsystems = []
    for blk, inp, junction in _LTI:
        tf = blocks.transfer_function(params, blk)
        ss = ct.tf2ss(tf, inputs=[inp], outputs=[f"{junction}_{blk[1:]}"], name=blk)
        subsystems.append(ss)
    for junction in ("omega_e", "omega_p", "omega_m", "omega_T"):
        parts = [f"{junction}_{b[1:]}" for b, _i, j in _LTI if j == junction]
        signs = [_SIGNS[f"H{p.rsplit('_', 1)[1]}"] for p in parts]
        ins = [p if sg > 0 else f"-{p}" for p, sg in zip(parts, signs, strict=True)]
        subsystems.append(ct.summing_junction(ins, junction, name=f"sum_{junction.split('_')[1]}"))
    subsystems.append(MotorBlock(params))
    subsystems.append(PressureLink(params))
    return subsystems


def _wiring(subsystems, inputs, outputs):
    """Explicit ``connections``, ``inplist`` and ``outlist`` joining equal signal names.

    Every subsystem input is connected to the subsystem output of the same name, or to the
    external input of that name (what ``control.interconnect`` does with named signals).
    """
    sources: dict[str, list[str]] = {}
    for sub in subsystems:
        for lbl in sub.output_labels:
            sources.setdefault(lbl, []).append(f"{sub.name}.{lbl}")
    connections, inplist = [], {name: [] for name in inputs}
    for sub in subsystems:
        for lbl in sub.input_labels:
            if lbl in inplist:
                inplist[lbl].append(f"{sub.name}.{lbl}")
            elif lbl in sources:
                connections.append([f"{sub.name}.{lbl}", *sources[lbl]])
            else:  # pragma: no cover - Figure 2 has no open inputs
                raise ValueError(f"input {sub.name}.{lbl} is not connected")
    outlist = [sources[name][0] for name in outputs]
    return connections, [inplist[name] for name in inputs], outlist


class FigureTwoSystem(ct.InterconnectedSystem):
    """The Figure-2 interconnection (a ``control.InterconnectedSystem``).

    Built through python-control's ``InterconnectedSystem`` constructor with explicit
    connections (each block input joined to the block output of the same signal name).
    Differences from the base class: ``linearize`` is analytic (each block is
    linearised exactly and the interconnection is closed by linear algebra), and
    :meth:`compiled` returns the fast simulation path.

    Parameters
    ----------
    params : Params
        A parameter set without effects (see :func:`block_diagram`, which also takes a
        preset name, path or mapping).
    name : str
        System name.

    Raises
    ------
    ParameterError
        If ``params`` has effects.

    Examples
    --------
    >>> import control as ct, ifmdh_tf
    >>> p = ifmdh_tf.presets.paper()
    >>> diag = ifmdh_tf.block_diagram(p)
    >>> x, u = ifmdh_tf.diagram_state(p, 30.0, 100.0, diagram=diag)
    >>> ct.linearize(diag, x, u).nstates
    17
    """

    def __init__(self, params, *, name: str = "figure2"):
        if params.effects:
            raise ParameterError(
                "block_diagram realises the paper's Figure 2 without effects; "
                f"this parameter set has {list(params.effect_names)} "
                "(use ifmdh_tf.plant for them)"
            )
        subsystems = _blocks(params)
        connections, inplist, outlist = _wiring(subsystems, _INPUTS, _OUTPUTS)
        super().__init__(
            subsystems, connections=connections, inplist=inplist, outlist=outlist,
            inputs=list(_INPUTS), outputs=list(_OUTPUTS), name=name,
        )  # fmt: skip
        self.ifmdh_params = params

    def subsystem_io(self, t: float, x, u) -> tuple[np.ndarray, np.ndarray]:
        """Inputs and outputs of every subsystem at (t, x, u).

        Returns
        -------
        ulist : ndarray
            The stacked subsystem inputs (offsets ``input_offset``).
        ylist : ndarray
            The stacked subsystem outputs (offsets ``output_offset``) followed by
            ``ulist``: the vector ``output_map`` acts on.

        Examples
        --------
        >>> import numpy as np, ifmdh_tf
        >>> p = ifmdh_tf.presets.paper()
        >>> diag = ifmdh_tf.block_diagram(p)
        >>> x, u = ifmdh_tf.diagram_state(p, 30.0, 100.0, diagram=diag)
        >>> ulist, ylist = diag.subsystem_io(0.0, x, u)
        >>> bool(np.allclose(diag.output_map @ ylist, diag.output(0.0, x, u)))
        True
        """
        yall, uall = self.compiled().signals(
            np.asarray(x, float).reshape(-1, 1), np.asarray(u, float).reshape(-1, 1)
        )
        return uall[:, 0], np.concatenate([yall[:, 0], uall[:, 0]])

    def _block_matrices(self, t, x, u):
        ulist, _ = self.subsystem_io(t, x, u)
        mats = []
        for k, sub in enumerate(self.syslist):
            xs = x[self.state_offset[k] : self.state_offset[k] + sub.nstates]
            us = ulist[self.input_offset[k] : self.input_offset[k] + sub.ninputs]
            if isinstance(sub, ct.StateSpace):
                mats.append((sub.A, sub.B, sub.C, sub.D))
            elif isinstance(sub, _FastBlock):
                mats.append(sub.matrices(t, xs, us))
            else:  # pragma: no cover - Figure 2 has no other blocks
                lin = sub.linearize(xs, us, t)
                mats.append((lin.A, lin.B, lin.C, lin.D))
        return mats

    def linearize(self, x0, u0=None, t=0, params=None, eps=None, copy_names=False, **kwargs):
        """Exact linearisation at (x0, u0): blockwise Jacobians closed through the maps.

        ``params`` with a dotted key of the parameter set is refused (module docstring).
        """
        from .plant_system import named_statespace, point_arguments
        from .steady import SteadyState

        _refuse_params(params)
        if isinstance(x0, SteadyState):  # the 7-state point -> the diagram's 17 states
            x0, u0 = diagram_state(self.ifmdh_params, x0.f_s, x0.T_l, diagram=self)
        x0, u0 = point_arguments(x0, u0, self.ninputs)
        A, B, C, D = _close(self, self._block_matrices(float(t), x0, u0))
        return named_statespace(A, B, C, D, self, copy_names=copy_names, **kwargs)

    def compiled(self) -> CompiledDiagram:
        """The fast simulation path of this diagram (cached)."""
        c = getattr(self, "_compiled", None)
        if c is None:
            c = CompiledDiagram(self)
            self._compiled = c
        return c


def _refuse_params(params) -> None:
    """Refuse the dotted keys of the parameter set in python-control's ``params``."""
    from .plant_system import _own_items

    if not params:
        return
    own = [k for k, _v in _own_items(params)]
    if own:
        raise ParameterError(
            f"the Figure-2 diagram does not take python-control params= ({sorted(own)}): "
            "its blocks are built from the parameter set; use "
            "ifmdh_tf.block_diagram(params.replace({...})) or ifmdh_tf.plant, which applies "
            "dotted overrides"
        )


def _blkdiag(blocks_, rows, cols):
    out = np.zeros((sum(rows), sum(cols)))
    r = c = 0
    for b, nr, nc in zip(blocks_, rows, cols, strict=True):
        if nr and nc:
            out[r : r + nr, c : c + nc] = b
        r += nr
        c += nc
    return out


def _as_index(idx):
    """A slice when the indices are a contiguous ascending range (fast views), else an array."""
    idx = list(idx)
    if idx and idx == list(range(idx[0], idx[-1] + 1)):
        return slice(idx[0], idx[-1] + 1)
    return np.array(idx, dtype=int)


def _close(sys, mats):
    """Close an interconnection of linear blocks: the algebra of python-control's maps."""
    nx = [m[0].shape[0] for m in mats]
    nu = [m[1].shape[1] for m in mats]
    ny = [m[2].shape[0] for m in mats]
    A = _blkdiag([m[0] for m in mats], nx, nx)
    B = _blkdiag([m[1] for m in mats], nx, nu)
    C = _blkdiag([m[2] for m in mats], ny, nx)
    D = _blkdiag([m[3] for m in mats], ny, nu)
    M, N, O = sys.connect_map, sys.input_map, sys.output_map
    K = np.linalg.inv(np.eye(M.shape[0]) - M @ D)
    Ux = K @ M @ C  # subsystem inputs per state
    Uu = K @ N  # subsystem inputs per external input
    Acl = A + B @ Ux
    Bcl = B @ Uu
    Yx = np.vstack([C + D @ Ux, Ux])
    Yu = np.vstack([D @ Uu, Uu])
    return Acl, Bcl, O @ Yx, O @ Yu


def block_diagram(params, *, name: str = "figure2") -> FigureTwoSystem:
    """Figure 2 for ``params`` as a python-control interconnected system.

    Parameters
    ----------
    params : Params, str or Mapping
        A parameter set (or preset name, path, dotted overrides) without effects
        (the effects of the catalogue are not part of
        the paper's diagram; use :func:`ifmdh_tf.plant` for them).

    Returns
    -------
    FigureTwoSystem
        Inputs ``f_s``, ``T_l``; outputs ``omega_e``, ``omega_p``, ``omega_m``,
        ``omega_T``, ``P``, ``T_e`` (SI); 17 states.

    Raises
    ------
    ParameterError
        If ``params`` has effects.

    Examples
    --------
    >>> import ifmdh_tf
    >>> diag = ifmdh_tf.block_diagram(ifmdh_tf.presets.paper())
    >>> sorted(s.name for s in diag.syslist)[:4]
    ['H11', 'H12', 'H21', 'H22']
    """
    from .params_io import as_params

    return FigureTwoSystem(as_params(params), name=name)


def diagram_state(params, f_s: float, T_l: float, *, diagram: FigureTwoSystem | None = None):
    """State and input of the Figure-2 diagram consistent with a physical operating point.

    Every linear block sits at its own steady state for the value its input signal
    has at the operating point (x_i = −A_i⁻¹·B_i·u_i), and the pressure link holds
    the operating pressure.  From there the diagram's integration constants are those
    of the physical system.

    Returns
    -------
    x : ndarray, shape (17,)
    u : ndarray, shape (2,)

    Examples
    --------
    >>> import ifmdh_tf
    >>> p = ifmdh_tf.presets.paper()
    >>> x, u = ifmdh_tf.diagram_state(p, 30.0, 100.0)
    >>> x.shape, u.tolist()
    ((17,), [30.0, 100.0])
    """
    from .params_io import as_params
    from .steady import steady_state

    params = as_params(params)
    diag = diagram if diagram is not None else block_diagram(params)
    op = steady_state(params, f_s, T_l)
    sig = dict(op.states)
    sig.update({"T_e": op.si["T_e"], "T_l": float(T_l), "f_s": float(f_s)})
    x = np.zeros(diag.nstates)
    for k, sub in enumerate(diag.syslist):
        if sub.nstates == 0:
            continue
        off = diag.state_offset[k]
        if isinstance(sub, PressureLink):
            x[off] = sig["P"]
        elif isinstance(sub, ct.StateSpace):
            u_val = np.array([sig[lbl] for lbl in sub.input_labels])
            x[off : off + sub.nstates] = -np.linalg.solve(sub.A, sub.B @ u_val)
        else:  # pragma: no cover - no other stateful blocks in Figure 2
            raise TypeError(f"unexpected block {sub.name}")
    return x, np.array([float(f_s), float(T_l)])


class CompiledDiagram:
    """Fast path for a :class:`FigureTwoSystem`: the linear blocks collapsed into one state
    space, only the nonlinear blocks (motor, H5) evaluated per call.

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

    def __init__(self, diag: FigureTwoSystem):
        self.diag = diag
        lin_idx = [k for k, s_ in enumerate(diag.syslist) if isinstance(s_, ct.StateSpace)]
        nl_idx = [k for k, s_ in enumerate(diag.syslist) if not isinstance(s_, ct.StateSpace)]
        if not all(isinstance(diag.syslist[k], _FastBlock) for k in nl_idx):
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
        AL = _blkdiag([m.A for m in mats], nxl, nxl)
        BL = _blkdiag([m.B for m in mats], nxl, nul)
        CL = _blkdiag([m.C for m in mats], nyl, nxl)
        DL = _blkdiag([m.D for m in mats], nyl, nul)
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
        self.xs_L, self.xs_N = _as_index(xs_L), _as_index(xs_N)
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
        rows = []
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

        from .simulation import InputSignal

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
            from .errors import SimulationError

            raise SimulationError(f"diagram simulation failed: {info['message']}")
        X = X.T
        return X, self.outputs(t, X, U)
