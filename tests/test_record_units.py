"""Data files in other units, bad cells, time bases, resampling and clipping (fast, no fits)."""

import math
import warnings

import numpy as np
import pandas as pd
import pytest

from ifmdh_tf import cli
from ifmdh_tf.diagnosis import clipping, evidence
from ifmdh_tf.diagnosis.noise import ChannelNoise, estimate_noise
from ifmdh_tf.errors import DataError, IfmdhWarning
from ifmdh_tf.numeric import runtime
from ifmdh_tf.simulation import data, units
from ifmdh_tf.simulation.fast_path import start_state


def _w(tmp_path, text, name="d.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


# -- units -------------------------------------------------------------------------------------
def test_factors_are_the_exact_definitions():
    psi = 0.45359237 * 9.80665 / 0.0254**2  # lbf / in², both exact by definition
    assert units.UNITS["pressure"]["psi"] == pytest.approx(6894.757293168361, rel=1e-15)
    assert units.factor("p", "psi") == pytest.approx(psi / 1e6, rel=1e-15)
    assert units.factor("p", "bar") == 0.1 and units.factor("p", "Pa") == 1e-6
    assert units.factor("n_m", "rad_s") == pytest.approx(60 / (2 * math.pi), rel=1e-15)
    assert units.factor("q_m", "m3_s") == pytest.approx(60000.0, rel=1e-15)


def test_factors_agree_with_pint():
    pint = pytest.importorskip("pint")
    u = pint.UnitRegistry()
    for sym, unit, pu, canon in [("p", "psi", "psi", "MPa"), ("p", "bar", "bar", "MPa"),
                                 ("p", "kPa", "kPa", "MPa"), ("n_T", "rad_s", "rad/s", "rpm"),
                                 ("q_p", "m3_s", "m**3/s", "L/min")]:  # fmt: skip
        assert units.factor(sym, unit) == pytest.approx(u.Quantity(1, pu).to(canon).magnitude,
                                                        rel=1e-12)  # fmt: skip


def test_columns_in_other_units_are_converted_on_reading(tmp_path):
    p = _w(tmp_path, "time_s,f_s_Hz,T_l_Nm,p_bar,n_T_rad_s,q_p_m3_s,p_x_MPa\n"
                     "0,25,50,150,10,0.001,1\n0.1,25,50,152,10.5,0.0011,1\n")  # fmt: skip
    with pytest.warns(IfmdhWarning, match="column 'p_x_MPa' is ignored"):
        df = data.read_csv(p)
    assert df["p_MPa"].tolist() == pytest.approx([15.0, 15.2])
    assert df["n_T_rpm"].tolist() == pytest.approx(
        [10 * 60 / (2 * math.pi), 10.5 * 60 / (2 * math.pi)]
    )
    assert df["q_p_Lmin"].tolist() == pytest.approx([60.0, 66.0])
    cols = df.attrs["columns"]
    assert cols["converted"] == {"p_bar": "p_MPa", "n_T_rad_s": "n_T_rpm", "q_p_m3_s": "q_p_Lmin"}
    assert cols["ignored"] == ["p_x_MPa"]
    assert data.output_columns(df) == ["n_T_rpm", "p_MPa", "q_p_Lmin"]
    # validating again (as every consumer does) keeps the record and its conversion record
    again = data.validate(df)
    assert again["p_MPa"].tolist() == df["p_MPa"].tolist()
    assert again.attrs["columns"]["converted"] == cols["converted"]


def test_a_unit_of_another_quantity_is_an_error(tmp_path, capsys):
    with pytest.raises(DataError, match=r"column 'p_rpm': 'rpm' is a unit of speed, not of "
                                        r"pressure; a pressure column may be in MPa, bar, kPa, "
                                        r"Pa, psi"):  # fmt: skip
        data.validate(pd.DataFrame({"time_s": [0, 1], "p_rpm": [1, 2]}))
    with pytest.raises(DataError, match="'p_MPa' and 'p_bar' are the same quantity"):
        data.validate(pd.DataFrame({"time_s": [0, 1], "p_MPa": [1, 2], "p_bar": [10, 20]}))
    csv = _w(tmp_path, "time_s,f_s_Hz,T_l_Nm,n_T_Lmin\n0,25,50,7\n0.1,25,50,7\n")
    assert cli.main(["diagnose", str(csv), "--params", "paper"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "n_T_Lmin" in err[0] and "rpm, rad_s" in err[0]


def test_every_bad_cell_is_named_at_once():
    vals = ["x"] * 12 + ["1"] * 3
    df = pd.DataFrame({"time_s": np.arange(15.0), "p_MPa": vals, "n_T_rpm": ["1"] * 14 + [""]})
    with pytest.raises(DataError) as exc:
        data.validate(df)
    msg = str(exc.value)
    assert msg.count("is not a number") == 10 and "(and 3 more bad cells)" in msg
    assert msg.startswith("data: column 'p_MPa', data row 1: 'x' is not a number;")


# -- time base, resampling ---------------------------------------------------------------------
def _record(n=200, rate=100.0):
    t = np.arange(n) / rate
    return pd.DataFrame({"time_s": t, "f_s_Hz": 25.0, "T_l_Nm": 50.0,
                         "p_MPa": 5 + np.sin(t)})  # fmt: skip


def test_a_non_uniform_time_base_names_the_row_its_spacing_and_the_tolerance():
    import ifmdh_tf

    rec = _record()
    rec.loc[120:, "time_s"] += 0.005  # one spacing of 15 ms in a 10 ms record
    with pytest.raises(DataError, match=r"data row 121 comes 0.015 s after the one before, "
                                        r"the median spacing is 0.01 s, the tolerance ±20%"):  # fmt: skip
        ifmdh_tf.diagnose(rec, "paper")


def test_resample_puts_a_jittered_gappy_record_on_a_grid():
    rng = np.random.default_rng(3)
    t = np.sort(np.concatenate([np.arange(0, 1, 0.01) + rng.uniform(-3e-3, 3e-3, 100),
                                np.arange(1.2, 2, 0.01)]))  # fmt: skip
    rec = data.validate(pd.DataFrame({"time_s": t, "p_MPa": 2.0 * t + 1.0}))
    out, notes = data.resample(rec, 100.0)
    assert np.allclose(np.diff(out["time_s"]), 0.01)
    assert np.allclose(out["p_MPa"], 2.0 * out["time_s"] + 1.0)  # linear data: exact
    gaps = [n for n in notes if "gap" in n]
    assert len(gaps) == 1 and "bridged by a straight line" in gaps[0]
    for bad in (0.0, -5.0, math.nan, "x"):
        with pytest.raises(DataError, match="resample rate"):
            data.resample(rec, bad)


@pytest.mark.parametrize("rate", ["0", "-10", "nan"])
def test_cli_resample_must_be_positive(tmp_path, capsys, rate):
    csv = _w(tmp_path, "time_s,f_s_Hz,T_l_Nm,p_MPa\n0,25,50,7\n0.1,25,50,7\n")
    assert cli.main(["diagnose", str(csv), "--params", "paper", f"--resample={rate}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--resample must be a positive, finite rate" in err[0]


# -- clipping ----------------------------------------------------------------------------------
def test_clipped_runs_are_found_and_smooth_extremes_are_not():
    rng = np.random.default_rng(0)
    t = np.linspace(0, 6, 1200)
    clean = 3 + np.sin(t)
    y = np.clip(clean + rng.normal(0, 0.02, t.size), -np.inf, 3.8)
    keep = clipping.clipped_mask(y)
    assert np.all(y[~keep] == 3.8) and 0.1 < np.mean(~keep) < 0.3
    # a noise-free trace holding its minimum (a steady start) is not a sensor limit
    flat = np.concatenate([np.full(100, 2.0), 2.0 + np.linspace(0, 1, 500) ** 2])
    assert clipping.clipped_mask(flat).all()
    # isolated repeats shorter than CLIP_RUN are not clipping
    z = rng.normal(0, 1, 500)
    z[10 : 10 + clipping.CLIP_RUN - 1] = z.max() + 1
    assert clipping.clipped_mask(z).all()


def test_the_clipping_note_names_channel_value_and_share():
    rng = np.random.default_rng(2)
    rec = _record(1000)
    rec["p_MPa"] = np.minimum(rec["p_MPa"] + rng.normal(0, 0.01, 1000), 5.5)
    found = clipping.find_clipping(rec, ["p_MPa"])
    share = float(np.mean(~found.keep["p_MPa"]))  # runs of >= 5 only: not every 5.5
    assert 0.35 < share <= float(np.mean(rec["p_MPa"] == 5.5))
    assert found.notes == [f"p_MPa is clipped at 5.5 ({share:.1%} of the samples, runs of at "
                           "least 5); those samples are left out of the residuals, the noise "
                           "estimate and the fits"]  # fmt: skip
    rec["p_MPa"] = np.minimum(rec["p_MPa"], 5.1)
    assert (
        "more than half of the channel is lost" in clipping.find_clipping(rec, ["p_MPa"]).notes[0]
    )


def test_a_channel_clipped_everywhere_is_refused(tmp_path, capsys):
    rec = _record()
    rec["T_sh_Nm"] = 250.0
    with pytest.raises(DataError, match="channel 'T_sh_Nm' reads 250 at every sample"):
        clipping.find_clipping(rec, ["p_MPa", "T_sh_Nm"])
    csv = tmp_path / "r.csv"
    data.write_csv(rec, csv)
    assert cli.main(["diagnose", str(csv), "--params", "paper"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'T_sh_Nm' reads 250 at every sample" in err[0]


def test_masked_samples_count_neither_in_the_noise_nor_in_the_whitening():
    rng = np.random.default_rng(1)
    n = 4000
    r = rng.normal(0, 0.3, n)
    keep = np.ones(n, bool)
    keep[1000:1600] = False
    dirty = r.copy()
    dirty[~keep] = 40.0  # a clipped run: huge residual
    nm = estimate_noise({"p_MPa": dirty * keep}, 20, 1e-3, keep={"p_MPa": keep}).channels["p_MPa"]
    assert nm.sigma == pytest.approx(0.3, rel=0.05)
    m = ChannelNoise(white=0.3, ar=0.0, phi=0.0, dt=1e-3, keep=keep)
    assert np.allclose(m.whiten(dirty / 0.3), m.whiten(np.where(keep, dirty, 0.0) / 0.3))
    assert not np.allclose(
        m.whiten(dirty / 0.3), ChannelNoise(0.3, 0.0, 0.0, 1e-3).whiten(dirty / 0.3)
    )


# -- standstill --------------------------------------------------------------------------------
def test_the_orifice_slope_is_finite_at_zero_pressure():
    assert math.isfinite(runtime.SCALAR_FUNCS["ssqrt_d"](0.0))
    assert np.all(np.isfinite(runtime.NUMPY_FUNCS["ssqrt_d"](np.array([0.0, -0.0, 1e-9]))))
    assert runtime.SCALAR_FUNCS["ssqrt_d"](4e6) == pytest.approx(0.5 / 2000.0)
    assert start_state("paper", 0.0, 0.0).tolist() == [0.0] * 7


def test_sensitivities_of_a_record_from_standstill_match_finite_differences():
    import ifmdh_tf
    from ifmdh_tf.fit import sensitivities

    t = np.arange(0, 2.0, 0.01)
    rec = pd.DataFrame({"time_s": t, "f_s_Hz": np.clip((t - 0.2) * 40, 0, 30),
                        "T_l_Nm": np.clip((t - 0.2) * 60, 0, 40)})  # fmt: skip
    p = ifmdh_tf.presets.paper().with_effect("turbulent_leakage", k=0.0)
    key = "effects.turbulent_leakage.k"
    s = sensitivities(p, rec, (key,), rtol=1e-8).channel("p_MPa")[1][:, 0]
    h = 1e-10  # the response is nonlinear in k: the one-sided difference errs by O(h)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IfmdhWarning)
        hi = ifmdh_tf.simulate(p.replace({key: h}), rec, rtol=1e-10)["p_MPa"].to_numpy()
        lo = ifmdh_tf.simulate(p, rec, rtol=1e-10)["p_MPa"].to_numpy()
    fd = (hi - lo) / h
    assert np.all(np.isfinite(s)) and np.max(np.abs(s)) > 0
    assert np.max(np.abs(s - fd)) < 0.005 * np.max(np.abs(fd))


# -- evidence, unit mix-ups --------------------------------------------------------------------
def test_story_weights_and_unit_mixups():
    w = evidence.story_weights({"nominal": 0.0, "a": 100.0, "b": 96.0})
    assert sum(w.values()) == pytest.approx(1.0)
    assert w["a"] / w["b"] == pytest.approx(math.exp(2.0))
    gain = [{"effect": "sensor_gain", "parameters": {"channel": "p_MPa", "gain": 144.0}}]
    assert evidence.unit_notes(gain, {}, {}) == [
        "p_MPa reads 145 x the model: a pressure logged in psi?"
    ]
    rad = [{"effect": "sensor_gain", "parameters": {"channel": "n_T_rpm",
                                                    "gain": 1 / 9.549 - 1}}]  # fmt: skip
    assert "a speed logged in rad_s?" in evidence.unit_notes(rad, {}, {})[0]
    small = [{"effect": "sensor_gain", "parameters": {"channel": "p_MPa", "gain": 0.04}}]
    assert evidence.unit_notes(small, {}, {}) == []
    recal = evidence.unit_notes([], {"pump.D_p": 1e-4}, {"pump.D_p": 1e-7})
    assert recal and "1000 x its nominal value" in recal[0]


def test_the_runner_up_note_and_the_progress_switch(monkeypatch):
    from ifmdh_tf.diagnosis import pipeline

    dbic = {"nominal": 0.0, "parameters": 50.0, "rotor_heating": 46.0}
    w = evidence.story_weights(dbic)
    note = evidence.runner_up(w, dbic, 10.0, [])
    assert len(note) == 1 and note[0].startswith("the evidence is split: parameters (weight 0.88)")
    assert "rotor_heating (weight 0.12)" in note[0]
    assert evidence.runner_up(w, dbic, 10.0, ["... rotor_heating ..."]) == []  # said already
    assert evidence.runner_up(w, {"nominal": 0.0, "parameters": 50.0}, 10.0, []) == []
    # the bar: off unless asked or stderr is a terminal
    assert pipeline._progress(False).disable and not pipeline._progress(True).disable
    monkeypatch.setattr("sys.stderr", type("T", (), {"isatty": lambda self: True,
                                                     "write": lambda self, s: None,
                                                     "flush": lambda self: None})())  # fmt: skip
    assert not pipeline._progress(None).disable
    monkeypatch.undo()
    assert pipeline._progress(None).disable  # pytest's captured stderr is no terminal
