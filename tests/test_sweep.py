"""Batch sweeps: configuration checks, numbers, failures, resume, executors, CLI."""

import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import xarray as xr

import ifmdh_tf
from ifmdh_tf.analysis.stiffness import speed_stiffness
from ifmdh_tf.cli import main
from ifmdh_tf.errors import ParameterError, SimulationError
from ifmdh_tf.sweeps import sweep, tasks
from ifmdh_tf.sweeps.sweep import load_config, parse_config, run_sweep

ALL = ["steady", "stiffness.paper", "stiffness.secant", "stiffness.local", "poles"]


def _cfg(**over):
    base = {
        "params": "paper",
        "compute": ALL,
        "chunk_size": 5,
        "grid": {"T_l": [0.0, 120.0, 700.0], "f_s": [22.0, 35.0], "reducer.ratio": [1.0, 3.0]},
        "fixed": {"reducer.efficiency": 0.95},
    }
    base.update(over)
    return base


@pytest.fixture(scope="module")
def embedded():
    return run_sweep(parse_config(_cfg()), progress=False)


def _same(a, b):
    assert set(a.data_vars) == set(b.data_vars)
    for v in a.data_vars:
        if v == "reason":
            assert (a[v].values.astype(str) == b[v].values.astype(str)).all()
        else:
            np.testing.assert_array_equal(a[v].values, b[v].values, err_msg=v)


# --- configuration ---------------------------------------------------------------------------
@pytest.mark.parametrize(
    "change, match",
    [
        ({"grid": {"f_s": [30.0], "T_l": [10.0], "pump.C_xx": [1.0]}}, "'pump.C_xx' is not"),
        ({"grid": {"f_s": [30.0], "T_l": []}}, "grid 'T_l' is empty"),
        ({"grid": {"f_s": {"start": 10, "stop": 20, "num": 0}, "T_l": [1.0]}}, "'f_s' is empty"),
        ({"grid": {"f_s": {"start": 10, "stop": 20}, "T_l": [1.0]}}, "missing 'num'"),
        (
            {"grid": {"f_s": [30.0], "T_l": [1.0], "reducer.ratio": [2.0, 0.5]}},
            "grid 'reducer.ratio' value 0.5: .*must be >= 1",
        ),
        (
            {"grid": {"f_s": [30.0], "T_l": [1.0], "reducer.efficiency": [1.5]}, "fixed": {}},
            "must be in \\(0, 1\\]",
        ),
        ({"grid": {"f_s": [30.0, -5.0], "T_l": [1.0]}}, "positive"),
        ({"grid": {"f_s": [30.0, 30.0], "T_l": [1.0]}}, "repeats the value 30"),
        ({"grid": {"f_s": [30.0], "T_l": ["a"]}}, "must be numbers"),
        ({"grid": {"f_s": [30.0]}}, "'T_l' is neither"),
        ({"grid": {"f_s": [30.0], "T_l": [1.0]}, "fixed": {"T_l": 3.0}}, "both in \\[grid\\] and"),
        ({"grid": {}}, "non-empty"),
        ({"compute": ["steady", "stiffness.tangent"]}, "unknown item 'stiffness.tangent'"),
        ({"compute": []}, "non-empty"),
        ({"params": "no_such_file.toml"}, "not found"),
        ({"chunk_size": 0}, "chunk_size"),
        ({"colour": "red"}, "unknown key 'colour'"),
        (
            {
                "grid": {
                    "f_s": [30.0],
                    "T_l": [1.0],
                    "pump.C_pp": [0.0, -5e-13],
                    "hydraulic_motor.C_pm": [1e-13, 5e-13],
                }
            },
            "grid combination",
        ),
    ],
)
def test_bad_configs_are_one_line_errors(change, match):
    with pytest.raises(ParameterError, match=match) as exc:
        parse_config(_cfg(**change))
    assert "\n" not in str(exc.value)


def test_missing_required_keys():
    for key in ("params", "compute", "grid"):
        d = _cfg()
        del d[key]
        with pytest.raises(ParameterError, match=f"missing '?\\[?{key}"):
            parse_config(d)


def test_config_file_errors(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("params = 'paper'\ncompute = [\n")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_config(bad)
    with pytest.raises(ParameterError, match="not found"):
        load_config(tmp_path / "missing.toml")


def test_params_file_is_relative_to_the_config(tmp_path):
    ifmdh_tf.save_params(ifmdh_tf.presets.e_motor2(), tmp_path / "motor2.toml")
    cfg_path = tmp_path / "cfg.toml"
    cfg_path.write_text('params = "motor2.toml"\ncompute = ["steady"]\n'
                        "[grid]\nf_s = [30.0]\nT_l = [50.0]\n")  # fmt: skip
    cfg = load_config(cfg_path)
    assert cfg.params.motor.R_r == ifmdh_tf.presets.e_motor2().motor.R_r
    assert cfg.text.startswith('params = "motor2.toml"')


# --- numbers ------------------------------------------------------------------------------------
def test_dataset_layout_and_provenance(embedded):
    ds = embedded
    assert ds["K_s_secant"].dims == ("T_l", "f_s", "reducer.ratio")
    assert ds["pole_re"].dims == ("T_l", "f_s", "reducer.ratio", "pole")
    assert ds["n_T_rpm"].attrs["units"] == "rpm" and ds["q_p_Lmin"].attrs["units"] == "L/min"
    assert ds["K_s_local"].attrs["units"] == "N·m/rpm"
    assert ds["f_s"].attrs["units"] == "Hz" and ds["reducer.ratio"].attrs["units"] == "-"
    assert ds.attrs["ifmdh_tf_version"] == ifmdh_tf.__version__
    params = json.loads(ds.attrs["params_json"])
    assert params["reducer.efficiency"] == 0.95
    assert json.loads(ds.attrs["params_provenance"])["motor.R_r"] == "calibrated"


def test_sweep_values_match_direct_calls(embedded, paper):
    ds = embedded
    for T, f, r in [(0.0, 22.0, 1.0), (120.0, 35.0, 3.0), (700.0, 35.0, 3.0)]:
        p = paper.replace({"reducer.ratio": r, "reducer.efficiency": 0.95})
        sel = ds.sel(T_l=T, f_s=f, **{"reducer.ratio": r})
        op = ifmdh_tf.steady_state(p, f, T)
        for ch in ("n_e_rpm", "n_T_rpm", "p_MPa", "q_m_Lmin", "T_sh_Nm"):
            assert float(sel[ch]) == pytest.approx(op[ch], rel=1e-12)
        for d in ("paper", "secant", "local"):
            k = float(speed_stiffness(p, f, T, definition=d))
            assert float(sel[f"K_s_{d}"]) == pytest.approx(k, rel=1e-12)
        lin = ifmdh_tf.linearize(p, f, T)
        poles = np.linalg.eigvals(lin.A)
        got = sel["pole_re"].values + 1j * sel["pole_im"].values
        np.testing.assert_allclose(np.sort_complex(got), np.sort_complex(poles), rtol=1e-9)
        assert str(sel["reason"].values) == ""


def test_failed_points_are_nan_with_reason(embedded):
    # 700 N·m at r = 1 needs 90 MPa: with the bench's relief valve (the paper's model has
    # none) the valve opens and the signed load drives the motor backwards - a steady state,
    # but none of the bench: the limits variable says so
    valve = {"relief_valve.P_crack": 42e6, "relief_valve.K": 55e-6 * 3300 / 60 / 4.2e6}
    with_valve = run_sweep(parse_config(_cfg(
        grid={"T_l": [700.0], "f_s": [22.0], "reducer.ratio": [1.0]},
        fixed={"reducer.efficiency": 0.95, **valve})), progress=False)  # fmt: skip
    rev = with_valve.sel(T_l=700.0, f_s=22.0, **{"reducer.ratio": 1.0})
    assert str(rev["reason"].values) == "" and float(rev["n_m_rpm"]) < 0
    assert "reversed" in str(rev["limits"].values).split(",")
    # without the valve the e-motor would have to carry it: beyond its breakdown torque
    none = embedded.sel(T_l=700.0, f_s=22.0, **{"reducer.ratio": 1.0})
    assert "breakdown torque" in str(none["reason"].values)
    # with r = 3 the same load is carried, inside the envelope
    ok = embedded.sel(T_l=700.0, f_s=22.0, **{"reducer.ratio": 3.0})
    assert str(ok["reason"].values) == "" and str(ok["limits"].values) == ""
    # beyond the e-motor's breakdown torque there is no steady state at all
    ds = run_sweep(parse_config(_cfg(grid={"T_l": [0.0, 5000.0], "f_s": [22.0]})), progress=False)
    bad = ds.sel(T_l=5000.0, f_s=22.0)
    assert "breakdown torque" in str(bad["reason"].values)
    assert np.isnan(float(bad["n_T_rpm"])) and np.isnan(float(bad["K_s_secant"]))
    assert np.all(np.isnan(bad["pole_re"].values))
    assert ds.attrs["failed_points"] == int((ds["reason"] != "").sum()) == 1


def test_a_solver_failure_fails_only_its_point(monkeypatch):
    real = tasks.evaluate

    def flaky(params, f, T, compute, controller=None, omega=None):
        if np.any(f == 35.0) and np.any(T == 120.0) and params.reducer.ratio == 3.0:
            if f.size == 1 and T[0] == 120.0 and f[0] == 35.0:
                raise SimulationError("solver exploded")
            if f.size > 1:
                raise SimulationError("solver exploded")
        return real(params, f, T, compute, controller, omega)

    monkeypatch.setattr(tasks, "evaluate", flaky)
    ds = run_sweep(parse_config(_cfg()), progress=False)
    sel = ds.sel(T_l=120.0, f_s=35.0, **{"reducer.ratio": 3.0})
    assert str(sel["reason"].values) == "failed: SimulationError: solver exploded"
    assert np.isnan(float(sel["K_s_local"]))
    ok = ds.sel(T_l=0.0, f_s=35.0, **{"reducer.ratio": 3.0})
    assert str(ok["reason"].values) == "" and np.isfinite(float(ok["K_s_local"]))


@pytest.mark.parametrize("exc", [TypeError("bad operand"), KeyError("x"), RuntimeError("bug")])
def test_any_other_exception_stops_the_sweep(monkeypatch, exc):
    """A bug is not a NaN point: it propagates with its traceback."""

    def buggy(params, f, T, compute, controller=None, omega=None):
        raise exc

    monkeypatch.setattr(tasks, "evaluate", buggy)
    with pytest.raises(type(exc)):
        run_sweep(parse_config(_cfg()), progress=False)


def test_limits_variable_and_summary(tmp_path, capsys):
    cfg = parse_config({"params": "paper", "compute": ["steady"],
                        "grid": {"f_s": [30.0], "T_l": [-300.0, 100.0, 330.0, 5000.0]}})  # fmt: skip
    ds = run_sweep(cfg, progress=False)
    lim = [str(v) for v in ds["limits"].sel(f_s=30.0).values]
    assert lim == ["negative_pressure", "", "P_max", ""]  # 5000 N·m has no values at all
    assert ds.attrs["envelope_points"] == 2
    # the envelope agrees with the steady state's own check, point by point
    for T, want in zip([-300.0, 100.0, 330.0], lim, strict=False):
        assert ifmdh_tf.steady_state(ds_params := cfg.params, 30.0, T, warn=False).limits == want
    del ds_params
    lines = sweep.sweep_summary(ds)
    assert lines[0].startswith("failed point f_s = 30, T_l = 5000: ")
    assert "more than its breakdown torque" in lines[0]
    assert lines[1] == (
        "outside the operating envelope: 2 points (negative_pressure 1, P_max 1); "
        "see the limits variable"
    )
    conf = tmp_path / "s.toml"
    conf.write_text('params = "paper"\ncompute = ["steady"]\n[grid]\nf_s = [30.0]\n'
                    "T_l = [-300.0, 100.0, 330.0, 5000.0]\n")  # fmt: skip
    assert main(["sweep", str(conf), "--out", str(tmp_path / "r.nc")]) == 0
    err = capsys.readouterr().err
    assert "failed point f_s = 30, T_l = 5000" in err and "outside the operating envelope" in err
    with xr.open_dataset(tmp_path / "r.nc") as back:
        assert [str(v) for v in back["limits"].sel(f_s=30.0).values] == lim


def test_netcdf_round_trip(tmp_path, embedded):
    out = tmp_path / "r.nc"
    ds = run_sweep(parse_config(_cfg()), out, progress=False)
    assert out.is_file() and not (tmp_path / "r.nc.partial").exists()
    back = xr.open_dataset(out)
    try:
        _same(ds, back)
        _same(embedded, back)
        assert back["K_s_paper"].attrs["units"] == "N·m/rpm"
        assert back.attrs["config_sha256"] == ds.attrs["config_sha256"]
    finally:
        back.close()


# --- resume -------------------------------------------------------------------------------------
def test_interrupted_sweep_resumes(tmp_path, monkeypatch, embedded):
    out = tmp_path / "r.nc"
    cfg = parse_config(_cfg())
    real = sweep.run_task
    calls = []

    def interrupted(*a):
        if len(calls) == 3:
            raise KeyboardInterrupt
        calls.append(a[1].index)
        return real(*a)

    monkeypatch.setattr(sweep, "run_task", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(cfg, out, progress=False)
    part = tmp_path / "r.nc.partial"
    assert not out.exists()
    assert len(list(part.glob("task_*.npz"))) == 3
    assert not list(part.glob("*.tmp"))  # atomic writes leave no temporaries

    again = []

    def counting(*a):
        again.append(a[1].index)
        return real(*a)

    monkeypatch.setattr(sweep, "run_task", counting)
    n_tasks = len(tasks.split_tasks(cfg)[0])
    ds = run_sweep(cfg, out, progress=False)
    assert sorted(again + calls) == list(range(n_tasks))  # nothing computed twice
    assert out.is_file() and not part.exists()
    _same(ds, embedded)


def test_stale_partial_results_are_discarded(tmp_path, monkeypatch, capsys):
    out = tmp_path / "r.nc"
    real = sweep.run_task
    calls = []

    def interrupted(*a):
        if len(calls) == 2:
            raise KeyboardInterrupt
        calls.append(1)
        return real(*a)

    monkeypatch.setattr(sweep, "run_task", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(parse_config(_cfg()), out, progress=False)
    monkeypatch.setattr(sweep, "run_task", real)
    changed = _cfg(fixed={"reducer.efficiency": 0.9})
    ds = run_sweep(parse_config(changed), out, progress=False)
    assert "discarded 2 partial task files" in capsys.readouterr().err
    p = ifmdh_tf.presets.paper().replace({"reducer.ratio": 3.0, "reducer.efficiency": 0.9})
    k = float(speed_stiffness(p, 35.0, 120.0, definition="secant"))
    assert float(
        ds["K_s_secant"].sel(T_l=120.0, f_s=35.0, **{"reducer.ratio": 3.0})
    ) == pytest.approx(k)


def test_corrupt_partial_file_is_recomputed(tmp_path, monkeypatch, embedded):
    out = tmp_path / "r.nc"
    real = sweep.run_task
    calls = []

    def interrupted(*a):
        if len(calls) == 2:
            raise KeyboardInterrupt
        calls.append(1)
        return real(*a)

    monkeypatch.setattr(sweep, "run_task", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(parse_config(_cfg()), out, progress=False)
    first = sorted((tmp_path / "r.nc.partial").glob("task_*.npz"))[0]
    first.write_bytes(b"not a zip file")
    monkeypatch.setattr(sweep, "run_task", real)
    _same(run_sweep(parse_config(_cfg()), out, progress=False), embedded)


# --- executors ------------------------------------------------------------------------------------
def test_local_processes_give_the_same_numbers(embedded):
    _same(run_sweep(parse_config(_cfg()), workers=2, progress=False), embedded)


def test_dask_local_cluster_gives_the_same_numbers(embedded):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=None) as cluster:  # fmt: skip
        with distributed.Client(cluster) as client:
            ds = run_sweep(parse_config(_cfg()), executor=client, progress=False)
        assert ds.attrs["engine"].startswith("executor")
        _same(ds, embedded)
        ds2 = run_sweep(parse_config(_cfg()), scheduler=cluster.scheduler_address, progress=False)
        assert ds2.attrs["engine"].startswith("dask")
        _same(ds2, embedded)


def test_any_concurrent_futures_executor(embedded):
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(2) as ex:
        _same(run_sweep(parse_config(_cfg()), executor=ex, progress=False), embedded)


def test_executor_argument_errors(monkeypatch):
    cfg = parse_config(_cfg())
    with pytest.raises(ParameterError, match="at most one"):
        run_sweep(cfg, workers=2, scheduler="tcp://127.0.0.1:9")
    with pytest.raises(ParameterError, match="workers"):
        run_sweep(cfg, workers=0)
    with pytest.raises(ParameterError, match="executor must be"):
        run_sweep(cfg, executor=object())
    monkeypatch.setattr(sweep, "SCHEDULER_TIMEOUT", "1s")
    with pytest.raises(ParameterError, match="cannot connect to the Dask scheduler"):
        run_sweep(cfg, scheduler="tcp://127.0.0.1:9", progress=False)


# --- command line -----------------------------------------------------------------------------------
CONFIG = textwrap.dedent(
    """
    params = "paper"
    compute = ["steady", "stiffness.secant"]
    [grid]
    f_s = {start = 20.0, stop = 40.0, num = 3}
    T_l = [50.0, 100.0]
    """
)


def test_cli_sweep_subprocess(tmp_path):
    cfg = tmp_path / "cfg.toml"
    cfg.write_text(CONFIG)
    out = tmp_path / "res.nc"
    r = subprocess.run([sys.executable, "-m", "ifmdh_tf.cli", "sweep", str(cfg), "--out", str(out)],
                       capture_output=True, text=True, timeout=120)  # fmt: skip
    assert r.returncode == 0, r.stderr
    assert "6 points, 0 without values" in r.stdout
    with xr.open_dataset(out) as ds:
        assert dict(ds.sizes) == {"f_s": 3, "T_l": 2}
        k = float(speed_stiffness(ifmdh_tf.presets.paper(), 30.0, 100.0, definition="secant"))
        assert float(ds["K_s_secant"].sel(f_s=30.0, T_l=100.0)) == pytest.approx(k, rel=1e-12)


def test_cli_sweep_bad_config_fails_before_work(tmp_path, capsys, monkeypatch):
    cfg = tmp_path / "cfg.toml"
    cfg.write_text(CONFIG.replace("T_l = [50.0, 100.0]", 'T_l = [50.0]\n"motor.R_q" = [1.0]'))
    out = tmp_path / "res.nc"

    def no_work(*a):  # pragma: no cover - must not be reached
        raise AssertionError("work started")

    monkeypatch.setattr(sweep, "run_task", no_work)
    assert main(["sweep", str(cfg), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'motor.R_q' is not f_s, T_l or a parameter key" in err[0]
    assert not out.exists() and not (tmp_path / "res.nc.partial").exists()


def test_cli_sweep_workers(tmp_path, capsys):
    cfg = tmp_path / "cfg.toml"
    cfg.write_text(CONFIG.replace('compute = ["steady", "stiffness.secant"]',
                                  'compute = ["stiffness.local"]\nchunk_size = 2'))  # fmt: skip
    out = tmp_path / "res.nc"
    assert main(["sweep", str(cfg), "--out", str(out), "--workers", "2"]) == 0
    with xr.open_dataset(out) as ds:
        assert set(ds.data_vars) == {"K_s_local", "reason", "limits"}
        k = float(speed_stiffness(ifmdh_tf.presets.paper(), 40.0, 50.0, definition="local"))
        assert float(ds["K_s_local"].sel(f_s=40.0, T_l=50.0)) == pytest.approx(k, rel=1e-12)
    assert main(["sweep", str(cfg), "--out", str(out), "--workers", "0"]) == 2


# --- dynamic stiffness (extra dimension omega) ------------------------------------------------
W = [1e-6, 0.5, 20.0, 300.0]


def _dyn_cfg(**over):
    base = {
        "params": "paper",
        "compute": ["stiffness.dynamic", "stiffness.local"],
        "omega": W,
        "chunk_size": 2,
        "grid": {"T_l": [0.0, 120.0, 5000.0], "f_s": [22.0, 35.0], "reducer.ratio": [1.0, 3.0]},
    }
    base.update(over)
    return base


@pytest.fixture(scope="module")
def dynamic():
    return run_sweep(parse_config(_dyn_cfg()), progress=False)


def test_sweep_dynamic_stiffness_equals_the_library(dynamic):
    ds = dynamic
    assert ds["K_s_dynamic_abs"].dims == ("T_l", "f_s", "reducer.ratio", "omega")
    assert ds["K_s_dynamic_abs"].attrs["units"] == "N·m/rpm"
    assert ds["K_s_dynamic_phase_deg"].attrs["units"] == "degree"
    assert ds["omega"].attrs["units"] == "rad/s" and ds["omega"].values.tolist() == W
    assert "K_s_dynamic_cl_abs" not in ds  # no controller in the config
    n_checked = 0
    for r in (1.0, 3.0):
        p = ifmdh_tf.presets.paper().replace({"reducer.ratio": r})
        for f in (22.0, 35.0):
            for T in (0.0, 120.0):
                sel = ds.sel(T_l=T, f_s=f, **{"reducer.ratio": r})
                assert str(sel["reason"].values) == ""
                ref = np.ravel(speed_stiffness(p, f, T, definition="dynamic", omega=W).value)
                np.testing.assert_allclose(sel["K_s_dynamic_abs"].values, np.abs(ref), rtol=1e-10)
                np.testing.assert_allclose(sel["K_s_dynamic_phase_deg"].values,
                                           np.angle(ref, deg=True), rtol=1e-10, atol=1e-12)  # fmt: skip
                # K_s(j0) is the local stiffness, with no phase
                assert float(sel["K_s_dynamic_abs"][0]) == pytest.approx(
                    float(sel["K_s_local"]), rel=1e-5)  # fmt: skip
                assert abs(float(sel["K_s_dynamic_phase_deg"][0])) < 1e-3
                n_checked += 1
    assert n_checked == 8
    # K_s grows as r² at low frequency (the reducer multiplies torque by r, divides speed by r)
    lo = ds["K_s_dynamic_abs"].sel(T_l=120.0, f_s=35.0, omega=1e-6)
    assert float(lo.sel({"reducer.ratio": 3.0}) / lo.sel({"reducer.ratio": 1.0})) == pytest.approx(
        9.0, rel=0.05)  # fmt: skip
    bad = ds.sel(T_l=5000.0)
    assert all("breakdown torque" in str(v) for v in np.ravel(bad["reason"].values))
    assert np.all(np.isnan(bad["K_s_dynamic_abs"].values))
    assert np.all(np.isnan(bad["K_s_dynamic_phase_deg"].values))


def test_sweep_closed_loop_dynamic_stiffness(tmp_path):
    from ifmdh_tf.closed_loop import design
    from ifmdh_tf.closed_loop.controller import Controller

    (tmp_path / "pi.toml").write_text("[controller]\nK_p = 0.003\nK_i = 0.08\n")
    cfg = _dyn_cfg(controller=str(tmp_path / "pi.toml"), compute=["stiffness.dynamic"],
                   grid={"f_s": [30.0], "T_l": [100.0, 5000.0]})  # fmt: skip
    ds = run_sweep(parse_config(cfg), progress=False)
    assert ds["K_s_dynamic_cl_abs"].dims == ("f_s", "T_l", "omega")
    p = ifmdh_tf.presets.paper()
    k_cl = design.dynamic_stiffness(p, 30.0, 100.0, W, controller=Controller(K_p=0.003, K_i=0.08))
    sel = ds.sel(f_s=30.0, T_l=100.0)
    np.testing.assert_allclose(sel["K_s_dynamic_cl_abs"].values, np.abs(k_cl), rtol=1e-10)
    np.testing.assert_allclose(sel["K_s_dynamic_cl_phase_deg"].values, np.angle(k_cl, deg=True),
                               rtol=1e-10)  # fmt: skip
    # the integrator: far stiffer than the open loop at low frequency, phase near -90°
    assert float(sel["K_s_dynamic_cl_abs"][0]) > 1e4 * float(sel["K_s_dynamic_abs"][0])
    assert float(sel["K_s_dynamic_cl_phase_deg"][0]) == pytest.approx(-90.0, abs=0.1)
    assert np.all(np.isnan(ds["K_s_dynamic_cl_abs"].sel(T_l=5000.0).values))


@pytest.mark.parametrize(
    "change, match",
    [
        ({"omega": None}, "'stiffness.dynamic' needs omega"),
        ({"omega": []}, "'omega' must be a non-empty list"),
        ({"omega": 3.0}, "'omega' must be a non-empty list"),
        ({"omega": [1.0, -2.0]}, "'omega' values must be positive .* got -2"),
        ({"omega": [1.0, 0.0]}, "'omega' values must be positive .* got 0"),
        ({"omega": [1.0, "x"]}, "'omega' values must be numbers"),
        ({"omega": [1.0, 1.0]}, "'omega' repeats the value 1"),
        ({"compute": ["steady"]}, "'omega' is only used with compute 'stiffness.dynamic'"),
    ],
)
def test_bad_omega_is_one_line_error(monkeypatch, change, match):
    def no_work(*a):
        raise AssertionError("work started")

    monkeypatch.setattr(sweep, "run_task", no_work)
    cfg = _dyn_cfg(**change)
    if cfg["omega"] is None:
        del cfg["omega"]
    with pytest.raises(ParameterError, match=match) as info:
        run_sweep(cfg, progress=False)
    assert "\n" not in str(info.value)


def test_dynamic_sweep_resumes_and_fingerprints_omega(tmp_path, monkeypatch, capsys, dynamic):
    out = tmp_path / "r.nc"
    cfg = parse_config(_dyn_cfg())
    assert cfg.fingerprint() != parse_config(_dyn_cfg(omega=W[:3])).fingerprint()
    real = sweep.run_task
    calls = []

    def interrupted(*a):
        if len(calls) == 3:
            raise KeyboardInterrupt
        calls.append(a[1].index)
        return real(*a)

    monkeypatch.setattr(sweep, "run_task", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(cfg, out, progress=False)
    part = sorted((tmp_path / "r.nc.partial").glob("task_*.npz"))
    assert len(part) == 3
    with np.load(part[0]) as z:
        assert z["K_s_dynamic_abs"].shape == (2, len(W))  # chunk of 2 points x omega
    again = []

    def counting(*a):
        again.append(a[1].index)
        return real(*a)

    monkeypatch.setattr(sweep, "run_task", counting)
    ds = run_sweep(cfg, out, progress=False)
    assert sorted(again + calls) == list(range(len(tasks.split_tasks(cfg)[0])))
    _same(ds, dynamic)
    with xr.open_dataset(out) as back:
        _same(back, dynamic)
        assert back["omega"].attrs["units"] == "rad/s"
    # a different omega does not reuse the partial files of this one
    calls.clear()
    monkeypatch.setattr(sweep, "run_task", interrupted)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(cfg, out, progress=False)
    monkeypatch.setattr(sweep, "run_task", real)
    capsys.readouterr()
    other = run_sweep(parse_config(_dyn_cfg(omega=W[:3])), out, progress=False)
    assert "discarded 3 partial task files" in capsys.readouterr().err
    np.testing.assert_array_equal(other["K_s_dynamic_abs"].values,
                                  dynamic["K_s_dynamic_abs"].isel(omega=slice(0, 3)).values)  # fmt: skip


def test_cli_dynamic_sweep(tmp_path, capsys):
    conf = tmp_path / "s.toml"
    conf.write_text('params = "paper"\ncompute = ["stiffness.dynamic"]\nomega = [0.5, 20.0]\n'
                    "[grid]\nf_s = [30.0]\nT_l = [100.0, 5000.0]\n")  # fmt: skip
    assert main(["sweep", str(conf), "--out", str(tmp_path / "r.nc")]) == 0
    out = capsys.readouterr().out
    assert "(f_s 1 x T_l 2 = 2 points, 1 without values)" in out  # omega is not a grid axis
    with xr.open_dataset(tmp_path / "r.nc") as back:
        assert back["K_s_dynamic_abs"].shape == (1, 2, 2)
    conf.write_text('params = "paper"\ncompute = ["stiffness.dynamic"]\nomega = [-1.0]\n'
                    "[grid]\nf_s = [30.0]\nT_l = [100.0]\n")  # fmt: skip
    assert main(["sweep", str(conf), "--out", str(tmp_path / "r2.nc")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "'omega' values must be positive" in err
