"""Induction motor under constant-V/f control, paper Eq. (1) (MODEL.md §2).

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
    """Stator phase voltage of the V/f law [V]."""
    return U_boost + (U_rated - U_boost) * f_s / f_rated


def reactance(f_s, X_ls, X_lr, f_rated):
    """Total leakage reactance at the supply frequency [ohm]."""
    return (X_ls + X_lr) * f_s / f_rated


def sync_speed(f_s, n_p):
    """Synchronous speed of the stator field [rad/s]."""
    return 2 * sp.pi * f_s / n_p


def slip(omega_e, f_s, n_p):
    """Slip S = (ω_sync − ω_e)/ω_sync [-]."""
    w = sync_speed(f_s, n_p)
    return (w - omega_e) / w


def torque_of_slip(S, f_s, m, n_p, R_s, R_r, U_s, X):
    """Eq. (1) as a function of slip, regular at S = 0 [N·m]."""
    return m * n_p * U_s**2 * R_r * S / (2 * sp.pi * f_s * ((R_s * S + R_r) ** 2 + X**2 * S**2))


def torque(omega_e, f_s, *, m, n_p, R_s, R_r, X_ls, X_lr, U_rated, f_rated, U_boost=0):
    """Electromagnetic torque T_e(ω_e, f_s), Eq. (1) [N·m]."""
    U_s = vf_voltage(f_s, U_rated, f_rated, U_boost)
    X = reactance(f_s, X_ls, X_lr, f_rated)
    return torque_of_slip(slip(omega_e, f_s, n_p), f_s, m, n_p, R_s, R_r, U_s, X)


def torque_as_printed(S, f_s, m, n_p, R_s, R_r, U_s, X):
    """Eq. (1) literally as printed (singular at S = 0); for reference checks only."""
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
    """Slip of the maximum (breakdown) motoring torque, derived by sympy from dT_e/dS = 0."""
    (S, f, m, n, Rs, Rr, U, X), s_max, _t = _bd()
    return s_max.subs({Rs: R_s, Rr: R_r, X: reactance(f_s, X_ls, X_lr, f_rated)})


def breakdown_torque(f_s, *, m, n_p, R_s, R_r, X_ls, X_lr, U_rated, f_rated, U_boost=0):
    """Maximum motoring torque of Eq. (1) at ``f_s`` [N·m] (independent of R_r)."""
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


_NUMERIC = {}


def _numeric():
    if not _NUMERIC:
        names = ("m", "n_p", "R_s", "R_r", "X_ls", "X_lr", "U_rated", "f_rated", "U_boost")
        syms = {n: sp.Symbol(n, positive=True) for n in names}
        f, w = sp.symbols("f_s omega_e", positive=True)
        args = [f, w] + [syms[n] for n in names]
        _NUMERIC["torque"] = sp.lambdify(args, torque(w, f, **syms), "numpy")
        _NUMERIC["slip"] = sp.lambdify([f] + [syms[n] for n in names],
                                        breakdown_slip(f, **syms), "numpy")  # fmt: skip
        _NUMERIC["tmax"] = sp.lambdify([f] + [syms[n] for n in names],
                                        breakdown_torque(f, **syms), "numpy")  # fmt: skip
        _NUMERIC["names"] = names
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

