"""The driven load, Eq. (5) (:ref:`model-equations`).

J_T·ω̇_T = K_m·θ_2 + C_m·θ̇_2 − B_T·ω_T − T_load                         (5)

The load law says what the input T_l does (``[load] law``):

* ``"signed"`` (the paper): T_load = T_l, a signed torque that drives the shaft backwards
  when it exceeds what the motor delivers;
* ``"passive"``: a brake, T_load = T_l·tanh(ω_T/ω_s) (ω_s = ``load.omega_s``): it opposes
  the rotation with up to T_l and stalls the shaft instead of reversing it (a gear pump
  behind a relief valve, the bench's load).
"""

from __future__ import annotations

__all__ = ["acceleration", "load_torque", "LAWS"]

#: the load laws, in the order of their numeric code in the model (signed = 0, passive = 1)
LAWS = ("signed", "passive")


def load_torque(T_l, omega_T, *, passive=0, omega_s=0.5, tanh=None):
    """The torque the load takes from its shaft [N·m].

    ``passive`` is 0 for the signed law (T_l) and 1 for the passive one
    (T_l·tanh(ω_T/ω_s)).  With ``tanh`` = sympy's tanh (the symbolic model, ``passive`` a
    symbol) the result is a ``Piecewise`` on ``passive > 0``, so one expression serves both
    laws and the generated code evaluates the tanh only for the passive one; by default
    numbers with :mod:`math`'s tanh.

    Examples
    --------
    >>> from ifmdh_tf.physics import load
    >>> load.load_torque(100.0, -3.0)                           # signed: T_l whatever ω_T
    100.0
    >>> round(load.load_torque(100.0, -3.0, passive=1), 3)      # a brake opposes the rotation
    -99.999
    """
    if tanh is None:
        from math import tanh

        return T_l * tanh(omega_T / omega_s) if passive else T_l
    import sympy as sp

    return sp.Piecewise((T_l * tanh(omega_T / omega_s), sp.Gt(passive, 0)), (T_l, True))


def acceleration(theta_2, omega_T, T_load, *, K_m, J_T, B_T, C_m=0, twist_rate=0):
    """ω̇_T of Eq. (5) [rad/s²]; ``T_load`` from :func:`load_torque`.

    The coupling transmits K_m·θ_2 + C_m·θ̇_2 (``twist_rate`` = θ̇_2; C_m = 0 in the paper).

    Examples
    --------
    >>> from ifmdh_tf.physics import load
    >>> load.acceleration(0.1, 0.0, 40.0, K_m=1400.0, J_T=0.05, B_T=0.0)
    2000.0
    """
    return (K_m * theta_2 + C_m * twist_rate - B_T * omega_T - T_load) / J_T
