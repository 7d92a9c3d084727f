"""Validation stage: does the gap shrink on data that no fit saw?

The held-out data are a second record (``--validate OTHER.csv``) or, by default, the last
30 % of the record, which the fits never see (they use the first 70 %).  Both models - the
nominal one and the diagnosed one - are simulated on the held-out record (for the default
split, the whole record, so the held-out part starts from the right state) and compared
there: nrmse before and after, and the smooth test of the detection stage on the
diagnosed model's held-out residual with the fit part's noise model.  The check *agrees*
when that residual is consistent with noise and no channel got worse: its held-out nrmse
grew by more than 2 % *and* by more than noise explains (:func:`got_worse`; on a channel
at its noise floor a right recalibration moves the nrmse by a few per cent either way with
the noise's own low-frequency content).

The fitted values carry an estimation error, which the held-out residual shows as well: with
the right model its whitened coefficients are ``u = e + G·δ``, ``e`` the noise, ``G`` the
whitened held-out sensitivities to the fitted keys and ``δ ~ N(0, C)`` the error of the fit
(``C`` its covariance).  So ``u ~ N(0, I + G·C·Gᵀ)``, and the smooth test runs on
``(I + G·C·Gᵀ)^(-1/2)·u``, which is N(0, I) again: without it, a record whose fitted
parameters are nearly collinear (a displacement loss beside a mis-set leakage) failed its own
held-out check at far more than ``alpha``.  Only the uncertainty the fit reports is taken
out, so an effect missing from the model still shows.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DataError, IfmdhError
from ..fit import nrmse
from ..fit.problem import current_value, with_values
from .detect import Detection, smooth_test_whitened

__all__ = ["HOLDOUT", "Validation", "split", "validate", "got_worse"]

#: fraction of the record held out when no validation record is given
HOLDOUT = 0.3


@dataclass(frozen=True)
class Validation:
    """Result of :func:`validate` (times in the validation record's clock)."""

    t_start: float
    t_end: float
    nrmse_before: dict
    nrmse_after: dict
    consistent: bool
    agrees: bool
    source: str

    def to_dict(self) -> dict:
        return {"t_start": self.t_start, "t_end": self.t_end,
                "nrmse_before": dict(self.nrmse_before),
                "nrmse_after": dict(self.nrmse_after)}  # fmt: skip


def split(df, frac: float = HOLDOUT) -> int:
    """Index of the first held-out sample (the fit part is ``df.iloc[:index]``)."""
    n = len(df)
    i = int(round(n * (1.0 - frac)))
    if i < 50 or n - i < 20:
        raise DataError(f"record: {n} samples are too few to hold out its last {frac:.0%} for "
                        "validation (give --validate OTHER.csv or a longer record)")  # fmt: skip
    return i


def check_channels(val_df, channels) -> None:
    """A validation record must carry every channel of the diagnosis."""
    missing = [c for c in channels if c not in val_df]
    if missing:
        from ..simulation.data import output_columns

        have = ", ".join(output_columns(val_df)) or "no output channel"
        raise DataError(f"validation record: channel '{missing[0]}' of the record is missing "
                        f"(it has: {have})")  # fmt: skip


def validate(val_df, start: int, nominal, final, noise, *, alpha: float, rtol: float,
             source: str, fit=None) -> Validation:  # fmt: skip
    """Compare ``nominal`` and ``final`` on ``val_df.iloc[start:]``; ``fit`` (the FitResult
    that gave ``final``) lets the test allow for its estimation error."""
    from ..simulation.fast_path import simulate

    channels = list(noise.channels)
    y = {c: val_df[c].to_numpy(float)[start:] for c in channels}
    sim0 = simulate(nominal, val_df, rtol=rtol)
    sim1 = sim0 if final is nominal else simulate(final, val_df, rtol=rtol)
    before = {c: nrmse(y[c], sim0[c].to_numpy(float)[start:]) for c in channels}
    after = {c: nrmse(y[c], sim1[c].to_numpy(float)[start:]) for c in channels}
    resid = {c: y[c] - sim1[c].to_numpy(float)[start:] for c in channels}
    u = {c: noise.channels[c].whiten(resid[c] / noise.channels[c].sigma) for c in channels}
    if fit is not None and final is not nominal:
        sens = held_out_sensitivities(final, fit, val_df, start, sim1, channels, rtol)
        u = predictive_whitened(u, sens, noise)
    consistent = not detect_whitened(u, noise, alpha).flag
    r0 = {c: y[c] - sim0[c].to_numpy(float)[start:] for c in channels}
    a_c = alpha / max(len(channels), 1)
    worse = any(after[c] > before[c] * 1.02 + 1e-12
                and got_worse(r0[c], resid[c], noise.channels[c], a_c)
                for c in channels)  # fmt: skip
    t = val_df["time_s"].to_numpy(float)
    return Validation(t_start=float(t[start]), t_end=float(t[-1]), nrmse_before=before,
                      nrmse_after=after, consistent=consistent,
                      agrees=bool(consistent and not worse), source=source)  # fmt: skip


def detect_whitened(u: dict, noise, alpha: float) -> Detection:
    """:func:`~ifmdh_tf.diagnosis.detect.detect` on whitened coefficients."""
    a_c = alpha / max(len(u), 1)
    tests = {c: smooth_test_whitened(v, noise.smooth_order, a_c) for c, v in u.items()}
    return Detection(tests=tests, flag=any(t.flag for t in tests.values()))


def held_out_sensitivities(final, fit, val_df, start, sim1, channels, rtol):
    """``(C, {channel: (n, k) array})``: the fit's covariance of its keys with a finite
    standard error, and the held-out outputs' secant sensitivities to them (a step of one
    standard error, at most 10 % of the value; the other way if that step fails)."""
    from ..simulation.fast_path import simulate

    keys = [k for k in fit.keys if np.isfinite(fit.stderr.get(k, np.inf)) and fit.stderr[k] > 0]
    cols: dict = {c: [] for c in channels}
    used = []
    for k in keys:
        v = current_value(final, k)
        v = float(fit.values[k]) if v is None else v
        h = float(fit.stderr[k])
        if v != 0.0:
            h = min(h, 0.1 * abs(v))
        for step in (h, -h):
            try:
                sim = simulate(with_values(final, {k: v + step}), val_df, rtol=rtol)
            except IfmdhError:
                continue
            for c in channels:
                d = sim[c].to_numpy(float)[start:] - sim1[c].to_numpy(float)[start:]
                cols[c].append(d / step)
            used.append(k)
            break
    idx = [list(fit.keys).index(k) for k in used]
    cov = np.asarray(fit.covariance, float)[np.ix_(idx, idx)]
    return cov, {c: np.column_stack(v) if v else None for c, v in cols.items()}


def predictive_whitened(u: dict, sens, noise) -> dict:
    """``(I + G·C·Gᵀ)^(-1/2)·u`` per channel (see the module docstring)."""
    cov, cols = sens
    if cov.size == 0 or not np.all(np.isfinite(cov)):
        return u
    channels = list(u)
    G = np.vstack([noise.channels[c].whiten(cols[c] / noise.channels[c].sigma)
                   for c in channels])  # fmt: skip
    w, V = np.linalg.eigh(0.5 * (cov + cov.T))
    root = V * np.sqrt(np.clip(w, 0.0, None))  # C = root·rootᵀ
    U, S, _ = np.linalg.svd(G @ root, full_matrices=False)
    flat = np.concatenate([u[c] for c in channels])
    shrink = 1.0 - 1.0 / np.sqrt(1.0 + S**2)
    flat = flat - U @ (shrink * (U.T @ flat))
    out, i = {}, 0
    for c in channels:
        n = u[c].size
        out[c] = flat[i : i + n]
        i += n
    return out


def got_worse(r0, r1, noise, alpha: float) -> bool:
    """Is the diagnosed model's held-out residual ``r1`` worse than the nominal one's ``r0``
    by more than noise explains?

    Whitened, ``u0 = u1 + w`` with ``w`` the (whitened) difference of the two models.  Were
    the diagnosed model right (``u1`` noise), ``‖u1‖² − ‖u0‖² = −‖w‖² − 2·w·u1`` would be
    normal with mean ``−‖w‖²`` and standard deviation ``2‖w‖``; it is worse when the
    statistic exceeds that at the one-sided level ``alpha`` - which needs ``‖w‖`` beyond the
    quantile, i.e. a change of the model larger than the noise can hide.

    Examples
    --------
    >>> import numpy as np
    >>> from ifmdh_tf.diagnosis.noise import ChannelNoise
    >>> from ifmdh_tf.diagnosis.validate import got_worse
    >>> rng = np.random.default_rng(0)
    >>> nm = ChannelNoise(white=1.0, ar=0.0, phi=0.0, dt=1e-3)
    >>> e = rng.normal(0.0, 1.0, 2000)
    >>> got_worse(e, e + 0.02, nm, 0.01), got_worse(e, e + 0.5, nm, 0.01)
    (False, True)
    """
    from scipy import stats

    u0 = noise.whiten(np.asarray(r0, float) / noise.sigma)
    u1 = noise.whiten(np.asarray(r1, float) / noise.sigma)
    w = u0 - u1
    nw = float(np.linalg.norm(w))
    if nw == 0.0:
        return False
    stat = float(u1 @ u1 - u0 @ u0)
    return bool(stat > -(nw**2) + 2.0 * float(stats.norm.isf(alpha)) * nw)
