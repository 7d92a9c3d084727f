"""The diagnosis on awkward records: standstill, units, clipping, uncertainty, provenance."""

import hashlib
import json
import warnings

import numpy as np
import pytest

import ifmdh_tf
from ifmdh_tf import cli, synthetic
from ifmdh_tf.diagnosis import FIELDS
from ifmdh_tf.errors import IfmdhWarning
from ifmdh_tf.paper import cases
from ifmdh_tf.simulation import data

#: each diagnosis here takes 10-20 s on a shared 2-core machine
pytestmark = pytest.mark.slow

C_PM = "hydraulic_motor.C_pm"


@pytest.fixture(scope="module")
def paper():
    return ifmdh_tf.presets.paper()


def _inputs():
    return cases.case2_inputs(duration=3.0, sample_rate=100.0)


def _quiet(fn, *a, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IfmdhWarning)
        return fn(*a, **kw)


def test_a_record_from_standstill_is_diagnosed(paper):
    t = synthetic.time_grid(4.0, 100.0)
    inp = synthetic.input_frame(t, np.clip((t - 0.5) * 20, 0, 30), np.clip((t - 0.5) * 40, 0, 40))
    truth = synthetic.hidden("coulomb_friction_pump", T_c=5.0)
    rec = _quiet(synthetic.record, truth, inp, channels=["p_MPa", "T_sh_Nm"], seed=5)
    assert rec["f_s_Hz"].iloc[0] == 0.0
    rep = _quiet(ifmdh_tf.diagnose, rec, paper, progress=False)
    assert rep.verdict == "effects" and rep.effect == "coulomb_friction_pump"
    lo, hi = rep.interval["T_c"]
    assert lo < 5.0 < hi and rep.stderr["T_c"] == rep.effects[0]["stderr"]["T_c"] > 0
    # every ranking entry carries its uncertainty beside its parameters
    for r in rep.ranking:
        assert set(r["stderr"]) <= set(r["parameters"]) and set(r["interval"]) == set(r["stderr"])
    assert max(rep.evidence, key=rep.evidence.get) == "coulomb_friction_pump"
    assert sum(rep.evidence.values()) == pytest.approx(1.0)
    # a negative supply frequency stays refused
    bad = rec.copy()
    bad.loc[3, "f_s_Hz"] = -1.0
    with pytest.raises(ifmdh_tf.errors.DataError, match="must be >= 0"):
        ifmdh_tf.diagnose(bad, paper)


def test_a_pressure_logged_in_bar_is_named_a_unit_mixup(paper, capsys):
    rec = synthetic.record(paper, _inputs(), channels=["p_MPa", "T_sh_Nm"], seed=7)
    rec["p_MPa"] *= 10.0  # logged in bar, labelled MPa
    rep = _quiet(ifmdh_tf.diagnose, rec, paper, progress=True,
                 effects=("sensor_gain", "sensor_offset", "coulomb_friction_pump"))  # fmt: skip
    assert rep.effects[0]["parameters"]["channel"] == "p_MPa"
    assert rep.effects[0]["parameters"]["gain"] == pytest.approx(9.0, rel=0.01)
    assert any(n.startswith("p_MPa reads 9.9") and n.endswith("a pressure logged in bar?")
               for n in rep.notes)  # fmt: skip
    assert not rep.explained and rep.verdict == "unexplained"
    assert "/3 [" in capsys.readouterr().err  # the stage bar, once the run passed 3 s


def test_converted_column_clipped_channel_and_recalibrated_key_together(paper, tmp_path, capsys):
    truth = paper.replace({C_PM: paper.hydraulic_motor.C_pm * 1.2})
    rec = synthetic.record(truth, _inputs(), channels=["p_MPa", "T_sh_Nm", "n_m_rpm"], seed=8)
    top = float(np.quantile(rec["T_sh_Nm"], 0.85))
    rec["T_sh_Nm"] = np.minimum(rec["T_sh_Nm"], top)  # the torque sensor at its range
    rec = rec.rename(columns={"p_MPa": "p_bar"})
    rec["p_bar"] *= 10.0
    rec["oil_temp_C"] = 40.0
    csv, out, model = tmp_path / "rec.csv", tmp_path / "d.json", tmp_path / "m.toml"
    data.write_csv(rec, csv)
    rc = cli.main(["diagnose", str(csv), "--params", "paper", "--recalibrate", C_PM, "--quiet",
                   "--json", str(out), "--save-model", str(model)])  # fmt: skip
    assert rc == 0
    err = capsys.readouterr().err
    assert err.count("column 'oil_temp_C' is ignored") == 1 and "wrote" not in err
    d = json.loads(out.read_text())
    assert list(d) == list(FIELDS)
    assert d["columns"] == {"used": ["time_s", "f_s_Hz", "T_l_Nm", "n_m_rpm", "p_MPa",
                                     "T_sh_Nm"],
                            "converted": {"p_bar": "p_MPa"}, "ignored": ["oil_temp_C"]}  # fmt: skip
    assert d["verdict"] == "parameters", d["notes"]
    clip = [n for n in d["notes"] if n.startswith("T_sh_Nm is clipped at")]
    assert len(clip) == 1 and f"{top:.6g}" in clip[0] and "% of the samples" in clip[0]
    lo, hi = d["recalibrated_interval"][C_PM]
    assert lo < truth.hydraulic_motor.C_pm < hi
    assert d["recalibrated_stderr"][C_PM] > 0 and isinstance(d["recalibrated"][C_PM], float)
    assert d["evidence"]["parameters"] > 0.99
    prov = d["provenance"]
    assert prov["record"] == str(csv) and prov["params"] == "paper"
    assert prov["record_sha256"] == hashlib.sha256(csv.read_bytes()).hexdigest()
    assert set(prov) == {"version", "record", "record_sha256", "params", "created"}
    header = [ln for ln in model.read_text().splitlines() if ln.startswith("#")]
    assert any(prov["record_sha256"] in ln and "version = " in ln for ln in header)
    assert ifmdh_tf.load_params(model).hydraulic_motor.C_pm == pytest.approx(
        d["recalibrated"][C_PM]
    )


def test_a_clipped_channel_is_masked_and_its_effect_unbiased(paper):
    # the shaft-torque sensor at its range for the top 20 % of the record: fitted on every
    # sample, the friction came out at 4.24 N·m (the clipped samples pull it down) and was
    # reported explained; masked, it is within its interval of the true 5 N·m
    truth = synthetic.hidden("coulomb_friction_pump", T_c=5.0)
    rec = synthetic.record(truth, _inputs(), channels=["p_MPa", "T_sh_Nm"], seed=5)
    top = float(np.quantile(rec["T_sh_Nm"], 0.8))
    rec["T_sh_Nm"] = np.minimum(rec["T_sh_Nm"], top)
    rep = _quiet(ifmdh_tf.diagnose, rec, paper, progress=False)
    assert rep.effect == "coulomb_friction_pump", rep.notes
    lo, hi = rep.interval["T_c"]
    assert lo < 5.0 < hi and abs(rep.parameters["T_c"] - 5.0) < 0.3
    clip = [n for n in rep.notes if n.startswith("T_sh_Nm is clipped at")]
    assert len(clip) == 1 and f"{top:.6g}" in clip[0]


def test_resample_diagnoses_a_jittered_record(paper, tmp_path, capsys):
    truth = synthetic.hidden("coulomb_friction_pump", T_c=5.0)
    rec = synthetic.record(truth, _inputs(), channels=["p_MPa", "T_sh_Nm"], seed=10)
    rng = np.random.default_rng(0)
    rec["time_s"] += rng.uniform(-3e-3, 3e-3, len(rec)) * (np.arange(len(rec)) > 0)
    rec = rec.drop(index=range(100, 104)).reset_index(drop=True)  # a 50 ms gap
    csv = tmp_path / "j.csv"
    data.write_csv(rec, csv)
    assert cli.main(["diagnose", str(csv), "--params", "paper"]) == 2
    assert "uniformly spaced" in capsys.readouterr().err
    out = tmp_path / "j.json"
    assert cli.main(["diagnose", str(csv), "--params", "paper", "--resample", "100",
                     "--json", str(out)]) == 0  # fmt: skip
    d = json.loads(out.read_text())
    assert d["effect"] == "coulomb_friction_pump"
    assert any("resampled to 100 Hz" in n for n in d["notes"])
    assert sum("a gap of" in n for n in d["notes"]) == 1
