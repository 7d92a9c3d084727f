"""Benchmark of the discrepancy workflow: 10 s at 1 kHz, 7 channels, 4 recalibrated parameters.

Run on demand (not a test):  python benchmarks/bench_diagnose.py [--repeat 1] [--effect NAME]

The record is a randomised bench protocol (:func:`ifmdh_tf.synthetic.protocol`) of 10 s
sampled at 1 kHz on seven channels (70 000 residuals), with the four declared parameters
R_r, C_pp, C_pm and B_T mis-set by a few per cent and declared with ``recalibrate``, one
effect hidden (default ``turbulent_leakage``) and Table-3-like sensor noise.  The target of
issue 9 is <= 60 s for the whole diagnosis (all catalogue candidates ranked, refits,
validation).  Printed: the wall time of each
stage, the total and its ratio to the target, and - as a machine-load baseline measured in
the same process - the time of one plain simulation of the same record, so the figure can
be read as "so many simulations' worth".

A second line repeats the diagnosis on a null record (nothing hidden), where the workflow
stops after the score test.
"""

from __future__ import annotations

import argparse
import platform
import sys
import time
from pathlib import Path

import ifmdh_tf
from ifmdh_tf.diagnosis import synthetic

sys.path.insert(0, str(Path(__file__).resolve().parent))
import accepted  # noqa: E402  (benchmarks/accepted.py, beside this script)

TARGET_S = 60.0
CHANNELS = ("n_e_rpm", "n_p_rpm", "n_m_rpm", "n_T_rpm", "p_MPa", "q_p_Lmin", "T_sh_Nm")
RECAL = ("motor.R_r", "pump.C_pp", "hydraulic_motor.C_pm", "load.B_T")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--effect", default="turbulent_leakage")
    ap.add_argument("--accept", action="store_true",
                    help="record these figures as accepted (benchmarks/accepted.json)")  # fmt: skip
    a = ap.parse_args(argv)
    p = ifmdh_tf.presets.paper()
    inputs = synthetic.protocol(2024, duration=10.0, sample_rate=1000.0)
    values = synthetic.draw_effect(a.effect, __import__("numpy").random.default_rng(7), 10.0)
    misset = synthetic.misset(p, {"motor.R_r": 0.05, "pump.C_pp": -0.1,
                                  "hydraulic_motor.C_pm": 0.15, "load.B_T": 0.1})  # fmt: skip
    truth = misset.with_effect(a.effect, **values)
    rec = synthetic.record(truth, inputs, seed=8, channels=CHANNELS)
    null = synthetic.record(misset, inputs, seed=9, channels=CHANNELS)
    print(f"# bench_diagnose: {len(rec)} samples x {len(CHANNELS)} channels "
          f"(10 s at 1 kHz), {len(RECAL)} recalibrated, hidden {a.effect} {values}; "
          f"python {platform.python_version()}, {platform.machine()}")  # fmt: skip
    t0 = time.perf_counter()
    ifmdh_tf.simulate(p, inputs)  # warm-up (code generation for the nominal model)
    t_sim = min(_timed(lambda: ifmdh_tf.simulate(p, inputs))[0] for _ in range(3))
    print(
        f"baseline: one nominal simulation of the record {t_sim:.3f} s "
        f"(first-call code generation {time.perf_counter() - t0 - 3 * t_sim:.2f} s)"
    )
    figures = {}
    for k in range(a.repeat):
        el, rep = _timed(lambda: ifmdh_tf.diagnose(rec, p, recalibrate=RECAL))
        label = "first call (includes code generation)" if k == 0 else "warm"
        figures[f"diagnose {a.effect}, {label} / one simulation"] = (el / t_sim, "x")
        print(f"diagnose [{label}]: {el:.1f} s = {el / TARGET_S:.2f} x target {TARGET_S:.0f} s; "
              f"{el / t_sim:.0f} simulations' worth")  # fmt: skip
        print(f"  -> verdict={rep.verdict}, effects={[e['effect'] for e in rep.effects]}, "
              f"explained={rep.explained}, parameters={rep.parameters}, "
              f"{sum(r['refitted'] for r in rep.ranking)} of {len(rep.ranking)} candidates "
              "refitted")  # fmt: skip
    el, rep = _timed(lambda: ifmdh_tf.diagnose(null, p, recalibrate=RECAL))
    print(f"diagnose [mis-set parameters only]: {el:.1f} s = {el / TARGET_S:.2f} x target; "
          f"verdict={rep.verdict}")  # fmt: skip
    figures["diagnose, mis-set parameters only / one simulation"] = (el / t_sim, "x")
    accepted.report("bench_diagnose.py" + ("" if a.effect == "turbulent_leakage" else
                                           f" --effect {a.effect}"), figures, a.accept)  # fmt: skip


def _timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


if __name__ == "__main__":
    main()
