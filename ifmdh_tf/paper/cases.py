"""The input programmes of the paper's experiments (Section 5, Table 4) as input records.

* :func:`case1_inputs` - Case 1: speed ramp 280 → 1000 rpm and back at constant load;
* :func:`case2_inputs` - Case 2: load ramp 50 → 170 N·m and back at constant supply frequency.

Both return a DataFrame with ``time_s``, ``f_s_Hz``, ``T_l_Nm``, for
:func:`ifmdh_tf.simulate` or :func:`ifmdh_tf.synthetic.record`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..diagnosis.synthetic import input_frame, rpm_to_hz, time_grid
from ..errors import ParameterError, renamed_keywords
from .experiments import CASES, frequency_for_speed, ramp_profile

__all__ = ["case1_inputs", "case2_inputs"]


def _shape_knots(shape, duration: float) -> np.ndarray:
    """Ramp start/end times [s] of a case programme from its ``shape`` fractions."""
    try:
        a, b, c, d = (float(v) for v in shape)
    except (TypeError, ValueError):
        raise ParameterError(f"shape must be 4 fractions of the duration, got {shape!r}") from None
    if min(a, b, c, d) < 0 or a + b + c + d > 1:
        raise ParameterError(f"shape fractions must be >= 0 and sum to <= 1, got {shape!r}")
    return np.array([a, a + b, a + b + c, a + b + c + d]) * duration


_CASE1, _CASE2 = CASES[1], CASES[2]
assert _CASE1.n_e_rpm is not None  # Case 1 is given by e-motor speeds


@renamed_keywords(rate="sample_rate")
def case1_inputs(duration: float = 20.0, *, sample_rate: float = 1000.0,
                 n_sync_rpm=None, n_e_rpm=None, T_l: float = 100.0,
                 pole_pairs: int | None = None, shape=(0.1, 0.3, 0.2, 0.3), params=None,
                 n_low: float | None = None,
                 n_high: float | None = None) -> pd.DataFrame:  # fmt: skip
    """Case 1 of the paper: varying speed at constant load.

    The supply frequency holds the frequency of the low plateau speed, ramps to that of the
    high one, holds, ramps back and holds (fractions of ``duration`` in ``shape``: first hold, ramp
    up, top hold, ramp down; the rest is the final hold) - the Table 4 case of
    :data:`ifmdh_tf.paper.experiments.CASES` with the shape of
    :func:`ifmdh_tf.paper.experiments.ramp_profile`.

    Parameters
    ----------
    duration, sample_rate : float
        Record length [s] and sample rate [Hz].
    n_sync_rpm : (float, float), optional
        Low and high plateau as *synchronous* speeds [rpm]: f = n·pole_pairs/60, whatever
        the motor's slip.  The default without ``params`` (Table 4's 280 and 1000 rpm).
    n_e_rpm : (float, float), optional
        Low and high plateau as *loaded* steady e-motor speeds [rpm] under ``T_l`` (the
        ``n_e_rpm`` of the data files and of :data:`ifmdh_tf.paper.experiments.CASES`);
        needs ``params``, and is the default with it (Table 4's 280 and 1000 rpm).
    T_l : float
        Constant load torque [N·m].
    pole_pairs : int, optional
        Pole pairs of the e-motor for the synchronous frequencies (default 2, the paper's
        4-pole motor; with ``params``, the motor's own, and a different value is an
        error).
    shape : sequence of 4 float
        Fractions of ``duration``: first hold, ramp up, top hold, ramp down.
    params : Params, optional
        The parameter set whose steady e-motor speed under ``T_l`` is ``n_e_rpm`` at the
        plateau frequencies (:func:`ifmdh_tf.paper.experiments.frequency_for_speed`), as
        in :func:`ifmdh_tf.paper.experiments.case_inputs`.  Only with ``n_e_rpm``.
    n_low, n_high : float, optional
        Deprecated (DeprecationWarning): one plateau speed each whose meaning depended on
        ``params`` - synchronous without it, loaded with it.  Use ``n_sync_rpm`` or
        ``n_e_rpm``.

    Raises
    ------
    ParameterError
        For ``n_e_rpm`` without ``params``, ``n_sync_rpm`` with ``params`` or both given.

    Notes
    -----
    The defaults differ on purpose from :func:`ifmdh_tf.paper.experiments.case_inputs`, which
    fixes the paper's experiment for Figures 7-8 (24 s at 100 Hz, 170 N·m, loaded
    plateau speeds).  These records serve the fitting and diagnosis tests, doctests and
    benchmarks: ``duration`` and ``shape`` scale together so a 2-8 s record keeps the
    case's form; 1 kHz is a bench acquisition rate; the load is a medium one (100 N·m,
    ≈ 13 MPa); and the plateau speeds are synchronous, so the input programme - what
    the inverter is told - does not depend on the parameter set whose record it is (a
    hidden truth must not leak into the inputs) and needs no steady-state solve.  The
    e-motor then runs below them by its slip: with the ``paper`` preset at 100 N·m, at
    about 227 and 945 rpm.  Those tests were written against these defaults, so they
    are kept; every one is a parameter, and the paper's version is one call away (see
    the example).

    Examples
    --------
    >>> from ifmdh_tf.paper import cases
    >>> df = cases.case1_inputs(duration=10.0, sample_rate=10.0)
    >>> round(float(df["f_s_Hz"].min()), 3), round(float(df["f_s_Hz"].max()), 3)
    (9.333, 33.333)
    >>> df = cases.case1_inputs(10.0, sample_rate=10.0, n_sync_rpm=(300.0, 900.0))
    >>> float(df["f_s_Hz"].min()), float(df["f_s_Hz"].max())       # 4-pole: n/30
    (10.0, 30.0)

    The paper's Case 1 as :mod:`ifmdh_tf.paper.experiments` defines it:

    >>> import numpy as np, ifmdh_tf
    >>> from ifmdh_tf.paper import experiments
    >>> p = ifmdh_tf.presets.paper()
    >>> shape = [s / sum(experiments.SCHEDULE) for s in experiments.SCHEDULE[:4]]
    >>> a = cases.case1_inputs(24.0, sample_rate=100.0, T_l=170.0, shape=shape, params=p,
    ...                            n_e_rpm=experiments.CASES[1].n_e_rpm)
    >>> b = experiments.case_inputs(1, p)
    >>> bool(np.allclose(a.to_numpy(), b.to_numpy(), rtol=1e-12, atol=1e-9))
    True
    """
    t = time_grid(duration, sample_rate)
    knots = _shape_knots(shape, duration)
    n_sync_rpm, n_e_rpm = _case1_plateaus(n_sync_rpm, n_e_rpm, n_low, n_high, params)
    if params is None:
        f_lo, f_hi = rpm_to_hz(n_sync_rpm, 2 if pole_pairs is None else pole_pairs)
    else:
        if pole_pairs is not None and pole_pairs != params.motor.pole_pairs:
            raise ParameterError(
                f"pole_pairs = {pole_pairs!r} contradicts params '{params.name}' "
                f"(motor.pole_pairs = {params.motor.pole_pairs}); leave it out with params"
            )
        f_lo = frequency_for_speed(params, float(n_e_rpm[0]), float(T_l))
        f_hi = frequency_for_speed(params, float(n_e_rpm[1]), float(T_l))
    f = ramp_profile(t, knots, f_lo, f_hi)
    return input_frame(t, f, np.full_like(t, float(T_l)))


def _case1_plateaus(n_sync_rpm, n_e_rpm, n_low, n_high, params):
    """(n_sync_rpm, n_e_rpm) of :func:`case1_inputs`, one of them None; the deprecated
    ``n_low``/``n_high`` mapped to the one they meant (synchronous without params)."""
    import warnings

    if n_low is not None or n_high is not None:
        new = "n_sync_rpm" if params is None else "n_e_rpm"
        warnings.warn(f"case1_inputs(n_low=, n_high=) is deprecated: give {new}=(low, high)",
                      DeprecationWarning, stacklevel=3)  # fmt: skip
        if n_sync_rpm is not None or n_e_rpm is not None:
            raise ParameterError("give the plateau speeds once: n_sync_rpm or n_e_rpm, "
                                 "not also n_low/n_high")  # fmt: skip
        lo = _CASE1.n_e_rpm[0] if n_low is None else n_low
        hi = _CASE1.n_e_rpm[1] if n_high is None else n_high
        n_sync_rpm, n_e_rpm = ((lo, hi), None) if params is None else (None, (lo, hi))
    if n_sync_rpm is not None and n_e_rpm is not None:
        raise ParameterError("give n_sync_rpm (synchronous) or n_e_rpm (loaded), not both")
    if n_e_rpm is not None and params is None:
        raise ParameterError("n_e_rpm (loaded e-motor speeds) needs params; without params "
                             "give synchronous speeds n_sync_rpm")  # fmt: skip
    if n_sync_rpm is not None and params is not None:
        raise ParameterError("n_sync_rpm is a synchronous speed and does not use params; "
                             "with params give loaded speeds n_e_rpm, or drop params and "
                             "give pole_pairs")  # fmt: skip
    pair = n_sync_rpm if params is None else n_e_rpm
    if pair is None:
        pair = tuple(_CASE1.n_e_rpm)
    try:
        lo, hi = (float(v) for v in pair)
    except (TypeError, ValueError):
        raise ParameterError(f"plateau speeds must be (low, high) in rpm, got {pair!r}") from None
    return ((lo, hi), None) if params is None else (None, (lo, hi))


@renamed_keywords(rate="sample_rate")
def case2_inputs(duration: float = 20.0, *, sample_rate: float = 1000.0,
                 T_low: float = _CASE2.T_l_Nm[0], T_high: float = _CASE2.T_l_Nm[1],
                 f_s: float = 25.0, shape=(0.1, 0.3, 0.2, 0.3)) -> pd.DataFrame:  # fmt: skip
    """Case 2 of the paper: varying load at constant supply frequency.

    The load holds ``T_low``, ramps to ``T_high``, holds, ramps back and holds - the
    Table 4 case of :data:`ifmdh_tf.paper.experiments.CASES` with the shape of
    :func:`ifmdh_tf.paper.experiments.ramp_profile`.

    Parameters
    ----------
    duration, sample_rate : float
        Record length [s] and sample rate [Hz].
    T_low, T_high : float
        Plateau loads [N·m]; default Table 4's 50 and 170 N·m (valve 0.4 V - 0.8 V).
    f_s : float
        Constant supply frequency [Hz].
    shape : sequence of 4 float
        Fractions of ``duration``: first hold, ramp up, top hold, ramp down.

    Notes
    -----
    The paper does not print Case 2's inverter frequency.
    :func:`ifmdh_tf.paper.experiments.case_inputs` assumes 27.74 Hz (the one frequency
    Section 6.3.2 names) for the paper's figures; these test records keep 25 Hz
    (750 rpm synchronous), against which the existing tests and benchmarks were written.
    Duration, sample rate and shape differ for the reasons given in :func:`case1_inputs`.

    Examples
    --------
    >>> from ifmdh_tf.paper import cases
    >>> df = cases.case2_inputs(duration=10.0, sample_rate=10.0)
    >>> float(df["T_l_Nm"].min()), float(df["T_l_Nm"].max()), df["f_s_Hz"].unique().tolist()
    (50.0, 170.0, [25.0])

    The paper's Case 2 as :mod:`ifmdh_tf.paper.experiments` defines it:

    >>> import numpy as np
    >>> from ifmdh_tf.paper import experiments
    >>> shape = [s / sum(experiments.SCHEDULE) for s in experiments.SCHEDULE[:4]]
    >>> a = cases.case2_inputs(24.0, sample_rate=100.0, f_s=experiments.CASES[2].f_s_Hz,
    ...                            shape=shape)
    >>> bool(np.allclose(a.to_numpy(), experiments.case_inputs(2).to_numpy(), atol=1e-9))
    True
    """
    t = time_grid(duration, sample_rate)
    T = ramp_profile(t, _shape_knots(shape, duration), T_low, T_high)
    return input_frame(t, np.full_like(t, float(f_s)), T)
