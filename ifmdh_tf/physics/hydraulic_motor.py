"""Hydraulic motor: shaft balance Eq. (4) and inlet flow Eq. (7) (:ref:`model-equations`).

    J_m·ω̇_m = D_m·P − B_m·ω_m − T_c2/(r·η) [− T_c·tanh(ω_m/ω_s)]          (4)
    T_c2    = K_m·θ_2 + C_m·θ̇_2 (coupling torque; C_m = 0 in the paper)
    Q_m     = (D_m + C_wm)·ω_m + C_pm·P + C_m(ω_m, P)                       (7)

The reducer (ratio r, efficiency η) sits between motor and load coupling, so
the coupling torque T_c2 reaches the motor shaft as T_c2/(r·η).
"""

from __future__ import annotations

__all__ = ["inlet_flow", "acceleration"]


def inlet_flow(omega_m, P, *, D_m, C_wm, C_pm, C_m):
    """Q_m of Eq. (7) [m³/s].

    Examples
    --------
    >>> from ifmdh_tf.physics import hydraulic_motor
    >>> hydraulic_motor.inlet_flow(100.0, 0.0, D_m=7.8e-6, C_wm=0.0, C_pm=1e-12, C_m=0.0)
    0.00078
    """
    return (D_m + C_wm) * omega_m + C_pm * P + C_m


def acceleration(
    P, omega_m, theta_2, *, D_m, J_m, B_m, K_m, r, eta, T_friction=0, C_m=0, twist_rate=0
):
    """ω̇_m of Eq. (4) with the output reducer [rad/s²].

    The load coupling transmits K_m·θ_2 + C_m·θ̇_2 (``twist_rate`` = θ̇_2; C_m = 0 in the
    paper).

    Examples
    --------
    >>> from ifmdh_tf.physics import hydraulic_motor
    >>> hydraulic_motor.acceleration(1e7, 0.0, 0.0, D_m=7.8e-6, J_m=0.078, B_m=0.0,
    ...     K_m=1400.0, r=1.0, eta=1.0)
    1000.0
    """
    T_c = K_m * theta_2 + C_m * twist_rate
    return (D_m * P - B_m * omega_m - T_c / (r * eta) - T_friction) / J_m
