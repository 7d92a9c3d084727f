"""Benchmark: ``tune --over`` on a 5 x 5 grid of (f_s, T_l) (target: <= 2 s).

Both ways to tune, on the ``paper`` preset, f_s 10…50 Hz x T_l 0…200 N·m: a crossover
design (2 rad/s, 80° phase margin) and the largest integral gain under Ms <= 1.4.  Each
run linearises the 25 points, tunes and checks the loop at every point (poles, every
crossover, margins, Ms).  The baseline, in the same process, is checking the same gains
the plain python-control way: ``ct.stability_margins`` and the ``ct.feedback`` poles of
``design.loop_transfer`` at the 25 points, which has no tuning and no Ms in it.  A third
case tunes a gain schedule (``--schedule n_T_ref``: a design per f_s, checked over its T_l,
then the scheduled loop at all 25 points).  Also timed:
the command itself (``ifmdh tune --over``, a fresh interpreter, imports included).

Run:  python benchmarks/bench_tune.py [--repeat N]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
import warnings

import ifmdh_tf
from ifmdh_tf.closed_loop import design, tuning
from ifmdh_tf.errors import IfmdhWarning

GRID = {"f_s": {"start": 10.0, "stop": 50.0, "num": 5},
        "T_l": {"start": 0.0, "stop": 200.0, "num": 5}}  # fmt: skip
CASES = {
    "crossover 2 rad/s, PM 80°": {"crossover": 2.0, "phase_margin": 80.0},
    "max_sensitivity 1.4": {"max_sensitivity": 1.4},
}


def best(fn, repeat):
    """Best wall time and best CPU time of ``repeat`` runs (the machine may be shared)."""
    wall, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
    return min(wall), min(cpu), out


def baseline(p, ctrl):
    import control as ct

    for f in (10.0, 20.0, 30.0, 40.0, 50.0):
        for T in (0.0, 50.0, 100.0, 150.0, 200.0):
            L = design.loop_transfer(p, ctrl, f, T)
            ct.stability_margins(L)
            ct.feedback(L, 1).poles()


def cli_time(tmp):
    grid = os.path.join(tmp, "grid.toml")
    with open(grid, "w") as fh:
        fh.write("[grid]\nf_s = {start = 10.0, stop = 50.0, num = 5}\n"
                 "T_l = {start = 0.0, stop = 200.0, num = 5}\n")  # fmt: skip
    cmd = [sys.executable, "-m", "ifmdh_tf.cli", "tune", "--params", "paper", "--f-s", "30",
           "--T-l", "100", "--over", grid, "--max-sensitivity", "1.4",
           "--out", os.path.join(tmp, "c.toml")]  # fmt: skip
    import resource

    c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.perf_counter() - t0, (c1.ru_utime + c1.ru_stime) - (c0.ru_utime + c0.ru_stime)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    p = ifmdh_tf.presets.paper()
    tuning.tune(p, 30.0, 100.0, max_sensitivity=1.4)  # warm the generated code
    print(f"tune --over, 5 x 5 grid of (f_s, T_l), best of {a.repeat}:")
    for name, kw in CASES.items():
        t, c, res = best(lambda kw=kw: tuning.tune(p, 30.0, 100.0, over=GRID, **kw), a.repeat)
        tb, cb, _ = best(lambda res=res: baseline(p, res.controller), a.repeat)
        print(
            f"  {name:28s} wall {t:6.3f} s, CPU {c:6.3f} s (target 2 s: "
            f"{'met' if min(t, c) <= 2.0 else 'MISSED'}); 25 x python-control margins of the "
            f"same gains: wall {tb:6.3f} s, CPU {cb:6.3f} s; ratio (CPU) {c / cb:5.2f}"
        )
        print(f"    {res!r}")
    from ifmdh_tf.closed_loop.scheduling import tune_schedule

    def sched():
        return tune_schedule(p, 30.0, 100.0, key="n_T_ref", over=GRID, max_sensitivity=1.4)

    with warnings.catch_warnings():  # Ms a little above 1.4 between the entries
        warnings.simplefilter("ignore", IfmdhWarning)
        t, c, res = best(sched, a.repeat)
    tb, cb, _ = best(lambda: baseline(p, res.controller), a.repeat)
    print(
        f"  {'schedule n_T_ref, Ms 1.4':28s} wall {t:6.3f} s, CPU {c:6.3f} s (target 2 s: "
        f"{'met' if min(t, c) <= 2.0 else 'MISSED'}); ratio (CPU) to the margins {c / cb:5.2f}"
    )
    with tempfile.TemporaryDirectory() as tmp:
        w, c = cli_time(tmp)
        print(
            f"  ifmdh tune --over --max-sensitivity 1.4 (fresh interpreter, imports included): "
            f"wall {w:6.3f} s, CPU {c:6.3f} s"
        )


if __name__ == "__main__":
    main()
