"""Core benchmarks: simulation paths, vectorised operating points, linearisation + Bode.

Run on demand (not a test):  python benchmarks/bench_core.py [--quick]

Every figure is printed as a ratio against a baseline measured in the same process, on
the same case, at the same tolerances, so the machine's load cancels out as far as it can:

1. Case-1-like record (10 s, speed ramp 280 -> 1000 rpm under 100 N·m, 2560 Hz output):
   ``ifmdh_tf.simulate`` (plain, and ``jit=True``: the compiled Rodas4 path at three
   tolerances, its first call in fresh processes, compiling and then cached; scikit-sundae's
   CVODE beside it when importable), the Figure-2 diagram through the compiled path
   and through plain python-control, against a hand-written scipy ``solve_ivp`` RHS of the
   same equations (LSODA, same rtol/atol).  Accuracy of each against a tight reference.
2. 100 000 operating points: vectorised ``steady_state`` against a loop of
   ``control.find_operating_point`` (timed on a subset, extrapolated), with their agreement.
3. ``linearize`` + Bode at 500 frequencies: first call in a fresh process (after import)
   and warm.
4. Closed loop (10 s, set point ramp 400 -> 900 rpm and a 100 -> 150 N·m load step, PI with
   anti-windup at [inverter] limits): ``simulate(..., controller=...)`` (plain and numba) against
   python-control's ``input_output_response`` of the same interconnection
   (``ifmdh_tf.closed_loop.loop.closed_loop_system``, LSODA rtol 1e-6) and against the open-loop ``simulate``
   of the same record (fed the f_s the loop commanded); the first closed-loop run after import
   in a fresh process.

At the end every figure is printed beside its accepted value (benchmarks/accepted.py,
benchmarks/accepted.json) with their ratio, flagged when more than 1.3x worse; ``--accept``
records this run's figures as the accepted ones.
"""

from __future__ import annotations

import argparse
import math
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd

import ifmdh_tf
import ifmdh_tf.numeric.jit

sys.path.insert(0, str(Path(__file__).resolve().parent))
import accepted  # noqa: E402  (benchmarks/accepted.py, beside this script)

from ifmdh_tf.simulation.fast_path import InputSignal


def best(fn, repeat=5):
    """Best-of-N wall time [s] and the last result."""
    out, times = None, []
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def hand_written_rhs(p):
    """The model equations (docs/model.md) typed by hand (nominal model, no maps): the baseline a user would write."""
    m, pp, hp, ld = p.motor, p.pump, p.hydraulic_motor, p.load
    K_p, K_m, i_d, r, eta = (
        p.coupling_pump.K,
        p.coupling_load.K,
        p.drive.i_d,
        p.reducer.ratio,
        p.reducer.efficiency,
    )
    G2 = p.line.V / p.line.E_eff
    two_pi = 2 * math.pi

    def f(t, x, fs, Tl):
        w_e, w_p, th1, w_m, w_T, th2, P = x
        U = m.U_boost + (m.U_rated - m.U_boost) * fs / m.f_rated
        X = (m.X_ls + m.X_lr) * fs / m.f_rated
        ws = two_pi * fs / m.pole_pairs
        S = (ws - w_e) / ws
        Te = (
            m.phases
            * m.pole_pairs
            * U
            * U
            * m.R_r
            * S
            / (two_pi * fs * ((m.R_s * S + m.R_r) ** 2 + X * X * S * S))
        )
        G1 = pp.z_p * pp.V_dead * (1 - math.exp((pp.P_0 - P) / pp.E_oil)) / two_pi
        Qp = (pp.D_p - G1 - pp.C_wp) * w_p - pp.C_pp * P
        Qm = (hp.D_m + hp.C_wm) * w_m + hp.C_pm * P
        return [
            (Te - m.B_e * w_e - i_d * K_p * th1) / m.J_e,
            (K_p * th1 - pp.B_p * w_p - pp.D_p * P) / pp.J_p,
            i_d * w_e - w_p,
            (hp.D_m * P - hp.B_m * w_m - K_m * th2 / (r * eta)) / hp.J_m,
            (K_m * th2 - ld.B_T * w_T - Tl) / ld.J_T,
            w_m / r - w_T,
            (Qp - Qm) / G2,
        ]

    return f


def case1(rate=2560.0, T_end=10.0):
    t = np.arange(0.0, T_end, 1.0 / rate)
    n = np.interp(t, [0, 1, 9, T_end], [280, 280, 1000, 1000])
    f_s = n / 60 * 2  # 4-pole motor: synchronous frequency of the set speed
    return pd.DataFrame({"time_s": t, "f_s_Hz": f_s, "T_l_Nm": 100.0})


def bench_simulation(p, quick, no_pc=False):
    import control as ct
    from scipy.integrate import solve_ivp

    rec = case1(T_end=2.0 if quick else 10.0)
    t = rec["time_s"].to_numpy()
    f, T = rec["f_s_Hz"].to_numpy(), rec["T_l_Nm"].to_numpy()
    rtol = 1e-6
    x0 = ifmdh_tf.steady_state(p, f[0], T[0]).x
    atol = rtol * ifmdh_tf.simulation.fast_path.state_scale(p, x0, f.max())
    sig = InputSignal(t, f, T)
    rhs = hand_written_rhs(p)

    def baseline():
        return solve_ivp(lambda tt, x: rhs(tt, x, *sig(tt)), (t[0], t[-1]), x0, method="LSODA",
                         t_eval=t, rtol=rtol, atol=atol)  # fmt: skip

    ref = ifmdh_tf.simulation.fast_path.run(p, rec, rtol=1e-11).channels()

    def err(ch):
        return max(float(np.max(np.abs(ch["n_T_rpm"] - ref["n_T_rpm"]))), 0.0), float(
            np.max(np.abs(ch["p_MPa"] - ref["p_MPa"]))
        )

    tb, sol = best(baseline, 3)
    base_ch = {"n_T_rpm": sol.y[4] * 30 / math.pi, "p_MPa": sol.y[6] * 1e-6}
    rows = [("hand-written RHS, solve_ivp LSODA (baseline)", tb, err(base_ch), sol.nfev)]
    tp, res = best(lambda: ifmdh_tf.simulation.fast_path.run(p, rec, rtol=rtol, jit=False), 5)
    rows.append(
        ("ifmdh_tf.simulate (generated RHS, odeint)", tp, err(res.channels()), res.stats["nfev"])
    )
    # the same path at a tolerance where its error is at most the baseline's
    e_base = rows[0][2][0]
    for rt in (7e-7, 5e-7, 3e-7, 2e-7, 1e-7):
        tq, resq = best(
            lambda rt=rt: ifmdh_tf.simulation.fast_path.run(p, rec, rtol=rt, jit=False), 5
        )
        if err(resq.channels())[0] <= e_base:
            rows.append((f"ifmdh_tf.simulate at rtol {rt:g} (accuracy >= baseline)", tq,
                         err(resq.channels()), resq.stats["nfev"]))  # fmt: skip
            break
    if ifmdh_tf.numeric.jit.available():
        t0 = time.perf_counter()
        ifmdh_tf.simulation.fast_path.run(p, rec.iloc[:50], rtol=rtol, jit=True)
        compile_s = time.perf_counter() - t0
        tj, resj = best(lambda: ifmdh_tf.simulation.fast_path.run(p, rec, rtol=rtol, jit=True), 5)
        rows.append((f"ifmdh_tf.simulate jit=True (compiled Rodas4; 1st call {compile_s:.1f} s)",
                     tj, err(resj.channels()), resj.stats["nfev"]))  # fmt: skip
        for rt in (3e-6, 1e-5, 1e-4):  # the compiled path at looser tolerances
            tl, resl = best(lambda rt=rt: ifmdh_tf.simulation.fast_path.run(p, rec, rtol=rt,
                                                                            jit=True), 5)  # fmt: skip
            rows.append((f"ifmdh_tf.simulate jit=True at rtol {rt:g}", tl, err(resl.channels()),
                         resl.stats["nfev"]))  # fmt: skip
        rows += alternatives(p, rec, sig, x0, atol, rtol, err)
    diag = ifmdh_tf.block_diagram(p)
    xd, _ = ifmdh_tf.diagram_state(p, f[0], T[0], diagram=diag)
    comp = diag.compiled()
    comp.simulate(t[:10], np.array([f[:10], T[:10]]), xd, rtol=rtol)  # warm the generated blocks
    td, (Xd, Yd) = best(lambda: comp.simulate(t, np.array([f, T]), xd, rtol=rtol), 3)
    rows.append(("Figure-2 diagram, compiled path", td,
                 err({"n_T_rpm": Yd[3] * 30 / math.pi, "p_MPa": Yd[4] * 1e-6}), None))  # fmt: skip
    if not quick and not no_pc:
        atol_d = rtol * np.maximum(np.abs(xd), 1e-3 * (np.max(np.abs(xd)) + 1.0))
        t0 = time.perf_counter()
        pc = ct.input_output_response(diag, t, [f, T], xd, solve_ivp_method="LSODA",
                                      solve_ivp_kwargs={"rtol": rtol, "atol": atol_d})  # fmt: skip
        tpc = time.perf_counter() - t0
        rows.append(("Figure-2 diagram, plain python-control input_output_response", tpc,
                     err({"n_T_rpm": pc.outputs[3] * 30 / math.pi, "p_MPa": pc.outputs[4] * 1e-6}),
                     None))  # fmt: skip
    print(f"\n1. Case-1-like record: {t[-1] + 1 / 2560:.0f} s simulated, {t.size} output samples, "
          f"rtol {rtol:g}")  # fmt: skip
    print(
        f"   {'path':70s} {'time':>9s} {'ratio':>7s} {'max|Δn_T| rpm':>14s} {'max|Δp| MPa':>12s} {'RHS calls':>9s}"
    )
    for name, tt, (e_n, e_p), nf in rows:
        print(
            f"   {name:70s} {tt * 1e3:7.1f}ms {tt / tb:7.3f} {e_n:14.2e} {e_p:12.2e} {nf if nf else '':>9}"
        )
    figs = {"simulate / hand-written RHS": (tp / tb, "x")}
    if ifmdh_tf.numeric.jit.available():
        figs["simulate jit=True / hand-written RHS"] = (tj / tb, "x")
    figs["Figure-2 diagram, compiled path / hand-written RHS"] = (td / tb, "x")
    if not quick and not no_pc:
        figs["Figure-2 diagram, python-control / hand-written RHS"] = (tpc / tb, "x")
    if ifmdh_tf.numeric.jit.available():
        first, cached, other = first_calls()
        print(f"   simulate jit=True, first call in a fresh process (after import): compiling "
              f"the solver kernel and the model {first:.1f} s (once per machine), then in "
              f"another process with the code cached {cached:.2f} s; a new model "
              f"specialisation (two effects) with the kernel cached {other:.2f} s "
              "(target <= 3 s)")  # fmt: skip
    return figs


_FIRST_CALL = (
    "import sys, time, numpy as np, pandas as pd, ifmdh_tf\n"
    "rec = pd.DataFrame({'time_s': np.arange(0.0, 10.0, 1 / 2560), 'f_s_Hz': 20.0,"
    " 'T_l_Nm': 100.0})\n"
    "p = ifmdh_tf.presets.paper()\n"
    "if sys.argv[1] == 'effects':\n"
    "    p = p.with_effect('rotor_heating', gain=0.3, tau=5.0)"
    ".with_effect('turbulent_leakage', k=5e-9)\n"
    "t0 = time.perf_counter()\n"
    "ifmdh_tf.simulation.fast_path.run(p, rec, jit=True)\n"
    "print(time.perf_counter() - t0)\n"
)


def first_calls() -> tuple:
    """The first ``simulate(jit=True)`` after import in a fresh process with an empty cache
    folder (the kernel and the model compiled), then in a second fresh process (the compiled
    code from the cache), then a third with another model specialisation (its functions
    compiled, the kernel from the cache)."""
    import os
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        env = {**os.environ, "IFMDH_TF_CACHE": d}
        out = []
        for case in ("nominal", "nominal", "effects"):
            r = subprocess.run([sys.executable, "-c", _FIRST_CALL, case], capture_output=True,
                               text=True, check=True, env=env)  # fmt: skip
            out.append(float(r.stdout.split()[-1]))
    return out[0], out[1], out[2]


def alternatives(p, rec, sig, x0, atol, rtol, err) -> list:
    """Rows for the other compiled-solver candidate installable here: scikit-sundae (SUNDIALS
    CVODE, BDF, dense) calling the numba-compiled generated right-hand side and Jacobian
    (``ifmdh_tf.numeric.jit.functions``) from Python; skipped when it is not importable."""
    try:
        from sksundae.cvode import CVODE
    except ImportError:
        print("   (scikit-sundae not importable: its row is skipped)")
        return []
    from ifmdh_tf.numeric import codegen, jit

    rhs, jac = jit.functions(codegen.bind(p))
    tab, pv = jit.odeint_args(sig, codegen.bind(p).p)
    t = rec["time_s"].to_numpy()

    def f(tt, y, yp):
        yp[:] = rhs(y, tt, tab, pv)

    def J(tt, y, yp, JJ):
        JJ[:, :] = jac(y, tt, tab, pv)

    def run():
        return CVODE(f, jacfn=J, rtol=rtol, atol=atol, max_num_steps=100000).solve(t, x0)

    run()
    ts, sol = best(run, 3)
    ch = {"n_T_rpm": sol.y[:, 4] * 30 / math.pi, "p_MPa": sol.y[:, 6] * 1e-6}
    return [("scikit-sundae CVODE (BDF), numba RHS/Jacobian called from Python", ts, err(ch),
             int(sol.nfev) if hasattr(sol, "nfev") else None)]  # fmt: skip


def bench_steady(p, quick):
    import control as ct

    n_f, n_T = (200, 50) if quick else (1000, 100)
    f = np.linspace(8.0, 55.0, n_f)[:, None]
    T = np.linspace(0.0, 250.0, n_T)[None, :]
    ifmdh_tf.steady_state(p, f[:3], T)  # warm
    tv, ops = best(lambda: ifmdh_tf.steady_state(p, f, T), 5)
    sys = ifmdh_tf.plant(p)
    rng = np.random.default_rng(0)
    picks = [
        (int(i), int(j))
        for i, j in zip(rng.integers(0, n_f, 100), rng.integers(0, n_T, 100), strict=True)
    ]
    guesses = [
        ifmdh_tf.steady_state(p, float(f[i, 0]), 0.0, check_stability=False).x for i, _ in picks
    ]
    worst = 0.0
    t0 = time.perf_counter()
    found = [ct.find_operating_point(sys, g, [float(f[i, 0]), float(T[0, j])])[0]
             for g, (i, j) in zip(guesses, picks, strict=True)]  # fmt: skip
    t_loop = (time.perf_counter() - t0) / len(picks) * n_f * n_T
    for xeq, (i, j) in zip(found, picks, strict=True):
        worst = max(worst, float(np.max(np.abs(xeq - ops.x[:, i, j]) / np.abs(ops.x[:, i, j]))))
    print(f"\n2. {f.size * T.size:,} operating points")
    print(f"   vectorised steady_state:               {tv * 1e3:8.1f} ms")
    print(
        f"   loop of control.find_operating_point:  {t_loop:8.1f} s (extrapolated from {len(picks)} points)"
    )
    print(f"   ratio {tv / t_loop:.2e}; max relative state difference on those points: {worst:.1e}")
    return {f"steady_state, {f.size * T.size} points": (tv, "s"),
            "steady_state / loop of find_operating_point": (tv / t_loop, "x")}  # fmt: skip


def bench_linearize():
    code = (
        "import time, numpy as np, control as ct, ifmdh_tf\n"
        "p = ifmdh_tf.presets.paper(); w = np.logspace(-1, 3, 500)\n"
        "t0 = time.perf_counter()\n"
        "sys = ifmdh_tf.linearize(p, 27.74, 100.0); r = ct.frequency_response(sys['omega_T', 'T_l'], w)\n"
        "t1 = time.perf_counter()\n"
        "ts = []\n"
        "for k in range(20):\n"
        "    a = time.perf_counter(); s = ifmdh_tf.linearize(p, 27.74, 100.0 + k)\n"
        "    ct.frequency_response(s['omega_T', 'T_l'], w); ts.append(time.perf_counter() - a)\n"
        "print(t1 - t0, min(ts))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    first, warm = map(float, out.stdout.split())
    print("\n3. linearize + Bode (500 frequencies) at 27.74 Hz / 100 N·m")
    print(f"   first call after import (fresh process): {first * 1e3:6.1f} ms   (target <= 50 ms)")
    print(f"   warm:                                    {warm * 1e3:6.1f} ms")
    return {"linearize + Bode, first call after import": (first, "s"),
            "linearize + Bode, warm": (warm, "s")}  # fmt: skip


_CLOSED_LOOP_CASE = (
    "import numpy as np, pandas as pd, ifmdh_tf\n"
    "from ifmdh_tf.closed_loop.controller import Controller\n"
    "q = ifmdh_tf.presets.paper().replace({'inverter.f_min': 5.0, 'inverter.f_max': 45.0,\n"
    "                                      'inverter.ramp': 50.0})\n"
    "ctrl = Controller(K_p=0.003, K_i=0.08, anti_windup='back_calculation', T_t=1.0)\n"
    "t = np.linspace(0.0, 10.0, 1001)\n"
    "n_ref = np.interp(t, [0, 1, 6, 10], [400, 400, 900, 900])\n"
    "T = np.interp(t, [0, 7, 7.01, 10], [100, 100, 150, 150])\n"
    "rec = pd.DataFrame({'time_s': t, 'n_T_ref_rpm': n_ref, 'T_l_Nm': T})\n"
)


def bench_closed_loop(p, quick):
    import control as ct

    from ifmdh_tf.closed_loop import loop

    ns: dict = {}
    exec(_CLOSED_LOOP_CASE, ns)  # the case, also run in a fresh process below
    q, ctrl, t, n_ref, T, rec = (ns[k] for k in ("q", "ctrl", "t", "n_ref", "T", "rec"))
    t_cl, out = best(lambda: ifmdh_tf.simulate(q, rec, controller=ctrl, jit=False), 3)
    # the open-loop record: the same supply frequency, no limits to apply (inside them)
    ol = pd.DataFrame({"time_s": t, "f_s_Hz": out["f_s_Hz"], "T_l_Nm": T})
    t_ol, out_ol = best(lambda: ifmdh_tf.simulate(p, ol, jit=False), 3)
    t_jit = compile_s = None
    if ifmdh_tf.numeric.jit.available():
        t0 = time.perf_counter()
        ifmdh_tf.simulate(q, rec.iloc[:50], controller=ctrl, jit=True)
        compile_s = time.perf_counter() - t0
        t_jit, _out_jit = best(lambda: ifmdh_tf.simulate(q, rec, controller=ctrl, jit=True), 3)
    first_code = (_CLOSED_LOOP_CASE + "import time\nt0 = time.perf_counter()\n"
                  "ifmdh_tf.simulate(q, rec, controller=ctrl, jit=False)\n"
                  "print(time.perf_counter() - t0)\n")  # fmt: skip
    first = float(subprocess.run([sys.executable, "-c", first_code], capture_output=True,
                                 text=True, check=True).stdout.split()[-1])  # fmt: skip
    n_pc = 201 if quick else t.size
    tp = t[:n_pc]
    cl = loop.closed_loop_system(q, ctrl)
    x0 = loop.start_state(q, ctrl, n_ref[0], T[0])
    t0 = time.perf_counter()
    r = ct.input_output_response(cl, tp, np.array([n_ref[:n_pc], T[:n_pc]]), x0,
                                 solve_ivp_kwargs=dict(method="LSODA", rtol=1e-6, atol=1e-6))  # fmt: skip
    t_pc = (time.perf_counter() - t0) * (t.size - 1) / (n_pc - 1)
    # the fast path once more after the baseline (best of both: the machine's load drifts)
    t_cl = min(t_cl, best(lambda: ifmdh_tf.simulate(q, rec, controller=ctrl, jit=False), 3)[0])
    i_T = cl.output_labels.index("omega_T")
    err = np.max(np.abs(r.outputs[i_T] * 30 / math.pi - out["n_T_rpm"][:n_pc])) / np.max(
        np.abs(out["n_T_rpm"][:n_pc])
    )
    how = "extrapolated from the first 2 s" if quick else "full run"
    print(
        f"\n4. closed loop, {t[-1]:.0f} s, {t.size} samples (PI + back-calculation, inverter limits)"
    )
    print(f"   python-control input_output_response ({how}): {t_pc:8.2f} s   (baseline)")
    target = "(target >= 50)" if not quick else "(the target >= 50 is for the full run)"
    print(
        f"   simulate(..., controller=):         {t_cl * 1e3:8.1f} ms   {t_pc / t_cl:5.0f}x faster {target}"
    )
    if t_jit is not None:
        print(
            f"   simulate(..., controller=, jit=True): {t_jit * 1e3:6.1f} ms   {t_pc / t_jit:5.0f}x faster (numba; compile {compile_s:.1f} s once)"
        )
    print(
        f"   open-loop simulate, same record:    {t_ol * 1e3:8.1f} ms   closed/open {t_cl / t_ol:5.2f} (target <= 2)"
    )
    print(f"   first closed-loop simulate after import (fresh process): {first * 1e3:6.1f} ms")
    print(f"   max relative n_T difference fast path vs python-control: {err:.1e}")
    figs = {"closed loop / python-control": (t_cl / t_pc, "x"),
            "closed loop / open loop, same record": (t_cl / t_ol, "x")}  # fmt: skip
    if t_jit is not None:
        figs["closed loop jit=True / python-control"] = (t_jit / t_pc, "x")
    return figs


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--quick", action="store_true", help="shorter cases, no plain python-control run"
    )
    ap.add_argument("--accept", action="store_true",
                    help="record these figures as accepted (benchmarks/accepted.json)")  # fmt: skip
    ap.add_argument("--only-simulation", action="store_true",
                    help="case 1 only, without the plain python-control run; no figures kept")  # fmt: skip
    a = ap.parse_args(argv)
    print(f"ifmdh_tf {ifmdh_tf.__version__} on {platform.processor() or platform.machine()}, "
          f"{platform.python_implementation()} {platform.python_version()}, numba: {ifmdh_tf.numeric.jit.available()}")  # fmt: skip
    p = ifmdh_tf.presets.paper()
    if a.only_simulation:
        bench_simulation(p, a.quick, no_pc=True)
        return
    figures = {**bench_simulation(p, a.quick), **bench_steady(p, a.quick), **bench_linearize(),
               **bench_closed_loop(p, a.quick)}  # fmt: skip
    accepted.report("bench_core.py" + (" --quick" if a.quick else ""), figures, a.accept)


if __name__ == "__main__":
    main()
