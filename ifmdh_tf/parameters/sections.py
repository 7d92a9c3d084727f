"""The sections of a parameter set: one frozen, validated dataclass per part of the drive.

Every field carries its unit, description and rule in the dataclass metadata;
construction checks every rule and raises :class:`~ifmdh_tf.errors.ParameterError`
naming the parameter, the value and the rule.  ``SECTIONS`` maps each TOML
section to its dataclass; :class:`CorrectionMap` is the tabulated flow correction a
pump or motor section may carry.  The whole set is :class:`ifmdh_tf.parameters.params.Params`.

Examples
--------
>>> from ifmdh_tf.parameters.sections import ReducerParams
>>> ReducerParams(ratio=2.0, efficiency=0.96).ratio
2.0
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..physics.effects import check_rule
from ..physics.names import SWITCHES

__all__ = [
    "MotorParams",
    "DriveParams",
    "CouplingParams",
    "PumpParams",
    "LineParams",
    "HydraulicMotorParams",
    "ReducerParams",
    "LoadParams",
    "CorrectionMap",
    "SECTIONS",
    "OPTIONAL_SECTIONS",
    "OPTIONAL_TABLES",
    "InverterParams",
    "ReliefValveParams",
    "LimitsParams",
    "SensorsParams",
    "section_keys",
]

_MISSING = dataclasses.MISSING


def _p(unit: str, doc: str, rule: str = "finite", default: Any = _MISSING):
    """A parameter field: unit, description and validation rule in the metadata."""
    return field(default=default, metadata={"unit": unit, "doc": doc, "rule": rule})


def _validate_fields(obj, section: str) -> None:
    for f in fields(obj):
        rule = f.metadata.get("rule")
        if rule is None:
            continue
        value = getattr(obj, f.name)
        if isinstance(value, np.generic):  # plain numbers in messages, not np.float64(...)
            value = value.item()
        key = f"{section}.{getattr(obj, '_keys', {}).get(f.name, f.name)}"
        if rule == "switch":  # a model switch: one of its settings, kept as given
            allowed: tuple = tuple(SWITCHES[key])
            if not any(type(value) is type(a) and value == a for a in allowed):
                shown = ", ".join(_toml(a) for a in allowed)
                raise ParameterError(
                    f"parameter '{key}' = {_toml(value)} must be one of {shown} "
                    f"({f.metadata['doc']})"
                )
            continue
        if rule == "positive_int":
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ParameterError(f"parameter '{key}' = {value!r} must be a positive integer")
            if not (math.isfinite(value) and value == int(value) and value >= 1):
                raise ParameterError(f"parameter '{key}' = {value!r} must be a positive integer")
            object.__setattr__(obj, f.name, int(value))
            continue
        why = check_rule(rule, value)
        if why:
            raise ParameterError(
                f"parameter '{key}' = {value!r} {why} ({f.metadata['doc']}, {f.metadata['unit']})"
            )
        object.__setattr__(obj, f.name, float(value))


def _toml(value) -> str:
    """``value`` as a TOML file spells it (true/false, "text", numbers)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    return repr(value)


class _Section:
    """Mixin: validation on construction."""

    _section = ""

    def __post_init__(self):
        _validate_fields(self, self._section)
        self._check()

    def _check(self) -> None:  # cross-field rules
        pass


@dataclass(frozen=True, kw_only=True)
class MotorParams(_Section):
    """Induction motor under V/f control, Eq. (1).

    Examples
    --------
    >>> import ifmdh_tf
    >>> p = ifmdh_tf.presets.paper()
    >>> p.motor.pole_pairs
    2
    """

    _section = "motor"
    phases: int = _p("-", "number of stator phases m", "positive_int")
    pole_pairs: int = _p("-", "number of pole pairs n_p", "positive_int")
    R_s: float = _p("ohm", "stator resistance (per phase)", "nonnegative")
    R_r: float = _p("ohm", "rotor resistance referred to the stator", "positive")
    X_ls: float = _p("ohm", "stator leakage reactance at f_rated", "nonnegative")
    X_lr: float = _p("ohm", "rotor leakage reactance at f_rated", "nonnegative")
    U_rated: float = _p("V", "rated phase voltage", "positive")
    f_rated: float = _p("Hz", "rated supply frequency", "positive")
    U_boost: float = _p("V", "low-frequency voltage boost of the V/f law", "nonnegative", 0.0)
    J_e: float = _p("kg·m²", "rotor inertia of the e-motor", "positive")
    B_e: float = _p("N·m·s/rad", "viscous damping of the e-motor", "nonnegative")
    field_weakening: bool = _p(
        "-", "V/f voltage held at U_rated above f_rated (true or false; false: the paper's "
        "model, U_s keeps rising with f_s)", "switch", True,
    )  # fmt: skip

    def _check(self):
        if not self.U_boost < self.U_rated:
            raise ParameterError(
                f"parameter 'motor.U_boost' = {self.U_boost!r} must be below "
                f"motor.U_rated = {self.U_rated!r}"
            )


@dataclass(frozen=True, kw_only=True)
class DriveParams(_Section):
    """Combiner box between e-motor and pump coupling.

    Examples
    --------
    >>> import ifmdh_tf
    >>> p = ifmdh_tf.presets.paper()
    >>> p.drive.i_d > 0
    True
    """

    _section = "drive"
    i_d: float = _p("-", "combiner-box ratio (pump-side speed / e-motor speed)", "positive", 1.0)


@dataclass(frozen=True, kw_only=True)
class CouplingParams(_Section):
    """An elastic coupling (torsional spring).

    Examples
    --------
    >>> import ifmdh_tf
    >>> p = ifmdh_tf.presets.paper()
    >>> p.coupling_pump.K, p.coupling_pump.C        # stiffness, damping (0: a pure spring)
    (1400.0, 0.0)
    """

    _section = "coupling"
    K: float = _p("N·m/rad", "torsional stiffness", "positive")
    C: float = _p("N·m·s/rad", "viscous damping of the coupling (it transmits K·θ + C·θ̇)",
                  "nonnegative", 0.0)  # fmt: skip


class CorrectionMap:
    """Flow-correction table over (speed, pressure): bilinear, clamped at the edges.

    Parameters
    ----------
    speeds : array_like, shape (n,)
        Strictly increasing speeds [rad/s].
    pressures : array_like, shape (m,)
        Strictly increasing pressures [Pa].
    values : array_like, shape (n, m)
        Correction flow [m³/s]; ``values[i][j]`` belongs to ``speeds[i]``, ``pressures[j]``.
        Positive values are flow lost (as every ``C_*`` of the model).

    Examples
    --------
    >>> m = CorrectionMap([0.0, 100.0], [0.0, 2e7], [[0.0, 1e-6], [1e-6, 2e-6]])
    >>> float(m(50.0, 1e7))
    1e-06
    """

    __slots__ = ("speeds", "pressures", "values")

    def __init__(self, speeds, pressures, values, *, where: str = "correction"):
        try:
            sp = np.array(speeds, dtype=float, ndmin=1)
            pr = np.array(pressures, dtype=float, ndmin=1)
            va = np.array(values, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"'{where}' must hold numbers ({exc})") from None
        for name, ax in (("speeds", sp), ("pressures", pr)):
            if ax.ndim != 1 or ax.size < 1:
                raise ParameterError(f"'{where}.{name}' must be a non-empty list")
            if not np.all(np.isfinite(ax)):
                raise ParameterError(f"'{where}.{name}' must be finite")
            if ax.size > 1 and not np.all(np.diff(ax) > 0):
                raise ParameterError(f"'{where}.{name}' must be strictly increasing")
        if va.shape != (sp.size, pr.size):
            raise ParameterError(
                f"'{where}.values' has shape {va.shape}; expected "
                f"(len(speeds), len(pressures)) = ({sp.size}, {pr.size})"
            )
        if not np.all(np.isfinite(va)):
            raise ParameterError(f"'{where}.values' must be finite")
        for a in (sp, pr, va):
            a.setflags(write=False)
        self.speeds, self.pressures, self.values = sp, pr, va

    def __eq__(self, other):
        if not isinstance(other, CorrectionMap):
            return NotImplemented
        return (
            np.array_equal(self.speeds, other.speeds)
            and np.array_equal(self.pressures, other.pressures)
            and np.array_equal(self.values, other.values)
        )

    def __hash__(self):
        return hash((self.speeds.tobytes(), self.pressures.tobytes(), self.values.tobytes()))

    def __repr__(self):
        return (
            f"CorrectionMap({self.speeds.size}x{self.pressures.size}, "
            f"speeds {self.speeds[0]:.4g}..{self.speeds[-1]:.4g} rad/s, "
            f"pressures {self.pressures[0]:.4g}..{self.pressures[-1]:.4g} Pa)"
        )

    def to_dict(self) -> dict:
        return {
            "speeds": self.speeds.tolist(),
            "pressures": self.pressures.tolist(),
            "values": self.values.tolist(),
        }

    def __call__(self, speed, pressure):
        """Correction flow [m³/s] at ``speed`` [rad/s] and ``pressure`` [Pa] (vectorised)."""
        from ..physics.correction import evaluate

        return evaluate(self, speed, pressure)


@dataclass(frozen=True, kw_only=True)
class PumpParams(_Section):
    """Axial piston pump, Eqs. (3) and (6).

    Examples
    --------
    >>> import ifmdh_tf
    >>> p = ifmdh_tf.presets.paper()
    >>> round(p.pump.D_p * 2 * 3.141592653589793 * 1e6, 3)
    55.0
    """

    _section = "pump"
    D_p: float = _p("m³/rad", "pump displacement per radian", "positive")
    J_p: float = _p("kg·m²", "pump moment of inertia", "positive")
    B_p: float = _p("N·m·s/rad", "pump viscous damping", "nonnegative")
    C_wp: float = _p("m³/rad", "speed-related flow loss (positive = lost)")
    C_pp: float = _p("m³/(s·Pa)", "pressure-related flow loss (positive = lost)")
    z_p: int = _p("-", "number of pistons", "positive_int")
    V_dead: float = _p("m³", "dead volume per piston (compression loss)", "nonnegative")
    E_oil: float = _p("Pa", "bulk modulus of the oil in the piston chambers", "positive")
    P_0: float = _p("Pa", "pressure at which the compression loss vanishes (suction side)")
    correction: CorrectionMap | None = field(
        default=None, metadata={"unit": "m³/s", "doc": "flow-correction map C_p(ω_p, P)"}
    )

    def _check(self):
        if not self.D_p - self.C_wp > 0:
            raise ParameterError(
                f"parameter 'pump.C_wp' = {self.C_wp!r} leaves no effective displacement "
                f"(D_p - C_wp must be > 0, D_p = {self.D_p!r})"
            )


@dataclass(frozen=True, kw_only=True)
class LineParams(_Section):
    """Pressure line between pump and hydraulic motor, Eq. (8).

    Examples
    --------
    >>> import ifmdh_tf
    >>> p = ifmdh_tf.presets.paper()
    >>> p.line.G2 == p.line.V / p.line.E_eff
    True
    """

    _section = "line"
    V: float = _p("m³", "oil volume of the line", "positive")
    E_eff: float = _p("Pa", "effective bulk modulus of oil and hose", "positive")

    @property
    def G2(self) -> float:
        """Line capacitance G2 = V/E_eff [m³/Pa]."""
        return self.V / self.E_eff


@dataclass(frozen=True, kw_only=True)
class HydraulicMotorParams(_Section):
    """Hydraulic motor, Eqs. (4) and (7).

    Examples
    --------
    >>> import ifmdh_tf
    >>> p = ifmdh_tf.presets.paper()
    >>> round(p.hydraulic_motor.D_m * 2 * 3.141592653589793 * 1e6, 3)
    49.0
    """

    _section = "hydraulic_motor"
    D_m: float = _p("m³/rad", "motor displacement per radian", "positive")
    J_m: float = _p("kg·m²", "motor moment of inertia", "positive")
    B_m: float = _p("N·m·s/rad", "motor viscous damping", "nonnegative")
    C_wm: float = _p("m³/rad", "speed-related flow loss (positive = lost)")
    C_pm: float = _p("m³/(s·Pa)", "pressure-related flow loss (positive = lost)")
    correction: CorrectionMap | None = field(
        default=None, metadata={"unit": "m³/s", "doc": "flow-correction map C_m(ω_m, P)"}
    )

    def _check(self):
        if not self.D_m + self.C_wm > 0:
            raise ParameterError(
                f"parameter 'hydraulic_motor.C_wm' = {self.C_wm!r} makes D_m + C_wm <= 0 "
                f"(D_m = {self.D_m!r})"
            )


@dataclass(frozen=True, kw_only=True)
class ReducerParams(_Section):
    """Output reducer between hydraulic motor and load coupling.

    Examples
    --------
    >>> import ifmdh_tf
    >>> p = ifmdh_tf.presets.paper()
    >>> p.reducer.ratio, p.reducer.efficiency
    (1.0, 1.0)
    """

    _section = "reducer"
    ratio: float = _p("-", "reduction ratio r (output speed = ω_m/r)", "ratio", 1.0)
    efficiency: float = _p("-", "mechanical efficiency η", "efficiency", 1.0)


@dataclass(frozen=True, kw_only=True)
class LoadParams(_Section):
    """Load, Eq. (5), and its law: what the input T_l does to the load shaft.

    ``law = "signed"`` (the paper): the load torque is T_l, which drives the shaft
    backwards when it exceeds what the hydraulic motor delivers.  ``law = "passive"``: a
    brake, T_l·tanh(ω_T/ω_s), which stalls the shaft instead of reversing it (the bench's
    gear pump behind a relief valve); ``omega_s`` sets how sharply it engages around
    standstill.  See :func:`ifmdh_tf.physics.load.load_torque`.

    Examples
    --------
    >>> import ifmdh_tf
    >>> p = ifmdh_tf.presets.paper()
    >>> p.load.J_T > 0, p.load.law, ifmdh_tf.presets.get("bench").load.law
    (True, 'signed', 'passive')
    """

    _section = "load"
    J_T: float = _p("kg·m²", "load moment of inertia", "positive")
    B_T: float = _p("N·m·s/rad", "load viscous damping", "nonnegative")
    law: str = _p("-", 'load law: "signed" (T_l, the paper) or "passive" (a brake, '
                  "T_l·tanh(ω_T/ω_s))", "switch", "signed")  # fmt: skip
    omega_s: float = _p("rad/s", "speed scale of the passive load law around standstill",
                        "positive", 0.5)  # fmt: skip


@dataclass(frozen=True, kw_only=True)
class InverterParams(_Section):
    """Limits of the frequency inverter: clamp and rate limit of the commanded f_s.

    The drive clamps the commanded supply frequency to ``[f_min, f_max]`` and limits
    its rate of change to ``ramp`` (0 = unlimited); see :mod:`ifmdh_tf.closed_loop.inverter`.
    An absent ``[inverter]`` section means no limits.

    Examples
    --------
    >>> import ifmdh_tf
    >>> p = ifmdh_tf.presets.paper().replace({"inverter.f_max": 60.0, "inverter.ramp": 50.0})
    >>> p.inverter.f_min, p.inverter.f_max, p.inverter.ramp
    (0.0, 60.0, 50.0)
    """

    _section = "inverter"
    f_min: float = _p("Hz", "lowest supply frequency the inverter outputs", "finite", 0.0)
    f_max: float = _p("Hz", "highest supply frequency the inverter outputs", "finite")
    ramp: float = _p("Hz/s", "rate limit of the supply frequency (0 = unlimited)",
                     "nonnegative", 0.0)  # fmt: skip

    def _check(self):
        if not self.f_min < self.f_max:
            raise ParameterError(
                f"parameter 'inverter.f_min' = {self.f_min!r} must be below "
                f"'inverter.f_max' = {self.f_max!r}"
            )


@dataclass(frozen=True, kw_only=True)
class ReliefValveParams(_Section):
    """Pressure-relief valve on the line: Q_r = K·max(P − P_crack, 0) leaves the line.

    The equation lives in the symbolic model (:func:`ifmdh_tf.physics.line.relief_flow`); a
    parameter set without this table has no relief valve (K = 0).

    Examples
    --------
    >>> import ifmdh_tf
    >>> rv = ifmdh_tf.presets.bench().relief_valve      # the paper's model has none
    >>> round(rv.P_crack / 1e6, 1)          # cracking pressure [MPa]
    42.0
    """

    _section = "relief_valve"
    P_crack: float = _p("Pa", "cracking pressure of the relief valve", "positive")
    K: float = _p("m³/(s·Pa)", "flow gradient of the open valve (flow per pressure above P_crack)",
                  "positive")  # fmt: skip


@dataclass(frozen=True, kw_only=True)
class LimitsParams(_Section):
    """Operating envelope, checked and reported, never enforced (units as in the file).

    A limit left out (None) is not checked.

    Examples
    --------
    >>> import ifmdh_tf
    >>> lim = ifmdh_tf.presets.paper().limits
    >>> lim.n_p_max, lim.q_max                # rpm, L/min
    (3300.0, 150.0)
    """

    _section = "limits"
    P_max: float | None = field(
        default=None, metadata={"unit": "Pa", "doc": "rated system pressure"}
    )
    n_p_max: float | None = field(
        default=None, metadata={"unit": "rpm", "doc": "maximum pump speed"}
    )
    n_m_max: float | None = field(
        default=None, metadata={"unit": "rpm", "doc": "maximum hydraulic-motor speed"}
    )
    q_max: float | None = field(
        default=None, metadata={"unit": "L/min", "doc": "range of the flow sensors"}
    )
    P_sensor_max: float | None = field(
        default=None, metadata={"unit": "Pa", "doc": "range of the pressure transducer"}
    )

    def _check(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if value is None:
                continue
            why = check_rule("positive", value)
            if why:
                raise ParameterError(
                    f"parameter 'limits.{f.name}' = {value!r} {why} "
                    f"({f.metadata['doc']}, {f.metadata['unit']})"
                )
            object.__setattr__(self, f.name, float(value))


@dataclass(frozen=True, kw_only=True)
class SensorsParams(_Section):
    """The sensors' resolution: ``quantum.CHANNEL`` in the channel's file unit.

    Each channel's reading (after any ``sensor_offset``/``sensor_gain``) is rounded to
    the nearest multiple of its quantum, in the records and in what a controller sees;
    a channel without a quantum reads exactly.

    Examples
    --------
    >>> from ifmdh_tf.parameters.sections import SensorsParams
    >>> SensorsParams(quantum={"n_T_rpm": 2.0}).quantum
    {'n_T_rpm': 2.0}
    >>> SensorsParams(quantum={"n_T": 2.0})
    Traceback (most recent call last):
    ...
    ifmdh_tf.errors.ParameterError: unknown key 'sensors.quantum.n_T'; channels: n_e_rpm, \
n_p_rpm, n_m_rpm, n_T_rpm, p_MPa, q_p_Lmin, q_m_Lmin, T_e_Nm, T_sh_Nm
    """

    _section = "sensors"
    quantum: dict = field(
        default_factory=dict,
        metadata={"unit": "channel unit", "doc": "resolution of each channel's reading"},
    )

    def _check(self):
        from ..physics.names import CHANNELS

        if not isinstance(self.quantum, dict):
            raise ParameterError("'[sensors] quantum' must be a table of CHANNEL = resolution")
        clean = {}
        for ch, q in self.quantum.items():
            if ch not in CHANNELS:
                raise ParameterError(
                    f"unknown key 'sensors.quantum.{ch}'; channels: {', '.join(CHANNELS)}"
                )
            if isinstance(q, np.generic):
                q = q.item()
            why = check_rule("positive", q)
            if why:
                raise ParameterError(
                    f"parameter 'sensors.quantum.{ch}' = {q!r} {why} (resolution of the "
                    "reading, in the channel's unit)"
                )
            clean[ch] = float(q)
        object.__setattr__(self, "quantum", {ch: clean[ch] for ch in CHANNELS if ch in clean})

    def __hash__(self):
        return hash(tuple(self.quantum.items()))

    def round(self, channel: str, value):
        """``value`` (channel unit) rounded to the channel's quantum (unchanged without one).

        Examples
        --------
        >>> from ifmdh_tf.parameters.sections import SensorsParams
        >>> float(SensorsParams(quantum={"p_MPa": 0.5}).round("p_MPa", 1.3))
        1.5
        """
        q = self.quantum.get(channel)
        if q is None:
            return value
        return q * np.floor(np.asarray(value, float) / q + 0.5)


class _PumpCoupling(CouplingParams):
    _section = "coupling_pump"
    _keys = {"K": "K_p", "C": "C_p"}


class _LoadCoupling(CouplingParams):
    _section = "coupling_load"
    _keys = {"K": "K_m", "C": "C_m"}


# TOML section -> (dataclass, {toml key: field name})
SECTIONS: dict[str, tuple[type, dict[str, str]]] = {
    "motor": (MotorParams, {}),
    "drive": (DriveParams, {}),
    "coupling_pump": (_PumpCoupling, {"K_p": "K", "C_p": "C"}),
    "pump": (PumpParams, {}),
    "line": (LineParams, {}),
    "hydraulic_motor": (HydraulicMotorParams, {}),
    "reducer": (ReducerParams, {}),
    "coupling_load": (_LoadCoupling, {"K_m": "K", "C_m": "C"}),
    "load": (LoadParams, {}),
}
#: sections a parameter file may leave out (their defaults apply)
OPTIONAL_SECTIONS = {"drive", "reducer"}
#: optional tables absent unless given (None on the Params)
OPTIONAL_TABLES: dict[str, type] = {
    "inverter": InverterParams,
    "relief_valve": ReliefValveParams,
    "limits": LimitsParams,
    "sensors": SensorsParams,
}


def section_keys(section: str) -> dict[str, dataclasses.Field]:
    """TOML key -> dataclass field of ``section`` (the correction map excluded)."""
    cls, rename = SECTIONS[section]
    inv = {v: k for k, v in rename.items()}
    return {inv.get(f.name, f.name): f for f in fields(cls) if f.name != "correction"}
