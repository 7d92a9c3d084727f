"""The noise stage on coloured noise (ifmdh_tf.diagnosis.noise and .detect).

Null residuals of white + AR(1) noise, the bench's sensor-filter and vibration noise: the
white-plus-AR(1) fit must recover the correlation time and the white floor, and the smooth
test must keep its level - also at high sample rates with strongly coloured noise, where a
fit that misses the white floor (it sits decades below the AR level at low frequency)
extrapolates the wrong spectrum into the smooth band and fires on pure noise.
"""

import math

import numpy as np
import pytest

from ifmdh_tf.diagnosis import synthetic
from ifmdh_tf.diagnosis.detect import smooth_order, smooth_test
from ifmdh_tf.diagnosis.noise import ChannelNoise, estimate_channel

DURATION = 6.0


def _draw(rng, rate, tau, share):
    n = int(DURATION * rate)
    return synthetic.coloured(rng, n, 1.0, 1.0 / rate, tau, share), n


@pytest.mark.parametrize("rate, tau, share", [(100.0, 0.03, 0.7), (1000.0, 0.015, 0.95),
                                              (2000.0, 0.03, 0.95), (2000.0, 0.005, 0.5)])  # fmt: skip
def test_fit_recovers_correlation_time_and_white_floor(rate, tau, share):
    rng = np.random.default_rng(int(rate + 1000 * tau))
    taus, whites = [], []
    for _ in range(8):
        x, n = _draw(rng, rate, tau, share)
        nm = estimate_channel(x, smooth_order(n, DURATION), 1.0 / rate)
        taus.append(nm.tau)
        whites.append(nm.white)
    assert np.median(taus) == pytest.approx(tau, rel=0.15)
    assert np.median(whites) == pytest.approx(math.sqrt(1.0 - share), rel=0.1)


def test_white_noise_keeps_no_ar_part():
    rng = np.random.default_rng(5)
    kept = 0
    for _ in range(20):
        x = rng.normal(0.0, 0.3, 4000)
        nm = estimate_channel(x, 24, 1e-3)
        kept += nm.ar > 0
        assert nm.sigma == pytest.approx(0.3, rel=0.05)
    assert kept <= 2


@pytest.mark.parametrize("rate, tau", [(1000.0, 0.03), (2000.0, 0.015), (2000.0, 0.03)])
def test_smooth_test_keeps_its_level_on_strongly_coloured_noise(rate, tau):
    """50 null draws at alpha = 1 %: at most 3 alarms (P < 0.2 % if the level holds).

    Before the white floor was fitted on a log scale these cells fired on 70-100 % of the
    draws at the per-channel level alpha/5."""
    rng = np.random.default_rng(int(rate * tau))
    alarms = 0
    for _ in range(50):
        x, n = _draw(rng, rate, tau, 0.95)
        K = smooth_order(n, DURATION)
        alarms += smooth_test(x, estimate_channel(x, K, 1.0 / rate), K, 0.01).flag
    assert alarms <= 3


def test_smooth_test_still_sees_a_slow_error_under_coloured_noise():
    """The fit must not absorb a real model error: a slow sine (1σ; its whitened energy is
    about 12 times the BIC penalty against the AR level at low frequency) is found, and the
    noise model fitted with it in the record keeps the true correlation time."""
    rng = np.random.default_rng(11)
    rate = 1000.0
    found = 0
    for _ in range(10):
        x, n = _draw(rng, rate, 0.02, 0.7)
        t = np.arange(n) / rate
        y = x + 1.0 * np.sin(2 * math.pi * 0.25 * t)
        K = smooth_order(n, DURATION)
        nm = estimate_channel(y, K, 1.0 / rate)
        assert nm.tau == pytest.approx(0.02, rel=0.25)
        found += smooth_test(y, nm, K, 0.01).flag
    assert found == 10


def test_psd_matches_the_ar1_closed_form():
    nm = ChannelNoise(white=0.2, ar=0.1, phi=0.9, dt=1e-3)
    s = nm.psd(1000)
    assert s[0] == pytest.approx(0.04 + 0.01 / 0.01)
    assert nm.sigma == pytest.approx(math.sqrt(0.04 + 0.01 / (1 - 0.81)))
    assert nm.tau == pytest.approx(-1e-3 / math.log(0.9))


def _two_times(rng, n, dt, tau1, tau2, share=0.7):
    """White noise plus the *sum* of two AR(1) processes of equal variance (noise with two
    correlation times, e.g. a sensor filter beside a slower vibration)."""
    from scipy.signal import lfilter

    x = 0.0
    for tau in (tau1, tau2):
        y = lfilter([1.0], [1.0, -math.exp(-dt / tau)], rng.normal(0.0, 1.0, n + 20000))[20000:]
        x = x + y / np.std(y) / math.sqrt(2.0)
    return math.sqrt(share) * x / np.std(x) + math.sqrt(1.0 - share) * rng.normal(0.0, 1.0, n)


def test_two_correlation_times_are_recovered():
    """On a long record the second AR part is kept and both correlation times come out."""
    rng = np.random.default_rng(11)
    dt = 1e-3
    x = _two_times(rng, 60000, dt, 0.004, 0.04)
    nm = estimate_channel(x, smooth_order(60000, 60.0), dt)
    assert nm.ar2 > 0
    assert sorted([nm.tau, nm.tau2]) == pytest.approx([0.004, 0.04], rel=0.25)
    assert nm.sigma == pytest.approx(float(np.std(x)), rel=0.05)
    # the model's spectrum is the sum of its parts: its variance is the integral of psd
    assert float(np.mean(nm.psd(60000))) == pytest.approx(nm.sigma**2, rel=1e-3)


def test_smooth_test_keeps_its_level_on_noise_with_two_correlation_times():
    """200 null draws (6 s at 1 kHz, τ 3-10 ms and 20-60 ms summed) at alpha = 1 %: at most
    7 alarms (P < 0.5 % at the 1.3 % measured on 600 other draws; a second correlation time
    near the smooth band's edge, 1/(2π·2 Hz) = 80 ms, is not always told apart).

    With one AR part the model extrapolated the wrong level into the smooth band and fired
    on 9.5 % of such draws (4.3 % with a second part kept only under BIC)."""
    rng = np.random.default_rng(2024)
    dt, n = 1e-3, 6000
    K = smooth_order(n, n * dt)
    alarms = 0
    for _ in range(200):
        x = _two_times(rng, n, dt, rng.uniform(0.003, 0.01), rng.uniform(0.02, 0.06))
        nm = estimate_channel(x, K, dt)
        alarms += smooth_test(x, nm, K, 0.01).flag
    assert alarms <= 7


@pytest.mark.parametrize("binned", [False, True])
def test_noise_search_grid_at_once_is_the_scalar_cost_point_by_point(binned):
    """The coarse grid of the noise search, evaluated in one pass per correlation time, has
    the Whittle cost of every point as the scalar cost gives it and the same best point,
    on raw and on binned ordinates of a coloured residual."""
    from ifmdh_tf.diagnosis import noise as nz

    rng = np.random.default_rng(11)
    n, K = 4000, 40
    e = rng.standard_normal(n)
    r = 0.3 * e + np.convolve(rng.standard_normal(n), 0.9 ** np.arange(40))[:n]
    d2 = nz.dct(r)[K:] ** 2
    cosw = np.cos(np.pi * np.arange(K, n) / n)
    db, cb, wb = nz._binned(d2, cosw) if binned else (d2, cosw, None)
    lts = np.linspace(np.log(1 / 3), np.log(200.0), 16)
    lrs = np.linspace(np.log(1e-7), np.log(1e3), 21)
    got = nz.grid_costs(db, cb, wb, lts, lrs)
    ref = np.array([[nz._cost(db, cb, np.exp(-1 / np.exp(a)), np.exp(b), wb)[0] for b in lrs]
                    for a in lts])  # fmt: skip
    np.testing.assert_allclose(got, ref, rtol=1e-13)
    assert np.argmin(got) == np.argmin(ref)
