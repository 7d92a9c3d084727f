"""Induction motor under constant-V/f control, paper Eq. (1) (:ref:`model-equations`).

    U_s = U_boost + (U_rated − U_boost)·f_s/f_rated        X = (X_ls + X_lr)·f_s/f_rated
    ω_sync = 2π·f_s/n_p        S = (ω_sync − ω_e)/ω_sync
    T_e = m·n_p·U_s²·(R_r/S) / (2π·f_s·[(R_s + R_r/S)² + X²])

The functions build sympy expressions (they also accept plain numbers).  The
torque is written with numerator and denominator multiplied by S², which is
the same function for S ≠ 0 and takes its limit T_e = 0 at synchronous speed
instead of dividing by zero; a test checks the identity with the printed form.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

__all__ = [
    "vf_voltage",
    "reactance",
    "sync_speed",
    "slip",
    "torque",
    "torque_as_printed",
    "breakdown_slip",
    "breakdown_torque",
]


def vf_voltage(f_s, U_rated, f_rated, U_boost=0):
    """Stator phase voltage of the V/f law [V].

    Examples
    --------
    >>> from ifmdh_tf import motor
    >>> motor.vf_voltage(25.0, 230.0, 50.0)
    115.0
    """
    return U_boost + (U_rated - U_boost) * f_s / f_rated


def reactance(f_s, X_ls, X_lr, f_rated):
    """Total leakage reactance at the supply frequency [ohm].

    Examples
    --------
    >>> from ifmdh_tf import motor
    >>> motor.reactance(25.0, 0.35, 0.35, 50.0)
    0.35
    """
    return (X_ls + X_lr) * f_s / f_rated


def sync_speed(f_s, n_p):
    """Synchronous speed of the stator field [rad/s].

    Examples
    --------
    >>> from ifmdh_tf import motor
    >>> round(float(motor.sync_speed(50.0, 2)), 4)
    157.0796
    """
    return 2 * sp.pi * f_s / n_p


def slip(omega_e, f_s, n_p):
    """Slip S = (ω_sync − ω_e)/ω_sync [-].

    Examples
    --------
    >>> from ifmdh_tf import motor
    >>> round(float(motor.slip(150.0, 50.0, 2)), 4)
    0.0451
    """
    w = sync_speed(f_s, n_p)
    return (w - omega_e) / w


def torque_of_slip(S, f_s, m, n_p, R_s, R_r, U_s, X):
    """Eq. (1) as a function of slip, regular at S = 0 [N·m]."""
    return m * n_p * U_s**2 * R_r * S / (2 * sp.pi * f_s * ((R_s * S + R_r) ** 2 + X**2 * S**2))


def torque(omega_e, f_s, *, m, n_p, R_s, R_r, X_ls, X_lr, U_rated, f_rated, U_boost=0):
    """Electromagnetic torque T_e(ω_e, f_s), Eq. (1) [N·m].

    Examples
    --------
    >>> import math
    >>> from ifmdh_tf import motor
    >>> kw = dict(m=3, n_p=2, R_s=0.1, R_r=0.08, X_ls=0.35, X_lr=0.35, U_rated=230.9, f_rated=50.0)
    >>> abs(float(motor.torque(math.pi * 50, 50.0, **kw))) < 1e-9   # synchronous: no torque
    True
    """
    U_s = vf_voltage(f_s, U_rated, f_rated, U_boost)
    X = reactance(f_s, X_ls, X_lr, f_rated)
    return torque_of_slip(slip(omega_e, f_s, n_p), f_s, m, n_p, R_s, R_r, U_s, X)


def torque_as_printed(S, f_s, m, n_p, R_s, R_r, U_s, X):
    """Eq. (1) literally as printed (singular at S = 0); for reference checks only.

    Examples
    --------
    >>> from ifmdh_tf import motor
    >>> round(float(motor.torque_as_printed(0.02, 50.0, 3, 2, 0.1, 0.08, 230.9, 0.7)), 1)
    235.4
    """
    return m * n_p * U_s**2 * (R_r / S) / (2 * sp.pi * f_s * ((R_s + R_r / S) ** 2 + X**2))


def _breakdown():
    S, f, m, n, Rs, Rr, U, X = sp.symbols("S f m n R_s R_r U X", positive=True)
    T = torque_of_slip(S, f, m, n, Rs, Rr, U, X)
    roots = sp.solve(sp.numer(sp.together(sp.diff(T, S))), S)
    s_max = [r for r in roots if r.is_positive][0]
    return (S, f, m, n, Rs, Rr, U, X), s_max, sp.simplify(T.subs(S, s_max))


_BREAKDOWN = None


def _bd():
    global _BREAKDOWN
    if _BREAKDOWN is None:
        _BREAKDOWN = _breakdown()
    return _BREAKDOWN


def breakdown_slip(f_s, *, R_s, R_r, X_ls, X_lr, f_rated, **_):
    """Slip of the maximum (breakdown) motoring torque, derived by sympy from dT_e/dS = 0.

    Examples
    --------
    >>> from ifmdh_tf import motor
    >>> round(float(motor.breakdown_slip(50.0, R_s=0.0, R_r=0.1, X_ls=0.5, X_lr=0.5,
    ...     f_rated=50.0)), 6)
    0.1
    """
    (S, f, m, n, Rs, Rr, U, X), s_max, _t = _bd()
    return s_max.subs({Rs: R_s, Rr: R_r, X: reactance(f_s, X_ls, X_lr, f_rated)})


def breakdown_torque(f_s, *, m, n_p, R_s, R_r, X_ls, X_lr, U_rated, f_rated, U_boost=0):
    """Maximum motoring torque of Eq. (1) at ``f_s`` [N·m] (independent of R_r).

    Examples
    --------
    >>> from ifmdh_tf import motor
    >>> t1 = motor.breakdown_torque(50.0, m=3, n_p=2, R_s=0.1, R_r=0.08, X_ls=0.35, X_lr=0.35,
    ...     U_rated=230.9, f_rated=50.0)
    >>> t2 = motor.breakdown_torque(50.0, m=3, n_p=2, R_s=0.1, R_r=0.3, X_ls=0.35, X_lr=0.35,
    ...     U_rated=230.9, f_rated=50.0)
    >>> abs(float(t1 - t2)) < 1e-9     # independent of the rotor resistance
    True
    """
    (S, f, mm, n, Rs, Rr, U, X), _s, t_max = _bd()
    return t_max.subs(
        {
            f: f_s,
            mm: m,
            n: n_p,
            Rs: R_s,
            Rr: R_r,
            U: vf_voltage(f_s, U_rated, f_rated, U_boost),
            X: reactance(f_s, X_ls, X_lr, f_rated),
        }
    )


# ------------------------------------------------------------------------------------------
# numeric helpers for a parameter set (generated from the expressions above)
# ------------------------------------------------------------------------------------------
def _motor_kwargs(params):
    m = params.motor
    return dict(m=m.phases, n_p=m.pole_pairs, R_s=m.R_s, R_r=m.R_r, X_ls=m.X_ls, X_lr=m.X_lr,
                U_rated=m.U_rated, f_rated=m.f_rated, U_boost=m.U_boost)  # fmt: skip


_NUMERIC: dict = {}
_MOTOR_ARGS = ("m", "n_p", "R_s", "R_r", "X_ls", "X_lr", "U_rated", "f_rated", "U_boost")


def _numeric_exprs():
    """(args, expression) of the vectorised motor functions, from the expressions above."""
    syms = {n: sp.Symbol(n, positive=True) for n in _MOTOR_ARGS}
    f, w = sp.symbols("f_s omega_e", positive=True)
    ps = [syms[n] for n in _MOTOR_ARGS]
    return {
        "torque": ([f, w, *ps], torque(w, f, **syms)),
        "slip": ([f, *ps], breakdown_slip(f, **syms)),
        "tmax": ([f, *ps], breakdown_torque(f, **syms)),
    }


def numeric_sources() -> dict:
    """Normalised numpy source of the motor functions (for the pre-generated module)."""
    import inspect

    out = {}
    for name, (args, expr) in _numeric_exprs().items():
        src = inspect.getsource(sp.lambdify(args, expr, "numpy", docstring_limit=0))
        out[name] = src.replace("def _lambdifygenerated(", f"def {name}(", 1)
    return out


def _numeric():
    if not _NUMERIC:
        try:
            from ._generated import MOTOR as sources
        except ImportError:  # pragma: no cover - the module ships with the package
            sources = None
        if sources:
            for name, src in sources.items():
                ns = dict(vars(np))
                ns.update({"numpy": np, "pi": np.pi})
                exec(compile(src, f"<ifmdh_tf generated {name}>", "exec"), ns)  # package text
                _NUMERIC[name] = ns[name]
        else:
            for name, (args, expr) in _numeric_exprs().items():
                _NUMERIC[name] = sp.lambdify(args, expr, "numpy")
        _NUMERIC["names"] = _MOTOR_ARGS
    return _NUMERIC


def torque_curve(params, f_s, omega_e):
    """T_e [N·m] of the parameter set's motor at ``f_s`` [Hz] and ``omega_e`` [rad/s].

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf import motor
    >>> p = ifmdh_tf.presets.paper()
    >>> float(motor.torque_curve(p, 50.0, 2 * 3.141592653589793 * 50 / 2))  # synchronous
    0.0
    """
    n = _numeric()
    kw = _motor_kwargs(params)
    return n["torque"](np.asarray(f_s, float), np.asarray(omega_e, float),
                       *[kw[k] for k in n["names"]])  # fmt: skip


def breakdown(params, f_s):
    """Breakdown slip [-] and breakdown torque [N·m] of the motor at ``f_s`` [Hz].

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf import motor
    >>> s, t = motor.breakdown(ifmdh_tf.presets.paper(), 50.0)
    >>> bool(0 < s < 1 and t > 0)
    True
    """
    n = _numeric()
    kw = _motor_kwargs(params)
    f = np.asarray(f_s, float)
    args = [kw[k] for k in n["names"]]
    return n["slip"](f, *args) + 0 * f, n["tmax"](f, *args) + 0 * f
