"""The closed loop's integration: absolute-tolerance scales of the loop's states and one LSODA
run of the loop's right-hand side, shared by the continuous path (:mod:`.loop`) and the sampled
one (:mod:`.sampled`).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from ..numeric.results import state_scale

__all__ = ["loop_scale", "integrate"]


def loop_scale(params, x0, k: int, *, f_cmd=None) -> np.ndarray:
    """Typical magnitudes of the loop's states ``(x, x_c)`` for absolute tolerances.

    The plant's from :func:`~ifmdh_tf.numeric.results.state_scale` at the frequency of
    the run (the largest command ``f_cmd`` in open loop, else the start state's, at least
    the inverter's ``f_max`` or 1 Hz, so a run from standstill has a finite scale), the
    drive's states (Hz) at the same frequency.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.closed_loop.integration import loop_scale
    >>> bool((loop_scale(ifmdh_tf.presets.paper(), [0.0] * 7, 1) > 0).all())
    True
    """
    if f_cmd is not None:
        f_top = float(np.max(np.abs(f_cmd)))
    else:
        f_top = abs(float(x0[0])) * params.motor.pole_pairs / math.pi
    if params.inverter is not None:
        f_top = max(f_top, abs(float(params.inverter.f_max)))
    f_top = max(f_top, 1.0)
    return np.concatenate([state_scale(params, x0, f_top), np.full(k, f_top)])


def integrate(rhs, jac, z0, t_eval, kinks, rtol, atol, *, args=(), h0=0.0):
    """LSODA (odeint) of the loop from ``z0`` over ``t_eval``: ``(Z (states × times), info)``.

    ``h0``: the first step to try [s] (0: the solver's choice).

    Raises
    ------
    SimulationError
        When the solver fails (the time and the plant's state named).

    Examples
    --------
    >>> import numpy as np
    >>> from ifmdh_tf.closed_loop.integration import integrate
    >>> Z, info = integrate(lambda z, t: -z, lambda z, t: [[-1.0]], np.array([1.0]),
    ...                     np.array([0.0, 1.0]), np.array([]), 1e-10, 1e-12)
    >>> round(float(Z[0, -1]), 6)
    0.367879
    """
    from scipy.integrate import odeint

    from ..numeric.results import check_odeint

    kw = {"tcrit": kinks} if 0 < kinks.size < 20000 else {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with np.errstate(all="ignore"):
            Z, info = odeint(rhs, z0, t_eval, args=args, Dfun=jac, rtol=rtol, atol=atol,
                             full_output=True, mxstep=200000, h0=h0, **kw)  # fmt: skip
    check_odeint(Z[:, :7], info, t_eval)
    return Z.T.copy(), info
