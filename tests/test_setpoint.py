"""The steady state at a set output speed: Newton on (x, f_s) against the steady-state solver,
the secant it replaced, and breakdown."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import ifmdh_tf
from ifmdh_tf.closed_loop import setpoint
from ifmdh_tf.closed_loop.controller import steady_frequency
from ifmdh_tf.errors import IfmdhWarning, OperatingPointError

RPM = 30 / math.pi
PAPER = ifmdh_tf.presets.paper()


def _first_guess(p, n):
    return n / setpoint._sync_rpm_per_hz(p) * 1.02


@given(n=st.floats(150.0, 1500.0), T=st.floats(0.0, 200.0))
def test_speed_is_reached_and_agrees_with_the_secant(n, T):
    f, x = setpoint.speed_point(PAPER, n, T, warn=False)
    op = ifmdh_tf.steady_state(PAPER, f, T, warn=False)  # stable (a scalar request checks)
    assert op["n_T_rpm"] == pytest.approx(n, rel=1e-9)
    assert x[4] * RPM == pytest.approx(n, rel=1e-12)
    scale = np.maximum(np.abs(op.x), [1.0, 1.0, 1e-6, 1.0, 1.0, 1e-6, 1e3])
    assert np.max(np.abs(x - op.x) / scale) < 1e-8  # the same steady state
    assert steady_frequency(PAPER, n, T) == f
    f_sec = setpoint._secant(PAPER, n, T, _first_guess(PAPER, n))
    assert f == pytest.approx(f_sec, rel=1e-9)


@given(n=st.floats(200.0, 1400.0), T=st.floats(10.0, 180.0), dn=st.floats(-40.0, 40.0),
       dT=st.floats(-20.0, 20.0))  # fmt: skip
def test_warm_start_from_a_neighbour_gives_the_same_point(n, T, dn, dT):
    f0, x0 = setpoint.speed_point(PAPER, n, T, warn=False)
    warm = setpoint.speed_point(PAPER, n + dn, T + dT, f0=f0, x0=x0, warn=False)
    cold = setpoint.speed_point(PAPER, n + dn, T + dT, warn=False)
    assert warm[0] == pytest.approx(cold[0], rel=1e-11)


def test_fallback_is_the_secant(monkeypatch):
    f = steady_frequency(PAPER, 650.0, 120.0)
    monkeypatch.setattr(setpoint, "_newton", lambda *a, **k: None)
    assert steady_frequency(PAPER, 650.0, 120.0) == pytest.approx(f, rel=1e-10)


def test_first_guess_beyond_breakdown_does_not_stop_newton():
    # 50 rpm under 150 N·m: the synchronous first guess (1.9 Hz) cannot carry the load, so the
    # secant fails at its first step; a stable steady state exists at a higher f_s
    with pytest.raises(OperatingPointError, match="breakdown torque"):
        setpoint._secant(PAPER, 50.0, 150.0, _first_guess(PAPER, 50.0))
    f = steady_frequency(PAPER, 50.0, 150.0)
    op = ifmdh_tf.steady_state(PAPER, f, 150.0, warn=False)
    assert op["n_T_rpm"] == pytest.approx(50.0, rel=1e-9)
    slip = 1 - op.x[0] * PAPER.motor.pole_pairs / (2 * math.pi * f)
    assert 0 < slip < float(ifmdh_tf.numeric.motor_curves.breakdown(PAPER, f)[0])


@pytest.mark.parametrize("n,T", [(700.0, 400.0), (1000.0, 600.0), (1800.0, 250.0)])
def test_beyond_breakdown_raises(n, T):
    # on the bench's drive (field weakening: the breakdown torque falls above f_rated; the
    # relief valve caps the pressure) with the signed load these set points are out of reach;
    # the paper's model (no voltage ceiling, no valve) reaches them
    fw = ifmdh_tf.presets.bench().replace({"load.law": "signed"})
    with pytest.raises(OperatingPointError, match=f"no supply frequency gives n_T = {n:g} rpm "
                       f"at T_l = {T:g} N·m: .*more than its breakdown torque"):  # fmt: skip
        steady_frequency(fw, n, T)


def test_negative_speed_raises():
    with pytest.raises(OperatingPointError, match="positive, finite frequency"):
        steady_frequency(PAPER, -100.0, 50.0)


def test_at_state_is_steady_states_point():
    op = ifmdh_tf.steady_state(PAPER, 30.0, 80.0)
    at = setpoint.at_state(PAPER, 30.0, 80.0, op.x)
    for ch in op:
        assert at[ch] == pytest.approx(op[ch], rel=1e-12, abs=1e-12)
    assert at.breakdown_torque == pytest.approx(op.breakdown_torque, rel=1e-14)


def test_envelope_warning_as_steady_state_gives_it():
    # an overhauling load: the line would cavitate (negative gauge pressure)
    with pytest.warns(IfmdhWarning, match="negative gauge pressure"):
        steady_frequency(PAPER, 700.0, -100.0)
    f, _x = setpoint.speed_point(PAPER, 700.0, -100.0, warn=False)  # and no warning
    assert f > 0
