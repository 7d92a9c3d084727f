"""Validated, immutable parameter sets in SI units (:ref:`params-file`).

A :class:`Params` is a frozen tree of section dataclasses (``motor``, ``drive``,
``coupling_pump``, ``pump``, ``line``, ``hydraulic_motor``, ``reducer``,
``coupling_load``, ``load``) plus the active effects.  Every field carries its
unit and its rule in the dataclass metadata; construction checks every rule
and raises :class:`~ifmdh_tf.errors.ParameterError` naming the parameter, the
value and the rule.

The section dataclasses are :mod:`ifmdh_tf.parameters.sections`; reading and writing
parameter files, and resolving a preset name, a path or a mapping of overrides into
a :class:`Params`, is :mod:`ifmdh_tf.parameters.files`.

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
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..physics.effects import CATALOGUE, Effect, effect_keys, effects_from_table, spec_of
from . import plausibility
from .sections import (
    OPTIONAL_TABLES,
    SECTIONS,
    CorrectionMap,
    CouplingParams,
    DriveParams,
    HydraulicMotorParams,
    InverterParams,
    LimitsParams,
    LineParams,
    LoadParams,
    MotorParams,
    PumpParams,
    ReducerParams,
    ReliefValveParams,
    SensorsParams,
    section_keys,
)
from .tables import sections_from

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
    "ReliefValveParams",
    "LimitsParams",
    "SensorsParams",
    "CorrectionMap",
    "SECTIONS",
    "OPTIONAL_TABLES",
]


@dataclass(frozen=True, kw_only=True)
class Params:
    """A complete, validated parameter set of the IFMDH system (SI units).

    Build one with :func:`~ifmdh_tf.parameters.files.load_params`, a preset
    (:mod:`ifmdh_tf.parameters.presets`) or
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
    relief_valve: ReliefValveParams | None = None
    limits: LimitsParams | None = None
    sensors: SensorsParams | None = None
    name: str = field(default="custom", compare=False)

    def __post_init__(self):
        total = self.pump.C_pp + self.hydraulic_motor.C_pm
        if total < 0:
            raise ParameterError(
                f"total pressure loss pump.C_pp + hydraulic_motor.C_pm = {total:.6g} m³/(s·Pa) "
                "is negative (the line would generate flow with pressure)"
            )
        keys = [e.key for e in self.effects]
        twice = sorted({k for k in keys if keys.count(k) > 1})
        if twice:
            raise ParameterError(f"effect 'effects.{twice[0]}' listed twice")
        # keep catalogue (and channel) order so equal sets compare equal
        order = effect_keys()
        object.__setattr__(
            self, "effects", tuple(sorted(self.effects, key=lambda e: order.index(e.key)))
        )

    # -- construction ---------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: Mapping, *, name: str = "custom") -> Params:
        """Build from the nested TOML structure of a parameter file (strict keys).

        One pass down: the sections and optional tables
        (:func:`~ifmdh_tf.parameters.tables.sections_from`), the ``[effects]`` table
        (:func:`~ifmdh_tf.physics.effects.effects_from_table`), then the rules that span
        sections and the plausibility checks of the whole set.  See :ref:`params-file`.

        Examples
        --------
        >>> import ifmdh_tf
        >>> from ifmdh_tf.parameters.params import Params
        >>> p = ifmdh_tf.presets.paper()
        >>> Params.from_dict(p.to_nested(), name="copy") == p
        True
        """
        out = cls(**sections_from(data), effects=effects_from_table(data.get("effects")), name=name)
        plausibility.check_params(out)  # IfmdhWarning naming a likely unit mistake
        return out

    # -- views ------------------------------------------------------------------------
    def to_nested(self) -> dict:
        """The nested TOML structure (only what a file needs)."""
        out: dict[str, Any] = {}
        for section in SECTIONS:
            obj = getattr(self, section)
            tbl = {}
            for key, f in section_keys(section).items():
                tbl[key] = getattr(obj, f.name)
            corr = getattr(obj, "correction", None)
            if corr is not None:
                tbl["correction"] = corr.to_dict()
            out[section] = tbl
        if self.effects:
            eff: dict[str, Any] = {}
            for e in self.effects:
                if e.instance is None:
                    eff[e.name] = e.values
                else:  # one channel (equation): a table; several: an array of tables
                    prev = eff.get(e.name)
                    eff[e.name] = e.table if prev is None else [*_as_list(prev), e.table]
            out["effects"] = eff
        for section in OPTIONAL_TABLES:
            obj = getattr(self, section)
            if obj is not None:
                tbl = {f.name: getattr(obj, f.name) for f in fields(obj)}
                tbl = {k: dict(v) if isinstance(v, dict) else v for k, v in tbl.items()}
                out[section] = {k: v for k, v in tbl.items() if v is not None}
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

        nested = self.to_nested()
        nested.pop("effects", None)
        walk("", nested)
        for e in self.effects:  # effects.NAME.PARAM, or effects.NAME.INSTANCE.PARAM
            flat.update({f"effects.{e.key}.{k}": v for k, v in e.values.items()})
        return flat

    def replace(self, changes: Mapping[str, Any]) -> Params:
        """A new, validated parameter set with dotted keys changed.

        ``"effects.NAME.param": value`` adds the effect when absent (other
        parameters at their defaults); ``"effects.NAME": None`` removes it;
        ``"pump.correction": None`` removes a correction map.  A per-channel effect
        (``sensor_offset``, ``sensor_gain``) is addressed per channel:
        ``"effects.sensor_offset.p_MPa.offset": 0.1``, ``"effects.sensor_offset.p_MPa":
        None`` (that channel) or ``"effects.sensor_offset": None`` (every channel); a table
        ``"effects.sensor_offset": {"channel": "p_MPa", "offset": 0.1}`` adds or replaces
        that channel's, a list of tables replaces them all.  A per-equation effect
        (``extra_term``) is addressed the same way through its equation:
        ``"effects.extra_term.load.c_sin": -6.0``.

        Raises
        ------
        ParameterError
            For an unknown key or a value that breaks a rule.
        """
        nested = self.to_nested()
        for key, value in changes.items():
            parts = str(key).split(".")
            if parts[0] == "effects":
                _replace_effect(nested.setdefault("effects", {}), parts, str(key), value)
                continue
            if parts[0] in OPTIONAL_TABLES:
                _replace_optional(nested, parts, key, value)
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
            elif len(parts) == 2 and parts[1] in section_keys(parts[0]):
                tbl[parts[1]] = value.item() if isinstance(value, np.generic) else value
            else:
                raise ParameterError(
                    f"unknown key '{key}'; '[{parts[0]}]' takes: "
                    f"{', '.join(section_keys(parts[0]))}"
                )
        return Params.from_dict(nested, name=self.name)

    def with_effect(self, name: str, **values: float) -> Params:
        """This set with effect ``name`` added (or replaced) with ``values``."""
        return self.replace({f"effects.{name}": values})

    def without_effects(self) -> Params:
        """This set with every effect removed (the nominal model)."""
        return dataclasses.replace(self, effects=())

    def effect(self, name: str) -> Effect | None:
        """The active effect of key ``name`` (``NAME``, or ``NAME.CHANNEL`` for a
        per-channel one), or None."""
        for e in self.effects:
            if e.key == name:
                return e
        return None

    @property
    def effect_names(self) -> tuple[str, ...]:
        """Keys of the active effects (``NAME``, per-channel ones as ``NAME.CHANNEL``)."""
        return tuple(e.key for e in self.effects)

    def __repr__(self):
        eff = f", effects={list(self.effect_names)}" if self.effects else ""
        return (
            f"<Params '{self.name}': {self.motor.phases}-phase {2 * self.motor.pole_pairs}-pole "
            f"motor {self.motor.U_rated:g} V/{self.motor.f_rated:g} Hz, "
            f"D_p={self.pump.D_p * 2 * math.pi * 1e6:.4g} mL/rev, "
            f"D_m={self.hydraulic_motor.D_m * 2 * math.pi * 1e6:.4g} mL/rev, "
            f"i_d={self.drive.i_d:g}, r={self.reducer.ratio:g}{eff}>"
        )


def _as_list(v) -> list:
    return list(v) if isinstance(v, list | tuple) else [v]


def _replace_effect(eff: dict, parts: list, key: str, value) -> None:
    """Apply one ``effects.*`` change of :meth:`Params.replace` to the nested tables."""
    name = parts[1] if len(parts) > 1 else ""
    if name not in CATALOGUE:
        raise ParameterError(f"unknown effect 'effects.{name}' (key '{key}'); the catalogue "
                             f"has: {', '.join(CATALOGUE)}")  # fmt: skip
    spec = CATALOGUE[name]
    if not spec.per:
        if len(parts) == 2:
            if value is None:
                eff.pop(name, None)
            else:
                eff[name] = dict(value)
        elif len(parts) == 3:
            eff.setdefault(name, {})[parts[2]] = value
        else:
            raise ParameterError(f"unknown key '{key}'")
        return
    # per instance (channel or equation): keep them as {instance: table} while editing
    kind = spec.per
    tables = {t.get(kind): dict(t) for t in _as_list(eff.get(name, [])) if t}
    if len(parts) == 2:
        if value is None:
            tables = {}
        elif isinstance(value, Mapping):
            tables[value.get(kind)] = dict(value)
        else:  # a list replaces them all (an instance listed twice is refused on building)
            eff[name] = [dict(t) for t in _as_list(value)]
            return
    elif len(parts) in (3, 4):
        inst = parts[2]
        if inst not in spec.instances:
            what = "an output channel" if kind == "channel" else "a balance equation"
            raise ParameterError(f"unknown key '{key}': '{inst}' is not {what}")
        if len(parts) == 3:
            if value is None:
                tables.pop(inst, None)
            else:
                tables[inst] = {kind: inst, **dict(value)}
        else:
            tables.setdefault(inst, {kind: inst})[parts[3]] = value
    else:
        raise ParameterError(f"unknown key '{key}'")
    eff[name] = list(tables.values())
    if not tables:
        eff.pop(name)


def _replace_optional(nested: dict, parts: list, key: str, value) -> None:
    """Apply one change of :meth:`Params.replace` to an optional table."""
    section = parts[0]
    if len(parts) == 1:
        if value is None:
            nested.pop(section, None)
        else:
            nested[section] = dict(value)
        return
    names = [f.name for f in fields(OPTIONAL_TABLES[section])]
    if section == "sensors" and len(parts) == 3 and parts[1] == "quantum":
        q = nested.setdefault(section, {}).setdefault("quantum", {})
        if value is None:
            q.pop(parts[2], None)
        else:
            q[parts[2]] = value
        return
    if len(parts) != 2 or parts[1] not in names:
        raise ParameterError(f"unknown key '{key}'; '[{section}]' takes: {', '.join(names)}")
    tbl = nested.setdefault(section, {})
    if value is None:
        tbl.pop(parts[1], None)
    else:
        tbl[parts[1]] = value


def field_info(key: str) -> dict:
    """Unit, description and rule of a dotted scalar key (effects included)."""
    parts = key.split(".")
    if parts[0] == "effects" and len(parts) in (3, 4):
        try:
            p = spec_of(".".join(parts[1:-1])).param(parts[-1])
        except KeyError:
            raise ParameterError(f"unknown key '{key}'") from None
        return {"unit": p.unit, "doc": p.doc, "rule": p.rule}
    if parts[:2] == ["sensors", "quantum"] and len(parts) == 3:
        return {"unit": "channel unit", "doc": f"resolution of the {parts[2]} reading",
                "rule": "positive"}  # fmt: skip
    if parts[0] in OPTIONAL_TABLES and len(parts) == 2:
        for f in fields(OPTIONAL_TABLES[parts[0]]):
            if f.name == parts[1]:
                return dict(f.metadata)
    if parts[0] in SECTIONS and len(parts) == 2:
        keys = section_keys(parts[0])
        if parts[1] in keys:
            return dict(keys[parts[1]].metadata)
    raise ParameterError(f"unknown key '{key}'")
