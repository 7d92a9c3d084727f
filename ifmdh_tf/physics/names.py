"""The model's names and units, without the model: importing this needs no sympy.

:mod:`ifmdh_tf.physics.model` builds the equations in sympy and re-exports these; the numeric
code (steady states from the pre-generated functions, the ``ifmdh steady`` command)
takes them from here, so it starts without the symbolic machinery.

Examples
--------
>>> from ifmdh_tf.physics import model, names
>>> names.CHANNELS is model.CHANNELS
True
>>> names.CHANNELS["p_MPa"]
('P', 1e-06)
"""

from __future__ import annotations

import math

__all__ = ["STATE_NAMES", "INPUT_NAMES", "OUTPUT_NAMES", "CHANNELS", "SWITCHES", "signature",
           "model_value"]  # fmt: skip

#: the 7 states of the plant, in this order (SI: rad/s, rad, Pa)
STATE_NAMES = ("omega_e", "omega_p", "theta_1", "omega_m", "omega_T", "theta_2", "P")
INPUT_NAMES = ("f_s", "T_l")
#: SI outputs of the plant (the Figure-2 outputs first).
OUTPUT_NAMES = ("omega_e", "omega_p", "omega_m", "omega_T", "P", "T_e", "Q_p", "Q_m", "T_sh")
#: data-file channel -> (SI output, factor from SI to the file unit)
CHANNELS = {
    "n_e_rpm": ("omega_e", 30 / math.pi),
    "n_p_rpm": ("omega_p", 30 / math.pi),
    "n_m_rpm": ("omega_m", 30 / math.pi),
    "n_T_rpm": ("omega_T", 30 / math.pi),
    "p_MPa": ("P", 1e-6),
    "q_p_Lmin": ("Q_p", 6e4),
    "q_m_Lmin": ("Q_m", 6e4),
    "T_e_Nm": ("T_e", 1.0),
    "T_sh_Nm": ("T_sh", 1.0),
}

#: the model switches: dotted key -> the value its symbol takes for each setting.  A switch is
#: a parameter of the model's expressions taking 0 or 1 (a ``Piecewise`` on ``switch > 0``), so
#: one expression (and one generated function) serves both settings, exactly.
SWITCHES: dict[str, dict] = {
    "motor.field_weakening": {False: 0.0, True: 1.0},
    "load.law": {"signed": 0.0, "passive": 1.0},
}


def model_value(key: str, value) -> float:
    """The number the model's parameter ``key`` takes for the parameter-set value ``value``.

    A switch (:data:`SWITCHES`) maps its setting to 0 or 1; every other value is a float.

    Examples
    --------
    >>> from ifmdh_tf.physics import names
    >>> names.model_value("load.law", "passive"), names.model_value("pump.D_p", 8e-6)
    (1.0, 8e-06)
    """
    table = SWITCHES.get(key)
    if table is not None:
        return table[value]
    return float(value)


def signature(params) -> tuple:
    """``(effects, maps)`` key of :func:`~ifmdh_tf.physics.model.specialise` for a
    :class:`~ifmdh_tf.parameters.params.Params`.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.physics import names
    >>> names.signature(ifmdh_tf.presets.paper())
    ((), (False, False))
    """
    eff = tuple(e.key for e in params.effects if e.name != "sensor_delay")
    maps = (params.pump.correction is not None, params.hydraulic_motor.correction is not None)
    return eff, maps
