"""The model's functions with hand-given derivatives: sympy differentiates them exactly,
lambdify maps them to the numeric implementations (:mod:`ifmdh_tf.numeric.runtime`).

sign·sqrt, max(·, 0) and Q·abs(Q) written this way avoid DiracDelta/re/im terms in the
Jacobians; the correction maps are Python table look-ups bound per parameter set.
:mod:`.model` builds the equations with them (and re-exports them).

Examples
--------
>>> import sympy as sp
>>> from ifmdh_tf.physics.functions import qabs, ssqrt
>>> x = sp.Symbol("x", real=True)
>>> sp.diff(ssqrt(x), x), sp.diff(qabs(x), x, 2)
(ssqrt_d(x), 2*(-step(-x) + step(x)))
"""

from __future__ import annotations

import sympy as sp

# the sympy function classes (C_p, C_m and their derivatives, ssqrt, ssqrt_d, step, qround,
# pospart, qabs, absd) are used by name in the model and the generated code, not documented API
__all__ = ["quantise"]


class _NoSecond(sp.Function):
    def fdiff(self, argindex=1):  # pragma: no cover - second derivatives are never needed
        raise NotImplementedError(f"second derivatives of {self.func.__name__} are not provided")


class C_p_dw(_NoSecond):
    """∂C_p/∂ω_p of the pump correction map."""

    nargs = 2


class C_p_dP(_NoSecond):
    """∂C_p/∂P of the pump correction map."""

    nargs = 2


class C_m_dw(_NoSecond):
    """∂C_m/∂ω_m of the motor correction map."""

    nargs = 2


class C_m_dP(_NoSecond):
    """∂C_m/∂P of the motor correction map."""

    nargs = 2


class C_p(sp.Function):
    """Pump flow-correction map C_p(ω_p, P) [m³/s]."""

    nargs = 2

    def fdiff(self, argindex=1):
        return (C_p_dw if argindex == 1 else C_p_dP)(*self.args)


class C_m(sp.Function):
    """Motor flow-correction map C_m(ω_m, P) [m³/s]."""

    nargs = 2

    def fdiff(self, argindex=1):
        return (C_m_dw if argindex == 1 else C_m_dP)(*self.args)


class ssqrt_d(sp.Function):
    """d/dP of sign(P)·sqrt(abs(P)) = 1/(2·sqrt(abs(P))), held below abs(P) = 1 Pa (numeric
    ``runtime.SSQRT_FLOOR``): its derivative −P·abs(P)^(−5/2)/4 above, 0 below."""

    nargs = 1

    def fdiff(self, argindex=1):  # the exact Jacobian of the forward sensitivities needs it
        x = self.args[0]
        return sp.Piecewise((-x * sp.Abs(x) ** sp.Rational(-5, 2) / 4, sp.Abs(x) > 1), (0, True))


class ssqrt(sp.Function):
    """sign(P)·sqrt(abs(P))."""

    nargs = 1

    def fdiff(self, argindex=1):
        return ssqrt_d(self.args[0])


class step(sp.Function):
    """Heaviside step (1 for x > 0, else 0): derivative of max(x, 0).

    Its own derivative is taken as 0 (true everywhere but at x = 0), so second derivatives
    of max(·, 0) terms (the relief valve's) exist and expressions that switch on a
    condition (the inverter clamp, anti-windup) have exact Jacobians.
    """

    nargs = 1

    def _eval_is_real(self):
        return self.args[0].is_real

    def fdiff(self, argindex=1):
        return sp.Integer(0)


class qround(sp.Function):
    """Round to the nearest integer, ``floor(x + 1/2)``: a sensor's quantiser.

    Its derivative is taken as 0 (true everywhere but at the steps).
    """

    nargs = 1

    def fdiff(self, argindex=1):
        return sp.Integer(0)


def quantise(y, q):
    """``y`` read by a sensor of resolution ``q`` (the same unit): ``q·qround(y/q)``.

    Examples
    --------
    >>> from ifmdh_tf.physics import model
    >>> model.quantise(model.sp.Symbol("y"), 2)
    2*qround(y/2)
    """
    return q * qround(y / q)


class pospart(sp.Function):
    """max(x, 0) (real for a real argument, so sympy differentiates abs(pospart(·)) as real)."""

    nargs = 1

    def _eval_is_real(self):
        return self.args[0].is_real

    def fdiff(self, argindex=1):
        return step(self.args[0])


class absd(sp.Function):
    """d/dQ (Q·abs(Q)) = 2·abs(Q); its derivative 2·sign(Q) (0 at Q = 0)."""

    nargs = 1

    def fdiff(self, argindex=1):
        return 2 * step(self.args[0]) - 2 * step(-self.args[0])


class qabs(sp.Function):
    """Q·abs(Q) (signed square)."""

    nargs = 1

    def fdiff(self, argindex=1):
        return absd(self.args[0])
