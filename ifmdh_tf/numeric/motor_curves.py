"""The motor's torque and breakdown curves as vectorised numpy functions.

They are the expressions of :mod:`ifmdh_tf.physics.motor` (Eq. (1)), pre-generated into
``ifmdh_tf.numeric._generated`` (``MOTOR``) so that evaluating them needs no sympy; a
test keeps the pre-generated text equal to a fresh generation.
"""

from __future__ import annotations

import numpy as np

__all__ = ["torque_curve", "breakdown", "numeric_sources"]


def _motor_kwargs(params):
    m = params.motor
    return dict(m=m.phases, n_p=m.pole_pairs, R_s=m.R_s, R_r=m.R_r, X_ls=m.X_ls, X_lr=m.X_lr,
                U_rated=m.U_rated, f_rated=m.f_rated, U_boost=m.U_boost,
                field_weakening=1.0 if m.field_weakening else 0.0)  # fmt: skip


_NUMERIC: dict = {}
_MOTOR_ARGS = ("m", "n_p", "R_s", "R_r", "X_ls", "X_lr", "U_rated", "f_rated", "U_boost",
               "field_weakening")  # fmt: skip


def _numeric_exprs():
    """(args, expression) of the vectorised motor functions, from the symbolic ones."""
    import sympy as sp

    from ..physics import motor

    syms = {n: sp.Symbol(n, positive=True) for n in _MOTOR_ARGS}
    fw = syms["field_weakening"] = sp.Symbol("field_weakening", real=True)  # 1 (true), 0 (false)
    f, w = sp.symbols("f_s omega_e", positive=True)
    fr, wr = sp.symbols("f_s omega_e", real=True)
    ps = [syms[n] for n in _MOTOR_ARGS]

    def both(fn, *a):  # fw·(with field weakening) + (1 − fw)·(without): exact for fw = 1, 0
        kw = {k: v for k, v in syms.items() if k != "field_weakening"}
        return fw * fn(*a, **kw, field_weakening=True) + (1 - fw) * fn(
            *a, **kw, field_weakening=False
        )

    return {
        "torque": ([fr, wr, *ps], both(motor.torque, wr, fr)),
        "slip": ([f, *ps], motor.breakdown_slip(f, **syms)),
        "tmax": ([f, *ps], both(motor.breakdown_torque, f)),
    }


def numeric_sources() -> dict:
    """Normalised numpy source of the motor functions (for the pre-generated module)."""
    import inspect

    import sympy as sp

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
            import sympy as sp

            for name, (args, expr) in _numeric_exprs().items():
                _NUMERIC[name] = sp.lambdify(args, expr, "numpy")
        _NUMERIC["names"] = _MOTOR_ARGS
    return _NUMERIC


def torque_curve(params, f_s, omega_e):
    """T_e [N·m] of the parameter set's motor at ``f_s`` [Hz] and ``omega_e`` [rad/s].

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.numeric import motor_curves
    >>> p = ifmdh_tf.presets.paper()
    >>> float(motor_curves.torque_curve(p, 50.0, 2 * 3.141592653589793 * 50 / 2))  # synchronous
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
    >>> from ifmdh_tf.numeric import motor_curves
    >>> s, t = motor_curves.breakdown(ifmdh_tf.presets.paper(), 50.0)
    >>> bool(0 < s < 1 and t > 0)
    True
    """
    n = _numeric()
    kw = _motor_kwargs(params)
    f = np.asarray(f_s, float)
    args = [kw[k] for k in n["names"]]
    return n["slip"](f, *args) + 0 * f, n["tmax"](f, *args) + 0 * f
