"""Speed controllers: the PI with anti-windup, the steady-state feedforward, the file format.

A controller file (TOML) holds one ``[controller]`` table::

    [controller]
    kind = "pi"                # PI on the output-speed error n_T_ref − n_T [rpm]
    K_p = 0.003                # Hz per rpm
    K_i = 0.08                 # Hz per (rpm·s)
    anti_windup = "clamp"      # "clamp", "back_calculation" (then T_t, s) or "none"
    feedforward = false        # true: add the f_s whose steady n_T is n_T_ref at the present T_l

The PI is written once as sympy expressions (:func:`pi_equations`), with the
error ``e = n_T_ref − 30/π·ω_T`` [rpm], the command ``v = K_p·e + x_i + f_ff`` and
its value at the inverter limits ``u = clamp(v, f_min, f_max)`` (the PI's output,
the commanded f_s [Hz]); the integrator state ``x_i`` [Hz] obeys

* ``none``: ``ẋ_i = K_i·e``;
* ``clamp`` (integrator clamping): ``ẋ_i = K_i·e`` except while the integral part
  ``x_i + f_ff`` is at or beyond a limit and ``e`` drives it further out, where
  ``ẋ_i = 0`` (tested on the integral part rather than on ``v``, so the switch does not
  chatter as ``K_p·e`` moves);
* ``back_calculation``: ``ẋ_i = K_i·e + (u − v)/T_t``.

Without an ``[inverter]`` section there are no limits and the three coincide.

Examples
--------
>>> from ifmdh_tf.closed_loop import controller
>>> c = controller.Controller(K_p=0.003, K_i=0.08)
>>> c.anti_windup, c.feedforward
('clamp', False)
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path

import control as ct
import numpy as np
import sympy as sp

from ..errors import ParameterError
from ..numeric import codegen
from ..physics import model
from . import inverter

__all__ = [
    "Controller",
    "load_controller",
    "check_limits",
    "pi_equations",
    "pi_system",
    "feedforward_system",
    "steady_frequency",
]

RPM = 30 / math.pi
N_REF = sp.Symbol("n_T_ref", real=True)
OMEGA_T = sp.Symbol("omega_T", real=True)
F_FF = sp.Symbol("f_ff", real=True)
X_I = sp.Symbol("x_i", real=True)
WINDUP = ("clamp", "back_calculation", "none")


@dataclass(frozen=True, kw_only=True)
class Controller:
    """A validated PI speed controller (units: Hz, rpm, s).

    Parameters
    ----------
    K_p : float
        Proportional gain [Hz/rpm], >= 0.
    K_i : float
        Integral gain [Hz/(rpm·s)], >= 0.
    anti_windup : {"clamp", "back_calculation", "none"}
    T_t : float, optional
        Tracking time constant of back-calculation [s], > 0 (required for it).
    feedforward : bool
        Add the steady-state feedforward f_s(n_T_ref, T_l).
    kind : {"pi"}

    Examples
    --------
    >>> from ifmdh_tf.closed_loop.controller import Controller
    >>> Controller(K_p=-1.0, K_i=0.1)
    Traceback (most recent call last):
    ...
    ifmdh_tf.errors.ParameterError: controller 'K_p' = -1.0 must be >= 0 (Hz per rpm)
    """

    K_p: float
    K_i: float
    anti_windup: str = "clamp"
    T_t: float | None = None
    feedforward: bool = False
    kind: str = "pi"

    def __post_init__(self):
        if self.kind != "pi":
            raise ParameterError(f"controller 'kind' = {self.kind!r} is not supported (only 'pi')")
        for name, unit in (("K_p", "Hz per rpm"), ("K_i", "Hz per (rpm·s)")):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ParameterError(f"controller '{name}' = {v!r} must be a finite number")
            if v < 0:
                raise ParameterError(f"controller '{name}' = {v!r} must be >= 0 ({unit})")
            object.__setattr__(self, name, float(v))
        if self.K_p == 0 and self.K_i == 0:
            raise ParameterError("controller 'K_p' and 'K_i' are both zero (no feedback)")
        if self.anti_windup not in WINDUP:
            raise ParameterError(
                f"controller 'anti_windup' = {self.anti_windup!r}; expected one of {WINDUP}"
            )
        if self.anti_windup == "back_calculation":
            T_t = self.T_t
            if T_t is None or isinstance(T_t, bool) or not isinstance(T_t, (int, float)):
                raise ParameterError("controller 'T_t' (s) is required for back_calculation")
            if not (math.isfinite(T_t) and T_t > 0):
                raise ParameterError(f"controller 'T_t' = {T_t!r} must be > 0 (s)")
            object.__setattr__(self, "T_t", float(T_t))
        elif self.T_t is not None:
            raise ParameterError(
                "controller 'T_t' is only used with anti_windup = 'back_calculation'"
            )
        if not isinstance(self.feedforward, bool):
            raise ParameterError(
                f"controller 'feedforward' = {self.feedforward!r} must be true/false"
            )

    @classmethod
    def from_dict(cls, data) -> Controller:
        """From the ``[controller]`` table (strict keys)."""
        keys = [f.name for f in fields(cls)]
        bad = sorted(set(data) - set(keys))
        if bad:
            raise ParameterError(f"unknown controller key '{bad[0]}'; expected: {', '.join(keys)}")
        for k in ("K_p", "K_i"):
            if k not in data:
                raise ParameterError(f"missing controller key '{k}'")
        return cls(**dict(data))

    def to_dict(self) -> dict:
        return {
            f.name: getattr(self, f.name) for f in fields(self) if getattr(self, f.name) is not None
        }


def load_controller(path) -> Controller:
    """Read a controller file (TOML with a ``[controller]`` table); a Controller passes through.

    Raises
    ------
    ParameterError
        Missing file, invalid TOML, an unknown key or a value that breaks a rule.

    Examples
    --------
    >>> import tempfile, pathlib, ifmdh_tf
    >>> f = pathlib.Path(tempfile.mkdtemp()) / "pi.toml"
    >>> _ = f.write_text('[controller]\\nkind = "pi"\\nK_p = 0.003\\nK_i = 0.08\\n')
    >>> ifmdh_tf.load_controller(f).K_i
    0.08
    """
    if isinstance(path, Controller):
        return path
    p = Path(path)
    if not p.is_file():
        raise ParameterError(f"controller file '{p}' not found")
    try:
        with p.open("rb") as fh:
            data = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"controller file '{p}' is not valid TOML: {exc}") from None
    extra = sorted(set(data) - {"controller"})
    if extra or not isinstance(data.get("controller"), dict):
        what = f"unknown section '[{extra[0]}]'" if extra else "no '[controller]' table"
        raise ParameterError(f"{p}: {what}")
    try:
        return Controller.from_dict(data["controller"])
    except ParameterError as exc:
        raise ParameterError(f"{p}: {exc}") from None


def _value(v):
    """A gain or limit as a sympy number, or unchanged when it is already symbolic."""
    return v if isinstance(v, sp.Basic) else sp.Float(v)


def pi_equations(ctrl, inv) -> tuple:
    """``(rhs of x_i, output u)``: the PI as expressions of N_REF, OMEGA_T, F_FF, X_I.

    ``ctrl`` and ``inv`` may also hold sympy symbols for the gains (``K_p``, ``K_i``,
    ``T_t``) and limits, as the generated code of the loop uses to serve every
    controller of one structure (anti-windup, feedforward, limits) with one function.

    Examples
    --------
    >>> from ifmdh_tf.closed_loop import controller
    >>> c = controller.Controller(K_p=0.01, K_i=0.1, anti_windup="none")
    >>> dx, u = controller.pi_equations(c, None)
    >>> float(u.subs({controller.N_REF: 100, controller.OMEGA_T: 0, controller.F_FF: 0,
    ...               controller.X_I: 2}))
    3.0
    """
    e = N_REF - sp.Float(RPM) * OMEGA_T
    v = _value(ctrl.K_p) * e + X_I + (F_FF if ctrl.feedforward else 0)
    Ki = _value(ctrl.K_i)
    if inv is None:
        return Ki * e, v
    lo, hi = _value(inv.f_min), _value(inv.f_max)
    u = inverter.clamp(v, lo, hi)
    if ctrl.anti_windup == "clamp":
        x = X_I + (F_FF if ctrl.feedforward else 0)
        stop = model.step(x - hi) * model.step(e) + model.step(lo - x) * model.step(-e)
        dx = Ki * e * (1 - stop)
    elif ctrl.anti_windup == "back_calculation":
        dx = Ki * e + (u - v) / _value(ctrl.T_t)
    else:
        dx = Ki * e
    return dx, u


def check_limits(params, ctrl) -> None:
    """Refuse a controller whose anti-windup has no limit to act at.

    Anti-windup (``"clamp"``, ``"back_calculation"``) stops or bleeds the integrator at the
    ``[inverter]`` limits; a parameter set without an ``[inverter]`` has no finite limit,
    so the setting would silently do nothing.

    Parameters
    ----------
    params : Params
    ctrl : Controller or None
        None (open loop) passes.

    Raises
    ------
    ParameterError
        Naming the setting, when ``ctrl.anti_windup`` is not ``"none"`` and ``params`` has
        no ``[inverter]``.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop import controller
    >>> c = controller.Controller(K_p=0.003, K_i=0.08)            # anti_windup = "clamp"
    >>> controller.check_limits(ifmdh_tf.presets.paper(), c)      # 0-70 Hz: limits to act at
    >>> free = ifmdh_tf.presets.paper().replace({"inverter": None})
    >>> controller.check_limits(free, c)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ifmdh_tf.errors.ParameterError: controller 'anti_windup' = 'clamp' needs a finite limit ...
    """
    if ctrl is None or ctrl.anti_windup == "none" or params.inverter is not None:
        return
    raise ParameterError(
        f"controller 'anti_windup' = {ctrl.anti_windup!r} needs a finite limit to act at, and "
        "the parameter set has no [inverter] (f_min, f_max); add one, or set "
        'anti_windup = "none"'
    )


def pi_system(params, ctrl, *, name: str = "pi") -> ct.NonlinearIOSystem:
    """The PI (with its anti-windup at the ``[inverter]`` limits) as a python-control system.

    Inputs ``n_T_ref`` [rpm], ``omega_T`` [rad/s] (and ``f_ff`` [Hz] with feedforward);
    state ``x_i`` [Hz]; output ``f_cmd`` [Hz].

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop import controller
    >>> pi = controller.pi_system(ifmdh_tf.presets.paper(),
    ...                           controller.Controller(K_p=0.003, K_i=0.08))
    >>> pi.input_labels, pi.state_labels, pi.output_labels
    (['n_T_ref', 'omega_T'], ['x_i'], ['f_cmd'])
    """
    from ..parameters.files import as_params

    params = as_params(params)
    ctrl = load_controller(ctrl)
    check_limits(params, ctrl)
    dx, u = pi_equations(ctrl, params.inverter)
    args = [[X_I], [N_REF, OMEGA_T, F_FF]]
    f_dx = codegen.lambdify(args, [dx], vectorised=False)
    f_u = codegen.lambdify(args, [u], vectorised=False)
    ff = ctrl.feedforward

    def sig(x, w):
        return [float(x[0])], [float(w[0]), float(w[1]), float(w[2]) if ff else 0.0]

    def updfcn(t, x, w, _p):
        return np.array(f_dx(*sig(x, w)), dtype=float)

    def outfcn(t, x, w, _p):
        return np.array(f_u(*sig(x, w)), dtype=float)

    inputs = ["n_T_ref", "omega_T"] + (["f_ff"] if ff else [])
    return ct.nlsys(updfcn, outfcn, inputs=inputs, outputs=["f_cmd"], states=["x_i"], name=name)


def steady_frequency(params, n_T_rpm: float, T_l: float, *, f0: float | None = None) -> float:
    """The supply frequency [Hz] whose steady output speed is ``n_T_rpm`` at load ``T_l``.

    Newton on the steady equations of the 7 plant states and f_s together, the output
    speed being the eighth equation, from a first guess at f_s = ``f0`` (else the
    synchronous estimate); a secant iteration on :func:`~ifmdh_tf.steady_state` takes
    over should Newton fail or leave the stable branch of the e-motor
    (:func:`ifmdh_tf.closed_loop.setpoint.speed_point`; no inverter limits applied).

    Raises
    ------
    OperatingPointError
        When no steady state reaches the speed (beyond breakdown).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop.controller import steady_frequency
    >>> p = ifmdh_tf.presets.paper()
    >>> f = steady_frequency(p, 700.0, 100.0)
    >>> round(ifmdh_tf.steady_state(p, f, 100.0)["n_T_rpm"], 6)
    700.0
    """
    from .setpoint import speed_point

    return speed_point(params, n_T_rpm, T_l, f0=f0)[0]


def feedforward_system(params, *, name: str = "feedforward") -> ct.NonlinearIOSystem:
    """Static steady-state feedforward: inputs ``n_T_ref`` [rpm], ``T_l`` [N·m]; output ``f_ff``.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop import controller
    >>> ff = controller.feedforward_system(ifmdh_tf.presets.paper())
    >>> round(float(ff.output(0.0, [], [700.0, 0.0])[0]), 3) > 0
    True
    """
    from .setpoint import speed_point

    last: dict = {"f": None, "x": None}

    def outfcn(t, x, w, _p):
        f, xs = speed_point(params, float(w[0]), float(w[1]), f0=last["f"], x0=last["x"])
        last["f"], last["x"] = f, xs
        return np.array([f])

    return ct.nlsys(None, outfcn, inputs=["n_T_ref", "T_l"], outputs=["f_ff"], name=name)
