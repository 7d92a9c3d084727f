"""Numeric code generated from the symbolic model.

:func:`compiled` turns one specialisation of :mod:`ifmdh_tf.physics.model` into plain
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

sympy and the symbolic model are imported where code is generated: binding a parameter
set whose specialisation is pre-generated and running its functions (a steady state,
``ifmdh steady``) needs neither.
"""

from __future__ import annotations

from functools import cached_property, lru_cache

import numpy as np

from ..physics import correction
from ..physics.names import model_value, signature
from . import pycode, runtime

__all__ = ["compiled", "bind", "Compiled", "Bound", "lambdify", "hoisted", "source_of",
           "PREGENERATED"]  # fmt: skip


#: generated Python source of expressions (sympy's lambdify with the toolbox's printer and cse)
_lambdify = pycode.generate


def lambdify(args, expr, *, vectorised: bool):
    """Generate a function from model expressions the way the toolbox does everywhere.

    Scalar functions use :mod:`math`, vectorised ones numpy; the model's helper
    functions (signed square root, correction maps, ...) are resolved, the maps once
    the function is bound to a parameter set with :meth:`Bound.bind_function`.

    Examples
    --------
    >>> import sympy as sp
    >>> from ifmdh_tf.numeric import codegen
    >>> x = sp.Symbol("x")
    >>> codegen.lambdify([x], [x**2, sp.exp(x)], vectorised=False)(0.0)
    [0.0, 1.0]
    """
    return _lambdify(args, expr, vectorised)


class _Hoist:
    """Replace the subexpressions that depend on the symbols ``fixed`` only by constants."""

    def __init__(self, fixed):
        self.fixed = frozenset(fixed)
        self.table: dict = {}  # expression of the parameters -> its constant symbol

    def const(self, e):
        import sympy as sp

        c = self.table.get(e)
        if c is None:
            c = self.table[e] = sp.Symbol(f"_c{len(self.table)}", real=True)
        return c

    def _fixed(self, e) -> bool:
        import sympy as sp

        return isinstance(e, sp.Expr) and (e.is_number or e.free_symbols <= self.fixed)

    def __call__(self, e):
        import sympy as sp

        if not isinstance(e, sp.Basic) or e.is_Atom and not e.is_Symbol:
            return e
        if isinstance(e, sp.Expr) and e.free_symbols and e.free_symbols <= self.fixed:
            return self.const(e)
        if isinstance(e, (sp.Add, sp.Mul)):
            fixed = [a for a in e.args if self._fixed(a)]
            rest = [self(a) for a in e.args if not self._fixed(a)]
            if fixed and not all(a.is_Number for a in fixed):
                return e.func(self.const(e.func(*fixed)), *rest)
            return e.func(*fixed, *rest)
        if not e.args:
            return e
        return e.func(*[self(a) for a in e.args])


def hoisted(args, named: dict, fixed, *, let=()):
    """Generate scalar functions of expressions with their parameter-only parts precomputed.

    Every subexpression of ``named``'s expressions (each a list, or a nested list such
    as a Jacobian) that depends on the symbols ``fixed`` alone (the parameters) becomes
    a constant, computed once per parameter set by ``prep``; what an ODE solver calls
    is left with the work that depends on its arguments.  ``let`` holds ``(symbol,
    expression)`` pairs computed first, in order, and used by the expressions through
    their symbols (a signal that feeds several equations).  Common subexpressions are
    eliminated over all entries, nested lists included.

    Returns ``{name: (fn, prep)}``: ``fn(*args, c)`` with its constants ``c = prep(p)``
    for the values ``p`` of ``fixed``.

    Examples
    --------
    >>> import sympy as sp
    >>> from ifmdh_tf.numeric import codegen
    >>> x, a, b, y = sp.symbols("x a b y")
    >>> fns = codegen.hoisted([[x]], {"f": [y * (a + b)**2 + x]}, [a, b], let=[(y, 2 * x)])
    >>> f, prep = fns["f"]
    >>> prep([1.0, 2.0]), f([1.0], prep([1.0, 2.0]))
    ([9.0], [19.0])
    """
    import sympy as sp

    hoist = _Hoist(fixed)
    let = [(s, hoist(sp.sympify(e))) for s, e in let]
    bodies = {}
    for name, expr in named.items():
        nested = bool(expr) and isinstance(expr[0], list)
        width = len(expr[0]) if nested else 0
        flat = [e for row in expr for e in row] if nested else list(expr)
        bodies[name] = ([hoist(sp.sympify(e)) for e in flat], width)
    order = list(hoist.table.values())
    inverse = {c: e for e, c in hoist.table.items()}
    out = {}
    for name, (flat, width) in bodies.items():
        free = set().union(*(e.free_symbols for e in flat), *(e.free_symbols for _s, e in let))
        used = [c for c in order if c in free]
        fn = _lambdify([*args, used], flat, False, cse=_cse_with(let, width))
        out[name] = (fn, _lambdify([list(fixed)], [inverse[c] for c in used], False))
    return out


def _cse_with(let, width: int):
    """A ``cse`` for lambdify: the ``let`` bindings first (each with its own common
    subexpressions), then those of the flat expression list, reshaped to rows of
    ``width`` (0: a flat list)."""

    def cse(flat):
        import sympy as sp

        reps = []
        names = sp.numbered_symbols("_l")
        for s, e in let:
            r, (red,) = sp.cse([e], symbols=names)
            reps += [*r, (s, red)]
        r, red = sp.cse(flat, symbols=sp.numbered_symbols("_x"))
        if width:
            red = [red[i : i + width] for i in range(0, len(red), width)]
        return reps + r, red

    return cse


def _spec_table():
    """name -> (vectorised, builder(model, compiled) -> (args, expression)) of generated code."""

    def ode(expr_of):
        def build(m, c):
            return [m.t, list(m.states), list(m.inputs), list(c.param_syms)], expr_of(m, c)

        return build

    def steady(which):
        def build(m, c):
            from ..physics import model

            unknowns, residual, back = model.steady_equations(c.effects, c.maps)
            args = [list(unknowns), list(m.inputs), list(c.param_syms)]
            if which == "res":
                return args, list(residual)
            if which == "jac":
                return args, residual.jacobian(list(unknowns)).tolist()
            if which == "newton":  # residual and Jacobian at once, terms shared
                return args, [list(residual), residual.jacobian(list(unknowns)).tolist()]
            return args, [back[s] for s in m.states]

        return build

    X = lambda m: list(m.states)  # noqa: E731
    U = lambda m: list(m.inputs)  # noqa: E731
    return {
        "rhs": (False, ode(lambda m, c: list(m.rhs))),
        "jac_x": (False, ode(lambda m, c: m.rhs.jacobian(X(m)).tolist())),
        "jac_u": (False, ode(lambda m, c: m.rhs.jacobian(U(m)).tolist())),
        "out_jac_x": (False, ode(lambda m, c: c.output_exprs.jacobian(X(m)).tolist())),
        "out_jac_u": (False, ode(lambda m, c: c.output_exprs.jacobian(U(m)).tolist())),
        "rhs_vec": (True, ode(lambda m, c: list(m.rhs))),
        "out_vec": (True, ode(lambda m, c: list(c.output_exprs))),
        "steady_res": (True, steady("res")),
        "steady_jac": (True, steady("jac")),
        "steady_states": (True, steady("states")),
        "steady_newton": (True, steady("newton")),
    }


_SPECS = _spec_table()
#: specialisations whose code ships pre-generated in ifmdh_tf/numeric/_generated.py
PREGENERATED = (((), (False, False)), ((), (True, False)), ((), (False, True)), ((), (True, True)))


def _sig_key(effects, maps) -> str:
    return f"{','.join(effects) or 'nominal'}|{int(maps[0])}{int(maps[1])}"


def source_of(fn, name: str) -> str:
    """The source of a function lambdify generated, normalised for the pre-generated module:
    its arguments ``_arg0, _arg1, ...`` and its name ``name``."""
    import inspect
    import re

    src = inspect.getsource(fn)
    dummies: list = []
    for d in re.findall(r"_Dummy_\d+", src):
        if d not in dummies:
            dummies.append(d)
    for i, d in enumerate(dummies):
        src = re.sub(rf"\b{d}\b", f"_arg{i}", src)
    return src.replace("def _lambdifygenerated(", f"def {name}(", 1)


def _pregenerated(key: str):
    try:
        from . import _generated
    except ImportError:  # pragma: no cover - the module ships with the package
        return None
    return _generated.CODE.get(key)


class Compiled:
    """Generated functions of one specialisation ``(effects, maps)`` (parameter-free).

    Every ODE function takes ``(t, x, u, p)``: time [s], state (7), input (2) and the
    parameter vector ordered as ``param_keys``; the steady-state functions take
    ``(z, u, p)`` with ``z = (ω_e, ω_m, P)``.  Functions come from the pre-generated
    module for the common specialisations (:data:`PREGENERATED`, kept current by a test)
    and are generated on first use otherwise.

    Examples
    --------
    >>> from ifmdh_tf.numeric import codegen
    >>> c = codegen.compiled((), (False, False))
    >>> c.param_keys[:2]
    ('motor.phases', 'motor.pole_pairs')
    """

    def __init__(self, effects: tuple, maps: tuple):
        self.effects = effects
        self.maps = maps
        self._pre = _pregenerated(_sig_key(effects, maps))
        if self._pre is not None:
            self.param_keys = tuple(self._pre["param_keys"])
        else:
            self.param_keys = self.model.parameter_keys
        self._fns: dict = {}

    @cached_property
    def model(self):
        from ..physics import model

        return model.specialise(self.effects, self.maps)

    @cached_property
    def param_syms(self):
        from ..physics import model

        return tuple(model.symbol(k) for k in self.param_keys)

    @cached_property
    def output_exprs(self):
        import sympy as sp

        from ..physics import model

        return sp.Matrix([self.model.outputs[k] for k in model.OUTPUT_NAMES])

    def function(self, name: str):
        """The generated function ``name`` (see ``_spec_table``)."""
        fn = self._fns.get(name)
        if fn is None:
            vec, _build = _SPECS[name]
            if self._pre is not None and name in self._pre["sources"]:
                fn = runtime.from_source(self._pre["sources"][name], name, vec)
            else:
                args, expr = _build(self.model, self)
                fn = _lambdify(args, expr, vec)
            self._fns[name] = fn
        return fn

    def generated_source(self, name: str) -> str:
        """The Python source of the function ``name`` as it runs: the pre-generated text when
        the specialisation ships pre-generated, else that of the function generated now."""
        if self._pre is not None and name in self._pre["sources"]:
            return self._pre["sources"][name]
        src = self._fns.get(("source", name))
        if src is None:  # read once: the compiled path asks for it on every run
            src = self._fns[("source", name)] = source_of(self.function(name), name)
        return src

    def source(self, name: str) -> str:
        """Normalised Python source of the generated function ``name`` (for the cache module)."""
        vec, build = _SPECS[name]
        args, expr = build(self.model, self)
        return source_of(_lambdify(args, expr, vec), name)

    rhs = property(lambda self: self.function("rhs"))
    jac_x = property(lambda self: self.function("jac_x"))
    jac_u = property(lambda self: self.function("jac_u"))
    out_jac_x = property(lambda self: self.function("out_jac_x"))
    out_jac_u = property(lambda self: self.function("out_jac_u"))
    rhs_vec = property(lambda self: self.function("rhs_vec"))
    out_vec = property(lambda self: self.function("out_vec"))

    @property
    def _steady(self):
        return (self.function("steady_res"), self.function("steady_jac"),
                self.function("steady_states"))  # fmt: skip

    # -- sensitivities -----------------------------------------------------------------------
    @lru_cache(maxsize=32)  # noqa: B019 - one Compiled per specialisation, cached for the process
    def sensitivity(self, keys: tuple):
        """Scalar (∂f/∂θ, ∂h/∂θ) for the parameters ``keys`` (7×k and 9×k nested lists)."""
        from ..physics import model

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
    def expression(self, exprs: tuple, variables: tuple, vectorised: bool = False):
        """Functions ``(f, grad)`` of ``exprs`` in ``variables`` (and the parameters).

        ``f(vals, p)`` returns a list, ``grad(vals, p)`` the nested Jacobian list; with
        ``vectorised`` they take and return arrays (numpy).
        """
        import sympy as sp

        mat = sp.Matrix(list(exprs))
        args = [list(variables), list(self.param_syms)]
        return (
            _lambdify(args, list(mat), vectorised=vectorised),
            _lambdify(args, mat.jacobian(list(variables)).tolist(), vectorised=vectorised),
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

    Examples
    --------
    >>> import numpy as np, ifmdh_tf
    >>> from ifmdh_tf.numeric import codegen
    >>> b = codegen.bind(ifmdh_tf.presets.paper())
    >>> A, B, C, D = b.linear_matrices(0.0, np.ones(7), [30.0, 50.0])
    >>> A.shape, B.shape, C.shape
    ((7, 7), (7, 2), (9, 7))
    """

    def __init__(self, params, code: Compiled | None = None):
        if code is None:
            code = compiled(*signature(params))
        self.params = params
        self.code = code
        flat = params.to_dict()
        self.p = [model_value(k, flat[k]) if k in flat else _neutral(k) for k in code.param_keys]
        pm, mm = params.pump.correction, params.hydraulic_motor.correction
        sc: dict = {}
        vc: dict = {}
        for prefix, cmap in (("C_p", pm), ("C_m", mm)):
            names = (prefix, prefix + "_dw", prefix + "_dP")
            sc.update(zip(names, correction.scalar_functions(cmap), strict=True))
            vc.update(zip(names, correction.vector_functions(cmap), strict=True))
        self._scalar_maps = sc
        self._vector_maps = vc

    def _s(self, fn):
        return runtime.rebind(fn, self._scalar_maps)

    def _v(self, fn):
        return runtime.rebind(fn, self._vector_maps)

    def bind_function(self, fn, *, vectorised: bool):
        """``fn`` (from :func:`lambdify`) with this parameter set's correction maps resolved.

        Examples
        --------
        >>> import ifmdh_tf
        >>> from ifmdh_tf.numeric import codegen
        >>> from ifmdh_tf.physics import model
        >>> b = codegen.bind(ifmdh_tf.presets.paper())
        >>> m = model.specialise((), (True, False))
        >>> w, P = m.states[1], m.states[6]
        >>> f = codegen.lambdify([w, P], [model.C_p(w, P)], vectorised=False)
        >>> b.bind_function(f, vectorised=False)(100.0, 1e7)   # no pump map in the preset
        [0.0]
        """
        return self._v(fn) if vectorised else self._s(fn)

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

    @cached_property
    def steady_newton(self):
        """Vectorised ``(z, u, p) -> [residual, Jacobian]`` of the steady equations, computed
        together (their common terms once): what a Newton step needs."""
        return self._v(self.code.function("steady_newton"))

    def expression(self, exprs, variables, vectorised: bool = False):
        """Bound ``(f(vals), grad(vals))`` of expressions of this model (see Compiled)."""
        f, g = self.code.expression(tuple(exprs), tuple(variables), vectorised)
        bind_ = self._v if vectorised else self._s
        f, g, p = bind_(f), bind_(g), self.p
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
    # a parameter of an inactive effect that survived specialisation (never the main one),
    # or of an absent relief valve (K = 0: no relief flow)
    from ..physics.effects import spec_of

    if key.startswith("relief_valve."):
        return 0.0
    ekey, par = key.split(".", 1)[1].rsplit(".", 1)
    spec = spec_of(ekey).param(par)
    return float(spec.default if spec.default is not None else spec.typical)


def bind(params) -> Bound:
    """Generated functions for ``params`` (cached per parameter set).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.numeric import codegen
    >>> p = ifmdh_tf.presets.paper()
    >>> b = codegen.bind(p)
    >>> op = ifmdh_tf.steady_state(p, 30.0, 50.0)
    >>> bool(max(abs(v) for v in b.rhs(0.0, list(op.x), list(op.u), b.p)) < 1e-6)
    True
    """
    from ..parameters.files import as_params

    return _bind_cached(as_params(params))


@lru_cache(maxsize=256)
def _bind_cached(params) -> Bound:
    return Bound(params)


def generate_module(sections=()) -> str:
    """Source of ``ifmdh_tf/numeric/_generated.py``: the code of :data:`PREGENERATED`, from the
    model.

    ``sections``: further ``NAME = {...}`` blocks (lines) from the modules that generate code
    on top of this one (the loop's, :func:`ifmdh_tf.closed_loop.loopgen.generated_section`).
    """
    import sympy

    lines = [
        '"""Pre-generated numeric code of the common model specialisations.',
        "",
        "GENERATED by ifmdh_tf.numeric.codegen from the symbolic model "
        "(ifmdh_tf.physics.model) - do not edit.",
        "Regenerate with:  python tools/regenerate.py",
        "tests/test_codegen.py fails when this file is out of date with the model.",
        '"""',
        "",
        "# fmt: off",
        f"SYMPY_VERSION = {sympy.__version__!r}",
        "CODE = {",
    ]
    for effects, maps in PREGENERATED:
        c = Compiled.__new__(Compiled)
        c.effects, c.maps, c._pre, c._fns = effects, maps, None, {}
        c.param_keys = c.model.parameter_keys
        lines.append(f"    {_sig_key(effects, maps)!r}: {{")
        lines.append(f"        'param_keys': {tuple(c.param_keys)!r},")
        lines.append("        'sources': {")
        for name in _SPECS:
            lines.append(f"            {name!r}: {c.source(name)!r},")
        lines.append("        },")
        lines.append("    },")
    lines.append("}")
    from .motor_curves import numeric_sources

    lines.append("MOTOR = {")
    for name, src in numeric_sources().items():
        lines.append(f"    {name!r}: {src!r},")
    lines.append("}")
    for section in sections:
        lines.extend(section)
    return "\n".join(lines) + "\n"
