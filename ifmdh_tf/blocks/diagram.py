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

H11 … H42 are the sympy-derived blocks of :mod:`.hblocks` (with the combiner-box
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

The diagram is the paper's: a parameter set with the passive load law or coupling damping
is refused (:func:`ifmdh_tf.blocks.check_paper_form`, a ParameterError naming the key);
field weakening on or off is followed (it changes only the motor block's T_e).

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

from ..errors import ParameterError
from . import hblocks as blocks
from .compiled import CompiledDiagram, blkdiag
from .nonlinear import FastBlock, MotorBlock, PressureLink, refuse_params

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
            elif isinstance(sub, FastBlock):
                mats.append(sub.matrices(t, xs, us))
            else:  # pragma: no cover - Figure 2 has no other blocks
                lin = sub.linearize(xs, us, t)
                mats.append((lin.A, lin.B, lin.C, lin.D))
        return mats

    def linearize(self, x0, u0=None, t=0, params=None, eps=None, copy_names=False, **kwargs):
        """Exact linearisation at (x0, u0): blockwise Jacobians closed through the maps.

        ``params`` with a dotted key of the parameter set is refused (module docstring).
        """
        from ..analysis.steady import SteadyState
        from .plant_system import named_statespace, point_arguments

        refuse_params(params)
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


def _close(sys, mats):
    """Close an interconnection of linear blocks: the algebra of python-control's maps."""
    nx = [m[0].shape[0] for m in mats]
    nu = [m[1].shape[1] for m in mats]
    ny = [m[2].shape[0] for m in mats]
    A = blkdiag([m[0] for m in mats], nx, nx)
    B = blkdiag([m[1] for m in mats], nx, nu)
    C = blkdiag([m[2] for m in mats], ny, nx)
    D = blkdiag([m[3] for m in mats], ny, nu)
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
    from ..parameters.files import as_params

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
    from ..analysis.steady import steady_state
    from ..parameters.files import as_params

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
