"""Ranking stage: every story scored cheaply by a score (Lagrange-multiplier) test.

A *story* is one explanation of the gap: a catalogue effect (fitted jointly with what
the null model already holds) or a single nominal parameter that is a few per cent off.
The output sensitivities ``s = ∂y/∂θ`` of every candidate - each effect active at its
neutral size, each screened nominal parameter at its value - come from one forward
sensitivity integration of the symbolic model.  Whitened with the noise model and
projected off the null model's own fitted parameters, they give

    LM = (sᵀr)² / (sᵀs)   (χ²₁ under "not this story"),    est = sᵀr / (sᵀs),

``LM − k·ln N`` approximating the story's ΔBIC.  Effects whose size cannot be negative are
tested one-sided; effects with a shape parameter (air compliance ``P_air``, rotor heating
``tau``) on a grid of it (sup-score, :func:`shape_grids`).  Signatures with
``|corr| > 0.95`` are flagged ``collinear_with`` each other.

Examples
--------
>>> from ifmdh_tf.diagnosis.stories import fitted_parameters, shape_grids
>>> fitted_parameters("rotor_heating"), fitted_parameters("coulomb_friction_pump")
(('gain', 'tau'), ('T_c',))
>>> [round(v, 2) for v in shape_grids(20.0)["effects.rotor_heating.tau"]]   # s
[0.67, 2.0, 5.0, 13.33, 40.0]
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..physics.effects import spec_of, split_key

__all__ = ["COLLINEAR", "SCREEN", "MIMICS", "fitted_parameters", "shape_grids", "shape_bounds",
           "with_neutral", "Scores", "Signatures", "signatures", "score_stories", "reduced",
           "CHUNK_ROWS", "DELAY_GRID"]  # fmt: skip

#: abs(corr) above which two candidates are reported as collinear
COLLINEAR = 0.95
#: nominal parameters screened as single-parameter stories when none is declared
SCREEN = ("motor.R_r", "pump.C_pp", "line.E_eff", "hydraulic_motor.B_m",
          "hydraulic_motor.C_pm", "load.B_T")  # fmt: skip
#: (effect, shape parameter, side of its range) -> the nominal parameter it then mimics
MIMICS = {
    ("rotor_heating", "tau", "low"): "motor.R_r",
    ("air_compliance", "P_air", "high"): "line.E_eff",
}


def fitted_parameters(name: str) -> tuple[str, ...]:
    """Parameters of effect ``name`` (an effect key) that the workflow fits (main + those
    without default)."""
    spec = spec_of(name)
    return (spec.main,) + tuple(
        p.name for p in spec.params if p.name != spec.main and p.default is None
    )


def shape_grids(duration: float) -> dict:
    """Grids of the shape parameters for the sup-score test (dotted key -> SI values).

    Air compliance at fixed ``P_air`` levels of the bench's pressure range; the rotor
    heating time constant scales with the record.
    """
    T = float(duration)
    return {
        "effects.air_compliance.P_air": [0.5e6, 1.0e6, 2.0e6, 4.0e6, 8.0e6],
        "effects.rotor_heating.tau": [T / 30, T / 10, T / 4, T / 1.5, 2 * T],
    }


def shape_bounds(duration: float) -> dict:
    """Fit bounds of the shape parameters and of the sensor delay (dotted key -> (lo, hi))."""
    T = float(duration)
    return {
        "effects.air_compliance.P_air": (5e4, 5e7),
        "effects.rotor_heating.tau": (T / 300, 50 * T),
        "effects.sensor_delay.delay": (0.0, max(T / 4, 1e-3)),
    }


def with_neutral(params, names, shape_values=None):
    """``params`` with every effect of ``names`` active at its neutral size."""
    shape_values = shape_values or {}
    changes = {}
    for name in names:
        spec = spec_of(name)
        for p in spec.params:
            key = f"effects.{name}.{p.name}"
            if p.name == spec.main:
                changes[key] = float(p.neutral)
            elif key in shape_values:
                changes[key] = float(shape_values[key])
            elif p.default is None:
                changes[key] = float(p.typical)
    return params.replace(changes) if changes else params


@dataclass
class Scores:
    """Result of :func:`score_stories`.

    ``ranking``: one entry per effect (``effect``, ``score``, ``parameters``, ``statistic``,
    ``refitted``, ``collinear_with``), best first; ``parameters``: single nominal
    parameter stories ``{key, statistic, estimate}``, best first; ``lm_crit`` the
    Bonferroni bound; ``lm_fixed`` the score statistic of the fixed (projected) keys;
    ``columns`` each candidate's best signature projected off the fixed keys, in the
    coordinates of an orthonormal basis of the signatures (:func:`reduced`), so inner
    products are those of the whitened columns.
    """

    ranking: list
    parameters: list
    lm_crit: float
    lm_fixed: float = 0.0
    columns: dict = field(default_factory=dict, repr=False)

    @property
    def flag(self) -> bool:
        return any(r["statistic"] > self.lm_crit for r in self.ranking)


def _whitened(sens, channels, noise) -> dict:
    """Whitened sensitivity columns per channel: ``channel -> (n, k)`` (one output at a time)."""
    out = {}
    for c in channels:
        m = noise.channels[c]
        out[c] = m.whiten(sens.channel(c)[1] / m.sigma)
    return out


def _lm(col, rw, one_sided: bool):
    ss = float(col @ col)
    if ss <= 0 or not math.isfinite(ss):
        return 0.0, 0.0
    g = float(col @ rw)
    est, lm = g / ss, g * g / ss
    return (0.0 if one_sided and est < 0 else lm), est


def _plan(null_params, candidates, fixed, screen, duration):
    """The neutral probe, the candidates' main keys and shape variants, and the column of
    every scored variant in the order ``fixed + screen + mains + shape variants``."""
    grids = shape_grids(duration)
    first = {k: v[0] for k, v in grids.items()}
    probe = with_neutral(null_params, candidates, first)
    mains = [f"effects.{e}.{spec_of(e).main}" for e in candidates]
    var_specs = [(e, f"effects.{e}.{spec_of(e).main}", sk, v)
                 for sk, vals in grids.items() if (e := sk.split(".")[1]) in candidates
                 for v in vals[1:]]  # fmt: skip
    variants = []
    for j, e in enumerate(candidates):
        sk = next((k for k in grids if k.startswith(f"effects.{e}.")), None)
        variants.append((e, {sk: first[sk]} if sk else {}, len(fixed) + len(screen) + j))
    base = len(fixed) + len(screen) + len(mains)
    variants += [(e, {sk: v}, base + j) for j, (e, _mk, sk, v) in enumerate(var_specs)]
    sens_variants = [(mk, {sk: v}) for _e, mk, sk, v in var_specs]
    return probe, mains, sens_variants, variants


#: delays [s] at which the sensor delay is also scored by its secant signature
DELAY_GRID = (0.003, 0.006, 0.012, 0.025, 0.05)


def _delay_secants(params, df, noise, duration):
    """Secant signatures ``(y(t − d) − y(t))/d`` of the sensor delay on :data:`DELAY_GRID`,
    whitened, per channel ``(n, len(grid))`` (None when none can be simulated).

    The delay's sensitivity at zero, ``−ẏ(t)``, is its signature only for delays short
    against the record's fastest transients: a protocol's load and speed steps take about a
    sample, and a delay of one or two samples turns each step into a pulse of that width,
    which ``−ẏ·d`` at a sample rate of 100 Hz describes poorly (the score test then ranks the
    delay below stories that only partly mimic it, and it is never refitted).  The secant of
    the simulated output over a grid of delays is the exact signature of each of them; the
    score takes the best (a sup-score over the grid, counted in the Bonferroni bound).
    """
    from ..simulation.fast_path import simulate

    grid = [d for d in DELAY_GRID if d <= duration / 4]
    if not grid:
        return None
    from ..errors import IfmdhError

    y0 = simulate(params, df)
    cols: dict = {c: [] for c in noise.channels}
    for d in grid:
        try:
            yd = simulate(params.with_effect("sensor_delay", delay=d), df)
        except IfmdhError:  # a model the delay cannot be simulated with (inverter limits)
            return None
        for c in noise.channels:
            m = noise.channels[c]
            diff = (yd[c].to_numpy(float) - y0[c].to_numpy(float)) / d
            cols[c].append(m.whiten(diff / m.sigma))
    return {c: np.column_stack(v) for c, v in cols.items()}


@dataclass
class Signatures:
    """Whitened output sensitivities of the fixed keys, screened parameters and candidates.

    ``blocks``: per channel the whitened columns of the fixed and screened keys and the
    sensor delay's secants; the candidates' columns come from a sensitivity integration
    that :func:`score_stories` runs (``pending``), reduced channel by channel, so the
    whole (samples × channels) × columns array is never held.
    """

    variants: list
    fixed: tuple
    screen: tuple
    candidates: tuple
    fixed_size: dict
    blocks: dict = field(default_factory=dict, repr=False)
    delay: dict | None = field(default=None, repr=False)
    pending: tuple | None = field(default=None, repr=False)


def signatures(null_params, df, noise, *, candidates, fixed=(), screen=(), duration,
               sens_rtol) -> Signatures:  # fmt: skip
    """The signatures of every story, whitened with ``noise``: one sensitivity integration
    of the fixed and screened keys here, one of the candidates (with their shape grids)
    when they are scored - the augmented system's cost grows with the cube of its size, so
    two of half the size are cheaper than one.

    ``fixed_size`` is, per fixed key, the whitened output change (in noise units) that a
    100 % change of it would give to first order: 0 means the record cannot inform it.
    """
    from ..fit import parameter_scale, sensitivities

    channels = list(noise.channels)
    probe, mains, sens_variants, variants = _plan(null_params, candidates, fixed, screen,
                                                  duration)  # fmt: skip
    blocks: dict = {c: np.zeros((len(df), 0)) for c in channels}
    if fixed or screen:
        sens = sensitivities(probe, df, tuple(fixed) + tuple(screen), rtol=sens_rtol)
        blocks = _whitened(sens, channels, noise)
        del sens
    delay = None
    if "sensor_delay" in candidates:
        delay = _delay_secants(null_params, df, noise, duration)
    if delay is not None:
        j0 = len(fixed) + len(screen) + len(mains) + len(sens_variants)
        n_d = next(iter(delay.values())).shape[1]
        variants = list(variants) + [("sensor_delay", {}, j0 + i) for i in range(n_d)]
    size = {k: math.sqrt(sum(float(blocks[c][:, i] @ blocks[c][:, i]) for c in channels))
            * parameter_scale(null_params, k) for i, k in enumerate(fixed)}  # fmt: skip
    pending = (probe, df, tuple(mains), sens_variants, sens_rtol) if mains else None
    return Signatures(variants=variants, fixed=tuple(fixed), screen=tuple(screen),
                      candidates=tuple(candidates), fixed_size=size, blocks=blocks,
                      delay=delay, pending=pending)  # fmt: skip


#: rows of the whitened signatures reduced at a time by the score tests (memory only: the
#: statistics are the same, to round-off, for any size)
CHUNK_ROWS = 1 << 15
#: candidate columns whitened at a time (memory only)
WHITEN_COLUMNS = 8


def reduced(sig: Signatures, noise, rw: dict) -> np.ndarray:
    """Triangular factor ``R`` of the whitened ``[signatures | residual]``, shape
    (k + 1, k + 1): ``[S | r] = Q·R`` with orthonormal ``Q``, so every inner product of
    columns, and of their projections off the first columns, is one of ``R``'s columns.

    The candidates' sensitivities are integrated here and formed, whitened and folded in
    one channel and at most :data:`CHUNK_ROWS` rows at a time.
    """
    from ..fit import sensitivities
    from ..fit.trf import fold_block

    cand = None
    if sig.pending is not None:
        probe, df, mains, sens_variants, sens_rtol = sig.pending
        cand = sensitivities(probe, df, mains, rtol=sens_rtol, variants=sens_variants)
    R: np.ndarray | None = None
    for c, m in noise.channels.items():
        fixed = sig.blocks[c]
        n, k1 = fixed.shape
        kc = len(cand.keys) if cand is not None else 0
        kd = sig.delay[c].shape[1] if sig.delay is not None else 0
        A = np.empty((n, k1 + kc + kd + 1), order="F")  # LAPACK's column order
        A[:, :k1] = fixed
        if cand is not None:
            dy = cand.channel(c)[1]  # a new array: weighted in place
            dy /= m.sigma
            for j in range(0, kc, WHITEN_COLUMNS):  # the whitening's copies a few columns wide
                A[:, k1 + j : k1 + min(j + WHITEN_COLUMNS, kc)] = m.whiten(
                    dy[:, j : j + WHITEN_COLUMNS]
                )
            del dy
        if sig.delay is not None:
            A[:, k1 + kc : k1 + kc + kd] = sig.delay[c]
        A[:, -1] = np.asarray(rw[c], float)
        for i in range(0, A.shape[0], CHUNK_ROWS):
            R = fold_block(R, A[i : i + CHUNK_ROWS])
    assert R is not None
    k1 = R.shape[1]
    if R.shape[0] < k1:
        R = np.vstack([R, np.zeros((k1 - R.shape[0], k1))])
    return R


def score_stories(sig: Signatures, resid, noise, *, alpha) -> Scores:
    """Score-test every candidate effect and every screened parameter against the null model.

    Parameters
    ----------
    sig : Signatures
        From :func:`signatures` at the null model (nominal, or with the effects added so
        far); its ``fixed`` keys are projected out of every signature.
    resid : dict
        The null model's residual per channel (the fit part of the record).
    noise : NoiseModel
    alpha : float
        Family-wise level of the score tests.
    """
    from scipy import stats

    rw = {c: m.whiten(np.asarray(resid[c], float) / m.sigma) for c, m in noise.channels.items()}
    R = reduced(sig, noise, rw)
    k_f = len(sig.fixed)
    # coordinates of the signatures projected off the fixed keys, and of the residual
    P, z = R[k_f:, :-1], R[k_f:, -1]
    lm_fixed = float(np.sum(R[:k_f, -1] ** 2)) if k_f else 0.0
    logN = math.log(sum(v.size for v in rw.values()))
    pars = []
    for i, key in enumerate(sig.screen):
        lm, est = _lm(P[:, k_f + i], z, False)
        pars.append({"key": key, "statistic": lm, "estimate": est})
    pars.sort(key=lambda d: -d["statistic"])
    best: dict = {}
    for e, shape, j in sig.variants:
        col = P[:, j]
        one_sided = spec_of(e).param(spec_of(e).main).rule == "nonnegative"
        lm, est = _lm(col, z, one_sided)
        if e not in best or lm > best[e]["lm"]:
            best[e] = {"lm": lm, "est": est, "shape": shape, "col": col}
    ranking = [_entry(e, best[e], logN) for e in sig.candidates]
    _collinear(ranking, {e: best[e]["col"] for e in sig.candidates})
    ranking.sort(key=lambda r: -r["score"])
    lm_crit = float(stats.chi2.isf(alpha / max(len(sig.variants), 1), 1))
    return Scores(ranking=ranking, parameters=pars, lm_crit=lm_crit, lm_fixed=lm_fixed,
                  columns={e: best[e]["col"] for e in sig.candidates})  # fmt: skip


def _entry(e, b, logN) -> dict:
    spec = spec_of(e)
    channel = split_key(e)[1]
    pars: dict[str, str | float] = {"channel": channel} if channel else {}
    pars |= {p.name: (p.default if p.default is not None else p.typical) for p in spec.params}
    pars[spec.main] = b["est"]
    for key, v in b["shape"].items():
        pars[key.split(".")[-1]] = v
    return {"effect": e, "score": b["lm"] - len(fitted_parameters(e)) * logN,
            "parameters": pars, "statistic": b["lm"], "refitted": False,
            "collinear_with": []}  # fmt: skip


def _collinear(ranking, cols) -> None:
    norms = {e: float(np.linalg.norm(v)) for e, v in cols.items()}
    for a in ranking:
        for b in ranking:
            ea, eb = a["effect"], b["effect"]
            if ea == eb or norms[ea] == 0 or norms[eb] == 0:
                continue
            if abs(float(cols[ea] @ cols[eb])) / (norms[ea] * norms[eb]) > COLLINEAR:
                a["collinear_with"].append(eb)
