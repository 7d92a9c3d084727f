"""The diagnosis report: the ``diagnose --json`` object and its table, figure and repr."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

__all__ = ["DiagnosisReport", "FIELDS"]

#: the keys of :meth:`DiagnosisReport.to_dict`, in order
FIELDS = ("significant", "effect", "explained", "parameters", "nrmse_before", "nrmse_after",
          "ranking", "regions", "recalibrated", "verdict", "effects", "validation",
          "location", "notes", "proposal", "stderr", "interval", "recalibrated_stderr",
          "recalibrated_interval", "evidence", "columns", "provenance", "lines")  # fmt: skip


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
    """Result of :func:`ifmdh_tf.diagnose`.

    Attributes
    ----------
    significant : bool
        The nominal model disagrees with the data beyond its noise.
    verdict : str
        ``"consistent"`` (nothing to explain), ``"parameters"`` (the declared parameters
        re-fitted alone explain it), ``"effects"`` (added effects explain it) or
        ``"unexplained"``.
    effect : str or None
        The first effect added (or None).
    effects : list of dict
        Every effect added, in order: ``effect``, ``parameters``.
    explained : bool
        What is left is consistent with noise, on the fit part (over the whole band: the
        smooth test, no spectral line, no broadband excess) and on the held-out data, and no
        simpler story (a nominal parameter) or pinned parameter casts doubt on it.
    parameters : dict
        Fitted values of the parameters of ``effect``, ``name -> value``.  Named as its
        field of the ``diagnose --json`` object (each attribute is one), where other results
        say ``values`` (docs/api.md, "Vocabulary").
    nrmse_before, nrmse_after : dict
        Per channel, nominal and diagnosed model on the whole record.
    ranking : list of dict
        Every candidate of the first selection round, best first: ``effect``, ``score``
        (ΔBIC: exact for ``refitted`` ones, the score-test approximation otherwise),
        ``parameters``, ``statistic``, ``refitted``, ``collinear_with``.
    regions : list of dict
        ``channel``, ``t_start``, ``t_end`` where the nominal residual is beyond its noise.
    recalibrated : dict
        Re-fitted declared parameters.
    stderr, interval : dict
        Beside ``parameters``: the standard error and the 95 % interval ``[lo, hi]`` of each
        fitted parameter of ``effect`` (``effects``, ``ranking`` and ``proposal`` entries
        carry the same two beside their own ``parameters``).
    recalibrated_stderr, recalibrated_interval : dict
        The same beside ``recalibrated`` (kept apart, so ``recalibrated`` stays
        ``key -> value``).
    evidence : dict
        Story -> weight (normalised ``exp(ΔBIC/2)``): ``nominal``, ``parameters``, each
        effect tried in the first round and each set of effects added (keys joined by ``+``).
    columns : dict
        ``used`` (the columns the diagnosis read), ``converted`` (original -> canonical
        name, for a column in another unit) and ``ignored`` (every other column).
    provenance : dict
        ``version``, ``record``, ``record_sha256``, ``params``, ``created`` (UTC).
    validation : dict
        ``t_start``, ``t_end``, ``nrmse_before``, ``nrmse_after`` on the held-out data.
    location : list of dict
        ``equation`` (a balance equation or ``sensor:CHANNEL``) and ``share`` of what is
        left unexplained, largest first (empty unless the verdict is ``unexplained``).
    notes : list of str
    lines : list of dict
        Spectral lines left in the diagnosed model's residual above the smooth band (the
        whole-band stage, :mod:`ifmdh_tf.diagnosis.band`): ``channel``, ``f_Hz``,
        ``amplitude`` (the channel's file unit), ``near`` (the nearest physical frequency
        within max(2 bins, 2 %), e.g. ``"pump shaft 1×"``, or None).  Empty when none.
    proposal : dict or None
        For an ``unexplained`` record located at a balance equation: the term proposed for
        it, added to the model as ``[effects.extra_term]`` and refitted on the fit part -
        ``effect`` (``"extra_term"``), ``parameters`` (its table: ``equation``, the non-zero
        coefficients, ``frequency``), ``regression`` (the sparse regression's coefficients,
        before the refit), ``r2`` (of that regression on the estimated unknown input),
        ``formula``, ``dbic`` (of the refit) and ``validation`` (``t_start``, ``t_end``,
        ``nrmse_before`` of the nominal model, ``nrmse_after`` with the term, on the
        held-out data).  None otherwise.
    noise : dict
        Noise model per channel (σ, white, AR part, correlation time).
    estimates : dict
        ``key -> (value, stderr)`` (SI) of every key fitted in the story the record
        supports: the declared parameters and the added effects' fitted parameters
        (``effects.NAME.PARAM``, ``effects.NAME.CHANNEL.PARAM`` for a per-channel effect),
        from the last effect's joint fit, else from the declared parameters' own fit -
        also when the verdict is ``consistent`` (``recalibrated`` is then empty).  Not part
        of :meth:`to_dict`; what ``ifmdh monitor`` trends.
    params_nominal, params_augmented : Params
    params_proposed : Params or None
        The null model (nominal or recalibrated) with the proposed term.
    data, nominal, augmented : DataFrame
    """

    # set by the pipeline through __init__(**kw); declared for the type checker
    significant: Any
    effect: Any
    explained: Any
    parameters: Any
    nrmse_before: Any
    nrmse_after: Any
    ranking: Any
    regions: Any
    recalibrated: Any
    stderr: Any
    interval: Any
    recalibrated_stderr: Any
    recalibrated_interval: Any
    evidence: Any
    columns: Any
    provenance: Any
    verdict: Any
    effects: Any
    validation: Any
    location: Any
    notes: Any
    proposal: Any
    lines: Any
    params_proposed: Any
    noise: Any
    noise_floor: Any
    estimates: Any
    statistics: Any
    channels: Any
    params_nominal: Any
    params_augmented: Any
    data: Any
    nominal: Any
    augmented: Any
    timing: Any

    def __init__(self, **kw):
        self.__dict__.update(kw)

    def to_dict(self) -> dict:
        """The ``diagnose --json`` object (the report fields of docs/diagnose.md)."""
        return _clean({k: getattr(self, k) for k in FIELDS})

    def details(self) -> dict:
        """:meth:`to_dict` plus the noise model, the statistics and the timing."""
        out = self.to_dict()
        out.update(_clean({"noise": self.noise, "noise_floor": self.noise_floor,
                           "statistics": self.statistics, "timing_s": self.timing}))  # fmt: skip
        return out

    def to_dataframe(self) -> pd.DataFrame:
        """Per channel: σ, noise floor, nrmse before/after, held-out nrmse before/after."""
        rows = {}
        for c in self.channels:
            rows[c] = {
                "sigma": self.noise[c]["sigma"],
                "noise_tau_s": self.noise[c]["tau_s"],
                "noise_floor": self.noise_floor[c],
                "nrmse_before": self.nrmse_before[c],
                "nrmse_after": self.nrmse_after[c],
                "holdout_before": self.validation["nrmse_before"][c],
                "holdout_after": self.validation["nrmse_after"][c],
            }
        return pd.DataFrame.from_dict(rows, orient="index").rename_axis("channel")

    @property
    def params_saved(self):
        """What :meth:`save_model` writes: the model with the proposed term when there is
        one, else the diagnosed model."""
        return self.params_proposed if self.params_proposed is not None else self.params_augmented

    def save_model(self, path):
        """Write the diagnosed model (with its ``[effects.*]`` tables) as a parameter file;
        for a record with a proposed term, the null model with that term
        (``[effects.extra_term]``), which ``ifmdh simulate --params`` then reproduces."""
        from ..parameters.files import save_params

        prov = getattr(self, "provenance", None) or {}
        comment = "diagnosed by ifmdh_tf: " + ", ".join(f"{k} = {v}" for k, v in prov.items())
        return save_params(self.params_saved, path, comment=comment if prov else None)

    def plot(self, channels=None, *, ax=None):
        """Measured, nominal and diagnosed traces per channel; shaded where the nominal
        residual is beyond the noise.  Returns the Figure."""
        from ..support.plotting import plot_records

        channels = list(channels or self.channels)
        names = [e["effect"] for e in self.effects]
        label = ("with " + " + ".join(names) if names else
                 ("recalibrated" if self.recalibrated else "diagnosed (= nominal)"))  # fmt: skip
        recs = {"measured": self.data, "nominal": self.nominal, label: self.augmented}
        fig = plot_records(recs, channels, regions=self.regions, ax=ax)
        which = f" ({', '.join(names)})" if names else ""
        fig.suptitle(f"diagnosis: {self.verdict}{which}", fontsize="medium")
        return fig

    def __repr__(self):
        lines = [f"<DiagnosisReport: significant={self.significant}, effect={self.effect!r}, "
                 f"explained={self.explained}, verdict={self.verdict!r}"]  # fmt: skip
        for e in self.effects:
            lines.append(f"  {e['effect']}: " + ", ".join(
                f"{k}={v}" if isinstance(v, str) else f"{k}={v:.4g}"
                for k, v in e["parameters"].items()))  # fmt: skip
        if self.recalibrated:
            lines.append("  recalibrated: " + ", ".join(f"{k}={v:.4g}" for k, v in
                                                        self.recalibrated.items()))  # fmt: skip
        lines.append("  channel      nrmse before -> after   (noise floor)   held out")
        v = self.validation
        for c in self.channels:
            lines.append(f"  {c:11s}  {self.nrmse_before[c]:10.4f} -> {self.nrmse_after[c]:8.4f}"
                         f"   ({self.noise_floor[c]:.4f})   {v['nrmse_before'][c]:.4f} -> "
                         f"{v['nrmse_after'][c]:.4f}")  # fmt: skip
        lines.append("  ranking: " + ", ".join(
            f"{r['effect']} ({r['score']:.1f}{'*' if r['refitted'] else ''})"
            for r in self.ranking[:5]))  # fmt: skip
        if self.location:
            lines.append("  location: " + ", ".join(f"{d['equation']} ({d['share']:.2f})"
                                                    for d in self.location))  # fmt: skip
        if self.proposal:
            pv = self.proposal.get("validation", {})
            held = ", ".join(f"{c} {pv['nrmse_before'][c]:.3g} -> {pv['nrmse_after'][c]:.3g}"
                             for c in self.channels) if pv else ""  # fmt: skip
            lines.append(
                f"  proposal ({self.proposal['parameters']['equation']}): "
                f"{self.proposal['formula']}" + (f"; held out {held}" if held else "")
            )
        if self.regions:
            lines.append(f"  {len(self.regions)} region(s), e.g. " + ", ".join(
                f"{r['channel']} {r['t_start']:.2f}-{r['t_end']:.2f} s"
                for r in self.regions[:3]))  # fmt: skip
        return "\n".join(lines) + ">"
