"""Eq. (1): the regularised form equals the printed one; breakdown slip and torque."""

import math

import numpy as np
import pytest
import sympy as sp

from ifmdh_tf.numeric import motor_curves
from ifmdh_tf.physics import motor


def test_regular_form_equals_printed_eq1():
    S, f, m, n, Rs, Rr, U, X = sp.symbols("S f m n R_s R_r U X", positive=True)
    a = motor.torque_of_slip(S, f, m, n, Rs, Rr, U, X)
    b = motor.torque_as_printed(S, f, m, n, Rs, Rr, U, X)
    assert sp.simplify(a - b) == 0


def test_zero_torque_at_synchronous_speed(paper):
    for f in (5.0, 27.74, 50.0):
        w_sync = 2 * math.pi * f / paper.motor.pole_pairs
        assert motor_curves.torque_curve(paper, f, w_sync) == 0.0
        # motoring below, generating above synchronous speed
        assert motor_curves.torque_curve(paper, f, 0.99 * w_sync) > 0
        assert motor_curves.torque_curve(paper, f, 1.01 * w_sync) < 0


def test_breakdown_is_the_maximum_of_the_curve(paper):
    for f in (10.0, 27.74, 50.0):
        s_max, t_max = motor_curves.breakdown(paper, f)
        w_sync = 2 * math.pi * f / paper.motor.pole_pairs
        slips = np.linspace(1e-4, 2.0 * float(s_max), 200001)
        T = motor_curves.torque_curve(paper, f, w_sync * (1 - slips))
        k = int(np.argmax(T))
        assert slips[k] == pytest.approx(float(s_max), abs=2e-5 * float(s_max))
        assert T[k] == pytest.approx(float(t_max), rel=1e-9)


def test_breakdown_closed_form_and_independent_of_rotor_resistance(paper):
    m = paper.motor
    f = 27.74
    X = (m.X_ls + m.X_lr) * f / m.f_rated
    s_max, t_max = motor_curves.breakdown(paper, f)
    assert float(s_max) == pytest.approx(m.R_r / math.hypot(m.R_s, X), rel=1e-14)
    U = m.U_rated * f / m.f_rated
    closed = m.phases * m.pole_pairs * U**2 / (4 * math.pi * f * (m.R_s + math.hypot(m.R_s, X)))
    assert float(t_max) == pytest.approx(closed, rel=1e-13)
    q = paper.replace({"motor.R_r": 2 * m.R_r})
    assert float(motor_curves.breakdown(q, f)[1]) == pytest.approx(float(t_max), rel=1e-13)


def test_vf_voltage_and_boost():
    assert motor.vf_voltage(25.0, 230.0, 50.0) == 115.0
    assert motor.vf_voltage(0.0, 230.0, 50.0, 10.0) == 10.0
    assert motor.vf_voltage(50.0, 230.0, 50.0, 10.0) == 230.0
