"""Whole-band stage: spectral lines and broadband excess above the smooth band.

The detection stage (:mod:`.detect`) looks for smooth model errors below
:data:`~ifmdh_tf.diagnosis.detect.F_SMOOTH`; a load-torque ripple at 7 Hz or a flow ripple at
the pump shaft frequency sits above it, where the noise stage's fit would simply count it as
noise.  Two tests on the whitened residual (the noise model's whitening, back in the time
domain: independent N(0, 1) samples under the noise model) look there:

* **Lines.**  The periodogram ``I_j = abs(X_j)²/n`` of the whitened residual at the Fourier
  frequencies ``f_j = j/T`` above the smooth band and below Nyquist is, under the noise
  model, independent ``Exp(1)``.  Each ordinate is compared with the mean of its
  :data:`NEIGHBOURS` nearest ordinates on either side (skipping :data:`GUARD` bins next to it,
  where an off-bin line leaks): the ratio is ``F(2, 2M)`` for ``M`` neighbours, whatever a
  smooth misfit of the noise spectrum does to the level, and ``P(F > x) = (1 + x/M)^-M``.
  A line is an ordinate beyond the quantile at ``alpha`` split over every Fourier frequency
  tested and every channel (Bonferroni), so the family-wise false-alarm rate over all
  frequencies and channels is at most ``alpha``.  Its frequency is refined on the
  zero-padded periodogram, its amplitude (file unit) is the least-squares sine amplitude of
  the raw residual at that frequency.
* **Broadband excess.**  The whitened DCT coefficients above the smooth band, in octave
  bands ``[K, 2K), [2K, 4K), ...``: the sum of squares of a band of ``m`` coefficients is
  ``χ²_m``; a band beyond the quantile at ``alpha`` split over bands and channels fires.

``near`` names the nearest physical frequency within ``max(2 bins, 2 %)``
(:func:`physical_frequencies`): the shaft frequencies of e-motor, pump and hydraulic motor
and their harmonics, the piston frequency ``z_p × pump shaft``, the supply frequency and its
harmonics, the lightly damped modes (ζ < 0.2) of the linearisation at the record's mean
operating point.

Examples
--------
>>> import numpy as np
>>> from ifmdh_tf.diagnosis.noise import ChannelNoise
>>> from ifmdh_tf.diagnosis.band import line_test
>>> rng = np.random.default_rng(3)
>>> t = np.arange(2000) / 500.0
>>> nm = ChannelNoise(white=0.1, ar=0.0, phi=0.0, dt=0.002)
>>> line_test(rng.normal(0, 0.1, t.size), nm, 0.01)
[]
>>> [round(d["f_Hz"], 1) for d in line_test(rng.normal(0, 0.1, t.size)
...                                          + 0.03 * np.sin(2 * np.pi * 7.1 * t), nm, 0.01)]
[7.1]
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .detect import F_SMOOTH
from .noise import NoiseModel, idct

__all__ = ["NEIGHBOURS", "GUARD", "NEAR_REL", "NEAR_BINS", "MAX_LINES", "line_test",
           "broadband_test", "Band", "band_test", "physical_frequencies", "nearest",
           "band_notes", "name_lines", "sine_amplitude", "octave_bands", "HARMONICS",
           "LIGHT_DAMPING"]  # fmt: skip

#: periodogram ordinates on each side that set the local level of a line's bin
NEIGHBOURS = 24
#: bins next to the tested one left out of its local level (an off-bin line leaks there)
GUARD = 2
#: a line is "near" a physical frequency within max(NEAR_BINS bins, NEAR_REL of it)
NEAR_REL = 0.02
NEAR_BINS = 2
#: most lines reported per channel (the strongest)
MAX_LINES = 8
#: fewest Fourier frequencies above the smooth band for the line test to run
MIN_BINS = 2 * (NEIGHBOURS + GUARD)


def _white(r, m) -> np.ndarray:
    """The whitened residual in the time domain (independent N(0, 1) under the model)."""
    return idct(m.whiten(np.asarray(r, float) / m.sigma))


def _bins(n: int, dt: float) -> tuple[int, int]:
    """First and last+1 Fourier index tested: above the smooth band, below Nyquist."""
    T = n * dt
    j0 = int(math.floor(F_SMOOTH * T)) + 1
    j1 = (n - 1) // 2 + 1
    return j0, j1


def _local_level(I: np.ndarray, j0: int, j1: int) -> tuple[np.ndarray, np.ndarray]:
    """Mean of the neighbours of each ordinate in [j0, j1) and their number."""
    c = np.concatenate([[0.0], np.cumsum(I)])
    lo_all, hi_all = j0, j1
    idx = np.arange(j0, j1)
    # neighbours on each side, inside the tested range; shifted inwards at the edges
    a_lo = np.clip(idx - GUARD - NEIGHBOURS, lo_all, hi_all)
    a_hi = np.clip(idx - GUARD, lo_all, hi_all)
    b_lo = np.clip(idx + GUARD + 1, lo_all, hi_all)
    b_hi = np.clip(idx + GUARD + 1 + NEIGHBOURS, lo_all, hi_all)
    cnt = (a_hi - a_lo) + (b_hi - b_lo)
    tot = (c[a_hi] - c[a_lo]) + (c[b_hi] - c[b_lo])
    return tot / np.maximum(cnt, 1), cnt


def _refine(e: np.ndarray, dt: float, j: int) -> float:
    """Frequency of the peak near Fourier bin ``j`` on a 16-times zero-padded periodogram."""
    n = e.size
    pad = 16 * n
    X = np.abs(np.fft.rfft(e, n=pad))
    lo, hi = max(16 * j - 16, 1), min(16 * j + 17, X.size)
    return float((lo + int(np.argmax(X[lo:hi]))) / (pad * dt))


def sine_amplitude(r, dt: float, f: float) -> float:
    """Least-squares amplitude of a sine of frequency ``f`` [Hz] (with a mean) in ``r``."""
    r = np.asarray(r, float)
    t = np.arange(r.size) * dt
    A = np.column_stack([np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t), np.ones(r.size)])
    c, *_ = np.linalg.lstsq(A, r, rcond=None)
    return float(math.hypot(c[0], c[1]))


def line_test(r, noise, alpha: float, tests: int = 1) -> list:
    """Spectral lines of residual ``r`` above the smooth band, strongest first.

    Parameters
    ----------
    r : array_like
        Residual of one channel (file unit), uniformly sampled.
    noise : ChannelNoise
        Its noise model.
    alpha : float
        False-alarm level of the channel over all its Fourier frequencies.
    tests : int
        Further Bonferroni factor (e.g. the number of channels).

    Returns
    -------
    list of dict
        ``f_Hz``, ``amplitude`` (file unit), ``statistic`` (the F ratio), ``bin`` [Hz]; at
        most :data:`MAX_LINES`.
    """
    e = _white(r, noise)
    n, dt = e.size, float(noise.dt)
    j0, j1 = _bins(n, dt)
    if j1 - j0 < MIN_BINS:
        return []
    I = np.abs(np.fft.rfft(e)) ** 2 / n
    level, M = _local_level(I, j0, j1)
    ratio = I[j0:j1] / np.maximum(level, 1e-300)
    p_each = alpha / ((j1 - j0) * max(int(tests), 1))
    crit = M * (p_each ** (-1.0 / np.maximum(M, 1)) - 1.0)  # P(F(2, 2M) > x) = (1 + x/M)^-M
    hit = np.flatnonzero(ratio > crit)
    out: list = []
    taken: list = []
    for i in hit[np.argsort(-ratio[hit])]:
        j = j0 + int(i)
        if any(abs(j - k) <= GUARD for k in taken):  # the same line's leakage
            continue
        taken.append(j)
        f = _refine(e, dt, j)
        out.append({"f_Hz": f, "amplitude": sine_amplitude(r, dt, f),
                    "statistic": float(ratio[i]), "bin": 1.0 / (n * dt)})  # fmt: skip
        if len(out) == MAX_LINES:
            break
    return out


def _band_variance(n: int, lo: int, hi: int) -> np.ndarray:
    """Variance profile ``Σ_k φ_k(i)²`` over DCT-II indices ``lo ≤ k < hi`` (orthonormal
    basis ``φ_k``): a band-limited white record is a little louder near its ends."""
    theta = 2.0 * np.pi * (np.arange(n) + 0.5) / n
    s = (np.sin((hi - 0.5) * theta) - np.sin((lo - 0.5) * theta)) / (2.0 * np.sin(theta / 2))
    v = ((hi - lo) + s) / n
    if lo == 0:  # φ_0 is constant: 1/n, not (1 + cos 0)/n
        v -= 1.0 / n
    return v


def octave_bands(n: int, smooth_order: int) -> list:
    """DCT index bands ``[K, 2K), [2K, 4K), ...`` up to ``n`` (a short last band joins the one
    before it)."""
    K = int(min(max(smooth_order, 1), n))
    edges, lo = [], K
    while lo < n:
        hi = min(2 * lo, n)
        if n - hi < hi - lo:
            hi = n
        edges.append((lo, hi))
        lo = hi
    return edges


def broadband_test(r, noise, smooth_order: int, alpha: float, tests: int = 1) -> list:
    """Octave bands above the smooth band whose whitened power comes and goes in time.

    The whitened residual is split into octave bands of DCT coefficients above the smooth
    band; in each, the band's power over each of ``W`` windows (its expected share of the
    band's variance ``d_w``, ``_band_variance``) is compared with its power over the other
    windows: for stationary noise the ratio is ``F(d_w, d_rest)`` whatever the noise spectrum's
    level in that band, so a noise model slightly off in shape (a second correlation time)
    does not fire it, while a model error that sits at the transients of the record does.
    A band-window beyond the quantile at ``alpha`` split over bands, windows and ``tests``
    fires.  Power spread evenly over the whole record in a band is indistinguishable from
    coloured noise on one record; a narrow one is the line test's.

    Returns ``[{"f_lo_Hz", "f_hi_Hz", "t_start", "t_end", "ratio"}]`` (``ratio``: the window's
    power over the rest's, per degree of freedom).
    """
    from scipy import stats

    u = noise.whiten(np.asarray(r, float) / noise.sigma)
    n, dt = u.size, float(noise.dt)
    bands = octave_bands(n, smooth_order)
    windows = []
    for lo, hi in bands:
        W = int(min(16, max((hi - lo) // 8, 0)))
        windows.append(W)
    total = sum(w for w in windows if w >= 2)
    if not total:
        return []
    a = alpha / (total * max(int(tests), 1))
    out = []
    for (lo, hi), W in zip(bands, windows, strict=True):
        if W < 2:
            continue
        mask = np.zeros(n)
        mask[lo:hi] = 1.0
        x2 = idct(u * mask) ** 2
        v = _band_variance(n, lo, hi)
        cuts = np.linspace(0, n, W + 1).astype(int)
        P = np.add.reduceat(x2, cuts[:-1])
        E = np.add.reduceat(v, cuts[:-1])
        for w in range(W):
            d_w, d_o = E[w], E.sum() - E[w]
            ratio = (P[w] / d_w) / max((P.sum() - P[w]) / d_o, 1e-300)
            if ratio > float(stats.f.isf(a, d_w, d_o)):
                out.append({"f_lo_Hz": lo / (2 * n * dt), "f_hi_Hz": hi / (2 * n * dt),
                            "t_start": cuts[w] * dt, "t_end": cuts[w + 1] * dt,
                            "ratio": float(ratio)})  # fmt: skip
    return out


@dataclass
class Band:
    """Result of :func:`band_test`: lines and broadband excess per channel, and what the
    record could not show."""

    lines: list = field(default_factory=list)
    broadband: list = field(default_factory=list)
    unchecked: list = field(default_factory=list)

    @property
    def flag(self) -> bool:
        return bool(self.lines or self.broadband)


def band_test(resid: dict, noise: NoiseModel, alpha: float) -> Band:
    """Line and broadband tests on every channel; ``alpha`` family-wise over the channels
    (half to each test)."""
    C = max(len(resid), 1)
    out = Band()
    for c, r in resid.items():
        m = noise.channels[c]
        for d in line_test(r, m, alpha / 2, tests=C):
            out.lines.append({"channel": c, **d})
        for d in broadband_test(r, m, noise.smooth_order, alpha / 2, tests=C):
            out.broadband.append({"channel": c, **d})
    n = len(next(iter(resid.values()))) if resid else 0
    dt = next(iter(noise.channels.values())).dt if noise.channels else 1.0
    j0, j1 = _bins(n, dt)
    if resid and j1 - j0 < MIN_BINS:
        out.unchecked.append(
            f"the record ({n * dt:.3g} s at {1 / dt:.3g} Hz) has {max(j1 - j0, 0)} Fourier "
            f"frequencies between {F_SMOOTH:g} Hz and Nyquist ({0.5 / dt:.3g} Hz); the line "
            f"test needs {MIN_BINS}: spectral lines were not checked"
        )
    out.lines.sort(key=lambda d: -d["statistic"])
    return out


#: harmonics of the shaft and supply frequencies that ``near`` names
HARMONICS = 6
#: modes of the linearisation named when their damping ratio is below this
LIGHT_DAMPING = 0.2
_SHAFTS = (("pump shaft", "n_p_rpm"), ("e-motor shaft", "n_e_rpm"),
           ("hydraulic-motor shaft", "n_m_rpm"))  # fmt: skip


def physical_frequencies(params, df, sim=None) -> tuple[list, str]:
    """Physical frequencies of a record: ``([(name, f_Hz), ...], where the speeds came from)``.

    Shaft frequencies (pump, e-motor, hydraulic motor; 1× to ``HARMONICS``×) from the
    mean measured speed where the record has the channel, else the mean simulated one
    (``sim``, the model's outputs on the record); the piston frequency ``z_p × pump shaft``
    (1×, 2×); the supply frequency and its harmonics; the modes of the linearisation at the
    mean operating point with ζ < :data:`LIGHT_DAMPING`.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf.diagnosis import synthetic
    >>> from ifmdh_tf.diagnosis.band import physical_frequencies
    >>> inp = synthetic.step_inputs(1.0, sample_rate=100.0, f_s=25.0, T_l=100.0)
    >>> rec = synthetic.record(ifmdh_tf.presets.paper(), inp, channels=["n_p_rpm"], seed=0)
    >>> freqs, source = physical_frequencies(ifmdh_tf.presets.paper(), rec)
    >>> [(k, round(f, 1)) for k, f in freqs[:2]]
    [('pump shaft 1×', 9.4), ('pump shaft 2×', 18.7)]
    >>> source
    'measured n_p_rpm; simulated n_e_rpm, n_m_rpm'
    """
    out = []
    measured, simulated = [], []
    for name, ch in _SHAFTS:
        if ch in df:
            rpm = float(np.mean(df[ch].to_numpy(float)))
            measured.append(ch)
        else:
            if sim is None:
                from ..simulation.fast_path import simulate

                sim = simulate(params, df[["time_s", "f_s_Hz", "T_l_Nm"]])
            rpm = float(np.mean(sim[ch].to_numpy(float)))
            simulated.append(ch)
        f = abs(rpm) / 60.0
        if f <= 0:
            continue
        out += [(f"{name} {h}×", h * f) for h in range(1, HARMONICS + 1)]
        if name == "pump shaft":
            z = int(params.pump.z_p)
            out += [(f"pump piston (z_p={z}) {h}×", h * z * f) for h in (1, 2)]
    fs = float(np.mean(df["f_s_Hz"].to_numpy(float)))
    out += [(f"supply {h}×", h * fs) for h in range(1, HARMONICS + 1)]
    out += _modes(params, fs, float(np.mean(df["T_l_Nm"].to_numpy(float))))
    src = "; ".join(p for p in (
        f"measured {', '.join(measured)}" if measured else "",
        f"simulated {', '.join(simulated)}" if simulated else "") if p)  # fmt: skip
    return out, src


def _modes(params, f_s: float, T_l: float) -> list:
    from ..analysis.linearization import modes
    from ..errors import IfmdhError

    try:
        df = modes(params, f_s, T_l)
    except (IfmdhError, np.linalg.LinAlgError):
        return []
    return [(f"mode {r.f_Hz:.3g} Hz (ζ={r.zeta:.2g})", float(r.f_Hz))
            for r in df.itertuples() if r.zeta < LIGHT_DAMPING and r.f_Hz > 0]  # fmt: skip


def nearest(f: float, freqs: list, bin_hz: float) -> str | None:
    """The physical frequencies within ``max(NEAR_BINS bins, NEAR_REL·f)`` of ``f``, nearest
    first (several joined by " / " when they are as near as each other within a bin), or None.

    Examples
    --------
    >>> from ifmdh_tf.diagnosis.band import nearest
    >>> nearest(12.5, [("pump shaft 1×", 12.4), ("supply 1×", 25.0)], 0.25)
    'pump shaft 1×'
    >>> nearest(18.0, [("pump shaft 1×", 12.4)], 0.25) is None
    True
    """
    hits = sorted((abs(f - g), name) for name, g in freqs
                  if abs(f - g) <= max(NEAR_BINS * bin_hz, NEAR_REL * g))  # fmt: skip
    if not hits:
        return None
    best = hits[0][0]
    return " / ".join(name for d, name in hits if d <= best + bin_hz)


def band_notes(band: Band, freqs: list, source: str, nyquist: float, units: dict) -> list:
    """The report's notes on the whole-band tests: lines, broadband excess, what could not
    be checked."""
    notes = list(band.unchecked)
    if band.lines:
        parts = [f"{d['channel']} {d['f_Hz']:.4g} Hz ({d['amplitude']:.3g} "
                 f"{units.get(d['channel'], '')}, near {d['near'] or 'no physical frequency'})"
                 for d in band.lines]  # fmt: skip
        notes.append("spectral line(s) left in the residual above the smooth band: "
                     + "; ".join(parts) + f" (shaft speeds: {source})")  # fmt: skip
    if band.broadband:
        parts = [f"{d['channel']} {d['f_lo_Hz']:.3g}-{d['f_hi_Hz']:.3g} Hz at "
                 f"{d['t_start']:.3g}-{d['t_end']:.3g} s (×{d['ratio']:.2g})"
                 for d in band.broadband]  # fmt: skip
        notes.append("broadband excess left in the residual (power that comes and goes with "
                     "the record): " + "; ".join(parts))  # fmt: skip
    above = [f"{k} ({f:.3g} Hz)" for k, f in freqs
             if f >= nyquist and (k.endswith(" 1×") or k.startswith("mode"))]  # fmt: skip
    if above:
        notes.append(f"not checked (above the Nyquist frequency {nyquist:.3g} Hz, aliased "
                     f"into the band): {', '.join(above)}")  # fmt: skip
    return notes


def name_lines(band: Band, params, df, sim=None) -> tuple[list, list]:
    """``band``'s lines as reported (``channel``, ``f_Hz``, ``amplitude``, ``near``) and the
    notes of the whole-band stage, for model ``params`` on record ``df`` (``sim``: its
    simulation, for the speeds the record does not measure).  Returns ``(lines, notes)``."""
    from ..physics import model

    dt = float(np.mean(np.diff(df["time_s"].to_numpy(float))))
    freqs, source = physical_frequencies(params, df, sim)
    for d in band.lines:
        d["near"] = nearest(d["f_Hz"], freqs, d["bin"])
    word = {"rpm": "rpm", "MPa": "MPa", "Lmin": "L/min", "Nm": "N·m"}
    units = {c: word.get(c.rsplit("_", 1)[-1], "") for c in model.CHANNELS}
    notes = band_notes(band, freqs, source, 0.5 / dt, units)
    lines = [{k: d[k] for k in ("channel", "f_Hz", "amplitude", "near")} for d in band.lines]
    return lines, notes
