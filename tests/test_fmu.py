"""FMI 2.0 export: the FMU validates, and FMPy's CVODE run of it agrees with simulate.

Each FMU runs in its own process (tests/fmu_worker.py).  FMPy 0.3's Model-Exchange loop
applies inputs only at communication points and events (its CVODE right-hand side does
not re-apply them), so the case inputs are handed to it as their zero-order hold at the
case's own sample rate, written with an input event at every sample; ``ifmdh_tf.simulate``
gets the same signal (steps of 1e-9 s width).  Both sides then integrate the same
problem and agree to the solvers' tolerance.  A second check drives FMPy's CVODE solver
class directly with the case inputs exactly as given (linear between samples, applied at
every right-hand-side call) and compares with ``simulate`` on the unchanged case inputs.
"""

import json
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

import ifmdh_tf
from ifmdh_tf.cli import main
from ifmdh_tf.fmu import ExportError, ccode
from ifmdh_tf.fmu.xml import output_variable_names
from ifmdh_tf.numeric import codegen
from ifmdh_tf.paper import experiments
from ifmdh_tf.physics import model
from ifmdh_tf.physics.names import SWITCHES, model_value

from conftest import EFFECT_EXAMPLES

HAVE_CC = shutil.which("cc") is not None or shutil.which("gcc") is not None
needs_cc = pytest.mark.skipif(not HAVE_CC, reason="no C compiler on this machine")
WORKER = Path(__file__).with_name("fmu_worker.py")
EPS = 1e-9


@pytest.fixture(scope="module")
def paper():
    """The paper's model without its [inverter] and with the bench's relief valve: the FMU of
    the plain plant (inputs f_s and T_l straight to the motor and the load) with every
    parameter set; the inverter's FMU has its own tests below."""
    rv = ifmdh_tf.presets.bench().relief_valve
    return ifmdh_tf.presets.paper().replace(
        {"inverter": None, "relief_valve": {"P_crack": rv.P_crack, "K": rv.K}}
    )


@pytest.fixture(scope="module")
def paper_fmu(tmp_path_factory, paper):
    if not HAVE_CC:
        pytest.skip("no C compiler on this machine")
    return ifmdh_tf.export_fmu(paper, tmp_path_factory.mktemp("fmu") / "paper.fmu")


def _held(df, t0=0.0):
    """(FMPy structured array with an event per sample, the same signal for simulate)."""
    t, f, T = (df[c].to_numpy() for c in ("time_s", "f_s_Hz", "T_l_Nm"))

    def stairs(v):
        return np.concatenate([[v[0]], np.column_stack([v[:-1], v[1:]]).ravel()])

    tt = np.concatenate([[t[0]], np.repeat(t[1:], 2)])
    sig = np.array(list(zip(tt + t0, stairs(f), stairs(T), strict=True)),
                   dtype=[("time", float), ("f_s", float), ("T_l", float)])  # fmt: skip
    tr = np.concatenate([[t[0]], np.column_stack([t[1:], t[1:] + EPS]).ravel()])
    ref = pd.DataFrame({"time_s": tr, "f_s_Hz": stairs(f), "T_l_Nm": stairs(T)})
    return sig, ref


def _run_fmu(tmp_path, fmu, sig, start, start_time=0.0):
    np.savez(tmp_path / "in.npz", inputs=sig)
    out = tmp_path / "out.npz"
    cmd = [sys.executable, str(WORKER), "simulate", str(fmu), str(tmp_path / "in.npz"),
           str(out), json.dumps(start), repr(start_time)]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:] + proc.stdout[-2000:]
    return dict(np.load(out))


def _compare(res, ref_df, params, rtol=1e-5):
    ref = ifmdh_tf.simulate(params, ref_df, rtol=1e-11)
    ref = ref.iloc[np.r_[0, 2 : len(ref) : 2]]  # the samples just after each step
    worst = {}
    for ch, name in output_variable_names().items():
        si, factor = model.CHANNELS[ch]
        a = res[name] * factor
        b = ref[ch].to_numpy()
        assert a.shape == b.shape
        worst[ch] = float(np.max(np.abs(a - b) / np.abs(b)))
    assert max(worst.values()) < rtol, worst
    return worst


def test_validates(paper_fmu):
    assert validate_fmu(str(paper_fmu)) == []


def test_model_description(paper_fmu, paper):
    md = read_model_description(str(paper_fmu))
    by = {v.name: v for v in md.modelVariables}
    assert [v.name for v in md.modelVariables if v.causality == "input"] == ["f_s", "T_l"]
    outs = [v.name for v in md.modelVariables if v.causality == "output"]
    assert outs == ["n_e", "n_p", "n_m", "n_T", "p", "q_p", "q_m", "T_e", "T_sh"]
    assert (by["n_e"].unit, by["n_e"].displayUnit) == ("rad/s", "rpm")
    assert (by["p"].unit, by["p"].displayUnit) == ("Pa", "MPa")
    assert (by["q_m"].unit, by["q_m"].displayUnit) == ("m3/s", "L/min")
    units = {u.name: {d.name: d.factor for d in u.displayUnits} for u in md.unitDefinitions}
    assert units["rad/s"]["rpm"] == pytest.approx(30 / np.pi, rel=1e-15)
    assert units["m3/s"]["L/min"] == pytest.approx(6e4, rel=1e-15)
    flat = paper.to_dict()
    params = [v for v in md.modelVariables if v.causality == "parameter"]
    dynamic = {k for k, v in flat.items() if isinstance(v, float | int) or k in SWITCHES} - {
        k for k in flat if k.split(".")[0] in ccode.NOT_DYNAMIC
    }
    assert {v.name for v in params} == dynamic
    assert len(dynamic) >= 34  # every physical parameter of the model
    for v in params:
        assert v.variability == "tunable" and v.description and v.unit
        # a switch is carried as its model value (field_weakening 1/0, law 0 signed/1 passive)
        assert float(v.start) == pytest.approx(model_value(v.name, flat[v.name]), rel=1e-15)
    assert by["reducer.ratio"].unit == "1" and by["pump.C_pp"].unit == "m3/(s.Pa)"
    states = [d.variable.derivative.name for d in md.derivatives]
    assert states == list(model.STATE_NAMES)
    assert md.modelExchange.providesDirectionalDerivative


def test_model_structure_dependencies(paper_fmu):
    md = read_model_description(str(paper_fmu))

    def deps(unknowns, name):
        (u,) = [u for u in unknowns if u.variable.name == name]
        return sorted(d.name for d in u.dependencies)

    assert deps(md.derivatives, "der(theta_1)") == ["omega_e", "omega_p"]
    assert deps(md.derivatives, "der(theta_2)") == ["omega_T", "omega_m"]
    # ω_m through the load coupling's damping C_m (a tunable parameter, 0 in the paper)
    assert deps(md.derivatives, "der(omega_T)") == ["T_l", "omega_T", "omega_m", "theta_2"]
    assert deps(md.outputs, "n_T") == ["omega_T"]
    assert deps(md.outputs, "T_e") == ["f_s", "omega_e"]
    # the start state depends on both inputs and on parameters of every part of the drive
    init = deps(md.initialUnknowns, "omega_T")
    assert {"f_s", "T_l", "reducer.ratio", "hydraulic_motor.C_pm", "motor.R_r"} <= set(init)
    assert "omega_e" not in init


@needs_cc
@pytest.mark.parametrize(
    "case, start",
    [
        (1, {}),
        (2, {}),
        (1, {"reducer.ratio": 2.0, "reducer.efficiency": 0.95}),
        (2, {"hydraulic_motor.C_pm": 3e-12, "pump.C_pp": 5e-12}),
    ],
)
def test_fmpy_cvode_agrees_with_simulate(tmp_path, paper_fmu, paper, case, start):
    df = experiments.case_inputs(case)
    sig, ref_df = _held(df)
    res = _run_fmu(tmp_path, paper_fmu, sig, {"f_s": sig["f_s"][0], "T_l": sig["T_l"][0],
                                              **start})  # fmt: skip
    # the run starts at the steady state of its first inputs (no transient)
    op = ifmdh_tf.steady_state(paper.replace(start), float(df.f_s_Hz[0]), float(df.T_l_Nm[0]))
    assert res["n_T"][0] * 30 / np.pi == pytest.approx(op["n_T_rpm"], rel=1e-10)
    _compare(res, ref_df, paper.replace(start))


@needs_cc
@pytest.mark.parametrize("case, start", [(1, {}), (2, {"reducer.ratio": 1.6})])
def test_fmpy_cvode_on_the_linear_case_inputs(tmp_path, paper_fmu, paper, case, start):
    df = experiments.case_inputs(case)
    sig = np.array(list(zip(df.time_s, df.f_s_Hz, df.T_l_Nm, strict=True)),
                   dtype=[("time", float), ("f_s", float), ("T_l", float)])  # fmt: skip
    np.savez(tmp_path / "in.npz", inputs=sig)
    cmd = [sys.executable, str(WORKER), "linear", str(paper_fmu), str(tmp_path / "in.npz"),
           str(tmp_path / "out.npz"), json.dumps(start)]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    res = dict(np.load(tmp_path / "out.npz"))
    ref = ifmdh_tf.simulate(paper.replace(start), df, rtol=1e-11)
    for ch, name in output_variable_names().items():
        a = res[name] * model.CHANNELS[ch][1]
        b = ref[ch].to_numpy()
        assert np.max(np.abs(a - b) / np.abs(b)) < 1e-5, ch


@needs_cc
def test_effects_maps_and_start_time(tmp_path, paper):
    """Every equation effect, a pump correction map, and a start time of 5 s (the
    time-varying effects count from it)."""
    p = paper
    for name, values in EFFECT_EXAMPLES.items():
        if name != "sensor_delay":
            p = p.with_effect(name, **values)
    cmap = {"speeds": [0.0, 80.0, 200.0], "pressures": [0.0, 1e7, 3e7],
            "values": [[0.0, 2e-6, 4e-6], [1e-6, 3e-6, 2e-6], [0.0, -1e-6, 5e-6]]}  # fmt: skip
    p = p.replace({"pump.correction": cmap})
    fmu = ifmdh_tf.export_fmu(p, tmp_path / "effects.fmu")
    assert validate_fmu(str(fmu)) == []
    t = np.linspace(0.0, 4.0, 401)
    df = pd.DataFrame({"time_s": t, "f_s_Hz": experiments.ramp_profile(t, [0.5, 2, 2.5, 3.5],
                       20.0, 32.0), "T_l_Nm": 60.0 + 30.0 * np.sin(t)})  # fmt: skip
    sig, ref_df = _held(df, t0=5.0)
    res = _run_fmu(tmp_path, fmu, sig, {"f_s": 20.0, "T_l": 60.0}, start_time=5.0)
    _compare(res, ref_df, p)


@needs_cc
def test_sensor_offsets_and_gain_are_exported(tmp_path, paper):
    """Sensor faults are model outputs like every effect: the FMU reads what simulate reads,
    and each offset is a tunable FMU parameter (changing it moves its channel by exactly it)."""
    p = paper.replace({"effects.sensor_offset.p_MPa.offset": 0.15,
                       "effects.sensor_offset.T_sh_Nm.offset": -2.0,
                       "effects.sensor_gain.n_m_rpm.gain": 0.02})  # fmt: skip
    fmu = ifmdh_tf.export_fmu(p, tmp_path / "sensors.fmu")
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    start = {v.name: v.start for v in md.modelVariables if v.causality == "parameter"}
    assert float(start["effects.sensor_offset.p_MPa.offset"]) == 0.15
    assert float(start["effects.sensor_gain.n_m_rpm.gain"]) == 0.02
    df = experiments.case_inputs(2)
    sig, ref_df = _held(df)
    res = _run_fmu(tmp_path, fmu, sig, {"f_s": sig["f_s"][0], "T_l": sig["T_l"][0]})
    _compare(res, ref_df, p)
    moved = _run_fmu(tmp_path, fmu, sig, {"f_s": sig["f_s"][0], "T_l": sig["T_l"][0],
                                          "effects.sensor_offset.p_MPa.offset": 0.4})  # fmt: skip
    P = output_variable_names()["p_MPa"]
    np.testing.assert_allclose((moved[P] - res[P]) * 1e-6, 0.25, rtol=1e-9)
    T = output_variable_names()["T_e_Nm"]
    np.testing.assert_allclose(moved[T], res[T], rtol=1e-12)


@needs_cc
def test_sensor_resolution_is_exported(tmp_path, paper):
    """The FMU reads what simulate reads: n_T with its gain, rounded to the [sensors]
    resolution (the same reading the closed loop's controller acts on)."""
    q = 5.0
    p = paper.replace({"effects.sensor_gain.n_T_rpm.gain": 0.03, "sensors.quantum.n_T_rpm": q})
    fmu = ifmdh_tf.export_fmu(p, tmp_path / "quantum.fmu")
    assert validate_fmu(str(fmu)) == []
    df = experiments.case_inputs(2)
    sig, ref_df = _held(df)
    res = _run_fmu(tmp_path, fmu, sig, {"f_s": sig["f_s"][0], "T_l": sig["T_l"][0]})
    ref = ifmdh_tf.simulate(p, ref_df, rtol=1e-11)
    ref = ref.iloc[np.r_[0, 2 : len(ref) : 2]]
    si, factor = model.CHANNELS["n_T_rpm"]
    a = res[output_variable_names()["n_T_rpm"]] * factor
    b = ref["n_T_rpm"].to_numpy()
    np.testing.assert_allclose(a / q, np.round(a / q), atol=1e-9)  # multiples of q
    assert np.mean(np.isclose(a, b, atol=1e-9)) > 0.99  # the same reading, sample for sample
    assert np.max(np.abs(a - b)) <= q + 1e-9  # a boundary at most one quantum apart
    assert len(np.unique(b)) > 3  # the reading moves


@needs_cc
def test_directional_derivative_is_the_analytic_jacobian(tmp_path, paper_fmu, paper):
    start = {"f_s": 35.0, "T_l": 120.0, "reducer.ratio": 1.5}
    out = tmp_path / "jac.npz"
    cmd = [sys.executable, str(WORKER), "jacobian", str(paper_fmu), str(out), json.dumps(start)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    r = np.load(out)
    p = paper.replace({"reducer.ratio": 1.5})
    op = ifmdh_tf.steady_state(p, 35.0, 120.0)
    np.testing.assert_allclose(r["x"], op.x, rtol=1e-10)
    assert np.max(np.abs(r["dx"]) / np.abs(op.x)) < 1e-8
    A, B, C, D = codegen.bind(p).linear_matrices(0.0, r["x"], [35.0, 120.0])
    idx = [model.OUTPUT_NAMES.index(si) for si, _ in model.CHANNELS.values()]
    J = np.block([[A, B], [C[idx], D[idx]]])
    np.testing.assert_allclose(r["J"], J, rtol=1e-12, atol=1e-12 * np.max(np.abs(J)))


@needs_cc
def test_no_steady_state_is_an_fmi_error(tmp_path, paper_fmu):
    sig = np.array([(0.0, 20.0, 5000.0), (1.0, 20.0, 5000.0)],
                   dtype=[("time", float), ("f_s", float), ("T_l", float)])  # fmt: skip
    np.savez(tmp_path / "in.npz", inputs=sig)
    cmd = [sys.executable, str(WORKER), "simulate", str(paper_fmu), str(tmp_path / "in.npz"),
           str(tmp_path / "o.npz"), json.dumps({"f_s": 20.0, "T_l": 5000.0}), "0.0"]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode != 0
    assert "no steady state of the start inputs f_s = 20 Hz, T_l = 5000 N.m" in proc.stdout
    assert "fmi2ExitInitializationMode failed" in proc.stderr


@needs_cc
def test_sources_build_elsewhere(tmp_path, paper_fmu):
    with zipfile.ZipFile(paper_fmu) as zf:
        zf.extractall(tmp_path)
    src = tmp_path / "sources"
    line = (src / "README.txt").read_text().split("\n\n")[1].strip()
    assert line.startswith("cc -shared")
    cc = shutil.which("cc") or shutil.which("gcc")
    proc = subprocess.run([cc, *line.split()[1:]], cwd=src, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert (src / "MODEL.so").stat().st_size > 10000


def test_generated_c_follows_the_model(paper):
    """Terms of the symbolic model reach the C code: an effect adds its parameter."""
    nominal = ccode.generate(paper)
    leak = ccode.generate(paper.with_effect("turbulent_leakage", k=1e-9))
    assert "effects.turbulent_leakage.k" in leak.param_keys
    assert "ifmdh_ssqrt(" in leak.source and "ifmdh_ssqrt(" not in nominal.source
    assert nominal.param_keys == codegen.compiled((), (False, False)).param_keys


def test_unknown_model_function_is_refused():
    import sympy as sp

    x = sp.Symbol("x")
    with pytest.raises(ExportError, match="no C implementation"):
        ccode._check_functions([sp.Function("brand_new")(x)])


# -- command line ----------------------------------------------------------------------------
def _one_line_exit_2(capsys, argv, match):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and match in err, err


@needs_cc
def test_cli_export(tmp_path, capsys):
    out = tmp_path / "m.fmu"
    assert main(["export-fmu", "--params", "paper", "--out", str(out)]) == 0
    assert validate_fmu(str(out)) == []


def test_cli_no_compiler(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    _one_line_exit_2(capsys, ["export-fmu", "--params", "paper", "--out", str(tmp_path / "a.fmu")],
                     "not found")  # fmt: skip
    monkeypatch.delenv("CC")
    monkeypatch.setenv("PATH", str(tmp_path))
    _one_line_exit_2(capsys, ["export-fmu", "--params", "paper", "--out", str(tmp_path / "a.fmu")],
                     "no C compiler found")  # fmt: skip
    assert not (tmp_path / "a.fmu").exists()


def test_cli_unwritable_path(tmp_path, capsys, paper):
    """The command line refuses the path before any work (its output check); the library
    function refuses it the same way on its own."""
    (tmp_path / "file").write_text("x")
    _one_line_exit_2(capsys, ["export-fmu", "--params", "paper", "--out",
                              str(tmp_path / "file" / "a.fmu")], "is not a directory")  # fmt: skip
    _one_line_exit_2(capsys, ["export-fmu", "--params", "paper", "--out", str(tmp_path)],
                     "is a directory")  # fmt: skip
    for bad, match in [(tmp_path / "file" / "a.fmu", "does not exist"), (tmp_path, "directory")]:
        with pytest.raises(ExportError, match=f"cannot write FMU .*{match}"):
            ifmdh_tf.export_fmu(paper, bad)


def test_cli_inexpressible_parameter_set(tmp_path, capsys, paper):
    path = ifmdh_tf.save_params(paper.with_effect("sensor_delay", delay=0.01), tmp_path / "d.toml")
    _one_line_exit_2(capsys, ["export-fmu", "--params", str(path), "--out",
                              str(tmp_path / "d.fmu")], "sensor_delay")  # fmt: skip


# -- inverter limits and relief valve ------------------------------------------------------
def _step_inputs(levels, T_l, t_end=3.0):
    """A held command: (time [s], level) steps on a 0.01 s grid, constant load."""
    t = np.round(np.arange(0.0, t_end + 1e-9, 0.01), 10)
    f = np.full_like(t, levels[0][1])
    for t0, v in levels[1:]:
        f[t >= t0] = v
    return pd.DataFrame({"time_s": t, "f_s_Hz": f, "T_l_Nm": np.full_like(t, T_l)})


@needs_cc
def test_inverter_clamp_and_ramp(tmp_path, paper):
    """The input is the command; the motor is fed its clamped, rate-limited value.  The
    command starts above f_max (the ramp state starts at the clamp), steps down (a ramp at
    the rate limit) and up beyond f_max again (a ramp to the clamp)."""
    p = paper.replace({"inverter.f_min": 5.0, "inverter.f_max": 32.0, "inverter.ramp": 20.0})
    fmu = ifmdh_tf.export_fmu(p, tmp_path / "inv.fmu", start=(35.0, 50.0))
    assert validate_fmu(str(fmu)) == []
    md = read_model_description(str(fmu))
    by = {v.name: v for v in md.modelVariables}
    assert [d.variable.derivative.name for d in md.derivatives][-1] == "f_r"
    assert {"inverter.f_min", "inverter.f_max", "inverter.ramp"} <= set(by)
    assert by["inverter.f_max"].variability == "tunable" and by["f_s_fed"].unit == "Hz"

    def deps(unknowns, name):
        (u,) = [u for u in unknowns if u.variable.name == name]
        return sorted(d.name for d in u.dependencies)

    # the motor sees f_r, not the command; the ramp state starts at the clamped command
    assert deps(md.derivatives, "der(f_r)") == ["f_r", "f_s"]
    assert deps(md.outputs, "T_e") == ["f_r", "omega_e"]
    assert deps(md.initialUnknowns, "f_r") == ["f_s", "inverter.f_max", "inverter.f_min"]
    sig, ref_df = _held(_step_inputs([(0.0, 35.0), (0.5, 25.0), (1.5, 40.0)], 50.0))
    res = _run_fmu(tmp_path, fmu, sig, {"f_s": 35.0, "T_l": 50.0})
    assert res["f_s_fed"][0] == pytest.approx(32.0, rel=1e-12)  # f_r starts at the clamp
    worst = _compare(res, ref_df, p)
    ref = ifmdh_tf.simulate(p, ref_df, rtol=1e-11).iloc[np.r_[0, 2 : len(ref_df) : 2]]
    fed = ref["f_s_Hz"].to_numpy()
    np.testing.assert_allclose(res["f_s_fed"], fed, rtol=1e-5)
    # the limits acted: clamped at 32 Hz, and the ramp took (32 - 25) / 20 = 0.35 s
    assert fed.max() == pytest.approx(32.0) and fed.min() == pytest.approx(25.0)
    assert np.sum((fed > 25.0 + 1e-6) & (fed < 32.0 - 1e-6)) >= 60
    assert max(worst.values()) < 1e-5


@needs_cc
def test_inverter_limits_are_tunable(tmp_path, paper):
    """inverter.f_max set through start_values moves the clamp (and the start state)."""
    p = paper.replace({"inverter.f_max": 32.0, "inverter.ramp": 20.0})
    fmu = ifmdh_tf.export_fmu(p, tmp_path / "inv.fmu", start=(30.0, 50.0))
    sig, ref_df = _held(_step_inputs([(0.0, 30.0), (0.5, 40.0)], 50.0, t_end=1.5))
    res = _run_fmu(tmp_path, fmu, sig, {"f_s": 30.0, "T_l": 50.0, "inverter.f_max": 28.0,
                                        "inverter.ramp": 10.0})  # fmt: skip
    q = p.replace({"inverter.f_max": 28.0, "inverter.ramp": 10.0})
    assert res["f_s_fed"][0] == pytest.approx(28.0, rel=1e-12)
    _compare(res, ref_df, q)


@needs_cc
def test_relief_valve_opens(tmp_path):
    """A load step to 326 N·m at 30 Hz lifts the line pressure past the relief valve's
    cracking pressure; the FMU follows simulate through the opening (the paper's model with
    the bench's valve)."""
    rv = ifmdh_tf.presets.bench().relief_valve
    paper = ifmdh_tf.presets.paper().replace({"relief_valve": {"P_crack": rv.P_crack,
                                                                "K": rv.K}})  # fmt: skip
    fmu = ifmdh_tf.export_fmu(paper, tmp_path / "relief.fmu", start=(30.0, 300.0))
    sig, ref_df = _held(_step_inputs([(0.0, 30.0)], 300.0, t_end=2.0).assign(
        T_l_Nm=lambda d: np.where(d.time_s >= 0.5, 326.0, 300.0)))  # fmt: skip
    res = _run_fmu(tmp_path, fmu, sig, {"f_s": 30.0, "T_l": 300.0})
    assert res["p"].max() > paper.relief_valve.P_crack  # the valve opened
    # and it takes a quarter of the flow: the motor runs far slower than with it shut
    shut = ifmdh_tf.steady_state(paper.replace({"relief_valve.P_crack": 6e7}), 30.0, 326.0,
                                 warn=False)  # fmt: skip
    assert res["n_m"][-1] * 30 / np.pi < 0.8 * shut["n_m_rpm"]
    with pytest.warns(ifmdh_tf.errors.IfmdhWarning, match="above limits.P_max"):
        worst = _compare(res, ref_df, paper)
    assert max(worst.values()) < 1e-5


@needs_cc
@needs_cc
def test_bench_switches_and_coupling_damping_follow_simulate(tmp_path):
    """The bench (field weakening, passive load, relief valve) with damped couplings, at
    60 Hz (above f_rated, where field weakening acts): the FMU's C code follows simulate
    through a load step."""
    p = ifmdh_tf.presets.bench().replace({"coupling_pump.C_p": 2.0, "coupling_load.C_m": 1.0})
    fmu = ifmdh_tf.export_fmu(p, tmp_path / "bench.fmu", start=(60.0, 100.0))
    sig, ref_df = _held(_step_inputs([(0.0, 60.0)], 100.0, t_end=1.0).assign(
        T_l_Nm=lambda d: np.where(d.time_s >= 0.3, 150.0, 100.0)))  # fmt: skip
    res = _run_fmu(tmp_path, fmu, sig, {"f_s": 60.0, "T_l": 100.0})
    worst = _compare(res, ref_df, p)
    assert max(worst.values()) < 1e-5
    gen = ccode.generate(p)
    for key in ("load.law", "motor.field_weakening", "coupling_load.C_m", "load.omega_s"):
        assert key in gen.param_keys


@pytest.mark.parametrize("command, inside", [(30.0, True), (35.0, False)])
def test_inverter_directional_derivatives(tmp_path, paper, command, inside):
    """The composed Jacobian: the plant's linearisation at the fed frequency, chained with
    the ramp generator (-1/τ_r on f_r, +1/τ_r on the command inside the clamp, 0 beyond)."""
    from ifmdh_tf.closed_loop.inverter import TAU_RAMP

    p = paper.replace({"inverter.f_max": 32.0, "inverter.ramp": 20.0})
    fmu = ifmdh_tf.export_fmu(p, tmp_path / "inv.fmu", start=(30.0, 50.0))
    out = tmp_path / "jac.npz"
    start = {"f_s": command, "T_l": 80.0}
    cmd = [sys.executable, str(WORKER), "jacobian", str(fmu), str(out), json.dumps(start)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    r = np.load(out)
    fed = min(command, 32.0)
    op = ifmdh_tf.steady_state(p, fed, 80.0)
    np.testing.assert_allclose(r["x"], np.r_[op.x, fed], rtol=1e-10)
    A, B, C, D = codegen.bind(p).linear_matrices(0.0, r["x"][:7], [fed, 80.0])
    idx = [model.OUTPUT_NAMES.index(si) for si, _ in model.CHANNELS.values()]
    g = 1.0 / TAU_RAMP if inside else 0.0
    J = np.zeros((8 + len(idx) + 1, 10))
    J[:7, :7], J[:7, 7], J[:7, 9] = A, B[:, 0], B[:, 1]
    J[7, 7], J[7, 8] = -1.0 / TAU_RAMP, g
    J[8:-1, :7], J[8:-1, 7], J[8:-1, 9] = C[idx], D[idx, 0], D[idx, 1]
    J[-1, 7] = 1.0  # f_s_fed = f_r
    np.testing.assert_allclose(r["J"], J, rtol=1e-12, atol=1e-12 * np.max(np.abs(J)))
