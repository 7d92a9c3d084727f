"""Sampled closed loop against the continuous one, on the fast path.

Run on demand (not a test):  python benchmarks/bench_sampled.py [--quick]

The closed loop of bench_core.py's fourth case (10 s, set point ramp 400 -> 900 rpm and a
100 -> 150 N·m load step, PI with back-calculation at [inverter] limits, 1 kHz output),
once with the continuous PI and once with the same PI sampled every 1 ms (zero-order hold,
integrated exactly between the samples), same tolerances.  Prints each time (best of
``--repeat``), their ratio (the target is at most 2) and the largest speed difference.
``--quick``: 2 s instead of 10 s.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import pandas as pd

import ifmdh_tf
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
    ifmdh_tf.simulate(p, rec.iloc[:50], controller=cont)  # warm the generated code
    ifmdh_tf.simulate(p, rec.iloc[:50], controller=samp)
    tc, oc = best(lambda: ifmdh_tf.simulate(p, rec, controller=cont), a.repeat)
    ts, os_ = best(lambda: ifmdh_tf.simulate(p, rec, controller=samp), a.repeat)
    diff = float(np.max(np.abs(oc["n_T_rpm"] - os_["n_T_rpm"])))
    print(f"closed loop, {t_end:g} s record at 1 kHz, LSODA rtol 1e-6")
    print(f"  continuous PI            {tc:8.3f} s")
    print(f"  sampled PI (T_s = 1 ms)  {ts:8.3f} s")
    print(f"  ratio sampled/continuous {ts / tc:8.2f}   (target <= 2)")
    print(f"  largest n_T difference   {diff:8.3f} rpm")


if __name__ == "__main__":
    main()
