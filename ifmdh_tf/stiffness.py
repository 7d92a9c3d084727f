"""Speed stiffness (paper Section 6, MODEL.md §6): definitions, studies, design sensitivities.

Speed stiffness is the load torque it takes to pull the load speed down by one
rpm.  Four definitions are offered, all reported in N·m/rpm:

``paper``
    Eqs. (20)-(22) exactly as printed:
    ``K_s = (T_l + T_ideal)/(ω_ideal − ω_l)`` with ``ω_ideal = ω_sync·i_d·i_h·i_l``,
    ``T_ideal = T_E0·i_d·i_h·i_l``, ``i_h = D_p/D_m``, ``i_l = 1/r`` and ``T_E0`` the
    e-motor torque of the no-load steady state at the same ``f_s``.
``secant``
    ``K_s = T_l/(ω_0 − ω_l)``: load over the speed drop from the no-load steady
    state at the same ``f_s``.  At ``T_l = 0`` (abs(T_l) < 1e-6 N·m) the secant is
    replaced by its limit, the local stiffness there.
``local``
    ``K_s = −dT_l/dω_l`` at the steady state, from the implicit-function theorem on
    the steady-state equations of the symbolic model (analytic, no differencing).
``dynamic``
    ``K_s(jω) = −1/G(jω)``, ``G`` the linearised transfer function ``T_l → ω_l``;
    ``K_s(j0)`` is the local stiffness.

``side="output"`` takes ``ω_l = ω_T`` and the load torque ``T_l``; ``side="motor"``
takes the hydraulic-motor speed ``ω_m`` and the torque the reducer passes to it,
``T_l/(r·η)`` (with ``i_l = 1`` in the paper's definition).

The three studies of Section 6.3 return :class:`xarray.Dataset` objects and
have a figure function each (:func:`plot_figure9`, :func:`plot_figure10`,
:func:`plot_figures11_12`); :func:`design_sensitivities` ranks the elasticities
``∂ln K_s/∂ln θ`` of every model parameter; :func:`claims_table` recomputes
each quantitative claim of Sections 6 and 8 (written to ``docs/claims.md`` by
:func:`write_claims`).

Examples
--------
>>> import ifmdh_tf
>>> p = ifmdh_tf.presets.paper()
>>> ks = ifmdh_tf.speed_stiffness(p, 27.74, [50.0, 100.0], definition="secant")
>>> ks.unit
'N·m/rpm'
>>> bool((ks.value > 0).all())
True
>>> k0 = ifmdh_tf.speed_stiffness(p, 27.74, 0.0, definition="secant")   # the T_l -> 0 limit
>>> k1 = ifmdh_tf.speed_stiffness(p, 27.74, 0.0, definition="local")
>>> float(k0) == float(k1)
True
"""

from __future__ import annotations

import json
import math
from functools import lru_cache
from pathlib import Path

import numpy as np
import sympy as sp
from numpy.lib.mixins import NDArrayOperatorsMixin

from . import codegen, model, motor
from .errors import OperatingPointError, ParameterError
from .steady import steady_state

__all__ = [
    "DEFINITIONS",
    "SIDES",
    "speed_stiffness",
    "SpeedStiffness",
    "frequency_study",
    "motor_study",
    "ratio_study",
    "plot_figure9",
    "plot_figure10",
    "plot_figures11_12",
    "plot_study",
    "design_sensitivities",
    "DesignSensitivities",
    "claims_table",
    "claims_markdown",
    "write_claims",
    "cli_stiffness",
]

DEFINITIONS = ("paper", "secant", "local", "dynamic")
SIDES = ("output", "motor")
#: rad/s -> rpm
RPM = 30.0 / math.pi
#: abs(T_l) below which the secant is replaced by its T_l -> 0 limit (the local value) [N·m]
SECANT_ZERO_LOAD = 1e-6
#: the paper's Section 6.3.2 frequency [Hz]
F_MOTOR_STUDY = 27.74


def _check_choice(name, value, allowed):
    if value not in allowed:
        raise ParameterError(f"{name} must be one of {', '.join(allowed)}; got {value!r}")


# ---------------------------------------------------------------------------------------------
# symbolic pieces: Eqs. (20)-(22) and the implicit-function derivatives of the steady state
# ---------------------------------------------------------------------------------------------
class _Side:
    """Symbolic quantities of one side: speed, torque scale, ideal speed, ideal torque factor."""

    def __init__(self, side, back):
        r, eta = model.symbol("reducer.ratio"), model.symbol("reducer.efficiency")
        i_d = model.symbol("drive.i_d")
        i_h = model.symbol("pump.D_p") / model.symbol("hydraulic_motor.D_m")  # Eq. (21)
        f_s = model.symbol("f_s")
        w_sync = motor.sync_speed(f_s, model.symbol("motor.pole_pairs"))
        if side == "output":
            self.speed = back[model.symbol("omega_T")]
            self.scale = sp.Integer(1)
            i_l = 1 / r
        else:
            self.speed = back[model.symbol("omega_m")]
            self.scale = 1 / (r * eta)
            i_l = sp.Integer(1)
        self.factor = i_d * i_h * i_l  # Eq. (22) as printed: T_ideal = T_E0·i_d·i_h·i_l
        self.ideal_speed = w_sync * self.factor  # Eq. (21): ω_ideal = ω_E·i_d·i_h·i_l


class _Symbolic:
    """Steady-state equations of one specialisation and the functions stiffness needs."""

    def __init__(self, effects, maps):
        self.signature = (effects, maps)
        unknowns, residual, back = model.steady_equations(effects, maps)
        m = model.specialise(effects, maps)
        self.z = list(unknowns)
        self.u = list(m.inputs)
        self.R = residual
        self.back = back
        code = codegen.compiled(effects, maps)
        self.param_keys = code.param_keys
        self.theta = list(code.param_syms)
        sub = {s: back[s] for s in m.states}
        self.T_e = m.outputs["T_e"].subs(m.t, 0).subs(sub)
        self.sides = {s: _Side(s, back) for s in SIDES}
        self.z_index = [model.STATE_NAMES.index(str(s)) for s in self.z]
        f_s, T_l = self.u
        args = [self.z, self.u, self.theta]
        exprs = list(residual.diff(T_l)) + list(residual.diff(f_s))
        for s in SIDES:
            q = self.sides[s]
            exprs += [q.speed.diff(v) for v in self.z] + [q.speed.diff(T_l), q.speed.diff(f_s)]
            exprs += [q.scale, q.factor, q.ideal_speed]
        # every expression must broadcast: add 0*f_s so constants come back as arrays
        self._vec = codegen.lambdify(args, [e + 0 * f_s for e in exprs], vectorised=True)

    def vector_terms(self, bound, z, u):
        """Numeric first-order terms at arrays of points (dict of arrays)."""
        vals = bound.bind_function(self._vec, vectorised=True)(z, u, bound.p)
        n = np.broadcast(*u).shape
        vals = [np.broadcast_to(np.asarray(v, float), n) for v in vals]
        out = {"R_T": np.array(vals[0:3]), "R_f": np.array(vals[3:6])}
        k = 6
        for s in SIDES:
            out[s] = {
                "y_z": np.array(vals[k : k + 3]),
                "y_T": vals[k + 3],
                "y_f": vals[k + 4],
                "scale": vals[k + 5],
                "factor": vals[k + 6],
                "ideal_speed": vals[k + 7],
            }
            k += 8
        return out


@lru_cache(maxsize=32)
def _symbolic(effects, maps) -> _Symbolic:
    return _Symbolic(effects, maps)


def _sym_for(params) -> _Symbolic:
    return _symbolic(*model.signature(params))


def _solve3(J, b):
    """Solve J·x = b for stacks of 3×3 systems; J (3, 3, n), b (3, n) (Cramer's rule)."""
    (a, b_, c), (d, e, f), (g, h, i) = J
    A = e * i - f * h
    B = f * g - d * i
    C = d * h - e * g
    det = a * A + b_ * B + c * C
    r0, r1, r2 = b
    with np.errstate(divide="ignore", invalid="ignore"):
        x0 = (r0 * A + b_ * (f * r2 - r1 * i) + c * (r1 * h - e * r2)) / det
        x1 = (a * (r1 * i - f * r2) + r0 * B + c * (d * r2 - r1 * g)) / det
        x2 = (a * (e * r2 - r1 * h) + b_ * (r1 * g - d * r2) + r0 * C) / det
    return np.array([x0, x1, x2])


def _jacobian(bound, z, u, n):
    J = bound.steady[1](z, u, bound.p)
    return np.array([[np.broadcast_to(np.asarray(v, float), (n,)) for v in row] for row in J])


# ---------------------------------------------------------------------------------------------
# vectorised core: one loaded and one no-load steady-state call
# ---------------------------------------------------------------------------------------------
def _core(params, f, T, *, sides=SIDES, op=None, want_df=False):
    """Stiffness quantities at flat arrays ``f`` [Hz], ``T`` [N·m] (same length).

    Returns a dict: ``op`` (loaded OperatingPoint), ``reason`` (str array) and per side
    ``K_paper``, ``K_secant``, ``K_local`` [N·m/(rad/s)], ``speed``, ``speed0``,
    ``ideal_speed`` [rad/s], ``torque``, ``ideal_torque`` [N·m] and (``want_df``)
    ``dspeed_df`` [rad/s per Hz].
    """
    f = np.asarray(f, float).ravel()
    T = np.asarray(T, float).ravel()
    n = f.size
    if op is None:
        op = steady_state(params, f, T, check_stability=False)
    reason = np.asarray(op.reason, dtype=object).ravel().copy()
    good_f = np.isfinite(f) & (f > 0)
    fu, inv = np.unique(np.where(good_f, f, 1.0), return_inverse=True)
    op0 = steady_state(params, fu, np.zeros_like(fu), check_stability=False)
    r0 = np.asarray(op0.reason, dtype=object).ravel()[inv]
    for k in np.flatnonzero((reason == "") & (r0 != "")):
        reason[k] = f"no steady state at no load: {r0[k]}"
    bad = reason != ""

    bound = codegen.bind(params)
    sym = _sym_for(params)
    x = np.asarray(op.x, float).reshape(7, n)
    x0 = np.asarray(op0.x, float).reshape(7, -1)[:, inv]
    z = [x[i] for i in sym.z_index]
    u = [f, T]
    with np.errstate(invalid="ignore", divide="ignore"):
        terms = sym.vector_terms(bound, z, u)
        J = _jacobian(bound, z, u, n)
        dz_dT = -_solve3(J, terms["R_T"])
        dz_df = -_solve3(J, terms["R_f"]) if want_df else None
    T_e0 = np.asarray(op0.si["T_e"], float).ravel()[inv]
    out = {"op": op, "reason": reason, "n": n}
    small = np.abs(T) < SECANT_ZERO_LOAD
    for s in sides:
        q = terms[s]
        idx = model.STATE_NAMES.index("omega_T" if s == "output" else "omega_m")
        w = x[idx]
        w0 = x0[idx]
        with np.errstate(invalid="ignore", divide="ignore"):
            g = np.sum(q["y_z"] * dz_dT, axis=0) + q["y_T"]
            k_loc = -q["scale"] / g
            torque = q["scale"] * T
            k_sec = np.where(small, k_loc, torque / (w0 - w))
            t_id = T_e0 * q["factor"]
            k_pap = (torque + t_id) / (q["ideal_speed"] - w)
        d = {
            "K_local": k_loc,
            "K_secant": k_sec,
            "K_paper": k_pap,
            "speed": w,
            "speed0": w0,
            "ideal_speed": q["ideal_speed"],
            "torque": torque,
            "ideal_torque": t_id,
        }
        if want_df:
            d["dspeed_df"] = np.sum(q["y_z"] * dz_df, axis=0) + q["y_f"]
        d = {k: np.array(np.broadcast_to(v, (n,)), float) for k, v in d.items()}
        for v in d.values():
            v[bad] = np.nan
        out[s] = d
    return out


# ---------------------------------------------------------------------------------------------
# result object
# ---------------------------------------------------------------------------------------------
class SpeedStiffness(NDArrayOperatorsMixin):
    """Speed stiffness at one or more operating points.

    Behaves like its :attr:`value` in arithmetic (``float(ks)``, ``np.asarray(ks)``,
    ``ks * 2``, ``ks > 0``).

    Attributes
    ----------
    value : float, ndarray or complex ndarray
        Stiffness [N·m/rpm]; for ``dynamic`` complex, with a trailing ``omega`` axis.
    definition, side : str
    f_s, T_l : float or ndarray
        Operating points [Hz], [N·m] (broadcast).
    omega : ndarray or None
        Angular frequencies [rad/s] of the ``dynamic`` definition.
    torque : float or ndarray
        Numerator: ``T_l`` (output side) or ``T_l/(r·η)`` (motor side), plus ``T_ideal`` for
        ``paper`` [N·m] (None for ``local`` and ``dynamic``).
    drop_rpm : float or ndarray
        Denominator: speed drop against the ideal (``paper``) or the no-load speed
        (``secant``) [rpm] (None for ``local`` and ``dynamic``).
    speed_rpm : float or ndarray
        Steady speed ω_l [rpm] on the chosen side.
    reason : str or ndarray of str
        Empty where the value is valid, else why it is NaN.

    Examples
    --------
    >>> import numpy as np
    >>> import ifmdh_tf
    >>> ks = ifmdh_tf.speed_stiffness(ifmdh_tf.presets.paper(), 27.74, [50.0, 100.0])
    >>> ks.definition, ks.side, ks.shape
    ('secant', 'output', (2,))
    >>> ks.value.round(3).tolist()                           # N·m/rpm: softer under load
    [0.961, 0.954]
    >>> ks.drop_rpm.round(1).tolist()                        # rpm below the no-load speed
    [52.0, 104.8]
    >>> bool(np.allclose(ks.torque / ks.drop_rpm, ks))       # the secant definition
    True
    >>> list(ks.to_dataframe().columns)
    ['f_s_Hz', 'T_l_Nm', 'K_s_secant', 'torque_Nm', 'drop_rpm', 'speed_rpm', 'reason']
    """

    unit = "N·m/rpm"

    def __init__(self, value, *, definition, side, f_s, T_l, reason, params_name,
                 omega=None, torque=None, drop_rpm=None, speed_rpm=None):  # fmt: skip
        self.value = value
        self.definition = definition
        self.side = side
        self.f_s = f_s
        self.T_l = T_l
        self.reason = reason
        self.params_name = params_name
        self.omega = omega
        self.torque = torque
        self.drop_rpm = drop_rpm
        self.speed_rpm = speed_rpm

    # numpy interoperability -----------------------------------------------------------------
    def __array__(self, dtype=None, copy=None):
        return np.asarray(self.value, dtype=dtype)

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        args = [np.asarray(a.value) if isinstance(a, SpeedStiffness) else a for a in inputs]
        return getattr(ufunc, method)(*args, **kwargs)

    def __getitem__(self, index):
        return np.asarray(self.value)[index]

    def __float__(self):
        return float(np.asarray(self.value).item())

    def __complex__(self):
        return complex(np.asarray(self.value).item())

    @property
    def ok(self):
        """True where a value exists."""
        return np.asarray(self.reason) == ""

    @property
    def shape(self):
        return np.shape(self.value)

    def to_dataframe(self):
        """One row per operating point (and per ω for ``dynamic``)."""
        import pandas as pd

        f, T = np.broadcast_arrays(np.asarray(self.f_s, float), np.asarray(self.T_l, float))
        reason = np.broadcast_to(np.asarray(self.reason, dtype=object), f.shape)
        if self.definition == "dynamic":
            v = np.asarray(self.value).reshape(f.size, -1)
            nw = v.shape[1]
            return pd.DataFrame({
                "f_s_Hz": np.repeat(f.ravel(), nw), "T_l_Nm": np.repeat(T.ravel(), nw),
                "omega_rad_s": np.tile(self.omega, f.size),
                "K_s_abs": np.abs(v).ravel(), "K_s_phase_deg": np.degrees(np.angle(v)).ravel(),
                "K_s_real": v.real.ravel(), "K_s_imag": v.imag.ravel(),
                "reason": np.repeat(reason.ravel(), nw),
            })  # fmt: skip
        cols = {"f_s_Hz": f.ravel(), "T_l_Nm": T.ravel(),
                f"K_s_{self.definition}": np.ravel(self.value)}  # fmt: skip
        for name, v in (("torque_Nm", self.torque), ("drop_rpm", self.drop_rpm),
                        ("speed_rpm", self.speed_rpm)):  # fmt: skip
            if v is not None:
                cols[name] = np.broadcast_to(np.asarray(v, float), f.shape).ravel()
        cols["reason"] = reason.ravel()
        return pd.DataFrame(cols)

    def to_dict(self) -> dict:
        """JSON-ready dict (NaN as None)."""

        def clean(v):
            a = np.asarray(v)
            if np.iscomplexobj(a):
                return {"real": clean(a.real), "imag": clean(a.imag)}
            if a.ndim == 0:
                x = float(a)
                return x if math.isfinite(x) else None
            return [clean(e) for e in a]

        d = {
            "definition": self.definition,
            "side": self.side,
            "unit": self.unit,
            "params": self.params_name,
            "f_s_Hz": clean(self.f_s),
            "T_l_Nm": clean(self.T_l),
            "K_s": clean(self.value),
        }
        if self.omega is not None:
            d["omega_rad_s"] = clean(self.omega)
        for name, v in (("torque_Nm", self.torque), ("drop_rpm", self.drop_rpm),
                        ("speed_rpm", self.speed_rpm)):  # fmt: skip
            if v is not None:
                d[name] = clean(v)
        r = self.reason
        d["reason"] = r if isinstance(r, str) else np.asarray(r, dtype=object).tolist()
        return d

    def plot(self):
        """K_s against load (or frequency); abs(K_s(jω)) and phase for ``dynamic``."""
        from .plotting import new_figure

        f, T = np.broadcast_arrays(np.asarray(self.f_s, float), np.asarray(self.T_l, float))
        if self.definition == "dynamic":
            fig, axes = new_figure(2, 1, sharex=True)
            v = np.asarray(self.value).reshape(f.size, -1)
            for k in range(f.size):
                lab = f"f_s={f.ravel()[k]:g} Hz, T_l={T.ravel()[k]:g} N·m"
                axes[0, 0].loglog(self.omega, np.abs(v[k]), label=lab)
                axes[1, 0].semilogx(self.omega, np.degrees(np.unwrap(np.angle(v[k]))))
            axes[0, 0].set_ylabel(f"|K_s(jω)| [{self.unit}]")
            axes[1, 0].set_ylabel("phase [deg]")
            axes[1, 0].set_xlabel("ω [rad/s]")
            axes[0, 0].legend(fontsize="small")
            for ax in axes[:, 0]:
                ax.grid(True, which="both", alpha=0.3)
            return fig
        fig, axes = new_figure(1, 1)
        ax = axes[0, 0]
        v = np.broadcast_to(np.asarray(self.value, float), f.shape)
        if f.ndim == 0 or np.unique(T).size >= np.unique(f).size:
            ax.plot(T.ravel(), v.ravel(), "o-")
            ax.set_xlabel("load torque T_l [N·m]")
        else:
            ax.plot(f.ravel(), v.ravel(), "o-")
            ax.set_xlabel("supply frequency f_s [Hz]")
        ax.set_ylabel(f"K_s ({self.definition}, {self.side} side) [{self.unit}]")
        ax.grid(True, alpha=0.3)
        return fig

    def __repr__(self):
        if np.ndim(self.value) == 0:
            return (f"<SpeedStiffness {self.definition}/{self.side} of '{self.params_name}' at "
                    f"f_s={float(self.f_s):g} Hz, T_l={float(self.T_l):g} N·m: "
                    f"{float(self.value):.6g} {self.unit}>")  # fmt: skip
        bad = int(np.sum(~self.ok))
        return (f"<SpeedStiffness {self.definition}/{self.side} of '{self.params_name}', "
                f"shape {self.shape}, {bad} points without a value>")  # fmt: skip


def speed_stiffness(params, f_s, T_l, definition: str = "secant", side: str = "output", *,
                    omega=None) -> SpeedStiffness:  # fmt: skip
    """Speed stiffness of the drive at steady operating point(s) (MODEL.md §6) [N·m/rpm].

    Parameters
    ----------
    params : Params
    f_s : float or array_like
        Supply frequency [Hz].
    T_l : float or array_like
        Load torque [N·m]; broadcast against ``f_s``.
    definition : {"paper", "secant", "local", "dynamic"}
        ``paper``: Eqs. (20)-(22) as printed; ``secant``: ``T_l/(ω_0 − ω_l)`` (its
        ``T_l → 0`` limit, the local value, at zero load); ``local``: ``−dT_l/dω_l``;
        ``dynamic``: ``−1/G(jω)`` of the linearised ``T_l → ω_l`` path.
    side : {"output", "motor"}
        ``output``: load speed ω_T against T_l; ``motor``: hydraulic-motor speed ω_m
        against the torque the reducer passes to it, ``T_l/(r·η)``.
    omega : array_like, optional
        Angular frequencies [rad/s] for ``dynamic`` (default 0.1 ... 1000 rad/s).

    Returns
    -------
    SpeedStiffness
        Values of the broadcast shape of ``f_s`` and ``T_l`` (plus a trailing ω axis
        for ``dynamic``); NaN with a reason where there is no steady state.

    Raises
    ------
    OperatingPointError
        For a scalar request without a stable steady state.
    ParameterError
        For an unknown definition or side.

    Examples
    --------
    >>> import ifmdh_tf
    >>> p = ifmdh_tf.presets.paper()
    >>> ks = ifmdh_tf.speed_stiffness(p, 27.74, 100.0, definition="local")
    >>> bool(0.1 < float(ks) < 10)
    True
    >>> kd = ifmdh_tf.speed_stiffness(p, 27.74, 100.0, "dynamic", omega=[1e-6])
    >>> kd.shape                                       # one point, one frequency
    (1,)
    >>> bool(abs(kd[0] - float(ks)) < 1e-6 * float(ks))   # K_s(j0) is the local stiffness
    True
    """
    _check_choice("definition", definition, DEFINITIONS)
    _check_choice("side", side, SIDES)
    f_arr, T_arr = np.broadcast_arrays(np.asarray(f_s, float), np.asarray(T_l, float))
    shape = f_arr.shape
    scalar = shape == ()
    if scalar:
        steady_state(params, float(f_arr), float(T_arr))  # raises for no (stable) steady state
    res = _core(params, f_arr, T_arr, sides=(side,))
    q = res[side]
    reason = res["reason"].astype(str)
    if scalar and reason[0]:
        raise OperatingPointError(
            f"no stiffness at f_s = {float(f_arr):g} Hz, T_l = {float(T_arr):g} N·m: {reason[0]}",
            f_s=float(f_arr), T_l=float(T_arr),
        )  # fmt: skip

    def shaped(a):
        a = np.asarray(a, float).reshape(shape)
        return float(a) if scalar else a

    torque = drop = None
    if definition == "dynamic":
        w = np.logspace(-1, 3, 200) if omega is None else np.asarray(omega, float).ravel()
        vals = _dynamic(params, f_arr.ravel(), T_arr.ravel(), res["op"], side, w)
        vals[reason != "", :] = np.nan
        value = vals.reshape(shape + (w.size,))
    else:
        value = shaped(q[f"K_{definition}"] / RPM)
        w = None
        if definition == "secant":
            torque = shaped(q["torque"])
            drop = shaped((q["speed0"] - q["speed"]) * RPM)
        elif definition == "paper":
            torque = shaped(q["torque"] + q["ideal_torque"])
            drop = shaped((q["ideal_speed"] - q["speed"]) * RPM)
    return SpeedStiffness(
        value, definition=definition, side=side,
        f_s=shaped(f_arr), T_l=shaped(T_arr),
        reason=reason[0] if scalar else reason.reshape(shape),
        params_name=params.name, omega=w, torque=torque, drop_rpm=drop,
        speed_rpm=shaped(q["speed"] * RPM),
    )  # fmt: skip


def _dynamic(params, f, T, op, side, w):
    """K_s(jω) = −s/G(jω) at each point [N·m/rpm], shape (n, len(w))."""
    bound = codegen.bind(params)
    x = np.asarray(op.x, float).reshape(7, -1)
    out = np.full((f.size, w.size), np.nan, dtype=complex)
    row = model.OUTPUT_NAMES.index("omega_T" if side == "output" else "omega_m")
    col = model.INPUT_NAMES.index("T_l")
    scale = 1.0 if side == "output" else 1.0 / (params.reducer.ratio * params.reducer.efficiency)
    eye = np.eye(7)
    for k in range(f.size):
        if not np.all(np.isfinite(x[:, k])):
            continue
        A, B, C, D = bound.linear_matrices(0.0, x[:, k], [f[k], T[k]])
        M = 1j * w[:, None, None] * eye[None] - A[None]
        sol = np.linalg.solve(M, np.broadcast_to(B[:, col], (w.size, 7))[..., None])[..., 0]
        G = sol @ C[row] + D[row, col]
        out[k] = -scale / G / RPM
    return out


# ---------------------------------------------------------------------------------------------
# Section 6.3 studies
# ---------------------------------------------------------------------------------------------
_DEFS3 = ("paper", "secant", "local")


def _stiffness_vars(res, side, dims, shape):
    q = res[side]
    data = {}
    for d in _DEFS3:
        data[f"K_s_{d}"] = (dims, (q[f"K_{d}"] / RPM).reshape(shape),
                            {"units": "N·m/rpm",
                             "long_name": f"speed stiffness ({d}, {side} side)"})  # fmt: skip
    data["n_l_rpm"] = (dims, (q["speed"] * RPM).reshape(shape),
                       {"units": "rpm", "long_name": f"steady speed ({side} side)"})  # fmt: skip
    data["drop_ideal_rpm"] = (dims, ((q["ideal_speed"] - q["speed"]) * RPM).reshape(shape),
                              {"units": "rpm",
                               "long_name": "drop against the ideal speed, Eq. (21)"})  # fmt: skip
    data["drop_noload_rpm"] = (dims, ((q["speed0"] - q["speed"]) * RPM).reshape(shape),
                               {"units": "rpm",
                                "long_name": "speed drop against the no-load speed"})  # fmt: skip
    return data


def _curves(params, f_s, n_slip=121):
    """Torque-speed curves of Eq. (1) at each frequency, from 0 to synchronous speed."""
    f = np.atleast_1d(np.asarray(f_s, float))
    slip = np.linspace(0.0, 1.0, n_slip)
    w_sync = 2 * np.pi * f[:, None] / params.motor.pole_pairs
    w_e = w_sync * (1 - slip[None, :])
    T = motor.torque_curve(params, f[:, None], w_e)
    return slip, w_e * RPM, np.broadcast_to(T, w_e.shape)


def _attrs(study, params_names, **extra):
    from . import __version__

    a = {"study": study, "params": ", ".join(params_names), "ifmdh_tf_version": __version__,
         "stiffness_unit": "N·m/rpm",
         "definitions": "paper: Eqs. (20)-(22) as printed; secant: T/(w0 - w); "
                        "local: -dT/dw"}  # fmt: skip
    a.update(extra)
    return a


def frequency_study(params=None, frequencies=(15.0, 20.0, 27.74, 35.0, 42.5, 50.0),
                    loads=None, *, side="output"):  # fmt: skip
    """Section 6.3.1 / Figure 9: effect of the supply frequency on the speed stiffness.

    Parameters
    ----------
    params : Params, optional
        Default: the ``paper`` preset.
    frequencies : sequence of float
        Supply frequencies [Hz] (the paper does not list its values).
    loads : sequence of float, optional
        Load torques [N·m] (default 0 ... 200 N·m in 10 N·m steps).
    side : {"output", "motor"}

    Returns
    -------
    xarray.Dataset
        Dims ``f_s`` [Hz], ``T_l`` [N·m], ``slip``: ``curve_n_e_rpm``/``curve_T_e_Nm``
        (Figure 9a), ``drop_ideal_rpm``/``drop_noload_rpm`` (9b), ``K_s_paper``/
        ``K_s_secant``/``K_s_local`` (9c), ``n_l_rpm``, ``n_e_rpm``, ``T_e_Nm``, ``reason``.

    Examples
    --------
    >>> from ifmdh_tf import stiffness
    >>> ds = stiffness.frequency_study(frequencies=[20.0, 40.0], loads=[0.0, 100.0])
    >>> dict(ds.sizes)["f_s"], ds["K_s_secant"].attrs["units"]
    (2, 'N·m/rpm')
    """
    import xarray as xr

    from . import presets

    _check_choice("side", side, SIDES)
    params = params or presets.paper()
    f = np.asarray(frequencies, float)
    T = np.asarray(np.arange(0.0, 201.0, 10.0) if loads is None else loads, float)
    F, TT = np.meshgrid(f, T, indexing="ij")
    res = _core(params, F.ravel(), TT.ravel(), sides=(side,))
    dims = ("f_s", "T_l")
    data = _stiffness_vars(res, side, dims, F.shape)
    op = res["op"]
    data["n_e_rpm"] = (dims, np.asarray(op["n_e_rpm"]).reshape(F.shape), {"units": "rpm"})
    data["T_e_Nm"] = (dims, np.asarray(op["T_e_Nm"]).reshape(F.shape), {"units": "N·m"})
    data["reason"] = (dims, res["reason"].astype(str).reshape(F.shape))
    slip, n_e, T_e = _curves(params, f)
    data["curve_n_e_rpm"] = (("f_s", "slip"), n_e, {"units": "rpm"})
    data["curve_T_e_Nm"] = (("f_s", "slip"), T_e, {"units": "N·m"})
    _, tmax = motor.breakdown(params, f)
    data["breakdown_torque_Nm"] = (("f_s",), np.asarray(tmax, float), {"units": "N·m"})
    coords = {"f_s": ("f_s", f, {"units": "Hz"}), "T_l": ("T_l", T, {"units": "N·m"}),
              "slip": ("slip", slip, {"units": "1"})}  # fmt: skip
    return xr.Dataset(data, coords=coords, attrs=_attrs("figure9", [params.name], side=side))


def motor_study(motors=None, f_s: float = F_MOTOR_STUDY, loads=None, *, side="output"):
    """Section 6.3.2 / Figure 10: E-motor1 against E-motor2 at 27.74 Hz.

    Parameters
    ----------
    motors : dict, optional
        Label -> Params (default ``{"E-motor1": e_motor1(), "E-motor2": e_motor2()}``).
    f_s : float
        Supply frequency [Hz].
    loads : sequence of float, optional
        Load torques [N·m] (default 0 ... 200 N·m in 10 N·m steps).
    side : {"output", "motor"}

    Returns
    -------
    xarray.Dataset
        Dims ``motor``, ``T_l``, ``slip``; variables as :func:`frequency_study`.

    Examples
    --------
    >>> from ifmdh_tf import stiffness
    >>> ds = stiffness.motor_study(loads=[0.0, 200.0])
    >>> [str(m) for m in ds["motor"].values]
    ['E-motor1', 'E-motor2']
    """
    import xarray as xr

    from . import presets

    _check_choice("side", side, SIDES)
    motors = motors or {"E-motor1": presets.e_motor1(), "E-motor2": presets.e_motor2()}
    T = np.asarray(np.arange(0.0, 201.0, 10.0) if loads is None else loads, float)
    names = list(motors)
    parts = []
    for name in names:
        p = motors[name]
        res = _core(p, np.full(T.shape, float(f_s)), T, sides=(side,))
        data = _stiffness_vars(res, side, ("T_l",), T.shape)
        op = res["op"]
        data["n_e_rpm"] = (("T_l",), np.asarray(op["n_e_rpm"]), {"units": "rpm"})
        data["T_e_Nm"] = (("T_l",), np.asarray(op["T_e_Nm"]), {"units": "N·m"})
        data["reason"] = (("T_l",), res["reason"].astype(str))
        slip, n_e, T_e = _curves(p, [f_s])
        data["curve_n_e_rpm"] = (("slip",), n_e[0], {"units": "rpm"})
        data["curve_T_e_Nm"] = (("slip",), T_e[0], {"units": "N·m"})
        data["breakdown_torque_Nm"] = ((), float(motor.breakdown(p, f_s)[1]), {"units": "N·m"})
        data["R_r"] = ((), p.motor.R_r, {"units": "ohm"})
        coords = {"T_l": ("T_l", T, {"units": "N·m"}), "slip": ("slip", slip, {"units": "1"})}
        parts.append(xr.Dataset(data, coords=coords))
    ds = xr.concat(parts, dim="motor").assign_coords(motor=("motor", names))
    ds.attrs = _attrs("figure10", [motors[n].name for n in names], side=side, f_s_Hz=float(f_s))
    return ds


def _frequency_for_speed(params, T, target, side="output", *, tol=1e-10, maxiter=30):
    """Supply frequency [Hz] at which the steady speed of ``side`` equals ``target`` [rad/s]."""
    T = np.asarray(T, float).ravel()
    sym_factor = params.drive.i_d * params.pump.D_p / params.hydraulic_motor.D_m
    if side == "output":
        sym_factor /= params.reducer.ratio
    f = target / sym_factor * params.motor.pole_pairs / (2 * np.pi) * 1.1 + 0 * T
    for _ in range(maxiter):
        res = _core(params, f, T, sides=(side,), want_df=True)
        q = res[side]
        if np.any(res["reason"] != ""):
            k = int(np.flatnonzero(res["reason"] != "")[0])
            raise OperatingPointError(
                f"cannot set the speed to {target * RPM:.6g} rpm at T_l = {T[k]:g} N·m: "
                f"{res['reason'][k]}", T_l=float(T[k]))  # fmt: skip
        step = (q["speed"] - target) / q["dspeed_df"]
        f = f - step
        if np.all(np.abs(step) < tol * f):
            return f
    raise OperatingPointError(f"frequency search for {target * RPM:.6g} rpm did not converge")


def ratio_study(params=None, ratios=(1.0, 2.0, 4.0), efficiency: float = 0.96,
                loads=(25.0, 50.0, 75.0, 100.0), n_out_rpm: float = 400.0):  # fmt: skip
    """Section 6.3.3 / Figures 11-12: output reduction ratio, motor side and output side.

    For every ratio and load the supply frequency is solved so that the output
    (load) speed is ``n_out_rpm``; both sides are evaluated at that frequency.  A
    ratio of 1 means no reducer (efficiency 1).

    Parameters
    ----------
    params : Params, optional
        Default: the ``paper`` preset.
    ratios : sequence of float
        Reduction ratios r >= 1.
    efficiency : float
        Reducer efficiency for r > 1 (the paper's two-stage reducer: 0.96).
    loads : sequence of float
        Load torques [N·m].
    n_out_rpm : float
        Output speed [rpm] the frequency is set for.

    Returns
    -------
    xarray.Dataset
        Dims ``ratio``, ``T_l``, ``side`` (``motor``, ``output``): ``f_s_Hz`` (solved),
        ``K_s_*``, ``gain_*`` (K_s over its value at the first ratio), ``drop_*_rpm``,
        ``n_l_rpm``, ``efficiency``.

    Examples
    --------
    >>> from ifmdh_tf import stiffness
    >>> ds = stiffness.ratio_study(loads=[50.0])
    >>> round(float(ds["n_l_rpm"].sel(side="output", ratio=2.0, T_l=50.0)), 6)
    400.0
    """
    import xarray as xr

    from . import presets

    params = params or presets.paper()
    R = np.asarray(ratios, float)
    T = np.asarray(loads, float)
    target = n_out_rpm / RPM
    parts = []
    for r in R:
        eta = 1.0 if r == 1.0 else float(efficiency)
        p = params.replace({"reducer.ratio": float(r), "reducer.efficiency": eta})
        f = _frequency_for_speed(p, T, target, "output")
        sides = []
        for s in SIDES:
            res = _core(p, f, T, sides=(s,))
            d = _stiffness_vars(res, s, ("T_l",), T.shape)
            sides.append(xr.Dataset(d, coords={"T_l": ("T_l", T, {"units": "N·m"})}))
        ds_r = xr.concat(sides, dim="side").assign_coords(side=("side", list(SIDES)))
        ds_r["f_s_Hz"] = (
            ("T_l",),
            f,
            {"units": "Hz", "long_name": "supply frequency for the output speed"},
        )
        ds_r["efficiency"] = ((), eta)
        parts.append(ds_r)
    ds = xr.concat(parts, dim="ratio").assign_coords(ratio=("ratio", R, {"units": "1"}))
    for d in _DEFS3:
        k = ds[f"K_s_{d}"]
        ds[f"gain_{d}"] = (k / k.isel(ratio=0)).assign_attrs(
            units="1", long_name=f"K_s_{d} relative to ratio {R[0]:g}")  # fmt: skip
    ds.attrs = _attrs("figures11_12", [params.name], n_out_rpm=float(n_out_rpm),
                      efficiency=float(efficiency))  # fmt: skip
    return ds


def _style_axes(ax, xlabel, ylabel):
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)


def plot_figure9(ds, definition: str = "secant"):
    """Figure 9 from :func:`frequency_study`: (a) torque-speed curves, (b) speed drop, (c) K_s.

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`frequency_study` result.
    definition : {"secant", "local", "paper"}
        The stiffness shown in panel (c).

    Returns
    -------
    matplotlib.figure.Figure
        Three axes, one curve per supply frequency in each.

    Examples
    --------
    >>> from ifmdh_tf import stiffness
    >>> ds = stiffness.frequency_study(frequencies=[20.0, 40.0], loads=[0.0, 100.0])
    >>> fig = stiffness.plot_figure9(ds, "local")
    >>> len(fig.axes), fig.axes[2].get_ylabel()
    (3, 'K_s (local) [N·m/rpm]')
    >>> [t.get_text() for t in fig.axes[2].get_legend().get_texts()]
    ['20 Hz', '40 Hz']
    """
    from .plotting import new_figure

    _check_choice("definition", definition, _DEFS3)
    fig, axes = new_figure(1, 3, figsize=(12, 3.6))
    a, b, c = axes[0]
    for f in ds["f_s"].values:
        sel = ds.sel(f_s=f)
        lab = f"{f:g} Hz"
        a.plot(sel["curve_T_e_Nm"], sel["curve_n_e_rpm"], label=lab)
        b.plot(ds["T_l"], sel["drop_ideal_rpm"], "o-", ms=3, label=lab)
        c.plot(ds["T_l"], sel[f"K_s_{definition}"], "o-", ms=3, label=lab)
    _style_axes(a, "e-motor torque [N·m]", "e-motor speed [rpm]")
    _style_axes(b, "load torque [N·m]", "speed drop against ideal [rpm]")
    _style_axes(c, "load torque [N·m]", f"K_s ({definition}) [N·m/rpm]")
    a.set_xlim(left=0)
    for ax, t in zip((a, b, c), ("(a)", "(b)", "(c)"), strict=True):
        ax.set_title(t, loc="left")
    c.legend(fontsize="small")
    fig.suptitle("Figure 9: effect of the supply frequency on the speed stiffness")
    return fig


def plot_figure10(ds, definition: str = "secant"):
    """Figure 10 from :func:`motor_study`: (a) motor curves, (b) speed drop, (c) K_s.

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`motor_study` result.
    definition : {"secant", "local", "paper"}
        The stiffness shown in panel (c).

    Returns
    -------
    matplotlib.figure.Figure
        Three axes, one curve per motor in each.

    Examples
    --------
    >>> from ifmdh_tf import stiffness
    >>> fig = stiffness.plot_figure10(stiffness.motor_study(loads=[0.0, 200.0]))
    >>> len(fig.axes), fig.get_suptitle()
    (3, 'Figure 10: E-motor1 against E-motor2 at 27.74 Hz')
    >>> [t.get_text() for t in fig.axes[2].get_legend().get_texts()]
    ['E-motor1', 'E-motor2']
    """
    from .plotting import new_figure

    _check_choice("definition", definition, _DEFS3)
    fig, axes = new_figure(1, 3, figsize=(12, 3.6))
    a, b, c = axes[0]
    for m in ds["motor"].values:
        sel = ds.sel(motor=m)
        a.plot(sel["curve_T_e_Nm"], sel["curve_n_e_rpm"], label=str(m))
        b.plot(ds["T_l"], sel["drop_ideal_rpm"], "o-", ms=3, label=str(m))
        c.plot(ds["T_l"], sel[f"K_s_{definition}"], "o-", ms=3, label=str(m))
    _style_axes(a, "e-motor torque [N·m]", "e-motor speed [rpm]")
    _style_axes(b, "load torque [N·m]", "speed drop against ideal [rpm]")
    _style_axes(c, "load torque [N·m]", f"K_s ({definition}) [N·m/rpm]")
    a.set_xlim(left=0)
    for ax, t in zip((a, b, c), ("(a)", "(b)", "(c)"), strict=True):
        ax.set_title(t, loc="left")
    c.legend(fontsize="small")
    fig.suptitle(f"Figure 10: E-motor1 against E-motor2 at {ds.attrs.get('f_s_Hz', '')} Hz")
    return fig


def plot_figures11_12(ds, definition: str = "secant"):
    """Figures 11 (motor side) and 12 (output side) from :func:`ratio_study`.

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`ratio_study` result.
    definition : {"secant", "local", "paper"}
        The stiffness shown in the (b) panels.

    Returns
    -------
    matplotlib.figure.Figure
        2 x 2 axes: row 1 motor side (Figure 11), row 2 output side (Figure 12); (a) speed
        drop, (b) K_s; one curve per ratio.

    Examples
    --------
    >>> from ifmdh_tf import stiffness
    >>> ds = stiffness.ratio_study(ratios=(1.0, 2.0), loads=[50.0])
    >>> fig = stiffness.plot_figures11_12(ds)
    >>> [ax.get_title(loc="left") for ax in fig.axes]
    ['Figure 11(a)', 'Figure 11(b)', 'Figure 12(a)', 'Figure 12(b)']
    >>> [t.get_text() for t in fig.axes[3].get_legend().get_texts()]
    ['r = 1', 'r = 2']
    """
    from .plotting import new_figure

    _check_choice("definition", definition, _DEFS3)
    fig, axes = new_figure(2, 2, figsize=(10, 6.5))
    for row, side, fig_no in ((0, "motor", 11), (1, "output", 12)):
        a, b = axes[row]
        for r in ds["ratio"].values:
            sel = ds.sel(side=side, ratio=r)
            lab = f"r = {r:g}"
            a.plot(ds["T_l"], sel["drop_noload_rpm"], "o-", label=lab)
            b.plot(ds["T_l"], sel[f"K_s_{definition}"], "o-", label=lab)
        _style_axes(a, "load torque [N·m]", f"{side}-side speed drop [rpm]")
        _style_axes(b, "load torque [N·m]", f"K_s ({definition}, {side}) [N·m/rpm]")
        a.set_title(f"Figure {fig_no}(a)", loc="left")
        b.set_title(f"Figure {fig_no}(b)", loc="left")
        b.legend(fontsize="small")
    fig.suptitle(f"Figures 11-12: reduction ratio at {ds.attrs.get('n_out_rpm', 400):g} rpm output")
    return fig


def plot_study(ds, definition: str = "secant"):
    """The figure of any of the three studies (dispatch on ``ds.attrs['study']``).

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`frequency_study`, :func:`motor_study` or :func:`ratio_study` result.
    definition : {"secant", "local", "paper"}

    Returns
    -------
    matplotlib.figure.Figure
        :func:`plot_figure9`, :func:`plot_figure10` or :func:`plot_figures11_12`.

    Raises
    ------
    ParameterError
        When ``ds`` is not one of the three studies.

    Examples
    --------
    >>> from ifmdh_tf import stiffness
    >>> ds = stiffness.motor_study(loads=[0.0, 200.0])
    >>> ds.attrs["study"], len(stiffness.plot_study(ds, "paper").axes)
    ('figure10', 3)
    >>> import xarray as xr
    >>> stiffness.plot_study(xr.Dataset())
    Traceback (most recent call last):
    ...
    ifmdh_tf.errors.ParameterError: not a stiffness study dataset (study = None)
    """
    fn = {"figure9": plot_figure9, "figure10": plot_figure10,
          "figures11_12": plot_figures11_12}.get(ds.attrs.get("study"))  # fmt: skip
    if fn is None:
        raise ParameterError(f"not a stiffness study dataset (study = {ds.attrs.get('study')!r})")
    return fn(ds, definition)


# ---------------------------------------------------------------------------------------------
# design sensitivities: d ln K_s / d ln θ by the implicit-function theorem
# ---------------------------------------------------------------------------------------------
class _SensFns:
    """Scalar first- and second-order derivative functions for one specialisation and side."""

    def __init__(self, sym: _Symbolic, side: str, second: bool):
        f_s, T_l = sym.u
        z = sym.z
        th = sym.theta + [f_s]  # parameters, then the supply frequency as an operating input
        q = sym.sides[side]
        R = sym.R
        first = {
            "R_z": R.jacobian(z), "R_T": R.diff(T_l), "R_th": R.jacobian(th),
            "y": sp.Matrix([q.speed]), "y_z": sp.Matrix([q.speed]).jacobian(z),
            "y_T": sp.Matrix([q.speed.diff(T_l)]), "y_th": sp.Matrix([q.speed]).jacobian(th),
            "Te": sp.Matrix([sym.T_e]), "Te_z": sp.Matrix([sym.T_e]).jacobian(z),
            "Te_th": sp.Matrix([sym.T_e]).jacobian(th),
            "s": sp.Matrix([q.scale]), "s_th": sp.Matrix([q.scale]).jacobian(th),
            "fac": sp.Matrix([q.factor]), "fac_th": sp.Matrix([q.factor]).jacobian(th),
            "wid": sp.Matrix([q.ideal_speed]), "wid_th": sp.Matrix([q.ideal_speed]).jacobian(th),
        }  # fmt: skip
        if second:
            Rz = first["R_z"]
            RT = first["R_T"]
            yz = first["y_z"]
            yT = first["y_T"]
            first.update({
                "R_zz": sp.Matrix([[Rz[i, m].diff(v) for v in z]
                                   for i in range(3) for m in range(3)]),
                "R_zT": Rz.diff(T_l),
                "R_zth": sp.Matrix([[Rz[i, m].diff(v) for v in th]
                                    for i in range(3) for m in range(3)]),
                "R_Tz": RT.jacobian(z), "R_Tth": RT.jacobian(th),
                "y_zz": yz.jacobian(z), "y_zth": yz.T.jacobian(th), "y_Tz": yT.jacobian(z),
                "y_Tth": yT.jacobian(th),
            })  # fmt: skip
        self.names = list(first)
        self.shapes = [first[k].shape for k in self.names]
        flat = [e for k in self.names for e in first[k]]
        try:
            self._fn = codegen.lambdify([z, sym.u, sym.theta], flat, vectorised=False)
        except NotImplementedError as exc:  # pragma: no cover - maps without second derivatives
            raise ParameterError(str(exc)) from None
        self.ntheta = len(th)

    def __call__(self, bound, z, u):
        vals = bound.bind_function(self._fn, vectorised=False)(list(z), list(u), bound.p)
        out, k = {}, 0
        for name, shp in zip(self.names, self.shapes, strict=True):
            n = shp[0] * shp[1]
            out[name] = np.array(vals[k : k + n], float).reshape(shp)
            k += n
        return out


@lru_cache(maxsize=32)
def _sens_fns(signature, side, second) -> _SensFns:
    try:
        return _SensFns(_symbolic(*signature), side, second)
    except NotImplementedError as exc:
        raise ParameterError(
            f"the local-stiffness sensitivities need second derivatives the model does not "
            f"provide ({exc}); use definition='secant' or 'paper'"
        ) from None


def _ift_first(d):
    """dz/dθ = −R_z⁻¹·R_θ and dz/dT = −R_z⁻¹·R_T at a point."""
    J = d["R_z"]
    return -np.linalg.solve(J, d["R_th"]), -np.linalg.solve(J, d["R_T"])[:, 0]


class DesignSensitivities:
    """Elasticities ∂ln K_s/∂ln θ of the speed stiffness at one operating point, ranked.

    Attributes
    ----------
    K_s : float
        Stiffness at the operating point [N·m/rpm].
    definition, side : str
    f_s, T_l : float
    table : pandas.DataFrame
        Indexed by parameter key (``f_s`` for the supply frequency): ``value``,
        ``unit``, ``dK_dtheta`` [N·m/rpm per unit of θ], ``elasticity`` [-],
        ``kind`` (``parameter``, ``integer`` (continuous relaxation) or ``input``),
        ``rank`` (1 = largest abs(elasticity)), sorted by rank.

    Examples
    --------
    >>> import math
    >>> import ifmdh_tf
    >>> from ifmdh_tf.stiffness import design_sensitivities
    >>> p = ifmdh_tf.presets.paper()
    >>> s = design_sensitivities(p, 27.74, 100.0)             # secant, output side
    >>> round(s.K_s, 4)                                       # N·m/rpm
    0.9541
    >>> list(s.top(3).index)
    ['reducer.ratio', 'hydraulic_motor.D_m', 'reducer.efficiency']
    >>> e = float(s.table.loc["reducer.ratio", "elasticity"])
    >>> round(e, 2)                                           # K_s grows about as r²
    2.01
    >>> def k(r):
    ...     return float(ifmdh_tf.speed_stiffness(p.replace({"reducer.ratio": r}), 27.74, 100.0))
    >>> h = 1e-6                                              # cross-check: finite difference
    >>> bool(abs((math.log(k(1 + h)) - math.log(k(1.0))) / math.log(1 + h) - e) < 1e-4)
    True
    >>> s.table.loc["f_s", "kind"]                            # the frequency is an input
    'input'
    """

    def __init__(self, table, K_s, definition, side, f_s, T_l, params_name):
        self.table = table
        self.K_s = K_s
        self.definition = definition
        self.side = side
        self.f_s = f_s
        self.T_l = T_l
        self.params_name = params_name

    def to_dataframe(self):
        return self.table.copy()

    def to_dict(self) -> dict:
        rows = []
        for key, r in self.table.iterrows():
            rows.append({"key": key, "value": float(r["value"]), "unit": r["unit"],
                         "dK_dtheta": float(r["dK_dtheta"]), "elasticity": float(r["elasticity"]),
                         "kind": r["kind"], "rank": int(r["rank"])})  # fmt: skip
        return {"params": self.params_name, "definition": self.definition, "side": self.side,
                "f_s_Hz": self.f_s, "T_l_Nm": self.T_l, "K_s": self.K_s, "unit": "N·m/rpm",
                "sensitivities": rows}  # fmt: skip

    def top(self, n: int = 10):
        """The ``n`` largest elasticities."""
        return self.table.head(n)

    def plot(self, n: int = 15):
        """Horizontal bar chart of the ``n`` largest elasticities."""
        from .plotting import new_figure

        t = self.table.head(n).iloc[::-1]
        fig, axes = new_figure(1, 1, figsize=(7, 0.3 * len(t) + 1.2))
        ax = axes[0, 0]
        colors = ["tab:blue" if v > 0 else "tab:red" for v in t["elasticity"]]
        ax.barh(list(t.index), t["elasticity"], color=colors)
        ax.axvline(0, color="k", lw=0.8)
        ax.set_xlabel(f"∂ln K_s/∂ln θ ({self.definition}, {self.side} side)")
        ax.set_title(f"f_s = {self.f_s:g} Hz, T_l = {self.T_l:g} N·m, K_s = {self.K_s:.4g} N·m/rpm",
                     fontsize="small")  # fmt: skip
        ax.grid(True, axis="x", alpha=0.3)
        return fig

    def __repr__(self):
        head = ", ".join(f"{k} {v:+.3g}" for k, v in self.table["elasticity"].head(5).items())
        return (f"<DesignSensitivities {self.definition}/{self.side} of '{self.params_name}' at "
                f"f_s={self.f_s:g} Hz, T_l={self.T_l:g} N·m, K_s={self.K_s:.4g} N·m/rpm: "
                f"{head}, ...>")  # fmt: skip


def design_sensitivities(params, f_s: float, T_l: float, definition: str = "secant",
                         side: str = "output") -> DesignSensitivities:  # fmt: skip
    """Elasticity ∂ln K_s/∂ln θ of the speed stiffness for every model parameter, ranked.

    The derivatives are exact: the steady state z(θ) is differentiated through the
    implicit-function theorem on the steady-state equations of the symbolic model,
    ``dz/dθ = −(∂R/∂z)⁻¹·∂R/∂θ`` (and, for the local stiffness, which is itself a
    derivative, the second-order terms of the same equations).  The supply
    frequency is included as the row ``f_s`` (kind ``input``).  A parameter whose
    value is 0 has elasticity 0; its absolute derivative is in ``dK_dtheta``.

    Parameters
    ----------
    params : Params
    f_s : float
        Supply frequency [Hz].
    T_l : float
        Load torque [N·m] (for ``secant`` at T_l = 0 the local value is used, as in
        :func:`speed_stiffness`).
    definition : {"secant", "local", "paper"}
    side : {"output", "motor"}

    Returns
    -------
    DesignSensitivities

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.stiffness import design_sensitivities
    >>> s = design_sensitivities(ifmdh_tf.presets.paper(), 27.74, 100.0)
    >>> s.table.index[0]
    'reducer.ratio'
    >>> round(float(s.table.loc["motor.J_e", "elasticity"]), 12)   # inertia: no steady effect
    0.0
    """
    import pandas as pd

    from .params import field_info

    _check_choice("definition", definition, _DEFS3)
    _check_choice("side", side, SIDES)
    f_s, T_l = float(f_s), float(T_l)
    steady_state(params, f_s, T_l)  # raises if there is no stable steady state
    op = steady_state(params, f_s, T_l, check_stability=False)
    op0 = steady_state(params, f_s, 0.0, check_stability=False)
    sym = _sym_for(params)
    bound = codegen.bind(params)
    use_local = definition == "local" or (definition == "secant" and abs(T_l) < SECANT_ZERO_LOAD)
    fns = _sens_fns(model.signature(params), side, use_local)
    z1 = [float(op.x[i]) for i in sym.z_index]
    z0 = [float(op0.x[i]) for i in sym.z_index]
    d1 = fns(bound, z1, [f_s, T_l])
    d0 = fns(bound, z0, [f_s, 0.0])
    zt1, zT1 = _ift_first(d1)
    zt0, _ = _ift_first(d0)
    s = d1["s"][0, 0]
    s_th = d1["s_th"][0]
    dw1 = d1["y_z"][0] @ zt1 + d1["y_th"][0]  # d ω_l/dθ at the loaded point
    w1 = d1["y"][0, 0]
    if use_local:
        g = d1["y_z"][0] @ zT1 + d1["y_T"][0, 0]
        K = -s / g
        J = d1["R_z"]
        k = fns.ntheta
        Rzz = d1["R_zz"].reshape(3, 3, 3)  # [i, m, n] = ∂²R_i/∂z_m∂z_n
        Rzth = d1["R_zth"].reshape(3, 3, k)
        # d/dθ of (R_z·z_T + R_T = 0)
        dJ = np.einsum("imn,nj->imj", Rzz, zt1) + Rzth  # dR_z/dθ (3, 3, k)
        da = d1["R_Tz"] @ zt1 + d1["R_Tth"]  # dR_T/dθ (3, k)
        rhs = np.einsum("imj,m->ij", dJ, zT1) + da
        dzT = -np.linalg.solve(J, rhs)  # d z_T/dθ (3, k)
        dyz = (d1["y_zz"] @ zt1) + d1["y_zth"]  # d(y_z)/dθ (3, k)
        dg = zT1 @ dyz + d1["y_z"][0] @ dzT + d1["y_Tz"][0] @ zt1 + d1["y_Tth"][0]
        dlnK = s_th / s - dg / g
    elif definition == "secant":
        w0 = d0["y"][0, 0]
        dw0 = d0["y_z"][0] @ zt0 + d0["y_th"][0]
        K = s * T_l / (w0 - w1)
        dlnK = s_th / s - (dw0 - dw1) / (w0 - w1)
    else:  # paper, Eqs. (20)-(22)
        Te0 = d0["Te"][0, 0]
        dTe0 = d0["Te_z"][0] @ zt0 + d0["Te_th"][0]
        fac, fac_th = d1["fac"][0, 0], d1["fac_th"][0]
        wid, wid_th = d1["wid"][0, 0], d1["wid_th"][0]
        N = s * T_l + Te0 * fac
        D = wid - w1
        K = N / D
        dN = s_th * T_l + dTe0 * fac + Te0 * fac_th
        dlnK = dN / N - (wid_th - dw1) / D
    keys = list(sym.param_keys) + ["f_s"]
    flat = params.to_dict()
    values = np.array([float(flat[k]) if k in flat else float(bound.p[i])
                       for i, k in enumerate(sym.param_keys)] + [f_s])  # fmt: skip
    K_rpm = K / RPM
    rows = []
    for key, v, dl in zip(keys, values, dlnK, strict=True):
        if key == "f_s":
            unit, kind = "Hz", "input"
        else:
            info = field_info(key)
            unit = info["unit"]
            kind = "integer" if info.get("rule") == "positive_int" else "parameter"
        rows.append({"key": key, "value": v, "unit": unit, "dK_dtheta": K_rpm * dl,
                     "elasticity": v * dl, "kind": kind})  # fmt: skip
    table = pd.DataFrame(rows).set_index("key")
    order = np.argsort(-np.abs(table["elasticity"].to_numpy()), kind="stable")
    table = table.iloc[order]
    table["rank"] = np.arange(1, len(table) + 1)
    return DesignSensitivities(table, float(K_rpm), definition, side, f_s, T_l, params.name)


# ---------------------------------------------------------------------------------------------
# claims of Sections 6 and 8, recomputed
# ---------------------------------------------------------------------------------------------
def _drop_ideal(params, f_s, T):
    res = _core(params, np.full(np.shape(T), f_s, float), np.asarray(T, float), sides=("output",))
    q = res["output"]
    return (q["ideal_speed"] - q["speed"]) * RPM


def _k(params, f_s, T, definition, side="output"):
    f, TT = np.broadcast_arrays(np.asarray(f_s, float), np.asarray(T, float))
    res = _core(params, f.ravel(), TT.ravel(), sides=(side,))
    return (res[side][f"K_{definition}"] / RPM).reshape(f.shape)


def claims_table():
    """Every quantitative or trend claim of Sections 6 and 8, recomputed with the presets.

    Returns
    -------
    pandas.DataFrame
        One row per claim: ``id``, ``section``, ``claim`` (the paper's statement),
        ``paper`` (its number, if any), ``definition``, ``side``, ``computed`` (the
        toolbox's number), ``criterion`` (how "holds" is decided) and ``holds``.

    Examples
    --------
    >>> from ifmdh_tf.stiffness import claims_table
    >>> t = claims_table()
    >>> bool(t.set_index("id").loc["drop0_E1", "holds"])
    True
    """
    import pandas as pd

    from . import presets

    e1, e2 = presets.e_motor1(), presets.e_motor2()
    f10 = F_MOTOR_STUDY
    rows = []

    def add(cid, section, claim, paper, definition, side, computed, criterion, holds):
        rows.append({"id": cid, "section": section, "claim": claim, "paper": paper,
                     "definition": definition, "side": side, "computed": float(computed),
                     "criterion": criterion, "holds": bool(holds)})  # fmt: skip

    # --- Section 6.3.2: speed drops against the ideal speed at 27.74 Hz --------------------
    d1 = _drop_ideal(e1, f10, [0.0, 200.0])
    d2 = _drop_ideal(e2, f10, [0.0, 200.0])
    for cid, who, T, val, target in (("drop0_E1", "E-motor1", 0, d1[0], 48.0),
                                     ("drop0_E2", "E-motor2", 0, d2[0], 48.0),
                                     ("drop200_E1", "E-motor1", 200, d1[1], 262.0),
                                     ("drop200_E2", "E-motor2", 200, d2[1], 243.0)):  # fmt: skip
        add(cid, "6.3.2", f"{who}: speed drop against the ideal speed at {T} N·m, 27.74 Hz "
            f"is {'nearly ' if T == 0 else ''}{target:g} rpm", target, "drop vs ideal (Eq. 21)",
            "output", val, "within ±5 rpm", abs(val - target) <= 5.0)  # fmt: skip
    t1 = float(motor.breakdown(e1, f10)[1])
    t2 = float(motor.breakdown(e2, f10)[1])
    add("breakdown_equal", "6.3.2", "E-motor1 and E-motor2 have the same maximum torque",
        None, "Eq. (1) breakdown torque", "e-motor", t2 / t1, "ratio within 1e-9 of 1",
        abs(t2 / t1 - 1) < 1e-9)  # fmt: skip
    add("drop_diff_grows", "6.3.2",
        "the drop difference E-motor1 - E-motor2 grows with the load (0 -> 200 N·m)", None,
        "drop vs ideal (Eq. 21)", "output", (d1[1] - d2[1]) - (d1[0] - d2[0]),
        "> 0 rpm", (d1[1] - d2[1]) > (d1[0] - d2[0]))  # fmt: skip
    loads = np.arange(25.0, 201.0, 25.0)
    for definition in _DEFS3:
        k1 = _k(e1, f10, loads, definition)
        k2 = _k(e2, f10, loads, definition)
        rel = float(np.max(np.abs(k2 / k1 - 1)))
        add(f"motor_little_{definition}", "6.3.2",
            "the motor change (E-motor1 -> E-motor2) changes the speed stiffness little "
            "(max over 25-200 N·m of abs(K2/K1 - 1))", None, definition, "output", rel,
            "< 0.2 (an order below the reducer's x4)", rel < 0.2)  # fmt: skip
    # --- Section 6.3.1 / 8: load and frequency trends ----------------------------------------
    p = presets.paper()
    fr = np.array([15.0, 20.0, 27.74, 35.0, 42.5, 50.0])
    Tl = np.arange(25.0, 201.0, 25.0)
    for definition in _DEFS3:
        K = _k(p, fr[:, None], Tl[None, :], definition)
        dK_dT = np.diff(K, axis=1)
        frac = float(np.mean(dK_dT < 0))
        add(f"falls_with_load_{definition}", "6.3.1, 8",
            "at a fixed frequency the stiffness decreases as the load increases "
            "(share of load steps 25-200 N·m, 15-50 Hz, where K_s falls)", None, definition,
            "output", frac, "= 1 (falls at every step)", frac == 1.0)  # fmt: skip
        dK_df = np.diff(K, axis=0)
        frac = float(np.mean(dK_df > 0))
        add(f"rises_with_frequency_{definition}", "6.3.1, 8",
            "at the same load the stiffness is higher at a higher frequency / speed "
            "(share of frequency steps 15-50 Hz, 25-200 N·m, where K_s rises)", None,
            definition, "output", frac, "= 1 (rises at every step)", frac == 1.0)  # fmt: skip
        fall = 1 - K[:, -1] / K[:, 0]
        ratio = float(fall[0] / fall[-1])
        add(f"falls_faster_at_low_frequency_{definition}", "6.3.1",
            "at low frequency the stiffness decreases faster with the load (relative fall "
            "25 -> 200 N·m at 15 Hz over that at 50 Hz)", None, definition, "output", ratio,
            "> 1 with both falls > 0",
            bool(ratio > 1 and fall[0] > 0 and fall[-1] > 0))  # fmt: skip
        i, j = np.unravel_index(int(np.nanargmax(K)), K.shape)
        add(f"max_light_load_high_speed_{definition}", "6.3.1",
            "K_s is largest under light load and high speed (frequency [Hz] of the largest K_s "
            "on the 15-50 Hz x 25-200 N·m grid)", None, definition, "output", fr[i],
            "at 50 Hz and 25 N·m", bool(i == fr.size - 1 and j == 0))  # fmt: skip
    # the paper's explanation (hydraulic efficiency) fits a stiffness relative to the speed
    res = _core(p, np.repeat(fr, Tl.size), np.tile(Tl, fr.size), sides=("output",))
    q = res["output"]
    Krel = (q["torque"] * q["speed0"] / (q["speed0"] - q["speed"])).reshape(fr.size, Tl.size)
    frac = float(np.mean(np.diff(Krel, axis=0) > 0))
    add("rises_with_frequency_relative", "6.3.1, 8",
        "as rises_with_frequency, for the relative stiffness T_l·ω_0/(ω_0 − ω_l) (load per "
        "relative speed drop; not a definition of the paper)", None, "secant, relative",
        "output", frac, "= 1 (rises at every step)", frac == 1.0)  # fmt: skip
    D = np.array([_drop_ideal(p, f, Tl) for f in fr])
    frac = float(np.mean(np.diff(D, axis=0) > 0))
    add("drop_rises_with_frequency", "6.3.1",
        "the absolute output speed drop increases with the supply frequency (Fig. 9b; share of "
        "frequency steps where the drop against ideal rises)", None, "drop vs ideal (Eq. 21)",
        "output", frac, "= 1", frac == 1.0)  # fmt: skip
    # --- Section 6.3.3: reduction ratio ---------------------------------------------------------
    ds = ratio_study(p)
    for definition in _DEFS3:
        g = ds[f"gain_{definition}"].sel(side="output")
        for r, target in ((2.0, 4.0), (4.0, 16.0)):
            val = float(g.sel(ratio=r).mean())
            add(f"ratio{r:g}_{definition}", "6.3.3",
                f"reduction ratio {r:g} (η = 0.96) raises the output speed stiffness "
                f"by nearly {target:g} times (mean over 25-100 N·m at 400 rpm)", target,
                definition, "output", val, "within 10 %",
                abs(val / target - 1) <= 0.10)  # fmt: skip
        k = ds[f"K_s_{definition}"].sel(side="output").mean("T_l")
        slope = float(np.polyfit(np.log(ds["ratio"].values), np.log(k.values), 1)[0])
        add(f"ratio_square_{definition}", "6.3.3, 8",
            "the speed stiffness is proportional to the square of the reduction ratio "
            "(log-log slope of K_s against r)", 2.0, definition, "output", slope,
            "within 10 % of 2", abs(slope / 2 - 1) <= 0.10)  # fmt: skip
        go = ds[f"gain_{definition}"].sel(side="output", ratio=4.0).mean()
        gm = ds[f"gain_{definition}"].sel(side="motor", ratio=4.0).mean()
        add(f"output_beats_motor_{definition}", "6.3.3",
            "the output-side stiffness rises more with the ratio than the motor-side stiffness "
            "(gain at r = 4, output over motor side)", None, definition, "output/motor",
            float(go / gm), "> 1", float(go / gm) > 1)  # fmt: skip
    dm = ds["drop_noload_rpm"].sel(side="motor")
    frac = float(np.mean(np.diff(dm.values, axis=0) < 0))
    add("motor_drop_falls_with_ratio", "6.3.3",
        "the motor-side speed drop at the same load falls as the ratio rises (Fig. 11a; share "
        "of ratio steps)", None, "drop vs no-load", "motor", frac, "= 1", frac == 1.0)  # fmt: skip
    # --- Section 8: wear (leakage) lowers the stiffness -----------------------------------------
    worn = p.replace(
        {"pump.C_pp": 2 * p.pump.C_pp, "hydraulic_motor.C_pm": 2 * p.hydraulic_motor.C_pm}
    )
    k_new = float(_k(p, f10, 100.0, "secant"))
    k_worn = float(_k(worn, f10, 100.0, "secant"))
    add("wear_lowers_stiffness", "8",
        "more leakage (wear) lowers the speed stiffness (K_s with C_pp, C_pm doubled over "
        "nominal, 27.74 Hz, 100 N·m)", None, "secant", "output", k_worn / k_new, "< 1",
        k_worn < k_new)  # fmt: skip
    # --- Section 8: the reducer has the greatest effect ------------------------------------------
    sens = design_sensitivities(p, f10, 100.0, "secant")
    tab = sens.table[sens.table["kind"] != "input"]
    top = tab.index[0]
    add("reducer_greatest", "8",
        "the output reducer has the greatest effect on the speed stiffness (∂ln K_s/∂ln r "
        f"at 27.74 Hz, 100 N·m; largest is '{top}')", None, "secant", "output",
        float(tab.loc["reducer.ratio", "elasticity"]), "reducer.ratio ranks first among parameters",
        top == "reducer.ratio")  # fmt: skip
    return pd.DataFrame(rows)


def claims_markdown(table=None, sensitivities: bool = True) -> str:
    """The claims table and the sensitivity ranking as Markdown (see :func:`write_claims`).

    Parameters
    ----------
    table : pandas.DataFrame, optional
        A :func:`claims_table` result, or any subset of its rows (default: computed).
    sensitivities : bool
        Append the ranking of :func:`design_sensitivities` for the three definitions.

    Returns
    -------
    str
        Markdown: a title, notes and one table row per claim (``holds`` as ``yes`` or
        ``**no**``).

    Examples
    --------
    >>> from ifmdh_tf.stiffness import claims_markdown, claims_table
    >>> t = claims_table()
    >>> md = claims_markdown(t[t["id"] == "breakdown_equal"], sensitivities=False)
    >>> md.splitlines()[0]
    '# Claims of Sections 6 and 8, recomputed'
    >>> row = md.splitlines()[-1]
    >>> row.split(" | ")[0], row.split(" | ")[-1]
    ('| breakdown_equal', 'yes |')
    """
    t = claims_table() if table is None else table

    def fmt(v):
        if v is None or (isinstance(v, float) and not math.isfinite(v)):
            return ""
        return f"{v:.4g}"

    lines = [
        "# Claims of Sections 6 and 8, recomputed",
        "",
        "Generated by `ifmdh_tf.stiffness.write_claims()` from the presets (`paper` = `e_motor1`,",
        "`e_motor2`); do not edit by hand.  `tests/test_stiffness.py` fails when a value changes.",
        "Stiffness values are N·m/rpm; speed drops are rpm; `paper` is Eqs. (20)-(22) as printed.",
        "",
        "| id | section | claim | paper | definition | side | computed | criterion | holds |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for _, r in t.iterrows():
        lines.append(
            f"| {r['id']} | {r['section']} | {r['claim']} | {fmt(r['paper'])} | {r['definition']} "
            f"| {r['side']} | {fmt(r['computed'])} | {r['criterion']} | "
            f"{'yes' if r['holds'] else '**no**'} |"
        )
    lines.append("")
    if sensitivities:
        lines += _sensitivity_markdown()
    return "\n".join(lines)


def _sensitivity_markdown(n: int = 12) -> list:
    from . import presets

    p = presets.paper()
    f, T = F_MOTOR_STUDY, 100.0
    out = [
        f"## Design sensitivities of `paper` at {f:g} Hz, {T:g} N·m (output side)",
        "",
        "Elasticity ∂ln K_s/∂ln θ: the % change of K_s per % change of the parameter, from",
        "`design_sensitivities` (implicit-function theorem on the steady-state equations).",
        "`f_s` is the operating frequency, not a parameter.  Integer parameters (pole pairs,",
        "phases, pistons) are treated as continuous.",
        "",
    ]
    tabs = {d: design_sensitivities(p, f, T, d).table for d in ("secant", "local", "paper")}
    out.append("| rank | secant | elasticity | local | elasticity | paper | elasticity |")
    out.append("|---|---|---|---|---|---|---|")
    for k in range(n):
        cells = []
        for d in ("secant", "local", "paper"):
            t = tabs[d]
            cells += [f"`{t.index[k]}`", f"{t['elasticity'].iloc[k]:+.4g}"]
        out.append(f"| {k + 1} | " + " | ".join(cells) + " |")
    t = tabs["secant"]
    none = [k for k in t.index if t.loc[k, "value"] != 0 and abs(t.loc[k, "elasticity"]) < 1e-12]
    at0 = [f"{k} (dK_s/dθ = {t.loc[k, 'dK_dtheta']:.3g} N·m/rpm per {t.loc[k, 'unit']})"
           for k in t.index if t.loc[k, "value"] == 0]  # fmt: skip
    out += ["", f"No steady-state effect (elasticity 0 to rounding): {', '.join(none)}.", ""]
    if at0:
        out += [f"Parameters at 0 in the preset (elasticity 0 by definition), secant: "
                f"{'; '.join(at0)}.", ""]  # fmt: skip
    return out


def write_claims(path="docs/claims.md", json_path=None) -> Path:
    """Write the claims table as Markdown (and, optionally, the values as JSON).

    Parameters
    ----------
    path : path
        Markdown file (:func:`claims_markdown`); parent directories are created.
    json_path : path, optional
        Also write claim id -> ``{"computed", "holds", "definition"}`` as JSON.

    Returns
    -------
    pathlib.Path
        ``path``.

    Examples
    --------
    >>> import json, shutil, tempfile
    >>> from pathlib import Path
    >>> from ifmdh_tf.stiffness import write_claims
    >>> d = Path(tempfile.mkdtemp())
    >>> md = write_claims(d / "docs" / "claims.md", json_path=d / "claims.json")
    >>> md.name, md.read_text(encoding="utf-8").startswith("# Claims of Sections 6 and 8")
    ('claims.md', True)
    >>> c = json.loads((d / "claims.json").read_text(encoding="utf-8"))
    >>> c["drop200_E2"]["holds"], round(c["drop200_E2"]["computed"], 1)   # 243 rpm in the paper
    (True, 243.0)
    >>> shutil.rmtree(d)
    """
    t = claims_table()
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(claims_markdown(t), encoding="utf-8")
    if json_path is not None:
        rows = {r["id"]: {"computed": r["computed"], "holds": r["holds"],
                          "definition": r["definition"]} for _, r in t.iterrows()}  # fmt: skip
        Path(json_path).write_text(
            json.dumps(rows, indent=1, sort_keys=True) + "\n", encoding="utf-8"
        )
    return p


# ---------------------------------------------------------------------------------------------
# command line
# ---------------------------------------------------------------------------------------------
def cli_stiffness(args) -> int:
    """``ifmdh stiffness``: stiffness at one frequency and one or more loads.

    Every requested point must have a stable steady state (else one-line error, exit 2).

    Parameters
    ----------
    args : argparse.Namespace
        ``params``, ``f_s`` [Hz], ``T_l`` (list of N·m), ``definition``, ``side``, ``json``
        (see :func:`ifmdh_tf.cli.build_parser`).

    Returns
    -------
    int
        0; the table (or one JSON object) is printed on stdout.

    Raises
    ------
    OperatingPointError
        For a load without a stable steady state.

    Examples
    --------
    >>> import contextlib, io, json
    >>> from ifmdh_tf.cli import main
    >>> out = io.StringIO()
    >>> with contextlib.redirect_stdout(out):
    ...     code = main(["stiffness", "--params", "paper", "--f-s", "27.74", "--T-l", "50,100",
    ...                  "--definition", "secant", "--json"])
    >>> d = json.loads(out.getvalue())
    >>> code, d["unit"], [round(k, 3) for k in d["K_s"]], [round(v, 1) for v in d["drop_rpm"]]
    (0, 'N·m/rpm', [0.961, 0.954], [52.0, 104.8])
    >>> main(["stiffness", "--params", "paper", "--f-s", "27.74", "--T-l", "5000",
    ...       "--definition", "local"])                     # beyond breakdown: error on stderr
    2
    """
    import sys

    from .params import load_params

    if args.definition == "dynamic":
        from .design import cli_dynamic_stiffness

        return cli_dynamic_stiffness(args)
    params = load_params(args.params)
    T = np.asarray(args.T_l, float)
    ks = speed_stiffness(params, args.f_s, T, definition=args.definition, side=args.side)
    bad = np.flatnonzero(~np.atleast_1d(ks.ok))
    if bad.size:
        k = int(bad[0])
        reason = np.atleast_1d(ks.reason)[k]
        raise OperatingPointError(
            f"no stiffness at f_s = {args.f_s:g} Hz, T_l = {T[k]:g} N·m: {reason}",
            f_s=args.f_s, T_l=float(T[k]),
        )  # fmt: skip
    if args.json:
        print(json.dumps(ks.to_dict()))
        return 0
    print(f"# speed stiffness ({args.definition}, {args.side} side) of '{params.name}' "
          f"at f_s = {args.f_s:g} Hz [N·m/rpm]")  # fmt: skip
    head = f"{'T_l_Nm':>10s} {'K_s':>14s} {'speed_rpm':>12s}"
    if ks.drop_rpm is not None:
        head += f" {'drop_rpm':>12s}"
    print(head)
    drop = None if ks.drop_rpm is None else np.atleast_1d(ks.drop_rpm)
    for k, t in enumerate(T):
        line = (
            f"{t:10.4g} {np.atleast_1d(ks.value)[k]:14.6f} {np.atleast_1d(ks.speed_rpm)[k]:12.4f}"
        )
        if drop is not None:
            line += f" {drop[k]:12.4f}"
        print(line)
    if args.definition == "secant" and np.any(np.abs(T) < SECANT_ZERO_LOAD):
        print("note: at T_l = 0 the secant stiffness is its limit, the local stiffness",
              file=sys.stderr)  # fmt: skip
    return 0
