"""Condition monitoring (ifmdh_tf.monitor, ifmdh monitor): sequences of synthetic records with
a known story - a linear drift of a declared parameter, an effect that appears, a sensor
offset that appears, nothing at all - and the trend table's file behaviour (order, resume,
a killed run, bad input)."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import ifmdh_tf
from ifmdh_tf import synthetic
from ifmdh_tf.cli import main
from ifmdh_tf.monitoring import trend as tr
from ifmdh_tf.monitoring.records import natural_key
from ifmdh_tf.simulation import data

ROOT = Path(__file__).resolve().parents[1]
C_PP = 3.392e-12
CHANNELS = ["p_MPa", "n_m_rpm"]


@pytest.fixture(scope="module")
def paper():
    return ifmdh_tf.presets.paper()


@pytest.fixture(scope="module")
def inputs():
    # 3 s at 50 Hz of the randomised bench protocol: every operating region, 151 samples
    return synthetic.protocol(3, duration=3.0, sample_rate=50.0)


def sequence(paper, inputs, n, *, drift=0.0, effect=None, start=None, seed=0):
    """``n`` records: pump.C_pp grows by ``drift`` (share of nominal) per record; ``effect``
    (name, values) is present from record ``start`` on."""
    out = []
    for d in range(n):
        truth = paper.replace({"pump.C_pp": C_PP * (1 + drift * d)})
        if effect is not None and d >= start:
            truth = synthetic.hidden(effect[0], truth, **effect[1])
        out.append(synthetic.record(truth, inputs, channels=CHANNELS, seed=100 * seed + d))
    return out


# -- the statistics alone ------------------------------------------------------------------
def test_trend_recovers_a_weighted_slope_and_its_error_is_calibrated():
    """Unequal standard errors: over 400 series the slope's z-score has unit spread (the
    weighted estimator's standard error is right) and a zero slope is flagged at about
    ALPHA (binomial bound)."""
    rng = np.random.default_rng(0)
    x = np.arange(15.0)
    s = rng.uniform(0.05, 0.3, x.size)
    z, flags = [], 0
    for _ in range(400):
        y = 2.0 + 0.03 * x + s * rng.standard_normal(x.size)
        t = tr.trend(x, y, s, last=14)
        z.append((t["slope_per_record"] - 0.03) / t["stderr"])
        y0 = 2.0 + s * rng.standard_normal(x.size)
        flags += tr.trend(x, y0, s, last=14)["significant"]
    assert 0.85 < np.std(z) < 1.15 and abs(np.mean(z)) < 0.15
    assert flags <= 6  # expected 2 at ALPHA = 0.005; P(> 6) < 0.5 %


def test_trend_is_robust_to_one_bad_record_and_inflates_for_extra_scatter():
    x = np.arange(12.0)
    s = np.full(12, 0.1)
    y = 1.0 + 0.05 * x + s * np.random.default_rng(1).standard_normal(12)
    bad = y.copy()
    bad[5] += 3.0  # one odd record: 30 sigma
    t, tb = tr.trend(x, y, s, last=11), tr.trend(x, bad, s, last=11)
    assert abs(tb["slope_per_record"] - t["slope_per_record"]) < 2 * t["stderr"]
    assert t["last"] == pytest.approx(1.0 + 0.05 * 11, abs=3 * 0.1)
    # standard errors claimed 5x too small: the scatter restores the slope's error
    x = np.arange(40.0)
    s = np.full(40, 0.1)
    y = 1.0 + 0.05 * x + s * np.random.default_rng(3).standard_normal(40)
    right, small = tr.trend(x, y, s, last=39), tr.trend(x, y, s / 5, last=39)
    assert small["stderr"] == pytest.approx(right["stderr"], rel=0.3)
    assert small["birge"] == pytest.approx(5.0, rel=0.3)


def test_shifts_finds_a_step_not_a_drift_and_nulls_stay_clean():
    rng = np.random.default_rng(2)
    x = np.arange(16.0)
    s = rng.uniform(0.05, 0.2, x.size)
    drift = 1.0 + 0.1 * x + s * rng.standard_normal(x.size)
    assert tr.shifts(x, drift, s) == []
    step = 1.0 + 0.02 * x + 1.0 * (x >= 9) + s * rng.standard_normal(x.size)
    found = tr.shifts(x, step, s)
    assert len(found) == 1 and found[0][0] == 9
    assert found[0][2] - found[0][1] == pytest.approx(1.0 + 0.02, abs=0.3)
    false = sum(bool(tr.shifts(x, 1.0 + s * rng.standard_normal(x.size), s)) for _ in range(300))
    assert false <= 5  # Bonferroni over the splits keeps it below ALPHA: expected <= 1.5


def test_presence_changes_ignore_one_record_blips():
    assert tr.presence_changes([False, True, False, False, False]) == []
    assert tr.presence_changes([False, False, True, True, True]) == [(2, "appears")]
    assert tr.presence_changes([True, True, True, False]) == []  # not yet for two records
    assert tr.presence_changes([False] * 3 + [True] * 3 + [False] * 2) == [
        (3, "appears"),
        (6, "disappears"),
    ]


# -- sequences of diagnoses ------------------------------------------------------------------
def test_a_linear_leakage_drift_is_recovered_within_its_uncertainty(paper, inputs):
    recs = sequence(paper, inputs, 6, drift=0.05)
    res = ifmdh_tf.monitor(recs, paper, recalibrate=["pump.C_pp"], effects=(), workers=1)
    t = res.trends["pump.C_pp"]
    true = 0.05 * C_PP
    assert abs(t["slope_per_record"] - true) < 3 * t["stderr"], (t, true)
    assert t["significant"]
    assert t["last"] == pytest.approx(C_PP * 1.25, rel=0.02)
    assert res.changes == []
    # every record carries its estimate, the first (consistent) one included
    assert res.table["pump.C_pp"].notna().all() and res.table["verdict"].iloc[0] == "consistent"
    assert (res.table["pump.C_pp_stderr"] > 0).all()


def test_friction_that_appears_is_a_change_found_within_one_record(paper, inputs):
    recs = sequence(paper, inputs, 6, drift=0.03, effect=("coulomb_friction_motor",
                    {"T_c": 4.0}), start=3)  # fmt: skip
    res = ifmdh_tf.monitor(recs, paper, recalibrate=["pump.C_pp"],
                           effects=("coulomb_friction_motor", "coulomb_friction_pump"),
                           workers=1)  # fmt: skip
    appear = [c for c in res.changes if c["what"] == "coulomb_friction_motor appears"]
    assert len(appear) == 1 and abs(appear[0]["index"] - 3) <= 1, res.changes
    assert appear[0]["before"] is None and appear[0]["after"] == pytest.approx(4.0, rel=0.1)
    assert "effects.coulomb_friction_motor.T_c" in res.table
    assert res.table["effects.coulomb_friction_motor.T_c"].iloc[:2].isna().all()
    # the leakage trend goes on across the change
    t = res.trends["pump.C_pp"]
    assert abs(t["slope_per_record"] - 0.03 * C_PP) < 3 * t["stderr"]


def test_a_pressure_sensor_offset_that_appears_is_found(paper, inputs):
    recs = sequence(paper, inputs, 6, effect=("sensor_offset", {"channel": "p_MPa",
                    "offset": 0.3}), start=3)  # fmt: skip
    res = ifmdh_tf.monitor(recs, paper, recalibrate=["pump.C_pp"], effects=("sensor_offset",),
                           workers=1)  # fmt: skip
    key = "effects.sensor_offset.p_MPa.offset"
    assert key in res.table and key + "_stderr" in res.table
    appear = [c for c in res.changes if c["what"] == "sensor_offset.p_MPa appears"]
    assert len(appear) == 1 and abs(appear[0]["index"] - 3) <= 1, res.changes
    assert appear[0]["after"] == pytest.approx(0.3, abs=0.05)
    assert not res.trends["pump.C_pp"]["significant"]


def test_null_sequences_report_no_change(paper, inputs):
    """Two null sequences of five records.  With one key, a sequence raises a false alarm
    with probability at most about 2·ALPHA = 1 % (trend test plus the Bonferroni step
    search; a spurious effect needs two records in a row at the diagnosis' own 1 %), so
    both are clean with probability > 97 %; the benchmark measures the rate on more."""
    for seed in (1, 2):
        recs = sequence(paper, inputs, 5, seed=seed)
        res = ifmdh_tf.monitor(recs, paper, recalibrate=["pump.C_pp"],
                               effects=("coulomb_friction_motor",), workers=1)  # fmt: skip
        assert res.changes == [], res.changes
        assert not any(t["significant"] for t in res.trends.values()), res.trends


def test_local_processes_and_a_dask_cluster_give_identical_rows(paper, inputs):
    distributed = pytest.importorskip("distributed")
    recs = sequence(paper, inputs, 3, drift=0.05)
    local = ifmdh_tf.monitor(recs, paper, recalibrate=["pump.C_pp"], effects=(), workers=2)
    assert local.engine == "processes (2)"
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:  # fmt: skip
        dask = ifmdh_tf.monitor(recs, paper, recalibrate=["pump.C_pp"], effects=(),
                                scheduler=cluster.scheduler_address)  # fmt: skip
    assert dask.engine.startswith("dask")
    pd.testing.assert_frame_equal(local.table, dask.table, check_exact=True)
    assert local.to_dict() == dask.to_dict()


# -- files, order, resume, bad input ---------------------------------------------------------
def _write(recs, folder: Path, names, times=None) -> list:
    paths = []
    for i, (rec, name) in enumerate(zip(recs, names, strict=True)):
        p = folder / name
        data.write_csv(rec, p)
        if times is not None:
            p.write_text(f"# recorded: {times[i]}\n" + p.read_text())
        paths.append(p)
    return paths


def test_data_files_accept_a_recorded_comment_line(tmp_path, paper, inputs):
    rec = sequence(paper, inputs, 1)[0]
    (p,) = _write([rec], tmp_path, ["r.csv"], times=["2026-03-02T06:00:00"])
    back = data.read_csv(p, need_inputs=True)
    pd.testing.assert_frame_equal(back, data.validate(rec, need_inputs=True))
    p.write_text("# a note\ntime_s,p_MPa\n0,x\n")  # the other checks still apply
    with pytest.raises(ifmdh_tf.DataError, match="'x' is not a number"):
        data.read_csv(p)


def test_order_by_recorded_time_else_natural_names(tmp_path, paper, inputs, capsys):
    assert sorted(["day10", "day2", "Day1"], key=natural_key) == ["Day1", "day2", "day10"]
    recs = sequence(paper, inputs, 3)
    names = ["day2.csv", "day10.csv", "day1.csv"]
    # recorded times reverse the name order
    _write(recs, tmp_path, names, times=["2026-03-03T06:00", "2026-03-01T06:00",
                                         "2026-03-02T06:00"])  # fmt: skip
    rc = main(["monitor", str(tmp_path / "day*.csv"), "--params", "paper", "--out",
               str(tmp_path / "t.csv"), "--json", str(tmp_path / "s.json"), "--workers", "1",
               "--quiet", "--recalibrate", "pump.C_pp"])  # fmt: skip
    assert rc == 0
    t = pd.read_csv(tmp_path / "t.csv", keep_default_na=False)
    assert [Path(r).name for r in t["record"]] == ["day10.csv", "day1.csv", "day2.csv"]
    assert t["recorded"].tolist()[0] == "2026-03-01T06:00:00"
    assert json.loads((tmp_path / "s.json").read_text())["order"] == "recorded"
    # one record without a time: natural name order
    (tmp_path / "day1.csv").write_text(data.read_csv(tmp_path / "day1.csv").to_csv(index=False))
    assert main(["monitor", str(tmp_path), "--params", "paper", "--out", str(tmp_path / "t.csv"),
                 "--json", str(tmp_path / "s.json"), "--workers", "1", "--quiet",
                 "--recalibrate", "pump.C_pp"]) == 0  # fmt: skip
    t = pd.read_csv(tmp_path / "t.csv", keep_default_na=False)
    assert [Path(r).name for r in t["record"]] == ["day1.csv", "day2.csv", "day10.csv"]
    s = json.loads((tmp_path / "s.json").read_text())
    assert s["order"] == "name" and s["records"] == 3  # t.csv in the folder is not a record
    assert "resuming, 3 of 3" in capsys.readouterr().err  # nothing was diagnosed again


def test_bad_input_is_one_line_and_exit_2(tmp_path, paper, inputs, capsys):
    out = str(tmp_path / "t.csv")
    assert main(["monitor", str(tmp_path / "nothing*.csv"), "--params", "paper", "--out", out,
                 "--quiet"]) == 2  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no record matches" in err[0]
    rec = sequence(paper, inputs, 1)[0]
    data.write_csv(rec, tmp_path / "a.csv")
    data.write_csv(rec.drop(columns=["n_m_rpm"]), tmp_path / "b.csv")
    assert main(["monitor", str(tmp_path), "--params", "paper", "--out", out, "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "records differ in their channels" in err[0]
    # nothing could be diagnosed: every record fails, the table still lists them
    (tmp_path / "a.csv").write_text("time_s,f_s_Hz,T_l_Nm,p_MPa\n0,25,50,x\n")
    (tmp_path / "b.csv").write_text("not a record")
    assert main(["monitor", str(tmp_path), "--params", "paper", "--out", out, "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "no record could be diagnosed (2 failed" in err
    t = pd.read_csv(out, keep_default_na=False)
    assert len(t) == 2 and (t["error"] != "").all()


def test_a_failed_record_is_a_row_and_the_others_go_on(tmp_path, paper, inputs):
    recs = sequence(paper, inputs, 2, drift=0.05)
    _write(recs, tmp_path, ["r1.csv", "r3.csv"])
    short = recs[0].iloc[:20]  # too short to diagnose: the diagnosis refuses it
    data.write_csv(short, tmp_path / "r2.csv")
    res = ifmdh_tf.monitor([tmp_path], paper, recalibrate=["pump.C_pp"], effects=(),
                           workers=1, out=tmp_path / "trend.csv")  # fmt: skip
    assert [Path(f["record"]).name for f in res.failed] == ["r2.csv"]
    assert "at least 50" in res.failed[0]["error"]
    assert res.table["error"].tolist()[0] == "" and res.table["error"].tolist()[2] == ""
    assert res.to_dict()["failed"] == res.failed
    assert math.isnan(res.table["pump.C_pp"].iloc[1])


def test_figure_and_html_report_link_each_record(tmp_path, paper, inputs):
    recs = sequence(paper, inputs, 4, effect=("coulomb_friction_motor", {"T_c": 4.0}),
                    start=2)  # fmt: skip
    _write(recs, tmp_path, [f"day{i}.csv" for i in range(4)])
    html = tmp_path / "report.html"
    assert main(["monitor", *(str(tmp_path / f"day{i}.csv") for i in range(4)), "--params",
                 "paper", "--recalibrate", "pump.C_pp", "--out", str(tmp_path / "t.csv"),
                 "--plot", str(tmp_path / "trend.png"), "--html", str(html), "--workers", "1",
                 "--quiet"]) == 0  # fmt: skip
    page = html.read_text()
    assert "coulomb_friction_motor appears" in page and 'src="trend.png"' in page
    for i in range(4):
        link = next(p for p in (tmp_path / "report_records").iterdir() if p.name.startswith(
            f"day{i}-"))  # fmt: skip
        assert f'href="report_records/{link.name}"' in page
        assert link.read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "trend.png").stat().st_size > 10_000


def test_a_killed_run_loses_no_finished_record_and_resumes(tmp_path, paper, inputs):
    """SIGKILL the command as soon as the table has a row; the table is then whole (every
    row parses, none is torn), and the resumed run diagnoses only the rest."""
    recs = sequence(paper, inputs, 3, drift=0.05)
    _write(recs, tmp_path, ["d1.csv", "d2.csv", "d3.csv"])
    out = tmp_path / "t.csv"
    cmd = [sys.executable, "-m", "ifmdh_tf.cli", "monitor", str(tmp_path / "d*.csv"),
           "--params", "paper", "--recalibrate", "pump.C_pp", "--out", str(out),
           "--workers", "1", "--quiet"]  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 300
    rows = 0
    while time.monotonic() < deadline and proc.poll() is None:
        if out.exists():
            rows = len(pd.read_csv(out, keep_default_na=False).query("verdict != ''"))
            if rows:
                break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert rows >= 1
    first = pd.read_csv(out, keep_default_na=False)
    assert list(first.columns[:5]) == ["record", "index", "recorded", "verdict", "effects"]
    done = first[first["verdict"] != ""]
    assert [str(tmp_path / n) for n in ("d1.csv", "d2.csv", "d3.csv")][: len(done)] == done[
        "record"
    ].tolist()
    again = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    assert f"resuming, {len(done)} of 3" in again.stderr or len(done) == 3
    final = pd.read_csv(out, keep_default_na=False)
    assert len(final) == 3 and (final["error"] == "").all()
    pd.testing.assert_frame_equal(final.iloc[: len(done)], done, check_exact=True)
