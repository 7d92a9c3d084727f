"""Linearisation: DC gains equal static slopes; closed-form sub-cases; small-signal agreement."""

import control as ct
import numpy as np
import pandas as pd
import pytest

import ifmdh_tf
from ifmdh_tf.blocks import diagram
from ifmdh_tf.blocks import hblocks as blocks


def _fd(paper, f, T, key, h):
    up = ifmdh_tf.steady_state(paper, f, T + h)
    dn = ifmdh_tf.steady_state(paper, f, T - h)
    return (up.si[key] - dn.si[key]) / (2 * h)


@pytest.mark.parametrize("f,T", [(15.0, 30.0), (27.74, 200.0), (50.0, 100.0)])
def test_dc_gain_equals_static_slope(paper, f, T):
    lin = ifmdh_tf.linearize(paper, f, T)
    for out in ("omega_T", "P", "T_e", "omega_e"):
        g = float(ct.dcgain(lin[out, "T_l"]))
        assert g == pytest.approx(_fd(paper, f, T, out, 1e-3), rel=1e-6)
    # f_s path too; at f_rated (the field-weakening kink) the linearisation is the slope from
    # below, so a second-order one-sided difference from below is compared there
    h = 1e-5

    def w(fs):
        return ifmdh_tf.steady_state(paper, fs, T).si["omega_T"]

    if f == paper.motor.f_rated:
        slope = (3 * w(f) - 4 * w(f - h) + w(f - 2 * h)) / (2 * h)
    else:
        slope = (w(f + h) - w(f - h)) / (2 * h)
    assert float(ct.dcgain(lin["omega_T", "f_s"])) == pytest.approx(slope, rel=1e-6)


def test_named_signals(paper):
    lin = ifmdh_tf.linearize(paper, 30.0, 50.0)
    assert lin.input_labels == ["f_s", "T_l"]
    assert lin.state_labels == list(ifmdh_tf.physics.model.STATE_NAMES)
    assert lin.output_labels[:6] == ["omega_e", "omega_p", "omega_m", "omega_T", "P", "T_e"]
    assert lin.operating_point["n_T_rpm"] > 0


def test_small_step_matches_nonlinear_simulation(paper):
    """A 1 N·m load step: nonlinear simulation = linear step response to O(step²)."""
    f, T, dT = 27.74, 100.0, 1.0
    lin = ifmdh_tf.linearize(paper, f, T)
    t = np.linspace(0, 2.0, 2001)
    inp = pd.DataFrame({"time_s": t, "f_s_Hz": f, "T_l_Nm": np.where(t < 1e-3, T, T + dT)})
    inp.loc[0, "T_l_Nm"] = T
    res = ifmdh_tf.simulation.fast_path.run(paper, inp, rtol=1e-10)
    u = np.vstack([np.zeros_like(t), inp["T_l_Nm"].to_numpy() - T])
    lr = ct.forced_response(lin, t, u)
    y_lin = lr.outputs[list(lin.output_labels).index("omega_T")] + res.y["omega_T"][0]
    err = np.max(np.abs(y_lin - res.y["omega_T"]))
    swing = np.max(np.abs(res.y["omega_T"] - res.y["omega_T"][0]))
    assert swing > 0.05  # the step is visible
    assert err < 2e-3 * swing


def test_pressure_link_first_order_closed_form(paper):
    """H5 alone with frozen speeds and no compression loss: P(t) = P∞ + (P0 − P∞)·exp(−t/τ)."""
    p = paper.replace({"pump.V_dead": 0.0})
    link = diagram.PressureLink(p)
    w_p, w_m = 90.0, 80.0
    C = p.pump.C_pp + p.hydraulic_motor.C_pm
    G2 = p.line.G2
    P_inf = (
        (p.pump.D_p - p.pump.C_wp) * w_p - (p.hydraulic_motor.D_m + p.hydraulic_motor.C_wm) * w_m
    ) / C
    t = np.linspace(0, 1.0, 501)
    res = ct.input_output_response(link, t, [np.full_like(t, w_p), np.full_like(t, w_m)], [0.0],
                                   solve_ivp_kwargs={"rtol": 1e-10, "atol": 1e-3})  # fmt: skip
    exact = P_inf * (1 - np.exp(-t * C / G2))
    np.testing.assert_allclose(res.outputs[0], exact, rtol=1e-7, atol=1e-2)


def test_h42_step_response_closed_form(paper):
    """H42 = s/(J_T s² + B_T s + K_m): impulse-like response of a damped oscillator."""
    H = blocks.transfer_function(paper, "H42")
    J, B, K = paper.load.J_T, paper.load.B_T, paper.coupling_load.K
    wn, z = np.sqrt(K / J), B / (2 * np.sqrt(K * J))
    wd = wn * np.sqrt(1 - z**2)
    t = np.linspace(0, 0.5, 2001)
    # step of s/(Js²+Bs+K) = (1/J)·exp(−zωn t)·sin(ωd t)/ωd
    exact = np.exp(-z * wn * t) * np.sin(wd * t) / (wd * J)
    resp = ct.step_response(H, t)
    np.testing.assert_allclose(resp.outputs, exact, atol=1e-9 * np.max(np.abs(exact)) + 1e-12)


def test_modes_table(paper):
    df = ifmdh_tf.analysis.linearization.modes(paper, 27.74, 100.0)
    assert {"pole", "wn_rad_s", "zeta", "dominant"} <= set(df.columns)
    assert (df["zeta"] > 0).all()
    # 7 states: one real + three complex pairs at this point
    n = sum(2 if abs(p.imag) > 1e-9 else 1 for p in df["pole"])
    assert n == 7
