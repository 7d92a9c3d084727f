"""Synthetic bench records with known ("hidden") truth, for testing identification and diagnosis.

A synthetic record is a simulation of a *truth* parameter set - typically the nominal
model with one catalogue effect added (:func:`hidden`) - on a chosen input programme,
sampled at a chosen rate, restricted to a chosen subset of channels, with white Gaussian
sensor noise from a seeded generator.  Nothing about the truth is stored in the record:
a workflow under test sees exactly what it would see from the bench.

Input programmes (all return a DataFrame with ``time_s``, ``f_s_Hz``, ``T_l_Nm``):

* the paper's Cases 1 and 2 (speed ramp at constant load, load ramp at constant supply
  frequency): :func:`ifmdh_tf.paper.cases.case1_inputs` and
  :func:`~ifmdh_tf.paper.cases.case2_inputs`;
* :func:`step_inputs` - piecewise-constant supply frequency and load with steps;
* :func:`slow_inputs` - a long record at a fixed operating point (thermal or drift
  effects);
* :func:`custom_inputs` - any sampled f_s(t), T_l(t);
* :func:`protocol` - a randomised bench protocol (speed ramp, load ramp, steps, a
  low-pressure section) drawn from a seed, used to test the workflow on inputs it was not
  tuned on.

Sensor noise (:data:`NOISE`) is modelled on the sensors of the paper's Table 3: a
standard deviation per channel of a few tenths of a percent of the sensor's range, which
covers the sensors' accuracy class plus the high-frequency fluctuation of a real bench
(pump ripple, torque ripple) that the paper's Figures 7-8 show and the model does not
describe.  The noise is white (independent samples); real sensors also have offsets and
coloured noise, which these records do not contain.

Examples
--------
>>> import ifmdh_tf
>>> from ifmdh_tf import synthetic
>>> from ifmdh_tf.paper import cases
>>> from ifmdh_tf.paper import cases
>>> truth = synthetic.hidden("coulomb_friction_pump", T_c=4.0)
>>> rec = synthetic.record(truth, cases.case1_inputs(duration=5.0, sample_rate=200.0), seed=0)
>>> list(rec.columns)
['time_s', 'f_s_Hz', 'T_l_Nm', 'n_p_rpm', 'n_m_rpm', 'p_MPa', 'q_p_Lmin', 'T_sh_Nm']
>>> len(rec)
1001
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
import pandas as pd

from ..errors import DataError, ParameterError, renamed_keywords
from ..physics import model
from ..simulation import data

__all__ = [
    "time_grid",
    "input_frame",
    "rpm_to_hz",
    "NOISE",
    "NOISE_SOURCES",
    "DEFAULT_CHANNELS",
    "step_inputs",
    "slow_inputs",
    "custom_inputs",
    "protocol",
    "hidden",
    "EFFECT_RANGES",
    "draw_effect",
    "record",
    "coloured",
    "misset",
    "hidden_many",
    "bench_points",
    "BENCH_NOISE",
]

#: Standard deviation of the white sensor noise per channel (file units).
NOISE: dict[str, float] = {
    "n_e_rpm": 2.0,
    "n_p_rpm": 2.0,
    "n_m_rpm": 2.0,
    "n_T_rpm": 2.0,
    "p_MPa": 0.10,
    "q_p_Lmin": 0.50,
    "q_m_Lmin": 0.50,
    "T_e_Nm": 1.0,
    "T_sh_Nm": 1.0,
}
#: Where each noise level comes from (Table 3 of the paper).
NOISE_SOURCES: dict[str, str] = {
    "n_e_rpm": "speed channel as the JCZ2 (0-4000 rpm): 0.05 % of range",
    "n_p_rpm": "JCZ2 speed and torque sensor (0-4000 rpm): 0.05 % of range",
    "n_m_rpm": "speed pick-up of the same class as the JCZ2: 0.05 % of 4000 rpm",
    "n_T_rpm": "speed pick-up of the same class as the JCZ2: 0.05 % of 4000 rpm",
    "p_MPa": "HYDAC HDA4844 (0-60 MPa, 0.25 % FS accuracy class): 0.17 % of range incl. ripple",
    "q_p_Lmin": "Karl BEM300 flow sensor (0-150 L/min): 0.33 % of range incl. flow ripple",
    "q_m_Lmin": "Karl BEM300 flow sensor (0-150 L/min): 0.33 % of range incl. flow ripple",
    "T_e_Nm": "estimated e-motor torque (inverter): 1 N·m",
    "T_sh_Nm": "JCZ2 torque channel: 0.2 % of an assumed 500 N·m range incl. torque ripple",
}
#: Channels a bench like the paper's measures (speed/torque sensor on the pump shaft,
#: motor speed pick-up, pressure transducer, flow sensor).
DEFAULT_CHANNELS = ("n_p_rpm", "n_m_rpm", "p_MPa", "q_p_Lmin", "T_sh_Nm")


def time_grid(duration: float, sample_rate: float) -> np.ndarray:
    """Sample times [s] 0, 1/rate, ... duration (checked: positive, at least 4 samples)."""
    if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
        raise ParameterError(f"duration must be a positive number of seconds, got {duration!r}")
    if not (isinstance(sample_rate, (int, float)) and math.isfinite(sample_rate)
            and sample_rate > 0):  # fmt: skip
        raise ParameterError(f"sample_rate must be a positive rate [Hz], got {sample_rate!r}")
    n = int(round(duration * sample_rate))
    if n < 4:
        raise ParameterError(f"duration*sample_rate gives {n} samples; need at least 4")
    return np.arange(n + 1) / float(sample_rate)


def input_frame(t, f, T) -> pd.DataFrame:
    """An input record from arrays, validated as a data file's inputs."""
    df = pd.DataFrame({"time_s": t, "f_s_Hz": np.asarray(f, float), "T_l_Nm": np.asarray(T, float)})
    return data.validate(df, need_time=True, need_inputs=True, where="inputs")


def rpm_to_hz(n_rpm, pole_pairs):
    """Supply frequency [Hz] whose synchronous speed is ``n_rpm``."""
    return np.asarray(n_rpm, float) * pole_pairs / 60.0


@renamed_keywords(rate="sample_rate")
def step_inputs(duration: float = 10.0, *, sample_rate: float = 1000.0, f_s: float = 25.0,
                T_l: float = 100.0, steps=()) -> pd.DataFrame:  # fmt: skip
    """Piecewise-constant inputs with steps.

    Parameters
    ----------
    f_s, T_l : float
        Initial supply frequency [Hz] and load [N·m].
    steps : sequence of (time, f_s, T_l)
        At ``time`` [s] the inputs jump to the new values (``None`` keeps a value).  The
        jump takes one sample period (inputs are linear between samples, :ref:`model-signals`).

    Examples
    --------
    >>> from ifmdh_tf import synthetic
    >>> df = synthetic.step_inputs(2.0, sample_rate=10.0, T_l=50.0, steps=[(1.0, None, 120.0)])
    >>> df["T_l_Nm"].tolist()[8:13]
    [50.0, 50.0, 120.0, 120.0, 120.0]
    """
    t = time_grid(duration, sample_rate)
    f = np.full_like(t, float(f_s))
    T = np.full_like(t, float(T_l))
    for st in steps:
        try:
            ts, fs, Ts = st
        except (TypeError, ValueError):
            raise ParameterError(f"each step must be (time, f_s, T_l), got {st!r}") from None
        later = t >= float(ts)
        if fs is not None:
            f[later] = float(fs)
        if Ts is not None:
            T[later] = float(Ts)
    return input_frame(t, f, T)


@renamed_keywords(rate="sample_rate")
def slow_inputs(duration: float = 600.0, *, sample_rate: float = 10.0, f_s: float = 30.0,
                T_l: float = 120.0) -> pd.DataFrame:  # fmt: skip
    """A long record at one operating point (for slow effects: heating, drift).

    Parameters
    ----------
    duration, sample_rate : float
        Record length [s] and sample rate [Hz] (a slow effect needs no fast sampling).
    f_s, T_l : float
        Supply frequency [Hz] and load torque [N·m].

    Examples
    --------
    Rotor heating raises the slip at constant inputs, so the load speed sinks with the
    heating time constant:

    >>> from ifmdh_tf import synthetic
    >>> inp = synthetic.slow_inputs(60.0, sample_rate=2.0)
    >>> len(inp), inp["f_s_Hz"].unique().tolist(), inp["T_l_Nm"].unique().tolist()
    (121, [30.0], [120.0])
    >>> truth = synthetic.hidden("rotor_heating", gain=0.3, tau=20.0)
    >>> rec = synthetic.record(truth, inp, channels=["n_T_rpm"], noise=None)
    >>> n = rec["n_T_rpm"].to_numpy()
    >>> round(float(n[0] - n[-1]), 1)                  # rpm lost after 3 time constants
    15.4
    """
    t = time_grid(duration, sample_rate)
    return input_frame(t, np.full_like(t, float(f_s)), np.full_like(t, float(T_l)))


def custom_inputs(time_s, f_s_Hz, T_l_Nm) -> pd.DataFrame:
    """An input record from arrays (validated: increasing time, positive frequency).

    Parameters
    ----------
    time_s : array_like
        Strictly increasing sample times [s].
    f_s_Hz, T_l_Nm : array_like or float
        Supply frequency [Hz] and load torque [N·m] at those times (a scalar is held).

    Returns
    -------
    DataFrame
        ``time_s``, ``f_s_Hz``, ``T_l_Nm``; between samples the inputs are linear
        (:ref:`model-signals`).

    Raises
    ------
    DataError
        For non-increasing time or a non-positive supply frequency.

    Examples
    --------
    >>> from ifmdh_tf import synthetic
    >>> df = synthetic.custom_inputs([0.0, 1.0, 2.0], [20.0, 30.0, 30.0], 80.0)
    >>> df.to_dict("list")
    {'time_s': [0.0, 1.0, 2.0], 'f_s_Hz': [20.0, 30.0, 30.0], 'T_l_Nm': [80.0, 80.0, 80.0]}
    >>> synthetic.custom_inputs([0.0, 1.0, 1.0], 25.0, 80.0)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
        ...
    ifmdh_tf.errors.DataError: inputs: 'time_s' must be strictly increasing ...
    """
    t = np.asarray(time_s, float)
    f = np.broadcast_to(np.asarray(f_s_Hz, float), t.shape)
    T = np.broadcast_to(np.asarray(T_l_Nm, float), t.shape)
    return input_frame(t, f, T)


@renamed_keywords(rate="sample_rate")
def protocol(seed: int | None = None, duration: float = 20.0, *, sample_rate: float = 1000.0,
             pole_pairs: int = 2) -> pd.DataFrame:  # fmt: skip
    """A randomised bench protocol exercising speed, load, steps and low pressure.

    Segments (in random proportions and levels drawn from ``seed``): a hold at low load,
    a load step at low pressure (≈ 0.5-3 MPa), a speed ramp within 300-1000 rpm at medium
    load, a load ramp up to 140-180 N·m, a speed step, and a load ramp back down.  It is
    the kind of record a careful test engineer would run to tell the catalogue effects
    apart; the diagnosis tests use seeds it was never tuned on.

    Examples
    --------
    >>> from ifmdh_tf import synthetic
    >>> a = synthetic.protocol(1, duration=10.0, sample_rate=50.0)
    >>> b = synthetic.protocol(1, duration=10.0, sample_rate=50.0)
    >>> bool((a == b).all().all()), float(a["T_l_Nm"].max()) > 130
    (True, True)
    """
    rng = np.random.default_rng(seed)
    t = time_grid(duration, sample_rate)
    D = float(duration)
    # segment boundaries (fractions), jittered
    cuts = np.array([0.06, 0.16, 0.30, 0.44, 0.60, 0.72, 0.86]) + rng.uniform(-0.02, 0.02, 7)
    cuts = np.sort(np.clip(cuts, 0.02, 0.98)) * D
    n_lo = rng.uniform(300, 450)
    n_hi = rng.uniform(850, 1000)
    n_mid = rng.uniform(600, 750)
    T0 = rng.uniform(3.0, 10.0)  # low pressure
    T1 = rng.uniform(15.0, 25.0)  # low-pressure step
    T2 = rng.uniform(60.0, 90.0)  # medium
    T3 = rng.uniform(140.0, 180.0)  # high
    ramp = 0.02 * D / 10  # a short ramp in place of a step (0.02 s for a 10 s record)
    c = cuts
    tk: list | np.ndarray = [0.0, c[0], c[0] + ramp, c[1], c[1] + ramp, c[2], c[3], c[4], c[5],
                             c[5] + ramp, c[6], D]  # fmt: skip
    nk = [n_mid, n_mid, n_mid, n_mid, n_mid, n_lo, n_hi, n_hi, n_hi, n_mid, n_mid, n_mid]
    Tk = [T0, T0, T1, T1, T2, T2, T2, T3, T3, T3, T2, T2]
    tk = np.maximum.accumulate(np.asarray(tk))
    # make knots strictly increasing for interpolation
    tk = tk + np.arange(tk.size) * 1e-9
    f = np.interp(t, tk, rpm_to_hz(nk, pole_pairs))
    T = np.interp(t, tk, Tk)
    return input_frame(t, f, T)


def hidden(effect: str, params=None, **values):
    """The truth of a record: ``params`` (default the ``paper`` preset) with ``effect`` added.

    Examples
    --------
    >>> from ifmdh_tf import synthetic
    >>> synthetic.hidden("rotor_heating", gain=0.3, tau=4.0).effect_names
    ('rotor_heating',)
    """
    from ..parameters import presets

    base = presets.paper() if params is None else params
    return base.with_effect(effect, **values)


#: Plausible sizes of each hidden effect for records of 5-30 s (log-uniform ranges; shape
#: parameters given as a fraction of the record length are marked ``"T*"``).  Each range
#: starts where the effect changes some channel by roughly its noise level and ends where
#: it is obvious - the region where naming it is a real test.
EFFECT_RANGES: dict[str, dict] = {
    "coulomb_friction_pump": {"T_c": (1.5, 6.0)},  # N·m; pump rated ~200 N·m
    "coulomb_friction_motor": {"T_c": (1.5, 6.0)},  # N·m
    "turbulent_leakage": {"k": (1.0e-9, 4.0e-9)},  # 0.23-0.9 L/min at 15 MPa
    "leakage_drift": {"rate": (0.01, 0.04)},  # 1/s: +10-40 % laminar leakage in 10 s
    "displacement_loss": {"k": (0.5e-9, 2.0e-9)},  # 1/Pa: 0.75-3 % of D_p at 15 MPa
    "air_compliance": {"ratio": (1.0, 5.0), "P_air": (0.8e6, 3.0e6)},
    "rotor_heating": {"gain": (0.15, 0.5), "tau": ("T*", 0.1, 0.3)},
    "line_pressure_drop": {"k": (2e11, 1e12)},  # Pa·s²/m⁶: 0.14-0.7 MPa at 50 L/min
    "sensor_delay": {"delay": (0.004, 0.025)},  # s
    # per channel: the offset in multiples of that channel's noise σ (NOISE), in its file unit
    "sensor_offset": {"offset": ("sigma*", 1.0, 4.0)},
    "sensor_gain": {"gain": (0.01, 0.04)},  # 1-4 % of the reading
}


def draw_effect(effect: str, rng, duration: float, channel: str | None = None) -> dict:
    """Random parameters of ``effect`` from :data:`EFFECT_RANGES` (log-uniform).

    A per-channel effect (``sensor_offset``, ``sensor_gain``) acts on ``channel``, by
    default one of :data:`DEFAULT_CHANNELS` drawn at random; its table then has ``channel``.

    Examples
    --------
    >>> import numpy as np
    >>> from ifmdh_tf import synthetic
    >>> v = synthetic.draw_effect("rotor_heating", np.random.default_rng(0), 20.0)
    >>> 0.15 <= v["gain"] <= 0.5 and 2.0 <= v["tau"] <= 6.0
    True
    >>> v = synthetic.draw_effect("sensor_offset", np.random.default_rng(0), 20.0, "p_MPa")
    >>> v["channel"], 0.1 <= v["offset"] <= 0.4          # 1-4 σ of the pressure noise, MPa
    ('p_MPa', True)
    """
    from ..physics.effects import CATALOGUE

    if effect not in EFFECT_RANGES:
        raise ParameterError(f"no range for effect {effect!r}; known: {', '.join(EFFECT_RANGES)}")
    out: dict[str, str | float] = {}
    if CATALOGUE[effect].per_channel:
        channel = str(rng.choice(DEFAULT_CHANNELS)) if channel is None else channel
        if channel not in model.CHANNELS:
            raise DataError(f"unknown channel '{channel}'; channels: {', '.join(model.CHANNELS)}")
        out["channel"] = channel
    for name, rng_spec in EFFECT_RANGES[effect].items():
        if rng_spec[0] == "T*":
            lo, hi = rng_spec[1] * duration, rng_spec[2] * duration
        elif rng_spec[0] == "sigma*":
            if channel is None:
                raise ParameterError(f"effect {effect!r} needs a channel for its noise scale")
            lo, hi = rng_spec[1] * NOISE[channel], rng_spec[2] * NOISE[channel]
        else:
            lo, hi = rng_spec
        out[name] = float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
    return out


def _noise_levels(noise, channels) -> dict:
    if noise is None:
        return {c: 0.0 for c in channels}
    if isinstance(noise, (int, float)) and not isinstance(noise, bool):
        if not (math.isfinite(noise) and noise >= 0):
            raise ParameterError(f"noise scale must be >= 0, got {noise!r}")
        return {c: NOISE[c] * float(noise) for c in channels}
    if isinstance(noise, Mapping):
        out = {}
        for c in channels:
            v = float(noise.get(c, NOISE[c]))
            if not (math.isfinite(v) and v >= 0):
                raise ParameterError(f"noise level of '{c}' must be >= 0, got {v!r}")
            out[c] = v
        bad = sorted(set(noise) - set(model.CHANNELS))
        if bad:
            raise ParameterError(f"noise given for unknown channel '{bad[0]}'")
        return out
    raise ParameterError(
        f"noise must be a scale factor, a dict channel -> sigma or None, got {noise!r}"
    )


def coloured(rng, n: int, sigma: float, dt: float, tau: float, share: float) -> np.ndarray:
    """White plus AR(1) noise of total standard deviation ``sigma``.

    A fraction ``share`` of the variance is an AR(1) process of correlation time ``tau``
    [s] (a sensor filter, vibration), the rest white.

    Examples
    --------
    >>> import numpy as np
    >>> from ifmdh_tf import synthetic
    >>> x = synthetic.coloured(np.random.default_rng(0), 200000, 0.1, 1e-3, 0.02, 0.5)
    >>> round(float(np.std(x)), 2), round(float(np.corrcoef(x[:-1], x[1:])[0, 1]), 2)
    (0.1, 0.47)
    """
    from scipy.signal import lfilter

    if not (0.0 <= share <= 1.0) or not tau > 0:
        raise ParameterError(f"coloured noise needs tau > 0 and 0 <= share <= 1, got "
                             f"tau={tau!r}, share={share!r}")  # fmt: skip
    phi = math.exp(-dt / tau)
    # started in its stationary state
    ar = lfilter([1.0], [1.0, -phi], np.r_[rng.normal(0.0, 1.0 / math.sqrt(1 - phi**2)),
                                           rng.normal(0.0, 1.0, n - 1)])  # fmt: skip
    ar *= math.sqrt(1.0 - phi**2)
    return sigma * (math.sqrt(share) * ar + math.sqrt(1.0 - share) * rng.normal(0.0, 1.0, n))


def misset(params, changes: dict):
    """``params`` with declared parameters off by relative amounts: ``{key: +0.05, ...}``.

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf import synthetic
    >>> p = ifmdh_tf.presets.paper()
    >>> round(synthetic.misset(p, {"motor.R_r": 0.05}).motor.R_r / p.motor.R_r, 6)
    1.05
    """
    flat = params.to_dict()
    return params.replace({k: float(flat[k]) * (1.0 + float(v)) for k, v in changes.items()})


def hidden_many(effects: dict, params=None):
    """The truth with several effects: ``{name: {param: value}, ...}``.

    Examples
    --------
    >>> from ifmdh_tf import synthetic
    >>> synthetic.hidden_many({"coulomb_friction_pump": {"T_c": 3.0},
    ...                        "sensor_delay": {"delay": 0.01}}).effect_names
    ('coulomb_friction_pump', 'sensor_delay')
    """
    from ..parameters import presets

    p = presets.paper() if params is None else params
    for name, values in effects.items():
        p = p.with_effect(name, **values)
    return p


@renamed_keywords(rate="sample_rate")
def record(truth, inputs: pd.DataFrame, *, channels=DEFAULT_CHANNELS, noise=1.0,
           sample_rate: float | None = None, seed: int | None = None, rtol: float = 1e-8,
           noise_tau: float | None = None, noise_share: float = 0.5,
           true_inputs: pd.DataFrame | None = None) -> pd.DataFrame:  # fmt: skip
    """A synthetic measured record: ``truth`` simulated on ``inputs`` plus sensor noise.

    Parameters
    ----------
    truth : Params
        The true system (e.g. from :func:`hidden`).
    inputs : DataFrame
        Input programme (``time_s``, ``f_s_Hz``, ``T_l_Nm``).
    channels : sequence of str
        Output channels to keep (data-file names).
    noise : float, dict or None
        Scale factor on :data:`NOISE` (1 = Table-3-like sensors), a dict ``channel -> σ``
        (missing channels use :data:`NOISE`), or None for noise-free data.
    sample_rate : float, optional
        Resample the inputs to this rate [Hz] first (exact for piecewise-linear inputs).
    seed : int, optional
        Seed of the noise generator (:func:`numpy.random.default_rng`).
    rtol : float
        Solver tolerance of the truth simulation.
    noise_tau : float, optional
        Make the noise coloured: a share ``noise_share`` of its variance is AR(1) with this
        correlation time [s] (:func:`coloured`); default white.
    noise_share : float
        Share of the noise variance in the AR(1) part.
    true_inputs : DataFrame, optional
        What really drives the system (same times as ``inputs``), while the record shows
        ``inputs``: an out-of-catalogue disturbance, e.g. an unmeasured extra load torque.

    Returns
    -------
    DataFrame
        ``time_s``, ``f_s_Hz``, ``T_l_Nm`` and the noisy ``channels``.

    Examples
    --------
    A noise-free record is the simulation itself; the noise of a noisy one has the
    declared sensor level (0.1 MPa for the pressure):

    >>> import numpy as np, ifmdh_tf
    >>> from ifmdh_tf import synthetic
    >>> from ifmdh_tf.paper import cases
    >>> p = ifmdh_tf.presets.paper()
    >>> inp = cases.case2_inputs(duration=2.0, sample_rate=500.0)
    >>> clean = synthetic.record(p, inp, channels=["p_MPa"], noise=None, sample_rate=100.0)
    >>> noisy = synthetic.record(p, inp, channels=["p_MPa"], seed=0, sample_rate=100.0)
    >>> list(noisy.columns), len(noisy)                # resampled to 100 Hz
    (['time_s', 'f_s_Hz', 'T_l_Nm', 'p_MPa'], 201)
    >>> sim = ifmdh_tf.simulate(p, clean[["time_s", "f_s_Hz", "T_l_Nm"]], rtol=1e-8)
    >>> bool(np.array_equal(sim["p_MPa"], clean["p_MPa"]))
    True
    >>> synthetic.NOISE["p_MPa"], round(float(np.std(noisy["p_MPa"] - clean["p_MPa"])), 2)
    (0.1, 0.1)
    """
    from ..simulation.fast_path import simulate

    inputs = data.validate(inputs, need_time=True, need_inputs=True, where="inputs")
    channels = list(channels)
    if not channels:
        raise DataError("at least one output channel is needed")
    for c in channels:
        if c not in model.CHANNELS:
            raise DataError(f"unknown channel '{c}'; channels: {', '.join(model.CHANNELS)}")
    if sample_rate is not None:
        t0, t1 = float(inputs["time_s"].iloc[0]), float(inputs["time_s"].iloc[-1])
        t = t0 + time_grid(t1 - t0, sample_rate)
        t = t[t <= t1 + 1e-12]
        inputs = input_frame(t, np.interp(t, inputs["time_s"], inputs["f_s_Hz"]),
                        np.interp(t, inputs["time_s"], inputs["T_l_Nm"]))  # fmt: skip
    if true_inputs is not None:
        true_inputs = data.validate(true_inputs, need_time=True, need_inputs=True,
                                    where="true inputs")  # fmt: skip
        if len(true_inputs) != len(inputs) or not np.allclose(true_inputs["time_s"],
                                                              inputs["time_s"]):  # fmt: skip
            raise DataError("true_inputs must have the same sample times as inputs")
    sim = simulate(truth, inputs if true_inputs is None else true_inputs, rtol=rtol)
    sim["f_s_Hz"], sim["T_l_Nm"] = inputs["f_s_Hz"].to_numpy(), inputs["T_l_Nm"].to_numpy()
    sig = _noise_levels(noise, channels)
    rng = np.random.default_rng(seed)
    out = {"time_s": sim["time_s"].to_numpy(), "f_s_Hz": sim["f_s_Hz"].to_numpy(),
           "T_l_Nm": sim["T_l_Nm"].to_numpy()}  # fmt: skip
    dt = float(np.mean(np.diff(out["time_s"]))) if len(sim) > 1 else 1.0
    for c in channels:
        y = sim[c].to_numpy()
        if sig[c] <= 0:
            out[c] = y.copy()
        elif noise_tau is None:
            out[c] = y + rng.normal(0.0, sig[c], y.size)
        else:
            out[c] = y + coloured(rng, y.size, sig[c], dt, noise_tau, noise_share)
    return pd.DataFrame(out)


#: Noise of one averaged steady bench point (file units): a 2 s average of the record noise.
BENCH_NOISE = {"n_p_rpm": 0.3, "n_m_rpm": 0.3, "p_MPa": 0.02, "q_p_Lmin": 0.15, "q_m_Lmin": 0.15}


def bench_points(truth, component: str, *, speeds_rpm=(300, 450, 600, 750, 900, 1050),
                 pressures_MPa=(2, 6, 10, 14, 18, 22), repeats: int = 1, noise=1.0,
                 seed: int | None = None) -> pd.DataFrame:  # fmt: skip
    """Synthetic steady bench points for :func:`ifmdh_tf.fit.identify.identify`.

    The flow of the pump (outlet, Eq. (6)) or of the hydraulic motor (inlet, Eq. (7)) of
    ``truth`` is evaluated - from the generated model outputs, including any correction map
    or flow effect of ``truth`` - on a grid of set points, and noise of an averaged steady
    reading (:data:`BENCH_NOISE`, times ``noise``) is added to speed, pressure and flow.

    Parameters
    ----------
    truth : Params
    component : {"pump", "motor"}
    speeds_rpm, pressures_MPa : sequence of float
        Set points; every combination is measured ``repeats`` times.
    noise : float or None
        Scale factor on :data:`BENCH_NOISE` (None for exact points).
    seed : int, optional

    Returns
    -------
    DataFrame
        ``n_p_rpm, p_MPa, q_p_Lmin`` (pump) or ``n_m_rpm, p_MPa, q_m_Lmin`` (motor).

    Examples
    --------
    >>> import ifmdh_tf
    >>> from ifmdh_tf import synthetic
    >>> df = synthetic.bench_points(ifmdh_tf.presets.paper(), "pump", noise=None)
    >>> list(df.columns), len(df)
    (['n_p_rpm', 'p_MPa', 'q_p_Lmin'], 36)
    """
    from ..numeric import codegen

    if component not in ("pump", "motor"):
        raise ParameterError(f"component must be 'pump' or 'motor', got {component!r}")
    if not isinstance(repeats, int) or repeats < 1:
        raise ParameterError(f"repeats must be a positive integer, got {repeats!r}")
    n, P = np.meshgrid(np.asarray(speeds_rpm, float), np.asarray(pressures_MPa, float),
                       indexing="ij")  # fmt: skip
    n = np.repeat(n.ravel(), repeats)
    P = np.repeat(P.ravel(), repeats)
    w = n * math.pi / 30
    x = np.zeros((7, n.size))
    if component == "pump":
        spd, q_name, q_col, n_col = 1, "Q_p", "q_p_Lmin", "n_p_rpm"
    else:
        spd, q_name, q_col, n_col = 3, "Q_m", "q_m_Lmin", "n_m_rpm"
    x[spd] = w
    x[6] = P * 1e6
    u = np.zeros((2, n.size))
    u[0] = 25.0
    Y = codegen.bind(truth).outputs(np.zeros(n.size), x, u)
    q = Y[model.OUTPUT_NAMES.index(q_name)] * 6e4
    rng = np.random.default_rng(seed)
    scale = 0.0 if noise is None else float(noise)
    if not (math.isfinite(scale) and scale >= 0):
        raise ParameterError(f"noise scale must be >= 0, got {noise!r}")

    def noisy(v, col):
        return v + rng.normal(0.0, BENCH_NOISE[col] * scale, v.size) if scale > 0 else v

    return pd.DataFrame(
        {n_col: noisy(n, n_col), "p_MPa": noisy(P, "p_MPa"), q_col: noisy(q, q_col)}
    )
