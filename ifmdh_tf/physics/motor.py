"""Induction motor under constant-V/f control, paper Eq. (1) (:ref:`model-equations`).

    U_s = min(U_boost + (U_rated − U_boost)·abs(f_s)/f_rated, U_rated)   (field weakening)
    U_s = U_boost + (U_rated − U_boost)·abs(f_s)/f_rated                 (without it)
    X = (X_ls + X_lr)·f_s/f_rated
    ω_sync = 2π·f_s/n_p        S = (ω_sync − ω_e)/ω_sync
    T_e = m·n_p·U_s²·(R_r/S) / (2π·f_s·[(R_s + R_r/S)² + X²])

Above ``f_rated`` the inverter holds the voltage at ``U_rated`` (field weakening:
the flux, and with it the breakdown torque, falls as 1/f_s²).  ``[motor] field_weakening =
false`` is the paper's model, which has no voltage ceiling: U_s keeps rising with f_s and
the flux stays constant (the paper's "nearly 16 times" for a reducer of ratio 4 at about
63 Hz needs it).  A negative ``f_s``
reverses the phase sequence: the voltage follows abs(f_s) and the torque is odd in
(f_s, ω_e).

The torque is written in the slip speed s_ω = ω_sync − ω_e (numerator and
denominator multiplied by ω_sync²; n_p·ω_sync = 2π·f_s):

    T_e = m·U_s²·R_r·s_ω / ((R_s·s_ω + R_r·ω_sync)² + X²·s_ω² + (R_r·ω_0)²·exp(−(ω_sync/ω_0)²))

Without the last term this is Eq. (1) exactly, for every f_s ≠ 0, with T_e = 0 at
synchronous speed instead of a division by zero.  That term is a regularisation
at standstill of the supply field: Eq. (1) has no magnetising branch, so at
(f_s, ω_e) → (0, 0) its torque is not defined (its generating breakdown torque
grows like 1/f_s, and with a boost voltage the DC stator current would brake
with a torque ∝ 1/ω_e).  The floor (R_r·ω_0)², ω_0 = :data:`OMEGA_0` = 1 rad/s, is
switched on by a Gaussian in ω_sync only within a few ω_0 of f_s = 0 (above
abs(ω_sync) ≈ 6·ω_0 it changes nothing in double precision), so T_e is a smooth,
bounded function of (f_s, ω_e) everywhere.  At f_s = 0 it gives a DC-braking-like
torque T_e = −m·U_boost²·R_r·ω_e / (R_s²·ω_e² + (R_r·ω_0)²) (zero without boost).
The breakdown formulas below are those of Eq. (1) (valid wherever the floor is off).

The functions that build expressions import sympy when called; the numeric curves of a
parameter set (:func:`ifmdh_tf.numeric.motor_curves.torque_curve`,
:func:`ifmdh_tf.numeric.motor_curves.breakdown`) run the pre-generated code and do without it.
"""

from __future__ import annotations

__all__ = [
    "OMEGA_0",
    "vf_voltage",
    "reactance",
    "sync_speed",
    "slip",
    "torque",
    "torque_as_printed",
    "breakdown_slip",
    "breakdown_torque",
]


#: speed scale of the standstill regularisation of Eq. (1) [rad/s]
OMEGA_0 = 1.0


def _is_number(*vals) -> bool:
    return all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals)


def vf_voltage(f_s, U_rated, f_rated, U_boost=0, field_weakening=True):
    """Stator phase voltage of the V/f law [V].

    ``U_boost + (U_rated − U_boost)·abs(f_s)/f_rated``; with ``field_weakening`` held at
    ``U_rated`` above ``f_rated``.  Plain numbers give a float; sympy expressions give a
    ``Piecewise`` (``field_weakening`` may then be a symbol taking 1 for true and 0 for
    false: the voltage is held where ``fw > 0`` and ``lin > U_rated``).

    Examples
    --------
    >>> from ifmdh_tf.physics import motor
    >>> motor.vf_voltage(25.0, 230.0, 50.0)
    115.0
    >>> motor.vf_voltage(63.0, 230.0, 50.0)      # field weakening
    230.0
    >>> motor.vf_voltage(63.0, 230.0, 50.0, field_weakening=False)   # the paper's model
    289.8
    """
    if _is_number(f_s, U_rated, f_rated, U_boost) and isinstance(field_weakening, bool):
        lin = U_boost + (U_rated - U_boost) * abs(f_s) / f_rated
        return min(lin, float(U_rated)) if field_weakening else lin
    import sympy as sp

    lin = U_boost + (U_rated - U_boost) * sp.Abs(f_s) / f_rated
    held = sp.Piecewise((U_rated, lin > U_rated), (lin, True))
    if field_weakening is True:
        return held
    if field_weakening is False:
        return lin
    return sp.Piecewise((held, sp.Gt(field_weakening, 0)), (lin, True))


def reactance(f_s, X_ls, X_lr, f_rated):
    """Total leakage reactance at the supply frequency [ohm].

    Examples
    --------
    >>> from ifmdh_tf.physics import motor
    >>> motor.reactance(25.0, 0.35, 0.35, 50.0)
    0.35
    """
    return (X_ls + X_lr) * f_s / f_rated


def sync_speed(f_s, n_p):
    """Synchronous speed of the stator field [rad/s].

    Examples
    --------
    >>> from ifmdh_tf.physics import motor
    >>> round(float(motor.sync_speed(50.0, 2)), 4)
    157.0796
    """
    import sympy as sp

    return 2 * sp.pi * f_s / n_p


def slip(omega_e, f_s, n_p):
    """Slip S = (ω_sync − ω_e)/ω_sync [-].

    Examples
    --------
    >>> from ifmdh_tf.physics import motor
    >>> round(float(motor.slip(150.0, 50.0, 2)), 4)
    0.0451
    """
    w = sync_speed(f_s, n_p)
    return (w - omega_e) / w


def torque_of_slip(S, f_s, m, n_p, R_s, R_r, U_s, X):
    """Eq. (1) as a function of slip, regular at S = 0 [N·m]."""
    import sympy as sp

    return m * n_p * U_s**2 * R_r * S / (2 * sp.pi * f_s * ((R_s * S + R_r) ** 2 + X**2 * S**2))


def torque_of_slip_speed(s_w, w_sync, m, R_s, R_r, U_s, X, omega_0=OMEGA_0):
    """Eq. (1) in the slip speed s_ω = ω_sync − ω_e, regularised at ω_sync → 0 [N·m].

    Examples
    --------
    >>> import math
    >>> from ifmdh_tf.physics import motor
    >>> w = math.pi * 50.0                     # 50 Hz, two pole pairs
    >>> a = float(motor.torque_of_slip_speed(0.02 * w, w, 3, 0.1, 0.08, 230.9, 0.7))
    >>> b = float(motor.torque_of_slip(0.02, 50.0, 3, 2, 0.1, 0.08, 230.9, 0.7))
    >>> abs(a - b) < 1e-9 * b
    True
    """
    import sympy as sp

    floor = (R_r * omega_0) ** 2 * sp.exp(-((w_sync / omega_0) ** 2))
    return m * U_s**2 * R_r * s_w / ((R_s * s_w + R_r * w_sync) ** 2 + X**2 * s_w**2 + floor)


def torque(
    omega_e, f_s, *, m, n_p, R_s, R_r, X_ls, X_lr, U_rated, f_rated, U_boost=0, field_weakening=True
):
    """Electromagnetic torque T_e(ω_e, f_s), Eq. (1), field weakening optional [N·m].

    Finite and smooth for every (ω_e, f_s), f_s = 0 and negative included (see the
    module notes for the standstill regularisation).

    Examples
    --------
    >>> import math
    >>> from ifmdh_tf.physics import motor
    >>> kw = dict(m=3, n_p=2, R_s=0.1, R_r=0.08, X_ls=0.35, X_lr=0.35, U_rated=230.9, f_rated=50.0)
    >>> abs(float(motor.torque(math.pi * 50, 50.0, **kw))) < 1e-9   # synchronous: no torque
    True
    """
    U_s = vf_voltage(f_s, U_rated, f_rated, U_boost, field_weakening)
    X = reactance(f_s, X_ls, X_lr, f_rated)
    w_sync = sync_speed(f_s, n_p)
    return torque_of_slip_speed(w_sync - omega_e, w_sync, m, R_s, R_r, U_s, X)


def torque_as_printed(S, f_s, m, n_p, R_s, R_r, U_s, X):
    """Eq. (1) literally as printed (singular at S = 0); for reference checks only.

    Examples
    --------
    >>> from ifmdh_tf.physics import motor
    >>> round(float(motor.torque_as_printed(0.02, 50.0, 3, 2, 0.1, 0.08, 230.9, 0.7)), 1)
    235.4
    """
    import sympy as sp

    return m * n_p * U_s**2 * (R_r / S) / (2 * sp.pi * f_s * ((R_s + R_r / S) ** 2 + X**2))


def _breakdown():
    import sympy as sp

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
    >>> from ifmdh_tf.physics import motor
    >>> round(float(motor.breakdown_slip(50.0, R_s=0.0, R_r=0.1, X_ls=0.5, X_lr=0.5,
    ...     f_rated=50.0)), 6)
    0.1
    """
    (S, f, m, n, Rs, Rr, U, X), s_max, _t = _bd()
    return s_max.subs({Rs: R_s, Rr: R_r, X: reactance(f_s, X_ls, X_lr, f_rated)})


def breakdown_torque(
    f_s, *, m, n_p, R_s, R_r, X_ls, X_lr, U_rated, f_rated, U_boost=0, field_weakening=True
):
    """Maximum motoring torque of Eq. (1) at ``f_s`` [N·m] (independent of R_r).

    Examples
    --------
    >>> from ifmdh_tf.physics import motor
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
            U: vf_voltage(f_s, U_rated, f_rated, U_boost, field_weakening),
            X: reactance(f_s, X_ls, X_lr, f_rated),
        }
    )


# ------------------------------------------------------------------------------------------
# numeric helpers for a parameter set (generated from the expressions above)
# ------------------------------------------------------------------------------------------
