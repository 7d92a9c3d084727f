"""Synthetic bench records: inputs, noise, channels, seeds, bench points (ifmdh_tf.synthetic)."""

import math

import numpy as np
import pytest

import ifmdh_tf
from ifmdh_tf.diagnosis import synthetic
from ifmdh_tf.errors import DataError, ParameterError
from ifmdh_tf.paper import cases


def test_case1_is_the_papers_speed_ramp():
    df = cases.case1_inputs(duration=20.0, sample_rate=100.0, T_l=120.0)
    f = df["f_s_Hz"].to_numpy()
    # synchronous frequencies of 280 and 1000 rpm for a 4-pole motor
    assert f.min() == pytest.approx(280 * 2 / 60)
    assert f.max() == pytest.approx(1000 * 2 / 60)
    assert np.all(df["T_l_Nm"] == 120.0)
    # hold - ramp up - hold - ramp down - hold: f first rises monotonically, then falls
    k = int(np.argmax(f))
    assert np.all(np.diff(f[: k + 1]) >= -1e-12)
    assert f[-1] == pytest.approx(f[0])
    assert len(df) == 2001 and df["time_s"].iloc[-1] == pytest.approx(20.0)


def test_case2_is_the_papers_load_ramp():
    df = cases.case2_inputs(duration=10.0, sample_rate=50.0, f_s=28.0)
    assert float(df["T_l_Nm"].min()) == 50.0 and float(df["T_l_Nm"].max()) == 170.0
    assert np.all(df["f_s_Hz"] == 28.0)


def test_cases_are_the_table4_cases_of_experiments(paper):
    """One definition of Table 4: with experiments' schedule, load, frequency and loaded
    plateau speeds, synthetic's case programmes are experiments' input records."""
    from ifmdh_tf.paper import experiments

    assert cases.case1_inputs(20.0, sample_rate=10.0).equals(
        cases.case1_inputs(20.0, sample_rate=10.0, n_sync_rpm=experiments.CASES[1].n_e_rpm)
    )
    lo, hi = experiments.CASES[2].T_l_Nm
    c2 = cases.case2_inputs(20.0, sample_rate=10.0)
    assert (c2["T_l_Nm"].min(), c2["T_l_Nm"].max()) == (lo, hi)
    shape = [s / sum(experiments.SCHEDULE) for s in experiments.SCHEDULE[:4]]
    c1 = cases.case1_inputs(24.0, sample_rate=100.0, T_l=170.0, shape=shape, params=paper)
    np.testing.assert_allclose(c1.to_numpy(), experiments.case_inputs(1, paper).to_numpy(),
                               rtol=1e-12, atol=1e-9)  # fmt: skip
    # with params the plateaus are steady e-motor speeds under the load, not synchronous
    op = ifmdh_tf.steady_state(paper, c1["f_s_Hz"].to_numpy()[[100, 1200]], 170.0)
    np.testing.assert_allclose(op["n_e_rpm"], [280.0, 1000.0], rtol=1e-9)
    assert c1["f_s_Hz"].iloc[0] > 280.0 * 2 / 60  # the motor slips below synchronous
    c2 = cases.case2_inputs(24.0, sample_rate=100.0, f_s=experiments.CASES[2].f_s_Hz, shape=shape)
    np.testing.assert_allclose(c2.to_numpy(), experiments.case_inputs(2).to_numpy(),
                               rtol=1e-12, atol=1e-9)  # fmt: skip
    with pytest.raises(ParameterError, match="pole_pairs = 3 contradicts"):
        cases.case1_inputs(4.0, sample_rate=10.0, pole_pairs=3, params=paper)
    with pytest.raises(ParameterError, match="shape must be 4 fractions"):
        cases.case2_inputs(4.0, sample_rate=10.0, shape=(0.5, 0.5))
    with pytest.raises(ParameterError, match="knots must be 4 non-decreasing"):
        experiments.ramp_profile([0.0, 1.0], [2.0, 1.0, 3.0, 4.0], 0.0, 1.0)


def test_steps_jump_at_the_requested_time():
    df = synthetic.step_inputs(
        2.0, sample_rate=100.0, f_s=20.0, T_l=40.0, steps=[(0.5, 30.0, None), (1.5, None, 90.0)]
    )
    t = df["time_s"].to_numpy()
    assert np.all(df["f_s_Hz"][t < 0.5] == 20.0) and np.all(df["f_s_Hz"][t >= 0.5] == 30.0)
    assert np.all(df["T_l_Nm"][t < 1.5] == 40.0) and np.all(df["T_l_Nm"][t >= 1.5] == 90.0)


def test_protocol_is_reproducible_and_exercises_the_regimes():
    a = synthetic.protocol(42, duration=20.0, sample_rate=100.0)
    b = synthetic.protocol(42, duration=20.0, sample_rate=100.0)
    c = synthetic.protocol(43, duration=20.0, sample_rate=100.0)
    assert a.equals(b) and not a.equals(c)
    T = a["T_l_Nm"].to_numpy()
    n = a["f_s_Hz"].to_numpy() * 60 / 2
    assert T.min() <= 10.0 and T.max() >= 140.0  # low-pressure section and high load
    assert n.min() <= 450.0 and n.max() >= 850.0  # speed ramp


def test_record_noise_matches_the_declared_sensor_levels(paper):
    inp = cases.case2_inputs(duration=40.0, sample_rate=500.0)
    clean = synthetic.record(paper, inp, noise=None)
    noisy = synthetic.record(paper, inp, noise=1.0, seed=11)
    n = len(clean)
    for c in synthetic.DEFAULT_CHANNELS:
        e = noisy[c] - clean[c]
        # sample std of 20001 normal draws: relative standard error 0.5 %; allow 4 of them
        assert float(np.std(e)) == pytest.approx(synthetic.NOISE[c], rel=4 / math.sqrt(2 * n))
        assert abs(float(np.mean(e))) < 4 * synthetic.NOISE[c] / math.sqrt(n)
    # independent channels
    r = np.corrcoef(noisy["p_MPa"] - clean["p_MPa"], noisy["T_sh_Nm"] - clean["T_sh_Nm"])[0, 1]
    assert abs(r) < 4 / math.sqrt(n)


def test_record_seeds_channels_scale_and_rate(paper):
    inp = cases.case1_inputs(duration=2.0, sample_rate=1000.0)
    a = synthetic.record(paper, inp, seed=3, channels=["p_MPa", "n_T_rpm"], sample_rate=50.0)
    b = synthetic.record(paper, inp, seed=3, channels=["p_MPa", "n_T_rpm"], sample_rate=50.0)
    c = synthetic.record(paper, inp, seed=4, channels=["p_MPa", "n_T_rpm"], sample_rate=50.0)
    assert list(a.columns) == ["time_s", "f_s_Hz", "T_l_Nm", "p_MPa", "n_T_rpm"]
    assert len(a) == 101 and np.allclose(np.diff(a["time_s"]), 0.02)
    assert a.equals(b) and not a.equals(c)
    clean = synthetic.record(paper, inp, noise=None, channels=["p_MPa"], sample_rate=50.0)
    d = synthetic.record(
        paper, inp, seed=3, noise={"p_MPa": 0.5}, channels=["p_MPa"], sample_rate=50.0
    )
    assert float(np.std(d["p_MPa"] - clean["p_MPa"])) > 0.3  # the dict overrides the table
    # noise-free record = the simulation itself
    sim = ifmdh_tf.simulate(paper, clean[["time_s", "f_s_Hz", "T_l_Nm"]], rtol=1e-8)
    assert np.allclose(clean["p_MPa"], sim["p_MPa"], rtol=0, atol=1e-9)


def test_hidden_effect_changes_the_record(paper):
    inp = cases.case2_inputs(duration=4.0, sample_rate=50.0)
    truth = synthetic.hidden("coulomb_friction_pump", T_c=5.0)
    assert truth.effect_names == ("coulomb_friction_pump",)
    a = synthetic.record(paper, inp, noise=None)
    b = synthetic.record(truth, inp, noise=None)
    # the pump's Coulomb torque appears (almost entirely) in the shaft torque
    assert float(np.median(b["T_sh_Nm"] - a["T_sh_Nm"])) == pytest.approx(5.0, rel=0.02)


def test_draw_effect_stays_in_the_declared_ranges():
    rng = np.random.default_rng(0)
    for name, ranges in synthetic.EFFECT_RANGES.items():
        ifmdh_tf.presets.paper().with_effect(name, **synthetic.draw_effect(name, rng, 10.0))
        for _ in range(20):
            v = synthetic.draw_effect(name, rng, 10.0)
            for par, spec in ranges.items():
                if spec[0] == "sigma*":  # per channel, in multiples of its noise
                    assert v["channel"] in synthetic.DEFAULT_CHANNELS
                    lo, hi = (spec[k] * synthetic.NOISE[v["channel"]] for k in (1, 2))
                else:
                    lo, hi = (spec[1] * 10.0, spec[2] * 10.0) if spec[0] == "T*" else spec
                assert lo <= v[par] <= hi
    assert set(synthetic.EFFECT_RANGES) == set(ifmdh_tf.physics.effects.CANDIDATES)


def test_bench_points_follow_eq6_and_eq7(paper):
    """Noise-free bench flow against Eqs. (6)-(7) typed here as an independent oracle."""
    pump = synthetic.bench_points(paper, "pump", noise=None)
    pp = paper.pump
    w = pump["n_p_rpm"].to_numpy() * math.pi / 30
    P = pump["p_MPa"].to_numpy() * 1e6
    G1 = pp.z_p * pp.V_dead * (1 - np.exp((pp.P_0 - P) / pp.E_oil)) / (2 * math.pi)
    q = ((pp.D_p - G1 - pp.C_wp) * w - pp.C_pp * P) * 6e4
    assert np.allclose(pump["q_p_Lmin"], q, rtol=1e-12)
    motor = synthetic.bench_points(paper, "motor", noise=None, repeats=2)
    hm = paper.hydraulic_motor
    w = motor["n_m_rpm"].to_numpy() * math.pi / 30
    P = motor["p_MPa"].to_numpy() * 1e6
    assert len(motor) == 72
    assert np.allclose(motor["q_m_Lmin"], ((hm.D_m + hm.C_wm) * w + hm.C_pm * P) * 6e4,
                       rtol=1e-12)  # fmt: skip


def test_bad_arguments_are_clear_errors(paper):
    inp = cases.case1_inputs(duration=1.0, sample_rate=20.0)
    with pytest.raises(DataError, match="unknown channel 'p_bar'"):
        synthetic.record(paper, inp, channels=["p_bar"])
    with pytest.raises(ParameterError, match="noise"):
        synthetic.record(paper, inp, noise=-1.0)
    with pytest.raises(ParameterError, match="duration"):
        cases.case1_inputs(duration=0.0)
    with pytest.raises(ParameterError, match="component"):
        synthetic.bench_points(paper, "valve")
    with pytest.raises(ParameterError, match="each step"):
        synthetic.step_inputs(1.0, sample_rate=10.0, steps=[(0.5, 20.0)])


# -- one vocabulary: sample_rate, and plateau speeds with one meaning per name ---------------
def test_sample_rate_is_the_name_and_rate_still_works_with_a_warning():
    new = synthetic.protocol(5, duration=2.0, sample_rate=50.0)
    with pytest.warns(DeprecationWarning, match=r"protocol\(rate=...\) is renamed"):
        old = synthetic.protocol(5, duration=2.0, rate=50.0)
    assert old.equals(new) and len(new) == 101
    inp = cases.case2_inputs(2.0, sample_rate=200.0)
    with pytest.warns(DeprecationWarning, match=r"sample_rate="):
        rec = synthetic.record(ifmdh_tf.presets.paper(), inp, noise=None, channels=["p_MPa"],
                               rate=20.0)  # fmt: skip
    assert len(rec) == 41
    with pytest.raises(TypeError, match="rate is the old name of sample_rate"):
        synthetic.step_inputs(1.0, rate=10.0, sample_rate=10.0)
    with pytest.raises(TypeError, match="positional"):
        cases.case1_inputs(2.0, 100.0)  # sample_rate is an option: keyword-only
    with pytest.raises(ParameterError, match="sample_rate must be a positive rate"):
        synthetic.slow_inputs(10.0, sample_rate=-1.0)


def test_case1_plateaus_synchronous_and_loaded_have_two_names(paper):
    # synchronous: f = n * pole_pairs / 60 exactly, whatever the slip
    sync = cases.case1_inputs(4.0, sample_rate=50.0, n_sync_rpm=(300.0, 900.0), T_l=150.0)
    assert (sync["f_s_Hz"].min(), sync["f_s_Hz"].max()) == pytest.approx((10.0, 30.0), rel=1e-12)
    six = cases.case1_inputs(4.0, sample_rate=50.0, n_sync_rpm=(300.0, 900.0), pole_pairs=3)
    assert six["f_s_Hz"].max() == pytest.approx(45.0, rel=1e-12)
    # loaded: the steady e-motor speed under T_l is the target, above synchronous frequency
    loaded = cases.case1_inputs(4.0, sample_rate=50.0, n_e_rpm=(300.0, 900.0), T_l=150.0,
                                    params=paper)  # fmt: skip
    f = loaded["f_s_Hz"].to_numpy()
    op = ifmdh_tf.steady_state(paper, np.array([f.min(), f.max()]), 150.0)
    np.testing.assert_allclose(op["n_e_rpm"], [300.0, 900.0], rtol=1e-9)
    assert f.min() > 10.0 and f.max() > 30.0
    with pytest.raises(ParameterError, match="n_e_rpm .* needs params"):
        cases.case1_inputs(4.0, sample_rate=50.0, n_e_rpm=(300.0, 900.0))
    with pytest.raises(ParameterError, match="n_sync_rpm is a synchronous speed"):
        cases.case1_inputs(4.0, sample_rate=50.0, n_sync_rpm=(300.0, 900.0), params=paper)
    with pytest.raises(ParameterError, match="not both"):
        cases.case1_inputs(4.0, sample_rate=50.0, n_sync_rpm=(1, 2), n_e_rpm=(1, 2))
    # the deprecated n_low/n_high keep their old, params-dependent meaning, with a warning
    with pytest.warns(DeprecationWarning, match="give n_sync_rpm"):
        old_sync = cases.case1_inputs(4.0, sample_rate=50.0, n_low=300.0, n_high=900.0,
                                          T_l=150.0)  # fmt: skip
    assert old_sync.equals(sync)
    with pytest.warns(DeprecationWarning, match="give n_e_rpm"):
        old_loaded = cases.case1_inputs(4.0, sample_rate=50.0, n_low=300.0, n_high=900.0,
                                            T_l=150.0, params=paper)  # fmt: skip
    assert old_loaded.equals(loaded)
