"""Output-error fitting and forward sensitivities (ifmdh_tf.fit)."""

import json
import warnings

import numpy as np
import pytest

import ifmdh_tf
from ifmdh_tf import fit
from ifmdh_tf.diagnosis import synthetic
from ifmdh_tf.errors import DataError, IfmdhWarning, ParameterError
from ifmdh_tf.paper import cases


@pytest.fixture(scope="module")
def inputs():
    return synthetic.protocol(1003, duration=6.0, sample_rate=100.0)


def _fd(params, inputs, key, h, channels=("n_m_rpm", "p_MPa", "T_sh_Nm")):
    """Central finite difference of simulated channels, tight tolerance (the oracle)."""
    v = params.to_dict()[key]
    up = ifmdh_tf.simulate(params.replace({key: v + h}), inputs, rtol=1e-11)
    dn = ifmdh_tf.simulate(params.replace({key: v - h}), inputs, rtol=1e-11)
    return {c: (up[c] - dn[c]).to_numpy() / (2 * h) for c in channels}


@pytest.mark.parametrize(
    "key, setup, h",
    [
        ("hydraulic_motor.C_pm", {}, 2e-14),
        ("coupling_pump.K_p", {}, 1.0),
        (
            "effects.rotor_heating.gain",
            {"effects.rotor_heating.gain": 0.2, "effects.rotor_heating.tau": 2.0},
            1e-3,
        ),
        ("effects.line_pressure_drop.k", {"effects.line_pressure_drop.k": 5e11}, 1e9),
        ("effects.sensor_delay.delay", {"effects.sensor_delay.delay": 0.01}, 1e-4),
    ],
)
def test_sensitivities_match_finite_differences(paper, inputs, key, setup, h):
    """Against the Richardson extrapolation of central differences at h and 2h.

    Measured (max error / max abs(reference)): the extrapolated reference agrees with the
    sensitivities to 2e-7 ... 1.7e-4 over these cases (the sensitivity integration at
    rtol 1e-8 is the limit, not the reference), so 5e-4 is the bound, not 1 %.
    """
    params = paper.replace(setup) if setup else paper
    s = fit.sensitivities(params, inputs, [key], rtol=1e-8)
    ref = _fd(params, inputs, key, h)
    ref2 = _fd(params, inputs, key, 2 * h)
    for c, d in ref.items():
        rich = (4 * d - ref2[c]) / 3  # central differences: error O(h²) cancels
        _, dy = s.channel(c)
        scale = np.max(np.abs(rich))
        assert scale > 0
        assert np.max(np.abs(dy[:, 0] - rich)) < 5e-4 * scale, c


def test_sensitivity_at_the_neutral_value_and_of_the_initial_state(paper):
    """At θ = 0 the sensitivity exists (effect active at 0) and starts at -f_x⁻¹ f_θ."""
    t = np.linspace(0, 1.0, 101)
    import pandas as pd

    inp = pd.DataFrame({"time_s": t, "f_s_Hz": 27.0, "T_l_Nm": 120.0})
    probe = paper.with_effect("turbulent_leakage", k=0.0)
    s = fit.sensitivities(probe, inp, ["effects.turbulent_leakage.k"])
    # constant inputs: the run sits at the steady state, so dy/dk is the steady derivative
    h = 1e-10
    up = ifmdh_tf.steady_state(paper.with_effect("turbulent_leakage", k=h), 27.0, 120.0)
    base = ifmdh_tf.steady_state(paper, 27.0, 120.0)
    for c in ("n_m_rpm", "p_MPa", "q_p_Lmin"):
        steady_d = (up[c] - base[c]) / h
        _, dy = s.channel(c)
        assert dy[0, 0] == pytest.approx(steady_d, rel=1e-3)
        assert dy[-1, 0] == pytest.approx(steady_d, rel=1e-3)
    with pytest.raises(ParameterError, match="not active"):
        fit.sensitivities(paper, inp, ["effects.turbulent_leakage.k"])


def test_variant_columns_equal_direct_runs(paper, inputs):
    probe = paper.with_effect("rotor_heating", gain=0.0, tau=1.0)
    key = "effects.rotor_heating.gain"
    s = fit.sensitivities(
        probe, inputs, [key], variants=[(key, {"effects.rotor_heating.tau": 4.0})]
    )
    direct = fit.sensitivities(probe.replace({"effects.rotor_heating.tau": 4.0}), inputs, [key])
    assert s.keys == (key, "effects.rotor_heating.gain@tau=4")
    np.testing.assert_allclose(s.dy[:, :, 1], direct.dy[:, :, 0], rtol=0,
                               atol=1e-4 * np.max(np.abs(direct.dy)))  # fmt: skip
    assert np.max(np.abs(s.dy[:, :, 1] - s.dy[:, :, 0])) > 0.1 * np.max(np.abs(s.dy[:, :, 0]))
    with pytest.raises(ParameterError, match="neutral"):
        fit.sensitivities(probe.replace({key: 0.1}), inputs, [key],
                          variants=[(key, {"effects.rotor_heating.tau": 4.0})])  # fmt: skip


def test_fit_recovers_a_parameter_within_its_stated_uncertainty(paper, inputs):
    truth = paper.replace({"hydraulic_motor.C_pm": 1.25e-12})
    rec = synthetic.record(truth, inputs, seed=1004)
    res = fit.fit(rec, paper, ["hydraulic_motor.C_pm"])
    v, se = res.values["hydraulic_motor.C_pm"], res.stderr["hydraulic_motor.C_pm"]
    assert abs(v - 1.25e-12) < 4 * se
    assert se < 0.02 * 1.25e-12
    lo, hi = res.conf_interval(0.999)["hydraulic_motor.C_pm"]
    assert lo < 1.25e-12 < hi
    assert res.redchi == pytest.approx(1.0, abs=0.1)  # noise levels estimated from the data
    assert res.nrmse_after["n_m_rpm"] < res.nrmse_before["n_m_rpm"]
    assert res.params.hydraulic_motor.C_pm == v
    json.dumps(res.to_dict())
    assert "FitResult" in repr(res) and len(res.plot().axes) == len(res.channels)


def test_finite_differences_agree_with_sensitivities(paper, inputs):
    truth = paper.with_effect("coulomb_friction_motor", T_c=3.0)
    rec = synthetic.record(truth, inputs, seed=1005)
    a = fit.fit(rec, paper, ["effects.coulomb_friction_motor.T_c"], noise=synthetic.NOISE)
    b = fit.fit(rec, paper, ["effects.coulomb_friction_motor.T_c"], noise=synthetic.NOISE,
                jac="fd")  # fmt: skip
    key = "effects.coulomb_friction_motor.T_c"
    assert a.values[key] == pytest.approx(b.values[key], rel=1e-3)
    assert a.stderr[key] == pytest.approx(b.stderr[key], rel=0.02)
    assert abs(a.values[key] - 3.0) < 4 * a.stderr[key]
    # a step below what the solver resolves is refused instead of giving a zero Jacobian
    with pytest.raises(ParameterError, match="too small for the solver tolerance"):
        fit.fit(rec, paper, [key], jac="fd", diff_step=1e-8, rtol=1e-6)


def test_bounds_hold(paper, inputs):
    rec = synthetic.record(paper, inputs, seed=1006)  # nothing hidden: T_c = 0 is the truth
    res = fit.fit(rec, paper, ["effects.coulomb_friction_pump.T_c"])
    assert res.values["effects.coulomb_friction_pump.T_c"] >= 0.0
    res = fit.fit(rec, paper, ["effects.coulomb_friction_pump.T_c"],
                  bounds={"effects.coulomb_friction_pump.T_c": (1.0, 10.0)})  # fmt: skip
    assert res.values["effects.coulomb_friction_pump.T_c"] == pytest.approx(1.0, abs=1e-6)
    assert res.at_bound["effects.coulomb_friction_pump.T_c"]


def test_unidentifiable_parameters_warn(paper):
    """On a constant-pressure record the pump and motor laminar leakages cannot be separated."""
    rec = synthetic.record(paper.replace({"hydraulic_motor.C_pm": 1.0e-12}),
                           cases.case1_inputs(duration=4.0, sample_rate=50.0), seed=1007)  # fmt: skip
    with pytest.warns(IfmdhWarning, match="strongly correlated"):
        res = fit.fit(rec, paper, ["pump.C_pp", "hydraulic_motor.C_pm"])
    assert abs(res.correlation[0, 1]) > 0.95
    # a parameter with no influence at all: the smoothing speed of a zero Coulomb torque
    probe = paper.with_effect("coulomb_friction_pump", T_c=0.0)
    with pytest.warns(IfmdhWarning, match="no information"):
        fit.fit(rec, probe, ["effects.coulomb_friction_pump.omega_s"], max_nfev=3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fit.fit(rec, paper, ["pump.C_pp", "hydraulic_motor.C_pm"], warn=False, max_nfev=3)


def test_bad_requests_are_clear_errors(paper, inputs):
    rec = synthetic.record(paper, inputs, seed=1008, channels=["p_MPa"])
    with pytest.raises(ParameterError, match="integer"):
        fit.fit(rec, paper, ["motor.pole_pairs"])
    with pytest.raises(ParameterError, match="unknown key"):
        fit.fit(rec, paper, ["pump.D_x"])
    with pytest.raises(ParameterError, match="no effect 'valve_stiction'"):
        fit.fit(rec, paper, ["effects.valve_stiction.F"])
    with pytest.raises(DataError, match="'n_T_rpm' is not in the record"):
        fit.fit(rec, paper, ["pump.C_pp"], channels=["n_T_rpm"])
    with pytest.raises(ParameterError, match="low >= high"):
        fit.fit(rec, paper, ["pump.C_pp"], bounds={"pump.C_pp": (1.0, 0.0)})
    with pytest.raises(ParameterError, match="listed twice"):
        fit.fit(rec, paper, ["pump.C_pp", "pump.C_pp"])
    with pytest.raises(DataError, match="at least 5"):
        fit.noise_level([1.0, 2.0])


def test_noise_level_is_unbiased_and_robust():
    rng = np.random.default_rng(3)
    t = np.linspace(0, 20, 20001)
    smooth = 400 * np.sin(0.5 * t) + 30 * (t > 7)  # slow signal with a step
    est = [fit.noise_level(smooth + rng.normal(0, 0.7, t.size)) for _ in range(50)]
    assert np.mean(est) == pytest.approx(0.7, rel=0.01)
    assert np.std(est) < 0.02


@pytest.mark.parametrize("kt", [0, 1, 5, 16])
def test_sensitivity_iteration_matrix_is_the_kronecker_block_diagonal(kt):
    """LSODA's iteration matrix of the augmented system, set entry by entry, is
    ``diag(f_x, kron(f_x, I))`` (the straightforward construction)."""
    from scipy.linalg import block_diag

    from ifmdh_tf.fit.jacobian import iteration_matrix

    fx = np.random.default_rng(kt).standard_normal((7, 7))
    want = block_diag(fx, np.kron(fx, np.eye(kt))) if kt else fx
    assert np.array_equal(iteration_matrix(fx, kt), want)


def test_a_whitened_fit_summarises_itself_from_its_own_simulations(monkeypatch):
    """The fit's NRMSE before and after come from the simulations its residuals already ran
    (at the start and at the solution): at most one simulation beyond the solver's own
    evaluations (the solution's, when the last trial point was rejected), and the same
    NRMSE as simulating the initial and fitted models afresh."""
    from ifmdh_tf.diagnosis.noise import ChannelNoise
    from ifmdh_tf.fit import problem, solver
    from ifmdh_tf.paper import cases

    p = ifmdh_tf.presets.paper()
    truth = p.replace({"hydraulic_motor.C_pm": 1.2 * p.hydraulic_motor.C_pm})
    chans = ["p_MPa", "n_T_rpm"]
    rec = synthetic.record(truth, cases.case2_inputs(duration=3.0, sample_rate=100.0), seed=3,
                           channels=chans)  # fmt: skip
    keys = ["pump.C_wp", "hydraulic_motor.C_pm"]
    whiten = {"p_MPa": ChannelNoise(white=0.01, ar=0.01, phi=0.8, dt=0.01).whiten}
    calls = []
    real = solver.simulate_channels

    def counting(*a, **kw):
        calls.append(1)
        return real(*a, **kw)

    monkeypatch.setattr(solver, "simulate_channels", counting)
    res = solver.fit(rec, p, keys, noise={"p_MPa": 0.02, "n_T_rpm": 0.5}, whiten=whiten,
                     warn=False)  # fmt: skip
    assert res.success and res.nfev >= 3
    assert len(calls) <= res.nfev + 1
    y = {c: rec[c].to_numpy(float) for c in chans}
    for model, got in ((res.params_initial, res.nrmse_before), (res.params, res.nrmse_after)):
        sim = real(model, rec, chans, 1e-7, None)
        assert got == {c: problem.nrmse(y[c], sim[i]) for i, c in enumerate(chans)}


def test_output_sensitivities_of_ode_keys_alone_equal_the_column_by_column_assembly():
    """An output's sensitivities to ODE keys alone (returned as formed) are those assembled
    column by column when an output-only key is among them, and every call returns a new
    array (scaling one in place leaves the next call unchanged)."""
    import pandas as pd

    from ifmdh_tf.fit import sensitivities

    p = ifmdh_tf.presets.paper().with_effect("sensor_offset", channel="p_MPa", offset=0.0)
    t = np.linspace(0.0, 1.0, 101)
    inp = pd.DataFrame({"time_s": t, "f_s_Hz": 20.0 + 5.0 * t, "T_l_Nm": 100.0})
    ode = ["hydraulic_motor.C_pm", "load.B_T"]
    plain = sensitivities(p, inp, ode)
    mixed = sensitivities(p, inp, ode + ["effects.sensor_offset.p_MPa.offset"])
    for c in ("p_MPa", "n_T_rpm"):
        a = plain.channel(c)[1]
        np.testing.assert_array_equal(a, mixed.channel(c)[1][:, :2])
        a *= 0.0
        assert np.any(plain.channel(c)[1] != 0.0)
