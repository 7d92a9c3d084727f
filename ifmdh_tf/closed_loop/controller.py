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
  chatter as ``K_p·e`` moves); with a ramp limit the integrator also sees the
  rate-limited command ``f_r`` (:mod:`.inverter`): while the integral part is ahead of
  ``f_r`` by more than the ramp's linear band ``ramp·τ_r`` and ``e`` drives it further,
  it moves with ``f_r`` at the ramp rate instead of integrating;
* ``back_calculation``: ``ẋ_i = K_i·e + (f_fed − v)/T_t``, ``f_fed`` the command the
  motor is fed (``u``, or ``f_r`` with a ramp limit).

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
from .inverter import sym_value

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
Y_F = sp.Symbol("y_f", real=True)  # the measurement filter's state [rpm]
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
    sample_time : float, optional
        Sample time [s] of a sampled PI (sampled reading, zero-order-hold command).
    filter_tau : float, optional
        Time constant [s] of the first-order filter of the speed reading the PI acts on:
        ``τ·ẏ_f = y − y_f`` for a continuous PI, its exact discretisation
        ``y_f,k = a·y_f,k−1 + (1 − a)·y_k`` (``a = exp(−T/τ)``) on the samples of a sampled one.
    schedule : sequence of dict, optional
        ``[[controller.schedule]]`` entries (checked by ``check_schedule``).

    Examples
    --------
    >>> from ifmdh_tf.closed_loop.controller import Controller
    >>> Controller(K_p=-1.0, K_i=0.1)
    Traceback (most recent call last):
    ...
    ifmdh_tf.errors.ParameterError: controller 'K_p' = -1.0 must be >= 0 (Hz per rpm)
    """

    K_p: float = None  # type: ignore[assignment]  # required unless a schedule gives it
    K_i: float = None  # type: ignore[assignment]
    anti_windup: str = "clamp"
    T_t: float | None = None
    feedforward: bool = False
    kind: str = "pi"
    sample_time: float | None = None
    filter_tau: float | None = None
    schedule: tuple | None = None

    def __post_init__(self):
        if self.kind != "pi":
            raise ParameterError(f"controller 'kind' = {self.kind!r} is not supported (only 'pi')")
        if self.schedule is not None:
            sched = check_schedule(self.schedule)
            object.__setattr__(self, "schedule", sched)
            for i, name in ((2, "K_p"), (3, "K_i")):
                if getattr(self, name) is None:  # the gains of the first entry
                    object.__setattr__(self, name, sched[1][0][i - 1])
        for name in ("K_p", "K_i"):
            if getattr(self, name) is None:
                raise ParameterError(f"missing controller key '{name}'")
        for name in ("sample_time", "filter_tau"):
            v = getattr(self, name)
            if v is None:
                continue
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ParameterError(f"controller '{name}' = {v!r} must be a finite number (s)")
            if v <= 0:
                raise ParameterError(f"controller '{name}' = {v!r} must be > 0 (s)")
            object.__setattr__(self, name, float(v))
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
            if k not in data and "schedule" not in data:
                raise ParameterError(f"missing controller key '{k}'")
        return cls(**dict(data))

    def gains(self, n_T_ref, f_s=None) -> tuple:
        """``(K_p, K_i)`` at set point ``n_T_ref`` [rpm] or supply frequency ``f_s`` [Hz]:
        the schedule's linear interpolation (held beyond its ends), else the fixed gains.

        Examples
        --------
        >>> from ifmdh_tf.closed_loop.controller import Controller
        >>> c = Controller(schedule=[{"n_T_ref": 300.0, "K_p": 0.002, "K_i": 0.05},
        ...                          {"n_T_ref": 900.0, "K_p": 0.004, "K_i": 0.11}])
        >>> [round(float(g), 6) for g in c.gains(600.0)]
        [0.003, 0.08]
        """
        if self.schedule is None:
            return self.K_p, self.K_i
        key, rows = self.schedule
        s = n_T_ref if key == "n_T_ref" else f_s
        at = np.array(rows, float)
        return float(np.interp(s, at[:, 0], at[:, 1])), float(np.interp(s, at[:, 0], at[:, 2]))

    def at(self, n_T_ref, f_s=None) -> Controller:
        """This controller with its gains fixed at their scheduled values at an operating
        point (:meth:`gains`); itself when it has no schedule.

        Examples
        --------
        >>> from ifmdh_tf.closed_loop.controller import Controller
        >>> c = Controller(schedule=[{"n_T_ref": 300.0, "K_p": 0.002, "K_i": 0.05},
        ...                          {"n_T_ref": 900.0, "K_p": 0.004, "K_i": 0.11}])
        >>> c.at(900.0).K_p, c.at(900.0).schedule
        (0.004, None)
        """
        if self.schedule is None:
            return self
        import dataclasses

        K_p, K_i = self.gains(n_T_ref, f_s)
        return dataclasses.replace(self, K_p=K_p, K_i=K_i, schedule=None)

    def to_dict(self) -> dict:
        out = {
            f.name: getattr(self, f.name) for f in fields(self) if getattr(self, f.name) is not None
        }
        if self.schedule is not None:
            key, rows = self.schedule
            out["schedule"] = [{key: s, "K_p": kp, "K_i": ki} for s, kp, ki in rows]
            out.pop("K_p"), out.pop("K_i")
        return out


SCHEDULE_KEYS = ("n_T_ref", "f_s")


def check_schedule(schedule) -> tuple:
    """``(key, ((s, K_p, K_i), ...))`` of ``[[controller.schedule]]`` tables (or that form).

    At least two entries, one key (``n_T_ref`` [rpm] or ``f_s`` [Hz]) in every entry,
    strictly ascending, gains finite and >= 0.

    Raises
    ------
    ParameterError
        One line naming the entry and what is wrong.

    Examples
    --------
    >>> from ifmdh_tf.closed_loop.controller import check_schedule
    >>> check_schedule([{"f_s": 20.0, "K_p": 0.1, "K_i": 1.0}, {"f_s": 10.0, "K_p": 0.1,
    ...                 "K_i": 1.0}])
    Traceback (most recent call last):
    ...
    ifmdh_tf.errors.ParameterError: controller schedule: 'f_s' must ascend (entry 2: 10.0 ...
    """
    if isinstance(schedule, tuple) and len(schedule) == 2 and schedule[0] in SCHEDULE_KEYS:
        key, rows = schedule
        schedule = [{key: s, "K_p": kp, "K_i": ki} for s, kp, ki in rows]
    if not isinstance(schedule, (list, tuple)) or not all(isinstance(e, dict) for e in schedule):
        raise ParameterError("controller schedule must be [[controller.schedule]] tables")
    if len(schedule) < 2:
        raise ParameterError(f"controller schedule has {len(schedule)} entry; at least two")
    keys = set()
    rows = []
    for i, entry in enumerate(schedule, 1):
        key = [k for k in entry if k in SCHEDULE_KEYS]
        bad = sorted(set(entry) - {*SCHEDULE_KEYS, "K_p", "K_i"})
        if bad:
            raise ParameterError(f"controller schedule entry {i}: unknown key '{bad[0]}'")
        if len(key) != 1:
            raise ParameterError(
                f"controller schedule entry {i}: give exactly one of 'n_T_ref' (rpm), 'f_s' (Hz)"
            )
        keys.add(key[0])
        row = []
        for k in (key[0], "K_p", "K_i"):
            v = entry.get(k)
            if v is None:
                raise ParameterError(f"controller schedule entry {i}: missing '{k}'")
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ParameterError(
                    f"controller schedule entry {i}: '{k}' = {v!r} must be a finite number"
                )
            if k != key[0] and v < 0:
                raise ParameterError(f"controller schedule entry {i}: '{k}' = {v!r} must be >= 0")
            row.append(float(v))
        if row[1] == 0 and row[2] == 0:
            raise ParameterError(f"controller schedule entry {i}: 'K_p' and 'K_i' are both zero")
        rows.append(tuple(row))
    if len(keys) > 1:
        raise ParameterError(
            "controller schedule: use the same key (n_T_ref or f_s) in every entry"
        )
    key = keys.pop()
    for i in range(1, len(rows)):
        if not rows[i][0] > rows[i - 1][0]:
            raise ParameterError(
                f"controller schedule: '{key}' must ascend (entry {i + 1}: {rows[i][0]!r} after "
                f"{rows[i - 1][0]!r})"
            )
    return key, tuple(rows)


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


def _pwl(s, xs, ys):
    """The linear interpolation of ``(xs, ys)`` at ``s``, held beyond the ends (sympy)."""
    out = sp.Float(ys[0])
    for j in range(len(xs) - 1):
        m = (ys[j + 1] - ys[j]) / (xs[j + 1] - xs[j])
        if m != 0:
            out += sp.Float(m) * (model.pospart(s - xs[j]) - model.pospart(s - xs[j + 1]))
    return out


def _scheduled(ctrl, ramp: bool) -> tuple:
    """``(K_p, K_i)`` as expressions: fixed, or the schedule's interpolation in ``n_T_ref``
    or, with a ramp limit, in the fed frequency ``f_r`` (without one the gains would set the
    frequency they are scheduled on)."""
    sched = getattr(ctrl, "schedule", None)
    if sched is None:
        return sym_value(ctrl.K_p), sym_value(ctrl.K_i)
    key, rows = sched
    if key == "n_T_ref":
        s = N_REF
    elif ramp:
        s = inverter.F_R
    else:
        raise ParameterError(
            "a controller schedule on 'f_s' needs an [inverter] ramp limit or a sample_time "
            "(the gains would set the frequency they are scheduled on)"
        )
    xs = [r[0] for r in rows]
    return _pwl(s, xs, [r[1] for r in rows]), _pwl(s, xs, [r[2] for r in rows])


def pi_equations(ctrl, inv, *, omega=OMEGA_T) -> tuple:
    """``(rhs of x_i, output u)``: the PI as expressions of N_REF, OMEGA_T, F_FF, X_I
    (and, with a ramp limit, the ramp state ``f_r`` of :mod:`.inverter`).

    ``omega`` is the speed the PI acts on [rad/s] (default the symbol OMEGA_T; the loop
    passes the sensor's reading of the output speed).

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
    e = N_REF - sp.Float(RPM) * omega
    ramp = inv is not None and not (isinstance(inv.ramp, (int, float)) and inv.ramp == 0)
    Kp, Ki = _scheduled(ctrl, ramp)
    v = Kp * e + X_I + (F_FF if ctrl.feedforward else 0)
    if inv is None:
        return Ki * e, v
    lo, hi = sym_value(inv.f_min), sym_value(inv.f_max)
    u = inverter.clamp(v, lo, hi)
    fed = inverter.F_R if ramp else u  # the command the motor is fed: rate-limited
    if ctrl.anti_windup == "clamp":
        x = X_I + (F_FF if ctrl.feedforward else 0)
        stop = model.step(x - hi) * model.step(e) + model.step(lo - x) * model.step(-e)
        dx = Ki * e * (1 - stop)
        if ramp:  # the integral part ahead of the rate-limited output moves with it
            r = sym_value(inv.ramp)
            band = r * sp.Float(inverter.TAU_RAMP)
            ahead = model.step(x - fed - band) * model.step(e) + model.step(
                fed - band - x
            ) * model.step(-e)
            rate = inverter.clamp((u - fed) / sp.Float(inverter.TAU_RAMP), -r, r)
            dx = (1 - stop) * ((1 - ahead) * Ki * e + ahead * rate)
    elif ctrl.anti_windup == "back_calculation":
        dx = Ki * e + (fed - v) / sym_value(ctrl.T_t)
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

    Inputs ``n_T_ref`` [rpm], ``omega_T`` [rad/s] (and ``f_ff`` [Hz] with feedforward,
    ``f_s`` [Hz], the rate-limited command fed to the motor, with a ramp limit);
    state ``x_i`` [Hz] (and ``y_f`` [rpm], the measurement filter's, with a ``filter_tau``);
    output ``f_cmd`` [Hz].  A sampled controller's twin is
    :func:`ifmdh_tf.closed_loop.sampled.sampled_pi_system`.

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
    inv = params.inverter
    omega = OMEGA_T  # the plant's omega_T output: the sensor's reading, quantised here
    sensors = params.sensors
    if sensors is not None and "n_T_rpm" in sensors.quantum:
        q = sp.Float(sensors.quantum["n_T_rpm"])
        omega = model.quantise(OMEGA_T * sp.Float(RPM), q) / sp.Float(RPM)
    states, rhs = [X_I], []
    if ctrl.filter_tau is not None:  # τ·ẏ_f = y − y_f on the reading [rpm]; the PI reads y_f
        states, rhs = [X_I, Y_F], [(omega * sp.Float(RPM) - Y_F) / sp.Float(ctrl.filter_tau)]
        omega = Y_F / sp.Float(RPM)
    dx, u = pi_equations(ctrl, inv, omega=omega)
    ramp = inv is not None and inv.ramp > 0
    args = [states, [N_REF, OMEGA_T, F_FF, inverter.F_R]]
    f_dx = codegen.lambdify(args, [dx, *rhs], vectorised=False)
    f_u = codegen.lambdify(args, [u], vectorised=False)
    ff = ctrl.feedforward

    def sig(x, w):
        fed = float(w[-1]) if ramp else 0.0
        return [float(v) for v in x], [float(w[0]), float(w[1]), float(w[2]) if ff else 0.0, fed]

    def updfcn(t, x, w, _p):
        return np.array(f_dx(*sig(x, w)), dtype=float)

    def outfcn(t, x, w, _p):
        return np.array(f_u(*sig(x, w)), dtype=float)

    inputs = ["n_T_ref", "omega_T"] + (["f_ff"] if ff else []) + (["f_s"] if ramp else [])
    return ct.nlsys(updfcn, outfcn, inputs=inputs, outputs=["f_cmd"],
                    states=[str(x) for x in states], name=name)  # fmt: skip


def steady_frequency(
    params, n_T_rpm: float, T_l: float, *, f0: float | None = None, limits: bool = True
) -> float:
    """The supply frequency [Hz] whose steady output speed is ``n_T_rpm`` at load ``T_l``.

    Newton on the steady equations of the 7 plant states and f_s together, the output
    speed being the eighth equation, from a first guess at f_s = ``f0`` (else the
    synchronous estimate); a secant iteration on :func:`~ifmdh_tf.steady_state` takes
    over should Newton fail or leave the stable branch of the e-motor
    (:func:`ifmdh_tf.closed_loop.setpoint.speed_point`).

    A frequency beyond the ``[inverter]`` limits is what the inverter cannot feed: as the
    closed loop does (its command is clamped to [f_min, f_max]), the answer is then the
    limit, with an :class:`~ifmdh_tf.errors.IfmdhWarning` naming the frequency the speed
    needs and the speed the drive reaches at the limit.  ``limits=False`` returns the
    unclamped frequency (no inverter assumed).

    Raises
    ------
    OperatingPointError
        When no steady state reaches the speed (beyond breakdown).

    Examples
    --------
    >>> import warnings, ifmdh_tf
    >>> from ifmdh_tf.closed_loop.controller import steady_frequency
    >>> p = ifmdh_tf.presets.paper()
    >>> f = steady_frequency(p, 700.0, 100.0)
    >>> round(ifmdh_tf.steady_state(p, f, 100.0)["n_T_rpm"], 6)
    700.0
    >>> with warnings.catch_warnings(record=True) as w:
    ...     warnings.simplefilter("always")
    ...     f = steady_frequency(p, 3000.0, 100.0)                  # beyond the 70 Hz limit
    >>> f, any("beyond inverter.f_max = 70 Hz" in str(x.message) for x in w)
    (70.0, True)
    """
    import warnings

    from ..parameters.files import as_params
    from .setpoint import speed_point, warn_beyond_limit

    params = as_params(params)
    with warnings.catch_warnings(record=True) as seen:  # the envelope's, at the point found
        warnings.simplefilter("always")
        f = speed_point(params, n_T_rpm, T_l, f0=f0)[0]
    fc = inverter.clamped(params.inverter if limits else None, f)
    if fc == f:
        for w in seen:
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        return f
    warn_beyond_limit(params, n_T_rpm, T_l, f, fc)
    return fc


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
