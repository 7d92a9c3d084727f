"""Units of data-file columns: which a quantity may have, and their factors.

A column is named ``SYMBOL_UNIT``.  Each symbol has a quantity and a canonical unit (the one
the package computes in, e.g. ``p_MPa``); a column may carry another unit of the same
quantity and is converted on reading:

=========  ==========================================  =========
quantity   units (factor to SI)                        canonical
=========  ==========================================  =========
pressure   ``MPa`` 1e6, ``bar`` 1e5, ``kPa`` 1e3,       ``MPa``
           ``Pa`` 1, ``psi`` 6894.757293168361
speed      ``rpm`` 2π/60, ``rad_s`` 1                   ``rpm``
flow       ``Lmin`` 1e-3/60, ``m3_s`` 1                 ``Lmin``
torque     ``Nm`` 1                                     ``Nm``
frequency  ``Hz`` 1                                     ``Hz``
time       ``s`` 1                                      ``s``
=========  ==========================================  =========

The factors are exact by definition (1 psi = 0.45359237 kg · 9.80665 m/s² / (0.0254 m)²,
1 bar = 10⁵ Pa, 1 rpm = 2π/60 rad/s, 1 L/min = 10⁻³/60 m³/s).

Examples
--------
>>> from ifmdh_tf.simulation import units
>>> units.parse("p_bar")
('p', 'bar')
>>> units.factor("p", "bar")          # bar -> MPa
0.1
>>> round(units.factor("n_T", "rad_s"), 4)   # rad/s -> rpm
9.5493
"""

from __future__ import annotations

import math

from ..errors import DataError

__all__ = ["UNITS", "SYMBOLS", "parse", "canonical", "factor", "check_unit", "mixups"]

#: quantity -> {unit: factor to SI}
UNITS = {
    "pressure": {"MPa": 1e6, "bar": 1e5, "kPa": 1e3, "Pa": 1.0,
                 "psi": 0.45359237 * 9.80665 / 0.0254**2},
    "speed": {"rpm": 2.0 * math.pi / 60.0, "rad_s": 1.0},
    "flow": {"Lmin": 1e-3 / 60.0, "m3_s": 1.0},
    "torque": {"Nm": 1.0},
    "frequency": {"Hz": 1.0},
    "time": {"s": 1.0},
}  # fmt: skip
_CANONICAL_UNIT = {"pressure": "MPa", "speed": "rpm", "flow": "Lmin", "torque": "Nm",
                   "frequency": "Hz", "time": "s"}  # fmt: skip
#: symbol -> quantity (the data-file columns the package reads)
SYMBOLS = {
    "time": "time", "f_s": "frequency", "T_l": "torque",
    "n_e": "speed", "n_p": "speed", "n_m": "speed", "n_T": "speed", "n_T_ref": "speed",
    "p": "pressure", "q_p": "flow", "q_m": "flow", "T_e": "torque", "T_sh": "torque",
}  # fmt: skip
_BY_LENGTH = sorted(SYMBOLS, key=len, reverse=True)


def parse(name: str) -> tuple[str, str] | None:
    """``(symbol, unit)`` of a column whose symbol is known, else None.

    Examples
    --------
    >>> from ifmdh_tf.simulation.units import parse
    >>> parse("n_T_ref_rpm"), parse("q_m_m3_s"), parse("temp_C")
    (('n_T_ref', 'rpm'), ('q_m', 'm3_s'), None)
    """
    for sym in _BY_LENGTH:
        if name.startswith(sym + "_") and len(name) > len(sym) + 1:
            return sym, name[len(sym) + 1 :]
    return None


def canonical(symbol: str) -> str:
    """The canonical column name of a symbol (``p`` -> ``p_MPa``).

    Examples
    --------
    >>> from ifmdh_tf.simulation.units import canonical
    >>> canonical("p"), canonical("q_p")
    ('p_MPa', 'q_p_Lmin')
    """
    return f"{symbol}_{_CANONICAL_UNIT[SYMBOLS[symbol]]}"


def factor(symbol: str, unit: str) -> float:
    """Multiplier from ``unit`` to the symbol's canonical unit.

    Examples
    --------
    >>> from ifmdh_tf.simulation.units import factor
    >>> factor("p", "kPa"), factor("q_p", "m3_s")
    (0.001, 60000.0)
    """
    q = UNITS[SYMBOLS[symbol]]
    return q[unit] / q[_CANONICAL_UNIT[SYMBOLS[symbol]]]


def check_unit(column: str, symbol: str, unit: str) -> bool:
    """True if ``unit`` is one of the symbol's quantity; False if it is no unit at all
    (the column is then ignored).

    Raises
    ------
    DataError
        For a unit of another quantity (``p_rpm``), naming the column and the units the
        quantity may have.

    Examples
    --------
    >>> from ifmdh_tf.simulation.units import check_unit
    >>> check_unit("p_bar", "p", "bar"), check_unit("p_atm", "p", "atm")
    (True, False)
    """
    quantity = SYMBOLS[symbol]
    if unit in UNITS[quantity]:
        return True
    other = next((q for q, us in UNITS.items() if unit in us), None)
    if other is None:
        return False
    allowed = ", ".join(UNITS[quantity])
    raise DataError(f"column '{column}': '{unit}' is a unit of {other}, not of {quantity}; "
                    f"a {quantity} column may be in {allowed}")  # fmt: skip


def mixups(column: str) -> dict:
    """Reading-to-model ratios a unit mix-up would give on a canonical column:
    ``{ratio: unit actually logged}`` (e.g. 10.0 -> 'bar' for ``p_MPa``), plus the plain
    decimal and minute/second factors with None.

    Examples
    --------
    >>> from ifmdh_tf.simulation.units import mixups
    >>> m = mixups("p_MPa")
    >>> m[10.0], m[1000.0], round(max(r for r, u in m.items() if u == "psi"), 2)
    ('bar', 'kPa', 145.04)
    """
    parsed = parse(column)
    out: dict = {f: None for f in (10.0, 0.1, 1000.0, 0.001, 60.0, 1.0 / 60.0)}
    if parsed is None:
        return out
    sym, unit = parsed
    q = UNITS[SYMBOLS[sym]]
    for u, fu in q.items():
        if u != unit:
            out[q[unit] / fu] = u
    return out
