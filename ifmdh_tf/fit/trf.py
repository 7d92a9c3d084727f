"""Trust-region reflective least squares on the triangular factor of the Jacobian.

:func:`scipy.optimize.least_squares` (``method="trf"``, ``tr_solver="exact"``) holds the
(residuals × parameters) Jacobian, its scaled copy inside an augmented array, that array's
working copy in the SVD and the SVD's left factor: about five (samples × channels) × k
arrays for a fit of k parameters, beside the residual.  Every quantity its iteration uses
is a function of ``JᵀJ``, ``Jᵀf`` and ``‖f‖`` only: with ``J = Q·R`` (Q with orthonormal
columns, R k × k) the SVD of ``[J·D; diag]`` has the singular values and right factor of
``[R·D; diag]`` and ``Uᵀf`` is that small SVD's ``Uᵀ·[Qᵀf; 0]``; the model decrease
``‖J·D·p‖`` is ``‖R·D·p‖``; the gradient ``Jᵀf = Rᵀ·(Qᵀf)``.  :func:`trf` runs scipy's
iteration (the same steps, trust radii, reflections and stopping tests, with scipy's own
helper functions) on ``R`` and ``Qᵀf``, which the caller folds from the Jacobian a block of
rows at a time: the iterates are scipy's to round-off, and no (samples × channels) × k array
outlives one fold.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.linalg import norm
from scipy.linalg import lapack, svd

# scipy's own step helpers (unchanged since scipy 0.17): the same arithmetic as least_squares.
# They live in a private module; should a scipy release move them, AVAILABLE is False and the
# fit runs on least_squares (the iterates are the same, the memory the whole Jacobian's).
try:
    from scipy.optimize._lsq.common import (
        CL_scaling_vector,
        build_quadratic_1d,
        check_termination,
        evaluate_quadratic,
        in_bounds,
        intersect_trust_region,
        make_strictly_feasible,
        minimize_quadratic_1d,
        solve_lsq_trust_region,
        step_size_to_bound,
        update_tr_radius,
    )
except ImportError:  # pragma: no cover - depends on the scipy release
    AVAILABLE = False
else:
    AVAILABLE = True

__all__ = ["trf", "fold_rows", "triangular", "fold_block", "TrfResult", "AVAILABLE", "MESSAGES"]

MESSAGES = {
    0: "The maximum number of function evaluations is exceeded.",
    1: "`gtol` termination condition is satisfied.",
    2: "`ftol` termination condition is satisfied.",
    3: "`xtol` termination condition is satisfied.",
    4: "Both `ftol` and `xtol` termination conditions are satisfied.",
}


@dataclass
class TrfResult:
    """The end of a :func:`trf` run (the fields of scipy's result that a fit uses).

    ``R`` is the triangular factor of the Jacobian at ``x`` (the last ``fold``'s, which is
    always at the accepted point), so the caller need not fold the Jacobian there again.
    """

    x: np.ndarray
    cost: float
    nfev: int
    njev: int
    status: int
    R: np.ndarray | None = None

    @property
    def message(self) -> str:
        return MESSAGES[self.status]

    @property
    def success(self) -> bool:
        return self.status > 0


def triangular(A: np.ndarray, *, overwrite: bool = False) -> np.ndarray:
    """The triangular factor ``R`` of ``A = Q·R`` (``numpy.linalg.qr(A, mode="r")``).

    LAPACK's ``dgeqrf`` called directly, with its optimal workspace as numpy queries it (so
    the same Householder steps and the same ``R``); numpy's ``mode="r"`` takes two to six
    times as long on the tall, narrow blocks the fits and score tests fold.  A
    Fortran-ordered ``A`` with ``overwrite=True`` is factored in place (no copy).

    Parameters
    ----------
    A : ndarray of shape (m, n)
    overwrite : bool
        Whether ``A``'s storage may be reused (only when it is Fortran-ordered float64).

    Returns
    -------
    ndarray of shape (min(m, n), n)
        Upper triangular.

    Examples
    --------
    >>> import numpy as np
    >>> A = np.random.default_rng(1).standard_normal((40, 3))
    >>> bool(np.array_equal(triangular(A), np.linalg.qr(A, mode="r")))
    True
    """
    m, n = A.shape
    if m == 0 or n == 0:
        return np.zeros((0 if m == 0 else min(m, n), n))
    qr, _tau, _work, info = lapack.dgeqrf(A, lwork=_lwork(m, n), overwrite_a=overwrite)
    if info != 0:  # pragma: no cover - only for a bad argument
        raise ValueError(f"dgeqrf failed (info = {info})")
    return np.triu(qr[: min(m, n)])


def _lwork(m: int, n: int) -> int:
    """dgeqrf's optimal workspace for an m × n matrix (its own query)."""
    key = (m, n)
    if key not in _LWORK:
        if len(_LWORK) > 256:
            _LWORK.clear()
        _LWORK[key] = max(int(lapack.dgeqrf(np.empty((m, n), order="F"), lwork=-1)[2][0]), 1)
    return _LWORK[key]


_LWORK: dict = {}


def fold_block(R: np.ndarray | None, A: np.ndarray) -> np.ndarray:
    """The triangular factor of ``[R; A]`` (``R`` None: of ``A``), formed in one
    Fortran-ordered buffer that LAPACK factors in place.

    Examples
    --------
    >>> import numpy as np
    >>> A = np.random.default_rng(2).standard_normal((30, 4))
    >>> R = fold_block(fold_block(None, A[:10]), A[10:])
    >>> bool(np.allclose(R.T @ R, A.T @ A))
    True
    """
    top = 0 if R is None else R.shape[0]
    buf = np.empty((top + A.shape[0], A.shape[1]), order="F")
    if R is not None:
        buf[:top] = R
    buf[top:] = A
    return triangular(buf, overwrite=True)


def fold_rows(R: np.ndarray | None, J: np.ndarray, f: np.ndarray) -> np.ndarray:
    """The triangular factor of ``[R; [J | f]]``: one block of rows folded into ``R``.

    Parameters
    ----------
    R : ndarray of shape (k + 1, k + 1) or None
        The factor of the rows folded so far (None before the first block).
    J : ndarray of shape (rows, k)
        The block's Jacobian rows.
    f : ndarray of shape (rows,)
        The block's residuals.

    Returns
    -------
    ndarray of shape (k + 1, k + 1)
        Upper triangular; ``R[:k, :k]`` is the factor of the Jacobian's rows so far,
        ``R[:k, k]`` their ``Qᵀf``.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> J, f = rng.standard_normal((50, 3)), rng.standard_normal(50)
    >>> R = fold_rows(fold_rows(None, J[:20], f[:20]), J[20:], f[20:])
    >>> bool(np.allclose(R[:3, :3].T @ R[:3, 3], J.T @ f))
    True
    """
    k = J.shape[1]
    top = 0 if R is None else R.shape[0]
    buf = np.empty((top + J.shape[0], k + 1), order="F")
    if R is not None:
        buf[:top] = R
    buf[top:, :k] = J
    buf[top:, k] = f
    out = triangular(buf, overwrite=True)
    if out.shape[0] < k + 1:
        out = np.vstack([out, np.zeros((k + 1 - out.shape[0], k + 1))])
    return out


def trf(fun, fold, x0, lb, ub, *, ftol: float, xtol: float, gtol: float,
        max_nfev: int) -> TrfResult:  # fmt: skip
    """Bounded trust-region reflective least squares with ``x_scale=1``, as scipy's.

    Parameters
    ----------
    fun : callable
        ``fun(x) -> f``, the residual vector (length m, at least the number of parameters).
    fold : callable
        ``fold(x, f) -> (R, qf)``: the k × k triangular factor of the Jacobian at ``x`` and
        ``Qᵀf`` for the residual ``f = fun(x)`` (e.g. from :func:`fold_rows`).
    x0 : ndarray
        Start, inside the bounds.
    lb, ub : ndarray
        Bounds (``-inf``/``inf`` for none).
    ftol, xtol, gtol : float
        scipy's termination tolerances.
    max_nfev : int
        Maximum number of residual evaluations.

    Returns
    -------
    TrfResult

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0, 1, 200)
    >>> y = 2.0 * np.exp(-1.5 * t)
    >>> fun = lambda x: x[0] * np.exp(-x[1] * t) - y
    >>> def fold(x, f):
    ...     e = np.exp(-x[1] * t)
    ...     R = fold_rows(None, np.column_stack([e, -x[0] * t * e]), f)
    ...     return R[:2, :2], R[:2, 2]
    >>> res = trf(fun, fold, np.array([1.0, 1.0]), np.array([0.0, 0.0]),
    ...           np.array([np.inf, 5.0]), ftol=1e-10, xtol=1e-10, gtol=1e-12, max_nfev=50)
    >>> np.round(res.x, 6).tolist(), res.success
    ([2.0, 1.5], True)
    """
    x0 = make_strictly_feasible(np.asarray(x0, float), lb, ub)
    f = fun(x0)
    if not np.all(np.isfinite(f)):
        raise ValueError("Residuals are not finite in the initial point.")
    R, qf = fold(x0, f)
    if np.all(lb == -np.inf) and np.all(ub == np.inf):
        return _unbounded(fun, fold, x0, f, R, qf, ftol, xtol, gtol, max_nfev)
    return _bounded(fun, fold, x0, f, R, qf, lb, ub, ftol, xtol, gtol, max_nfev)


def _bounded(fun, fold, x, f, R, qf, lb, ub, ftol, xtol, gtol, max_nfev):
    """scipy's ``trf_bounds`` (exact trust-region solver, no loss, unit ``x_scale``)."""
    m, n = f.size, x.size
    nfev = njev = 1
    cost = 0.5 * float(np.dot(f, f))
    g = R.T @ qf
    v, dv = CL_scaling_vector(x, g, lb, ub)
    Delta = norm(x / v**0.5)
    if Delta == 0:
        Delta = 1.0
    f_aug = np.zeros(2 * n)
    J_aug = np.empty((2 * n, n))
    alpha = 0.0
    status = None
    while True:
        v, dv = CL_scaling_vector(x, g, lb, ub)
        g_norm = norm(g * v, ord=np.inf)
        if g_norm < gtol:
            status = 1
        if status is not None or nfev == max_nfev:
            break
        d = v**0.5
        diag_h = g * dv
        g_h = d * g
        f_aug[:n] = qf
        J_aug[:n] = R * d
        J_h = J_aug[:n]
        J_aug[n:] = np.diag(diag_h**0.5)
        U, s, V = svd(J_aug, full_matrices=False)
        V = V.T
        uf = U.T.dot(f_aug)
        theta = max(0.995, 1 - g_norm)
        actual_reduction = -1.0
        while actual_reduction <= 0 and nfev < max_nfev:
            p_h, alpha, _ = solve_lsq_trust_region(n, m, uf, s, V, Delta, initial_alpha=alpha)
            p = d * p_h
            step, step_h, predicted = _select_step(x, J_h, diag_h, g_h, p, p_h, d, Delta,
                                                   lb, ub, theta)  # fmt: skip
            x_new = make_strictly_feasible(x + step, lb, ub, rstep=0)
            f_new = fun(x_new)
            nfev += 1
            step_h_norm = norm(step_h)
            if not np.all(np.isfinite(f_new)):
                Delta = 0.25 * step_h_norm
                continue
            cost_new = 0.5 * float(np.dot(f_new, f_new))
            actual_reduction = cost - cost_new
            near_edge = step_h_norm > 0.95 * Delta
            Delta_new, ratio = update_tr_radius(Delta, actual_reduction, predicted,
                                                step_h_norm, near_edge)  # fmt: skip
            status = check_termination(actual_reduction, cost, norm(step), norm(x), ratio,
                                       ftol, xtol)  # fmt: skip
            if status is not None:
                break
            alpha *= Delta / Delta_new
            Delta = Delta_new
        if actual_reduction > 0:
            x, f, cost = x_new, f_new, cost_new
            R, qf = fold(x, f)
            njev += 1
            g = R.T @ qf
    return TrfResult(x=x, cost=cost, nfev=nfev, njev=njev, status=status or 0, R=R)


def _unbounded(fun, fold, x, f, R, qf, ftol, xtol, gtol, max_nfev):
    """scipy's ``trf_no_bounds`` (exact trust-region solver, no loss, unit ``x_scale``)."""
    m, n = f.size, x.size
    nfev = njev = 1
    cost = 0.5 * float(np.dot(f, f))
    g = R.T @ qf
    Delta = norm(x)
    if Delta == 0:
        Delta = 1.0
    alpha = 0.0
    status = None
    while True:
        g_norm = norm(g, ord=np.inf)
        if g_norm < gtol:
            status = 1
        if status is not None or nfev == max_nfev:
            break
        U, s, V = svd(R, full_matrices=False)
        V = V.T
        uf = U.T.dot(qf)
        actual_reduction = -1.0
        while actual_reduction <= 0 and nfev < max_nfev:
            step, alpha, _ = solve_lsq_trust_region(n, m, uf, s, V, Delta, initial_alpha=alpha)
            predicted = -evaluate_quadratic(R, g, step)
            x_new = x + step
            f_new = fun(x_new)
            nfev += 1
            step_norm = norm(step)
            if not np.all(np.isfinite(f_new)):
                Delta = 0.25 * step_norm
                continue
            cost_new = 0.5 * float(np.dot(f_new, f_new))
            actual_reduction = cost - cost_new
            Delta_new, ratio = update_tr_radius(Delta, actual_reduction, predicted,
                                                step_norm, step_norm > 0.95 * Delta)  # fmt: skip
            status = check_termination(actual_reduction, cost, step_norm, norm(x), ratio,
                                       ftol, xtol)  # fmt: skip
            if status is not None:
                break
            alpha *= Delta / Delta_new
            Delta = Delta_new
        if actual_reduction > 0:
            x, f, cost = x_new, f_new, cost_new
            R, qf = fold(x, f)
            njev += 1
            g = R.T @ qf
    return TrfResult(x=x, cost=cost, nfev=nfev, njev=njev, status=status or 0, R=R)


def _select_step(x, J_h, diag_h, g_h, p, p_h, d, Delta, lb, ub, theta):
    """scipy's ``select_step`` of the trust-region reflective method (``J_h`` may be R·D)."""
    if in_bounds(x + p, lb, ub):
        return p, p_h, -evaluate_quadratic(J_h, g_h, p_h, diag=diag_h)
    p_stride, hits = step_size_to_bound(x, p, lb, ub)
    r_h = np.copy(p_h)
    r_h[hits.astype(bool)] *= -1
    r = d * r_h
    p *= p_stride
    p_h *= p_stride
    x_on_bound = x + p
    _, to_tr = intersect_trust_region(p_h, r_h, Delta)
    to_bound, _ = step_size_to_bound(x_on_bound, r, lb, ub)
    r_stride = min(to_bound, to_tr)
    if r_stride > 0:
        r_stride_l = (1 - theta) * p_stride / r_stride
        r_stride_u = theta * to_bound if r_stride == to_bound else to_tr
    else:
        r_stride_l, r_stride_u = 0, -1
    if r_stride_l <= r_stride_u:
        a, b, c = build_quadratic_1d(J_h, g_h, r_h, s0=p_h, diag=diag_h)
        r_stride, r_value = minimize_quadratic_1d(a, b, r_stride_l, r_stride_u, c=c)
        r_h *= r_stride
        r_h += p_h
        r = r_h * d
    else:
        r_value = np.inf
    p *= theta
    p_h *= theta
    p_value = evaluate_quadratic(J_h, g_h, p_h, diag=diag_h)
    ag_h = -g_h
    ag = d * ag_h
    to_tr = Delta / norm(ag_h)
    to_bound, _ = step_size_to_bound(x, ag, lb, ub)
    ag_stride = theta * to_bound if to_bound < to_tr else to_tr
    a, b = build_quadratic_1d(J_h, g_h, ag_h, diag=diag_h)
    ag_stride, ag_value = minimize_quadratic_1d(a, b, 0, ag_stride)
    ag_h *= ag_stride
    ag *= ag_stride
    if p_value < r_value and p_value < ag_value:
        return p, p_h, -p_value
    if r_value < p_value and r_value < ag_value:
        return r, r_h, -r_value
    return ag, ag_h, -ag_value
