"""Figure 2 as a python-control interconnection, against the 7-state plant."""

import control as ct
import numpy as np
import pandas as pd
import pytest

import ifmdh_tf
from ifmdh_tf.errors import ParameterError


@pytest.fixture(scope="module")
def diag(paper):
    return ifmdh_tf.block_diagram(paper)


def test_structure(diag):
    names = {s.name for s in diag.syslist}
    assert {"H11", "H12", "H21", "H22", "H31", "H32", "H41", "H42", "H5", "motor"} <= names
    assert diag.input_labels == ["f_s", "T_l"]
    assert diag.output_labels == ["omega_e", "omega_p", "omega_m", "omega_T", "P", "T_e"]
    assert isinstance(diag, ct.InterconnectedSystem)
    assert isinstance(diag.syslist_index and diag.syslist[diag.syslist_index["H5"]],
                      ct.NonlinearIOSystem)  # fmt: skip
    assert diag.nstates == 17


def test_explicit_wiring_is_control_interconnects_by_name(paper, diag):
    """The diagram, built through ``InterconnectedSystem``'s constructor, has the maps
    ``control.interconnect`` makes by joining equal signal names."""
    from ifmdh_tf.blocks.diagram import FigureTwoSystem, _blocks

    assert type(diag) is FigureTwoSystem
    ref = ct.interconnect(_blocks(paper), inputs=list(diag.input_labels),
                          outputs=list(diag.output_labels))  # fmt: skip
    for attr in ("connect_map", "input_map", "output_map"):
        np.testing.assert_array_equal(getattr(diag, attr), getattr(ref, attr))
    assert diag.state_labels == ref.state_labels
    x, u = ifmdh_tf.diagram_state(paper, 27.74, 120.0, diagram=diag)
    x = x * (1.0 + 0.01 * np.random.default_rng(1).standard_normal(x.size))
    np.testing.assert_allclose(diag.dynamics(0.0, x, u), ref.dynamics(0.0, x, u), rtol=1e-12)
    ulist, ylist = diag.subsystem_io(0.0, x, u)
    np.testing.assert_allclose(diag.output_map @ ylist, ref.output(0.0, x, u), rtol=1e-12)
    for k, sub in enumerate(diag.syslist):  # each block's outputs from its own inputs
        xs = x[diag.state_offset[k] : diag.state_offset[k] + sub.nstates]
        us = ulist[diag.input_offset[k] : diag.input_offset[k] + sub.ninputs]
        ys = ylist[diag.output_offset[k] : diag.output_offset[k] + sub.noutputs]
        np.testing.assert_allclose(sub.output(0.0, xs, us), ys, rtol=1e-12, atol=1e-9)


def test_consistent_state_is_the_physical_equilibrium(paper, diag):
    for f, T in [(15.0, 40.0), (27.74, 200.0)]:
        x, u = ifmdh_tf.diagram_state(paper, f, T, diagram=diag)
        assert np.max(np.abs(diag.dynamics(0.0, x, u)) / (np.abs(x) + 1.0)) < 1e-10
        op = ifmdh_tf.steady_state(paper, f, T)
        want = [op.si[k] for k in diag.output_labels]
        np.testing.assert_allclose(diag.output(0.0, x, u), want, rtol=1e-10)


def test_analytic_linearisation_matches_finite_differences(paper, diag):
    x, u = ifmdh_tf.diagram_state(paper, 27.74, 120.0, diagram=diag)
    lin = ct.linearize(diag, x, u)
    fd = np.zeros_like(lin.A)
    for i in range(x.size):  # central differences, step scaled to each state
        h = 1e-5 * max(abs(x[i]), 1.0)
        xp, xm = x.copy(), x.copy()
        xp[i] += h
        xm[i] -= h
        fd[:, i] = (diag.dynamics(0.0, xp, u) - diag.dynamics(0.0, xm, u)) / (2 * h)
    scale = np.abs(lin.A).max(axis=0) + 1e-12
    assert np.max(np.abs(lin.A - fd) / scale) < 2e-5  # FD truncation/rounding, not the Jacobian


@pytest.mark.parametrize("f,T", [(12.0, 30.0), (27.74, 200.0), (50.0, 120.0)])
def test_h_form_and_plant_have_the_same_transfer_function(paper, diag, f, T):
    x, u = ifmdh_tf.diagram_state(paper, f, T, diagram=diag)
    g_h = ct.linearize(diag, x, u)["omega_T", "T_l"]
    g_p = ifmdh_tf.linearize(paper, f, T)["omega_T", "T_l"]
    w = np.logspace(-1, 3, 300)
    a, b = g_h(1j * w), g_p(1j * w)
    assert np.max(np.abs(a - b) / np.abs(b)) < 1e-8


def test_h_form_has_the_extra_modes_at_zero(paper, diag):
    x, u = ifmdh_tf.diagram_state(paper, 27.74, 100.0, diagram=diag)
    poles = np.linalg.eigvals(ct.linearize(diag, x, u).A)
    plant_poles = ifmdh_tf.linearize(paper, 27.74, 100.0).poles()
    # every physical pole is a pole of the H-form ...
    for p_ in plant_poles:
        assert np.min(np.abs(poles - p_)) < 1e-6 * abs(p_)
    # ... plus modes at s = 0 (conserved integration constants of the differentiated balances)
    assert np.sum(np.abs(poles) < 1e-6) >= 2


def _case1(T_end=10.0, rate=256):
    t = np.arange(0, T_end, 1 / rate)
    f = np.interp(t, [0, 1, 7, T_end], [9.33, 9.33, 33.3, 33.3])
    T = np.interp(t, [0, 3, 6, T_end], [80, 80, 150, 150])
    return t, f, T


def test_ten_seconds_of_the_diagram_follow_the_plant(paper, diag):
    t, f, T = _case1()
    x0, _ = ifmdh_tf.diagram_state(paper, f[0], T[0], diagram=diag)
    X, Y = diag.compiled().simulate(t, np.array([f, T]), x0, rtol=1e-9)
    inp = pd.DataFrame({"time_s": t, "f_s_Hz": f, "T_l_Nm": T})
    res = ifmdh_tf.simulation.fast_path.run(paper, inp, rtol=1e-9)
    rpm = 30 / np.pi
    for i, k in enumerate(["omega_e", "omega_p", "omega_m", "omega_T"]):
        assert np.max(np.abs(Y[i] - res.y[k])) * rpm < 0.01, k
    assert np.max(np.abs(Y[4] - res.y["P"])) * 1e-6 < 0.001
    # no drift of the s = 0 modes: after 3 s at constant inputs the diagram rests at the
    # physical operating point of the final inputs, computed independently of the run
    x_end, u_end = ifmdh_tf.diagram_state(paper, f[-1], T[-1], diagram=diag)
    y_run = diag.output(t[-1], X[:, -1], u_end)
    y_ref = diag.output(t[-1], x_end, u_end)
    assert np.max(np.abs(y_run[:4] - y_ref[:4])) * rpm < 0.01  # omega_e, _p, _m, _T
    assert abs(y_run[4] - y_ref[4]) * 1e-6 < 0.001  # P [MPa]
    assert abs(y_run[5] - y_ref[5]) < 0.01  # T_e [N·m]
    assert abs(Y[3, -1] - res.y["omega_T"][-1]) * rpm < 0.01


def test_compiled_path_equals_python_control_path(paper, diag):
    t = np.linspace(0, 0.4, 201)
    f = 20 + 10 * t
    T = 60 + 100 * t
    x0, _ = ifmdh_tf.diagram_state(paper, f[0], T[0], diagram=diag)
    atol = 1e-10 * np.maximum(np.abs(x0), 1.0)
    ref = ct.input_output_response(diag, t, [f, T], x0, solve_ivp_method="LSODA",
                                   solve_ivp_kwargs={"rtol": 1e-10, "atol": atol})  # fmt: skip
    X, Y = diag.compiled().simulate(t, np.array([f, T]), x0, rtol=1e-10)
    scale = np.abs(ref.outputs).max(axis=1, keepdims=True)
    assert np.max(np.abs(Y - ref.outputs) / scale) < 1e-6


def test_find_operating_point_works_on_the_diagram(paper, diag):
    x, u = ifmdh_tf.diagram_state(paper, 30.0, 90.0, diagram=diag)
    xeq, ueq = ct.find_operating_point(diag, x * (1 + 1e-6), u)
    assert np.max(np.abs(diag.dynamics(0.0, xeq, ueq))) < 1e-6 * np.max(np.abs(x))


def test_effects_are_refused(paper):
    with pytest.raises(ParameterError, match="without effects"):
        ifmdh_tf.block_diagram(paper.with_effect("turbulent_leakage", k=1e-9))
