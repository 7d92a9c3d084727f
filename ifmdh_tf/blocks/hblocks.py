"""The transfer-function blocks H11 … H53 of the paper's Figure 2, derived by sympy.

Starting from the time-domain model (:func:`ifmdh_tf.physics.model.frozen_model`, i.e.
:ref:`model-equations` with the motor torque T_e and the pressure link's time-varying
parameters G_1, C_p, C_m frozen into symbols), this module

1. Laplace-transforms every state equation with zero initial conditions
   (d/dt → s, the coupling twists θ = (Δω)/s) and writes the corrections as
   constants, (C_m + C_p)/s — the paper's Eqs. (10)–(14);
2. solves each equation for "its" variable in the causal order of Figure 2
   (e-motor → ω_e, pump → ω_p, hydraulic motor → ω_m, load → ω_T, line → P);
3. reads each H as the coefficient of one input signal, Eqs. (15)–(19):

       ω_e = H11·ω_p + H12·T_e          ω_p = H21·ω_e − H22·P
       ω_m = H31·ω_T + H32·P            ω_T = H41·ω_m − H42·T_l
       P   = H51·ω_p − H52·ω_m − H53·(C_m + C_p)

The blocks are the paper's: a signed load torque (``load.law = "signed"``) and undamped
couplings (``coupling_pump.C_p = coupling_load.C_m = 0``); a parameter set with the passive
load law or coupling damping is refused (:func:`check_paper_form`) - the 7-state plant
(:func:`ifmdh_tf.plant`) has both.  Field weakening changes only T_e, which the diagram's
motor block computes from the model, so the diagram follows either setting.

The general blocks keep the combiner-box ratio i_d, the reducer ratio r and its
efficiency η; :func:`transfer_functions` returns them with i_d = r = η = 1, which
is the form the paper prints (a test checks all eleven against the print).

Examples
--------
>>> import sympy as sp
>>> from ifmdh_tf import blocks
>>> H = blocks.transfer_functions()
>>> s, J_e, B_e, K_p = sp.symbols("s J_e B_e K_p")
>>> sp.simplify(H["H11"] - K_p / (J_e * s**2 + B_e * s + K_p))
0
>>> sorted(H)[:3]
['H11', 'H12', 'H21']
"""

from __future__ import annotations

from functools import lru_cache

import sympy as sp

from ..physics import model
from ..physics.names import model_value

__all__ = [
    "BLOCK_NAMES",
    "laplace_equations",
    "transfer_functions",
    "transfer_function",
    "numeric",
    "check_paper_form",
    "PUBLIC_SYMBOLS",
]

BLOCK_NAMES = ("H11", "H12", "H21", "H22", "H31", "H32", "H41", "H42", "H51", "H52", "H53")
#: symbol names of the public H-block expressions (:ref:`api-stable`)
PUBLIC_SYMBOLS = ("s", "J_e", "B_e", "K_p", "J_p", "B_p", "D_p", "J_m", "B_m", "K_m", "D_m",
                  "J_T", "B_T", "G_1", "G_2", "C_wp", "C_pp", "C_wm", "C_pm")  # fmt: skip

s = sp.Symbol("s")
_G2 = sp.Symbol("G_2", positive=True)
_Cp = sp.Symbol("C_p", real=True)  # constant correction flows of Eq. (14)
_Cm = sp.Symbol("C_m", real=True)


@lru_cache(maxsize=1)
def laplace_equations() -> dict:
    """The Laplace-domain equations (10)–(14) with i_d, r and η kept.

    Returns
    -------
    dict
        ``"10"`` … ``"14"`` → ``sympy.Eq`` in the transformed signals (named like the
        states: ``omega_e`` stands for ω_e(s)), ``T_e``, ``T_l``, ``C_p``, ``C_m``.
    """
    m = model.frozen_model()
    w_e, w_p, th1, w_m, w_T, th2, P = m.states
    f = m.rhs
    twist = {th1: f[2] / s, th2: f[5] / s}  # θ = (Δω)/s with zero initial twist
    J = {k: model.symbol(k) for k in ("J_e", "J_p", "J_m", "J_T")}
    T_e = sp.Symbol("T_e", real=True)
    V, E = model.symbol("V"), model.symbol("E_eff")
    flow = (f[6] * V / E).subs(
        {sp.Symbol("C_p_flow", real=True): _Cp / s, sp.Symbol("C_m_flow", real=True): _Cm / s}
    )
    # each balance as "driving = inertia·s·ω + damping·ω + coupling", as the paper writes them
    return {
        "10": sp.Eq(T_e, sp.expand(J["J_e"] * (s * w_e - f[0].subs(twist)) + T_e)),
        "11": sp.Eq(0, sp.expand(J["J_p"] * (s * w_p - f[1].subs(twist)))),
        "12": sp.Eq(0, sp.expand(J["J_m"] * (s * w_m - f[3].subs(twist)))),
        "13": sp.Eq(0, sp.expand(J["J_T"] * (s * w_T - f[4].subs(twist)))),
        "14": sp.Eq(0, sp.expand(_G2 * s * P - flow)),
    }  # fmt: skip


def _coeff(expr, var):
    return sp.factor(sp.cancel(sp.diff(expr, var)))


@lru_cache(maxsize=1)
def _general() -> dict:
    """H-blocks with i_d, r, η (internal symbols with assumptions)."""
    m = model.frozen_model()
    w_e, w_p, _th1, w_m, w_T, _th2, P = m.states
    T_e = sp.Symbol("T_e", real=True)
    T_l = m.inputs[1]
    eq = laplace_equations()

    def solve(key, var):
        e = eq[key]
        sol = sp.solve(sp.Eq(e.lhs, e.rhs), var, dict=True)
        if len(sol) != 1:
            raise AssertionError(f"Eq. ({key}) is not linear in {var}")
        return sol[0][var]

    we, wp, wm, wT, PP = (solve("10", w_e), solve("11", w_p), solve("12", w_m), solve("13", w_T),
                          solve("14", P))  # fmt: skip
    H = {
        "H11": _coeff(we, w_p),
        "H12": _coeff(we, T_e),
        "H21": _coeff(wp, w_e),
        "H22": -_coeff(wp, P),
        "H31": _coeff(wm, w_T),
        "H32": _coeff(wm, P),
        "H41": _coeff(wT, w_m),
        "H42": -_coeff(wT, T_l),
        "H51": _coeff(PP, w_p),
        "H52": -_coeff(PP, w_m),
        "H53": -_coeff(PP, _Cp),
    }
    if sp.simplify(H["H53"] + _coeff(PP, _Cm)) != 0:  # both corrections enter alike
        raise AssertionError("C_p and C_m do not enter Eq. (14) alike")
    # the pressure link's capacitance appears as G_2 = V/E_eff
    return {k: v.subs(model.symbol("V"), _G2 * model.symbol("E_eff")) for k, v in H.items()}


def _public(expr):
    """Replace assumption-carrying symbols by plain ones of the same name."""
    return expr.xreplace({x: sp.Symbol(x.name) for x in expr.free_symbols})


def transfer_functions(*, general: bool = False) -> dict:
    """H11 … H53 as sympy expressions.

    Parameters
    ----------
    general : bool
        Keep the combiner-box ratio ``i_d``, reducer ratio ``r`` and efficiency ``eta``
        (default False: i_d = r = η = 1, the form printed in the paper).

    Returns
    -------
    dict
        ``"H11"`` … ``"H53"`` → expressions in plain symbols ``s, J_e, B_e, K_p, J_p, B_p,
        D_p, J_m, B_m, K_m, D_m, J_T, B_T, G_1, G_2, C_wp, C_pp, C_wm, C_pm`` (and
        ``i_d, r, eta`` when ``general``).

    Examples
    --------
    >>> from ifmdh_tf import blocks
    >>> str(blocks.transfer_functions()["H53"])
    '1/(s*(C_pm + C_pp + G_2*s))'
    """
    H = _general()
    if not general:
        one = {model.symbol("i_d"): 1, model.symbol("r"): 1, model.symbol("eta"): 1}
        H = {k: sp.factor(sp.cancel(v.subs(one))) for k, v in H.items()}
    return {k: _public(v) for k, v in H.items()}


def _params_first(params, name, fn: str):
    """``(params, name)``; the old order ``(name, params)`` still works, with a warning."""
    if isinstance(params, str) and params in BLOCK_NAMES:
        import warnings

        warnings.warn(
            f"blocks.{fn}(name, params) is now blocks.{fn}(params, name) (params first)",
            DeprecationWarning,
            stacklevel=3,
        )
        params, name = name, params
    from ..parameters.files import as_params

    return as_params(params), name


def check_paper_form(params) -> None:
    """Refuse a parameter set the paper's H-blocks cannot represent.

    The blocks are derived with the signed load law and undamped couplings (the paper's
    equations): the passive law makes the load block nonlinear and coupling damping
    changes every shaft block, so either is refused rather than silently dropped.

    Raises
    ------
    ParameterError
        Naming the key, for ``load.law = "passive"`` or a nonzero ``coupling_pump.C_p``
        or ``coupling_load.C_m``.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf import blocks
    >>> blocks.check_paper_form(ifmdh_tf.presets.paper())            # the paper's form
    >>> blocks.check_paper_form(ifmdh_tf.presets.get("bench"))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ifmdh_tf.errors.ParameterError: the paper's H-blocks (Figure 2) have a signed load ...
    """
    from ..errors import ParameterError

    if params.load.law != "signed":
        raise ParameterError(
            f"the paper's H-blocks (Figure 2) have a signed load torque; 'load.law' = "
            f'"{params.load.law}" is not representable there (use the 7-state plant, '
            'ifmdh_tf.plant, or load.law = "signed")'
        )
    for key, value in (("coupling_pump.C_p", params.coupling_pump.C),
                       ("coupling_load.C_m", params.coupling_load.C)):  # fmt: skip
        if value != 0:
            raise ParameterError(
                f"the paper's H-blocks (Figure 2) have undamped couplings; '{key}' = {value!r} "
                "is not representable there (use the 7-state plant, ifmdh_tf.plant, or 0)"
            )


def numeric(params, name: str, *, P: float | None = None):
    """Numerator and denominator coefficients (descending powers of s) of one block.

    Parameters
    ----------
    params : Params, str or Mapping
        Parameter set, preset name, path or dotted overrides
        (:func:`~ifmdh_tf.parameters.files.as_params`).
    name : str
        ``"H11"`` … ``"H53"``.
    P : float, optional
        Pressure [Pa] at which the time-varying G_1(P) is frozen (H51 only;
        default: ``pump.P_0``, where G_1 = 0).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf import blocks
    >>> num, den = blocks.numeric(ifmdh_tf.presets.paper(), "H42")
    >>> len(num), len(den)
    (2, 3)
    """
    params, name = _params_first(params, name, "numeric")
    check_paper_form(params)
    if name not in BLOCK_NAMES:
        from ..errors import ParameterError

        raise ParameterError(f"unknown block '{name}'; blocks: {', '.join(BLOCK_NAMES)}")
    expr = _general()[name]
    values = {}
    flat = params.to_dict()
    for sym in expr.free_symbols:
        if sym == s:
            continue
        if sym.name == "G_2":
            values[sym] = params.line.G2
        elif sym.name == "G_1":
            p = params.pump
            p_op = p.P_0 if P is None else P
            values[sym] = float(
                model.full_model().parts["G1"].subs(
                    {model.symbol(k): flat[k] for k in
                     ("pump.z_p", "pump.V_dead", "pump.E_oil", "pump.P_0")}
                ).subs(model.symbol("P"), p_op)
            )  # fmt: skip
        else:
            key = str(model.key_of(sym))
            values[sym] = model_value(key, flat[key])
    num, den = sp.fraction(sp.cancel(sp.together(expr.subs(values))))
    num_c = [float(c) for c in sp.Poly(num, s).all_coeffs()]
    den_c = [float(c) for c in sp.Poly(den, s).all_coeffs()]
    lead = den_c[0]
    return [c / lead for c in num_c], [c / lead for c in den_c]


def transfer_function(params, name: str, *, P: float | None = None):
    """One block as a ``control.TransferFunction`` for the values of ``params``.

    ``params`` as for :func:`numeric`; ``name`` is ``"H11"`` … ``"H53"``.

    Examples
    --------
    >>> import ifmdh_tf, control as ct
    >>> from ifmdh_tf import blocks
    >>> p = ifmdh_tf.presets.paper()
    >>> H11 = blocks.transfer_function(p, "H11")
    >>> round(float(ct.dcgain(H11)) * p.drive.i_d, 12)      # H11(0) = 1/i_d
    1.0
    """
    import control as ct

    params, name = _params_first(params, name, "transfer_function")
    num, den = numeric(params, name, P=P)
    return ct.tf(num, den, name=name)
