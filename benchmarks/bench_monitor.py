"""Benchmark: ``ifmdh_tf.monitor`` on 2 local workers against sequential diagnoses.

A sequence of ``--records`` synthetic bench records (default 24 of 10 s at 500 Hz, the
five default channels, a randomised protocol per record) of a pump whose leakage grows by
2 % a record, monitored with 2 recalibrated keys (``pump.C_pp``, ``hydraulic_motor.C_pm``).
The baseline, in the same process, is ``--records`` calls of ``ifmdh_tf.diagnose`` one
after the other (the first one warms the process up: its code generation is in the
baseline, as it is in each worker).  Then the same sequence on a Dask cluster
(``distributed.LocalCluster``, 2 worker processes of 1 thread) must give the very same
table as the local processes.  Target (issue 21): local monitor <= 0.6 x the sequential
diagnoses.

``--nulls K`` instead measures the false-alarm rate: K null sequences (nominal truth, new
noise and protocol each) monitored with the same keys; a sequence is clean when it reports
no change and no significant trend (issue 21: >= 95 % clean).

Run:  python benchmarks/bench_monitor.py [--records N] [--duration S] [--rate HZ]
      python benchmarks/bench_monitor.py --nulls K [--records N] [--duration S] [--rate HZ]
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import pandas as pd

import ifmdh_tf
from ifmdh_tf import synthetic

KEYS = ("pump.C_pp", "hydraulic_motor.C_pm")
C_PP = 3.392e-12


def records(n, duration, rate, *, drift=0.02, seed=0):
    p = ifmdh_tf.presets.paper()
    out = []
    for d in range(n):
        truth = p.replace({"pump.C_pp": C_PP * (1 + drift * d)})
        inp = synthetic.protocol(1000 * seed + d, duration=duration, sample_rate=rate)
        out.append(synthetic.record(truth, inp, seed=1000 * seed + d))
    return p, out


def speed(a):
    p, recs = records(a.records, a.duration, a.rate)
    t0 = time.perf_counter()
    for r in recs:
        ifmdh_tf.diagnose(r, p, recalibrate=KEYS)
    t_seq = time.perf_counter() - t0
    t0 = time.perf_counter()
    local = ifmdh_tf.monitor(recs, p, recalibrate=KEYS, workers=2)
    t_loc = time.perf_counter() - t0
    print(f"sequential diagnose x{a.records}: {t_seq:8.1f} s")
    print(f"monitor, 2 local processes:  {t_loc:8.1f} s   ratio {t_loc / t_seq:.2f} "
          "(target <= 0.6)")  # fmt: skip
    print(repr(local), flush=True)
    if not a.dask:
        return
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cl:
        t0 = time.perf_counter()
        dask = ifmdh_tf.monitor(recs, p, recalibrate=KEYS, scheduler=cl.scheduler_address)
        t_dask = time.perf_counter() - t0
    same = local.table.equals(dask.table) and local.to_dict() == dask.to_dict()
    print(f"monitor, Dask (2 processes): {t_dask:8.1f} s   ratio {t_dask / t_seq:.2f}")
    print(f"Dask table identical to the local one: {same}")
    if not same:
        pd.set_option("display.width", 200)
        print(local.table.compare(dask.table))


def nulls(a):
    clean = 0
    for k in range(a.nulls):
        p, recs = records(a.records, a.duration, a.rate, drift=0.0, seed=k + 1)
        res = ifmdh_tf.monitor(recs, p, recalibrate=KEYS, workers=2)
        ok = not res.changes and not any(t["significant"] for t in res.trends.values())
        clean += ok
        print(f"null sequence {k}: {'clean' if ok else 'FALSE ALARM'} {res.changes} "
              f"{[k for k, t in res.trends.items() if t['significant']]}", flush=True)  # fmt: skip
    print(f"clean null sequences: {clean}/{a.nulls} = {clean / a.nulls:.0%} (target >= 95 %)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--records", type=int, default=24)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--rate", type=float, default=500.0)
    ap.add_argument("--nulls", type=int, default=0)
    ap.add_argument("--no-dask", dest="dask", action="store_false", help="skip the Dask run")
    a = ap.parse_args()
    print(f"# bench_monitor: {a.records} records of {a.duration:g} s at {a.rate:g} Hz, "
          f"recalibrated {', '.join(KEYS)}; python {platform.python_version()}, "
          f"{os.cpu_count()} cores, load {os.getloadavg()[0]:.1f}")  # fmt: skip
    nulls(a) if a.nulls else speed(a)


if __name__ == "__main__":
    main()
