"""Simulation: against an independent RHS, against other solvers, invariants and errors."""

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import solve_ivp

import ifmdh_tf
from ifmdh_tf.errors import DataError, ParameterError, SimulationError
from ifmdh_tf.simulation.fast_path import InputSignal, run

import oracle
from conftest import EFFECT_EXAMPLES


def _record(T_end=4.0, n=801, f=(20.0, 30.0), T=(60.0, 140.0)):
    t = np.linspace(0.0, T_end, n)
    return pd.DataFrame({
        "time_s": t,
        "f_s_Hz": np.interp(t, [0, 0.5, 2.5, T_end], [f[0], f[0], f[1], f[1]]),
        "T_l_Nm": np.interp(t, [0, 1.5, 3.0, T_end], [T[0], T[0], T[1], T[1]]),
    })  # fmt: skip


def _oracle_run(p, rec, rtol=1e-10):
    t = rec["time_s"].to_numpy()
    sig = InputSignal(t - t[0], rec["f_s_Hz"].to_numpy(), rec["T_l_Nm"].to_numpy())
    op = ifmdh_tf.steady_state(p, float(rec["f_s_Hz"][0]), float(rec["T_l_Nm"][0]))
    sol = solve_ivp(lambda tt, x: oracle.rhs(p, tt, x, sig(tt)), (0, t[-1] - t[0]), op.x,
                    method="Radau", t_eval=t - t[0], rtol=rtol, atol=rtol * np.maximum(np.abs(op.x), 1e-2))  # fmt: skip
    assert sol.success
    return sol.y


@pytest.mark.parametrize(
    "effect", [None, "coulomb_friction_motor", "rotor_heating", "line_pressure_drop"]
)
def test_against_the_independent_rhs(paper, effect):
    p = paper if effect is None else paper.with_effect(effect, **EFFECT_EXAMPLES[effect])
    rec = _record()
    ref = _oracle_run(p, rec)
    res = run(p, rec, rtol=1e-9)
    scale = np.abs(ref).max(axis=1)
    assert np.max(np.abs(res.x - ref).max(axis=1) / scale) < 1e-5  # two solvers at rtol 1e-9..1e-10


def test_default_tolerance_is_accurate_to_a_fraction_of_an_rpm(paper):
    rec = _record()
    tight = run(paper, rec, rtol=1e-11).channels()
    default = run(paper, rec).channels()
    assert np.max(np.abs(default["n_T_rpm"] - tight["n_T_rpm"])) < 0.1
    assert np.max(np.abs(default["p_MPa"] - tight["p_MPa"])) < 1e-3


@pytest.mark.parametrize("method", ["BDF", "Radau", "LSODA-ivp"])
def test_solve_ivp_methods_agree(paper, method):
    rec = _record(T_end=2.0, n=401)
    a = run(paper, rec, rtol=1e-9).channels()
    b = run(paper, rec, rtol=1e-9, method=method).channels()
    assert np.max(np.abs(a["n_T_rpm"] - b["n_T_rpm"])) < 0.01


def test_constant_inputs_stay_at_the_steady_state(paper):
    t = np.linspace(0, 5, 501)
    rec = pd.DataFrame({"time_s": t, "f_s_Hz": 27.74, "T_l_Nm": 200.0})
    out = ifmdh_tf.simulate(paper, rec)
    op = ifmdh_tf.steady_state(paper, 27.74, 200.0)
    for ch in ("n_T_rpm", "p_MPa", "T_sh_Nm"):
        assert np.max(np.abs(out[ch] - op[ch])) < 1e-6 * (abs(op[ch]) + 1)


def test_settles_at_the_steady_state_of_the_final_inputs(paper):
    rec = _record(T_end=12.0, n=1201, f=(15.0, 40.0), T=(30.0, 180.0))
    out = ifmdh_tf.simulate(paper, rec)
    op = ifmdh_tf.steady_state(paper, 40.0, 180.0)
    for ch in ("n_e_rpm", "n_T_rpm", "p_MPa", "q_m_Lmin"):
        assert out[ch].iloc[-1] == pytest.approx(op[ch], rel=2e-4)


def test_sensor_delay_shifts_every_channel(paper):
    rec = _record(n=4001)
    d = 0.05
    plain = ifmdh_tf.simulate(paper, rec, rtol=1e-9)
    late = ifmdh_tf.simulate(paper.with_effect("sensor_delay", delay=d), rec, rtol=1e-9)
    t = rec["time_s"].to_numpy()
    for ch in ("n_T_rpm", "p_MPa", "T_e_Nm"):
        want = np.interp(t - d, t, plain[ch].to_numpy(), left=plain[ch].iloc[0])
        assert np.max(np.abs(late[ch] - want)) < 1e-3 * (np.ptp(plain[ch]) + 1e-9)


def test_time_counts_from_the_first_sample(paper):
    p = paper.with_effect("rotor_heating", gain=0.4, tau=2.0)
    rec = _record()
    shifted = rec.assign(time_s=rec["time_s"] + 1000.0)
    a = ifmdh_tf.simulate(p, rec)
    b = ifmdh_tf.simulate(p, shifted)
    np.testing.assert_allclose(a["n_T_rpm"], b["n_T_rpm"], rtol=1e-7)
    assert list(b["time_s"]) == list(shifted["time_s"])


def test_output_format_and_csv_roundtrip(paper, tmp_path):
    out = ifmdh_tf.simulate(paper, _record(n=101))
    assert list(out.columns) == [
        "time_s",
        "f_s_Hz",
        "T_l_Nm",
        *ifmdh_tf.simulation.data.OUTPUT_COLUMNS,
    ]
    path = ifmdh_tf.simulation.data.write_csv(out, tmp_path / "sim.csv")
    back = ifmdh_tf.simulation.data.read_csv(path, need_inputs=True)
    np.testing.assert_allclose(back.to_numpy(), out.to_numpy(), rtol=1e-9)


def test_bad_inputs(paper):
    rec = _record(n=11)
    with pytest.raises(DataError, match="strictly increasing"):
        ifmdh_tf.simulate(paper, rec.iloc[[0, 2, 1, 3]])
    with pytest.raises(DataError, match=r"f_s_Hz', data row 1: .*-1.0 must be >= 0"):
        ifmdh_tf.simulate(paper, rec.assign(f_s_Hz=-1.0))
    with pytest.raises(ifmdh_tf.OperatingPointError, match="starts at f_s = 0 Hz with T_l = 60"):
        ifmdh_tf.simulate(paper, rec.assign(f_s_Hz=0.0, T_l_Nm=60.0))
    with pytest.raises(DataError, match="missing input column 'T_l_Nm'"):
        ifmdh_tf.simulate(paper, rec.drop(columns="T_l_Nm"))
    with pytest.raises(ParameterError, match="x0"):
        ifmdh_tf.simulate(paper, rec, x0=[1.0, 2.0])


def test_first_sample_without_steady_state(paper):
    rec = _record(n=11, T=(3000.0, 3000.0))
    with pytest.raises(ifmdh_tf.OperatingPointError, match="breakdown"):
        ifmdh_tf.simulate(paper, rec)


def test_solver_failure_names_time_and_state(paper):
    rec = _record(n=11)
    x0 = ifmdh_tf.steady_state(paper, 20.0, 60.0).x.copy()
    x0[6] = -1e13  # exp overflow in the compression loss: the RHS is not finite
    with pytest.raises(SimulationError, match=r"t = .* s .*state: omega_e=") as ei:
        ifmdh_tf.simulate(paper, rec, x0=x0)
    assert ei.value.state is not None and "P" in ei.value.state


def test_input_signal_drops_collinear_samples():
    t = np.linspace(0, 10, 25601)
    sig = InputSignal(t, np.interp(t, [0, 2, 8, 10], [5, 5, 30, 30]), np.full_like(t, 50.0))
    assert sig.n <= 6
    for tt in (0.0, 1.0, 2.0, 5.0, 8.0, 9.99, 10.0, 11.0):
        assert sig(tt)[0] == pytest.approx(np.interp(tt, [0, 2, 8, 10], [5, 5, 30, 30]))


def test_result_object(paper):
    res = run(paper, _record(n=101))
    assert "SimulationResult" in repr(res)
    fig = res.plot()
    assert len(fig.axes) == 4
    assert res.stats["nfev"] > 0


def test_cli_simulate_with_sensor_offsets_on_two_channels(tmp_path, capsys, paper):
    """A params file with ``[[effects.sensor_offset]]`` for two channels: only those channels
    move, each by its offset in its own unit; the states are untouched."""
    from ifmdh_tf import cli
    from ifmdh_tf.parameters.files import save_params
    from ifmdh_tf.simulation import data

    base = save_params(paper, tmp_path / "base.toml").read_text()
    sensors = tmp_path / "sensors.toml"
    sensors.write_text(
        base + '\n[[effects.sensor_offset]]\nchannel = "p_MPa"\noffset = 0.15\n'
        '\n[[effects.sensor_offset]]\nchannel = "n_T_rpm"\noffset = -3.0\n'
    )
    t = np.linspace(0, 2, 101)
    inp = tmp_path / "in.csv"
    data.write_csv(pd.DataFrame({"time_s": t, "f_s_Hz": 25 + 5 * t, "T_l_Nm": 70.0}), inp)
    outs = {}
    for name, params in (("plain", "paper"), ("offset", str(sensors))):
        outs[name] = tmp_path / f"{name}.csv"
        rc = cli.main(["simulate", "--params", params, "--inputs", str(inp), "--out",
                       str(outs[name])])  # fmt: skip
        assert rc == 0, capsys.readouterr().err
    a, b = (data.read_csv(outs[k]) for k in ("plain", "offset"))
    for c in data.OUTPUT_COLUMNS:
        shift = {"p_MPa": 0.15, "n_T_rpm": -3.0}.get(c, 0.0)
        np.testing.assert_allclose(b[c] - a[c], shift, atol=1e-9 * (1 + np.abs(a[c]).max()))


def test_start_from_standstill_reaches_the_steady_state(paper):
    """A record from 0 Hz and 0 N·m starts at standstill (all states zero, an equilibrium of
    the regularised motor law) and ends at the steady state of its last sample."""
    t = np.linspace(0.0, 6.0, 601)
    f = np.interp(t, [0.0, 0.5, 2.5, 6.0], [0.0, 0.0, 20.0, 20.0])
    T = np.interp(t, [0.0, 3.0, 3.5, 6.0], [0.0, 0.0, 80.0, 80.0])
    out = ifmdh_tf.simulate(paper, pd.DataFrame({"time_s": t, "f_s_Hz": f, "T_l_Nm": T}))
    assert np.all(out.iloc[0][["n_e_rpm", "n_T_rpm", "p_MPa"]].to_numpy() == 0.0)
    still = out["time_s"] < 0.5  # nothing moves before the frequency does
    assert np.max(np.abs(out.loc[still, ["n_e_rpm", "n_T_rpm", "p_MPa"]].to_numpy())) < 1e-9
    end = ifmdh_tf.steady_state(paper, 20.0, 80.0)
    assert out["n_T_rpm"].iloc[-1] == pytest.approx(end["n_T_rpm"], rel=2e-3)
    assert out["p_MPa"].iloc[-1] == pytest.approx(end["p_MPa"], rel=5e-3)


def test_through_zero_frequency_the_unloaded_drive_stops_and_restarts(paper):
    """Down to 0 Hz and back, unloaded: the drive coasts (and is braked) to a stop while the
    supply is at 0 Hz, then restarts to the same steady state."""
    t = np.linspace(0.0, 8.0, 801)
    f = np.interp(t, [0.0, 1.0, 2.0, 4.0, 5.0, 8.0], [20.0, 20.0, 0.0, 0.0, 20.0, 20.0])
    rec = pd.DataFrame({"time_s": t, "f_s_Hz": f, "T_l_Nm": 0.0})
    # decelerating, the load's inertia drives the hydraulic motor as a pump: the line is
    # sucked below zero gauge, and the envelope says so
    with pytest.warns(ifmdh_tf.errors.IfmdhWarning, match="negative gauge pressure"):
        out = ifmdh_tf.simulate(paper, rec)
    assert np.all(np.isfinite(out.to_numpy()))
    assert out["p_MPa"].min() < 0.0
    n0 = ifmdh_tf.steady_state(paper, 20.0, 0.0)["n_T_rpm"]

    def at(ts):
        return out.loc[(out["time_s"] - ts).abs().idxmin()]

    # at 0 Hz only the boost voltage's braking torque and friction act: a slow decay
    assert abs(at(3.95)["n_e_rpm"]) < 0.05 * n0 and abs(at(3.95)["n_T_rpm"]) < 0.05 * n0
    assert 0.0 < at(3.9)["n_e_rpm"] < at(3.0)["n_e_rpm"] < at(2.7)["n_e_rpm"]
    assert out["n_T_rpm"].iloc[-1] == pytest.approx(n0, rel=2e-3)
