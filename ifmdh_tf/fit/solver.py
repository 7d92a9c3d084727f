"""The output-error fit itself: :func:`fit` (trust-region reflective least squares)."""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np
import pandas as pd

from ..errors import DataError, IfmdhWarning, OperatingPointError, ParameterError, SimulationError
from ..numeric import jit as _jit
from ..simulation import data
from .jacobian import sensitivities
from .problem import (
    channels_of,
    check_key,
    current_value,
    effect_of,
    key_rule,
    noise_level,
    nrmse,
    parameter_bounds,
    parameter_scale,
    simulate_channels,
    with_values,
)
from .result import FitResult, parameter_covariance
from .trf import AVAILABLE, fold_rows, trf

CHUNK_ROWS = 1 << 15  # rows of the Jacobian folded into its triangular factor at a time
# False: scipy.optimize.least_squares on the whole Jacobian (the reference for fit.trf)
FOLD_JACOBIAN = True


@_jit.scoped
def fit(data_df: pd.DataFrame, params, keys, *, initial: dict | None = None,
        bounds: dict | None = None, channels=None, noise: dict | None = None,
        jac: str = "sensitivity", rtol: float | None = None, jac_rtol: float | None = None,
        diff_step: float | None = None, max_nfev: int = 40, x0=None, xtol: float = 1e-6,
        ftol: float = 1e-8, warn: bool = True, whiten: dict | None = None,
        jit: bool | None = None) -> FitResult:  # fmt: skip
    """Fit model parameters to a time-series record by simulation (output error).

    Parameters
    ----------
    data_df : DataFrame
        Record in the data-file format (``time_s``, ``f_s_Hz``, ``T_l_Nm`` and output
        channels).
    params : Params
        Starting model; parameters not in ``keys`` stay as they are.
    keys : sequence of str
        Dotted keys to fit, e.g. ``["hydraulic_motor.C_pm", "effects.rotor_heating.gain"]``.
        An effect key of an inactive effect activates the effect.
    initial : dict, optional
        Starting values (default: the values in ``params``; an inactive effect starts at its
        neutral value for the main parameter and the catalogue's typical value otherwise).
    bounds : dict, optional
        ``key -> (low, high)``; default the parameter's physical rule (e.g. ``T_c >= 0``).
    channels : sequence of str, optional
        Output channels to fit (default every output channel in the record).
    noise : dict, optional
        σ per channel (file units) for the weights; default estimated from the data.
    jac : {"sensitivity", "fd"}
        Forward sensitivities of the symbolic model (default) or forward differences.
    rtol : float, optional
        Solver tolerance of the simulations that give the residual (default 1e-7; 1e-9 with
        finite differences, whose step must stay far above the integration error).
    jac_rtol : float, optional
        Tolerance of the sensitivity integration (default 1e-6: sensitivities to ~1e-4
        relative, ample for the Gauss-Newton step and the covariance).
    diff_step : float, optional
        Finite-difference step relative to each parameter's scale (default 1e-3; must be at
        least 1e4·rtol so the step is resolved by the solver).
    max_nfev : int
        Maximum number of residual evaluations.
    x0 : array_like, optional
        Initial state; default the steady state of the first sample for every trial θ.
    xtol, ftol : float
        Termination tolerances of :func:`scipy.optimize.least_squares` on the relative step
        (in units of each parameter's scale) and on the relative change of the cost.
    warn : bool
        Issue :class:`~ifmdh_tf.errors.IfmdhWarning` for identifiability problems.
    whiten : dict, optional
        ``channel -> callable``: a linear whitening filter of coloured noise applied to the
        σ-weighted residual and Jacobian of that channel (along axis 0), e.g. the
        :meth:`~ifmdh_tf.diagnosis.noise.ChannelNoise.whiten` of a fitted noise model; the
        chi-square is then that of the whitened residual.
    jit : bool, optional
        Run every simulation and sensitivity integration of the fit on the compiled solve
        path (:mod:`ifmdh_tf.numeric.solver`); default the ``IFMDH_TF_JIT`` variable.

    Returns
    -------
    FitResult

    Raises
    ------
    ParameterError
        For an unknown key, an integer key, bad bounds or initial values.
    DataError
        For a malformed record or a missing channel.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf import fit, synthetic
    >>> from ifmdh_tf.paper import cases
    >>> truth = ifmdh_tf.presets.paper().with_effect("coulomb_friction_pump", T_c=4.0)
    >>> inputs = cases.case1_inputs(duration=4.0, sample_rate=100.0)
    >>> rec = synthetic.record(truth, inputs, seed=2)
    >>> res = fit.fit(rec, ifmdh_tf.presets.paper(), ["effects.coulomb_friction_pump.T_c"])
    >>> abs(res.values["effects.coulomb_friction_pump.T_c"] - 4.0) < 0.2
    True
    """
    from scipy.optimize import least_squares

    from ..parameters.params import Params

    if not isinstance(params, Params):
        raise ParameterError(f"params must be a Params set, got {type(params).__name__}")
    df = data.validate(data_df, need_time=True, need_inputs=True, where="record")
    channels = channels_of(df, channels)
    keys, rtol, jac_rtol, diff_step = _check_options(keys, jac, rtol, jac_rtol, diff_step,
                                                      max_nfev)  # fmt: skip
    base, start = _start(params, keys, initial)
    scales, lo, hi, th0 = _box(base, keys, bounds, start)
    y_meas = np.array([df[c].to_numpy(float) for c in channels])
    n_s = y_meas.shape[1]
    if n_s < 5:
        raise DataError(f"record has {n_s} samples; a fit needs at least 5")
    sigma, y_init = _weights(noise, channels, y_meas, base, df, rtol, x0)
    w = 1.0 / sigma[:, None]
    prob = _Objective(base, df, keys, channels, scales, y_meas, w, whiten, rtol, jac_rtol, x0)
    prob.keep_first = y_init is None  # else the start's outputs are simulated already
    z0 = th0 / scales
    zl, zh = lo / scales, hi / scales
    # start strictly inside: the trust-region-reflective scaling makes steps from a point
    # on a bound vanishingly small (least_squares then stops where it started)
    margin = np.minimum(1e-2, 0.25 * (zh - zl))
    z0 = np.clip(z0, zl + margin, zh - margin)
    tols = {"ftol": ftol, "xtol": xtol, "gtol": 1e-10}
    opts = dict(bounds=(zl, zh), method="trf", x_scale=1.0, max_nfev=max_nfev, **tols)
    folded = FOLD_JACOBIAN and AVAILABLE and jac == "sensitivity" and y_meas.size > len(keys)
    sol: Any
    with np.errstate(all="ignore"):
        if folded:  # scipy's iteration on the Jacobian's triangular factor (fit.trf)
            sol = trf(prob.residual, prob.fold, z0, zl, zh, max_nfev=max_nfev, **tols)
        elif jac == "sensitivity":
            sol = least_squares(prob.residual, z0, jac=prob.jacobian, **opts)
        else:
            sol = least_squares(prob.residual, z0, jac="2-point", diff_step=diff_step, **opts)
    z = sol.x
    theta = z * scales
    fitted = prob.params_at(theta)
    r = prob.residual(z)
    if folded:
        Jz = sol.R  # k × k at the solution, with the singular values of the Jacobian
    elif jac == "sensitivity":
        sol.jac = None  # the solver's last one is not at the solution: not held beside it
        Jz = prob.jacobian(z)
    else:
        Jz = np.asarray(sol.jac)
    N, k = r.size, len(keys)
    chi2, redchi, cov, se, corr, notes = _uncertainty(Jz, keys, r, scales)
    del Jz  # (samples × channels) × k: not kept in the result
    if warn:
        for msg in notes:
            warnings.warn(msg, IfmdhWarning, stacklevel=2)
    y_fit = prob.outputs_at(z, fitted) if whiten else (y_meas - r.reshape(len(channels), n_s) / w)
    if y_init is None:
        y_init = prob.outputs_at(None, base)
    at_bound = {kk: bool(np.isclose(z[i], zl[i]) or np.isclose(z[i], zh[i]))
                for i, kk in enumerate(keys)}  # fmt: skip
    return FitResult(
        keys=keys,
        values={kk: float(theta[i]) for i, kk in enumerate(keys)},
        initial={kk: float(th0[i]) for i, kk in enumerate(keys)},
        stderr={kk: float(se[i]) for i, kk in enumerate(keys)},
        correlation=corr,
        covariance=cov,
        chi2=chi2,
        redchi=redchi,
        aic=chi2 + 2 * k,
        bic=chi2 + k * math.log(N),
        n=N,
        nfev=int(sol.nfev),
        njev=int(sol.njev or 0),
        success=bool(sol.success),
        message=str(sol.message),
        noise={c: float(sigma[i]) for i, c in enumerate(channels)},
        nrmse_before={c: nrmse(y_meas[i], y_init[i]) for i, c in enumerate(channels)},
        nrmse_after={c: nrmse(y_meas[i], y_fit[i]) for i, c in enumerate(channels)},
        params=fitted,
        params_initial=base,
        data=df,
        _sim_opts={"rtol": rtol, "x0": x0},
        channels=channels,
        at_bound=at_bound,
        warnings=notes,
        failed_trials=prob.failed,
    )


def _check_options(keys, jac, rtol, jac_rtol, diff_step, max_nfev):
    """Validated keys and solver options (defaults filled in)."""
    if isinstance(keys, str):
        keys = [keys]
    keys = tuple(keys)
    if not keys:
        raise ParameterError("no parameter to fit")
    if len(set(keys)) != len(keys):
        raise ParameterError(f"parameter listed twice in {list(keys)}")
    for k in keys:
        check_key(k)
    if jac not in ("sensitivity", "fd"):
        raise ParameterError(f"jac must be 'sensitivity' or 'fd', got {jac!r}")
    if rtol is None:
        rtol = 1e-7 if jac == "sensitivity" else 1e-9
    if jac_rtol is None:
        jac_rtol = max(rtol, 1e-6)
    if diff_step is None:
        diff_step = 1e-3
    if jac == "fd" and diff_step < 1e4 * rtol:
        raise ParameterError(
            f"diff_step = {diff_step:g} is too small for the solver tolerance rtol = {rtol:g}: "
            "the step would be below the integration error (use diff_step >= 1e4*rtol)"
        )
    if not isinstance(max_nfev, int) or max_nfev < 1:
        raise ParameterError(f"max_nfev must be a positive integer, got {max_nfev!r}")
    return keys, rtol, jac_rtol, diff_step


def _start(params, keys, initial):
    """The starting parameter set and values (inactive effects start neutral/typical)."""
    initial = dict(initial or {})
    unknown = sorted(set(initial) - set(keys))
    if unknown:
        raise ParameterError(f"initial value for '{unknown[0]}', which is not being fitted")
    start = {}
    for k in keys:
        if k in initial:
            start[k] = float(initial[k])
            continue
        v = current_value(params, k)
        if v is None:
            spec, ep = effect_of(k)
            v = (
                ep.neutral
                if ep.name == spec.main
                else (ep.default if ep.default is not None else ep.typical)
            )
        start[k] = float(v)
    return with_values(params, start), start


def _box(base, keys, bounds, start):
    """Scales, bounds and the clipped starting vector."""
    scales = np.array([parameter_scale(base, k) for k in keys])
    lo = np.empty(len(keys))
    hi = np.empty(len(keys))
    bounds = dict(bounds or {})
    bad = sorted(set(bounds) - set(keys))
    if bad:
        raise ParameterError(f"bounds given for '{bad[0]}', which is not being fitted")
    for i, k in enumerate(keys):
        b = bounds.get(k, parameter_bounds(k))
        try:
            b_lo, b_hi = float(b[0]), float(b[1])
        except (TypeError, ValueError, IndexError):
            raise ParameterError(f"bounds for '{k}' must be (low, high), got {b!r}") from None
        if not b_lo < b_hi:
            raise ParameterError(f"bounds for '{k}' have low >= high: {b!r}")
        lo[i], hi[i] = b_lo, b_hi
    th0 = np.clip(np.array([start[k] for k in keys]), lo, hi)
    # strictly positive rules: keep strictly inside
    for i, k in enumerate(keys):
        if lo[i] == 0.0 and parameter_bounds(k)[0] == 0.0 and key_rule(k) == "positive":
            lo[i] = 1e-9 * scales[i]
            th0[i] = max(th0[i], lo[i])
    return scales, lo, hi, th0


def _weights(noise, channels, y_meas, base, df, rtol, x0):
    """σ per channel (given, or estimated from the initial residual) and that simulation."""
    if noise is None:
        y_init = simulate_channels(base, df, channels, rtol, x0)
        sigma = np.array([noise_level(y_meas[i] - y_init[i]) for i in range(len(channels))])
        return sigma, y_init
    missing = [c for c in channels if c not in noise]
    if missing:
        raise ParameterError(f"noise level for channel '{missing[0]}' not given")
    sigma = np.array([float(noise[c]) for c in channels])
    if not np.all(np.isfinite(sigma) & (sigma > 0)):
        raise ParameterError("noise levels must be positive and finite")
    return sigma, None


class _Objective:
    """Weighted (and whitened) residual and Jacobian in scaled coordinates ``z = θ/scale``."""

    def __init__(self, base, df, keys, channels, scales, y_meas, w, whiten, rtol, jac_rtol, x0):
        self.base, self.df, self.keys, self.channels = base, df, keys, channels
        self.scales, self.y_meas, self.w, self.whiten = scales, y_meas, w, whiten
        self.rtol, self.jac_rtol, self.x0 = rtol, jac_rtol, x0
        self.cache: dict = {}
        self.failed: list = []
        self.evaluated = False
        # simulated outputs of the last residual and of the first (the start's, when the
        # start is the base parameter set itself), so the fit's summary simulates neither again
        self.outputs: dict = {}
        self.first: tuple | None = None
        self.keep_first = True

    def params_at(self, theta):
        return with_values(self.base, dict(zip(self.keys, (float(v) for v in theta),
                                                strict=True)))  # fmt: skip

    def residual(self, z):
        key = z.tobytes()
        if key not in self.cache:
            try:
                ys = simulate_channels(self.params_at(z * self.scales), self.df, self.channels,
                                        self.rtol, self.x0)  # fmt: skip
            except (OperatingPointError, SimulationError) as exc:
                if not self.evaluated:
                    raise
                # a trial point where the model has no steady state or the solver fails:
                # a huge residual makes the trust region reject the step and shrink
                at = dict(zip(self.keys, (z * self.scales).tolist(), strict=True))
                self.failed.append(f"{at}: {exc}")
                return np.full(self.y_meas.size, 1e6)
            self.cache.clear()
            self.outputs = {key: ys}
            if self.first is None and self.keep_first:
                self.first = (z * self.scales, ys)
            rw = (self.y_meas - ys) * self.w
            self.cache[key] = _whitened(rw, self.channels, self.whiten).ravel()
            self.evaluated = True
        return self.cache[key]

    def outputs_at(self, z, params):
        """Simulated outputs of ``params``: those of the residual at ``z`` (or, ``z`` None,
        of the first residual, if its parameters are exactly those of ``params``) when
        held, else simulated."""
        if z is not None and z.tobytes() in self.outputs:
            return self.outputs[z.tobytes()]
        if z is None and self.first is not None:
            theta, ys = self.first
            flat = params.to_dict()
            if all(float(theta[i]) == flat.get(k) for i, k in enumerate(self.keys)):
                return ys
        return simulate_channels(params, self.df, self.channels, self.rtol, self.x0)

    def jacobian(self, z):
        s = sensitivities(self.params_at(z * self.scales), self.df, self.keys, x0=self.x0,
                          rtol=self.jac_rtol)  # fmt: skip
        # filled one channel at a time: one (samples × channels) × k array, not three
        n, k = self.y_meas.shape[1], len(self.keys)
        J = np.empty((n * len(self.channels), k))
        for i, c in enumerate(self.channels):
            col = s.channel(c)[1] * self.w[i, 0]
            if self.whiten and c in self.whiten:
                col = self.whiten[c](col)
            J[i * n : (i + 1) * n] = -col * self.scales[None, :]
        return J

    def fold(self, z, f):
        """``(R, Qᵀf)`` of the Jacobian at ``z`` (as :meth:`jacobian`) and the residual
        ``f``: its rows folded, one channel and :data:`CHUNK_ROWS` rows at a time, into
        the k × k triangular factor (the (samples × channels) × k array is never formed)."""
        s = sensitivities(self.params_at(z * self.scales), self.df, self.keys, x0=self.x0,
                          rtol=self.jac_rtol)  # fmt: skip
        n, k = self.y_meas.shape[1], len(self.keys)
        R = None
        for i, c in enumerate(self.channels):
            col = s.channel(c)[1]  # a new array: weighted in place
            col *= self.w[i, 0]
            if self.whiten and c in self.whiten:
                col = self.whiten[c](col)
            col *= -self.scales[None, :]
            fc = f[i * n : (i + 1) * n]
            for j in range(0, n, CHUNK_ROWS):
                R = fold_rows(R, col[j : j + CHUNK_ROWS], fc[j : j + CHUNK_ROWS])
            del col
        return R[:k, :k], R[:k, k]


def _uncertainty(Jz, keys, r, scales):
    """χ², reduced χ², covariance, standard errors, correlation and identifiability notes."""
    N, k = r.size, len(keys)
    chi2 = float(r @ r)
    redchi = chi2 / max(N - k, 1)
    cov_z, notes = parameter_covariance(Jz, keys, rows=N)
    cov = cov_z * redchi * np.outer(scales, scales)
    se = np.sqrt(np.clip(np.diag(cov), 0, None))
    se = np.where(np.isfinite(np.diag(cov)), se, np.inf)
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    corr = np.where(np.isfinite(corr), corr, np.nan)
    np.fill_diagonal(corr, 1.0)
    for i in range(k):
        for j in range(i + 1, k):
            if abs(corr[i, j]) > 0.95:
                notes.append(
                    f"'{keys[i]}' and '{keys[j]}' are strongly correlated (corr = "
                    f"{corr[i, j]:+.3f}): the record does not separate them"
                )
    return chi2, redchi, cov, se, corr, notes


def _whitened(rw: np.ndarray, channels, whiten) -> np.ndarray:
    """Apply each channel's whitening filter to its row of the weighted residual."""
    if not whiten:
        return rw
    return np.array([whiten[c](rw[i]) if c in whiten else rw[i] for i, c in enumerate(channels)])
