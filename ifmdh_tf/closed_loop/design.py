"""Speed-loop design and analysis at an operating point.

The plant is linearised at the steady state of ``(f_s, T_l)`` in engineering units
(:func:`ifmdh_tf.linearize` with ``units="engineering"``): ``G_f(s) = n_T/f_s``
[rpm/Hz] and ``G_T(s) = n_T/T_l`` [rpm/(N·m)].  The controller is the PI
``C(s) = K_p + K_i/s`` [Hz/rpm] and, with a ramp limit, the small-signal ramp
generator ``1/(τ_r·s + 1)`` of :mod:`ifmdh_tf.closed_loop.inverter` (inside its linear band;
the clamp is inactive at an interior operating point).  The loop transfer
function is ``L = C·R·G_f``; the closed loop from load to speed is
``G_T/(1 + L)``, whose ``−1/G`` is the closed-loop dynamic stiffness (the
``dynamic`` definition of the model reference, docs/model.md) in N·m/rpm.

Examples
--------
>>> import ifmdh_tf
>>> from ifmdh_tf.closed_loop import design
>>> p = ifmdh_tf.presets.paper()
>>> c = design.tune_pi(p, 30.0, 100.0, crossover=5.0, phase_margin=80.0)
>>> m = design.margins(p, c, 30.0, 100.0)
>>> round(m.phase_margin_deg, 6), round(m.crossover_rad_s, 6)
(80.0, 5.0)
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import control as ct
import numpy as np

if TYPE_CHECKING:
    import pandas as pd

from ..errors import ParameterError
from . import inverter
from .controller import Controller, load_controller

__all__ = [
    "plant_speed",
    "controller_tf",
    "loop_transfer",
    "LoopMargins",
    "margins",
    "tune_pi",
    "closed_loop_load",
    "dynamic_stiffness",
    "DisturbanceResponse",
    "disturbance_response",
]


def plant_speed(params, f_s: float, T_l: float):
    """``(G_f, G_T)``: linearised output speed n_T [rpm] per f_s [Hz] and per T_l [N·m].

    Examples
    --------
    >>> import control as ct, ifmdh_tf
    >>> from ifmdh_tf.closed_loop import design
    >>> G_f, G_T = design.plant_speed(ifmdh_tf.presets.paper(), 30.0, 100.0)
    >>> bool(ct.dcgain(G_f) > 0 > ct.dcgain(G_T))
    True
    """
    from ..analysis.linearization import linearize

    lin = linearize(params, f_s, T_l, units="engineering")
    return lin["n_T_rpm", "f_s"], lin["n_T_rpm", "T_l"]


def controller_tf(params, ctrl) -> ct.TransferFunction:
    """Small-signal controller ``C(s)·R(s)`` [Hz/rpm] (PI and ramp generator).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop import design
    >>> from ifmdh_tf.closed_loop.controller import Controller
    >>> design.controller_tf(ifmdh_tf.presets.paper(), Controller(K_p=0.003, K_i=0.08)).num
    [[array([0.003, 0.08 ])]]
    """
    ctrl = load_controller(ctrl)
    if ctrl.schedule is not None:
        raise ParameterError(
            "a scheduled controller has no single transfer function: fix its gains at an "
            "operating point first (Controller.at)"
        )
    C = ct.tf([ctrl.K_p, ctrl.K_i], [1.0, 0.0])
    inv = params.inverter
    if inv is not None and inv.ramp > 0:
        C = C * ct.tf([1.0], [inverter.TAU_RAMP, 1.0])
    return C


def loop_transfer(params, ctrl, f_s: float, T_l: float):
    """Loop transfer function ``L(s) = C(s)·R(s)·G_f(s)`` (dimensionless, state space).

    Examples
    --------
    >>> import control as ct, ifmdh_tf
    >>> from ifmdh_tf.closed_loop import design
    >>> from ifmdh_tf.closed_loop.controller import Controller
    >>> L = design.loop_transfer(ifmdh_tf.presets.paper(), Controller(K_p=0.003, K_i=0.08),
    ...                          30.0, 100.0)
    >>> L.nstates
    8
    """
    G_f, _ = plant_speed(params, f_s, T_l)
    return ct.series(ct.ss(controller_tf(params, fixed_gains(params, ctrl, f_s, T_l))), G_f)


def fixed_gains(params, ctrl, f_s: float, T_l: float) -> Controller:
    """The controller with the gains its schedule gives at the steady state ``(f_s, T_l)``
    (itself without a schedule).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop import design
    >>> from ifmdh_tf.closed_loop.controller import Controller
    >>> c = Controller(schedule=[{"f_s": 20.0, "K_p": 0.002, "K_i": 0.05},
    ...                          {"f_s": 40.0, "K_p": 0.004, "K_i": 0.09}])
    >>> design.fixed_gains(ifmdh_tf.presets.paper(), c, 30.0, 100.0).K_i
    0.07
    """
    ctrl = load_controller(ctrl)
    if ctrl.schedule is None:
        return ctrl
    from ..analysis.steady import steady_state

    n_T = float(steady_state(params, f_s, T_l, warn=False)["n_T_rpm"])
    return ctrl.at(n_T, f_s)


@dataclass(frozen=True)
class LoopMargins:
    """Stability margins of the speed loop at one operating point.

    Attributes
    ----------
    gain_margin : float
        Factor the loop gain may grow by (inf when the phase never crosses −180°).
    gain_margin_dB : float
    phase_margin_deg : float
    crossover_rad_s : float
        Gain-crossover angular frequency [rad/s] (NaN if none).
    phase_crossover_rad_s : float
        Phase-crossover angular frequency [rad/s] (NaN if none).
    stable : bool
        All closed-loop poles in the left half plane.
    """

    f_s: float
    T_l: float
    gain_margin: float
    gain_margin_dB: float
    phase_margin_deg: float
    crossover_rad_s: float
    phase_crossover_rad_s: float
    stable: bool

    def to_dict(self) -> dict:
        return {k: (float(v) if isinstance(v, (float, np.floating)) else v)
                for k, v in asdict(self).items()}  # fmt: skip

    def __repr__(self):
        return (f"<LoopMargins at {self.f_s:g} Hz, {self.T_l:g} N·m: "
                f"GM {self.gain_margin_dB:.3g} dB"
                f", PM {self.phase_margin_deg:.3g}° at {self.crossover_rad_s:.4g} rad/s, "
                f"{'stable' if self.stable else 'UNSTABLE'}>")  # fmt: skip


def margins(params, ctrl, f_s: float, T_l: float) -> LoopMargins:
    """Gain and phase margins of the speed loop at the steady state of (f_s, T_l).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop import design
    >>> from ifmdh_tf.closed_loop.controller import Controller
    >>> m = design.margins(ifmdh_tf.presets.paper(), Controller(K_p=0.003, K_i=0.08), 30.0, 100.0)
    >>> m.stable, bool(m.phase_margin_deg > 30)
    (True, True)
    """
    L = loop_transfer(params, ctrl, f_s, T_l)
    gm, pm, _sm, wpc, wgc, _wms = ct.stability_margins(L, returnall=False)
    cl = ct.feedback(L, 1)
    stable = bool(np.all(np.real(cl.poles()) < 0))

    def nan(v):
        v = float(v)
        return v if math.isfinite(v) else math.nan

    gm = float(gm) if gm is not None else math.inf
    return LoopMargins(float(f_s), float(T_l), gm, 20 * math.log10(gm) if gm > 0 else -math.inf,
                       float(pm), nan(wgc), nan(wpc), stable)  # fmt: skip


def tune_pi(params, f_s: float, T_l: float, *, crossover: float, phase_margin: float,
            anti_windup: str = "clamp", T_t: float | None = None,
            feedforward: bool = False) -> Controller:  # fmt: skip
    """PI gains for a gain crossover ``crossover`` [rad/s] with ``phase_margin`` [deg].

    At ``ω_c`` the plant (with the ramp generator) has ``G(jω_c) = g·e^{jθ}``; the PI must
    supply ``abs(C) = 1/g`` and ``∠C = −180° + φ_m − θ``, which a PI can for
    ``−90° < ∠C ≤ 0``: ``K_p = cos∠C/g``, ``K_i = −ω_c·sin∠C/g``.

    Raises
    ------
    ParameterError
        When a PI cannot place that crossover with that margin.
    """
    if not (crossover > 0 and 0 < phase_margin < 180):
        raise ParameterError("crossover must be > 0 rad/s and phase_margin in (0, 180) degrees")
    G_f, _ = plant_speed(params, f_s, T_l)
    inv = params.inverter
    G = complex(G_f(1j * crossover))
    if inv is not None and inv.ramp > 0:
        G /= 1 + 1j * crossover * inverter.TAU_RAMP
    g, theta = abs(G), math.degrees(np.angle(G))
    phi = (-180.0 + phase_margin - theta + 180.0) % 360.0 - 180.0
    if not (-90.0 < phi <= 0.0):
        raise ParameterError(
            f"a PI cannot give {phase_margin:g}° phase margin at {crossover:g} rad/s "
            f"(the plant's phase there is {theta:.1f}°; the PI would need {phi:.1f}°)"
        )
    K_p = math.cos(math.radians(phi)) / g
    K_i = -crossover * math.sin(math.radians(phi)) / g
    return Controller(K_p=K_p, K_i=K_i, anti_windup=anti_windup, T_t=T_t, feedforward=feedforward)


def closed_loop_load(params, ctrl, f_s: float, T_l: float):
    """Linear load-to-speed transfer n_T/T_l [rpm/(N·m)], open loop (``ctrl`` None) or closed.

    Examples
    --------
    >>> import control as ct, ifmdh_tf
    >>> from ifmdh_tf.closed_loop import design
    >>> from ifmdh_tf.closed_loop.controller import Controller
    >>> g = design.closed_loop_load(ifmdh_tf.presets.paper(), Controller(K_p=0.003, K_i=0.08),
    ...                             30.0, 100.0)
    >>> abs(float(ct.dcgain(g))) < 1e-9          # the integrator removes the static droop
    True
    """
    from ..analysis.linearization import linearize

    lin = linearize(params, f_s, T_l, units="engineering")
    P = lin[["n_T_rpm"], ["f_s", "T_l"]]
    if ctrl is None:
        return P[0, 1]
    # f_s = −C·R·n_T on the two-input plant (both inputs share its states)
    Cs = ct.ss(controller_tf(params, fixed_gains(params, ctrl, f_s, T_l)))
    K = ct.ss(Cs.A, Cs.B, np.vstack([Cs.C, np.zeros((1, Cs.nstates))]),
              np.vstack([Cs.D, [[0.0]]]))  # fmt: skip
    return ct.feedback(P, K, sign=-1)[0, 1]


def dynamic_stiffness(params, f_s: float, T_l: float, omega, *, controller=None) -> np.ndarray:
    """Dynamic stiffness ``K_s(jω) = −1/G(jω)`` [N·m/rpm], load side, open or closed loop.

    Examples
    --------
    >>> import numpy as np, ifmdh_tf
    >>> from ifmdh_tf.closed_loop import design
    >>> from ifmdh_tf.closed_loop.controller import Controller
    >>> p = ifmdh_tf.presets.paper()
    >>> w = np.array([0.01, 1.0])
    >>> k_open = design.dynamic_stiffness(p, 30.0, 100.0, w)
    >>> pi = Controller(K_p=0.003, K_i=0.08)
    >>> k_pi = design.dynamic_stiffness(p, 30.0, 100.0, w, controller=pi)
    >>> bool(abs(k_pi[0]) > 50 * abs(k_open[0]))   # integral action: stiff at low frequency
    True
    """
    g = closed_loop_load(params, load_controller(controller) if controller else None, f_s, T_l)
    w = np.atleast_1d(np.asarray(omega, float))
    resp = np.array([complex(g(1j * x)) for x in w])
    return -1.0 / resp


def cli_linearize(a) -> int:
    """``ifmdh linearize``: poles (damping, states), DC gains and loop margins."""
    from ..analysis.linearization import linearize, modes
    from ..parameters.files import load_params

    params = load_params(a.params)
    lin = linearize(params, a.f_s, a.T_l, units="engineering")
    md = modes(params, a.f_s, a.T_l)
    poles = [{"real": float(np.real(r.pole)), "imag": float(np.imag(r.pole)),
              "wn_rad_s": float(r.wn_rad_s), "zeta": float(r.zeta),
              "states": _participating(lin, r.pole)} for r in md.itertuples()]  # fmt: skip
    dc = {f"{o}/{i}": float(ct.dcgain(lin[o, i])) for o in ("n_T_rpm", "p_MPa", "n_e_rpm")
          for i in ("f_s", "T_l")}  # fmt: skip
    out = {"f_s": a.f_s, "T_l": a.T_l, "poles": poles, "dc_gains": dc,
           "units": {"f_s": "Hz", "T_l": "N·m", "n": "rpm", "p": "MPa"}}  # fmt: skip
    sys_plot = lin["n_T_rpm", "f_s"]
    if a.controller is not None:
        ctrl = load_controller(a.controller)
        out["margins"] = margins(params, ctrl, a.f_s, a.T_l).to_dict()
        sys_plot = loop_transfer(params, ctrl, a.f_s, a.T_l)
    if a.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        ct.bode_plot(
            sys_plot, omega=np.logspace(-1, 4, 400), display_margins=a.controller is not None
        )
        plt.gcf().savefig(a.plot, dpi=120)
        plt.close("all")
    if a.json:
        print(json.dumps(out, allow_nan=True))
        return 0
    print(f"# linearisation of '{params.name}' at f_s = {a.f_s:g} Hz, T_l = {a.T_l:g} N·m")
    for p in poles:
        print(f"pole {p['real']:12.5g} {p['imag']:+12.5g}j  wn {p['wn_rad_s']:10.4g} rad/s  "
              f"zeta {p['zeta']:7.4f}  {', '.join(map(str, p['states']))}")  # type: ignore[call-overload]  # fmt: skip
    for k, v in dc.items():
        print(f"dc {k:14s} {v:14.6g}")
    if "margins" in out:
        m = out["margins"]
        print(f"margins GM {m['gain_margin_dB']:.4g} dB at {m['phase_crossover_rad_s']:.4g} rad/s, "
              f"PM {m['phase_margin_deg']:.4g} deg at {m['crossover_rad_s']:.4g} rad/s, "
              f"{'stable' if m['stable'] else 'UNSTABLE'}")  # fmt: skip
    return 0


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
            k = dynamic_stiffness(params, a.f_s, T, w, controller=ctrl)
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


def _participating(lin, pole, share: float = 0.1) -> list:
    """States whose share of the eigenvector exceeds ``share`` (each state relative to its
    operating-point magnitude, as in :func:`ifmdh_tf.analysis.linearization.modes`)."""
    from ..analysis.linearization import ENGINEERING_STATES

    w, V = np.linalg.eig(lin.A)
    k = int(np.argmin(np.abs(w - pole)))
    x0 = np.abs(np.asarray(lin.operating_point.x, float)) * [f for _, f in ENGINEERING_STATES]
    v = (np.abs(V[:, k]) / np.where(x0 > 0, x0, 1.0)) ** 2
    v = v / v.sum()
    order = np.argsort(-v)
    return [lin.state_labels[i] for i in order if v[i] >= share]


@dataclass(frozen=True)
class DisturbanceResponse:
    """Speed dip and recovery after a load disturbance (output side, rpm and s).

    Attributes
    ----------
    dip_rpm : float
        Largest drop of n_T below the set point after the disturbance starts.
    t_dip_s : float
        When it occurs [s].
    recovery_s : float
        Time from the disturbance's start until n_T stays within ``band_rpm`` of the set
        point to the end of the record (NaN if it never does).
    offset_rpm : float
        Set point minus n_T at the end of the record (the static droop in open loop).
    f_s_max_Hz : float
        Highest supply frequency fed to the motor.
    """

    dip_rpm: float
    t_dip_s: float
    recovery_s: float
    offset_rpm: float
    f_s_max_Hz: float
    band_rpm: float

    def to_dict(self) -> dict:
        return {k: float(v) for k, v in asdict(self).items()}


def disturbance_response(params, load: pd.DataFrame, n_T_ref: float, *, controller=None,
                         band_rpm: float = 2.0) -> DisturbanceResponse:  # fmt: skip
    """Speed dip and recovery for the load record ``load`` (``time_s``, ``T_l_Nm``).

    Open loop (``controller`` None): the supply frequency stays at the value whose
    steady speed is ``n_T_ref`` at the first load (clamped and rate-limited by the
    ``[inverter]``, as always); closed loop: the controller holds ``n_T_ref``.

    Examples
    --------
    >>> import numpy as np, pandas as pd, ifmdh_tf
    >>> from ifmdh_tf.closed_loop import design
    >>> from ifmdh_tf.closed_loop.controller import Controller
    >>> p = ifmdh_tf.presets.paper()
    >>> t = np.linspace(0.0, 8.0, 801)
    >>> load = pd.DataFrame({"time_s": t, "T_l_Nm": np.where(t < 1.0, 50.0, 70.0)})
    >>> op = design.disturbance_response(p, load, 700.0)
    >>> cl = design.disturbance_response(p, load, 700.0, controller=Controller(K_p=0.003, K_i=0.08))
    >>> round(op.offset_rpm, 0), bool(abs(cl.offset_rpm) < 2.0 and cl.dip_rpm < op.dip_rpm)
    (21.0, True)
    """
    import pandas as pd

    from ..parameters.files import as_params
    from .controller import steady_frequency
    from .loop import run_loop

    t = np.asarray(load["time_s"], float)
    T = np.asarray(load["T_l_Nm"], float)
    if controller is None:
        f0 = steady_frequency(params, n_T_ref, float(T[0]))
        rec = pd.DataFrame({"time_s": t, "f_s_Hz": f0, "T_l_Nm": T})
        out = run_loop(as_params(params), rec, controller=None).to_dataframe()
    else:
        rec = pd.DataFrame({"time_s": t, "n_T_ref_rpm": n_T_ref, "T_l_Nm": T})
        out = run_loop(as_params(params), rec, controller=controller).to_dataframe()
    changed = np.flatnonzero(np.abs(T - T[0]) > 1e-9 * max(1.0, abs(T[0])))
    t0 = t[changed[0]] if changed.size else t[0]
    after = t >= t0
    err = n_T_ref - out["n_T_rpm"].to_numpy()
    k = int(np.argmax(np.where(after, err, -np.inf)))
    outside = np.flatnonzero(after & (np.abs(err) > band_rpm))
    if outside.size == 0:
        rec_s = 0.0
    elif outside[-1] == t.size - 1:
        rec_s = math.nan
    else:
        rec_s = float(t[outside[-1] + 1] - t0)
    return DisturbanceResponse(float(err[k]), float(t[k]), rec_s, float(err[-1]),
                               float(out["f_s_Hz"].max()), float(band_rpm))  # fmt: skip
