"""Identification of the pump and motor flow losses from bench data (paper Section 4).

The paper measures the flow of the pump (and of the hydraulic motor) at steady points
over speed and pressure, fits the speed- and pressure-related loss coefficients of
Eq. (6) (Eq. (7)) by least squares - Figures 3a/4a show the fitted plane against the
data - and keeps what the plane does not explain as the flow correction ``C_p(ω, P)``
(``C_m``), Figures 3b/4b.  This module does exactly that:

* The flow model is the generated model output (``Q_p`` or ``Q_m`` of
  :mod:`ifmdh_tf.physics.model`) with the displacement and the compression loss ``G1`` of the given
  parameter set; it is linear in the two coefficients, so the regressors are its exact
  sensitivities ``∂Q/∂C`` (for the pump ``−ω_p`` and ``−P``; for the motor ``ω_m`` and
  ``P``) and ordinary least squares gives the estimate, its standard errors
  (``σ̂²(XᵀX)⁻¹`` with ``σ̂² = RSS/(n − 2)``) and Student-t confidence intervals.
* Results come in this toolbox's loss form (SI, positive = flow lost, :ref:`model-equations`) and in
  the paper's signed, per-revolution Table-1 form (:ref:`model-table1`):
  ``C_wp = −C_wp(T1)/(2π)``, ``C_pp = −C_pp(T1)``, ``C_wm = C_wm(T1)/(2π)``,
  ``C_pm = C_pm(T1)``.
* The residual flow is put onto a (speed, pressure) grid as a
  :class:`~ifmdh_tf.parameters.params.CorrectionMap` - node values fitted by least squares to the
  residuals through the map's own bilinear interpolation, with a weak second-difference
  penalty that only matters for nodes without data - and written with the coefficients
  into a parameter file.

Bench files (:ref:`bench-files`) hold steady points, no time axis: ``n_p_rpm`` or ``n_m_rpm``,
``p_MPa``, ``q_p_Lmin`` or ``q_m_Lmin``.

Examples
--------
>>> import ifmdh_tf
>>> from ifmdh_tf import synthetic
>>> from ifmdh_tf.fit import identify
>>> bench = synthetic.bench_points(ifmdh_tf.presets.paper(), "motor", seed=0)
>>> res = identify.identify(bench, "motor")
>>> lo, hi = res.conf_interval(0.95)["C_pm"]  # the preset's C_pm lies inside its 95 % interval
>>> res.n, bool(lo < 8.214e-13 < hi), round(res.table1["C_wm"] / 3.121e-6, 1)
(36, True, 1.0)
>>> identify.to_table1("pump", {"C_wp": -4.236e-7 / (2 * 3.141592653589793), "C_pp": 3.392e-12})
{'C_wp': 4.236e-07, 'C_pp': -3.392e-12}
"""

from __future__ import annotations

import json
import math
import sys
from typing import Any

import numpy as np
import pandas as pd

from ..errors import DataError, ParameterError, deprecated_alias
from ..numeric import codegen
from ..physics import model
from ..simulation import data
from .correction_map import correction_map

__all__ = [
    "identify",
    "IdentificationResult",
    "to_table1",
    "from_table1",
    "TABLE1_PAPER",
    "COMPONENTS",
    "correction_map",
    "cli_identify",
]

#: What the bench measures and what is identified, per component.
COMPONENTS = {
    "pump": {
        "speed": "n_p_rpm",
        "flow": "q_p_Lmin",
        "section": "pump",
        "names": ("C_wp", "C_pp"),
        "output": "Q_p",
        "state": 1,  # omega_p
        "map_sign": -1.0,  # Q_p = ... - C_p
        "equation": "Eq. (6)",
    },
    "motor": {
        "speed": "n_m_rpm",
        "flow": "q_m_Lmin",
        "section": "hydraulic_motor",
        "names": ("C_wm", "C_pm"),
        "output": "Q_m",
        "state": 3,  # omega_m
        "map_sign": 1.0,  # Q_m = ... + C_m
        "equation": "Eq. (7)",
    },
}
#: The paper's Table 1 (signed, per revolution; pressure coefficients read as m³/(s·Pa)).
TABLE1_PAPER = {
    "pump": {"C_wp": 4.236e-7, "C_pp": -3.392e-12},
    "motor": {"C_wm": 3.121e-6, "C_pm": 8.214e-13},
}
_TWO_PI = 2 * math.pi
# table-1 value = factor * loss-form value
_T1_FACTOR = {
    "C_wp": -_TWO_PI,
    "C_pp": -1.0,
    "C_wm": _TWO_PI,
    "C_pm": 1.0,
}


def _component(component: str) -> dict:
    if component not in COMPONENTS:
        raise ParameterError(f"component must be 'pump' or 'motor', got {component!r}")
    return COMPONENTS[component]


def to_table1(component: str, coefficients: dict) -> dict:
    """Loss-form coefficients (SI) -> the paper's signed, per-revolution Table-1 form.

    Examples
    --------
    >>> to_table1("motor", {"C_wm": 1.0, "C_pm": 2e-13})["C_pm"]
    2e-13
    """
    names = _component(component)["names"]
    return {n: float(_T1_FACTOR[n] * float(coefficients[n])) for n in names}


def from_table1(component: str, table1: dict) -> dict:
    """The paper's Table-1 form -> loss-form coefficients (SI); inverse of :func:`to_table1`.

    Examples
    --------
    >>> import math
    >>> c = from_table1("pump", TABLE1_PAPER["pump"])
    >>> math.isclose(c["C_wp"], -4.236e-7 / (2 * math.pi)), c["C_pp"]
    (True, 3.392e-12)
    """
    names = _component(component)["names"]
    return {n: float(float(table1[n]) / _T1_FACTOR[n]) for n in names}


def _flow_model(params, component: str):
    """Vectorised (Q0, X): flow at zero loss coefficients and its exact sensitivities."""
    from .jacobian import sensitivity_code, stack_lambdified

    spec = _component(component)
    sec = spec["section"]
    keys = tuple(f"{sec}.{n}" for n in spec["names"])
    base = params.without_effects().replace({keys[0]: 0.0, keys[1]: 0.0, f"{sec}.correction": None})
    bound = codegen.bind(base)
    i_out = model.OUTPUT_NAMES.index(spec["output"])
    _code, extra, _fth, hth_g, *_ = sensitivity_code(bound.code.effects, bound.code.maps, keys)
    hth = bound.bind_function(hth_g, vectorised=True)
    pe = list(bound.p) + [0.0] * len(extra)

    def evaluate(w, P):
        n = w.size
        x = np.zeros((7, n))
        x[spec["state"]] = w
        x[6] = P
        u = np.vstack([np.full(n, 25.0), np.zeros(n)])
        Q0 = bound.outputs(np.zeros(n), x, u)[i_out]
        X = stack_lambdified(hth(np.zeros(n), list(x), list(u), pe), (9, 2, n))[i_out].T  # (n, 2)
        return Q0, X

    return base, keys, evaluate


class IdentificationResult:
    """Result of :func:`identify`.

    Attributes
    ----------
    component : str
    values, stderr : dict
        Fitted loss-form coefficients and their standard errors (SI), ``name -> value``
        (the ``coefficients`` of the ``identify --json`` object).  Intervals at any level:
        :meth:`conf_interval`.
    table1, table1_stderr : dict
        The same in the paper's Table-1 form.
    correlation : float
        Correlation of the two estimates.
    rmse_Lmin : float
        Root-mean-square residual of the fitted plane [L/min].
    n : int
        Number of bench points.
    correction : CorrectionMap
        Residual map C_p(ω, P) or C_m(ω, P) (positive = flow lost).
    params : Params
        ``params`` with the fitted coefficients and the correction map.
    residuals : ndarray
        Measured minus fitted flow at the points [L/min].

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf import synthetic
    >>> from ifmdh_tf.fit import identify
    >>> p = ifmdh_tf.presets.paper()
    >>> res = identify.identify(synthetic.bench_points(p, "pump", seed=0), "pump")
    >>> list(res.to_dict())                            # the ``identify --json`` object
    ['component', 'coefficients', 'stderr', 'table1', 'rmse_Lmin', 'n']
    >>> df = res.to_dataframe()
    >>> df.index.tolist(), df.columns.tolist()[:4]
    (['C_wp', 'C_pp'], ['value', 'stderr', 'ci95_low', 'ci95_high'])
    >>> lo, hi = res.conf_interval(0.95)["C_pp"]      # the preset's value is inside
    >>> bool(lo < p.pump.C_pp < hi), round(res.rmse_Lmin, 2)   # ~ the 0.15 L/min bench noise
    (True, 0.14)
    >>> res.params.pump.C_pp == res.values["C_pp"]
    True
    """

    component: str
    values: dict
    stderr: dict
    table1: dict
    table1_stderr: dict
    correlation: float
    level: float
    rmse_Lmin: float
    n: int
    correction: Any
    params: Any
    residuals: Any

    #: deprecated name of ``values`` (the JSON field stays ``coefficients``)
    coefficients = deprecated_alias("values")

    def __init__(self, **kw):
        self.__dict__.update(kw)

    @property
    def conf_int(self) -> dict:
        """Deprecated: the intervals at the ``level`` given to :func:`identify` (0.95 by
        default); use :meth:`conf_interval` with the level wanted."""
        import warnings

        warnings.warn("IdentificationResult.conf_int is deprecated: use conf_interval(level)",
                      DeprecationWarning, stacklevel=2)  # fmt: skip
        return self.conf_interval(self.level)

    def conf_interval(self, level: float = 0.95) -> dict:
        """Confidence intervals ``name -> (low, high)`` at ``level`` (Student t, n − 2 dof).

        The same name and form as :meth:`ifmdh_tf.fit.FitResult.conf_interval`.

        Examples
        --------
        >>> import ifmdh_tf
        >>> from ifmdh_tf import synthetic
        >>> from ifmdh_tf.fit import identify
        >>> bench = synthetic.bench_points(ifmdh_tf.presets.paper(), "pump", seed=1)
        >>> res = identify.identify(bench, "pump")
        >>> lo, hi = res.conf_interval(0.99)["C_pp"]
        >>> lo95, hi95 = res.conf_interval(0.95)["C_pp"]
        >>> bool(lo < lo95 < hi95 < hi)
        True
        """
        from scipy import stats

        if not 0 < level < 1:
            raise ParameterError(f"confidence level must be in (0, 1), got {level!r}")
        tq = float(stats.t.ppf(0.5 + level / 2, self.n - 2))
        return {k: (v - tq * self.stderr[k], v + tq * self.stderr[k])
                for k, v in self.values.items()}  # fmt: skip

    def to_dict(self) -> dict:
        """The ``identify --json`` object (:ref:`json-identify`)."""
        return {
            "component": self.component,
            "coefficients": {k: float(v) for k, v in self.values.items()},
            "stderr": {k: float(v) for k, v in self.stderr.items()},
            "table1": {k: float(v) for k, v in self.table1.items()},
            "rmse_Lmin": float(self.rmse_Lmin),
            "n": int(self.n),
        }

    def to_dataframe(self) -> pd.DataFrame:
        """One row per coefficient: loss form, stderr, 95 % interval, Table-1 form."""
        names = list(self.values)
        ci = self.conf_interval(0.95)
        return pd.DataFrame(
            {
                "value": [self.values[k] for k in names],
                "stderr": [self.stderr[k] for k in names],
                "ci95_low": [ci[k][0] for k in names],
                "ci95_high": [ci[k][1] for k in names],
                "table1": [self.table1[k] for k in names],
                "table1_stderr": [self.table1_stderr[k] for k in names],
            },
            index=pd.Index(names, name="coefficient"),
        )

    def save_params(self, path) -> object:
        """Write ``params`` (coefficients and correction map) as a TOML file."""
        from ..parameters.files import save_params

        return save_params(self.params, path)

    def plot(self, *, ax=None):
        """Figures 3-4 of the paper: (a) fitted plane and data, (b) flow correction.

        Parameters
        ----------
        ax : sequence of two 3-D Axes, optional
            Draw into these (``projection="3d"``); else a new pyplot figure.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from ..support.plotting import new_figure

        spec = COMPONENTS[self.component]
        fig, axes = new_figure(1, 2, ax=ax, figsize=(11, 4.6), subplot_kw={"projection": "3d"})
        ax1, ax2 = axes[0]
        n_rpm = self.speed * 30 / math.pi
        p_mpa = self.pressure * 1e-6
        gn = np.linspace(n_rpm.min(), n_rpm.max(), 25)
        gp = np.linspace(p_mpa.min(), p_mpa.max(), 25)
        Gn, Gp = np.meshgrid(gn, gp, indexing="ij")
        plane = self._plane(Gn.ravel() * math.pi / 30, Gp.ravel() * 1e6).reshape(Gn.shape) * 6e4
        ax1.plot_surface(Gn, Gp, plane, alpha=0.35, color="tab:blue", linewidth=0)
        ax1.scatter(n_rpm, p_mpa, self.flow * 6e4, color="k", s=8, label="bench data")
        ax1.set_xlabel("speed [rpm]")
        ax1.set_ylabel("pressure [MPa]")
        ax1.set_zlabel("flow [L/min]")
        ax1.set_title(f"(a) fitted plane, {self.component} {spec['equation']}")
        ax1.legend(loc="upper left", fontsize="small")
        corr = self.correction(Gn.ravel() * math.pi / 30, Gp.ravel() * 1e6).reshape(Gn.shape)
        ax2.plot_surface(Gn, Gp, corr * 6e4, alpha=0.35, cmap="coolwarm", linewidth=0)
        ax2.scatter(n_rpm, p_mpa, self.map_values * 6e4, color="k", s=8)
        ax2.set_xlabel("speed [rpm]")
        ax2.set_ylabel("pressure [MPa]")
        sym = "C_p" if self.component == "pump" else "C_m"
        ax2.set_zlabel(f"{sym} [L/min]")
        ax2.set_title(f"(b) flow correction {sym}(ω, P) (positive = lost)")
        return fig

    def __repr__(self):
        c = ", ".join(f"{k}={v:.4g}±{self.stderr[k]:.2g}" for k, v in self.values.items())
        t = ", ".join(f"{k}={v:.4g}" for k, v in self.table1.items())
        return (f"<IdentificationResult {self.component}: {c} (loss form, SI); Table 1: {t}; "
                f"rmse={self.rmse_Lmin:.3g} L/min, n={self.n}>")  # fmt: skip


def identify(bench: pd.DataFrame, component: str, params="paper", *, grid=None,
             level: float | None = None) -> IdentificationResult:  # fmt: skip
    """Least-squares identification of a component's flow-loss coefficients (Section 4).

    Parameters
    ----------
    bench : DataFrame
        Steady bench points: ``n_p_rpm``/``n_m_rpm``, ``p_MPa``, ``q_p_Lmin``/``q_m_Lmin``.
    component : {"pump", "motor"}
    params : Params or str
        Supplies the nominal displacement and the compression loss G1 (a preset name or a
        parameter file; default ``paper``).  Its effects and the component's correction
        map are ignored (the map is what is being identified).
    grid : (speeds_rpm, pressures_MPa), optional
        Grid lines of the correction map; default the set-point levels of the data.
    level : float, optional
        Deprecated (DeprecationWarning): the level of the deprecated
        ``IdentificationResult.conf_int``.  Ask
        :meth:`IdentificationResult.conf_interval` for intervals at any level.

    Returns
    -------
    IdentificationResult

    Raises
    ------
    DataError
        For a missing column, too few points, or points that do not vary speed and
        pressure independently (the coefficients would not be identifiable).

    Examples
    --------
    Noise-free bench points of the ``paper`` preset give back its Table 1 exactly:

    >>> import ifmdh_tf
    >>> from ifmdh_tf import synthetic
    >>> from ifmdh_tf.fit import identify
    >>> bench = synthetic.bench_points(ifmdh_tf.presets.paper(), "pump", noise=None)
    >>> res = identify.identify(bench, "pump")
    >>> {k: float(f"{v:.4g}") for k, v in res.table1.items()}
    {'C_wp': 4.236e-07, 'C_pp': -3.392e-12}
    >>> res.n, res.rmse_Lmin < 1e-9
    (36, True)
    """
    from ..parameters.files import load_params
    from ..parameters.params import Params

    spec = _component(component)
    if not isinstance(params, Params):
        params = load_params(params)
    if level is not None:
        import warnings

        warnings.warn("identify(level=) is deprecated: ask the result's conf_interval(level)",
                      DeprecationWarning, stacklevel=2)  # fmt: skip
    level = 0.95 if level is None else level
    if not 0 < level < 1:
        raise ParameterError(f"confidence level must be in (0, 1), got {level!r}")
    w, P, q = _bench_arrays(bench, component, spec)
    n = w.size
    base, keys, evaluate = _flow_model(params, component)
    Q0, X = evaluate(w, P)
    y = q - Q0
    theta, e, cov, se = _least_squares(X, y, w, P)
    names = spec["names"]
    coef = {nm: float(theta[i]) for i, nm in enumerate(names)}
    stderr = {nm: float(se[i]) for i, nm in enumerate(names)}
    # residual map: positive = flow lost
    map_vals = spec["map_sign"] * e
    cmap = _residual_map(w, P, map_vals, grid)
    sec = spec["section"]
    try:
        fitted = params.replace({f"{sec}.{names[0]}": coef[names[0]],
                                 f"{sec}.{names[1]}": coef[names[1]],
                                 f"{sec}.correction": cmap})  # fmt: skip
    except ParameterError as exc:
        raise ParameterError(
            f"identified coefficients are not a valid parameter set: {exc}"
        ) from None

    def plane(ww, pp):
        q0, xx = evaluate(np.asarray(ww, float), np.asarray(pp, float))
        return q0 + xx @ theta

    t1 = to_table1(component, coef)
    t1_se = {nm: abs(_T1_FACTOR[nm]) * stderr[nm] for nm in names}
    return IdentificationResult(
        component=component,
        values=coef,
        stderr=stderr,
        table1=t1,
        table1_stderr=t1_se,
        correlation=float(cov[0, 1] / (se[0] * se[1])),
        rmse_Lmin=float(math.sqrt(float(e @ e) / n) * 6e4),
        n=int(n),
        correction=cmap,
        params=fitted,
        residuals=e * 6e4,
        map_values=map_vals,
        speed=w,
        pressure=P,
        flow=q,
        level=level,
        _plane=plane,
    )


def _bench_arrays(bench, component, spec):
    """Speed [rad/s], pressure [Pa] and flow [m³/s] of the bench points, checked."""
    df = data.validate(bench, need_time=False, where="bench data")
    for col in (spec["speed"], "p_MPa", spec["flow"]):
        if col not in df:
            raise DataError(
                f"bench data: missing column '{col}' (a {component} bench file needs "
                f"{spec['speed']}, p_MPa, {spec['flow']})"
            )
    w = df[spec["speed"]].to_numpy(float) * math.pi / 30
    P = df["p_MPa"].to_numpy(float) * 1e6
    q = df[spec["flow"]].to_numpy(float) / 6e4
    if w.size < 4:
        raise DataError(f"bench data: {w.size} points; at least 4 are needed to fit 2 "
                        "coefficients with an error estimate")  # fmt: skip
    return w, P, q


def _least_squares(X, y, w, P):
    """θ of y = X·θ, the residuals, cov(θ) and the standard errors; DataError when speed and
    pressure do not vary independently."""
    Xn = X / np.linalg.norm(X, axis=0)
    sv = np.linalg.svd(Xn, compute_uv=False)
    if sv[-1] < 1e-6 * sv[0] or np.ptp(w) == 0 or np.ptp(P) == 0:
        raise DataError(
            "bench data: speed and pressure do not vary independently, so the speed- and "
            "pressure-related losses cannot be separated (measure several pressures at "
            "several speeds)"
        )
    theta, *_ = np.linalg.lstsq(X, y, rcond=None)
    e = y - X @ theta
    dof = y.size - 2
    s2 = float(e @ e) / dof
    cov = s2 * np.linalg.inv(X.T @ X)
    se = np.sqrt(np.diag(cov))
    return theta, e, cov, se


def _residual_map(w, P, map_vals, grid):
    """The correction map of the residuals, on ``grid`` (rpm, MPa) or the data's levels."""
    if grid is None:
        return correction_map(w, P, map_vals)
    try:
        gs, gp = grid
        gs = np.asarray(gs, float) * math.pi / 30
        gp = np.asarray(gp, float) * 1e6
    except (TypeError, ValueError):
        raise ParameterError("grid must be (speeds_rpm, pressures_MPa)") from None
    return correction_map(w, P, map_vals, speeds=gs, pressures=gp)


def cli_identify(args) -> int:
    """``ifmdh identify BENCH.csv --component pump|motor [--json] [--save-params F]``.

    Prints the coefficients (a table, or the :ref:`json-identify` object with ``--json``) and
    optionally writes the fitted parameter file and the Figure 3/4 plot.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed ``ifmdh identify`` arguments (:func:`ifmdh_tf.cli.build_parser`).

    Returns
    -------
    int
        Exit code 0 (user errors raise :class:`~ifmdh_tf.errors.IfmdhError`, which
        :func:`ifmdh_tf.cli.main` turns into exit code 2).

    Examples
    --------
    >>> import contextlib, io, json, pathlib, tempfile
    >>> import ifmdh_tf
    >>> from ifmdh_tf import cli, synthetic
    >>> from ifmdh_tf.simulation import data
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> bench = synthetic.bench_points(ifmdh_tf.presets.paper(), "motor", seed=0)
    >>> _ = data.write_csv(bench, d / "bench.csv")
    >>> out = io.StringIO()
    >>> with contextlib.redirect_stdout(out):
    ...     rc = cli.main(["identify", str(d / "bench.csv"), "--component", "motor",
    ...                    "--json", "--save-params", str(d / "fitted.toml")])
    >>> res = json.loads(out.getvalue())
    >>> rc, res["component"], res["n"], round(res["table1"]["C_wm"] / 3.121e-6, 1)
    (0, 'motor', 36, 1.0)
    >>> fitted = ifmdh_tf.load_params(d / "fitted.toml")
    >>> fitted.hydraulic_motor.C_pm == res["coefficients"]["C_pm"]
    True
    """
    from ..parameters.files import load_params

    params = load_params(args.params)
    bench = data.read_csv(args.bench, need_time=False)
    res = identify(bench, args.component, params)
    if args.json:
        print(json.dumps(res.to_dict()))
    else:
        spec = COMPONENTS[res.component]
        print(f"# {res.component} flow-loss identification ({spec['equation']}), "
              f"params '{params.name}', n = {res.n}, rmse = {res.rmse_Lmin:.4g} L/min")  # fmt: skip
        print(f"{'coef':6s} {'loss form (SI)':>16s} {'stderr':>11s} {'95% CI':>27s} "
              f"{'Table 1':>13s}")  # fmt: skip
        ci = res.conf_interval(0.95)
        for k in res.values:
            lo, hi = ci[k]
            print(f"{k:6s} {res.values[k]:16.6e} {res.stderr[k]:11.3e} "
                  f"[{lo:12.5e}, {hi:12.5e}] {res.table1[k]:13.5e}")  # fmt: skip
    save = getattr(args, "save_params", None)
    if save:
        res.save_params(save)
        print(f"wrote {save} (coefficients and correction map)", file=sys.stderr)
    plot = getattr(args, "plot", None)
    if plot:
        from ..support.fileio import save_figure

        save_figure(res.plot(), plot, dpi=120)
        print(f"wrote {plot}", file=sys.stderr)
    return 0
