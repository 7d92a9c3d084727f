"""H11 … H53: derived by sympy from the model equal the paper's printed Eqs. (15)–(19)."""

import control as ct
import numpy as np
import pytest
import sympy as sp

from ifmdh_tf.blocks import hblocks as blocks

s, J_e, B_e, K_p, J_p, B_p, D_p, J_m, B_m, K_m, D_m, J_T, B_T, G_1, G_2, C_wp, C_pp, C_wm, C_pm = (
    sp.symbols("s J_e B_e K_p J_p B_p D_p J_m B_m K_m D_m J_T B_T G_1 G_2 C_wp C_pp C_wm C_pm")
)
#: the paper's Eqs. (15)-(19) as printed (typed here as the reference)
PRINTED = {
    "H11": K_p / (J_e * s**2 + B_e * s + K_p),
    "H12": s / (J_e * s**2 + B_e * s + K_p),
    "H21": K_p / (J_p * s**2 + B_p * s + K_p),
    "H22": D_p * s / (J_p * s**2 + B_p * s + K_p),
    "H31": K_m / (J_m * s**2 + B_m * s + K_m),
    "H32": D_m * s / (J_m * s**2 + B_m * s + K_m),
    "H41": K_m / (J_T * s**2 + B_T * s + K_m),
    "H42": s / (J_T * s**2 + B_T * s + K_m),
    "H51": (D_p - G_1 - C_wp) / (G_2 * s + C_pm + C_pp),
    "H52": (D_m + C_wm) / (G_2 * s + C_pm + C_pp),
    "H53": 1 / (G_2 * s**2 + (C_pm + C_pp) * s),
}


@pytest.mark.parametrize("name", blocks.BLOCK_NAMES)
def test_derived_equals_printed(name):
    H = blocks.transfer_functions()
    assert sp.simplify(H[name] - PRINTED[name]) == 0


def test_public_symbols_are_plain():
    H = blocks.transfer_functions()
    allowed = set(blocks.PUBLIC_SYMBOLS)
    for expr in H.values():
        for sym in expr.free_symbols:
            assert sym.name in allowed
            assert sym == sp.Symbol(sym.name)  # no assumptions: users can substitute by name


def test_general_blocks_reduce_and_have_the_gear_dc_gains():
    G = blocks.transfer_functions(general=True)
    i_d, r, eta = sp.symbols("i_d r eta")
    assert sp.simplify(G["H11"].subs(s, 0) - 1 / i_d) == 0
    assert sp.simplify(G["H21"].subs(s, 0) - i_d) == 0
    assert sp.simplify(G["H31"].subs(s, 0) - r) == 0
    assert sp.simplify(G["H41"].subs(s, 0) - 1 / r) == 0
    for k in blocks.BLOCK_NAMES:
        assert sp.simplify(G[k].subs({i_d: 1, r: 1, eta: 1}) - PRINTED[k]) == 0


def test_laplace_equations_are_eqs_10_to_14():
    eq = blocks.laplace_equations()
    assert set(eq) == {"10", "11", "12", "13", "14"}
    w_e, w_p = sp.Symbol("omega_e"), sp.Symbol("omega_p")
    e10 = eq["10"].rhs.xreplace({x: sp.Symbol(x.name) for x in eq["10"].rhs.free_symbols})
    i_d = sp.Symbol("i_d")
    printed10 = J_e * w_e * s + B_e * w_e + K_p * (i_d * w_e - w_p) * i_d / s
    assert sp.simplify(e10 - printed10) == 0


def test_numeric_transfer_function(paper):
    i_d, r = paper.drive.i_d, paper.reducer.ratio
    for name, gain in (("H11", 1 / i_d), ("H21", i_d), ("H31", r), ("H41", 1 / r)):
        assert float(ct.dcgain(blocks.transfer_function(paper, name))) == pytest.approx(gain)
    H51 = blocks.transfer_function(paper, "H51", P=2e7)
    C = paper.pump.C_pp + paper.hydraulic_motor.C_pm
    pp = paper.pump
    G1 = pp.z_p * pp.V_dead * (1 - np.exp((pp.P_0 - 2e7) / pp.E_oil)) / (2 * np.pi)
    assert float(ct.dcgain(H51)) == pytest.approx((pp.D_p - G1 - pp.C_wp) / C, rel=1e-12)
    with pytest.raises(Exception, match="unknown block"):
        blocks.transfer_function(paper, "H99")


# --- the diagram's nonlinear H5 against the symbolic H51, H52, H53 -------------------------
def _h_numeric(params, G1):
    """H51, H52, H53 of `blocks` as numeric functions of s for ``params`` (G_1 given)."""
    H = blocks.transfer_functions()
    p = params
    vals = {D_p: p.pump.D_p, C_wp: p.pump.C_wp, C_pp: p.pump.C_pp, D_m: p.hydraulic_motor.D_m,
            C_wm: p.hydraulic_motor.C_wm, C_pm: p.hydraulic_motor.C_pm, G_2: p.line.G2,
            G_1: G1}  # fmt: skip
    return {k: sp.lambdify(s, H[k].subs(vals)) for k in ("H51", "H52", "H53")}


@pytest.mark.parametrize("w_p, P", [(73.0, 8e6), (60.0, 25e6)])
def test_pressure_link_linearisation_equals_H51_H52_H53(w_p, P):
    """With G1 constant (no dead volume: the frozen operating point of Eq. (19)), the
    linearised H5 block, B/(s - A), is H51 from ω_p and −H52 from ω_m; a constant
    correction flow c shifts Ṗ by −c/G2, which is −s·H53·c through the same dynamics."""
    import ifmdh_tf
    from ifmdh_tf.blocks.diagram import PressureLink
    from ifmdh_tf.parameters.params import CorrectionMap

    p = ifmdh_tf.presets.paper().replace({"pump.V_dead": 0.0})
    link = PressureLink(p)
    A, B, C, D = link.matrices(0.0, [P], [w_p, 74.0])
    assert C.tolist() == [[1.0]] and D.tolist() == [[0.0, 0.0]]
    H = _h_numeric(p, 0.0)
    for sv in (0.0, 3.0j, 40.0 + 700.0j, 1e4j):
        assert B[0, 0] / (sv - A[0, 0]) == pytest.approx(complex(H["H51"](sv)), rel=1e-12)
        assert -B[0, 1] / (sv - A[0, 0]) == pytest.approx(complex(H["H52"](sv)), rel=1e-12)
    c = 2e-6  # m³/s, a constant motor correction map
    pc = p.replace({"hydraulic_motor.correction": CorrectionMap([0.0, 500.0], [0.0, 5e7],
                                                                 [[c, c], [c, c]])})  # fmt: skip
    link_c = PressureLink(pc)
    shift = link_c._f_rhs([P, w_p, 74.0])[0] - link._f_rhs([P, w_p, 74.0])[0]
    assert shift == pytest.approx(-c / p.line.G2, rel=1e-12)
    Ac = link_c.matrices(0.0, [P], [w_p, 74.0])[0]
    assert Ac[0, 0] == A[0, 0]  # a constant map adds no slope
    for sv in (3.0j, 40.0 + 700.0j):
        assert shift / (sv - A[0, 0]) == pytest.approx(-c * sv * complex(H["H53"](sv)), rel=1e-12)


def test_pressure_link_input_gains_are_the_H5_numerators_with_G1_frozen():
    """With dead volume, G1(P) is frozen at the point: H51's numerator with G_1 = G1(P)."""
    import ifmdh_tf
    from ifmdh_tf.blocks.diagram import PressureLink
    from ifmdh_tf.physics import pump

    p = ifmdh_tf.presets.paper()
    P = 20e6
    G1 = float(pump.compression_loss(P, z_p=p.pump.z_p, V_dead=p.pump.V_dead,
                                     E_oil=p.pump.E_oil, P_0=p.pump.P_0))  # fmt: skip
    assert G1 > 0
    _A, B, _C, _D = PressureLink(p).matrices(0.0, [P], [73.0, 74.0])
    H = _h_numeric(p, G1)
    den = p.pump.C_pp + p.hydraulic_motor.C_pm  # G2·s + C at s = 0
    assert B[0, 0] * p.line.G2 == pytest.approx(complex(H["H51"](0.0)).real * den, rel=1e-12)
    assert -B[0, 1] * p.line.G2 == pytest.approx(complex(H["H52"](0.0)).real * den, rel=1e-12)
