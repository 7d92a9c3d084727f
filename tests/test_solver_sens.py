"""Forward sensitivities on the compiled solve path (Rodas4 on the augmented system [x; S]
with its exact Jacobian): the kernel on a closed form, the second derivatives it needs, and
the compiled sensitivities against the plain path (LSODA) and against finite differences
of compiled simulations, with effects, a variant column, a sensor delay, an output-only
key, a ramp and a standstill start; the fallback for correction maps.

Compilation is the cost here: every test that compiles shares one model specialisation
(the module-scoped ``probe``) and one set of keys, so the file compiles one augmented
system and one plant."""

import math
import warnings

import numpy as np
import pandas as pd
import pytest
import sympy as sp

import ifmdh_tf
from ifmdh_tf import fit
from ifmdh_tf.errors import IfmdhWarning
from ifmdh_tf.numeric import codegen, jit, rosenbrock, runtime, solver
from ifmdh_tf.parameters.params import CorrectionMap
from ifmdh_tf.physics import functions

needs_numba = pytest.mark.skipif(not jit.available(), reason="numba not installed (optional extra)")

KEYS = ("hydraulic_motor.C_pm", "effects.turbulent_leakage.k", "effects.line_pressure_drop.k",
        "effects.coulomb_friction_pump.T_c", "effects.sensor_delay.delay",
        "effects.sensor_offset.p_MPa.offset")  # fmt: skip
VARIANT = ("effects.coulomb_friction_pump.T_c", {"effects.coulomb_friction_pump.omega_s": 5.0})
CHANNELS = ("n_m_rpm", "p_MPa", "T_sh_Nm")
#: finite-difference steps of the ODE columns checked against compiled simulations
STEPS = {"hydraulic_motor.C_pm": 2e-14, "effects.turbulent_leakage.k": 1e-10,
         "effects.line_pressure_drop.k": 1e10, "effects.sensor_delay.delay": 1e-4}  # fmt: skip


# -- the kernel, in plain Python, on a closed form ------------------------------------------
def test_solve_sens_on_a_closed_form():
    """x' = -a x²: x = x0/(1 + a x0 t), S = ∂x/∂a = -x0² t/(1 + a x0 t)²; the augmented
    Jacobian's blocks J = -2 a x and L = ∂(J S + f_a)/∂x = -2 a S - 2 x.  Measured at
    rtol 1e-10: S to 5.8e-11 in 573 steps; without the block L (a Rosenbrock method with a
    wrong Jacobian loses its order) 213 896 steps and 3.3e-7."""
    a, x0 = 3.0, 2.0

    def fun(t, z, d, out):
        out[0] = -a * z[0] ** 2
        out[1] = -2 * a * z[0] * z[1] - z[0] ** 2

    def jac(t, z, d, out):
        out[0, 0] = -2 * a * z[0]

    def low(t, z, d, out):
        out[0, 0] = -2 * a * z[1] - 2 * z[0]

    t = np.linspace(0.0, 2.0, 21)
    Y = np.zeros((2, t.size))
    st = rosenbrock.solve_sens(np.array([x0, 0.0]), t, np.zeros(0), 0.0, 1e-10,
                               np.array([1e-12, 1e-12]), fun, jac, low, 1, 0.0, Y)  # fmt: skip
    assert st[0] == 0 and st[4] < 2000
    den = 1 + a * x0 * t
    np.testing.assert_allclose(Y[0], x0 / den, rtol=1e-8, atol=0)
    np.testing.assert_allclose(Y[1], -(x0**2) * t / den**2, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("x", [-3e6, -20.0, -0.5, 0.0, 0.7, 15.0, 4e5])
def test_second_derivatives_of_the_helper_functions(x):
    """The exact Jacobian of the augmented system differentiates the model twice: the
    derivatives of ssqrt_d (with the numeric floor) and of absd against central differences
    of their numeric implementations."""
    s = sp.Symbol("s", real=True)
    for fn, num in ((functions.ssqrt_d, runtime.SCALAR_FUNCS["ssqrt_d"]),
                    (functions.absd, runtime.SCALAR_FUNCS["absd"])):  # fmt: skip
        d = codegen.lambdify([s], [sp.diff(fn(s), s)], vectorised=False)
        h = 1e-4 * max(abs(x), 1.0)
        if fn is functions.ssqrt_d and abs(abs(x) - runtime.SSQRT_FLOOR) < 2 * h:
            continue
        if x == 0.0 and fn is functions.absd:
            assert d(x)[0] == 0.0  # the kink: its derivative taken as 0 there
            continue
        fd = (num(x + h) - num(x - h)) / (2 * h)
        assert d(x)[0] == pytest.approx(fd, rel=1e-6, abs=1e-12 * abs(num(x))), (fn, x)


# -- the model: compiled against the plain path and against finite differences -------------
@pytest.fixture(scope="module")
def probe(paper):
    """Effects at and off their neutral values, a sensor delay and an output-only key."""
    return (paper.with_effect("coulomb_friction_pump", T_c=0.0)
            .with_effect("turbulent_leakage", k=1e-9).with_effect("line_pressure_drop", k=5e11)
            .with_effect("sensor_delay", delay=0.01)
            .with_effect("sensor_offset.p_MPa", offset=0.0))  # fmt: skip


@pytest.fixture(scope="module")
def records():
    t = np.linspace(0.0, 2.0, 401)
    ramp = pd.DataFrame({"time_s": t, "f_s_Hz": np.interp(t, [0, 0.5, 1, 2], [30, 30, 40, 40]),
                         "T_l_Nm": np.interp(t, [0, 1.2, 1.3, 2], [80, 80, 150, 150])})  # fmt: skip
    still = pd.DataFrame({"time_s": t, "f_s_Hz": np.interp(t, [0, 1, 2], [0, 35, 35]),
                          "T_l_Nm": np.interp(t, [0, 1, 2], [0, 100, 100])})  # fmt: skip
    return {"ramp": ramp, "standstill": still}


@pytest.fixture(scope="module")
def sens(probe, records):
    """The sensitivities of both records on both paths at rtol 1e-8 (one compilation)."""
    out = {}
    for name, rec in records.items():
        for on in (False, True):
            out[name, on] = fit.sensitivities(probe, rec, KEYS, variants=[VARIANT], rtol=1e-8,
                                              jit=on)  # fmt: skip
    return out


@needs_numba
@pytest.mark.parametrize("name", ["ramp", "standstill"])
def test_compiled_sensitivities_match_the_plain_path(sens, name):
    """Measured (max difference / max abs(plain)) at rtol 1e-8: outputs ≤ 1.3e-6, the ODE
    and variant columns ≤ 1.4e-5, the delay column (-ẏ, formed from the states on both
    paths) ≤ 8.6e-5, the output-only key exactly; both paths err by the solver's tolerance
    (against finite differences: the compiled path ≤ 2.0e-5, LSODA ≤ 8.2e-5), so 2e-4."""
    plain, comp = sens[name, False], sens[name, True]
    assert comp.stats["method"].startswith("Rodas4 (compiled")
    assert plain.stats["method"] == "LSODA (odeint)" and "note" not in comp.stats
    assert comp.stats["n_aug"] == plain.stats["n_aug"] == 7 * 6  # 4 ODE keys + 1 variant
    assert comp.keys == plain.keys and len(comp.keys) == len(KEYS) + 1
    for c in CHANNELS:
        y0, d0 = plain.channel(c)
        y1, d1 = comp.channel(c)
        assert np.max(np.abs(y1 - y0)) < 1e-5 * np.max(np.abs(y0)), c
        scale = np.max(np.abs(d0), axis=0)
        for j, key in enumerate(comp.keys):
            if scale[j] == 0.0:  # an offset of the pressure reading moves no other channel
                assert c != "p_MPa" and not np.any(d1[:, j]), (c, key)
                continue
            assert np.max(np.abs(d1[:, j] - d0[:, j])) < 2e-4 * scale[j], (c, key)
    # the steady start has S0 = -f_x⁻¹ f_θ, the standstill start S0 = 0
    assert np.all(comp.dx[:, 0, :] == 0.0) == (name == "standstill")
    np.testing.assert_allclose(comp.dx[:, 0, :], plain.dx[:, 0, :], rtol=1e-12, atol=0)


def _richardson(params, rec, key, h, one_sided=False):
    """Central differences at h and 2h of compiled simulations (rtol 1e-11), extrapolated
    (the five-point stencil);
    ``one_sided``: the second-order forward difference (a parameter at its bound 0)."""
    v = params.to_dict()[key]

    def sim(value):
        with warnings.catch_warnings():  # the standstill start turns backwards for 20 ms
            warnings.simplefilter("ignore", IfmdhWarning)
            out = ifmdh_tf.simulate(params.replace({key: value}), rec, rtol=1e-11, jit=True)
        return {c: out[c].to_numpy() for c in CHANNELS}

    if one_sided:
        y0, y1, y2 = sim(v), sim(v + h), sim(v + 2 * h)
        return {c: (-3 * y0[c] + 4 * y1[c] - y2[c]) / (2 * h) for c in CHANNELS}
    up1, dn1, up2, dn2 = sim(v + h), sim(v - h), sim(v + 2 * h), sim(v - 2 * h)
    return {c: (8 * (up1[c] - dn1[c]) - (up2[c] - dn2[c])) / (12 * h) for c in CHANNELS}


@needs_numba
@pytest.mark.parametrize("name", ["ramp", "standstill"])
def test_compiled_sensitivities_match_finite_differences(probe, records, sens, name):
    """Against Richardson-extrapolated central differences of compiled simulations: the ODE
    keys, the delay and the variant column (T_c at ω_s = 5 rad/s, differenced on a parameter
    set with that ω_s).  Measured (max error / max abs(reference)): ≤ 1.1e-5 for the ODE
    and variant columns, 2.0e-5 for the delay (LSODA's: ≤ 8.2e-5); bound 2e-4."""
    s = sens[name, True]
    rec = records[name]
    cases = [(key, probe, key, h, False) for key, h in STEPS.items()]
    shaped = probe.replace({"effects.coulomb_friction_pump.omega_s": 5.0})
    cases.append((s.keys[-1], shaped, VARIANT[0], 0.01, True))
    for label, params, key, h, one_sided in cases:
        ref = _richardson(params, rec, key, h, one_sided)
        j = s.keys.index(label)
        for c in CHANNELS:
            _, dy = s.channel(c)
            scale = np.max(np.abs(ref[c]))
            assert scale > 0 and math.isfinite(scale), (label, c)
            assert np.max(np.abs(dy[:, j] - ref[c])) < 2e-4 * scale, (label, c)


def test_correction_maps_integrate_on_the_plain_path_with_a_note(paper):
    """A model with a correction map is not compiled: the plain path's numbers exactly."""
    flat = CorrectionMap([0.0, 200.0], [0.0, 2e7], [[0.0, 1e-6], [0.0, 2e-6]])
    p = paper.replace({"pump.correction": flat})
    t = np.linspace(0.0, 0.5, 51)
    rec = pd.DataFrame({"time_s": t, "f_s_Hz": 30.0 + 10.0 * t, "T_l_Nm": 90.0})
    a = fit.sensitivities(p, rec, ["hydraulic_motor.C_pm"], jit=False)
    b = fit.sensitivities(p, rec, ["hydraulic_motor.C_pm"], jit=True if jit.available() else None)
    if jit.available():
        assert b.stats["note"] == solver.MAPS_NOTE
    np.testing.assert_array_equal(a.dy, b.dy)
    assert b.stats["method"] == "LSODA (odeint)"


class _Stop(Exception):
    pass


@pytest.mark.parametrize("flag", [pytest.param(True, marks=needs_numba), False])
def test_fit_and_diagnose_pass_jit_to_their_simulations_and_sensitivities(paper, monkeypatch,
                                                                          flag):  # fmt: skip
    """``jit`` of fit and diagnose is the default of every run inside (None: the variable)."""
    import ifmdh_tf.diagnosis.pipeline as pipeline
    import ifmdh_tf.fit.solver as fit_solver

    seen = []

    def spy(*args, **kwargs):
        seen.append((kwargs.get("jit"), jit.enabled(kwargs.get("jit"))))
        raise _Stop

    monkeypatch.setenv("IFMDH_TF_JIT", "0" if flag else "1")
    t = np.linspace(0.0, 1.0, 101)
    rec = ifmdh_tf.simulate(paper, pd.DataFrame({"time_s": t, "f_s_Hz": 30.0, "T_l_Nm": 80.0}))
    noise = {c: 1.0 for c in rec.columns if c not in ("time_s", "f_s_Hz", "T_l_Nm")}
    monkeypatch.setattr(fit_solver, "sensitivities", spy)
    with pytest.raises(_Stop):
        fit.fit(rec, paper, ["hydraulic_motor.C_pm"], noise=noise, jit=flag)
    monkeypatch.setattr(pipeline, "simulate", spy)
    with pytest.raises(_Stop):
        ifmdh_tf.diagnose(rec, paper, jit=flag)
    assert seen == [(None, flag and jit.available())] * 2
    assert jit.enabled(None) == (not flag and jit.available())  # the variable again outside
