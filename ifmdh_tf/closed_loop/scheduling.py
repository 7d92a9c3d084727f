"""A gain schedule tuned over a grid: one checked design per supply frequency of the grid.

:func:`tune_schedule` takes a ``[grid]`` (as ``tune --over``) that has an ``f_s`` axis and
tunes the PI once per value ``f_k`` of it with :func:`ifmdh_tf.closed_loop.tuning.tune`,
over the rest of the grid at that frequency (its ``T_l`` and parameter keys): each
design is checked like any other tuning and refused when it misses its targets.  The
designs become the ``[[controller.schedule]]`` entries, keyed

* by ``f_s`` = ``f_k`` [Hz], or
* by ``n_T_ref`` [rpm] = the steady output speed at ``(f_k, T_l)`` of the design point
  (the speed the loop holds there).

The scheduled controller (its gains interpolated linearly between the entries) is then
checked once more at every point of the whole grid, with the gains the schedule gives
there (:func:`~ifmdh_tf.closed_loop.linear_loop.gains_at`): between the entries of an
``n_T_ref`` schedule the load's droop moves the gains a little off the design's.  There the
phase margin may fall :data:`~ifmdh_tf.closed_loop.tuning.PM_TOLERANCE` short of the target
(as for any tuning) and Ms exceed it by :data:`MS_SLACK` (with an
:class:`~ifmdh_tf.errors.IfmdhWarning`); more, or an unstable point, is refused.

Examples
--------
>>> import ifmdh_tf
>>> from ifmdh_tf.closed_loop import scheduling
>>> s = scheduling.tune_schedule(ifmdh_tf.presets.paper(), 30.0, 100.0, key="n_T_ref",
...                              over={"f_s": [20.0, 40.0]}, max_sensitivity=1.4)
>>> [round(e["n_T_ref"]) for e in s.controller.to_dict()["schedule"]], round(s.figures.Ms, 6)
([403, 909], 1.4)
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ParameterError
from ..parameters.grid import grid_axis
from .controller import SCHEDULE_KEYS, Controller
from .linear_loop import LoopFigures, LoopPlant, gains_at
from .tuning import PM_TOLERANCE, grid_points, load_grid, tune

__all__ = ["MS_SLACK", "ScheduledTuning", "tune_schedule"]

#: how far (relative) the scheduled loop's Ms may exceed the target between the entries, where
#: the interpolated gains differ from every design (warned); more is refused
MS_SLACK = 0.01


@dataclass(frozen=True)
class ScheduledTuning:
    """A tuned gain schedule, its designs and the scheduled loop at the grid's worst point.

    Attributes
    ----------
    controller : Controller
        With ``schedule`` (``(key, ((s, K_p, K_i), ...))``).
    key : str
        ``"f_s"`` [Hz] or ``"n_T_ref"`` [rpm].
    entries : list of (float, Tuning)
        Each schedule point and the design made there (checked over its part of the grid).
    figures : LoopFigures
        The scheduled controller's loop at ``worst``, with the gains the schedule gives there.
    worst : dict
        ``f_s`` [Hz], ``T_l`` [N·m] and the grid's parameter keys.
    points : int
        Operating points the scheduled controller was checked at.
    """

    controller: Controller
    key: str
    entries: list
    figures: LoopFigures
    worst: dict
    points: int

    def to_dict(self) -> dict:
        """The JSON of ``ifmdh tune --schedule``: the scheduled loop at its worst point (as
        ``tune --json``) and ``schedule``, one object per entry (its key, then the entry's
        design as ``tune --json``)."""
        entries = [{self.key: float(s), **t.to_dict()} for s, t in self.entries]
        return {**self.figures.to_dict(), "worst": dict(self.worst), "schedule": entries}


def _frequencies(table: dict) -> np.ndarray:
    if "f_s" not in table:
        raise ParameterError(
            "over: a gain schedule is tuned at each supply frequency of the grid: give it an "
            "'f_s' axis"
        )
    f = np.unique(grid_axis("over", "f_s", table["f_s"]))
    if f.size < 2:
        raise ParameterError(
            f"over: a gain schedule needs at least two 'f_s' values, the grid has {f.size}"
        )
    return f


def _check_key(params, key: str, template) -> None:
    if key not in SCHEDULE_KEYS:
        raise ParameterError(f"schedule key {key!r}: expected one of {SCHEDULE_KEYS}")
    inv = params.inverter
    sampled = getattr(template, "sample_time", None) is not None
    if key == "f_s" and not sampled and (inv is None or inv.ramp <= 0):
        raise ParameterError(
            "a controller schedule on 'f_s' needs an [inverter] ramp limit or a sample_time "
            "(the gains would set the frequency they are scheduled on); schedule on 'n_T_ref'"
        )


def tune_schedule(params, f_s: float, T_l: float, *, key: str = "n_T_ref", over,
                  crossover: float | None = None, phase_margin: float | None = None,
                  max_sensitivity: float | None = None, anti_windup: str = "clamp",
                  T_t: float | None = None, feedforward: bool = False,
                  template=None) -> ScheduledTuning:  # fmt: skip
    """A PI gain schedule: a checked design per ``f_s`` of ``over``; see the module.

    Parameters
    ----------
    params : Params, str or Mapping
    f_s, T_l : float
        The design point [Hz, N·m]; its ``T_l`` is where each entry's crossover is placed
        and, for ``key = "n_T_ref"``, where its set speed is taken.
    key : {"n_T_ref", "f_s"}
        What the schedule is keyed by.
    over : dict or path
        A ``[grid]`` (or a TOML file with one) with an ``f_s`` axis of two values or more.
    crossover, phase_margin, max_sensitivity, anti_windup, T_t, feedforward, template
        As in :func:`ifmdh_tf.closed_loop.tuning.tune`.

    Raises
    ------
    ParameterError
        A grid without two ``f_s`` values; an entry's design, or the scheduled loop at a
        point of the grid, unstable or missing a target (the message names the point).
    """
    from ..analysis.steady import steady_state
    from ..parameters.files import as_params

    params = as_params(params)
    _check_key(params, key, template)
    table = load_grid(over) if isinstance(over, (str, Path)) else dict(over or {})
    entries = []
    for f_k in _frequencies(table):
        sub = {**table, "f_s": [float(f_k)]}
        try:
            t = tune(params, float(f_k), T_l, crossover=crossover, phase_margin=phase_margin,
                     max_sensitivity=max_sensitivity, over=sub, anti_windup=anti_windup,
                     T_t=T_t, feedforward=feedforward, template=template)  # fmt: skip
        except ParameterError as exc:
            raise ParameterError(f"schedule entry at f_s = {f_k:g} Hz: {exc}") from None
        s = float(f_k) if key == "f_s" else float(steady_state(params, f_k, T_l)["n_T_rpm"])
        entries.append((s, t))
    rows = tuple({key: s, "K_p": t.controller.K_p, "K_i": t.controller.K_i} for s, t in entries)
    base = entries[0][1].controller
    ctrl = dataclasses.replace(base, schedule=rows)
    (fig, worst), n = _check_scheduled(params, ctrl, f_s, T_l, table, phase_margin,
                                       max_sensitivity)  # fmt: skip
    return ScheduledTuning(ctrl, key, entries, fig, worst, n)


def _check_scheduled(params, ctrl, f_s, T_l, table, pm, ms) -> tuple:
    """``((figures, worst), points)``: the scheduled loop at every point of the grid,
    refused where it misses a target."""
    points = grid_points(params, f_s, T_l, table)
    figs = []
    for p, fs, tl, w in points:
        f = LoopPlant(p, fs, tl, ctrl).figures(*gains_at(p, ctrl, fs, tl))
        what = None
        if not f.stable:
            what = "an unstable loop"
        elif pm is not None and f.pm_deg < pm - PM_TOLERANCE:
            what = f"{f.pm_deg:.3g}° phase margin, short of {pm:g}°"
        elif ms is not None and f.Ms > ms * (1 + MS_SLACK):
            what = f"Ms {f.Ms:.4g}, more than {100 * MS_SLACK:g} % above {ms:g}"
        if what is not None:
            where = ", ".join(f"{k} = {v:g}" for k, v in w.items())
            raise ParameterError(
                f"the scheduled PI gives {what} at {where} between its entries (gains there "
                f"K_p = {f.K_p:.4g}, K_i = {f.K_i:.4g}); add f_s values to the grid"
            )
        figs.append((f, w))
    if ms is not None:
        k = max(range(len(figs)), key=lambda i: figs[i][0].Ms)
        f, w = figs[k]
        if f.Ms > ms * (1 + 1e-9):
            import warnings

            from ..errors import IfmdhWarning

            where = ", ".join(f"{k} = {v:g}" for k, v in w.items())
            warnings.warn(f"the scheduled PI's Ms is {f.Ms:.5g} at {where}, between its entries "
                          f"(each entry keeps Ms ≤ {ms:g} at its own points)", IfmdhWarning,
                          stacklevel=3)  # fmt: skip
    else:
        k = min(range(len(figs)), key=lambda i: figs[i][0].pm_deg)
    return (figs[k][0], figs[k][1]), len(points)
