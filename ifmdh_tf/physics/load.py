"""The driven load, Eq. (5) (:ref:`model-equations`).

J_T·ω̇_T = K_m·θ_2 − B_T·ω_T − T_l                                        (5)
"""

from __future__ import annotations

__all__ = ["acceleration"]


def acceleration(theta_2, omega_T, T_l, *, K_m, J_T, B_T):
    """ω̇_T of Eq. (5) [rad/s²].

    Examples
    --------
    >>> from ifmdh_tf.physics import load
    >>> load.acceleration(0.1, 0.0, 40.0, K_m=1400.0, J_T=0.05, B_T=0.0)
    2000.0
    """
    return (K_m * theta_2 - B_T * omega_T - T_l) / J_T
