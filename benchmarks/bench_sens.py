"""Benchmark of the forward sensitivities on the compiled solve path (issue 22).

Run on demand (not a test):  python benchmarks/bench_sens.py [--duration 10] [--diagnose]

The record is the diagnosis benchmark's (:mod:`bench_diagnose`): a randomised bench protocol
of 10 s at 1 kHz (``--duration`` shortens it), with the sensitivities to its k = 4
recalibrated parameters (R_r, C_pp, C_pm, B_T) at the fit's tolerance (rtol 1e-6).  Printed,
each the best of ``--repeat`` runs in this process after a first (compiling) call:

* compiled sensitivities / one compiled simulation of the same record (target of the
  issue: <= 1 + 0.5 k = 3);
* compiled sensitivities / the plain path's (LSODA with the generated augmented
  right-hand side called from Python);
* the block solve of the exact augmented Jacobian (one 7 x 7 LU per step,
  :func:`ifmdh_tf.numeric.rosenbrock.solve_sens`) / the same Jacobian as one dense
  7(k+1) square matrix in the generic kernel - the choice the compiled path made;
* with ``--variants N``: the same with N variant columns more (the score test's shape grid).

``--diagnose`` adds the diagnosis of the hidden-turbulent-leakage record of
bench_diagnose.py with ``IFMDH_TF_JIT`` off and on (target <= 0.3 x), each twice: first
(this process generates the code; the compiled path compiles every specialisation, or
loads it from the cache), then warm.
"""

from __future__ import annotations

import argparse
import functools
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

import ifmdh_tf
from ifmdh_tf.diagnosis import synthetic
from ifmdh_tf.fit import sensitivities
from ifmdh_tf.numeric import solver

sys.path.insert(0, str(Path(__file__).resolve().parent))
import accepted  # noqa: E402  (benchmarks/accepted.py, beside this script)
from bench_diagnose import CHANNELS, RECAL  # noqa: E402

RTOL = 1e-6


def best(fn, repeat):
    """(best wall time of ``repeat`` calls [s], the last result)."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def dense(fn):
    """``fn`` run with the augmented Jacobian as one dense matrix (the generic kernel)."""
    mod, run = solver.sens_module, solver.run_sens
    solver.sens_module = functools.partial(mod, dense=True)
    solver.run_sens = functools.partial(run, dense=True)
    try:
        return fn()
    finally:
        solver.sens_module, solver.run_sens = mod, run


def bench_sensitivities(p, rec, keys, variants, repeat) -> dict:
    """The ratios of the compiled sensitivities to ``keys`` (+ ``variants``) on ``rec``."""
    k = len(keys) + len(variants)

    def sens(jit):
        return sensitivities(p, rec, keys, variants=variants, rtol=RTOL, jit=jit)

    sim = ifmdh_tf.simulation.fast_path.run
    t0 = time.perf_counter()
    sim(p, rec, rtol=RTOL, jit=True)
    t_first_sim = time.perf_counter() - t0
    t0 = time.perf_counter()
    s1 = sens(True)
    t_first = time.perf_counter() - t0
    t_sim, res = best(lambda: sim(p, rec, rtol=RTOL, jit=True), repeat)
    t_c, s1 = best(lambda: sens(True), repeat)
    t_p, s0 = best(lambda: sens(False), max(1, repeat // 2))
    dense(lambda: sens(True))
    t_d, sd = best(lambda: dense(lambda: sens(True)), repeat)
    err = max(np.max(np.abs(s1.channel(c)[1] - s0.channel(c)[1])) / np.max(np.abs(s0.channel(c)[1]))
              for c in CHANNELS)  # fmt: skip
    print(
        f"k = {k} ({len(keys)} keys, {len(variants)} variants): first calls: simulation "
        f"{t_first_sim:.1f} s, sensitivities {t_first:.1f} s (compilation or cache load)"
    )
    print(f"  one compiled simulation      {t_sim * 1e3:8.1f} ms  ({res.stats['nsteps']} steps)")
    print(
        f"  compiled sensitivities       {t_c * 1e3:8.1f} ms  ({s1.stats['nsteps']} steps) "
        f"= {t_c / t_sim:.2f} x the simulation (target <= {1 + 0.5 * k:g})"
    )
    print(
        f"  dense augmented Jacobian     {t_d * 1e3:8.1f} ms  ({sd.stats['nsteps']} steps) "
        f"= {t_d / t_c:.2f} x the block solve"
    )
    print(
        f"  plain sensitivities (LSODA)  {t_p * 1e3:8.1f} ms  ({s0.stats['nsteps']} steps) "
        f"= {t_p / t_c:.1f} x the compiled; largest difference {err:.1e} of a column's max"
    )
    return {f"sensitivities k={k} compiled / one compiled simulation": (t_c / t_sim, "x"),
            f"sensitivities k={k} compiled / plain": (t_c / t_p, "x"),
            f"sensitivities k={k} block / dense Jacobian": (t_c / t_d, "x")}  # fmt: skip


def bench_diagnose(p, rec) -> dict:
    """The diagnosis with IFMDH_TF_JIT off and on, each first (code generation; compilation
    or the cache's loading) and then again in this process (warm)."""
    old = os.environ.get("IFMDH_TF_JIT")
    out = {}
    try:
        times = {}
        for label, flag in (("plain, first", "0"), ("jit, first", "1"), ("plain, warm", "0"),
                            ("jit, warm", "1")):  # fmt: skip
            os.environ["IFMDH_TF_JIT"] = flag
            t0 = time.perf_counter()
            rep = ifmdh_tf.diagnose(rec, p, recalibrate=RECAL)
            times[label] = time.perf_counter() - t0
            print(f"diagnose [{label}]: {times[label]:.1f} s; verdict={rep.verdict}, "
                  f"effects={[e['effect'] for e in rep.effects]}, {rep.parameters}")  # fmt: skip
        for when in ("first", "warm"):
            r = times[f"jit, {when}"] / times[f"plain, {when}"]
            print(f"  jit / plain, {when} = {r:.2f} (target <= 0.3)")
            out[f"diagnose jit / plain, {when}"] = (r, "x")
    finally:
        if old is None:
            os.environ.pop("IFMDH_TF_JIT", None)
        else:
            os.environ["IFMDH_TF_JIT"] = old
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--variants", type=int, default=0)
    ap.add_argument("--diagnose", action="store_true")
    ap.add_argument("--accept", action="store_true",
                    help="record these figures as accepted (benchmarks/accepted.json)")  # fmt: skip
    a = ap.parse_args(argv)
    if not ifmdh_tf.numeric.jit.available():
        sys.exit("bench_sens: numba is not installed (pip install 'ifmdh_tf[jit]')")
    p = ifmdh_tf.presets.paper()
    inputs = synthetic.protocol(2024, duration=a.duration, sample_rate=1000.0)
    print(
        f"# bench_sens: {len(inputs)} samples ({a.duration:g} s at 1 kHz), rtol {RTOL:g}; "
        f"python {platform.python_version()}, {platform.machine()}"
    )
    figures = bench_sensitivities(p, inputs, RECAL, (), a.repeat)
    if a.variants:
        probe = p.with_effect("rotor_heating", gain=0.0, tau=1.0)
        grid = np.geomspace(0.5, 8.0, a.variants)
        var = tuple(("effects.rotor_heating.gain", {"effects.rotor_heating.tau": float(v)})
                    for v in grid)  # fmt: skip
        figures |= bench_sensitivities(probe, inputs, RECAL, var, a.repeat)
    if a.diagnose:
        values = synthetic.draw_effect("turbulent_leakage", np.random.default_rng(7), 10.0)
        misset = synthetic.misset(p, {"motor.R_r": 0.05, "pump.C_pp": -0.1,
                                      "hydraulic_motor.C_pm": 0.15, "load.B_T": 0.1})  # fmt: skip
        full = synthetic.protocol(2024, duration=10.0, sample_rate=1000.0)
        rec = synthetic.record(misset.with_effect("turbulent_leakage", **values), full, seed=8,
                               channels=CHANNELS)  # fmt: skip
        print(
            f"# diagnosis record: {len(rec)} samples x {len(CHANNELS)} channels, "
            f"{len(RECAL)} recalibrated, hidden turbulent_leakage {values}"
        )
        figures |= bench_diagnose(p, rec)
    if a.duration == 10.0:
        accepted.report("bench_sens.py", figures, a.accept)


if __name__ == "__main__":
    main()
