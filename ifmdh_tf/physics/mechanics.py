"""Shafts and elastic couplings, paper Eqs. (2)–(5) (:ref:`model-equations`).

The pump-side coupling (stiffness K_p, twist θ_1) sits behind the combiner box
(ratio i_d: pump-side speed = i_d·ω_e, an ideal gear); the load-side coupling
(K_m, twist θ_2) sits behind the output reducer (ratio r, efficiency η).

    J_e·ω̇_e = T_e − B_e·ω_e − i_d·K_p·θ_1            (2)
    θ̇_1     = i_d·ω_e − ω_p
    θ̇_2     = ω_m/r − ω_T

The pump, hydraulic-motor and load shaft balances live in :mod:`.pump`,
:mod:`.hydraulic_motor` and :mod:`.load`.
"""

from __future__ import annotations

__all__ = [
    "emotor_acceleration",
    "pump_coupling_twist_rate",
    "load_coupling_twist_rate",
    "shaft_torque",
]


def emotor_acceleration(T_e, omega_e, theta_1, *, J_e, B_e, K_p, i_d):
    """ω̇_e of Eq. (2) with the combiner box [rad/s²].

    Examples
    --------
    >>> from ifmdh_tf.physics import mechanics
    >>> mechanics.emotor_acceleration(10.0, 0.0, 0.0, J_e=0.5, B_e=0.0, K_p=1400.0, i_d=1.0)
    20.0
    """
    return (T_e - B_e * omega_e - i_d * K_p * theta_1) / J_e


def pump_coupling_twist_rate(omega_e, omega_p, *, i_d):
    """θ̇_1: twist rate of the pump-side coupling [rad/s].

    Examples
    --------
    >>> from ifmdh_tf.physics import mechanics
    >>> mechanics.pump_coupling_twist_rate(100.0, 99.0, i_d=1.0)
    1.0
    """
    return i_d * omega_e - omega_p


def load_coupling_twist_rate(omega_m, omega_T, *, r):
    """θ̇_2: twist rate of the load-side coupling behind the reducer [rad/s].

    Examples
    --------
    >>> from ifmdh_tf.physics import mechanics
    >>> mechanics.load_coupling_twist_rate(100.0, 50.0, r=2.0)
    0.0
    """
    return omega_m / r - omega_T


def shaft_torque(theta_1, *, K_p):
    """Torque measured in the pump-side coupling, T_sh = K_p·θ_1 [N·m].

    Examples
    --------
    >>> from ifmdh_tf.physics import mechanics
    >>> mechanics.shaft_torque(0.1, K_p=1400.0)
    140.0
    """
    return K_p * theta_1
