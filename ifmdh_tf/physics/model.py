"""The symbolic model: :ref:`model-equations` written once, in sympy.

Everything numeric in the toolbox is generated from the expressions built here:
the 7-state right-hand side and its Jacobians (:mod:`.codegen`), the steady-state
equations, the H-blocks of Figure 2 (:mod:`ifmdh_tf.blocks.hblocks`) and the parameter
sensitivities used by identification and diagnosis.

States ``x = (ω_e, ω_p, θ_1, ω_m, ω_T, θ_2, P)``, inputs ``u = (f_s, T_l)``,
time ``t`` (seconds from the first sample; only the time-varying effects use
it).  The model is built with every catalogue effect present; :func:`specialise`
removes the inactive ones (their size parameters at their neutral values) and the
absent correction maps, so the generated code for a nominal model carries no
dead terms.

Examples
--------
>>> from ifmdh_tf.physics import model
>>> m = model.specialise(())
>>> [str(s) for s in m.states]
['omega_e', 'omega_p', 'theta_1', 'omega_m', 'omega_T', 'theta_2', 'P']
>>> sorted(str(s) for s in m.rhs[2].free_symbols)
['i_d', 'omega_e', 'omega_p']
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache, lru_cache

import sympy as sp

from . import hydraulic_motor, line, load, mechanics, motor, pump
from .effects import CHANNEL_NAMES, EQUATION_NAMES, EXTRA_TERM_FUNCTIONS, effect_keys, spec_of

# the functions with hand-given derivatives, re-exported (model.ssqrt, model.step, ...)
from .functions import (  # noqa: F401
    C_m,
    C_m_dP,
    C_m_dw,
    C_p,
    C_p_dP,
    C_p_dw,
    absd,
    pospart,
    qabs,
    qround,
    quantise,
    ssqrt,
    ssqrt_d,
    step,
)

# the names and units live in .names (no sympy), for the numeric code; re-exported here
from .names import CHANNELS, INPUT_NAMES, OUTPUT_NAMES, STATE_NAMES, SWITCHES
from .names import signature as signature

__all__ = [
    "STATE_NAMES",
    "INPUT_NAMES",
    "OUTPUT_NAMES",
    "CHANNELS",
    "PARAM_KEYS",
    "SWITCHES",
    "SymbolicModel",
    "full_model",
    "specialise",
    "symbol",
    "key_of",
    "frozen_model",
    "steady_equations",
    "extra_term_basis",
    "EQUATION_SPEED",
]

# dotted parameter key -> symbol name (the H-block names of the paper where it has one)
_PHYSICAL = {
    "motor.phases": "m",
    "motor.pole_pairs": "n_p",
    "motor.R_s": "R_s",
    "motor.R_r": "R_r",
    "motor.X_ls": "X_ls",
    "motor.X_lr": "X_lr",
    "motor.U_rated": "U_rated",
    "motor.f_rated": "f_rated",
    "motor.U_boost": "U_boost",
    "motor.field_weakening": "fw",
    "motor.J_e": "J_e",
    "motor.B_e": "B_e",
    "drive.i_d": "i_d",
    "coupling_pump.K_p": "K_p",
    "coupling_pump.C_p": "C_cp",
    "pump.D_p": "D_p",
    "pump.J_p": "J_p",
    "pump.B_p": "B_p",
    "pump.C_wp": "C_wp",
    "pump.C_pp": "C_pp",
    "pump.z_p": "z_p",
    "pump.V_dead": "V_dead",
    "pump.E_oil": "E_oil",
    "pump.P_0": "P_0",
    "line.V": "V",
    "line.E_eff": "E_eff",
    "relief_valve.P_crack": "P_crack",
    "relief_valve.K": "K_r",
    "hydraulic_motor.D_m": "D_m",
    "hydraulic_motor.J_m": "J_m",
    "hydraulic_motor.B_m": "B_m",
    "hydraulic_motor.C_wm": "C_wm",
    "hydraulic_motor.C_pm": "C_pm",
    "reducer.ratio": "r",
    "reducer.efficiency": "eta",
    "coupling_load.K_m": "K_m",
    "coupling_load.C_m": "C_cm",
    "load.J_T": "J_T",
    "load.B_T": "B_T",
    "load.law": "passive",
    "load.omega_s": "omega_sT",
}
_POSITIVE = {
    "m", "n_p", "R_r", "U_rated", "f_rated", "J_e", "i_d", "K_p", "D_p", "J_p", "z_p", "E_oil",
    "V", "E_eff", "D_m", "J_m", "r", "eta", "K_m", "J_T", "omega_sT",
}  # fmt: skip


assert tuple(CHANNELS) == CHANNEL_NAMES  # the per-channel effects name these channels
_EFFECT_KEYS = {
    f"effects.{e}.{p.name}": f"{e.replace('.', '__')}__{p.name}"
    for e in effect_keys()
    for p in spec_of(e).params
}
#: every scalar parameter key the symbolic model knows, physical first
PARAM_KEYS = tuple(_PHYSICAL) + tuple(_EFFECT_KEYS)
_KEY_TO_NAME = {**_PHYSICAL, **_EFFECT_KEYS}
_NAME_TO_KEY = {v: k for k, v in _KEY_TO_NAME.items()}


@cache
def symbol(name_or_key: str) -> sp.Symbol:
    """The sympy symbol of a parameter (dotted key or symbol name), state, input or ``t``/``s``."""
    name = _KEY_TO_NAME.get(name_or_key, name_or_key)
    if name in _POSITIVE or name in ("t", "s_abs"):
        return sp.Symbol(name, positive=True)
    return sp.Symbol(name, real=True)


def key_of(sym: sp.Symbol) -> str | None:
    """Dotted parameter key of a parameter symbol (None for states, inputs, t).

    Examples
    --------
    >>> from ifmdh_tf.physics import model
    >>> model.key_of(model.symbol("pump.C_pp"))
    'pump.C_pp'
    """
    return _NAME_TO_KEY.get(sym.name)


#: balance equation -> its speed state, the ω of its ``extra_term`` (the line: the pump's)
EQUATION_SPEED = {"e_motor": "omega_e", "pump": "omega_p", "line": "omega_p",
                  "hydraulic_motor": "omega_m", "load": "omega_T"}  # fmt: skip


def extra_term_basis(omega, P, t, frequency) -> dict:
    """The library of the ``extra_term`` effect: coefficient name -> sympy function.

    The one definition of the library: the model multiplies each by its coefficient, and
    the diagnosis' term proposal (:mod:`ifmdh_tf.diagnosis.propose`) regresses on these
    functions evaluated along a trajectory.  ``tanh(ω)`` is ``tanh(ω/1 rad/s)``.

    Examples
    --------
    >>> import sympy as sp
    >>> from ifmdh_tf.physics import model
    >>> w, P, t, f = sp.symbols("omega P t f", real=True)
    >>> b = model.extra_term_basis(w, P, t, f)
    >>> list(b)[:4], b["c_sin"]
    (['c_const', 'c_omega', 'c_omega_abs', 'c_tanh'], sin(2*pi*f*t))
    """
    basis = {
        "c_const": sp.Integer(1),
        "c_omega": omega,
        "c_omega_abs": qabs(omega),
        "c_tanh": sp.tanh(omega),
        "c_P": P,
        "c_sqrtP": ssqrt(P),
        "c_omega_P": omega * P,
        "c_sin": sp.sin(2 * sp.pi * frequency * t),
        "c_cos": sp.cos(2 * sp.pi * frequency * t),
    }
    assert tuple(basis) == tuple(EXTRA_TERM_FUNCTIONS)  # the catalogue names these
    return basis


# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SymbolicModel:
    """The model's expressions for one set of active effects.

    Attributes
    ----------
    states, inputs : tuple of Symbol
    t : Symbol
    rhs : sympy.Matrix
        ẋ = f(t, x, u, θ), shape (7, 1).
    outputs : dict
        SI output name -> expression h(t, x, u, θ) (``P`` is what the pressure sensor reads).
    parts : dict
        Named intermediate expressions (T_e, Q_p, Q_m, G1, G2, P_pump, ...).
    effects : tuple of str
        Active effects.
    maps : tuple of bool
        Whether the pump / motor correction maps are present.

    Examples
    --------
    >>> from ifmdh_tf.physics import model
    >>> m = model.specialise(("coulomb_friction_pump",))
    >>> m.effects
    ('coulomb_friction_pump',)
    >>> "effects.coulomb_friction_pump.T_c" in m.parameter_keys
    True
    """

    states: tuple
    inputs: tuple
    t: sp.Symbol
    rhs: sp.Matrix
    outputs: dict
    parts: dict
    effects: tuple
    maps: tuple

    @property
    def parameters(self) -> tuple:
        """Parameter symbols the expressions use, in :data:`PARAM_KEYS` order."""
        used = set()
        for e in list(self.rhs) + list(self.outputs.values()):
            used |= e.free_symbols
        return tuple(symbol(k) for k in PARAM_KEYS if symbol(k) in used)

    @property
    def parameter_keys(self) -> tuple:
        return tuple(key_of(s) for s in self.parameters)

    @property
    def time_varying(self) -> bool:
        return any(self.t in e.free_symbols for e in self.rhs)


def _p(name):
    return symbol(name)


@lru_cache(maxsize=1)
def full_model() -> SymbolicModel:
    """The model with every catalogue effect and both correction maps present."""
    return _build({})


@lru_cache(maxsize=1)
def frozen_model() -> SymbolicModel:
    """The nominal model with the motor torque and the pressure link's time-varying parameters
    frozen into plain symbols: ``T_e``, ``G_1`` (compression loss), ``C_p_flow`` and
    ``C_m_flow`` (the correction flows).  This is the form the paper Laplace-transforms
    into Eqs. (10)-(14); :mod:`ifmdh_tf.blocks.hblocks` derives the H-blocks from it.
    """
    m = _build(
        {
            "T_e": sp.Symbol("T_e", real=True),
            "G1": sp.Symbol("G_1", real=True),
            "C_p": sp.Symbol("C_p_flow", real=True),
            "C_m": sp.Symbol("C_m_flow", real=True),
        }
    )
    subs = _neutral_subs(())
    subs[symbol("relief_valve.K")] = 0  # the paper's H-blocks have no relief valve,
    subs[symbol("load.law")] = 0  # a signed load torque
    subs[symbol("coupling_pump.C_p")] = 0  # and undamped couplings
    subs[symbol("coupling_load.C_m")] = 0
    return SymbolicModel(
        states=m.states, inputs=m.inputs, t=m.t, rhs=m.rhs.subs(subs),
        outputs={k: v.subs(subs) for k, v in m.outputs.items()},
        parts={k: v.subs(subs) for k, v in m.parts.items()}, effects=(), maps=(True, True),
    )  # fmt: skip


def _build(frozen: dict) -> SymbolicModel:
    """Assemble :ref:`model-equations` from the physics modules; ``frozen`` replaces named parts."""
    t = symbol("t")
    w_e, w_p, th1, w_m, w_T, th2, P = (symbol(n) for n in STATE_NAMES)
    f_s, T_l = (symbol(n) for n in INPUT_NAMES)
    E = {k: symbol(k) for k in _EFFECT_KEYS}

    def eff(name, par):
        return E[f"effects.{name}.{par}"]

    # --- motor, Eq. (1); rotor_heating changes R_r with time --------------------------------
    R_r = _p("R_r") * (
        1 + eff("rotor_heating", "gain") * (1 - sp.exp(-t / eff("rotor_heating", "tau")))
    )
    T_e = frozen.get("T_e") or motor.torque(
        w_e, f_s, m=_p("m"), n_p=_p("n_p"), R_s=_p("R_s"), R_r=R_r, X_ls=_p("X_ls"),
        X_lr=_p("X_lr"), U_rated=_p("U_rated"), f_rated=_p("f_rated"), U_boost=_p("U_boost"),
        field_weakening=_p("fw"),
    )  # fmt: skip

    # --- flows, Eqs. (6)-(8) -----------------------------------------------------------------
    drift = 1 + eff("leakage_drift", "rate") * t
    G1 = frozen.get("G1") or pump.compression_loss(
        P, z_p=_p("z_p"), V_dead=_p("V_dead"), E_oil=_p("E_oil"), P_0=_p("P_0")
    )
    D_p_flow = _p("D_p") * (1 - eff("displacement_loss", "k") * P)
    corr_p = frozen.get("C_p") or C_p(w_p, P)
    corr_m = frozen.get("C_m") or C_m(w_m, P)
    Q_p = pump.outlet_flow(
        w_p, P, D_p_flow=D_p_flow, G1=G1, C_wp=_p("C_wp"), C_pp=_p("C_pp") * drift, C_p=corr_p
    )
    Q_m = hydraulic_motor.inlet_flow(
        w_m, P, D_m=_p("D_m"), C_wm=_p("C_wm"), C_pm=_p("C_pm") * drift, C_m=corr_m
    )
    Q_turb = eff("turbulent_leakage", "k") * ssqrt(P)
    Q_r = line.relief_flow(P, P_crack=_p("P_crack"), K=_p("K_r"), pospart=pospart)
    G2 = line.capacitance(V=_p("V"), E_eff=_p("E_eff")) * (
        1 + eff("air_compliance", "ratio") * sp.exp(-pospart(P) / eff("air_compliance", "P_air"))
    )
    P_pump = P + eff("line_pressure_drop", "k") * qabs(Q_p)

    # --- mechanics, Eqs. (2)-(5) ---------------------------------------------------------------
    T_fp = eff("coulomb_friction_pump", "T_c") * sp.tanh(
        w_p / eff("coulomb_friction_pump", "omega_s")
    )
    T_fm = eff("coulomb_friction_motor", "T_c") * sp.tanh(
        w_m / eff("coulomb_friction_motor", "omega_s")
    )
    # --- user terms: an added torque (N·m) per torque balance, an added flow (m³/s) into the line
    speeds = {"omega_e": w_e, "omega_p": w_p, "omega_m": w_m, "omega_T": w_T}
    X = {}
    for eq in EQUATION_NAMES:
        k = f"extra_term.{eq}"
        basis = extra_term_basis(speeds[EQUATION_SPEED[eq]], P, t, eff(k, "frequency"))
        X[eq] = sp.Add(*(eff(k, c) * phi for c, phi in basis.items()))
    # --- couplings (K·θ + C·θ̇) and the load law (signed T_l, or a brake) ---------------------
    dth1 = mechanics.pump_coupling_twist_rate(w_e, w_p, i_d=_p("i_d"))
    dth2 = mechanics.load_coupling_twist_rate(w_m, w_T, r=_p("r"))
    c1 = dict(C_p=_p("C_cp"), twist_rate=dth1)
    c2 = dict(C_m=_p("C_cm"), twist_rate=dth2)
    T_load = load.load_torque(T_l, w_T, passive=_p("passive"), omega_s=_p("omega_sT"),
                              tanh=sp.tanh)  # fmt: skip
    rhs = sp.Matrix(
        [
            # the user terms enter as an added drive torque, a negative friction or load
            # torque, a negative flow loss
            mechanics.emotor_acceleration(T_e + X["e_motor"], w_e, th1, J_e=_p("J_e"),
                                          B_e=_p("B_e"), K_p=_p("K_p"), i_d=_p("i_d"), **c1),
            pump.acceleration(th1, w_p, P_pump, K_p=_p("K_p"), J_p=_p("J_p"), B_p=_p("B_p"),
                              D_p=_p("D_p"), T_friction=T_fp - X["pump"], **c1),
            dth1,
            hydraulic_motor.acceleration(P, w_m, th2, D_m=_p("D_m"), J_m=_p("J_m"),
                                         B_m=_p("B_m"), K_m=_p("K_m"), r=_p("r"),
                                         eta=_p("eta"), T_friction=T_fm - X["hydraulic_motor"],
                                         **c2),
            load.acceleration(th2, w_T, T_load - X["load"], K_m=_p("K_m"), J_T=_p("J_T"),
                              B_T=_p("B_T"), **c2),
            dth2,
            line.pressure_rate(Q_p, Q_m, G2=G2, Q_extra=Q_turb + Q_r - X["line"]),
        ]
    )  # fmt: skip
    outputs = {
        "omega_e": w_e,
        "omega_p": w_p,
        "omega_m": w_m,
        "omega_T": w_T,
        "P": P_pump,
        "T_e": T_e,
        "Q_p": Q_p,
        "Q_m": Q_m,
        "T_sh": mechanics.shaft_torque(th1, K_p=_p("K_p"), **c1),
    }
    # --- sensor faults: the channel reads (1 + gain)·y + offset (offset in the file unit) --------
    for ch, (si, factor) in CHANNELS.items():
        g, off = eff(f"sensor_gain.{ch}", "gain"), eff(f"sensor_offset.{ch}", "offset")
        outputs[si] = (1 + g) * outputs[si] + off / sp.Float(factor)
    parts = {
        "T_e": T_e, "Q_p": Q_p, "Q_m": Q_m, "G1": G1, "G2": G2, "P_pump": P_pump,
        "Q_turb": Q_turb, "T_fp": T_fp, "T_fm": T_fm, "Q_r": Q_r, "T_load": T_load,
        **{f"extra_term.{eq}": X[eq] for eq in EQUATION_NAMES},
    }  # fmt: skip
    return SymbolicModel(
        states=(w_e, w_p, th1, w_m, w_T, th2, P),
        inputs=(f_s, T_l),
        t=t,
        rhs=rhs,
        outputs=outputs,
        parts=parts,
        effects=effect_keys(),
        maps=(True, True),
    )


def _neutral_subs(active: tuple) -> dict:
    subs = {}
    for key in effect_keys():
        if key not in active:
            for size in spec_of(key).sizes:
                subs[symbol(f"effects.{key}.{size}")] = 0
    return subs


@lru_cache(maxsize=64)
def specialise(effects: tuple = (), maps: tuple = (False, False)) -> SymbolicModel:
    """The model with only ``effects`` active and the given correction maps present.

    Parameters
    ----------
    effects : tuple of str
        Active effect keys (any order; ``sensor_delay`` changes no equation; a per-channel
        effect as ``NAME.CHANNEL``, e.g. ``sensor_offset.p_MPa``, a per-equation one as
        ``NAME.EQUATION``, e.g. ``extra_term.load``).
    maps : (bool, bool)
        Whether the pump and motor correction maps are present.
    """
    unknown = set(effects) - set(effect_keys())
    if unknown:
        raise ValueError(f"unknown effects {sorted(unknown)}")
    effects = tuple(e for e in effect_keys() if e in effects)
    full = full_model()
    subs = _neutral_subs(effects)

    def fix(e):
        e = e.xreplace(subs)  # the same expressions as subs() here, in a thousandth of the time
        if not maps[0]:
            e = e.replace(C_p, lambda *a: sp.Integer(0))
        if not maps[1]:
            e = e.replace(C_m, lambda *a: sp.Integer(0))
        return e

    return SymbolicModel(
        states=full.states,
        inputs=full.inputs,
        t=full.t,
        rhs=full.rhs.applyfunc(fix),
        outputs={k: fix(v) for k, v in full.outputs.items()},
        parts={k: fix(v) for k, v in full.parts.items()},
        effects=effects,
        maps=tuple(bool(m) for m in maps),
    )


@lru_cache(maxsize=64)
def steady_equations(effects: tuple = (), maps: tuple = (False, False)):
    """Steady-state equations reduced to the unknowns (ω_e, ω_m, P), at t = 0.

    The kinematic equations give ω_p = i_d·ω_e and ω_T = ω_m/r; the pump and load
    balances are linear in θ_1 and θ_2 and are solved for them.  What remains are
    the e-motor torque balance, the hydraulic-motor torque balance and the flow
    balance of the line.

    Returns
    -------
    unknowns : tuple of Symbol
    residual : sympy.Matrix, shape (3, 1)
    back : dict
        Expressions of every state in terms of the unknowns.
    """
    m = specialise(effects, maps)
    f = m.rhs.subs(m.t, 0)
    w_e, w_p, th1, w_m, w_T, th2, P = m.states
    idx = {s: i for i, s in enumerate(m.states)}
    sol: dict = {}
    for eq_state, var in ((th1, w_p), (th2, w_T), (w_p, th1), (w_T, th2)):
        eq = f[idx[eq_state]].subs(sol)
        a = sp.diff(eq, var)
        if sp.diff(a, var) != 0:
            raise AssertionError(f"steady equation of {eq_state} is not linear in {var}")
        b = eq.subs(var, 0)
        val = -b / a
        sol = {k: v.subs(var, val) for k, v in sol.items()}
        sol[var] = val
    residual = sp.Matrix([f[idx[s]].subs(sol) for s in (w_e, w_m, P)])
    back = {s: sol.get(s, s) for s in m.states}
    return (w_e, w_m, P), residual, back
