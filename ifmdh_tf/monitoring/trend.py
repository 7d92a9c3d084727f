"""Trends and changes across records: what the story of a sequence of diagnoses is.

Each record gives an estimate ``y_i`` of a parameter with its standard error ``s_i``
(``DiagnosisReport.estimates``, :class:`ifmdh_tf.diagnosis.report.DiagnosisReport`).

**Trend** (:func:`trend`): a straight line ``y = a + b·i`` over the record index ``i``,
fitted by Huber's M-estimator on the residuals whitened by ``s_i`` (iteratively
reweighted least squares with weights ``h_i/s_i²``, ``h_i`` Huber's weight at
``c = 1.345``).  Why Huber and not Theil-Sen: the records are of very unequal precision (a
record at low pressure says little about a leakage coefficient), and Huber's estimator takes
the ``1/s²`` weights exactly while a weighted Theil-Sen has no standard form; it has a
covariance for the slope's standard error; and it still bounds the pull of one odd record
(a bad day that the noise model did not capture).  The standard errors of the records are
taken at their word unless the scatter says otherwise: the whitened residuals' robust
scale ``σ̂ = max(1, 1.4826·median|r|)`` (a median, so one odd record does not inflate it)
scales Huber's threshold and multiplies the covariance by ``σ̂²``, and the slope is
significant when its two-sided p value (Student's t with n−2 degrees of freedom when the
scatter was inflated, normal otherwise) is below :data:`ALPHA`.

**Changes** (:func:`shifts`, :func:`presence_changes`): a parameter *shifts* where a step
``y = a + b·i + d·[i ≥ k]`` explains the records better than the line by more than their
uncertainty allows: the largest ``d²/var(d)`` over the splits ``k`` that leave at least
:data:`MIN_RUN` records on each side, against χ²₁ (or F(1, n−3) with the Birge ratio)
at ``ALPHA`` divided by the number of splits (Bonferroni); found steps split the sequence,
and each part is searched again (binary segmentation).  The line stays in the model, so a
steady drift is a trend, not a chain of steps.  An effect *appears* (*disappears*) where
the diagnoses start (stop) adding it and keep doing so for at least ``MIN_RUN`` records; a
single record's verdict is not a change.

Why not a change-point library: ``ruptures`` (PELT, binary segmentation) has no per-point
weights, and these series are short (tens of records) with known, unequal standard errors,
where the exact weighted test above is both simpler and calibrated.

Examples
--------
>>> import numpy as np
>>> from ifmdh_tf.monitoring.trend import trend, shifts
>>> i = np.arange(12.0)
>>> s = np.full(12, 0.1)
>>> y = 1.0 + 0.05 * i + s * np.random.default_rng(0).standard_normal(12)
>>> t = trend(i, y, s, last=11)
>>> bool(abs(t["slope_per_record"] - 0.05) < 2 * t["stderr"]), t["significant"]
(True, True)
>>> y2 = np.where(i >= 7, 2.0, 1.0) + s * np.random.default_rng(1).standard_normal(12)
>>> [(k, round(after - before)) for k, before, after in shifts(i, y2, s)]  # a step of 1 at 7
[(7, 1)]
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["ALPHA", "MIN_RUN", "HUBER_C", "trend", "shifts", "presence_changes"]

#: level of each test (a trend, the step search of one parameter)
ALPHA = 0.005
#: a change must hold for at least this many records (on each side of a step)
MIN_RUN = 2
#: Huber's tuning constant (95 % efficiency at the normal)
HUBER_C = 1.345


def _clean(x, y, s):
    x, y, s = (np.asarray(a, float) for a in (x, y, s))
    ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(s) & (s > 0)
    return x[ok], y[ok], s[ok]


def _wls(X, y, w):
    """Weighted least squares: coefficients, (XᵀWX)⁻¹ and residuals."""
    A = X.T @ (w[:, None] * X)
    try:
        cov = np.linalg.inv(A)
    except np.linalg.LinAlgError:
        cov = np.linalg.pinv(A)
    b = cov @ (X.T @ (w * y))
    return b, cov, y - X @ b


def trend(x, y, s, *, last: float, alpha: float = ALPHA) -> dict:
    """Robust weighted linear trend of ``y`` (standard errors ``s``) over ``x``.

    Parameters
    ----------
    x, y, s : array_like
        Record index, estimate and its standard error (records without a finite estimate
        and a positive standard error are left out).
    last : float
        The index where ``last`` is evaluated (the sequence's last record).
    alpha : float
        Level of the two-sided test of a zero slope.

    Returns
    -------
    dict
        ``slope_per_record`` (unit of ``y`` per record), ``stderr``, ``significant``,
        ``last`` (the line at ``last``), ``n`` (records used), ``p_value`` and ``birge``
        (the scatter's inflation σ̂ of the standard errors, ≥ 1).  With fewer than three
        records the numbers are None and ``significant`` is False.
    """
    from scipy import stats

    x, y, s = _clean(x, y, s)
    n = int(x.size)
    out: dict = {"slope_per_record": None, "stderr": None, "significant": False, "last": None,
           "n": n, "p_value": None, "birge": None}  # fmt: skip
    if n < 3 or np.ptp(x) == 0:
        return out
    X = np.column_stack([np.ones(n), x])
    w0 = 1.0 / s**2
    h = np.ones(n)
    scale = 1.0
    for _ in range(50):
        b, cov, e = _wls(X, y, w0 * h)
        r = np.abs(e / s)
        scale = max(1.0, 1.4826 * float(np.median(r)))
        u = r / scale
        h_new = np.where(u <= HUBER_C, 1.0, HUBER_C / np.maximum(u, 1e-300))
        if np.allclose(h_new, h, rtol=0, atol=1e-10):
            break
        h = h_new
    b, cov, e = _wls(X, y, w0 * h)
    birge = scale**2
    se = math.sqrt(max(float(cov[1, 1]), 0.0) * birge)
    z = abs(float(b[1])) / se if se > 0 else math.inf
    p = float(2 * (stats.t.sf(z, n - 2) if birge > 1 else stats.norm.sf(z)))
    out.update(slope_per_record=float(b[1]), stderr=se, significant=bool(p < alpha),
               last=float(b[0] + b[1] * last), p_value=p, birge=math.sqrt(birge))  # fmt: skip
    return out


def _best_step(x, y, s):
    """The split of the largest step statistic: ``(k, stat, before, after, chi2, m)``."""
    n = x.size
    w = 1.0 / s**2
    best = None
    m = 0
    for k in range(MIN_RUN, n - MIN_RUN + 1):
        step = (np.arange(n) >= k).astype(float)
        X = np.column_stack([np.ones(n), x, step])
        b, cov, e = _wls(X, y, w)
        if not cov[2, 2] > 0:
            continue
        m += 1
        stat = float(b[2] ** 2 / cov[2, 2])
        if best is None or stat > best[1]:
            before = float(b[0] + b[1] * x[k - 1])
            after = float(b[0] + b[1] * x[k] + b[2])
            best = (k, stat, before, after, float(np.sum(w * e**2)))
    return None if best is None else (*best, m)


def shifts(x, y, s, *, alpha: float = ALPHA) -> list:
    """Steps of ``y`` beyond its uncertainty: ``[(x at the first record after, before,
    after)]``, in order (see the module documentation for the test)."""
    from scipy import stats

    x, y, s = _clean(x, y, s)
    found: list = []

    def search(lo, hi):
        n = hi - lo
        if n < 2 * MIN_RUN:
            return
        best = _best_step(x[lo:hi], y[lo:hi], s[lo:hi])
        if best is None:
            return
        k, stat, before, after, chi2, m = best
        dof = n - 3
        birge = max(1.0, chi2 / dof) if dof > 0 else 1.0
        if birge > 1:
            crit = float(stats.f.isf(alpha / m, 1, dof))
        else:
            crit = float(stats.chi2.isf(alpha / m, 1))
        if stat / birge <= crit:
            return
        found.append((float(x[lo + k]), before, after))
        search(lo, lo + k)
        search(lo + k, hi)

    search(0, int(x.size))
    return [(int(k) if float(k).is_integer() else k, b, a) for k, b, a in sorted(found)]


def _runs(states: list) -> list:
    """Runs ``[state, start, length]`` of ``states`` with runs shorter than MIN_RUN merged
    into their neighbours (a single record's verdict is not a change)."""
    runs: list = []
    for i, st in enumerate(states):
        if runs and runs[-1][0] == st:
            runs[-1][2] += 1
        else:
            runs.append([st, i, 1])
    kept: list = []
    for r in runs:
        if r[2] < MIN_RUN and kept:
            kept[-1][2] += r[2]
        elif kept and kept[-1][0] == r[0]:
            kept[-1][2] += r[2]
        elif kept and kept[-1][2] < MIN_RUN:  # a short first run takes the next one's state
            kept[-1] = [r[0], kept[-1][1], kept[-1][2] + r[2]]
        else:
            kept.append(list(r))
    return kept


def presence_changes(present: list) -> list:
    """Where an effect appears or disappears and stays so for at least MIN_RUN records:
    ``[(position in present, "appears"|"disappears")]``.

    Examples
    --------
    >>> from ifmdh_tf.monitoring.trend import presence_changes
    >>> presence_changes([False, True, False, False, True, True, True])
    [(4, 'appears')]
    >>> presence_changes([True, True, False, False, False])
    [(2, 'disappears')]
    """
    runs = _runs([bool(p) for p in present])
    out = []
    for prev, run in zip(runs, runs[1:], strict=False):
        if run[2] >= MIN_RUN and prev[0] != run[0]:
            out.append((run[1], "appears" if run[0] else "disappears"))
    return out
