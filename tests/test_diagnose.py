"""The discrepancy workflow on records with hidden effects (ifmdh_tf.diagnosis).

Every record here is new to the workflow: its thresholds were chosen on protocol/noise
seeds below 1000 and on other effect sizes; these tests use seeds 1100-1399 and sizes
picked inside :data:`ifmdh_tf.synthetic.EFFECT_RANGES` away from the development values.
The noise floor of a check is computed from the *true* sensor noise, not the workflow's
own estimate.
"""

import json
import math

import numpy as np
import pytest

import ifmdh_tf
from ifmdh_tf import cli
from ifmdh_tf.diagnosis import FIELDS, DiagnosisReport, fitted_parameters, synthetic
from ifmdh_tf.diagnosis.validate import split
from ifmdh_tf.errors import DataError, ParameterError
from ifmdh_tf.paper import cases
from ifmdh_tf.physics.effects import CANDIDATES, CATALOGUE
from ifmdh_tf.simulation import data

#: each diagnosis here takes tens of seconds on a shared 2-core machine
pytestmark = pytest.mark.slow

DURATION, RATE = 8.0, 200.0
MODEL_FIELDS = ["significant", "effect", "explained", "parameters", "nrmse_before",
                "nrmse_after", "ranking", "regions", "recalibrated", "verdict", "effects",
                "validation", "location", "notes"]  # fmt: skip
#: the report's fields: those of the contract, then the proposed term (docs/diagnose.md),
#: then the uncertainty, evidence, columns, provenance and the spectral lines
REPORT_FIELDS = [*MODEL_FIELDS, "proposal", "stderr", "interval", "recalibrated_stderr",
                 "recalibrated_interval", "evidence", "columns", "provenance", "lines"]  # fmt: skip

HIDDEN = {
    "coulomb_friction_pump": {"T_c": 2.2},
    "coulomb_friction_motor": {"T_c": 4.6},
    "turbulent_leakage": {"k": 2.7e-9},
    "leakage_drift": {"rate": 0.028},
    "displacement_loss": {"k": 0.8e-9},
    "air_compliance": {"ratio": 2.2, "P_air": 1.2e6},
    "rotor_heating": {"gain": 0.22, "tau": 0.18 * DURATION},
    "line_pressure_drop": {"k": 7e11},
    "sensor_delay": {"delay": 0.007},
}


def _record(truth, i, inputs=None, **kw):
    inputs = (
        synthetic.protocol(1100 + i, duration=DURATION, sample_rate=RATE)
        if inputs is None
        else inputs
    )
    return synthetic.record(truth, inputs, seed=1200 + i, **kw)


def _true_floor(rec, channels):
    n = len(rec)
    return {c: synthetic.NOISE[c] * math.sqrt(n) / float(np.linalg.norm(rec[c] - rec[c].mean()))
            for c in channels}  # fmt: skip


def test_catalogue_has_the_eleven_contract_effects():
    # the per-channel sensor faults are tested in tests/test_diagnosis_bench.py; the user
    # term is not a candidate (tests/test_effects.py)
    assert set(HIDDEN) | {"sensor_offset", "sensor_gain"} == set(CANDIDATES)
    assert len(CANDIDATES) == 11 and set(CATALOGUE) - set(CANDIDATES) == {"extra_term"}


@pytest.fixture(scope="module")
def hidden_reports():
    """One diagnosis per catalogue effect (computed once, checked by several tests)."""
    paper = ifmdh_tf.presets.paper()
    out = {}
    for i, effect in enumerate(HIDDEN):
        rec = _record(paper.with_effect(effect, **HIDDEN[effect]), i)
        out[effect] = (rec, ifmdh_tf.diagnose(rec, paper))
    return out


@pytest.mark.parametrize("effect", list(HIDDEN))
def test_names_the_hidden_effect_and_closes_the_gap(hidden_reports, effect):
    rec, rep = hidden_reports[effect]
    assert rep.significant
    assert rep.effect == effect, rep
    main = CATALOGUE[effect].main
    assert rep.parameters[main] == pytest.approx(HIDDEN[effect][main], rel=0.2)
    floor = _true_floor(rec, rep.channels)
    for c in rep.channels:
        assert rep.nrmse_after[c] <= 1.5 * floor[c], (c, rep.nrmse_after[c], floor[c])
        assert rep.nrmse_after[c] <= rep.nrmse_before[c] + 1e-12
    assert rep.ranking[0]["effect"] == effect and rep.ranking[0]["refitted"]
    assert rep.regions and all(r["channel"] in rep.channels for r in rep.regions)
    assert all(rec["time_s"].iloc[0] <= r["t_start"] <= r["t_end"] <= rec["time_s"].iloc[-1]
               for r in rep.regions)  # fmt: skip
    assert set(rep.parameters) == set(CATALOGUE[effect].param_names)


def test_correct_models_are_reported_explained(hidden_reports):
    """``explained`` is a level-1 % test of "the residual is noise": on these nine records,
    where the named model is the truth, at most one may be flagged (binomial tail 0.4 %)."""
    flagged = [e for e, (_rec, rep) in hidden_reports.items() if not rep.explained]
    assert len(flagged) <= 1, flagged


@pytest.mark.parametrize("i, inputs", [
    (20, None),
    (21, cases.case1_inputs(duration=DURATION, sample_rate=RATE)),
    (22, cases.case2_inputs(duration=DURATION, sample_rate=RATE)),
])  # fmt: skip
def test_nothing_hidden_is_not_significant(paper, i, inputs):
    rec = _record(paper, i, inputs)
    rep = ifmdh_tf.diagnose(rec, paper)
    assert not rep.significant
    assert rep.effect is None and rep.parameters == {} and rep.regions == []
    assert rep.nrmse_after == rep.nrmse_before
    # every effect once, the sensor faults once per measured channel
    assert {r["effect"] for r in rep.ranking} == set(CANDIDATES)
    assert len(rep.ranking) == len(CANDIDATES) - 2 + 2 * len(rep.channels)
    for name in ("sensor_offset", "sensor_gain"):
        assert sorted(r["parameters"]["channel"] for r in rep.ranking
                      if r["effect"] == name) == sorted(rep.channels)  # fmt: skip
    assert not any(r["refitted"] for r in rep.ranking)


def _at_noise_floor(rep, rec):
    floor = _true_floor(rec, rep.channels)
    return all(rep.nrmse_after[c] <= 1.5 * floor[c] for c in rep.channels)


def test_flow_sensor_reading_high_is_named_a_sensor_gain(paper):
    """The flow sensor reads 3 % high: the catalogue's sensor_gain on q_p_Lmin, nothing else."""
    rec = _record(paper, 30)
    rec["q_p_Lmin"] *= 1.03
    rep = ifmdh_tf.diagnose(rec, paper)
    assert rep.significant and rep.effect == "sensor_gain", rep
    assert rep.parameters["channel"] == "q_p_Lmin"
    assert rep.parameters["gain"] == pytest.approx(0.03, rel=0.3)
    assert [e["effect"] for e in rep.effects] == ["sensor_gain"]
    assert _at_noise_floor(rep, rec)
    assert any(r["channel"] == "q_p_Lmin" for r in rep.regions)


def test_parameter_change_outside_the_refit_set_is_not_claimed_as_explained(paper):
    """Out of the catalogue: the motor displacement is 2 % smaller than the nominal one and
    only the pump leakage is declared for recalibration."""
    truth = paper.replace({"hydraulic_motor.D_m": 0.98 * paper.hydraulic_motor.D_m})
    rec = _record(truth, 31)
    rep = ifmdh_tf.diagnose(rec, paper, recalibrate=["pump.C_pp"])
    assert rep.significant
    assert not rep.explained or _at_noise_floor(rep, rec)


def test_recalibration_is_not_mistaken_for_a_missing_effect(paper, tmp_path):
    """A mis-calibrated motor leakage with that coefficient declared for re-fitting (through
    the CLI's --recalibrate): no effect is named, the recalibrated value is the truth."""
    truth = paper.replace({"hydraulic_motor.C_pm": 1.5 * paper.hydraulic_motor.C_pm})
    rec = _record(truth, 32)
    csv, out, model = tmp_path / "r.csv", tmp_path / "d.json", tmp_path / "m.toml"
    data.write_csv(rec, csv)
    assert (
        cli.main(
            [
                "diagnose",
                str(csv),
                "--params",
                "paper",
                "--recalibrate",
                "hydraulic_motor.C_pm",
                "--json",
                str(out),
                "--save-model",
                str(model),
            ]
        )
        == 0
    )
    d = json.loads(out.read_text())
    assert d["significant"] and d["effect"] is None and d["explained"]
    assert d["recalibrated"]["hydraulic_motor.C_pm"] == pytest.approx(
        truth.hydraulic_motor.C_pm, rel=0.03
    )
    floor = _true_floor(rec, list(d["nrmse_after"]))
    assert all(d["nrmse_after"][c] <= 1.5 * floor[c] for c in floor)
    learned = ifmdh_tf.load_params(model)
    assert learned.hydraulic_motor.C_pm == d["recalibrated"]["hydraulic_motor.C_pm"]
    assert learned.effects == ()


def test_collinear_candidates_are_flagged_in_the_ranking(paper):
    """At constant speed a Coulomb torque on the motor and a quadratic line drop both look
    like a constant pressure offset: the ranking says so, and the refit decides."""
    inp = cases.case2_inputs(duration=DURATION, sample_rate=RATE, f_s=22.0)
    rec = _record(paper.with_effect("coulomb_friction_motor", T_c=3.5), 33, inp)
    rep = ifmdh_tf.diagnose(rec, paper)
    by = {r["effect"]: r for r in rep.ranking}
    assert "line_pressure_drop" in by["coulomb_friction_motor"]["collinear_with"]
    assert "coulomb_friction_motor" in by["line_pressure_drop"]["collinear_with"]
    assert by["line_pressure_drop"]["refitted"] and by["coulomb_friction_motor"]["refitted"]
    assert rep.effect == "coulomb_friction_motor"


def test_score_statistic_predicts_the_refit_for_a_small_effect(paper):
    """For a small effect the model is nearly linear in θ, so the score test's one-step
    estimate and its approximate ΔBIC equal the full refit's."""
    rec = _record(paper.with_effect("displacement_loss", k=0.6e-9), 34)
    rep = ifmdh_tf.diagnose(rec, paper)
    top = rep.ranking[0]
    assert top["effect"] == "displacement_loss"
    N = split(rec) * len(rep.channels)  # the fit part: the record less its held-out 30 %
    approx = top["statistic"] - len(fitted_parameters("displacement_loss")) * math.log(N)
    assert top["score"] == pytest.approx(approx, rel=0.05)


def test_existing_effects_are_part_of_the_nominal_model(paper):
    base = paper.with_effect("sensor_delay", delay=0.007)
    rec = _record(base, 35)
    rep = ifmdh_tf.diagnose(rec, base)
    assert not rep.significant
    assert "sensor_delay" not in {r["effect"] for r in rep.ranking}
    assert any("already in the nominal model" in n for n in rep.notes)


def test_report_json_cli_save_model_and_plot(paper, tmp_path, capsys):
    truth = paper.with_effect("rotor_heating", gain=0.3, tau=2.0)
    rec = _record(truth, 36)
    csv = tmp_path / "record.csv"
    data.write_csv(rec, csv)
    out, model, png = tmp_path / "d.json", tmp_path / "model.toml", tmp_path / "d.png"
    rc = cli.main(["diagnose", str(csv), "--params", "paper", "--json", str(out),
                   "--save-model", str(model), "--plot", str(png)])  # fmt: skip
    assert rc == 0
    printed = capsys.readouterr()
    assert "DiagnosisReport" in printed.out
    d = json.loads(out.read_text())
    assert list(d) == REPORT_FIELDS == list(FIELDS)
    if d["verdict"] != "unexplained":  # a term is proposed only for an unexplained record
        assert d["proposal"] is None
    assert d["effect"] == "rotor_heating" and d["significant"] is True
    assert isinstance(d["explained"], bool)
    for r in d["ranking"]:
        assert {"effect", "score", "parameters"} <= set(r)
    for r in d["regions"]:
        assert set(r) == {"channel", "t_start", "t_end"}
    assert set(d["nrmse_before"]) == set(synthetic.DEFAULT_CHANNELS)
    assert png.stat().st_size > 0
    # the saved model carries the [effects.*] table and `ifmdh simulate` accepts it
    learned = ifmdh_tf.load_params(model)
    assert learned.effect("rotor_heating")["gain"] == pytest.approx(d["parameters"]["gain"])
    inputs = tmp_path / "inputs.csv"
    data.write_csv(rec[["time_s", "f_s_Hz", "T_l_Nm"]], inputs)
    sim = tmp_path / "sim.csv"
    assert cli.main(["simulate", "--params", str(model), "--inputs", str(inputs),
                     "--out", str(sim)]) == 0  # fmt: skip
    resim = data.read_csv(sim)
    rep = ifmdh_tf.diagnose(data.read_csv(csv), paper)  # what the CLI saw
    # same model, same inputs: the two simulations agree far below the sensor noise (the CSV
    # round trip moves the inputs by 1e-10 and the solver's steps with them; at the default
    # rtol = 1e-6 two such runs differ by ~1e-4 relative, not by rounding)
    gap = np.max(np.abs(resim["n_m_rpm"] - rep.augmented["n_m_rpm"]))
    assert gap < 0.05 * synthetic.NOISE["n_m_rpm"]
    # the report object itself
    # the same report, but for where it came from: the CLI names the file and hashes its bytes
    again = rep.to_dict()
    assert isinstance(rep, DiagnosisReport)
    assert {k: v for k, v in again.items() if k != "provenance"} == {
        k: v for k, v in d.items() if k != "provenance"
    }
    assert d["provenance"]["record"] == str(csv) and again["provenance"]["record"] == "<DataFrame>"
    assert "rotor_heating" in repr(rep) and "nrmse before" in repr(rep)
    assert len(rep.plot().axes) == len(rep.channels)
    table = rep.to_dataframe()
    assert list(table.index) == list(rep.channels)
    assert (table["nrmse_after"] < table["nrmse_before"]).any()
    det = rep.details()
    assert {"noise", "noise_floor", "statistics", "notes"} <= set(det)
    json.dumps(det)


def test_bad_input_is_a_clear_error(paper, tmp_path, capsys):
    rec = _record(paper, 37)
    with pytest.raises(DataError, match="no output channel"):
        ifmdh_tf.diagnose(rec[["time_s", "f_s_Hz", "T_l_Nm"]], paper)
    with pytest.raises(ParameterError, match="unknown effect 'stiction'"):
        ifmdh_tf.diagnose(rec, paper, effects=["stiction"])
    with pytest.raises(ParameterError, match="'extra_term' is a user term, not a candidate"):
        ifmdh_tf.diagnose(rec, paper, effects=["extra_term"])
    with pytest.raises(ParameterError, match="effect parameter"):
        ifmdh_tf.diagnose(rec, paper, recalibrate=["effects.sensor_delay.delay"])
    with pytest.raises(DataError, match="uniformly spaced"):
        ifmdh_tf.diagnose(rec.drop(index=range(10, 40)).reset_index(drop=True), paper)
    with pytest.raises(DataError, match="channel 'n_e_rpm' is missing"):
        ifmdh_tf.diagnose(rec, paper, channels=["n_e_rpm"])
    csv = tmp_path / "r.csv"
    csv.write_text("time_s,f_s_Hz,T_l_Nm,p_MPa\n0,25,50,7\n0,25,50,7\n")
    assert cli.main(["diagnose", str(csv), "--params", "paper"]) == 2
    assert "strictly increasing" in capsys.readouterr().err
