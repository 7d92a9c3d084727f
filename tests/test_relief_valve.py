"""The pressure-relief valve, Q_r = K·max(P − P_crack, 0), on every path of the model."""

import math

import numpy as np
import pandas as pd
import pytest

import ifmdh_tf
from ifmdh_tf.blocks.diagram import PressureLink
from ifmdh_tf.errors import IfmdhWarning, ParameterError, SimulationError
from ifmdh_tf.numeric import codegen
from ifmdh_tf.physics import model


@pytest.fixture(scope="module")
def paper():
    """The paper's model (signed load) with the bench's relief valve."""
    bench = ifmdh_tf.presets.bench()
    rv = {"P_crack": bench.relief_valve.P_crack, "K": bench.relief_valve.K}
    return ifmdh_tf.presets.paper().replace({"relief_valve": rv})


@pytest.fixture(scope="module")
def no_valve(paper):
    return paper.replace({"relief_valve": None})


def _state(paper, P):
    """A plausible state at pressure P (30 Hz speeds)."""
    return [90.0, 73.0, 0.05, 74.0, 74.0, 0.2, P]


def test_preset_setting_and_provenance(paper):
    assert ifmdh_tf.presets.paper().relief_valve is None  # the paper's model has no valve
    rv = ifmdh_tf.presets.bench().relief_valve
    assert rv.P_crack == 42e6  # the 42 MPa rating of pump and motor (Table 3)
    # the pump's full flow (55 mL x 3300 rpm) passes at 10 % override
    q_full = 55e-6 * 3300 / 60
    assert q_full / rv.K == pytest.approx(0.1 * rv.P_crack, rel=1e-12)
    prov = ifmdh_tf.presets.provenance("bench")
    assert prov["relief_valve.K"]["source"] == "assumed"
    assert prov["relief_valve.K"]["unit"] == "m³/(s·Pa)"
    assert prov["limits.P_sensor_max"]["source"] == "table3"


def test_file_round_trip_and_bad_values(paper, tmp_path):
    p = ifmdh_tf.save_params(paper, tmp_path / "p.toml")
    assert ifmdh_tf.load_params(p) == paper
    assert "[relief_valve]" in p.read_text() and "[limits]" in p.read_text()
    with pytest.raises(ParameterError, match=r"'relief_valve.K' = -1.0 must be > 0"):
        paper.replace({"relief_valve.K": -1.0})
    with pytest.raises(ParameterError, match=r"unknown key 'relief_valve.Q'"):
        paper.replace({"relief_valve.Q": 1.0})
    nested = paper.to_nested()
    del nested["relief_valve"]["K"]
    with pytest.raises(ParameterError, match=r"missing key 'relief_valve.K'"):
        ifmdh_tf.parameters.params.Params.from_dict(nested)


def test_line_equation_has_the_relief_flow(paper, no_valve):
    """rhs[6] with the valve minus without it is −K·(P − P_crack)/G2 above P_crack, else 0."""
    bv, bn = codegen.bind(paper), codegen.bind(no_valve)
    rv, G2 = paper.relief_valve, paper.line.G2
    for P in (10e6, 41.9e6, 42.5e6, 45e6):
        x = _state(paper, P)
        dv = bv.rhs(0.0, x, [30.0, 100.0], bv.p)[6]
        dn = bn.rhs(0.0, x, [30.0, 100.0], bn.p)[6]
        expected = -rv.K * max(P - rv.P_crack, 0.0) / G2
        assert dv - dn == pytest.approx(expected, rel=1e-9, abs=1e-6 * abs(dn))
        # the Jacobian (linearisation) carries its slope −K/G2 above P_crack
        Av, Bv, _, _ = bv.linear_matrices(0.0, x, [30.0, 100.0])
        An, _, _, _ = bn.linear_matrices(0.0, x, [30.0, 100.0])
        slope = -rv.K / G2 if P > rv.P_crack else 0.0
        assert Av[6, 6] - An[6, 6] == pytest.approx(slope, rel=1e-9, abs=1e-9 * abs(An[6, 6]))


def test_sensitivities_have_the_valve(paper):
    """∂ṗ/∂K = −max(P − P_crack, 0)/G2 and ∂ṗ/∂P_crack = K·step(P − P_crack)/G2."""
    code = codegen.compiled(*model.signature(paper))
    fm, _hm, _extra = code.sensitivity(("relief_valve.K", "relief_valve.P_crack"))
    b = codegen.bind(paper)
    rv, G2 = paper.relief_valve, paper.line.G2
    x = _state(paper, 44e6)
    d = np.array(fm(0.0, x, [30.0, 100.0], b.p), float)
    assert d[6, 0] == pytest.approx(-(44e6 - rv.P_crack) / G2, rel=1e-12)
    assert d[6, 1] == pytest.approx(rv.K / G2, rel=1e-12)
    assert np.all(d[:6] == 0)


def test_diagram_pressure_link_has_the_valve(paper):
    """H5's state equation and its linearisation are the plant's line equation."""
    link = PressureLink(paper)
    b = codegen.bind(paper)
    for P in (20e6, 44e6):
        x = _state(paper, P)
        h5 = link._f_rhs([P, x[1], x[3]])[0]
        assert h5 == pytest.approx(b.rhs(0.0, x, [30.0, 100.0], b.p)[6], rel=1e-12)
        A, B, _, _ = link.matrices(0.0, [P], [x[1], x[3]])
        Ap = b.linear_matrices(0.0, x, [30.0, 100.0])[0]
        assert A[0, 0] == pytest.approx(Ap[6, 6], rel=1e-12)
        assert B[0].tolist() == pytest.approx([Ap[6, 1], Ap[6, 3]], rel=1e-12)


def test_steady_state_below_and_above_the_setting(paper, no_valve):
    below = ifmdh_tf.steady_state(paper, 30.0, 200.0)
    same = ifmdh_tf.steady_state(no_valve, 30.0, 200.0)
    assert below["p_MPa"] < 42 and below.si["P"] == same.si["P"]
    with pytest.warns(IfmdhWarning, match="limits.P_max"):
        above = ifmdh_tf.steady_state(paper, 30.0, 330.0)
    # flow balance of the line: pump flow − motor flow is what the valve passes
    rv = paper.relief_valve
    q_r = above.si["Q_p"] - above.si["Q_m"]
    assert q_r == pytest.approx(rv.K * (above.si["P"] - rv.P_crack), rel=1e-9)
    assert 42e6 < above.si["P"] < 42e6 + above.si["Q_p"] / rv.K


def _step(T_end, t_end=5.0):
    t = np.linspace(0.0, t_end, 2001)
    return pd.DataFrame({"time_s": t, "f_s_Hz": 30.0, "T_l_Nm": np.where(t < 0.5, 50.0, T_end)})


def test_a_load_the_valve_can_hold_stalls_the_motor_at_the_relief_pressure(paper):
    """331 N·m needs more than D_m·P_crack = 327.5 N·m: the valve opens, the motor nearly stops.

    The pressure ends within 5 % of the relief setting plus its gradient (P_crack + Q_p/K,
    the pressure at which the valve passes the whole pump flow) and the run says so.
    """
    with pytest.warns(IfmdhWarning) as rec:
        res = ifmdh_tf.simulation.fast_path.run(paper, _step(331.0))
    ch = res.channels()
    rv = paper.relief_valve
    p_full = (rv.P_crack + ch["q_p_Lmin"][-1] / 6e4 / rv.K) * 1e-6
    assert abs(ch["p_MPa"][-1] - p_full) < 0.05 * p_full
    assert abs(ch["n_m_rpm"][-1]) < 0.05 * ch["n_m_rpm"][0]  # from 709 rpm to a crawl
    kinds = {e.kind for e in res.excursions}
    assert "P_max" in kinds
    assert any("limits.P_max = 42 MPa" in str(w.message) for w in rec)
    assert res.to_dataframe().attrs["warnings"] == res.warnings


def test_a_5000_Nm_step_leaves_the_envelope_and_says_so(paper):
    """The model's load torque is an active one (the model's T_l is a signed input): 5000 N·m
    drives the motor backwards and it pumps into the line, so the pressure is set by the
    load, not by the valve - and the run reports exactly that."""
    with pytest.warns(IfmdhWarning) as rec:
        res = ifmdh_tf.simulation.fast_path.run(paper, _step(5000.0, 1.0))
    kinds = {e.kind for e in res.excursions}
    assert {"P_max", "P_sensor_max", "reversed"} <= kinds
    msgs = [str(w.message) for w in rec]
    assert any("turns backwards under load" in m for m in msgs)
    rev = next(e for e in res.excursions if e.kind == "reversed")
    assert 0.5 < rev.t < 0.6  # right after the step
    with pytest.raises(SimulationError, match="outside the operating envelope"):
        ifmdh_tf.simulation.fast_path.run(paper, _step(5000.0, 1.0), strict=True)


def test_no_valve_means_no_relief_flow(no_valve):
    b = codegen.bind(no_valve)
    k = b.code.param_keys.index("relief_valve.K")
    assert b.p[k] == 0.0
    assert no_valve.relief_valve is None and "relief_valve" not in no_valve.to_nested()
    assert math.isfinite(b.rhs(0.0, [90, 73, 0.05, 74, 74, 0.2, 80e6], [30.0, 0.0], b.p)[6])
