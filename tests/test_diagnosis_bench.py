"""The discrepancy workflow on bench-like records: mis-set nominal parameters, coloured
noise, held-out validation and bad input (ifmdh_tf.diagnosis).  Short, low-rate records
keep the file fast; the accuracy over many fresh records is benchmarks/accuracy_diagnose.py.
"""

import json

import pytest

import ifmdh_tf
from ifmdh_tf import cli
from ifmdh_tf.diagnosis import FIELDS, synthetic
from ifmdh_tf.diagnosis.validate import split
from ifmdh_tf.simulation import data

DURATION, RATE = 6.0, 100.0


def _rec(truth, seed, **kw):
    return synthetic.record(truth, synthetic.protocol(1500 + seed, duration=DURATION, sample_rate=RATE),
                            seed=1600 + seed, **kw)  # fmt: skip


@pytest.fixture(scope="module")
def rr_record(paper):
    return _rec(synthetic.misset(paper, {"motor.R_r": 0.05}), 1)


@pytest.mark.slow
def test_rotor_resistance_5_percent_high_is_not_explained_by_an_effect(paper, rr_record):
    """The issue's failure: R_r 5 % high, nothing hidden.  Without --recalibrate no effect
    may be 'explained'; a note names the nominal parameter that explains the gap."""
    rep = ifmdh_tf.diagnose(rr_record, paper)
    assert rep.significant
    assert not rep.explained and rep.verdict == "unexplained"
    assert any("motor.R_r" in n and "as well as" in n for n in rep.notes), rep.notes


@pytest.mark.slow
def test_declared_parameter_is_the_parameters_story(paper, rr_record):
    rep = ifmdh_tf.diagnose(rr_record, paper, recalibrate=["motor.R_r"])
    assert rep.verdict == "parameters" and rep.explained and rep.effects == []
    assert rep.recalibrated["motor.R_r"] == pytest.approx(1.05 * paper.motor.R_r, rel=0.01)
    d = rep.to_dict()
    assert list(d) == list(FIELDS)
    v = d["validation"]
    assert v["t_start"] == pytest.approx(0.7 * DURATION, abs=0.02) and v["t_end"] == DURATION
    assert all(v["nrmse_after"][c] < v["nrmse_before"][c] for c in ("n_m_rpm", "n_p_rpm"))


@pytest.mark.parametrize(
    "rate, tau", [(100.0, 0.03), (400.0, 0.03), (1000.0, 0.03), (2000.0, 0.02)]
)
def test_coloured_noise_alone_stays_consistent(paper, rate, tau):
    inp = synthetic.protocol(1520, duration=4.0, sample_rate=rate)
    rec = synthetic.record(paper, inp, seed=1621, noise_tau=tau, noise_share=0.7)
    rep = ifmdh_tf.diagnose(rec, paper)
    assert rep.verdict == "consistent" and not rep.significant, rep
    taus = sorted(m["tau_s"] for m in rep.noise.values())
    assert taus[len(taus) // 2] == pytest.approx(tau, rel=0.5)  # median over the channels


def test_bad_input_through_the_cli(paper, tmp_path, capsys):
    steady = synthetic.record(paper, synthetic.step_inputs(2.0, sample_rate=RATE), seed=3)
    csv, other = tmp_path / "r.csv", tmp_path / "o.csv"
    data.write_csv(steady, csv)
    data.write_csv(steady.drop(columns=["p_MPa"]), other)
    for extra, what in (
        (["--recalibrate", "motor.R_x"], "motor.R_x"),
        (["--recalibrate", "load.J_T"], "zero sensitivity"),
        (["--validate", str(other)], "validation record: channel 'p_MPa'"),
    ):
        assert cli.main(["diagnose", str(csv), "--params", "paper", *extra]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and what in err[0], err


@pytest.mark.slow
def test_validate_record_is_used(paper, tmp_path):
    truth = paper.with_effect("coulomb_friction_pump", T_c=4.0)
    rec, other = _rec(truth, 3), _rec(truth, 4)
    csv, oth, out = tmp_path / "r.csv", tmp_path / "o.csv", tmp_path / "d.json"
    data.write_csv(rec, csv)
    data.write_csv(other, oth)
    assert cli.main(["diagnose", str(csv), "--params", "paper", "--validate", str(oth),
                     "--json", str(out)]) == 0  # fmt: skip
    d = json.loads(out.read_text())
    assert d["verdict"] == "effects" and d["effect"] == "coulomb_friction_pump"
    assert d["validation"]["t_start"] == 0.0
    [entry] = d["effects"]
    assert entry["effect"] == "coulomb_friction_pump" and entry["parameters"] == d["parameters"]
    lo, hi = entry["interval"]["T_c"]
    assert lo < 4.0 < hi and entry["stderr"]["T_c"] > 0  # the truth within the 95 % interval


@pytest.mark.slow
def test_out_of_catalogue_sensor_error_is_located_on_its_sensor(paper):
    """The flow sensor reads a slow zero-mean error (neither an offset nor a gain)."""
    import numpy as np

    rec = _rec(paper, 5)
    t = rec["time_s"].to_numpy()
    rec["q_p_Lmin"] += 1.5 * np.sin(2 * np.pi * t / DURATION)
    rep = ifmdh_tf.diagnose(rec, paper)
    assert rep.verdict == "unexplained" and not rep.explained
    assert rep.location and rep.location[0]["equation"] == "sensor:q_p_Lmin", rep.location
    assert rep.proposal is None and rep.params_proposed is None  # no balance equation to extend


# --- sensor faults in the catalogue --------------------------------------------------------
def _short(truth, seed):
    """4 s at 100 Hz: enough for the sensor-fault tests, and a few seconds each."""
    inp = synthetic.protocol(1700 + seed, duration=4.0, sample_rate=100.0)
    return synthetic.record(truth, inp, seed=1800 + seed)


def _names(rep):
    return [(e["effect"], e["parameters"].get("channel")) for e in rep.effects]


@pytest.mark.slow
def test_pressure_sensor_offset_is_told_from_motor_coulomb_friction(paper):
    """Both raise the pressure reading; only the friction moves torque, flow and speed."""
    rep = ifmdh_tf.diagnose(_short(paper.with_effect("sensor_offset", channel="p_MPa",
                                                     offset=0.3), 1), paper)  # fmt: skip
    assert rep.verdict == "effects" and rep.explained, rep
    assert _names(rep) == [("sensor_offset", "p_MPa")]
    assert rep.parameters["offset"] == pytest.approx(0.3, rel=0.15)
    # the offset changed nothing but the pressure reading
    for c in rep.channels:
        if c != "p_MPa":
            assert rep.nrmse_after[c] == pytest.approx(rep.nrmse_before[c], rel=1e-6)
    fric = ifmdh_tf.diagnose(_short(paper.with_effect("coulomb_friction_motor", T_c=3.5), 2),
                             paper)  # fmt: skip
    assert fric.verdict == "effects" and fric.explained, fric
    assert _names(fric) == [("coulomb_friction_motor", None)]
    assert fric.parameters["T_c"] == pytest.approx(3.5, rel=0.15)
    # ... and the friction's record was off on the torque and speed channels too
    assert fric.nrmse_before["T_sh_Nm"] > 2 * fric.nrmse_after["T_sh_Nm"]
    off = next(r for r in fric.ranking if r["effect"] == "sensor_offset"
               and r["parameters"]["channel"] == "p_MPa")  # fmt: skip
    assert off["score"] < fric.ranking[0]["score"]


@pytest.mark.slow
@pytest.mark.parametrize("channel, gain, seed", [("n_m_rpm", 0.025, 3), ("q_p_Lmin", 0.03, 4)])
def test_hidden_sensor_gain_is_named_and_its_gain_recovered(paper, channel, gain, seed):
    rep = ifmdh_tf.diagnose(_short(paper.with_effect("sensor_gain", channel=channel,
                                                     gain=gain), seed), paper)  # fmt: skip
    assert rep.significant and rep.effect == "sensor_gain", rep
    assert rep.parameters["channel"] == channel
    assert rep.parameters["gain"] == pytest.approx(gain, rel=0.3)
    assert rep.explained and rep.verdict == "effects", rep
    learned = rep.params_augmented
    assert learned.effect(f"sensor_gain.{channel}")["gain"] == rep.parameters["gain"]


def _load_side(rep, paper):
    """Located on the load side; a load torque T seen by the hydraulic-motor balance is
    T/(r·η) at speed ω_m = r·ω_T (the stiff coupling): the factors to the load's term."""
    eq = rep.location[0]["equation"]
    assert eq in ("load", "hydraulic_motor"), rep.location
    r, eta = paper.reducer.ratio, paper.reducer.efficiency
    return eq, (1.0 if eq == "load" else 1.0 / (r * eta))


def _heldout_floor(rec, channel):
    """nrmse of the true sensor noise alone on the held-out part (the last 30 %)."""
    import numpy as np

    y = rec[channel].to_numpy()[split(rec) :]
    return synthetic.NOISE[channel] * np.sqrt(y.size) / float(np.linalg.norm(y - y.mean()))


@pytest.mark.slow
def test_unmeasured_load_torque_is_located_and_proposed_as_a_sine(paper, tmp_path):
    """The load really is T_l + 6·sin(2π·0.4·t) N·m while the record shows T_l: out of the
    catalogue, and carried by the load (or, through the stiff coupling, the motor) balance.
    The proposed term is that sine (an added torque of -6·sin on the load); added to the
    model and refitted on the fit part, it closes the held-out gap to the sensor noise."""
    import numpy as np

    inp = synthetic.protocol(1530, duration=DURATION, sample_rate=RATE)
    true = inp.copy()
    true["T_l_Nm"] = true["T_l_Nm"] + 6.0 * np.sin(2 * np.pi * 0.4 * true["time_s"])
    rec = synthetic.record(paper, inp, seed=1630, true_inputs=true,
                           channels=[*synthetic.DEFAULT_CHANNELS, "n_T_rpm"])  # fmt: skip
    rep = ifmdh_tf.diagnose(rec, paper)
    assert rep.verdict == "unexplained" and not rep.explained  # a proposal explains nothing
    eq, factor = _load_side(rep, paper)
    prop = rep.proposal
    assert prop["effect"] == "extra_term" and prop["parameters"]["equation"] == eq
    par = prop["parameters"]
    assert set(par) == {"equation", "c_sin", "frequency"}, par  # one term: the sine
    assert par["frequency"] == pytest.approx(0.4, abs=0.01)
    assert par["c_sin"] == pytest.approx(-6.0 * factor, rel=0.05)
    assert prop["regression"]["c_sin"] == pytest.approx(-6.0 * factor, rel=0.15)
    assert prop["r2"] > 0.95 and prop["dbic"] > 0
    # the held-out gap: from 2.7 times the noise alone (measured 0.094 against 0.034) down
    # to it (measured 0.032); the part above the noise shrinks to a small fraction
    v = prop["validation"]
    assert v["nrmse_before"] == rep.validation["nrmse_before"]
    floor = _heldout_floor(rec, "n_T_rpm")
    before, after = v["nrmse_before"]["n_T_rpm"], v["nrmse_after"]["n_T_rpm"]
    assert before > 2.5 * floor and after < 1.2 * floor and after < 0.4 * before
    assert np.sqrt(max(after**2 - floor**2, 0.0) / (before**2 - floor**2)) < 0.3
    assert all(v["nrmse_after"][c] < v["nrmse_before"][c] for c in rep.channels)
    assert any("proposed term for the" in n and "held-out nrmse" in n for n in rep.notes)
    assert rep.to_dict()["proposal"] == prop and list(rep.to_dict()) == list(FIELDS)
    json.dumps(rep.to_dict())
    # --save-model writes the model with the term; `ifmdh simulate` reproduces its prediction
    path = rep.save_model(tmp_path / "proposed.toml")
    saved = ifmdh_tf.load_params(path)
    assert saved == rep.params_proposed
    assert saved.effect(f"extra_term.{eq}").table == par
    data.write_csv(rec[["time_s", "f_s_Hz", "T_l_Nm"]], tmp_path / "in.csv")
    assert cli.main(["simulate", "--params", str(path), "--inputs", str(tmp_path / "in.csv"),
                     "--out", str(tmp_path / "sim.csv")]) == 0  # fmt: skip
    sim = data.read_csv(tmp_path / "sim.csv")
    i = split(rec)
    from ifmdh_tf.fit import nrmse

    got = nrmse(rec["n_T_rpm"].to_numpy()[i:], sim["n_T_rpm"].to_numpy()[i:])
    assert got == pytest.approx(after, rel=1e-3)


@pytest.mark.slow
def test_unmodelled_quadratic_drag_is_proposed_as_omega_abs_omega(paper):
    """A load with an unmodelled quadratic drag, torque -4e-4·ω_T·abs(ω_T) N·m (4 N·m at
    100 rad/s), made with the user term itself: the proposal picks ω·abs(ω), negative, of
    the right size."""
    c = -4e-4
    truth = paper.with_effect("extra_term", equation="load", c_omega_abs=c)
    inp = synthetic.protocol(1531, duration=DURATION, sample_rate=RATE)
    rec = synthetic.record(truth, inp, seed=1631,
                           channels=[*synthetic.DEFAULT_CHANNELS, "n_T_rpm"])  # fmt: skip
    rep = ifmdh_tf.diagnose(rec, paper)
    assert rep.verdict == "unexplained"
    eq, factor = _load_side(rep, paper)
    r = paper.reducer.ratio
    want = c * factor / (r * r if eq == "hydraulic_motor" else 1.0)  # ω_T = ω_m/r
    par = rep.proposal["parameters"]
    assert set(par) == {"equation", "c_omega_abs"}, par
    assert par["c_omega_abs"] == pytest.approx(want, rel=0.3)
    v = rep.proposal["validation"]
    assert v["nrmse_after"]["n_T_rpm"] < v["nrmse_before"]["n_T_rpm"]
    assert v["nrmse_after"]["n_T_rpm"] < 1.2 * _heldout_floor(rec, "n_T_rpm")


@pytest.mark.slow
def test_issue_speed_case_four_declared_parameters_and_turbulent_leakage(paper):
    """The speed benchmark's record (10 s at 1 kHz, seven channels, R_r, C_pp, C_pm, B_T
    mis-set by 5-15 % and declared, turbulent leakage hidden).  The effect's refit weighted
    by the nominal residual's noise model left a smooth p_MPa error (verdict `unexplained`);
    refitted under its own residual's noise model the story is `effects`, explained."""
    import numpy as np

    channels = ("n_e_rpm", "n_p_rpm", "n_m_rpm", "n_T_rpm", "p_MPa", "q_p_Lmin", "T_sh_Nm")
    recal = ("motor.R_r", "pump.C_pp", "hydraulic_motor.C_pm", "load.B_T")
    inputs = synthetic.protocol(2024, duration=10.0, sample_rate=1000.0)
    k = synthetic.draw_effect("turbulent_leakage", np.random.default_rng(7), 10.0)["k"]
    misset = synthetic.misset(paper, {"motor.R_r": 0.05, "pump.C_pp": -0.1,
                                      "hydraulic_motor.C_pm": 0.15, "load.B_T": 0.1})  # fmt: skip
    rec = synthetic.record(misset.with_effect("turbulent_leakage", k=k), inputs, seed=8,
                           channels=channels)  # fmt: skip
    rep = ifmdh_tf.diagnose(rec, paper, recalibrate=recal)
    assert rep.verdict == "effects" and rep.explained, rep.notes
    assert [e["effect"] for e in rep.effects] == ["turbulent_leakage"]
    assert rep.parameters["k"] == pytest.approx(k, rel=0.03)
    truth = misset.to_dict()
    assert rep.recalibrated["motor.R_r"] == pytest.approx(truth["motor.R_r"], rel=0.005)
    assert rep.recalibrated["load.B_T"] == pytest.approx(truth["load.B_T"], rel=0.02)
    assert rep.recalibrated["pump.C_pp"] == pytest.approx(truth["pump.C_pp"], rel=0.03)
    # C_pm, C_pp and k all carry flow proportional to (a power of) P: C_pm is the loosest
    assert rep.recalibrated["hydraulic_motor.C_pm"] == pytest.approx(
        truth["hydraulic_motor.C_pm"], rel=0.06
    )


@pytest.fixture(scope="module")
def noise_floor_case(paper):
    """Seed 51005 of the accuracy benchmark, the record it got wrong: a line pressure
    drop at the noise floor on top of mis-set declared parameters."""
    truth = synthetic.misset(paper, {"motor.R_r": -0.0574, "hydraulic_motor.C_pm": 0.1285,
                                     "load.B_T": -0.0648})  # fmt: skip
    truth = truth.with_effect("line_pressure_drop", k=2.3375e11)
    inp = synthetic.protocol(395710454, duration=DURATION, sample_rate=RATE)
    rec = synthetic.record(truth, inp, seed=580532332)
    rep = ifmdh_tf.diagnose(rec, paper, recalibrate=["motor.R_r", "hydraulic_motor.C_pm",
                                                     "load.B_T"])  # fmt: skip
    return inp, rep


@pytest.mark.slow
def test_noise_floor_effect_absorbed_by_recalibration_is_noted(paper, noise_floor_case):
    """The recalibrated B_T absorbs the line pressure drop; the report must say that BIC would
    take the effect although its test is not significant."""
    inp, rep = noise_floor_case
    assert any(n.startswith("line_pressure_drop would lower the BIC") for n in rep.notes), rep.notes
    # without the effect: a record of the mis-set parameters alone carries no such note
    clean = synthetic.record(synthetic.misset(paper, {"motor.R_r": -0.0574}), inp, seed=580532332)
    rep0 = ifmdh_tf.diagnose(clean, paper, recalibrate=["motor.R_r"])
    assert rep0.verdict == "parameters"
    assert not any("would lower the BIC" in n for n in rep0.notes), rep0.notes


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="known wrong: the recalibrated B_T (+18 %) absorbs a line "
                   "pressure drop at the noise floor and the verdict is 'parameters', explained; "
                   "the right answer names the effect or withholds 'explained'")  # fmt: skip
def test_noise_floor_effect_is_not_explained_away_by_recalibration(noise_floor_case):
    _inp, rep = noise_floor_case
    assert "line_pressure_drop" in [e["effect"] for e in rep.effects] or not rep.explained


@pytest.mark.slow
def test_proposal_refits_the_declared_parameters_with_the_term(paper):
    """Mis-set, declared parameters and an unmeasured sine load torque: fitted without the
    term, the declared load damping absorbs part of the sine.  The proposal is refitted
    together with the declared keys, so it is the sine alone (held fixed, the damping's
    error came back as an extra ω term in every benchmark record)."""
    import numpy as np

    recal = ["motor.R_r", "hydraulic_motor.C_pm", "load.B_T"]
    truth = synthetic.misset(paper, {"motor.R_r": 0.05, "hydraulic_motor.C_pm": -0.1,
                                     "load.B_T": 0.15})  # fmt: skip
    inp = synthetic.protocol(1540, duration=DURATION, sample_rate=RATE)
    true = inp.copy()
    true["T_l_Nm"] = true["T_l_Nm"] + 7.0 * np.sin(2 * np.pi * 0.45 * true["time_s"])
    rec = synthetic.record(truth, inp, seed=1640, true_inputs=true)
    rep = ifmdh_tf.diagnose(rec, paper, recalibrate=recal)
    assert rep.verdict == "unexplained" and rep.proposal is not None
    par = rep.proposal["parameters"]
    assert set(par) <= {"equation", "c_sin", "c_cos", "frequency"}, par
    factor = 1.0 if par["equation"] == "load" else 1.0 / (paper.reducer.ratio
                                                          * paper.reducer.efficiency)  # fmt: skip
    amp = float(np.hypot(par.get("c_sin", 0.0), par.get("c_cos", 0.0)))
    assert amp == pytest.approx(7.0 * factor, rel=0.05)
    assert par["frequency"] == pytest.approx(0.45, abs=0.01)
    # the model with the term carries the jointly refitted damping, near the truth
    B_T = rep.params_proposed.load.B_T
    assert B_T == pytest.approx(truth.load.B_T, rel=0.1)


@pytest.mark.slow
def test_slow_load_is_proposed_at_its_own_frequency_beside_a_rung_mode(paper):
    """An unmeasured 0.36 Hz load torque at 1 kHz rings the load coupling's lightly damped
    mode (26.8 Hz, ζ 0.013): the whole-band stage finds a line there.  The proposal tries
    the line and the located input's own dominant frequency and keeps the better; built on
    the line alone it was -11.8 - 1.4e-6·P + 0.0084·sign(P)·sqrt(abs(P)) (accuracy
    benchmark, 3 of 3 such records at 1 kHz)."""
    import numpy as np

    inp = synthetic.protocol(806663796, duration=DURATION, sample_rate=1000.0)
    true = inp.copy()
    true["T_l_Nm"] = true["T_l_Nm"] + 5.7543 * np.sin(2 * np.pi * 0.36223 * true["time_s"])
    rec = synthetic.record(paper, inp, seed=548229556, true_inputs=true)
    rep = ifmdh_tf.diagnose(rec, paper)
    assert rep.verdict == "unexplained"
    assert any(abs(d["f_Hz"] - 26.8) < 0.5 for d in rep.lines), rep.lines
    par = rep.proposal["parameters"]
    assert set(par) <= {"equation", "c_sin", "c_cos", "frequency"}, par
    factor = 1.0 if par["equation"] == "load" else 1.0 / (paper.reducer.ratio
                                                          * paper.reducer.efficiency)  # fmt: skip
    amp = float(np.hypot(par.get("c_sin", 0.0), par.get("c_cos", 0.0)))
    assert amp == pytest.approx(5.7543 * factor, rel=0.05)
    assert par["frequency"] == pytest.approx(0.36223, abs=0.005)
