"""Hypothesis properties across realisations (xarray-style properties/ folder)."""

import warnings

import control as ct
import numpy as np
import pandas as pd
from hypothesis import example, given
from hypothesis import strategies as st

import ifmdh_tf

PAPER = ifmdh_tf.presets.paper()
freqs = st.floats(min_value=12.0, max_value=55.0)
loads = st.floats(min_value=0.0, max_value=200.0)


@given(freqs, loads, st.floats(-0.3, 0.3), st.floats(-40.0, 40.0))
@example(12.0, 174.0, -0.25, 17.0)  # the hydraulic motor swings through zero (found by hypothesis)
def test_simulation_settles_at_steady_state(f, T, df_rel, dT):
    """Steady state of the simulation equals steady_state (after a step of both inputs)."""
    f2, T2 = f * (1 + df_rel), max(T + dT, 0.0)
    t = np.linspace(0, 25, 251)
    rec = pd.DataFrame(
        {"time_s": t, "f_s_Hz": np.where(t < 1, f, f2), "T_l_Nm": np.where(t < 1, T, T2)}
    )
    rec.loc[1:, ["f_s_Hz", "T_l_Nm"]] = [f2, T2]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ifmdh_tf.errors.IfmdhWarning)
        res = ifmdh_tf.simulation.fast_path.run(PAPER, rec, rtol=1e-9)
    # the preset's inverter delivers at most f_max (f2 reaches 71.5 Hz against 70 Hz)
    op = ifmdh_tf.steady_state(PAPER, min(f2, PAPER.inverter.f_max), T2)
    # a fast frequency drop may pull the line below 0 bar for a moment (a negative-pressure
    # excursion); a step that leaves the hydraulic motor slower than the step's own change of
    # its speed may swing it through zero (the couplings ring; 12 -> 9 Hz with 174 -> 191 N·m:
    # 115.5 -> 13.8 rpm, dipping to -1.1 rpm); nothing else may leave the envelope here
    n1, n2 = ifmdh_tf.steady_state(PAPER, f, T)["n_m_rpm"], op["n_m_rpm"]
    allowed = {"negative_pressure"} | ({"reversed"} if n2 < abs(n1 - n2) else set())
    assert {e.kind for e in res.excursions} <= allowed
    np.testing.assert_allclose(res.x[:, -1], op.x, rtol=1e-5, atol=1e-7)


@given(freqs, loads)
def test_dc_gain_is_static_slope(f, T):
    lin = ifmdh_tf.linearize(PAPER, f, T)
    h = 1e-3
    slope = (ifmdh_tf.steady_state(PAPER, f, T + h).si["omega_T"]
             - ifmdh_tf.steady_state(PAPER, f, T - h).si["omega_T"]) / (2 * h)  # fmt: skip
    assert abs(float(ct.dcgain(lin["omega_T", "T_l"])) / slope - 1) < 1e-6


DIAG = ifmdh_tf.block_diagram(PAPER)


@given(freqs, loads)
def test_h_form_equals_plant_transfer_function(f, T):
    x, u = ifmdh_tf.diagram_state(PAPER, f, T, diagram=DIAG)
    a = ct.linearize(DIAG, x, u)["omega_T", "T_l"]
    b = ifmdh_tf.linearize(PAPER, f, T)["omega_T", "T_l"]
    w = np.logspace(-1, 3, 60)
    ga, gb = a(1j * w), b(1j * w)
    assert np.max(np.abs(ga - gb) / np.abs(gb)) < 1e-8


@given(st.lists(freqs, min_size=1, max_size=6), st.lists(loads, min_size=1, max_size=6))
def test_vectorised_steady_state_matches_scalar(fs, Ts):
    f = np.array(fs)[:, None]
    T = np.array(Ts)[None, :]
    ops = ifmdh_tf.steady_state(PAPER, f, T)
    i, j = len(fs) - 1, len(Ts) - 1
    one = ifmdh_tf.steady_state(PAPER, fs[i], Ts[j])
    assert abs(ops["n_T_rpm"][i, j] - one["n_T_rpm"]) < 1e-9 * one["n_T_rpm"]
