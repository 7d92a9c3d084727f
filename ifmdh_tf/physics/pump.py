"""Axial piston pump: shaft balance Eq. (3) and outlet flow Eq. (6) (:ref:`model-equations`).

    J_p·ω̇_p = T_c1 − B_p·ω_p − D_p·P_pump [− T_c·tanh(ω_p/ω_s)]          (3)
    T_c1    = K_p·θ_1 + C_p·θ̇_1 (coupling torque; C_p = 0 in the paper)
    G1(P)   = z_p·V_dead·(1 − exp((P_0 − P)/E_oil))/(2π)                   compression loss
    Q_p     = (D_p − G1(P) − C_wp)·ω_p − C_pp·P − C_p(ω_p, P)              (6)

``C_*`` are loss coefficients: positive means flow lost.  The paper's Table 1
gives the pump's speed coefficient with the opposite sign (its "speed loss"
adds flow): in this form C_wp = −4.236e-7/(2π) m³/rad.
"""

from __future__ import annotations

import sympy as sp

__all__ = ["compression_loss", "outlet_flow", "acceleration"]


def compression_loss(P, *, z_p, V_dead, E_oil, P_0):
    """G1(P): flow lost to compressing the dead volume, per radian [m³/rad].

    Examples
    --------
    >>> from ifmdh_tf.physics import pump
    >>> float(pump.compression_loss(0.0, z_p=9, V_dead=2.5e-6, E_oil=1.6e9, P_0=0.0))
    0.0
    """
    return z_p * V_dead * (1 - sp.exp((P_0 - P) / E_oil)) / (2 * sp.pi)


def outlet_flow(omega_p, P, *, D_p_flow, G1, C_wp, C_pp, C_p):
    """Q_p of Eq. (6) [m³/s]; ``D_p_flow`` is the displacement seen by the flow.

    Examples
    --------
    >>> from ifmdh_tf.physics import pump
    >>> round(pump.outlet_flow(100.0, 1e7, D_p_flow=8e-6, G1=0.0, C_wp=0.0, C_pp=1e-12,
    ...     C_p=0.0), 12)
    0.00079
    """
    return (D_p_flow - G1 - C_wp) * omega_p - C_pp * P - C_p


def acceleration(
    theta_1, omega_p, P_pump, *, K_p, J_p, B_p, D_p, T_friction=0, C_p=0, twist_rate=0
):
    """ω̇_p of Eq. (3) [rad/s²]; ``P_pump`` is the pressure the pump works against.

    The coupling transmits K_p·θ_1 + C_p·θ̇_1 (``twist_rate`` = θ̇_1; C_p = 0 in the paper).

    Examples
    --------
    >>> from ifmdh_tf.physics import pump
    >>> pump.acceleration(0.1, 0.0, 0.0, K_p=1400.0, J_p=0.05, B_p=0.0, D_p=8e-6)
    2800.0
    """
    T_c = K_p * theta_1 + C_p * twist_rate
    return (T_c - B_p * omega_p - D_p * P_pump - T_friction) / J_p
