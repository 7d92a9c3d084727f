"""Closed-loop behaviour: anti-windup at the ramp limit, the sensor model the loop acts on,
start from standstill, sampled control and gain scheduling — each checked against the
python-control twin or a closed form, and in combination."""

import math
import warnings

import numpy as np
import pandas as pd
import pytest

import ifmdh_tf
from ifmdh_tf.closed_loop import loop
from ifmdh_tf.closed_loop.controller import Controller
from ifmdh_tf.errors import ParameterError

RPM = 30 / math.pi
KP, KI = 0.003, 0.08


def _ramped(paper, ramp=5.0):
    return paper.replace({"inverter.f_min": 0.0, "inverter.f_max": 70.0, "inverter.ramp": ramp})


# --- anti-windup at the ramp limit ------------------------------------------------------------
def _step_down(p, ctrl, t_end=12.0):
    t = np.linspace(0.0, t_end, 2401)
    n = np.where(t < 1.0, 700.0, 490.0)
    out = ifmdh_tf.simulate(p, pd.DataFrame({"time_s": t, "n_T_ref_rpm": n, "T_l_Nm": 100.0}),
                            controller=ctrl)  # fmt: skip
    return out, t


@pytest.mark.parametrize("aw", ["clamp", "back_calculation"])
def test_anti_windup_at_the_ramp_limit(paper, aw):
    p = _ramped(paper)
    ctrl = Controller(K_p=KP, K_i=KI, anti_windup=aw, T_t=0.1 if aw != "clamp" else None)
    out, t = _step_down(p, ctrl)
    f = out["f_s_Hz"].to_numpy()
    rates = np.diff(f) / np.diff(t)
    assert rates.min() == pytest.approx(-5.0, rel=1e-3)  # the ramp limit was hit
    undershoot = 490.0 - out["n_T_rpm"][t > 1.0].min()
    assert undershoot <= 0.05 * 210.0  # measured: clamp 8.7 rpm, back-calculation 0.0 rpm
    assert abs(out["n_T_rpm"].iloc[-1] - 490.0) < 0.5  # and it settles
    # without anti-windup the integrator winds down while the ramp lags (95 rpm below)
    none, _ = _step_down(p, Controller(K_p=KP, K_i=KI, anti_windup="none"))
    assert 490.0 - none["n_T_rpm"][t > 1.0].min() > 4 * max(undershoot, 10.0)


# --- one sensor model -------------------------------------------------------------------------
def _load_step_record(t, n=700.0):
    return pd.DataFrame({"time_s": t, "n_T_ref_rpm": n, "T_l_Nm": np.where(t < 0.1, 50.0, 100.0)})


def test_controller_acts_on_the_reading_fast_path_and_twin(paper):
    """A sensor gain on n_T: both realisations hold the *reading* at the set point, the true
    speed at n_ref/(1 + gain), and agree with each other."""
    import control as ct

    p = paper.replace({"effects.sensor_gain.n_T_rpm.gain": 0.05,
                       "effects.sensor_offset.n_T_rpm.offset": 3.0})  # fmt: skip
    ctrl = Controller(K_p=KP, K_i=KI)
    t = np.linspace(0.0, 0.3, 61)
    rec = _load_step_record(t)
    res = loop.run_loop(p, rec, controller=ctrl, rtol=1e-9)
    out = res.to_dataframe()
    true0 = (700.0 - 3.0) / 1.05
    assert res.x[4, 0] * RPM == pytest.approx(true0, rel=1e-9)  # starts where it reads 700
    assert out["n_T_rpm"].iloc[0] == pytest.approx(700.0, rel=1e-9)
    # the PI's output is K_p·(n_ref − reading) + x_i: it saw the reading
    np.testing.assert_allclose(out["f_s_Hz"], KP * (700.0 - out["n_T_rpm"]) + res.x_c[0],
                               rtol=1e-12)  # fmt: skip
    cl = loop.closed_loop_system(p, ctrl)
    x0 = loop.start_state(p, ctrl, 700.0, 50.0)
    np.testing.assert_allclose(x0, np.concatenate([res.x[:, 0], res.x_c[:, 0]]), rtol=1e-9)
    r = ct.input_output_response(cl, t, np.array([np.full_like(t, 700.0), rec["T_l_Nm"]]), x0,
                                 solve_ivp_kwargs=dict(method="LSODA", rtol=1e-9, atol=1e-9))  # fmt: skip
    i_T, i_f = cl.output_labels.index("omega_T"), cl.output_labels.index("f_s")
    np.testing.assert_allclose(out["n_T_rpm"], r.outputs[i_T] * RPM, rtol=1e-5)
    np.testing.assert_allclose(out["f_s_Hz"], r.outputs[i_f], rtol=1e-5)
    assert np.ptp(out["n_T_rpm"]) > 20.0  # a real transient


def test_quantised_reading_in_records_and_in_the_controller(paper):
    q = 2.0
    p = paper.replace({"sensors.quantum.n_T_rpm": q, "sensors.quantum.p_MPa": 0.05})
    ctrl = Controller(K_p=KP, K_i=KI, anti_windup="none")
    t = np.linspace(0.0, 0.5, 201)
    res = loop.run_loop(p, _load_step_record(t), controller=ctrl)
    out = res.to_dataframe()
    for ch, step in (("n_T_rpm", q), ("p_MPa", 0.05)):
        v = out[ch].to_numpy() / step
        np.testing.assert_allclose(v, np.round(v), atol=1e-9)  # multiples of the quantum
    true = res.x[4] * RPM
    assert np.max(np.abs(out["n_T_rpm"] - true)) <= q / 2 + 1e-9
    assert np.any(np.abs(out["n_T_rpm"] - true) > 0.2)  # and they do differ
    # the controller saw the quantised reading, not the exact speed
    np.testing.assert_allclose(out["f_s_Hz"], KP * (700.0 - out["n_T_rpm"]) + res.x_c[0],
                               rtol=1e-12)  # fmt: skip


def test_sensor_faults_do_not_fool_the_envelope(paper):
    """The envelope checks the true states; a pressure *reading* beyond the transducer's
    range is its own warning."""
    from ifmdh_tf.errors import IfmdhWarning

    t = np.linspace(0.0, 0.3, 31)
    low = pd.DataFrame({"time_s": t, "f_s_Hz": 30.0, "T_l_Nm": 10.0})
    true_p = ifmdh_tf.simulate(paper, low)["p_MPa"]
    assert 0.5 < true_p.min() < 3.0
    shifted = paper.replace({"effects.sensor_offset.p_MPa.offset": -(true_p.max() + 0.5)})
    with warnings.catch_warnings():
        warnings.simplefilter("error", IfmdhWarning)  # no cavitation warning
        out = ifmdh_tf.simulate(shifted, low)
    assert out["p_MPa"].max() < 0  # though the reading is negative
    # a reading beyond the transducer's range, the true pressure within every limit
    high = paper.replace({"effects.sensor_offset.p_MPa.offset": 60.0})
    with pytest.warns(IfmdhWarning) as rec:
        out = ifmdh_tf.simulate(high, low)
    kinds = [str(w.message) for w in rec]
    assert len(kinds) == 1 and "limits.P_sensor_max" in kinds[0]
    # a real excursion beyond P_max is not hidden by an offset that reads low
    heavy = pd.DataFrame({"time_s": t, "f_s_Hz": 60.0, "T_l_Nm": 320.0})
    masked = paper.replace({"effects.sensor_offset.p_MPa.offset": -30.0})
    with pytest.warns(IfmdhWarning, match="limits.P_max"):
        out = ifmdh_tf.simulate(masked, heavy)
    assert out["p_MPa"].max() < paper.limits.P_max * 1e-6


def test_sensor_delay_is_refused_under_a_continuous_controller(paper):
    p = paper.with_effect("sensor_delay", delay=0.01)
    t = np.linspace(0.0, 0.1, 11)
    with pytest.raises(ParameterError, match="sensor_delay") as err:
        ifmdh_tf.simulate(p, _load_step_record(t), controller=Controller(K_p=KP, K_i=KI))
    assert "\n" not in str(err.value)


def test_sensor_delay_with_inverter_ramp_open_loop(paper):
    """Open loop through a ramp-limited inverter: the readings are the undelayed run's,
    delay later; the states (and the fed f_s) are not delayed."""
    p = _ramped(paper, ramp=20.0)
    t = np.linspace(0.0, 1.0, 1001)
    rec = pd.DataFrame({"time_s": t, "f_s_Hz": np.where(t < 0.2, 25.0, 32.0), "T_l_Nm": 80.0})
    plain = ifmdh_tf.simulate(p, rec, rtol=1e-9)
    late = ifmdh_tf.simulate(p.with_effect("sensor_delay", delay=0.02), rec, rtol=1e-9)
    np.testing.assert_allclose(late["f_s_Hz"], plain["f_s_Hz"], atol=1e-9)
    k = 20  # samples of 1 ms
    np.testing.assert_allclose(late["n_T_rpm"][k:], plain["n_T_rpm"][:-k], rtol=1e-6)
    np.testing.assert_allclose(late["n_T_rpm"][:k], plain["n_T_rpm"][0], rtol=1e-6)


# --- standstill -------------------------------------------------------------------------------
def test_open_loop_record_held_at_standstill(paper):
    t = np.linspace(0.0, 1.0, 101)
    out = ifmdh_tf.simulate(paper, pd.DataFrame({"time_s": t, "f_s_Hz": 0.0, "T_l_Nm": 0.0}))
    assert np.all(out[["n_e_rpm", "n_T_rpm", "p_MPa", "T_e_Nm"]].to_numpy() == 0.0)
    # held, then started: the motor turns
    f = np.where(t < 0.5, 0.0, 40.0 * (t - 0.5))
    out = ifmdh_tf.simulate(paper, pd.DataFrame({"time_s": t, "f_s_Hz": f, "T_l_Nm": 0.0}))
    assert np.all(out["n_e_rpm"][t < 0.5] == 0.0) and out["n_e_rpm"].iloc[-1] > 100.0


def _from_rest(p, ctrl, t, n_end=700.0, T_end=60.0):
    n = np.clip(n_end * (t - 0.2) / 2.0, 0.0, n_end)  # set point ramp after 0.2 s at rest
    T = np.clip(T_end * (t - 1.0) / 1.0, 0.0, T_end)  # load once it turns
    return ifmdh_tf.simulate(p, pd.DataFrame({"time_s": t, "n_T_ref_rpm": n, "T_l_Nm": T}),
                             controller=ctrl)  # fmt: skip


@pytest.mark.parametrize("limits", [False, True])
def test_closed_loop_starts_at_standstill(paper, limits):
    p = _ramped(paper, ramp=20.0) if limits else paper
    t = np.linspace(0.0, 8.0, 801)
    out = _from_rest(p, Controller(K_p=KP, K_i=KI), t)
    assert out["f_s_Hz"].iloc[0] == 0.0 and out["n_T_rpm"].iloc[0] == 0.0
    assert np.all(out["n_T_rpm"][t <= 0.2] == 0.0)  # at rest until the set point moves
    assert abs(out["n_T_rpm"].iloc[-1] - 700.0) < 1.0  # then it follows and holds it
    if limits:
        rates = np.diff(out["f_s_Hz"]) / np.diff(t)
        assert rates.max() <= 20.0 * (1 + 1e-6)


# --- sampled control --------------------------------------------------------------------------
def test_sampled_loop_matches_a_direct_python_control_simulation(paper):
    """Sensor gain, resolution, measurement filter, ramp limit and back-calculation under a
    sampled PI: the fast path against python-control's discrete PI and continuous plant,
    stepped sample by sample."""
    from ifmdh_tf.closed_loop import sampled

    p = _ramped(paper, ramp=30.0).replace({"effects.sensor_gain.n_T_rpm.gain": 0.04,
                                           "sensors.quantum.n_T_rpm": 1.0})  # fmt: skip
    Ts = 0.01
    t = np.arange(0.0, 0.3 + 1e-9, Ts)
    T = np.where(t < 0.05, 50.0, 100.0)
    ctrl = Controller(K_p=KP, K_i=KI, sample_time=Ts, filter_tau=0.02,
                      anti_windup="back_calculation", T_t=0.2)  # fmt: skip
    res = loop.run_loop(p, pd.DataFrame({"time_s": t, "n_T_ref_rpm": 700.0, "T_l_Nm": T}),
                        controller=ctrl, rtol=1e-9)  # fmt: skip
    out = res.to_dataframe()
    r = sampled.sampled_response(p, ctrl, t, np.full_like(t, 700.0), T,
                                 loop.start_state(p, ctrl, 700.0, 50.0))  # fmt: skip
    assert np.max(np.abs(out["n_T_rpm"] - r["n_T_rpm"])) <= 1e-9  # the same quantised reading
    np.testing.assert_allclose(out["f_s_Hz"], r["f_s_Hz"], rtol=1e-6)
    np.testing.assert_allclose(res.command, r["f_cmd_Hz"], rtol=1e-6)
    assert np.ptp(out["n_T_rpm"]) > 100.0
    assert out["n_T_rpm"].iloc[0] == 700.0  # it reads the set point at the start


def test_sampled_command_is_held_and_converges_to_the_continuous_loop(paper):
    t = np.linspace(0.0, 1.0, 1001)
    rec = _load_step_record(t)
    cont = ifmdh_tf.simulate(paper, rec, controller=Controller(K_p=KP, K_i=KI))
    runs = {}
    for Ts in (0.001, 0.02):
        ctrl = Controller(K_p=KP, K_i=KI, sample_time=Ts)
        out = ifmdh_tf.simulate(paper, rec, controller=ctrl)
        f = out["f_s_Hz"].to_numpy()
        k = np.floor(t / Ts + 1e-9).astype(int)
        for j in np.unique(k)[:20]:  # constant within each sample period
            assert np.ptp(f[k == j]) == 0.0
        runs[Ts] = float(np.max(np.abs(out["n_T_rpm"] - cont["n_T_rpm"])))
    # measured: 1 ms 0.72 rpm, 20 ms 12.3 rpm from the continuous loop (a 307 rpm transient)
    assert runs[0.001] < 1.5 and runs[0.02] > 5 * runs[0.001]


@pytest.mark.parametrize("ramp", [0.0, 20.0])
def test_sampled_controller_reads_the_delayed_sensor(paper, ramp):
    """Under a sampled PI the delay is simulated: at each sample the command is the PI of
    the reading of delay earlier (the record's delayed reading at that instant)."""
    p = _ramped(paper, ramp) if ramp else paper
    p = p.with_effect("sensor_delay", delay=0.015)
    Ts = 0.01
    t = np.linspace(0.0, 0.6, 601)
    ctrl = Controller(K_p=KP, K_i=KI, sample_time=Ts, anti_windup="none")
    res = loop.run_loop(p, _load_step_record(t), controller=ctrl)
    out = res.to_dataframe()
    at = np.isclose(np.mod(t + 1e-9, Ts), 0.0, atol=1e-6)
    e = 700.0 - out["n_T_rpm"].to_numpy()[at]
    np.testing.assert_allclose(res.command[at], KP * e + res.x_c[0][at], rtol=1e-10)
    undelayed = loop.run_loop(p.replace({"effects.sensor_delay": None}), _load_step_record(t),
                              controller=ctrl)  # fmt: skip
    assert np.max(np.abs(res.x[4] - undelayed.x[4])) * RPM > 1.0  # the delay acts
    if ramp:
        assert np.max(np.diff(out["f_s_Hz"]) / np.diff(t)) <= ramp * (1 + 1e-6)


def test_sample_time_and_filter_validation(tmp_path):
    from ifmdh_tf.cli import main

    for bad in ({"sample_time": 0.0}, {"sample_time": -1e-3}, {"filter_tau": 0.0},
                {"filter_tau": -0.01}, {"filter_tau": float("nan")}):  # fmt: skip
        with pytest.raises(ParameterError) as err:
            Controller(K_p=KP, K_i=KI, **bad)
        assert "\n" not in str(err.value)
    f = tmp_path / "c.toml"
    f.write_text("[controller]\nK_p = 0.003\nK_i = 0.08\nsample_time = 0.0\n")
    assert main(["simulate", "--params", "paper", "--inputs", str(f), "--out",
                 str(tmp_path / "o.csv"), "--controller", str(f)]) == 2  # fmt: skip


# --- gain scheduling --------------------------------------------------------------------------
_SCHED = [{"n_T_ref": 300.0, "K_p": 0.001, "K_i": 0.03},
          {"n_T_ref": 600.0, "K_p": 0.003, "K_i": 0.08},
          {"n_T_ref": 900.0, "K_p": 0.006, "K_i": 0.15}]  # fmt: skip


def _sp_step(t, n1=500.0, n2=800.0):
    n = np.where(t < 0.1, n1, n2)
    return pd.DataFrame({"time_s": t, "n_T_ref_rpm": n, "T_l_Nm": 60.0})


def test_scheduled_gains_fast_path_and_twin(paper):
    import control as ct

    ctrl = Controller(schedule=_SCHED, anti_windup="none")
    assert ctrl.gains(450.0) == pytest.approx((0.002, 0.055))
    t = np.linspace(0.0, 0.4, 81)
    rec = _sp_step(t)
    res = loop.run_loop(paper, rec, controller=ctrl, rtol=1e-9)
    out = res.to_dataframe()
    n = rec["n_T_ref_rpm"].to_numpy()
    Kp = np.array([ctrl.gains(v)[0] for v in n])
    # the PI's output with the gain of the set point at each instant
    np.testing.assert_allclose(out["f_s_Hz"], Kp * (n - out["n_T_rpm"]) + res.x_c[0], rtol=1e-10)
    cl = loop.closed_loop_system(paper, ctrl)
    x0 = loop.start_state(paper, ctrl, 500.0, 60.0)
    r = ct.input_output_response(cl, t, np.array([n, rec["T_l_Nm"]]), x0,
                                 solve_ivp_kwargs=dict(method="LSODA", rtol=1e-9, atol=1e-9))  # fmt: skip
    i_T = cl.output_labels.index("omega_T")
    np.testing.assert_allclose(out["n_T_rpm"], r.outputs[i_T] * RPM, rtol=1e-5)
    # and the schedule matters: fixed gains of the first point respond differently
    fixed = loop.run_loop(paper, rec, controller=Controller(K_p=0.002, K_i=0.055,
                                                            anti_windup="none"))  # fmt: skip
    assert np.max(np.abs(fixed.x[4] - res.x[4])) * RPM > 5.0


def test_schedule_on_f_s(paper):
    sched = [{"f_s": 20.0, "K_p": 0.002, "K_i": 0.05}, {"f_s": 35.0, "K_p": 0.005, "K_i": 0.12}]
    t = np.linspace(0.0, 0.4, 401)
    with pytest.raises(ParameterError, match="f_s") as err:  # continuous, no ramp: refused
        ifmdh_tf.simulate(paper, _sp_step(t), controller=Controller(schedule=sched))
    assert "\n" not in str(err.value)
    # continuous with a ramp limit: scheduled on the fed f_r, fast path = twin
    import control as ct

    p = _ramped(paper, ramp=40.0)
    ctrl = Controller(schedule=sched)
    res = loop.run_loop(p, _sp_step(t[::5]), controller=ctrl, rtol=1e-9)
    cl = loop.closed_loop_system(p, ctrl)
    x0 = loop.start_state(p, ctrl, 500.0, 60.0)
    r = ct.input_output_response(cl, t[::5], np.array([_sp_step(t[::5])["n_T_ref_rpm"],
                                                       np.full(81, 60.0)]), x0,
                                 solve_ivp_kwargs=dict(method="LSODA", rtol=1e-9, atol=1e-9))  # fmt: skip
    np.testing.assert_allclose(res.x[4], r.states[4], rtol=1e-5)
    # sampled: the gains at the frequency fed at each sample
    Ts = 0.01
    ctrl = Controller(schedule=sched, sample_time=Ts, anti_windup="none")
    res = loop.run_loop(paper, _sp_step(t), controller=ctrl)
    out = res.to_dataframe()
    at = np.flatnonzero(np.isclose(np.mod(t + 1e-9, Ts), 0.0, atol=1e-6))[1:]
    fed = out["f_s_Hz"].to_numpy()[at - 1]  # fed until the sample
    Kp = np.array([ctrl.gains(0.0, f)[0] for f in fed])
    e = out["n_T_ref_rpm"].to_numpy()[at] - out["n_T_rpm"].to_numpy()[at]
    np.testing.assert_allclose(res.command[at], Kp * e + res.x_c[0][at], rtol=1e-10)
    assert np.ptp(Kp) > 1e-4


def test_standstill_start_with_a_schedule(paper):
    ctrl = Controller(schedule=_SCHED)
    t = np.linspace(0.0, 8.0, 801)
    out = _from_rest(_ramped(paper, ramp=20.0), ctrl, t)
    assert out["n_T_rpm"].iloc[0] == 0.0 and abs(out["n_T_rpm"].iloc[-1] - 700.0) < 1.0
    sampled = _from_rest(paper, Controller(schedule=_SCHED, sample_time=0.005), t)
    assert abs(sampled["n_T_rpm"].iloc[-1] - 700.0) < 1.0


@pytest.mark.parametrize(
    "sched, what",
    [
        (_SCHED[:1], "at least two"),
        ([_SCHED[1], _SCHED[0]], "ascend"),
        ([_SCHED[0], {"f_s": 30.0, "K_p": 0.1, "K_i": 0.1}], "same key"),
        ([_SCHED[0], {"n_T_ref": 700.0, "K_p": -0.1, "K_i": 0.1}], ">= 0"),
        ([_SCHED[0], {"n_T_ref": 700.0, "K_p": 0.1}], "missing 'K_i'"),
        ([_SCHED[0], {"n_T_ref": 700.0, "K_p": 0.1, "K_i": 0.1, "K_d": 1.0}], "K_d"),
    ],
)
def test_bad_schedule_is_one_line(tmp_path, sched, what):
    import tomli_w

    from ifmdh_tf.cli import main

    with pytest.raises(ParameterError, match=what) as err:
        Controller(schedule=sched)
    assert "\n" not in str(err.value)
    f = tmp_path / "c.toml"
    f.write_bytes(tomli_w.dumps({"controller": {"schedule": sched}}).encode())
    t = np.linspace(0.0, 0.1, 11)
    _sp_step(t).to_csv(tmp_path / "in.csv", index=False)
    assert main(["simulate", "--params", "paper", "--inputs", str(tmp_path / "in.csv"),
                 "--out", str(tmp_path / "o.csv"), "--controller", str(f)]) == 2  # fmt: skip
