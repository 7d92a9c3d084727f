"""The compiled solve path (Rodas4 in numba, ifmdh_tf.numeric.solver): the method on closed
forms, and every record the plain path runs gives the plain path's answer to the solver's
tolerance (effects, user terms, sensor faults, standstill), or falls back with a note."""

import glob
import os

import numpy as np
import pandas as pd
import pytest

import ifmdh_tf
from ifmdh_tf.errors import SimulationError
from ifmdh_tf.numeric import jit, rosenbrock, solver
from ifmdh_tf.parameters.params import CorrectionMap

from conftest import EFFECT_EXAMPLES

needs_numba = pytest.mark.skipif(not jit.available(), reason="numba not installed (optional extra)")
run = ifmdh_tf.simulation.fast_path.run


# -- the method, in plain Python, on closed forms --------------------------------------------
def _stiff():
    """y' = A (y - g(t)) + g'(t), g = (sin t, 2 - 0.7 t): solution g + exp(At)(y0 - g(0)),
    A with eigenvalues -1 and -1e4 (stiff).  The stiff component is driven linearly in time,
    as the drive's inputs are between their breakpoints (a Rosenbrock method loses order on
    a stiff component that follows a curved forcing: the Prothero-Robinson problem)."""
    A = np.array([[-1.0, 0.0], [2.0, -1e4]])

    def g(t):
        return np.array([np.sin(t), 2.0 - 0.7 * t]), np.array([np.cos(t), -0.7])

    def rhs(t, y, d, out):
        v, dv = g(t)
        out[:] = A @ (y - v) + dv

    def jac(t, y, d, out):
        out[:] = A

    return rhs, jac, g, A


def test_rodas4_stiff_linear_system_to_its_tolerance():
    from scipy.linalg import expm

    rhs, jac, g, A = _stiff()
    t = np.linspace(0.0, 2.0, 41)
    y0 = np.array([1.0, 3.0])
    for rtol in (1e-5, 1e-8):
        Y = np.zeros((2, t.size))
        st = rosenbrock.solve(y0, t, 0, t.size - 1, np.zeros(0), 0.0, rtol,
                              np.full(2, rtol), rhs, jac, None, Y)  # fmt: skip
        exact = np.array([g(tt)[0] + expm(A * tt) @ (y0 - g(0.0)[0]) for tt in t]).T
        assert st[0] == 0
        err = np.max(np.abs(Y - exact))
        assert err < 5 * rtol  # the tolerance (local, per step) bounds the global error
        assert st[4] < (100 if rtol > 1e-6 else 400)  # stiff: no explicit-method step limit


def test_rodas4_steps_end_on_the_breakpoints():
    # y' = u(t), u piecewise linear with a kink at 0.3: y exact is piecewise quadratic
    def u(t):
        return np.interp(t, [0.0, 0.3, 1.0], [0.0, 3.0, -4.0])

    def rhs(t, y, d, out):
        out[0] = u(t)

    def jac(t, y, d, out):
        out[:] = 0.0

    t = np.linspace(0.0, 1.0, 11)
    Y = np.zeros((1, t.size))
    rosenbrock.solve(np.zeros(1), t, 0, 10, np.array([0.3]), 0.0, 1e-10, np.array([1e-12]),
                     rhs, jac, None, Y)  # fmt: skip
    exact = [np.trapezoid(u(np.linspace(0, tt, 20001)), np.linspace(0, tt, 20001)) for tt in t]
    np.testing.assert_allclose(Y[0], exact, atol=1e-9)


def test_rodas4_reports_a_blow_up():
    # y' = y², y(0) = 1: y = 1/(1 - t), infinite at t = 1
    def rhs(t, y, d, out):
        out[0] = y[0] * y[0]

    def jac(t, y, d, out):
        out[0, 0] = 2.0 * y[0]

    t = np.array([0.0, 0.5, 2.0])
    Y = np.zeros((1, 3))
    st = rosenbrock.solve(np.ones(1), t, 0, 2, np.zeros(0), 0.0, 1e-6, np.array([1e-9]), rhs, jac,
                          None, Y)  # fmt: skip
    assert st[0] != 0 and 0.99 < st[1] < 1.01  # stops at the blow-up, reports where
    assert Y[0, 1] == pytest.approx(2.0, rel=1e-5)
    with pytest.raises(SimulationError, match=r"t = (0\.99|1(\.0)?)"):
        solver.failed(st[0], st[1], t, np.vstack([Y, np.zeros((6, 3))]))


def test_span_solver_on_an_autonomous_stiff_closed_form():
    """solve_span (Rodas4 with ∂f/∂t = 0, for autonomous spans): on a stiff linear closed
    form within a few tolerances of the exact answer, with the steps and the answer of
    solve and one right-hand side fewer per step (solve's ∂f/∂t quotient)."""
    from scipy.linalg import expm

    A = np.array([[-1.0, 0.3], [2.0, -1e4]])
    c = np.array([0.3, 2.0])

    def rhs(t, y, d, out):
        out[:] = A @ (y - c)

    def jac(t, y, d, out):
        out[:] = A

    t = np.linspace(0.0, 2.0, 21)
    y0 = np.array([1.0, 3.0])
    exact = np.array([c + expm(A * tt) @ (y0 - c) for tt in t]).T
    for rtol in (1e-5, 1e-8):
        Ys, Yp = np.zeros((2, t.size)), np.zeros((2, t.size))
        args = (np.zeros(0), 0.0, rtol, np.full(2, rtol), rhs, jac, None)
        st = rosenbrock.solve(y0, t, 0, t.size - 1, *args, Ys)
        sp = rosenbrock.solve_span(y0, t, 0, t.size - 1, *args, Yp)
        assert st[0] == sp[0] == 0
        assert np.max(np.abs(Yp - exact)) < 5 * rtol
        np.testing.assert_allclose(Yp, Ys, rtol=1e-12, atol=1e-14)  # ∂f/∂t is 0 here
        assert sp[4] == st[4] and sp[2] == st[2] - sp[3]  # one f fewer per Jacobian


def test_span_solver_one_span_at_a_time_as_a_sampled_loop_calls_it():
    """Span after span (each a sample period, the step carried across): the answer of one
    run over all, to the tolerance, and never a right-hand side beyond the span."""
    seen = []

    def rhs(t, y, d, out):  # an autonomous nonlinear oscillator, damped
        seen.append(t)
        out[0] = y[1]
        out[1] = -4.0 * np.sin(y[0]) - 0.3 * y[1]

    def jac(t, y, d, out):
        out[0, 0], out[0, 1] = 0.0, 1.0
        out[1, 0], out[1, 1] = -4.0 * np.cos(y[0]), -0.3

    t = np.linspace(0.0, 3.0, 301)
    y0 = np.array([1.0, 0.0])
    Y1 = np.zeros((2, t.size))
    rosenbrock.solve(y0, t, 0, t.size - 1, np.zeros(0), 0.0, 1e-10, np.full(2, 1e-12), rhs,
                     jac, None, Y1)  # fmt: skip
    Y = np.zeros((2, t.size))
    z, h = y0.copy(), 0.0
    for i in range(t.size - 1):
        seen.clear()
        st = rosenbrock.solve_span(z, t, i, i + 1, np.zeros(0), h, 1e-7, np.full(2, 1e-9), rhs,
                                   jac, None, Y)  # fmt: skip
        assert st[0] == 0 and max(seen) <= t[i + 1]
        z, h = Y[:, i + 1].copy(), st[5]
    assert np.max(np.abs(Y - Y1)) < 2e-6


# -- the compiled path against the plain one -------------------------------------------------
def _rec(t_end=3.0, n=601, start=15.0):
    t = np.linspace(0, t_end, n)
    return pd.DataFrame({
        "time_s": t,
        "f_s_Hz": np.interp(t, [0, 0.5, 2.0, 3.0], [start, start, 35, 35]),
        "T_l_Nm": np.interp(t, [0, 1.0, 2.5, 3.0], [40, 40, 160, 160]),
    })  # fmt: skip


#: the plain path (LSODA) at rtol 1e-9 is within about 2e-6 of the exact answer (relative to
#: each state's range) on these records, the compiled one within 2e-7
TOL = 5e-6


def _agree(a, b, tol):
    scale = np.abs(a.x).max(axis=1, keepdims=True) + 1e-300
    assert np.max(np.abs(a.x - b.x) / scale) < tol
    ca, cb = a.channels(), b.channels()
    for ch in ca:
        assert np.max(np.abs(ca[ch] - cb[ch])) <= tol * (np.max(np.abs(ca[ch])) + 1e-9), ch


@needs_numba
def test_compiled_path_is_the_plain_path_with_effects_and_a_user_term(paper):
    p = paper
    for e in ("coulomb_friction_pump", "turbulent_leakage", "rotor_heating", "extra_term",
              "sensor_gain", "sensor_offset"):  # fmt: skip
        p = p.with_effect(e, **EFFECT_EXAMPLES[e])
    a = run(p, _rec(), rtol=1e-9, jit=False)
    b = run(p, _rec(), rtol=1e-9, jit=True)
    assert b.stats["method"] == "Rodas4 (compiled, numba)" and "note" not in b.stats
    _agree(a, b, TOL)
    _agree(run(p, _rec(), rtol=1e-12, jit=False), b, 1e-6)  # closer to the exact answer
    # the user term acts: without it the record differs far beyond the tolerance
    c = run(p.replace({"effects.extra_term": None}), _rec(), rtol=1e-9, jit=True)
    assert np.max(np.abs(c.x[3] - b.x[3])) > 1e-3 * np.max(np.abs(b.x[3]))


@needs_numba
def test_compiled_path_with_a_sensor_delay(paper):
    p = paper.with_effect("sensor_delay", **EFFECT_EXAMPLES["sensor_delay"])
    a = run(p, _rec(), rtol=1e-9, jit=False)
    b = run(p, _rec(), rtol=1e-9, jit=True)
    _agree(a, b, TOL)
    i = int(np.searchsorted(b.t, 1.0))  # the reading at 1 s is the speed of 0.98 s
    j = int(np.searchsorted(b.t, 0.98))
    assert b.channels()["n_T_rpm"][i] == pytest.approx(b.x[4, j] * 30 / np.pi, rel=1e-9)


@needs_numba
def test_compiled_path_from_standstill(paper):
    t = np.linspace(0.0, 2.0, 401)
    rec = pd.DataFrame({"time_s": t, "f_s_Hz": np.interp(t, [0, 0.5, 1.5, 2], [0, 0, 30, 30]),
                        "T_l_Nm": 0.0})  # fmt: skip
    a = run(paper, rec, rtol=1e-9, jit=False)
    b = run(paper, rec, rtol=1e-9, jit=True)
    assert np.all(b.x[:, :100] == 0.0)  # held at rest until the ramp starts
    _agree(a, b, TOL)


@needs_numba
def test_compiled_path_at_the_default_tolerance_is_as_accurate_as_lsoda(paper):
    rec = _rec()
    ref = run(paper, rec, rtol=1e-11, jit=False)
    lsoda = run(paper, rec, jit=False)
    comp = run(paper, rec, jit=True)
    e_l, e_c = (np.max(np.abs(r.x[4] - ref.x[4])) for r in (lsoda, comp))
    assert e_c <= max(e_l, 1e-6 * np.max(np.abs(ref.x[4])))


@needs_numba
def test_correction_maps_fall_back_with_a_note(paper):
    flat = CorrectionMap([0.0, 200.0], [0.0, 2e7], [[0.0, 1e-6], [2e-6, 3e-6]])
    p = paper.replace({"pump.correction": flat})
    a = run(p, _rec(), rtol=1e-8, jit=False)
    b = run(p, _rec(), rtol=1e-8, jit=True)
    assert b.stats["note"] == solver.MAPS_NOTE and "LSODA" in b.stats["method"]
    np.testing.assert_array_equal(a.x, b.x)


@needs_numba
def test_other_methods_fall_back_with_a_note(paper):
    b = run(paper, _rec(n=61), method="BDF", jit=True)
    assert "BDF" in b.stats["method"] and "'BDF'" in b.stats["note"]


@needs_numba
def test_compiled_code_is_cached_on_disk(paper):
    """A second process compiles nothing: the kernel and the system load from numba's cache
    beside the generated modules (in the cache folder this session uses)."""
    import subprocess
    import sys

    code = ("import numpy as np, pandas as pd, ifmdh_tf\n"
            "from ifmdh_tf.numeric import solver\n"
            "rec = pd.DataFrame({'time_s': [0.0, 0.1], 'f_s_Hz': 30.0, 'T_l_Nm': 50.0})\n"
            "r = ifmdh_tf.simulation.fast_path.run('paper', rec, jit=True)\n"
            "hits, misses = solver.cache_counts()\n"
            "print(r.stats['method'], hits, misses, *solver.loaded_files())\n")  # fmt: skip
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    outs = [subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           env=env, check=True).stdout.split() for _ in range(2)]  # fmt: skip
    hits, misses, *files = outs[1][3:]
    assert " ".join(outs[1][:3]) == "Rodas4 (compiled, numba)"
    assert int(misses) == 0 and int(hits) >= 4  # solve, run, sys_rhs, sys_jac from the cache
    kernel, system = sorted(files)
    assert "def solve(" in open(kernel).read() and "model_rhs" in open(system).read()
    folder = os.path.dirname(kernel)
    assert glob.glob(os.path.join(folder, "__pycache__", "*.nbi"))
    assert glob.glob(os.path.join(folder, "__pycache__", "*.nbc"))
