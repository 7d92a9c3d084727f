"""Benchmark of the discrepancy workflow: a 20 s record at 1 kHz, every catalogue effect ranked.

Run on demand (not a test):  python benchmarks/bench_diagnose.py [--repeat 1] [--effect NAME]

The record is a randomised bench protocol (:func:`ifmdh_tf.synthetic.protocol`) of 20 s
sampled at 1 kHz on the five default bench channels (100 000 residuals), with one effect
hidden (default ``turbulent_leakage``) and Table-3-like sensor noise.  The target of the
issue is <= 60 s for the whole diagnosis (score test of all nine catalogue effects, full
refits of the top candidates, the final re-simulation).  Printed: the wall time of each
stage, the total and its ratio to the target, and - as a machine-load baseline measured in
the same process - the time of one plain simulation of the same record, so the figure can
be read as "so many simulations' worth".

A second line repeats the diagnosis on a null record (nothing hidden), where the workflow
stops after the score test.
"""

from __future__ import annotations

import argparse
import platform
import time

import ifmdh_tf
from ifmdh_tf import synthetic

TARGET_S = 60.0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--effect", default="turbulent_leakage")
    a = ap.parse_args(argv)
    p = ifmdh_tf.presets.paper()
    inputs = synthetic.protocol(2024, duration=20.0, rate=1000.0)
    values = synthetic.draw_effect(a.effect, __import__("numpy").random.default_rng(7), 20.0)
    truth = p.with_effect(a.effect, **values)
    rec = synthetic.record(truth, inputs, seed=8)
    null = synthetic.record(p, inputs, seed=9)
    print(f"# bench_diagnose: {len(rec)} samples x {len(synthetic.DEFAULT_CHANNELS)} channels "
          f"(20 s at 1 kHz), hidden {a.effect} {values}; python {platform.python_version()}, "
          f"{platform.machine()}")  # fmt: skip
    t0 = time.perf_counter()
    ifmdh_tf.simulate(p, inputs)  # warm-up (code generation for the nominal model)
    t_sim = min(_timed(lambda: ifmdh_tf.simulate(p, inputs))[0] for _ in range(3))
    print(
        f"baseline: one nominal simulation of the record {t_sim:.3f} s "
        f"(first-call code generation {time.perf_counter() - t0 - 3 * t_sim:.2f} s)"
    )
    for k in range(a.repeat):
        el, rep = _timed(lambda: ifmdh_tf.diagnose(rec, p))
        stages = ", ".join(f"{s} {v:.2f}" for s, v in rep.timing.items() if s != "total")
        label = "first call (includes code generation)" if k == 0 else "warm"
        print(f"diagnose [{label}]: {el:.1f} s = {el / TARGET_S:.2f} x target {TARGET_S:.0f} s; "
              f"{el / t_sim:.0f} simulations' worth; stages [s]: {stages}")  # fmt: skip
        print(f"  -> significant={rep.significant}, effect={rep.effect}, "
              f"explained={rep.explained}, parameters={rep.parameters}, "
              f"{sum(r['refitted'] for r in rep.ranking)} of {len(rep.ranking)} candidates "
              "refitted")  # fmt: skip
    el, rep = _timed(lambda: ifmdh_tf.diagnose(null, p))
    print(f"diagnose [null record]: {el:.1f} s = {el / TARGET_S:.2f} x target; "
          f"significant={rep.significant}")  # fmt: skip


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


if __name__ == "__main__":
    main()
