"""Sampled closed loop against the continuous one, on the fast path.

Run on demand (not a test):  python benchmarks/bench_sampled.py [--quick]

The closed loop of bench_core.py's fourth case (10 s, set point ramp 400 -> 900 rpm and a
100 -> 150 N·m load step, PI with back-calculation at [inverter] limits, 1 kHz output),
once with the continuous PI and once with the same PI sampled every 1 ms (zero-order hold,
integrated exactly between the samples), same tolerances, on the plain path and with
``jit=True`` (the sampled loop then runs wholly in compiled code, ifmdh_tf.numeric.solver).
Prints each time (best of ``--repeat``; the first call, with any compilation, beside it),
the ratios (the target is at most 2) and each sampled run's error against rtol 1e-10.
``--quick``: 2 s instead of 10 s.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pandas as pd

import ifmdh_tf
import ifmdh_tf.numeric.jit
from ifmdh_tf.closed_loop.controller import Controller


def case(t_end: float) -> pd.DataFrame:
    t = np.linspace(0.0, t_end, int(round(t_end * 1000)) + 1)
    n = np.interp(t, [0.0, 0.2 * t_end, 0.6 * t_end, t_end], [400.0, 400.0, 900.0, 900.0])
    T = np.where(t < 0.7 * t_end, 100.0, 150.0)
    return pd.DataFrame({"time_s": t, "n_T_ref_rpm": n, "T_l_Nm": T})


def best(fn, repeat: int) -> tuple:
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--repeat", type=int, default=2)
    a = ap.parse_args(argv)
    t_end = 2.0 if a.quick else 10.0
    p = ifmdh_tf.presets.paper().replace(
        {"inverter.f_min": 5.0, "inverter.f_max": 45.0, "inverter.ramp": 30.0}
    )
    rec = case(t_end)
    cont = Controller(K_p=0.003, K_i=0.08, anti_windup="back_calculation", T_t=0.2)
    samp = Controller(K_p=0.003, K_i=0.08, anti_windup="back_calculation", T_t=0.2,
                      sample_time=1e-3)  # fmt: skip
    runs = {}
    for jit in (False, True) if ifmdh_tf.numeric.jit.available() else (False,):
        for name, c in (("continuous", cont), ("sampled", samp)):
            t0 = time.perf_counter()
            ifmdh_tf.simulate(p, rec.iloc[:50], controller=c, jit=jit)  # warm (compile) once
            warm = time.perf_counter() - t0
            tt, out = best(lambda c=c, jit=jit: ifmdh_tf.simulate(p, rec, controller=c, jit=jit),
                           a.repeat)  # fmt: skip
            runs[name, jit] = (tt, out, warm, out.attrs["solver"]["method"])
    ref = ifmdh_tf.simulate(p, rec, controller=samp, rtol=1e-10)
    print(f"closed loop, {t_end:g} s record at 1 kHz, rtol 1e-6 (best of {a.repeat})")
    for (name, jit), (tt, out, warm, how) in runs.items():
        err = float(np.max(np.abs(out["n_T_rpm"] - ref["n_T_rpm"]))) if name == "sampled" else None
        acc = f"   max|Δn_T| vs rtol 1e-10: {err:.1e} rpm" if err is not None else ""
        print(f"  {name:10s} jit={jit!s:5s} {tt:8.3f} s  (first call {warm:6.2f} s)  [{how}]{acc}")
    tc, ts_ = runs["continuous", False][0], runs["sampled", False][0]
    print(f"  ratio sampled/continuous, plain path         {ts_ / tc:8.2f}   (target <= 2)")
    if ("sampled", True) in runs:
        tj, tcj = runs["sampled", True][0], runs["continuous", True][0]
        print(f"  ratio sampled (compiled) / continuous, plain {tj / tc:8.2f}   (target <= 2)")
        print(f"  ratio sampled (compiled) / continuous, jit   {tj / tcj:8.2f}")
        print(f"  ratio sampled compiled / sampled plain       {tj / ts_:8.3f}")
    diff = float(np.max(np.abs(runs["continuous", False][1]["n_T_rpm"] - ref["n_T_rpm"])))
    print(f"  largest n_T difference continuous vs sampled {diff:8.3f} rpm")


if __name__ == "__main__":
    main()
