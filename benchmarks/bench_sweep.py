"""Benchmark: a 3-axis sweep of 100 000 points on the embedded (vectorised) path.

Grid: f_s (50 values) x T_l (50 values) x reducer.ratio (40 values), computing the
steady outputs and the secant, local and paper speed stiffness (issue 5 target:
<= 1 s on the project machine).  The baseline, measured in the same process, is a
plain Python loop of scalar ``steady_state`` calls plus the two extra scalar calls
per point that a naive stiffness needs (no-load point and a finite-difference
neighbour), timed on a small random subset and extrapolated to 100 000 points.

Run:  python benchmarks/bench_sweep.py [--repeat N] [--write]
Prints the sweep time, the extrapolated baseline and their ratio.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import ifmdh_tf
from ifmdh_tf.sweeps.sweep import parse_config, run_sweep

sys.path.insert(0, str(Path(__file__).resolve().parent))
import accepted  # noqa: E402  (benchmarks/accepted.py, beside this script)

CONFIG = {
    "params": "paper",
    "compute": ["steady", "stiffness.secant", "stiffness.local", "stiffness.paper"],
    "chunk_size": 2500,
    "grid": {
        "f_s": {"start": 15.0, "stop": 50.0, "num": 50},
        "T_l": {"start": 0.0, "stop": 200.0, "num": 50},
        "reducer.ratio": {"start": 1.0, "stop": 4.0, "num": 40},
    },
    "fixed": {"reducer.efficiency": 0.96},
}


def baseline(cfg, n_sample=60, seed=1):
    """Seconds per point of a scalar loop (steady + no-load + neighbour for a slope)."""
    rng = np.random.default_rng(seed)
    f = rng.choice(cfg.grid["f_s"], n_sample)
    T = rng.choice(cfg.grid["T_l"], n_sample)
    r = rng.choice(cfg.grid["reducer.ratio"], n_sample)
    base = cfg.params
    t0 = time.perf_counter()
    for fk, Tk, rk in zip(f, T, r, strict=True):
        p = base.replace({"reducer.ratio": float(rk)})
        ifmdh_tf.steady_state(p, float(fk), float(Tk))
        ifmdh_tf.steady_state(p, float(fk), 0.0)
        ifmdh_tf.steady_state(p, float(fk), float(Tk) + 1e-3)
    return (time.perf_counter() - t0) / n_sample


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--write", action="store_true", help="also time writing the netCDF file")
    ap.add_argument("--accept", action="store_true",
                    help="record these figures as accepted (benchmarks/accepted.json)")  # fmt: skip
    a = ap.parse_args()
    cfg = parse_config(CONFIG)
    assert cfg.size == 100_000, cfg.size
    small = parse_config({**CONFIG, "grid": {"f_s": [20.0, 30.0], "T_l": [0.0, 50.0],
                                              "reducer.ratio": [1.0, 2.0]}})  # fmt: skip
    with tempfile.TemporaryDirectory() as d:  # warm-up: code generation, caches, imports
        run_sweep(small, os.path.join(d, "warm.nc"), progress=False)
    times = []
    for _ in range(a.repeat):
        t0 = time.perf_counter()
        ds = run_sweep(cfg, progress=False)
        times.append(time.perf_counter() - t0)
    best = min(times)
    t0 = time.perf_counter()  # the steady states alone: one vectorised call per ratio
    F, T = np.meshgrid(cfg.grid["f_s"], cfg.grid["T_l"], indexing="ij")
    for r in cfg.grid["reducer.ratio"]:
        ifmdh_tf.steady_state(cfg.params.replace({"reducer.ratio": float(r)}), F, T)
    t_steady = time.perf_counter() - t0
    per_point = baseline(cfg)
    base_total = per_point * cfg.size
    n_bad = int(ds.attrs["failed_points"])
    print(f"sweep 100000 points (f_s 50 x T_l 50 x reducer.ratio 40; steady + K_s secant, "
          f"local, paper), embedded: best {best:.3f} s of {a.repeat} "
          f"({', '.join(f'{t:.3f}' for t in times)}); {n_bad} points without a steady state")  # fmt: skip
    print(f"steady states alone (40 vectorised steady_state calls): {t_steady:.3f} s; the "
          f"stiffness adds x{best / t_steady:.2f}")  # fmt: skip
    print(f"baseline scalar loop: {per_point * 1e3:.2f} ms/point -> {base_total:.1f} s "
          f"extrapolated; speed-up x{base_total / best:.0f}")  # fmt: skip
    print(f"target <= 1 s: {'met' if best <= 1.0 else 'NOT met'} (ratio to target "
          f"{best / 1.0:.2f})")  # fmt: skip
    figures = {"sweep, 100000 points": (best, "s"),
               "sweep / scalar-loop baseline (extrapolated)": (best / base_total, "x"),
               "steady states alone (40 vectorised calls)": (t_steady, "s")}  # fmt: skip
    if a.write:
        with tempfile.TemporaryDirectory() as d:
            out = os.path.join(d, "bench.nc")
            t0 = time.perf_counter()
            run_sweep(cfg, out, progress=False)
            tw = time.perf_counter() - t0
            size = os.path.getsize(out) / 1e6
        print(f"with partial files and the netCDF file: {tw:.3f} s ({size:.1f} MB)")
        figures["sweep with the netCDF file"] = (tw, "s")
    accepted.report("bench_sweep.py", figures, a.accept)


if __name__ == "__main__":
    main()
