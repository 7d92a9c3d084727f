"""Closed loop: valid subsystems at any input, the fast path against python-control,
inverter limits, anti-windup, feedforward."""

import math
import warnings

import control as ct
import numpy as np
import pandas as pd
import pytest

import ifmdh_tf
from ifmdh_tf.closed_loop import loop, loopgen
from ifmdh_tf.closed_loop.controller import Controller, steady_frequency
from ifmdh_tf.errors import DataError, ParameterError
from ifmdh_tf.numeric import codegen, motor_curves
from ifmdh_tf.physics import motor

RPM = 30 / math.pi
KP, KI = 0.003, 0.08


# --- valid subsystems everywhere --------------------------------------------------------------
@pytest.mark.parametrize("boost", [0.0, 8.0])
def test_plant_is_finite_for_any_input(paper, boost):
    p = paper.replace({"motor.U_boost": boost})
    b = codegen.bind(p)
    rng = np.random.default_rng(3)
    fs = [0.0, -0.0, 1e-12, -1e-12, -30.0, 0.3, 49.999, 50.0, 75.0, -80.0]
    for f in fs:
        for _ in range(8):
            x = rng.uniform(-200, 200, 7)
            x[[2, 5]] = rng.uniform(-0.3, 0.3, 2)
            x[6] = rng.choice([0.0, -5e6, rng.uniform(-1e7, 1e8)])
            if rng.random() < 0.3:
                x[:] = 0.0
            u = [f, rng.uniform(-300, 300)]
            for val in (b.rhs(0.0, list(x), u, b.p), b.outputs(0.0, x, u).ravel()):
                assert np.all(np.isfinite(val)), (f, x)
            A, B, C, D = b.linear_matrices(0.0, x, u)
            for M in (A, B, C, D):
                assert np.all(np.isfinite(M)), (f, x)
    sys = ifmdh_tf.plant(p)
    assert np.all(np.isfinite(sys.dynamics(0.0, np.zeros(7), np.zeros(2))))
    assert np.all(np.isfinite(sys.output(0.0, np.zeros(7), np.zeros(2))))
    d = ifmdh_tf.block_diagram(p)
    assert np.all(np.isfinite(d.dynamics(0.0, np.zeros(d.nstates), np.zeros(2))))
    assert np.all(np.isfinite(d.output(0.0, np.zeros(d.nstates), np.zeros(2))))


def test_torque_continuous_at_standstill_and_dc_braking(paper):
    p = paper.replace({"motor.U_boost": 8.0})
    m = p.motor
    w = np.linspace(-20.0, 20.0, 81)
    T0 = motor_curves.torque_curve(p, 0.0, w)
    # at f_s = 0 the boost voltage brakes: closed form of the regularised Eq. (1)
    closed = -m.phases * m.U_boost**2 * m.R_r * w / (m.R_s**2 * w**2 + (m.R_r * motor.OMEGA_0) ** 2)
    np.testing.assert_allclose(T0, closed, rtol=1e-12, atol=1e-12)
    # continuous in f_s there, uniformly in ω_e, and bounded near the origin
    prev = np.inf
    for h in (1e-1, 1e-2, 1e-3, 1e-4):
        dev = np.max(np.abs(motor_curves.torque_curve(p, h, w) - T0))
        assert dev < prev
        prev = dev
    assert prev < 1e-2 * np.max(np.abs(T0))
    # odd in (f_s, ω_e): the reversed phase sequence
    for f in (0.2, 5.0, 30.0, 60.0):
        np.testing.assert_allclose(motor_curves.torque_curve(p, -f, -w), -motor_curves.torque_curve(p, f, w),
                                   rtol=1e-13, atol=1e-9)  # fmt: skip


def test_no_boost_torque_vanishes_at_zero_frequency(paper):
    w = np.linspace(-50.0, 50.0, 41)
    assert np.all(motor_curves.torque_curve(paper, 0.0, w) == 0.0)
    assert np.max(np.abs(motor_curves.torque_curve(paper, 1e-4, w))) < 1e-3


@pytest.mark.parametrize("field_weakening", [True, False])
def test_field_weakening_breakdown_closed_form(paper, field_weakening):
    # with field weakening U_s is held at U_rated above f_rated; without it (the paper's
    # model, the paper preset) it keeps rising as U_rated·f_s/f_rated
    p = paper.replace({"motor.field_weakening": field_weakening})
    m = p.motor
    for f in (55.0, 63.0, 80.0):
        X = (m.X_ls + m.X_lr) * f / m.f_rated
        U = m.U_rated if field_weakening else m.U_rated * f / m.f_rated
        closed = m.phases * m.pole_pairs * U**2 / (4 * math.pi * f * (m.R_s + math.hypot(m.R_s, X)))
        assert float(motor_curves.breakdown(p, f)[1]) == pytest.approx(closed, rel=1e-12)
        assert motor.vf_voltage(f, m.U_rated, m.f_rated, field_weakening=field_weakening) == (
            pytest.approx(U, rel=1e-15)
        )


# --- the fast path against python-control -----------------------------------------------------
def _record(t, n_ref, T):
    return pd.DataFrame({"time_s": t, "n_T_ref_rpm": n_ref, "T_l_Nm": T})


def _load_step(t, t0=0.1, T1=50.0, T2=100.0):
    return np.interp(t, [0, t0, t0 + 0.01, t[-1]], [T1, T1, T2, T2])


def _rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(b)))


def _user_loop(sys, out_name="omega_T"):
    """What a user writes: summing junction, gain to rpm, python-control PI."""
    pi = ct.ss(ct.tf([KP, KI], [1, 0]), inputs="e", outputs="f_s", name="pi")
    rpm = ct.ss([], [], [], [[RPM]], inputs=out_name, outputs="n_T", name="rpm")
    err = ct.summing_junction(inputs=["n_T_ref", "-n_T"], output="e", name="err")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        return ct.interconnect([sys, pi, rpm, err], inputs=["n_T_ref", "T_l"],
                               outputs=["n_T", "f_s"])  # fmt: skip


def _compare(cl, x_guess, paper, t, n0, T, ctrl):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        eq = ct.find_operating_point(cl, x_guess, [n0, T[0]], iu=[0, 1])
    assert np.max(np.abs(eq.states - x_guess) / np.maximum(np.abs(x_guess), 1.0)) < 1e-5
    r = ct.input_output_response(cl, t, np.array([np.full_like(t, n0), T]), eq.states,
                                 solve_ivp_kwargs=dict(method="LSODA", rtol=1e-9, atol=1e-9))  # fmt: skip
    out = ifmdh_tf.simulate(paper, _record(t, n0, T), controller=ctrl, rtol=1e-9)
    assert _rel(out["n_T_rpm"], r.outputs[0]) < 1e-4
    assert _rel(out["f_s_Hz"], r.outputs[1]) < 1e-4
    # the run is a real transient, not a constant
    assert np.ptp(out["n_T_rpm"]) > 10.0
    return out


def test_plant_in_users_interconnect_matches_fast_path(paper):
    t = np.linspace(0.0, 0.6, 121)
    n0, T = 700.0, _load_step(t)
    f0 = steady_frequency(paper, n0, T[0])
    x_guess = np.concatenate([ifmdh_tf.steady_state(paper, f0, T[0]).x, [f0 / KI]])
    cl = _user_loop(ifmdh_tf.plant(paper))
    _compare(cl, x_guess, paper, t, n0, T, Controller(K_p=KP, K_i=KI, anti_windup="none"))


def test_diagram_in_users_interconnect_matches_fast_path(paper):
    t = np.linspace(0.0, 0.4, 81)
    n0, T = 700.0, _load_step(t)
    f0 = steady_frequency(paper, n0, T[0])
    diag = ifmdh_tf.block_diagram(paper)
    xd, _u = ifmdh_tf.diagram_state(paper, f0, T[0], diagram=diag)
    cl = _user_loop(diag)
    x_guess = np.concatenate([xd, [f0 / KI]])
    # the diagram has modes at s = 0 (docs/model.md): start from diagram_state, no search
    r = ct.input_output_response(cl, t, np.array([np.full_like(t, n0), T]), x_guess,
                                 solve_ivp_kwargs=dict(method="LSODA", rtol=1e-9, atol=1e-9))  # fmt: skip
    out = ifmdh_tf.simulate(paper, _record(t, n0, T), controller=Controller(K_p=KP, K_i=KI),
                            rtol=1e-9)  # fmt: skip
    assert _rel(out["n_T_rpm"], r.outputs[0]) < 1e-4
    assert _rel(out["f_s_Hz"], r.outputs[1]) < 1e-4


@pytest.mark.parametrize("aw", ["clamp", "back_calculation"])
def test_own_systems_with_limits_match_fast_path(paper, aw):
    p = paper.replace({"inverter.f_min": 5.0, "inverter.f_max": 31.0, "inverter.ramp": 40.0})
    ctrl = Controller(K_p=KP, K_i=KI, anti_windup=aw, T_t=0.5 if aw != "clamp" else None)
    t = np.linspace(0.0, 0.4, 81)
    n0, T = 700.0, _load_step(t, T2=160.0)
    cl = loop.closed_loop_system(p, ctrl)
    x0 = loop.start_state(p, ctrl, n0, T[0])
    r = ct.input_output_response(cl, t, np.array([np.full_like(t, n0), T]), x0,
                                 solve_ivp_kwargs=dict(method="LSODA", rtol=1e-9, atol=1e-9))  # fmt: skip
    res = loop.run_loop(p, _record(t, n0, T), controller=ctrl, rtol=1e-9)
    out = res.to_dataframe()
    i_T, i_f = cl.output_labels.index("omega_T"), cl.output_labels.index("f_s")
    assert _rel(out["n_T_rpm"], r.outputs[i_T] * RPM) < 1e-4
    assert _rel(out["f_s_Hz"], r.outputs[i_f]) < 1e-4
    assert out["f_s_Hz"].max() == pytest.approx(31.0, abs=1e-3)  # the limit was hit
    rates = np.diff(out["f_s_Hz"]) / np.diff(out["time_s"])
    assert rates.max() <= 40.0 * (1 + 1e-6)


# --- the generated loop code is the chain rule of plant and drive --------------------------------
_LIMITS = {
    "none": {},
    "clamp": {"inverter.f_min": 5.0, "inverter.f_max": 31.0},
    "ramp": {"inverter.f_min": 5.0, "inverter.f_max": 31.0, "inverter.ramp": 40.0},
}
_DRIVES = [
    None,
    Controller(K_p=KP, K_i=KI, anti_windup="none"),
    Controller(K_p=KP, K_i=KI, feedforward=True),
    Controller(K_p=KP, K_i=KI, anti_windup="back_calculation", T_t=0.3, feedforward=True),
]
_DRIVES_LIMITED = [*_DRIVES, Controller(K_p=0.02, K_i=0.5, anti_windup="clamp")]


def _composed(b, g, jac_d, k, t, z, w):
    """The loop's right-hand side and Jacobian composed from the plant's generated functions
    and the drive's (drive_code), by the chain rule through f_s."""
    x, xc, (a, T, ff) = z[:7], z[7:], w
    d = g(xc, [a, z[4], ff])
    u = [d[-1], T]
    rhs = np.array(b.rhs(t, x, u, b.p) + d[:-1])
    J = np.zeros((7 + k, 7 + k))
    J[:7, :7] = b.jac_x(t, x, u, b.p)
    bf = np.array(b.jac_u(t, x, u, b.p), float)[:, 0]
    jd = np.array(jac_d(xc, [a, z[4], ff]), float)
    J[:7, 4] += bf * jd[k, k]
    J[:7, 7:] = np.outer(bf, jd[k, :k])
    J[7:, 4] = jd[:k, k]
    J[7:, 7:] = jd[:k, :k]
    return rhs, J, d[-1]


@pytest.mark.parametrize("limits", sorted(_LIMITS))
def test_generated_loop_code_is_the_chain_rule(paper, limits):
    p = paper.replace(_LIMITS[limits])
    rng = np.random.default_rng(11)
    x_ss = ifmdh_tf.steady_state(p, 27.0, 80.0).x
    b = codegen.bind(p)
    for ctrl in _DRIVES_LIMITED if limits != "none" else _DRIVES:
        code, rhs, jac, c, d = loopgen.bound_loop(p, ctrl)
        g, jac_d, names = loop.drive_code(ctrl, p.inverter)
        assert code.states == names
        k = len(names)
        for _ in range(12):
            x = x_ss * rng.uniform(0.8, 1.2, 7)
            # drive states and signals inside and beyond the limits and the ramp's band
            z = [*x.tolist(), *rng.uniform(-20.0, 60.0, k).tolist()]
            w = [rng.uniform(0.0, 1500.0) if ctrl else rng.uniform(0.0, 60.0),
                 rng.uniform(0.0, 200.0), rng.uniform(0.0, 40.0)]  # fmt: skip
            t = rng.uniform(0.0, 5.0)
            if limits == "ramp" and rng.random() < 0.5:  # the ramp generator's linear band
                ff = w[2] if ctrl is not None and ctrl.feedforward else 0.0
                v = w[0] if ctrl is None else ctrl.K_p * (w[0] - RPM * z[4]) + z[7] + ff
                z[-1] = min(max(v, 5.0), 31.0) + rng.uniform(-0.03, 0.03)
            want_f, want_J, want_fs = _composed(b, g, jac_d, k, t, z, w)
            got_f = np.array(rhs(t, z, w, c["rhs"]), float)
            got_J = np.array(jac(t, z, w, c["jac"]), float)
            scale = np.maximum(np.abs(want_f), 1e-9 * np.max(np.abs(want_f)))
            assert np.max(np.abs(got_f - want_f) / scale) < 1e-11, (ctrl, limits)
            rows = np.maximum(np.max(np.abs(want_J), axis=1, keepdims=True), 1e-300)
            assert np.max(np.abs(got_J - want_J) / rows) < 1e-11, (ctrl, limits)
            a = np.array([w[0]])
            fs = code.f_s([[v] for v in z[7:]], [a, np.array([z[4]]), np.array([w[2]])], d)
            assert float(np.ravel(fs)[0]) == pytest.approx(want_fs, rel=1e-14)


def test_loop_code_serves_every_gain_of_a_structure(paper):
    p = paper.replace(_LIMITS["ramp"])
    one = loopgen.bound_loop(p, Controller(K_p=KP, K_i=KI))[0]
    other = loopgen.bound_loop(p.replace({"inverter.f_max": 45.0}), Controller(K_p=0.1, K_i=2.0))[0]
    assert one is other  # gains and limits are values, not new code


# --- inverter in open loop --------------------------------------------------------------------
def test_open_loop_clamp_and_ramp(paper):
    p = paper.replace({"inverter.f_max": 40.0, "inverter.ramp": 20.0})
    t = np.linspace(0.0, 1.5, 301)
    f_cmd = np.where(t < 0.2, 30.0, 45.0)
    out = ifmdh_tf.simulate(p, pd.DataFrame({"time_s": t, "f_s_Hz": f_cmd, "T_l_Nm": 80.0}))
    f = out["f_s_Hz"].to_numpy()
    assert f[0] == pytest.approx(30.0) and f[-1] == pytest.approx(40.0, abs=1e-6)
    # the ramp generator moves at 20 Hz/s: 30 -> 40 Hz takes 0.5 s (+ tau_r to settle)
    # (the command rises between the samples at 0.195 s and 0.2 s; the ramp starts at 0.195 s)
    k = np.searchsorted(t, 0.45)
    assert f[k] == pytest.approx(30.0 + 20.0 * (t[k] - 0.195), abs=0.02)
    # the motor sees what a plain simulation fed that frequency sees
    plain = ifmdh_tf.simulate(paper, pd.DataFrame({"time_s": t, "f_s_Hz": f, "T_l_Nm": 80.0}))
    assert _rel(out["n_T_rpm"], plain["n_T_rpm"]) < 2e-3
    # without ramp limit: a pure clamp of the input
    q = paper.replace({"inverter.f_max": 40.0})
    out2 = ifmdh_tf.simulate(q, pd.DataFrame({"time_s": t, "f_s_Hz": f_cmd, "T_l_Nm": 80.0}))
    np.testing.assert_allclose(out2["f_s_Hz"], np.minimum(f_cmd, 40.0))


# --- anti-windup ------------------------------------------------------------------------------
def _windup_case(paper, aw):
    p = paper.replace({"inverter.f_max": 31.5})
    ctrl = Controller(K_p=KP, K_i=KI, anti_windup=aw, T_t=0.1 if aw == "back_calculation" else None)
    t = np.linspace(0.0, 14.0, 1401)
    # a load the drive cannot carry at 700 rpm within f_max (150 N·m for 3 s), ramped back
    T = np.interp(t, [0, 0.5, 1.5, 4.5, 6.5, 14], [50, 50, 150, 150, 50, 50])
    out = ifmdh_tf.simulate(p, _record(t, 700.0, T), controller=ctrl)
    after = out["time_s"] > 4.5
    return out, float(out["n_T_rpm"][after].max() - 700.0)


def test_anti_windup_reduces_overshoot(paper):
    res = {aw: _windup_case(paper, aw) for aw in ("none", "clamp", "back_calculation")}
    over = {k: v[1] for k, v in res.items()}
    for out, _ in res.values():
        assert out["f_s_Hz"].max() == pytest.approx(31.5, abs=1e-6)  # saturated
        assert out["n_T_rpm"].min() < 640.0  # the set point is out of reach under 150 N·m
    # measured: none 53.9 rpm, clamp 22.8 rpm, back-calculation (T_t = 0.1 s) 22.9 rpm
    assert over["none"] > 45.0  # the wound-up integrator holds f_max after the load falls
    assert over["clamp"] < 0.5 * over["none"]
    assert over["back_calculation"] < 0.5 * over["none"]
    # and the time spent at the limit is shorter with anti-windup
    at_lim = {k: int((v[0]["f_s_Hz"] >= 31.5 - 1e-9).sum()) for k, v in res.items()}
    assert at_lim["clamp"] < 0.6 * at_lim["none"]


# --- feedforward ------------------------------------------------------------------------------
def test_feedforward_inverse_and_effect(paper):
    f = steady_frequency(paper, 650.0, 120.0)
    assert ifmdh_tf.steady_state(paper, f, 120.0)["n_T_rpm"] == pytest.approx(650.0, rel=1e-9)
    t = np.linspace(0.0, 3.0, 301)
    T = np.interp(t, [0, 0.5, 1.5, 3], [50, 50, 150, 150])
    dips = {}
    for ff in (False, True):
        out = ifmdh_tf.simulate(paper, _record(t, 700.0, T),
                                controller=Controller(K_p=KP, K_i=KI, feedforward=ff))  # fmt: skip
        dips[ff] = 700.0 - out["n_T_rpm"].min()
    # the feedforward reacts to the measured load at once: smaller dip
    assert dips[True] < 0.7 * dips[False]


# --- errors -----------------------------------------------------------------------------------
def test_missing_reference_column(paper):
    rec = pd.DataFrame({"time_s": [0.0, 1.0], "f_s_Hz": 30.0, "T_l_Nm": 50.0})
    with pytest.raises(DataError, match="n_T_ref_rpm"):
        ifmdh_tf.simulate(paper, rec, controller=Controller(K_p=KP, K_i=KI))


def test_controller_validation():
    with pytest.raises(ParameterError, match="K_i"):
        Controller(K_p=0.1, K_i=-1.0)
    with pytest.raises(ParameterError, match="T_t"):
        Controller(K_p=0.1, K_i=1.0, anti_windup="back_calculation")
    with pytest.raises(ParameterError, match="unknown controller key 'Kd'"):
        Controller.from_dict({"K_p": 0.1, "K_i": 1.0, "Kd": 2.0})
