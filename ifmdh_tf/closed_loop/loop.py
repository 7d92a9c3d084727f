"""The drive in the loop: inverter (and PI) around the 7-state plant, on the fast path.

The drive (the PI of :mod:`.controller`, if any, and the inverter of
:mod:`.inverter`) and the plant run as one system: the states ``z = (x, x_c)`` — the
plant's seven and the drive's ``x_i`` and/or ``f_r`` — under the signals
``(a, T_l, f_ff)``, where ``a`` is the speed set point ``n_T_ref`` [rpm] in closed loop
or the commanded ``f_cmd`` [Hz] in open loop.  One generated function gives the
right-hand side, the supply frequency being computed first and feeding the plant's
equations, and one its exact Jacobian (:mod:`.loopgen`); LSODA
(:func:`scipy.integrate.odeint`) integrates it, exactly as the open-loop path does.
The run starts from the steady state of the first sample
(:func:`ifmdh_tf.closed_loop.setpoint.speed_point` in closed loop).  The feedforward depends on
the inputs only; it is evaluated on the input samples (and 16 points inside each
segment between input breakpoints) and interpolated linearly.

Examples
--------
>>> import numpy as np, pandas as pd, ifmdh_tf
>>> p = ifmdh_tf.presets.paper()
>>> t = np.linspace(0.0, 4.0, 401)
>>> T_l = np.where(t < 0.3, 50.0, 100.0)
>>> rec = pd.DataFrame({"time_s": t, "n_T_ref_rpm": 700.0, "T_l_Nm": T_l})
>>> c = ifmdh_tf.closed_loop.controller.Controller(K_p=0.003, K_i=0.08)
>>> out = ifmdh_tf.simulate(p, rec, controller=c)
>>> late = out["time_s"] >= 2.0
>>> bool(abs(out["n_T_rpm"][late].mean() - 700.0) < 3.0)   # the load step is rejected
True
"""

from __future__ import annotations

import warnings
from functools import lru_cache

import numpy as np
import pandas as pd
import sympy as sp

from ..errors import DataError
from ..numeric import codegen
from ..numeric.integration import loop_scale, solve_loop
from ..numeric.results import InputSignal, LoopResult
from ..parameters.plausibility import check_load_torque
from ..physics import model
from . import inverter, loopgen
from .controller import (
    F_FF,
    N_REF,
    OMEGA_T,
    X_I,
    Controller,
    check_limits,
    load_controller,
    pi_equations,
)

__all__ = ["drive_code", "run_loop", "LoopResult", "closed_loop_system", "start_state",
           "true_speed"]  # fmt: skip

_OMEGA_T = model.OUTPUT_NAMES.index("omega_T")


@lru_cache(maxsize=64)
def drive_code(ctrl: Controller | None, inv):
    """Generated ``(g, jac, names)`` of the drive: ``g(x_c, w) = [ẋ_c..., f_s]``.

    ``jac(x_c, w)`` is the Jacobian of ``g`` with respect to ``(x_c..., ω_T)``.

    Examples
    --------
    >>> from ifmdh_tf.closed_loop import loop
    >>> from ifmdh_tf.closed_loop.controller import Controller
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

    if ctrl is None or not ctrl.feedforward:
        return None
    sig = InputSignal(t, ref, T)
    grid = [sig.t[0]]
    for a, b in zip(sig.t[:-1], sig.t[1:], strict=True):
        grid.extend(np.linspace(a, b, 17)[1:].tolist())
    vals, f, x = [], None, None
    for tt in grid:
        n, TT = sig(tt)
        f, x = _speed_point(params, n, TT, f0=f or None, x0=x, warn=False)
        vals.append(f)
    return InputSignal(np.array(grid), np.array(vals), np.zeros(len(grid)))


def true_speed(params, reading: float) -> float:
    """The output speed [rpm] whose ``n_T_rpm`` reading (``sensor_gain``, ``sensor_offset``)
    is ``reading`` [rpm]: where a controller holding that reading holds the drive.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop import loop
    >>> p = ifmdh_tf.presets.paper().replace({"effects.sensor_gain.n_T_rpm.gain": 0.05})
    >>> round(loop.true_speed(p, 735.0), 9)
    700.0
    """
    g, off = params.effect("sensor_gain.n_T_rpm"), params.effect("sensor_offset.n_T_rpm")
    gain = g["gain"] if g is not None else 0.0
    return (reading - (off["offset"] if off is not None else 0.0)) / (1.0 + gain)


def _speed_point(params, n_T: float, T_l: float, **kw):
    """:func:`~ifmdh_tf.closed_loop.setpoint.speed_point`, or standstill (0 Hz, every state
    0) for a speed set to 0 rpm at no load."""
    from .setpoint import speed_point

    if n_T == 0.0 and T_l == 0.0:
        return 0.0, np.zeros(7)
    return speed_point(params, n_T, T_l, **kw)


def _start(params, ctrl, ref0, T0, ff0):
    """Initial plant and drive states: the steady state of the first sample (in closed
    loop, where the speed sensor reads the set point)."""
    from ..analysis.steady import steady_state

    inv = params.inverter
    if ctrl is not None:
        f_cmd, x0 = _speed_point(params, true_speed(params, ref0), T0)
    else:
        f_cmd, x0 = ref0, None
    f0 = inverter.clamped(inv, f_cmd)
    if (x0 is None or f0 != f_cmd) and f0 == 0.0 and T0 == 0.0:
        x0 = np.zeros(7)  # at rest: the drive at standstill
    elif x0 is None or f0 != f_cmd:
        x0 = steady_state(params, f0, T0).x
    xc = [f0 - ff0] if ctrl is not None else []
    if ctrl is not None and ctrl.filter_tau is not None and ctrl.sample_time is None:
        from .sampled import reading_function  # the filter starts at rest on the reading

        xc.append(reading_function(params)(float(x0[4])))
    return list(np.asarray(x0, float)), xc + inverter.initial_state(inv, f0)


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
        Run the whole integration in compiled code (:mod:`ifmdh_tf.numeric.solver`: Rodas4
        with the loop's generated code, compiled by numba); a model with correction maps runs
        on the plain path, with the reason in ``stats["note"]``.  Default: the
        ``IFMDH_TF_JIT`` environment variable (off unless set to 1).

    Raises
    ------
    DataError, ParameterError, OperatingPointError, SimulationError
    """
    from ..errors import ParameterError
    from ..numeric import jit as _jit

    if jit and not _jit.available():
        raise ParameterError("jit=True needs numba: pip install 'ifmdh_tf[jit]'")
    ctrl = load_controller(controller) if controller is not None else None
    check_limits(params, ctrl)
    delay = _delay(params, ctrl)
    t, ref, T = _inputs(inputs, ctrl is not None)
    check_load_torque(params, T, what="T_l_Nm")
    tr = t - t[0]
    sig = InputSignal(tr, ref, T)
    ff = _feedforward(params, ctrl, tr, ref, T)
    ff0 = ff(0.0)[0] if ff is not None else 0.0
    x0, xc0 = _start(params, ctrl, float(ref[0]), float(T[0]), ff0)
    if ctrl is not None and ctrl.sample_time is not None:
        return _sampled(params, ctrl, t, tr, sig, ff, x0, xc0, rtol, atol, delay,
                        _jit.enabled(jit))  # fmt: skip
    code, rhs_fn, jac_fn, c, d = loopgen.bound_loop(params, ctrl)
    sc = loop_scale(params, x0, len(code.states), f_cmd=ref if ctrl is None else None)
    atol = rtol * sc if atol is None else atol
    t_eval = np.union1d(tr, np.clip(tr - delay, 0.0, None)) if delay > 0 else tr
    maps = any(model.signature(params)[1])
    Z, stats = solve_loop(code, rhs_fn, jac_fn, c, np.array(x0 + xc0), t_eval, sig, ff, rtol,
                          atol, jit=_jit.enabled(jit), maps=maps)  # fmt: skip
    stats["method"] += ", drive in the loop"
    bound = codegen.bind(params)
    Tv = sig.vector(t_eval)[1]
    w_read = bound.outputs(t_eval, Z[:7], np.array([np.zeros(t_eval.size), Tv]))[_OMEGA_T]
    w = [sig.vector(t_eval)[0], w_read, ff.vector(t_eval)[0] if ff is not None else 0 * Tv]
    f_s = np.broadcast_to(np.asarray(code.f_s(list(Z[7:]), w, d), float), t_eval.shape).copy()
    Y = bound.outputs(t_eval, Z[:7], np.array([f_s, Tv]))
    if delay > 0:  # the sensors read the outputs of delay earlier
        now = np.searchsorted(t_eval, tr)
        Y = Y[:, np.searchsorted(t_eval, np.clip(tr - delay, 0.0, None))]
        Z, f_s = Z[:, now], f_s[now]
    y = {name: Y[i] for i, name in enumerate(model.OUTPUT_NAMES)}
    ref_name = "n_T_ref_rpm" if ctrl is not None else "f_s_cmd_Hz"
    return LoopResult(params, t, Z[:7], np.array([f_s, T]), y, stats, ref, ref_name, Z[7:],
                      code.states)  # fmt: skip


def _sampled(params, ctrl, t, tr, sig, ff, x0, xc0, rtol, atol, delay, jit):
    """:func:`run_loop` for a sampled controller (:mod:`.sampled`)."""
    from .sampled import run_sampled, snap

    ref, T = sig.vector(tr)
    at_now, at_read = snap(tr), snap(np.clip(tr - delay, 0.0, None))  # as the grid holds them
    grid, Zs, f_s, U, XI, stats = run_sampled(params, ctrl, tr, ref, T, ff, x0, xc0, rtol=rtol,
                                              atol=atol, delay=delay, jit=jit)  # fmt: skip
    if delay == 0.0 and grid.size == tr.size:  # the grid is the record's times
        now = past = slice(None)
        Tp = T
    else:
        now, past = np.searchsorted(grid, at_now), np.searchsorted(grid, at_read)
        Tp = sig.vector(grid[past])[1]
    Y = codegen.bind(params).outputs(grid[past], Zs[:7, past], np.array([f_s[past], Tp]))
    y = {name: Y[i] for i, name in enumerate(model.OUTPUT_NAMES)}
    xc = np.vstack([XI[now], Zs[7:, now]])
    names = ("x_i", *(("f_r",) if Zs.shape[0] > 7 else ()))
    res = LoopResult(params, t, Zs[:7, now], np.array([f_s[now], T]), y, stats, ref,
                     "n_T_ref_rpm", xc, names)  # fmt: skip
    res.command = U[now]
    return res


def _delay(params, ctrl) -> float:
    """The sensors' delay [s]; refused under a continuous controller (one line)."""
    eff = params.effect("sensor_delay")
    if eff is None:
        return 0.0
    if ctrl is not None and ctrl.sample_time is None:
        from ..errors import ParameterError

        raise ParameterError(
            "sensor_delay under a continuous controller is not simulated (the controller "
            "would act on a delayed reading); give the controller a sample_time, or remove "
            "effects.sensor_delay"
        )
    return float(eff["delay"])


def closed_loop_system(params, controller, *, name: str = "closed_loop"):
    """Plant, PI (with anti-windup), inverter and feedforward as one ``control`` interconnection.

    Inputs ``n_T_ref`` [rpm] and ``T_l`` [N·m]; outputs the plant's outputs (SI) and
    ``f_s`` [Hz].  The same equations as the fast path of :func:`run_loop`, evaluated by
    python-control (much slower); for a user's own interconnections the pieces are
    :func:`ifmdh_tf.plant`, :func:`ifmdh_tf.closed_loop.controller.pi_system`,
    :func:`ifmdh_tf.closed_loop.inverter.inverter_system` and
    :func:`ifmdh_tf.closed_loop.controller.feedforward_system`.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop import loop
    >>> from ifmdh_tf.closed_loop.controller import Controller
    >>> p = ifmdh_tf.presets.paper().replace({"inverter.f_max": 45.0})
    >>> sys = loop.closed_loop_system(p, Controller(K_p=0.003, K_i=0.08))
    >>> sys.input_labels, sys.nstates
    (['n_T_ref', 'T_l'], 8)
    """
    import control as ct

    from ..blocks.plant_system import plant
    from .controller import feedforward_system, pi_system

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
    >>> from ifmdh_tf.closed_loop import loop
    >>> from ifmdh_tf.closed_loop.controller import Controller
    >>> loop.start_state(ifmdh_tf.presets.paper(), Controller(K_p=0.003, K_i=0.08),
    ...                  700.0, 50.0).shape
    (8,)
    """
    from .controller import steady_frequency

    ctrl = load_controller(controller)
    ff0 = steady_frequency(params, n_T_ref, T_l, limits=False) if ctrl.feedforward else 0.0
    x0, xc = _start(params, ctrl, n_T_ref, T_l, ff0)
    return np.array(x0 + xc)
