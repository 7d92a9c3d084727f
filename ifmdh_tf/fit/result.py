"""The result of a fit: values, uncertainty, information criteria, simulations."""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from ..errors import ParameterError


class FitResult:
    """Result of :func:`~ifmdh_tf.fit.solver.fit`.

    Attributes
    ----------
    keys : tuple of str
    values, initial, stderr : dict
        Fitted values, starting values and standard errors (SI units of each key).
    correlation : ndarray, shape (k, k)
    covariance : ndarray, shape (k, k)
    chi2 : float
        Σ (residual/σ)² at the solution.
    redchi : float
        chi2 / (N − k).
    aic, bic : float
        ``chi2 + 2k`` and ``chi2 + k·ln N`` (−2 log-likelihood with the noise levels taken as
        known, constant dropped).
    n : int
        Number of residuals N (samples × channels).
    noise : dict
        σ per channel used as weights (file units).
    nrmse_before, nrmse_after : dict
        Per channel, at the initial and the fitted parameters.
    params : Params
        The fitted parameter set.
    simulated : DataFrame
        The record simulated with the fitted parameters.
    warnings : list of str
        Identifiability problems found (also issued as IfmdhWarning when ``warn``).
    failed_trials : list of str
        Trial points of the optimiser where the model had no steady state or the solver
        failed (rejected as infinitely bad steps).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf import fit, synthetic
    >>> from ifmdh_tf.paper import cases
    >>> p = ifmdh_tf.presets.paper()
    >>> truth = p.replace({"hydraulic_motor.C_pm": 1.2e-12})
    >>> inputs = cases.case2_inputs(duration=2.0, sample_rate=50.0)
    >>> rec = synthetic.record(truth, inputs, seed=1)
    >>> res = fit.fit(rec, p, ["hydraulic_motor.C_pm"])
    >>> res.success, res.keys, res.warnings
    (True, ('hydraulic_motor.C_pm',), [])
    >>> lo, hi = res.conf_interval(0.95)["hydraulic_motor.C_pm"]
    >>> bool(lo < 1.2e-12 < hi)                        # the truth is inside the interval
    True
    >>> # the motor leakage shows in the motor speed: its nrmse drops to the noise level
    >>> round(res.nrmse_before["n_m_rpm"], 2), round(res.nrmse_after["n_m_rpm"], 2)
    (0.12, 0.04)
    >>> res.to_dataframe().columns.tolist()
    ['value', 'stderr', 'ci95_low', 'ci95_high', 'initial', 'at_bound']
    """

    # set by fit() through __init__(**kw); declared for the type checker
    keys: Any
    values: Any
    stderr: Any
    initial: Any
    at_bound: Any
    correlation: Any
    params: Any
    chi2: Any
    redchi: Any
    aic: Any
    bic: Any
    n: Any
    nfev: Any
    noise: Any
    nrmse_before: Any
    nrmse_after: Any
    success: Any
    message: Any
    warnings: Any
    data: Any

    def __init__(self, **kw):
        self.__dict__.update(kw)
        self._sims: dict = {}

    def _sim(self, which):
        if which not in self._sims:
            from ..simulation.fast_path import simulate

            p = self.params if which == "fitted" else self.params_initial
            self._sims[which] = simulate(p, self.data, **self._sim_opts)
        return self._sims[which]

    @property
    def simulated(self) -> pd.DataFrame:
        """The record simulated with the fitted parameters."""
        return self._sim("fitted")

    @property
    def initial_simulated(self) -> pd.DataFrame:
        """The record simulated with the starting parameters."""
        return self._sim("initial")

    def conf_interval(self, level: float = 0.95) -> dict:
        """Wald confidence intervals ``key -> (low, high)`` at ``level``."""
        from scipy import stats

        if not 0 < level < 1:
            raise ParameterError(f"confidence level must be in (0, 1), got {level!r}")
        q = float(stats.t.ppf(0.5 + level / 2, max(self.n - len(self.keys), 1)))
        return {k: (self.values[k] - q * self.stderr[k], self.values[k] + q * self.stderr[k])
                for k in self.keys}  # fmt: skip

    def to_dict(self) -> dict:
        """JSON-ready summary."""
        return {
            "parameters": {k: float(v) for k, v in self.values.items()},
            "stderr": {k: float(v) for k, v in self.stderr.items()},
            "initial": {k: float(v) for k, v in self.initial.items()},
            "correlation": np.asarray(self.correlation).tolist(),
            "chi2": float(self.chi2),
            "redchi": float(self.redchi),
            "aic": float(self.aic),
            "bic": float(self.bic),
            "n": int(self.n),
            "nfev": int(self.nfev),
            "success": bool(self.success),
            "message": str(self.message),
            "noise": {k: float(v) for k, v in self.noise.items()},
            "nrmse_before": {k: float(v) for k, v in self.nrmse_before.items()},
            "nrmse_after": {k: float(v) for k, v in self.nrmse_after.items()},
            "warnings": list(self.warnings),
        }

    def to_dataframe(self) -> pd.DataFrame:
        """One row per parameter: value, stderr, 95 % interval, initial value, at_bound."""
        ci = self.conf_interval(0.95)
        return pd.DataFrame(
            {
                "value": [self.values[k] for k in self.keys],
                "stderr": [self.stderr[k] for k in self.keys],
                "ci95_low": [ci[k][0] for k in self.keys],
                "ci95_high": [ci[k][1] for k in self.keys],
                "initial": [self.initial[k] for k in self.keys],
                "at_bound": [self.at_bound[k] for k in self.keys],
            },
            index=pd.Index(self.keys, name="key"),
        )

    def plot(self, channels=None, *, ax=None):
        """Measured record against the initial and the fitted simulation; returns the Figure."""
        from ..support.plotting import plot_records

        channels = list(channels or self.channels)
        return plot_records(
            {"measured": self.data, "initial": self.initial_simulated, "fitted": self.simulated},
            channels,
            ax=ax,
        )

    def __repr__(self):
        vals = ", ".join(
            f"{k.split('.')[-2] + '.' + k.split('.')[-1] if k.startswith('effects.') else k}"
            f"={self.values[k]:.5g}±{self.stderr[k]:.2g}"
            for k in self.keys
        )
        flag = "" if self.success else " (not converged)"
        warn = f", {len(self.warnings)} warning(s)" if self.warnings else ""
        return (f"<FitResult{flag}: {vals}; redchi={self.redchi:.3g}, N={self.n}, "
                f"nfev={self.nfev}{warn}>")  # fmt: skip


def parameter_covariance(Jz: np.ndarray, keys, rows: int | None = None) -> tuple[np.ndarray, list]:
    """(JᵀJ)⁻¹ with a rank check; notes on rank deficiency.

    ``Jz`` may be the Jacobian or its triangular factor R (``RᵀR = JᵀJ``); ``rows``, the
    Jacobian's number of rows (default ``Jz``'s), sets the rank cut-off as for the Jacobian.
    """
    notes: list = []
    k = Jz.shape[1]
    norms = np.linalg.norm(Jz, axis=0)
    zero = norms == 0
    for i in np.flatnonzero(zero):
        notes.append(f"the record carries no information on '{keys[i]}' (zero sensitivity)")
    Jn = Jz / np.where(zero, 1.0, norms)
    # thin SVD for a tall Jacobian: the right factor is k x k, while the full one would build
    # an N x N left factor (tens of GiB for a 10 s record at 1 kHz with seven channels); with
    # fewer rows than parameters the full factor is small and holds the whole null space
    _, sv, vt = np.linalg.svd(Jn, full_matrices=Jn.shape[0] < k)
    tol = max(rows or Jn.shape[0], k) * np.finfo(float).eps * 1e3
    rank = int(np.sum(sv > tol * sv[0])) if sv.size and sv[0] > 0 else 0
    if rank < k and not zero.all():
        notes.append(
            f"the Jacobian is rank deficient (rank {rank} of {k}): some combination of "
            f"{list(keys)} is not identifiable from this record"
        )
    JtJ = Jn.T @ Jn
    if rank < k:
        inv = np.linalg.pinv(JtJ)
        d = np.diag(inv).copy()
        # directions in the null space have no finite variance
        null = vt[rank:]
        bad = np.any(np.abs(null) > 1e-6, axis=0) if null.size else np.zeros(k, bool)
        d[bad | zero] = np.inf
        inv = inv.copy()
        inv[np.diag_indices(k)] = d
    else:
        inv = np.linalg.inv(JtJ)
    scale = 1.0 / np.where(zero, 1.0, norms)
    return inv * np.outer(scale, scale), notes
