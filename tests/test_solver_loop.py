"""The sampled closed loop in compiled code (every sample's reading, filter and PI, and the
integration between the samples, in one compiled run): the plain sampled loop's answer to
the solver's tolerance, python-control's sampled interconnection, and the fall-back."""

import math

import numpy as np
import pandas as pd
import pytest

import ifmdh_tf
from ifmdh_tf.closed_loop import loop, sampled
from ifmdh_tf.closed_loop.controller import Controller
from ifmdh_tf.numeric import jit, solver
from ifmdh_tf.parameters.params import CorrectionMap

pytestmark = pytest.mark.skipif(not jit.available(), reason="numba not installed (optional extra)")
RPM = 30 / math.pi
KP, KI = 0.003, 0.08


def _limits(p, ramp):
    return p.replace({"inverter.f_min": 5.0, "inverter.f_max": 45.0, "inverter.ramp": ramp})


def _record(t_end=1.0, n=None):
    t = np.linspace(0.0, t_end, n or int(round(t_end * 1000)) + 1)
    ref = np.interp(t, [0.0, 0.1 * t_end, 0.5 * t_end, t_end], [500.0, 500.0, 800.0, 800.0])
    return pd.DataFrame({"time_s": t, "n_T_ref_rpm": ref,
                         "T_l_Nm": np.where(t < 0.7 * t_end, 60.0, 120.0)})  # fmt: skip


def _compare(p, ctrl, rec, *, tol_rpm=2e-3):
    a = loop.run_loop(p, rec, controller=ctrl, rtol=1e-9, jit=False)
    b = loop.run_loop(p, rec, controller=ctrl, rtol=1e-9, jit=True)
    assert "(compiled, numba)" in b.stats["method"] and "note" not in b.stats
    assert "LSODA" in a.stats["method"]
    ca, cb = a.channels(), b.channels()
    assert np.max(np.abs(ca["n_T_rpm"] - cb["n_T_rpm"])) < tol_rpm
    assert np.max(np.abs(ca["p_MPa"] - cb["p_MPa"])) < 1e-5 * np.ptp(ca["p_MPa"]) + 1e-9
    np.testing.assert_allclose(b.u[0], a.u[0], rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(b.command, a.command, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(b.x_c, a.x_c, rtol=1e-6, atol=1e-6)
    return a, b


def test_compiled_sampled_loop_matches_python_controls_sampled_interconnection(paper):
    """Sensor gain, resolution, measurement filter, ramp limit and back-calculation: the
    compiled run against python-control's discrete PI and continuous plant."""
    p = _limits(paper, 30.0).replace({"effects.sensor_gain.n_T_rpm.gain": 0.04,
                                      "sensors.quantum.n_T_rpm": 1.0})  # fmt: skip
    Ts = 0.01
    t = np.arange(0.0, 0.3 + 1e-9, Ts)
    T = np.where(t < 0.05, 50.0, 100.0)
    ctrl = Controller(K_p=KP, K_i=KI, sample_time=Ts, filter_tau=0.02,
                      anti_windup="back_calculation", T_t=0.2)  # fmt: skip
    rec = pd.DataFrame({"time_s": t, "n_T_ref_rpm": 700.0, "T_l_Nm": T})
    res = loop.run_loop(p, rec, controller=ctrl, rtol=1e-9, jit=True)
    assert "compiled" in res.stats["method"] and res.stats["samples"] == t.size
    out = res.to_dataframe()
    r = sampled.sampled_response(p, ctrl, t, np.full_like(t, 700.0), T,
                                 loop.start_state(p, ctrl, 700.0, 50.0))  # fmt: skip
    assert np.max(np.abs(out["n_T_rpm"] - r["n_T_rpm"])) <= 1e-9  # the same quantised reading
    np.testing.assert_allclose(out["f_s_Hz"], r["f_s_Hz"], rtol=1e-6)
    np.testing.assert_allclose(res.command, r["f_cmd_Hz"], rtol=1e-6)
    assert np.ptp(out["n_T_rpm"]) > 100.0


def test_compiled_sampled_loop_with_a_delayed_sensor_and_clamp_anti_windup(paper):
    p = _limits(paper, 0.0).replace({"inverter.f_max": 29.0})
    p = p.with_effect("sensor_delay", delay=0.0025).with_effect(
        "sensor_offset", channel="n_T_rpm", offset=3.0
    )
    ctrl = Controller(K_p=KP, K_i=KI, sample_time=1e-3, anti_windup="clamp")
    a, b = _compare(p, ctrl, _record())
    assert b.u[0].max() == pytest.approx(29.0, abs=1e-9)  # the limit holds the command


def test_compiled_sampled_loop_with_a_schedule_and_feedforward(paper):
    sched = [{"n_T_ref": 300.0, "K_p": 0.001, "K_i": 0.03},
             {"n_T_ref": 900.0, "K_p": 0.006, "K_i": 0.15}]  # fmt: skip
    ctrl = Controller(schedule=sched, anti_windup="back_calculation", T_t=0.3,
                      feedforward=True, sample_time=2e-3)  # fmt: skip
    a, b = _compare(_limits(paper, 40.0), ctrl, _record(n=401))
    fixed = Controller(K_p=0.001, K_i=0.03, anti_windup="back_calculation", T_t=0.3,
                       feedforward=True, sample_time=2e-3)  # fmt: skip
    c = loop.run_loop(_limits(paper, 40.0), _record(n=401), controller=fixed, jit=True)
    assert np.max(np.abs(c.x[4] - b.x[4])) * RPM > 1.0  # the schedule acts


def test_compiled_sampled_loop_is_more_accurate_than_lsoda_restarts(paper):
    """At the default tolerance the plain loop restarts LSODA every sample; the compiled run
    carries its step across them and stays closer to a tight reference."""
    p = _limits(paper, 30.0)
    ctrl = Controller(K_p=KP, K_i=KI, anti_windup="back_calculation", T_t=0.2,
                      sample_time=1e-3)  # fmt: skip
    rec = _record()
    ref = ifmdh_tf.simulate(p, rec, controller=ctrl, rtol=1e-10, jit=False)
    plain = ifmdh_tf.simulate(p, rec, controller=ctrl, jit=False)
    comp = ifmdh_tf.simulate(p, rec, controller=ctrl, jit=True)
    e_p, e_c = (np.max(np.abs(o["n_T_rpm"] - ref["n_T_rpm"])) for o in (plain, comp))
    assert e_c < e_p and e_c < 0.02


def test_sampled_loop_with_correction_maps_falls_back_with_a_note(paper):
    flat = CorrectionMap([0.0, 200.0], [0.0, 2e7], [[0.0, 1e-6], [2e-6, 3e-6]])
    p = _limits(paper, 30.0).replace({"pump.correction": flat})
    ctrl = Controller(K_p=KP, K_i=KI, sample_time=5e-3, anti_windup="back_calculation", T_t=0.2)
    rec = _record(0.2, n=41)
    a = loop.run_loop(p, rec, controller=ctrl, jit=False)
    b = loop.run_loop(p, rec, controller=ctrl, jit=True)
    assert b.stats["note"] == solver.MAPS_NOTE and "LSODA" in b.stats["method"]
    np.testing.assert_array_equal(a.x, b.x)


# -- the continuous loop and the limited open loop ----------------------------------------
def _compare_continuous(p, rec, ctrl):
    a = loop.run_loop(p, rec, controller=ctrl, rtol=1e-9, jit=False)
    b = loop.run_loop(p, rec, controller=ctrl, rtol=1e-9, jit=True)
    assert b.stats["method"] == "Rodas4 (compiled, numba), drive in the loop"
    scale = np.abs(a.x).max(axis=1, keepdims=True) + 1e-300
    assert np.max(np.abs(a.x - b.x) / scale) < 5e-6
    np.testing.assert_allclose(b.u[0], a.u[0], rtol=1e-5, atol=1e-5)
    return a, b


def test_compiled_continuous_loop_reads_its_sensor_under_limits(paper):
    p = _limits(paper, 40.0).with_effect("sensor_gain", channel="n_T_rpm", gain=0.03)
    ctrl = Controller(K_p=KP, K_i=KI, anti_windup="back_calculation", T_t=0.5, feedforward=True)
    a, b = _compare_continuous(p, _record(1.5, n=301), ctrl)
    c = loop.run_loop(p.replace({"effects.sensor_gain": None}), _record(1.5, n=301),
                      controller=ctrl, rtol=1e-9, jit=True)  # fmt: skip
    assert np.max(np.abs(c.x[4] - b.x[4])) * RPM > 5.0  # the loop acts on the reading


def test_compiled_limited_open_loop_and_standstill(paper):
    t = np.linspace(0.0, 2.0, 401)
    rec = pd.DataFrame({"time_s": t, "f_s_Hz": np.interp(t, [0, 0.3, 1.0, 2.0], [0, 0, 60, 60]),
                        "T_l_Nm": 0.0})  # fmt: skip
    p = _limits(paper, 30.0).replace({"inverter.f_min": 0.0})
    a = ifmdh_tf.simulation.fast_path.run(p, rec, rtol=1e-9, jit=False)
    b = ifmdh_tf.simulation.fast_path.run(p, rec, rtol=1e-9, jit=True)
    assert "Rodas4" in b.stats["method"] and np.all(b.x[:, t < 0.3] == 0.0)
    assert b.u[0].max() == pytest.approx(45.0, abs=1e-6)  # f_max, reached at the ramp limit
    scale = np.abs(a.x).max(axis=1, keepdims=True)
    assert np.max(np.abs(a.x - b.x) / scale) < 5e-6


def test_continuous_loop_with_correction_maps_falls_back_with_a_note(paper):
    flat = CorrectionMap([0.0, 200.0], [0.0, 2e7], [[0.0, 1e-6], [2e-6, 3e-6]])
    p = _limits(paper, 30.0).replace({"hydraulic_motor.correction": flat})
    ctrl = Controller(K_p=KP, K_i=KI, anti_windup="back_calculation", T_t=0.2)
    a = loop.run_loop(p, _record(0.2, n=41), controller=ctrl, jit=False)
    b = loop.run_loop(p, _record(0.2, n=41), controller=ctrl, jit=True)
    assert b.stats["note"] == solver.MAPS_NOTE and "LSODA" in b.stats["method"]
    np.testing.assert_array_equal(a.x, b.x)
