"""The nonlinear blocks of Figure 2: the motor (Eq. (1)) and the pressure link H5 (Eq. (19)),
python-control systems with generated scalar functions and an analytic linearisation.

Examples
--------
>>> import ifmdh_tf
>>> from ifmdh_tf.blocks.nonlinear import MotorBlock, PressureLink
>>> p = ifmdh_tf.presets.paper()
>>> MotorBlock(p).output_labels, PressureLink(p).state_labels
(['T_e'], ['P'])
"""

from __future__ import annotations

import control as ct
import numpy as np

from ..errors import ParameterError
from ..numeric import codegen
from ..physics import model

__all__ = ["FastBlock", "MotorBlock", "PressureLink", "refuse_params"]


class FastBlock(ct.NonlinearIOSystem):
    """A nonlinear block with generated scalar functions and an analytic linearisation.

    Subclasses set ``_f_out``/``_g_out`` (outputs and their gradient in [x, u]) and
    ``_f_rhs``/``_g_rhs`` (state derivative), all taking the list ``x + u``.
    """

    _f_rhs = _g_rhs = None

    def linearize(self, x0, u0=None, t=0, params=None, eps=None, copy_names=False, **kwargs):
        from .plant_system import named_statespace, point_arguments

        refuse_params(params)  # as the update and output functions do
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


class MotorBlock(FastBlock):
    """Eq. (1): T_e(f_s, ω_e) of the V/f-controlled induction motor (no states).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.blocks.nonlinear import MotorBlock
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
                refuse_params(params)
            return np.array(f_out([float(u[0]), float(u[1])]))

        super().__init__(None, outfcn, inputs=["f_s", "omega_e"], outputs=["T_e"], name=name)


class PressureLink(FastBlock):
    """H5: the nonlinear pressure link, state P, inputs ω_p and ω_m (Eq. (19)).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.blocks.nonlinear import PressureLink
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
                refuse_params(params)
            return np.array(f_rhs([float(x[0]), float(u[0]), float(u[1])]))

        def outfcn(t, x, u, params):
            if params:
                refuse_params(params)
            return np.array([float(x[0])])

        super().__init__(updfcn, outfcn, inputs=["omega_p", "omega_m"], outputs=["P"],
                         states=["P"], name=name)  # fmt: skip


def refuse_params(params) -> None:
    """Refuse the dotted keys of the parameter set in python-control's ``params``."""
    from .plant_system import own_items

    if not params:
        return
    own = [k for k, _v in own_items(params)]
    if own:
        raise ParameterError(
            f"the Figure-2 diagram does not take python-control params= ({sorted(own)}): "
            "its blocks are built from the parameter set; use "
            "ifmdh_tf.block_diagram(params.replace({...})) or ifmdh_tf.plant, which applies "
            "dotted overrides"
        )
