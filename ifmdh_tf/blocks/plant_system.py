"""The 7-state physical plant as a python-control ``NonlinearIOSystem``.

This is the canonical form of the model (:ref:`model-equations`), with every effect of the
parameter set's ``[effects.*]`` tables switched on (``sensor_delay`` acts on
measured outputs only and is applied by :func:`ifmdh_tf.simulate`).  Its right
hand side is the generated, fused function of :mod:`.codegen`; ``linearize``
is analytic, so ``control.linearize(plant, x, u)`` is exact.

python-control's ``params=`` (``control.input_output_response(sys, T, U, X0,
params=...)``, ``control.linearize(sys, x, u, params=...)``,
``control.find_operating_point``) reaches the plant's update and output functions,
merged by python-control with ``sys.params``; its dotted keys of the parameter set's
sections (``{"reducer.ratio": 2.0}``, ``"effects.NAME.param"``, :ref:`params-file`) are
applied as overrides, and a dotted key of those sections that is not a parameter is
refused with a :class:`~ifmdh_tf.errors.ParameterError`.  Undotted names are left
alone: inside a ``control.interconnect`` python-control hands every subsystem all
parameters of the interconnection (a controller's gains), and a subsystem cannot
tell who is calling, so such a name belongs to the other subsystems; on the plant
alone it changes nothing.

Examples
--------
>>> import numpy as np, control as ct, ifmdh_tf
>>> p = ifmdh_tf.presets.paper()
>>> sys = ifmdh_tf.plant(p)
>>> op = ifmdh_tf.steady_state(p, 30.0, 80.0)
>>> bool(np.allclose(sys.dynamics(0.0, op.x, op.u), 0.0, atol=1e-6))
True
>>> lin = ct.linearize(sys, op.x, op.u)
>>> lin.nstates
7
"""

from __future__ import annotations

from collections.abc import Mapping

import control as ct
import numpy as np

from ..numeric import codegen
from ..parameters.params import OPTIONAL_TABLES, SECTIONS
from ..physics import model

__all__ = ["plant", "PlantSystem", "named_statespace", "point_arguments"]


#: first components of the dotted keys that are the parameter set's (sections, tables, effects)
_OURS = frozenset((*SECTIONS, *OPTIONAL_TABLES, "effects"))
_CACHE_SIZE = 32


def own_items(params: Mapping) -> tuple:
    """The items of ``params`` whose key is a dotted key of the parameter set's sections."""
    return tuple(
        (k, v)
        for k, v in params.items()
        if isinstance(k, str) and "." in k and k.split(".", 1)[0] in _OURS
    )


class PlantSystem(ct.NonlinearIOSystem):
    """NonlinearIOSystem of the 7-state plant with an analytic ``linearize``.

    python-control's parameters reach ``updfcn``/``outfcn``; their dotted keys of the
    parameter set are applied as overrides (see the module docstring), with the bound code
    of each override cached, so repeated calls with the same parameters cost a dictionary
    look-up and calls without them none.

    Examples
    --------
    >>> import ifmdh_tf
    >>> sys = ifmdh_tf.plant(ifmdh_tf.presets.paper())
    >>> sys.output_labels[:3]
    ['omega_e', 'omega_p', 'omega_m']
    """

    def __init__(self, params, *, name: str = "plant"):
        bound = codegen.bind(params)
        self.ifmdh_params = params
        self._bound = bound
        self._bindings: dict = {}  # override items (or all python-control params) -> Bound
        binding = self._binding

        def updfcn(t, x, u, params):
            b = binding(params) if params else bound
            return np.array(b.rhs(float(t), x.tolist(), u.tolist(), b.p))

        def outfcn(t, x, u, params):
            b = binding(params) if params else bound
            return b.outputs(float(t), x, u)

        super().__init__(
            updfcn, outfcn, name=name, states=list(model.STATE_NAMES),
            inputs=list(model.INPUT_NAMES), outputs=list(model.OUTPUT_NAMES),
        )  # fmt: skip

    def _binding(self, params: Mapping) -> codegen.Bound:
        """The bound code for python-control's ``params`` (dotted overrides, cached)."""
        cache = self._bindings
        try:
            key = tuple(params.items())
            return cache[key]
        except KeyError:
            pass
        except TypeError:  # an unhashable value (another subsystem's array): key on ours only
            key = None
        own = own_items(params)
        if key is None:
            try:
                return cache[own]
            except KeyError:
                key = own
            except TypeError:  # an unhashable override (a table): not cached
                return codegen.bind(self.ifmdh_params.replace(dict(own)))
        b = codegen.bind(self.ifmdh_params.replace(dict(own))) if own else self._bound
        if len(cache) >= _CACHE_SIZE:
            cache.pop(next(iter(cache)))
        cache[key] = b
        return b

    def linearize(self, x0, u0=None, t=0, params=None, eps=None, copy_names=False, **kwargs):
        """Analytic linearisation at (x0, u0) (the ``eps`` of finite differences is unused).

        ``params`` (merged with ``self.params``, as python-control does) are dotted overrides
        of the parameter set (see the module docstring).
        """
        x0, u0 = point_arguments(x0, u0, self.ninputs)
        merged = {**self.params, **params} if params else self.params
        bound = self._binding(merged) if merged else self._bound
        A, B, C, D = bound.linear_matrices(float(t), x0, u0)
        return named_statespace(A, B, C, D, self, copy_names=copy_names, **kwargs)


def point_arguments(x0, u0, ninputs: int):
    """``(x0, u0)`` as flat float arrays; x0 may be a python-control ``OperatingPoint``
    or the package's :class:`~ifmdh_tf.analysis.steady.SteadyState` (its states and inputs are
    used).

    Examples
    --------
    >>> from ifmdh_tf.blocks.plant_system import point_arguments
    >>> x, u = point_arguments([1, 2], None, 2)
    >>> x.tolist(), u.tolist()
    ([1.0, 2.0], [0.0, 0.0])
    """
    from ..analysis.steady import SteadyState

    if isinstance(x0, SteadyState):
        u0 = x0.u if u0 is None else u0
        x0 = x0.x
    if isinstance(x0, ct.OperatingPoint):
        u0 = x0.inputs if u0 is None else u0
        x0 = x0.states
    x0 = np.asarray(x0, float).ravel()
    u0 = np.zeros(ninputs) if u0 is None else np.asarray(u0, float).ravel()
    return x0, u0


def named_statespace(A, B, C, D, source, *, copy_names=False, **kwargs):
    """A ``control.StateSpace`` carrying the signal names of ``source`` (a linearisation).

    The state, input and output labels are those of ``source`` (overridable through
    ``kwargs``); with ``copy_names`` the system is named as ``control.linearize(...,
    copy_names=True)`` names it (the prefix and suffix of
    ``control.config.defaults['iosys.linearized_system_name_*']`` around the source's name).

    Examples
    --------
    >>> import numpy as np, ifmdh_tf
    >>> src = ifmdh_tf.plant(ifmdh_tf.presets.paper())
    >>> Z = np.zeros
    >>> from ifmdh_tf.blocks.plant_system import named_statespace
    >>> named_statespace(Z((7, 7)), Z((7, 2)), Z((9, 7)), Z((9, 2)), src).input_labels
    ['f_s', 'T_l']
    """
    lin = ct.StateSpace(A, B, C, D, remove_useless_states=False)
    if copy_names:  # the name control.linearize(..., copy_names=True) gives
        d = ct.config.defaults
        prefix = d["iosys.linearized_system_name_prefix"]
        kwargs.setdefault("name", prefix + source.name + d["iosys.linearized_system_name_suffix"])
    kwargs.setdefault("states", list(source.state_labels))
    kwargs.setdefault("inputs", list(source.input_labels))
    kwargs.setdefault("outputs", list(source.output_labels))
    return ct.StateSpace(lin, **kwargs)


def plant(params, *, name: str = "plant") -> PlantSystem:
    """The 7-state plant of ``params`` as a python-control system.

    Inputs ``f_s`` [Hz], ``T_l`` [N·m]; states :data:`~ifmdh_tf.physics.names.STATE_NAMES`;
    outputs :data:`~ifmdh_tf.physics.names.OUTPUT_NAMES` (SI).

    Examples
    --------
    >>> import ifmdh_tf
    >>> sys = ifmdh_tf.plant(ifmdh_tf.presets.paper())
    >>> sys.nstates, sys.input_labels
    (7, ['f_s', 'T_l'])
    """
    from ..parameters.files import as_params

    return PlantSystem(as_params(params), name=name)
