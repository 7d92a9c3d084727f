"""Calibration of the presets' open parameters to the paper's Section 6.3.2 numbers.

The paper prints most parameters (Tables 1-3) but not the e-motor's equivalent
circuit, the combiner-box ratio ``i_d`` and a few hydraulic details.  What it
does report is the result of its Section 6.3.2 simulation at 27.74 Hz: the
output speed drop against the ideal speed (:ref:`model-stiffness`, ``ω_ideal =
ω_sync·i_d·i_h·i_l``) is nearly 48 rpm at 0 N·m for both motors, and 262 rpm
(E-motor1) / 243 rpm (E-motor2) at 200 N·m, with both motors having the same
breakdown torque.

:func:`calibrate` fits open parameters to these four numbers by nonlinear least
squares (:func:`scipy.optimize.least_squares` on :func:`ifmdh_tf.steady_state`,
in log coordinates).  The default fit is

* ``drive.i_d``, shared by both motors (it is the bench's gearbox, not the motor):
  it sets the no-load drop, which is mostly the Table 1 speed losses, i.e.
  proportional to the speed;
* ``motor.R_r`` per motor: it sets the slip, hence the extra drop under load.
  Eq. (1)'s breakdown torque does not depend on ``R_r``, so the two motors keep the
  same breakdown torque (``R_s`` and the reactances are shared).

Only parameters the paper leaves open may be fitted (source ``assumed`` or
``calibrated`` in :mod:`ifmdh_tf.parameters.presets`); the fitted values, the targets and
the residuals are recorded in the presets' provenance.

Examples
--------
>>> from ifmdh_tf import presets
>>> from ifmdh_tf.paper import calibrate
>>> d = calibrate.speed_drop(presets.e_motor1(), 27.74, [0.0, 200.0])
>>> [round(float(v)) for v in d]
[49, 262]
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ParameterError, deprecated_alias

__all__ = ["Target", "TARGETS", "F_S", "TOLERANCE_RPM", "DEFAULT_FIT", "speed_drop",
           "uncalibrated", "calibrate", "CalibrationResult"]  # fmt: skip

#: Section 6.3.2 supply frequency [Hz]
F_S = 27.74
#: acceptance band of the issue [rpm]
TOLERANCE_RPM = 5.0


@dataclass(frozen=True)
class Target:
    """One reported number: the output drop against the ideal speed [rpm] at a load [N·m].

    Attributes
    ----------
    preset : str
        Preset the number belongs to (``e_motor1``, ``e_motor2``).
    T_l : float
        Load torque [N·m].
    drop_rpm : float
        Reported drop ω_ideal − ω_T at :data:`F_S` [rpm].
    source : str
        Where the paper reports it.

    Examples
    --------
    >>> from ifmdh_tf import presets
    >>> from ifmdh_tf.paper.calibrate import F_S, Target, speed_drop
    >>> t = Target("e_motor2", 200.0, 243.0)
    >>> t.source
    'Section 6.3.2 / Figure 10b'
    >>> got = float(speed_drop(presets.get(t.preset), F_S, t.T_l)[0])
    >>> round(got - t.drop_rpm, 2)                       # residual of the calibrated preset
    0.03
    """

    preset: str
    T_l: float
    drop_rpm: float
    source: str = "Section 6.3.2 / Figure 10b"


#: the output-speed drops of Section 6.3.2 the presets are calibrated to
TARGETS = (
    Target("e_motor1", 0.0, 48.0),
    Target("e_motor1", 200.0, 262.0),
    Target("e_motor2", 0.0, 48.0),
    Target("e_motor2", 200.0, 243.0),
)
#: parameters fitted by default: "shared" ones apply to every preset of the targets
DEFAULT_FIT = {"shared": ("drive.i_d",), "e_motor1": ("motor.R_r",), "e_motor2": ("motor.R_r",)}


def speed_drop(params, f_s, T_l):
    """Output speed drop against the ideal speed, ω_ideal − ω_T [rpm] (vectorised over T_l).

    ``ω_ideal = ω_sync·i_d·(D_p/D_m)/r`` (paper Eq. (21), :ref:`model-stiffness`).
    NaN where there is
    no steady state.

    Parameters
    ----------
    params : Params
    f_s : float
        Supply frequency [Hz].
    T_l : float or array_like
        Load torque(s) [N·m].

    Returns
    -------
    ndarray
        Drop [rpm], 1-D, one value per load.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf import presets
    >>> from ifmdh_tf.paper.calibrate import speed_drop
    >>> p = presets.e_motor2()
    >>> speed_drop(p, 27.74, [0.0, 200.0]).round(1).tolist()     # paper: 48 and 243 rpm
    [47.5, 243.0]
    >>> n_ideal = 60 * 27.74 / p.motor.pole_pairs * p.drive.i_d * p.pump.D_p / (
    ...     p.hydraulic_motor.D_m * p.reducer.ratio)               # Eq. (21) [rpm]
    >>> n_T = ifmdh_tf.steady_state(p, 27.74, 200.0)["n_T_rpm"]
    >>> bool(abs(n_ideal - n_T - speed_drop(p, 27.74, 200.0)[0]) < 1e-9)
    True
    >>> speed_drop(p, 27.74, [100.0, 5000.0]).round(1).tolist()  # beyond breakdown: NaN
    [143.7, nan]
    """
    from ..analysis.stiffness import RPM, stiffness_arrays

    T = np.atleast_1d(np.asarray(T_l, float))
    res = stiffness_arrays(params, np.full(T.shape, float(f_s)), T, sides=("output",))
    q = res["output"]
    return (q["ideal_speed"] - q["speed"]) * RPM


def uncalibrated(name: str):
    """The preset ``name`` built from its base values only (before calibration).

    The default starting point of :func:`calibrate` (same as :func:`ifmdh_tf.presets.base`).

    Parameters
    ----------
    name : {"paper", "e_motor1", "e_motor2"}

    Returns
    -------
    Params

    Examples
    --------
    >>> from ifmdh_tf.paper.calibrate import speed_drop, uncalibrated
    >>> p = uncalibrated("e_motor1")
    >>> p.drive.i_d, p.motor.R_r                                # start values
    (1.0, 0.08)
    >>> speed_drop(p, 27.74, [0.0, 200.0]).round(1).tolist()    # paper: 48 and 262 rpm
    [56.1, 216.9]
    """
    from ..parameters import presets

    return presets.base(name)


def _check_open(key: str):
    from ..parameters import presets
    from ..parameters.params import field_info

    field_info(key)  # unknown key -> ParameterError
    try:
        src = presets.base_source(key)
    except ParameterError:
        src = "assumed"
    if src not in ("assumed", "calibrated"):
        raise ParameterError(
            f"'{key}' is given by the paper (source '{src}'); only parameters the paper leaves "
            "open (source 'assumed') may be calibrated"
        )


def _chunks(text: str, width: int) -> list[str]:
    """``text`` cut at spaces into pieces of at most about ``width`` characters."""
    out, cur = [], ""
    for word in text.split(" "):
        if cur and len(cur) + len(word) + 1 > width:
            out.append(cur + " ")
            cur = word
        else:
            cur = f"{cur} {word}" if cur else word
    out.append(cur)
    return out


class CalibrationResult:
    """Outcome of :func:`calibrate`.

    Attributes
    ----------
    values : dict
        The fitted values: preset -> {key: calibrated value}.
    start : dict
        Preset -> {key: starting value}.
    targets : pandas.DataFrame
        One row per target: ``preset``, ``T_l_Nm``, ``target_rpm``, ``computed_rpm``,
        ``residual_rpm``, ``within_tolerance``.
    breakdown_torque : dict
        Preset -> breakdown torque at :data:`F_S` [N·m].
    success : bool
        Every residual is within :data:`TOLERANCE_RPM` and the optimiser converged.
    message : str
        The optimiser's message.
    nfev : int
        Number of model evaluations.
    calibrated : dict
        Preset -> calibrated Params.

    Examples
    --------
    >>> from ifmdh_tf import presets
    >>> from ifmdh_tf.paper.calibrate import calibrate
    >>> res = calibrate()                                   # the default fit (4 targets)
    >>> res.success, round(res.max_abs_residual, 2)         # rpm
    (True, 0.52)
    >>> {k: round(v, 4) for k, v in res.values["e_motor1"].items()}
    {'drive.i_d': 0.8055, 'motor.R_r': 0.3481}
    >>> {k: round(v, 4) for k, v in res.values["e_motor2"].items()}   # i_d is shared
    {'drive.i_d': 0.8055, 'motor.R_r': 0.2744}
    >>> fitted, shipped = res.calibrated["e_motor2"], presets.e_motor2()
    >>> bool(abs(fitted.motor.R_r / shipped.motor.R_r - 1) < 1e-6)   # what the presets ship
    True
    >>> res.targets["residual_rpm"].round(2).tolist()
    [0.52, -0.03, -0.52, 0.03]
    >>> {n: round(t, 1) for n, t in res.breakdown_torque.items()}   # N·m, unchanged by R_r
    {'e_motor1': 564.0, 'e_motor2': 564.0}
    """

    def __init__(self, values, start, targets, breakdown, success, message, nfev, calibrated,
                 *, f_s: float = F_S):  # fmt: skip
        self.values = values
        self.start = start
        self.targets = targets
        self.breakdown_torque = breakdown
        self.success = success
        self.message = message
        self.nfev = nfev
        self.calibrated = calibrated
        self.f_s = float(f_s)

    #: deprecated name of ``values``
    fitted = deprecated_alias("values")

    @property
    def params(self) -> dict:
        """Deprecated name of ``calibrated`` (a dict preset -> Params, not a Params)."""
        import warnings

        warnings.warn("CalibrationResult.params is renamed 'calibrated' (preset -> Params)",
                      DeprecationWarning, stacklevel=2)  # fmt: skip
        return self.calibrated

    @property
    def max_abs_residual(self) -> float:
        """Largest abs(residual) [rpm]."""
        return float(np.max(np.abs(self.targets["residual_rpm"])))

    def to_dataframe(self):
        return self.targets.copy()

    def to_dict(self) -> dict:
        return {
            "values": self.values,
            "start": self.start,
            "targets": self.targets.to_dict(orient="records"),
            "breakdown_torque_Nm": self.breakdown_torque,
            "success": self.success,
            "message": self.message,
            "nfev": self.nfev,
            "max_abs_residual_rpm": self.max_abs_residual,
        }

    def overrides(self) -> dict:
        """``presets._OVERRIDES`` entries: preset -> {key: (value, "calibrated", note)}."""
        out: dict = {}
        t = self.targets
        for preset, vals in self.values.items():
            entries = {}
            for key, val in vals.items():
                shared = all(key in v and v[key] == val for v in self.values.values())
                rows = t if shared else t[t["preset"] == preset]
                parts = [f"{r.preset} {r.T_l_Nm:g} N·m: {r.target_rpm:g} rpm target, "
                         f"{r.computed_rpm:.2f} computed ({r.residual_rpm:+.2f})"
                         for r in rows.itertuples()]  # fmt: skip
                scope = "shared by both motors; " if shared else ""
                note = (f"{scope}fitted by ifmdh_tf.paper.calibrate to the Section 6.3.2 output "
                        f"drop against ideal at {self.f_s:g} Hz - " + "; ".join(parts))  # fmt: skip
                entries[key] = (float(val), "calibrated", note)
            out[preset] = entries
        return out

    def overrides_source(self, mapping=None) -> str:
        """Python source of the ``_OVERRIDES`` dict (``mapping``: preset -> fitted preset)."""
        ov = self.overrides()
        mapping = mapping or {}
        lines = ["_OVERRIDES: dict[str, dict[str, tuple[float, str, str]]] = {"]
        for name in dict.fromkeys(list(mapping) + list(ov)):
            src = ov[mapping.get(name, name)]
            lines.append(f"    {name!r}: {{")
            for key, (val, s, note) in src.items():
                lines.append(f"        {key!r}: ({val!r}, {s!r}, (")
                lines.extend(f"            {chunk!r}" for chunk in _chunks(note, 76))
                lines.append("        )),")
            lines.append("    },")
        lines.append("}  # fmt: skip")
        return "\n".join(lines)

    def plot(self, *, ax=None):
        """Drop against load for each calibrated preset, with the targets, at ``f_s``.

        ``ax``: draw into these axes instead of a new pyplot figure; returns the Figure.
        """
        from ..support.plotting import new_figure

        fig, axes = new_figure(1, 1, ax=ax)
        ax = axes[0, 0]
        T = np.linspace(0.0, 220.0, 45)
        for k, (name, p) in enumerate(self.calibrated.items()):
            c = f"C{k}"
            ax.plot(T, speed_drop(p, self.f_s, T), color=c, label=f"{name} (calibrated)")
            sel = self.targets[self.targets["preset"] == name]
            ax.errorbar(sel["T_l_Nm"], sel["target_rpm"], yerr=TOLERANCE_RPM, fmt="o", color=c,
                        capsize=4, label=f"{name}: paper")  # fmt: skip
        ax.set_xlabel("load torque T_l [N·m]")
        ax.set_ylabel(f"output drop against ideal at {self.f_s:g} Hz [rpm]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize="small")
        return fig

    def __repr__(self):
        vals = "; ".join(f"{p}: " + ", ".join(f"{k}={v:.6g}" for k, v in d.items())
                         for p, d in self.values.items())  # fmt: skip
        return (f"<CalibrationResult {'ok' if self.success else 'FAILED'}: {vals}; "
                f"max |residual| {self.max_abs_residual:.3g} rpm>")  # fmt: skip


def calibrate(base=None, *, targets=TARGETS, fit=None, f_s: float = F_S) -> CalibrationResult:
    """Fit open parameters of the presets to the Section 6.3.2 speed drops.

    Parameters
    ----------
    base : dict, optional
        Preset name -> starting Params (default: :func:`uncalibrated` for every preset
        named in ``targets``).
    targets : sequence of Target
        Reported drops (default :data:`TARGETS`).
    fit : dict, optional
        ``{"shared": keys, preset: keys, ...}``: dotted keys to fit; ``shared`` keys
        take one value for every preset (default :data:`DEFAULT_FIT`).
    f_s : float
        Supply frequency of the targets [Hz].

    Returns
    -------
    CalibrationResult

    Raises
    ------
    ParameterError
        When a key to fit is unknown or printed in the paper, or has a non-positive
        start value (the fit works in log coordinates).

    Examples
    --------
    >>> from ifmdh_tf.paper.calibrate import calibrate
    >>> res = calibrate()
    >>> res.success, res.max_abs_residual < 1.0
    (True, True)
    """
    from scipy.optimize import least_squares

    from ..numeric import motor_curves

    targets = tuple(targets)
    fit = dict(DEFAULT_FIT if fit is None else fit)
    names = sorted({t.preset for t in targets}, key=[t.preset for t in targets].index)
    base = dict(base or {n: uncalibrated(n) for n in names})
    missing = [n for n in names if n not in base]
    if missing:
        raise ParameterError(f"no starting parameters for preset(s) {', '.join(missing)}")
    shared = tuple(fit.pop("shared", ()))
    unknown = sorted(set(fit) - set(names))
    if unknown:
        raise ParameterError(f"fit names preset '{unknown[0]}' which has no target")
    slots = [("shared", k) for k in shared] + [(n, k) for n in names for k in fit.get(n, ())]
    if not slots:
        raise ParameterError("nothing to fit")
    for _, key in slots:
        _check_open(key)
    starts: list[float] = []
    for owner, key in slots:
        v = base[names[0] if owner == "shared" else owner].to_dict()[key]
        if not v > 0:
            raise ParameterError(f"start value of '{key}' = {v!r} must be > 0 (log fit)")
        starts.append(math.log(v))
    x0 = np.array(starts)

    def build(x):
        out = {}
        for n in names:
            changes = {key: math.exp(xi) for (owner, key), xi in zip(slots, x, strict=True)
                       if owner in ("shared", n)}  # fmt: skip
            out[n] = base[n].replace(changes) if changes else base[n]
        return out

    def drops(ps):
        vals = np.empty(len(targets))
        for n in names:
            idx = [i for i, t in enumerate(targets) if t.preset == n]
            vals[idx] = speed_drop(ps[n], f_s, [targets[i].T_l for i in idx])
        return vals

    goal = np.array([t.drop_rpm for t in targets])

    def residual(x):
        try:
            ps = build(x)
        except ParameterError:
            return np.full(goal.shape, 1e3)
        r = drops(ps) - goal
        return np.where(np.isfinite(r), r, 1e3)

    sol = least_squares(residual, x0, method="trf", x_scale=1.0, xtol=1e-12, ftol=1e-12,
                        gtol=1e-12, max_nfev=200)  # fmt: skip
    ps = build(sol.x)
    got = drops(ps)
    import pandas as pd

    table = pd.DataFrame({
        "preset": [t.preset for t in targets], "T_l_Nm": [t.T_l for t in targets],
        "target_rpm": goal, "computed_rpm": got, "residual_rpm": got - goal,
    })  # fmt: skip
    table["within_tolerance"] = np.abs(table["residual_rpm"]) <= TOLERANCE_RPM
    fitted = {n: {key: float(math.exp(xi)) for (owner, key), xi in zip(slots, sol.x, strict=True)
                  if owner in ("shared", n)} for n in names}  # fmt: skip
    start = {n: {key: float(base[n].to_dict()[key]) for owner, key in slots
                 if owner in ("shared", n)} for n in names}  # fmt: skip
    breakdown = {n: float(motor_curves.breakdown(ps[n], f_s)[1]) for n in names}
    ok = bool(sol.success and table["within_tolerance"].all())
    return CalibrationResult(fitted, start, table, breakdown, ok, str(sol.message),
                             int(sol.nfev), ps, f_s=f_s)  # fmt: skip


if __name__ == "__main__":  # pragma: no cover - regenerate the presets' overrides
    res = calibrate()
    print(res)
    print(res.targets.to_string())
    print(res.overrides_source({"paper": "e_motor1", "bench": "e_motor1"}))
