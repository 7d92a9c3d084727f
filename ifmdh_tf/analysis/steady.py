"""Steady operating points, vectorised over f_s and T_l.

At a steady state the kinematics give ω_p = i_d·ω_e and ω_T = ω_m/r and the
pump and load balances fix the coupling twists, which leaves three equations in
(ω_e, ω_m, P) (:func:`ifmdh_tf.physics.model.steady_equations`).  They are solved by a
vectorised Newton iteration with the analytic Jacobian, every point at once,
with the e-motor slip held on the stable branch of Eq. (1) (abs(S) below the
breakdown slip).  Points where Newton does not settle are re-solved one by one
by bracketing on the e-motor speed; a load the motor cannot carry is reported
with the breakdown torque.  Effects that depend on time are taken at t = 0.

Examples
--------
>>> import ifmdh_tf
>>> op = ifmdh_tf.steady_state(ifmdh_tf.presets.paper(), 27.74, 100.0)
>>> round(op["p_MPa"], 1) > 0
True
>>> sorted(op)[:3]
['T_e_Nm', 'T_sh_Nm', 'n_T_rpm']
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ..errors import OperatingPointError
from ..numeric import codegen, motor_curves
from ..physics import names

__all__ = ["steady_state", "SteadyState", "poles_at"]


def __getattr__(name):
    # the class was called OperatingPoint, the name python-control uses for its own
    # (different) class; the old name keeps working with a DeprecationWarning
    if name == "OperatingPoint":
        import warnings

        warnings.warn(
            "ifmdh_tf.analysis.steady.OperatingPoint is renamed SteadyState (it is not "
            "control.OperatingPoint; SteadyState.to_control() gives one)",
            DeprecationWarning,
            stacklevel=2,
        )
        return SteadyState
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


class SteadyState(Mapping):
    """Steady operating point(s): a mapping from data-file channel names to values.

    Not python-control's ``OperatingPoint``: :meth:`to_control` converts a scalar point
    to one; ``control.linearize`` of the package's systems (:func:`~ifmdh_tf.plant`,
    :func:`~ifmdh_tf.block_diagram`) also takes a ``SteadyState`` directly.

    Scalar requests give floats, array requests arrays of the broadcast shape
    (NaN where no steady state exists, with the reason in ``reason``).

    Attributes
    ----------
    f_s, T_l : float or ndarray
        Inputs [Hz], [N·m].
    x : ndarray, shape (7, ...)
        States (SI, :data:`~ifmdh_tf.physics.names.STATE_NAMES` order).
    u : ndarray, shape (2, ...)
        Inputs (f_s, T_l).
    si : dict
        SI outputs (:data:`~ifmdh_tf.physics.names.OUTPUT_NAMES`).
    reason : str or ndarray of str
        Empty where the point is valid, else why there is no steady state.
    breakdown_torque : float or ndarray
        E-motor breakdown torque at f_s [N·m].
    excursions : list of Excursion
        Where the point(s) leave the operating envelope (:mod:`ifmdh_tf.analysis.envelope`).
    limits : str or ndarray of str
        Per point, the excursion kinds (comma-separated; empty inside the envelope).
    warnings : list of str
        The excursions as messages (what ``steady --json`` prints as ``warnings``).

    Examples
    --------
    >>> import ifmdh_tf
    >>> op = ifmdh_tf.steady_state(ifmdh_tf.presets.paper(), 30.0, 80.0)
    >>> op.reason
    ''
    >>> list(op.to_dict())[:2]
    ['n_e_rpm', 'n_p_rpm']
    """

    def __init__(self, params, f_s, T_l, x, si, reason, breakdown_torque, shape):
        self.params = params
        self._shape = shape

        def sq(a):
            return a.reshape(shape) if shape else a.reshape(()).item()

        self.f_s = sq(np.asarray(f_s, float))
        self.T_l = sq(np.asarray(T_l, float))
        self.x = x.reshape((7,) + shape)
        self.u = np.stack([np.ravel(f_s), np.ravel(T_l)]).astype(float).reshape((2,) + shape)
        self.si = {k: sq(v) for k, v in si.items()}
        self.reason = reason.reshape(shape) if shape else str(reason.reshape(()).item())
        self.breakdown_torque = sq(np.asarray(breakdown_torque, float))
        self._channels = {
            ch: sq(si[name] * factor) for ch, (name, factor) in names.CHANNELS.items()
        }
        self.excursions: list = []
        self.limits: str | np.ndarray = "" if not shape else np.full(shape, "", dtype=object)
        self.warnings: list[str] = []

    # Mapping protocol -------------------------------------------------------------------
    def __getitem__(self, key):
        return self._channels[key]

    def __iter__(self):
        return iter(self._channels)

    def __len__(self):
        return len(self._channels)

    @property
    def ok(self):
        """True where a steady state exists."""
        return self.reason == ""

    @property
    def states(self) -> dict:
        """SI states keyed by name."""
        return {
            n: (self.x[i] if self._shape else float(self.x[i]))
            for i, n in enumerate(names.STATE_NAMES)
        }

    def to_control(self):
        """This (scalar) point as a :class:`control.OperatingPoint` of the 7-state plant.

        Examples
        --------
        >>> import numpy as np, control as ct, ifmdh_tf
        >>> p = ifmdh_tf.presets.paper()
        >>> op = ifmdh_tf.steady_state(p, 30.0, 80.0)
        >>> cop = op.to_control()
        >>> isinstance(cop, ct.OperatingPoint), cop.states.shape, cop.inputs.tolist()
        (True, (7,), [30.0, 80.0])
        >>> U = np.tile(cop.inputs[:, None], (1, 2))          # held at the point's inputs
        >>> res = ct.input_output_response(ifmdh_tf.plant(p), [0, 0.1], U, X0=cop.states)
        >>> bool(abs(res.states[4, -1] - op.x[4]) < 1e-6 * op.x[4])
        True
        """
        import control as ct

        if self._shape:
            raise OperatingPointError("to_control() needs a scalar steady state, not an array")
        out = np.array([self.si[n] for n in names.OUTPUT_NAMES], float)
        return ct.OperatingPoint(np.asarray(self.x, float), np.asarray(self.u, float), out)

    def to_dict(self) -> dict:
        """JSON-ready dict keyed by the data-file output names (scalar points only)."""
        if self._shape:
            return {k: np.asarray(v).tolist() for k, v in self._channels.items()}
        return {k: float(v) for k, v in self._channels.items()}

    def to_dataframe(self):
        """A pandas DataFrame: one row per point, inputs, channels and reason."""
        import pandas as pd

        cols = {"f_s_Hz": np.ravel(self.f_s), "T_l_Nm": np.ravel(self.T_l)}
        cols.update({k: np.ravel(v) for k, v in self._channels.items()})
        cols["reason"] = np.ravel(self.reason)
        return pd.DataFrame(cols)

    def __repr__(self):
        if self._shape:
            bad = int(np.sum(self.reason != ""))
            return f"<SteadyState {self._shape} points, {bad} without steady state>"
        vals = ", ".join(f"{k}={v:.6g}" for k, v in self._channels.items())
        out = f" outside the envelope ({self.limits})" if self.limits else ""
        return f"<SteadyState f_s={self.f_s:g} Hz, T_l={self.T_l:g} N·m{out}: {vals}>"


def _solve3(J, R, n):
    """Solve J·d = R for stacks of ``n`` 3×3 systems (Cramer's rule, vectorised); entries may
    be arrays of length ``n`` or constants."""
    a, b, c = J[0]
    d, e, f = J[1]
    g, h, i = J[2]
    r0, r1, r2 = R
    A = e * i - f * h
    B = f * g - d * i
    C = d * h - e * g
    det = a * A + b * B + c * C
    out = np.empty((3, n))
    with np.errstate(divide="ignore", invalid="ignore"):
        out[0] = (r0 * A + b * (f * r2 - r1 * i) + c * (r1 * h - e * r2)) / det
        out[1] = (a * (r1 * i - f * r2) + r0 * B + c * (d * r2 - r1 * g)) / det
        out[2] = (a * (e * r2 - r1 * h) + b * (r1 * g - d * r2) + r0 * C) / det
    return out


def _as_jac(J, n):
    return [[np.broadcast_to(np.asarray(v, float), (n,)) for v in row] for row in J]


def _as_vec(R, n):
    return np.array([np.broadcast_to(np.asarray(v, float), (n,)) for v in R])


def steady_state(
    params,
    f_s,
    T_l,
    *,
    check_stability: bool | None = None,
    strict: bool = False,
    warn: bool | None = None,
) -> SteadyState:
    """Stable steady operating point(s) of the plant.

    Parameters
    ----------
    params : Params, str or Mapping
        Parameter set, preset name, path or dotted overrides
        (:func:`~ifmdh_tf.parameters.files.as_params`).
    f_s : float or array_like
        Supply frequency [Hz], > 0.
    T_l : float or array_like
        Load torque [N·m]; broadcast against ``f_s``.
    check_stability : bool, optional
        Check that the linearisation's poles are in the left half-plane
        (default: True for a scalar request, False for arrays).
    strict : bool
        Raise :class:`~ifmdh_tf.errors.OperatingPointError` when a point leaves the
        operating envelope (:mod:`ifmdh_tf.analysis.envelope`: ``[limits]``, a stalled or reversed
        hydraulic motor, negative gauge pressure) instead of warning.
    warn : bool, optional
        Emit an :class:`~ifmdh_tf.errors.IfmdhWarning` per excursion (default: True for
        a scalar request; array requests only record them in ``excursions``/``limits``).

    Returns
    -------
    SteadyState

    Raises
    ------
    OperatingPointError
        For a scalar request without a stable steady state (e.g. a load beyond the
        breakdown torque; the message gives the breakdown torque).  Array requests
        never raise for individual points: they are NaN with a reason.  With
        ``strict``, for any excursion beyond the operating envelope.

    Examples
    --------
    >>> import numpy as np, ifmdh_tf
    >>> p = ifmdh_tf.presets.paper()
    >>> op = ifmdh_tf.steady_state(p, 27.74, 200.0)
    >>> bool(op["n_T_rpm"] < op["n_e_rpm"])
    True
    >>> ops = ifmdh_tf.steady_state(p, 27.74, np.array([0.0, 100.0, 5000.0]))
    >>> ops.ok.tolist()
    [True, True, False]
    """
    from ..parameters.files import as_params
    from ..parameters.plausibility import check_frequency, check_load_torque

    params = as_params(params)
    f_arr, T_arr = np.broadcast_arrays(np.asarray(f_s, float), np.asarray(T_l, float))
    check_frequency(params, f_arr)
    check_load_torque(params, T_arr)
    shape = f_arr.shape
    f = f_arr.ravel().copy()
    T = T_arr.ravel().copy()
    n = f.size
    bound = codegen.bind(params)
    res_fn, _, states_fn = bound.steady
    p = bound.p
    reason = np.full(n, "", dtype=object)
    bad_f = ~(np.isfinite(f) & (f > 0))
    reason[bad_f] = "f_s must be a positive, finite frequency"
    bad_T = ~np.isfinite(T)
    reason[bad_T & ~bad_f] = "T_l must be finite"
    f_safe = np.where(bad_f, 1.0, f)
    T_safe = np.where(bad_T, 0.0, T)

    w_sync = 2 * math.pi * f_safe / params.motor.pole_pairs
    s_max, t_max = motor_curves.breakdown(params, f_safe)
    s_lim = 0.999999 * s_max
    (w_e, w_m, P), scale = initial_guess(params, f_safe, T_safe, w_sync, s_max)
    u = [f_safe, T_safe]
    active = ~(bad_f | bad_T)  # reason == "" (a boolean test: reason holds Python objects)
    w_e, w_m, P, converged = _newton(
        bound.steady_newton, p, (w_e, w_m, P), u, w_sync, s_lim, scale, np.flatnonzero(active)
    )
    # final residual check (relative to the torque/flow scales)
    R = _as_vec(res_fn([w_e, w_m, P], u, p), n)
    ok = converged & active & np.all(np.isfinite(R), axis=0)
    todo = np.flatnonzero(active & ~ok)
    if todo.size:
        _explain_or_solve(bound, params, todo, (f_safe, T_safe), (w_sync, s_lim, s_max, t_max),
                          reason, (w_e, w_m, P))  # fmt: skip
    valid = active.copy()
    valid[todo] = reason[todo] == ""  # the points solved one by one keep an empty reason
    x = np.array(
        [np.broadcast_to(np.asarray(v, float), (n,)) for v in states_fn([w_e, w_m, P], u, p)]
    )
    x[:, ~valid] = np.nan
    si_arr = bound.outputs(0.0, x, [f_safe, T_safe])
    si_arr[:, ~valid] = np.nan
    si = {name: si_arr[i] for i, name in enumerate(names.OUTPUT_NAMES)}
    t_max = np.where(bad_f, np.nan, t_max)
    op = SteadyState(params, f_arr, T_arr, x, si, reason, t_max, shape)

    scalar = shape == ()
    if scalar and op.reason:
        raise OperatingPointError(
            f"no steady state at f_s = {f.item():g} Hz, T_l = {T.item():g} N·m: {op.reason}",
            f_s=f.item(), T_l=T.item(), breakdown_torque=float(t_max[0]),
        )  # fmt: skip
    if check_stability is None:
        check_stability = scalar
    if check_stability:
        _check_stability(bound, op, x, u, valid, (f, T, t_max) if scalar else None)
    check_envelope(op, strict=strict, warn=scalar if warn is None else warn)
    return op


def check_envelope(op: SteadyState, *, strict: bool, warn: bool) -> None:
    """Record (and report) the excursions of ``op`` beyond the operating envelope."""
    from . import envelope

    op.excursions = envelope.check(op.params, op._channels, T_l=op.T_l)
    kinds = envelope.flags(op.params, op._channels, T_l=op.T_l)
    if op._shape:
        lim = np.full(op._shape, "", dtype=object)
        for kind, mask in kinds.items():
            mask = np.broadcast_to(mask, op._shape)
            lim[mask] = [f"{v},{kind}" if v else kind for v in lim[mask]]
        op.limits = lim
    else:
        op.limits = ",".join(kinds)
    if not (strict or warn):
        op.warnings = [e.message() for e in op.excursions]
        return
    where = "" if op._shape else f"f_s = {op.f_s:g} Hz, T_l = {op.T_l:g} N·m"
    op.warnings = envelope.report(op.excursions, strict=strict, where=where, stacklevel=4)


def initial_guess(params, f_safe, T_safe, w_sync, s_max):
    """(ω_e, ω_m, P) from the lossless chain and the small-slip motor slope, and the
    Newton scales of the three unknowns."""
    mp, pp, hp = params.motor, params.pump, params.hydraulic_motor
    i_d, r, eta = params.drive.i_d, params.reducer.ratio, params.reducer.efficiency
    U = mp.U_boost + (mp.U_rated - mp.U_boost) * f_safe / mp.f_rated
    k_slip = mp.phases * mp.pole_pairs * U**2 / (2 * math.pi * f_safe * mp.R_r)
    w_m0 = i_d * w_sync * pp.D_p / hp.D_m
    P0 = (T_safe / (r * eta) + (hp.B_m + params.load.B_T / (r * r * eta)) * w_m0) / hp.D_m
    T_dem = i_d * (pp.D_p * P0 + pp.B_p * i_d * w_sync) + mp.B_e * w_sync
    s0 = np.clip(T_dem / k_slip, -0.5 * s_max, 0.5 * s_max)
    w_e = w_sync * (1 - s0)
    leak = (pp.C_pp + hp.C_pm) * P0
    w_m = (i_d * w_e * (pp.D_p - pp.C_wp) - leak) / (hp.D_m + hp.C_wm)
    scale = np.array([w_sync, w_sync * i_d * pp.D_p / hp.D_m + 1.0, np.abs(P0) + 1e5])
    return (w_e, w_m, P0), scale


def _explain_or_solve(bound, params, todo, inputs, limits, reason, z):
    """Points ``todo`` where Newton failed: the reason there is no steady state (beyond the
    motoring or generating breakdown torque), else the point solved on its own.  Writes
    into ``reason`` and the unknown arrays ``z`` in place."""
    f_safe, T_safe = inputs
    w_sync, s_lim, s_max, t_max = limits
    w_e, w_m, P = z
    # bracket test on the stable branch, vectorised: the e-motor balance at the breakdown
    # speed (and at the generating limit) with the hydraulic part in balance
    lo = w_sync[todo] * (1 - s_lim[todo])
    hi = w_sync[todo] * (1 + s_lim[todo])
    ut = [f_safe[todo], T_safe[todo]]
    g_lo, _ = _inner_vec(bound, lo, ut)
    g_hi, _ = _inner_vec(bound, hi, ut)
    over = g_lo < 0
    gen = ~over & (g_hi > 0)
    for k, d in zip(todo[over], t_max[todo][over] - params.motor.J_e * g_lo[over], strict=True):
        reason[k] = (
            f"the load needs {d:.4g} N·m at the e-motor, more than its breakdown torque "
            f"{t_max[k]:.4g} N·m at {f_safe[k]:g} Hz"
        )
    for k in todo[gen]:
        reason[k] = (
            "the overhauling load drives the e-motor beyond its generating breakdown "
            f"torque at {f_safe[k]:g} Hz"
        )
    for k in todo[~over & ~gen]:
        sol, why = _solve_point(bound, float(f_safe[k]), float(T_safe[k]), float(s_max[k]),
                                float(t_max[k]))  # fmt: skip
        if sol is None:
            reason[k] = why
        else:
            w_e[k], w_m[k], P[k] = sol


def _check_stability(bound, op, x, u, valid, scalar_point):
    """Steady states with a pole in the right half-plane: the reason in ``op`` (arrays), or
    an OperatingPointError when ``scalar_point`` = (f, T, breakdown torque) is given."""
    f_safe, T_safe = u
    for k in np.flatnonzero(valid):
        eig = poles_at(bound, x[:, k], [f_safe[k], T_safe[k]])
        if np.max(eig.real) > 1e-9 * max(1.0, np.max(np.abs(eig))):
            pole = eig[np.argmax(eig.real)]
            why = f"the steady state is dynamically unstable (pole {pole:.4g})"
            if scalar_point is not None:
                f, T, t_max = scalar_point
                raise OperatingPointError(
                    f"f_s = {f.item():g} Hz, T_l = {T.item():g} N·m: {why}",
                    f_s=f.item(), T_l=T.item(), breakdown_torque=float(t_max[0]),
                )  # fmt: skip
            op.reason.reshape(-1)[k] = why


def poles_at(bound, x, u, t: float = 0.0):
    """Eigenvalues of ∂f/∂x at (x, u): the stability check of a steady state.

    ``bound`` is the parameter set bound by :func:`ifmdh_tf.numeric.codegen.bind`.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.numeric import codegen
    >>> from ifmdh_tf.analysis import steady
    >>> p = ifmdh_tf.presets.paper()
    >>> op = ifmdh_tf.steady_state(p, 30.0, 50.0)
    >>> bool(max(steady.poles_at(codegen.bind(p), op.x, op.u).real) < 0)
    True
    """
    A = np.array(bound.jac_x(t, [float(v) for v in x], [float(v) for v in u], bound.p), float)
    return np.linalg.eigvals(A)


def _newton(newton_fn, p, z, u, w_sync, s_lim, scale, idx, maxiter=40):
    """Vectorised Newton on (ω_e, ω_m, P) over the points ``idx``, slip kept on the stable branch.

    ``newton_fn(z, u, p)`` gives the residual and its Jacobian together
    (:attr:`~ifmdh_tf.numeric.codegen.Bound.steady_newton`).  Converged points leave the
    working set (kept compact, so an iteration costs what its remaining points cost), and a
    batch costs as many iterations as its slowest point needs; points pinned at the
    breakdown limit for several iterations (no steady state on the stable branch) leave it
    too, unconverged.
    """
    w_e, w_m, P = (np.array(a, float) for a in z)
    conv = np.zeros(w_e.size, bool)
    we, wm, PP, u0, u1 = w_e[idx], w_m[idx], P[idx], u[0][idx], u[1][idx]
    lo, hi = w_sync[idx] * (1 - s_lim[idx]), w_sync[idx] * (1 + s_lim[idx])
    sc = scale[:, idx]
    pinned = np.zeros(idx.size, int)
    for _ in range(maxiter):
        if idx.size == 0:
            break
        R, J = newton_fn([we, wm, PP], [u0, u1], p)
        d = _solve3(J, R, idx.size)
        good = np.all(np.isfinite(d), axis=0)
        step = np.where(good, d, 0.0)
        # a step that would leave the stable branch goes half-way to the limit instead
        new = we - step[0]
        out = (new < lo) | (new > hi)
        if out.any():
            limit = np.where(new < lo, lo, hi)
            with np.errstate(divide="ignore", invalid="ignore"):
                frac = np.where(out, 0.5 * (we - limit) / step[0], 1.0)
            frac = np.clip(np.nan_to_num(frac, nan=0.0), 0.0, 1.0)
            we, wm, PP = we - frac * step[0], wm - frac * step[1], PP - frac * step[2]
            rel = np.abs(step * frac) / sc
            done = (frac == 1.0) & np.all(rel < 1e-13, axis=0) & good
            pinned = np.where(frac < 1.0, pinned + 1, 0)
        else:  # no point limited: the full step everywhere
            we, wm, PP = new, wm - step[1], PP - step[2]
            done = np.all(np.abs(step) / sc < 1e-13, axis=0) & good
            pinned[:] = 0
        leave = done | (pinned >= 6) | ~good
        if leave.any():
            gone = idx[leave]
            w_e[gone], w_m[gone], P[gone] = we[leave], wm[leave], PP[leave]
            conv[idx[done]] = True
            keep = ~leave
            idx, we, wm, PP, u0, u1 = idx[keep], we[keep], wm[keep], PP[keep], u0[keep], u1[keep]
            lo, hi, sc, pinned = lo[keep], hi[keep], sc[:, keep], pinned[keep]
    w_e[idx], w_m[idx], P[idx] = we, wm, PP
    return w_e, w_m, P, conv


def _inner_vec(bound, w_e, u):
    """Solve the motor and line balances for (ω_m, P) at fixed ω_e (vectorised Newton).

    Returns the e-motor balance residual there (rad/s², NaN where the inner solve
    fails) and the e-motor torque the hydraulic side demands.
    """
    res_fn, newton_fn = bound.steady[0], bound.steady_newton
    p = bound.p
    params = bound.params
    pp, hp = params.pump, params.hydraulic_motor
    i_d, r, eta = params.drive.i_d, params.reducer.ratio, params.reducer.efficiency
    n = w_e.size
    P = (u[1] / (r * eta)) / hp.D_m
    w_m = (i_d * w_e * (pp.D_p - pp.C_wp) - (pp.C_pp + hp.C_pm) * P) / (hp.D_m + hp.C_wm)
    ok = np.zeros(n, bool)
    for _ in range(60):
        R, J = newton_fn([w_e, w_m, P], u, p)
        R, J = _as_vec(R, n), _as_jac(J, n)
        a, b, c, d = J[1][1], J[1][2], J[2][1], J[2][2]
        det = a * d - b * c
        with np.errstate(divide="ignore", invalid="ignore"):
            dw = (d * R[1] - b * R[2]) / det
            dP = (a * R[2] - c * R[1]) / det
        w_m, P = w_m - dw, P - dP
        ok = (np.abs(dw) < 1e-12 * (np.abs(w_m) + 1)) & (np.abs(dP) < 1e-12 * (np.abs(P) + 1e5))
        if np.all(ok):
            break
    R = _as_vec(res_fn([w_e, w_m, P], u, p), n)
    g = np.where(ok, R[0], np.nan)
    return g, None


def _solve_point(bound, f, T, s_max, t_max):
    """Robust scalar solve: bracket the e-motor speed on the stable branch.

    For a given ω_e the hydraulic-motor balance and the line's flow balance are
    solved for (ω_m, P) by Newton; the e-motor balance is then a scalar function
    of ω_e, monotone on the stable branch, bracketed by brentq.
    """
    from scipy.optimize import brentq

    res_fn, newton_fn = bound.steady[0], bound.steady_newton
    p = bound.p
    params = bound.params
    mp = params.motor
    w_sync = 2 * math.pi * f / mp.pole_pairs
    u = [np.array([f]), np.array([T])]
    state = {"w_m": None, "P": None}

    def inner(w_e):
        pp, hp = params.pump, params.hydraulic_motor
        i_d, r, eta = params.drive.i_d, params.reducer.ratio, params.reducer.efficiency
        if state["w_m"] is None:
            P = (T / (r * eta)) / hp.D_m
            w_m = (i_d * w_e * (pp.D_p - pp.C_wp) - (pp.C_pp + hp.C_pm) * P) / (hp.D_m + hp.C_wm)
        else:
            w_m, P = state["w_m"], state["P"]
        for _ in range(100):
            z = [np.array([w_e]), np.array([w_m]), np.array([P])]
            R, J = newton_fn(z, u, p)
            R, J = _as_vec(R, 1)[:, 0], np.array(_as_jac(J, 1))[:, :, 0]
            sub = J[1:, 1:]
            try:
                d = np.linalg.solve(sub, R[1:])
            except np.linalg.LinAlgError:
                return None
            w_m, P = w_m - d[0], P - d[1]
            if abs(d[0]) < 1e-13 * (abs(w_m) + 1) and abs(d[1]) < 1e-13 * (abs(P) + 1e5):
                break
        else:
            return None
        state["w_m"], state["P"] = w_m, P
        z = [np.array([w_e]), np.array([w_m]), np.array([P])]
        return float(_as_vec(res_fn(z, u, p), 1)[0, 0])

    lo = w_sync * (1 - 0.999999 * s_max)
    hi = w_sync * (1 + 0.999999 * s_max)
    g_lo, g_hi = inner(lo), inner(hi)
    if g_lo is None or g_hi is None:
        return None, "the hydraulic part has no steady state for this load"
    if g_lo < 0:
        demand = t_max - mp.J_e * g_lo
        return None, (
            f"the load needs {demand:.4g} N·m at the e-motor, more than its breakdown torque "
            f"{t_max:.4g} N·m at {f:g} Hz"
        )
    if g_hi > 0:
        return None, (
            f"the overhauling load drives the e-motor beyond its generating breakdown torque "
            f"at {f:g} Hz"
        )
    try:
        w_e = brentq(lambda w: inner(w), lo, hi, xtol=1e-14 * w_sync, rtol=4e-16, maxiter=400)
    except (ValueError, RuntimeError) as exc:  # pragma: no cover - brentq on a valid bracket
        return None, f"steady-state search failed ({exc})"
    inner(w_e)
    return (w_e, state["w_m"], state["P"]), ""
