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

import numpy as np

from . import codegen, model

__all__ = [
    "linearize",
    "linear_matrices",
    "poles_at",
    "modes",
    "named_statespace",
    "point_arguments",
]


def point_arguments(x0, u0, ninputs: int):
    """``(x0, u0)`` as flat float arrays; accepts a python-control ``OperatingPoint`` as x0.

    Examples
    --------
    >>> x, u = point_arguments([1, 2], None, 2)
    >>> x.tolist(), u.tolist()
    ([1.0, 2.0], [0.0, 0.0])
    """
    from control.nlsys import OperatingPoint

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
    params : Params
    f_s : float
        Supply frequency [Hz].
    T_l : float
        Load torque [N·m].
    name : str, optional
        Name of the returned system.

    Returns
    -------
    control.StateSpace
        Deviation model around the operating point (SI); the operating point is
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
    import control as ct

    from .steady import steady_state

    op = steady_state(params, f_s, T_l)
    A, B, C, D = codegen.bind(params).linear_matrices(0.0, op.x, op.u)
    sys = ct.ss(
        A, B, C, D,
        states=list(model.STATE_NAMES), inputs=list(model.INPUT_NAMES),
        outputs=list(model.OUTPUT_NAMES),
        name=name or f"{params.name}_linearized",
    )  # fmt: skip
    sys.operating_point = op
    return sys


def modes(params, f_s: float, T_l: float):
    """Poles of the linearisation with natural frequency, damping and the states they live in.

    Returns
    -------
    pandas.DataFrame
        One row per pole (complex pairs once): ``pole``, ``wn_rad_s``, ``f_Hz``,
        ``zeta``, ``dominant`` (the state with the largest participation factor,
        abs(v_i·w_i) of the right and left eigenvectors: scale-free), ``mode`` (the
        mode named after that state, :data:`MODE_NAMES`) and ``participation`` (the
        states with a share of at least 10 %).

    Examples
    --------
    >>> import ifmdh_tf
    >>> df = ifmdh_tf.linearization.modes(ifmdh_tf.presets.paper(), 27.74, 100.0)
    >>> bool((df["zeta"] > 0).all())
    True
    >>> df["mode"].tolist()
    ['hydraulic (oil column)', 'e-motor', 'pump coupling', 'load coupling']
    """
    import pandas as pd

    sys = linearize(params, f_s, T_l)
    A = sys.A
    w, V = np.linalg.eig(A)
    part = np.abs(V * np.linalg.inv(V).T)  # participation factors, column k: mode k
    rows = []
    for k in np.argsort(np.abs(w)):
        lam = w[k]
        if lam.imag < -1e-9:
            continue
        share = part[:, k] / part[:, k].sum()
        wn = abs(lam)
        dom = model.STATE_NAMES[int(np.argmax(share))]
        rows.append(
            {
                "pole": lam,
                "wn_rad_s": wn,
                "f_Hz": wn / (2 * np.pi),
                "zeta": -lam.real / wn if wn > 0 else 1.0,
                "dominant": dom,
                "mode": MODE_NAMES[dom],
                "participation": ", ".join(
                    f"{model.STATE_NAMES[i]} {share[i]:.0%}"
                    for i in np.argsort(-share)
                    if share[i] >= 0.1
                ),
            }
        )
    return pd.DataFrame(rows)


#: mode name by the state that participates most in it
MODE_NAMES = {
    "omega_e": "e-motor",
    "omega_p": "pump coupling",
    "theta_1": "pump coupling",
    "omega_m": "hydraulic motor",
    "omega_T": "load",
    "theta_2": "load coupling",
    "P": "hydraulic (oil column)",
}
