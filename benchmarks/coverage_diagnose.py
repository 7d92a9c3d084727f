"""Coverage of the diagnosis' 95 % intervals on synthetic records (run on demand, not a test):

    python benchmarks/coverage_diagnose.py [--n 30] [--duration 3] [--rate 100] [--seed 31000]

Each record hides one catalogue effect with known values (Case 2 inputs, pressure and
shaft torque, the synthetic sensors' white noise; or, with ``--recalibrate``, also a
hydraulic-motor leakage C_pm 15 % off that is declared).  Printed: how many records named
the effect, and of those, how often each true value lies in its reported ``interval``
(the target for a 95 % interval over 30 records: about 90-98 %), the median ratio of
the error to the reported standard error, and the median time per record.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import ifmdh_tf
from ifmdh_tf import synthetic
from ifmdh_tf.paper import cases

TRUE_T_C = 3.0
C_PM = "hydraulic_motor.C_pm"


def one(seed: int, duration: float, rate: float, recalibrate: bool):
    p = ifmdh_tf.presets.paper()
    truth = p.with_effect("coulomb_friction_pump", T_c=TRUE_T_C)
    c_pm = p.hydraulic_motor.C_pm * 1.15
    if recalibrate:
        truth = truth.replace({C_PM: c_pm})
    rec = synthetic.record(truth, cases.case2_inputs(duration=duration, sample_rate=rate),
                           channels=["p_MPa", "T_sh_Nm", "n_m_rpm"], seed=seed)  # fmt: skip
    t0 = time.perf_counter()
    rep = ifmdh_tf.diagnose(rec, p, recalibrate=(C_PM,) if recalibrate else (), progress=False)
    took = time.perf_counter() - t0
    out = []
    for e in rep.effects:
        if e["effect"] == "coulomb_friction_pump":
            lo, hi = e["interval"]["T_c"]
            out.append(("T_c", lo <= TRUE_T_C <= hi,
                        abs(e["parameters"]["T_c"] - TRUE_T_C) / e["stderr"]["T_c"]))  # fmt: skip
    if recalibrate and C_PM in rep.recalibrated:
        lo, hi = rep.recalibrated_interval[C_PM]
        z = abs(rep.recalibrated[C_PM] - c_pm) / rep.recalibrated_stderr[C_PM]
        out.append((C_PM, lo <= c_pm <= hi, z))
    return rep.effect == "coulomb_friction_pump", out, took


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=30)
    ap.add_argument("--duration", type=float, default=3.0)
    ap.add_argument("--rate", type=float, default=100.0)
    ap.add_argument("--seed", type=int, default=31000)
    ap.add_argument("--recalibrate", action="store_true")
    a = ap.parse_args(argv)
    named, hits, zs, times = 0, {}, {}, []
    for i in range(a.n):
        ok, rows, took = one(a.seed + i, a.duration, a.rate, a.recalibrate)
        named += ok
        times.append(took)
        for key, inside, z in rows:
            hits.setdefault(key, []).append(inside)
            zs.setdefault(key, []).append(z)
        print(f"record {i}: named={ok} " + " ".join(f"{k}:{'in' if v else 'OUT'}(z={z:.2f})"
                                                    for k, v, z in rows), flush=True)  # fmt: skip
    print(f"{a.n} records ({a.duration:g} s at {a.rate:g} Hz), effect named in {named}")
    for key, h in hits.items():
        print(f"{key}: 95 % interval covers the truth in {sum(h)}/{len(h)} = "
              f"{100 * np.mean(h):.0f} %; median |error|/stderr {statistics.median(zs[key]):.2f} "
              "(0.67 expected)")  # fmt: skip
    print(f"median time per record {statistics.median(times):.1f} s")


if __name__ == "__main__":
    main()
