"""The tasks of a sweep: what one task is and what it computes.

A sweep's grid is cut into tasks (:class:`Task`: one parameter combination, up to
``chunk_size`` points of the (f_s, T_l) plane, :func:`split_tasks`); :func:`run_task`
evaluates one, vectorised over its points (:func:`evaluate`), and turns a point that
fails with one of :data:`POINT_ERRORS` into NaN with a reason.  Running the tasks,
keeping their partial results and assembling the dataset is :mod:`ifmdh_tf.sweeps.sweep`.

Examples
--------
>>> import numpy as np, ifmdh_tf
>>> from ifmdh_tf.sweeps.tasks import evaluate
>>> out = evaluate(ifmdh_tf.presets.paper(), np.array([30.0, 30.0]), np.array([0.0, 5000.0]),
...                ["steady"])
>>> bool(out["n_T_rpm"][0] > 0), bool(np.isnan(out["n_T_rpm"][1])), out["reason"][1] != ""
(True, True, True)
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..errors import IfmdhError
from ..physics import model
from .config import DYNAMIC, MARGINS, SweepConfig

__all__ = ["Task", "split_tasks", "evaluate", "run_task", "variable_shapes", "dynamic_arrays",
           "POINT_ERRORS"]  # fmt: skip

_N_POLES = len(model.STATE_NAMES)


@dataclass(frozen=True)
class Task:
    """One task of a sweep: a parameter combination and a run of points of the plane."""

    index: int
    combo: tuple  # indices into the parameter axes
    start: int  # first flat index in the (f_s, T_l) plane
    stop: int
    changes: dict  # parameter key -> value for this combination
    f: np.ndarray
    T: np.ndarray


def split_tasks(cfg: SweepConfig) -> tuple[list[Task], int]:
    """The tasks of ``cfg`` in order, and the number of points of the (f_s, T_l) plane."""
    f_vals, T_vals = cfg.input_values("f_s"), cfg.input_values("T_l")
    F, TT = np.meshgrid(f_vals, T_vals, indexing="ij")
    F, TT = F.ravel(), TT.ravel()
    n_plane = F.size
    axes = cfg.param_axes
    tasks = []
    k = 0
    for combo in itertools.product(*(range(len(cfg.grid[a])) for a in axes)):
        changes = {a: float(cfg.grid[a][i]) for a, i in zip(axes, combo, strict=True)}
        for start in range(0, n_plane, cfg.chunk_size):
            stop = min(start + cfg.chunk_size, n_plane)
            tasks.append(Task(k, combo, start, stop, changes, F[start:stop], TT[start:stop]))
            k += 1
    return tasks, n_plane


def _variables(compute):
    names = []
    if "steady" in compute:
        names += list(model.CHANNELS)
    for c in compute:
        if c.startswith("stiffness.") and c != "stiffness.dynamic":
            names.append("K_s_" + c.split(".", 1)[1])
    if "margins" in compute:
        names += list(MARGINS)
    return names


@lru_cache(maxsize=16)
def _jac_vec(signature):
    """Vectorised ∂f/∂x of the symbolic model (for the poles)."""
    from ..numeric import codegen

    m = model.specialise(*signature)
    code = codegen.compiled(*signature)
    args = [m.t, list(m.states), list(m.inputs), list(code.param_syms)]
    J = m.rhs.jacobian(list(m.states))
    return codegen.lambdify(args, [e + 0 * m.inputs[0] for e in J], vectorised=True)


def _poles(params, op, f, T):
    from ..numeric import codegen

    bound = codegen.bind(params)
    fn = bound.bind_function(_jac_vec(model.signature(params)), vectorised=True)
    n = f.size
    x = np.asarray(op.x, float).reshape(7, n)
    out = np.full((n, _N_POLES), np.nan + 0j)
    ok = np.all(np.isfinite(x), axis=0)
    if not np.any(ok):
        return out
    xs = [v[ok] for v in x]
    with np.errstate(all="ignore"):
        vals = fn(0.0, xs, [f[ok], T[ok]], bound.p)
    m = int(ok.sum())
    A = np.array([np.broadcast_to(np.asarray(v, float), (m,)) for v in vals]).reshape(7, 7, m)
    eig = np.linalg.eigvals(np.moveaxis(A, -1, 0))
    order = np.lexsort((eig.imag, np.abs(eig)), axis=-1)
    out[ok] = np.take_along_axis(eig, order, axis=-1)
    return out


def _margins(params, controller, f, T, reason):
    from ..closed_loop.design import margins

    out = {k: np.full(f.size, np.nan) for k in MARGINS}
    for k in np.flatnonzero(reason == ""):
        m = margins(params, controller, float(f[k]), float(T[k]))
        out["gain_margin_dB"][k] = m.gain_margin_dB
        out["phase_margin_deg"][k] = m.phase_margin_deg
        out["crossover_rad_s"][k] = m.crossover_rad_s
        out["loop_stable"][k] = float(m.stable)
    return out


def dynamic_arrays(params, f, T, op, reason, omega, controller):
    """Dynamic stiffness [N·m/rpm] and its phase [degree] at the points, shape (n, len(omega)):
    open loop (:func:`ifmdh_tf.speed_stiffness`, ``definition="dynamic"``) and, with a
    controller, closed loop (:func:`ifmdh_tf.closed_loop.design.dynamic_stiffness`)."""
    from ..analysis.stiffness import dynamic_arrays as open_loop

    K = open_loop(params, f, T, op, "output", omega)
    K[reason != ""] = np.nan
    out = {"K_s_dynamic_abs": np.abs(K), "K_s_dynamic_phase_deg": np.angle(K, deg=True)}
    if controller is not None:
        from ..closed_loop.design import dynamic_stiffness

        Kc = np.full_like(K, np.nan)
        for k in np.flatnonzero(reason == ""):
            Kc[k] = dynamic_stiffness(params, float(f[k]), float(T[k]), omega,
                                      controller=controller)  # fmt: skip
        out["K_s_dynamic_cl_abs"] = np.abs(Kc)
        out["K_s_dynamic_cl_phase_deg"] = np.angle(Kc, deg=True)
    return out


def evaluate(params, f, T, compute, controller=None, omega=None) -> dict:
    """All requested quantities at flat points (one parameter set); dict of arrays.

    ``f`` [Hz] and ``T`` [N·m] are the points; ``compute`` the configuration's quantities.
    A point without a steady state is NaN with its ``reason``."""
    from ..analysis.steady import steady_state
    from ..analysis.stiffness import RPM, stiffness_arrays

    out = {}
    stiff = [c.split(".", 1)[1] for c in compute
             if c.startswith("stiffness.") and c != "stiffness.dynamic"]  # fmt: skip
    if stiff or "stiffness.dynamic" in compute:
        res = stiffness_arrays(params, f, T, sides=("output",))
        op = res["op"]
        reason = res["reason"].astype(str)
        for d in stiff:
            out[f"K_s_{d}"] = res["output"][f"K_{d}"] / RPM
    else:
        op = steady_state(params, f, T, check_stability=False)
        reason = np.asarray(op.reason, dtype=str).ravel()
    if "steady" in compute:
        for ch in model.CHANNELS:
            v = np.array(np.asarray(op[ch], float).ravel())
            v[reason != ""] = np.nan
            out[ch] = v
    if "poles" in compute:
        P = _poles(params, op, f, T)
        P[reason != ""] = np.nan
        out["pole_re"] = P.real.copy()
        out["pole_im"] = P.imag.copy()
    if "stiffness.dynamic" in compute:
        out.update(dynamic_arrays(params, f, T, op, reason, omega, controller))
    if "margins" in compute:
        out.update(_margins(params, controller, f, T, reason))
    out["reason"] = reason
    lim = np.asarray(op.limits, dtype=object).ravel().copy()
    lim[reason != ""] = ""
    out["limits"] = lim
    return out


def _empty(names: dict, n, reason):
    out = {k: np.full((n, *extra), np.nan) for k, extra in names.items()}
    out["reason"] = np.full(n, reason, dtype=object)
    out["limits"] = np.full(n, "", dtype=object)
    return out


#: what makes a point NaN with a reason; anything else is a bug and stops the sweep
POINT_ERRORS = (IfmdhError, np.linalg.LinAlgError, ArithmeticError)


def run_task(base, task: Task, compute, controller=None, omega=None):
    """Evaluate one task; a point that fails with one of :data:`POINT_ERRORS` (the toolbox's
    errors, a singular matrix, a floating-point failure) is NaN with a reason; any other
    exception is a bug and propagates with its traceback."""
    names = variable_shapes(compute, omega, controller is not None)
    n = task.stop - task.start
    try:
        params = base.replace(task.changes) if task.changes else base
    except IfmdhError as exc:
        return task.index, _empty(names, n, f"parameters refused: {' '.join(str(exc).split())}")
    try:
        return task.index, evaluate(params, task.f, task.T, compute, controller, omega)
    except POINT_ERRORS:  # isolate the failing point(s), keep the sweep going
        out = _empty(names, n, "")
        for k in range(n):
            try:
                one = evaluate(params, task.f[k : k + 1], task.T[k : k + 1], compute, controller,
                                omega)  # fmt: skip
            except POINT_ERRORS as exc:
                msg = " ".join(str(exc).split()) or type(exc).__name__
                out["reason"][k] = f"failed: {type(exc).__name__}: {msg}"[:500]
                continue
            for name, v in one.items():
                out[name][k] = v[0]
        return task.index, out


def variable_shapes(compute, omega=None, closed: bool = False) -> dict:
    """Variable name -> its trailing shape: () for one value per point, (pole,) for the
    poles, (omega,) for the dynamic stiffness (closed loop too when ``closed``)."""
    names: dict = {k: () for k in _variables(compute)}
    if "poles" in compute:
        names |= {"pole_re": (_N_POLES,), "pole_im": (_N_POLES,)}
    if "stiffness.dynamic" in compute:
        n_w = 0 if omega is None else len(omega)
        names |= {k: (n_w,) for k in DYNAMIC if closed or "_cl_" not in k}
    return names
