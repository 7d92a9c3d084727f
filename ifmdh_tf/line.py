"""The pressure line with compressible oil, Eqs. (8)–(9) (:ref:`model-equations`).

    G2·Ṗ = Q_p − Q_m [− Q_turbulent],      G2 = V/E_eff                     (8)

Eliminating the flows with Eqs. (6)–(7) gives the paper's Eq. (9).
"""

from __future__ import annotations

__all__ = ["capacitance", "pressure_rate"]


def capacitance(*, V, E_eff):
    """G2 = V/E_eff [m³/Pa].

    Examples
    --------
    >>> from ifmdh_tf import line
    >>> line.capacitance(V=1e-3, E_eff=1e9)
    1e-12
    """
    return V / E_eff


def pressure_rate(Q_p, Q_m, *, G2, Q_extra=0):
    """Ṗ of Eq. (8) [Pa/s]; ``Q_extra`` is any further flow lost from the line.

    Examples
    --------
    >>> from ifmdh_tf import line
    >>> line.pressure_rate(1e-4, 0.9e-4, G2=1e-12)
    10000000.0
    """
    return (Q_p - Q_m - Q_extra) / G2
