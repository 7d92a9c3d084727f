"""The equations of the model page, rendered from the symbolic model at build time.

Every display equation of ``docs/model.md`` that states the model comes from here: sympy's
LaTeX of the expressions :mod:`ifmdh_tf.physics.model` builds (the model with every optional
term: all catalogue effects, both correction maps, the relief valve and the user terms), with
named parts (T_e, Q_p, Q_m, G_1, G_2, ...) written as symbols and defined in equations of
their own.  Each displayed equation is checked on the way: putting the definitions of its
symbols back must give the model's expression exactly (:func:`check`), so a page can neither
show a term the model lacks nor miss one it has.  ``tests/test_docs.py`` checks that the
built model page shows these equations and that ``docs/model.md`` types none of its own.
"""

from __future__ import annotations

from functools import cache

#: effect name -> short label used as superscript of its parameters on the model page
EFFECT_LABELS = {
    "coulomb_friction_pump": "cp",
    "coulomb_friction_motor": "cm",
    "turbulent_leakage": "tl",
    "leakage_drift": "ld",
    "displacement_loss": "dl",
    "air_compliance": "air",
    "rotor_heating": "rh",
    "line_pressure_drop": "lpd",
}
#: parameter names written with a Greek letter
_GREEK = {"omega_s": r"\omega_{s}", "tau": r"\tau"}


def _param_latex(param: str) -> str:
    if param in _GREEK:
        return _GREEK[param]
    head, _, sub = param.partition("_")
    head = head if len(head) == 1 else rf"\mathrm{{{head}}}"
    return f"{head}_{{{sub}}}" if sub else head


def symbol_names() -> dict:
    """Symbol -> LaTeX for every parameter symbol whose default rendering is unreadable."""
    from ifmdh_tf.physics import model

    names = {model.symbol("C_wp"): r"C_{\omega p}", model.symbol("C_wm"): r"C_{\omega m}",
             model.symbol("U_rated"): r"U_\mathrm{rated}", model.symbol("f_rated"):
             r"f_\mathrm{rated}", model.symbol("U_boost"): r"U_\mathrm{boost}",
             model.symbol("V_dead"): r"V_\mathrm{dead}", model.symbol("E_oil"): r"E_\mathrm{oil}",
             model.symbol("E_eff"): r"E_\mathrm{eff}", model.symbol("P_crack"):
             r"P_\mathrm{crack}", model.symbol("K_r"): r"K_\mathrm{r}"}  # fmt: skip
    for key in model.PARAM_KEYS:
        parts = key.split(".")
        if parts[0] != "effects":
            continue
        sym = model.symbol(key)
        if parts[1] in ("sensor_gain", "sensor_offset"):
            letter = "g" if parts[1] == "sensor_gain" else "o"
            names[sym] = rf"{letter}_{{\mathrm{{{parts[2]}}}}}".replace("_rpm", r"\_rpm")
            names[sym] = names[sym].replace("_MPa", r"\_MPa").replace("_Lmin", r"\_Lmin")
            names[sym] = names[sym].replace("_Nm", r"\_Nm").replace("n_", r"n\_")
            names[sym] = names[sym].replace("T_e", r"T\_e").replace("T_sh", r"T\_sh")
            names[sym] = names[sym].replace("q_", r"q\_").replace("p_M", r"p\_M")
        elif parts[1] == "extra_term":
            eq, coef = parts[2], parts[3]
            names[sym] = rf"{_param_latex(coef)}^{{\mathrm{{{eq.replace('_', ' ')}}}}}"
        else:
            label = EFFECT_LABELS.get(parts[1], parts[1].replace("_", r"\_"))
            names[sym] = rf"{_param_latex(parts[2])}^{{\mathrm{{{label}}}}}"
    return names


def latex(expr) -> str:
    """LaTeX of a model expression: readable parameter names and the model's own functions
    (max(x, 0), x·|x|, sign(x)·√|x|) in their usual notation."""
    from sympy.printing.latex import LatexPrinter

    class _Printer(LatexPrinter):
        def _print_pospart(self, e):
            return rf"\max\left({self._print(e.args[0])}, 0\right)"

        def _print_qabs(self, e):
            a = self._print(e.args[0])
            return rf"\left({a}\right)\left|{a}\right|"

        def _print_ssqrt(self, e):
            a = self._print(e.args[0])
            return rf"\operatorname{{sign}}\left({a}\right)\sqrt{{\left|{a}\right|}}"

        def _print_Abs(self, e, exp=None):
            return rf"\left|{self._print(e.args[0])}\right|"

    return _Printer({"symbol_names": _names(), "mul_symbol": None}).doprint(expr)


@cache
def _names() -> dict:
    return symbol_names()


@cache
def _sym(name: str, tex: str):
    import sympy as sp

    s = sp.Symbol(name, real=True)
    _names()[s] = tex
    return s


def check(shown, defs: dict, expected, what: str) -> None:
    """Fail (the docs build) unless ``shown`` with ``defs`` put back equals ``expected``."""
    import sympy as sp

    back = shown
    for _ in range(len(defs) + 1):  # definitions may use other named parts
        back = back.xreplace(defs)
    if back != expected and sp.simplify(back - expected) != 0:
        raise AssertionError(f"model page: the equation of {what} is not the symbolic model's")


def _parts_symbols():
    """The named parts of the full model as (key, symbol) in substitution order."""
    return [
        ("P_pump", _sym("P_pump", r"P_\mathrm{pump}")),
        ("Q_p", _sym("Q_p", "Q_p")),
        ("Q_m", _sym("Q_m", "Q_m")),
        ("G1", _sym("G_1", "G_1")),
        ("G2", _sym("G_2", "G_2")),
        ("T_e", _sym("T_e", "T_e")),
        ("Q_turb", _sym("Q_turb", r"Q_\mathrm{turb}")),
        ("Q_r", _sym("Q_r", r"Q_\mathrm{r}")),
        ("T_fp", _sym("T_fp", r"T_\mathrm{f,p}")),
        ("T_fm", _sym("T_fm", r"T_\mathrm{f,m}")),
    ] + [
        (f"extra_term.{eq}", _sym(f"X_{eq}", rf"X_\mathrm{{{eq.replace('_', ' ')}}}"))
        for eq in ("e_motor", "pump", "line", "hydraulic_motor", "load")
    ]


def _hide_parts(expr, full, skip=()):
    """``expr`` with each named part of ``full`` (but those in ``skip``) replaced by its symbol."""
    for key, sym in _parts_symbols():
        if key in skip:
            continue
        part = full.parts[key]
        expr = expr.xreplace({part: sym}).subs(part, sym)
        expr = expr.xreplace({-part: -sym})
    return expr


def _defs(full) -> dict:
    return {sym: full.parts[key] for key, sym in _parts_symbols()}


def balances() -> list[tuple[str, str, str]]:
    """(equation number, LaTeX left side, LaTeX right side) of the seven state equations."""
    import sympy as sp

    from ifmdh_tf.physics import model

    full = model.full_model()
    w_e, w_p, th1, w_m, w_T, th2, P = full.states
    G2 = _sym("G_2", "G_2")
    coef = [model.symbol(k) for k in ("J_e", "J_p")] + [1] + [
        model.symbol(k) for k in ("J_m", "J_T")] + [1, full.parts["G2"]]  # fmt: skip
    tags = ["2", "3", "", "4", "5", "", "8"]
    out = []
    for i, x in enumerate(full.states):
        lhs_c = G2 if i == 6 else coef[i]
        expected = coef[i] * full.rhs[i]
        shown = _hide_parts(expected, full)
        check(shown, _defs(full), expected, f"d{x}/dt")
        lhs = latex(lhs_c * sp.Symbol(rf"\dot{{{latex(x)}}}")) if lhs_c != 1 else \
            rf"\dot{{{latex(x)}}}"  # fmt: skip
        out.append((tags[i], lhs, latex(shown)))
    return out


def motor_equations() -> list[tuple[str, str, str]]:
    """(tag, lhs, rhs) of Eq. (1) as the model has it, with its parts."""
    import sympy as sp

    from ifmdh_tf.physics import model, motor

    full = model.full_model()
    p = model.symbol
    f_s = full.inputs[0]
    w_e, t = full.states[0], full.t
    U_s, X = _sym("U_s", "U_s"), _sym("X_", "X")
    w_sync = _sym("omega_sync", r"\omega_\mathrm{sync}")
    R_rt, w_0 = _sym("R_r_t", r"\tilde R_r"), _sym("omega_0", r"\omega_0")
    gain, tau = p("effects.rotor_heating.gain"), p("effects.rotor_heating.tau")
    defs = {
        U_s: motor.vf_voltage(
            f_s, p("U_rated"), p("f_rated"), p("U_boost"), field_weakening=p("fw")
        ),
        X: motor.reactance(f_s, p("X_ls"), p("X_lr"), p("f_rated")),
        w_sync: motor.sync_speed(f_s, p("n_p")),
        R_rt: p("R_r") * (1 + gain * (1 - sp.exp(-t / tau))),
        w_0: sp.Float(motor.OMEGA_0),
    }
    T_e = motor.torque_of_slip_speed(w_sync - w_e, w_sync, p("m"), p("R_s"), R_rt, U_s, X,
                                     omega_0=w_0)  # fmt: skip
    check(T_e, defs, full.parts["T_e"], "T_e")
    rows = [("", latex(s), latex(e)) for s, e in defs.items() if s is not w_0]
    rows.append(("1", "T_e", latex(T_e)))
    return rows


def printed_motor_equation() -> str:
    """Eq. (1) as printed (:func:`ifmdh_tf.physics.motor.torque_as_printed`), for comparison."""
    import sympy as sp

    from ifmdh_tf.physics import model, motor

    p = model.symbol
    S = sp.Symbol("S", real=True)
    f_s = model.full_model().inputs[0]
    U_s, X = _sym("U_s", "U_s"), _sym("X_", "X")
    T = motor.torque_as_printed(S, f_s, p("m"), p("n_p"), p("R_s"), p("R_r"), U_s, X)
    return latex(T)


def part_equations() -> list[tuple[str, str, str]]:
    """(tag, lhs, rhs) of the flows, pressures and friction torques the balances use."""
    from ifmdh_tf.physics import model

    full = model.full_model()
    order = {"Q_p": "6", "Q_m": "7"}
    rows = []
    for key, sym in _parts_symbols():
        if key == "T_e" or key.startswith("extra_term"):
            continue
        shown = _hide_parts(full.parts[key], full, skip=(key,))
        check(shown, _defs(full), full.parts[key], key)
        rows.append((order.get(key, ""), latex(sym), latex(shown)))
    return rows


def extra_term_equation() -> str:
    """The user term's library, X = Σ c_k·φ_k, in a generic ω, P, t, f."""
    import sympy as sp

    from ifmdh_tf.physics import model

    w, P, t, f = (sp.Symbol(n, real=True) for n in ("omega", "P", "t", "f"))
    basis = model.extra_term_basis(w, P, t, f)
    coefs = {c: sp.Symbol(c, real=True) for c in basis}
    X = sp.Add(*(coefs[c] * phi for c, phi in basis.items()))
    full = model.full_model()
    for eq, speed in model.EQUATION_SPEED.items():  # each equation's term is this one
        key = f"effects.extra_term.{eq}"
        defs = {w: model.symbol(speed), P: full.states[6], t: full.t,
                f: model.symbol(f"{key}.frequency"),
                **{s: model.symbol(f"{key}.{c}") for c, s in coefs.items()}}  # fmt: skip
        check(X, defs, full.parts[f"extra_term.{eq}"], f"the user term of {eq}")
    return latex(X)


def sensor_equations() -> list[tuple[str, str, str]]:
    """What each data-file channel reads, in SI: (1 + g)·y + o/factor (o in the file unit)."""
    import sympy as sp

    from ifmdh_tf.physics import model

    full = model.full_model()
    rows = []
    for ch, (si, _factor) in model.CHANNELS.items():
        expr = full.outputs[si]
        shown = _hide_parts(expr, full)
        check(shown, _defs(full), expr, f"the channel {ch}")
        # the model writes o/factor as a float; shown as the exact factor it stands for
        exact = {f: sp.nsimplify(f, [sp.pi]) for f in shown.atoms(sp.Float)}
        assert all(abs(float(v) - float(f)) <= 1e-15 * abs(float(f)) for f, v in exact.items())
        shown = shown.xreplace(exact)
        name = ch.replace("_", r"\_")
        rows.append(("", rf"y_\text{{{name}}}", latex(shown)))
    return rows


def _display(rows) -> str:
    out = []
    for tag, lhs, rhs in rows:
        t = rf" \tag{{{tag}}}" if tag else ""
        out.append(f"$$\n{lhs} = {rhs}{t}\n$$\n")
    return "\n".join(out)


def markdown() -> dict[str, str]:
    """File name -> Markdown of each generated block of the model page."""
    return {
        "eq_motor.md": _display(motor_equations()),
        "eq_motor_printed.md": f"$$\nT_e = {printed_motor_equation()}\n$$\n",
        "eq_balances.md": _display(balances()),
        "eq_parts.md": _display(part_equations()),
        "eq_extra_term.md": f"$$\nX = {extra_term_equation()}\n$$\n",
        "eq_sensor.md": _display(sensor_equations()),
    }
