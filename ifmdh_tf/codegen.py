"""Numeric code generated from the symbolic model.

:func:`compiled` turns one specialisation of :mod:`ifmdh_tf.model` into plain
Python/numpy functions with sympy's ``lambdify`` (common-subexpression
elimination on): the fused right-hand side, its Jacobians, the outputs, the
reduced steady-state residual with its Jacobian, and parameter sensitivities.
The scalar functions use :mod:`math` (faster than numpy on scalars, which is
what an ODE solver calls); the vectorised ones use numpy.

Nothing here is typed by hand: change an equation in the model and every
function follows.  Generation takes a fraction of a second per specialisation
and is cached for the life of the process.

A :class:`Bound` pairs the generated code with one parameter set (the
parameter vector and the correction-map implementations), which is what the
simulation, steady-state and linearisation code call.
"""

from __future__ import annotations

import math
import types
from functools import cached_property, lru_cache

import numpy as np
import sympy as sp

from . import correction, model

__all__ = ["compiled", "bind", "Compiled", "Bound"]


def _scalar_ssqrt(x):
    return math.copysign(math.sqrt(abs(x)), x)


def _scalar_ssqrt_d(x):
    return 0.5 / math.sqrt(abs(x)) if x != 0 else math.inf


_SCALAR_FUNCS = {
    "ssqrt": _scalar_ssqrt,
    "ssqrt_d": _scalar_ssqrt_d,
    "pospart": lambda x: x if x > 0 else 0.0,
    "step": lambda x: 1.0 if x > 0 else 0.0,
    "qabs": lambda x: x * abs(x),
    "absd": lambda x: 2.0 * abs(x),
}


def _np_ssqrt_d(x):
    with np.errstate(divide="ignore"):
        return 0.5 / np.sqrt(np.abs(x))


_NUMPY_FUNCS = {
    "ssqrt": lambda x: np.sign(x) * np.sqrt(np.abs(x)),
    "ssqrt_d": _np_ssqrt_d,
    "pospart": lambda x: np.maximum(x, 0.0),
    "step": lambda x: np.where(np.asarray(x) > 0, 1.0, 0.0),
    "qabs": lambda x: x * np.abs(x),
    "absd": lambda x: 2.0 * np.abs(x),
}
_MAP_NAMES = ("C_p", "C_p_dw", "C_p_dP", "C_m", "C_m_dw", "C_m_dP")


def _placeholder(*_a):  # replaced by bind(); never called
    raise RuntimeError("correction map not bound")


def _lambdify(args, expr, vectorised: bool):
    funcs = dict(_NUMPY_FUNCS if vectorised else _SCALAR_FUNCS)
    funcs.update({n: _placeholder for n in _MAP_NAMES})
    mods = [funcs, "numpy" if vectorised else "math"]
    return sp.lambdify(args, expr, modules=mods, cse=True, docstring_limit=0)


def _rebind(fn, mapping: dict):
    """A copy of a generated function whose globals resolve the map names to ``mapping``."""
    g = dict(fn.__globals__)
    g.update(mapping)
    return types.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__, fn.__closure__)


class Compiled:
    """Generated functions of one specialisation ``(effects, maps)`` (parameter-free).

    Every function takes ``(t, x, u, p)``: time [s], state (7), input (2) and the
    parameter vector ordered as :attr:`param_keys`.
    """

    def __init__(self, effects: tuple, maps: tuple):
        self.effects = effects
        self.maps = maps
        self.model = model.specialise(effects, maps)
        m = self.model
        self.param_syms = m.parameters
        self.param_keys = m.parameter_keys
        self._args = [m.t, list(m.states), list(m.inputs), list(self.param_syms)]

    # -- ODE ------------------------------------------------------------------------------
    @cached_property
    def rhs(self):
        """Scalar ẋ = f(t, x, u, p) -> list of 7 floats."""
        return _lambdify(self._args, list(self.model.rhs), vectorised=False)

    @cached_property
    def rhs_vec(self):
        """Vectorised f over arrays (broadcasting)."""
        return _lambdify(self._args, list(self.model.rhs), vectorised=True)

    @cached_property
    def jac_x(self):
        """Scalar ∂f/∂x (7 × 7 nested list)."""
        m = self.model
        return _lambdify(self._args, m.rhs.jacobian(list(m.states)).tolist(), vectorised=False)

    @cached_property
    def jac_u(self):
        m = self.model
        return _lambdify(self._args, m.rhs.jacobian(list(m.inputs)).tolist(), vectorised=False)

    # -- outputs --------------------------------------------------------------------------
    @cached_property
    def output_exprs(self):
        return sp.Matrix([self.model.outputs[k] for k in model.OUTPUT_NAMES])

    @cached_property
    def out_vec(self):
        """Vectorised SI outputs in :data:`~ifmdh_tf.model.OUTPUT_NAMES` order."""
        return _lambdify(self._args, list(self.output_exprs), vectorised=True)

    @cached_property
    def out_jac_x(self):
        m = self.model
        return _lambdify(self._args, self.output_exprs.jacobian(list(m.states)).tolist(), False)

    @cached_property
    def out_jac_u(self):
        m = self.model
        return _lambdify(self._args, self.output_exprs.jacobian(list(m.inputs)).tolist(), False)

    # -- steady state -----------------------------------------------------------------------
    @cached_property
    def _steady(self):
        unknowns, residual, back = model.steady_equations(self.effects, self.maps)
        m = self.model
        args = [list(unknowns), list(m.inputs), list(self.param_syms)]
        res = _lambdify(args, list(residual), vectorised=True)
        jac = _lambdify(args, residual.jacobian(list(unknowns)).tolist(), vectorised=True)
        states = _lambdify(args, [back[s] for s in m.states], vectorised=True)
        return res, jac, states

    # -- sensitivities -----------------------------------------------------------------------
    @lru_cache(maxsize=32)  # noqa: B019 - one Compiled per specialisation, cached for the process
    def sensitivity(self, keys: tuple):
        """Scalar (∂f/∂θ, ∂h/∂θ) for the parameters ``keys`` (7×k and 9×k nested lists)."""
        syms = [model.symbol(k) for k in keys]
        fm = self.model.rhs.jacobian(syms)
        hm = self.output_exprs.jacobian(syms)
        full = [self.model.t, list(self.model.states), list(self.model.inputs),
                list(self.param_syms) + [s for s in syms if s not in self.param_syms]]  # fmt: skip
        return (
            _lambdify(full, fm.tolist(), vectorised=False),
            _lambdify(full, hm.tolist(), vectorised=False),
            tuple(k for k in keys if model.symbol(k) not in self.param_syms),
        )


    @lru_cache(maxsize=32)  # noqa: B019
    def expression(self, exprs: tuple, variables: tuple):
        """Scalar functions ``(f, grad)`` of ``exprs`` in ``variables`` (and the parameters).

        ``f(vals, p)`` returns a list, ``grad(vals, p)`` the nested Jacobian list.
        """
        mat = sp.Matrix(list(exprs))
        args = [list(variables), list(self.param_syms)]
        return (
            _lambdify(args, list(mat), vectorised=False),
            _lambdify(args, mat.jacobian(list(variables)).tolist(), vectorised=False),
        )


@lru_cache(maxsize=64)
def compiled(effects: tuple = (), maps: tuple = (False, False)) -> Compiled:
    """The (cached) generated functions of one specialisation."""
    return Compiled(tuple(effects), tuple(maps))


class Bound:
    """Generated functions bound to one parameter set.

    Attributes
    ----------
    params : Params
    code : Compiled
    p : list of float
        Parameter vector in ``code.param_keys`` order.
    """

    def __init__(self, params, code: Compiled | None = None):
        if code is None:
            code = compiled(*model.signature(params))
        self.params = params
        self.code = code
        flat = params.to_dict()
        self.p = [float(flat[k]) if k in flat else _neutral(k) for k in code.param_keys]
        pm, mm = params.pump.correction, params.hydraulic_motor.correction
        sc = {}
        vc = {}
        for prefix, cmap in (("C_p", pm), ("C_m", mm)):
            f, fw, fp = correction.scalar_functions(cmap)
            sc.update({prefix: f, prefix + "_dw": fw, prefix + "_dP": fp})
            if cmap is None:
                vc.update({prefix: f, prefix + "_dw": fw, prefix + "_dP": fp})
            else:
                vc.update(_vector_map(prefix, cmap))
        self._scalar_maps = sc
        self._vector_maps = vc

    def _s(self, fn):
        return _rebind(fn, self._scalar_maps)

    def _v(self, fn):
        return _rebind(fn, self._vector_maps)

    @cached_property
    def rhs(self):
        return self._s(self.code.rhs)

    @cached_property
    def jac_x(self):
        return self._s(self.code.jac_x)

    @cached_property
    def jac_u(self):
        return self._s(self.code.jac_u)

    @cached_property
    def out_vec(self):
        return self._v(self.code.out_vec)

    @cached_property
    def rhs_vec(self):
        return self._v(self.code.rhs_vec)

    @cached_property
    def out_jac_x(self):
        return self._s(self.code.out_jac_x)

    @cached_property
    def out_jac_u(self):
        return self._s(self.code.out_jac_u)

    @cached_property
    def steady(self):
        res, jac, states = self.code._steady
        return self._v(res), self._v(jac), self._v(states)

    def expression(self, exprs, variables):
        """Bound scalar ``(f(vals), grad(vals))`` of expressions of this model (see Compiled)."""
        f, g = self.code.expression(tuple(exprs), tuple(variables))
        f, g, p = self._s(f), self._s(g), self.p
        return (lambda vals: f(vals, p)), (lambda vals: g(vals, p))

    def outputs(self, t, x, u) -> np.ndarray:
        """SI outputs, shape (9, ...) for states ``x`` (7, ...) and inputs ``u`` (2, ...)."""
        vals = self.out_vec(t, list(x), list(u), self.p)
        return np.array(np.broadcast_arrays(*vals), dtype=float)

    def linear_matrices(self, t, x, u):
        """(A, B, C, D) of the linearisation at (t, x, u)."""
        x = [float(v) for v in x]
        u = [float(v) for v in u]
        return (
            np.array(self.jac_x(t, x, u, self.p), dtype=float),
            np.array(self.jac_u(t, x, u, self.p), dtype=float),
            np.array(self.out_jac_x(t, x, u, self.p), dtype=float),
            np.array(self.out_jac_u(t, x, u, self.p), dtype=float),
        )


def _neutral(key: str) -> float:
    # a parameter of an inactive effect that survived specialisation (never the main one)
    from .effects import CATALOGUE

    _, name, par = key.split(".")
    spec = CATALOGUE[name].param(par)
    return float(spec.default if spec.default is not None else spec.typical)


def _vector_map(prefix, cmap):
    def f(w, p):
        return correction.evaluate(cmap, w, p)

    def fw(w, p):
        return correction.gradient(cmap, w, p)[0]

    def fp(w, p):
        return correction.gradient(cmap, w, p)[1]

    return {prefix: f, prefix + "_dw": fw, prefix + "_dP": fp}


def bind(params) -> Bound:
    """Generated functions for ``params`` (cached per parameter set)."""
    return _bind_cached(params)


@lru_cache(maxsize=256)
def _bind_cached(params) -> Bound:
    return Bound(params)
