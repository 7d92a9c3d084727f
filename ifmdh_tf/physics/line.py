"""The pressure line with compressible oil, Eqs. (8)–(9) (:ref:`model-equations`).

    G2·Ṗ = Q_p − Q_m − Q_r [− Q_turbulent],      G2 = V/E_eff               (8)

with the relief valve's flow Q_r = K·max(P − P_crack, 0) (no valve: K = 0).

Eliminating the flows with Eqs. (6)–(7) gives the paper's Eq. (9).
"""

from __future__ import annotations

__all__ = ["capacitance", "pressure_rate", "relief_flow"]


def capacitance(*, V, E_eff):
    """G2 = V/E_eff [m³/Pa].

    Examples
    --------
    >>> from ifmdh_tf.physics import line
    >>> line.capacitance(V=1e-3, E_eff=1e9)
    1e-12
    """
    return V / E_eff


def pressure_rate(Q_p, Q_m, *, G2, Q_extra=0):
    """Ṗ of Eq. (8) [Pa/s]; ``Q_extra`` is any further flow lost from the line.

    Examples
    --------
    >>> from ifmdh_tf.physics import line
    >>> line.pressure_rate(1e-4, 0.9e-4, G2=1e-12)
    10000000.0
    """
    return (Q_p - Q_m - Q_extra) / G2


def relief_flow(P, *, P_crack, K, pospart=None):
    """Flow through the pressure-relief valve, Q_r = K·max(P − P_crack, 0) [m³/s].

    ``pospart`` is the max(·, 0) to use (the symbolic model passes its own, which has
    a derivative sympy can use); by default the builtin ``max``.

    Examples
    --------
    >>> from ifmdh_tf.physics import line
    >>> line.relief_flow(43e6, P_crack=42e6, K=1e-9)
    0.001
    >>> line.relief_flow(40e6, P_crack=42e6, K=1e-9)
    0.0
    """
    if pospart is None:
        return K * max(P - P_crack, 0.0)
    return K * pospart(P - P_crack)
