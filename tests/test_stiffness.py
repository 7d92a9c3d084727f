"""Speed stiffness: definitions, studies, design sensitivities, claims table, CLI.

The oracles are independent of the implicit-function code under test: finite
differences of steady states, the integral identity between the secant and the
local stiffness, hand-typed Eqs. (20)-(22), the kinematics of the reducer and the
high-frequency (inertia) limit of the dynamic stiffness.
"""

import json
import math
from pathlib import Path

import matplotlib.figure
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import ifmdh_tf
from ifmdh_tf.analysis import stiffness as S
from ifmdh_tf.cli import main
from ifmdh_tf.errors import OperatingPointError, ParameterError

RPM = 30 / math.pi
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def geared(paper):
    return paper.replace({"reducer.ratio": 2.5, "reducer.efficiency": 0.93})


def _speed(params, f, T, side="output"):
    op = ifmdh_tf.steady_state(params, f, T)
    return op["n_T_rpm"] if side == "output" else op["n_m_rpm"]


# --- definitions ----------------------------------------------------------------------------
@pytest.mark.parametrize("side", ["output", "motor"])
@pytest.mark.parametrize("T", [0.0, 80.0, 190.0])
def test_local_matches_finite_difference_of_steady_states(geared, side, T):
    h = 1e-3
    scale = 1.0 if side == "output" else 1 / (2.5 * 0.93)
    dn = _speed(geared, 31.0, T + h, side) - _speed(geared, 31.0, T - h, side)
    fd = -(2 * h * scale) / dn  # N·m/rpm
    k = float(S.speed_stiffness(geared, 31.0, T, definition="local", side=side))
    assert k == pytest.approx(fd, rel=2e-7)  # ~7 digits: limited by the difference


@pytest.mark.parametrize("side", ["output", "motor"])
def test_secant_and_paper_match_hand_typed_definitions(geared, side):
    p = geared
    f, T = 36.0, 120.0
    op, op0 = ifmdh_tf.steady_state(p, f, T), ifmdh_tf.steady_state(p, f, 0.0)
    r, eta = p.reducer.ratio, p.reducer.efficiency
    key = "n_T_rpm" if side == "output" else "n_m_rpm"
    torque = T if side == "output" else T / (r * eta)
    secant = torque / (op0[key] - op[key])
    # Eqs. (20)-(22) as printed: i_l = 1/r on the output side, 1 on the motor side
    i_l = 1 / r if side == "output" else 1.0
    ratio = p.drive.i_d * (p.pump.D_p / p.hydraulic_motor.D_m) * i_l
    n_ideal = 60 * f / p.motor.pole_pairs * ratio  # rpm
    paper = (torque + op0["T_e_Nm"] * ratio) / (n_ideal - op[key])
    ks = S.speed_stiffness(p, f, T, definition="secant", side=side)
    kp = S.speed_stiffness(p, f, T, definition="paper", side=side)
    assert float(ks) == pytest.approx(secant, rel=1e-10)
    assert float(kp) == pytest.approx(paper, rel=1e-10)
    assert ks.drop_rpm == pytest.approx(op0[key] - op[key], rel=1e-10)
    assert kp.drop_rpm == pytest.approx(n_ideal - op[key], rel=1e-10)


def test_secant_is_the_load_average_of_the_local_compliance(paper):
    # ω_0 − ω(T) = ∫_0^T dT'/K_local(T')  =>  T/K_secant = that integral (Gauss-Legendre)
    f, T = 33.0, 170.0
    x, w = np.polynomial.legendre.leggauss(12)
    kl = S.speed_stiffness(paper, f, 0.5 * T * (x + 1), definition="local").value
    integral = 0.5 * T * np.sum(w / kl)
    ks = float(S.speed_stiffness(paper, f, T, definition="secant"))
    assert T / ks == pytest.approx(integral, rel=1e-11)


def test_reducer_kinematics_relate_the_two_sides(geared):
    # ω_T = ω_m/r and T_motor = T_l/(r η): K_output = r² η K_motor, exactly
    r, eta = 2.5, 0.93
    T = np.array([20.0, 90.0, 160.0])
    for d in ("secant", "local"):
        ko = S.speed_stiffness(geared, 29.0, T, definition=d, side="output").value
        km = S.speed_stiffness(geared, 29.0, T, definition=d, side="motor").value
        np.testing.assert_allclose(ko, r**2 * eta * km, rtol=1e-12)


def test_without_reducer_both_sides_agree(paper):
    T = np.array([0.0, 60.0, 150.0])
    for d in ("paper", "secant", "local"):
        np.testing.assert_allclose(
            S.speed_stiffness(paper, 40.0, T, definition=d, side="output").value,
            S.speed_stiffness(paper, 40.0, T, definition=d, side="motor").value,
            rtol=1e-12,
        )


def test_secant_at_zero_load_is_the_local_limit(paper):
    k0 = S.speed_stiffness(paper, 27.74, 0.0, definition="secant")
    kl = S.speed_stiffness(paper, 27.74, 0.0, definition="local")
    assert float(k0) == float(kl)
    # and the secant approaches it continuously
    k_small = float(S.speed_stiffness(paper, 27.74, 1e-2, definition="secant"))
    assert k_small == pytest.approx(float(kl), rel=1e-4)
    assert np.isfinite(float(k0))


def test_dynamic_stiffness_limits(paper, geared):
    f, T = 30.0, 110.0
    kl = float(S.speed_stiffness(paper, f, T, definition="local"))
    kd = S.speed_stiffness(paper, f, T, definition="dynamic", omega=[1e-7, 1e5])
    assert kd.shape == (2,)
    assert kd[0].real == pytest.approx(kl, rel=1e-7)
    assert abs(kd[0].imag) < 1e-6 * kl
    # far above the coupling resonance only the load inertia resists: K ≈ jωJ_T + B_T
    w = 1e5
    expected = (1j * w * paper.load.J_T + paper.load.B_T) / RPM
    assert kd[1] == pytest.approx(expected, rel=1e-4)
    # the motor-side dynamic stiffness at ω → 0 is the motor-side local stiffness
    km = float(S.speed_stiffness(geared, f, T, definition="local", side="motor"))
    kdm = S.speed_stiffness(geared, f, T, definition="dynamic", side="motor", omega=[1e-7])
    assert kdm[0].real == pytest.approx(km, rel=1e-7)


def test_vectorised_equals_pointwise(paper):
    f = np.array([[18.0], [33.0], [47.0]])
    T = np.array([0.0, 75.0, 180.0])
    for d in ("paper", "secant", "local"):
        ks = S.speed_stiffness(paper, f, T, definition=d)
        assert ks.shape == (3, 3)
        for i in range(3):
            for j in range(3):
                one = S.speed_stiffness(paper, float(f[i, 0]), float(T[j]), definition=d)
                assert ks.value[i, j] == pytest.approx(float(one), rel=1e-12)


def test_no_steady_state_scalar_raises_array_is_nan(paper):
    with pytest.raises(OperatingPointError, match="breakdown torque"):
        S.speed_stiffness(paper, 20.0, 900.0, definition="secant")
    ks = S.speed_stiffness(paper, 20.0, [50.0, 900.0], definition="secant")
    assert np.isfinite(ks.value[0]) and np.isnan(ks.value[1])
    assert ks.reason[0] == "" and "breakdown" in ks.reason[1]
    assert list(ks.ok) == [True, False]


def test_bad_options_are_parameter_errors(paper):
    with pytest.raises(ParameterError, match="definition"):
        S.speed_stiffness(paper, 30.0, 50.0, definition="tangent")
    with pytest.raises(ParameterError, match="side"):
        S.speed_stiffness(paper, 30.0, 50.0, definition="secant", side="pump")


def test_result_object(paper):
    ks = S.speed_stiffness(paper, 27.74, [0.0, 100.0, 200.0], definition="secant")
    assert ks.unit == "N·m/rpm"
    assert np.all(ks > 0) and (ks * 2).shape == (3,)
    df = ks.to_dataframe()
    assert list(df.columns[:3]) == ["f_s_Hz", "T_l_Nm", "K_s_secant"]
    json.dumps(ks.to_dict())
    assert "secant/output" in repr(ks)
    assert isinstance(ks.plot(), matplotlib.figure.Figure)
    kd = S.speed_stiffness(paper, 27.74, 100.0, definition="dynamic", omega=[1.0, 10.0])
    assert len(kd.to_dataframe()) == 2
    json.dumps(kd.to_dict())
    assert isinstance(kd.plot(), matplotlib.figure.Figure)


@given(f=st.floats(15.0, 50.0), T=st.floats(5.0, 200.0))
def test_secant_between_local_values(f, T):
    # the drop is convex in the load (the local stiffness falls with load), so the
    # secant lies between the local stiffness at the load and at no load
    p = ifmdh_tf.presets.paper()
    k = S.speed_stiffness(p, f, [0.0, T], definition="local").value
    ks = float(S.speed_stiffness(p, f, T, definition="secant"))
    assert k[1] <= ks * (1 + 1e-12) and ks <= k[0] * (1 + 1e-12)


# --- CLI ------------------------------------------------------------------------------------------
def test_cli_stiffness_json(capsys, paper):
    rc = main(["stiffness", "--params", "paper", "--f-s", "27.74", "--T-l", "0,100,200",
               "--definition", "secant", "--json"])  # fmt: skip
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    assert d["unit"] == "N·m/rpm" and d["definition"] == "secant" and d["side"] == "output"
    expected = S.speed_stiffness(paper, 27.74, [0.0, 100.0, 200.0], definition="secant").value
    assert d["K_s"] == pytest.approx(list(expected))


def test_cli_stiffness_text_and_motor_side(capsys, paper):
    rc = main(["stiffness", "--params", "paper", "--f-s", "30", "--T-l", "50",
               "--definition", "paper", "--side", "motor"])  # fmt: skip
    assert rc == 0
    out = capsys.readouterr().out.splitlines()
    assert "paper, motor side" in out[0]
    k = float(out[2].split()[1])
    assert k == pytest.approx(
        float(S.speed_stiffness(paper, 30.0, 50.0, definition="paper", side="motor")), rel=1e-5
    )


def test_cli_stiffness_error_is_one_line(capsys):
    rc = main(["stiffness", "--params", "paper", "--f-s", "20", "--T-l", "50,900",
               "--definition", "local"])  # fmt: skip
    assert rc == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "T_l = 900" in err[0] and "breakdown" in err[0]
