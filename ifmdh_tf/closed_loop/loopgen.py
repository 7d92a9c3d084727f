"""Generated code of the drive in the loop: plant and drive as one function, with its Jacobian.

The drive acts on the speed sensor's *reading* of ``n_T`` (its ``sensor_gain``,
``sensor_offset`` and ``[sensors]`` resolution), not on the true speed.  The states are
``z = (x, x_c)`` — the plant's seven, then the drive's ``x_i`` (PI)
and/or ``f_r`` (ramp generator) — and the signals ``w = (a, T_l, f_ff)``, ``a`` being
the set point ``n_T_ref`` [rpm] in closed loop or the commanded ``f_cmd`` [Hz] in open
loop.  The supply frequency, the drive's output (:func:`.controller.pi_equations`,
:func:`ifmdh_tf.closed_loop.inverter.equations`), is computed first and feeds the plant's equations
(:func:`ifmdh_tf.physics.model.specialise`); the Jacobian is the chain rule
``∂ż/∂z + ∂ż/∂f_s · ∂f_s/∂z``, taken by sympy.  The code depends on the model's
specialisation and on the drive's *structure* — closed or open loop, anti-windup,
feedforward, limits with or without ramp, the measurement filter (:func:`structure`; its
state ``y_f`` [rpm] follows ``x_i``) — while the gains and
limits are parameters beside the plant's, so one function serves every controller of
a structure; what depends on the parameters alone is computed once per run
(:func:`ifmdh_tf.numeric.codegen.hoisted`).

The code of the nominal model's structures ships pre-generated in
``ifmdh_tf/closed_loop/_generated_loop.py`` (``LOOP``; a test keeps it current); other
specialisations
are generated on first use (about a second: the symbolic model is built).

Examples
--------
>>> import ifmdh_tf
>>> from ifmdh_tf.closed_loop import loopgen
>>> from ifmdh_tf.physics import model
>>> from ifmdh_tf.closed_loop.controller import Controller
>>> p = ifmdh_tf.presets.paper().replace({"inverter.f_max": 45.0, "inverter.ramp": 50.0})
>>> code = loopgen.loop_code(model.signature(p), loopgen.structure(Controller(K_p=0.01,
...                          K_i=0.1), p.inverter))
>>> code.states, code.drive_params
(('x_i', 'f_r'), ('K_p', 'K_i', 'f_min', 'f_max', 'ramp'))
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from types import SimpleNamespace

import sympy as sp

from ..errors import SimulationError
from ..numeric import codegen, runtime
from ..physics import model
from . import inverter
from .controller import F_FF, N_REF, OMEGA_T, RPM, WINDUP, X_I, Y_F, pi_equations

__all__ = ["DRIVE_PARAMS", "STRUCTURES", "PREGENERATED", "structure", "LoopCode", "loop_code",
           "bound_loop", "generated_section", "generated_module"]  # fmt: skip

#: the drive's gains and limits, parameters of the generated code
DRIVE_PARAMS = ("K_p", "K_i", "T_t", "f_min", "f_max", "ramp", "quantum", "filter_tau")
_SYMBOLS = {k: sp.Symbol(f"drive__{k}", real=True) for k in DRIVE_PARAMS}
#: every drive structure ``(closed, anti_windup, feedforward, limits)``
STRUCTURES = (
    *((False, "none", False, lim) for lim in (None, "clamp", "ramp")),
    *((True, "none", ff, None) for ff in (False, True)),
    *((True, aw, ff, lim) for aw in WINDUP for ff in (False, True) for lim in ("clamp", "ramp")),
)
#: model specialisations whose loop code ships pre-generated
PREGENERATED = (((), (False, False)),)
_FUNCTIONS = {"rhs": False, "jac": False, "prep_rhs": False, "prep_jac": False, "f_s": True}


def structure(ctrl, inv, sensors=None) -> tuple:
    """``(closed, anti_windup, feedforward, limits)`` of a controller (or None: open loop)
    and an ``[inverter]`` section (or None); ``limits`` is None, ``"clamp"`` or ``"ramp"``.
    A closed loop whose speed sensor has a resolution (``[sensors] quantum.n_T_rpm``)
    appends ``"quantum"``, a continuous PI with a ``filter_tau`` ``"filter"``, one with a gain
    schedule ``("schedule", key, rows)`` (the schedule's numbers are part of its code).

    Examples
    --------
    >>> from ifmdh_tf.closed_loop import loopgen
    >>> loopgen.structure(None, None)
    (False, 'none', False, None)
    """
    limits = None if inv is None else ("ramp" if inv.ramp > 0 else "clamp")
    if ctrl is None:
        return (False, "none", False, limits)
    aw = ctrl.anti_windup if inv is not None else "none"
    struct: tuple = (True, aw, ctrl.feedforward, limits)
    if sensors is not None and "n_T_rpm" in sensors.quantum:
        struct += ("quantum",)
    if getattr(ctrl, "filter_tau", None) is not None and ctrl.sample_time is None:
        struct += ("filter",)
    if ctrl.schedule is not None:
        struct += (("schedule", *ctrl.schedule),)
    return struct


@dataclass(frozen=True)
class LoopCode:
    """The generated code of one model specialisation and drive structure.

    ``rhs(t, z, w, c)`` returns ż, ``jac(t, z, w, c)`` ∂ż/∂z (nested lists), with
    ``c = prep_rhs(q)`` and ``prep_jac(q)`` for ``q`` the plant's parameter vector
    (``Bound.p`` of :func:`ifmdh_tf.numeric.codegen.bind`) followed by the drive's values of
    ``drive_params``; ``f_s(x_c, (a, ω_T, f_ff), d)`` is the supply frequency [Hz],
    vectorised (numpy), with ``d`` the drive's values.
    """

    rhs: object
    jac: object
    prep_rhs: object
    prep_jac: object
    f_s: object
    states: tuple
    drive_params: tuple


def _drive(struct: tuple):
    """``(a, states, rhs, f_s, drive_params)`` of the drive with symbolic gains and limits."""
    closed, anti_windup, feedforward, limits = struct[:4]
    S = _SYMBOLS
    inv = None
    if limits is not None:
        inv = SimpleNamespace(f_min=S["f_min"], f_max=S["f_max"],
                              ramp=S["ramp"] if limits == "ramp" else 0)  # fmt: skip
    if closed:
        sched = [x[1:] for x in struct[4:] if isinstance(x, tuple) and x[0] == "schedule"]
        ctrl = SimpleNamespace(K_p=S["K_p"], K_i=S["K_i"], T_t=S["T_t"],
                               anti_windup=anti_windup, feedforward=feedforward,
                               schedule=sched[0] if sched else None)  # fmt: skip
        omega = OMEGA_T  # the speed sensor's reading [rad/s], quantised in rpm
        if "quantum" in struct[4:]:
            omega = model.quantise(OMEGA_T * sp.Float(RPM), S["quantum"]) / sp.Float(RPM)
        filt = []
        if "filter" in struct[4:]:  # τ·ẏ_f = y − y_f on the reading [rpm]; the PI reads y_f
            filt = [(Y_F, (omega * sp.Float(RPM) - Y_F) / S["filter_tau"])]
            omega = Y_F / sp.Float(RPM)
        dx, u = pi_equations(ctrl, inv, omega=omega)
        eq = inverter.equations(inv, u)
        a = N_REF
        states = [X_I, *(y for y, _ in filt), *eq.states]
        rhs = [dx, *(r for _, r in filt), *eq.rhs]
    else:
        eq = inverter.equations(inv, inverter.F_CMD)
        a, states, rhs = inverter.F_CMD, list(eq.states), list(eq.rhs)
    used = set().union(eq.output.free_symbols, *(e.free_symbols for e in rhs))
    names = tuple(k for k in DRIVE_PARAMS if S[k] in used)
    return a, states, rhs, eq.output, names


def _generate(signature: tuple, struct: tuple) -> tuple:
    """``(functions, states, drive_params)``: the loop's code generated from the model."""
    m = model.specialise(*signature)
    a, xc, drive_rhs, out, names = _drive(struct)
    f_s, T_l = m.inputs
    on_plant = {OMEGA_T: m.outputs["omega_T"]}  # the reading (sensor gain and offset)
    f_of_z = out.subs(on_plant)
    F = sp.Matrix([*m.rhs, *(e.subs(on_plant) for e in drive_rhs)])
    Z = [*m.states, *xc]
    J = F.jacobian(Z) + F.jacobian([f_s]) * sp.Matrix([f_of_z]).jacobian(Z)
    drive_syms = [_SYMBOLS[k] for k in names]
    fixed = [*codegen.compiled(*signature).param_syms, *drive_syms]
    fns = codegen.hoisted([m.t, Z, [a, T_l, F_FF]], {"rhs": list(F), "jac": J.tolist()}, fixed,
                          let=[(f_s, f_of_z)])  # fmt: skip
    out_fn = codegen.lambdify([xc, [a, OMEGA_T, F_FF], drive_syms], out, vectorised=True)
    functions = {"rhs": fns["rhs"][0], "jac": fns["jac"][0], "prep_rhs": fns["rhs"][1],
                 "prep_jac": fns["jac"][1], "f_s": out_fn}  # fmt: skip
    return functions, tuple(str(s) for s in xc), names


def _key(struct: tuple) -> str:
    closed, anti_windup, feedforward, limits = struct[:4]
    ff = "feedforward" if feedforward else "-"
    extra = [str(x) for x in struct[4:]]
    return "/".join(("pi" if closed else "open", anti_windup, ff, limits or "-", *extra))


def _pregenerated(signature: tuple, struct: tuple):
    try:
        from ._generated_loop import LOOP
    except ImportError:  # pragma: no cover - the module ships with the package
        return None
    return LOOP.get(codegen._sig_key(*signature), {}).get(_key(struct))


@lru_cache(maxsize=64)
def loop_code(signature: tuple, struct: tuple) -> LoopCode:
    """The loop's code for a model ``signature`` (``model.signature(params)``) and a
    drive ``struct`` (:func:`structure`): pre-generated, else generated now; cached."""
    pre = _pregenerated(signature, struct)
    if pre is None:
        fns, states, names = _generate(signature, struct)
    else:
        src = pre["sources"]
        fns = {name: runtime.from_source(src[name], name, vec) for name, vec in _FUNCTIONS.items()}
        states, names = tuple(pre["states"]), tuple(pre["drive_params"])
    return LoopCode(**fns, states=states, drive_params=names)


def bound_loop(params, ctrl):
    """``(code, rhs, jac, c, d)`` for a parameter set and a controller (or None): the loop's
    code, its ``rhs`` and ``jac`` with the correction maps bound, their constants
    ``c = {"rhs": ..., "jac": ...}`` and the drive's values ``d``.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop import loopgen
    >>> from ifmdh_tf.closed_loop.controller import Controller
    >>> code, rhs, jac, c, d = loopgen.bound_loop(ifmdh_tf.presets.paper(),
    ...                                           Controller(K_p=0.003, K_i=0.08))
    >>> code.drive_params, d  # with the paper preset's inverter limits f_min, f_max [Hz]
    (('K_p', 'K_i', 'f_min', 'f_max'), [0.003, 0.08, 0.0, 70.0])
    """
    inv = params.inverter
    bound = codegen.bind(params)
    code = loop_code(model.signature(params), structure(ctrl, inv, params.sensors))
    src = {"K_p": ctrl, "K_i": ctrl, "T_t": ctrl, "f_min": inv, "f_max": inv, "ramp": inv,
           "filter_tau": ctrl}  # fmt: skip
    d = [float(params.sensors.quantum["n_T_rpm"]) if k == "quantum" else
         float(getattr(src[k], k)) for k in code.drive_params]  # fmt: skip
    rhs, jac, prep_rhs, prep_jac = (bound.bind_function(fn, vectorised=False) for fn in
                                    (code.rhs, code.jac, code.prep_rhs, code.prep_jac))  # fmt: skip
    try:
        c = {"rhs": prep_rhs(bound.p + d), "jac": prep_jac(bound.p + d)}
    except (OverflowError, ZeroDivisionError, ValueError) as exc:
        raise SimulationError(f"the model is not finite for these parameters: {exc}") from None
    return code, rhs, jac, c, d


def _entry(signature: tuple, struct: tuple) -> dict:
    """The pre-generated entry of one loop code: drive states and parameters, sources."""
    fns, states, names = _generate(signature, struct)
    sources = {name: codegen.source_of(fns[name], name) for name in _FUNCTIONS}
    return {"states": states, "drive_params": names, "sources": sources}


def generated_module() -> str:
    """Source of ``ifmdh_tf/closed_loop/_generated_loop.py``: the loop code of :data:`PREGENERATED`.

    A module of its own, so that a process that never closes a loop does not compile it
    (where no bytecode is written, every fresh process compiles the pre-generated modules
    from source).
    """
    import sympy

    lines = [
        '"""Pre-generated loop code (plant and drive together) of the common specialisations.',
        "",
        "GENERATED by ifmdh_tf.closed_loop.loopgen from the symbolic model "
        "(ifmdh_tf.physics.model) - do not edit.",
        "Regenerate with:  python tools/regenerate.py",
        "tests/test_codegen.py fails when this file is out of date with the model.",
        '"""',
        "",
        "# fmt: off",
        f"SYMPY_VERSION = {sympy.__version__!r}",
        *generated_section(),
    ]
    return "\n".join(lines) + "\n"


def generated_section() -> list:
    """``LOOP = {...}`` of ``ifmdh_tf/closed_loop/_generated_loop.py``: the loop code of
    :data:`PREGENERATED`."""
    lines = ["LOOP = {"]
    for sig in PREGENERATED:
        lines.append(f"    {codegen._sig_key(*sig)!r}: {{")
        for struct in STRUCTURES:
            entry = _entry(sig, struct)
            lines.append(f"        {_key(struct)!r}: {{")
            lines.append(f"            'states': {entry['states']!r},")
            lines.append(f"            'drive_params': {entry['drive_params']!r},")
            lines.append("            'sources': {")
            for name, src in entry["sources"].items():
                lines.append(f"                {name!r}: {src!r},")
            lines.append("            },")
            lines.append("        },")
        lines.append("    },")
    lines.append("}")
    return lines
