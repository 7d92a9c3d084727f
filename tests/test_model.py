"""The generated right-hand side, outputs and Jacobians against the hand-written oracle."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import ifmdh_tf
from ifmdh_tf.numeric import codegen
from ifmdh_tf.parameters.params import CorrectionMap
from ifmdh_tf.physics import model

import oracle
from conftest import EFFECT_EXAMPLES

CMAP_P = CorrectionMap([0.0, 60.0, 120.0], [0.0, 1e7, 3e7],
                       [[0.0, 1e-6, 3e-6], [5e-7, 2e-6, 4e-6], [1e-6, 2.5e-6, 6e-6]])  # fmt: skip
CMAP_M = CorrectionMap([0.0, 100.0], [0.0, 3e7], [[0.0, -1e-6], [2e-6, 1e-6]])


def _state(rng):
    return np.array([
        rng.uniform(20, 150), rng.uniform(20, 150), rng.uniform(0.0, 0.2), rng.uniform(10, 150),
        rng.uniform(10, 150), rng.uniform(0.0, 0.2), rng.uniform(1e5, 3e7),
    ])  # fmt: skip


ALL = [None, *EFFECT_EXAMPLES]


@pytest.mark.parametrize("effect", ALL)
def test_rhs_and_outputs_match_oracle(paper, effect):
    p = paper if effect is None else paper.with_effect(effect, **EFFECT_EXAMPLES[effect])
    b = codegen.bind(p)
    rng = np.random.default_rng(1)
    for _ in range(20):
        x = _state(rng)
        u = [rng.uniform(5, 60), rng.uniform(-50, 300)]
        t = rng.uniform(0, 20)
        got = np.array(b.rhs(t, x.tolist(), u, b.p))
        want = oracle.rhs(p, t, x, u)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(b.outputs(t, x, u)[:, ()] if False else b.outputs(t, x, u),
                                   oracle.outputs(p, t, x, u), rtol=1e-12, atol=1e-12)  # fmt: skip


def test_correction_maps_match_oracle(paper):
    p = paper.replace({"pump.correction": CMAP_P, "hydraulic_motor.correction": CMAP_M})
    b = codegen.bind(p)
    rng = np.random.default_rng(2)
    for _ in range(30):
        x = _state(rng)
        x[1] = rng.uniform(-10, 140)  # also beyond the map (clamped)
        x[6] = rng.uniform(-1e6, 4e7)
        u = [30.0, 100.0]
        np.testing.assert_allclose(b.rhs(0.0, x.tolist(), u, b.p), oracle.rhs(p, 0.0, x, u),
                                   rtol=1e-11, atol=1e-8)  # fmt: skip


@pytest.mark.parametrize("effect", ALL)
def test_jacobian_matches_finite_differences(paper, effect):
    p = paper if effect is None else paper.with_effect(effect, **EFFECT_EXAMPLES[effect])
    p = p.replace({"pump.correction": CMAP_P})
    b = codegen.bind(p)
    rng = np.random.default_rng(3)
    x = _state(rng)
    u = [27.0, 120.0]
    A, B, C, D = b.linear_matrices(1.5, x, u)
    scale = np.array([1, 1, 1e-3, 1, 1, 1e-3, 1e4])
    for i in range(7):
        h = 1e-6 * scale[i]
        xp, xm = x.copy(), x.copy()
        xp[i] += h
        xm[i] -= h
        fd = (oracle.rhs(p, 1.5, xp, u) - oracle.rhs(p, 1.5, xm, u)) / (2 * h)
        np.testing.assert_allclose(A[:, i], fd, rtol=1e-5, atol=1e-6 * np.abs(A).max())
        fdy = (oracle.outputs(p, 1.5, xp, u) - oracle.outputs(p, 1.5, xm, u)) / (2 * h)
        np.testing.assert_allclose(
            C[:, i], fdy, rtol=1e-5, atol=1e-6 * (np.abs(C[:, i]).max() + 1e-12)
        )
    for j, h in enumerate((1e-6, 1e-4)):
        up, um = list(u), list(u)
        up[j] += h
        um[j] -= h
        fd = (oracle.rhs(p, 1.5, x, up) - oracle.rhs(p, 1.5, x, um)) / (2 * h)
        np.testing.assert_allclose(B[:, j], fd, rtol=1e-5, atol=1e-6 * np.abs(B).max())


def test_inactive_effects_leave_no_terms():
    nominal = model.specialise(())
    names = {s.name for e in nominal.rhs for s in e.free_symbols}
    assert not any("__" in n for n in names)
    assert model.specialise(()).parameter_keys == tuple(
        k
        for k in model.PARAM_KEYS
        if not k.startswith("effects.") and k not in ("pump.correction",)
    )  # every physical parameter is used


@pytest.mark.parametrize("effect", list(EFFECT_EXAMPLES))
def test_effect_at_neutral_value_is_the_nominal_model(paper, effect):
    spec = ifmdh_tf.physics.effects.CATALOGUE[effect]
    vals = dict(EFFECT_EXAMPLES[effect])
    vals.update(dict.fromkeys(spec.sizes, 0.0))  # the main parameter (a user term: every c)
    p0 = paper.with_effect(effect, **vals)
    b0, bn = codegen.bind(p0), codegen.bind(paper)
    rng = np.random.default_rng(4)
    for _ in range(5):
        x = _state(rng).tolist()
        np.testing.assert_allclose(b0.rhs(3.0, x, [30.0, 80.0], b0.p),
                                   bn.rhs(3.0, x, [30.0, 80.0], bn.p), rtol=1e-14, atol=1e-12)  # fmt: skip


@given(st.floats(1.0, 200.0), st.floats(0.0, 4e7))
def test_steady_reduction_back_substitution(w_e, P):
    """States rebuilt from (omega_e, omega_m, P) satisfy the four eliminated equations."""
    p = ifmdh_tf.presets.paper()
    b = codegen.bind(p)
    res, jac, states = b.steady
    w_m = 0.9 * w_e
    u = [np.array([30.0]), np.array([90.0])]
    x = np.array([np.broadcast_to(v, (1,)) for v in states([np.array([w_e]), np.array([w_m]),
                                                            np.array([P])], u, b.p)])[:, 0]  # fmt: skip
    f = np.array(b.rhs(0.0, x.tolist(), [30.0, 90.0], b.p))
    R = np.array([np.broadcast_to(v, (1,)) for v in res([np.array([w_e]), np.array([w_m]),
                                                        np.array([P])], u, b.p)])[:, 0]  # fmt: skip
    # eliminated equations (omega_p, theta_1, omega_T, theta_2 rates) vanish ...
    assert np.allclose(f[[1, 2, 4, 5]], 0.0, atol=1e-9 * (1 + np.abs(f).max()))
    # ... and the remaining three are the reduced residual
    np.testing.assert_allclose(f[[0, 3, 6]], R, rtol=1e-12, atol=1e-9)
