"""Accuracy of ``ifmdh_tf.diagnose`` on bench-like records (issue 9's conditions).

Run on demand (not a test):

    python benchmarks/accuracy_diagnose_bench.py [--n 4] [--duration 6] [--rate 100]
                                                 [--seed 20000] [--out results.csv]

Conditions, ``--n`` fresh records each (seeds from ``--seed``, never used in development):

``misset``     R_r off by 3-8 % (either sign), C_pm and B_T by up to 20 %; the three keys
               declared with ``recalibrate`` -> right verdict ``parameters``
``misset+eff`` the same plus one hidden catalogue effect -> ``effects`` with that effect
``pair``       two hidden effects -> ``effects`` with both
``coloured``   nothing hidden, white + AR(1) noise (70 % of the variance, τ 5-30 ms,
               100-1000 Hz) -> ``consistent``
``null``       nothing hidden, white noise -> ``consistent``
``sensor``     a pressure-sensor offset (0.3-0.6 MPa) or a flow-sensor gain error (3-5 %):
               out of the catalogue here -> ``unexplained``, located at ``sensor:CHANNEL``
``load``       an unmeasured extra load torque 4-8 N·m at 0.3-0.6 Hz -> ``unexplained``,
               located at ``load`` or ``hydraulic_motor``, proposed: a sine at that
               frequency (within 0.02 Hz) and amplitude (within 15 %)
``drag``       an unmodelled quadratic load drag -c·ω_T·abs(ω_T), c = 2-6e-4 N·m·s²/rad²
               (the user term ``extra_term``) -> ``unexplained``, located at ``load`` or
               ``hydraulic_motor``, proposed: ω·abs(ω) alone, within 30 %

Printed per condition: right (verdict, effect set, main parameters within 30 %),
confidently wrong (``explained: true`` with a wrong set), false alarms (null conditions
not ``consistent``), located (first ``location`` right), proposed (the proposed term right,
for ``load`` and ``drag``), the held-out nrmse with the proposed term over that without
(median over the channels), median time.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import pandas as pd

PAIRS = [
    ("coulomb_friction_pump", "sensor_delay"),
    ("coulomb_friction_motor", "leakage_drift"),
    ("turbulent_leakage", "rotor_heating"),
    ("displacement_loss", "coulomb_friction_pump"),
]
SINGLE = [
    "coulomb_friction_pump",
    "coulomb_friction_motor",
    "turbulent_leakage",
    "leakage_drift",
    "displacement_loss",
    "line_pressure_drop",
    "sensor_delay",
]
RECAL = ["motor.R_r", "hydraulic_motor.C_pm", "load.B_T"]


def _misset(rng):
    return {
        "motor.R_r": float(rng.choice([-1, 1]) * rng.uniform(0.03, 0.08)),
        "hydraulic_motor.C_pm": float(rng.uniform(-0.2, 0.2)),
        "load.B_T": float(rng.uniform(-0.2, 0.2)),
    }


def case(kind, i, seed, duration, rate):
    """One record: (record, diagnose kwargs, expectation)."""
    from ifmdh_tf import presets, synthetic

    rng = np.random.default_rng(seed)
    p = presets.paper()
    r = rate if kind != "coloured" else float(rng.choice([100.0, 400.0, 1000.0]))
    inp = synthetic.protocol(int(rng.integers(1 << 30)), duration=duration, sample_rate=r)
    kw, exp = {}, {"verdict": "consistent", "effects": {}, "location": None}
    truth, true_inp, post = p, None, None
    if kind in ("misset", "misset+eff"):
        truth = synthetic.misset(p, _misset(rng))
        kw["recalibrate"] = RECAL
        exp["verdict"] = "parameters"
    if kind == "misset+eff":
        e = SINGLE[i % len(SINGLE)]
        exp["effects"] = {e: synthetic.draw_effect(e, rng, duration)}
    if kind == "pair":
        exp["effects"] = {e: synthetic.draw_effect(e, rng, duration) for e in PAIRS[i % 4]}
    if exp["effects"]:
        truth = synthetic.hidden_many(exp["effects"], truth)
        exp["verdict"] = "effects"
    if kind == "sensor":
        ch = "p_MPa" if i % 2 == 0 else "q_p_Lmin"
        v = rng.uniform(0.3, 0.6) if ch == "p_MPa" else rng.uniform(0.03, 0.05)
        post = (ch, v)
        exp.update(verdict="unexplained", location={f"sensor:{ch}"})
    if kind == "load":
        true_inp = inp.copy()
        a, f = rng.uniform(4, 8), rng.uniform(0.3, 0.6)
        true_inp["T_l_Nm"] = true_inp["T_l_Nm"] + a * np.sin(2 * np.pi * f * inp["time_s"])
        exp.update(verdict="unexplained", location={"load", "hydraulic_motor"},
                   term={"c_sin": -a, "frequency": f})  # fmt: skip
    if kind == "drag":
        c = -rng.uniform(2e-4, 6e-4)
        truth = truth.with_effect("extra_term", equation="load", c_omega_abs=c)
        exp.update(verdict="unexplained", location={"load", "hydraulic_motor"},
                   term={"c_omega_abs": c})  # fmt: skip
    rec = synthetic.record(truth, inp, seed=int(rng.integers(1 << 30)), true_inputs=true_inp,
                           noise_tau=float(rng.uniform(0.005, 0.03)) if kind == "coloured"
                           else None, noise_share=0.7)  # fmt: skip
    if post is not None:
        ch, v = post
        rec[ch] = rec[ch] + v if ch == "p_MPa" else rec[ch] * (1 + v)
    return rec, kw, exp


def judge(rep, exp) -> dict:
    from ifmdh_tf.effects import CATALOGUE

    found = {e["effect"]: e["parameters"] for e in rep.effects}
    same = set(found) == set(exp["effects"])
    close = same and all(
        abs(found[e][CATALOGUE[e].main] / v[CATALOGUE[e].main] - 1) <= 0.3
        for e, v in exp["effects"].items()
    )
    right = rep.verdict == exp["verdict"] and close
    if exp["location"] is not None:  # out of the catalogue: the verdict and the location count
        right = (rep.verdict == exp["verdict"] and bool(rep.location)
                 and rep.location[0]["equation"] in exp["location"])  # fmt: skip
    return {"verdict": rep.verdict, "found": ",".join(found), "right": right,
            **_judge_proposal(rep, exp),
            "confidently_wrong": bool(rep.explained and (not same or rep.verdict != exp["verdict"])),
            "false_alarm": exp["verdict"] == "consistent" and rep.verdict != "consistent",
            "located": None if exp["location"] is None else
            bool(rep.location and rep.location[0]["equation"] in exp["location"])}  # fmt: skip


def _judge_proposal(rep, exp) -> dict:
    """Is the proposed term the hidden one (load-side coefficients mapped to the motor side
    through the reducer when it is located there)?  And the held-out nrmse ratio."""
    if "term" not in exp:
        return {"proposed": None, "holdout_ratio": None}
    prop = rep.proposal
    if prop is None:
        return {"proposed": False, "holdout_ratio": None, "term_true": str(exp["term"])}
    par = prop["parameters"]
    p = rep.params_nominal
    r, eta = p.reducer.ratio, p.reducer.efficiency
    motor = par["equation"] == "hydraulic_motor"
    want = exp["term"]
    if "c_sin" in want:
        amp = float(np.hypot(par.get("c_sin", 0.0), par.get("c_cos", 0.0)))
        ok = (
            set(par) <= {"equation", "c_sin", "c_cos", "frequency"}
            and abs(par.get("frequency", 0.0) - want["frequency"]) <= 0.02
            and abs(amp / (abs(want["c_sin"]) / (r * eta if motor else 1.0)) - 1) <= 0.15
        )
    else:
        c = want["c_omega_abs"] / (r**3 * eta if motor else 1.0)
        ok = set(par) == {"equation", "c_omega_abs"} and abs(par["c_omega_abs"] / c - 1) <= 0.3
    v = prop["validation"]
    ratio = statistics.median(v["nrmse_after"][c] / v["nrmse_before"][c] for c in rep.channels)
    return {
        "proposed": bool(ok),
        "holdout_ratio": ratio,
        "term_true": str(exp["term"]),
        "term_found": f"{par['equation']}: {prop['formula']}",
    }


def main(argv=None):
    import ifmdh_tf

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=4)
    ap.add_argument("--duration", type=float, default=6.0)
    ap.add_argument("--rate", type=float, default=100.0)
    ap.add_argument("--seed", type=int, default=20000)
    ap.add_argument("--conditions", default="misset,misset+eff,pair,coloured,null,sensor,load,drag")
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    rows = []
    for c_i, kind in enumerate(a.conditions.split(",")):
        for i in range(a.n):
            rec, kw, exp = case(kind, i, a.seed + 1000 * c_i + i, a.duration, a.rate)
            t0 = time.perf_counter()
            rep = ifmdh_tf.diagnose(rec, ifmdh_tf.presets.paper(), **kw)
            row = {"condition": kind, "i": i, "time_s": time.perf_counter() - t0,
                   "expected": exp["verdict"], **judge(rep, exp)}  # fmt: skip
            rows.append(row)
            print(row, flush=True)
    df = pd.DataFrame(rows)
    if a.out:
        df.to_csv(a.out, index=False)
    print(f"\n# {a.n} records per condition, {a.duration:g} s at {a.rate:g} Hz")
    for kind, g in df.groupby("condition", sort=False):
        loc = g["located"].dropna()
        print(f"{kind:11s} right {g['right'].mean():5.0%}  confidently wrong "
              f"{g['confidently_wrong'].mean():4.0%}  false alarms "
              f"{g['false_alarm'].mean() if g['expected'].eq('consistent').any() else float('nan'):4.0%}"
              f"  located {loc.mean() if len(loc) else float('nan'):4.0%}"
              + (f"  proposed {g['proposed'].dropna().mean():4.0%}  held-out ratio "
                 f"{g['holdout_ratio'].dropna().median():.2f}"
                 if g["proposed"].notna().any() else "")
              + f"  median {statistics.median(g['time_s']):.0f} s")  # fmt: skip
    print(
        f"overall right {df['right'].mean():.0%}, confidently wrong "
        f"{df['confidently_wrong'].mean():.0%}"
    )


if __name__ == "__main__":
    main()
