"""Rodas4: the L-stable, stiffly accurate Rosenbrock method of order 4(3) of Hairer and Wanner
(Solving ODEs II, section IV.7; the coefficients of their code ``rodas.f``), written so that
numba compiles it once for every system.

The system comes as two functions passed to :func:`solve`: ``fun(t, y, data, out)`` writes
ż into ``out`` and ``jac(t, y, data, out)`` its Jacobian ∂ż/∂z (n × n); ``data`` is passed
through to both.  :mod:`ifmdh_tf.numeric.solver` compiles this module's source once per
machine, with the functions typed as first-class function pointers, and each system's
generated right-hand side and Jacobian on their own: a run then never leaves machine code,
and a new model costs only its own functions' compilation.  Run as plain Python (with
Python functions), it gives the same numbers, slowly; the tests use that to check the
method on closed forms.

The method: per step one Jacobian, one LU decomposition of ``I/(γh) − J`` (with partial
pivoting), six stages (six right-hand sides) and the time derivative ``∂f/∂t`` by a forward
difference (one right-hand side; the inputs are linear between their breakpoints, where the
step always ends).  The embedded third-order solution gives the error, in the weighted RMS
norm of ``atol + rtol·|y|``; the step size follows ``h·0.9·err^(-1/4)``, limited to a factor
6 up and 5 down.  Between the steps the solution at the output times is the cubic Hermite
continuous extension of the method (third order, from the stages: no right-hand side more);
an output time that is a step's end is that step's solution.  Breakpoints (``stops``) are
never stepped over: a step ends on each.

Examples
--------
>>> import numpy as np
>>> from ifmdh_tf.numeric import rosenbrock
>>> def fun(t, y, d, out):
...     out[:] = -d * y
>>> def jac(t, y, d, out):
...     out[:] = -d * np.eye(1)
>>> Y = np.zeros((1, 3))
>>> st = rosenbrock.solve(np.array([1.0]), np.array([0.0, 0.5, 1.0]), 0, 2, np.zeros(0),
...                       0.0, 1e-8, np.array([1e-12]), fun, jac, 2.0, Y)
>>> st[0], round(float(Y[0, 2]), 7), round(float(np.exp(-2.0)), 7)
(0, 0.1353353, 0.1353353)
"""

import math

import numpy as np

__all__ = ["solve", "solve_span", "solve_sens", "STATUS"]

#: status codes of :func:`solve`
STATUS = {0: "success", 1: "step size underflow", 2: "too many steps",
          3: "the model is not finite here"}  # fmt: skip

GAMMA = 0.25
MAX_STEPS = 5_000_000
#: Rodas4's coefficients (``rodas.f``): a_sj and c_sj as tables (row s: stage s; row 5 of
#: TAB_A is also the solution's weights, the stages being stiffly accurate), α_s, γ_s
TAB_A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [0.1544e01, 0.0, 0.0, 0.0, 0.0],
    [0.9466785280815826, 0.2557011698983284, 0.0, 0.0, 0.0],
    [0.3314825187068521e01, 0.2896124015972201e01, 0.9986419139977817, 0.0, 0.0],
    [0.1221224509226641e01, 0.6019134481288629e01, 0.1253708332932087e02,
     -0.6878860361058950, 0.0],
    [0.1221224509226641e01, 0.6019134481288629e01, 0.1253708332932087e02,
     -0.6878860361058950, 1.0],
])  # fmt: skip
TAB_C = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [-0.56688e01, 0.0, 0.0, 0.0, 0.0],
    [-0.2430093356833875e01, -0.2063599157091915, 0.0, 0.0, 0.0],
    [-0.1073529058151375, -0.9594562251023355e01, -0.2047028614809616e02, 0.0, 0.0],
    [0.7496443313967647e01, -0.1024680431464352e02, -0.3399990352819905e02,
     0.1170890893206160e02, 0.0],
    [0.8083246795921522e01, -0.7981132988064893e01, -0.3152159432874371e02,
     0.1631930543123136e02, -0.6058818238834054e01],
])  # fmt: skip
TAB_ALPHA = np.array([0.0, 0.386, 0.21, 0.63, 1.0, 1.0])
TAB_D = np.array([0.25, -0.1043, 0.1035, -0.3620000000000023e-01, 0.0, 0.0])
#: the continuous extension's coefficients (``rodas.f``: D21..D25, D31..D35)
TAB_DENSE = np.array([
    [0.1012623508344586e02, -0.7487995877610167e01, -0.3480091861555747e02,
     -0.7992771707568823e01, 0.1025137723295662e01],
    [-0.6762803392801253, 0.6087714651680015e01, 0.1643084320892478e02,
     0.2476722511418386e02, -0.6594389125716872e01],
])  # fmt: skip


#: the functions the compiled kernel inlines into their callers (so that the size they are
#: called with is a constant there)
INLINE = ("_lu_factor_n", "_lu_solve_n")


def lu_factor(E, piv):
    """LU decomposition of ``E`` in place (partial pivoting), the diagonal of U stored as
    its reciprocal (for :func:`lu_solve`); False when singular.  For the plant's 7 states
    (8 with the inverter's ramp state) the size is a constant in the compiled code, whose
    loops the compiler then unrolls: that halves the time of a factorisation and its
    solves at these sizes."""
    n = E.shape[0]
    if n == 7:
        return _lu_factor_n(E, piv, 7)
    if n == 8:
        return _lu_factor_n(E, piv, 8)
    return _lu_factor_n(E, piv, n)


def lu_solve(E, piv, b):
    """Solve ``E x = b`` in place with the factors of :func:`lu_factor`."""
    n = E.shape[0]
    if n == 7:
        _lu_solve_n(E, piv, b, 7)
    elif n == 8:
        _lu_solve_n(E, piv, b, 8)
    else:
        _lu_solve_n(E, piv, b, n)


def _lu_factor_n(E, piv, n):
    """:func:`lu_factor` of the leading ``n`` × ``n`` of ``E``."""
    for k in range(n):
        m = k
        big = abs(E[k, k])
        for i in range(k + 1, n):
            if abs(E[i, k]) > big:
                big = abs(E[i, k])
                m = i
        piv[k] = m
        if not big > 0.0 or not math.isfinite(big):
            return False
        if m != k:
            for j in range(n):
                tmp = E[k, j]
                E[k, j] = E[m, j]
                E[m, j] = tmp
        inv = 1.0 / E[k, k]
        for i in range(k + 1, n):
            E[i, k] *= inv
            lik = E[i, k]
            if lik != 0.0:
                for j in range(k + 1, n):
                    E[i, j] -= lik * E[k, j]
        E[k, k] = inv
    return True


def _lu_solve_n(E, piv, b, n):
    """:func:`lu_solve` of size ``n``.  Both substitutions run by columns: the updates of
    one column are independent of each other, so the processor overlaps them (by rows,
    each row's sum is one chain of dependent operations, and a small system's solve is
    bound by its latency)."""
    for k in range(n):
        m = piv[k]
        if m != k:
            tmp = b[k]
            b[k] = b[m]
            b[m] = tmp
    for j in range(n):
        bj = b[j]
        if bj != 0.0:
            for i in range(j + 1, n):
                b[i] -= E[i, j] * bj
    for j in range(n - 1, -1, -1):
        bj = b[j] * E[j, j]
        b[j] = bj
        if bj != 0.0:
            for i in range(j):
                b[i] -= E[i, j] * bj


def _norm(v, y, yn, rtol, atol):
    s = 0.0
    for i in range(v.size):
        sk = atol[i] + rtol * max(abs(y[i]), abs(yn[i]))
        s += (v[i] / sk) ** 2
    return math.sqrt(s / v.size)


def _finite(v):
    for i in range(v.size):
        if not math.isfinite(v[i]):
            return False
    return True


def _first_step(t, y, f0, rtol, atol, span):
    d0 = _norm(y, y, y, rtol, atol)
    d1 = _norm(f0, y, y, rtol, atol)
    h = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    return min(h, span)


def _stages(t, y, h, f0, fx, J, fun, data, E, piv, K, ytmp, fs):
    """One Rodas4 step of size ``h`` from ``(t, y)``: stages in ``K`` (6 × n); the new
    solution in ``ytmp``.  Returns the number of right-hand sides, or -1 (singular or not
    finite)."""
    n = y.size
    fac = 1.0 / (h * GAMMA)
    ih = 1.0 / h
    for i in range(n):
        for j in range(n):
            E[i, j] = -J[i, j]
        E[i, i] += fac
    if not lu_factor(E, piv):
        return -1
    for s in range(6):
        if s == 0:
            for i in range(n):
                fs[i] = f0[i]
        else:
            for i in range(n):
                v = y[i]
                for j in range(s):
                    v += TAB_A[s, j] * K[j, i]
                ytmp[i] = v
            fun(t + TAB_ALPHA[s] * h, ytmp, data, fs)
        for i in range(n):
            v = fs[i] + h * TAB_D[s] * fx[i]
            for j in range(s):
                v += TAB_C[s, j] * ih * K[j, i]
            K[s, i] = v
        lu_solve(E, piv, K[s])
        if not _finite(K[s]):
            return -1
    for i in range(n):
        v = y[i] + K[5, i]
        for j in range(5):
            v += TAB_A[5, j] * K[j, i]
        ytmp[i] = v
    return 5


def _emit(tout, iout, i1, t, h, y, yn, K, Y):
    """Fill the outputs in ``(t, t + h]`` from the method's continuous extension (third
    order, from the stages); the next output index."""
    tn = t + h
    while iout <= i1 and tout[iout] <= tn:
        if tout[iout] == tn:
            for i in range(y.size):
                Y[i, iout] = yn[i]
        else:
            s = (tout[iout] - t) / h
            for i in range(y.size):
                c2 = 0.0
                c3 = 0.0
                for j in range(5):
                    c2 += TAB_DENSE[0, j] * K[j, i]
                    c3 += TAB_DENSE[1, j] * K[j, i]
                Y[i, iout] = y[i] * (1.0 - s) + s * (yn[i] + (1.0 - s) * (c2 + s * c3))
        iout += 1
    return iout


def _time_derivative(t, y, f0, fun, data, fx, J, fd):
    """∂f/∂t into ``fx`` by a forward difference (Hairer's step; ``fd`` a work array);
    False when it or the Jacobian ``J`` is not finite."""
    delt = math.sqrt(2.220446049250313e-16 * max(1e-5, abs(t)))
    fun(t + delt, y, data, fd)
    for i in range(y.size):
        fx[i] = (fd[i] - f0[i]) / delt
    return _finite(fx) and _finite_matrix(J)


def _finite_matrix(J):
    for i in range(J.shape[0]):
        if not _finite(J[i]):
            return False
    return True


def solve(y0, tout, i0, i1, stops, h0, rtol, atol, fun, jac, data, Y):
    """Integrate from ``tout[i0]`` to ``tout[i1]``, writing the solution at ``tout[i0..i1]``
    into the columns ``i0..i1`` of ``Y``.

    ``stops``: sorted breakpoints of the inputs (every step ends on those inside the span);
    ``h0``: the first step to try (0: estimated); ``atol`` an array (per state).  The system:
    ``fun(t, y, data, out)`` writes ż into ``out``, ``jac(t, y, data, out)`` its Jacobian
    ∂ż/∂z (n × n) into ``out``; ``data`` is passed through to both.

    Returns ``(status, t, nfev, njev, nsteps, h)``: :data:`STATUS` code, the time reached,
    the counts, and the step size to continue with.
    """
    return _solve(y0, tout, i0, i1, stops, h0, rtol, atol, fun, jac, data, Y, False)


def solve_span(y0, tout, i0, i1, stops, h0, rtol, atol, fun, jac, data, Y):
    """:func:`solve` for a span over which the system does not depend on time (the caller
    knows its inputs are constant there, as a sampled controller's held command and a load
    between its breakpoints): ∂f/∂t = 0, which saves the right-hand side of its difference
    quotient in every step."""
    return _solve(y0, tout, i0, i1, stops, h0, rtol, atol, fun, jac, data, Y, True)


def _next_end(t, h, t_end, stops, istop):
    """The next step: ``(end, size, clipped, istop)``; it ends on the next breakpoint when
    it would reach it."""
    while istop < stops.size and stops[istop] <= t + 1e-12 * max(1.0, abs(t)):
        istop += 1  # a breakpoint at the step's start, to rounding: passed
    nxt = t_end
    if istop < stops.size and stops[istop] < t_end - 1e-12 * max(1.0, abs(t_end)):
        nxt = stops[istop]
    if t + h >= nxt - 1e-12 * max(1.0, abs(nxt)):
        return nxt, nxt - t, True, istop
    return nxt, h, False, istop


def _derivatives(t, y, f0, fun, jac, data, fx, J, fs, autonomous):
    """The Jacobian into ``J`` and ∂f/∂t into ``fx`` (zero when ``autonomous``); False when
    either is not finite."""
    jac(t, y, data, J)
    if autonomous:
        fx[:] = 0.0
        return _finite_matrix(J)
    return _time_derivative(t, y, f0, fun, data, fx, J, fs)


def _solve(y0, tout, i0, i1, stops, h0, rtol, atol, fun, jac, data, Y, autonomous):
    """:func:`solve` (``autonomous`` False) and :func:`solve_span` (True)."""
    n = y0.size
    t = tout[i0]
    t_end = tout[i1]
    y = y0.copy()
    for i in range(n):
        Y[i, i0] = y[i]
    if i1 <= i0:
        return 0, t, 0, 0, 0, h0
    E, J = np.empty((n, n)), np.empty((n, n))
    piv = np.zeros(n, np.int64)
    K = np.empty((6, n))
    W = np.empty((5, n))  # the new solution, ∂f/∂t, a work f, f at the step's ends
    yn, fx, fs, f0, f1 = W[0], W[1], W[2], W[3], W[4]
    fun(t, y, data, f0)
    nfev, njev, nsteps = 1, 0, 0
    if not _finite(f0):
        return 3, t, nfev, njev, nsteps, h0
    h = h0 if h0 > 0.0 else _first_step(t, y, f0, rtol, atol, t_end - t)
    istop = np.searchsorted(stops, t, side="right")
    iout = i0 + 1
    have_jac, rejected = False, False
    while t < t_end:
        nxt, hh, clipped, istop = _next_end(t, h, t_end, stops, istop)
        if hh <= 1e-14 * max(1.0, abs(t)):
            return 1, t, nfev, njev, nsteps, h
        if not have_jac:
            njev += 1
            nfev += 0 if autonomous else 1  # ∂f/∂t's right-hand side
            have_jac = True
            if not _derivatives(t, y, f0, fun, jac, data, fx, J, fs, autonomous):
                return 3, t, nfev, njev, nsteps, h
        m = _stages(t, y, hh, f0, fx, J, fun, data, E, piv, K, yn, fs)
        err = math.inf
        tn = nxt if clipped else t + hh
        if m > 0:
            nfev += m
            err = _norm(K[5], y, yn, rtol, atol)
            if err <= 1.0 and clipped and nxt == t_end:
                # the span's last step: f(tn) would be the next step's, and there is none
                # (a caller that solves span after span, as a sampled controller, changes
                # the inputs at tn anyway)
                err = err if _finite(yn) else math.inf
            elif err <= 1.0:
                fun(tn, yn, data, f1)
                nfev += 1
                err = err if _finite(f1) else math.inf
        if err <= 1.0:
            iout = _emit(tout, iout, i1, t, tn - t, y, yn, K, Y)
            t = tn
            y[:] = yn
            f0, f1 = f1, f0
            have_jac = False
            nsteps += 1
            hnew = hh / max(1.0 / 6.0, min(5.0, err**0.25 / 0.9))
            if rejected:  # no growth right after a rejection
                hnew = min(hnew, hh)
            elif clipped:  # a step cut short at a breakpoint keeps the size it had
                hnew = max(hnew, h)
            rejected = False
            h = hnew
            if nsteps > MAX_STEPS:
                return 2, t, nfev, njev, nsteps, h
        else:
            rejected = True
            h = hh / max(1.0 / 6.0, min(5.0, err**0.25 / 0.9)) if math.isfinite(err) else 0.25 * hh
    return 0, t, nfev, njev, nsteps, h


def _stages_sens(t, y, h, f0, fx, J, L, k, fun, data, E, piv, K, ytmp, fs, r):
    """One Rodas4 step of the augmented system ``z = [x; S]`` (S: nx × k, row-major) whose
    Jacobian is ``[[J, 0], [L, kron(J, I_k)]]``: the block-lower-triangular iteration matrix
    is solved with the LU factors of ``I/(γh) − J`` alone (nx × nx), the state part first,
    then each column of S with ``L·K_x`` added.  As :func:`_stages` otherwise."""
    n = y.size
    nx = J.shape[0]
    fac = 1.0 / (h * GAMMA)
    for i in range(nx):
        for j in range(nx):
            E[i, j] = -J[i, j]
        E[i, i] += fac
    if not lu_factor(E, piv):
        return -1
    for s in range(6):
        if s == 0:
            for i in range(n):
                fs[i] = f0[i]
        else:
            for i in range(n):
                v = y[i]
                for j in range(s):
                    v += TAB_A[s, j] * K[j, i]
                ytmp[i] = v
            fun(t + TAB_ALPHA[s] * h, ytmp, data, fs)
        for i in range(n):
            v = fs[i] + h * TAB_D[s] * fx[i]
            for j in range(s):
                v += TAB_C[s, j] / h * K[j, i]
            K[s, i] = v
        kx = K[s, :nx]
        lu_solve(E, piv, kx)
        for c in range(k):
            for i in range(nx):
                v = K[s, nx + i * k + c]
                row = i * k + c
                for m in range(nx):
                    v += L[row, m] * kx[m]
                r[i] = v
            lu_solve(E, piv, r)
            for i in range(nx):
                K[s, nx + i * k + c] = r[i]
        if not _finite(K[s]):
            return -1
    for i in range(n):
        v = y[i] + K[5, i]
        for j in range(5):
            v += TAB_A[5, j] * K[j, i]
        ytmp[i] = v
    return 5


def solve_sens(y0, tout, stops, h0, rtol, atol, fun, jac, low, k, data, Y):
    """:func:`solve` over all of ``tout`` for an augmented system ``z = [x; S]`` (``nx``
    states, ``S`` their sensitivities to ``k`` parameters, row-major, ``y0.size = nx·(k+1)``)
    with the exact Jacobian of the augmented system, given in blocks: ``jac(t, z, data,
    out)`` writes ∂ẋ/∂x (nx × nx), which is also each column's block, and ``low(t, z, data,
    out)`` the lower-left block ∂Ṡ/∂x (nx·k × nx).  Per step one LU of nx × nx whatever
    ``k``; the error is controlled on x and S together.  Returns as :func:`solve`."""
    n = y0.size
    nx = n // (k + 1)
    i1 = tout.size - 1
    t = tout[0]
    t_end = tout[i1]
    y = y0.copy()
    for i in range(n):
        Y[i, 0] = y[i]
    if i1 <= 0:
        return 0, t, 0, 0, 0, h0
    E = np.empty((nx, nx))
    piv = np.zeros(nx, np.int64)
    K = np.empty((6, n))
    yn, fx, fs, f0, f1 = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    r = np.empty(nx)
    J = np.empty((nx, nx))
    L = np.empty((nx * k, nx))
    fun(t, y, data, f0)
    nfev, njev, nsteps = 1, 0, 0
    if not _finite(f0):
        return 3, t, nfev, njev, nsteps, h0
    h = h0 if h0 > 0.0 else _first_step(t, y, f0, rtol, atol, t_end - t)
    istop = np.searchsorted(stops, t, side="right")
    iout = 1
    have_jac, rejected = False, False
    while t < t_end:
        while istop < stops.size and stops[istop] <= t + 1e-12 * max(1.0, abs(t)):
            istop += 1
        nxt = t_end
        if istop < stops.size and stops[istop] < t_end - 1e-12 * max(1.0, abs(t_end)):
            nxt = stops[istop]
        hh = h
        clipped = t + hh >= nxt - 1e-12 * max(1.0, abs(nxt))
        if clipped:
            hh = nxt - t
        if hh <= 1e-14 * max(1.0, abs(t)):
            return 1, t, nfev, njev, nsteps, h
        if not have_jac:
            jac(t, y, data, J)
            low(t, y, data, L)
            njev += 1
            nfev += 1
            have_jac = True
            if not (_time_derivative(t, y, f0, fun, data, fx, J, fs) and _finite(L.ravel())):
                return 3, t, nfev, njev, nsteps, h
        m = _stages_sens(t, y, hh, f0, fx, J, L, k, fun, data, E, piv, K, yn, fs, r)
        err = math.inf
        tn = t
        if m > 0:
            nfev += m
            err = _norm(K[5], y, yn, rtol, atol)
            if err <= 1.0:
                tn = nxt if clipped else t + hh
                fun(tn, yn, data, f1)
                nfev += 1
                if not _finite(f1):
                    err = math.inf
        if err <= 1.0:
            iout = _emit(tout, iout, i1, t, tn - t, y, yn, K, Y)
            t = tn
            y[:] = yn
            f0, f1 = f1, f0
            have_jac = False
            nsteps += 1
            hnew = hh / max(1.0 / 6.0, min(5.0, err**0.25 / 0.9))
            if rejected:
                hnew = min(hnew, hh)
            elif clipped:
                hnew = max(hnew, h)
            rejected = False
            h = hnew
            if nsteps > MAX_STEPS:
                return 2, t, nfev, njev, nsteps, h
        else:
            rejected = True
            h = hh / max(1.0 / 6.0, min(5.0, err**0.25 / 0.9)) if math.isfinite(err) else 0.25 * hh
    return 0, t, nfev, njev, nsteps, h
