"""What the loop's limits and the load law refuse or clamp: a brake's negative torque, a set
speed beyond the inverter's f_max, the bench's coupling damping after an overload."""

import warnings

import numpy as np
import pandas as pd
import pytest

import ifmdh_tf
from ifmdh_tf.cli import main
from ifmdh_tf.closed_loop.controller import Controller, steady_frequency
from ifmdh_tf.errors import IfmdhWarning, ParameterError


@pytest.fixture(scope="module")
def bench():
    return ifmdh_tf.presets.get("bench")


# --- the passive load law: a brake takes T_l >= 0 ---------------------------------------------
def test_passive_law_refuses_a_negative_torque(bench):
    with pytest.raises(ParameterError, match=r'T_l = -5 N·m is negative, but load.law = "passive"'):
        ifmdh_tf.steady_state(bench, 30.0, -5.0)
    with pytest.raises(ParameterError, match="T_l = -20 N·m is negative"):
        ifmdh_tf.steady_state(bench, 30.0, np.array([10.0, -20.0, -5.0]))
    t = np.linspace(0.0, 0.2, 21)
    open_rec = pd.DataFrame({"time_s": t, "f_s_Hz": 30.0, "T_l_Nm": np.where(t < 0.1, 50.0, -1.0)})
    with pytest.raises(ParameterError, match="T_l_Nm = -1 N·m is negative"):
        ifmdh_tf.simulate(bench, open_rec)
    closed = pd.DataFrame(
        {"time_s": t, "n_T_ref_rpm": 600.0, "T_l_Nm": np.where(t < 0.1, 50.0, -1.0)}
    )
    with pytest.raises(ParameterError, match="T_l_Nm = -1 N·m is negative"):
        ifmdh_tf.simulate(bench, closed, controller=Controller(K_p=0.003, K_i=0.08))
    # the signed law (the paper's) takes either sign; the passive law takes zero
    signed = bench.replace({"load.law": "signed"})
    assert ifmdh_tf.steady_state(signed, 30.0, -5.0)["n_T_rpm"] > 0
    assert ifmdh_tf.steady_state(bench, 30.0, 0.0)["n_T_rpm"] > 0


def test_cli_refuses_a_negative_brake_torque(capsys):
    rc = main(["steady", "--params", "bench", "--f-s", "30", "--T-l", "-5"])
    err = capsys.readouterr().err
    assert rc == 2 and 'load.law = "passive"' in err and len(err.strip().splitlines()) == 1, err


# --- a set speed beyond the inverter's limit --------------------------------------------------
def test_steady_frequency_beyond_f_max_is_the_clamped_answer_with_a_note(paper):
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        f = steady_frequency(paper, 3000.0, 100.0)
    notes = [str(x.message) for x in w if issubclass(x.category, IfmdhWarning)
             and "beyond inverter.f_max" in str(x.message)]  # fmt: skip
    assert f == paper.inverter.f_max and len(notes) == 1, [str(x.message) for x in w]
    with warnings.catch_warnings():  # the envelope's excursions at that frequency
        warnings.simplefilter("ignore", IfmdhWarning)
        need = steady_frequency(paper, 3000.0, 100.0, limits=False)
    assert need > 100.0  # what it would take without the limit
    reached = float(ifmdh_tf.steady_state(paper, f, 100.0)["n_T_rpm"])
    assert f"needs f_s = {need:.5g} Hz" in notes[0] and f"n_T = {reached:.5g} rpm" in notes[0]
    # no other warning: the envelope's excursions at the unreachable 123 Hz are not the answer
    assert all("beyond inverter" in str(x.message) for x in w)
    # within the limits: the unclamped answer, silently
    with warnings.catch_warnings():
        warnings.simplefilter("error", IfmdhWarning)
        assert steady_frequency(paper, 700.0, 100.0) < paper.inverter.f_max


def test_closed_loop_settles_where_steady_frequency_says(paper):
    """The same answer as the loop: a PI asked for 3000 rpm holds f_max and the speed there."""
    t = np.linspace(0.0, 6.0, 601)
    rec = pd.DataFrame({"time_s": t, "n_T_ref_rpm": np.where(t < 0.5, 1200.0, 3000.0),
                        "T_l_Nm": 100.0})  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IfmdhWarning)
        out = ifmdh_tf.simulate(paper, rec, controller=Controller(K_p=0.003, K_i=0.08))
        f = steady_frequency(paper, 3000.0, 100.0)
    n_max = float(ifmdh_tf.steady_state(paper, f, 100.0)["n_T_rpm"])
    assert out["f_s_Hz"].iloc[-1] == pytest.approx(f, abs=1e-9) and f == paper.inverter.f_max
    assert out["n_T_rpm"].iloc[-1] == pytest.approx(n_max, rel=1e-4)


# --- linearize --controller: the margins of the exact sampled loop ------------------------------
@pytest.mark.parametrize("T", [0.001, 0.02])
def test_linearize_margins_of_a_sampled_controller_are_the_sampled_loops(
    paper, tmp_path, capsys, T
):
    """The margins ``linearize --controller`` prints for a sampled PI are those of the loop
    python-control builds from ``c2d`` (zero-order hold) and the discrete PI: abs(L) = 1 at
    the crossover, L real and negative at the phase crossover, to rtol 1e-6."""
    import json

    import control as ct

    c = tmp_path / "pi.toml"
    c.write_text(f"[controller]\nK_p = 0.003\nK_i = 0.08\nsample_time = {T}\n")
    assert main(["linearize", "--params", "paper", "--f-s", "30", "--T-l", "100", "--json",
                 "--controller", str(c)]) == 0  # fmt: skip
    m = json.loads(capsys.readouterr().out)["margins"]
    G = ct.ss(ifmdh_tf.linearize(paper, 30.0, 100.0, units="engineering")["n_T_rpm", "f_s"])
    # x_i[k+1] = x_i[k] + K_i·T·e[k]: C(z) = K_p + K_i·T/(z − 1); state space throughout (the
    # transfer-function form loses six digits at 1 ms, its poles crowding z = 1)
    C = ct.ss(ct.tf([0.003, 0.08 * T - 0.003], [1.0, -1.0], T))
    L = ct.series(C, ct.c2d(G, T, "zoh"))

    def at(w):
        return complex(L(np.exp(1j * w * T)))

    Lc = at(m["crossover_rad_s"])
    assert abs(Lc) == pytest.approx(1.0, rel=1e-6)
    pm = np.remainder(np.degrees(np.angle(Lc)), 360.0) - 180.0
    assert m["phase_margin_deg"] == pytest.approx(pm, rel=1e-6)
    L180 = at(m["phase_crossover_rad_s"])
    assert abs(L180.imag) < 1e-6 * abs(L180) and L180.real < 0
    assert m["gain_margin"] == pytest.approx(1.0 / abs(L180), rel=1e-6)
    assert m["stable"] == bool(np.all(np.abs(ct.feedback(L, 1).poles()) < 1))
    # the hold's delay is in: the continuous PI's margins differ
    cont = ifmdh_tf.closed_loop.design.margins(paper, Controller(K_p=0.003, K_i=0.08), 30.0, 100.0)
    assert abs(cont.gain_margin / m["gain_margin"] - 1) > 1e-4


# --- the bench's couplings after an overload: physical ringing, damped ------------------------
def test_bench_overload_ring_is_physical_and_damped(bench):
    """A 50 → 5000 N·m step on the bench's brake stalls the load in a millisecond; the
    hydraulic motor, wound up against the coupling, swings back through zero speed (the
    envelope's 'reversed' is that swing).  With the paper's undamped springs the swing rang
    for seconds (a damping ratio of 0.002: physical, the same at two tolerances); the bench's
    couplings damp it (ζ ≈ 0.065 running, 0.04 against the held load) within a second."""
    from ifmdh_tf.closed_loop.commands import linearize_report

    t = np.linspace(0.0, 2.0, 2001)
    rec = pd.DataFrame({"time_s": t, "f_s_Hz": 30.0, "T_l_Nm": np.where(t < 0.5, 50.0, 5000.0)})

    def n_m(p, rtol):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", IfmdhWarning)
            return ifmdh_tf.simulation.fast_path.run(p, rec, rtol=rtol).channels()["n_m_rpm"]

    undamped = bench.replace({"coupling_pump.C_p": 0.0, "coupling_load.C_m": 0.0})
    a, b = n_m(undamped, 1e-6), n_m(undamped, 1e-9)
    late = t >= 1.5
    assert np.abs(a[late]).max() > 100.0  # still ringing a second after the step
    assert np.max(np.abs(a - b)) < 1e-3 * np.abs(a).max()  # not the solver's
    d = n_m(bench, 1e-6)
    assert d[(t > 0.5) & (t < 0.52)].min() < -100.0  # the first swing still passes zero
    assert np.abs(d[late] - d[-1]).max() < 2.0 and abs(d[-1]) < 1.0  # then it stalls
    zeta = {tuple(p["states"]): p["zeta"] for p in linearize_report(bench, 30.0, 100.0)["poles"]}
    assert zeta[("theta_1_rad",)] > 0.06 and zeta[("theta_2_rad",)] > 0.06
