"""Refit stage: a story fitted in full by output-error trajectory fitting, and judged.

Each story (the declared parameters alone, a catalogue effect jointly with what the model
already holds, or a single nominal parameter) is refitted with :func:`ifmdh_tf.fit.fit`
on the whitened residual (the coloured-noise model of the noise stage) from the score
test's one-step estimate, and scored by its ΔBIC against the model it extends
(``χ²_before − χ²_after − k·ln N``, χ² of the whitened residual).  BIC rather than AIC:
with 10⁴-10⁵ residuals AIC's penalty of 2 per parameter picks spurious extras.

A fitted effect parameter at or near a bound of its range (a rotor-heating time constant
at its floor, an air-compliance pressure scale at its ceiling) is *pinned*: the story is
then no longer the effect but whatever it degenerates into, and :func:`pinned` names it.

An accepted story is refitted once more under the noise model of its own residual
(:func:`reweighted`, one pass of iteratively reweighted least squares).
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import IfmdhError, IfmdhWarning
from ..fit import parameter_bounds, parameter_scale
from ..physics.effects import spec_of
from .detect import smooth_order
from .noise import estimate_noise
from .stories import MIMICS, fitted_parameters, shape_bounds

__all__ = ["Story", "refit", "reweighted", "noise_of", "chi2_of", "effect_start", "pinned",
           "PIN_MARGIN", "fitted_estimates", "delay_profile", "DELAY_PROFILE"]  # fmt: skip

#: a shape parameter within this factor of a bound of its range is "at the bound"
PIN_MARGIN = 1.5
#: the sensor delay's start is the best of a profile over delays [s]: (step, largest)
DELAY_PROFILE = (5e-4, 0.15)


@dataclass
class Story:
    """A refitted story.

    Attributes
    ----------
    name : str
        ``"parameters"``, an effect name, or ``"parameter:KEY"``.
    keys : tuple of str
        Every key fitted (the null model's own keys included).
    fit : FitResult
    dbic : float
        ΔBIC against the model it extends (> 0: the story is worth its parameters).
    notes : list of str
    bounds : dict
        The bounds the fit was given (key -> (lo, hi)), for a later refit.
    """

    name: str
    keys: tuple
    fit: Any  # a FitResult
    dbic: float
    notes: list = field(default_factory=list)
    bounds: dict = field(default_factory=dict)

    @property
    def chi2(self) -> float:
        return float(self.fit.chi2)

    @property
    def params(self):
        return self.fit.params


def refit(name, df, start, keys, noise, *, chi2_before, init=None, bounds=None, rtol,
          sens_rtol, max_nfev, k_new=None, ftol=1e-6) -> Story | None:  # fmt: skip
    """Fit ``keys`` from ``start`` on the whitened record; None (and no error) on failure."""
    from ..fit import fit

    channels = list(noise.channels)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", IfmdhWarning)
            fr = fit(df, start, tuple(keys), initial=init or None, bounds=bounds or None,
                     channels=channels, noise=noise.sigma, whiten=noise.whiten, rtol=rtol,
                     jac_rtol=sens_rtol, max_nfev=max_nfev, xtol=1e-4, ftol=ftol,
                     warn=False)  # fmt: skip
    except IfmdhError:
        return None
    # the fit keeps its validated copy of the record; the set-up's record, already validated,
    # holds the same numbers, so a dozen stories do not keep a dozen copies of a long record
    fr.data = df
    k = len(keys) if k_new is None else k_new
    dbic = chi2_before - float(fr.chi2) - k * math.log(fr.n)
    return Story(name=name, keys=tuple(keys), fit=fr, dbic=dbic, notes=list(fr.warnings),
                 bounds=dict(bounds or {}))  # fmt: skip


def effect_start(effect, entry, params, duration, profile=None) -> tuple[dict, dict]:
    """Starting values and bounds of an effect's fitted keys from its ranking entry; for the
    sensor delay, with ``profile = (df, start, noise, rtol)``, the best delay of
    :func:`delay_profile` instead."""
    init, bnds = _entry_start(effect, entry, params, duration)
    key = "effects.sensor_delay.delay"
    if effect == "sensor_delay" and profile is not None:
        d = delay_profile(*profile, bounds=bnds[key])
        init[key] = init[key] if d is None else d
    return init, bnds


def delay_profile(df, start, noise, rtol, *, bounds) -> float | None:
    """The sensor delay [s] that minimises the whitened χ² of ``df`` with everything else at
    ``start``, over a grid within ``bounds`` (:data:`DELAY_PROFILE`); None when the model
    cannot be simulated.

    A delay only shifts the outputs, so one simulation gives every grid point (linear
    interpolation between the samples).  The refit starts there: beside a lightly damped mode
    the χ² has minima about a period of the mode apart, and the score test's one-step
    estimate of the delay (from secants on a coarse grid) can start the fit in the wrong one
    (a true 19.5 ms fitted as 47.4 ms beside the 26.8 Hz load-coupling mode).
    """
    from ..simulation.fast_path import simulate

    step, largest = DELAY_PROFILE
    grid = np.arange(max(bounds[0], 0.0), min(bounds[1], largest) + 0.5 * step, step)
    try:
        sim = simulate(start, df, rtol=rtol)
    except IfmdhError:
        return None
    if grid.size < 2:
        return None
    t = df["time_s"].to_numpy(float)
    cost = np.zeros(grid.size)
    for c, m in noise.channels.items():
        wy = m.whiten(df[c].to_numpy(float) / m.sigma)  # whitening is linear: w(y - s) = ...
        s = sim[c].to_numpy(float) / m.sigma
        for j in range(0, grid.size, 64):  # 64 delays at a time: bounded memory
            shifted = np.column_stack([np.interp(t - d, t, s) for d in grid[j : j + 64]])
            r = wy[:, None] - m.whiten(shifted)
            cost[j : j + 64] += np.einsum("ij,ij->j", r, r)
    return float(grid[int(np.argmin(cost))])


def _entry_start(effect, entry, params, duration) -> tuple[dict, dict]:
    spec = spec_of(effect)
    sb = shape_bounds(duration)
    init, bnds = {}, {}
    for pname in fitted_parameters(effect):
        key = f"effects.{effect}.{pname}"
        v = float(entry["parameters"][pname])
        lo, hi = sb.get(key, parameter_bounds(key))
        if pname == spec.main:
            typ = parameter_scale(params, key)
            hi, lo = min(hi, 1e3 * typ), max(lo, -1e3 * typ)
            if not math.isfinite(v) or v <= lo or v >= hi:
                v = 0.1 * typ if lo < 0.1 * typ < hi else 0.5 * (lo + hi)
        init[key] = min(max(v, lo + 1e-6 * (hi - lo)), hi - 1e-6 * (hi - lo))
        bnds[key] = (lo, hi)
    return init, bnds


def pinned(effect, values: dict, duration: float) -> list:
    """Shape parameters of ``effect`` at a bound: ``[(key, side, mimicked key or None)]``."""
    out = []
    sb = shape_bounds(duration)
    for pname in fitted_parameters(effect)[1:]:
        key = f"effects.{effect}.{pname}"
        lo, hi = sb.get(key, parameter_bounds(key))
        v = float(values[pname])
        side = None
        if lo > 0 and v <= lo * PIN_MARGIN:
            side = "low"
        elif math.isfinite(hi) and v >= hi / PIN_MARGIN:
            side = "high"
        if side:
            out.append((key, side, MIMICS.get((effect, pname, side))))
    return out


def noise_of(su, resid, noise):
    """The noise stage on a residual of the set-up ``su``'s fit part (``noise``: given σ)."""
    K = smooth_order(len(su.fit_df), su.duration)
    return estimate_noise(resid, K, su.dt, given=noise, keep=su.keep_fit)


def chi2_of(noise, resid) -> float:
    """χ² of the whitened residual under the noise model."""
    rw = noise.weighted(resid)
    return float(rw @ rw)


def reweighted(su, m, st, opts):
    """An accepted story refitted under the noise model of its own residual.

    Each story is fitted with the noise model of the model it extends; once it is in,
    the residual's noise model changes (the nominal residual's error had inflated some
    channels' σ), and the fit weighted by the old model can leave a smooth error on a
    channel that the new weights then see.  One more pass (iteratively reweighted least
    squares) fits the story where its final check looks.  Returns ``(story, resid,
    noise)``; the story keeps its ΔBIC (the selection's figure) and takes the new values.
    """
    resid = m.resid(st.params)
    noise = noise_of(su, resid, su.noise_given)
    if su.noise_given is not None:
        return st, resid, noise
    before = chi2_of(noise, resid)
    again = refit(st.name, su.fit_df, st.params, st.keys, noise, chi2_before=before,
                  init=dict(st.fit.values), bounds=st.bounds or None, **opts)  # fmt: skip
    if again is None or not again.chi2 < before:
        return st, resid, noise
    new_notes = [n for n in again.notes if n not in st.notes]
    st = dataclasses.replace(st, fit=again.fit, notes=st.notes + new_notes)
    resid = m.resid(st.params)
    return st, resid, noise_of(su, resid, su.noise_given)


def fitted_estimates(added: list, null: Story | None) -> dict:
    """Every key fitted in the story a record supports, ``key -> (value, stderr)``: the last
    effect ``added`` (its fit holds the declared parameters and every effect's fitted
    parameters jointly), else the declared parameters refitted alone (``null``) - whatever
    the verdict, so a record consistent with the nominal model still carries its estimate."""
    st = added[-1] if added else null
    if st is None:
        return {}
    return {k: (float(st.fit.values[k]), float(st.fit.stderr[k])) for k in st.keys}
