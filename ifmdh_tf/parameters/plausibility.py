"""Plausibility checks: values far outside a drive's range most often are unit mistakes.

The model is SI throughout (rad/s, Pa, m³/rad, …), while data sheets give rpm, MPa,
mL/rev and L/min.  A value that is a unit factor away from anything an IFMDH drive can
have is accepted (it may be a deliberate study) but gives an
:class:`~ifmdh_tf.errors.IfmdhWarning` that names the likely mistake.  The ranges are wide
on purpose: they flag factors of 2π, 10³ and 10⁶, not designs.

Examples
--------
>>> import warnings, ifmdh_tf
>>> with warnings.catch_warnings(record=True) as w:
...     warnings.simplefilter("always")
...     _ = ifmdh_tf.presets.paper().replace({"pump.D_p": 55})
>>> "mL/rev" in str(w[0].message)
True
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ..errors import IfmdhWarning, ParameterError

__all__ = ["check_params", "check_frequency", "check_load_torque", "RANGES"]

#: key -> (low, high, hint): outside [low, high] warns with the hint (SI values).
RANGES: dict[str, tuple[float, float, str]] = {
    "pump.D_p": (1e-8, 1e-3, "displacements are m³/rad: 55 mL/rev is 55e-6/(2π) = 8.75e-6"),
    "hydraulic_motor.D_m": (
        1e-8, 1e-3, "displacements are m³/rad: 55 mL/rev is 55e-6/(2π) = 8.75e-6"
    ),
    "line.V": (1e-7, 10.0, "the line volume is in m³: 1 L is 1e-3 m³"),
    "line.E_eff": (1e7, 1e11, "the bulk modulus is in Pa: 1.4 GPa is 1.4e9"),
    "pump.E_oil": (1e7, 1e11, "the bulk modulus is in Pa: 1.4 GPa is 1.4e9"),
    "motor.f_rated": (1.0, 1000.0, "f_rated is in Hz (not rad/s or rpm)"),
    "motor.U_rated": (1.0, 2e4, "U_rated is a phase voltage in V"),
    "pump.V_dead": (0.0, 1e-3, "the dead volume per piston is in m³: 10 mL is 1e-5"),
}  # fmt: skip


def _warn(message: str) -> None:
    warnings.warn(message, IfmdhWarning, stacklevel=4)


def check_params(params) -> list[str]:
    """Warn about every value of ``params`` far outside a drive's range; return the messages.

    Examples
    --------
    >>> import ifmdh_tf
    >>> check_params(ifmdh_tf.presets.paper())
    []
    """
    flat = params.to_dict()
    out = []
    for key, (lo, hi, hint) in RANGES.items():
        v = flat.get(key)
        if v is None or not math.isfinite(float(v)) or lo <= float(v) <= hi:
            continue
        msg = (
            f"parameter '{key}' = {float(v):.6g} is far outside the range of a drive "
            f"([{lo:g}, {hi:g}] SI); likely a unit mistake: {hint}"
        )
        out.append(msg)
        _warn(msg)
    return out


def check_frequency(params, f_s, *, factor: float = 3.0) -> str | None:
    """Warn when a supply frequency exceeds ``factor``·f_rated (likely rad/s or rpm as Hz).

    Field weakening takes drives to about twice f_rated; 2π times a plausible frequency
    (rad/s given as Hz) is beyond three times.

    Examples
    --------
    >>> import ifmdh_tf
    >>> check_frequency(ifmdh_tf.presets.paper(), 27.74) is None
    True
    """
    f = np.abs(np.asarray(f_s, float))
    f_rated = params.motor.f_rated
    if f.size == 0 or not np.any(f > factor * f_rated):
        return None
    fmax = float(np.nanmax(f))
    msg = (
        f"f_s = {fmax:g} Hz is {fmax / f_rated:.1f} times f_rated = {f_rated:g} Hz; "
        f"f_s is in Hz: was rad/s given (that would be {fmax / (2 * math.pi):.4g} Hz) "
        f"or rpm (that would be {fmax * params.motor.pole_pairs / 60:.4g} Hz)?"
    )
    _warn(msg)
    return msg


def check_load_torque(params, T_l, *, what: str = "T_l") -> None:
    """Refuse a negative load torque under the passive load law (``load.law = "passive"``).

    The passive law is a brake, T_load = T_l·tanh(ω_T/ω_s): T_l [N·m] is the most it takes
    from the shaft, opposing the rotation either way; a negative T_l would make it drive
    the shaft, which no brake does.  The signed law (the paper's) takes any sign.

    Raises
    ------
    ParameterError
        One line naming the value and the law.

    Examples
    --------
    >>> import ifmdh_tf
    >>> check_load_torque(ifmdh_tf.presets.get("bench"), [100.0, 0.0])
    >>> check_load_torque(ifmdh_tf.presets.get("bench"), -50.0)
    Traceback (most recent call last):
    ...
    ifmdh_tf.errors.ParameterError: T_l = -50 N·m is negative, but load.law = "passive" is a ...
    """
    if params.load.law != "passive":
        return
    T = np.asarray(T_l, float)
    neg = T[np.isfinite(T) & (T < 0)]
    if neg.size:
        raise ParameterError(
            f'{what} = {float(neg.min()):g} N·m is negative, but load.law = "passive" is a '
            "brake (T_l·tanh(ω_T/ω_s) opposes the rotation with up to T_l ≥ 0): give T_l ≥ 0, "
            'or load.law = "signed" for a load that drives the shaft'
        )
