"""Benchmark: start-up of ``ifmdh`` and of ``import ifmdh_tf``, against ``import control``.

    PYTHONPATH=. python benchmarks/bench_startup.py [--runs N]

Every command runs in a fresh interpreter, ``--runs`` times (default 7), the commands
taking turns round by round so that a drift of the machine's speed touches them alike.
Printed per command: the minimum and the median of the wall time and of the CPU time
(user + system, what a loaded machine does not inflate), and the ratio of the medians to
those of the baseline ``python -c "import control"``, with the target of issue 18:

=========================================================  ======
``ifmdh --help``                                           <= 0.2
an argument error (``ifmdh steady --f-s x``)               <= 0.2
``ifmdh steady --params paper --f-s 27.74 --T-l 200 --json``  <= 0.6
``python -c "import ifmdh_tf"``                            (none)
=========================================================  ======

A wall-time ratio over its target is flagged ``MISS``.  ``ifmdh`` is run as
``python -m ifmdh_tf.cli`` (what the console entry point calls), with this checkout first on
``PYTHONPATH``; the interpreter's own settings (``PYTHONDONTWRITEBYTECODE`` included) are
kept, so the figures are those of the environment the command runs in.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

sys.path.insert(0, str(Path(__file__).resolve().parent))
import accepted  # noqa: E402  (benchmarks/accepted.py, beside this script)

PY = sys.executable
CLI = [PY, "-m", "ifmdh_tf.cli"]
BASELINE = ("python -c 'import control'", [PY, "-c", "import control"], None)
#: (label, command, target ratio to the baseline or None)
COMMANDS = [
    ("ifmdh --help", [*CLI, "--help"], 0.2),
    ("ifmdh steady --f-s x (argument error)", [*CLI, "steady", "--f-s", "x"], 0.2),
    ("ifmdh steady --params paper --f-s 27.74 --T-l 200 --json",
     [*CLI, "steady", "--params", "paper", "--f-s", "27.74", "--T-l", "200", "--json"], 0.6),
    ("python -c 'import ifmdh_tf'", [PY, "-c", "import ifmdh_tf"], None),
]  # fmt: skip


FIGURES: dict = {}  # what report() measured, for the accepted figures


def run_once(cmd: list[str]) -> tuple[float, float]:
    """(wall, CPU) seconds of one run of ``cmd`` in a fresh process."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])}  # fmt: skip
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, env=env, cwd=ROOT, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL, check=False)  # fmt: skip
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def measure(runs: int) -> dict[str, list[tuple[float, float]]]:
    """label -> [(wall, CPU), ...] over ``runs`` rounds of every command (baseline first)."""
    todo = [BASELINE, *COMMANDS]
    for _label, cmd, _target in todo:  # warm-up: the file system cache, not counted
        run_once(cmd)
    out: dict[str, list[tuple[float, float]]] = {label: [] for label, _c, _t in todo}
    for _ in range(runs):
        for label, cmd, _target in todo:
            out[label].append(run_once(cmd))
    return out


def report(times: dict[str, list[tuple[float, float]]]) -> int:
    """Print the table; the number of missed targets."""

    def stats(label):
        wall = [w for w, _c in times[label]]
        cpu = [c for _w, c in times[label]]
        return min(wall), statistics.median(wall), min(cpu), statistics.median(cpu)

    base = stats(BASELINE[0])
    print(f"{'command':58s} {'wall min':>8s} {'median':>7s} {'cpu min':>8s} {'median':>7s}"
          f" {'ratio':>6s} {'cpu':>6s} target")  # fmt: skip
    print(f"{BASELINE[0]:58s} {base[0]:8.3f} {base[1]:7.3f} {base[2]:8.3f} {base[3]:7.3f}"
          f" {'1':>6s} {'1':>6s} (baseline)")  # fmt: skip
    misses = 0
    for label, _cmd, target in COMMANDS:
        s = stats(label)
        ratio, cpu_ratio = s[1] / base[1], s[3] / base[3]
        FIGURES[f"{label} / import control (median wall)"] = (ratio, "x")
        flag = "-" if target is None else f"<= {target:g}"
        if target is not None and ratio > target:
            flag += "  MISS"
            misses += 1
        print(f"{label:58s} {s[0]:8.3f} {s[1]:7.3f} {s[2]:8.3f} {s[3]:7.3f}"
              f" {ratio:6.3f} {cpu_ratio:6.3f} {flag}")  # fmt: skip
    return misses


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7, help="timed runs of each command")
    ap.add_argument("--accept", action="store_true",
                    help="record these figures as accepted (benchmarks/accepted.json)")  # fmt: skip
    a = ap.parse_args(argv)
    print(f"{a.runs} runs each, fresh interpreters: {PY}", flush=True)
    misses = report(measure(a.runs))
    print("all targets met" if not misses else f"{misses} target(s) missed")
    accepted.report("bench_startup.py", FIGURES, a.accept)
    return 1 if misses else 0


if __name__ == "__main__":
    sys.exit(main())
