"""The paper's validation experiments (Table 4, Section 5) as input records and runs.

Table 4 describes two bench experiments; the paper gives their end points but
not their timing, so this module fixes a schedule and says so:

``Case 1`` - varying speed operation
    Load valve held at 0.8 V, which in Case 2's mapping (0.4 V → 50 N·m,
    0.8 V → 170 N·m) is a load of 170 N·m.  The e-motor is taken from 280 rpm to
    1000 rpm and back (Section 5: "accelerates from 280 rpm to 1000 rpm";
    Table 4: "including deceleration and acceleration").  The inverter
    frequencies of the two plateaus are *computed*: the supply frequency at
    which the steady e-motor speed is 280 rpm (1000 rpm) under 170 N·m
    (:func:`frequency_for_speed`); between them f_s is a linear ramp.
``Case 2`` - varying load operation
    Inverter frequency held constant (the paper does not print it; 27.74 Hz is
    used, the one supply frequency Section 6.3.2 names), load ramped
    50 → 170 → 50 N·m (loading and unloading).

Schedule of both cases: a 3 s plateau, a 6 s ramp, a 5 s plateau, a 6 s ramp
back and a 4 s plateau (24 s), sampled at 100 Hz.  The inputs are linear
between samples (:ref:`model-signals`), so the ramps are exact.

:data:`CASES` is the one place the Table 4 end points live, and
:func:`ramp_profile` the one place their hold-ramp-hold-ramp-hold shape is built.
:func:`ifmdh_tf.paper.cases.case1_inputs` / :func:`~ifmdh_tf.paper.cases.case2_inputs`
build on both for the synthetic test records; they differ from
:func:`case_inputs` only in parameters chosen on purpose for those records (record
length, sample rate, load, supply frequency, synchronous instead of loaded plateau
speeds - see their docstrings).

:func:`run_case` simulates a case and measures the trends the paper reports for
Figures 7 and 8 against the quasi-static reference (the steady state at the
instantaneous inputs): the extra e-motor torque and pressure while the drive
accelerates (and the deficit while it decelerates), the speed and flow drop
under load and their recovery after unloading.

Examples
--------
>>> from ifmdh_tf.paper import experiments
>>> df = experiments.case_inputs(2)
>>> float(df["T_l_Nm"].min()), float(df["T_l_Nm"].max()), float(df["time_s"].iloc[-1])
(50.0, 170.0, 24.0)
>>> sorted(experiments.CASES)
[1, 2]
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..errors import OperatingPointError, ParameterError

__all__ = [
    "Case",
    "CASES",
    "SCHEDULE",
    "ramp_profile",
    "frequency_for_speed",
    "case_inputs",
    "run_case",
    "CaseResult",
]

#: plateau, ramp, plateau, ramp back, plateau [s]
SCHEDULE = (3.0, 6.0, 5.0, 6.0, 4.0)


@dataclass(frozen=True)
class Case:
    """One experiment of Table 4.

    Attributes
    ----------
    number : int
    operation : str
        Table 4's name of the operation.
    description : str
        Table 4's description (abridged) and the toolbox's reading of it.
    n_e_rpm : tuple of float or None
        Case 1: e-motor speeds of the low and high plateaus [rpm].
    f_s_Hz : float or None
        Case 2: the constant supply frequency [Hz].
    T_l_Nm : tuple of float
        Load torque of the low and high plateaus [N·m] (equal for Case 1).

    Examples
    --------
    >>> from ifmdh_tf.paper import experiments
    >>> c = experiments.CASES[1]
    >>> c.operation, c.n_e_rpm, c.T_l_Nm
    ('Varying speed operation', (280.0, 1000.0), (170.0, 170.0))
    """

    number: int
    operation: str
    description: str
    n_e_rpm: tuple[float, float] | None
    f_s_Hz: float | None
    T_l_Nm: tuple[float, float]


#: the two experiments of Table 4 (number -> :class:`Case`)
CASES = {
    1: Case(
        1,
        "Varying speed operation",
        "Load valve at 0.8 V (170 N·m); e-motor speed ramped 280 → 1000 → 280 rpm to check the "
        "model over a wide speed range.",
        (280.0, 1000.0),
        None,
        (170.0, 170.0),
    ),
    2: Case(
        2,
        "Varying load operation",
        "Inverter input constant (27.74 Hz, assumed); load ramped 50 → 170 → 50 N·m (valve "
        "0.4 V – 0.8 V) to check the model over a wide load range.",
        None,
        27.74,
        (50.0, 170.0),
    ),
}


def _case(case) -> Case:
    if isinstance(case, Case):
        return case
    if case not in CASES:
        raise ParameterError(f"unknown case {case!r}; Table 4 has cases 1 and 2")
    return CASES[case]


def frequency_for_speed(params, n_e_rpm: float, T_l: float) -> float:
    """Supply frequency [Hz] at which the steady e-motor speed is ``n_e_rpm`` under ``T_l``.

    The V/f-controlled motor runs below its synchronous speed 60·f_s/n_p by its slip,
    so the frequency is found by bracketing the steady state (monotone in f_s on the
    stable branch).

    Parameters
    ----------
    params : Params
    n_e_rpm : float
        Target e-motor speed [rpm], > 0.
    T_l : float
        Load torque [N·m].

    Raises
    ------
    OperatingPointError
        If no frequency gives that speed under that load (the motor breaks down).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.paper import experiments
    >>> p = ifmdh_tf.presets.paper()
    >>> f = experiments.frequency_for_speed(p, 1000.0, 170.0)
    >>> round(ifmdh_tf.steady_state(p, f, 170.0)["n_e_rpm"], 6)
    1000.0
    >>> bool(f > 1000.0 * p.motor.pole_pairs / 60)     # above synchronous: the motor slips
    True
    """
    from scipy.optimize import brentq

    from ..analysis.steady import steady_state

    if not (math.isfinite(n_e_rpm) and n_e_rpm > 0):
        raise ParameterError(f"n_e_rpm = {n_e_rpm!r} must be a positive speed [rpm]")
    f_sync = n_e_rpm * params.motor.pole_pairs / 60.0

    def speed(f):
        op = steady_state(params, np.array([f]), np.array([float(T_l)]))
        return float(op["n_e_rpm"][0])

    def gap(f):
        v = speed(f)
        return v - n_e_rpm if math.isfinite(v) else -n_e_rpm  # no steady state: "too slow"

    lo, hi = f_sync, f_sync * 1.05 + 0.5
    for _ in range(40):
        if gap(hi) > 0:
            break
        lo, hi = hi, hi * 1.25
    else:
        raise OperatingPointError(
            f"no supply frequency gives a steady e-motor speed of {n_e_rpm:g} rpm under "
            f"T_l = {T_l:g} N·m", T_l=float(T_l),
        )  # fmt: skip
    return float(brentq(gap, lo, hi, xtol=1e-12, rtol=1e-13))


def ramp_profile(t, knots, low, high) -> np.ndarray:
    """The input shape of both Table 4 cases: hold, ramp up, hold, ramp back, hold.

    The signal holds ``low`` until ``knots[0]``, ramps linearly to ``high`` at
    ``knots[1]``, holds until ``knots[2]``, ramps back to ``low`` at ``knots[3]`` and
    holds ``low`` to the end.  Case 1 applies it to the supply frequency, Case 2 to the
    load torque (:func:`case_inputs`, :func:`ifmdh_tf.paper.cases.case1_inputs`,
    :func:`ifmdh_tf.paper.cases.case2_inputs`).

    Parameters
    ----------
    t : array_like
        Sample times [s].
    knots : sequence of 4 float
        Start and end of the ramp up, start and end of the ramp back [s],
        non-decreasing (equal neighbours make a step).
    low, high : float
        Plateau values (any unit: Hz or N·m).

    Returns
    -------
    ndarray
        The signal at ``t``.

    Examples
    --------
    >>> import numpy as np
    >>> from ifmdh_tf.paper.experiments import SCHEDULE, ramp_profile
    >>> knots = np.cumsum(SCHEDULE[:4]).tolist()       # the paper cases' schedule [s]
    >>> knots
    [3.0, 9.0, 14.0, 20.0]
    >>> t = [0.0, 3.0, 6.0, 9.0, 12.0, 17.0, 24.0]
    >>> ramp_profile(t, knots, 50.0, 170.0).tolist()    # Case 2's load [N·m]
    [50.0, 50.0, 110.0, 170.0, 170.0, 110.0, 50.0]
    """
    k = np.asarray(knots, float)
    if k.shape != (4,) or not np.all(np.isfinite(k)) or np.any(np.diff(k) < 0):
        raise ParameterError(f"knots must be 4 non-decreasing times [s], got {knots!r}")
    return np.interp(np.asarray(t, float), k, [low, high, high, low])


def _knots() -> np.ndarray:
    """The four ramp start/end times of :data:`SCHEDULE` [s]."""
    a, b, c, d, _e = SCHEDULE
    return np.cumsum([a, b, c, d])


def case_inputs(case, params=None, *, sample_rate: float = 100.0) -> pd.DataFrame:
    """Input record (``time_s``, ``f_s_Hz``, ``T_l_Nm``) of a Table 4 case.

    Parameters
    ----------
    case : int or Case
        1 (varying speed) or 2 (varying load).
    params : Params, optional
        Parameter set used to find Case 1's plateau frequencies (default: the
        ``paper`` preset).  Case 2 does not depend on it.
    sample_rate : float
        Samples per second [Hz] (default 100).

    Returns
    -------
    pandas.DataFrame
        ``attrs["case"]`` holds the case number.

    Examples
    --------
    >>> from ifmdh_tf.paper import experiments
    >>> df = experiments.case_inputs(1)
    >>> float(df["T_l_Nm"].iloc[0]), len(df)
    (170.0, 2401)
    """
    c = _case(case)
    if not (math.isfinite(sample_rate) and sample_rate > 0):
        raise ParameterError(f"sample_rate = {sample_rate!r} must be positive [Hz]")
    total = sum(SCHEDULE)
    n = int(round(total * sample_rate)) + 1
    t = np.linspace(0.0, total, n)
    if c.n_e_rpm is not None:
        if params is None:
            from ..parameters import presets

            params = presets.paper()
        f_lo = frequency_for_speed(params, c.n_e_rpm[0], c.T_l_Nm[0])
        f_hi = frequency_for_speed(params, c.n_e_rpm[1], c.T_l_Nm[0])
        f = ramp_profile(t, _knots(), f_lo, f_hi)
    else:
        assert c.f_s_Hz is not None  # a case has either n_e_rpm or f_s_Hz
        f = np.full(n, float(c.f_s_Hz))
    T = ramp_profile(t, _knots(), *c.T_l_Nm)
    df = pd.DataFrame({"time_s": t, "f_s_Hz": f, "T_l_Nm": T})
    df.attrs["case"] = c.number
    return df


def _phases():
    a, b, c, d, e = SCHEDULE
    k = np.cumsum([0.0, a, b, c, d, e])
    return {"start": (k[0], k[1]), "up": (k[1], k[2]), "top": (k[2], k[3]),
            "down": (k[3], k[4]), "end": (k[4], k[5])}  # fmt: skip


class CaseResult:
    """A simulated Table 4 case with its quasi-static reference and trend measures.

    Attributes
    ----------
    case : Case
    params : Params
    record : pandas.DataFrame
        The simulation (data-file format).
    quasi_static : pandas.DataFrame
        The steady state at the instantaneous inputs of every sample (same columns).
    trends : dict
        Scalar trend measures (see :func:`run_case`).

    Examples
    --------
    >>> from ifmdh_tf.paper import experiments
    >>> res = experiments.run_case(2, sample_rate=10.0)
    >>> d = res.to_dict()
    >>> d["case"], d["operation"], sorted(d["trends"])[:2]
    (2, 'Varying load operation', ['n_T_drop_rpm', 'n_T_heavy_rpm'])
    >>> len(res.record) == len(res.quasi_static) == 241
    True
    """

    def __init__(self, case, params, record, quasi_static, trends):
        self.case = case
        self.params = params
        self.record = record
        self.quasi_static = quasi_static
        self.trends = trends

    def to_dataframe(self) -> pd.DataFrame:
        """The simulated record."""
        return self.record

    def to_dict(self) -> dict:
        """Case number, operation and trend measures (JSON-ready)."""
        return {"case": self.case.number, "operation": self.case.operation,
                "params": self.params.name, "trends": dict(self.trends)}  # fmt: skip

    def plot(self, channels=None, *, ax=None):
        """Figure in the manner of the paper's Figures 7/8: simulation and quasi-static reference.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from ..support.plotting import plot_records

        if channels is None:
            channels = ("f_s_Hz", "T_l_Nm", "n_e_rpm", "n_T_rpm", "p_MPa", "q_m_Lmin", "T_e_Nm")
        qs = self.quasi_static
        fig = plot_records({"simulation": self.record, "quasi-static": qs}, channels, ax=ax)
        c = self.case
        fig.suptitle(f"Case {c.number}: {c.operation.lower()} ('{self.params.name}')")
        return fig

    def __repr__(self):
        tr = ", ".join(f"{k}={v:.4g}" for k, v in self.trends.items())
        return f"<CaseResult case {self.case.number} '{self.params.name}': {tr}>"


def run_case(case, params=None, *, sample_rate: float = 100.0) -> CaseResult:
    """Simulate a Table 4 case and measure the trends of Figures 7 and 8.

    Trend measures (means over the phases of :data:`SCHEDULE`; "excess" is
    simulation minus the quasi-static steady state at the same instant):

    Case 1
        ``n_e_low_rpm``, ``n_e_high_rpm`` - e-motor speed on the plateaus;
        ``T_e_excess_up_Nm``, ``T_e_excess_down_Nm`` - e-motor torque excess while
        accelerating (> 0: the drive supplies the kinetic energy) and decelerating
        (< 0); ``p_excess_up_MPa``, ``p_excess_down_MPa`` - the same for the pressure.
    Case 2
        ``n_T_light_rpm``, ``n_T_heavy_rpm`` - load speed at 50 and 170 N·m;
        ``n_T_drop_rpm``, ``n_e_drop_rpm``, ``q_m_drop_Lmin`` - their drops under load
        (motor slip and leakage); ``n_T_recovery_rpm`` - load speed at the end minus at
        the start (≈ 0: the speed recovers after unloading).

    Parameters
    ----------
    case : int or Case
    params : Params, optional
        Default: the ``paper`` preset.
    sample_rate : float
        Samples per second of the input record [Hz].

    Returns
    -------
    CaseResult

    Examples
    --------
    >>> from ifmdh_tf.paper import experiments
    >>> res = experiments.run_case(2, sample_rate=20.0)
    >>> bool(res.trends["n_T_drop_rpm"] > 0 and abs(res.trends["n_T_recovery_rpm"]) < 0.5)
    True
    """
    from ..analysis.steady import steady_state
    from ..parameters import presets
    from ..simulation.fast_path import simulate

    c = _case(case)
    params = presets.paper() if params is None else params
    inputs = case_inputs(c, params, sample_rate=sample_rate)
    rec = simulate(params, inputs)
    op = steady_state(params, inputs["f_s_Hz"].to_numpy(), inputs["T_l_Nm"].to_numpy())
    qs = op.to_dataframe().drop(columns=["reason"])
    qs.insert(0, "time_s", inputs["time_s"].to_numpy())
    t = rec["time_s"].to_numpy()
    ph = _phases()

    def mean(col, phase, frame=rec, skip=0.0):
        a, b = ph[phase]
        sel = (t >= a + skip) & (t <= b)
        return float(np.mean(frame[col].to_numpy()[sel]))

    def excess(col, phase):
        return mean(col, phase, rec, 0.5) - mean(col, phase, qs, 0.5)

    if c.number == 1:
        trends = {
            "n_e_low_rpm": mean("n_e_rpm", "start"),
            "n_e_high_rpm": mean("n_e_rpm", "top", skip=2.0),
            "T_e_excess_up_Nm": excess("T_e_Nm", "up"),
            "T_e_excess_down_Nm": excess("T_e_Nm", "down"),
            "p_excess_up_MPa": excess("p_MPa", "up"),
            "p_excess_down_MPa": excess("p_MPa", "down"),
        }
    else:
        light = mean("n_T_rpm", "start")
        heavy = mean("n_T_rpm", "top", skip=2.0)
        trends = {
            "n_T_light_rpm": light,
            "n_T_heavy_rpm": heavy,
            "n_T_drop_rpm": light - heavy,
            "n_e_drop_rpm": mean("n_e_rpm", "start") - mean("n_e_rpm", "top", skip=2.0),
            "q_m_drop_Lmin": mean("q_m_Lmin", "start") - mean("q_m_Lmin", "top", skip=2.0),
            "n_T_recovery_rpm": mean("n_T_rpm", "end", skip=2.0) - light,
        }
    return CaseResult(c, params, rec, qs, trends)
