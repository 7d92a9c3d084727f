"""The discrepancy workflow: find where model and measurement disagree, name the missing
effect, add it and show the gap shrink (MODEL.md §7-8).

:func:`diagnose` takes a measured record and the nominal parameter set and returns a
:class:`DiagnosisReport`.  The steps, and the statistic behind each decision:

1. **Nominal residual.**  The nominal model is simulated on the record's inputs (output
   error: whole trajectories, never derivatives of noisy data) and the residual
   ``r_c = y_c − ŷ_c`` is formed per channel.

2. **Noise level from the data.**  ``σ_c`` is estimated from the residual's second
   differences, trimmed of its 5 % most extreme samples (:func:`ifmdh_tf.fit.noise_level`): a
   high-pass estimate that systematic, slowly varying model errors hardly touch.

3. **Is there a discrepancy?**  Two generic statistics per channel, both calibrated for
   white noise:

   * the *noise-floor ratio* ``ρ_c = mean(r_c²)/σ_c²`` (1 for pure noise), as
     ``z_c = ln(ρ_c)·√n / 1.50`` (the 1.50 accounts for the sampling error of σ_c,
     measured by Monte Carlo; the log removes the skew of a ratio), compared with the
     one-sided normal quantile at ``alpha`` / number of channels;
   * a *penalised improvement*: the residual's leading ``K`` cosine (DCT-II) components up
     to ``f_c = 2 Hz`` are the best smooth correction of the record; its improvement
     ``Σ_{k<K} d_k²`` (for K = 1, 2, 4, …) must beat both the BIC penalty ``K·ln n`` and the
     Bonferroni χ²_K quantile.  For white noise the ``d_k`` are independent N(0, 1), so this
     is a χ² statistic with a BIC penalty - it does not fire on noise of any distribution
     unless σ is badly underestimated.

   ``alpha`` (default 1 %) is split between the two statistics and over the channels.

   A channel disagrees when both fire (whiteness or variance alone false-alarms on clean
   data, e.g. when σ is slightly underestimated).  Independently, the *targeted* path:
   a candidate's score test (step 5) beyond its Bonferroni bound **and** a positive ΔBIC
   of its full refit (step 6).  ``significant`` is the generic or the targeted verdict.
   ``regions`` are the time windows where the low-pass residual leaves its ±4σ null band.

4. **Recalibration (optional).**  A small declared set of nominal parameters
   (``recalibrate=["hydraulic_motor.C_pm", ...]``) is re-fitted first, so a mis-calibrated
   value is not mistaken for a missing effect; the candidates are then fitted jointly with
   it and tested against the recalibrated model.

5. **Rank every catalogue effect cheaply** with a Lagrange-multiplier (score) test: the
   output sensitivities ``s = ∂y/∂θ`` at θ = 0 (each effect active with its main parameter
   at its neutral value; forward sensitivities of the symbolic model, one integration for
   all effects) give ``LM = (sᵀr)²/(sᵀs)`` on the noise-weighted residual (after
   projecting out the recalibrated parameters), χ²₁ under "no such effect"; one-sided for
   effects whose size cannot be negative.  Effects with a shape parameter (air
   compliance ``P_air``, rotor heating ``tau``) are tested on a grid of it (sup-score).
   ``LM − k·ln N`` approximates the ΔBIC of the effect, and the one-step estimate
   ``sᵀr/(sᵀs)`` its size.  Candidates whose weighted sensitivity vectors have
   ``|corr| > 0.95`` are flagged as collinear with each other in the ranking, and they are
   refitted together so the data (not the order) decide between them.

6. **Refit the top candidates** by output-error trajectory fitting
   (:func:`ifmdh_tf.fit.fit`, analytic sensitivities) from the one-step estimate, and score
   each with BIC (``χ² + k·ln N`` with the noise levels of step 2): ``ΔBIC`` against the
   null model is the ranking ``score`` of a refitted candidate.  BIC rather than AIC
   because with 10⁴-10⁵ residuals AIC's penalty of 2 per parameter picks spurious
   extras; BIC is consistent.

7. **Name, add, re-simulate.**  The best candidate with ``ΔBIC > 0`` is ``effect``; the
   model with it (and any recalibration) is re-simulated; ``nrmse_after`` per channel.
   ``explained`` is true only when the final residual is consistent with noise: no channel
   fires **either** generic statistic of step 3.  When nothing improves the BIC,
   ``effect`` is null; when the best candidate improves it but leaves a residual above
   the noise, it is named with ``explained: false``.

The report's :meth:`~DiagnosisReport.to_dict` has exactly the MODEL.md §8 fields; ranking
entries carry, besides ``effect``, ``score`` and ``parameters``, the score-test
``statistic`` (LM, χ²₁), whether they were ``refitted`` and which candidates they are
``collinear_with``.

Examples
--------
>>> import ifmdh_tf
>>> from ifmdh_tf import synthetic
>>> truth = synthetic.hidden("coulomb_friction_motor", T_c=4.0)
>>> rec = synthetic.record(truth, synthetic.protocol(7, duration=8.0, rate=200.0), seed=3)
>>> rep = ifmdh_tf.diagnose(rec, ifmdh_tf.presets.paper())
>>> rep.significant, rep.effect, rep.explained
(True, 'coulomb_friction_motor', True)
>>> round(rep.parameters["T_c"], 0)
4.0
"""

from __future__ import annotations

import json
import math
import sys
import time
import warnings
from typing import Any

import numpy as np
import pandas as pd

from . import data, model
from .effects import CATALOGUE
from .errors import DataError, IfmdhError, IfmdhWarning, ParameterError
from .fit import noise_level, nrmse, parameter_bounds, parameter_scale

__all__ = ["diagnose", "DiagnosisReport", "cli_diagnose", "fitted_parameters", "shape_grids"]

#: sampling-error factor of the noise-floor ratio: sd(ln ρ) ≈ 1.50/√n (Monte Carlo, n = 800-20000)
_RHO_SD = 1.50
#: cut-off frequency of the smooth residual model and of the regions [Hz]
_F_SMOOTH = 2.0
#: abs(corr) above which two candidates are reported as collinear
COLLINEAR = 0.95


def fitted_parameters(name: str) -> tuple[str, ...]:
    """Parameters of effect ``name`` that the workflow fits (main + those without default).

    Examples
    --------
    >>> fitted_parameters("rotor_heating"), fitted_parameters("coulomb_friction_pump")
    (('gain', 'tau'), ('T_c',))
    """
    spec = CATALOGUE[name]
    return (spec.main,) + tuple(
        p.name for p in spec.params if p.name != spec.main and p.default is None
    )


def shape_grids(duration: float) -> dict:
    """Grids of the shape parameters on which the score test is taken (sup-score).

    Air compliance is tested at fixed ``P_air`` levels of the bench's pressure range;
    the rotor-heating time constant ``tau`` scales with the record (a heating much faster
    than the record looks like an offset, a much slower one like a drift).

    Parameters
    ----------
    duration : float
        Record length [s].

    Returns
    -------
    dict
        Dotted shape-parameter key -> list of values (SI).

    Examples
    --------
    >>> from ifmdh_tf.diagnose import shape_grids
    >>> g = shape_grids(20.0)
    >>> sorted(g)
    ['effects.air_compliance.P_air', 'effects.rotor_heating.tau']
    >>> [round(v, 2) for v in g["effects.rotor_heating.tau"]]      # s, for a 20 s record
    [0.67, 2.0, 5.0, 13.33, 40.0]
    """
    T = float(duration)
    return {
        "effects.air_compliance.P_air": [0.5e6, 1.0e6, 2.0e6, 4.0e6, 8.0e6],
        "effects.rotor_heating.tau": [T / 30, T / 10, T / 4, T / 1.5, 2 * T],
    }


def _shape_bounds(duration: float) -> dict:
    T = float(duration)
    return {
        "effects.air_compliance.P_air": (5e4, 5e7),
        "effects.rotor_heating.tau": (T / 300, 50 * T),
        "effects.sensor_delay.delay": (0.0, max(T / 4, 1e-3)),
    }


# ---------------------------------------------------------------------------------------------
# statistics
# ---------------------------------------------------------------------------------------------
def _smooth_order(n: int, duration: float) -> int:
    return int(min(max(round(2 * _F_SMOOTH * duration), 4), max(n // 4, 1), 400))


def _generic(r: np.ndarray, sigma: float, duration: float, alpha_c: float):
    """Noise-floor z and smooth-correction statistics of one channel's residual; flags.

    ``alpha_c`` is split between the two statistics.  The smooth correction with K
    components is flagged when its χ² improvement exceeds both its BIC penalty K·ln n and
    the χ²_K quantile at ``alpha_c/2`` over the orders tried (Bonferroni), so on white noise
    the two flags together fire with probability ≤ ``alpha_c``.
    """
    from scipy import fft, stats

    n = r.size
    rho = float(np.mean(r**2) / sigma**2)
    z = math.log(max(rho, 1e-300)) * math.sqrt(n) / _RHO_SD  # log: ρ is right-skewed
    d = fft.dct(r / sigma, type=2, norm="ortho")
    K = _smooth_order(n, duration)
    cum = np.cumsum(d[:K] ** 2)
    ks = sorted({min(2**j, K) for j in range(0, int(math.log2(K)) + 2)})
    dbic = max(float(cum[k - 1]) - k * math.log(n) for k in ks)
    a_k = alpha_c / 2 / len(ks)
    excess = max(float(cum[k - 1]) - max(k * math.log(n), float(stats.chi2.isf(a_k, k)))
                 for k in ks)  # fmt: skip
    z_crit = float(stats.norm.isf(alpha_c / 2))
    return {"rho": rho, "z": z, "z_crit": z_crit, "smooth_dbic": dbic,
            "z_flag": z > z_crit, "smooth_flag": excess > 0}  # fmt: skip


def _lowpass(r: np.ndarray, sigma: float, duration: float):
    from scipy import fft

    n = r.size
    K = _smooth_order(n, duration)
    d = fft.dct(r / sigma, type=2, norm="ortho")
    d[K:] = 0.0
    return fft.idct(d, type=2, norm="ortho"), math.sqrt(K / n)


def _regions(t, resid: dict, sigma: dict, duration: float, z_band: float = 4.0) -> list:
    out = []
    for ch, r in resid.items():
        lp, sd = _lowpass(r, sigma[ch], duration)
        flag = np.abs(lp) > z_band * sd
        if not flag.any():
            continue
        n = r.size
        gap = max(int(n / max(_smooth_order(n, duration), 1)), 1)
        idx = np.flatnonzero(flag)
        starts = [idx[0]]
        ends = []
        for a, b in zip(idx[:-1], idx[1:], strict=True):
            if b - a > gap:
                ends.append(a)
                starts.append(b)
        ends.append(idx[-1])
        for a, b in zip(starts, ends, strict=True):
            out.append({"channel": ch, "t_start": float(t[a]), "t_end": float(t[b])})
    out.sort(key=lambda d: (d["t_start"], d["channel"]))
    return out


def _consistent(resid: dict, sigma: dict, duration: float, alpha: float) -> tuple[bool, dict]:
    stats_ = {c: _generic(r, sigma[c], duration, alpha / len(resid)) for c, r in resid.items()}
    ok = not any(s["z_flag"] or s["smooth_flag"] for s in stats_.values())
    return ok, stats_


# ---------------------------------------------------------------------------------------------
# the report
# ---------------------------------------------------------------------------------------------
def _clean(v):
    if isinstance(v, dict):
        return {k: _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        return float(v) if math.isfinite(v) else None
    return v


class DiagnosisReport:
    """Result of :func:`diagnose`.

    Attributes
    ----------
    significant : bool
        The nominal model disagrees with the data beyond its noise.
    effect : str or None
        The catalogue effect named (best penalised fit), or None.
    explained : bool
        With ``effect`` (and any recalibration) added, the residual is consistent with noise.
    parameters : dict
        Parameters of ``effect`` (its full ``[effects.NAME]`` table).
    nrmse_before, nrmse_after : dict
        Per channel, nominal and augmented model.
    ranking : list of dict
        Every candidate, best first: ``effect``, ``score`` (ΔBIC against the null model:
        exact for ``refitted`` candidates, the score-test approximation ``LM − k·ln N``
        otherwise), ``parameters``, ``refitted``, ``collinear_with``.
    regions : list of dict
        ``channel``, ``t_start``, ``t_end`` where the nominal residual leaves its noise band.
    recalibrated : dict
        Re-fitted nominal parameters ``key -> value``.
    noise : dict
        σ per channel used throughout (file units).
    noise_floor : dict
        nrmse that pure noise of that σ would give, per channel.
    statistics : dict
        The generic statistics per channel before and after, the score-test bound, the
        null model's χ², N.
    notes : list of str
        Collinearity, ambiguity and fitting notes.
    params_nominal, params_augmented : Params
    data, nominal, augmented : DataFrame
        The record and the two simulations.

    Examples
    --------
    A short record of the nominal model itself (1 s at 100 Hz, two channels): nothing is
    significant, and the report says so in the MODEL.md §8 form:

    >>> import ifmdh_tf
    >>> from ifmdh_tf import synthetic
    >>> p = ifmdh_tf.presets.paper()
    >>> rec = synthetic.record(p, synthetic.case2_inputs(duration=1.0, rate=100.0),
    ...                        channels=["p_MPa", "T_sh_Nm"], seed=5)
    >>> rep = ifmdh_tf.diagnose(rec, p)
    >>> d = rep.to_dict()
    >>> list(d)  # doctest: +NORMALIZE_WHITESPACE
    ['significant', 'effect', 'explained', 'parameters', 'nrmse_before', 'nrmse_after',
     'ranking', 'regions', 'recalibrated']
    >>> d["significant"], d["effect"], d["explained"], d["regions"]
    (False, None, True, [])
    >>> sorted(r["effect"] for r in d["ranking"]) == sorted(ifmdh_tf.effects.CATALOGUE)
    True
    >>> rep.to_dataframe().index.tolist()
    ['p_MPa', 'T_sh_Nm']
    >>> all(0.5 < d["nrmse_before"][c] / rep.noise_floor[c] < 1.5 for c in rep.channels)
    True
    """

    # set by diagnose() through __init__(**kw); declared for the type checker
    significant: Any
    effect: Any
    explained: Any
    parameters: Any
    nrmse_before: Any
    nrmse_after: Any
    noise: Any
    noise_floor: Any
    channels: Any
    ranking: Any
    regions: Any
    recalibrated: Any
    statistics: Any
    timing: Any
    notes: Any

    def __init__(self, **kw):
        self.__dict__.update(kw)

    def to_dict(self) -> dict:
        """The ``diagnose --json`` object, exactly the MODEL.md §8 fields."""
        return _clean(
            {
                "significant": self.significant,
                "effect": self.effect,
                "explained": self.explained,
                "parameters": dict(self.parameters),
                "nrmse_before": dict(self.nrmse_before),
                "nrmse_after": dict(self.nrmse_after),
                "ranking": [dict(r) for r in self.ranking],
                "regions": [dict(r) for r in self.regions],
                "recalibrated": dict(self.recalibrated),
            }
        )

    def details(self) -> dict:
        """:meth:`to_dict` plus the noise levels, noise floors, statistics and notes."""
        out = self.to_dict()
        out.update(_clean({"noise": self.noise, "noise_floor": self.noise_floor,
                           "statistics": self.statistics, "notes": list(self.notes),
                           "timing_s": self.timing}))  # fmt: skip
        return out

    def to_dataframe(self) -> pd.DataFrame:
        """Per channel: σ, noise floor, nrmse before/after and the generic statistics."""
        st_b = self.statistics["before"]
        st_a = self.statistics["after"]
        rows = {}
        for c in self.channels:
            rows[c] = {
                "sigma": self.noise[c],
                "noise_floor": self.noise_floor[c],
                "nrmse_before": self.nrmse_before[c],
                "nrmse_after": self.nrmse_after[c],
                "z_before": st_b[c]["z"],
                "z_after": st_a[c]["z"],
                "smooth_dbic_before": st_b[c]["smooth_dbic"],
                "smooth_dbic_after": st_a[c]["smooth_dbic"],
            }
        return pd.DataFrame.from_dict(rows, orient="index").rename_axis("channel")

    def save_model(self, path):
        """Write the augmented model (with its ``[effects.*]`` table) as a parameter file."""
        from .params import save_params

        return save_params(self.params_augmented, path)

    def plot(self, channels=None):
        """Measured, nominal and augmented traces per channel, the regions shaded.

        Returns
        -------
        matplotlib.figure.Figure
        """
        from .plotting import plot_records

        channels = list(channels or self.channels)
        label = (
            f"with {self.effect}"
            if self.effect
            else ("recalibrated" if self.recalibrated else "augmented (= nominal)")
        )
        recs = {"measured": self.data, "nominal": self.nominal, label: self.augmented}
        fig = plot_records(recs, channels, regions=self.regions)
        verdict = ("no significant discrepancy" if not self.significant else
                   f"effect: {self.effect or 'none found'}, "
                   f"{'explained' if self.explained else 'NOT explained'}")  # fmt: skip
        fig.suptitle(f"diagnosis: {verdict}", fontsize="medium")
        return fig

    def __repr__(self):
        lines = [f"<DiagnosisReport: significant={self.significant}, effect={self.effect!r}, "
                 f"explained={self.explained}"]  # fmt: skip
        if self.parameters:
            lines.append("  parameters: " + ", ".join(f"{k}={v:.4g}" for k, v in
                                                      self.parameters.items()))  # fmt: skip
        if self.recalibrated:
            lines.append("  recalibrated: " + ", ".join(f"{k}={v:.4g}" for k, v in
                                                        self.recalibrated.items()))  # fmt: skip
        lines.append("  channel      nrmse before -> after   (noise floor)")
        for c in self.channels:
            lines.append(f"  {c:11s}  {self.nrmse_before[c]:10.4f} -> {self.nrmse_after[c]:8.4f}"
                         f"   ({self.noise_floor[c]:.4f})")  # fmt: skip
        lines.append("  ranking: " + ", ".join(
            f"{r['effect']} ({r['score']:.1f}{'*' if r['refitted'] else ''})"
            for r in self.ranking[:5]))  # fmt: skip
        if self.regions:
            lines.append(f"  {len(self.regions)} region(s), e.g. " + ", ".join(
                f"{r['channel']} {r['t_start']:.2f}-{r['t_end']:.2f} s"
                for r in self.regions[:3]))  # fmt: skip
        return "\n".join(lines) + ">"


# ---------------------------------------------------------------------------------------------
# the workflow
# ---------------------------------------------------------------------------------------------
def _weighted(sens, channels, sigma) -> np.ndarray:
    """Stack the noise-weighted sensitivity columns of ``channels`` -> (N, k)."""
    return np.concatenate([sens.channel(c)[1] / sigma[c] for c in channels], axis=0)


def _project(S: np.ndarray | None):
    if S is None or S.shape[1] == 0:
        return lambda v: v
    Q, _ = np.linalg.qr(S)

    def proj(v):
        return v - Q @ (Q.T @ v)

    return proj


def _with_neutral(params, names, shape_values=None):
    """``params`` with every effect of ``names`` active at its neutral size."""
    shape_values = shape_values or {}
    changes = {}
    for name in names:
        spec = CATALOGUE[name]
        for p in spec.params:
            key = f"effects.{name}.{p.name}"
            if p.name == spec.main:
                changes[key] = float(p.neutral)
            elif key in shape_values:
                changes[key] = float(shape_values[key])
            elif p.default is None:
                changes[key] = float(p.typical)
    return params.replace(changes) if changes else params


def diagnose(data_df: pd.DataFrame, params, *, effects=None, recalibrate=(), channels=None,
             noise: dict | None = None, top: int = 3, alpha: float = 0.01,
             rtol: float = 1e-6, sens_rtol: float = 1e-5,
             max_nfev: int = 15) -> DiagnosisReport:  # fmt: skip
    """Find where the nominal model and a record disagree, name the missing effect, add it.

    Parameters
    ----------
    data_df : DataFrame
        Measured record (data-file format: ``time_s``, ``f_s_Hz``, ``T_l_Nm`` and any
        output channels), uniformly sampled.
    params : Params or str
        The nominal model (a preset name or parameter file also accepted).  Effects already
        active in it are part of the nominal model and are not candidates.
    effects : sequence of str, optional
        Candidate effects (default: the whole catalogue, MODEL.md §7).
    recalibrate : sequence of str
        Declared nominal parameters (dotted keys) that may be re-fitted so a mis-calibrated
        value is not mistaken for a missing effect; keep it small and physically motivated.
    channels : sequence of str, optional
        Channels to use (default every output channel in the record).
    noise : dict, optional
        Known σ per channel (file units), e.g. from a standstill record; default estimated
        from the record itself.
    top : int
        Number of best-ranked candidates refitted in full (their collinear partners too).
    alpha : float
        Family-wise false-alarm level of each test (channels, candidates).
    rtol : float
        Solver tolerance of the simulations that give residuals.
    sens_rtol : float
        Tolerance of the sensitivity integrations (score test, Gauss-Newton Jacobians);
        1e-5 gives the sensitivities to about 0.3 %, ample for ranking and steps.
    max_nfev : int
        Evaluation limit of each refit.

    Returns
    -------
    DiagnosisReport

    Raises
    ------
    DataError
        For a malformed record, an unknown or missing channel or too few samples.
    ParameterError
        For unknown effects or recalibration keys.

    Examples
    --------
    A pump with 5 N·m of Coulomb friction that the nominal model lacks, seen in a 1 s
    record (Case 2 inputs, 100 Hz, pressure and shaft torque):

    >>> import ifmdh_tf
    >>> from ifmdh_tf import synthetic
    >>> p = ifmdh_tf.presets.paper()
    >>> truth = synthetic.hidden("coulomb_friction_pump", T_c=5.0)
    >>> rec = synthetic.record(truth, synthetic.case2_inputs(duration=1.0, rate=100.0),
    ...                        channels=["p_MPa", "T_sh_Nm"], seed=5)
    >>> rep = ifmdh_tf.diagnose(rec, p)
    >>> rep.significant, rep.effect, rep.explained
    (True, 'coulomb_friction_pump', True)
    >>> round(rep.parameters["T_c"])                   # N·m
    5
    >>> b, a = rep.nrmse_before["T_sh_Nm"], rep.nrmse_after["T_sh_Nm"]
    >>> round(b, 2), round(a, 2), round(rep.noise_floor["T_sh_Nm"], 2)   # down to the noise
    (0.09, 0.02, 0.02)
    """
    from . import simulation
    from .fit import _check_key, fit, sensitivities
    from .params import Params, load_params

    timing = {}
    t_start = time.perf_counter()
    if not isinstance(params, Params):
        params = load_params(params)
    df = data.validate(data_df, need_time=True, need_inputs=True, where="record")
    present = data.output_columns(df)
    channels = list(present if channels is None else channels)
    if not channels:
        raise DataError("record: no output channel to compare (e.g. n_T_rpm, p_MPa)")
    for c in channels:
        if c not in model.CHANNELS:
            raise DataError(f"unknown channel '{c}'; channels: {', '.join(model.CHANNELS)}")
        if c not in df:
            raise DataError(f"record: channel '{c}' is missing (it has: {', '.join(present)})")
    t = df["time_s"].to_numpy(float)
    n = t.size
    if n < 50:
        raise DataError(f"record: {n} samples; a diagnosis needs at least 50")
    dt = np.diff(t)
    if np.max(dt) > 1.5 * np.min(dt):
        raise DataError("record: the samples must be (nearly) uniformly spaced in time "
                        "(the noise estimate and the residual spectrum assume it)")  # fmt: skip
    duration = float(t[-1] - t[0])
    if not (0 < alpha < 0.5):
        raise ParameterError(f"alpha must be in (0, 0.5), got {alpha!r}")
    if not isinstance(top, int) or top < 1:
        raise ParameterError(f"top must be a positive integer, got {top!r}")
    recalibrate = tuple([recalibrate] if isinstance(recalibrate, str) else recalibrate)
    for k in recalibrate:
        _check_key(k)
        if k.startswith("effects."):
            raise ParameterError(
                f"recalibrate takes nominal parameters; '{k}' is an effect parameter"
            )
    if len(set(recalibrate)) != len(recalibrate):
        raise ParameterError(f"recalibration key listed twice in {list(recalibrate)}")
    if effects is None:
        effects = tuple(CATALOGUE)
    effects = tuple([effects] if isinstance(effects, str) else effects)
    for e in effects:
        if e not in CATALOGUE:
            raise ParameterError(f"unknown effect '{e}'; the catalogue has: {', '.join(CATALOGUE)}")
    candidates = tuple(e for e in CATALOGUE if e in effects and params.effect(e) is None)
    notes: list[str] = []
    skipped = [e for e in effects if params.effect(e) is not None]
    if skipped:
        notes.append(f"already in the nominal model, not candidates: {', '.join(skipped)}")

    # 1. nominal residual ---------------------------------------------------------------
    nominal_df = simulation.simulate(params, df, rtol=rtol)
    y = {c: df[c].to_numpy(float) for c in channels}
    r0 = {c: y[c] - nominal_df[c].to_numpy(float) for c in channels}
    timing["nominal"] = time.perf_counter() - t_start

    # 2. noise --------------------------------------------------------------------------
    if noise is None:
        sigma = {c: noise_level(r0[c]) for c in channels}
    else:
        miss = [c for c in channels if c not in noise]
        if miss:
            raise ParameterError(f"noise level for channel '{miss[0]}' not given")
        sigma = {c: float(noise[c]) for c in channels}
        if not all(math.isfinite(v) and v > 0 for v in sigma.values()):
            raise ParameterError("noise levels must be positive and finite")
    N = n * len(channels)
    logN = math.log(N)
    alpha_c = alpha / len(channels)
    gen_before = {c: _generic(r0[c], sigma[c], duration, alpha_c) for c in channels}
    generic_flag = any(s["z_flag"] and s["smooth_flag"] for s in gen_before.values())

    def chi2_of(res: dict) -> float:
        return float(sum(np.sum((res[c] / sigma[c]) ** 2) for c in channels))

    def residual_of(p) -> tuple[dict, pd.DataFrame]:
        sim = simulation.simulate(p, df, rtol=rtol)
        return {c: y[c] - sim[c].to_numpy(float) for c in channels}, sim

    # 3. sensitivities at theta = 0 ------------------------------------------------------
    t1 = time.perf_counter()
    grids = shape_grids(duration)
    first = {k: v[0] for k, v in grids.items()}
    probe = _with_neutral(params, candidates, first)
    main_keys = [f"effects.{e}.{CATALOGUE[e].main}" for e in candidates]
    var_specs = []
    for shape_key, values in grids.items():
        e = shape_key.split(".")[1]
        if e in candidates:
            mk = f"effects.{e}.{CATALOGUE[e].main}"
            var_specs += [(e, mk, shape_key, v) for v in values[1:]]
    sens = sensitivities(probe, df, tuple(recalibrate) + tuple(main_keys),
                         variants=[(mk, {sk: v}) for _e, mk, sk, v in var_specs],
                         rtol=sens_rtol)  # fmt: skip
    Sall = _weighted(sens, channels, sigma)
    k_psi = len(recalibrate)
    S_psi = Sall[:, :k_psi] if k_psi else None
    variants = []  # (effect, shape_values, column)
    for j, e in enumerate(candidates):
        shape_key = next((k for k in grids if k.startswith(f"effects.{e}.")), None)
        variants.append((e, {shape_key: first[shape_key]} if shape_key else {},
                         Sall[:, k_psi + j]))  # fmt: skip
    base_col = k_psi + len(candidates)
    for j, (e, _mk, sk, v) in enumerate(var_specs):
        variants.append((e, {sk: v}, Sall[:, base_col + j]))
    timing["sensitivities"] = time.perf_counter() - t1

    # 4. null model: nominal or recalibrated ------------------------------------------------
    t1 = time.perf_counter()
    rw0 = np.concatenate([r0[c] / sigma[c] for c in channels])
    chi2_nom = float(rw0 @ rw0)
    recal_values: dict = {}
    null_params = params
    null_resid = r0
    null_df = nominal_df
    lm_recal = 0.0
    dbic_recal = -math.inf
    if k_psi:
        Q, _ = np.linalg.qr(np.asarray(S_psi))
        lm_recal = float(np.sum((Q.T @ rw0) ** 2))
        try:
            fr = fit(df, params, recalibrate, channels=channels, noise=sigma, rtol=rtol,
                     jac_rtol=sens_rtol, max_nfev=max_nfev, xtol=1e-4, ftol=1e-6,
                     warn=False)  # fmt: skip
            null_params = fr.params
            recal_values = dict(fr.values)
            null_resid, null_df = residual_of(null_params)
            notes.extend(f"recalibration: {m}" for m in fr.warnings)
        except IfmdhError as exc:
            notes.append(f"recalibration failed ({exc}); the nominal model is the null model")
    chi2_null = chi2_of(null_resid)
    if k_psi and recal_values:
        dbic_recal = chi2_nom - chi2_null - k_psi * logN
    rw_null = np.concatenate([null_resid[c] / sigma[c] for c in channels])
    timing["recalibration"] = time.perf_counter() - t1

    # 5. score test ranking -----------------------------------------------------------------
    from scipy import stats

    proj = _project(S_psi)
    lm_crit = float(stats.chi2.isf(alpha / max(len(variants), 1), 1))
    best_var: dict = {}
    for e, shape, col in variants:
        s = proj(col)
        ss = float(s @ s)
        if ss <= 0 or not math.isfinite(ss):
            lm, est = 0.0, 0.0
        else:
            g = float(s @ rw_null)
            est = g / ss
            lm = g * g / ss
            main = CATALOGUE[e].param(CATALOGUE[e].main)
            if main.rule == "nonnegative" and est < 0:
                lm = 0.0  # one-sided: the data push the effect the impossible way
        if e not in best_var or lm > best_var[e]["lm"]:
            best_var[e] = {"lm": lm, "est": est, "shape": shape, "col": s}
    ranking = []
    for e in candidates:
        b = best_var[e]
        spec = CATALOGUE[e]
        k_e = len(fitted_parameters(e))
        pars = {p.name: (p.default if p.default is not None else p.typical) for p in spec.params}
        pars[spec.main] = b["est"]
        for key, v in b["shape"].items():
            pars[key.split(".")[-1]] = v
        ranking.append({"effect": e, "score": b["lm"] - k_e * logN, "parameters": pars,
                        "statistic": b["lm"], "refitted": False,
                        "collinear_with": []})  # fmt: skip
    # collinearity of the (projected, weighted) signatures
    cols = {e: best_var[e]["col"] for e in candidates}
    norms = {e: float(np.linalg.norm(v)) for e, v in cols.items()}
    for a in ranking:
        for b in ranking:
            ea, eb = a["effect"], b["effect"]
            if ea == eb or norms[ea] == 0 or norms[eb] == 0:
                continue
            corr = float(cols[ea] @ cols[eb]) / (norms[ea] * norms[eb])
            if abs(corr) > COLLINEAR:
                a["collinear_with"].append(eb)
    ranking.sort(key=lambda r: -r["score"])
    lm_flag = any(r["statistic"] > lm_crit for r in ranking) or (
        k_psi and lm_recal > float(stats.chi2.isf(alpha, k_psi))
    )
    timing["ranking"] = time.perf_counter() - t1

    # 6. full refits of the top candidates ---------------------------------------------------
    t1 = time.perf_counter()
    fits: dict = {}
    if generic_flag or lm_flag:
        chosen = [r["effect"] for r in ranking[:top]]
        for r in ranking[:top]:
            for other in r["collinear_with"]:
                if other not in chosen:
                    chosen.append(other)
        chosen = chosen[: top + 2]
        bounds_shape = _shape_bounds(duration)
        for e in chosen:
            rk = next(r for r in ranking if r["effect"] == e)
            spec = CATALOGUE[e]
            keys = [f"effects.{e}.{p}" for p in fitted_parameters(e)]
            init = {}
            bnds = {}
            for key in keys:
                pname = key.split(".")[-1]
                v = float(rk["parameters"][pname])
                lo, hi = bounds_shape.get(key, parameter_bounds(key))
                if pname == spec.main:
                    typ = parameter_scale(params, key)
                    hi = min(hi, 1e3 * typ)
                    lo = max(lo, -1e3 * typ)
                    if not math.isfinite(v) or v <= lo or v >= hi:
                        v = 0.1 * typ if lo < 0.1 * typ < hi else 0.5 * (lo + hi)
                init[key] = min(max(v, lo + 1e-6 * (hi - lo)), hi - 1e-6 * (hi - lo))
                bnds[key] = (lo, hi)
            start = null_params
            all_keys = tuple(recalibrate) + tuple(keys)
            init.update({k: v for k, v in recal_values.items()})
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", IfmdhWarning)
                    fr = fit(df, start, all_keys, initial=init, bounds=bnds, channels=channels,
                             noise=sigma, rtol=rtol, jac_rtol=sens_rtol, max_nfev=max_nfev,
                             xtol=1e-4, ftol=1e-6, warn=False)  # fmt: skip
            except IfmdhError as exc:
                notes.append(f"refit of {e} failed: {exc}")
                continue
            chi2_e = fr.chi2
            k_e = len(keys)
            fits[e] = {"fit": fr, "dbic": chi2_null - chi2_e - k_e * logN, "chi2": chi2_e}
            rk["refitted"] = True
            rk["score"] = fits[e]["dbic"]
            eff = fr.params.effect(e)
            rk["parameters"] = dict(eff.values) if eff is not None else rk["parameters"]
            for m in fr.warnings:
                notes.append(f"{e}: {m}")
        ranking.sort(key=lambda r: (not r["refitted"], -r["score"]))
    timing["refits"] = time.perf_counter() - t1

    # 7. decide, add, re-simulate ------------------------------------------------------------
    best = None
    if fits:
        best = max(fits, key=lambda e: fits[e]["dbic"])
        if fits[best]["dbic"] <= 0:
            best = None
    targeted = best is not None and lm_flag
    recal_helps = k_psi and dbic_recal > 0
    significant = bool(generic_flag or targeted or (recal_helps and lm_flag))
    effect = None
    parameters: dict = {}
    augmented_params = params
    recalibrated: dict = {}
    if significant:
        if best is not None and (not recal_helps or fits[best]["chi2"] < chi2_null):
            effect = best
            fr = fits[best]["fit"]
            augmented_params = fr.params
            parameters = dict(fr.params.effect(best).values)
            recalibrated = {k: fr.values[k] for k in recalibrate}
            # ambiguity between collinear candidates
            for other, f2 in fits.items():
                if other != best and abs(fits[best]["dbic"] - f2["dbic"]) < 10:
                    notes.append(
                        f"{best} and {other} explain the record about equally well "
                        f"(ΔBIC {fits[best]['dbic']:.1f} vs {f2['dbic']:.1f}); the naming is "
                        "not decisive"
                    )
        elif recal_helps:
            augmented_params = null_params
            recalibrated = dict(recal_values)
    if augmented_params is params:
        aug_resid, aug_df = r0, nominal_df
    elif augmented_params is null_params:
        aug_resid, aug_df = null_resid, null_df
    else:
        aug_resid, aug_df = residual_of(augmented_params)
    # the noise level for the final verdict: re-estimated from the final residual, which is
    # the cleanest (fast transients the nominal model got wrong inflate the first estimate)
    final_resid = aug_resid if significant else r0
    sigma_final = {c: noise_level(final_resid[c]) if noise is None else sigma[c]
                   for c in channels}  # fmt: skip
    explained, gen_after = _consistent(aug_resid, sigma_final, duration, alpha)
    if not significant:
        explained, gen_after = _consistent(r0, sigma_final, duration, alpha)
    floor = {c: sigma_final[c] * math.sqrt(n) / max(float(np.linalg.norm(y[c] - y[c].mean())),
                                                    1e-300) for c in channels}  # fmt: skip
    regions = _regions(t, r0, sigma, duration) if significant else []
    timing["total"] = time.perf_counter() - t_start
    statistics = {
        "before": gen_before,
        "after": gen_after,
        "lm_crit": lm_crit,
        "lm_flag": bool(lm_flag),
        "generic_flag": bool(generic_flag),
        "chi2_nominal": chi2_nom,
        "chi2_null": chi2_null,
        "dbic_recalibration": dbic_recal,
        "N": N,
        "noise_nominal": dict(sigma),
        "smooth_order": _smooth_order(n, duration),
    }
    return DiagnosisReport(
        significant=significant,
        effect=effect,
        explained=bool(explained),
        parameters=parameters,
        nrmse_before={c: nrmse(y[c], nominal_df[c].to_numpy(float)) for c in channels},
        nrmse_after={c: nrmse(y[c], aug_df[c].to_numpy(float)) for c in channels},
        ranking=ranking,
        regions=regions,
        recalibrated=recalibrated,
        noise=sigma_final,
        noise_floor=floor,
        statistics=statistics,
        notes=notes,
        channels=channels,
        params_nominal=params,
        params_augmented=augmented_params,
        data=df,
        nominal=nominal_df,
        augmented=aug_df,
        timing=timing,
    )


def cli_diagnose(args) -> int:
    """``ifmdh diagnose DATA.csv --params P [--json OUT] [--save-model OUT] [--plot OUT]``.

    Prints the report's ``repr`` to stdout and notes to stderr; writes the MODEL.md §8
    JSON, the augmented parameter file and the figure when asked.

    Parameters
    ----------
    args : argparse.Namespace
        Parsed ``ifmdh diagnose`` arguments (:func:`ifmdh_tf.cli.build_parser`).

    Returns
    -------
    int
        Exit code 0 (user errors raise :class:`~ifmdh_tf.errors.IfmdhError`, which
        :func:`ifmdh_tf.cli.main` turns into exit code 2).

    Examples
    --------
    >>> import contextlib, io, json, pathlib, tempfile
    >>> import ifmdh_tf
    >>> from ifmdh_tf import cli, data, synthetic
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> truth = synthetic.hidden("coulomb_friction_pump", T_c=5.0)
    >>> rec = synthetic.record(truth, synthetic.case2_inputs(duration=1.0, rate=100.0),
    ...                        channels=["p_MPa", "T_sh_Nm"], seed=5)
    >>> _ = data.write_csv(rec, d / "record.csv")
    >>> out = io.StringIO()
    >>> with contextlib.redirect_stdout(out):
    ...     rc = cli.main(["diagnose", str(d / "record.csv"), "--params", "paper",
    ...                    "--json", str(d / "report.json"), "--save-model", str(d / "m.toml")])
    >>> rc, out.getvalue().splitlines()[0]
    (0, "<DiagnosisReport: significant=True, effect='coulomb_friction_pump', explained=True")
    >>> report = json.loads((d / "report.json").read_text())
    >>> report["effect"], round(report["parameters"]["T_c"])
    ('coulomb_friction_pump', 5)
    >>> ifmdh_tf.load_params(d / "m.toml").effect_names
    ('coulomb_friction_pump',)
    """
    from .params import load_params

    params = load_params(args.params)
    rec = data.read_csv(args.data, need_inputs=True)
    recal = getattr(args, "recalibrate", None) or ()
    if isinstance(recal, str):
        recal = tuple(k.strip() for k in recal.split(",") if k.strip())
    rep = diagnose(rec, params, recalibrate=recal)
    print(repr(rep))
    for note in rep.notes:
        print(f"note: {note}", file=sys.stderr)
    if args.json_out:
        from .fileio import write_text

        write_text(args.json_out, json.dumps(rep.to_dict(), indent=2))
        print(f"wrote {args.json_out}", file=sys.stderr)
    if args.save_model:
        rep.save_model(args.save_model)
        what = f"effect {rep.effect}" if rep.effect else "no effect"
        print(f"wrote {args.save_model} ({what}"
              f"{', recalibrated' if rep.recalibrated else ''})", file=sys.stderr)  # fmt: skip
    if args.plot:
        from .fileio import save_figure

        save_figure(rep.plot(), args.plot, dpi=120)
        print(f"wrote {args.plot}", file=sys.stderr)
    return 0
