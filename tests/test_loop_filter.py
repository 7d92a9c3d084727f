"""A continuous PI's measurement filter (``filter_tau`` without ``sample_time``): the fast
path, the python-control twin and the linear loop tuning uses run the same first-order filter
``τ·ẏ_f = y − y_f`` on the speed reading."""

import math

import control as ct
import numpy as np
import pandas as pd
import pytest

import ifmdh_tf
from ifmdh_tf.cli import main
from ifmdh_tf.closed_loop import design, loop, tuning
from ifmdh_tf.closed_loop.controller import Controller, load_controller
from ifmdh_tf.closed_loop.linear_loop import LoopPlant

RPM = 30 / math.pi
TAU = 0.05


def _record(t, dT=1.0):
    return pd.DataFrame({"time_s": t, "n_T_ref_rpm": 700.0,
                         "T_l_Nm": np.where(t < 0.1, 50.0, 50.0 + dT)})  # fmt: skip


def test_filter_fast_path_twin_and_linear_loop_agree(paper):
    p = paper.replace({"effects.sensor_gain.n_T_rpm.gain": 0.02})  # the filter reads the reading
    c = Controller(K_p=0.003, K_i=0.08, filter_tau=TAU)
    t = np.linspace(0.0, 1.5, 301)
    rec = _record(t)
    res = loop.run_loop(p, rec, controller=c, rtol=1e-10)
    out = res.to_dataframe()
    assert res.drive_states == ("x_i", "y_f")
    assert res.x_c[1, 0] == pytest.approx(700.0, rel=1e-12)  # at rest on the reading
    # the PI's output is K_p·(n_ref − y_f) + x_i: it acts on the filtered reading
    np.testing.assert_allclose(out["f_s_Hz"], 0.003 * (700.0 - res.x_c[1]) + res.x_c[0],
                               rtol=1e-12)  # fmt: skip
    # the python-control twin
    cl = loop.closed_loop_system(p, c)
    x0 = loop.start_state(p, c, 700.0, 50.0)
    np.testing.assert_allclose(x0, np.concatenate([res.x[:, 0], res.x_c[:, 0]]), rtol=1e-12)
    r = ct.input_output_response(cl, t, np.array([np.full_like(t, 700.0), rec["T_l_Nm"]]), x0,
                                 solve_ivp_kwargs=dict(method="LSODA", rtol=1e-10, atol=1e-10))  # fmt: skip
    np.testing.assert_allclose(out["n_T_rpm"], r.outputs[cl.output_labels.index("omega_T")] * RPM,
                               rtol=1e-6)  # fmt: skip
    # the linear closed loop of design (PI, sensor gain and filter in the feedback path)
    f0 = out["f_s_Hz"].iloc[0]
    g = design.closed_loop_load(p, c, f0, 50.0)
    lin = ct.forced_response(g, t, np.where(t < 0.1, 0.0, 1.0)).outputs
    read = out["n_T_rpm"].to_numpy() - 700.0  # the linearisation's n_T_rpm is the reading
    assert np.max(np.abs(read - lin)) < 1e-3 * np.max(np.abs(lin))
    # the filter acts: without it the dip is smaller
    g0 = design.closed_loop_load(p, Controller(K_p=0.003, K_i=0.08), f0, 50.0)
    lin0 = ct.forced_response(g0, t, np.where(t < 0.1, 0.0, 1.0)).outputs
    assert np.min(lin) < np.min(lin0) * 1.005


def test_filter_is_in_the_margins_and_the_tuning(paper, tmp_path, capsys):
    c = Controller(K_p=0.003, K_i=0.08, filter_tau=TAU)
    f = LoopPlant(paper, 30.0, 100.0, c).figures(c.K_p, c.K_i)
    G = ct.ss(ifmdh_tf.linearize(paper, 30.0, 100.0, units="engineering")["n_T_rpm", "f_s"])
    L = ct.series(ct.ss(ct.tf([1.0], [TAU, 1.0])), ct.ss(ct.tf([0.003, 0.08], [1.0, 0.0])), G)
    gm, pm, sm, w180, wc, _ = ct.stability_margins(L, returnall=True)
    np.testing.assert_allclose(f.crossovers_rad_s, wc, rtol=1e-6)
    np.testing.assert_allclose(f.phase_margins_deg, pm, rtol=1e-6)
    m = design.margins(paper, c, 30.0, 100.0)
    assert m.phase_margin_deg == pytest.approx(ct.stability_margins(L)[1], rel=1e-6)
    assert f.pm_deg < LoopPlant(paper, 30.0, 100.0).figures(c.K_p, c.K_i).pm_deg  # its lag
    # ifmdh tune --filter-tau: tuned on the filtered loop, the filter written to the file
    out = tmp_path / "c.toml"
    assert main(["tune", "--params", "paper", "--f-s", "30", "--T-l", "100", "--max-sensitivity",
                 "1.4", "--filter-tau", str(TAU), "--out", str(out), "--json"]) == 0  # fmt: skip
    tuned = load_controller(out)
    assert tuned.filter_tau == TAU and tuned.sample_time is None
    Lt = ct.series(ct.ss(ct.tf([1.0], [TAU, 1.0])),
                   ct.ss(ct.tf([tuned.K_p, tuned.K_i], [1.0, 0.0])), G)  # fmt: skip
    w = np.geomspace(1e-2, 1e3, 200001)
    S = 1.0 / np.abs(1.0 + Lt(1j * w))
    assert S.max() == pytest.approx(1.4, rel=1e-5) and S.max() <= 1.4 * (1 + 1e-9)
    plain = tuning.tune(paper, 30.0, 100.0, max_sensitivity=1.4).controller
    assert abs(tuned.K_i / plain.K_i - 1) > 0.01


def test_a_sensor_gain_scales_the_loop_once(paper):
    """The linearised ``n_T_rpm`` is the reading: a 2 % sensor gain makes the loop 2 % larger
    at every frequency, not 2 % twice."""
    p = paper.replace({"effects.sensor_gain.n_T_rpm.gain": 0.02})
    w = np.geomspace(0.1, 100.0, 7)
    ratio = LoopPlant(p, 30.0, 100.0).response(w) / LoopPlant(paper, 30.0, 100.0).response(w)
    np.testing.assert_allclose(ratio, 1.02, rtol=1e-6)


def test_filter_with_ramp_limit_and_back_calculation(paper):
    """The filter's state sits between x_i and the ramp generator's f_r; a set-point step
    through the ramp limit with back-calculation: fast path and twin agree."""
    p = paper.replace({"inverter.ramp": 50.0})
    c = Controller(K_p=0.003, K_i=0.08, filter_tau=0.02, anti_windup="back_calculation", T_t=0.2)
    t = np.linspace(0.0, 0.6, 121)
    ref = np.where(t < 0.2, 700.0, 720.0)
    rec = pd.DataFrame({"time_s": t, "n_T_ref_rpm": ref, "T_l_Nm": 50.0})
    res = loop.run_loop(p, rec, controller=c, rtol=1e-9)
    assert res.drive_states == ("x_i", "y_f", "f_r")
    cl = loop.closed_loop_system(p, c)
    x0 = loop.start_state(p, c, 700.0, 50.0)
    r = ct.input_output_response(cl, t, np.array([ref, rec["T_l_Nm"]]), x0,
                                 solve_ivp_kwargs=dict(method="LSODA", rtol=1e-9, atol=1e-9))  # fmt: skip
    n_T = res.to_dataframe()["n_T_rpm"].to_numpy()
    np.testing.assert_allclose(n_T, r.outputs[cl.output_labels.index("omega_T")] * RPM, rtol=1e-7)
    assert n_T[-1] > 710.0  # it follows the step (K_i·e integrates it out over seconds)
