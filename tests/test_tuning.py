"""Tuning that checks itself, S and T, the linear loop with sampling and sensor delay, and the
``tune`` / ``linearize`` commands against docs/cli.md.

The figures of :mod:`ifmdh_tf.closed_loop.linear_loop` are cross-checked with python-control
(``ct.stability_margins``, ``ct.feedback``, ``ct.bandwidth``, ``ct.system_norm``, ``ct.c2d``)
built independently from the engineering-unit linearisation.
"""

import json
import re
from dataclasses import dataclass, fields
from pathlib import Path

import control as ct
import numpy as np
import pytest

import ifmdh_tf
from ifmdh_tf.cli import main
from ifmdh_tf.closed_loop import design, tuning
from ifmdh_tf.closed_loop.controller import Controller, load_controller
from ifmdh_tf.closed_loop.linear_loop import LoopPlant
from ifmdh_tf.errors import IfmdhWarning, ParameterError

ROOT = Path(__file__).resolve().parents[1]
PI = Controller(K_p=0.003, K_i=0.08)


@dataclass(frozen=True, kw_only=True)
class Sampled(Controller):
    """A controller with the sampling fields a controller file may hold."""

    sample_time: float | None = None
    filter_tau: float | None = None


def _G_f(p, f_s=30.0, T_l=100.0):
    return ct.ss(ifmdh_tf.linearize(p, f_s, T_l, units="engineering")["n_T_rpm", "f_s"])


def _ct_loop(p, K_p, K_i, f_s=30.0, T_l=100.0):
    return ct.series(ct.ss(ct.tf([K_p, K_i], [1.0, 0.0])), _G_f(p, f_s, T_l))


def _ct_check(L, w_top):
    """python-control's margins, only crossings the loop's own grid can hold (below w_top)."""
    gm, pm, sm, w180, wc, _ = ct.stability_margins(L, returnall=True)
    keep = w180 < w_top
    return gm[keep], pm, sm, w180[keep], wc


# --- cross-checks with python-control ---------------------------------------------------------
@pytest.mark.parametrize("gains", [(0.003, 0.08), (0.0085188, 0.31875), (0.0022765, 0.19138)])
def test_figures_match_python_control(paper, gains):
    K_p, K_i = gains
    lp = LoopPlant(paper, 30.0, 100.0)
    f = lp.figures(K_p, K_i)
    L = _ct_loop(paper, K_p, K_i)
    gm, pm, sm, w180, wc = _ct_check(L, lp.omega[-1])
    np.testing.assert_allclose(f.crossovers_rad_s, wc, rtol=1e-6)
    np.testing.assert_allclose(f.phase_margins_deg, pm, rtol=1e-6)
    np.testing.assert_allclose(f.phase_crossovers_rad_s, w180, rtol=1e-6)
    np.testing.assert_allclose(f.gain_margins, gm, rtol=1e-6)
    ref = ct.stability_margins(L)
    assert f.gm == pytest.approx(ref[0], rel=1e-6) and f.pm_deg == pytest.approx(ref[1], rel=1e-6)
    assert f.Ms == pytest.approx(1.0 / np.min(sm), rel=1e-6)
    cl = np.sort_complex(ct.feedback(L, 1).poles())
    np.testing.assert_allclose(np.sort_complex(f.closed_loop_poles), cl, rtol=1e-6)
    assert f.stable == bool(np.all(cl.real < 0))


def test_sensitivity_S_T_match_feedback(paper):
    r = design.sensitivity(paper, PI, 30.0, 100.0)
    L = _ct_loop(paper, PI.K_p, PI.K_i)
    S_ref, T_ref = ct.feedback(ct.ss([], [], [], [[1.0]]), L), ct.feedback(L, 1)
    w = np.logspace(-2, 3, 300)
    for got, ref in ((r.S, S_ref), (r.T, T_ref)):
        np.testing.assert_allclose(got(1j * w), ref(1j * w), rtol=1e-6)
    assert r.Ms == pytest.approx(ct.system_norm(S_ref, p="inf", tol=1e-10), rel=1e-6)
    assert r.Mt == pytest.approx(ct.system_norm(T_ref, p="inf", tol=1e-10), rel=1e-6)
    assert r.bandwidth_rad_s == pytest.approx(float(ct.bandwidth(T_ref)), rel=1e-6)
    # S + T = 1 and Ms is where the Nyquist curve comes closest to −1
    np.testing.assert_allclose(r.S(1j * w) + r.T(1j * w), 1.0, atol=1e-9)
    fig = r.plot()
    assert fig.axes and fig.axes[0].get_lines()
    import matplotlib.pyplot as plt

    _f, ax = plt.subplots()
    assert r.plot(ax=ax) is _f
    plt.close("all")


def test_sampled_loop_matches_c2d(paper):
    T = 0.02
    ctrl = Sampled(K_p=0.002, K_i=0.08, sample_time=T)
    lp = LoopPlant(paper, 30.0, 100.0, ctrl)
    f = lp.figures(ctrl.K_p, ctrl.K_i)
    Pd = ct.c2d(_G_f(paper), T, "zoh")
    z = ct.tf([1.0, 0.0], [1.0], T)
    Cd = ctrl.K_p + ctrl.K_i * T / (z - 1)  # x_i[k+1] = x_i[k] + K_i·T·e[k]
    L = ct.tf(Cd) * ct.tf(Pd)
    gm, pm, sm, w180, wc, _ = ct.stability_margins(L, returnall=True, method="poly")
    # the polynomial method also returns roots near the unit circle where abs(L) is far from
    # 1 (here 0.25, 0.006, 0.009 at 23.6, 90 and 146 rad/s): keep the true crossings only
    Lz = L(np.exp(1j * wc * T))
    pm, wc = pm[np.abs(np.abs(Lz) - 1) < 1e-6], wc[np.abs(np.abs(Lz) - 1) < 1e-6]
    L180 = L(np.exp(1j * w180 * T))
    real = np.abs(L180.imag) < 1e-6 * np.abs(L180)
    gm, w180 = gm[real], w180[real]
    np.testing.assert_allclose(f.crossovers_rad_s, wc, rtol=1e-6)
    np.testing.assert_allclose(f.phase_margins_deg, pm, rtol=1e-6)
    np.testing.assert_allclose(f.phase_crossovers_rad_s, w180, rtol=1e-6)
    np.testing.assert_allclose(f.gain_margins, gm, rtol=1e-6)
    zp = ct.feedback(L, 1).poles()
    np.testing.assert_allclose(np.sort_complex(f.closed_loop_poles),
                               np.sort_complex(np.log(zp.astype(complex)) / T), rtol=1e-6)  # fmt: skip
    assert f.stable == bool(np.all(np.abs(zp) < 1))
    # sampling costs phase: the zero-order hold's lag ≈ ω_c·T/2 and the discrete integrator's
    cont = LoopPlant(paper, 30.0, 100.0).figures(ctrl.K_p, ctrl.K_i)
    assert f.pm_deg < cont.pm_deg - 0.5 * np.degrees(cont.crossovers_rad_s[0] * T)
    # design.margins and design.sensitivity take the same sampled loop
    m = design.margins(paper, ctrl, 30.0, 100.0)
    assert m.phase_margin_deg == pytest.approx(f.pm_deg, rel=1e-6) and m.stable == f.stable
    assert design.sensitivity(paper, ctrl, 30.0, 100.0).S.dt == T


def test_sensor_delay_costs_exactly_its_phase(paper):
    d = 0.01
    slow = paper.with_effect("sensor_delay", delay=d)
    f0 = LoopPlant(paper, 30.0, 100.0).figures(PI.K_p, PI.K_i)
    f1 = LoopPlant(slow, 30.0, 100.0).figures(PI.K_p, PI.K_i)
    # the delay leaves the gain alone: same crossover, phase margin down by ω_c·d
    np.testing.assert_allclose(f1.crossovers_rad_s, f0.crossovers_rad_s, rtol=1e-9)
    drop = np.degrees(f0.crossovers_rad_s[0] * d)
    assert f0.pm_deg - f1.pm_deg == pytest.approx(drop, rel=1e-6)


def test_filter_and_ramp_are_in_the_loop(paper):
    ramp = paper.replace({"inverter.f_min": 0.0, "inverter.f_max": 70.0, "inverter.ramp": 20.0})
    f_r = LoopPlant(ramp, 30.0, 100.0).figures(PI.K_p, PI.K_i)
    L = ct.series(ct.ss(ct.tf([1.0], [1e-3, 1.0])), _ct_loop(paper, PI.K_p, PI.K_i))  # τ_r 1 ms
    assert f_r.pm_deg == pytest.approx(ct.stability_margins(L)[1], rel=1e-6)
    # the sampled reading's filter: y_f[k] = a·y_f[k−1] + (1 − a)·y[k], a = exp(−T/τ)
    T, tau = 0.01, 0.05
    ctrl = Sampled(K_p=0.003, K_i=0.08, sample_time=T, filter_tau=tau)
    a = np.exp(-T / tau)
    z = ct.tf([1.0, 0.0], [1.0], T)
    Cd = ctrl.K_p + ctrl.K_i * T / (z - 1)
    L = ct.tf(Cd) * ct.tf((1 - a) * z / (z - a)) * ct.tf(ct.c2d(_G_f(paper), T, "zoh"))
    f = LoopPlant(paper, 30.0, 100.0, ctrl).figures(ctrl.K_p, ctrl.K_i)
    Lz = L(np.exp(1j * f.crossovers_rad_s * T))
    np.testing.assert_allclose(np.abs(Lz), 1.0, rtol=1e-6)
    pm = np.remainder(np.degrees(np.angle(Lz)), 360.0) - 180.0
    np.testing.assert_allclose(f.phase_margins_deg, pm, rtol=1e-6)
    assert f.Ms == pytest.approx(1 / ct.stability_margins(L, method="poly")[2], rel=1e-6)
    unfiltered = LoopPlant(paper, 30.0, 100.0, Sampled(K_p=0.003, K_i=0.08, sample_time=T))
    assert f.pm_deg < unfiltered.figures(ctrl.K_p, ctrl.K_i).pm_deg  # the filter's lag


@dataclass(frozen=True, kw_only=True)
class Scheduled(Controller):
    """A controller with a gain schedule on the set speed (``gains(n_T_ref, f_s)``), for a
    Controller that has no ``schedule`` of its own."""

    schedule: tuple = ()

    def gains(self, n_ref, f_fed=None):
        (n0, kp0, ki0), (n1, kp1, ki1) = self.schedule
        x = min(max((n_ref - n0) / (n1 - n0), 0.0), 1.0)
        return kp0 + x * (kp1 - kp0), ki0 + x * (ki1 - ki0)


def _scheduled():
    rows = ((0.0, 0.002, 0.04), (1500.0, 0.004, 0.12))
    if "schedule" in {f.name for f in fields(Controller)}:  # the file format's schedule
        return Controller(K_p=0.002, K_i=0.04, schedule=[
            {"n_T_ref": n, "K_p": kp, "K_i": ki} for n, kp, ki in rows])  # fmt: skip
    return Scheduled(K_p=0.001, K_i=0.01, schedule=rows)


def test_scheduled_gains_are_taken_at_the_operating_point(paper):
    c = _scheduled()
    n = float(ifmdh_tf.steady_state(paper, 30.0, 100.0)["n_T_rpm"])
    kp, ki = c.gains(n, 30.0)
    assert 0.002 < kp < 0.004 and 0.04 < ki < 0.12
    got = design.sensitivity(paper, c, 30.0, 100.0)
    ref = design.sensitivity(paper, Controller(K_p=kp, K_i=ki), 30.0, 100.0)
    assert got.Ms == pytest.approx(ref.Ms, rel=1e-12)
    assert design.margins(paper, c, 30.0, 100.0).phase_margin_deg == pytest.approx(
        design.margins(paper, Controller(K_p=kp, K_i=ki), 30.0, 100.0).phase_margin_deg)  # fmt: skip


# --- the filed cases and the refusals ---------------------------------------------------------
@pytest.mark.parametrize("point", [(30.0, 100.0), (20.0, 200.0), (27.74, 200.0)])
@pytest.mark.parametrize("target", [(10.0, 60.0), (20.0, 45.0)])
def test_filed_cases_meet_or_are_refused_with_best_figures(paper, point, target):
    wc, pm = target
    try:
        c = design.tune_pi(paper, *point, crossover=wc, phase_margin=pm)
    except ParameterError as exc:
        msg = str(exc)
        assert "\n" not in msg and f"at f_s = {point[0]:g} Hz" in msg
        assert re.search(r"with Ms ≤ 2 is met with the crossover at up to about [\d.]+ rad/s",
                         msg), msg  # fmt: skip
        assert "best a PI does" in msg or "no PI with its crossover" in msg
        # the crossover the message offers does meet the target, with Ms ≤ 2 (no warning)
        w = float(re.search(r"up to about ([\d.]+) rad/s", msg).group(1))
        c2 = design.tune_pi(paper, *point, crossover=w, phase_margin=pm)
        L = _ct_loop(paper, c2.K_p, c2.K_i, *point)
        _gm, pm2, sm, *_ = ct.stability_margins(L)
        assert pm2 >= pm - tuning.PM_TOLERANCE and 1 / sm <= 2.0
        return
    L = _ct_loop(paper, c.K_p, c.K_i, *point)
    assert np.all(ct.feedback(L, 1).poles().real < 0)
    assert ct.stability_margins(L)[1] >= pm - tuning.PM_TOLERANCE


def test_old_unstable_gains_are_refused(paper):
    # the gains the unchecked formula gave for 20 rad/s, 45° (an unstable loop)
    L = _ct_loop(paper, 0.00851885422893452, 0.3187469008198776)
    assert np.any(ct.feedback(L, 1).poles().real > 0)
    with pytest.raises(ParameterError, match=r"unstable loop .*\(PM -21.7°"):
        design.tune_pi(paper, 30.0, 100.0, crossover=20.0, phase_margin=45.0)


def test_fragile_loop_warns(paper):
    with pytest.warns(IfmdhWarning, match=r"Ms 1[0-9.]+, GM 0.5"):
        t = tuning.tune(paper, 20.0, 300.0, crossover=10.0, phase_margin=60.0)
    assert t.figures.pm_deg >= 58.0 and t.figures.Ms > 10
    with pytest.raises(ParameterError, match=r"Ms [\d.]+, above 2"):
        tuning.tune(paper, 20.0, 300.0, crossover=10.0, phase_margin=60.0, max_sensitivity=2.0)


def test_max_sensitivity_gives_the_largest_integral_gain(paper):
    t = tuning.tune(paper, 30.0, 100.0, max_sensitivity=1.4)
    c = t.controller
    L = _ct_loop(paper, c.K_p, c.K_i)
    assert 1.0 / ct.stability_margins(L)[2] == pytest.approx(1.4, rel=1e-6)
    assert np.all(ct.feedback(L, 1).poles().real < 0)
    lp = LoopPlant(paper, 30.0, 100.0)
    assert lp.figures(c.K_p, c.K_i * 1.001).Ms > 1.4
    # no other K_p on a coarse grid allows a larger K_i under the same bound
    for kp in (0.0005, 0.001, 0.002, 0.004):
        lo, hi = 0.0, 1.0
        for _ in range(40):
            k = 0.5 * (lo + hi)
            ok = lp.stable(kp, k) and lp.ms(kp, k)[0] <= 1.4
            lo, hi = (k, hi) if ok else (lo, k)
        assert lo <= c.K_i * (1 + 1e-6)


def test_over_a_grid_the_worst_point_meets_the_target(paper):
    over = {"T_l": [50.0, 150.0], "reducer.ratio": [1.0, 1.5]}
    t = tuning.tune(paper, 30.0, 100.0, max_sensitivity=1.5, over=over)
    assert set(t.worst) == {"f_s", "T_l", "reducer.ratio"} and t.points == 4
    ms = {}
    for T in over["T_l"]:
        for r in over["reducer.ratio"]:
            p = paper.replace({"reducer.ratio": r})
            ms[(T, r)] = design.sensitivity(p, t.controller, 30.0, T).Ms
    assert max(ms.values()) == pytest.approx(1.5, rel=1e-6)
    assert ms[(t.worst["T_l"], t.worst["reducer.ratio"])] == pytest.approx(1.5, rel=1e-6)
    # a crossover design over the grid: every point keeps the phase margin
    t2 = tuning.tune(paper, 30.0, 100.0, crossover=2.0, phase_margin=80.0, over=over)
    for T in over["T_l"]:
        for r in over["reducer.ratio"]:
            L = _ct_loop(paper.replace({"reducer.ratio": r}), t2.controller.K_p,
                         t2.controller.K_i, 30.0, T)  # fmt: skip
            assert ct.stability_margins(L)[1] >= t2.figures.pm_deg - 1e-6
    with pytest.raises(ParameterError, match="over: .*'reducer.ratoi' is not"):
        tuning.tune(paper, 30.0, 100.0, max_sensitivity=1.5, over={"reducer.ratoi": [1.0]})


def test_sampled_template_is_tuned_and_kept(paper):
    tmpl = Sampled(K_p=0.001, K_i=0.01, sample_time=0.02)
    t = tuning.tune(paper, 30.0, 100.0, max_sensitivity=1.4, template=tmpl)
    assert t.controller.sample_time == 0.02
    # the sampled loop it was tuned on, built independently: Ms = 1.4 there
    c = t.controller
    z = ct.tf([1.0, 0.0], [1.0], 0.02)
    L = ct.tf(c.K_p + c.K_i * 0.02 / (z - 1)) * ct.tf(ct.c2d(_G_f(paper), 0.02, "zoh"))
    w = np.linspace(1e-3, np.pi / 0.02 * (1 - 1e-9), 200001)
    S = 1.0 / np.abs(1.0 + L(np.exp(1j * w * 0.02)))
    assert S.max() == pytest.approx(1.4, rel=1e-5) and S.max() <= 1.4 * (1 + 1e-9)
    assert np.all(np.abs(ct.feedback(L, 1).poles()) < 1)
    # the continuous design differs: sampling changes the loop
    cont = tuning.tune(paper, 30.0, 100.0, max_sensitivity=1.4)
    assert abs(c.K_i / cont.controller.K_i - 1) > 0.01


@pytest.mark.parametrize("kw,what", [
    ({"max_sensitivity": 1.0}, "must be > 1"),
    ({"max_sensitivity": 0.5}, "must be > 1"),
    ({"crossover": 5.0}, "go together"),
    ({}, "give a crossover"),
])  # fmt: skip
def test_bad_targets(paper, kw, what):
    with pytest.raises(ParameterError, match=what):
        tuning.tune(paper, 30.0, 100.0, **kw)


# --- command line -----------------------------------------------------------------------------
def _tune(tmp_path, *extra):
    return main(["tune", "--params", "paper", "--f-s", "30", "--T-l", "100",
                 "--out", str(tmp_path / "c.toml"), *extra])  # fmt: skip


def test_cli_tune_writes_a_controller_file(tmp_path, capsys):
    (tmp_path / "g.toml").write_text("[grid]\nf_s = [20.0, 40.0]\nT_l = [50.0, 150.0]\n")
    rc = _tune(tmp_path, "--max-sensitivity", "1.4", "--over", str(tmp_path / "g.toml"), "--json")
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    c = load_controller(tmp_path / "c.toml")
    assert (c.K_p, c.K_i) == (d["K_p"], d["K_i"]) and d["stable"] is True
    assert d["Ms"] == pytest.approx(1.4, rel=1e-6) and d["worst"]["f_s"] in (20.0, 40.0)
    m = design.margins(ifmdh_tf.presets.paper(), c, d["worst"]["f_s"], d["worst"]["T_l"])
    assert d["pm_deg"] == pytest.approx(m.phase_margin_deg, rel=1e-6)
    assert d["gm_dB"] == pytest.approx(m.gain_margin_dB, rel=1e-6)


@pytest.mark.parametrize("args,what", [
    (["--max-sensitivity", "1.0"], "must be > 1"),
    (["--max-sensitivity", "0.9"], "must be > 1"),
    (["--crossover", "100", "--phase-margin", "60"], "with Ms ≤ 2 is met with the crossover"),
    (["--crossover", "20", "--phase-margin", "45"], "the best a PI does with its crossover"),
    (["--crossover", "5"], "--crossover needs --phase-margin"),
    (["--max-sensitivity", "1.4", "--over", "nope.toml"], "grid file 'nope.toml' not found"),
])  # fmt: skip
def test_cli_tune_refusals_are_one_line(tmp_path, capsys, args, what):
    rc = _tune(tmp_path, *args)
    err = capsys.readouterr().err
    assert rc == 2 and what in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "c.toml").exists()


def _doc_block(anchor: str):
    text = (ROOT / "docs" / "cli.md").read_text(encoding="utf-8")
    part = text[text.index(f"({anchor})=") :]
    return json.loads(re.search(r"```json\n(.*?)```", part, re.S).group(1))


def _same_form(doc, got, where="$"):
    """The documented example and the output: same keys at every level, same kinds of value."""
    if isinstance(doc, dict):
        assert isinstance(got, dict) and set(doc) == set(got), (where, set(doc) ^ set(got))
        for k in doc:
            _same_form(doc[k], got[k], f"{where}.{k}")
    elif isinstance(doc, list):
        assert isinstance(got, list) and got, where
        for item in got:
            _same_form(doc[0], item, f"{where}[]")
    elif isinstance(doc, bool):
        assert isinstance(got, bool), where
    elif isinstance(doc, (int, float)):
        assert isinstance(got, (int, float)) and not isinstance(got, bool), where
    else:
        assert isinstance(got, type(doc)), where


def test_cli_linearize_json_and_mat_match_docs(tmp_path, capsys):
    ctrl = tmp_path / "pi.toml"
    ctrl.write_text("[controller]\nK_p = 0.003\nK_i = 0.08\n")
    mat = tmp_path / "lin.mat"
    rc = main(["linearize", "--params", "paper", "--f-s", "30", "--T-l", "100", "--json",
               "--controller", str(ctrl), "--mat", str(mat)])  # fmt: skip
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    _same_form(_doc_block("json-linearize"), d)
    assert np.array(d["A"]).shape == (7, 7) and np.array(d["C"]).shape == (9, 7)
    assert len(d["states"]) == 7 and d["inputs"] == ["f_s_Hz", "T_l_Nm"]
    lin = ifmdh_tf.linearize(ifmdh_tf.presets.paper(), 30.0, 100.0, units="engineering")
    np.testing.assert_allclose(np.sort_complex([complex(*p["pole"]) for p in d["poles"]]),
                               np.sort_complex(lin.poles()), rtol=1e-12)  # fmt: skip
    r = design.sensitivity(ifmdh_tf.presets.paper(), PI, 30.0, 100.0)
    assert d["Ms"] == pytest.approx(r.Ms) and len(d["closed_loop_poles"]) == 8
    from scipy.io import loadmat

    m = loadmat(mat)
    np.testing.assert_array_equal(m["A"], np.array(d["A"]))
    assert [str(np.ravel(s)[0]) for s in np.ravel(m["states"])] == d["states"]


def test_cli_tune_json_matches_docs(tmp_path, capsys):
    (tmp_path / "g.toml").write_text("[grid]\nf_s = [20.0, 40.0]\nT_l = [50.0, 150.0]\n")
    assert _tune(tmp_path, "--max-sensitivity", "1.4", "--over", str(tmp_path / "g.toml"),
                 "--json") == 0  # fmt: skip
    _same_form(_doc_block("json-tune"), json.loads(capsys.readouterr().out))


def test_nonlinear_loop_confirms_the_verdicts(paper):
    """The refused gains (20 rad/s, 45°) oscillate with a growing amplitude on the nonlinear
    fast path, as their unstable pole pair (+0.47 ± 23.6j) says; the tuned PI settles at the
    decay its slowest closed-loop pole predicts."""
    import pandas as pd

    from ifmdh_tf.closed_loop.controller import steady_frequency

    n_ref, T0 = 650.0, 100.0
    f0 = steady_frequency(paper, n_ref, T0)
    t = np.linspace(0.0, 5.0, 2501)
    rec = pd.DataFrame({"time_s": t, "n_T_ref_rpm": n_ref,
                        "T_l_Nm": np.where(t < 0.2, T0, T0 + 1.0)})  # fmt: skip

    def swing(ctrl, a, b):
        out = ifmdh_tf.simulate(paper, rec, controller=ctrl, rtol=1e-8)
        e = out["n_T_rpm"].to_numpy() - n_ref
        return np.ptp(e[(t >= a) & (t < b)])

    bad = Controller(K_p=0.00851885422893452, K_i=0.3187469008198776)
    f = LoopPlant(paper, f0, T0).figures(bad.K_p, bad.K_i)
    growth = max(p.real for p in f.closed_loop_poles)
    assert not f.stable and growth > 0.2
    # amplitude ratio over 2 s: exp(2·growth) from the linear loop
    ratio = swing(bad, 3.0, 3.5) / swing(bad, 1.0, 1.5)
    assert ratio == pytest.approx(np.exp(2.0 * growth), rel=0.15)
    good = tuning.tune(paper, f0, T0, max_sensitivity=1.4).controller
    assert swing(good, 4.0, 5.0) < 0.05 * swing(good, 0.2, 1.2)


def test_a_phase_margin_beyond_any_pi_names_the_most_it_gives(paper):
    # beyond the resonances the plant's phase is past −180°: even a proportional gain alone
    # leaves the loop on the wrong side of −1 there
    theta = np.degrees(np.angle(complex(_G_f(paper)(100j))))
    most = (theta + 360.0) % 360.0 - 180.0
    assert most < 0
    with pytest.raises(ParameterError, match=rf"the most a PI gives is {most:.1f}°"):
        tuning.tune(paper, 30.0, 100.0, crossover=100.0, phase_margin=60.0)


@pytest.mark.skipif("sample_time" not in {f.name for f in fields(Controller)},
                    reason="the fast path's sampled controller is not in this tree yet")  # fmt: skip
def test_discrete_loop_is_the_sampled_fast_path(paper):
    """The sampled PI on the nonlinear fast path, a 2 N·m load step, against the discrete
    linear loop of this module's convention (command by zero-order hold, the record's load
    linear between samples: first-order hold)."""
    import pandas as pd

    from ifmdh_tf.closed_loop.controller import steady_frequency

    T = 0.02
    c = Controller(K_p=0.002, K_i=0.08, sample_time=T)
    n_ref, T0, dT = 650.0, 100.0, 2.0
    f0 = steady_frequency(paper, n_ref, T0)
    t = np.round(np.arange(0.0, 3.0 + 1e-9, T), 10)
    load = np.where(t < 0.5 - 1e-9, 0.0, dT)
    rec = pd.DataFrame({"time_s": t, "n_T_ref_rpm": n_ref, "T_l_Nm": T0 + load})
    dev = ifmdh_tf.simulate(paper, rec, controller=c, rtol=1e-9)["n_T_rpm"].to_numpy() - n_ref
    lin = ifmdh_tf.linearize(paper, f0, T0, units="engineering")
    Pf = ct.c2d(ct.ss(lin["n_T_rpm", "f_s"]), T, "zoh")
    PT = ct.c2d(ct.ss(lin["n_T_rpm", "T_l"]), T, "foh")
    x, z, xi, y = np.zeros(Pf.nstates), np.zeros(PT.nstates), 0.0, []
    for Tl in load:
        yk = float(Pf.C[0] @ x + PT.C[0] @ z + PT.D[0, 0] * Tl)
        u = -c.K_p * yk + xi
        xi -= c.K_i * T * yk
        x, z = Pf.A @ x + Pf.B[:, 0] * u, PT.A @ z + PT.B[:, 0] * Tl
        y.append(yk)
    y = np.array(y)
    assert np.max(np.abs(dev - y)) < 2e-3 * np.max(np.abs(y))  # O(step²) of the linearisation
    assert LoopPlant(paper, f0, T0, c).figures(c.K_p, c.K_i).stable
