"""Stages 8-9 of the diagnosis for an unexplained record: where the gap sits (location) and
a term for it, added to the model, refitted and validated (proposal)."""

from __future__ import annotations

import dataclasses

from .evidence import fit_uncertainty
from .refit import chi2_of, noise_of, refit
from .validate import validate

__all__ = ["locate_and_propose"]


def locate_and_propose(su, m, sel, alpha, opts, band):
    """Stages 8-9 (location, proposal): where the gap sits and, for a balance equation,
    a term for it added to the model, refitted and validated; the strongest spectral lines of
    the whole-band stage (``band``) are tried as periodic inputs.  Returns
    ``(location, Proposal or None, notes)``."""
    from .detect import detect
    from .locate import locate

    # on the null model's residual: effects added on the way did not explain the record,
    # and they may have absorbed part of what is missing (a pressure offset looks like
    # motor friction on the pressure channel alone)
    base = sel.null.params if sel.null is not None and sel.null.dbic > 0 else su.params
    found: dict = {}
    r_base = m.resid(base)
    freqs = sorted({round(d["f_Hz"], 6) for d in band.lines[:2]})  # the strongest lines
    location = locate(su, base, r_base, sel.noise0, opts, inputs=found, frequencies=freqs,
                      smooth=not freqs or detect(r_base, sel.noise0, alpha).flag)  # fmt: skip
    if not location or location[0]["equation"] not in found:
        return location, None, []
    eq = location[0]["equation"]
    # the strongest line, and the located input's own dominant frequency: a lightly damped
    # mode rung by a slow unmeasured load shows as a line, while the gap is the slow input
    best, notes = None, []
    for f in (freqs[:1] + [None]) if freqs else [None]:
        prop, more = _proposal(su, m, sel, base, eq, found[eq], alpha, opts, [f])
        if prop is not None and (best is None or _dbic(prop) > _dbic(best)):
            best, notes = prop, more
    return location, best, notes


def _dbic(prop) -> float:
    return float("-inf") if prop.dbic is None else float(prop.dbic)


def _proposal(su, m, sel, base, eq, d, alpha, opts, freq):
    """The located input ``d`` of ``eq`` as an ``extra_term`` of ``base``: the best two 1-,
    2-, ... term regressions refitted by output error on the fit part (coefficients, and the
    frequency of a sine), the better kept, until one more term does not pay its BIC
    penalty; then the held-out check of the validation stage."""
    from .propose import ALTERNATIVES, MAX_TERMS, propose

    chi2_base = chi2_of(sel.noise0, m.resid(base))
    best = None
    for k in range(1, MAX_TERMS + 1):
        props = [propose(base, su.fit_df, eq, d, terms=k, rank=r, frequency=freq[0])
                 for r in range(ALTERNATIVES)]  # fmt: skip
        props = [p for p in props if p is not None and len(p.coefficients) == k]
        cands = [_refit_term(su, base, p, sel.noise0, chi2_base, opts) for p in props]
        fitted = [c for c in cands if c.dbic is not None]
        if not fitted:  # no subset of this size, or every refit failed
            best = best or (cands[0] if cands else None)
            break
        cand = max(fitted, key=lambda c: c.dbic)
        if best is not None and cand.dbic <= best.dbic:
            break
        best = cand
    if best is None:
        return None, []
    noise = noise_of(su, m.resid(best.params), su.noise_given)
    val = validate(su.val_df, su.val_start, su.params, best.params, noise, alpha=alpha,
                   rtol=opts["rtol"], source=su.val_source)  # fmt: skip
    best = dataclasses.replace(best, validation=val)
    shrink = ", ".join(f"{c} {val.nrmse_before[c]:.3g} → {val.nrmse_after[c]:.3g}"
                       for c in su.channels)  # fmt: skip
    how = ("refitted on the fit part" if best.dbic is not None
           else "with its regression values (the refit failed)")  # fmt: skip
    notes = [f"proposed term for the {eq} balance, added to the model as "
             f"[effects.extra_term] {how}: {best.text} (the regression's R² = {best.r2:.2f} "
             f"of the estimated input); held-out nrmse ({val.source}) before → after: "
             f"{shrink}; a proposal, not a catalogue effect, so the verdict stays "
             "unexplained"]  # fmt: skip
    return best, notes


def _refit_term(su, base, prop, noise, chi2_base, opts):
    """``prop`` added to ``base`` and refitted (its regression values if the refit fails).

    The ``--recalibrate`` keys are refitted with it, as with every candidate effect: fitted
    without the term they absorbed part of the gap (a damping moved to mimic a load torque),
    and held fixed they would make the proposal carry a term that only undoes that.
    """
    start = prop.apply(base)
    bounds = {}
    if prop.periodic:  # the spectral peak is good to about one resolution bin, 1/T
        f, df_ = prop.frequency, 1.0 / su.duration
        bounds[f"effects.{prop.effect}.frequency"] = (max(f - df_, 0.0), f + df_)
    keys = tuple(prop.keys) + tuple(k for k in su.recalibrate if k not in prop.keys)
    st = refit(f"proposal:{prop.effect}", su.fit_df, start, keys, noise,
               chi2_before=chi2_base, bounds=bounds, k_new=len(prop.keys), **opts)  # fmt: skip
    if st is None:
        return dataclasses.replace(prop, params=start)
    se, iv = fit_uncertainty(st.fit, f"effects.{prop.effect}.")
    return dataclasses.replace(prop.refitted(st.params, st.dbic), stderr=se, interval=iv)
