"""Loop design and analysis: tuning, margins, closed-loop stiffness, engineering units, CLI."""

import json
import math
import warnings

import control as ct
import numpy as np
import pandas as pd
import pytest

import ifmdh_tf
from ifmdh_tf.cli import main
from ifmdh_tf.closed_loop import design
from ifmdh_tf.closed_loop.controller import Controller, steady_frequency
from ifmdh_tf.errors import IfmdhWarning, ParameterError
from ifmdh_tf.sweeps.sweep import run_sweep

PI = Controller(K_p=0.003, K_i=0.08)


def test_tune_pi_places_crossover_and_margin(paper):
    for wc, pm in ((2.0, 85.0), (5.0, 80.0), (8.0, 75.0)):
        if wc > 2.0:  # Ms 2.6 and 21: the margins are met, the loop is fragile, tune_pi warns
            with pytest.warns(IfmdhWarning, match="comes close to instability"):
                c = design.tune_pi(paper, 30.0, 100.0, crossover=wc, phase_margin=pm)
        else:
            c = design.tune_pi(paper, 30.0, 100.0, crossover=wc, phase_margin=pm)
        m = design.margins(paper, c, 30.0, 100.0)
        assert m.crossover_rad_s == pytest.approx(wc, rel=1e-8)
        assert m.phase_margin_deg == pytest.approx(pm, abs=1e-6)
    # below the least margin a PI gives at 3 rad/s: pure integral action, more margin than asked
    c = design.tune_pi(paper, 30.0, 100.0, crossover=3.0, phase_margin=40.0)
    m = design.margins(paper, c, 30.0, 100.0)
    assert c.K_p == 0.0 and m.crossover_rad_s == pytest.approx(3.0, rel=1e-8)
    assert m.phase_margin_deg > 40.0 and m.stable
    # above the most a PI gives there (a proportional gain alone): refused
    with pytest.raises(ParameterError, match="cannot give"):
        design.tune_pi(paper, 30.0, 100.0, crossover=3.0, phase_margin=175.0)


def test_margins_predict_instability(paper):
    m = design.margins(paper, PI, 30.0, 100.0)
    assert m.stable and m.gain_margin > 1
    # the loop at the gain margin times 1.1 is unstable, at 0.9 stable
    for k, stable in ((0.9, True), (1.1, False)):
        c = Controller(K_p=PI.K_p * m.gain_margin * k, K_i=PI.K_i * m.gain_margin * k)
        assert design.margins(paper, c, 30.0, 100.0).stable is stable


def test_linear_prediction_matches_nonlinear_closed_loop(paper):
    n_ref, T0, dT = 650.0, 100.0, 2.0
    f0 = steady_frequency(paper, n_ref, T0)
    t = np.linspace(0.0, 4.0, 401)
    T = np.where(t < 0.5, T0, T0 + dT)
    rec = pd.DataFrame({"time_s": t, "n_T_ref_rpm": n_ref, "T_l_Nm": T})
    out = ifmdh_tf.simulate(paper, rec, controller=PI, rtol=1e-9)
    g = design.closed_loop_load(paper, PI, f0, T0)
    lin = ct.forced_response(g, t, T - T0).outputs
    dev = out["n_T_rpm"].to_numpy() - n_ref
    # small-signal agreement to O(step²): 2 N·m gives well under 1 % of the dip
    assert np.max(np.abs(dev - lin)) < 1e-2 * np.max(np.abs(lin))
    assert abs(dev[-1]) < 0.05 * np.max(np.abs(dev))  # the integrator recovers the speed


def test_dynamic_stiffness_open_equals_library_and_closed_is_stiffer(paper):
    w = np.array([1e-3, 0.5, 5.0, 50.0])
    k_open = design.dynamic_stiffness(paper, 30.0, 100.0, w)
    ref = ifmdh_tf.speed_stiffness(paper, 30.0, 100.0, definition="dynamic", omega=w).value
    np.testing.assert_allclose(k_open, np.ravel(ref), rtol=1e-8)
    local = float(ifmdh_tf.speed_stiffness(paper, 30.0, 100.0, definition="local").value)
    assert abs(k_open[0]) == pytest.approx(local, rel=1e-4)
    k_cl = design.dynamic_stiffness(paper, 30.0, 100.0, w, controller=PI)
    # the integrator: K(jω) → K_i·G_f(0)/(ω·abs(G_T(0))) at low frequency
    G_f, G_T = design.plant_speed(paper, 30.0, 100.0)
    expect = PI.K_i * float(ct.dcgain(G_f)) / (w[0] * abs(float(ct.dcgain(G_T))))
    assert abs(k_cl[0]) == pytest.approx(expect, rel=1e-3)
    assert abs(k_cl[0]) > 1e3 * abs(k_open[0])


def test_disturbance_response_open_vs_closed(paper):
    t = np.linspace(0.0, 10.0, 1001)
    load = pd.DataFrame({"time_s": t, "T_l_Nm": np.where(t < 1.0, 50.0, 80.0)})
    op = design.disturbance_response(paper, load, 700.0)
    cl = design.disturbance_response(paper, load, 700.0, controller=PI)
    local = float(ifmdh_tf.speed_stiffness(paper, op.f_s_max_Hz, 65.0, definition="local").value)
    assert op.offset_rpm == pytest.approx(30.0 / local, rel=0.05)  # static droop
    assert math.isnan(op.recovery_s)  # open loop never comes back
    assert abs(cl.offset_rpm) < cl.band_rpm and 0 < cl.recovery_s < 9.0
    lim = paper.replace({"inverter.f_max": 30.0})
    cl_lim = design.disturbance_response(lim, load, 700.0, controller=PI)
    assert cl_lim.f_s_max_Hz == pytest.approx(30.0) and cl_lim.offset_rpm > 5.0


def test_engineering_units(paper):
    si = ifmdh_tf.linearize(paper, 30.0, 100.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        eng = ifmdh_tf.linearize(paper, 30.0, 100.0, units="engineering")
        tf = ct.ss2tf(eng["p_MPa", "T_l"])
    assert eng.state_labels[-1] == "p_MPa" and "n_T_rpm" in eng.output_labels
    assert float(ct.dcgain(eng["p_MPa", "T_l"])) == pytest.approx(
        float(ct.dcgain(si["P", "T_l"])) * 1e-6, rel=1e-9)  # fmt: skip
    assert float(ct.dcgain(eng["q_p_Lmin", "f_s"])) == pytest.approx(
        float(ct.dcgain(si["Q_p", "f_s"])) * 6e4, rel=1e-9)  # fmt: skip
    np.testing.assert_allclose(np.sort_complex(eng.poles()), np.sort_complex(si.poles()),
                               rtol=1e-9)  # fmt: skip
    assert tf.num[0][0].size > 0


def test_sweep_margins(tmp_path, paper):
    (tmp_path / "pi.toml").write_text("[controller]\nK_p = 0.003\nK_i = 0.08\n")
    ds = run_sweep({"params": "paper", "compute": ["margins"],
                                   "controller": str(tmp_path / "pi.toml"),
                                   "grid": {"f_s": [20.0, 40.0], "T_l": [50.0, 5000.0]}})  # fmt: skip
    m = design.margins(paper, PI, 40.0, 50.0)
    assert float(ds["phase_margin_deg"].sel(f_s=40.0, T_l=50.0)) == pytest.approx(
        m.phase_margin_deg)  # fmt: skip
    assert np.isnan(float(ds["gain_margin_dB"].sel(f_s=20.0, T_l=5000.0)))  # beyond breakdown
    with pytest.raises(ParameterError, match="needs controller"):
        run_sweep({"params": "paper", "compute": ["margins"],
                                  "grid": {"f_s": [20.0], "T_l": [50.0]}})  # fmt: skip


# --- command line -----------------------------------------------------------------------------
def _inputs(tmp_path, ref=True):
    t = np.linspace(0.0, 1.0, 101)
    cols = {"time_s": t, "n_T_ref_rpm": 700.0} if ref else {"time_s": t, "f_s_Hz": 30.0}
    cols["T_l_Nm"] = np.where(t < 0.3, 50.0, 80.0)
    path = tmp_path / "in.csv"
    pd.DataFrame(cols).to_csv(path, index=False)
    return path


def _ctrl(tmp_path, text):
    path = tmp_path / "c.toml"
    path.write_text(text)
    return path


GOOD = '[controller]\nkind = "pi"\nK_p = 0.003\nK_i = 0.08\nanti_windup = "clamp"\n'


def test_cli_simulate_controller(tmp_path):
    out = tmp_path / "out.csv"
    rc = main(["simulate", "--params", "paper", "--inputs", str(_inputs(tmp_path)),
               "--out", str(out), "--controller", str(_ctrl(tmp_path, GOOD))])  # fmt: skip
    assert rc == 0
    df = pd.read_csv(out)
    assert {"n_T_ref_rpm", "f_s_Hz", "n_T_rpm"} <= set(df.columns)
    assert df["f_s_Hz"].iloc[-1] > df["f_s_Hz"].iloc[0]  # the PI raised f_s against the load


@pytest.mark.parametrize("text,what", [
    (GOOD + "K_d = 1.0\n", "unknown controller key 'K_d'"),
    (GOOD.replace("K_p = 0.003", "K_p = -0.003"), "'K_p' = -0.003 must be >= 0"),
    (GOOD.replace('"clamp"', '"back_calculation"'), "'T_t' (s) is required"),
])  # fmt: skip
def test_cli_bad_controller_file(tmp_path, capsys, text, what):
    rc = main(["simulate", "--params", "paper", "--inputs", str(_inputs(tmp_path)),
               "--out", str(tmp_path / "o.csv"), "--controller", str(_ctrl(tmp_path, text))])  # fmt: skip
    err = capsys.readouterr().err
    assert rc == 2 and what in err and len(err.strip().splitlines()) == 1


def test_cli_missing_reference_and_bad_inverter(tmp_path, capsys):
    rc = main(["simulate", "--params", "paper", "--inputs", str(_inputs(tmp_path, ref=False)),
               "--out", str(tmp_path / "o.csv"), "--controller", str(_ctrl(tmp_path, GOOD))])  # fmt: skip
    err = capsys.readouterr().err
    assert rc == 2 and "n_T_ref_rpm" in err and len(err.strip().splitlines()) == 1
    bad = ifmdh_tf.presets.paper().to_nested()
    bad["inverter"] = {"f_min": 60.0, "f_max": 40.0}
    import tomli_w

    (tmp_path / "p.toml").write_text(tomli_w.dumps(bad))
    rc = main(["simulate", "--params", str(tmp_path / "p.toml"), "--inputs",
               str(_inputs(tmp_path, ref=False)), "--out", str(tmp_path / "o.csv")])  # fmt: skip
    err = capsys.readouterr().err
    assert rc == 2 and "'inverter.f_min' = 60.0 must be below" in err
    assert len(err.strip().splitlines()) == 1


def test_cli_linearize_json(tmp_path, capsys):
    rc = main(["linearize", "--params", "paper", "--f-s", "30", "--T-l", "100", "--json",
               "--controller", str(_ctrl(tmp_path, GOOD)), "--plot", str(tmp_path / "b.png")])  # fmt: skip
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    # every pole, both members of each conjugate pair (the plant has 7 states)
    assert len(d["poles"]) == 7 and all(p["states"] for p in d["poles"])
    poles = [complex(*p["pole"]) for p in d["poles"]]
    assert all(any(abs(q - p.conjugate()) < 1e-9 for q in poles) for p in poles)
    assert d["dc_gains"]["n_T_rpm/T_l"] < 0 < d["dc_gains"]["n_T_rpm/f_s"]
    m = design.margins(ifmdh_tf.presets.paper(), PI, 30.0, 100.0)
    assert d["margins"]["phase_margin_deg"] == pytest.approx(m.phase_margin_deg)
    assert (tmp_path / "b.png").stat().st_size > 1000


def test_cli_stiffness_dynamic(capsys, tmp_path):
    rc = main(["stiffness", "--params", "paper", "--f-s", "30", "--T-l", "100", "--json",
               "--definition", "dynamic", "--omega", "0.01,1"])  # fmt: skip
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    local = float(
        ifmdh_tf.speed_stiffness(ifmdh_tf.presets.paper(), 30.0, 100.0, definition="local").value
    )
    assert d["abs"][0][0] == pytest.approx(local, rel=1e-3)
    rc = main(["stiffness", "--params", "paper", "--f-s", "30", "--T-l", "100", "--json",
               "--definition", "dynamic", "--omega", "0.01", "--controller",
               str(_ctrl(tmp_path, GOOD))])  # fmt: skip
    assert rc == 0 and json.loads(capsys.readouterr().out)["abs"][0][0] > 100 * local
