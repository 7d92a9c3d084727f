"""The loop commands of ``ifmdh``: ``linearize`` (matrices, poles, margins) and ``tune``.

Examples
--------
>>> from ifmdh_tf.closed_loop import commands
>>> commands.LINEARIZE_INPUTS
('f_s_Hz', 'T_l_Nm')
"""

from __future__ import annotations

import json
import sys

import numpy as np

from ..errors import ParameterError
from . import design
from .controller import load_controller

__all__ = ["LINEARIZE_INPUTS", "linearize_report", "cli_linearize", "cli_tune", "controller_toml",
           "cli_dynamic_stiffness", "participating"]  # fmt: skip

#: the inputs of the linearisation, named with their units (Hz, N·m)
LINEARIZE_INPUTS = ("f_s_Hz", "T_l_Nm")


def _num(v) -> float:
    return float(v)


def linearize_report(params, f_s: float, T_l: float, ctrl=None) -> dict:
    """The object ``ifmdh linearize --json`` prints (engineering units: rpm, MPa, Hz, N·m).

    Every pole (both members of a pair) with its natural frequency, damping and the states
    taking part; the DC gains; the matrices ``A``, ``B``, ``C``, ``D`` (lists of rows) with
    the names of their ``states``, ``inputs`` and ``outputs``; with a controller the loop's
    ``margins``, ``closed_loop_poles`` [[re, im], ...] [rad/s], ``bandwidth_rad_s`` and ``Ms``.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop import commands
    >>> d = commands.linearize_report(ifmdh_tf.presets.paper(), 30.0, 100.0)
    >>> len(d["poles"]), len(d["A"]), d["inputs"]
    (7, 7, ['f_s_Hz', 'T_l_Nm'])
    """
    import control as ct

    from ..analysis.linearization import linearize

    lin = linearize(params, f_s, T_l, units="engineering")
    lam = np.linalg.eigvals(lin.A)
    lam = lam[np.lexsort((lam.imag, np.round(np.abs(lam), 9)))]
    poles = []
    for p in lam:
        wn = abs(p)
        poles.append({"pole": [float(p.real), float(p.imag)], "real": float(p.real),
                      "imag": float(p.imag), "wn_rad_s": float(wn),
                      "zeta": float(-p.real / wn) if wn > 0 else 1.0,
                      "states": participating(lin, p)})  # fmt: skip
    dc = {f"{o}/{i}": float(ct.dcgain(lin[o, i])) for o in ("n_T_rpm", "p_MPa", "n_e_rpm")
          for i in ("f_s", "T_l")}  # fmt: skip
    out = {"f_s": float(f_s), "T_l": float(T_l), "poles": poles, "dc_gains": dc,
           "units": {"f_s": "Hz", "T_l": "N·m", "n": "rpm", "p": "MPa"},
           "states": list(lin.state_labels), "inputs": list(LINEARIZE_INPUTS),
           "outputs": list(lin.output_labels),
           **{k: getattr(lin, k).tolist() for k in ("A", "B", "C", "D")}}  # fmt: skip
    if ctrl is not None:
        ctrl = load_controller(ctrl)
        out["margins"] = design.margins(params, ctrl, f_s, T_l).to_dict()
        sens = design.sensitivity(params, ctrl, f_s, T_l)
        f = sens.figures
        out["closed_loop_poles"] = [[float(p.real), float(p.imag)] for p in f.closed_loop_poles]
        out["bandwidth_rad_s"] = _num(sens.bandwidth_rad_s)
        out["Ms"] = _num(sens.Ms)
    return out


def _write_mat(path, d: dict) -> None:
    """A, B, C, D and the names for MATLAB (``scipy.io.savemat``, written atomically)."""
    from scipy.io import savemat

    from ..support.fileio import atomic_path

    doc = {k: np.asarray(d[k], float) for k in ("A", "B", "C", "D")}
    for k in ("states", "inputs", "outputs"):
        doc[k] = np.asarray(d[k], dtype=object)
    doc["f_s"], doc["T_l"] = d["f_s"], d["T_l"]
    with atomic_path(path) as tmp:
        savemat(str(tmp), doc)


def cli_linearize(a) -> int:
    """``ifmdh linearize``: poles, DC gains, matrices and (with a controller) the loop."""
    import control as ct

    from ..analysis.linearization import linearize
    from ..parameters.files import load_params

    params = load_params(a.params)
    ctrl = load_controller(a.controller) if a.controller is not None else None
    out = linearize_report(params, a.f_s, a.T_l, ctrl)
    if getattr(a, "mat", None):
        _write_mat(a.mat, out)
    if a.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        lin = linearize(params, a.f_s, a.T_l, units="engineering")
        sys_plot = lin["n_T_rpm", "f_s"] if ctrl is None else design.loop_transfer(
            params, ctrl, a.f_s, a.T_l)  # fmt: skip
        ct.bode_plot(sys_plot, omega=np.logspace(-1, 4, 400), display_margins=ctrl is not None)
        plt.gcf().savefig(a.plot, dpi=120)
        plt.close("all")
    if a.json:
        print(json.dumps(out, allow_nan=True))
        return 0
    _print_linearize(params, a, out)
    return 0


def _print_linearize(params, a, out) -> None:
    print(f"# linearisation of '{params.name}' at f_s = {a.f_s:g} Hz, T_l = {a.T_l:g} N·m")
    for p in out["poles"]:
        print(f"pole {p['real']:12.5g} {p['imag']:+12.5g}j  wn {p['wn_rad_s']:10.4g} rad/s  "
              f"zeta {p['zeta']:7.4f}  {', '.join(p['states'])}")  # fmt: skip
    for k, v in out["dc_gains"].items():
        print(f"dc {k:14s} {v:14.6g}")
    if "margins" in out:
        m = out["margins"]
        print(f"margins GM {m['gain_margin_dB']:.4g} dB at {m['phase_crossover_rad_s']:.4g} rad/s, "
              f"PM {m['phase_margin_deg']:.4g} deg at {m['crossover_rad_s']:.4g} rad/s, "
              f"{'stable' if m['stable'] else 'UNSTABLE'}")  # fmt: skip
        print(f"closed loop Ms {out['Ms']:.4g}, bandwidth {out['bandwidth_rad_s']:.4g} rad/s")
        for re, im in out["closed_loop_poles"]:
            print(f"closed-loop pole {re:12.5g} {im:+12.5g}j")


def cli_tune(a) -> int:
    """``ifmdh tune``: tune the PI (or a gain schedule), check its loop, write the file."""
    from ..parameters.files import load_params
    from ..support.fileio import write_text
    from .scheduling import ScheduledTuning, tune_schedule
    from .tuning import Tuning, tune

    if a.crossover is not None and a.phase_margin is None:
        raise ParameterError("--crossover needs --phase-margin DEG")
    if a.max_sensitivity is not None and a.phase_margin is not None:
        raise ParameterError("--phase-margin goes with --crossover, not with --max-sensitivity")
    schedule = getattr(a, "schedule", None)
    if schedule is not None and a.over is None:
        raise ParameterError("--schedule needs --over GRID.toml (a design per f_s of the grid)")
    params = load_params(a.params)
    kw = dict(crossover=a.crossover, phase_margin=a.phase_margin,
              max_sensitivity=a.max_sensitivity, over=a.over, template=_template(a))  # fmt: skip
    res: Tuning | ScheduledTuning
    if schedule is not None:
        res = tune_schedule(params, a.f_s, a.T_l, key=schedule, **kw)
    else:
        res = tune(params, a.f_s, a.T_l, **kw)
    write_text(a.out, controller_toml(res.controller))
    d = res.to_dict()
    if a.json:
        print(json.dumps(d, allow_nan=True))
    else:
        _print_tune(params, res, d)
    print(f"wrote {a.out}", file=sys.stderr)
    return 0


def controller_toml(ctrl) -> str:
    """A controller file's text: the ``[controller]`` table, a schedule as
    ``[[controller.schedule]]`` tables.

    Examples
    --------
    >>> from ifmdh_tf.closed_loop.commands import controller_toml
    >>> from ifmdh_tf.closed_loop.controller import Controller
    >>> print(controller_toml(Controller(schedule=[{"f_s": 20.0, "K_p": 0.0, "K_i": 0.1},
    ...                                            {"f_s": 40.0, "K_p": 0.0, "K_i": 0.2}])))
    ... # doctest: +ELLIPSIS
    [controller]
    anti_windup = "clamp"
    ...
    [[controller.schedule]]
    f_s = 20.0
    K_p = 0.0
    K_i = 0.1
    <BLANKLINE>
    [[controller.schedule]]
    ...
    """
    import tomli_w

    d = ctrl.to_dict()
    rows = d.pop("schedule", [])
    text = tomli_w.dumps({"controller": d})
    for row in rows:
        text += "\n[[controller.schedule]]\n" + tomli_w.dumps(row)
    return text


def _template(a):
    """The sampling and filter the tuned loop includes (None: a continuous PI)."""
    T, tau = getattr(a, "sample_time", None), getattr(a, "filter_tau", None)
    if T is None and tau is None:
        return None
    from .controller import Controller

    try:  # the gains are placeholders: tune replaces them
        return Controller(K_p=0.0, K_i=1.0, sample_time=T, filter_tau=tau)
    except ParameterError as exc:
        raise ParameterError(f"--sample-time/--filter-tau: {exc}") from None


def _print_tune(params, res, d) -> None:
    w = ", ".join(f"{k} = {v:g}" for k, v in d["worst"].items())
    print(f"# PI for '{params.name}' checked at {res.points} point(s); worst at {w}")
    for k in ("K_p", "K_i", "gm_dB", "pm_deg", "Ms"):
        print(f"{k:8s} {d[k]:14.6g}")
    print("crossovers_rad_s " + " ".join(f"{x:.5g}" for x in d["crossovers_rad_s"]))
    print(f"stable   {d['stable']}")
    for e in d.get("schedule", []):
        key = "f_s" if "f_s" in e and "n_T_ref" not in e else "n_T_ref"
        print(f"schedule {key} = {e[key]:<10.6g} K_p {e['K_p']:<12.6g} K_i {e['K_i']:<12.6g} "
              f"PM {e['pm_deg']:.4g} deg, Ms {e['Ms']:.4g}")  # fmt: skip


def cli_dynamic_stiffness(a) -> int:
    """``ifmdh stiffness --definition dynamic``: abs(K_s(jω)) and phase, open or closed loop."""
    from ..analysis.stiffness import speed_stiffness
    from ..parameters.files import load_params

    params = load_params(a.params)
    ctrl = load_controller(a.controller) if getattr(a, "controller", None) else None
    if ctrl is not None and a.side != "output":
        raise ParameterError("the closed-loop dynamic stiffness is computed on the output side")
    w = np.asarray(a.omega, float)
    if np.any(w <= 0):
        raise ParameterError("--omega values must be > 0 rad/s")
    rows = []
    for T in a.T_l:
        if ctrl is None:
            ks = speed_stiffness(params, a.f_s, T, definition="dynamic", side=a.side, omega=w)
            k = np.atleast_1d(ks.value)
        else:
            k = design.dynamic_stiffness(params, a.f_s, T, w, controller=ctrl)
        rows.append(np.asarray(k, complex).ravel())
    out = {"definition": "dynamic", "side": a.side, "unit": "N·m/rpm", "f_s": a.f_s,
           "T_l": list(a.T_l), "omega_rad_s": w.tolist(), "closed_loop": ctrl is not None,
           "abs": [np.abs(r).tolist() for r in rows],
           "phase_deg": [np.degrees(np.angle(r)).tolist() for r in rows]}  # fmt: skip
    if a.json:
        print(json.dumps(out))
        return 0
    loop = "closed loop" if ctrl is not None else "open loop"
    print(f"# dynamic stiffness ({loop}, {a.side} side) of '{params.name}' at f_s = {a.f_s:g} Hz "
          "[N·m/rpm]")  # fmt: skip
    print(f"{'T_l_Nm':>10s} {'omega_rad_s':>12s} {'abs_K_s':>14s} {'phase_deg':>10s}")
    for T, r in zip(a.T_l, rows, strict=True):
        for x, k in zip(w, r, strict=True):
            print(f"{T:10.4g} {x:12.4g} {abs(k):14.6g} {np.degrees(np.angle(k)):10.3f}")
    return 0


def participating(lin, pole, share: float = 0.1) -> list:
    """States whose share of the eigenvector exceeds ``share`` (each state relative to its
    operating-point magnitude, as in ``ifmdh_tf.analysis.linearization.modes``)."""
    from ..analysis.linearization import ENGINEERING_STATES

    w, V = np.linalg.eig(lin.A)
    k = int(np.argmin(np.abs(w - pole)))
    x0 = np.abs(np.asarray(lin.operating_point.x, float)) * [f for _, f in ENGINEERING_STATES]
    v = (np.abs(V[:, k]) / np.where(x0 > 0, x0, 1.0)) ** 2
    v = v / v.sum()
    order = np.argsort(-v)
    return [lin.state_labels[i] for i in order if v[i] >= share]
