"""Benchmark: FMU export (C generation + compilation) and an FMPy run of the result.

    PYTHONPATH=. python benchmarks/bench_fmu.py

Prints the export time of the ``paper`` preset (target: at most 10 s including the
compilation) and of the model with every equation effect and a pump correction map, the
share of the time spent generating C, and the time FMPy's CVODE needs for Case 2 (24 s of
drive time) against ``ifmdh_tf.simulate``.
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import ifmdh_tf
from ifmdh_tf.fmu import ccode
from ifmdh_tf.paper import experiments

sys.path.insert(0, str(Path(__file__).resolve().parent))
import accepted  # noqa: E402  (benchmarks/accepted.py, beside this script)

EFFECTS = {
    "coulomb_friction_pump": {"T_c": 4.0},
    "coulomb_friction_motor": {"T_c": 4.0},
    "turbulent_leakage": {"k": 5e-9},
    "leakage_drift": {"rate": 0.05},
    "displacement_loss": {"k": 2e-9},
    "air_compliance": {"ratio": 2.0, "P_air": 2e6},
    "rotor_heating": {"gain": 0.3, "tau": 5.0},
    "line_pressure_drop": {"k": 2e12},
}


def _export(params, path):
    """(export time in this process, C generation alone afterwards) [s]."""
    t0 = time.perf_counter()
    ifmdh_tf.export_fmu(params, path)
    t1 = time.perf_counter()
    ccode.generate(params)
    return time.perf_counter() - t1, t1 - t0


def _cold(path) -> tuple[float, float]:
    """Wall and CPU time of ``ifmdh export-fmu --params paper`` in a fresh interpreter [s]
    (imports and the compiler included; CPU time is what a loaded machine does not inflate)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "ifmdh_tf.cli", "export-fmu", "--params", "paper",
                    "--out", str(path)], check=True, capture_output=True)  # fmt: skip
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def main(argv=None):
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--accept", action="store_true",
                    help="record these figures as accepted (benchmarks/accepted.json)")  # fmt: skip
    a = ap.parse_args(argv)
    figures = {}
    paper = ifmdh_tf.presets.paper()
    full = paper
    for name, values in EFFECTS.items():
        full = full.with_effect(name, **values)
    full = full.replace({"pump.correction": {"speeds": [0.0, 200.0], "pressures": [0.0, 3e7],
                                             "values": [[0.0, 1e-6], [1e-6, 3e-6]]}})  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        wall, cpu = _cold(Path(tmp) / "cold.fmu")
        figures["ifmdh export-fmu --params paper, fresh process (CPU)"] = (cpu, "s")
        print(
            f"ifmdh export-fmu --params paper, fresh process (imports included): wall "
            f"{wall:.2f} s, CPU {cpu:.2f} s (load average {os.getloadavg()[0]:.1f})  "
            f"target <= 10 s: {'ok' if wall <= 10 else 'SLOW'}"
        )
        for label, params in (("paper", paper), ("all effects + map", full)):
            gen, total = _export(params, Path(tmp) / "m.fmu")
            size = (Path(tmp) / "m.fmu").stat().st_size
            figures[f"export {label}"] = (total, "s")
            print(
                f"export {label:18s}: {total:6.2f} s (C generation again {gen:5.2f} s; "
                f"{size / 1024:.0f} KiB)  target <= 10 s: {'ok' if total <= 10 else 'SLOW'}"
            )
        fmu = ifmdh_tf.export_fmu(paper, Path(tmp) / "paper.fmu")
        from fmpy import simulate_fmu

        df = experiments.case_inputs(2)
        sig = np.array(list(zip(df.time_s, df.f_s_Hz, df.T_l_Nm, strict=True)),
                       dtype=[("time", float), ("f_s", float), ("T_l", float)])  # fmt: skip
        t0 = time.perf_counter()
        simulate_fmu(str(fmu), input=sig, start_values={"f_s": 27.74, "T_l": 50.0},
                     relative_tolerance=1e-6, output_interval=0.01, stop_time=24.0)  # fmt: skip
        t_fmu = time.perf_counter() - t0
        t0 = time.perf_counter()
        ifmdh_tf.simulate(paper, df)
        t_sim = time.perf_counter() - t0
        print(
            f"Case 2 (24 s): FMPy CVODE {t_fmu:.2f} s, ifmdh_tf.simulate {t_sim:.2f} s "
            f"(ratio {t_fmu / t_sim:.1f})"
        )
        figures["Case 2, FMPy CVODE / ifmdh_tf.simulate"] = (t_fmu / t_sim, "x")
    accepted.report("bench_fmu.py", figures, a.accept)


if __name__ == "__main__":
    main()
