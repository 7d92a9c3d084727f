"""The effect catalogue: physical effects the nominal model leaves out.

Each effect is switched on by an ``[effects.NAME]`` table in a parameter file
and changes one part of the model (:ref:`model-effects`).  This module holds the
catalogue itself (names, parameters, units, rules); :mod:`ifmdh_tf.physics.model`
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
extra_term                 equation, c_* [U], ...   that balance equation: + Σ c_k·φ_k (below)
=========================  =======================  =============================================

``t`` counts from the first sample of a record; steady states are taken at t = 0.

The sensor faults are *per channel*: a parameter set holds at most one of each per
data-file channel (:data:`CHANNEL_NAMES`).  Such an effect is identified by its *key*
``NAME.CHANNEL`` (e.g. ``sensor_offset.p_MPa``) and its parameters by the dotted keys
``effects.NAME.CHANNEL.PARAM``; every other effect's key is its name.  With both on one
channel it reads ``(1 + gain)·y + offset``.

``extra_term`` is a *user term*, per balance equation (:data:`EQUATION_NAMES`, the names of
the diagnosis' location stage) in the same way: key ``extra_term.EQUATION``, parameters
``effects.extra_term.EQUATION.PARAM``, table ``[effects.extra_term] equation = "load"
c_sin = -6.0 frequency = 0.4``.  It adds ``Σ c_k·φ_k`` to that equation's right-hand side -
an added torque [N·m] in a torque balance, an added flow [m³/s] into the line (``U`` in the
units stands for that unit) - over the fixed library :data:`EXTRA_TERM_FUNCTIONS` of the
equation's speed state ω (e_motor ω_e, pump ω_p, line ω_p, hydraulic_motor ω_m, load ω_T),
the line pressure P and t: 1, ω, ω·abs(ω), tanh(ω/1 rad/s), P, sign(P)·sqrt(abs(P)), ω·P,
sin(2π·f·t), cos(2π·f·t) with ``f`` the ``frequency`` [Hz].  The coefficients are plain
numbers (all 0 by default), so a file never holds an expression.  It is what the
diagnosis' proposal stage (:mod:`ifmdh_tf.diagnosis.propose`) fits; it is not a candidate
story of the diagnosis (:data:`CANDIDATES`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = [
    "CATALOGUE",
    "CANDIDATES",
    "CHANNEL_NAMES",
    "EQUATION_NAMES",
    "EXTRA_TERM_FUNCTIONS",
    "INSTANCES",
    "EffectSpec",
    "EffectParam",
    "Effect",
    "effect_names",
    "effect_keys",
    "effects_from_table",
    "spec_of",
    "split_key",
]

#: the data-file output channels a per-channel effect may name (the model's CHANNELS, in order)
CHANNEL_NAMES = ("n_e_rpm", "n_p_rpm", "n_m_rpm", "n_T_rpm", "p_MPa", "q_p_Lmin", "q_m_Lmin",
                 "T_e_Nm", "T_sh_Nm")  # fmt: skip
#: the balance equations a per-equation effect may name (the diagnosis' location stage's names)
EQUATION_NAMES = ("e_motor", "pump", "line", "hydraulic_motor", "load")
#: instance kind of a per-instance effect (the key of its table that names the instance) ->
#: the names an instance may take
INSTANCES = {"channel": CHANNEL_NAMES, "equation": EQUATION_NAMES}
#: the library of ``extra_term``: coefficient -> the function it multiplies (ω the equation's
#: speed state, P the line pressure, f the term's frequency; the sympy expressions are
#: :func:`ifmdh_tf.physics.model.extra_term_basis`)
EXTRA_TERM_FUNCTIONS = {
    "c_const": "1", "c_omega": "ω", "c_omega_abs": "ω·abs(ω)", "c_tanh": "tanh(ω)",
    "c_P": "P", "c_sqrtP": "sign(P)·sqrt(abs(P))", "c_omega_P": "ω·P",
    "c_sin": "sin(2π·f·t)", "c_cos": "cos(2π·f·t)",
}  # fmt: skip
_EXTRA_UNITS = {"c_const": "U", "c_omega": "U·s/rad", "c_omega_abs": "U·s²/rad²",
                "c_tanh": "U", "c_P": "U/Pa", "c_sqrtP": "U/√Pa", "c_omega_P": "U·s/(rad·Pa)",
                "c_sin": "U", "c_cos": "U"}  # fmt: skip
# typical sizes for a 1 N·m term at ω ~ 100 rad/s, P ~ 10 MPa (fits scale an active term's
# coefficients by their values: the line's unit is m³/s, six decades below)
_EXTRA_TYPICAL = {"c_const": 1.0, "c_omega": 1e-2, "c_omega_abs": 1e-4, "c_tanh": 1.0,
                  "c_P": 1e-7, "c_sqrtP": 3e-4, "c_omega_P": 1e-9, "c_sin": 1.0,
                  "c_cos": 1.0}  # fmt: skip


@dataclass(frozen=True)
class EffectParam:
    """One parameter of a catalogue effect.

    Examples
    --------
    >>> from ifmdh_tf.physics.effects import CATALOGUE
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
    >>> from ifmdh_tf.physics.effects import CATALOGUE
    >>> CATALOGUE["air_compliance"].param_names
    ('ratio', 'P_air')
    """

    name: str
    params: tuple[EffectParam, ...]
    main: str  # the parameter whose neutral value switches the effect off
    changes: str
    time_varying: bool = False  # depends on t explicitly
    per: str | None = None  # per-instance effect: "channel" (sensor faults) or "equation"
    user_term: bool = False  # not a diagnosis candidate; every coefficient sets its size

    @property
    def per_channel(self) -> bool:
        """One instance per data-file channel (the sensor faults)."""
        return self.per == "channel"

    @property
    def instances(self) -> tuple[str, ...]:
        """The names an instance may take (empty for an effect that is not per instance)."""
        return INSTANCES[self.per] if self.per else ()

    @property
    def sizes(self) -> tuple[str, ...]:
        """The parameters that set the effect's size: at their neutral values it vanishes
        (the main parameter; every coefficient of a user term)."""
        if self.user_term:
            return tuple(p.name for p in self.params if p.name in EXTRA_TERM_FUNCTIONS)
        return (self.main,)

    def param(self, name: str) -> EffectParam:
        for p in self.params:
            if p.name == name:
                return p
        raise KeyError(name)

    @property
    def param_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.params)


def _spec(name, main, changes, *params, time_varying=False, per=None, user_term=False):
    return EffectSpec(name, tuple(params), main, changes, time_varying, per, user_term)


def _extra_term() -> EffectSpec:
    coeffs = [EffectParam(c, _EXTRA_UNITS[c], f"coefficient of {f}", "finite", 0.0,
                          typical=_EXTRA_TYPICAL[c])
              for c, f in EXTRA_TERM_FUNCTIONS.items()]  # fmt: skip
    freq = EffectParam("frequency", "Hz", "frequency f of the sine and cosine", "nonnegative",
                       0.0, typical=1.0)  # fmt: skip
    return _spec("extra_term", "c_const", "that balance equation: + sum of c_k*phi_k(omega, "
                 "P, t) (added torque, or flow into the line)", *coeffs, freq,
                 time_varying=True, per="equation", user_term=True)  # fmt: skip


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
            per="channel",
        ),
        _spec(
            "sensor_gain",
            "gain",
            "that channel reads (1 + gain)*y",
            EffectParam(
                "gain", "-", "relative gain error of the channel", "gt_minus_one", typical=0.02
            ),
            per="channel",
        ),
        _extra_term(),
    )
}
#: the effects the diagnosis screens as candidate stories (every one but the user term)
CANDIDATES = tuple(n for n, s in CATALOGUE.items() if not s.user_term)


def effect_names() -> tuple[str, ...]:
    """Names of the catalogue effects, in catalogue order.

    Examples
    --------
    >>> from ifmdh_tf.physics.effects import effect_names
    >>> len(effect_names())
    12
    """
    return tuple(CATALOGUE)


def effect_keys() -> tuple[str, ...]:
    """Every effect key: a name, or ``NAME.INSTANCE`` for each channel (equation) of a
    per-channel (per-equation) effect.

    Examples
    --------
    >>> from ifmdh_tf.physics.effects import effect_keys
    >>> effect_keys()[8:11]
    ('sensor_delay', 'sensor_offset.n_e_rpm', 'sensor_offset.n_p_rpm')
    """
    out = []
    for name, spec in CATALOGUE.items():
        out += [f"{name}.{c}" for c in spec.instances] if spec.per else [name]
    return tuple(out)


def split_key(key: str) -> tuple[str, str | None]:
    """``(name, instance)`` of an effect key: the instance is the channel (equation) of a
    per-channel (per-equation) effect, None for an effect that is not per instance.

    Examples
    --------
    >>> from ifmdh_tf.physics.effects import split_key
    >>> split_key("sensor_gain.n_T_rpm"), split_key("rotor_heating")
    (('sensor_gain', 'n_T_rpm'), ('rotor_heating', None))
    >>> split_key("extra_term.load")
    ('extra_term', 'load')
    """
    name, _, instance = str(key).partition(".")
    return name, (instance or None)


def spec_of(key: str) -> EffectSpec:
    """The catalogue entry of an effect key (``KeyError`` for an unknown one)."""
    name, instance = split_key(key)
    spec = CATALOGUE[name]
    if bool(spec.per) != (instance is not None) or (instance and instance not in spec.instances):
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
    >>> x = Effect.create("extra_term", {"equation": "load", "c_sin": -6.0, "frequency": 0.4})
    >>> x.key, x.equation, x["c_sin"], x["c_omega"]
    ('extra_term.load', 'load', -6.0, 0.0)
    """

    name: str
    items: tuple[tuple[str, float], ...] = field(default=())
    instance: str | None = None  # the channel (equation) of a per-channel (per-equation) effect

    @property
    def spec(self) -> EffectSpec:
        return CATALOGUE[self.name]

    @property
    def channel(self) -> str | None:
        """The data-file channel of a per-channel effect (None for the others)."""
        return self.instance if self.spec.per == "channel" else None

    @property
    def equation(self) -> str | None:
        """The balance equation of a per-equation effect (None for the others)."""
        return self.instance if self.spec.per == "equation" else None

    @property
    def key(self) -> str:
        """``NAME`` or, for a per-instance effect, ``NAME.CHANNEL`` / ``NAME.EQUATION``."""
        return self.name if self.instance is None else f"{self.name}.{self.instance}"

    @property
    def table(self) -> dict:
        """The effect's parameter-file table (``channel`` / ``equation`` first for a
        per-instance effect; a user term's coefficients only where they are not 0)."""
        head = {self.spec.per: self.instance} if self.spec.per else {}
        if self.spec.user_term:  # a user term lists what is not at its default (0)
            return head | {k: v for k, v in self.items if v != self.spec.param(k).default}
        return head | self.values

    @property
    def values(self) -> dict[str, float]:
        return dict(self.items)

    def __getitem__(self, key: str) -> float:
        return dict(self.items)[key]

    @classmethod
    def create(cls, name: str, values: dict) -> Effect:
        """Validate ``values`` against the catalogue entry ``name`` and build the effect."""
        from ..errors import ParameterError

        if name not in CATALOGUE:
            raise ParameterError(
                f"unknown effect 'effects.{name}'; the catalogue has: {', '.join(CATALOGUE)}"
            )
        spec = CATALOGUE[name]
        if not isinstance(values, dict):
            raise ParameterError(f"'effects.{name}' must be a table of parameters")
        values = dict(values)
        instance = _instance(name, spec, values)
        where = f"effects.{name}" if instance is None else f"effects.{name}.{instance}"
        takes = ((spec.per,) if spec.per else ()) + spec.param_names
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
        return cls(name, tuple(out), instance)


def effects_from_table(table) -> tuple[Effect, ...]:
    """The effects of a parameter file's ``[effects]`` table, validated.

    Parameters
    ----------
    table : Mapping or None
        Effect name -> its table of parameters; a per-instance effect (``sensor_offset``,
        ``extra_term``, ...) takes one table or an array of them, one per channel
        (equation).  None (no ``[effects]`` table) is no effect.

    Returns
    -------
    tuple of Effect
        In the order of the table.

    Raises
    ------
    ParameterError
        For a table that is not one, an unknown effect or key, or a value that breaks its
        rule.

    Examples
    --------
    >>> from ifmdh_tf.physics.effects import effects_from_table
    >>> [e.key for e in effects_from_table({"sensor_offset": [
    ...     {"channel": "p_MPa", "offset": 0.1}, {"channel": "n_T_rpm", "offset": 2.0}]})]
    ['sensor_offset.p_MPa', 'sensor_offset.n_T_rpm']
    >>> effects_from_table(None)
    ()
    """
    from collections.abc import Mapping

    from ..errors import ParameterError

    table = table or {}
    if not isinstance(table, Mapping):
        raise ParameterError("'[effects]' must be a table of effect tables")
    out = []
    for name, v in table.items():
        spec = CATALOGUE.get(name)
        tables = list(v) if spec is not None and spec.per and isinstance(v, list | tuple) else [v]
        for tbl in tables:
            if not isinstance(tbl, Mapping):
                raise ParameterError(f"'effects.{name}' must be a table of parameters")
            out.append(Effect.create(name, dict(tbl)))
    return tuple(out)


_WHAT = {"channel": ("data-file output channel", "an output channel", "channels"),
         "equation": ("balance equation", "a balance equation", "equations")}  # fmt: skip


def _instance(name: str, spec: EffectSpec, values: dict) -> str | None:
    """Pop and check the ``channel`` / ``equation`` of a per-instance effect from ``values``
    (None for an effect that is not per instance)."""
    from ..errors import ParameterError

    if not spec.per:
        if "channel" in values:
            raise ParameterError(f"unknown key 'effects.{name}.channel'; effect '{name}' acts "
                                 "on every channel and takes no channel")  # fmt: skip
        return None
    kind = spec.per
    what, a_what, plural = _WHAT[kind]
    instance = values.pop(kind, None)
    if instance is None:
        raise ParameterError(f"missing key 'effects.{name}.{kind}' (the {what} it acts on: "
                             f"{', '.join(spec.instances)})")  # fmt: skip
    if instance not in spec.instances:
        raise ParameterError(f"'effects.{name}.{kind}' = {instance!r} is not {a_what}; "
                             f"{plural}: {', '.join(spec.instances)}")  # fmt: skip
    return instance
