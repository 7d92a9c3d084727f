"""C code of one parameter set's model, printed from the symbolic model.

:func:`generate` takes the :class:`~ifmdh_tf.physics.model.SymbolicModel` of a parameter set
(``model.specialise(*model.signature(params))``) and prints, with sympy's C99 code
printer and common-subexpression elimination, every function the FMU needs:

* ``ifmdh_rhs`` — the right-hand side ẋ = f(t, x, u, θ);
* ``ifmdh_outputs`` — the SI outputs of the data-file channels;
* ``ifmdh_jacobian`` — ∂f/∂x, ∂f/∂u, ∂h/∂x, ∂h/∂u (analytic, for
  ``fmi2GetDirectionalDerivative``);
* ``ifmdh_steady`` / ``ifmdh_steady_states`` — the reduced steady-state residual, its
  Jacobian and the back-substitution to the full state
  (:func:`ifmdh_tf.physics.model.steady_equations`), used by the C Newton solver that starts the
  FMU at the steady state of its start inputs.

The helper functions of the symbolic model (signed square root, positive part, signed
square, correction maps and their derivatives) are emitted as small C functions; the
correction maps become fixed tables with the bilinear, edge-clamped lookup of
:mod:`ifmdh_tf.physics.correction`.  Nothing about the equations is written here: a term added to
the symbolic model appears in the C code without a change to this module.  A function the
printer cannot express raises :class:`~ifmdh_tf.fmu.errors.ExportError`.

Examples
--------
>>> import ifmdh_tf
>>> from ifmdh_tf.fmu import ccode
>>> gen = ccode.generate(ifmdh_tf.presets.paper())
>>> gen.nx, gen.nu, len(gen.param_keys) > 20
(7, 2, True)
>>> "void ifmdh_rhs(" in gen.source
True
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp
from sympy.printing.c import C99CodePrinter

from ..closed_loop import inverter
from ..numeric import codegen
from ..physics import model
from .compose import compose
from .errors import ExportError

__all__ = ["generate", "GeneratedModel", "HELPERS"]

#: C bodies of the symbolic model's helper functions (argument ``x``), by sympy name
HELPERS = {
    "ssqrt": "return copysign(sqrt(fabs(x)), x);",
    "ssqrt_d": "return 0.5 / sqrt(fmax(fabs(x), 1.0));",  # numeric.runtime.SSQRT_FLOOR
    "pospart": "return x > 0.0 ? x : 0.0;",
    "step": "return x > 0.0 ? 1.0 : 0.0;",
    "qround": "return floor(x + 0.5);",
    "qabs": "return x * fabs(x);",
    "absd": "return 2.0 * fabs(x);",
}
#: correction-map functions: sympy name -> (map prefix, which value: 0 map, 1 d/dspeed, 2 d/dP)
_MAP_FUNCS = {
    "C_p": ("C_p", 0), "C_p_dw": ("C_p", 1), "C_p_dP": ("C_p", 2),
    "C_m": ("C_m", 0), "C_m_dw": ("C_m", 1), "C_m_dP": ("C_m", 2),
}  # fmt: skip
#: parameter-set sections that do not enter the dynamics (an operating envelope, checked and
#: reported by the toolbox, never enforced): the FMU leaves them out
NOT_DYNAMIC = frozenset({"limits", "sensors"})  # sensors: the resolution is fixed in the outputs
#: map prefix -> parameter-set section that holds the table
MAP_SECTIONS = {"C_p": "pump", "C_m": "hydraulic_motor"}


@dataclass(frozen=True)
class GeneratedModel:
    """The C source of one parameter set and what the FMU description needs to know.

    Attributes
    ----------
    source : str
        C code (a translation unit included by the FMI wrapper).
    symbolic : FmuModel
        The plant composed with its inverter limits (:mod:`.compose`).
    param_keys : tuple of str
        Dotted parameter keys, in the order of the C parameter vector ``p``.
    param_values : tuple of float
        The parameter set's values of ``param_keys``.
    output_names : tuple of str
        SI outputs (:data:`~ifmdh_tf.physics.names.OUTPUT_NAMES` names, then ``f_s_fed`` with an
        ``[inverter]``) in the order of ``ifmdh_outputs``.
    nx, nu, nz : int
        Number of states, inputs and steady-state unknowns.
    start : tuple of float
        Default start inputs (f_s [Hz], T_l [N·m]).
    x_nominal : tuple of float
        Nominal magnitude of each state (SI; the solver's absolute-tolerance scale).
    """

    source: str
    symbolic: object
    param_keys: tuple
    param_values: tuple
    output_names: tuple
    nx: int
    nu: int
    nz: int
    start: tuple
    x_nominal: tuple

    @property
    def ny(self) -> int:
        return len(self.output_names)


class _Printer(C99CodePrinter):
    """C99 printer that refuses anything it cannot print (no partial code)."""

    def __init__(self, user_functions):
        super().__init__({"user_functions": user_functions, "strict": True})


def _vector_symbols(name: str, syms) -> dict:
    return {s: sp.Symbol(f"{name}[{i}]", real=True) for i, s in enumerate(syms)}


def _function_names(exprs) -> set:
    names = set()
    for e in exprs:
        for f in e.atoms(sp.Function):
            mod = type(f).__module__
            if isinstance(f, sp.core.function.AppliedUndef) or not mod.startswith("sympy"):
                names.add(type(f).__name__)
    return names


def _check_functions(exprs) -> None:
    unknown = sorted(_function_names(exprs) - set(HELPERS) - set(_MAP_FUNCS))
    if unknown:
        raise ExportError(
            f"the model uses function(s) {', '.join(unknown)} that have no C implementation "
            "in the FMU exporter"
        )


def _user_functions() -> dict:
    uf = {name: f"ifmdh_{name}" for name in HELPERS}
    uf.update({name: f"ifmdh_map_{name}" for name in _MAP_FUNCS})
    return uf


def _body(printer, subs: dict, targets: list) -> list:
    """C statements for ``targets`` = [(lvalue, expr)], with common subexpressions."""
    exprs = [sp.sympify(e).xreplace(subs) for _, e, _ in targets]
    keep = [i for i, e in enumerate(exprs) if not (e.is_number and e == 0 and targets[i][2])]
    reps, red = sp.cse([exprs[i] for i in keep], symbols=sp.numbered_symbols("c_"))
    lines = [f"    const double {printer.doprint(s)} = {printer.doprint(v)};" for s, v in reps]
    for i, e in zip(keep, red, strict=True):
        lines.append(f"    {targets[i][0]} = {printer.doprint(e)};")
    return lines


def _function(printer, signature: str, subs: dict, targets: list, zero=()) -> str:
    lines = [f"{signature}", "{"]
    lines += [f"    memset({name}, 0, sizeof(double) * {n});" for name, n in zero]
    lines += _body(printer, subs, targets)
    lines.append("}")
    return "\n".join(lines)


def _targets(name: str, mat, sparse: bool) -> list:
    """[(lvalue, expr, may_skip_zero)] for a vector or a row-major matrix."""
    rows = mat.tolist() if hasattr(mat, "tolist") else [[e] for e in mat]
    ncol = len(rows[0]) if rows else 0
    out = []
    for i, row in enumerate(rows):
        for j, e in enumerate(row):
            out.append((f"{name}[{i * ncol + j}]", e, sparse))
    return out


def _map_tables(params, used: set) -> list:
    lines = []
    for prefix, section in MAP_SECTIONS.items():
        if not any(_MAP_FUNCS[n][0] == prefix for n in used & set(_MAP_FUNCS)):
            continue
        cmap = getattr(params, section).correction
        if cmap is None:  # pragma: no cover - specialise() removes absent maps
            raise ExportError(f"the model uses {prefix} but '{section}.correction' is absent")

        def arr(vals):
            return ", ".join(repr(float(v)) for v in vals)

        ns, np_ = cmap.values.shape
        lines += [
            f"/* correction map {prefix}: [{section}.correction], {ns} speeds x {np_} pressures */",
            f"static const double {prefix}_speeds[{ns}] = {{{arr(cmap.speeds)}}};",
            f"static const double {prefix}_pressures[{np_}] = {{{arr(cmap.pressures)}}};",
            f"static const double {prefix}_values[{ns * np_}] = {{{arr(cmap.values.ravel())}}};",
            f"static const ifmdh_table {prefix}_table = {{{ns}, {np_}, {prefix}_speeds, "
            f"{prefix}_pressures, {prefix}_values}};",
        ]
    for name in sorted(used & set(_MAP_FUNCS)):
        prefix, which = _MAP_FUNCS[name]
        lines.append(
            f"static double ifmdh_map_{name}(double w, double P) "
            f"{{ return ifmdh_bilinear(&{prefix}_table, w, P, {which}); }}"
        )
    return lines


def _helpers(used: set) -> list:
    return [
        f"static double ifmdh_{name}(double x) {{ {HELPERS[name]} }}"
        for name in sorted(used & set(HELPERS))
    ]


def check_expressible(params) -> None:
    """Refuse a parameter set whose model the FMU cannot carry, naming what is missing.

    Every numeric parameter of the set must be a parameter of the symbolic model (or belong
    to a section that does not enter the dynamics, :data:`NOT_DYNAMIC`): an effect or a
    limit applied outside the equations, such as ``sensor_delay``, cannot be exported (a
    Model-Exchange FMU has no delay buffer).

    Examples
    --------
    >>> import ifmdh_tf
    >>> p = ifmdh_tf.presets.paper().with_effect("sensor_delay", delay=0.01)
    >>> try:
    ...     check_expressible(p)
    ... except Exception as exc:
    ...     print(type(exc).__name__)
    ExportError
    """
    sym = model.specialise(*model.signature(params))
    used = set(sym.parameter_keys) | set(compose(params).inverter_keys)
    for key, value in params.to_dict().items():
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            continue
        section = key.split(".")[0]
        if key in used or section == "effects" or section in NOT_DYNAMIC:
            continue
        if key == "inverter.ramp":  # ramp = 0: no rate limit, nothing to carry
            continue
        raise ExportError(
            f"parameter '{key}' is not part of the model equations, so the FMU cannot carry it"
        )
    for eff in params.effects:
        for name, value in eff.values.items():
            if not isinstance(value, (int, float)):
                continue
            key = f"effects.{eff.key}.{name}"
            if key not in used:
                raise ExportError(
                    f"effect '{eff.key}' cannot be exported: its parameter '{key}' is not part "
                    "of the model equations (it is applied outside them)"
                )


def _config(params, start, sym) -> tuple:
    """(state nominals, C lines): defaults, the reference steady state for the start-up
    continuation, and the nominals."""
    from ..analysis.steady import steady_state
    from ..simulation.fast_path import state_scale

    unknowns = sym.steady[0]
    idx = [list(sym.states).index(z) for z in unknowns]
    inv, f0 = params.inverter, float(start[0])
    if inv is not None:  # the plant runs at rest on the clamped command
        f0 = float(inverter.clamp(f0, inv.f_min, inv.f_max))
    try:
        op = steady_state(params, f0, float(start[1]))
    except Exception as exc:  # IfmdhError: the start inputs have no steady state
        raise ExportError(f"no steady state at the start inputs {tuple(start)}: {exc}") from None
    x0 = [float(v) for v in op.x]
    z0 = [x0[i] for i in idx]
    nom = [float(v) for v in state_scale(params, x0, max(f0, 1.0))]
    if inv is not None:  # the ramp state: a frequency up to f_max
        nom += [max(abs(float(inv.f_max)), 1.0)] * (len(sym.states) - len(nom))

    def arr(name, vals):
        return f"static const double {name}[{len(vals)}] = {{{', '.join(map(repr, vals))}}};"

    p = _values(params, sym)
    return nom, [
        arr("ifmdh_p_default", p or [0.0]),
        arr("ifmdh_u_default", [float(v) for v in start]),
        arr("ifmdh_z_ref", z0),
        arr("ifmdh_z_scale", [nom[i] for i in idx]),
        arr("ifmdh_x_nominal", nom),
        f"static const int ifmdh_z_index[{len(idx)}] = {{{', '.join(map(str, idx))}}};",
    ]


def _param_syms(code, sym) -> list:
    return list(code.param_syms) + [model.symbol(k) for k in sym.inverter_keys]


def _values(params, sym) -> list:
    """The parameter vector ``p``: the plant's bound values, then the inverter limits."""
    inv = [float(getattr(params.inverter, k.split(".")[1])) for k in sym.inverter_keys]
    return [float(v) for v in codegen.bind(params).p] + inv


def _functions(code, sym, printer) -> list:
    """The model functions as C text."""
    t = sym.t
    X = _vector_symbols("x", sym.states)
    U = _vector_symbols("u", sym.inputs)
    P = _vector_symbols("p", _param_syms(code, sym))
    ode = {**X, **U, **P}
    nx, nu = len(sym.states), len(sym.inputs)
    outs = sp.Matrix([sym.outputs[n] for n in sym.output_order])
    ny = outs.shape[0]
    args = "double t, const double *x, const double *u, const double *p"
    unknowns, residual, back = sym.steady
    nz = len(unknowns)
    st = {**_vector_symbols("z", unknowns), **U, **P}
    jac = (
        _targets("A", sym.rhs.jacobian(list(sym.states)), True)
        + _targets("B", sym.rhs.jacobian(list(sym.inputs)), True)
        + _targets("C", outs.jacobian(list(sym.states)), True)
        + _targets("D", outs.jacobian(list(sym.inputs)), True)
    )
    stead = _targets("res", residual, False) + _targets(
        "jac", residual.jacobian(list(unknowns)), True
    )
    if t.name != "t":  # pragma: no cover - the model's time symbol is t
        raise ExportError("the model's time symbol must be named t")
    return [
        _function(printer, f"static void ifmdh_rhs({args}, double *dx)", ode,
                  _targets("dx", sym.rhs, False)),
        _function(printer, f"static void ifmdh_outputs({args}, double *y)", ode,
                  _targets("y", outs, False)),
        _function(printer, f"static void ifmdh_jacobian({args}, double *A, double *B, "
                  "double *C, double *D)", ode, jac,
                  zero=[("A", nx * nx), ("B", nx * nu), ("C", ny * nx), ("D", ny * nu)]),
        _function(printer, "static void ifmdh_steady(const double *z, const double *u, "
                  "const double *p, double *res, double *jac)", st, stead,
                  zero=[("jac", nz * nz)]),
        _function(printer, "static void ifmdh_steady_states(const double *z, const double *u, "
                  "const double *p, double *x)", st,
                  [(f"x[{i}]", back[s], False) for i, s in enumerate(sym.states)]),
    ]  # fmt: skip


def output_names() -> tuple:
    """SI outputs of the data-file channels, in channel order."""
    return tuple(si for si, _ in model.CHANNELS.values())


def generate(params, start=None) -> GeneratedModel:
    """Generate the C model of ``params``.

    Parameters
    ----------
    params : Params
    start : (float, float), optional
        Default start inputs (f_s [Hz], T_l [N·m]); default ``(motor.f_rated, 0)``.  The
        steady state there is the FMU's reference point for its start-up solver.

    Raises
    ------
    ExportError
        When the model holds something the exporter cannot print to C.
    """
    check_expressible(params)
    sig = model.signature(params)
    code = codegen.compiled(*sig)
    sym = compose(params)
    if start is None:
        start = (params.motor.f_rated, 0.0)
    unknowns, residual, back = sym.steady
    outs = [sym.outputs[n] for n in sym.output_order]
    everything = list(sym.rhs) + outs + list(residual) + list(back.values())
    _check_functions(everything)
    printer = _Printer(_user_functions())
    nx, nu, nz = len(sym.states), len(sym.inputs), len(unknowns)
    keys = tuple(code.param_keys) + sym.inverter_keys
    head = [
        "/* GENERATED by ifmdh_tf.fmu.ccode from the symbolic model (ifmdh_tf.physics.model) for "
        "the",
        f" * parameter set '{params.name}'; active effects: {', '.join(sig[0]) or 'none'}.",
        " * Do not edit: export the FMU again instead. */",
        f"#define IFMDH_NX {nx}",
        f"#define IFMDH_NU {nu}",
        f"#define IFMDH_NY {len(outs)}",
        f"#define IFMDH_NP {len(code.param_keys) + len(sym.inverter_keys)}",
        f"#define IFMDH_NZ {nz}",
        "/* parameter vector p: */",
        *[f"/*   p[{i}] = {k} */" for i, k in enumerate(keys)],
    ]
    try:
        body = _functions(code, sym, printer)
    except sp.printing.codeprinter.PrintMethodNotImplementedError as exc:
        raise ExportError(f"the model holds a term the C printer cannot express: {exc}") from None
    text = "\n".join(body)
    used = {n for n in HELPERS if f"ifmdh_{n}(" in text}
    used |= {n for n in _MAP_FUNCS if f"ifmdh_map_{n}(" in text}
    nominal, config = _config(params, start, sym)
    src = "\n".join(head + config + _helpers(used) + _map_tables(params, used) + [""] + body)
    flat = _values(params, sym)
    return GeneratedModel(
        source=src + "\n",
        symbolic=sym,
        param_keys=keys,
        param_values=tuple(flat),
        output_names=sym.output_order,
        nx=nx,
        nu=nu,
        nz=nz,
        start=(float(start[0]), float(start[1])),
        x_nominal=tuple(nominal),
    )
