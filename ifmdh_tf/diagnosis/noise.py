"""Noise stage: a coloured-noise model of each channel, estimated from the residual.

A bench sensor's noise is rarely white: anti-aliasing filters, vibration and pump ripple
correlate neighbouring samples.  Each channel's noise is modelled as white noise plus a
first-order autoregressive (AR(1)) component,

    S(ω) = σ_w² + σ_a² / (1 − 2φ·cos ω + φ²),      ω = π·k/n  (DCT-II index k of n),

the spectrum seen by the orthonormal DCT-II coefficients ``d_k`` of the residual (for a
stationary process they are nearly independent with variance ``S(ω_k)``).  The three
numbers are fitted by Whittle's likelihood ``Σ ln S_k + d_k²/S_k`` over the coefficients
*above* the smooth band (``k ≥ K``: frequencies above the smooth residual model's band, 2 Hz
on records of up to 100 s),
where slowly varying model errors do not reach, and the AR part is kept only when it
lowers the BIC of that fit.  The white floor is searched on a log scale relative to the
AR level at zero frequency: at 1-2 kHz a strongly coloured channel's floor sits four
decades below that level, and a floor fitted too high makes the fit trade the correlation
time against it and extrapolate the wrong level into the smooth band.  The correlation
time is capped at ``1/(2π·f_c)`` (80 ms for f_c = 2 Hz): noise that stays correlated
for longer cannot be told from a model error on one record.  The model then extrapolates
the noise into the smooth band, where the detection and the information criterion look
for model errors.

Whitening divides each DCT coefficient by ``√S_k``: a σ-weighted residual becomes
independent unit-variance numbers, so the χ², the score tests and the BIC of the later
stages are those of the coloured noise.

Examples
--------
>>> import numpy as np
>>> from ifmdh_tf.diagnosis.noise import estimate_channel
>>> rng = np.random.default_rng(0)
>>> n, dt, tau = 8000, 1e-3, 0.02
>>> phi = np.exp(-dt / tau)
>>> e = rng.normal(0, 0.05, n)
>>> ar = np.zeros(n)
>>> for i in range(1, n):
...     ar[i] = phi * ar[i - 1] + e[i]
>>> nm = estimate_channel(ar + rng.normal(0, 0.2, n), smooth_order=32, dt=dt)
>>> round(nm.tau, 2), round(nm.white, 2)         # correlation time [s], white part
(0.02, 0.2)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

__all__ = ["ChannelNoise", "NoiseModel", "estimate_channel", "estimate_noise", "dct", "idct"]

#: the AR coefficient is kept below this (an AR(1) with φ → 1 is a random walk)
_PHI_MAX = 0.9995


def dct(x: np.ndarray) -> np.ndarray:
    """Orthonormal DCT-II along axis 0."""
    from scipy import fft

    return fft.dct(np.asarray(x, float), type=2, norm="ortho", axis=0)


def idct(d: np.ndarray) -> np.ndarray:
    """Inverse of :func:`dct`."""
    from scipy import fft

    return fft.idct(np.asarray(d, float), type=2, norm="ortho", axis=0)


@dataclass(frozen=True)
class ChannelNoise:
    """White-plus-AR(1) noise of one channel (file units).

    Attributes
    ----------
    white : float
        Standard deviation of the white part.
    ar : float
        Standard deviation of the AR(1) innovation (0: white noise).
    phi : float
        AR(1) coefficient per sample.
    dt : float
        Sample period [s].
    keep : ndarray of bool, optional
        Samples that count (False: clipped, see :mod:`~ifmdh_tf.diagnosis.clipping`);
        :meth:`whiten` zeroes the others in a signal of that length first.
    ar2, phi2 : float
        A second AR(1) component (innovation standard deviation and coefficient; 0: none),
        for noise with two correlation times.
    """

    white: float
    ar: float
    phi: float
    dt: float
    keep: np.ndarray | None = field(default=None, compare=False, repr=False)
    ar2: float = 0.0
    phi2: float = 0.0

    @property
    def sigma(self) -> float:
        """Total standard deviation of the noise."""
        return math.sqrt(self.white**2 + self.ar**2 / (1.0 - self.phi**2)
                         + self.ar2**2 / (1.0 - self.phi2**2))  # fmt: skip

    @property
    def tau(self) -> float:
        """Correlation time of the AR part [s] (0 for white noise)."""
        if self.ar == 0 or self.phi <= 0:
            return 0.0
        return -self.dt / math.log(self.phi)

    @property
    def tau2(self) -> float:
        """Correlation time of the second AR part [s] (0: none)."""
        if self.ar2 == 0 or self.phi2 <= 0:
            return 0.0
        return -self.dt / math.log(self.phi2)

    def psd(self, n: int) -> np.ndarray:
        """Variance of each of the ``n`` DCT-II coefficients of a noise record."""
        cw = np.cos(math.pi * np.arange(n) / n)
        out = self.white**2 + self.ar**2 / (1.0 - 2.0 * self.phi * cw + self.phi**2)
        if self.ar2:
            out = out + self.ar2**2 / (1.0 - 2.0 * self.phi2 * cw + self.phi2**2)
        return out

    def whiten(self, x: np.ndarray) -> np.ndarray:
        """Whitened DCT coefficients of a σ-weighted signal ``x`` (along axis 0).

        ``x`` is a residual or sensitivity divided by :attr:`sigma`; the result has unit
        variance per coefficient when ``x·sigma`` is this noise.
        """
        x = np.asarray(x, float)
        if self.keep is not None and x.shape[0] == self.keep.size:
            x = x * (self.keep[:, None] if x.ndim == 2 else self.keep)
        s = np.sqrt(self.psd(x.shape[0])) / self.sigma
        d = dct(x)  # a new array: divided in place
        d /= s[:, None] if d.ndim == 2 else s
        return d

    def to_dict(self) -> dict:
        return {"sigma": self.sigma, "white": self.white, "ar": self.ar, "phi": self.phi,
                "tau_s": self.tau, "ar2": self.ar2, "phi2": self.phi2,
                "tau2_s": self.tau2}  # fmt: skip


@dataclass(frozen=True)
class NoiseModel:
    """The noise stage's result: one :class:`ChannelNoise` per channel.

    Attributes
    ----------
    channels : dict
        Channel -> :class:`ChannelNoise`.
    smooth_order : int
        ``K``: DCT coefficients below it form the smooth band (excluded from the fit).
    """

    channels: dict
    smooth_order: int

    @property
    def sigma(self) -> dict:
        """Total σ per channel."""
        return {c: m.sigma for c, m in self.channels.items()}

    @property
    def whiten(self) -> dict:
        """Channel -> whitening callable (for :func:`ifmdh_tf.fit.fit`)."""
        return {c: m.whiten for c, m in self.channels.items()}

    def weighted(self, resid: dict) -> np.ndarray:
        """All channels' whitened residuals, stacked."""
        return np.concatenate([m.whiten(resid[c] / m.sigma) for c, m in self.channels.items()])

    def to_dict(self) -> dict:
        return {c: m.to_dict() for c, m in self.channels.items()}

    def with_keep(self, keep: dict | None) -> NoiseModel:
        """The same noise with the masks ``keep`` (channel -> bool array; None: none)."""
        keep = keep or {}
        return replace(self, channels={c: replace(m, keep=keep.get(c))
                                       for c, m in self.channels.items()})  # fmt: skip


def _cost(d2: np.ndarray, cosw: np.ndarray, phi: float, rho: float, w=None):
    """Whittle cost of one (φ, ρ) with the scale profiled out: ``(cost, c)``.

    The spectrum is ``c·(ρ + g(ω))``, ``g = (1 − φ)²/(1 − 2φ·cos ω + φ²)`` (1 at ω = 0):
    ``ρ`` is the white level relative to the AR part's level at zero frequency.  With ``w``,
    ``d2`` are means of bins of ``w`` ordinates (:func:`_binned`).
    """
    h = rho + (1.0 - phi) ** 2 / (1.0 - 2.0 * phi * cosw + phi**2)
    if w is None:
        m = d2.size
        c = float(np.mean(d2 / h))
        return m * math.log(max(c, 1e-300)) + float(np.sum(np.log(h))) + m, c
    M = float(np.sum(w))
    c = float(np.sum(w * d2 / h)) / M
    return M * math.log(max(c, 1e-300)) + float(np.sum(w * np.log(h))) + M, c


def _binned(d2: np.ndarray, cosw: np.ndarray):
    """Means of :data:`_BIN` neighbouring ordinates and their cos ω, with the bin sizes
    (a sufficient summary where the spectrum is smooth, for the searches), or None when too
    few ordinates."""
    m = d2.size
    nb = m // _BIN
    if nb < 16:
        return None
    return (d2[: nb * _BIN].reshape(nb, _BIN).mean(axis=1),
            cosw[: nb * _BIN].reshape(nb, _BIN).mean(axis=1), np.full(nb, float(_BIN)))  # fmt: skip


def grid_costs(d2: np.ndarray, cosw: np.ndarray, w, lts, lrs) -> np.ndarray:
    """The Whittle costs of :func:`_cost` on the grid ``log τ × log ρ`` (``lts`` × ``lrs``,
    τ in samples) at once: shape (len(lts), len(lrs)), one correlation time's spectra in one
    (len(lrs), ordinates) array.

    Examples
    --------
    >>> import numpy as np
    >>> cosw = np.cos(np.pi * np.arange(10, 400) / 400)
    >>> d2 = 1.0 + 0.1 * np.sin(np.arange(390.0)) ** 2
    >>> got = grid_costs(d2, cosw, None, [0.0, 1.0], [-1.0, 0.5])
    >>> ref = [[_cost(d2, cosw, np.exp(-1 / np.exp(a)), np.exp(b))[0] for b in (-1.0, 0.5)]
    ...        for a in (0.0, 1.0)]
    >>> bool(np.allclose(got, ref, rtol=1e-12))
    True
    """
    rho = np.exp(np.asarray(lrs, float))[:, None]
    out = np.empty((len(lts), len(lrs)))
    M = float(d2.size if w is None else np.sum(w))
    for i, lt in enumerate(lts):
        phi = math.exp(-1.0 / math.exp(float(lt)))
        h = rho + ((1.0 - phi) ** 2 / (1.0 - 2.0 * phi * cosw + phi**2))[None, :]
        if w is None:
            c = np.sum(d2 / h, axis=1) / M
            logs = np.sum(np.log(h), axis=1)
        else:
            c = np.sum(w * d2 / h, axis=1) / M
            logs = np.sum(w * np.log(h), axis=1)
        out[i] = M * np.log(np.maximum(c, 1e-300)) + logs + M
    return out


def _fit_ar(d2: np.ndarray, cosw: np.ndarray, tau_max: float):
    """Minimise the Whittle cost over log τ (samples) and log ρ: ``(cost, φ, ρ, c)`` (the
    search on bins of :data:`_BIN` ordinates, the cost returned on all of them).

    A coarse grid (correlation times from a third of a sample to ``tau_max``; white-to-AR
    ratios over ten decades, since a strongly coloured channel has a white floor many
    decades below its AR level at zero frequency) finds the basin, Nelder-Mead refines
    it inside the same box.
    """
    from scipy.optimize import minimize

    lt_lo, lt_hi = math.log(1.0 / 3.0), math.log(tau_max)
    lr_lo, lr_hi = math.log(1e-7), math.log(1e3)
    b = _binned(d2, cosw)
    db, cb, wb = b if b is not None else (d2, cosw, None)

    def cost(z):
        lt = min(max(z[0], lt_lo), lt_hi)
        lr = min(max(z[1], lr_lo), lr_hi)
        return _cost(db, cb, math.exp(-1.0 / math.exp(lt)), math.exp(lr), wb)[0]

    lts, lrs = np.linspace(lt_lo, lt_hi, 16), np.linspace(lr_lo, lr_hi, 21)
    costs = grid_costs(db, cb, wb, lts, lrs)
    i, j = np.unravel_index(int(np.argmin(costs)), costs.shape)  # the first of a tie
    lt, lr = float(lts[i]), float(lrs[j])
    res = minimize(cost, [lt, lr], method="Nelder-Mead",
                   options={"xatol": 1e-4, "fatol": 1e-6, "maxiter": 400})  # fmt: skip
    lt = min(max(float(res.x[0]), lt_lo), lt_hi)
    lr = min(max(float(res.x[1]), lr_lo), lr_hi)
    phi, rho = math.exp(-1.0 / math.exp(lt)), math.exp(lr)
    val, c = _cost(d2, cosw, phi, rho)
    return val, phi, rho, c


def estimate_channel(r, smooth_order: int, dt: float, phi_max: float | None = None):
    """Fit the white-plus-AR(1) model to one residual's coefficients ``k ≥ smooth_order``.

    Whittle's likelihood is minimised over the correlation time (from a third of a
    sample to the cap) and the white-to-AR level ratio, on a log grid refined by
    Nelder-Mead; the overall scale is profiled out exactly.  The AR part is kept only
    when it lowers the BIC of the band's fit.

    Parameters
    ----------
    r : array_like
        Residual (file units), uniformly sampled.
    smooth_order : int
        First DCT index of the fitted band.
    dt : float
        Sample period [s].
    phi_max : float, optional
        Largest AR coefficient allowed (default: a corner frequency at the top of the
        smooth band).

    Returns
    -------
    ChannelNoise
    """
    r = np.asarray(r, float)
    n = r.size
    K = int(min(max(smooth_order, 1), n // 2))
    d2 = dct(r)[K:] ** 2
    cosw = np.cos(math.pi * np.arange(K, n) / n)
    m = d2.size
    s0 = max(float(np.mean(d2)), 1e-300)
    white_cost = m * math.log(s0) + m
    if phi_max is None:
        phi_max = math.exp(-math.pi * K / n)
    phi_max = min(phi_max, _PHI_MAX)
    if phi_max <= 0.05:
        return ChannelNoise(white=math.sqrt(s0), ar=0.0, phi=0.0, dt=float(dt))
    tau_max = -1.0 / math.log(phi_max)
    cost, phi, rho, c = _fit_ar(d2, cosw, tau_max)
    if white_cost - cost < 2 * math.log(m):
        return ChannelNoise(white=math.sqrt(s0), ar=0.0, phi=0.0, dt=float(dt))
    # S = c·(ρ + (1 − φ)²/(1 − 2φ cos ω + φ²)): white² = c·ρ, ar² = c·(1 − φ)²
    one = ChannelNoise(white=math.sqrt(c * rho), ar=math.sqrt(c) * (1.0 - phi), phi=phi,
                       dt=float(dt))  # fmt: skip
    two = _fit_two(d2, cosw, tau_max, phi, rho)
    if two is None or cost - two[0] < TWO_GATE:  # two more numbers must pay for AIC
        return one
    _, p1, p2, rw, r2, c2 = two
    return ChannelNoise(white=math.sqrt(c2 * rw), ar=math.sqrt(c2) * (1.0 - p1), phi=p1,
                        ar2=math.sqrt(c2 * r2) * (1.0 - p2), phi2=p2, dt=float(dt))  # fmt: skip


#: the second AR part is kept when it lowers the Whittle cost (−2 log-likelihood) by more
#: than this: Akaike's 2 per number, not BIC's ln(m) - a second correlation time missed
#: makes the model extrapolate the wrong level into the smooth band (false alarms there on
#: 4 % of noise records with two correlation times under BIC, 1.3 % under AIC, at 1 %)
TWO_GATE = 4.0
#: periodogram ordinates averaged per bin in the search of the two-component model
_BIN = 8


def _g(cosw, phi):
    return (1.0 - phi) ** 2 / (1.0 - 2.0 * phi * cosw + phi**2)


def _cost_two(d2, cosw, w, phi1, phi2, rho_w, rho2):
    """Whittle cost of white + two AR(1) parts, ``c·(ρ_w + g(φ1) + ρ2·g(φ2))``, on bins of
    mean ordinates ``d2`` with ``w`` ordinates each (scale profiled out): ``(cost, c)``."""
    h = rho_w + _g(cosw, phi1) + rho2 * _g(cosw, phi2)
    M = float(np.sum(w))
    c = float(np.sum(w * d2 / h)) / M
    return M * math.log(max(c, 1e-300)) + float(np.sum(w * np.log(h))) + M, c


def _fit_two(d2, cosw, tau_max: float, phi: float, rho: float):
    """White noise plus two AR(1) parts (two correlation times), started from the one-part
    fit ``(φ, ρ)`` with a second part on a grid: ``(cost, φ1, φ2, ρ_w, ρ2, c)`` on all
    ordinates, or None.  The search runs on bins of :data:`_BIN` ordinates (their mean is a
    sufficient summary where the spectrum is smooth), the final cost on every ordinate."""
    from scipy.optimize import minimize

    m = d2.size
    b = _binned(d2, cosw)
    if b is None:
        return None
    db, cb, wb = b
    lt_lo, lt_hi = math.log(1.0 / 3.0), math.log(tau_max)
    lr_lo, lr_hi = math.log(1e-7), math.log(1e3)

    def unpack(z):
        lt1, lt2 = (min(max(v, lt_lo), lt_hi) for v in z[:2])
        lw, l2 = (min(max(v, lr_lo), lr_hi) for v in z[2:])
        return (math.exp(-1.0 / math.exp(lt1)), math.exp(-1.0 / math.exp(lt2)),
                math.exp(lw), math.exp(l2))  # fmt: skip

    def cost(z):
        return _cost_two(db, cb, wb, *unpack(z))[0]

    lt1 = math.log(max(-1.0 / math.log(max(phi, 1e-300)), 1.0 / 3.0)) if phi > 0 else lt_lo
    lw = math.log(max(rho, 1e-7))
    grid = np.linspace(lt_lo, lt_hi, 10)
    # the one-part fit beside a second part, and every pair of correlation times (the
    # one-part fit often sits between the two, a basin the pairs avoid)
    starts = [(lt1, b, lw, lr2) for b in grid for lr2 in np.log([1e-3, 1e-2, 0.1, 1.0, 10.0])]
    starts += [(a, b, lw, lr2) for i, a in enumerate(grid) for b in grid[i + 1 :]
               for lr2 in np.log([0.1, 1.0, 10.0])]  # fmt: skip
    res = minimize(cost, min(starts, key=cost), method="Nelder-Mead",
                   options={"xatol": 1e-4, "fatol": 1e-6, "maxiter": 800})  # fmt: skip
    p1, p2, rw, r2 = unpack(res.x)
    val, c = _cost_two(d2, cosw, np.ones(m), p1, p2, rw, r2)
    return val, p1, p2, rw, r2, c


def estimate_noise(resid: dict, smooth_order: int, dt: float, given: dict | None = None,
                   keep: dict | None = None):  # fmt: skip
    """The noise stage: a :class:`NoiseModel` of every channel's residual.

    ``given`` (channel -> σ, file units) replaces the estimate by known white noise.
    ``keep`` (channel -> bool array) masks clipped samples: they are zeroed before the fit
    and the levels scaled up by ``√(n/n_kept)`` (the zeros carry no variance).
    """
    out = {}
    keep = keep or {}
    for c, r in resid.items():
        k = keep.get(c)
        if given is not None:
            out[c] = ChannelNoise(white=float(given[c]), ar=0.0, phi=0.0, dt=float(dt), keep=k)
        elif k is None or k.all():
            out[c] = replace(estimate_channel(r, smooth_order, dt), keep=k)
        else:
            m = estimate_channel(np.asarray(r, float) * k, smooth_order, dt)
            g = math.sqrt(k.size / max(int(k.sum()), 1))
            out[c] = replace(m, white=m.white * g, ar=m.ar * g, ar2=m.ar2 * g, keep=k)
    return NoiseModel(channels=out, smooth_order=int(smooth_order))
