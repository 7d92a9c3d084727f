"""Speed stiffness (paper Section 6, :ref:`model-stiffness`): the four definitions.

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

The elasticities ``∂ln K_s/∂ln θ`` of every model parameter are in
:mod:`ifmdh_tf.analysis.stiffness_sensitivity`; the three studies of the paper's Section 6.3
and their figures in :mod:`ifmdh_tf.paper.studies`, the claims of Sections 6 and 8
in :mod:`ifmdh_tf.paper.claims`.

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

import numpy as np
from numpy.lib.mixins import NDArrayOperatorsMixin

from ..errors import OperatingPointError, ParameterError
from ..numeric import codegen
from ..physics import model
from .steady import steady_state
from .stiffness_symbolic import SIDES, symbolic_for

__all__ = [
    "DEFINITIONS",
    "STATIC_DEFINITIONS",
    "SIDES",
    "speed_stiffness",
    "SpeedStiffness",
    "cli_stiffness",
]

DEFINITIONS = ("paper", "secant", "local", "dynamic")
#: the definitions that have a value at a steady state (``dynamic`` is a frequency response)
STATIC_DEFINITIONS = ("paper", "secant", "local")
#: rad/s -> rpm
RPM = 30.0 / math.pi
#: abs(T_l) below which the secant is replaced by its T_l -> 0 limit (the local value) [N·m]
SECANT_ZERO_LOAD = 1e-6


def check_choice(name, value, allowed):
    if value not in allowed:
        raise ParameterError(f"{name} must be one of {', '.join(allowed)}; got {value!r}")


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
def stiffness_arrays(params, f, T, *, sides=SIDES, op=None, want_df=False):
    """Stiffness quantities at flat arrays ``f`` [Hz], ``T`` [N·m] (same length).

    Returns a dict: ``op`` (loaded SteadyState), ``reason`` (str array) and per side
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
    sym = symbolic_for(params)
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

    Behaves like its ``value`` in arithmetic (``float(ks)``, ``np.asarray(ks)``,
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

    def plot(self, *, ax=None):
        """K_s against load (or frequency); abs(K_s(jω)) and phase for ``dynamic``.

        ``ax``: the Axes (two for ``dynamic``) to draw into; returns the Figure.
        """
        from ..support.plotting import new_figure

        f, T = np.broadcast_arrays(np.asarray(self.f_s, float), np.asarray(self.T_l, float))
        if self.definition == "dynamic":
            fig, axes = new_figure(2, 1, sharex=True, ax=ax)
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
        fig, axes = new_figure(1, 1, ax=ax)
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


def speed_stiffness(params, f_s, T_l, *, definition: str = "secant", side: str = "output",
                    omega=None) -> SpeedStiffness:  # fmt: skip
    """Speed stiffness of the drive at steady operating point(s) (:ref:`model-stiffness`) [N·m/rpm].

    Parameters
    ----------
    params : Params, str or Mapping
        Parameter set, preset name, path or dotted overrides
        (:func:`~ifmdh_tf.parameters.files.as_params`).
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
        Angular frequencies [rad/s] for ``dynamic`` (default 0.1 ... 1000 rad/s); refused
        for the other definitions, which have no frequency.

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
        For an unknown definition or side, or ``omega`` without ``definition="dynamic"``.

    Examples
    --------
    >>> import ifmdh_tf
    >>> p = ifmdh_tf.presets.paper()
    >>> ks = ifmdh_tf.speed_stiffness(p, 27.74, 100.0, definition="local")
    >>> bool(0.1 < float(ks) < 10)
    True
    >>> kd = ifmdh_tf.speed_stiffness(p, 27.74, 100.0, definition="dynamic", omega=[1e-6])
    >>> kd.shape                                       # one point, one frequency
    (1,)
    >>> bool(abs(kd[0] - float(ks)) < 1e-6 * float(ks))   # K_s(j0) is the local stiffness
    True
    """
    from ..parameters.files import as_params

    params = as_params(params)
    check_choice("definition", definition, DEFINITIONS)
    check_choice("side", side, SIDES)
    if omega is not None and definition != "dynamic":
        raise ParameterError(
            f"omega is only used with definition='dynamic' (got definition={definition!r})"
        )
    f_arr, T_arr = np.broadcast_arrays(np.asarray(f_s, float), np.asarray(T_l, float))
    shape = f_arr.shape
    scalar = shape == ()
    if scalar:
        steady_state(params, float(f_arr), float(T_arr))  # raises for no (stable) steady state
    res = stiffness_arrays(params, f_arr, T_arr, sides=(side,))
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
        vals = dynamic_arrays(params, f_arr.ravel(), T_arr.ravel(), res["op"], side, w)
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


def dynamic_arrays(params, f, T, op, side, w):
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

    from ..parameters.files import load_params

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
