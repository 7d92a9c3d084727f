"""The frequency inverter's limits: clamp and rate limit of the commanded f_s (``[inverter]``).

The inverter's behaviour is written once, here, as sympy expressions in the
commanded frequency ``f_cmd`` [Hz]; the open-loop simulation, the closed loop's
fast path, the python-control systems (:func:`inverter_system`) and any code
generator (an FMU exporter) take them from :func:`equations`:

* clamp:  ``f_c = clamp(f_cmd, f_min, f_max)``
  ``= f_min + max(f_cmd − f_min, 0) − max(f_cmd − f_max, 0)``
* ``ramp = 0``: no state, the motor is fed ``f_s = f_c``;
* ``ramp > 0``: a ramp generator with one state ``f_r`` [Hz] (the output frequency),
  ``ḟ_r = clamp((f_c − f_r)/τ_r, −ramp, ramp)``, ``f_s = f_r``, with the tracking time
  constant ``τ_r`` = :data:`TAU_RAMP` = 1 ms: the output moves at the full ramp rate
  until it is within ``ramp·τ_r`` of the clamped command, then settles on it with
  time constant τ_r.  A run starts with ``f_r`` at the clamped first command.

``max(·, 0)`` is the model's ``pospart`` (:mod:`ifmdh_tf.physics.model`) (its derivative is the
step function), so the Jacobians are exact and piecewise constant.

Examples
--------
>>> import ifmdh_tf
>>> from ifmdh_tf.closed_loop import inverter
>>> p = ifmdh_tf.presets.paper().replace({"inverter.f_max": 60.0, "inverter.ramp": 20.0})
>>> eq = inverter.equations(p.inverter)
>>> [str(s) for s in eq.states], str(eq.output)
(['f_r'], 'f_r')
>>> float(inverter.clamp(75.0, 0.0, 60.0))
60.0
"""

from __future__ import annotations

from dataclasses import dataclass

import control as ct
import numpy as np
import sympy as sp

from ..numeric import codegen
from ..physics import model

__all__ = [
    "TAU_RAMP",
    "clamp",
    "clamped",
    "equations",
    "InverterEquations",
    "inverter_system",
    "sym_value",
]

#: tracking time constant of the ramp generator [s]
TAU_RAMP = 1e-3
F_CMD = sp.Symbol("f_cmd", real=True)
F_R = sp.Symbol("f_r", real=True)


def clamp(v, lo, hi):
    """``v`` clamped to ``[lo, hi]`` (lo < hi), written with max(·, 0) (sympy or numbers).

    Examples
    --------
    >>> from ifmdh_tf.closed_loop import inverter
    >>> [float(inverter.clamp(v, -1.0, 1.0)) for v in (-3.0, 0.5, 2.0)]
    [-1.0, 0.5, 1.0]
    """
    if all(isinstance(a, (int, float)) for a in (v, lo, hi)):
        return lo + max(v - lo, 0.0) - max(v - hi, 0.0)
    return lo + model.pospart(v - lo) - model.pospart(v - hi)


@dataclass(frozen=True)
class InverterEquations:
    """The inverter as expressions of the commanded frequency ``F_CMD``.

    Attributes
    ----------
    states : tuple of Symbol
        ``(f_r,)`` with a ramp limit, else empty.
    rhs : tuple of Expr
        Their derivatives [Hz/s].
    output : Expr
        The supply frequency f_s fed to the motor [Hz].
    """

    states: tuple
    rhs: tuple
    output: sp.Expr


def sym_value(v):
    """A gain or limit as a sympy number, or unchanged when it is already symbolic.

    Examples
    --------
    >>> from ifmdh_tf.closed_loop.inverter import sym_value
    >>> x = sym_value(70)
    >>> x, sym_value(x) is x
    (70.0000000000000, True)
    """
    return v if isinstance(v, sp.Basic) else sp.Float(v)


def equations(inv, f_cmd=F_CMD) -> InverterEquations:
    """The inverter of an :class:`~ifmdh_tf.parameters.params.InverterParams` (None: no limits).

    ``inv`` may also hold sympy symbols for ``f_min``, ``f_max`` and ``ramp`` (a ramp
    symbol means a ramp limit, ``ramp = 0`` none), as the FMU exporter uses to keep the
    limits tunable.

    Examples
    --------
    >>> from ifmdh_tf.closed_loop import inverter
    >>> inverter.equations(None).output
    f_cmd
    """
    if inv is None:
        return InverterEquations((), (), f_cmd)
    f_c = clamp(f_cmd, sym_value(inv.f_min), sym_value(inv.f_max))
    if inv.ramp == 0:
        return InverterEquations((), (), f_c)
    r = sym_value(inv.ramp)
    rate = clamp((f_c - F_R) / sp.Float(TAU_RAMP), -r, r)
    return InverterEquations((F_R,), (rate,), F_R)


def clamped(inv, f_cmd: float) -> float:
    """A constant command as the inverter feeds it [Hz]: clamped to [f_min, f_max] (unchanged
    without an ``[inverter]``), the steady value of :func:`equations`' clamp.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop import inverter
    >>> inverter.clamped(ifmdh_tf.presets.paper().inverter, 80.0), inverter.clamped(None, 80.0)
    (70.0, 80.0)
    """
    return float(f_cmd) if inv is None else min(max(float(f_cmd), inv.f_min), inv.f_max)


def initial_state(inv, f_cmd0: float) -> list:
    """Ramp-generator state at rest on the first command (empty without a ramp limit).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop import inverter
    >>> p = ifmdh_tf.presets.paper().replace({"inverter.f_max": 60.0, "inverter.ramp": 5.0})
    >>> inverter.initial_state(p.inverter, 80.0)
    [60.0]
    """
    if inv is None or inv.ramp == 0:
        return []
    return [clamped(inv, f_cmd0)]


def inverter_system(params, *, name: str = "inverter") -> ct.NonlinearIOSystem:
    """The inverter of ``params`` as a python-control system: input ``f_cmd``, output ``f_s``.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop import inverter
    >>> p = ifmdh_tf.presets.paper().replace({"inverter.f_max": 60.0})
    >>> sys = inverter.inverter_system(p)
    >>> float(sys.output(0.0, [], [75.0])[0])
    60.0
    """
    eq = equations(params.inverter)
    xs = list(eq.states)
    f_rhs = codegen.lambdify([xs, [F_CMD]], list(eq.rhs), vectorised=False)
    f_out = codegen.lambdify([xs, [F_CMD]], [eq.output], vectorised=False)

    def updfcn(t, x, u, _p):
        return np.array(f_rhs(list(x), [float(u[0])]), dtype=float)

    def outfcn(t, x, u, _p):
        return np.array(f_out(list(x), [float(u[0])]), dtype=float)

    return ct.nlsys(updfcn if xs else None, outfcn, inputs=["f_cmd"], outputs=["f_s"],
                    states=[str(s) for s in xs] or None, name=name)  # fmt: skip
