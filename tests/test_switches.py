"""The model switches: the load law, field weakening, coupling damping; the bench preset."""

import math

import numpy as np
import pandas as pd
import pytest

import ifmdh_tf
from ifmdh_tf import cli
from ifmdh_tf.blocks import hblocks
from ifmdh_tf.closed_loop.controller import Controller
from ifmdh_tf.errors import IfmdhWarning, ParameterError
from ifmdh_tf.numeric import codegen

RPM = 30 / math.pi


@pytest.fixture(scope="module")
def bench():
    return ifmdh_tf.presets.bench()


def _step(T_end, t_end=3.0, f_s=30.0, n=1501):
    t = np.linspace(0.0, t_end, n)
    return pd.DataFrame({"time_s": t, "f_s_Hz": f_s, "T_l_Nm": np.where(t < 0.5, 50.0, T_end)})


# --- the passive load law ------------------------------------------------------------------
def test_passive_load_5000Nm_step_stalls_at_the_relief_pressure(bench):
    """The bench's load brakes: a 5000 N·m step stalls the motor and the valve holds the line.

    The pressure ends within 5 % of what the valve sets (P_crack + Q_r/K, the pressure at which
    it passes the flow the stalled motor no longer takes) and of P_crack.  The load shaft
    stops (never backwards by more than the brake's speed scale ω_s); with the paper's
    undamped couplings the hydraulic motor's shaft rings on the load coupling against the held
    load (K_m on J_m, ~23 Hz), around zero speed and dying out slowly, instead of being driven
    backwards as with the signed law; with the bench's coupling damping it stalls at once.
    """
    t_end = 3.0
    undamped = bench.replace({"coupling_pump.C_p": 0.0, "coupling_load.C_m": 0.0})
    with pytest.warns(IfmdhWarning):
        res = ifmdh_tf.simulation.fast_path.run(undamped, _step(5000.0, t_end, n=3001))
    ch = res.channels()
    rv = bench.relief_valve
    q_r = (ch["q_p_Lmin"][-1] - ch["q_m_Lmin"][-1]) / 6e4
    p_set = (rv.P_crack + q_r / rv.K) * 1e-6
    assert abs(ch["p_MPa"][-1] - p_set) < 0.05 * p_set
    assert abs(ch["p_MPa"].max() - p_set) < 0.05 * p_set  # no overshoot past the valve
    assert abs(ch["p_MPa"][-1] - rv.P_crack * 1e-6) < 0.05 * rv.P_crack * 1e-6
    w_s = bench.load.omega_s
    assert ch["n_T_rpm"].min() > -w_s * RPM and abs(ch["n_T_rpm"][-1]) < w_s * RPM
    t = res.t
    amp = []
    for a in np.arange(0.5, t_end, 0.5):
        win = (t >= a) & (t < a + 0.5)
        assert abs(ch["n_m_rpm"][win].mean()) < 10.0  # stalled on average (from 709 rpm)
        amp.append(np.abs(ch["n_m_rpm"][win]).max())
    assert np.all(np.diff(amp) < 0) and amp[-1] < 0.2 * amp[0]  # the ringing dies out
    # with coupling damping the motor stalls at once
    damped = undamped.replace({"coupling_load.C_m": 1.0})
    with pytest.warns(IfmdhWarning):
        ch = ifmdh_tf.simulation.fast_path.run(damped, _step(5000.0, 2.0, n=1001)).channels()
    assert np.abs(ch["n_m_rpm"][500:]).max() < 10.0


def test_signed_load_5000Nm_step_reverses_the_motor(bench):
    """The same step with the paper's signed law drives the motor backwards (the filed case)."""
    signed = bench.replace({"load.law": "signed"})
    with pytest.warns(IfmdhWarning):
        res = ifmdh_tf.simulation.fast_path.run(signed, _step(5000.0, 1.0, n=501))
    assert res.channels()["n_T_rpm"][-1] < -1000.0
    assert "reversed" in {e.kind for e in res.excursions}


def test_passive_law_in_the_model_matches_the_oracle(bench):
    import oracle

    b = codegen.bind(bench)
    rng = np.random.default_rng(3)
    for _ in range(5):
        x = [90.0, 73.0, 0.05, 74.0, rng.uniform(-2.0, 2.0), 0.2, 20e6]
        u = [30.0, rng.uniform(0.0, 500.0)]
        np.testing.assert_allclose(b.rhs(0.0, x, u, b.p), oracle.rhs(bench, 0.0, x, u),
                                   rtol=1e-12, atol=1e-9)  # fmt: skip
    # passive: the load torque is odd in ω_T and never larger than T_l (the load coupling's
    # damping, which the bench has, left out of this closed form)
    b = codegen.bind(bench.replace({"coupling_load.C_m": 0.0}))
    x = [90.0, 73.0, 0.0, 74.0, -1.0, 0.0, 20e6]
    dw = b.rhs(0.0, x, [30.0, 400.0], b.p)[4]
    assert dw == pytest.approx(400.0 * math.tanh(2.0) / bench.load.J_T - bench.load.B_T * -1.0
                               / bench.load.J_T, rel=1e-12)  # fmt: skip


def test_passive_steady_state_equals_signed_at_speed(bench):
    """Far from standstill tanh(ω_T/ω_s) = 1: the brake loads the shaft with T_l."""
    passive = ifmdh_tf.steady_state(bench, 30.0, 150.0)
    signed = ifmdh_tf.steady_state(bench.replace({"load.law": "signed"}), 30.0, 150.0)
    assert passive["n_T_rpm"] == pytest.approx(signed["n_T_rpm"], rel=1e-12)


# --- field weakening ------------------------------------------------------------------------
@pytest.mark.parametrize("f_s", [40.0, 63.0])
def test_without_field_weakening_U_s_keeps_rising(paper, f_s):
    """T_e of the model against Eq. (1) by hand with U_s = U_rated·f_s/f_rated (paper) and
    U_s = min(that, U_rated) (field weakening on)."""
    m = paper.motor
    w_sync = 2 * math.pi * f_s / m.pole_pairs
    w_e = 0.97 * w_sync
    S = (w_sync - w_e) / w_sync
    X = (m.X_ls + m.X_lr) * f_s / m.f_rated

    def eq1(U):
        return (
            m.phases
            * m.pole_pairs
            * U**2
            * (m.R_r / S)
            / (2 * math.pi * f_s * ((m.R_s + m.R_r / S) ** 2 + X**2))
        )

    U_lin = m.U_rated * f_s / m.f_rated
    x = [w_e, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    for fw, U in ((False, U_lin), (True, min(U_lin, m.U_rated))):
        p = paper.replace({"motor.field_weakening": fw})
        T_e = codegen.bind(p).outputs(0.0, x, [f_s, 0.0])[5]
        assert float(T_e) == pytest.approx(eq1(U), rel=1e-10)
    assert paper.motor.field_weakening is False  # the paper's model
    if f_s > m.f_rated:  # above f_rated the two differ by (f_s/f_rated)²
        on = codegen.bind(paper.replace({"motor.field_weakening": True})).outputs(
            0.0, x, [f_s, 0.0])[5]  # fmt: skip
        off = codegen.bind(paper).outputs(0.0, x, [f_s, 0.0])[5]
        assert float(off / on) == pytest.approx((f_s / m.f_rated) ** 2, rel=1e-12)


# --- coupling damping -----------------------------------------------------------------------
def _coupling_mode(params):
    """The eigenvalue of the linearisation nearest the load coupling's two-inertia mode."""
    lin = ifmdh_tf.linearize(params, 30.0, 100.0)
    ev = np.linalg.eigvals(lin.A)
    J = params.hydraulic_motor.J_m * params.load.J_T / (params.hydraulic_motor.J_m
                                                        + params.load.J_T)  # fmt: skip
    w_n = math.sqrt(params.coupling_load.K / J)
    return ev[np.argmin(np.abs(ev.imag - w_n))], J


def test_coupling_damping_damps_the_coupling_mode(paper):
    """Two inertias on a spring K with a damper C: each added N·m·s/rad adds C/(2·J_eq) to the
    mode's decay rate (J_eq = J_m·J_T/(J_m + J_T)); the plant's linearisation follows."""
    rates = []
    for C in (0.0, 0.5, 1.0, 2.0):
        lam, J = _coupling_mode(paper.replace({"coupling_load.C_m": C}))
        rates.append(-lam.real)
    assert np.all(np.diff(rates) > 0)
    for C, r in zip((0.5, 1.0, 2.0), rates[1:], strict=True):
        assert r - rates[0] == pytest.approx(C / (2 * J), rel=0.05)


def test_coupling_damping_in_the_model_matches_the_oracle(paper):
    import oracle

    p = paper.replace({"coupling_pump.C_p": 3.0, "coupling_load.C_m": 2.0})
    b = codegen.bind(p)
    x = [90.0, 73.0, 0.05, 74.0, 71.0, 0.2, 20e6]
    u = [30.0, 100.0]
    np.testing.assert_allclose(b.rhs(0.0, x, u, b.p), oracle.rhs(p, 0.0, x, u), rtol=1e-12)
    np.testing.assert_allclose(b.outputs(0.0, x, u), oracle.outputs(p, 0.0, x, u), rtol=1e-12)
    # the steady state does not depend on the damping (no twist rate at rest)
    a = ifmdh_tf.steady_state(p, 30.0, 100.0)
    z = ifmdh_tf.steady_state(paper, 30.0, 100.0)
    np.testing.assert_allclose(a.x, z.x, rtol=1e-10)


# --- the diagram refuses what the paper's H-blocks cannot represent -------------------------
@pytest.mark.parametrize(
    "change,key",
    [({"load.law": "passive"}, "load.law"), ({"coupling_pump.C_p": 1.0}, "coupling_pump.C_p"),
     ({"coupling_load.C_m": 1.0}, "coupling_load.C_m")],
)  # fmt: skip
def test_diagram_refuses_what_its_blocks_lack(paper, change, key):
    with pytest.raises(ParameterError, match=key.replace(".", r"\.")):
        ifmdh_tf.block_diagram(paper.replace(change))
    with pytest.raises(ParameterError, match=key.replace(".", r"\.")):
        hblocks.transfer_function(paper.replace(change), "H42")


# --- presets, files, the command line --------------------------------------------------------
def test_presets_paper_and_bench(paper, bench):
    assert (paper.motor.field_weakening, paper.load.law) == (False, "signed")
    assert paper.relief_valve is None and paper.inverter.f_max == 70.0
    assert (bench.motor.field_weakening, bench.load.law) == (True, "passive")
    assert bench.relief_valve is not None and bench.limits is not None
    assert ifmdh_tf.presets.e_motor1() == paper
    prov = ifmdh_tf.presets.provenance("bench")
    for key in ("load.law", "motor.field_weakening", "inverter.ramp", "load.omega_s"):
        assert prov[key]["note"], key


def test_switches_round_trip_exactly(bench, tmp_path):
    p = bench.replace({"coupling_pump.C_p": 2.5, "load.omega_s": 0.3})
    back = ifmdh_tf.load_params(ifmdh_tf.save_params(p, tmp_path / "b.toml"))
    assert back == p and back.load.law == "passive" and back.motor.field_weakening is True
    text = (tmp_path / "b.toml").read_text()
    assert 'law = "passive"' in text and "field_weakening = true" in text


@pytest.mark.parametrize(
    "line,key",
    [('law = "passiv"', "load.law"), ("field_weakening = 1", "motor.field_weakening"),
     ("omega_s = -0.5", "load.omega_s"), ("C_m = -1.0", "coupling_load.C_m")],
)  # fmt: skip
def test_bad_switch_values_one_line_exit_2(tmp_path, capsys, line, key):
    section = {"load.law": "load", "motor.field_weakening": "motor", "load.omega_s": "load",
               "coupling_load.C_m": "coupling_load"}[key]  # fmt: skip
    path = ifmdh_tf.save_params(ifmdh_tf.presets.paper(), tmp_path / "p.toml")
    text = path.read_text()
    name = line.split(" = ")[0]
    lines = [ln for ln in text.splitlines() if not ln.startswith(f"{name} = ")]
    at = lines.index(f"[{section}]")
    lines.insert(at + 1, line)
    path.write_text("\n".join(lines) + "\n")
    code = cli.main(["steady", "--params", str(path), "--f-s", "30", "--T-l", "50"])
    err = capsys.readouterr().err
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and f"'{key}'" in err
    if key == "load.law":
        assert '"signed"' in err and '"passive"' in err


def test_cli_takes_the_bench_preset(capsys):
    code = cli.main(["steady", "--params", "bench", "--f-s", "63", "--T-l", "50"])
    out = capsys.readouterr().out
    assert code == 0 and "n_T_rpm" in out


# --- the inverter of the paper preset and the open loop -------------------------------------
def test_open_loop_inside_the_limits_takes_x0_and_method(paper):
    t = np.linspace(0.0, 0.4, 41)
    rec = pd.DataFrame({"time_s": t, "f_s_Hz": 30.0, "T_l_Nm": np.where(t < 0.1, 50.0, 80.0)})
    x0 = ifmdh_tf.steady_state(paper, 30.0, 50.0).x
    a = ifmdh_tf.simulate(paper, rec, x0=x0, method="BDF", rtol=1e-8)
    b = ifmdh_tf.simulate(paper.replace({"inverter": None}), rec, x0=x0, method="BDF", rtol=1e-8)
    pd.testing.assert_frame_equal(a, b)  # the inverter passes the record unchanged
    # beyond f_max the limits act: the motor is fed 70 Hz, and x0 is refused there
    hi = rec.assign(f_s_Hz=np.where(t < 0.1, 30.0, 90.0))
    out = ifmdh_tf.simulate(paper, hi)
    assert out["f_s_Hz"].max() == pytest.approx(70.0)
    with pytest.raises(ParameterError, match="leaves the \\[inverter\\] limits"):
        ifmdh_tf.simulate(paper, hi, x0=x0)


def test_anti_windup_without_limits_is_refused(paper):
    t = np.linspace(0.0, 0.2, 21)
    rec = pd.DataFrame({"time_s": t, "n_T_ref_rpm": 700.0, "T_l_Nm": 50.0})
    free = paper.replace({"inverter": None})
    with pytest.raises(ParameterError, match="'anti_windup' = 'clamp' needs a finite limit"):
        ifmdh_tf.simulate(free, rec, controller=Controller(K_p=0.003, K_i=0.08))
    out = ifmdh_tf.simulate(free, rec, controller=Controller(K_p=0.003, K_i=0.08,
                                                            anti_windup="none"))  # fmt: skip
    assert len(out) == t.size
