"""Linearisation of the 7-state plant at a steady operating point.

The matrices come from the analytic Jacobians of the symbolic model (no finite
differences).  The result is a named ``control.StateSpace``: inputs ``f_s``,
``T_l``; states as in :data:`~ifmdh_tf.model.STATE_NAMES`; SI outputs
:data:`~ifmdh_tf.model.OUTPUT_NAMES`, so ``sys[output, input]`` picks any path
for Bode plots, step responses or pole-zero maps.

Examples
--------
>>> import ifmdh_tf, control as ct
>>> sys = ifmdh_tf.linearize(ifmdh_tf.presets.paper(), 27.74, 100.0)
>>> sys.nstates, sys.input_labels
(7, ['f_s', 'T_l'])
>>> bool(all(p.real < 0 for p in sys.poles()))
True
>>> g = sys["omega_T", "T_l"]                  # load speed per load torque
>>> bool(ct.dcgain(g) < 0)
True
"""

from __future__ import annotations

from typing import Any

import control as ct
import numpy as np

from . import codegen, model

__all__ = [
    "linearize",
    "linear_matrices",
    "poles_at",
    "modes",
    "named_statespace",
    "LinearizedSystem",
    "point_arguments",
]


def point_arguments(x0, u0, ninputs: int):
    """``(x0, u0)`` as flat float arrays; x0 may be a python-control ``OperatingPoint``
    or the package's :class:`~ifmdh_tf.steady.SteadyState` (its states and inputs are used).

    Examples
    --------
    >>> x, u = point_arguments([1, 2], None, 2)
    >>> x.tolist(), u.tolist()
    ([1.0, 2.0], [0.0, 0.0])
    """
    from control.nlsys import OperatingPoint

    from .steady import SteadyState

    if isinstance(x0, SteadyState):
        u0 = x0.u if u0 is None else u0
        x0 = x0.x
    if isinstance(x0, OperatingPoint):
        u0 = x0.inputs if u0 is None else u0
        x0 = x0.states
    x0 = np.asarray(x0, float).ravel()
    u0 = np.zeros(ninputs) if u0 is None else np.asarray(u0, float).ravel()
    return x0, u0


def named_statespace(A, B, C, D, source, *, copy_names=False, **kwargs):
    """A ``control.StateSpace`` carrying the signal names of ``source`` (a linearisation).

    With ``copy_names`` python-control's "linearized" naming is used, else the state,
    input and output labels of ``source`` (overridable through ``kwargs``).

    Examples
    --------
    >>> import numpy as np, ifmdh_tf
    >>> src = ifmdh_tf.plant(ifmdh_tf.presets.paper())
    >>> Z = np.zeros
    >>> named_statespace(Z((7, 7)), Z((7, 2)), Z((9, 7)), Z((9, 2)), src).input_labels
    ['f_s', 'T_l']
    """
    import control as ct

    lin = ct.StateSpace(A, B, C, D, remove_useless_states=False)
    if copy_names:
        lin._copy_names(source, prefix_suffix_name="linearized")
    else:
        kwargs.setdefault("states", list(source.state_labels))
        kwargs.setdefault("inputs", list(source.input_labels))
        kwargs.setdefault("outputs", list(source.output_labels))
    return ct.StateSpace(lin, **kwargs)


def linear_matrices(params, x, u, t: float = 0.0):
    """(A, B, C, D) of the plant at state ``x`` and input ``u`` (need not be steady).

    Examples
    --------
    >>> import ifmdh_tf
    >>> p = ifmdh_tf.presets.paper()
    >>> op = ifmdh_tf.steady_state(p, 30.0, 50.0)
    >>> A, B, C, D = ifmdh_tf.linearization.linear_matrices(p, op.x, op.u)
    >>> A.shape
    (7, 7)
    """
    return codegen.bind(params).linear_matrices(t, x, u)


def poles_at(bound, x, u, t: float = 0.0):
    """Eigenvalues of ∂f/∂x at (x, u).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf import codegen, linearization
    >>> p = ifmdh_tf.presets.paper()
    >>> op = ifmdh_tf.steady_state(p, 30.0, 50.0)
    >>> bool(max(linearization.poles_at(codegen.bind(p), op.x, op.u).real) < 0)
    True
    """
    A = np.array(bound.jac_x(t, [float(v) for v in x], [float(v) for v in u], bound.p), float)
    return np.linalg.eigvals(A)


def linearize(params, f_s: float, T_l: float, *, name: str | None = None):
    """Linearised plant at the steady state of (f_s, T_l).

    Parameters
    ----------
    params : Params, str or Mapping
        Parameter set, preset name, path or dotted overrides
        (:func:`~ifmdh_tf.params.as_params`).
    f_s : float
        Supply frequency [Hz].
    T_l : float
        Load torque [N·m].
    name : str, optional
        Name of the returned system.

    Returns
    -------
    LinearizedSystem
        A :class:`control.StateSpace`: deviation model around the operating point
        (SI); the operating point is
        attached as ``sys.operating_point``.

    Raises
    ------
    OperatingPointError
        When (f_s, T_l) has no stable steady state.

    Examples
    --------
    >>> import control as ct, ifmdh_tf
    >>> sys = ifmdh_tf.linearize(ifmdh_tf.presets.paper(), 27.74, 100.0)
    >>> g = sys["omega_T", "T_l"]
    >>> bool(ct.dcgain(g) < 0)
    True
    """

    from .params import as_params
    from .steady import steady_state

    params = as_params(params)
    op = steady_state(params, f_s, T_l)
    A, B, C, D = codegen.bind(params).linear_matrices(0.0, op.x, op.u)
    sys = LinearizedSystem(
        A, B, C, D,
        states=list(model.STATE_NAMES), inputs=list(model.INPUT_NAMES),
        outputs=list(model.OUTPUT_NAMES),
        name=name or f"{params.name}_linearized",
    )  # fmt: skip
    sys.operating_point = op
    return sys


class LinearizedSystem(ct.StateSpace):
    """A ``control.StateSpace`` that keeps its ``operating_point`` when indexed.

    ``sys["omega_T", "T_l"]`` of a plain StateSpace returns a new StateSpace without the
    attributes of the original; this subclass carries ``operating_point`` over.

    Examples
    --------
    >>> import ifmdh_tf
    >>> sys = ifmdh_tf.linearize(ifmdh_tf.presets.paper(), 27.74, 100.0)
    >>> sys["omega_T", "T_l"].operating_point is sys.operating_point
    True
    """

    operating_point: Any = None

    def __getitem__(self, key):
        sub = super().__getitem__(key)
        out = LinearizedSystem(
            sub.A, sub.B, sub.C, sub.D, name=sub.name, states=list(sub.state_labels),
            inputs=list(sub.input_labels), outputs=list(sub.output_labels),
        )  # fmt: skip
        out.operating_point = self.operating_point
        return out


def modes(params, f_s: float, T_l: float):
    """Poles of the linearisation with natural frequency, damping and the states they live in.

    Returns
    -------
    pandas.DataFrame
        One row per pole (complex pairs once): ``pole``, ``wn_rad_s``, ``f_Hz``,
        ``zeta``, and ``dominant`` (the state with the largest share of the
        eigenvector, after scaling states to their operating magnitudes).

    Examples
    --------
    >>> import ifmdh_tf
    >>> df = ifmdh_tf.linearization.modes(ifmdh_tf.presets.paper(), 27.74, 100.0)
    >>> bool((df["zeta"] > 0).all())
    True
    """
    import pandas as pd

    sys = linearize(params, f_s, T_l)
    A = sys.A
    w, V = np.linalg.eig(A)
    x0 = np.abs(np.asarray(sys.operating_point.x, float))
    scale = np.where(x0 > 0, x0, 1.0)
    rows = []
    for k in np.argsort(np.abs(w)):
        lam = w[k]
        if lam.imag < -1e-9:
            continue
        v = np.abs(V[:, k]) / scale
        wn = abs(lam)
        rows.append(
            {
                "pole": lam,
                "wn_rad_s": wn,
                "f_Hz": wn / (2 * np.pi),
                "zeta": -lam.real / wn if wn > 0 else 1.0,
                "dominant": model.STATE_NAMES[int(np.argmax(v))],
            }
        )
    return pd.DataFrame(rows)
