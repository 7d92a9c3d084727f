"""The effect catalogue: physical effects the nominal model leaves out.

Each effect is switched on by an ``[effects.NAME]`` table in a parameter file
and changes one part of the model (:ref:`model-effects`).  This module holds the
catalogue itself (names, parameters, units, rules); :mod:`ifmdh_tf.model`
writes each term into the equation it changes, so an effect is a real change of
the equations on every path (simulation, linearisation, steady state,
sensitivities).

=========================  =======================  =============================================
name                       parameters               what it changes
=========================  =======================  =============================================
coulomb_friction_pump      T_c [N·m], omega_s       pump torque: − T_c·tanh(ω_p/ω_s)
coulomb_friction_motor     T_c [N·m], omega_s       hydraulic-motor torque: − T_c·tanh(ω_m/ω_s)
turbulent_leakage          k [m³/(s·√Pa)]           line flow: − k·sign(P)·√abs(P)
leakage_drift              rate [1/s]               C_pp, C_pm multiplied by (1 + rate·t)
displacement_loss          k [1/Pa]                 D_p in Q_p replaced by D_p·(1 − k·P)
air_compliance             ratio [-], P_air [Pa]    G2 → G2·(1 + ratio·exp(−max(P, 0)/P_air))
rotor_heating              gain [-], tau [s]        R_r → R_r·(1 + gain·(1 − exp(−t/tau)))
line_pressure_drop         k [Pa·s²/m⁶]             pump and pressure sensor see P + k·Q_p·abs(Q_p)
sensor_delay               delay [s]                every output reads y(t − delay)
sensor_offset              channel, offset          that channel reads y + offset (its file unit)
sensor_gain                channel, gain [-]        that channel reads (1 + gain)·y
=========================  =======================  =============================================

``t`` counts from the first sample of a record; steady states are taken at t = 0.

The sensor faults are *per channel*: a parameter set holds at most one of each per
data-file channel (:data:`CHANNEL_NAMES`).  Such an effect is identified by its *key*
``NAME.CHANNEL`` (e.g. ``sensor_offset.p_MPa``) and its parameters by the dotted keys
``effects.NAME.CHANNEL.PARAM``; every other effect's key is its name.  With both on one
channel it reads ``(1 + gain)·y + offset``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = [
    "CATALOGUE",
    "CHANNEL_NAMES",
    "EffectSpec",
    "EffectParam",
    "Effect",
    "effect_names",
    "effect_keys",
    "spec_of",
    "split_key",
]

#: the data-file output channels a per-channel effect may name (the model's CHANNELS, in order)
CHANNEL_NAMES = ("n_e_rpm", "n_p_rpm", "n_m_rpm", "n_T_rpm", "p_MPa", "q_p_Lmin", "q_m_Lmin",
                 "T_e_Nm", "T_sh_Nm")  # fmt: skip


@dataclass(frozen=True)
class EffectParam:
    """One parameter of a catalogue effect.

    Examples
    --------
    >>> from ifmdh_tf.effects import CATALOGUE
    >>> CATALOGUE["sensor_delay"].param("delay").unit
    's'
    """

    name: str
    unit: str
    doc: str
    rule: str  # "nonnegative", "positive", "finite", "gt_minus_one"
    default: float | None = None  # None: required
    neutral: float = 0.0  # value at which the effect vanishes (only for the main parameter)
    typical: float = 1.0  # a typical magnitude, used to scale fits and sensitivities


def check_rule(rule: str, value: float) -> str | None:
    """Return the reason ``value`` breaks ``rule``, or None when it satisfies it."""
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        return "must be a number"
    if not math.isfinite(value):
        return "must be finite"
    if rule == "positive" and not value > 0:
        return "must be > 0"
    if rule == "nonnegative" and not value >= 0:
        return "must be >= 0"
    if rule == "gt_minus_one" and not value > -1:
        return "must be > -1"
    if rule == "ratio" and not value >= 1:
        return "must be >= 1"
    if rule == "efficiency" and not (0 < value <= 1):
        return "must be in (0, 1]"
    return None


@dataclass(frozen=True)
class EffectSpec:
    """A catalogue entry: the effect's parameters and which one sets its size.

    Examples
    --------
    >>> from ifmdh_tf.effects import CATALOGUE
    >>> CATALOGUE["air_compliance"].param_names
    ('ratio', 'P_air')
    """

    name: str
    params: tuple[EffectParam, ...]
    main: str  # the parameter whose neutral value switches the effect off
    changes: str
    time_varying: bool = False  # depends on t explicitly
    per_channel: bool = False  # one instance per data-file channel (sensor faults)

    def param(self, name: str) -> EffectParam:
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(name)

    @property
    def param_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.params)


def _spec(name, main, changes, *params, time_varying=False, per_channel=False):
    return EffectSpec(name, tuple(params), main, changes, time_varying, per_channel)


CATALOGUE: dict[str, EffectSpec] = {
    s.name: s
    for s in (
        _spec(
            "coulomb_friction_pump",
            "T_c",
            "pump torque balance: - T_c*tanh(omega_p/omega_s)",
            EffectParam(
                "T_c", "N·m", "Coulomb friction torque of the pump", "nonnegative", typical=5.0
            ),
            EffectParam("omega_s", "rad/s", "smoothing speed of sign(omega)", "positive", 1.0, 1.0),
        ),
        _spec(
            "coulomb_friction_motor",
            "T_c",
            "hydraulic-motor torque balance: - T_c*tanh(omega_m/omega_s)",
            EffectParam(
                "T_c", "N·m", "Coulomb friction torque of the motor", "nonnegative", typical=5.0
            ),
            EffectParam("omega_s", "rad/s", "smoothing speed of sign(omega)", "positive", 1.0, 1.0),
        ),
        _spec(
            "turbulent_leakage",
            "k",
            "line flow: - k*sign(P)*sqrt(abs(P)) added to Q_p - Q_m",
            EffectParam(
                "k", "m³/(s·√Pa)", "orifice-type leakage coefficient", "nonnegative", typical=1e-8
            ),
        ),
        _spec(
            "leakage_drift",
            "rate",
            "C_pp and C_pm multiplied by (1 + rate*t)",
            EffectParam(
                "rate", "1/s", "relative growth rate of the laminar leakage", "finite", typical=0.02
            ),
            time_varying=True,
        ),
        _spec(
            "displacement_loss",
            "k",
            "D_p in Q_p replaced by D_p*(1 - k*P)",
            EffectParam(
                "k",
                "1/Pa",
                "pressure-proportional loss of effective displacement",
                "nonnegative",
                typical=1e-9,
            ),
        ),
        _spec(
            "air_compliance",
            "ratio",
            "G2 replaced by G2*(1 + ratio*exp(-max(P,0)/P_air))",
            EffectParam(
                "ratio",
                "-",
                "extra compliance of entrained air at P = 0, relative to G2",
                "nonnegative",
                typical=1.0,
            ),
            EffectParam(
                "P_air",
                "Pa",
                "pressure scale over which the air dissolves/compresses",
                "positive",
                typical=2e6,
            ),
        ),
        _spec(
            "rotor_heating",
            "gain",
            "R_r replaced by R_r*(1 + gain*(1 - exp(-t/tau)))",
            EffectParam(
                "gain",
                "-",
                "final relative rise of the rotor resistance",
                "gt_minus_one",
                typical=0.2,
            ),
            EffectParam("tau", "s", "thermal time constant", "positive", typical=10.0),
            time_varying=True,
        ),
        _spec(
            "line_pressure_drop",
            "k",
            "pump works against P + k*Q_p*abs(Q_p); the pressure channel reads that",
            EffectParam(
                "k",
                "Pa·s²/m⁶",
                "quadratic (turbulent) line resistance",
                "nonnegative",
                typical=1e12,
            ),
        ),
        _spec(
            "sensor_delay",
            "delay",
            "every output channel reads y(t - delay)",
            EffectParam(
                "delay", "s", "common delay of all measured channels", "nonnegative", typical=0.01
            ),
        ),
        _spec(
            "sensor_offset",
            "offset",
            "that channel reads y + offset",
            EffectParam(
                "offset", "channel unit", "offset of the channel's reading", "finite", typical=1.0
            ),
            per_channel=True,
        ),
        _spec(
            "sensor_gain",
            "gain",
            "that channel reads (1 + gain)*y",
            EffectParam(
                "gain", "-", "relative gain error of the channel", "gt_minus_one", typical=0.02
            ),
            per_channel=True,
        ),
    )
}


def effect_names() -> tuple[str, ...]:
    """Names of the catalogue effects, in catalogue order.

    Examples
    --------
    >>> from ifmdh_tf.effects import effect_names
    >>> len(effect_names())
    11
    """
    return tuple(CATALOGUE)


def effect_keys() -> tuple[str, ...]:
    """Every effect key: a name, or ``NAME.CHANNEL`` for each channel of a per-channel effect.

    Examples
    --------
    >>> from ifmdh_tf.effects import effect_keys
    >>> effect_keys()[8:11]
    ('sensor_delay', 'sensor_offset.n_e_rpm', 'sensor_offset.n_p_rpm')
    """
    out = []
    for name, spec in CATALOGUE.items():
        out += [f"{name}.{c}" for c in CHANNEL_NAMES] if spec.per_channel else [name]
    return tuple(out)


def split_key(key: str) -> tuple[str, str | None]:
    """``(name, channel)`` of an effect key (channel None for an effect that is not per channel).

    Examples
    --------
    >>> from ifmdh_tf.effects import split_key
    >>> split_key("sensor_gain.n_T_rpm"), split_key("rotor_heating")
    (('sensor_gain', 'n_T_rpm'), ('rotor_heating', None))
    """
    name, _, channel = str(key).partition(".")
    return name, (channel or None)


def spec_of(key: str) -> EffectSpec:
    """The catalogue entry of an effect key (``KeyError`` for an unknown one)."""
    name, channel = split_key(key)
    spec = CATALOGUE[name]
    if spec.per_channel != (channel is not None) or (channel and channel not in CHANNEL_NAMES):
        raise KeyError(key)
    return spec


@dataclass(frozen=True)
class Effect:
    """An active effect with its (validated) parameter values.

    Examples
    --------
    >>> e = Effect.create("coulomb_friction_pump", {"T_c": 3.0})
    >>> e.values
    {'T_c': 3.0, 'omega_s': 1.0}
    """

    name: str
    items: tuple[tuple[str, float], ...] = field(default=())
    channel: str | None = None  # the data-file channel of a per-channel effect

    @property
    def spec(self) -> EffectSpec:
        return CATALOGUE[self.name]

    @property
    def key(self) -> str:
        """``NAME`` or, for a per-channel effect, ``NAME.CHANNEL``."""
        return self.name if self.channel is None else f"{self.name}.{self.channel}"

    @property
    def table(self) -> dict:
        """The effect's parameter-file table (``channel`` first for a per-channel effect)."""
        return ({"channel": self.channel} if self.channel is not None else {}) | self.values

    @property
    def values(self) -> dict[str, float]:
        return dict(self.items)

    def __getitem__(self, key: str) -> float:
        return dict(self.items)[key]

    @classmethod
    def create(cls, name: str, values: dict) -> Effect:
        """Validate ``values`` against the catalogue entry ``name`` and build the effect."""
        from .errors import ParameterError

        if name not in CATALOGUE:
            raise ParameterError(
                f"unknown effect 'effects.{name}'; the catalogue has: {', '.join(CATALOGUE)}"
            )
        spec = CATALOGUE[name]
        if not isinstance(values, dict):
            raise ParameterError(f"'effects.{name}' must be a table of parameters")
        values = dict(values)
        channel = _channel(name, spec, values.pop("channel", None))
        where = f"effects.{name}" if channel is None else f"effects.{name}.{channel}"
        takes = (("channel",) if spec.per_channel else ()) + spec.param_names
        unknown = sorted(set(values) - set(spec.param_names))
        if unknown:
            raise ParameterError(
                f"unknown key '{where}.{unknown[0]}'; effect '{name}' takes: {', '.join(takes)}"
            )
        out = []
        for p in spec.params:
            if p.name in values:
                v = values[p.name]
            elif p.default is not None:
                v = p.default
            else:
                raise ParameterError(f"missing key '{where}.{p.name}' ({p.doc}, {p.unit})")
            why = check_rule(p.rule, v)
            if why:
                raise ParameterError(f"parameter '{where}.{p.name}' = {v!r} {why}")
            out.append((p.name, float(v)))
        return cls(name, tuple(out), channel)


def _channel(name: str, spec: EffectSpec, channel) -> str | None:
    """The checked ``channel`` of a per-channel effect (None for the others)."""
    from .errors import ParameterError

    if not spec.per_channel:
        if channel is not None:
            raise ParameterError(f"unknown key 'effects.{name}.channel'; effect '{name}' acts "
                                 "on every channel and takes no channel")  # fmt: skip
        return None
    if channel is None:
        raise ParameterError(f"missing key 'effects.{name}.channel' (the data-file output "
                             f"channel it acts on: {', '.join(CHANNEL_NAMES)})")  # fmt: skip
    if channel not in CHANNEL_NAMES:
        raise ParameterError(f"'effects.{name}.channel' = {channel!r} is not an output channel; "
                             f"channels: {', '.join(CHANNEL_NAMES)}")  # fmt: skip
    return channel
