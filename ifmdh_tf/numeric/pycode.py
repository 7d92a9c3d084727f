"""Python source of model expressions: sympy's ``lambdify`` as the toolbox uses it.

Two things differ from a plain ``lambdify(..., cse=True)``, both for speed and neither
changing a value beyond rounding (``tests/test_codegen.py`` compares every generated function
with a plain ``lambdify`` of its expressions):

- common subexpressions are eliminated over all entries of a nested list too (a Jacobian):
  sympy's own ``cse=True`` leaves nested lists as they are;
- numpy code prints a ``Piecewise`` as nested ``where`` instead of ``select``.

:mod:`ifmdh_tf.numeric.codegen` generates the model's functions with :func:`generate`.
"""

from __future__ import annotations

from functools import lru_cache

from . import runtime

__all__ = ["generate", "numpy_printer", "flatten", "unflatten", "cse_nested"]


def generate(args, expr, vectorised: bool, cse=True):
    """sympy's ``lambdify`` of ``expr`` as the toolbox generates code: math (scalar) or numpy
    (``vectorised``) with the model's helper functions, the correction maps as placeholders
    (bound per parameter set), common subexpressions eliminated over every entry
    (:func:`cse_nested`; or ``cse``: a callable, or False) and, in numpy code, a Piecewise as
    nested ``where`` (:func:`numpy_printer`).

    Examples
    --------
    >>> import sympy as sp
    >>> from ifmdh_tf.numeric import pycode
    >>> x = sp.Symbol("x")
    >>> f = pycode.generate([x], [[x**2 + 1, sp.exp(x**2 + 1)]], vectorised=False)
    >>> f(0.0)
    [[1.0, 2.718281828459045]]
    """
    funcs = dict(runtime.NUMPY_FUNCS if vectorised else runtime.SCALAR_FUNCS)
    funcs.update({n: runtime.placeholder for n in runtime.MAP_NAMES})
    mods = [funcs, "numpy" if vectorised else "math"]
    import sympy as sp

    printer = None
    if vectorised:
        printer = numpy_printer()(
            {"fully_qualified_modules": False, "inline": True, "allow_unknown_functions": True,
             "user_functions": {k: k for k in funcs}}
        )  # fmt: skip
    if cse is True:
        cse = cse_nested
    return sp.lambdify(args, expr, modules=mods, cse=cse, docstring_limit=0, printer=printer)


@lru_cache(maxsize=1)
def numpy_printer():
    """sympy's NumPyPrinter class, with a Piecewise printed as nested ``where`` (the same
    values as its ``select``: the first true condition wins; a fraction of the cost on arrays).

    Examples
    --------
    >>> import sympy as sp
    >>> from ifmdh_tf.numeric import pycode
    >>> x = sp.Symbol("x")
    >>> pycode.numpy_printer()().doprint(sp.Piecewise((1, x > 0), (x, True)))
    'numpy.where(numpy.greater(x, 0), 1, x)'
    """
    import sympy as sp
    from sympy.printing.numpy import NumPyPrinter

    class Printer(NumPyPrinter):
        def _print_Piecewise(self, expr):
            last = expr.args[-1]
            out = self._print(last.expr) if last.cond == sp.true else self._print(sp.nan)
            pieces = expr.args[:-1] if last.cond == sp.true else expr.args
            where = self._module_format(self._module + ".where")
            for piece in reversed(pieces):
                out = f"{where}({self._print(piece.cond)}, {self._print(piece.expr)}, {out})"
            return out

    return Printer


def flatten(expr):
    """Leaves of a nested list and its shape (None for a leaf, else the shapes of the items).

    Examples
    --------
    >>> from ifmdh_tf.numeric import pycode
    >>> leaves, shape = pycode.flatten([1, [2, 3]])
    >>> leaves, pycode.unflatten(iter(leaves), shape)
    ([1, 2, 3], [1, [2, 3]])
    """
    if isinstance(expr, (list, tuple)):
        parts = [flatten(e) for e in expr]
        return [leaf for leaves, _ in parts for leaf in leaves], [shape for _, shape in parts]
    return [expr], None


def unflatten(leaves, shape):
    """The nested list of :func:`flatten`'s ``shape`` from the iterator ``leaves``."""
    if shape is None:
        return next(leaves)
    return [unflatten(leaves, s) for s in shape]


def cse_nested(expr):
    """sympy's ``cse`` over all entries of ``expr``, nested lists (Jacobians) included: lambdify's
    own ``cse=True`` leaves a nested list as it is, so every shared term of a Jacobian was
    computed once per entry."""
    import sympy as sp

    flat, shape = flatten(expr)
    reps, red = sp.cse(flat)
    return reps, unflatten(iter(red), shape)
