"""Linearisation of the 7-state plant at a steady operating point.

The matrices come from the analytic Jacobians of the symbolic model (no finite
differences).  The result is a named ``control.StateSpace``: inputs ``f_s``,
``T_l``; states as in :data:`~ifmdh_tf.physics.names.STATE_NAMES`; SI outputs
:data:`~ifmdh_tf.physics.names.OUTPUT_NAMES`, so ``sys[output, input]`` picks any path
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

from ..numeric import codegen
from ..physics import model
from .steady import poles_at, steady_state

__all__ = [
    "linearize",
    "linear_matrices",
    "poles_at",
    "modes",
    "LinearizedSystem",
]


def linear_matrices(params, x, u, t: float = 0.0):
    """(A, B, C, D) of the plant at state ``x`` and input ``u`` (need not be steady).

    Examples
    --------
    >>> import ifmdh_tf
    >>> p = ifmdh_tf.presets.paper()
    >>> op = ifmdh_tf.steady_state(p, 30.0, 50.0)
    >>> A, B, C, D = ifmdh_tf.analysis.linearization.linear_matrices(p, op.x, op.u)
    >>> A.shape
    (7, 7)
    """
    return codegen.bind(params).linear_matrices(t, x, u)


#: engineering-unit state names and factors from SI (rpm, rad, MPa)
ENGINEERING_STATES = (("n_e_rpm", 30 / np.pi), ("n_p_rpm", 30 / np.pi), ("theta_1_rad", 1.0),
                      ("n_m_rpm", 30 / np.pi), ("n_T_rpm", 30 / np.pi), ("theta_2_rad", 1.0),
                      ("p_MPa", 1e-6))  # fmt: skip


def _engineering(A, B, C, D):
    """State and output scaling to rpm, MPa, L/min, N·m (inputs stay Hz and N·m)."""
    s = np.array([f for _, f in ENGINEERING_STATES])
    y = np.array([model.CHANNELS[ch][1] for ch in _ENG_OUTPUTS])
    return (A * s[:, None] / s[None, :], B * s[:, None], C * y[:, None] / s[None, :],
            D * y[:, None])  # fmt: skip


_ENG_OUTPUTS = tuple(
    next(ch for ch, (nm, _f) in model.CHANNELS.items() if nm == name) for name in model.OUTPUT_NAMES
)


def linearize(params, f_s: float, T_l: float, *, name: str | None = None, units: str = "si"):
    """Linearised plant at the steady state of (f_s, T_l).

    Parameters
    ----------
    params : Params, str or Mapping
        Parameter set, preset name, path or dotted overrides
        (:func:`~ifmdh_tf.parameters.files.as_params`).
    f_s : float
        Supply frequency [Hz].
    T_l : float
        Load torque [N·m].
    name : str, optional
        Name of the returned system.
    units : {"si", "engineering"}
        ``"engineering"``: states and outputs in rpm, MPa, L/min, N·m (and rad for the
        twists), named like the data-file channels (``n_T_rpm``, ``p_MPa``, ...); the
        inputs stay ``f_s`` [Hz] and ``T_l`` [N·m].  The gains then read like the data
        files and the transfer functions are well scaled.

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
    >>> eng = ifmdh_tf.linearize(ifmdh_tf.presets.paper(), 27.74, 100.0, units="engineering")
    >>> round(float(ct.dcgain(eng["n_T_rpm", "T_l"])) / float(ct.dcgain(g)), 4)   # rpm per rad/s
    9.5493
    """

    from ..errors import ParameterError
    from ..parameters.files import as_params

    params = as_params(params)
    if units not in ("si", "engineering"):
        raise ParameterError(f"units = {units!r}; expected 'si' or 'engineering'")
    op = steady_state(params, f_s, T_l)
    A, B, C, D = codegen.bind(params).linear_matrices(0.0, op.x, op.u)
    states, outputs = list(model.STATE_NAMES), list(model.OUTPUT_NAMES)
    if units == "engineering":
        A, B, C, D = _engineering(A, B, C, D)
        states, outputs = [n for n, _f in ENGINEERING_STATES], list(_ENG_OUTPUTS)
    sys = LinearizedSystem(
        A, B, C, D,
        states=states, inputs=list(model.INPUT_NAMES), outputs=outputs,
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
        ``zeta``, ``dominant`` (the state with the largest participation factor,
        abs(v_i·w_i) of the right and left eigenvectors: scale-free), ``mode`` (the
        mode named after that state, ``MODE_NAMES``) and ``participation`` (the
        states with a share of at least 10 %).

    Examples
    --------
    >>> import ifmdh_tf
    >>> df = ifmdh_tf.analysis.linearization.modes(ifmdh_tf.presets.paper(), 27.74, 100.0)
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
