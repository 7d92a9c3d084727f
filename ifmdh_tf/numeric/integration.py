"""One integration of generated code over a record: the plant's and the drive-in-the-loop's.

A front (:func:`ifmdh_tf.simulation.fast_path.run`, :func:`ifmdh_tf.closed_loop.loop.run_loop`,
:func:`ifmdh_tf.closed_loop.sampled.run_sampled`) prepares a run — the validated inputs as an
:class:`~ifmdh_tf.numeric.signals.InputSignal`, the bound model code, the start state, the
output times and tolerances — and hands it here once.  :func:`solve_plant` and
:func:`solve_loop` take the compiled path where it serves (:mod:`ifmdh_tf.numeric.solver`: Rodas4 in
numba), else the plain one: LSODA through :func:`scipy.integrate.odeint` (:func:`integrate`)
or a :func:`scipy.integrate.solve_ivp` method; the answer is the states at the output
times and the solver's statistics.  :func:`loop_scale` gives the loop's absolute-tolerance
scales.

Examples
--------
>>> import numpy as np, ifmdh_tf
>>> from ifmdh_tf.numeric import codegen, integration
>>> from ifmdh_tf.numeric.signals import InputSignal
>>> p = ifmdh_tf.presets.paper()
>>> sig = InputSignal([0.0, 0.1], [0.0, 0.0], [0.0, 0.0])
>>> X, stats = integration.solve_plant(codegen.bind(p), sig, np.zeros(7), np.array([0.0, 0.1]),
...                                    1e-6, 1e-9, "LSODA", False)
>>> X.shape, stats["method"], float(abs(X).max())
((7, 2), 'LSODA (odeint)', 0.0)
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from .results import check_odeint, solver_failure, state_scale

__all__ = ["loop_scale", "integrate", "lsoda_stats", "solve_plant", "solve_loop"]


def loop_scale(params, x0, k: int, *, f_cmd=None) -> np.ndarray:
    """Typical magnitudes of the loop's states ``(x, x_c)`` for absolute tolerances.

    The plant's from :func:`~ifmdh_tf.numeric.results.state_scale` at the frequency of
    the run (the largest command ``f_cmd`` in open loop, else the start state's, at least
    the inverter's ``f_max`` or 1 Hz, so a run from standstill has a finite scale), the
    drive's states (Hz) at the same frequency.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.numeric.integration import loop_scale
    >>> bool((loop_scale(ifmdh_tf.presets.paper(), [0.0] * 7, 1) > 0).all())
    True
    """
    if f_cmd is not None:
        f_top = float(np.max(np.abs(f_cmd)))
    else:
        f_top = abs(float(x0[0])) * params.motor.pole_pairs / math.pi
    if params.inverter is not None:
        f_top = max(f_top, abs(float(params.inverter.f_max)))
    f_top = max(f_top, 1.0)
    return np.concatenate([state_scale(params, x0, f_top), np.full(k, f_top)])


def integrate(rhs, jac, z0, t_eval, kinks, rtol, atol, *, args=(), h0=0.0):
    """LSODA (odeint) from ``z0`` over ``t_eval``: ``(Z (states × times), info)``.

    ``rhs(z, t)`` and ``jac(z, t)`` as odeint calls them; ``kinks``: the inputs'
    breakpoints (critical times); ``h0``: the first step to try [s] (0: the solver's choice).

    Raises
    ------
    SimulationError
        When the solver fails (the time and the plant's state named).

    Examples
    --------
    >>> import numpy as np
    >>> from ifmdh_tf.numeric.integration import integrate
    >>> Z, info = integrate(lambda z, t: -z, lambda z, t: [[-1.0]], np.array([1.0]),
    ...                     np.array([0.0, 1.0]), np.array([]), 1e-10, 1e-12)
    >>> round(float(Z[0, -1]), 6)
    0.367879
    """
    from scipy.integrate import odeint

    kw = {"tcrit": kinks} if 0 < kinks.size < 20000 else {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with np.errstate(all="ignore"):
            Z, info = odeint(rhs, z0, t_eval, args=args, Dfun=jac, rtol=rtol, atol=atol,
                             full_output=True, mxstep=200000, h0=h0, **kw)  # fmt: skip
    check_odeint(Z[:, :7], info, t_eval)
    return Z.T.copy(), info


def lsoda_stats(info) -> dict:
    """The solver statistics of an :func:`integrate` run (odeint's ``info``).

    Examples
    --------
    >>> from ifmdh_tf.numeric.integration import lsoda_stats
    >>> lsoda_stats({"nfe": [3, 9], "nje": [1, 2], "nst": [2, 5]})["nfev"]
    9
    """
    return {"method": "LSODA (odeint)", "nfev": int(info["nfe"][-1]),
            "njev": int(info["nje"][-1]), "nsteps": int(info["nst"][-1])}  # fmt: skip


def solve_plant(bound, sig, x0, t_eval, rtol, atol, method: str, jit) -> tuple:
    """The 7-state plant from ``x0`` over ``t_eval`` under the inputs ``sig``: ``(X, stats)``.

    ``bound``: the model code (:func:`~ifmdh_tf.numeric.codegen.bind`); ``method``:
    ``"LSODA"`` (odeint) or a :func:`scipy.integrate.solve_ivp` method; ``jit``: the
    compiled path (:mod:`ifmdh_tf.numeric.solver`), which needs numba and
    ``method="LSODA"`` (with another method, or correction maps, the plain path runs, with
    the reason in ``stats["note"]``).

    Raises
    ------
    ParameterError
        ``jit=True`` without numba; a method solve_ivp refuses.
    SimulationError
        When the solver fails or the model is not finite (the time and state named).
    """
    compiled, note = _compiled(bound, method, jit)
    rhs, jac = _functions(bound)
    try:
        if compiled is not None:
            X, stats = _solve_compiled(compiled, sig, bound.p, x0, t_eval, rtol, atol)
        elif method == "LSODA":
            X, stats = _odeint(rhs, jac, sig, x0, t_eval, rtol, atol)
        else:
            X, stats = _ivp(rhs, jac, sig, x0, t_eval, rtol, atol, method)
    except _NotFinite as exc:
        solver_failure(exc.why, exc.t, exc.x)
    if note:
        stats["note"] = note
    return X, stats


def solve_loop(
    code, rhs_fn, jac_fn, c, z0, t_eval, sig, ff, rtol, atol, *, jit: bool, maps: bool
) -> tuple:
    """The drive in the loop (:mod:`ifmdh_tf.closed_loop.loopgen`'s code ``code`` with its
    bound ``rhs_fn``, ``jac_fn`` and constants ``c``) from ``z0`` over ``t_eval``, under the
    signals ``sig`` (reference, T_l) and ``ff`` (feedforward, or None): ``(Z, stats)``.

    ``jit``: in compiled code (:func:`~ifmdh_tf.numeric.solver.loop_module`, Rodas4; the
    caller has checked that numba is there), unless the model has correction ``maps``: then,
    as without ``jit``, LSODA with the generated code called from Python (and a note in the
    statistics).
    """
    from . import solver

    if jit and not maps:
        from .jit import loop_args

        return solver.run(solver.loop_module(code), z0, t_eval, sig.kinks, rtol, atol,
                          loop_args(sig, ff, c))  # fmt: skip
    c_rhs, c_jac = c["rhs"], c["jac"]

    def rhs(z, t):
        w = sig(t)
        w.append(ff(t)[0] if ff is not None else 0.0)
        return rhs_fn(t, z.tolist(), w, c_rhs)

    def jac(z, t):
        w = sig(t)
        w.append(ff(t)[0] if ff is not None else 0.0)
        return jac_fn(t, z.tolist(), w, c_jac)

    Z, info = integrate(rhs, jac, z0, t_eval, sig.kinks, rtol, atol)
    stats = lsoda_stats(info)
    if jit:
        stats["note"] = solver.MAPS_NOTE
    return Z, stats


class _NotFinite(Exception):
    """Raised from inside the solver callback when the model cannot be evaluated."""

    def __init__(self, t, x, why):
        super().__init__(why)
        self.t, self.x, self.why = t, x, why


def _guard(fn):
    """Wrap a generated scalar function: math errors become a clean solver failure."""

    def guarded(t, x, u):
        try:
            return fn(t, x, u)
        except (OverflowError, ZeroDivisionError, ValueError) as exc:
            raise _NotFinite(t, x, f"the model is not finite here: {exc}") from None

    return guarded


def _functions(bound):
    """Scalar RHS ``f(t, x_list, u_list)`` and Jacobian of the bound model."""
    f, J, p = bound.rhs, bound.jac_x, bound.p
    return _guard(lambda t, x, u: f(t, x, u, p)), _guard(lambda t, x, u: J(t, x, u, p))


def _odeint(rhs, jac, sig, x0, t_eval, rtol, atol):
    def func(y, t):
        return rhs(t, y.tolist(), sig(t))

    def dfun(y, t):
        return jac(t, y.tolist(), sig(t))

    X, info = integrate(func, dfun, x0, t_eval, sig.kinks, rtol, atol)
    return X, lsoda_stats(info)


def _compiled(bound, method, jit):
    """The compiled solver's module for the plant (or None) and a note when it falls back."""
    from . import jit as _jit
    from . import solver

    if not _jit.enabled(jit):
        if jit:
            from ..errors import ParameterError

            raise ParameterError("jit=True needs numba: pip install 'ifmdh_tf[jit]'")
        return None, None
    if method != "LSODA":
        return None, f"method {method!r} asked for: solve_ivp with the plain right-hand side"
    mod = solver.plant_module(bound)
    return mod, (solver.MAPS_NOTE if mod is None else None)


def _solve_compiled(mod, sig, p, x0, t_eval, rtol, atol):
    """The whole run in compiled code (:mod:`ifmdh_tf.numeric.solver`, Rodas4)."""
    from . import solver

    data = (solver.input_table(sig), None, np.asarray(p, float))
    return solver.run(mod, x0, t_eval, sig.kinks, rtol, atol, data)


def _ivp(rhs, jac, sig, x0, t_eval, rtol, atol, method):
    from scipy.integrate import solve_ivp

    m = "LSODA" if method == "LSODA-ivp" else method

    def fun(t, y):
        return rhs(t, y.tolist(), sig(t))

    def jfun(t, y):
        return jac(t, y.tolist(), sig(t))

    kw = {} if m in ("RK45", "RK23", "DOP853") else {"jac": jfun}
    with np.errstate(all="ignore"):
        try:
            sol = solve_ivp(fun, (t_eval[0], t_eval[-1]), x0, method=m, t_eval=t_eval,
                            rtol=rtol, atol=atol, **kw)  # fmt: skip
        except ValueError as exc:
            from ..errors import ParameterError

            raise ParameterError(f"solver method {method!r}: {exc}") from None
    if sol.status != 0 or not np.all(np.isfinite(sol.y)):
        solver_failure(
            sol.message, sol.t[-1] if sol.t.size else t_eval[0], sol.y[:, -1] if sol.t.size else x0
        )
    stats = {"method": f"{m} (solve_ivp)", "nfev": int(sol.nfev), "njev": int(sol.njev),
             "nsteps": int(sol.t.size)}  # fmt: skip
    return sol.y, stats
