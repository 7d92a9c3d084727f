"""The FMU's model: the plant of a parameter set composed with its inverter limits.

Without an ``[inverter]`` section this is the plant's symbolic model as it is.  With one,
the FMU input ``f_s`` is the *commanded* frequency: the inverter's output expression
(:func:`ifmdh_tf.closed_loop.inverter.equations`, with the limits as parameter symbols so that
they stay
tunable) replaces ``f_s`` in the plant's right-hand side, outputs and steady-state equations;
a ramp limit adds its state ``f_r``; the fed frequency is an extra output ``f_s_fed``.  At
rest the inverter's output is the clamped command (the ``ramp = 0`` expression), so the
steady-state equations in the command are the plant's with ``f_s`` replaced by it, and the
ramp state starts there, as :func:`ifmdh_tf.simulate` starts it.  The outputs are the
sensors' readings: their faults (model outputs), rounded to any ``[sensors]`` resolution
(fixed in the FMU).

Examples
--------
>>> import ifmdh_tf
>>> from ifmdh_tf.fmu import compose
>>> p = ifmdh_tf.presets.paper().replace({"inverter.f_max": 40.0, "inverter.ramp": 20.0})
>>> m = compose.compose(p)
>>> [s.name for s in m.states][-1], m.inverter_keys
('f_r', ('inverter.f_min', 'inverter.f_max', 'inverter.ramp'))
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import sympy as sp

from ..closed_loop import inverter
from ..physics import model

__all__ = ["compose", "FmuModel", "FED_OUTPUT"]

#: name, unit and description of the extra output with an ``[inverter]`` section
FED_OUTPUT = ("f_s_fed", "Hz", "supply frequency fed to the motor (after the [inverter] limits)")


@dataclass(frozen=True)
class FmuModel:
    """States, inputs, expressions and steady-state equations of the FMU.

    Attributes
    ----------
    states, inputs : tuple of Symbol
        The plant's 7 states (then ``f_r`` with a ramp limit); ``(f_s, T_l)``, where ``f_s``
        is the command when there is an ``[inverter]``.
    t : Symbol
    rhs : sympy.Matrix
    outputs : dict
        Output name -> expression: the data-file channels' SI outputs, then ``f_s_fed``.
    output_order : tuple of str
    steady : (tuple, sympy.Matrix, dict)
        Reduced steady-state unknowns, residual and back-substitution (every state) in the
        inputs and parameters, as :func:`ifmdh_tf.physics.model.steady_equations`.
    effects, maps : tuple
        Of the plant (:class:`~ifmdh_tf.physics.model.SymbolicModel`).
    inverter_keys : tuple of str
        Inverter parameters the expressions contain.
    """

    states: tuple
    inputs: tuple
    t: sp.Symbol
    rhs: sp.Matrix
    outputs: dict
    output_order: tuple
    steady: tuple
    effects: tuple
    maps: tuple
    inverter_keys: tuple


def _limits(inv):
    keys = ["inverter.f_min", "inverter.f_max"] + (["inverter.ramp"] if inv.ramp > 0 else [])
    syms = {k.split(".")[1]: model.symbol(k) for k in keys}
    return tuple(keys), SimpleNamespace(**{"ramp": 0, **syms})


def compose(params) -> FmuModel:
    """The FMU's model of ``params`` (see the module docstring)."""
    sig = model.signature(params)
    sym = model.specialise(*sig)
    unknowns, residual, back = model.steady_equations(*sig)
    channels = tuple(si for si, _ in model.CHANNELS.values())
    outputs = {n: sym.outputs[n] for n in channels}
    if params.sensors is not None:  # the readings at the sensors' resolution
        for ch, q in params.sensors.quantum.items():
            si, factor = model.CHANNELS[ch]
            outputs[si] = model.quantise(outputs[si] * sp.Float(factor), sp.Float(q)) / sp.Float(
                factor
            )
    states, rhs = tuple(sym.states), sp.Matrix(sym.rhs)
    if params.inverter is None:
        back = {s: back[s] for s in states}
        return FmuModel(states, tuple(sym.inputs), sym.t, rhs, outputs, channels,
                        (tuple(unknowns), residual, back), sym.effects, sym.maps, ())  # fmt: skip
    f_s = sym.inputs[0]
    keys, inv = _limits(params.inverter)
    eq = inverter.equations(inv, f_cmd=f_s)
    at_rest = inverter.equations(SimpleNamespace(f_min=inv.f_min, f_max=inv.f_max, ramp=0),
                                 f_cmd=f_s).output  # fmt: skip
    fed = {f_s: eq.output}
    rest = {f_s: at_rest}
    rhs = sp.Matrix([e.xreplace(fed) for e in rhs] + list(eq.rhs))
    outputs = {n: e.xreplace(fed) for n, e in outputs.items()}
    outputs[FED_OUTPUT[0]] = eq.output
    back = {s: sp.sympify(back[s]).xreplace(rest) for s in states}
    back.update({s: at_rest for s in eq.states})
    return FmuModel(states + tuple(eq.states), tuple(sym.inputs), sym.t, rhs, outputs,
                    channels + (FED_OUTPUT[0],), (tuple(unknowns), residual.xreplace(rest), back),
                    sym.effects, sym.maps, keys)  # fmt: skip
