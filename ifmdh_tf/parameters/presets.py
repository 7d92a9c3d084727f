"""Parameter presets with the provenance of every value.

``paper``
    The paper's model as published, of the bench of the paper (Tables 1-3): Siemens
    1LG0206-4AA70 (30 kW, 4 poles, 1470 rpm at 50 Hz), HPV55 pump (55 mL), HMV105 motor
    set to 49 mL.  Eq. (1) without a voltage ceiling (``motor.field_weakening = false``),
    the signed load torque of Eq. (5) (``load.law = "signed"``), no relief valve; an
    ``[inverter]`` of 0-70 Hz (assumed, unlimited ramp) so that a controller always has
    limits; the ``[limits]`` envelope of Table 3 (checked, never enforced).
``bench``
    The same bench with what its hardware adds to the paper's model: field weakening above
    f_rated, a passive load (the gear pump behind a relief valve brakes, it cannot drive the
    motor backwards), a line relief valve, an inverter with a 50 Hz/s ramp and couplings
    with an elastomer coupling's damping.
``e_motor1``, ``e_motor2``
    The two e-motors of Section 6.3.2, on the paper's model: the same breakdown torque,
    different slip.  ``e_motor1`` is the bench motor (equal to ``paper``); ``e_motor2`` is
    stiffer (lower rotor resistance).

Every value is tagged with where it comes from (:func:`provenance`):

* ``table2`` / ``table3`` - printed in the paper's Table 2 / Table 3 (converted to SI;
  the ``[limits]`` envelope keeps the file units rpm and L/min);
* ``table1`` - the paper's Table 1 identification, re-signed into this toolbox's
  loss form (:ref:`model-table1`);
* ``paper`` - what the paper's equations and text state (the section is in the note);
* ``assumed`` - left open by the paper; a plausible value for this size of machine,
  with the reason;
* ``calibrated`` - left open by the paper and fitted, with :mod:`ifmdh_tf.paper.calibrate`,
  to numbers the paper reports (Section 6.3.2).

The calibration (``python -m ifmdh_tf.paper.calibrate``; docs/stiffness.md) fits ``drive.i_d``
(shared, 0.8055) and ``motor.R_r`` per motor (E-motor1 = ``paper``: 0.3481 ohm,
E-motor2: 0.2744 ohm); the four Section 6.3.2 drops are met within 0.53 rpm.  Two
caveats: the paper calls ``i_d`` a "ramp-up" ratio, but with Table 1's speed losses the
no-load drop is at least about 49·i_d rpm, so no ratio >= 1 gives 48 rpm; and the fitted
E-motor1 runs at about 1394 rpm at rated torque (50 Hz), a 7 % slip, where the 1LG0
nameplate (Table 3) says 1470 rpm - the paper's Section 6 motors are softer than the
bench's nameplate.

Examples
--------
>>> from ifmdh_tf import presets
>>> p = presets.paper()
>>> round(p.pump.D_p * 2 * 3.141592653589793 * 1e6, 6)   # mL/rev
55.0
>>> presets.provenance("paper")["pump.C_pp"]["source"]
'table1'
"""

from __future__ import annotations

import math

from .params import Params

__all__ = [
    "NAMES", "get", "nested", "base", "base_source", "paper", "bench", "e_motor1", "e_motor2",
    "provenance", "table",
]  # fmt: skip

#: the names of the presets
NAMES = ("paper", "bench", "e_motor1", "e_motor2")
_TWO_PI = 2 * math.pi

# key -> (value, source, note)
_BASE: dict[str, tuple[float | bool | str, str, str]] = {
    "motor.phases": (3, "table3", "three-phase induction motor"),
    "motor.pole_pairs": (2, "table3", "4 poles: 1470 rpm rated at 50 Hz"),
    "motor.R_s": (0.10, "assumed", "typical stator resistance of a 30 kW, 400 V machine"),
    "motor.R_r": (0.08, "assumed",
                  "rotor resistance giving the 1LG0 nameplate slip (1476 rpm at 195 N·m, 50 Hz); "
                  "start value of the calibration, which replaces it per preset (_OVERRIDES)"),
    "motor.X_ls": (0.35, "assumed", "stator leakage reactance at 50 Hz, typical for 30 kW"),
    "motor.X_lr": (0.35, "assumed", "rotor leakage reactance at 50 Hz, typical for 30 kW"),
    "motor.U_rated": (400 / math.sqrt(3), "table3",
                      "400 V line voltage in star: 230.9 V per phase (rated data of the 1LG0)"),
    "motor.f_rated": (50.0, "table3", "rated frequency of the 1470 rpm rating"),
    "motor.U_boost": (0.0, "assumed",
                      "linear V/f (Section 5: 'constant voltage-to-frequency ratio')"),
    "motor.J_e": (0.524, "table2", ""),
    "motor.B_e": (0.041, "table2", "printed as Nm/rad; read as N·m·s/rad (viscous)"),
    "drive.i_d": (1.0, "assumed",
                  "combiner-box ratio not given; start value of the calibration, which replaces "
                  "it (_OVERRIDES)"),
    "coupling_pump.K_p": (1400.0, "table2", ""),
    "pump.D_p": (55e-6 / _TWO_PI, "table2", "55 mL/rev"),
    "pump.J_p": (0.0554, "table2", ""),
    "pump.B_p": (0.039, "table2", "printed as Nm/rad; read as N·m·s/rad"),
    "pump.C_wp": (-4.236e-7 / _TWO_PI, "table1",
                  "Table 1 C_wp = 4.236e-7 m³/r adds flow: loss form -4.236e-7/(2π) m³/rad"),
    "pump.C_pp": (3.392e-12, "table1",
                  "Table 1 C_pp = -3.392e-12 (signed form): loss form +3.392e-12 m³/(s·Pa)"),
    "pump.z_p": (9, "assumed", "9 pistons, usual for an axial piston pump of this size"),
    "pump.V_dead": (2.5e-6, "assumed",
                    "dead volume per piston, ~40 % of the 6.1 mL swept per piston"),
    "pump.E_oil": (1.6e9, "assumed", "tangent bulk modulus of mineral hydraulic oil"),
    "pump.P_0": (0.0, "assumed", "suction at atmospheric pressure (gauge pressures throughout)"),
    "line.V": (1.0e-3, "assumed", "1 L: about 2 m of 25 mm hose plus pump and motor ports"),
    "line.E_eff": (1.0e9, "assumed", "effective modulus of oil in a reinforced hose"),
    "hydraulic_motor.D_m": (49e-6 / _TWO_PI, "table2", "49 mL/rev (HMV105 set to 49 mL)"),
    "hydraulic_motor.J_m": (0.0644, "table2", ""),
    "hydraulic_motor.B_m": (0.043, "table2", "printed as Nm/rad; read as N·m·s/rad"),
    "hydraulic_motor.C_wm": (3.121e-6 / _TWO_PI, "table1", "Table 1: 3.121e-6 m³/r lost"),
    "hydraulic_motor.C_pm": (8.214e-13, "table1", "Table 1: 8.214e-13 m³/(s·Pa) lost"),
    "reducer.ratio": (1.0, "assumed", "bench: no reducer (Section 6.3.3 adds one)"),
    "reducer.efficiency": (1.0, "assumed", "no reducer"),
    "coupling_load.K_m": (1400.0, "table2", ""),
    "load.J_T": (0.05, "assumed", "gear pump CBY4150 used as load plus torque sensor"),
    "load.B_T": (0.04, "assumed", "same order as the other shafts of Table 2"),
    "limits.P_max": (42e6, "table3", "rated pressure of the HPV55 pump and HMV105 motor"),
    "limits.n_p_max": (3300.0, "table3", "maximum speed of the HPV55 pump [rpm]"),
    "limits.n_m_max": (3500.0, "table3", "maximum speed of the HMV105 motor [rpm]"),
    "limits.q_max": (150.0, "table3", "range of the Karl BEM300 flow sensor [L/min]"),
    "limits.P_sensor_max": (60e6, "table3", "range of the HYDAC HDA4844 transducer"),
    "coupling_pump.C_p": (0.0, "assumed",
                          "the paper's couplings are pure springs (Table 2 gives K_p only)"),
    "coupling_load.C_m": (0.0, "assumed",
                          "the paper's couplings are pure springs (Table 2 gives K_m only)"),
    "load.omega_s": (0.5, "assumed",
                     "speed scale of the passive load law (inactive with the signed law): the "
                     "brake reaches 96 % of T_l at 1 rad/s (10 rpm)"),
}  # fmt: skip

# the paper's model as published: Eq. (1) without a voltage ceiling, the signed load of Eq. (5),
# no relief valve; an inverter only so that a controller always has limits
_PAPER: dict[str, tuple[float | bool | str, str, str]] = {
    "motor.field_weakening": (False, "paper",
                              "Eq. (1) with the constant-V/f law of Section 5 and no voltage "
                              "ceiling: U_s keeps rising above f_rated (the 'nearly 16 times' "
                              "of Section 6.3.3, reducer ratio 4 at about 63 Hz, needs it)"),
    "load.law": ("signed", "paper", "Eq. (5): T_l enters the load balance as a signed torque"),
    "inverter.f_min": (0.0, "assumed",
                       "the paper gives no inverter limits; 0 Hz: no reversing of the supply"),
    "inverter.f_max": (70.0, "assumed",
                       "the paper gives no inverter limits; 70 Hz covers every operating point "
                       "of its studies (the ratio-4 study of Section 6.3.3 runs the motor near "
                       "63 Hz) with a margin, so a speed controller always has a limit"),
    "inverter.ramp": (0.0, "assumed",
                      "unlimited (0): the paper's inputs change f_s in steps, which a ramp "
                      "would alter"),
}  # fmt: skip
# the same bench with what its hardware adds to the paper's model
_BENCH: dict[str, tuple[float | bool | str, str, str]] = {
    "motor.field_weakening": (True, "assumed",
                              "a V/f inverter cannot output more than its supply's 400 V: above "
                              "f_rated it holds U_rated (field weakening)"),
    "load.law": ("passive", "assumed",
                 "the load is a gear pump (CBY4150) behind a relief valve, a brake: it stalls "
                 "under an overload instead of driving the hydraulic motor backwards"),
    "inverter.f_min": (0.0, "assumed", "no reversing of the supply"),
    "inverter.f_max": (70.0, "assumed",
                       "as the paper preset: above the 63 Hz of the ratio-4 study"),
    "inverter.ramp": (50.0, "assumed",
                      "50 Hz/s: 0 to 50 Hz in 1 s, a short acceleration ramp of a 30 kW "
                      "inverter"),
    "coupling_pump.C_p": (1.06, "assumed",
                          "an elastomer jaw coupling damps: relative damping psi = 0.8 (coupling "
                          "makers' figure for a 92 Shore A spider), C = psi·K/(2π·ω) at the "
                          "pump coupling's mode (ω = 168 rad/s at 30 Hz, 100 N·m), a damping "
                          "ratio of 0.07; the paper's spring alone rang for seconds"),
    "coupling_load.C_m": (0.795, "assumed",
                          "as coupling_pump.C_p, at the load coupling's mode (ω = 224 rad/s): "
                          "psi = 0.8, a damping ratio of 0.065; undamped (the paper's spring "
                          "alone), an overload step left the hydraulic motor ringing through "
                          "zero speed for seconds"),
    "relief_valve.P_crack": (42e6, "assumed",
                             "the paper names no line relief valve; cracking at the 42 MPa "
                             "rated pressure of pump and motor (Table 3), so the rating is "
                             "passed only by the valve's override"),
    "relief_valve.K": (55e-6 * 3300 / 60 / 4.2e6, "assumed",
                       "the pump's full flow (55 mL x 3300 rpm = 181.5 L/min, Table 3) passes "
                       "at 10 % override (4.2 MPa above P_crack, 46.2 MPa), below the 60 MPa "
                       "transducer range"),
}  # fmt: skip
# preset -> its own entries on top of _BASE (e_motor1, e_motor2: the paper's Section 6.3.2
# motors, on the paper's model)
_PRESET: dict[str, dict[str, tuple[float | bool | str, str, str]]] = {
    "paper": _PAPER, "bench": _BENCH, "e_motor1": _PAPER, "e_motor2": _PAPER,
}  # fmt: skip

# per-preset overrides: the calibrated values, generated by `python -m ifmdh_tf.paper.calibrate`
# (ifmdh_tf.paper.calibrate.calibrate(); 'paper' is the bench, E-motor1).  tests/test_calibrate.py
# re-runs the fit and checks these numbers and the Section 6.3.2 targets.
_OVERRIDES: dict[str, dict[str, tuple[float, str, str]]] = {
    'paper': {
        'drive.i_d': (0.8054564862178708, 'calibrated', (
            'shared by both motors; fitted by ifmdh_tf.paper.calibrate to the Section 6.3.2 '
            'output drop against ideal at 27.74 Hz - e_motor1 0 N·m: 48 rpm target, 48.52 '
            'computed (+0.52); e_motor1 200 N·m: 262 rpm target, 261.97 computed (-0.03); '
            'e_motor2 0 N·m: 48 rpm target, 47.48 computed (-0.52); e_motor2 200 N·m: 243 '
            'rpm target, 243.03 computed (+0.03)'
        )),
        'motor.R_r': (0.3481009954229422, 'calibrated', (
            'fitted by ifmdh_tf.paper.calibrate to the Section 6.3.2 output drop against ideal '
            'at 27.74 Hz - e_motor1 0 N·m: 48 rpm target, 48.52 computed (+0.52); '
            'e_motor1 200 N·m: 262 rpm target, 261.97 computed (-0.03)'
        )),
    },
    'bench': {
        'drive.i_d': (0.8054564862178708, 'calibrated', (
            'shared by both motors; fitted by ifmdh_tf.paper.calibrate to the Section 6.3.2 '
            'output drop against ideal at 27.74 Hz - e_motor1 0 N·m: 48 rpm target, 48.52 '
            'computed (+0.52); e_motor1 200 N·m: 262 rpm target, 261.97 computed (-0.03); '
            'e_motor2 0 N·m: 48 rpm target, 47.48 computed (-0.52); e_motor2 200 N·m: 243 '
            'rpm target, 243.03 computed (+0.03)'
        )),
        'motor.R_r': (0.3481009954229422, 'calibrated', (
            'fitted by ifmdh_tf.paper.calibrate to the Section 6.3.2 output drop against ideal '
            'at 27.74 Hz - e_motor1 0 N·m: 48 rpm target, 48.52 computed (+0.52); '
            'e_motor1 200 N·m: 262 rpm target, 261.97 computed (-0.03)'
        )),
    },
    'e_motor1': {
        'drive.i_d': (0.8054564862178708, 'calibrated', (
            'shared by both motors; fitted by ifmdh_tf.paper.calibrate to the Section 6.3.2 '
            'output drop against ideal at 27.74 Hz - e_motor1 0 N·m: 48 rpm target, 48.52 '
            'computed (+0.52); e_motor1 200 N·m: 262 rpm target, 261.97 computed (-0.03); '
            'e_motor2 0 N·m: 48 rpm target, 47.48 computed (-0.52); e_motor2 200 N·m: 243 '
            'rpm target, 243.03 computed (+0.03)'
        )),
        'motor.R_r': (0.3481009954229422, 'calibrated', (
            'fitted by ifmdh_tf.paper.calibrate to the Section 6.3.2 output drop against ideal '
            'at 27.74 Hz - e_motor1 0 N·m: 48 rpm target, 48.52 computed (+0.52); '
            'e_motor1 200 N·m: 262 rpm target, 261.97 computed (-0.03)'
        )),
    },
    'e_motor2': {
        'drive.i_d': (0.8054564862178708, 'calibrated', (
            'shared by both motors; fitted by ifmdh_tf.paper.calibrate to the Section 6.3.2 '
            'output drop against ideal at 27.74 Hz - e_motor1 0 N·m: 48 rpm target, 48.52 '
            'computed (+0.52); e_motor1 200 N·m: 262 rpm target, 261.97 computed (-0.03); '
            'e_motor2 0 N·m: 48 rpm target, 47.48 computed (-0.52); e_motor2 200 N·m: 243 '
            'rpm target, 243.03 computed (+0.03)'
        )),
        'motor.R_r': (0.2744417370700583, 'calibrated', (
            'fitted by ifmdh_tf.paper.calibrate to the Section 6.3.2 output drop against ideal '
            'at 27.74 Hz - e_motor2 0 N·m: 48 rpm target, 47.48 computed (-0.52); '
            'e_motor2 200 N·m: 243 rpm target, 243.03 computed (+0.03)'
        )),
    },
}  # fmt: skip


def _entries(name: str) -> dict[str, tuple[float | bool | str, str, str]]:
    if name not in NAMES:
        from ..errors import ParameterError

        raise ParameterError(f"unknown preset '{name}'; presets: {', '.join(NAMES)}")
    out = dict(_BASE)
    out.update(_PRESET[name])
    out.update(_OVERRIDES[name])
    return out


def _nested(entries) -> dict:
    nested: dict = {}
    for key, (value, _s, _n) in entries.items():
        sec, k = key.split(".")
        nested.setdefault(sec, {})[k] = value
    return nested


def base(name: str = "paper") -> Params:
    """The preset ``name`` from its base values only, before calibration (``_OVERRIDES``).

    Examples
    --------
    >>> from ifmdh_tf import presets
    >>> presets.base("e_motor2").motor.R_r == presets.base("e_motor1").motor.R_r
    True
    """
    _entries(name)  # validates the name
    return Params.from_dict(_nested({**_BASE, **_PRESET[name]}), name=name)


def base_source(key: str) -> str:
    """Where the base value of ``key`` comes from (``table1``/``table2``/``table3``/``assumed``).

    Parameters
    ----------
    key : str
        Dotted parameter key, e.g. ``"pump.D_p"``.

    Returns
    -------
    str
        The source tag of the base value (before calibration: a calibrated key such as
        ``motor.R_r`` reports ``assumed``, its start value).

    Raises
    ------
    ParameterError
        For a key that has no base value.

    Examples
    --------
    >>> from ifmdh_tf import presets
    >>> presets.base_source("pump.D_p"), presets.base_source("motor.R_r")
    ('table2', 'assumed')
    >>> presets.provenance("paper")["motor.R_r"]["source"]     # after calibration
    'calibrated'
    """
    if key not in _BASE:
        from ..errors import ParameterError

        raise ParameterError(f"unknown key '{key}'")
    return _BASE[key][1]


def get(name: str) -> Params:
    """The preset ``name`` as a validated :class:`~ifmdh_tf.parameters.params.Params`.

    Parameters
    ----------
    name : {"paper", "bench", "e_motor1", "e_motor2"}
        Preset name (:data:`NAMES`).

    Returns
    -------
    Params
        Base values with the calibrated overrides applied; ``.name`` is ``name``.

    Raises
    ------
    ParameterError
        For an unknown name.

    Examples
    --------
    >>> from ifmdh_tf import presets
    >>> p = presets.get("e_motor2")
    >>> p.name, round(p.motor.R_r, 4)                    # calibrated rotor resistance [ohm]
    ('e_motor2', 0.2744)
    >>> presets.get("e_motor3")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ifmdh_tf.errors.ParameterError: unknown preset 'e_motor3'; presets: paper, bench, e_motor1, ...
    """
    return Params.from_dict(nested(name), name=name)


def nested(name: str) -> dict:
    """The preset ``name`` as the nested tables of a parameter file (before validation).

    Parameters
    ----------
    name : {"paper", "bench", "e_motor1", "e_motor2"}
        Preset name (:data:`NAMES`).

    Returns
    -------
    dict
        Section -> key -> value (SI units), calibrated overrides applied: what
        :meth:`~ifmdh_tf.parameters.params.Params.from_dict` builds :func:`get` from.

    Raises
    ------
    ParameterError
        For an unknown name.

    Examples
    --------
    >>> from ifmdh_tf import presets
    >>> presets.nested("bench")["inverter"]["ramp"]                     # Hz/s
    50.0
    >>> presets.nested("e_motor2")["motor"]["R_r"] == presets.e_motor2().motor.R_r
    True
    """
    return _nested(_entries(name))


def paper() -> Params:
    """The paper's model of its bench (E-motor1), as published.

    Returns
    -------
    Params
        The ``paper`` preset: Tables 1-3 plus the calibrated ``drive.i_d`` and ``motor.R_r``;
        no field weakening, the signed load law, no relief valve, a 0-70 Hz inverter.

    Examples
    --------
    >>> from ifmdh_tf import presets
    >>> p = presets.paper()
    >>> p.motor.pole_pairs, round(p.motor.U_rated, 1), round(p.drive.i_d, 4)   # -, V, -
    (2, 230.9, 0.8055)
    >>> round(p.hydraulic_motor.D_m * 2 * 3.141592653589793 * 1e6, 6)         # mL/rev
    49.0
    >>> p.motor.field_weakening, p.load.law, p.inverter.f_max, p.relief_valve  # -, -, Hz, -
    (False, 'signed', 70.0, None)
    """
    return get("paper")


def bench() -> Params:
    """The paper's bench with what its hardware adds to the paper's model.

    Returns
    -------
    Params
        :func:`paper` with field weakening above f_rated, the passive load law (a brake), a
        line relief valve, an inverter with a 50 Hz/s ramp and damped couplings.

    Examples
    --------
    >>> from ifmdh_tf import presets
    >>> b = presets.bench()
    >>> b.motor.field_weakening, b.load.law, b.inverter.ramp           # -, -, Hz/s
    (True, 'passive', 50.0)
    >>> round(b.relief_valve.P_crack / 1e6, 1)                         # MPa
    42.0
    >>> b.replace({"motor.field_weakening": False, "load.law": "signed", "relief_valve": None,
    ...            "inverter.ramp": 0.0, "coupling_pump.C_p": 0.0,
    ...            "coupling_load.C_m": 0.0}) == presets.paper()
    True
    """
    return get("bench")


def e_motor1() -> Params:
    """Section 6.3.2, E-motor1 (the softer motor).

    Returns
    -------
    Params
        The bench motor: the same values as :func:`paper`, named ``e_motor1``.

    Examples
    --------
    >>> from ifmdh_tf import presets
    >>> p = presets.e_motor1()
    >>> p == presets.paper(), p.name                 # equality ignores the name
    (True, 'e_motor1')
    >>> round(p.motor.R_r, 4)                        # ohm
    0.3481
    """
    return get("e_motor1")


def e_motor2() -> Params:
    """Section 6.3.2, E-motor2 (same breakdown torque, smaller slip).

    Returns
    -------
    Params
        E-motor1 with a lower rotor resistance ``motor.R_r`` (Eq. (1)'s breakdown
        torque does not depend on it; the breakdown slip is proportional to it).

    Examples
    --------
    >>> from ifmdh_tf import presets
    >>> from ifmdh_tf.physics import motor
    >>> from ifmdh_tf.numeric import motor_curves
    >>> s1, t1 = motor_curves.breakdown(presets.e_motor1(), 27.74)     # slip [-], torque [N·m]
    >>> s2, t2 = motor_curves.breakdown(presets.e_motor2(), 27.74)
    >>> round(float(t1), 1), round(float(t2), 1)                # the same maximum torque
    (564.0, 564.0)
    >>> bool(s2 < s1)                                           # reached at a smaller slip
    True
    """
    return get("e_motor2")


def provenance(name: str = "paper") -> dict[str, dict]:
    """Where every value of a preset comes from: key -> {value, unit, source, note}.

    Parameters
    ----------
    name : {"paper", "bench", "e_motor1", "e_motor2"}
        Preset name.

    Returns
    -------
    dict
        Dotted key -> ``{"value": SI value, "unit": str, "source": "table1" | "table2" |
        "table3" | "paper" | "assumed" | "calibrated", "note": str}``.

    Examples
    --------
    >>> from ifmdh_tf import presets
    >>> e = presets.provenance("paper")["pump.D_p"]
    >>> e["unit"], e["source"], e["note"], round(e["value"] * 2 * 3.141592653589793 * 1e6, 6)
    ('m³/rad', 'table2', '55 mL/rev', 55.0)
    """
    from .params import field_info

    return {
        k: {"value": v, "unit": field_info(k)["unit"], "source": s, "note": n}
        for k, (v, s, n) in _entries(name).items()
    }


def table(name: str = "paper"):
    """:func:`provenance` as a pandas DataFrame indexed by key.

    Parameters
    ----------
    name : {"paper", "bench", "e_motor1", "e_motor2"}
        Preset name.

    Returns
    -------
    pandas.DataFrame
        Columns ``value``, ``unit``, ``source``, ``note``; one row per parameter key.

    Examples
    --------
    >>> from ifmdh_tf import presets
    >>> t = presets.table("e_motor2")
    >>> list(t.columns)
    ['value', 'unit', 'source', 'note']
    >>> sorted(t.index[t["source"] == "calibrated"])      # the fitted keys
    ['drive.i_d', 'motor.R_r']
    """
    import pandas as pd

    return pd.DataFrame.from_dict(provenance(name), orient="index")
