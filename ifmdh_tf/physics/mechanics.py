"""Shafts and elastic couplings, paper Eqs. (2)–(5) (:ref:`model-equations`).

The pump-side coupling (stiffness K_p, twist θ_1) sits behind the combiner box
(ratio i_d: pump-side speed = i_d·ω_e, an ideal gear); the load-side coupling
(K_m, twist θ_2) sits behind the output reducer (ratio r, efficiency η).  Each coupling
transmits its spring torque plus an optional viscous part, K·θ + C·θ̇ (C = 0 in the paper):

    T_c1    = K_p·θ_1 + C_p·θ̇_1,   T_c2 = K_m·θ_2 + C_m·θ̇_2     coupling torques
    J_e·ω̇_e = T_e − B_e·ω_e − i_d·T_c1                 (2)
    θ̇_1     = i_d·ω_e − ω_p
    θ̇_2     = ω_m/r − ω_T

The pump, hydraulic-motor and load shaft balances live in :mod:`.pump`,
:mod:`.hydraulic_motor` and :mod:`.load`.
"""

from __future__ import annotations

__all__ = [
    "coupling_torque",
    "emotor_acceleration",
    "pump_coupling_twist_rate",
    "load_coupling_twist_rate",
    "shaft_torque",
]


def coupling_torque(theta, twist_rate, *, K, C=0):
    """Torque an elastic coupling transmits, K·θ + C·θ̇ [N·m].

    ``K`` is the torsional stiffness [N·m/rad], ``C`` the coupling's viscous damping
    [N·m·s/rad] (0: the paper's pure spring) and ``twist_rate`` the twist rate θ̇ [rad/s].

    Examples
    --------
    >>> from ifmdh_tf.physics import mechanics
    >>> mechanics.coupling_torque(0.1, 2.0, K=1400.0, C=5.0)
    150.0
    """
    return K * theta + C * twist_rate


def emotor_acceleration(T_e, omega_e, theta_1, *, J_e, B_e, K_p, i_d, C_p=0, twist_rate=0):
    """ω̇_e of Eq. (2) with the combiner box [rad/s²].

    The pump coupling transmits K_p·θ_1 + C_p·θ̇_1 (``twist_rate`` = θ̇_1; see
    :func:`coupling_torque`).

    Examples
    --------
    >>> from ifmdh_tf.physics import mechanics
    >>> mechanics.emotor_acceleration(10.0, 0.0, 0.0, J_e=0.5, B_e=0.0, K_p=1400.0, i_d=1.0)
    20.0
    """
    T_c = coupling_torque(theta_1, twist_rate, K=K_p, C=C_p)
    return (T_e - B_e * omega_e - i_d * T_c) / J_e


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


def shaft_torque(theta_1, *, K_p, C_p=0, twist_rate=0):
    """Torque measured in the pump-side coupling, T_sh = K_p·θ_1 + C_p·θ̇_1 [N·m].

    The torque the coupling transmits (:func:`coupling_torque`); without coupling damping
    (the paper) K_p·θ_1.

    Examples
    --------
    >>> from ifmdh_tf.physics import mechanics
    >>> mechanics.shaft_torque(0.1, K_p=1400.0)
    140.0
    """
    return coupling_torque(theta_1, twist_rate, K=K_p, C=C_p)
