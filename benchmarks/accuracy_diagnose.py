"""Accuracy of ``ifmdh_tf.diagnose`` on bench-like records (issue 9's conditions).

Run on demand (not a test):

    python benchmarks/accuracy_diagnose.py [--n 4] [--duration 6] [--rate 100]
                                                 [--seed 20000] [--out results.csv]
                                                 [--conditions misset,null,...]

With ``--out`` every finished record is written at once, and a re-run with the same file
skips the records already there (resume after an interruption).

Conditions, ``--n`` fresh records each (seeds from ``--seed``, never used in development):

``misset``          R_r off by 3-8 % (either sign), C_pm and B_T by up to 20 %; the three
                    keys declared with ``recalibrate`` -> right verdict ``parameters``
``misset+eff``      the same plus one hidden catalogue effect -> ``effects`` with that effect
``pair``            two hidden effects -> ``effects`` with both
``coloured``        nothing hidden, white + AR(1) noise (70 % of the variance, τ 5-30 ms,
                    100, 400, 1000 or 2000 Hz) -> ``consistent``
``null``            nothing hidden, white noise -> ``consistent``
``sensor``          a pressure-sensor offset (0.3-0.6 MPa) or a flow-sensor gain error
                    (3-5 %), catalogue effects -> ``effects`` with that fault on its channel
``sensor_drift``    the flow sensor reads a slow zero-mean error 1-2 L/min (one sine over
                    the record; neither offset nor gain, out of the catalogue)
                    -> ``unexplained``, located at ``sensor:q_p_Lmin``
``load``            an unmeasured extra load torque 4-8 N·m at 0.3-0.6 Hz -> ``unexplained``,
                    located at ``load`` or ``hydraulic_motor``, proposed: a sine at that
                    frequency (within 0.02 Hz) and amplitude (within 15 %)
``drag``            an unmodelled quadratic load drag -c·ω_T·abs(ω_T), c = 2-6e-4 N·m·s²/rad²
                    (the user term ``extra_term``) -> ``unexplained``, located at ``load`` or
                    ``hydraulic_motor``, proposed: ω·abs(ω) alone, within 30 %
``misset+coloured`` mis-set and declared as in ``misset``, coloured noise -> ``parameters``
``misset+sensor``   mis-set and declared, plus a sensor fault as in ``sensor`` -> ``effects``
``misset+load``     mis-set and declared, plus the unmeasured load -> ``unexplained``, located
``ripple_load``     a load-torque ripple 3-8 N·m at 5-9 Hz (a truth-only ``extra_term`` sine on
                    the load equation), 500 Hz-2 kHz -> ``unexplained`` with a line at it
``ripple_pump``     a pump-flow ripple 1-3e-5 m³/s at the pump shaft frequency 1× or 2× (constant
                    speed, a truth-only ``extra_term`` on the line), 500 Hz-2 kHz -> ``unexplained``
                    with a line named after that shaft harmonic
``coloured+eff``    one hidden catalogue effect, white + AR(1) noise -> ``effects``
``two_pole``        nothing hidden, noise with two correlation times (3-10 ms and 20-60 ms, 70 %
                    of the variance), 500 Hz-2 kHz -> ``consistent``
``quantised``       nothing hidden, every reading quantised to 2σ of its noise -> ``consistent``
``three_channel``   one hidden catalogue effect, only n_m_rpm, p_MPa, T_sh_Nm measured -> ``effects``
``misset+delay``    a sensor delay of 10-20 ms on the mis-set, declared parameters -> ``effects``
                    with ``sensor_delay`` alone

Combined conditions (what the bench's records mix and the ones above keep apart; each token
means what it does above, ``eff`` one hidden catalogue effect, ``delay`` a 10-20 ms sensor
delay, ``misset`` the mis-set declared parameters, ``three`` only n_m_rpm, p_MPa and T_sh_Nm
measured; every record at ``--rate``): ``two_pole+eff``, ``coloured+delay``,
``two_pole+delay``, ``misset+coloured+eff``, ``misset+two_pole+delay``, ``three+coloured+eff``,
``three+delay``, ``three+misset``, ``three+two_pole``, ``delay+eff``, ``quantised+eff``,
``two_pole+sensor``, ``three+coloured+misset+eff``; ``two_time`` is noise with two
correlation times as the *sum* of two AR(1) processes (3-10 ms and 20-60 ms, equal variance;
70 % of the variance, the rest white), where ``two_pole`` cascades two first-order filters:
``two_time``, ``two_time+eff``, ``two_time+delay``, ``misset+two_time``,
``three+two_time+eff``, ``three+two_time+delay``; ``two`` measures only n_m_rpm and p_MPa:
``two+eff``, ``two+delay``, ``two+coloured+eff``, ``two+misset``, ``two+two_time``; and delays
and few sensors beside coloured noise: ``two+coloured+delay``, ``three+two_pole+eff``,
``two+misset+delay``, ``three+coloured+delay``, ``two_pole+misset+delay+eff``,
``two+two_pole+eff``, ``quantised+delay``, ``three+quantised+misset``.

Confidently wrong: ``explained: true`` beside an unmodelled gap of SNR >= 3: the truth's and the
diagnosed model's outputs differ by at least 3 noise σ (summed in quadrature over the record and
the channels), and the truth's structure is not in the diagnosed model (a hidden effect missing,
or a disturbance out of the catalogue); a gap between a right structure and the truth is the
estimation error of its fitted parameters, of SNR about the square root of their number.

Printed per condition: right (verdict, effect set, main parameters within 30 %; out of the
catalogue: verdict and first ``location``), confidently wrong (``explained: true`` with a
wrong set), false alarms (null conditions not ``consistent``), located (first ``location``
right), proposed (the proposed term right, for ``load`` and ``drag``), the held-out nrmse
with the proposed term over that without (median over the channels), median time, and for
mis-set records the recalibrated values: *ok* when every
recalibrated parameter has at least 70 % of its mis-setting removed (judged against a
mis-setting of at least 5 %; not judged for ``unexplained`` records, which claim no
values), with the median and largest relative error left.
"""

from __future__ import annotations

import argparse
import os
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
RATES = [100.0, 400.0, 1000.0, 2000.0]
CONDITIONS = ["misset", "misset+eff", "pair", "coloured", "null", "sensor", "sensor_drift",
              "load", "misset+coloured", "misset+sensor", "misset+load", "drag", "ripple_load",
              "ripple_pump", "coloured+eff", "two_pole", "quantised", "three_channel",
              "misset+delay"]  # fmt: skip
COMBINED = ["two_pole+eff", "coloured+delay", "two_pole+delay", "misset+coloured+eff",
            "misset+two_pole+delay", "three+coloured+eff", "three+delay", "three+misset",
            "three+two_pole", "delay+eff", "quantised+eff", "two_pole+sensor",
            "three+coloured+misset+eff", "two_time", "two_time+eff", "two_time+delay",
            "misset+two_time", "three+two_time+eff", "three+two_time+delay", "two+eff",
            "two+delay", "two+coloured+eff", "two+misset", "two+two_time",
            # what hidden bench records combine: delays and few sensors beside coloured noise
            "two+coloured+delay", "three+two_pole+eff", "two+misset+delay",
            "three+coloured+delay", "two_pole+misset+delay+eff", "two+two_pole+eff",
            "quantised+delay", "three+quantised+misset"]  # fmt: skip
CONDITIONS += COMBINED
# the effects drawn beside a delay (a delay is its own effect; two delays cannot be told apart)
WITH_DELAY = [e for e in SINGLE if e != "sensor_delay"]
FAST = [500.0, 1000.0, 2000.0]
THREE = ["n_m_rpm", "p_MPa", "T_sh_Nm"]
TWO = ["n_m_rpm", "p_MPa"]


def _misset(rng):
    return {
        "motor.R_r": float(rng.choice([-1, 1]) * rng.uniform(0.03, 0.08)),
        "hydraulic_motor.C_pm": float(rng.uniform(-0.2, 0.2)),
        "load.B_T": float(rng.uniform(-0.2, 0.2)),
    }


def _sensor_fault(i, rng):
    """A catalogue sensor fault: a pressure offset or a flow gain error."""
    if i % 2 == 0:
        return "sensor_offset", {"channel": "p_MPa", "offset": float(rng.uniform(0.3, 0.6))}
    return "sensor_gain", {"channel": "q_p_Lmin", "gain": float(rng.uniform(0.03, 0.05))}


def case(kind, i, seed, duration, rate):
    """One record: (record, diagnose kwargs, expectation)."""
    if kind in COMBINED:
        return combined_case(kind, i, seed, duration, rate)
    from ifmdh_tf.diagnosis import synthetic
    from ifmdh_tf.parameters import presets

    rng = np.random.default_rng(seed)
    p = presets.paper()
    coloured = kind in ("coloured", "misset+coloured", "coloured+eff")
    r = float(rng.choice(RATES)) if coloured else rate
    if kind.startswith("ripple") or kind == "two_pole":
        r = float(rng.choice(FAST))
    inp = synthetic.protocol(int(rng.integers(1 << 30)), duration=duration, sample_rate=r)
    if kind == "ripple_pump":  # constant speed: the shaft frequency is one line
        inp = synthetic.step_inputs(duration, sample_rate=r, f_s=float(rng.uniform(20, 30)),
                                    T_l=80.0, steps=[(duration / 2, None, 130.0)])  # fmt: skip
    kw = {}
    exp = {"verdict": "consistent", "effects": {}, "location": None, "recal": {}, "rate": r}
    truth, true_inp = p, None
    if kind.startswith("misset"):
        changes = _misset(rng)
        truth = synthetic.misset(p, changes)
        kw["recalibrate"] = RECAL
        exp["verdict"] = "parameters"
        flat = truth.to_dict()
        exp["recal"] = {k: (float(flat[k]), abs(v)) for k, v in changes.items()}
    if kind in ("misset+eff", "coloured+eff", "three_channel"):
        e = SINGLE[i % len(SINGLE)]
        exp["effects"] = {e: synthetic.draw_effect(e, rng, duration)}
    if kind == "pair":
        exp["effects"] = {e: synthetic.draw_effect(e, rng, duration) for e in PAIRS[i % 4]}
    if kind == "misset+delay":
        exp["effects"] = {"sensor_delay": {"delay": float(rng.uniform(0.010, 0.020))}}
    if kind in ("sensor", "misset+sensor"):
        e, v = _sensor_fault(i, rng)
        exp["effects"] = {f"{e}.{v['channel']}": v}
    for key, v in exp["effects"].items():
        name = key.split(".")[0]
        truth = truth.with_effect(name, **v)
        exp["verdict"] = "effects"
    if kind in ("load", "misset+load"):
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
    truth = _ripple(kind, truth, p, inp, rng, exp)
    chans = THREE if kind == "three_channel" else synthetic.DEFAULT_CHANNELS
    rec = synthetic.record(truth, inp, seed=int(rng.integers(1 << 30)), true_inputs=true_inp,
                           noise_tau=float(rng.uniform(0.005, 0.03)) if coloured else None,
                           noise_share=0.7, channels=chans,
                           noise=None if kind in ("two_pole", "quantised") else 1.0)  # fmt: skip
    _bench_noise(kind, rec, chans, rng)
    exp["truth"], exp["true_inputs"] = truth, true_inp if true_inp is not None else inp
    if kind == "sensor_drift":
        t = rec["time_s"].to_numpy()
        rec["q_p_Lmin"] += rng.uniform(1.0, 2.0) * np.sin(2 * np.pi * (t - t[0]) / duration)
        exp.update(verdict="unexplained", location={"sensor:q_p_Lmin"})
    return rec, kw, exp


def combined_case(kind, i, seed, duration, rate):
    """A record mixing the tokens of ``kind`` (see the module docstring)."""
    from ifmdh_tf.diagnosis import synthetic
    from ifmdh_tf.parameters import presets

    tokens = set(kind.split("+"))
    rng = np.random.default_rng(seed)
    p = presets.paper()
    inp = synthetic.protocol(int(rng.integers(1 << 30)), duration=duration, sample_rate=rate)
    kw: dict = {}
    exp = {"verdict": "consistent", "effects": {}, "location": None, "recal": {}, "rate": rate}
    truth = p
    if "misset" in tokens:
        changes = _misset(rng)
        truth = synthetic.misset(p, changes)
        kw["recalibrate"] = RECAL
        exp["verdict"] = "parameters"
        flat = truth.to_dict()
        exp["recal"] = {k: (float(flat[k]), abs(v)) for k, v in changes.items()}
    if "eff" in tokens:
        pool = WITH_DELAY if "delay" in tokens else SINGLE
        e = pool[(i + COMBINED.index(kind)) % len(pool)]
        exp["effects"][e] = synthetic.draw_effect(e, rng, duration)
    if "delay" in tokens:
        exp["effects"]["sensor_delay"] = {"delay": float(rng.uniform(0.010, 0.020))}
    if "sensor" in tokens:
        e, v = _sensor_fault(i, rng)
        exp["effects"][f"{e}.{v['channel']}"] = v
    for key, v in exp["effects"].items():
        truth = truth.with_effect(key.split(".")[0], **v)
        exp["verdict"] = "effects"
    chans = THREE if "three" in tokens else TWO if "two" in tokens else synthetic.DEFAULT_CHANNELS
    coloured = "coloured" in tokens
    shaped = tokens & {"two_pole", "two_time", "quantised"}
    rec = synthetic.record(truth, inp, seed=int(rng.integers(1 << 30)),
                           noise_tau=float(rng.uniform(0.005, 0.03)) if coloured else None,
                           noise_share=0.7, channels=chans,
                           noise=None if shaped else 1.0)  # fmt: skip
    for token in shaped:
        _bench_noise(token, rec, chans, rng)
    exp["truth"], exp["true_inputs"] = truth, inp
    return rec, kw, exp


def _ripple(kind, truth, p, inp, rng, exp):
    """The periodic disturbances: truth-only ``extra_term`` sines."""
    if kind == "ripple_load":
        f, a = float(rng.uniform(5, 9)), float(rng.uniform(3, 8))
        exp.update(verdict="unexplained", line=(f, None))
        return truth.with_effect("extra_term", equation="load", c_sin=a, frequency=f)
    if kind == "ripple_pump":
        import ifmdh_tf

        h = int(rng.choice([1, 2]))
        f = h * float(np.mean(ifmdh_tf.simulate(p, inp)["n_p_rpm"])) / 60.0
        exp.update(verdict="unexplained", line=(f, f"pump shaft {h}×"))
        return truth.with_effect("extra_term", equation="line",
                                 c_sin=float(rng.uniform(1e-5, 3e-5)), frequency=f)  # fmt: skip
    return truth


def _bench_noise(kind, rec, chans, rng):
    """Two-pole noise or quantised readings, added to a noise-free record in place."""
    from scipy.signal import lfilter

    from ifmdh_tf.diagnosis import synthetic

    dt = float(np.mean(np.diff(rec["time_s"])))
    n = len(rec)
    for c in chans:
        s = synthetic.NOISE[c]
        if kind == "two_pole":
            x = rng.normal(0, 1, n + 20000)
            for tau in (rng.uniform(0.003, 0.01), rng.uniform(0.02, 0.06)):
                x = lfilter([1.0], [1.0, -np.exp(-dt / tau)], x)
            x = x[20000:] / np.std(x[20000:])
            rec[c] += s * (np.sqrt(0.7) * x + np.sqrt(0.3) * rng.normal(0, 1, n))
        elif kind == "two_time":  # the sum of two AR(1) processes of equal variance
            x = np.zeros(n)
            for tau in (rng.uniform(0.003, 0.01), rng.uniform(0.02, 0.06)):
                y = lfilter([1.0], [1.0, -np.exp(-dt / tau)], rng.normal(0, 1, n + 20000))
                x += y[20000:] / np.std(y[20000:]) / np.sqrt(2.0)
            x /= np.std(x)
            rec[c] += s * (np.sqrt(0.7) * x + np.sqrt(0.3) * rng.normal(0, 1, n))
        elif kind == "quantised":
            q = 2.0 * s
            rec[c] = np.round((rec[c] + rng.normal(0, s, n)) / q) * q


def gap_snr(rep, exp) -> float:
    """The unmodelled gap in noise units: truth minus diagnosed model, σ-weighted, summed in
    quadrature over the record and the channels."""
    import ifmdh_tf
    from ifmdh_tf.diagnosis import synthetic

    y = ifmdh_tf.simulate(exp["truth"], exp["true_inputs"])
    tot = 0.0
    for c in rep.channels:
        d = y[c].to_numpy() - rep.augmented[c].to_numpy()
        tot += float(np.sum((d / synthetic.NOISE[c]) ** 2))
    return float(np.sqrt(tot))


def _modelled(rep, exp) -> bool:
    """Is the truth's structure in the diagnosed model (every hidden effect found, nothing out
    of the catalogue)?  Then its gap is the fitted parameters' estimation error (of SNR about
    the square root of their number), not an unmodelled one."""
    found = {_key(e) for e in rep.effects}
    return exp["location"] is None and "line" not in exp and set(exp["effects"]) <= found


def _key(e: dict) -> str:
    ch = e["parameters"].get("channel")
    return e["effect"] if ch is None else f"{e['effect']}.{ch}"


def _recal_error(rep, exp) -> tuple[float, bool]:
    """Largest relative recalibration error, and whether each removed >= 70 % of its error."""
    worst, ok = 0.0, True
    for k, (true, size) in exp["recal"].items():
        got = rep.recalibrated.get(k)
        if got is None:
            return float("inf"), False
        err = abs(float(got) / true - 1.0)
        worst = max(worst, err)
        ok = ok and err <= 0.3 * max(size, 0.05)
    return worst, ok


def judge(rep, exp) -> dict:
    from ifmdh_tf.physics.effects import CATALOGUE

    found = {_key(e): e["parameters"] for e in rep.effects}
    same = set(found) == set(exp["effects"])
    main = {k: CATALOGUE[k.split(".")[0]].main for k in exp["effects"]}
    close = same and all(abs(found[k][main[k]] / v[main[k]] - 1) <= 0.3
                         for k, v in exp["effects"].items())  # fmt: skip
    recal_err, recal_ok = _recal_error(rep, exp)
    right = rep.verdict == exp["verdict"] and close
    if exp["location"] is not None:  # out of the catalogue: the verdict and the location count
        right = (rep.verdict == exp["verdict"] and bool(rep.location)
                 and rep.location[0]["equation"] in exp["location"])  # fmt: skip
    line_ok = None
    if "line" in exp:  # a ripple: the verdict, and a line at it (named, for the pump's)
        f, name = exp["line"]
        line_ok = any(
            abs(d["f_Hz"] - f) <= max(0.02 * f, 2.0 / rep.data["time_s"].iloc[-1])
            and (name is None or name in (d["near"] or ""))
            for d in rep.lines
        )
        right = rep.verdict == exp["verdict"] and line_ok
    snr = gap_snr(rep, exp)
    # the recalibrated values, judged separately (not claimed for an unexplained record)
    recal = None if not exp["recal"] or exp["verdict"] == "unexplained" else recal_ok
    return {"verdict": rep.verdict, "found": ",".join(found), "right": right,
            **_judge_proposal(rep, exp),
            "confidently_wrong": bool(rep.explained and snr >= 3.0 and not _modelled(rep, exp)),
            "gap_snr": snr,
            "explained_wrong_set": bool(rep.explained and (not same
                                                           or rep.verdict != exp["verdict"])),
            "line_ok": line_ok,
            "false_alarm": exp["verdict"] == "consistent" and rep.verdict != "consistent",
            "located": None if exp["location"] is None else
            bool(rep.location and rep.location[0]["equation"] in exp["location"]),
            "recal_err": recal_err if exp["recal"] else None, "recal_ok": recal,
            "rate": exp["rate"]}  # fmt: skip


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
    ap.add_argument("--conditions", default=",".join(CONDITIONS))
    ap.add_argument("--out", default=None)
    a = ap.parse_args(argv)
    rows = []
    done = set()
    if a.out and os.path.exists(a.out):  # resume: a long run never loses finished records
        prev = pd.read_csv(a.out, keep_default_na=False, na_values=[""])
        rows = prev.to_dict("records")
        done = {(r["condition"], int(r["i"])) for r in rows}
    for kind in a.conditions.split(","):
        if kind not in CONDITIONS:
            raise SystemExit(f"unknown condition {kind!r}; known: {', '.join(CONDITIONS)}")
        c_i = CONDITIONS.index(kind)  # a record's seed does not depend on the list given
        for i in range(a.n):
            if (kind, i) in done:
                continue
            rec, kw, exp = case(kind, i, a.seed + 1000 * c_i + i, a.duration, a.rate)
            t0 = time.perf_counter()
            rep = ifmdh_tf.diagnose(rec, ifmdh_tf.presets.paper(), **kw)
            row = {"condition": kind, "i": i, "time_s": time.perf_counter() - t0,
                   "expected": exp["verdict"], **judge(rep, exp)}  # fmt: skip
            rows.append(row)
            print(row, flush=True)
            if a.out:
                pd.DataFrame(rows).to_csv(a.out, index=False)
    df = pd.DataFrame(rows)
    print(f"\n# {a.n} records per condition, {a.duration:g} s at {a.rate:g} Hz")
    for kind, g in df.groupby("condition", sort=False):
        loc = g["located"].dropna()
        rerr = g["recal_err"].dropna()
        rok = g["recal_ok"].dropna().astype(bool) if "recal_ok" in g else rerr.iloc[:0]
        worst = (f"  recalibrated ok {rok.sum()}/{len(rok)}, error median {rerr.median():.1%}"
                 f" max {rerr.max():.1%}" if len(rerr) else "")  # fmt: skip
        print(f"{kind:15s} right {g['right'].mean():5.0%}  confidently wrong "
              f"{g['confidently_wrong'].mean():4.0%}  false alarms "
              f"{g['false_alarm'].mean() if g['expected'].eq('consistent').any() else float('nan'):4.0%}"
              f"  located {loc.mean() if len(loc) else float('nan'):4.0%}"
              + (f"  proposed {g['proposed'].dropna().mean():4.0%}  held-out ratio "
                 f"{g['holdout_ratio'].dropna().median():.2f}"
                 if "proposed" in g and g["proposed"].notna().any() else "")
              + f"  median {statistics.median(g['time_s']):.0f} s{worst}")  # fmt: skip
    print(
        f"overall right {df['right'].mean():.0%}, confidently wrong "
        f"{df['confidently_wrong'].mean():.0%}"
    )


if __name__ == "__main__":
    main()
