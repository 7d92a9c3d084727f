"""Fitting model parameters to a time-series record by simulation (output error).

Any set of scalar model parameters (dotted keys such as ``"hydraulic_motor.C_pm"`` or
``"effects.rotor_heating.gain"``) is fitted to a measured record by simulating the whole
trajectory and minimising the noise-weighted output error with
:func:`scipy.optimize.least_squares` (trust-region reflective, with bounds).  This is
the *output-error* approach: the model is never fed measured states and no derivative of
noisy data is ever taken.

Jacobian
    By default the Jacobian comes from **forward sensitivities of the symbolic model**: the
    generated ``∂f/∂θ`` and the state Jacobian ``∂f/∂x`` (:mod:`ifmdh_tf.codegen`) are
    integrated alongside the state,

        ẋ = f(t, x, u, θ),     Ṡ = ∂f/∂x · S + ∂f/∂θ,     S(0) = −(∂f/∂x)⁻¹ ∂f/∂θ,

    (a run starts at the steady state of its first sample, which moves with θ), and the
    output sensitivities are ``∂y/∂θ = ∂h/∂x · S + ∂h/∂θ``.  A sensor delay is not in the
    ODE: its sensitivity is ``−ẏ(t − delay)`` with ``ẏ = h_x f + h_u u̇ + h_t``.
    ``jac="fd"`` uses forward differences instead, with the step matched to a tight solver
    tolerance (an adaptive solver's default finite-difference step is far below the
    solver's own error, so its Jacobian comes out as noise or zero).

Uncertainty
    Covariance ``s²·(JᵀJ)⁻¹`` of the weighted problem (``s²`` the reduced chi-square, as
    lmfit's ``scale_covar``), standard errors, Wald confidence intervals, the correlation
    matrix.  Parameters that the record cannot separate (``|corr| > 0.95``) or a
    rank-deficient Jacobian raise an :class:`~ifmdh_tf.errors.IfmdhWarning`.  The
    uncertainty assumes white measurement noise and a correct model structure; with a
    structural misfit the residual is not white and the intervals are optimistic.

Noise weights
    Each channel is weighted by ``1/σ_c``.  Unless given, ``σ_c`` is estimated from the
    data by :func:`noise_level` (a robust second-difference estimate applied to the
    residual of the initial model), so channels in different units are comparable.

Examples
--------
>>> import numpy as np, pandas as pd, ifmdh_tf
>>> from ifmdh_tf import fit, synthetic
>>> truth = ifmdh_tf.presets.paper().replace({"hydraulic_motor.C_pm": 1.2e-12})
>>> rec = synthetic.record(truth, synthetic.case2_inputs(duration=4.0, rate=100.0), seed=1)
>>> res = fit.fit(rec, ifmdh_tf.presets.paper(), ["hydraulic_motor.C_pm"])
>>> abs(res.values["hydraulic_motor.C_pm"] / 1.2e-12 - 1) < 0.05
True
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import numpy as np
import pandas as pd

from . import codegen, data, model
from .effects import CATALOGUE
from .errors import DataError, IfmdhWarning, OperatingPointError, ParameterError, SimulationError

__all__ = [
    "fit",
    "FitResult",
    "sensitivities",
    "Sensitivities",
    "noise_level",
    "parameter_scale",
    "parameter_bounds",
    "nrmse",
]

_TRIM = 0.05  # fraction of second differences discarded by noise_level
# E[X² | |X| < z] for X ~ N(0, 1), z the two-sided (1 - _TRIM) quantile: 1 - 2zφ(z)/(1 - _TRIM)
_TRIM_Z = 1.959963984540054
_TRIM_FACTOR = 1.0 - 2 * _TRIM_Z * math.exp(-0.5 * _TRIM_Z**2) / math.sqrt(2 * math.pi) / (
    1 - _TRIM
)
_INT_KEYS = {"motor.phases", "motor.pole_pairs", "pump.z_p"}
DELAY_KEY = "effects.sensor_delay.delay"


# ---------------------------------------------------------------------------------------------
# small helpers
# ---------------------------------------------------------------------------------------------
def noise_level(x) -> float:
    """Robust estimate of the white-noise standard deviation of a sampled signal.

    The second difference ``Δ²x_k = x_{k+1} − 2x_k + x_{k−1}`` of white noise of standard
    deviation σ has standard deviation ``√6·σ``, while a smooth signal contributes almost
    nothing to it.  The estimate is the root-mean-square of ``Δ²x/√6`` after discarding
    the 5 % of samples farthest from the median (where the signal itself is not smooth:
    steps, kinks, fast transients), corrected for the trimming of a normal distribution.
    It is nearly as efficient as the plain RMS (relative standard error ≈ 1.04/√n against
    1.41/√n for a median-absolute-deviation estimate) and nearly as robust as the MAD to
    sparse non-smooth samples.

    Parameters
    ----------
    x : array_like
        Uniformly sampled signal (a residual or a measured channel).

    Returns
    -------
    float
        σ estimate, in the unit of ``x`` (a positive floor when ``x`` is exactly smooth or
        quantised).

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> t = np.linspace(0, 10, 20001)
    >>> x = 50 * np.sin(t) + rng.normal(0, 0.3, t.size)
    >>> round(noise_level(x), 2)
    0.3
    """
    x = np.asarray(x, float).ravel()
    if x.size < 5:
        raise DataError(f"noise estimate needs at least 5 samples, got {x.size}")
    d2 = np.diff(x, 2)
    dev = np.abs(d2 - np.median(d2))
    keep = dev <= np.quantile(dev, 1.0 - _TRIM)
    s = float(np.sqrt(np.mean(dev[keep] ** 2) / (6.0 * _TRIM_FACTOR)))
    if s <= 0:  # quantised or noise-free: fall back to the RMS of the second difference
        s = float(np.sqrt(np.mean(d2**2) / 6.0))
    floor = 1e-12 * (float(np.sqrt(np.mean(x**2))) + 1e-300)
    return max(s, floor)


def nrmse(y, yhat) -> float:
    """``‖y − ŷ‖₂ / ‖y − mean(y)‖₂`` (:ref:`json-diagnose`).

    0 for a perfect model, 1 for a model that only gets the mean right; ``inf`` for a
    constant channel that the model misses (0 if it matches it).

    Parameters
    ----------
    y : array_like
        Measured channel.
    yhat : array_like
        Simulated channel, same shape and unit.

    Returns
    -------
    float

    Examples
    --------
    >>> from ifmdh_tf.fit import nrmse
    >>> y = [1.0, 2.0, 3.0]
    >>> nrmse(y, y), nrmse(y, [2.0, 2.0, 2.0])      # perfect; predicts only the mean
    (0.0, 1.0)
    >>> round(nrmse(y, [1.1, 2.1, 3.1]), 4)           # 0.1·√3 / √2
    0.1225
    """
    y = np.asarray(y, float)
    yhat = np.asarray(yhat, float)
    den = float(np.linalg.norm(y - y.mean()))
    num = float(np.linalg.norm(y - yhat))
    return num / den if den > 0 else (0.0 if num == 0 else math.inf)


def _effect_of(key: str):
    parts = key.split(".")
    if parts[0] == "effects" and len(parts) == 3:
        if parts[1] not in CATALOGUE:
            raise ParameterError(f"unknown key '{key}': no effect '{parts[1]}' in the catalogue")
        spec = CATALOGUE[parts[1]]
        if parts[2] not in spec.param_names:
            raise ParameterError(
                f"unknown key '{key}'; effect '{parts[1]}' takes: {', '.join(spec.param_names)}"
            )
        return spec, spec.param(parts[2])
    return None, None


def _check_key(key: str) -> None:
    from .params import field_info

    if not isinstance(key, str):
        raise ParameterError(f"parameter keys must be dotted strings, got {key!r}")
    if key in _INT_KEYS:
        raise ParameterError(f"parameter '{key}' is an integer count and cannot be fitted")
    spec, _ = _effect_of(key)
    if spec is None:
        field_info(key)  # raises ParameterError for an unknown key
        if key not in model.PARAM_KEYS:
            raise ParameterError(f"parameter '{key}' is not a scalar of the model")


def parameter_scale(params, key: str) -> float:
    """Typical magnitude of a parameter, used to scale fits and sensitivities.

    Effect parameters use the catalogue's ``typical`` value; physical parameters their
    magnitude in ``params`` (1 when it is zero).

    Parameters
    ----------
    params : Params
    key : str
        Dotted parameter key.

    Returns
    -------
    float
        Positive scale, in the SI unit of ``key``.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.fit import parameter_scale
    >>> p = ifmdh_tf.presets.paper()
    >>> parameter_scale(p, "hydraulic_motor.C_pm")          # its value in the preset
    8.214e-13
    >>> parameter_scale(p, "effects.rotor_heating.gain")    # the catalogue's typical size
    0.2
    >>> p.motor.U_boost, parameter_scale(p, "motor.U_boost")  # zero in the preset: 1
    (0.0, 1.0)
    """
    spec, ep = _effect_of(key)
    if spec is not None:
        return float(ep.typical)
    v = abs(float(params.to_dict()[key]))
    return v if v > 0 else 1.0


_RULE_BOUNDS = {
    "nonnegative": (0.0, math.inf),
    "positive": (0.0, math.inf),
    "gt_minus_one": (-1.0, math.inf),
    "finite": (-math.inf, math.inf),
    "ratio": (1.0, math.inf),
    "efficiency": (0.0, 1.0),
}


def parameter_bounds(key: str) -> tuple[float, float]:
    """Physical bounds of a parameter from its validation rule (open ends nudged inside).

    Parameters
    ----------
    key : str
        Dotted parameter key (a physical parameter or ``effects.NAME.param``).

    Returns
    -------
    (float, float)
        ``(low, high)`` in the SI unit of ``key``; ±inf where the rule sets no limit.

    Raises
    ------
    ParameterError
        For an unknown key or an integer count (``motor.pole_pairs``), which cannot be
        fitted.

    Examples
    --------
    >>> from ifmdh_tf.fit import parameter_bounds
    >>> parameter_bounds("effects.coulomb_friction_pump.T_c")   # a friction torque is >= 0
    (0.0, inf)
    >>> parameter_bounds("reducer.efficiency")                 # 0 < η <= 1
    (1e-09, 1.0)
    >>> parameter_bounds("pump.C_wp")                          # a signed loss coefficient
    (-inf, inf)
    """
    from .params import field_info

    _check_key(key)
    rule = field_info(key)["rule"]
    lo, hi = _RULE_BOUNDS.get(rule, (-math.inf, math.inf))
    if rule == "gt_minus_one":
        lo = -1.0 + 1e-9
    elif rule == "efficiency":
        lo = 1e-9
    return lo, hi


def _current_value(params, key: str) -> float | None:
    flat = params.to_dict()
    if key in flat:
        return float(flat[key])
    return None


def _with_values(params, values: dict):
    """``params`` with dotted keys set (activating effects as needed)."""
    changes = {}
    for key, v in values.items():
        changes[key] = float(v)
        spec, _ = _effect_of(key)
        if spec is not None and params.effect(spec.name) is None:
            for p in spec.params:  # required parameters of a newly activated effect
                k2 = f"effects.{spec.name}.{p.name}"
                if k2 not in values and p.default is None:
                    changes[k2] = float(p.typical)
    return params.replace(changes)


# ---------------------------------------------------------------------------------------------
# forward sensitivities
# ---------------------------------------------------------------------------------------------
@lru_cache(maxsize=64)
def _generated(effects: tuple, maps: tuple, keys: tuple):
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
def _fused(effects: tuple, maps: tuple, keys: tuple, vspecs: tuple):
    """One generated scalar function for the augmented right-hand side.

    ``g(t, x, u, q, S) -> [f (7), f_x·S + f_θ (7·k, row-major)]`` where ``q`` is the
    parameter vector followed by the values of ``extra`` keys and of the variant overrides
    (``vspecs``: ``(main_key, override_keys)`` per variant column).  Sharing the common
    subexpressions of f, f_x and f_θ in one function is several times faster than calling
    them separately.
    """
    import sympy as sp

    code = codegen.compiled(effects, maps)
    m = code.model
    states = list(m.states)
    syms = [model.symbol(k) for k in keys]
    extra = tuple(k for k, s in zip(keys, syms, strict=True) if s not in code.param_syms)
    cols = [m.rhs.diff(s) for s in syms]
    vsyms = []
    for j, (vkey, okeys) in enumerate(vspecs):
        subs = {}
        for ok in okeys:
            v = sp.Symbol(f"_variant_{j}_{ok.split('.')[-1]}", real=True)
            subs[model.symbol(ok)] = v
            vsyms.append(v)
        cols.append(m.rhs.diff(model.symbol(vkey)).subs(subs))
    k = len(cols)
    S = sp.Matrix(7, k, lambda i, j: sp.Symbol(f"_S_{i}_{j}", real=True))
    rhs = list(m.rhs)
    if k:
        rhs += list(m.rhs.jacobian(states) * S + sp.Matrix.hstack(*cols))
    args = [m.t, states, list(m.inputs),
            list(code.param_syms) + [model.symbol(e) for e in extra] + vsyms, list(S)]  # fmt: skip
    return codegen.lambdify(args, rhs, vectorised=False), extra


def _stack(nested, shape) -> np.ndarray:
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
        SI outputs (:data:`~ifmdh_tf.model.OUTPUT_NAMES`) as the sensors read them.
    dy : ndarray, shape (9, n, k)
        ``∂y/∂θ`` per SI unit of each parameter.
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
    dy: np.ndarray
    x: np.ndarray
    dx: np.ndarray
    stats: dict

    def channel(self, ch: str):
        """``(y, dy)`` of a data-file channel in its file unit: shapes (n,), (n, k)."""
        if ch not in model.CHANNELS:
            raise DataError(f"unknown channel '{ch}'; channels: {', '.join(model.CHANNELS)}")
        name, fac = model.CHANNELS[ch]
        i = model.OUTPUT_NAMES.index(name)
        return self.y[i] * fac, self.dy[i] * fac


def sensitivities(params, inputs: pd.DataFrame, keys, *, variants=(), x0=None,
                  rtol: float = 1e-6, atol=None) -> Sensitivities:  # fmt: skip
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
        score test of :mod:`ifmdh_tf.diagnose`).
    x0 : array_like, optional
        Initial state; default the steady state of the first sample (whose sensitivity
        ``−f_x⁻¹ f_θ`` is then the initial sensitivity).
    rtol : float
        Relative tolerance of the augmented integration (the sensitivities are part of the
        error control; 1e-6 gives them to about 1e-4 relative).
    atol : array_like, optional
        Absolute tolerance per state (also used for the sensitivity of that state).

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
    from scipy.integrate import odeint

    from . import simulation
    from .steady import steady_state

    keys = tuple(keys)
    for k in keys:
        _check_key(k)
        spec, _ = _effect_of(k)
        if spec is not None and params.effect(spec.name) is None:
            raise ParameterError(
                f"effect '{spec.name}' is not active in the parameter set, so '{k}' has no "
                f"sensitivity; activate it (e.g. params.with_effect('{spec.name}', "
                f"{spec.main}=0.0)) to differentiate at its neutral value"
            )
    if len(set(keys)) != len(keys):
        raise ParameterError(f"parameter listed twice in {list(keys)}")
    t, f, T = data.input_arrays(inputs)
    tr = t - t[0]
    sig = simulation.InputSignal(tr, f, T)
    bound = codegen.bind(params)
    flat = params.to_dict()
    ode_keys = tuple(k for k in keys if k != DELAY_KEY)
    code, extra, fth_g, hth_g, hx_g, hu_g, ht_g = _generated(
        bound.code.effects, bound.code.maps, ode_keys
    )
    p = list(bound.p)
    pe = p + [float(flat[k]) if k in flat else 0.0 for k in extra]
    hth, hx, hu, ht = (bound.bind_function(g, vectorised=True) for g in (hth_g, hx_g, hu_g, ht_g))
    J = bound.jac_x

    # variant columns: (override keys, vectorised ∂h/∂θ, parameter vector for ∂h/∂θ)
    var_cols = []
    vspecs = []
    q_over: list = []
    for item in variants:
        try:
            vkey, over = item
            over = dict(over)
        except (TypeError, ValueError):
            raise ParameterError(f"a variant must be (key, {{key: value}}), got {item!r}") from None
        spec, ep = _effect_of(vkey)
        if spec is None or ep.name != spec.main:
            raise ParameterError(f"variant '{vkey}' must be the main parameter of an effect")
        eff = params.effect(spec.name)
        if eff is None or eff[spec.main] != ep.neutral:
            raise ParameterError(
                f"variant '{vkey}' needs effect '{spec.name}' active at its neutral value"
            )
        if vkey == DELAY_KEY:
            raise ParameterError("sensor_delay has no shape parameter to vary")
        _, vextra, _vfth, vhth, *_ = _generated(bound.code.effects, bound.code.maps, (vkey,))
        pv = list(p) + [0.0] * len(vextra)
        okeys = tuple(sorted(over))
        for ok in okeys:
            s2, _ = _effect_of(ok)
            if s2 is None or s2.name != spec.name or ok not in code.param_keys:
                raise ParameterError(
                    f"variant override '{ok}' must be a parameter of effect '{spec.name}'"
                )
            pv[code.param_keys.index(ok)] = float(over[ok])
            q_over.append(float(over[ok]))
        vspecs.append((vkey, okeys))
        var_cols.append((bound.bind_function(vhth, vectorised=True), pv))
    k = len(ode_keys)
    kv = len(var_cols)
    kt = k + kv
    fused, _extra = _fused(bound.code.effects, bound.code.maps, ode_keys, tuple(vspecs))
    fused = bound.bind_function(fused, vectorised=False)
    q = pe + q_over

    steady_start = x0 is None
    if steady_start:
        x0 = np.asarray(steady_state(params, float(f[0]), float(T[0])).x, float)
    else:
        x0 = np.asarray(x0, float).ravel()
        if x0.shape != (7,) or not np.all(np.isfinite(x0)):
            raise ParameterError(f"x0 must be 7 finite states {model.STATE_NAMES}")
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
    n_aug = 7 * (kt + 1)
    eye_k = np.eye(kt)

    def func(z, tt):
        zl = z.tolist()
        return fused(tt, zl[:7], sig(tt), q, zl[7:])

    def dfun(z, tt):
        # block-diagonal iteration matrix (the ∂(f_x S)/∂x coupling only affects how fast
        # the corrector converges, not what it converges to)
        fx = np.array(J(tt, z[:7].tolist(), sig(tt), p))
        M = np.zeros((n_aug, n_aug))
        M[:7, :7] = fx
        if kt:
            M[7:, 7:] = np.kron(fx, eye_k)
        return M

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
    m = t_eval.size
    X = Z[:, :7].T.copy()
    S = Z[:, 7:].reshape(m, 7, kt).transpose(1, 0, 2)  # (7, m, kt)
    U = sig.vector(t_eval)
    tl, xl, ul = t_eval, list(X), list(U)
    Y = bound.outputs(tl, X, U)
    Hx = _stack(hx(tl, xl, ul, pe), (9, 7, m))
    dY = np.einsum("oim,imk->omk", Hx, S)
    if k:
        dY[:, :, :k] += _stack(hth(tl, xl, ul, pe), (9, k, m)).transpose(0, 2, 1)
    for j, (vh, pv) in enumerate(var_cols):
        dY[:, :, k + j] += _stack(vh(tl, xl, ul, pv), (9, 1, m))[:, 0, :]
    stats = {"nfev": int(info["nfe"][-1]), "njev": int(info["nje"][-1]),
             "nsteps": int(info["nst"][-1]), "n_aug": n_aug}  # fmt: skip

    idx_now = np.searchsorted(t_eval, tr)
    idx_del = np.searchsorted(t_eval, np.clip(tr - delay, 0.0, None)) if delay > 0 else idx_now
    cols = []
    for key in keys:
        if key == DELAY_KEY:
            # y_meas(t) = y(t - d): ∂/∂d = -ẏ(t - d) (0 while the sensor holds the first sample)
            Fv = np.array(np.broadcast_arrays(*bound.rhs_vec(tl, xl, ul, p)), float)
            Hu = _stack(hu(tl, xl, ul, pe), (9, 2, m))
            Ht = np.array(np.broadcast_arrays(*ht(tl, xl, ul, pe), np.empty(m))[:-1], float)
            ydot = (
                np.einsum("oim,im->om", Hx, Fv)
                + np.einsum("oim,im->om", Hu, _input_slopes(sig, tl))
                + Ht
            )
            col = -ydot[:, idx_del]
            col[:, tr - delay <= 0] = 0.0
            cols.append(col)
        else:
            cols.append(dY[:, idx_del, ode_keys.index(key)])
    for j in range(kv):
        cols.append(dY[:, idx_del, k + j])
    dy = np.stack(cols, axis=2) if cols else np.zeros((9, t.size, 0))
    labels = keys + tuple(f"{vk}@" + ",".join(f"{ok.split('.')[-1]}={v:g}" for ok, v in
                                              dict(ov).items()) for vk, ov in variants)  # fmt: skip
    return Sensitivities(
        t=t,
        keys=labels,
        y=Y[:, idx_del],
        dy=dy,
        x=X[:, idx_now],
        dx=S[:, idx_now, :],
        stats=stats,
    )


# ---------------------------------------------------------------------------------------------
# the fit
# ---------------------------------------------------------------------------------------------
class FitResult:
    """Result of :func:`fit`.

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
    >>> p = ifmdh_tf.presets.paper()
    >>> truth = p.replace({"hydraulic_motor.C_pm": 1.2e-12})
    >>> rec = synthetic.record(truth, synthetic.case2_inputs(duration=2.0, rate=50.0), seed=1)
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

    def __init__(self, **kw):
        self.__dict__.update(kw)
        self._sims: dict = {}

    def _sim(self, which):
        if which not in self._sims:
            from .simulation import simulate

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
        from .plotting import plot_records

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


def _channels_of(df, channels):
    present = data.output_columns(df)
    if channels is None:
        channels = present
    channels = list(channels)
    if not channels:
        raise DataError("the record has no output channel to fit (e.g. n_T_rpm, p_MPa)")
    for c in channels:
        if c not in model.CHANNELS:
            raise DataError(f"unknown channel '{c}'; channels: {', '.join(model.CHANNELS)}")
        if c not in df:
            raise DataError(f"channel '{c}' is not in the record (it has: {', '.join(present)})")
    return channels


def _simulate_channels(params, df, channels, rtol, x0):
    from . import simulation

    res = simulation.run(params, df, rtol=rtol, x0=x0)
    ch = res.channels()
    return np.array([ch[c] for c in channels])


def fit(data_df: pd.DataFrame, params, keys, *, initial: dict | None = None,
        bounds: dict | None = None, channels=None, noise: dict | None = None,
        jac: str = "sensitivity", rtol: float | None = None, jac_rtol: float | None = None,
        diff_step: float | None = None, max_nfev: int = 40, x0=None, xtol: float = 1e-6,
        ftol: float = 1e-8, warn: bool = True, whiten: dict | None = None,
        ) -> FitResult:  # fmt: skip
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
    >>> truth = ifmdh_tf.presets.paper().with_effect("coulomb_friction_pump", T_c=4.0)
    >>> rec = synthetic.record(truth, synthetic.case1_inputs(duration=4.0, rate=100.0), seed=2)
    >>> res = fit.fit(rec, ifmdh_tf.presets.paper(), ["effects.coulomb_friction_pump.T_c"])
    >>> abs(res.values["effects.coulomb_friction_pump.T_c"] - 4.0) < 0.2
    True
    """
    from scipy.optimize import least_squares

    from .params import Params

    if not isinstance(params, Params):
        raise ParameterError(f"params must be a Params set, got {type(params).__name__}")
    df = data.validate(data_df, need_time=True, need_inputs=True, where="record")
    channels = _channels_of(df, channels)
    if isinstance(keys, str):
        keys = [keys]
    keys = tuple(keys)
    if not keys:
        raise ParameterError("no parameter to fit")
    if len(set(keys)) != len(keys):
        raise ParameterError(f"parameter listed twice in {list(keys)}")
    for k in keys:
        _check_key(k)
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

    # starting point, scales, bounds
    initial = dict(initial or {})
    unknown = sorted(set(initial) - set(keys))
    if unknown:
        raise ParameterError(f"initial value for '{unknown[0]}', which is not being fitted")
    start = {}
    for k in keys:
        if k in initial:
            start[k] = float(initial[k])
            continue
        v = _current_value(params, k)
        if v is None:
            spec, ep = _effect_of(k)
            v = (
                ep.neutral
                if ep.name == spec.main
                else (ep.default if ep.default is not None else ep.typical)
            )
        start[k] = float(v)
    base = _with_values(params, start)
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
    th0 = np.array([start[k] for k in keys])
    th0 = np.clip(th0, lo, hi)
    # strictly positive rules: keep strictly inside
    for i, k in enumerate(keys):
        if lo[i] == 0.0 and parameter_bounds(k)[0] == 0.0 and _rule(k) == "positive":
            lo[i] = 1e-9 * scales[i]
            th0[i] = max(th0[i], lo[i])

    y_meas = np.array([df[c].to_numpy(float) for c in channels])
    n_s = y_meas.shape[1]
    if n_s < 5:
        raise DataError(f"record has {n_s} samples; a fit needs at least 5")

    def params_at(theta):
        return _with_values(base, dict(zip(keys, (float(v) for v in theta), strict=True)))

    # noise weights
    y_init = None
    if noise is None:
        y_init = _simulate_channels(base, df, channels, rtol, x0)
        sigma = np.array([noise_level(y_meas[i] - y_init[i]) for i in range(len(channels))])
    else:
        missing = [c for c in channels if c not in noise]
        if missing:
            raise ParameterError(f"noise level for channel '{missing[0]}' not given")
        sigma = np.array([float(noise[c]) for c in channels])
        if not np.all(np.isfinite(sigma) & (sigma > 0)):
            raise ParameterError("noise levels must be positive and finite")
    w = 1.0 / sigma[:, None]

    cache: dict = {}

    failed: list = []

    def residual(z):
        key = z.tobytes()
        if key not in cache:
            try:
                ys = _simulate_channels(params_at(z * scales), df, channels, rtol, x0)
            except (OperatingPointError, SimulationError) as exc:
                if not cache_first:
                    raise
                # a trial point where the model has no steady state or the solver fails:
                # a huge residual makes the trust region reject the step and shrink
                failed.append(f"{dict(zip(keys, (z * scales).tolist(), strict=True))}: {exc}")
                return np.full(y_meas.size, 1e6)
            cache.clear()
            cache[key] = _whitened((y_meas - ys) * w, channels, whiten).ravel()
            cache_first.append(True)
        return cache[key]

    cache_first: list = []

    def jacobian(z):
        s = sensitivities(params_at(z * scales), df, keys, x0=x0, rtol=jac_rtol)
        cols = [s.channel(c)[1] * w[i, 0] for i, c in enumerate(channels)]  # (n, k) each
        if whiten:
            cols = [whiten[c](col) if c in whiten else col for c, col in zip(channels, cols, strict=True)]
        Jm = -np.concatenate(cols, axis=0)
        return Jm * scales[None, :]

    z0 = th0 / scales
    zl, zh = lo / scales, hi / scales
    # start strictly inside: the trust-region-reflective scaling makes steps from a point
    # on a bound vanishingly small (least_squares then stops where it started)
    margin = np.minimum(1e-2, 0.25 * (zh - zl))
    z0 = np.clip(z0, zl + margin, zh - margin)
    opts = dict(bounds=(zl, zh), method="trf", x_scale=1.0, max_nfev=max_nfev,
                ftol=ftol, xtol=xtol, gtol=1e-10)  # fmt: skip
    with np.errstate(all="ignore"):
        if jac == "sensitivity":
            sol = least_squares(residual, z0, jac=jacobian, **opts)
        else:
            sol = least_squares(residual, z0, jac="2-point", diff_step=diff_step, **opts)
    z = sol.x
    theta = z * scales
    fitted = params_at(theta)
    r = residual(z)
    Jz = jacobian(z) if jac == "sensitivity" else np.asarray(sol.jac)
    N = r.size
    k = len(keys)
    chi2 = float(r @ r)
    redchi = chi2 / max(N - k, 1)
    cov_z, notes = _covariance(Jz, keys)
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
    if warn:
        for msg in notes:
            warnings.warn(msg, IfmdhWarning, stacklevel=2)
    y_fit = _simulate_channels(fitted, df, channels, rtol, x0) if whiten else (
        y_meas - r.reshape(len(channels), n_s) / w
    )
    if y_init is None:
        y_init = _simulate_channels(base, df, channels, rtol, x0)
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
        failed_trials=failed,
        jacobian=Jz,
    )


def _whitened(rw: np.ndarray, channels, whiten) -> np.ndarray:
    """Apply each channel's whitening filter to its row of the weighted residual."""
    if not whiten:
        return rw
    return np.array([whiten[c](rw[i]) if c in whiten else rw[i] for i, c in enumerate(channels)])


def _rule(key: str) -> str:
    from .params import field_info

    return field_info(key)["rule"]


def _covariance(Jz: np.ndarray, keys) -> tuple[np.ndarray, list]:
    """(JᵀJ)⁻¹ with a rank check; notes on rank deficiency."""
    notes: list = []
    k = Jz.shape[1]
    norms = np.linalg.norm(Jz, axis=0)
    zero = norms == 0
    for i in np.flatnonzero(zero):
        notes.append(f"the record carries no information on '{keys[i]}' (zero sensitivity)")
    Jn = Jz / np.where(zero, 1.0, norms)
    sv = np.linalg.svd(Jn, compute_uv=False)
    tol = max(Jn.shape) * np.finfo(float).eps * 1e3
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
        _, _, vt = np.linalg.svd(Jn)
        null = vt[rank:]
        bad = np.any(np.abs(null) > 1e-6, axis=0) if null.size else np.zeros(k, bool)
        d[bad | zero] = np.inf
        inv = inv.copy()
        inv[np.diag_indices(k)] = d
    else:
        inv = np.linalg.inv(JtJ)
    scale = 1.0 / np.where(zero, 1.0, norms)
    return inv * np.outer(scale, scale), notes
