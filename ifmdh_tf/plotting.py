"""Shared plotting helpers (matplotlib); every function returns the Figure.

Feature modules draw their own figures (stiffness studies, identification planes,
diagnosis traces) with these building blocks.
"""

from __future__ import annotations

import numpy as np

__all__ = ["plot_records", "bode", "new_figure", "CHANNEL_LABELS"]

CHANNEL_LABELS = {
    "n_e_rpm": "e-motor speed [rpm]",
    "n_p_rpm": "pump speed [rpm]",
    "n_m_rpm": "hydraulic-motor speed [rpm]",
    "n_T_rpm": "load speed [rpm]",
    "p_MPa": "pressure [MPa]",
    "q_p_Lmin": "pump flow [L/min]",
    "q_m_Lmin": "motor flow [L/min]",
    "T_e_Nm": "e-motor torque [N·m]",
    "T_sh_Nm": "shaft torque [N·m]",
    "f_s_Hz": "supply frequency [Hz]",
    "T_l_Nm": "load torque [N·m]",
}


def new_figure(nrows=1, ncols=1, **kw):
    """A matplotlib Figure and axes (uses the object API, no global state).

    Examples
    --------
    >>> from ifmdh_tf import plotting
    >>> fig, axes = plotting.new_figure(2, 1)
    >>> axes.shape
    (2, 1)
    """
    from matplotlib.figure import Figure

    kw.setdefault("figsize", (7.5, 2.2 * nrows + 0.6))
    fig = Figure(layout="constrained", figsize=kw.pop("figsize"))
    axes = fig.subplots(nrows, ncols, squeeze=False, **kw)
    return fig, axes


def plot_records(records: dict, channels, *, regions=None):
    """Overlay records (name -> DataFrame in the data-file format), one axis per channel.

    ``regions`` is an optional list of ``{"channel", "t_start", "t_end"}`` to shade.

    Examples
    --------
    >>> import pandas as pd
    >>> from ifmdh_tf import plotting
    >>> rec = pd.DataFrame({"time_s": [0.0, 1.0], "n_T_rpm": [700.0, 710.0]})
    >>> len(plotting.plot_records({"run": rec}, ["n_T_rpm"]).axes)
    1
    """
    channels = [c for c in channels if any(c in df for df in records.values())]
    fig, axes = new_figure(len(channels), 1, sharex=True)
    for ax, ch in zip(axes[:, 0], channels, strict=True):
        for name, df in records.items():
            if ch in df:
                ax.plot(df["time_s"], df[ch], label=name, lw=1.0 if name == "measured" else 1.4)
        for reg in regions or []:
            if reg.get("channel") == ch:
                ax.axvspan(reg["t_start"], reg["t_end"], color="tab:red", alpha=0.12)
        ax.set_ylabel(CHANNEL_LABELS.get(ch, ch))
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(loc="best", fontsize="small")
    axes[-1, 0].set_xlabel("time [s]")
    return fig


def bode(systems: dict, omega=None):
    """Bode magnitude/phase of SISO python-control systems (label -> system).

    Examples
    --------
    >>> import control as ct
    >>> from ifmdh_tf import plotting
    >>> len(plotting.bode({"lag": ct.tf([1], [1, 1])}).axes)
    2
    """
    import control as ct

    omega = np.logspace(-1, 3, 500) if omega is None else np.asarray(omega)
    fig, axes = new_figure(2, 1, sharex=True)
    for label, sys in systems.items():
        resp = ct.frequency_response(sys, omega)
        mag = np.abs(np.squeeze(resp.complex))
        ph = np.unwrap(np.angle(np.squeeze(resp.complex))) * 180 / np.pi
        axes[0, 0].loglog(omega, mag, label=label)
        axes[1, 0].semilogx(omega, ph, label=label)
    axes[0, 0].set_ylabel("|G(jω)|")
    axes[1, 0].set_ylabel("phase [deg]")
    axes[1, 0].set_xlabel("ω [rad/s]")
    for ax in axes[:, 0]:
        ax.grid(True, which="both", alpha=0.3)
    axes[0, 0].legend(fontsize="small")
    return fig
