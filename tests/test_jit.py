"""The optional numba path gives the plain path's answer (it only changes how the RHS runs)."""

import numpy as np
import pandas as pd
import pytest

import ifmdh_tf
from ifmdh_tf.errors import ParameterError
from ifmdh_tf.numeric import codegen, jit

from conftest import EFFECT_EXAMPLES

needs_numba = pytest.mark.skipif(not jit.available(), reason="numba not installed (optional extra)")


def _rec():
    t = np.linspace(0, 3, 601)
    return pd.DataFrame({
        "time_s": t,
        "f_s_Hz": np.interp(t, [0, 0.5, 2.0, 3.0], [15, 15, 35, 35]),
        "T_l_Nm": np.interp(t, [0, 1.0, 2.5, 3.0], [40, 40, 160, 160]),
    })  # fmt: skip


@needs_numba
@pytest.mark.parametrize(
    "effect", [None, "coulomb_friction_pump", "turbulent_leakage", "rotor_heating"]
)
def test_jit_equals_plain(paper, effect):
    p = paper if effect is None else paper.with_effect(effect, **EFFECT_EXAMPLES[effect])
    a = ifmdh_tf.simulation.fast_path.run(p, _rec(), rtol=1e-10, jit=False)
    b = ifmdh_tf.simulation.fast_path.run(p, _rec(), rtol=1e-10, jit=True)
    assert "numba" in b.stats["method"] and "numba" not in a.stats["method"]
    scale = np.abs(a.x).max(axis=1, keepdims=True)
    assert np.max(np.abs(a.x - b.x) / scale) < 1e-6


@needs_numba
def test_compiled_rhs_is_the_generated_rhs(paper):
    b = codegen.bind(paper)
    rhs, jac = jit.functions(b)
    sig = ifmdh_tf.simulation.fast_path.InputSignal([0.0, 1.0], [20.0, 30.0], [50.0, 90.0])
    args = jit.odeint_args(sig, b.p)
    x = ifmdh_tf.steady_state(paper, 25.0, 70.0).x * 1.01
    np.testing.assert_allclose(
        rhs(x, 0.5, *args), b.rhs(0.5, x.tolist(), sig(0.5), b.p), rtol=1e-13
    )
    np.testing.assert_allclose(
        jac(x, 0.5, *args), b.jac_x(0.5, x.tolist(), sig(0.5), b.p), rtol=1e-13
    )


@needs_numba
def test_environment_switch(monkeypatch):
    monkeypatch.setenv("IFMDH_TF_JIT", "1")
    assert jit.enabled(None)
    monkeypatch.setenv("IFMDH_TF_JIT", "0")
    assert not jit.enabled(None)
    assert not jit.enabled(False)


def test_jit_requested_without_numba(monkeypatch, paper):
    monkeypatch.setattr(jit, "available", lambda: False)
    with pytest.raises(ParameterError, match="numba"):
        ifmdh_tf.simulation.fast_path.run(paper, _rec(), jit=True)


@needs_numba
def test_closed_loop_jit_equals_plain(paper):
    from ifmdh_tf.closed_loop.controller import Controller

    p = paper.replace({"inverter.f_min": 5.0, "inverter.f_max": 31.0, "inverter.ramp": 40.0})
    ctrl = Controller(K_p=0.003, K_i=0.08, anti_windup="back_calculation", T_t=0.5,
                      feedforward=True)  # fmt: skip
    t = np.linspace(0.0, 1.5, 301)
    rec = pd.DataFrame({"time_s": t, "n_T_ref_rpm": np.interp(t, [0, 0.2, 1.0, 1.5],
                        [500, 500, 800, 800]), "T_l_Nm": np.where(t < 0.6, 60.0, 140.0)})  # fmt: skip
    a = ifmdh_tf.closed_loop.loop.run_loop(p, rec, controller=ctrl, rtol=1e-10, jit=False)
    b = ifmdh_tf.closed_loop.loop.run_loop(p, rec, controller=ctrl, rtol=1e-10, jit=True)
    assert "numba" in b.stats["method"] and "numba" not in a.stats["method"]
    scale = np.abs(a.x).max(axis=1, keepdims=True)
    assert np.max(np.abs(a.x - b.x) / scale) < 1e-6
    np.testing.assert_allclose(b.u[0], a.u[0], rtol=1e-6)
    assert b.u[0].max() == pytest.approx(31.0, abs=1e-3)  # the limit was hit


def test_closed_loop_jit_requested_without_numba(monkeypatch, paper):
    from ifmdh_tf.closed_loop.controller import Controller

    monkeypatch.setattr(jit, "available", lambda: False)
    rec = pd.DataFrame({"time_s": [0.0, 0.1], "n_T_ref_rpm": 700.0, "T_l_Nm": 50.0})
    with pytest.raises(ParameterError, match="numba"):
        ifmdh_tf.simulate(paper, rec, controller=Controller(K_p=0.003, K_i=0.08), jit=True)
