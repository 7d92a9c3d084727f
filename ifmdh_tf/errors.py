"""Exceptions and warnings of the toolbox.

Every error a user can cause is one of these classes; anything else escaping
from the toolbox is a bug.  They pickle, so they travel back from worker
processes of a sweep intact.
"""

from __future__ import annotations

__all__ = [
    "IfmdhError",
    "ParameterError",
    "DataError",
    "OperatingPointError",
    "SimulationError",
    "IfmdhWarning",
]


class IfmdhError(Exception):
    """Base class of all errors raised by ``ifmdh_tf`` for bad input or failed numerics.

    Examples
    --------
    >>> issubclass(ParameterError, IfmdhError)
    True
    """

    def __reduce__(self):  # keep picklable even when subclasses add attributes
        return (self.__class__, self.args, self.__dict__ or None)

    def __setstate__(self, state):
        if state:
            self.__dict__.update(state)


class ParameterError(IfmdhError, ValueError):
    """A parameter (or parameter file) is missing, unknown or out of range.

    The message names the parameter, its value and the rule it breaks.

    Examples
    --------
    >>> issubclass(ParameterError, ValueError)
    True
    """


class DataError(IfmdhError, ValueError):
    """A data file or data frame is malformed (columns, units, time axis, values).

    Examples
    --------
    >>> issubclass(DataError, ValueError)
    True
    """


class OperatingPointError(IfmdhError, RuntimeError):
    """No stable steady state exists for the requested inputs.

    Attributes
    ----------
    f_s : float
        Supply frequency [Hz] of the request.
    T_l : float
        Load torque [N·m] of the request.
    breakdown_torque : float or None
        Breakdown (pull-out) torque of the e-motor at ``f_s`` [N·m], when known.

    Examples
    --------
    >>> e = OperatingPointError('no', f_s=10.0, T_l=900.0, breakdown_torque=300.0)
    >>> import pickle; pickle.loads(pickle.dumps(e)).breakdown_torque
    300.0
    """

    def __init__(self, message, *, f_s=None, T_l=None, breakdown_torque=None):
        super().__init__(message)
        self.f_s = f_s
        self.T_l = T_l
        self.breakdown_torque = breakdown_torque


class SimulationError(IfmdhError, RuntimeError):
    """The time integration failed.

    Attributes
    ----------
    t : float or None
        Last time [s] the solver reached.
    state : dict or None
        State at that time (SI), keyed by state name.

    Examples
    --------
    >>> import pickle
    >>> pickle.loads(pickle.dumps(SimulationError('x', t=1.5))).t
    1.5
    """

    def __init__(self, message, *, t=None, state=None):
        super().__init__(message)
        self.t = t
        self.state = state


class IfmdhWarning(UserWarning):
    """Warnings of the toolbox (e.g. poorly identifiable parameters).

    Examples
    --------
    >>> issubclass(IfmdhWarning, UserWarning)
    True
    """
