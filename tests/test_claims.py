"""The claims of Sections 6 and 8: values unchanged, the page current, the physics right."""

import json
import math
from pathlib import Path

import pytest

import ifmdh_tf
from ifmdh_tf.paper.claims import claims_markdown, claims_table
from ifmdh_tf.paper.studies import F_MOTOR_STUDY

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def claims():
    return claims_table()


def test_claims_values_unchanged(claims):
    expected = json.loads((ROOT / "tests" / "data" / "claims_expected.json").read_text())
    got = claims.set_index("id")
    assert sorted(got.index) == sorted(expected)
    for cid, e in expected.items():
        assert got.loc[cid, "computed"] == pytest.approx(e["computed"], rel=1e-6, abs=1e-9), cid
        assert bool(got.loc[cid, "holds"]) is e["holds"], cid
        assert got.loc[cid, "definition"] == e["definition"], cid


def test_claims_page_is_current(claims):
    page = (ROOT / "docs" / "claims.md").read_text(encoding="utf-8")
    assert page == claims_markdown(claims), "regenerate with ifmdh_tf.paper.claims.write_claims()"


def test_claims_physics(claims):
    c = claims.set_index("id")
    # the calibrated presets meet the Section 6.3.2 numbers
    for cid in ("drop0_E1", "drop0_E2", "drop200_E1", "drop200_E2"):
        assert c.loc[cid, "holds"]
    # the printed definition does not give the paper's x4 / x16; on the paper's model (no
    # voltage ceiling) the secant and local definitions give x4 at ratio 2 and nearly
    # r²·η = 15.4 at ratio 4, where the 400 rpm output needs ~63 Hz
    assert not c.loc["ratio2_paper", "holds"] and not c.loc["ratio4_paper", "holds"]
    assert c.loc["ratio2_secant", "holds"] and c.loc["ratio4_secant", "holds"]
    for d in ("secant", "local"):
        assert 14.5 < c.loc[f"ratio4_{d}", "computed"] < 16 * 0.96 + 0.1
        assert c.loc[f"ratio4_{d}", "preset"] == "paper"
        # on the bench, field weakening (U_s held at U_rated) softens the motor at 63 Hz:
        # about x12
        assert 11.0 < c.loc[f"ratio4_{d}_bench", "computed"] < 13.5
        assert not c.loc[f"ratio4_{d}_bench", "holds"]
        assert c.loc[f"ratio4_{d}_bench", "preset"] == "bench"
    # output/motor gain is r² η exactly (kinematics)
    assert c.loc["output_beats_motor_secant", "computed"] == pytest.approx(16 * 0.96)


def test_claims_rows_recomputed_independently(claims):
    """A few rows as a reviewer would recompute them: nested brentq on the contract's
    equations (tests/oracle.py), not the package's solver, and the stiffness definitions by hand."""
    import oracle

    c = claims.set_index("id")
    e1, e2, p = ifmdh_tf.presets.e_motor1(), ifmdh_tf.presets.e_motor2(), ifmdh_tf.presets.paper()
    rpm = 30 / math.pi

    def n_T(params, f, T):
        return oracle.steady_brentq(params, f, T)[4] * rpm

    def ideal(params, f):  # ω_sync·i_d·D_p/D_m/r
        w_sync = 2 * math.pi * f / params.motor.pole_pairs
        return w_sync * params.drive.i_d * params.pump.D_p / params.hydraulic_motor.D_m * rpm

    f = F_MOTOR_STUDY
    drops = {(who, T): ideal(q, f) - n_T(q, f, T) for who, q in (("E1", e1), ("E2", e2))
             for T in (0.0, 200.0)}  # fmt: skip
    for (who, T), d in drops.items():
        assert c.loc[f"drop{T:g}_{who}", "computed"] == pytest.approx(d, abs=1e-6)
    diff = (drops["E1", 200.0] - drops["E2", 200.0]) - (drops["E1", 0.0] - drops["E2", 0.0])
    assert c.loc["drop_diff_grows", "computed"] == pytest.approx(diff, abs=1e-6)
    worn = p.replace(
        {"pump.C_pp": 2 * p.pump.C_pp, "hydraulic_motor.C_pm": 2 * p.hydraulic_motor.C_pm}
    )

    def secant(q):  # T_l/(ω_0 − ω_l), N·m/rpm
        return 100.0 / (n_T(q, f, 0.0) - n_T(q, f, 100.0))

    assert c.loc["wear_lowers_stiffness", "computed"] == pytest.approx(
        secant(worn) / secant(p), rel=1e-7
    )
    assert c.loc["wear_lowers_stiffness", "how"] == "tested"
    assert c.loc["drop200_E2", "how"] == "by calibration"
    assert c.loc["breakdown_equal", "how"] == "by construction"
    assert set(c["how"]) == {"tested", "by calibration", "by construction"}
