"""The diagnosis pipeline: noise → detection → stories ranked → refits → naming →
validation → location, each stage a function with its own result (see
:mod:`ifmdh_tf.diagnosis`)."""

from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from ..errors import DataError, ParameterError, ResourceError
from ..fit import nrmse
from ..numeric import jit as _jit
from ..physics import model
from ..physics.effects import CANDIDATES, CATALOGUE, effect_keys, spec_of, split_key
from ..simulation import data
from ..simulation.fast_path import simulate
from . import evidence as ev
from .band import band_test, name_lines
from .detect import detect, regions, smooth_order
from .noise import NoiseModel
from .refit import chi2_of, effect_start, fitted_estimates, noise_of, pinned, refit, reweighted
from .report import DiagnosisReport
from .stories import SCREEN, score_stories, signatures
from .unexplained import locate_and_propose
from .validate import check_channels, split, validate

__all__ = ["diagnose", "Setup", "MAX_EFFECTS", "AMBIGUOUS_DBIC"]

#: forward selection adds at most this many effects
MAX_EFFECTS = 3
#: a simpler story within this ΔBIC of the best effect "explains the gap as well"
AMBIGUOUS_DBIC = 10.0
#: a declared key whose doubling moves the whitened record by less than this (in noise σ, summed
#: in quadrature over the record) cannot be informed by it
UNINFORMED = 0.1
#: screened single parameters refitted in full (the best by score test, plus mimicked ones)
SCREEN_REFITS = 1
#: a sample spacing may differ from the median spacing by this fraction
SPACING_TOL = 0.2
#: the progress bar appears once a diagnosis has run this long [s]
PROGRESS_DELAY = 3.0


@dataclass
class Setup:
    """Checked inputs: the record, its fit part, the held-out data, the candidates."""

    params: object
    df: pd.DataFrame
    fit_df: pd.DataFrame
    val_df: pd.DataFrame
    val_start: int
    val_source: str
    channels: list
    recalibrate: tuple
    candidates: tuple
    duration: float
    dt: float
    noise_given: dict | None = None
    notes: list = field(default_factory=list)
    keep: dict | None = None  # channel -> samples of df that count (False: clipped)
    keep_fit: dict | None = None
    val_keep: dict | None = None
    columns: dict = field(default_factory=dict)


def _check_record(df, channels):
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
    if t.size < 50:
        raise DataError(f"record: {t.size} samples; a diagnosis needs at least 50")
    dt = np.diff(t)
    med = float(np.median(dt))
    off = np.flatnonzero(np.abs(dt / med - 1.0) > SPACING_TOL)
    if off.size:
        i = int(off[0])
        raise DataError(f"record: the samples must be (nearly) uniformly spaced in time (the "
                        f"noise estimate and the residual spectrum assume it): data row {i + 2} "
                        f"comes {dt[i]:.6g} s after the one before, the median spacing is "
                        f"{med:.6g} s, the tolerance ±{SPACING_TOL:.0%}; put it on a uniform "
                        "grid with --resample HZ (resample=)")  # fmt: skip
    return channels


def _candidate_keys(effects, channels) -> tuple:
    """Effect keys of the candidates: a per-channel effect once per measured channel."""
    effects = CANDIDATES if effects is None else effects
    effects = tuple([effects] if isinstance(effects, str) else effects)
    keys = set()
    for e in effects:
        if split_key(e)[0] in CATALOGUE and CATALOGUE[split_key(e)[0]].user_term:
            raise ParameterError(f"'{e}' is a user term, not a candidate story; the diagnosis "
                                 "proposes one itself for an unexplained record")  # fmt: skip
        if e in CATALOGUE and CATALOGUE[e].per_channel:
            keys |= {f"{e}.{c}" for c in channels}
            continue
        try:
            spec_of(e)
        except KeyError:
            raise ParameterError(f"unknown effect '{e}'; the catalogue has: "
                                 f"{', '.join(CANDIDATES)}") from None  # fmt: skip
        keys.add(e)
    return tuple(k for k in effect_keys() if k in keys)


def public_entry(entry: dict) -> dict:
    """A ranking entry as reported: ``effect`` the catalogue name (a per-channel effect's
    ``channel`` is then among its ``parameters``)."""
    return {**entry, "effect": split_key(entry["effect"])[0]}


def _check_keys(recalibrate, effects, params, channels):
    from ..fit.problem import check_key

    recalibrate = tuple([recalibrate] if isinstance(recalibrate, str) else recalibrate)
    for k in recalibrate:
        check_key(k)
        if k.startswith("effects."):
            raise ParameterError(f"recalibrate takes nominal parameters; '{k}' is an effect "
                                 "parameter")  # fmt: skip
    if len(set(recalibrate)) != len(recalibrate):
        raise ParameterError(f"recalibration key listed twice in {list(recalibrate)}")
    effects = _candidate_keys(effects, channels)
    candidates = tuple(e for e in effects if params.effect(e) is None)
    skipped = [e for e in effects if params.effect(e) is not None]
    return recalibrate, candidates, skipped


def setup(data_df, params, *, effects, recalibrate, channels, validate_df, alpha,
          resample=None) -> Setup:  # fmt: skip
    """Stage 0: check everything (units converted, a grid resampled, clipping masked) and
    split off the held-out data."""
    from ..parameters.files import as_params
    from .clipping import find_clipping

    params = as_params(params)
    if not (0 < alpha < 0.5):
        raise ParameterError(f"alpha must be in (0, 0.5), got {alpha!r}")
    df = data.validate(data_df, need_time=True, need_inputs=True, where="record")
    data.warn_ignored(df, "record")
    pre: list[str] = []
    if resample is not None:
        df, pre = data.resample(df, resample, where="record")
    channels = _check_record(df, channels)
    clip = find_clipping(df, channels)
    recalibrate, candidates, skipped = _check_keys(recalibrate, effects, params, channels)
    if validate_df is None:
        start = split(df)
        fit_df, val_df, source = df.iloc[:start].reset_index(drop=True), df, "holdout"
    else:
        val_df = data.validate(validate_df, need_time=True, need_inputs=True,
                               where="validation record")  # fmt: skip
        if resample is not None:
            val_df, more = data.resample(val_df, resample, where="validation record")
            pre += more
        check_channels(val_df, channels)
        fit_df, start, source = df, 0, "validate"
    vclip = (
        clip if validate_df is None else find_clipping(val_df, channels, where="validation record")
    )
    t = fit_df["time_s"].to_numpy(float)
    notes = pre + clip.notes + ([f"already in the nominal model, not candidates: "
                                 f"{', '.join(skipped)}"] if skipped else [])  # fmt: skip
    cols = df.attrs.get("columns", {})
    used = ["time_s", *data.INPUT_COLUMNS, *channels]
    columns = {"used": used, "converted": dict(cols.get("converted", {})),
               "ignored": [c for c in df.columns if c not in used]}  # fmt: skip
    return Setup(params=params, df=df, fit_df=fit_df, val_df=val_df, val_start=start,
                 val_source=source, channels=channels, recalibrate=recalibrate,
                 candidates=candidates, duration=float(t[-1] - t[0]),
                 dt=float(np.mean(np.diff(t))), notes=notes, columns=columns,
                 keep=clip.keep if clip.any() else None,
                 keep_fit={c: k[: len(fit_df)] for c, k in clip.keep.items()}
                 if clip.any() else None,
                 val_keep=vclip.keep if vclip.any() else None)  # fmt: skip


class _Model:
    """Simulations of the fit part, cached per parameter set."""

    def __init__(self, su: Setup, rtol: float):
        self.su, self.rtol = su, rtol
        self.y = {c: su.fit_df[c].to_numpy(float) for c in su.channels}

    def resid(self, p) -> dict:
        sim = simulate(p, self.su.fit_df, rtol=self.rtol)
        keep = self.su.keep_fit or {}
        return {c: (self.y[c] - sim[c].to_numpy(float)) * keep.get(c, 1.0)
                for c in self.su.channels}  # fmt: skip


def _recalibrate(su, m, noise, sig, opts):
    """The "parameters" story: the declared keys re-fitted alone (or None)."""
    for k, size in sig.fixed_size.items():
        if not size > UNINFORMED:
            raise ParameterError(
                f"recalibrate: the record carries no information on '{k}' (zero sensitivity: "
                f"doubling it moves the record by {size:.2g} noise standard deviations); "
                "drop it from --recalibrate"
            )
    # converged tightly: a loosely converged null model would let every effect story "improve"
    # on it by finishing the declared parameters' fit
    tight = {**opts, "max_nfev": 3 * opts["max_nfev"], "ftol": 1e-9}
    st = refit("parameters", su.fit_df, su.params, su.recalibrate, noise,
               chi2_before=chi2_of(noise, m.resid(su.params)), **tight)  # fmt: skip
    if st is None:
        su.notes.append("recalibration failed; the nominal model is the null model")
    return st


def _try_effects(su, current, scores, noise, chi2_now, opts, top):
    """Refit the top candidates (and their collinear partners) on top of ``current``."""
    chosen = [r["effect"] for r in scores.ranking[:top]]
    for r in scores.ranking[:top]:
        chosen += [o for o in r["collinear_with"] if o not in chosen]
    stories = {}
    base_keys = current.keys if current is not None else ()
    start = current.params if current is not None else su.params
    base_init = dict(current.fit.values) if current is not None else {}
    for e in chosen[: top + 2]:
        entry = next(r for r in scores.ranking if r["effect"] == e)
        init, bnds = effect_start(e, entry, su.params, su.duration,
                                  profile=(su.fit_df, start, noise, opts["rtol"]))  # fmt: skip
        keys = tuple(base_keys) + tuple(init)
        st = refit(e, su.fit_df, start, keys, noise, chi2_before=chi2_now,
                   init={**base_init, **init}, bounds=bnds, k_new=len(init), **opts)  # fmt: skip
        if st is None:
            su.notes.append(f"refit of {e} failed")
            continue
        stories[e] = st
        entry["refitted"] = True
        entry["score"] = st.dbic
        eff = st.params.effect(e)
        entry["parameters"] = eff.table if eff is not None else entry["parameters"]
    scores.ranking.sort(key=lambda r: (not r["refitted"], -r["score"]))
    return stories


@dataclass
class Selection:
    """Result of the forward selection: the stories added, the first round's scores."""

    null: object  # Story of the declared parameters, or None
    added: list
    scores0: object
    noise0: object
    chi2_nominal: float
    significant: bool
    first_round: dict = field(default_factory=dict)


@contextlib.contextmanager
def _stage(name: str, df, channels):
    """Turn a MemoryError inside stage ``name`` into a :class:`ResourceError` naming the stage
    and the record's size (the innermost stage names itself)."""
    try:
        yield
    except ResourceError:
        raise
    except MemoryError as exc:
        n, c = len(df), len(channels)
        raise ResourceError(f"out of memory in the {name} stage of the diagnosis (record of {n} "
                            f"samples x {c} channels)") from exc  # fmt: skip


def _select(su, m, noise0, r0, alpha, opts, top, sens_rtol) -> Selection:
    """Stages 2-4: rank the stories, refit the best, add it, look again (forward selection)."""
    screen = () if su.recalibrate else tuple(SCREEN)  # declared keys replace the screen
    sig = signatures(su.params, su.fit_df, noise0, candidates=su.candidates,
                     fixed=su.recalibrate, screen=screen, duration=su.duration,
                     sens_rtol=sens_rtol)  # fmt: skip
    chi2_nom = chi2_of(noise0, r0)
    null = _recalibrate(su, m, noise0, sig, opts) if su.recalibrate else None
    resid = m.resid(null.params) if null is not None else r0
    if null is not None and null.dbic > 0:
        tight = {**opts, "max_nfev": 3 * opts["max_nfev"], "ftol": 1e-9}
        null, resid, _ = reweighted(su, m, null, tight)
    scores0 = score_stories(sig, resid, noise0, alpha=alpha)
    from scipy import stats

    lm_bound = float(stats.chi2.isf(alpha, max(len(su.recalibrate), 1)))
    recal_flag = bool(null is not None and null.dbic > 0 and scores0.lm_fixed > lm_bound)
    generic = detect(r0, noise0, alpha).flag
    sel = Selection(null=null, added=[], scores0=scores0, noise0=noise0, chi2_nominal=chi2_nom,
                    significant=generic or recal_flag)  # fmt: skip
    # with declared parameters, what the effects must explain is the recalibrated residual
    left = detect(resid, noise0, alpha).flag if null is not None else generic
    if not (left or scores0.flag) or not su.candidates:
        return sel
    current, scores, noise = null, scores0, noise0
    for rnd in range(MAX_EFFECTS):
        chi2_now = chi2_of(noise, resid)
        stories = _try_effects(su, current, scores, noise, chi2_now, opts, top)
        if rnd == 0:
            sel.first_round = stories
        if not stories:
            break
        best = max(stories.values(), key=lambda s: s.dbic)
        if best.dbic <= 0:
            break
        best, resid, noise = reweighted(su, m, best, opts)
        sel.added.append(best)
        sel.significant = sel.significant or scores.flag or generic
        current = best
        remaining = tuple(e for e in su.candidates if all(e != s.name for s in sel.added))
        if not detect(resid, noise, alpha).flag or not remaining or rnd + 1 == MAX_EFFECTS:
            break
        sig = signatures(best.params, su.fit_df, noise, candidates=remaining,
                         fixed=best.keys, duration=su.duration, sens_rtol=sens_rtol)  # fmt: skip
        scores = score_stories(sig, resid, noise, alpha=alpha)
        if not scores.flag:
            break
    return sel


def _doubts(su, sel, opts) -> list:
    """Stage 5 (naming): what casts doubt on the first effect - a pinned shape parameter,
    or a single nominal parameter that explains the gap as well (screened without
    ``--recalibrate``).  Returns the notes; empty means no doubt."""
    if not sel.added:
        return []
    first = sel.added[0]
    notes = []
    mimicked = []
    for s in sel.added:
        eff = s.params.effect(s.name)
        for key, side, mimic in pinned(s.name, eff.values, su.duration):
            notes.append(f"{s.name}: {key.split('.')[-1]} = {eff[key.split('.')[-1]]:.4g} is at "
                         f"the {'lower' if side == 'low' else 'upper'} end of its range"
                         + (f"; it then mimics a change of {mimic}" if mimic else ""))  # fmt: skip
            if mimic:
                mimicked.append(mimic)
    if su.recalibrate:
        return notes
    # a parameter whose score statistic is far below the effect's ΔBIC cannot match it
    logN = math.log(sum(len(su.fit_df) for _ in su.channels))
    keys = [d["key"] for d in sel.scores0.parameters[:SCREEN_REFITS]
            if d["statistic"] - logN > first.dbic - 5 * AMBIGUOUS_DBIC]  # fmt: skip
    keys += [k for k in mimicked if k not in keys]
    for key in keys:
        st = refit(f"parameter:{key}", su.fit_df, su.params, (key,), sel.noise0,
                   chi2_before=sel.chi2_nominal, **opts)  # fmt: skip
        if st is None or st.dbic < first.dbic - AMBIGUOUS_DBIC:
            continue
        v0 = float(su.params.to_dict()[key])
        v1 = st.fit.values[key]
        rel = f" ({(v1 / v0 - 1) * 100:+.1f} %)" if v0 else ""
        notes.append(f"a change of {key} alone, to {v1:.4g}{rel}, explains the gap as well as "
                     f"{first.name} (ΔBIC {st.dbic:.1f} vs {first.dbic:.1f}); re-run with "
                     f"--recalibrate {key} to compare them jointly")  # fmt: skip
    return notes


def _ambiguity(sel) -> list:
    if not sel.added:
        return _below_level(sel)
    first = sel.added[0]
    return [f"{first.name} and {o} explain the record about equally well (ΔBIC "
            f"{first.dbic:.1f} vs {st.dbic:.1f}); the naming is not decisive"
            for o, st in sel.first_round.items()
            if o != first.name and abs(first.dbic - st.dbic) < AMBIGUOUS_DBIC]  # fmt: skip


def _below_level(sel) -> list:
    """With recalibrated parameters and no effect added: a best candidate that BIC would take
    (score ΔBIC > 0) though its test is not significant - a small effect of that kind is not
    ruled out, and the recalibrated values may have absorbed it."""
    ranking = sel.scores0.ranking if sel.null is not None else []
    if not ranking or not ranking[0]["score"] > 0:
        return []
    r = ranking[0]
    ch = r["parameters"].get("channel")
    name = r["effect"] if ch is None else f"{r['effect']} on {ch}"
    return [f"{name} would lower the BIC (score ΔBIC {r['score']:.1f}) but is not significant "
            "at alpha; a small effect of that kind is not ruled out, and the recalibrated "
            "values may have absorbed it"]  # fmt: skip


def _verdict(significant, sel, explained) -> str:
    if not significant:
        return "consistent"
    return ("effects" if sel.added else "parameters") if explained else "unexplained"


@_jit.scoped
def diagnose(data_df: pd.DataFrame, params, *, effects=None, recalibrate=(), channels=None,
             validate=None, noise: dict | None = None, top: int = 3, alpha: float = 0.01,
             rtol: float = 1e-6, sens_rtol: float = 1e-5, max_nfev: int = 15,
             locate_gap: bool = True, resample: float | None = None,
             progress: bool | None = None, jit: bool | None = None) -> DiagnosisReport:  # fmt: skip
    """Find where the nominal model and a record disagree, and which story explains it.

    Parameters
    ----------
    data_df : DataFrame
        Measured record (``time_s``, ``f_s_Hz``, ``T_l_Nm`` and output channels),
        uniformly sampled.
    params : Params or str
        The nominal model (a preset name or parameter file also accepted).  Effects already
        in it are part of the nominal model, not candidates.
    effects : sequence of str, optional
        Candidate effects (default the whole catalogue).
    recalibrate : sequence of str
        Declared nominal parameters (dotted keys) that may be a few per cent off: re-fitted
        alone (the "parameters" story) and jointly with every candidate effect.
    channels : sequence of str, optional
        Channels to use (default every output channel of the record).
    validate : DataFrame, optional
        A second record for the held-out check (default: the record's last 30 %, which
        the fits then never see).
    noise : dict, optional
        Known white noise σ per channel (file units); default a white-plus-AR(1) model
        estimated from the residual.
    top : int
        Best-ranked candidates refitted in full per selection round.
    alpha : float
        Family-wise false-alarm level of each test.
    rtol, sens_rtol : float
        Solver tolerances of the simulations and of the sensitivity integrations.
    max_nfev : int
        Evaluation limit of each refit.
    locate_gap : bool
        For an unexplained record, estimate where the gap sits (location stage).
    resample : float, optional
        Put the record (and a ``validate`` record) on a uniform grid of this rate [Hz] by
        linear interpolation first (a jittered or gappy record; gaps longer than two
        samples are named in ``notes``).
    progress : bool, optional
        A progress bar of the stages on stderr, shown once a run has taken a few seconds
        (default: when stderr is a terminal).
    jit : bool, optional
        Every simulation and sensitivity on the compiled path (default ``IFMDH_TF_JIT``).

    Returns
    -------
    DiagnosisReport

    Examples
    --------
    A pump with 5 N·m of Coulomb friction that the nominal model lacks (Case 2 inputs,
    2 s at 100 Hz, pressure and shaft torque):

    >>> import ifmdh_tf
    >>> from ifmdh_tf import synthetic
    >>> from ifmdh_tf.paper import cases
    >>> p = ifmdh_tf.presets.paper()
    >>> truth = synthetic.hidden("coulomb_friction_pump", T_c=5.0)
    >>> rec = synthetic.record(truth, cases.case2_inputs(duration=2.0, sample_rate=100.0),
    ...                        channels=["p_MPa", "T_sh_Nm"], seed=5)
    >>> rep = ifmdh_tf.diagnose(rec, p)
    >>> rep.verdict, rep.effect, rep.explained
    ('effects', 'coulomb_friction_pump', True)
    >>> round(rep.parameters["T_c"])                   # N·m
    5
    """
    t0 = time.perf_counter()
    if not isinstance(top, int) or top < 1:
        raise ParameterError(f"top must be a positive integer, got {top!r}")
    bar = _progress(progress)
    with _stage("setup", data_df, channels or ()):
        su = setup(data_df, params, effects=effects, recalibrate=recalibrate, channels=channels,
                   validate_df=validate, alpha=alpha, resample=resample)  # fmt: skip
    if noise is not None:
        miss = [c for c in su.channels if c not in noise]
        if miss:
            raise ParameterError(f"noise level for channel '{miss[0]}' not given")
        if not all(math.isfinite(float(noise[c])) and float(noise[c]) > 0 for c in su.channels):
            raise ParameterError("noise levels must be positive and finite")
        su.noise_given = {c: float(noise[c]) for c in su.channels}
    m = _Model(su, rtol)
    with bar, _stage("noise", su.df, su.channels):
        bar.set_description("noise")
        r0 = m.resid(su.params)
        noise0 = noise_of(su, r0, su.noise_given)
        bar.update()
        opts = {"rtol": rtol, "sens_rtol": sens_rtol, "max_nfev": max_nfev}
        bar.set_description("selection")
        with _stage("selection", su.df, su.channels):
            sel = _select(su, m, noise0, r0, alpha, opts, top, sens_rtol)
        bar.update()
        bar.set_description("naming and validation")
        with _stage("naming and validation", su.df, su.channels):
            rep = _assemble(su, m, sel, alpha, opts, locate_gap, t0)
        bar.update()
    return rep


def _progress(progress: bool | None):
    """A tqdm bar of the three long stages on stderr, shown after :data:`PROGRESS_DELAY` s;
    off when ``progress`` is False, or None and stderr is not a terminal."""
    import sys

    from tqdm import tqdm

    if progress is None:
        progress = bool(getattr(sys.stderr, "isatty", lambda: False)())
    return tqdm(total=3, desc="diagnose", unit="stage", file=sys.stderr, delay=PROGRESS_DELAY,
                disable=not progress, leave=False)  # fmt: skip


def _story_of(sel):
    """The story whose parameters are the diagnosed model's."""
    return sel.added[-1] if sel.added else sel.null


def _final_params(su, sel):
    if sel.added:
        return sel.added[-1].params
    if sel.null is not None and sel.null.dbic > 0:
        return sel.null.params
    return su.params


def _assemble(su, m, sel, alpha, opts, locate_gap, t0) -> DiagnosisReport:
    """Stages 5-7: naming, validation, location; the report."""
    # the whole band: a line or broadband excess of the nominal residual is a gap too
    band = band_test(m.resid(su.params), sel.noise0, alpha)
    significant = bool(sel.significant or sel.added or band.flag)
    final = _final_params(su, sel) if significant else su.params
    resid = m.resid(final)
    noise = noise_of(su, resid, su.noise_given)
    consistent = not detect(resid, noise, alpha).flag
    band = band_test(resid, noise, alpha) if final is not su.params else band
    doubts = _doubts(su, sel, opts) if significant else []
    vkeep = {c: k[su.val_start :] for c, k in (su.val_keep or {}).items()}
    val = validate(su.val_df, su.val_start, su.params, final, noise.with_keep(vkeep),
                   alpha=alpha, rtol=opts["rtol"], source=su.val_source,
                   fit=_story_of(sel).fit if final is not su.params else None)  # fmt: skip
    added = [ev.effect_entry(s) for s in sel.added] if significant else []
    recal: dict = {}
    recal_se: tuple[dict, dict] = ({}, {})
    if significant and sel.null is not None and final is not su.params:
        recal = {k: float(final.to_dict()[k]) for k in su.recalibrate}
        recal_se = ev.fit_uncertainty(_story_of(sel).fit, None, keys=su.recalibrate)
    doubts += ev.unit_notes(added, recal, su.params.to_dict()) if significant else []
    explained = (not significant) or bool(consistent and val.agrees and not doubts
                                          and not band.flag)  # fmt: skip
    verdict = _verdict(significant, sel, explained)
    weights = ev.story_weights(ev.story_dbic(sel)) if significant else {"nominal": 1.0}
    notes = su.notes + doubts + _ambiguity(sel)
    notes += ev.runner_up(weights, ev.story_dbic(sel), AMBIGUOUS_DBIC, notes) if significant else []
    if significant and not consistent:
        notes.append("what is left on the fit part is beyond the noise")
    if significant and not val.agrees:
        why = "residual beyond noise" if not val.consistent else "a channel got worse"
        notes.append(f"held-out check ({val.source}): the gap does not close ({why})")
    location, proposal = [], None
    if verdict == "unexplained" and locate_gap:
        with _stage("location and proposal", su.df, su.channels):
            location, proposal, more = locate_and_propose(su, m, sel, alpha, opts, band)
        notes += more
    sim0 = simulate(su.params, su.df, rtol=opts["rtol"])
    sim1 = sim0 if final is su.params else simulate(final, su.df, rtol=opts["rtol"])
    keep = su.keep or {}
    ok = {c: keep.get(c, np.ones(len(su.df), bool)) for c in su.channels}
    lines, more = name_lines(band, final, su.df, sim1)
    notes += more
    y = {c: su.df[c].to_numpy(float) for c in su.channels}
    r_full = {c: (y[c] - sim0[c].to_numpy(float)) * ok[c] for c in su.channels}
    n = len(su.df)
    spread = {c: max(float(np.linalg.norm(y[c] - y[c].mean())), 1e-300) for c in su.channels}
    floor = {c: noise.channels[c].sigma * math.sqrt(n) / spread[c] for c in su.channels}
    t_full = su.df["time_s"].to_numpy(float)
    K_full = smooth_order(n, float(t_full[-1] - t_full[0]))
    noise_full = NoiseModel(channels=sel.noise0.channels, smooth_order=K_full).with_keep(su.keep)
    return DiagnosisReport(
        significant=significant, effect=added[0]["effect"] if added else None,
        explained=bool(explained), parameters=added[0]["parameters"] if added else {},
        nrmse_before={c: nrmse(y[c][ok[c]], sim0[c].to_numpy(float)[ok[c]]) for c in su.channels},
        nrmse_after={c: nrmse(y[c][ok[c]], sim1[c].to_numpy(float)[ok[c]]) for c in su.channels},
        ranking=[public_entry(ev.ranked(r, sel.first_round)) for r in sel.scores0.ranking],
        stderr=added[0]["stderr"] if added else {}, interval=added[0]["interval"] if added else {},
        recalibrated_stderr=recal_se[0], recalibrated_interval=recal_se[1],
        evidence=weights, columns=su.columns, provenance=ev.provenance(su.df, su.params),
        regions=regions(t_full, r_full, noise_full) if significant else [],
        recalibrated=recal, verdict=verdict, effects=added, validation=val.to_dict(),
        location=location, notes=notes, noise=noise.to_dict(), noise_floor=floor, lines=lines,
        proposal=proposal.to_dict() if proposal is not None else None,
        params_proposed=proposal.params if proposal is not None else None,
        statistics={"noise_nominal": sel.noise0.to_dict(), "chi2_nominal": sel.chi2_nominal,
                    "lm_crit": sel.scores0.lm_crit, "validation_consistent": val.consistent,
                    "consistent": consistent, "parameter_scores": sel.scores0.parameters},
        estimates=fitted_estimates(sel.added, sel.null), channels=su.channels,
        params_nominal=su.params, params_augmented=final, data=su.df,
        nominal=sim0, augmented=sim1, timing={"total": time.perf_counter() - t0},
    )  # fmt: skip
