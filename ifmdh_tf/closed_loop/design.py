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
>>> c = design.tune_pi(p, 30.0, 100.0, crossover=2.0, phase_margin=85.0)
>>> m = design.margins(p, c, 30.0, 100.0)
>>> round(m.phase_margin_deg, 6), round(m.crossover_rad_s, 6)
(85.0, 2.0)
"""

from __future__ import annotations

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
from .linear_loop import LoopFigures, LoopPlant, gains_at, loop_system, measurement_path

__all__ = [
    "plant_speed",
    "controller_tf",
    "loop_transfer",
    "LoopMargins",
    "margins",
    "margins_of",
    "tune_pi",
    "Sensitivity",
    "sensitivity",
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
    """Loop transfer function ``L = C·P`` (dimensionless, state space).

    ``P`` is the plant path of :mod:`ifmdh_tf.closed_loop.linear_loop`: the ramp generator,
    the plant and the measured-speed sensor chain; a controller with a ``sample_time`` gives
    the discrete-time loop of the sampled PI and the zero-order-held plant path.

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
    return loop_system(params, load_controller(ctrl), f_s, T_l)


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

    The loop of :func:`loop_transfer`: for a sampled controller the exact sampled loop
    (the zero-order hold's delay and the discrete PI included).  The crossings are found on
    the loop's own frequency grid and refined by root finding
    (:func:`ifmdh_tf.closed_loop.linear_loop.loop_figures`); the margins reported are those
    python-control's ``stability_margins`` chooses (the phase margin of the smallest
    magnitude, the gain margin closest to 0 dB).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop import design
    >>> from ifmdh_tf.closed_loop.controller import Controller
    >>> m = design.margins(ifmdh_tf.presets.paper(), Controller(K_p=0.003, K_i=0.08), 30.0, 100.0)
    >>> m.stable, bool(m.phase_margin_deg > 30)
    (True, True)
    """
    ctrl = load_controller(ctrl)
    f = LoopPlant(params, f_s, T_l, ctrl).figures(*gains_at(params, ctrl, f_s, T_l))
    return margins_of(f, f_s, T_l)


def margins_of(f: LoopFigures, f_s: float, T_l: float) -> LoopMargins:
    """The :class:`LoopMargins` of a loop's figures (at the operating point ``f_s``, ``T_l``).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop import design
    >>> from ifmdh_tf.closed_loop.linear_loop import LoopPlant
    >>> f = LoopPlant(ifmdh_tf.presets.paper(), 30.0, 100.0).figures(0.003, 0.08)
    >>> round(design.margins_of(f, 30.0, 100.0).crossover_rad_s, 3)
    2.042
    """
    pms, gms = np.asarray(f.phase_margins_deg), np.asarray(f.gain_margins)
    wgc = float(f.crossovers_rad_s[int(np.argmin(np.abs(pms)))]) if pms.size else math.nan
    wpc = (float(f.phase_crossovers_rad_s[int(np.argmin(np.abs(np.log(gms))))])
           if gms.size else math.nan)  # fmt: skip
    return LoopMargins(float(f_s), float(T_l), float(f.gm), float(f.gm_dB), float(f.pm_deg),
                       wgc, wpc, bool(f.stable))  # fmt: skip


def tune_pi(params, f_s: float, T_l: float, *, crossover: float | None = None,
            phase_margin: float | None = None, anti_windup: str = "clamp",
            T_t: float | None = None, feedforward: bool = False,
            max_sensitivity: float | None = None, over=None) -> Controller:  # fmt: skip
    """A PI whose loop is checked: crossover and phase margin, or the largest K_i under an Ms.

    With ``crossover`` [rad/s] and ``phase_margin`` [deg] the PI places the gain crossover
    there with that phase margin: at ``ω_c`` the plant has ``G(jω_c) = g·e^{jθ}`` and the PI
    supplies ``abs(C) = 1/g`` and ``∠C = −180° + φ_m − θ`` (``K_p = cos∠C/g``,
    ``K_i = −ω_c·sin∠C/g``); a ``∠C`` below −90° is clamped to it (pure integral action,
    more phase margin than asked).  With ``max_sensitivity`` alone: the largest ``K_i`` whose
    loop keeps ``Ms`` at most that.  The loop the gains give is then computed (every
    crossover, GM, PM, Ms, the closed-loop poles; ramp generator, sensor chain and sampling
    included) and the design refused when it misses (:func:`ifmdh_tf.closed_loop.tuning.tune`,
    whose result also carries the figures).

    Parameters
    ----------
    params : Params, str or Mapping
    f_s, T_l : float
        Design point [Hz, N·m].
    crossover : float, optional
        Gain-crossover angular frequency [rad/s] (with ``phase_margin``).
    phase_margin : float, optional
        The least phase margin [deg]; up to 2° short is accepted.
    anti_windup, T_t, feedforward
        As in :class:`~ifmdh_tf.closed_loop.controller.Controller`.
    max_sensitivity : float, optional
        Largest allowed peak of abs(S) (> 1).
    over : dict or path, optional
        A ``[grid]`` of ``f_s``, ``T_l`` and dotted parameter keys (or a TOML file with one):
        the worst point of it must meet the targets.

    Raises
    ------
    ParameterError
        An unstable loop, a phase margin short of the target or an Ms above it, at the
        design point or at a point of ``over`` (the message names it and the best figures in
        reach).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop import design
    >>> p = ifmdh_tf.presets.paper()
    >>> c = design.tune_pi(p, 30.0, 100.0, max_sensitivity=1.4)
    >>> round(design.sensitivity(p, c, 30.0, 100.0).Ms, 6)
    1.4
    """
    from .tuning import tune

    return tune(params, f_s, T_l, crossover=crossover, phase_margin=phase_margin,
                max_sensitivity=max_sensitivity, over=over, anti_windup=anti_windup, T_t=T_t,
                feedforward=feedforward).controller  # fmt: skip


@dataclass(frozen=True)
class Sensitivity:
    """Sensitivity ``S = 1/(1 + L)`` and complementary sensitivity ``T = L/(1 + L)``.

    Attributes
    ----------
    S, T : control.StateSpace
        The two closed-loop systems (discrete-time for a sampled controller).
    Ms, Mt : float
        Their peaks over frequency.
    bandwidth_rad_s : float
        Where abs(T) first falls 3 dB below its DC gain [rad/s].
    figures : LoopFigures
        Every figure of the loop (poles, crossovers, margins).
    """

    S: ct.StateSpace
    T: ct.StateSpace
    Ms: float
    Mt: float
    bandwidth_rad_s: float
    figures: LoopFigures

    def __repr__(self):
        return (f"<Sensitivity Ms {self.Ms:.4g}, Mt {self.Mt:.4g}, bandwidth "
                f"{self.bandwidth_rad_s:.4g} rad/s>")  # fmt: skip

    def plot(self, ax=None, omega=None):
        """abs(S) and abs(T) [dB] over ω [rad/s]; returns the Figure."""
        from ..support.plotting import new_figure

        fig, axes = new_figure(1, 1, ax=ax, figsize=(7.0, 4.0))
        ax = axes[0, 0]
        w = np.asarray(omega, float) if omega is not None else _omega_for(self)
        for sys, label in ((self.S, "S"), (self.T, "T")):
            resp = sys.frequency_response(w)
            ax.semilogx(w, 20 * np.log10(np.abs(np.ravel(resp.complex))), label=label)
        ax.axhline(20 * math.log10(self.Ms), ls=":", lw=0.8, color="k")
        ax.set_xlabel("ω [rad/s]")
        ax.set_ylabel("magnitude [dB]")
        ax.set_title(f"Ms = {self.Ms:.3g}, Mt = {self.Mt:.3g}, "
                     f"bandwidth {self.bandwidth_rad_s:.3g} rad/s")  # fmt: skip
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        return fig


def _omega_for(res: Sensitivity) -> np.ndarray:
    top = math.pi / res.S.dt if res.S.isdtime(strict=True) else 1e4
    return np.geomspace(1e-2, top * (1 - 1e-9), 600)


def sensitivity(params, ctrl, f_s: float, T_l: float) -> Sensitivity:
    """``S`` and ``T`` of the speed loop at the steady state of (f_s, T_l), with Ms, Mt and
    the bandwidth.

    Examples
    --------
    >>> import control as ct, ifmdh_tf
    >>> from ifmdh_tf.closed_loop import design
    >>> from ifmdh_tf.closed_loop.controller import Controller
    >>> r = design.sensitivity(ifmdh_tf.presets.paper(), Controller(K_p=0.003, K_i=0.08),
    ...                        30.0, 100.0)
    >>> round(r.Ms, 4), round(float(ct.dcgain(r.T)), 9)
    (1.4686, 1.0)
    """
    ctrl = load_controller(ctrl)
    L = loop_transfer(params, ctrl, f_s, T_l)
    S = ct.feedback(ct.ss([], [], [], [[1.0]], L.dt), L)
    T = ct.feedback(L, 1)
    f = LoopPlant(params, f_s, T_l, ctrl).figures(*gains_at(params, ctrl, f_s, T_l))
    return Sensitivity(S, T, f.Ms, f.Mt, f.bandwidth_rad_s, f)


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
    # f_s = −C·R·H·F·n_T on the two-input plant (both inputs share its states): the PI acts
    # on the reading (sensor chain) through its measurement filter
    ctrl = fixed_gains(params, ctrl, f_s, T_l)
    Cs = ct.series(measurement_path(params, ctrl), ct.ss(controller_tf(params, ctrl)))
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
