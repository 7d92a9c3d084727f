"""Peak memory and wall time of ``ifmdh diagnose`` on the record class that once crashed.

Run on demand (not a test):  python benchmarks/mem_diagnose.py [--duration 10] [--rate 1000]

The record: a speed ramp 10 -> 33 Hz over ``duration`` seconds at a constant 120 N·m load,
sampled at ``rate``, seven channels, the four declared parameters R_r, C_pp, C_pm and B_T
mis-set by a few per cent and declared with ``--recalibrate``, and a speed-squared drag on the
load (an ``extra_term`` 0.002·ω_T·|ω_T| N·m, in no catalogue, so the workflow ends in the
location and proposal stages, where the full-SVD covariance once asked for 29.6 GiB).
The command runs in a child process under ``/usr/bin/time -v``; printed: its exit code,
wall time and maximum resident set size against the 500 MB target.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

import ifmdh_tf
from ifmdh_tf.diagnosis import synthetic
from ifmdh_tf.simulation import data

TARGET_MB = 500.0
CHANNELS = ("n_e_rpm", "n_p_rpm", "n_m_rpm", "n_T_rpm", "p_MPa", "q_p_Lmin", "T_sh_Nm")
RECAL = ("motor.R_r", "pump.C_pp", "hydraulic_motor.C_pm", "load.B_T")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--rate", type=float, default=1000.0)
    a = ap.parse_args(argv)
    p = ifmdh_tf.presets.paper()
    t = np.arange(0.0, a.duration + 0.5 / a.rate, 1.0 / a.rate)
    inputs = synthetic.custom_inputs(t, np.interp(t, [0, a.duration], [10.0, 33.0]), 120.0)
    misset = synthetic.misset(p, {"motor.R_r": 0.05, "pump.C_pp": -0.1,
                                  "hydraulic_motor.C_pm": 0.15, "load.B_T": 0.1})  # fmt: skip
    truth = misset.with_effect("extra_term", equation="load", c_omega_abs=-0.002)
    rec = synthetic.record(truth, inputs, seed=23, channels=CHANNELS)
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "record.csv"
        data.write_csv(rec, path)
        cmd = ["/usr/bin/time", "-v", sys.executable, "-m", "ifmdh_tf.cli", "diagnose",
               str(path), "--params", "paper", "--recalibrate", ",".join(RECAL),
               "--json", str(Path(d) / "report.json")]  # fmt: skip
        load0 = os.getloadavg()[0]
        run = subprocess.run(cmd, capture_output=True, text=True)
        load1 = os.getloadavg()[0]
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", run.stderr)
    wall = re.search(r"Elapsed \(wall clock\) time.*: (\S+)", run.stderr)
    peak = int(rss.group(1)) / 1024 if rss else float("nan")
    print(f"# mem_diagnose: {len(rec)} samples x {len(CHANNELS)} channels "
          f"({a.duration:g} s at {a.rate:g} Hz), {len(RECAL)} recalibrated")  # fmt: skip
    print(f"exit {run.returncode}; wall {wall.group(1) if wall else '?'}; peak RSS {peak:.0f} MB "
          f"= {peak / TARGET_MB:.2f} x target {TARGET_MB:.0f} MB")  # fmt: skip
    print(f"load average (1 min) {load0:.1f} at the start, {load1:.1f} at the end (2 cores)")
    print(run.stdout.strip().splitlines()[0] if run.stdout.strip() else run.stderr[-2000:])
    return run.returncode


if __name__ == "__main__":
    sys.exit(main())
