"""The augmented system of the forward sensitivities, ``z = [x; S]``, generated from the
symbolic model, and its integration on the compiled solve path.

    ẋ = f(t, x, u, θ),     Ṡ = f_x·S + f_θ      (S = ∂x/∂θ, 7 × k, row-major in z)

Its exact Jacobian is block lower-triangular, ``[[f_x, 0], [L, kron(f_x, I_k)]]`` with
``L = ∂(f_x·S + f_θ)/∂x``: the compiled path (:func:`integrate`) runs Rodas4 on the whole
system with that Jacobian (:func:`~ifmdh_tf.numeric.rosenbrock.solve_sens`), so the method
keeps its order for S, and solves each step's linear systems with the 7 × 7 factors of the
state's iteration matrix alone: the cost grows linearly with k, not with its cube.

Examples
--------
>>> from ifmdh_tf.fit import augmented
>>> args, rhs, FS, extra = augmented.augmented_system((), (False, False),
...                                                   ("hydraulic_motor.C_pm",), ())
>>> len(rhs), FS.shape, extra
(14, (7, 1), ())
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from ..errors import ParameterError
from ..numeric import codegen
from ..physics import model

__all__ = ["augmented_system", "fused_rhs", "lower_block", "compiled_module", "integrate"]


@lru_cache(maxsize=64)
def augmented_system(effects: tuple, maps: tuple, keys: tuple, vspecs: tuple):
    """The augmented system's expressions: ``(args, rhs, FS, extra)``.

    ``rhs`` is ``[f (7), f_x·S + f_θ (7·k, row-major)]``, ``FS`` the 7 × k matrix
    ``f_x·S + f_θ``, ``args`` the arguments ``(t, x, u, q, S)`` where ``q`` is the
    parameter vector followed by the values of ``extra`` keys and of the variant overrides
    (``vspecs``: ``(main_key, override_keys)`` per variant column).
    """
    import sympy as sp

    code = codegen.compiled(effects, maps)
    m = code.model
    states = list(m.states)
    syms = [model.symbol(k) for k in keys]
    extra = tuple(k for k, s in zip(keys, syms, strict=True) if s not in code.param_syms)
    cols = [m.rhs.diff(s) for s in syms]
    vsyms = []
    for j, (vkey, okeys) in enumerate(vspecs):
        subs = {}
        for ok in okeys:
            v = sp.Symbol(f"_variant_{j}_{ok.split('.')[-1]}", real=True)
            subs[model.symbol(ok)] = v
            vsyms.append(v)
        cols.append(m.rhs.diff(model.symbol(vkey)).subs(subs))
    k = len(cols)
    S = sp.Matrix(7, k, lambda i, j: sp.Symbol(f"_S_{i}_{j}", real=True))
    rhs = list(m.rhs)
    FS = m.rhs.jacobian(states) * S + sp.Matrix.hstack(*cols) if k else sp.zeros(7, 0)
    rhs += list(FS)
    args = [m.t, states, list(m.inputs),
            list(code.param_syms) + [model.symbol(e) for e in extra] + vsyms, list(S)]  # fmt: skip
    return args, rhs, FS, extra


@lru_cache(maxsize=64)
def fused_rhs(effects: tuple, maps: tuple, keys: tuple, vspecs: tuple):
    """One generated scalar function for the augmented right-hand side.

    ``g(t, x, u, q, S) -> [f (7), f_x·S + f_θ (7·k, row-major)]`` (see
    :func:`augmented_system`).  Sharing the common subexpressions of f, f_x and f_θ in one
    function is several times faster than calling them separately.
    """
    args, rhs, _FS, extra = augmented_system(effects, maps, keys, vspecs)
    return codegen.lambdify(args, rhs, vectorised=False), extra


@lru_cache(maxsize=64)
def lower_block(effects: tuple, maps: tuple, keys: tuple, vspecs: tuple):
    """Generated ``L(t, x, u, q, S) -> ∂(f_x·S + f_θ)/∂x`` (nested, 7·k × 7, rows in S's
    row-major order): the lower-left block of the augmented system's exact Jacobian
    ``[[f_x, 0], [L, kron(f_x, I_k)]]``, which a Rosenbrock method needs for its order."""
    import sympy as sp

    args, _rhs, FS, _extra = augmented_system(effects, maps, keys, vspecs)
    low = sp.Matrix(list(FS)).jacobian(args[1])
    # a number as a float: numba types a row of integer zeros as a list of int
    low = low.applyfunc(lambda e: sp.Float(e) if e.is_Number else e)
    return codegen.lambdify(args, low.tolist(), vectorised=False)


def compiled_module(bound, jit, keys: tuple, vspecs: tuple):
    """The compiled module of the augmented system of ``keys`` and the variants ``vspecs``
    for ``bound``'s specialisation, and a note: ``(None, None)`` when the compiled path is
    off (``jit``, see :func:`ifmdh_tf.numeric.jit.enabled`), ``(None, note)`` when the model
    cannot be compiled (correction maps).  Without parameter columns, the plant's module.

    Raises
    ------
    ParameterError
        For ``jit=True`` without numba.
    """
    from ..numeric import jit as _jit
    from ..numeric import solver

    if not _jit.enabled(jit):
        if jit:
            raise ParameterError("jit=True needs numba: pip install 'ifmdh_tf[jit]'")
        return None, None
    if any(bound.code.maps):
        return None, solver.MAPS_NOTE
    if not keys and not vspecs:
        return solver.plant_module(bound), None
    spec = (bound.code.effects, bound.code.maps, tuple(keys), tuple(vspecs))
    fused = solver.function_source(fused_rhs(*spec)[0], "fused")
    fns = (fused, bound.code.generated_source("jac_x"), _lower_source(spec, fused))
    return solver.sens_module(*fns, len(keys) + len(vspecs)), None


@lru_cache(maxsize=64)
def _lower_source(spec: tuple, fused: str) -> str:
    """The source of :func:`lower_block` of ``spec``, kept in the cache folder under the
    augmented right-hand side's source (which determines it, with this generator, the
    helper functions' derivatives and sympy's version): its symbolic generation, seconds for
    a probe with every candidate effect, is paid once per machine, not once per process."""
    import inspect

    import sympy

    from ..numeric import solver
    from ..physics import functions

    key = "\n".join([fused, inspect.getsource(lower_block), inspect.getsource(functions),
                     sympy.__version__])  # fmt: skip
    return solver.cached_text("low", key, lambda: solver.function_source(lower_block(*spec), "low"))


def integrate(mod, p, q, sig, z0, t_eval, rtol, atol, kt: int):
    """The augmented system from ``z0`` over ``t_eval`` on the compiled path: ``(Z, stats)``,
    ``Z`` of shape (len(t_eval), 7·(kt+1)) as odeint gives it; ``p`` the parameter vector,
    ``q`` it with the keys' and the variants' values, ``atol`` per entry of z."""
    from ..numeric import solver

    table = solver.input_table(sig)
    if kt == 0:
        Z, stats = solver.run(mod, z0, t_eval, sig.kinks, rtol, atol,
                              (table, None, np.asarray(p, float)))  # fmt: skip
    else:
        data = (table, None, np.asarray(q, float), np.asarray(p, float))
        Z, stats = solver.run_sens(mod, z0, t_eval, sig.kinks, rtol, atol, data, kt)
    return Z.T, stats
