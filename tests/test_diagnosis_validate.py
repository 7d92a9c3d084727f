"""The held-out check allows for the fitted parameters' estimation error
(ifmdh_tf.diagnosis.validate).

With the right model the held-out residual is noise plus ``J·δ``, ``δ`` the fit's error of
covariance ``C``; its whitened coefficients are N(0, I + G·C·Gᵀ), and the check whitens them
again with ``(I + G·C·Gᵀ)^(-1/2)``.  Without it, a fit with nearly collinear parameters
failed its own held-out check far more often than ``alpha``.
"""

import numpy as np

from ifmdh_tf.diagnosis.noise import ChannelNoise, NoiseModel
from ifmdh_tf.diagnosis.validate import predictive_whitened


def _setup(rng, n=200, k=3):
    noise = NoiseModel(channels={"a": ChannelNoise(white=1.0, ar=0.0, phi=0.0, dt=1e-3),
                                 "b": ChannelNoise(white=0.5, ar=0.3, phi=0.9, dt=1e-3)},
                       smooth_order=8)  # fmt: skip
    t = np.linspace(0.0, 1.0, n)
    J = {"a": np.column_stack([np.sin(3 * t), t, np.exp(-4 * t)][:k]) * 3.0,
         "b": np.column_stack([np.cos(2 * t), t**2, np.ones(n)][:k]) * 2.0}  # fmt: skip
    A = rng.normal(size=(k, k))
    C = A @ A.T + 0.1 * np.eye(k)
    return noise, J, C


def _coloured(rng, m: ChannelNoise, n):
    from scipy.signal import lfilter

    ar = lfilter([1.0], [1.0, -m.phi], rng.normal(0.0, m.ar, n + 2000))[2000:]
    return rng.normal(0.0, m.white, n) + ar


def test_prediction_error_is_whitened_to_unit_variance():
    rng = np.random.default_rng(7)
    noise, J, C = _setup(rng)
    n = J["a"].shape[0]
    L = np.linalg.cholesky(C)
    raw, out = [], []
    for _ in range(3000):
        d = L @ rng.normal(size=C.shape[0])
        u = {}
        for c, m in noise.channels.items():
            r = _coloured(rng, m, n) + J[c] @ d
            u[c] = m.whiten(r / m.sigma)
        w = predictive_whitened(u, (C, J), noise)
        raw.append(np.concatenate([u[c] for c in noise.channels]))
        out.append(np.concatenate([w[c] for c in noise.channels]))
    raw, out = np.array(raw), np.array(out)
    # the directions the parameter error moves: G·C^(1/2) = U·S·Vᵀ
    G = np.vstack([m.whiten(J[c] / m.sigma) for c, m in noise.channels.items()])
    U, S, _ = np.linalg.svd(G @ L, full_matrices=False)
    assert np.all(S > 3.0)  # the parameter error dominates there
    var_raw = np.var(raw @ U, axis=0)
    var_out = np.var(out @ U, axis=0)
    np.testing.assert_allclose(var_raw, 1.0 + S**2, rtol=0.12)
    np.testing.assert_allclose(var_out, 1.0, rtol=0.12)
    # everything else is left as it was (unit variance under the noise model)
    P = np.eye(G.shape[0]) - U @ U.T
    np.testing.assert_allclose((out - raw) @ P, 0.0, atol=1e-9)
    assert abs(float(np.mean(np.var(raw @ P, axis=0))) * G.shape[0] / (G.shape[0] - 3) - 1) < 0.1


def test_no_usable_covariance_leaves_the_residual_alone():
    rng = np.random.default_rng(1)
    noise, J, C = _setup(rng)
    u = {c: rng.normal(size=J[c].shape[0]) for c in noise.channels}
    same = predictive_whitened(u, (np.full_like(C, np.nan), J), noise)
    assert all(np.array_equal(same[c], u[c]) for c in u)
    same = predictive_whitened(u, (np.zeros((0, 0)), {c: None for c in u}), noise)
    assert all(np.array_equal(same[c], u[c]) for c in u)


def test_got_worse_keeps_its_level_and_catches_a_worse_model():
    """A right diagnosed model beside a nominal one that differs by ``w`` (‖w‖ = 3 noise σ,
    whitened): "worse" at most at the level; a diagnosed model off by the same ``w`` from a
    right nominal one is worse whenever ``‖w‖`` clears the quantile by a margin.  The former
    nrmse rule (2 % worse) called a right model worse on a channel at its noise floor."""
    from ifmdh_tf.diagnosis.validate import got_worse

    rng = np.random.default_rng(5)
    nm = ChannelNoise(white=1.0, ar=0.0, phi=0.0, dt=1e-3)
    n = 2000
    t = np.linspace(0.0, 1.0, n)
    shape = np.sin(2 * np.pi * t) / np.sqrt(np.mean(np.sin(2 * np.pi * t) ** 2) * n)
    false, caught = 0, 0
    for _ in range(400):
        e = rng.normal(0.0, 1.0, n)
        false += got_worse(e + 3.0 * shape, e, nm, 0.01)  # the diagnosed model is right
        caught += got_worse(e, e + 6.0 * shape, nm, 0.01)  # the nominal one is
    assert false <= 10  # 1 % of 400 is 4; P(> 10) < 0.3 %
    assert caught >= 390
