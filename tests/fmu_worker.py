"""Run an exported FMU with FMPy in its own process (used by tests/test_fmu.py).

    python fmu_worker.py simulate FMU INPUTS.npz OUT.npz START_JSON START_TIME
    python fmu_worker.py jacobian FMU OUT.npz START_JSON

    python fmu_worker.py linear FMU INPUTS.npz OUT.npz START_JSON

``simulate``: fmpy.simulate_fmu (CVODE, rtol 1e-10) with the structured input array
stored in INPUTS.npz; every output is written to OUT.npz.  ``jacobian``: initialises
the FMU and writes its states, derivatives and the directional derivatives of every
derivative and output with respect to every state and input.  ``linear``: FMPy's CVODE
solver class driven directly, with the inputs linear in time between samples and
re-applied at every right-hand-side call (simulate_fmu applies them only at
communication points).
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
    md, vr, m = _instance(fmu, start)
    states = [d.variable.derivative.name for d in md.derivatives]
    ders = [d.variable.name for d in md.derivatives]
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    inputs = [v.name for v in md.modelVariables if v.causality == "input"]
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


def _instance(fmu, start):
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Model

    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    m = FMU2Model(
        guid=md.guid,
        unzipDirectory=extract(fmu),
        modelIdentifier=md.modelExchange.modelIdentifier,
        instanceName="worker",
    )
    m.instantiate()
    m.setupExperiment(startTime=0.0)
    m.enterInitializationMode()
    m.setReal([vr[k] for k in start], list(start.values()))
    m.exitInitializationMode()
    m.enterContinuousTimeMode()
    return md, vr, m


def linear(fmu, inputs, out, start):
    from fmpy.sundials import CVodeSolver

    sig = np.load(inputs)["inputs"]
    t = sig["time"]
    md, vr, m = _instance(fmu, {"f_s": float(sig["f_s"][0]), "T_l": float(sig["T_l"][0]),
                                **start})  # fmt: skip
    names = [v.name for v in md.modelVariables if v.causality == "output"]
    uvr = [vr["f_s"], vr["T_l"]]

    def set_time(time):
        m.setTime(time)
        m.setReal(uvr, [float(np.interp(time, t, sig["f_s"])),
                        float(np.interp(time, t, sig["T_l"]))])  # fmt: skip

    solver = CVodeSolver(set_time=set_time, startTime=float(t[0]), maxStep=0.05,
                         relativeTolerance=1e-10, nx=md.numberOfContinuousStates, nz=0,
                         get_x=m.getContinuousStates, set_x=m.setContinuousStates,
                         get_dx=m.getDerivatives, get_z=m.getEventIndicators, input=None,
                         get_nominals=m.getNominalsOfContinuousStates)  # fmt: skip
    rows = [m.getReal([vr[n] for n in names])]
    for t1 in t[1:]:
        _, _, tr = solver.step(0.0, float(t1))
        set_time(tr)
        rows.append(m.getReal([vr[n] for n in names]))
    y = np.array(rows)
    np.savez(out, time=t, **{n: y[:, k] for k, n in enumerate(names)})


if __name__ == "__main__":
    mode = sys.argv[1]
    if mode == "linear":
        linear(sys.argv[2], sys.argv[3], sys.argv[4], json.loads(sys.argv[5]))
    elif mode == "simulate":
        simulate(sys.argv[2], sys.argv[3], sys.argv[4], json.loads(sys.argv[5]),
                 float(sys.argv[6]))  # fmt: skip
    else:
        jacobian(sys.argv[2], sys.argv[3], json.loads(sys.argv[4]))
