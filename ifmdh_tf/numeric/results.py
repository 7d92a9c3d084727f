"""Simulation results: the result of a run (:class:`SimulationResult`; :class:`LoopResult` with
the drive in the loop), state scales and the solver-failure report, shared by the open-loop
path (:mod:`ifmdh_tf.simulation.fast_path`) and the closed loop (:mod:`ifmdh_tf.closed_loop.loop`).
The inputs between samples are :class:`ifmdh_tf.numeric.signals.InputSignal`.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..errors import SimulationError
from ..physics import model
from .signals import InputSignal

__all__ = ["InputSignal", "SimulationResult", "LoopResult", "state_scale", "solver_failure"]


class SimulationResult:
    """A simulated record.

    Attributes
    ----------
    t : ndarray
        Times [s] as given in the input table.
    x : ndarray, shape (7, n)
        States (SI).
    u : ndarray, shape (2, n)
        Inputs (f_s [Hz], T_l [N·m]).
    y : dict
        SI outputs (:data:`~ifmdh_tf.physics.names.OUTPUT_NAMES`) as seen by the sensors
        (``sensor_delay`` applied).
    stats : dict
        Solver statistics (right-hand-side and Jacobian calls, steps).
    excursions : list of Excursion
        Where the record leaves the operating envelope (:mod:`ifmdh_tf.analysis.envelope`).
    warnings : list of str
        The excursions as messages (also ``to_dataframe().attrs["warnings"]``).

    Examples
    --------
    >>> import numpy as np, pandas as pd, ifmdh_tf
    >>> rec = pd.DataFrame({"time_s": [0.0, 0.1], "f_s_Hz": 25.0, "T_l_Nm": 60.0})
    >>> res = ifmdh_tf.simulation.fast_path.run(ifmdh_tf.presets.paper(), rec)
    >>> sorted(res.channels())[:2]
    ['T_e_Nm', 'T_sh_Nm']
    """

    def __init__(self, params, t, x, u, y, stats):
        self.params = params
        self.t = t
        self.x = x
        self.u = u
        self.y = y
        self.stats = stats
        self.excursions: list = []  # beyond the operating envelope (ifmdh_tf.analysis.envelope)
        self.warnings: list[str] = []

    def channels(self) -> dict:
        """Data-file channels (rpm, MPa, L/min, N·m): the sensors' readings (their faults,
        delay and ``[sensors]`` resolution)."""
        out = {ch: self.y[name] * fac for ch, (name, fac) in model.CHANNELS.items()}
        sensors = getattr(self.params, "sensors", None)
        if sensors is not None:
            out = {ch: sensors.round(ch, v) for ch, v in out.items()}
        return out

    def true_channels(self) -> dict:
        """The channels as the drive's true states give them (no sensor fault, delay or
        resolution), at the record's times; what the operating envelope checks."""
        p = self.params
        sensor = [e.name for e in p.effects if e.name.startswith("sensor_")]
        if not sensor and getattr(p, "sensors", None) is None:
            return self.channels()
        from . import codegen

        true = p.replace({f"effects.{n}": None for n in set(sensor)} | {"sensors": None})
        Y = codegen.bind(true).outputs(self.t - self.t[0], self.x, self.u)
        return {ch: Y[model.OUTPUT_NAMES.index(name)] * fac
                for ch, (name, fac) in model.CHANNELS.items()}  # fmt: skip

    def to_dataframe(self) -> pd.DataFrame:
        """The record in the data-file format (:ref:`data-files`)."""
        cols = {"time_s": self.t, "f_s_Hz": self.u[0], "T_l_Nm": self.u[1]}
        cols.update(self.channels())
        df = pd.DataFrame(cols)
        df.attrs["params"] = self.params.name
        df.attrs["solver"] = dict(self.stats)
        df.attrs["warnings"] = list(self.warnings)
        return df

    def plot(self, channels=("n_e_rpm", "n_T_rpm", "p_MPa", "T_sh_Nm"), *, measured=None,
             ax=None):  # fmt: skip
        """Figure with one axis per channel (optionally over a measured record).

        ``ax``: one Axes per channel to draw into; else a new pyplot figure.
        """
        from ..support.plotting import plot_records

        recs = {"simulation": self.to_dataframe()}
        if measured is not None:
            recs = {"measured": measured, **recs}
        return plot_records(recs, channels, ax=ax)

    def __repr__(self):
        return (
            f"<SimulationResult '{self.params.name}': {self.t.size} samples, "
            f"{self.t[0]:g}..{self.t[-1]:g} s, {self.stats.get('nfev', '?')} RHS calls>"
        )


class LoopResult(SimulationResult):
    """A simulated record of the drive with its inverter (and controller).

    As :class:`~ifmdh_tf.numeric.results.SimulationResult`; ``u[0]`` is the supply
    frequency the inverter feeds the motor, ``reference`` the input column that
    drove it (``n_T_ref_rpm`` or the commanded ``f_s_Hz``), ``x_c`` the drive states
    (:func:`ifmdh_tf.closed_loop.loop.run_loop`).

    Examples
    --------
    >>> import numpy as np, pandas as pd, ifmdh_tf
    >>> from ifmdh_tf.closed_loop.controller import Controller
    >>> rec = pd.DataFrame({"time_s": [0.0, 0.1], "n_T_ref_rpm": 700.0, "T_l_Nm": 50.0})
    >>> res = ifmdh_tf.closed_loop.loop.run_loop(ifmdh_tf.presets.paper(), rec,
    ...                                          controller=Controller(K_p=0.003, K_i=0.08))
    >>> res.drive_states, list(res.to_dataframe().columns[:3])
    (('x_i',), ['time_s', 'n_T_ref_rpm', 'f_s_Hz'])
    """

    def __init__(self, params, t, x, u, y, stats, reference, ref_name, x_c, names):
        super().__init__(params, t, x, u, y, stats)
        self.reference = reference
        self.ref_name = ref_name
        self.x_c = x_c
        self.drive_states = names

    def to_dataframe(self) -> pd.DataFrame:
        df = super().to_dataframe()
        if self.ref_name == "n_T_ref_rpm":
            df.insert(1, "n_T_ref_rpm", self.reference)
        return df


def state_scale(params, x0, f_max):
    """Typical magnitude of each state (SI) for absolute tolerances: abs(x0) or a floor.

    The floor is each state's size at the frequency ``f_max`` [Hz], taken as at least
    1 Hz so that a record held at standstill (0 Hz, every state 0) has a positive scale.

    ``params`` first; the old order ``(x0, f_max, params)`` still works, with a warning.

    Examples
    --------
    >>> import ifmdh_tf
    >>> p = ifmdh_tf.presets.paper()
    >>> x0 = ifmdh_tf.steady_state(p, 30.0, 50.0).x
    >>> bool((state_scale(p, x0, 30.0) >= abs(x0)).all())
    True
    """
    from ..parameters.files import as_params
    from ..parameters.params import Params

    if isinstance(f_max, Params):
        import warnings

        warnings.warn("state_scale(x0, f_max, params) is now state_scale(params, x0, f_max)",
                      DeprecationWarning, stacklevel=2)  # fmt: skip
        params, x0, f_max = f_max, params, x0
    params = as_params(params)
    w = 2 * math.pi * max(abs(float(f_max)), 1.0) / params.motor.pole_pairs
    w_out = w * params.drive.i_d * params.pump.D_p / params.hydraulic_motor.D_m
    sc = np.abs(np.asarray(x0, float))
    floor = np.array(
        [w, w * params.drive.i_d, 1e-2, w_out, w_out / params.reducer.ratio, 1e-2, 1e6]
    )
    return np.maximum(sc, floor)


def solver_failure(message, t_last, x_last):
    """Raise the :class:`~ifmdh_tf.errors.SimulationError` of a failed integration.

    The message names the time and the state.

    Examples
    --------
    >>> try:
    ...     solver_failure("step size too small", 1.5, [0.0] * 7)
    ... except Exception as exc:
    ...     print(type(exc).__name__, exc.t)
    SimulationError 1.5
    """
    state = {n: float(v) for n, v in zip(model.STATE_NAMES, x_last, strict=True)}
    st = ", ".join(f"{k}={v:.6g}" for k, v in state.items())
    raise SimulationError(f"solver failed at t = {t_last:.6g} s ({message}); state: {st}",
                          t=float(t_last), state=state)  # fmt: skip


def check_odeint(X, info, t_eval):
    if info["message"] != "Integration successful." or not np.all(np.isfinite(X)):
        reached = np.asarray(info["tcur"], float)
        t_last = float(np.max(reached)) if reached.size else float(t_eval[0])
        last = max(int(np.searchsorted(t_eval, t_last, side="right")) - 1, 0)
        while last > 0 and not np.all(np.isfinite(X[last])):
            last -= 1
        solver_failure(info["message"].strip(), t_last, X[last])
