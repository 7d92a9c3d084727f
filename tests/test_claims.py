"""The claims of Sections 6 and 8: values unchanged, the page current, the physics right."""

import json
from pathlib import Path

import pytest

from ifmdh_tf.paper.claims import claims_markdown, claims_table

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
    # the printed definition does not give the paper's x4 / x16; the secant gives x4 at
    # ratio 2 (below f_rated), but at ratio 4 the 400 rpm output needs ~63 Hz, where field
    # weakening (U_s held at U_rated) softens the motor: about x12 instead of r²·η = 15.4
    assert not c.loc["ratio2_paper", "holds"] and not c.loc["ratio4_paper", "holds"]
    assert c.loc["ratio2_secant", "holds"] and not c.loc["ratio4_secant", "holds"]
    assert 11.0 < c.loc["ratio4_secant", "computed"] < 13.5
    assert 11.0 < c.loc["ratio4_local", "computed"] < 13.5
    # output/motor gain is r² η exactly (kinematics)
    assert c.loc["output_beats_motor_secant", "computed"] == pytest.approx(16 * 0.96)
