"""Set-up of a fitting problem: keys, scales, bounds, noise levels, channels.

The helpers that turn dotted parameter keys into a well-posed least-squares problem
(validation of keys, typical scales, physical bounds, starting values), the robust
white-noise estimate and the nrmse.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import DataError, ParameterError
from ..physics import model
from ..physics.effects import CATALOGUE
from ..simulation import data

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


def effect_of(key: str):
    """``(spec, param)`` of an effect-parameter key, else ``(None, None)``.

    ``spec.name`` is the effect *key* (``NAME.CHANNEL`` for a per-channel effect,
    ``NAME.EQUATION`` for a per-equation one).
    """
    import dataclasses

    parts = key.split(".")
    if parts[0] == "effects" and len(parts) in (3, 4):
        if parts[1] not in CATALOGUE:
            raise ParameterError(f"unknown key '{key}': no effect '{parts[1]}' in the catalogue")
        spec = CATALOGUE[parts[1]]
        if bool(spec.per) != (len(parts) == 4):
            form = f"effects.NAME.{spec.per.upper()}.PARAM" if spec.per else "effects.NAME.PARAM"
            raise ParameterError(f"unknown key '{key}'; effect '{parts[1]}' takes {form}")
        if len(parts) == 4:
            if parts[2] not in spec.instances:
                what = "an output channel" if spec.per == "channel" else "a balance equation"
                raise ParameterError(f"unknown key '{key}': '{parts[2]}' is not {what}")
            spec = dataclasses.replace(spec, name=f"{parts[1]}.{parts[2]}")
        if parts[-1] not in spec.param_names:
            raise ParameterError(
                f"unknown key '{key}'; effect '{parts[1]}' takes: {', '.join(spec.param_names)}"
            )
        return spec, spec.param(parts[-1])
    return None, None


def check_key(key: str) -> None:
    from ..parameters.params import field_info

    if not isinstance(key, str):
        raise ParameterError(f"parameter keys must be dotted strings, got {key!r}")
    if key in _INT_KEYS:
        raise ParameterError(f"parameter '{key}' is an integer count and cannot be fitted")
    spec, _ = effect_of(key)
    if spec is None:
        field_info(key)  # raises ParameterError for an unknown key
        if key not in model.PARAM_KEYS:
            raise ParameterError(f"parameter '{key}' is not a scalar of the model")


def parameter_scale(params, key: str) -> float:
    """Typical magnitude of a parameter, used to scale fits and sensitivities.

    Effect parameters use the catalogue's ``typical`` value, except a user term's
    (``extra_term``), whose coefficients' sizes depend on the equation (N·m or m³/s): its
    magnitude in ``params`` when it is active and not zero; physical parameters their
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
    spec, ep = effect_of(key)
    if spec is not None:
        v = current_value(params, key) if spec.user_term else None
        return abs(v) if v else float(ep.typical)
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
    from ..parameters.params import field_info

    check_key(key)
    rule = field_info(key)["rule"]
    lo, hi = _RULE_BOUNDS.get(rule, (-math.inf, math.inf))
    if rule == "gt_minus_one":
        lo = -1.0 + 1e-9
    elif rule == "efficiency":
        lo = 1e-9
    return lo, hi


def current_value(params, key: str) -> float | None:
    flat = params.to_dict()
    if key in flat:
        return float(flat[key])
    return None


def with_values(params, values: dict):
    """``params`` with dotted keys set (activating effects as needed)."""
    changes = {}
    for key, v in values.items():
        changes[key] = float(v)
        spec, _ = effect_of(key)
        if spec is not None and params.effect(spec.name) is None:
            for p in spec.params:  # required parameters of a newly activated effect
                k2 = f"effects.{spec.name}.{p.name}"
                if k2 not in values and p.default is None:
                    changes[k2] = float(p.typical)
    return params.replace(changes)


def channels_of(df, channels):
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


def simulate_channels(params, df, channels, rtol, x0):
    from ..simulation import fast_path as simulation

    res = simulation.run(params, df, rtol=rtol, x0=x0)
    ch = res.channels()
    return np.array([ch[c] for c in channels])


def key_rule(key: str) -> str:
    from ..parameters.params import field_info

    return field_info(key)["rule"]
