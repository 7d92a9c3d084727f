"""Uncertainty and evidence of the diagnosis: standard errors, 95 % intervals, story weights,
unit mix-ups and provenance.

*Standard errors* come from the output-error Jacobian at the fitted values under the fitted
(whitened, coloured) noise model - the covariance ``s²·(JᵀJ)⁻¹`` of
:func:`ifmdh_tf.fit.fit`, with ``s²`` the reduced χ² - and the *interval* is
``value ± 1.96·stderr`` (normal approximation, not clipped to the parameter's range).  A
ranking entry that was not refitted gets the score test's one-step standard error of its
main parameter (``|estimate|/√statistic``); its shape parameters, taken from a grid, get
none.

*Evidence weights* compare the stories by BIC: with ``ΔBIC_i`` the improvement of story
``i`` over the nominal model (0 for the nominal model itself), ``w_i ∝ exp(ΔBIC_i/2)``,
normalised (Akaike-style weights on the BIC; an approximation of the posterior odds when
every story is a priori equally likely).  The ΔBICs of effects added in later rounds add
to those of the rounds before.
"""

from __future__ import annotations

import hashlib
import math
from datetime import UTC, datetime

from ..physics.effects import split_key
from ..simulation.units import mixups

__all__ = ["Z95", "MIXUP_TOL", "interval", "fit_uncertainty", "score_uncertainty",
           "effect_entry", "ranked", "story_dbic", "runner_up", "story_weights", "unit_notes",
           "provenance"]  # fmt: skip

#: two-sided 95 % quantile of the normal distribution
Z95 = 1.959963984540054
#: a gain's factor (1 + gain) within this relative distance of a unit factor is a mix-up
MIXUP_TOL = 0.03


def interval(value: float, stderr: float) -> list:
    """``[value − 1.96·stderr, value + 1.96·stderr]``.

    Examples
    --------
    >>> from ifmdh_tf.diagnosis.evidence import interval
    >>> [round(v, 3) for v in interval(5.0, 0.1)]
    [4.804, 5.196]
    """
    return [value - Z95 * stderr, value + Z95 * stderr]


def fit_uncertainty(fit, prefix: str | None = None, keys=None) -> tuple[dict, dict]:
    """``(stderr, interval)`` of a fit's keys; with ``prefix`` (``effects.NAME.``) only the
    keys under it, named by their last part (the names of a ``parameters`` table); with
    ``keys`` only those."""
    se, iv = {}, {}
    for k, v in fit.values.items():
        if (prefix is not None and not k.startswith(prefix)) or (keys and k not in keys):
            continue
        name = k[len(prefix) :] if prefix is not None else k
        s = float(fit.stderr[k])
        se[name] = s
        iv[name] = interval(float(v), s)
    return se, iv


def score_uncertainty(entry: dict, main: str) -> tuple[dict, dict]:
    """``(stderr, interval)`` of a ranking entry's main parameter from its score test."""
    est = float(entry["parameters"][main])
    lm = float(entry["statistic"])
    s = abs(est) / math.sqrt(lm) if lm > 0 and est != 0 else math.inf
    return {main: s}, {main: interval(est, s)}


def effect_entry(story) -> dict:
    """An ``effects`` entry of the report: ``effect``, ``parameters``, ``stderr``,
    ``interval`` of an added story."""
    se, iv = fit_uncertainty(story.fit, f"effects.{story.name}.")
    return {
        "effect": split_key(story.name)[0],
        "parameters": story.params.effect(story.name).table,
        "stderr": se,
        "interval": iv,
    }


def ranked(entry: dict, refitted: dict) -> dict:
    """A ranking entry with ``stderr`` and ``interval`` beside its ``parameters``: from the
    refit when it was refitted in the first round, else from its score test."""
    from ..physics.effects import spec_of

    st = refitted.get(entry["effect"])
    if entry.get("refitted") and st is not None:
        se, iv = fit_uncertainty(st.fit, f"effects.{entry['effect']}.")
    else:
        se, iv = score_uncertainty(entry, spec_of(entry["effect"]).main)
    return {**entry, "stderr": se, "interval": iv}


def story_dbic(sel) -> dict:
    """ΔBIC over the nominal model of every story tried: ``nominal`` (0), ``parameters``
    (the declared keys alone), each effect set (its effect keys joined by ``+``)."""
    out = {"nominal": 0.0}
    base = 0.0
    if sel.null is not None:
        out["parameters"] = base = float(sel.null.dbic)
    for name, st in sel.first_round.items():
        out[name] = base + float(st.dbic)
    total, names = base, []
    for st in sel.added:
        total += float(st.dbic)
        names.append(st.name)
        out["+".join(names)] = total
    return out


def runner_up(weights: dict, dbic: dict, margin: float, notes: list) -> list:
    """A note when the runner-up story is within ``margin`` (ΔBIC) of the best and no note
    in ``notes`` names it yet."""
    if len(dbic) < 2:
        return []
    (best, b), (second, r) = sorted(dbic.items(), key=lambda kv: -kv[1])[:2]
    if b - r >= margin or any(second in n for n in notes):
        return []
    return [f"the evidence is split: {best} (weight {weights[best]:.2f}) and {second} "
            f"(weight {weights[second]:.2f}) are within ΔBIC {b - r:.1f} of each other "
            f"(margin {margin:g}); the verdict is not decisive"]  # fmt: skip


def story_weights(dbic: dict) -> dict:
    """Normalised ``exp(ΔBIC/2)`` of ``{story: ΔBIC over the nominal model}``.

    Examples
    --------
    >>> from ifmdh_tf.diagnosis.evidence import story_weights
    >>> w = story_weights({"nominal": 0.0, "a": 20.0, "b": 18.0})
    >>> round(w["a"], 3), round(w["b"], 3), w["nominal"] < 1e-4
    (0.731, 0.269, True)
    """
    finite = {k: v for k, v in dbic.items() if math.isfinite(v)}
    if not finite:
        return {k: 0.0 for k in dbic}
    top = max(finite.values())
    raw = {k: (math.exp(0.5 * (v - top)) if math.isfinite(v) else 0.0) for k, v in dbic.items()}
    tot = sum(raw.values())
    return {k: v / tot for k, v in raw.items()}


def _near(ratio: float, table: dict):
    for f, unit in table.items():
        if abs(ratio / f - 1.0) < MIXUP_TOL:
            return f, unit
    return None


def unit_notes(effects: list, recalibrated: dict, nominal: dict) -> list:
    """Notes for a fitted sensor gain or recalibrated value that sits near a unit factor
    (``1 + gain``, or fitted/nominal, within :data:`MIXUP_TOL` of 10, 1000, 145.04, 9.549,
    60, their inverses, ...): a unit mixed up rather than a fault.

    Examples
    --------
    >>> from ifmdh_tf.diagnosis.evidence import unit_notes
    >>> unit_notes([{"effect": "sensor_gain", "parameters": {"channel": "p_MPa",
    ...             "gain": 9.02}}], {}, {})
    ['p_MPa reads 10.02 x the model: a pressure logged in bar?']
    """
    notes = []
    what = {"p": "a pressure", "q": "a flow", "n": "a speed", "T": "a torque"}
    for e in effects:
        if split_key(e["effect"])[0] != "sensor_gain":
            continue
        ch = e["parameters"]["channel"]
        ratio = 1.0 + float(e["parameters"]["gain"])
        hit = _near(ratio, mixups(ch))
        if hit is None:
            continue
        kind = what.get(ch.split("_")[0], "a value")
        why = f"{kind} logged in {hit[1]}?" if hit[1] else "a unit mixed up?"
        notes.append(f"{ch} reads {ratio:.4g} x the model: {why}")
    for k, v in recalibrated.items():
        v0 = float(nominal.get(k, 0.0))
        if v0 and v / v0 > 0:
            hit = _near(v / v0, mixups(""))
            if hit is not None:
                notes.append(f"{k} was recalibrated to {v / v0:.4g} x its nominal value: a "
                             "unit mixed up (in the parameter file or the record)?")  # fmt: skip
    return notes


#: rows of a record written as CSV at a time for its digest (memory only: same digest)
CSV_ROWS = 10_000


def csv_sha256(df) -> str:
    """SHA-256 of ``df`` written as CSV (no index), written :data:`CSV_ROWS` rows at a time:
    pandas' CSV writer holds every value as a Python string, several times the frame.

    Examples
    --------
    >>> import hashlib, pandas as pd
    >>> df = pd.DataFrame({"time_s": [0.0, 0.1, 0.2], "p_MPa": [1.5, float("nan"), 2.0]})
    >>> csv_sha256(df) == hashlib.sha256(df.to_csv(index=False).encode()).hexdigest()
    True
    """
    h = hashlib.sha256()
    for i in range(0, max(len(df), 1), CSV_ROWS):
        h.update(df.iloc[i : i + CSV_ROWS].to_csv(index=False, header=i == 0).encode())
    return h.hexdigest()


def provenance(df, params, *, record: str | None = None, sha256: str | None = None) -> dict:
    """``version``, ``record`` (a file name, else ``<DataFrame>``), ``record_sha256`` (of the
    file's bytes, else of the frame written as CSV), ``params`` (a preset, a file, or the
    set's name) and ``created`` (UTC, ISO 8601)."""
    from .._version import __version__

    if sha256 is None:
        sha256 = csv_sha256(df)
    src = getattr(params, "source", None)
    return {"version": __version__, "record": record or "<DataFrame>", "record_sha256": sha256,
            "params": str(src) if src else str(getattr(params, "name", params)),
            "created": datetime.now(UTC).isoformat(timespec="seconds")}  # fmt: skip
