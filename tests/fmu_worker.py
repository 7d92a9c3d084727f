"""Run an exported FMU with FMPy in its own process (used by tests/test_fmu.py).

    python fmu_worker.py simulate FMU INPUTS.npz OUT.npz START_JSON START_TIME
    python fmu_worker.py jacobian FMU OUT.npz START_JSON

``simulate``: fmpy.simulate_fmu (CVODE, rtol 1e-10) with the structured input array
stored in INPUTS.npz; every output is written to OUT.npz.  ``jacobian``: initialises
the FMU and writes its states, derivatives and the directional derivatives of every
derivative and output with respect to every state and input.
"""

from __future__ import annotations

import json
import sys

import numpy as np


def simulate(fmu, inputs, out, start, start_time):
    from fmpy import read_model_description, simulate_fmu

    md = read_model_description(fmu)
    names = [v.name for v in md.modelVariables if v.causality == "output"]
    sig = np.load(inputs)["inputs"]
    res = simulate_fmu(fmu, start_values=start, input=sig, relative_tolerance=1e-10,
                       output_interval=float(sig["time"][1] - sig["time"][0]),
                       start_time=start_time, stop_time=float(sig["time"][-1]),
                       record_events=False, output=names + ["f_s", "T_l"])  # fmt: skip
    np.savez(out, time=res["time"], **{n: res[n] for n in names + ["f_s", "T_l"]})


def jacobian(fmu, out, start):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Model

    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    states = [d.variable.derivative.name for d in md.derivatives]
    ders = [d.variable.name for d in md.derivatives]
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
    m = FMU2Model(guid=md.guid, unzipDirectory=extract(fmu),
                  modelIdentifier=md.modelExchange.modelIdentifier, instanceName="jac")
    m.instantiate()
    m.setupExperiment(startTime=0.0)
    m.enterInitializationMode()
    m.setReal([vr[k] for k in start], list(start.values()))
    m.exitInitializationMode()
    m.enterContinuousTimeMode()
    x = np.array(m.getReal([vr[s] for s in states]))
    dx = np.array(m.getReal([vr[d] for d in ders]))
    y = np.array(m.getReal([vr[o] for o in outputs]))
    unknown = [vr[n] for n in ders + outputs]
    cols = []
    for known in states + inputs:
        cols.append(m.getDirectionalDerivative(unknown, [vr[known]], [1.0]))
    J = np.array(cols).T
    m.terminate()
    m.freeInstance()
    np.savez(out, x=x, dx=dx, y=y, J=J)


if __name__ == "__main__":
    mode = sys.argv[1]
    if mode == "simulate":
        simulate(sys.argv[2], sys.argv[3], sys.argv[4], json.loads(sys.argv[5]),
                 float(sys.argv[6]))  # fmt: skip
    else:
        jacobian(sys.argv[2], sys.argv[3], json.loads(sys.argv[4]))
