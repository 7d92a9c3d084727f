"""Forward sensitivities of the symbolic model along a record: the fit's Jacobian.

    ẋ = f(t, x, u, θ),     Ṡ = ∂f/∂x · S + ∂f/∂θ,     S(0) = −(∂f/∂x)⁻¹ ∂f/∂θ,

with the output sensitivities ``∂y/∂θ = ∂h/∂x · S + ∂h/∂θ``; a sensor delay's is
``−ẏ(t − delay)``.  Generated from the symbolic model (:mod:`ifmdh_tf.numeric.codegen`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any

import numpy as np
import pandas as pd

from ..errors import DataError, ParameterError
from ..numeric import codegen
from ..physics import model
from ..simulation import data
from . import augmented
from .problem import DELAY_KEY, check_key, effect_of, parameter_scale


@lru_cache(maxsize=64)
def sensitivity_code(effects: tuple, maps: tuple, keys: tuple):
    """Generated ∂f/∂θ (scalar), ∂h/∂θ, ∂h/∂x, ∂h/∂u, ∂h/∂t (vectorised) for ``keys``."""
    import sympy as sp

    code = codegen.compiled(effects, maps)
    m = code.model
    syms = [model.symbol(k) for k in keys]
    extra = tuple(k for k, s in zip(keys, syms, strict=True) if s not in code.param_syms)
    args = [m.t, list(m.states), list(m.inputs),
            list(code.param_syms) + [model.symbol(k) for k in extra]]  # fmt: skip
    H = code.output_exprs

    def lam(a, e, vec):
        return codegen.lambdify(a, e, vectorised=vec)

    zero7 = sp.zeros(7, 0)
    fth = lam(args, (m.rhs.jacobian(syms) if syms else zero7).tolist(), False)
    hth = lam(args, (H.jacobian(syms) if syms else sp.zeros(9, 0)).tolist(), True)
    hx = lam(args, H.jacobian(list(m.states)).tolist(), True)
    hu = lam(args, H.jacobian(list(m.inputs)).tolist(), True)
    ht = lam(args, list(H.diff(m.t)), True)
    return code, extra, fth, hth, hx, hu, ht


@lru_cache(maxsize=64)
def _rhs_symbols(effects: tuple, maps: tuple) -> frozenset:
    """Symbols the right-hand side of a specialisation uses."""
    m = codegen.compiled(effects, maps).model
    return frozenset().union(*(e.free_symbols for e in m.rhs))


def stack_lambdified(nested, shape) -> np.ndarray:
    """Nested lists of scalars/arrays from a vectorised lambdify -> one float array."""
    rows = [np.broadcast_to(np.asarray(v, float), shape[-1:]) for row in nested for v in row]
    return np.array(rows, dtype=float).reshape(shape)


def _input_slopes(sig, t):
    """du/dt of the piecewise-linear inputs at times ``t`` (right-hand slopes)."""
    t = np.asarray(t, float)
    if sig.n < 2:
        return np.zeros((2, t.size))
    k = np.searchsorted(np.asarray(sig.t), t, side="right") - 1
    inside = (k >= 0) & (k < sig.n - 1)
    kc = np.clip(k, 0, sig.n - 2)
    sf = np.where(inside, np.asarray(sig.sf)[kc], 0.0)
    sT = np.where(inside, np.asarray(sig.sT)[kc], 0.0)
    return np.array([sf, sT])


@dataclass
class Sensitivities:
    """Simulated outputs and their parameter sensitivities along one record.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Sample times of the record [s].
    keys : tuple of str
        Parameters, in column order.
    y : ndarray, shape (9, n)
        SI outputs (:data:`~ifmdh_tf.physics.names.OUTPUT_NAMES`) as the sensors read them.
    dy : ndarray, shape (9, n, k)
        ``∂y/∂θ`` per SI unit of each parameter (formed on first use; :meth:`channel` forms
        one output alone, so a long record with many columns never holds all nine).
    x : ndarray, shape (7, n)
        States.
    dx : ndarray, shape (7, n, k)
        State sensitivities (not delayed).
    stats : dict
        Solver statistics.

    Examples
    --------
    At constant inputs the record stays at its steady state, so the sensitivity must
    equal the slope of the steady state, here against a finite difference:

    >>> import numpy as np, pandas as pd, ifmdh_tf
    >>> from ifmdh_tf.fit import sensitivities
    >>> p = ifmdh_tf.presets.paper()
    >>> inp = pd.DataFrame({"time_s": np.linspace(0, 1, 11), "f_s_Hz": 30.0, "T_l_Nm": 100.0})
    >>> s = sensitivities(p, inp, ["hydraulic_motor.C_pm"])
    >>> s.keys, s.y.shape, s.dy.shape
    (('hydraulic_motor.C_pm',), (9, 11), (9, 11, 1))
    >>> y, dy = s.channel("n_T_rpm")                     # rpm per m³/(s·Pa)
    >>> round(float(dy[-1, 0]) * 1e-13, 2)               # 1e-13 more leakage costs 1.55 rpm
    -1.55
    >>> h = 1e-2 * p.hydraulic_motor.C_pm
    >>> q = p.replace({"hydraulic_motor.C_pm": p.hydraulic_motor.C_pm + h})
    >>> fd = (ifmdh_tf.steady_state(q, 30.0, 100.0)["n_T_rpm"]
    ...       - ifmdh_tf.steady_state(p, 30.0, 100.0)["n_T_rpm"]) / h
    >>> round(float(dy[-1, 0]) / fd, 3)
    1.0
    """

    t: np.ndarray
    keys: tuple
    y: np.ndarray
    x: np.ndarray
    stats: dict
    parts: _Parts = field(repr=False)

    @property
    def dy(self) -> np.ndarray:
        """``∂y/∂θ``, shape (9, n, k), formed (once) on first use; :meth:`channel` forms
        one output's columns alone."""
        if self.parts.dy is None:
            self.parts.dy = np.stack([self.parts.output(i) for i in range(9)])
        return self.parts.dy

    @property
    def dx(self) -> np.ndarray:
        """State sensitivities (not delayed), shape (7, n, k_ode)."""
        return self.parts.S[:, self.parts.idx_now, :]

    def channel(self, ch: str):
        """``(y, dy)`` of a data-file channel in its file unit: shapes (n,), (n, k), new
        arrays each call (the caller may scale them in place)."""
        if ch not in model.CHANNELS:
            raise DataError(f"unknown channel '{ch}'; channels: {', '.join(model.CHANNELS)}")
        name, fac = model.CHANNELS[ch]
        i = model.OUTPUT_NAMES.index(name)
        if self.parts.dy is not None:
            return self.y[i] * fac, self.parts.dy[i] * fac
        dy = self.parts.output(i)  # a new array: scaled in place
        dy *= fac
        return self.y[i] * fac, dy


def sensitivities(params, inputs: pd.DataFrame, keys, *, variants=(), x0=None,
                  rtol: float = 1e-6, atol=None,
                  jit: bool | None = None) -> Sensitivities:  # fmt: skip
    """Outputs of a simulated record and their forward sensitivities to ``keys``.

    Parameters
    ----------
    params : Params
        The model; every effect parameter in ``keys`` must belong to an active effect
        (activate one at its neutral value with ``params.with_effect(name, main=0.0)`` to
        get the sensitivity *at* θ = 0).
    inputs : DataFrame
        ``time_s``, ``f_s_Hz``, ``T_l_Nm``.
    keys : sequence of str
        Dotted parameter keys.
    variants : sequence of (key, dict)
        Extra columns along the same trajectory: the sensitivity to the main parameter
        ``key`` of an effect that is at its neutral value, with that effect's other
        parameters set as in the dict (e.g. ``("effects.rotor_heating.gain",
        {"effects.rotor_heating.tau": 3.0})``).  At the neutral value the trajectory does
        not depend on them, so one integration serves a whole grid of shape values (the
        score test of :mod:`ifmdh_tf.diagnosis`).
    x0 : array_like, optional
        Initial state; default the steady state of the first sample (whose sensitivity
        ``−f_x⁻¹ f_θ`` is then the initial sensitivity).
    rtol : float
        Relative tolerance of the augmented integration (the sensitivities are part of the
        error control; 1e-6 gives them to about 1e-4 relative).
    atol : array_like, optional
        Absolute tolerance per state (also used for the sensitivity of that state; on the
        compiled path divided by the parameter's typical size,
        :func:`~ifmdh_tf.fit.parameter_scale`).
    jit : bool, optional
        Integrate on the compiled solve path (:mod:`ifmdh_tf.numeric.solver`): Rodas4 on
        the augmented system with its exact Jacobian, generated like the right-hand side
        (:mod:`ifmdh_tf.fit.augmented`), instead of LSODA.  A model with correction maps
        integrates on the plain path, with the reason in ``stats["note"]``.  Default: the
        ``IFMDH_TF_JIT`` environment variable (off unless set to 1).

    Returns
    -------
    Sensitivities
        Columns: ``keys`` then ``variants``.

    Examples
    --------
    >>> import numpy as np, pandas as pd, ifmdh_tf
    >>> from ifmdh_tf.fit import sensitivities
    >>> p = ifmdh_tf.presets.paper().with_effect("coulomb_friction_pump", T_c=0.0)
    >>> t = np.linspace(0, 2, 201)
    >>> inp = pd.DataFrame({"time_s": t, "f_s_Hz": 30.0, "T_l_Nm": 100.0})
    >>> s = sensitivities(p, inp, ["effects.coulomb_friction_pump.T_c"])
    >>> y, dy = s.channel("T_sh_Nm")      # a Coulomb torque T_c adds ~T_c to the shaft torque
    >>> round(float(dy[-1, 0]), 2)
    0.99
    """

    from ..simulation import fast_path as simulation

    keys = tuple(keys)
    _check_active(params, keys)
    t, f, T = data.input_arrays(inputs)
    tr = t - t[0]
    sig = simulation.InputSignal(tr, f, T)
    bound = codegen.bind(params)
    flat = params.to_dict()
    ode_keys = tuple(k for k in keys if k != DELAY_KEY)
    static_keys, ode_keys = _output_only(bound, ode_keys)
    code, extra, fth_g, hth_g, hx_g, hu_g, ht_g = sensitivity_code(
        bound.code.effects, bound.code.maps, ode_keys
    )
    p = list(bound.p)
    pe = p + [float(flat[k]) if k in flat else 0.0 for k in extra]
    hth, hx, hu, ht = (bound.bind_function(g, vectorised=True) for g in (hth_g, hx_g, hu_g, ht_g))
    J = bound.jac_x

    var_cols, vspecs, q_over = _variant_columns(params, bound, code, p, variants)
    k = len(ode_keys)
    kv = len(var_cols)
    kt = k + kv
    fused, _extra = augmented.fused_rhs(bound.code.effects, bound.code.maps, ode_keys,
                                        tuple(vspecs))  # fmt: skip
    fused = bound.bind_function(fused, vectorised=False)
    mod, note = augmented.compiled_module(bound, jit, ode_keys, tuple(vspecs))
    q = pe + q_over

    x0, steady_start = _start_state(params, x0, f, T)
    u0 = sig(0.0)
    zeros = [0.0] * (7 * kt)

    if steady_start and kt:
        fx0 = np.array(J(0.0, x0.tolist(), u0, p), float)
        f0 = np.array(fused(0.0, x0.tolist(), u0, q, zeros)[7:], float).reshape(7, kt)
        S0 = -np.linalg.solve(fx0, f0)
    else:
        S0 = np.zeros((7, kt))

    eff = params.effect("sensor_delay")
    delay = eff["delay"] if eff is not None else 0.0
    t_eval = tr if delay <= 0 else np.union1d(tr, np.clip(tr - delay, 0.0, None))
    scale = simulation.state_scale(params, x0, float(np.max(f)))
    if atol is None:
        atol = rtol * scale
    atol = np.broadcast_to(np.asarray(atol, float), (7,))
    if mod is not None:  # S_ij to atol_i per typical size of parameter j (see _solve)
        cols = list(ode_keys) + [vk for vk, _ov in variants]
        atol = (atol, np.array([parameter_scale(params, c) for c in cols], float))
    Z, stats = _solve(mod, note, fused, J, p, q, sig, x0, S0, t_eval, rtol, atol, kt)
    m = t_eval.size
    X = Z[:, :7].T.copy()
    S = Z[:, 7:].reshape(m, 7, kt).transpose(1, 0, 2)  # (7, m, kt)
    U = sig.vector(t_eval)
    tl, xl, ul = t_eval, list(X), list(U)
    Y = bound.outputs(tl, X, U)
    idx_now = np.searchsorted(t_eval, tr)
    idx_del = np.searchsorted(t_eval, np.clip(tr - delay, 0.0, None)) if delay > 0 else idx_now
    static = _static_terms(bound, flat, static_keys, tl, xl, ul, p) if static_keys else None
    parts = _Parts(
        S=S, m=m, idx_now=idx_now, idx_del=idx_del,
        hx=hx(tl, xl, ul, pe), hth=hth(tl, xl, ul, pe) if k else None,
        var=[vh(tl, xl, ul, pv) for vh, pv in var_cols],
        static=static,
        order=[("delay", 0) if key == DELAY_KEY else ("static", static_keys.index(key))
               if key in static_keys else ("ode", ode_keys.index(key)) for key in keys]
        + [("ode", k + j) for j in range(kv)],
        delay=(lambda hx_row: _delay_column(bound, hx_row, hu, ht, sig, tl, xl, ul, p, pe,
                                            idx_del, tr, delay)) if DELAY_KEY in keys else None,
    )  # fmt: skip
    labels = keys + tuple(f"{vk}@" + ",".join(f"{ok.split('.')[-1]}={v:g}" for ok, v in
                                              dict(ov).items()) for vk, ov in variants)  # fmt: skip
    return Sensitivities(t=t, keys=labels, y=Y[:, idx_del], x=X[:, idx_now], stats=stats,
                         parts=parts)  # fmt: skip


def _rows(nested, i: int, m: int) -> np.ndarray:
    """Row ``i`` of the nested lists of a vectorised lambdify -> float array (entries, m)."""
    return np.array([np.broadcast_to(np.asarray(v, float), (m,)) for v in nested[i]], float)


@dataclass
class _Parts:
    """What the output sensitivities are formed from, one output at a time: the state
    sensitivities ``S`` (7, m, k_ode, a view of the integration's result), the lambdified
    ∂h/∂x, ∂h/∂θ, variant and output-only terms (nested lists), and the column order."""

    S: np.ndarray
    m: int
    idx_now: np.ndarray
    idx_del: np.ndarray
    hx: Any
    hth: Any
    var: list
    static: Any
    order: list
    delay: Any
    dy: np.ndarray | None = None
    _delay_cols: np.ndarray | None = None

    def output(self, i: int) -> np.ndarray:
        """``∂y_i/∂θ`` of SI output ``i``, shape (n, k): columns in key order, then variants."""
        m, idx = self.m, self.idx_del
        kt = self.S.shape[2]
        dY = np.einsum("im,imk->mk", _rows(self.hx, i, m), self.S) if kt else np.zeros((m, 0))
        if self.hth is not None:
            k = len(self.hth[i])
            dY[:, :k] += _rows(self.hth, i, m).T
            k0 = k
        else:
            k0 = 0
        for j, vals in enumerate(self.var):
            dY[:, k0 + j] += _rows(vals, i, m)[0]
        if (
            self.delay is None
            and self.static is None
            and idx.size == m
            and np.array_equal(idx, np.arange(m))
        ):  # every column an ODE column in order, no delayed samples: dY itself
            if [j for _kind, j in self.order] == list(range(dY.shape[1])):
                return dY
        out = np.empty((idx.size, len(self.order)))
        for c, (kind, j) in enumerate(self.order):
            if kind == "ode":
                out[:, c] = dY[idx, j]
            elif kind == "static":
                out[:, c] = np.broadcast_to(np.asarray(self.static[i][j], float), (m,))[idx]
            else:
                if self._delay_cols is None:
                    self._delay_cols = self.delay(lambda o: _rows(self.hx, o, m))
                out[:, c] = self._delay_cols[i]
        return out


def _output_only(bound, keys) -> tuple[tuple, tuple]:
    """``(output-only keys, the others)``: a sensor offset or gain has ∂f/∂θ = 0, so S = 0 and
    ∂y/∂θ = ∂h/∂θ; it stays out of the augmented system (whose cost grows with its size cubed)."""
    dyn = _rhs_symbols(bound.code.effects, bound.code.maps)
    static = tuple(k for k in keys if model.symbol(k) not in dyn)
    return static, tuple(k for k in keys if k not in static)


def _static_terms(bound, flat, keys, tl, xl, ul, p):
    """∂h/∂θ of output-only parameters ``keys`` along the trajectory (nested: 9 rows of
    len(keys) scalars or arrays)."""
    _c, extra, _f, hth, *_ = sensitivity_code(bound.code.effects, bound.code.maps, tuple(keys))
    pe = list(p) + [float(flat[k]) if k in flat else 0.0 for k in extra]
    return bound.bind_function(hth, vectorised=True)(tl, xl, ul, pe)


def _check_active(params, keys) -> None:
    """Every key is a model parameter, listed once; effect keys belong to active effects."""
    for k in keys:
        check_key(k)
        spec, _ = effect_of(k)
        if spec is not None and params.effect(spec.name) is None:
            raise ParameterError(
                f"effect '{spec.name}' is not active in the parameter set, so '{k}' has no "
                f"sensitivity; activate it (e.g. params.with_effect('{spec.name}', "
                f"{spec.main}=0.0)) to differentiate at its neutral value"
            )
    if len(set(keys)) != len(keys):
        raise ParameterError(f"parameter listed twice in {list(keys)}")


def _variant_columns(params, bound, code, p, variants):
    """Variant columns: (vectorised ∂h/∂θ, its parameter vector), their specs, overrides."""
    var_cols = []
    vspecs = []
    q_over: list = []
    for item in variants:
        try:
            vkey, over = item
            over = dict(over)
        except (TypeError, ValueError):
            raise ParameterError(f"a variant must be (key, {{key: value}}), got {item!r}") from None
        spec, ep = effect_of(vkey)
        if spec is None or ep.name != spec.main:
            raise ParameterError(f"variant '{vkey}' must be the main parameter of an effect")
        eff = params.effect(spec.name)
        if eff is None or eff[spec.main] != ep.neutral:
            raise ParameterError(
                f"variant '{vkey}' needs effect '{spec.name}' active at its neutral value"
            )
        if vkey == DELAY_KEY:
            raise ParameterError("sensor_delay has no shape parameter to vary")
        _, vextra, _vfth, vhth, *_ = sensitivity_code(bound.code.effects, bound.code.maps, (vkey,))
        pv = list(p) + [0.0] * len(vextra)
        okeys = tuple(sorted(over))
        for ok in okeys:
            s2, _ = effect_of(ok)
            if s2 is None or s2.name != spec.name or ok not in code.param_keys:
                raise ParameterError(
                    f"variant override '{ok}' must be a parameter of effect '{spec.name}'"
                )
            pv[code.param_keys.index(ok)] = float(over[ok])
            q_over.append(float(over[ok]))
        vspecs.append((vkey, okeys))
        var_cols.append((bound.bind_function(vhth, vectorised=True), pv))
    return var_cols, vspecs, q_over


def _start_state(params, x0, f, T):
    """The initial state (default the steady state of the first sample) and whether so."""
    from ..analysis.steady import steady_state

    steady_start = x0 is None
    if steady_start and float(f[0]) == 0.0:
        # a record that starts at standstill (0 Hz, 0 N·m, as simulate runs it): the state
        # is zero whatever the parameters, so its sensitivities start at zero
        from ..simulation.fast_path import start_state

        return start_state(params, float(f[0]), float(T[0])), False
    if steady_start:
        x0 = np.asarray(steady_state(params, float(f[0]), float(T[0])).x, float)
    else:
        x0 = np.asarray(x0, float).ravel()
        if x0.shape != (7,) or not np.all(np.isfinite(x0)):
            raise ParameterError(f"x0 must be 7 finite states {model.STATE_NAMES}")
    return x0, steady_start


def _solve(mod, note, fused, J, p, q, sig, x0, S0, t_eval, rtol, atol, kt):
    """``(Z, stats)`` of the augmented system: compiled (``mod``, Rodas4 with the exact
    Jacobian) or LSODA (``mod`` None; ``note``, when given, says why).

    On the compiled path ``atol`` is ``(atol of the states, typical parameter sizes)``: the
    absolute tolerance of ``S_ij`` is ``atol_i / scale_j`` (the state change of a typical
    parameter change to the state's tolerance).  The state's own ``atol_i`` per unit of the
    parameter (as LSODA has it) asks a sensitivity that starts at zero (a record from
    standstill) and grows by many orders (a leakage coefficient's, in Pa per m³/(s·√Pa))
    for an absolute accuracy it never needs: a one-step method then crawls through the
    non-smooth start (28 795 steps instead of 2 720 on a 2 s standstill start at rtol 1e-8).
    """
    if mod is not None:
        atol, scale = atol
        at = np.concatenate([atol, (atol[:, None] / scale[None, :]).ravel()])
        z0 = np.concatenate([x0, S0.ravel()])
        Z, stats = augmented.integrate(mod, p, q, sig, z0, t_eval, rtol, at, kt)
    else:
        Z, info = _integrate(fused, J, p, q, sig, x0, S0, t_eval, rtol, atol, kt)
        stats = {"method": "LSODA (odeint)", "nfev": int(info["nfe"][-1]),
                 "njev": int(info["nje"][-1]), "nsteps": int(info["nst"][-1])}  # fmt: skip
    stats["n_aug"] = 7 * (kt + 1)
    if note:
        stats["note"] = note
    return Z, stats


@lru_cache(maxsize=16)
def _kron_index(kt: int) -> tuple[np.ndarray, np.ndarray]:
    """Where ``kron(f_x, I_kt)`` puts ``f_x[a, b]`` in the augmented matrix: rows
    ``7 + a·kt + i``, columns ``7 + b·kt + i`` (flattened in ``(a, b, i)`` order)."""
    a, b, i = np.meshgrid(np.arange(7), np.arange(7), np.arange(kt), indexing="ij")
    return (7 + a * kt + i).ravel(), (7 + b * kt + i).ravel()


def iteration_matrix(fx: np.ndarray, kt: int) -> np.ndarray:
    """The block-diagonal iteration matrix ``diag(f_x, kron(f_x, I_kt))`` of the augmented
    system (state and ``kt`` sensitivity columns), set entry by entry: numpy's ``kron``
    took most of the time of LSODA's Jacobian calls.

    Examples
    --------
    >>> import numpy as np
    >>> fx = np.arange(49.0).reshape(7, 7)
    >>> M = iteration_matrix(fx, 3)
    >>> bool(np.array_equal(M[7:, 7:], np.kron(fx, np.eye(3)))), M.shape
    (True, (28, 28))
    """
    n_aug = 7 * (kt + 1)
    M = np.zeros((n_aug, n_aug))
    M[:7, :7] = fx
    if kt:
        rows, cols = _kron_index(kt)
        M[rows, cols] = np.repeat(np.asarray(fx, float).ravel(), kt)
    return M


def _integrate(fused, J, p, q, sig, x0, S0, t_eval, rtol, atol, kt):
    """Integrate state and sensitivities together (LSODA, block-diagonal iteration matrix)."""
    from scipy.integrate import odeint

    from ..simulation import fast_path as simulation

    def func(z, tt):
        zl = z.tolist()
        return fused(tt, zl[:7], sig(tt), q, zl[7:])

    def dfun(z, tt):
        # block-diagonal iteration matrix (the ∂(f_x S)/∂x coupling only affects how fast
        # the corrector converges, not what it converges to)
        return iteration_matrix(np.array(J(tt, z[:7].tolist(), sig(tt), p), float), kt)

    z0 = np.concatenate([x0, S0.ravel()])
    at = np.concatenate([atol, np.repeat(atol, kt)])
    kw = {}
    if sig.kinks.size and sig.kinks.size < 20000:
        kw["tcrit"] = sig.kinks
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with np.errstate(all="ignore"):
            try:
                Z, info = odeint(func, z0, t_eval, Dfun=dfun, rtol=rtol, atol=at,
                                 full_output=True, mxstep=200000, **kw)  # fmt: skip
            except (OverflowError, ZeroDivisionError, ValueError) as exc:
                why = f"sensitivity integration: the model is not finite ({exc})"
                simulation.solver_failure(why, float("nan"), x0)
    if info["message"] != "Integration successful." or not np.all(np.isfinite(Z)):
        reached = np.asarray(info["tcur"], float)
        t_last = float(np.max(reached)) if reached.size else 0.0
        last = max(int(np.searchsorted(t_eval, t_last, side="right")) - 1, 0)
        simulation.solver_failure("sensitivity integration: " + info["message"].strip(), t_last,
                         Z[last, :7])  # fmt: skip
    return Z, info


def _delay_column(bound, hx_row, hu, ht, sig, tl, xl, ul, p, pe, idx_del, tr, delay):
    """Sensitivity to the sensor delay."""
    m = len(tl)
    # y_meas(t) = y(t - d): ∂/∂d = -ẏ(t - d) (0 while the sensor holds the first sample)
    Fv = np.array(np.broadcast_arrays(*bound.rhs_vec(tl, xl, ul, p)), float)
    Hu = stack_lambdified(hu(tl, xl, ul, pe), (9, 2, m))
    Ht = np.array(np.broadcast_arrays(*ht(tl, xl, ul, pe), np.empty(m))[:-1], float)
    # ∂h/∂x one output at a time: the (9, 7, m) array is not formed
    fx_term = np.array([np.einsum("im,im->m", hx_row(o), Fv) for o in range(9)])
    ydot = fx_term + np.einsum("oim,im->om", Hu, _input_slopes(sig, tl)) + Ht
    col = -ydot[:, idx_del]
    col[:, tr - delay <= 0] = 0.0
    return col
