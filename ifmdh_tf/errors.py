"""Exceptions and warnings of the toolbox.

Every error a user can cause is one of these classes; anything else escaping
from the toolbox is a bug.  They pickle, so they travel back from worker
processes of a sweep intact.
"""

from __future__ import annotations

import functools
import warnings

__all__ = [
    "IfmdhError",
    "ParameterError",
    "DataError",
    "OperatingPointError",
    "SimulationError",
    "ResourceError",
    "IfmdhWarning",
    "renamed_keywords",
    "deprecated_alias",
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


class ResourceError(IfmdhError, MemoryError):
    """A computation ran out of memory; the message names the stage and the problem size.

    Examples
    --------
    >>> issubclass(ResourceError, MemoryError)
    True
    """


class IfmdhWarning(UserWarning):
    """Warnings of the toolbox (e.g. poorly identifiable parameters).

    Examples
    --------
    >>> issubclass(IfmdhWarning, UserWarning)
    True
    """


def renamed_keywords(**renames: str):
    """Decorator: keyword arguments renamed ``old=new`` keep working, with a DeprecationWarning.

    The decorated function shows only the new names (``inspect.signature`` and
    ``help()`` follow ``__wrapped__``); an old name is mapped to the new one and warned about,
    and giving both is a :class:`TypeError`.  The mapping is kept in ``__renamed_keywords__``.

    Examples
    --------
    >>> import warnings
    >>> @renamed_keywords(rate="sample_rate")
    ... def grid(*, sample_rate=10.0):
    ...     return sample_rate
    >>> with warnings.catch_warnings(record=True) as w:
    ...     warnings.simplefilter("always")
    ...     grid(rate=5.0), str(w[0].message)
    (5.0, 'grid(rate=...) is renamed grid(sample_rate=...)')
    >>> grid(rate=5.0, sample_rate=5.0)
    Traceback (most recent call last):
        ...
    TypeError: grid() got rate= and sample_rate=; rate is the old name of sample_rate
    """

    def decorate(fn):
        name = fn.__name__

        @functools.wraps(fn)
        def wrapper(*args, **kwargs):
            for old, new in renames.items():
                if old in kwargs:
                    if new in kwargs:
                        raise TypeError(f"{name}() got {old}= and {new}=; {old} is the old "
                                        f"name of {new}")  # fmt: skip
                    warnings.warn(f"{name}({old}=...) is renamed {name}({new}=...)",
                                  DeprecationWarning, stacklevel=2)  # fmt: skip
                    kwargs[new] = kwargs.pop(old)
            return fn(*args, **kwargs)

        wrapper.__renamed_keywords__ = dict(renames)
        return wrapper

    return decorate


def deprecated_alias(new: str, *, note: str = ""):
    """A read-only property that returns attribute ``new`` with a DeprecationWarning.

    For a result attribute renamed to the package's vocabulary (docs/api.md, "One
    vocabulary"): the old name keeps working and says what to use instead.

    Examples
    --------
    >>> import warnings
    >>> class Result:
    ...     values = {"k": 1.0}
    ...     coefficients = deprecated_alias("values")
    >>> with warnings.catch_warnings(record=True) as w:
    ...     warnings.simplefilter("always")
    ...     Result().coefficients, str(w[0].message)
    ({'k': 1.0}, 'Result.coefficients is renamed Result.values')
    """

    class _Alias:
        def __set_name__(self, owner, old):
            self.old = old

        def __get__(self, obj, owner=None):
            if obj is None:
                return self
            warnings.warn(f"{type(obj).__name__}.{self.old} is renamed {type(obj).__name__}."
                          f"{new}{note}", DeprecationWarning, stacklevel=2)  # fmt: skip
            return getattr(obj, new)

    alias = _Alias()
    alias.__doc__ = f"Deprecated name of ``{new}``{note}."
    return alias
