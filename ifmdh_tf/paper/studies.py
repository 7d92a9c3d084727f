"""The speed-stiffness studies of the paper's Section 6.3 and their figures (Figures 9-12).

Each study returns an :class:`xarray.Dataset` (dims and units in its attributes) and
has a figure function: :func:`frequency_study` / :func:`plot_figure9` (Section 6.3.1),
:func:`motor_study` / :func:`plot_figure10` (6.3.2), :func:`ratio_study` /
:func:`plot_figures11_12` (6.3.3); :func:`plot_study` picks the right one.  The
stiffness itself is :func:`ifmdh_tf.speed_stiffness`.

Examples
--------
>>> from ifmdh_tf.paper import studies
>>> ds = studies.frequency_study(frequencies=[20.0, 40.0], loads=[0.0, 100.0])
>>> bool((ds["K_s_secant"].sel(T_l=100.0) > 0).all())
True
"""

from __future__ import annotations

import numpy as np

from ..analysis.stiffness import RPM, SIDES, STATIC_DEFINITIONS, check_choice, stiffness_arrays
from ..errors import OperatingPointError, ParameterError
from ..numeric import motor_curves

__all__ = [
    "F_MOTOR_STUDY",
    "frequency_study",
    "motor_study",
    "ratio_study",
    "plot_figure9",
    "plot_figure10",
    "plot_figures11_12",
    "plot_study",
]

#: the paper's Section 6.3.2 frequency [Hz]
F_MOTOR_STUDY = 27.74


def _stiffness_vars(res, side, dims, shape):
    q = res[side]
    data = {}
    for d in STATIC_DEFINITIONS:
        data[f"K_s_{d}"] = (dims, (q[f"K_{d}"] / RPM).reshape(shape),
                            {"units": "N·m/rpm",
                             "long_name": f"speed stiffness ({d}, {side} side)"})  # fmt: skip
    data["n_l_rpm"] = (dims, (q["speed"] * RPM).reshape(shape),
                       {"units": "rpm", "long_name": f"steady speed ({side} side)"})  # fmt: skip
    data["drop_ideal_rpm"] = (dims, ((q["ideal_speed"] - q["speed"]) * RPM).reshape(shape),
                              {"units": "rpm",
                               "long_name": "drop against the ideal speed, Eq. (21)"})  # fmt: skip
    data["drop_noload_rpm"] = (dims, ((q["speed0"] - q["speed"]) * RPM).reshape(shape),
                               {"units": "rpm",
                                "long_name": "speed drop against the no-load speed"})  # fmt: skip
    return data


def _curves(params, f_s, n_slip=121):
    """Torque-speed curves of Eq. (1) at each frequency, from 0 to synchronous speed."""
    f = np.atleast_1d(np.asarray(f_s, float))
    slip = np.linspace(0.0, 1.0, n_slip)
    w_sync = 2 * np.pi * f[:, None] / params.motor.pole_pairs
    w_e = w_sync * (1 - slip[None, :])
    T = motor_curves.torque_curve(params, f[:, None], w_e)
    return slip, w_e * RPM, np.broadcast_to(T, w_e.shape)


def _attrs(study, params_names, **extra):
    from .._version import __version__

    a = {"study": study, "params": ", ".join(params_names), "ifmdh_tf_version": __version__,
         "stiffness_unit": "N·m/rpm",
         "definitions": "paper: Eqs. (20)-(22) as printed; secant: T/(w0 - w); "
                        "local: -dT/dw"}  # fmt: skip
    a.update(extra)
    return a


def frequency_study(params=None, frequencies=(15.0, 20.0, 27.74, 35.0, 42.5, 50.0),
                    loads=None, *, side="output"):  # fmt: skip
    """Section 6.3.1 / Figure 9: effect of the supply frequency on the speed stiffness.

    Parameters
    ----------
    params : Params, optional
        Default: the ``paper`` preset.
    frequencies : sequence of float
        Supply frequencies [Hz] (the paper does not list its values).
    loads : sequence of float, optional
        Load torques [N·m] (default 0 ... 200 N·m in 10 N·m steps).
    side : {"output", "motor"}

    Returns
    -------
    xarray.Dataset
        Dims ``f_s`` [Hz], ``T_l`` [N·m], ``slip``: ``curve_n_e_rpm``/``curve_T_e_Nm``
        (Figure 9a), ``drop_ideal_rpm``/``drop_noload_rpm`` (9b), ``K_s_paper``/
        ``K_s_secant``/``K_s_local`` (9c), ``n_l_rpm``, ``n_e_rpm``, ``T_e_Nm``, ``reason``.

    Examples
    --------
    >>> from ifmdh_tf.paper import studies
    >>> ds = studies.frequency_study(frequencies=[20.0, 40.0], loads=[0.0, 100.0])
    >>> dict(ds.sizes)["f_s"], ds["K_s_secant"].attrs["units"]
    (2, 'N·m/rpm')
    """
    import xarray as xr

    from ..parameters import presets

    check_choice("side", side, SIDES)
    params = params or presets.paper()
    f = np.asarray(frequencies, float)
    T = np.asarray(np.arange(0.0, 201.0, 10.0) if loads is None else loads, float)
    F, TT = np.meshgrid(f, T, indexing="ij")
    res = stiffness_arrays(params, F.ravel(), TT.ravel(), sides=(side,))
    dims = ("f_s", "T_l")
    data = _stiffness_vars(res, side, dims, F.shape)
    op = res["op"]
    data["n_e_rpm"] = (dims, np.asarray(op["n_e_rpm"]).reshape(F.shape), {"units": "rpm"})
    data["T_e_Nm"] = (dims, np.asarray(op["T_e_Nm"]).reshape(F.shape), {"units": "N·m"})
    data["reason"] = (dims, res["reason"].astype(str).reshape(F.shape))
    slip, n_e, T_e = _curves(params, f)
    data["curve_n_e_rpm"] = (("f_s", "slip"), n_e, {"units": "rpm"})
    data["curve_T_e_Nm"] = (("f_s", "slip"), T_e, {"units": "N·m"})
    _, tmax = motor_curves.breakdown(params, f)
    data["breakdown_torque_Nm"] = (("f_s",), np.asarray(tmax, float), {"units": "N·m"})
    coords = {"f_s": ("f_s", f, {"units": "Hz"}), "T_l": ("T_l", T, {"units": "N·m"}),
              "slip": ("slip", slip, {"units": "1"})}  # fmt: skip
    return xr.Dataset(data, coords=coords, attrs=_attrs("figure9", [params.name], side=side))


def motor_study(motors=None, f_s: float = F_MOTOR_STUDY, loads=None, *, side="output"):
    """Section 6.3.2 / Figure 10: E-motor1 against E-motor2 at 27.74 Hz.

    Parameters
    ----------
    motors : dict, optional
        Label -> Params (default ``{"E-motor1": e_motor1(), "E-motor2": e_motor2()}``).
    f_s : float
        Supply frequency [Hz].
    loads : sequence of float, optional
        Load torques [N·m] (default 0 ... 200 N·m in 10 N·m steps).
    side : {"output", "motor"}

    Returns
    -------
    xarray.Dataset
        Dims ``motor``, ``T_l``, ``slip``; variables as :func:`frequency_study`.

    Examples
    --------
    >>> from ifmdh_tf.paper import studies
    >>> ds = studies.motor_study(loads=[0.0, 200.0])
    >>> [str(m) for m in ds["motor"].values]
    ['E-motor1', 'E-motor2']
    """
    import xarray as xr

    from ..parameters import presets

    check_choice("side", side, SIDES)
    motors = motors or {"E-motor1": presets.e_motor1(), "E-motor2": presets.e_motor2()}
    T = np.asarray(np.arange(0.0, 201.0, 10.0) if loads is None else loads, float)
    names = list(motors)
    parts = []
    for name in names:
        p = motors[name]
        res = stiffness_arrays(p, np.full(T.shape, float(f_s)), T, sides=(side,))
        data = _stiffness_vars(res, side, ("T_l",), T.shape)
        op = res["op"]
        data["n_e_rpm"] = (("T_l",), np.asarray(op["n_e_rpm"]), {"units": "rpm"})
        data["T_e_Nm"] = (("T_l",), np.asarray(op["T_e_Nm"]), {"units": "N·m"})
        data["reason"] = (("T_l",), res["reason"].astype(str))
        slip, n_e, T_e = _curves(p, [f_s])
        data["curve_n_e_rpm"] = (("slip",), n_e[0], {"units": "rpm"})
        data["curve_T_e_Nm"] = (("slip",), T_e[0], {"units": "N·m"})
        T_bd = float(motor_curves.breakdown(p, f_s)[1])
        data["breakdown_torque_Nm"] = ((), T_bd, {"units": "N·m"})
        data["R_r"] = ((), p.motor.R_r, {"units": "ohm"})
        coords = {"T_l": ("T_l", T, {"units": "N·m"}), "slip": ("slip", slip, {"units": "1"})}
        parts.append(xr.Dataset(data, coords=coords))
    ds = xr.concat(parts, dim="motor").assign_coords(motor=("motor", names))
    ds.attrs = _attrs("figure10", [motors[n].name for n in names], side=side, f_s_Hz=float(f_s))
    return ds


def _frequency_for_speed(params, T, target, side="output", *, tol=1e-10, maxiter=30):
    """Supply frequency [Hz] at which the steady speed of ``side`` equals ``target`` [rad/s]."""
    T = np.asarray(T, float).ravel()
    sym_factor = params.drive.i_d * params.pump.D_p / params.hydraulic_motor.D_m
    if side == "output":
        sym_factor /= params.reducer.ratio
    f = target / sym_factor * params.motor.pole_pairs / (2 * np.pi) * 1.1 + 0 * T
    for _ in range(maxiter):
        res = stiffness_arrays(params, f, T, sides=(side,), want_df=True)
        q = res[side]
        if np.any(res["reason"] != ""):
            k = int(np.flatnonzero(res["reason"] != "")[0])
            raise OperatingPointError(
                f"cannot set the speed to {target * RPM:.6g} rpm at T_l = {T[k]:g} N·m: "
                f"{res['reason'][k]}", T_l=float(T[k]))  # fmt: skip
        step = (q["speed"] - target) / q["dspeed_df"]
        f = f - step
        if np.all(np.abs(step) < tol * f):
            return f
    raise OperatingPointError(f"frequency search for {target * RPM:.6g} rpm did not converge")


def ratio_study(params=None, ratios=(1.0, 2.0, 4.0), efficiency: float = 0.96,
                loads=(25.0, 50.0, 75.0, 100.0), n_out_rpm: float = 400.0):  # fmt: skip
    """Section 6.3.3 / Figures 11-12: output reduction ratio, motor side and output side.

    For every ratio and load the supply frequency is solved so that the output
    (load) speed is ``n_out_rpm``; both sides are evaluated at that frequency.  A
    ratio of 1 means no reducer (efficiency 1).

    Parameters
    ----------
    params : Params, optional
        Default: the ``paper`` preset.
    ratios : sequence of float
        Reduction ratios r >= 1.
    efficiency : float
        Reducer efficiency for r > 1 (the paper's two-stage reducer: 0.96).
    loads : sequence of float
        Load torques [N·m].
    n_out_rpm : float
        Output speed [rpm] the frequency is set for.

    Returns
    -------
    xarray.Dataset
        Dims ``ratio``, ``T_l``, ``side`` (``motor``, ``output``): ``f_s_Hz`` (solved),
        ``K_s_*``, ``gain_*`` (K_s over its value at the first ratio), ``drop_*_rpm``,
        ``n_l_rpm``, ``efficiency``.

    Examples
    --------
    >>> from ifmdh_tf.paper import studies
    >>> ds = studies.ratio_study(loads=[50.0])
    >>> round(float(ds["n_l_rpm"].sel(side="output", ratio=2.0, T_l=50.0)), 6)
    400.0
    """
    import xarray as xr

    from ..parameters import presets

    params = params or presets.paper()
    R = np.asarray(ratios, float)
    T = np.asarray(loads, float)
    target = n_out_rpm / RPM
    parts = []
    for r in R:
        eta = 1.0 if r == 1.0 else float(efficiency)
        p = params.replace({"reducer.ratio": float(r), "reducer.efficiency": eta})
        f = _frequency_for_speed(p, T, target, "output")
        sides = []
        for s in SIDES:
            res = stiffness_arrays(p, f, T, sides=(s,))
            d = _stiffness_vars(res, s, ("T_l",), T.shape)
            sides.append(xr.Dataset(d, coords={"T_l": ("T_l", T, {"units": "N·m"})}))
        ds_r = xr.concat(sides, dim="side").assign_coords(side=("side", list(SIDES)))
        ds_r["f_s_Hz"] = (
            ("T_l",),
            f,
            {"units": "Hz", "long_name": "supply frequency for the output speed"},
        )
        ds_r["efficiency"] = ((), eta)
        parts.append(ds_r)
    ds = xr.concat(parts, dim="ratio").assign_coords(ratio=("ratio", R, {"units": "1"}))
    for d in STATIC_DEFINITIONS:
        k = ds[f"K_s_{d}"]
        ds[f"gain_{d}"] = (k / k.isel(ratio=0)).assign_attrs(
            units="1", long_name=f"K_s_{d} relative to ratio {R[0]:g}")  # fmt: skip
    ds.attrs = _attrs("figures11_12", [params.name], n_out_rpm=float(n_out_rpm),
                      efficiency=float(efficiency))  # fmt: skip
    return ds


def _style_axes(ax, xlabel, ylabel):
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)


def plot_figure9(ds, definition: str = "secant", *, ax=None):
    """Figure 9 from :func:`frequency_study`: (a) torque-speed curves, (b) speed drop, (c) K_s.

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`frequency_study` result.
    definition : {"secant", "local", "paper"}
        The stiffness shown in panel (c).

    Returns
    -------
    matplotlib.figure.Figure
        Three axes, one curve per supply frequency in each.

    Examples
    --------
    >>> from ifmdh_tf.paper import studies
    >>> ds = studies.frequency_study(frequencies=[20.0, 40.0], loads=[0.0, 100.0])
    >>> fig = studies.plot_figure9(ds, "local")
    >>> len(fig.axes), fig.axes[2].get_ylabel()
    (3, 'K_s (local) [N·m/rpm]')
    >>> [t.get_text() for t in fig.axes[2].get_legend().get_texts()]
    ['20 Hz', '40 Hz']
    """
    from ..support.plotting import new_figure

    check_choice("definition", definition, STATIC_DEFINITIONS)
    fig, axes = new_figure(1, 3, figsize=(12, 3.6), ax=ax)
    a, b, c = axes[0]
    for f in ds["f_s"].values:
        sel = ds.sel(f_s=f)
        lab = f"{f:g} Hz"
        a.plot(sel["curve_T_e_Nm"], sel["curve_n_e_rpm"], label=lab)
        b.plot(ds["T_l"], sel["drop_ideal_rpm"], "o-", ms=3, label=lab)
        c.plot(ds["T_l"], sel[f"K_s_{definition}"], "o-", ms=3, label=lab)
    _style_axes(a, "e-motor torque [N·m]", "e-motor speed [rpm]")
    _style_axes(b, "load torque [N·m]", "speed drop against ideal [rpm]")
    _style_axes(c, "load torque [N·m]", f"K_s ({definition}) [N·m/rpm]")
    a.set_xlim(left=0)
    for ax, t in zip((a, b, c), ("(a)", "(b)", "(c)"), strict=True):
        ax.set_title(t, loc="left")
    c.legend(fontsize="small")
    fig.suptitle("Figure 9: effect of the supply frequency on the speed stiffness")
    return fig


def plot_figure10(ds, definition: str = "secant", *, ax=None):
    """Figure 10 from :func:`motor_study`: (a) motor curves, (b) speed drop, (c) K_s.

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`motor_study` result.
    definition : {"secant", "local", "paper"}
        The stiffness shown in panel (c).

    Returns
    -------
    matplotlib.figure.Figure
        Three axes, one curve per motor in each.

    Examples
    --------
    >>> from ifmdh_tf.paper import studies
    >>> fig = studies.plot_figure10(studies.motor_study(loads=[0.0, 200.0]))
    >>> len(fig.axes), fig.get_suptitle()
    (3, 'Figure 10: E-motor1 against E-motor2 at 27.74 Hz')
    >>> [t.get_text() for t in fig.axes[2].get_legend().get_texts()]
    ['E-motor1', 'E-motor2']
    """
    from ..support.plotting import new_figure

    check_choice("definition", definition, STATIC_DEFINITIONS)
    fig, axes = new_figure(1, 3, figsize=(12, 3.6), ax=ax)
    a, b, c = axes[0]
    for m in ds["motor"].values:
        sel = ds.sel(motor=m)
        a.plot(sel["curve_T_e_Nm"], sel["curve_n_e_rpm"], label=str(m))
        b.plot(ds["T_l"], sel["drop_ideal_rpm"], "o-", ms=3, label=str(m))
        c.plot(ds["T_l"], sel[f"K_s_{definition}"], "o-", ms=3, label=str(m))
    _style_axes(a, "e-motor torque [N·m]", "e-motor speed [rpm]")
    _style_axes(b, "load torque [N·m]", "speed drop against ideal [rpm]")
    _style_axes(c, "load torque [N·m]", f"K_s ({definition}) [N·m/rpm]")
    a.set_xlim(left=0)
    for ax, t in zip((a, b, c), ("(a)", "(b)", "(c)"), strict=True):
        ax.set_title(t, loc="left")
    c.legend(fontsize="small")
    fig.suptitle(f"Figure 10: E-motor1 against E-motor2 at {ds.attrs.get('f_s_Hz', '')} Hz")
    return fig


def plot_figures11_12(ds, definition: str = "secant", *, ax=None):
    """Figures 11 (motor side) and 12 (output side) from :func:`ratio_study`.

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`ratio_study` result.
    definition : {"secant", "local", "paper"}
        The stiffness shown in the (b) panels.

    Returns
    -------
    matplotlib.figure.Figure
        2 x 2 axes: row 1 motor side (Figure 11), row 2 output side (Figure 12); (a) speed
        drop, (b) K_s; one curve per ratio.

    Examples
    --------
    >>> from ifmdh_tf.paper import studies
    >>> ds = studies.ratio_study(ratios=(1.0, 2.0), loads=[50.0])
    >>> fig = studies.plot_figures11_12(ds)
    >>> [ax.get_title(loc="left") for ax in fig.axes]
    ['Figure 11(a)', 'Figure 11(b)', 'Figure 12(a)', 'Figure 12(b)']
    >>> [t.get_text() for t in fig.axes[3].get_legend().get_texts()]
    ['r = 1', 'r = 2']
    """
    from ..support.plotting import new_figure

    check_choice("definition", definition, STATIC_DEFINITIONS)
    fig, axes = new_figure(2, 2, figsize=(10, 6.5), ax=ax)
    for row, side, fig_no in ((0, "motor", 11), (1, "output", 12)):
        a, b = axes[row]
        for r in ds["ratio"].values:
            sel = ds.sel(side=side, ratio=r)
            lab = f"r = {r:g}"
            a.plot(ds["T_l"], sel["drop_noload_rpm"], "o-", label=lab)
            b.plot(ds["T_l"], sel[f"K_s_{definition}"], "o-", label=lab)
        _style_axes(a, "load torque [N·m]", f"{side}-side speed drop [rpm]")
        _style_axes(b, "load torque [N·m]", f"K_s ({definition}, {side}) [N·m/rpm]")
        a.set_title(f"Figure {fig_no}(a)", loc="left")
        b.set_title(f"Figure {fig_no}(b)", loc="left")
        b.legend(fontsize="small")
    fig.suptitle(f"Figures 11-12: reduction ratio at {ds.attrs.get('n_out_rpm', 400):g} rpm output")
    return fig


def plot_study(ds, definition: str = "secant", *, ax=None):
    """The figure of any of the three studies (dispatch on ``ds.attrs['study']``).

    Parameters
    ----------
    ds : xarray.Dataset
        A :func:`frequency_study`, :func:`motor_study` or :func:`ratio_study` result.
    definition : {"secant", "local", "paper"}

    Returns
    -------
    matplotlib.figure.Figure
        :func:`plot_figure9`, :func:`plot_figure10` or :func:`plot_figures11_12`.

    Raises
    ------
    ParameterError
        When ``ds`` is not one of the three studies.

    Examples
    --------
    >>> from ifmdh_tf.paper import studies
    >>> ds = studies.motor_study(loads=[0.0, 200.0])
    >>> ds.attrs["study"], len(studies.plot_study(ds, "paper").axes)
    ('figure10', 3)
    >>> import xarray as xr
    >>> studies.plot_study(xr.Dataset())
    Traceback (most recent call last):
    ...
    ifmdh_tf.errors.ParameterError: not a stiffness study dataset (study = None)
    """
    fn = {"figure9": plot_figure9, "figure10": plot_figure10,
          "figures11_12": plot_figures11_12}.get(ds.attrs.get("study"))  # fmt: skip
    if fn is None:
        raise ParameterError(f"not a stiffness study dataset (study = {ds.attrs.get('study')!r})")
    return fn(ds, definition, ax=ax)
