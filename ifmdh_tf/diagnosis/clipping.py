"""Clipping: samples where a sensor sat at the end of its range, found before any fit.

A channel is *clipped* at a value ``v`` when it holds ``v`` - its maximum or its minimum over
the record - for at least :data:`CLIP_RUN` consecutive samples, exactly, while the rest of
the channel is noisy (the lag-1 autocorrelation of its second differences is below
:data:`NOISY_CORR`: −2/3 for white noise, −1/2 for strongly coloured noise, near +1 for a
smooth noise-free trace, which can sit at its extreme for a while without any sensor limit;
second differences below 1e-8 of the channel's magnitude are rounding, not noise).
Those runs are masked: they take no part in the residuals, the noise estimate, the fits or
the tests (their residual is set to zero and the whitening ignores them), and a note names
the channel, the value and the share clipped (and says so when that share passes
:data:`MOSTLY`, half the channel).  A channel clipped at every sample (or constant) carries
nothing to fit: :func:`find_clipping` refuses it.

Examples
--------
>>> import numpy as np
>>> from ifmdh_tf.diagnosis.clipping import clipped_mask
>>> rng = np.random.default_rng(0)
>>> y = np.minimum(np.sin(np.linspace(0, 6, 600)) + rng.normal(0, 0.01, 600), 0.9)
>>> keep = clipped_mask(y)
>>> int((~keep).sum()) > 50, bool(np.all(y[~keep] == 0.9))
(True, True)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import DataError

__all__ = ["CLIP_RUN", "NOISY_CORR", "MOSTLY", "Clipping", "clipped_mask", "find_clipping"]

#: consecutive samples exactly at a channel's extreme that make a clipped run
CLIP_RUN = 5
#: the rest of the channel counts as noisy below this lag-1 autocorrelation of Δ²y
NOISY_CORR = -0.3
#: a channel clipped on more than this share of its samples gets a stronger note
MOSTLY = 0.5


def _runs(at: np.ndarray):
    """(start, stop) of the runs of True in a boolean array."""
    d = np.diff(np.concatenate([[0], at.astype(np.int8), [0]]))
    return zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1), strict=True)


def _noisy(y: np.ndarray) -> bool:
    d2 = np.diff(y, 2)
    if d2.size < 10:
        return False
    a, b = d2[:-1] - d2.mean(), d2[1:] - d2.mean()
    if not float(np.std(d2)) > 1e-8 * float(np.max(np.abs(y))):  # rounding, not noise
        return False
    den = float(np.sqrt((a @ a) * (b @ b)))
    return bool(den > 0 and float(a @ b) / den < NOISY_CORR)


def clipped_mask(y) -> np.ndarray:
    """Samples to keep (True) of one channel; False on clipped runs.

    Parameters
    ----------
    y : array_like
        One channel of a record (file units).

    Returns
    -------
    ndarray of bool
        All True unless the channel is clipped; all False for a constant channel.
    """
    y = np.asarray(y, float)
    keep = np.ones(y.size, bool)
    if y.size and float(np.max(y)) == float(np.min(y)):
        return ~keep
    for v in (float(np.max(y)), float(np.min(y))):
        for i, j in _runs(y == v):
            if j - i >= CLIP_RUN:
                keep[i:j] = False
    if not keep.all() and not _noisy(y[keep]):
        keep[:] = True  # a smooth, noise-free trace at its extreme: no sensor limit
    return keep


@dataclass(frozen=True)
class Clipping:
    """Clipped samples of a record: ``keep`` (channel -> bool mask) and the notes."""

    keep: dict
    notes: list

    def any(self) -> bool:
        return any(not k.all() for k in self.keep.values())


def find_clipping(df, channels, *, where: str = "record") -> Clipping:
    """The clipping of every channel of ``df``.

    Raises
    ------
    DataError
        For a channel clipped (or constant) at every sample.
    """
    keep, notes = {}, []
    for c in channels:
        y = df[c].to_numpy(float)
        k = clipped_mask(y)
        if not k.any():
            raise DataError(f"{where}: channel '{c}' reads {y[0]:.6g} at every sample (a sensor "
                            "at the end of its range, or dead): nothing to compare; drop it "
                            "from the record or the channels")  # fmt: skip
        keep[c] = k
        if not k.all():
            vals = sorted({float(v) for v in y[~k]})
            share = float(np.mean(~k))
            notes.append(f"{c} is clipped at {' and '.join(f'{v:.6g}' for v in vals)} "
                         f"({share:.1%} of the samples, runs of at least {CLIP_RUN}); those "
                         "samples are left out of the residuals, the noise estimate and the "
                         "fits" + ("; more than half of the channel is lost, what it says rests "
                                   "on the rest" if share > MOSTLY else ""))  # fmt: skip
    return Clipping(keep=keep, notes=notes)
