"""Calibration of the presets to Section 6.3.2 (48 / 262 / 243 rpm at 27.74 Hz)."""

import ast
import json
import math

import matplotlib.figure
import pytest

import ifmdh_tf
from ifmdh_tf.errors import ParameterError
from ifmdh_tf.numeric import motor_curves
from ifmdh_tf.paper import calibrate
from ifmdh_tf.parameters import presets

F = 27.74
TARGETS = {("e_motor1", 0.0): 48.0, ("e_motor1", 200.0): 262.0,
           ("e_motor2", 0.0): 48.0, ("e_motor2", 200.0): 243.0}  # fmt: skip


def _drop_by_hand(params, T):
    """ω_ideal − ω_T in rpm, Eq. (21) typed here: n_sync·i_d·(D_p/D_m)/r."""
    n_ideal = 60 * F / params.motor.pole_pairs * params.drive.i_d
    n_ideal *= params.pump.D_p / params.hydraulic_motor.D_m / params.reducer.ratio
    return n_ideal - ifmdh_tf.steady_state(params, F, T)["n_T_rpm"]


@pytest.fixture(scope="module")
def result():
    return calibrate.calibrate()


@pytest.mark.parametrize("name, T", list(TARGETS))
def test_presets_meet_the_paper_numbers(name, T):
    got = _drop_by_hand(presets.get(name), T)
    assert abs(got - TARGETS[(name, T)]) <= calibrate.TOLERANCE_RPM
    assert float(calibrate.speed_drop(presets.get(name), F, T)[0]) == pytest.approx(got, rel=1e-12)


def test_paper_is_the_bench_motor():
    assert presets.paper().to_dict() == presets.e_motor1().to_dict()


def test_same_breakdown_torque_and_e_motor2_has_less_slip(e_motor1, e_motor2):
    # closed form of Eq. (1): T_max = m n_p U² / (2π f · 2 (R_s + sqrt(R_s² + X²)))
    m = e_motor1.motor
    U = m.U_rated * F / m.f_rated
    X = (m.X_ls + m.X_lr) * F / m.f_rated
    t_max = m.phases * m.pole_pairs * U**2 / (2 * math.pi * F * 2 * (m.R_s + math.hypot(m.R_s, X)))
    t1 = float(motor_curves.breakdown(e_motor1, F)[1])
    t2 = float(motor_curves.breakdown(e_motor2, F)[1])
    assert t1 == pytest.approx(t_max, rel=1e-12) and t2 == pytest.approx(t_max, rel=1e-12)
    # same torque, smaller slip (Figure 10a)
    op1 = ifmdh_tf.steady_state(e_motor1, F, 200.0)
    op2 = ifmdh_tf.steady_state(e_motor2, F, 200.0)
    assert op2["n_e_rpm"] > op1["n_e_rpm"]
    assert e_motor2.motor.R_r < e_motor1.motor.R_r


def test_refit_reproduces_the_stored_values(result):
    assert result.success and result.max_abs_residual < 1.0
    for name in ("e_motor1", "e_motor2"):
        p = presets.get(name)
        assert result.values[name]["drive.i_d"] == pytest.approx(p.drive.i_d, rel=1e-6)
        assert result.values[name]["motor.R_r"] == pytest.approx(p.motor.R_r, rel=1e-6)
    # the residuals are those of the presets
    for row in result.targets.itertuples():
        got = _drop_by_hand(presets.get(row.preset), row.T_l_Nm)
        assert row.computed_rpm == pytest.approx(got, abs=1e-4)
        assert row.residual_rpm == pytest.approx(got - row.target_rpm, abs=1e-4)


def test_fit_starts_from_the_uncalibrated_values(result):
    base = calibrate.uncalibrated("e_motor1")
    assert result.start["e_motor1"] == {"drive.i_d": base.drive.i_d, "motor.R_r": base.motor.R_r}
    assert presets.provenance("paper")["drive.i_d"]["source"] == "calibrated"
    # before calibration the bench preset misses the no-load target
    assert abs(_drop_by_hand(base, 0.0) - 48.0) > calibrate.TOLERANCE_RPM


def test_provenance_names_target_and_residual(result):
    for name in presets.NAMES:
        prov = presets.provenance(name)
        for key in ("drive.i_d", "motor.R_r"):
            entry = prov[key]
            assert entry["source"] == "calibrated"
            assert "Section 6.3.2" in entry["note"] and "27.74 Hz" in entry["note"]
            assert "rpm target" in entry["note"] and "computed (" in entry["note"]
    # everything else keeps its original provenance
    assert presets.provenance("e_motor2")["pump.C_pp"]["source"] == "table1"


def test_generated_overrides_match_the_presets(result):
    src = result.overrides_source({"paper": "e_motor1", "bench": "e_motor1"})
    body = src.split("=", 1)[1].replace("# fmt: skip", "")
    generated = ast.literal_eval(body.strip())
    stored = presets._OVERRIDES
    assert set(generated) == set(stored)
    for name in stored:
        assert set(generated[name]) == set(stored[name])
        for key, (val, source, note) in stored[name].items():
            gval, gsource, gnote = generated[name][key]
            assert gval == pytest.approx(val, rel=1e-6) and gsource == source
            assert gnote == note  # the recorded targets and residuals are current


def test_only_open_parameters_may_be_fitted():
    with pytest.raises(ParameterError, match="given by the paper"):
        calibrate.calibrate(fit={"shared": ("pump.D_p",)})
    with pytest.raises(ParameterError, match="unknown key"):
        calibrate.calibrate(fit={"shared": ("pump.D_x",)})
    with pytest.raises(ParameterError, match="no target"):
        calibrate.calibrate(fit={"e_motor3": ("motor.R_r",)})
    with pytest.raises(ParameterError, match="must be > 0"):
        calibrate.calibrate(fit={"shared": ("motor.U_boost",)})
    with pytest.raises(ParameterError, match="unknown preset"):
        calibrate.uncalibrated("e_motor3")


def test_a_single_motor_fit(result):
    # R_r alone, with the calibrated i_d, for one target: the one-dimensional problem
    base = {"e_motor2": presets.e_motor2().replace({"motor.R_r": 0.1})}
    res = calibrate.calibrate(base, targets=[calibrate.Target("e_motor2", 200.0, 243.0)],
                              fit={"e_motor2": ("motor.R_r",)})  # fmt: skip
    assert res.success and res.max_abs_residual < 1e-6
    assert res.values["e_motor2"]["motor.R_r"] == pytest.approx(presets.e_motor2().motor.R_r,
                                                                rel=2e-3)  # fmt: skip


def test_result_object(result):
    json.dumps(result.to_dict())
    assert list(result.to_dataframe().columns) == ["preset", "T_l_Nm", "target_rpm",
                                                   "computed_rpm", "residual_rpm",
                                                   "within_tolerance"]  # fmt: skip
    assert result.breakdown_torque["e_motor1"] == pytest.approx(result.breakdown_torque["e_motor2"])
    assert "ok" in repr(result) and "drive.i_d" in repr(result)
    assert isinstance(result.plot(), matplotlib.figure.Figure)
