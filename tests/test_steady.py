"""Steady operating points: equilibrium, closed-form sub-case, vectorisation, breakdown."""

import math

import control as ct
import numpy as np
import pytest

import ifmdh_tf
from ifmdh_tf.errors import OperatingPointError

import oracle
from conftest import EFFECT_EXAMPLES


def test_is_an_equilibrium_of_the_oracle(paper):
    for f, T in [(10.0, 20.0), (27.74, 200.0), (50.0, 0.0), (35.0, -30.0)]:
        op = ifmdh_tf.steady_state(paper, f, T, warn=False)  # -30 N·m: negative gauge pressure
        d = oracle.rhs(paper, 0.0, op.x, op.u)
        scale = np.array([1e3, 1e3, 1.0, 1e3, 1e3, 1.0, 1e10])
        assert np.all(np.abs(d) / scale < 1e-9), (f, T, d)


def test_lossless_closed_form(paper):
    """No leakage, damping, compression loss: the drive is an ideal gear train."""
    p = paper.replace({
        "pump.C_wp": 0.0, "pump.C_pp": 0.0, "hydraulic_motor.C_wm": 0.0,
        "hydraulic_motor.C_pm": 0.0, "pump.V_dead": 0.0, "motor.B_e": 0.0, "pump.B_p": 0.0,
        "hydraulic_motor.B_m": 0.0, "load.B_T": 0.0, "drive.i_d": 1.3, "reducer.ratio": 2.0,
        "reducer.efficiency": 0.9,
    })  # fmt: skip
    T_l = 150.0
    op = ifmdh_tf.steady_state(p, 30.0, T_l)
    s = op.states
    i_d, r, eta = 1.3, 2.0, 0.9
    D_p, D_m = p.pump.D_p, p.hydraulic_motor.D_m
    assert s["omega_T"] == pytest.approx(s["omega_e"] * i_d * D_p / (D_m * r), rel=1e-12)
    assert s["P"] == pytest.approx(T_l / (r * eta * D_m), rel=1e-12)
    assert op.si["T_e"] == pytest.approx(i_d * D_p * s["P"], rel=1e-12)
    assert op.si["T_e"] == pytest.approx(
        float(ifmdh_tf.numeric.motor_curves.torque_curve(p, 30.0, s["omega_e"]))
    )


def test_vectorised_equals_scalar(paper):
    f = np.array([[10.0], [27.74], [45.0]])
    T = np.array([[0.0, 50.0, 150.0, 250.0]])
    ops = ifmdh_tf.steady_state(paper, f, T)
    assert ops["n_T_rpm"].shape == (3, 4)
    for i in range(3):
        for j in range(4):
            # 10 Hz, 250 N·m is outside the envelope (motor turns backwards): no warning here
            one = ifmdh_tf.steady_state(paper, float(f[i, 0]), float(T[0, j]), warn=False)
            for k in one:
                assert ops[k][i, j] == pytest.approx(one[k], rel=1e-12, abs=1e-9)


def test_agrees_with_find_operating_point(paper):
    sys = ifmdh_tf.plant(paper)
    for f, T in [(15.0, 40.0), (27.74, 200.0), (48.0, 90.0)]:
        op = ifmdh_tf.steady_state(paper, f, T)
        xeq, ueq = ct.find_operating_point(sys, op.x * 1.02, op.u)
        np.testing.assert_allclose(xeq, op.x, rtol=1e-9)


def test_beyond_breakdown_raises_with_breakdown_torque(paper):
    s_max, t_max = ifmdh_tf.numeric.motor_curves.breakdown(paper, 10.0)
    with pytest.raises(OperatingPointError, match="breakdown torque") as ei:
        ifmdh_tf.steady_state(paper, 10.0, 600.0)
    assert ei.value.breakdown_torque == pytest.approx(float(t_max))
    assert f"{float(t_max):.4g}" in str(ei.value)


def test_batch_marks_infeasible_points_without_raising(paper):
    T = np.array([50.0, 5000.0, 100.0])
    ops = ifmdh_tf.steady_state(paper, 20.0, T)
    assert list(ops.ok) == [True, False, True]
    assert np.isnan(ops["n_T_rpm"][1]) and np.isfinite(ops["n_T_rpm"][[0, 2]]).all()
    assert "breakdown torque" in ops.reason[1]
    bad = ifmdh_tf.steady_state(paper, np.array([-1.0, 20.0]), 50.0)
    assert "positive" in bad.reason[0] and bad.ok[1]


def test_stable_branch_and_stability(paper):
    op = ifmdh_tf.steady_state(paper, 27.74, 250.0)
    s_max, _ = ifmdh_tf.numeric.motor_curves.breakdown(paper, 27.74)
    w_sync = 2 * math.pi * 27.74 / paper.motor.pole_pairs
    slip = 1 - op.states["omega_e"] / w_sync
    assert 0 < slip < float(s_max)
    assert np.all(ifmdh_tf.linearize(paper, 27.74, 250.0).poles().real < 0)


@pytest.mark.parametrize("effect", [e for e in EFFECT_EXAMPLES if e != "sensor_delay"])
def test_equilibrium_with_effects(paper, effect):
    p = paper.with_effect(effect, **EFFECT_EXAMPLES[effect])
    op = ifmdh_tf.steady_state(p, 30.0, 120.0)
    d = oracle.rhs(p, 0.0, op.x, op.u)
    assert np.all(np.abs(d) / np.array([1e3, 1e3, 1, 1e3, 1e3, 1, 1e10]) < 1e-9)


def test_mapping_interface(paper):
    op = ifmdh_tf.steady_state(paper, 30.0, 80.0)
    assert set(op) == set(ifmdh_tf.simulation.data.OUTPUT_COLUMNS)
    d = op.to_dict()
    assert d["n_T_rpm"] == op["n_T_rpm"]
    assert op["p_MPa"] == pytest.approx(op.si["P"] * 1e-6)
    assert op["q_p_Lmin"] == pytest.approx(op["q_m_Lmin"], rel=1e-12)  # no line loss nominally
    assert "SteadyState" in repr(op)
    df = ifmdh_tf.steady_state(paper, [20.0, 30.0], 80.0).to_dataframe()
    assert list(df["f_s_Hz"]) == [20.0, 30.0]


def test_a_right_half_plane_pole_is_a_reason_or_an_error(paper, monkeypatch):
    """The stability check: a pole with positive real part marks an array point and makes a
    scalar request an OperatingPointError (the poles are replaced so that the path runs)."""
    from ifmdh_tf.analysis import steady

    monkeypatch.setattr(steady, "poles_at", lambda bound, x, u, t=0.0: np.array([0.5 + 2j, -3]))
    ops = steady.steady_state(paper, [20.0, 30.0], [10.0, 5000.0], check_stability=True)
    assert ops.reason[0] == "the steady state is dynamically unstable (pole 0.5+2j)"
    assert ops.reason[1].startswith("the load needs")  # no steady state: no stability check
    assert steady.steady_state(paper, [20.0], [10.0]).ok.tolist() == [True]  # arrays: off
    with pytest.raises(OperatingPointError, match="dynamically unstable") as err:
        steady.steady_state(paper, 20.0, 10.0)
    assert err.value.breakdown_torque > 0
