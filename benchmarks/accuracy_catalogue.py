"""Naming accuracy and false-alarm rate of ``ifmdh_tf.diagnose`` over the effect catalogue.

Run on demand (not a test):

    python benchmarks/accuracy_catalogue.py [--trials 8] [--nulls 40] [--duration 10]
                                           [--rate 250] [--noise 1.0] [--seed 5000]
                                           [--workers 1] [--inputs protocol|paper]
                                           [--out results.csv]

For every catalogue effect, ``--trials`` records are generated, each with

* a randomised bench protocol (:func:`ifmdh_tf.synthetic.protocol`) from its own seed, or
  with ``--inputs paper`` the paper's Case 1 (speed ramp) and Case 2 (load ramp) in turn,
* the effect's size drawn log-uniformly from :data:`ifmdh_tf.synthetic.EFFECT_RANGES`,
* Table-3-like white sensor noise (:data:`ifmdh_tf.synthetic.NOISE` times ``--noise``) on
  the default bench channels,

plus ``--nulls`` records with nothing hidden.  The seeds start at ``--seed`` (default
5000); the workflow's thresholds were chosen on seeds below 1000 and the unit tests use
seeds 1000-1999, so these records were never seen during development.  The workflow is
given only the record and the nominal parameters.

Printed: per effect the correct-naming rate, the rate at which the main parameter is
within 20 % of the truth, the ``explained`` rate, and the median nrmse-after / noise
floor; overall the correct-naming rate over the catalogue (bar: >= 90 %) and the
false-alarm rate on the null records (``significant: true``; bar: <= 5 %).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pandas as pd


def one(job):
    import ifmdh_tf
    from ifmdh_tf.diagnosis import synthetic
    from ifmdh_tf.paper import cases
    from ifmdh_tf.physics.effects import CATALOGUE

    effect, idx, seed, duration, rate, noise, kind = job
    rng = np.random.default_rng(seed)
    p = ifmdh_tf.presets.paper()
    pseed = int(rng.integers(1 << 30))
    if kind == "paper":  # the paper's Cases 1 and 2 in turn, levels jittered by the seed
        if idx % 2 == 0:
            inp = cases.case1_inputs(duration, sample_rate=rate, T_l=float(rng.uniform(60, 140)))
        else:
            inp = cases.case2_inputs(duration, sample_rate=rate, f_s=float(rng.uniform(20, 32)))
    else:
        inp = synthetic.protocol(pseed, duration=duration, sample_rate=rate)
    if effect is None:
        truth, true_pars = p, {}
    else:
        true_pars = synthetic.draw_effect(effect, rng, duration)
        truth = p.with_effect(effect, **true_pars)
    rec = synthetic.record(truth, inp, noise=noise, seed=int(rng.integers(1 << 30)))
    t0 = time.perf_counter()
    rep = ifmdh_tf.diagnose(rec, p)
    el = time.perf_counter() - t0
    sig_true = {c: synthetic.NOISE[c] * noise for c in rep.channels}
    floor = {c: sig_true[c] * math.sqrt(len(rec)) / np.linalg.norm(rec[c] - rec[c].mean())
             for c in rep.channels}  # fmt: skip
    ratio = max(rep.nrmse_after[c] / floor[c] for c in rep.channels)
    row = {"effect": effect or "none", "trial": idx, "seed": seed, "named": rep.effect,
           "significant": rep.significant, "explained": rep.explained,
           "ratio_after_floor": ratio, "time_s": el}  # fmt: skip
    if effect is not None:
        main = CATALOGUE[effect].main
        row["true_main"] = true_pars[main]
        got = rep.parameters.get(main) if rep.effect == effect else None
        row["fitted_main"] = got
        row["main_within_20pct"] = bool(got is not None and abs(got / true_pars[main] - 1) <= 0.2)
        row["correct"] = rep.effect == effect
        row["second"] = rep.ranking[1]["effect"] if len(rep.ranking) > 1 else None
    return row


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=8)
    ap.add_argument("--nulls", type=int, default=40)
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--rate", type=float, default=250.0)
    ap.add_argument("--noise", type=float, default=1.0)
    ap.add_argument("--seed", type=int, default=5000)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument(
        "--inputs",
        choices=["protocol", "paper"],
        default="protocol",
        help="randomised bench protocol, or the paper's Case 1/Case 2 ramps",
    )
    ap.add_argument("--out", default=None, help="write the per-record results as CSV")
    a = ap.parse_args(argv)

    from ifmdh_tf.physics.effects import CANDIDATES

    jobs = []
    s = a.seed
    for e in CANDIDATES:
        for i in range(a.trials):
            jobs.append((e, i, s, a.duration, a.rate, a.noise, a.inputs))
            s += 1
    for i in range(a.nulls):
        jobs.append((None, i, s, a.duration, a.rate, a.noise, a.inputs))
        s += 1
    t0 = time.perf_counter()
    rows = []
    if a.workers > 1:
        with ProcessPoolExecutor(a.workers) as ex:
            for r in ex.map(one, jobs):
                rows.append(r)
                print(f"  {r['effect']:24s} #{r['trial']:<3d} -> {r['named']!s:24s} "
                      f"expl={r['explained']!s:5s} {r['time_s']:.1f}s", file=sys.stderr)  # fmt: skip
    else:
        for j in jobs:
            r = one(j)
            rows.append(r)
            print(f"  {r['effect']:24s} #{r['trial']:<3d} -> {r['named']!s:24s} "
                  f"expl={r['explained']!s:5s} {r['time_s']:.1f}s", file=sys.stderr)  # fmt: skip
    wall = time.perf_counter() - t0
    df = pd.DataFrame(rows)
    if a.out:
        df.to_csv(a.out, index=False)
    eff = df[df.effect != "none"].copy()
    if len(eff):
        eff["correct"] = eff["correct"].astype(bool)
        eff["main_within_20pct"] = eff["main_within_20pct"].astype(bool)
    null = df[df.effect == "none"]
    print(f"# diagnose accuracy: {len(eff)} hidden-effect records ({a.trials} per effect), "
          f"{len(null)} null records; {a.inputs} inputs, {a.duration:g} s at {a.rate:g} Hz, "
          f"noise x{a.noise:g}, seeds from {a.seed}")  # fmt: skip
    print(f"{'effect':24s} {'named':>7s} {'main±20%':>9s} {'explained':>9s} {'after/floor':>11s}  "
          "most common wrong name")  # fmt: skip
    for e, g in eff.groupby("effect", sort=False):
        wrong = g[~g.correct]["named"].astype(str).value_counts()
        w = f"{wrong.index[0]} ({wrong.iloc[0]})" if len(wrong) else ""
        print(f"{e:24s} {g.correct.mean():7.0%} {g.main_within_20pct.mean():9.0%} "
              f"{g.explained.mean():9.0%} {g.ratio_after_floor.median():11.2f}  {w}")  # fmt: skip
    if len(eff):
        print(f"correct naming over the catalogue: {eff.correct.mean():.1%} "
              f"({int(eff.correct.sum())}/{len(eff)})  (bar: >= 90 %)")  # fmt: skip
        print(f"main parameter within 20 %:        {eff.main_within_20pct.mean():.1%}")
    if len(null):
        fa = null.significant.mean()
        print(f"false alarms on null records:      {fa:.1%} ({int(null.significant.sum())}/"
              f"{len(null)})  (bar: <= 5 %)")  # fmt: skip
    print(f"median time per diagnosis: {df.time_s.median():.1f} s; wall {wall:.0f} s")
    return df


if __name__ == "__main__":
    main()
