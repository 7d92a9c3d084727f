"""python-control interplay, figures, plausibility warnings and messages (issue cases).

Each test runs the exact call of a reported case and checks what it must do now.
"""

from __future__ import annotations

import re
import subprocess
import sys
import warnings

import control as ct
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

import ifmdh_tf
from ifmdh_tf.errors import IfmdhWarning, ParameterError


@pytest.fixture(scope="module")
def point():
    p = ifmdh_tf.presets.paper()
    return p, ifmdh_tf.plant(p), ifmdh_tf.steady_state(p, 30.0, 80.0)


def _held(u, T):
    return np.tile(np.asarray(u, float)[:, None], (1, len(T)))


# -- params= of python-control ------------------------------------------------------------------
def test_input_output_response_applies_params_as_dotted_overrides(point):
    p, sys_, op = point
    T = np.linspace(0.0, 0.5, 26)
    changed = {"reducer.ratio": 2.0, "hydraulic_motor.C_pm": 3 * p.hydraulic_motor.C_pm}
    res = ct.input_output_response(sys_, T, _held(op.u, T), X0=op.x, params=changed)
    ref = ct.input_output_response(ifmdh_tf.plant(p.replace(changed)), T, _held(op.u, T), X0=op.x)
    np.testing.assert_allclose(res.states, ref.states, rtol=1e-9, atol=1e-9)
    # the reducer halves the load speed: the overridden run is far from the nominal one
    k = ifmdh_tf.physics.model.OUTPUT_NAMES.index("omega_T")
    target = ifmdh_tf.steady_state(p.replace(changed), 30.0, 80.0)
    assert target.si["omega_T"] < 0.6 * op.si["omega_T"]
    assert abs(res.outputs[k, -1] - op.si["omega_T"]) > 0.1 * op.si["omega_T"]
    # and the next call without params is nominal again
    res0 = ct.input_output_response(sys_, T, _held(op.u, T), X0=op.x)
    fresh = ct.input_output_response(ifmdh_tf.plant(p), T, _held(op.u, T), X0=op.x)
    np.testing.assert_array_equal(res0.states, fresh.states)


def test_linearize_applies_params(point):
    p, sys_, op = point
    changed = {"reducer.ratio": 2.0}
    lin = ct.linearize(sys_, op.x, op.u, params=changed)
    ref = ifmdh_tf.plant(p.replace(changed)).linearize(op.x, op.u)
    np.testing.assert_allclose(lin.A, ref.A, rtol=1e-12, atol=0)
    assert not np.allclose(lin.A, ct.linearize(sys_, op.x, op.u).A)


def test_unknown_params_are_refused_not_ignored(point):
    """A dotted key of the parameter set that is not a parameter is refused.

    Changed behaviour (issue 18, public python-control API only): an undotted name
    (``{"Kp": 1.0}``) on the plant alone used to be refused too.  python-control hands every
    subsystem of an interconnection all its parameters and the plant cannot tell who is
    calling, so an undotted name is now left to the other subsystems: it changes nothing.
    """
    p, sys_, op = point
    T = [0.0, 0.1]
    with pytest.raises(ParameterError, match="unknown key 'reducer.ratoi'"):
        ct.linearize(sys_, op.x, op.u, params={"reducer.ratoi": 2.0})
    with pytest.raises(ParameterError, match="unknown key 'reducer.ratoi'"):
        ct.input_output_response(sys_, T, _held(op.u, T), X0=op.x, params={"reducer.ratoi": 2.0})
    res = ct.input_output_response(sys_, T, _held(op.u, T), X0=op.x, params={"Kp": 1.0})
    ref = ct.input_output_response(ifmdh_tf.plant(p), T, _held(op.u, T), X0=op.x)
    np.testing.assert_array_equal(res.states, ref.states)
    lin = ct.linearize(sys_, op.x, op.u, params={"Kp": 1.0})
    np.testing.assert_array_equal(lin.A, ct.linearize(sys_, op.x, op.u).A)


def _gain_loop(plant):
    gain = ct.nlsys(None, lambda t, x, u, params: params["Kp"] * u, inputs=["e"],
                    outputs=["f_s"], name="gain", params={"Kp": 1.0})  # fmt: skip
    return ct.interconnect([plant, gain], inputs=["e", "T_l"], outputs=["omega_T"])


@pytest.mark.filterwarnings("ignore:Unused output")  # the plant's other outputs, on purpose
def test_inside_an_interconnection_foreign_params_belong_to_other_subsystems(point):
    p, sys_, op = point
    loop = _gain_loop(sys_)
    T = np.linspace(0.0, 0.3, 16)
    U = _held([op.u[0] / 2.0, op.u[1]], T)  # Kp = 2 doubles e into the plant's f_s
    res = ct.input_output_response(loop, T, U, X0=op.x,
                                   params={"Kp": 2.0, "reducer.efficiency": 0.9})  # fmt: skip
    ref_loop = _gain_loop(ifmdh_tf.plant(p.replace({"reducer.efficiency": 0.9})))
    ref = ct.input_output_response(ref_loop, T, U, X0=op.x, params={"Kp": 2.0})
    np.testing.assert_allclose(res.states, ref.states, rtol=1e-9, atol=1e-9)
    assert abs(res.outputs[0, -1] - op.si["omega_T"]) > 1e-3 * op.si["omega_T"]  # 0.9 acts
    # the next call without params is nominal again (Kp = 1 of the gain's own params)
    res0 = ct.input_output_response(loop, T, _held(op.u, T), X0=op.x)
    nominal = ct.input_output_response(_gain_loop(ifmdh_tf.plant(p)), T, _held(op.u, T), X0=op.x)
    np.testing.assert_array_equal(res0.states, nominal.states)
    np.testing.assert_allclose(res0.outputs[0], op.si["omega_T"], rtol=1e-6)


def test_block_diagram_refuses_params():
    diag = ifmdh_tf.block_diagram("paper")
    x, u = ifmdh_tf.diagram_state("paper", 30.0, 100.0, diagram=diag)
    with pytest.raises(ParameterError, match="does not take python-control params="):
        ct.input_output_response(diag, [0.0, 0.01], _held(u, [0, 1]), X0=x,
                                 params={"reducer.ratio": 2.0})  # fmt: skip
    with pytest.raises(ParameterError, match="does not take python-control params="):
        ct.linearize(diag, x, u, params={"reducer.ratio": 2.0})
    with pytest.raises(ParameterError, match="does not take python-control params="):
        ct.find_operating_point(diag, x, u, params={"reducer.ratio": 2.0})
    h5 = diag.syslist[diag.syslist_index["H5"]]  # a nonlinear block on its own, too
    with pytest.raises(ParameterError, match="does not take python-control params="):
        ct.linearize(h5, x[diag.state_offset[diag.syslist_index["H5"]]], [0.0, 0.0],
                     params={"reducer.ratio": 2.0})  # fmt: skip


@pytest.mark.filterwarnings("ignore:Unused output")
def test_block_diagram_in_an_interconnection_refuses_its_keys_only():
    """Changed behaviour (issue 18): undotted names are left to the other subsystems, on the
    diagram alone as inside an interconnection; dotted keys of the parameter set are refused."""
    diag = ifmdh_tf.block_diagram("paper")
    x, u = ifmdh_tf.diagram_state("paper", 30.0, 100.0, diagram=diag)
    loop = ct.interconnect([diag, ct.nlsys(None, lambda t, x_, u_, params: params["Kp"] * u_,
                                           inputs=["e"], outputs=["f_s"], name="gain",
                                           params={"Kp": 1.0})],
                           inputs=["e", "T_l"], outputs=["omega_T"])  # fmt: skip
    T = [0.0, 0.01]
    with pytest.raises(ParameterError, match="does not take python-control params="):
        ct.input_output_response(loop, T, _held(u, T), X0=x, params={"reducer.ratio": 2.0})
    res = ct.input_output_response(loop, T, _held([u[0] / 2.0, u[1]], T), X0=x,
                                   params={"Kp": 2.0})  # fmt: skip
    np.testing.assert_allclose(res.states[:, -1], x, rtol=1e-6, atol=1e-6)
    lin = ct.linearize(diag, x, u, params={"Kp": 2.0})
    np.testing.assert_array_equal(lin.A, ct.linearize(diag, x, u).A)


# -- the package's steady state and python-control's OperatingPoint -------------------------------
def test_control_linearize_takes_the_packages_steady_state(point):
    # the issue: ct.linearize(plant, op) failed: could not convert string to float: 'n_e_rpm'
    p, sys_, op = point
    lin = ct.linearize(sys_, op)
    np.testing.assert_allclose(lin.A, ifmdh_tf.linearize(p, 30.0, 80.0).A, rtol=1e-12)
    diag = ifmdh_tf.block_diagram(p)
    ldiag = ct.linearize(diag, op)  # the 7-state point is mapped to the 17 diagram states
    x, u = ifmdh_tf.diagram_state(p, 30.0, 80.0, diagram=diag)
    np.testing.assert_allclose(ldiag.A, ct.linearize(diag, x, u).A, rtol=1e-12)


def test_to_control_is_a_python_control_operating_point(point):
    _p, sys_, op = point
    cop = op.to_control()
    assert isinstance(cop, ct.OperatingPoint)
    T = np.linspace(0.0, 0.2, 5)
    res = ct.input_output_response(sys_, T, _held(cop.inputs, T), X0=cop.states)
    np.testing.assert_allclose(res.states[:, -1], op.x, rtol=1e-6)
    np.testing.assert_allclose(sys_.dynamics(0.0, cop.states, cop.inputs), 0.0, atol=1e-6)


def test_operating_point_survives_indexing():
    # the issue: sys.operating_point was lost after sys["omega_T", "T_l"]
    sys_ = ifmdh_tf.linearize("paper", 27.74, 100.0)
    sub = sys_["omega_T", "T_l"]
    assert sub.operating_point is sys_.operating_point
    assert sub.input_labels == ["T_l"] and sub.output_labels == ["omega_T"]
    assert ct.dcgain(sub) == pytest.approx(ct.dcgain(sys_)[3, 1], rel=1e-12)


# -- figures ----------------------------------------------------------------------------------
def _sim():
    t = np.linspace(0.0, 0.2, 11)
    rec = pd.DataFrame({"time_s": t, "f_s_Hz": 27.74, "T_l_Nm": 100.0})
    return ifmdh_tf.simulation.fast_path.run("paper", rec)


def test_plot_returns_a_pyplot_figure():
    fig = _sim().plot()
    assert plt.fignum_exists(fig.number)  # plt.show() in a script shows it
    assert fig in [plt.figure(n) for n in plt.get_fignums()]


def test_plot_draws_into_given_axes():
    fig, axes = plt.subplots(2, 1)
    out = _sim().plot(["n_T_rpm", "p_MPa"], ax=axes)
    assert out is fig
    assert len(axes[0].lines) == 1 and len(axes[1].lines) == 1
    ks = ifmdh_tf.speed_stiffness("paper", 27.74, [50.0, 100.0])
    fig2, ax2 = plt.subplots()
    assert ks.plot(ax=ax2) is fig2 and len(ax2.lines) == 1
    with pytest.raises(ParameterError, match="ax= must be 2 Axes"):
        _sim().plot(["n_T_rpm", "p_MPa"], ax=ax2)


def test_every_plot_method_takes_ax():
    import importlib
    import inspect

    calibrate, diagnose, experiments, fit, identify, reproduce, simulation, stiffness = (
        importlib.import_module(f"ifmdh_tf.{m}")
        for m in (
            "paper.calibrate",
            "diagnosis.report",
            "paper.experiments",
            "fit",
            "fit.identify",
            "paper.reproduce",
            "simulation",
            "analysis.stiffness",
        )
    )  # fmt: skip

    from ifmdh_tf.analysis import stiffness_sensitivity

    classes = [simulation.SimulationResult, stiffness.SpeedStiffness,
               stiffness_sensitivity.DesignSensitivities, calibrate.CalibrationResult,
               identify.IdentificationResult, experiments.CaseResult,
               diagnose.DiagnosisReport, fit.FitResult, reproduce.ReproduceReport]  # fmt: skip
    for cls in classes:
        sig = inspect.signature(cls.plot)
        assert "ax" in sig.parameters, cls.__name__
        assert sig.parameters["ax"].kind is inspect.Parameter.KEYWORD_ONLY, cls.__name__


def test_script_plt_show_shows_the_figure(tmp_path):
    script = tmp_path / "s.py"
    script.write_text(
        "import matplotlib\nmatplotlib.use('agg')\nimport matplotlib.pyplot as plt\n"
        "import ifmdh_tf\n"
        "ifmdh_tf.speed_stiffness('paper', 27.74, [50.0, 100.0]).plot()\n"
        "print(len(plt.get_fignums()))\n"
    )
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         timeout=300, check=True)  # fmt: skip
    assert out.stdout.strip() == "1"


def test_detached_figures_are_not_registered():
    from ifmdh_tf.support import plotting

    n = len(plt.get_fignums())
    with plotting.detached():
        _sim().plot()
    assert len(plt.get_fignums()) == n


def test_calibration_plot_draws_at_the_given_frequency():
    # the issue: CalibrationResult.plot() drew at 27.74 Hz whatever calibrate(f_s=...) was
    from ifmdh_tf.paper import calibrate

    res = calibrate.calibrate(targets=[calibrate.Target("e_motor2", 200.0, 243.0)],
                              fit={"e_motor2": ("motor.R_r",)}, f_s=35.0)  # fmt: skip
    fig = res.plot()
    ax = fig.axes[0]
    assert "35 Hz" in ax.get_ylabel()
    T, drop = ax.lines[0].get_data()
    expected = calibrate.speed_drop(res.calibrated["e_motor2"], 35.0, T)
    np.testing.assert_allclose(drop, expected, rtol=1e-12)
    at_default = calibrate.speed_drop(res.calibrated["e_motor2"], calibrate.F_S, T)
    assert not np.allclose(drop[1:], at_default[1:], rtol=1e-3)


# -- messages -----------------------------------------------------------------------------------
def test_unknown_solver_method_lists_the_valid_ones():
    # the issue: simulate(method="rk45") printed scipy's dict of solver classes
    t = np.linspace(0.0, 0.1, 3)
    rec = pd.DataFrame({"time_s": t, "f_s_Hz": 27.74, "T_l_Nm": 100.0})
    with pytest.raises(ParameterError) as exc:
        ifmdh_tf.simulate("paper", rec, method="rk45")
    msg = str(exc.value)
    assert "unknown solver method 'rk45'" in msg
    assert "valid methods: LSODA, LSODA-ivp, BDF, Radau, RK45, RK23, DOP853" in msg
    assert "did you mean 'RK45'?" in msg
    assert "<class" not in msg


# -- plausibility -------------------------------------------------------------------------------
def test_frequency_given_in_rad_per_s_warns():
    # the issue: steady_state(p, 174.3, 100) with rad/s given as Hz passed silently
    # (the paper's model has no voltage ceiling, so 174 Hz has a steady state, far beyond the
    # pump's speed limit: that warning comes too)
    p = ifmdh_tf.presets.paper()
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        try:
            ifmdh_tf.steady_state(p, 174.3, 100)
        except ifmdh_tf.OperatingPointError:
            pass  # whether a steady state exists at 174 Hz is not the point here
    msgs = [str(w.message) for w in rec if issubclass(w.category, IfmdhWarning)]
    assert any(re.search(r"was rad/s given \(that would be 27\.74 Hz\)", m) for m in msgs)


def test_displacement_in_ml_per_rev_warns():
    # the issue: replace({"pump.D_p": 55}) with mL/rev given as m³/rad passed silently
    p = ifmdh_tf.presets.paper()
    with pytest.warns(IfmdhWarning, match=r"'pump.D_p' = 55 .* likely a unit mistake.*mL/rev"):
        p.replace({"pump.D_p": 55})


def test_plausible_values_do_not_warn():
    p = ifmdh_tf.presets.paper()
    with warnings.catch_warnings():
        warnings.simplefilter("error", IfmdhWarning)
        for name in ifmdh_tf.presets.NAMES:
            ifmdh_tf.presets.get(name)
        p.replace({"pump.D_p": 2 * p.pump.D_p, "line.V": 5 * p.line.V})
        ifmdh_tf.steady_state(p, [10.0, 50.0, 2 * p.motor.f_rated], 50.0)
