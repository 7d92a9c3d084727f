"""Time simulation of the 7-state plant (the fast, canonical path).

The right-hand side and its Jacobian are the generated functions of
:mod:`.codegen`; the integrator is LSODA driven from Fortran
(:func:`scipy.integrate.odeint`, stiff/non-stiff switching, analytic Jacobian),
or any :func:`scipy.integrate.solve_ivp` method on request.  Inputs are linear
in time between the samples of the input table (:ref:`model-signals`); their kinks are
passed to the solver as critical times.  A run starts at the steady state of
its first input sample unless a state is given, and the time-varying effects
count time from the first sample.

Examples
--------
>>> import numpy as np, pandas as pd, ifmdh_tf
>>> t = np.linspace(0.0, 1.0, 101)
>>> inputs = pd.DataFrame({"time_s": t, "f_s_Hz": 25.0 + 5.0 * t, "T_l_Nm": 80.0})
>>> out = ifmdh_tf.simulate(ifmdh_tf.presets.paper(), inputs)
>>> list(out.columns[:4])
['time_s', 'f_s_Hz', 'T_l_Nm', 'n_e_rpm']
>>> bool(out["n_T_rpm"].iloc[-1] > out["n_T_rpm"].iloc[0])
True
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..numeric import codegen, integration
from ..numeric.results import InputSignal, SimulationResult, solver_failure, state_scale
from ..parameters.plausibility import check_load_torque
from ..physics import model
from . import data

__all__ = ["simulate", "run", "SimulationResult", "InputSignal", "state_scale", "solver_failure",
           "inverter_passes"]  # fmt: skip


def run(params, inputs: pd.DataFrame, *, x0=None, rtol: float = 1e-6, atol=None,
        method: str = "LSODA", jit: bool | None = None,
        strict: bool = False) -> SimulationResult:  # fmt: skip
    """Simulate a record and return the full :class:`SimulationResult`.

    Parameters
    ----------
    params : Params, str or Mapping
        Parameter set, preset name, path or dotted overrides
        (:func:`~ifmdh_tf.parameters.files.as_params`).
    inputs : DataFrame
        ``time_s``, ``f_s_Hz``, ``T_l_Nm`` (:ref:`data-files`).
    x0 : array_like, optional
        Initial state (SI); default: the steady state of the first input sample
        (standstill, all states zero, when the record starts at 0 Hz and 0 N·m).
    rtol : float
        Relative tolerance.
    atol : float or array_like, optional
        Absolute tolerance per state; default ``rtol`` times the state's scale.
    method : str
        ``"LSODA"`` (odeint, default) or a :func:`scipy.integrate.solve_ivp` method
        (``"BDF"``, ``"Radau"``, ``"LSODA-ivp"`` for solve_ivp's LSODA, ``"RK45"``, …).
    jit : bool, optional
        Run the whole integration in compiled code (:mod:`ifmdh_tf.numeric.solver`: the
        Rodas4 method with the generated right-hand side and Jacobian, compiled by numba;
        with ``method="LSODA"``, the default).  A model with correction maps, or another
        ``method``, runs on the plain path, with the reason in ``stats["note"]``.  Default:
        the ``IFMDH_TF_JIT`` environment variable (off unless set to 1).
    strict : bool
        Raise :class:`~ifmdh_tf.errors.SimulationError` when the record leaves the
        operating envelope (:mod:`ifmdh_tf.analysis.envelope`) instead of warning
        (:class:`~ifmdh_tf.errors.IfmdhWarning`, one per excursion).

    Raises
    ------
    DataError
        For a malformed input table.
    OperatingPointError
        When the first sample has no steady state and no ``x0`` is given.
    SimulationError
        When the solver fails; the message names the time and the state.  With
        ``strict``, when the record leaves the operating envelope.

    Examples
    --------
    >>> import numpy as np, pandas as pd, ifmdh_tf
    >>> rec = pd.DataFrame({"time_s": np.linspace(0, 0.2, 21), "f_s_Hz": 25.0, "T_l_Nm": 60.0})
    >>> res = ifmdh_tf.simulation.fast_path.run(ifmdh_tf.presets.paper(), rec)
    >>> res.x.shape
    (7, 21)
    """
    from ..parameters.files import as_params

    params = as_params(params)
    _check_method(method)
    t, f, T = data.input_arrays(inputs)
    if params.inverter is not None and not _passes(params.inverter, t, f):
        res = _with_inverter(params, inputs, x0=x0, rtol=rtol, atol=atol, method=method, jit=jit)
    else:
        res = _open_loop(params, t, f, T, x0=x0, rtol=rtol, atol=atol, method=method, jit=jit)
    check_envelope(res, strict)
    return res


def _open_loop(params, t, f, T, *, x0, rtol, atol, method, jit) -> SimulationResult:
    """The plain open loop: the run prepared, integrated once, its result built once."""
    check_load_torque(params, T, what="T_l_Nm")
    x0 = _first_state(params, f, T, x0)
    tr = t - t[0]
    sig = InputSignal(tr, f, T)
    eff = params.effect("sensor_delay")
    delay = eff["delay"] if eff is not None else 0.0
    t_eval = np.union1d(tr, np.clip(tr - delay, 0.0, None)) if delay > 0 else tr
    if atol is None:
        atol = rtol * state_scale(params, x0, float(np.max(f)))
    bound = codegen.bind(params)
    X, stats = integration.solve_plant(bound, sig, x0, t_eval, rtol, atol, method, jit)
    Y = bound.outputs(t_eval, X, sig.vector(t_eval))
    if delay > 0:  # the sensors read the outputs of delay earlier
        X = X[:, np.searchsorted(t_eval, tr)]
        Y = Y[:, np.searchsorted(t_eval, np.clip(tr - delay, 0.0, None))]
    y = {name: Y[i] for i, name in enumerate(model.OUTPUT_NAMES)}
    return SimulationResult(params, t, X, np.array([f, T]), y, stats)


def _first_state(params, f, T, x0) -> np.ndarray:
    """The run's initial state: ``x0`` checked, or the first sample's steady state."""
    if x0 is None:
        return start_state(params, float(f[0]), float(T[0]))
    x0 = np.asarray(x0, float).ravel()
    if x0.shape != (7,) or not np.all(np.isfinite(x0)):
        from ..errors import ParameterError

        raise ParameterError(f"x0 must be 7 finite states {model.STATE_NAMES}")
    return x0


def start_state(params, f0: float, T0: float) -> np.ndarray:
    """The steady state of the first sample; standstill for a record starting at 0 Hz, 0 N·m.

    Parameters
    ----------
    params : Params
    f0 : float
        Supply frequency of the first sample [Hz].
    T0 : float
        Load torque of the first sample [N·m].

    Returns
    -------
    ndarray, shape (7,)
        The state vector (SI); zeros at standstill.

    Raises
    ------
    OperatingPointError
        At 0 Hz with a load torque (no steady state), or where the model has none.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.simulation.fast_path import start_state
    >>> start_state(ifmdh_tf.presets.paper(), 0.0, 0.0).tolist()
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    """
    from ..analysis.steady import steady_state
    from ..errors import OperatingPointError

    if f0 == 0.0:
        if T0 == 0.0:
            return np.zeros(7)
        raise OperatingPointError(
            f"the record starts at f_s = 0 Hz with T_l = {T0:g} N·m: no steady state to start "
            "from (the load would turn the drive backwards); start from standstill with "
            "T_l = 0, or pass x0"
        )
    return np.asarray(steady_state(params, f0, T0, warn=False).x, float)


def check_envelope(res: SimulationResult, strict: bool) -> None:
    """Check the record against the operating envelope; warn or (strict) raise.

    The true states are checked; the pressure *reading* against ``limits.P_sensor_max``.
    """
    from ..analysis import envelope
    from ..errors import SimulationError

    p = res.params
    readings = res.channels()
    faults = getattr(p, "sensors", None) is not None or any(
        e.name.startswith("sensor_") for e in p.effects
    )
    true = res.true_channels() if faults else readings  # without sensor faults: the same
    res.excursions = envelope.check(p, true, T_l=res.u[1], time=res.t, readings=readings)
    res.warnings = envelope.report(res.excursions, strict=strict, error=SimulationError,
                                   stacklevel=5)  # fmt: skip


def inverter_passes(inverter, inputs) -> bool:
    """Whether the ``[inverter]`` passes the record's commanded f_s unchanged.

    True when every sample of ``f_s_Hz`` lies in ``[f_min, f_max]`` and no segment is
    steeper than ``ramp`` (0: unlimited).  The input is linear between samples, so the
    samples decide: the clamp and the rate limiter then never act, and the plain open-loop
    path computes exactly what the inverter path would (with ``x0``, ``method`` and
    ``sensor_delay`` available).

    Parameters
    ----------
    inverter : InverterParams
        The ``[inverter]`` limits (f_min, f_max in Hz, ramp in Hz/s).
    inputs : pandas.DataFrame
        A record with ``time_s``, ``f_s_Hz`` and ``T_l_Nm``.

    Examples
    --------
    >>> import pandas as pd, ifmdh_tf
    >>> inv = ifmdh_tf.presets.paper().inverter                  # 0-70 Hz, unlimited ramp
    >>> rec = pd.DataFrame({"time_s": [0.0, 1.0], "f_s_Hz": [30.0, 63.0], "T_l_Nm": 0.0})
    >>> inverter_passes(inv, rec), inverter_passes(inv, rec.assign(f_s_Hz=[30.0, 80.0]))
    (True, False)
    """
    t, f, _T = data.input_arrays(inputs)
    return _passes(inverter, t, f)


def _passes(inverter, t, f) -> bool:
    if not bool(np.all((f >= inverter.f_min) & (f <= inverter.f_max))):
        return False
    if inverter.ramp == 0 or f.size < 2:
        return True
    rate = np.abs(np.diff(f)) / np.diff(t)
    return bool(np.all(rate <= inverter.ramp * (1 + 1e-9)))


def _with_inverter(params, inputs, *, x0, rtol, atol, method, jit):
    """Open loop through the ``[inverter]`` limits (the input's f_s_Hz is the command)."""
    from ..closed_loop.loop import run_loop
    from ..errors import ParameterError

    if x0 is not None or method != "LSODA":
        raise ParameterError(
            "the record's f_s_Hz leaves the [inverter] limits (range or ramp), and the "
            "limited open loop takes neither x0 nor method"
        )
    return run_loop(params, inputs, controller=None, rtol=rtol, atol=atol, jit=jit)


def simulate(
    params,
    inputs: pd.DataFrame,
    *,
    controller=None,
    x0=None,
    rtol: float = 1e-6,
    atol=None,
    method: str = "LSODA",
    jit: bool | None = None,
    strict: bool = False,
) -> pd.DataFrame:
    """Simulate a record: data-file format in, data-file format out (:ref:`data-files`).

    The parameters are those of :func:`run` (``params`` may be a :class:`~ifmdh_tf.Params`,
    a preset name, a path or a mapping of overrides); returns ``run(...).to_dataframe()``.
    With ``controller`` (a :class:`~ifmdh_tf.closed_loop.controller.Controller` or a controller
    file),
    the inputs hold ``n_T_ref_rpm`` instead of ``f_s_Hz`` and the closed loop runs on
    the fast path (:func:`ifmdh_tf.closed_loop.loop.run_loop`); ``f_s_Hz`` in the result is then
    the supply frequency the controller commands (after the ``[inverter]`` limits).
    With an ``[inverter]`` section the commanded ``f_s_Hz`` of an open-loop record is
    clamped and rate-limited before it reaches the motor, and the result's ``f_s_Hz``
    is what the motor is fed; a record the limits never touch (:func:`inverter_passes`)
    runs on the plain open-loop path, with every option of :func:`run`.

    Examples
    --------
    >>> import numpy as np, pandas as pd, ifmdh_tf
    >>> t = np.linspace(0.0, 0.5, 51)
    >>> rec = pd.DataFrame({"time_s": t, "f_s_Hz": 30.0, "T_l_Nm": 50.0 + 100.0 * t})
    >>> out = ifmdh_tf.simulate(ifmdh_tf.presets.paper(), rec)
    >>> len(out), bool(out["p_MPa"].iloc[-1] > out["p_MPa"].iloc[0])
    (51, True)
    """
    if controller is not None:
        from ..closed_loop.loop import run_loop
        from ..errors import ParameterError
        from ..parameters.files import as_params

        if x0 is not None or method != "LSODA":
            raise ParameterError(
                "closed-loop simulate takes only rtol, atol and jit among the options"
            )
        res = run_loop(as_params(params), inputs, controller=controller, rtol=rtol, atol=atol,
                       jit=jit)  # fmt: skip
        check_envelope(res, strict)
        return res.to_dataframe()
    return run(
        params, inputs, x0=x0, rtol=rtol, atol=atol, method=method, jit=jit, strict=strict
    ).to_dataframe()


#: solver names :func:`run` accepts (odeint's LSODA first, then solve_ivp's methods)
METHODS = ("LSODA", "LSODA-ivp", "BDF", "Radau", "RK45", "RK23", "DOP853")


def _check_method(method) -> None:
    if method in METHODS:
        return
    from ..errors import ParameterError

    close = [m for m in METHODS if str(method).lower() == m.lower()]
    hint = f"; did you mean {close[0]!r}?" if close else ""
    raise ParameterError(
        f"unknown solver method {method!r}; valid methods: {', '.join(METHODS)}{hint}"
    )
