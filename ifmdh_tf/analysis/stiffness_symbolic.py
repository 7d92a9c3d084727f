"""The speed stiffness in symbols: Eqs. (20)-(22) and the steady state's implicit derivatives.

For one specialisation of the symbolic model (its effects and correction maps),
:class:`Symbolic` holds the steady-state equations ``R(z; u, θ) = 0`` and, for each
side (``SIDES``), the speed, the torque scale and the paper's ideal speed and
torque factor (Eqs. (21)-(22)) as sympy expressions, plus the generated numeric
functions :mod:`.stiffness` and :mod:`.stiffness_sensitivity` need.
Nothing is retyped: every expression comes from :func:`ifmdh_tf.physics.model.steady_equations`.

Examples
--------
>>> import ifmdh_tf
>>> from ifmdh_tf.analysis.stiffness_symbolic import symbolic_for
>>> sym = symbolic_for(ifmdh_tf.presets.paper())
>>> [str(v) for v in sym.z], sorted(sym.sides)
(['omega_e', 'omega_m', 'P'], ['motor', 'output'])
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from ..numeric import codegen
from ..physics import model, motor

__all__ = ["SIDES", "Symbolic", "symbolic", "symbolic_for"]

SIDES = ("output", "motor")


class _Side:
    """Symbolic quantities of one side: speed, torque scale, ideal speed, ideal torque factor."""

    def __init__(self, side, back):
        r, eta = model.symbol("reducer.ratio"), model.symbol("reducer.efficiency")
        i_d = model.symbol("drive.i_d")
        i_h = model.symbol("pump.D_p") / model.symbol("hydraulic_motor.D_m")  # Eq. (21)
        f_s = model.symbol("f_s")
        w_sync = motor.sync_speed(f_s, model.symbol("motor.pole_pairs"))
        if side == "output":
            self.speed = back[model.symbol("omega_T")]
            self.scale = sp.Integer(1)
            i_l = 1 / r
        else:
            self.speed = back[model.symbol("omega_m")]
            self.scale = 1 / (r * eta)
            i_l = sp.Integer(1)
        self.factor = i_d * i_h * i_l  # Eq. (22) as printed: T_ideal = T_E0·i_d·i_h·i_l
        self.ideal_speed = w_sync * self.factor  # Eq. (21): ω_ideal = ω_E·i_d·i_h·i_l


class Symbolic:
    """Steady-state equations of one specialisation and the functions stiffness needs."""

    def __init__(self, effects, maps):
        self.signature = (effects, maps)
        unknowns, residual, back = model.steady_equations(effects, maps)
        m = model.specialise(effects, maps)
        self.z = list(unknowns)
        self.u = list(m.inputs)
        self.R = residual
        self.back = back
        code = codegen.compiled(effects, maps)
        self.param_keys = code.param_keys
        self.theta = list(code.param_syms)
        sub = {s: back[s] for s in m.states}
        self.T_e = m.outputs["T_e"].subs(m.t, 0).subs(sub)
        self.sides = {s: _Side(s, back) for s in SIDES}
        self.z_index = [model.STATE_NAMES.index(str(s)) for s in self.z]
        f_s, T_l = self.u
        args = [self.z, self.u, self.theta]
        exprs = list(residual.diff(T_l)) + list(residual.diff(f_s))
        for s in SIDES:
            q = self.sides[s]
            exprs += [q.speed.diff(v) for v in self.z] + [q.speed.diff(T_l), q.speed.diff(f_s)]
            exprs += [q.scale, q.factor, q.ideal_speed]
        # every expression must broadcast: add 0*f_s so constants come back as arrays
        self._vec = codegen.lambdify(args, [e + 0 * f_s for e in exprs], vectorised=True)

    def vector_terms(self, bound, z, u):
        """Numeric first-order terms at arrays of points (dict of arrays)."""
        vals = bound.bind_function(self._vec, vectorised=True)(z, u, bound.p)
        n = np.broadcast(*u).shape
        vals = [np.broadcast_to(np.asarray(v, float), n) for v in vals]
        out = {"R_T": np.array(vals[0:3]), "R_f": np.array(vals[3:6])}
        k = 6
        for s in SIDES:
            out[s] = {
                "y_z": np.array(vals[k : k + 3]),
                "y_T": vals[k + 3],
                "y_f": vals[k + 4],
                "scale": vals[k + 5],
                "factor": vals[k + 6],
                "ideal_speed": vals[k + 7],
            }
            k += 8
        return out


@lru_cache(maxsize=32)
def symbolic(effects, maps) -> Symbolic:
    return Symbolic(effects, maps)


def symbolic_for(params) -> Symbolic:
    return symbolic(*model.signature(params))
