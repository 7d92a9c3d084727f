"""The 7-state physical plant as a python-control ``NonlinearIOSystem``.

This is the canonical form of the model (MODEL.md §2), with every effect of the
parameter set's ``[effects.*]`` tables switched on (``sensor_delay`` acts on
measured outputs only and is applied by :func:`ifmdh_tf.simulate`).  Its right
hand side is the generated, fused function of :mod:`.codegen`; ``linearize``
is analytic, so ``control.linearize(plant, x, u)`` is exact.

Examples
--------
>>> import numpy as np, control as ct, ifmdh_tf
>>> p = ifmdh_tf.presets.paper()
>>> sys = ifmdh_tf.plant(p)
>>> op = ifmdh_tf.steady_state(p, 30.0, 80.0)
>>> bool(np.allclose(sys._rhs(0.0, op.x, op.u), 0.0, atol=1e-6))
True
>>> lin = ct.linearize(sys, op.x, op.u)
>>> lin.nstates
7
"""

from __future__ import annotations

import control as ct
import numpy as np

from . import codegen, model

__all__ = ["plant", "PlantSystem", "named_statespace", "point_arguments"]


class PlantSystem(ct.NonlinearIOSystem):
    """NonlinearIOSystem of the 7-state plant with an analytic ``linearize``.

    Examples
    --------
    >>> import ifmdh_tf
    >>> sys = ifmdh_tf.plant(ifmdh_tf.presets.paper())
    >>> sys.output_labels[:3]
    ['omega_e', 'omega_p', 'omega_m']
    """

    def __init__(self, params, *, name: str = "plant"):
        bound = codegen.bind(params)
        rhs, p = bound.rhs, bound.p

        def updfcn(t, x, u, _params):
            return np.array(rhs(float(t), x.tolist(), u.tolist(), p))

        def outfcn(t, x, u, _params):
            return bound.outputs(float(t), x, u)

        super().__init__(
            updfcn, outfcn, name=name, states=list(model.STATE_NAMES),
            inputs=list(model.INPUT_NAMES), outputs=list(model.OUTPUT_NAMES),
        )  # fmt: skip
        self.ifmdh_params = params
        self._bound = bound

    def linearize(self, x0, u0=None, t=0, params=None, eps=None, copy_names=False, **kwargs):
        """Analytic linearisation at (x0, u0) (the ``eps`` of finite differences is unused)."""
        x0, u0 = point_arguments(x0, u0, self.ninputs)
        A, B, C, D = self._bound.linear_matrices(float(t), x0, u0)
        return named_statespace(A, B, C, D, self, copy_names=copy_names, **kwargs)


def point_arguments(x0, u0, ninputs: int):
    """``(x0, u0)`` as flat float arrays; accepts a python-control ``OperatingPoint`` as x0.

    Examples
    --------
    >>> from ifmdh_tf.plant_system import point_arguments
    >>> x, u = point_arguments([1, 2], None, 2)
    >>> x.tolist(), u.tolist()
    ([1.0, 2.0], [0.0, 0.0])
    """
    from control.nlsys import OperatingPoint

    if isinstance(x0, OperatingPoint):
        u0 = x0.inputs if u0 is None else u0
        x0 = x0.states
    x0 = np.asarray(x0, float).ravel()
    u0 = np.zeros(ninputs) if u0 is None else np.asarray(u0, float).ravel()
    return x0, u0


def named_statespace(A, B, C, D, source, *, copy_names=False, **kwargs):
    """A ``control.StateSpace`` carrying the signal names of ``source`` (a linearisation).

    With ``copy_names`` python-control's "linearized" naming is used, else the state,
    input and output labels of ``source`` (overridable through ``kwargs``).

    Examples
    --------
    >>> import numpy as np, ifmdh_tf
    >>> src = ifmdh_tf.plant(ifmdh_tf.presets.paper())
    >>> Z = np.zeros
    >>> from ifmdh_tf.plant_system import named_statespace
    >>> named_statespace(Z((7, 7)), Z((7, 2)), Z((9, 7)), Z((9, 2)), src).input_labels
    ['f_s', 'T_l']
    """
    import control as ct

    lin = ct.StateSpace(A, B, C, D, remove_useless_states=False)
    if copy_names:
        lin._copy_names(source, prefix_suffix_name="linearized")
    else:
        kwargs.setdefault("states", list(source.state_labels))
        kwargs.setdefault("inputs", list(source.input_labels))
        kwargs.setdefault("outputs", list(source.output_labels))
    return ct.StateSpace(lin, **kwargs)


def plant(params, *, name: str = "plant") -> PlantSystem:
    """The 7-state plant of ``params`` as a python-control system.

    Inputs ``f_s`` [Hz], ``T_l`` [N·m]; states :data:`~ifmdh_tf.model.STATE_NAMES`;
    outputs :data:`~ifmdh_tf.model.OUTPUT_NAMES` (SI).

    Examples
    --------
    >>> import ifmdh_tf
    >>> sys = ifmdh_tf.plant(ifmdh_tf.presets.paper())
    >>> sys.nstates, sys.input_labels
    (7, ['f_s', 'T_l'])
    """
    return PlantSystem(params, name=name)
