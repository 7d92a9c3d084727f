"""The drive in the loop: inverter (and PI) around the 7-state plant, on the fast path.

The drive (the PI of :mod:`.controller`, if any, and the inverter of
:mod:`.inverter`) and the plant are one system of their sympy expressions: the
states ``z = (x, x_c)`` — the plant's seven and the drive's ``x_i`` and/or ``f_r`` —
and the signals ``(a, T_l, f_ff)``, where ``a`` is the speed set point ``n_T_ref``
[rpm] in closed loop or the commanded ``f_cmd`` [Hz] in open loop.  The supply
frequency ``f_s``, the drive's output, is computed first and feeds the plant's
equations (:ref:`model-equations`); the Jacobian is the chain rule
``∂ż/∂z + ∂ż/∂f_s · ∂f_s/∂z``, taken by sympy.  One function of each is generated
(:func:`ifmdh_tf.codegen.hoisted`) per model specialisation and drive structure (with
or without feedforward, the anti-windup, the limits and ramp), the gains and limits
being parameters, so a new controller or limit costs no generation; what depends on
the parameters alone is computed once per run.  LSODA (:func:`scipy.integrate.odeint`)
integrates it, exactly as the open-loop path does.  The feedforward depends on the
inputs only; it is evaluated on the input samples (and 16 points inside each segment
between input breakpoints) and interpolated linearly.

Examples
--------
>>> import numpy as np, pandas as pd, ifmdh_tf
>>> p = ifmdh_tf.presets.paper()
>>> t = np.linspace(0.0, 4.0, 401)
>>> T_l = np.where(t < 0.3, 50.0, 100.0)
>>> rec = pd.DataFrame({"time_s": t, "n_T_ref_rpm": 700.0, "T_l_Nm": T_l})
>>> c = ifmdh_tf.controller.Controller(K_p=0.003, K_i=0.08)
>>> out = ifmdh_tf.simulate(p, rec, controller=c)
>>> late = out["time_s"] >= 2.0
>>> bool(abs(out["n_T_rpm"][late].mean() - 700.0) < 3.0)   # the load step is rejected
True
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from functools import lru_cache
from types import SimpleNamespace

import numpy as np
import pandas as pd
import sympy as sp

from . import codegen, inverter, model
from .controller import F_FF, N_REF, OMEGA_T, X_I, Controller, load_controller, pi_equations
from .errors import DataError, SimulationError
from .records import InputSignal, SimulationResult, state_scale

__all__ = ["drive_code", "loop_code", "run_loop", "LoopResult", "closed_loop_system",
           "start_state"]  # fmt: skip

_RPM = 30 / math.pi
#: the drive's gains and limits, parameters of the generated loop code
DRIVE_PARAMS = ("K_p", "K_i", "T_t", "f_min", "f_max", "ramp")
_DRIVE_SYMBOLS = {k: sp.Symbol(f"drive__{k}", real=True) for k in DRIVE_PARAMS}


@lru_cache(maxsize=64)
def drive_code(ctrl: Controller | None, inv):
    """Generated ``(g, jac, names)`` of the drive: ``g(x_c, w) = [ẋ_c..., f_s]``.

    ``jac(x_c, w)`` is the Jacobian of ``g`` with respect to ``(x_c..., ω_T)``.

    Examples
    --------
    >>> from ifmdh_tf import loop
    >>> from ifmdh_tf.controller import Controller
    >>> g, jac, names = loop.drive_code(Controller(K_p=0.01, K_i=0.1, anti_windup="none"), None)
    >>> names, g([1.0], [100.0, 0.0, 0.0])
    (('x_i',), [10.0, 2.0])
    """
    if ctrl is None:
        a = inverter.F_CMD
        eq = inverter.equations(inv, a)
        states, rhs = list(eq.states), list(eq.rhs)
    else:
        a = N_REF
        dx, u = pi_equations(ctrl, inv)
        eq = inverter.equations(inv, u)
        states, rhs = [X_I, *eq.states], [dx, *eq.rhs]
    exprs = sp.Matrix([*rhs, eq.output])
    args = [states, [a, OMEGA_T, F_FF]]
    g = codegen.lambdify(args, list(exprs), vectorised=False)
    jac = codegen.lambdify(args, exprs.jacobian([*states, OMEGA_T]).tolist(), vectorised=False)
    return g, jac, tuple(str(s) for s in states)


def _structure(ctrl: Controller | None, inv) -> tuple:
    """What the loop's generated code depends on besides the model and the values:
    ``(closed, anti_windup, feedforward, limits)``, limits None, "clamp" or "ramp"."""
    limits = None if inv is None else ("ramp" if inv.ramp > 0 else "clamp")
    if ctrl is None:
        return (False, "none", False, limits)
    return (True, ctrl.anti_windup if inv is not None else "none", ctrl.feedforward, limits)


@dataclass(frozen=True)
class LoopCode:
    """Generated code of the plant with its drive, for one structure (see :func:`loop_code`).

    ``rhs(t, z, w, c)`` and ``jac(t, z, w, c)`` (nested lists) take the states ``z``
    (plant, then ``states``), the signals ``w = (a, T_l, f_ff)`` and the constants
    ``c = prep(p)[name]`` of the plant's parameter vector followed by the values of
    ``drive_params``; ``f_s(x_c, (a, ω_T, f_ff), d)`` is the supply frequency,
    vectorised, with ``d`` the drive's values.
    """

    rhs: object
    jac: object
    prep: object
    f_s: object
    states: tuple
    drive_params: tuple


def _drive_expressions(structure: tuple):
    """``(a, states, rhs, f_s, drive_params)`` of the drive with symbolic gains and limits."""
    closed, anti_windup, feedforward, limits = structure
    S = _DRIVE_SYMBOLS
    inv = None
    if limits is not None:
        inv = SimpleNamespace(f_min=S["f_min"], f_max=S["f_max"],
                              ramp=S["ramp"] if limits == "ramp" else 0)  # fmt: skip
    if closed:
        ctrl = SimpleNamespace(K_p=S["K_p"], K_i=S["K_i"], T_t=S["T_t"],
                               anti_windup=anti_windup, feedforward=feedforward)  # fmt: skip
        dx, u = pi_equations(ctrl, inv)
        eq = inverter.equations(inv, u)
        a, states, rhs = N_REF, [X_I, *eq.states], [dx, *eq.rhs]
    else:
        eq = inverter.equations(inv, inverter.F_CMD)
        a, states, rhs = inverter.F_CMD, list(eq.states), list(eq.rhs)
    used = set().union(eq.output.free_symbols, *(e.free_symbols for e in rhs))
    names = tuple(k for k in DRIVE_PARAMS if S[k] in used)
    return a, states, rhs, eq.output, names


@lru_cache(maxsize=32)
def loop_code(signature: tuple, structure: tuple) -> LoopCode:
    """The generated code of the loop for a model ``signature`` (:func:`ifmdh_tf.model.signature`)
    and a drive ``structure``, cached for the process.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf import loop, model
    >>> from ifmdh_tf.controller import Controller
    >>> p = ifmdh_tf.presets.paper().replace({"inverter.f_max": 45.0, "inverter.ramp": 50.0})
    >>> code = loop.loop_code(model.signature(p), loop._structure(Controller(K_p=0.01,
    ...                       K_i=0.1), p.inverter))
    >>> code.states, code.drive_params
    (('x_i', 'f_r'), ('K_p', 'K_i', 'f_min', 'f_max', 'ramp'))
    """
    m = model.specialise(*signature)
    a, xc, drive_rhs, out, names = _drive_expressions(structure)
    w_T, (f_s, T_l) = m.states[4], m.inputs
    on_plant = {OMEGA_T: w_T}
    f_of_z = out.subs(on_plant)
    F = sp.Matrix([*m.rhs, *(e.subs(on_plant) for e in drive_rhs)])
    Z = [*m.states, *xc]
    J = F.jacobian(Z) + F.jacobian([f_s]) * sp.Matrix([f_of_z]).jacobian(Z)
    drive_syms = [_DRIVE_SYMBOLS[k] for k in names]
    params = [*codegen.compiled(*signature).param_syms, *drive_syms]
    fns, prep = codegen.hoisted([m.t, Z, [a, T_l, F_FF]], {"rhs": list(F), "jac": J.tolist()},
                                params, let=[(f_s, f_of_z)])  # fmt: skip
    f_vec = codegen.lambdify([xc, [a, OMEGA_T, F_FF], drive_syms], out, vectorised=True)
    return LoopCode(fns["rhs"], fns["jac"], prep, f_vec, tuple(str(s) for s in xc), names)


def _bound_loop(params, ctrl: Controller | None):
    """``(code, rhs, jac, c, d)``: the loop's code with the parameter set's correction maps
    bound, its constants ``c`` and the drive's values ``d``."""
    inv = params.inverter
    bound = codegen.bind(params)
    code = loop_code(model.signature(params), _structure(ctrl, inv))
    src = {"K_p": ctrl, "K_i": ctrl, "T_t": ctrl, "f_min": inv, "f_max": inv, "ramp": inv}
    d = [float(getattr(src[k], k)) for k in code.drive_params]
    rhs, jac, prep = (bound.bind_function(fn, vectorised=False)
                      for fn in (code.rhs, code.jac, code.prep))  # fmt: skip
    try:
        c = prep(bound.p + d)
    except (OverflowError, ZeroDivisionError, ValueError) as exc:
        raise SimulationError(f"the model is not finite for these parameters: {exc}") from None
    return code, rhs, jac, c, d


class LoopResult(SimulationResult):
    """A simulated record of the drive with its inverter (and controller).

    As :class:`~ifmdh_tf.simulation.SimulationResult`; ``u[0]`` is the supply
    frequency the inverter feeds the motor, ``reference`` the input column that
    drove it (``n_T_ref_rpm`` or the commanded ``f_s_Hz``), ``x_c`` the drive states.
    """

    def __init__(self, params, t, x, u, y, stats, reference, ref_name, x_c, names):
        super().__init__(params, t, x, u, y, stats)
        self.reference = reference
        self.ref_name = ref_name
        self.x_c = x_c
        self.drive_states = names

    def to_dataframe(self) -> pd.DataFrame:
        df = super().to_dataframe()
        if self.ref_name == "n_T_ref_rpm":
            df.insert(1, "n_T_ref_rpm", self.reference)
        return df


def _inputs(inputs: pd.DataFrame, closed: bool):
    need = ("time_s", "n_T_ref_rpm" if closed else "f_s_Hz", "T_l_Nm")
    if not isinstance(inputs, pd.DataFrame):
        raise DataError("inputs must be a table (DataFrame)")
    for c in need:
        if c not in inputs.columns:
            what = " (the closed loop's output-speed set point)" if c == "n_T_ref_rpm" else ""
            raise DataError(f"inputs: missing column '{c}'{what}")
    arr = [np.asarray(inputs[c], float) for c in need]
    if not all(np.all(np.isfinite(a)) for a in arr):
        raise DataError(f"inputs: non-finite values in {', '.join(need)}")
    t = arr[0]
    if t.size < 2 or np.any(np.diff(t) <= 0):
        raise DataError("inputs: time_s must be strictly increasing with at least 2 samples")
    return t, arr[1], arr[2]


def _feedforward(params, ctrl, t, ref, T):
    """Feedforward f_ff(t) on the samples and inside each segment, as an InputSignal.

    Each point starts from the previous one's steady state; the record's excursions
    beyond the envelope are reported by the simulation itself, not per point.
    """
    from .setpoint import speed_point

    if ctrl is None or not ctrl.feedforward:
        return None
    sig = InputSignal(t, ref, T)
    grid = [sig.t[0]]
    for a, b in zip(sig.t[:-1], sig.t[1:], strict=True):
        grid.extend(np.linspace(a, b, 17)[1:].tolist())
    vals, f, x = [], None, None
    for tt in grid:
        n, TT = sig(tt)
        f, x = speed_point(params, n, TT, f0=f, x0=x, warn=False)
        vals.append(f)
    return InputSignal(np.array(grid), np.array(vals), np.zeros(len(grid)))


def _start(params, ctrl, ref0, T0, ff0):
    """Initial plant and drive states: the steady state of the first sample."""
    from .setpoint import speed_point
    from .steady import steady_state

    inv = params.inverter
    f_cmd, x0 = speed_point(params, ref0, T0) if ctrl is not None else (ref0, None)
    f0 = f_cmd if inv is None else min(max(f_cmd, inv.f_min), inv.f_max)
    if x0 is None or f0 != f_cmd:
        x0 = steady_state(params, f0, T0).x
    xc = [f0 - ff0] if ctrl is not None else []
    return list(np.asarray(x0, float)), xc + inverter.initial_state(inv, f0)


def _functions(rhs_fn, jac_fn, c, sig, ff):
    """odeint's ``(rhs(z, t), jac(z, t))`` of the generated loop code."""
    c_rhs, c_jac = c["rhs"], c["jac"]

    def rhs(z, t):
        w = sig(t)
        w.append(ff(t)[0] if ff is not None else 0.0)
        return rhs_fn(t, z.tolist(), w, c_rhs)

    def jac(z, t):
        w = sig(t)
        w.append(ff(t)[0] if ff is not None else 0.0)
        return jac_fn(t, z.tolist(), w, c_jac)

    return rhs, jac


def run_loop(params, inputs: pd.DataFrame, *, controller=None, rtol: float = 1e-6,
             atol=None, jit: bool | None = None) -> LoopResult:  # fmt: skip
    """Simulate the drive with its inverter limits, in open loop or under a controller.

    Parameters
    ----------
    params : Params
    inputs : DataFrame
        ``time_s``, ``T_l_Nm`` and ``n_T_ref_rpm`` (with a controller) or ``f_s_Hz``
        (the commanded frequency, open loop).
    controller : Controller or path, optional
    rtol, atol : float
        Solver tolerances (atol default: ``rtol`` times each state's scale).
    jit : bool, optional
        Run the generated code compiled by numba (:mod:`ifmdh_tf.jit`); default: the
        ``IFMDH_TF_JIT`` environment variable (off unless set to 1).

    Raises
    ------
    DataError, ParameterError, OperatingPointError, SimulationError
    """
    from scipy.integrate import odeint

    from . import jit as _jit
    from .records import _check_odeint

    if jit and not _jit.available():
        from .errors import ParameterError

        raise ParameterError("jit=True needs numba: pip install 'ifmdh_tf[jit]'")
    ctrl = load_controller(controller) if controller is not None else None
    t, ref, T = _inputs(inputs, ctrl is not None)
    tr = t - t[0]
    sig = InputSignal(tr, ref, T)
    ff = _feedforward(params, ctrl, tr, ref, T)
    code, rhs_fn, jac_fn, c, d = _bound_loop(params, ctrl)
    k = len(code.states)
    ff0 = ff(0.0)[0] if ff is not None else 0.0
    x0, xc0 = _start(params, ctrl, float(ref[0]), float(T[0]), ff0)
    compiled = None
    if _jit.enabled(jit):
        key = (model.signature(params), _structure(ctrl, params.inverter))
        compiled = _jit.loop_functions(code, key, model.signature(params)[1])
    if compiled is not None:
        rhs, jac = compiled
        args = _jit.loop_args(sig, ff, c)
    else:
        rhs, jac = _functions(rhs_fn, jac_fn, c, sig, ff)
        args = ()
    f_top = (
        float(np.max(np.abs(ref))) if ctrl is None else x0[0] * params.motor.pole_pairs / math.pi
    )
    sc = np.concatenate([state_scale(params, x0, max(f_top, 1.0)), np.full(k, max(f_top, 1.0))])
    atol = rtol * sc if atol is None else atol
    kw = {"tcrit": sig.kinks} if 0 < sig.kinks.size < 20000 else {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with np.errstate(all="ignore"):
            Z, info = odeint(rhs, np.array(x0 + xc0), tr, args=args, Dfun=jac, rtol=rtol,
                             atol=atol, full_output=True, mxstep=200000, **kw)  # fmt: skip
    _check_odeint(Z[:, :7], info, tr)
    Z = Z.T.copy()
    w = [sig.vector(tr)[0], Z[4], ff.vector(tr)[0] if ff is not None else np.zeros(tr.size)]
    f_s = np.broadcast_to(np.asarray(code.f_s(list(Z[7:]), w, d), float), tr.shape).copy()
    Y = codegen.bind(params).outputs(tr, Z[:7], np.array([f_s, T]))
    y = {name: Y[i] for i, name in enumerate(model.OUTPUT_NAMES)}
    how = "LSODA (odeint, numba)" if compiled is not None else "LSODA (odeint)"
    stats = {"method": f"{how}, drive in the loop", "nfev": int(info["nfe"][-1]),
             "njev": int(info["nje"][-1]), "nsteps": int(info["nst"][-1])}  # fmt: skip
    ref_name = "n_T_ref_rpm" if ctrl is not None else "f_s_cmd_Hz"
    return LoopResult(params, t, Z[:7], np.array([f_s, T]), y, stats, ref, ref_name, Z[7:],
                      code.states)  # fmt: skip


def closed_loop_system(params, controller, *, name: str = "closed_loop"):
    """Plant, PI (with anti-windup), inverter and feedforward as one ``control`` interconnection.

    Inputs ``n_T_ref`` [rpm] and ``T_l`` [N·m]; outputs the plant's outputs (SI) and
    ``f_s`` [Hz].  The same equations as the fast path of :func:`run_loop`, evaluated by
    python-control (much slower); for a user's own interconnections the pieces are
    :func:`ifmdh_tf.plant`, :func:`ifmdh_tf.controller.pi_system`,
    :func:`ifmdh_tf.inverter.inverter_system` and
    :func:`ifmdh_tf.controller.feedforward_system`.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf import loop
    >>> from ifmdh_tf.controller import Controller
    >>> p = ifmdh_tf.presets.paper().replace({"inverter.f_max": 45.0})
    >>> sys = loop.closed_loop_system(p, Controller(K_p=0.003, K_i=0.08))
    >>> sys.input_labels, sys.nstates
    (['n_T_ref', 'T_l'], 8)
    """
    import control as ct

    from .controller import feedforward_system, pi_system
    from .plant_system import plant

    ctrl = load_controller(controller)
    parts = [plant(params), pi_system(params, ctrl), inverter.inverter_system(params)]
    if ctrl.feedforward:
        parts.append(feedforward_system(params))
    outputs = [*model.OUTPUT_NAMES, "f_s"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return ct.interconnect(parts, inputs=["n_T_ref", "T_l"], outputs=outputs, name=name)


def start_state(params, controller, n_T_ref: float, T_l: float) -> np.ndarray:
    """State of :func:`closed_loop_system` at rest at ``(n_T_ref, T_l)`` (plant, x_i, f_r).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf import loop
    >>> from ifmdh_tf.controller import Controller
    >>> loop.start_state(ifmdh_tf.presets.paper(), Controller(K_p=0.003, K_i=0.08),
    ...                  700.0, 50.0).shape
    (8,)
    """
    from .controller import steady_frequency

    ctrl = load_controller(controller)
    ff0 = steady_frequency(params, n_T_ref, T_l) if ctrl.feedforward else 0.0
    x0, xc = _start(params, ctrl, n_T_ref, T_l, ff0)
    return np.array(x0 + xc)
