"""Validated, immutable parameter sets in SI units (MODEL.md §4).

A :class:`Params` is a frozen tree of section dataclasses (``motor``, ``drive``,
``coupling_pump``, ``pump``, ``line``, ``hydraulic_motor``, ``reducer``,
``coupling_load``, ``load``) plus the active effects.  Every field carries its
unit and its rule in the dataclass metadata; construction checks every rule
and raises :class:`~ifmdh_tf.errors.ParameterError` naming the parameter, the
value and the rule.

Files are TOML and are parsed with :mod:`tomllib` (never executed).

Examples
--------
>>> import ifmdh_tf
>>> p = ifmdh_tf.presets.paper()
>>> p.pump.D_p > 0
True
>>> q = p.replace({"reducer.ratio": 2.0, "reducer.efficiency": 0.96})
>>> q.reducer.ratio, p.reducer.ratio
(2.0, 1.0)
>>> q.to_dict()["reducer.ratio"]
2.0
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from .effects import CATALOGUE, Effect, check_rule
from .errors import ParameterError

__all__ = [
    "Params",
    "MotorParams",
    "DriveParams",
    "CouplingParams",
    "PumpParams",
    "LineParams",
    "HydraulicMotorParams",
    "ReducerParams",
    "LoadParams",
    "InverterParams",
    "CorrectionMap",
    "load_params",
    "save_params",
    "SECTIONS",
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
        key = f"{section}.{getattr(obj, '_keys', {}).get(f.name, f.name)}"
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
    >>> p.coupling_pump.K
    1400.0
    """

    _section = "coupling"
    K: float = _p("N·m/rad", "torsional stiffness", "positive")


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
        from .correction import evaluate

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
    """Load, Eq. (5).

    Examples
    --------
    >>> import ifmdh_tf
    >>> p = ifmdh_tf.presets.paper()
    >>> p.load.J_T > 0
    True
    """

    _section = "load"
    J_T: float = _p("kg·m²", "load moment of inertia", "positive")
    B_T: float = _p("N·m·s/rad", "load viscous damping", "nonnegative")


@dataclass(frozen=True, kw_only=True)
class InverterParams(_Section):
    """Limits of the frequency inverter: clamp and rate limit of the commanded f_s.

    The drive clamps the commanded supply frequency to ``[f_min, f_max]`` and limits
    its rate of change to ``ramp`` (0 = unlimited); see :mod:`ifmdh_tf.inverter`.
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


class _PumpCoupling(CouplingParams):
    _section = "coupling_pump"
    _keys = {"K": "K_p"}


class _LoadCoupling(CouplingParams):
    _section = "coupling_load"
    _keys = {"K": "K_m"}


# TOML section -> (dataclass, {toml key: field name})
SECTIONS: dict[str, tuple[type, dict[str, str]]] = {
    "motor": (MotorParams, {}),
    "drive": (DriveParams, {}),
    "coupling_pump": (_PumpCoupling, {"K_p": "K"}),
    "pump": (PumpParams, {}),
    "line": (LineParams, {}),
    "hydraulic_motor": (HydraulicMotorParams, {}),
    "reducer": (ReducerParams, {}),
    "coupling_load": (_LoadCoupling, {"K_m": "K"}),
    "load": (LoadParams, {}),
}
_OPTIONAL_SECTIONS = {"drive", "reducer"}


def _section_keys(section: str) -> dict[str, dataclasses.Field]:
    cls, rename = SECTIONS[section]
    inv = {v: k for k, v in rename.items()}
    return {inv.get(f.name, f.name): f for f in fields(cls) if f.name != "correction"}


@dataclass(frozen=True, kw_only=True)
class Params:
    """A complete, validated parameter set of the IFMDH system (SI units).

    Build one with :func:`load_params`, a preset (:mod:`ifmdh_tf.presets`) or
    :meth:`Params.from_dict`; derive variants with :meth:`replace`.

    Examples
    --------
    >>> import ifmdh_tf
    >>> p = ifmdh_tf.presets.paper()
    >>> p.hydraulic_motor.D_m > 0, p.reducer.ratio
    (True, 1.0)
    >>> p.with_effect("turbulent_leakage", k=1e-9).effect_names
    ('turbulent_leakage',)
    """

    motor: MotorParams
    drive: DriveParams = field(default_factory=DriveParams)
    coupling_pump: CouplingParams
    pump: PumpParams
    line: LineParams
    hydraulic_motor: HydraulicMotorParams
    reducer: ReducerParams = field(default_factory=ReducerParams)
    coupling_load: CouplingParams
    load: LoadParams
    inverter: InverterParams | None = None
    effects: tuple[Effect, ...] = ()
    name: str = field(default="custom", compare=False)

    def __post_init__(self):
        total = self.pump.C_pp + self.hydraulic_motor.C_pm
        if total < 0:
            raise ParameterError(
                f"total pressure loss pump.C_pp + hydraulic_motor.C_pm = {total:.6g} m³/(s·Pa) "
                "is negative (the line would generate flow with pressure)"
            )
        names = [e.name for e in self.effects]
        if len(set(names)) != len(names):
            raise ParameterError(f"effect listed twice in {names}")
        # keep catalogue order so equal sets compare equal
        order = list(CATALOGUE)
        object.__setattr__(
            self, "effects", tuple(sorted(self.effects, key=lambda e: order.index(e.name)))
        )

    # -- construction ---------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: Mapping, *, name: str = "custom") -> Params:
        """Build from the nested TOML structure of MODEL.md §4 (strict keys)."""
        if not isinstance(data, Mapping):
            raise ParameterError("parameter data must be a table")
        unknown = sorted(set(data) - set(SECTIONS) - {"effects", "inverter"})
        if unknown:
            raise ParameterError(
                f"unknown section '[{unknown[0]}]'; expected: {', '.join(SECTIONS)}, "
                "inverter, effects"
            )
        kwargs: dict[str, Any] = {}
        for section, (klass, _rename) in SECTIONS.items():
            raw = data.get(section)
            if raw is None:
                if section in _OPTIONAL_SECTIONS:
                    raw = {}
                else:
                    raise ParameterError(f"missing section '[{section}]'")
            if not isinstance(raw, Mapping):
                raise ParameterError(f"'[{section}]' must be a table")
            keys = _section_keys(section)
            has_corr = section in ("pump", "hydraulic_motor")
            bad = sorted(set(raw) - set(keys) - ({"correction"} if has_corr else set()))
            if bad:
                raise ParameterError(
                    f"unknown key '{section}.{bad[0]}'; '[{section}]' takes: {', '.join(keys)}"
                )
            args = {}
            for key, f in keys.items():
                if key in raw:
                    args[f.name] = raw[key]
                elif f.default is _MISSING:
                    raise ParameterError(
                        f"missing key '{section}.{key}' ({f.metadata['doc']}, {f.metadata['unit']})"
                    )
            if has_corr and raw.get("correction") is not None:
                c = raw["correction"]
                if isinstance(c, CorrectionMap):
                    args["correction"] = c
                else:
                    if not isinstance(c, Mapping):
                        raise ParameterError(f"'[{section}.correction]' must be a table")
                    extra = sorted(set(c) - {"speeds", "pressures", "values"})
                    if extra:
                        raise ParameterError(
                            f"unknown key '{section}.correction.{extra[0]}'; "
                            "expected speeds, pressures, values"
                        )
                    for k in ("speeds", "pressures", "values"):
                        if k not in c:
                            raise ParameterError(f"missing key '{section}.correction.{k}'")
                    args["correction"] = CorrectionMap(
                        c["speeds"], c["pressures"], c["values"], where=f"{section}.correction"
                    )
            kwargs[section] = klass(**args)
        eff = data.get("effects", {}) or {}
        if not isinstance(eff, Mapping):
            raise ParameterError("'[effects]' must be a table of effect tables")
        kwargs["effects"] = tuple(Effect.create(n, dict(v)) for n, v in eff.items())
        kwargs["inverter"] = _inverter_from(data.get("inverter"))
        return cls(**kwargs, name=name)

    # -- views ------------------------------------------------------------------------
    def to_nested(self) -> dict:
        """The nested TOML structure (only what a file needs)."""
        out: dict[str, Any] = {}
        for section in SECTIONS:
            obj = getattr(self, section)
            tbl = {}
            for key, f in _section_keys(section).items():
                tbl[key] = getattr(obj, f.name)
            corr = getattr(obj, "correction", None)
            if corr is not None:
                tbl["correction"] = corr.to_dict()
            out[section] = tbl
        if self.inverter is not None:
            out["inverter"] = {
                f.name: getattr(self.inverter, f.name) for f in fields(self.inverter)
            }
        if self.effects:
            out["effects"] = {e.name: e.values for e in self.effects}
        return out

    def to_dict(self) -> dict[str, Any]:
        """Flat view with dotted keys, as used by :meth:`replace` and sweeps.

        Examples
        --------
        >>> import ifmdh_tf
        >>> d = ifmdh_tf.presets.paper().to_dict()
        >>> d["coupling_pump.K_p"]
        1400.0
        """
        flat: dict[str, Any] = {}

        def walk(prefix, tbl):
            for k, v in tbl.items():
                key = f"{prefix}.{k}" if prefix else k
                if isinstance(v, dict):
                    walk(key, v)
                else:
                    flat[key] = v

        walk("", self.to_nested())
        return flat

    def replace(self, changes: Mapping[str, Any]) -> Params:
        """A new, validated parameter set with dotted keys changed.

        ``"effects.NAME.param": value`` adds the effect when absent (other
        parameters at their defaults); ``"effects.NAME": None`` removes it;
        ``"pump.correction": None`` removes a correction map.

        Raises
        ------
        ParameterError
            For an unknown key or a value that breaks a rule.
        """
        nested = self.to_nested()
        for key, value in changes.items():
            parts = str(key).split(".")
            if parts[0] == "effects":
                eff = nested.setdefault("effects", {})
                if len(parts) == 2:
                    if value is None:
                        eff.pop(parts[1], None)
                    else:
                        eff[parts[1]] = dict(value)
                elif len(parts) == 3:
                    if parts[1] not in CATALOGUE:
                        raise ParameterError(f"unknown key '{key}': no effect '{parts[1]}'")
                    eff.setdefault(parts[1], {})[parts[2]] = value
                else:
                    raise ParameterError(f"unknown key '{key}'")
                continue
            if parts[0] == "inverter":
                if len(parts) == 1 and value is None:
                    nested.pop("inverter", None)
                elif len(parts) == 2:
                    nested.setdefault("inverter", {})[parts[1]] = value
                else:
                    raise ParameterError(f"unknown key '{key}'")
                continue
            if parts[0] not in SECTIONS:
                raise ParameterError(f"unknown key '{key}': no section '{parts[0]}'")
            tbl = nested[parts[0]]
            if (
                len(parts) == 2
                and parts[1] == "correction"
                and parts[0] in ("pump", "hydraulic_motor")
            ):
                if value is None:
                    tbl.pop("correction", None)
                else:
                    tbl["correction"] = (
                        value.to_dict() if isinstance(value, CorrectionMap) else value
                    )
            elif (
                len(parts) == 3
                and parts[1] == "correction"
                and parts[0] in ("pump", "hydraulic_motor")
            ):
                tbl.setdefault("correction", {})[parts[2]] = value
            elif len(parts) == 2 and parts[1] in _section_keys(parts[0]):
                tbl[parts[1]] = value.item() if isinstance(value, np.generic) else value
            else:
                raise ParameterError(
                    f"unknown key '{key}'; '[{parts[0]}]' takes: "
                    f"{', '.join(_section_keys(parts[0]))}"
                )
        return Params.from_dict(nested, name=self.name)

    def with_effect(self, name: str, **values: float) -> Params:
        """This set with effect ``name`` added (or replaced) with ``values``."""
        return self.replace({f"effects.{name}": values})

    def without_effects(self) -> Params:
        """This set with every effect removed (the nominal model)."""
        return dataclasses.replace(self, effects=())

    def effect(self, name: str) -> Effect | None:
        """The active effect ``name``, or None."""
        for e in self.effects:
            if e.name == name:
                return e
        return None

    @property
    def effect_names(self) -> tuple[str, ...]:
        return tuple(e.name for e in self.effects)

    def __repr__(self):
        eff = f", effects={list(self.effect_names)}" if self.effects else ""
        return (
            f"<Params '{self.name}': {self.motor.phases}-phase {2 * self.motor.pole_pairs}-pole "
            f"motor {self.motor.U_rated:g} V/{self.motor.f_rated:g} Hz, "
            f"D_p={self.pump.D_p * 2 * math.pi * 1e6:.4g} mL/rev, "
            f"D_m={self.hydraulic_motor.D_m * 2 * math.pi * 1e6:.4g} mL/rev, "
            f"i_d={self.drive.i_d:g}, r={self.reducer.ratio:g}{eff}>"
        )


def _inverter_from(raw) -> InverterParams | None:
    if raw is None:
        return None
    if isinstance(raw, InverterParams):
        return raw
    if not isinstance(raw, Mapping):
        raise ParameterError("'[inverter]' must be a table")
    keys = [f.name for f in fields(InverterParams)]
    bad = sorted(set(raw) - set(keys))
    if bad:
        raise ParameterError(f"unknown key 'inverter.{bad[0]}'; '[inverter]' takes: "
                             f"{', '.join(keys)}")  # fmt: skip
    if "f_max" not in raw:
        raise ParameterError("missing key 'inverter.f_max' (highest supply frequency, Hz)")
    return InverterParams(**{k: (v.item() if isinstance(v, np.generic) else v)
                             for k, v in raw.items()})  # fmt: skip


def scalar_keys() -> tuple[str, ...]:
    """Dotted keys of every scalar model parameter (effects excluded)."""
    out = []
    for section in SECTIONS:
        for key in _section_keys(section):
            out.append(f"{section}.{key}")
    return tuple(out)


def field_info(key: str) -> dict:
    """Unit, description and rule of a dotted scalar key (effects included)."""
    parts = key.split(".")
    if parts[0] == "effects" and len(parts) == 3 and parts[1] in CATALOGUE:
        p = CATALOGUE[parts[1]].param(parts[2])
        return {"unit": p.unit, "doc": p.doc, "rule": p.rule}
    if parts[0] in SECTIONS and len(parts) == 2:
        keys = _section_keys(parts[0])
        if parts[1] in keys:
            return dict(keys[parts[1]].metadata)
    raise ParameterError(f"unknown key '{key}'")


def load_params(path: str | Path) -> Params:
    """Read a parameter file (TOML, MODEL.md §4), or a preset name.

    Parameters
    ----------
    path : str or Path
        A ``.toml`` file, or one of the preset names ``paper``, ``e_motor1``, ``e_motor2``.

    Raises
    ------
    ParameterError
        If the file is missing, is not TOML, or breaks a rule.

    Examples
    --------
    >>> import ifmdh_tf
    >>> ifmdh_tf.load_params("paper").name
    'paper'
    """
    from . import presets

    if isinstance(path, str) and path in presets.NAMES:
        return presets.get(path)
    p = Path(path)
    if not p.is_file():
        hint = f" (presets: {', '.join(presets.NAMES)})" if not p.suffix else ""
        raise ParameterError(f"parameter file '{p}' not found{hint}")
    try:
        with p.open("rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"parameter file '{p}' is not valid TOML: {exc}") from None
    except OSError as exc:
        raise ParameterError(f"cannot read parameter file '{p}': {exc}") from None
    try:
        return Params.from_dict(data, name=p.stem)
    except ParameterError as exc:
        raise ParameterError(f"{p}: {exc}") from None


def save_params(params: Params, path: str | Path) -> Path:
    """Write ``params`` as a TOML file that :func:`load_params` reads back unchanged.

    Examples
    --------
    >>> import tempfile, pathlib, ifmdh_tf
    >>> p = ifmdh_tf.presets.paper().replace({"reducer.ratio": 2.0})
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "r2.toml"
    >>> ifmdh_tf.load_params(ifmdh_tf.save_params(p, path)) == p
    True
    """
    import tomli_w

    p = Path(path)
    header = (
        f"# ifmdh_tf parameter set '{params.name}' (SI units; MODEL.md section 4)\n"
        "# Loss coefficients C_*: positive = flow lost.\n"
    )
    text = tomli_w.dumps(params.to_nested())
    p.write_text(header + text, encoding="utf-8")
    return p
