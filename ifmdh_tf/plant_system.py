"""The 7-state physical plant as a python-control ``NonlinearIOSystem``.

This is the canonical form of the model (:ref:`model-equations`), with every effect of the
parameter set's ``[effects.*]`` tables switched on (``sensor_delay`` acts on
measured outputs only and is applied by :func:`ifmdh_tf.simulate`).  Its right
hand side is the generated, fused function of :mod:`.codegen`; ``linearize``
is analytic, so ``control.linearize(plant, x, u)`` is exact.

python-control's ``params=`` (``control.input_output_response(sys, T, U, X0,
params=...)``, ``control.linearize(sys, x, u, params=...)``) is applied as dotted
overrides of the parameter set (``{"reducer.ratio": 2.0}``,
:ref:`params-file`); a key that is not a parameter is refused with a
:class:`~ifmdh_tf.errors.ParameterError`.  Inside a user's ``control.interconnect``
python-control hands every subsystem all parameters of the interconnection; there the
plant takes the dotted keys of its own sections and leaves undotted names
(a controller's gains) to the other subsystems.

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

        def updfcn(t, x, u, _params):
            b = self._active
            return np.array(b.rhs(float(t), x.tolist(), u.tolist(), b.p))

        def outfcn(t, x, u, _params):
            return self._active.outputs(float(t), x, u)

        super().__init__(
            updfcn, outfcn, name=name, states=list(model.STATE_NAMES),
            inputs=list(model.INPUT_NAMES), outputs=list(model.OUTPUT_NAMES),
        )  # fmt: skip
        self.ifmdh_params = params
        self._bound = bound
        self._active = bound

    def _update_params(self, params):
        """Apply python-control's ``params`` as dotted overrides (see the module docstring)."""
        import sys

        super()._update_params(params)
        # python-control's InterconnectedSystem._update_params passes every subsystem the
        # parameters of the whole interconnection: there, names that are not ours belong to
        # other subsystems; called on the plant itself, such a name is a user error
        caller = sys._getframe(1).f_locals.get("self")
        inside = isinstance(caller, ct.InterconnectedSystem) and caller is not self
        self._active = codegen.bind(self._overridden(self._current_params, inside=inside))

    def _overridden(self, params, *, inside: bool = False):
        from .params import SECTIONS

        if not params:
            return self.ifmdh_params
        ours = {k: v for k, v in params.items() if str(k).split(".")[0] in (*SECTIONS, "effects")}
        foreign = [k for k in params if k not in ours]
        if foreign and not inside:
            from .errors import ParameterError

            raise ParameterError(
                f"params {foreign} are not parameters of the plant; python-control's params= "
                "takes dotted keys of the parameter set, e.g. {'reducer.ratio': 2.0}"
            )
        return self.ifmdh_params.replace(ours) if ours else self.ifmdh_params

    def linearize(self, x0, u0=None, t=0, params=None, eps=None, copy_names=False, **kwargs):
        """Analytic linearisation at (x0, u0) (the ``eps`` of finite differences is unused).

        ``params`` are dotted overrides of the parameter set (see the module docstring).
        """
        x0, u0 = point_arguments(x0, u0, self.ninputs)
        bound = codegen.bind(self._overridden(params)) if params else self._bound
        A, B, C, D = bound.linear_matrices(float(t), x0, u0)
        return named_statespace(A, B, C, D, self, copy_names=copy_names, **kwargs)


def point_arguments(x0, u0, ninputs: int):
    """``(x0, u0)`` as flat float arrays; x0 may be a python-control ``OperatingPoint``
    or the package's :class:`~ifmdh_tf.steady.SteadyState` (its states and inputs are used).

    Examples
    --------
    >>> from ifmdh_tf.plant_system import point_arguments
    >>> x, u = point_arguments([1, 2], None, 2)
    >>> x.tolist(), u.tolist()
    ([1.0, 2.0], [0.0, 0.0])
    """
    from control.nlsys import OperatingPoint

    from .steady import SteadyState

    if isinstance(x0, SteadyState):
        u0 = x0.u if u0 is None else u0
        x0 = x0.x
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
    from .params_io import as_params

    return PlantSystem(as_params(params), name=name)
