"""The sampled PI: a controller with a ``sample_time``, simulated exactly on the fast path.

At the sampling instants ``t_k = k·T_s`` (from the record's start) the controller reads
the speed sensor (its faults, resolution and ``sensor_delay``: the reading of
``t_k − delay``), filters the reading (``filter_tau``: the first-order filter
``y_f,k = a·y_f,k−1 + (1 − a)·y_k``, ``a = exp(−T_s/τ)``, the exact discretisation of
``τ·ẏ_f = y − y_f`` for a held input), and evaluates the PI of
:func:`~ifmdh_tf.closed_loop.controller.pi_equations` on it: the command ``u_k`` and the
integrator's update ``x_i,k+1 = x_i,k + T_s·ẋ_i`` (its anti-windup included; gains from
the schedule at ``n_T_ref(t_k)`` or at the frequency fed at ``t_k``).  The command is held
(zero-order hold) until the next sample; between samples the plant and the inverter are
integrated by LSODA with the command constant (the open-loop code of :mod:`.loopgen`), so
the run is exact to the solver's tolerance.

:func:`sampled_pi_system` is the same controller as a discrete-time python-control system
(``dt = T_s``) and :func:`sampled_response` a direct python-control simulation of the
sampled interconnection (the plant and inverter integrated by python-control between the
samples); python-control cannot interconnect a continuous with a discrete system, so the
twin of the fast path is that loop.

Examples
--------
>>> import numpy as np, pandas as pd, ifmdh_tf
>>> from ifmdh_tf.closed_loop.controller import Controller
>>> t = np.linspace(0.0, 1.0, 1001)
>>> rec = pd.DataFrame({"time_s": t, "n_T_ref_rpm": 700.0,
...                     "T_l_Nm": np.where(t < 0.3, 50.0, 100.0)})
>>> c = Controller(K_p=0.003, K_i=0.08, sample_time=0.01)
>>> out = ifmdh_tf.simulate(ifmdh_tf.presets.paper(), rec, controller=c)
>>> f = out["f_s_Hz"][(t >= 0.3) & (t < 0.31)]          # one sample period
>>> bool(np.ptp(f) == 0.0 and f.iloc[0] != out["f_s_Hz"][t >= 0.31].iloc[0])
True
"""

from __future__ import annotations

import math
from functools import lru_cache
from types import SimpleNamespace

import numpy as np
import sympy as sp

from ..numeric import codegen
from ..numeric.integration import integrate, loop_scale
from ..numeric.results import InputSignal
from ..physics import model
from . import inverter, loopgen
from .controller import F_FF, N_REF, OMEGA_T, RPM, X_I, pi_equations

__all__ = ["run_sampled", "sampled_pi_system", "sampled_response", "pi_step",
           "reading_function", "snap"]  # fmt: skip

_KP, _KI = sp.Symbol("K_p_s", real=True), sp.Symbol("K_i_s", real=True)


def pi_step(params, ctrl):
    """``step(x_i, y_f, y, n_ref, f_ff, f_fed) -> (u, x_i_next, y_f_next)``: one sample.

    ``y`` is the speed reading [rpm] (faults and resolution applied), ``y_f`` the
    filter's state [rpm] (None: start it at ``y``), ``f_fed`` the frequency the motor is
    fed at the sample [Hz].

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop.controller import Controller
    >>> from ifmdh_tf.closed_loop.sampled import pi_step
    >>> step = pi_step(ifmdh_tf.presets.paper(), Controller(K_p=0.01, K_i=0.1,
    ...                sample_time=0.01, anti_windup="none"))
    >>> [round(v, 6) for v in step(2.0, None, 600.0, 700.0, 0.0, 3.0)]
    [3.0, 2.1, 600.0]
    """
    inv = params.inverter
    ns = SimpleNamespace(K_p=_KP, K_i=_KI, T_t=ctrl.T_t, anti_windup=ctrl.anti_windup,
                         feedforward=ctrl.feedforward, schedule=None)  # fmt: skip
    dx, u = pi_equations(ns, inv if inv is not None else None)
    if inv is None:
        ns.anti_windup = "none"
    args = [[X_I, OMEGA_T], [N_REF, F_FF, inverter.F_R, _KP, _KI]]
    f = codegen.lambdify(args, [u, dx], vectorised=False)
    Ts = float(ctrl.sample_time)
    a = math.exp(-Ts / ctrl.filter_tau) if ctrl.filter_tau else 0.0
    sched = ctrl.schedule

    def step(x_i, y_f, y, n_ref, f_ff, f_fed):
        y_f = y if y_f is None else a * y_f + (1.0 - a) * y
        if sched is None:
            Kp, Ki = ctrl.K_p, ctrl.K_i
        else:
            Kp, Ki = ctrl.gains(n_ref, f_fed)
        uu, d = f([x_i, y_f / RPM], [n_ref, f_ff, f_fed, Kp, Ki])
        return float(uu), float(x_i + Ts * d), float(y_f)

    return step


def reading_function(params):
    """``read(omega_T) -> n_T`` [rpm]: the speed sensor's reading of the true output speed
    [rad/s] (the model's ``omega_T`` output: sensor gain and offset; then the ``[sensors]``
    resolution), as a scalar function.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop.sampled import reading_function
    >>> p = ifmdh_tf.presets.paper().replace({"effects.sensor_offset.n_T_rpm.offset": 4.0,
    ...                                        "sensors.quantum.n_T_rpm": 5.0})
    >>> read = reading_function(p)
    >>> read(700.0 / 9.549296585513721)
    705.0
    """
    sig = model.signature(params)
    sym = model.specialise(*sig)
    fixed = dict(zip(codegen.compiled(*sig).param_syms, codegen.bind(params).p, strict=True))
    expr = sym.outputs["omega_T"].xreplace(fixed) * sp.Float(RPM)
    f = codegen.lambdify([sym.states[4]], expr, vectorised=False)
    sensors = params.sensors
    q = sensors.quantum.get("n_T_rpm") if sensors is not None else None
    if q is None:
        return lambda w: float(f(w))
    return lambda w: q * math.floor(float(f(w)) / q + 0.5)


def _grid(tr, Ts, delay):
    """Sample times, their reading times, and every time the run passes: the record's
    (and their reading times), the samples, the samples' reading times."""
    tr = snap(tr)
    ts = snap(np.arange(0.0, tr[-1] + 0.5 * Ts, Ts))
    ts = ts[ts <= tr[-1]]
    grid = tr if np.array_equal(tr, ts) else np.union1d(tr, ts)  # often the same times
    if delay == 0.0:
        return ts, ts, grid
    reads = snap(np.clip(ts - delay, 0.0, None))
    return ts, reads, np.union1d(np.union1d(grid, reads), snap(np.clip(tr - delay, 0.0, None)))


def snap(t):
    """Times rounded to 1e-12 s, so that a sample and a record time that differ by rounding
    alone are one point of the grid (the solver refuses output times a few ulp apart).

    Examples
    --------
    >>> from ifmdh_tf.closed_loop.sampled import snap
    >>> bool(snap(0.1 + 0.2) == snap(0.3))
    True
    """
    return np.round(np.asarray(t, float), 12)


def run_sampled(params, ctrl, t, ref, T, ff, x0, xc0, *, rtol, atol, delay, jit=False):
    """The sampled closed loop on the fast path (see the module docstring).

    ``ff`` is the feedforward signal (or None), ``x0``/``xc0`` the start (the continuous
    loop's: plant, then ``x_i`` and ``f_r``).  Returns ``(grid, Z, f_s, u, x_i, stats)``
    on a time grid that holds the record's times ``t`` (relative to its start), the
    samples and the times ``delay`` before each: the plant's and inverter's states, the
    fed frequency, the held command and the integrator state it was made with.

    ``jit``: the whole run — every sample's reading, filter and PI, and the integration
    between the samples (Rodas4; without ∂f/∂t where the load is constant over the sample
    period, :func:`~ifmdh_tf.numeric.rosenbrock.solve_span`) — in compiled code
    (:mod:`ifmdh_tf.numeric.solver`); a model with correction maps runs here, with a note
    in the statistics.
    """
    sig = InputSignal(t, ref, T)
    code, rhs_fn, jac_fn, c, d = loopgen.bound_loop(params, None)
    ts, reads, grid = _grid(t, float(ctrl.sample_time), delay)
    z = np.array(x0 + xc0[1:], float)
    sc = loop_scale(params, x0, len(code.states))
    atol = rtol * sc if atol is None else atol
    note = None
    if jit:
        from ..numeric import solver

        if not any(model.signature(params)[1]):
            mod = _sampled_module(params, ctrl, code, z.size)
            return (grid, *_run_compiled(mod, params, ctrl, sig, ff, code, c, d, ts, reads, grid,
                                         z, xc0, rtol, atol))  # fmt: skip
        note = solver.MAPS_NOTE
    read = reading_function(params)
    held = [0.0]

    def rhs(z, tt):
        return rhs_fn(tt, z.tolist(), [held[0], sig(tt)[1], 0.0], c["rhs"])

    def jac(z, tt):
        return jac_fn(tt, z.tolist(), [held[0], sig(tt)[1], 0.0], c["jac"])

    ramp = len(code.states) > 0
    x_i, y_f = xc0[0], None
    step = pi_step(params, ctrl)
    Zs = np.empty((z.size, grid.size))
    U = np.empty(grid.size)
    XI = np.empty(grid.size)
    Zs[:, 0] = z
    how = f"LSODA (odeint) between samples of {ctrl.sample_time:g} s, command held"
    stats = {"method": how, "nfev": 0, "njev": 0, "nsteps": 0}
    i = 0
    for k, tk in enumerate(ts):
        j = int(np.searchsorted(grid, reads[k]))
        y = read(float(Zs[4, j]))
        f_ff = ff(tk)[0] if ff is not None else 0.0
        if ramp:
            f_fed = float(z[7])
        else:
            prev = held[0] if k else float(xc0[0]) + (ff(0.0)[0] if ff is not None else 0.0)
            lim = params.inverter
            f_fed = prev if lim is None else float(inverter.clamp(prev, lim.f_min, lim.f_max))
        x_used = x_i
        held[0], x_i, y_f = step(x_i, y_f, y, sig(tk)[0], f_ff, f_fed)
        end = ts[k + 1] if k + 1 < ts.size else grid[-1]
        i1 = int(np.searchsorted(grid, end))
        U[i : i1 + 1], XI[i : i1 + 1] = held[0], x_used
        if i1 > i:
            seg = grid[i : i1 + 1]
            kinks = sig.kinks[(sig.kinks > seg[0]) & (sig.kinks < seg[-1])]
            Zseg, info = integrate(rhs, jac, z, seg, kinks, rtol, atol)
            Zs[:, i : i1 + 1] = Zseg
            z = Zseg[:, -1]
            for key, name in (("nfev", "nfe"), ("njev", "nje"), ("nsteps", "nst")):
                stats[key] += int(info[name][-1])
        i = i1
    w = [U, np.zeros(grid.size), np.zeros(grid.size)]
    f_s = np.broadcast_to(np.asarray(code.f_s(list(Zs[7:]), w, d), float), grid.shape).copy()
    stats["samples"] = int(ts.size)
    if note:
        stats["note"] = note
    return grid, Zs, f_s, U, XI, stats


#: the sampled loop's glue in the compiled module (:func:`ifmdh_tf.numeric.solver.build`): the
#: plant and inverter under the held command ``data[1][0, 0]``, and the run over the samples
_SAMPLED = f"""
RPM = {RPM!r}


def sys_rhs(t, y, data, out):
    tab = data[0]
    w = (data[1][0, 0], channel(t, tab[0], tab[3], tab[4]), 0.0)
    model_rhs(t, y, w, data[2], out)


def sys_jac(t, y, data, out):
    tab = data[0]
    w = (data[1][0, 0], channel(t, tab[0], tab[3], tab[4]), 0.0)
    model_jac(t, y, w, data[3], out)


def fed_frequency(k, z, cmd, cfg):
    if cfg[4] > 0:  # the ramp generator's state
        return z[7]
    prev = cmd if k > 0 else cfg[1]
    if cfg[5] == 0:
        return prev
    return cfg[6] + max(prev - cfg[6], 0.0) - max(prev - cfg[7], 0.0)


def controller(k, y, y_f, x_i, f_fed, nref, fff, cfg, sched, r):
    y_f = y if k == 0 else cfg[3] * y_f + (1.0 - cfg[3]) * y
    kp, ki = cfg[9], cfg[10]
    if sched.shape[0] > 0:
        s = nref[k] if cfg[12] == 0 else f_fed
        kp = np.interp(s, sched[:, 0], sched[:, 1])
        ki = np.interp(s, sched[:, 0], sched[:, 2])
    pi_law((x_i, y_f / RPM), (nref[k], fff[k], f_fed, kp, ki, cfg[11], cfg[6], cfg[7], cfg[13]),
           r)  # fmt: skip
    return r[0], x_i + cfg[2] * r[1], y_f


def frozen(tab, t0, t1):
    # the load is constant over [t0, t1] (the command is held): the system is autonomous
    k = np.searchsorted(tab[0], t0, side="right") - 1
    if k < 0:
        return tab[0].size == 1 or t1 <= tab[0][0]
    return k >= tab[0].size - 1 or (tab[4][k] == 0.0 and t1 <= tab[0][k + 1])


def run_sampled(z0, grid, sidx, ridx, stops, rtol, atol, data, nref, fff, cfg, sched, p, fun,
                jac):
    ng, ns = grid.size, sidx.size
    Z = np.zeros((z0.size, ng))
    U = np.zeros(ng)
    XI = np.zeros(ng)
    cmd = data[1]
    z = z0.copy()
    for i in range(z.size):
        Z[i, 0] = z[i]
    x_i, y_f, h = cfg[0], 0.0, 0.0
    nfev, njev, nst = 0, 0, 0
    r = np.empty(2)  # the PI's command and integrator rate
    for k in range(ns):
        y = read_model((Z[4, ridx[k]],), p)
        if cfg[8] > 0:
            y = cfg[8] * math.floor(y / cfg[8] + 0.5)
        f_fed = fed_frequency(k, z, cmd[0, 0], cfg)
        x_used = x_i
        u, x_i, y_f = controller(k, y, y_f, x_i, f_fed, nref, fff, cfg, sched, r)
        cmd[0, 0] = u
        i0 = sidx[k]
        i1 = sidx[k + 1] if k + 1 < ns else ng - 1
        for i in range(i0, i1 + 1):
            U[i] = u
            XI[i] = x_used
        if i1 > i0:
            if frozen(data[0], grid[i0], grid[i1]):  # the load constant: ∂f/∂t = 0
                st = solve_span(z, grid, i0, i1, stops, h, rtol, atol, fun, jac, data, Z)
            else:
                st = solve(z, grid, i0, i1, stops, h, rtol, atol, fun, jac, data, Z)
            nfev += st[2]
            njev += st[3]
            nst += st[4]
            h = st[5]
            if st[0] != 0:
                return Z, U, XI, (st[0], st[1], nfev, njev, nst)
            for i in range(z.size):
                z[i] = Z[i, i1]
    return Z, U, XI, (0, grid[ng - 1], nfev, njev, nst)
"""

#: run_sampled's numba signature (the types of :mod:`ifmdh_tf.numeric.solver`'s modules)
_RUN_SAMPLED_SIGNATURE = ("(_A1, _A1, _I1, _I1, _A1, _t.float64, _A1, DATA, _A1, _A1, _A1, "
                          "_A2, _A1, RHS, JAC)")  # fmt: skip

_TT, _FMIN, _FMAX, _RAMP = sp.symbols("T_t_s f_min_s f_max_s ramp_s", real=True)


@lru_cache(maxsize=32)
def pi_law_source(anti_windup: str, feedforward: bool, limits) -> str:
    """Source of ``pi_law((x_i, ω), (n_ref, f_ff, f_fed, K_p, K_i, T_t, f_min, f_max, ramp))
    -> [u, ẋ_i]``: the PI of :func:`~ifmdh_tf.closed_loop.controller.pi_equations` with its
    gains and limits as arguments (``limits``: None, ``"clamp"`` or ``"ramp"``), for the
    compiled loop."""
    ns = SimpleNamespace(K_p=_KP, K_i=_KI, T_t=_TT, anti_windup=anti_windup,
                         feedforward=feedforward, schedule=None)  # fmt: skip
    inv = None
    if limits is not None:
        inv = SimpleNamespace(f_min=_FMIN, f_max=_FMAX, ramp=_RAMP if limits == "ramp" else 0)
    dx, u = pi_equations(ns, inv)
    args = [[X_I, OMEGA_T], [N_REF, F_FF, inverter.F_R, _KP, _KI, _TT, _FMIN, _FMAX, _RAMP]]
    return codegen.source_of(codegen.lambdify(args, [u, dx], vectorised=False), "pi_law")


@lru_cache(maxsize=32)
def reading_source(signature: tuple) -> str:
    """Source of ``read_model((ω_T,), p)``: the speed sensor's reading [rpm] of the true
    output speed (gain and offset; the resolution is applied by the caller), with the
    parameter vector ``p`` as an argument, for the compiled loop."""
    sym = model.specialise(*signature)
    expr = sym.outputs["omega_T"] * sp.Float(RPM)
    args = [[sym.states[4]], list(codegen.compiled(*signature).param_syms)]
    return codegen.source_of(codegen.lambdify(args, expr, vectorised=False), "read_model")


def _limits(inv):
    """How the compiled loop limits the command: None, ``"clamp"`` or ``"ramp"``."""
    return None if inv is None else ("ramp" if inv.ramp > 0 else "clamp")


def _sampled_module(params, ctrl, code, n: int):
    """The compiled sampled loop of ``n`` states (:func:`ifmdh_tf.numeric.solver.build`): the
    loop's code, the PI law and the speed reading, with :data:`_SAMPLED`'s glue."""
    from ..numeric import solver

    pi_law = pi_law_source(ctrl.anti_windup, bool(ctrl.feedforward), _limits(params.inverter))
    read_model = reading_source(model.signature(params))
    fns = {"model_rhs": solver.writing(solver.function_source(code.rhs, "rhs"), "model_rhs"),
           "model_jac": solver.writing(solver.function_source(code.jac, "jac"), "model_jac"),
           "pi_law": solver.writing(pi_law, "pi_law"), "read_model": read_model}  # fmt: skip
    return solver.build(fns, _SAMPLED, n, {"run_sampled": _RUN_SAMPLED_SIGNATURE})


def _run_compiled(mod, params, ctrl, sig, ff, code, c, d, ts, reads, grid, z, xc0, rtol, atol):
    """:func:`run_sampled` in compiled code (the module ``mod``): ``(Z, f_s, u, x_i, stats)``."""
    from ..numeric import solver

    inv, sensors = params.inverter, params.sensors
    limits = _limits(inv)
    ff0 = ff(0.0)[0] if ff is not None else 0.0
    q = sensors.quantum.get("n_T_rpm") if sensors is not None else None
    a = math.exp(-float(ctrl.sample_time) / ctrl.filter_tau) if ctrl.filter_tau else 0.0
    sched = np.zeros((0, 3))
    skey = 0.0
    if ctrl.schedule is not None:
        sched = np.array(ctrl.schedule[1], float)
        skey = 0.0 if ctrl.schedule[0] == "n_T_ref" else 1.0
    lim = [0.0, 0.0, 0.0] if inv is None else [float(inv.f_min), float(inv.f_max), float(inv.ramp)]
    cfg = np.array([xc0[0], float(xc0[0]) + ff0, float(ctrl.sample_time), a,
                    1.0 if limits == "ramp" else 0.0, 0.0 if inv is None else 1.0, lim[0], lim[1],
                    float(q or 0.0), float(ctrl.K_p), float(ctrl.K_i), float(ctrl.T_t or 1.0), skey,
                    lim[2]])  # fmt: skip
    data = solver.pack(solver.input_table(sig), np.zeros((1, 1)), c["rhs"], c["jac"])
    sidx = np.searchsorted(grid, ts)
    ridx = sidx if reads is ts else np.searchsorted(grid, reads)
    fff = ff.vector(ts)[0] if ff is not None else np.zeros(ts.size)
    atol = np.array(np.broadcast_to(atol, (z.size,)), float)  # writable: numba types it so
    Zs, U, XI, (status, t_end, nfev, njev, nst) = mod.run_sampled(
        np.ascontiguousarray(z, float),
        np.ascontiguousarray(grid, float),
        np.ascontiguousarray(sidx, np.int64),
        np.ascontiguousarray(ridx, np.int64),
        np.ascontiguousarray(sig.kinks, float),
        float(rtol),
        atol,
        data,
        np.ascontiguousarray(sig.vector(ts)[0], float),
        np.ascontiguousarray(fff, float),
        cfg,
        np.ascontiguousarray(sched, float),
        np.ascontiguousarray(codegen.bind(params).p, float),
        mod.sys_rhs,
        mod.sys_jac,
    )
    if status != 0:
        solver.failed(status, t_end, grid, Zs)
    w = [U, np.zeros(grid.size), np.zeros(grid.size)]
    f_s = np.broadcast_to(np.asarray(code.f_s(list(Zs[7:]), w, d), float), grid.shape).copy()
    how = f"Rodas4 (compiled, numba) between samples of {ctrl.sample_time:g} s, command held"
    stats = {"method": how, "nfev": int(nfev), "njev": int(njev), "nsteps": int(nst),
             "samples": int(ts.size)}  # fmt: skip
    return Zs, f_s, U, XI, stats


def sampled_pi_system(params, ctrl, *, name: str = "sampled_pi"):
    """The sampled PI as a discrete-time python-control system (``dt = sample_time``).

    Inputs ``n_T_ref`` [rpm], ``n_T`` (the speed reading, rpm), ``f_ff`` [Hz] and ``f_s``
    (the frequency fed at the sample, Hz); states ``x_i`` [Hz] and ``y_f`` [rpm] (the
    filter); output ``f_cmd`` [Hz] (held by the caller until the next sample).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop.controller import Controller
    >>> from ifmdh_tf.closed_loop.sampled import sampled_pi_system
    >>> s = sampled_pi_system(ifmdh_tf.presets.paper(),
    ...                       Controller(K_p=0.003, K_i=0.08, sample_time=0.01))
    >>> s.dt, s.state_labels
    (0.01, ['x_i', 'y_f'])
    """
    import control as ct

    step = pi_step(params, ctrl)

    def run(x, w):
        return step(float(x[0]), float(x[1]), float(w[1]), float(w[0]), float(w[2]),
                    float(w[3]))  # fmt: skip

    def updfcn(t, x, w, _p):
        _u, x_i, y_f = run(x, w)
        return np.array([x_i, y_f])

    def outfcn(t, x, w, _p):
        return np.array([run(x, w)[0]])

    return ct.nlsys(updfcn, outfcn, inputs=["n_T_ref", "n_T", "f_ff", "f_s"],
                    outputs=["f_cmd"], states=["x_i", "y_f"], dt=float(ctrl.sample_time),
                    name=name)  # fmt: skip


def sampled_response(params, ctrl, t, n_T_ref, T_l, x0) -> dict:
    """A direct python-control simulation of the sampled loop (slow; for checks).

    :func:`sampled_pi_system` at every sample, the plant and inverter
    (:func:`ifmdh_tf.plant`, :func:`~ifmdh_tf.closed_loop.inverter.inverter_system`)
    integrated by :func:`control.input_output_response` (LSODA, tight tolerances) with
    the command held in between.  ``t`` must hold the sample times; ``x0`` is the state of
    :func:`~ifmdh_tf.closed_loop.loop.start_state`.  No feedforward, no sensor delay.

    Returns
    -------
    dict
        ``"n_T_rpm"`` (the reading), ``"f_s_Hz"`` (fed) and ``"f_cmd_Hz"`` at ``t``.
    """
    import warnings

    import control as ct

    from ..blocks.plant_system import plant

    pi = sampled_pi_system(params, ctrl)
    parts = [plant(params), inverter.inverter_system(params)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        pl = ct.interconnect(parts, inputs=["f_cmd", "T_l"],
                             outputs=[*model.OUTPUT_NAMES, "f_s"])  # fmt: skip
    x = np.asarray(x0, float)
    xp, x_c = np.concatenate([x[:7], x[8:]]), np.array([x[7], 0.0])
    quant = params.sensors
    out: dict = {"n_T_rpm": [], "f_s_Hz": [], "f_cmd_Hz": []}
    i_T, i_f = model.OUTPUT_NAMES.index("omega_T"), len(model.OUTPUT_NAMES)
    y0 = pl.output(0.0, xp, [x[7], float(np.interp(0.0, t, T_l))])
    x_c[1] = y0[i_T] * RPM if quant is None else quant.round("n_T_rpm", y0[i_T] * RPM)
    f_cmd = float(x[7])
    for n, tk in enumerate(t):
        Tk = float(np.interp(tk, t, T_l))
        y = pl.output(tk, xp, [f_cmd, Tk])
        n_T = y[i_T] * RPM
        n_T = quant.round("n_T_rpm", n_T) if quant is not None else n_T
        f_fed = float(y[i_f])
        w = [float(np.interp(tk, t, n_T_ref)), float(n_T), 0.0, f_fed]
        f_cmd = float(pi.output(tk, x_c, w)[0])
        x_c = pi.dynamics(tk, x_c, w)
        out["n_T_rpm"].append(float(n_T))
        out["f_s_Hz"].append(f_fed)
        out["f_cmd_Hz"].append(f_cmd)
        if n + 1 < len(t):
            seg = np.linspace(tk, t[n + 1], 3)
            r = ct.input_output_response(pl, seg, np.array([np.full(3, f_cmd),
                                                            np.interp(seg, t, T_l)]), xp,
                                         solve_ivp_kwargs=dict(method="LSODA", rtol=1e-10,
                                                               atol=1e-10))  # fmt: skip
            xp = r.states[:, -1]
    return {k: np.array(v) for k, v in out.items()}
