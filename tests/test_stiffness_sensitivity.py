"""Design sensitivities of the speed stiffness against central finite differences of
the stiffness itself (an oracle independent of the implicit-function code)."""

import json
import math

import matplotlib.figure
import numpy as np
import pytest

from ifmdh_tf.analysis import stiffness as S
from ifmdh_tf.analysis.stiffness_sensitivity import design_sensitivities
from ifmdh_tf.errors import OperatingPointError, ParameterError


@pytest.fixture(scope="module")
def geared(paper):
    return paper.replace({"reducer.ratio": 2.5, "reducer.efficiency": 0.93})


_ZERO_EFFECT = ("motor.J_e", "pump.J_p", "hydraulic_motor.J_m", "load.J_T", "line.V",
                "line.E_eff", "coupling_pump.K_p", "coupling_load.K_m")  # fmt: skip


@pytest.mark.parametrize("definition", ["secant", "local", "paper"])
def test_sensitivities_match_finite_differences(geared, definition):
    side = "motor" if definition == "local" else "output"
    f, T = 31.0, 90.0
    s = design_sensitivities(geared, f, T, definition=definition, side=side)
    assert s.K_s == pytest.approx(
        float(S.speed_stiffness(geared, f, T, definition=definition, side=side))
    )
    flat = geared.to_dict()
    h = 1e-5
    checked = 0
    for key, row in s.table.iterrows():
        if row["kind"] == "integer" or row["value"] == 0 or key in _ZERO_EFFECT:
            continue
        v = f if key == "f_s" else flat[key]
        vals = []
        for sign in (1, -1):
            x = v * (1 + sign * h)
            if key == "f_s":
                vals.append(
                    float(S.speed_stiffness(geared, x, T, definition=definition, side=side))
                )
            else:
                q = geared.replace({key: x})
                vals.append(float(S.speed_stiffness(q, f, T, definition=definition, side=side)))
        fd = (math.log(vals[0]) - math.log(vals[1])) / (2 * h)
        assert row["elasticity"] == pytest.approx(fd, abs=2e-7), key
        checked += 1
    assert checked >= 20


def test_sensitivities_ranking_and_zero_rows(paper):
    s = design_sensitivities(paper, 27.74, 100.0)
    t = s.table
    assert list(t["rank"]) == list(range(1, len(t) + 1))
    assert np.all(np.diff(np.abs(t["elasticity"].to_numpy())) <= 0)
    for key in _ZERO_EFFECT:  # inertias, spring rates and the line volume: no steady effect
        assert abs(t.loc[key, "elasticity"]) < 1e-12
    assert t.loc["motor.U_boost", "elasticity"] == 0.0  # value 0 ...
    assert t.loc["motor.U_boost", "dK_dtheta"] > 0  # ... but a boost would stiffen the motor
    # the leakage coefficients share one pressure: their derivatives are equal
    assert t.loc["pump.C_pp", "dK_dtheta"] == pytest.approx(
        t.loc["hydraulic_motor.C_pm", "dK_dtheta"]
    )
    assert t.loc["f_s", "kind"] == "input"
    json.dumps(s.to_dict())
    assert isinstance(s.plot(), matplotlib.figure.Figure)
    assert "reducer.ratio" in repr(s)


def test_sensitivities_need_second_derivatives_for_local(paper):
    from ifmdh_tf.parameters.params import CorrectionMap

    cmap = CorrectionMap([0.0, 200.0], [0.0, 4e7], [[0.0, 1e-6], [1e-6, 2e-6]])
    p = paper.replace({"pump.correction": cmap})
    s = design_sensitivities(p, 30.0, 80.0, definition="secant")
    assert np.isfinite(s.K_s)
    with pytest.raises(ParameterError, match="second derivatives"):
        design_sensitivities(p, 30.0, 80.0, definition="local")


def test_sensitivities_scalar_errors(paper):
    with pytest.raises(OperatingPointError):
        design_sensitivities(paper, 20.0, 900.0)
    with pytest.raises(ParameterError):
        design_sensitivities(paper, 30.0, 50.0, definition="dynamic")
