"""The steady state at a set output speed: the supply frequency and the plant's state.

:func:`speed_point` solves the plant's steady equations and the set speed together
for the eight unknowns ``y = (x, f_s)`` — the seven states and the supply frequency —
by Newton's method:

* ``ẋ(x, (f_s, T_l)) = 0``, the model's right-hand side at t = 0 (seven equations);
* ``ω_T = n_T_ref·π/30`` (the eighth),

with the generated scalar right-hand side and its Jacobians ``∂f/∂x``, ``∂f/∂u``
(:func:`ifmdh_tf.numeric.codegen.bind`), unknowns and equations scaled before each linear
solve.  It starts from a first guess of the steady state (the lossless chain with the
small-slip motor slope, as :func:`~ifmdh_tf.steady_state` starts) or from a nearby
steady state the caller has (the feedforward walks along a record so), and then from
the steady state at the first guess of f_s.  A converged point counts only on the
stable branch of the e-motor (slip below breakdown) with every pole in the left
half-plane; otherwise a secant iteration on :func:`~ifmdh_tf.steady_state` takes
over, which is also what reports a speed beyond breakdown.

Examples
--------
>>> import math, ifmdh_tf
>>> from ifmdh_tf.closed_loop.setpoint import speed_point
>>> p = ifmdh_tf.presets.paper()
>>> f, x = speed_point(p, 700.0, 100.0)
>>> round(float(x[4]) * 30 / math.pi, 9), round(ifmdh_tf.steady_state(p, f, 100.0)["n_T_rpm"], 6)
(700.0, 700.0)
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ..errors import IfmdhWarning, OperatingPointError
from ..numeric import codegen, motor_curves
from ..physics import model

__all__ = ["speed_point", "at_state", "warn_beyond_limit"]

_RPM = 30 / math.pi


def _sync_rpm_per_hz(params) -> float:
    ratio = params.drive.i_d * params.pump.D_p / params.hydraulic_motor.D_m / params.reducer.ratio
    return 60.0 / params.motor.pole_pairs * ratio


def speed_point(params, n_T_rpm: float, T_l: float, *, f0=None, x0=None, warn: bool = True):
    """``(f_s, x)``: the supply frequency [Hz] whose steady output speed is ``n_T_rpm`` [rpm]
    at load ``T_l`` [N·m], and the plant's steady state (7, SI) there.

    Parameters
    ----------
    params : Params
    n_T_rpm, T_l : float
    f0 : float, optional
        First guess of f_s [Hz] (default: the synchronous estimate).
    x0 : array_like, optional
        A nearby steady state (with ``f0`` its frequency) to start Newton from.
    warn : bool
        Report the point's excursions beyond the operating envelope as
        :func:`~ifmdh_tf.steady_state` does.

    Raises
    ------
    OperatingPointError
        When no steady state reaches the speed (beyond breakdown).
    """
    from ..analysis.steady import steady_state
    from ..parameters.files import as_params

    params = as_params(params)
    n_T_rpm, T_l = float(n_T_rpm), float(T_l)
    f_a = float(f0) if f0 is not None else n_T_rpm / _sync_rpm_per_hz(params) * 1.02
    sol = None
    if f_a > 0:
        start = np.asarray(x0, float) if x0 is not None else _first_guess(params, f_a, T_l)
        sol = _newton(params, n_T_rpm, T_l, f_a, start)
        if sol is None:
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", IfmdhWarning)
                    guess = steady_state(params, f_a, T_l, check_stability=False, warn=False)
            except OperatingPointError:
                guess = None
            if guess is not None:
                sol = _newton(params, n_T_rpm, T_l, f_a, np.asarray(guess.x, float))
    if sol is None:
        f = _secant(params, n_T_rpm, T_l, f_a)
        x = np.asarray(steady_state(params, f, T_l, warn=False).x, float)
    else:
        f, x = sol
    if warn:
        at_state(params, f, T_l, x)
    return f, x


def _first_guess(params, f: float, T_l: float) -> np.ndarray:
    """The steady-state solver's first guess at (f, T_l): all seven states."""
    from ..analysis.steady import initial_guess

    bound = codegen.bind(params)
    w_sync = 2 * math.pi * f / params.motor.pole_pairs
    s_max = float(motor_curves.breakdown(params, f)[0])
    (w_e, w_m, P), _scale = initial_guess(params, f, T_l, w_sync, s_max)
    states = bound.steady[2]([float(w_e), float(w_m), float(P)], [f, T_l], bound.p)
    return np.array([float(v) for v in states])


def _newton(params, n_T_rpm: float, T_l: float, f: float, x, maxiter: int = 40):
    """Newton on ``y = (x, f_s)``; ``(f_s, x)``, or None when it does not converge or
    converges off the stable branch (slip beyond breakdown, a right-half-plane pole)."""
    from ..analysis.steady import poles_at
    from ..numeric.results import state_scale

    bound = codegen.bind(params)
    rhs, jac_x, jac_u, p = bound.rhs, bound.jac_x, bound.jac_u, bound.p
    if x.shape != (7,) or not np.all(np.isfinite(x)):
        return None
    y = np.append(x, f)
    scale = np.append(state_scale(params, x, max(abs(f), 1.0)), max(abs(f), 1.0))
    F, J = np.empty(8), np.zeros((8, 8))
    J[7, 4] = 1.0
    try:
        for _ in range(maxiter):
            xl, u = y[:7].tolist(), [float(y[7]), T_l]
            F[:7] = rhs(0.0, xl, u, p)
            F[7] = y[4] - n_T_rpm / _RPM
            J[:7, :7] = jac_x(0.0, xl, u, p)
            J[:7, 7] = [row[0] for row in jac_u(0.0, xl, u, p)]
            Js = J * scale
            rows = np.max(np.abs(Js), axis=1)
            if not (np.all(np.isfinite(Js)) and np.all(rows > 0)):
                return None
            d = np.linalg.solve(Js / rows[:, None], F / rows) * scale
            y = y - d
            if not (np.all(np.isfinite(y)) and y[7] > 0):
                return None
            if np.all(np.abs(d) <= 1e-13 * scale):
                break
        else:
            return None
    except (np.linalg.LinAlgError, OverflowError, ZeroDivisionError, ValueError):
        return None
    f, x = float(y[7]), y[:7]
    slip = 1.0 - x[0] * params.motor.pole_pairs / (2 * math.pi * f)
    if not abs(slip) < 0.999999 * float(motor_curves.breakdown(params, f)[0]):
        return None
    eig = poles_at(bound, x, [f, T_l])
    if np.max(eig.real) > 1e-9 * max(1.0, float(np.max(np.abs(eig)))):
        return None
    return f, x


def _secant(params, n_T_rpm: float, T_l: float, f_a: float) -> float:
    """Secant iteration on :func:`~ifmdh_tf.steady_state` (the robust fallback)."""
    from ..analysis.steady import steady_state

    def n_of(f):
        with warnings.catch_warnings():  # an iterate's f_s is not the user's: no unit hints
            warnings.simplefilter("ignore", IfmdhWarning)
            return float(steady_state(params, f, T_l, warn=False)["n_T_rpm"])

    n_sync_per_hz = _sync_rpm_per_hz(params)
    try:
        n_a = n_of(f_a)
        f_b = f_a + (n_T_rpm - n_a) / n_sync_per_hz
        for _ in range(30):
            n_b = n_of(f_b)
            if abs(n_b - n_T_rpm) <= 1e-10 * max(abs(n_T_rpm), 1.0):
                return f_b
            slope = (n_b - n_a) / (f_b - f_a) if f_b != f_a else n_sync_per_hz
            f_a, n_a = f_b, n_b
            f_b = f_b + (n_T_rpm - n_b) / slope
    except OperatingPointError as exc:
        raise OperatingPointError(
            f"no supply frequency gives n_T = {n_T_rpm:g} rpm at T_l = {T_l:g} N·m: {exc}"
        ) from None
    raise OperatingPointError(f"feedforward did not converge for n_T = {n_T_rpm:g} rpm")


def at_state(params, f_s: float, T_l: float, x, *, warn: bool = True):
    """The :class:`~ifmdh_tf.analysis.steady.SteadyState` of a state ``x`` known to be steady at
    (f_s, T_l): no solve, its outputs and the envelope check (warnings as
    :func:`~ifmdh_tf.steady_state` gives them).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop.setpoint import at_state
    >>> p = ifmdh_tf.presets.paper()
    >>> op = ifmdh_tf.steady_state(p, 30.0, 80.0)
    >>> round(at_state(p, 30.0, 80.0, op.x)["n_T_rpm"] - op["n_T_rpm"], 9)
    0.0
    """
    from ..analysis.steady import SteadyState, check_envelope

    bound = codegen.bind(params)
    x = np.asarray(x, float).reshape(7)
    si_arr = bound.outputs(0.0, x, [float(f_s), float(T_l)])
    si = {name: si_arr[i] for i, name in enumerate(model.OUTPUT_NAMES)}
    t_max = motor_curves.breakdown(bound.params, float(f_s))[1]
    op = SteadyState(bound.params, f_s, T_l, x, si, np.array(""), t_max, ())
    check_envelope(op, strict=False, warn=warn)
    return op


def warn_beyond_limit(params, n_T_rpm: float, T_l: float, f: float, fc: float) -> None:
    """An IfmdhWarning: the speed ``n_T_rpm`` [rpm] at ``T_l`` [N·m] needs ``f`` [Hz], the
    inverter feeds ``fc`` (its limit), and the speed the drive reaches there.

    Examples
    --------
    >>> import warnings, ifmdh_tf
    >>> from ifmdh_tf.closed_loop.setpoint import warn_beyond_limit
    >>> with warnings.catch_warnings(record=True) as w:
    ...     warnings.simplefilter("always")
    ...     warn_beyond_limit(ifmdh_tf.presets.paper(), 3000.0, 100.0, 122.7, 70.0)
    >>> str(w[0].message)[:60]
    'n_T = 3000 rpm at T_l = 100 N·m needs f_s = 122.7 Hz, beyond'
    """
    from ..analysis.steady import steady_state
    from ..errors import IfmdhError

    which = "f_max" if fc < f else "f_min"
    try:
        n_at = float(steady_state(params, fc, T_l, warn=False)["n_T_rpm"]) if fc > 0 else 0.0
        reached = f"reaches n_T = {n_at:.5g} rpm there" if fc > 0 else "stands still there"
    except IfmdhError:
        reached = "has no steady state there"
    warnings.warn(
        f"n_T = {n_T_rpm:g} rpm at T_l = {T_l:g} N·m needs f_s = {f:.5g} Hz, beyond "
        f"inverter.{which} = {fc:g} Hz: the inverter feeds {fc:g} Hz and the drive {reached}",
        IfmdhWarning,
        stacklevel=3,
    )
