"""Section-4 identification of the pump and motor flow losses (ifmdh_tf.fit.identify)."""

import json
import math

import numpy as np
import pytest
from scipy import stats

import ifmdh_tf
from ifmdh_tf import cli
from ifmdh_tf.diagnosis import synthetic
from ifmdh_tf.errors import DataError, ParameterError
from ifmdh_tf.fit import identify
from ifmdh_tf.simulation import data


def _truth(paper):
    return paper.replace(
        {
            "pump.C_wp": 3.0e-8,
            "pump.C_pp": 4.5e-12,
            "hydraulic_motor.C_wm": 2.0e-7,
            "hydraulic_motor.C_pm": 1.1e-12,
        }
    )


def test_table1_mapping_reproduces_the_preset_and_round_trips(paper):
    """docs/model.md (Table 1): the paper's signed per-revolution Table 1 -> loss form (SI)."""
    pump = identify.from_table1("pump", identify.TABLE1_PAPER["pump"])
    motor = identify.from_table1("motor", identify.TABLE1_PAPER["motor"])
    assert pump["C_wp"] == pytest.approx(paper.pump.C_wp, rel=1e-15)
    assert pump["C_pp"] == pytest.approx(paper.pump.C_pp, rel=1e-15)
    assert motor["C_wm"] == pytest.approx(paper.hydraulic_motor.C_wm, rel=1e-15)
    assert motor["C_pm"] == pytest.approx(paper.hydraulic_motor.C_pm, rel=1e-15)
    # signs: the pump's Table-1 speed term adds flow, its pressure coefficient is negative
    assert pump["C_wp"] < 0 < pump["C_pp"]
    assert identify.TABLE1_PAPER["pump"]["C_pp"] < 0
    rng = np.random.default_rng(1)
    for comp, names in (("pump", ("C_wp", "C_pp")), ("motor", ("C_wm", "C_pm"))):
        for _ in range(20):
            loss = dict(zip(names, rng.normal(0, 1, 2) * np.array([1e-7, 1e-12]), strict=True))
            back = identify.from_table1(comp, identify.to_table1(comp, loss))
            assert back == pytest.approx(loss, rel=1e-15)
    t1 = identify.to_table1("pump", {"C_wp": -1.0, "C_pp": 2.0})
    assert t1 == {"C_wp": pytest.approx(2 * math.pi), "C_pp": -2.0}


@pytest.mark.parametrize("component", ["pump", "motor"])
def test_noise_free_points_give_the_coefficients_exactly(paper, component):
    truth = _truth(paper)
    bench = synthetic.bench_points(truth, component, noise=None)
    res = identify.identify(bench, component, paper)
    sec = "pump" if component == "pump" else "hydraulic_motor"
    for name, v in res.values.items():
        assert v == pytest.approx(truth.to_dict()[f"{sec}.{name}"], rel=1e-7)
    assert res.rmse_Lmin < 1e-9


@pytest.mark.parametrize("component", ["pump", "motor"])
def test_recovers_known_coefficients_within_their_confidence_intervals(paper, component):
    truth = _truth(paper)
    sec = "pump" if component == "pump" else "hydraulic_motor"
    true = {n: truth.to_dict()[f"{sec}.{n}"] for n in identify.COMPONENTS[component]["names"]}
    res = identify.identify(synthetic.bench_points(truth, component, seed=7), component, paper)
    for n, v in true.items():
        lo, hi = res.conf_interval(0.95)[n]
        assert lo < v < hi
    # coverage of the stated 95 % intervals over many independent benches (binomial bound)
    hits = {n: 0 for n in true}
    trials = 300
    for seed in range(100, 100 + trials):
        r = identify.identify(synthetic.bench_points(truth, component, seed=seed), component,
                              paper)  # fmt: skip
        ci_r = r.conf_interval(0.95)
        for n, v in true.items():
            hits[n] += ci_r[n][0] < v < ci_r[n][1]
    lo_b, hi_b = stats.binom.ppf([0.0005, 0.9995], trials, 0.95) / trials
    for n in true:
        assert lo_b <= hits[n] / trials <= hi_b, (n, hits[n] / trials)


def test_standard_errors_agree_with_statsmodels_ols(paper):
    """Independent implementation: statsmodels OLS on the hand-written regressors of Eq. (6)."""
    import statsmodels.api as sm

    bench = synthetic.bench_points(_truth(paper), "pump", seed=3)
    res = identify.identify(bench, "pump", paper)
    pp = paper.pump
    w = bench["n_p_rpm"].to_numpy() * math.pi / 30
    P = bench["p_MPa"].to_numpy() * 1e6
    q = bench["q_p_Lmin"].to_numpy() / 6e4
    G1 = pp.z_p * pp.V_dead * (1 - np.exp((pp.P_0 - P) / pp.E_oil)) / (2 * math.pi)
    ols = sm.OLS(q - (pp.D_p - G1) * w, np.column_stack([-w, -P])).fit()
    assert [res.values["C_wp"], res.values["C_pp"]] == pytest.approx(ols.params, rel=1e-9)
    assert [res.stderr["C_wp"], res.stderr["C_pp"]] == pytest.approx(ols.bse, rel=1e-9)
    ci = ols.conf_int(0.05)
    assert res.conf_interval(0.95)["C_pp"] == pytest.approx(tuple(ci[1]), rel=1e-9)
    assert res.rmse_Lmin == pytest.approx(math.sqrt(np.mean(ols.resid**2)) * 6e4, rel=1e-9)
    assert res.table1_stderr["C_wp"] == pytest.approx(2 * math.pi * res.stderr["C_wp"])


def test_correction_map_captures_what_the_plane_cannot(paper, tmp_path):
    """A hidden nonlinearity (displacement loss, flow ~ ω·P) ends up in the C_p map."""
    truth = _truth(paper).with_effect("displacement_loss", k=2e-9)
    bench = synthetic.bench_points(truth, "pump", seed=5, repeats=3)
    res = identify.identify(bench, "pump", paper)
    assert res.rmse_Lmin > 2 * synthetic.BENCH_NOISE["q_p_Lmin"]  # the plane misses it
    path = tmp_path / "pump.toml"
    res.save_params(path)
    learned = ifmdh_tf.load_params(path)
    cmap = learned.pump.correction
    assert cmap is not None and cmap == res.correction
    assert learned.pump.C_pp == pytest.approx(res.values["C_pp"])
    # the model with plane + map reproduces the bench flow to the measurement noise
    clean = synthetic.bench_points(truth, "pump", noise=None)
    model_q = synthetic.bench_points(learned, "pump", noise=None)["q_p_Lmin"]
    rms = float(np.sqrt(np.mean((model_q - clean["q_p_Lmin"]) ** 2)))
    assert rms < 0.5 * res.rmse_Lmin and rms < 2 * synthetic.BENCH_NOISE["q_p_Lmin"]
    # positive map values are flow lost: the loss grows with ω·P
    v = cmap.values
    assert v[-1, -1] > v[0, 0]


def test_json_fields_and_figure(paper):
    res = identify.identify(synthetic.bench_points(paper, "motor", seed=2), "motor", paper)
    d = res.to_dict()
    assert list(d) == ["component", "coefficients", "stderr", "table1", "rmse_Lmin", "n"]
    assert set(d["coefficients"]) == {"C_wm", "C_pm"} and d["n"] == 36
    json.dumps(d)
    fig = res.plot()
    assert len(fig.axes) == 2
    assert "IdentificationResult motor" in repr(res)
    assert list(res.to_dataframe().index) == ["C_wm", "C_pm"]


def test_cli_identify_json_and_save_params(paper, tmp_path, capsys):
    bench = synthetic.bench_points(_truth(paper), "pump", seed=9)
    csv = tmp_path / "bench.csv"
    data.write_csv(bench, csv)
    out = tmp_path / "fitted.toml"
    rc = cli.main(["identify", str(csv), "--component", "pump", "--params", "paper", "--json",
                   "--save-params", str(out)])  # fmt: skip
    assert rc == 0
    d = json.loads(capsys.readouterr().out)
    assert d["component"] == "pump" and d["n"] == 36
    assert d["table1"]["C_pp"] == pytest.approx(-d["coefficients"]["C_pp"])
    assert ifmdh_tf.load_params(out).pump.correction is not None
    png = tmp_path / "fig3.png"
    rc = cli.main(["identify", str(csv), "--component", "pump", "--plot", str(png)])
    assert rc == 0 and "Table 1" in capsys.readouterr().out
    assert png.stat().st_size > 0


def test_bad_bench_data_is_a_clear_error(paper, tmp_path, capsys):
    bench = synthetic.bench_points(paper, "pump", seed=1)
    with pytest.raises(DataError, match="missing column 'n_m_rpm'"):
        identify.identify(bench, "motor", paper)
    flat = bench.assign(p_MPa=10.0)
    with pytest.raises(DataError, match="do not vary independently"):
        identify.identify(flat, "pump", paper)
    with pytest.raises(DataError, match="at least 4"):
        identify.identify(bench.iloc[:3], "pump", paper)
    with pytest.raises(ParameterError, match="component"):
        identify.identify(bench, "valve", paper)
    csv = tmp_path / "bad.csv"
    csv.write_text("n_p_rpm,p_MPa,q_p_Lmin\n100,abc,3\n")
    assert cli.main(["identify", str(csv), "--component", "pump"]) == 2
    assert "not a number" in capsys.readouterr().err
