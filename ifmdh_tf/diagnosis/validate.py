"""Validation stage: does the gap shrink on data that no fit saw?

The held-out data are a second record (``--validate OTHER.csv``) or, by default, the last
30 % of the record, which the fits never see (they use the first 70 %).  Both models - the
nominal one and the diagnosed one - are simulated on the held-out record (for the default
split, the whole record, so the held-out part starts from the right state) and compared
there: nrmse before and after, and the smooth test of the detection stage on the
diagnosed model's held-out residual with the fit part's noise model.  The check *agrees*
when that residual is consistent with noise and no channel got worse.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import DataError
from ..fit import nrmse
from .detect import detect

__all__ = ["HOLDOUT", "Validation", "split", "validate"]

#: fraction of the record held out when no validation record is given
HOLDOUT = 0.3


@dataclass(frozen=True)
class Validation:
    """Result of :func:`validate` (times in the validation record's clock)."""

    t_start: float
    t_end: float
    nrmse_before: dict
    nrmse_after: dict
    consistent: bool
    agrees: bool
    source: str

    def to_dict(self) -> dict:
        return {"t_start": self.t_start, "t_end": self.t_end,
                "nrmse_before": dict(self.nrmse_before),
                "nrmse_after": dict(self.nrmse_after)}  # fmt: skip


def split(df, frac: float = HOLDOUT) -> int:
    """Index of the first held-out sample (the fit part is ``df.iloc[:index]``)."""
    n = len(df)
    i = int(round(n * (1.0 - frac)))
    if i < 50 or n - i < 20:
        raise DataError(f"record: {n} samples are too few to hold out its last {frac:.0%} for "
                        "validation (give --validate OTHER.csv or a longer record)")  # fmt: skip
    return i


def check_channels(val_df, channels) -> None:
    """A validation record must carry every channel of the diagnosis."""
    missing = [c for c in channels if c not in val_df]
    if missing:
        from ..simulation.data import output_columns

        have = ", ".join(output_columns(val_df)) or "no output channel"
        raise DataError(f"validation record: channel '{missing[0]}' of the record is missing "
                        f"(it has: {have})")  # fmt: skip


def validate(val_df, start: int, nominal, final, noise, *, alpha: float, rtol: float,
             source: str) -> Validation:  # fmt: skip
    """Compare ``nominal`` and ``final`` on ``val_df.iloc[start:]``."""
    from ..simulation.fast_path import simulate

    channels = list(noise.channels)
    y = {c: val_df[c].to_numpy(float)[start:] for c in channels}
    sim0 = simulate(nominal, val_df, rtol=rtol)
    sim1 = sim0 if final is nominal else simulate(final, val_df, rtol=rtol)
    before = {c: nrmse(y[c], sim0[c].to_numpy(float)[start:]) for c in channels}
    after = {c: nrmse(y[c], sim1[c].to_numpy(float)[start:]) for c in channels}
    resid = {c: y[c] - sim1[c].to_numpy(float)[start:] for c in channels}
    consistent = not detect(resid, noise, alpha).flag
    worse = any(after[c] > before[c] * 1.02 + 1e-12 for c in channels)
    t = val_df["time_s"].to_numpy(float)
    return Validation(t_start=float(t[start]), t_end=float(t[-1]), nrmse_before=before,
                      nrmse_after=after, consistent=consistent,
                      agrees=bool(consistent and not worse), source=source)  # fmt: skip
