"""The whole-band stage of the diagnosis (ifmdh_tf.diagnosis.band and the pipeline).

A ripple above the smooth band - a load-torque ripple at 7 Hz, a pump-flow ripple at the
pump shaft frequency - is a gap the smooth-band tests cannot see: the report must not say
``explained``, and must list the line with the physical frequency it sits at.  On noise of
every kind a bench shows (white + AR(1), two correlation times, quantised readings) the line
and broadband tests must keep their level.
"""

import math

import numpy as np
import pytest
from scipy.signal import lfilter

import ifmdh_tf
from ifmdh_tf.diagnosis import synthetic
from ifmdh_tf.diagnosis.band import band_test, line_test, nearest, physical_frequencies
from ifmdh_tf.diagnosis.detect import smooth_order
from ifmdh_tf.diagnosis.noise import ChannelNoise, estimate_noise

ALPHA = 0.01
#: short records at a moderate rate: each diagnosis takes seconds
DURATION, RATE = 3.0, 250.0
CHANNELS = ["n_m_rpm", "p_MPa", "T_sh_Nm"]


def _inputs():
    return synthetic.step_inputs(DURATION, sample_rate=RATE, f_s=25.0, T_l=100.0,
                                 steps=[(1.5, None, 130.0)])  # fmt: skip


def _pump_shaft_hz(p, inp):
    sim = ifmdh_tf.simulate(p, inp)
    return float(np.mean(sim["n_p_rpm"])) / 60.0


@pytest.mark.slow
def test_load_ripple_at_7_hz_is_not_explained_and_listed():
    p = ifmdh_tf.presets.paper()
    truth = p.with_effect("extra_term", equation="load", c_sin=6.0, frequency=7.0)
    rec = synthetic.record(truth, _inputs(), channels=CHANNELS, seed=11)
    rep = ifmdh_tf.diagnose(rec, p, locate_gap=False)
    assert rep.significant and not rep.explained
    assert rep.verdict == "unexplained"
    d = rep.to_dict()
    assert d["lines"] and all(set(x) == {"channel", "f_Hz", "amplitude", "near"}
                              for x in d["lines"])  # fmt: skip
    assert any(abs(x["f_Hz"] - 7.0) < 2.0 / DURATION for x in d["lines"])
    assert any("spectral line" in n and "7" in n for n in rep.notes)


@pytest.mark.slow
def test_pump_flow_ripple_at_shaft_frequency_is_named_and_proposed():
    p = ifmdh_tf.presets.paper()
    inp = _inputs()
    f = _pump_shaft_hz(p, inp)
    truth = p.with_effect("extra_term", equation="line", c_sin=2e-5, frequency=f)
    rec = synthetic.record(truth, inp, channels=CHANNELS, seed=12)
    rep = ifmdh_tf.diagnose(rec, p)
    assert rep.verdict == "unexplained" and not rep.explained
    near = [x for x in rep.lines if abs(x["f_Hz"] - f) < 2.0 / DURATION]
    assert near and all(x["near"] is not None and "pump shaft 1×" in x["near"] for x in near)
    # the pressure amplitude of the ripple, in MPa: that of the truth's own residual
    clean = synthetic.record(truth, inp, channels=["p_MPa"], noise=None)
    nominal = ifmdh_tf.simulate(p, inp)
    amp = 0.5 * float(np.ptp((clean["p_MPa"] - nominal["p_MPa"]).to_numpy()[len(inp) // 4 :]))
    got = next(x["amplitude"] for x in near if x["channel"] == "p_MPa")
    assert got == pytest.approx(amp, rel=0.25)
    # located in the flow balance and proposed as a sine at the line's frequency
    assert rep.location and rep.location[0]["equation"] in ("line", "pump")
    assert rep.proposal is not None
    assert rep.proposal["parameters"]["frequency"] == pytest.approx(f, abs=1.0 / DURATION)


def _ar1(rng, n, dt, tau):
    phi = math.exp(-dt / tau)
    x = lfilter([1.0], [1.0, -phi], rng.normal(0, 1, n + 4000))[4000:]
    return x / np.std(x)


def _two_pole(rng, n, dt, tau1, tau2):
    x = rng.normal(0, 1, n + 8000)
    for tau in (tau1, tau2):
        x = lfilter([1.0], [1.0, -math.exp(-dt / tau)], x)
    x = x[8000:]
    return x / np.std(x)


def _quantised(rng, n, dt):
    """A slowly varying reading with noise of 0.7 quantum, quantised; minus the signal."""
    t = np.arange(n) * dt
    s = 3.0 * np.sin(2 * np.pi * 0.3 * t)
    return np.round((s + rng.normal(0, 0.7, n)) / 1.0) * 1.0 - s


@pytest.mark.parametrize("kind", ["ar1", "two_pole", "quantised"])
@pytest.mark.parametrize("rate", [500.0, 2000.0])
def test_band_tests_keep_their_level_on_coloured_and_quantised_noise(kind, rate):
    """The noise stage's white + AR(1) model whitens an AR(1) exactly, a two-pole or a
    quantised noise only approximately: the line test's local level and the broadband test's
    window-to-window comparison must not take that misfit for a gap.  Family-wise level
    ALPHA per draw; 40 draws: at a true rate of ALPHA, 4 or more firing draws have
    probability 8·10⁻⁴ (binomial), so a test that allows 3 fails a correct stage rarely and a
    stage at 10 % (the two-pole misfit of a plain octave χ²: about 45 % at 2 kHz) nearly
    always."""
    rng = np.random.default_rng({"ar1": 1, "two_pole": 2, "quantised": 3}[kind] + int(rate))
    n, dt = int(4.0 * rate), 1.0 / rate
    fired = 0
    for _ in range(40):
        if kind == "ar1":
            x = 0.84 * _ar1(rng, n, dt, rng.uniform(0.005, 0.03)) + 0.55 * rng.normal(0, 1, n)
        elif kind == "two_pole":
            x = 0.84 * _two_pole(rng, n, dt, rng.uniform(0.003, 0.01), rng.uniform(0.02, 0.06))
            x += 0.55 * rng.normal(0, 1, n)
        else:
            x = _quantised(rng, n, dt)
        nm = estimate_noise({"a": x, "b": rng.normal(0, 1, n)}, smooth_order(n, 4.0), dt)
        fired += band_test({"a": x, "b": rng.normal(0, 1, n)}, nm, ALPHA).flag
    assert fired <= 3


def test_line_test_finds_a_line_of_a_few_tenths_of_sigma_and_its_amplitude():
    rng = np.random.default_rng(5)
    rate, T = 500.0, 4.0
    t = np.arange(int(rate * T)) / rate
    nm = ChannelNoise(white=1.0, ar=0.0, phi=0.0, dt=1 / rate)
    found = line_test(rng.normal(0, 1, t.size) + 0.25 * np.sin(2 * np.pi * 37.3 * t + 1.0), nm,
                      ALPHA)  # fmt: skip
    assert len(found) == 1
    assert found[0]["f_Hz"] == pytest.approx(37.3, abs=0.5 / T)
    assert found[0]["amplitude"] == pytest.approx(0.25, rel=0.25)


def test_short_coarse_record_says_what_it_could_not_check():
    nm = estimate_noise({"a": np.random.default_rng(0).normal(0, 1, 60)}, 8, 0.05)
    band = band_test({"a": np.random.default_rng(1).normal(0, 1, 60)}, nm, ALPHA)
    assert not band.lines and band.unchecked
    assert "not checked" in band.unchecked[0]


def test_near_names_shaft_piston_supply_and_modes():
    p = ifmdh_tf.presets.paper()
    rec = synthetic.record(p, _inputs(), channels=["n_p_rpm"], seed=0)
    freqs, source = physical_frequencies(p, rec)
    f_p = float(np.mean(rec["n_p_rpm"])) / 60.0
    names = dict(freqs)
    assert names["pump shaft 1×"] == pytest.approx(f_p)
    assert names[f"pump piston (z_p={p.pump.z_p}) 1×"] == pytest.approx(p.pump.z_p * f_p)
    assert names["supply 2×"] == pytest.approx(50.0)
    assert source.startswith("measured n_p_rpm")
    modes = [k for k in names if k.startswith("mode")]
    assert modes and all("ζ=" in k for k in modes)
    assert nearest(1.01 * f_p, freqs, 0.25).startswith("pump shaft 1×")
    assert nearest(2.0 * 50.0 + 7.0, freqs, 0.25) is None


@pytest.mark.slow
def test_sensor_delay_on_misset_parameters_is_found_without_companions():
    """A 15 ms delay (1.5 samples at 100 Hz) on top of three mis-set, declared parameters:
    its zero-delay sensitivity −ẏ describes it poorly at the protocol's steps, so it used to
    rank below air compliance and the sensor faults and was never refitted (the record came
    out unexplained with spurious effects).  Scored by its secant signature, it is named
    alone, and the declared parameters come back."""
    p = ifmdh_tf.presets.paper()
    recal = ["motor.R_r", "hydraulic_motor.C_pm", "load.B_T"]
    changes = {"motor.R_r": 0.06, "hydraulic_motor.C_pm": -0.12, "load.B_T": 0.15}
    truth = synthetic.misset(p, changes).with_effect("sensor_delay", delay=0.015)
    inp = synthetic.protocol(4, duration=4.0, sample_rate=100.0)
    rep = ifmdh_tf.diagnose(synthetic.record(truth, inp, seed=21), p, recalibrate=recal)
    assert rep.verdict == "effects" and rep.explained
    assert [e["effect"] for e in rep.effects] == ["sensor_delay"]
    assert rep.parameters["delay"] == pytest.approx(0.015, rel=0.1)
    flat = truth.to_dict()
    for k in recal:
        assert rep.recalibrated[k] == pytest.approx(flat[k], rel=0.3 * abs(changes[k]))
    assert rep.lines == []


def test_sensor_delay_score_matches_its_refit():
    """The score statistic of a 20 ms delay (two samples at 100 Hz) approximates the χ² its
    refit removes, and its estimate the delay.  The zero-delay sensitivity −ẏ, sampled at a
    protocol's one-sample steps, scored it 0 with a negative estimate (one-sided test), so
    the delay was never refitted; its secant signature is the delay's own."""
    from ifmdh_tf.diagnosis.refit import chi2_of, refit
    from ifmdh_tf.diagnosis.stories import score_stories, signatures

    p = ifmdh_tf.presets.paper()
    T = 4.0
    inp = synthetic.protocol(4, duration=T, sample_rate=100.0)
    rec = synthetic.record(p.with_effect("sensor_delay", delay=0.02), inp, seed=21)
    sim = ifmdh_tf.simulate(p, inp)
    resid = {c: rec[c].to_numpy() - sim[c].to_numpy() for c in synthetic.DEFAULT_CHANNELS}
    noise = estimate_noise(resid, smooth_order(len(rec), T), 0.01)
    sig = signatures(p, rec, noise, candidates=("sensor_delay",), duration=T, sens_rtol=1e-5)
    entry = score_stories(sig, resid, noise, alpha=ALPHA).ranking[0]
    key = "effects.sensor_delay.delay"
    st = refit("sensor_delay", rec, p, (key,), noise, chi2_before=chi2_of(noise, resid),
               init={key: 0.01}, bounds={key: (0.0, 1.0)}, rtol=1e-6, sens_rtol=1e-5,
               max_nfev=15)  # fmt: skip
    removed = chi2_of(noise, resid) - st.chi2
    assert st.fit.values[key] == pytest.approx(0.02, rel=0.05)
    assert entry["statistic"] == pytest.approx(removed, rel=0.3)
    assert entry["parameters"]["delay"] == pytest.approx(0.02, rel=0.3)


def _rung_delay_record():
    """A 19.5 ms sensor delay, three channels at 1 kHz, coloured noise (the accuracy
    benchmark's record three+coloured+delay, seed 150000): T_sh_Nm rings the load coupling's
    lightly damped 26.8 Hz mode at the protocol's steps."""
    truth = ifmdh_tf.presets.paper().with_effect("sensor_delay", delay=0.01948486571767273)
    inp = synthetic.protocol(340564445, duration=6.0, sample_rate=1000.0)
    rec = synthetic.record(truth, inp, seed=965121702, noise_tau=0.00751779412539879,
                           noise_share=0.7, channels=["n_m_rpm", "p_MPa", "T_sh_Nm"])  # fmt: skip
    return rec, 0.01948486571767273


def test_delay_start_is_the_profile_minimum_beside_a_lightly_damped_mode():
    """The χ² in the delay has minima about a period of the 26.8 Hz mode apart (T_sh_Nm:
    19.5 ms and 55.5 ms); started from the score test's estimate the refit came back at
    47.4 ms, unexplained.  The profile's best delay is the true one, on white and on the
    fitted coloured noise model alike."""
    from ifmdh_tf.diagnosis.refit import DELAY_PROFILE, delay_profile

    rec, true_delay = _rung_delay_record()
    p = ifmdh_tf.presets.paper()
    sim = ifmdh_tf.simulate(p, rec)
    resid = {c: rec[c].to_numpy() - sim[c].to_numpy() for c in ("n_m_rpm", "p_MPa", "T_sh_Nm")}
    T = float(rec["time_s"].iloc[-1])
    coloured = estimate_noise(resid, smooth_order(len(rec), T), 1e-3)
    white = type(coloured)(channels={c: ChannelNoise(white=m.sigma, ar=0.0, phi=0.0, dt=1e-3)
                                     for c, m in coloured.channels.items()},
                           smooth_order=coloured.smooth_order)  # fmt: skip
    for noise in (white, coloured):
        d = delay_profile(rec, p, noise, 1e-6, bounds=(0.0, T / 4))
        assert d == pytest.approx(true_delay, abs=DELAY_PROFILE[0])
    # the grid stays inside the bounds it is given
    assert delay_profile(rec, p, white, 1e-6, bounds=(0.03, 0.06)) >= 0.03


@pytest.mark.slow
def test_sensor_delay_beside_a_rung_mode_is_found_with_few_channels():
    rec, true_delay = _rung_delay_record()
    rep = ifmdh_tf.diagnose(rec, ifmdh_tf.presets.paper())
    assert rep.verdict == "effects" and rep.explained, rep.notes
    assert [e["effect"] for e in rep.effects] == ["sensor_delay"]
    assert rep.parameters["delay"] == pytest.approx(true_delay, rel=0.05)
