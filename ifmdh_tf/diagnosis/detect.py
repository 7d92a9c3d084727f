"""Detection stage: is there more in a residual than its noise, and where?

The statistic is a *penalised smooth correction* on the whitened residual: with the noise
model of :mod:`~ifmdh_tf.diagnosis.noise`, the whitened DCT coefficients ``u_k`` of pure
noise are independent N(0, 1).  The leading ``K`` of them (:func:`smooth_order`: frequencies
up to ``f_c = 2 Hz`` for records of up to 100 s; ``K`` is capped at 400, so longer records get
``f_c = 200/T Hz``, 0.48 Hz for T = 417 s) hold the best smooth correction of the record; its
improvement
``Σ_{k<k'} u_k²`` for k' = 1, 2, 4, …, K must beat both the BIC penalty ``k'·ln n`` and the
Bonferroni χ²_{k'} quantile at ``alpha`` over the orders tried.  On noise of the model's
spectrum - white or coloured - it fires with probability at most ``alpha``.

``regions`` are the windows where the whitened residual's sum of squares exceeds its χ²
quantile (:func:`regions`).

Examples
--------
>>> import numpy as np
>>> from ifmdh_tf.diagnosis.noise import ChannelNoise
>>> from ifmdh_tf.diagnosis.detect import smooth_test
>>> rng = np.random.default_rng(1)
>>> nm = ChannelNoise(white=0.1, ar=0.0, phi=0.0, dt=0.01)
>>> smooth_test(rng.normal(0, 0.1, 2000), nm, 40, 0.01).flag
False
>>> smooth_test(rng.normal(0, 0.1, 2000) + 0.02, nm, 40, 0.01).flag   # a 0.2σ offset
True
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .noise import ChannelNoise, NoiseModel, idct

__all__ = ["F_SMOOTH", "smooth_order", "SmoothTest", "smooth_test", "smooth_test_whitened",
           "Detection", "detect", "regions"]  # fmt: skip

#: cut-off frequency of the smooth residual model [Hz] (lower on long records: :func:`smooth_order`)
F_SMOOTH = 2.0


def smooth_order(n: int, duration: float) -> int:
    """Number ``K`` of DCT coefficients up to :data:`F_SMOOTH` (at least 4, at most n/4 and 400).

    The DCT-II coefficient k of a record of T seconds is at k/(2T) Hz, so ``K = 4·T`` reaches
    2 Hz; the cap of 400 lowers the band to 200/T Hz for T > 100 s.

    Examples
    --------
    >>> from ifmdh_tf.diagnosis.detect import smooth_order
    >>> smooth_order(10_000, 10.0), smooth_order(417_000, 417.0)    # 2 Hz; 400/(2·417 s)
    (40, 400)
    """
    return int(min(max(round(2 * F_SMOOTH * duration), 4), max(n // 4, 1), 400))


@dataclass(frozen=True)
class SmoothTest:
    """Smooth-correction statistic of one channel: best ΔBIC, excess over the bound, flag."""

    dbic: float
    excess: float
    flag: bool

    def to_dict(self) -> dict:
        return {"smooth_dbic": self.dbic, "excess": self.excess, "flag": self.flag}


def smooth_test(r, noise: ChannelNoise, K: int, alpha: float) -> SmoothTest:
    """The penalised smooth correction of residual ``r`` under ``noise`` at level ``alpha``."""
    r = np.asarray(r, float)
    return smooth_test_whitened(noise.whiten(r / noise.sigma), K, alpha)


def smooth_test_whitened(u, K: int, alpha: float) -> SmoothTest:
    """:func:`smooth_test` on whitened DCT coefficients ``u`` (independent N(0, 1) under the
    noise model)."""
    from scipy import stats

    u = np.asarray(u, float)
    n = u.size
    K = int(min(max(K, 1), n))
    cum = np.cumsum(u[:K] ** 2)
    ks = sorted({min(2**j, K) for j in range(0, int(math.log2(K)) + 2)})
    dbic = max(float(cum[k - 1]) - k * math.log(n) for k in ks)
    a_k = alpha / len(ks)
    excess = max(float(cum[k - 1]) - max(k * math.log(n), float(stats.chi2.isf(a_k, k)))
                 for k in ks)  # fmt: skip
    return SmoothTest(dbic=dbic, excess=excess, flag=bool(excess > 0))


@dataclass(frozen=True)
class Detection:
    """Result of :func:`detect`: per channel statistics and whether any channel fires."""

    tests: dict
    flag: bool

    def to_dict(self) -> dict:
        return {c: t.to_dict() for c, t in self.tests.items()}


def detect(resid: dict, noise: NoiseModel, alpha: float) -> Detection:
    """Smooth test on every channel at ``alpha`` split over the channels."""
    a_c = alpha / max(len(resid), 1)
    tests = {c: smooth_test(r, noise.channels[c], noise.smooth_order, a_c)
             for c, r in resid.items()}  # fmt: skip
    return Detection(tests=tests, flag=any(t.flag for t in tests.values()))


def regions(t, resid: dict, noise: NoiseModel, alpha: float = 0.01, window: float = 0.2) -> list:
    """Windows ``{channel, t_start, t_end}`` where the residual is beyond its noise.

    The whitened residual (back in the time domain) is independent N(0, 1) under the noise
    model; over each window of ``window`` seconds its sum of squares is χ² with as many
    degrees of freedom as samples, and a window is flagged beyond the χ² quantile at
    ``alpha`` over all windows and channels (Bonferroni).  Adjacent flagged windows merge.
    """
    from scipy import stats

    t = np.asarray(t, float)
    n = t.size
    L = int(max(5, round(window / max(float(np.mean(np.diff(t))), 1e-12))))
    n_w = max(n // L, 1)
    crit = float(stats.chi2.isf(alpha / (n_w * max(len(resid), 1)), L))
    out = []
    for ch, r in resid.items():
        m = noise.channels[ch]
        u = idct(m.whiten(np.asarray(r, float) / m.sigma))
        q = np.add.reduceat(u[: n_w * L] ** 2, np.arange(0, n_w * L, L))
        flag = q > crit
        i = 0
        while i < n_w:
            if not flag[i]:
                i += 1
                continue
            j = i
            while j + 1 < n_w and flag[j + 1]:
                j += 1
            out.append({"channel": ch, "t_start": float(t[i * L]),
                        "t_end": float(t[min((j + 1) * L, n) - 1])})  # fmt: skip
            i = j + 1
    out.sort(key=lambda d: (d["t_start"], d["channel"]))
    return out
