"""Closed-loop behaviour: anti-windup at the ramp limit, the sensor model the loop acts on,
start from standstill, sampled control and gain scheduling — each checked against the
python-control twin or a closed form, and in combination."""

import math

import numpy as np
import pandas as pd
import pytest

import ifmdh_tf
from ifmdh_tf.closed_loop.controller import Controller

RPM = 30 / math.pi
KP, KI = 0.003, 0.08


def _ramped(paper, ramp=5.0):
    return paper.replace({"inverter.f_min": 0.0, "inverter.f_max": 70.0, "inverter.ramp": ramp})


# --- anti-windup at the ramp limit ------------------------------------------------------------
def _step_down(p, ctrl, t_end=12.0):
    t = np.linspace(0.0, t_end, 2401)
    n = np.where(t < 1.0, 700.0, 490.0)
    out = ifmdh_tf.simulate(p, pd.DataFrame({"time_s": t, "n_T_ref_rpm": n, "T_l_Nm": 100.0}),
                            controller=ctrl)  # fmt: skip
    return out, t


@pytest.mark.parametrize("aw", ["clamp", "back_calculation"])
def test_anti_windup_at_the_ramp_limit(paper, aw):
    p = _ramped(paper)
    ctrl = Controller(K_p=KP, K_i=KI, anti_windup=aw, T_t=0.1 if aw != "clamp" else None)
    out, t = _step_down(p, ctrl)
    f = out["f_s_Hz"].to_numpy()
    rates = np.diff(f) / np.diff(t)
    assert rates.min() == pytest.approx(-5.0, rel=1e-3)  # the ramp limit was hit
    undershoot = 490.0 - out["n_T_rpm"][t > 1.0].min()
    assert undershoot <= 0.05 * 210.0  # measured: clamp 8.7 rpm, back-calculation 0.0 rpm
    assert abs(out["n_T_rpm"].iloc[-1] - 490.0) < 0.5  # and it settles
    # without anti-windup the integrator winds down while the ramp lags (95 rpm below)
    none, _ = _step_down(p, Controller(K_p=KP, K_i=KI, anti_windup="none"))
    assert 490.0 - none["n_T_rpm"][t > 1.0].min() > 4 * max(undershoot, 10.0)
