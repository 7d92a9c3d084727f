"""The speed loop as a linear system: plant path, sensor chain, sampling, PI; its figures.

The loop is broken at the PI's output (the commanded f_s).  Around it, at the steady state of
``(f_s, T_l)``:

* the **plant path** ``P(s) = H(s)·G_f(s)·R(s)`` [rpm/Hz]: the inverter's ramp generator
  ``R = 1/(τ_r·s + 1)`` (only with a ramp limit; ``ifmdh_tf.closed_loop.inverter``), the
  linearised plant ``G_f = n_T/f_s`` (``ifmdh_tf.linearize``, engineering units; its
  ``n_T_rpm`` is the reading, a ``sensor_gain`` on it included) and the rest of the
  measured-speed **sensor chain** ``H``: a ``sensor_delay`` (Padé approximant of order
  :data:`PADE_ORDER`);
* a continuous PI's measurement filter ``F(s) = 1/(τ·s + 1)`` (``filter_tau``), as the
  fast path and the python-control twin run it (the filter's state ``y_f`` beside ``x_i``);
* the **PI** ``C(s) = K_p + K_i/s`` [Hz/rpm].  A controller with a ``sample_time`` ``T``
  samples the reading and holds its command (zero-order hold): the plant path is then
  discretised exactly (``control.c2d``, ``"zoh"``), the controller's ``filter_tau`` filters
  the sampled reading, ``y_f[k] = a·y_f[k−1] + (1 − a)·y[k]`` with ``a = exp(−T/τ)``
  (``F(z) = (1 − a)·z/(z − a)``), and the PI is ``C(z) = K_p + K_i·T/(z − 1)`` (the
  integral part updated by forward Euler, ``x_i[k+1] = x_i[k] + K_i·T·e[k]``, the command
  ``u[k] = K_p·e[k] + x_i[k]``), as the sampled controller of the closed-loop fast path
  runs.  A scheduled controller contributes its gains at the operating point.

The loop transfer function is ``L = C·P``; :func:`loop_figures` gives its closed-loop poles,
every gain and phase crossover, the margins (python-control's choice: the phase margin of
the smallest magnitude, the gain margin closest to 0 dB), the peak sensitivity
``Ms = max abs(1/(1 + L))``, ``Mt = max abs(L/(1 + L))`` and the −3 dB bandwidth of ``T``.
:class:`LoopPlant` holds the plant path of one operating point with its frequency response,
so that many PI gains are judged without linearising again.

Examples
--------
>>> import ifmdh_tf
>>> from ifmdh_tf.closed_loop import linear_loop
>>> from ifmdh_tf.closed_loop.controller import Controller
>>> lp = linear_loop.LoopPlant(ifmdh_tf.presets.paper(), 30.0, 100.0)
>>> f = lp.figures(0.003, 0.08)
>>> f.stable, round(f.Ms, 3) > 1
(True, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control as ct
import numpy as np
from scipy import linalg, optimize

from ..errors import ParameterError
from . import inverter

__all__ = [
    "PADE_ORDER",
    "DB_DROP",
    "sample_time_of",
    "measurement_path",
    "plant_path",
    "pi_tf",
    "gains_at",
    "loop_system",
    "LoopFigures",
    "LoopPlant",
    "loop_figures",
]

#: order of the Padé approximant of a sensor delay
PADE_ORDER = 6
#: the bandwidth is where abs(T) first falls this many dB below its DC gain (as ``ct.bandwidth``)
DB_DROP = -3.0


def sample_time_of(ctrl) -> float | None:
    """The controller's sample time [s], or None for a continuous controller.

    Examples
    --------
    >>> from ifmdh_tf.closed_loop import linear_loop
    >>> from ifmdh_tf.closed_loop.controller import Controller
    >>> linear_loop.sample_time_of(Controller(K_p=0.003, K_i=0.08)) is None
    True
    """
    T = getattr(ctrl, "sample_time", None)
    if T is None or T == 0:
        return None
    if not (isinstance(T, (int, float)) and math.isfinite(T) and T > 0):
        raise ParameterError(f"controller 'sample_time' = {T!r} must be > 0 (s)")
    return float(T)


def _sensor_chain(params, ctrl) -> ct.StateSpace:
    """``H(s)``: the n_T reading's delay (Padé).  Its gain and offset are in the linearised
    output already (``n_T_rpm`` of :func:`ifmdh_tf.linearize` is the reading)."""
    H = ct.ss([], [], [], [[1.0]])
    delay = params.effect("sensor_delay")
    if delay is not None and float(delay.values["delay"]) > 0:
        num, den = ct.pade(float(delay.values["delay"]), PADE_ORDER)
        H = ct.series(H, ct.ss(ct.tf(num, den)))
    return H


def _filter(ctrl, T: float | None):
    """The controller's measurement filter: discrete ``(1 − a)·z/(z − a)`` when sampled,
    ``1/(τ·s + 1)`` otherwise (None without a ``filter_tau``)."""
    tau = getattr(ctrl, "filter_tau", None) if ctrl is not None else None
    if not tau:
        return None
    if T is None:
        return ct.ss(ct.tf([1.0], [float(tau), 1.0]))
    a = math.exp(-T / float(tau))
    return ct.ss(ct.tf([1.0 - a, 0.0], [1.0, -a], T))


def measurement_path(params, ctrl) -> ct.StateSpace:
    """``H·F``: the n_T reading's delay (Padé) and a continuous controller's filter
    ``1/(τ·s + 1)``, from the linearised reading ``n_T_rpm`` to what the PI acts on [rpm/rpm].

    Examples
    --------
    >>> import control as ct, ifmdh_tf
    >>> from ifmdh_tf.closed_loop import linear_loop
    >>> from ifmdh_tf.closed_loop.controller import Controller
    >>> M = linear_loop.measurement_path(ifmdh_tf.presets.paper(),
    ...                                  Controller(K_p=0.003, K_i=0.08, filter_tau=0.05))
    >>> M.nstates, float(ct.dcgain(M))
    (1, 1.0)
    """
    if sample_time_of(ctrl) is not None:
        raise ParameterError("measurement_path is the continuous one; a sampled controller's "
                             "loop is plant_path's discretisation")  # fmt: skip
    M = _sensor_chain(params, ctrl)
    F = _filter(ctrl, None)
    return ct.series(M, F) if F is not None else M


def plant_path(params, f_s: float, T_l: float, ctrl=None) -> ct.StateSpace:
    """``P = H·G_f·R`` [rpm/Hz]: what the PI sees, discretised (ZOH) for a sampled ``ctrl``.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop import linear_loop
    >>> P = linear_loop.plant_path(ifmdh_tf.presets.paper(), 30.0, 100.0)
    >>> P.nstates, P.dt
    (7, 0)
    """
    from ..analysis.linearization import linearize
    from ..parameters.files import as_params

    params = as_params(params)
    lin = linearize(params, f_s, T_l, units="engineering")
    P = ct.ss(lin["n_T_rpm", "f_s"])
    inv = params.inverter
    if inv is not None and inv.ramp > 0:
        P = ct.series(ct.ss(ct.tf([1.0], [inverter.TAU_RAMP, 1.0])), P)
    P = ct.series(P, _sensor_chain(params, ctrl))
    T = sample_time_of(ctrl) if ctrl is not None else None
    if T is not None:
        P = ct.c2d(P, T, "zoh")
    F = _filter(ctrl, T)
    if F is not None:
        P = ct.series(P, F)
    return ct.ss(P.A, P.B, P.C, P.D, P.dt, inputs=["f_s"], outputs=["n_T_meas"])


def gains_at(params, ctrl, f_s: float, T_l: float) -> tuple[float, float]:
    """``(K_p, K_i)`` of ``ctrl`` at the operating point: a scheduled controller's gains at
    the steady output speed and supply frequency there, else its fixed gains.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop import linear_loop
    >>> from ifmdh_tf.closed_loop.controller import Controller
    >>> linear_loop.gains_at(ifmdh_tf.presets.paper(), Controller(K_p=0.003, K_i=0.08),
    ...                      30.0, 100.0)
    (0.003, 0.08)
    """
    if getattr(ctrl, "schedule", None) and callable(getattr(ctrl, "gains", None)):
        from ..analysis.steady import steady_state

        n_T = float(steady_state(params, f_s, T_l)["n_T_rpm"])
        K_p, K_i = ctrl.gains(n_T, f_s)
        return float(K_p), float(K_i)
    return float(ctrl.K_p), float(ctrl.K_i)


def pi_tf(K_p: float, K_i: float, dt=None) -> ct.TransferFunction:
    """The PI ``K_p + K_i/s``, or ``K_p + K_i·T/(z − 1)`` with ``dt = T`` [Hz/rpm].

    Examples
    --------
    >>> from ifmdh_tf.closed_loop import linear_loop
    >>> C = linear_loop.pi_tf(0.003, 0.08, 0.01)
    >>> C.dt, [round(float(c), 6) for c in C.num[0][0]]
    (0.01, [0.003, -0.0022])
    """
    if dt:
        return ct.tf([K_p, K_i * dt - K_p], [1.0, -1.0], dt)
    return ct.tf([K_p, K_i], [1.0, 0.0])


def loop_system(params, ctrl, f_s: float, T_l: float) -> ct.StateSpace:
    """The loop transfer function ``L = C·P`` (dimensionless; discrete for a sampled PI).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop import linear_loop
    >>> from ifmdh_tf.closed_loop.controller import Controller
    >>> L = linear_loop.loop_system(ifmdh_tf.presets.paper(), Controller(K_p=0.003, K_i=0.08),
    ...                             30.0, 100.0)
    >>> L.nstates, L.dt
    (8, 0)
    """
    P = plant_path(params, f_s, T_l, ctrl)
    K_p, K_i = gains_at(params, ctrl, f_s, T_l)
    return ct.series(ct.ss(pi_tf(K_p, K_i, P.dt or None)), P)


@dataclass(frozen=True)
class LoopFigures:
    """What an engineer checks of one loop (one PI at one operating point).

    Attributes
    ----------
    K_p, K_i : float
        The PI's gains [Hz/rpm, Hz/(rpm·s)].
    stable : bool
        Every closed-loop pole in the left half plane (inside the unit circle when sampled).
    closed_loop_poles : ndarray of complex
        Every closed-loop pole [rad/s] (both members of a pair); for a sampled loop the
        equivalent ``ln(z)/T`` of its z-plane poles.
    crossovers_rad_s, phase_margins_deg : ndarray
        Every gain crossover (abs(L) = 1) and the phase margin there.
    phase_crossovers_rad_s, gain_margins : ndarray
        Every phase crossover (L real and negative) and the gain margin 1/abs(L) there.
    pm_deg : float
        The phase margin of the smallest magnitude (inf when abs(L) never crosses 1).
    gm, gm_dB : float
        The gain margin closest to 0 dB (inf when the phase never crosses −180°).
    Ms, w_Ms : float
        Peak of abs(S) and where [rad/s]; ``Mt`` the peak of abs(T).
    bandwidth_rad_s : float
        Where abs(T) first falls 3 dB below its DC gain (inf if it never does).
    """

    K_p: float
    K_i: float
    stable: bool
    closed_loop_poles: np.ndarray
    crossovers_rad_s: np.ndarray
    phase_margins_deg: np.ndarray
    phase_crossovers_rad_s: np.ndarray
    gain_margins: np.ndarray
    pm_deg: float
    gm: float
    gm_dB: float
    Ms: float
    w_Ms: float
    Mt: float
    bandwidth_rad_s: float

    @property
    def pm_worst_deg(self) -> float:
        """The phase margin used to judge the loop: −inf when unstable, else ``pm_deg``."""
        return self.pm_deg if self.stable else -math.inf

    def to_dict(self) -> dict:
        """The JSON fields of ``ifmdh tune`` (numbers and lists)."""
        return {
            "K_p": self.K_p, "K_i": self.K_i, "gm_dB": _num(self.gm_dB),
            "pm_deg": _num(self.pm_deg), "Ms": _num(self.Ms),
            "crossovers_rad_s": [float(w) for w in self.crossovers_rad_s],
            "closed_loop_poles": [[float(p.real), float(p.imag)] for p in self.closed_loop_poles],
            "stable": bool(self.stable),
        }  # fmt: skip


def _num(v: float):
    """A float for JSON (inf and NaN as null would lose meaning: kept as floats)."""
    return float(v)


class LoopPlant:
    """The plant path of one operating point, ready to judge many PI gains.

    Parameters
    ----------
    params : Params, str or Mapping
    f_s : float
        Supply frequency [Hz].
    T_l : float
        Load torque [N·m].
    ctrl : Controller, optional
        Supplies the sampling and filter (``sample_time``, ``filter_tau``) when it has them.
    """

    def __init__(self, params, f_s: float, T_l: float, ctrl=None):
        self.f_s, self.T_l = float(f_s), float(T_l)
        self.P = plant_path(params, f_s, T_l, ctrl)
        self.dt = float(self.P.dt) if self.P.dt else None
        self._terms: dict | None = None
        self._modal()
        self.omega = self._grid()
        self.resp = self.response(self.omega)

    def _grid(self) -> np.ndarray:
        """Log grid of frequencies, dense around every lightly damped pole and zero."""
        lam = np.concatenate([self._s_of(np.linalg.eigvals(self.P.A)), self._s_of(_zeros(self.P))])
        lam = lam[np.isfinite(lam)]
        mag = np.abs(lam[np.abs(lam) > 1e-9])
        top = math.pi / self.dt if self.dt else 10.0 * max(float(mag.max(initial=1.0)), 1.0)
        bottom = min(1e-4, 1e-3 * float(mag.min(initial=1.0)))
        parts = [np.geomspace(bottom, top, int(60 * math.log10(top / bottom)) + 2)]
        for p in lam[(lam.imag > 0) & (np.abs(lam) > 0)]:
            z = max(-p.real / abs(p), 1e-6)
            parts.append(p.imag * (1.0 + z * np.linspace(-8.0, 8.0, 33)))
        w = np.unique(np.concatenate(parts))
        w = w[w > 0]
        return w[w < top * (1 - 1e-12)] if self.dt else w

    def add_frequency(self, w: float) -> None:
        """Add the angular frequency ``w`` [rad/s] to the grid (a peak found between points)."""
        if w > 0 and not np.any(self.omega == w):
            k = int(np.searchsorted(self.omega, w))
            self.omega = np.insert(self.omega, k, w)
            self.resp = np.insert(self.resp, k, self.response([w])[0])
            self._terms = None

    def migo_terms(self) -> dict:
        """Real vectors on the grid for the sensitivity bound of a PI affine in its gains:
        ``reP`` = Re P, ``P2`` = abs(P)², ``reb`` = Re b, ``rePb`` = Re(P·conj(b)),
        ``b2`` = abs(b)² with ``b = q·P`` (``q`` the integral part per unit K_i)."""
        if self._terms is None:
            P = self.resp
            b = self.pi(0.0, 1.0, self.omega) * P
            self._terms = {"reP": P.real, "P2": np.abs(P) ** 2, "reb": b.real,
                           "rePb": np.real(P * np.conj(b)), "b2": np.abs(b) ** 2}  # fmt: skip
        return self._terms

    def _s_of(self, z: np.ndarray) -> np.ndarray:
        """s-plane equivalents ``ln(z)/T`` of z-plane roots (s-plane roots unchanged)."""
        z = np.asarray(z, complex)
        if not self.dt:
            return z
        with np.errstate(divide="ignore"):
            return np.log(z) / self.dt

    def _modal(self) -> None:
        """Residues of ``P`` on its (distinct) poles, when the eigenvectors are well
        conditioned: ``P(x) = Σ r_k/(x − λ_k) + D`` is then evaluated without a solve."""
        A, B, C = self.P.A, self.P.B, self.P.C
        self._lam = self._res = None
        if A.shape[0] == 0:
            return
        lam, V = np.linalg.eig(A)
        if np.linalg.cond(V) < 1e6:
            self._lam, self._res = lam, (C @ V)[0] * np.linalg.solve(V, B)[:, 0]

    def response(self, omega) -> np.ndarray:
        """``P`` at ``jω`` (or ``exp(jωT)``) for the angular frequencies ``omega`` [rad/s]."""
        w = np.atleast_1d(np.asarray(omega, float))
        x = np.exp(1j * w * self.dt) if self.dt else 1j * w
        A, B, C, D = self.P.A, self.P.B, self.P.C, self.P.D
        if self._lam is not None:
            return (self._res / (x[:, None] - self._lam)).sum(axis=1) + D[0, 0]
        n = A.shape[0]
        M = x[:, None, None] * np.eye(n)[None] - A[None]
        sol = np.linalg.solve(M, np.broadcast_to(B, (w.size, n, 1)))
        return (C @ sol)[:, 0, 0] + D[0, 0]

    def pi(self, K_p: float, K_i: float, omega) -> np.ndarray:
        """The PI's frequency response at ``omega`` [rad/s]."""
        w = np.asarray(omega, float)
        if self.dt:
            return K_p + K_i * self.dt / (np.exp(1j * w * self.dt) - 1.0)
        return K_p + K_i / (1j * w)

    def loop(self, K_p: float, K_i: float, omega=None) -> np.ndarray:
        """``L = C·P`` at ``omega`` (default: the plant's frequency grid)."""
        if omega is None:
            return self.pi(K_p, K_i, self.omega) * self.resp
        return self.pi(K_p, K_i, omega) * self.response(omega)

    def closed_loop_matrix(self, K_p: float, K_i: float) -> np.ndarray:
        """State matrix of the loop closed with ``u = −C·y`` (states: plant path, x_i)."""
        A, B, C = self.P.A, self.P.B, self.P.C
        ki = K_i * self.dt if self.dt else K_i
        top = np.hstack([A - K_p * B @ C, B])
        bottom = np.hstack([-ki * C, [[1.0 if self.dt else 0.0]]])
        return np.vstack([top, bottom])

    def stable(self, K_p: float, K_i: float) -> bool:
        """Every closed-loop pole strictly stable."""
        lam = np.linalg.eigvals(self.closed_loop_matrix(K_p, K_i))
        if self.dt:
            return bool(np.all(np.abs(lam) < 1.0 - 1e-12))
        return bool(np.all(lam.real < 0.0))

    def ms(self, K_p: float, K_i: float) -> tuple[float, float]:
        """``(Ms, ω)``: the peak of abs(S), refined between grid points."""
        S = 1.0 / np.abs(1.0 + self.loop(K_p, K_i))
        return _peak(lambda x: 1.0 / abs(1.0 + self.loop(K_p, K_i, [x])[0]), self.omega, S)

    def ms_grid(self, K_p: float, K_i: float) -> float:
        """abs(S) peak on the frequency grid (a slight underestimate of Ms; fast)."""
        return float(np.max(1.0 / np.abs(1.0 + self.loop(K_p, K_i))))

    def figures(self, K_p: float, K_i: float) -> LoopFigures:
        """Every figure of the loop with this PI, crossings and peaks refined."""
        return loop_figures(self, K_p, K_i)


def _zeros(P) -> np.ndarray:
    """Transmission zeros of the SISO ``P`` (finite generalized eigenvalues)."""
    n = P.A.shape[0]
    M = np.block([[P.A, P.B], [P.C, P.D]])
    N = np.zeros_like(M)
    N[:n, :n] = np.eye(n)
    with np.errstate(all="ignore"):
        z = linalg.eigvals(M, N)
    return z[np.isfinite(z)]


def _roots(f, w: np.ndarray, vals: np.ndarray) -> np.ndarray:
    """Every root of ``f`` between grid points where ``vals`` changes sign (brentq)."""
    idx = np.flatnonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) < 0)
    out = [optimize.brentq(f, w[i], w[i + 1], xtol=1e-14, rtol=1e-13) for i in idx]
    return np.asarray(out, float)


def _peak(g, w: np.ndarray, vals: np.ndarray) -> tuple[float, float]:
    """Largest value of ``g`` and where: the grid maximum, refined between its neighbours."""
    k = int(np.argmax(vals))
    lo, hi = w[max(k - 1, 0)], w[min(k + 1, w.size - 1)]
    if hi <= lo:
        return float(vals[k]), float(w[k])
    res = optimize.minimize_scalar(lambda u: -g(math.exp(u)), bounds=(math.log(lo), math.log(hi)),
                                   method="bounded", options={"xatol": 1e-12})  # fmt: skip
    if -res.fun >= vals[k]:
        return float(-res.fun), float(math.exp(res.x))
    return float(vals[k]), float(w[k])


def loop_figures(lp: LoopPlant, K_p: float, K_i: float) -> LoopFigures:
    """Poles, crossings, margins, Ms, Mt and bandwidth of the PI ``(K_p, K_i)`` on ``lp``.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop import linear_loop
    >>> lp = linear_loop.LoopPlant(ifmdh_tf.presets.paper(), 30.0, 100.0)
    >>> f = linear_loop.loop_figures(lp, 0.003, 0.08)
    >>> len(f.crossovers_rad_s) >= 1, bool(f.gm > 1)
    (True, True)
    """
    w = lp.omega
    L = lp.loop(K_p, K_i)

    def Lw(x):
        return complex(lp.loop(K_p, K_i, [x])[0])

    wc = _roots(lambda x: math.log(abs(Lw(x))), w, np.log(np.abs(L)))
    pms = np.remainder(np.degrees(np.angle(lp.loop(K_p, K_i, wc))), 360.0) - 180.0
    w180 = _roots(lambda x: Lw(x).imag, w, L.imag)
    if w180.size:
        keep = lp.loop(K_p, K_i, w180).real < 0
        w180 = w180[keep]
    gms = 1.0 / np.abs(lp.loop(K_p, K_i, w180)) if w180.size else np.zeros(0)
    pm = float(pms[np.argmin(np.abs(pms))]) if pms.size else math.inf
    gm = float(gms[np.argmin(np.abs(np.log(gms)))]) if gms.size else math.inf
    Ms, w_Ms = _peak(lambda x: 1.0 / abs(1.0 + Lw(x)), w, 1.0 / np.abs(1.0 + L))
    Tw = np.abs(L / (1.0 + L))
    Mt, _ = _peak(lambda x: abs(Lw(x) / (1.0 + Lw(x))), w, Tw)
    lam = np.linalg.eigvals(lp.closed_loop_matrix(K_p, K_i))
    stable = bool(np.all(np.abs(lam) < 1.0)) if lp.dt else bool(np.all(lam.real < 0))
    poles = lp._s_of(lam)
    poles = poles[np.lexsort((poles.imag, poles.real))]
    return LoopFigures(float(K_p), float(K_i), stable, poles, wc, pms, w180, gms, pm, gm,
                       20 * math.log10(gm) if gm > 0 else -math.inf, Ms, w_Ms, Mt,
                       _bandwidth(lp, K_p, K_i, w, Tw))  # fmt: skip


def _bandwidth(lp: LoopPlant, K_p: float, K_i: float, w, Tw) -> float:
    """First frequency where abs(T) falls :data:`DB_DROP` dB below its DC gain."""
    dc = 1.0 if K_i > 0 else abs(_dc_T(lp, K_p))
    level = dc * 10 ** (DB_DROP / 20)
    below = np.flatnonzero(Tw < level)
    if below.size == 0:
        return math.inf
    k = int(below[0])
    if k == 0:
        return float(w[0])

    def f(x):
        L = complex(lp.loop(K_p, K_i, [x])[0])
        return abs(L / (1.0 + L)) - level

    return float(optimize.brentq(f, w[k - 1], w[k], xtol=1e-14, rtol=1e-13))


def _dc_T(lp: LoopPlant, K_p: float) -> float:
    g = float(np.real(ct.dcgain(lp.P))) * K_p
    return g / (1.0 + g)
