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

__all__ = ["solve", "solve_sens", "STATUS"]

#: status codes of :func:`solve`
STATUS = {0: "success", 1: "step size underflow", 2: "too many steps",
          3: "the model is not finite here"}  # fmt: skip

GAMMA = 0.25
C2, C3, C4 = 0.386, 0.21, 0.63
D1, D2, D3, D4 = 0.25, -0.1043, 0.1035, -0.3620000000000023e-01
A21 = 0.1544e01
A31, A32 = 0.9466785280815826, 0.2557011698983284
A41, A42, A43 = 0.3314825187068521e01, 0.2896124015972201e01, 0.9986419139977817
A51, A52, A53, A54 = (
    0.1221224509226641e01,
    0.6019134481288629e01,
    0.1253708332932087e02,
    -0.6878860361058950,
)  # noqa: E501
C21 = -0.56688e01
C31, C32 = -0.2430093356833875e01, -0.2063599157091915
C41, C42, C43 = -0.1073529058151375, -0.9594562251023355e01, -0.2047028614809616e02
C51, C52, C53, C54 = (
    0.7496443313967647e01,
    -0.1024680431464352e02,
    -0.3399990352819905e02,
    0.1170890893206160e02,
)  # noqa: E501
C61, C62, C63, C64, C65 = (
    0.8083246795921522e01,
    -0.7981132988064893e01,
    -0.3152159432874371e02,
    0.1631930543123136e02,
    -0.6058818238834054e01,
)  # noqa: E501
MAX_STEPS = 5_000_000
#: the stages' coefficients as tables (row s: stage s)
TAB_A = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0],
        [A21, 0.0, 0.0, 0.0, 0.0],
        [A31, A32, 0.0, 0.0, 0.0],
        [A41, A42, A43, 0.0, 0.0],
        [A51, A52, A53, A54, 0.0],
        [A51, A52, A53, A54, 1.0],
    ]
)
TAB_C = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0],
        [C21, 0.0, 0.0, 0.0, 0.0],
        [C31, C32, 0.0, 0.0, 0.0],
        [C41, C42, C43, 0.0, 0.0],
        [C51, C52, C53, C54, 0.0],
        [C61, C62, C63, C64, C65],
    ]
)
TAB_ALPHA = np.array([0.0, C2, C3, C4, 1.0, 1.0])
TAB_D = np.array([D1, D2, D3, D4, 0.0, 0.0])
#: the continuous extension's coefficients (``rodas.f``: D21..D25, D31..D35)
TAB_DENSE = np.array([
    [0.1012623508344586e02, -0.7487995877610167e01, -0.3480091861555747e02,
     -0.7992771707568823e01, 0.1025137723295662e01],
    [-0.6762803392801253, 0.6087714651680015e01, 0.1643084320892478e02,
     0.2476722511418386e02, -0.6594389125716872e01],
])  # fmt: skip


def lu_factor(E, piv):
    """LU decomposition of ``E`` in place (partial pivoting); False when singular."""
    n = E.shape[0]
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
    return True


def lu_solve(E, piv, b):
    """Solve ``E x = b`` in place with the factors of :func:`lu_factor`."""
    n = E.shape[0]
    for k in range(n):
        m = piv[k]
        if m != k:
            tmp = b[k]
            b[k] = b[m]
            b[m] = tmp
    for i in range(n):
        s = b[i]
        for j in range(i):
            s -= E[i, j] * b[j]
        b[i] = s
    for i in range(n - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, n):
            s -= E[i, j] * b[j]
        b[i] = s / E[i, i]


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
                v += TAB_C[s, j] / h * K[j, i]
            K[s, i] = v
        lu_solve(E, piv, K[s])
        if not _finite(K[s]):
            return -1
    for i in range(n):
        ytmp[i] = (
            y[i] + A51 * K[0, i] + A52 * K[1, i] + A53 * K[2, i] + A54 * K[3, i] + K[4, i] + K[5, i]
        )  # noqa: E501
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
    return _finite(fx) and _finite(J.ravel())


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
    n = y0.size
    t = tout[i0]
    t_end = tout[i1]
    y = y0.copy()
    for i in range(n):
        Y[i, i0] = y[i]
    if i1 <= i0:
        return 0, t, 0, 0, 0, h0
    E = np.empty((n, n))
    piv = np.zeros(n, np.int64)
    K = np.empty((6, n))
    yn = np.empty(n)
    fx = np.empty(n)
    fs = np.empty(n)
    f0 = np.empty(n)
    f1 = np.empty(n)
    fun(t, y, data, f0)
    nfev, njev, nsteps = 1, 0, 0
    if not _finite(f0):
        return 3, t, nfev, njev, nsteps, h0
    h = h0 if h0 > 0.0 else _first_step(t, y, f0, rtol, atol, t_end - t)
    istop = np.searchsorted(stops, t, side="right")
    iout = i0 + 1
    J = np.empty((n, n))
    have_jac, rejected = False, False
    while t < t_end:
        while istop < stops.size and stops[istop] <= t + 1e-12 * max(1.0, abs(t)):
            istop += 1  # a breakpoint at the step's start, to rounding: passed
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
            njev += 1
            nfev += 1
            have_jac = True
            if not _time_derivative(t, y, f0, fun, data, fx, J, fs):
                return 3, t, nfev, njev, nsteps, h
        m = _stages(t, y, hh, f0, fx, J, fun, data, E, piv, K, yn, fs)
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
            if math.isfinite(err):
                h = hh / max(1.0 / 6.0, min(5.0, err**0.25 / 0.9))
            else:
                h = 0.25 * hh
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
        ytmp[i] = (
            y[i] + A51 * K[0, i] + A52 * K[1, i] + A53 * K[2, i] + A54 * K[3, i] + K[4, i] + K[5, i]
        )  # noqa: E501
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
