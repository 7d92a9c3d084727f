"""PI tuning that checks what it delivers, at one operating point or over a grid.

Two ways to tune (both on the linear loop of :mod:`ifmdh_tf.closed_loop.linear_loop`, the
ramp generator, the sensor chain and the controller's sampling included):

* **crossover and phase margin**: at ``ω_c`` the plant path is ``P(jω_c) = g·e^{jθ}``; the
  PI supplies ``abs(C) = 1/g`` and the phase ``φ = −180° + φ_m − θ``.  A PI's phase lies
  between that of its integral part (−90°, or −90° − ω_c·T/2 when sampled) and 0°; a ``φ``
  below that range is clamped to it (a pure integral action, which gives *more* phase margin
  than asked), one above it cannot be reached.
* **largest integral gain under a sensitivity bound** (MIGO-like): maximise ``K_i`` subject to
  ``Ms ≤ max_sensitivity``, over a grid of ``K_p`` refined by a bounded scalar search.  For
  fixed ``K_p`` the loop is affine in ``K_i``, so on every frequency of the grid the largest
  ``K_i`` with ``abs(1 + L) ≥ 1/Ms`` is a root of a quadratic; the least over the frequencies
  (and over the grid of operating points) is exact on the frequency grid, which the peak's
  refinement then tightens.

Either way the achieved loop is then computed at every point (closed-loop poles, every gain
crossover, GM, PM, Ms) and the design is **refused** (ParameterError, one line) when a point
is unstable, its phase margin falls more than :data:`PM_TOLERANCE` short of the target or its
Ms exceeds the target; the message names the worst point and the best figures within reach.

Examples
--------
>>> import ifmdh_tf
>>> from ifmdh_tf.closed_loop import tuning
>>> t = tuning.tune(ifmdh_tf.presets.paper(), 30.0, 100.0, max_sensitivity=1.4)
>>> round(t.figures.Ms, 6) <= 1.4, t.figures.stable
(True, True)
"""

from __future__ import annotations

import itertools
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import optimize

from ..errors import ParameterError
from ..parameters.grid import INPUTS, check_grid_key, grid_axis
from .controller import Controller
from .linear_loop import LoopFigures, LoopPlant

__all__ = ["PM_TOLERANCE", "Tuning", "tune", "grid_points", "load_grid"]

#: how far [deg] the achieved phase margin may fall short of the target
PM_TOLERANCE = 2.0
#: a crossover design without an Ms target warns when its loop's Ms exceeds this
MS_WARN = 2.0


@dataclass(frozen=True)
class Tuning:
    """A tuned PI and the figures of its loop at the worst point of the grid.

    Attributes
    ----------
    controller : Controller
    figures : LoopFigures
        The loop at ``worst`` (the point with the least phase margin, or the largest Ms when
        tuned by sensitivity).
    worst : dict
        Where: ``f_s`` [Hz], ``T_l`` [N·m] and the grid's parameter keys.
    points : int
        Operating points the design was checked at.
    """

    controller: Controller
    figures: LoopFigures
    worst: dict
    points: int

    def to_dict(self) -> dict:
        """The JSON of ``ifmdh tune``."""
        return {**self.figures.to_dict(), "worst": dict(self.worst)}

    def __repr__(self):
        f = self.figures
        return (f"<Tuning K_p={f.K_p:.4g} Hz/rpm, K_i={f.K_i:.4g} Hz/(rpm·s): worst of "
                f"{self.points} at {_where(self.worst)}: PM {f.pm_deg:.3g}°, GM {f.gm_dB:.3g} dB, "
                f"Ms {f.Ms:.3g}>")  # fmt: skip


# -- the grid ----------------------------------------------------------------------------------
def load_grid(path) -> dict:
    """The ``[grid]`` table of a TOML file (``tune --over``), read and checked.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from ifmdh_tf.closed_loop import tuning
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "g.toml"
    >>> _ = f.write_text("[grid]\\nT_l = [50.0, 100.0]\\n")
    >>> tuning.load_grid(f)
    {'T_l': [50.0, 100.0]}
    """
    p = Path(path)
    if not p.is_file():
        raise ParameterError(f"grid file '{p}' not found")
    try:
        with p.open("rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"grid file '{p}' is not valid TOML: {exc}") from None
    extra = sorted(set(data) - {"grid"})
    if extra or not isinstance(data.get("grid"), dict):
        what = f"unknown section '[{extra[0]}]'" if extra else "no '[grid]' table"
        raise ParameterError(f"{p}: {what} (a grid file holds one [grid] table)")
    return data["grid"]


def grid_points(params, f_s: float, T_l: float, over=None) -> list[tuple]:
    """``[(params_k, f_s_k, T_l_k, where_k), ...]``: every point of ``over`` (or the one point).

    ``over`` is a ``[grid]`` table (dict) or a path to a TOML file holding one; an input it
    does not grid keeps the value given.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop import tuning
    >>> pts = tuning.grid_points(ifmdh_tf.presets.paper(), 30.0, 100.0,
    ...                          {"T_l": [50.0, 100.0], "reducer.ratio": [1.0, 2.0]})
    >>> [w for *_, w in pts][-1]
    {'f_s': 30.0, 'T_l': 100.0, 'reducer.ratio': 2.0}
    """
    from ..parameters.files import as_params

    params = as_params(params)
    if over is None:
        return [(params, float(f_s), float(T_l), {"f_s": float(f_s), "T_l": float(T_l)})]
    table = load_grid(over) if isinstance(over, (str, Path)) else over
    if not isinstance(table, dict) or not table:
        raise ParameterError("over: expected a non-empty [grid] table (f_s, T_l, parameter keys)")
    axes = {}
    for k, spec in table.items():
        check_grid_key("over", k)
        axes[k] = grid_axis("over", k, spec)
        if k == "f_s" and np.any(axes[k] <= 0):
            raise ParameterError("over: 'f_s' values must be positive frequencies [Hz]")
    out = []
    for combo in itertools.product(*axes.values()):
        point = dict(zip(axes, (float(v) for v in combo), strict=True))
        keys = {k: v for k, v in point.items() if k not in INPUTS}
        try:
            p = params.replace(keys) if keys else params
        except ParameterError as exc:
            raise ParameterError(f"over: {exc}") from None
        fs, tl = point.get("f_s", float(f_s)), point.get("T_l", float(T_l))
        out.append((p, fs, tl, {"f_s": fs, "T_l": tl, **keys}))
    return out


def _where(w: dict) -> str:
    parts = [f"f_s = {w['f_s']:g} Hz", f"T_l = {w['T_l']:g} N·m"]
    parts += [f"{k} = {v:g}" for k, v in w.items() if k not in INPUTS]
    return ", ".join(parts)


# -- quick judgements on the frequency grid ----------------------------------------------------
def _quick_pm(lp: LoopPlant, K_p: float, K_i: float) -> float:
    """Phase margin (python-control's choice) from the grid, −inf when unstable."""
    if not lp.stable(K_p, K_i):
        return -math.inf
    L = lp.loop(K_p, K_i)
    lm = np.log(np.abs(L))
    idx = np.flatnonzero(np.sign(lm[:-1]) * np.sign(lm[1:]) < 0)
    if idx.size == 0:
        return math.inf
    t = lm[idx] / (lm[idx] - lm[idx + 1])
    Lc = L[idx] + t * (L[idx + 1] - L[idx])
    pms = np.remainder(np.degrees(np.angle(Lc)), 360.0) - 180.0
    return float(pms[np.argmin(np.abs(pms))])


def _meets(plants, K_p, K_i, pm_target, ms_target) -> bool:
    for lp in plants:
        if _quick_pm(lp, K_p, K_i) < pm_target - PM_TOLERANCE:
            return False
        if ms_target is not None and lp.ms_grid(K_p, K_i) > ms_target:
            return False
    return True


def _worst_pm(plants, K_p, K_i) -> float:
    return min(_quick_pm(lp, K_p, K_i) for lp in plants)


# -- placement of a crossover ------------------------------------------------------------------
def _phase_range(lp: LoopPlant, wc: float) -> float:
    """The least phase [deg] a PI reaches at ``wc`` (its integral part's)."""
    return float(np.degrees(np.angle(lp.pi(0.0, 1.0, wc))))


def place(lp: LoopPlant, wc: float, phi_deg: float) -> tuple[float, float]:
    """``(K_p, K_i)`` with ``C(jω_c) = e^{jφ}/abs(P(jω_c))`` (φ within the PI's range)."""
    g = abs(complex(lp.response([wc])[0]))
    q = complex(lp.pi(0.0, 1.0, wc))  # the integral part per unit K_i
    phi = math.radians(phi_deg)
    K_i = math.sin(phi) / (g * q.imag)
    K_p = math.cos(phi) / g - K_i * q.real
    if K_p < 1e-9 * abs(K_i) * abs(q):  # the clamp at the integral part's phase: pure integral
        K_p = 0.0
    return max(K_p, 0.0), max(K_i, 0.0)


def _phi_for(lp: LoopPlant, wc: float, pm: float) -> tuple[float, float, float]:
    """(needed φ, least φ a PI reaches, ∠P(jω_c)) [deg] for ``pm`` at ``wc``."""
    theta = math.degrees(np.angle(complex(lp.response([wc])[0])))
    need = (-180.0 + pm - theta + 180.0) % 360.0 - 180.0
    return need, _phase_range(lp, wc), theta


def _crossover_design(plants, nominal, wc, pm, ms):
    need, lo, theta = _phi_for(nominal, wc, pm)
    if need > 1e-9:
        most = (theta + 360.0) % 360.0 - 180.0  # 180° + ∠P, wrapped to [−180°, 180°)
        raise ParameterError(
            f"a PI cannot give {pm:g}° phase margin at {wc:g} rad/s: the plant path's phase "
            f"there is {theta:.1f}°, so the most a PI gives is {most:.1f}° (with no "
            f"integral action){_reach(plants, nominal, wc, pm, ms)}"
        )
    return place(nominal, wc, max(need, lo))


def _reach(plants, nominal, wc, pm, ms) -> str:
    """``"; PM target met up to ω_c ≈ x rad/s (K_p, K_i)"``: the best crossover in reach, with
    Ms at most the target (or :data:`MS_WARN` without one)."""
    bound = ms if ms is not None else MS_WARN
    for k in range(1, 81):
        w = wc * 10 ** (-k / 20)
        need, lo, _theta = _phi_for(nominal, w, pm)
        if need > 0:
            continue
        K_p, K_i = place(nominal, w, max(need, lo))
        if K_i > 0 and _meets(plants, K_p, K_i, pm, bound):
            return (f"; {pm:g}° with Ms ≤ {bound:g} is met with the crossover at up to about "
                    f"{w:.3g} rad/s (K_p = {K_p:.4g}, K_i = {K_i:.4g})")  # fmt: skip
    return f"; no crossover down to 1/10^4 of that meets it with Ms ≤ {bound:g}"


def _best_at(plants, nominal, wc, pm) -> str:
    """The best worst-case phase margin a PI reaches with its crossover at ``wc``."""
    lo = _phase_range(nominal, wc)
    need = _phi_for(nominal, wc, pm)[0]
    best = (-math.inf, 0.0, 0.0)
    for phi in np.append(np.linspace(lo, 0.0, 19), [min(max(need, lo), 0.0)]):
        K_p, K_i = place(nominal, wc, float(phi))
        if K_i > 0:
            best = max(best, (_worst_pm(plants, K_p, K_i), K_p, K_i))
    if not math.isfinite(best[0]):
        return f"; no PI with its crossover at {wc:g} rad/s gives a stable loop"
    return (f"; the best a PI does with its crossover at {wc:g} rad/s is about PM {best[0]:.3g}° "
            f"(K_p = {best[1]:.4g}, K_i = {best[2]:.4g})")  # fmt: skip


# -- the largest integral gain under a sensitivity bound --------------------------------------
def _ki_max(lp: LoopPlant, K_p: float, r: float) -> float:
    """Largest K_i ≥ 0 with abs(1 + L) ≥ r on the whole frequency grid (L affine in K_i).

    With ``a = 1 + K_p·P`` and ``b = q·P`` (``q`` the integral part per unit K_i),
    ``abs(a + k·b)² = r²`` is the quadratic ``abs(b)²·k² + 2·Re(a·conj(b))·k + abs(a)² − r²``.
    """
    c = lp.migo_terms()
    a2 = 1.0 + 2.0 * K_p * c["reP"] + K_p**2 * c["P2"]
    if np.any(a2 < r**2):
        return 0.0
    B = 2.0 * (c["reb"] + K_p * c["rePb"])
    C = a2 - r**2
    disc = B**2 - 4.0 * c["b2"] * C
    ok = (disc >= 0) & (B < 0)
    if not np.any(ok):
        return math.inf
    return float(np.min((-B[ok] - np.sqrt(disc[ok])) / (2.0 * c["b2"][ok])))


def _kp_max(lp: LoopPlant, r: float) -> float:
    """Largest K_p with abs(1 + K_p·P) ≥ r on the grid (the P-only bound)."""
    P = lp.resp
    A, B, C = np.abs(P) ** 2, 2.0 * P.real, 1.0 - r**2
    disc = B**2 - 4 * A * C
    ok = (disc >= 0) & (B < 0)
    return float(np.min((-B[ok] - np.sqrt(disc[ok])) / (2 * A[ok]))) if np.any(ok) else math.inf


def _migo(plants, ms: float) -> tuple[float, float]:
    r = 1.0 / ms
    kp_hi = min(_kp_max(lp, r) for lp in plants)
    if not math.isfinite(kp_hi):
        kp_hi = 10.0 / min(abs(complex(lp.resp[0])) for lp in plants)

    def ki(kp: float) -> float:
        return min(_ki_max(lp, kp, r) for lp in plants)

    grid = np.linspace(0.0, kp_hi * (1 - 1e-9), 21)
    vals = np.array([ki(k) for k in grid])
    j = int(np.argmax(vals))
    lo, hi = grid[max(j - 1, 0)], grid[min(j + 1, grid.size - 1)]
    res = optimize.minimize_scalar(lambda k: -ki(k), bounds=(lo, hi), method="bounded",
                                   options={"xatol": 1e-9 * max(kp_hi, 1e-12)})  # fmt: skip
    K_p, K_i = (float(res.x), -float(res.fun)) if -res.fun >= vals[j] else (grid[j], vals[j])
    if not math.isfinite(K_i) or K_i <= 0:
        raise ParameterError(
            f"no integral gain is bounded by Ms ≤ {ms:g} here (largest K_i found: {K_i:g}); "
            "the loop's frequency response never approaches −1"
        )
    return float(K_p), float(K_i)


def _migo_refined(plants, ms: float) -> tuple[float, float]:
    """MIGO, then each peak of abs(S) found between grid points added to the grid, with a
    fan of neighbours (a broad peak moves as the gains change)."""
    for _ in range(8):
        K_p, K_i = _migo(plants, ms)
        worse = False
        for lp in plants:
            peak, w = lp.ms(K_p, K_i)
            if peak > ms * (1 + 1e-9):
                for x in w * (1.0 + np.array([0.0, -1, 1, -3, 3, -10, 10]) * 1e-3):
                    lp.add_frequency(float(x))
                worse = True
        if not worse:
            return K_p, K_i
    return K_p, _ki_within(plants, K_p, K_i, ms)


def _ki_within(plants, K_p: float, K_i: float, ms: float) -> float:
    """``K_i`` lowered (bisection, K_p fixed) until no plant's refined Ms exceeds ``ms``:
    the last sliver a slowly moving peak leaves after the grid's refinement."""

    def over(k):
        return max(lp.ms(K_p, k)[0] for lp in plants) > ms * (1 + 1e-9)

    if not over(K_i):
        return K_i
    lo, hi = K_i * (1 - 1e-3), K_i
    while over(lo) and lo > 1e-6 * K_i:
        lo, hi = lo * (1 - 1e-2), lo
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if over(mid) else (mid, hi)
    return lo


# -- the public entry -------------------------------------------------------------------------
def tune(params, f_s: float, T_l: float, *, crossover: float | None = None,
         phase_margin: float | None = None, max_sensitivity: float | None = None, over=None,
         anti_windup: str = "clamp", T_t: float | None = None, feedforward: bool = False,
         template=None) -> Tuning:  # fmt: skip
    """Tune the PI and check the loop it gives; see the module's description.

    Parameters
    ----------
    params : Params, str or Mapping
    f_s, T_l : float
        The design point [Hz, N·m] (where a crossover is placed).
    crossover, phase_margin : float, optional
        Gain-crossover angular frequency [rad/s] and the least phase margin [deg] (together).
    max_sensitivity : float, optional
        Largest allowed Ms (> 1); alone: the largest K_i that keeps it; with a crossover: a
        further check.
    over : dict or path, optional
        A ``[grid]`` table (or a TOML file with one) of ``f_s``, ``T_l`` and dotted parameter
        keys; the worst point must meet the targets.
    anti_windup, T_t, feedforward
        Passed to the ``Controller``.
    template : Controller, optional
        A controller whose sampling (``sample_time``) and filter (``filter_tau``) the loop
        includes; the tuned controller keeps them.

    Raises
    ------
    ParameterError
        Targets missing or out of range; a loop that is unstable or misses a target at some
        point (the message names it and the best figures within reach).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop import tuning
    >>> t = tuning.tune(ifmdh_tf.presets.paper(), 30.0, 100.0, crossover=2.0, phase_margin=85.0)
    >>> round(t.figures.pm_deg, 6), [round(float(w), 6) for w in t.figures.crossovers_rad_s]
    (85.0, [2.0])
    """
    _check_targets(crossover, phase_margin, max_sensitivity)
    points = grid_points(params, f_s, T_l, over)
    plants = [LoopPlant(p, fs, tl, template) for p, fs, tl, _w in points]
    nominal = plants[0] if over is None else LoopPlant(params, f_s, T_l, template)
    if crossover is not None:
        K_p, K_i = _crossover_design(plants, nominal, crossover, phase_margin, max_sensitivity)
    else:
        K_p, K_i = _migo_refined(plants, float(max_sensitivity))  # type: ignore[arg-type]
    figs = [lp.figures(K_p, K_i) for lp in plants]
    k = _worst_index(figs, max_sensitivity if crossover is None else None)
    _verdict(figs[k], points[k][3], plants, nominal, crossover, phase_margin, max_sensitivity)
    if max_sensitivity is None:
        _warn_fragile(figs, points)
    extra = {}
    if template is not None:
        extra = {k: getattr(template, k) for k in ("sample_time", "filter_tau")
                 if getattr(template, k, None) is not None}  # fmt: skip
    cls = type(template) if template is not None else Controller
    ctrl = cls(K_p=K_p, K_i=K_i, anti_windup=anti_windup, T_t=T_t, feedforward=feedforward,
               **extra)  # fmt: skip
    return Tuning(ctrl, figs[k], points[k][3], len(points))


def _warn_fragile(figs, points) -> None:
    """An IfmdhWarning when a loop that meets its phase margin comes close to −1 elsewhere."""
    import warnings

    from ..errors import IfmdhWarning

    i = max(range(len(figs)), key=lambda j: figs[j].Ms)
    f = figs[i]
    if f.Ms > MS_WARN:
        warnings.warn(
            f"the tuned loop meets its phase margin but comes close to instability at "
            f"{_where(points[i][3])}: Ms {f.Ms:.3g}, GM {f.gm_dB:.3g} dB (give a "
            f"max_sensitivity, e.g. {MS_WARN:g}, to bound it)",
            IfmdhWarning,
            stacklevel=3,
        )


def _check_targets(crossover, phase_margin, max_sensitivity) -> None:
    if crossover is None and phase_margin is None and max_sensitivity is None:
        raise ParameterError("give a crossover [rad/s] and a phase_margin [deg], "
                             "or a max_sensitivity")  # fmt: skip
    if (crossover is None) != (phase_margin is None):
        raise ParameterError("crossover [rad/s] and phase_margin [deg] go together")
    if crossover is not None and not (math.isfinite(crossover) and crossover > 0
                                      and 0 < phase_margin < 180):  # fmt: skip
        raise ParameterError("crossover must be > 0 rad/s and phase_margin in (0, 180) degrees")
    if max_sensitivity is not None and not (math.isfinite(max_sensitivity)
                                            and max_sensitivity > 1):  # fmt: skip
        raise ParameterError(
            f"max_sensitivity = {max_sensitivity!r} must be > 1 (no feedback loop has "
            "abs(S) ≤ 1 at every frequency)"
        )


def _worst_index(figs, ms_first) -> int:
    """The point that decides: unstable first, then the largest Ms (sensitivity designs) or
    the least phase margin."""
    if ms_first is not None:
        return max(range(len(figs)), key=lambda i: (not figs[i].stable, figs[i].Ms))
    return min(range(len(figs)), key=lambda i: (figs[i].stable, figs[i].pm_deg, -figs[i].Ms))


def _verdict(f: LoopFigures, where, plants, nominal, wc, pm, ms) -> None:
    """Refuse the design when the worst point fails a target."""
    got = (f"(PM {f.pm_deg:.3g}°, GM {f.gm_dB:.3g} dB, Ms {f.Ms:.3g}, "
           f"K_p = {f.K_p:.4g}, K_i = {f.K_i:.4g})")  # fmt: skip
    what = None
    if not f.stable:
        what = "an unstable loop"
    elif pm is not None and f.pm_deg < pm - PM_TOLERANCE:
        what = f"{f.pm_deg:.3g}° phase margin, short of {pm:g}°"
    elif ms is not None and f.Ms > ms * (1 + 1e-9):
        what = f"Ms {f.Ms:.4g}, above {ms:g}"
    if what is None:
        return
    if wc is not None:
        hint = _best_at(plants, nominal, wc, pm) + _reach(plants, nominal, wc, pm, ms)
        target = f"a PI with its crossover at {wc:g} rad/s and {pm:g}° phase margin"
    else:
        hint = ""
        target = f"the PI for Ms ≤ {ms:g}"
    raise ParameterError(f"{target} gives {what} at {_where(where)} {got}{hint}")
