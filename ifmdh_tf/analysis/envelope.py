"""The operating envelope: where a result leaves what the bench can do.

Two kinds of excursion are found in the data-file channels of a result (steady
state, simulated record or sweep):

* beyond a ``[limits]`` entry of the parameter set (checked and reported, never
  enforced): ``P_max`` and ``P_sensor_max`` against ``p_MPa`` (``P_sensor_max`` against
  the transducer's *reading* where a record gives it, every other bound against the
  true states), ``n_p_max`` against
  abs(``n_p_rpm``), ``n_m_max`` against abs(``n_m_rpm``), ``q_max`` against
  abs(``q_p_Lmin``) and abs(``q_m_Lmin``);
* states that are no operating point of a drive, checked always: a hydraulic motor
  that stalls (steady states: abs(n_m) below 1 rpm) or turns backwards (below −1 rpm)
  under a positive load, and a negative gauge pressure (the line would cavitate;
  the model has no cavitation).

:func:`check` returns the :class:`Excursion` list; :func:`report` turns it into
:class:`~ifmdh_tf.errors.IfmdhWarning` warnings, or with ``strict=True`` into an
error.

Examples
--------
>>> import ifmdh_tf
>>> from ifmdh_tf.analysis import envelope
>>> p = ifmdh_tf.presets.paper()
>>> exc = envelope.check(p, {"p_MPa": 50.0, "n_m_rpm": 700.0}, T_l=300.0)
>>> [e.kind for e in exc]
['P_max']
>>> exc[0].message()
'p_MPa = 50 MPa is above limits.P_max = 42 MPa (rated system pressure)'
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import IfmdhError, IfmdhWarning, OperatingPointError

__all__ = ["Excursion", "check", "report", "flags", "summary", "STALL_RPM"]

#: abs(n_m) below this speed [rpm] under a positive load is a stalled motor (steady states)
STALL_RPM = 1.0

# limit key -> (channels, factor from the limit's unit to the channel's, channel unit, abs?)
_LIMITS = {
    "P_max": (("p_MPa",), 1e-6, "MPa", False),
    "P_sensor_max": (("p_MPa",), 1e-6, "MPa", False),
    "n_p_max": (("n_p_rpm",), 1.0, "rpm", True),
    "n_m_max": (("n_m_rpm",), 1.0, "rpm", True),
    "q_max": (("q_p_Lmin", "q_m_Lmin"), 1.0, "L/min", True),
}
_PHYSICAL = ("stalled", "reversed", "negative_pressure")


def _num(x: float) -> str:
    """A plain number for messages (4 significant digits, no -0)."""
    x = float(x)
    s = f"{x:.0f}" if 1e4 <= abs(x) < 1e15 else f"{x:.4g}"
    return "0" if s in ("-0", "-0.0") else s


@dataclass(frozen=True)
class Excursion:
    """One excursion of a result beyond the envelope.

    Attributes
    ----------
    kind : str
        A ``[limits]`` key (``P_max``, ``P_sensor_max``, ``n_p_max``, ``n_m_max``,
        ``q_max``) or ``stalled``, ``reversed``, ``negative_pressure``.
    channel : str
        The data-file channel that shows it.
    value : float
        Its worst value [channel unit].
    limit : float
        The bound it crosses [channel unit].
    unit : str
        Unit of ``value`` and ``limit``.
    doc : str
        What the bound is.
    t : float or None
        First time beyond the bound [s] (simulations), else None.
    count : int
        Number of samples or points beyond the bound.

    Examples
    --------
    >>> from ifmdh_tf.analysis.envelope import Excursion
    >>> Excursion("reversed", "n_m_rpm", -40.0, 0.0, "rpm", "the hydraulic motor").message()
    'the hydraulic motor turns backwards under load (n_m_rpm = -40 rpm): no operating point'
    """

    kind: str
    channel: str
    value: float
    limit: float
    unit: str
    doc: str
    t: float | None = None
    count: int = 1

    def message(self) -> str:
        """One sentence saying what left the envelope, by how much and (records) when."""
        v, lim = f"{_num(self.value)} {self.unit}", f"{_num(self.limit)} {self.unit}"
        if self.kind == "stalled":
            text = f"{self.doc} stalls under load ({self.channel} = {v}): no operating point"
        elif self.kind == "reversed":
            text = f"{self.doc} turns backwards under load ({self.channel} = {v})"
            text += ": no operating point" if self.t is None else ""
        elif self.kind == "negative_pressure":
            text = f"negative gauge pressure ({self.channel} = {v}): the line would cavitate"
            text += ", no operating point" if self.t is None else " (the model has no cavitation)"
        else:
            text = f"{self.channel} = {v} is above limits.{self.kind} = {lim} ({self.doc})"
        if self.t is not None:
            text += f", first at t = {_num(self.t)} s"
        if self.count > 1:
            text += f" ({self.count} {'samples' if self.t is not None else 'points'})"
        return text

    def to_dict(self) -> dict:
        """JSON-ready form (``message`` included)."""
        return {
            "kind": self.kind, "channel": self.channel, "value": float(self.value),
            "limit": float(self.limit), "unit": self.unit, "t": self.t, "count": self.count,
            "message": self.message(),
        }  # fmt: skip


def _first(mask: np.ndarray, time) -> float | None:
    if time is None:
        return None
    return float(np.asarray(time, float).ravel()[np.flatnonzero(mask)[0]])


def _limit_masks(params, ch: Mapping, readings: Mapping | None = None) -> dict:
    """kind -> (channel, values, mask, limit in channel unit, unit, doc) for each [limits] key."""
    out: dict = {}
    lim = getattr(params, "limits", None)
    if lim is None:
        return out
    from dataclasses import fields

    docs = {f.name: f.metadata["doc"] for f in fields(lim)}
    for key, (channels, factor, unit, use_abs) in _LIMITS.items():
        bound = getattr(lim, key)
        if bound is None:
            continue
        src = readings if key == "P_sensor_max" and readings is not None else ch
        for c in channels:
            if c not in src:
                continue
            vals = np.asarray(src[c], float)
            seen = np.abs(vals) if use_abs else vals
            with np.errstate(invalid="ignore"):
                mask = seen > bound * factor
            out[(key, c)] = (c, seen, mask, bound * factor, unit, docs[key])
    return out


def _physical_masks(ch: Mapping, T_l, steady: bool) -> dict:
    out = {}
    if "n_m_rpm" in ch and T_l is not None:
        n_m = np.asarray(ch["n_m_rpm"], float)
        load = np.broadcast_to(np.asarray(T_l, float), n_m.shape) > 0
        with np.errstate(invalid="ignore"):
            rev = load & (n_m < -STALL_RPM)
            stall = load & (np.abs(n_m) <= STALL_RPM) if steady else np.zeros_like(rev)
        out["reversed"] = ("n_m_rpm", n_m, rev, 0.0, "rpm", "the hydraulic motor")
        out["stalled"] = ("n_m_rpm", n_m, stall, 0.0, "rpm", "the hydraulic motor")
    if "p_MPa" in ch:
        p = np.asarray(ch["p_MPa"], float)
        with np.errstate(invalid="ignore"):
            neg = p < 0
        out["negative_pressure"] = ("p_MPa", p, neg, 0.0, "MPa", "gauge pressure")
    return out


def _entries(params, channels, T_l, steady, readings=None) -> list:
    lim = [(k, v) for (k, _c), v in _limit_masks(params, channels, readings).items()]
    return lim + list(_physical_masks(channels, T_l, steady).items())


def flags(params, channels: Mapping, *, T_l=None, steady: bool = True) -> dict:
    """Boolean arrays, one per excursion kind found anywhere: where it happens.

    Examples
    --------
    >>> import numpy as np, ifmdh_tf
    >>> from ifmdh_tf.analysis import envelope
    >>> f = envelope.flags(ifmdh_tf.presets.paper(), {"p_MPa": np.array([10.0, 45.0, -1.0])})
    >>> {k: v.tolist() for k, v in f.items()}
    {'P_max': [False, True, False], 'negative_pressure': [False, False, True]}
    """
    out: dict = {}
    for kind, (_c, _vals, mask, *_rest) in _entries(params, channels, T_l, steady):
        if np.any(mask):
            out[kind] = np.asarray(out.get(kind, False) | mask)
    return out


def check(params, channels: Mapping, *, T_l=None, time=None, steady=None,
          readings: Mapping | None = None) -> list[Excursion]:  # fmt: skip
    """Excursions of ``channels`` (data-file names, scalars or arrays) beyond the envelope.

    Parameters
    ----------
    params : Params
        Its ``limits`` (may be None: then only the physical checks run).
    channels : mapping
        Data-file channel -> value(s), e.g. an operating point or a simulated record.
    T_l : float or array_like, optional
        Load torque [N·m] of each value (for the stalled/reversed check).
    time : array_like, optional
        Sample times [s] of a record (then each excursion gives its first time, and a
        stall is only reported as a reversal).
    steady : bool, optional
        Whether the values are steady states (default: ``time is None``).
    readings : mapping, optional
        What the sensors read of ``channels`` (a record's sensor faults): the pressure
        reading is checked against ``P_sensor_max`` (the transducer's range), the true
        ``channels`` against everything else.  Default: ``channels``.

    Returns
    -------
    list of Excursion
        At most one per kind and channel, with the worst value.
    """
    steady = time is None if steady is None else steady
    out = []
    for kind, (c, vals, mask, limit, unit, doc) in _entries(params, channels, T_l, steady,
                                                            readings):  # fmt: skip
        mask = np.asarray(mask).ravel()
        if not mask.any():
            continue
        v = np.asarray(vals, float).ravel()[mask]
        worst = v.min() if kind in _PHYSICAL and kind != "stalled" else v.max()
        if kind == "stalled":
            worst = v[np.argmax(np.abs(v))]
        out.append(Excursion(kind, c, float(worst), float(limit), unit, doc,
                             _first(mask, time), int(mask.sum())))  # fmt: skip
    return out


def summary(excursions: Sequence[Excursion]) -> str:
    """One line per excursion (empty string when there is none)."""
    return "\n".join(e.message() for e in excursions)


def report(
    excursions: Sequence[Excursion],
    *,
    strict: bool = False,
    where: str = "",
    error: type[IfmdhError] = OperatingPointError,
    stacklevel: int = 3,
) -> list[str]:
    """Warn about every excursion (:class:`~ifmdh_tf.errors.IfmdhWarning`), or raise.

    Parameters
    ----------
    excursions : sequence of Excursion
    strict : bool
        Raise ``error`` (one message naming every excursion) instead of warning.
    where : str
        Prefix of the messages, e.g. ``"f_s = 30 Hz, T_l = 600 N·m"``.
    error : type
        The :class:`~ifmdh_tf.errors.IfmdhError` subclass to raise.

    Returns
    -------
    list of str
        The messages (what a JSON ``warnings`` list holds).

    Examples
    --------
    >>> import pytest, ifmdh_tf
    >>> from ifmdh_tf.analysis import envelope
    >>> exc = envelope.check(ifmdh_tf.presets.paper(), {"p_MPa": -2.0})
    >>> try:
    ...     envelope.report(exc, strict=True)
    ... except ifmdh_tf.OperatingPointError as err:
    ...     print(str(err)[:67])
    outside the operating envelope: negative gauge pressure (p_MPa = -2
    >>> with pytest.warns(ifmdh_tf.errors.IfmdhWarning, match="negative gauge"):
    ...     msgs = envelope.report(exc)
    """
    prefix = f"{where}: " if where else ""
    msgs = [prefix + e.message() for e in excursions]
    if strict and msgs:
        raise error(f"{prefix}outside the operating envelope: "
                    + "; ".join(e.message() for e in excursions))  # fmt: skip
    for m in msgs:
        warnings.warn(m, IfmdhWarning, stacklevel=stacklevel)
    return msgs
