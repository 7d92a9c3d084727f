"""Shared plotting helpers (matplotlib); every function returns the Figure.

Feature modules draw their own figures (stiffness studies, identification planes,
diagnosis traces) with these building blocks.  As in python-control, every plot

* takes ``ax=``: an Axes (or an array of Axes, one per panel) to draw into; the
  figure returned is then the one those axes belong to;
* otherwise makes a new figure **with pyplot**, so a script's ``plt.show()`` shows it.
  ``with plotting.detached():`` (or ``plotting.defaults["pyplot"] = False``) makes bare
  :class:`matplotlib.figure.Figure` objects instead, which nothing keeps alive (batch
  jobs that write hundreds of figures use this).
"""

from __future__ import annotations

import contextlib

import numpy as np

__all__ = ["plot_records", "bode", "new_figure", "detached", "defaults", "CHANNEL_LABELS"]

#: ``pyplot``: new figures are made with :func:`matplotlib.pyplot.figure` (True) or detached
defaults = {"pyplot": True}


@contextlib.contextmanager
def detached():
    """New figures inside the block are bare Figures, not registered with pyplot.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from ifmdh_tf.support import plotting
    >>> with plotting.detached():
    ...     fig, _ = plotting.new_figure()
    >>> fig.number if hasattr(fig, "number") else "detached"
    'detached'
    """
    old = defaults["pyplot"]
    defaults["pyplot"] = False
    try:
        yield
    finally:
        defaults["pyplot"] = old


def _given_axes(ax, nrows: int, ncols: int, subplot_kw=None):
    from matplotlib.axes import Axes

    from ..errors import ParameterError

    flat = [ax] if isinstance(ax, Axes) else list(np.ravel(np.asarray(ax, dtype=object)))
    if len(flat) != nrows * ncols or not all(isinstance(a, Axes) for a in flat):
        raise ParameterError(
            f"this plot draws {nrows}×{ncols} axes; ax= must be "
            f"{'one Axes' if nrows * ncols == 1 else f'{nrows * ncols} Axes'}, got {ax!r}"
        )
    proj = (subplot_kw or {}).get("projection")
    if proj is not None and any(a.name != proj for a in flat):
        raise ParameterError(f"this plot needs axes with projection={proj!r}")
    axes = np.empty(len(flat), dtype=object)
    axes[:] = flat
    return flat[0].get_figure(root=True), axes.reshape(nrows, ncols)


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


def new_figure(nrows=1, ncols=1, *, ax=None, figsize=None, sharex=False, sharey=False,
               subplot_kw=None):  # fmt: skip
    """A Figure and a (nrows, ncols) array of axes: the given ``ax``, or a new figure.

    A new figure is made with pyplot unless :func:`detached` (see the module docstring).

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from ifmdh_tf.support import plotting
    >>> fig, axes = plotting.new_figure(2, 1)
    >>> axes.shape, plt.fignum_exists(fig.number)
    ((2, 1), True)
    >>> fig2, ax2 = plotting.new_figure(1, 1, ax=axes[0, 0])     # draw into existing axes
    >>> fig2 is fig
    True
    >>> plt.close("all")
    """
    if ax is not None:
        return _given_axes(ax, nrows, ncols, subplot_kw)
    figsize = (7.5, 2.2 * nrows + 0.6) if figsize is None else figsize
    if defaults["pyplot"]:
        import matplotlib.pyplot as plt

        fig = plt.figure(layout="constrained", figsize=figsize)
    else:
        from matplotlib.figure import Figure

        fig = Figure(layout="constrained", figsize=figsize)
    axes = fig.subplots(
        nrows, ncols, squeeze=False, sharex=sharex, sharey=sharey, subplot_kw=subplot_kw
    )
    return fig, axes


def plot_records(records: dict, channels, *, regions=None, ax=None):
    """Overlay records (name -> DataFrame in the data-file format), one axis per channel.

    ``regions`` is an optional list of ``{"channel", "t_start", "t_end"}`` to shade;
    ``ax`` one Axes per plotted channel to draw into.

    Examples
    --------
    >>> import pandas as pd
    >>> from ifmdh_tf.support import plotting
    >>> rec = pd.DataFrame({"time_s": [0.0, 1.0], "n_T_rpm": [700.0, 710.0]})
    >>> len(plotting.plot_records({"run": rec}, ["n_T_rpm"]).axes)
    1
    """
    channels = [c for c in channels if any(c in df for df in records.values())]
    fig, axes = new_figure(len(channels), 1, sharex=True, ax=ax)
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


def bode(systems: dict, omega=None, *, ax=None):
    """Bode magnitude/phase of SISO python-control systems (label -> system).

    ``ax``: two Axes (magnitude, phase) to draw into.

    Examples
    --------
    >>> import control as ct
    >>> from ifmdh_tf.support import plotting
    >>> len(plotting.bode({"lag": ct.tf([1], [1, 1])}).axes)
    2
    """
    import control as ct

    omega = np.logspace(-1, 3, 500) if omega is None else np.asarray(omega)
    fig, axes = new_figure(2, 1, sharex=True, ax=ax)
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
